//! The drive's compliance as a harmonic-drive catalogue describes it, beside the paper's linear
//! spring (issue 29): the three-segment torsional stiffness, a hysteresis loss, lost motion, and the
//! kinematic (transmission) error. Every part is off by default; a drive with none is the paper's.
//!
//! With `δ = θ_r/n + e_k(θ_r) − θ_s` the twist (link side), the link torque is
//! `τ_s = f(b(δ)) + h·b'(δ) + D·δ̇`:
//! - `e_k(θ_r) = A sin(2θ_r + φ)`, the kinematic error, periodic at twice the wave generator's
//!   rotation (the rotor is the wave generator); the catalogue's transmission accuracy is its
//!   peak-to-peak, `2A`;
//! - `b`, the lost motion: a dead zone of full width `w`, its corners rounded by parabolas over
//!   `±s·w/2` so that the curve has a slope everywhere and the integrator stays well posed;
//! - `f`, the torsional curve: `K1` up to the limit torque `T1`, `K2` up to `T2`, `K3` beyond,
//!   continuous in torque (the catalogue's `φ = T1/K1 + (T − T1)/K2` and so on), or the linear `K`;
//! - `h`, the hysteresis: a rate-independent (Dahl) state,
//!   `dh = k_h (1 − sign(db)·h/H) db` with `H = K1·loss/2`, so that a loop driven past saturation
//!   is `loss` wide in twist at zero torque, the catalogue's hysteresis loss. It follows the
//!   effective twist, which the lost motion's gap holds still, and acts where the teeth are engaged
//!   (`b' = 1`).
//!
//! [`Compliance::linearized`] gives an engine the spring it can take implicitly: the tangent
//! stiffness at the current twist and the target at which that tangent carries the current torque.

use serde::{Deserialize, Serialize};

use crate::error::ParamError;

/// The catalogue's three-segment torsional stiffness, link side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessSegments {
    /// `[K1, K2, K3]` \[N·m/rad\].
    pub stiffness: [f64; 3],
    /// `[T1, T2]` \[N·m\], `0 < T1 < T2`.
    pub limit_torques: [f64; 2],
}

impl StiffnessSegments {
    /// The twists `[φ1, φ2]` \[rad\] at the limit torques.
    pub fn limit_twists(&self) -> [f64; 2] {
        let [k1, k2, _] = self.stiffness;
        let [t1, t2] = self.limit_torques;
        let p1 = t1 / k1;
        [p1, p1 + (t2 - t1) / k2]
    }

    /// The torque \[N·m\] and the slope \[N·m/rad\] at the twist `twist`, odd in the twist.
    pub fn torque(&self, twist: f64) -> (f64, f64) {
        let [k1, k2, k3] = self.stiffness;
        let [t1, t2] = self.limit_torques;
        let [p1, p2] = self.limit_twists();
        let u = twist.abs();
        let (t, k) = if u <= p1 {
            (k1 * u, k1)
        } else if u <= p2 {
            (t1 + k2 * (u - p1), k2)
        } else {
            (t2 + k3 * (u - p2), k3)
        };
        (twist.signum() * t, k)
    }
}

fn default_smoothing() -> f64 {
    0.1
}

