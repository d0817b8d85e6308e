//! The robustness report of a merged sweep: `report.md`, `seed_quantiles.csv` and `plots/`.
//!
//! Every figure in it is computed from the points' metrics. A steady-state figure is taken only
//! from settled windows; unsettled ones are counted and drawn apart.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use armsim_control::CompensationMode;
use armsim_plot::{draw_png, Panel, Series, Style};
use serde_json::Value;

use crate::merge::status_name;
use crate::plan::AxisColumn;
use crate::point::{PointResult, PointStatus, Verdict};
use crate::runner::{SweepDir, SweepError};
use crate::spec::Parameter;
use armsim_output::write_atomic;

/// One joint's worst |e_ss| over its senses in one mode \[deg\], and whether every window settled.
pub(crate) fn worst_e_ss(p: &PointResult, joint: &str, mode: &str) -> Option<(f64, bool)> {
    let get = |k: &str| p.metrics.get(&format!("{joint}.{mode}.{k}"));
    let mut worst: Option<f64> = None;
    let mut settled = true;
    for (e, s) in [
        ("e_ss_pos_deg", "settled_pos"),
        ("e_ss_neg_deg", "settled_neg"),
    ] {
        if let Some(x) = get(e).and_then(Value::as_f64) {
            worst = Some(worst.map_or(x.abs(), |w: f64| w.max(x.abs())));
            settled &= get(s).and_then(Value::as_bool).unwrap_or(true);
        }
    }
    worst.map(|w| (w, settled))
}

fn number(p: &PointResult, key: &str) -> Option<f64> {
    p.metrics.get(key).and_then(Value::as_f64)
}

