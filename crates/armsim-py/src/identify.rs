//! `armsim.identify` and `armsim.synthesize_log`: `armsim identify` from Python, the same
//! identification (armsim-identify's job) with its findings as a dict.

use std::path::{Path, PathBuf};

use armsim_identify::dynamic::DEFAULT_WINDOW_S;
use armsim_identify::job::{check_options, identify_log, paper_drive, BadOption, Found, Method};
use armsim_identify::log::BenchLog;
use armsim_identify::output::write_report;
use armsim_identify::synthesize::{synthesize, Bench};
use armsim_model::ActuatorFile;
use armsim_output::write_atomic;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde_json::json;

use crate::armsim_error;

fn bad_option(b: BadOption) -> PyErr {
    PyValueError::new_err(format!(
        "{} = {}: expected {}",
        b.option, b.value, b.expected
    ))
}

fn loads<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?
        .call_method1("loads", (value.to_string(),))
}

/// The findings of an identification, as [`identify`] returns them.
fn findings(
    log: &Path,
    method: Method,
    found: &Found,
    text: &str,
    actuator: &ActuatorFile,
    out: Option<&Path>,
) -> Result<serde_json::Value, String> {
    let mut d = json!({
        "method": method.name(),
        "log": log.display().to_string(),
        "actuator_toml": text,
        "actuator": serde_json::to_value(actuator).map_err(|e| e.to_string())?,
        "out": out.map(|o| o.display().to_string()),
    });
    let extra = match found {
        Found::Plateaus { plateaus, law } => {
            let f = armsim_actuator::FrictionModel::new(law.params).map_err(|e| e.to_string())?;
            let sense = |s: &armsim_identify::fit::SenseFit| {
                json!({
                    "dry": s.dry, "viscous": s.viscous, "quadratic": s.quadratic, "se": s.se,
                    "rms": s.rms, "points": s.points, "band_points": s.band_points,
                    "velocity_limit": s.velocity_limit,
                })
            };
            json!({
                "plateaus": plateaus.len(),
                "pos": sense(&law.pos),
                "neg": sense(&law.neg),
                "velocity_limit": f.velocity_limit(),
                "stiction_torque": f.stiction_torque(),
                "high_speed": law.high_speed.map(|(slope, se, points)| json!({"slope": slope, "se": se, "points": points})),
            })
        }
        Found::Dynamic(fit) => {
            let sense = |s: &armsim_identify::dynamic::DynamicSense| {
                json!({
                    "dry": s.coefficients[0], "viscous": s.coefficients[1],
                    "quadratic": s.coefficients[2], "se": s.se, "rms": s.rms, "samples": s.samples,
                })
            };
            json!({
                "pos": sense(&fit.pos),
                "neg": sense(&fit.neg),
                "window_s": fit.window_s,
                "min_speed": fit.min_speed,
            })
        }
    };
    if let (Some(d), serde_json::Value::Object(e)) = (d.as_object_mut(), extra) {
        d.extend(e);
    }
    Ok(d)
}

