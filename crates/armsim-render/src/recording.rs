//! A recorded run read back for rendering: `csv/MODE/repNN.csv` of an `armsim run` directory,
//! the joint angles over time (`t_s` and `JOINT.q_rad` columns).

use std::path::{Path, PathBuf};

use armsim_output::recording::{Column, TIME};

use crate::error::RenderError;

/// Joint angles over time.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The CSV it came from.
    pub source: PathBuf,
    /// Sample times \[s\], strictly increasing.
    pub times: Vec<f64>,
    /// Joint names, in column order.
    pub joints: Vec<String>,
    /// Per sample, the angle of each joint \[rad\].
    pub q: Vec<Vec<f64>>,
    /// Per sample, each joint's tracking error e = q_ref − q \[rad\] (`JOINT.e_rad`), where every
    /// joint has that column.
    pub errors: Option<Vec<Vec<f64>>>,
    /// Per sample, each joint's reference q_ref \[rad\] (`JOINT.q_ref_rad`), where every joint has
    /// that column.
    pub q_ref: Option<Vec<Vec<f64>>>,
}

impl Recording {
    /// The CSV of `mode`'s repetition `repetition` (1-based; `None`: the last one) under `run_dir`.
    pub fn csv_path(
        run_dir: &Path,
        mode: &str,
        repetition: Option<usize>,
    ) -> Result<PathBuf, RenderError> {
        armsim_output::names::file_component(mode, "--mode").map_err(|e| {
            RenderError::Recording {
                path: run_dir.join("csv"),
                message: e.to_string(),
            }
        })?;
        let dir = run_dir.join("csv").join(mode);
        if !dir.is_dir() {
            let mut modes: Vec<String> = std::fs::read_dir(run_dir.join("csv"))
                .map(|rd| {
                    rd.filter_map(|e| e.ok())
                        .filter(|e| e.path().is_dir())
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default();
            modes.sort();
            return Err(RenderError::Recording {
                path: dir,
                message: if modes.is_empty() {
                    "no recorded run here (expected the csv/ folder that `armsim run` writes)"
                        .into()
                } else {
                    format!("no mode `{mode}` recorded; recorded: {}", modes.join(", "))
                },
            });
        }
        let mut reps: Vec<usize> = std::fs::read_dir(&dir)
            .map_err(|e| RenderError::io(&dir, e))?
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.strip_prefix("rep")?.strip_suffix(".csv")?.parse().ok()
            })
            .collect();
        reps.sort_unstable();
        let Some(&last) = reps.last() else {
            return Err(RenderError::Recording {
                path: dir,
                message: "no repNN.csv files".into(),
            });
        };
        let n = repetition.unwrap_or(last);
        if !reps.contains(&n) {
            return Err(RenderError::Recording {
                path: dir,
                message: format!("no repetition {n}; recorded: 1 to {last}"),
            });
        }
        Ok(dir.join(format!("rep{n:02}.csv")))
    }

