//! Output that is never half-written: files go to a temporary name and are renamed into place, and a
//! run directory is staged beside its final name and renamed when complete. Also the CSV writer every
//! table goes through, and the error of a report (a file or a plot).
//!
//! Also [`csv_input`], what the CSV readers say about a header written with another separator, and
//! the policies every output shares: [`names`] (a name from a file becomes a path only as one
//! plain component, and a computed path stays under its folder) and [`limits`] (the ceilings on work
//! and memory).
//!
//! It is **not** a format library: what goes into the files is each subsystem's business.

pub mod csv_input;
pub mod limits;
pub mod names;
pub mod recording;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// An output could not be written; names the path.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The target exists and `--force` was not given.
    #[error("{0} already exists: choose another --out or pass --force to replace it")]
    Exists(PathBuf),
    /// An I/O error on `path`.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn sibling(path: &Path, tag: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.{tag}-{}", std::process::id()))
}

/// Writes `bytes` to `path` atomically (temporary sibling, then rename). Refuses to replace an
/// existing file unless `force`.
pub fn write_atomic(path: &Path, bytes: &[u8], force: bool) -> Result<(), OutputError> {
    if path.exists() && !force {
        return Err(OutputError::Exists(path.to_path_buf()));
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).map_err(io_err(parent))?;
    }
    let tmp = sibling(path, "tmp");
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(io_err(path))
}

/// A run directory being written. Files go into a hidden staging directory next to the final one;
/// [`StagedDir::commit`] renames it into place. Dropped without commit, the staging is removed and
/// whatever stood at the final path is untouched.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
    /// The parent folders this staging created, deepest first: removed again (where still empty)
    /// when nothing is committed, so that a refusal leaves no empty folders behind.
    created_parents: Vec<PathBuf>,
}

/// This machine's name as it goes into a staging folder's name (letters, digits, `.` and `_` only),
/// so that on a file system shared by several machines (a cluster's home) a run only ever removes
/// the staging folders of its own machine's dead processes.
fn host_tag() -> &'static str {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        let raw = fs::read_to_string("/proc/sys/kernel/hostname")
            .or_else(|_| fs::read_to_string("/etc/hostname"))
            .unwrap_or_default();
        let tag: String = raw
            .trim()
            .chars()
            .take(64)
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '.' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        if tag.is_empty() {
            "host".into()
        } else {
            tag
        }
    })
}

/// The staging folder of `target`: `.NAME.partial-HOST-PID` beside it.
fn staging_sibling(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    target.with_file_name(format!(
        ".{name}.partial-{}-{}",
        host_tag(),
        std::process::id()
    ))
}

/// The process that made a staging folder named `file`, where it is one (`.NAME.partial-HOST-PID`,
/// or `.NAME.partial-PID` as earlier versions named them) and this machine's: its PID.
fn staging_owner(file: &str) -> Option<u32> {
    if !file.starts_with('.') {
        return None;
    }
    let (_, tail) = file.rsplit_once(".partial-")?;
    match tail.rsplit_once('-') {
        Some((host, pid)) => (host == host_tag()).then(|| pid.parse().ok()).flatten(),
        None => tail.parse().ok(),
    }
}

/// Removes the staging folders beside `target` (`.NAME.partial-HOST-PID`, of any NAME) left by this
/// machine's processes that no longer run (a `kill -9`, a power loss), so that a folder of runs
/// where every run has its own name (`runs/run-…`) does not gather them. A folder whose process is
/// alive, another machine's, or one where that cannot be told (no `/proc`) is kept; so is anything
/// that is not a real folder (a symbolic link is never followed).
fn remove_dead_stagings(target: &Path) {
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    for e in entries.filter_map(Result::ok) {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = staging_owner(&file) else {
            continue;
        };
        let is_dir = fs::symlink_metadata(e.path()).is_ok_and(|m| m.file_type().is_dir());
        if is_dir && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = fs::remove_dir_all(e.path());
        }
    }
}

/// The ancestors of `dir` that do not exist yet, deepest first.
fn missing_ancestors(dir: &Path) -> Vec<PathBuf> {
    dir.ancestors()
        .filter(|p| !p.as_os_str().is_empty())
        .take_while(|p| !p.exists())
        .map(Path::to_path_buf)
        .collect()
}