/// The `[joints.NAME.compliance]` table. Every part is off unless given.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComplianceParams {
    /// The three-segment stiffness `[K1, K2, K3]` \[N·m/rad\], link side, each from 1e-3 to 1e9,
    /// with `limit_torques`; it replaces the plant's linear `K` (the network is still trained on
    /// `K`). Default: none (the linear `K`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<[f64; 3]>,
    /// The limit torques `[T1, T2]` \[N·m\] between the segments, `0 < T1 < T2`, with `stiffness`.
    /// Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit_torques: Option<[f64; 2]>,
    /// The hysteresis loss \[rad\], link side: the loop's width in twist at zero torque, from 0 to
    /// 0.01. Default 0 (none).
    #[serde(default)]
    pub hysteresis: f64,
    /// Lost motion \[rad\], link side: the full width of the dead zone, from 0 to 0.1 (a catalogue's
    /// lost motion is arc-seconds to an arc-minute; a worn gear's backlash is more). Default 0.
    #[serde(default)]
    pub lost_motion: f64,
    /// The dead zone's corners are rounded over ± this fraction of half the `lost_motion`, in
    /// (0, 1]. Default 0.1.
    #[serde(default = "default_smoothing")]
    pub lost_motion_smoothing: f64,
    /// The kinematic error's amplitude `A` \[rad\], link side (half the catalogue's transmission
    /// accuracy), from 0 to 0.01. Default 0.
    #[serde(default)]
    pub kinematic_error: f64,
    /// The kinematic error's phase `φ` \[rad\] at rotor angle 0, within ±2π. Default 0.
    #[serde(default)]
    pub kinematic_error_phase: f64,
}

impl Default for ComplianceParams {
    fn default() -> Self {
        ComplianceParams {
            stiffness: None,
            limit_torques: None,
            hysteresis: 0.0,
            lost_motion: 0.0,
            lost_motion_smoothing: default_smoothing(),
            kinematic_error: 0.0,
            kinematic_error_phase: 0.0,
        }
    }
}

impl ComplianceParams {
    /// The three-segment stiffness, where both of its keys are given.
    pub fn segments(&self) -> Option<StiffnessSegments> {
        Some(StiffnessSegments {
            stiffness: self.stiffness?,
            limit_torques: self.limit_torques?,
        })
    }

    /// Whether any part is on.
    pub fn is_on(&self) -> bool {
        self.segments().is_some()
            || self.hysteresis > 0.0
            || self.lost_motion > 0.0
            || self.kinematic_error > 0.0
    }

