//! One identification as `armsim identify` and Python's `armsim.identify` both run it: the
//! options checked, the method run on a log, and the identified actuator file checked to load
//! back. Writing the file and the report, and printing, stay with the caller.

use std::path::Path;

use armsim_model::ActuatorFile;

use crate::dynamic::{fit_dynamic, DynamicFit};
use crate::fit::{identify_law, Identified};
use crate::log::BenchLog;
use crate::output::actuator_toml;
use crate::plateaus::{plateaus, Plateau};
use crate::synthesize::Bench;
use crate::IdentifyError;

/// How the law is found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// From plateaus of constant torque; a plateau slower than `stuck_velocity` \[rad/s\] is stuck
    /// (`None`: found from the gap in the speeds).
    Plateaus {
        /// \[rad/s\]
        stuck_velocity: Option<f64>,
    },
    /// From any excitation, `T_at = T_m − I_eq θ̈_r`, θ̈_r a least-squares slope over `window_s`.
    Dynamic {
        /// The differentiator window \[s\].
        window_s: f64,
    },
}

impl Method {
    /// The name the CLI's `--method` and Python's `method=` take.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Plateaus { .. } => "plateaus",
            Method::Dynamic { .. } => "dynamic",
        }
    }
}

/// What a method found.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per identification: boxing would buy nothing
pub enum Found {
    /// The plateaus and the law fitted to them.
    Plateaus {
        /// The log's plateaus.
        plateaus: Vec<Plateau>,
        /// The law per sense.
        law: Identified,
    },
    /// The dynamic fit.
    Dynamic(DynamicFit),
}

/// An identification: the actuator file to write (it loads back) and what was found.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The identified actuator file, TOML with its provenance in comments.
    pub actuator_toml: String,
    /// The identified file, parsed back.
    pub actuator: ActuatorFile,
    /// What the method found.
    pub found: Found,
}

/// An option out of its range: `option` (snake case, as Python spells it; the CLI writes
/// `--option-name`), the value given, and what was expected.
#[derive(Debug, Clone, PartialEq)]
pub struct BadOption {
    /// The option, snake case.
    pub option: &'static str,
    /// The value given, as written.
    pub value: String,
    /// What was expected.
    pub expected: &'static str,
}

/// Checks the options of an identification and of a synthesized bench.
pub fn check_options(
    window_s: f64,
    stuck_velocity: Option<f64>,
    bench: &Bench,
) -> Result<(), BadOption> {
    let bad = |option, value: String, expected| {
        Err(BadOption {
            option,
            value,
            expected,
        })
    };
    if !(bench.torque_noise.is_finite() && (0.0..=1.0).contains(&bench.torque_noise)) {
        return bad(
            "torque_noise",
            bench.torque_noise.to_string(),
            "a fraction from 0 to 1",
        );
    }
    if bench.encoder_counts == 0 {
        return bad(
            "encoder_counts",
            "0".into(),
            "at least 1 count per revolution",
        );
    }
    if !(window_s.is_finite() && window_s > 0.0 && window_s <= 3600.0) {
        return bad(
            "window",
            window_s.to_string(),
            "a positive time of at most 3600 s",
        );
    }
    if let Some(v) = stuck_velocity {
        if !(v.is_finite() && v > 0.0 && v <= 1e3) {
            return bad(
                "stuck_velocity",
                v.to_string(),
                "a positive speed of at most 1000 rad/s",
            );
        }
    }
    Ok(())
}

/// The paper's drive (assets/actuators/paper.toml, built in): the base where no drive is given.
pub fn paper_drive() -> Result<ActuatorFile, IdentifyError> {
    let text = include_str!("../../../assets/actuators/paper.toml");
    Ok(ActuatorFile::parse(
        text,
        Path::new("assets/actuators/paper.toml (built in)"),
    )?)
}

/// Identifies the law of `log` (read from `path`) on `base`'s drive by `method`; `out` names the
/// file the caller will write (the load-back check's errors name it). The dynamic method takes
/// I_eq and θ̇_lim from `base`, so its caller gives a drive of its own.
pub fn identify_log(
    path: &Path,
    log: &BenchLog,
    base: &ActuatorFile,
    method: Method,
    out: &Path,
) -> Result<Identification, IdentifyError> {
    let (text, found) = match method {
        Method::Plateaus { stuck_velocity } => {
            let p = plateaus(log, stuck_velocity);
            let law = identify_law(path, &p, &base.drive.friction)?;
            let text = actuator_toml(base, &law, path, "plateaus");
            (text, Found::Plateaus { plateaus: p, law })
        }
        Method::Dynamic { window_s } => {
            let fit = fit_dynamic(log, &base.drive, window_s, path)?;
            (dynamic_toml(base, &fit, path)?, Found::Dynamic(fit))
        }
    };
    // The file must load as `armsim train` reads it.
    let actuator = ActuatorFile::parse(&text, out).map_err(|source| IdentifyError::LoadBack {
        source: Box::new(source),
    })?;
    Ok(Identification {
        actuator_toml: text,
        actuator,
        found,
    })
}

/// The dynamic fit's actuator file: `base` with the fitted coefficients at scale 1.
fn dynamic_toml(
    base: &ActuatorFile,
    fit: &DynamicFit,
    path: &Path,
) -> Result<String, IdentifyError> {
    let mut file = base.clone();
    let fr = &mut file.drive.friction;
    [fr.dry_pos, fr.viscous_pos, fr.quadratic_pos] = fit.pos.coefficients;
    [fr.dry_neg, fr.viscous_neg, fr.quadratic_neg] = fit.neg.coefficients;
    fr.scale = 1.0;
    fr.validate("drive.friction.")
        .map_err(|e| IdentifyError::Invalid {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    let mut text = format!(
        "# Identified by `armsim identify --method dynamic` from {} (T_at = T_m − I_eq θ̈_r, θ̈_r by a least-squares slope over {:.3} s, samples faster than {:.4} rad/s).\n# Coefficients ± standard error (samples taken as independent): + f {:.6} ± {:.1e}, f_v {:.6} ± {:.1e}, c {:.6} ± {:.1e}; − f {:.6} ± {:.1e}, f_v {:.6} ± {:.1e}, c {:.6} ± {:.1e}. θ̇_lim and f_s*'s ratio are the --drive file's.\n",
        path.display(), fit.window_s, fit.min_speed,
        fit.pos.coefficients[0], fit.pos.se[0], fit.pos.coefficients[1], fit.pos.se[1], fit.pos.coefficients[2], fit.pos.se[2],
        fit.neg.coefficients[0], fit.neg.se[0], fit.neg.coefficients[1], fit.neg.se[1], fit.neg.coefficients[2], fit.neg.se[2],
    );
    let body = toml::to_string_pretty(&file).map_err(|e| IdentifyError::Invalid {
        path: path.to_path_buf(),
        message: format!("the identified file does not serialize: {e}"),
    })?;
    text.push_str(&body);
    Ok(text)
}
