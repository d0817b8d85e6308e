//! From simulation to firmware (issue 28; docs/guide/firmware.md): a run traces one joint's
//! compensator, `export-compensator` writes it as a blob and a C header, examples/c builds the
//! C ABI as a `no_std`, `panic = "abort"` static library, and a C program replays the run's
//! inputs on it: every motor torque and every fuzzy gain equal to the simulation's bit for bit.
//! Also: the library holds no std or panic symbol, and the header declares what the library
//! exports.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo(p: &str) -> PathBuf {
    std::fs::canonicalize(Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)).unwrap()
}

fn armsim(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_armsim"));
    c.current_dir(dir).env(
        "ARMSIM_CACHE",
        PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("armsim-net-cache"),
    );
    c
}

fn ok(c: &mut Command) -> String {
    let out = c.output().unwrap();
    assert!(
        out.status.success(),
        "{c:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The small-move experiment, nn_fuzzy only, two repetitions, the trace on `joint`. A dead band
/// of 0.01° lets the shoulder pan's gains move (0.997 after the first repetition), so the replay
/// crosses fuzzy updates that change the gain.
fn trace_spec(joint: &str) -> String {
    let base = std::fs::read_to_string(repo("assets/experiments/small_moves.toml")).unwrap();
    let mut spec = base.clone();
    for (from, to) in [
        (
            "robot = \"robots/ur5\"".to_string(),
            format!("robot = {:?}", repo("robots/ur5").display().to_string()),
        ),
        (
            "modes = [\"none\", \"nn\", \"nn_fuzzy\"]".into(),
            "modes = [\"nn_fuzzy\"]\nfuzzy_dead_band_deg = 0.01".into(),
        ),
        ("repetitions = 10".into(), "repetitions = 2".into()),
        ("studies = true".into(), "studies = false".into()),
        (
            "video = true".into(),
            format!("compensator_trace = {joint:?}\nvideo = false"),
        ),
    ] {
        assert!(spec.contains(&from), "small_moves.toml has no `{from}`");
        spec = spec.replacen(&from, &to, 1);
    }
    spec
}

/// `armsim export-compensator SPEC --joint JOINT --format FORMAT --out OUT` in `d`.
fn export(d: &Path, spec: &str, joint: &str, format: &str, out: &str) {
    ok(armsim(d).args([
        "export-compensator",
        spec,
        "--joint",
        joint,
        "--format",
        format,
        "--out",
        out,
    ]));
}

/// Builds examples/c's static library (release: LTO, `panic = "abort"`); its path.
fn static_library() -> PathBuf {
    let target = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("firmware-target");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    ok(Command::new(cargo)
        .args(["build", "--release", "--quiet", "--manifest-path"])
        .arg(repo("examples/c/Cargo.toml"))
        .arg("--target-dir")
        .arg(&target)
        .env_remove("RUSTFLAGS"));
    target.join("release/libarmsim_comp_c.a")
}

fn cc(out: &Path, lib: &Path, defines: &[String]) {
    let c = repo("examples/c");
    ok(Command::new("cc")
        .args(["-O2", "-std=c11", "-Wall", "-Wextra", "-Werror"])
        .args(defines)
        .arg("-I")
        .arg(&c)
        .arg(c.join("replay.c"))
        .arg(lib)
        .args(["-lm", "-o"])
        .arg(out));
}

/// A traced run of `joint` in `d`, its blob, C header and the two replay programs (the blob from a
/// file, and from the header's initialiser); the replay's output from each.
fn replayed(d: &Path, joint: &str) -> (String, String) {
    std::fs::write(d.join("trace.toml"), trace_spec(joint)).unwrap();
    ok(armsim(d).args(["run", "trace.toml", "--out", "run"]));
    for (format, out) in [("bin", "comp.bin"), ("c", "comp.h")] {
        export(d, "trace.toml", joint, format, out);
    }
    let lib = static_library();
    cc(&d.join("replay"), &lib, &[]);
    cc(
        &d.join("replay_h"),
        &lib,
        &[
            format!("-DARMSIM_COMP_HEADER=\"{}\"", d.join("comp.h").display()),
            format!("-DARMSIM_COMP_ARRAY=armsim_comp_{joint}"),
        ],
    );
    let trace = d.join("run/csv/trace");
    let from_file = ok(Command::new(d.join("replay"))
        .arg("comp.bin")
        .arg(&trace)
        .current_dir(d));
    let from_header = ok(Command::new(d.join("replay_h")).arg("-").arg(&trace));
    (from_file, from_header)
}

fn check_bit_for_bit(d: &Path, from_file: &str, from_header: &str) {
    assert_eq!(from_file, from_header);
    let last = from_file.lines().last().unwrap();
    assert!(
        last.starts_with("replayed 2 repetitions:")
            && last.ends_with("0 mismatches (bit-identical)"),
        "{from_file}"
    );
    // Both repetitions ran every period of their trace.
    let trace = d.join("run/csv/trace");
    let periods = |rep: &str| {
        std::fs::read_to_string(trace.join(rep))
            .unwrap()
            .lines()
            .count()
            - 1
    };
    assert!(last.contains(&format!(
        "{} periods, 4 fuzzy updates",
        periods("rep01.csv") + periods("rep02.csv")
    )));
}

/// The shoulder pan: its gains move between the repetitions (the fuzzy updates replayed).
#[test]
fn the_c_abi_replays_a_run_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let joint = "shoulder_pan_joint";
    let (from_file, from_header) = replayed(d, joint);
    check_bit_for_bit(d, &from_file, &from_header);
    assert!(from_file.contains("(adapting)"), "{from_file}");
    // A run folder exports its last gains: what the C replay reached after the updates.
    let header = ok(armsim(d).args([
        "export-compensator",
        "run",
        "--joint",
        joint,
        "--format",
        "rust",
    ]));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("run/summary.json")).unwrap())
            .unwrap();
    let j = summary["joints"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["name"] == joint)
        .unwrap();
    let gain = |s: &str| {
        j["gain"][s]
            .as_array()
            .unwrap()
            .last()
            .unwrap()
            .as_f64()
            .unwrap()
    };
    assert!(
        header.contains(&format!(
            "initial_gain: [{:?}, {:?}]",
            gain("pos"),
            gain("neg")
        )),
        "{header}"
    );
    assert!(gain("pos") != 1.0);
}

