//! One point of a sweep: its experiment run to a summary, and the flat metrics taken from it.

use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;

use armsim_control::{Adaptation, CompensationMode};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use std::path::Path;

use armsim_arm::experiment::{
    run_experiment, run_experiment_to, summarize, EngineFactory, ExperimentError, Summary,
};
use armsim_arm::setup::ArmModel;
use armsim_output::OutputError;

/// How a point ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointStatus {
    /// Every repetition of every mode ran.
    Ok,
    /// The experiment was refused before it ran (an undersized drive at this payload, a torsion
    /// mode the engine cannot build...): `message` says why.
    Refused,
    /// The simulation blew up: `message` names the time, the joint and the quantity.
    BlowUp,
}

/// `points/NNNNNN.json`: one point's parameters, status, metrics and summary. Nothing in it depends
/// on the machine, the thread count or the shard (wall times are left out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointResult {
    /// The mark of the plan that made it ([`crate::plan::Manifest::plan_hash`]); empty until the
    /// runner writes it.
    #[serde(default)]
    pub plan: String,
    /// The point's index in the manifest.
    pub index: usize,
    /// Axis name → value.
    pub params: BTreeMap<String, f64>,
    /// How it ended.
    pub status: PointStatus,
    /// Why it was refused or blew up.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// For a blow-up: the joint that blew up.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blow_up_joint: Option<String>,
    /// The setup's warnings (a drive run undersized with `allow_undersized`, an unresolved torsion
    /// mode...).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Flat metrics, `JOINT.MODE.NAME` (and `MODE.NAME` for the end effector); see README.
    pub metrics: BTreeMap<String, Value>,
    /// The experiment's summary.json without its wall times.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub summary: Option<Value>,
}

/// The nn_fuzzy verdict on one joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every sense's last e_ss settled within the dead band.
    Within,
    /// Settled, but outside the dead band.
    Outside,
    /// A window had not settled (and was not hunting).
    Unsettled,
    /// A hold of the last repetition hunted (a limit cycle).
    Hunting,
    /// A gain update asked for more than the gain's bounds.
    GainLimit,
    /// The point blew up on this joint.
    BlowUp,
}

impl Verdict {
    /// Every verdict, in the report's column order.
    pub const ALL: [Verdict; 6] = [
        Verdict::Within,
        Verdict::Outside,
        Verdict::Unsettled,
        Verdict::Hunting,
        Verdict::GainLimit,
        Verdict::BlowUp,
    ];

    /// The name in results and reports.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Within => "within",
            Verdict::Outside => "outside",
            Verdict::Unsettled => "unsettled",
            Verdict::Hunting => "hunting",
            Verdict::GainLimit => "gain_limit",
            Verdict::BlowUp => "blow_up",
        }
    }
}

/// The file in a point's kept CSV folder that holds the mark of the plan that made it.
pub const CSV_MARK_FILE: &str = "plan_mark.txt";

/// Runs a prepared point (its networks in place) and returns its result. Its CSVs, where
/// `csv_dir` is given, are kept there with `plan`'s mark ([`CSV_MARK_FILE`]).
pub fn run_point(
    arm: &ArmModel,
    index: usize,
    params: &BTreeMap<String, f64>,
    make_engine: &EngineFactory,
    cancel: &AtomicBool,
    csv_dir: Option<(&Path, &str)>,
) -> Result<Option<PointResult>, OutputError> {
    let (csv_dir, plan) = match csv_dir {
        Some((d, plan)) => (Some(d), plan),
        None => (None, ""),
    };
    // CSVs go to a staging folder beside `csv_dir`, renamed into place once the point is done.
    let staging = csv_dir.map(|d| {
        let name = d
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        d.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
    });
    if let Some(s) = &staging {
        let _ = std::fs::remove_dir_all(s);
    }
    let outcome = match &staging {
        None => {
            run_experiment(arm, make_engine, cancel, &|_, _| {}).map_err(ExperimentError::BlowUp)
        }
        Some(s) => run_experiment_to(arm, make_engine, cancel, &|_, _| {}, Some(s)),
    };
    let discard = || {
        if let Some(s) = &staging {
            let _ = std::fs::remove_dir_all(s);
        }
    };
    let runs = match outcome {
        Ok(runs) => runs,
        Err(ExperimentError::Output(e)) => {
            discard();
            return Err(e);
        }
        Err(ExperimentError::BlowUp(b)) => {
            discard();
            let mut metrics = BTreeMap::new();
            metrics.insert(format!("{}.nn_fuzzy.verdict", b.joint), "blow_up".into());
            return Ok(Some(PointResult {
                plan: String::new(),
                index,
                params: params.clone(),
                status: PointStatus::BlowUp,
                message: Some(b.to_string()),
                blow_up_joint: Some(b.joint.clone()),
                warnings: arm.warnings.clone(),
                metrics,
                summary: None,
            }));
        }
    };
    let summary = summarize(arm, &runs, 0.0);
    if !summary.complete {
        // Interrupted: not a result.
        discard();
        return Ok(None);
    }
    if let (Some(s), Some(d)) = (&staging, csv_dir) {
        let io = |source| OutputError::Io {
            path: d.to_path_buf(),
            source,
        };
        if d.exists() {
            std::fs::remove_dir_all(d).map_err(io)?;
        }
        std::fs::create_dir_all(s).map_err(io)?;
        std::fs::write(s.join(CSV_MARK_FILE), format!("{plan}\n")).map_err(io)?;
        std::fs::rename(s, d).map_err(io)?;
    }
    let metrics = metrics(&summary, arm.spec.fuzzy_dead_band_deg);
    let mut value = serde_json::to_value(&summary).unwrap_or(Value::Null);
    if let Value::Object(map) = &mut value {
        for key in ["wall_time_s", "loop_wall_time_s", "real_time_factor"] {
            map.remove(key);
        }
    }
    Ok(Some(PointResult {
        plan: String::new(),
        index,
        params: params.clone(),
        status: PointStatus::Ok,
        message: None,
        blow_up_joint: None,
        warnings: arm.warnings.clone(),
        metrics,
        summary: Some(value),
    }))
}

