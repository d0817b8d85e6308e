//! Sizing harmonic drives for a URDF arm (`armsim robot init`, `armsim robot check`): from the worst
//! gravity load and the range of M_jj over the joint ranges (`armsim_arm::loads`), a drive size from a published
//! harmonic-drive size series, and from it rotor inertia, stiffness, friction size, PD gain and the
//! limits. The rule and its sources are in README ("Adding your robot in two commands").
//!
//! Not here: writing the files (`crate::init`), running anything.

use armsim_actuator::required_torque;
pub use armsim_arm::loads::{joint_loads, sample_range, JointLoad};
use armsim_model::RobotModel;

/// One size of the series: catalogue values at a gear ratio (DESIGN §12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveSize {
    /// The size number (14 … 40).
    pub size: u32,
    /// Rated output torque at the gear ratio \[N·m\], link side (SHG-LW catalogue).
    pub rated_torque: f64,
    /// Torsional stiffness K1 at ratio 50 \[N·m/rad\], link side (CSF/CSG catalogue; ratios ≥ 80 are
    /// stiffer, so this is the conservative line).
    pub stiffness: f64,
    /// Wave generator inertia \[kg·m²\], input side (`None`: not in the source).
    pub wave_generator_inertia: Option<f64>,
    /// Maximum input speed with grease \[rad/s\] (`None`: not in the source).
    pub max_input_speed: Option<f64>,
    /// Whether the drive is extrapolated past the series' largest size (scaled by rated torque).
    pub extrapolated: bool,
}

const RPM: f64 = std::f64::consts::PI / 30.0;

/// The rated torques of the SHG-LW series, N·m at ratios 50/80/100/120/160 (`NaN`: the size is not
/// made at that ratio), sizes 14/17/20/25/32/40.
const RATED: [(u32, [f64; 5]); 6] = [
    (14, [7.0, 10.0, 10.0, f64::NAN, f64::NAN]),
    (17, [21.0, 29.0, 31.0, 31.0, f64::NAN]),
    (20, [33.0, 44.0, 52.0, 52.0, 52.0]),
    (25, [51.0, 82.0, 87.0, 87.0, 87.0]),
    (32, [99.0, 153.0, 178.0, 178.0, 178.0]),
    (40, [178.0, 268.0, 345.0, 382.0, 382.0]),
];
const RATIOS: [f64; 5] = [50.0, 80.0, 100.0, 120.0, 160.0];
/// K1 ×10⁴ N·m/rad at ratio 50, sizes 14 … 40.
const STIFFNESS: [f64; 6] = [0.34e4, 0.81e4, 1.3e4, 2.5e4, 5.4e4, 10e4];
/// Wave generator inertia ×10⁻⁴ kg·m², sizes 14 … 40 (size 14 not in the source).
const WAVE_GENERATOR: [Option<f64>; 6] = [
    None,
    Some(0.079e-4),
    Some(0.193e-4),
    Some(0.413e-4),
    Some(1.69e-4),
    Some(4.50e-4),
];
/// Maximum input speed, r/min, sizes 14 … 40 (size 14 not in the source).
const MAX_INPUT_SPEED: [Option<f64>; 6] = [
    None,
    Some(7300.0),
    Some(6500.0),
    Some(5600.0),
    Some(4800.0),
    Some(4000.0),
];

/// The size whose friction is the paper's (`friction_scale = 1`): size 25 at ratio 100, whose
/// no-load running torque, about 0.2 N·m at 2000 r/min and 20 °C (CSD manual, DESIGN §12), is the
/// paper's drive's f_s* = 0.163 N·m within the chart's reading.
pub const REFERENCE_RATED_TORQUE: f64 = 87.0;
/// The paper's rotor inertia \[kg·m²\] (DESIGN §8), for the reference size.
pub const REFERENCE_ROTOR_INERTIA: f64 = 1e-3;
/// The paper's PD gain per unit friction size (Kp = 5 at friction_scale 1: PD alone stops
/// f_s*/Kp = 1.87° short).
pub const KP_PER_FRICTION_SCALE: f64 = 5.0;
/// The highest torsion frequency √(K/M_jj) kept at a 1 ms step \[rad/s\]: the UR5's wrists ran
/// resolved on both engines at about 600 rad/s (robots/ur5/actuators.toml), ω·dt = 0.6.
pub const MAX_TORSION_FREQUENCY_AT_1MS: f64 = 600.0;

