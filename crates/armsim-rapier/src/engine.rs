//! rapier3d-f64 behind armsim-dynamics' [`LinkEngine`] trait: the same implicit drive springs as the
//! Featherstone reference, so the arm's step runs on either.

use armsim_dynamics::{DriveSprings, LinkEngine};

/// rapier3d-f64 behind the same trait .
pub struct RapierEngine {
    arm: crate::RapierArm,
    extra: Vec<f64>,
}

impl RapierEngine {
    /// An engine for `model` at rest at `q0`, with the drives' damping implicit in rapier and, when
    /// `self_collision`, colliders from the URDF's collision shapes.
    pub fn new(
        model: &armsim_model::RobotModel,
        gravity: [f64; 3],
        springs: &DriveSprings,
        q0: &[f64],
        self_collision: bool,
    ) -> Result<Self, crate::RapierError> {
        Ok(RapierEngine {
            arm: crate::RapierArm::new(
                model,
                &crate::RapierArmOptions {
                    gravity,
                    damping: springs.damping.clone(),
                    initial_pose: q0.to_vec(),
                    self_collision,
                },
            )?,
            extra: vec![0.0; q0.len()],
        })
    }
}

impl LinkEngine for RapierEngine {
    fn q(&self) -> &[f64] {
        self.arm.q()
    }

    fn qd(&self) -> &[f64] {
        self.arm.qd()
    }

    fn set_state(&mut self, q: &[f64], qd: &[f64]) {
        self.arm.set_state(q, qd);
    }

    fn step(&mut self, springs: &DriveSprings, target_q: &[f64], target_qd: &[f64], dt: f64) {
        for (j, e) in self.extra.iter_mut().enumerate() {
            *e = springs.damping[j] * target_qd[j];
        }
        self.arm.step(&springs.stiffness, target_q, &self.extra, dt);
    }
}
