//! Functions a reader can hold: no function in a library crate (every crate but armsim-cli) is over
//! [`LIMIT`] lines, counted from its `fn` to its closing brace, except those in [`STILL_LONG`], which
//! may not grow; and none in the CLI either. One over [`REASON_LIMIT`] lines says why in a comment
//! line `// Long: …` (or a doc line "Long by design: …") among the comments and attributes right
//! above it. The scanner skips comments, strings and character
//! literals, so braces inside them do not count.

use std::path::{Path, PathBuf};

/// The most lines a function may have.
const LIMIT: usize = 150;

/// Over this many lines a function states its reason (`// Long: …` above it).
const REASON_LIMIT: usize = 120;

/// Functions still over the limit, with their length when this list was last cut: each may shrink
/// (then lower its figure or drop it), never grow. (file, function, lines)
const STILL_LONG: &[(&str, &str, usize)] = &[];

fn sources() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("crates")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                // Sources only: a crate's tests, benches and examples are not library code.
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                if !["tests", "benches", "examples", "target"].contains(&name.as_str()) {
                    stack.push(p);
                }
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// `text` with comments, strings and character literals blanked (newlines kept).
fn code_only(text: &str) -> Vec<u8> {
    let s = text.as_bytes();
    let mut out = s.to_vec();
    let blank = |out: &mut Vec<u8>, a: usize, b: usize| {
        for c in &mut out[a..b.min(s.len())] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    };
    let mut i = 0;
    while i < s.len() {
        let rest = &s[i..];
        if rest.starts_with(b"//") {
            let end = rest
                .iter()
                .position(|&c| c == b'\n')
                .map_or(s.len(), |k| i + k);
            blank(&mut out, i, end);
            i = end;
        } else if rest.starts_with(b"/*") {
            let end = rest
                .windows(2)
                .position(|w| w == b"*/")
                .map_or(s.len(), |k| i + k + 2);
            blank(&mut out, i, end);
            i = end;
        } else if (rest.starts_with(b"r\"") || rest.starts_with(b"r#"))
            && (i == 0 || !(s[i - 1].is_ascii_alphanumeric() || s[i - 1] == b'_'))
        {
            let hashes = rest[1..].iter().take_while(|&&c| c == b'#').count();
            if rest.get(1 + hashes) != Some(&b'"') {
                i += 1;
                continue;
            }
            let mut close = vec![b'"'];
            close.extend(std::iter::repeat_n(b'#', hashes));
            let start = i + 2 + hashes;
            let end = s[start..]
                .windows(close.len())
                .position(|w| w == close.as_slice())
                .map_or(s.len(), |k| start + k + close.len());
            blank(&mut out, i, end);
            i = end;
        } else if rest[0] == b'"' {
            let mut j = i + 1;
            while j < s.len() && s[j] != b'"' {
                j += if s[j] == b'\\' { 2 } else { 1 };
            }
            blank(&mut out, i, j + 1);
            i = j + 1;
        } else if rest[0] == b'\'' {
            // A character literal ('x', '\n', '\u{..}', a multi-byte char), not a lifetime.
            let close = if rest.get(1) == Some(&b'\\') {
                rest.iter().skip(2).position(|&c| c == b'\'').map(|k| k + 2)
            } else {
                let ch = std::str::from_utf8(&rest[1..rest.len().min(5)])
                    .ok()
                    .or_else(|| {
                        (2..5)
                            .rev()
                            .find_map(|n| std::str::from_utf8(&rest[1..rest.len().min(n)]).ok())
                    })
                    .and_then(|t| t.chars().next())
                    .map_or(1, char::len_utf8);
                (rest.get(1 + ch) == Some(&b'\'')).then_some(1 + ch)
            };
            match close {
                Some(k) => {
                    blank(&mut out, i, i + k + 1);
                    i += k + 1;
                }
                None => i += 1,
            }
        } else {
            i += 1;
        }
    }
    out
}

