//! Open-loop behaviour of the single-joint plants: stick-slip, integrator stability, elasticity.

use armsim_actuator::{
    DriveParams, ElasticJoint, FrictionIntegrator, FrictionModel, JointPlant, RigidJoint, Sense,
};

fn run_constant_torque<P: JointPlant>(plant: &P, torque: f64, dt: f64, seconds: f64) -> Vec<f64> {
    let mut s = plant.rest(0.0);
    let steps = (seconds / dt).round() as usize;
    let mut v = Vec::with_capacity(steps);
    for _ in 0..steps {
        plant.step(&mut s, torque, 0.0, dt);
        v.push(s.rotor_velocity);
    }
    v
}

/// From rest, |T| ≤ f_s* only creeps: the final-stick coefficient f_lim gives v = T/f_lim < θ̇_st.
#[test]
fn below_stiction_the_rotor_creeps_below_stick_velocity() {
    let plant = RigidJoint::new(DriveParams::paper()).unwrap();
    let f = plant.friction();
    for torque in [0.05, 0.12, f.stiction_torque(), -0.1, -f.stiction_torque()] {
        let v = run_constant_torque(&plant, torque, 1e-3, 2.0);
        let last = *v.last().unwrap();
        assert!(last.abs() < f.stick_velocity(), "T = {torque}: v = {last}");
        // The creep is T / f_lim to within the step's rounding.
        let flim = f.limit_coefficient(Sense::of(torque));
        assert!(
            (last - torque / flim).abs() < 1e-9 * flim.recip(),
            "T = {torque}: v = {last}"
        );
    }
}

/// Above T_at(θ̇_lim) ≈ 0.195 N·m the rotor leaves the stick-slip band and reaches the polynomial's
/// stationary speed, T = f_p + f_vp v + c_p v².
#[test]
fn above_breakaway_the_rotor_slides_at_the_polynomial_speed() {
    let plant = RigidJoint::new(DriveParams::paper()).unwrap();
    let f = *plant.friction();
    for torque in [0.25, -0.25, 0.35] {
        let v = run_constant_torque(&plant, torque, 1e-3, 3.0);
        let last = *v.last().unwrap();
        assert!(last.abs() > f.velocity_limit(), "T = {torque}: v = {last}");
        assert!(
            (f.polynomial(last) - torque).abs() < 1e-9,
            "T = {torque}: v = {last}"
        );
    }
}

/// Between f_s* and T_at(θ̇_lim) the rotor, once moving, keeps sliding on the slip trajectory at
/// v = T / slip slope, far above θ̇_st.
#[test]
fn between_stiction_and_breakaway_a_moving_rotor_keeps_sliding() {
    let plant = RigidJoint::new(DriveParams::paper()).unwrap();
    let f = *plant.friction();
    let torque = 0.18; // f_s* = 0.163 < 0.18 < 0.195
    let mut s = plant.rest(0.0);
    s.rotor_velocity = 0.5; // in motion
    for _ in 0..3000 {
        plant.step(&mut s, torque, 0.0, 1e-3);
    }
    let expected = torque / f.slip_coefficient(Sense::Pos);
    assert!(
        (s.rotor_velocity - expected).abs() < 1e-9,
        "v = {}",
        s.rotor_velocity
    );
    assert!(s.rotor_velocity > 10.0 * f.stick_velocity());
}

/// Explicit Euler on the stick coefficient is stable only for dt < 2I/f_lim (1.18e-4 s for the rigid
/// joint): above it the velocity flips sign every step and never sticks; the semi-implicit step
/// sticks at 1 ms.
#[test]
fn explicit_euler_chatters_above_two_inertia_over_flim_semi_implicit_sticks() {
    let drive = DriveParams::paper();
    let friction = FrictionModel::paper();
    let bound = 2.0 * drive.equivalent_inertia() / friction.limit_coefficient(Sense::Pos);
    assert!((bound - 1.179e-4).abs() < 1e-7);
    let mut explicit = RigidJoint::new(drive).unwrap();
    explicit.integrator = FrictionIntegrator::ExplicitEuler;
    let sticks = |plant: &RigidJoint, dt: f64| {
        let v = run_constant_torque(plant, 0.1, dt, 1.0);
        v[v.len() - 20..]
            .iter()
            .all(|x| x.abs() < friction.stick_velocity())
    };
    assert!(!sticks(&explicit, 1.5 * bound));
    assert!(!sticks(&explicit, 1e-3));
    assert!(sticks(&explicit, 0.5 * bound));
    let semi = RigidJoint::new(drive).unwrap();
    assert!(sticks(&semi, 1e-3));
}

/// A stiff elastic drive (K = 1e5) under a torque well above breakaway tracks the rigid plant:
/// the link angle differs by the static torsion T_l·n/K plus the transient, well below 1e-4 rad.
#[test]
fn stiff_elastic_drive_follows_the_rigid_plant() {
    let mut drive = DriveParams::paper();
    drive.damping_ratio = 0.05;
    let rigid = RigidJoint::new(drive).unwrap();
    let elastic = ElasticJoint::new(drive).unwrap();
    let dt = 1e-4;
    let mut a = rigid.rest(0.0);
    let mut b = elastic.rest(0.0);
    for _ in 0..20_000 {
        rigid.step(&mut a, 0.3, 0.0, dt);
        elastic.step(&mut b, 0.3, 0.0, dt);
    }
    assert!(a.link_velocity > 0.0);
    assert!(
        (a.link_angle - b.link_angle).abs() < 1e-4,
        "{} vs {}",
        a.link_angle,
        b.link_angle
    );
    assert!(elastic.natural_frequency() * dt < 0.1);
}

#[test]
fn validation_names_the_field() {
    let mut d = DriveParams::paper();
    d.rotor_inertia = -1e-3;
    assert_eq!(RigidJoint::new(d).unwrap_err().field, "drive.rotor_inertia");
    let mut d = DriveParams::paper();
    d.gear_ratio = 0.0;
    assert_eq!(ElasticJoint::new(d).unwrap_err().field, "drive.gear_ratio");
    let mut d = DriveParams::paper();
    d.friction.viscous_neg = 0.0;
    assert_eq!(
        RigidJoint::new(d).unwrap_err().field,
        "drive.friction.viscous_neg"
    );
}

#[test]
fn toml_unknown_key_is_refused() {
    let text = "gear_ratio = 100.0\nrotor_inertia = 1e-3\nlink_inertia = 50.0\nstiffness = 1e5\ntorque_limit = 0.44\nbogus = 1\n";
    let err = toml::from_str::<DriveParams>(text).unwrap_err().to_string();
    assert!(err.contains("bogus"), "{err}");
    let text = "gear_ratio = 100.0\nlink_inertia = 50.0\nstiffness = 1e5\ntorque_limit = 0.44\n";
    let err = toml::from_str::<DriveParams>(text).unwrap_err().to_string();
    assert!(err.contains("rotor_inertia"), "{err}");
}
