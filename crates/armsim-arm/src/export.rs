//! One joint's compensator out of the simulation: its trained network, bounds, network input,
//! fuzzy table and rule, and gains as [`CompensatorParams`] for `armsim export-compensator` (a
//! Rust const, a C header or armsim-compensator's blob). The firmware side is armsim-compensator
//! and examples/c.

use armsim_compensator::{CompensatorParams, Weights, MAX_HIDDEN};

use crate::model::{ArmJoint, ArmModel};

/// Why a joint's compensator cannot be exported.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    /// No joint of that name.
    #[error("no joint `{joint}` (joints with a drive: {drives})")]
    UnknownJoint {
        /// The name asked for.
        joint: String,
        /// The joints that have one, comma-separated.
        drives: String,
    },
    /// The joint has no network (an ideal joint, or no mode uses one).
    #[error("joint `{joint}` has no trained network to export")]
    NoNetwork {
        /// The joint.
        joint: String,
    },
    /// A parameter is out of the range the compensator accepts.
    #[error("joint `{joint}`: {fault:?} is out of the range armsim-compensator accepts")]
    OutOfRange {
        /// The joint.
        joint: String,
        /// Which parameter.
        fault: armsim_compensator::ParamFault,
    },
}

/// The joint named `joint` if it has a drive (and so a compensator): checked before any network
/// is trained.
pub fn drive_joint<'a>(arm: &'a ArmModel, joint: &str) -> Result<&'a ArmJoint, ExportError> {
    arm.joints
        .iter()
        .find(|jt| jt.name == joint && jt.is_drive())
        .ok_or_else(|| ExportError::UnknownJoint {
            joint: joint.into(),
            drives: arm
                .joints
                .iter()
                .filter(|jt| jt.is_drive())
                .map(|jt| jt.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// The compensator of the joint named `joint`, starting from `gains` (`[+, −]`; 1 before any
/// adaptation), with its networks trained ([`crate::setup::train_networks`]).
pub fn compensator_params(
    arm: &ArmModel,
    joint: &str,
    gains: [f64; 2],
) -> Result<CompensatorParams, ExportError> {
    let jt = drive_joint(arm, joint)?;
    let Some(net) = jt
        .net
        .as_ref()
        .filter(|n| n.hidden_weights.len() <= MAX_HIDDEN)
    else {
        return Err(ExportError::NoNetwork {
            joint: joint.into(),
        });
    };
    let mut weights = Weights {
        hidden: net.hidden_weights.len(),
        hidden_weights: [[0.0; 2]; MAX_HIDDEN],
        hidden_bias: [0.0; MAX_HIDDEN],
        output_weights: [0.0; MAX_HIDDEN],
        output_bias: net.output_bias,
        scaling: net.scaling,
    };
    weights.hidden_weights[..net.hidden_weights.len()].copy_from_slice(&net.hidden_weights);
    weights.hidden_bias[..net.hidden_bias.len()].copy_from_slice(&net.hidden_bias);
    weights.output_weights[..net.output_weights.len()].copy_from_slice(&net.output_weights);
    let spec = &arm.spec;
    let params = CompensatorParams {
        weights,
        bounds: jt.bounds,
        input: arm.settings.network_input,
        table: spec.fuzzy_table(),
        rule: spec.fuzzy_rule,
        hunting_step: spec.fuzzy_hunting_step,
        initial_gain: gains,
    };
    params.check().map_err(|fault| ExportError::OutOfRange {
        joint: joint.into(),
        fault,
    })?;
    Ok(params)
}
