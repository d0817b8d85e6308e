//! The ablation of report.md: what the network and the fuzzy gain each contribute, from a run whose
//! modes include `nn` (the network alone, g = 1), `model_fuzzy` (the gain alone: the fuzzy gain on
//! the drive's nominal friction model, no network) and `nn_fuzzy` (both).
//!
//! Every sentence is computed from the summary: counts of joints inside the dead band, and the
//! ranges of the RMS ratios in motion.

use std::fmt::Write as _;

use armsim_control::CompensationMode;

use crate::experiment::{GainSeries, JointSummary, Summary};

/// One mode's figures on one joint at the last repetition.
struct Cell {
    /// RMS tracking error during the motions \[deg\].
    rms: f64,
    /// The worse sense's |e_ss| \[deg\], and whether both senses' windows had settled.
    e_ss: Option<(f64, bool)>,
}

fn cell(j: &JointSummary, mode: &str) -> Option<Cell> {
    let rms = *j.motion_rms_error_deg.get(mode)?;
    let e = j.e_ss_deg.get(mode)?;
    let settled = j.settled.get(mode);
    let last = |v: &[Option<f64>]| v.last().copied().flatten();
    let flag = |v: Option<&Vec<Option<bool>>>| v.and_then(|v| v.last().copied().flatten());
    let senses = [
        (last(&e.pos), flag(settled.map(|s| &s.pos))),
        (last(&e.neg), flag(settled.map(|s| &s.neg))),
    ];
    let mut worst: Option<(f64, bool)> = None;
    for (x, ok) in senses {
        if let Some(x) = x {
            let (w, all) = worst.unwrap_or((0.0, true));
            worst = Some((w.max(x.abs()), all && ok.unwrap_or(true)));
        }
    }
    Some(Cell { rms, e_ss: worst })
}

fn e_ss_text(c: &Cell) -> String {
    match c.e_ss {
        Some((e, true)) => format!("{e:.3}"),
        Some((e, false)) => format!("{e:.3}*"),
        None => "–".into(),
    }
}

fn gains_text(g: Option<&GainSeries>) -> String {
    match g {
        Some(g) => match (g.pos.last(), g.neg.last()) {
            (Some(p), Some(n)) => format!("{p:.3} / {n:.3}"),
            _ => "–".into(),
        },
        None => "–".into(),
    }
}

fn range(v: &[f64]) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if v.is_empty() {
        "–".into()
    } else if (hi - lo).abs() < 5e-4 {
        format!("{lo:.2}")
    } else {
        format!("{lo:.2}-{hi:.2}")
    }
}

/// The ablation section, or `None` where the run lacks one of the three modes.
pub fn ablation_markdown(s: &Summary, dead_band_deg: f64) -> Option<String> {
    let (nn, gain, both) = (
        CompensationMode::Nn,
        CompensationMode::ModelFuzzy,
        CompensationMode::NnFuzzy,
    );
    if ![nn, gain, both].iter().all(|m| s.modes.contains(m)) {
        return None;
    }
    let mut r = String::new();
    let _ = writeln!(
        r,
        "\n## Ablation: the network alone, the gain alone, both\n\n\
         At the last repetition, per joint: the RMS tracking error during the motions and the worse \
         sense's |e_ss| (\\* where a window had not settled) of `nn` (the network alone, g = 1), \
         `model_fuzzy` (the gain alone: the fuzzy gain, adapted as in nn_fuzzy, on the drive's nominal \
         friction model in the network's place, the map the network is trained to imitate) and \
         `nn_fuzzy` (both), with the last gains (+ / −).\n\n\
         | joint | friction | network alone: RMS [deg] / e_ss [deg] | gain alone: RMS / e_ss / g | both: RMS / e_ss / g |\n\
         |---|---|---|---|---|"
    );
    let (mut moved, mut inside) = (0usize, [0usize; 3]);
    let (mut both_vs_nn, mut gain_vs_both) = (Vec::new(), Vec::new());
    for j in s.joints.iter().filter(|j| !j.ideal) {
        let (Some(a), Some(b), Some(c)) = (
            cell(j, nn.name()),
            cell(j, gain.name()),
            cell(j, both.name()),
        ) else {
            continue;
        };
        let _ = writeln!(
            r,
            "| {} | ×{} | {:.3} / {} | {:.3} / {} / {} | {:.3} / {} / {} |",
            j.name,
            j.friction_variation,
            a.rms,
            e_ss_text(&a),
            b.rms,
            e_ss_text(&b),
            gains_text(j.model_gain.as_ref()),
            c.rms,
            e_ss_text(&c),
            gains_text(Some(&j.gain)),
        );
        if a.e_ss.is_none() {
            continue; // a joint the trajectory does not move
        }
        moved += 1;
        for (k, x) in [&a, &b, &c].into_iter().enumerate() {
            if x.e_ss.is_some_and(|(e, ok)| ok && e <= dead_band_deg) {
                inside[k] += 1;
            }
        }
        if a.rms > 0.0 && c.rms > 0.0 {
            both_vs_nn.push(c.rms / a.rms);
            gain_vs_both.push(b.rms / c.rms);
        }
    }
    if moved == 0 {
        return Some(r);
    }
    let better = |v: &[f64]| v.iter().filter(|&&x| x < 1.0).count();
    let (g_better, n) = (better(&gain_vs_both), gain_vs_both.len());
    let reading = if g_better == n {
        "the same gain on the exact nominal map tracks better on every joint: that is what the \
         network's own fit error costs"
    } else if g_better == 0 {
        "the network tracks as well as the nominal map it imitates, or better, on every joint"
    } else {
        "the network's fit costs tracking on some joints and not on others"
    };
    let _ = writeln!(
        r,
        "\nInside the dead band ({dead_band_deg}°) with every window settled, of the {moved} joints \
         that moved: the network alone on {}, the gain alone on {}, both on {}. In motion, both against \
         the network alone: RMS ratio {} (lower on {} of {}); the gain alone against both: {} (lower \
         on {g_better} of {n}): {reading}.",
        inside[0],
        inside[1],
        inside[2],
        range(&both_vs_nn),
        better(&both_vs_nn),
        both_vs_nn.len(),
        range(&gain_vs_both),
    );
    Some(r)
}
