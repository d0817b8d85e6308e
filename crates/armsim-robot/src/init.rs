//! `armsim robot init`: a robot folder for a URDF the user brings. The URDF is never copied or
//! edited; the folder's `robot.toml` refers to it. It holds `actuators.toml` (every drive sized by
//! [`crate::sizing`], each value with a comment saying where it came from), `experiment.toml` (every
//! drive out and back, holds until settled, +20% friction on the two most loaded joints, all three
//! modes) and `README.md` (the numbers and the warnings). Prismatic joints are locked; a joint that
//! mimics another is locked with it where its leader is locked, and is coupled to it otherwise.
//!
//! And `armsim robot check`: per joint, the gravity load against the torque limit, the torsion mode
//! against the step, the friction size against the torque limit, and the networks' expected range.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use armsim_dynamics::Multibody;
use armsim_model::{ActuatorsFile, JointKind, RobotModel};
use nalgebra::Vector3;

use crate::sizing::{joint_loads, size_drive, unsizable, JointLoad, SizedDrive};
use armsim_model::robot::{resolve_robot, RobotError, RobotFile};

/// Configurations sampled for the loads (plus home).
pub const LOAD_SAMPLES: usize = 2048;
/// The experiment's friction variation on the two most loaded joints (+20%, as the default's).
pub const FRICTION_VARIATION: f64 = 1.2;
/// The experiment moves each joint by this share of its range …
pub const MOVE_FRACTION: f64 = 0.1;
/// … and at most this far \[rad\] (20°).
pub const MAX_MOVE: f64 = 0.35;
/// The experiment's peak link speed as a share of the joint's speed limit.
pub const SPEED_FRACTION: f64 = 0.25;

/// The written experiment's control period \[s\].
pub const CONTROL_PERIOD: f64 = 1e-3;

/// Options of `armsim robot init`.
#[derive(Debug, Clone)]
pub struct InitOptions {
    /// `--package-path NAME=DIR`, written into `robot.toml` (absolute).
    pub package_paths: Vec<(String, PathBuf)>,
    /// Gear ratio of every drive.
    pub gear_ratio: f64,
    /// `--effort NAME=N·m` where the URDF has none.
    pub effort: BTreeMap<String, f64>,
    /// `--velocity NAME=rad/s` where the URDF has none.
    pub velocity: BTreeMap<String, f64>,
    /// The largest physics step of the written experiment \[s\]; smaller where a drive's
    /// torsion mode needs it ([`crate::sizing::physics_step`]).
    pub physics_dt: f64,
}

impl Default for InitOptions {
    fn default() -> Self {
        InitOptions {
            package_paths: Vec::new(),
            gear_ratio: 100.0,
            effort: BTreeMap::new(),
            velocity: BTreeMap::new(),
            physics_dt: 1e-3,
        }
    }
}

/// Why `robot init` cannot size a robot.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InitError {
    /// Loading the URDF.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The URDF has nothing to drive, or a joint lacks what the sizing needs.
    #[error("{urdf}: {message}")]
    Unsizable {
        /// The URDF.
        urdf: String,
        /// Which joint and what to pass instead.
        message: String,
    },
    /// A `--effort` or `--velocity` that names no joint or is not positive.
    #[error("{option}: {expected}")]
    BadOption {
        /// The option as given, e.g. `--effort elbow=-3`.
        option: String,
        /// What is wrong with it and what was expected.
        expected: String,
    },
    /// Writing the folder.
    #[error(transparent)]
    Output(#[from] armsim_output::OutputError),
    /// The written experiment does not pass `armsim run`'s checks (nothing is kept).
    #[error("the written experiment fails armsim run's checks (nothing was written): {0}")]
    Check(Box<armsim_arm::setup::SetupError>),
}

