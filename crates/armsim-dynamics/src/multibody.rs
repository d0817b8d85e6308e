//! The dynamics view of a [`RobotModel`]: immutable per-body constants, and the mutable
//! [`Workspace`] that every algorithm writes into (no allocation per call, as Pinocchio's Data).

use armsim_model::{JointKind, RobotModel};
use nalgebra::{Matrix3, Matrix6, Rotation3, Unit, Vector3, Vector6};

use crate::spatial::{Force, Inertia, Motion, Transform};

/// The standard acceleration of gravity armsim uses \[m/s²\]: 9.81, the one place it is written.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// Standard gravity, −z \[m/s²\].
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -STANDARD_GRAVITY];

/// Per-body constants of the tree; `parent[i] < i`. Without `<mimic>` followers body `i` is moved by
/// degree of freedom `i`; with them, [`Coupling`] maps bodies to degrees of freedom and every
/// algorithm takes and returns degree-of-freedom vectors (the follower's constraint exact:
/// `M_z = Gᵀ M G`, `τ_z = Gᵀ τ`).
#[derive(Debug, Clone, PartialEq)]
pub struct Multibody {
    /// Degrees of freedom (the length of q).
    pub n: usize,
    /// Moving bodies (`n` unless some follow another's degree of freedom).
    pub nb: usize,
    /// How bodies follow the degrees of freedom, when some body is a `<mimic>` follower.
    pub coupling: Option<Coupling>,
    /// Parent body (`None`: the fixed base).
    pub parent: Vec<Option<usize>>,
    /// Joint frame in the parent body frame at q = 0.
    pub parent_from_joint: Vec<Transform>,
    /// Unit joint axis in the body frame.
    pub axis: Vec<Vector3<f64>>,
    /// Whether the joint is prismatic (else it rotates).
    pub prismatic: Vec<bool>,
    /// For a revolute joint about ±x, ±y or ±z of its frame: the axis index and sign (a fast path).
    pub principal_axis: Vec<Option<(usize, f64)>>,
    /// Spatial inertia of each body about its origin, body frame.
    pub inertia: Vec<Inertia>,
    /// Gravity in the world (= base) frame \[m/s²\].
    pub gravity: Vector3<f64>,
    /// Per link: its body (`None`: base) and its pose in that body.
    pub links: Vec<(Option<usize>, Transform)>,
}

/// `q_body[b] = multiplier[b] · q[dof[b]] + offset[b]`: the linear map `q_body = G q + c`.
#[derive(Debug, Clone, PartialEq)]
pub struct Coupling {
    /// Per body, its degree of freedom.
    pub dof: Vec<usize>,
    /// Per body, d(q_body)/d(q\[dof\]).
    pub multiplier: Vec<f64>,
    /// Per body, q_body at q\[dof\] = 0 \[rad or m\].
    pub offset: Vec<f64>,
}

impl Coupling {
    /// Body positions (`with_offset`) or velocities/accelerations (without) from DOF values.
    pub fn expand(&self, z: &[f64], out: &mut [f64], with_offset: bool) {
        for b in 0..self.dof.len() {
            out[b] = self.multiplier[b] * z[self.dof[b]]
                + if with_offset { self.offset[b] } else { 0.0 };
        }
    }

    /// Generalized forces on the degrees of freedom from per-body ones: `τ_z = Gᵀ τ`.
    pub fn project(&self, tau_body: &[f64], tau: &mut [f64]) {
        tau.fill(0.0);
        for b in 0..self.dof.len() {
            tau[self.dof[b]] += self.multiplier[b] * tau_body[b];
        }
    }
}

impl Multibody {
    /// Builds the constants from `model` with `gravity` \[m/s²\] in the world frame.
    pub fn new(model: &RobotModel, gravity: Vector3<f64>) -> Self {
        let to_t = |iso: &nalgebra::Isometry3<f64>| Transform {
            rot: *iso.rotation.to_rotation_matrix().matrix(),
            pos: iso.translation.vector,
        };
        let coupling = model.is_coupled().then(|| Coupling {
            dof: model.bodies.iter().map(|b| b.joint.dof).collect(),
            multiplier: model.bodies.iter().map(|b| b.joint.multiplier).collect(),
            offset: model.bodies.iter().map(|b| b.joint.offset).collect(),
        });
        Multibody {
            n: model.dof(),
            nb: model.bodies.len(),
            coupling,
            parent: model.bodies.iter().map(|b| b.parent).collect(),
            parent_from_joint: model
                .bodies
                .iter()
                .map(|b| to_t(&b.parent_from_joint))
                .collect(),
            axis: model
                .bodies
                .iter()
                .map(|b| b.joint.axis.into_inner())
                .collect(),
            prismatic: model
                .bodies
                .iter()
                .map(|b| b.joint.kind == JointKind::Prismatic)
                .collect(),
            principal_axis: model
                .bodies
                .iter()
                .map(|b| {
                    let a = b.joint.axis.into_inner();
                    (0..3).find_map(|k| {
                        let others = (0..3).filter(|&o| o != k).all(|o| a[o] == 0.0);
                        (others && a[k].abs() == 1.0).then_some((k, a[k]))
                    })
                })
                .collect(),
            inertia: model
                .bodies
                .iter()
                .map(|b| Inertia::from_com(b.mass.mass, b.mass.com, b.mass.inertia_com))
                .collect(),
            gravity,
            links: model
                .links
                .iter()
                .map(|l| (l.body, to_t(&l.body_from_link)))
                .collect(),
        }
    }

