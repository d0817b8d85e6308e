//! `armsim.Experiment` and `armsim.Run`: an arm experiment from the same spec `armsim run` reads,
//! run by the same code (networks from the same cache), with the samples as numpy arrays.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use armsim_arm::experiment::{run_experiment_to, summarize};
use armsim_arm::report::write_experiment;
use armsim_arm::setup::{check_engine, default_cache_dir, engine_factory, prepare, train_networks};
use armsim_arm::spec::ExperimentSpec;
use armsim_control::CompensationMode;
use armsim_output::StagedDir;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{armsim_error, interruptible};

/// An experiment spec, parsed and checked as `armsim run` checks it.
#[pyclass(module = "armsim._native", frozen)]
pub struct Experiment {
    pub(crate) spec: ExperimentSpec,
    pub(crate) source: String,
}

#[pymethods]
impl Experiment {
    /// A spec from a TOML file's path, or from TOML text (anything with a newline, or that is not
    /// a file). A file's relative paths (`robot`, `file` segments) are read beside it, text's from
    /// the current directory, as `armsim run` does.
    #[staticmethod]
    fn from_toml(path_or_text: &str) -> PyResult<Self> {
        let as_path = Path::new(path_or_text);
        let is_path = !path_or_text.contains('\n') && as_path.is_file();
        let (text, source) = if is_path {
            let text =
                armsim_output::limits::read_text(as_path, armsim_output::limits::MAX_TEXT_BYTES)
                    .map_err(|e| armsim_error(format!("{path_or_text}: {e}")))?;
            (text, path_or_text.to_string())
        } else if !path_or_text.contains(['\n', '=']) {
            return Err(armsim_error(format!(
                "{path_or_text}: no such file (give a spec's path or its TOML text)"
            )));
        } else {
            (path_or_text.to_string(), "<toml text>".to_string())
        };
        let mut spec = ExperimentSpec::parse(&text, &source).map_err(armsim_error)?;
        if is_path {
            if let Some(dir) = as_path.parent() {
                spec.spec_dir = dir.to_path_buf();
            }
        }
        if spec.sweep.is_some() {
            return Err(armsim_error(format!(
                "{source}: has a `[sweep]` table: run it with `armsim sweep {source} --out DIR` (or remove the table to run the experiment once)"
            )));
        }
        spec.validate(&source).map_err(armsim_error)?;
        Ok(Experiment { spec, source })
    }

    /// Where the spec came from: its path, or `<toml text>`.
    #[getter]
    fn source(&self) -> String {
        self.source.clone()
    }

    /// The modes it compares, in order: `none`, `nn`, `nn_fuzzy`, `model_fuzzy`.
    #[getter]
    fn modes(&self) -> Vec<String> {
        self.spec
            .modes
            .iter()
            .map(|m| m.name().to_string())
            .collect()
    }

    /// Repetitions per mode.
    #[getter]
    fn repetitions(&self) -> usize {
        self.spec.repetitions
    }

    /// The engine: `rapier` or `featherstone`.
    #[getter]
    fn engine(&self) -> String {
        self.spec.engine.name().to_string()
    }

    /// Runs it: trains (or takes from the cache) the networks, runs every mode's repetitions and
    /// summarises them, as `armsim run` does. `engine` overrides the spec's; `threads` (default:
    /// all cores) does not change a number; with `out` the run folder `armsim run --out` writes is
    /// written there (but for the video: `armsim render OUT` makes it), refusing an existing
    /// folder unless `force`. Ctrl-C stops between repetitions and raises KeyboardInterrupt, with
    /// what finished written to `out`.
    #[pyo3(signature = (engine = None, threads = None, out = None, progress = true, force = false))]
    fn run(
        &self,
        py: Python<'_>,
        engine: Option<&str>,
        threads: Option<usize>,
        out: Option<PathBuf>,
        progress: bool,
        force: bool,
    ) -> PyResult<Run> {
        let mut spec = self.spec.clone();
        if let Some(e) = engine {
            spec.engine = crate::engine_kind(e)?;
        }
        let mut pool = rayon::ThreadPoolBuilder::new();
        if let Some(n) = threads {
            if n == 0 || n > 4096 {
                return Err(PyValueError::new_err(format!(
                    "threads = {n}: expected from 1 to 4096"
                )));
            }
            pool = pool.num_threads(n);
        }
        let pool = pool.build().map_err(armsim_error)?;
        let source = self.source.clone();
        let outcome = interruptible(py, |cancel| {
            pool.install(|| execute(&spec, &source, out, force, cancel, progress))
        });
        if progress {
            eprintln!();
        }
        outcome
    }

