//! The catalogue compliance (issue 29) against closed forms: the three-segment curve continuous with
//! its slopes and the catalogue's own worked example, the hysteresis loop's width and the lost
//! motion's dead zone at their set values under a slow sinusoidal twist, the kinematic error's
//! period and amplitude, and the linearised spring an engine takes.

use armsim_actuator::{Compliance, ComplianceParams};

const N: f64 = 100.0;
const K: f64 = 1e5;

fn compliance(params: ComplianceParams) -> Compliance {
    params.validate("compliance.").unwrap();
    params.compliance(N, K, 0.0)
}

/// Harmonic Drive AG, CHA series manual (1018854 12/2015 V01), §4.2 "Calculation of the torsion
/// angle", p. 68: T1 = 29 N·m, K1 = 6.7e4, T2 = 108 N·m, K2 = 1.1e5, K3 = 1.2e5 N·m/rad; at T = 60 N·m
/// the twist is 29/6.7e4 + 31/1.1e5 = 7.15e-4 rad (2.5 arc-min).
fn catalogue_example() -> ComplianceParams {
    ComplianceParams {
        stiffness: Some([6.7e4, 1.1e5, 1.2e5]),
        limit_torques: Some([29.0, 108.0]),
        ..ComplianceParams::default()
    }
}

#[test]
fn the_three_segment_curve_is_continuous_with_its_slopes_and_gives_the_catalogues_example() {
    let c = compliance(catalogue_example());
    let s = c.segments.unwrap();
    let [p1, p2] = s.limit_twists();
    // The worked example, both ways.
    let twist: f64 = 29.0 / 6.7e4 + (60.0 - 29.0) / 1.1e5;
    assert!(
        (twist - 7.15e-4).abs() < 5e-7,
        "the manual prints 7.15e-4: {twist}"
    );
    assert!((c.spring(twist).0 - 60.0).abs() < 1e-9);
    assert!((c.spring(-twist).0 + 60.0).abs() < 1e-9, "odd in the twist");
    // Continuous at the limit torques: one-sided values within rounding of each other and of T1, T2.
    for (p, t) in [(p1, 29.0), (p2, 108.0)] {
        let eps = 1e-12;
        let (below, above) = (c.spring(p - eps).0, c.spring(p + eps).0);
        assert!((below - t).abs() < 1e-6 && (above - t).abs() < 1e-6);
    }
    // The slopes, by central differences inside each segment (exact for a linear piece).
    for (x, k) in [
        (0.5 * p1, 6.7e4),
        (0.5 * (p1 + p2), 1.1e5),
        (2.0 * p2, 1.2e5),
    ] {
        let h = 1e-7;
        let slope = (c.spring(x + h).0 - c.spring(x - h).0) / (2.0 * h);
        assert!(
            ((slope - k) / k).abs() < 1e-6,
            "slope at {x}: {slope} against {k}"
        );
        assert_eq!(c.spring(x).1, k);
    }
}

/// A slow sinusoidal twist `b = A sin(ωt)`, 20 000 samples a period, two periods (the first settles
/// the state): the torques at each sample.
fn sweep(c: &Compliance, amplitude: f64) -> Vec<(f64, f64)> {
    let samples = 20_000;
    let mut h = 0.0;
    let mut last = 0.0;
    let mut out = Vec::new();
    for k in 0..=2 * samples {
        let b = amplitude * (std::f64::consts::TAU * k as f64 / samples as f64).sin();
        h = c.hysteresis_after(h, b - last);
        last = b;
        if k >= samples {
            out.push((b, c.spring(b).0 + h));
        }
    }
    out
}

/// Where the torque crosses zero going up and going down (linear interpolation between samples).
fn zero_crossings(curve: &[(f64, f64)]) -> (f64, f64) {
    let (mut up, mut down) = (f64::NAN, f64::NAN);
    for w in curve.windows(2) {
        let ((b0, t0), (b1, t1)) = (w[0], w[1]);
        if t0 < 0.0 && t1 >= 0.0 {
            up = b0 + (b1 - b0) * (-t0) / (t1 - t0);
        }
        if t0 > 0.0 && t1 <= 0.0 {
            down = b0 + (b1 - b0) * (-t0) / (t1 - t0);
        }
    }
    (up, down)
}

