//! `armsim drive`: one drive's models drawn from its actuators file (docs/guide/drive.md): the link
//! torque against the twist (segments, hysteresis, lost motion), the kinematic error, the friction
//! against speed per law and LuGre's frictional lag, as `JOINT.png` and `JOINT.csv` in a folder.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use armsim_actuator::{FrictionModel, PlantFriction};
use armsim_model::robot::resolve_robot;

use crate::robot_args::{default_urdf, parse_package_path};

/// `armsim drive`'s arguments.
#[derive(Debug, clap::Args)]
pub struct DriveArgs {
    /// A robot folder or a URDF [default: robots/ur5]
    pub robot: Option<PathBuf>,
    /// The actuators file [default: the robot folder's actuators.toml]
    #[arg(long)]
    pub actuators: Option<PathBuf>,
    /// The drive's joint
    #[arg(long)]
    pub joint: String,
    /// The folder to write (JOINT.png, JOINT.csv)
    #[arg(long)]
    pub out: PathBuf,
    /// The highest rotor speed of the friction panel [rad/s], from 0.01 to 1000
    #[arg(long, default_value_t = 5.0)]
    pub max_speed: f64,
    /// Replace an existing folder
    #[arg(long)]
    pub force: bool,
    /// `NAME=DIR` for package:// lookups (repeatable)
    #[arg(long = "package-path", value_parser = parse_package_path)]
    pub package_paths: Vec<(String, PathBuf)>,
}

/// Runs `armsim drive`.
pub fn drive_cmd(args: DriveArgs) -> Result<()> {
    if !(args.max_speed.is_finite() && (0.01..=1000.0).contains(&args.max_speed)) {
        bail!(
            "--max-speed {}: expected a rotor speed from 0.01 to 1000 rad/s",
            args.max_speed
        );
    }
    let joint = armsim_output::names::file_component(&args.joint, "--joint")?;
    let robot = args.robot.clone().unwrap_or_else(|| {
        default_urdf()
            .parent()
            .map(PathBuf::from)
            .unwrap_or_default()
    });
    let source = resolve_robot(
        &robot,
        args.actuators.as_deref(),
        &args.package_paths,
        &[],
        true,
    )?;
    let (model, actuators) = source.load(&Default::default(), &[])?;
    let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    let Some(index) = names.iter().position(|n| *n == joint) else {
        bail!(
            "--joint {joint}: no such moving joint in {} (its joints: {})",
            source.urdf.display(),
            names.join(", ")
        );
    };
    let Some(a) = actuators.joints[index].harmonic() else {
        bail!("--joint {joint}: an ideal joint has no drive to draw");
    };
    let at = |e: armsim_actuator::ParamError| {
        anyhow::anyhow!(
            "{}: joint `{joint}`: {}",
            actuators.path.display(),
            e.within(&format!("joints.{joint}."))
        )
    };
    let gomes_rosa = FrictionModel::new(a.scaled_friction()).map_err(at)?;
    let plant = PlantFriction::new(
        a.friction_law,
        gomes_rosa,
        a.stribeck.scaled(a.friction_scale),
        a.lugre,
        a.load_friction,
        a.rotor_inertia,
        "",
    )
    .map_err(at)?;
    let compliance = a.compliance.compliance(a.gear_ratio, a.stiffness, 0.0);
    // The twist range: past T2 where the segments are given, else the twist of the most the motor
    // can put through the gear; wide enough to show the loop and the dead zone whole.
    let reach = match compliance.segments {
        Some(s) => 1.2 * s.limit_twists()[1],
        None => a.torque_limit * a.gear_ratio / a.stiffness,
    };
    let amplitude = reach
        .max(5.0 * a.compliance.lost_motion)
        .max(20.0 * a.compliance.hysteresis);
    let curves = armsim_identify::curves::sample(
        &compliance,
        a.stiffness,
        amplitude,
        &plant,
        args.max_speed,
    );
    let dir = armsim_output::StagedDir::create(&args.out, args.force)?;
    let png = dir.file(&format!("{joint}.png"))?;
    armsim_identify::curves::draw(&curves, joint, &png)?;
    let mut rows = Vec::new();
    let series: [(&str, &Vec<(f64, f64)>); 5] = [
        ("twist_torque", &curves.twist_torque),
        ("kinematic_error", &curves.kinematic_error),
        ("friction_gomes_rosa", &curves.friction[0].1),
        ("friction_stribeck", &curves.friction[1].1),
        ("lugre_lag", &curves.lugre_lag),
    ];
    for (name, points) in series {
        for (x, y) in points {
            rows.push(vec![name.to_string(), format!("{x:e}"), format!("{y:e}")]);
        }
    }
    let header = ["curve".to_string(), "x".to_string(), "y".to_string()];
    dir.write(
        &format!("{joint}.csv"),
        &armsim_output::csv_bytes(&header, rows),
    )?;
    let target = dir.commit().context("writing the drive's curves")?;
    println!(
        "armsim drive: {joint} of {} -> {}",
        actuators.path.display(),
        target.display()
    );
    Ok(())
}
