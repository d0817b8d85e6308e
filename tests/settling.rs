//! When a hold settles under Eq. 12 (docs/model.md, "When a hold settles"), on the paper's single
//! rigid joint with its trained 2-4-1 network.
//!
//! At rest the friction is the stick reaction and the network's estimate follows the torque that
//! loads the drive with slope `d = ∂NN/∂T`, so Eq. 12 is `T(k+1) = T_c + g·d·T(k)`: a contraction
//! for `g·d < 1`, a walk out to breakaway for `g·d > 1`. While the rotor slides near the reference,
//! a compensation above the friction in the direction of motion feeds the motion. The hold settles
//! when neither happens: for a gain below the derived boundary `g* = min(1/d, min_v f(v)/NN(0, v))`,
//! and hunts above it; the settling law (the rest bound and the hold rule) settles above it too.

use armsim_actuator::{FrictionModel, JointPlant, RigidJoint};
use armsim_control::{
    train_network, Compensator, FrictionNet, NetworkInput, OperatingRange, ReferencePhase,
    RestBound, TorqueBounds,
};
use std::sync::atomic::AtomicBool;

use armsim_arm::engine::{FeatherstoneEngine, LinkEngine};
use armsim_arm::experiment::{run_experiment, EngineFactory, ModeRuns};
use armsim_arm::run::HoldEnd;
use armsim_arm::setup::{prepare, train_networks, ArmModel};
use armsim_arm::spec::{ExperimentSpec, DEFAULT_SPEC};
use armsim_control::CompensationMode;
use armsim_paper::PaperScenario;

struct Hold {
    reversals: u32,
    stuck_at_end: bool,
    e_ss_deg: f64,
}

fn network(sc: &PaperScenario) -> FrictionNet {
    let (w, _) = train_network(
        &sc.drive,
        &sc.pd(),
        &sc.training,
        &sc.patterns,
        &OperatingRange::paper(),
        1,
        |_| true,
    )
    .expect("the paper's network trains");
    w.network
}

/// The 0 -> 2° move and its 6 s hold at gain `g`; `settling` applies the rest bound and the hold rule.
fn hold(sc: &PaperScenario, net: &FrictionNet, g: f64, settling: Option<(f64, f64)>) -> Hold {
    let plant = RigidJoint::new(sc.drive).unwrap();
    let friction = FrictionModel::new(sc.drive.friction).unwrap();
    let stick = friction.stick_velocity();
    let traj = sc.trajectory(armsim_actuator::Sense::Pos);
    let pd = sc.pd();
    let bounds = TorqueBounds {
        torque_limit: sc.drive.torque_limit,
        friction_envelope: f64::INFINITY,
        rest: settling.map(|(loop_gain, floor)| RestBound {
            loop_gain,
            speed: 2.0 * friction.velocity_limit(),
            floor,
        }),
    };
    let dt = sc.control_period;
    let steps = (traj.total_time() / dt).round() as usize;
    let motion_end = traj.rest + traj.duration;
    let late = motion_end + 0.5 * traj.hold;
    let window = traj.total_time() - 0.2;
    let mut st = plant.rest(0.0);
    let mut comp = Compensator::default();
    let (mut reversals, mut last, mut stuck, mut sum, mut n) = (0, 0i8, true, 0.0, 0usize);
    for k in 0..steps {
        let t = k as f64 * dt;
        let r = traj.sample(t);
        let e = r.position - st.link_angle;
        let control = pd.torque(e, r.velocity - st.link_velocity);
        let phase = if settling.is_some() && t >= motion_end {
            ReferencePhase::Holding
        } else {
            ReferencePhase::Moving
        };
        let applied = comp.motor_torque;
        let next = comp.next_motor_torque(
            Some(net as &dyn armsim_control::FrictionEstimator),
            g,
            control,
            st.rotor_velocity,
            0.0,
            NetworkInput::Resulting,
            &bounds,
            phase,
        );
        plant.step(&mut st, applied, 0.0, dt);
        comp.motor_torque = next;
        let v = st.rotor_velocity;
        if t >= late && v.abs() > stick {
            let s = if v > 0.0 { 1 } else { -1 };
            if last != 0 && s != last {
                reversals += 1;
            }
            last = s;
        }
        if t >= window {
            stuck &= v.abs() <= stick;
            sum += traj.end - st.link_angle;
            n += 1;
        }
    }
    Hold {
        reversals,
        stuck_at_end: stuck,
        e_ss_deg: (sum / n as f64).to_degrees(),
    }
}

