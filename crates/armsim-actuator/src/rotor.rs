//! The rotor's velocity step with friction (DESIGN §4).

use crate::friction::{FrictionEval, FrictionModel};

/// How the friction term is integrated over one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrictionIntegrator {
    /// `v⁺ = (I v + dt·T)/(I + dt·f_v*)`, `f_v*` frozen over the step: stable at any dt. The default.
    #[default]
    SemiImplicit,
    /// `v⁺ = v + dt·(T − f_v* v)/I`: needs `dt < 2I/f_lim` and otherwise chatters instead of sticking.
    /// Kept only to demonstrate that failure.
    ExplicitEuler,
}

/// Advances the rotor velocity by `dt` under the non-friction torque `driving_torque`
/// (`T_m − T_l`, rotor side \[N·m\]), with friction evaluated from `resulting_torque` (`T_res`).
///
/// Returns the new velocity and the friction evaluation whose `torque` is the friction actually
/// applied over the step (`f_v* · v⁺` for the semi-implicit step).
pub fn rotor_velocity_step(
    friction: &FrictionModel,
    integrator: FrictionIntegrator,
    rotor_inertia: f64,
    rotor_velocity: f64,
    driving_torque: f64,
    resulting_torque: f64,
    dt: f64,
) -> (f64, FrictionEval) {
    let mut eval = friction.evaluate(rotor_velocity, resulting_torque);
    let next = match integrator {
        FrictionIntegrator::SemiImplicit => {
            (rotor_inertia * rotor_velocity + dt * driving_torque)
                / (rotor_inertia + dt * eval.coefficient)
        }
        FrictionIntegrator::ExplicitEuler => {
            rotor_velocity
                + dt * (driving_torque - eval.coefficient * rotor_velocity) / rotor_inertia
        }
    };
    if let FrictionIntegrator::SemiImplicit = integrator {
        eval.torque = eval.coefficient * next;
    }
    (next, eval)
}

/// The rotor side of one drive.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RotorState {
    /// Rotor angle `θ_r` \[rad\].
    pub angle: f64,
    /// Rotor velocity `θ̇_r` \[rad/s\].
    pub velocity: f64,
}

impl RotorState {
    /// One physics step under the resulting torque `T_res` \[N·m\] (rotor side, everything but
    /// friction) on the inertia `inertia` \[kg·m²\]: the velocity by [`rotor_velocity_step`], then
    /// `θ_r⁺ = θ_r + dt·θ̇_r⁺`. The one rotor update of the rigid plant, the elastic plant and the
    /// arm. Returns the friction evaluation of the step.
    pub fn advance(
        &mut self,
        friction: &FrictionModel,
        integrator: FrictionIntegrator,
        inertia: f64,
        resulting_torque: f64,
        dt: f64,
    ) -> FrictionEval {
        let (velocity, eval) = rotor_velocity_step(
            friction,
            integrator,
            inertia,
            self.velocity,
            resulting_torque,
            resulting_torque,
            dt,
        );
        self.velocity = velocity;
        self.angle += dt * velocity;
        eval
    }
}