impl StagedDir {
    /// Prepares to write `target`. Fails at once if it exists and `force` is false.
    pub fn create(target: &Path, force: bool) -> Result<Self, OutputError> {
        if target.exists() && !force {
            return Err(OutputError::Exists(target.to_path_buf()));
        }
        let mut created_parents = Vec::new();
        if let Some(parent) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
            created_parents = missing_ancestors(parent);
            fs::create_dir_all(parent).map_err(io_err(parent))?;
        }
        let staging = staging_sibling(target);
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(io_err(&staging))?;
        }
        remove_dead_stagings(target);
        fs::create_dir_all(&staging).map_err(io_err(&staging))?;
        Ok(StagedDir {
            target: target.to_path_buf(),
            staging,
            committed: false,
            created_parents,
        })
    }

    /// Where files are written until commit.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The final directory.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// A path inside the staging directory, creating its parent folders.
    pub fn file(&self, relative: &str) -> Result<PathBuf, OutputError> {
        let p = self.staging.join(relative);
        if let Some(parent) = p.parent() {
            fs::create_dir_all(parent).map_err(io_err(parent))?;
        }
        Ok(p)
    }

    /// Writes one file inside the staging directory.
    pub fn write(&self, relative: &str, bytes: &[u8]) -> Result<(), OutputError> {
        let p = self.file(relative)?;
        fs::write(&p, bytes).map_err(io_err(&p))
    }

    /// Moves the staged directory to its final name, replacing an old one (only reachable with
    /// `force`, checked at creation).
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        let old = sibling(&self.target, "old");
        let had_old = self.target.exists();
        if had_old {
            fs::rename(&self.target, &old).map_err(io_err(&self.target))?;
        }
        if let Err(e) = fs::rename(&self.staging, &self.target) {
            if had_old {
                let _ = fs::rename(&old, &self.target);
            }
            return Err(io_err(&self.target)(e));
        }
        if had_old {
            let _ = fs::remove_dir_all(&old);
        }
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
            for p in &self.created_parents {
                // Only an empty folder is removed: anything another process put there stays.
                if fs::remove_dir(p).is_err() {
                    break;
                }
            }
        }
    }
}

/// A CSV writer as armsim writes every CSV: `\n` line ends, records of any length.
pub fn csv_writer<W: std::io::Write>(w: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .flexible(true)
        .from_writer(w)
}

/// CSV text (the `csv` crate, `\n` line ends) of a header and rows of already formatted fields.
/// Fields with a comma, quote or line break are quoted; numbers never are.
pub fn csv_bytes<I, R>(header: &[String], rows: I) -> Vec<u8>
where
    I: IntoIterator<Item = R>,
    R: IntoIterator<Item = String>,
{
    let mut w = csv_writer(Vec::new());
    // Writing to memory cannot fail: the only errors of csv::Writer<Vec<u8>> are I/O errors.
    let _ = w.write_record(header);
    for row in rows {
        let _ = w.write_record(row.into_iter().collect::<Vec<_>>());
    }
    w.into_inner().unwrap_or_default()
}

/// Writing the report failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReportError {
    /// File output.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A plot.
    #[error(transparent)]
    Plot(#[from] armsim_plot::PlotError),
}

#[cfg(test)]
mod tests {
    use super::limits::{self, Ceiling, TextStream};
    use super::*;

