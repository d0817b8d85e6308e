//! The `[sweep]` table of a sweep spec: axes, the sampling rule, the metrics kept.

use serde::{Deserialize, Serialize};

use armsim_arm::error::SetupError;
use armsim_arm::spec::ExperimentSpec;
use armsim_arm::spec::FrictionLawKind;

/// The most points one sweep may have: 10⁶.
pub const MAX_POINTS: usize = 1_000_000;

/// What an axis varies; each maps onto one key of the experiment spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    /// `friction_variation` of the axis' `joints` (default: every drive); a factor, > 0.
    FrictionVariation,
    /// `damping_ratio` ζ of every drive, ≥ 0.
    DampingRatio,
    /// `stiffness_scale` of every drive, > 0.
    StiffnessScale,
    /// `payload.mass` \[kg\], ≥ 0; the experiment must have a `payload` table (link and offset).
    PayloadMass,
    /// `seed` of the networks' patterns and weights: a whole number ≥ 0.
    Seed,
    /// `fuzzy_dead_band_deg` \[deg\], in (0, 0.3).
    DeadBand,
    /// `fuzzy_hunting_step`, in [1, 2]; 1 means none (the paper's rule).
    HuntingStep,
    /// `plant_friction` of every drive, from the axis' `laws` (each a code: 0 Gomes-Rosa,
    /// 1 Stribeck, 2 LuGre, in `results.csv`); the networks are trained on the experiment's
    /// `trained_on`, else on each point's law.
    PlantFriction,
    /// `load_friction` μ of every drive, in [0, 1].
    LoadFriction,
    /// `compliance`: 0 every drive the linear `K`, 1 the actuators file's catalogue compliance.
    Compliance,
    /// `trained_on`: the law every network is trained on, from the axis' `laws` (codes as
    /// `plant_friction`'s); with a `plant_friction` axis, the matrix of plant against training law.
    TrainedOn,
}

impl Parameter {
    /// The experiment-spec key the parameter sets.
    pub fn key(self) -> &'static str {
        match self {
            Parameter::FrictionVariation => "friction_variation",
            Parameter::DampingRatio => "damping_ratio",
            Parameter::StiffnessScale => "stiffness_scale",
            Parameter::PayloadMass => "payload_mass",
            Parameter::Seed => "seed",
            Parameter::DeadBand => "dead_band",
            Parameter::HuntingStep => "hunting_step",
            Parameter::PlantFriction => "plant_friction",
            Parameter::LoadFriction => "load_friction",
            Parameter::Compliance => "compliance",
            Parameter::TrainedOn => "trained_on",
        }
    }

    /// Whether `v` is a value the parameter can take, and what is expected otherwise.
    fn check(self, v: f64) -> Result<(), &'static str> {
        let ok = v.is_finite()
            && match self {
                Parameter::FrictionVariation => (1e-3..=100.0).contains(&v),
                Parameter::DampingRatio => (0.0..=100.0).contains(&v),
                Parameter::StiffnessScale => (1e-3..=1e3).contains(&v),
                Parameter::PayloadMass => (0.0..=1e4).contains(&v),
                Parameter::Seed => v >= 0.0 && v.fract() == 0.0 && v <= 9.007_199_254_740_992e15,
                Parameter::DeadBand => v > 0.0 && v < 0.3,
                Parameter::HuntingStep => (1.0..=2.0).contains(&v),
                Parameter::PlantFriction | Parameter::TrainedOn => {
                    v.fract() == 0.0 && (0.0..FrictionLawKind::ALL.len() as f64).contains(&v)
                }
                Parameter::LoadFriction => (0.0..=1.0).contains(&v),
                Parameter::Compliance => v == 0.0 || v == 1.0,
            };
        if ok {
            return Ok(());
        }
        Err(match self {
            Parameter::FrictionVariation => "a friction factor in [0.001, 100]",
            Parameter::DampingRatio => "a damping ratio ζ in [0, 100]",
            Parameter::StiffnessScale => "a stiffness factor in [0.001, 1000]",
            Parameter::PayloadMass => "a mass from 0 to 1e4 kg",
            Parameter::Seed => "a whole number from 0 to 2^53",
            Parameter::DeadBand => "a dead band in (0, 0.3) degrees",
            Parameter::HuntingStep => "a hunting step in [1, 2] (1: none)",
            Parameter::PlantFriction | Parameter::TrainedOn => {
                "a law's code: 0 gomes_rosa, 1 stribeck, 2 lugre (give `laws`)"
            }
            Parameter::LoadFriction => "a load-dependent friction coefficient from 0 to 1",
            Parameter::Compliance => "0 (the linear K) or 1 (the catalogue compliance)",
        })
    }

    /// Whether the parameter takes discrete values only (no `range` or `uniform`).
    pub fn is_categorical(self) -> bool {
        matches!(
            self,
            Parameter::PlantFriction | Parameter::Compliance | Parameter::TrainedOn
        )
    }

    /// Whether the axis gives its values as friction laws (`laws`).
    pub fn takes_laws(self) -> bool {
        matches!(self, Parameter::PlantFriction | Parameter::TrainedOn)
    }
}

