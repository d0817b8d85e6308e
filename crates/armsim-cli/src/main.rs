//! `armsim`: the command-line program. Errors are reported with `anyhow` at this edge only.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use armsim_control::train_network;
use armsim_control::ActuatorFile;
use armsim_output::{write_atomic, StagedDir};
use armsim_paper::report::write_paper_output;
use armsim_paper::{run_paper, PaperError, PaperScenario};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

mod bench;
#[cfg(test)]
mod doc_check;
mod dynamics_cmd;
mod identify_cmd;
mod inspect;
mod render_cmd;
mod robot_args;
mod robot_cmd;
mod run_cmd;
mod sweep_cmd;

/// armsim: robot manipulator joints with harmonic drives and neuro-fuzzy friction compensation.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Reproduce the paper on one joint (rigid and elastic): results.json, CSV, plots, report.md.
    Paper {
        /// Output directory [default: runs/paper-<timestamp>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Seed of the training patterns and weights.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Replace an existing output directory.
        #[arg(long)]
        force: bool,
        /// Run the scenario on this joint instead of the paper's (same format as `train --actuator`).
        #[arg(long)]
        actuator: Option<PathBuf>,
    },
    /// Run an arm experiment (default: the bundled one on the UR5): CSV, summary.json, plots, report.md.
    Run {
        /// The experiment spec (TOML) [default: assets/experiments/default.toml, built in].
        spec: Option<PathBuf>,
        /// Output directory [default: runs/run-<timestamp>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override the spec's engine.
        #[arg(long, value_parser = ["rapier", "featherstone"])]
        engine: Option<String>,
        /// Replace an existing output directory.
        #[arg(long)]
        force: bool,
    },
    /// Render a robot at one pose to PNG, headless (no window, no GPU needed).
    Snapshot {
        /// A URDF or a robot folder (its locked joints merged) [default: robots/ur5/robot.urdf].
        urdf: Option<PathBuf>,
        /// A joint angle, NAME=RAD (repeatable; other joints at 0).
        #[arg(long = "q", value_parser = render_cmd::parse_joint_value, allow_hyphen_values = true)]
        q: Vec<(String, f64)>,
        /// Where `package://NAME` is (repeatable): NAME=DIR.
        #[arg(long = "package-path", value_parser = robot_args::parse_package_path)]
        package_path: Vec<(String, PathBuf)>,
        /// Image size, WIDTHxHEIGHT [px].
        #[arg(long, default_value = "1280x720")]
        size: String,
        #[command(flatten)]
        camera: render_cmd::CameraArgs,
        /// The PNG to write.
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing file.
        #[arg(long)]
        force: bool,
    },
    /// Render a recorded run (a directory `armsim run` wrote) to an MP4 video, headless.
    Render {
        /// The run directory.
        run_dir: PathBuf,
        /// The MP4 to write [default: RUN_DIR/video.mp4; none with only --frames].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Frames per second.
        #[arg(long, default_value_t = 30.0)]
        fps: f64,
        /// Frame size, WIDTHxHEIGHT [px], even sides.
        #[arg(long, default_value = "1280x720")]
        size: String,
        /// The compensation mode whose repetition is shown.
        #[arg(long, default_value = "nn_fuzzy")]
        mode: String,
        /// The repetition (1-based) [default: the last].
        #[arg(long)]
        repetition: Option<usize>,
        /// openh264 (built in) or ffmpeg (from PATH).
        #[arg(long, default_value = "openh264")]
        encoder: String,
        /// Also write every frame as PNG into this folder.
        #[arg(long)]
        frames: Option<PathBuf>,
        /// Playback speed (2: twice as fast).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// The robot's URDF or robot folder [default: the `robot` of RUN_DIR/spec.toml].
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Where `package://NAME` is (repeatable): NAME=DIR.
        #[arg(long = "package-path", value_parser = robot_args::parse_package_path)]
        package_path: Vec<(String, PathBuf)>,
        #[command(flatten)]
        camera: render_cmd::CameraArgs,
        /// No caption (time, mode, repetition) in the frames.
        #[arg(long)]
        no_overlay: bool,
        /// No strip chart of the joints' tracking errors.
        #[arg(long)]
        no_chart: bool,
        /// No translucent reference arm (q_ref) over the arm.
        #[arg(long)]
        no_ghost: bool,
        /// No trail of the end effector's last 3 s.
        #[arg(long)]
        no_trail: bool,
        /// Modes side by side, synchronised, e.g. none,nn_fuzzy (2 to 4; --mode is not used).
        #[arg(long)]
        compare: Option<String>,
        /// Replace an existing video.
        #[arg(long)]
        force: bool,
    },
    /// Show a URDF's tree, joints, masses and warnings.
    Inspect {
        /// The URDF.
        urdf: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Where `package://NAME` is (repeatable): NAME=DIR.
        #[arg(long = "package-path", value_parser = robot_args::parse_package_path)]
        package_path: Vec<(String, PathBuf)>,
    },
    /// Rigid-body dynamics of a URDF at given states (FK, Jacobian, RNEA, CRBA, ABA, energies) as JSON.
    Dynamics {
        /// The URDF.
        urdf: PathBuf,
        /// States: {"joint_names": [...], "states": [{"q", "qd", "qdd", "tau"}]}.
        #[arg(long)]
        states: PathBuf,
        /// End-effector link [default: the last link of the longest chain].
        #[arg(long)]
        ee: Option<String>,
        /// Where `package://NAME` is (repeatable): NAME=DIR.
        #[arg(long = "package-path", value_parser = robot_args::parse_package_path)]
        package_path: Vec<(String, PathBuf)>,
        /// Gravity in the world frame, X,Y,Z [m/s²].
        #[arg(long, value_parser = robot_args::parse_vec3, default_value = "0,0,-9.81", allow_hyphen_values = true)]
        gravity: [f64; 3],
        /// Write the JSON here (atomically) instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an existing --out file.
        #[arg(long)]
        force: bool,
    },
    /// Robustness sweeps: run an experiment over friction drift, damping, stiffness, payload, seeds
    /// and dead band, here (`armsim sweep SPEC`) or sharded for a cluster (`plan`, `run`, `merge`).
    #[command(args_conflicts_with_subcommands = true)]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepCommand>,
        /// The sweep spec (an experiment spec with a [sweep] table): plan it in one shard, run
        /// every point on this machine, merge. Rerun the same command to resume.
        spec: Option<PathBuf>,
        /// The sweep folder [default: runs/sweep-<spec name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace a folder that holds another sweep (its points are removed).
        #[arg(long)]
        force: bool,
        /// Threads [default: one per core].
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Fit a drive's friction from a bench log (the paper's §3): plateaus of constant torque
    /// (default) or any excitation (--method dynamic); or --synthesize a plateau log from an
    /// actuator file to rehearse the protocol.
    Identify {
        /// The log: CSV with t_s, motor_torque_Nm, rotor_velocity_rad_s (rotor_angle_rad optional).
        log: Option<PathBuf>,
        /// plateaus or dynamic.
        #[arg(long, default_value = "plateaus", value_parser = ["plateaus", "dynamic"])]
        method: String,
        /// The drive (an actuator file): its drive, PD and training go into the output; the
        /// dynamic method takes I_eq and θ̇_lim from it [default: the paper's drive].
        #[arg(long)]
        drive: Option<PathBuf>,
        /// The actuator file to write [default: LOG.actuator.toml]; with --synthesize, the log.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write report.md, fig2.png and residuals.png into this folder.
        #[arg(long)]
        report: Option<PathBuf>,
        /// A plateau slower than this is stuck [rad/s] [default: found from the gap in the speeds].
        #[arg(long)]
        stuck_velocity: Option<f64>,
        /// The dynamic method's differentiator window [s].
        #[arg(long, default_value_t = identify_cmd::default_window())]
        window: f64,
        /// Write a plateau log from this actuator file instead (the simulator, rigid load).
        #[arg(long)]
        synthesize: Option<PathBuf>,
        /// --synthesize: encoder counts per rotor revolution.
        #[arg(long, default_value_t = 4096)]
        encoder_counts: u32,
        /// --synthesize: torque noise, standard deviation as a fraction of the level.
        #[arg(long, default_value_t = 0.01)]
        torque_noise: f64,
        /// --synthesize: the noise's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// --synthesize: levels per sense beyond the fit's junction (to identify the continuation's
        /// high-speed slope; each is held 20 of its slow time constants).
        #[arg(long, default_value_t = 0)]
        high_speed_levels: usize,
        /// Replace existing outputs.
        #[arg(long)]
        force: bool,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// Bring your own robot: size its drives from its URDF, check them.
    Robot {
        #[command(subcommand)]
        what: RobotCommand,
    },
    /// Train one joint's network from an actuator file and save the weights as JSON.
    Train {
        /// The joint's actuator file (TOML: [drive], [drive.friction], [pd], optional [training], [patterns]).
        #[arg(long)]
        actuator: PathBuf,
        /// Where to write the weights (JSON).
        #[arg(long)]
        out: PathBuf,
        /// Seed of the training patterns and weights.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Replace an existing weights file.
        #[arg(long)]
        force: bool,
    },
}