/// The shoulder lift carries the arm's weight: its rotor load is far from 0, so the replay must
/// start each repetition from the drive's torque at rest (`armsim_comp_set_applied`), as a drive
/// must at start-up. Also the f32 functions on the same trace: each period from the simulation's
/// applied torque, within the bound derived in [`f32_bound`] of the f64 simulation, and equal bit
/// for bit to `DriveCompensator<f32>` in Rust.
#[test]
fn the_c_abi_replays_a_loaded_joint_and_f32_stays_within_its_bound() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (from_file, from_header) = replayed(d, "shoulder_lift_joint");
    check_bit_for_bit(d, &from_file, &from_header);
    let c32 = ok(Command::new(d.join("replay"))
        .args(["--f32", "comp.bin"])
        .arg(d.join("run/csv/trace"))
        .current_dir(d));
    let last = c32.lines().last().unwrap();
    let rust = f32_replay(d);
    eprintln!(
        "f32: {} periods, largest |dT_m| {:.3e} N·m, at most {:.3} of the bound, {} at a branch switch",
        rust.periods, rust.worst, rust.worst_ratio, rust.switched
    );
    assert!(
        last.ends_with(&format!("hash {:016x}", rust.hash)),
        "the C library's f32 outputs differ from DriveCompensator<f32>'s: {last}"
    );
    let worst: f64 = last
        .split("largest |dT_m| ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (worst - rust.worst).abs() <= 1e-8 * rust.worst,
        "{worst} against {}",
        rust.worst
    );
    assert!(
        rust.beyond == 0 && rust.switched * 1000 <= rust.periods,
        "{} of {} periods beyond the bound, {} at a branch switch",
        rust.beyond,
        rust.periods,
        rust.switched
    );
    // The bound is not vacuous: the largest error reaches a visible part of it.
    assert!(rust.worst_ratio > 0.01, "{}", rust.worst_ratio);
}

