//! `armsim robot init` and `armsim robot check`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use armsim_robot::init::{check_robot, plan_robot, write_robot_folder, InitOptions};

/// Parses `NAME=VALUE` with a number.
pub fn parse_named_value(s: &str) -> Result<(String, f64), String> {
    match s.split_once('=') {
        Some((name, v)) if !name.is_empty() => v
            .trim()
            .parse::<f64>()
            .map(|x| (name.to_string(), x))
            .map_err(|_| format!("`{s}`: expected NAME=NUMBER")),
        _ => Err(format!("`{s}`: expected NAME=NUMBER")),
    }
}

/// Options of `armsim robot init`.
pub struct InitJob<'a> {
    pub urdf: &'a Path,
    pub package_path: &'a [(String, PathBuf)],
    pub out: Option<PathBuf>,
    pub gear_ratio: f64,
    pub effort: &'a [(String, f64)],
    pub velocity: &'a [(String, f64)],
    pub force: bool,
}

pub fn init(a: InitJob<'_>) -> Result<()> {
    if !a.urdf.exists() {
        bail!(
            "{}: no such file or folder: expected a URDF (or a robot folder to size again)",
            a.urdf.display()
        );
    }
    if let Err(e) = armsim_actuator::check_physical("", "gear_ratio", a.gear_ratio) {
        bail!("--gear-ratio {:e}: expected {}", a.gear_ratio, e.expected);
    }
    let options = InitOptions {
        package_paths: a.package_path.to_vec(),
        gear_ratio: a.gear_ratio,
        effort: a.effort.iter().cloned().collect::<BTreeMap<_, _>>(),
        velocity: a.velocity.iter().cloned().collect::<BTreeMap<_, _>>(),
        ..InitOptions::default()
    };
    let mut plan = plan_robot(a.urdf, &options)?;
    // Without --out the folder is named after the robot, made a plain folder name of the current
    // folder (the path policy: `../x` or `/abs` never leave it).
    let out = match a.out {
        Some(o) => o,
        None => PathBuf::from(
            armsim_output::names::folder_name(&plan.model.name, "the robot's name")
                .map_err(|e| anyhow::anyhow!("{e}: give the folder with --out"))?,
        ),
    };
    let written = write_robot_folder(&mut plan, &out, a.package_path, a.force)?;
    println!(
        "armsim robot init: {} ({} drives{}) -> {}",
        plan.model.name,
        plan.drives.len(),
        if plan.locked.is_empty() {
            String::new()
        } else {
            format!(", {} locked", plan.locked.len())
        },
        written.display()
    );
    for d in &plan.drives {
        println!(
            "  {:<24} load {:>8.3} N·m  size {:>4}  torque limit {:.4} N·m  friction x{:.3}  K {:.3e}  kp {:.3}",
            d.name,
            d.load.worst_gravity_load,
            if d.size.extrapolated {
                ">40".to_string()
            } else {
                d.size.size.to_string()
            },
            d.torque_limit,
            d.friction_scale,
            d.stiffness,
            d.kp
        );
    }
    for w in &plan.warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "  next: armsim run {}",
        written.join("experiment.toml").display()
    );
    Ok(())
}

