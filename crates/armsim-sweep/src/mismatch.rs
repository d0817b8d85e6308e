//! The model-mismatch section of a sweep's report (issue 29): where the plant's friction law, its
//! load-dependent term or the drives' compliance varies, how much of the compensation survives on
//! each joint, against the matched point (the same point with the paper's plant: Gomes-Rosa, no load
//! term, the linear `K`). The networks are trained on the base experiment's `trained_on`, else on
//! each point's own plant law; the section says which.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde_json::Value;

use crate::plan::AxisColumn;
use crate::point::PointResult;
use crate::report::worst_e_ss;
use crate::spec::Parameter;

fn is_mismatch(p: Parameter) -> bool {
    matches!(
        p,
        Parameter::PlantFriction
            | Parameter::LoadFriction
            | Parameter::Compliance
            | Parameter::TrainedOn
    )
}

/// A point's parameters with every mismatch axis at its matched value (0).
fn matched_params(p: &PointResult, axes: &[AxisColumn]) -> BTreeMap<String, f64> {
    let mut params = p.params.clone();
    for a in axes.iter().filter(|a| is_mismatch(a.parameter)) {
        params.insert(a.name.clone(), 0.0);
    }
    params
}

/// A mismatch axis' value as the report writes it.
fn shown(a: &AxisColumn, v: f64) -> String {
    match a.parameter {
        Parameter::PlantFriction | Parameter::TrainedOn => armsim_arm::spec::FrictionLawKind::ALL
            .get(v as usize)
            .map_or("?".into(), |l| l.name().to_string()),
        Parameter::Compliance => (if v != 0.0 { "on" } else { "off" }).to_string(),
        _ => format!("{v}"),
    }
}

/// The share of PD alone's figure the compensation removes, in percent.
fn removed(none: f64, compensated: f64) -> String {
    if none > 0.0 {
        format!("{:.0}%", 100.0 * (none - compensated) / none)
    } else {
        "–".into()
    }
}

/// One joint's figures at a point: nn_fuzzy and PD alone, motion RMS and worst e_ss \[deg\].
struct Figures {
    rms: Option<f64>,
    rms_none: Option<f64>,
    e_ss: Option<(f64, bool)>,
    e_ss_none: Option<(f64, bool)>,
}

fn figures(p: &PointResult, joint: &str) -> Figures {
    let number = |k: &str| p.metrics.get(k).and_then(Value::as_f64);
    Figures {
        rms: number(&format!("{joint}.nn_fuzzy.motion_rms_deg")),
        rms_none: number(&format!("{joint}.none.motion_rms_deg")),
        e_ss: worst_e_ss(p, joint, "nn_fuzzy"),
        e_ss_none: worst_e_ss(p, joint, "none"),
    }
}

/// What the points' networks are trained on, as the report says it: the `trained_on` axis' law,
/// else the base experiment's `trained_on`, else each point's own plant law.
pub fn trained_on(spec: &armsim_arm::spec::ExperimentSpec, axes: &[AxisColumn]) -> String {
    if axes.iter().any(|a| a.parameter == Parameter::TrainedOn) {
        return "the law of each point's `trained_on`".into();
    }
    spec.trained_on.map_or_else(
        || "each point's own plant law (the experiment names no `trained_on`)".into(),
        |l| l.name().to_string(),
    )
}

/// The law the matched point's networks are trained on: Gomes-Rosa on a `trained_on` axis (its
/// first code) or by default (the matched plant's law), else the base experiment's `trained_on`.
fn matched_training(
    spec: &armsim_arm::spec::ExperimentSpec,
    axes: &[AxisColumn],
) -> armsim_arm::spec::FrictionLawKind {
    if axes.iter().any(|a| a.parameter == Parameter::TrainedOn) {
        return armsim_arm::spec::FrictionLawKind::GomesRosa;
    }
    spec.trained_on.unwrap_or_default()
}

