//! # armsim-dynamics
//!
//! An own Featherstone reference engine on `nalgebra` f64 for any [`armsim_model::RobotModel`]:
//! forward kinematics, link Jacobians, RNEA (inverse dynamics, gravity, nonlinear effects), CRBA
//! (mass matrix), ABA (forward dynamics), kinetic and potential energy. An immutable [`Multibody`]
//! holds the tree's constants; a [`Workspace`] is written by every call, so nothing is allocated
//! after setup. `<mimic>` followers are bodies moved by their leader's degree of freedom
//! ([`Coupling`]): every algorithm takes and returns degree-of-freedom vectors, the constraint exact
//! (`M_z = Gᵀ M G`, `τ_z = Gᵀ τ`); ABA then solves `M_z z̈ = τ − h_z` by Cholesky.
//!
//! Beside the algorithms: [`engine`], the link side's implicit step under the drives' springs (the
//! [`LinkEngine`] trait and [`FeatherstoneEngine`], the reference that rapier is checked against), and
//! [`ik`], damped least-squares inverse kinematics on the Jacobian.
//!
//! It is **not** a simulator: no contacts, actuators or control (the drives are `armsim-actuator`'s,
//! the arm's step `armsim-arm`'s).
//!
//! ```
//! # use armsim_dynamics::*;
//! let urdf = r#"<robot name="p"><link name="base"/>
//!   <link name="bob"><inertial><origin xyz="0 0 -1"/><mass value="2"/>
//!   <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
//!   <joint name="j" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/></joint>
//! </robot>"#;
//! let model = armsim_model::parse_urdf(urdf, "p.urdf".as_ref(), &Default::default()).unwrap();
//! let mb = Multibody::new(&model, nalgebra::Vector3::new(0.0, 0.0, -9.81));
//! let mut ws = mb.workspace();
//! let mut g = [0.0];
//! gravity(&mb, &mut ws, &[0.5], &mut g);
//! // A point pendulum: g(q) = m g l sin q.
//! assert!((g[0] - 2.0 * 9.81 * 1.0 * 0.5f64.sin()).abs() < 1e-12);
//! ```

mod algorithms;
pub mod engine;
pub mod ik;
mod multibody;
pub mod spatial;

pub use algorithms::{
    aba, body_coms, crba, forward_kinematics, gravity, kinetic_energy, link_jacobian, link_pose,
    mass_matrix_and_nonlinear_effects, nonlinear_effects, potential_energy, rnea,
};
pub use engine::{DriveSprings, FeatherstoneEngine, LinkEngine};
pub use multibody::{Coupling, Multibody, Workspace, DEFAULT_GRAVITY, STANDARD_GRAVITY};
