//! `armsim export-compensator`: one joint's trained compensator as a Rust const, a C header or
//! armsim-compensator's blob (docs/guide/firmware.md).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use armsim_arm::export::compensator_params;
use armsim_arm::setup::{default_cache_dir, prepare, train_networks};
use armsim_compensator::blob::{crc32, FORMAT_VERSION};
use armsim_compensator::{encode, CompensatorParams, FuzzyRule, NetworkInput, BLOB_LEN};

/// What `export-compensator` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// A Rust `const` of `armsim_compensator::CompensatorParams` (no decoding on the drive).
    Rust,
    /// A C header with the blob as a static initialiser, for `armsim_comp_init`.
    C,
    /// The blob itself (format 1, checksummed), for a drive that loads it from storage.
    Bin,
}

/// `armsim export-compensator`'s arguments.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// An experiment spec (the gains start at 1) or a run folder (its spec.toml, and its
    /// summary.json's last nn_fuzzy gains)
    pub source: PathBuf,
    /// The joint whose compensator to export
    #[arg(long)]
    pub joint: String,
    /// rust, c or bin
    #[arg(long, value_enum)]
    pub format: ExportFormat,
    /// The file to write [default: standard output; `bin` needs a file]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing file
    #[arg(long)]
    pub force: bool,
}

/// The last nn_fuzzy gains `[+, −]` of `joint` in the run folder `dir`'s summary.json.
fn run_gains(dir: &Path, joint: &str) -> Result<[f64; 2]> {
    let path = dir.join("summary.json");
    let text = crate::read_text(&path)?;
    let summary: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let joints = summary["joints"].as_array().map_or(&[][..], Vec::as_slice);
    let Some(j) = joints.iter().find(|j| j["name"] == joint) else {
        let names: Vec<&str> = joints.iter().filter_map(|j| j["name"].as_str()).collect();
        bail!(
            "{}: no joint `{joint}` in `joints`; its joints: {}",
            path.display(),
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        );
    };
    let last = |sense: &str| -> Result<f64> {
        j["gain"][sense]
            .as_array()
            .and_then(|g| g.last())
            .and_then(serde_json::Value::as_f64)
            .with_context(|| {
                format!(
                    "{}: joint `{joint}` has no nn_fuzzy gain `gain.{sense}` (did the run have nn_fuzzy?)",
                    path.display()
                )
            })
    };
    Ok([last("pos")?, last("neg")?])
}

/// `armsim export-compensator SOURCE --joint J --format F [--out FILE]`.
pub fn export_cmd(a: ExportArgs) -> Result<()> {
    if a.format == ExportFormat::Bin && a.out.is_none() {
        bail!("--format bin: give --out FILE (a blob is not written to a terminal)");
    }
    if let Some(out) = a.out.as_ref().filter(|o| o.is_dir()) {
        bail!(
            "--out {}: a folder: expected the file to write (a folder is never replaced, not even with --force)",
            out.display()
        );
    }
    if let Some(out) = a.out.as_ref().filter(|o| o.exists() && !a.force) {
        bail!(
            "{} already exists: choose another --out or pass --force to replace it",
            out.display()
        );
    }
    let json = a
        .source
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if json && !a.source.is_dir() {
        bail!(
            "{}: a JSON file: expected an experiment spec (TOML) or a run folder (its spec.toml and summary.json); \
             a network's weights alone do not say the joint's torque limit, friction envelope and fuzzy table",
            a.source.display()
        );
    }
    let (spec_path, gains) = if a.source.is_dir() {
        let spec = a.source.join("spec.toml");
        (spec, Some(run_gains(&a.source, &a.joint)?))
    } else {
        (a.source.clone(), None)
    };
    let (spec, source) = crate::run_cmd::load_spec(Some(&spec_path), None)?;
    let mut arm = prepare(&spec, &source)?;
    armsim_arm::export::drive_joint(&arm, &a.joint)
        .with_context(|| format!("{source}: --joint {}", a.joint))?;
    train_networks(&mut arm, default_cache_dir().as_deref())?;
    let params = compensator_params(&arm, &a.joint, gains.unwrap_or([1.0; 2]))
        .with_context(|| format!("{source}: --joint {}", a.joint))?;
    let origin = format!("joint `{}` of {}", a.joint, a.source.display());
    let bytes = match a.format {
        ExportFormat::Bin => encode(&params).to_vec(),
        ExportFormat::C => c_header(&params, &a.joint, &origin).into_bytes(),
        ExportFormat::Rust => rust_const(&params, &a.joint, &origin).into_bytes(),
    };
    match &a.out {
        Some(out) => {
            armsim_output::write_atomic(out, &bytes, a.force)?;
            eprintln!(
                "armsim export-compensator: {origin} -> {} ({} bytes)",
                out.display(),
                bytes.len()
            );
        }
        None => {
            use std::io::Write;
            std::io::stdout().write_all(&bytes)?;
        }
    }
    Ok(())
}

/// `name` as an identifier: letters, digits and `_`, not starting with a digit.
fn identifier(name: &str) -> String {
    let mut id: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert(0, '_');
    }
    id
}

/// A comment that cannot end the comment it is in.
fn safe(text: &str) -> String {
    text.replace("*/", "* /").replace(['\n', '\r'], " ")
}