/// The q-quantile of sorted `v` (linear between order statistics).
fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let x = q * (v.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 < v.len() {
        v[i] + f * (v[i + 1] - v[i])
    } else {
        v[i]
    }
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// The bins of an axis: its distinct values where there are at most 10, else 5 equal-width bins.
/// Returns (label, lo, hi) with both ends inclusive.
fn bins(values: &[f64]) -> Vec<(String, f64, f64)> {
    let distinct = sorted(values.to_vec());
    let mut d = distinct.clone();
    d.dedup();
    if d.len() <= 10 {
        return d.iter().map(|&v| (short(v), v, v)).collect();
    }
    let (lo, hi) = (d[0], d[d.len() - 1]);
    (0..5)
        .map(|k| {
            let a = lo + (hi - lo) * k as f64 / 5.0;
            let b = lo + (hi - lo) * (k + 1) as f64 / 5.0;
            (format!("{}–{}", short(a), short(b)), a, b)
        })
        .collect()
}

fn in_bin(v: f64, bin: &(String, f64, f64), last: bool) -> bool {
    if bin.1 == bin.2 {
        v == bin.1
    } else {
        v >= bin.1 && (v < bin.2 || (last && v <= bin.2))
    }
}

/// The axes: what each varies and its values.
fn axes_table(
    md: &mut String,
    points: &[PointResult],
    axes: &[AxisColumn],
    spec: &armsim_arm::spec::ExperimentSpec,
) {
    let _ = writeln!(md, "| axis | varies | values |\n|---|---|---|");
    for a in axes {
        let v = sorted(
            points
                .iter()
                .filter_map(|p| p.params.get(&a.name).copied())
                .collect(),
        );
        let what = match a.parameter {
            Parameter::FrictionVariation => format!("friction factor of {}", a.joints.join(", ")),
            Parameter::DampingRatio => "damping ratio ζ of every drive".into(),
            Parameter::StiffnessScale => "stiffness factor of every drive".into(),
            Parameter::PayloadMass => format!(
                "payload mass [kg] on `{}`",
                spec.payload
                    .as_ref()
                    .map(|p| p.link.as_str())
                    .unwrap_or("?")
            ),
            Parameter::Seed => "network seed".into(),
            Parameter::DeadBand => "fuzzy dead band [deg]".into(),
            Parameter::HuntingStep => "fuzzy hunting step (1: none)".into(),
            Parameter::PlantFriction => format!(
                "the plant's friction law (0 gomes_rosa, 1 stribeck, 2 lugre; networks trained on {})",
                crate::mismatch::trained_on(spec, axes)
            ),
            Parameter::LoadFriction => "load-dependent friction μ of every drive".into(),
            Parameter::Compliance => {
                "the drives' catalogue compliance (0 the linear K, 1 actuators.toml's)".into()
            }
            Parameter::TrainedOn => {
                "the law the networks are trained on (0 gomes_rosa, 1 stribeck, 2 lugre)".into()
            }
        };
        let mut d = v.clone();
        d.dedup();
        let values = if d.len() <= 8 {
            d.iter().map(|x| short(*x)).collect::<Vec<_>>().join(", ")
        } else {
            format!(
                "{} values from {} to {}",
                d.len(),
                short(d[0]),
                short(d[d.len() - 1])
            )
        };
        let _ = writeln!(md, "| `{}` | {what} | {values} |", a.name);
    }
    md.push('\n');
}

/// The points that did not run or blew up, and the setup warnings the points ran with.
fn problems_section(md: &mut String, points: &[PointResult]) {
    for p in points.iter().filter(|p| p.status != PointStatus::Ok) {
        let _ = writeln!(
            md,
            "- point {} ({}) {}: {}",
            p.index,
            params_text(&p.params),
            status_name(p.status),
            p.message.as_deref().unwrap_or("")
        );
    }
    if points.iter().any(|p| p.status != PointStatus::Ok) {
        md.push('\n');
    }
    let mut warnings: BTreeMap<&str, usize> = BTreeMap::new();
    for p in points {
        for w in &p.warnings {
            *warnings.entry(w.as_str()).or_default() += 1;
        }
    }
    if !warnings.is_empty() {
        let _ = writeln!(
            md,
            "{} points ran with setup warnings ({} distinct):\n",
            points.iter().filter(|p| !p.warnings.is_empty()).count(),
            warnings.len()
        );
        for (w, n) in warnings.iter().take(10) {
            let _ = writeln!(md, "- ×{n}: {w}");
        }
        md.push('\n');
    }
}

/// Writes report.md, seed_quantiles.csv and the plots of the merged points.
// Long: report.md's sections in order, seed_quantiles.csv and the plots, each section computed
// from the merged points it states.
pub fn write_report(
    dir: &SweepDir,
    points: &[PointResult],
    missing: &[usize],
) -> Result<(), SweepError> {
    let spec = &dir.base;
    let sweep = &dir.sweep;
    let axes = &dir.manifest.axes;
    let ok: Vec<&PointResult> = points
        .iter()
        .filter(|p| p.status == PointStatus::Ok)
        .collect();
    let joints: Vec<String> = ok
        .first()
        .and_then(|p| p.summary.as_ref())
        .and_then(|s| s.get("joints"))
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|j| j.get("name").and_then(Value::as_str).map(String::from))
                .collect()
        })
        .unwrap_or_default();
    // Each joint names a plot file through the path policy (armsim_output::names): a separator or
    // other character a file name cannot hold becomes `_`; a name left empty, or two joints left
    // with one file name, stop the merge naming the point file.
    let mut plot_files: Vec<String> = Vec::new();
    if let Some(p) = ok.first() {
        let bad = |message: String| SweepError::Manifest {
            path: dir.point_path(p.index),
            message,
        };
        for j in &joints {
            let f = armsim_output::names::folder_name(j, "joint name")
                .map_err(|e| bad(e.to_string()))?;
            if let Some(k) = plot_files.iter().position(|g| *g == f) {
                return Err(bad(format!(
                    "joints `{}` and `{j}` would share the plot file plots/{f}.png",
                    joints[k]
                )));
            }
            plot_files.push(f);
        }
    }
    let modes: Vec<CompensationMode> = spec.modes.clone();
    let mode_names: Vec<&str> = modes.iter().map(|m| m.name()).collect();
    let band = spec.fuzzy_dead_band_deg;
    let mut md = String::new();
    let count = |s: PointStatus| points.iter().filter(|p| p.status == s).count();
    let _ = writeln!(md, "# Robustness sweep\n");
    let _ = writeln!(
        md,
        "{} points ({} sampling, seed {}) of `{}` on the {} engine, modes {}: {} ran, {} refused before running, {} blew up{}.\n",
        dir.manifest.points.len(),
        match sweep.sampling {
            crate::spec::Sampling::Grid => "grid",
            crate::spec::Sampling::Random => "random",
            crate::spec::Sampling::LatinHypercube => "Latin-hypercube",
        },
        sweep.seed,
        Path::new(&dir.manifest.source)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        spec.engine.name(),
        mode_names.join(", "),
        count(PointStatus::Ok),
        count(PointStatus::Refused),
        count(PointStatus::BlowUp),
        if missing.is_empty() {
            String::new()
        } else {
            format!(
                "; **{} points have no result yet** (a partial merge): {}",
                missing.len(),
                list(missing)
            )
        }
    );
    axes_table(&mut md, points, axes, spec);
    problems_section(&mut md, points);
    let has_fuzzy = modes.contains(&CompensationMode::NnFuzzy);
    if has_fuzzy {
        verdict_section(&mut md, points, &joints, axes, band);
    }
    error_section(&mut md, &ok, &joints, &modes);
    if has_fuzzy && modes.contains(&CompensationMode::None) {
        crate::mismatch::mismatch_section(&mut md, &ok, &joints, axes, spec);
    }
    seed_section(dir, &mut md, &ok, &joints, &modes, axes)?;
    let plots = dir.root.join("plots");
    std::fs::create_dir_all(&plots).map_err(|source| armsim_output::OutputError::Io {
        path: plots.clone(),
        source,
    })?;
    for (joint, file) in joints.iter().zip(&plot_files) {
        joint_plot(
            &armsim_output::names::contained(&dir.root, &["plots", &format!("{file}.png")])
                .map_err(|e| SweepError::Manifest {
                    path: plots.clone(),
                    message: e.to_string(),
                })?,
            &ok,
            joint,
            &modes,
            axes,
            band,
        )?;
    }
    if has_fuzzy && !joints.is_empty() {
        draw_gains(&plots.join("gain.png"), &ok, &joints, axes, spec)?;
    }
    let gain_plot = has_fuzzy && !joints.is_empty();
    let _ = writeln!(
        md,
        "Plots: `plots/<joint>.png` (per axis: log₁₀ of the worst |e_ss| over the senses, settled windows apart from unsettled ones, and the RMS tracking error of the last repetition; per mode){}. Per-point figures: `results.jsonl`, `results.csv`{}.",
        if gain_plot {
            ", `plots/gain.png` (the final nn_fuzzy gains against each joint's friction variation)"
        } else {
            ""
        },
        if axes.iter().any(|a| a.parameter == Parameter::Seed) {
            "; quantiles over seeds: `seed_quantiles.csv`"
        } else {
            ""
        }
    );
    write_atomic(&dir.root.join("report.md"), md.as_bytes(), true)?;
    Ok(())
}

