//! `armsim inspect URDF [--json]`: the tree, the joints, the masses and the warnings.

use std::fmt::Write as _;
use std::path::PathBuf;

use armsim_model::RobotModel;
use serde_json::{json, Value};

/// The model as JSON.
pub fn inspect_json(model: &RobotModel) -> Value {
    let finite = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    json!({
        "name": model.name,
        "source": model.source.display().to_string(),
        "root_link": model.root_link,
        "dof": model.dof(),
        "total_mass_kg": model.total_mass(),
        "default_end_effector": model.default_end_effector(),
        "joints": model.joints.iter().map(|j| json!({
            "name": j.name, "type": j.kind.name(), "parent": j.parent_link, "child": j.child_link,
            "axis": [j.axis.x, j.axis.y, j.axis.z], "lower": finite(j.lower), "upper": finite(j.upper),
            "effort": j.effort, "velocity": j.velocity, "damping": j.damping, "friction": j.friction,
            "mimic": j.mimic,
        })).collect::<Vec<_>>(),
        "mimic_joints": model.mimic_joints.iter().map(|m| json!({
            "name": m.joint.name, "type": m.joint.kind.name(), "leader": m.leader,
            "multiplier": m.multiplier, "offset": m.offset,
        })).collect::<Vec<_>>(),
        "fixed_joints": model.fixed_joints,
        "links": model.links.iter().map(|l| json!({
            "name": l.name, "mass_kg": l.mass.mass,
            "body": l.body.map(|b| model.bodies[b].name.clone()),
            "visuals": l.visuals.len(), "collisions": l.collisions.len(),
        })).collect::<Vec<_>>(),
        "mimic_note": "mimic_joints follow their leader (q = multiplier * q_leader + offset) and are no degree of freedom; a joint's `mimic` names a leader that could not be coupled (simulated as independent)",
        "warnings": model.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
    })
}

/// The model as text.
pub fn inspect_text(model: &RobotModel) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "robot `{}` ({})", model.name, model.source.display());
    let _ = writeln!(
        s,
        "  {} DOF, {} links, total mass {:.3} kg, end effector `{}`",
        model.dof(),
        model.links.len(),
        model.total_mass(),
        model.default_end_effector()
    );
    let _ = writeln!(s, "tree:");
    fn walk(model: &RobotModel, link: usize, depth: usize, s: &mut String) {
        let l = &model.links[link];
        let _ = writeln!(
            s,
            "  {}{} ({:.3} kg)",
            "  ".repeat(depth),
            l.name,
            l.mass.mass
        );
        for (i, c) in model.links.iter().enumerate() {
            if c.parent_link == Some(link) {
                walk(model, i, depth + 1, s);
            }
        }
    }
    if let Some(root) = model.link_index(&model.root_link) {
        walk(model, root, 0, &mut s);
    }
    let _ = writeln!(s, "joints:");
    let _ = writeln!(
        s,
        "  {:<24} {:<10} {:<22} {:>9} {:>9} {:>8} {:>8}",
        "name", "type", "axis", "lower", "upper", "effort", "vel"
    );
    for j in &model.joints {
        let _ = writeln!(
            s,
            "  {:<24} {:<10} {:<22} {:>9.4} {:>9.4} {:>8.2} {:>8.2}{}",
            j.name,
            j.kind.name(),
            format!("({:.3}, {:.3}, {:.3})", j.axis.x, j.axis.y, j.axis.z),
            j.lower,
            j.upper,
            j.effort,
            j.velocity,
            j.mimic
                .as_ref()
                .map(|m| format!("  mimics `{m}` (simulated as independent)"))
                .unwrap_or_default()
        );
    }
    for m in &model.mimic_joints {
        let _ = writeln!(
            s,
            "  {:<24} {:<10} follows `{}`: q = {} q_{} + {} (no degree of freedom of its own)",
            m.joint.name,
            m.joint.kind.name(),
            m.leader,
            m.multiplier,
            m.leader,
            m.offset
        );
    }
    if !model.fixed_joints.is_empty() {
        let _ = writeln!(
            s,
            "fixed joints (merged): {}",
            model.fixed_joints.join(", ")
        );
    }
    let _ = writeln!(s, "warnings: {}", model.warnings.len());
    for w in &model.warnings {
        let _ = writeln!(s, "  {w}");
    }
    s
}

/// `armsim inspect URDF [--json] [--package-path NAME=DIR]...`.
pub fn inspect_cmd(
    urdf: &std::path::Path,
    json: bool,
    package_path: &[(String, std::path::PathBuf)],
) -> anyhow::Result<()> {
    let model = crate::robot_args::load(urdf, package_path, false)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&inspect_json(&model))?);
    } else {
        print!("{}", inspect_text(&model));
    }
    Ok(())
}

/// `armsim inspect`'s arguments.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// The URDF.
    pub urdf: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Where `package://NAME` is (repeatable): NAME=DIR.
    #[arg(long = "package-path", value_parser = crate::robot_args::parse_package_path)]
    pub package_path: Vec<(String, PathBuf)>,
}