fn summary_lines(p: &CompensatorParams) -> Vec<String> {
    vec![
        format!(
            "network: 2-{}-1, input {:?}, torque limit {} N·m, gains + {} / − {}",
            p.weights.hidden, p.input, p.bounds.torque_limit, p.initial_gain[0], p.initial_gain[1]
        ),
        format!(
            "rest bound: {}; fuzzy rule {:?}",
            match p.bounds.rest {
                Some(r) => format!(
                    "loop gain {}, below {} rad/s, floor {}",
                    r.loop_gain, r.speed, r.floor
                ),
                None => "none (the paper's law)".into(),
            },
            p.rule
        ),
    ]
}

/// A C header holding the blob as a static initialiser.
fn c_header(p: &CompensatorParams, joint: &str, origin: &str) -> String {
    let blob = encode(p);
    let id = identifier(joint).to_ascii_lowercase();
    let guard = format!("ARMSIM_COMP_{}_H", id.to_ascii_uppercase());
    let crc = crc32(&blob[..BLOB_LEN - 4]);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* Generated by `armsim export-compensator`: {}.",
        safe(origin)
    );
    for line in summary_lines(p) {
        let _ = writeln!(s, " * {}", safe(&line));
    }
    let _ = writeln!(
        s,
        " * Blob format {FORMAT_VERSION}, {BLOB_LEN} bytes, CRC-32 0x{crc:08x}: load it with\n * armsim_comp_init(&state, armsim_comp_{id}, sizeof armsim_comp_{id}). Do not edit. */"
    );
    let _ = writeln!(
        s,
        "#ifndef {guard}\n#define {guard}\n\n#include <stdint.h>\n"
    );
    let _ = writeln!(s, "static const uint8_t armsim_comp_{id}[{BLOB_LEN}] = {{");
    for chunk in blob.chunks(12) {
        let row: Vec<String> = chunk.iter().map(|b| format!("0x{b:02x}")).collect();
        let _ = writeln!(s, "    {},", row.join(", "));
    }
    let _ = writeln!(s, "}};\n\n#endif /* {guard} */");
    s
}

/// An f64 as a Rust literal that reads back to the same bits.
fn lit(x: f64) -> String {
    if x == f64::INFINITY {
        "f64::INFINITY".into()
    } else if x == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        format!("{x:?}")
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or("None".into(), |v| format!("Some({})", lit(v)))
}

fn list(xs: &[f64]) -> String {
    xs.iter().map(|x| lit(*x)).collect::<Vec<_>>().join(", ")
}

/// A Rust const of the parameters (armsim-compensator's types).
fn rust_const(p: &CompensatorParams, joint: &str, origin: &str) -> String {
    let w = &p.weights;
    let s = &w.scaling;
    let b = &p.bounds;
    let id = identifier(joint).to_ascii_uppercase();
    let hw: Vec<String> = w
        .hidden_weights
        .iter()
        .map(|r| format!("[{}, {}]", lit(r[0]), lit(r[1])))
        .collect();
    let rest = match b.rest {
        Some(r) => format!(
            "Some(RestBound {{ loop_gain: {}, speed: {}, floor: {} }})",
            lit(r.loop_gain),
            lit(r.speed),
            lit(r.floor)
        ),
        None => "None".into(),
    };
    let input = match p.input {
        NetworkInput::Resulting => "NetworkInput::Resulting",
        NetworkInput::Motor => "NetworkInput::Motor",
    };
    let rule = match p.rule {
        FuzzyRule::Paper => "FuzzyRule::Paper",
        FuzzyRule::Evidence => "FuzzyRule::Evidence",
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "// Generated by `armsim export-compensator`: {}.",
        origin.replace('\n', " ")
    );
    for line in summary_lines(p) {
        let _ = writeln!(out, "// {}", line.replace('\n', " "));
    }
    let _ = writeln!(
        out,
        "// Use with armsim_compensator::DriveCompensator::new({id}). Do not edit.\n\n\
         use armsim_compensator::{{\n    CompensatorParams, FuzzyRule, FuzzyTable, NetScaling, NetworkInput, RestBound, TorqueBounds,\n    Weights,\n}};\n"
    );
    let _ = writeln!(
        out,
        "/// The compensator of {}.\n#[rustfmt::skip]\npub const {id}: CompensatorParams<f64> = CompensatorParams {{\n    \
         weights: Weights {{\n        hidden: {},\n        hidden_weights: [{}],\n        hidden_bias: [{}],\n        output_weights: [{}],\n        output_bias: {},\n        \
         scaling: NetScaling {{ torque: {}, velocity: {}, friction: {}, velocity_knee: {}, torque_gate: {} }},\n    }},\n    \
         bounds: TorqueBounds {{ torque_limit: {}, friction_envelope: {}, rest: {rest} }},\n    input: {input},\n    \
         table: FuzzyTable {{ error_deg: [{}], factors: [{}] }},\n    rule: {rule},\n    hunting_step: {},\n    initial_gain: [{}],\n}};",
        origin.replace('\n', " "),
        w.hidden,
        hw.join(", "),
        list(&w.hidden_bias),
        list(&w.output_weights),
        lit(w.output_bias),
        lit(s.torque),
        lit(s.velocity),
        lit(s.friction),
        opt(s.velocity_knee),
        opt(s.torque_gate),
        lit(b.torque_limit),
        lit(b.friction_envelope),
        list(&p.table.error_deg),
        list(&p.table.factors),
        opt(p.hunting_step),
        list(&p.initial_gain),
    );
    out
}
