//! The arm (issue 4): the paper's story on every joint of the default experiment, gravity, bad specs,
//! blow-ups, another robot, and determinism across thread counts.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;

use armsim_arm::engine::{FeatherstoneEngine, LinkEngine};
use armsim_arm::experiment::{run_experiment, summarize, ModeRuns, Summary};
use armsim_arm::setup::{prepare, train_networks, ArmModel};
use armsim_arm::spec::{ExperimentSpec, NetworkInput, SMALL_MOVES_SPEC};

mod common;
use common::pin::{check_pinned, digest};

fn cache() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("armsim-net-cache")
}

fn featherstone(arm: &ArmModel) -> Box<dyn LinkEngine> {
    Box::new(FeatherstoneEngine::new(arm.multibody.clone(), &arm.home))
}

fn ready(spec: &ExperimentSpec) -> ArmModel {
    let mut arm = prepare(spec, "test").unwrap();
    train_networks(&mut arm, Some(&cache())).unwrap();
    arm
}

fn run(arm: &ArmModel) -> (Vec<ModeRuns>, Summary) {
    let runs = run_experiment(arm, &featherstone, &AtomicBool::new(false), &|_, _| {}).unwrap();
    let s = summarize(arm, &runs, 1.0);
    (runs, s)
}

/// The bundled small-move experiment as it is (45 s holds, every window settles), on Featherstone.
fn default_run() -> &'static (ArmModel, Summary) {
    static RUN: OnceLock<(ArmModel, Summary)> = OnceLock::new();
    RUN.get_or_init(|| {
        let mut spec = ExperimentSpec::parse(SMALL_MOVES_SPEC, "small_moves").unwrap();
        spec.engine = armsim_arm::engine::EngineKind::Featherstone;
        let arm = ready(&spec);
        let (_, s) = run(&arm);
        (arm, s)
    })
}

fn last(v: &[Option<f64>]) -> f64 {
    v.last().copied().flatten().expect("a move in that sense")
}

/// The paper's story on every joint of the small moves, with the hold floor off (`rest_floor = 0`):
/// there the network's curve near breakaway leaves the +20% joints a residual that only the fuzzy
/// gain removes. With the floor (the default, checked after the loop) the network alone brings
/// them inside the dead band and their gains have nothing left to learn at the holds.
#[test]
fn the_papers_story_holds_on_every_joint() {
    let mut spec = ExperimentSpec::parse(SMALL_MOVES_SPEC, "small_moves").unwrap();
    spec.engine = armsim_arm::engine::EngineKind::Featherstone;
    spec.rest_floor = Some(0.0);
    let (_, s) = run(&ready(&spec));
    assert!(s.complete);
    for j in &s.joints {
        let none = &j.e_ss_deg["none"];
        let nn = &j.e_ss_deg["nn"];
        let fz = &j.e_ss_deg["nn_fuzzy"];
        for (a, b, sign) in [
            (last(&none.pos), last(&nn.pos), 1.0),
            (last(&none.neg), last(&nn.neg), -1.0),
        ] {
            assert!(
                a * sign > 1.0,
                "{}: no-compensation e_ss {a} is not large",
                j.name
            );
            if j.friction_variation == 1.0 {
                assert!(
                    b.abs() * 10.0 <= a.abs(),
                    "{}: nn {b} not 10x below none {a}",
                    j.name
                );
            }
        }
        if j.friction_variation > 1.0 {
            assert_eq!(fz.pos.len(), 10);
            assert!(
                last(&fz.pos).abs() <= 0.06 && last(&fz.neg).abs() <= 0.06,
                "{}: {:?}",
                j.name,
                fz
            );
            assert!(
                *j.gain.pos.last().unwrap() > 1.0 && *j.gain.neg.last().unwrap() > 1.0,
                "{}: {:?}",
                j.name,
                j.gain
            );
            // Without the fuzzy gain the +20% joint keeps a residual of the move's sign.
            assert!(
                last(&nn.pos) > 0.06 && last(&nn.neg) < -0.06,
                "{}: {:?}",
                j.name,
                nn
            );
        } else {
            for g in j.gain.pos.iter().chain(&j.gain.neg) {
                assert!((g - 1.0).abs() <= 0.02, "{}: gain {g}", j.name);
            }
        }
        for (mode, f) in &j.beyond_fit_fraction {
            assert_eq!(
                *f, 0.0,
                "{} {mode}: small moves stay inside the fit",
                j.name
            );
        }
    }
    let (_, floored) = default_run();
    for j in &floored.joints {
        let (nn, fz) = (&j.e_ss_deg["nn"], &j.e_ss_deg["nn_fuzzy"]);
        for e in [last(&nn.pos), last(&nn.neg), last(&fz.pos), last(&fz.neg)] {
            assert!(
                e.abs() <= 0.05,
                "{} with the hold floor: {nn:?} {fz:?}",
                j.name
            );
        }
        if j.friction_variation > 1.0 {
            // Still short of the reference, in the move's sense: under-compensated, not over.
            assert!(
                last(&nn.pos) > 0.0 && last(&nn.neg) < 0.0,
                "{}: {nn:?}",
                j.name
            );
        }
    }
}