/// How the points are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Every combination of the axes' values (first axis slowest). The default.
    #[default]
    Grid,
    /// `samples` independent draws, each axis uniform over its values or its `uniform` range.
    Random,
    /// `samples` points, each axis' range cut into `samples` equal strata and every stratum used
    /// once (McKay, Beckman and Conover 1979).
    LatinHypercube,
}

/// One axis: what it varies and over which values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// What varies. Required.
    pub parameter: Parameter,
    /// For `friction_variation`: the joints it varies (the value replaces their experiment's
    /// variation). Default: every drive.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub joints: Vec<String>,
    /// For `plant_friction` and `trained_on`: the laws it runs (`["gomes_rosa", "stribeck",
    /// "lugre"]`), stored as their codes. Required there, refused elsewhere.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub laws: Vec<FrictionLawKind>,
    /// The values (a grid, or the list random and Latin-hypercube draws pick from).
    #[serde(
        default,
        skip_serializing_if = "Vec::is_empty",
        deserialize_with = "exact_numbers"
    )]
    pub values: Vec<f64>,
    /// `[lo, hi]`: with `steps`, that many evenly spaced values (ends included).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// The number of values of `range`, ≥ 2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    /// `[lo, hi]`: a continuous uniform distribution (random and Latin-hypercube sampling only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uniform: Option<[f64; 2]>,
}

/// The values an axis takes: a list, or a continuous range.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisValues {
    /// Discrete values.
    List(Vec<f64>),
    /// Uniform over `[lo, hi]`.
    Uniform(f64, f64),
}

impl Axis {
    /// The axis' column name: the parameter's key, with the joints of a friction axis that does not
    /// vary every drive (`friction_variation.elbow_joint`, joined by `+`).
    pub fn name(&self) -> String {
        if self.joints.is_empty() {
            self.parameter.key().to_string()
        } else {
            format!("{}.{}", self.parameter.key(), self.joints.join("+"))
        }
    }

    /// Its values, after the checks of [`SweepSpec::validate`].
    pub fn values(&self) -> AxisValues {
        if self.parameter.takes_laws() {
            return AxisValues::List(
                self.laws
                    .iter()
                    .map(|l| {
                        FrictionLawKind::ALL
                            .iter()
                            .position(|k| k == l)
                            .unwrap_or(0) as f64
                    })
                    .collect(),
            );
        }
        if let Some([lo, hi]) = self.uniform {
            return AxisValues::Uniform(lo, hi);
        }
        if let (Some([lo, hi]), Some(steps)) = (self.range, self.steps) {
            let n = steps.max(2);
            let mut v: Vec<f64> = (0..n)
                .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                .collect();
            v[n - 1] = hi;
            if self.parameter == Parameter::Seed {
                v.iter_mut().for_each(|x| *x = x.round());
            }
            return AxisValues::List(v);
        }
        AxisValues::List(self.values.clone())
    }
}

/// One metric family kept in `results.jsonl` and `results.csv` (every point file keeps them all).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// e_ss of the last repetition per joint, mode and sense \[deg\].
    ESs,
    /// Whether those windows had settled.
    Settled,
    /// RMS tracking error over the last repetition \[deg\].
    Rms,
    /// RMS tracking error during the motions \[deg\].
    MotionRms,
    /// Max |e| over the last repetition \[deg\].
    MaxError,
    /// Whether any hold of the last repetition hunted (a limit cycle).
    Hunting,
    /// The nn_fuzzy gains after the last repetition, and whether a gain hit its bound.
    Gain,
    /// The nn_fuzzy verdict per joint: within, outside, unsettled, hunting, gain_limit.
    Verdict,
    /// The end effector's position error during the motions \[mm\].
    EndEffector,
}