/// The largest `ω·dt` a torsion mode is kept at: [`MAX_TORSION_FREQUENCY_AT_1MS`] × 1 ms.
pub const MAX_TORSION_STEP: f64 = MAX_TORSION_FREQUENCY_AT_1MS * 1e-3;

/// The physics step for a control period `control_period` \[s\], at most `max_step`, that keeps a
/// torsion mode of `fastest` \[rad/s\] resolved (`ω·dt ≤ 0.6`): `control_period / m` with `m` the
/// least whole number of steps a period that does both. Returns `(dt, m)`.
pub fn physics_step(control_period: f64, max_step: f64, fastest: f64) -> (f64, usize) {
    let need = |x: f64| (x - 1e-9).ceil().max(1.0) as usize;
    let m = need(control_period / max_step).max(need(fastest * control_period / MAX_TORSION_STEP));
    (control_period / m as f64, m)
}
/// Structural damping ratio written: DESIGN §2 (ζ = 0.05 suffices at K = 1e5, K = 1e4 needs 0.2;
/// the catalogue stiffnesses are 3.4e3 … 1e5).
pub const DAMPING_RATIO: f64 = 0.2;
/// The share of the repeated-peak torque the URDF's effort is taken as: rated ≥ effort / 2
/// (repeated peak about 2-2.5 × rated, DESIGN §12; the low end is conservative).
pub const EFFORT_TO_RATED: f64 = 0.5;
/// The gravity hold's margin on the rated torque: rated ≥ 1.5 × the worst gravity load.
pub const GRAVITY_MARGIN: f64 = 1.5;
/// A torque limit raised to the sizing rule is raised for this much friction (the +20% that the
/// written experiment applies to the two most loaded joints).
pub const FRICTION_HEADROOM: f64 = 1.2;

/// The series at `gear_ratio`: each size's rated torque at the largest catalogue ratio ≤ `gear_ratio`
/// (the ratio-50 column below 50); sizes not made at that ratio are left out.
pub fn size_series(gear_ratio: f64) -> Vec<DriveSize> {
    let column = RATIOS.iter().rposition(|&r| r <= gear_ratio).unwrap_or(0);
    RATED
        .iter()
        .enumerate()
        .filter(|(_, (_, rated))| rated[column].is_finite())
        .map(|(i, (size, rated))| DriveSize {
            size: *size,
            rated_torque: rated[column],
            stiffness: STIFFNESS[i],
            wave_generator_inertia: WAVE_GENERATOR[i],
            max_input_speed: MAX_INPUT_SPEED[i].map(|r| r * RPM),
            extrapolated: false,
        })
        .collect()
}

/// The smallest size of the series rated for `needed` \[N·m\], link side; past the largest, that
/// one scaled by rated torque (stiffness and inertia in proportion), marked `extrapolated`.
pub fn choose_size(series: &[DriveSize], needed: f64) -> DriveSize {
    if let Some(s) = series.iter().find(|s| s.rated_torque >= needed) {
        return *s;
    }
    let last = *series.last().expect("a non-empty series");
    let k = needed / last.rated_torque;
    DriveSize {
        rated_torque: needed,
        stiffness: last.stiffness * k,
        wave_generator_inertia: last.wave_generator_inertia.map(|i| i * k),
        extrapolated: true,
        ..last
    }
}

/// One joint's drive as sized, with where each value came from.
#[derive(Debug, Clone, PartialEq)]
pub struct SizedDrive {
    /// Joint name.
    pub name: String,
    /// The dynamics over the range.
    pub load: JointLoad,
    /// The size chosen.
    pub size: DriveSize,
    /// The rated torque the joint needs \[N·m\], link side: max(effort/2, 1.5·worst load).
    pub needed_rated_torque: f64,
    /// Gear ratio.
    pub gear_ratio: f64,
    /// The paper's friction times this.
    pub friction_scale: f64,
    /// \[kg·m²\].
    pub rotor_inertia: f64,
    /// \[N·m/rad\], link side.
    pub stiffness: f64,
    /// ζ.
    pub damping_ratio: f64,
    /// \[N·m\], rotor side.
    pub torque_limit: f64,
    /// \[rad/s\].
    pub rotor_speed_limit: f64,
    /// Rotor N·m per link rad.
    pub kp: f64,
    /// √(K/M_jj) over the range \[rad/s\].
    pub torsion_frequency: [f64; 2],
    /// Where a value departs from its rule, and why (written into the files).
    pub notes: Vec<String>,
}