/// The ablation's "gain alone" (`model_fuzzy`) beside nn and nn_fuzzy: adding a mode changes no other
/// mode's numbers (each mode runs from the same start), the gain alone adapts its own gains, and
/// report.md gets its ablation table with a row per joint.
#[test]
fn the_gain_alone_runs_beside_the_network_without_changing_it() {
    let (_, s) = default_run();
    let mut spec = ExperimentSpec::parse(SMALL_MOVES_SPEC, "small_moves").unwrap();
    spec.engine = armsim_arm::engine::EngineKind::Featherstone;
    spec.repetitions = 3;
    spec.modes = vec![
        armsim_control::CompensationMode::Nn,
        armsim_control::CompensationMode::NnFuzzy,
        armsim_control::CompensationMode::ModelFuzzy,
    ];
    let arm = ready(&spec);
    let (_, a) = run(&arm);
    for (j, full) in a.joints.iter().zip(&s.joints) {
        for mode in ["nn", "nn_fuzzy"] {
            assert_eq!(
                j.e_ss_deg[mode].pos[..],
                full.e_ss_deg[mode].pos[..3],
                "{} {mode}",
                j.name
            );
            assert_eq!(j.e_ss_deg[mode].neg[..], full.e_ss_deg[mode].neg[..3]);
        }
        let g = j.model_gain.as_ref().expect("model_fuzzy gains");
        assert_eq!(
            g.pos.len(),
            4,
            "{}: gains before each repetition and after",
            j.name
        );
        // The hold floor holds for any estimate: a joint stuck at a hold is within
        // (1 − ρ)·k·f_s*/Kp = k·e1 of its reference (k its friction factor; docs/model.md §4).
        // (Not k·e1/2: at k > 1 a stuck joint's torque passes the nominal breakaway, where the
        // nominal model already reads sliding friction, below T_in.) 5% for the PD's derivative term.
        let e = &j.e_ss_deg["model_fuzzy"];
        let settled = &j.settled["model_fuzzy"];
        let bound = 1.05 * j.friction_variation * spec.fuzzy_dead_band_deg;
        for (x, ok) in [(&e.pos, &settled.pos), (&e.neg, &settled.neg)] {
            if let (Some(x), Some(true)) = (x[2], ok[2]) {
                assert!(
                    x.abs() <= bound,
                    "{}: model_fuzzy e_ss {x}° > {bound}°",
                    j.name
                );
            }
        }
    }
    let md = armsim_arm::report::report_markdown(&arm, &a);
    let section = md.split("## Ablation").nth(1).expect("an ablation section");
    for j in &a.joints {
        assert!(section.contains(&format!("| {} |", j.name)), "{}", j.name);
    }
}

/// Feeding the network T_m instead of the resulting torque degrades the loaded joints at least 5x.
#[test]
fn gravity_must_reach_the_network_as_resulting_torque() {
    let (arm, s) = default_run();
    let mut spec = arm.spec.clone();
    spec.network_input = NetworkInput::Motor;
    spec.modes = vec![armsim_control::CompensationMode::Nn];
    spec.outputs.video = false;
    spec.repetitions = 1;
    let motor = ready(&spec);
    let (_, m) = run(&motor);
    for name in ["shoulder_lift_joint", "elbow_joint"] {
        let a = s.joints.iter().find(|j| j.name == name).unwrap();
        let b = m.joints.iter().find(|j| j.name == name).unwrap();
        let ea = last(&a.e_ss_deg["nn"].pos)
            .abs()
            .max(last(&a.e_ss_deg["nn"].neg).abs());
        let eb = last(&b.e_ss_deg["nn"].pos)
            .abs()
            .max(last(&b.e_ss_deg["nn"].neg).abs());
        assert!(eb > 5.0 * ea, "{name}: with T_m {eb}, with T_res {ea}");
    }
}

