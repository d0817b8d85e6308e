//! The immutable robot model: kinematic tree, joints, inertias, geometry.

use std::path::PathBuf;

use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

use crate::error::ModelWarning;

/// What a moving joint does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis, unlimited (one angle).
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

impl JointKind {
    /// `revolute`, `continuous` or `prismatic`.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }
}

/// One moving joint (one degree of freedom).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The URDF name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint (child body) frame.
    pub axis: Unit<Vector3<f64>>,
    /// Lower position limit \[rad or m\] (−∞ for continuous).
    pub lower: f64,
    /// Upper position limit \[rad or m\] (+∞ for continuous).
    pub upper: f64,
    /// Effort limit \[N·m or N\] (link side).
    pub effort: f64,
    /// Velocity limit \[rad/s or m/s\].
    pub velocity: f64,
    /// `<dynamics damping>` \[N·m·s/rad\].
    pub damping: f64,
    /// `<dynamics friction>` \[N·m\].
    pub friction: f64,
    /// A `<mimic>` leader that this model could not couple it to (no such moving joint): the joint
    /// is then its own degree of freedom. Coupled followers are in [`RobotModel::mimic_joints`].
    pub mimic: Option<String>,
    /// The parent link's name.
    pub parent_link: String,
    /// The child link's name.
    pub child_link: String,
}

/// Mass properties of a rigid body, in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Mass \[kg\].
    pub mass: f64,
    /// Centre of mass \[m\].
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body axes \[kg·m²\].
    pub inertia_com: Matrix3<f64>,
}

impl MassProperties {
    /// No mass.
    pub fn zero() -> Self {
        MassProperties {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// These properties expressed in a frame in which this body's frame sits at `pose`.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        let r = pose.rotation.to_rotation_matrix();
        MassProperties {
            mass: self.mass,
            com: (pose * nalgebra::Point3::from(self.com)).coords,
            inertia_com: r.matrix() * self.inertia_com * r.matrix().transpose(),
        }
    }

    /// The sum of two bodies expressed in the same frame (parallel-axis theorem).
    pub fn combined(&self, other: &Self) -> Self {
        let m = self.mass + other.mass;
        if m <= 0.0 {
            return MassProperties::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |p: &MassProperties| {
            let d = p.com - com;
            p.inertia_com + p.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose())
        };
        MassProperties {
            mass: m,
            com,
            inertia_com: shift(self) + shift(other),
        }
    }
}

/// A shape of a visual or collision element.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Box with full side lengths \[m\].
    Box {
        /// Side lengths.
        size: Vector3<f64>,
    },
    /// Cylinder along z.
    Cylinder {
        /// Radius \[m\].
        radius: f64,
        /// Length \[m\].
        length: f64,
    },
    /// Capsule along z.
    Capsule {
        /// Radius \[m\].
        radius: f64,
        /// Length of the cylinder part \[m\].
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius \[m\].
        radius: f64,
    },
    /// A mesh file.
    Mesh {
        /// The URI as written.
        uri: String,
        /// The resolved file, when found.
        path: Option<PathBuf>,
        /// Scale per axis.
        scale: Vector3<f64>,
    },
}

/// One visual or collision element of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// Pose of the shape in the link frame.
    pub link_from_shape: Isometry3<f64>,
    /// The shape.
    pub geometry: Geometry,
    /// RGBA colour from the material (visuals only).
    pub color: Option<[f64; 4]>,
}

/// A URDF link. Links joined by fixed joints share a body; every link stays addressable.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// The URDF name.
    pub name: String,
    /// The moving body it belongs to (`None`: the fixed base).
    pub body: Option<usize>,
    /// Pose of the link frame in its body's frame.
    pub body_from_link: Isometry3<f64>,
    /// The parent link through any joint, moving or fixed (`None`: the root).
    pub parent_link: Option<usize>,
    /// Its own mass properties in the link frame.
    pub mass: MassProperties,
    /// Visual shapes.
    pub visuals: Vec<Shape>,
    /// Collision shapes.
    pub collisions: Vec<Shape>,
}