/// The boundary on the paper's single joint (docs/model.md, "When a hold settles"). With the
/// network's at-rest slope `d` and its largest ratio to the friction over the sliding speeds
/// `c = max_v NN(0, v)/f(v)` (v from θ̇_lim to θ̇_lim + 2 rad/s), a hold under the paper's law settles
/// when the far-side stop of an over-compensated slide, `κ (g·c − 1)·T_at(θ̇_lim)/Kp` with κ between
/// 1 (a stop at the offset) and 2 (an undamped swing past it), lies inside the stick band at rest,
/// `(1 − g·d)·f_s*/Kp`; that is, below
/// `g_c(κ) = (f_s* + κ T_lim)/(κ c T_lim + d f_s*)`. Below `g_c(2)` the hold settles, above
/// `g_c(1)` it does not, and above `1/d` the rest loop itself walks out. The settling law settles
/// above the boundary too, at least ten times closer to the reference than PD alone stops.
#[test]
fn the_derived_boundary_separates_settling_from_hunting() {
    let sc = PaperScenario::default();
    let net = network(&sc);
    let friction = FrictionModel::new(sc.drive.friction).unwrap();
    let d = net.torque_derivative(0.0, 0.0);
    let c = (0..=40)
        .map(|i| friction.velocity_limit() + i as f64 * 0.05)
        .map(|v| net.predict(0.0, v) / friction.sliding(v))
        .fold(0.0, f64::max);
    let fs = friction.stiction_torque();
    let t_lim = friction.sliding(friction.velocity_limit());
    let g_c = |kappa: f64| (fs + kappa * t_lim) / (kappa * c * t_lim + d * fs);
    let (low, high) = (g_c(2.0), g_c(1.0));
    assert!(
        d > 0.0 && d < 1.0 && low < high && high < 1.0 / d,
        "d {d}, c {c}, [{low}, {high}]"
    );
    let pd_alone = (fs / sc.kp).to_degrees();

    let settles = hold(&sc, &net, 0.95 * low, None);
    assert!(
        settles.stuck_at_end && settles.e_ss_deg.abs() < 0.5 * pd_alone,
        "g = {} below the boundary [{low:.3}, {high:.3}]: stuck {}, e_ss {}°",
        0.95 * low,
        settles.stuck_at_end,
        settles.e_ss_deg
    );
    for g in [1.05 * high, 1.1 / d] {
        let paper = hold(&sc, &net, g, None);
        assert!(
            !paper.stuck_at_end,
            "g = {g} above the boundary [{low:.3}, {high:.3}] (1/d = {:.3}) settled at {}° \
             ({} reversals)",
            1.0 / d,
            paper.e_ss_deg,
            paper.reversals
        );
        let settling = hold(&sc, &net, g, Some((0.98, 0.0)));
        assert!(
            settling.stuck_at_end && settling.e_ss_deg.abs() < 0.1 * pd_alone,
            "g = {g} with the settling law: stuck {}, e_ss {}° (PD alone {pd_alone}°)",
            settling.stuck_at_end,
            settling.e_ss_deg
        );
    }
}

