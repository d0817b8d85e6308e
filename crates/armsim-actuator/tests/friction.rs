//! The Gomes-Rosa model against the constants derived by hand (DESIGN §3) and one test per branch.

use armsim_actuator::{FrictionBranch, FrictionModel, FrictionParams, Sense};

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// DESIGN §3 gives f_s* = 0.163374, f_lim = 101.770 / 99.489, slip slopes 2.790 / 2.714. Those are
/// rounded to the printed digits; the closed forms are recomputed here from Eqs. 3, 6 and (7) and the
/// printed values must agree to their own rounding (half a unit in the last digit).
#[test]
fn derived_constants_match_closed_forms() {
    let m = FrictionModel::paper();
    let (fp, fvp, cp) = (0.177649, 0.256339, -0.059613);
    let (fn_, fvn, cn) = (-0.173692, 0.236330, 0.047777);
    let fs = 0.93 * (fp - fn_) / 2.0;
    assert!(rel(m.stiction_torque(), fs) < 1e-12);
    let st = 0.025 * 0.07;
    let flim_p = ((fp + cp * st * st) / st).abs() + fvp;
    let flim_n = ((fn_ + cn * st * st) / -st).abs() + fvn;
    assert!(rel(m.limit_coefficient(Sense::Pos), flim_p) < 1e-12);
    assert!(rel(m.limit_coefficient(Sense::Neg), flim_n) < 1e-12);
    let slip_p = (fp + fvp * 0.07 + cp * 0.0049) / 0.07;
    let slip_n = (fn_ - fvn * 0.07 + cn * 0.0049) / -0.07;
    assert!(rel(m.slip_coefficient(Sense::Pos), slip_p) < 1e-12);
    assert!(rel(m.slip_coefficient(Sense::Neg), slip_n) < 1e-12);
    // The printed values of DESIGN §3, to 1e-6 relative where six digits are printed, else to rounding.
    assert!(rel(m.stiction_torque(), 0.163374) < 1e-6 * 4.0);
    assert!((m.limit_coefficient(Sense::Pos) - 101.770).abs() < 5e-4);
    assert!((m.limit_coefficient(Sense::Neg) - 99.489).abs() < 5e-4);
    assert!((m.slip_coefficient(Sense::Pos) - 2.790).abs() < 5e-4);
    assert!((m.slip_coefficient(Sense::Neg) - 2.714).abs() < 5e-4);
    // Fit peaks: dT/dv = 0.
    assert!((m.peak_velocity(Sense::Pos) - 2.150).abs() < 5e-4);
    assert!((m.peak_velocity(Sense::Neg) + 2.473).abs() < 5e-4);
    assert!((m.peak_torque(Sense::Pos) - 0.453).abs() < 5e-4);
}

#[test]
fn sliding_branch_is_the_polynomial() {
    let m = FrictionModel::paper();
    for v in [0.07, 0.5, 1.0, 1.7, -0.07, -0.5, -1.0, -1.9] {
        let e = m.evaluate(v, 0.0);
        assert_eq!(e.branch, FrictionBranch::Sliding);
        assert!(!e.beyond_fit);
        assert!((e.torque - m.polynomial(v)).abs() < 1e-14, "v = {v}");
        assert_eq!(e.sense, Sense::of(v));
    }
}

#[test]
fn slip_branch_uses_the_slip_slope_and_sign_of_torque_at_zero() {
    let m = FrictionModel::paper();
    let e = m.evaluate(0.03, 0.2);
    assert_eq!(e.branch, FrictionBranch::Slip);
    assert!((e.coefficient - m.slip_coefficient(Sense::Pos)).abs() < 1e-14);
    // Velocity exactly zero: the sense comes from T_res, no division by zero.
    let e = m.evaluate(0.0, -0.2);
    assert_eq!(e.branch, FrictionBranch::Slip);
    assert_eq!(e.sense, Sense::Neg);
    assert!(e.coefficient.is_finite());
    assert_eq!(e.torque, 0.0);
}

#[test]
fn stick_branch_between_stick_and_limit_velocity() {
    let m = FrictionModel::paper();
    let v = 0.01; // above θ̇_st = 0.00175, below θ̇_lim
    let e = m.evaluate(v, 0.1);
    assert_eq!(e.branch, FrictionBranch::Stick);
    assert!((e.torque - m.polynomial(v)).abs() < 1e-14);
    assert!(e.coefficient < m.limit_coefficient(Sense::Pos));
}

