//! The drive models of issue 29 on the arm: the catalogue compliance (assets/drives/ur5_catalogue.toml)
//! and the friction laws beside Gomes-Rosa run on both engines alike, switching them off gives the
//! paper's plant bit for bit, and the catalogue file is robots/ur5/actuators.toml plus compliance.

use std::path::PathBuf;

use armsim_arm::engine::{FeatherstoneEngine, RapierEngine};
use armsim_arm::run::{run_repetition, Repetition};
use armsim_arm::setup::{prepare, train_networks, ArmModel};
use armsim_arm::spec::{ExperimentSpec, SMALL_MOVES_SPEC};
use armsim_control::CompensationMode;

fn cache() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("armsim-net-cache")
}

/// The small moves with 6 s holds, from the repository root.
fn small_moves(edit: impl Fn(&mut ExperimentSpec)) -> ArmModel {
    let mut spec = ExperimentSpec::parse(SMALL_MOVES_SPEC, "small_moves").unwrap();
    for seg in &mut spec.trajectory.segments {
        seg.hold = 6.0;
    }
    spec.spec_dir = PathBuf::from(".");
    edit(&mut spec);
    let mut arm = prepare(&spec, "test").unwrap();
    train_networks(&mut arm, Some(&cache())).unwrap();
    arm
}

fn catalogue(spec: &mut ExperimentSpec) {
    spec.actuators = Some(PathBuf::from("assets/drives/ur5_catalogue.toml"));
}

fn featherstone(arm: &ArmModel, mode: CompensationMode) -> Repetition {
    let mut engine = FeatherstoneEngine::new(arm.multibody.clone(), &arm.home);
    let n = arm.joints.len();
    run_repetition(arm, &mut engine, mode, &vec![[1.0; 2]; n], 1).unwrap()
}

fn rapier(arm: &ArmModel, mode: CompensationMode) -> Repetition {
    let mut engine =
        RapierEngine::new(&arm.model, arm.spec.gravity, &arm.springs, &arm.home, false).unwrap();
    let n = arm.joints.len();
    run_repetition(arm, &mut engine, mode, &vec![[1.0; 2]; n], 1).unwrap()
}

/// The largest |Δq| over the samples \[deg\] and |Δe_ss| over the windows \[deg\].
fn differences(a: &Repetition, b: &Repetition) -> (f64, f64) {
    let n = a.steady_state_error.len();
    let mut dq = 0.0f64;
    for ((_, x), (_, y)) in a.samples.iter().zip(&b.samples) {
        for j in 0..n {
            dq = dq.max((x[j].q - y[j].q).abs().to_degrees());
        }
    }
    let mut de = 0.0f64;
    for j in 0..n {
        for s in 0..2 {
            if let (Some(x), Some(y)) = (a.steady_state_error[j][s], b.steady_state_error[j][s]) {
                de = de.max((x - y).abs().to_degrees());
            }
        }
    }
    (dq, de)
}

/// Both engines step the same linearised springs; on the linear drive they agree to 1e-6° (tests/arm.rs).
/// With the catalogue's compliance the spring's tangent changes each step (K1 to K2, the dead zone's
/// corners, the hysteresis' slope after a reversal), and the engines integrate it by their own
/// schemes (rapier's implicit spring, the Featherstone Cholesky solve). They reach 1.7e-6° in q and
/// 5e-8° in e_ss (2026-12-18); asked within 1e-5°, ten times the linear drive's bound.
#[test]
fn the_catalogue_compliance_runs_alike_on_both_engines() {
    let arm = small_moves(catalogue);
    assert_eq!(
        arm.joints.iter().filter(|j| j.compliance.is_some()).count(),
        4
    );
    let mode = CompensationMode::Nn;
    let (dq, de) = differences(&featherstone(&arm, mode), &rapier(&arm, mode));
    println!("catalogue compliance: engines differ by {dq:.3e} deg in q, {de:.3e} deg in e_ss");
    assert!(dq < 1e-5 && de < 1e-5, "q {dq} deg, e_ss {de} deg");
}

/// With `compliance = false` and the paper's law, the catalogue file runs the paper's plant: the
/// same samples, bit for bit, as robots/ur5/actuators.toml.
#[test]
fn switched_off_the_drive_models_are_the_papers_plant_bit_for_bit() {
    let plain = featherstone(&small_moves(|_| {}), CompensationMode::NnFuzzy);
    let off = featherstone(
        &small_moves(|s| {
            catalogue(s);
            s.compliance = false;
            s.load_friction = Some(0.0);
            s.plant_friction = Some(armsim_actuator::FrictionLawKind::GomesRosa);
        }),
        CompensationMode::NnFuzzy,
    );
    assert_eq!(plain.samples.len(), off.samples.len());
    for ((ta, a), (tb, b)) in plain.samples.iter().zip(&off.samples) {
        assert_eq!(ta, tb);
        assert_eq!(a, b);
    }
    assert_eq!(plain.steady_state_error, off.steady_state_error);
}

/// The Stribeck and LuGre plants run on both engines alike under PD alone: the friction is the
/// rotor's, the same code after either engine's link step. (With the network trained on Gomes-Rosa
/// the joints go into a limit cycle on these plants, docs/guide/drive.md, and two engines'
/// rounding then parts the trajectories; that is the mismatch, not the engines.)
#[test]
fn the_other_friction_laws_run_alike_on_both_engines() {
    for law in [
        armsim_actuator::FrictionLawKind::Stribeck,
        armsim_actuator::FrictionLawKind::Lugre,
    ] {
        let arm = small_moves(|s| s.plant_friction = Some(law));
        let mode = CompensationMode::None;
        let (dq, de) = differences(&featherstone(&arm, mode), &rapier(&arm, mode));
        println!("{law:?}: engines differ by {dq:.3e} deg in q, {de:.3e} deg in e_ss");
        // tests/arm.rs holds the linear drive to 1e-6°; these reach 3e-7 and 7e-7 (2026-12-18):
        // twice that bound leaves room for the stick decision at rest.
        assert!(dq < 2e-6 && de < 2e-6, "{law:?}: q {dq} deg, e_ss {de} deg");
    }
}

