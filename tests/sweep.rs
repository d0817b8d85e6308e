//! Robustness sweeps (issue 14): sharded runs merge to the one-machine result byte for byte, resume
//! and reruns are idempotent, the report is made of the points' numbers, bad sweep specs name their
//! field, the shard index comes from Slurm or Kubernetes, and a payload adds exactly its gravity torque.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use armsim_arm::setup::prepare;
use armsim_arm::spec::ExperimentSpec;
use armsim_dynamics::{forward_kinematics, gravity, link_jacobian, link_pose};
use armsim_sweep::merge::{merge, rerun_commands, MERGED_FILES};
use armsim_sweep::runner::{plan, shard_index, SweepDir};
use armsim_sweep::spec::{parse_sweep_spec, SweepExperiment};
use nalgebra::{DMatrix, Vector3};

fn cache() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("armsim-net-cache")
}

/// The UR5's small moves (every joint +4° out and back in 8 s, 6 s holds), two repetitions of PD
/// alone and nn_fuzzy on Featherstone, over two friction factors on the loaded joints and two
/// network seeds: 4 points, 2 network sets.
const SWEEP: &str = r#"
robot = "robots/ur5"
engine = "featherstone"
modes = ["none", "nn_fuzzy"]
repetitions = 2
[trajectory]
home = { shoulder_lift_joint = -0.8, elbow_joint = 1.2, wrist_1_joint = -1.0, wrist_2_joint = -1.5708 }
[[trajectory.segments]]
duration = 8.0
hold = 6.0
targets = { shoulder_pan_joint = 0.069813, shoulder_lift_joint = -0.730187, elbow_joint = 1.269813, wrist_1_joint = -0.930187, wrist_2_joint = -1.500987, wrist_3_joint = 0.069813 }
[[trajectory.segments]]
duration = 8.0
hold = 6.0
targets = { shoulder_pan_joint = 0.0, shoulder_lift_joint = -0.8, elbow_joint = 1.2, wrist_1_joint = -1.0, wrist_2_joint = -1.5708, wrist_3_joint = 0.0 }
[sweep]
[[sweep.axes]]
parameter = "friction_variation"
joints = ["shoulder_lift_joint", "elbow_joint"]
values = [0.9, 1.3]
[[sweep.axes]]
parameter = "seed"
values = [1, 2]
"#;

fn spec(text: &str) -> SweepExperiment {
    parse_sweep_spec(text, "sweep.toml").unwrap()
}

fn run_all(dir: &SweepDir, shard: usize, threads: usize) -> usize {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let points = dir.manifest.shard_points(shard);
    pool.install(|| dir.run_points(&points, Some(&cache()), &AtomicBool::new(false), &|_, _| {}))
        .unwrap()
}

