//! Single-joint plants: the rigid approximation (Eq. 2) and the elastic drive (Eq. 1).
//!
//! Each plant is an immutable model (`RigidJoint`, `ElasticJoint`) with a mutable [`JointState`];
//! `step` advances the state by one physics step under a motor torque and an external link load.

use serde::{Deserialize, Serialize};

use crate::coupling::ElasticDrive;
use crate::drive::DriveParams;
use crate::error::ParamError;
use crate::friction::{FrictionEval, FrictionModel};
use crate::plant_friction::{FrictionLaw, PlantFriction};
use crate::rotor::{FrictionIntegrator, RotorState};

/// The state of one joint, both sides of the gear.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Rotor angle `θ_r` \[rad\], motor side.
    pub rotor_angle: f64,
    /// Rotor velocity `θ̇_r` \[rad/s\].
    pub rotor_velocity: f64,
    /// Link angle `θ_s` \[rad\], gear output (= θ_r/n for the rigid plant).
    pub link_angle: f64,
    /// Link velocity `θ̇_s` \[rad/s\].
    pub link_velocity: f64,
    /// The friction evaluated in the last step.
    pub friction: FrictionEval,
    /// `T_res = T_m − T_l` in the last step \[N·m\], rotor side.
    pub resulting_torque: f64,
    /// The LuGre law's bristle deflection \[rad\] (0 on every other law, and then left out).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub bristle: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl JointState {
    /// A joint at rest with the link at `link_angle` and no torsion in the drive.
    pub fn at_rest(gear_ratio: f64, link_angle: f64, friction: &FrictionModel) -> Self {
        JointState {
            rotor_angle: gear_ratio * link_angle,
            rotor_velocity: 0.0,
            link_angle,
            link_velocity: 0.0,
            friction: friction.evaluate(0.0, 0.0),
            resulting_torque: 0.0,
            bristle: 0.0,
        }
    }
}

/// A single-joint plant stepped by the closed loop.
pub trait JointPlant: Send + Sync {
    /// The drive parameters.
    fn drive(&self) -> &DriveParams;
    /// The friction law.
    fn friction(&self) -> &FrictionModel;
    /// Advances `state` by `dt` \[s\] under `motor_torque` (rotor side \[N·m\]) and an external load
    /// `link_load_torque` at the link (link side \[N·m\], positive opposes positive motion).
    fn step(&self, state: &mut JointState, motor_torque: f64, link_load_torque: f64, dt: f64);
    /// A state at rest at `link_angle`.
    fn rest(&self, link_angle: f64) -> JointState {
        JointState::at_rest(self.drive().gear_ratio, link_angle, self.friction())
    }
}

/// The rigid approximation of Eq. 2: `(I_r + I_s/n²) θ̈_r = T_m − T_at − T_l`, `θ_s = θ_r/n`.
#[derive(Debug, Clone)]
pub struct RigidJoint {
    drive: DriveParams,
    friction: FrictionModel,
    /// The law the rotor feels where it is not the drive's Gomes-Rosa law ([`RigidJoint::with_law`]).
    law: Option<PlantFriction>,
    /// The friction integrator (semi-implicit unless a test asks for explicit Euler).
    pub integrator: FrictionIntegrator,
}

impl RigidJoint {
    /// Validates `drive` and builds the plant.
    pub fn new(drive: DriveParams) -> Result<Self, ParamError> {
        drive.validate("drive.")?;
        Ok(RigidJoint {
            friction: drive.friction_model()?,
            drive,
            law: None,
            integrator: FrictionIntegrator::SemiImplicit,
        })
    }

    /// The plant on the friction law `law` (the drive's own Gomes-Rosa law where `law` is it: then
    /// exactly [`RigidJoint::new`]'s). A Stribeck or LuGre rotor is stepped by
    /// [`PlantFriction::velocity_step`] on the equivalent inertia, always semi-implicitly.
    pub fn with_law(drive: DriveParams, law: &FrictionLaw) -> Result<Self, ParamError> {
        let mut plant = RigidJoint::new(drive)?;
        if !law.is_gomes_rosa() {
            plant.law = Some(law.plant(plant.friction, drive.rotor_inertia)?);
        }
        Ok(plant)
    }

