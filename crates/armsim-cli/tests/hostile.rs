//! Every input safe, round two (issue 26): each CLI subcommand given a minimal bad input of each
//! class (unbounded work or memory, a path out of its folder, a huge but finite number, litter)
//! exits non-zero, names the flag, field or file and what was expected, and leaves its folder as it
//! was: no manifest, no partial file, no empty parent folder.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn armsim(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_armsim"));
    c.current_dir(dir).env("ARMSIM_CACHE", cache());
    c
}

fn cache() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("armsim-net-cache")
}

fn repo(p: &str) -> PathBuf {
    std::fs::canonicalize(Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)).unwrap()
}

/// Every file and folder under `dir` with its size: what a refusal must leave unchanged.
fn listing(dir: &Path) -> BTreeMap<PathBuf, u64> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let meta = e.metadata().unwrap();
            let rel = e.path().strip_prefix(dir).unwrap().to_path_buf();
            if meta.is_dir() {
                stack.push(e.path());
                out.insert(rel, 0);
            } else {
                out.insert(rel, meta.len());
            }
        }
    }
    out
}

/// Runs `args` in `dir` and checks the refusal: a failing exit, every one of `expect` in the
/// message, no panic, and `dir` unchanged.
fn refused(dir: &Path, args: &[&str], expect: &[&str]) -> String {
    let before = listing(dir);
    let out = armsim(dir).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "accepted {args:?}: {err}");
    for e in expect {
        assert!(err.contains(e), "{args:?}: no `{e}` in: {err}");
    }
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(err.len() < 2000, "{args:?}: an unbounded message: {err}");
    assert_eq!(before, listing(dir), "{args:?} changed its folder");
    err
}

/// Runs `args` in `dir`, which must succeed; returns its stderr.
fn succeeds(dir: &Path, args: &[&str]) -> String {
    let out = armsim(dir).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{args:?}: {err}");
    err
}

/// A tenth of a second of the UR5 holding still, PD alone, Featherstone: a run folder to render.
fn small_spec(robot: &Path, extra: &str) -> String {
    format!(
        r#"robot = "{}"
engine = "featherstone"
modes = ["none"]
repetitions = 1
{extra}
[trajectory]
rest = 0.05
[[trajectory.segments]]
duration = 0.1
hold = 0.3
targets = {{ shoulder_pan_joint = 0.001 }}
[outputs]
video = false
plots = false
"#,
        robot.display()
    )
}