    /// Checks every field; errors name it under `prefix` (e.g. `"compliance."`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let field = |name: &str| format!("{prefix}{name}");
        match (self.stiffness.is_some(), self.limit_torques.is_some()) {
            (true, false) => return Err(ParamError::new(
                field("limit_torques"),
                f64::NAN,
                "[T1, T2] with the three-segment `stiffness` (the torques between its segments)",
            )),
            (false, true) => {
                return Err(ParamError::new(
                    field("stiffness"),
                    f64::NAN,
                    "[K1, K2, K3] with `limit_torques` (the segments' slopes)",
                ))
            }
            _ => {}
        }
        if let Some(s) = &self.segments() {
            for (i, k) in s.stiffness.iter().enumerate() {
                if !(k.is_finite() && (1e-3..=1e9).contains(k)) {
                    return Err(ParamError::new(
                        format!("{prefix}stiffness[{i}]"),
                        *k,
                        "a stiffness from 1e-3 to 1e9 N·m/rad",
                    ));
                }
            }
            let [t1, t2] = s.limit_torques;
            if !(t1.is_finite() && (1e-9..=1e6).contains(&t1)) {
                return Err(ParamError::new(
                    format!("{prefix}limit_torques[0]"),
                    t1,
                    "a limit torque T1 from 1e-9 to 1e6 N·m",
                ));
            }
            if !(t2.is_finite() && t2 > t1 && t2 <= 1e6) {
                return Err(ParamError::new(
                    format!("{prefix}limit_torques[1]"),
                    t2,
                    format!("a limit torque T2 above T1 ({t1}) and at most 1e6 N·m"),
                ));
            }
        }
        let ranges = [
            (
                "hysteresis",
                self.hysteresis,
                0.0,
                0.01,
                "a loss from 0 to 0.01 rad",
            ),
            (
                "lost_motion",
                self.lost_motion,
                0.0,
                0.1,
                "a width from 0 to 0.1 rad",
            ),
            (
                "kinematic_error",
                self.kinematic_error,
                0.0,
                0.01,
                "an amplitude from 0 to 0.01 rad",
            ),
            (
                "kinematic_error_phase",
                self.kinematic_error_phase,
                -std::f64::consts::TAU,
                std::f64::consts::TAU,
                "a phase within ±2π rad",
            ),
        ];
        for (name, value, lo, hi, expected) in ranges {
            if !(value.is_finite() && (lo..=hi).contains(&value)) {
                return Err(ParamError::new(field(name), value, expected));
            }
        }
        let s = self.lost_motion_smoothing;
        if !(s.is_finite() && s > 0.0 && s <= 1.0) {
            return Err(ParamError::new(
                field("lost_motion_smoothing"),
                s,
                "a fraction in (0, 1]",
            ));
        }
        Ok(())
    }

    /// Checks what depends on the drive's gear ratio `gear_ratio`: the kinematic error's slope
    /// `2A·n` below 0.5, so that the output always moves forward with the rotor.
    pub fn validate_with_gear(&self, prefix: &str, gear_ratio: f64) -> Result<(), ParamError> {
        let slope = 2.0 * self.kinematic_error * gear_ratio;
        if slope < 0.5 {
            return Ok(());
        }
        Err(ParamError::new(
            format!("{prefix}kinematic_error"),
            self.kinematic_error,
            format!(
                "an amplitude below {} rad at gear ratio {gear_ratio} (2A·n < 0.5: the output moves \
                 forward with the rotor)",
                0.25 / gear_ratio
            ),
        ))
    }

    /// The compliance of a drive whose linear stiffness is `stiffness` \[N·m/rad\] and damping
    /// `damping` \[N·m·s/rad\] (link side), on gear ratio `gear_ratio`.
    pub fn compliance(&self, gear_ratio: f64, stiffness: f64, damping: f64) -> Compliance {
        let k1 = self.segments().map_or(stiffness, |s| s.stiffness[0]);
        let half_height = 0.5 * k1 * self.hysteresis;
        Compliance {
            params: *self,
            segments: self.segments(),
            gear_ratio,
            stiffness,
            damping,
            half_height,
            // Saturation within a quarter of the loss after a reversal: k_h = 4H/loss = 2 K1.
            hysteresis_stiffness: 2.0 * k1,
        }
    }
}

/// A drive's compliance, every constant known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compliance {
    /// Its parameters.
    pub params: ComplianceParams,
    /// The three-segment stiffness, if given.
    pub segments: Option<StiffnessSegments>,
    /// `n`.
    pub gear_ratio: f64,
    /// The linear `K` \[N·m/rad\] (used where no segments are given).
    pub stiffness: f64,
    /// `D` \[N·m·s/rad\].
    pub damping: f64,
    /// The hysteresis' half height `H = K1·loss/2` \[N·m\].
    pub half_height: f64,
    /// `k_h` \[N·m/rad\]: the hysteresis torque's slope just after a reversal.
    pub hysteresis_stiffness: f64,
}

/// A spring an implicit engine takes: `τ ≈ K (target − θ_s) + D (target_rate − θ̇_s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSpring {
    /// The tangent stiffness \[N·m/rad\].
    pub stiffness: f64,
    /// The link angle the spring pulls toward \[rad\].
    pub target: f64,
    /// The link speed the damper pulls toward \[rad/s\].
    pub target_rate: f64,
}

impl Compliance {
    /// The kinematic error `e_k(θ_r)` \[rad\] and its derivative `de_k/dθ_r`.
    pub fn kinematic_error(&self, rotor_angle: f64) -> (f64, f64) {
        let a = self.params.kinematic_error;
        if a == 0.0 {
            return (0.0, 0.0);
        }
        let x = 2.0 * rotor_angle + self.params.kinematic_error_phase;
        (a * x.sin(), 2.0 * a * x.cos())
    }

