//! The recursive algorithms: forward kinematics, Jacobian, RNEA, CRBA, ABA and energies.
//!
//! Conventions: joint vectors in model joint order; spatial quantities in body frames, `(ω, v)`
//! with `v` the velocity of the body origin; the base is the world frame; gravity enters as a base
//! acceleration `−g` (Featherstone).

#![allow(clippy::needless_range_loop)] // body-index loops follow Featherstone's notation

use nalgebra::{DMatrix, Matrix3xX, Matrix6, Vector3, Vector6};

use crate::multibody::{skew, Multibody, Workspace};
use crate::spatial::{Force, Motion, Transform};

fn base_acceleration(mb: &Multibody) -> Motion {
    Motion {
        w: Vector3::zeros(),
        v: -mb.gravity,
    }
}

fn set_positions(mb: &Multibody, ws: &mut Workspace, q: &[f64]) {
    for i in 0..mb.nb {
        ws.x[i] = mb.joint_transform(i, q[i]);
    }
}

/// Runs `f` with the per-body joint positions of `q` (and, given, velocities and accelerations):
/// `q` itself without a coupling, else the workspace's expansion `G q + c`.
fn with_body_values<R>(
    mb: &Multibody,
    ws: &mut Workspace,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    f: impl FnOnce(&mut Workspace, &[f64], &[f64], &[f64]) -> R,
) -> R {
    let Some(c) = &mb.coupling else {
        return f(ws, q, qd.unwrap_or(&[]), qdd.unwrap_or(&[]));
    };
    let (mut qb, mut qdb, mut qddb) = (
        std::mem::take(&mut ws.q_body),
        std::mem::take(&mut ws.qd_body),
        std::mem::take(&mut ws.qdd_body),
    );
    c.expand(q, &mut qb, true);
    if let Some(qd) = qd {
        c.expand(qd, &mut qdb, false);
    }
    if let Some(qdd) = qdd {
        c.expand(qdd, &mut qddb, false);
    }
    let r = f(ws, &qb, &qdb, &qddb);
    ws.q_body = qb;
    ws.qd_body = qdb;
    ws.qdd_body = qddb;
    r
}

/// world_from_body of every body into `ws.world`.
pub fn forward_kinematics(mb: &Multibody, ws: &mut Workspace, q: &[f64]) {
    with_body_values(mb, ws, q, None, None, |ws, qb, _, _| {
        forward_kinematics_bodies(mb, ws, qb)
    });
}

fn forward_kinematics_bodies(mb: &Multibody, ws: &mut Workspace, q: &[f64]) {
    set_positions(mb, ws, q);
    world_from_transforms(mb, ws);
}

/// `ws.world` from the joint transforms `ws.x` already set.
fn world_from_transforms(mb: &Multibody, ws: &mut Workspace) {
    for i in 0..mb.nb {
        ws.world[i] = match mb.parent[i] {
            Some(p) => ws.world[p].compose(&ws.x[i]),
            None => ws.x[i],
        };
    }
}

/// world_from_link of link `link` (after [`forward_kinematics`]).
pub fn link_pose(mb: &Multibody, ws: &Workspace, link: usize) -> Transform {
    let (body, pose) = &mb.links[link];
    match body {
        Some(b) => ws.world[*b].compose(pose),
        None => *pose,
    }
}

/// Geometric Jacobian of link `link`'s origin in world axes: rows 0-2 linear velocity, 3-5 angular
/// (after [`forward_kinematics`]). `jac` is 6 × n (one column per degree of freedom: a follower's
/// column adds to its leader's, times its multiplier).
pub fn link_jacobian(mb: &Multibody, ws: &Workspace, link: usize, jac: &mut DMatrix<f64>) {
    jac.fill(0.0);
    let p = link_pose(mb, ws, link).pos;
    let mut body = mb.links[link].0;
    while let Some(k) = body {
        let z = ws.world[k].rot * mb.axis[k];
        let o = ws.world[k].pos;
        let (col, m) = match &mb.coupling {
            Some(c) => (c.dof[k], c.multiplier[k]),
            None => (k, 1.0),
        };
        if mb.prismatic[k] {
            for r in 0..3 {
                jac[(r, col)] += m * z[r];
            }
        } else {
            let lin = z.cross(&(p - o));
            for r in 0..3 {
                jac[(r, col)] += m * lin[r];
                jac[(r + 3, col)] += m * z[r];
            }
        }
        body = mb.parent[k];
    }
}

