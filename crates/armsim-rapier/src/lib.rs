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
//!
//! A `<mimic>` follower (a body whose joint follows another degree of freedom, `q_f = m q_l + o`)
//! is its own rapier DOF held to `m q_l + o` by a stiff implicit spring whose torque λ (from the
//! step before) is applied to the leader as `−m λ`: the constraint force of the exact coupling, one
//! step late. rapier has no joint-to-joint coupling for multibodies; the Featherstone engine
//! enforces the constraint exactly. The reaction is explicit, so the spring is sized for the
//! leader's side: `K = κ J/dt²`, `D = 2√κ J/dt` with `J = min(J_f, J_l/(N m²))` and κ =
//! [`MIMIC_STIFFNESS`] (J_f: the follower's subtree about its axis, J_l: the leader's subtree less
//! its followers', at the zero pose, N: the leader's followers), which keeps the sum of the explicit
//! loops, `Σ m² K dt²/J_l ≤ κ` and `Σ m² D dt/J_l ≤ 2√κ`, inside the bounds of a one-step-late
//! feedback.
//! Not supported: prismatic joints (refused).

mod engine;
pub use engine::RapierEngine;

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
            gravity: armsim_dynamics::DEFAULT_GRAVITY,
            damping: Vec::new(),
            initial_pose: Vec::new(),
            self_collision: false,
        }
    }
}

/// κ of a mimic follower's coupling spring, `K = κ J/dt²` (the crate docs): (ω·dt)² at the smaller
/// of the two sides' inertias.
pub const MIMIC_STIFFNESS: f64 = 0.25;

/// A `<mimic>` follower's coupling, per [`RapierArm`] body indices.
#[derive(Debug, Clone)]
struct Follower {
    /// The follower's body.
    body: usize,
    /// Its leader's degree of freedom.
    dof: usize,
    /// q_f = multiplier · q_l + offset.
    multiplier: f64,
    offset: f64,
    /// J = min(J_f, J_l/(N m²)) \[kg·m²\] ([`CouplingSpring::inertia`]).
    inertia: f64,
    /// The coupling torque of the last step \[N·m\].
    last_torque: f64,
    /// The leader's velocity at the start of the last step \[rad/s\].
    last_leader_velocity: f64,
    /// The spring's target position and velocity in the current step \[rad, rad/s\].
    target: f64,
    target_velocity: f64,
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
    /// Per degree of freedom, its body.
    dof_body: Vec<usize>,
    followers: Vec<Follower>,
    /// Per body, the joint torque of the current step (scratch).
    body_torque: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    torque: Vec<f64>,
}

