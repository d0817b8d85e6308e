//! `armsim dynamics URDF --states STATES.json`: FK, Jacobian, RNEA, gravity, CRBA, ABA and energies
//! for a list of states, as JSON.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use armsim_dynamics::*;
use armsim_model::RobotModel;
use nalgebra::{DMatrix, Vector3};
use serde::Deserialize;
use serde_json::{json, Value};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StatesFile {
    joint_names: Option<Vec<String>>,
    states: Vec<StateIn>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StateIn {
    q: Vec<f64>,
    #[serde(default)]
    qd: Option<Vec<f64>>,
    #[serde(default)]
    qdd: Option<Vec<f64>>,
    #[serde(default)]
    tau: Option<Vec<f64>>,
}

fn pose_json(t: &armsim_dynamics::spatial::Transform) -> Value {
    let r = &t.rot;
    json!({"p": [t.pos.x, t.pos.y, t.pos.z], "R": [[r[(0,0)], r[(0,1)], r[(0,2)]], [r[(1,0)], r[(1,1)], r[(1,2)]], [r[(2,0)], r[(2,1)], r[(2,2)]]]})
}

/// Evaluates every state of `states_path` on `model`.
///
/// Long by design: it reads the states file, checks each state against the model, and writes every
/// algorithm's output for it in one JSON object; the checks name the state and the field.
pub fn dynamics_json(
    model: &RobotModel,
    states_path: &Path,
    ee: Option<&str>,
    gravity_vec: [f64; 3],
) -> Result<Value> {
    let text = crate::read_text(states_path)?;
    let input: StatesFile = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: {e}", states_path.display()))?;
    let n = model.dof();
    // order[k] = model joint index of the k-th name.
    let names: Vec<String> = input
        .joint_names
        .clone()
        .unwrap_or_else(|| model.joints.iter().map(|j| j.name.clone()).collect());
    if names.len() != n {
        bail!(
            "{}: `joint_names` has {} names: expected the robot's {n} moving joints",
            states_path.display(),
            names.len()
        );
    }
    let mut order = Vec::with_capacity(n);
    for name in &names {
        match model.joint_index(name) {
            Some(i) if !order.contains(&i) => order.push(i),
            Some(_) => bail!(
                "{}: `joint_names`: `{name}` appears twice",
                states_path.display()
            ),
            None => bail!(
                "{}: `joint_names`: no moving joint `{name}` in {}",
                states_path.display(),
                model.source.display()
            ),
        }
    }
    let ee_name = ee.unwrap_or(model.default_end_effector()).to_string();
    let Some(ee_link) = model.link_index(&ee_name) else {
        bail!(
            "--ee `{ee_name}`: no such link in {}",
            model.source.display()
        );
    };
    let mb = Multibody::new(model, Vector3::from(gravity_vec));
    let mut ws = mb.workspace();
    let to_model = |v: &[f64]| {
        let mut out = vec![0.0; n];
        for (k, &i) in order.iter().enumerate() {
            out[i] = v[k];
        }
        out
    };
    let from_model = |v: &[f64]| order.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let mut states = Vec::with_capacity(input.states.len());
    for (si, s) in input.states.iter().enumerate() {
        let get = |v: &Option<Vec<f64>>, field: &str| -> Result<Vec<f64>> {
            let v = v.clone().unwrap_or_else(|| vec![0.0; n]);
            if v.len() != n {
                bail!(
                    "{}: states[{si}].{field} has {} values: expected {n}",
                    states_path.display(),
                    v.len()
                );
            }
            if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                bail!(
                    "{}: states[{si}].{field} holds {bad}: expected finite numbers",
                    states_path.display()
                );
            }
            Ok(v)
        };
        let (q_in, qd_in, qdd_in, tau_in) = (
            get(&Some(s.q.clone()), "q")?,
            get(&s.qd, "qd")?,
            get(&s.qdd, "qdd")?,
            get(&s.tau, "tau")?,
        );
        let (q, qd, qdd, tau) = (
            to_model(&q_in),
            to_model(&qd_in),
            to_model(&qdd_in),
            to_model(&tau_in),
        );
        let mut g = vec![0.0; n];
        gravity(&mb, &mut ws, &q, &mut g);
        let mut r = vec![0.0; n];
        rnea(&mb, &mut ws, &q, &qd, &qdd, &mut r);
        let mut h = vec![0.0; n];
        nonlinear_effects(&mb, &mut ws, &q, &qd, &mut h);
        let mut a = vec![0.0; n];
        aba(&mb, &mut ws, &q, &qd, &tau, &mut a);
        let mut m = DMatrix::zeros(n, n);
        crba(&mb, &mut ws, &q, &mut m);
        let ke = kinetic_energy(&mb, &mut ws, &q, &qd);
        forward_kinematics(&mb, &mut ws, &q);
        let pe = potential_energy(&mb, &ws);
        let mut jac = DMatrix::zeros(6, n);
        link_jacobian(&mb, &ws, ee_link, &mut jac);
        let fk: serde_json::Map<String, Value> = model
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.clone(), pose_json(&link_pose(&mb, &ws, i))))
            .collect();
        let mass_rows: Vec<Vec<f64>> = order
            .iter()
            .map(|&i| order.iter().map(|&j| m[(i, j)]).collect())
            .collect();
        let jac_rows: Vec<Vec<f64>> = (0..6)
            .map(|r| order.iter().map(|&j| jac[(r, j)]).collect())
            .collect();
        states.push(json!({
            "q": q_in, "qd": qd_in, "qdd": qdd_in, "tau": tau_in,
            "gravity": from_model(&g), "rnea": from_model(&r), "nle": from_model(&h), "aba": from_model(&a),
            "mass_matrix": mass_rows, "fk": fk, "ee_pose": pose_json(&link_pose(&mb, &ws, ee_link)),
            "ee_jacobian": jac_rows, "kinetic_energy": ke, "potential_energy": pe,
        }));
    }
    Ok(json!({
        "joint_names": names,
        "link_names": model.links.iter().map(|l| l.name.clone()).collect::<Vec<_>>(),
        "ee_frame": ee_name,
        "gravity_vector": gravity_vec,
        "states": states,
    }))
}