#[test]
fn run_and_render_refuse_absurd_numbers_and_unbounded_work() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let robot = repo("robots/ur5");
    // Huge but finite numbers, each refused with its key and a short number.
    for (extra, key) in [
        ("damping_ratio = 1e300", "damping_ratio"),
        ("stiffness_scale = 1e-300", "stiffness_scale"),
        ("seed = -1", "`seed`"),
    ] {
        std::fs::write(d.join("bad.toml"), small_spec(&robot, extra)).unwrap();
        let err = refused(d, &["run", "bad.toml", "--out", "a/b/c"], &[key]);
        assert!(!err.contains("0000000000"), "{err}");
        std::fs::remove_file(d.join("bad.toml")).unwrap();
    }
    // A file segment on a device is refused before it is read.
    let spec = small_spec(&robot, "").replace(
        "duration = 0.1\nhold = 0.3\ntargets = { shoulder_pan_joint = 0.001 }",
        "hold = 0.3\nfile = \"/dev/zero\"",
    );
    std::fs::write(d.join("dev.toml"), spec).unwrap();
    refused(
        d,
        &["run", "dev.toml", "--out", "a/b/c"],
        &["/dev/zero", "not a regular file"],
    );
    std::fs::remove_file(d.join("dev.toml")).unwrap();
    // A JSON file as the spec is said to be one, whatever its name.
    for name in ["w.json", "w.toml"] {
        std::fs::write(d.join(name), b"{\"format\": \"armsim-friction-net/1\"}").unwrap();
        refused(
            d,
            &["run", name, "--out", "a/b/c"],
            &[name, "line 1", "a JSON document", "expected TOML"],
        );
        std::fs::remove_file(d.join(name)).unwrap();
    }

    // A real run to render.
    std::fs::write(d.join("ok.toml"), small_spec(&robot, "")).unwrap();
    succeeds(d, &["run", "ok.toml", "--out", "run"]);
    let summary = std::fs::read_to_string(d.join("run/summary.json")).unwrap();
    assert!(!summary.contains("\"warnings\""), "{summary}");
    // A set-up warning (a step too coarse for the drives' torsion modes) is kept with the results.
    std::fs::write(
        d.join("coarse.toml"),
        // plots on: report.md is written with the plots.
        small_spec(&robot, "physics_dt = 0.005\ncontrol_period = 0.005")
            .replace("plots = false", "plots = true"),
    )
    .unwrap();
    let err = succeeds(d, &["run", "coarse.toml", "--out", "coarse"]);
    assert!(err.contains("not resolved"), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("coarse/summary.json")).unwrap())
            .unwrap();
    let warnings = summary["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("not resolved")),
        "{warnings:?}"
    );
    let report = std::fs::read_to_string(d.join("coarse/report.md")).unwrap();
    assert!(
        report.contains("**Set-up warnings**") && report.contains("not resolved"),
        "{report}"
    );
    // render takes a run folder: a file (a spec, a URDF) and a missing folder are said to be so.
    refused(
        d,
        &["render", "ok.toml"],
        &["ok.toml", "a file", "run folder", "armsim snapshot"],
    );
    refused(d, &["render", "nowhere"], &["nowhere", "no such folder"]);
    refused(
        d,
        &["render", "run", "--mode", "none", "--speed", "1e-9"],
        &["--speed", "ceiling of 1e5"],
    );
    refused(
        d,
        &["render", "run", "--mode", "none", "--size", "8192x8192"],
        &["--size", "H.264"],
    );
    refused(
        d,
        &["render", "run", "--mode", "../../x"],
        &["--mode", "path separator"],
    );
    // A recording whose last row is at t = 1e9 s asks for 3e10 frames at the default speed.
    let csv = d.join("run/csv/none/rep01.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let last = text.lines().last().unwrap();
    let (_, rest) = last.split_once(',').unwrap();
    std::fs::write(&csv, format!("{text}1000000000.0000,{rest}\n")).unwrap();
    refused(
        d,
        &["render", "run", "--mode", "none"],
        &["video frames", "3.0000e10", "ceiling of 1e5"],
    );
    // A huge number echoed back is short, whichever command checks it.
    let urdf = repo("robots/ur5/robot.urdf");
    let urdf = urdf.to_str().unwrap();
    let err = refused(
        d,
        &["snapshot", urdf, "--fov", "1e300", "--out", "s.png"],
        &["--fov", "1e300"],
    );
    assert!(!err.contains("0000000000"), "{err}");
    // Huge but finite camera numbers and poses, each with its range.
    for (flag, value, says) in [
        ("--azimuth", "1e300", "3600"),
        ("--distance", "1e300", "100000"),
        ("--distance", "1e-300", "0.001"),
        ("--fov", "1e-9", "0.1"),
        ("--target", "1e300,0,0", "100000"),
        ("--eye", "1e300,0,0", "100000"),
        ("--q", "shoulder_pan_joint=1e300", "1000"),
    ] {
        refused(
            d,
            &["snapshot", urdf, flag, value, "--out", "s.png"],
            &[flag, says],
        );
    }
    refused(
        d,
        &[
            "snapshot",
            urdf,
            "--eye",
            "1,1,1",
            "--target",
            "1,1,1.0000001",
            "--out",
            "s.png",
        ],
        &["--eye", "from the target"],
    );
}

