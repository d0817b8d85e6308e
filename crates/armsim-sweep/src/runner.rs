//! A sweep folder: planning it, and running points into it (in parallel, resumable, atomically).
//!
//! ```text
//! DIR/manifest.json            the plan (sweep::plan::Manifest)
//! DIR/points/000042.json       one point's result, written once, atomically
//! DIR/results.jsonl, .csv      the merge (sweep::merge)
//! DIR/report.md, plots/        the robustness report
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::plan::{draw_points, point_spec, AxisColumn, Manifest, MANIFEST_FORMAT};
use crate::point::{refused, run_point, PointResult};
use crate::spec::{parse_sweep_spec, Parameter, SweepExperiment, SweepSpec};
use armsim_arm::error::SetupError;
use armsim_arm::setup::{check_engine, engine_factory, prepare, train_networks_until, ArmModel};
use armsim_arm::spec::ExperimentSpec;
use armsim_output::limits::MAX_SHARDS;
use armsim_output::{write_atomic, OutputError};

/// Why a sweep command stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// The spec or the base experiment is wrong.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The folder's manifest is missing, unreadable or from another plan.
    #[error("{path}: {message}")]
    Manifest {
        /// The manifest or folder.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// A shard count or index out of range, or unreadable.
    #[error("{given}: {expected}")]
    Shard {
        /// Where the number came from and its value, e.g. `--shards 0` or `SLURM_ARRAY_TASK_ID="x"`.
        given: String,
        /// What was expected.
        expected: String,
    },
    /// No shard index was given, nor found in the environment.
    #[error("no shard given: pass --shard I, or run as a Slurm array task (SLURM_ARRAY_TASK_ID) or a Kubernetes Indexed Job (JOB_COMPLETION_INDEX)")]
    NoShard,
}

/// Plans `spec` (a sweep spec, its `spec_dir` set) in `shards` shards: checks the base experiment
/// and every axis, resolves the friction axes' joints, and draws the points.
pub fn plan(spec: &SweepExperiment, source: &str, shards: usize) -> Result<Manifest, SweepError> {
    let sweep = &spec.sweep;
    if !(1..=MAX_SHARDS).contains(&shards) {
        return Err(SweepError::Shard {
            given: format!("--shards {shards}"),
            expected: format!("expected from 1 to {MAX_SHARDS} shards"),
        });
    }
    let count = sweep.validate(source, spec.base.payload.is_some())?;
    // The base experiment must be valid as it stands (its robot, trajectory and sizing).
    let arm = prepare(&spec.base, source)?;
    let drives: Vec<String> = arm
        .joints
        .iter()
        .filter(|j| j.is_drive())
        .map(|j| j.name.clone())
        .collect();
    let mut axes = Vec::new();
    for (k, axis) in sweep.axes.iter().enumerate() {
        for j in &axis.joints {
            if !drives.contains(j) {
                return Err(SetupError::field(
                    source,
                    format!("sweep.axes[{k}].joints"),
                    format!("\"{j}\""),
                    format!("a drive of the robot: {}", drives.join(", ")),
                )
                .into());
            }
        }
        let joints = if axis.parameter == Parameter::FrictionVariation && axis.joints.is_empty() {
            drives.clone()
        } else {
            axis.joints.clone()
        };
        axes.push(AxisColumn {
            name: axis.name(),
            parameter: axis.parameter,
            joints,
        });
    }
    let points = draw_points(sweep, &axes, count);
    Ok(Manifest {
        format: MANIFEST_FORMAT,
        armsim_version: env!("CARGO_PKG_VERSION").to_string(),
        source: source.to_string(),
        experiment: spec.with_absolute_paths().to_toml(),
        axes,
        shards,
        points,
    })
}

/// A planned sweep folder.
#[derive(Debug, Clone)]
pub struct SweepDir {
    /// The folder.
    pub root: PathBuf,
    /// Its manifest.
    pub manifest: Manifest,
    /// The base experiment, parsed from the manifest (without its `[sweep]` table).
    pub base: ExperimentSpec,
    /// The manifest's `[sweep]` table.
    pub sweep: SweepSpec,
    /// The plan's mark ([`Manifest::plan_hash`]).
    pub plan: String,
}

/// The manifest's path in `dir`.
pub fn manifest_path(dir: &Path) -> PathBuf {
    dir.join("manifest.json")
}