/// The same spec and seed give a bit-identical summary whatever the thread count.
#[test]
fn summary_is_bit_identical_across_thread_counts() {
    let mut spec = small_moves();
    spec.repetitions = 2;
    let arm = ready(&spec);
    let json = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| serde_json::to_string(&run(&arm).1).unwrap())
    };
    assert_eq!(json(1), json(3));
}

/// The small-move experiment with 6 s holds (as the default was before its holds grew to 45 s so that
/// PD alone settles): the same code paths in an eighth of the time; the pins were made with it.
fn small_moves() -> ExperimentSpec {
    let mut spec = ExperimentSpec::parse(SMALL_MOVES_SPEC, "small_moves").unwrap();
    for seg in &mut spec.trajectory.segments {
        seg.hold = 6.0;
    }
    spec
}

fn bad(edit: &dyn Fn(&str) -> String) -> String {
    let text = edit(SMALL_MOVES_SPEC);
    match ExperimentSpec::parse(&text, "bad.toml") {
        Err(e) => e.to_string(),
        Ok(spec) => match prepare(&spec, "bad.toml") {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted a bad spec"),
        },
    }
}

#[test]
fn bad_specs_are_refused_before_the_run_with_a_clear_error() {
    let e = bad(&|s| s.replace("seed = 1", "seed = 1\nbogus = 3"));
    assert!(
        e.contains("bad.toml") && e.contains("bogus") && e.contains("line"),
        "{e}"
    );
    let e = bad(&|s| {
        s.replace(
            "elbow_joint = 1.2\n\n[trajectory]",
            "elbo = 1.2\n\n[trajectory]",
        )
    });
    assert!(e.contains("elbo") && e.contains("no moving joint"), "{e}");
    let e = bad(&|s| s.replacen("wrist_3_joint = 0.069813", "wrist_3_joint = 9.0", 1));
    assert!(
        e.contains("outside the limits") && e.contains("wrist_3_joint"),
        "{e}"
    );
    let e = bad(&|s| s.replacen("duration = 8.0", "duration = 0.02", 1));
    assert!(
        e.contains("URDF velocity limit") && e.contains("segments[0]"),
        "{e}"
    );
    let e = bad(&|s| s.replace("robots/ur5", "robots/nothing"));
    assert!(e.contains("robots/nothing"), "{e}");
}

#[test]
fn a_torque_limit_below_the_gravity_load_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let robot = dir.path().join("ur5");
    std::fs::create_dir_all(&robot).unwrap();
    std::fs::copy("robots/ur5/robot.urdf", robot.join("robot.urdf")).unwrap();
    let act = std::fs::read_to_string("robots/ur5/actuators.toml")
        .unwrap()
        .replace("torque_limit = 2.0", "torque_limit = 0.2");
    std::fs::write(robot.join("actuators.toml"), act).unwrap();
    let mut spec = small_moves();
    spec.robot = robot;
    let e = prepare(&spec, "spec.toml")
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("shoulder_lift_joint")
            && e.contains("gravity load")
            && e.contains("torque_limit"),
        "{e}"
    );
}

/// The Featherstone engine behind a wrapper that offers only the four methods every engine has (so
/// the arm takes g(q) from its own workspace and each step computes its joint transforms), each
/// step handed to `step` with its count from 1.
struct Wrapped<F>(FeatherstoneEngine, usize, F);
type Springs = armsim_arm::engine::DriveSprings;
impl<F> LinkEngine for Wrapped<F>
where
    F: FnMut(&mut FeatherstoneEngine, usize, &Springs, &[f64], &[f64], f64) + Send,
{
    fn q(&self) -> &[f64] {
        self.0.q()
    }
    fn qd(&self) -> &[f64] {
        self.0.qd()
    }
    fn set_state(&mut self, q: &[f64], qd: &[f64]) {
        self.0.set_state(q, qd)
    }
    fn step(&mut self, s: &Springs, tq: &[f64], tqd: &[f64], dt: f64) {
        self.1 += 1;
        (self.2)(&mut self.0, self.1, s, tq, tqd, dt);
    }
}

fn wrapped<F>(arm: &ArmModel, step: F) -> Wrapped<F>
where
    F: FnMut(&mut FeatherstoneEngine, usize, &Springs, &[f64], &[f64], f64) + Send,
{
    Wrapped(
        FeatherstoneEngine::new(arm.multibody.clone(), &arm.home),
        0,
        step,
    )
}

/// Moves the engine's joint `joint` to `f(q)`, its velocities kept.
fn displace(e: &mut FeatherstoneEngine, joint: usize, f: impl Fn(f64) -> f64) {
    let mut q = e.q().to_vec();
    q[joint] = f(q[joint]);
    let qd = e.qd().to_vec();
    e.set_state(&q, &qd);
}

