//! The compensator trace (`outputs.compensator_trace = "JOINT"`): one joint's compensator as a
//! drive's loop sees it, every control period of every nn_fuzzy repetition, at full precision, so
//! that a compensator outside the simulation (the C ABI of examples/c, a drive's firmware) can be
//! replayed on it and compared bit for bit.
//!
//! `csv/trace/repNN.csv`, one row a control period:
//!
//! | column | what |
//! |---|---|
//! | `period` | k, from 0 |
//! | `t_s` | the period's start \[s\] |
//! | `holding` | 1 where the compensator ran the hold's one-sided law (the reference held still and the settling law is on), else 0 |
//! | `sense` | the sense whose gain applied: 1 or −1 |
//! | `control_torque_Nm` | T_c(k), PD plus the feed-forward \[N·m, rotor side\] |
//! | `rotor_velocity_rad_s` | θ̇_r(k) \[rad/s\] |
//! | `rotor_load_Nm` | g_j(q)/n \[N·m, rotor side\] |
//! | `gain` | the fuzzy gain applied |
//! | `applied_torque_Nm` | T_m(k), the motor torque applied over this period (the last output; at k = 0 the drive's torque at rest, g_j/n) \[N·m\] |
//! | `motor_torque_Nm` | T_m(k+1), the compensator's output \[N·m\] |
//!
//! `csv/trace/updates.csv`, one row a fuzzy update at the end of a repetition, per sense: `rep`,
//! `sense`, `error_deg` (what the gain learnt from), `move_sign`, `saturated`, `settled`,
//! `hunting`, `swing_deg`, `gain` (after the update) and `status`.
//!
//! Numbers are written in Rust's shortest round-trip form (`{:e}`), which C's `strtod` reads back
//! to the same bits.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use armsim_control::ReferencePhase;
use armsim_output::OutputError;

use crate::model::ArmModel;
use crate::run::{JointSample, SampleSink};
use crate::state::ArmState;

/// The header of `csv/trace/repNN.csv`.
pub const TRACE_HEADER: &str = "period,t_s,holding,sense,control_torque_Nm,rotor_velocity_rad_s,rotor_load_Nm,gain,applied_torque_Nm,motor_torque_Nm";
/// The header of `csv/trace/updates.csv`.
pub const UPDATES_HEADER: &str =
    "rep,sense,error_deg,move_sign,saturated,settled,hunting,swing_deg,gain,status";

/// A sink that writes one joint's trace and hands every recorded sample on to `inner`.
pub struct TraceSink<'a> {
    inner: &'a mut dyn SampleSink,
    joint: usize,
    writer: BufWriter<File>,
    path: PathBuf,
    error: Option<std::io::Error>,
}

impl<'a> TraceSink<'a> {
    /// Creates `path` (and its folder) with the trace's header.
    pub fn create(
        path: &Path,
        joint: usize,
        inner: &'a mut dyn SampleSink,
    ) -> Result<Self, OutputError> {
        let io = |e| OutputError::Io {
            path: path.to_path_buf(),
            source: e,
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let mut writer = BufWriter::new(File::create(path).map_err(io)?);
        writeln!(writer, "{TRACE_HEADER}").map_err(io)?;
        Ok(TraceSink {
            inner,
            joint,
            writer,
            path: path.to_path_buf(),
            error: None,
        })
    }

    /// Flushes the file; the first write error, if any.
    pub fn finish(mut self) -> Result<(), OutputError> {
        let io = |e| OutputError::Io {
            path: self.path.clone(),
            source: e,
        };
        if let Some(e) = self.error.take() {
            return Err(io(e));
        }
        self.writer.flush().map_err(io)?;
        self.writer.get_ref().sync_all().map_err(io)
    }
}

impl SampleSink for TraceSink<'_> {
    fn record(&mut self, t: f64, row: &[JointSample]) {
        self.inner.record(t, row);
    }

    fn control_instant(&mut self, k: usize, t: f64, model: &ArmModel, state: &ArmState) {
        if self.error.is_some() {
            return;
        }
        let j = self.joint;
        let s = &state.sample[j];
        let load = state.gravity_torque[j] / model.joints[j].gear_ratio();
        let holding =
            u8::from(crate::step::reference_phase(model, state, j) == ReferencePhase::Holding);
        let result = writeln!(
            self.writer,
            "{k},{t:e},{holding},{},{:e},{:e},{load:e},{:e},{:e},{:e}",
            state.sense[j].signum(),
            s.control_torque,
            s.rotor_velocity,
            s.gain,
            s.motor_torque,
            state.compensators[j].motor_torque,
        );
        if let Err(e) = result {
            self.error = Some(e);
        }
    }
}

/// Writes `csv/trace/updates.csv` (its header, then `rows`) into the CSV folder `csv_dir`.
pub fn write_updates(csv_dir: &Path, rows: Vec<String>) -> Result<(), OutputError> {
    let text = std::iter::once(UPDATES_HEADER.to_string())
        .chain(rows)
        .map(|line| line + "\n")
        .collect::<String>();
    armsim_output::write_atomic(
        &csv_dir.join("trace").join("updates.csv"),
        text.as_bytes(),
        true,
    )
}
