//! The 2-4-1 network: gradients, training on a known function, determinism and JSON round trip.

use armsim_control::{accuracy, train, FrictionNet, NetScaling, NetShape, Pattern, TrainConfig};

fn net() -> FrictionNet {
    FrictionNet::initial(
        NetScaling::<f64> {
            torque: 0.44,
            velocity: 2.0,
            friction: 0.4,
            velocity_knee: None,
            torque_gate: None,
        },
        3,
    )
}

/// ∂NN/∂T against a central difference; the truncation error is O(h²·|f'''|) ≈ 1e-10 at h = 1e-5.
#[test]
fn torque_derivative_matches_finite_differences() {
    let n = net();
    for (t, v) in [(0.0, 0.0), (0.2, 0.5), (-0.3, -1.0)] {
        let h = 1e-5;
        let fd = (n.predict(t + h, v) - n.predict(t - h, v)) / (2.0 * h);
        assert!((fd - n.torque_derivative(t, v)).abs() < 1e-8);
    }
}

/// A smooth friction-like target that the net can represent: tanh steps in velocity plus viscous.
fn target(v: f64) -> f64 {
    0.17 * (v / 0.3).tanh() + 0.1 * v
}

fn patterns() -> Vec<Pattern> {
    (0..2000)
        .map(|i| {
            let v = -2.0 + 4.0 * i as f64 / 1999.0;
            let t = 0.44 * ((i * 7919) % 2000) as f64 / 1999.0 - 0.22;
            Pattern {
                torque: t,
                rotor_velocity: v,
                friction: target(v),
            }
        })
        .collect()
}

#[test]
fn backprop_with_momentum_learns_a_velocity_function() {
    let p = patterns();
    let cfg = TrainConfig {
        epochs: 200,
        ..TrainConfig::default()
    };
    let n = train(&p, &cfg, &NetShape::paper(), |_| true);
    let a = accuracy(&n, &p);
    assert!(a.accuracy > 0.97, "{a:?}");
    assert!(a.r2 > 0.99, "{a:?}");
    // The target ignores the torque input, so should the network, nearly.
    assert!(n.torque_derivative(0.0, 0.5).abs() < 0.2);
}

#[test]
fn training_is_deterministic_and_seeded() {
    let p = patterns();
    let cfg = TrainConfig {
        epochs: 5,
        ..TrainConfig::default()
    };
    let a = train(&p, &cfg, &NetShape::paper(), |_| true);
    let b = train(&p, &cfg, &NetShape::paper(), |_| true);
    assert_eq!(a, b);
    let c = train(
        &p,
        &TrainConfig { seed: 2, ..cfg },
        &NetShape::paper(),
        |_| true,
    );
    assert_ne!(a, c);
}

#[test]
fn weights_round_trip_through_json_bit_for_bit() {
    let n = net();
    let text = serde_json::to_string(&n).unwrap();
    let back: FrictionNet = serde_json::from_str(&text).unwrap();
    assert_eq!(n, back);
}

/// The compressive velocity map: odd, strictly increasing, ±1 at ±scale, linear below the knee
/// (slope `1/(k·asinh(V/k))` at 0 to 1e-9 relative), and it gives each decade from creep (1e-3 rad/s)
/// to 300 rad/s at least a tenth of the input range where the linear map gives creep 3e-6.
#[test]
fn the_compressive_velocity_map_spreads_the_decades() {
    let (k, scale) = (1.75e-3, 300.0);
    let s = NetScaling::<f64> {
        torque: 1.0,
        velocity: scale,
        friction: 1.0,
        velocity_knee: Some(k),
        torque_gate: None,
    };
    assert!((s.velocity_input(scale) - 1.0).abs() < 1e-12);
    assert!((s.velocity_input(-scale) + 1.0).abs() < 1e-12);
    let mut last = -1.0 - 1e-12;
    for i in 0..=20_000 {
        let v = -scale + 2.0 * scale * i as f64 / 20_000.0;
        let x = s.velocity_input(v);
        assert!(x > last, "not increasing at {v}");
        assert!((x + s.velocity_input(-v)).abs() < 1e-12, "not odd at {v}");
        last = x;
    }
    let h = 1e-9;
    let slope = s.velocity_input(h) / h;
    let expected = 1.0 / (k * (scale / k).asinh());
    assert!((slope / expected - 1.0).abs() < 1e-9);
    let decades = [1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0];
    for w in decades.windows(2) {
        let room = s.velocity_input(w[1]) - s.velocity_input(w[0]);
        assert!(room > 0.1, "{} to {} rad/s: {room}", w[0], w[1]);
    }
    let linear = NetScaling::<f64> {
        velocity_knee: None,
        torque_gate: None,
        ..s
    };
    assert!(linear.velocity_input(1e-3) < 4e-6);
}

/// A network trained on another friction law records it, and its weights round-trip with it; the
/// Gomes-Rosa weights leave the law out, so that every weights file written before reads the same.
/// The patterns' stick samples on the Stribeck law are the torque itself, below its static level.
#[test]
fn weights_record_the_law_their_patterns_were_simulated_on() {
    use armsim_actuator::{DriveParams, FrictionLaw, FrictionLawKind, LugreParams, StribeckParams};
    use armsim_control::{
        all_patterns, generate_patterns_on, train_network_on, OperatingRange, PatternProtocol,
        PdGains, TrainedWeights,
    };
    let drive = DriveParams::paper();
    let pd = PdGains::for_drive(5.0, None, &drive);
    let protocol = PatternProtocol {
        random_sequences: 1,
        random_steps: 20,
        ..PatternProtocol::default()
    };
    let training = TrainConfig {
        epochs: 2,
        ..TrainConfig::default()
    };
    let range = OperatingRange::paper();
    let stribeck = StribeckParams::default();
    let law = FrictionLaw::new(FrictionLawKind::Stribeck, stribeck, LugreParams::default());
    let (w, _) =
        train_network_on(&drive, &law, &pd, &training, &protocol, &range, 7, |_| true).unwrap();
    assert_eq!(w.friction_law, law);
    let text = w.to_json();
    assert!(text.contains("\"friction_law\""));
    let back = TrainedWeights::from_json(&text, std::path::Path::new("w.json")).unwrap();
    assert_eq!(back, w);
    let paper = FrictionLaw::default();
    let (g, _) = train_network_on(&drive, &paper, &pd, &training, &protocol, &range, 7, |_| {
        true
    })
    .unwrap();
    assert!(!g.to_json().contains("friction_law"));
    assert_ne!(g.network, w.network, "the two laws' patterns differ");
    let sets = generate_patterns_on(&drive, &law, &pd, &protocol, &range, 7).unwrap();
    let stuck: Vec<_> = all_patterns(&sets)
        .into_iter()
        .filter(|p| p.rotor_velocity == 0.0 && p.torque.abs() < stribeck.static_friction)
        .collect();
    assert!(!stuck.is_empty());
    for p in stuck {
        assert_eq!(p.friction, p.torque, "{p:?}");
    }
}
