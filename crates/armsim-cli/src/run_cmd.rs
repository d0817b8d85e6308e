//! `armsim run [SPEC] [--out DIR] [--engine E] [--force]`.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{anyhow, Context, Result};
use armsim_arm::engine::EngineKind;
use armsim_arm::experiment::{run_experiment_to, summarize, EngineFactory};
use armsim_arm::report::write_experiment;
use armsim_arm::setup::{
    default_cache_dir, prepare, train_networks, train_networks_until, ArmModel, SetupError,
};
use armsim_arm::spec::{ExperimentSpec, DEFAULT_SPEC};
use armsim_control::CompensationMode;
use armsim_output::StagedDir;

/// Builds an engine of `kind` for `arm` at home ([`armsim_arm::setup::engine_factory`]).
pub fn engine_factory(kind: EngineKind) -> Result<Box<EngineFactory>> {
    Ok(armsim_arm::setup::engine_factory(kind))
}

/// Refuses a model the chosen engine cannot build, before any output.
pub fn check_engine(arm: &ArmModel) -> Result<()> {
    Ok(armsim_arm::setup::check_engine(arm)?)
}

/// Loads and resolves a spec (the built-in default when `path` is None).
pub fn load_spec(
    path: Option<&Path>,
    engine: Option<EngineKind>,
) -> Result<(ExperimentSpec, String)> {
    let (text, source) = match path {
        Some(p) => (crate::read_text(p)?, p.display().to_string()),
        None => (
            DEFAULT_SPEC.to_string(),
            "assets/experiments/default.toml (built in)".to_string(),
        ),
    };
    let mut spec = ExperimentSpec::parse(&text, &source)?;
    // A spec's relative `file` paths are read beside it; the built-in default's from the current
    // directory (the repository root).
    if let Some(dir) = path.and_then(Path::parent) {
        spec.spec_dir = dir.to_path_buf();
    }
    if let Some(e) = engine {
        spec.engine = e;
    }
    Ok((spec, source))
}

pub fn run(
    spec_path: Option<&Path>,
    out: Option<PathBuf>,
    engine: Option<EngineKind>,
    force: bool,
    cancel: &AtomicBool,
) -> Result<()> {
    let (spec, source) = load_spec(spec_path, engine)?;
    if spec.sweep.is_some() {
        anyhow::bail!(
            "{source}: has a `[sweep]` table: run it with `armsim sweep {source} --out DIR` (or remove the table to run the experiment once)"
        );
    }
    let factory = engine_factory(spec.engine)?;
    let mut arm = prepare(&spec, &source)?;
    for w in &arm.warnings {
        eprintln!("{w}");
    }
    check_engine(&arm)?;
    // The adapter is opened before any work, so that a machine that cannot render says so now
    // rather than after the simulation.
    let gpu = if spec.outputs.video {
        Some(
            crate::render_cmd::open_gpu(false, armsim_render::RenderOptions::default().antialias)
                .with_context(|| {
                    format!("{source}: `outputs.video = true` needs a graphics adapter (set it to false to run without a video)")
                })?,
        )
    } else {
        None
    };
    let out = out.unwrap_or_else(|| PathBuf::from(format!("runs/run-{}", crate::timestamp())));
    let staged = StagedDir::create(&out, force)?;
    let start = Instant::now();
    let cached = train_for_run(&mut arm, &spec, cancel, &out)?;
    let loop_start = Instant::now();
    let total = (spec.modes.len() * spec.repetitions) as u64;
    let pb = crate::bar(total, "repetitions");
    // The CSVs are streamed into the staging folder as the repetitions run.
    let csv_dir = staged.path().join("csv");
    let runs = run_experiment_to(
        &arm,
        factory.as_ref(),
        cancel,
        &|done, _| pb.set_position(done as u64),
        spec.outputs.csv.then_some(csv_dir.as_path()),
    );
    pb.finish_and_clear();
    let runs = runs.map_err(|e| {
        anyhow!(
            "the run stopped: {e}; nothing was written to {}",
            out.display()
        )
    })?;
    let loop_time = loop_start.elapsed().as_secs_f64();
    let (studies, rehearsal) =
        armsim_arm::studies::side_runs(&arm, &source, factory.as_ref(), &runs, cancel)?;
    let mut summary = summarize(&arm, &runs, loop_time);
    summary.wall_time_s = start.elapsed().as_secs_f64();
    write_experiment(
        &arm,
        &runs,
        &summary,
        studies.as_ref(),
        rehearsal.as_ref(),
        &staged,
    )?;
    // The video is rendered into the staging folder, so it lands with the rest; a failed or
    // interrupted video does not cost the results.
    let video = match gpu {
        Some(gpu) if summary.complete => Some(run_video(gpu, &arm, staged.path(), cancel)),
        _ => None,
    };
    let dir = staged.commit()?;
    println!(
        "armsim run: {} on {}, {} ({} networks from the cache) -> {}{}",
        summary.robot,
        summary.engine.name(),
        source,
        cached.iter().filter(|c| **c).count(),
        dir.display(),
        if summary.complete {
            ""
        } else {
            " (INCOMPLETE: interrupted)"
        }
    );
    print_summary(&summary);
    match video {
        None => Ok(()),
        Some(Ok(stats)) => {
            println!("  video: {}", dir.join("video.mp4").display());
            crate::render_cmd::print_stats(&stats);
            Ok(())
        }
        Some(Err(e)) => Err(e.context(format!(
            "the results are in {}, but the video failed",
            dir.display()
        ))),
    }
}

