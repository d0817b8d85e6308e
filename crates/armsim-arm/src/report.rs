//! Writes an arm experiment: `spec.toml`, CSV per mode and repetition, `summary.json`, plots and
//! `report.md`.

use std::fmt::Write as _;

use armsim_control::CompensationMode;
use armsim_plot::{draw_png, Panel, Series, Style};

use crate::experiment::{ModeRuns, Summary};
use crate::setup::ArmModel;
use armsim_output::ReportError;
use armsim_output::StagedDir;

fn csv_header(arm: &ArmModel) -> Vec<String> {
    let names: Vec<&str> = arm.joints.iter().map(|j| j.name.as_str()).collect();
    armsim_output::recording::header(&names)
}

/// One recorded row: t, then per joint the twelve columns of [`csv_header`].
fn csv_row(t: f64, row: &[crate::run::JointSample]) -> Vec<String> {
    armsim_output::recording::row(t, row)
}

/// The most samples of one repetition kept in memory for the plots; longer repetitions are
/// thinned evenly to this many (the CSV keeps every sample).
pub const PLOT_SAMPLES: usize = 20_000;

/// Streams one repetition's samples to `csv/<mode>/repNN.csv` as they are made (the same bytes as
/// [`write_experiment`] writes from memory), keeping at most [`PLOT_SAMPLES`] of them for the plots.
pub struct CsvSink {
    writer: Option<csv::Writer<std::io::BufWriter<std::fs::File>>>,
    path: std::path::PathBuf,
    error: Option<std::io::Error>,
    keep_every: usize,
    seen: usize,
    /// The row's fields, written again for every row (no allocation per row).
    fields: Vec<String>,
    /// The samples kept for the plots.
    pub kept: Vec<(f64, Vec<crate::run::JointSample>)>,
}

