//! From the spec's segments to each joint's reference ([`JointPath`]), with every check that needs
//! the robot: joint limits, URDF velocity limits and the drives' rotor speed limits along the path,
//! the gravity load within the torque limit, Cartesian paths solvable by IK away from singularities.
//! Also measures what the reference asks of each drive ([`TrajectoryNeeds`]): the sizing check, the
//! friction envelope and the networks' training range are derived from it.

use std::collections::BTreeMap;
use std::path::Path;

use armsim_actuator::Sense;
use armsim_control::{CubicSpline, JointPath, MinimumJerkMove, Reference, SampledPath};
use armsim_dynamics::{gravity, rnea, Multibody};
use armsim_model::ActuatorsFile;
use nalgebra::{Rotation3, Unit, Vector3};

use crate::error::SetupError;
use crate::model::{ArmJoint, ArmTrajectory, ResolvedSegment};
use crate::setup::JointNames;
use crate::spec::{
    CartesianPath, CartesianSpec, ExperimentSpec, Motion, Segment, SegmentKind, Waypoint,
};
use armsim_dynamics::ik::{Ik, IkFailure};

/// Check samples per second of motion (and at least [`MIN_CHECK_SAMPLES`] per segment).
const CHECK_RATE: f64 = 200.0;
/// The fewest check samples per segment.
const MIN_CHECK_SAMPLES: usize = 200;
/// The most check samples per segment.
const MAX_CHECK_SAMPLES: usize = 200_000;
/// A reference slower than this does not count as motion \[rad/s\] (link side): it gives a joint no
/// sense and no e_ss window in the segment (IK and spline rounding stay far below it).
pub const MOTION_SPEED: f64 = 1e-6;
/// A recorded path's first row may differ from where the arm is by at most this \[rad\].
pub const FILE_START_TOLERANCE: f64 = 1e-3;
/// The most rows a recorded path may have.
pub const MAX_FILE_ROWS: usize = 10_000_000;

/// What the reference asks of each drive, over the whole trajectory (rotor side).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryNeeds {
    /// Worst gravity load g_j/n, signed \[N·m\].
    pub worst_gravity_load: Vec<f64>,
    /// Peak rotor speed n|q̇_ref| \[rad/s\].
    pub peak_rotor_speed: Vec<f64>,
    /// Peak friction-relevant torque `|T_m − g_j/n|` the reference needs: the rotor's and the links'
    /// inertia and Coriolis terms plus the nominal sliding friction at n·q̇_ref \[N·m\].
    pub friction_relevant_torque: Vec<f64>,
    /// Peak motor torque `|T_m|` the reference needs with the plant's friction, and the segment and
    /// time \[s\] where it peaks.
    pub motor_torque: Vec<(f64, usize, f64)>,
}

