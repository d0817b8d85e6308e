//! The fuzzy gain against Tables I-II as read in DESIGN §6.

use armsim_control::{FuzzyGain, FuzzyTable};

#[test]
fn memberships_partition_unity_and_peak_at_breakpoints() {
    let t = FuzzyTable::default();
    for i in 0..=400 {
        let x = i as f64 * 0.005;
        let s: f64 = t.memberships(x).iter().sum();
        assert!((s - 1.0).abs() < 1e-12, "sum {s} at {x}");
    }
    assert_eq!(t.memberships(0.03), [1.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(t.memberships(0.3), [0.0, 1.0, 0.0, 0.0, 0.0]);
    assert_eq!(t.memberships(0.5), [0.0, 0.0, 1.0, 0.0, 0.0]);
    assert_eq!(t.memberships(0.7), [0.0, 0.0, 0.0, 1.0, 0.0]);
    assert_eq!(t.memberships(3.0), [0.0, 0.0, 0.0, 0.0, 1.0]);
}

#[test]
fn height_defuzzification_interpolates_the_factors() {
    let t = FuzzyTable::default();
    assert_eq!(t.factor(0.04, 1.0), 1.0); // dead band
    assert!((t.factor(0.3, 1.0) - 1.05).abs() < 1e-12);
    assert!((t.factor(0.4, 1.0) - 1.075).abs() < 1e-12);
    assert!((t.factor(2.0, 1.0) - 1.20).abs() < 1e-12);
    // Halfway between e1 and e2: half Z (1), half S (1.05).
    assert!((t.factor(0.175, 1.0) - 1.025).abs() < 1e-12);
}

#[test]
fn over_compensation_mirrors_the_factors() {
    let t = FuzzyTable::default();
    // Positive move, negative error: the joint passed the reference.
    assert!((t.factor(-0.4, 1.0) - (2.0 - 1.075)).abs() < 1e-12);
    // Negative move, positive error: passed as well.
    assert!((t.factor(0.4, -1.0) - (2.0 - 1.075)).abs() < 1e-12);
    // Negative move, negative error: under-compensated.
    assert!((t.factor(-0.4, -1.0) - 1.075).abs() < 1e-12);
}

#[test]
fn nominal_follows_the_gain() {
    let t = FuzzyTable::default();
    let mut g = FuzzyGain::new(1.0);
    let a = g.update(&t, 0.3, 1.0);
    assert!((a - 1.05).abs() < 1e-12);
    let b = g.update(&t, 0.3, 1.0);
    assert!((b - 1.05 * 1.05).abs() < 1e-12);
    assert_eq!(g.update(&t, 0.01, 1.0), b);
}
