//! rapier is used faithfully: it reproduces the reference dynamics of armsim-dynamics.

use armsim_dynamics::{aba, forward_kinematics, kinetic_energy, potential_energy, Multibody};
use armsim_model::{load_urdf, LoadOptions, RobotModel};
use armsim_rapier::{RapierArm, RapierArmOptions};
use nalgebra::Vector3;

fn ur5() -> RobotModel {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5/robot.urdf");
    load_urdf(p.as_ref(), &LoadOptions::default()).unwrap()
}

/// From rest, one step of rapier gives q̇⁺/dt = M⁻¹(τ − g): at rest its implicit gyroscopic term is
/// zero, and with one step per dt (sub-stepping off) the step is ABA's to rounding (measured 5e-13
/// relative at every dt; with rapier's default 4 sub-steps it was O(dt), 1e-4 at dt = 1e-4).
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
    for dt in [1e-3, 1e-4, 1e-6] {
        let m = mismatch(dt, &mut ws);
        assert!(m < 1e-10, "dt {dt}: {m}");
    }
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

/// A moving arm (the base turning at 1.4 rad/s, every other joint at 0.5 rad/s), no torque: one step of
/// rapier gives (q̇⁺ − q̇)/dt = −M⁻¹(C q̇ + g) + O(dt), the velocity-product terms included; the O(dt)
/// part is rapier's implicit gyroscopic term dt·∂(ω × Iω)/∂ω in the augmented mass (measured 1.3e-2
/// relative at 1 ms, 1.3e-5 at 1 µs: ten times smaller for each tenfold smaller step).
#[test]
fn a_moving_arm_gives_the_reference_acceleration() {
    let model = ur5();
    let g = [0.0, 0.0, -9.81];
    let mb = Multibody::new(&model, Vector3::from(g));
    let mut ws = mb.workspace();
    let q0 = [0.3, -0.9, 1.1, -0.6, 0.8, 0.2];
    let qd0 = [1.4, 0.5, -0.5, 0.5, -0.5, 0.5];
    let mismatch = |dt: f64, ws: &mut armsim_dynamics::Workspace| {
        let mut arm = RapierArm::new(
            &model,
            &RapierArmOptions {
                gravity: g,
                initial_pose: q0.to_vec(),
                ..Default::default()
            },
        )
        .unwrap();
        arm.set_state(&q0, &qd0);
        arm.step(&[0.0; 6], &[0.0; 6], &[0.0; 6], dt);
        let mut expected = [0.0; 6];
        aba(&mb, ws, &q0, &qd0, &[0.0; 6], &mut expected);
        let mut worst = 0.0f64;
        for ((qd, before), want) in arm.qd().iter().zip(&qd0).zip(&expected) {
            let measured = (qd - before) / dt;
            worst = worst.max((measured - want).abs() / (1.0 + want.abs()));
        }
        worst
    };
    let a = mismatch(1e-3, &mut ws);
    let b = mismatch(1e-4, &mut ws);
    let c = mismatch(1e-6, &mut ws);
    assert!(a < 0.05, "{a}");
    assert!(b < a / 5.0 && c < b / 50.0, "not O(dt): {a} {b} {c}");
}