#[test]
fn the_static_library_holds_no_std_and_no_panic_path() {
    let lib = static_library();
    let defined = nm("--defined-only", &lib);
    let undefined = nm("--undefined-only", &lib);
    for name in [
        "armsim_comp_init",
        "armsim_comp_step",
        "armsim_comp_end_of_hold",
        "armsim_comp_gain",
    ] {
        assert!(
            defined.contains(&format!(" T {name}")),
            "{name} not exported"
        );
    }
    for line in defined.lines().chain(undefined.lines()) {
        let symbol = line.split_whitespace().last().unwrap_or("");
        // A Rust symbol other than the compensator's own (legacy mangling `_ZN<len><crate>…`, or
        // v0 `_R…`): std's, core's or alloc's; and any panic or unwinding path.
        let rust = symbol.starts_with("_ZN") || symbol.starts_with("_R");
        // An impl of one of the compensator's traits for one of its types or for f32/f64 is its
        // own code too: `_ZN<len>_$LT$armsim_compensator..T$u20$as$u20$armsim_compensator..Trait…`
        // (`<Weights as FrictionEstimate>::estimate`, `<f32 as Real>::asinh`).
        let own_impl = symbol
            .strip_prefix("_ZN")
            .map(|r| r.trim_start_matches(|c: char| c.is_ascii_digit()))
            .and_then(|r| r.strip_prefix("_$LT$"))
            .is_some_and(|r| {
                ["armsim_compensator..", "f32$u20$", "f64$u20$"]
                    .iter()
                    .any(|t| r.starts_with(t))
                    && r.contains("$u20$as$u20$armsim_compensator..")
            });
        let ours = symbol.starts_with("_ZN18armsim_compensator")
            || symbol.starts_with("_ZN13armsim_comp_c")
            || own_impl;
        let bad = (rust && !ours)
            || symbol.contains("std")
            || symbol.contains("panic")
            || symbol.contains("rust_begin_unwind")
            || symbol.contains("rust_eh");
        assert!(!bad, "the static library holds `{symbol}`");
    }
    // What it needs from outside is the C library's: the math of tanh and asinh, and memcpy.
    for needed in ["tanh", "hypot", "log1p"] {
        assert!(undefined.contains(&format!(" U {needed}\n")), "{undefined}");
    }
}

/// The C type of one Rust FFI type as src/lib.rs writes it.
fn c_type(rust: &str) -> String {
    match rust.trim() {
        "*mut ArmsimComp" => "armsim_comp_t *".into(),
        "*const u8" => "const uint8_t *".into(),
        "usize" => "size_t".into(),
        "f64" => "double".into(),
        "i32" => "int32_t".into(),
        "*mut f64" => "double *".into(),
        "*const ArmsimCompWindow" => "const armsim_comp_window_t *".into(),
        "*mut ArmsimComp32" => "armsim_comp32_t *".into(),
        "f32" => "float".into(),
        "*mut f32" => "float *".into(),
        other => panic!("no C type for `{other}`"),
    }
}

#[test]
fn the_header_declares_what_the_library_exports() {
    let lib = std::fs::read_to_string(repo("examples/c/src/lib.rs")).unwrap();
    let header = std::fs::read_to_string(repo("examples/c/armsim_comp.h")).unwrap();
    let flat = lib.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut seen = 0;
    for item in flat.split("pub unsafe extern \"C\" fn ").skip(1) {
        let (name, rest) = item.split_once('(').unwrap();
        let (args, rest) = rest.split_once(')').unwrap();
        let ret = rest
            .trim_start()
            .strip_prefix("->")
            .unwrap()
            .split('{')
            .next()
            .unwrap();
        let params: Vec<String> = args
            .split(',')
            .filter(|a| !a.trim().is_empty())
            .map(|a| {
                let (n, t) = a.split_once(':').unwrap();
                let t = c_type(t);
                let sep = if t.ends_with('*') { "" } else { " " };
                format!("{t}{sep}{}", n.trim())
            })
            .collect();
        let decl = format!("{} {name}({});", c_type(ret), params.join(", "));
        assert!(header.contains(&decl), "armsim_comp.h lacks `{decl}`");
        seen += 1;
    }
    assert_eq!(seen, 10);
    // Every return code and size with the library's value.
    for line in lib.lines() {
        let Some(rest) = line.trim().strip_prefix("pub const ") else {
            continue;
        };
        let (name, value) = rest.split_once(':').unwrap();
        let value = value
            .split('=')
            .nth(1)
            .unwrap()
            .trim()
            .trim_end_matches(';');
        let name = match name {
            "STATE_WORDS" => "ARMSIM_COMP_STATE_WORDS",
            n => n,
        };
        let shown = if value.starts_with('-') {
            format!("({value})")
        } else {
            value.to_string()
        };
        assert!(
            header.contains(&format!("#define {name} {shown}")),
            "armsim_comp.h lacks `#define {name} {shown}`"
        );
    }
    assert!(header.contains(&format!(
        "#define ARMSIM_COMP_BLOB_LEN {}",
        armsim_compensator::BLOB_LEN
    )));
}