#[test]
fn a_blow_up_names_the_time_the_joint_and_the_quantity() {
    let (arm, _) = default_run();
    // An engine that goes bad: the run stops with the time, the joint and the quantity.
    let mut e = wrapped(arm, |e, k, s, tq, tqd, dt| {
        if k == 1500 {
            displace(e, 2, |_| f64::NAN);
        } else {
            e.step(s, tq, tqd, dt);
        }
    });
    let err = armsim_arm::run::run_repetition(
        arm,
        &mut e,
        armsim_control::CompensationMode::Nn,
        &[[1.0; 2]; 6],
        0,
    )
    .unwrap_err();
    assert_eq!(err.joint, "elbow_joint");
    assert!((err.time - 1.5).abs() < 1e-9, "{}", err.time);
    assert!(err.to_string().contains("link angle"), "{err}");
}

/// A finite but absurd state stops the run too: a drive wound more than a turn
/// ([`armsim_arm::step::RUNAWAY_TORSION`], 2π) between rotor and link, with the time and the joint.
#[test]
fn a_drive_wound_past_a_turn_stops_the_run() {
    let (arm, _) = default_run();
    // The link slips by 7 rad at one step, finite but beyond any drive's wind-up.
    let mut e = wrapped(arm, |e, k, s, tq, tqd, dt| {
        e.step(s, tq, tqd, dt);
        if k == 800 {
            displace(e, 1, |q| q + 7.0);
        }
    });
    let err = armsim_arm::run::run_repetition(
        arm,
        &mut e,
        armsim_control::CompensationMode::None,
        &[[1.0; 2]; 6],
        0,
    )
    .unwrap_err();
    assert_eq!(err.joint, "shoulder_lift_joint");
    assert_eq!(err.quantity, "drive torsion θ_r/n − q");
    // The 800th physics step of 1 ms ends at 0.8 s.
    assert!((err.time - 0.8).abs() < 1e-9, "{}", err.time);
    assert!(
        err.value.abs() > armsim_arm::step::RUNAWAY_TORSION && err.value.is_finite(),
        "{err}"
    );
}

/// Any URDF with an actuators.toml works without code changes: the PUMA 560.
#[test]
fn the_second_robot_runs_a_short_experiment() {
    let spec_text = r#"
robot = "robots/puma560"
engine = "featherstone"
repetitions = 2
modes = ["none", "nn_fuzzy"]
[friction_variation]
joint2 = 1.2
[trajectory]
home = { joint2 = 0.5, joint3 = -1.0 }
[[trajectory.segments]]
duration = 8.0
hold = 4.0
targets = { joint1 = 0.0698, joint2 = 0.5698, joint3 = -0.9302 }
[[trajectory.segments]]
duration = 8.0
hold = 4.0
targets = { joint1 = 0.0, joint2 = 0.5, joint3 = -1.0 }
"#;
    let spec = ExperimentSpec::parse(spec_text, "puma.toml").unwrap();
    let arm = ready(&spec);
    let (_, s) = run(&arm);
    assert_eq!(s.robot, "puma560");
    let j2 = &s.joints[1];
    assert!(last(&j2.e_ss_deg["none"].pos) > 1.0);
    assert!(last(&j2.e_ss_deg["nn_fuzzy"].pos).abs() < last(&j2.e_ss_deg["none"].pos) / 5.0);
    // Either the fuzzy gain of the varied joint rose, or the network alone already brought e_ss
    // into the fuzzy dead band (0.05°), where the gain is rightly kept.
    let fuzzy = last(&j2.e_ss_deg["nn_fuzzy"].pos).abs();
    assert!(
        j2.gain.pos[1] > 1.0 || fuzzy < 0.05,
        "gain {:?}, e_ss {fuzzy}",
        j2.gain.pos
    );
}

