//! `armsim identify`: the paper's §3 as a command. A drive's friction law (Eq. 3 per sense, θ̇_lim,
//! and from them f_s*, f_lim and the slip slopes of Eqs. 5-7) fitted from a bench log, and the log
//! itself synthesized from any actuator file to rehearse the protocol.
//!
//! - [`log`]: the CSV a bench writes (`t_s`, `motor_torque_Nm`, `rotor_velocity_rad_s`, optionally
//!   `rotor_angle_rad`).
//! - [`plateaus`]: segments of constant commanded torque and their stationary parts.
//! - [`fit`]: least squares with standard errors; Eq. 3 per sense; θ̇_lim and the breakaway.
//! - [`dynamic`]: Eq. 2 on any excitation, `T_at = T_m − I_eq θ̈_r`.
//! - [`selection`]: which friction law (Gomes-Rosa, Coulomb + viscous, Stribeck) fits the plateaus best.
//! - [`synthesize`]: a plateau log from the simulator, with an encoder and torque noise.
//! - [`output`]: the identified actuator file and the report.
//! - [`curves`]: a drive's model curves (torque against twist, kinematic error, friction per law).
//! - [`locked`]: the compliance (K1/K2/K3, T1/T2, hysteresis, lost motion) from a locked-output test.
//! - [`job`]: one identification as the CLI and Python run it (options, method, load-back check).
//!
//! It is **not** a general system-identification toolbox: it fits the one law armsim simulates.

pub mod curves;
pub mod dynamic;
pub mod fit;
pub mod job;
pub mod locked;
pub mod log;
pub mod output;
pub mod plateaus;
pub mod selection;
pub mod synthesize;

use std::path::PathBuf;

/// Why identification stopped; every variant names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    /// The log is malformed at a line.
    #[error("{}{}: {message}", path.display(), if *line > 0 { format!(":{line}") } else { String::new() })]
    Log {
        /// The log.
        path: PathBuf,
        /// 1-based line (1 is the header; 0: the file as a whole).
        line: usize,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The log cannot give what the fit needs.
    #[error("{path}: {message}")]
    Insufficient {
        /// The log.
        path: PathBuf,
        /// What is missing, and what the protocol must add.
        message: String,
    },
    /// An actuator file (`--drive`, or the one synthesized from).
    #[error(transparent)]
    Actuator(#[from] armsim_model::ActuatorFileError),
    /// The identified parameters do not make a valid law.
    #[error("{path}: the identified friction is not a valid law: {message}")]
    Invalid {
        /// The log.
        path: PathBuf,
        /// The validation's message.
        message: String,
    },
    /// The identified actuator file does not load back as `armsim train` reads it.
    #[error("the identified file does not load back: {source}")]
    LoadBack {
        /// Why it does not.
        source: Box<armsim_model::ActuatorFileError>,
    },
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] armsim_output::OutputError),
    /// The drive's parameters are not physical.
    #[error(transparent)]
    Param(#[from] armsim_actuator::ParamError),
    /// The work or memory asked for is over a ceiling (docs/reference/limits.md).
    #[error(transparent)]
    Ceiling(#[from] armsim_output::limits::Ceiling),
}