    /// parent_from_body of body `i` at joint position `q`.
    #[inline]
    pub fn joint_transform(&self, i: usize, q: f64) -> Transform {
        let x = &self.parent_from_joint[i];
        let a = self.axis[i];
        if self.prismatic[i] {
            Transform {
                rot: x.rot,
                pos: x.pos + x.rot * (a * q),
            }
        } else if let Some((k, sign)) = self.principal_axis[i] {
            // parent_R_joint · Rot_k(±q): only the two columns orthogonal to axis k mix.
            let (s, c) = libm::sincos(sign * q);
            let (u, w) = ((k + 1) % 3, (k + 2) % 3);
            let mut rot = x.rot;
            let (cu, cw) = (x.rot.column(u).into_owned(), x.rot.column(w).into_owned());
            rot.set_column(u, &(cu * c + cw * s));
            rot.set_column(w, &(cw * c - cu * s));
            Transform { rot, pos: x.pos }
        } else {
            let r = Rotation3::from_axis_angle(&Unit::new_unchecked(a), q);
            Transform {
                rot: x.rot * r.matrix(),
                pos: x.pos,
            }
        }
    }

    /// The joint's motion subspace `S` in the body frame.
    #[inline]
    pub fn subspace(&self, i: usize) -> Motion {
        if self.prismatic[i] {
            Motion {
                w: Vector3::zeros(),
                v: self.axis[i],
            }
        } else {
            Motion {
                w: self.axis[i],
                v: Vector3::zeros(),
            }
        }
    }

    /// A workspace sized for this tree.
    pub fn workspace(&self) -> Workspace {
        let n = self.nb;
        let coupled = if self.coupling.is_some() { n } else { 0 };
        Workspace {
            q_body: vec![0.0; coupled],
            qd_body: vec![0.0; coupled],
            qdd_body: vec![0.0; coupled],
            tau_body: vec![0.0; coupled],
            m_body: nalgebra::DMatrix::zeros(coupled, coupled),
            x: vec![Transform::identity(); n],
            world: vec![Transform::identity(); n],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            f: vec![Force::default(); n],
            composite: vec![Inertia::zero(); n],
            art: vec![Matrix6::zeros(); n],
            bias: vec![Vector6::zeros(); n],
            u_vec: vec![Vector6::zeros(); n],
            d: vec![0.0; n],
            u: vec![0.0; n],
            c: vec![Motion::zero(); n],
        }
    }
}

/// Mutable scratch of the algorithms (sized once by [`Multibody::workspace`]).
#[derive(Debug, Clone)]
pub struct Workspace {
    /// parent_from_body per body, at the last q.
    pub x: Vec<Transform>,
    /// world_from_body per body, at the last q (after `forward_kinematics`).
    pub world: Vec<Transform>,
    /// Body velocities (body frame).
    pub v: Vec<Motion>,
    /// Body accelerations (body frame).
    pub a: Vec<Motion>,
    /// Body forces (body frame).
    pub f: Vec<Force>,
    /// Composite inertias (CRBA).
    pub composite: Vec<Inertia>,
    pub(crate) art: Vec<Matrix6<f64>>,
    pub(crate) bias: Vec<Vector6<f64>>,
    pub(crate) u_vec: Vec<Vector6<f64>>,
    pub(crate) d: Vec<f64>,
    pub(crate) u: Vec<f64>,
    pub(crate) c: Vec<Motion>,
    /// Per-body joint positions, velocities, accelerations and forces, and the per-body mass matrix
    /// (coupled models only; empty otherwise).
    pub(crate) q_body: Vec<f64>,
    pub(crate) qd_body: Vec<f64>,
    pub(crate) qdd_body: Vec<f64>,
    pub(crate) tau_body: Vec<f64>,
    pub(crate) m_body: nalgebra::DMatrix<f64>,
}

/// `[h]×`, the cross-product matrix.
#[inline]
pub(crate) fn skew(h: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -h.z, h.y, h.z, 0.0, -h.x, -h.y, h.x, 0.0)
}
