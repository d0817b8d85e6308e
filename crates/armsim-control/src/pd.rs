//! Proportional-derivative control on the link angle, in rotor torque units.

use armsim_actuator::DriveParams;
use serde::{Deserialize, Serialize};

/// PD gains: `T_c = Kp (θ_ref − θ_s) + Kd (θ̇_ref − θ̇_s)` (rotor N·m from link rad and rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdGains {
    /// Proportional gain \[N·m (rotor) per rad (link)\].
    pub kp: f64,
    /// Derivative gain \[N·m (rotor) per rad/s (link)\].
    pub kd: f64,
}

impl PdGains {
    /// Critically damped gains for the rigid joint: `Kd = 2 √(Kp · I_eq · n)`.
    pub fn critically_damped(kp: f64, equivalent_inertia: f64, gear_ratio: f64) -> Self {
        PdGains {
            kp,
            kd: 2.0 * (kp * equivalent_inertia * gear_ratio).sqrt(),
        }
    }

    /// The gains for `drive`: `kp`, and `kd` when given, else critically damped for the rigid joint
    /// with the drive's `I_eq = I_r + I_s/n²` ([`DriveParams::equivalent_inertia`]). The one place the
    /// default Kd is computed.
    pub fn for_drive(kp: f64, kd: Option<f64>, drive: &DriveParams) -> Self {
        let critical = PdGains::critically_damped(kp, drive.equivalent_inertia(), drive.gear_ratio);
        PdGains {
            kp,
            kd: kd.unwrap_or(critical.kd),
        }
    }

    /// The control torque `T_c` \[N·m\], rotor side.
    pub fn torque(&self, position_error: f64, velocity_error: f64) -> f64 {
        self.kp * position_error + self.kd * velocity_error
    }
}
