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
    for v in [0.07, 0.5, 1.0, 2.0, -0.07, -0.5, -1.0, -2.4] {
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

#[test]
fn beyond_the_fit_the_peak_is_held_and_flagged() {
    let m = FrictionModel::paper();
    let e = m.evaluate(3.0, 0.0);
    assert!(e.beyond_fit);
    assert_eq!(e.torque, m.peak_torque(Sense::Pos));
    let e = m.evaluate(-3.0, 0.0);
    assert!(e.beyond_fit);
    assert_eq!(e.torque, m.peak_torque(Sense::Neg));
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
