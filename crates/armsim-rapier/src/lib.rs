//! # armsim-rapier
//!
//! A [`RobotModel`] as a rapier3d-f64 multibody: reduced coordinates, the root link fixed to the world,
//! one dynamic rigid body per moving joint with the merged mass properties of its links, no colliders
//! (self-collision is off; contacts are not modelled). Joint torques and the drives' springs go in; joint
//! positions and velocities come out. glam stays inside this crate: the interface is `f64` slices.
//!
//! The settings that would falsify the dynamics are turned off (DESIGN §9): the default joint damping
//! (0.1) is replaced by the drives' own damping, bodies never sleep, fast rotations are allowed and the
//! linear speed cap is lifted. Each drive acts through rapier's implicit joint spring
//! (`K (θ_r/n − q)`, stiffness on the mass-matrix diagonal) plus the multibody's implicit per-DOF
//! damping (`−D q̇`) and an applied torque `D θ̇_r/n`, so it integrates
//! `(M + dt·D + dt²·K) q̇⁺ = M q̇ + dt (τ − C q̇ − g + K (θ_r/n − q) + D θ̇_r/n)` like armsim's reference.
//!
//! Collision shapes (box, cylinder, sphere, capsule) come from the URDF's `<collision>` elements when
//! self-collision is switched on (off by default: then there are no colliders at all); jointed
//! neighbours never collide, mesh collision shapes are skipped, and there is no ground or environment.
//! Not supported: prismatic joints (refused).

use armsim_model::{Geometry, JointKind, RobotModel};
use rapier3d_f64::glamx::{DPose3, DQuat, DVec3};
use rapier3d_f64::prelude::*;
use thiserror::Error;

/// The model cannot be built in rapier.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RapierError {
    /// A prismatic joint: the rapier engine takes revolute joints only.
    #[error("rapier: joint `{joint}`: prismatic joints are not supported by the rapier engine: lock it (`[locked]` in actuators.toml, or the spec's `locked`) or use engine = \"featherstone\"")]
    Prismatic {
        /// The joint.
        joint: String,
    },
    /// rapier refused to insert the multibody joint.
    #[error("rapier: joint `{joint}`: rapier refused the multibody joint")]
    JointRefused {
        /// The joint.
        joint: String,
    },
    /// A per-joint option with the wrong number of values.
    #[error("rapier: `{option}` has {got} values for {dof} moving joints")]
    Length {
        /// The option (`damping` or `initial_pose`).
        option: &'static str,
        /// Values given.
        got: usize,
        /// Moving joints of the model.
        dof: usize,
    },
}

/// How [`RapierArm::new`] builds the multibody. Every field documents its default.
#[derive(Debug, Clone, PartialEq)]
pub struct RapierArmOptions {
    /// Gravity in the world frame \[m/s²\]. Default [0, 0, −9.81].
    pub gravity: [f64; 3],
    /// Per-joint implicit damping D \[N·m·s/rad\] (link side), one per moving joint; empty = none.
    /// Default empty. (rapier's own default of 0.1 on every joint is always replaced.)
    pub damping: Vec<f64>,
    /// The pose at rest at the start \[rad\], one per moving joint; empty = all zero. Default empty.
    pub initial_pose: Vec<f64>,
    /// Colliders from the URDF's collision shapes, links colliding with each other (jointed
    /// neighbours excepted). Default false: no colliders at all.
    pub self_collision: bool,
}

impl Default for RapierArmOptions {
    fn default() -> Self {
        RapierArmOptions {
            gravity: [0.0, 0.0, -9.81],
            damping: Vec::new(),
            initial_pose: Vec::new(),
            self_collision: false,
        }
    }
}

/// Index of a revolute joint's angle in rapier's 6-DOF spatial layout (angular X).
const ANG_X: usize = 3;

