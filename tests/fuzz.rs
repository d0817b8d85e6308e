//! Fuzzing the input readers with generated mutations (proptest: stable Rust, no libFuzzer). The
//! property for every reader: any input returns `Ok` or an error within a time bound, never a panic
//! (proptest reports a panic as a failure, with the shrunk input), a hang or an abort.
//!
//! Targets and their seed corpora (committed files):
//! - the URDF loader: robots/*/robot.urdf, the gripper and parallelogram fixtures (mimics) and
//!   crates/armsim-model/tests/broken/*.urdf; what loads also goes through gravity and CRBA;
//! - the actuators.toml reader: robots/*/actuators.toml, against the UR5 model;
//! - the spec reader with its validation and setup: assets/experiments/*.toml and tests/bad_specs/;
//! - the recorded-CSV reader: a recorded run's CSV header and rows, and broken ones;
//! - the sweep readers: sweep specs (assets/sweeps/*.toml), a planned manifest, a point file;
//! - the identify log reader: the head of a synthesized bench log of the paper's drive;
//! - a recorded path (`file` segment): the default cycle's spec with a file segment on a mutated CSV;
//! - the compensator's blob loader (armsim-compensator's `decode`): exported blobs with and without
//!   the speed map and the rest bound, each mutation tried as it is and with its CRC-32 made right
//!   again (so that the header and range checks are reached, not only the checksum); what loads is
//!   stepped, and every step returns a finite torque or a refusal.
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

#[test]
fn fuzz_sweep_spec_reader() {
    let seeds = corpus(&files("assets/sweeps", "toml"));
    fuzz("sweep spec", seeds, |input| {
        if let Ok(s) = armsim_sweep::spec::parse_sweep_spec(&text(input), "fuzz.toml") {
            let _ = s.sweep.validate("fuzz.toml", s.base.payload.is_some());
        }
    });
}

/// A planned folder of the light bench sweep (its robot loaded once), for the manifest and point
/// targets.
fn planned_sweep(dir: &Path) -> armsim_sweep::runner::SweepDir {
    let text = armsim_sweep::spec::BENCH_SWEEP;
    let s = armsim_sweep::spec::parse_sweep_spec(text, "bench.toml").unwrap();
    let manifest = armsim_sweep::runner::plan(&s, "bench.toml", 2).unwrap();
    armsim_sweep::runner::SweepDir::create(dir, manifest, false).unwrap()
}

#[test]
fn fuzz_sweep_manifest_and_point_readers() {
    let dir = tempfile::tempdir().unwrap();
    let d = planned_sweep(dir.path());
    let manifest = std::fs::read(dir.path().join("manifest.json")).unwrap();
    let point = serde_json::json!({
        "plan": d.plan,
        "index": 0,
        "params": d.manifest.points[0].params,
        "status": "refused",
        "message": "a point",
        "metrics": { "shoulder_pan_joint.none.e_ss_deg.pos": 0.5 },
        "summary": { "joints": [{ "name": "shoulder_pan_joint" }] }
    });
    let point = serde_json::to_vec(&point).unwrap();
    let scratch = tempfile::tempdir().unwrap();
    std::fs::write(scratch.path().join("manifest.json"), &manifest).unwrap();
    assert!(armsim_sweep::runner::SweepDir::open(scratch.path()).is_ok());
    fuzz("sweep manifest", vec![manifest], |input| {
        std::fs::write(scratch.path().join("manifest.json"), input).unwrap();
        if let Ok(opened) = armsim_sweep::runner::SweepDir::open(scratch.path()) {
            let _ = armsim_sweep::merge::collect(&opened);
        }
    });
    std::fs::create_dir_all(d.point_path(0).parent().unwrap()).unwrap();
    std::fs::write(d.point_path(0), &point).unwrap();
    assert!(
        matches!(d.read_point_file(0), Ok(Some(_))),
        "the seed must read"
    );
    fuzz("sweep point file", vec![point], |input| {
        std::fs::write(d.point_path(0), input).unwrap();
        let _ = d.read_point_file(0);
    });
}

#[test]
fn fuzz_identify_log_reader() {
    let drive = armsim_actuator::DriveParams::paper();
    let log = armsim_identify::synthesize::synthesize(&drive, &Default::default()).unwrap();
    let mut csv = String::from("t_s,motor_torque_Nm,rotor_velocity_rad_s,rotor_angle_rad\n");
    for k in (0..log.len()).step_by(log.len() / 40) {
        csv.push_str(&format!(
            "{},{},{},{}\n",
            log.time[k],
            log.motor_torque[k],
            log.rotor_velocity[k],
            log.rotor_angle.as_ref().unwrap()[k]
        ));
    }
    let path = Path::new("fuzz.csv");
    assert!(armsim_identify::log::BenchLog::parse_from(csv.as_bytes(), path).is_ok());
    let seeds = vec![csv.into_bytes(), b"t_s,motor_torque_Nm\n0,0\n".to_vec()];
    fuzz("identify log", seeds, |input| {
        let _ = armsim_identify::log::BenchLog::parse_from(input, path);
    });
}

