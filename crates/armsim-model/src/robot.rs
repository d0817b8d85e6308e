//! Where a robot comes from: a robot folder or a URDF path, its actuators file, its package paths and
//! its locked joints, resolved the same way for `armsim run`, `snapshot` and `render`.
//!
//! A robot folder holds `actuators.toml` and either `robot.urdf` or a `robot.toml` that refers to a
//! URDF elsewhere (as `armsim robot init` writes it, so that the user's URDF is never copied and its
//! relative and `package://` meshes keep resolving):
//!
//! ```toml
//! urdf = "../xarm_description/urdf/xarm6.urdf"   # relative to this folder
//! [package_paths]
//! xarm_description = "../xarm_description"        # relative to this folder
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::{load_urdf, ActuatorsFile, LoadOptions, ModelError, PackagePaths, RobotModel};
use serde::{Deserialize, Serialize};

/// `robot.toml` of a robot folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// The URDF, relative to the folder.
    pub urdf: PathBuf,
    /// `package://NAME/...` lookups, NAME → folder relative to the robot folder.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub package_paths: BTreeMap<String, PathBuf>,
}

/// What went wrong finding a robot.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// The robot path is neither a robot folder nor a URDF.
    #[error("`robot` = {robot:?}: {message}")]
    NotFound {
        /// The path as given.
        robot: String,
        /// What was looked for.
        message: String,
    },
    /// `robot.toml` could not be read or parsed.
    #[error("{path}: {message}")]
    RobotFile {
        /// The file.
        path: String,
        /// The parser's message, with the line where it has one.
        message: String,
    },
    /// The URDF or the actuators file.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// A robot's files, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSource {
    /// The URDF.
    pub urdf: PathBuf,
    /// The actuators file (`None` where the caller does not need one: rendering a bare URDF).
    pub actuators: Option<PathBuf>,
    /// Package lookups, in order: the caller's (flags), then the environment's `ROS_PACKAGE_PATH`,
    /// then the spec's and the robot folder's.
    pub package_paths: PackagePaths,
}

/// Finds the robot at `robot` (a folder or a URDF file). `actuators` overrides the folder's
/// `actuators.toml`; for a URDF path it is required where `need_actuators`. `flags` are the
/// `--package-path` flags, `later` the spec's `package_paths` (already resolved), searched after
/// `ROS_PACKAGE_PATH`.
pub fn resolve_robot(
    robot: &Path,
    actuators: Option<&Path>,
    flags: &[(String, PathBuf)],
    later: &[(String, PathBuf)],
    need_actuators: bool,
) -> Result<RobotSource, RobotError> {
    let mut package_paths = PackagePaths::from_flags_and_env(flags);
    package_paths.fallback.extend(later.iter().cloned());
    let not_found = |message: String| RobotError::NotFound {
        robot: robot.display().to_string(),
        message,
    };
    if robot.is_dir() {
        let file = robot.join("robot.toml");
        let urdf = if file.is_file() {
            let rf = read_robot_file(&file)?;
            for (name, dir) in &rf.package_paths {
                package_paths.fallback.push((name.clone(), robot.join(dir)));
            }
            let urdf = robot.join(&rf.urdf);
            if !urdf.is_file() {
                return Err(RobotError::RobotFile {
                    path: file.display().to_string(),
                    message: format!(
                        "`urdf` = {:?}: no such file ({} from this folder)",
                        rf.urdf,
                        urdf.display()
                    ),
                });
            }
            urdf
        } else {
            let urdf = robot.join("robot.urdf");
            if !urdf.is_file() {
                return Err(not_found(
                    "a robot folder needs robot.urdf or robot.toml (`armsim robot init URDF` writes one)"
                        .into(),
                ));
            }
            urdf
        };
        let actuators = actuators
            .map(Path::to_path_buf)
            .unwrap_or_else(|| robot.join("actuators.toml"));
        return Ok(RobotSource {
            urdf,
            actuators: Some(actuators),
            package_paths,
        });
    }
    if robot.is_file() {
        if need_actuators && actuators.is_none() {
            return Err(not_found(
                "a URDF needs its actuators: add `actuators = \"FILE\"` beside `robot`, or make a robot folder with `armsim robot init`".into(),
            ));
        }
        return Ok(RobotSource {
            urdf: robot.to_path_buf(),
            actuators: actuators.map(Path::to_path_buf),
            package_paths,
        });
    }
    Err(not_found(
        "no such folder or file: expected a robot folder (robot.urdf or robot.toml, and actuators.toml) or a URDF"
            .into(),
    ))
}

fn read_robot_file(path: &Path) -> Result<RobotFile, RobotError> {
    let text = crate::error::read_text(path).map_err(|e| RobotError::RobotFile {
        path: path.display().to_string(),
        message: e.message,
    })?;
    toml::from_str(&text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        RobotError::RobotFile {
            path: match line {
                Some(l) => format!("{}:{l}", path.display()),
                None => path.display().to_string(),
            },
            message: e.message().trim().replace('\n', " "),
        }
    })
}

impl RobotSource {
    /// The joints to lock: the actuators file's `[locked]` table, then `extra` (a spec's `locked`,
    /// which wins).
    pub fn locked(
        &self,
        extra: &BTreeMap<String, f64>,
    ) -> Result<BTreeMap<String, f64>, RobotError> {
        let mut locked = match &self.actuators {
            Some(a) if a.is_file() => ActuatorsFile::locked(a)?,
            _ => BTreeMap::new(),
        };
        locked.extend(extra.iter().map(|(k, v)| (k.clone(), *v)));
        Ok(locked)
    }

    /// Loads the URDF with its package paths and `locked` joints.
    pub fn load_model(&self, locked: BTreeMap<String, f64>) -> Result<RobotModel, RobotError> {
        self.load_model_with(locked, false)
    }

    /// As [`RobotSource::load_model`]; with `drawn_only`, a model that is only drawn (see
    /// [`LoadOptions::drawn_only`]).
    pub fn load_model_with(
        &self,
        locked: BTreeMap<String, f64>,
        drawn_only: bool,
    ) -> Result<RobotModel, RobotError> {
        Ok(load_urdf(
            &self.urdf,
            &LoadOptions {
                package_paths: self.package_paths.clone(),
                locked,
                drawn_only,
            },
        )?)
    }

    /// Loads the URDF (locked joints applied) and its actuators file; the actuators file is
    /// required. `extra_ideal` (a spec's `ideal`) are ideal joints besides the file's own.
    pub fn load(
        &self,
        extra_locked: &BTreeMap<String, f64>,
        extra_ideal: &[String],
    ) -> Result<(RobotModel, ActuatorsFile), RobotError> {
        let model = self.load_model(self.locked(extra_locked)?)?;
        let Some(path) = &self.actuators else {
            return Err(RobotError::NotFound {
                robot: self.urdf.display().to_string(),
                message: "no actuators file".into(),
            });
        };
        let actuators = ActuatorsFile::load_with_ideal(path, &model, extra_ideal)?;
        Ok((model, actuators))
    }
}