/// The networks are trained on the plant's own law unless the spec's `trained_on` names another.
/// At a rotor speed of 1 rad/s, inside the protocol's moves, the Stribeck curve and the Gomes-Rosa
/// fit part by 0.197 N·m times the joint's `friction_scale` (0.098 N·m at the least, 0.5); the
/// networks fit their patterns there to 0.003-0.008 N·m RMS (the summary's "fit" band, 2026-12-24),
/// so each must lie within a quarter of that gap of its own law's curve, on its side of the gap.
#[test]
fn the_networks_are_trained_on_the_plants_law_unless_trained_on_names_another() {
    use armsim_actuator::{FrictionLaw, FrictionLawKind};
    let own = small_moves(|s| s.plant_friction = Some(FrictionLawKind::Stribeck));
    let paper = small_moves(|s| {
        s.plant_friction = Some(FrictionLawKind::Stribeck);
        s.trained_on = Some(FrictionLawKind::GomesRosa);
    });
    let v = 1.0;
    for (a, b) in own.joints.iter().zip(&paper.joints) {
        if a.is_ideal() {
            continue;
        }
        assert_eq!(a.training_law.kind, FrictionLawKind::Stribeck, "{}", a.name);
        // The nominal curve: the plant's carries the experiment's friction variation on top.
        let ratio = a.plant.stribeck.coulomb / a.training_law.stribeck.coulomb;
        assert!((ratio - a.friction_variation).abs() < 1e-12, "{}", a.name);
        assert_eq!(b.training_law, FrictionLaw::default(), "{}", b.name);
        let curve = a.training_law.stribeck.sliding(v);
        let fit = a.nominal_friction.sliding(v);
        let gap = fit - curve;
        assert!(
            gap > 0.19 * a.friction_scale,
            "{}: the laws part by {gap} N·m",
            a.name
        );
        let on_curve = a.net.as_ref().unwrap().predict(curve, v);
        let on_fit = b.net.as_ref().unwrap().predict(fit, v);
        println!(
            "{}: Stribeck {curve:.4}, its network {on_curve:.4}; fit {fit:.4}, its network {on_fit:.4}",
            a.name
        );
        assert!(
            (on_curve - curve).abs() < 0.25 * gap,
            "{}: {on_curve}",
            a.name
        );
        assert!((on_fit - fit).abs() < 0.25 * gap, "{}: {on_fit}", b.name);
    }
}

/// The catalogue file is robots/ur5/actuators.toml with compliance tables added, nothing else.
#[test]
fn the_catalogue_file_is_the_ur5s_drives_plus_compliance() {
    let model = armsim_model::load_urdf(
        std::path::Path::new("robots/ur5/robot.urdf"),
        &Default::default(),
    )
    .unwrap();
    let plain = armsim_model::ActuatorsFile::load(
        std::path::Path::new("robots/ur5/actuators.toml"),
        &model,
    )
    .unwrap();
    let cat = armsim_model::ActuatorsFile::load(
        std::path::Path::new("assets/drives/ur5_catalogue.toml"),
        &model,
    )
    .unwrap();
    for (a, b) in plain.joints.iter().zip(&cat.joints) {
        let (Some(a), Some(b)) = (a.harmonic(), b.harmonic()) else {
            panic!("both harmonic")
        };
        let mut b = b.clone();
        b.compliance = armsim_actuator::ComplianceParams::default();
        assert_eq!(*a, b);
    }
}

/// The hysteresis is explicit over a physics step (`Compliance::linearized`): on the default cycle's
/// first transfer (69° of the base in 1.8 s, rotor speeds to 140 rad/s) the catalogue drives at 1 ms
/// track as at 0.25 ms. A tangent that guessed the twist's sense put the base 20° RMS off at 1 ms;
/// held explicit the motion RMS of every drive agrees within 10% and 0.02° (its measured spread
/// at 1e-3, 1e-4 and 2e-5 s over the whole cycle was under 10%, docs/guide/drive.md).
#[test]
fn the_catalogue_drives_at_one_millisecond_track_as_at_a_quarter() {
    let run = |dt: f64| {
        let mut spec = ExperimentSpec::parse(armsim_arm::spec::DEFAULT_SPEC, "default").unwrap();
        spec.trajectory.segments.truncate(1);
        spec.physics_dt = dt;
        spec.spec_dir = PathBuf::from(".");
        catalogue(&mut spec);
        let mut arm = prepare(&spec, "test").unwrap();
        train_networks(&mut arm, Some(&cache())).unwrap();
        featherstone(&arm, CompensationMode::Nn)
    };
    let (coarse, fine) = (run(1e-3), run(2.5e-4));
    let (coarse, fine) = (&coarse.segments[0].rms_error, &fine.segments[0].rms_error);
    for j in 0..coarse.len() {
        let (a, b) = (coarse[j].to_degrees(), fine[j].to_degrees());
        println!("joint {j}: motion RMS {a:.4} deg at 1 ms, {b:.4} deg at 0.25 ms");
        assert!(
            (a - b).abs() <= 0.1 * b + 0.02,
            "joint {j}: {a} against {b}"
        );
    }
}
