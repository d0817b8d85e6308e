//! The plant's friction laws beside Gomes-Rosa (issue 29) against their closed forms: the Stribeck
//! curve as the steady state of its rotor step, LuGre's steady state equal to that curve and its
//! presliding stiffness σ₀, the load-dependent term as a raised breakaway and a raised sliding level,
//! and the paper's plant unchanged bit for bit.

use armsim_actuator::{
    ElasticDrive, FrictionLawKind, FrictionModel, LugreParams, PlantFriction, RotorState,
    StribeckParams,
};

const DT: f64 = 1e-4;

fn drive() -> ElasticDrive {
    ElasticDrive {
        gear_ratio: 100.0,
        rotor_inertia: 1e-3,
        stiffness: 1e5,
        damping: 0.0,
    }
}

/// The default curve with the fit's low-speed viscous slope (0.246 N·m/(rad/s)), so that a free
/// rotor reaches its steady speed within `I/σ₂` = 4 ms instead of the default's 0.47 s.
fn curve() -> StribeckParams {
    StribeckParams {
        viscous: 0.2463345,
        ..StribeckParams::default()
    }
}

fn law(kind: FrictionLawKind, load_friction: f64) -> PlantFriction {
    PlantFriction::new(
        kind,
        FrictionModel::paper(),
        curve(),
        LugreParams::default(),
        load_friction,
        drive().rotor_inertia,
        "",
    )
    .unwrap()
}

/// The rotor alone (no link torque) under a constant motor torque for `seconds`: its last state,
/// bristle and friction torque.
fn run(
    plant: &PlantFriction,
    torque: f64,
    link_torque: f64,
    seconds: f64,
) -> (RotorState, f64, f64) {
    let mut rotor = RotorState::default();
    let mut bristle = 0.0;
    let mut friction = 0.0;
    for _ in 0..(seconds / DT).round() as usize {
        let (eval, _) =
            plant.rotor_step(&drive(), &mut rotor, &mut bristle, torque, link_torque, DT);
        friction = eval.torque;
    }
    (rotor, bristle, friction)
}