/// `armsim dynamics URDF --states FILE [--ee LINK] [--gravity X,Y,Z] [--out FILE] [--force]`.
pub fn dynamics_cmd(
    urdf: &std::path::Path,
    states: &std::path::Path,
    ee: Option<&str>,
    package_path: &[(String, std::path::PathBuf)],
    gravity: [f64; 3],
    out: Option<std::path::PathBuf>,
    force: bool,
) -> anyhow::Result<()> {
    let model = crate::robot_args::load(urdf, package_path, true)?;
    let value = dynamics_json(&model, states, ee, gravity)?;
    let text = serde_json::to_string_pretty(&value)? + "\n";
    match out {
        Some(path) => armsim_output::write_atomic(&path, text.as_bytes(), force)?,
        None => print!("{text}"),
    }
    Ok(())
}

/// `armsim dynamics`'s arguments.
#[derive(Debug, clap::Args)]
pub struct DynamicsArgs {
    /// The URDF.
    pub urdf: PathBuf,
    /// States: {"joint_names": [...], "states": [{"q", "qd", "qdd", "tau"}]}.
    #[arg(long)]
    pub states: PathBuf,
    /// End-effector link [default: the last link of the longest chain].
    #[arg(long)]
    pub ee: Option<String>,
    /// Where `package://NAME` is (repeatable): NAME=DIR.
    #[arg(long = "package-path", value_parser = crate::robot_args::parse_package_path)]
    pub package_path: Vec<(String, PathBuf)>,
    /// Gravity in the world frame, X,Y,Z [m/s²].
    #[arg(long, value_parser = crate::robot_args::parse_gravity, default_value = crate::robot_args::DEFAULT_GRAVITY_ARG, allow_hyphen_values = true)]
    pub gravity: [f64; 3],
    /// Write the JSON here (atomically) instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing --out file.
    #[arg(long)]
    pub force: bool,
}