    /// The output angle the rotor commands, `θ_r/n + e_k(θ_r)` \[rad\], and its rate.
    pub fn output(&self, rotor_angle: f64, rotor_velocity: f64) -> (f64, f64) {
        let (e, de) = self.kinematic_error(rotor_angle);
        let n = self.gear_ratio;
        (
            rotor_angle / n + e,
            rotor_velocity / n + de * rotor_velocity,
        )
    }

    /// The lost motion's effective twist `b(δ)` and its slope: 0 within `|δ| ≤ w/2 − r`,
    /// `|δ| − w/2` beyond `w/2 + r`, and between them the parabola `(|δ| − w/2 + r)²/(4r)` that
    /// joins the two with value and slope (C¹), `r = s·w/2` the rounding.
    pub fn backlash(&self, twist: f64) -> (f64, f64) {
        let w = self.params.lost_motion;
        if w == 0.0 {
            return (twist, 1.0);
        }
        let half = 0.5 * w;
        let r = self.params.lost_motion_smoothing * half;
        let u = twist.abs();
        let (value, slope) = if u <= half - r {
            (0.0, 0.0)
        } else if u < half + r {
            let x = u - half + r;
            (x * x / (4.0 * r), x / (2.0 * r))
        } else {
            (u - half, 1.0)
        };
        (twist.signum() * value, slope)
    }

    /// The spring's torque `f` \[N·m\] and slope at the effective twist `twist`.
    pub fn spring(&self, twist: f64) -> (f64, f64) {
        match &self.segments {
            Some(s) => s.torque(twist),
            None => (self.stiffness * twist, self.stiffness),
        }
    }

    /// The hysteresis state after the effective twist moved by `step` \[rad\] from `state` \[N·m\]:
    /// `h⁺ = (h + k_h Δb)/(1 + k_h |Δb|/H)`, implicit, so it stays within ±H.
    pub fn hysteresis_after(&self, state: f64, step: f64) -> f64 {
        if self.half_height == 0.0 {
            return 0.0;
        }
        let k = self.hysteresis_stiffness;
        (state + k * step) / (1.0 + k * step.abs() / self.half_height)
    }

    /// The twist `δ` \[rad\] and its rate of a rotor and a link.
    pub fn twist(
        &self,
        rotor_angle: f64,
        rotor_velocity: f64,
        link_angle: f64,
        link_velocity: f64,
    ) -> (f64, f64) {
        let (out, rate) = self.output(rotor_angle, rotor_velocity);
        (out - link_angle, rate - link_velocity)
    }

    /// The link torque `τ_s` \[N·m\] with the hysteresis at `hysteresis` \[N·m\].
    pub fn link_torque(
        &self,
        hysteresis: f64,
        rotor_angle: f64,
        rotor_velocity: f64,
        link_angle: f64,
        link_velocity: f64,
    ) -> f64 {
        let (twist, rate) = self.twist(rotor_angle, rotor_velocity, link_angle, link_velocity);
        self.static_torque(hysteresis, twist) + self.damping * rate
    }

    /// The torque the twist `twist` carries with the hysteresis at `hysteresis`, without damping:
    /// `f(b(δ)) + h·b'(δ)`. The hysteresis acts where the teeth are engaged (`b' = 1`) and fades over
    /// the dead zone's rounded corners, so that the gap carries nothing; with lost motion, teeth in
    /// contact can only push, so the torque keeps the sign of `b` (0 where the hysteresis would pull).
    pub fn static_torque(&self, hysteresis: f64, twist: f64) -> f64 {
        let (b, db) = self.backlash(twist);
        self.contact(b, self.spring(b).0 + hysteresis * db)
    }

    /// `torque`, or 0 where lost motion is set and `torque` pulls against the contact at `b`.
    fn contact(&self, b: f64, torque: f64) -> f64 {
        if self.params.lost_motion > 0.0 && torque * b < 0.0 {
            0.0
        } else {
            torque
        }
    }

