//! The Featherstone engine against closed forms, equivalences and invariants.

#![allow(clippy::needless_range_loop)] // body-index loops follow Featherstone's notation

use armsim_dynamics::*;
use armsim_model::{load_urdf, parse_urdf, LoadOptions, RobotModel};
use nalgebra::{DMatrix, DVector, Vector3};

fn robot(name: &str) -> RobotModel {
    let path = format!(
        "{}/../../robots/{name}/robot.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    load_urdf(path.as_ref(), &LoadOptions::default()).unwrap()
}

fn g0() -> Vector3<f64> {
    Vector3::from(DEFAULT_GRAVITY)
}

/// Deterministic pseudo-random numbers in [-1, 1) (SplitMix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn vec(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| scale * self.next()).collect()
    }
}

fn double_pendulum(m1: f64, m2: f64, l1: f64, l2: f64) -> RobotModel {
    let text = format!(
        r#"<robot name="dp"><link name="base"/>
        <link name="a"><inertial><origin xyz="0 0 -{l1}"/><mass value="{m1}"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
        <link name="b"><inertial><origin xyz="0 0 -{l2}"/><mass value="{m2}"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
        <joint name="j1" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/></joint>
        <joint name="j2" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0 0 -{l1}"/><axis xyz="0 1 0"/></joint>
        </robot>"#
    );
    parse_urdf(&text, "dp.urdf".as_ref(), &LoadOptions::default()).unwrap()
}

/// Point-mass double pendulum hanging along −z, both joints about y (angles from the vertical):
/// M11 = (m1+m2) l1² + m2 l2² + 2 m2 l1 l2 cos q2, M12 = m2 l2² + m2 l1 l2 cos q2, M22 = m2 l2²;
/// g1 = (m1+m2) g l1 sin q1 + m2 g l2 sin(q1+q2), g2 = m2 g l2 sin(q1+q2). Round-off only: 1e-12.
#[test]
fn double_pendulum_matches_closed_form() {
    let (m1, m2, l1, l2, g) = (1.3, 0.7, 0.9, 0.6, 9.81);
    let model = double_pendulum(m1, m2, l1, l2);
    let mb = Multibody::new(&model, g0());
    let mut ws = mb.workspace();
    for (q1, q2) in [(0.3, -0.7), (1.2, 2.0), (-2.5, 0.1)] {
        let q = [q1, q2];
        let mut m = DMatrix::zeros(2, 2);
        crba(&mb, &mut ws, &q, &mut m);
        let c2 = q2.cos();
        let expect = [
            (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2,
            m2 * l2 * l2 + m2 * l1 * l2 * c2,
            m2 * l2 * l2,
        ];
        assert!((m[(0, 0)] - expect[0]).abs() < 1e-12);
        assert!((m[(0, 1)] - expect[1]).abs() < 1e-12);
        assert!((m[(1, 1)] - expect[2]).abs() < 1e-12);
        let mut gr = [0.0; 2];
        gravity(&mb, &mut ws, &q, &mut gr);
        let s12 = (q1 + q2).sin();
        assert!((gr[0] - ((m1 + m2) * g * l1 * q1.sin() + m2 * g * l2 * s12)).abs() < 1e-12);
        assert!((gr[1] - m2 * g * l2 * s12).abs() < 1e-12);
        // Coriolis: h = −m2 l1 l2 sin q2; C q̇ = [h (2 q̇1 q̇2 + q̇2²), −h q̇1²].
        let qd = [0.8, -1.1];
        let mut nle = [0.0; 2];
        nonlinear_effects(&mb, &mut ws, &q, &qd, &mut nle);
        let h = -m2 * l1 * l2 * q2.sin();
        let c = [
            h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            -h * qd[0] * qd[0],
        ];
        assert!((nle[0] - gr[0] - c[0]).abs() < 1e-12);
        assert!((nle[1] - gr[1] - c[1]).abs() < 1e-12);
    }
}

/// ABA is the inverse of RNEA: ABA(q, q̇, RNEA(q, q̇, q̈)) = q̈ to 1e-10 (the mass matrices here have
/// condition numbers below ~1e5, so round-off of 1e-15 relative stays far below that).
#[test]
fn aba_inverts_rnea_and_crba_agrees_on_both_robots() {
    for name in ["ur5", "puma560"] {
        let model = robot(name);
        let mb = Multibody::new(&model, g0());
        let mut ws = mb.workspace();
        let n = mb.n;
        let mut rng = Rng(42);
        for _ in 0..200 {
            let q = rng.vec(n, 3.0);
            let qd = rng.vec(n, 2.0);
            let qdd = rng.vec(n, 5.0);
            let mut tau = vec![0.0; n];
            rnea(&mb, &mut ws, &q, &qd, &qdd, &mut tau);
            let mut back = vec![0.0; n];
            aba(&mb, &mut ws, &q, &qd, &tau, &mut back);
            for i in 0..n {
                assert!(
                    (back[i] - qdd[i]).abs() < 1e-10,
                    "{name}: {back:?} vs {qdd:?}"
                );
            }
            // M q̈ + nle = rnea, and M is symmetric positive definite.
            let mut m = DMatrix::zeros(n, n);
            crba(&mb, &mut ws, &q, &mut m);
            let mut nle = vec![0.0; n];
            nonlinear_effects(&mb, &mut ws, &q, &qd, &mut nle);
            let lhs = &m * DVector::from_column_slice(&qdd) + DVector::from_column_slice(&nle);
            for i in 0..n {
                assert!((lhs[i] - tau[i]).abs() < 1e-10 * (1.0 + tau[i].abs()));
            }
            assert!((&m - m.transpose()).abs().max() < 1e-14);
            assert!(
                m.clone().cholesky().is_some(),
                "{name}: M not positive definite"
            );
            // ½ q̇ᵀ M q̇ is the kinetic energy.
            let qdv = DVector::from_column_slice(&qd);
            let ke = 0.5 * qdv.dot(&(&m * &qdv));
            assert!((ke - kinetic_energy(&mb, &mut ws, &q, &qd)).abs() < 1e-12 * (1.0 + ke));
        }
    }
}

fn energy(mb: &Multibody, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> f64 {
    forward_kinematics(mb, ws, q);
    potential_energy(mb, ws) + kinetic_energy(mb, ws, q, qd)
}

fn rk4_step(
    mb: &Multibody,
    ws: &mut Workspace,
    q: &mut [f64],
    qd: &mut [f64],
    tau: &[f64],
    h: f64,
) {
    let n = q.len();
    let f = |ws: &mut Workspace, q: &[f64], qd: &[f64]| {
        let mut a = vec![0.0; n];
        aba(mb, ws, q, qd, tau, &mut a);
        a
    };
    let k1v = qd.to_vec();
    let k1a = f(ws, q, qd);
    let add =
        |x: &[f64], k: &[f64], s: f64| x.iter().zip(k).map(|(a, b)| a + s * b).collect::<Vec<_>>();
    let (q2, qd2) = (add(q, &k1v, h / 2.0), add(qd, &k1a, h / 2.0));
    let k2a = f(ws, &q2, &qd2);
    let (q3, qd3) = (add(q, &qd2, h / 2.0), add(qd, &k2a, h / 2.0));
    let k3a = f(ws, &q3, &qd3);
    let (q4, qd4) = (add(q, &qd3, h), add(qd, &k3a, h));
    let k4a = f(ws, &q4, &qd4);
    for i in 0..n {
        q[i] += h / 6.0 * (k1v[i] + 2.0 * qd2[i] + 2.0 * qd3[i] + qd4[i]);
        qd[i] += h / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]);
    }
}

