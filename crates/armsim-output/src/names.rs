//! The path policy: where a name read from an input file (a joint, link, robot or mode name, a
//! point file's entries) becomes part of a path that armsim writes, it goes through here.
//!
//! - [`file_component`] refuses a name that is not one plain path component: empty, `.` or `..`,
//!   a separator (`/` or `\`), a NUL or other control character, a leading `-` or `.` (an option
//!   or a hidden file), or longer than [`MAX_COMPONENT_BYTES`].
//! - [`folder_name`] makes a folder name from a name meant for people (a robot's name): characters
//!   other than letters, digits, `-`, `_` and `.` become `_`; it is then checked as above.
//! - [`contained`] joins components to an output folder and checks that the result stays under it,
//!   following no symbolic link out of it.

use std::path::{Component, Path, PathBuf};

use thiserror::Error;

/// The longest name used as one path component, in bytes (most file systems allow 255).
pub const MAX_COMPONENT_BYTES: usize = 200;

/// A name that cannot become a path, or a path that would leave its folder.
#[derive(Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum NameError {
    /// `name` (what it names: `what`) is not one plain path component.
    #[error("{what} `{shown}` cannot name a file: {reason}")]
    NotAComponent {
        /// What the name is (e.g. "joint name").
        what: String,
        /// The name, with control characters escaped.
        shown: String,
        /// Why not.
        reason: &'static str,
    },
    /// The path would leave its output folder.
    #[error("{path} would lie outside {root}: {reason}")]
    Outside {
        /// The output folder.
        root: PathBuf,
        /// The computed path.
        path: PathBuf,
        /// Why.
        reason: &'static str,
    },
}

fn refuse(what: &str, name: &str, reason: &'static str) -> NameError {
    NameError::NotAComponent {
        what: what.to_string(),
        shown: name.escape_debug().to_string(),
        reason,
    }
}

/// `name` if it is one plain path component (see the module doc); `what` names it in the error.
pub fn file_component<'a>(name: &'a str, what: &str) -> Result<&'a str, NameError> {
    if name.is_empty() {
        return Err(refuse(what, name, "it is empty"));
    }
    if name == "." || name == ".." {
        return Err(refuse(what, name, "it is a relative folder"));
    }
    if name.contains(['/', '\\']) {
        return Err(refuse(what, name, "it holds a path separator"));
    }
    if name.chars().any(char::is_control) {
        return Err(refuse(what, name, "it holds a NUL or control character"));
    }
    if name.starts_with(['-', '.']) {
        return Err(refuse(what, name, "it starts with `-` or `.`"));
    }
    if name.len() > MAX_COMPONENT_BYTES {
        return Err(refuse(what, name, "it is longer than 200 bytes"));
    }
    Ok(name)
}

/// A folder name for `name` (letters, digits, `-`, `_`, `.` kept; anything else `_`), checked by
/// [`file_component`].
pub fn folder_name(name: &str, what: &str) -> Result<String, NameError> {
    let cleaned: String = name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let cleaned = cleaned.trim_start_matches(['.', '-']).to_string();
    // The error names the name as given, not what was left of it.
    file_component(&cleaned, what).map_err(|e| match e {
        NameError::NotAComponent { .. } if cleaned.is_empty() && !name.is_empty() => {
            refuse(what, name, "nothing of it is left for a folder name")
        }
        NameError::NotAComponent { reason, .. } => refuse(what, name, reason),
        other => other,
    })?;
    Ok(cleaned)
}

/// `root` joined with `parts`, each a plain component, checked to stay under `root`: no component
/// may be absolute, `..` or a prefix, and no existing part of the result may be a symbolic link.
pub fn contained(root: &Path, parts: &[&str]) -> Result<PathBuf, NameError> {
    let mut path = root.to_path_buf();
    for part in parts {
        let rel = Path::new(part);
        for c in rel.components() {
            match c {
                Component::Normal(_) | Component::CurDir => {}
                _ => {
                    return Err(NameError::Outside {
                        root: root.to_path_buf(),
                        path: root.join(rel),
                        reason: "a part of it is absolute or `..`",
                    })
                }
            }
        }
        path.push(rel);
        if path
            .symlink_metadata()
            .is_ok_and(|m| m.file_type().is_symlink())
        {
            return Err(NameError::Outside {
                root: root.to_path_buf(),
                path,
                reason: "a part of it is a symbolic link, which armsim does not follow out",
            });
        }
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_names_pass_and_path_like_names_are_refused() {
        for ok in ["shoulder_pan_joint", "joint 1", "arm:shoulder", "é", "a.b"] {
            assert_eq!(file_component(ok, "joint name"), Ok(ok));
        }
        for bad in [
            "", ".", "..", "../../X", "/abs", "a/b", "a\\b", "a\0b", "a\nb", "-rf", ".hidden",
        ] {
            let e = file_component(bad, "joint name").unwrap_err();
            assert!(e.to_string().starts_with("joint name `"), "{e}");
        }
        assert!(file_component(&"x".repeat(201), "joint name").is_err());
        assert!(file_component(&"x".repeat(200), "joint name").is_ok());
    }

    #[test]
    fn a_robot_name_becomes_a_folder_name_inside_the_current_folder() {
        assert_eq!(folder_name("ur5", "robot name").unwrap(), "ur5");
        assert_eq!(folder_name("../ESCAPED", "robot name").unwrap(), "_ESCAPED");
        assert_eq!(folder_name("/etc/x", "robot name").unwrap(), "_etc_x");
        assert_eq!(
            folder_name("arm/shoulder", "robot name").unwrap(),
            "arm_shoulder"
        );
        assert!(folder_name("..", "robot name").is_err());
        assert!(folder_name("", "robot name").is_err());
    }

    #[test]
    fn a_computed_path_stays_under_its_folder() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        assert_eq!(
            contained(root, &["plots", "a.png"]).unwrap(),
            root.join("plots").join("a.png")
        );
        for bad in ["..", "/etc", "a/../../b"] {
            assert!(contained(root, &[bad]).is_err(), "{bad}");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink("/tmp", root.join("link")).unwrap();
            let e = contained(root, &["link", "x.png"]).unwrap_err();
            assert!(e.to_string().contains("symbolic link"), "{e}");
        }
    }
}