/// The Rust export is a `const` that compiles in a crate of its own (armsim-compensator without
/// std, as firmware has it) and equals, bit for bit, what the loader reads from the blob.
#[test]
fn the_rust_export_compiles_and_equals_its_blob() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let joint = "elbow_joint";
    std::fs::write(d.join("spec.toml"), trace_spec(joint)).unwrap();
    std::fs::create_dir_all(d.join("check/src")).unwrap();
    for (format, out) in [("rust", "check/src/comp.rs"), ("bin", "comp.bin")] {
        export(d, "spec.toml", joint, format, out);
    }
    std::fs::write(
        d.join("check/Cargo.toml"),
        format!(
            "[package]\nname = \"check\"\nversion = \"0.1.0\"\nedition = \"2021\"\n\n[dependencies]\narmsim-compensator = {{ path = {:?}, default-features = false }}\n\n[workspace]\n",
            repo("crates/armsim-compensator").display().to_string()
        ),
    )
    .unwrap();
    std::fs::write(
        d.join("check/src/main.rs"),
        "mod comp;\nfn main() {\n    let blob = std::fs::read(std::env::args().nth(1).unwrap()).unwrap();\n    let read = armsim_compensator::decode::<f64>(&blob).unwrap();\n    assert!(read == comp::ELBOW_JOINT, \"the const and the blob differ\");\n    armsim_compensator::DriveCompensator::new(comp::ELBOW_JOINT).unwrap();\n    println!(\"equal\");\n}\n",
    )
    .unwrap();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let target = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("firmware-check-target");
    let out = ok(Command::new(cargo)
        .args(["run", "--quiet", "--manifest-path"])
        .arg(d.join("check/Cargo.toml"))
        .arg("--target-dir")
        .arg(&target)
        .arg("--")
        .arg(d.join("comp.bin"))
        .env_remove("RUSTFLAGS"));
    assert_eq!(out.trim(), "equal");
}

/// The hardware-in-the-loop rehearsal: the elbow's compensator on a 4096-count encoder and on
/// delays of 0-2 periods. Its exact case is the run itself (one repetition whose gains stay at 1 in
/// the dead band, so the rehearsal's gains are the run's): the same RMS error to the bit. Every
/// other case is a different run, and report.md tabulates them all.
#[test]
fn the_rehearsal_puts_one_compensator_on_measurements() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let spec = trace_spec("elbow_joint")
        .replace("fuzzy_dead_band_deg = 0.01\n", "")
        .replace("repetitions = 2", "repetitions = 1")
        .replace("compensator_trace = \"elbow_joint\"\n", "")
        + "\n[rehearsal]\njoint = \"elbow_joint\"\nvelocity_windows = [4]\n";
    std::fs::write(d.join("r.toml"), spec).unwrap();
    ok(armsim(d).args(["run", "r.toml", "--out", "run"]));
    let read = |f: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("run").join(f)).unwrap()).unwrap()
    };
    let (summary, rehearsal) = (read("summary.json"), read("rehearsal.json"));
    let elbow = summary["joints"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["name"] == "elbow_joint")
        .unwrap();
    for j in summary["joints"].as_array().unwrap() {
        for s in ["pos", "neg"] {
            assert_eq!(
                j["gain"][s].as_array().unwrap().last().unwrap(),
                1.0,
                "{}",
                j["name"]
            );
        }
    }
    let cases = rehearsal["cases"].as_array().unwrap();
    let labels: Vec<&str> = cases.iter().map(|c| c["label"].as_str().unwrap()).collect();
    assert_eq!(
        labels,
        [
            "exact",
            "encoder 4096 counts",
            "exact, 1 period(s) late",
            "encoder 4096 counts, 1 period(s) late",
            "exact, 2 period(s) late",
            "encoder 4096 counts, 2 period(s) late",
            "encoder 4096 counts over 4 periods",
        ]
    );
    let rms = |c: &serde_json::Value| c["rms_error_deg"].as_f64().unwrap();
    assert_eq!(
        rms(&cases[0]),
        elbow["rms_error_deg"]["nn_fuzzy"].as_f64().unwrap()
    );
    for c in &cases[1..] {
        assert_ne!(rms(c), rms(&cases[0]), "{}", c["label"]);
        assert!(c["blow_up"].is_null());
    }
    let report = std::fs::read_to_string(d.join("run/report.md")).unwrap();
    assert!(report.contains("## Hardware-in-the-loop rehearsal: `elbow_joint`"));
    assert_eq!(report.matches("| encoder 4096 counts").count(), 4);
}

