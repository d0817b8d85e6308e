//! The `armsim` binary: paper and train, bad input, atomic output and determinism.

use std::path::Path;
use std::process::Command;

fn armsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_armsim"))
}

fn paper_toml() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/actuators/paper.toml"
    ))
    .unwrap()
}

fn train_with(dir: &Path, text: &str) -> (bool, String) {
    let file = dir.join("act.toml");
    std::fs::write(&file, text).unwrap();
    let out = armsim()
        .args(["train", "--actuator"])
        .arg(&file)
        .arg("--out")
        .arg(dir.join("w.json"))
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_actuator_files_name_the_file_and_field_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let good = paper_toml();
    let cases = [
        (
            good.replace("rotor_inertia = 1e-3", "rotor_inertia = -1e-3"),
            "drive.rotor_inertia",
        ),
        (
            good.replace("gear_ratio = 100.0", "gear_ratio = 0.0"),
            "drive.gear_ratio",
        ),
        (good.replace("[pd]", "bogus = 1\n[pd]"), "bogus"),
        (good.replace("link_inertia = 50.0", ""), "link_inertia"),
        (
            good.replace("scale = 1.0", "scale = -1.0"),
            "drive.friction.scale",
        ),
    ];
    for (text, field) in cases {
        let (ok, err) = train_with(dir.path(), &text);
        assert!(!ok, "accepted a bad file ({field})");
        assert!(err.contains("act.toml"), "no file name: {err}");
        assert!(err.contains(field), "no field {field}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!dir.path().join("w.json").exists());
    }
}

#[test]
fn paper_with_a_bad_actuator_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("act.toml");
    std::fs::write(
        &file,
        paper_toml().replace("gear_ratio = 100.0", "gear_ratio = 0.0"),
    )
    .unwrap();
    let out = armsim()
        .args(["paper", "--actuator"])
        .arg(&file)
        .arg("--out")
        .arg(dir.path().join("run"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("act.toml") && err.contains("drive.gear_ratio"),
        "{err}"
    );
    assert!(!dir.path().join("run").exists());
}

#[test]
fn train_writes_weights_that_load_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let text = paper_toml() + "\n[training]\nepochs = 3\n";
    let (ok, err) = train_with(dir.path(), &text);
    assert!(ok, "{err}");
    let path = dir.path().join("w.json");
    let w =
        armsim_control::TrainedWeights::from_json(&std::fs::read_to_string(&path).unwrap(), &path)
            .unwrap();
    assert_eq!(w.drive.gear_ratio, 100.0);
    assert_eq!(w.training.epochs, 3);
    let (ok, err) = train_with(dir.path(), &text);
    assert!(!ok && err.contains("--force"), "{err}");
}

#[test]
fn paper_is_bit_identical_across_thread_counts_and_keeps_existing_results() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, threads: &str, force: bool| {
        let mut c = armsim();
        c.env("RAYON_NUM_THREADS", threads)
            .args(["paper", "--seed", "1", "--out"])
            .arg(dir.path().join(name));
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    let a = run("one", "1", false);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let b = run("two", "2", false);
    assert!(b.status.success());
    let read = |n: &str| std::fs::read(dir.path().join(n).join("results.json")).unwrap();
    assert_eq!(read("one"), read("two"));
    for f in [
        "report.md",
        "fig2_friction.png",
        "fig5_patterns.png",
        "fig8_tracking.png",
        "fig9_fuzzy.png",
        "gain_sweep.png",
        "csv/rigid/nn_nominal_pos.csv",
        "csv/elastic_k1e5/fuzzy_neg.csv",
    ] {
        assert!(dir.path().join("one").join(f).is_file(), "{f} missing");
    }
    // An existing directory is refused without --force and left as it was.
    std::fs::write(dir.path().join("one/marker"), "keep").unwrap();
    let c = run("one", "2", false);
    assert!(!c.status.success());
    assert!(String::from_utf8_lossy(&c.stderr).contains("--force"));
    assert!(dir.path().join("one/marker").exists());
    // No staging directory is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty());
}

