//! Mesh URIs to files (DESIGN §10): `package://NAME/...` through `--package-path NAME=DIR`, then
//! `ROS_PACKAGE_PATH`, then a spec's or robot folder's `package_paths`, then the URDF's folders; relative and `file://` paths against the URDF's
//! folder. urdf-rs's own helper shells out to `rospack` and is not used.

use std::path::{Component, Path, PathBuf};

/// Where `package://` URIs are looked up.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PackagePaths {
    /// `NAME=DIR` pairs given by the user, searched first.
    pub explicit: Vec<(String, PathBuf)>,
    /// Folders of `ROS_PACKAGE_PATH` (each holds packages as sub-folders, or is one).
    pub ros_package_path: Vec<PathBuf>,
    /// `NAME=DIR` pairs searched after `ROS_PACKAGE_PATH` (a spec's and a robot folder's).
    pub fallback: Vec<(String, PathBuf)>,
}

impl PackagePaths {
    /// From `NAME=DIR` flags and the `ROS_PACKAGE_PATH` environment variable.
    pub fn from_flags_and_env(flags: &[(String, PathBuf)]) -> Self {
        let ros = std::env::var_os("ROS_PACKAGE_PATH")
            .map(|v| std::env::split_paths(&v).collect())
            .unwrap_or_default();
        PackagePaths {
            explicit: flags.to_vec(),
            ros_package_path: ros,
            fallback: Vec::new(),
        }
    }

    /// Resolves `uri` for a URDF at `urdf`; `None` when no existing file matches.
    pub fn resolve(&self, uri: &str, urdf: &Path) -> Option<PathBuf> {
        let base = urdf.parent().unwrap_or(Path::new("."));
        if let Some(rest) = uri.strip_prefix("package://") {
            let (package, relative) = rest.split_once('/').unwrap_or((rest, ""));
            // As ROS resolves it: inside the package folder. `package://pkg//abs` is `abs` in the
            // package (a join would drop the folder), and a `..` that would climb out of the
            // package finds nothing.
            let relative = relative.trim_start_matches('/');
            if Path::new(relative)
                .components()
                .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
            {
                return None;
            }
            let mut candidates: Vec<PathBuf> = Vec::new();
            for (name, dir) in &self.explicit {
                if name == package {
                    candidates.push(dir.join(relative));
                }
            }
            for dir in &self.ros_package_path {
                candidates.push(dir.join(package).join(relative));
                if dir.file_name().is_some_and(|n| n == package) {
                    candidates.push(dir.join(relative));
                }
            }
            for (name, dir) in &self.fallback {
                if name == package {
                    candidates.push(dir.join(relative));
                }
            }
            let mut up = Some(base);
            while let Some(dir) = up {
                if dir.file_name().is_some_and(|n| n == package) {
                    candidates.push(dir.join(relative));
                }
                candidates.push(dir.join(package).join(relative));
                up = dir.parent();
            }
            return candidates.into_iter().find(|p| p.is_file());
        }
        let path = uri.strip_prefix("file://").unwrap_or(uri);
        let p = Path::new(path);
        let full = if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        };
        full.is_file().then_some(full)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_package_uri_stays_inside_its_package() {
        let dir = tempfile::tempdir().unwrap();
        let pkg = dir.path().join("pkg");
        std::fs::create_dir_all(pkg.join("meshes")).unwrap();
        std::fs::write(pkg.join("meshes/a.stl"), b"x").unwrap();
        std::fs::write(dir.path().join("outside.stl"), b"x").unwrap();
        let abs = dir.path().join("outside.stl");
        let paths = PackagePaths {
            explicit: vec![("pkg".into(), pkg.clone())],
            ..Default::default()
        };
        let urdf = dir.path().join("r.urdf");
        assert_eq!(
            paths.resolve("package://pkg/meshes/a.stl", &urdf),
            Some(pkg.join("meshes/a.stl"))
        );
        // A doubled slash is a path inside the package, not an absolute path.
        assert_eq!(
            paths.resolve("package://pkg//meshes/a.stl", &urdf),
            Some(pkg.join("meshes/a.stl"))
        );
        assert_eq!(
            paths.resolve(&format!("package://pkg/{}", abs.display()), &urdf),
            None
        );
        assert_eq!(paths.resolve("package://pkg/../outside.stl", &urdf), None);
        assert_eq!(
            paths.resolve("package://pkg/meshes/../../outside.stl", &urdf),
            None
        );
    }
}