/// A drive's friction from a bench log, as `armsim identify LOG` finds it: `method` "plateaus"
/// (constant-torque plateaus; `stuck_velocity` \[rad/s\], default from the gap in the speeds) or
/// "dynamic" (any excitation; needs `drive`, `window` \[s\]). `drive` is an actuator file (default:
/// the paper's drive). With `out` the identified actuator file is written there (refused if it
/// exists, unless `force`), and with `report` report.md and its plots into that folder. Returns
/// the findings: method, log, actuator_toml (the file's text), actuator (it as a dict), out, and
/// per sense `pos`/`neg` the coefficients dry \[N·m\], viscous \[N·m·s/rad\], quadratic
/// \[N·m·s²/rad²\] with their standard errors `se` and RMS \[N·m\]; plateaus also gives
/// velocity_limit \[rad/s\] and stiction_torque \[N·m\], dynamic window_s and min_speed.
#[pyfunction]
#[pyo3(signature = (log_path, method = "plateaus", drive = None, stuck_velocity = None, window = DEFAULT_WINDOW_S, out = None, report = None, force = false))]
pub fn identify<'py>(
    py: Python<'py>,
    log_path: PathBuf,
    method: &str,
    drive: Option<PathBuf>,
    stuck_velocity: Option<f64>,
    window: f64,
    out: Option<PathBuf>,
    report: Option<PathBuf>,
    force: bool,
) -> PyResult<Bound<'py, PyAny>> {
    check_options(window, stuck_velocity, &Bench::default()).map_err(bad_option)?;
    let method = match method {
        "plateaus" => Method::Plateaus { stuck_velocity },
        "dynamic" if drive.is_none() => return Err(PyValueError::new_err(
            "method = \"dynamic\" needs drive = an actuator file: I_eq (rotor and link inertia, gear ratio) and θ̇_lim come from it",
        )),
        "dynamic" => Method::Dynamic { window_s: window },
        other => {
            return Err(PyValueError::new_err(format!(
                "method = {other:?}: expected \"plateaus\" or \"dynamic\""
            )))
        }
    };
    if let Some(o) = &out {
        if o.exists() && !force {
            return Err(armsim_error(format!(
                "{} already exists: pass force=True to replace it",
                o.display()
            )));
        }
    }
    if let Some(r) = &report {
        if r.exists() && !r.is_dir() {
            return Err(armsim_error(format!(
                "report = {}: that is a file; expected a folder to write report.md and its plots into",
                r.display()
            )));
        }
    }
    let value = py
        .detach(|| -> Result<serde_json::Value, String> {
            let base = match &drive {
                Some(p) => ActuatorFile::load(p).map_err(|e| e.to_string())?,
                None => paper_drive().map_err(|e| e.to_string())?,
            };
            let log = BenchLog::read(&log_path).map_err(|e| e.to_string())?;
            let name = out
                .clone()
                .unwrap_or_else(|| log_path.with_extension("actuator.toml"));
            let id =
                identify_log(&log_path, &log, &base, method, &name).map_err(|e| e.to_string())?;
            if let Some(o) = &out {
                write_atomic(o, id.actuator_toml.as_bytes(), force).map_err(|e| e.to_string())?;
            }
            if let (Some(r), Found::Plateaus { plateaus, law }) = (&report, &id.found) {
                write_report(r, &log_path, plateaus, law, force).map_err(|e| e.to_string())?;
            }
            findings(
                &log_path,
                method,
                &id.found,
                &id.actuator_toml,
                &id.actuator,
                out.as_deref(),
            )
        })
        .map_err(armsim_error)?;
    loads(py, &value)
}

/// A plateau bench log of `actuator`'s drive, as `armsim identify --synthesize ACTUATOR --out
/// OUT` writes it (refused if `out` exists, unless `force`): `encoder_counts` per rotor
/// revolution, `torque_noise` a fraction of the level, `seed`, `high_speed_levels` per sense beyond
/// the junction. Returns rows, duration_s and out.
#[pyfunction]
#[pyo3(signature = (actuator, out, encoder_counts = 4096, torque_noise = 0.01, seed = 1, high_speed_levels = 0, force = false))]
pub fn synthesize_log<'py>(
    py: Python<'py>,
    actuator: PathBuf,
    out: PathBuf,
    encoder_counts: u32,
    torque_noise: f64,
    seed: u64,
    high_speed_levels: usize,
    force: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let bench = Bench {
        encoder_counts,
        torque_noise,
        seed,
        high_speed_levels,
        ..Default::default()
    };
    check_options(DEFAULT_WINDOW_S, None, &bench).map_err(bad_option)?;
    if out.exists() && !force {
        return Err(armsim_error(format!(
            "{} already exists: pass force=True to replace it",
            out.display()
        )));
    }
    let value = py
        .detach(|| -> Result<serde_json::Value, String> {
            let file = ActuatorFile::load(&actuator).map_err(|e| e.to_string())?;
            let log = synthesize(&file.drive, &bench)
                .map_err(|e| format!("{}: {e}", actuator.display()))?;
            write_atomic(&out, log.to_csv().as_bytes(), force).map_err(|e| e.to_string())?;
            Ok(json!({
                "rows": log.len(),
                "duration_s": log.time.last().copied().unwrap_or(0.0),
                "out": out.display().to_string(),
            }))
        })
        .map_err(armsim_error)?;
    loads(py, &value)
}