/// Resolves every segment in order from `home`.
pub(crate) fn resolve_trajectory(
    spec: &ExperimentSpec,
    names: &JointNames,
    multibody: &Multibody,
    joints: &[ArmJoint],
    actuators: &ActuatorsFile,
    home: &[f64],
) -> Result<(ArmTrajectory, TrajectoryNeeds), SetupError> {
    let n = joints.len();
    let mut needs = TrajectoryNeeds {
        worst_gravity_load: vec![0.0; n],
        peak_rotor_speed: vec![0.0; n],
        friction_relevant_torque: vec![0.0; n],
        motor_torque: vec![(0.0, 0, 0.0); n],
    };
    let mut segments = Vec::new();
    let mut t = spec.trajectory.rest;
    let mut at = home.to_vec();
    for (k, seg) in spec.trajectory.segments.iter().enumerate() {
        let (moves, motion_end, cartesian_link) = match &seg.motion {
            Motion::Waypoints(w) => waypoint_paths(w, k, names, &at, t)?,
            Motion::Cartesian(c) => cartesian_paths(spec, seg, c, k, names, multibody, &at, t)?,
            Motion::File(f) => file_paths(spec, seg, f, k, names, &at, t)?,
            Motion::Targets(targets) => target_paths(seg, targets, k, names, &at, t)?,
        };
        let mut resolved = ResolvedSegment {
            kind: seg.kind(),
            moves,
            start: t,
            motion_end,
            end: motion_end + seg.hold,
            hold_extension: seg.hold_max.map_or(0.0, |m| m - seg.hold),
            senses: vec![None; n],
            cartesian_link,
        };
        let check = Check {
            names,
            multibody,
            joints,
            actuators,
            segment: k,
        };
        check.along(&mut resolved, &mut needs)?;
        if seg.kind() == SegmentKind::Targets {
            // A minimum-jerk move's sense is that of its displacement (as before the other kinds).
            for (j, mv) in resolved.moves.iter().enumerate() {
                let d = mv.end_position() - at[j];
                resolved.senses[j] = (d != 0.0).then(|| Sense::of(d));
            }
        }
        t = resolved.end;
        for (j, mv) in resolved.moves.iter().enumerate() {
            at[j] = mv.end_position();
        }
        segments.push(resolved);
    }
    Ok((
        ArmTrajectory {
            segments,
            total_time: t,
        },
        needs,
    ))
}

/// A `targets` segment: one minimum-jerk move per joint.
fn target_paths(
    seg: &Segment,
    targets: &BTreeMap<String, f64>,
    k: usize,
    names: &JointNames,
    at: &[f64],
    t: f64,
) -> Result<(Vec<JointPath>, f64, Option<usize>), SetupError> {
    let mut to = at.to_vec();
    for (name, q) in targets {
        let j = names.index(name, &format!("trajectory.segments[{k}].targets"))?;
        names.within(j, *q, format!("`trajectory.segments[{k}].targets.{name}`"))?;
        to[j] = *q;
    }
    let duration = seg.duration.unwrap_or(0.0);
    let moves = (0..at.len())
        .map(|j| {
            JointPath::MinimumJerk(MinimumJerkMove {
                start: at[j],
                end: to[j],
                rest: t,
                duration,
                hold: seg.hold,
            })
        })
        .collect();
    Ok((moves, t + duration, None))
}

/// A `waypoints` segment: a clamped cubic spline per joint through the current pose and every
/// waypoint (unlisted joints keep their last value).
fn waypoint_paths(
    waypoints: &[Waypoint],
    k: usize,
    names: &JointNames,
    at: &[f64],
    t: f64,
) -> Result<(Vec<JointPath>, f64, Option<usize>), SetupError> {
    let n = at.len();
    let mut times = vec![t];
    let mut values: Vec<Vec<f64>> = at.iter().map(|q| vec![*q]).collect();
    for (w, p) in waypoints.iter().enumerate() {
        times.push(t + p.at);
        for v in values.iter_mut() {
            let last = *v.last().expect("the start value");
            v.push(last);
        }
        for (name, q) in &p.q {
            let field = format!("trajectory.segments[{k}].waypoints[{w}].q");
            let j = names.index(name, &field)?;
            names.within(j, *q, format!("`{field}.{name}`"))?;
            *values[j].last_mut().expect("pushed") = *q;
        }
    }
    let end = *times.last().expect("at least the start");
    let moves = (0..n)
        .map(|j| spline(times.clone(), std::mem::take(&mut values[j]), names, k))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((moves, end, None))
}

fn spline(
    times: Vec<f64>,
    values: Vec<f64>,
    names: &JointNames,
    k: usize,
) -> Result<JointPath, SetupError> {
    CubicSpline::clamped(times, values)
        .map(JointPath::Spline)
        .ok_or_else(|| names.segment_error(k, "its times are not strictly increasing".into()))
}

