//! The elastic coupling of a harmonic drive (Eq. 1 with structural damping, DESIGN §2) and the rotor's
//! physics step against it. One implementation, called by the single-joint plant
//! ([`crate::ElasticJoint`]) and by the arm (where an engine integrates the link side).

use crate::friction::{FrictionEval, FrictionModel};
use crate::rotor::{FrictionIntegrator, RotorState};

/// The elastic drive between rotor and link: gear, rotor inertia, spring and damper.
///
/// `τ_s = K (θ_r/n − θ_s) + D (θ̇_r/n − θ̇_s)` (link side) and
/// `I_r θ̈_r = T_m − T_at − τ_s/n` (rotor side).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticDrive {
    /// Gear ratio `n` (rotor turns per link turn).
    pub gear_ratio: f64,
    /// Rotor inertia `I_r` \[kg·m²\].
    pub rotor_inertia: f64,
    /// Stiffness `K` \[N·m/rad\], link side.
    pub stiffness: f64,
    /// Damping `D` \[N·m·s/rad\], link side.
    pub damping: f64,
}

impl ElasticDrive {
    /// The link torque `τ_s` \[N·m\] the drive transmits, link side.
    pub fn link_torque(
        &self,
        rotor_angle: f64,
        rotor_velocity: f64,
        link_angle: f64,
        link_velocity: f64,
    ) -> f64 {
        let n = self.gear_ratio;
        self.stiffness * (rotor_angle / n - link_angle)
            + self.damping * (rotor_velocity / n - link_velocity)
    }

    /// One physics step of the rotor under the motor torque `T_m` against the link torque `τ_s`:
    /// `T_res = T_m − τ_s/n`, the semi-implicit friction step
    /// `θ̇_r⁺ = (I_r θ̇_r + dt·T_res)/(I_r + dt·f_v*)`, then `θ_r⁺ = θ_r + dt·θ̇_r⁺`.
    ///
    /// Returns the friction evaluation of the step and `T_res` \[N·m\], rotor side.
    pub fn rotor_step(
        &self,
        friction: &FrictionModel,
        rotor: &mut RotorState,
        motor_torque: f64,
        link_torque: f64,
        dt: f64,
    ) -> (FrictionEval, f64) {
        let resulting = motor_torque - link_torque / self.gear_ratio;
        let eval = rotor.advance(
            friction,
            FrictionIntegrator::SemiImplicit,
            self.rotor_inertia,
            resulting,
            dt,
        );
        (eval, resulting)
    }
}
