//! `armsim bench dynamics [URDF] [--json]`: nanoseconds per call of FK, RNEA, gravity, CRBA, ABA.

use std::path::PathBuf;
use std::time::Instant;

use armsim_dynamics::*;
use armsim_model::RobotModel;
use nalgebra::{DMatrix, Vector3};
use serde_json::json;

fn states(n: usize, count: usize) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let mut rng = armsim_control::SplitMix64::new(11);
    (0..count)
        .map(|_| {
            let mut v = |s: f64| (0..n).map(|_| rng.range(-s, s)).collect::<Vec<f64>>();
            (v(3.0), v(2.0), v(5.0))
        })
        .collect()
}

/// Median over 15 batches of the time per call \[ns\].
fn time_ns(mut f: impl FnMut(usize)) -> f64 {
    let per_batch = 20_000;
    for i in 0..per_batch {
        f(i);
    }
    let mut samples: Vec<f64> = (0..15)
        .map(|_| {
            let t = Instant::now();
            for i in 0..per_batch {
                f(i);
            }
            t.elapsed().as_nanos() as f64 / per_batch as f64
        })
        .collect();
    samples.sort_by(|a, b| a.total_cmp(b));
    samples[samples.len() / 2]
}

/// Runs the benchmark.
pub fn bench_dynamics(model: &RobotModel) -> serde_json::Value {
    let mb = Multibody::new(model, Vector3::from(DEFAULT_GRAVITY));
    let mut ws = mb.workspace();
    let n = mb.n;
    let st = states(n, 64);
    let mut out = vec![0.0; n];
    let mut m = DMatrix::zeros(n, n);
    // 64 states: the index is a mask, as the C++ side of the comparison does.
    let pick = |i: usize| &st[i & 63];
    let fk = time_ns(|i| {
        forward_kinematics(&mb, &mut ws, &pick(i).0);
        std::hint::black_box(&ws.world);
    });
    let rnea_ns = time_ns(|i| {
        let (q, qd, qdd) = pick(i);
        rnea(&mb, &mut ws, q, qd, qdd, &mut out);
        std::hint::black_box(&out);
    });
    let gravity_ns = time_ns(|i| {
        gravity(&mb, &mut ws, &pick(i).0, &mut out);
        std::hint::black_box(&out);
    });
    let crba_ns = time_ns(|i| {
        crba(&mb, &mut ws, &pick(i).0, &mut m);
        std::hint::black_box(&m);
    });
    let tau = vec![1.0; n];
    let aba_ns = time_ns(|i| {
        let (q, qd, _) = pick(i);
        aba(&mb, &mut ws, q, qd, &tau, &mut out);
        std::hint::black_box(&out);
    });
    json!({"fk_ns": fk, "rnea_ns": rnea_ns, "gravity_ns": gravity_ns, "crba_ns": crba_ns, "aba_ns": aba_ns})
}

/// `armsim bench sim [SPEC] [--json]`: prints [`crate::run_cmd::bench_sim`].
pub fn sim_cmd(spec: Option<&std::path::Path>, json: bool) -> anyhow::Result<()> {
    let value = crate::run_cmd::bench_sim(spec)?;
    if json {
        println!("{}", serde_json::to_string(&value)?);
    } else {
        println!("armsim bench sim (one repetition of the trajectory per case):");
        for engine in ["rapier", "featherstone"] {
            for case in ["", "_no_compensation"] {
                let v = &value[format!("{engine}{case}")];
                println!(
                    "  {:<30} {:>10.0} steps/s   real-time factor {:>7.1}",
                    format!(
                        "{engine}{}",
                        if case.is_empty() { " (nn)" } else { " (none)" }
                    ),
                    v["steps_per_s"].as_f64().unwrap_or(f64::NAN),
                    v["real_time_factor"].as_f64().unwrap_or(f64::NAN)
                );
            }
        }
    }
    Ok(())
}

/// `armsim bench dynamics [URDF] [--json]`.
pub fn dynamics_cmd(urdf: Option<std::path::PathBuf>, json: bool) -> anyhow::Result<()> {
    let urdf = urdf.unwrap_or_else(crate::robot_args::default_urdf);
    let model = crate::robot_args::load(&urdf, &[], !json)?;
    let value = bench_dynamics(&model);
    if json {
        println!("{}", serde_json::to_string(&value)?);
    } else {
        println!(
            "armsim bench dynamics: {} ({} DOF), ns per call",
            urdf.display(),
            model.dof()
        );
        for k in ["fk_ns", "rnea_ns", "gravity_ns", "crba_ns", "aba_ns"] {
            println!("  {k:<11} {:>9.1}", value[k].as_f64().unwrap_or(f64::NAN));
        }
    }
    Ok(())
}

/// Peak resident memory of this process \[bytes\] (Linux: VmHWM in /proc/self/status).
fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Streams to a CSV and notes the wall time of every sample.
struct TimedSink {
    inner: armsim_arm::report::CsvSink,
    start: std::time::Instant,
    marks: Vec<(f64, f64)>,
}

impl armsim_arm::run::SampleSink for TimedSink {
    fn record(&mut self, t: f64, row: &[armsim_arm::run::JointSample]) {
        self.inner.record(t, row);
        // One mark a second of simulated time keeps the bench itself flat in memory.
        if self.marks.last().is_none_or(|m| t - m.0 >= 1.0) {
            self.marks.push((t, self.start.elapsed().as_secs_f64()));
        }
    }
}

