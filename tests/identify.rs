//! Identification from bench logs (issue 15): round trips through the synthesized bench (the paper's
//! drive, ×1.3 friction, asymmetric senses), standard errors that are what they say over seeds, the
//! logs that cannot give a stick-slip band, the log reader's errors, the dynamic method, and the
//! identified actuator's paper results against the true one's.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use armsim_actuator::{DriveParams, FrictionModel, FrictionParams, Sense};
use armsim_identify::dynamic::fit_dynamic;
use armsim_identify::fit::{identify_law, Identified};
use armsim_identify::log::BenchLog;
use armsim_identify::output::actuator_toml;
use armsim_identify::plateaus::plateaus;
use armsim_identify::synthesize::{synthesize, Bench};
use armsim_model::ActuatorFile;
use armsim_paper::{run_paper, PaperScenario};

fn identify(log: &BenchLog) -> Result<Identified, String> {
    let p = plateaus(log, None);
    identify_law(Path::new("bench.csv"), &p, &FrictionParams::paper()).map_err(|e| e.to_string())
}

fn drive(friction: FrictionParams) -> DriveParams {
    DriveParams {
        friction,
        ..DriveParams::paper()
    }
}

/// The default bench's log of a drive with friction `truth`, noise seeded with `seed`.
fn bench_log(truth: FrictionParams, seed: u64) -> BenchLog {
    synthesize(
        &drive(truth),
        &Bench {
            seed,
            ..Bench::default()
        },
    )
    .unwrap()
}

fn asymmetric() -> FrictionParams {
    FrictionParams {
        dry_neg: -0.16,
        viscous_neg: 0.30,
        quadratic_neg: 0.07,
        ..FrictionParams::paper()
    }
}

/// Each coefficient's error in standard errors, "+" then "−", f, f_v, c.
fn z_scores(truth: &FrictionParams, id: &Identified) -> Vec<f64> {
    let model = FrictionModel::new(*truth).unwrap();
    let mut z = Vec::new();
    for (sense, fit) in [(Sense::Pos, &id.pos), (Sense::Neg, &id.neg)] {
        let (f, fv, c) = model.coefficients(sense);
        for (k, want) in [f, fv, c].into_iter().enumerate() {
            let got = [fit.dry, fit.viscous, fit.quadratic][k];
            z.push((got - want) / fit.se[k]);
        }
    }
    z
}

/// The round trip of the issue. The bench: a 4096-count encoder (the velocity differenced over
/// 10 ms; the plateau means from the angle), 1% torque noise on the logged torque, the default
/// protocol (fine levels across the breakaway and the end of the band). Every coefficient comes back
/// within 3 of its reported standard errors (the calibration test below measures their spread),
/// f_s* and θ̇_lim within 5%.
fn round_trip(truth: FrictionParams, seed: u64) {
    let log = bench_log(truth, seed);
    let id = identify(&log).unwrap();
    for (k, z) in z_scores(&truth, &id).iter().enumerate() {
        assert!(
            z.abs() <= 3.0,
            "coefficient {k}: {z:.2} standard errors off"
        );
    }
    let model = FrictionModel::new(truth).unwrap();
    let got = FrictionModel::new(id.params).unwrap();
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(
        rel(got.stiction_torque(), model.stiction_torque()) < 0.05,
        "f_s* {} against {}",
        got.stiction_torque(),
        model.stiction_torque()
    );
    assert!(
        rel(got.velocity_limit(), model.velocity_limit()) < 0.05,
        "θ̇_lim {} against {}",
        got.velocity_limit(),
        model.velocity_limit()
    );
}

#[test]
fn the_papers_drive_comes_back_from_its_bench() {
    round_trip(FrictionParams::paper(), 1);
}

#[test]
fn a_drive_with_more_friction_comes_back() {
    round_trip(FrictionParams::paper().scaled(1.3), 2);
}

#[test]
fn asymmetric_senses_come_back() {
    round_trip(asymmetric(), 3);
}

/// The reported standard errors are what they say: over 8 seeded benches of the paper's drive and 8
/// of the asymmetric one, the 96 coefficient errors measured in standard errors have an RMS near 1
/// (measured 1.12, max 2.52; bounds 0.6 to 1.6, and none beyond 4).
#[test]
fn standard_errors_are_calibrated_over_seeds() {
    let mut z = Vec::new();
    for truth in [FrictionParams::paper(), asymmetric()] {
        for seed in 1..=8 {
            z.extend(z_scores(
                &truth,
                &identify(&bench_log(truth, seed)).unwrap(),
            ));
        }
    }
    let rms = (z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64).sqrt();
    let max = z.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!((0.6..=1.6).contains(&rms), "RMS z {rms}");
    assert!(max < 4.0, "max |z| {max}");
}

