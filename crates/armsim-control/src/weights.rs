//! A joint's trained weights (JSON) and the version of the code that trains them. The actuator
//! files themselves are read by `armsim-model`.

use std::path::{Path, PathBuf};

use armsim_actuator::{DriveParams, FrictionLaw};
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
pub const NETWORK_CODE_VERSION: u32 = 29;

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
    /// The friction law its patterns' rotor felt; left out for the drive's own Gomes-Rosa law.
    #[serde(default, skip_serializing_if = "FrictionLaw::is_gomes_rosa")]
    pub friction_law: FrictionLaw,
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
    pub fn from_json(text: &str, path: &Path) -> Result<Self, WeightsError> {
        let w: TrainedWeights = serde_json::from_str(text).map_err(|e| WeightsError::Json {
            path: path.to_path_buf(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        if w.format != WEIGHTS_FORMAT {
            return Err(WeightsError::Format {
                path: path.to_path_buf(),
                found: w.format,
            });
        }
        if !w.network.is_well_formed() {
            return Err(WeightsError::Network {
                path: path.to_path_buf(),
                hidden_weights: w.network.hidden_weights.len(),
                hidden_bias: w.network.hidden_bias.len(),
                output_weights: w.network.output_weights.len(),
            });
        }
        Ok(w)
    }
}

/// Why a weights file could not be used; every variant names the file.
#[derive(Debug, Clone, Error, PartialEq)]
#[non_exhaustive]
pub enum WeightsError {
    /// Not JSON of the schema (serde_json's message ends with the line and column).
    #[error("{path}: {message}")]
    Json {
        /// The file.
        path: PathBuf,
        /// 1-based line (0 where serde_json gave none).
        line: usize,
        /// 1-based column.
        column: usize,
        /// serde_json's message.
        message: String,
    },
    /// Another format's weights.
    #[error("{path}: field `format` = {found:?}: expected {WEIGHTS_FORMAT:?}")]
    Format {
        /// The file.
        path: PathBuf,
        /// Its `format`.
        found: String,
    },
    /// A network of a shape the forward pass cannot run.
    #[error(
        "{path}: field `network`: expected 1 to {max} hidden neurons with as many hidden weights, \
         biases and output weights, every one finite; it has {hidden_weights} hidden weights, \
         {hidden_bias} biases and {output_weights} output weights",
        max = crate::network::MAX_HIDDEN
    )]
    Network {
        /// The file.
        path: PathBuf,
        /// Hidden weights found.
        hidden_weights: usize,
        /// Hidden biases found.
        hidden_bias: usize,
        /// Output weights found.
        output_weights: usize,
    },
}

fn is_paper_range(r: &OperatingRange) -> bool {
    *r == OperatingRange::paper()
}