/// The two engines agree on the small-move experiment. Both integrate the same semi-implicit Euler
/// with implicit drive springs in one step per dt (rapier's sub-stepping is off); rapier still adds
/// its implicit gyroscopic term dt·∂(ω × Iω)/∂ω to the augmented mass, so trajectories differ by
/// O(dt·ω): halving dt must about halve the difference (ratio > 1.6). Measured at 1 ms: 1.7e-8° on
/// the trajectories, 2.8e-9° on e_ss (before sub-stepping was turned off: 0.08° and 0.005°); the
/// bounds are 1e-6°.
#[test]
fn rapier_and_featherstone_agree_on_the_default_experiment() {
    let compare = |dt: f64| {
        let mut spec = small_moves();
        spec.physics_dt = dt;
        let arm = ready(&spec);
        let n = arm.joints.len();
        let mode = armsim_control::CompensationMode::Nn;
        let mut f = FeatherstoneEngine::new(arm.multibody.clone(), &arm.home);
        let a = armsim_arm::run::run_repetition(&arm, &mut f, mode, &vec![[1.0; 2]; n], 1).unwrap();
        let mut r = armsim_arm::engine::RapierEngine::new(
            &arm.model,
            spec.gravity,
            &arm.springs,
            &arm.home,
            false,
        )
        .unwrap();
        let b = armsim_arm::run::run_repetition(&arm, &mut r, mode, &vec![[1.0; 2]; n], 1).unwrap();
        let mut dq = 0.0f64;
        for ((_, x), (_, y)) in a.samples.iter().zip(&b.samples) {
            for j in 0..n {
                dq = dq.max((x[j].q - y[j].q).abs().to_degrees());
            }
        }
        let mut de = 0.0f64;
        for j in 0..n {
            for s in 0..2 {
                de = de.max(
                    (a.steady_state_error[j][s].unwrap() - b.steady_state_error[j][s].unwrap())
                        .abs()
                        .to_degrees(),
                );
            }
        }
        (dq, de)
    };
    let (dq1, de1) = compare(1e-3);
    let (dq2, _) = compare(5e-4);
    assert!(dq1 < 1e-6, "trajectories differ by {dq1} deg");
    assert!(dq1 / dq2 > 1.6, "difference not O(dt): {dq1} vs {dq2}");
    assert!(de1 < 1e-6, "e_ss differ by {de1} deg");
}

/// Every bundled spec parses and passes validation.
#[test]
fn bundled_specs_are_valid() {
    for entry in std::fs::read_dir("assets/experiments").unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let spec = ExperimentSpec::parse(&text, &path.display().to_string()).unwrap();
        prepare(&spec, &path.display().to_string()).unwrap();
    }
    // The default asks for a video; its settings are checked before any run.
    let video = |extra: &str| {
        let extra = extra.to_string();
        bad(&move |s: &str| s.replace("video = true", &format!("video = true\n{extra}")))
    };
    let e = video("video_size = [641, 480]");
    assert!(
        e.contains("outputs.video_size") && e.contains("even"),
        "{e}"
    );
    let e = video("video_fps = 0");
    assert!(e.contains("outputs.video_fps"), "{e}");
    let e = video("csv = false");
    assert!(e.contains("outputs.csv"), "{e}");
    let e = bad(&|s| {
        s.replace(
            "modes = [\"none\", \"nn\", \"nn_fuzzy\"]",
            "modes = [\"none\", \"nn\"]",
        )
    });
    assert!(e.contains("outputs.video_mode"), "{e}");
}

/// The self-collision switch: along the default trajectory no collision shapes touch, so one
/// repetition with colliders gives the e_ss of one without, up to the round-off of rapier recomputing
/// the bodies' mass properties with (massless) colliders attached (1e-16 relative; 1e-12 rad allowed);
/// the reference engine refuses the switch.
#[test]
fn self_collision_changes_nothing_where_nothing_touches() {
    let mut spec = small_moves();
    let arm = ready(&spec);
    let n = arm.joints.len();
    let mode = armsim_control::CompensationMode::Nn;
    let run_with = |collide: bool| {
        let mut e = armsim_arm::engine::RapierEngine::new(
            &arm.model,
            arm.spec.gravity,
            &arm.springs,
            &arm.home,
            collide,
        )
        .unwrap();
        armsim_arm::run::run_repetition(&arm, &mut e, mode, &vec![[1.0; 2]; n], 0)
            .unwrap()
            .steady_state_error
    };
    for (a, b) in run_with(true).iter().zip(run_with(false)) {
        for s in 0..2 {
            assert!(
                (a[s].unwrap() - b[s].unwrap()).abs() < 1e-12,
                "{a:?} vs {b:?}"
            );
        }
    }
    spec.self_collision = true;
    spec.engine = armsim_arm::engine::EngineKind::Featherstone;
    let e = prepare(&spec, "s.toml").err().expect("refused").to_string();
    assert!(e.contains("self_collision") && e.contains("rapier"), "{e}");
}

/// The default experiment's numbers are pinned (tests/common/pin.rs says how to refresh them): every
/// value of summary.json (wall time aside) on the Featherstone engine, all modes and repetitions.
#[test]
fn pinned_default_summary_featherstone() {
    let (_, s) = default_run();
    let mut v = serde_json::to_value(s).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("wall_time_s");
    o.remove("loop_wall_time_s");
    o.remove("real_time_factor");
    check_pinned("default_summary_featherstone", &v, &[]);
}