/// The e_ss table of the last repetition and the timing, on stdout.
fn print_summary(summary: &armsim_arm::experiment::Summary) {
    println!("  e_ss [deg] at the last repetition        none +/-            nn +/-         nn_fuzzy +/-       g +/-");
    for j in &summary.joints {
        let get = |m: CompensationMode| {
            j.e_ss_deg
                .get(m.name())
                .map(|x| {
                    (
                        x.pos.last().copied().flatten(),
                        x.neg.last().copied().flatten(),
                    )
                })
                .unwrap_or((None, None))
        };
        let f = |x: Option<f64>| match x {
            None => "    –   ".to_string(),
            Some(v) if j.ideal => format!("{v:>8.1e}"),
            Some(v) => format!("{v:>8.4}"),
        };
        let gain = |x: Option<&f64>| if j.ideal { f(None) } else { f(x.copied()) };
        let (a, b) = get(CompensationMode::None);
        let (c, d) = get(CompensationMode::Nn);
        let (e, g) = get(CompensationMode::NnFuzzy);
        println!(
            "  {:<22} {:<5} {} {}  {} {}  {} {}  {} {}",
            j.name,
            if j.ideal {
                "ideal".to_string()
            } else {
                format!("x{}", j.friction_variation)
            },
            f(a),
            f(b),
            f(c),
            f(d),
            f(e),
            f(g),
            gain(j.gain.pos.last()),
            gain(j.gain.neg.last())
        );
    }
    println!(
        "  simulated {:.0} s in {:.1} s of loop time (real-time factor {:.0}); {:.1} s in all, training and side studies included",
        summary.sim_time_s, summary.loop_wall_time_s, summary.real_time_factor, summary.wall_time_s
    );
}

/// `video.mp4` in `dir` from its CSVs: the last repetition of the spec's video mode, beside the last
/// of PD alone (`none`) where both ran (split screen, each half with its caption, ghost and error
/// chart).
fn run_video(
    gpu: std::sync::Arc<armsim_render::Gpu>,
    arm: &ArmModel,
    dir: &Path,
    cancel: &AtomicBool,
) -> Result<armsim_render::MovieStats> {
    let o = &arm.spec.outputs;
    let csv = armsim_render::Recording::csv_path(dir, o.video_mode.name(), None)?;
    let recording = armsim_render::Recording::read(&csv)?;
    // PD alone beside the compensated mode, where both ran and the frame splits in two.
    let none = armsim_control::CompensationMode::None;
    let compare =
        arm.spec.modes.contains(&none) && o.video_mode != none && o.video_size[0].is_multiple_of(4);
    let job = armsim_render::MovieJob {
        options: armsim_render::RenderOptions {
            width: o.video_size[0],
            height: o.video_size[1],
            ..Default::default()
        },
        camera: Default::default(),
        fps: o.video_fps,
        speed: 1.0,
        encoder: armsim_render::video::EncoderKind::OpenH264,
        mp4: Some(dir.join("video.mp4")),
        frames_dir: None,
        caption: Some(format!(
            "{}   repetition {} of {}   {}",
            o.video_mode.name(),
            arm.spec.repetitions,
            arm.spec.repetitions,
            arm.model.name
        )),
        error_chart: Some(arm.spec.fuzzy_dead_band_deg),
        ghost: true,
        trail: true,
    };
    if compare {
        let csv = armsim_render::Recording::csv_path(dir, none.name(), None)?;
        let baseline = armsim_render::Recording::read(&csv)?;
        let reps = arm.spec.repetitions;
        let label = |m: armsim_control::CompensationMode| {
            format!(
                "{}   repetition {reps} of {reps}   {}",
                m.name(),
                arm.model.name
            )
        };
        let sides = [(&baseline, label(none)), (&recording, label(o.video_mode))];
        return crate::render_cmd::compare_movie(gpu, &arm.model, &sides, &job, cancel);
    }
    crate::render_cmd::movie(gpu, &arm.model, &recording, &job, cancel)
}

