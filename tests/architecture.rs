//! The crate graph against ARCHITECTURE.md's table: every workspace crate has a row, the row names
//! exactly the armsim crates in its `[dependencies]` (from `cargo metadata`), and each of them is on a
//! row above it, so the dependencies point one way and the table cannot go stale.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The table's rows in order: crate name -> the armsim crates its last column names.
fn table() -> Vec<(String, BTreeSet<String>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let section = text
        .split("## Crates, by layer")
        .nth(1)
        .expect("ARCHITECTURE.md has a \"Crates, by layer\" section");
    let mut rows = Vec::new();
    for line in section.lines().skip_while(|l| !l.starts_with('|')) {
        if !line.starts_with('|') {
            break;
        }
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        let Some(name) = cells
            .get(1)
            .and_then(|c| c.strip_prefix('`'))
            .and_then(|c| c.strip_suffix('`'))
        else {
            continue; // the header and its rule
        };
        assert_eq!(
            cells.len(),
            4,
            "ARCHITECTURE.md row of {name}: four columns"
        );
        let deps = cells[3]
            .split(',')
            .map(str::trim)
            .filter(|d| !d.is_empty() && *d != "—")
            .map(|d| format!("armsim-{d}"))
            .collect();
        rows.push((name.to_string(), deps));
    }
    rows
}

/// Every workspace package -> the workspace packages among its normal dependencies.
fn metadata() -> BTreeMap<String, BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let packages = m["packages"].as_array().unwrap();
    let names: BTreeSet<String> = packages
        .iter()
        .map(|p| p["name"].as_str().unwrap().to_string())
        .collect();
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| d["kind"].is_null())
                .map(|d| d["name"].as_str().unwrap().to_string())
                .filter(|d| names.contains(d))
                .collect();
            (p["name"].as_str().unwrap().to_string(), deps)
        })
        .collect()
}

#[test]
fn architecture_table_matches_the_crate_graph_and_points_one_way() {
    let rows = table();
    let graph = metadata();
    let listed: BTreeSet<&String> = rows.iter().map(|(n, _)| n).collect();
    for name in graph.keys().filter(|n| *n != "armsim-tests") {
        assert!(
            listed.contains(name),
            "{name} is a workspace crate without a row in ARCHITECTURE.md"
        );
    }
    for (k, (name, deps)) in rows.iter().enumerate() {
        let actual = graph.get(name).unwrap_or_else(|| {
            panic!("ARCHITECTURE.md lists {name}, which is not in the workspace")
        });
        assert_eq!(
            deps, actual,
            "ARCHITECTURE.md's row of {name} against its Cargo.toml"
        );
        let above: BTreeSet<&String> = rows[..k].iter().map(|(n, _)| n).collect();
        for d in deps {
            assert!(
                above.contains(d),
                "{name} depends on {d}, which is not on a row above it"
            );
        }
    }
}

#[test]
fn the_arm_knows_no_experiment_built_on_it() {
    // A sweep knows the arm; the arm knows neither sweeps nor robot init, and the paper and
    // identification know no other experiment.
    let graph = metadata();
    let forbidden = [
        (
            "armsim-arm",
            ["armsim-sweep", "armsim-robot", "armsim-paper"],
        ),
        (
            "armsim-paper",
            ["armsim-arm", "armsim-sweep", "armsim-identify"],
        ),
        (
            "armsim-identify",
            ["armsim-arm", "armsim-sweep", "armsim-paper"],
        ),
    ];
    for (name, not) in forbidden {
        for n in not {
            assert!(!graph[name].contains(n), "{name} depends on {n}");
        }
    }
}
