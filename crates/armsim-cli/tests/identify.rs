//! `armsim identify` end to end: synthesize a bench log, identify it, train on the result; refusals.

use std::path::{Path, PathBuf};
use std::process::Command;

fn armsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_armsim"))
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn run(c: &mut Command) -> (bool, String) {
    let out = c.output().unwrap();
    (
        out.status.success(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ),
    )
}

#[test]
fn bench_to_identified_actuator_to_network() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("bench.csv");
    let paper = repo("assets/actuators/paper.toml");
    let (ok, text) = run(armsim()
        .args(["identify", "--synthesize"])
        .arg(&paper)
        .arg("--out")
        .arg(&log));
    assert!(ok, "{text}");
    // The log is not replaced without --force.
    let (ok, text) = run(armsim()
        .args(["identify", "--synthesize"])
        .arg(&paper)
        .arg("--out")
        .arg(&log));
    assert!(!ok && text.contains("--force"), "{text}");
    let out = dir.path().join("identified.toml");
    let report = dir.path().join("report");
    let (ok, text) = run(armsim()
        .arg("identify")
        .arg(&log)
        .arg("--drive")
        .arg(&paper)
        .arg("--out")
        .arg(&out)
        .arg("--report")
        .arg(&report));
    assert!(ok, "{text}");
    assert!(text.contains("θ̇_lim = 0.070"), "{text}");
    for f in ["report.md", "fig2.png", "residuals.png"] {
        assert!(report.join(f).exists(), "{f}");
    }
    let toml = std::fs::read_to_string(&out).unwrap();
    assert!(
        toml.contains("dry_pos = ") && toml.contains("# ± "),
        "{toml}"
    );
    // The identified file trains a network as it is.
    let (ok, text) = run(armsim()
        .args(["train", "--actuator"])
        .arg(&out)
        .arg("--out")
        .arg(dir.path().join("w.json")));
    assert!(ok, "{text}");
    // The dynamic method needs the drive's inertia; a bad option is refused.
    let (ok, text) = run(armsim()
        .arg("identify")
        .arg(&log)
        .args(["--method", "dynamic", "--out"])
        .arg(dir.path().join("d.toml")));
    assert!(!ok && text.contains("--drive"), "{text}");
    let (ok, text) = run(armsim()
        .arg("identify")
        .arg(&log)
        .arg("--drive")
        .arg(&paper)
        .args(["--method", "dynamic", "--out"])
        .arg(dir.path().join("d.toml")));
    assert!(ok, "{text}");
    let (ok, text) = run(armsim()
        .args(["identify", "--synthesize"])
        .arg(&paper)
        .args(["--torque-noise=-1", "--out"])
        .arg(dir.path().join("x.csv")));
    assert!(!ok && text.contains("--torque-noise"), "{text}");
    // A missing column names the file and the line.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "t_s,torque\n0,1\n").unwrap();
    let (ok, text) = run(armsim()
        .arg("identify")
        .arg(&bad)
        .arg("--out")
        .arg(dir.path().join("b.toml")));
    assert!(
        !ok && text.contains("bad.csv:1:") && text.contains("motor_torque_Nm"),
        "{text}"
    );
}