/// The sized robot: what `robot init` writes.
#[derive(Debug, Clone)]
pub struct RobotPlan {
    /// The URDF (as found).
    pub urdf: PathBuf,
    /// The model with the locked joints merged.
    pub model: RobotModel,
    /// Locked joints and why.
    pub locked: Vec<(String, f64, String)>,
    /// One per drive, in the model's order.
    pub drives: Vec<SizedDrive>,
    /// Home of the experiment \[rad\].
    pub home: Vec<f64>,
    /// The experiment's move per joint \[rad\].
    pub moves: Vec<f64>,
    /// The experiment's move duration \[s\].
    pub move_duration: f64,
    /// The joints whose friction the experiment raises.
    pub varied: Vec<String>,
    /// Warnings for README.md and the terminal.
    pub warnings: Vec<String>,
    /// The written experiment's physics step \[s\], a whole fraction of its 1 ms control period.
    pub physics_dt: f64,
    /// The drive whose torsion mode chose it, and that mode \[rad/s\] (none where 1 ms does).
    pub fastest_mode: Option<(String, f64)>,
}

/// Where the experiment starts a joint: its zero, kept [`HOME_MARGIN`] of the range inside the
/// limits (a zero at a limit would put the way back on the limit, which rounding can cross).
pub fn home_of(lower: f64, upper: f64) -> f64 {
    let (lo, hi) = crate::sizing::sample_range(lower, upper);
    let m = HOME_MARGIN * (hi - lo);
    0.0_f64.clamp(lo + m, hi - m)
}

/// A position as experiment.toml writes it: to 1e-4 rad (0.006°), so that a file meant to be read
/// and edited says 0.521 and not 0.5209999999999999, unless the rounding would leave
/// [`lower`, `upper`] (a target on a limit): then as computed, which prints exactly.
pub fn tidy_position(x: f64, lower: f64, upper: f64) -> f64 {
    let r = (x * 1e4).round() / 1e4;
    if r >= lower && r <= upper {
        r
    } else {
        x
    }
}

/// The share of a joint's range its home stays inside the limits.
pub const HOME_MARGIN: f64 = 0.05;

/// `--effort` and `--velocity` name moving joints of `free` and give positive values.
fn check_options(free: &RobotModel, options: &InitOptions, urdf: &Path) -> Result<(), InitError> {
    for (flag, map) in [
        ("--effort", &options.effort),
        ("--velocity", &options.velocity),
    ] {
        for (name, v) in map {
            if free.joint_index(name).is_none() {
                return Err(InitError::BadOption {
                    option: format!("{flag} {name}={v}"),
                    expected: format!("no moving joint `{name}` in {}", urdf.display()),
                });
            }
            if !(v.is_finite() && *v > 0.0) {
                return Err(InitError::BadOption {
                    option: format!("{flag} {name}={v}"),
                    expected: "expected a positive number".into(),
                });
            }
        }
    }
    Ok(())
}

/// The joints to lock, each with its value and why, and the couplings to report: prismatic joints
/// are locked at their zero within the limits, a revolute joint whose limits are equal at them; a `<mimic>` follower is locked with its leader where
/// the leader is locked (at m·v + o, what the loader would do), and is otherwise coupled to it (the
/// leader's drive then carries it).
#[allow(clippy::type_complexity)] // (name, value, why) per lock, one line per coupling
fn locks_and_couplings(free: &RobotModel) -> (Vec<(String, f64, String)>, Vec<String>) {
    let mut locked: Vec<(String, f64, String)> = Vec::new();
    for j in &free.joints {
        if j.kind == JointKind::Prismatic {
            let value = 0.0_f64.clamp(j.lower, j.upper);
            let why = "prismatic (a gripper finger or a linear axis): no harmonic drive";
            locked.push((j.name.clone(), value, why.to_string()));
        } else if j.kind == JointKind::Revolute && j.upper - j.lower <= 1e-9 {
            // A range of zero width: no move to make, nothing for a drive to do.
            let mut why = format!(
                "revolute with lower = upper = {} rad: it cannot move, so it gets no drive",
                j.lower
            );
            if j.effort == 0.0 && j.velocity == 0.0 {
                // `<limit lower="0" upper="0" effort="0" velocity="0"/>`: a placeholder more often
                // than a lock; say how to make it a drive.
                why.push_str(
                    "; its <limit> is all zeros: give it a range, effort and velocity, or make it \
                     type=\"continuous\" with `--effort`/`--velocity`, to drive it",
                );
            }
            locked.push((j.name.clone(), j.lower, why));
        }
    }
    let mut coupled = Vec::new();
    for m in &free.mimic_joints {
        match locked
            .iter()
            .find(|(n, _, _)| *n == m.leader)
            .map(|(_, v, _)| *v)
        {
            Some(v) => {
                let value = m.multiplier * v + m.offset;
                let why = format!(
                    "mimics `{}`, which is locked at {v}: locked with it",
                    m.leader
                );
                locked.push((m.joint.name.clone(), value, why));
            }
            None => coupled.push(format!(
                "{}: follows `{}` (q = {} q_{} + {}), coupled: `{}`'s drive carries it",
                m.joint.name, m.leader, m.multiplier, m.leader, m.offset, m.leader
            )),
        }
    }
    (locked, coupled)
}

