//! The Stribeck + Coulomb + viscous friction law, with separate static and dynamic levels, and its
//! rotor step (a plant law beside Gomes-Rosa, issue 29).
//!
//! `F(v) = sign(v)·g(v) + σ₂ v`, `g(v) = F_c + (F_s − F_c)·exp(−(|v|/v_s)^δ)` (Armstrong-Hélouvry's
//! Stribeck curve). At rest the friction is set-valued, anywhere in `[−F_s, F_s]`: the rotor step
//! keeps the rotor stopped when the torque that would stop it within the step lies in that range
//! (a velocity-level projection, stable at any step), and otherwise slides with the curve's dry part
//! frozen at the step's start and its viscous part implicit.

use serde::{Deserialize, Serialize};

use crate::error::ParamError;

/// The coefficients of the Stribeck curve, symmetric in the two senses, rotor side. Every field
/// defaults to a value taken from the paper's drive, so that the two laws describe drives of one
/// size: the mean of the Gomes-Rosa fit's two dry coefficients as Coulomb, its lowest stationary speed
/// `θ̇_lim` as the Stribeck speed, a static level 20% above Coulomb (an assumption: the paper's law
/// has no separate static level), and as viscous slope the one the Gomes-Rosa law tends to at high
/// speed (the catalogue's no-load running torque, [`crate::CATALOGUE_REFERENCE_SPEED`]). The fit's
/// own low-speed viscous coefficients (0.24-0.26 N·m/(rad/s), fitted below 2.2 rad/s) would ask
/// 35 N·m of a UR5 rotor at 140 rad/s. A Stribeck curve cannot rise and level off as the fit does:
/// between 0.2 and 20 rad/s it lies 0.15-0.3 N·m below it (docs/guide/drive.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StribeckParams {
    /// Coulomb (dynamic) friction `F_c` \[N·m\], > 0. Default 0.1756705 (the mean of the paper's
    /// `f_p` and `−f_n`).
    pub coulomb: f64,
    /// Static (breakaway) friction `F_s` \[N·m\], ≥ `coulomb`. Default 0.2108046 (1.2 × `coulomb`).
    pub static_friction: f64,
    /// Stribeck speed `v_s` \[rad/s\], > 0. Default 0.07 (the paper's `θ̇_lim`).
    pub stribeck_velocity: f64,
    /// Shape exponent `δ`, from 0.5 to 4. Default 2 (a Gaussian decline).
    pub exponent: f64,
    /// Viscous coefficient `σ₂` \[N·m/(rad/s)\], ≥ 0. Default 0.0021401 (the mean of the
    /// Gomes-Rosa law's two high-speed slopes at the paper's drive: its 0.44219 and 0.45425 N·m at
    /// the junctions over 2000 r/min).
    pub viscous: f64,
}

impl Default for StribeckParams {
    fn default() -> Self {
        StribeckParams {
            coulomb: 0.1756705,
            static_friction: 0.2108046,
            stribeck_velocity: 0.07,
            exponent: 2.0,
            viscous: 0.0021401,
        }
    }
}

impl StribeckParams {
    /// The torque levels and the viscous slope multiplied by `factor` (a size factor or a friction
    /// variation); the speeds and the shape stay.
    pub fn scaled(mut self, factor: f64) -> Self {
        self.coulomb *= factor;
        self.static_friction *= factor;
        self.viscous *= factor;
        self
    }

    /// Checks the coefficients; errors name the field under `prefix` (e.g. `"stribeck."`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let field = |name: &str| format!("{prefix}{name}");
        let ranges = [
            (
                "coulomb",
                self.coulomb,
                1e-9,
                1e5,
                "a dry friction from 1e-9 to 1e5 N·m",
            ),
            (
                "static_friction",
                self.static_friction,
                1e-9,
                1e5,
                "a static friction from 1e-9 to 1e5 N·m",
            ),
            (
                "stribeck_velocity",
                self.stribeck_velocity,
                1e-9,
                1e3,
                "a speed from 1e-9 to 1e3 rad/s",
            ),
            (
                "exponent",
                self.exponent,
                0.5,
                4.0,
                "an exponent from 0.5 to 4",
            ),
            (
                "viscous",
                self.viscous,
                0.0,
                1e5,
                "a viscous coefficient from 0 to 1e5 N·m/(rad/s)",
            ),
        ];
        for (name, value, lo, hi, expected) in ranges {
            if !(value.is_finite() && (lo..=hi).contains(&value)) {
                return Err(ParamError::new(field(name), value, expected));
            }
        }
        if self.static_friction < self.coulomb {
            return Err(ParamError::new(
                field("static_friction"),
                self.static_friction,
                format!(
                    "a static friction at least the Coulomb friction ({})",
                    self.coulomb
                ),
            ));
        }
        Ok(())
    }

    /// The dry part `g(|v|)` \[N·m\], a magnitude: `F_s` at rest, falling to `F_c`.
    pub fn dry(&self, speed: f64) -> f64 {
        let x = (speed.abs() / self.stribeck_velocity).powf(self.exponent);
        self.coulomb + (self.static_friction - self.coulomb) * (-x).exp()
    }

    /// The steady sliding friction `F(v) = sign(v)·g(v) + σ₂ v` \[N·m\] (0 at rest).
    pub fn sliding(&self, velocity: f64) -> f64 {
        if velocity == 0.0 {
            return 0.0;
        }
        velocity.signum() * self.dry(velocity) + self.viscous * velocity
    }

    /// One velocity step of a rotor of inertia `inertia` \[kg·m²\] at `velocity` \[rad/s\] under the
    /// torque `driving` \[N·m\] (everything but friction). Returns the new velocity and the friction
    /// torque applied over the step, `driving − I (v⁺ − v)/dt` \[N·m\].
    pub fn velocity_step(&self, inertia: f64, velocity: f64, driving: f64, dt: f64) -> (f64, f64) {
        let momentum = inertia * velocity + dt * driving;
        // The friction that stops the rotor within the step; at rest it may take any value up to F_s.
        let stopping = momentum / dt;
        if velocity == 0.0 && stopping.abs() <= self.static_friction {
            return (0.0, driving);
        }
        let sense = if velocity != 0.0 {
            velocity.signum()
        } else {
            stopping.signum()
        };
        let dry = self.dry(velocity);
        let next = (momentum - dt * sense * dry) / (inertia + dt * self.viscous);
        // Friction cannot reverse the motion: a crossing of zero within the step ends at rest.
        let next = if next * sense < 0.0 { 0.0 } else { next };
        (next, driving - inertia * (next - velocity) / dt)
    }
}
