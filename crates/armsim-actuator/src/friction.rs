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
//! - beyond the peak of the fitted quadratic friction would fall with speed and the joint would run
//!   away. From a junction below the peak (`junction_fraction` of the peak speed, where the fitted
//!   slope is still positive) the law is continued ([`FrictionModel::continuation`]): C¹ (and C² where
//!   the high-speed slope is the smaller) at the junction, strictly increasing up to any speed, and
//!   tending to a viscous slope `high_speed_viscous` taken from a harmonic-drive maker's no-load
//!   running torque ([`CATALOGUE_REFERENCE_SPEED`]). Evaluations there are flagged
//!   [`FrictionEval::beyond_fit`]. Inside the fit the paper's law is unchanged.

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
    /// Multiplies the six polynomial coefficients (1.2 = "+20% friction"), and the high-speed slope.
    /// Default 1.
    pub scale: f64,
    /// Rotor speed of the junction where the continuation takes over from the fit, as a fraction of
    /// the fit's peak speed in each sense, in (0, 1). Default 0.8 (the fitted slope there is still
    /// 20% of `f_vi`).
    pub junction_fraction: f64,
    /// The continuation's viscous slope at high speed \[N·m/(rad/s)\], at scale 1, > 0. Default
    /// (`None`): the fit's torque at the junction divided by [`CATALOGUE_REFERENCE_SPEED`], i.e. the
    /// catalogue's no-load running torque taken as wholly viscous at 2000 r/min and scaled to this
    /// drive's friction (README, "Friction beyond the fit").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub high_speed_viscous: Option<f64>,
}

