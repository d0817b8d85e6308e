//! Shared CLI pieces for commands that load a robot.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use armsim_model::robot::resolve_robot;
use armsim_model::RobotModel;

/// The default robot: `robots/ur5/robot.urdf` under the current directory, else in the source tree.
pub fn default_urdf() -> PathBuf {
    let local = PathBuf::from("robots/ur5/robot.urdf");
    if local.is_file() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/ur5/robot.urdf")
    }
}

/// Parses `NAME=DIR`.
pub fn parse_package_path(s: &str) -> Result<(String, PathBuf), String> {
    match s.split_once('=') {
        Some((name, dir)) if !name.is_empty() && !dir.is_empty() => {
            Ok((name.to_string(), PathBuf::from(dir)))
        }
        _ => Err(format!("`{s}`: expected NAME=DIR")),
    }
}

/// Parses `X,Y,Z`.
pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').collect();
    let nums: Result<Vec<f64>, _> = parts.iter().map(|p| p.trim().parse::<f64>()).collect();
    match nums {
        Ok(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => Ok([v[0], v[1], v[2]]),
        _ => Err(format!("`{s}`: expected three numbers X,Y,Z")),
    }
}

/// `--gravity X,Y,Z` [m/s²]: three numbers, each at most 1000 m/s² in size, as a spec's `gravity`.
pub fn parse_gravity(s: &str) -> Result<[f64; 3], String> {
    let g = parse_vec3(s)?;
    if g.iter().any(|x| x.abs() > 1000.0) {
        return Err(format!(
            "`{s}`: expected an acceleration of at most 1000 m/s² on each axis"
        ));
    }
    Ok(g)
}

/// The default of `--gravity`, as clap shows it: [`armsim_dynamics::DEFAULT_GRAVITY`] (a unit test
/// checks that they agree).
pub const DEFAULT_GRAVITY_ARG: &str = "0,0,-9.81";

/// Loads a robot folder (its URDF, package paths and locked joints) or a URDF, with the package
/// paths; prints warnings to stderr when `warn`.
pub fn load(robot: &Path, package_paths: &[(String, PathBuf)], warn: bool) -> Result<RobotModel> {
    load_with(robot, package_paths, warn, false)
}

/// As [`load`], for a model that is only drawn (`armsim snapshot`, `armsim bench render`): a
/// moving link without mass in its subtree is a warning ([`armsim_model::LoadOptions::drawn_only`]).
pub fn load_drawn(
    robot: &Path,
    package_paths: &[(String, PathBuf)],
    warn: bool,
) -> Result<RobotModel> {
    load_with(robot, package_paths, warn, true)
}

fn load_with(
    robot: &Path,
    package_paths: &[(String, PathBuf)],
    warn: bool,
    drawn_only: bool,
) -> Result<RobotModel> {
    let source = resolve_robot(robot, None, package_paths, &[], false)?;
    let locked = source.locked(&Default::default())?;
    let model = source
        .load_model_with(locked, drawn_only)
        .with_context(|| format!("loading {}", source.urdf.display()))?;
    if warn {
        for w in &model.warnings {
            eprintln!("warning: {w}");
        }
    }
    Ok(model)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_gravity_flag_defaults_to_the_standard_gravity_and_refuses_absurd_values() {
        assert_eq!(
            super::parse_gravity(super::DEFAULT_GRAVITY_ARG),
            Ok(armsim_dynamics::DEFAULT_GRAVITY)
        );
        assert!(super::parse_gravity("1e300,0,0").is_err());
        assert!(super::parse_gravity("0,0,-1000").is_ok());
    }
}
