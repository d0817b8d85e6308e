//! `armsim sweep`: robustness sweeps on one machine, or planned, sharded and merged for a cluster.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use armsim_arm::setup::default_cache_dir;
use armsim_sweep::merge::{merge, rerun_commands};
use armsim_sweep::runner::{plan, shard_index, SweepDir};
use armsim_sweep::spec::{parse_sweep_spec, SweepExperiment};

/// Reads a sweep spec; its relative paths resolve beside it.
fn load(spec: &Path) -> Result<(SweepExperiment, String)> {
    let text = crate::read_text(spec)?;
    let source = spec.display().to_string();
    let mut s = parse_sweep_spec(&text, &source)?;
    if let Some(dir) = spec.parent() {
        s.base.spec_dir = dir.to_path_buf();
    }
    Ok((s, source))
}

/// Runs `f` on a pool of `threads` threads (rayon's default where none is given).
fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T> {
    match threads {
        None => Ok(f()),
        Some(0) => bail!("--threads 0: expected at least 1 thread"),
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("cannot start the thread pool")?
            .install(f)),
    }
}

/// `armsim sweep plan SPEC --shards K --out DIR`.
pub fn plan_cmd(spec: &Path, shards: usize, out: &Path, force: bool) -> Result<()> {
    let (s, source) = load(spec)?;
    let manifest = plan(&s, &source, shards)?;
    let points = manifest.points.len();
    let dir = SweepDir::create(out, manifest, force)?;
    let done = points - dir.missing(&(0..points).collect::<Vec<_>>()).len();
    println!(
        "armsim sweep plan: {points} points in {shards} shards -> {}{}",
        manifest_display(out),
        if done > 0 {
            format!(" ({done} points already have results and are kept)")
        } else {
            String::new()
        }
    );
    println!(
        "  run each shard with `armsim sweep run {} --shard I` (I = 0..{}; or from SLURM_ARRAY_TASK_ID / JOB_COMPLETION_INDEX), then `armsim sweep merge {}`",
        out.display(),
        shards - 1,
        out.display()
    );
    Ok(())
}

fn manifest_display(out: &Path) -> String {
    armsim_sweep::runner::manifest_path(out)
        .display()
        .to_string()
}

/// Runs `indices` of `dir` with a progress bar; says how far it got when interrupted.
fn run_indices(
    dir: &SweepDir,
    indices: &[usize],
    threads: Option<usize>,
    cancel: &AtomicBool,
    what: &str,
) -> Result<()> {
    let todo = dir.missing(indices);
    let pb = crate::bar(todo.len() as u64, what);
    pb.tick();
    let cache = default_cache_dir();
    let start = Instant::now();
    let ran = with_threads(threads, || {
        dir.run_points(indices, cache.as_deref(), cancel, &|done, _| {
            pb.set_position(done as u64)
        })
    })??;
    pb.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let skipped = indices.len() - todo.len();
    println!(
        "  {ran} points run in {wall:.1} s ({:.2} points/s){}",
        if wall > 0.0 { ran as f64 / wall } else { 0.0 },
        if skipped > 0 {
            format!(", {skipped} already done and skipped")
        } else {
            String::new()
        }
    );
    if cancel.load(Ordering::Relaxed) {
        let left = dir.missing(indices).len();
        bail!(
            "interrupted: {} of {} points are written in {}; {left} are left: run the same command again to go on",
            indices.len() - left,
            indices.len(),
            dir.root.display()
        );
    }
    Ok(())
}

