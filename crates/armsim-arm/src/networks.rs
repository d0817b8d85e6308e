//! Each arm joint's network: trained in parallel for that joint's drive and PD gains, and cached
//! under a hash of everything it was trained for.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use armsim_control::{train_network_on, TrainedWeights};
use rayon::prelude::*;

use crate::error::SetupError;
use crate::model::{ArmModel, NetworkQuality};

/// Where trained networks are cached: `$ARMSIM_CACHE`, else `$XDG_CACHE_HOME/armsim`, else
/// `~/.cache/armsim`, else none.
pub fn default_cache_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("ARMSIM_CACHE") {
        return Some(PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return Some(PathBuf::from(d).join("armsim"));
    }
    std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/armsim"))
}

/// The file name under which a network trained for `key` is cached: `net-<blake3 of key>.json`.
fn cache_name(key: &serde_json::Value) -> String {
    let hash = blake3::hash(key.to_string().as_bytes());
    format!("net-{}.json", &hash.to_hex()[..32])
}

/// `max NN(0, v)/T_at(v)` over 64 speeds from θ̇_lim to the Gomes-Rosa fit's junction (or 10 θ̇_lim
/// where the fit never peaks), in both senses ([`NetworkQuality::breakaway_ratio`]), with `T_at`
/// the sliding friction of `law`, the law the network was trained on (the fit itself for
/// Gomes-Rosa).
pub fn breakaway_ratio(
    net: &armsim_control::FrictionNet,
    law: &armsim_actuator::PlantFriction,
) -> f64 {
    let friction = &law.gomes_rosa;
    let lo = friction.velocity_limit();
    let hi = if friction.junction_speed().is_finite() {
        friction.junction_speed()
    } else {
        10.0 * lo
    };
    (0..64)
        .flat_map(|i| {
            let v = lo + (hi - lo) * i as f64 / 63.0;
            [v, -v]
        })
        .map(|v| net.predict(0.0, v) / law.sliding(v))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Trains (or loads from `cache`) every drive's network, in parallel, and records how well each
/// fits. Returns per joint whether it came from the cache (false for an ideal joint, which has no
/// network).
///
/// The cache key holds everything that determines the weights: the weights format, the code version
/// of the friction law, the patterns and the trainer ([`armsim_control::NETWORK_CODE_VERSION`]), the
/// drive, the PD gains, the training settings, the pattern protocol and the seed. A cached file is
/// used only if it parses and says it was trained for exactly that drive, PD, protocol and seed.
pub fn train_networks(arm: &mut ArmModel, cache: Option<&Path>) -> Result<Vec<bool>, SetupError> {
    train_networks_until(arm, cache, &AtomicBool::new(false), &|| {})
}

/// [`train_networks`], stopping when `cancel` is set (Ctrl-C): a network in training stops at its
/// next epoch and is neither cached nor used, one not yet begun is not begun, and those finished
/// stay in the cache; the result is then [`SetupError::TrainingInterrupted`]. `on_network` is
/// called as each network is ready (trained or loaded), from the training threads.
pub fn train_networks_until(
    arm: &mut ArmModel,
    cache: Option<&Path>,
    cancel: &AtomicBool,
    on_network: &(dyn Fn() + Sync),
) -> Result<Vec<bool>, SetupError> {
    let spec = &arm.spec;
    let results: Vec<Result<Option<(TrainedWeights, bool)>, SetupError>> = arm
        .joints
        .par_iter()
        .enumerate()
        .map(|(j, joint)| {
            if joint.is_ideal() {
                return Ok(None);
            }
            let seed = spec.seed.wrapping_add(1_000_003 * j as u64);
            let range = joint.operating_range;
            let key = serde_json::json!({
                "range": range,
                "format": armsim_control::WEIGHTS_FORMAT,
                "code_version": armsim_control::NETWORK_CODE_VERSION,
                "drive": joint.training_drive,
                "friction_law": joint.training_law,
                "pd": joint.pd,
                "training": spec.training,
                "patterns": spec.patterns,
                "seed": seed,
            });
            let file = cache.map(|c| c.join(cache_name(&key)));
            if let Some(f) = &file {
                if let Ok(text) = std::fs::read_to_string(f) {
                    if let Ok(w) = TrainedWeights::from_json(&text, f) {
                        let same = w.drive == joint.training_drive
                            && w.friction_law == joint.training_law
                            && w.pd == joint.pd
                            && w.patterns == spec.patterns
                            && w.range == range
                            && w.pattern_seed == seed;
                        if same {
                            on_network();
                            return Ok(Some((w, true)));
                        }
                    }
                }
            }
            if cancel.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let mut cut = false;
            let (w, _) = train_network_on(
                &joint.training_drive,
                &joint.training_law,
                &joint.pd,
                &spec.training,
                &spec.patterns,
                &range,
                seed,
                |_| {
                    cut = cancel.load(Ordering::Relaxed);
                    !cut
                },
            )
            .map_err(|error| SetupError::Training {
                joint: joint.name.clone(),
                error,
            })?;
            if cut {
                return Ok(None);
            }
            on_network();
            if let Some(f) = &file {
                // A cache that cannot be written only costs a retrain next time.
                let _ = armsim_output::write_atomic(f, w.to_json().as_bytes(), true);
            }
            Ok(Some((w, false)))
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        let networks = arm.joints.iter().filter(|j| !j.is_ideal()).count();
        let mut finished = 0;
        for r in results {
            if r?.is_some() {
                finished += 1;
            }
        }
        return Err(SetupError::TrainingInterrupted {
            finished,
            networks,
            kept: cache.is_some(),
        });
    }
    let mut cached = Vec::new();
    for (joint, r) in arm.joints.iter_mut().zip(results) {
        let Some((w, hit)) = r? else {
            cached.push(false);
            continue;
        };
        let trained_on = joint
            .training_law
            .plant(joint.nominal_friction, joint.elastic.rotor_inertia)
            .map_err(|error| SetupError::Training {
                joint: joint.name.clone(),
                error,
            })?;
        joint.network_quality = Some(NetworkQuality {
            accuracy: w.accuracy,
            dnn_dtorque_at_rest: w.dnn_dtorque_at_rest,
            breakaway_ratio: breakaway_ratio(&w.network, &trained_on),
            range: w.range,
            bands: w.bands.clone(),
            from_cache: hit,
        });
        joint.net = Some(w.network);
        cached.push(hit);
    }
    Ok(cached)
}