/// f32's unit roundoff.
const U: f64 = 1.0 / 16_777_216.0;

/// The largest |T_m(f32) − T_m(f64)| one period can have when both start from the same applied
/// torque, first order in u = 2⁻²⁴, at the period's f64 inputs (`tc`, `v`, `load`, `applied`)
/// and gains (`g64`, the simulation's; `g32`, the f32 compensator's after its own updates):
///
/// - the forward pass at the same inputs: armsim-compensator's `rounding::forward_pass_bound`,
///   `s_f (Σ_j |o_j| (7u A_j + 2u) + (H + 3) u (|b| + Σ_j |o_j h_j|))`;
/// - the inputs' own rounding: `T_in = T_m − load` carries `u(|T_m| + |load| + |T_in|)` and moves
///   the estimate by at most `L_T` times that, `L_T = s_f Σ|o_j W_j0| / s_T` (tanh is
///   1-Lipschitz, the gate at most 1); θ̇_r carries `u|θ̇_r|`, times `L_v = s_f (Σ|o_j W_j1| x₁' +
///   Σ|o_j W_j0| |T_in| 1.5/(s_T v_g))`, with `x₁' = 1/s_v` (linear) or `1/(k asinh(s_v/k))` (the
///   speed map's steepest, at 0) and the gate's steepest slope 1.5/v_g;
/// - the gain: `g·δN̂ + N̂|g₃₂ − g₆₄| + u g N̂`;
/// - the rest bound's cap and floor, `a|T_in|`: `a δT_in + 2u a |T_in|`;
/// - `T_c` rounded, the sum and the clamps (1-Lipschitz): `u|T_c| + u(|T_c| + g N̂)`.
///
/// The test allows twice this for the second-order terms. It does not hold across a branch of the
/// hold's law (the one-sided compensation where `T_c − load` changes sign between the two
/// precisions, the rest bound where |θ̇_r| is at its speed): those periods are counted apart.
#[allow(clippy::too_many_arguments)]
fn f32_bound(
    p: &armsim_compensator::CompensatorParams<f64>,
    tc: f64,
    v: f64,
    load: f64,
    applied: f64,
    g64: f64,
    g32: f64,
) -> f64 {
    let w = &p.weights;
    let s = &w.scaling;
    let input = match p.input {
        armsim_compensator::NetworkInput::Resulting => applied - load,
        armsim_compensator::NetworkInput::Motor => applied,
    };
    let forward = armsim_compensator::rounding::forward_pass_bound(w, input, v);
    let (sum0, sum1) = (0..w.hidden).fold((0.0, 0.0), |(s0, s1), j| {
        let [a, b] = w.hidden_weights[j];
        let o = w.output_weights[j];
        (s0 + (o * a).abs(), s1 + (o * b).abs())
    });
    let lip_t = s.friction * sum0 / s.torque;
    let dx1 = match s.velocity_knee {
        None => 1.0 / s.velocity,
        Some(k) => 1.0 / (k * (s.velocity / k).asinh()),
    };
    let dx0 = s
        .torque_gate
        .map_or(0.0, |vg| input.abs() / s.torque * 1.5 / vg);
    let lip_v = s.friction * (sum1 * dx1 + sum0 * dx0);
    let d_input = U * (applied.abs() + load.abs() + input.abs());
    let d_net = forward + lip_t * d_input + lip_v * U * v.abs();
    let net = w.predict(input, v).abs();
    let mut d_comp = g64 * d_net + net * (g32 - g64).abs() + U * g64 * net;
    if let Some(r) = p.bounds.rest {
        d_comp += r.loop_gain * d_input + 2.0 * U * r.loop_gain * input.abs();
    }
    U * tc.abs() + d_comp + U * (tc.abs() + g64 * net)
}