/// Sizes joint `j` of `model` with `load`, at `gear_ratio`. The stiffness is the size's catalogue
/// K1 whatever the torsion mode: the experiment's physics step is chosen for it ([`physics_step`]).
pub fn size_drive(model: &RobotModel, j: usize, load: JointLoad, gear_ratio: f64) -> SizedDrive {
    let joint = &model.joints[j];
    let mut notes = Vec::new();
    let needed = (EFFORT_TO_RATED * joint.effort).max(GRAVITY_MARGIN * load.worst_gravity_load);
    let series = size_series(gear_ratio);
    let size = choose_size(&series, needed);
    if size.extrapolated {
        notes.push(format!(
            "needs a rated torque of {needed:.1} N·m, beyond the series' largest size (40): scaled up from it by rated torque"
        ));
    }
    let friction_scale = size.rated_torque / REFERENCE_RATED_TORQUE;
    let mut rotor_inertia = REFERENCE_ROTOR_INERTIA * friction_scale;
    if let Some(wg) = size.wave_generator_inertia {
        if rotor_inertia < wg {
            rotor_inertia = wg;
            notes.push("rotor inertia raised to the wave generator's (the least it can be)".into());
        }
    }
    let stiffness = size.stiffness;
    let load_rotor = load.worst_gravity_load / gear_ratio;
    let rule = required_torque(load_rotor, friction_scale * FRICTION_HEADROOM);
    let mut torque_limit = joint.effort / gear_ratio;
    if torque_limit < rule {
        notes.push(format!(
            "torque limit raised from the URDF's effort ({:.3} N·m, {:.4} N·m at the rotor) to the sizing rule's {rule:.4} N·m: the effort cannot hold the worst gravity load ({:.3} N·m) plus the friction",
            joint.effort, torque_limit, load.worst_gravity_load
        ));
        torque_limit = rule;
    }
    let mut rotor_speed_limit = joint.velocity * gear_ratio;
    let cap = size
        .max_input_speed
        .or_else(|| series.iter().find_map(|s| s.max_input_speed));
    if let Some(cap) = cap {
        if rotor_speed_limit > cap {
            notes.push(format!(
                "rotor speed limit capped at the size's maximum input speed {:.0} r/min (the URDF's velocity × n is {:.0} r/min)",
                cap / RPM,
                rotor_speed_limit / RPM
            ));
            rotor_speed_limit = cap;
        }
    }
    let torsion_frequency = [
        (stiffness / load.inertia[1].max(1e-300)).sqrt(),
        (stiffness / load.inertia[0].max(1e-300)).sqrt(),
    ];
    SizedDrive {
        name: joint.name.clone(),
        load,
        size,
        needed_rated_torque: needed,
        gear_ratio,
        friction_scale,
        rotor_inertia,
        stiffness,
        damping_ratio: DAMPING_RATIO,
        torque_limit,
        rotor_speed_limit,
        kp: KP_PER_FRICTION_SCALE * friction_scale,
        torsion_frequency,
        notes,
    }
}

/// Why a joint cannot be sized, naming it and what to pass instead.
pub fn unsizable(model: &RobotModel, j: usize) -> Option<String> {
    let joint = &model.joints[j];
    if !(joint.effort.is_finite() && joint.effort > 0.0) {
        return Some(format!(
            "joint `{}` has effort limit {} in the URDF: expected a positive torque [N·m]; pass `--effort {}=N·m`",
            joint.name, joint.effort, joint.name
        ));
    }
    if !(joint.velocity.is_finite() && joint.velocity > 0.0) {
        return Some(format!(
            "joint `{}` has velocity limit {} in the URDF: expected a positive speed [rad/s]; pass `--velocity {}=RAD_PER_S`",
            joint.name, joint.velocity, joint.name
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series at ratio 100 is the catalogue's column; ratios between columns take the lower one;
    /// size 14 is not made at 160.
    #[test]
    fn the_series_takes_the_catalogue_column() {
        let s = size_series(100.0);
        let rated: Vec<f64> = s.iter().map(|d| d.rated_torque).collect();
        assert_eq!(rated, vec![10.0, 31.0, 52.0, 87.0, 178.0, 345.0]);
        assert_eq!(size_series(90.0)[3].rated_torque, 82.0);
        assert_eq!(size_series(160.0)[0].size, 20);
        assert_eq!(choose_size(&s, 31.0).size, 17);
        assert_eq!(choose_size(&s, 31.5).size, 20);
        let big = choose_size(&s, 690.0);
        assert!(big.extrapolated && (big.stiffness - 2e5).abs() < 1e-6);
    }
}
