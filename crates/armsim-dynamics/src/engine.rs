//! The link side of the arm: one trait, two engines (the Featherstone reference here, rapier in
//! `armsim-rapier`). Both integrate semi-implicit Euler with the drives' springs implicit:
//!
//! `(M + dt·D + dt²·K) q̇⁺ = M q̇ + dt (−C q̇ − g + K (θ_r/n − q) + D θ̇_r/n)`, `q⁺ = q + dt q̇⁺`,
//!
//! so a stiff drive on a light link (ω = √(K/M_jj) up to 1e4 rad/s) is stable at a 1 ms step. The
//! rotor side is stepped by the caller from the link torque after the step.

use crate::{mass_matrix_and_nonlinear_effects, Multibody, Workspace};
use nalgebra::{DMatrix, DVector};

/// The drive springs acting on the link side: per joint stiffness K and damping D (link side).
#[derive(Debug, Clone, PartialEq)]
pub struct DriveSprings {
    /// K_j \[N·m/rad\].
    pub stiffness: Vec<f64>,
    /// D_j \[N·m·s/rad\].
    pub damping: Vec<f64>,
}

/// A multibody stepped under implicit drive springs toward rotor targets.
pub trait LinkEngine: Send {
    /// Joint positions \[rad\].
    fn q(&self) -> &[f64];
    /// Joint velocities \[rad/s\].
    fn qd(&self) -> &[f64];
    /// Sets the state.
    fn set_state(&mut self, q: &[f64], qd: &[f64]);
    /// One step of `dt` with the springs pulling toward `target_q` = θ_r/n and `target_qd` = θ̇_r/n.
    fn step(&mut self, springs: &DriveSprings, target_q: &[f64], target_qd: &[f64], dt: f64);
}

/// The Featherstone reference engine: CRBA + RNEA and a Cholesky solve per step.
pub struct FeatherstoneEngine {
    mb: Multibody,
    ws: Workspace,
    q: Vec<f64>,
    qd: Vec<f64>,
    m: DMatrix<f64>,
    nle: Vec<f64>,
}

impl FeatherstoneEngine {
    /// An engine at rest at `q0`.
    pub fn new(mb: Multibody, q0: &[f64]) -> Self {
        let n = mb.n;
        let ws = mb.workspace();
        FeatherstoneEngine {
            mb,
            ws,
            q: q0.to_vec(),
            qd: vec![0.0; n],
            m: DMatrix::zeros(n, n),
            nle: vec![0.0; n],
        }
    }
}

impl LinkEngine for FeatherstoneEngine {
    fn q(&self) -> &[f64] {
        &self.q
    }

    fn qd(&self) -> &[f64] {
        &self.qd
    }

    fn set_state(&mut self, q: &[f64], qd: &[f64]) {
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
    }

    fn step(&mut self, springs: &DriveSprings, target_q: &[f64], target_qd: &[f64], dt: f64) {
        let n = self.mb.n;
        mass_matrix_and_nonlinear_effects(
            &self.mb,
            &mut self.ws,
            &self.q,
            &self.qd,
            &mut self.m,
            &mut self.nle,
        );
        let mut a = self.m.clone();
        let qd = DVector::from_column_slice(&self.qd);
        let mut b = &self.m * &qd;
        for j in 0..n {
            let (k, d) = (springs.stiffness[j], springs.damping[j]);
            a[(j, j)] += dt * d + dt * dt * k;
            b[j] += dt * (-self.nle[j] + k * (target_q[j] - self.q[j]) + d * target_qd[j]);
        }
        let v = match a.clone().cholesky() {
            Some(ch) => ch.solve(&b),
            None => a
                .lu()
                .solve(&b)
                .unwrap_or_else(|| DVector::from_element(n, f64::NAN)),
        };
        for j in 0..n {
            self.qd[j] = v[j];
            self.q[j] += dt * v[j];
        }
    }
}