/// The loop's width at zero torque is the set loss. After a reversal the state saturates as
/// `exp(−k_h Δb/H)` = `exp(−4Δb/loss)`; the zero crossings lie a travel of about the amplitude
/// (20 losses) past the reversal, so saturation is complete to e⁻⁸⁰; at saturation the implicit
/// update's fixed point is `h = ±H` exactly. What is left is the interpolation between samples
/// (a step of 2πA/20 000 = 0.006 losses, on a curve that is linear there): 1e-3 of the loss.
#[test]
fn the_hysteresis_loop_is_as_wide_as_the_set_loss() {
    for base in [ComplianceParams::default(), catalogue_example()] {
        let loss = 2.9e-4; // 1 arc-min
        let c = compliance(ComplianceParams {
            hysteresis: loss,
            ..base
        });
        let curve = sweep(&c, 20.0 * loss);
        let (up, down) = zero_crossings(&curve);
        // Loading needs more torque than unloading (the loop dissipates): loading crosses zero
        // torque at a negative twist, unloading at a positive one.
        let width = down - up;
        assert!(
            ((width - loss) / loss).abs() < 1e-3,
            "width {width} against {loss}"
        );
        // Symmetric about zero, and the torque at the loop's top and bottom is the spring's ± H.
        assert!((up + down).abs() < 1e-3 * loss);
    }
}

/// The dead zone's width is the set lost motion: the torque's straight parts, extrapolated to zero,
/// meet the twist axis `w` apart, and within `w/2 − r` of the centre the drive carries nothing. The
/// rounded corners end at `w/2 + r` (r = 0.05 w), so beyond 2w the curve is its asymptote and the
/// intercepts are exact to rounding: within 1e-9 w is asked.
#[test]
fn the_lost_motion_is_a_dead_zone_of_the_set_width() {
    let w = 2e-3;
    let c = compliance(ComplianceParams {
        lost_motion: w,
        ..ComplianceParams::default()
    });
    let curve = sweep(&c, 4.0 * w);
    // Inside the zone the drive carries (almost) nothing: at the centre exactly nothing.
    assert_eq!(c.spring(c.backlash(0.0).0).0, 0.0);
    assert_eq!(c.spring(c.backlash(0.44 * w).0).0, 0.0);
    assert!(
        c.spring(c.backlash(0.46 * w).0).0 > 0.0,
        "the rounded corner carries a little"
    );
    // The asymptotes: least squares on the samples with |b| ≥ 2 w, each side.
    let intercept = |sign: f64| {
        let pts: Vec<(f64, f64)> = curve
            .iter()
            .filter(|(b, _)| b * sign >= 2.0 * w)
            .map(|&(b, _)| (b, c.spring(c.backlash(b).0).0))
            .collect();
        let n = pts.len() as f64;
        let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
        let (mx, my) = (sx / n, sy / n);
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
        let slope = sxy / sxx;
        assert!(
            ((slope - K) / K).abs() < 1e-2,
            "beyond the zone the slope is K"
        );
        mx - my / slope
    };
    let width = intercept(1.0) - intercept(-1.0);
    assert!(((width - w) / w).abs() < 1e-9, "width {width} against {w}");
}

/// `e_k = A sin(2θ_r + φ)`: over two rotor turns the output's error against θ_r/n peaks at ±A and
/// repeats every half turn of the wave generator (π of rotor angle), so its zero crossings are π/2
/// apart.
#[test]
fn the_kinematic_error_has_its_period_and_amplitude() {
    let a = 1.45e-4; // half of a 1 arc-min transmission accuracy
    let c = compliance(ComplianceParams {
        kinematic_error: a,
        kinematic_error_phase: 0.3,
        ..ComplianceParams::default()
    });
    let samples = 100_000;
    let mut errors = Vec::with_capacity(samples);
    for k in 0..samples {
        let theta = 4.0 * std::f64::consts::PI * k as f64 / samples as f64;
        errors.push((theta, c.output(theta, 0.0).0 - theta / N));
    }
    let max = errors.iter().map(|e| e.1).fold(f64::MIN, f64::max);
    let min = errors.iter().map(|e| e.1).fold(f64::MAX, f64::min);
    // The samples are 1.3e-4 rad of rotor apart: the peak is missed by at most A(1 − cos(2·6e-5)).
    assert!((max - a).abs() < 1e-8 * a && (min + a).abs() < 1e-8 * a);
    let crossings: Vec<f64> = errors
        .windows(2)
        .filter(|w| w[0].1.signum() != w[1].1.signum())
        .map(|w| w[0].0)
        .collect();
    assert_eq!(
        crossings.len(),
        8,
        "two zero crossings a period, four periods in two turns"
    );
    for pair in crossings.windows(2) {
        let gap = pair[1] - pair[0];
        assert!(
            (gap - std::f64::consts::FRAC_PI_2).abs() < 2e-4,
            "gap {gap}"
        );
    }
    // Its rate: d/dt (θ_r/n + e_k) = θ̇_r (1/n + 2A cos(2θ_r + φ)).
    let (_, rate) = c.output(1.0, 3.0);
    assert!((rate - 3.0 * (1.0 / N + 2.0 * a * (2.0f64 + 0.3).cos())).abs() < 1e-15);
}

