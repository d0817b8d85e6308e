//! The docs against the code: every relative link in README.md, ARCHITECTURE.md and docs/ leads to a
//! file (and a heading, where it names one); every `toml` block is TOML, and the spec, trajectory,
//! sweep and actuator blocks parse as what they show; the outputs reference names every recording
//! column and every key of the default experiment's summary. (The `armsim` command lines in the docs
//! are parsed by the CLI's own parser: crates/armsim-cli/src/doc_check.rs.)

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// README.md, ARCHITECTURE.md and every Markdown file under docs/, as (path, text).
fn pages() -> Vec<(PathBuf, String)> {
    let mut paths = vec![root().join("README.md"), root().join("ARCHITECTURE.md")];
    let mut stack = vec![root().join("docs")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                paths.push(p);
            }
        }
    }
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect()
}

/// The text outside fenced code blocks.
fn prose(text: &str) -> String {
    let mut out = String::new();
    let mut code = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            code = !code;
            continue;
        }
        if !code {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// The fenced blocks of language `lang`.
fn blocks(text: &str, lang: &str) -> Vec<String> {
    let mut out = Vec::new();
    // The block being read, and whether it is one of `lang`'s.
    let mut current: Option<(bool, String)> = None;
    for line in text.lines() {
        let t = line.trim_start();
        if let Some(rest) = t.strip_prefix("```") {
            match current.take() {
                Some((true, b)) => out.push(b),
                Some((false, _)) => {}
                None => current = Some((rest.trim() == lang, String::new())),
            }
            continue;
        }
        if let Some((_, b)) = current.as_mut() {
            b.push_str(line);
            b.push('\n');
        }
    }
    out
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

fn anchors(text: &str) -> BTreeSet<String> {
    prose(text)
        .lines()
        .filter_map(|l| l.strip_prefix('#'))
        .map(|l| slug(l.trim_start_matches('#')))
        .collect()
}

#[test]
fn every_relative_link_leads_to_a_file_and_heading() {
    let mut checked = 0;
    for (page, text) in pages() {
        let prose = prose(&text);
        let mut rest = prose.as_str();
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let Some(end) = rest.find(')') else { break };
            let target = &rest[..end];
            rest = &rest[end..];
            if target.contains("://") || target.starts_with("mailto:") || target.contains(' ') {
                continue;
            }
            let (file, anchor) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target, None),
            };
            let path = if file.is_empty() {
                page.clone()
            } else {
                page.parent().unwrap().join(file)
            };
            assert!(
                path.exists(),
                "{}: the link ({target}) leads to no file",
                page.display()
            );
            if let Some(a) = anchor {
                let t = std::fs::read_to_string(&path).unwrap();
                assert!(
                    anchors(&t).contains(a),
                    "{}: the link ({target}) names no heading of {}",
                    page.display(),
                    path.display()
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 40, "only {checked} links found");
}

#[test]
fn every_toml_block_parses_as_what_it_shows() {
    use armsim_arm::spec::{ExperimentSpec, DEFAULT_SPEC};
    let mut kinds = BTreeSet::new();
    for (page, text) in pages() {
        for block in blocks(&text, "toml") {
            let at = page.display().to_string();
            let v: toml::Table = toml::from_str(&block)
                .unwrap_or_else(|e| panic!("{at}: a toml block is not TOML: {e}\n{block}"));
            if v.contains_key("trajectory") || v.contains_key("robot") {
                // A whole spec.
                ExperimentSpec::parse(&block, &at).unwrap_or_else(|e| panic!("{e}"));
                kinds.insert("spec");
            } else if v.contains_key("sweep") {
                let spec = format!("{DEFAULT_SPEC}\n{block}");
                armsim_sweep::spec::parse_sweep_spec(&spec, &at).unwrap_or_else(|e| panic!("{e}"));
                kinds.insert("sweep");
            } else if v.contains_key("drive") {
                armsim_model::ActuatorFile::parse(&block, Path::new(&at))
                    .unwrap_or_else(|e| panic!("{e}"));
                kinds.insert("actuator");
            } else if block.contains("[[trajectory.segments]]") || v.contains_key("trajectory") {
                kinds.insert("segments");
            } else if v.contains_key("joints") {
                // An actuators.toml fragment: its per-joint tables.
                let joints = v["joints"].as_table().unwrap();
                assert!(!joints.is_empty(), "{at}");
                kinds.insert("actuators");
            } else {
                kinds.insert("other");
            }
        }
    }
    for k in ["spec", "sweep", "actuator"] {
        assert!(kinds.contains(k), "no {k} block found: {kinds:?}");
    }
}

#[test]
fn the_trajectory_guide_segments_run_on_the_default_robot() {
    use armsim_arm::spec::{ExperimentSpec, DEFAULT_SPEC};
    let text = std::fs::read_to_string(root().join("docs/guide/trajectories.md")).unwrap();
    let segments: Vec<String> = blocks(&text, "toml")
        .into_iter()
        .filter(|b| b.contains("[[trajectory.segments]]"))
        .collect();
    assert!(!segments.is_empty());
    // The default spec with its segments replaced by the guide's.
    let head = DEFAULT_SPEC
        .split("[[trajectory.segments]]")
        .next()
        .unwrap();
    for b in segments {
        let spec = format!("{head}\n{b}");
        let s = ExperimentSpec::parse(&spec, "docs/guide/trajectories.md")
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(!s.trajectory.segments.is_empty());
    }
}

#[test]
fn the_outputs_reference_names_every_recording_column_and_summary_key() {
    let text = std::fs::read_to_string(root().join("docs/reference/outputs.md")).unwrap();
    for c in armsim_output::recording::Column::ALL {
        let name = format!("`JOINT.{}`", c.suffix());
        assert!(text.contains(&name), "outputs.md does not name {name}");
    }
    let pinned: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("tests/pinned/default_summary_featherstone.json"))
            .unwrap(),
    )
    .unwrap();
    let keys =
        |v: &serde_json::Value| -> Vec<String> { v.as_object().unwrap().keys().cloned().collect() };
    let mut all = keys(&pinned);
    all.extend(keys(&pinned["joints"][0]));
    all.extend(keys(&pinned["segments"][0]));
    all.extend(keys(&pinned["segments"][0]["joints"][0]));
    for k in all {
        assert!(
            text.contains(&format!("`{k}`")),
            "outputs.md does not name summary.json's `{k}`"
        );
    }
}

