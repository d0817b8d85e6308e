//! Collecting a sweep's points: `results.jsonl`, `results.csv`, and the robustness report.

use std::collections::{BTreeMap, BTreeSet};

use serde::Serialize;
use serde_json::Value;

use crate::point::{family, PointResult, PointStatus};
use crate::runner::{SweepDir, SweepError};
use armsim_output::write_atomic;

/// The files a merge writes into the sweep folder (besides `plots/`).
pub const MERGED_FILES: [&str; 4] = [
    "results.jsonl",
    "results.csv",
    "seed_quantiles.csv",
    "report.md",
];

/// What a merge found.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeOutcome {
    /// Points with a result.
    pub points: usize,
    /// Points of the plan without one.
    pub missing: Vec<usize>,
    /// Whether the results were written (every point there, or `partial`).
    pub written: bool,
}

/// One line of `results.jsonl`.
#[derive(Debug, Serialize)]
struct ResultLine<'a> {
    index: usize,
    params: &'a BTreeMap<String, f64>,
    status: PointStatus,
    #[serde(skip_serializing_if = "Option::is_none")]
    message: &'a Option<String>,
    metrics: BTreeMap<&'a str, &'a Value>,
}

/// The points of the plan in index order: those with a result, and the indices of those without.
/// A point file that is not this plan's (another plan's mark, index or values) or unreadable is an
/// error naming it: a merge never takes in what another plan made.
pub fn collect(dir: &SweepDir) -> Result<(Vec<PointResult>, Vec<usize>), SweepError> {
    let mut found = Vec::new();
    let mut missing = Vec::new();
    for p in &dir.manifest.points {
        match dir.read_point_file(p.index)? {
            Some(r) => found.push(r),
            None => missing.push(p.index),
        }
    }
    Ok((found, missing))
}

/// The commands that run the missing points again (each shard's run skips what it has).
pub fn rerun_commands(dir: &SweepDir, missing: &[usize]) -> Vec<String> {
    let shards: BTreeSet<usize> = missing.iter().map(|i| i % dir.manifest.shards).collect();
    shards
        .into_iter()
        .map(|s| format!("armsim sweep run {} --shard {s}", dir.root.display()))
        .collect()
}

/// Merges the folder's points. With points missing, nothing is written unless `partial` (then the
/// report names them).
pub fn merge(dir: &SweepDir, partial: bool) -> Result<MergeOutcome, SweepError> {
    let (points, missing) = collect(dir)?;
    if !missing.is_empty() && !partial {
        return Ok(MergeOutcome {
            points: points.len(),
            missing,
            written: false,
        });
    }
    let sweep = &dir.sweep;
    let keep = |key: &str| sweep.metrics.contains(&family(key));
    let mut jsonl = String::new();
    let mut keys: BTreeSet<&str> = BTreeSet::new();
    for p in &points {
        let metrics: BTreeMap<&str, &Value> = p
            .metrics
            .iter()
            .filter(|(k, _)| keep(k))
            .map(|(k, v)| (k.as_str(), v))
            .collect();
        keys.extend(metrics.keys().copied());
        let line = ResultLine {
            index: p.index,
            params: &p.params,
            status: p.status,
            message: &p.message,
            metrics,
        };
        jsonl.push_str(&serde_json::to_string(&line).unwrap_or_default());
        jsonl.push('\n');
    }
    let root = &dir.root;
    write_atomic(&root.join("results.jsonl"), jsonl.as_bytes(), true)?;
    let axes: Vec<&str> = dir.manifest.axes.iter().map(|a| a.name.as_str()).collect();
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<&str> = vec!["index"];
    header.extend(&axes);
    header.push("status");
    header.extend(keys.iter().copied());
    header.push("message");
    let _ = w.write_record(&header);
    for p in &points {
        let mut row = vec![p.index.to_string()];
        row.extend(
            axes.iter()
                .map(|a| p.params.get(*a).map(|v| v.to_string()).unwrap_or_default()),
        );
        row.push(status_name(p.status).into());
        for k in &keys {
            row.push(
                p.metrics
                    .get(*k)
                    .filter(|_| keep(k))
                    .map(cell)
                    .unwrap_or_default(),
            );
        }
        row.push(p.message.clone().unwrap_or_default());
        let _ = w.write_record(&row);
    }
    let bytes = w.into_inner().unwrap_or_default();
    write_atomic(&root.join("results.csv"), &bytes, true)?;
    crate::report::write_report(dir, &points, &missing)?;
    Ok(MergeOutcome {
        points: points.len(),
        missing,
        written: true,
    })
}

/// A status as results name it.
pub fn status_name(s: PointStatus) -> &'static str {
    match s {
        PointStatus::Ok => "ok",
        PointStatus::Refused => "refused",
        PointStatus::BlowUp => "blow_up",
    }
}

fn cell(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => String::new(),
        other => other.to_string(),
    }
}
