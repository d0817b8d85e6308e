//! The docs against the parser: docs/reference/cli.md is every command's `--help`, generated here
//! (`ARMSIM_BLESS=1 cargo test -p armsim-cli doc_check` writes it), and every `armsim` command line in
//! a shell block of README.md and docs/ parses.

use std::path::{Path, PathBuf};

use clap::{CommandFactory, Parser};

use super::Cli;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every command's long help, depth first, as Markdown.
fn reference() -> String {
    fn walk(cmd: &mut clap::Command, path: &str, out: &mut String) {
        let name = if path.is_empty() {
            "armsim".to_string()
        } else {
            format!("{path} {}", cmd.get_name())
        };
        let help = cmd.render_long_help().to_string();
        out.push_str(&format!(
            "## `{name}`\n\n```text\n{}\n```\n\n",
            help.trim_end()
        ));
        let mut subs: Vec<clap::Command> = cmd
            .get_subcommands()
            .filter(|s| s.get_name() != "help")
            .cloned()
            .collect();
        for s in &mut subs {
            walk(s, &name, out);
        }
    }
    let mut cmd = Cli::command().bin_name("armsim");
    cmd.build();
    let mut out = String::from(
        "# The command line\n\nEvery command's `--help`, generated from the parser by `ARMSIM_BLESS=1 cargo test -p armsim-cli\ndoc_check` (a test fails when this page and the parser differ). `armsim` is\n`cargo run --release -p armsim-cli --`, or `target/release/armsim` after a build.\n\n",
    );
    walk(&mut cmd, "", &mut out);
    out.trim_end().to_string() + "\n"
}

#[test]
fn the_cli_reference_is_the_parsers_help() {
    let path = repo().join("docs/reference/cli.md");
    let now = reference();
    if std::env::var_os("ARMSIM_BLESS").is_some() {
        std::fs::write(&path, &now).unwrap();
    }
    let written = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        written == now,
        "docs/reference/cli.md differs from the parser's help: run `ARMSIM_BLESS=1 cargo test -p armsim-cli doc_check`"
    );
}

/// The words of a shell line (single and double quotes group; no expansion).
fn words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quote: Option<char> = None;
    let mut any = false;
    for c in line.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => cur.push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                any = true;
            }
            (None, c) if c.is_whitespace() => {
                if any || !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
                any = false;
            }
            (None, c) => cur.push(c),
        }
    }
    if any || !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// The armsim arguments of a documented shell line, if it runs armsim (after any `VAR=value`);
/// synopses (with `[`, `|` or `...`) are not command lines.
fn armsim_args(line: &str) -> Option<Vec<String>> {
    let line = line.split(" #").next().unwrap_or("").trim();
    if line.contains(['[', ']', '|', '…']) || line.contains("...") {
        return None;
    }
    let w = words(line);
    let mut i = w
        .iter()
        .position(|x| !x.contains('=') || x.starts_with('-'))?;
    let head = w.get(i)?.as_str();
    if head == "armsim" || head.ends_with("/armsim") {
        i += 1;
    } else if w[i..].starts_with(&[
        "cargo".into(),
        "run".into(),
        "--release".into(),
        "-p".into(),
        "armsim-cli".into(),
        "--".into(),
    ]) {
        i += 6;
    } else {
        return None;
    }
    let mut args = vec!["armsim".to_string()];
    args.extend(w[i..].iter().cloned());
    Some(args)
}

#[test]
fn every_documented_command_line_parses() {
    let mut files = vec![repo().join("README.md")];
    let mut stack = vec![repo().join("docs")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                files.push(p);
            }
        }
    }
    let mut parsed = 0;
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let mut shell = false;
        let mut joined = String::new();
        for line in text.lines() {
            let t = line.trim_start();
            if let Some(lang) = t.strip_prefix("```") {
                shell = !shell && matches!(lang.trim(), "sh" | "bash" | "shell");
                continue;
            }
            if !shell {
                continue;
            }
            // A line continued with `\` is one command.
            if let Some(head) = line.strip_suffix('\\') {
                joined.push_str(head);
                continue;
            }
            joined.push_str(line);
            let full = std::mem::take(&mut joined);
            let Some(args) = armsim_args(&full) else {
                continue;
            };
            if let Err(e) = Cli::try_parse_from(&args) {
                panic!("{}: `{}` does not parse:\n{e}", f.display(), full.trim());
            }
            parsed += 1;
        }
    }
    assert!(parsed >= 10, "only {parsed} command lines found");
}

#[test]
fn shell_words_and_armsim_lines_are_found() {
    assert_eq!(words("a 'b c' \"d\" ''"), ["a", "b c", "d", ""]);
    assert_eq!(
        armsim_args("ARMSIM_CACHE=x armsim run a.toml --out 'my dir'  # comment"),
        Some(vec![
            "armsim".into(),
            "run".into(),
            "a.toml".into(),
            "--out".into(),
            "my dir".into()
        ])
    );
    assert_eq!(
        armsim_args("cargo run --release -p armsim-cli -- paper --seed 2"),
        Some(vec![
            "armsim".into(),
            "paper".into(),
            "--seed".into(),
            "2".into()
        ])
    );
    assert_eq!(armsim_args("armsim run [SPEC.toml]"), None);
    assert_eq!(armsim_args("cargo test --workspace"), None);
}