impl SweepDir {
    /// Writes `manifest` into `dir`. An existing manifest of the same points is kept (with the new
    /// shard count) and so are its points; one of other points is refused unless `force`, which
    /// removes its points and merged results.
    pub fn create(dir: &Path, manifest: Manifest, force: bool) -> Result<Self, SweepError> {
        let path = manifest_path(dir);
        if path.exists() {
            match SweepDir::open(dir) {
                Ok(old) if old.manifest.same_points(&manifest) => {}
                _ if force => {
                    for sub in ["points", "plots"] {
                        let p = dir.join(sub);
                        if p.exists() {
                            std::fs::remove_dir_all(&p).map_err(|source| OutputError::Io {
                                path: p.clone(),
                                source,
                            })?;
                        }
                    }
                    for f in crate::merge::MERGED_FILES {
                        let _ = std::fs::remove_file(dir.join(f));
                    }
                }
                _ => {
                    return Err(SweepError::Manifest {
                        path,
                        message: "holds another sweep's plan (other points or another experiment): choose another --out, or pass --force to replace it and its points".into(),
                    })
                }
            }
        } else if dir.exists()
            && std::fs::read_dir(dir)
                .map(|mut d| d.next().is_some())
                .unwrap_or(false)
            && !force
        {
            return Err(SweepError::Manifest {
                path: dir.to_path_buf(),
                message: "exists and is not a sweep folder: choose another --out or pass --force"
                    .into(),
            });
        }
        let text = serde_json::to_string_pretty(&manifest).unwrap_or_default();
        write_atomic(&path, text.as_bytes(), true)?;
        SweepDir::open(dir)
    }

