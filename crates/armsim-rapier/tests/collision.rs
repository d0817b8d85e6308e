//! The self-collision switch builds colliders from the URDF's collision shapes: none touch at the
//! default experiment's home pose (so the switch changes nothing there), and folding the arm onto
//! itself does make them touch.

use armsim_model::{load_urdf, LoadOptions};
use armsim_rapier::{RapierArm, RapierArmOptions};

#[test]
fn self_collision_switch_builds_colliders_without_spurious_contacts() {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5/robot.urdf");
    let model = load_urdf(p.as_ref(), &LoadOptions::default()).unwrap();
    let home = [0.0, -0.8, 1.2, -1.0, -std::f64::consts::FRAC_PI_2, 0.0];
    let mut on = RapierArm::new(
        &model,
        &RapierArmOptions {
            gravity: [0.0, 0.0, -9.81],
            initial_pose: home.to_vec(),
            self_collision: true,
            ..Default::default()
        },
    )
    .unwrap();
    let mut off = RapierArm::new(
        &model,
        &RapierArmOptions {
            initial_pose: home.to_vec(),
            ..Default::default()
        },
    )
    .unwrap();
    for _ in 0..50 {
        on.step(&[0.0; 6], &[0.0; 6], &[0.0; 6], 1e-3);
        off.step(&[0.0; 6], &[0.0; 6], &[0.0; 6], 1e-3);
    }
    assert!(on.contact_pairs().is_empty(), "{:?}", on.contact_pairs());
    for (a, b) in on.q().iter().zip(off.q()) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    // The elbow folded back onto the upper arm: the forearm's far end meets the shoulder segment.
    let folded = [0.0, -1.57, 2.9, 0.0, 0.0, 0.0];
    let mut arm = RapierArm::new(
        &model,
        &RapierArmOptions {
            gravity: [0.0, 0.0, 0.0],
            initial_pose: folded.to_vec(),
            self_collision: true,
            ..Default::default()
        },
    )
    .unwrap();
    arm.step(&[0.0; 6], &[0.0; 6], &[0.0; 6], 1e-3);
    assert!(
        !arm.contact_pairs().is_empty(),
        "no contact in a folded pose"
    );
}