/// `armsim sweep run DIR [--shard I]`.
pub fn run_shard(
    dir: &Path,
    shard: Option<usize>,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<()> {
    let d = SweepDir::open(dir)?;
    let i = shard_index(shard, &|v| std::env::var(v).ok(), d.manifest.shards)?;
    let indices = d.manifest.shard_points(i);
    println!(
        "armsim sweep run: shard {i} of {} ({} points) in {}",
        d.manifest.shards,
        indices.len(),
        dir.display()
    );
    run_indices(&d, &indices, threads, cancel, "points")
}

/// `armsim sweep merge DIR [--partial]`.
pub fn merge_cmd(dir: &Path, partial: bool) -> Result<()> {
    let d = SweepDir::open(dir)?;
    let outcome = merge(&d, partial)?;
    if !outcome.written {
        let shown: Vec<String> = outcome
            .missing
            .iter()
            .take(50)
            .map(|i| format!("{i} (shard {})", i % d.manifest.shards))
            .collect();
        bail!(
            "{} of {} points have no result: {}{}\n  rerun with:\n    {}\n  (each run skips the points it has), or merge what there is with --partial",
            outcome.missing.len(),
            d.manifest.points.len(),
            shown.join(", "),
            if outcome.missing.len() > 50 { ", ..." } else { "" },
            rerun_commands(&d, &outcome.missing).join("\n    ")
        );
    }
    println!(
        "armsim sweep merge: {} points{} -> {}",
        outcome.points,
        if outcome.missing.is_empty() {
            String::new()
        } else {
            format!(" ({} missing, named in report.md)", outcome.missing.len())
        },
        dir.join("report.md").display()
    );
    Ok(())
}

/// `armsim sweep status DIR [--shards]`.
pub fn status_cmd(dir: &Path, shards_only: bool) -> Result<()> {
    let d = SweepDir::open(dir)?;
    if shards_only {
        println!("{}", d.manifest.shards);
        return Ok(());
    }
    println!(
        "{}: {} points in {} shards",
        dir.display(),
        d.manifest.points.len(),
        d.manifest.shards
    );
    // One pass over the points (a shard's points are `i mod shards`), not one per shard.
    let shards = d.manifest.shards;
    let mut done = vec![0usize; shards];
    let mut planned = vec![0usize; shards];
    for i in 0..d.manifest.points.len() {
        planned[i % shards] += 1;
        if d.read_point(i).is_some() {
            done[i % shards] += 1;
        }
    }
    for (s, (done, planned)) in done.iter().zip(&planned).enumerate() {
        println!("  shard {s}: {done} of {planned} points done");
    }
    Ok(())
}

/// `armsim sweep SPEC [--out DIR]`: plan in one shard, run every point here, merge.
pub fn sweep_here(
    spec: &Path,
    out: Option<PathBuf>,
    force: bool,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<()> {
    let (s, source) = load(spec)?;
    let out = out.unwrap_or_else(|| {
        let stem = spec
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sweep".into());
        PathBuf::from(format!("runs/sweep-{stem}"))
    });
    let manifest = plan(&s, &source, 1)?;
    let n = manifest.points.len();
    let dir = SweepDir::create(&out, manifest, force)?;
    println!("armsim sweep: {n} points of {source} -> {}", out.display());
    run_indices(&dir, &(0..n).collect::<Vec<_>>(), threads, cancel, "points")?;
    merge_cmd(&out, false)
}

/// `armsim bench sweep`: points per second with 1 and with 2 threads on the same points, measured
/// one after the other in this process (networks trained before the clock starts), and whether the
/// two result sets are byte-identical.
pub fn bench_sweep(spec: Option<&Path>, json: bool) -> Result<()> {
    let (s, source) = match spec {
        Some(p) => load(p)?,
        None => {
            let text = armsim_sweep::spec::BENCH_SWEEP;
            let source = "assets/sweeps/bench.toml (built in)".to_string();
            (parse_sweep_spec(text, &source)?, source)
        }
    };
    let manifest = plan(&s, &source, 1)?;
    let n = manifest.points.len();
    let cache = default_cache_dir();
    let scratch = tempfile::tempdir()?;
    let never = AtomicBool::new(false);
    // Train (or load) the networks once, outside the timing.
    let warm = SweepDir::create(&scratch.path().join("warm"), manifest.clone(), false)?;
    warm.run_points(&[0], cache.as_deref(), &never, &|_, _| {})?;
    let mut out = serde_json::Map::new();
    let mut texts = Vec::new();
    for threads in [1usize, 2] {
        let dir = SweepDir::create(
            &scratch.path().join(format!("t{threads}")),
            manifest.clone(),
            false,
        )?;
        let indices: Vec<usize> = (0..n).collect();
        let start = Instant::now();
        with_threads(Some(threads), || {
            dir.run_points(&indices, cache.as_deref(), &never, &|_, _| {})
        })??;
        let wall = start.elapsed().as_secs_f64();
        out.insert(
            format!("threads_{threads}"),
            serde_json::json!({"points": n, "wall_s": wall, "points_per_s": n as f64 / wall}),
        );
        texts.push(
            indices
                .iter()
                .map(|&i| std::fs::read(dir.point_path(i)).unwrap_or_default())
                .collect::<Vec<_>>(),
        );
    }
    let rate = |k: &str| out[k]["points_per_s"].as_f64().unwrap_or(0.0);
    let (one, two) = (rate("threads_1"), rate("threads_2"));
    let speedup = two / one;
    out.insert("speedup_2_over_1".into(), speedup.into());
    out.insert("identical_results".into(), (texts[0] == texts[1]).into());
    out.insert("source".into(), source.clone().into());
    let v = serde_json::Value::Object(out);
    if json {
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "armsim bench sweep: {n} points of {source}\n  1 thread: {:.3} points/s\n  2 threads: {:.3} points/s\n  speedup {speedup:.2}x (target 1.8x); results identical: {}",
            one,
            two,
            texts[0] == texts[1]
        );
    }
    Ok(())
}

/// `armsim sweep`'s arguments.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub action: Option<SweepCommand>,
    /// The sweep spec (an experiment spec with a [sweep] table): plan it in one shard, run
    /// every point on this machine, merge. Rerun the same command to resume.
    pub spec: Option<PathBuf>,
    /// The sweep folder [default: runs/sweep-<spec name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace a folder that holds another sweep (its points are removed).
    #[arg(long)]
    pub force: bool,
    /// Threads [default: one per core].
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
    pub threads: Option<usize>,
}

#[derive(Debug, clap::Subcommand)]
pub enum SweepCommand {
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
        #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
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

/// `armsim sweep`: a spec here, or one of the cluster subcommands.
pub fn sweep_cmd(a: SweepArgs, cancel: &AtomicBool) -> Result<()> {
    match (a.action, a.spec) {
        (
            Some(SweepCommand::Plan {
                spec,
                shards,
                out,
                force,
            }),
            _,
        ) => plan_cmd(&spec, shards, &out, force),
        (
            Some(SweepCommand::Run {
                dir,
                shard,
                threads,
            }),
            _,
        ) => run_shard(&dir, shard, threads, cancel),
        (Some(SweepCommand::Merge { dir, partial }), _) => merge_cmd(&dir, partial),
        (Some(SweepCommand::Status { dir, shards }), _) => status_cmd(&dir, shards),
        (None, Some(spec)) => sweep_here(&spec, a.out, a.force, a.threads, cancel),
        (None, None) => bail!(
            "give a sweep spec (`armsim sweep SPEC`) or one of plan, run, merge, status (`armsim sweep --help`)"
        ),
    }
}
