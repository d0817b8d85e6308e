//! Trajectory and e_ss differences between the rapier and Featherstone engines on the default
//! experiment (one nn repetition) at four physics steps: `cargo run --release -p armsim-arm --example engine_convergence`.
use armsim_arm::engine::*;
use armsim_arm::{run::*, setup::*, spec::*};
fn main() {
    let mut spec = ExperimentSpec::parse(SMALL_MOVES_SPEC, "default").unwrap();
    for dt in [1e-3, 5e-4, 2.5e-4, 1e-4] {
        spec.physics_dt = dt;
        let mut arm = prepare(&spec, "d").unwrap();
        train_networks(
            &mut arm,
            Some(std::path::Path::new(&format!(
                "{}/.cache/armsim",
                std::env::var("HOME").unwrap()
            ))),
        )
        .unwrap();
        let n = 6;
        let t0 = std::time::Instant::now();
        let mut f = FeatherstoneEngine::new(arm.multibody.clone(), &arm.home);
        let a = run_repetition(
            &arm,
            &mut f,
            armsim_control::CompensationMode::Nn,
            &vec![[1.0; 2]; n],
            1,
        )
        .unwrap();
        let tf = t0.elapsed();
        let t0 = std::time::Instant::now();
        let mut r =
            RapierEngine::new(&arm.model, spec.gravity, &arm.springs, &arm.home, false).unwrap();
        let b = run_repetition(
            &arm,
            &mut r,
            armsim_control::CompensationMode::Nn,
            &vec![[1.0; 2]; n],
            1,
        )
        .unwrap();
        let tr = t0.elapsed();
        let mut maxdq = vec![0.0f64; n];
        for ((_, ra), (_, rb)) in a.samples.iter().zip(&b.samples) {
            for j in 0..n {
                maxdq[j] = maxdq[j].max((ra[j].q - rb[j].q).abs().to_degrees());
            }
        }
        let dess: Vec<String> = (0..n)
            .map(|j| {
                format!(
                    "{:.4}/{:.4}",
                    (a.steady_state_error[j][0].unwrap() - b.steady_state_error[j][0].unwrap())
                        .to_degrees()
                        .abs(),
                    (a.steady_state_error[j][1].unwrap() - b.steady_state_error[j][1].unwrap())
                        .to_degrees()
                        .abs()
                )
            })
            .collect();
        println!(
            "dt {dt}: max|dq| deg {:?}\n   d e_ss {:?}  time F {:?} R {:?}",
            maxdq.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>(),
            dess,
            tf,
            tr
        );
    }
}