/// One repetition of every mode of the default experiment on rapier, pinned: e_ss, RMS, max |e|,
/// the fit counter and a digest of every recorded sample (every field, every 10 ms).
#[test]
fn pinned_default_repetitions_rapier() {
    let spec = small_moves();
    let arm = ready(&spec);
    let n = arm.joints.len();
    let mut out = serde_json::Map::new();
    for (mode, gains) in [
        (armsim_control::CompensationMode::None, [1.0, 1.0]),
        (armsim_control::CompensationMode::Nn, [1.0, 1.0]),
        (armsim_control::CompensationMode::NnFuzzy, [1.1, 0.95]),
    ] {
        let mut engine = armsim_arm::setup::rapier_engine(&arm).unwrap();
        let rep =
            armsim_arm::run::run_repetition(&arm, &mut engine, mode, &vec![gains; n], 10).unwrap();
        let samples = digest(rep.samples.iter().flat_map(|(t, row)| {
            std::iter::once(*t).chain(
                row.iter()
                    .flat_map(|x| x.values().into_iter().chain([x.gain, f64::from(x.branch)])),
            )
        }));
        out.insert(
            mode.name().into(),
            serde_json::json!({
                "steady_state_error": rep.steady_state_error,
                "rms_error": rep.rms_error,
                "max_abs_error": rep.max_abs_error,
                "envelope_violations": rep.beyond_fit_steps,
                "physics_steps": rep.physics_steps,
                "samples": rep.samples.len(),
                "samples_digest": samples,
            }),
        );
    }
    check_pinned(
        "default_repetitions_rapier",
        &serde_json::Value::Object(out),
        &[],
    );
}

/// A UR5 whose shoulder_lift drive breaks the sizing rule: its torque limit carries the gravity load
/// with only 0.05 N·m to spare, below the 0.44 N·m × friction_scale envelope, and its friction is
/// +20%. Refused before any work, naming the joint, the sense and the missing torque; with
/// `allow_undersized` it runs with a warning, and the fuzzy gain cannot run away: it stays within its
/// bounds, saturated windows leave it unchanged, and its |e_ss| does not grow.
#[test]
fn an_undersized_drive_is_refused_and_when_allowed_its_gain_cannot_run_away() {
    let mut spec = small_moves();
    let nominal = prepare(&spec, "default").unwrap();
    let j = nominal.model.joint_index("shoulder_lift_joint").unwrap();
    let load = nominal.worst_gravity_load[j];
    let dir = tempfile::tempdir().unwrap();
    let robot = dir.path().join("ur5");
    std::fs::create_dir_all(&robot).unwrap();
    std::fs::copy("robots/ur5/robot.urdf", robot.join("robot.urdf")).unwrap();
    let limit = load.abs() + 0.05;
    let act = std::fs::read_to_string("robots/ur5/actuators.toml")
        .unwrap()
        .replace("torque_limit = 2.0", &format!("torque_limit = {limit:.4}"));
    std::fs::write(robot.join("actuators.toml"), act).unwrap();
    spec.robot = robot;
    spec.outputs.video = false;
    let e = prepare(&spec, "spec.toml")
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("shoulder_lift_joint") && e.contains("sense") && e.contains("missing"),
        "{e}"
    );
    spec.allow_undersized = true;
    spec.modes = vec![armsim_control::CompensationMode::NnFuzzy];
    spec.repetitions = 6;
    let arm = ready(&spec);
    assert!(arm
        .warnings
        .iter()
        .any(|w| w.contains("shoulder_lift_joint")));
    let (runs, s) = run(&arm);
    let js = &s.joints[j];
    let lo = armsim_control::GAIN_BOUNDS[0];
    let hi = armsim_control::GAIN_BOUNDS[1];
    for g in js.gain.pos.iter().chain(&js.gain.neg) {
        assert!((lo..=hi).contains(g), "gain {g} outside its bounds");
    }
    let r = &runs[0];
    for (k, rep) in r.repetitions.iter().enumerate() {
        for s in 0..2 {
            if rep.window_saturated[j][s] == Some(true) {
                assert_eq!(
                    r.gains[k + 1][j][s],
                    r.gains[k][j][s],
                    "adapted on saturation"
                );
            }
        }
    }
    // Where the gain is held, |e_ss| can still move through the other sense's gain (it sets the state
    // at the start of this sense's move): 0.06° here over six repetitions. A runaway grows it by
    // degrees (the held-out case: −1.5° to −8.4°), so 0.1° separates the two.
    let fz = &js.e_ss_deg["nn_fuzzy"];
    assert!(js
        .adaptation
        .neg
        .contains(&armsim_control::Adaptation::Saturated));
    for v in [&fz.pos, &fz.neg] {
        let (first, last) = (v[0].unwrap().abs(), v.last().unwrap().unwrap().abs());
        assert!(
            last <= first + 0.1,
            "e_ss grew from {first} to {last}: {v:?}, gains {:?}, {:?}",
            js.gain,
            js.adaptation
        );
    }
}