impl CsvSink {
    /// Creates `path` (and its folder) with the header of `arm`'s CSV. `expected` is the number of
    /// samples the repetition will record; `keep` whether to keep any for the plots.
    pub fn create(
        arm: &ArmModel,
        path: &std::path::Path,
        expected: usize,
        keep: bool,
    ) -> Result<Self, armsim_output::OutputError> {
        let io = |e| armsim_output::OutputError::Io {
            path: path.to_path_buf(),
            source: e,
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = std::fs::File::create(path).map_err(io)?;
        let mut writer = armsim_output::csv_writer(std::io::BufWriter::new(file));
        writer
            .write_record(csv_header(arm))
            .map_err(|e| io(e.into()))?;
        Ok(CsvSink {
            writer: Some(writer),
            path: path.to_path_buf(),
            error: None,
            keep_every: if keep {
                expected.div_ceil(PLOT_SAMPLES).max(1)
            } else {
                0
            },
            seen: 0,
            fields: Vec::new(),
            kept: Vec::new(),
        })
    }

    /// Flushes the file; the first write error, if any.
    pub fn finish(
        mut self,
    ) -> Result<Vec<(f64, Vec<crate::run::JointSample>)>, armsim_output::OutputError> {
        let io = |e| armsim_output::OutputError::Io {
            path: self.path.clone(),
            source: e,
        };
        if let Some(e) = self.error.take() {
            return Err(io(e));
        }
        if let Some(w) = self.writer.take() {
            w.into_inner()
                .map_err(|e| io(e.into_error()))?
                .into_inner()
                .map_err(|e| io(e.into_error()))?
                .sync_all()
                .map_err(io)?;
        }
        Ok(self.kept)
    }
}

impl crate::run::SampleSink for CsvSink {
    fn record(&mut self, t: f64, row: &[crate::run::JointSample]) {
        #[allow(clippy::manual_is_multiple_of)]
        // is_multiple_of needs Rust 1.87; rust-version is 1.85
        if self.keep_every > 0 && self.seen % self.keep_every == 0 {
            self.kept.push((t, row.to_vec()));
        }
        self.seen += 1;
        if let (Some(w), None) = (self.writer.as_mut(), self.error.as_ref()) {
            armsim_output::recording::row_into(t, row, &mut self.fields);
            if let Err(e) = w.write_record(&self.fields) {
                self.error = Some(e.into());
            }
        }
    }
}

fn csv(arm: &ArmModel, rep: &crate::run::Repetition) -> Vec<u8> {
    armsim_output::csv_bytes(
        &csv_header(arm),
        rep.samples.iter().map(|(t, row)| csv_row(*t, row)),
    )
}

/// Writes every output the spec asks for into `dir`.
pub fn write_experiment(
    arm: &ArmModel,
    runs: &[ModeRuns],
    summary: &Summary,
    studies: Option<&crate::studies::Studies>,
    rehearsal: Option<&crate::rehearsal::Rehearsal>,
    dir: &StagedDir,
) -> Result<(), ReportError> {
    dir.write(
        "spec.toml",
        arm.spec.with_absolute_paths().to_toml().as_bytes(),
    )?;
    if let Some(st) = studies {
        dir.write(
            "studies.json",
            (serde_json::to_string_pretty(st).expect("studies serialise") + "\n").as_bytes(),
        )?;
    }
    if let Some(r) = rehearsal {
        dir.write(
            "rehearsal.json",
            (serde_json::to_string_pretty(r).expect("rehearsal serialises") + "\n").as_bytes(),
        )?;
    }
    dir.write(
        "summary.json",
        (serde_json::to_string_pretty(summary).expect("summary serialises") + "\n").as_bytes(),
    )?;
    if arm.spec.outputs.csv {
        for r in runs.iter().filter(|r| !r.csv_streamed) {
            for (i, rep) in r.repetitions.iter().enumerate() {
                dir.write(
                    &format!("csv/{}/rep{:02}.csv", r.mode.name(), i + 1),
                    &csv(arm, rep),
                )?;
            }
        }
    }
    if arm.spec.outputs.plots {
        plot_tracking(arm, runs, dir)?;
        plot_end_effector(arm, runs, dir)?;
        plot_adaptation(arm, summary, dir)?;
        plot_torques(arm, runs, dir)?;
        let mut md = report_markdown(arm, summary);
        if let Some(st) = studies {
            md.push_str(&studies_markdown(arm, st));
        }
        if let Some(r) = rehearsal {
            md.push_str(&crate::rehearsal::markdown(r));
        }
        dir.write("report.md", md.as_bytes())?;
    }
    Ok(())
}

fn plot_tracking(arm: &ArmModel, runs: &[ModeRuns], dir: &StagedDir) -> Result<(), ReportError> {
    let mut panels = Vec::new();
    for (j, jt) in arm.joints.iter().enumerate() {
        let mut p = Panel::new(
            format!(
                "{} (friction x{}): tracking error, last repetition",
                jt.name, jt.friction_variation
            ),
            "t [s]",
            "e [deg]",
        )
        .hline(0.0);
        for (c, r) in runs.iter().enumerate() {
            if let Some(rep) = r.repetitions.last() {
                let pts = rep
                    .samples
                    .iter()
                    .map(|(t, row)| (*t, row[j].e.to_degrees()))
                    .collect();
                p = p.with(Series::line(r.mode.name(), pts, c));
            }
        }
        panels.push(p);
    }
    draw_png(&dir.file("tracking_error.png")?, 1000, 260, &panels)?;
    Ok(())
}

/// The end effector's position error |FK(q_ref) − FK(q)| along the last repetition of each mode.
fn plot_end_effector(
    arm: &ArmModel,
    runs: &[ModeRuns],
    dir: &StagedDir,
) -> Result<(), ReportError> {
    let mb = &arm.multibody;
    let mut ws = mb.workspace();
    let link = arm.end_effector;
    let mut p = Panel::new(
        format!(
            "end effector `{}`: position error along the path, last repetition",
            arm.model.links[link].name
        ),
        "t [s]",
        "|FK(q_ref) − FK(q)| [mm]",
    )
    .hline(0.0);
    let (mut q, mut q_ref) = (vec![0.0; arm.joints.len()], vec![0.0; arm.joints.len()]);
    for (c, r) in runs.iter().enumerate() {
        if let Some(rep) = r.repetitions.last() {
            let pts = rep
                .samples
                .iter()
                .map(|(t, row)| {
                    for (j, x) in row.iter().enumerate() {
                        q[j] = x.q;
                        q_ref[j] = x.q_ref;
                    }
                    armsim_dynamics::forward_kinematics(mb, &mut ws, &q);
                    let a = armsim_dynamics::link_pose(mb, &ws, link).pos;
                    armsim_dynamics::forward_kinematics(mb, &mut ws, &q_ref);
                    let b = armsim_dynamics::link_pose(mb, &ws, link).pos;
                    (*t, 1e3 * (b - a).norm())
                })
                .collect();
            p = p.with(Series::line(r.mode.name(), pts, c));
        }
    }
    draw_png(&dir.file("end_effector_error.png")?, 1000, 320, &[p])?;
    Ok(())
}

fn plot_adaptation(arm: &ArmModel, summary: &Summary, dir: &StagedDir) -> Result<(), ReportError> {
    let mut panels = Vec::new();
    for js in &summary.joints {
        let mut p = Panel::new(
            format!(
                "{} (friction x{}): e_ss per repetition",
                js.name, js.friction_variation
            ),
            "repetition",
            "e_ss [deg]",
        )
        .hline(0.0);
        for (c, (mode, series)) in js.e_ss_deg.iter().enumerate() {
            for (sense, v) in [("+", &series.pos), ("-", &series.neg)] {
                let pts: Vec<(f64, f64)> = v
                    .iter()
                    .enumerate()
                    .filter_map(|(i, e)| e.map(|e| (i as f64 + 1.0, e)))
                    .collect();
                p = p.with(
                    Series::line(format!("{mode} {sense}"), pts, c).styled(Style::LinePoints),
                );
            }
        }
        panels.push(p);
        let gains = |v: &Vec<f64>| {
            v.iter()
                .enumerate()
                .map(|(i, g)| (i as f64, *g))
                .collect::<Vec<_>>()
        };
        panels.push(
            Panel::new(
                format!("{}: fuzzy gain before repetition k", js.name),
                "repetition",
                "g",
            )
            .with(Series::line("g +", gains(&js.gain.pos), 0).styled(Style::LinePoints))
            .with(Series::line("g -", gains(&js.gain.neg), 1).styled(Style::LinePoints))
            .hline(1.0),
        );
    }
    let _ = arm;
    draw_png(&dir.file("ess_and_gain.png")?, 1000, 220, &panels)?;
    Ok(())
}

fn plot_torques(arm: &ArmModel, runs: &[ModeRuns], dir: &StagedDir) -> Result<(), ReportError> {
    let Some(r) = runs.iter().rev().find(|r| !r.repetitions.is_empty()) else {
        return Ok(());
    };
    let rep = r.repetitions.last().expect("non-empty");
    let mut panels = Vec::new();
    for (j, jt) in arm.joints.iter().enumerate() {
        let s = |f: &dyn Fn(&crate::run::JointSample) -> f64| {
            rep.samples
                .iter()
                .map(|(t, row)| (*t, f(&row[j])))
                .collect::<Vec<_>>()
        };
        panels.push(
            Panel::new(
                format!("{}: torques, {} last repetition", jt.name, r.mode.name()),
                "t [s]",
                "[N m] rotor side",
            )
            .with(Series::line("T_m", s(&|x| x.motor_torque), 0))
            .with(Series::line("T_c", s(&|x| x.control_torque), 2))
            .with(Series::line(
                "g * T_hat_at",
                s(&|x| x.gain * x.estimated_friction),
                1,
            ))
            .with(Series::line("T_at", s(&|x| x.friction), 3)),
        );
    }
    draw_png(&dir.file("torques.png")?, 1000, 260, &panels)?;
    Ok(())
}

fn last(v: &[Option<f64>]) -> Option<f64> {
    v.last().copied().flatten()
}

fn last_flag(v: &[Option<bool>]) -> Option<bool> {
    v.last().copied().flatten()
}

fn fmt(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.4}"))
}