/// The linearised spring carries the current torque at the current link angle, and its stiffness is
/// the curve's tangent: `K_t (target − θ_s) = f(b(δ)) + h`, and a small link move changes the torque
/// by `−K_t Δθ_s` to first order.
#[test]
fn the_linearised_spring_carries_the_torque_with_the_tangent() {
    let c = compliance(ComplianceParams {
        lost_motion: 1e-4,
        kinematic_error: 5e-5,
        ..catalogue_example()
    });
    for (rotor, link) in [(0.01, 0.0), (0.05, 0.0), (-0.2, -0.0021), (0.12, 0.00135)] {
        let spring = c.linearized(0.0, rotor, 0.0, link);
        let torque = c.link_torque(0.0, rotor, 0.0, link, 0.0);
        let carried = spring.stiffness * (spring.target - link);
        assert!((carried - torque).abs() <= 1e-9 * torque.abs().max(1.0));
        let dq = 1e-9;
        let moved = c.link_torque(0.0, rotor, 0.0, link + dq, 0.0);
        let predicted = torque - spring.stiffness * dq;
        assert!(
            (moved - predicted).abs() <= 1e-3 * spring.stiffness * dq + 1e-9,
            "rotor {rotor}, link {link}: {moved} against {predicted}"
        );
    }
}

/// Non-physical parameters are refused naming the key: T2 below T1, a negative width, a lone half
/// of the segments.
#[test]
fn bad_compliance_is_refused_naming_the_key() {
    let err = |p: ComplianceParams| p.validate("joints.elbow.compliance.").unwrap_err().field;
    assert_eq!(
        err(ComplianceParams {
            limit_torques: Some([108.0, 29.0]),
            ..catalogue_example()
        }),
        "joints.elbow.compliance.limit_torques[1]"
    );
    assert_eq!(
        err(ComplianceParams {
            lost_motion: -1e-4,
            ..ComplianceParams::default()
        }),
        "joints.elbow.compliance.lost_motion"
    );
    assert_eq!(
        err(ComplianceParams {
            hysteresis: f64::NAN,
            ..ComplianceParams::default()
        }),
        "joints.elbow.compliance.hysteresis"
    );
    assert_eq!(
        err(ComplianceParams {
            limit_torques: None,
            ..catalogue_example()
        }),
        "joints.elbow.compliance.limit_torques"
    );
    assert_eq!(
        err(ComplianceParams {
            stiffness: Some([6.7e4, 0.0, 1.2e5]),
            ..catalogue_example()
        }),
        "joints.elbow.compliance.stiffness[1]"
    );
    assert!(!ComplianceParams::default().is_on());
}

/// The rest state a run starts from: the rotor angle that carries a torque, inverted through the
/// curve, the rounded dead zone and the kinematic error, gives that torque back.
#[test]
fn the_rotor_angle_carrying_a_torque_gives_it_back() {
    let c = compliance(ComplianceParams {
        lost_motion: 2e-4,
        kinematic_error: 1e-4,
        kinematic_error_phase: 1.0,
        ..catalogue_example()
    });
    for torque in [0.0, 1e-3, 0.2, 20.0, -29.0, 60.0, -150.0] {
        for link in [0.0, 0.7, -1.3] {
            let rotor = c.rotor_angle_carrying(link, torque);
            let back = c.link_torque(0.0, rotor, 0.0, link, 0.0);
            assert!(
                (back - torque).abs() < 1e-6 * torque.abs().max(1.0),
                "{torque} N·m at {link}: {back}"
            );
        }
    }
    assert!(ComplianceParams {
        kinematic_error: 3e-3,
        ..ComplianceParams::default()
    }
    .validate_with_gear("c.", 100.0)
    .is_err());
}