pub fn check(
    robot: &Path,
    actuators: Option<&Path>,
    package_path: &[(String, PathBuf)],
    json: bool,
) -> Result<()> {
    let dt = armsim_robot::init::folder_physics_dt(robot);
    let checks = check_robot(robot, actuators, package_path, dt)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&checks)?);
    } else {
        println!(
            "armsim robot check: {} (physics step {} ms, its experiment.toml's)\n  {:<24} {:>10} {:>10} {:>9}  {:>9} {:>9}  {:>8}  {:>9} {:>9}",
            robot.display(),
            dt * 1e3,
            "joint",
            "load",
            "needs",
            "limit",
            "mode",
            "resolved",
            "friction",
            "speed",
            "fit ends"
        );
        for c in &checks {
            if c.ideal {
                println!(
                    "  {:<24} {:>10.4}  ideal: a position servo without a drive model (load link side, N·m); nothing to check",
                    c.name, c.gravity_load
                );
                continue;
            }
            println!(
                "  {:<24} {:>10.4} {:>10.4} {:>9.4}{} {:>9.0} {:>9.0}{} {:>7.0}%  {:>9.1} {:>9.2}{}",
                c.name,
                c.gravity_load,
                c.required_torque,
                c.torque_limit,
                if c.holds_load { " " } else { "!" },
                c.torsion_frequency,
                c.resolved_frequency,
                if c.torsion_frequency <= c.resolved_frequency {
                    " "
                } else {
                    "!"
                },
                100.0 * c.friction_share,
                c.rotor_speed_limit,
                c.fit_junction_speed,
                if c.rotor_speed_limit > c.fit_junction_speed {
                    "  (networks train past the fit, compressive input)"
                } else {
                    ""
                }
            );
        }
        println!("  load, needs, limit: rotor-side N·m (worst gravity load, the sizing rule, the torque limit); mode: √(K/M_jj,min) [rad/s]; friction: the envelope's share of the limit; speed: rotor speed limit and the friction fit's junction [rad/s]");
    }
    let bad: Vec<&str> = checks
        .iter()
        .filter(|c| !c.holds_load)
        .map(|c| c.name.as_str())
        .collect();
    if !bad.is_empty() {
        bail!(
            "{}: cannot hold the worst gravity load plus the friction (torque limit below the sizing rule): {}",
            robot.display(),
            bad.join(", ")
        );
    }
    let unresolved: Vec<&str> = checks
        .iter()
        .filter(|c| c.torsion_frequency > c.resolved_frequency)
        .map(|c| c.name.as_str())
        .collect();
    if !unresolved.is_empty() {
        eprintln!(
            "warning: torsion modes faster than a 1 ms step resolves (lower `stiffness`): {}",
            unresolved.join(", ")
        );
    }
    Ok(())
}

/// `armsim robot`'s arguments.
#[derive(Debug, clap::Args)]
pub struct RobotArgs {
    #[command(subcommand)]
    pub what: RobotCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum RobotCommand {
    /// Write a robot folder for a URDF (never copied): actuators.toml sized from the URDF,
    /// experiment.toml, README.md; prismatic joints locked (and what mimics them), a mimic of a
    /// drive coupled to it.
    Init {
        /// The URDF.
        urdf: PathBuf,
        /// Where `package://NAME` is (repeatable): NAME=DIR.
        #[arg(long = "package-path", value_parser = crate::robot_args::parse_package_path)]
        package_path: Vec<(String, PathBuf)>,
        /// The robot folder to write [default: ./<robot name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Gear ratio of every drive.
        #[arg(long, default_value_t = 100.0)]
        gear_ratio: f64,
        /// A joint's effort limit where the URDF has none (repeatable): NAME=N·m, link side.
        #[arg(long, value_parser = crate::robot_cmd::parse_named_value)]
        effort: Vec<(String, f64)>,
        /// A joint's velocity limit where the URDF has none (repeatable): NAME=RAD_PER_S.
        #[arg(long, value_parser = crate::robot_cmd::parse_named_value)]
        velocity: Vec<(String, f64)>,
        /// Replace an existing folder.
        #[arg(long)]
        force: bool,
    },
    /// Check a robot folder's drives: gravity load against the torque limit, torsion modes against
    /// the step, friction size, the networks' expected range. Exits non-zero on a drive that cannot
    /// hold its load.
    Check {
        /// A robot folder, or a URDF with --actuators.
        robot: PathBuf,
        /// The actuators file [default: the folder's actuators.toml].
        #[arg(long)]
        actuators: Option<PathBuf>,
        /// Where `package://NAME` is (repeatable): NAME=DIR.
        #[arg(long = "package-path", value_parser = crate::robot_args::parse_package_path)]
        package_path: Vec<(String, PathBuf)>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// `armsim robot init|check`.
pub fn robot_cmd(what: RobotCommand) -> Result<()> {
    match what {
        RobotCommand::Init {
            urdf,
            package_path,
            out,
            gear_ratio,
            effort,
            velocity,
            force,
        } => init(InitJob {
            urdf: &urdf,
            package_path: &package_path,
            out,
            gear_ratio,
            effort: &effort,
            velocity: &velocity,
            force,
        }),
        RobotCommand::Check {
            robot,
            actuators,
            package_path,
            json,
        } => check(&robot, actuators.as_deref(), &package_path, json),
    }
}