/// d(KE + PE)/dt = q̇ᵀτ: over an RK4 rollout the energy change equals the work ∫q̇ᵀτ dt
/// (trapezoid). Both errors are O(h²)·|d²P/dt²|·T; halving h must cut the mismatch about 4×, and
/// at h = 1 ms it is below 1e-6 of the energy scale.
#[test]
fn energy_balance_in_an_rk4_rollout() {
    let model = robot("ur5");
    let mb = Multibody::new(&model, g0());
    let mut ws = mb.workspace();
    let n = mb.n;
    let tau: Vec<f64> = vec![3.0, -8.0, 4.0, 0.5, -0.3, 0.1];
    let mismatch = |h: f64, ws: &mut Workspace| {
        let mut q = vec![0.1, -1.2, 1.0, -0.5, 0.7, 0.2];
        let mut qd = vec![0.5, -0.3, 0.4, 1.0, -0.8, 0.6];
        let e0 = energy(&mb, ws, &q, &qd);
        let power = |qd: &[f64]| qd.iter().zip(&tau).map(|(a, b)| a * b).sum::<f64>();
        let mut work = 0.0;
        let steps = (0.5 / h).round() as usize;
        for _ in 0..steps {
            let p0 = power(&qd);
            rk4_step(&mb, ws, &mut q, &mut qd, &tau, h);
            work += 0.5 * h * (p0 + power(&qd));
        }
        (energy(&mb, ws, &q, &qd) - e0 - work).abs()
    };
    let a = mismatch(2e-3, &mut ws);
    let b = mismatch(1e-3, &mut ws);
    assert!(b < 1e-4, "mismatch {b} J");
    assert!(a / b > 3.0, "not second order in h: {a} / {b}");
    let _ = n;
}

