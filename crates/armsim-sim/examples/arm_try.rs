use armsim_sim::arm::{experiment::*, setup::*, spec::*};
use armsim_sim::engine::*;
use std::sync::atomic::AtomicBool;
fn main() {
    let mut spec = ExperimentSpec::parse(DEFAULT_SPEC, "default").unwrap();
    if let Ok(r) = std::env::var("REPS") {
        spec.repetitions = r.parse().unwrap();
    }
    let t0 = std::time::Instant::now();
    if std::env::var("MOTOR").is_ok() {
        spec.network_input = NetworkInput::Motor;
    }
    if let Ok(z) = std::env::var("ZETA") {
        spec.damping_ratio = Some(z.parse().unwrap());
    }
    if let Ok(d) = std::env::var("DT") {
        spec.physics_dt = d.parse().unwrap();
    }
    if std::env::var("NOFF").is_ok() {
        spec.gravity_feedforward = false;
    }
    let mut arm = prepare(&spec, "default").unwrap();
    let cached = train_networks(&mut arm, Some("/tmp/armcache".as_ref())).unwrap();
    eprintln!("setup {:?} cached {:?}", t0.elapsed(), cached);
    let t0 = std::time::Instant::now();
    let runs = run_experiment(
        &arm,
        &|a: &Arm| {
            Box::new(FeatherstoneEngine::new(a.multibody.clone(), &a.home)) as Box<dyn LinkEngine>
        },
        &AtomicBool::new(false),
        &|_, _| {},
    )
    .unwrap();
    let s = summarize(&arm, &runs, t0.elapsed().as_secs_f64());
    for j in &s.joints {
        let f = |m: &str, pos: bool| {
            let v = &j.e_ss_deg[m];
            let x = if pos { &v.pos } else { &v.neg };
            x.iter()
                .map(|e| format!("{:.3}", e.unwrap_or(f64::NAN)))
                .collect::<Vec<_>>()
                .join(" ")
        };
        println!(
            "{} (x{}): none + {} | - {}",
            j.name,
            j.friction_scale,
            f("none", true),
            f("none", false)
        );
        println!("   nn + {} | - {}", f("nn", true), f("nn", false));
        println!(
            "   fz + {} | - {}",
            f("nn_fuzzy", true),
            f("nn_fuzzy", false)
        );
        println!(
            "   g + {:?}\n   g - {:?} viol {}",
            j.gain
                .pos
                .iter()
                .map(|g| format!("{g:.4}"))
                .collect::<Vec<_>>(),
            j.gain
                .neg
                .iter()
                .map(|g| format!("{g:.4}"))
                .collect::<Vec<_>>(),
            j.friction_envelope_violations
        );
    }
    println!("wall {:.1}s rtf {:.1}", s.wall_time_s, s.real_time_factor);
}