/// The hold floor (docs/model.md, "When a hold settles"): at a hold, with the rotor at rest, the
/// compensation toward the reference is at least `ρ·|T_in|`, so Eq. 12 at rest is
/// `T(k+1) ≥ (T_c − load) + ρ·T(k)` and the resulting torque reaches breakaway unless
/// `|T_c − load| < (1 − ρ)·f_s*`: the joint stops within `(1 − ρ)·f_s*/Kp` of its reference,
/// whatever the network's ratio to the torque near breakaway. At a gain of 0.9 on the paper's joint
/// (its network's at-rest slope d = 0.70) the settling law without a floor sticks 1.6 times the
/// floor's band away (0.149° against 0.094°); with ρ = 0.95 the joint creeps on until it sticks at
/// the band's edge, inside it (5% for the PD's derivative term, which is zero only at rest).
#[test]
fn the_hold_floor_bounds_the_stick_band() {
    let sc = PaperScenario::default();
    let net = network(&sc);
    let friction = FrictionModel::new(sc.drive.friction).unwrap();
    let (a, rho) = (0.98, 0.95);
    let band_deg = ((1.0 - rho) * friction.stiction_torque() / sc.kp).to_degrees();
    let without = hold(&sc, &net, 0.9, Some((a, 0.0)));
    assert!(
        without.stuck_at_end && without.e_ss_deg.abs() > 1.5 * band_deg,
        "no floor: stuck {}, e_ss {}° (the floor's band {band_deg}°)",
        without.stuck_at_end,
        without.e_ss_deg
    );
    let with = hold(&sc, &net, 0.9, Some((a, rho)));
    assert!(
        with.stuck_at_end && with.e_ss_deg.abs() <= 1.05 * band_deg,
        "floor {rho}: stuck {}, e_ss {}° (band {band_deg}°)",
        with.stuck_at_end,
        with.e_ss_deg
    );
}

fn arm(spec: &ExperimentSpec) -> ArmModel {
    let mut arm = prepare(spec, "test").unwrap();
    let cache = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("armsim-net-cache");
    train_networks(&mut arm, Some(&cache)).unwrap();
    arm
}

fn featherstone(arm: &ArmModel) -> Box<dyn LinkEngine> {
    Box::new(FeatherstoneEngine::new(arm.multibody.clone(), &arm.home))
}

fn rapier(arm: &ArmModel) -> Box<dyn LinkEngine> {
    Box::new(armsim_arm::setup::rapier_engine(arm).unwrap())
}

/// Every hold of `runs` at its last `last` repetitions ended settled (none hunting, none at the
/// ceiling; a fixed-length hold with every joint's window settled); returns the holds seen.
fn assert_settled(runs: &[ModeRuns], last: usize, what: &str) -> usize {
    let mut seen = 0;
    for mode in runs {
        let reps = &mode.repetitions;
        for (k, rep) in reps
            .iter()
            .enumerate()
            .skip(reps.len().saturating_sub(last))
        {
            for (s, end) in rep.hold_end.iter().enumerate() {
                let windows_settled = rep.holds[s].iter().flatten().all(|w| w.settled);
                assert!(
                    *end == HoldEnd::Settled || (*end == HoldEnd::Fixed && windows_settled),
                    "{what}: {} repetition {} hold {s} ended {end:?}, windows {:?}",
                    mode.mode.name(),
                    k + 1,
                    rep.holds[s]
                        .iter()
                        .flatten()
                        .map(|w| (w.settled, w.steady_state_error.to_degrees()))
                        .collect::<Vec<_>>()
                );
                seen += 1;
            }
        }
    }
    seen
}

fn nn_fuzzy(runs: &[ModeRuns]) -> &ModeRuns {
    runs.iter()
        .find(|r| r.mode == CompensationMode::NnFuzzy)
        .expect("an nn_fuzzy run")
}

