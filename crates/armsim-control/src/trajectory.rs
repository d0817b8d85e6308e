//! Minimum-jerk reference moves with rests and holds.

use serde::{Deserialize, Serialize};

/// Position, velocity and acceleration of a reference at one instant (link side: rad, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    /// θ_ref \[rad\].
    pub position: f64,
    /// θ̇_ref \[rad/s\].
    pub velocity: f64,
    /// θ̈_ref \[rad/s²\].
    pub acceleration: f64,
}

/// One point-to-point move: rest at `start`, a minimum-jerk segment to `end`, then a hold.
///
/// `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, `τ = (t − rest)/duration`; peak velocity `1.875 Δ/duration`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MinimumJerkMove {
    /// Start position \[rad\].
    pub start: f64,
    /// End position \[rad\].
    pub end: f64,
    /// Rest before the move \[s\].
    pub rest: f64,
    /// Duration of the move \[s\], > 0.
    pub duration: f64,
    /// Hold after the move \[s\].
    pub hold: f64,
}

impl MinimumJerkMove {
    /// Total time rest + duration + hold \[s\].
    pub fn total_time(&self) -> f64 {
        self.rest + self.duration + self.hold
    }

    /// Peak |velocity| of the move \[rad/s\].
    pub fn peak_velocity(&self) -> f64 {
        1.875 * (self.end - self.start).abs() / self.duration
    }

    /// The reference at time `t` \[s\] from the start of the rest.
    pub fn sample(&self, t: f64) -> Reference {
        let d = self.end - self.start;
        let tau = ((t - self.rest) / self.duration).clamp(0.0, 1.0);
        let inside = t > self.rest && t < self.rest + self.duration;
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
        let (sd, sdd) = if inside {
            (
                t2 * (30.0 - 60.0 * tau + 30.0 * t2) / self.duration,
                tau * (60.0 - 180.0 * tau + 120.0 * t2) / (self.duration * self.duration),
            )
        } else {
            (0.0, 0.0)
        };
        Reference {
            position: self.start + d * s,
            velocity: d * sd,
            acceleration: d * sdd,
        }
    }
}
