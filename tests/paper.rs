//! End-to-end checks of the paper reproduction (issue: one harmonic-drive joint). One run of the
//! whole scenario is shared by every test in this file.

use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;

use armsim_actuator::{FrictionModel, Sense};
use armsim_paper::{run_paper, PaperOutput, PaperScenario, PosNeg};

mod common;
use common::pin::{check_pinned, digest};

fn output() -> &'static PaperOutput {
    static OUT: OnceLock<PaperOutput> = OnceLock::new();
    OUT.get_or_init(|| {
        run_paper(
            &PaperScenario::default(),
            1,
            &AtomicBool::new(false),
            &|_, _, _| {},
        )
        .expect("the paper scenario runs")
    })
}

fn both(p: &PosNeg) -> [(f64, f64); 2] {
    // (value, sign of the move)
    [(p.pos, 1.0), (p.neg, -1.0)]
}

/// Without compensation the joint stops where the PD torque falls to the breakaway threshold:
/// e_ss = f_s*/Kp = 1.872°. During the 6 s hold it then creeps at most at f_s*/f_lim rotor rad/s,
/// i.e. 1.6e-5 link rad/s, which closes at most 1e-4 rad = 0.0056° of the error: tolerance 0.01°.
#[test]
fn no_compensation_stops_at_stiction_over_kp() {
    let sc = PaperScenario::default();
    let f = FrictionModel::paper();
    let expected = (f.stiction_torque() / sc.kp).to_degrees();
    for (e, sign) in both(&output().results.steady_state_error_deg.no_compensation) {
        assert_eq!(e.signum(), sign);
        assert!(
            (e.abs() - expected).abs() < 0.01,
            "e = {e}, expected ±{expected}"
        );
    }
}

#[test]
fn network_fits_and_cuts_the_error_tenfold() {
    let r = &output().results;
    assert!(r.nn.accuracy >= 0.97, "accuracy {}", r.nn.accuracy);
    assert!(r.nn.r2 >= 0.99, "R² {}", r.nn.r2);
    assert!(
        r.nn.dnn_dtorque_at_rest < 1.0,
        "the network is the identity at rest"
    );
    let c = &r.steady_state_error_deg;
    assert!(c.nn_nominal.pos.abs() * 10.0 <= c.no_compensation.pos.abs());
    assert!(c.nn_nominal.neg.abs() * 10.0 <= c.no_compensation.neg.abs());
}

#[test]
fn twenty_percent_more_friction_leaves_a_residual_of_the_moves_sign() {
    for (e, sign) in both(
        &output()
            .results
            .steady_state_error_deg
            .nn_friction_plus20_g1,
    ) {
        assert_eq!(e.signum(), sign, "e = {e}");
        assert!(
            e.abs() > 0.1 && e.abs() < 0.6,
            "a few tenths of a degree: {e}"
        );
    }
}

#[test]
fn fuzzy_gain_rises_settles_and_removes_the_error() {
    let r = &output().results;
    let mut finals = Vec::new();
    for trace in [&r.fuzzy.pos, &r.fuzzy.neg] {
        assert_eq!(trace.gain.len(), trace.error_deg.len() + 1);
        assert_eq!(trace.gain[0], 1.0);
        assert!(trace.error_deg.len() <= 10);
        for w in trace.gain.windows(2) {
            assert!(w[1] >= w[0], "gain not monotone: {:?}", trace.gain);
        }
        let n = trace.gain.len();
        assert!(
            (trace.gain[n - 1] - trace.gain[n - 2]).abs() < 1e-3,
            "{:?}",
            trace.gain
        );
        let e = *trace.error_deg.last().unwrap();
        assert!(e.abs() <= 0.06, "final e_ss {e}");
        let g = trace.gain[n - 1];
        assert!((1.05..=1.25).contains(&g), "final gain {g}");
        finals.push(g);
    }
    assert!((finals[0] - finals[1]).abs() <= 0.02, "{finals:?}");
    let c = &r.steady_state_error_deg.fuzzy_final;
    assert_eq!(c.pos, *r.fuzzy.pos.error_deg.last().unwrap());
    assert_eq!(c.neg, *r.fuzzy.neg.error_deg.last().unwrap());
}

