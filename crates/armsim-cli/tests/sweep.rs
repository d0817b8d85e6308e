//! `armsim sweep` end to end: a real Slurm job array over 4 shards merges to the one-machine run
//! byte for byte (where .ci/run started Slurm), and the commands' exit codes and messages.

use std::path::{Path, PathBuf};
use std::process::Command;

fn armsim() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_armsim"));
    c.env("ARMSIM_CACHE", cache());
    c
}

fn cache() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("armsim-net-cache")
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

/// Four friction factors on the UR5's loaded joints, small moves with 6 s holds, two repetitions of
/// PD alone and nn_fuzzy on Featherstone (about a second of work per point).
fn write_spec(dir: &Path) -> PathBuf {
    let robot = std::fs::canonicalize(repo("robots/ur5")).unwrap();
    let text = format!(
        r#"robot = "{}"
engine = "featherstone"
modes = ["none", "nn_fuzzy"]
repetitions = 2
[trajectory]
home = {{ shoulder_lift_joint = -0.8, elbow_joint = 1.2, wrist_1_joint = -1.0, wrist_2_joint = -1.5708 }}
[[trajectory.segments]]
duration = 8.0
hold = 6.0
targets = {{ shoulder_pan_joint = 0.069813, shoulder_lift_joint = -0.730187, elbow_joint = 1.269813, wrist_1_joint = -0.930187, wrist_2_joint = -1.500987, wrist_3_joint = 0.069813 }}
[[trajectory.segments]]
duration = 8.0
hold = 6.0
targets = {{ shoulder_pan_joint = 0.0, shoulder_lift_joint = -0.8, elbow_joint = 1.2, wrist_1_joint = -1.0, wrist_2_joint = -1.5708, wrist_3_joint = 0.0 }}
[sweep]
[[sweep.axes]]
parameter = "friction_variation"
joints = ["shoulder_lift_joint", "elbow_joint"]
values = [0.8, 1.0, 1.2, 1.4]
"#,
        robot.display()
    );
    let path = dir.join("sweep.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn ok(c: &mut Command) -> String {
    let out = c.output().unwrap();
    assert!(
        out.status.success(),
        "{:?}: {}{}",
        c,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn fails(c: &mut Command) -> String {
    let out = c.output().unwrap();
    assert!(!out.status.success(), "{c:?} succeeded");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

const MERGED: [&str; 4] = [
    "results.jsonl",
    "results.csv",
    "seed_quantiles.csv",
    "report.md",
];

#[test]
fn sweep_commands_resume_name_missing_points_and_refuse_bad_calls() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path());
    let planned = tmp.path().join("planned");
    ok(armsim()
        .args(["sweep", "plan"])
        .arg(&spec)
        .args(["--shards", "2", "--out"])
        .arg(&planned));
    let status = ok(armsim()
        .args(["sweep", "status"])
        .arg(&planned)
        .arg("--shards"));
    assert_eq!(status.trim(), "2");
    // No shard given and none in the environment.
    let err = fails(
        armsim()
            .args(["sweep", "run"])
            .arg(&planned)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("JOB_COMPLETION_INDEX"),
    );
    assert!(err.contains("SLURM_ARRAY_TASK_ID"), "{err}");
    // Shard 1 from Kubernetes' variable; the merge then names shard 0's points and its command.
    ok(armsim()
        .args(["sweep", "run"])
        .arg(&planned)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env("JOB_COMPLETION_INDEX", "1"));
    let err = fails(armsim().args(["sweep", "merge"]).arg(&planned));
    assert!(
        err.contains("2 of 4 points have no result: 0 (shard 0), 2 (shard 0)"),
        "{err}"
    );
    assert!(
        err.contains(&format!("armsim sweep run {} --shard 0", planned.display())),
        "{err}"
    );
    // A partial merge writes and says what is missing.
    ok(armsim().args(["sweep", "merge", "--partial"]).arg(&planned));
    let report = std::fs::read_to_string(planned.join("report.md")).unwrap();
    assert!(report.contains("2 points have no result yet"), "{report}");
    // A sweep spec is not a run spec, and planning another sweep over the folder needs --force.
    let err = fails(
        armsim()
            .arg("run")
            .arg(&spec)
            .arg("--out")
            .arg(tmp.path().join("r")),
    );
    assert!(err.contains("armsim sweep"), "{err}");
    let other = tmp.path().join("other.toml");
    std::fs::write(
        &other,
        std::fs::read_to_string(&spec)
            .unwrap()
            .replace("1.4]", "1.5]"),
    )
    .unwrap();
    let err = fails(
        armsim()
            .args(["sweep", "plan"])
            .arg(&other)
            .arg("--out")
            .arg(&planned),
    );
    assert!(err.contains("--force"), "{err}");
    // The one-machine command resumes the folder: only shard 0's points run.
    let here = ok(armsim().arg("sweep").arg(&spec).arg("--out").arg(&planned));
    assert!(
        here.contains("2 points run") && here.contains("2 already done"),
        "{here}"
    );
    assert!(std::fs::read_to_string(planned.join("report.md"))
        .unwrap()
        .contains("4 ran"));
}

/// The cluster engine itself: where `ARMSIM_SLURM=1` (set by .ci/run after
/// `scripts/slurm_local.sh start`), deploy/slurm/submit.sh runs the 4 shards as a job array and the
/// merge as a dependent job, and the merged files equal `armsim sweep` on one machine byte for byte.
/// Elsewhere the test says why it did not run; the environment-variable contract is tested in
/// tests/sweep.rs and above.
#[test]
fn a_slurm_job_array_merges_to_the_one_machine_run_byte_for_byte() {
    if std::env::var("ARMSIM_SLURM").as_deref() != Ok("1") {
        eprintln!("skipped: no Slurm here (ARMSIM_SLURM=1 is set by .ci/run once scripts/slurm_local.sh has started one)");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path());
    let cluster = tmp.path().join("cluster");
    ok(armsim()
        .args(["sweep", "plan"])
        .arg(&spec)
        .args(["--shards", "4", "--out"])
        .arg(&cluster));
    let out = ok(Command::new(repo("deploy/slurm/submit.sh"))
        .arg(&cluster)
        .arg("--wait")
        .env("ARMSIM", env!("CARGO_BIN_EXE_armsim"))
        .env("ARMSIM_CACHE", cache()));
    assert!(out.contains("array 0-3"), "{out}");
    let logs: Vec<String> = std::fs::read_dir(cluster.join("logs"))
        .unwrap()
        .map(|e| std::fs::read_to_string(e.unwrap().path()).unwrap())
        .collect();
    for shard in 0..4 {
        assert!(
            logs.iter()
                .any(|l| l.contains(&format!("shard {shard} of 4 (1 points)"))),
            "shard {shard} did not run: {logs:?}"
        );
    }
    let local = tmp.path().join("local");
    ok(armsim().arg("sweep").arg(&spec).arg("--out").arg(&local));
    for f in MERGED {
        let a = std::fs::read(local.join(f)).unwrap();
        let b = std::fs::read(cluster.join(f)).unwrap();
        assert!(a == b, "{f} differs between Slurm and one machine");
    }
    for i in 0..4 {
        let p = format!("points/{i:06}.json");
        assert_eq!(
            std::fs::read(local.join(&p)).unwrap(),
            std::fs::read(cluster.join(&p)).unwrap()
        );
    }
}

/// The Kubernetes manifest is an Indexed Job whose pods run `armsim sweep run` on a shared volume
/// (parsed as YAML; the fields an Indexed Job needs, checked against the batch/v1 Job schema's
/// rules), and the Slurm script takes its shard from the array.
#[test]
fn the_deploy_files_are_what_the_engines_need() {
    let text = std::fs::read_to_string(repo("deploy/k8s/sweep-job.yaml")).unwrap();
    let job: serde_yaml::Value = serde_yaml::from_str(&text).unwrap();
    assert_eq!(job["apiVersion"].as_str(), Some("batch/v1"));
    assert_eq!(job["kind"].as_str(), Some("Job"));
    assert!(job["metadata"]["name"]
        .as_str()
        .is_some_and(|n| !n.is_empty()
            && n.len() <= 63
            && n.chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')));
    let spec = &job["spec"];
    assert_eq!(spec["completionMode"].as_str(), Some("Indexed"));
    // An Indexed Job needs `completions`; parallelism at most completions.
    let completions = spec["completions"].as_u64().expect("completions");
    assert!(completions >= 1);
    assert!(spec["parallelism"].as_u64().unwrap_or(1) <= completions);
    let pod = &spec["template"]["spec"];
    // A Job's pods restart Never or OnFailure.
    assert!(matches!(
        pod["restartPolicy"].as_str(),
        Some("Never") | Some("OnFailure")
    ));
    let containers = pod["containers"].as_sequence().expect("containers");
    assert_eq!(containers.len(), 1);
    let c = &containers[0];
    assert!(c["image"].as_str().is_some());
    let command: Vec<&str> = c["command"]
        .as_sequence()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    assert_eq!(&command[..3], ["armsim", "sweep", "run"]);
    assert!(
        !command.contains(&"--shard"),
        "the index must come from JOB_COMPLETION_INDEX"
    );
    let mount = c["volumeMounts"][0]["mountPath"].as_str().unwrap();
    assert!(
        command[3].starts_with(mount),
        "the sweep folder is on the shared volume"
    );
    let volume = c["volumeMounts"][0]["name"].as_str().unwrap();
    assert!(pod["volumes"]
        .as_sequence()
        .unwrap()
        .iter()
        .any(|v| v["name"].as_str() == Some(volume)
            && v["persistentVolumeClaim"]["claimName"].as_str().is_some()));
    let sbatch = std::fs::read_to_string(repo("deploy/slurm/sweep.sbatch")).unwrap();
    assert!(sbatch.contains("sweep run \"$DIR\"") && !sbatch.contains("--shard "));
    assert!(std::fs::read_to_string(repo("Dockerfile"))
        .unwrap()
        .contains("cargo build --release -p armsim-cli"));
}
