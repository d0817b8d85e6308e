//! `armsim`: the command-line program. Errors are reported with `anyhow` at this edge only.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::Result;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

mod bench;
mod bench_render;
#[cfg(test)]
mod doc_check;
mod drive_cmd;
mod dynamics_cmd;
mod export_cmd;
mod identify_cmd;
mod identify_locked;
mod inspect;
mod paper_cmd;
mod render_cmd;
mod robot_args;
mod robot_cmd;
mod run_cmd;
mod sweep_cmd;
mod train_cmd;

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
    Paper(paper_cmd::PaperArgs),
    /// Run an arm experiment (default: the bundled one on the UR5): CSV, summary.json, plots, report.md.
    Run(run_cmd::RunArgs),
    /// Render a robot at one pose to PNG, headless (no window, no GPU needed).
    Snapshot(render_cmd::SnapshotArgs),
    /// Render a recorded run (a directory `armsim run` wrote) to an MP4 video, headless.
    Render(render_cmd::RenderArgs),
    /// Show a URDF's tree, joints, masses and warnings.
    Inspect(inspect::InspectArgs),
    /// Rigid-body dynamics of a URDF at given states (FK, Jacobian, RNEA, CRBA, ABA, energies) as JSON.
    Dynamics(dynamics_cmd::DynamicsArgs),
    /// Robustness sweeps: run an experiment over friction drift, damping, stiffness, payload, seeds
    /// and dead band, here (`armsim sweep SPEC`) or sharded for a cluster (`plan`, `run`, `merge`).
    #[command(args_conflicts_with_subcommands = true)]
    Sweep(sweep_cmd::SweepArgs),
    /// Fit a drive's friction from a bench log (the paper's §3): plateaus of constant torque
    /// (default) or any excitation (--method dynamic); or --synthesize a plateau log from an
    /// actuator file to rehearse the protocol.
    Identify(identify_cmd::IdentifyArgs),
    /// One joint's trained compensator (network, bounds, fuzzy table, gains) for a drive's
    /// firmware: a Rust const, a C header or a checksummed blob.
    ExportCompensator(export_cmd::ExportArgs),
    /// Draw one drive's models from its actuators file: torque against twist (segments,
    /// hysteresis, lost motion), the kinematic error, friction against speed per law.
    Drive(drive_cmd::DriveArgs),
    /// Benchmarks.
    Bench(bench::BenchArgs),
    /// Bring your own robot: size its drives from its URDF, check them.
    Robot(robot_cmd::RobotArgs),
    /// Train one joint's network from an actuator file and save the weights as JSON.
    Train(train_cmd::TrainArgs),
}

/// Reads a text input whole: a regular file of at most
/// [`armsim_output::limits::MAX_TEXT_BYTES`] (not a device, a pipe or a folder); errors name it.
pub(crate) fn read_text(path: &std::path::Path) -> Result<String> {
    armsim_output::limits::read_text(path, armsim_output::limits::MAX_TEXT_BYTES)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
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
        eprintln!("error: {}", short_numbers(&chain_text(&e)));
        std::process::exit(1);
    }
}

/// The error and its causes, joined by `: ` as anyhow's `{:#}` does, but without a cause whose text
/// the message before it already holds: the library errors write their cause into their own message
/// (`{path}: {source}`), which `{:#}` would print twice.
fn chain_text(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}

/// `text` with every number written with more than 20 digits (a finite but absurd input echoed
/// back, `1e300` as its 301 digits) in scientific notation instead.
fn short_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        out.push_str(&rest[..start]);
        let tail = &rest[start..];
        let end = tail
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(tail.len());
        let number = &tail[..end];
        let digits = number.chars().filter(char::is_ascii_digit).count();
        match number.parse::<f64>() {
            Ok(x) if digits > 20 => out.push_str(&format!("{x:e}")),
            _ => out.push_str(number),
        }
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}

fn run(cli: Cli) -> Result<()> {
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let cancel = cancel.clone();
        // A second Ctrl-C after the first is ignored here; the work stops at the next check.
        let _ = ctrlc::set_handler(move || cancel.store(true, Ordering::SeqCst));
    }
    match cli.command {
        Command::Paper(a) => paper_cmd::paper(a, &cancel),
        Command::Run(a) => run_cmd::run(a.spec.as_deref(), a.out, a.engine, a.force, &cancel),
        Command::Snapshot(a) => render_cmd::snapshot_cmd(a),
        Command::Render(a) => render_cmd::render_cmd(a, &cancel),
        Command::Inspect(a) => inspect::inspect_cmd(&a.urdf, a.json, &a.package_path),
        Command::Dynamics(a) => dynamics_cmd::dynamics_cmd(
            &a.urdf,
            &a.states,
            a.ee.as_deref(),
            &a.package_path,
            a.gravity,
            a.out,
            a.force,
        ),
        Command::Sweep(a) => sweep_cmd::sweep_cmd(a, &cancel),
        Command::Identify(a) => identify_cmd::identify_cmd(a),
        Command::ExportCompensator(a) => export_cmd::export_cmd(a),
        Command::Drive(a) => drive_cmd::drive_cmd(a),
        Command::Bench(a) => bench::bench_cmd(a.what),
        Command::Robot(a) => robot_cmd::robot_cmd(a.what),
        Command::Train(a) => train_cmd::train(a, &cancel),
    }
}

pub(crate) fn bar(len: u64, message: &str) -> ProgressBar {
    // Where stderr is a log, not a terminal, the bar is hidden: say once what is starting, so that a
    // log of minutes of training is not silent.
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        eprintln!("{message}: {len} to do");
    }
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} {msg}")
            .expect("valid template"),
    );
    pb.set_message(message.to_string());
    pb
}

/// UTC `YYYYmmdd-HHMMSS` from the system clock.
pub(crate) fn timestamp() -> String {
    jiff::Timestamp::now().strftime("%Y%m%d-%H%M%S").to_string()
}

#[cfg(test)]
mod tests {
    #[test]
    fn absurd_numbers_are_shortened_and_others_kept() {
        let long = format!("--fov: {}: expected 0 < fov < 170", 1e300);
        assert_eq!(
            super::short_numbers(&long),
            "--fov: 1e300: expected 0 < fov < 170"
        );
        let tiny = format!("x = {}", 1e-30);
        assert_eq!(super::short_numbers(&tiny), "x = 1e-30");
        let kept = "line 12, column 8: 0.05 and 366.51914291880917 and v1.2.3";
        assert_eq!(super::short_numbers(kept), kept);
    }

    /// A cause that the message already holds is not printed again; one it does not hold is, and
    /// context added at the CLI edge keeps its cause.
    #[test]
    fn an_error_is_printed_with_each_cause_once() {
        /// As thiserror's `#[error("spec.toml: {source}")]` with a `source` field makes it.
        #[derive(Debug)]
        struct Wrapped {
            source: std::io::Error,
        }
        impl std::fmt::Display for Wrapped {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "spec.toml: {}", self.source)
            }
        }
        impl std::error::Error for Wrapped {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.source)
            }
        }
        let io = || std::io::Error::other("robots/x: no such folder");
        let e = anyhow::Error::new(Wrapped { source: io() });
        assert_eq!(super::chain_text(&e), "spec.toml: robots/x: no such folder");
        assert_eq!(format!("{e:#}").matches("no such folder").count(), 2);
        let e = anyhow::Error::new(io()).context("reading the robot");
        assert_eq!(
            super::chain_text(&e),
            "reading the robot: robots/x: no such folder"
        );
    }
}