impl Metric {
    /// Every metric, the default.
    pub const ALL: [Metric; 9] = [
        Metric::ESs,
        Metric::Settled,
        Metric::Rms,
        Metric::MotionRms,
        Metric::MaxError,
        Metric::Hunting,
        Metric::Gain,
        Metric::Verdict,
        Metric::EndEffector,
    ];
}

/// The `[sweep]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SweepSpec {
    /// The axes (`[[sweep.axes]]`). Required: at least one.
    pub axes: Vec<Axis>,
    /// `grid` (default), `random` or `latin_hypercube`.
    pub sampling: Sampling,
    /// The number of points: required for random and Latin-hypercube sampling; a grid has the
    /// product of its axes' sizes (`samples` may be given, and must equal it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// Seed of the sampling (not of the networks: that is the `seed` axis). Default 1.
    pub seed: u64,
    /// The metric families written to results.jsonl and results.csv. Default: all.
    pub metrics: Vec<Metric>,
    /// Keep each point's CSVs, `points/NNNNNN/<mode>/repNN.csv` (every `outputs.csv_every` control
    /// periods). Default false: a point keeps only its summary.
    pub csv: bool,
}

impl Default for SweepSpec {
    /// No axes (a sweep must give at least one: [`SweepSpec::validate`]), a grid, seed 1, every
    /// metric, no kept CSVs.
    fn default() -> Self {
        SweepSpec {
            axes: Vec::new(),
            sampling: Sampling::Grid,
            samples: None,
            seed: 1,
            metrics: Metric::ALL.to_vec(),
            csv: false,
        }
    }
}

impl SweepSpec {
    /// The checks that need only the table; errors name `source` and the field
    /// (`sweep.axes[1].values[2]`).
    pub fn validate(&self, source: &str, has_payload: bool) -> Result<usize, SetupError> {
        let field =
            |f: String, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, &f, v, e);
        if self.axes.is_empty() {
            return Err(field("sweep.axes".into(), &"[]", "at least one axis"));
        }
        let mut names: Vec<String> = Vec::new();
        let mut friction_joints: Vec<&str> = Vec::new();
        let mut friction_all = false;
        for (k, axis) in self.axes.iter().enumerate() {
            let at = |f: &str| format!("sweep.axes[{k}].{f}");
            let name = axis.name();
            if names.contains(&name) {
                return Err(SetupError::Conflict {
                    spec: source.into(),
                    message: format!("`sweep.axes[{k}]` varies `{name}` a second time"),
                });
            }
            names.push(name);
            if axis.parameter == Parameter::FrictionVariation {
                if axis.joints.is_empty() {
                    friction_all = true;
                }
                for j in &axis.joints {
                    if friction_joints.contains(&j.as_str()) {
                        return Err(SetupError::Conflict {
                            spec: source.into(),
                            message: format!(
                                "`{}` names joint `{j}`, which another friction axis varies",
                                at("joints")
                            ),
                        });
                    }
                    friction_joints.push(j);
                }
            } else if !axis.joints.is_empty() {
                return Err(SetupError::Conflict {
                    spec: source.into(),
                    message: format!(
                        "`{}` is for `parameter = \"friction_variation\"`; `{}` varies every drive",
                        at("joints"),
                        axis.parameter.key()
                    ),
                });
            }
            if axis.parameter == Parameter::PayloadMass && !has_payload {
                return Err(SetupError::Conflict {
                    spec: source.into(),
                    message: format!(
                        "`sweep.axes[{k}]` varies `payload_mass`, but the experiment has no `payload = {{ link, mass, com }}` table to say which link carries it and where"
                    ),
                });
            }
            axis.validate_values(k, source, self.sampling)?;
        }
        if friction_all && !friction_joints.is_empty() {
            return Err(SetupError::Conflict {
                spec: source.into(),
                message: "one friction axis varies every drive and another names joints: give each friction axis its `joints`".into(),
            });
        }
        if self.metrics.is_empty() {
            return Err(field(
                "sweep.metrics".into(),
                &"[]",
                "some of the metric families (default: all)",
            ));
        }
        let count = match self.sampling {
            Sampling::Grid => {
                let mut n: usize = 1;
                for axis in &self.axes {
                    let len = match axis.values() {
                        AxisValues::List(v) => v.len(),
                        AxisValues::Uniform(..) => 1,
                    };
                    n = n.saturating_mul(len);
                }
                if let Some(s) = self.samples {
                    if s != n {
                        return Err(field(
                            "sweep.samples".into(),
                            &s,
                            &format!("the grid's size, {n} (the product of its axes' sizes), or no `samples`"),
                        ));
                    }
                }
                n
            }
            _ => self.samples.ok_or_else(|| {
                field(
                    "sweep.samples".into(),
                    &"(missing)",
                    "the number of points to draw",
                )
            })?,
        };
        if !(1..=MAX_POINTS).contains(&count) {
            return Err(field(
                "sweep.samples".into(),
                &count,
                &format!("from 1 to {MAX_POINTS} points"),
            ));
        }
        Ok(count)
    }
}

