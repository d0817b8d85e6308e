//! A sweep's plan: its points drawn from the axes, and the manifest that shards them.

use std::collections::BTreeMap;

use armsim_control::SplitMix64;
use serde::{Deserialize, Serialize};

use crate::spec::{Axis, AxisValues, Parameter, Sampling, SweepSpec};
use armsim_arm::spec::ExperimentSpec;

/// The manifest format written by this version.
pub const MANIFEST_FORMAT: u32 = 1;

/// One axis as planned: its column name and the joints it varies, resolved against the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisColumn {
    /// The column name ([`Axis::name`]).
    pub name: String,
    /// What it varies.
    pub parameter: Parameter,
    /// For a friction axis: the joints it sets (every drive where the axis names none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub joints: Vec<String>,
}

/// One point: its index and the value of every axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedPoint {
    /// 0-based, in sampling order.
    pub index: usize,
    /// Axis name → value.
    pub params: BTreeMap<String, f64>,
}

/// `manifest.json`: everything a shard needs to run its points, on any machine that sees the same
/// files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: u32,
    /// The armsim version that planned it.
    pub armsim_version: String,
    /// The sweep spec as it was named.
    pub source: String,
    /// The experiment (with its `[sweep]` table) as TOML, every default filled in and every path
    /// absolute.
    pub experiment: String,
    /// The axes, in the spec's order.
    pub axes: Vec<AxisColumn>,
    /// The number of shards; point `i` belongs to shard `i mod shards`.
    pub shards: usize,
    /// The points.
    pub points: Vec<PlannedPoint>,
}

impl Manifest {
    /// The indices of shard `shard`'s points.
    pub fn shard_points(&self, shard: usize) -> Vec<usize> {
        (0..self.points.len())
            .filter(|i| i % self.shards == shard)
            .collect()
    }

    /// The plan's mark: blake3 of what [`Self::same_points`] compares (format, experiment, axes,
    /// points; not the shard count), as 32 hex digits. Every point file carries it, and a merge
    /// refuses a point file whose mark differs.
    pub fn plan_hash(&self) -> String {
        let text =
            serde_json::to_string(&(self.format, &self.experiment, &self.axes, &self.points))
                .unwrap_or_default();
        blake3::hash(text.as_bytes()).to_hex()[..32].to_string()
    }

    /// Whether `other` plans the same points of the same experiment (the shard count aside).
    pub fn same_points(&self, other: &Manifest) -> bool {
        self.format == other.format
            && self.experiment == other.experiment
            && self.axes == other.axes
            && self.points == other.points
    }
}

/// The points of `sweep` (validated, `count` of them), in sampling order.
pub fn draw_points(sweep: &SweepSpec, axes: &[AxisColumn], count: usize) -> Vec<PlannedPoint> {
    let values: Vec<AxisValues> = sweep.axes.iter().map(Axis::values).collect();
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(count);
    match sweep.sampling {
        Sampling::Grid => {
            for i in 0..count {
                let mut rest = i;
                let mut row = vec![0.0; values.len()];
                for (k, v) in values.iter().enumerate().rev() {
                    let list = match v {
                        AxisValues::List(l) => l,
                        AxisValues::Uniform(..) => unreachable!("refused for a grid"),
                    };
                    row[k] = list[rest % list.len()];
                    rest /= list.len();
                }
                rows.push(row);
            }
        }
        Sampling::Random => {
            let mut rng = SplitMix64::new(sweep.seed);
            for _ in 0..count {
                rows.push(values.iter().map(|v| pick(v, rng.uniform())).collect());
            }
        }
        Sampling::LatinHypercube => {
            let mut rng = SplitMix64::new(sweep.seed);
            let strata: Vec<Vec<usize>> = values
                .iter()
                .map(|_| {
                    let mut s: Vec<usize> = (0..count).collect();
                    rng.shuffle(&mut s);
                    s
                })
                .collect();
            for i in 0..count {
                rows.push(
                    values
                        .iter()
                        .zip(&strata)
                        .map(|(v, s)| {
                            let u = (s[i] as f64 + rng.uniform()) / count as f64;
                            pick(v, u)
                        })
                        .collect(),
                );
            }
        }
    }
    rows.into_iter()
        .enumerate()
        .map(|(index, row)| PlannedPoint {
            index,
            params: axes.iter().map(|a| a.name.clone()).zip(row).collect(),
        })
        .collect()
}

/// The value at quantile `u` ∈ [0, 1) of an axis: a list's entry, or the uniform range's point.
fn pick(values: &AxisValues, u: f64) -> f64 {
    match values {
        AxisValues::List(l) => l[((u * l.len() as f64) as usize).min(l.len() - 1)],
        AxisValues::Uniform(lo, hi) => lo + (hi - lo) * u,
    }
}

/// The experiment of one point: the base with the point's values set, no sweep table, and no
/// outputs besides the summary (no CSVs, plots or video).
pub fn point_spec(
    base: &ExperimentSpec,
    axes: &[AxisColumn],
    point: &PlannedPoint,
) -> ExperimentSpec {
    let mut spec = base.clone();
    spec.sweep = None;
    spec.outputs.csv = false;
    spec.outputs.plots = false;
    spec.outputs.video = false;
    for axis in axes {
        let v = point.params[&axis.name];
        match axis.parameter {
            Parameter::FrictionVariation => {
                for j in &axis.joints {
                    spec.friction_variation.insert(j.clone(), v);
                }
            }
            Parameter::DampingRatio => spec.damping_ratio = Some(v),
            Parameter::StiffnessScale => spec.stiffness_scale = v,
            Parameter::PayloadMass => {
                if let Some(p) = &mut spec.payload {
                    p.mass = v;
                }
            }
            Parameter::Seed => spec.seed = v as u64,
            Parameter::DeadBand => spec.fuzzy_dead_band_deg = v,
            Parameter::HuntingStep => spec.fuzzy_hunting_step = (v > 1.0).then_some(v),
            Parameter::PlantFriction => {
                spec.plant_friction = armsim_arm::spec::FrictionLawKind::ALL
                    .get(v as usize)
                    .copied()
            }
            Parameter::LoadFriction => spec.load_friction = Some(v),
            Parameter::Compliance => spec.compliance = v != 0.0,
            Parameter::TrainedOn => {
                spec.trained_on = armsim_arm::spec::FrictionLawKind::ALL
                    .get(v as usize)
                    .copied()
            }
        }
    }
    spec
}