/// A refused point's result.
pub fn refused(index: usize, params: &BTreeMap<String, f64>, message: String) -> PointResult {
    PointResult {
        plan: String::new(),
        index,
        params: params.clone(),
        status: PointStatus::Refused,
        message: Some(message),
        blow_up_joint: None,
        warnings: Vec::new(),
        metrics: BTreeMap::new(),
        summary: None,
    }
}

fn last<T: Copy>(v: &[Option<T>]) -> Option<T> {
    v.last().copied().flatten()
}

/// The flat metrics of a summary; `dead_band` is the fuzzy dead band \[deg\] of the verdicts.
pub fn metrics(s: &Summary, dead_band: f64) -> BTreeMap<String, Value> {
    let mut m = BTreeMap::new();
    let fuzzy = CompensationMode::NnFuzzy.name();
    for (j, joint) in s.joints.iter().enumerate() {
        for mode in s.modes.iter().map(|m| m.name()) {
            let key = |name: &str| format!("{}.{mode}.{name}", joint.name);
            let (pos, neg) = joint
                .e_ss_deg
                .get(mode)
                .map(|x| (last(&x.pos), last(&x.neg)))
                .unwrap_or((None, None));
            let (spos, sneg) = joint
                .settled
                .get(mode)
                .map(|x| (last(&x.pos), last(&x.neg)))
                .unwrap_or((None, None));
            let hunting = s
                .segments
                .iter()
                .any(|seg| seg.joints[j].hunting.get(mode).copied().unwrap_or(false));
            let mut put = |name: &str, v: Value| {
                m.insert(key(name), v);
            };
            if let Some(e) = pos {
                put("e_ss_pos_deg", e.into());
            }
            if let Some(e) = neg {
                put("e_ss_neg_deg", e.into());
            }
            if let Some(x) = spos {
                put("settled_pos", x.into());
            }
            if let Some(x) = sneg {
                put("settled_neg", x.into());
            }
            if let Some(x) = joint.rms_error_deg.get(mode) {
                put("rms_deg", (*x).into());
            }
            if let Some(x) = joint.motion_rms_error_deg.get(mode) {
                put("motion_rms_deg", (*x).into());
            }
            if let Some(x) = joint.max_abs_error_deg.get(mode) {
                put("max_error_deg", (*x).into());
            }
            put("hunting", hunting.into());
            if mode == fuzzy && !joint.ideal {
                if let Some(g) = joint.gain.pos.last() {
                    put("gain_pos", (*g).into());
                }
                if let Some(g) = joint.gain.neg.last() {
                    put("gain_neg", (*g).into());
                }
                let at_bound = joint
                    .adaptation
                    .pos
                    .iter()
                    .chain(&joint.adaptation.neg)
                    .any(|a| *a == Adaptation::AtBound);
                put("gain_at_bound", at_bound.into());
                let windows: Vec<(f64, bool)> = [(pos, spos), (neg, sneg)]
                    .into_iter()
                    .filter_map(|(e, s)| e.map(|e| (e, s.unwrap_or(true))))
                    .collect();
                if !windows.is_empty() {
                    let verdict = if hunting {
                        Verdict::Hunting
                    } else if at_bound {
                        Verdict::GainLimit
                    } else if windows.iter().any(|w| !w.1) {
                        Verdict::Unsettled
                    } else if windows.iter().any(|w| w.0.abs() > dead_band) {
                        Verdict::Outside
                    } else {
                        Verdict::Within
                    };
                    put("verdict", verdict.name().into());
                }
            }
        }
    }
    for mode in s.modes.iter().map(|m| m.name()) {
        let worst = |f: &dyn Fn(&armsim_arm::experiment::SegmentSummary) -> Option<f64>| {
            s.segments
                .iter()
                .filter_map(f)
                .fold(None, |a: Option<f64>, x| Some(a.map_or(x, |a| a.max(x))))
        };
        if let Some(x) = worst(&|seg| seg.end_effector_rms_mm.get(mode).copied()) {
            m.insert(format!("{mode}.ee_rms_mm"), x.into());
        }
        if let Some(x) = worst(&|seg| seg.end_effector_max_mm.get(mode).copied()) {
            m.insert(format!("{mode}.ee_max_mm"), x.into());
        }
    }
    m
}

/// The metric family of a flat metric's name.
pub fn family(key: &str) -> crate::spec::Metric {
    use crate::spec::Metric;
    let name = key.rsplit('.').next().unwrap_or(key);
    match name {
        "e_ss_pos_deg" | "e_ss_neg_deg" => Metric::ESs,
        "settled_pos" | "settled_neg" => Metric::Settled,
        "rms_deg" => Metric::Rms,
        "motion_rms_deg" => Metric::MotionRms,
        "max_error_deg" => Metric::MaxError,
        "hunting" => Metric::Hunting,
        "gain_pos" | "gain_neg" | "gain_at_bound" => Metric::Gain,
        "verdict" => Metric::Verdict,
        _ => Metric::EndEffector,
    }
}