impl Axis {
    /// One axis's values: exactly one of `values`, `range` (with `steps`) or `uniform`, each value
    /// one the parameter takes, and a distribution only where the sampling draws.
    fn validate_values(
        &self,
        k: usize,
        source: &str,
        sampling: Sampling,
    ) -> Result<(), SetupError> {
        let field =
            |f: String, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, &f, v, e);
        let at = |f: &str| format!("sweep.axes[{k}].{f}");
        let key = self.parameter.key();
        if self.parameter.takes_laws() == self.laws.is_empty() {
            return Err(SetupError::Conflict {
                spec: source.into(),
                message: if self.laws.is_empty() {
                    format!("`sweep.axes[{k}]` varies `{key}`: give its `laws`, e.g. `laws = [\"gomes_rosa\", \"lugre\"]`")
                } else {
                    format!(
                        "`{}` is for `parameter = \"plant_friction\"` or `\"trained_on\"`",
                        at("laws")
                    )
                },
            });
        }
        if self.parameter.takes_laws() {
            return if self.values.is_empty() && self.range.is_none() && self.uniform.is_none() {
                Ok(())
            } else {
                Err(SetupError::Conflict {
                    spec: source.into(),
                    message: format!(
                        "`sweep.axes[{k}]` varies `{key}` by its `laws` alone (no `values`, `range` or `uniform`)"
                    ),
                })
            };
        }
        if self.parameter.is_categorical() && (self.range.is_some() || self.uniform.is_some()) {
            return Err(SetupError::Conflict {
                spec: source.into(),
                message: format!(
                    "`sweep.axes[{k}]` varies `{}`, which takes `values` only (0 or 1)",
                    self.parameter.key()
                ),
            });
        }
        let given = [
            !self.values.is_empty(),
            self.range.is_some(),
            self.uniform.is_some(),
        ];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err(SetupError::Conflict {
                spec: source.into(),
                message: format!(
                    "`sweep.axes[{k}]` needs exactly one of `values`, `range` (with `steps`) or `uniform`"
                ),
            });
        }
        match (self.range, self.steps) {
            (Some(_), None) => {
                return Err(field(at("steps"), &"(missing)", "a count ≥ 2 for `range`"))
            }
            (None, Some(_)) => {
                return Err(SetupError::Conflict {
                    spec: source.into(),
                    message: format!("`{}` goes with `range`", at("steps")),
                })
            }
            (Some(_), Some(s)) if !(2..=MAX_POINTS).contains(&s) => {
                return Err(field(at("steps"), &s, "a count from 2 to 10⁶"))
            }
            _ => {}
        }
        for (f, pair) in [("range", self.range), ("uniform", self.uniform)] {
            if let Some([lo, hi]) = pair {
                for (i, v) in [lo, hi].into_iter().enumerate() {
                    self.parameter
                        .check(v)
                        .map_err(|e| field(at(&format!("{f}[{i}]")), &v, e))?;
                }
                if lo >= hi {
                    return Err(field(
                        at(f),
                        &format!("[{lo}, {hi}]"),
                        "[lo, hi] with lo < hi",
                    ));
                }
            }
        }
        for (i, &v) in self.values.iter().enumerate() {
            self.parameter
                .check(v)
                .map_err(|e| field(at(&format!("values[{i}]")), &v, e))?;
        }
        if self.uniform.is_some() {
            if sampling == Sampling::Grid {
                return Err(SetupError::Conflict {
                    spec: source.into(),
                    message: format!(
                        "`{}` is a distribution: a grid needs `values` or `range` with `steps` (or use `sampling = \"random\"` or \"latin_hypercube\")",
                        at("uniform")
                    ),
                });
            }
            if self.parameter == Parameter::Seed {
                return Err(field(
                    at("uniform"),
                    &"[..]",
                    "`values` or `range` for a seed axis (seeds are whole numbers)",
                ));
            }
        }
        Ok(())
    }
}