/// The e_ss table (unsettled windows marked, with PD's time constant) and the fuzzy updates' status.
fn ess_table(r: &mut String, arm: &ArmModel, s: &Summary) {
    let _ = writeln!(r, "| joint | friction | none + | none − | nn + | nn − | nn×fuzzy + | nn×fuzzy − | g + | g − |\n|---|---|---|---|---|---|---|---|---|---|");
    let mut unsettled = 0usize;
    for j in &s.joints {
        // An ideal joint's servo errors are far below the drives': shown in exponent form.
        let fmt = |x: Option<f64>| match x {
            Some(v) if j.ideal => format!("{v:.1e}"),
            _ => fmt(x),
        };
        let mut get = |m: CompensationMode| {
            let m = m.name();
            let e = j
                .e_ss_deg
                .get(m)
                .map(|x| (last(&x.pos), last(&x.neg)))
                .unwrap_or((None, None));
            let settled = j
                .settled
                .get(m)
                .map(|x| (last_flag(&x.pos), last_flag(&x.neg)))
                .unwrap_or((None, None));
            let mark = |e: Option<f64>, ok: Option<bool>, n: &mut usize| match (e, ok) {
                (Some(_), Some(false)) => {
                    *n += 1;
                    format!("{}*", fmt(e))
                }
                _ => fmt(e),
            };
            (
                mark(e.0, settled.0, &mut unsettled),
                mark(e.1, settled.1, &mut unsettled),
            )
        };
        let (a, b) = get(CompensationMode::None);
        let (c, d) = get(CompensationMode::Nn);
        let (e, f) = get(CompensationMode::NnFuzzy);
        if j.ideal {
            let _ = writeln!(
                r,
                "| {} | ideal | {a} | {b} | {c} | {d} | {e} | {f} | – | – |",
                j.name
            );
            continue;
        }
        let _ = writeln!(
            r,
            "| {} | ×{} | {a} | {b} | {c} | {d} | {e} | {f} | {} | {} |",
            j.name,
            j.friction_variation,
            fmt(j.gain.pos.last().copied()),
            fmt(j.gain.neg.last().copied())
        );
    }
    ideal_paragraph(r, arm);
    if unsettled > 0 {
        unsettled_note(r, arm, s, unsettled);
    }
    hold_motion_paragraph(r, s);
    hold_lengths_paragraph(r, s);
    let adaptations: Vec<String> = s
        .joints
        .iter()
        .filter(|j| !j.ideal && (!j.adaptation.pos.is_empty() || !j.adaptation.neg.is_empty()))
        .map(|j| {
            let name = |a: Option<&armsim_control::Adaptation>| {
                a.map_or("–".to_string(), |a| {
                    serde_json::to_value(a)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default()
                })
            };
            format!(
                "{} {} / {}",
                j.name,
                name(j.adaptation.pos.last()),
                name(j.adaptation.neg.last())
            )
        })
        .collect();
    if !adaptations.is_empty() {
        let _ = writeln!(
            r,
            "\nThe fuzzy gains' last update (+ / −; `saturated`: the window's motor torque was clamped and the gain \
             kept; `not_improving`: a raise that did not reduce |e_ss| was taken back; `at_bound`: held at {:?}; \
             `unsettled`: the window had not settled, the gain kept (the paper's rule); `hunting`: a limit \
             cycle lowered the gain (the evidence rule); `approaching`: the paper's rule moved the gain on a \
             window still closing (the evidence rule); `in_dead_band`: |e_ss| below the dead band): {}.",
            armsim_control::GAIN_BOUNDS,
            adaptations.join(", ")
        );
        gain_paths(r, s);
    }
}

