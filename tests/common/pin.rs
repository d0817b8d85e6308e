//! Pinned results: a JSON snapshot under `tests/pinned/NAME.json` that a later run must reproduce
//! to the last bit.
//!
//! Every number (and string, and bool) in the pinned file must be found at the same path in the new
//! value, bit for bit: f64 values go through `serde_json` with `float_roundtrip`, so the text is exact.
//! Keys present now but absent from the pinned file are allowed (new outputs may be added); a key
//! renamed on purpose is mapped with `renames` (old name → new name).
//!
//! Refresh after a deliberate change of the physics or the numerics (and say so in the commit):
//! `ARMSIM_BLESS=1 cargo test --workspace --test arm --test paper pinned` rewrites the files.

use std::path::PathBuf;

use serde_json::Value;

fn pinned_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/pinned")
        .join(format!("{name}.json"))
}

fn walk(path: &str, old: &Value, new: &Value, renames: &[(&str, &str)], diffs: &mut Vec<String>) {
    match (old, new) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in a {
                let key = renames
                    .iter()
                    .find(|(o, _)| o == k)
                    .map_or(k.as_str(), |(_, n)| n);
                match b.get(key) {
                    Some(w) => walk(&format!("{path}.{key}"), v, w, renames, diffs),
                    None => diffs.push(format!("{path}.{k}: missing now")),
                }
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                diffs.push(format!("{path}: length {} then, {} now", a.len(), b.len()));
                return;
            }
            for (i, (v, w)) in a.iter().zip(b).enumerate() {
                walk(&format!("{path}[{i}]"), v, w, renames, diffs);
            }
        }
        (a, b) => {
            if a != b {
                diffs.push(format!("{path}: {a} then, {b} now"));
            }
        }
    }
}

/// Checks `value` against the pinned snapshot `name` (or writes it with `ARMSIM_BLESS=1`).
pub fn check_pinned(name: &str, value: &Value, renames: &[(&str, &str)]) {
    let path = pinned_path(name);
    if std::env::var_os("ARMSIM_BLESS").is_some() {
        let text = serde_json::to_string_pretty(value).unwrap();
        std::fs::write(&path, text + "\n").unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (ARMSIM_BLESS=1 writes it)", path.display()));
    let old: Value = serde_json::from_str(&text).unwrap();
    let mut diffs = Vec::new();
    walk("", &old, value, renames, &mut diffs);
    assert!(
        diffs.is_empty(),
        "{} differs from this run in {} places (first 20):\n{}",
        path.display(),
        diffs.len(),
        diffs
            .iter()
            .take(20)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// A stable 64-bit FNV-1a digest of a sequence of f64 values (their bits), as 16 hex digits: for
/// long series (recorded samples) that are too big to pin value by value.
pub fn digest(values: impl IntoIterator<Item = f64>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in values {
        for b in v.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}
