//! The Gomes-Rosa friction model of a harmonic drive (paper Eqs. 3-7).
//!
//! The friction torque is written as a variable viscous coefficient times the rotor velocity,
//! `T_at = f_v* · θ̇_r` (Eq. 4), with `f_v*` chosen by algorithm (7) from the rotor velocity and the
//! resulting torque through the drive. Outside the stick-slip band (`|θ̇_r| ≥ θ̇_lim`) it is the fitted
//! quadratic of Eq. 3, `T_at = f_i + f_vi θ̇ + c_i θ̇²`, with `i` the rotation sense.
//!
//! Readings of the paper's ambiguous spots (DESIGN §3):
//! - the sense `i` is `sign(θ̇_r)`; in the slip branch with `θ̇_r = 0` exactly it is `sign(T_res)`;
//! - in the stick branch `θ̇_r = 0` becomes `eps`, which caps `f_v*` at `f_lim` (a creep at `T_res / f_lim`);
//! - beyond the peak of the fitted quadratic friction would fall with speed: the torque is held at the
//!   peak value and the evaluation is flagged [`FrictionEval::beyond_fit`].

use serde::{Deserialize, Serialize};

use crate::error::ParamError;

/// Rotation sense of the rotor, selecting the `p` or `n` coefficients of Eq. 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Sense {
    /// Positive rotor velocity (`i = p`).
    Pos,
    /// Negative rotor velocity (`i = n`).
    Neg,
}

impl Sense {
    /// The sense of a signed quantity; zero counts as positive.
    pub fn of(x: f64) -> Sense {
        if x < 0.0 {
            Sense::Neg
        } else {
            Sense::Pos
        }
    }

    /// +1 or −1.
    pub fn signum(self) -> f64 {
        match self {
            Sense::Pos => 1.0,
            Sense::Neg => -1.0,
        }
    }

    /// `"pos"` or `"neg"`.
    pub fn name(self) -> &'static str {
        match self {
            Sense::Pos => "pos",
            Sense::Neg => "neg",
        }
    }
}

/// The branch of algorithm (7) that produced `f_v*`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionBranch {
    /// `|θ̇| ≥ θ̇_lim`: the fitted polynomial (outside of stick-slip).
    Sliding,
    /// `|θ̇| < θ̇_lim` and `|T_res| > f_s*`: the slip trajectory, slope `T_at(θ̇_lim)/θ̇_lim`.
    Slip,
    /// `|θ̇| < θ̇_lim` and `|T_res| ≤ f_s*`, `f_v* < f_lim`: the stick trajectory.
    Stick,
    /// The stick trajectory capped at `f_lim` (below `θ̇_st`: presliding creep).
    FinalStick,
}

impl FrictionBranch {
    /// A small integer code for CSV columns: 0 sliding, 1 slip, 2 stick, 3 final stick.
    pub fn code(self) -> u8 {
        match self {
            FrictionBranch::Sliding => 0,
            FrictionBranch::Slip => 1,
            FrictionBranch::Stick => 2,
            FrictionBranch::FinalStick => 3,
        }
    }
}