/// The ideal joints, where the robot has any: what their servo is and that they are outside the
/// comparison.
fn ideal_paragraph(r: &mut String, arm: &ArmModel) {
    let spec = &arm.spec;
    let ideal: Vec<String> = arm
        .joints
        .iter()
        .filter_map(|jt| {
            jt.ideal.map(|servo| {
                format!(
                    "`{}` (K = {:.3e} N·m/rad, D = {:.3e} N·m·s/rad)",
                    jt.name, servo.stiffness, servo.damping
                )
            })
        })
        .collect();
    if !ideal.is_empty() {
        let _ = writeln!(
            r,
            "\nIdeal joints, position servos without a drive model (no rotor, friction, network or fuzzy gain; critically \
             damped at ω = {:.0} rad/s, with {} as feed-forward): {}. Their errors are the servo's; they \
             are outside the modes' comparison.",
            crate::model::IDEAL_SERVO_BANDWIDTH_STEPS / spec.physics_dt,
            if arm.settings.inverse_dynamics {
                "the reference's inverse dynamics, its gravity taken at the arm's pose"
            } else {
                "the gravity and M_jj·q̈_ref"
            },
            ideal.join(", ")
        );
    }
}

/// The note under the e_ss table when `unsettled` of its windows had not settled, with PD alone's
/// time constants where PD alone is among them.
fn unsettled_note(r: &mut String, arm: &ArmModel, s: &Summary, unsettled: usize) {
    let spec = &arm.spec;
    let window = spec.steady_state_window;
    let pd_unsettled = s.modes.contains(&CompensationMode::None)
        && s.segments.iter().any(|g| {
            g.joints
                .iter()
                .any(|j| j.settled.get(CompensationMode::None.name()) == Some(&false))
        });
    let tau: Vec<String> = arm
        .joints
        .iter()
        .filter(|jt| jt.is_drive())
        .map(|jt| {
            let slip = jt
                .friction
                .slip_coefficient(armsim_actuator::Sense::Pos)
                .max(jt.friction.slip_coefficient(armsim_actuator::Sense::Neg));
            format!("{} {:.0} s", jt.name, slip * jt.gear_ratio() / jt.pd.kp)
        })
        .collect();
    let holds = spec.trajectory.segments.iter().map(|g| g.hold);
    let (lo, hi) = holds.fold((f64::INFINITY, 0.0_f64), |(lo, hi), h| {
        (lo.min(h), hi.max(h))
    });
    let hold = if hi > lo {
        format!("{lo}–{hi}")
    } else {
        format!("{lo}")
    };
    let _ = write!(
        r,
        "\n\\* {unsettled} of these windows had not settled: the rotor was not stuck through the last {window} s and the \
         error drifted by more than {drift}° over it, so the figure is not a steady-state error.",
        drift = crate::run::SETTLED_DRIFT_DEG,
    );
    if pd_unsettled {
        let _ = write!(
            r,
            " PD alone approaches slowly: a rotor sliding in the slip branch (friction `c_slip·θ̇_r`, the slip slope \
             `T_at(θ̇_lim)/θ̇_lim`) under `T_c = Kp·e` closes the error as a first-order lag with time constant \
             τ = c_slip·n/Kp: {} here, against holds of {hold} s.",
            tau.join(", "),
        );
    }
    let _ = writeln!(r);
}

/// Every gain that moved, with its path over the repetitions.
fn gain_paths(r: &mut String, s: &Summary) {
    let paths: Vec<String> = s
        .joints
        .iter()
        .flat_map(|j| [(j, "+", &j.gain.pos), (j, "−", &j.gain.neg)])
        .filter(|(_, _, g)| g.iter().any(|&x| x != 1.0))
        .map(|(j, sense, g)| format!("{} {sense} {}", j.name, gain_path(g)))
        .collect();
    if !paths.is_empty() {
        let _ = writeln!(
            r,
            "\nThe gains' paths from the first repetition on (a gain that stops moving is written once, \
             with the repetitions it held for): {}.",
            paths.join("; ")
        );
    }
}

