//! Parameters of one harmonic-drive joint actuator (paper Fig. 1, Eq. 1).

use serde::{Deserialize, Serialize};

use crate::coupling::ElasticDrive;
use crate::error::ParamError;
use crate::friction::{FrictionModel, FrictionParams};

fn default_damping_ratio() -> f64 {
    0.0
}

/// The default rotor speed limit \[rad/s\]: 3500 r/min, the limit for the average input speed of
/// grease-lubricated CSF/CSG harmonic drives of sizes 14-32 (Harmonic Drive CSF/CSG catalogue,
/// rating table; DESIGN §12, unverified there). A trajectory asking a rotor to go faster is refused.
pub const RATED_INPUT_SPEED: f64 = 3500.0 * std::f64::consts::PI / 30.0;

/// Serde default of the rotor speed limit.
pub fn default_rotor_speed_limit() -> f64 {
    RATED_INPUT_SPEED
}

/// The friction-relevant torque envelope of the paper scenario \[N·m\], rotor side: its torque limit,
/// just below the Gomes-Rosa fit's peak (0.453 N·m at +2.150 rad/s). On a loaded arm joint the
/// friction-relevant part of the motor torque, `|T_m − g_j/n|`, is bounded by this times the joint's
/// friction size factor (DESIGN §7), and the joint's network is trained over that range.
pub const PAPER_FRICTION_ENVELOPE: f64 = 0.44;

/// The sizing rule: the motor torque a drive needs to carry a gravity load `load` (rotor side, N·m)
/// and still move against its friction in the load's sense, with room for control:
/// `max(1.5·|load|, |load| + PAPER_FRICTION_ENVELOPE · friction_scale)` \[N·m\]. A drive with a smaller
/// torque limit saturates holding the load, and its compensation cannot work (README, "Sizing").
pub fn required_torque(load: f64, friction_scale: f64) -> f64 {
    (1.5 * load.abs()).max(load.abs() + PAPER_FRICTION_ENVELOPE * friction_scale)
}

/// The harmonic drive of one joint: motor rotor, gear, internal elasticity and friction.
///
/// Sides: `rotor_*` is the motor side, before the gear; `link_*` the joint output after it.
/// The link torque of the elastic drive is `τ_s = K (θ_r/n − θ_s) + D (θ̇_r/n − θ̇_s)` with
/// `D = 2 ζ √(K · I_s)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveParams {
    /// Gear ratio `n` (rotor turns per link turn), > 0. Required.
    pub gear_ratio: f64,
    /// Rotor inertia `I_r` \[kg·m²\], > 0. Required.
    pub rotor_inertia: f64,
    /// Load inertia at the gear output `I_s` \[kg·m²\], > 0. Required.
    pub link_inertia: f64,
    /// Internal stiffness `K` of the drive \[N·m/rad\], link side, > 0. Required.
    pub stiffness: f64,
    /// Structural damping ratio `ζ` of the drive, ≥ 0. Default 0 (the paper has none).
    #[serde(default = "default_damping_ratio")]
    pub damping_ratio: f64,
    /// Motor torque limit \[N·m\], rotor side, > 0. Required.
    pub torque_limit: f64,
    /// Friction coefficients (every field defaults to the paper's values). Default: the paper's.
    #[serde(default)]
    pub friction: FrictionParams,
    /// The rotor speed limit, the drive's input-speed rating \[rad/s\], > 0. Default
    /// [`RATED_INPUT_SPEED`] (366.5 rad/s, 3500 r/min).
    #[serde(default = "default_rotor_speed_limit")]
    pub rotor_speed_limit: f64,
}