/// `armsim bench soak [--seconds S] [--engine E] [--json]`.
pub fn soak_cmd(
    seconds: f64,
    engine: armsim_arm::engine::EngineKind,
    json: bool,
) -> anyhow::Result<()> {
    use anyhow::anyhow;
    if !(seconds.is_finite() && (10.0..=86_400.0).contains(&seconds)) {
        return Err(anyhow!("--seconds {seconds}: expected 10 to 86400 s"));
    }
    let (mut spec, source) = crate::run_cmd::load_spec(None, Some(engine))?;
    spec.modes = vec![armsim_control::CompensationMode::NnFuzzy];
    spec.repetitions = 1;
    spec.studies = false;
    spec.outputs.video = false;
    // The default moves with fixed holds, then one hold filling the rest of the time.
    for seg in &mut spec.trajectory.segments {
        seg.hold_max = None;
    }
    let moves: f64 = spec
        .repetition_time()
        .ok_or_else(|| anyhow!("the soak's spec has a `file` segment: no fixed duration"))?;
    if let Some(last) = spec.trajectory.segments.last_mut() {
        last.hold += (seconds - moves).max(0.0);
    }
    let mut arm = armsim_arm::setup::prepare(&spec, &source)?;
    let cache = armsim_arm::setup::default_cache_dir();
    armsim_arm::setup::train_networks(&mut arm, cache.as_deref())?;
    crate::run_cmd::check_engine(&arm)?;
    let factory = crate::run_cmd::engine_factory(spec.engine)?;
    let dir = tempfile::tempdir()?;
    let every = spec.outputs.csv_every.max(1);
    let expected = arm.control_steps().div_ceil(every);
    let path = dir.path().join("soak.csv");
    let mut sink = TimedSink {
        inner: armsim_arm::report::CsvSink::create(&arm, &path, expected, true)?,
        start: std::time::Instant::now(),
        marks: Vec::new(),
    };
    let mut engine = factory(&arm);
    let n = arm.joints.len();
    let memory_before = peak_memory();
    armsim_arm::run::run_repetition_into(
        &arm,
        engine.as_mut(),
        armsim_control::CompensationMode::NnFuzzy,
        &vec![[1.0; 2]; n],
        every,
        &mut sink,
    )
    .map_err(|e| anyhow!("{e}"))?;
    let marks = std::mem::take(&mut sink.marks);
    sink.inner.finish()?;
    let csv_bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let rtf = |from: f64, to: f64| {
        let a = marks.iter().find(|m| m.0 >= from);
        let b = marks.iter().rev().find(|m| m.0 <= to);
        match (a, b) {
            (Some(a), Some(b)) if b.1 > a.1 => (b.0 - a.0) / (b.1 - a.1),
            _ => f64::NAN,
        }
    };
    let total = arm.total_time();
    let value = serde_json::json!({
        "engine": spec.engine.name(),
        "simulated_s": total,
        "wall_s": marks.last().map_or(0.0, |m| m.1),
        "real_time_factor_first_tenth": rtf(0.0, 0.1 * total),
        "real_time_factor_last_tenth": rtf(0.9 * total, total),
        "peak_memory_before_mb": memory_before.map(|b| b as f64 / 1e6),
        "peak_memory_mb": peak_memory().map(|b| b as f64 / 1e6),
        "csv_mb": csv_bytes as f64 / 1e6,
    });
    if json {
        println!("{}", serde_json::to_string(&value)?);
    } else {
        println!(
            "armsim bench soak: {} s simulated on {} in {:.1} s; real-time factor {:.0} over the first tenth, {:.0} over the last; peak memory {:.0} MB ({:.0} MB before the run); CSV streamed: {:.0} MB",
            total,
            spec.engine.name(),
            value["wall_s"].as_f64().unwrap_or(f64::NAN),
            value["real_time_factor_first_tenth"].as_f64().unwrap_or(f64::NAN),
            value["real_time_factor_last_tenth"].as_f64().unwrap_or(f64::NAN),
            value["peak_memory_mb"].as_f64().unwrap_or(f64::NAN),
            value["peak_memory_before_mb"].as_f64().unwrap_or(f64::NAN),
            value["csv_mb"].as_f64().unwrap_or(f64::NAN),
        );
    }
    Ok(())
}

/// `armsim bench`'s arguments.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub what: BenchCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum BenchCommand {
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
    /// 640x480 and 1280x720, for the default look, MuJoCo's look and cheaper ones, and the
    /// fraction of the frame the robot covers. "4x MSAA" is the post-process smoothing pass on
    /// adapters without MSAA (wgpu's GL).
    Render(Box<crate::bench_render::RenderBenchArgs>),
    /// Soak: one nn_fuzzy repetition of the default robot holding for a long time (default an hour
    /// of simulated time) with its CSV streamed to a temporary folder; reports the peak memory
    /// (VmHWM) and the real-time factor over the first and the last tenth of the run.
    Soak {
        /// Simulated time \[s\].
        #[arg(long, default_value_t = 3600.0)]
        seconds: f64,
        /// `rapier` or `featherstone`.
        #[arg(long, default_value = "featherstone", value_parser = crate::run_cmd::engine_parser())]
        engine: armsim_arm::engine::EngineKind,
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

/// `armsim bench …`.
pub fn bench_cmd(what: BenchCommand) -> anyhow::Result<()> {
    match what {
        BenchCommand::Sim { spec, json } => sim_cmd(spec.as_deref(), json),
        BenchCommand::Render(a) => crate::bench_render::render_cmd(*a),
        BenchCommand::Soak {
            seconds,
            engine,
            json,
        } => soak_cmd(seconds, engine, json),
        BenchCommand::Sweep { spec, json } => crate::sweep_cmd::bench_sweep(spec.as_deref(), json),
        BenchCommand::Dynamics { urdf, json } => dynamics_cmd(urdf, json),
    }
}