/// The input speed \[rad/s\] (2000 r/min) at which the default high-speed slope is taken: a size-25
/// CSD harmonic drive at ratio 100 and 20 °C runs at about 0.2 N·m with no load there (Harmonic
/// Drive AG, CSD-2A engineering data, no-load running torque, read off the chart; DESIGN §12). Taken
/// as wholly viscous, that is a slope of `T/ω` = 0.2/209.4 N·m/(rad/s); scaled to a drive by the ratio
/// of its own friction at the junction to the catalogue's 0.2 N·m, the slope is `T_j / ω`.
pub const CATALOGUE_REFERENCE_SPEED: f64 = 2000.0 * std::f64::consts::PI / 30.0;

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
            junction_fraction: 0.8,
            high_speed_viscous: None,
        }
    }

    /// The same parameters with the polynomial scale multiplied by `factor`.
    pub fn scaled(mut self, factor: f64) -> Self {
        self.scale *= factor;
        self
    }

    /// The magnitudes a real drive can have (docs/reference/limits.md), so that no finite but
    /// absurd coefficient (1e300, 1e-300) reaches the law's products and quotients.
    fn check_magnitudes(&self, prefix: &str) -> Result<(), ParamError> {
        let field = |name: &str| format!("{prefix}{name}");
        let magnitudes = [
            ("dry_pos", self.dry_pos.abs(), 1e-9, 1e5),
            ("dry_neg", self.dry_neg.abs(), 1e-9, 1e5),
            ("viscous_pos", self.viscous_pos, 1e-12, 1e5),
            ("viscous_neg", self.viscous_neg, 1e-12, 1e5),
            ("quadratic_pos", self.quadratic_pos.abs(), 0.0, 1e5),
            ("quadratic_neg", self.quadratic_neg.abs(), 0.0, 1e5),
            ("velocity_limit", self.velocity_limit, 1e-9, 1e3),
            ("scale", self.scale, 1e-6, 1e6),
            (
                "high_speed_viscous",
                self.high_speed_viscous.unwrap_or(1.0),
                1e-12,
                1e5,
            ),
        ];
        for (name, magnitude, lo, hi) in magnitudes {
            if !(lo..=hi).contains(&magnitude) {
                let value = match name {
                    "dry_pos" => self.dry_pos,
                    "dry_neg" => self.dry_neg,
                    "quadratic_pos" => self.quadratic_pos,
                    "quadratic_neg" => self.quadratic_neg,
                    _ => magnitude,
                };
                return Err(ParamError::new(
                    field(name),
                    value,
                    format!(
                        "a magnitude from {} to {} (a real drive's range)",
                        crate::error::shown(lo),
                        crate::error::shown(hi)
                    ),
                ));
            }
        }
        Ok(())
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
            ("junction_fraction", self.junction_fraction),
            ("high_speed_viscous", self.high_speed_viscous.unwrap_or(1.0)),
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
        self.check_magnitudes(prefix)?;
        if self.zero_velocity >= self.velocity_limit {
            return Err(ParamError::new(
                field("zero_velocity"),
                self.zero_velocity,
                format!("a speed below velocity_limit ({})", self.velocity_limit),
            ));
        }
        if !(self.stick_velocity_ratio > 0.0 && self.stick_velocity_ratio < 1.0) {
            return Err(ParamError::new(
                field("stick_velocity_ratio"),
                self.stick_velocity_ratio,
                "a fraction in (0, 1)",
            ));
        }
        if !(self.junction_fraction > 0.0 && self.junction_fraction < 1.0) {
            return Err(ParamError::new(
                field("junction_fraction"),
                self.junction_fraction,
                "a fraction of the fit's peak speed in (0, 1)",
            ));
        }
        if let Some(slope) = self.high_speed_viscous {
            if slope <= 0.0 {
                return Err(ParamError::new(
                    field("high_speed_viscous"),
                    slope,
                    "a positive slope [N·m/(rad/s)]",
                ));
            }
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
            let junction = m.junction_velocity(sense).abs();
            if junction <= self.velocity_limit {
                return Err(ParamError::new(
                    field("junction_fraction"),
                    self.junction_fraction,
                    "a junction (this fraction of the fit's peak speed) above velocity_limit",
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
    /// The rotor speed lay beyond the fit's junction: the continuation gave the torque.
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
    continuation: [Continuation; 2],
}

/// The continued law beyond the junction, in magnitudes (`u = |θ̇_r|`):
/// `T(u) = T_j + s_h (u − u_j) + (s_j − s_h) τ (1 − exp(−(u − u_j)/τ))`. Its slope
/// `s_h + (s_j − s_h) exp(−(u − u_j)/τ)` lies between the fit's slope at the junction `s_j` and the
/// high-speed slope `s_h`, both positive, so it is strictly increasing; at the junction value and slope
/// are the fit's (C¹). `τ = |s_j − s_h| / (2|c|)` also matches the fit's curvature there when
/// `s_h < s_j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Continuation {
    /// `u_j` \[rad/s\] (∞ where the fit never peaks: the polynomial is used at every speed).
    pub junction_speed: f64,
    /// `T_j` \[N·m\], the fit's magnitude at the junction.
    pub junction_torque: f64,
    /// `s_j` \[N·m/(rad/s)\], the fit's slope at the junction.
    pub junction_slope: f64,
    /// `s_h` \[N·m/(rad/s)\], the high-speed viscous slope (scale applied).
    pub high_speed_slope: f64,
    /// `τ` \[rad/s\], the speed over which the slope passes from `s_j` to `s_h`.
    pub transition_speed: f64,
}

impl Continuation {
    /// The friction magnitude at rotor speed `u ≥ u_j` \[N·m\].
    pub fn torque(&self, u: f64) -> f64 {
        let x = u - self.junction_speed;
        self.junction_torque + self.high_speed_slope * x
            - (self.junction_slope - self.high_speed_slope)
                * self.transition_speed
                * (-x / self.transition_speed).exp_m1()
    }

    /// The slope `dT/du` at `u ≥ u_j` \[N·m/(rad/s)\].
    pub fn slope(&self, u: f64) -> f64 {
        let x = u - self.junction_speed;
        self.high_speed_slope
            + (self.junction_slope - self.high_speed_slope) * (-x / self.transition_speed).exp()
    }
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
            continuation: [Continuation {
                junction_speed: f64::INFINITY,
                junction_torque: 0.0,
                junction_slope: 0.0,
                high_speed_slope: 0.0,
                transition_speed: 1.0,
            }; 2],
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
            if peak.is_finite() {
                m.continuation[idx(sense)] = Self::continue_fit(&params, (f, fv, c), s, peak.abs());
            }
        }
        m
    }

    /// The continuation of one sense's fit (magnitudes: `|f| + f_v u + s·c u²`).
    fn continue_fit(
        params: &FrictionParams,
        (f, fv, c): (f64, f64, f64),
        s: f64,
        peak_speed: f64,
    ) -> Continuation {
        let a = s * c; // < 0: the magnitude's quadratic term
        let u = params.junction_fraction * peak_speed;
        let junction_torque = f.abs() + fv * u + a * u * u;
        let junction_slope = fv + 2.0 * a * u;
        let high_speed_slope = match params.high_speed_viscous {
            Some(slope) => params.scale * slope,
            None => junction_torque / CATALOGUE_REFERENCE_SPEED,
        };
        let gap = (junction_slope - high_speed_slope).abs();
        let transition_speed = if gap > 0.0 {
            gap / (2.0 * a.abs())
        } else {
            1.0
        };
        Continuation {
            junction_speed: u,
            junction_torque,
            junction_slope,
            high_speed_slope,
            transition_speed,
        }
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

    /// The junction's rotor velocity (signed; ±∞ when the fit never peaks) \[rad/s\].
    pub fn junction_velocity(&self, sense: Sense) -> f64 {
        sense.signum() * self.continuation[idx(sense)].junction_speed
    }

    /// The lower of the two senses' junction speeds \[rad/s\]: beyond it the continued law gives the
    /// friction in at least one sense.
    pub fn junction_speed(&self) -> f64 {
        self.continuation[0]
            .junction_speed
            .min(self.continuation[1].junction_speed)
    }

    /// The continuation beyond the junction in `sense`.
    pub fn continuation(&self, sense: Sense) -> &Continuation {
        &self.continuation[idx(sense)]
    }

    /// The sliding friction at `velocity` outside the stick-slip band: the fit up to the junction,
    /// the continuation beyond (signed) \[N·m\]. This is the torque a constant rotor speed needs.
    pub fn sliding(&self, velocity: f64) -> f64 {
        let sense = Sense::of(velocity);
        let k = &self.continuation[idx(sense)];
        if velocity.abs() > k.junction_speed {
            sense.signum() * k.torque(velocity.abs())
        } else {
            self.polynomial(velocity)
        }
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
            let k = &self.continuation[i];
            if v.abs() > k.junction_speed {
                let torque = sense.signum() * k.torque(v.abs());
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