/// The range a drive's parameter may take, `(name, lowest, highest)`, SI units (rotor side but
/// `link_inertia`). Wide enough for any harmonic drive from a finger joint to a heavy robot's base,
/// and narrow enough that no finite-but-absurd value (`1e300`, `1e-300`) reaches the integrator:
/// docs/reference/limits.md lists them.
pub const PHYSICAL_RANGES: [(&str, f64, f64); 7] = [
    ("gear_ratio", 1.0, 1e4),
    ("rotor_inertia", 1e-10, 10.0),
    ("link_inertia", 1e-9, 1e5),
    ("stiffness", 1e-3, 1e9),
    ("torque_limit", 1e-6, 1e5),
    ("rotor_speed_limit", 1e-3, 1e5),
    ("damping_ratio", 0.0, 100.0),
];

/// Checks `value` of parameter `name` against [`PHYSICAL_RANGES`] (a name not listed: finite);
/// the error names `prefix` + `name`.
pub fn check_physical(prefix: &str, name: &str, value: f64) -> Result<(), ParamError> {
    let range = PHYSICAL_RANGES.iter().find(|(n, _, _)| *n == name);
    let ok = value.is_finite() && range.is_none_or(|&(_, lo, hi)| (lo..=hi).contains(&value));
    if ok {
        return Ok(());
    }
    Err(ParamError::new(
        format!("{prefix}{name}"),
        value,
        match range {
            Some(&(_, lo, hi)) => format!(
                "a number from {} to {} (a real drive's range)",
                crate::error::shown(lo),
                crate::error::shown(hi)
            ),
            None => "a finite number".to_string(),
        },
    ))
}

impl DriveParams {
    /// The paper scenario's drive (DESIGN §8): n = 100, I_r = 1e-3, I_s = 50, K = 1e5, limit 0.44 N·m.
    pub fn paper() -> Self {
        DriveParams {
            gear_ratio: 100.0,
            rotor_inertia: 1e-3,
            link_inertia: 50.0,
            stiffness: 1e5,
            damping_ratio: 0.0,
            torque_limit: PAPER_FRICTION_ENVELOPE,
            friction: FrictionParams::paper(),
            rotor_speed_limit: RATED_INPUT_SPEED,
        }
    }

    /// Checks every field; errors name the field under `prefix` (e.g. `"drive."`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let positive = [
            ("gear_ratio", self.gear_ratio),
            ("rotor_inertia", self.rotor_inertia),
            ("link_inertia", self.link_inertia),
            ("stiffness", self.stiffness),
            ("torque_limit", self.torque_limit),
            ("rotor_speed_limit", self.rotor_speed_limit),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamError::new(
                    format!("{prefix}{name}"),
                    value,
                    "a finite positive number",
                ));
            }
            check_physical(prefix, name, value)?;
        }
        if !(self.damping_ratio.is_finite() && self.damping_ratio >= 0.0) {
            return Err(ParamError::new(
                format!("{prefix}damping_ratio"),
                self.damping_ratio,
                "a finite number ≥ 0",
            ));
        }
        check_physical(prefix, "damping_ratio", self.damping_ratio)?;
        self.friction.validate(&format!("{prefix}friction."))
    }

    /// The rigid-approximation inertia of Eq. 2, `I_r + I_s/n²` \[kg·m²\], rotor side.
    pub fn equivalent_inertia(&self) -> f64 {
        self.rotor_inertia + self.link_inertia / (self.gear_ratio * self.gear_ratio)
    }

    /// The drive's damping `D = 2 ζ √(K · I_s)` \[N·m·s/rad\], link side.
    pub fn damping(&self) -> f64 {
        2.0 * self.damping_ratio * (self.stiffness * self.link_inertia).sqrt()
    }

    /// The elastic coupling of this drive: its gear, rotor, `K` and `D` ([`DriveParams::damping`]).
    pub fn elastic(&self) -> ElasticDrive {
        ElasticDrive {
            gear_ratio: self.gear_ratio,
            rotor_inertia: self.rotor_inertia,
            stiffness: self.stiffness,
            damping: self.damping(),
        }
    }

    /// The friction model of this drive, validated.
    pub fn friction_model(&self) -> Result<FrictionModel, ParamError> {
        FrictionModel::new(self.friction)
    }
}