struct F32Replay {
    periods: usize,
    hash: u64,
    worst: f64,
    worst_ratio: f64,
    beyond: usize,
    switched: usize,
}

/// What replay.c's `--f32` does, in Rust with `DriveCompensator<f32>`, with the bound checked at
/// every period.
fn f32_replay(d: &Path) -> F32Replay {
    use armsim_compensator::{decode, DriveCompensator, ReferencePhase, Sense, WindowQuality};
    let blob = std::fs::read(d.join("comp.bin")).unwrap();
    let p64 = decode::<f64>(&blob).unwrap();
    let mut c32 = DriveCompensator::new(decode::<f32>(&blob).unwrap()).unwrap();
    let trace = d.join("run/csv/trace");
    let updates = std::fs::read_to_string(trace.join("updates.csv")).unwrap();
    let mut out = F32Replay {
        periods: 0,
        hash: 14_695_981_039_346_656_037,
        worst: 0.0,
        worst_ratio: 0.0,
        beyond: 0,
        switched: 0,
    };
    let sense_of = |s: &str| {
        if s == "1" {
            Sense::Positive
        } else {
            Sense::Negative
        }
    };
    for rep in 1.. {
        let Ok(text) = std::fs::read_to_string(trace.join(format!("rep{rep:02}.csv"))) else {
            break;
        };
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let num = |i: usize| f[i].parse::<f64>().unwrap();
            let (tc, v, load, gain, applied, expected) =
                (num(4), num(5), num(6), num(7), num(8), num(9));
            let holding = f[2] == "1";
            let sense = sense_of(f[3]);
            let phase = if holding {
                ReferencePhase::Holding
            } else {
                ReferencePhase::Moving
            };
            c32.set_applied(applied as f32).unwrap();
            let g32 = c32.gain(sense);
            let t32 = c32
                .step(tc as f32, v as f32, load as f32, phase, sense)
                .unwrap();
            for b in t32.to_bits().to_le_bytes() {
                out.hash ^= u64::from(b);
                out.hash = out.hash.wrapping_mul(1_099_511_628_211);
            }
            out.periods += 1;
            let diff = (f64::from(t32) - expected).abs();
            out.worst = out.worst.max(diff);
            // A branch of the hold's law taken differently in the two precisions.
            let rest = p64.bounds.rest;
            let servo32 = tc as f32 - load as f32;
            let servo_flip = holding && ((tc - load) > 0.0) != (servo32 > 0.0);
            let speed_flip =
                rest.is_some_and(|r| (v.abs() < r.speed) != ((v as f32).abs() < r.speed as f32));
            if servo_flip || speed_flip {
                out.switched += 1;
                continue;
            }
            let b = f32_bound(&p64, tc, v, load, applied, gain, f64::from(g32));
            out.worst_ratio = out.worst_ratio.max(diff / b);
            if diff > 2.0 * b {
                out.beyond += 1;
            }
        }
        for line in updates
            .lines()
            .skip(1)
            .filter(|l| l.starts_with(&format!("{rep},")))
        {
            let f: Vec<&str> = line.split(',').collect();
            let window = WindowQuality {
                saturated: f[4] == "1",
                settled: f[5] == "1",
                hunting: f[6] == "1",
                swing_deg: f[7].parse::<f64>().unwrap() as f32,
            };
            let sense = sense_of(f[1]);
            c32.end_of_hold(f[2].parse::<f64>().unwrap() as f32, sense, window)
                .unwrap();
        }
    }
    out
}

/// The Cortex-M4F target the firmware tests build for.
const THUMB: &str = "thumbv7em-none-eabihf";

