//! The identified actuator file (the `armsim train` format, its friction table commented with the
//! uncertainties) and the report: report.md, a Fig. 2-style plot and the residuals.

use std::fmt::Write as _;
use std::path::Path;

use armsim_actuator::{FrictionModel, Sense};
use armsim_model::ActuatorFile;
use armsim_plot::{draw_png, Panel, Series, Style};

use crate::fit::Identified;
use crate::plateaus::{Plateau, PlateauKind};
use crate::IdentifyError;
use armsim_output::{write_atomic, OutputError};

/// The actuator file: `base` (the `--drive` file, or the paper's drive) with the identified friction
/// table, each identified value commented with its standard error or bracket.
pub fn actuator_toml(base: &ActuatorFile, id: &Identified, log: &Path, method: &str) -> String {
    let mut file = base.clone();
    file.drive.friction = id.params;
    let text = toml::to_string_pretty(&file).unwrap_or_default();
    let (p, n) = (&id.pos, &id.neg);
    let comment = |key: &str| -> Option<String> {
        Some(match key {
            "dry_pos" => format!("± {:.2e} (standard error)", p.se[0]),
            "dry_neg" => format!("± {:.2e}", n.se[0]),
            "viscous_pos" => format!("± {:.2e}", p.se[1]),
            "viscous_neg" => format!("± {:.2e}", n.se[1]),
            "quadratic_pos" => format!("± {:.2e}", p.se[2]),
            "quadratic_neg" => format!("± {:.2e}", n.se[2]),
            "velocity_limit" => format!(
                "mean of the senses' smallest stationary speeds on the law, {:.5} (+) and {:.5} (−); the band ends between {:.5} and {:.5}",
                p.velocity_limit,
                n.velocity_limit,
                p.below_limit.max(n.below_limit),
                p.velocity_limit.min(n.velocity_limit)
            ),
            "stiction_ratio" => format!(
                "f_s* = {:.5} ± {:.1e} N·m from the breakaway brackets [{:.5}, {:.5}] (+) and [{:.5}, {:.5}] (−)",
                id.stiction.0, id.stiction.1, p.stuck_torque, p.moving_torque, n.stuck_torque, n.moving_torque
            ),
            "stick_velocity_ratio" => "γ: not identifiable from plateaus, kept from the base".into(),
            "high_speed_viscous" => match id.high_speed {
                Some((_, se, n)) => format!("± {se:.2e}, from {n} plateaus beyond the junction"),
                None => return None,
            },
            _ => return None,
        })
    };
    let mut out = format!(
        "# Identified by `armsim identify` ({method}) from {}.\n# [drive.friction] is fitted (Eq. 3 per sense, θ̇_lim, f_s*{}); everything else is the base file's.\n",
        log.display(),
        if id.high_speed.is_some() {
            ", the continuation's high-speed slope"
        } else {
            "; no plateau beyond the fit's junction, so the continuation's high-speed slope is the base's"
        }
    );
    let mut in_friction = false;
    for line in text.lines() {
        if line.starts_with('[') {
            in_friction = line.trim() == "[drive.friction]";
        }
        out.push_str(line);
        if in_friction {
            if let Some(key) = line.split('=').next().map(str::trim) {
                if let Some(c) = comment(key) {
                    let _ = write!(out, "   # {c}");
                }
            }
        }
        out.push('\n');
    }
    out
}

/// report.md: the plateaus, the fit per sense with its standard errors, what the simulator derives
/// from it, and the continuation's slope.
fn report_markdown(
    log: &Path,
    plateaus: &[Plateau],
    id: &Identified,
    model: &FrictionModel,
) -> String {
    let count = |k: PlateauKind| plateaus.iter().filter(|p| p.kind == k).count();
    let mut md = String::new();
    let _ = writeln!(md, "# Friction identified from {}\n", log.display());
    let _ = writeln!(
        md,
        "{} segments of constant torque: {} stationary and moving, {} stuck, {} still drifting (not used). Per sense, the slowest stationary points are taken as inside the stick-slip band (on a slip line through the origin, not fitted) where that explains the points better than the law alone, by the Bayesian information criterion.\n",
        plateaus.len(),
        count(PlateauKind::Moving),
        count(PlateauKind::Stuck),
        count(PlateauKind::Drifting),
    );
    let _ = writeln!(md, "| | + sense | − sense |\n|---|---|---|");
    let row = |md: &mut String, name: &str, a: String, b: String| {
        let _ = writeln!(md, "| {name} | {a} | {b} |");
    };
    let (p, n) = (&id.pos, &id.neg);
    let pm = |v: f64, se: f64| format!("{v:.6} ± {se:.1e}");
    row(&mut md, "f [N·m]", pm(p.dry, p.se[0]), pm(n.dry, n.se[0]));
    row(
        &mut md,
        "f_v [N·m/(rad/s)]",
        pm(p.viscous, p.se[1]),
        pm(n.viscous, n.se[1]),
    );
    row(
        &mut md,
        "c [N·m/(rad/s)²]",
        pm(p.quadratic, p.se[2]),
        pm(n.quadratic, n.se[2]),
    );
    row(
        &mut md,
        "points on the law / in the band",
        format!("{} / {}", p.points, p.band_points),
        format!("{} / {}", n.points, n.band_points),
    );
    row(
        &mut md,
        "RMS residual [N·m]",
        format!("{:.2e}", p.rms),
        format!("{:.2e}", n.rms),
    );
    row(
        &mut md,
        "smallest stationary speed on the law [rad/s]",
        format!("{:.5}", p.velocity_limit),
        format!("{:.5}", n.velocity_limit),
    );
    row(
        &mut md,
        "slope at θ̇_lim [N·m/(rad/s)]",
        format!("{:.4}", p.slope_at_limit),
        format!("{:.4}", n.slope_at_limit),
    );
    row(
        &mut md,
        "breakaway bracket [N·m]",
        format!("{:.5} – {:.5}", p.stuck_torque, p.moving_torque),
        format!("{:.5} – {:.5}", n.stuck_torque, n.moving_torque),
    );
    let _ = writeln!(
        md,
        "\nDerived as the simulator does (Eqs. 5-7): θ̇_lim = {:.5} rad/s (mean of the senses), f_s* = {:.5} N·m (stiction_ratio {:.4}), θ̇_st = {:.2e} rad/s, f_lim = {:.3} / {:.3} N·m/(rad/s), slip slopes {:.3} / {:.3} N·m/(rad/s) (+ / −).\n",
        model.velocity_limit(),
        model.stiction_torque(),
        id.params.stiction_ratio,
        model.stick_velocity(),
        model.limit_coefficient(Sense::Pos),
        model.limit_coefficient(Sense::Neg),
        model.slip_coefficient(Sense::Pos),
        model.slip_coefficient(Sense::Neg)
    );
    match id.high_speed {
        Some((slope, se, n)) => {
            let _ = writeln!(md, "Beyond the fit's junction ({} plateaus): the continuation's high-speed slope {slope:.3e} ± {se:.1e} N·m/(rad/s).\n", n);
        }
        None => {
            let _ = writeln!(md, "No plateau beyond the fit's junction: the continuation's high-speed slope is the base file's.\n");
        }
    }
    let _ = writeln!(md, "Plots: `fig2.png` (the stationary points, the fitted law per sense, the band), `residuals.png`.");
    md.push('\n');
    md.push_str(&crate::selection::markdown(&crate::selection::compare(
        plateaus,
        [id.pos.velocity_limit, id.neg.velocity_limit],
    )));
    md
}