/// `1.000 → 1.047 → 1.143 (×8)`: the gains before each repetition, a run of equal ones written once
/// with its length.
fn gain_path(gains: &[f64]) -> String {
    let mut parts: Vec<(f64, usize)> = Vec::new();
    for &g in gains {
        match parts.last_mut() {
            Some((last, n)) if *last == g => *n += 1,
            _ => parts.push((g, 1)),
        }
    }
    parts
        .iter()
        .map(|&(g, n)| {
            if n > 1 {
                format!("{g:.3} (×{n})")
            } else {
                format!("{g:.3}")
            }
        })
        .collect::<Vec<_>>()
        .join(" → ")
}

/// The unsettled hold windows of the last repetition sorted into approaches and limit cycles, and
/// for the limit cycles how far the compensation exceeded the friction (nothing where every window
/// settled).
fn hold_motion_paragraph(r: &mut String, s: &Summary) {
    let mut counts: Vec<String> = Vec::new();
    let mut swing: Option<(f64, String, String)> = None;
    let (mut surplus, mut within_rms) = (Vec::new(), Vec::new());
    let mut any = false;
    for mode in s.modes.iter().map(|m| m.name()) {
        let (mut approaching, mut hunting) = (0usize, 0usize);
        for seg in &s.segments {
            for j in &seg.joints {
                if j.settled.get(mode) != Some(&false) {
                    continue;
                }
                if j.hunting.get(mode) != Some(&true) {
                    approaching += 1;
                    continue;
                }
                hunting += 1;
                if let Some(&a) = j.hold_swing_deg.get(mode) {
                    if swing.as_ref().is_none_or(|(b, _, _)| a > *b) {
                        swing = Some((a, j.name.clone(), mode.to_string()));
                    }
                }
                if let Some(&x) = j.compensation_surplus_nm.get(mode) {
                    surplus.push(x);
                    let rmse = s
                        .joints
                        .iter()
                        .find(|k| k.name == j.name)
                        .and_then(|k| k.network.as_ref())
                        .map(|q| q.accuracy.rmse_nm);
                    if let Some(rmse) = rmse {
                        within_rms.push(x.abs() <= rmse);
                    }
                }
            }
        }
        any |= approaching + hunting > 0;
        counts.push(format!(
            "{mode} {approaching} approaching, {hunting} hunting"
        ));
    }
    if !any {
        return;
    }
    let _ = write!(
        r,
        "\nEvery hold's window at the last repetition that had not settled, per mode: {}. Approaching: the \
         error was still moving one way (at most one reversal of the sliding rotor), which a longer hold may \
         let settle. Hunting: the sliding rotor reversed \
         at least {} times in the hold's second half, a limit cycle that no hold length ends.",
        counts.join("; "),
        crate::hold::HUNTING_REVERSALS,
    );
    if let Some((a, joint, mode)) = swing {
        let mean = surplus.iter().sum::<f64>() / surplus.len().max(1) as f64;
        let (lo, hi) = surplus
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            });
        let _ = write!(
            r,
            " The widest cycle swung e by ±{a:.4}° ({joint}, {mode}). While the rotor slid in the hunting \
             windows, the compensation g·T̂_at exceeded the friction it met, in the direction of motion, by \
             {mean:.2e} N·m on average ({lo:.2e} to {hi:.2e} over the windows)"
        );
        if mean > 0.0 {
            let _ = write!(
                r,
                ": over-compensation, which feeds energy into the motion instead of taking it out, the classic \
                 cause of a friction compensator's limit cycle."
            );
        } else {
            let _ = write!(
                r,
                ": the compensation fell short of the friction, so these cycles are not fed by \
                 over-compensation."
            );
        }
        if !within_rms.is_empty() {
            let k = within_rms.iter().filter(|&&b| b).count();
            let _ = write!(
                r,
                " In {k} of these {} windows the surplus was within the joint network's RMS error on its \
                 training patterns (table below){}",
                within_rms.len(),
                if k > 0 {
                    ": a network of that accuracy can hunt in holds."
                } else {
                    "."
                }
            );
        }
    }
    let _ = writeln!(r);
}

/// Where holds went on to settle (`hold_max`): what ended them at the last repetition and how long
/// they lasted, per mode (nothing where every hold is fixed).
fn hold_lengths_paragraph(r: &mut String, s: &Summary) {
    use crate::run::HoldEnd;
    let mut parts = Vec::new();
    for mode in s.modes.iter().map(|m| m.name()) {
        let mut ends = [0usize; 3];
        let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
        for seg in &s.segments {
            let (Some(end), Some(&h)) = (seg.hold_end.get(mode), seg.hold_s.get(mode)) else {
                continue;
            };
            let i = match end {
                HoldEnd::Fixed => continue,
                HoldEnd::Settled => 0,
                HoldEnd::Hunting => 1,
                HoldEnd::Ceiling => 2,
            };
            ends[i] += 1;
            lo = lo.min(h);
            hi = hi.max(h);
        }
        if ends.iter().sum::<usize>() > 0 {
            parts.push(format!(
                "{mode} {} settled, {} hunting, {} at the ceiling, lasting {lo:.1}–{hi:.1} s",
                ends[0], ends[1], ends[2]
            ));
        }
    }
    if !parts.is_empty() {
        let _ = writeln!(
            r,
            "\nHolds with `hold_max` go on until every joint that moved has settled or is hunting, at most to \
             `hold_max`. At the last repetition: {}.",
            parts.join("; ")
        );
    }
}