fn merged_files(root: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = MERGED_FILES
        .iter()
        .map(|f| (f.to_string(), std::fs::read(root.join(f)).unwrap()))
        .collect();
    let mut points: Vec<_> = std::fs::read_dir(root.join("points"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    points.sort();
    for p in points {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        files.push((name, std::fs::read(&p).unwrap()));
    }
    files
}

#[test]
fn sharded_runs_merge_to_the_one_machine_result_byte_for_byte() {
    let s = spec(SWEEP);
    let tmp = tempfile::tempdir().unwrap();
    // One machine: one shard, two threads.
    let one = SweepDir::create(
        &tmp.path().join("one"),
        plan(&s, "sweep.toml", 1).unwrap(),
        false,
    )
    .unwrap();
    assert_eq!(one.manifest.points.len(), 4);
    assert_eq!(run_all(&one, 0, 2), 4);
    assert!(merge(&one, false).unwrap().written);
    // Three shards (one of them empty but for one point), run with different thread counts.
    let three = SweepDir::create(
        &tmp.path().join("three"),
        plan(&s, "sweep.toml", 3).unwrap(),
        false,
    )
    .unwrap();
    assert_eq!(three.manifest.shard_points(0), vec![0, 3]);
    assert_eq!(run_all(&three, 0, 1), 2);
    assert_eq!(run_all(&three, 1, 2), 1);
    // Before the last shard the merge names what is missing and how to run it.
    let partial = merge(&three, false).unwrap();
    assert!(!partial.written);
    assert_eq!(partial.missing, vec![2]);
    let commands = rerun_commands(&three, &partial.missing);
    assert_eq!(commands.len(), 1);
    assert!(commands[0].ends_with("--shard 2"), "{commands:?}");
    assert_eq!(run_all(&three, 2, 2), 1);
    assert!(merge(&three, false).unwrap().written);
    let a = merged_files(one.root.as_path());
    let b = merged_files(three.root.as_path());
    assert_eq!(a.len(), b.len());
    for ((na, fa), (nb, fb)) in a.iter().zip(&b) {
        assert_eq!(na, nb);
        assert!(fa == fb, "{na} differs between one shard and three");
    }
    // Rerunning a shard is idempotent: nothing runs, nothing changes.
    assert_eq!(run_all(&three, 1, 2), 0);
    assert_eq!(merged_files(three.root.as_path()), b);
    // A lost point is run again by its shard, to the same bytes.
    std::fs::remove_file(three.point_path(1)).unwrap();
    assert_eq!(merge(&three, false).unwrap().missing, vec![1]);
    assert_eq!(run_all(&three, 1, 1), 1);
    assert!(merge(&three, false).unwrap().written);
    assert_eq!(merged_files(three.root.as_path()), b);
    // Planning the same sweep again into the folder keeps its points; another sweep is refused.
    let again = SweepDir::create(
        &tmp.path().join("three"),
        plan(&s, "sweep.toml", 2).unwrap(),
        false,
    )
    .unwrap();
    assert!(again.missing(&[0, 1, 2, 3]).is_empty());
    let other = spec(&SWEEP.replace("values = [0.9, 1.3]", "values = [0.9, 1.4]"));
    let err = SweepDir::create(
        &tmp.path().join("three"),
        plan(&other, "sweep.toml", 2).unwrap(),
        false,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("--force"), "{err}");

    // The report and the tables are the points' numbers.
    let jsonl = std::fs::read_to_string(one.root.join("results.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = jsonl
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    let csv = std::fs::read_to_string(one.root.join("results.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("index,friction_variation.shoulder_lift_joint+elbow_joint,seed,status,")
    );
    assert_eq!(csv.lines().count(), 5);
    let report = std::fs::read_to_string(one.root.join("report.md")).unwrap();
    for p in [0, 1, 2, 3] {
        let point = one.read_point(p).unwrap();
        assert_eq!(
            lines[p]["metrics"],
            serde_json::to_value(&point.metrics).unwrap()
        );
    }
    // The verdict table counts the points per joint: each row sums to the points with a verdict.
    let row = report
        .lines()
        .find(|l| l.starts_with("| elbow_joint | ") && l.matches('|').count() == 8)
        .expect("a verdict row for the elbow");
    let counts: usize = row
        .split('|')
        .skip(2)
        .filter_map(|c| c.trim().parse::<usize>().ok())
        .sum();
    let with_verdict = lines
        .iter()
        .filter(|l| l["metrics"].get("elbow_joint.nn_fuzzy.verdict").is_some())
        .count();
    assert_eq!(counts, with_verdict);
    assert!(
        report.contains("grouped by every axis but `seed` (2 groups)"),
        "{report}"
    );
    let quantiles = std::fs::read_to_string(one.root.join("seed_quantiles.csv")).unwrap();
    // Two groups (friction values) × 6 joints × 2 modes, each over 2 seeds.
    assert_eq!(quantiles.lines().count(), 1 + 2 * 6 * 2);
    assert!(one.root.join("plots/elbow_joint.png").exists());
    assert!(one.root.join("plots/gain.png").exists());
}

#[test]
fn sampling_rules_draw_reproducible_points() {
    let lhs = SWEEP.replace(
        "[sweep]\n[[sweep.axes]]\nparameter = \"friction_variation\"\njoints = [\"shoulder_lift_joint\", \"elbow_joint\"]\nvalues = [0.9, 1.3]",
        "[sweep]\nsampling = \"latin_hypercube\"\nsamples = 10\nseed = 4\n[[sweep.axes]]\nparameter = \"friction_variation\"\nuniform = [0.8, 1.6]",
    );
    let s = spec(&lhs);
    let m = plan(&s, "lhs.toml", 4).unwrap();
    assert_eq!(m.points.len(), 10);
    // Every one of the 10 strata of [0.8, 1.6) holds exactly one point.
    let mut strata: Vec<usize> = m
        .points
        .iter()
        .map(|p| ((p.params["friction_variation"] - 0.8) / 0.08).floor() as usize)
        .collect();
    strata.sort();
    assert_eq!(strata, (0..10).collect::<Vec<_>>());
    // The friction axis without joints varies every drive; the seed axis picks from its values.
    assert_eq!(m.axes[0].joints.len(), 6);
    assert!(m
        .points
        .iter()
        .all(|p| [1.0, 2.0].contains(&p.params["seed"])));
    // The same seed gives the same points; another seed others.
    assert_eq!(plan(&s, "lhs.toml", 1).unwrap().points, m.points);
    let other = spec(&lhs.replace("seed = 4", "seed = 5"));
    assert_ne!(plan(&other, "lhs.toml", 1).unwrap().points, m.points);
    // A point's experiment carries its values.
    let dir = tempfile::tempdir().unwrap();
    let d = SweepDir::create(dir.path(), m.clone(), false).unwrap();
    let p3 = d.spec_of(3);
    assert_eq!(
        p3.friction_variation["wrist_2_joint"],
        m.points[3].params["friction_variation"]
    );
    assert_eq!(p3.seed, m.points[3].params["seed"] as u64);
    assert!(p3.sweep.is_none() && !p3.outputs.csv && !p3.outputs.plots);
}

#[test]
fn bad_sweep_specs_name_the_field() {
    let extra_axis = |axis: &str| {
        (
            "values = [1, 2]\n",
            format!("values = [1, 2]\n[[sweep.axes]]\n{axis}\n"),
        )
    };
    let drive_axes = [
        (
            extra_axis("parameter = \"plant_friction\"\nvalues = [0, 1]"),
            "give its `laws`",
        ),
        (
            extra_axis("parameter = \"plant_friction\"\nlaws = [\"coulomb\"]"),
            "coulomb",
        ),
        (
            extra_axis("parameter = \"compliance\"\nvalues = [0, 2]"),
            "sweep.axes[2].values[1]",
        ),
        (
            extra_axis("parameter = \"compliance\"\nrange = [0, 1]\nsteps = 2"),
            "takes `values` only",
        ),
        (
            extra_axis("parameter = \"load_friction\"\nvalues = [0.0, 1.5]"),
            "sweep.axes[2].values[1]",
        ),
        (
            extra_axis("parameter = \"damping_ratio\"\nlaws = [\"lugre\"]\nvalues = [0.1]"),
            "is for `parameter = \"plant_friction\"`",
        ),
        (
            extra_axis("parameter = \"trained_on\"\nvalues = [0, 1]"),
            "varies `trained_on`: give its `laws`",
        ),
        (
            extra_axis("parameter = \"trained_on\"\nlaws = [\"lugre\"]\nvalues = [0]"),
            "by its `laws` alone",
        ),
    ];
    let drive_cases: Vec<(&str, &str, &str)> = drive_axes
        .iter()
        .map(|((from, to), expected)| (*from, to.as_str(), *expected))
        .collect();
    let cases: [(&str, &str, &str); 10] = [
        ("[sweep]\n", "[sweep]\nsampels = 3\n", "sampels"),
        (
            "values = [0.9, 1.3]",
            "uniform = [0.9, 1.3]",
            "a grid needs `values`",
        ),
        (
            "values = [0.9, 1.3]",
            "values = [0.9, -1.3]",
            "sweep.axes[0].values[1]",
        ),
        (
            "values = [1, 2]",
            "values = [1, 2.5]",
            "sweep.axes[1].values[1]",
        ),
        (
            "values = [1, 2]\n",
            "values = [1, 2]\n[[sweep.axes]]\nparameter = \"payload_mass\"\nvalues = [1.0]\n",
            "no `payload",
        ),
        ("\"elbow_joint\"]", "\"elbow\"]", "sweep.axes[0].joints"),
        ("[sweep]\n", "[sweep]\nsamples = 5\n", "sweep.samples"),
        (
            "values = [0.9, 1.3]",
            "range = [0.9, 1.3]",
            "sweep.axes[0].steps",
        ),
        (
            "repetitions = 2\n",
            "repetitions = 2\nfuzzy_hunting_step = 0.9\n",
            "fuzzy_hunting_step",
        ),
        (
            "values = [1, 2]\n",
            "values = [1, 2]\n[[sweep.axes]]\nparameter = \"hunting_step\"\nvalues = [0.5]\n",
            "sweep.axes[2].values[0]",
        ),
    ];
    for (from, to, expected) in cases.into_iter().chain(drive_cases) {
        let text = SWEEP.replace(from, to);
        assert_ne!(text, SWEEP, "{from}");
        let err = match parse_sweep_spec(&text, "bad.toml") {
            Err(e) => e.to_string(),
            Ok(s) => plan(&s, "bad.toml", 1).unwrap_err().to_string(),
        };
        assert!(
            err.contains(expected) && err.contains("bad.toml"),
            "{to}: {err}"
        );
    }
    // An experiment spec without a sweep is not a sweep spec; a sweep spec is not a run spec.
    let plain = SWEEP.split("[sweep]").next().unwrap();
    let err = parse_sweep_spec(plain, "plain.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("[sweep]") && err.contains("plain.toml"),
        "{err}"
    );
    let err = plan(&spec(SWEEP), "s", 0).unwrap_err().to_string();
    assert!(err.contains("--shards 0"), "{err}");
}

#[test]
fn the_shard_comes_from_the_flag_then_slurm_then_kubernetes() {
    let env = |pairs: &'static [(&'static str, &'static str)]| {
        move |k: &str| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    };
    let both = env(&[("SLURM_ARRAY_TASK_ID", "2"), ("JOB_COMPLETION_INDEX", "1")]);
    assert_eq!(shard_index(Some(3), &both, 4).unwrap(), 3);
    assert_eq!(shard_index(None, &both, 4).unwrap(), 2);
    assert_eq!(
        shard_index(None, &env(&[("JOB_COMPLETION_INDEX", "1")]), 4).unwrap(),
        1
    );
    let none = env(&[]);
    let err = shard_index(None, &none, 4).unwrap_err().to_string();
    assert!(err.contains("SLURM_ARRAY_TASK_ID") && err.contains("JOB_COMPLETION_INDEX"));
    let err = shard_index(None, &env(&[("SLURM_ARRAY_TASK_ID", "4")]), 4)
        .unwrap_err()
        .to_string();
    assert!(err.contains("4 shards"), "{err}");
    let err = shard_index(None, &env(&[("SLURM_ARRAY_TASK_ID", "x")]), 4)
        .unwrap_err()
        .to_string();
    assert!(err.contains("SLURM_ARRAY_TASK_ID"), "{err}");
}

/// A point mass m at p on the flange adds exactly −J_p(q)ᵀ·m·g to the gravity torques: the
/// parallel-axis merge into the wrist body against the point's own Jacobian. Both sides are sums of
/// a few products of O(1) numbers, so they agree to rounding (1e-9 N·m allowed for 2 kg at 0.1 m).
#[test]
fn a_payload_adds_exactly_its_gravity_torque() {
    let base = SWEEP.split("[sweep]").next().unwrap().to_string();
    let with =
        format!("payload = {{ link = \"tool0\", mass = 2.0, com = [0.03, -0.02, 0.1] }}\n{base}");
    let zero =
        format!("payload = {{ link = \"tool0\", mass = 0.0, com = [0.03, -0.02, 0.1] }}\n{base}");
    let parse = |t: &str| ExperimentSpec::parse(t, "payload.toml").unwrap();
    let a = prepare(&parse(&base), "a").unwrap();
    let b = prepare(&parse(&with), "b").unwrap();
    // A massless payload leaves the model bit for bit.
    assert_eq!(
        prepare(&parse(&zero), "z").unwrap().model.bodies,
        a.model.bodies
    );
    let q = [0.3, -0.9, 1.1, -0.7, -1.2, 0.4];
    let tau = |arm: &armsim_arm::setup::ArmModel| {
        let mut ws = arm.multibody.workspace();
        let mut t = vec![0.0; 6];
        gravity(&arm.multibody, &mut ws, &q, &mut t);
        t
    };
    let (ta, tb) = (tau(&a), tau(&b));
    let mb = &a.multibody;
    let mut ws = mb.workspace();
    forward_kinematics(mb, &mut ws, &q);
    let link = a.model.link_index("tool0").unwrap();
    let pose = link_pose(mb, &ws, link);
    let r = pose.rot * Vector3::new(0.03, -0.02, 0.1);
    let mut jac = DMatrix::zeros(6, 6);
    link_jacobian(mb, &ws, link, &mut jac);
    let force = 2.0 * Vector3::new(0.0, 0.0, -9.81);
    for j in 0..6 {
        let lin = Vector3::new(jac[(0, j)], jac[(1, j)], jac[(2, j)]);
        let ang = Vector3::new(jac[(3, j)], jac[(4, j)], jac[(5, j)]);
        let expected = -(lin + ang.cross(&r)).dot(&force);
        let got = tb[j] - ta[j];
        assert!(
            (got - expected).abs() < 1e-9,
            "joint {j}: {got} against {expected}"
        );
    }
    // The payload loads the shoulder: it shows in the sizing's worst gravity load.
    assert!(b.worst_gravity_load[1].abs() > a.worst_gravity_load[1].abs());
    // A payload on the fixed base is refused, naming the field.
    let err = match prepare(
        &parse(&with.replace("\"tool0\"", "\"base_link\"")),
        "p.toml",
    ) {
        Ok(_) => panic!("a payload on the base was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("payload.link") && err.contains("welded"),
        "{err}"
    );
}

/// A point whose payload the drives cannot hold is a result, `refused` with the sizing rule's
/// message, not a failed sweep; the other points run.
#[test]
fn a_point_the_drives_cannot_hold_is_refused_and_reported() {
    let base = SWEEP.split("[sweep]").next().unwrap().replace(
        "modes = [\"none\", \"nn_fuzzy\"]",
        "modes = [\"none\"]\npayload = { link = \"tool0\", mass = 0.0 }",
    );
    let text = format!(
        "{base}[sweep]\n[[sweep.axes]]\nparameter = \"payload_mass\"\nvalues = [0.0, 500.0]\n"
    );
    let s = spec(&text);
    let tmp = tempfile::tempdir().unwrap();
    let d = SweepDir::create(tmp.path(), plan(&s, "heavy.toml", 1).unwrap(), false).unwrap();
    assert_eq!(run_all(&d, 0, 2), 2);
    assert!(merge(&d, false).unwrap().written);
    let light = d.read_point(0).unwrap();
    let heavy = d.read_point(1).unwrap();
    assert_eq!(light.status, armsim_sweep::point::PointStatus::Ok);
    assert_eq!(heavy.status, armsim_sweep::point::PointStatus::Refused);
    let message = heavy.message.unwrap();
    assert!(message.contains("torque"), "{message}");
    // It names the spec, not the folder the sweep ran in (results must not depend on it).
    assert!(
        message.contains("heavy.toml") && !message.contains(&tmp.path().display().to_string()),
        "{message}"
    );
    let report = std::fs::read_to_string(tmp.path().join("report.md")).unwrap();
    assert!(
        report.contains("1 ran, 1 refused before running"),
        "{report}"
    );
    assert!(
        report.contains("point 1 (payload_mass = 500) refused"),
        "{report}"
    );
    let csv = std::fs::read_to_string(tmp.path().join("results.csv")).unwrap();
    assert!(
        csv.lines().nth(2).unwrap().starts_with("1,500,refused,"),
        "{csv}"
    );
}

/// The bundled sweeps plan: their experiments are valid and their axes what README says.
#[test]
fn the_bundled_sweeps_plan() {
    use armsim_sweep::spec::{BENCH_SWEEP, FRICTION_DRIFT_SWEEP};
    let drift = plan(&spec(FRICTION_DRIFT_SWEEP), "friction_drift.toml", 1).unwrap();
    assert_eq!(drift.points.len(), 30);
    assert_eq!(drift.axes.len(), 3);
    let bench = plan(&spec(BENCH_SWEEP), "bench.toml", 1).unwrap();
    assert_eq!(bench.points.len(), 8);
}

/// With `csv = true` every point keeps its CSVs beside its result, as `armsim run` writes them,
/// moved into place only when the point is done.
#[test]
fn points_keep_their_csvs_when_asked() {
    let base = SWEEP
        .split("[sweep]")
        .next()
        .unwrap()
        .replace("modes = [\"none\", \"nn_fuzzy\"]", "modes = [\"none\"]")
        .replace("repetitions = 2", "repetitions = 1");
    let text = format!("{base}[sweep]\ncsv = true\n[[sweep.axes]]\nparameter = \"damping_ratio\"\nvalues = [0.05, 0.2]\n");
    let s = spec(&text);
    let tmp = tempfile::tempdir().unwrap();
    let d = SweepDir::create(tmp.path(), plan(&s, "csv.toml", 1).unwrap(), false).unwrap();
    assert_eq!(run_all(&d, 0, 2), 2);
    let listing: Vec<String> = walk(tmp.path());
    for i in 0..2 {
        let csv = tmp.path().join(format!("points/{i:06}/none/rep01.csv"));
        let rows = std::fs::read_to_string(&csv)
            .unwrap_or_else(|e| panic!("{}: {e}; {listing:?}", csv.display()))
            .lines()
            .count();
        // 28.2 s at 1 ms, every 10th control period, and the header.
        assert!(
            (2800..=2830).contains(&rows),
            "{rows} rows in {}",
            csv.display()
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path().join("points"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty());
    // The two damping ratios give different drives, so different runs.
    assert_ne!(
        d.read_point(0).unwrap().metrics,
        d.read_point(1).unwrap().metrics
    );
    // Each folder carries the plan's mark; CSVs with another mark, or none, are not this plan's:
    // the merge refuses them naming the folder, and a shard's run counts the point as missing.
    let mark = d.csv_dir(1).join(armsim_sweep::point::CSV_MARK_FILE);
    assert_eq!(std::fs::read_to_string(&mark).unwrap().trim(), d.plan);
    assert!(merge(&d, false).unwrap().written);
    std::fs::write(&mark, "0123456789abcdef\n").unwrap();
    let err = merge(&d, false).unwrap_err().to_string();
    assert!(
        err.contains("000001") && err.contains("another plan") && err.contains("0123456789abcdef"),
        "{err}"
    );
    assert_eq!(d.missing(&[0, 1]), vec![1]);
    std::fs::remove_file(&mark).unwrap();
    let err = merge(&d, false).unwrap_err().to_string();
    assert!(
        err.contains("000001") && err.contains("without this plan's mark"),
        "{err}"
    );
    // Run again, the point replaces the folder and carries the mark.
    assert_eq!(run_all(&d, 0, 2), 1);
    assert_eq!(std::fs::read_to_string(&mark).unwrap().trim(), d.plan);
    assert!(merge(&d, false).unwrap().written);
}

fn walk(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()) {
        let p = e.path();
        out.push(p.display().to_string());
        if p.is_dir() {
            out.extend(walk(&p));
        }
    }
    out
}

/// A manifest edited by hand that drops an axis from a point is refused when the folder is opened,
/// naming the point, instead of failing inside a shard.
#[test]
fn a_manifest_edited_by_hand_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = SweepDir::create(
        tmp.path(),
        plan(&spec(SWEEP), "sweep.toml", 2).unwrap(),
        false,
    )
    .unwrap();
    let path = tmp.path().join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    m["points"][2]["params"]
        .as_object_mut()
        .unwrap()
        .remove("seed");
    std::fs::write(&path, serde_json::to_string(&m).unwrap()).unwrap();
    let err = SweepDir::open(tmp.path()).unwrap_err().to_string();
    assert!(
        err.contains("point 2") && err.contains("manifest.json"),
        "{err}"
    );
    drop(d);
}

/// Two light points of PD alone (a payload axis), for the provenance and path tests.
fn light_sweep(repetitions: usize) -> SweepExperiment {
    let base = SWEEP.split("[sweep]").next().unwrap().replace(
        "modes = [\"none\", \"nn_fuzzy\"]\nrepetitions = 2",
        &format!(
            "modes = [\"none\"]\nrepetitions = {repetitions}\npayload = {{ link = \"tool0\", mass = 0.0 }}"
        ),
    );
    spec(&format!(
        "{base}[sweep]\n[[sweep.axes]]\nparameter = \"payload_mass\"\nvalues = [0.0, 0.5]\n"
    ))
}

#[test]
fn a_merge_refuses_a_point_file_of_another_plan() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let da =
        SweepDir::create(a.path(), plan(&light_sweep(1), "a.toml", 1).unwrap(), false).unwrap();
    // Another experiment (two repetitions) with the same axis values.
    let db =
        SweepDir::create(b.path(), plan(&light_sweep(2), "b.toml", 1).unwrap(), false).unwrap();
    assert_ne!(da.plan, db.plan);
    assert_eq!(run_all(&da, 0, 1), 2);
    let point = da.point_path(0);
    let text = std::fs::read_to_string(&point).unwrap();
    assert!(
        text.contains(&format!("\"plan\":\"{}\"", da.plan)),
        "{text}"
    );
    std::fs::create_dir_all(db.point_path(0).parent().unwrap()).unwrap();
    std::fs::copy(&point, db.point_path(0)).unwrap();
    let err = merge(&db, true).unwrap_err().to_string();
    assert!(
        err.contains("000000.json") && err.contains("another plan"),
        "{err}"
    );
    assert!(!b.path().join("results.jsonl").exists());
    // In its own folder it merges.
    assert!(merge(&da, false).unwrap().written);
}

#[test]
fn a_joint_name_from_a_point_file_never_leaves_the_sweep_folder() {
    let outer = tempfile::tempdir().unwrap();
    let root = outer.path().join("sweep");
    let d = SweepDir::create(&root, plan(&light_sweep(1), "a.toml", 1).unwrap(), false).unwrap();
    assert_eq!(run_all(&d, 0, 1), 2);
    for i in 0..2 {
        let path = d.point_path(i);
        let mut p: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        p["summary"]["joints"][0]["name"] = serde_json::json!("../../X");
        std::fs::write(&path, serde_json::to_string(&p).unwrap()).unwrap();
    }
    assert!(merge(&d, false).unwrap().written);
    // The name became a plain file name inside plots/.
    assert!(root.join("plots/_.._X.png").is_file());
    assert!(!outer.path().join("X.png").exists());
    assert!(!root.join("X.png").exists());
    for i in 0..2 {
        let path = d.point_path(i);
        let mut p: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        p["summary"]["joints"][0]["name"] = serde_json::json!("..");
        std::fs::write(&path, serde_json::to_string(&p).unwrap()).unwrap();
    }
    let err = merge(&d, false).unwrap_err().to_string();
    assert!(
        err.contains("000000.json") && err.contains("joint name"),
        "{err}"
    );
}

#[cfg(unix)]
#[test]
fn points_are_never_written_through_a_symbolic_link_out_of_the_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let elsewhere = tempfile::tempdir().unwrap();
    let root = tmp.path().join("sweep");
    let d = SweepDir::create(&root, plan(&light_sweep(1), "a.toml", 1).unwrap(), false).unwrap();
    std::os::unix::fs::symlink(elsewhere.path(), root.join("points")).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let err = pool
        .install(|| d.run_points(&[0, 1], Some(&cache()), &AtomicBool::new(false), &|_, _| {}))
        .unwrap_err()
        .to_string();
    assert!(err.contains("symbolic link"), "{err}");
    assert_eq!(std::fs::read_dir(elsewhere.path()).unwrap().count(), 0);
}

/// The model-mismatch axes (issue 29): a point's law, load term and compliance reach its spec, and
/// the report compares each mismatched point with its matched one. Two points of PD alone and
/// nn_fuzzy on the small moves: Gomes-Rosa and LuGre.
#[test]
fn the_mismatch_axes_set_the_plant_and_the_report_compares_with_the_matched_point() {
    let text = SWEEP.split("[sweep]").next().unwrap().to_string()
        + "[sweep]\n[[sweep.axes]]\nparameter = \"plant_friction\"\nlaws = [\"gomes_rosa\", \"lugre\"]\n[[sweep.axes]]\nparameter = \"load_friction\"\nvalues = [0.0]\n";
    let s = spec(&text);
    let manifest = plan(&s, "mismatch.toml", 1).unwrap();
    let specs: Vec<_> = manifest
        .points
        .iter()
        .map(|p| armsim_sweep::plan::point_spec(&s.base, &manifest.axes, p))
        .collect();
    assert_eq!(
        specs[0].plant_friction,
        Some(armsim_actuator::FrictionLawKind::GomesRosa)
    );
    assert_eq!(
        specs[1].plant_friction,
        Some(armsim_actuator::FrictionLawKind::Lugre)
    );
    assert_eq!(specs[1].load_friction, Some(0.0));
    assert_eq!(specs[1].trained_on, None, "no axis: the plant's own law");
    // A `trained_on` axis sets the networks' law of each point: the plant-by-training matrix.
    let matrix = SWEEP.split("[sweep]").next().unwrap().to_string()
        + "[sweep]\n[[sweep.axes]]\nparameter = \"plant_friction\"\nlaws = [\"gomes_rosa\", \"stribeck\"]\n[[sweep.axes]]\nparameter = \"trained_on\"\nlaws = [\"gomes_rosa\", \"stribeck\"]\n";
    let m = spec(&matrix);
    let planned = plan(&m, "matrix.toml", 1).unwrap();
    let laws: Vec<_> = planned
        .points
        .iter()
        .map(|p| {
            let s = armsim_sweep::plan::point_spec(&m.base, &planned.axes, p);
            (s.plant_friction.unwrap(), s.trained_on.unwrap())
        })
        .collect();
    use armsim_actuator::FrictionLawKind::{GomesRosa, Stribeck};
    assert_eq!(
        laws,
        [
            (GomesRosa, GomesRosa),
            (GomesRosa, Stribeck),
            (Stribeck, GomesRosa),
            (Stribeck, Stribeck)
        ]
    );
    let tmp = tempfile::tempdir().unwrap();
    let dir = SweepDir::create(&tmp.path().join("mm"), manifest, false).unwrap();
    assert_eq!(run_all(&dir, 0, 2), 2);
    assert!(merge(&dir, false).unwrap().written);
    let report = std::fs::read_to_string(tmp.path().join("mm/report.md")).unwrap();
    let section = report
        .split("## Model mismatch")
        .nth(1)
        .expect("a model-mismatch section");
    assert!(
        section.contains("| plant_friction lugre, load_friction 0 | "),
        "{section}"
    );
    assert!(
        !section.contains("plant_friction gomes_rosa"),
        "the matched point is not a row"
    );
    assert!(
        section.contains("trained on each point's own plant law"),
        "no `trained_on`: {section}"
    );
}