#[derive(Debug, Subcommand)]
enum SweepCommand {
    /// Plan a sweep in K shards: write DIR/manifest.json (the points and their shards).
    Plan {
        /// The sweep spec.
        spec: PathBuf,
        /// The number of shards (point i goes to shard i mod K).
        #[arg(long, default_value_t = 1)]
        shards: usize,
        /// The sweep folder.
        #[arg(long)]
        out: PathBuf,
        /// Replace a folder that holds another sweep (its points are removed).
        #[arg(long)]
        force: bool,
    },
    /// Run one shard's points that have no result yet (idempotent).
    Run {
        /// The sweep folder.
        dir: PathBuf,
        /// The shard [default: $SLURM_ARRAY_TASK_ID, else $JOB_COMPLETION_INDEX].
        #[arg(long)]
        shard: Option<usize>,
        /// Threads [default: one per core].
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Collect the points: results.jsonl, results.csv, seed_quantiles.csv, report.md, plots/.
    /// Names missing points and the commands that rerun them.
    Merge {
        /// The sweep folder.
        dir: PathBuf,
        /// Merge even with points missing (the report names them).
        #[arg(long)]
        partial: bool,
    },
    /// Points done per shard.
    Status {
        /// The sweep folder.
        dir: PathBuf,
        /// Print only the number of shards (for job scripts).
        #[arg(long)]
        shards: bool,
    },
}

#[derive(Debug, Subcommand)]
enum RobotCommand {
    /// Write a robot folder for a URDF (never copied): actuators.toml sized from the URDF,
    /// experiment.toml, README.md; prismatic joints locked (and what mimics them), a mimic of a
    /// drive coupled to it.
    Init {
        /// The URDF.
        urdf: PathBuf,
        /// Where `package://NAME` is (repeatable): NAME=DIR.
        #[arg(long = "package-path", value_parser = robot_args::parse_package_path)]
        package_path: Vec<(String, PathBuf)>,
        /// The robot folder to write [default: ./<robot name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Gear ratio of every drive.
        #[arg(long, default_value_t = 100.0)]
        gear_ratio: f64,
        /// A joint's effort limit where the URDF has none (repeatable): NAME=N·m, link side.
        #[arg(long, value_parser = robot_cmd::parse_named_value)]
        effort: Vec<(String, f64)>,
        /// A joint's velocity limit where the URDF has none (repeatable): NAME=RAD_PER_S.
        #[arg(long, value_parser = robot_cmd::parse_named_value)]
        velocity: Vec<(String, f64)>,
        /// Replace an existing folder.
        #[arg(long)]
        force: bool,
    },
    /// Check a robot folder's drives: gravity load against the torque limit, torsion modes against
    /// the step, friction size, the networks' expected range. Exits non-zero on a drive that cannot
    /// hold its load.
    Check {
        /// A robot folder, or a URDF with --actuators.
        robot: PathBuf,
        /// The actuators file [default: the folder's actuators.toml].
        #[arg(long)]
        actuators: Option<PathBuf>,
        /// Where `package://NAME` is (repeatable): NAME=DIR.
        #[arg(long = "package-path", value_parser = robot_args::parse_package_path)]
        package_path: Vec<(String, PathBuf)>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Subcommand)]
enum BenchCommand {
    /// Physics steps per second and real-time factor of an experiment's robot, both engines, with and
    /// without compensation (one repetition each).
    Sim {
        /// The experiment spec [default: the built-in default experiment].
        spec: Option<PathBuf>,
        /// Print JSON only.
        #[arg(long)]
        json: bool,
    },
    /// Frames per second of the headless renderer (render only; render + H.264 encode) at
    /// 640x480 and 1280x720, for the default look and cheaper ones. "4x MSAA" is the post-process
    /// smoothing pass on adapters without MSAA (wgpu's GL).
    Render {
        /// The URDF [default: robots/ur5/robot.urdf].
        urdf: Option<PathBuf>,
        /// Frames per case.
        #[arg(long, default_value_t = 150)]
        frames: usize,
        /// Print JSON only.
        #[arg(long)]
        json: bool,
    },
    /// Soak: one nn_fuzzy repetition of the default robot holding for a long time (default an hour
    /// of simulated time) with its CSV streamed to a temporary folder; reports the peak memory
    /// (VmHWM) and the real-time factor over the first and the last tenth of the run.
    Soak {
        /// Simulated time \[s\].
        #[arg(long, default_value_t = 3600.0)]
        seconds: f64,
        /// `rapier` or `featherstone`.
        #[arg(long, default_value = "featherstone", value_parser = ["rapier", "featherstone"])]
        engine: String,
        /// Print JSON only.
        #[arg(long)]
        json: bool,
    },
    /// Sweep points per second with 1 and with 2 threads, on the same points one after the other
    /// (networks trained before the clock starts); checks that both give identical results.
    Sweep {
        /// The sweep spec [default: assets/sweeps/bench.toml, built in].
        spec: Option<PathBuf>,
        /// Print JSON only.
        #[arg(long)]
        json: bool,
    },
    /// Nanoseconds per call of FK, RNEA, gravity, CRBA and ABA.
    Dynamics {
        /// The URDF [default: robots/ur5/robot.urdf].
        urdf: Option<PathBuf>,
        /// Print JSON only.
        #[arg(long)]
        json: bool,
    },
}

/// Mesa's Wayland probe prints "error: XDG_RUNTIME_DIR is invalid or not set" on a headless machine
/// where the variable is unset. armsim never uses a display, so before any thread starts it points
/// the variable at a private folder (0700, under the temporary directory) when it is unset; the probe
/// then finds no display and says nothing.
fn quiet_headless_probe() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|v| !v.is_empty()) {
        return;
    }
    let tmp = std::env::temp_dir();
    remove_stale_runtime_dirs(&tmp);
    let dir = tmp.join(format!("armsim-runtime-{}", std::process::id()));
    #[cfg(unix)]
    let made = {
        use std::os::unix::fs::DirBuilderExt;
        std::fs::DirBuilder::new().mode(0o700).create(&dir).is_ok()
    };
    #[cfg(not(unix))]
    let made = std::fs::create_dir(&dir).is_ok();
    if made {
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
        let _ = RUNTIME_DIR_PATH.set(dir);
    }
}