/// Streamed CSVs (written as the repetitions run, memory flat in the run's length) are the same
/// bytes as the CSVs written from memory after the run; only the last repetition keeps samples.
#[test]
fn streamed_csvs_equal_the_csvs_written_from_memory() {
    let mut spec = small_moves();
    spec.engine = armsim_arm::engine::EngineKind::Featherstone;
    spec.modes = vec![armsim_control::CompensationMode::NnFuzzy];
    spec.repetitions = 2;
    spec.studies = false;
    spec.outputs.video = false;
    spec.outputs.plots = false;
    let arm = ready(&spec);
    let stream = tempfile::tempdir().unwrap();
    let csv_dir = stream.path().join("csv");
    let streamed = armsim_arm::experiment::run_experiment_to(
        &arm,
        &featherstone,
        &AtomicBool::new(false),
        &|_, _| {},
        Some(&csv_dir),
    )
    .unwrap();
    assert!(streamed[0].repetitions[0].samples.is_empty());
    let (runs, summary) = run(&arm);
    let out = tempfile::tempdir().unwrap();
    let staged = armsim_output::StagedDir::create(&out.path().join("mem"), false).unwrap();
    armsim_arm::report::write_experiment(&arm, &runs, &summary, None, None, &staged).unwrap();
    let mem = staged.commit().unwrap();
    for rep in ["rep01.csv", "rep02.csv"] {
        let a = std::fs::read(csv_dir.join("nn_fuzzy").join(rep)).unwrap();
        let b = std::fs::read(mem.join("csv/nn_fuzzy").join(rep)).unwrap();
        assert!(a.len() > 1000 && a == b, "{rep} differs");
    }
}