#[test]
fn logs_that_cannot_give_a_stick_slip_band_say_what_is_missing() {
    let paper = drive(FrictionParams::paper());
    // One sense only: the log up to the first negative command.
    let log = synthesize(&paper, &Bench::default()).unwrap();
    let cut = log.motor_torque.iter().position(|t| *t < -0.05).unwrap();
    let mut half = log.clone();
    half.time.truncate(cut);
    half.motor_torque.truncate(cut);
    half.rotor_velocity.truncate(cut);
    half.rotor_angle.as_mut().unwrap().truncate(cut);
    let err = identify(&half).unwrap_err();
    assert!(
        err.contains("one sense only") && err.contains("neg sense"),
        "{err}"
    );
    // Too coarse: three levels per sense.
    let coarse = Bench {
        levels: Some(vec![0.15, 0.3, 0.4]),
        ..Bench::default()
    };
    let err = identify(&synthesize(&paper, &coarse).unwrap()).unwrap_err();
    assert!(err.contains("too coarse"), "{err}");
    // No plateau near breakaway: every level moves the rotor, the lowest far above f_s*.
    let high = Bench {
        levels: Some((0..8).map(|k| 0.25 + 0.02 * k as f64).collect()),
        ..Bench::default()
    };
    let err = identify(&synthesize(&paper, &high).unwrap()).unwrap_err();
    assert!(err.contains("no plateau near breakaway"), "{err}");
}

#[test]
fn a_bad_log_names_its_line_and_column() {
    let path = Path::new("bench.csv");
    let cases = [
        ("t_s,motor_torque_Nm\n0,1\n", "rotor_velocity_rad_s", ":1:"),
        (
            "t_s,motor_torque_Nm,rotor_velocity_rad_s\n0,1,2\n0.1,x,2\n",
            "`motor_torque_Nm` = \"x\"",
            ":3:",
        ),
        (
            "t_s,motor_torque_Nm,rotor_velocity_rad_s\n0,1,2\n0,1,2\n",
            "times must increase",
            ":3:",
        ),
        (
            "t_s,motor_torque_Nm,rotor_velocity_rad_s\n0,1,NaN\n",
            "finite",
            ":2:",
        ),
    ];
    for (text, needle, line) in cases {
        let err = BenchLog::parse(text, path).unwrap_err().to_string();
        assert!(
            err.contains(needle) && err.contains(line) && err.contains("bench.csv"),
            "{err}"
        );
    }
    // Extra columns are ignored; the angle is read when present.
    let mut text = String::from("extra,t_s,rotor_velocity_rad_s,motor_torque_Nm,rotor_angle_rad\n");
    for k in 0..12 {
        text.push_str(&format!(
            "a,{},{},0.2,{}\n",
            k as f64 * 1e-3,
            0.5,
            k as f64 * 5e-4
        ));
    }
    let log = BenchLog::parse(&text, path).unwrap();
    assert_eq!(log.len(), 12);
    assert_eq!(log.rotor_velocity[3], 0.5);
    assert_eq!(log.rotor_angle.unwrap()[2], 1e-3);
}

/// The dynamic method on the bench's own transients (every level change accelerates the rotor) with
/// a fine encoder and no noise: T_m − I_eq θ̈_r falls on the law, so the coefficients come back to
/// 2% (the differentiator smears each torque step's acceleration over its 50 ms window; measured:
/// c within 1.2%, f and f_v closer), and the residual RMS, which those smeared steps dominate, stays
/// below 5% of the dry friction (measured 2.5%).
#[test]
fn the_dynamic_method_finds_the_law_in_transients() {
    let truth = FrictionParams::paper();
    let clean = Bench {
        encoder_counts: 1 << 30,
        torque_noise: 0.0,
        ..Bench::default()
    };
    let d = drive(truth);
    let log = synthesize(&d, &clean).unwrap();
    let fit = fit_dynamic(&log, &d, 0.05, Path::new("bench.csv")).unwrap();
    let model = FrictionModel::new(truth).unwrap();
    for (sense, s) in [(Sense::Pos, &fit.pos), (Sense::Neg, &fit.neg)] {
        let (f, fv, c) = model.coefficients(sense);
        for (got, want) in s.coefficients.iter().zip([f, fv, c]) {
            assert!(
                (got - want).abs() < 0.02 * want.abs(),
                "{got} against {want}"
            );
        }
        assert!(s.rms < 0.05 * f.abs(), "residual RMS {}", s.rms);
    }
}