/// Coefficients of the Gomes-Rosa model. Every field defaults to the paper's identified value
/// (`Default` is the paper preset), so a TOML table may override only some of them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrictionParams {
    /// Dry friction in the positive sense `f_p` \[N·m\]. Default 0.177649.
    pub dry_pos: f64,
    /// Dry friction in the negative sense `f_n` \[N·m\] (negative). Default −0.173692.
    pub dry_neg: f64,
    /// Viscous coefficient, positive sense `f_vp` \[N·m/(rad/s)\]. Default 0.256339.
    pub viscous_pos: f64,
    /// Viscous coefficient, negative sense `f_vn` \[N·m/(rad/s)\]. Default 0.236330.
    pub viscous_neg: f64,
    /// Quadratic coefficient, positive sense `c_p` \[N·m/(rad/s)²\]. Default −0.059613
    /// (the paper misprints it as `c_n`).
    pub quadratic_pos: f64,
    /// Quadratic coefficient, negative sense `c_n` \[N·m/(rad/s)²\]. Default 0.047777.
    pub quadratic_neg: f64,
    /// Smallest stationary rotor velocity in open loop `θ̇_lim` \[rad/s\]. Default 0.07.
    pub velocity_limit: f64,
    /// `γ`: the stick velocity `θ̇_st = γ θ̇_lim` as a fraction of `θ̇_lim`. Default 0.025.
    pub stick_velocity_ratio: f64,
    /// Fraction of the averaged dry friction that is the breakaway threshold `f_s*`. Default 0.93.
    pub stiction_ratio: f64,
    /// The `eps` that replaces a zero velocity in the stick branch \[rad/s\]. Default 1e-10.
    pub zero_velocity: f64,
    /// Multiplies the six polynomial coefficients (1.2 = "+20% friction"). Default 1.
    pub scale: f64,
}

impl Default for FrictionParams {
    fn default() -> Self {
        FrictionParams::paper()
    }
}

impl FrictionParams {
    /// The coefficients identified in the paper (Gomes and Rosa 2003), scale 1.
    pub fn paper() -> Self {
        FrictionParams {
            dry_pos: 0.177649,
            dry_neg: -0.173692,
            viscous_pos: 0.256339,
            viscous_neg: 0.236330,
            quadratic_pos: -0.059613,
            quadratic_neg: 0.047777,
            velocity_limit: 0.07,
            stick_velocity_ratio: 0.025,
            stiction_ratio: 0.93,
            zero_velocity: 1e-10,
            scale: 1.0,
        }
    }

    /// The same parameters with the polynomial scale multiplied by `factor`.
    pub fn scaled(mut self, factor: f64) -> Self {
        self.scale *= factor;
        self
    }

    /// Checks that the parameters describe a physical friction law; `prefix` names the table.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let field = |name: &str| format!("{prefix}{name}");
        let finite = [
            ("dry_pos", self.dry_pos),
            ("dry_neg", self.dry_neg),
            ("viscous_pos", self.viscous_pos),
            ("viscous_neg", self.viscous_neg),
            ("quadratic_pos", self.quadratic_pos),
            ("quadratic_neg", self.quadratic_neg),
            ("velocity_limit", self.velocity_limit),
            ("stick_velocity_ratio", self.stick_velocity_ratio),
            ("stiction_ratio", self.stiction_ratio),
            ("zero_velocity", self.zero_velocity),
            ("scale", self.scale),
        ];
        for (name, value) in finite {
            if !value.is_finite() {
                return Err(ParamError::new(field(name), value, "a finite number"));
            }
        }
        let positive = [
            ("dry_pos", self.dry_pos),
            ("dry_neg", -self.dry_neg),
            ("viscous_pos", self.viscous_pos),
            ("viscous_neg", self.viscous_neg),
            ("velocity_limit", self.velocity_limit),
            ("zero_velocity", self.zero_velocity),
            ("scale", self.scale),
        ];
        for (name, value) in positive {
            if value <= 0.0 {
                let expected = if name == "dry_neg" {
                    "a negative dry friction (the torque opposes negative motion)"
                } else {
                    "a positive value"
                };
                let shown = if name == "dry_neg" { -value } else { value };
                return Err(ParamError::new(field(name), shown, expected));
            }
        }
        if !(self.stick_velocity_ratio > 0.0 && self.stick_velocity_ratio < 1.0) {
            return Err(ParamError::new(
                field("stick_velocity_ratio"),
                self.stick_velocity_ratio,
                "a fraction in (0, 1)",
            ));
        }
        if !(self.stiction_ratio > 0.0 && self.stiction_ratio <= 1.0) {
            return Err(ParamError::new(
                field("stiction_ratio"),
                self.stiction_ratio,
                "a fraction in (0, 1]",
            ));
        }
        // The fit must be increasing at θ̇_lim in both senses, or there is no stick-slip band.
        let m = FrictionModel::new_unchecked(*self);
        for sense in [Sense::Pos, Sense::Neg] {
            let peak = m.peak_velocity(sense).abs();
            if peak <= self.velocity_limit {
                return Err(ParamError::new(
                    field(match sense {
                        Sense::Pos => "quadratic_pos",
                        Sense::Neg => "quadratic_neg",
                    }),
                    m.coefficients(sense).2,
                    "a quadratic term whose friction peak lies beyond velocity_limit",
                ));
            }
        }
        Ok(())
    }
}

