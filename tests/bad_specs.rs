//! The bad-spec corpus (tests/bad_specs/*.toml): each file is a bundled experiment (the small moves or the real-speed cycle) with one field
//! made bad (NaN, ±inf, zero, negative, huge, a wrong type, an unknown or missing key, a work
//! ceiling crossed). Each must be refused before any simulation, in one line that names the file
//! and the field (`# expect:` on the file's first line), within seconds.

use std::path::Path;
use std::time::{Duration, Instant};

use armsim_arm::setup::prepare;
use armsim_arm::spec::ExperimentSpec;

fn refusal(path: &Path) -> Result<String, String> {
    let text = std::fs::read_to_string(path).unwrap();
    let source = path.display().to_string();
    match ExperimentSpec::parse(&text, &source) {
        Err(e) => Ok(e.to_string()),
        Ok(spec) => match prepare(&spec, &source) {
            Err(e) => Ok(e.to_string()),
            Ok(_) => Err(format!("{source}: accepted")),
        },
    }
}

#[test]
fn every_bad_spec_is_refused_in_one_line_naming_the_file_and_field() {
    let mut files: Vec<_> = std::fs::read_dir("tests/bad_specs")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() > 100, "corpus of {} files", files.len());
    let mut failures = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{}: no `# expect:` line", path.display()));
        let start = Instant::now();
        match refusal(path) {
            Err(e) => failures.push(e),
            Ok(message) => {
                let name = path.display().to_string();
                let ok = message.contains(expect)
                    && message.contains(&name)
                    && !message.contains('\n')
                    && start.elapsed() < Duration::from_secs(10);
                if !ok {
                    failures.push(format!("{name}: expected `{expect}`, got: {message}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
