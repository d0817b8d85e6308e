//! A bench log: CSV with a header row; `t_s`, `motor_torque_Nm`, `rotor_velocity_rad_s` required,
//! `rotor_angle_rad` used when present, other columns ignored.

use std::path::{Path, PathBuf};

use crate::IdentifyError;

/// The most rows a log may have.
pub const MAX_ROWS: usize = armsim_output::limits::MAX_LOG_ROWS;

/// A bench log's samples, in time order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BenchLog {
    /// The file (for messages).
    pub path: PathBuf,
    /// Time \[s\], strictly increasing.
    pub time: Vec<f64>,
    /// Motor torque \[N·m\], rotor side.
    pub motor_torque: Vec<f64>,
    /// Rotor velocity \[rad/s\].
    pub rotor_velocity: Vec<f64>,
    /// Rotor angle \[rad\], where the log has it.
    pub rotor_angle: Option<Vec<f64>>,
}

impl BenchLog {
    /// Reads `path`.
    ///
    /// Streamed: a regular file of at most [`armsim_output::limits::MAX_LOG_BYTES`], refused at
    /// its first NUL byte or over-long line, and at its first bad row, without reading the rest.
    pub fn read(path: &Path) -> Result<Self, IdentifyError> {
        let stream = armsim_output::limits::open_text(path, armsim_output::limits::MAX_LOG_BYTES)
            .map_err(|message| IdentifyError::Log {
            path: path.to_path_buf(),
            line: 0,
            message,
        })?;
        Self::parse_from(stream, path)
    }

    /// Parses CSV `text`; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, IdentifyError> {
        Self::parse_from(
            armsim_output::limits::TextStream::new(text.as_bytes()),
            path,
        )
    }

    /// Parses CSV from `source`; `path` names it in errors.
    pub fn parse_from(source: impl std::io::Read, path: &Path) -> Result<Self, IdentifyError> {
        let err = |line: usize, message: String| IdentifyError::Log {
            path: path.to_path_buf(),
            line,
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(source);
        let headers = reader
            .headers()
            .map_err(|e| err(1, format!("cannot read the header: {e}")))?
            .clone();
        let column = |name: &str| headers.iter().position(|h| h == name);
        let required = ["t_s", "motor_torque_Nm", "rotor_velocity_rad_s"];
        let mut idx = [0usize; 3];
        for (k, name) in required.iter().enumerate() {
            idx[k] = column(name).ok_or_else(|| {
                err(
                    1,
                    format!(
                        "no `{name}` column; the header must name t_s, motor_torque_Nm and rotor_velocity_rad_s (rotor_angle_rad optional), found: {}{}",
                        headers.iter().collect::<Vec<_>>().join(", "),
                        armsim_output::csv_input::separator_note(headers.iter())
                    ),
                )
            })?;
        }
        let angle = column("rotor_angle_rad");
        let mut log = BenchLog {
            path: path.to_path_buf(),
            rotor_angle: angle.map(|_| Vec::new()),
            ..Default::default()
        };
        for (r, record) in reader.records().enumerate() {
            let line = r + 2;
            let record = record.map_err(|e| err(line, e.to_string()))?;
            if log.time.len() >= MAX_ROWS {
                return Err(err(line, format!("more than {MAX_ROWS} rows")));
            }
            let value = |i: usize, name: &str| -> Result<f64, IdentifyError> {
                let cell = record.get(i).unwrap_or("");
                let v: f64 = cell
                    .parse()
                    .map_err(|_| err(line, format!("`{name}` = {cell:?}: expected a number")))?;
                if !v.is_finite() {
                    return Err(err(
                        line,
                        format!("`{name}` = {cell}: expected a finite number"),
                    ));
                }
                Ok(v)
            };
            let t = value(idx[0], "t_s")?;
            if let Some(&last) = log.time.last() {
                if t <= last {
                    return Err(err(
                        line,
                        format!("`t_s` = {t} after {last}: times must increase"),
                    ));
                }
            }
            log.time.push(t);
            log.motor_torque.push(value(idx[1], "motor_torque_Nm")?);
            log.rotor_velocity
                .push(value(idx[2], "rotor_velocity_rad_s")?);
            if let (Some(i), Some(a)) = (angle, log.rotor_angle.as_mut()) {
                a.push(value(i, "rotor_angle_rad")?);
            }
        }
        if log.time.len() < 10 {
            return Err(IdentifyError::Insufficient {
                path: path.to_path_buf(),
                message: format!("{} rows: a log needs at least 10", log.time.len()),
            });
        }
        Ok(log)
    }

    /// The rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether it has no rows.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The log as CSV (with the angle column where it has one).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t_s,motor_torque_Nm,rotor_velocity_rad_s");
        if self.rotor_angle.is_some() {
            s.push_str(",rotor_angle_rad");
        }
        s.push('\n');
        for k in 0..self.len() {
            s.push_str(&format!(
                "{},{},{}",
                self.time[k], self.motor_torque[k], self.rotor_velocity[k]
            ));
            if let Some(a) = &self.rotor_angle {
                s.push_str(&format!(",{}", a[k]));
            }
            s.push('\n');
        }
        s
    }
}