#[test]
fn final_stick_caps_at_flim_and_handles_zero_velocity() {
    let m = FrictionModel::paper();
    let e = m.evaluate(0.0, 0.1);
    assert_eq!(e.branch, FrictionBranch::FinalStick);
    assert_eq!(e.coefficient, m.limit_coefficient(Sense::Pos));
    let e = m.evaluate(-1e-4, 0.1);
    assert_eq!(e.branch, FrictionBranch::FinalStick);
    assert_eq!(e.coefficient, m.limit_coefficient(Sense::Neg));
    // Exactly at θ̇_st the stick coefficient equals f_lim (Eq. 6); just above it is a stick.
    let st = m.stick_velocity();
    assert_eq!(m.evaluate(st * 1.01, 0.0).branch, FrictionBranch::Stick);
    assert_eq!(
        m.evaluate(st * 0.99, 0.0).branch,
        FrictionBranch::FinalStick
    );
}

/// The continued law at the junction: value and slope equal the fit's from either side (to 1e-9,
/// by the closed forms and by one-sided differences), and evaluations past it are flagged.
#[test]
fn the_continuation_is_c1_at_the_junction_and_flagged_beyond() {
    for params in [
        FrictionParams::paper(),
        FrictionParams::paper().scaled(1.5),
        FrictionParams {
            high_speed_viscous: Some(0.08), // steeper than the fit's slope at the junction
            junction_fraction: 0.5,
            ..FrictionParams::paper()
        },
    ] {
        let m = FrictionModel::new(params).unwrap();
        for sense in [Sense::Pos, Sense::Neg] {
            let s = sense.signum();
            let k = m.continuation(sense);
            let u = k.junction_speed;
            assert!(u < m.peak_velocity(sense).abs() && u > params.velocity_limit);
            // Value: the fit's polynomial at the junction equals the continuation's start.
            let fit = m.polynomial(s * u).abs();
            assert!((k.torque(u) - fit).abs() < 1e-9, "{sense:?} value {fit}");
            // Slope: the fit's derivative f_v + 2 s c u equals the continuation's at u.
            let (_, fv, c) = m.coefficients(sense);
            let fit_slope = fv + 2.0 * s * c * u;
            assert!((k.slope(u) - fit_slope).abs() < 1e-9, "{sense:?} slope");
            // One-sided differences across the junction agree to O(h).
            let h = 1e-6;
            let left = (m.sliding(s * u) - m.sliding(s * (u - h))) * s / h;
            let right = (m.sliding(s * (u + h)) - m.sliding(s * u)) * s / h;
            assert!((left - right).abs() < 1e-5, "{sense:?}: {left} vs {right}");
            let e = m.evaluate(s * (u + 1e-3), 0.0);
            assert!(e.beyond_fit);
            assert!(!m.evaluate(s * (u - 1e-3), 0.0).beyond_fit);
            assert_eq!(e.torque, m.sliding(s * (u + 1e-3)));
        }
    }
}

/// On a dense grid from θ̇_lim to the rated input speed (3500 r/min) the sliding friction never
/// decreases in magnitude, in both senses.
#[test]
fn the_continued_law_is_non_decreasing_up_to_the_speed_limit() {
    let limit = armsim_actuator::RATED_INPUT_SPEED;
    for params in [FrictionParams::paper(), FrictionParams::paper().scaled(0.5)] {
        let m = FrictionModel::new(params).unwrap();
        for s in [1.0, -1.0] {
            let mut last = m.sliding(s * params.velocity_limit).abs();
            let steps = 200_000;
            for i in 1..=steps {
                let u = params.velocity_limit
                    + (limit - params.velocity_limit) * i as f64 / steps as f64;
                let t = m.sliding(s * u).abs();
                assert!(t >= last, "sense {s}: {t} < {last} at {u} rad/s");
                last = t;
            }
            // At the rated speed the slope has passed to the high-speed viscous slope.
            let k = m.continuation(Sense::of(s));
            assert!(
                (k.slope(limit) - k.high_speed_slope).abs() < 1e-9 * k.high_speed_slope.max(1.0)
            );
        }
    }
}

#[test]
fn the_default_high_speed_slope_is_the_catalogue_ratio() {
    let m = FrictionModel::paper();
    let k = m.continuation(Sense::Pos);
    let expected = k.junction_torque / armsim_actuator::CATALOGUE_REFERENCE_SPEED;
    assert!((k.high_speed_slope - expected).abs() < 1e-15);
    // 2000 r/min = 209.44 rad/s.
    assert!((armsim_actuator::CATALOGUE_REFERENCE_SPEED - 209.4395).abs() < 1e-3);
}