/// A parameter value for the report's tables: at most 6 significant digits (the CSV and JSON keep
/// every digit).
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (5 - v.abs().log10().floor() as i32).clamp(0, 15) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn list(v: &[usize]) -> String {
    let shown: Vec<String> = v.iter().take(20).map(|i| i.to_string()).collect();
    if v.len() > 20 {
        format!("{} and {} more", shown.join(", "), v.len() - 20)
    } else {
        shown.join(", ")
    }
}

fn params_text(p: &BTreeMap<String, f64>) -> String {
    p.iter()
        .map(|(k, v)| format!("{k} = {}", short(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The nn_fuzzy verdicts per joint, and per axis bin the share of points within the dead band.
fn verdict_section(
    md: &mut String,
    points: &[PointResult],
    joints: &[String],
    axes: &[AxisColumn],
    band: f64,
) {
    let verdict = |p: &PointResult, j: &str| {
        p.metrics
            .get(&format!("{j}.nn_fuzzy.verdict"))
            .and_then(Value::as_str)
            .and_then(|s| Verdict::ALL.into_iter().find(|v| v.name() == s))
    };
    let _ = writeln!(
        md,
        "## Where nn_fuzzy keeps |e_ss| within the dead band ({band}°)\n\nPer joint, the points by verdict at the last repetition: *within* (every window settled inside the band), *outside* (settled outside it), *unsettled* (still approaching), *hunting* (a limit cycle in a hold), *gain_limit* (an update asked for a gain beyond its bounds), *blow_up*. Joints that did not move have none.\n"
    );
    let names: Vec<&str> = Verdict::ALL.iter().map(|v| v.name()).collect();
    let _ = writeln!(
        md,
        "| joint | {} |\n|---|{}",
        names.join(" | "),
        "---|".repeat(names.len())
    );
    for j in joints {
        let cells: Vec<String> = Verdict::ALL
            .iter()
            .map(|v| {
                points
                    .iter()
                    .filter(|p| verdict(p, j) == Some(*v))
                    .count()
                    .to_string()
            })
            .collect();
        let _ = writeln!(md, "| {j} | {} |", cells.join(" | "));
    }
    md.push('\n');
    // How far outside: the rule's gain converges onto the band's edge from above, so "outside" is
    // often a hair's breadth.
    for j in joints {
        let excess: Vec<f64> = sorted(
            points
                .iter()
                .filter(|p| verdict(p, j) == Some(Verdict::Outside))
                .filter_map(|p| worst_e_ss(p, j, CompensationMode::NnFuzzy.name()))
                .map(|(w, _)| w - band)
                .collect(),
        );
        if !excess.is_empty() {
            let _ = writeln!(
                md,
                "- {j}: its {} *outside* points exceed the band by {:.4}° to {:.4}° (median {:.4}°).",
                excess.len(),
                excess[0],
                excess[excess.len() - 1],
                quantile(&excess, 0.5)
            );
        }
    }
    md.push('\n');
    for a in axes {
        let values: Vec<f64> = points
            .iter()
            .filter_map(|p| p.params.get(&a.name).copied())
            .collect();
        let b = bins(&values);
        let _ = writeln!(
            md,
            "Against `{}`: points within the dead band / points with a verdict, and the most frequent failure.\n",
            a.name
        );
        let _ = writeln!(
            md,
            "| `{}` | {} |\n|---|{}",
            a.name,
            joints.join(" | "),
            "---|".repeat(joints.len())
        );
        for (k, bin) in b.iter().enumerate() {
            let members: Vec<&PointResult> = points
                .iter()
                .filter(|p| {
                    p.params
                        .get(&a.name)
                        .is_some_and(|&v| in_bin(v, bin, k + 1 == b.len()))
                })
                .collect();
            let cells: Vec<String> = joints
                .iter()
                .map(|j| {
                    let vs: Vec<Verdict> = members.iter().filter_map(|p| verdict(p, j)).collect();
                    if vs.is_empty() {
                        return "–".into();
                    }
                    let within = vs.iter().filter(|v| **v == Verdict::Within).count();
                    let worst = Verdict::ALL[1..]
                        .iter()
                        .map(|f| (vs.iter().filter(|v| *v == f).count(), *f))
                        .filter(|(c, _)| *c > 0)
                        .max_by_key(|(c, _)| *c);
                    match worst {
                        Some((_, f)) => format!("{within}/{} ({})", vs.len(), f.name()),
                        None => format!("{within}/{}", vs.len()),
                    }
                })
                .collect();
            let _ = writeln!(md, "| {} | {} |", bin.0, cells.join(" | "));
        }
        md.push('\n');
    }
}

/// Quantiles of each joint's settled worst |e_ss| and RMS error over the points, per mode.
fn error_section(
    md: &mut String,
    ok: &[&PointResult],
    joints: &[String],
    modes: &[CompensationMode],
) {
    let _ = writeln!(
        md,
        "## Tracking over the points\n\nPer joint and mode: the 10%, 50% and 90% quantiles of the worst |e_ss| over the senses, from settled windows only (the unsettled ones are counted), and the median RMS tracking error of the last repetition.\n"
    );
    let _ = writeln!(md, "| joint | mode | settled | |e_ss| q10 [deg] | q50 | q90 | unsettled | RMS q50 [deg] |\n|---|---|---|---|---|---|---|---|");
    for j in joints {
        for m in modes.iter().map(|m| m.name()) {
            let all: Vec<(f64, bool)> = ok.iter().filter_map(|p| worst_e_ss(p, j, m)).collect();
            if all.is_empty() {
                continue;
            }
            let settled = sorted(all.iter().filter(|x| x.1).map(|x| x.0).collect());
            let rms = sorted(
                ok.iter()
                    .filter_map(|p| number(p, &format!("{j}.{m}.rms_deg")))
                    .collect(),
            );
            let q = |x: f64| {
                if settled.is_empty() {
                    "–".to_string()
                } else {
                    format!("{:.4}", quantile(&settled, x))
                }
            };
            let _ = writeln!(
                md,
                "| {j} | {m} | {} | {} | {} | {} | {} | {:.4} |",
                settled.len(),
                q(0.1),
                q(0.5),
                q(0.9),
                all.len() - settled.len(),
                quantile(&rms, 0.5)
            );
        }
    }
    md.push('\n');
}

/// One group's spread over seeds: (median, max − min, the group's key).
type Spread = (f64, f64, String);

/// Quantiles over the seed axis for every combination of the other axes (`seed_quantiles.csv`),
/// and in report.md the median and widest spread over seeds per joint and mode.
fn seed_section(
    dir: &SweepDir,
    md: &mut String,
    ok: &[&PointResult],
    joints: &[String],
    modes: &[CompensationMode],
    axes: &[AxisColumn],
) -> Result<(), SweepError> {
    let Some(seed_axis) = axes.iter().find(|a| a.parameter == Parameter::Seed) else {
        let _ = writeln!(md, "## Over seeds\n\nThe sweep has no `seed` axis: every point's networks come from the experiment's seed ({}), so no spread over seeds is measured.\n", dir.base.seed);
        write_atomic(&dir.root.join("seed_quantiles.csv"), b"", true)?;
        return Ok(());
    };
    let others: Vec<&str> = axes
        .iter()
        .filter(|a| a.name != seed_axis.name)
        .map(|a| a.name.as_str())
        .collect();
    let mut groups: BTreeMap<String, Vec<&PointResult>> = BTreeMap::new();
    for p in ok {
        let key = others
            .iter()
            .map(|a| p.params.get(*a).map(|v| v.to_string()).unwrap_or_default())
            .collect::<Vec<_>>()
            .join(",");
        groups.entry(key).or_default().push(p);
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<&str> = others.clone();
    header.extend([
        "joint", "mode", "seeds", "settled", "min_deg", "q10_deg", "q50_deg", "q90_deg", "max_deg",
    ]);
    let _ = w.write_record(&header);
    // Per joint and mode: each group's spread (max − min of settled |e_ss| over seeds).
    let mut spreads: BTreeMap<(String, String), Vec<Spread>> = BTreeMap::new();
    for (key, members) in &groups {
        for j in joints {
            for m in modes.iter().map(|m| m.name()) {
                let all: Vec<(f64, bool)> =
                    members.iter().filter_map(|p| worst_e_ss(p, j, m)).collect();
                if all.is_empty() {
                    continue;
                }
                let v = sorted(all.iter().filter(|x| x.1).map(|x| x.0).collect());
                let mut row: Vec<String> = if others.is_empty() {
                    Vec::new()
                } else {
                    key.split(',').map(String::from).collect()
                };
                row.extend([
                    j.clone(),
                    m.to_string(),
                    all.len().to_string(),
                    v.len().to_string(),
                ]);
                for q in [0.0, 0.1, 0.5, 0.9, 1.0] {
                    row.push(if v.is_empty() {
                        String::new()
                    } else {
                        quantile(&v, q).to_string()
                    });
                }
                let _ = w.write_record(&row);
                if v.len() >= 2 {
                    spreads
                        .entry((j.clone(), m.to_string()))
                        .or_default()
                        .push((quantile(&v, 0.5), v[v.len() - 1] - v[0], key.clone()));
                }
            }
        }
    }
    write_atomic(
        &dir.root.join("seed_quantiles.csv"),
        &w.into_inner().unwrap_or_default(),
        true,
    )?;
    let _ = writeln!(
        md,
        "## Over seeds\n\nThe points grouped by every axis but `{}` ({} groups). Per joint and mode: the median over groups of the median settled |e_ss| over seeds, the median spread (max − min over seeds) and the widest one with its group. All quantiles per group: `seed_quantiles.csv`.\n",
        seed_axis.name,
        groups.len()
    );
    let _ = writeln!(md, "| joint | mode | groups | median |e_ss| [deg] | median spread [deg] | widest spread [deg] | at |\n|---|---|---|---|---|---|---|");
    for ((j, m), v) in &spreads {
        let med = sorted(v.iter().map(|x| x.0).collect());
        let spread = sorted(v.iter().map(|x| x.1).collect());
        let widest = v
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|x| x.2.clone())
            .unwrap_or_default();
        let at = if others.is_empty() {
            "–".to_string()
        } else {
            others
                .iter()
                .zip(widest.split(','))
                .map(|(a, v)| format!("{a} = {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            md,
            "| {j} | {m} | {} | {:.4} | {:.4} | {:.4} | {at} |",
            v.len(),
            quantile(&med, 0.5),
            quantile(&spread, 0.5),
            spread[spread.len() - 1]
        );
    }
    md.push('\n');
    Ok(())
}

/// Draws `panels` to `path` through a temporary sibling, so that a failed plot leaves the old one.
fn draw(path: &Path, panels: &[Panel]) -> Result<(), SweepError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".tmp-{}-{name}", std::process::id()));
    let fail = |message: String| armsim_output::OutputError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(message),
    };
    draw_png(&tmp, 900, 300, panels).map_err(|e| fail(e.to_string()))?;
    std::fs::rename(&tmp, path).map_err(|e| fail(e.to_string()))?;
    Ok(())
}

fn joint_plot(
    path: &Path,
    ok: &[&PointResult],
    joint: &str,
    modes: &[CompensationMode],
    axes: &[AxisColumn],
    band: f64,
) -> Result<(), SweepError> {
    let mut panels = Vec::new();
    for a in axes {
        let mut e = Panel::new(
            format!("{joint}: worst |e_ss| against {}", a.name),
            a.name.clone(),
            "log10 |e_ss| [deg]",
        )
        .hline(band.log10());
        let mut r = Panel::new(
            format!("{joint}: RMS tracking error against {}", a.name),
            a.name.clone(),
            "RMS error [deg]",
        );
        for (c, m) in modes.iter().map(|m| m.name()).enumerate() {
            let mut settled = Vec::new();
            let mut unsettled = Vec::new();
            let mut rms = Vec::new();
            for p in ok {
                let Some(&x) = p.params.get(&a.name) else {
                    continue;
                };
                if let Some((w, s)) = worst_e_ss(p, joint, m) {
                    let y = w.max(1e-9).log10();
                    if s {
                        settled.push((x, y));
                    } else {
                        unsettled.push((x, y));
                    }
                }
                if let Some(v) = number(p, &format!("{joint}.{m}.rms_deg")) {
                    rms.push((x, v));
                }
            }
            e = e.with(Series::line(m, settled, c).styled(Style::Markers));
            if !unsettled.is_empty() {
                e = e.with(
                    Series::line(format!("{m} (unsettled)"), unsettled, c)
                        .styled(Style::HollowMarkers),
                );
            }
            r = r.with(Series::line(m, rms, c).styled(Style::Markers));
        }
        panels.push(e);
        panels.push(r);
    }
    draw(path, &panels)
}

fn draw_gains(
    path: &Path,
    ok: &[&PointResult],
    joints: &[String],
    axes: &[AxisColumn],
    spec: &armsim_arm::spec::ExperimentSpec,
) -> Result<(), SweepError> {
    let mut panel = Panel::new(
        "final nn_fuzzy gain against the joint's friction variation",
        "friction variation",
        "gain",
    )
    .hline(1.0);
    for (c, j) in joints.iter().enumerate() {
        let axis = axes
            .iter()
            .find(|a| a.parameter == Parameter::FrictionVariation && a.joints.contains(j));
        let mut pts = Vec::new();
        for p in ok {
            let x = axis
                .and_then(|a| p.params.get(&a.name).copied())
                .unwrap_or_else(|| spec.friction_variation.get(j).copied().unwrap_or(1.0));
            for s in ["gain_pos", "gain_neg"] {
                if let Some(g) = number(p, &format!("{j}.nn_fuzzy.{s}")) {
                    pts.push((x, g));
                }
            }
        }
        panel = panel.with(Series::line(j.clone(), pts, c).styled(Style::Markers));
    }
    draw(path, &[panel])
}