fn repo(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

#[test]
fn inspect_prints_the_tree_and_json() {
    let out = armsim()
        .arg("inspect")
        .arg(repo("robots/puma560/robot.urdf"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("6 DOF") && text.contains("joint6") && text.contains("triangle inequality"),
        "{text}"
    );
    let out = armsim()
        .arg("inspect")
        .arg(repo("robots/ur5/robot.urdf"))
        .arg("--json")
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["dof"], 6);
    assert_eq!(v["joints"][1]["name"], "shoulder_lift_joint");
}

#[test]
fn inspect_of_a_broken_urdf_is_one_clear_line() {
    let out = armsim()
        .arg("inspect")
        .arg(repo("crates/armsim-model/tests/broken/bad_float.urdf"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad_float.urdf:5:") && err.contains("<origin>"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
}

/// `armsim dynamics` honours `joint_names` order: reversing the names and the vectors gives the
/// same physics, reversed.
#[test]
fn dynamics_honours_joint_order_and_gravity() {
    let dir = tempfile::tempdir().unwrap();
    let names = [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ];
    let q = [0.1, -0.8, 0.9, -0.3, 0.5, 0.2];
    let qd = [0.2, 0.1, -0.4, 0.3, 0.0, 0.1];
    let write = |file: &str, names: &[&str], q: &[f64], qd: &[f64]| {
        let v = serde_json::json!({"joint_names": names, "states": [{"q": q, "qd": qd, "qdd": vec![0.0; 6], "tau": vec![1.0; 6]}]});
        let p = dir.path().join(file);
        std::fs::write(&p, v.to_string()).unwrap();
        p
    };
    let run = |states: &Path, extra: &[&str]| {
        let out = armsim()
            .arg("dynamics")
            .arg(repo("robots/ur5/robot.urdf"))
            .arg("--states")
            .arg(states)
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let a = run(&write("a.json", &names, &q, &qd), &[]);
    let rev = |v: &[f64]| v.iter().rev().copied().collect::<Vec<_>>();
    let rnames: Vec<&str> = names.iter().rev().copied().collect();
    let b = run(&write("b.json", &rnames, &rev(&q), &rev(&qd)), &[]);
    let ga: Vec<f64> = serde_json::from_value(a["states"][0]["rnea"].clone()).unwrap();
    let gb: Vec<f64> = serde_json::from_value(b["states"][0]["rnea"].clone()).unwrap();
    for i in 0..6 {
        assert!((ga[i] - gb[5 - i]).abs() < 1e-12);
    }
    assert_eq!(a["ee_frame"], "tool0");
    assert_eq!(a["states"][0]["ee_jacobian"].as_array().unwrap().len(), 6);
    // No gravity: the gravity torques vanish.
    let c = run(&write("c.json", &names, &q, &qd), &["--gravity", "0,0,0"]);
    let gc: Vec<f64> = serde_json::from_value(c["states"][0]["gravity"].clone()).unwrap();
    assert!(gc.iter().all(|x| x.abs() < 1e-15));
    // A wrong length is a clear error.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, r#"{"states": [{"q": [0, 0]}]}"#).unwrap();
    let out = armsim()
        .arg("dynamics")
        .arg(repo("robots/ur5/robot.urdf"))
        .arg("--states")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("states[0].q") && err.contains("expected 6"),
        "{err}"
    );
}

/// The README's main command: `armsim run` on the default experiment (the real-speed cycle, rapier), end to end.
#[test]
fn run_writes_the_default_experiment_and_keeps_existing_results() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("armsim-cli-cache");
    let go = |force: bool| {
        let mut c = armsim();
        c.current_dir(repo(""))
            .env("ARMSIM_CACHE", &cache)
            .arg("run")
            .arg("--out")
            .arg(&out);
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    let a = go(false);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    for f in [
        "spec.toml",
        "summary.json",
        "report.md",
        "tracking_error.png",
        "end_effector_error.png",
        "ess_and_gain.png",
        "torques.png",
        "csv/nn_fuzzy/rep10.csv",
        "video.mp4",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["engine"], "rapier");
    assert_eq!(s["complete"], true);
    let kinds: Vec<&str> = s["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        [
            "targets",
            "cartesian",
            "cartesian",
            "waypoints",
            "cartesian",
            "targets"
        ]
    );
    // The end effector's error during every segment's motion: lower with the compensation.
    for g in s["segments"].as_array().unwrap() {
        let (none, fuzzy) = (
            g["end_effector_rms_mm"]["none"].as_f64().unwrap(),
            g["end_effector_rms_mm"]["nn_fuzzy"].as_f64().unwrap(),
        );
        assert!(fuzzy < none, "{g}");
    }
    // Every joint the cycle moves tracks at least twice as well in motion with the compensation.
    for j in s["joints"].as_array().unwrap() {
        if j["drive"]["peak_rotor_speed"].as_f64().unwrap() < 1.0 {
            continue; // wrist_2 is held still by the path (README: why the network moves it)
        }
        let rms = |m: &str| j["motion_rms_error_deg"][m].as_f64().unwrap();
        assert!(rms("nn_fuzzy") * 2.0 < rms("none"), "{j}");
    }
    // The resolved spec parses back to the same experiment.
    let spec = std::fs::read_to_string(out.join("spec.toml")).unwrap();
    armsim_arm::spec::ExperimentSpec::parse(&spec, "spec.toml").unwrap();
    // Not overwritten without --force.
    let b = go(false);
    assert!(!b.status.success() && String::from_utf8_lossy(&b.stderr).contains("--force"));
}

fn snapshot_err(args: &[&str], env: Option<(&str, &str)>) -> String {
    let dir = tempfile::tempdir().unwrap();
    let mut c = armsim();
    c.current_dir(repo("")).arg("snapshot").args(args);
    c.arg("--out").arg(dir.path().join("p.png"));
    if let Some((k, v)) = env {
        c.env(k, v);
    }
    let out = c.output().unwrap();
    assert!(!out.status.success(), "accepted {args:?}");
    assert!(!dir.path().join("p.png").exists());
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn snapshot_refuses_bad_options_before_any_work_and_names_them() {
    for (args, want) in [
        (&["--size", "640"][..], "--size"),
        (&["--size", "8x8"][..], "--size"),
        (&["--size", "axb"][..], "--size"),
        (&["--fov", "0"][..], "--fov"),
        (&["--elevation", "120"][..], "--elevation"),
        (&["--distance", "-2"][..], "--distance"),
        (&["--eye", "0,0,1", "--azimuth", "10"][..], "--eye"),
        (&["--q", "elbow=0.3"][..], "no joint `elbow`"),
        (&["--q", "elbow_joint=abc"][..], "NAME=RADIANS"),
    ] {
        let e = snapshot_err(args, None);
        assert!(e.contains(want), "{args:?}: {e}");
    }
    // No adapter on the asked backend: the error lists what was tried and the fix.
    let e = snapshot_err(&[], Some(("WGPU_BACKEND", "dx12")));
    assert!(
        e.contains("no graphics adapter")
            && e.contains("DX12")
            && e.contains("mesa-vulkan-drivers"),
        "{e}"
    );
    let e = snapshot_err(&[], Some(("WGPU_BACKEND", "opengl2")));
    assert!(e.contains("WGPU_BACKEND") && e.contains("opengl2"), "{e}");
}

#[test]
fn snapshot_writes_a_png_and_keeps_it_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("pose.png");
    let go = |force: bool| {
        let mut c = armsim();
        c.current_dir(repo(""))
            .args(["snapshot", "robots/puma560/robot.urdf", "--size", "200x150"])
            .args(["--q", "joint2=-0.5", "--azimuth", "-30", "--out"])
            .arg(&png);
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    let a = go(false);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    // Width and height from the IHDR chunk.
    assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 200);
    assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 150);
    let b = go(false);
    assert!(!b.status.success() && String::from_utf8_lossy(&b.stderr).contains("--force"));
    assert_eq!(std::fs::read(&png).unwrap(), bytes);
    assert!(go(true).status.success());
}

/// A robot with a massless moving leaf (a gripper's finger without `<inertial>`) is drawn, with a
/// warning naming the link, where `armsim inspect` (a model for dynamics) refuses it.
#[test]
fn snapshot_draws_a_robot_that_could_not_be_simulated_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = repo("crates/armsim-model/tests/broken/massless_moving_link.urdf");
    let png = dir.path().join("r.png");
    let out = armsim()
        .args(["snapshot", "--size", "64x48", "--out"])
        .arg(&png)
        .arg(&urdf)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("<link name=\"arm\">") && stderr.contains("could not be simulated"),
        "{stderr}"
    );
    assert!(png.is_file());
    let out = armsim().args(["inspect"]).arg(&urdf).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("have mass"));
}