fn pose(iso: &nalgebra_iso::Iso) -> DPose3 {
    let t = &iso.translation.vector;
    let q = iso.rotation.quaternion();
    DPose3::from_parts(
        DVec3::new(t.x, t.y, t.z),
        DQuat::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

mod nalgebra_iso {
    /// The model's pose type (nalgebra 0.35, as armsim-model uses it).
    pub type Iso = armsim_model::IsometryF64;
}

/// An arm in rapier.
pub struct RapierArm {
    world: PhysicsWorld,
    base: RigidBodyHandle,
    bodies: Vec<RigidBodyHandle>,
    joints: Vec<MultibodyJointHandle>,
    parents: Vec<Option<usize>>,
    axes: Vec<DVec3>,
    q: Vec<f64>,
    qd: Vec<f64>,
    torque: Vec<f64>,
}

impl RapierArm {
    /// Builds the multibody of `model` at rest, as `options` say.
    ///
    /// Long by design (about 120 lines): bodies, joints, colliders and the multibody settings are
    /// built in one pass over the model's joints, in rapier's insertion order.
    pub fn new(model: &RobotModel, options: &RapierArmOptions) -> Result<Self, RapierError> {
        let dof = model.dof();
        for (option, got) in [
            ("damping", options.damping.len()),
            ("initial_pose", options.initial_pose.len()),
        ] {
            if got != 0 && got != dof {
                return Err(RapierError::Length { option, got, dof });
            }
        }
        let zeros = vec![0.0; dof];
        let damping: &[f64] = &options.damping;
        let q0: &[f64] = if options.initial_pose.is_empty() {
            &zeros
        } else {
            &options.initial_pose
        };
        let (gravity, self_collision) = (options.gravity, options.self_collision);
        let mut world = PhysicsWorld {
            gravity: DVec3::new(gravity[0], gravity[1], gravity[2]),
            ..Default::default()
        };
        world.integration_parameters.normalized_max_linear_velocity = f64::MAX / 4.0;
        // One step per `dt`, not rapier's default of 4 sub-steps of dt/4: the drives' rotors are
        // stepped once per dt against the link torque at its end, so the link side must integrate
        // the implicit spring over the same dt. Sub-stepped, rapier solves a different spring scheme
        // and the arm drifts from the reference engine by O(dt) with a large constant (the UR5
        // cycle's base joint: 3.45° RMS against 5.77° at 1 ms); with one step the two engines give
        // the same step to 1e-11. The constraint (contact) iterations are kept: 4 PGS iterations.
        world.integration_parameters.num_solver_iterations = 1;
        world.integration_parameters.num_internal_pgs_iterations = 4;
        let base = world.insert_body(RigidBodyBuilder::fixed().can_sleep(false));
        let mut bodies = Vec::with_capacity(model.dof());
        let mut joints = Vec::with_capacity(model.dof());
        let mut axes = Vec::with_capacity(model.dof());
        for (body, joint) in model.bodies.iter().zip(&model.joints) {
            if joint.kind == JointKind::Prismatic {
                return Err(RapierError::Prismatic {
                    joint: joint.name.clone(),
                });
            }
            let m = &body.mass;
            let c = DVec3::new(m.com.x, m.com.y, m.com.z);
            let ic = &m.inertia_com;
            let inertia = rapier3d_f64::glamx::DMat3::from_cols(
                DVec3::new(ic[(0, 0)], ic[(1, 0)], ic[(2, 0)]),
                DVec3::new(ic[(0, 1)], ic[(1, 1)], ic[(2, 1)]),
                DVec3::new(ic[(0, 2)], ic[(1, 2)], ic[(2, 2)]),
            );
            let mprops = MassProperties::with_inertia_matrix(c, m.mass, inertia);
            let rb = RigidBodyBuilder::dynamic()
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .allow_fast_rotation(true)
                .angular_damping(0.0)
                .linear_damping(0.0);
            let handle = world.insert_body(rb);
            let parent = body.parent.map_or(base, |p| bodies[p]);
            let a = joint.axis.into_inner();
            let axis = DVec3::new(a.x, a.y, a.z);
            let align = DQuat::from_rotation_arc(DVec3::X, axis);
            let frame1 = pose(&body.parent_from_joint) * DPose3::from_rotation(align);
            let frame2 = DPose3::from_rotation(align);
            let mut data = GenericJoint::new(JointAxesMask::LOCKED_REVOLUTE_AXES);
            data.set_contacts_enabled(false);
            data.set_local_frame1(frame1);
            data.set_local_frame2(frame2);
            let Some(jh) = world.insert_multibody_joint(parent, handle, data) else {
                return Err(RapierError::JointRefused {
                    joint: joint.name.clone(),
                });
            };
            bodies.push(handle);
            joints.push(jh);
            axes.push(axis);
        }
        if self_collision {
            for link in &model.links {
                let body = link.body.map_or(base, |b| bodies[b]);
                for shape in &link.collisions {
                    let builder = match &shape.geometry {
                        Geometry::Box { size } => {
                            ColliderBuilder::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0)
                        }
                        // URDF cylinders lie along z, rapier's along y.
                        Geometry::Cylinder { radius, length } => ColliderBuilder::cylinder(
                            length / 2.0,
                            *radius,
                        )
                        .rotation(DVec3::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0)),
                        Geometry::Capsule { radius, length } => {
                            ColliderBuilder::capsule_z(length / 2.0, *radius)
                        }
                        Geometry::Sphere { radius } => ColliderBuilder::ball(*radius),
                        Geometry::Mesh { .. } => continue,
                    };
                    let mut collider = builder.density(0.0).build();
                    let local = pose(&(link.body_from_link * shape.link_from_shape));
                    let combined =
                        local * *collider.position_wrt_parent().unwrap_or(&DPose3::IDENTITY);
                    collider.set_position_wrt_parent(combined);
                    world.insert_collider(collider, Some(body));
                }
            }
        }
        let n = model.dof();
        let mut arm = RapierArm {
            world,
            base,
            bodies,
            joints,
            parents: model.bodies.iter().map(|b| b.parent).collect(),
            axes,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            torque: vec![0.0; n],
        };
        if let Some((mb, _)) = arm
            .joints
            .first()
            .and_then(|h| arm.world.multibody_joints.get_mut(*h))
        {
            mb.damping_mut().fill(0.0);
            mb.set_self_contacts_enabled(self_collision);
        }
        for (j, d) in damping.iter().enumerate() {
            if let Some((mb, link)) = arm.world.multibody_joints.get_mut(arm.joints[j]) {
                let idx = mb.link(link).map(|l| l.assembly_id());
                if let Some(idx) = idx {
                    mb.damping_mut()[idx] = *d;
                }
            }
        }
        arm.set_state(q0, &vec![0.0; n]);
        Ok(arm)
    }

    /// Collider pairs touching after the last step, as (body index or `None` for the base) pairs.
    pub fn contact_pairs(&self) -> Vec<(Option<usize>, Option<usize>)> {
        let body_of = |c: ColliderHandle| {
            let parent = self.world.colliders.get(c).and_then(|c| c.parent());
            parent.and_then(|h| self.bodies.iter().position(|b| *b == h))
        };
        self.world
            .narrow_phase
            .contact_pairs()
            .filter(|p| p.has_any_active_contact())
            .map(|p| (body_of(p.collider1), body_of(p.collider2)))
            .collect()
    }

    /// Joint positions \[rad\].
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Joint velocities \[rad/s\].
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }

    /// Sets the joint state and updates the bodies.
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) {
        // (assembly index, current angle) of each joint's link.
        let ids: Vec<Option<(usize, f64)>> = self
            .joints
            .iter()
            .map(|&h| {
                self.world.multibody_joints.get(h).and_then(|(m, l)| {
                    m.link(l)
                        .map(|x| (x.assembly_id(), x.joint().coords()[ANG_X]))
                })
            })
            .collect();
        let Some(first) = self.joints.first() else {
            return;
        };
        let Some((mb, _)) = self.world.multibody_joints.get_mut(*first) else {
            return;
        };
        let mut disp = vec![0.0; mb.ndofs()];
        for (j, id) in ids.iter().enumerate() {
            if let Some((idx, current)) = id {
                disp[*idx] = q[j] - current;
            }
        }
        mb.apply_displacements(&disp);
        {
            let mut v = mb.generalized_velocity_mut();
            for (j, id) in ids.iter().enumerate() {
                if let Some((idx, _)) = id {
                    v[*idx] = qd[j];
                }
            }
        }
        mb.forward_kinematics(&self.world.bodies, true);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        self.read_state();
    }

    fn read_state(&mut self) {
        for (j, &h) in self.joints.iter().enumerate() {
            if let Some((mb, l)) = self.world.multibody_joints.get(h) {
                if let Some(link) = mb.link(l) {
                    self.q[j] = link.joint().coords()[ANG_X];
                    self.qd[j] = mb.joint_velocity(link)[0];
                }
            }
        }
    }

    /// Sets joint torques \[N·m\] for the next step: `+axis·τ` on the child body, `−axis·τ` on the parent.
    pub fn set_joint_torques(&mut self, tau: &[f64]) {
        self.torque.copy_from_slice(tau);
    }

    /// One step of `dt`: drive springs with stiffness `stiffness` toward `target_q` (implicit), plus
    /// `extra_torque` (the drive damping's `D θ̇_r/n` part) and the torques set before \[N·m\].
    pub fn step(&mut self, stiffness: &[f64], target_q: &[f64], extra_torque: &[f64], dt: f64) {
        self.world.integration_parameters.dt = dt;
        for h in &self.bodies {
            if let Some(rb) = self.world.bodies.get_mut(*h) {
                rb.reset_torques(false);
            }
        }
        for (j, &h) in self.joints.iter().enumerate() {
            if let Some((mb, l)) = self.world.multibody_joints.get_mut(h) {
                if let Some(link) = mb.link_mut(l) {
                    link.joint.set_spring(ANG_X, stiffness[j], target_q[j]);
                }
            }
            let tau = self.torque[j] + extra_torque[j];
            if tau != 0.0 {
                let rot = self.world.bodies[self.bodies[j]].position().rotation;
                let axis = rot * self.axes[j];
                self.world.bodies[self.bodies[j]].add_torque(axis * tau, false);
                let parent = self.parents[j].map_or(self.base, |p| self.bodies[p]);
                if parent != self.base {
                    self.world.bodies[parent].add_torque(-axis * tau, false);
                }
            }
        }
        self.world.step();
        self.read_state();
    }
}