    /// The law the rotor feels, where it is not the drive's Gomes-Rosa law.
    pub fn law(&self) -> Option<&PlantFriction> {
        self.law.as_ref()
    }
}

impl JointPlant for RigidJoint {
    fn drive(&self) -> &DriveParams {
        &self.drive
    }

    fn friction(&self) -> &FrictionModel {
        &self.friction
    }

    fn step(&self, state: &mut JointState, motor_torque: f64, link_load_torque: f64, dt: f64) {
        let n = self.drive.gear_ratio;
        let load = link_load_torque / n;
        let resulting = motor_torque - load;
        let mut rotor = RotorState {
            angle: state.rotor_angle,
            velocity: state.rotor_velocity,
        };
        let eval = match &self.law {
            Some(law) => {
                let (next, eval) = law.velocity_step(
                    &mut state.bristle,
                    self.drive.equivalent_inertia(),
                    rotor.velocity,
                    resulting,
                    law.load_friction * link_load_torque.abs() / n,
                    dt,
                );
                rotor.velocity = next;
                rotor.angle += dt * next;
                eval
            }
            None => rotor.advance(
                &self.friction,
                self.integrator,
                self.drive.equivalent_inertia(),
                resulting,
                dt,
            ),
        };
        state.rotor_velocity = rotor.velocity;
        state.rotor_angle = rotor.angle;
        state.link_velocity = rotor.velocity / n;
        state.link_angle = state.rotor_angle / n;
        state.friction = eval;
        state.resulting_torque = resulting;
    }
}

/// The elastic drive of Eq. 1 with structural damping (DESIGN §2):
/// `I_r θ̈_r = T_m − T_at − τ_s/n`, `I_s θ̈_s = τ_s − τ_load`,
/// `τ_s = K (θ_r/n − θ_s) + D (θ̇_r/n − θ̇_s)`.
///
/// Integrated symplectically: the spring from the current positions, the rotor velocity with the
/// semi-implicit friction step, then the positions from the new velocities. Stable for
/// `dt · ω < 2` with `ω² = (K/n²)(1/I_r + n²/I_s)`; sub-step it at 0.1 ms inside a 1 ms control period.
#[derive(Debug, Clone)]
pub struct ElasticJoint {
    drive: DriveParams,
    friction: FrictionModel,
    elastic: ElasticDrive,
}

impl ElasticJoint {
    /// Validates `drive` and builds the plant.
    pub fn new(drive: DriveParams) -> Result<Self, ParamError> {
        drive.validate("drive.")?;
        Ok(ElasticJoint {
            friction: drive.friction_model()?,
            elastic: drive.elastic(),
            drive,
        })
    }

    /// The link torque `τ_s` transmitted by the drive in `state` \[N·m\], link side.
    pub fn link_torque(&self, state: &JointState) -> f64 {
        self.elastic.link_torque(
            state.rotor_angle,
            state.rotor_velocity,
            state.link_angle,
            state.link_velocity,
        )
    }

    /// The highest natural frequency of the drive with the link \[rad/s\].
    pub fn natural_frequency(&self) -> f64 {
        let d = &self.drive;
        let n2 = d.gear_ratio * d.gear_ratio;
        ((d.stiffness / n2) * (1.0 / d.rotor_inertia + n2 / d.link_inertia)).sqrt()
    }
}

impl JointPlant for ElasticJoint {
    fn drive(&self) -> &DriveParams {
        &self.drive
    }

    fn friction(&self) -> &FrictionModel {
        &self.friction
    }

    fn step(&self, state: &mut JointState, motor_torque: f64, link_load_torque: f64, dt: f64) {
        let link_torque = self.link_torque(state);
        let mut rotor = RotorState {
            angle: state.rotor_angle,
            velocity: state.rotor_velocity,
        };
        let (eval, resulting) =
            self.elastic
                .rotor_step(&self.friction, &mut rotor, motor_torque, link_torque, dt);
        state.rotor_velocity = rotor.velocity;
        state.rotor_angle = rotor.angle;
        state.link_velocity += dt * (link_torque - link_load_torque) / self.drive.link_inertia;
        state.link_angle += dt * state.link_velocity;
        state.friction = eval;
        state.resulting_torque = resulting;
    }
}