#[test]
fn render_refuses_bad_options_and_renders_a_recorded_run() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let csv = run.join("csv/nn/rep01.csv");
    std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
    let joints = [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ];
    use armsim_output::recording::{Column, TIME};
    let mut text = String::from(TIME);
    for j in joints {
        text += &format!(",{}", Column::LinkAngle.name(j));
    }
    text.push('\n');
    for k in 0..=100 {
        text += &format!("{}", k as f64 * 0.01);
        for (i, _) in joints.iter().enumerate() {
            text += &format!(",{}", if i == 0 { k as f64 * 0.01 } else { -0.5 });
        }
        text.push('\n');
    }
    std::fs::write(&csv, text).unwrap();
    let render = |extra: &[&str]| {
        armsim()
            .current_dir(repo(""))
            .arg("render")
            .arg(&run)
            .args(["--urdf", "robots/ur5/robot.urdf"])
            .args(if extra.contains(&"--mode") {
                &[][..]
            } else {
                &["--mode", "nn"][..]
            })
            .args(extra)
            .output()
            .unwrap()
    };
    for (args, want) in [
        (&["--fps", "0"][..], "--fps"),
        (&["--fps", "nan"][..], "--fps"),
        (&["--size", "641x480"][..], "even"),
        (&["--fov", "200"][..], "--fov"),
        (&["--encoder", "x264"][..], "--encoder"),
        (&["--repetition", "4"][..], "no repetition 4"),
        (&["--mode", "none"][..], "no mode `none`"),
    ] {
        let out = render(args);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && e.contains(want), "{args:?}: {e}");
        assert!(!run.join("video.mp4").exists());
    }
    let out = render(&["--size", "128x96", "--fps", "20"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mp4 = std::fs::read(run.join("video.mp4")).unwrap();
    assert_eq!(&mp4[4..8], b"ftyp");
    // 1 s at 20 fps.
    assert!(String::from_utf8_lossy(&out.stdout).contains("20 frames"));
    let again = render(&["--size", "128x96"]);
    assert!(!again.status.success());
    assert_eq!(std::fs::read(run.join("video.mp4")).unwrap(), mp4);
}

/// A run that asks for a video on a machine with no adapter stops before any work and writes
/// nothing.
#[test]
fn run_without_an_adapter_stops_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = armsim()
        .current_dir(repo(""))
        .env("WGPU_BACKEND", "dx12")
        .args(["run", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        e.contains("outputs.video = true") && e.contains("no graphics adapter"),
        "{e}"
    );
    assert!(!out.exists());
}

/// A spec's `file` segment is read beside the spec, not from the current directory; a missing one
/// is refused before any work, naming the path, and writes nothing.
#[test]
fn run_reads_a_recorded_path_beside_its_spec() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("t_s,shoulder_pan_joint\n");
    for i in 0..=20 {
        let x = i as f64 / 20.0;
        csv.push_str(&format!("{},{}\n", x, 0.2 * x * x * (3.0 - 2.0 * x)));
    }
    std::fs::write(dir.path().join("path.csv"), csv).unwrap();
    let spec = format!(
        r#"
robot = "{}"
engine = "featherstone"
modes = ["none"]
repetitions = 1
[trajectory]
home = {{ shoulder_lift_joint = -1.5708, elbow_joint = 1.5708, wrist_1_joint = -1.5708, wrist_2_joint = -1.5708 }}
[[trajectory.segments]]
hold = 0.5
file = "path.csv"
[outputs]
csv = false
plots = false
"#,
        repo("robots/ur5").display()
    );
    std::fs::write(dir.path().join("spec.toml"), &spec).unwrap();
    let out = dir.path().join("run");
    let go = |spec_file: &str, out: &Path| {
        armsim()
            .current_dir(repo(""))
            .arg("run")
            .arg(dir.path().join(spec_file))
            .arg("--out")
            .arg(out)
            .output()
            .unwrap()
    };
    let a = go("spec.toml", &out);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["segments"][0]["kind"], "file");
    assert!((s["segments"][0]["motion_end_s"].as_f64().unwrap() - 1.2).abs() < 1e-9);
    std::fs::write(
        dir.path().join("missing.toml"),
        spec.replace("path.csv", "nowhere.csv"),
    )
    .unwrap();
    let out2 = dir.path().join("run2");
    let b = go("missing.toml", &out2);
    let err = String::from_utf8_lossy(&b.stderr);
    assert!(!b.status.success() && err.contains("nowhere.csv"), "{err}");
    assert!(!out2.exists());
}

