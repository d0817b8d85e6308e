//! `armsim identify`: a drive's friction from a bench log (plateaus or dynamic), or `--synthesize`
//! a bench log from an actuator file.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use armsim_identify::dynamic::DEFAULT_WINDOW_S;
use armsim_identify::fit::Identified;
use armsim_identify::job::{check_options, identify_log, paper_drive, Found, Method};
use armsim_identify::log::BenchLog;
use armsim_identify::output::write_report;
use armsim_identify::synthesize::{synthesize, Bench};
use armsim_model::ActuatorFile;
use armsim_output::write_atomic;

/// The options of `armsim identify`.
pub struct IdentifyJob<'a> {
    pub log: Option<&'a Path>,
    pub method: &'a str,
    pub drive: Option<&'a Path>,
    pub out: Option<PathBuf>,
    pub report: Option<PathBuf>,
    pub stuck_velocity: Option<f64>,
    pub window: f64,
    pub synthesize: Option<&'a Path>,
    pub bench: Bench,
    pub twist_counts: u64,
    pub force: bool,
}

fn base_file(drive: Option<&Path>) -> Result<ActuatorFile> {
    Ok(match drive {
        Some(p) => ActuatorFile::load(p)?,
        None => paper_drive()?,
    })
}

/// `--synthesize ACTUATOR --out LOG.csv`: a plateau log of the actuator's drive.
fn synthesize_log(a: &IdentifyJob<'_>, actuator: &Path) -> Result<()> {
    let out = synthesis_out(a)?;
    let file = ActuatorFile::load(actuator)?;
    let log = synthesize(&file.drive, &a.bench).with_context(|| actuator.display().to_string())?;
    write_atomic(&out, log.to_csv().as_bytes(), a.force)?;
    println!(
        "armsim identify --synthesize: {} rows ({:.0} s at {} s) from {} -> {} (encoder {} counts/rev, velocity over {} s, torque noise {}%, seed {})",
        log.len(),
        log.time.last().copied().unwrap_or(0.0),
        a.bench.sample_period,
        actuator.display(),
        out.display(),
        a.bench.encoder_counts,
        a.bench.velocity_window,
        100.0 * a.bench.torque_noise,
        a.bench.seed
    );
    Ok(())
}

/// `--synthesize`'s log: `--out`, required, refused where it exists without `--force`.
pub(crate) fn synthesis_out(a: &IdentifyJob<'_>) -> Result<PathBuf> {
    let out = a
        .out
        .clone()
        .context("--synthesize needs --out LOG.csv, the log to write")?;
    fresh_out(a, out)
}

/// The file to write, `--out` or `default`, refused where it exists without `--force`.
pub(crate) fn fresh_out(a: &IdentifyJob<'_>, default: PathBuf) -> Result<PathBuf> {
    let out = a.out.clone().unwrap_or(default);
    if out.exists() && !a.force {
        bail!(
            "{} already exists: pass --force to replace it",
            out.display()
        );
    }
    Ok(out)
}