/// From bench to compensator: the identified actuator's paper results (network and fuzzy gain) match
/// those of the true actuator within the fuzzy dead band (0.05°), on the same seed; the identified
/// file loads as `armsim train` reads it.
#[test]
fn the_identified_actuator_compensates_like_the_true_one() {
    let truth_text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/actuators/paper.toml"
    ))
    .unwrap();
    let truth = ActuatorFile::parse(&truth_text, Path::new("paper.toml")).unwrap();
    let log = synthesize(&truth.drive, &Bench::default()).unwrap();
    let id = identify(&log).unwrap();
    let text = actuator_toml(&truth, &id, Path::new("bench.csv"), "plateaus");
    let identified = ActuatorFile::parse(&text, Path::new("identified.toml")).unwrap();
    let run = |file: &ActuatorFile| {
        let mut scenario = PaperScenario::default().with_actuator(file);
        scenario.training.epochs = 40;
        scenario.sweep_gains = vec![1.0, 1.2];
        run_paper(&scenario, 1, &AtomicBool::new(false), &|_, _, _| {})
            .unwrap()
            .results
    };
    let (a, b) = (run(&truth), run(&identified));
    let (ca, cb) = (&a.steady_state_error_deg, &b.steady_state_error_deg);
    for (name, x, y) in [
        ("no compensation", ca.no_compensation, cb.no_compensation),
        ("nn", ca.nn_nominal, cb.nn_nominal),
        (
            "nn +20%",
            ca.nn_friction_plus20_g1,
            cb.nn_friction_plus20_g1,
        ),
        ("nn × fuzzy", ca.fuzzy_final, cb.fuzzy_final),
    ] {
        for (s, p, q) in [("+", x.pos, y.pos), ("−", x.neg, y.neg)] {
            assert!(
                (p - q).abs() < 0.05,
                "{name} {s}: true {p:.4}° against identified {q:.4}°"
            );
        }
    }
}

/// Past the fit's junction the continuation gives the friction; plateaus there identify its
/// high-speed slope (within 3 standard errors), and keep the polynomial's coefficients as good as
/// without them.
#[test]
fn plateaus_beyond_the_junction_identify_the_high_speed_slope() {
    let truth = FrictionParams {
        high_speed_viscous: Some(0.003),
        ..FrictionParams::paper()
    };
    let bench = Bench {
        high_speed_levels: 4,
        ..Bench::default()
    };
    let log = synthesize(&drive(truth), &bench).unwrap();
    let id = identify(&log).unwrap();
    let (slope, se, n) = id.high_speed.expect("the continuation was fitted");
    assert_eq!(n, 8);
    assert!((slope - 0.003).abs() <= 3.0 * se, "{slope} ± {se}");
    assert_eq!(id.pos.high_speed_points + id.neg.high_speed_points, 8);
    for (k, z) in z_scores(&truth, &id).iter().enumerate() {
        assert!(
            z.abs() <= 3.0,
            "coefficient {k}: {z:.2} standard errors off"
        );
    }
    // Without such plateaus nothing is fitted there.
    let plain = identify(&synthesize(&drive(truth), &Bench::default()).unwrap()).unwrap();
    assert!(plain.high_speed.is_none());
}

/// A drive whose fit never peaks (a quadratic term that bends upwards) still gets a protocol up to
/// useful speeds, and comes back.
#[test]
fn a_fit_that_never_peaks_gets_a_protocol_too() {
    let truth = FrictionParams {
        quadratic_pos: 0.01,
        quadratic_neg: -0.01,
        ..FrictionParams::paper()
    };
    let log = synthesize(&drive(truth), &Bench::default()).unwrap();
    let top = log
        .rotor_velocity
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(top > 1.0, "the fastest level reached {top} rad/s");
    let id = identify(&log).unwrap();
    for (k, z) in z_scores(&truth, &id).iter().enumerate() {
        assert!(
            z.abs() <= 3.0,
            "coefficient {k}: {z:.2} standard errors off"
        );
    }
}