/// Ctrl-C stops after the repetition in progress: the experiment keeps the finished repetitions and
/// says it is incomplete, and the side studies simulate nothing more.
#[test]
fn an_interrupt_keeps_finished_repetitions_and_skips_the_studies() {
    let (arm, _) = default_run();
    let cancel = AtomicBool::new(false);
    let runs = run_experiment(arm, &featherstone, &cancel, &|done, _| {
        if done >= 2 {
            cancel.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    })
    .unwrap();
    let s = summarize(arm, &runs, 1.0);
    assert!(!s.complete);
    let finished: usize = runs.iter().map(|r| r.repetitions.len()).sum();
    // Three modes run in parallel: each stops after its repetition in progress.
    assert!(
        (2..=4).contains(&finished),
        "{finished} repetitions finished"
    );
    let start = std::time::Instant::now();
    let studies = armsim_arm::studies::run_studies(arm, "default", &cancel).unwrap();
    assert!(studies.is_none());
    assert!(start.elapsed().as_secs_f64() < 1.0);
}

/// While the reference holds still, the period's inverse-dynamics feed-forward is the last
/// period's, kept rather than recomputed. At every period of a run through moves and holds it must
/// still equal, bit for bit, RNEA of that period's reference computed afresh in its own workspace,
/// with the rotor's inertia term as `feedforward` adds it.
#[test]
fn the_kept_feedforward_is_the_references_inverse_dynamics_at_every_period() {
    use armsim_arm::state::ArmState;
    use armsim_arm::step::{feedforward, observe, step};
    let mut spec = ExperimentSpec::parse(armsim_arm::spec::DEFAULT_SPEC, "default").unwrap();
    spec.engine = armsim_arm::engine::EngineKind::Featherstone;
    let arm = prepare(&spec, "test").unwrap();
    assert!(arm.settings.inverse_dynamics, "the default's feed-forward");
    let mut engine = featherstone(&arm);
    let mut state = ArmState::at_home(&arm, engine.as_mut());
    let n = arm.joints.len();
    let mut ws = arm.multibody.workspace();
    let gains = vec![[1.0; 2]; n];
    let (mut still, mut moving) = (0usize, 0usize);
    for _ in 0..arm.control_steps().min(20_000) {
        observe(&arm, &mut state, engine.as_mut());
        let r = state.references().to_vec();
        let pick = |f: fn(&armsim_control::Reference) -> f64| r.iter().map(f).collect::<Vec<_>>();
        let (q, qd, qdd) = (
            pick(|x| x.position),
            pick(|x| x.velocity),
            pick(|x| x.acceleration),
        );
        let mut tau = vec![0.0; n];
        armsim_dynamics::rnea(&arm.multibody, &mut ws, &q, &qd, &qdd, &mut tau);
        for j in 0..n {
            let jt = &arm.joints[j];
            let ng = jt.gear_ratio();
            let expected = tau[j] / ng + jt.elastic.rotor_inertia * ng * qdd[j];
            let got = feedforward(&arm, &state, j).unwrap();
            assert_eq!(
                got.to_bits(),
                expected.to_bits(),
                "joint {j}, period {}",
                state.period
            );
        }
        if qd.iter().chain(&qdd).all(|x| *x == 0.0) {
            still += 1;
        } else {
            moving += 1;
        }
        step(
            &arm,
            &mut state,
            engine.as_mut(),
            armsim_control::CompensationMode::None,
            &gains,
        )
        .unwrap();
    }
    // Both kinds of period were seen, many times over.
    assert!(
        still > 1000 && moving > 1000,
        "{still} still, {moving} moving"
    );
}

/// Taking g(q) from the engine that integrates the arm's own model, and stepping on the joint
/// transforms it computed for it, changes no bit: a repetition of the default cycle under nn (every
/// kind of period: moves, holds, the hold's law) gives the same samples, errors and windows as the
/// same engine behind [`Wrapped`], compared as `{:?}` text, which writes every f64 in the fewest
/// digits that give its bits back.
#[test]
fn the_engines_own_gravity_changes_no_bit_of_a_repetition() {
    let mut spec = ExperimentSpec::parse(armsim_arm::spec::DEFAULT_SPEC, "default").unwrap();
    spec.engine = armsim_arm::engine::EngineKind::Featherstone;
    let arm = ready(&spec);
    let gains = vec![[1.0; 2]; arm.joints.len()];
    let mut own = FeatherstoneEngine::new(arm.multibody.clone(), &arm.home);
    assert!(own.integrates(&arm.multibody));
    let mut opaque = wrapped(&arm, |e, _, s, tq, tqd, dt| e.step(s, tq, tqd, dt));
    assert!(!opaque.integrates(&arm.multibody));
    let mode = armsim_control::CompensationMode::Nn;
    let a = armsim_arm::run::run_repetition(&arm, &mut own, mode, &gains, 25).unwrap();
    let b = armsim_arm::run::run_repetition(&arm, &mut opaque, mode, &gains, 25).unwrap();
    assert!(a.samples.len() > 1000, "{} samples", a.samples.len());
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

/// Ctrl-C while the networks train: the network that finishes first sets the flag; the one in
/// training on the other thread stops at its next epoch, the rest are not begun. The error counts
/// what finished, exactly those are in the cache (one file each), and a second call with the flag
/// already set loads them and trains nothing.
#[test]
fn an_interrupt_while_training_keeps_the_finished_networks_in_the_cache() {
    use armsim_arm::setup::{train_networks_until, SetupError};
    use std::sync::atomic::Ordering;
    let dir = tempfile::tempdir().unwrap();
    let spec = small_moves();
    let networks = 6;
    let cancel = AtomicBool::new(false);
    let mut arm = prepare(&spec, "test").unwrap();
    let e = train_networks_until(&mut arm, Some(dir.path()), &cancel, &|| {
        cancel.store(true, Ordering::Relaxed)
    })
    .unwrap_err();
    let SetupError::TrainingInterrupted {
        finished,
        networks: n,
        kept,
    } = e
    else {
        panic!("{e}")
    };
    assert_eq!(n, networks);
    assert!(kept);
    assert!((1..networks).contains(&finished), "{finished} finished");
    assert!(e.to_string().contains("kept in the network cache"), "{e}");
    let files = std::fs::read_dir(dir.path()).unwrap().count();
    assert_eq!(files, finished);
    assert!(arm.joints.iter().all(|j| j.net.is_none()));

    let mut again = prepare(&spec, "test").unwrap();
    let e = train_networks_until(&mut again, Some(dir.path()), &cancel, &|| {}).unwrap_err();
    assert!(
        matches!(e, SetupError::TrainingInterrupted { finished: f, .. } if f == finished),
        "{e}"
    );
}
