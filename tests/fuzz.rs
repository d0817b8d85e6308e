//! Fuzzing the input readers with generated mutations (proptest: stable Rust, no libFuzzer). The
//! property for every reader: any input returns `Ok` or an error within a time bound, never a panic
//! (proptest reports a panic as a failure, with the shrunk input), a hang or an abort.
//!
//! Targets and their seed corpora (committed files):
//! - the URDF loader: robots/*/robot.urdf, the gripper and parallelogram fixtures (mimics) and
//!   crates/armsim-model/tests/broken/*.urdf; what loads also goes through gravity and CRBA;
//! - the actuators.toml reader: robots/*/actuators.toml, against the UR5 model;
//! - the spec reader with its validation and setup: assets/experiments/*.toml and tests/bad_specs/;
//! - the recorded-CSV reader: a recorded run's CSV header and rows, and broken ones.
//!
//! Each input is a seed with up to 8 mutations: a byte range deleted, duplicated or overwritten by a
//! token that readers treat specially (quotes, brackets, `nan`, `inf`, `${`, huge numbers, NUL,
//! non-UTF-8 bytes), or the text cut short. CI runs `ARMSIM_FUZZ_CASES` cases per target (default
//! 3000: a few seconds for all four on two cores); run longer with e.g.
//! `ARMSIM_FUZZ_CASES=1000000 cargo test --release --test fuzz -- --nocapture` (it prints the
//! executions and the time of each target).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use armsim_arm::setup::prepare;
use armsim_arm::spec::ExperimentSpec;
use armsim_model::{parse_urdf, ActuatorsFile, LoadOptions};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// The longest a reader may take on one input: generous for a 2-core machine, far below a hang.
const TIME_BOUND: Duration = Duration::from_secs(5);

const TOKENS: &[&str] = &[
    "\"",
    "'",
    "<",
    ">",
    "/>",
    "</",
    "[",
    "]",
    "{",
    "}",
    "=",
    ",",
    "\n",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0",
    "${x}",
    "<xacro:if>",
    "\u{0}",
    "<!--",
    "-->",
    "&amp;",
    "&#0;",
    "package://",
    "99999999999999999999",
    "é",
    "\u{feff}",
    "[[a]]",
    "[a.b]",
];

#[derive(Debug, Clone)]
enum Edit {
    Delete(f64, usize),
    Duplicate(f64, usize),
    Insert(f64, usize),
    Truncate(f64),
    Byte(f64, u8),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (0.0..1.0f64, 1..64usize).prop_map(|(p, n)| Edit::Delete(p, n)),
        (0.0..1.0f64, 1..256usize).prop_map(|(p, n)| Edit::Duplicate(p, n)),
        (0.0..1.0f64, 0..TOKENS.len()).prop_map(|(p, t)| Edit::Insert(p, t)),
        (0.0..1.0f64).prop_map(Edit::Truncate),
        (0.0..1.0f64, any::<u8>()).prop_map(|(p, b)| Edit::Byte(p, b)),
    ]
}

fn mutate(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for e in edits {
        let at = |p: f64, len: usize| ((p * len as f64) as usize).min(len);
        match *e {
            Edit::Delete(p, n) => {
                let i = at(p, b.len());
                let j = (i + n).min(b.len());
                b.drain(i..j);
            }
            Edit::Duplicate(p, n) => {
                let i = at(p, b.len());
                let j = (i + n).min(b.len());
                let copy = b[i..j].to_vec();
                b.splice(i..i, copy);
            }
            Edit::Insert(p, t) => {
                let i = at(p, b.len());
                b.splice(i..i, TOKENS[t].bytes());
            }
            Edit::Truncate(p) => b.truncate(at(p, b.len())),
            Edit::Byte(p, v) => {
                if !b.is_empty() {
                    let i = at(p, b.len() - 1);
                    b[i] = v;
                }
            }
        }
    }
    b
}

fn files(dir: &str, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    v.sort();
    v
}