#[test]
fn fixed_gain_sweep_is_monotone_and_crosses_zero_inside_the_table() {
    let r = &output().results;
    let inside: Vec<_> = r
        .gain_sweep
        .iter()
        .filter(|p| (0.9..=1.25 + 1e-12).contains(&p.g))
        .collect();
    assert!(inside.len() >= 5);
    for w in inside.windows(2) {
        assert!(w[1].pos < w[0].pos, "+ sense not falling at g = {}", w[1].g);
        assert!(w[1].neg > w[0].neg, "− sense not rising at g = {}", w[1].g);
    }
    for (g, name) in [
        (r.zero_error_gain.pos, "pos"),
        (r.zero_error_gain.neg, "neg"),
    ] {
        assert!((1.05..=1.25).contains(&g), "zero-error gain {name} = {g}");
    }
    // The crossing really is in the sweep: signs at the ends differ.
    assert!(inside.first().unwrap().pos > 0.0 && inside.last().unwrap().pos < 0.0);
    assert!(inside.first().unwrap().neg < 0.0 && inside.last().unwrap().neg > 0.0);
}

#[test]
fn elastic_drive_reproduces_the_rigid_results() {
    let r = &output().results;
    let (a, b) = (
        &r.steady_state_error_deg,
        &r.elastic_k1e5.steady_state_error_deg,
    );
    for (x, y, name) in [
        (a.no_compensation, b.no_compensation, "none"),
        (a.nn_friction_plus20_g1, b.nn_friction_plus20_g1, "+20%"),
        (a.fuzzy_final, b.fuzzy_final, "fuzzy"),
        (a.nn_nominal, b.nn_nominal, "nn"),
    ] {
        assert!(
            (x.pos - y.pos).abs() <= 0.02,
            "{name} pos: {} vs {}",
            x.pos,
            y.pos
        );
        assert!(
            (x.neg - y.neg).abs() <= 0.02,
            "{name} neg: {} vs {}",
            x.neg,
            y.neg
        );
    }
    assert!(b.nn_nominal.pos.abs() * 10.0 <= b.no_compensation.pos.abs());
    assert!(b.nn_nominal.neg.abs() * 10.0 <= b.no_compensation.neg.abs());
    let last = |v: &Vec<f64>| *v.last().unwrap();
    assert!((last(&r.fuzzy.pos.gain) - last(&r.elastic_k1e5.fuzzy.pos.gain)).abs() <= 0.01);
    assert!((last(&r.fuzzy.neg.gain) - last(&r.elastic_k1e5.fuzzy.neg.gain)).abs() <= 0.01);
}

/// The measured limit of explicit Euler is the stability bound 2I/f_lim of the final-stick
/// coefficient (the negative sense's f_lim is 2% smaller, so the bound lies between the two).
#[test]
fn explicit_euler_limit_matches_two_inertia_over_flim() {
    let r = &output().results;
    let d = PaperScenario::default().drive;
    let f = FrictionModel::paper();
    let lo = 2.0 * d.equivalent_inertia() / f.limit_coefficient(Sense::Pos);
    let hi = 2.0 * d.equivalent_inertia() / f.limit_coefficient(Sense::Neg);
    let dt = r.numerics.explicit_euler_max_sticking_dt;
    assert!(dt > 0.9 * lo && dt < 1.1 * hi, "{dt} vs [{lo}, {hi}]");
    assert!(armsim_paper::explicit_euler_sticks(&d, 0.9 * lo).unwrap());
    assert!(!armsim_paper::explicit_euler_sticks(&d, 1e-3).unwrap());
    assert_eq!(r.numerics.semi_implicit_dt, 1e-3);
}