impl RapierArm {
    /// Builds the multibody of `model` at rest, as `options` say.
    ///
    /// Long by design (about 120 lines): bodies, joints and the multibody settings are built in one
    /// pass over the model's joints, in rapier's insertion order (the colliders after them, in
    /// `add_collision_shapes`).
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
        for body in &model.bodies {
            let joint = &body.joint;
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
            add_collision_shapes(&mut world, model, base, &bodies);
        }
        let n = model.dof();
        let dof_body = dof_bodies(model);
        let followers = coupling_springs(model)
            .into_iter()
            .map(|c| Follower {
                body: c.body,
                dof: model.bodies[c.body].joint.dof,
                multiplier: model.bodies[c.body].joint.multiplier,
                offset: model.bodies[c.body].joint.offset,
                inertia: c.inertia,
                last_torque: 0.0,
                last_leader_velocity: 0.0,
                target: 0.0,
                target_velocity: 0.0,
            })
            .collect();
        let mut arm = RapierArm {
            world,
            base,
            bodies,
            joints,
            parents: model.bodies.iter().map(|b| b.parent).collect(),
            axes,
            dof_body,
            followers,
            body_torque: vec![0.0; model.bodies.len()],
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
            if let Some((mb, link)) = arm
                .world
                .multibody_joints
                .get_mut(arm.joints[arm.dof_body[j]])
            {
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
        // Per body: its degree of freedom's value, or its leader's times the mimic's multiplier.
        let mut q_body = vec![0.0; self.bodies.len()];
        let mut qd_body = vec![0.0; self.bodies.len()];
        for (j, &b) in self.dof_body.iter().enumerate() {
            q_body[b] = q[j];
            qd_body[b] = qd[j];
        }
        for f in &self.followers {
            q_body[f.body] = f.multiplier * q[f.dof] + f.offset;
            qd_body[f.body] = f.multiplier * qd[f.dof];
        }
        let mut disp = vec![0.0; mb.ndofs()];
        for (b, id) in ids.iter().enumerate() {
            if let Some((idx, current)) = id {
                disp[*idx] = q_body[b] - current;
            }
        }
        mb.apply_displacements(&disp);
        {
            let mut v = mb.generalized_velocity_mut();
            for (b, id) in ids.iter().enumerate() {
                if let Some((idx, _)) = id {
                    v[*idx] = qd_body[b];
                }
            }
        }
        mb.forward_kinematics(&self.world.bodies, true);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        for f in &mut self.followers {
            f.last_torque = 0.0;
            f.last_leader_velocity = qd[f.dof];
        }
        self.read_state();
    }

    /// A body's joint position and velocity.
    fn body_state(&self, b: usize) -> (f64, f64) {
        self.world
            .multibody_joints
            .get(self.joints[b])
            .and_then(|(mb, l)| {
                mb.link(l)
                    .map(|link| (link.joint().coords()[ANG_X], mb.joint_velocity(link)[0]))
            })
            .unwrap_or((0.0, 0.0))
    }

    fn read_state(&mut self) {
        for (j, &b) in self.dof_body.iter().enumerate() {
            let h = self.joints[b];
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
        // Joint torque per body: the degrees of freedom's own, then each follower's coupling spring
        // (implicit, toward m q_l + o; its damping's m·q̇_l part explicit) and its reaction −m λ on
        // the leader, λ from the step before.
        let mut body_torque = std::mem::take(&mut self.body_torque);
        body_torque.fill(0.0);
        for j in 0..self.dof_body.len() {
            let b = self.dof_body[j];
            self.set_spring(b, stiffness[j], target_q[j], None);
            body_torque[b] += self.torque[j] + extra_torque[j];
        }
        // The spring pulls toward the leader's position at the end of the step, predicted from its
        // velocity extrapolated by the last step's change (the spring is implicit: it acts at q⁺);
        // toward its position now, the lag m·q̇_l·dt would act on the leader as a damping of K·m²·dt
        // (measured: the parallelogram's lift four times too slow).
        for i in 0..self.followers.len() {
            let f = self.followers[i].clone();
            let (k, d) = Self::coupling_spring(f.inertia, dt);
            let v_next = 2.0 * self.qd[f.dof] - f.last_leader_velocity;
            let target = f.multiplier * (self.q[f.dof] + dt * v_next) + f.offset;
            let target_qd = f.multiplier * v_next;
            self.set_spring(f.body, k, target, Some(d));
            body_torque[f.body] += d * target_qd;
            body_torque[self.dof_body[f.dof]] -= f.multiplier * f.last_torque;
            let follower = &mut self.followers[i];
            follower.last_leader_velocity = self.qd[f.dof];
            follower.target = target;
            follower.target_velocity = target_qd;
        }
        for (b, &tau) in body_torque.iter().enumerate() {
            if tau != 0.0 {
                let rot = self.world.bodies[self.bodies[b]].position().rotation;
                let axis = rot * self.axes[b];
                self.world.bodies[self.bodies[b]].add_torque(axis * tau, false);
                let parent = self.parents[b].map_or(self.base, |p| self.bodies[p]);
                if parent != self.base {
                    self.world.bodies[parent].add_torque(-axis * tau, false);
                }
            }
        }
        self.body_torque = body_torque;
        self.world.step();
        self.read_state();
        // λ: what the spring applied over the step (implicit: at the follower's end-of-step state).
        for i in 0..self.followers.len() {
            let (qf, qdf) = self.body_state(self.followers[i].body);
            let f = &mut self.followers[i];
            let (k, d) = Self::coupling_spring(f.inertia, dt);
            f.last_torque = k * (f.target - qf) + d * (f.target_velocity - qdf);
        }
    }

    /// A follower's coupling spring (K, D) at J = `inertia` and step `dt` (the crate docs).
    fn coupling_spring(inertia: f64, dt: f64) -> (f64, f64) {
        let w = MIMIC_STIFFNESS.sqrt() / dt;
        (inertia * w * w, 2.0 * inertia * w)
    }

    /// Body `b`'s implicit joint spring, and (given) its implicit damping.
    fn set_spring(&mut self, b: usize, stiffness: f64, target: f64, damping: Option<f64>) {
        if let Some((mb, l)) = self.world.multibody_joints.get_mut(self.joints[b]) {
            let idx = mb.link(l).map(|x| x.assembly_id());
            if let Some(link) = mb.link_mut(l) {
                link.joint.set_spring(ANG_X, stiffness, target);
            }
            if let (Some(d), Some(idx)) = (damping, idx) {
                mb.damping_mut()[idx] = d;
            }
        }
    }

    /// Each `<mimic>` follower's joint position less `m q_l + o`, the coupling's error \[rad\].
    pub fn coupling_errors(&self) -> Vec<f64> {
        self.followers
            .iter()
            .map(|f| self.body_state(f.body).0 - (f.multiplier * self.q[f.dof] + f.offset))
            .collect()
    }
}

/// How rapier couples one `<mimic>` follower (the crate docs).
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingSpring {
    /// The follower's body.
    pub body: usize,
    /// The follower's joint name.
    pub follower: String,
    /// Its leader's name.
    pub leader: String,
    /// J = min(J_f, J_l/(N m²)) \[kg·m²\]: K = κ J/dt².
    pub inertia: f64,
    /// J_f, the follower's subtree about its axis \[kg·m²\].
    pub follower_inertia: f64,
    /// The follower subtree's largest gravity torque about its axis, |m g| times its centre of
    /// mass's distance from the axis, at 9.81 m/s² \[N·m\].
    pub gravity_torque: f64,
}

impl CouplingSpring {
    /// The coupling's stiffness K at step `dt` \[N·m/rad\].
    pub fn stiffness(&self, dt: f64) -> f64 {
        MIMIC_STIFFNESS * self.inertia / (dt * dt)
    }

    /// The follower's lag behind `m q_l + o` under its own gravity torque alone, `τ_g/K` \[rad\]:
    /// large where the leader's side limits K (a light gripper drive carrying heavier fingers).
    pub fn gravity_lag(&self, dt: f64) -> f64 {
        self.gravity_torque / self.stiffness(dt)
    }
}

/// The URDF's collision shapes of `model` as colliders on their bodies (`base` for links on the
/// fixed base), massless; meshes are skipped.
fn add_collision_shapes(
    world: &mut PhysicsWorld,
    model: &RobotModel,
    base: RigidBodyHandle,
    bodies: &[RigidBodyHandle],
) {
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
            let combined = local * *collider.position_wrt_parent().unwrap_or(&DPose3::IDENTITY);
            collider.set_position_wrt_parent(combined);
            world.insert_collider(collider, Some(body));
        }
    }
}