/// The Jacobian against central differences of forward kinematics; truncation O(h²) ≈ 1e-10 at
/// h = 1e-5, round-off ≈ 1e-16/h = 1e-11: tolerance 1e-8.
#[test]
fn jacobian_matches_finite_differences_of_fk() {
    for name in ["ur5", "puma560"] {
        let model = robot(name);
        let mb = Multibody::new(&model, g0());
        let mut ws = mb.workspace();
        let n = mb.n;
        let ee = model.link_index(model.default_end_effector()).unwrap();
        let mut rng = Rng(7);
        for _ in 0..20 {
            let q = rng.vec(n, 3.0);
            forward_kinematics(&mb, &mut ws, &q);
            let mut jac = DMatrix::zeros(6, n);
            link_jacobian(&mb, &ws, ee, &mut jac);
            let h = 1e-5;
            for k in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[k] += h;
                qm[k] -= h;
                forward_kinematics(&mb, &mut ws, &qp);
                let tp = link_pose(&mb, &ws, ee);
                forward_kinematics(&mb, &mut ws, &qm);
                let tm = link_pose(&mb, &ws, ee);
                let dv = (tp.pos - tm.pos) / (2.0 * h);
                let dr = tp.rot * tm.rot.transpose();
                let w = Vector3::new(
                    dr[(2, 1)] - dr[(1, 2)],
                    dr[(0, 2)] - dr[(2, 0)],
                    dr[(1, 0)] - dr[(0, 1)],
                ) / (4.0 * h);
                for r in 0..3 {
                    assert!((jac[(r, k)] - dv[r]).abs() < 1e-8, "{name} linear {r},{k}");
                    assert!(
                        (jac[(r + 3, k)] - w[r]).abs() < 1e-8,
                        "{name} angular {r},{k}"
                    );
                }
            }
        }
    }
}

/// Gravity torques are the gradient of the potential energy (central differences, h = 1e-6,
/// truncation ≈ 1e-12·|PE'''|, round-off ≈ 1e-16·PE/h: tolerance 1e-7 N·m).
#[test]
fn gravity_is_the_gradient_of_potential_energy() {
    for name in ["ur5", "puma560"] {
        let model = robot(name);
        let mb = Multibody::new(&model, g0());
        let mut ws = mb.workspace();
        let n = mb.n;
        let mut rng = Rng(9);
        for _ in 0..20 {
            let q = rng.vec(n, 3.0);
            let mut g = vec![0.0; n];
            gravity(&mb, &mut ws, &q, &mut g);
            for k in 0..n {
                let h = 1e-6;
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[k] += h;
                qm[k] -= h;
                forward_kinematics(&mb, &mut ws, &qp);
                let ep = potential_energy(&mb, &ws);
                forward_kinematics(&mb, &mut ws, &qm);
                let em = potential_energy(&mb, &ws);
                let fd = (ep - em) / (2.0 * h);
                assert!(
                    (fd - g[k]).abs() < 1e-7,
                    "{name} joint {k}: {fd} vs {}",
                    g[k]
                );
            }
        }
    }
}

/// Each number's bits, which also tell the signs of zeros apart.
fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The bundled UR5 and PUMA, and the mimic fixture (a coupled joint).
fn bundled_arms_and_the_mimic_fixture() -> [RobotModel; 3] {
    let mimic = format!(
        "{}/../../tests/fixtures/mimic_arm/robot.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    [
        robot("ur5"),
        robot("puma560"),
        load_urdf(mimic.as_ref(), &LoadOptions::default()).unwrap(),
    ]
}

/// The gravity pass drops RNEA's velocity terms, each of which is exactly zero at `q̇ = q̈ = 0`
/// (products with zero, sums with zero), so it gives RNEA's torques exactly (`==`, which holds an
/// exact zero equal whatever its sign), on the bundled arms and on the mimic fixture (its coupling).
#[test]
fn the_gravity_pass_is_rnea_at_rest_exactly() {
    let models = bundled_arms_and_the_mimic_fixture();
    for model in &models {
        let mb = Multibody::new(model, g0());
        let mut ws = mb.workspace();
        let n = mb.n;
        let zeros = vec![0.0; n];
        let mut rng = Rng(21);
        for _ in 0..50 {
            let q = rng.vec(n, 3.0);
            let (mut g, mut r) = (vec![0.0; n], vec![0.0; n]);
            rnea(&mb, &mut ws, &q, &zeros, &zeros, &mut r);
            gravity(&mb, &mut ws, &q, &mut g);
            assert_eq!(g, r, "{} at {q:?}", model.name);
            assert!(ws.v.iter().all(|v| *v == spatial::Motion::zero()));
        }
    }
}

