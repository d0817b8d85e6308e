//! `armsim train`: one joint's network from an actuator file (armsim-control's trainer, the paper's
//! operating range), saved as JSON.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{bail, Context, Result};
use armsim_control::train_network;
use armsim_model::ActuatorFile;
use armsim_output::write_atomic;

use crate::bar;

pub fn train(a: TrainArgs, cancel: &AtomicBool) -> Result<()> {
    let TrainArgs {
        actuator,
        out,
        seed,
        force,
    } = a;
    let (actuator, out) = (actuator.as_path(), out.as_path());
    let file = ActuatorFile::load(actuator)?;
    if out.exists() && !force {
        bail!(
            "{} already exists: pass --force to replace it",
            out.display()
        );
    }
    let pb = bar(file.training.epochs as u64, "training");
    let (weights, _) = train_network(
        &file.drive,
        &file.pd_gains(),
        &file.training,
        &file.patterns,
        &armsim_control::OperatingRange::paper(),
        seed,
        |e| {
            pb.set_position(e as u64 + 1);
            !cancel.load(Ordering::Relaxed)
        },
    )
    .with_context(|| actuator.display().to_string())?;
    pb.finish_and_clear();
    if cancel.load(Ordering::Relaxed) {
        bail!("interrupted: {} was not written", out.display());
    }
    write_atomic(out, weights.to_json().as_bytes(), force)?;
    println!(
        "armsim train: wrote {} ({} patterns, accuracy {:.4}, R² {:.4}, ∂NN/∂T at rest {:.3})",
        out.display(),
        weights.accuracy.patterns,
        weights.accuracy.accuracy,
        weights.accuracy.r2,
        weights.dnn_dtorque_at_rest
    );
    Ok(())
}

/// `armsim train`'s arguments.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// The joint's actuator file (TOML: [drive], [drive.friction], [pd], optional [training], [patterns]).
    #[arg(long)]
    pub actuator: PathBuf,
    /// Where to write the weights (JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the training patterns and weights.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Replace an existing weights file.
    #[arg(long)]
    pub force: bool,
}
