//! When a hold settles under Eq. 12 (docs/model.md, "When a hold settles"), on the paper's single
//! rigid joint with its trained 2-4-1 network.
//!
//! At rest the friction is the stick reaction and the network's estimate follows the torque that
//! loads the drive with slope `d = ∂NN/∂T`, so Eq. 12 is `T(k+1) = T_c + g·d·T(k)`: a contraction
//! for `g·d < 1`, a walk out to breakaway for `g·d > 1`. While the rotor slides near the reference,
//! a compensation above the friction in the direction of motion feeds the motion. The hold settles
//! when neither happens: for a gain below the derived boundary `g* = min(1/d, min_v f(v)/NN(0, v))`,
//! and hunts above it; the settling law (the rest bound and the hold rule) settles above it too.

use armsim_actuator::{FrictionModel, JointPlant, RigidJoint};
use armsim_control::{
    train_network, Compensator, FrictionNet, NetworkInput, OperatingRange, ReferencePhase,
    RestBound, TorqueBounds,
};
use armsim_sim::paper::PaperScenario;

struct Hold {
    reversals: u32,
    stuck_at_end: bool,
    e_ss_deg: f64,
}

fn network(sc: &PaperScenario) -> FrictionNet {
    let (w, _) = train_network(
        &sc.drive,
        &sc.pd(),
        &sc.training,
        &sc.patterns,
        &OperatingRange::paper(),
        1,
        |_| true,
    )
    .expect("the paper's network trains");
    w.network
}

/// The 0 -> 2° move and its 6 s hold at gain `g`; `settling` applies the rest bound and the hold rule.
fn hold(sc: &PaperScenario, net: &FrictionNet, g: f64, settling: Option<f64>) -> Hold {
    let plant = RigidJoint::new(sc.drive).unwrap();
    let friction = FrictionModel::new(sc.drive.friction).unwrap();
    let stick = friction.stick_velocity();
    let traj = sc.trajectory(armsim_actuator::Sense::Pos);
    let pd = sc.pd();
    let bounds = TorqueBounds {
        torque_limit: sc.drive.torque_limit,
        friction_envelope: f64::INFINITY,
        rest: settling.map(|loop_gain| RestBound {
            loop_gain,
            speed: 2.0 * friction.velocity_limit(),
        }),
    };
    let dt = sc.control_period;
    let steps = (traj.total_time() / dt).round() as usize;
    let motion_end = traj.rest + traj.duration;
    let late = motion_end + 0.5 * traj.hold;
    let window = traj.total_time() - 0.2;
    let mut st = plant.rest(0.0);
    let mut comp = Compensator::default();
    let (mut reversals, mut last, mut stuck, mut sum, mut n) = (0, 0i8, true, 0.0, 0usize);
    for k in 0..steps {
        let t = k as f64 * dt;
        let r = traj.sample(t);
        let e = r.position - st.link_angle;
        let control = pd.torque(e, r.velocity - st.link_velocity);
        let phase = if settling.is_some() && t >= motion_end {
            ReferencePhase::Holding
        } else {
            ReferencePhase::Moving
        };
        let applied = comp.motor_torque;
        let next = comp.next_motor_torque(
            Some(net),
            g,
            control,
            st.rotor_velocity,
            0.0,
            NetworkInput::Resulting,
            &bounds,
            phase,
        );
        plant.step(&mut st, applied, 0.0, dt);
        comp.motor_torque = next;
        let v = st.rotor_velocity;
        if t >= late && v.abs() > stick {
            let s = if v > 0.0 { 1 } else { -1 };
            if last != 0 && s != last {
                reversals += 1;
            }
            last = s;
        }
        if t >= window {
            stuck &= v.abs() <= stick;
            sum += traj.end - st.link_angle;
            n += 1;
        }
    }
    Hold {
        reversals,
        stuck_at_end: stuck,
        e_ss_deg: (sum / n as f64).to_degrees(),
    }
}

/// The boundary on the paper's single joint (docs/model.md, "When a hold settles"). With the
/// network's at-rest slope `d` and its largest ratio to the friction over the sliding speeds
/// `c = max_v NN(0, v)/f(v)` (v from θ̇_lim to θ̇_lim + 2 rad/s), a hold under the paper's law settles
/// when the far-side stop of an over-compensated slide, `κ (g·c − 1)·T_at(θ̇_lim)/Kp` with κ between
/// 1 (a stop at the offset) and 2 (an undamped swing past it), lies inside the stick band at rest,
/// `(1 − g·d)·f_s*/Kp`; that is, below
/// `g_c(κ) = (f_s* + κ T_lim)/(κ c T_lim + d f_s*)`. Below `g_c(2)` the hold settles, above
/// `g_c(1)` it does not, and above `1/d` the rest loop itself walks out. The settling law settles
/// above the boundary too, at least ten times closer to the reference than PD alone stops.
#[test]
fn the_derived_boundary_separates_settling_from_hunting() {
    let sc = PaperScenario::default();
    let net = network(&sc);
    let friction = FrictionModel::new(sc.drive.friction).unwrap();
    let d = net.torque_derivative(0.0, 0.0);
    let c = (0..=40)
        .map(|i| friction.velocity_limit() + i as f64 * 0.05)
        .map(|v| net.predict(0.0, v) / friction.sliding(v))
        .fold(0.0, f64::max);
    let fs = friction.stiction_torque();
    let t_lim = friction.sliding(friction.velocity_limit());
    let g_c = |kappa: f64| (fs + kappa * t_lim) / (kappa * c * t_lim + d * fs);
    let (low, high) = (g_c(2.0), g_c(1.0));
    assert!(
        d > 0.0 && d < 1.0 && low < high && high < 1.0 / d,
        "d {d}, c {c}, [{low}, {high}]"
    );
    let pd_alone = (fs / sc.kp).to_degrees();

    let settles = hold(&sc, &net, 0.95 * low, None);
    assert!(
        settles.stuck_at_end && settles.e_ss_deg.abs() < 0.5 * pd_alone,
        "g = {} below the boundary [{low:.3}, {high:.3}]: stuck {}, e_ss {}°",
        0.95 * low,
        settles.stuck_at_end,
        settles.e_ss_deg
    );
    for g in [1.05 * high, 1.1 / d] {
        let paper = hold(&sc, &net, g, None);
        assert!(
            !paper.stuck_at_end,
            "g = {g} above the boundary [{low:.3}, {high:.3}] (1/d = {:.3}) settled at {}° \
             ({} reversals)",
            1.0 / d,
            paper.e_ss_deg,
            paper.reversals
        );
        let settling = hold(&sc, &net, g, Some(0.98));
        assert!(
            settling.stuck_at_end && settling.e_ss_deg.abs() < 0.1 * pd_alone,
            "g = {g} with the settling law: stuck {}, e_ss {}° (PD alone {pd_alone}°)",
            settling.stuck_at_end,
            settling.e_ss_deg
        );
    }
}