/// The coupling spring of every `<mimic>` follower of `model`, in body order.
pub fn coupling_springs(model: &RobotModel) -> Vec<CouplingSpring> {
    let dof_body = dof_bodies(model);
    let world = zero_pose(model);
    let follower_bodies: Vec<usize> = (0..model.bodies.len())
        .filter(|&b| !model.bodies[b].joint.is_own())
        .collect();
    follower_bodies
        .iter()
        .map(|&b| {
            let j = &model.bodies[b].joint;
            let leader = dof_body[j.dof];
            // The leader's explicit budget is shared by its followers, and its side excludes every
            // one of their subtrees.
            let siblings: Vec<usize> = follower_bodies
                .iter()
                .copied()
                .filter(|&f| model.bodies[f].joint.dof == j.dof)
                .collect();
            let follower_sides: Vec<usize> =
                siblings.iter().flat_map(|&f| subtree(model, f)).collect();
            let leader_side: Vec<usize> = subtree(model, leader)
                .into_iter()
                .filter(|x| !follower_sides.contains(x))
                .collect();
            let own = subtree(model, b);
            let j_f = inertia_about_axis(model, &world, b, &own);
            let j_l = inertia_about_axis(model, &world, leader, &leader_side);
            let share = siblings.len() as f64 * (j.multiplier * j.multiplier).max(1e-12);
            CouplingSpring {
                body: b,
                follower: j.name.clone(),
                leader: model.joints[j.dof].name.clone(),
                inertia: j_f.min(j_l / share).max(1e-9),
                follower_inertia: j_f,
                gravity_torque: gravity_torque_about_axis(model, &world, b, &own),
            }
        })
        .collect()
}