    /// Reads one CSV (the `csv` crate); errors name the line.
    pub fn read(path: &Path) -> Result<Recording, RenderError> {
        let text = armsim_output::limits::read_text(path, armsim_output::limits::MAX_LOG_BYTES)
            .map_err(|message| RenderError::Recording {
                path: path.to_path_buf(),
                message,
            })?;
        let bad = |line: u64, m: String| RenderError::Recording {
            path: path.to_path_buf(),
            message: format!("line {line}: {m}"),
        };
        let csv_error = |e: csv::Error| {
            let line = e.position().map_or(0, |p| p.line());
            match e.kind() {
                csv::ErrorKind::UnequalLengths {
                    expected_len, len, ..
                } => bad(line, format!("{len} fields; the header has {expected_len}")),
                _ => bad(line, e.to_string()),
            }
        };
        if text.trim().is_empty() {
            return Err(bad(1, "empty file".into()));
        }
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(text.as_bytes());
        let header: Vec<String> = reader
            .headers()
            .map_err(csv_error)?
            .iter()
            .map(str::to_string)
            .collect();
        if header.first().map(String::as_str) != Some(TIME) {
            return Err(bad(
                1,
                format!(
                    "expected the first column `t_s`{}",
                    armsim_output::csv_input::separator_note(header.iter().map(String::as_str))
                ),
            ));
        }
        let cols: Vec<(usize, String)> = header
            .iter()
            .enumerate()
            .filter_map(|(i, h)| match Column::of(h) {
                Some((joint, Column::LinkAngle)) => Some((i, joint.to_string())),
                _ => None,
            })
            .collect();
        if cols.is_empty() {
            return Err(bad(1, "no `JOINT.q_rad` column".into()));
        }
        let e_cols: Option<Vec<usize>> = cols
            .iter()
            .map(|(_, name)| header.iter().position(|h| *h == Column::Error.name(name)))
            .collect();
        let ref_cols: Option<Vec<usize>> = cols
            .iter()
            .map(|(_, name)| {
                header
                    .iter()
                    .position(|h| *h == Column::ReferenceAngle.name(name))
            })
            .collect();
        let mut times = Vec::new();
        let mut q = Vec::new();
        let mut errors = Vec::new();
        let mut q_ref = Vec::new();
        for record in reader.records() {
            let fields = record.map_err(csv_error)?;
            let ln = fields.position().map_or(0, |p| p.line());
            let num = |i: usize| -> Result<f64, RenderError> {
                let field = fields.get(i).unwrap_or("");
                field
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        bad(
                            ln,
                            format!(
                                "`{field}`: expected a finite number in column `{}`",
                                header[i]
                            ),
                        )
                    })
            };
            let t = num(0)?;
            if let Some(&prev) = times.last() {
                if t <= prev {
                    return Err(bad(ln, format!("time {t} does not follow {prev}")));
                }
            }
            times.push(t);
            q.push(
                cols.iter()
                    .map(|(i, _)| num(*i))
                    .collect::<Result<_, _>>()?,
            );
            if let Some(ec) = &e_cols {
                errors.push(ec.iter().map(|&i| num(i)).collect::<Result<_, _>>()?);
            }
            if let Some(rc) = &ref_cols {
                q_ref.push(rc.iter().map(|&i| num(i)).collect::<Result<_, _>>()?);
            }
        }
        if times.is_empty() {
            return Err(bad(2, "no samples".into()));
        }
        Ok(Recording {
            source: path.to_path_buf(),
            times,
            joints: cols.into_iter().map(|(_, n)| n).collect(),
            q,
            errors: e_cols.map(|_| errors),
            q_ref: ref_cols.map(|_| q_ref),
        })
    }

    /// Last time minus first \[s\].
    pub fn duration(&self) -> f64 {
        self.times.last().unwrap_or(&0.0) - self.times.first().unwrap_or(&0.0)
    }

    /// For each of `joint_order`, the column holding it; errors name a joint not recorded.
    pub fn columns_for(&self, joint_order: &[String]) -> Result<Vec<usize>, RenderError> {
        joint_order
            .iter()
            .map(|j| {
                self.joints
                    .iter()
                    .position(|c| c == j)
                    .ok_or_else(|| RenderError::Recording {
                        path: self.source.clone(),
                        message: format!(
                            "joint `{j}` of the robot is not recorded (columns: {})",
                            self.joints.join(", ")
                        ),
                    })
            })
            .collect()
    }

    /// The angles at time `t` (clamped to the recording), linearly interpolated, in the order of
    /// `columns` (from [`Recording::columns_for`]).
    pub fn sample(&self, t: f64, columns: &[usize], out: &mut Vec<f64>) {
        Self::interpolate(&self.times, &self.q, t, columns, out);
    }

    /// The reference angles at `t` as [`Recording::sample`] gives angles; empty without them.
    pub fn sample_reference(&self, t: f64, columns: &[usize], out: &mut Vec<f64>) {
        match &self.q_ref {
            Some(r) => Self::interpolate(&self.times, r, t, columns, out),
            None => out.clear(),
        }
    }

    /// The tracking errors at `t` as [`Recording::sample`] gives angles; empty without them.
    pub fn sample_errors(&self, t: f64, columns: &[usize], out: &mut Vec<f64>) {
        match &self.errors {
            Some(e) => Self::interpolate(&self.times, e, t, columns, out),
            None => out.clear(),
        }
    }

    fn interpolate(
        times: &[f64],
        rows: &[Vec<f64>],
        t: f64,
        columns: &[usize],
        out: &mut Vec<f64>,
    ) {
        out.clear();
        let n = times.len();
        let k = times.partition_point(|&s| s <= t);
        let (a, b, w) = if k == 0 {
            (0, 0, 0.0)
        } else if k >= n {
            (n - 1, n - 1, 0.0)
        } else {
            let (t0, t1) = (times[k - 1], times[k]);
            (k - 1, k, (t - t0) / (t1 - t0))
        };
        for &c in columns {
            out.push(rows[a][c] + w * (rows[b][c] - rows[a][c]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_interpolates_and_names_bad_lines() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("csv/nn/rep01.csv");
        std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
        std::fs::write(
            &csv,
            "t_s,a.q_rad,a.e_rad,b.q_rad\n0.0,0.0,9,1.0\n0.5,1.0,9,3.0\n",
        )
        .unwrap();
        std::fs::write(dir.path().join("csv/nn/rep02.csv"), "t_s,a.q_rad\n0,0\n").unwrap();
        assert_eq!(
            Recording::csv_path(dir.path(), "nn", None).unwrap(),
            dir.path().join("csv/nn/rep02.csv")
        );
        let e = Recording::csv_path(dir.path(), "nn", Some(3))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no repetition 3; recorded: 1 to 2"), "{e}");
        let e = Recording::csv_path(dir.path(), "none", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("recorded: nn"), "{e}");
        let r = Recording::read(&csv).unwrap();
        let cols = r.columns_for(&["b".into(), "a".into()]).unwrap();
        let mut q = Vec::new();
        r.sample(0.25, &cols, &mut q);
        assert_eq!(q, vec![2.0, 0.5]);
        r.sample(9.0, &cols, &mut q);
        assert_eq!(q, vec![3.0, 1.0]);
        r.sample(-1.0, &cols, &mut q);
        assert_eq!(q, vec![1.0, 0.0]);
        assert!(r.columns_for(&["c".into()]).is_err());
        std::fs::write(&csv, "t_s,a.q_rad\n0.0,0.0\n0.1,nan\n").unwrap();
        let e = Recording::read(&csv).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("a.q_rad"), "{e}");
        // Another separator is named.
        std::fs::write(&csv, "t_s;a.q_rad\n0.0;0.0\n").unwrap();
        let e = Recording::read(&csv).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("semicolons"), "{e}");
    }
}