/// The result of evaluating algorithm (7) at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrictionEval {
    /// The variable viscous coefficient `f_v*` \[N·m/(rad/s)\].
    pub coefficient: f64,
    /// `T_at = f_v* · θ̇_r` at the velocity evaluated \[N·m\] (rotor side).
    pub torque: f64,
    /// Which branch of algorithm (7) was taken.
    pub branch: FrictionBranch,
    /// The coefficient set used (`p` or `n`).
    pub sense: Sense,
    /// The rotor velocity lay beyond the peak of the fitted polynomial; the torque was held at the peak.
    pub beyond_fit: bool,
}

/// A validated friction law with its derived constants (`f_s*`, `f_lim`, slip slopes, fit peaks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionModel {
    params: FrictionParams,
    stiction: f64,
    stick_velocity: f64,
    limit_coefficient: [f64; 2],
    slip_coefficient: [f64; 2],
    peak_velocity: [f64; 2],
    peak_torque: [f64; 2],
}

fn idx(sense: Sense) -> usize {
    match sense {
        Sense::Pos => 0,
        Sense::Neg => 1,
    }
}

impl FrictionModel {
    /// Validates `params` and derives the model's constants.
    pub fn new(params: FrictionParams) -> Result<Self, ParamError> {
        params.validate("friction.")?;
        Ok(Self::new_unchecked(params))
    }

    /// The paper's friction at scale 1.
    pub fn paper() -> Self {
        Self::new_unchecked(FrictionParams::paper())
    }

    fn new_unchecked(params: FrictionParams) -> Self {
        let mut m = FrictionModel {
            params,
            stiction: 0.0,
            stick_velocity: params.stick_velocity_ratio * params.velocity_limit,
            limit_coefficient: [0.0; 2],
            slip_coefficient: [0.0; 2],
            peak_velocity: [0.0; 2],
            peak_torque: [0.0; 2],
        };
        let (fp, _, _) = m.coefficients(Sense::Pos);
        let (fn_, _, _) = m.coefficients(Sense::Neg);
        m.stiction = params.stiction_ratio * (fp - fn_) / 2.0;
        for sense in [Sense::Pos, Sense::Neg] {
            let (f, fv, c) = m.coefficients(sense);
            let s = sense.signum();
            let st = s * m.stick_velocity;
            // Eq. 6.
            m.limit_coefficient[idx(sense)] = ((f + c * st * st) / st).abs() + fv;
            let lim = s * params.velocity_limit;
            m.slip_coefficient[idx(sense)] = (f + fv * lim + c * lim * lim) / lim;
            let peak = if c * s < 0.0 {
                -fv / (2.0 * c)
            } else {
                s * f64::INFINITY
            };
            m.peak_velocity[idx(sense)] = peak;
            m.peak_torque[idx(sense)] = if peak.is_finite() {
                f + fv * peak + c * peak * peak
            } else {
                s * f64::INFINITY
            };
        }
        m
    }

    /// The parameters the model was built from.
    pub fn params(&self) -> &FrictionParams {
        &self.params
    }

    /// `(f_i, f_vi, c_i)` of Eq. 3 for `sense`, scale applied.
    pub fn coefficients(&self, sense: Sense) -> (f64, f64, f64) {
        let p = &self.params;
        let k = p.scale;
        match sense {
            Sense::Pos => (k * p.dry_pos, k * p.viscous_pos, k * p.quadratic_pos),
            Sense::Neg => (k * p.dry_neg, k * p.viscous_neg, k * p.quadratic_neg),
        }
    }

