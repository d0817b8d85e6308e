//! # armsim-actuator
//!
//! The harmonic-drive joint actuator of the paper: the Gomes-Rosa friction model with its stick/slip
//! algorithm (Eqs. 3-7), the drive parameters, the rotor's semi-implicit friction step (DESIGN §4), and
//! the single-joint plants, rigid (Eq. 2) and elastic (Eq. 1 with structural damping).
//!
//! It is pure: no I/O, no threads, no control. It is **not** the multibody: on an arm the link side
//! is integrated by an engine and this crate supplies the rotor step and the friction.
//!
//! ```
//! use armsim_actuator::{FrictionModel, FrictionBranch};
//! let friction = FrictionModel::paper();
//! // At rest under a torque below f_s* the rotor is in the final stick trajectory.
//! let eval = friction.evaluate(0.0, 0.1);
//! assert_eq!(eval.branch, FrictionBranch::FinalStick);
//! ```

mod compliance;
mod coupling;
mod drive;
mod error;
mod estimate;
mod friction;
mod lugre;
mod plant;
mod plant_friction;
mod rotor;
mod stribeck;

pub use compliance::{Compliance, ComplianceParams, LinearSpring, StiffnessSegments};
pub use coupling::ElasticDrive;
pub use drive::{
    check_physical, default_rotor_speed_limit, required_torque, DriveParams,
    PAPER_FRICTION_ENVELOPE, PHYSICAL_RANGES, RATED_INPUT_SPEED,
};
pub use error::ParamError;
pub use friction::{
    Continuation, FrictionBranch, FrictionEval, FrictionModel, FrictionParams, Sense,
    CATALOGUE_REFERENCE_SPEED,
};
pub use lugre::{Lugre, LugreParams, DEFAULT_PRESLIDING_DISPLACEMENT};
pub use plant::{ElasticJoint, JointPlant, JointState, RigidJoint};
pub use plant_friction::{
    check_load_friction, FrictionLaw, FrictionLawKind, PlantFriction, LOAD_FRICTION_MAX,
};
pub use rotor::{rotor_velocity_step, FrictionIntegrator, RotorState};
pub use stribeck::StribeckParams;