/// `armsim robot init` writes a robot folder and `robot check` passes it (exit 0); a second init
/// without `--force` is refused and keeps the folder; a drive made too weak for its load makes
/// `robot check` exit non-zero naming the joint.
#[test]
fn robot_init_and_check_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gripper");
    let init = || {
        armsim()
            .args(["robot", "init"])
            .arg(repo("tests/fixtures/gripper_arm/robot.urdf"))
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap()
    };
    let a = init();
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let stdout = String::from_utf8_lossy(&a.stdout);
    assert!(stdout.contains("2 drives, 2 locked"), "{stdout}");
    let check = || {
        armsim()
            .args(["robot", "check"])
            .arg(&out)
            .output()
            .unwrap()
    };
    let c = check();
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    // The catalogue stiffness is kept (issue 29): the shoulder's mode, 1412 rad/s, takes the
    // experiment to 3 steps a control period, and `robot check` checks at that step.
    let experiment = std::fs::read_to_string(out.join("experiment.toml")).unwrap();
    assert!(experiment.contains("physics_dt = 3.333"), "{experiment}");
    let checked = String::from_utf8_lossy(&c.stdout);
    assert!(checked.contains("physics step 0.333"), "{checked}");
    let before = std::fs::read(out.join("actuators.toml")).unwrap();
    let again = init();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("already exists"));
    assert_eq!(std::fs::read(out.join("actuators.toml")).unwrap(), before);
    // The elbow carries ~3 N·m at the link: 0.03 N·m at the rotor plus friction; 0.01 cannot.
    let text = String::from_utf8(before).unwrap();
    let (head, tail) = text.split_once("[joints.elbow]").unwrap();
    let tail = tail
        .lines()
        .map(|l| {
            if l.starts_with("torque_limit") {
                "torque_limit = 0.01".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(
        out.join("actuators.toml"),
        format!("{head}[joints.elbow]{tail}\n"),
    )
    .unwrap();
    let c = check();
    assert!(!c.status.success());
    let err = String::from_utf8_lossy(&c.stderr);
    assert!(
        err.contains("elbow") && err.contains("cannot hold"),
        "{err}"
    );
}

/// The private runtime folder armsim makes when `XDG_RUNTIME_DIR` is unset is gone after it exits,
/// whether by success, an error, `--version` or a bad argument (the parser exits before it is
/// made); and a start removes the empty folders of armsim processes that are gone (killed), keeping
/// a live process's and a non-empty one.
#[test]
fn runtime_folders_do_not_pile_up() {
    let tmp = tempfile::tempdir().unwrap();
    let folders = || {
        let mut v: Vec<String> = std::fs::read_dir(tmp.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with("armsim-runtime-"))
            .collect();
        v.sort();
        v
    };
    let run = |args: &[&str]| {
        armsim()
            .args(args)
            .env("TMPDIR", tmp.path())
            .env_remove("XDG_RUNTIME_DIR")
            .output()
            .unwrap()
    };
    for args in [
        &["--version"][..],
        &["--no-such-flag"],
        &["render", "/no/such/run"],
        &["inspect"],
    ] {
        run(args);
        assert_eq!(folders(), Vec::<String>::new(), "after armsim {args:?}");
    }
    // PIDs above the kernel's largest (2^22) belong to no process.
    let live = format!("armsim-runtime-{}", std::process::id());
    for name in [
        "armsim-runtime-4294967295",
        "armsim-runtime-4294967294",
        &live,
    ] {
        std::fs::create_dir(tmp.path().join(name)).unwrap();
    }
    std::fs::write(tmp.path().join("armsim-runtime-4294967294/keep"), b"x").unwrap();
    run(&["--version"]);
    let after_parse = folders();
    assert_eq!(
        after_parse.len(),
        3,
        "the parser exits before the sweep: {after_parse:?}"
    );
    let urdf = repo("robots/ur5/robot.urdf");
    assert!(run(&["inspect", urdf.to_str().unwrap()]).status.success());
    let mut want = vec!["armsim-runtime-4294967294".to_string(), live];
    want.sort();
    assert_eq!(folders(), want);
}

/// `armsim drive` (issue 29) draws the catalogue elbow: the PNG and the CSV with every curve, the
/// CSV's twist-torque loop carrying the catalogue's T1 at its first segment's end; a second run is
/// refused without `--force` and leaves the folder as it was.
#[test]
fn drive_draws_a_drive_and_keeps_it_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("drive");
    let run = || {
        armsim()
            .args(["drive"])
            .arg(repo("robots/ur5"))
            .arg("--actuators")
            .arg(repo("assets/drives/ur5_catalogue.toml"))
            .args(["--joint", "elbow_joint", "--out"])
            .arg(&out)
            .output()
            .unwrap()
    };
    let a = run();
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let png = std::fs::read(out.join("elbow_joint.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let csv = std::fs::read_to_string(out.join("elbow_joint.csv")).unwrap();
    for curve in [
        "twist_torque",
        "kinematic_error",
        "friction_gomes_rosa",
        "friction_stribeck",
        "lugre_lag",
    ] {
        assert!(csv.lines().any(|l| l.starts_with(curve)), "{curve}");
    }
    let peak = csv
        .lines()
        .filter(|l| l.starts_with("twist_torque,"))
        .filter_map(|l| l.split(',').nth(2)?.parse::<f64>().ok())
        .fold(0.0f64, |m, t| m.max(t.abs()));
    assert!(peak > 108.0, "the loop reaches past T2: {peak} N·m");
    let before = std::fs::read(out.join("elbow_joint.csv")).unwrap();
    let again = run();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("already exists"));
    assert_eq!(std::fs::read(out.join("elbow_joint.csv")).unwrap(), before);
}

/// `armsim identify --method locked` (issue 29) on a rehearsed test gives the table back: the
/// written compliance parses, with K1 within 10% of the synthesized drive's.
#[test]
fn identify_locked_round_trips_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("drive.toml");
    std::fs::write(
        &table,
        "stiffness = [6.7e4, 1.1e5, 1.2e5]\nlimit_torques = [29.0, 108.0]\nhysteresis = 2.9e-4\nlost_motion = 1.45e-4\n",
    )
    .unwrap();
    let log = dir.path().join("locked.csv");
    let synth = armsim()
        .args(["identify", "--synthesize"])
        .arg(&table)
        .args(["--method", "locked", "--torque-noise", "0.003", "--out"])
        .arg(&log)
        .output()
        .unwrap();
    assert!(
        synth.status.success(),
        "{}",
        String::from_utf8_lossy(&synth.stderr)
    );
    let out = dir.path().join("fit.toml");
    let fit = armsim()
        .args(["identify"])
        .arg(&log)
        .args(["--method", "locked", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        fit.status.success(),
        "{}",
        String::from_utf8_lossy(&fit.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let found: toml::Table = text.parse().unwrap();
    let k1 = found["stiffness"].as_array().unwrap()[0]
        .as_float()
        .unwrap();
    assert!((k1 - 6.7e4).abs() < 0.1 * 6.7e4, "{text}");
}

/// `armsim bench render` reports the robot's share of the frame, measured against the closed
/// form: a 0.2 m box's top face seen straight down from 1.3 m above it with a 40° vertical field
/// of view covers 0.2² / (h·w) of the frame, h = 2·1.3·tan 20° = 0.946 m and w = h·4/3, i.e.
/// 3.35%; at 320×240 the face is s = 50.7 px on a side, whose pixel centres number ⌊s⌋ or ⌈s⌉
/// per side, so the count is within (1 ± 1/s)² of the area: ±4%. A bad look key, size or camera is refused before
/// any work, naming the option.
#[test]
fn bench_render_measures_the_robots_share_of_the_frame() {
    let urdf = repo("tests/fixtures/box.urdf");
    let bench = |extra: &[&str]| {
        armsim()
            .args(["bench", "render"])
            .arg(&urdf)
            .args(["--frames", "3", "--sizes", "320x240", "--eye=0,0,1.5"])
            .args(["--target", "0,0,0.2", "--fov", "40"])
            .args(extra)
            .output()
            .unwrap()
    };
    let out = bench(&["--looks", "cheapest,mujoco", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let fraction = v["sizes"][0]["robot_pixel_fraction"].as_f64().unwrap();
    let h = 2.0 * 1.3 * 20f64.to_radians().tan();
    let expected = 0.04 / (h * h * 4.0 / 3.0);
    assert!(
        (fraction / expected - 1.0).abs() < 0.04,
        "{fraction} against {expected}"
    );
    let keys: Vec<&str> = v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["key"].as_str().unwrap())
        .collect();
    assert_eq!(keys, ["cheapest", "mujoco"]);
    assert!(v["cases"][0]["render_fps"].as_f64().unwrap() > 0.0);
    for (extra, want) in [
        (&["--looks", "fancy"][..], "--looks: `fancy`"),
        (&["--sizes", "320"][..], "--sizes"),
        (&["--fov", "0"][..], "--fov"),
    ] {
        let out = bench(extra);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && e.contains(want), "{extra:?}: {e}");
    }
}

/// `armsim bench sim`'s real-time factor is the simulated time it stepped over the wall time, so
/// it equals its steps per second times the 1 ms physics step: the two differ only by the rounding
/// of a division and two multiplications (about 1e-16 relative; 1e-12 is a margin). The default
/// cycle's holds run past their nominal length until they settle, and a factor taken from the
/// nominal length (as it once was) is about half the true one.
#[test]
fn bench_sim_reports_the_time_it_stepped() {
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("armsim-cli-cache");
    let out = armsim()
        .current_dir(repo(""))
        .env("ARMSIM_CACHE", &cache)
        .args(["bench", "sim", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for case in [
        "rapier",
        "rapier_no_compensation",
        "featherstone",
        "featherstone_no_compensation",
    ] {
        let steps = v[case]["steps_per_s"].as_f64().unwrap();
        let rtf = v[case]["real_time_factor"].as_f64().unwrap();
        assert!(steps > 0.0, "{case}: {v}");
        assert!((rtf / (steps * 1e-3) - 1.0).abs() < 1e-12, "{case}: {v}");
    }
}