    /// The hysteresis after the twist moved to `twist` from an effective twist `last` \[rad\]:
    /// `(h⁺, b(twist))`. It follows the effective twist `b`, which the gap holds still: the state
    /// keeps its side across the gap, where `b' = 0` keeps it out of the torque.
    pub fn advance_hysteresis(&self, hysteresis: f64, last: f64, twist: f64) -> (f64, f64) {
        let (b, _) = self.backlash(twist);
        (self.hysteresis_after(hysteresis, b - last), b)
    }

    /// The spring an implicit engine takes for the next step, linearised about the twist at
    /// `link_angle` (the caller passes the link angle the step is predicted to reach): its tangent
    /// `K_t = f'(b)·b'` (at least 10⁻⁹ K, so that the target stays finite) and the target
    /// `θ_s + (f + h·b')/K_t` at which it carries that twist's torque. The hysteresis enters through
    /// the target only, explicit over the step: its slope depends on the sense the twist will move
    /// in, which the step does not know. (A first version put that slope in the tangent, guessing
    /// the sense from the last step, and linearised about the step's start: the UR5's base ran
    /// 20° RMS off its path at 1 ms; docs/guide/drive.md.)
    pub fn linearized(
        &self,
        hysteresis: f64,
        rotor_angle: f64,
        rotor_velocity: f64,
        link_angle: f64,
    ) -> LinearSpring {
        let (out, rate) = self.output(rotor_angle, rotor_velocity);
        let twist = out - link_angle;
        let (b, db) = self.backlash(twist);
        let (f, df) = self.spring(b);
        // The tangent leaves out h·b'' too (the hysteresis fading over a corner), which may have
        // either sign; where the contact has let go it is the floor.
        let torque = self.contact(b, f + hysteresis * db);
        let tangent = if torque == 0.0 && b != 0.0 {
            0.0
        } else {
            df * db
        }
        .max(1e-9 * self.stiffness);
        LinearSpring {
            stiffness: tangent,
            target: link_angle + torque / tangent,
            target_rate: rate,
        }
    }

    /// The rotor angle \[rad\] at which the drive, at rest with no hysteresis, carries `torque`
    /// \[N·m\] to a link at `link_angle`: the curve, the dead zone and the kinematic error inverted.
    pub fn rotor_angle_carrying(&self, link_angle: f64, torque: f64) -> f64 {
        let u = torque.abs();
        let b = match &self.segments {
            Some(s) => {
                let [k1, k2, k3] = s.stiffness;
                let [t1, t2] = s.limit_torques;
                let [p1, p2] = s.limit_twists();
                if u <= t1 {
                    u / k1
                } else if u <= t2 {
                    p1 + (u - t1) / k2
                } else {
                    p2 + (u - t2) / k3
                }
            }
            None => u / self.stiffness,
        };
        let w = self.params.lost_motion;
        let twist = if w == 0.0 || b == 0.0 {
            b
        } else {
            let half = 0.5 * w;
            let r = self.params.lost_motion_smoothing * half;
            if b < r {
                (4.0 * r * b).sqrt() + half - r
            } else {
                b + half
            }
        };
        let output = link_angle + torque.signum() * twist;
        // θ_r/n + e_k(θ_r) = output: a contraction, |n·e_k'| = 2A·n < 0.5.
        let n = self.gear_ratio;
        let mut rotor = n * output;
        for _ in 0..200 {
            let next = n * (output - self.kinematic_error(rotor).0);
            if next == rotor {
                break;
            }
            rotor = next;
        }
        rotor
    }

    /// The effective twist `b(δ)` of a rotor and a link (what the hysteresis follows).
    pub fn effective_twist(&self, rotor_angle: f64, link_angle: f64) -> f64 {
        self.backlash(self.static_twist(rotor_angle, link_angle)).0
    }

    /// The twist `δ = θ_r/n + e_k(θ_r) − θ_s` \[rad\] of a rotor and a link.
    pub fn static_twist(&self, rotor_angle: f64, link_angle: f64) -> f64 {
        self.output(rotor_angle, 0.0).0 - link_angle
    }
}
