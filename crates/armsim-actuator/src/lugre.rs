//! The LuGre friction law (Canudas de Wit, Olsson, Åström and Lischinsky 1995) with its bristle
//! state, and its rotor step (a plant law beside Gomes-Rosa, issue 29).
//!
//! `ż = v − σ₀ |v| z / g(v)`, `F = σ₀ z + σ₁ ż + σ₂ v`, with `g` and `σ₂` the Stribeck curve's
//! ([`StribeckParams`]). At a constant speed the bristle settles at `z = sign(v) g(v)/σ₀`, so the
//! steady friction is the Stribeck curve; near rest the friction is a spring of stiffness `σ₀` in
//! the rotor's displacement (presliding), and a changing speed gives frictional lag.
//!
//! The step is linear-implicit: the bristle's relaxation rate `a = σ₀|v|/g(v)` is frozen at the
//! step's start, and `z⁺ = (z + dt v⁺)/(1 + dt a)` with the rotor's `v⁺` solved together, so the
//! stiff bristle (`√(σ₀/I_r)` up to 10⁴ rad/s) is stable at any step.

use serde::{Deserialize, Serialize};

use crate::error::ParamError;
use crate::stribeck::StribeckParams;

/// The rotor displacement \[rad\] over which the bristles take up the static friction by default:
/// `σ₀ = F_s / 1 mrad`. An assumption of the order of a harmonic drive's presliding range seen
/// from the motor (1 mrad at the rotor is 0.6 µrad at the link of a ratio-100 gear).
pub const DEFAULT_PRESLIDING_DISPLACEMENT: f64 = 1e-3;

/// The bristle parameters of the LuGre law (its curve is the joint's `[stribeck]` table). Every
/// field may be left out.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LugreParams {
    /// Bristle stiffness `σ₀` \[N·m/rad\], rotor side, > 0. Default `F_s` /
    /// [`DEFAULT_PRESLIDING_DISPLACEMENT`] (210.8 N·m/rad with the default curve).
    pub sigma0: Option<f64>,
    /// Bristle damping `σ₁` \[N·m·s/rad\], ≥ 0. Default `2√(σ₀ I_r)`: the bristle critically damped
    /// on the rotor's inertia.
    pub sigma1: Option<f64>,
}

impl LugreParams {
    /// Checks the given fields; errors name the field under `prefix` (e.g. `"lugre."`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        if let Some(s0) = self.sigma0 {
            if !(s0.is_finite() && (1e-6..=1e12).contains(&s0)) {
                return Err(ParamError::new(
                    format!("{prefix}sigma0"),
                    s0,
                    "a bristle stiffness from 1e-6 to 1e12 N·m/rad (> 0)",
                ));
            }
        }
        if let Some(s1) = self.sigma1 {
            if !(s1.is_finite() && (0.0..=1e9).contains(&s1)) {
                return Err(ParamError::new(
                    format!("{prefix}sigma1"),
                    s1,
                    "a bristle damping from 0 to 1e9 N·m·s/rad",
                ));
            }
        }
        Ok(())
    }

    /// The law on the curve `curve` for a rotor of inertia `rotor_inertia` \[kg·m²\], defaults filled.
    pub fn law(&self, curve: StribeckParams, rotor_inertia: f64) -> Lugre {
        let sigma0 = self
            .sigma0
            .unwrap_or(curve.static_friction / DEFAULT_PRESLIDING_DISPLACEMENT);
        let sigma1 = self.sigma1.unwrap_or(2.0 * (sigma0 * rotor_inertia).sqrt());
        Lugre {
            curve,
            sigma0,
            sigma1,
        }
    }
}

/// A LuGre law with every constant known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lugre {
    /// Its steady-state (Stribeck) curve.
    pub curve: StribeckParams,
    /// `σ₀` \[N·m/rad\].
    pub sigma0: f64,
    /// `σ₁` \[N·m·s/rad\].
    pub sigma1: f64,
}

impl Lugre {
    /// The bristle's relaxation rate `a = σ₀|v|/g(v)` \[1/s\] at `velocity`.
    fn relaxation(&self, velocity: f64) -> f64 {
        self.sigma0 * velocity.abs() / self.curve.dry(velocity)
    }

    /// The bristle and the friction after one step at a prescribed `velocity` over `dt` from the
    /// bristle deflection `bristle` \[rad\]: `(z⁺, F)`.
    pub fn at_velocity(&self, bristle: f64, velocity: f64, dt: f64) -> (f64, f64) {
        let a = self.relaxation(velocity);
        let next = (bristle + dt * velocity) / (1.0 + dt * a);
        let rate = (next - bristle) / dt;
        let force = self.sigma0 * next + self.sigma1 * rate + self.curve.viscous * velocity;
        (next, force)
    }

    /// One velocity step of a rotor of inertia `inertia` at `velocity` under `driving` (everything
    /// but friction, N·m) from the bristle deflection `bristle` \[rad\]. Returns `(v⁺, friction
    /// torque over the step)`; [`Lugre::bristle_after`] gives the bristle's new deflection.
    pub fn velocity_step(
        &self,
        bristle: f64,
        inertia: f64,
        velocity: f64,
        driving: f64,
        dt: f64,
    ) -> (f64, f64) {
        let a = self.relaxation(velocity);
        let c = 1.0 / (1.0 + dt * a);
        let z = bristle;
        // F(v⁺) = α + β v⁺: with c = 1/(1 + dt·a), z⁺ = c(z + dt v⁺) and ż = (z⁺ − z)/dt = c(v⁺ − a z).
        let alpha = self.sigma0 * c * z - self.sigma1 * a * c * z;
        let beta = self.sigma0 * c * dt + self.sigma1 * c + self.curve.viscous;
        let next = (inertia * velocity + dt * (driving - alpha)) / (inertia + dt * beta);
        (next, alpha + beta * next)
    }

    /// The bristle's deflection after a step from `bristle` in which the rotor went from `velocity`
    /// to `next` \[rad/s\]: `z⁺ = (z + dt v⁺)/(1 + dt a(v))`.
    pub fn bristle_after(&self, bristle: f64, velocity: f64, next: f64, dt: f64) -> f64 {
        (bristle + dt * next) / (1.0 + dt * self.relaxation(velocity))
    }
}