/// Every function with a body in `text`: (name, first line, lines).
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let t = code_only(text);
    let line_of = |k: usize| t[..k].iter().filter(|&&c| c == b'\n').count() + 1;
    let mut out = Vec::new();
    let mut i = 0;
    while i + 3 < t.len() {
        let is_fn = &t[i..i + 3] == b"fn "
            && (i == 0 || !(t[i - 1].is_ascii_alphanumeric() || t[i - 1] == b'_'));
        if !is_fn {
            i += 1;
            continue;
        }
        let name: String = t[i + 3..]
            .iter()
            .skip_while(|c| c.is_ascii_whitespace())
            .take_while(|c| c.is_ascii_alphanumeric() || **c == b'_')
            .map(|&c| c as char)
            .collect();
        // The body starts at the first `{` outside parentheses and brackets; a `;` first means none.
        let mut k = i + 3;
        let mut depth = 0i32;
        let mut body = None;
        while k < t.len() {
            match t[k] {
                b'(' | b'[' => depth += 1,
                b')' | b']' => depth -= 1,
                b';' if depth == 0 => break,
                b'{' if depth == 0 => {
                    body = Some(k);
                    break;
                }
                _ => {}
            }
            k += 1;
        }
        if let Some(open) = body {
            let mut d = 0;
            let mut e = open;
            while e < t.len() {
                match t[e] {
                    b'{' => d += 1,
                    b'}' => {
                        d -= 1;
                        if d == 0 {
                            break;
                        }
                    }
                    _ => {}
                }
                e += 1;
            }
            let (a, b) = (line_of(i), line_of(e));
            out.push((name, a, b - a + 1));
        }
        i += 3;
    }
    out
}

#[test]
fn the_scanner_counts_from_fn_to_its_brace() {
    let text = "fn a() {\n    let s = \"}\"; // }\n    let c = '}';\n    let r = r#\"}\"#;\n}\nfn b<'x>(v: &'x [u8; 2]) -> u8 { v[0] }\nfn c();\n";
    assert_eq!(
        functions(text),
        vec![("a".to_string(), 1, 5), ("b".to_string(), 6, 1)]
    );
}

#[test]
fn no_function_is_over_the_limit_or_grew() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut too_long = Vec::new();
    let mut listed_seen = Vec::new();
    for path in sources() {
        let rel = path
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let text = std::fs::read_to_string(&path).unwrap();
        for (name, line, lines) in functions(&text) {
            if lines <= LIMIT {
                continue;
            }
            match STILL_LONG.iter().find(|(f, n, _)| *f == rel && *n == name) {
                Some((_, _, was)) if lines <= *was => listed_seen.push((rel.clone(), name)),
                Some((_, _, was)) => too_long.push(format!(
                    "{rel}:{line} `{name}` grew to {lines} lines (listed at {was})"
                )),
                None => too_long.push(format!(
                    "{rel}:{line} `{name}` is {lines} lines (limit {LIMIT})"
                )),
            }
        }
    }
    assert!(too_long.is_empty(), "{}", too_long.join("\n"));
    for (f, n, _) in STILL_LONG {
        assert!(
            listed_seen.iter().any(|(a, b)| a == f && b == n),
            "{f} `{n}` is no longer over the limit: drop it from STILL_LONG"
        );
    }
}

/// Whether the comment and attribute lines right above line `line` (1-based) of `text` hold a
/// `// Long:` reason.
fn states_a_reason(text: &str, line: usize) -> bool {
    text.lines()
        .take(line - 1)
        .collect::<Vec<_>>()
        .iter()
        .rev()
        .map(|l| l.trim())
        .take_while(|l| l.starts_with("//") || l.starts_with("#["))
        .any(|l| l.starts_with("// Long:") || l.contains("Long by design"))
}

#[test]
fn a_function_over_the_reason_limit_says_why() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut silent = Vec::new();
    for path in sources() {
        let rel = path
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let text = std::fs::read_to_string(&path).unwrap();
        for (name, line, lines) in functions(&text) {
            if lines > REASON_LIMIT && !states_a_reason(&text, line) {
                silent.push(format!("{rel}:{line} `{name}` is {lines} lines"));
            }
        }
    }
    assert!(
        silent.is_empty(),
        "over {REASON_LIMIT} lines without a `// Long: …` reason above:\n{}",
        silent.join("\n")
    );
}

#[test]
fn a_reason_is_read_from_the_lines_right_above() {
    let text = "/// Doc.\n// Long: a table of checks, one per field.\n#[allow(x)]\nfn f() {}\n\n// Long: not this one\nstruct S;\nfn g() {}\n";
    assert!(states_a_reason(text, 4));
    assert!(!states_a_reason(text, 8));
}