#[test]
fn identify_reads_only_what_it_can_bound() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let paper = repo("assets/actuators/paper.toml");
    let paper = paper.to_str().unwrap();
    refused(
        d,
        &["identify", "/dev/zero"],
        &["/dev/zero", "not a regular file"],
    );
    // A megabyte of NUL bytes is refused at its first byte.
    std::fs::write(d.join("nul.csv"), vec![0u8; 1 << 20]).unwrap();
    refused(d, &["identify", "nul.csv"], &["nul.csv", "NUL byte"]);
    // A line longer than the ceiling is refused without reading the rest.
    std::fs::write(d.join("long.csv"), vec![b'a'; 2 << 20]).unwrap();
    refused(
        d,
        &["identify", "long.csv"],
        &["long.csv", "longer than the ceiling"],
    );
    refused(
        d,
        &[
            "identify",
            "--synthesize",
            paper,
            "--high-speed-levels",
            "1000000",
            "--out",
            "s.csv",
        ],
        &["--synthesize", "ceiling of 5e7"],
    );
    // A real log for the window and report checks.
    succeeds(d, &["identify", "--synthesize", paper, "--out", "log.csv"]);
    refused(
        d,
        &[
            "identify", "log.csv", "--method", "dynamic", "--drive", paper, "--window", "1e6",
        ],
        &["--window", "at most 3600 s"],
    );
    refused(
        d,
        &[
            "identify", "log.csv", "--method", "dynamic", "--drive", paper, "--window", "3000",
        ],
        &["--window", "longer than the log"],
    );
    std::fs::write(d.join("report"), b"a file").unwrap();
    refused(
        d,
        &["identify", "log.csv", "--report", "report"],
        &["--report", "a file"],
    );
}

#[test]
fn sweep_refusals_leave_no_manifest_and_bound_the_manifest() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let robot = repo("robots/ur5");
    let base = small_spec(&robot, "");
    std::fs::write(
        d.join("s.toml"),
        format!("{base}[sweep]\n[[sweep.axes]]\nparameter = \"seed\"\nvalues = [1, 2]\n"),
    )
    .unwrap();
    refused(d, &["sweep", "s.toml", "--threads", "0"], &["--threads"]);
    std::fs::write(
        d.join("big.toml"),
        format!(
            "{base}[sweep]\n[[sweep.axes]]\nparameter = \"seed\"\nvalues = [1, 9007199254740993]\n"
        ),
    )
    .unwrap();
    refused(
        d,
        &["sweep", "plan", "big.toml", "--shards", "1", "--out", "p"],
        &["big.toml", "2^53"],
    );
    // A manifest that claims 10^15 shards is refused, not listed.
    succeeds(
        d,
        &["sweep", "plan", "s.toml", "--shards", "1", "--out", "p"],
    );
    let path = d.join("p/manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    m["shards"] = serde_json::json!(1_000_000_000_000_000u64);
    std::fs::write(&path, serde_json::to_string(&m).unwrap()).unwrap();
    refused(
        d,
        &["sweep", "status", "p"],
        &["manifest.json", "`shards` = 1000000000000000"],
    );
}

#[test]
fn robot_init_keeps_every_folder_and_name_inside() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let urdf = std::fs::read_to_string(repo("robots/ur5/robot.urdf")).unwrap();
    let name_start = urdf.find("<robot name=\"").unwrap() + "<robot name=\"".len();
    let name_end = name_start + urdf[name_start..].find('"').unwrap();
    std::fs::create_dir(d.join("u")).unwrap();
    for (name, folder) in [("../ESCAPED", "_ESCAPED"), ("/abs/olute", "_abs_olute")] {
        let text = format!(
            "{}{name}{}",
            &urdf[..name_start],
            &urdf[name_end..].replace("shoulder_pan_joint", "arm/shoulder")
        );
        std::fs::write(d.join("u/r.urdf"), text).unwrap();
        succeeds(&d.join("u"), &["robot", "init", "r.urdf"]);
        // Written inside the current folder, under a plain name, and the joint named `arm/shoulder`
        // round-trips through the TOML it wrote (robot init checks its own experiment).
        let written = d.join("u").join(folder);
        assert!(written.join("experiment.toml").is_file(), "{name}");
        let exp = std::fs::read_to_string(written.join("experiment.toml")).unwrap();
        assert!(exp.contains("\"arm/shoulder\" = "), "{exp}");
        assert!(!d.join("ESCAPED").exists() && !Path::new("/abs/olute").exists());
        std::fs::remove_dir_all(written).unwrap();
    }
    // A name that leaves nothing to name a folder by is refused, asking for --out.
    let text = format!("{}..{}", &urdf[..name_start], &urdf[name_end..]);
    std::fs::write(d.join("u/dots.urdf"), text).unwrap();
    refused(
        &d.join("u"),
        &["robot", "init", "dots.urdf"],
        &["the robot's name `..`", "--out"],
    );
    refused(
        d,
        &[
            "robot",
            "init",
            "u/r.urdf",
            "--gear-ratio",
            "1e300",
            "--out",
            "g",
        ],
        &["--gear-ratio 1e300", "from 1 to 10000"],
    );
    refused(
        d,
        &["robot", "init", "u/r.urdf", "--out", "u", "--force"],
        &["--out u", "the URDF's own folder"],
    );
    // A URDF that is not there is named as the command's argument, not as a spec's `robot`.
    let err = refused(
        d,
        &["robot", "init", "u/missing.urdf", "--out", "m"],
        &["u/missing.urdf: no such file or folder: expected a URDF"],
    );
    assert!(!err.contains("`robot`"), "{err}");
}