    /// `f_s* = 0.93 (f_p − f_n)/2`, the breakaway torque threshold \[N·m\].
    pub fn stiction_torque(&self) -> f64 {
        self.stiction
    }

    /// `θ̇_lim` \[rad/s\].
    pub fn velocity_limit(&self) -> f64 {
        self.params.velocity_limit
    }

    /// `θ̇_st = γ θ̇_lim` \[rad/s\].
    pub fn stick_velocity(&self) -> f64 {
        self.stick_velocity
    }

    /// `f_lim` of Eq. 6 for `sense` \[N·m/(rad/s)\].
    pub fn limit_coefficient(&self, sense: Sense) -> f64 {
        self.limit_coefficient[idx(sense)]
    }

    /// The slip-trajectory slope `T_at(±θ̇_lim)/(±θ̇_lim)` \[N·m/(rad/s)\].
    pub fn slip_coefficient(&self, sense: Sense) -> f64 {
        self.slip_coefficient[idx(sense)]
    }

    /// The rotor velocity at which the fitted quadratic peaks (signed; ±∞ when it never does) \[rad/s\].
    pub fn peak_velocity(&self, sense: Sense) -> f64 {
        self.peak_velocity[idx(sense)]
    }

    /// The friction torque at the fit's peak (signed) \[N·m\].
    pub fn peak_torque(&self, sense: Sense) -> f64 {
        self.peak_torque[idx(sense)]
    }

    /// The polynomial of Eq. 3 at `velocity` in its own sense, without the stick-slip algorithm \[N·m\].
    pub fn polynomial(&self, velocity: f64) -> f64 {
        let (f, fv, c) = self.coefficients(Sense::of(velocity));
        f + fv * velocity + c * velocity * velocity
    }

    /// Algorithm (7): `f_v*` and `T_at` from the rotor velocity and the resulting torque `T_res`.
    pub fn evaluate(&self, rotor_velocity: f64, resulting_torque: f64) -> FrictionEval {
        let p = &self.params;
        let v = rotor_velocity;
        if v.abs() >= p.velocity_limit {
            let sense = Sense::of(v);
            let i = idx(sense);
            if v.abs() > self.peak_velocity[i].abs() {
                let torque = self.peak_torque[i];
                return FrictionEval {
                    coefficient: torque / v,
                    torque,
                    branch: FrictionBranch::Sliding,
                    sense,
                    beyond_fit: true,
                };
            }
            let (f, fv, c) = self.coefficients(sense);
            let coefficient = (f + c * v * v) / v + fv;
            return FrictionEval {
                coefficient,
                torque: coefficient * v,
                branch: FrictionBranch::Sliding,
                sense,
                beyond_fit: false,
            };
        }
        if resulting_torque.abs() > self.stiction {
            let sense = if v != 0.0 {
                Sense::of(v)
            } else {
                Sense::of(resulting_torque)
            };
            let coefficient = self.slip_coefficient[idx(sense)];
            return FrictionEval {
                coefficient,
                torque: coefficient * v,
                branch: FrictionBranch::Slip,
                sense,
                beyond_fit: false,
            };
        }
        let v = if v == 0.0 { p.zero_velocity } else { v };
        let sense = Sense::of(v);
        let (f, fv, c) = self.coefficients(sense);
        let mut coefficient = (f + c * v * v) / v + fv;
        let limit = self.limit_coefficient[idx(sense)];
        let branch = if coefficient > limit {
            coefficient = limit;
            FrictionBranch::FinalStick
        } else {
            FrictionBranch::Stick
        };
        FrictionEval {
            coefficient,
            torque: coefficient * rotor_velocity,
            branch,
            sense,
            beyond_fit: false,
        }
    }
}
