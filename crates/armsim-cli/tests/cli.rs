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