/// The tracking during motion: per segment the end effector's error, per joint the RMS in motion
/// and the nn_fuzzy / none ratios (of that RMS, and of the settled e_ss).
fn motion_tables(r: &mut String, s: &Summary) {
    let modes: Vec<&str> = s.modes.iter().map(|m| m.name()).collect();
    let moving: Vec<(usize, &crate::experiment::SegmentSummary)> = s
        .segments
        .iter()
        .enumerate()
        .filter(|(_, g)| !g.end_effector_rms_mm.is_empty())
        .collect();
    if moving.is_empty() {
        return;
    }
    let _ = writeln!(
        r,
        "\nTracking during each segment's motion (from its start to its hold, on the trajectory's clock, which holds that go on to settle delay), last repetition: the end effector `{}`'s position error |FK(q_ref) − FK(q)| in mm, RMS / max:\n",
        s.end_effector
    );
    let _ = writeln!(
        r,
        "| segment | kind | motion [s] | {} |\n|---|---|---|{}",
        modes.join(" | "),
        "---|".repeat(modes.len())
    );
    for (k, g) in &moving {
        let cells: Vec<String> = modes
            .iter()
            .map(
                |m| match (g.end_effector_rms_mm.get(*m), g.end_effector_max_mm.get(*m)) {
                    (Some(a), Some(b)) => format!("{a:.3} / {b:.3}"),
                    _ => "–".into(),
                },
            )
            .collect();
        let _ = writeln!(
            r,
            "| {k} | {} | {:.2}–{:.2} | {} |",
            g.kind,
            g.start_s,
            g.motion_end_s,
            cells.join(" | ")
        );
    }
    let (Some(none), Some(fuzzy)) = (
        modes.iter().find(|m| **m == CompensationMode::None.name()),
        modes
            .iter()
            .find(|m| **m == CompensationMode::NnFuzzy.name()),
    ) else {
        return;
    };
    let _ = writeln!(
        r,
        "\nPer joint, nn_fuzzy against PD alone at the last repetition: the RMS tracking error during the motions (holds excluded) and the e_ss at the holds (the worse sense's |e_ss| ratio; \\* where a window of either mode had not settled, so the ratio compares transients; `both lower` is judged on settled windows only):\n\n| joint | RMS in motion {none} [deg] | {fuzzy} [deg] | ratio | e_ss ratio (worse sense) | both lower |\n|---|---|---|---|---|---|"
    );
    for j in &s.joints {
        let (a, b) = (
            j.motion_rms_error_deg.get(*none),
            j.motion_rms_error_deg.get(*fuzzy),
        );
        let rms_ratio = match (a, b) {
            (Some(a), Some(b)) if *a > 0.0 => Some(b / a),
            _ => None,
        };
        let ess = ess_ratio(j, none, fuzzy);
        let lower = match (rms_ratio, ess) {
            _ if j.ideal => "– (ideal)",
            (Some(x), Some((y, true))) => {
                if x < 1.0 && y < 1.0 {
                    "yes"
                } else {
                    "**no**"
                }
            }
            (Some(x), Some((_, false))) if x >= 1.0 => "**no** (in motion)",
            (Some(_), Some((_, false))) => "unsettled",
            _ => "–",
        };
        let _ = writeln!(
            r,
            "| {} | {} | {} | {} | {} | {} |",
            j.name,
            a.map_or("–".into(), |x| format!("{x:.4}")),
            b.map_or("–".into(), |x| format!("{x:.4}")),
            rms_ratio.map_or("–".into(), |x| format!("{x:.3}")),
            match ess {
                Some((x, true)) => format!("{x:.3}"),
                Some((x, false)) => format!("{x:.3}\\*"),
                None => "–".into(),
            },
            lower
        );
    }
}

/// The worse sense's |e_ss(fuzzy)| / |e_ss(none)| at the last repetition, and whether every window
/// used had settled in both modes; `None` where the joint made no move.
fn ess_ratio(j: &crate::experiment::JointSummary, none: &str, fuzzy: &str) -> Option<(f64, bool)> {
    let (en, ef, sn, sf) = (
        j.e_ss_deg.get(none)?,
        j.e_ss_deg.get(fuzzy)?,
        j.settled.get(none)?,
        j.settled.get(fuzzy)?,
    );
    let mut worst: Option<(f64, bool)> = None;
    for (e0, e1, s0, s1) in [
        (&en.pos, &ef.pos, &sn.pos, &sf.pos),
        (&en.neg, &ef.neg, &sn.neg, &sf.neg),
    ] {
        let (Some(a), Some(b)) = (last(e0), last(e1)) else {
            continue;
        };
        if a == 0.0 {
            continue;
        }
        let settled = last_flag(s0) == Some(true) && last_flag(s1) == Some(true);
        let x = (b / a).abs();
        worst = Some(match worst {
            None => (x, settled),
            Some((w, ok)) => (w.max(x), ok && settled),
        });
    }
    worst
}

