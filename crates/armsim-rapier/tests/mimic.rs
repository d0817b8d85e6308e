//! A `<mimic>` follower on rapier (a stiff coupling spring with its reaction on the leader, one step
//! late) against the exact constraint of armsim-dynamics (`M_z z̈ = τ_z − h_z`, the follower no
//! degree of freedom): the parallelogram fixture swinging freely under gravity.

use std::collections::BTreeMap;

use armsim_dynamics::{aba, Multibody};
use armsim_model::{parse_urdf, LoadOptions, RobotModel};
use armsim_rapier::{RapierArm, RapierArmOptions};
use nalgebra::Vector3;

/// The fixture, fingers locked; `coupled = false` drops `level`'s `<mimic>` (then a free joint).
fn mimic_arm(coupled: bool) -> RobotModel {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/fixtures/mimic_arm/robot.urdf"
    );
    let mut text = std::fs::read_to_string(p).unwrap();
    if !coupled {
        text = text.replace(r#"<mimic joint="lift" multiplier="-1" offset="0"/>"#, "");
    }
    let options = LoadOptions {
        locked: BTreeMap::from([("finger_left".to_string(), 0.01)]),
        ..Default::default()
    };
    parse_urdf(&text, p.as_ref(), &options).unwrap()
}

/// (worst |z_rapier − z_exact| over the swing [rad], worst coupling error [rad]) for a free swing of
/// `duration` from yaw 0.4, lift 0.9 at rest, at step `dt`; the exact side integrates semi-implicit
/// Euler like rapier.
fn swing(coupled: bool, dt: f64, duration: f64) -> (f64, f64) {
    let model = mimic_arm(coupled);
    let n = model.dof();
    let g = [0.0, 0.0, -9.81];
    let mb = Multibody::new(&model, Vector3::from(g));
    let mut ws = mb.workspace();
    let z0 = [0.4, 0.9, -0.9];
    let z0 = &z0[..n];
    let mut arm = RapierArm::new(
        &model,
        &RapierArmOptions {
            gravity: g,
            initial_pose: z0.to_vec(),
            ..Default::default()
        },
    )
    .unwrap();
    let (mut z, mut zd) = (z0.to_vec(), vec![0.0; n]);
    let (mut worst, mut coupling) = (0.0f64, 0.0f64);
    for _ in 0..(duration / dt).round() as usize {
        let mut zdd = vec![0.0; n];
        aba(&mb, &mut ws, &z, &zd, &vec![0.0; n], &mut zdd);
        for j in 0..n {
            zd[j] += dt * zdd[j];
            z[j] += dt * zd[j];
        }
        arm.step(&vec![0.0; n], &vec![0.0; n], &vec![0.0; n], dt);
        for j in 0..2 {
            worst = worst.max((arm.q()[j] - z[j]).abs());
        }
        coupling = arm
            .coupling_errors()
            .iter()
            .fold(coupling, |c, e| c.max(e.abs()));
    }
    (worst, coupling)
}

/// Over a 1 s free swing (lift from 0.9 rad, peak speed about 3 rad/s), rapier's coupled arm stays
/// within the engines' own O(dt) difference of the exact constraint: measured 2.68e-3 rad at 1 ms
/// (1.35e-3 at 0.5 ms) against 2.95e-3 for the same tree with `level` free, where there is no
/// coupling at all. So the test asks for at most twice the free tree's difference, and for it to
/// halve with dt. The follower's own error behind `m q_l + o` is O(dt²) (the spring's K ∝ 1/dt²):
/// 2.8e-4 rad at 1 ms, 6.9e-5 at 0.5 ms; asked: below 1e-3 rad and at most 0.35 × when dt halves.
#[test]
fn a_mimic_follower_on_rapier_follows_the_exact_constraint() {
    let (a, ca) = swing(true, 1e-3, 1.0);
    let (b, cb) = swing(true, 5e-4, 1.0);
    let (free, _) = swing(false, 1e-3, 1.0);
    eprintln!("dt 1 ms: |Δz| {a:.3e} rad, coupling {ca:.3e} rad; dt 0.5 ms: {b:.3e}, {cb:.3e}; free tree at 1 ms: {free:.3e}");
    assert!(a < 2.0 * free, "coupled {a} vs free {free}");
    assert!(b < 0.6 * a, "not O(dt): {a} {b}");
    assert!(ca < 1e-3 && cb < 0.35 * ca, "coupling error {ca} {cb}");
}
