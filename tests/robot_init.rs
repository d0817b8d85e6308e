//! `armsim robot init` and `robot check` (issue 12): the bundled robots and the gripper fixture
//! sized from their URDFs pass the checks and run; what cannot be sized is refused naming the joint.

use std::path::{Path, PathBuf};

use armsim_arm::engine::EngineKind;
use armsim_arm::experiment::run_experiment;
use armsim_arm::run::HoldEnd;
use armsim_arm::setup::engine_factory;
use armsim_arm::setup::{prepare, ArmModel};
use armsim_arm::spec::ExperimentSpec;
use armsim_robot::init::{check_robot, plan_robot, write_robot_folder, InitOptions};

/// For each bundled robot: init writes a folder whose experiment passes `armsim run`'s checks (the
/// write does them), whose every drive holds its worst gravity load with the sizing rule's margin and
/// keeps its torsion mode resolved at 1 ms; the folder refers to the URDF and copies nothing.
#[test]
fn bundled_robots_are_sized_to_pass_their_checks() {
    for robot in ["ur5", "puma560"] {
        let urdf = PathBuf::from(format!("robots/{robot}/robot.urdf"));
        let mut plan = plan_robot(&urdf, &InitOptions::default()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join(robot);
        write_robot_folder(&mut plan, &out, &[], false).unwrap();
        assert!(
            !out.join("robot.urdf").exists(),
            "the URDF must not be copied"
        );
        let mut files: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        assert_eq!(
            files,
            [
                "README.md",
                "actuators.toml",
                "experiment.toml",
                "robot.toml"
            ]
        );
        // Positions are written to 1e-4 rad, never as 0.5209999999999999.
        let experiment = std::fs::read_to_string(out.join("experiment.toml")).unwrap();
        let trajectory = &experiment[experiment.find("[trajectory.home]").unwrap()..];
        for line in trajectory.lines().filter(|l| l.contains(" = ")) {
            let value = line.split(" = ").nth(1).unwrap();
            if let Ok(x) = value.parse::<f64>() {
                assert!(
                    (x * 1e4 - (x * 1e4).round()).abs() < 1e-6,
                    "{robot}: `{line}`"
                );
            }
        }
        let checks = check_robot(&out, None, &[], plan.physics_dt).unwrap();
        assert_eq!(checks.len(), plan.drives.len());
        for c in &checks {
            assert!(c.holds_load, "{robot} {}: {c:?}", c.name);
            assert!(
                c.torsion_frequency <= c.resolved_frequency * (1.0 + 1e-9),
                "{robot} {}: {c:?}",
                c.name
            );
        }
        // A second init into the same folder is refused without --force, and leaves it intact.
        let before = std::fs::read(out.join("actuators.toml")).unwrap();
        assert!(write_robot_folder(&mut plan, &out, &[], false).is_err());
        assert_eq!(std::fs::read(out.join("actuators.toml")).unwrap(), before);
    }
}

/// experiment.toml's positions: to 1e-4 rad inside the limits, as computed where rounding would
/// cross one.
#[test]
fn positions_are_tidied_inside_the_limits_only() {
    use armsim_robot::init::tidy_position;
    assert_eq!(tidy_position(0.171 + 0.35, -1.0, 1.0).to_string(), "0.521");
    assert_eq!(tidy_position(-0.219_912, -3.07, -0.07), -0.2199);
    // A target on the upper limit that rounding would push past it stays as computed.
    let limit = 0.520_96;
    assert_eq!(tidy_position(limit, -1.0, limit), limit);
    assert_eq!(tidy_position(-limit, -limit, 1.0), -limit);
}

/// The gripper fixture: the prismatic finger and the finger that mimics it are locked, the two
/// revolute joints driven; the written experiment runs on Featherstone (one repetition of PD alone:
/// every hold ends settled) with the fingers merged.
#[test]
fn a_gripper_is_locked_and_its_arm_runs() {
    let mut plan = plan_robot(
        Path::new("tests/fixtures/gripper_arm/robot.urdf"),
        &InitOptions::default(),
    )
    .unwrap();
    let locked: Vec<&str> = plan.locked.iter().map(|(n, _, _)| n.as_str()).collect();
    assert_eq!(locked, ["finger_joint1", "finger_joint2"]);
    assert_eq!(plan.drives.len(), 2);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gripper");
    write_robot_folder(&mut plan, &out, &[], false).unwrap();
    let (arm, hold_end) = run_written_experiment(&out, EngineKind::Featherstone);
    assert_eq!(arm.model.locked_joints.len(), 2);
    assert_eq!(hold_end, vec![HoldEnd::Settled, HoldEnd::Settled]);
}

/// One repetition of PD alone of the experiment `robot init` wrote into `out`, on `engine`, without
/// a video: the prepared arm and how each hold ended.
fn run_written_experiment(out: &Path, engine: EngineKind) -> (ArmModel, Vec<HoldEnd>) {
    let text = std::fs::read_to_string(out.join("experiment.toml")).unwrap();
    let mut spec = ExperimentSpec::parse(&text, "experiment.toml").unwrap();
    spec.spec_dir = out.to_path_buf();
    spec.engine = engine;
    spec.modes = vec![armsim_control::CompensationMode::None];
    spec.repetitions = 1;
    spec.outputs.video = false;
    let arm = prepare(&spec, "experiment.toml").unwrap();
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let runs = run_experiment(&arm, &*engine_factory(engine), &cancel, &|_, _| {}).unwrap();
    let hold_end = runs[0].repetitions[0].hold_end.clone();
    (arm, hold_end)
}

fn write_urdf(dir: &Path, joints: &str) -> PathBuf {
    let link = |name: &str| {
        format!(
            "<link name=\"{name}\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>"
        )
    };
    let text = format!(
        "<robot name=\"r\">{}{}{}{joints}</robot>",
        link("base"),
        link("a"),
        link("b")
    );
    let path = dir.join("r.urdf");
    std::fs::write(&path, text).unwrap();
    path
}

/// What cannot be sized is one line naming the file, the joint and what to pass instead: no moving
/// joint, a zero effort or velocity limit (and `--effort`/`--velocity` then size it), a mimic cycle.
#[test]
fn what_cannot_be_sized_is_refused_naming_the_joint() {
    let dir = tempfile::tempdir().unwrap();
    let joint = |name: &str, parent: &str, child: &str, kind: &str, limit: &str, extra: &str| {
        format!(
            "<joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{child}\"/><axis xyz=\"0 1 0\"/>{limit}{extra}</joint>"
        )
    };
    let refused = |urdf: &Path, options: &InitOptions| {
        plan_robot(urdf, options)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let fixed = write_urdf(
        dir.path(),
        &(joint("j1", "base", "a", "fixed", "", "") + &joint("j2", "a", "b", "fixed", "", "")),
    );
    let e = refused(&fixed, &InitOptions::default());
    assert!(e.contains("r.urdf") && e.contains("no moving joint"), "{e}");

    // Only a prismatic joint and a revolute one that cannot move: both locked, each with its reason.
    let locked_only = write_urdf(
        dir.path(),
        &(joint(
            "slide",
            "base",
            "a",
            "prismatic",
            "<limit lower=\"-0.1\" upper=\"0.1\" effort=\"10\" velocity=\"1\"/>",
            "",
        ) + &joint(
            "stuck",
            "a",
            "b",
            "revolute",
            "<limit lower=\"0.5\" upper=\"0.5\" effort=\"10\" velocity=\"1\"/>",
            "",
        )),
    );
    let e = refused(&locked_only, &InitOptions::default());
    assert!(
        e.contains("no moving joint left")
            && e.contains("`slide` (prismatic")
            && e.contains("`stuck` (revolute with lower = upper = 0.5 rad")
            && e.contains("expected at least one revolute or continuous joint"),
        "{e}"
    );

    let limit = |effort: f64, velocity: f64| {
        format!("<limit lower=\"-1\" upper=\"1\" effort=\"{effort}\" velocity=\"{velocity}\"/>")
    };
    let urdf = write_urdf(
        dir.path(),
        &(joint("j1", "base", "a", "revolute", &limit(0.0, 1.0), "")
            + &joint("j2", "a", "b", "revolute", &limit(10.0, 1.0), "")),
    );
    let e = refused(&urdf, &InitOptions::default());
    assert!(e.contains("`j1`") && e.contains("--effort j1="), "{e}");
    let mut with_effort = InitOptions::default();
    with_effort.effort.insert("j1".into(), 20.0);
    plan_robot(&urdf, &with_effort).unwrap();
    with_effort.effort.insert("nope".into(), 20.0);
    let e = refused(&urdf, &with_effort);
    assert!(e.contains("--effort nope"), "{e}");

    let urdf = write_urdf(
        dir.path(),
        &(joint("j1", "base", "a", "revolute", &limit(10.0, 0.0), "")
            + &joint("j2", "a", "b", "revolute", &limit(10.0, 1.0), "")),
    );
    let e = refused(&urdf, &InitOptions::default());
    assert!(e.contains("`j1`") && e.contains("--velocity j1="), "{e}");

    let urdf = write_urdf(
        dir.path(),
        &(joint(
            "j1",
            "base",
            "a",
            "revolute",
            &limit(10.0, 1.0),
            "<mimic joint=\"j2\"/>",
        ) + &joint(
            "j2",
            "a",
            "b",
            "revolute",
            &limit(10.0, 1.0),
            "<mimic joint=\"j1\"/>",
        )),
    );
    let e = refused(&urdf, &InitOptions::default());
    assert!(
        e.contains("mimic cycle") && e.contains("j1 → j2 → j1"),
        "{e}"
    );
}

/// `robot init` of the parallelogram fixture couples `level` to `lift` (it mimics a drive) instead
/// of locking it, locks the prismatic finger and its follower with it, and sizes `lift` for the
/// coupled load: the forearm as a point mass at the level joint, 5.62 N·m (link side) by hand
/// (9.81 × (1.5 × 0.15 + 1.16 × 0.3) = 5.62), below the 7.48 N·m of `level` locked straight. The
/// folder passes `robot check`, and its experiment runs one repetition of PD alone on both engines
/// with every hold settled.
#[test]
fn a_mimic_of_a_drive_is_coupled_by_robot_init() {
    let mut plan = plan_robot(
        Path::new("tests/fixtures/mimic_arm/robot.urdf"),
        &InitOptions::default(),
    )
    .unwrap();
    let locked: Vec<&str> = plan.locked.iter().map(|(n, _, _)| n.as_str()).collect();
    assert_eq!(locked, ["finger_left", "finger_right"]);
    let drives: Vec<&str> = plan.drives.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(drives, ["yaw", "lift"]);
    let lift_load = plan.drives[1].load.worst_gravity_load.abs();
    let by_hand = 9.81 * (1.5 * 0.15 + (0.8 + 0.3 + 0.06) * 0.3);
    assert!(
        (lift_load - by_hand).abs() < 0.01 * by_hand,
        "{lift_load} vs {by_hand}"
    );
    assert!(plan
        .warnings
        .iter()
        .any(|w| w.contains("level") && w.contains("coupled")));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("mimic");
    write_robot_folder(&mut plan, &out, &[], false).unwrap();
    for c in check_robot(&out, None, &[], plan.physics_dt).unwrap() {
        assert!(c.holds_load, "{}: {c:?}", c.name);
    }
    for engine in [EngineKind::Featherstone, EngineKind::Rapier] {
        let (arm, hold_end) = run_written_experiment(&out, engine);
        assert_eq!(arm.model.mimic_joints.len(), 1);
        assert_eq!(
            hold_end,
            vec![HoldEnd::Settled, HoldEnd::Settled],
            "{engine:?}"
        );
    }
}

/// What the URDF loader kept with a warning (here swapped limits, taken as `[-1, 1]`) reaches the
/// user twice: among `robot init`'s warnings (and so its README.md), and among the set-up warnings
/// of every run of the written experiment (summary.json and report.md carry `arm.warnings`). Before,
/// both dropped it and a run said nothing of the limits it used.
#[test]
fn the_urdfs_own_warnings_reach_init_and_every_run() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = write_urdf(
        dir.path(),
        "<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/><limit lower=\"1\" upper=\"-1\" effort=\"5\" velocity=\"1\"/></joint>\
         <joint name=\"j2\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>",
    );
    let swapped = |w: &String| w.contains("r.urdf") && w.contains("j1") && w.contains("lower");
    let mut plan = plan_robot(&urdf, &InitOptions::default()).unwrap();
    assert!(plan.warnings.iter().any(swapped), "{:?}", plan.warnings);
    let out = dir.path().join("r");
    write_robot_folder(&mut plan, &out, &[], false).unwrap();
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(readme.contains("taken as [-1, 1]"), "{readme}");
    let text = std::fs::read_to_string(out.join("experiment.toml")).unwrap();
    let mut spec = ExperimentSpec::parse(&text, "experiment.toml").unwrap();
    spec.spec_dir = out.clone();
    let arm = prepare(&spec, "experiment.toml").unwrap();
    assert!(arm.warnings.iter().any(swapped), "{:?}", arm.warnings);
    // The bundled UR5 loads without a warning, so its default run's summary.json is unchanged.
    let ur5 = plan_robot(Path::new("robots/ur5/robot.urdf"), &InitOptions::default()).unwrap();
    assert!(
        !ur5.warnings.iter().any(|w| w.contains("robot.urdf:")),
        "{:?}",
        ur5.warnings
    );
}