/// How long each joint's rotor spent beyond the friction fit's junction, where the continued law
/// gives the friction (worst mode), or that none did.
fn beyond_fit(r: &mut String, s: &Summary) {
    let beyond: Vec<String> = s
        .joints
        .iter()
        .filter_map(|j| {
            let worst = j.beyond_fit_fraction.values().copied().fold(0.0, f64::max);
            (worst > 0.0).then(|| format!("{} {:.1}%", j.name, 100.0 * worst))
        })
        .collect();
    if beyond.is_empty() {
        let _ = writeln!(
            r,
            "No rotor went beyond the friction fit's junction: the paper's law held throughout."
        );
    } else {
        let _ = writeln!(
            r,
            "Time with the rotor beyond the friction fit's junction, where the continued law gives the friction (worst mode): {}.",
            beyond.join(", ")
        );
    }
}

/// The set-up's warnings (a coarse step, a clamped parameter, ...), under the report's opening
/// lines: every figure after them is conditioned on them. Nothing when there are none.
fn setup_warnings(r: &mut String, warnings: &[String]) {
    if warnings.is_empty() {
        return;
    }
    let _ = writeln!(
        r,
        "**Set-up warnings**: every figure below is conditioned on them.\n"
    );
    for w in warnings {
        let _ = writeln!(r, "- {}", w.strip_prefix("warning: ").unwrap_or(w));
    }
    r.push('\n');
}

/// The markdown report.
pub fn report_markdown(arm: &ArmModel, s: &Summary) -> String {
    let spec = &arm.spec;
    let mut r = String::new();
    let _ = writeln!(
        r,
        "# armsim run: {} on the {} engine\n",
        s.robot,
        s.engine.name()
    );
    let _ = writeln!(
        r,
        "Physics step {} s, control period {} s, {} repetitions of {:.1} s{} per mode, feed-forward: {}, \
         network torque input `{}`. Simulated {:.0} s in {:.1} s of loop time (real-time factor {:.0}; {:.1} s for the whole run, training and side studies included){}.\n",
        s.dt,
        s.control_period,
        spec.repetitions,
        arm.total_time(),
        if arm.trajectory.max_total_time() > arm.total_time() {
            format!(
                " with every hold at its nominal length (up to {:.1} s where holds go on to settle)",
                arm.trajectory.max_total_time()
            )
        } else {
            String::new()
        },
        match (spec.feedforward, spec.gravity_feedforward) {
            (crate::spec::Feedforward::InverseDynamics, _) => "inverse dynamics of the reference (RNEA + rotor inertia)",
            (_, true) => "gravity (PD+G)",
            (_, false) => "none (PD)",
        },
        match spec.network_input {
            crate::spec::NetworkInput::Resulting => "resulting (T_m − g_j/n)",
            crate::spec::NetworkInput::Motor => "motor (T_m)",
        },
        s.sim_time_s,
        s.loop_wall_time_s,
        s.real_time_factor,
        s.wall_time_s,
        if s.complete { "" } else { " — **incomplete: interrupted**" }
    );
    setup_warnings(&mut r, &s.warnings);
    let _ = writeln!(r, "e_ss in degrees (e = q_ref − q, mean over the last {} s of each hold), at the last repetition:\n", spec.steady_state_window);
    ess_table(&mut r, arm, s);
    motion_tables(&mut r, s);
    if let Some(a) = crate::ablation::ablation_markdown(s, spec.fuzzy_dead_band_deg) {
        r.push_str(&a);
    }
    if s.joints.iter().any(|j| j.network.is_some()) {
        let _ = writeln!(
            r,
            "\nEach joint's network on its own training patterns (accuracy = 1 − RMS/range, the paper's 98%; \
             ∂NN/∂T at rest near 1: it learned the stick reaction; the figures that decide settling \
             (docs/model.md): `a`, the settling law's loop gain at rest (– where the law is off), and \
             NN/T_at, the network's largest ratio to the nominal friction between θ̇_lim and the fit's \
             junction, above 1 an over-compensation near breakaway at g = 1):\n\n\
             | joint | accuracy | R² | RMS [N·m] | patterns | ∂NN/∂T at rest | a | NN/T_at near breakaway | RMS creep / stick-slip / fit / beyond the fit [N·m] | trained up to [rad/s] |\n|---|---|---|---|---|---|---|---|---|---|"
        );
        for (j, jt) in s.joints.iter().zip(&arm.joints) {
            if let Some(q) = &j.network {
                let _ = writeln!(
                    r,
                    "| {} | {:.4} | {:.4} | {:.2e} | {} | {:.3} | {} | {:.3} | {} | {} |",
                    j.name,
                    q.accuracy.accuracy,
                    q.accuracy.r2,
                    q.accuracy.rmse_nm,
                    q.accuracy.patterns,
                    q.dnn_dtorque_at_rest,
                    jt.bounds
                        .rest
                        .map_or("–".to_string(), |b| format!("{:.4}", b.loop_gain)),
                    q.breakaway_ratio,
                    q.bands
                        .iter()
                        .map(|b| if b.patterns > 0 {
                            format!("{:.2e}", b.rmse_nm)
                        } else {
                            "–".into()
                        })
                        .collect::<Vec<_>>()
                        .join(" / "),
                    if q.range.peak_rotor_speed > 0.0 {
                        format!(
                            "{:.1}{}",
                            q.range.peak_rotor_speed,
                            if q.range.velocity_knee.is_some() {
                                " (compressive input)"
                            } else {
                                ""
                            }
                        )
                    } else {
                        "the protocol's moves".into()
                    },
                );
            }
        }
    }
    let _ = writeln!(r, "\n![tracking error](tracking_error.png)\n\n![end effector error](end_effector_error.png)\n\n![e_ss and gain](ess_and_gain.png)\n\n![torques](torques.png)\n");
    beyond_fit(&mut r, s);
    r
}

