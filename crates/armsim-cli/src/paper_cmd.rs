//! `armsim paper`: the paper's single-joint reproduction (armsim-paper) with a progress bar, written
//! into a staged folder.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{bail, Result};
use armsim_model::ActuatorFile;
use armsim_output::StagedDir;
use armsim_paper::report::write_paper_output;
use armsim_paper::{run_paper, PaperError, PaperScenario};

use crate::{bar, timestamp};

pub fn paper(a: PaperArgs, cancel: &AtomicBool) -> Result<()> {
    let PaperArgs {
        out,
        seed,
        force,
        actuator,
    } = a;
    let mut scenario = PaperScenario::default();
    if let Some(path) = actuator.as_deref() {
        scenario = scenario.with_actuator(&ActuatorFile::load(path)?);
    }
    let out = out.unwrap_or_else(|| PathBuf::from(format!("runs/paper-{}", timestamp())));
    let staged = StagedDir::create(&out, force)?;
    let start = Instant::now();
    let pb = bar(1, "training the network");
    let output = run_paper(&scenario, seed, cancel, &|done, total, what| {
        if total > 0 {
            pb.set_length(total as u64);
            pb.set_position(done as u64);
            pb.set_message(what.chars().take(40).collect::<String>());
        } else {
            pb.set_message(what.to_string());
            pb.tick();
        }
    });
    pb.finish_and_clear();
    let output = match output {
        Ok(o) => o,
        Err(PaperError::Interrupted) => {
            bail!(
                "interrupted: nothing was written, {} is unchanged",
                out.display()
            )
        }
        Err(e) => return Err(e.into()),
    };
    write_paper_output(
        &output,
        &scenario,
        seed,
        start.elapsed().as_secs_f64(),
        &staged,
    )?;
    let dir = staged.commit()?;
    let r = &output.results;
    let c = &r.steady_state_error_deg;
    println!("armsim paper: wrote {}", dir.display());
    println!(
        "  network: accuracy {:.4}, R² {:.4}, ∂NN/∂T at rest {:.3}",
        r.nn.accuracy, r.nn.r2, r.nn.dnn_dtorque_at_rest
    );
    println!("  e_ss [deg]               pos       neg");
    for (name, v) in [
        ("no compensation", c.no_compensation),
        ("nn, nominal", c.nn_nominal),
        ("nn, +20% friction, g=1", c.nn_friction_plus20_g1),
        ("nn x fuzzy, final", c.fuzzy_final),
    ] {
        println!("  {name:<22} {:>8.4}  {:>8.4}", v.pos, v.neg);
    }
    println!(
        "  fuzzy gain: {:.4} (pos), {:.4} (neg); zero-error gain {:.4} / {:.4}; {:.1} s",
        r.fuzzy.pos.gain.last().unwrap_or(&f64::NAN),
        r.fuzzy.neg.gain.last().unwrap_or(&f64::NAN),
        r.zero_error_gain.pos,
        r.zero_error_gain.neg,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `armsim paper`'s arguments.
#[derive(Debug, clap::Args)]
pub struct PaperArgs {
    /// Output directory [default: runs/paper-<timestamp>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of the training patterns and weights.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Replace an existing output directory.
    #[arg(long)]
    pub force: bool,
    /// Run the scenario on this joint instead of the paper's (same format as `train --actuator`).
    #[arg(long)]
    pub actuator: Option<PathBuf>,
}