/// Removes the runtime folders (`armsim-runtime-PID` in `tmp`) of armsim processes that are gone
/// without removing theirs (killed by SIGKILL, say): on Linux, those whose PID has no `/proc` entry.
/// Only empty folders are removed, and another user's cannot be (the temporary directory is sticky).
fn remove_stale_runtime_dirs(tmp: &std::path::Path) {
    if !cfg!(target_os = "linux") {
        return;
    }
    let Ok(entries) = std::fs::read_dir(tmp) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix("armsim-runtime-"))
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !std::path::Path::new(&format!("/proc/{pid}")).exists() {
            // `remove_dir` refuses a folder that is not empty.
            let _ = std::fs::remove_dir(entry.path());
        }
    }
}

/// The private runtime folder made by [`quiet_headless_probe`], removed at exit.
static RUNTIME_DIR_PATH: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();

fn main() {
    // Arguments first: `--help`, `--version` and a bad argument exit inside the parser, which
    // would leave the runtime folder behind (it starts no thread, so the probe still comes first).
    let cli = Cli::parse();
    quiet_headless_probe();
    let result = run(cli);
    if let Some(dir) = RUNTIME_DIR_PATH.get() {
        let _ = std::fs::remove_dir_all(dir);
    }
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> Result<()> {
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let cancel = cancel.clone();
        // A second Ctrl-C after the first is ignored here; the work stops at the next check.
        let _ = ctrlc::set_handler(move || cancel.store(true, Ordering::SeqCst));
    }
    match cli.command {
        Command::Paper {
            out,
            seed,
            force,
            actuator,
        } => paper(out, seed, force, actuator.as_deref(), &cancel),
        Command::Run {
            spec,
            out,
            engine,
            force,
        } => run_cmd::run(spec.as_deref(), out, engine.as_deref(), force, &cancel),
        Command::Snapshot {
            urdf,
            q,
            package_path,
            size,
            camera,
            out,
            force,
        } => render_cmd::snapshot(
            &urdf.unwrap_or_else(robot_args::default_urdf),
            &package_path,
            &q,
            &size,
            &camera,
            &out,
            force,
        ),
        Command::Render {
            run_dir,
            out,
            fps,
            size,
            mode,
            repetition,
            encoder,
            frames,
            speed,
            urdf,
            package_path,
            camera,
            no_overlay,
            no_chart,
            no_ghost,
            no_trail,
            compare,
            force,
        } => render_cmd::render(
            render_cmd::RenderArgs {
                run_dir: &run_dir,
                out,
                fps,
                size: &size,
                mode: &mode,
                repetition,
                encoder: &encoder,
                frames,
                speed,
                urdf,
                package_path: &package_path,
                camera: &camera,
                overlay: !no_overlay,
                no_chart,
                no_ghost,
                no_trail,
                compare: compare.as_deref(),
                force,
            },
            &cancel,
        ),
        Command::Inspect {
            urdf,
            json,
            package_path,
        } => inspect::inspect_cmd(&urdf, json, &package_path),
        Command::Dynamics {
            urdf,
            states,
            ee,
            package_path,
            gravity,
            out,
            force,
        } => dynamics_cmd::dynamics_cmd(
            &urdf,
            &states,
            ee.as_deref(),
            &package_path,
            gravity,
            out,
            force,
        ),
        Command::Robot {
            what:
                RobotCommand::Init {
                    urdf,
                    package_path,
                    out,
                    gear_ratio,
                    effort,
                    velocity,
                    force,
                },
        } => robot_cmd::init(robot_cmd::InitArgs {
            urdf: &urdf,
            package_path: &package_path,
            out,
            gear_ratio,
            effort: &effort,
            velocity: &velocity,
            force,
        }),
        Command::Robot {
            what:
                RobotCommand::Check {
                    robot,
                    actuators,
                    package_path,
                    json,
                },
        } => robot_cmd::check(&robot, actuators.as_deref(), &package_path, json),
        Command::Bench {
            what: BenchCommand::Sim { spec, json },
        } => bench::sim_cmd(spec.as_deref(), json),
        Command::Bench {
            what: BenchCommand::Render { urdf, frames, json },
        } => bench::render_cmd(urdf, frames, json),
        Command::Bench {
            what:
                BenchCommand::Soak {
                    seconds,
                    engine,
                    json,
                },
        } => bench::soak_cmd(seconds, &engine, json),
        Command::Identify {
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
            force,
        } => {
            if !(torque_noise.is_finite() && (0.0..=1.0).contains(&torque_noise)) {
                bail!("--torque-noise {torque_noise}: expected a fraction from 0 to 1");
            }
            if encoder_counts == 0 {
                bail!("--encoder-counts 0: expected at least 1 count per revolution");
            }
            if !(window.is_finite() && window > 0.0) {
                bail!("--window {window}: expected a positive time [s]");
            }
            if let Some(v) = stuck_velocity {
                if !(v.is_finite() && v > 0.0) {
                    bail!("--stuck-velocity {v}: expected a positive speed [rad/s]");
                }
            }
            identify_cmd::identify(identify_cmd::IdentifyArgs {
                log: log.as_deref(),
                method: &method,
                drive: drive.as_deref(),
                out,
                report,
                stuck_velocity,
                window,
                synthesize: synthesize.as_deref(),
                bench: armsim_identify::synthesize::Bench {
                    encoder_counts,
                    torque_noise,
                    seed,
                    high_speed_levels,
                    ..Default::default()
                },
                force,
            })
        }
        Command::Bench {
            what: BenchCommand::Sweep { spec, json },
        } => sweep_cmd::bench_sweep(spec.as_deref(), json),
        Command::Sweep {
            action,
            spec,
            out,
            force,
            threads,
        } => match (action, spec) {
            (Some(SweepCommand::Plan {
                spec,
                shards,
                out,
                force,
            }), _) => sweep_cmd::plan_cmd(&spec, shards, &out, force),
            (Some(SweepCommand::Run {
                dir,
                shard,
                threads,
            }), _) => sweep_cmd::run_shard(&dir, shard, threads, &cancel),
            (Some(SweepCommand::Merge { dir, partial }), _) => sweep_cmd::merge_cmd(&dir, partial),
            (Some(SweepCommand::Status { dir, shards }), _) => sweep_cmd::status_cmd(&dir, shards),
            (None, Some(spec)) => sweep_cmd::sweep_here(&spec, out, force, threads, &cancel),
            (None, None) => bail!(
                "give a sweep spec (`armsim sweep SPEC`) or one of plan, run, merge, status (`armsim sweep --help`)"
            ),
        },
        Command::Bench {
            what: BenchCommand::Dynamics { urdf, json },
        } => bench::dynamics_cmd(urdf, json),
        Command::Train {
            actuator,
            out,
            seed,
            force,
        } => train_cmd(&actuator, &out, seed, force, &cancel),
    }
}

pub(crate) fn bar(len: u64, message: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} {msg}")
            .expect("valid template"),
    );
    pb.set_message(message.to_string());
    pb
}

fn paper(
    out: Option<PathBuf>,
    seed: u64,
    force: bool,
    actuator: Option<&Path>,
    cancel: &AtomicBool,
) -> Result<()> {
    let mut scenario = PaperScenario::default();
    if let Some(path) = actuator {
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

fn train_cmd(
    actuator: &Path,
    out: &Path,
    seed: u64,
    force: bool,
    cancel: &AtomicBool,
) -> Result<()> {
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

/// UTC `YYYYmmdd-HHMMSS` from the system clock.
pub(crate) fn timestamp() -> String {
    jiff::Timestamp::now().strftime("%Y%m%d-%H%M%S").to_string()
}