/// The section, where the sweep has a mismatch axis and the runs have the modes it compares.
pub fn mismatch_section(
    md: &mut String,
    points: &[&PointResult],
    joints: &[String],
    axes: &[AxisColumn],
    spec: &armsim_arm::spec::ExperimentSpec,
) {
    let varied: Vec<&AxisColumn> = axes.iter().filter(|a| is_mismatch(a.parameter)).collect();
    if varied.is_empty() {
        return;
    }
    let by_params: BTreeMap<Vec<(String, u64)>, &PointResult> =
        points.iter().map(|p| (key(&p.params), *p)).collect();
    let _ = writeln!(
        md,
        "## Model mismatch\n\nThe networks are trained on {} and the linear K. Each row is a point that differs from its matched point (the same point on the paper's plant, Gomes-Rosa with no load term and the linear K, its networks trained on {}) in the plant or in the networks' law. Per joint, nn_fuzzy's RMS error during the motions and its worst |e_ss| at the last repetition, against the matched point, and the share of PD alone's figure the compensation removes there and at the matched point. `*`: a window that did not settle.\n",
        trained_on(spec, axes),
        matched_training(spec, axes).name()
    );
    for joint in joints {
        let mut rows = Vec::new();
        for p in points {
            if varied.iter().all(|a| p.params.get(&a.name) == Some(&0.0)) {
                continue;
            }
            let Some(m) = by_params.get(&key(&matched_params(p, axes))) else {
                continue;
            };
            let (f, g) = (figures(p, joint), figures(m, joint));
            // A joint without a move has no e_ss, and its motion RMS is rounding: no row.
            let (Some(rms), Some(rms_m), Some(_)) = (f.rms, g.rms, g.e_ss) else {
                continue;
            };
            let what: Vec<String> = varied
                .iter()
                .map(|a| format!("{} {}", a.name, shown(a, p.params[&a.name])))
                .collect();
            let others: Vec<String> = axes
                .iter()
                .filter(|a| !is_mismatch(a.parameter))
                .map(|a| format!("{} {}", a.name, p.params[&a.name]))
                .collect();
            let e = |x: Option<(f64, bool)>| {
                x.map_or("–".into(), |(v, s)| {
                    format!("{v:.3}{}", if s { "" } else { "*" })
                })
            };
            let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) if b > 0.0 => format!("{:.2}×", a / b),
                _ => "–".into(),
            };
            rows.push(format!(
                "| {}{} | {rms:.3} ({}) | {} / {} | {} ({}) | {} / {} |",
                what.join(", "),
                if others.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", others.join(", "))
                },
                ratio(Some(rms), Some(rms_m)),
                removed(f.rms_none.unwrap_or(0.0), rms),
                removed(g.rms_none.unwrap_or(0.0), rms_m),
                e(f.e_ss),
                ratio(f.e_ss.map(|x| x.0), g.e_ss.map(|x| x.0)),
                f.e_ss
                    .zip(f.e_ss_none)
                    .map_or("–".into(), |(a, n)| removed(n.0, a.0)),
                g.e_ss
                    .zip(g.e_ss_none)
                    .map_or("–".into(), |(a, n)| removed(n.0, a.0)),
            ));
        }
        if rows.is_empty() {
            continue;
        }
        let _ = writeln!(
            md,
            "### {joint}\n\n| plant | motion RMS [deg] (× matched) | of PD's removed / matched | e_ss [deg] (× matched) | of PD's removed / matched |\n|---|---|---|---|---|"
        );
        for r in rows {
            let _ = writeln!(md, "{r}");
        }
        md.push('\n');
    }
}

/// A point's parameters as an exact key (the values' bits).
fn key(params: &BTreeMap<String, f64>) -> Vec<(String, u64)> {
    params
        .iter()
        .map(|(k, v)| (k.clone(), v.to_bits()))
        .collect()
}
