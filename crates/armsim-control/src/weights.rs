//! One joint's actuator file (TOML) and its trained weights (JSON).

use std::path::{Path, PathBuf};

use armsim_actuator::{DriveParams, ParamError};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::network::{Accuracy, BandAccuracy, FrictionNet, TrainConfig};
use crate::patterns::{OperatingRange, PatternProtocol};
use crate::pd::PdGains;

/// Version tag written into every weights file.
pub const WEIGHTS_FORMAT: &str = "armsim-friction-net/1";

/// The version of everything that determines a trained network besides its inputs: the friction law
/// (armsim-actuator's friction, rotor step and plants), the pattern generator, the trainer and the
/// random numbers. It is part of every network cache key, so **bump it with any change to that code
/// that can move a weight**; `tests/cache_version.rs` hashes those sources and fails until you do.
pub const NETWORK_CODE_VERSION: u32 = 12;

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

/// Why an actuator or weights file could not be used; every variant names the file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ActuatorFileError {
    /// The file could not be read.
    #[error("{path}: cannot read: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The TOML or JSON did not match the schema (the message gives line, column and key).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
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
        let file: ActuatorFile = toml::from_str(text).map_err(|e| ActuatorFileError::Parse {
            path: path.to_path_buf(),
            message: toml_message(text, &e),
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
        let read = |error| ActuatorFileError::Read {
            path: path.to_path_buf(),
            error,
        };
        // A regular file of at most 256 MiB (the ceiling of every text input), not a device.
        let meta = std::fs::metadata(path).map_err(read)?;
        if !meta.is_file() || meta.len() > 256 << 20 {
            return Err(read(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "expected a regular file of at most 256 MiB (not a folder, a device or a pipe)",
            )));
        }
        let text = std::fs::read_to_string(path).map_err(read)?;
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

/// `line L, column C: message` from a TOML error (the parser's own message, on one line).
pub fn toml_message(text: &str, error: &toml::de::Error) -> String {
    let message = error.message().trim().replace('\n', " ");
    match error.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let line_start = before.rfind('\n').map_or(0, |i| i + 1);
            let column = before.len() - line_start + 1;
            // Where the error is a value (`key = value`), name its key too.
            let key = before[line_start..]
                .trim_end()
                .strip_suffix('=')
                .map(str::trim)
                .filter(|k| !k.is_empty() && !k.contains(['{', ',', '[', '#']));
            match key {
                Some(k) => format!("line {line}, column {column} (`{k}`): {message}"),
                None => format!("line {line}, column {column}: {message}"),
            }
        }
        None => message,
    }
}

/// A trained network with everything needed to know what it was trained for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainedWeights {
    /// Always [`WEIGHTS_FORMAT`].
    pub format: String,
    /// The weights and their scaling.
    pub network: FrictionNet,
    /// The drive whose simulated patterns trained it.
    pub drive: DriveParams,
    /// The PD gains of the closed-loop patterns.
    pub pd: PdGains,
    /// The backpropagation settings.
    pub training: TrainConfig,
    /// The pattern protocol.
    pub patterns: PatternProtocol,
    /// The pattern seed.
    pub pattern_seed: u64,
    /// The operating range the patterns cover (the paper's: the protocol alone, linear input).
    #[serde(default, skip_serializing_if = "is_paper_range")]
    pub range: OperatingRange,
    /// Accuracy on the training patterns.
    pub accuracy: Accuracy,
    /// RMS error per speed band of the drive's friction law.
    #[serde(default)]
    pub bands: Vec<BandAccuracy>,
    /// `∂NN/∂T` at rest (T = 0, θ̇_r = 0).
    pub dnn_dtorque_at_rest: f64,
}

impl TrainedWeights {
    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("weights serialise")
    }

    /// Parses weights JSON, attributing errors to `path`.
    pub fn from_json(text: &str, path: &Path) -> Result<Self, ActuatorFileError> {
        let w: TrainedWeights =
            serde_json::from_str(text).map_err(|e| ActuatorFileError::Parse {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        if w.format != WEIGHTS_FORMAT {
            return Err(ActuatorFileError::Parse {
                path: path.to_path_buf(),
                message: format!(
                    "field `format` = {:?}: expected {WEIGHTS_FORMAT:?}",
                    w.format
                ),
            });
        }
        if !w.network.is_well_formed() {
            return Err(ActuatorFileError::Parse {
                path: path.to_path_buf(),
                message: format!(
                    "field `network`: expected 1 to {} hidden neurons with as many hidden weights, \
                     biases and output weights, every one finite; it has {} hidden weights, {} \
                     biases and {} output weights",
                    crate::network::MAX_HIDDEN,
                    w.network.hidden_weights.len(),
                    w.network.hidden_bias.len(),
                    w.network.output_weights.len()
                ),
            });
        }
        Ok(w)
    }
}

fn is_paper_range(r: &OperatingRange) -> bool {
    *r == OperatingRange::paper()
}