/// Builds `manifest` (relative to the repository) for [`THUMB`] in release into the test's
/// `target_dir`, and returns the folder its outputs are in; `None`, saying so, where the target is
/// not installed.
fn build_for_cortex_m4f(manifest: &str, target_dir: &str) -> Option<PathBuf> {
    let sysroot = Command::new("rustc")
        .args(["--print", "sysroot"])
        .output()
        .unwrap();
    let sysroot = String::from_utf8_lossy(&sysroot.stdout).trim().to_string();
    if !Path::new(&sysroot).join("lib/rustlib").join(THUMB).is_dir() {
        eprintln!("skipped: the {THUMB} target is not installed (rustup target add {THUMB})");
        return None;
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(target_dir);
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    ok(Command::new(cargo)
        .args(["build", "--release", "--quiet", "--target", THUMB])
        .arg("--manifest-path")
        .arg(repo(manifest))
        .arg("--target-dir")
        .arg(&dir)
        .env_remove("RUSTFLAGS"));
    Some(dir.join(THUMB).join("release"))
}

/// The static library built for a Cortex-M4F (`thumbv7em-none-eabihf`, hard float): the
/// compensator compiles for a microcontroller without std, and what it needs from outside is the C
/// math library, the ARM EABI's run-time helpers (software doubles, memory) and compiler-rt's, with
/// no Rust std or panic symbol. Skipped, saying so, where the target is not installed (`.ci/run`
/// installs it with rustup).
#[test]
fn the_static_library_builds_for_a_cortex_m4f() {
    let Some(out) = build_for_cortex_m4f("examples/c/Cargo.toml", "firmware-thumb") else {
        return;
    };
    let lib = out.join("libarmsim_comp_c.a");
    let defined = nm("--defined-only", &lib);
    let undefined = nm("--undefined-only", &lib);
    assert!(defined.contains(" T armsim_comp32_step"), "{defined}");
    for symbol in undefined.lines().filter_map(|l| symbol_of(l, "U")) {
        let allowed = symbol.starts_with("__aeabi_")
            || symbol.starts_with("__compilerrt")
            || ["tanh", "tanhf", "hypot", "hypotf", "log1p", "log1pf"].contains(&symbol)
            || ["fmax", "fmaxf", "fmin", "fminf", "memcpy", "memset"].contains(&symbol);
        assert!(allowed, "the Cortex-M4F library needs `{symbol}`");
    }
    for symbol in defined.lines().filter_map(|l| symbol_of(l, "")) {
        assert!(
            !(symbol.contains("panic") || symbol.contains("std") || symbol.contains("rust_eh")),
            "the Cortex-M4F library holds `{symbol}`"
        );
    }
}

/// The bare Cortex-M4F program that scripts/cortex_m4_cycles.py runs on an emulated M4
/// (examples/cortex-m4: the C ABI, the `libm` crate as the C math library, a minimal linker
/// script) links completely: every C ABI entry point is defined and no symbol is left undefined,
/// so the compensator needs nothing from a firmware but its math library. Skipped, saying so,
/// where the target is not installed.
#[test]
fn the_compensator_links_into_a_bare_cortex_m4f_program() {
    let Some(out) = build_for_cortex_m4f("examples/cortex-m4/Cargo.toml", "firmware-m4") else {
        return;
    };
    let elf = out.join("armsim-comp-m4");
    let defined = nm("--defined-only", &elf);
    for name in [
        "armsim_comp_init",
        "armsim_comp_step",
        "armsim_comp32_init",
        "armsim_comp32_step",
    ] {
        assert!(
            defined.contains(&format!(" T {name}")),
            "{name} not in the program"
        );
    }
    let undefined = nm("--undefined-only", &elf);
    assert!(
        undefined.trim().is_empty(),
        "the program leaves undefined: {undefined}"
    );
}

/// `nm OPTION FILE`'s output (`--defined-only` or `--undefined-only`).
fn nm(option: &str, file: &Path) -> String {
    ok(Command::new("nm").arg(option).arg(file))
}

/// The symbol of one line of `nm` output (`[ADDRESS] TYPE NAME`) whose type is `kind` (any, where
/// empty); `None` for a member's `name.o:` header or nm's notes.
fn symbol_of<'a>(line: &'a str, kind: &str) -> Option<&'a str> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let (ty, name) = match words.as_slice() {
        [ty, name] | [_, ty, name] => (*ty, *name),
        _ => return None,
    };
    let is_type = ty.len() == 1 && ty.chars().all(|c| c.is_ascii_alphabetic());
    (is_type && (kind.is_empty() || ty == kind)).then_some(name)
}
