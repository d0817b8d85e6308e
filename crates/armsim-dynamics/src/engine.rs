//! The link side of the arm: one trait, two engines (the Featherstone reference here, rapier in
//! `armsim-rapier`). Both integrate semi-implicit Euler with the drives' springs implicit:
//!
//! `(M + dt·D + dt²·K) q̇⁺ = M q̇ + dt (−C q̇ − g + K (θ_r/n − q) + D θ̇_r/n)`, `q⁺ = q + dt q̇⁺`,
//!
//! so a stiff drive on a light link (ω = √(K/M_jj) up to 1e4 rad/s) is stable at a 1 ms step. The
//! rotor side is stepped by the caller from the link torque after the step.

use crate::algorithms::mass_matrix_and_nonlinear_effects_at_positions;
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
    /// Whether the engine integrates `mb` itself (the Featherstone engine made from it or from an
    /// equal copy), so that [`LinkEngine::gravity`] gives `mb`'s `g(q)`.
    fn integrates(&self, mb: &Multibody) -> bool {
        let _ = mb;
        false
    }
    /// The gravity torques `g(q)` of the model the engine integrates, at its positions, into `tau`,
    /// where it has dynamics of its own (the Featherstone engine, in its workspace, whose joint
    /// transforms its next step then reuses: the same bits as [`crate::gravity`]); `false`, with
    /// `tau` untouched, where it has none (rapier).
    fn gravity(&mut self, tau: &mut [f64]) -> bool {
        let _ = tau;
        false
    }
}

/// The Featherstone reference engine: CRBA + RNEA and a Cholesky solve per step.
pub struct FeatherstoneEngine {
    mb: Multibody,
    ws: Workspace,
    q: Vec<f64>,
    /// q̇, as the vector the step multiplies by M.
    qd: DVector<f64>,
    m: DMatrix<f64>,
    nle: Vec<f64>,
    /// The step's system `M + dt·D + dt²·K` (then its Cholesky factor) and right-hand side (then
    /// q̇⁺): kept between steps so that a step allocates nothing.
    system: DMatrix<f64>,
    rhs: DVector<f64>,
    /// `ws.x` holds the joint transforms at `q` (set by [`LinkEngine::gravity`], cleared when `q`
    /// changes).
    transforms_at_q: bool,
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
            qd: DVector::zeros(n),
            m: DMatrix::zeros(n, n),
            nle: vec![0.0; n],
            system: DMatrix::zeros(n, n),
            rhs: DVector::zeros(n),
            transforms_at_q: false,
        }
    }
}

impl LinkEngine for FeatherstoneEngine {
    fn q(&self) -> &[f64] {
        &self.q
    }

    fn qd(&self) -> &[f64] {
        self.qd.as_slice()
    }

    fn set_state(&mut self, q: &[f64], qd: &[f64]) {
        self.q.copy_from_slice(q);
        self.qd.as_mut_slice().copy_from_slice(qd);
        self.transforms_at_q = false;
    }

    fn integrates(&self, mb: &Multibody) -> bool {
        self.mb == *mb
    }

    fn gravity(&mut self, tau: &mut [f64]) -> bool {
        crate::gravity(&self.mb, &mut self.ws, &self.q, tau);
        // With a coupling the step's two passes take their own transforms.
        self.transforms_at_q = self.mb.coupling.is_none();
        true
    }

    fn step(&mut self, springs: &DriveSprings, target_q: &[f64], target_qd: &[f64], dt: f64) {
        let n = self.mb.n;
        if std::mem::take(&mut self.transforms_at_q) {
            mass_matrix_and_nonlinear_effects_at_positions(
                &self.mb,
                &mut self.ws,
                self.qd.as_slice(),
                &mut self.m,
                &mut self.nle,
            );
        } else {
            mass_matrix_and_nonlinear_effects(
                &self.mb,
                &mut self.ws,
                &self.q,
                self.qd.as_slice(),
                &mut self.m,
                &mut self.nle,
            );
        }
        // `a = M + dt·D + dt²·K; b = M q̇ + …; a.cholesky()?.solve(&b)` in buffers kept between
        // steps: the same arithmetic (nalgebra's `&m * &v` is this `mul_to`, `solve` a copy and
        // `solve_mut`).
        let system = |a: &mut DMatrix<f64>| {
            a.copy_from(&self.m);
            for j in 0..n {
                let (k, d) = (springs.stiffness[j], springs.damping[j]);
                a[(j, j)] += dt * d + dt * dt * k;
            }
        };
        self.m.mul_to(&self.qd, &mut self.rhs);
        for j in 0..n {
            let (k, d) = (springs.stiffness[j], springs.damping[j]);
            self.rhs[j] += dt * (-self.nle[j] + k * (target_q[j] - self.q[j]) + d * target_qd[j]);
        }
        let mut a = std::mem::replace(&mut self.system, DMatrix::zeros(0, 0));
        system(&mut a);
        match a.cholesky() {
            Some(ch) => {
                ch.solve_mut(&mut self.rhs);
                self.system = ch.unpack_dirty();
            }
            None => {
                // Not positive definite: LU on the system built anew (the factorisation spent it).
                let mut a = DMatrix::zeros(n, n);
                system(&mut a);
                self.rhs = a
                    .lu()
                    .solve(&self.rhs)
                    .unwrap_or_else(|| DVector::from_element(n, f64::NAN));
                self.system = DMatrix::zeros(n, n);
            }
        }
        let v = &self.rhs;
        for j in 0..n {
            self.qd[j] = v[j];
            self.q[j] += dt * v[j];
        }
    }
}