    #[test]
    fn an_uncommitted_staging_leaves_no_folder_it_created() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::create_dir(tmp.path().join("kept")).unwrap();
        let target = tmp.path().join("kept/a/b/run");
        let staged = StagedDir::create(&target, false).unwrap();
        staged.write("summary.json", b"{}").unwrap();
        assert!(tmp.path().join("kept/a/b").is_dir());
        drop(staged); // a run that stopped
        assert!(!tmp.path().join("kept/a").exists());
        assert!(tmp.path().join("kept").is_dir());
        // A folder someone else filled meanwhile stays.
        let staged = StagedDir::create(&target, false).unwrap();
        std::fs::write(tmp.path().join("kept/a/theirs.txt"), b"x").unwrap();
        drop(staged);
        assert!(tmp.path().join("kept/a/theirs.txt").is_file());
        assert!(!tmp.path().join("kept/a/b").exists());
        // A committed one stays whole.
        let staged = StagedDir::create(&target, false).unwrap();
        staged.write("summary.json", b"{}").unwrap();
        assert_eq!(staged.commit().unwrap(), target);
        assert!(target.join("summary.json").is_file());
    }

    #[test]
    #[cfg(target_os = "linux")]
    fn a_dead_process_staging_folder_is_removed_and_a_live_one_kept() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("run");
        let host = host_tag();
        // PIDs above the kernel's pid_max (4194304 at most) belong to no process.
        let dead = tmp.path().join(format!(".run.partial-{host}-999999999"));
        let legacy = tmp.path().join(".run.partial-999999999");
        let live = tmp.path().join(format!(
            ".run.partial-{host}-{}",
            std::os::unix::process::parent_id()
        ));
        // Another run's (each run of a folder of runs has its own name), dead: removed too.
        let other = tmp.path().join(format!(".other.partial-{host}-999999999"));
        // Another machine's on a shared file system: its PID says nothing here.
        let elsewhere = tmp.path().join(".run.partial-node_7-999999999");
        // Not a staging folder, and a file of that shape: kept.
        let plain = tmp.path().join("run.partial-999999999");
        for d in [&dead, &legacy, &live, &other, &elsewhere, &plain] {
            std::fs::create_dir_all(d.join("csv")).unwrap();
        }
        let file = tmp.path().join(format!(".f.partial-{host}-999999999"));
        std::fs::write(&file, b"x").unwrap();
        let staged = StagedDir::create(&target, false).unwrap();
        assert!(!dead.exists() && !legacy.exists() && !other.exists());
        assert!(live.is_dir() && elsewhere.is_dir() && plain.is_dir() && file.is_file());
        assert!(staged
            .path()
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with(&format!(".run.partial-{host}-")));
        drop(staged);
    }

    #[test]
    fn a_text_stream_stops_at_the_first_nul_or_overlong_line() {
        use std::io::Read;
        let mut out = String::new();
        let ok = TextStream::new(&b"a,b\n1,2\n"[..]).read_to_string(&mut out);
        assert!(ok.is_ok() && out == "a,b\n1,2\n");
        let mut buf = Vec::new();
        let e = TextStream::new(&b"a,b\n1,\0"[..])
            .read_to_end(&mut buf)
            .unwrap_err();
        assert!(e.to_string().contains("line 2: a NUL byte"), "{e}");
        let long = vec![b'x'; limits::MAX_LINE_BYTES + 1];
        let e = TextStream::new(&long[..])
            .read_to_end(&mut buf)
            .unwrap_err();
        assert!(e.to_string().contains("line 1: longer than"), "{e}");
        let mut fine = vec![b'x'; limits::MAX_LINE_BYTES];
        fine.push(b'\n');
        fine.extend(vec![b'y'; limits::MAX_LINE_BYTES]);
        assert!(TextStream::new(&fine[..]).read_to_end(&mut buf).is_ok());
    }

    #[test]
    fn ceilings_and_regular_files() {
        assert!(Ceiling::check("frames", 1e5, limits::MAX_VIDEO_FRAMES, "").is_ok());
        let e = Ceiling::check("frames", 1e10, limits::MAX_VIDEO_FRAMES, "raise --speed");
        let e = e.unwrap_err().to_string();
        assert!(
            e.contains("1.0000e10") && e.contains("1e5") && e.contains("raise --speed"),
            "{e}"
        );
        let tmp = tempfile::tempdir().unwrap();
        assert!(limits::read_text(tmp.path(), 10)
            .unwrap_err()
            .contains("not a regular file"));
        std::fs::write(tmp.path().join("f"), b"12345").unwrap();
        assert!(limits::read_text(&tmp.path().join("f"), 4)
            .unwrap_err()
            .contains("5 bytes, more than the ceiling of 4"));
        assert_eq!(
            limits::read_text(&tmp.path().join("f"), 5).unwrap(),
            "12345"
        );
        #[cfg(unix)]
        assert!(limits::read_text(Path::new("/dev/zero"), 1 << 30)
            .unwrap_err()
            .contains("not a regular file"));
    }
}