/// Sizes the URDF at `urdf` with `options` (nothing is written).
pub fn plan_robot(urdf: &Path, options: &InitOptions) -> Result<RobotPlan, InitError> {
    let source = resolve_robot(urdf, None, &options.package_paths, &[], false)?;
    let free = source.load_model(BTreeMap::new())?;
    check_options(&free, options, urdf)?;
    let (locked, coupled) = locks_and_couplings(&free);
    let lock_map: BTreeMap<String, f64> = locked.iter().map(|(n, v, _)| (n.clone(), *v)).collect();
    let mut model = source.load_model(lock_map)?;
    if model.dof() == 0 {
        return Err(InitError::Unsizable {
            urdf: urdf.display().to_string(),
            message: if locked.is_empty() {
                "no moving joint: expected at least one revolute or continuous joint to drive"
                    .into()
            } else {
                format!(
                    "no moving joint left to drive once these are locked: {}; expected at least \
                     one revolute or continuous joint",
                    locked
                        .iter()
                        .map(|(n, _, why)| format!("`{n}` ({why})"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            },
        });
    }
    for j in &mut model.joints {
        if let Some(&e) = options.effort.get(&j.name) {
            j.effort = e;
        }
        if let Some(&v) = options.velocity.get(&j.name) {
            j.velocity = v;
        }
    }
    for j in 0..model.dof() {
        if let Some(message) = unsizable(&model, j) {
            return Err(InitError::Unsizable {
                urdf: urdf.display().to_string(),
                message,
            });
        }
    }
    let home: Vec<f64> = model
        .joints
        .iter()
        .map(|j| home_of(j.lower, j.upper))
        .collect();
    let mb = Multibody::new(&model, Vector3::from(armsim_dynamics::DEFAULT_GRAVITY));
    let loads: Vec<JointLoad> = joint_loads(&mb, &model, &home, LOAD_SAMPLES);
    let drives: Vec<SizedDrive> = (0..model.dof())
        .map(|j| size_drive(&model, j, loads[j], options.gear_ratio))
        .collect();
    let fastest = drives
        .iter()
        .map(|d| (d.name.clone(), d.torsion_frequency[1]))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let top = fastest.as_ref().map_or(0.0, |f| f.1);
    let (physics_dt, substeps) =
        crate::sizing::physics_step(CONTROL_PERIOD, options.physics_dt, top);
    // The URDF loader's own warnings first: what it kept or changed conditions every value below.
    let mut warnings: Vec<String> = model.warnings.iter().map(|w| w.to_string()).collect();
    for d in &drives {
        for n in &d.notes {
            warnings.push(format!("{}: {n}", d.name));
        }
    }
    warnings.extend(coupled);
    for (name, v, why) in &locked {
        warnings.push(format!("{name}: locked at {v} ({why})"));
    }
    let mut moves = Vec::new();
    let mut duration: f64 = 2.0;
    for (j, joint) in model.joints.iter().enumerate() {
        let (lo, hi) = crate::sizing::sample_range(joint.lower, joint.upper);
        let room_up = hi - home[j];
        let room_down = home[j] - lo;
        let size = (MOVE_FRACTION * (hi - lo)).min(MAX_MOVE);
        let d = if room_up >= room_down {
            size.min(room_up)
        } else {
            -size.min(room_down)
        };
        moves.push(d);
        let speed = joint
            .velocity
            .min(drives[j].rotor_speed_limit / drives[j].gear_ratio);
        duration = duration.max(1.875 * d.abs() / (SPEED_FRACTION * speed));
    }
    let mut by_load: Vec<usize> = (0..model.dof()).collect();
    by_load.sort_by(|&a, &b| {
        loads[b]
            .worst_gravity_load
            .total_cmp(&loads[a].worst_gravity_load)
            .then(a.cmp(&b))
    });
    let varied = by_load
        .iter()
        .take(2)
        .map(|&j| model.joints[j].name.clone())
        .collect();
    Ok(RobotPlan {
        urdf: source.urdf,
        model,
        locked,
        drives,
        home,
        moves,
        move_duration: (duration * 10.0).ceil() / 10.0,
        varied,
        warnings,
        physics_dt,
        fastest_mode: fastest.filter(|_| substeps > 1),
    })
}

/// A path written into the robot folder: relative to `folder` where both are under one root,
/// else absolute.
fn relative_to(path: &Path, folder: &Path) -> PathBuf {
    let abs = |p: &Path| {
        std::fs::canonicalize(p)
            .or_else(|_| {
                let parent = p.parent().filter(|d| !d.as_os_str().is_empty());
                let parent = parent.unwrap_or(Path::new("."));
                std::fs::canonicalize(parent).map(|d| d.join(p.file_name().unwrap_or_default()))
            })
            .unwrap_or_else(|_| p.to_path_buf())
    };
    let (to, from) = (abs(path), abs(folder));
    let (t, f): (Vec<_>, Vec<_>) = (to.components().collect(), from.components().collect());
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    if common <= 1 {
        return to;
    }
    let mut p = PathBuf::new();
    for _ in common..f.len() {
        p.push("..");
    }
    for c in &t[common..] {
        p.push(c);
    }
    p
}

impl RobotPlan {
    /// `robot.toml` for a folder at `folder`.
    pub fn robot_toml(&self, folder: &Path, package_paths: &[(String, PathBuf)]) -> String {
        let file = RobotFile {
            urdf: relative_to(&self.urdf, folder),
            package_paths: package_paths
                .iter()
                .map(|(k, v)| (k.clone(), relative_to(v, folder)))
                .collect(),
        };
        format!(
            "# Written by `armsim robot init`: the URDF this robot folder drives (never copied), relative to\n# this folder, and where its package:// meshes are.\n{}",
            toml::to_string_pretty(&file).unwrap_or_default()
        )
    }

    /// `actuators.toml`, every value commented with its source.
    pub fn actuators_toml(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Harmonic-drive actuators of `{}`, written by `armsim robot init` (README.md beside this file says\n# how each value was chosen). Units: SI, rotor side unless 'link'.",
            self.model.name.escape_debug()
        );
        for d in &self.drives {
            let size = if d.size.extrapolated {
                format!("beyond size 40, rated {:.0} N·m", d.size.rated_torque)
            } else {
                format!(
                    "size {}, rated {:.0} N·m at this ratio",
                    d.size.size, d.size.rated_torque
                )
            };
            let _ = writeln!(
                s,
                "\n[joints.{}]  # worst gravity load {:.3} N·m (link), M_jj {:.3e} … {:.3e} kg·m²; {size}",
                toml_key(&d.name), d.load.worst_gravity_load, d.load.inertia[0], d.load.inertia[1]
            );
            let _ = writeln!(s, "gear_ratio = {}  # --gear-ratio", d.gear_ratio);
            let _ = writeln!(
                s,
                "rotor_inertia = {:e}  # the paper's 1e-3 kg·m² × friction_scale (at least the wave generator's)",
                d.rotor_inertia
            );
            let _ = writeln!(
                s,
                "stiffness = {:e}  # catalogue K1 of the size (link side); torsion mode {:.0} … {:.0} rad/s",
                d.stiffness,
                d.torsion_frequency[0],
                d.torsion_frequency[1]
            );
            let _ = writeln!(
                s,
                "damping_ratio = {}  # DESIGN §2: ζ ≥ 0.2 at K ≤ 1e4",
                d.damping_ratio
            );
            let _ = writeln!(
                s,
                "torque_limit = {}  # the URDF's effort / n, at least the sizing rule max(1.5|g|/n, |g|/n + 0.44 × friction_scale × 1.2); raised where a note below says so",
                d.torque_limit
            );
            let _ = writeln!(
                s,
                "friction_scale = {:.6}  # rated torque / 87 N·m (size 25 at ratio 100, the paper's drive)",
                d.friction_scale
            );
            let _ = writeln!(
                s,
                "kp = {:.6}  # 5 × friction_scale, the paper's ratio",
                d.kp
            );
            let _ = writeln!(
                s,
                "rotor_speed_limit = {:.3}  # the URDF's velocity × n, at most the size's maximum input speed",
                d.rotor_speed_limit
            );
            for n in &d.notes {
                let _ = writeln!(s, "# note: {n}");
            }
        }
        if !self.locked.is_empty() {
            let _ = writeln!(
                s,
                "\n[locked]  # held at a position and merged like fixed joints [rad or m]"
            );
            for (name, v, why) in &self.locked {
                let _ = writeln!(s, "{} = {v}  # {}", toml_key(name), why.escape_debug());
            }
        }
        s
    }

    /// Why the experiment's physics step is what it is, for its comment.
    pub fn step_reason(&self) -> String {
        match &self.fastest_mode {
            Some((name, omega)) => format!(
                "{} steps a control period: the torsion mode of `{}` reaches {omega:.0} rad/s at its catalogue stiffness, kept at ω·dt ≤ {}",
                (CONTROL_PERIOD / self.physics_dt).round(),
                name,
                crate::sizing::MAX_TORSION_STEP
            ),
            None => format!(
                "every torsion mode at ω·dt ≤ {} at the control period",
                crate::sizing::MAX_TORSION_STEP
            ),
        }
    }

    /// `experiment.toml`: every drive out and back, holds until settled.
    pub fn experiment_toml(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# A first experiment on `{}`, written by `armsim robot init`: every drive moves out by a tenth of its\n# range (at most 20°) in {} s (peak speed at most a quarter of its limit) and back, each followed by a hold\n# that goes on until every joint has settled or hunts (hold_max). +20% friction on the two joints with the\n# largest gravity load; PD alone, PD + network and PD + network x fuzzy gain, 10 repetitions each.",
            self.model.name.escape_debug(),
            self.move_duration
        );
        let _ = writeln!(
            s,
            "robot = \".\"\nengine = \"rapier\"\nphysics_dt = {:e}  # {}\ncontrol_period = 1e-3\nfeedforward = \"gravity\"\nmodes = [\"none\", \"nn\", \"nn_fuzzy\"]\nrepetitions = 10\nseed = 1\n",
            self.physics_dt,
            self.step_reason()
        );
        let _ = writeln!(s, "[friction_variation]");
        for v in &self.varied {
            let _ = writeln!(s, "{} = {FRICTION_VARIATION}", toml_key(v));
        }
        let _ = writeln!(s, "\n[trajectory]\nrest = 0.2\n\n[trajectory.home]");
        for (j, joint) in self.model.joints.iter().enumerate() {
            let home = tidy_position(self.home[j], joint.lower, joint.upper);
            let _ = writeln!(s, "{} = {home}", toml_key(&joint.name));
        }
        for (label, k) in [("out", 1.0), ("back", 0.0)] {
            let _ = writeln!(
                s,
                "\n[[trajectory.segments]]   # {label}\nduration = {}\nhold = 8.0\nhold_max = 120.0\n[trajectory.segments.targets]",
                self.move_duration
            );
            for (j, joint) in self.model.joints.iter().enumerate() {
                let home = tidy_position(self.home[j], joint.lower, joint.upper);
                let target = tidy_position(home + k * self.moves[j], joint.lower, joint.upper);
                let _ = writeln!(s, "{} = {target}", toml_key(&joint.name));
            }
        }
        let _ = writeln!(s, "\n[outputs]\nvideo = true");
        s
    }

    /// `README.md` of the folder.
    pub fn readme(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# {} for armsim\n\nWritten by `armsim robot init {}`. The URDF is referred to by `robot.toml`, never copied.\n",
            self.model.name,
            self.urdf.display()
        );
        let _ = writeln!(s, "Run the first experiment with `armsim run {{this folder}}/experiment.toml`; check the drives with `armsim robot check {{this folder}}`.\n");
        let _ = writeln!(s, "| joint | worst gravity load [N·m] | M_jj [kg·m²] | size | rated [N·m] | friction_scale | I_r [kg·m²] | K [N·m/rad] | torsion mode [rad/s] | torque limit [N·m] | rotor speed limit [rad/s] | kp |\n|---|---|---|---|---|---|---|---|---|---|---|---|");
        for d in &self.drives {
            let _ = writeln!(
                s,
                "| {} | {:.3} | {:.3e} … {:.3e} | {} | {:.0} | {:.3} | {:.3e} | {:.3e} | {:.0} … {:.0} | {:.4} | {:.1} | {:.3} |",
                d.name,
                d.load.worst_gravity_load,
                d.load.inertia[0],
                d.load.inertia[1],
                if d.size.extrapolated { "> 40".to_string() } else { d.size.size.to_string() },
                d.size.rated_torque,
                d.friction_scale,
                d.rotor_inertia,
                d.stiffness,
                d.torsion_frequency[0],
                d.torsion_frequency[1],
                d.torque_limit,
                d.rotor_speed_limit,
                d.kp
            );
        }
        let _ = writeln!(
            s,
            "\nHow each value was chosen (armsim's README, \"Adding your robot in two commands\"): the worst gravity load and the range of M_jj from RNEA and CRBA over home and {LOAD_SAMPLES} configurations drawn within the limits; the size, the smallest of the Harmonic Drive SHG/CSG series (sizes 14-40) rated for max(effort / 2, 1.5 × the worst load); friction_scale = its rated torque / 87 N·m (size 25, ratio 100, whose no-load running torque is the paper's friction); the rotor inertia, the paper's 1e-3 kg·m² × friction_scale (at least the wave generator's); the stiffness, the size's catalogue K1, kept whatever its torsion mode: the experiment's physics step is chosen so that the fastest mode √(K/M_jj,min) stays at ω·dt ≤ {} (here {:e} s: {}); the torque limit, the URDF's effort / n, raised where it breaks the sizing rule; the rotor speed limit, the URDF's velocity × n, capped at the size's maximum input speed; kp = 5 × friction_scale (the paper's).",
            crate::sizing::MAX_TORSION_STEP,
            self.physics_dt,
            self.step_reason()
        );
        if self.warnings.is_empty() {
            let _ = writeln!(
                s,
                "\nNo value departs from its rule, and no joint is locked."
            );
        } else {
            let _ = writeln!(s, "\nWarnings:\n");
            for w in &self.warnings {
                let _ = writeln!(s, "- {w}");
            }
        }
        s
    }
}

/// The written experiment's moves are slowed until every drive's motor-torque need along them
/// (inertia, link dynamics, friction at speed) is at most this share of its torque limit.
pub const TORQUE_NEED_SHARE: f64 = 0.8;

/// Writes the plan into `out` atomically (staged beside it, then renamed); `out` must not exist
/// unless `force`. The experiment's moves are first slowed (×1.5 at a time, at most 8 times) until
/// every drive's torque need is within [`TORQUE_NEED_SHARE`] of its limit, and the staged experiment
/// is put through `armsim run`'s checks ([`armsim_arm::setup::prepare`]: limits, sizing rule,
/// torque needs); if it fails, nothing is written. `plan.move_duration` is the one written.
pub fn write_robot_folder(
    plan: &mut RobotPlan,
    out: &Path,
    package_paths: &[(String, PathBuf)],
    force: bool,
) -> Result<PathBuf, InitError> {
    // The folder the URDF lives in is never replaced: it holds the URDF and its meshes.
    let canonical = |p: &Path| std::fs::canonicalize(p).ok();
    let urdf_dir = plan.urdf.parent().filter(|p| !p.as_os_str().is_empty());
    let urdf_dir = urdf_dir.unwrap_or(Path::new("."));
    if canonical(out).is_some_and(|o| Some(o) == canonical(urdf_dir)) {
        return Err(InitError::BadOption {
            option: format!("--out {}", out.display()),
            expected: "that is the URDF's own folder, which robot init never replaces (it holds the URDF and its meshes); choose a new folder".into(),
        });
    }
    let dir = armsim_output::StagedDir::create(out, force)?;
    dir.write("robot.toml", plan.robot_toml(out, package_paths).as_bytes())?;
    dir.write("actuators.toml", plan.actuators_toml().as_bytes())?;
    let source = out.join("experiment.toml").display().to_string();
    let spec_of = |plan: &RobotPlan| {
        let mut spec = armsim_arm::spec::ExperimentSpec::parse(&plan.experiment_toml(), &source)
            .map_err(|e| InitError::Check(Box::new(e)))?;
        spec.spec_dir = dir.path().to_path_buf();
        Ok::<_, InitError>(spec)
    };
    for attempt in 0..4 {
        let mut probe = spec_of(plan)?;
        probe.allow_undersized = true;
        let arm = armsim_arm::setup::prepare(&probe, &source)
            .map_err(|e| InitError::Check(Box::new(e)))?;
        let share: Vec<f64> = arm
            .joints
            .iter()
            .zip(&arm.needs.motor_torque)
            .map(|(jt, need)| need.0 / jt.bounds.torque_limit)
            .collect();
        let worst = share.iter().copied().fold(0.0_f64, f64::max);
        if worst <= TORQUE_NEED_SHARE * (1.0 + 1e-9) {
            break;
        }
        if attempt < 2 {
            plan.move_duration = (plan.move_duration * 15.0).ceil() / 10.0;
            plan.warnings.push(format!(
                "the experiment's moves slowed to {} s: a drive needed {:.0}% of its torque limit",
                plan.move_duration,
                100.0 * worst
            ));
            continue;
        }
        // Slower moves no longer help: the need is the friction at speed, not inertia.
        for (d, (x, need)) in plan
            .drives
            .iter_mut()
            .zip(share.iter().zip(&arm.needs.motor_torque))
        {
            if *x > TORQUE_NEED_SHARE * (1.0 + 1e-9) {
                let raised = (need.0 / TORQUE_NEED_SHARE * 1e4).ceil() / 1e4;
                let note = format!(
                    "torque limit raised from {:.4} to {raised:.4} N·m: the experiment's moves need {:.4} N·m (friction at speed, inertia and load), more than {:.0}% of it",
                    d.torque_limit,
                    need.0,
                    100.0 * TORQUE_NEED_SHARE
                );
                d.torque_limit = raised;
                d.notes.push(note.clone());
                plan.warnings.push(format!("{}: {note}", d.name));
            }
        }
        dir.write("actuators.toml", plan.actuators_toml().as_bytes())?;
    }
    let experiment = plan.experiment_toml();
    dir.write("experiment.toml", experiment.as_bytes())?;
    dir.write("README.md", plan.readme().as_bytes())?;
    armsim_arm::setup::prepare(&spec_of(plan)?, &source)
        .map_err(|e| InitError::Check(Box::new(e)))?;
    Ok(dir.commit()?)
}

/// One joint in `armsim robot check`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JointCheck {
    /// Joint name.
    pub name: String,
    /// An ideal joint (no drive model): only its load is reported, link side; nothing is checked.
    pub ideal: bool,
    /// Worst gravity load over the range \[N·m\], rotor side (link side for an ideal joint).
    pub gravity_load: f64,
    /// The sizing rule's torque at that load \[N·m\], rotor side.
    pub required_torque: f64,
    /// The drive's torque limit \[N·m\].
    pub torque_limit: f64,
    /// The limit holds the load plus the friction.
    pub holds_load: bool,
    /// The fastest torsion mode √(K/M_jj,min) \[rad/s\].
    pub torsion_frequency: f64,
    /// The fastest mode kept resolved at the step \[rad/s\].
    pub resolved_frequency: f64,
    /// Friction envelope (0.44 N·m × friction_scale) over the torque limit.
    pub friction_share: f64,
    /// The rotor speed limit \[rad/s\] against the friction fit's junction speed: past it the
    /// networks train with the compressive input.
    pub rotor_speed_limit: f64,
    /// The fit's junction speed \[rad/s\].
    pub fit_junction_speed: f64,
}