/// A `file` segment: the CSV's joint columns, a clamped cubic spline each.
fn file_paths(
    spec: &ExperimentSpec,
    seg: &Segment,
    file: &Path,
    k: usize,
    names: &JointNames,
    at: &[f64],
    t: f64,
) -> Result<(Vec<JointPath>, f64, Option<usize>), SetupError> {
    let path = spec.spec_dir.join(file);
    let RecordedPath { times, columns } = read_recorded_path(&path, names)?;
    let shown = path.display().to_string();
    let mut moves: Vec<JointPath> = Vec::with_capacity(at.len());
    let end = t + times.last().expect("two rows");
    for (j, q0) in at.iter().enumerate() {
        match columns.iter().find(|(c, _)| *c == j) {
            Some((_, values)) => {
                if (values[0] - q0).abs() > FILE_START_TOLERANCE {
                    return Err(names.segment_error(
                        k,
                        format!(
                            "{shown}: its first row has `{}` = {} rad, but the arm is at {q0} rad there (at most {FILE_START_TOLERANCE} rad apart; the path must start where the arm is)",
                            names.model.joints[j].name, values[0]
                        ),
                    ));
                }
                for (i, q) in values.iter().enumerate() {
                    names.within(
                        j,
                        *q,
                        format!("{shown}: row {} `{}`", i + 2, names.model.joints[j].name),
                    )?;
                }
                let absolute = times.iter().map(|x| t + x).collect();
                moves.push(spline(absolute, values.clone(), names, k)?);
            }
            None => moves.push(JointPath::MinimumJerk(MinimumJerkMove {
                start: *q0,
                end: *q0,
                rest: t,
                duration: end - t,
                hold: seg.hold,
            })),
        }
    }
    Ok((moves, end, None))
}

/// Reads `t_s` and joint columns; times from the first row. Errors name the file, line and column.
fn read_recorded_path(path: &Path, names: &JointNames) -> Result<RecordedPath, SetupError> {
    let shown = path.display().to_string();
    let bad = |message: String| SetupError::Conflict {
        spec: names.source.into(),
        message: format!("{shown}: {message}"),
    };
    // Streamed from a regular file of bounded size (not a device or a pipe), refused at its first
    // NUL byte or over-long line.
    let stream = armsim_output::limits::open_text(path, armsim_output::limits::MAX_LOG_BYTES)
        .map_err(|e| bad(format!("cannot read the recorded path: {e}")))?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(stream);
    let headers = reader
        .headers()
        .map_err(|e| bad(format!("line 1: {e}")))?
        .clone();
    let note = armsim_output::csv_input::separator_note(headers.iter());
    if !note.is_empty() {
        return Err(bad(format!("line 1: one column `{}`{note}", &headers[0])));
    }
    let mut time_column = None;
    let mut columns = Vec::new();
    for (c, h) in headers.iter().enumerate() {
        if h == "t_s" {
            time_column = Some(c);
        } else {
            let j = names.index(h, &format!("{shown}: column {}", c + 1))?;
            if columns.iter().any(|(_, jj)| *jj == j) {
                return Err(bad(format!("line 1: column `{h}` appears twice")));
            }
            columns.push((c, j));
        }
    }
    let Some(time_column) = time_column else {
        return Err(bad(
            "line 1: no `t_s` column (expected `t_s` and one column per joint name)".into(),
        ));
    };
    let mut times = Vec::new();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); columns.len()];
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        let record = record.map_err(|e| bad(format!("line {line}: {e}")))?;
        if times.len() >= MAX_FILE_ROWS {
            return Err(bad(format!("more than {MAX_FILE_ROWS} rows")));
        }
        let number = |c: usize| -> Result<f64, SetupError> {
            let text = record.get(c).unwrap_or("");
            text.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    bad(format!(
                        "line {line}, column {} (`{}`): `{text}` is not a finite number",
                        c + 1,
                        &headers[c]
                    ))
                })
        };
        let time = number(time_column)?;
        if let Some(&last) = times.last() {
            if time <= last {
                return Err(bad(format!(
                    "line {line}: t_s = {time} does not increase (the previous row has {last})"
                )));
            }
        }
        times.push(time);
        for (i, (c, _)) in columns.iter().enumerate() {
            values[i].push(number(*c)?);
        }
    }
    if times.len() < 2 {
        return Err(bad(
            "fewer than two rows: a path needs a start and an end".into()
        ));
    }
    let t0 = times[0];
    for x in times.iter_mut() {
        *x -= t0;
    }
    if times[times.len() - 1] > crate::spec::MAX_SEGMENT_TIME {
        return Err(bad(format!(
            "it lasts {} s, beyond the ceiling of {} s",
            times[times.len() - 1],
            crate::spec::MAX_SEGMENT_TIME
        )));
    }
    Ok(RecordedPath {
        times,
        columns: columns.into_iter().map(|(_, j)| j).zip(values).collect(),
    })
}

