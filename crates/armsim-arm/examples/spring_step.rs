//! One step of each engine from a moving, twisted state with the drive springs on, at the default
//! cycle's home: (q̇⁺ − q̇)/dt per joint on both engines at 1, 0.1 and 0.01 ms.
//! `cargo run --release -p armsim-arm --example spring_step`; `QD=v1,...,v6` sets q̇ (default the
//! base at 1.4 rad/s, others 0.5), `TW=t1,...,t6` the rotor targets' lead over q (default 0.5 mrad
//! each), `NOG=1` turns gravity off. It showed rapier's sub-stepping (README, "Engines").
use armsim_arm::engine::*;
use armsim_arm::{setup::*, spec::*};
fn main() {
    let mut spec = ExperimentSpec::parse(DEFAULT_SPEC, "default").unwrap();
    if std::env::var("NOG").is_ok() {
        spec.gravity = [0.0; 3];
    }
    let arm = prepare(&spec, "d").unwrap();
    let q0 = arm.home.clone();
    let qd0: Vec<f64> = std::env::var("QD")
        .map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or(vec![1.4, 0.5, -0.5, 0.5, 0.0, 0.5]);
    // Rotor targets ahead of the links by a twist of 0.5 mrad, moving with them.
    let twist: Vec<f64> = std::env::var("TW")
        .map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or(vec![5e-4; 6]);
    let tq: Vec<f64> = q0.iter().zip(&twist).map(|(q, t)| q + t).collect();
    let tqd = qd0.to_vec();
    for dt in [1e-3, 1e-4, 1e-5] {
        let mut f = FeatherstoneEngine::new(arm.multibody.clone(), &q0);
        f.set_state(&q0, &qd0);
        f.step(&arm.springs, &tq, &tqd, dt);
        let mut r = RapierEngine::new(&arm.model, spec.gravity, &arm.springs, &q0, false).unwrap();
        r.set_state(&q0, &qd0);
        r.step(&arm.springs, &tq, &tqd, dt);
        let acc = |e: &dyn LinkEngine| -> Vec<f64> {
            e.qd().iter().zip(&qd0).map(|(a, b)| (a - b) / dt).collect()
        };
        let (a, b) = (acc(&f), acc(&r));
        println!("dt {dt:e}");
        for j in 0..6 {
            println!(
                "  joint {j}: featherstone {:+.5e}  rapier {:+.5e}  diff {:+.3e}",
                a[j],
                b[j],
                b[j] - a[j]
            );
        }
    }
}