/// Fig. 2 (the stationary points, the fitted law per sense and the band) and the residuals.
fn plots(plateaus: &[Plateau], model: &FrictionModel) -> (Panel, Panel) {
    // Fig. 2: torque against stationary velocity.
    let pts = |k: PlateauKind| -> Vec<(f64, f64)> {
        plateaus
            .iter()
            .filter(|p| p.kind == k)
            .map(|p| (p.velocity, p.torque))
            .collect()
    };
    let vmax = plateaus
        .iter()
        .map(|p| p.velocity.abs())
        .fold(0.0, f64::max);
    let curve = |sense: Sense| -> Vec<(f64, f64)> {
        let s = sense.signum();
        (0..=100)
            .map(|i| {
                let u = model.velocity_limit() + (vmax - model.velocity_limit()) * i as f64 / 100.0;
                (s * u, model.polynomial(s * u))
            })
            .collect()
    };
    let band = |sense: Sense| -> Vec<(f64, f64)> {
        let s = sense.signum();
        let l = model.velocity_limit();
        vec![
            (0.0, s * model.stiction_torque()),
            (s * l, model.polynomial(s * l)),
        ]
    };
    let fig = Panel::new(
        "stationary rotor velocity under constant motor torque",
        "rotor velocity [rad/s]",
        "motor torque [N·m]",
    )
    .with(Series::line("stationary (moving)", pts(PlateauKind::Moving), 0).styled(Style::Markers))
    .with(Series::line("stuck", pts(PlateauKind::Stuck), 1).styled(Style::HollowMarkers))
    .with(Series::line("fit, + sense", curve(Sense::Pos), 2))
    .with(Series::line("fit, − sense", curve(Sense::Neg), 3))
    .with(
        Series::line("stick-slip band (f_s* to T_at(θ̇_lim))", band(Sense::Pos), 4)
            .styled(Style::LinePoints),
    )
    .with(Series::line("", band(Sense::Neg), 4).styled(Style::LinePoints));
    let residuals: Vec<(f64, f64)> = plateaus
        .iter()
        .filter(|p| p.kind == PlateauKind::Moving && p.velocity.abs() >= model.velocity_limit())
        .map(|p| (p.velocity, p.torque - model.polynomial(p.velocity)))
        .collect();
    let res = Panel::new(
        "residuals of the stationary points on the law",
        "rotor velocity [rad/s]",
        "torque − fit [N·m]",
    )
    .with(Series::line("residual", residuals, 0).styled(Style::Markers))
    .hline(0.0);
    (fig, res)
}

/// Writes report.md, fig2.png and residuals.png into `dir`.
pub fn write_report(
    dir: &Path,
    log: &Path,
    plateaus: &[Plateau],
    id: &Identified,
    force: bool,
) -> Result<(), IdentifyError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let model = FrictionModel::new(id.params).map_err(|e| IdentifyError::Invalid {
        path: log.to_path_buf(),
        message: e.to_string(),
    })?;
    let md = report_markdown(log, plateaus, id, &model);
    write_atomic(&dir.join("report.md"), md.as_bytes(), force)?;
    let (fig, res) = plots(plateaus, &model);
    for (name, panel) in [("fig2.png", fig), ("residuals.png", res)] {
        let path = dir.join(name);
        if path.exists() && !force {
            return Err(OutputError::Exists(path).into());
        }
        let tmp = dir.join(format!(".tmp-{}-{name}", std::process::id()));
        draw_png(&tmp, 900, 500, &[panel]).map_err(|e| OutputError::Io {
            path: path.clone(),
            source: std::io::Error::other(e.to_string()),
        })?;
        std::fs::rename(&tmp, &path).map_err(|source| OutputError::Io { path, source })?;
    }
    Ok(())
}