/// The sweep `armsim bench sweep` times (`assets/sweeps/bench.toml`).
pub const BENCH_SWEEP: &str = include_str!("../../../assets/sweeps/bench.toml");
/// The bundled robustness sweep (`assets/sweeps/friction_drift.toml`).
pub const FRICTION_DRIFT_SWEEP: &str = include_str!("../../../assets/sweeps/friction_drift.toml");

/// A sweep spec: an experiment spec (`armsim run`'s) with a `[sweep]` table. The arm keeps the
/// table opaque (`ExperimentSpec::sweep`); it is read here, typed, and taken off the base.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepExperiment {
    /// The experiment every point starts from (its `sweep` is `None`).
    pub base: ExperimentSpec,
    /// The `[sweep]` table.
    pub sweep: SweepSpec,
}

/// Only the `[sweep]` table of a spec (other keys are the experiment's, checked by its parser).
#[derive(Deserialize)]
struct SweepTable {
    sweep: Option<SweepSpec>,
}

/// The base and the table together, serialized as one spec (the table last, as a user writes it).
#[derive(Serialize)]
struct SweepFile<'a> {
    #[serde(flatten)]
    base: &'a ExperimentSpec,
    sweep: &'a SweepSpec,
}

/// Parses a sweep spec from `text`, naming `source` and the line in errors: the experiment first,
/// then its `[sweep]` table, which must be there.
pub fn parse_sweep_spec(text: &str, source: &str) -> Result<SweepExperiment, SetupError> {
    let mut base = ExperimentSpec::parse(text, source)?;
    let table: SweepTable =
        armsim_model::text_file::parse_toml(text).map_err(|error| SetupError::Parse {
            spec: source.to_string(),
            error,
        })?;
    let Some(sweep) = table.sweep else {
        return Err(SetupError::field(
            source,
            "sweep",
            "(missing)",
            "a `[sweep]` table with `[[sweep.axes]]` (README, \"Robustness sweeps\")",
        ));
    };
    base.sweep = None;
    Ok(SweepExperiment { base, sweep })
}

impl SweepExperiment {
    /// The spec as TOML, every default written out (what a manifest keeps).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(&SweepFile {
            base: &self.base,
            sweep: &self.sweep,
        })
        .unwrap_or_default()
    }

    /// The same sweep with the base's relative paths made absolute
    /// ([`ExperimentSpec::with_absolute_paths`]).
    pub fn with_absolute_paths(&self) -> Self {
        SweepExperiment {
            base: self.base.with_absolute_paths(),
            sweep: self.sweep.clone(),
        }
    }
}

/// Numbers read exactly: an integer beyond ±2⁵³ has no exact f64 and is refused (a seed of
/// 2⁵³ + 1 would otherwise be planned as 2⁵³ without a word).
fn exact_numbers<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    struct Exact(f64);
    struct ExactVisitor;
    const EXACT: u64 = 1 << 53;
    fn beyond<E: serde::de::Error>(shown: String) -> E {
        E::custom(format!(
            "{shown} is beyond ±2^53 and has no exact value: expected a whole number of at most 9007199254740992"
        ))
    }
    impl serde::de::Visitor<'_> for ExactVisitor {
        type Value = Exact;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a number")
        }
        fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Exact, E> {
            Ok(Exact(v))
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Exact, E> {
            if v.unsigned_abs() > EXACT {
                return Err(beyond(v.to_string()));
            }
            Ok(Exact(v as f64))
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Exact, E> {
            if v > EXACT {
                return Err(beyond(v.to_string()));
            }
            Ok(Exact(v as f64))
        }
    }
    impl<'de> Deserialize<'de> for Exact {
        fn deserialize<D2: serde::Deserializer<'de>>(d: D2) -> Result<Self, D2::Error> {
            d.deserialize_any(ExactVisitor)
        }
    }
    Ok(Vec::<Exact>::deserialize(d)?
        .into_iter()
        .map(|x| x.0)
        .collect())
}