/// Inverse dynamics `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` (recursive Newton-Euler).
pub fn rnea(
    mb: &Multibody,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) {
    let Some(c) = &mb.coupling else {
        return rnea_bodies(mb, ws, q, qd, qdd, tau);
    };
    let mut tb = std::mem::take(&mut ws.tau_body);
    with_body_values(mb, ws, q, Some(qd), Some(qdd), |ws, qb, qdb, qddb| {
        rnea_bodies(mb, ws, qb, qdb, qddb, &mut tb)
    });
    c.project(&tb, tau);
    ws.tau_body = tb;
}

fn rnea_bodies(
    mb: &Multibody,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) {
    set_positions(mb, ws, q);
    rnea_at_positions(mb, ws, qd, qdd, tau);
}

/// RNEA with the joint transforms `ws.x` already set at the bodies' positions.
fn rnea_at_positions(mb: &Multibody, ws: &mut Workspace, qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
    let a0 = base_acceleration(mb);
    for i in 0..mb.nb {
        let s = mb.subspace(i);
        let vj = s * qd[i];
        let (vp, ap) = match mb.parent[i] {
            Some(p) => (ws.v[p], ws.a[p]),
            None => (Motion::zero(), a0),
        };
        let x = &ws.x[i];
        let v = x.motion_to_child(&vp) + vj;
        let a = x.motion_to_child(&ap) + s * qdd[i] + v.cross_motion(&vj);
        let inertia = &mb.inertia[i];
        ws.f[i] = inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v));
        ws.v[i] = v;
        ws.a[i] = a;
    }
    backward_pass(mb, ws, tau);
}

/// Gravity torques `g(q)`: RNEA at `q̇ = q̈ = 0` without its velocity terms (each of which is zero
/// there), so every torque equals [`rnea`]`(q, 0, 0)`'s (tests/dynamics.rs holds them equal with
/// `==`; only the sign of an exact zero may differ). Leaves the body velocities zero and the
/// accelerations and forces as `rnea` would.
pub fn gravity(mb: &Multibody, ws: &mut Workspace, q: &[f64], tau: &mut [f64]) {
    let Some(c) = &mb.coupling else {
        return gravity_bodies(mb, ws, q, tau);
    };
    let mut tb = std::mem::take(&mut ws.tau_body);
    with_body_values(mb, ws, q, None, None, |ws, qb, _, _| {
        gravity_bodies(mb, ws, qb, &mut tb)
    });
    c.project(&tb, tau);
    ws.tau_body = tb;
}

fn gravity_bodies(mb: &Multibody, ws: &mut Workspace, q: &[f64], tau: &mut [f64]) {
    set_positions(mb, ws, q);
    let a0 = base_acceleration(mb);
    for i in 0..mb.nb {
        let ap = match mb.parent[i] {
            Some(p) => ws.a[p],
            None => a0,
        };
        let a = ws.x[i].motion_to_child(&ap);
        ws.f[i] = mb.inertia[i].mul_motion(&a);
        ws.v[i] = Motion::zero();
        ws.a[i] = a;
    }
    backward_pass(mb, ws, tau);
}

/// RNEA's backward pass: each joint's torque `S·f`, each body's force added to its parent's.
fn backward_pass(mb: &Multibody, ws: &mut Workspace, tau: &mut [f64]) {
    for i in (0..mb.nb).rev() {
        tau[i] = mb.subspace(i).dot(&ws.f[i]);
        if let Some(p) = mb.parent[i] {
            let fp = ws.x[i].force_to_parent(&ws.f[i]);
            ws.f[p] += fp;
        }
    }
}

/// Nonlinear effects `C(q, q̇) q̇ + g(q)`.
pub fn nonlinear_effects(
    mb: &Multibody,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &mut [f64],
) {
    with_zeros(mb.n, |zeros| rnea(mb, ws, q, qd, zeros, tau));
}

/// [`crba`] and [`nonlinear_effects`] at one `q`, with the joint transforms computed once: `m` and
/// `tau` equal theirs bit for bit (tests/dynamics.rs compares their bits). The Featherstone
/// engine's step needs both.
pub fn mass_matrix_and_nonlinear_effects(
    mb: &Multibody,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    m: &mut DMatrix<f64>,
    tau: &mut [f64],
) {
    if mb.coupling.is_some() {
        crba(mb, ws, q, m);
        return nonlinear_effects(mb, ws, q, qd, tau);
    }
    set_positions(mb, ws, q);
    mass_matrix_and_nonlinear_effects_at_positions(mb, ws, qd, m, tau);
}

