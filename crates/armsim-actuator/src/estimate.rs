//! The friction model itself as the compensator's estimate: the Gomes-Rosa algorithm at
//! `(θ̇_r, T_in)`, the stick reaction at rest and the sliding friction in motion (what a network is
//! trained on; the ablation's `model_fuzzy` compensates with it).

use armsim_compensator::FrictionEstimate;

use crate::FrictionModel;

impl FrictionEstimate for FrictionModel {
    fn estimate(&self, torque: f64, rotor_velocity: f64) -> f64 {
        self.evaluate(rotor_velocity, torque).torque
    }
}