/// Per degree of freedom, the body its own joint moves.
fn dof_bodies(model: &RobotModel) -> Vec<usize> {
    let mut dof_body = vec![0; model.dof()];
    for (b, body) in model.bodies.iter().enumerate() {
        if body.joint.is_own() {
            dof_body[body.joint.dof] = b;
        }
    }
    dof_body
}

/// World poses of every body with every joint at zero.
fn zero_pose(model: &RobotModel) -> Vec<armsim_model::IsometryF64> {
    let mut world: Vec<armsim_model::IsometryF64> = Vec::with_capacity(model.bodies.len());
    for body in &model.bodies {
        let parent = body
            .parent
            .map_or(armsim_model::IsometryF64::identity(), |p| world[p]);
        world.push(parent * body.parent_from_joint);
    }
    world
}

/// |m g| × the distance of `bodies`' centre of mass from body `b`'s axis, at the zero pose `world`
/// \[N·m\].
fn gravity_torque_about_axis(
    model: &RobotModel,
    world: &[armsim_model::IsometryF64],
    b: usize,
    bodies: &[usize],
) -> f64 {
    let origin = world[b].translation.vector;
    let axis = world[b].rotation * model.bodies[b].joint.axis.into_inner();
    let (mut m, mut first) = (0.0, origin * 0.0);
    for &i in bodies {
        let mass = &model.bodies[i].mass;
        m += mass.mass;
        first += (world[i].translation.vector + world[i].rotation * mass.com) * mass.mass;
    }
    if m <= 0.0 {
        return 0.0;
    }
    let d = first / m - origin;
    // The standard |g|: the coupling spring is sized before any experiment sets its own gravity.
    armsim_dynamics::STANDARD_GRAVITY * m * (d.dot(&d) - axis.dot(&d).powi(2)).max(0.0).sqrt()
}

/// Body `b` and every body it carries.
fn subtree(model: &RobotModel, b: usize) -> Vec<usize> {
    let mut out = vec![b];
    for (i, body) in model.bodies.iter().enumerate().skip(b + 1) {
        if body.parent.is_some_and(|p| out.contains(&p)) {
            out.push(i);
        }
    }
    out
}

/// The moment of inertia of `bodies` about body `b`'s joint axis at the zero pose `world`
/// \[kg·m²\].
fn inertia_about_axis(
    model: &RobotModel,
    world: &[armsim_model::IsometryF64],
    b: usize,
    bodies: &[usize],
) -> f64 {
    let origin = world[b].translation.vector;
    let axis = world[b].rotation * model.bodies[b].joint.axis.into_inner();
    bodies
        .iter()
        .map(|&i| {
            let m = &model.bodies[i].mass;
            let com = world[i].translation.vector + world[i].rotation * m.com;
            let d = com - origin;
            let r2 = d.dot(&d) - axis.dot(&d).powi(2);
            let a_body = world[i].rotation.inverse() * axis;
            a_body.dot(&(m.inertia_com * a_body)) + m.mass * r2
        })
        .sum()
}