/// A recorded path as read: times from the first row \[s\], and per listed joint its angles \[rad\].
struct RecordedPath {
    times: Vec<f64>,
    columns: Vec<(usize, Vec<f64>)>,
}

/// A `cartesian` segment: IK at every control instant of a minimum-jerk time law along the path.
#[allow(clippy::too_many_arguments)] // the segment, its path, and where and when it starts
fn cartesian_paths(
    spec: &ExperimentSpec,
    seg: &Segment,
    c: &CartesianSpec,
    k: usize,
    names: &JointNames,
    multibody: &Multibody,
    at: &[f64],
    t: f64,
) -> Result<(Vec<JointPath>, f64, Option<usize>), SetupError> {
    let model = names.model;
    let link = model.link_index(&c.link).ok_or_else(|| {
        SetupError::field(
            names.source,
            format!("trajectory.segments[{k}].cartesian.link"),
            format!("\"{}\"", c.link),
            format!(
                "a link of {} (links: {})",
                model.source.display(),
                model
                    .links
                    .iter()
                    .map(|l| l.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
    })?;
    let lower: Vec<f64> = model.joints.iter().map(|j| j.lower).collect();
    let upper: Vec<f64> = model.joints.iter().map(|j| j.upper).collect();
    let mut ik = Ik::new(multibody, link, lower, upper);
    let (p0, r0) = ik.pose(at);
    let shape = PathShape::new(c, p0).map_err(|m| names.segment_error(k, m))?;
    let duration = seg.duration.unwrap_or(0.0);
    let rows = (duration / spec.control_period).round().max(1.0) as usize;
    let step = duration / rows as f64;
    let mut q = at.to_vec();
    let mut solved: Vec<Vec<f64>> = Vec::with_capacity(rows + 1);
    solved.push(q.clone());
    for i in 1..=rows {
        let tau = i as f64 / rows as f64;
        let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let goal = shape.at(s);
        if let Err(failure) = ik.solve(&mut q, &goal, &r0) {
            let why = match failure {
                IkFailure::Unreachable {
                    position_error,
                    rotation_error,
                } => format!(
                    "unreachable at t = {:.4} s into the segment, the point [{:.4}, {:.4}, {:.4}] m: IK within the joint limits stops {position_error:.2e} m and {rotation_error:.2e} rad short",
                    tau * duration,
                    goal.x,
                    goal.y,
                    goal.z
                ),
                IkFailure::Singular {
                    smallest_singular_value,
                } => format!(
                    "singular at t = {:.4} s into the segment, the point [{:.4}, {:.4}, {:.4}] m: the Jacobian's smallest singular value is {smallest_singular_value:.2e} (below {:.0e})",
                    tau * duration,
                    goal.x,
                    goal.y,
                    goal.z,
                    armsim_dynamics::ik::SINGULAR_VALUE_FLOOR
                ),
            };
            return Err(names.segment_error(k, format!("cartesian path to `{}`: {why}", c.link)));
        }
        solved.push(q.clone());
    }
    let moves = (0..at.len())
        .map(|j| {
            let column: Vec<f64> = solved.iter().map(|row| row[j]).collect();
            JointPath::Sampled(SampledPath {
                start: t,
                step,
                rows: differentiate(&column, step),
            })
        })
        .collect();
    Ok((moves, t + duration, Some(link)))
}

/// Velocity and acceleration of a path tabulated at `h`, by central differences; the ends are at
/// rest (the time law's velocity is zero there), mirrored for the acceleration.
fn differentiate(q: &[f64], h: f64) -> Vec<Reference> {
    let last = q.len() - 1;
    (0..=last)
        .map(|i| {
            let (prev, next) = match i {
                0 => (q[1.min(last)], q[1.min(last)]),
                i if i == last => (q[last - 1], q[last - 1]),
                i => (q[i - 1], q[i + 1]),
            };
            let velocity = if i == 0 || i == last {
                0.0
            } else {
                (next - prev) / (2.0 * h)
            };
            Reference {
                position: q[i],
                velocity,
                acceleration: (next - 2.0 * q[i] + prev) / (h * h),
            }
        })
        .collect()
}

/// The geometric path of a Cartesian segment, by its arc parameter s ∈ [0, 1].
pub enum PathShape {
    /// From `start` to `end`.
    Line {
        /// Start \[m\].
        start: Vector3<f64>,
        /// End \[m\].
        end: Vector3<f64>,
    },
    /// Around `center` about `axis` by `angle` from `start`.
    Arc {
        /// Circle centre \[m\].
        center: Vector3<f64>,
        /// Rotation axis.
        axis: Unit<Vector3<f64>>,
        /// Total angle \[rad\].
        angle: f64,
        /// Start \[m\].
        start: Vector3<f64>,
    },
}

impl PathShape {
    /// The path of `c` from `start`.
    pub fn new(c: &CartesianSpec, start: Vector3<f64>) -> Result<Self, String> {
        let end = Vector3::from(c.to);
        match (c.path, c.via) {
            (CartesianPath::Arc, Some(via)) => {
                let via = Vector3::from(via);
                let (a, b) = (via - start, end - start);
                let normal = a.cross(&b);
                if normal.norm() < 1e-9 * a.norm().max(b.norm()).max(1e-12) {
                    return Err(
                        "the arc's start, via and end are collinear: no circle passes through them"
                            .into(),
                    );
                }
                // Circumcentre of the triangle (start, via, end).
                let center = start
                    + (b.cross(&normal) * a.norm_squared() + normal.cross(&a) * b.norm_squared())
                        / (2.0 * normal.norm_squared());
                let axis = Unit::new_normalize(normal);
                let angle_to = |p: Vector3<f64>| {
                    let (u, v) = (start - center, p - center);
                    let angle = u.cross(&v).dot(&axis).atan2(u.dot(&v));
                    if angle < 0.0 {
                        angle + std::f64::consts::TAU
                    } else {
                        angle
                    }
                };
                // The normal a × b orients the circle so that via comes before end.
                Ok(PathShape::Arc {
                    center,
                    axis,
                    angle: angle_to(end),
                    start,
                })
            }
            _ => Ok(PathShape::Line { start, end }),
        }
    }

    /// The point at arc parameter `s` \[m\].
    pub fn at(&self, s: f64) -> Vector3<f64> {
        match self {
            PathShape::Line { start, end } => start + (end - start) * s,
            PathShape::Arc {
                center,
                axis,
                angle,
                start,
            } => center + Rotation3::from_axis_angle(axis, angle * s) * (start - center),
        }
    }
}

/// The along-the-path checks of one segment.
struct Check<'a> {
    names: &'a JointNames<'a>,
    multibody: &'a Multibody,
    joints: &'a [ArmJoint],
    actuators: &'a ActuatorsFile,
    segment: usize,
}

impl Check<'_> {
    /// Samples the motion: limits, speeds and loads; the senses of non-`targets` segments (the
    /// direction each joint last moved in); and the needs.
    fn along(
        &self,
        seg: &mut ResolvedSegment,
        needs: &mut TrajectoryNeeds,
    ) -> Result<(), SetupError> {
        let n = self.joints.len();
        let k = self.segment;
        let duration = seg.motion_end - seg.start;
        let samples =
            ((duration * CHECK_RATE).ceil() as usize).clamp(MIN_CHECK_SAMPLES, MAX_CHECK_SAMPLES);
        let mut ws = self.multibody.workspace();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut tau, mut g) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..=samples {
            let time = seg.start + duration * i as f64 / samples as f64;
            for j in 0..n {
                let r = seg.moves[j].sample(time);
                q[j] = r.position;
                qd[j] = r.velocity;
                qdd[j] = r.acceleration;
                if r.velocity.abs() > MOTION_SPEED {
                    seg.senses[j] = Some(Sense::of(r.velocity));
                }
            }
            rnea(self.multibody, &mut ws, &q, &qd, &qdd, &mut tau);
            gravity(self.multibody, &mut ws, &q, &mut g);
            for j in 0..n {
                let jt = &self.joints[j];
                let jm = &self.names.model.joints[j];
                let when = time - seg.start;
                self.names.within(
                    j,
                    q[j],
                    format!(
                        "`trajectory.segments[{k}]` at t = {when:.4} s into it, `{}`",
                        jm.name
                    ),
                )?;
                if jm.velocity > 0.0 && qd[j].abs() > jm.velocity * (1.0 + 1e-9) {
                    return Err(self.names.segment_error(
                        k,
                        format!(
                            "joint `{}` would move at {:.4} rad/s at t = {when:.4} s into it, beyond its URDF velocity limit {} rad/s: make the motion slower",
                            jm.name,
                            qd[j].abs(),
                            jm.velocity
                        ),
                    ));
                }
                if jt.is_ideal() {
                    // No drive to check: the servo follows; only its load is recorded (link side).
                    if g[j].abs() > needs.worst_gravity_load[j].abs() {
                        needs.worst_gravity_load[j] = g[j];
                    }
                    continue;
                }
                let ng = jt.gear_ratio();
                let rotor_speed = ng * qd[j].abs();
                if rotor_speed > jt.rotor_speed_limit() {
                    return Err(SetupError::RotorSpeed {
                        spec: self.names.source.into(),
                        segment: k,
                        joint: jt.name.clone(),
                        speed: rotor_speed,
                        limit: jt.rotor_speed_limit(),
                    });
                }
                let load = g[j] / ng;
                if load.abs() > jt.bounds.torque_limit {
                    return Err(SetupError::GravityLoad {
                        spec: self.names.source.into(),
                        segment: k,
                        joint: jt.name.clone(),
                        load: load.abs(),
                        torque_limit: jt.bounds.torque_limit,
                        actuators: self.actuators.path.display().to_string(),
                    });
                }
                if load.abs() > needs.worst_gravity_load[j].abs() {
                    needs.worst_gravity_load[j] = load;
                }
                needs.peak_rotor_speed[j] = needs.peak_rotor_speed[j].max(rotor_speed);
                let rotor_inertia = jt.elastic.rotor_inertia * ng * qdd[j];
                let dynamic = (tau[j] - g[j]) / ng;
                let v = ng * qd[j];
                let relevant = (rotor_inertia + dynamic + jt.nominal_friction.sliding(v)).abs();
                needs.friction_relevant_torque[j] = needs.friction_relevant_torque[j].max(relevant);
                let motor = (rotor_inertia + tau[j] / ng + jt.plant.sliding(v)).abs();
                if motor > needs.motor_torque[j].0 {
                    needs.motor_torque[j] = (motor, k, when);
                }
            }
        }
        Ok(())
    }
}
