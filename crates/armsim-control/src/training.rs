//! Offline training of one joint's network (paper §§4-5): simulate the joint's patterns, train the
//! 2-4-1 network by backpropagation with momentum, and measure it. Called by the paper reproduction
//! and by every arm joint.

use armsim_actuator::{DriveParams, FrictionLaw, ParamError};

use crate::network::{accuracy, band_accuracy, train, TrainConfig};
use crate::patterns::{
    all_patterns, generate_patterns_on, OperatingRange, PatternProtocol, PatternSet,
};
use crate::pd::PdGains;
use crate::weights::{TrainedWeights, WEIGHTS_FORMAT};

/// Trains a network for `drive` under `pd` on patterns simulated with `protocol`, `range` and `seed`.
///
/// The backpropagation seed is `training.seed ^ seed.rotate_left(17)`, so each joint of an arm (each
/// with its own pattern seed) gets its own initial weights. `on_epoch(epoch)` is called after each
/// epoch; returning false stops early. Returns the weights with their provenance, their accuracy on
/// the training patterns and `∂NN/∂T` at rest, and the pattern sets by experiment. The patterns are
/// simulated on the drive's Gomes-Rosa law: [`train_network_on`] with [`FrictionLaw::default`].
#[allow(clippy::too_many_arguments)] // what the weights are trained for, each recorded with them
pub fn train_network(
    drive: &DriveParams,
    pd: &PdGains,
    training: &TrainConfig,
    protocol: &PatternProtocol,
    range: &OperatingRange,
    seed: u64,
    on_epoch: impl FnMut(usize) -> bool,
) -> Result<(TrainedWeights, Vec<PatternSet>), ParamError> {
    let law = FrictionLaw::default();
    train_network_on(drive, &law, pd, training, protocol, range, seed, on_epoch)
}

/// [`train_network`] on patterns whose rotor feels the friction law `law`
/// ([`crate::generate_patterns_on`]); the weights record it.
#[allow(clippy::too_many_arguments)] // what the weights are trained for, each recorded with them
pub fn train_network_on(
    drive: &DriveParams,
    law: &FrictionLaw,
    pd: &PdGains,
    training: &TrainConfig,
    protocol: &PatternProtocol,
    range: &OperatingRange,
    seed: u64,
    on_epoch: impl FnMut(usize) -> bool,
) -> Result<(TrainedWeights, Vec<PatternSet>), ParamError> {
    let sets = generate_patterns_on(drive, law, pd, protocol, range, seed)?;
    let patterns = all_patterns(&sets);
    let mut config = *training;
    config.seed = training.seed ^ seed.rotate_left(17);
    let net = train(&patterns, &config, &range.shape(), on_epoch);
    let acc = accuracy(&net, &patterns);
    let bands = band_accuracy(&net, &patterns, &drive.friction_model()?);
    let weights = TrainedWeights {
        format: WEIGHTS_FORMAT.into(),
        dnn_dtorque_at_rest: net.torque_derivative(0.0, 0.0),
        network: net,
        drive: *drive,
        friction_law: *law,
        pd: *pd,
        training: config,
        patterns: *protocol,
        pattern_seed: seed,
        range: *range,
        accuracy: acc,
        bands,
    };
    Ok((weights, sets))
}
