//! # armsim-model
//!
//! URDF (through `urdf-rs`) into an immutable, validated [`RobotModel`]: the kinematic tree from the
//! root link (welded to the world at identity), revolute, continuous and prismatic joints, fixed joints
//! merged into their parent body while every link stays addressable, inertias, visuals and collisions
//! with resolved mesh paths; and the per-joint harmonic-drive parameters of `actuators.toml`.
//!
//! Errors name the file, the line (from a light XML pass, since urdf-rs gives none) and the element.
//! `<mimic>` followers are no degree of freedom: each body records the degree of freedom that moves it
//! and the mimic's multiplier and offset ([`BodyJoint`]); a mimic of a joint that is not there is
//! simulated as independent, with a warning; a follower of a locked joint is locked with it.
//! Not supported: xacro (refused with a hint), floating/planar/spherical joints, transmissions and
//! Gazebo tags (ignored).

mod actuators;
mod build;
mod error;
mod joint_file;
mod model;
mod paths;
pub mod robot;
pub mod text_file;
mod xml_check;

pub use actuators::{ActuatorsFile, JointActuator, JointDrive};
pub use build::{load_urdf, parse_urdf, LoadOptions};
pub use error::{Location, ModelError, ModelWarning};
pub use joint_file::{ActuatorFile, ActuatorFileError, PdSpec};
pub use model::{
    Body, BodyJoint, Geometry, Joint, JointKind, Link, MassProperties, MimicJoint, RobotModel,
    Shape,
};
pub use paths::PackagePaths;
pub use text_file::TomlError;

/// The pose type of the model (nalgebra's, f64).
pub type IsometryF64 = nalgebra::Isometry3<f64>;
