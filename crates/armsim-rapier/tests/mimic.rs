//! A `<mimic>` follower on rapier (a stiff coupling spring with its reaction on the leader, one step
//! late) against the exact constraint of armsim-dynamics (`M_z z̈ = τ_z − h_z`, the follower no
//! degree of freedom): the parallelogram fixture swinging freely under gravity.

use std::collections::BTreeMap;

use armsim_dynamics::{aba, Multibody};
use armsim_model::{parse_urdf, LoadOptions, RobotModel};
use armsim_rapier::{RapierArm, RapierArmOptions};
use nalgebra::Vector3;

/// The fixture, fingers locked, `level` mimicking `lift` with `multiplier` (the fixture's −1), or
/// free where `None`.
fn mimic_arm(multiplier: Option<f64>) -> RobotModel {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/fixtures/mimic_arm/robot.urdf"
    );
    let text = std::fs::read_to_string(p).unwrap();
    let tag = r#"<mimic joint="lift" multiplier="-1" offset="0"/>"#;
    assert!(text.contains(tag));
    let text = match multiplier {
        Some(m) => text.replace(tag, &format!(r#"<mimic joint="lift" multiplier="{m}"/>"#)),
        None => text.replace(tag, ""),
    };
    let options = LoadOptions {
        locked: BTreeMap::from([("finger_left".to_string(), 0.01)]),
        ..Default::default()
    };
    parse_urdf(&text, p.as_ref(), &options).unwrap()
}

/// (worst |z_rapier − z_exact| over the first `compared` coordinates [rad], worst coupling error
/// [rad]) for a free swing of `model` under gravity from `z0` at rest, `steps` steps of `dt`; the
/// exact side (armsim-dynamics, the followers' constraint exact) integrates semi-implicit Euler like
/// rapier.
fn free_swing(
    model: &RobotModel,
    z0: &[f64],
    dt: f64,
    steps: usize,
    compared: usize,
) -> (f64, f64) {
    let n = model.dof();
    let g = [0.0, 0.0, -9.81];
    let mb = Multibody::new(model, Vector3::from(g));
    let mut ws = mb.workspace();
    let mut arm = RapierArm::new(
        model,
        &RapierArmOptions {
            gravity: g,
            initial_pose: z0.to_vec(),
            ..Default::default()
        },
    )
    .unwrap();
    let (mut z, mut zd) = (z0.to_vec(), vec![0.0; n]);
    let (mut worst, mut coupling) = (0.0f64, 0.0f64);
    for _ in 0..steps {
        let mut zdd = vec![0.0; n];
        aba(&mb, &mut ws, &z, &zd, &vec![0.0; n], &mut zdd);
        for j in 0..n {
            zd[j] += dt * zdd[j];
            z[j] += dt * zd[j];
        }
        arm.step(&vec![0.0; n], &vec![0.0; n], &vec![0.0; n], dt);
        for (a, b) in arm.q().iter().zip(&z).take(compared) {
            worst = worst.max((a - b).abs());
        }
        coupling = arm
            .coupling_errors()
            .iter()
            .fold(coupling, |c, e| c.max(e.abs()));
    }
    (worst, coupling)
}

/// The fixture's swing of `duration` from yaw 0.4, lift 0.9 (and level −0.9 where it is free).
fn swing(multiplier: Option<f64>, dt: f64, duration: f64) -> (f64, f64) {
    let model = mimic_arm(multiplier);
    let z0 = [0.4, 0.9, -0.9];
    let steps = (duration / dt).round() as usize;
    free_swing(&model, &z0[..model.dof()], dt, steps, 2)
}

/// Over a 1 s free swing (lift from 0.9 rad, peak speed about 3 rad/s), rapier's coupled arm stays
/// within the engines' own O(dt) difference of the exact constraint: measured 2.68e-3 rad at 1 ms
/// (1.35e-3 at 0.5 ms) against 2.95e-3 for the same tree with `level` free, where there is no
/// coupling at all. So the test asks for at most twice the free tree's difference, and for it to
/// halve with dt. The follower's own error behind `m q_l + o` is O(dt²) (the spring's K ∝ 1/dt²):
/// 2.8e-4 rad at 1 ms, 6.9e-5 at 0.5 ms; asked: below 1e-3 rad and at most 0.35 × when dt halves.
#[test]
fn a_mimic_follower_on_rapier_follows_the_exact_constraint() {
    let (a, ca) = swing(Some(-1.0), 1e-3, 1.0);
    let (b, cb) = swing(Some(-1.0), 5e-4, 1.0);
    let (free, _) = swing(None, 1e-3, 1.0);
    eprintln!("dt 1 ms: |Δz| {a:.3e} rad, coupling {ca:.3e} rad; dt 0.5 ms: {b:.3e}, {cb:.3e}; free tree at 1 ms: {free:.3e}");
    assert!(a < 2.0 * free, "coupled {a} vs free {free}");
    assert!(b < 0.6 * a, "not O(dt): {a} {b}");
    assert!(ca < 1e-3 && cb < 0.35 * ca, "coupling error {ca} {cb}");
    // A one-to-one follower (multiplier 1, offset 0) is a follower too, not the leader's own body.
    let (one, c_one) = swing(Some(1.0), 1e-3, 1.0);
    eprintln!("multiplier 1: |Δz| {one:.3e} rad, coupling {c_one:.3e} rad");
    assert!(
        one < 2.0 * free && c_one < 1e-3,
        "multiplier 1: {one} {c_one}"
    );
}

/// A gripper drive and its five followers, the topology and numbers of pybullet's xArm6 gripper
/// (`xarm6_with_gripper.urdf`, not committed): the outer knuckle drives, the inner knuckles and the
/// other outer knuckle follow it, each outer knuckle carries a finger that follows it with the axis
/// reversed (so the fingers stay parallel). Each follower at the whole explicit budget, the sum of
/// their one-step-late reactions on the light knuckle blew up (the xArm6 at 68 ms; here 1e137 rad
/// within 0.5 s). Shared among them, a free fall of the gripper from 0.4 rad stays within twice the
/// free tree's own engine difference (measured 0.25 rad against 0.42). The price: the knuckle's
/// inertia bounds the springs (K = 2.1 N·m/rad), so the followers lag (measured 2.6e-2 rad in this
/// fall); `coupling_springs` flags every one of them (lag under its own weight above 1e-3 rad,
/// what `armsim run` warns of on rapier), and the parallelogram fixture's `level` not.
#[test]
fn followers_of_one_leader_share_its_budget() {
    let link = |name: &str, mass: f64, i: [f64; 3], com: &str| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="{com}"/><mass value="{mass}"/><inertia ixx="{}" ixy="0" ixz="0" iyy="{}" iyz="0" izz="{}"/></inertial></link>"#,
            i[0], i[1], i[2]
        )
    };
    let joint = |name: &str, parent: &str, child: &str, xyz: &str, axis: &str, mimic: bool| {
        let m = if mimic {
            r#"<mimic joint="drive_joint" multiplier="1" offset="0"/>"#
        } else {
            ""
        };
        format!(
            r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><origin xyz="{xyz}"/><axis xyz="{axis}"/><limit lower="0" upper="0.85" effort="50" velocity="2"/>{m}</joint>"#
        )
    };
    let text = |coupled: bool| {
        let knuckle = [1.9111e-5, 6.6256e-6, 1.3185e-5];
        let finger = [1.7493e-5, 1.7225e-5, 5.1466e-6];
        let inner = [6.0949e-6, 6.0197e-6, 5.0784e-6];
        format!(
            r#"<robot name="gripper"><link name="world"/>{}{}{}{}{}{}{}<joint name="tilt" type="fixed"><parent link="world"/><child link="base"/><origin rpy="0 0 0"/></joint>{}{}{}{}{}{}</robot>"#,
            link("base", 0.54156, [4.7e-4, 3.3e-4, 2.6e-4], "0 0 0.03"),
            link("lok", 0.033618, knuckle, "0 0.02 0.01"),
            link("lf", 0.048304, finger, "0 -0.01 0.02"),
            link("lik", 0.023013, inner, "0 0.015 0.015"),
            link("rok", 0.033618, knuckle, "0 -0.02 0.01"),
            link("rf", 0.048304, finger, "0 0.01 0.02"),
            link("rik", 0.023013, inner, "0 -0.015 0.015"),
            joint(
                "drive_joint",
                "base",
                "lok",
                "0 0.035 0.059098",
                "1 0 0",
                false
            ),
            joint(
                "left_finger_joint",
                "lok",
                "lf",
                "0 0.035465 0.042039",
                "-1 0 0",
                coupled
            ),
            joint(
                "left_inner_knuckle_joint",
                "base",
                "lik",
                "0 0.02 0.074098",
                "1 0 0",
                coupled
            ),
            joint(
                "right_outer_knuckle_joint",
                "base",
                "rok",
                "0 -0.035 0.059098",
                "-1 0 0",
                coupled
            ),
            joint(
                "right_finger_joint",
                "rok",
                "rf",
                "0 -0.035465 0.042039",
                "1 0 0",
                coupled
            ),
            joint(
                "right_inner_knuckle_joint",
                "base",
                "rik",
                "0 -0.02 0.074098",
                "-1 0 0",
                coupled
            ),
        )
    };
    let diff = |coupled: bool| {
        let model = parse_urdf(&text(coupled), "g.urdf".as_ref(), &LoadOptions::default()).unwrap();
        free_swing(&model, &vec![0.4; model.dof()], 1e-3, 500, 1)
    };
    let (coupled, coupling) = diff(true);
    let (free, _) = diff(false);
    eprintln!(
        "gripper: |Δz| {coupled:.3e} rad (free tree {free:.3e}), coupling {coupling:.3e} rad"
    );
    assert!(coupled < 2.0 * free, "coupled {coupled} vs free {free}");
    assert!(coupling < 0.1, "coupling error {coupling}");
    let model = parse_urdf(&text(true), "g.urdf".as_ref(), &LoadOptions::default()).unwrap();
    let springs = armsim_rapier::coupling_springs(&model);
    assert_eq!(springs.len(), 5);
    for c in &springs {
        assert!(c.gravity_lag(1e-3) > 1e-3, "{c:?}");
    }
    let fixture = armsim_rapier::coupling_springs(&mimic_arm(Some(-1.0)));
    assert_eq!(fixture.len(), 1);
    assert!(fixture[0].gravity_lag(1e-3) < 1e-3, "{:?}", fixture[0]);
}