pub fn identify(a: IdentifyJob<'_>) -> Result<()> {
    if a.method == "locked" {
        return crate::identify_locked::locked(&a);
    }
    if let Some(actuator) = a.synthesize {
        return synthesize_log(&a, actuator);
    }
    let Some(path) = a.log else {
        bail!("give a bench log (`armsim identify LOG.csv`) or `--synthesize ACTUATOR.toml --out LOG.csv`");
    };
    let out = fresh_out(&a, path.with_extension("actuator.toml"))?;
    if let Some(r) = &a.report {
        // Checked before anything is written: a refusal leaves nothing behind.
        if r.exists() && !r.is_dir() {
            bail!(
                "--report {}: that is a file; expected a folder to write report.md and its plots into",
                r.display()
            );
        }
        if r.join("report.md").exists() && !a.force {
            bail!(
                "{} already holds a report: pass --force to replace it",
                r.display()
            );
        }
    }
    let base = base_file(a.drive)?;
    let log = BenchLog::read(path)?;
    let method = match a.method {
        "plateaus" => Method::Plateaus {
            stuck_velocity: a.stuck_velocity,
        },
        "dynamic" => {
            if a.drive.is_none() {
                bail!("--method dynamic needs --drive FILE.toml: I_eq (rotor and link inertia, gear ratio) and θ̇_lim come from it");
            }
            Method::Dynamic { window_s: a.window }
        }
        other => bail!("--method {other}: expected plateaus, dynamic or locked"),
    };
    let id = identify_log(path, &log, &base, method, &out)?;
    write_atomic(&out, id.actuator_toml.as_bytes(), a.force)?;
    match &id.found {
        Found::Plateaus { plateaus, law } => {
            if let Some(r) = &a.report {
                write_report(r, path, plateaus, law, a.force)?;
            }
            print_plateaus(&a, path, &out, plateaus.len(), law)?;
            let laws = armsim_identify::selection::compare(
                plateaus,
                [law.pos.velocity_limit, law.neg.velocity_limit],
            );
            if let Some(best) = laws.first() {
                println!(
                    "  best law by AIC: {} (holdout RMSE {:.4} N·m); {}",
                    best.name,
                    best.holdout_rmse,
                    laws.iter()
                        .skip(1)
                        .map(|c| format!("{} ΔAIC {:+.1}", c.name, c.aic - best.aic))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
        Found::Dynamic(fit) => println!(
            "armsim identify --method dynamic: {} -> {}; residual RMS {:.2e} (+) and {:.2e} (−) N·m over {} and {} samples",
            path.display(),
            out.display(),
            fit.pos.rms,
            fit.neg.rms,
            fit.pos.samples,
            fit.neg.samples
        ),
    }
    Ok(())
}

/// What `--method plateaus` found, as the CLI prints it.
fn print_plateaus(
    a: &IdentifyJob<'_>,
    path: &Path,
    out: &Path,
    count: usize,
    id: &Identified,
) -> Result<()> {
    let f = armsim_actuator::FrictionModel::new(id.params)?;
    println!(
        "armsim identify: {} plateaus of {} -> {}{}",
        count,
        path.display(),
        out.display(),
        a.report
            .as_ref()
            .map(|r| format!(" (report in {})", r.display()))
            .unwrap_or_default()
    );
    for (name, s) in [("+", &id.pos), ("−", &id.neg)] {
        println!(
            "  {name}: f = {:.6} ± {:.1e}, f_v = {:.6} ± {:.1e}, c = {:.6} ± {:.1e} ({} points on the law, {} in the band, RMS {:.1e} N·m)",
            s.dry, s.se[0], s.viscous, s.se[1], s.quadratic, s.se[2], s.points, s.band_points, s.rms
        );
    }
    println!(
        "  θ̇_lim = {:.5} rad/s, f_s* = {:.5} N·m",
        f.velocity_limit(),
        f.stiction_torque()
    );
    Ok(())
}

/// The default differentiator window of the dynamic method \[s\].
pub fn default_window() -> f64 {
    DEFAULT_WINDOW_S
}

/// `armsim identify`'s arguments.
#[derive(Debug, clap::Args)]
pub struct IdentifyArgs {
    /// The log: CSV with t_s, motor_torque_Nm, rotor_velocity_rad_s (rotor_angle_rad optional).
    pub log: Option<PathBuf>,
    /// plateaus or dynamic (friction), or locked (the compliance from a locked-output test: a CSV
    /// with twist_rad, torque_Nm).
    #[arg(long, default_value = "plateaus", value_parser = ["plateaus", "dynamic", "locked"])]
    pub method: String,
    /// The drive (an actuator file): its drive, PD and training go into the output; the
    /// dynamic method takes I_eq and θ̇_lim from it [default: the paper's drive].
    #[arg(long)]
    pub drive: Option<PathBuf>,
    /// The actuator file to write [default: LOG.actuator.toml]; with --synthesize, the log.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write report.md, fig2.png and residuals.png into this folder.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// A plateau slower than this is stuck [rad/s] [default: found from the gap in the speeds].
    #[arg(long)]
    pub stuck_velocity: Option<f64>,
    /// The dynamic method's differentiator window [s].
    #[arg(long, default_value_t = crate::identify_cmd::default_window())]
    pub window: f64,
    /// Write a plateau log from this actuator file instead (the simulator, rigid load); with
    /// --method locked, a locked test from this compliance table (the keys of
    /// [joints.NAME.compliance], the three segments given).
    #[arg(long)]
    pub synthesize: Option<PathBuf>,
    /// --synthesize: encoder counts per rotor revolution.
    #[arg(long, default_value_t = 4096)]
    pub encoder_counts: u32,
    /// --synthesize: torque noise, standard deviation as a fraction of the level.
    #[arg(long, default_value_t = 0.01)]
    pub torque_noise: f64,
    /// --synthesize: the noise's seed.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// --synthesize: levels per sense beyond the fit's junction (to identify the continuation's
    /// high-speed slope; each is held 20 of its slow time constants).
    #[arg(long, default_value_t = 0)]
    pub high_speed_levels: usize,
    /// --synthesize --method locked: counts per revolution of the twist's encoder.
    #[arg(long, default_value_t = 1 << 22)]
    pub twist_counts: u64,
    /// Replace existing outputs.
    #[arg(long)]
    pub force: bool,
}

/// `armsim identify`: the arguments checked, then [`identify`].
pub fn identify_cmd(a: IdentifyArgs) -> Result<()> {
    let IdentifyArgs {
        log,
        method,
        drive,
        out,
        report,
        stuck_velocity,
        window,
        synthesize,
        encoder_counts,
        torque_noise,
        seed,
        high_speed_levels,
        twist_counts,
        force,
    } = a;
    if !(16..=1 << 32).contains(&twist_counts) {
        bail!("--twist-counts {twist_counts}: expected 16 to 2^32 counts a revolution");
    }
    let bench = armsim_identify::synthesize::Bench {
        encoder_counts,
        torque_noise,
        seed,
        high_speed_levels,
        ..Default::default()
    };
    if let Err(b) = check_options(window, stuck_velocity, &bench) {
        bail!(
            "--{} {}: expected {}",
            b.option.replace('_', "-"),
            b.value,
            b.expected
        );
    }
    identify(IdentifyJob {
        log: log.as_deref(),
        method: &method,
        drive: drive.as_deref(),
        out,
        report,
        stuck_velocity,
        window,
        synthesize: synthesize.as_deref(),
        bench,
        twist_counts,
        force,
    })
}
