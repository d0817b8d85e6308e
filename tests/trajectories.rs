//! Real-speed trajectories (issue 11): the four segment kinds, their refusals, the Cartesian path's
//! exactness, the feed-forward, and a fast move on both engines.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use armsim_arm::engine::{FeatherstoneEngine, LinkEngine};
use armsim_arm::experiment::{run_experiment, summarize, EngineFactory};
use armsim_arm::setup::{prepare, rapier_engine, train_networks, ArmModel};
use armsim_arm::spec::{ExperimentSpec, Motion, DEFAULT_SPEC};
use armsim_dynamics::{forward_kinematics, link_pose};
use nalgebra::Vector3;

fn cache() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("armsim-net-cache")
}

fn spec(text: &str) -> ExperimentSpec {
    ExperimentSpec::parse(text, "test.toml").unwrap()
}

fn refused(text: &str) -> String {
    match ExperimentSpec::parse(text, "bad.toml") {
        Err(e) => e.to_string(),
        Ok(s) => match prepare(&s, "bad.toml") {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted: {text}"),
        },
    }
}

/// The UR5 at the default cycle's home (tool pointing down), with `segments` appended.
fn ur5(segments: &str) -> String {
    format!(
        r#"
robot = "robots/ur5"
engine = "featherstone"
modes = ["none"]
repetitions = 1
[trajectory]
home = {{ shoulder_lift_joint = -1.5708, elbow_joint = 1.5708, wrist_1_joint = -1.5708, wrist_2_joint = -1.5708 }}
{segments}
[outputs]
csv = false
plots = false
"#
    )
}

fn tool_position(arm: &ArmModel, q: &[f64]) -> Vector3<f64> {
    let mut ws = arm.multibody.workspace();
    forward_kinematics(&arm.multibody, &mut ws, q);
    let link = arm.model.link_index("tool0").unwrap();
    link_pose(&arm.multibody, &ws, link).pos
}

fn reference(arm: &ArmModel, k: usize, t: f64) -> Vec<f64> {
    arm.trajectory.segments[k]
        .moves
        .iter()
        .map(|m| m.sample(t).position)
        .collect()
}