#[test]
fn results_json_has_exactly_the_schema() {
    let v = serde_json::to_value(&output().results).unwrap();
    let keys = |v: &serde_json::Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(
        keys(&v),
        [
            "beyond_fit_samples",
            "elastic_k1e5",
            "friction",
            "fuzzy",
            "gain_sweep",
            "nn",
            "numerics",
            "steady_state_error_deg",
            "zero_error_gain"
        ]
    );
    assert_eq!(
        keys(&v["nn"]),
        [
            "accuracy",
            "dnn_dtorque_at_rest",
            "patterns",
            "r2",
            "rmse_nm"
        ]
    );
    assert_eq!(
        keys(&v["steady_state_error_deg"]),
        [
            "fuzzy_final",
            "nn_friction_plus20_g1",
            "nn_nominal",
            "no_compensation"
        ]
    );
    assert_eq!(
        keys(&v["elastic_k1e5"]),
        ["fuzzy", "steady_state_error_deg"]
    );
    assert_eq!(keys(&v["fuzzy"]["pos"]), ["error_deg", "gain"]);
    assert_eq!(keys(&v["gain_sweep"][0]), ["g", "neg", "pos"]);
}

/// `armsim paper --seed 1`'s numbers are pinned (tests/common/pin.rs says how to refresh them):
/// every value of results.json, the network's weights, and a digest of every recorded series.
#[test]
fn pinned_paper_results() {
    let out = output();
    let series = digest(out.series.iter().flat_map(|c| {
        c.samples.iter().flat_map(|s| {
            [
                s.t,
                s.reference,
                s.link_angle,
                s.error,
                s.rotor_velocity,
                s.motor_torque,
                s.control_torque,
                s.estimated_friction,
                s.friction,
                s.gain,
                f64::from(s.branch.code()),
            ]
        })
    }));
    let v = serde_json::json!({
        "results": out.results,
        "network": out.weights.network,
        "series_digest": series,
        "series": out.series.len(),
    });
    check_pinned("paper_seed1", &v, &[]);
}

/// The report's sentences come from the run: with another actuator (friction and torque limit ×1.3,
/// fewer epochs),
/// report.md states that run's f_s*, sliding friction, network figures and fit counter, and none of
/// the default drive's.
#[test]
fn the_report_states_the_numbers_of_its_own_run() {
    let mut scenario = PaperScenario::default();
    scenario.drive.friction = scenario.drive.friction.scaled(1.3);
    scenario.drive.torque_limit = 0.44 * 1.3; // the sizing rule for friction ×1.3
    scenario.training.epochs = 40;
    scenario.sweep_gains = vec![1.0, 1.2, 1.4];
    let out = run_paper(&scenario, 3, &AtomicBool::new(false), &|_, _, _| {}).unwrap();
    let md = armsim_paper::report::report_markdown(&out, &scenario, 3, 1.0);
    let friction = FrictionModel::new(scenario.drive.friction).unwrap();
    let fs = friction.stiction_torque();
    let sliding = friction.polynomial(scenario.drive.friction.velocity_limit);
    for needle in [
        format!("f_s* = {fs:.3} N·m"),
        format!("{sliding:.3} N·m"),
        format!("∂NN/∂T = {:.3}", out.results.nn.dnn_dtorque_at_rest),
        format!("{:.4}** (paper: 98%)", out.results.nn.accuracy),
        format!(
            "beyond it in {} physics steps",
            out.results.beyond_fit_samples
        ),
    ] {
        assert!(md.contains(&needle), "report lacks `{needle}`:\n{md}");
    }
    // The default drive's figures must not leak into another drive's report.
    let default_fs = FrictionModel::paper().stiction_torque();
    assert!(!md.contains(&format!("f_s* = {default_fs:.3} N·m")), "{md}");
    assert!(!md.contains("0.195 N·m"), "{md}");
}