/// nn_fuzzy's e_ss at the last repetition is inside the dead band on every joint that moved, in both
/// senses, every window settled.
fn assert_within_band(arm: &ArmModel, runs: &[ModeRuns], what: &str) {
    let band = arm.spec.fuzzy_dead_band_deg;
    let fuzzy = nn_fuzzy(runs);
    let rep = fuzzy.repetitions.last().unwrap();
    for (j, joint) in arm.joints.iter().enumerate() {
        for s in 0..2 {
            if let Some(e) = rep.steady_state_error[j][s] {
                assert!(
                    e.to_degrees().abs() <= band && rep.settled[j][s] == Some(true),
                    "{what}: {} sense {s}: e_ss {}° (band {band}°), settled {:?}",
                    joint.name,
                    e.to_degrees(),
                    rep.settled[j][s]
                );
            }
        }
    }
}

/// The default cycle (real speed, +20% friction on the shoulder and the elbow, its ten repetitions
/// of nn and nn_fuzzy) on both engines: every hold of the last three repetitions settles, nn_fuzzy ends
/// inside the dead band on every joint that moved, and the drifted joints' gains rise by more than
/// the table's smallest step (5%), which the nominal joints' do not need.
#[test]
fn the_default_cycle_settles_on_both_engines() {
    let mut spec = ExperimentSpec::parse(DEFAULT_SPEC, "default").unwrap();
    spec.modes = vec![CompensationMode::Nn, CompensationMode::NnFuzzy];
    spec.outputs.video = false;
    let arm = arm(&spec);
    for (name, engine) in [
        ("featherstone", &featherstone as &EngineFactory),
        ("rapier", &rapier as &EngineFactory),
    ] {
        let runs = run_experiment(&arm, engine, &AtomicBool::new(false), &|_, _| {}).unwrap();
        assert_eq!(assert_settled(&runs, 3, name), 2 * 3 * 6);
        assert_within_band(&arm, &runs, name);
        let fuzzy = nn_fuzzy(&runs);
        let gains = fuzzy.gains.last().unwrap();
        for (j, joint) in arm.joints.iter().enumerate() {
            if joint.friction_variation > 1.0 {
                assert!(
                    gains[j].iter().all(|&g| g > 1.05),
                    "{name}: {} (friction ×{}) gains {:?}",
                    joint.name,
                    joint.friction_variation,
                    gains[j]
                );
            }
        }
    }
}

/// Falling friction, sweep-sized: the bundled friction-drift sweep's experiment with every drive at
/// ×0.8 of the friction its network was trained on. The networks over-compensate by 25%; under the
/// hold rule nn and nn_fuzzy still settle at every hold of the last three repetitions (under the
/// paper's law every joint hunted here), nn_fuzzy ends inside the dead band, and at least three of
/// its gains (of the twelve) fall below 0.95, learnt from where the moves overshot.
#[test]
fn falling_friction_settles() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/sweeps/friction_drift.toml"),
    )
    .unwrap();
    let mut spec = ExperimentSpec::parse(&text, "friction_drift").unwrap();
    spec.sweep = None;
    spec.modes = vec![CompensationMode::Nn, CompensationMode::NnFuzzy];
    let names: Vec<String> = prepare(&spec, "test")
        .unwrap()
        .joints
        .iter()
        .map(|j| j.name.clone())
        .collect();
    for name in names {
        spec.friction_variation.insert(name, 0.8);
    }
    let arm = arm(&spec);
    let runs = run_experiment(&arm, &featherstone, &AtomicBool::new(false), &|_, _| {}).unwrap();
    assert_eq!(assert_settled(&runs, 3, "×0.8"), 2 * 3 * 2);
    assert_within_band(&arm, &runs, "×0.8");
    // The over-compensated moves overshoot before the hold pulls them in: the gains learn from it.
    let gains = nn_fuzzy(&runs).gains.last().unwrap();
    let lowered = gains.iter().flatten().filter(|&&g| g < 0.95).count();
    assert!(lowered >= 3, "×0.8: gains {gains:?}");
}
