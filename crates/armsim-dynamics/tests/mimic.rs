//! `<mimic>` followers in the Featherstone engine: the coupled multibody's every quantity against
//! the same tree with the follower as its own joint, projected by the coupling `q_body = G z + c`
//! (`M_z = Gᵀ M G`, `τ_z = Gᵀ τ(Gz + c, G ż, G z̈)`, `J_z = J G`); and the parallelogram's
//! closed form (the forearm keeps its orientation). Both sides are the same recursions on the same
//! bodies, so they agree to round-off: 1e-12 relative.

#![allow(clippy::needless_range_loop)]

use std::collections::BTreeMap;

use armsim_dynamics::*;
use armsim_model::{parse_urdf, LoadOptions, RobotModel};
use nalgebra::{DMatrix, Vector3};

fn fixture_text() -> String {
    let path = format!(
        "{}/../../tests/fixtures/mimic_arm/robot.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(path).unwrap()
}

fn load(text: &str) -> RobotModel {
    let options = LoadOptions {
        locked: BTreeMap::from([("finger_left".to_string(), 0.01)]),
        ..Default::default()
    };
    parse_urdf(text, "mimic_arm.urdf".as_ref(), &options).unwrap()
}

/// The fixture with `level` coupled to `lift` by `multiplier` and `offset`, and the same tree with
/// `level` free: (coupled, free).
fn pair(multiplier: f64, offset: f64) -> (RobotModel, RobotModel) {
    let text = fixture_text();
    let tag = r#"<mimic joint="lift" multiplier="-1" offset="0"/>"#;
    assert!(text.contains(tag));
    let coupled = text.replace(
        tag,
        &format!(r#"<mimic joint="lift" multiplier="{multiplier}" offset="{offset}"/>"#),
    );
    (load(&coupled), load(&text.replace(tag, "")))
}

/// Deterministic numbers in [-1, 1).
fn numbers(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect()
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * scale.max(1.0)
}

#[test]
fn the_fixture_couples_level_to_lift_and_locks_both_fingers() {
    let model = load(&fixture_text());
    let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["yaw", "lift"]);
    assert_eq!(model.bodies.len(), 3);
    assert_eq!(model.mimic_joints.len(), 1);
    let m = &model.mimic_joints[0];
    assert_eq!(
        (m.joint.name.as_str(), m.leader.as_str()),
        ("level", "lift")
    );
    assert_eq!((m.multiplier, m.offset), (-1.0, 0.0));
    assert_eq!(model.bodies[m.body].joint.dof, 1);
    // finger_right follows the locked finger_left: locked with it, at 1 × 0.01 + 0.
    assert!(model
        .locked_joints
        .iter()
        .any(|(n, v)| n == "finger_right" && *v == 0.01));
    assert!(model.warnings.iter().any(
        |w| w.to_string().contains("finger_right") && w.to_string().contains("locked with it")
    ));
}

#[test]
fn coupled_dynamics_are_the_free_trees_projected_by_the_coupling() {
    for (multiplier, offset) in [(-1.0, 0.0), (0.5, 0.2), (-1.7, -0.3)] {
        let (coupled, free) = pair(multiplier, offset);
        let (mc, mf) = (
            Multibody::new(&coupled, Vector3::from(DEFAULT_GRAVITY)),
            Multibody::new(&free, Vector3::from(DEFAULT_GRAVITY)),
        );
        assert_eq!((mc.n, mc.nb, mf.n, mf.nb), (2, 3, 3, 3));
        let (mut wc, mut wf) = (mc.workspace(), mf.workspace());
        // G maps (yaw, lift) to (yaw, lift, level).
        let mut g = DMatrix::zeros(3, 2);
        g[(0, 0)] = 1.0;
        g[(1, 1)] = 1.0;
        g[(2, 1)] = multiplier;
        for seed in 0..8 {
            let v = numbers(seed, 6);
            let (z, zd, zdd) = (
                [v[0], v[1]],
                [v[2] * 2.0, v[3] * 2.0],
                [v[4] * 5.0, v[5] * 5.0],
            );
            let expand = |x: &[f64; 2], off: f64| [x[0], x[1], multiplier * x[1] + off];
            let (q, qd, qdd) = (expand(&z, offset), expand(&zd, 0.0), expand(&zdd, 0.0));

            let (mut m_z, mut m_q) = (DMatrix::zeros(2, 2), DMatrix::zeros(3, 3));
            crba(&mc, &mut wc, &z, &mut m_z);
            crba(&mf, &mut wf, &q, &mut m_q);
            let projected = g.transpose() * &m_q * &g;
            for i in 0..2 {
                for j in 0..2 {
                    assert!(
                        close(m_z[(i, j)], projected[(i, j)], m_q.amax()),
                        "M {i}{j}"
                    );
                }
            }

            let (mut tau_z, mut tau_q) = ([0.0; 2], [0.0; 3]);
            rnea(&mc, &mut wc, &z, &zd, &zdd, &mut tau_z);
            rnea(&mf, &mut wf, &q, &qd, &qdd, &mut tau_q);
            let scale = tau_q.iter().fold(0.0f64, |a, t| a.max(t.abs()));
            assert!(close(tau_z[0], tau_q[0], scale));
            assert!(close(tau_z[1], tau_q[1] + multiplier * tau_q[2], scale));

            let (mut jz, mut jq) = (DMatrix::zeros(6, 2), DMatrix::zeros(6, 3));
            let link = coupled.link_index("hand").unwrap();
            forward_kinematics(&mc, &mut wc, &z);
            forward_kinematics(&mf, &mut wf, &q);
            let (pz, pq) = (link_pose(&mc, &wc, link), link_pose(&mf, &wf, link));
            assert!((pz.pos - pq.pos).norm() < 1e-12 && (pz.rot - pq.rot).norm() < 1e-12);
            link_jacobian(&mc, &wc, link, &mut jz);
            link_jacobian(&mf, &wf, link, &mut jq);
            assert!((jz - &jq * &g).amax() < 1e-12);

            let (ez, eq) = (
                kinetic_energy(&mc, &mut wc, &z, &zd),
                kinetic_energy(&mf, &mut wf, &q, &qd),
            );
            assert!(close(ez, eq, eq.abs()));

            // Forward dynamics inverts inverse dynamics.
            let mut acc = [0.0; 2];
            aba(&mc, &mut wc, &z, &zd, &tau_z, &mut acc);
            assert!((acc[0] - zdd[0]).abs() < 1e-9 && (acc[1] - zdd[1]).abs() < 1e-9);
        }
    }
}

/// With multiplier −1 the forearm turns by lift − lift = 0 about the same (parallel) axis: its
/// world orientation does not depend on lift, only on yaw.
#[test]
fn the_parallelogram_keeps_the_forearm_level() {
    let model = load(&fixture_text());
    let mb = Multibody::new(&model, Vector3::from(DEFAULT_GRAVITY));
    let mut ws = mb.workspace();
    let fore = model.link_index("fore").unwrap();
    for yaw in [-0.8, 0.0, 1.1] {
        forward_kinematics(&mb, &mut ws, &[yaw, 0.0]);
        let level = link_pose(&mb, &ws, fore).rot;
        for lift in [-1.1, -0.4, 0.6, 1.2] {
            forward_kinematics(&mb, &mut ws, &[yaw, lift]);
            assert!((link_pose(&mb, &ws, fore).rot - level).norm() < 1e-12);
        }
    }
}

/// A chain of mimics composes: j3 = −0.5 j2 + 0.3 with j2 = 2 j1 + 0.1 gives j3 = −j1 + 0.25.
#[test]
fn a_chain_of_mimics_composes_to_the_first_leader() {
    let link = |name: &str| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="0 0 -0.2"/><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>"#
        )
    };
    let joint = |name: &str, parent: &str, child: &str, mimic: &str| {
        format!(
            r#"<joint name="{name}" type="continuous"><parent link="{parent}"/><child link="{child}"/><origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/>{mimic}</joint>"#
        )
    };
    let text = format!(
        r#"<robot name="chain"><link name="base"/>{}{}{}{}{}{}</robot>"#,
        link("a"),
        link("b"),
        link("c"),
        joint("j1", "base", "a", ""),
        joint(
            "j3",
            "b",
            "c",
            r#"<mimic joint="j2" multiplier="-0.5" offset="0.3"/>"#
        ),
        joint(
            "j2",
            "a",
            "b",
            r#"<mimic joint="j1" multiplier="2" offset="0.1"/>"#
        ),
    );
    let model = parse_urdf(&text, "chain.urdf".as_ref(), &LoadOptions::default()).unwrap();
    assert_eq!(model.dof(), 1);
    let j3 = model.bodies.iter().find(|b| b.joint.name == "j3").unwrap();
    assert_eq!(j3.joint.dof, 0);
    assert!((j3.joint.multiplier + 1.0).abs() < 1e-15 && (j3.joint.offset - 0.25).abs() < 1e-15);
    assert_eq!(model.body_positions(&[0.7])[2], -0.7 + 0.25);
}