/// Polls until `done` holds (at most a minute).
fn wait_for(mut done: impl FnMut() -> bool) {
    let start = std::time::Instant::now();
    while !done() {
        assert!(
            start.elapsed().as_secs() < 60,
            "timed out waiting for the child"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

fn point_files(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("points"))
        .map(|d| d.filter_map(|e| e.ok()).count())
        .unwrap_or(0)
}

#[test]
fn a_sweep_killed_mid_run_resumes_to_the_uninterrupted_result_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let robot = repo("robots/ur5");
    // Six points of PD alone, each a few tenths of a second of work.
    let spec = small_spec(&robot, "").replace("hold = 0.3", "hold = 20.0");
    std::fs::write(
        d.join("s.toml"),
        format!("{spec}[sweep]\n[[sweep.axes]]\nparameter = \"friction_variation\"\njoints = [\"shoulder_pan_joint\"]\nvalues = [0.8, 0.9, 1.0, 1.1, 1.2, 1.3]\n"),
    )
    .unwrap();
    let sweep = |out: &str| succeeds(d, &["sweep", "s.toml", "--threads", "1", "--out", out]);
    sweep("full");
    let mut child = armsim(d)
        .args(["sweep", "s.toml", "--threads", "1", "--out", "cut"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    wait_for(|| point_files(&d.join("cut")) >= 1);
    child.kill().unwrap(); // SIGKILL: no handler runs
    child.wait().unwrap();
    let before = point_files(&d.join("cut"));
    assert!(before < 6, "every point had finished before the kill");
    assert!(!d.join("cut/results.jsonl").exists());
    sweep("cut"); // the same command resumes
    let files = |root: &str| -> Vec<(String, Vec<u8>)> {
        let mut names: Vec<String> = ["results.jsonl", "results.csv", "report.md"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut points: Vec<String> = std::fs::read_dir(d.join(root).join("points"))
            .unwrap()
            .map(|e| format!("points/{}", e.unwrap().file_name().to_string_lossy()))
            .collect();
        points.sort();
        names.extend(points);
        names
            .into_iter()
            .map(|n| {
                let bytes = std::fs::read(d.join(root).join(&n)).unwrap();
                (n, bytes)
            })
            .collect()
    };
    let (full, cut) = (files("full"), files("cut"));
    assert_eq!(full.len(), cut.len());
    for ((name, a), (other, b)) in full.iter().zip(&cut) {
        assert_eq!(name, other);
        assert!(
            a == b,
            "{name} differs:\n{}\n---\n{}",
            String::from_utf8_lossy(a),
            String::from_utf8_lossy(b)
        );
    }
}

#[test]
fn a_run_killed_while_it_writes_leaves_the_earlier_run_intact() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let robot = repo("robots/ur5");
    std::fs::write(d.join("r.toml"), small_spec(&robot, "")).unwrap();
    succeeds(d, &["run", "r.toml", "--out", "R"]);
    let before = listing(&d.join("R"));
    let summary = std::fs::read(d.join("R/summary.json")).unwrap();
    // A longer run replacing it, killed while its staging folder is being written.
    let long = small_spec(&robot, "").replace("hold = 0.3", "hold = 600.0");
    std::fs::write(d.join("long.toml"), long).unwrap();
    let mut child = armsim(d)
        .args(["run", "long.toml", "--out", "R", "--force"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let staging = |d: &Path| {
        std::fs::read_dir(d).unwrap().any(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with(".R.partial")
        })
    };
    wait_for(|| staging(d));
    std::thread::sleep(std::time::Duration::from_millis(50));
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(before, listing(&d.join("R")));
    assert_eq!(summary, std::fs::read(d.join("R/summary.json")).unwrap());
    // The next run to that folder removes the dead run's staging folder.
    succeeds(d, &["run", "r.toml", "--out", "R", "--force"]);
    assert!(!staging(d));
}

#[test]
fn a_joint_that_cannot_move_is_locked_and_an_absurd_drive_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // wrist_3's limits made equal: it is locked at them, with the reason, and gets no drive.
    let urdf = std::fs::read_to_string(repo("robots/ur5/robot.urdf")).unwrap();
    let limit = r#"lower="-6.28319" upper="6.28319" effort="28" velocity="3.2""#;
    let start = urdf.find("name=\"wrist_3_joint\"").unwrap();
    let at = start + urdf[start..].find(limit).unwrap();
    let text = format!(
        "{}{}{}",
        &urdf[..at],
        r#"lower="0.5" upper="0.5" effort="28" velocity="3.2""#,
        &urdf[at + limit.len()..]
    );
    std::fs::write(d.join("r.urdf"), text).unwrap();
    let err = succeeds(d, &["robot", "init", "r.urdf", "--out", "w"]);
    assert!(err.contains("wrist_3_joint: locked at 0.5"), "{err}");
    let actuators = std::fs::read_to_string(d.join("w/actuators.toml")).unwrap();
    assert!(!actuators.contains("[joints.wrist_3_joint]"), "{actuators}");
    assert!(actuators.contains("wrist_3_joint = 0.5"), "{actuators}");
    // A drive with a link inertia of 1e9 kg·m² (finite, positive, absurd) is refused by train.
    let paper = std::fs::read_to_string(repo("assets/actuators/paper.toml")).unwrap();
    std::fs::write(
        d.join("heavy.toml"),
        paper.replace("link_inertia = 50.0", "link_inertia = 1e9"),
    )
    .unwrap();
    refused(
        d,
        &["train", "--actuator", "heavy.toml", "--out", "n.json"],
        &["heavy.toml", "link_inertia", "= 1e9", "from 1e-9 to 100000"],
    );
}

#[test]
fn every_other_subcommand_refuses_a_device_a_missing_folder_or_a_bad_number() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let urdf = repo("robots/ur5/robot.urdf");
    let urdf = urdf.to_str().unwrap();
    refused(
        d,
        &["paper", "--actuator", "/dev/zero", "--out", "p"],
        &["/dev/zero", "regular file"],
    );
    refused(d, &["paper", "--seed", "-1", "--out", "p"], &["--seed"]);
    refused(
        d,
        &["train", "--actuator", "/dev/zero", "--out", "w.json"],
        &["/dev/zero"],
    );
    refused(d, &["inspect", "/dev/zero"], &["/dev/zero"]);
    refused(d, &["robot", "check", "/dev/zero"], &["/dev/zero"]);
    refused(
        d,
        &["dynamics", urdf, "--states", "/dev/zero"],
        &["/dev/zero", "not a regular file"],
    );
    refused(
        d,
        &["sweep", "merge", "nowhere"],
        &["nowhere/manifest.json"],
    );
    refused(
        d,
        &["sweep", "status", "nowhere"],
        &["nowhere/manifest.json"],
    );
    refused(d, &["bench", "sim", "--seconds", "1e12"], &["--seconds"]);
    // drive (issue 29): a device as the actuators, an unknown joint, a speed out of range.
    let ur5 = repo("robots/ur5");
    let ur5 = ur5.to_str().unwrap();
    refused(
        d,
        &[
            "drive",
            ur5,
            "--actuators",
            "/dev/zero",
            "--joint",
            "elbow_joint",
            "--out",
            "dr",
        ],
        &["/dev/zero", "regular file"],
    );
    refused(
        d,
        &["drive", ur5, "--joint", "nope", "--out", "dr"],
        &["--joint nope", "elbow_joint"],
    );
    refused(
        d,
        &[
            "drive",
            ur5,
            "--joint",
            "elbow_joint",
            "--out",
            "dr",
            "--max-speed",
            "1e9",
        ],
        &["--max-speed"],
    );
    // identify --method locked: a device as the log, a table without the segments.
    refused(
        d,
        &["identify", "/dev/zero", "--method", "locked"],
        &["/dev/zero"],
    );
    std::fs::write(d.join("c.toml"), "hysteresis = 1e-4\n").unwrap();
    refused(
        d,
        &[
            "identify",
            "--synthesize",
            "c.toml",
            "--method",
            "locked",
            "--out",
            "l.csv",
        ],
        &["c.toml", "limit_torques"],
    );
    // export-compensator: a device, a missing source, a blob to a terminal, a run folder without
    // its summary, a joint the robot does not have, a file it would overwrite.
    let export = |source: &str, joint: &str, more: &[&str]| {
        let mut v = vec!["export-compensator", "--joint", joint];
        v.insert(1, source);
        v.extend_from_slice(more);
        v.iter().map(|s| s.to_string()).collect::<Vec<String>>()
    };
    let run = |v: Vec<String>, expect: &[&str]| {
        let list: Vec<&str> = v.iter().map(String::as_str).collect();
        refused(d, &list, expect);
    };
    let joint = "elbow_joint";
    run(
        export("/dev/zero", joint, &["--format", "c"]),
        &["/dev/zero", "regular file"],
    );
    run(
        export("nowhere.toml", joint, &["--format", "c"]),
        &["nowhere.toml"],
    );
    run(
        export("nowhere.toml", joint, &["--format", "bin"]),
        &["--format bin", "--out"],
    );
    std::fs::create_dir_all(d.join("emptyrun")).unwrap();
    run(
        export("emptyrun", joint, &["--format", "c"]),
        &["emptyrun/summary.json"],
    );
    // A run folder without the joint says which joints it has.
    std::fs::write(
        d.join("emptyrun/summary.json"),
        br#"{"joints": [{"name": "elbow_joint"}, {"name": "wrist_1_joint"}]}"#,
    )
    .unwrap();
    run(
        export("emptyrun", "nope", &["--format", "c"]),
        &[
            "emptyrun/summary.json",
            "no joint `nope`",
            "its joints: elbow_joint, wrist_1_joint",
        ],
    );
    std::fs::write(d.join("s.toml"), small_spec(&repo("robots/ur5"), "")).unwrap();
    run(
        export("s.toml", "nope", &["--format", "c"]),
        &["--joint nope", "no joint `nope`", "elbow_joint"],
    );
    std::fs::write(d.join("taken.h"), b"x").unwrap();
    run(
        export("s.toml", joint, &["--format", "c", "--out", "taken.h"]),
        &["taken.h", "--force"],
    );
    // A weights JSON (armsim train's) is not a source; a folder is never an --out, even forced.
    std::fs::write(d.join("w.json"), b"{\"format\": \"armsim-friction-net/1\"}").unwrap();
    run(
        export("w.json", joint, &["--format", "c"]),
        &["w.json", "JSON", "experiment spec", "run folder"],
    );
    std::fs::create_dir_all(d.join("outdir")).unwrap();
    std::fs::write(d.join("outdir/keep"), b"k").unwrap();
    run(
        export(
            "s.toml",
            joint,
            &["--format", "bin", "--out", "outdir", "--force"],
        ),
        &["outdir", "a folder", "expected the file"],
    );
    assert_eq!(std::fs::read(d.join("outdir/keep")).unwrap(), b"k");
}