/// The engine's combined pass computes the joint transforms once for both: the same operations
/// in the same order as `crba` then `nonlinear_effects`, so the same bits (compared through
/// `to_bits`, which also tells the signs of zeros apart), on the bundled arms and on the mimic
/// fixture (its coupling takes the two separate calls). The workspace is left from an unrelated
/// state first, so a stale transform would show.
#[test]
fn the_combined_pass_is_crba_and_nonlinear_effects_bit_for_bit() {
    let models = bundled_arms_and_the_mimic_fixture();
    for model in &models {
        let mb = Multibody::new(model, g0());
        let (mut ws, mut ws2) = (mb.workspace(), mb.workspace());
        let n = mb.n;
        let mut rng = Rng(33);
        for _ in 0..50 {
            let (q, qd) = (rng.vec(n, 3.0), rng.vec(n, 2.0));
            let other = rng.vec(n, 3.0);
            let (mut m, mut m2) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
            let (mut c, mut c2) = (vec![0.0; n], vec![0.0; n]);
            crba(&mb, &mut ws, &q, &mut m);
            nonlinear_effects(&mb, &mut ws, &q, &qd, &mut c);
            forward_kinematics(&mb, &mut ws2, &other);
            mass_matrix_and_nonlinear_effects(&mb, &mut ws2, &q, &qd, &mut m2, &mut c2);
            assert_eq!(bits(m.as_slice()), bits(m2.as_slice()), "{}", model.name);
            assert_eq!(bits(&c), bits(&c2), "{} at {q:?}", model.name);
        }
    }
}

/// The engine's own gravity ([`LinkEngine::gravity`]) is `gravity` at its positions, and the step
/// after it, which reuses those joint transforms, leaves the same state as a step without it: two
/// engines stepped side by side from the same random states under the same random springs, one
/// asked for its gravity before every step, agree through `to_bits` at every step, on the bundled
/// arms and on the mimic fixture (whose coupling keeps the transforms apart); a new state set
/// between the gravity and the step is stepped from its own transforms. The engine integrates
/// its own model and equal copies of it, not one with another gravity.
#[test]
fn the_engines_gravity_and_the_step_after_it_change_no_bit() {
    let models = bundled_arms_and_the_mimic_fixture();
    for model in &models {
        let mb = Multibody::new(model, g0());
        let n = mb.n;
        let mut rng = Rng(45);
        let q0 = rng.vec(n, 1.0);
        let (mut asked, mut plain) = (
            FeatherstoneEngine::new(mb.clone(), &q0),
            FeatherstoneEngine::new(mb.clone(), &q0),
        );
        assert!(asked.integrates(&mb), "{}", model.name);
        let mut other = mb.clone();
        other.gravity = Vector3::new(0.0, 0.0, -1.62);
        assert!(!asked.integrates(&other), "{}", model.name);
        let mut ws = mb.workspace();
        let springs = DriveSprings {
            stiffness: rng.vec(n, 1.0).iter().map(|k| 4e3 * (1.5 + k)).collect(),
            damping: rng.vec(n, 1.0).iter().map(|d| 5.0 * (1.5 + d)).collect(),
        };
        for step in 0..200 {
            let (mut g, mut expected) = (vec![0.0; n], vec![0.0; n]);
            assert!(asked.gravity(&mut g));
            gravity(&mb, &mut ws, plain.q(), &mut expected);
            assert_eq!(bits(&g), bits(&expected), "{} step {step}", model.name);
            if step % 50 == 0 {
                // A new state after the gravity: the step must not take the old transforms.
                let (q, qd) = (rng.vec(n, 3.0), rng.vec(n, 2.0));
                asked.set_state(&q, &qd);
                plain.set_state(&q, &qd);
            }
            let (target, rate) = (rng.vec(n, 1.0), rng.vec(n, 0.5));
            asked.step(&springs, &target, &rate, 1e-3);
            plain.step(&springs, &target, &rate, 1e-3);
            assert_eq!(
                bits(asked.q()),
                bits(plain.q()),
                "{} step {step}",
                model.name
            );
            assert_eq!(
                bits(asked.qd()),
                bits(plain.qd()),
                "{} step {step}",
                model.name
            );
        }
    }
}
