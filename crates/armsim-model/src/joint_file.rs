//! One joint's actuator file (`assets/actuators/paper.toml`): `[drive]` with `[drive.friction]`,
//! `[pd]`, and optionally `[training]` and `[patterns]`, for `armsim paper`, `train` and
//! `identify`. The arm's `actuators.toml` (every joint by name) is [`crate::ActuatorsFile`]; both
//! are read by [`crate::text_file`].

use std::path::{Path, PathBuf};

use armsim_actuator::{DriveParams, ParamError};
use armsim_control::{PatternProtocol, PdGains, TrainConfig};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::text_file::{parse_toml, read_text_file, TextFileError, TomlError};

/// PD gains as written in a file; `kd` defaults to the critically damped rigid value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdSpec {
    /// Proportional gain \[rotor N·m per link rad\]. Required.
    pub kp: f64,
    /// Derivative gain \[rotor N·m per link rad/s\]. Default `2 √(Kp · I_eq · n)`.
    pub kd: Option<f64>,
}

/// A single joint's actuator file: `[drive]` (with `[drive.friction]`), `[pd]`, and optionally
/// `[training]` and `[patterns]` to override the network's training settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorFile {
    /// The harmonic drive.
    pub drive: DriveParams,
    /// PD gains of the joint (used by the closed-loop training patterns).
    pub pd: PdSpec,
    /// Backpropagation settings. Default: [`TrainConfig::default`].
    #[serde(default)]
    pub training: TrainConfig,
    /// Pattern protocol. Default: [`PatternProtocol::default`].
    #[serde(default)]
    pub patterns: PatternProtocol,
}

/// Why a single joint's actuator file could not be used; every variant names the file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ActuatorFileError {
    /// The file could not be read.
    #[error("{path}: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        error: TextFileError,
    },
    /// The TOML did not match the schema.
    #[error("{path}: {error}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Line, column, key and the parser's message.
        error: TomlError,
    },
    /// A parameter is not physical.
    #[error("{path}: {error}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The offending field.
        error: ParamError,
    },
}

impl ActuatorFile {
    /// Parses and validates `text`, attributing errors to `path`.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ActuatorFileError> {
        let file: ActuatorFile = parse_toml(text).map_err(|error| ActuatorFileError::Parse {
            path: path.to_path_buf(),
            error,
        })?;
        file.validate()
            .map_err(|error| ActuatorFileError::Invalid {
                path: path.to_path_buf(),
                error,
            })?;
        Ok(file)
    }

    /// Reads, parses and validates the file at `path`.
    pub fn load(path: &Path) -> Result<Self, ActuatorFileError> {
        let text = read_text_file(path).map_err(|error| ActuatorFileError::Read {
            path: path.to_path_buf(),
            error,
        })?;
        Self::parse(&text, path)
    }

    /// Checks the drive, the gains and the training settings.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.drive.validate("drive.")?;
        if !(self.pd.kp.is_finite() && self.pd.kp > 0.0) {
            return Err(ParamError::new(
                "pd.kp",
                self.pd.kp,
                "a finite positive gain",
            ));
        }
        if let Some(kd) = self.pd.kd {
            if !(kd.is_finite() && kd >= 0.0) {
                return Err(ParamError::new("pd.kd", kd, "a finite gain ≥ 0"));
            }
        }
        let need = armsim_actuator::required_torque(0.0, self.drive.friction.scale);
        if self.drive.torque_limit < need {
            return Err(ParamError::new(
                "drive.torque_limit",
                self.drive.torque_limit,
                format!(
                    "at least {need:.3} N·m to move against the friction (0.44 N·m × friction.scale {}, the sizing rule)",
                    self.drive.friction.scale
                ),
            ));
        }
        self.training.validate("training.")?;
        self.patterns.validate("patterns.")?;
        Ok(())
    }

    /// The PD gains with `kd` filled in.
    pub fn pd_gains(&self) -> PdGains {
        PdGains::for_drive(self.pd.kp, self.pd.kd, &self.drive)
    }
}