/// [`mass_matrix_and_nonlinear_effects`] of a model without a coupling, with the joint transforms
/// `ws.x` already set at `q` (by [`gravity`] at that `q` on this workspace): the same bits.
pub(crate) fn mass_matrix_and_nonlinear_effects_at_positions(
    mb: &Multibody,
    ws: &mut Workspace,
    qd: &[f64],
    m: &mut DMatrix<f64>,
    tau: &mut [f64],
) {
    debug_assert!(mb.coupling.is_none());
    crba_at_positions(mb, ws, m);
    with_zeros(mb.n, |zeros| rnea_at_positions(mb, ws, qd, zeros, tau));
}

fn with_zeros<R>(n: usize, f: impl FnOnce(&[f64]) -> R) -> R {
    const MAX: usize = 64;
    if n <= MAX {
        f(&[0.0; MAX][..n])
    } else {
        f(&vec![0.0; n])
    }
}

/// The joint-space mass matrix `M(q)` (composite rigid-body algorithm), symmetric, into `m`.
///
/// Computed in the world frame (as Pinocchio does): body inertias are moved to the world once, the
/// composite inertias are then plain sums over subtrees, and `M_ij = S_jᵀ (Ic_i S_i)` needs no
/// transform along the chain.
pub fn crba(mb: &Multibody, ws: &mut Workspace, q: &[f64], m: &mut DMatrix<f64>) {
    let Some(c) = &mb.coupling else {
        return crba_bodies(mb, ws, q, m);
    };
    let mut mb_full = std::mem::take(&mut ws.m_body);
    with_body_values(mb, ws, q, None, None, |ws, qb, _, _| {
        crba_bodies(mb, ws, qb, &mut mb_full)
    });
    // M_z = Gᵀ M G, G[b][dof[b]] = multiplier[b].
    m.fill(0.0);
    for a in 0..mb.nb {
        for b in 0..mb.nb {
            m[(c.dof[a], c.dof[b])] += c.multiplier[a] * c.multiplier[b] * mb_full[(a, b)];
        }
    }
    ws.m_body = mb_full;
}

fn crba_bodies(mb: &Multibody, ws: &mut Workspace, q: &[f64], m: &mut DMatrix<f64>) {
    set_positions(mb, ws, q);
    crba_at_positions(mb, ws, m);
}

/// CRBA with the joint transforms `ws.x` already set at the bodies' positions.
fn crba_at_positions(mb: &Multibody, ws: &mut Workspace, m: &mut DMatrix<f64>) {
    world_from_transforms(mb, ws);
    for i in 0..mb.nb {
        ws.composite[i] = mb.inertia[i].to_parent(&ws.world[i]);
        let w = &ws.world[i];
        let z = w.rot * mb.axis[i];
        ws.c[i] = if mb.prismatic[i] {
            Motion {
                w: Vector3::zeros(),
                v: z,
            }
        } else {
            Motion {
                w: z,
                v: w.pos.cross(&z),
            }
        };
    }
    for i in (0..mb.nb).rev() {
        if let Some(p) = mb.parent[i] {
            let ci = ws.composite[i];
            ws.composite[p] += ci;
        }
    }
    for i in 0..mb.nb {
        let f = ws.composite[i].mul_motion(&ws.c[i]);
        m[(i, i)] = ws.c[i].dot(&f);
        let mut j = i;
        while let Some(p) = mb.parent[j] {
            j = p;
            let mij = ws.c[j].dot(&f);
            m[(i, j)] = mij;
            m[(j, i)] = mij;
        }
    }
}

fn motion_matrix(x: &Transform) -> Matrix6<f64> {
    // Parent-to-child motion transform [[E, 0], [−E [p]×, E]], E = R^T.
    let e = x.rot.transpose();
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&e);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
    m.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(-e * skew(&x.pos)));
    m
}

fn inertia_matrix(i: &crate::spatial::Inertia) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    let hx = skew(&i.h);
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&i.io);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx.transpose());
    m.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(nalgebra::Matrix3::identity() * i.m));
    m
}

fn to6(m: &Motion) -> Vector6<f64> {
    Vector6::new(m.w.x, m.w.y, m.w.z, m.v.x, m.v.y, m.v.z)
}

fn from6(v: &Vector6<f64>) -> Motion {
    Motion {
        w: Vector3::new(v[0], v[1], v[2]),
        v: Vector3::new(v[3], v[4], v[5]),
    }
}

fn force6(f: &Force) -> Vector6<f64> {
    Vector6::new(f.n.x, f.n.y, f.n.z, f.f.x, f.f.y, f.f.z)
}