/// The speed at which the increasing part of the Stribeck curve carries `torque` (bisection on
/// the closed form, between the curve's minimum and a speed far above).
fn stribeck_speed(curve: &StribeckParams, torque: f64) -> f64 {
    let (mut lo, mut hi) = (curve.stribeck_velocity * 3.0, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if curve.sliding(mid) < torque {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The rotor step's fixed point is the curve exactly: `(I v + dt(T − g(v)))/(I + dt σ₂) = v` gives
/// `T = g(v) + σ₂ v`. From rest the speed converges with the time constant `I/σ₂` = 4 ms, so after
/// 0.5 s only rounding is left; 1e-9 relative leaves room for it.
#[test]
fn the_stribeck_rotor_settles_on_its_curve() {
    let plant = law(FrictionLawKind::Stribeck, 0.0);
    let curve = plant.stribeck;
    for torque in [0.25, 0.4, 1.0, -0.6] {
        let (rotor, _, friction) = run(&plant, torque, 0.0, 0.5);
        let expected = torque.signum() * stribeck_speed(&curve, torque.abs());
        assert!(
            ((rotor.velocity - expected) / expected).abs() < 1e-9,
            "T = {torque}: v = {} against {expected}",
            rotor.velocity
        );
        assert!(((friction - torque) / torque).abs() < 1e-9);
    }
}

/// Below the static level a rotor at rest does not move at all; just above it, it breaks away.
#[test]
fn the_stribeck_rotor_sticks_below_its_static_level_and_breaks_away_above() {
    let plant = law(FrictionLawKind::Stribeck, 0.0);
    let fs = plant.stribeck.static_friction;
    for torque in [0.999 * fs, -0.999 * fs, 0.5 * fs] {
        let (rotor, _, friction) = run(&plant, torque, 0.0, 0.2);
        assert_eq!(rotor.velocity, 0.0);
        assert_eq!(rotor.angle, 0.0);
        assert_eq!(friction, torque, "stuck: the friction is the torque");
    }
    let (rotor, _, _) = run(&plant, 1.001 * fs, 0.0, 0.2);
    assert!(rotor.velocity > 0.0 && rotor.angle > 0.0);
}

/// LuGre's steady state is its Stribeck curve: at a constant speed the bristle's fixed point
/// `z = (z + dt v)/(1 + dt a)` is `z = v/a = sign(v) g(v)/σ₀`, so `F = g(v) sign(v) + σ₂ v`
/// exactly; after 200 relaxation times (the slowest here is 1/a = g/(σ₀ v) ≈ 0.1 s at v = 0.01
/// rad/s) only rounding is left.
#[test]
fn lugre_at_a_constant_speed_gives_its_stribeck_curve() {
    let plant = law(FrictionLawKind::Lugre, 0.0);
    let lugre = plant.lugre;
    for v in [0.01, 0.05, 0.07, 0.2, 1.0, 5.0, -0.03, -2.0] {
        let (mut z, mut f) = (0.0, 0.0);
        let relax = lugre.curve.dry(v) / (lugre.sigma0 * v.abs());
        for _ in 0..((200.0 * relax / DT) as usize).max(10_000) {
            (z, f) = lugre.at_velocity(z, v, DT);
        }
        let expected = lugre.curve.sliding(v);
        assert!(
            ((f - expected) / expected).abs() < 1e-9,
            "v = {v}: F = {f} against the curve's {expected}"
        );
        assert!((z - v.signum() * lugre.curve.dry(v) / lugre.sigma0).abs() < 1e-12);
    }
    // And a free rotor under a constant torque settles at the curve's speed, as the Stribeck one.
    let (rotor, _, _) = run(&plant, 0.4, 0.0, 1.0);
    let expected = stribeck_speed(&lugre.curve, 0.4);
    assert!(((rotor.velocity - expected) / expected).abs() < 1e-6);
}

/// Near rest LuGre is a spring of stiffness σ₀ in the rotor's displacement. Under a small torque
/// T the rotor comes to rest where `σ₀ z = T`; the bristle lags the displacement only by what it
/// relaxed on the way, `∫ a z dt ≤ (σ₀ z_max/g_min)·x ≤ (T/F_c)·x`, so `T/x` is σ₀ to within
/// `T/F_c` relative: 1% at T = 0.01 F_c.
#[test]
fn lugre_presliding_stiffness_is_sigma0() {
    let plant = law(FrictionLawKind::Lugre, 0.0);
    let lugre = plant.lugre;
    let fc = lugre.curve.coulomb;
    for torque in [0.01 * fc, -0.01 * fc] {
        let (rotor, bristle, friction) = run(&plant, torque, 0.0, 0.5);
        assert!(rotor.velocity.abs() < 1e-9, "at rest: {}", rotor.velocity);
        let stiffness = torque / rotor.angle;
        assert!(
            ((stiffness - lugre.sigma0) / lugre.sigma0).abs() <= 0.01,
            "T/x = {stiffness} against σ₀ = {}",
            lugre.sigma0
        );
        assert!(((lugre.sigma0 * bristle - torque) / torque).abs() < 1e-6);
        assert!(((friction - torque) / torque).abs() < 1e-6);
    }
    assert_eq!(lugre.sigma0, lugre.curve.static_friction / 1e-3);
    assert_eq!(
        lugre.sigma1,
        2.0 * (lugre.sigma0 * drive().rotor_inertia).sqrt()
    );
}

/// The load term μ|τ_s|/n raises the breakaway torque and the sliding level by the same amount.
/// With τ_s = 2000 N·m through n = 100 and μ = 0.05 that is 1 N·m, five times the dry friction.
#[test]
fn the_load_term_adds_mu_times_the_transmitted_torque() {
    let link_torque = 2000.0;
    let extra = 0.05 * link_torque / 100.0;
    for kind in [FrictionLawKind::Stribeck, FrictionLawKind::Lugre] {
        let plant = law(kind, 0.05);
        let fs = plant.stribeck.static_friction;
        // The motor carries the load (τ_s/n) plus a surplus; only the surplus drives the rotor.
        let carried = link_torque / 100.0;
        let (stuck, _, _) = run(&plant, carried + 0.98 * (fs + extra), link_torque, 0.2);
        // LuGre drifts below breakaway (its known creep: the bristle relaxes at a speed that is not
        // zero), here at ~1e-8 rad/s, 10⁻⁷ of the Stribeck speed; the Stribeck law stops dead.
        let creep = if kind == FrictionLawKind::Lugre {
            1e-6
        } else {
            0.0
        };
        assert!(
            stuck.velocity.abs() <= creep,
            "{kind:?}: {}",
            stuck.velocity
        );
        let surplus = 0.6;
        let (sliding, _, friction) = run(&plant, carried + surplus + extra, link_torque, 1.0);
        let expected = stribeck_speed(&plant.stribeck, surplus);
        assert!(
            ((sliding.velocity - expected) / expected).abs() < 1e-6,
            "{kind:?}: v = {} against {expected}",
            sliding.velocity
        );
        assert!(((friction - surplus - extra) / (surplus + extra)).abs() < 1e-6);
    }
    // On Gomes-Rosa too: the steady speed is the one the paper's law gives the surplus alone.
    let plant = law(FrictionLawKind::GomesRosa, 0.05);
    let (sliding, _, _) = run(&plant, link_torque / 100.0 + 0.35 + extra, link_torque, 1.0);
    let (free, _, _) = run(&law(FrictionLawKind::GomesRosa, 0.0), 0.35, 0.0, 1.0);
    assert!(((sliding.velocity - free.velocity) / free.velocity).abs() < 1e-6);
}

/// The paper's plant (Gomes-Rosa, no load term) is `ElasticDrive::rotor_step`, bit for bit.
#[test]
fn the_paper_plant_is_the_elastic_drives_own_step() {
    let plant = PlantFriction::gomes_rosa(FrictionModel::paper());
    assert!(plant.is_paper());
    let (mut a, mut b) = (RotorState::default(), RotorState::default());
    let mut bristle = 0.0;
    for k in 0..5000 {
        let torque = 0.3 * (k as f64 * 1e-3).sin();
        let link = 5.0 * (k as f64 * 7e-4).cos();
        let (ea, ra) = drive().rotor_step(&plant.gomes_rosa, &mut a, torque, link, DT);
        let (eb, rb) = plant.rotor_step(&drive(), &mut b, &mut bristle, torque, link, DT);
        assert_eq!((ea, ra), (eb, rb));
        assert_eq!(a, b);
    }
}

/// Non-physical parameters are refused naming the key.
#[test]
fn bad_law_parameters_are_refused_naming_the_key() {
    let bad = |stribeck: StribeckParams, lugre: LugreParams, mu: f64| {
        PlantFriction::new(
            FrictionLawKind::Lugre,
            FrictionModel::paper(),
            stribeck,
            lugre,
            mu,
            1e-3,
            "joints.elbow.",
        )
        .unwrap_err()
        .field
    };
    let low_static = StribeckParams {
        static_friction: 0.1,
        ..curve()
    };
    assert_eq!(
        bad(low_static, LugreParams::default(), 0.0),
        "joints.elbow.stribeck.static_friction"
    );
    let no_bristle = LugreParams {
        sigma0: Some(0.0),
        sigma1: None,
    };
    assert_eq!(
        bad(StribeckParams::default(), no_bristle, 0.0),
        "joints.elbow.lugre.sigma0"
    );
    assert_eq!(
        bad(StribeckParams::default(), LugreParams::default(), -0.1),
        "joints.elbow.load_friction"
    );
    let nan_speed = StribeckParams {
        stribeck_velocity: f64::NAN,
        ..StribeckParams::default()
    };
    assert_eq!(
        bad(nan_speed, LugreParams::default(), 0.0),
        "joints.elbow.stribeck.stribeck_velocity"
    );
}

/// The Stribeck defaults are the paper's drive's: the mean of the fit's two dry coefficients, and the
/// mean of the two high-speed slopes the Gomes-Rosa law tends to (to the 5 digits written).
#[test]
fn the_stribeck_defaults_come_from_the_papers_drive() {
    let d = StribeckParams::default();
    let gr = FrictionModel::paper();
    let p = gr.params();
    assert!((d.coulomb - 0.5 * (p.dry_pos - p.dry_neg)).abs() < 1e-12);
    assert!((d.static_friction - 1.2 * d.coulomb).abs() < 1e-7);
    assert_eq!(d.stribeck_velocity, p.velocity_limit);
    let slope = 0.5
        * (gr
            .continuation(armsim_actuator::Sense::Pos)
            .high_speed_slope
            + gr.continuation(armsim_actuator::Sense::Neg)
                .high_speed_slope);
    assert!(((d.viscous - slope) / slope).abs() < 5e-5, "{slope}");
}

/// The rigid plant (Eq. 2) of the paper's drive on the law `kind` with [`curve`]: the plant the
/// networks' patterns are simulated on.
fn rigid(kind: FrictionLawKind) -> armsim_actuator::RigidJoint {
    let law = armsim_actuator::FrictionLaw::new(kind, curve(), LugreParams::default());
    armsim_actuator::RigidJoint::with_law(armsim_actuator::DriveParams::paper(), &law).unwrap()
}

/// The rigid plant under a constant motor torque for `seconds` at 1 ms, the patterns' period.
fn run_rigid(
    plant: &armsim_actuator::RigidJoint,
    torque: f64,
    seconds: f64,
) -> armsim_actuator::JointState {
    use armsim_actuator::JointPlant;
    let mut state = plant.rest(0.0);
    for _ in 0..(seconds * 1e3).round() as usize {
        plant.step(&mut state, torque, 0.0, 1e-3);
    }
    state
}

/// The rigid plant on the Stribeck law: under a torque above `F_s` the rotor of the equivalent
/// inertia `I_r + I_s/n²` (6e-3 kg·m²) settles where the curve carries the torque, with the time
/// constant `I/σ₂` = 24 ms, so after 2 s (83 of them) only rounding is left; below `F_s` it does
/// not move, and the friction is the torque. The link follows at `1/n`.
#[test]
fn the_rigid_plant_on_the_stribeck_law_settles_on_its_curve_and_sticks_below_it() {
    let plant = rigid(FrictionLawKind::Stribeck);
    let curve = plant.law().unwrap().stribeck;
    for torque in [0.25, 0.6, -0.4] {
        let state = run_rigid(&plant, torque, 2.0);
        let expected = torque.signum() * stribeck_speed(&curve, torque.abs());
        assert!(
            ((state.rotor_velocity - expected) / expected).abs() < 1e-9,
            "T = {torque}: v = {} against {expected}",
            state.rotor_velocity
        );
        assert!(((state.friction.torque - torque) / torque).abs() < 1e-9);
        assert_eq!(state.link_velocity, state.rotor_velocity / 100.0);
        assert_eq!(state.bristle, 0.0);
    }
    let state = run_rigid(&plant, 0.99 * curve.static_friction, 0.5);
    assert_eq!((state.rotor_velocity, state.rotor_angle), (0.0, 0.0));
    assert_eq!(state.friction.torque, 0.99 * curve.static_friction);
    assert_eq!(
        state.friction.branch,
        armsim_actuator::FrictionBranch::Stick
    );
}

/// The rigid plant on the LuGre law carries its bristle in the joint state: under a small torque
/// it comes to rest on the presliding spring, `σ₀ z = T`, with the rotor displaced by about `z`
/// (within `T/F_c` = 1%, as for the rotor alone above).
#[test]
fn the_rigid_plant_on_the_lugre_law_keeps_its_bristle_in_the_state() {
    let plant = rigid(FrictionLawKind::Lugre);
    let lugre = plant.law().unwrap().lugre;
    let torque = 0.01 * lugre.curve.coulomb;
    let state = run_rigid(&plant, torque, 2.0);
    assert!(
        state.rotor_velocity.abs() < 1e-9,
        "{}",
        state.rotor_velocity
    );
    assert!(((lugre.sigma0 * state.bristle - torque) / torque).abs() < 1e-6);
    let stiffness = torque / state.rotor_angle;
    assert!(((stiffness - lugre.sigma0) / lugre.sigma0).abs() <= 0.01);
    // σ₁'s default is the one of the rotor's own inertia, as on the arm's plant.
    assert_eq!(
        lugre.sigma1,
        2.0 * (lugre.sigma0 * armsim_actuator::DriveParams::paper().rotor_inertia).sqrt()
    );
}

/// On the Gomes-Rosa law `with_law` is the paper's rigid plant bit for bit, and a Gomes-Rosa law
/// drops the other laws' constants (so that every one compares equal to the default, which the
/// weights files leave out).
#[test]
fn the_rigid_plant_on_gomes_rosa_is_the_papers_bit_for_bit() {
    use armsim_actuator::{FrictionLaw, JointPlant, RigidJoint};
    let law = FrictionLaw::new(FrictionLawKind::GomesRosa, curve(), LugreParams::default());
    assert_eq!(law, FrictionLaw::default());
    assert!(law.is_gomes_rosa());
    let drive = armsim_actuator::DriveParams::paper();
    let (a, b) = (
        RigidJoint::with_law(drive, &law).unwrap(),
        RigidJoint::new(drive).unwrap(),
    );
    assert!(a.law().is_none());
    let (mut sa, mut sb) = (a.rest(0.0), b.rest(0.0));
    for k in 0..3000 {
        let torque = 0.5 * (k as f64 * 7e-3).sin();
        a.step(&mut sa, torque, 0.0, 1e-3);
        b.step(&mut sb, torque, 0.0, 1e-3);
        assert_eq!(sa, sb, "step {k}");
    }
}
