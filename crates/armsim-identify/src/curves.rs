//! A drive's model curves, as `armsim drive` draws them and the drive chapter shows them (issue 29):
//! the link torque against the twist under a slow sinusoid (the three segments, the hysteresis loop,
//! the lost motion's dead zone), the kinematic error over a rotor turn, the friction against the
//! rotor speed per law, and LuGre's frictional lag under a sinusoidal speed.

use std::path::Path;

use armsim_actuator::{Compliance, PlantFriction};
use armsim_plot::{draw_png, Panel, PlotError, Series};

/// The sampled curves of one drive.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveCurves {
    /// `(twist [rad], link torque [N·m])` over the second of two periods of a slow sinusoidal twist.
    pub twist_torque: Vec<(f64, f64)>,
    /// The same near zero torque: a slow sinusoid of `zoom` \[rad\], where the hysteresis loop and
    /// the dead zone show.
    pub twist_torque_zoom: Vec<(f64, f64)>,
    /// `(twist, K·twist)`: the linear spring, for comparison.
    pub linear: Vec<(f64, f64)>,
    /// `(rotor angle [rad], kinematic error [rad])` over one rotor turn.
    pub kinematic_error: Vec<(f64, f64)>,
    /// `(rotor speed [rad/s], steady friction [N·m])` per law: Gomes-Rosa, Stribeck (LuGre's steady
    /// state is the same curve).
    pub friction: [(&'static str, Vec<(f64, f64)>); 2],
    /// `(rotor speed, LuGre's friction)` over the second period of a sinusoidal speed about zero:
    /// the frictional lag.
    pub lugre_lag: Vec<(f64, f64)>,
}

/// The link torque over the second of two periods of a slow sinusoidal twist of `amplitude`.
fn twist_sweep(compliance: &Compliance, amplitude: f64) -> Vec<(f64, f64)> {
    let samples = 4000;
    let mut out = Vec::with_capacity(samples + 1);
    let (mut h, mut last) = (0.0, 0.0);
    for k in 0..=2 * samples {
        let twist = amplitude * (std::f64::consts::TAU * k as f64 / samples as f64).sin();
        (h, last) = compliance.advance_hysteresis(h, last, twist);
        if k >= samples {
            out.push((twist, compliance.static_torque(h, twist)));
        }
    }
    out
}

/// Samples `compliance` over a twist amplitude `amplitude` \[rad\] (and a zoom about zero torque)
/// and `friction` up to `max_speed` \[rad/s\]; `linear_stiffness` is the drive's `K`.
pub fn sample(
    compliance: &Compliance,
    linear_stiffness: f64,
    amplitude: f64,
    friction: &PlantFriction,
    max_speed: f64,
) -> DriveCurves {
    let twist_torque = twist_sweep(compliance, amplitude);
    let small = 3.0 * (compliance.params.hysteresis + compliance.params.lost_motion);
    let zoom = if small > 0.0 { small } else { amplitude / 20.0 };
    let twist_torque_zoom = twist_sweep(compliance, zoom);
    let linear = vec![
        (-amplitude, -linear_stiffness * amplitude),
        (amplitude, linear_stiffness * amplitude),
    ];
    let kinematic_error = (0..=720)
        .map(|k| {
            let theta = std::f64::consts::TAU * k as f64 / 720.0;
            (theta, compliance.kinematic_error(theta).0)
        })
        .collect();
    let speeds: Vec<f64> = (-400..=400)
        .map(|k| max_speed * k as f64 / 400.0)
        .filter(|v| *v != 0.0)
        .collect();
    let curve = |f: &dyn Fn(f64) -> f64| speeds.iter().map(|&v| (v, f(v))).collect();
    let friction_curves = [
        (
            "Gomes-Rosa (paper)",
            curve(&|v| friction.gomes_rosa.sliding(v)),
        ),
        (
            "Stribeck; LuGre's steady state",
            curve(&|v| friction.stribeck.sliding(v)),
        ),
    ];
    // LuGre at a prescribed speed v(t) = V sin(2π f t), 2 Hz, V = 4 Stribeck speeds.
    let lugre = &friction.lugre;
    let (dt, period) = (1e-5, 0.5);
    let amplitude_speed = 4.0 * lugre.curve.stribeck_velocity;
    let steps = (period / dt) as usize;
    let mut z = 0.0;
    let mut lugre_lag = Vec::new();
    for k in 0..2 * steps {
        let v = amplitude_speed * (std::f64::consts::TAU * k as f64 / steps as f64).sin();
        let (next, force) = lugre.at_velocity(z, v, dt);
        z = next;
        if k >= steps && k % 20 == 0 {
            lugre_lag.push((v, force));
        }
    }
    DriveCurves {
        twist_torque,
        twist_torque_zoom,
        linear,
        kinematic_error,
        friction: friction_curves,
        lugre_lag,
    }
}

/// Draws the curves of joint `joint` into `path` (PNG, five panels).
pub fn draw(curves: &DriveCurves, joint: &str, path: &Path) -> Result<(), PlotError> {
    let twist = Panel::new(
        format!("{joint}: link torque against twist (slow sinusoid)"),
        "twist θ_r/n + e_k − θ_s [rad]",
        "τ_s [N·m]",
    )
    .with(Series::line("linear K", curves.linear.clone(), 1))
    .with(Series::line(
        "the drive (segments, hysteresis, lost motion)",
        curves.twist_torque.clone(),
        0,
    ));
    let zoom_reach = curves
        .twist_torque_zoom
        .iter()
        .fold(0.0f64, |m, p| m.max(p.0.abs()));
    let slope = curves.linear[1].1 / curves.linear[1].0;
    let zoom = Panel::new(
        format!("{joint}: the same near zero torque (the hysteresis loop, the dead zone)"),
        "twist [rad]",
        "τ_s [N·m]",
    )
    .with(Series::line(
        "linear K",
        vec![
            (-zoom_reach, -slope * zoom_reach),
            (zoom_reach, slope * zoom_reach),
        ],
        1,
    ))
    .with(Series::line(
        "the drive",
        curves.twist_torque_zoom.clone(),
        0,
    ));
    let kinematic = Panel::new(
        format!("{joint}: kinematic error over a rotor turn"),
        "rotor angle θ_r [rad]",
        "e_k [rad]",
    )
    .with(Series::line("e_k", curves.kinematic_error.clone(), 0));
    let mut friction = Panel::new(
        format!("{joint}: steady friction against rotor speed"),
        "rotor speed θ̇_r [rad/s]",
        "T_at [N·m]",
    );
    for (k, (name, points)) in curves.friction.iter().enumerate() {
        friction = friction.with(Series::line(*name, points.clone(), k));
    }
    let lag = Panel::new(
        format!("{joint}: LuGre's frictional lag, speed a 2 Hz sine"),
        "rotor speed θ̇_r [rad/s]",
        "T_at [N·m]",
    )
    .with(Series::line("LuGre", curves.lugre_lag.clone(), 2));
    draw_png(path, 900, 360, &[twist, zoom, kinematic, friction, lag])
}