/// Forward dynamics `q̈ = M⁻¹ (τ − C q̇ − g)` (articulated-body algorithm), into `qdd`. With a
/// coupling (`<mimic>` followers, several bodies per degree of freedom) the articulated-body
/// recursion does not apply: `M_z q̈ = τ − h_z` is solved by Cholesky from CRBA and RNEA instead.
pub fn aba(
    mb: &Multibody,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) {
    if mb.coupling.is_none() {
        return aba_bodies(mb, ws, q, qd, tau, qdd);
    }
    let n = mb.n;
    let mut m = DMatrix::zeros(n, n);
    crba(mb, ws, q, &mut m);
    let mut h = vec![0.0; n];
    nonlinear_effects(mb, ws, q, qd, &mut h);
    let rhs = nalgebra::DVector::from_iterator(n, (0..n).map(|i| tau[i] - h[i]));
    let x = match m.clone().cholesky() {
        Some(ch) => ch.solve(&rhs),
        None => m
            .lu()
            .solve(&rhs)
            .unwrap_or_else(|| nalgebra::DVector::from_element(n, f64::NAN)),
    };
    qdd.copy_from_slice(x.as_slice());
}

fn aba_bodies(
    mb: &Multibody,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) {
    set_positions(mb, ws, q);
    for i in 0..mb.nb {
        let s = mb.subspace(i);
        let vj = s * qd[i];
        let vp = match mb.parent[i] {
            Some(p) => ws.v[p],
            None => Motion::zero(),
        };
        let v = ws.x[i].motion_to_child(&vp) + vj;
        ws.v[i] = v;
        ws.c[i] = v.cross_motion(&vj);
        ws.art[i] = inertia_matrix(&mb.inertia[i]);
        ws.bias[i] = force6(&v.cross_force(&mb.inertia[i].mul_motion(&v)));
    }
    for i in (0..mb.nb).rev() {
        let s = to6(&mb.subspace(i));
        let u_vec = ws.art[i] * s;
        let d = s.dot(&u_vec);
        let u = tau[i] - s.dot(&ws.bias[i]);
        ws.u_vec[i] = u_vec;
        ws.d[i] = d;
        ws.u[i] = u;
        if let Some(p) = mb.parent[i] {
            let ia = ws.art[i] - u_vec * u_vec.transpose() / d;
            let pa = ws.bias[i] + ia * to6(&ws.c[i]) + u_vec * (u / d);
            let x = motion_matrix(&ws.x[i]);
            let xt = x.transpose();
            ws.art[p] += xt * ia * x;
            ws.bias[p] += xt * pa;
        }
    }
    let a0 = to6(&base_acceleration(mb));
    for i in 0..mb.nb {
        let ap = match mb.parent[i] {
            Some(p) => to6(&ws.a[p]),
            None => a0,
        };
        let a_prime = to6(&ws.x[i].motion_to_child(&from6(&ap))) + to6(&ws.c[i]);
        let qddi = (ws.u[i] - ws.u_vec[i].dot(&a_prime)) / ws.d[i];
        qdd[i] = qddi;
        ws.a[i] = from6(&(a_prime + to6(&mb.subspace(i)) * qddi));
    }
}

/// Kinetic energy `½ Σ vᵢ·(Iᵢ vᵢ)` \[J\].
pub fn kinetic_energy(mb: &Multibody, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> f64 {
    with_body_values(mb, ws, q, Some(qd), None, |ws, qb, qdb, _| {
        kinetic_energy_bodies(mb, ws, qb, qdb)
    })
}

fn kinetic_energy_bodies(mb: &Multibody, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> f64 {
    set_positions(mb, ws, q);
    let mut e = 0.0;
    for i in 0..mb.nb {
        let vp = match mb.parent[i] {
            Some(p) => ws.v[p],
            None => Motion::zero(),
        };
        let v = ws.x[i].motion_to_child(&vp) + mb.subspace(i) * qd[i];
        ws.v[i] = v;
        e += 0.5 * v.dot(&mb.inertia[i].mul_motion(&v));
    }
    e
}

/// Potential energy `−Σ m (g · c)` over the moving bodies \[J\] (after [`forward_kinematics`]).
pub fn potential_energy(mb: &Multibody, ws: &Workspace) -> f64 {
    let mut e = 0.0;
    for i in 0..mb.nb {
        let inertia = &mb.inertia[i];
        if inertia.m > 0.0 {
            let c = ws.world[i].pos + ws.world[i].rot * (inertia.h / inertia.m);
            e -= inertia.m * mb.gravity.dot(&c);
        }
    }
    e
}

/// Centres of mass of every body in the world (3 × nb), after [`forward_kinematics`].
pub fn body_coms(mb: &Multibody, ws: &Workspace, out: &mut Matrix3xX<f64>) {
    for i in 0..mb.nb {
        let inertia = &mb.inertia[i];
        let c = ws.world[i].pos + ws.world[i].rot * (inertia.h / inertia.m.max(1e-300));
        out.set_column(i, &c);
    }
}
