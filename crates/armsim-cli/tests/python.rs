//! The Python package: `pip install ./python` into a fresh venv, then its pytest suite
//! (python/tests), with the CLI binary of this build as `ARMSIM_BIN` so that the suite can compare
//! `Experiment.run` with `armsim run`. The venv and the package's own build folder live under
//! `target/` (the package builds in a target folder of its own, so that it never waits for this
//! test's build lock). pytest's summary line is written to `target/python-tests.txt`, which
//! `.ci/run` prints.
//!
//! It needs CPython ≥ 3.9 with venv and pip, and PyPI (maturin, numpy, pytest, and Pinocchio's
//! `pin` and matplotlib, which the suite compares with and plots with). Where one is
//! missing it says so and passes, except under CI (`CI` set), where it fails.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `cmd`, returning its combined output, or why it failed.
fn run(cmd: &mut Command, what: &str) -> Result<String, String> {
    let out = cmd.output().map_err(|e| format!("{what}: {e}"))?;
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    if out.status.success() {
        Ok(text)
    } else {
        Err(format!("{what}: {}\n{text}", out.status))
    }
}

/// Or skips outside CI.
fn need<T>(r: Result<T, String>) -> Option<T> {
    match r {
        Ok(v) => Some(v),
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("skipped, outside CI: {e}");
            None
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn the_python_package_installs_and_its_tests_pass() {
    let target = root().join("target");
    let venv = target.join("python-venv");
    let python = std::env::var("ARMSIM_PYTHON").unwrap_or_else(|_| "python3".into());
    let py = venv.join("bin/python");
    if !py.exists()
        && need(run(
            Command::new(&python).args(["-m", "venv"]).arg(&venv),
            "python3 -m venv",
        ))
        .is_none()
    {
        return;
    }
    let pip = |args: &[&str], what: &str| {
        run(
            Command::new(&py)
                .args(["-m", "pip", "install", "-q", "--disable-pip-version-check"])
                .args(args)
                .current_dir(root())
                .env("CARGO_TARGET_DIR", target.join("python-build")),
            what,
        )
    };
    // Pinocchio (PyPI `pin`) for test_pinocchio.py, matplotlib for the example in examples/.
    let extras = ["numpy", "pytest", "pin", "matplotlib"];
    if need(pip(&extras, "pip install numpy pytest pin matplotlib")).is_none() {
        return;
    }
    // The README's install command.
    if need(pip(&["./python"], "pip install ./python")).is_none() {
        return;
    }
    let report = run(
        Command::new(&py)
            .args([
                "-m",
                "pytest",
                "-q",
                "-p",
                "no:cacheprovider",
                "python/tests",
            ])
            .current_dir(root())
            .env("ARMSIM_BIN", env!("CARGO_BIN_EXE_armsim"))
            .env("ARMSIM_REQUIRE_PINOCCHIO", "1")
            .env("MPLBACKEND", "Agg"),
        "pytest python/tests",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let summary = report
        .lines()
        .rev()
        .find(|l| l.contains(" passed"))
        .unwrap_or("no summary line")
        .trim()
        .to_string();
    let _ = std::fs::write(
        target.join("python-tests.txt"),
        format!("pytest: {summary}\n"),
    );
    assert!(
        summary.contains("passed") && !summary.contains("failed") && !summary.contains("skipped"),
        "{report}"
    );
}