fn corpus(paths: &[PathBuf]) -> Vec<Vec<u8>> {
    paths.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

fn cases() -> u32 {
    std::env::var("ARMSIM_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000)
}

/// Runs `target` on mutations of every seed; fails on a panic or on an input slower than the bound.
fn fuzz(name: &str, seeds: Vec<Vec<u8>>, target: impl Fn(&[u8])) {
    assert!(!seeds.is_empty(), "{name}: empty seed corpus");
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (0..seeds.len(), prop::collection::vec(edit(), 0..8));
    let start = Instant::now();
    let executions = std::cell::Cell::new(0usize);
    let result = runner.run(&strategy, |(s, edits)| {
        let input = mutate(&seeds[s], &edits);
        let t = Instant::now();
        target(&input);
        executions.set(executions.get() + 1);
        prop_assert!(
            t.elapsed() < TIME_BOUND,
            "{name}: {:?} on an input of {} bytes",
            t.elapsed(),
            input.len()
        );
        Ok(())
    });
    eprintln!(
        "fuzz {name}: {} executions in {:.1} s",
        executions.get(),
        start.elapsed().as_secs_f64()
    );
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
}

fn text(input: &[u8]) -> String {
    String::from_utf8_lossy(input).into_owned()
}

#[test]
fn fuzz_urdf_loader() {
    let mut seeds = corpus(&[
        PathBuf::from("robots/ur5/robot.urdf"),
        PathBuf::from("robots/puma560/robot.urdf"),
        PathBuf::from("tests/fixtures/mimic_arm/robot.urdf"),
        PathBuf::from("tests/fixtures/gripper_arm/robot.urdf"),
    ]);
    seeds.extend(corpus(&files("crates/armsim-model/tests/broken", "urdf")));
    fuzz("urdf", seeds, |input| {
        let parsed = parse_urdf(
            &text(input),
            Path::new("fuzz.urdf"),
            &LoadOptions::default(),
        );
        // What loads must also give dynamics without a panic (mimic couplings included).
        if let Ok(model) = parsed {
            let mb =
                armsim_dynamics::Multibody::new(&model, nalgebra::Vector3::new(0.0, 0.0, -9.81));
            let mut ws = mb.workspace();
            let q = vec![0.1; mb.n];
            let mut tau = vec![0.0; mb.n];
            armsim_dynamics::gravity(&mb, &mut ws, &q, &mut tau);
            let mut m = nalgebra::DMatrix::zeros(mb.n, mb.n);
            armsim_dynamics::crba(&mb, &mut ws, &q, &mut m);
        }
    });
}

#[test]
fn fuzz_actuators_reader() {
    let model =
        armsim_model::load_urdf(Path::new("robots/ur5/robot.urdf"), &LoadOptions::default())
            .unwrap();
    let seeds = corpus(&[
        PathBuf::from("robots/ur5/actuators.toml"),
        PathBuf::from("robots/puma560/actuators.toml"),
    ]);
    fuzz("actuators.toml", seeds, |input| {
        let _ = ActuatorsFile::parse(&text(input), Path::new("fuzz.toml"), &model);
    });
}

#[test]
fn fuzz_spec_reader_and_setup() {
    let mut seeds = corpus(&files("assets/experiments", "toml"));
    // The bad-spec corpus, every third file (its cases differ in one field each).
    seeds.extend(
        corpus(&files("tests/bad_specs", "toml"))
            .into_iter()
            .step_by(3),
    );
    fuzz("spec", seeds, |input| {
        if let Ok(spec) = ExperimentSpec::parse(&text(input), "fuzz.toml") {
            let _ = prepare(&spec, "fuzz.toml");
        }
    });
}

#[test]
fn fuzz_recorded_csv_reader() {
    let dir = tempfile::tempdir().unwrap();
    let mut rows = String::from("t_s,a.q_rad,a.e_rad,b.q_rad\n");
    for k in 0..20 {
        rows.push_str(&format!(
            "{:.4},{:.7e},{:.7e},{:.7e}\n",
            k as f64 * 0.01,
            0.1 * k as f64,
            1e-3,
            -0.2
        ));
    }
    let seeds = vec![
        rows.into_bytes(),
        b"t_s,a.q_rad\n0,0\n0.1,nan\n".to_vec(),
        b"t_s\n".to_vec(),
    ];
    let path = dir.path().join("rep01.csv");
    fuzz("recorded csv", seeds, |input| {
        std::fs::write(&path, input).unwrap();
        let _ = armsim_render::Recording::read(&path);
    });
}