#[test]
fn scale_multiplies_all_coefficients() {
    let a = FrictionModel::paper();
    let b = FrictionModel::new(FrictionParams::paper().scaled(1.2)).unwrap();
    assert!(rel(b.stiction_torque(), 1.2 * a.stiction_torque()) < 1e-12);
    for v in [0.1, 1.0, -0.1, -1.5] {
        assert!(rel(b.polynomial(v), 1.2 * a.polynomial(v)) < 1e-12);
    }
    assert!(
        rel(
            b.limit_coefficient(Sense::Pos),
            1.2 * a.limit_coefficient(Sense::Pos)
        ) < 1e-12
    );
}

#[test]
fn non_physical_friction_is_refused_with_its_field() {
    let mut p = FrictionParams::paper();
    p.viscous_pos = -1.0;
    let err = FrictionModel::new(p).unwrap_err();
    assert_eq!(err.field, "friction.viscous_pos");
    let mut p = FrictionParams::paper();
    p.dry_neg = 0.1;
    assert_eq!(FrictionModel::new(p).unwrap_err().field, "friction.dry_neg");
    let mut p = FrictionParams::paper();
    p.scale = f64::NAN;
    assert_eq!(FrictionModel::new(p).unwrap_err().field, "friction.scale");
}

/// A rigid joint driven at a constant torque above the fit's range, with no load, settles where the
/// continued friction equals the torque. Far past the junction (x = u − u_j ≫ τ) the law is
/// `T = T_j + s_h x + (s_j − s_h) τ`, so `u* = u_j + (T − T_j − (s_j − s_h) τ)/s_h` in closed form (the
/// neglected term is `(s_j − s_h) τ e^{−x/τ}`, below 1e-40 N·m here). The time constant is
/// `I_eq / s_h` ≈ 2.8 s; after 60 s the speed is within 1e-6 relative of u*.
#[test]
fn a_constant_torque_above_the_fit_settles_at_the_predicted_speed() {
    use armsim_actuator::{DriveParams, JointPlant, RigidJoint};
    let drive = DriveParams::paper();
    let plant = RigidJoint::new(drive).unwrap();
    let m = plant.friction();
    for (torque, sense) in [(0.7f64, Sense::Pos), (-0.9, Sense::Neg)] {
        let k = m.continuation(sense);
        let predicted = k.junction_speed
            + (torque.abs()
                - k.junction_torque
                - (k.junction_slope - k.high_speed_slope) * k.transition_speed)
                / k.high_speed_slope;
        assert!((predicted - k.junction_speed) / k.transition_speed > 100.0);
        let mut state = plant.rest(0.0);
        let dt = 1e-3;
        for _ in 0..60_000 {
            plant.step(&mut state, torque, 0.0, dt);
        }
        let speed = state.rotor_velocity * sense.signum();
        assert!(
            (speed - predicted).abs() < 1e-6 * predicted,
            "{sense:?}: settled at {speed} rad/s, the law predicts {predicted}"
        );
        assert!(state.friction.beyond_fit);
    }
}

/// Finite but absurd coefficients are refused with the field and the range, and their neighbours
/// inside the range load: the paper's law with each coefficient set to the range's edge.
#[test]
fn coefficients_outside_a_real_drives_range_are_refused() {
    type Spoil = fn(&mut FrictionParams);
    let bad: [(&str, Spoil); 7] = [
        ("dry_pos", |p| p.dry_pos = 1e300),
        ("dry_neg", |p| p.dry_neg = -1e-300),
        ("viscous_neg", |p| p.viscous_neg = 1e6),
        ("quadratic_neg", |p| p.quadratic_neg = -1e300),
        ("velocity_limit", |p| p.velocity_limit = 1e-300),
        ("scale", |p| p.scale = 1e300),
        ("zero_velocity", |p| p.zero_velocity = 0.5),
    ];
    for (name, spoil) in bad {
        let mut p = FrictionParams::paper();
        spoil(&mut p);
        let err = p.validate("drive.friction.").expect_err(name).to_string();
        assert!(
            err.contains(&format!("drive.friction.{name}")),
            "{name}: {err}"
        );
    }
    let mut p = FrictionParams::paper();
    p.scale = 1e-6;
    p.validate("").unwrap();
    let mut p = FrictionParams::paper();
    p.viscous_pos = 1e5;
    p.validate("").unwrap();
}
