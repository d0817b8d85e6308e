//! Inverse kinematics for Cartesian segments: damped least squares on armsim's own geometric
//! Jacobian, within the joint limits, warm-started along the path.
//!
//! The task is 6-D: the link origin's position on the path and its orientation held at the start
//! (the rotation error `½ vee(R − Rᵀ)` of `R = R_goal R(q)ᵀ`, which is `sin θ` times the axis: exact
//! to first order and free of the `acos` that loses small angles to rounding). Each iteration solves
//! `(JᵀJ + λ²I) Δq = Jᵀ e` and clamps q to the URDF limits. A point is solved when the position error
//! is below [`POSITION_TOLERANCE`] and the rotation error below [`ROTATION_TOLERANCE`].

use crate::{forward_kinematics, link_jacobian, link_pose, Multibody, Workspace};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Position tolerance of a solved point \[m\]: far below the 1e-6 m the reference path must hold.
pub const POSITION_TOLERANCE: f64 = 1e-9;
/// Rotation tolerance of a solved point \[rad\].
pub const ROTATION_TOLERANCE: f64 = 1e-9;
/// A solved pose whose Jacobian's smallest singular value is below this is refused as singular
/// (position rows in m/rad, rotation rows in rad/rad): near it, joint speeds grow as 1/σ.
pub const SINGULAR_VALUE_FLOOR: f64 = 1e-3;
/// Iterations per point before it is refused as unreachable.
pub const MAX_ITERATIONS: usize = 200;

/// Why a point of a path has no IK solution.
#[derive(Debug, Clone, PartialEq)]
pub enum IkFailure {
    /// No joint angles within the limits reach it (the remaining error \[m\] and \[rad\]).
    Unreachable {
        /// Position error left \[m\].
        position_error: f64,
        /// Rotation error left \[rad\].
        rotation_error: f64,
    },
    /// The solution is at (or next to) a singularity.
    Singular {
        /// The Jacobian's smallest singular value.
        smallest_singular_value: f64,
    },
}

/// The IK solver of one link, with its scratch.
pub struct Ik<'a> {
    multibody: &'a Multibody,
    workspace: Workspace,
    link: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    jacobian: DMatrix<f64>,
}

impl<'a> Ik<'a> {
    /// A solver for the origin of `link` (a model link index), within `[lower, upper]`.
    pub fn new(multibody: &'a Multibody, link: usize, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        let n = multibody.n;
        Ik {
            multibody,
            workspace: multibody.workspace(),
            link,
            lower,
            upper,
            jacobian: DMatrix::zeros(6, n),
        }
    }

    /// The link origin's position \[m\] and rotation at `q`.
    pub fn pose(&mut self, q: &[f64]) -> (Vector3<f64>, Matrix3<f64>) {
        forward_kinematics(self.multibody, &mut self.workspace, q);
        let x = link_pose(self.multibody, &self.workspace, self.link);
        (x.pos, x.rot)
    }

    /// Solves for `position` and `rotation` from the guess `q` (updated in place).
    pub fn solve(
        &mut self,
        q: &mut [f64],
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
    ) -> Result<(), IkFailure> {
        let n = q.len();
        for _ in 0..MAX_ITERATIONS {
            let (p, r) = self.pose(q);
            let dp = position - p;
            let dr = rotation_error(&(rotation * r.transpose()));
            let errors = (dp.norm(), dr.norm());
            if errors.0 < POSITION_TOLERANCE && errors.1 < ROTATION_TOLERANCE {
                return self.check_singular();
            }
            link_jacobian(
                self.multibody,
                &self.workspace,
                self.link,
                &mut self.jacobian,
            );
            let e = DVector::from_iterator(6, dp.iter().chain(dr.iter()).copied());
            // Damping grows with the error: Gauss-Newton near the solution, a short safe step far away.
            let lambda2 = (1e-4 * (errors.0 + errors.1)).min(1e-2).powi(2);
            let jt = self.jacobian.transpose();
            let mut a = &jt * &self.jacobian;
            for i in 0..n {
                a[(i, i)] += lambda2;
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&(&jt * e))) else {
                break;
            };
            let mut moved = 0.0f64;
            for i in 0..n {
                let next = (q[i] + step[i]).clamp(self.lower[i], self.upper[i]);
                moved = moved.max((next - q[i]).abs());
                q[i] = next;
            }
            if moved < 1e-15 {
                break; // pinned against a limit, or converged as far as rounding allows
            }
        }
        let (p, r) = self.pose(q);
        let dp = (position - p).norm();
        let dr = rotation_error(&(rotation * r.transpose())).norm();
        if dp < POSITION_TOLERANCE && dr < ROTATION_TOLERANCE {
            return self.check_singular();
        }
        Err(IkFailure::Unreachable {
            position_error: dp,
            rotation_error: dr,
        })
    }

    /// The smallest singular value of the Jacobian at the last pose, refused below the floor.
    fn check_singular(&mut self) -> Result<(), IkFailure> {
        link_jacobian(
            self.multibody,
            &self.workspace,
            self.link,
            &mut self.jacobian,
        );
        let sigma = self
            .jacobian
            .clone()
            .singular_values()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        if sigma < SINGULAR_VALUE_FLOOR {
            return Err(IkFailure::Singular {
                smallest_singular_value: sigma,
            });
        }
        Ok(())
    }
}

/// `½ vee(R − Rᵀ)`: the axis times `sin θ` of the rotation `R`.
fn rotation_error(r: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
}