/// The networks a run needs (where a mode or the side studies use them), from the cache or trained
/// in parallel with a bar; Ctrl-C stops the training and says nothing was written to `out`.
fn train_for_run(
    arm: &mut ArmModel,
    spec: &ExperimentSpec,
    cancel: &AtomicBool,
    out: &Path,
) -> Result<Vec<bool>> {
    let spinner = crate::bar(
        arm.joints.len() as u64,
        "training the joints' networks (cached after the first run)",
    );
    spinner.tick();
    let cache = default_cache_dir();
    // Networks only where a requested mode or the side studies use them.
    let needs_networks = spec.studies
        || spec
            .modes
            .iter()
            .any(|m| *m != armsim_control::CompensationMode::None);
    let cached = if needs_networks {
        train_networks_until(arm, cache.as_deref(), cancel, &|| spinner.inc(1)).map_err(
            |e| match e {
                SetupError::TrainingInterrupted { .. } => {
                    anyhow!("{e}; nothing was written to {}", out.display())
                }
                e => e.into(),
            },
        )?
    } else {
        Vec::new()
    };
    spinner.finish_and_clear();
    Ok(cached)
}

/// `armsim bench sim`: steps/s and real-time factor, both engines, nn and no compensation.
pub fn bench_sim(spec_path: Option<&Path>) -> Result<serde_json::Value> {
    let (spec, source) = load_spec(spec_path, None)?;
    let mut arm = prepare(&spec, &source)?;
    let cache = default_cache_dir();
    train_networks(&mut arm, cache.as_deref())?;
    let n = arm.joints.len();
    let mut out = serde_json::Map::new();
    for kind in [EngineKind::Rapier, EngineKind::Featherstone] {
        let mut a = prepare(
            &ExperimentSpec {
                engine: kind,
                ..spec.clone()
            },
            &source,
        )?;
        for (j, joint) in a.joints.iter_mut().enumerate() {
            joint.net = arm.joints[j].net.clone();
        }
        check_engine(&a)?;
        let factory = engine_factory(kind)?;
        for (mode, suffix) in [
            (armsim_control::CompensationMode::Nn, ""),
            (armsim_control::CompensationMode::None, "_no_compensation"),
        ] {
            let mut engine = factory(&a);
            let t = Instant::now();
            let rep =
                armsim_arm::run::run_repetition(&a, engine.as_mut(), mode, &vec![[1.0; 2]; n], 0)
                    .map_err(|e| anyhow!("{e}"))?;
            let wall = t.elapsed().as_secs_f64();
            out.insert(
                format!("{}{suffix}", kind.name()),
                serde_json::json!({
                    "steps_per_s": rep.physics_steps as f64 / wall,
                    // The time stepped: holds run past their nominal length until they settle.
                    "real_time_factor": rep.physics_steps as f64 * a.settings.physics_dt / wall,
                }),
            );
        }
    }
    Ok(serde_json::Value::Object(out))
}

/// `armsim run`'s arguments.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The experiment spec (TOML) [default: assets/experiments/default.toml, built in].
    pub spec: Option<PathBuf>,
    /// Output directory [default: runs/run-<timestamp>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override the spec's engine.
    #[arg(long, value_parser = engine_parser())]
    pub engine: Option<EngineKind>,
    /// Replace an existing output directory.
    #[arg(long)]
    pub force: bool,
}

/// `--engine`: the engines' names as the possible values, parsed to an [`EngineKind`].
pub fn engine_parser() -> impl clap::builder::TypedValueParser<Value = EngineKind> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(EngineKind::ALL.map(EngineKind::name)).map(|name| {
        EngineKind::from_name(&name).unwrap_or_else(|| unreachable!("a possible value"))
    })
}