/// The joint that moves a body, and how it follows the degrees of freedom: its position is
/// `multiplier · q[dof] + offset` (1 and 0 for a degree of freedom's own joint; a `<mimic>`
/// follower's multiplier and offset, composed along a chain of mimics, otherwise).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyJoint {
    /// The URDF joint name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint (child body) frame.
    pub axis: Unit<Vector3<f64>>,
    /// The degree of freedom that moves it (an index into [`RobotModel::joints`]).
    pub dof: usize,
    /// d(joint position)/d(q\[dof\]).
    pub multiplier: f64,
    /// Joint position at q\[dof\] = 0 \[rad or m\].
    pub offset: f64,
    /// Whether it is a `<mimic>` follower (multiplier 1 and offset 0 do not say: a finger that
    /// mimics another one-to-one is still a follower).
    pub follower: bool,
}

impl BodyJoint {
    /// Whether the body's joint is its degree of freedom's own (not a follower).
    pub fn is_own(&self) -> bool {
        !self.follower
    }
}

/// A moving rigid body: one per moving joint. Without `<mimic>` followers body `i` is moved by
/// degree of freedom `i`; a follower's body is moved by its leader's degree of freedom.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name of the link that starts the body.
    pub name: String,
    /// Parent body (`None`: the fixed base). Always smaller than this body's index.
    pub parent: Option<usize>,
    /// Pose of the joint frame (at q = 0) in the parent body's frame; the body frame is the joint
    /// frame moved by the joint.
    pub parent_from_joint: Isometry3<f64>,
    /// Mass properties of the body with every link merged into it, in the body frame.
    pub mass: MassProperties,
    /// The joint that moves it.
    pub joint: BodyJoint,
}

/// A joint that mimics another (`<mimic joint multiplier offset>`): no degree of freedom of its own,
/// its position is `multiplier · q[leader] + offset`, the constraint exact in the Featherstone
/// engine.
#[derive(Debug, Clone, PartialEq)]
pub struct MimicJoint {
    /// The joint as the URDF gives it (limits, effort).
    pub joint: Joint,
    /// The degree of freedom it follows (the end of its chain of mimics), by name.
    pub leader: String,
    /// Its multiplier, composed along the chain.
    pub multiplier: f64,
    /// Its offset, composed along the chain \[rad or m\].
    pub offset: f64,
    /// Its body.
    pub body: usize,
}

/// An immutable robot: the tree from the root link (welded to the world at identity).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// `<robot name>`.
    pub name: String,
    /// The URDF file.
    pub source: PathBuf,
    /// The root link's name.
    pub root_link: String,
    /// The degrees of freedom: moving joints in tree order, `<mimic>` followers left out.
    pub joints: Vec<Joint>,
    /// Moving bodies in tree order (parents first); without followers, index = degree of freedom.
    pub bodies: Vec<Body>,
    /// Joints coupled to a leader by `<mimic>` (not locked): no degree of freedom of their own.
    pub mimic_joints: Vec<MimicJoint>,
    /// Every link.
    pub links: Vec<Link>,
    /// Names of fixed joints (merged).
    pub fixed_joints: Vec<String>,
    /// Moving joints held at a position and merged like fixed joints ([`crate::LoadOptions::locked`]):
    /// name and position \[rad or m\].
    pub locked_joints: Vec<(String, f64)>,
    /// Warnings found while loading.
    pub warnings: Vec<ModelWarning>,
}

impl RobotModel {
    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Whether some body follows another's degree of freedom (`<mimic>`).
    pub fn is_coupled(&self) -> bool {
        !self.mimic_joints.is_empty()
    }

    /// Every body's joint position at the degrees of freedom `q` (one per body).
    pub fn body_positions(&self, q: &[f64]) -> Vec<f64> {
        self.bodies
            .iter()
            .map(|b| b.joint.multiplier * q[b.joint.dof] + b.joint.offset)
            .collect()
    }

    /// Index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Index of the link named `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Total mass of every link \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass.mass).sum()
    }

    /// The last link of the longest chain from the root (the default end effector): the link with
    /// the most ancestors through any joints; ties go to the one listed first.
    pub fn default_end_effector(&self) -> &str {
        let depth = |l: &Link| {
            let mut d = 0;
            let mut p = l.parent_link;
            while let Some(i) = p {
                d += 1;
                p = self.links[i].parent_link;
            }
            d
        };
        let mut best = &self.links[0];
        for l in &self.links {
            if depth(l) > depth(best) {
                best = l;
            }
        }
        &best.name
    }
}