/// The largest |e_ss| of a variant over both senses, per joint \[deg\].
fn worst(v: &crate::studies::Variant) -> Vec<f64> {
    v.e_ss_deg
        .iter()
        .map(|(_, p, n)| p.unwrap_or(0.0).abs().max(n.unwrap_or(0.0).abs()))
        .collect()
}

/// The side studies as markdown; the findings are computed from the variants' numbers.
pub fn studies_markdown(arm: &ArmModel, st: &crate::studies::Studies) -> String {
    let mut r = String::new();
    let _ = writeln!(
        r,
        "\n## Side studies (one repetition each, Featherstone engine, friction as above)\n"
    );
    let Some(first) = st.variants.iter().find(|v| !v.e_ss_deg.is_empty()) else {
        return r;
    };
    let _ = write!(r, "| variant | mode |");
    for (name, _, _) in &first.e_ss_deg {
        let _ = write!(r, " {name} + / − |");
    }
    let _ = writeln!(r, "\n|---|---|{}", "---|".repeat(first.e_ss_deg.len()));
    for v in &st.variants {
        let _ = write!(r, "| {} | {} |", v.label, v.mode);
        if let Some(b) = &v.blow_up {
            let _ = writeln!(r, " blew up: {b} |");
            continue;
        }
        for (_, p, n) in &v.e_ss_deg {
            let _ = write!(r, " {} / {} |", fmt(*p), fmt(*n));
        }
        r.push('\n');
    }
    let find = |label: &str| {
        st.variants
            .iter()
            .find(|v| v.label.starts_with(label) && v.blow_up.is_none())
    };
    r.push('\n');
    if let (Some(base), Some(motor)) = (find("as specified"), find("network fed T_m")) {
        let (b, m) = (worst(base), worst(motor));
        let ratios: Vec<String> = arm
            .joints
            .iter()
            .zip(b.iter().zip(&m))
            .map(|(j, (b, m))| format!("{} {:.1}×", j.name, m / b.max(1e-12)))
            .collect();
        let _ = writeln!(
            r,
            "- **Gravity and the network's input.** Fed the motor torque instead of the resulting torque, the \
             largest |e_ss| of each joint changes by: {}.",
            ratios.join(", ")
        );
    }
    if let (Some(damped), Some(undamped)) = (
        find("drives as specified, physics step 0.1 ms"),
        find("undamped drives"),
    ) {
        let (d, u) = (worst(damped), worst(undamped));
        let modes: Vec<String> = arm
            .joints
            .iter()
            .enumerate()
            .map(|(j, jt)| {
                format!(
                    "{} √(K/M_jj) = {:.0} rad/s, |e_ss| {:.4}° → {:.4}°",
                    jt.name,
                    (arm.springs.stiffness[j] / jt.link_inertia).sqrt(),
                    d[j],
                    u[j]
                )
            })
            .collect();
        let _ = writeln!(
            r,
            "- **The undamped drive (ζ = 0), both at a 0.1 ms step.** Damped → undamped, per joint: {}. Nothing but \
             friction while the rotor slides damps the torsion mode; at a 1 ms step the implicit drive springs damp \
             it numerically, so these rows use 0.1 ms.",
            modes.join("; ")
        );
    } else if st
        .variants
        .iter()
        .any(|v| v.label.starts_with("undamped") && v.blow_up.is_some())
    {
        let _ = writeln!(r, "- **The undamped drive (ζ = 0)** blew up (see its row).");
    }
    if let (Some(with_g), Some(no_g)) = (
        find("PD + G, no compensation"),
        find("PD without gravity feed-forward, no compensation"),
    ) {
        let (a, b) = (worst(with_g), worst(no_g));
        let rows: Vec<String> = arm
            .joints
            .iter()
            .zip(a.iter().zip(&b))
            .map(|(j, (a, b))| format!("{} {:.4}° → {:.4}°", j.name, a, b))
            .collect();
        let _ = writeln!(
            r,
            "- **PD without G.** Without the gravity feed-forward the PD must build the gravity torque from the \
             error; largest |e_ss| without compensation, PD + G → PD: {}.",
            rows.join(", ")
        );
    }
    r
}