#[test]
fn fuzz_recorded_path_reader() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("path.csv");
    let mut rows = String::from("t_s,shoulder_pan_joint,elbow_joint\n");
    for k in 0..20 {
        rows.push_str(&format!(
            "{},{},{}\n",
            k as f64 * 0.05,
            0.001 * k as f64,
            0.0
        ));
    }
    let spec_text = format!(
        "robot = \"robots/ur5\"\nengine = \"featherstone\"\nmodes = [\"none\"]\nrepetitions = 1\n[trajectory]\n[[trajectory.segments]]\nhold = 0.3\nfile = \"{}\"\n",
        path.display()
    );
    let spec = ExperimentSpec::parse(&spec_text, "fuzz.toml").unwrap();
    std::fs::write(&path, &rows).unwrap();
    if let Err(e) = prepare(&spec, "fuzz.toml") {
        panic!("the seed must prepare: {e}");
    }
    let seeds = vec![rows.into_bytes(), b"t_s\n0\n1\n".to_vec()];
    fuzz("recorded path", seeds, |input| {
        std::fs::write(&path, input).unwrap();
        let _ = prepare(&spec, "fuzz.toml");
    });
}

/// A blob of a 2-4-1 network as `armsim export-compensator` writes one.
fn blob(knee: bool, rest: bool) -> Vec<u8> {
    use armsim_compensator::*;
    let mut w = Weights {
        hidden: 4,
        hidden_weights: [[0.0; 2]; MAX_HIDDEN],
        hidden_bias: [0.0; MAX_HIDDEN],
        output_weights: [0.0; MAX_HIDDEN],
        output_bias: -0.008,
        scaling: NetScaling {
            torque: 0.44,
            velocity: 1.74,
            friction: 0.44,
            velocity_knee: knee.then_some(0.07),
            torque_gate: knee.then_some(0.14),
        },
    };
    for j in 0..4 {
        w.hidden_weights[j] = [0.3 * j as f64 - 1.0, -1.0];
        w.hidden_bias[j] = 0.1 * j as f64;
        w.output_weights[j] = -0.4 + 0.1 * j as f64;
    }
    let p = CompensatorParams {
        weights: w,
        bounds: TorqueBounds {
            torque_limit: 1.2,
            friction_envelope: if knee { 0.44 } else { f64::INFINITY },
            rest: rest.then_some(RestBound {
                loop_gain: 0.95,
                speed: 0.14,
                floor: 0.5,
            }),
        },
        input: NetworkInput::Resulting,
        table: FuzzyTable::default(),
        rule: FuzzyRule::Evidence,
        hunting_step: (!rest).then_some(1.05),
        initial_gain: [1.0, 1.1],
    };
    encode(&p).to_vec()
}

#[test]
fn fuzz_compensator_blob_loader() {
    use armsim_compensator::blob::crc32;
    use armsim_compensator::{decode, DriveCompensator, ReferencePhase, Sense, BLOB_LEN};
    let seeds = vec![blob(false, true), blob(true, true), blob(true, false)];
    for s in &seeds {
        assert!(decode::<f64>(s).is_ok());
    }
    fuzz("compensator blob", seeds, |input| {
        let mut resealed = input.to_vec();
        if resealed.len() == BLOB_LEN {
            let crc = crc32(&resealed[..BLOB_LEN - 4]);
            resealed[BLOB_LEN - 4..].copy_from_slice(&crc.to_le_bytes());
        }
        for bytes in [input, &resealed[..]] {
            let (Ok(a), Ok(b)) = (decode::<f64>(bytes), decode::<f32>(bytes)) else {
                continue;
            };
            let mut c64 = DriveCompensator::new(a).unwrap();
            let mut c32 = DriveCompensator::new(b).unwrap();
            for k in 0..8 {
                let v = (k as f64 - 4.0) * 0.3;
                let phase = if k % 2 == 0 {
                    ReferencePhase::Holding
                } else {
                    ReferencePhase::Moving
                };
                if let Ok(t) = c64.step(0.5, v, 0.1, phase, Sense::Negative) {
                    assert!(t.is_finite());
                }
                if let Ok(t) = c32.step(0.5, v as f32, 0.1, phase, Sense::Positive) {
                    assert!(t.is_finite());
                }
            }
        }
    });
}