    fn __repr__(&self) -> String {
        format!(
            "Experiment({:?}, engine={:?}, modes={:?}, repetitions={})",
            self.source,
            self.spec.engine.name(),
            self.modes(),
            self.spec.repetitions
        )
    }
}

/// A scratch folder for a run's CSVs without `out`, removed with the [`Run`].
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Result<Self, String> {
        static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("armsim-py-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        Ok(Scratch(dir))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The CLI's `armsim run`, but for the video and its printing.
fn execute(
    spec: &ExperimentSpec,
    source: &str,
    out: Option<PathBuf>,
    force: bool,
    cancel: &AtomicBool,
    progress: bool,
) -> Result<Run, String> {
    let text = |e: &dyn std::fmt::Display| e.to_string();
    let start = Instant::now();
    let mut arm = prepare(spec, source).map_err(|e| text(&e))?;
    check_engine(&arm).map_err(|e| text(&e))?;
    let factory = engine_factory(spec.engine);
    let needs_networks = spec.studies || spec.modes.iter().any(|m| *m != CompensationMode::None);
    if needs_networks {
        train_networks(&mut arm, default_cache_dir().as_deref()).map_err(|e| text(&e))?;
    }
    let (staged, scratch) = match &out {
        Some(o) => (
            Some(StagedDir::create(o, force).map_err(|e| text(&e))?),
            None,
        ),
        None => (None, Some(Scratch::new()?)),
    };
    let root = match (&staged, &scratch) {
        (Some(s), _) => s.path().to_path_buf(),
        (None, Some(s)) => s.0.clone(),
        (None, None) => unreachable!("one of the two is made above"),
    };
    let csv_dir = root.join("csv");
    let loop_start = Instant::now();
    let show = |done: usize, total: usize| {
        if progress {
            eprint!("\rarmsim: {done}/{total} repetitions");
        }
    };
    let runs = run_experiment_to(
        &arm,
        factory.as_ref(),
        cancel,
        &show,
        spec.outputs.csv.then_some(csv_dir.as_path()),
    )
    .map_err(|e| format!("the run stopped: {e}"))?;
    let loop_time = loop_start.elapsed().as_secs_f64();
    let (studies, rehearsal) =
        armsim_arm::studies::side_runs(&arm, source, factory.as_ref(), &runs, cancel)
            .map_err(|e| text(&e))?;
    let mut summary = summarize(&arm, &runs, loop_time);
    summary.wall_time_s = start.elapsed().as_secs_f64();
    let out_dir = match staged {
        Some(s) => {
            write_experiment(
                &arm,
                &runs,
                &summary,
                studies.as_ref(),
                rehearsal.as_ref(),
                &s,
            )
            .map_err(|e| text(&e))?;
            Some(s.commit().map_err(|e| text(&e))?)
        }
        None => None,
    };
    let csv_root = match &out_dir {
        Some(d) => d.join("csv"),
        None => csv_dir,
    };
    Ok(Run {
        summary_json: serde_json::to_string(&summary).map_err(|e| text(&e))?,
        csv_root: spec.outputs.csv.then_some(csv_root),
        out: out_dir,
        modes: spec.modes.iter().map(|m| m.name().to_string()).collect(),
        repetitions: runs.iter().map(|r| r.repetitions.len()).collect(),
        complete: summary.complete,
        model: arm.model.clone(),
        dead_band_deg: spec.fuzzy_dead_band_deg,
        _scratch: scratch,
    })
}

/// A finished run: its summary (summary.json's content) and its samples.
#[pyclass(module = "armsim._native", frozen)]
pub struct Run {
    summary_json: String,
    csv_root: Option<PathBuf>,
    out: Option<PathBuf>,
    modes: Vec<String>,
    repetitions: Vec<usize>,
    complete: bool,
    /// The run's robot (for snapshots and videos).
    pub(crate) model: armsim_model::RobotModel,
    /// The fuzzy dead band \[deg\] (the error chart's band).
    pub(crate) dead_band_deg: f64,
    _scratch: Option<Scratch>,
}

impl Run {
    /// The recording of `mode`'s repetition (1-based, negative from the last), or why not.
    pub(crate) fn recording_path(
        &self,
        mode: &str,
        repetition: isize,
    ) -> PyResult<(PathBuf, isize)> {
        let Some(root) = &self.csv_root else {
            return Err(armsim_error(
                "this run kept no samples: its spec has `outputs.csv = false`",
            ));
        };
        let Some(m) = self.modes.iter().position(|x| x == mode) else {
            return Err(PyValueError::new_err(format!(
                "mode {mode:?}: expected one of the run's modes {:?}",
                self.modes
            )));
        };
        let n = self.repetitions[m] as isize;
        let rep = if repetition < 0 {
            n + 1 + repetition
        } else {
            repetition
        };
        if !(1..=n).contains(&rep) {
            return Err(PyValueError::new_err(format!(
                "repetition {repetition}: {mode} ran {n} repetitions (1 to {n}, or -1 for the last)"
            )));
        }
        Ok((root.join(mode).join(format!("rep{rep:02}.csv")), rep))
    }
}

#[pymethods]
impl Run {
    /// summary.json as a dict: every figure of the run (docs/reference/outputs.md).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?
            .call_method1("loads", (&self.summary_json,))
    }

    /// summary.json's text (compact).
    #[getter]
    fn summary_json(&self) -> String {
        self.summary_json.clone()
    }

    /// The run folder, where `out` was given.
    #[getter]
    fn out(&self) -> Option<PathBuf> {
        self.out.clone()
    }

    /// Whether every repetition ran (false after Ctrl-C).
    #[getter]
    fn complete(&self) -> bool {
        self.complete
    }

    /// The samples of `mode`'s repetition `repetition` (1-based as in the report and the file
    /// names; negative counts from the last, the default −1): a dict from each recording column
    /// (`t_s`, then `JOINT.q_rad`, `JOINT.e_rad`, … as in csv/MODE/repNN.csv) to a float64 array
    /// of shape (rows,), one row every `outputs.csv_every` control periods.
    #[pyo3(signature = (mode, repetition = -1))]
    fn samples<'py>(
        &self,
        py: Python<'py>,
        mode: &str,
        repetition: isize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (path, _) = self.recording_path(mode, repetition)?;
        let columns = read_recording(&path).map_err(armsim_error)?;
        let d = PyDict::new(py);
        for (name, values) in columns {
            d.set_item(name, PyArray1::from_vec(py, values))?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Run(modes={:?}, repetitions={:?}, complete={}, out={:?})",
            self.modes, self.repetitions, self.complete, self.out
        )
    }
}

/// A recording's columns: (header, values), in the file's order.
fn read_recording(path: &Path) -> Result<Vec<(String, Vec<f64>)>, String> {
    let text = armsim_output::limits::read_text(path, u64::MAX)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header = lines
        .next()
        .ok_or_else(|| format!("{}: empty recording", path.display()))?;
    let mut columns: Vec<(String, Vec<f64>)> = header
        .split(',')
        .map(|h| (h.to_string(), Vec::new()))
        .collect();
    for (k, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != columns.len() {
            return Err(format!(
                "{}:{}: {} cells, expected {}",
                path.display(),
                k + 2,
                cells.len(),
                columns.len()
            ));
        }
        for ((name, col), cell) in columns.iter_mut().zip(cells) {
            col.push(
                cell.trim().parse::<f64>().map_err(|e| {
                    format!("{}:{}: `{name}` = {cell:?}: {e}", path.display(), k + 2)
                })?,
            );
        }
    }
    Ok(columns)
}
