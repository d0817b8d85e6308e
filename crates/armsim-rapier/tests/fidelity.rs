//! rapier is used faithfully: it reproduces the reference dynamics of armsim-dynamics.

use armsim_dynamics::{aba, forward_kinematics, kinetic_energy, potential_energy, Multibody};
use armsim_model::{load_urdf, LoadOptions, RobotModel};
use armsim_rapier::{RapierArm, RapierArmOptions};
use nalgebra::Vector3;

fn ur5() -> RobotModel {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5/robot.urdf");
    load_urdf(p.as_ref(), &LoadOptions::default()).unwrap()
}

/// From rest, one step of rapier gives q̇⁺/dt = M⁻¹(τ − g) + O(dt) (rapier treats the gyroscopic
/// terms semi-implicitly, which adds an O(dt) term to the augmented mass): the mismatch against ABA
/// must shrink in proportion to dt and vanish as dt → 0.
#[test]
fn a_joint_torque_gives_the_reference_acceleration() {
    let model = ur5();
    let g = [0.0, 0.0, -9.81];
    let mb = Multibody::new(&model, Vector3::from(g));
    let mut ws = mb.workspace();
    let q0 = [0.3, -0.9, 1.1, -0.6, 0.8, 0.2];
    let n = 6;
    let mismatch = |dt: f64, ws: &mut armsim_dynamics::Workspace| {
        let mut worst = 0.0f64;
        for joint in 0..n {
            let mut arm = RapierArm::new(
                &model,
                &RapierArmOptions {
                    gravity: g,
                    initial_pose: q0.to_vec(),
                    ..Default::default()
                },
            )
            .unwrap();
            for (a, b) in arm.q().iter().zip(&q0) {
                assert!((a - b).abs() < 1e-12);
            }
            let mut tau = [0.0; 6];
            tau[joint] = 2.0;
            arm.set_joint_torques(&tau);
            arm.step(&[0.0; 6], &[0.0; 6], &[0.0; 6], dt);
            let mut expected = [0.0; 6];
            aba(&mb, ws, &q0, &[0.0; 6], &tau, &mut expected);
            for (qd, want) in arm.qd().iter().zip(&expected) {
                let measured = qd / dt;
                worst = worst.max((measured - want).abs() / (1.0 + want.abs()));
            }
        }
        worst
    };
    let a = mismatch(1e-4, &mut ws);
    let b = mismatch(1e-5, &mut ws);
    let c = mismatch(1e-6, &mut ws);
    assert!(a < 1e-4, "{a}");
    assert!(b < a / 5.0 && c < b / 5.0, "not O(dt): {a} {b} {c}");
    assert!(c < 1e-7, "{c}");
}

fn energy(model: &RobotModel, q: &[f64], qd: &[f64]) -> f64 {
    let mb = Multibody::new(model, Vector3::new(0.0, 0.0, -9.81));
    let mut ws = mb.workspace();
    forward_kinematics(&mb, &mut ws, q);
    potential_energy(&mb, &ws) + kinetic_energy(&mb, &mut ws, q, qd)
}

/// A passive arm swinging under gravity for 1 s: the energy drift of rapier's integrator is
/// first order in dt, so halving dt must about halve it.
#[test]
fn energy_drift_of_a_passive_arm_shrinks_with_dt() {
    let model = ur5();
    let q0 = [0.0, -0.3, 0.4, -0.5, 0.6, 0.0];
    let drift = |dt: f64| {
        let mut arm = RapierArm::new(
            &model,
            &RapierArmOptions {
                initial_pose: q0.to_vec(),
                ..Default::default()
            },
        )
        .unwrap();
        let e0 = energy(&model, arm.q(), arm.qd());
        let steps = (1.0 / dt).round() as usize;
        let mut worst = 0.0f64;
        for _ in 0..steps {
            arm.step(&[0.0; 6], &[0.0; 6], &[0.0; 6], dt);
            worst = worst.max((energy(&model, arm.q(), arm.qd()) - e0).abs());
        }
        worst
    };
    let a = drift(2e-3);
    let b = drift(1e-3);
    let c = drift(5e-4);
    assert!(b < a && c < b, "drift {a} {b} {c}");
    assert!(a / c > 2.5, "not shrinking with dt: {a} {b} {c}");
}