    /// Opens a planned folder.
    pub fn open(dir: &Path) -> Result<Self, SweepError> {
        let path = manifest_path(dir);
        let bad = |message: String| SweepError::Manifest {
            path: path.clone(),
            message,
        };
        let text = armsim_output::limits::read_text(&path, armsim_output::limits::MAX_TEXT_BYTES)
            .map_err(|e| {
            bad(format!(
                "{e}: is {} a folder that `armsim sweep plan` wrote?",
                dir.display()
            ))
        })?;
        let manifest: Manifest =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a manifest: {e}")))?;
        if manifest.format != MANIFEST_FORMAT {
            return Err(bad(format!(
                "manifest format {} (this armsim reads {MANIFEST_FORMAT}): plan it again",
                manifest.format
            )));
        }
        if !(1..=MAX_SHARDS).contains(&manifest.shards) {
            return Err(bad(format!(
                "`shards` = {}: expected from 1 to {MAX_SHARDS} shards",
                manifest.shards
            )));
        }
        if manifest.points.len() > crate::spec::MAX_POINTS {
            return Err(bad(format!(
                "{} points, more than the ceiling of {} points a plan may have",
                manifest.points.len(),
                crate::spec::MAX_POINTS
            )));
        }
        // A manifest edited by hand must still name every axis at every point, in order.
        for (i, p) in manifest.points.iter().enumerate() {
            let keys: Vec<&String> = p.params.keys().collect();
            let mut axes: Vec<&String> = manifest.axes.iter().map(|a| &a.name).collect();
            axes.sort();
            if p.index != i || keys != axes || p.params.values().any(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "point {i}: expected index {i} and a finite value for each of the axes {}: plan it again",
                    manifest
                        .axes
                        .iter()
                        .map(|a| a.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        }
        let SweepExperiment { base, sweep } =
            parse_sweep_spec(&manifest.experiment, &path.display().to_string())?;
        Ok(SweepDir {
            root: dir.to_path_buf(),
            plan: manifest.plan_hash(),
            manifest,
            base,
            sweep,
        })
    }

    /// Where point `index`'s result goes.
    pub fn point_path(&self, index: usize) -> PathBuf {
        self.root.join("points").join(format!("{index:06}.json"))
    }

    /// Where point `index` keeps its CSVs (with the sweep's `csv = true`).
    pub fn csv_dir(&self, index: usize) -> PathBuf {
        self.root.join("points").join(format!("{index:06}"))
    }

    /// Point `index`'s result, if it was written for this plan.
    pub fn read_point(&self, index: usize) -> Option<PointResult> {
        self.read_point_file(index).ok().flatten()
    }

    /// Point `index`'s result: `Ok(None)` where it has no file, an error naming the file where it
    /// has one that is unreadable or not this plan's (another plan's mark, index or values).
    pub fn read_point_file(&self, index: usize) -> Result<Option<PointResult>, SweepError> {
        let path = self.point_path(index);
        if !path.exists() {
            return Ok(None);
        }
        let bad = |message: String| SweepError::Manifest {
            path: path.clone(),
            message,
        };
        let text = armsim_output::limits::read_text(&path, armsim_output::limits::MAX_TEXT_BYTES)
            .map_err(bad)?;
        let r: PointResult =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a point file: {e}")))?;
        if r.plan != self.plan {
            return Err(bad(format!(
                "made by another plan (its mark `{}`, this folder's `{}`): remove it, or merge it in the folder that planned it",
                r.plan, self.plan
            )));
        }
        let planned = self.manifest.points.get(index).map(|p| &p.params);
        if r.index != index || Some(&r.params) != planned {
            return Err(bad(format!(
                "holds point {} with other axis values than this plan's point {index}",
                r.index
            )));
        }
        self.check_csv_mark(index)?;
        Ok(Some(r))
    }

    /// A point's kept CSV folder, where there is one, must carry this plan's mark: CSVs that
    /// another plan made (copied in, or left by a folder planned again) are never taken for this
    /// plan's.
    fn check_csv_mark(&self, index: usize) -> Result<(), SweepError> {
        let dir = self.csv_dir(index);
        if !dir.is_dir() {
            return Ok(());
        }
        let mark_path = dir.join(crate::point::CSV_MARK_FILE);
        let bad = |message: String| SweepError::Manifest {
            path: dir.clone(),
            message,
        };
        let mark = armsim_output::limits::read_text(&mark_path, 4096).map_err(|e| {
            bad(format!(
                "kept CSVs without this plan's mark ({}: {e}): remove the folder, and run the point again",
                crate::point::CSV_MARK_FILE
            ))
        })?;
        if mark.trim() != self.plan {
            return Err(bad(format!(
                "kept CSVs made by another plan (their mark `{}`, this folder's `{}`): remove the folder, and run the point again",
                mark.trim(),
                self.plan
            )));
        }
        Ok(())
    }

    /// The points of `indices` without a result yet.
    pub fn missing(&self, indices: &[usize]) -> Vec<usize> {
        indices
            .iter()
            .copied()
            .filter(|&i| self.read_point(i).is_none())
            .collect()
    }

    /// Removes what a killed writer left of the points of `todo`: their temporary files
    /// (`.NNNNNN.json.tmp-PID`). Only the shard that owns a point writes it, so no live writer's
    /// file is touched.
    fn remove_stale_writes(&self, todo: &[usize]) {
        let Ok(entries) = std::fs::read_dir(self.root.join("points")) else {
            return;
        };
        let todo: std::collections::BTreeSet<usize> = todo.iter().copied().collect();
        for e in entries.filter_map(Result::ok) {
            let name = e.file_name().to_string_lossy().into_owned();
            let index = name
                .strip_prefix('.')
                .and_then(|n| n.split_once(".json.tmp-"))
                .and_then(|(i, _)| i.parse::<usize>().ok());
            if index.is_some_and(|i| todo.contains(&i)) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }

    /// Runs the points of `indices` that have no result yet, in parallel (rayon's pool), each
    /// written as it finishes. Networks are trained once per distinct drive, PD, protocol and seed
    /// (through `cache` when given). Stops between points on `cancel`. Returns the number of points
    /// run now.
    pub fn run_points(
        &self,
        indices: &[usize],
        cache: Option<&Path>,
        cancel: &AtomicBool,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<usize, SweepError> {
        let todo = self.missing(indices);
        // The points are written under the sweep folder, through no symbolic link out of it.
        armsim_output::names::contained(&self.root, &["points"]).map_err(|e| {
            SweepError::Manifest {
                path: self.root.join("points"),
                message: e.to_string(),
            }
        })?;
        self.remove_stale_writes(&todo);
        // Messages name the spec as it was planned, not this folder: a point's result must not
        // depend on where the sweep runs.
        let source = self.manifest.source.clone();
        let engine = engine_factory(self.base.engine);
        if todo.is_empty() {
            return Ok(0);
        }
        // The base experiment fails here only for reasons no point can help (a robot file missing
        // on this machine): an error, not a refused point.
        check_engine(&prepare(&self.base, &source)?)?;
        // The networks each distinct training setup needs, trained once.
        let mut trained: BTreeMap<String, ArmModel> = BTreeMap::new();
        let mut ready: Vec<(usize, Result<String, String>)> = Vec::new();
        for &i in &todo {
            if cancel.load(Ordering::Relaxed) {
                break;
            }
            let spec = self.spec_of(i);
            match prepare(&spec, &source).and_then(|arm| {
                check_engine(&arm)?;
                Ok(arm)
            }) {
                Err(e) => ready.push((i, Err(e.to_string()))),
                Ok(mut arm) => {
                    let key = training_key(&arm);
                    if !trained.contains_key(&key) {
                        if needs_networks(&arm.spec) {
                            // Ctrl-C stops the training within an epoch; the networks finished
                            // stay in the cache, and no point is run.
                            match train_networks_until(&mut arm, cache, cancel, &|| {}) {
                                Err(SetupError::TrainingInterrupted { .. }) => break,
                                r => {
                                    r?;
                                }
                            }
                        }
                        trained.insert(key.clone(), arm);
                    }
                    ready.push((i, Ok(key)));
                }
            }
        }
        let done = AtomicUsize::new(0);
        let total = ready.len();
        let keep_csv = self.sweep.csv;
        let results: Vec<Result<bool, SweepError>> = ready
            .par_iter()
            .map(|(i, key)| {
                if cancel.load(Ordering::Relaxed) {
                    return Ok(false);
                }
                let params = &self.manifest.points[*i].params;
                let result = match key {
                    Err(message) => Some(refused(*i, params, message.clone())),
                    Ok(key) => {
                        let mut arm = prepare(&self.spec_of(*i), &source)?;
                        let nets = &trained[key];
                        for (joint, from) in arm.joints.iter_mut().zip(&nets.joints) {
                            joint.net = from.net.clone();
                            joint.network_quality = from.network_quality.clone();
                        }
                        let csv = keep_csv.then(|| self.csv_dir(*i));
                        let csv = csv.as_deref().map(|d| (d, self.plan.as_str()));
                        run_point(&arm, *i, params, engine.as_ref(), cancel, csv)?
                    }
                };
                let Some(result) = result else {
                    return Ok(false);
                };
                let result = PointResult {
                    plan: self.plan.clone(),
                    ..result
                };
                let text = serde_json::to_string(&result).unwrap_or_default();
                write_atomic(&self.point_path(*i), text.as_bytes(), true)?;
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                Ok(true)
            })
            .collect();
        let mut ran = 0;
        for r in results {
            if r? {
                ran += 1;
            }
        }
        Ok(ran)
    }

    /// Point `index`'s experiment.
    pub fn spec_of(&self, index: usize) -> ExperimentSpec {
        let mut spec = point_spec(
            &self.base,
            &self.manifest.axes,
            &self.manifest.points[index],
        );
        spec.outputs.csv = self.sweep.csv;
        spec
    }
}

/// Whether a spec's modes or studies use the networks.
fn needs_networks(spec: &ExperimentSpec) -> bool {
    spec.studies
        || spec
            .modes
            .iter()
            .any(|m| *m != armsim_control::CompensationMode::None)
}

/// Everything a point's networks are trained for: each joint's training drive, friction law, PD and
/// operating range, the trainer, the patterns and the seed.
fn training_key(arm: &ArmModel) -> String {
    let joints: Vec<serde_json::Value> = arm
        .joints
        .iter()
        .map(|j| {
            serde_json::json!({
                "drive": j.training_drive,
                "friction_law": j.training_law,
                "pd": j.pd,
                "range": j.operating_range,
            })
        })
        .collect();
    serde_json::json!({
        "joints": joints,
        "training": arm.spec.training,
        "patterns": arm.spec.patterns,
        "seed": arm.spec.seed,
        "networks": needs_networks(&arm.spec),
    })
    .to_string()
}

/// The shard to run: `flag`, else `SLURM_ARRAY_TASK_ID`, else `JOB_COMPLETION_INDEX` (Kubernetes
/// Indexed Jobs); checked against `shards`.
pub fn shard_index(
    flag: Option<usize>,
    env: &dyn Fn(&str) -> Option<String>,
    shards: usize,
) -> Result<usize, SweepError> {
    let (index, from) = match flag {
        Some(i) => (i, "--shard".to_string()),
        None => {
            let mut found = None;
            for var in ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"] {
                if let Some(v) = env(var) {
                    let i = v.trim().parse::<usize>().map_err(|_| SweepError::Shard {
                        given: format!("{var}={v:?}"),
                        expected: format!(
                            "expected a shard index, a whole number from 0 to {}",
                            shards - 1
                        ),
                    })?;
                    found = Some((i, var.to_string()));
                    break;
                }
            }
            found.ok_or(SweepError::NoShard)?
        }
    };
    if index >= shards {
        return Err(SweepError::Shard {
            given: format!("{from} = {index}"),
            expected: format!("the plan has {shards} shards (0 to {})", shards - 1),
        });
    }
    Ok(index)
}