/// Every Cartesian segment of the default cycle: at every control instant of the motion the
/// reference end effector lies within 1e-6 m of its straight line (the IK solves to 1e-9 m; the
/// table is sampled at those instants), starts where the arm is and ends at `to`.
#[test]
fn cartesian_references_stay_on_their_lines() {
    let s = spec(DEFAULT_SPEC);
    let arm = prepare(&s, "default").unwrap();
    let dt = s.control_period;
    let mut checked = 0;
    for (k, seg) in s.trajectory.segments.iter().enumerate() {
        let Motion::Cartesian(c) = &seg.motion else {
            continue;
        };
        let r = &arm.trajectory.segments[k];
        let start = tool_position(&arm, &reference(&arm, k, r.start));
        let end = Vector3::from(c.to);
        let d = end - start;
        let steps = ((r.motion_end - r.start) / dt).round() as usize;
        let mut worst = 0.0f64;
        for i in 0..=steps {
            let t = r.start + i as f64 * dt;
            let p = tool_position(&arm, &reference(&arm, k, t));
            let s = ((p - start).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            worst = worst.max((p - (start + d * s)).norm());
        }
        assert!(worst < 1e-6, "segment {k}: {worst} m off the line");
        let reached = tool_position(&arm, &reference(&arm, k, r.motion_end));
        assert!(
            (reached - end).norm() < 1e-6,
            "segment {k} ends at {reached:?}"
        );
        checked += 1;
    }
    assert_eq!(checked, 3);
}

/// An arc through a via point: the reference stays on the circle through start, via and end (1e-6 m),
/// passes the via point (within the 1 ms grid: the closest sample is under 1 mm away) and ends at `to`.
#[test]
fn a_cartesian_arc_passes_its_via_point() {
    let text = ur5(r#"
[[trajectory.segments]]
duration = 1.5
hold = 0.5
cartesian = { link = "tool0", to = [-0.45, -0.109, 0.35], via = [-0.52, -0.109, 0.40], path = "arc" }
"#);
    let arm = prepare(&spec(&text), "arc").unwrap();
    let r = &arm.trajectory.segments[0];
    let start = tool_position(&arm, &reference(&arm, 0, r.start));
    let (via, end) = (
        Vector3::new(-0.52, -0.109, 0.40),
        Vector3::new(-0.45, -0.109, 0.35),
    );
    // Circumcentre and radius from the three points.
    let (a, b) = (via - start, end - start);
    let n = a.cross(&b);
    let centre = start
        + (b.cross(&n) * a.norm_squared() + n.cross(&a) * b.norm_squared())
            / (2.0 * n.norm_squared());
    let radius = (start - centre).norm();
    let axis = n.normalize();
    let (mut worst, mut closest) = (0.0f64, f64::INFINITY);
    let steps = 1500;
    for i in 0..=steps {
        let t = r.start + 1.5 * i as f64 / steps as f64;
        let p = tool_position(&arm, &reference(&arm, 0, t));
        let v = p - centre;
        let off = v.dot(&axis);
        let in_plane = (v - axis * off).norm();
        worst = worst.max((off * off + (in_plane - radius).powi(2)).sqrt());
        closest = closest.min((p - via).norm());
    }
    assert!(worst < 1e-6, "{worst} m off the circle");
    assert!(closest < 1e-3, "passes the via point at {closest} m");
    let reached = tool_position(&arm, &reference(&arm, 0, r.motion_end));
    assert!((reached - end).norm() < 1e-6);
}

/// Waypoints: the spline passes every waypoint exactly (unlisted joints keep their value), is at rest
/// at both ends, and its acceleration is continuous at the inner knots (C²: the one-sided values
/// 2e-7 s apart agree to 1e-4 rad/s² for any jerk below 500 rad/s³; this spline's jerk,
/// |M_{i+1} − M_i|/h_i, is of order 10 rad/s³).
#[test]
fn waypoints_are_passed_through_with_a_c2_spline() {
    let text = ur5(r#"
[[trajectory.segments]]
hold = 0.5
waypoints = [
  { at = 0.8, q = { shoulder_pan_joint = 0.5, elbow_joint = 1.2 } },
  { at = 1.5, q = { shoulder_pan_joint = 1.0 } },
  { at = 2.4, q = { shoulder_pan_joint = 0.2, wrist_3_joint = 0.4 } },
]
"#);
    let arm = prepare(&spec(&text), "wp").unwrap();
    let r = &arm.trajectory.segments[0];
    let t0 = r.start;
    assert!(
        (r.motion_end - (t0 + 2.4)).abs() < 1e-12,
        "duration is the last `at`"
    );
    let pan = &r.moves[0];
    let elbow = &r.moves[2];
    for (at, q) in [(0.8, 0.5), (1.5, 1.0), (2.4, 0.2)] {
        assert!((pan.sample(t0 + at).position - q).abs() < 1e-12);
    }
    // The elbow keeps 1.2 after its only waypoint.
    assert!((elbow.sample(t0 + 1.5).position - 1.2).abs() < 1e-12);
    assert!((elbow.sample(t0 + 2.4).position - 1.2).abs() < 1e-12);
    for m in &r.moves {
        assert_eq!(m.sample(t0).velocity, 0.0);
        assert!(m.sample(t0 + 2.4 - 1e-9).velocity.abs() < 1e-6);
    }
    for at in [0.8, 1.5] {
        let (a, b) = (
            pan.sample(t0 + at - 1e-7).acceleration,
            pan.sample(t0 + at + 1e-7).acceleration,
        );
        assert!(
            (a - b).abs() < 1e-4,
            "acceleration jumps at {at}: {a} vs {b}"
        );
    }
    // Senses: the pan last moved toward smaller angles before the hold.
    assert_eq!(r.senses[0], Some(armsim_actuator::Sense::Neg));
}

/// A recorded path: the reference passes every row (at its time from the first row), joints without
/// a column hold still, and the duration is the file's.
#[test]
fn a_recorded_path_is_followed_row_by_row() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("t_s,shoulder_pan_joint,wrist_3_joint\n");
    for i in 0..=30 {
        let t = 0.05 * i as f64;
        let x = t / 1.5;
        let s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
        csv.push_str(&format!("{t},{},{}\n", 0.6 * s, -0.3 * s));
    }
    std::fs::write(dir.path().join("path.csv"), &csv).unwrap();
    let mut s = spec(&ur5(
        "[[trajectory.segments]]\nhold = 0.5\nfile = \"path.csv\"\n",
    ));
    s.spec_dir = dir.path().to_path_buf();
    let arm = prepare(&s, "file").unwrap();
    let r = &arm.trajectory.segments[0];
    assert!((r.motion_end - r.start - 1.5).abs() < 1e-12);
    for line in csv.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert!((r.moves[0].sample(r.start + v[0]).position - v[1]).abs() < 1e-12);
        assert!((r.moves[5].sample(r.start + v[0]).position - v[2]).abs() < 1e-12);
        let elbow_home: f64 = "1.5708".parse().unwrap(); // as the spec writes it
        assert!((r.moves[2].sample(r.start + v[0]).position - elbow_home).abs() < 1e-15);
    }
    // Bad files: each refusal names the file and the line.
    let bad = |text: &str| {
        std::fs::write(dir.path().join("path.csv"), text).unwrap();
        match prepare(&s, "file") {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted {text:?}"),
        }
    };
    let e = bad("shoulder_pan_joint\n0\n");
    assert!(e.contains("path.csv") && e.contains("t_s"), "{e}");
    let e = bad("t_s,shoulder_pan_joint\n0,0\n0.5,0.1\n0.5,0.2\n");
    assert!(
        e.contains("line 4") && e.contains("does not increase"),
        "{e}"
    );
    let e = bad("t_s,shoulder_pan_joint\n0,0\n0.5,zero\n");
    assert!(
        e.contains("line 3") && e.contains("not a finite number"),
        "{e}"
    );
    let e = bad("t_s;shoulder_pan_joint\n0;0\n0.5;0.1\n");
    assert!(
        e.contains("path.csv") && e.contains("line 1") && e.contains("semicolons"),
        "{e}"
    );
    let e = bad("t_s,elbo\n0,0\n0.5,0\n");
    assert!(e.contains("elbo") && e.contains("no moving joint"), "{e}");
    let e = bad("t_s,shoulder_pan_joint\n0,0.2\n0.5,0.3\n");
    assert!(e.contains("first row") && e.contains("path.csv"), "{e}");
    let e = bad("t_s,shoulder_pan_joint\n0,0\n0.5,9.0\n");
    assert!(
        e.contains("outside the limits") && e.contains("row 3"),
        "{e}"
    );
    std::fs::remove_file(dir.path().join("path.csv")).unwrap();
    let e = bad_missing(&s);
    assert!(e.contains("path.csv") && e.contains("cannot read"), "{e}");
}

fn bad_missing(s: &ExperimentSpec) -> String {
    match prepare(s, "file") {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted a missing file"),
    }
}

/// Segments that cannot be followed are refused before the run, naming the segment and the reason.
#[test]
fn impossible_segments_are_refused_with_the_reason() {
    let e = refused(&ur5(
        "[[trajectory.segments]]\nduration = 1.0\nhold = 0.5\ncartesian = { link = \"tool0\", to = [2.0, 0.0, 0.4] }\n",
    ));
    assert!(
        e.contains("segments[0]") && e.contains("unreachable"),
        "{e}"
    );
    // Straight out to the end of reach: the arm stretches until the Jacobian loses rank.
    let e = refused(&ur5(
        "[[trajectory.segments]]\nduration = 30.0\nhold = 0.5\ncartesian = { link = \"tool0\", to = [-0.95, -0.109, 0.089] }\n",
    ));
    assert!(
        e.contains("segments[0]") && (e.contains("singular") || e.contains("unreachable")),
        "{e}"
    );
    let e = refused(&ur5(
        "[[trajectory.segments]]\nhold = 0.5\nwaypoints = [ { at = 10.0, q = { elbow_joint = 7.0 } } ]\n",
    ));
    assert!(
        e.contains("outside the limits") && e.contains("elbow_joint"),
        "{e}"
    );
    // 3 rad in 0.5 s: 11 rad/s at the peak, beyond the URDF's 3.15 rad/s.
    let e = refused(&ur5(
        "[[trajectory.segments]]\nhold = 0.5\nwaypoints = [ { at = 0.5, q = { shoulder_pan_joint = 3.0 } } ]\n",
    ));
    assert!(
        e.contains("segments[0]")
            && e.contains("URDF velocity limit")
            && e.contains("shoulder_pan_joint"),
        "{e}"
    );
    let e = refused(&ur5(
        "[[trajectory.segments]]\nhold = 0.5\nduration = 1.0\nwaypoints = [ { at = 0.5, q = { shoulder_pan_joint = 0.1 } } ]\n",
    ));
    assert!(e.contains("duration") && e.contains("last `at`"), "{e}");
    let e = refused(&ur5(
        "[[trajectory.segments]]\nhold = 0.5\nduration = 1.0\ntargets = { shoulder_pan_joint = 0.1 }\nfile = \"x.csv\"\n",
    ));
    assert!(e.contains("mixes kinds"), "{e}");
    let e = refused(&ur5(
        "[[trajectory.segments]]\nhold = 0.5\ncartesian = { link = \"tool0\", to = [0.3, 0.1, 0.4] }\n",
    ));
    assert!(e.contains("duration") && e.contains("cartesian"), "{e}");
    let e = refused(&ur5(
        "[[trajectory.segments]]\nduration = 1.0\nhold = 0.5\ncartesian = { link = \"tool9\", to = [0.3, 0.1, 0.4] }\n",
    ));
    assert!(e.contains("cartesian.link") && e.contains("tool9"), "{e}");
    let e = refused(&ur5(
        "[[trajectory.segments]]\nduration = 1.0\nhold = 0.5\ncartesian = { link = \"tool0\", to = [-0.5, -0.1, 0.4], path = \"arc\" }\n",
    ));
    assert!(e.contains("cartesian.via"), "{e}");
}

/// A drive's rotor speed limit refuses a trajectory beyond it, naming the joint and the limit.
#[test]
fn the_rotor_speed_limit_refuses_a_faster_move() {
    let dir = tempfile::tempdir().unwrap();
    let robot = dir.path().join("ur5");
    std::fs::create_dir(&robot).unwrap();
    std::fs::copy("robots/ur5/robot.urdf", robot.join("robot.urdf")).unwrap();
    let actuators = std::fs::read_to_string("robots/ur5/actuators.toml").unwrap().replacen(
        "[joints.shoulder_pan_joint]  # max |g_j| = 0 N m (link side)\n",
        "[joints.shoulder_pan_joint]  # max |g_j| = 0 N m (link side)\nrotor_speed_limit = 50.0\n",
        1,
    );
    assert!(actuators.contains("rotor_speed_limit = 50.0"));
    std::fs::write(robot.join("actuators.toml"), actuators).unwrap();
    // 1 rad in 2 s: a peak of 0.94 rad/s at the link, 94 rad/s at the rotor.
    let text = ur5("[[trajectory.segments]]\nduration = 2.0\nhold = 0.5\ntargets = { shoulder_pan_joint = 1.0 }\n")
        .replace("robots/ur5", &robot.display().to_string());
    let e = refused(&text);
    assert!(
        e.contains("shoulder_pan_joint") && e.contains("rotor_speed_limit") && e.contains("50.000"),
        "{e}"
    );
    let slow = text.replace("duration = 2.0", "duration = 4.0");
    prepare(&spec(&slow), "slow").unwrap();
}

/// A 90° shoulder_lift move in 1.5 s runs in every mode at 1 ms on both engines without a blow-up;
/// the inverse-dynamics feed-forward tracks it better than PD + G; the engines' RMS tracking errors in
/// motion agree within 1% in every mode (rapier steps once per dt, as the reference engine does).
#[test]
fn a_fast_shoulder_move_runs_on_both_engines() {
    let text = |ff: &str, dt: f64| {
        format!(
            r#"
robot = "robots/ur5"
engine = "featherstone"
physics_dt = {dt}
feedforward = "{ff}"
repetitions = 1
[trajectory]
home = {{ shoulder_lift_joint = -1.5708, elbow_joint = 1.5708, wrist_1_joint = -1.5708, wrist_2_joint = -1.5708 }}
[[trajectory.segments]]
duration = 1.5
hold = 1.0
targets = {{ shoulder_lift_joint = 0.0 }}
[[trajectory.segments]]
duration = 1.5
hold = 1.0
targets = {{ shoulder_lift_joint = -1.5708 }}
[outputs]
csv = false
plots = false
"#
        )
    };
    let cancel = AtomicBool::new(false);
    let featherstone = |arm: &ArmModel| -> Box<dyn LinkEngine> {
        Box::new(FeatherstoneEngine::new(arm.multibody.clone(), &arm.home))
    };
    let rapier = |arm: &ArmModel| -> Box<dyn LinkEngine> { Box::new(rapier_engine(arm).unwrap()) };
    let lift_rms = |ff: &str, dt: f64, engine: &EngineFactory| {
        let mut arm = prepare(&spec(&text(ff, dt)), "fast").unwrap();
        train_networks(&mut arm, Some(&cache())).unwrap();
        let runs = run_experiment(&arm, engine, &cancel, &|_, _| {}).expect("no blow-up");
        let s = summarize(&arm, &runs, 1.0);
        let lift = &s.joints[1];
        let drive = lift.drive.as_ref().expect("a drive");
        assert!(drive.peak_rotor_speed > 150.0, "{drive:?}");
        assert!(lift.beyond_fit_fraction["none"] > 0.1);
        ["none", "nn", "nn_fuzzy"].map(|m| lift.motion_rms_error_deg[m])
    };
    let f_id = lift_rms("inverse_dynamics", 1e-3, &featherstone);
    let f_g = lift_rms("gravity", 1e-3, &featherstone);
    let r_id = lift_rms("inverse_dynamics", 1e-3, &rapier);
    let r_g = lift_rms("gravity", 1e-3, &rapier);
    for v in f_id.iter().chain(&f_g).chain(&r_id).chain(&r_g) {
        assert!(
            v.is_finite() && *v < 90.0,
            "{f_id:?} {f_g:?} {r_id:?} {r_g:?}"
        );
    }
    assert!(
        f_id[0] < f_g[0],
        "PD alone: inverse dynamics {} vs gravity {}",
        f_id[0],
        f_g[0]
    );
    for (r, f) in r_id.iter().zip(&f_id).chain(r_g.iter().zip(&f_g)) {
        assert!(
            (r - f).abs() < 0.01 * f,
            "rapier {r} against Featherstone {f}"
        );
    }
}

/// The default cycle (two repetitions of each mode, csv and video off) on both engines, with fixed
/// holds: e_ss within 0.01° and the RMS tracking error in motion within 1% on every joint and mode
/// (measured over the full ten repetitions: 0.0008° and 0.6%). The holds are fixed here because the
/// compensated joints hunt at the holds (report.md): a limit cycle's phase when `hold_max` ends a
/// hold is not a figure two engines agreeing to 1e-11 per step must share, and the next motion
/// starts from it. With `hold_max`, PD alone (which settles) gets the same hold lengths and e_ss
/// on both engines.
#[test]
fn the_engines_agree_on_the_default_cycle() {
    let cancel = AtomicBool::new(false);
    let pd_alone = |engine: &EngineFactory| {
        let mut s = spec(DEFAULT_SPEC);
        s.repetitions = 1;
        s.modes = vec![armsim_control::CompensationMode::None];
        s.outputs.video = false;
        s.outputs.csv = false;
        s.outputs.plots = false;
        let arm = prepare(&s, "default").unwrap();
        let runs = run_experiment(&arm, engine, &cancel, &|_, _| {}).unwrap();
        runs[0].repetitions[0].clone()
    };
    let fixed_holds = |engine: &EngineFactory| {
        let mut s = spec(DEFAULT_SPEC);
        for seg in &mut s.trajectory.segments {
            seg.hold_max = None;
        }
        s.repetitions = 2;
        s.outputs.video = false;
        s.outputs.csv = false;
        s.outputs.plots = false;
        let mut arm = prepare(&s, "default").unwrap();
        train_networks(&mut arm, Some(&cache())).unwrap();
        let runs = run_experiment(&arm, engine, &cancel, &|_, _| {}).unwrap();
        summarize(&arm, &runs, 1.0)
    };
    let featherstone = |arm: &ArmModel| -> Box<dyn LinkEngine> {
        Box::new(FeatherstoneEngine::new(arm.multibody.clone(), &arm.home))
    };
    let rapier = |arm: &ArmModel| -> Box<dyn LinkEngine> { Box::new(rapier_engine(arm).unwrap()) };
    let (pf, pr) = (pd_alone(&featherstone), pd_alone(&rapier));
    assert_eq!(pf.hold_end, pr.hold_end);
    for (a, b) in pf.hold_time.iter().zip(&pr.hold_time) {
        assert!((a - b).abs() < 1e-9, "hold {a} s vs {b} s");
    }
    for (a, b) in pf.steady_state_error.iter().zip(&pr.steady_state_error) {
        for (p, q) in a.iter().zip(b) {
            if let (Some(p), Some(q)) = (p, q) {
                assert!(
                    (p - q).abs().to_degrees() < 0.01,
                    "PD alone e_ss {p} vs {q}"
                );
            }
        }
    }
    let f = fixed_holds(&featherstone);
    let r = fixed_holds(&rapier);
    for (a, b) in f.joints.iter().zip(&r.joints) {
        for (mode, x) in &a.motion_rms_error_deg {
            let y = b.motion_rms_error_deg[mode];
            assert!((x - y).abs() <= 0.01 * x, "{} {mode}: {x} vs {y}", a.name);
            for (p, q) in a.e_ss_deg[mode]
                .pos
                .iter()
                .zip(&b.e_ss_deg[mode].pos)
                .chain(a.e_ss_deg[mode].neg.iter().zip(&b.e_ss_deg[mode].neg))
            {
                if let (Some(p), Some(q)) = (p, q) {
                    assert!((p - q).abs() < 0.01, "{} {mode}: e_ss {p} vs {q}", a.name);
                }
            }
        }
    }
}

/// A hold with `hold_max` goes on past its nominal length until every joint that moved has settled:
/// PD alone after a 2° base move (0.5 s hold) ends its hold `settled`, before the ceiling, with the
/// window settled, and the repetition's time counts the extension. With a ceiling shorter than PD
/// alone needs (3.9 s here), the hold ends at the ceiling, extended in whole windows
/// (0.5 + 2 × 0.2 = 0.9 s), and the window is marked unsettled.
#[test]
fn a_hold_goes_on_until_the_joints_settle_or_its_ceiling() {
    let cancel = AtomicBool::new(false);
    let run = |hold_max: f64| {
        let text = ur5(&format!(
            "[[trajectory.segments]]\nduration = 1.0\nhold = 0.5\nhold_max = {hold_max}\ntargets = {{ shoulder_pan_joint = 0.035 }}\n"
        ));
        let arm = prepare(&spec(&text), "hold").unwrap();
        let featherstone = |arm: &ArmModel| -> Box<dyn LinkEngine> {
            Box::new(FeatherstoneEngine::new(arm.multibody.clone(), &arm.home))
        };
        let runs = run_experiment(&arm, &featherstone, &cancel, &|_, _| {}).unwrap();
        let rep = runs[0].repetitions[0].clone();
        (arm, rep)
    };
    use armsim_arm::run::HoldEnd;
    let (arm, settled) = run(120.0);
    assert_eq!(settled.hold_end, vec![HoldEnd::Settled]);
    let hold = settled.hold_time[0];
    eprintln!("settled after a hold of {hold} s");
    assert!(hold > 0.5 && hold < 120.0, "hold {hold}");
    let w = settled.holds[0][0].unwrap();
    assert!(w.settled && !w.hunting(), "{w:?}");
    let expected = arm.spec.trajectory.rest + 1.0 + hold;
    assert!(
        (settled.duration - expected).abs() < 1e-9,
        "{}",
        settled.duration
    );
    assert_eq!(
        settled.physics_steps,
        (settled.duration / arm.spec.physics_dt).round() as usize
    );

    let (_, short) = run(0.9);
    assert_eq!(short.hold_end, vec![HoldEnd::Ceiling]);
    assert!(
        (short.hold_time[0] - 0.9).abs() < 1e-9,
        "{}",
        short.hold_time[0]
    );
    assert!(!short.holds[0][0].unwrap().settled);
    assert_eq!(short.settled[0][0], Some(false));
}