/// The physics step a robot folder's `experiment.toml` runs at \[s\] (what `robot init` chose for
/// its drives' torsion modes), or 1 ms where `robot` has none or it does not say.
pub fn folder_physics_dt(robot: &Path) -> f64 {
    std::fs::read_to_string(robot.join("experiment.toml"))
        .ok()
        .and_then(|text| text.parse::<toml::Table>().ok())
        .and_then(|t| t.get("physics_dt").and_then(toml::Value::as_float))
        .filter(|dt| dt.is_finite() && *dt > 0.0 && *dt <= CONTROL_PERIOD)
        .unwrap_or(CONTROL_PERIOD)
}

/// `armsim robot check` of the robot folder (or URDF + actuators) at `robot`.
pub fn check_robot(
    robot: &Path,
    actuators: Option<&Path>,
    package_paths: &[(String, PathBuf)],
    physics_dt: f64,
) -> Result<Vec<JointCheck>, RobotError> {
    let source = resolve_robot(robot, actuators, package_paths, &[], true)?;
    let (model, file) = source.load(&BTreeMap::new(), &[])?;
    Ok(check_model(&model, &file, physics_dt))
}

/// The checks of `model` with its actuators.
pub fn check_model(model: &RobotModel, file: &ActuatorsFile, physics_dt: f64) -> Vec<JointCheck> {
    let home: Vec<f64> = model
        .joints
        .iter()
        .map(|j| home_of(j.lower, j.upper))
        .collect();
    let mb = Multibody::new(model, Vector3::from(armsim_dynamics::DEFAULT_GRAVITY));
    let loads = joint_loads(&mb, model, &home, LOAD_SAMPLES);
    let resolved_frequency = crate::sizing::MAX_TORSION_FREQUENCY_AT_1MS * 1e-3 / physics_dt;
    model
        .joints
        .iter()
        .zip(&file.joints)
        .zip(&loads)
        .map(|((joint, drive), load)| {
            let Some(a) = drive.harmonic() else {
                return JointCheck {
                    name: joint.name.clone(),
                    ideal: true,
                    gravity_load: load.worst_gravity_load,
                    required_torque: 0.0,
                    torque_limit: 0.0,
                    holds_load: true,
                    torsion_frequency: 0.0,
                    resolved_frequency,
                    friction_share: 0.0,
                    rotor_speed_limit: joint.velocity,
                    fit_junction_speed: 0.0,
                };
            };
            let g = load.worst_gravity_load / a.gear_ratio;
            let required = armsim_actuator::required_torque(g, a.friction_scale);
            let junction = armsim_actuator::FrictionModel::new(a.scaled_friction())
                .map(|f| f.junction_speed())
                .unwrap_or(f64::NAN);
            JointCheck {
                name: joint.name.clone(),
                ideal: false,
                gravity_load: g,
                required_torque: required,
                torque_limit: a.torque_limit,
                holds_load: a.torque_limit >= required,
                torsion_frequency: (a.stiffness / load.inertia[0].max(1e-300)).sqrt(),
                resolved_frequency,
                friction_share: a.friction_envelope() / a.torque_limit,
                rotor_speed_limit: a.rotor_speed_limit,
                fit_junction_speed: junction,
            }
        })
        .collect()
}

/// `name` as a TOML key: bare where TOML allows it (letters, digits, `_`, `-`), else a quoted
/// string, so that any name a URDF allows reads back as itself.
pub fn toml_key(name: &str) -> String {
    if !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        name.to_string()
    } else {
        toml::Value::String(name.to_string()).to_string()
    }
}