/// The documented default of one line of the spec reference's block, `key = value  # … (default V)`:
/// `(default)` means the line's own value; a V that is a TOML value or a bare word is that value;
/// `none` means the key is absent; anything else (a rule, `: actuators.toml`) is prose, skipped.
fn documented_default(line: &str) -> Option<(String, Option<toml::Value>)> {
    let line = line.trim_start_matches('#').trim();
    let (assignment, comment) = line.split_once('#')?;
    let (key, value) = assignment.split_once('=')?;
    let key = key.trim();
    if key.is_empty() || key.contains([' ', '[', '{']) {
        return None;
    }
    let at = comment.find("(default")?;
    let rest = &comment[at + "(default".len()..];
    let v = rest[..rest.find(')')?].trim();
    let parse = |text: &str| -> Option<toml::Value> {
        toml::from_str::<toml::Table>(&format!("x = {text}"))
            .ok()
            .and_then(|t| t.get("x").cloned())
    };
    let expected = if v.is_empty() {
        Some(parse(value.trim())?)
    } else if v == "none" {
        None
    } else if let Some(x) = parse(v) {
        Some(x)
    } else if v.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        Some(toml::Value::String(v.to_string()))
    } else {
        return None;
    };
    Some((key.to_string(), expected))
}

fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
    match (a, b) {
        (toml::Value::Array(x), toml::Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same_value(a, b))
        }
        _ => match (
            a.as_float().or(a.as_integer().map(|i| i as f64)),
            b.as_float().or(b.as_integer().map(|i| i as f64)),
        ) {
            (Some(x), Some(y)) => x == y,
            _ => a == b,
        },
    }
}

#[test]
fn the_spec_reference_states_each_default_as_the_code_has_it() {
    let page = std::fs::read_to_string(root().join("docs/reference/spec.md")).unwrap();
    let block = blocks(&page, "toml").into_iter().next().unwrap();
    // What a spec with nothing but one segment holds: every default filled in.
    let minimal = "[[trajectory.segments]]\nduration = 1.0\nhold = 1.0\ntargets = {}\n";
    let spec = armsim_arm::spec::ExperimentSpec::parse(minimal, "minimal.toml").unwrap();
    // serde fills what is missing from `impl Default`, the one place the defaults are written.
    let mut expected = armsim_arm::spec::ExperimentSpec::default();
    expected.trajectory.segments = spec.trajectory.segments.clone();
    assert_eq!(
        spec, expected,
        "a minimal spec is not `ExperimentSpec::default()`"
    );
    let defaults: toml::Table = toml::from_str(&toml::to_string(&spec).unwrap()).unwrap();
    let mut table: Option<String> = None;
    let mut checked = 0;
    for line in block.lines() {
        let t = line.trim();
        if t.starts_with("[[") {
            table = Some("segments".into()); // a segment's keys are the trajectory guide's
            continue;
        }
        if let Some(name) = t.strip_prefix('[') {
            table = Some(name[..name.find(']').unwrap()].to_string());
            continue;
        }
        let Some((key, expected)) = documented_default(t) else {
            continue;
        };
        let here = match table.as_deref() {
            None => Some(&defaults),
            Some("segments") => continue,
            Some(name) => defaults.get(name).and_then(toml::Value::as_table),
        };
        let actual = here.and_then(|h| h.get(&key));
        let what = format!(
            "docs/reference/spec.md: `{key}` in [{}]",
            table.as_deref().unwrap_or("")
        );
        match (&expected, actual) {
            (None, None) => {}
            (Some(e), Some(a)) => assert!(
                same_value(e, a),
                "{what}: documented default {e}, the code's {a}"
            ),
            (e, a) => panic!("{what}: documented default {e:?}, the code's {a:?}"),
        }
        checked += 1;
    }
    assert!(checked >= 25, "only {checked} documented defaults found");
}
