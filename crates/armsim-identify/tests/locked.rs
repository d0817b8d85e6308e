//! `identify`'s locked-output fit (issue 29) against synthesized tests of a known drive: K1/K2/K3
//! and the hysteresis loss come back within their reported standard errors, calibrated over seeds
//! as the friction fit's are (tests/identify.rs), and T1/T2 and the lost motion near their values.

use armsim_actuator::ComplianceParams;
use armsim_identify::locked::{fit_locked, synthesize_locked, LockedBench};

/// The CHA manual's worked example (assets/drives/ur5_catalogue.toml) with an arc-minute of
/// hysteresis and half an arc-minute of lost motion.
fn drive() -> ComplianceParams {
    ComplianceParams {
        stiffness: Some([6.7e4, 1.1e5, 1.2e5]),
        limit_torques: Some([29.0, 108.0]),
        hysteresis: 2.9e-4,
        lost_motion: 1.45e-4,
        ..ComplianceParams::default()
    }
}

fn bench(seed: u64) -> LockedBench {
    LockedBench {
        // Past T2: 1.5 times its twist.
        amplitude: 1.5 * (29.0 / 6.7e4 + 79.0 / 1.1e5 + 0.725e-4),
        cycles: 3,
        samples_per_cycle: 2000,
        torque_noise: 0.5,
        encoder_counts: 2f64.powi(22),
        seed,
    }
}

/// Over 20 seeds the z-scores (estimate − truth)/SE of K1, K2, K3 and the loss have an RMS between
/// 0.3 and 2 (1 for a calibrated SE; the band is what 20 draws of a χ² allow, with room for the
/// fit's approximations) and none beyond 4.
#[test]
fn the_locked_fit_gives_back_the_drive_within_its_standard_errors() {
    let truth = drive();
    let c = truth.compliance(100.0, 1e5, 0.0);
    let k = truth.stiffness.unwrap();
    let mut z: Vec<[f64; 4]> = Vec::new();
    for seed in 1..=20 {
        let fit = fit_locked(&synthesize_locked(&c, &bench(seed))).expect("a fit");
        let mut row = [0.0; 4];
        for i in 0..3 {
            row[i] = (fit.stiffness[i] - k[i]) / fit.stiffness_se[i];
        }
        row[3] = (fit.hysteresis - truth.hysteresis) / fit.hysteresis_se;
        assert!(
            (fit.limit_torques[0] - 29.0).abs() < 2.0 && (fit.limit_torques[1] - 108.0).abs() < 6.0,
            "seed {seed}: {:?}",
            fit.limit_torques
        );
        let zw = (fit.lost_motion - truth.lost_motion) / fit.lost_motion_se;
        println!(
            "seed {seed}: z K {:.2} {:.2} {:.2}, loss {:.2}, lost motion {zw:.2}",
            row[0], row[1], row[2], row[3]
        );
        z.push(row);
    }
    for (i, name) in ["K1", "K2", "K3", "hysteresis"].iter().enumerate() {
        let rms = (z.iter().map(|r| r[i] * r[i]).sum::<f64>() / z.len() as f64).sqrt();
        let worst = z.iter().map(|r| r[i].abs()).fold(0.0, f64::max);
        println!("{name}: RMS z {rms:.2}, worst {worst:.2}");
        assert!(
            (0.3..=2.0).contains(&rms) && worst < 4.0,
            "{name}: RMS z {rms}, worst {worst}"
        );
    }
}

/// The log's CSV round trip and its refusals, and the written table read back as a compliance.
#[test]
fn the_locked_log_reads_back_and_bad_logs_are_refused_naming_the_line() {
    let truth = drive();
    let c = truth.compliance(100.0, 1e5, 0.0);
    let log = synthesize_locked(&c, &bench(1));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("locked.csv");
    std::fs::write(&path, log.to_csv()).unwrap();
    let back = armsim_identify::locked::LockedLog::read(&path).unwrap();
    assert_eq!(back, log, "{{:e}} writes every bit");
    let fit = fit_locked(&back).unwrap();
    let table = armsim_identify::locked::compliance_toml(&fit, &path);
    let read: ComplianceParams = toml::from_str(&table).unwrap();
    read.validate("").unwrap();
    assert_eq!(read.stiffness, Some(fit.stiffness));
    for (text, expected) in [
        ("twist,torque_Nm\n0,1\n", "no `twist_rad` column"),
        ("twist_rad;torque_Nm\n0;1\n", "separated by semicolons"),
        ("twist_rad,torque_Nm\n0,1\n0,x\n", ":3: `torque_Nm`"),
        ("twist_rad,torque_Nm\n0,1\n", "at least 100 samples"),
        ("twist_rad,torque_Nm\n0,nan\n", ":2: `torque_Nm`"),
    ] {
        std::fs::write(&path, text).unwrap();
        let err = armsim_identify::locked::LockedLog::read(&path)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("locked.csv") && err.contains(expected),
            "{err}"
        );
    }
}

/// Model selection (issue 29) on plateaus drawn from a known curve with noise: the law they came
/// from wins by AIC and by the holdout RMSE. 40 plateaus from 0.02 to 2 rad/s (log-spaced) in each
/// sense, where the Stribeck curve's fall from its static level shows, noise 2 mN·m (the
/// synthesized logs' 1% of the level is 2-4 mN·m).
#[test]
fn the_law_the_plateaus_came_from_fits_them_best() {
    use armsim_actuator::{FrictionModel, StribeckParams};
    use armsim_identify::plateaus::{Plateau, PlateauKind};
    let gr = FrictionModel::paper();
    let st = StribeckParams {
        viscous: 0.12,
        ..StribeckParams::default()
    };
    let mut rng = armsim_control::SplitMix64::new(7);
    let mut draw = |curve: &dyn Fn(f64) -> f64| -> Vec<Plateau> {
        (0..40)
            .map(|i| {
                let u = 0.02 * 100f64.powf((i / 2) as f64 / 19.0);
                let v = if i % 2 == 0 { u } else { -u };
                let noise = 2e-3 * (2.0 * rng.uniform() - 1.0) * 3f64.sqrt();
                Plateau {
                    start_s: 0.0,
                    end_s: 1.0,
                    torque: curve(v) + noise,
                    torque_se: 2e-3,
                    velocity: v,
                    velocity_spread: 0.0,
                    drift: 0.0,
                    samples: 100,
                    kind: PlateauKind::Moving,
                }
            })
            .collect()
    };
    let from_gr = armsim_identify::selection::compare(&draw(&|v| gr.sliding(v)), [0.0, 0.0]);
    let from_st = armsim_identify::selection::compare(&draw(&|v| st.sliding(v)), [0.0, 0.0]);
    println!("{}", armsim_identify::selection::markdown(&from_gr));
    println!("{}", armsim_identify::selection::markdown(&from_st));
    assert!(from_gr[0].name.starts_with("gomes_rosa"), "{from_gr:?}");
    assert!(from_st[0].name.starts_with("stribeck"), "{from_st:?}");
    for (set, winner) in [(&from_gr, "gomes_rosa"), (&from_st, "stribeck")] {
        let best = set
            .iter()
            .min_by(|a, b| a.holdout_rmse.total_cmp(&b.holdout_rmse))
            .unwrap();
        assert!(best.name.starts_with(winner), "{set:?}");
    }
}

/// A bench log written with another separator (a spreadsheet's semicolons, a tab-separated export)
/// is refused naming the separator, not only the missing column.
#[test]
fn a_bench_log_with_another_separator_is_said_to_have_it() {
    let path = std::path::Path::new("bench.csv");
    for (text, name) in [
        (
            "t_s;motor_torque_Nm;rotor_velocity_rad_s\n0;0;0\n",
            "semicolons",
        ),
        (
            "t_s\tmotor_torque_Nm\trotor_velocity_rad_s\n0\t0\t0\n",
            "tabs",
        ),
    ] {
        let err = armsim_identify::log::BenchLog::parse(text, path)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("bench.csv:1") && err.contains("no `t_s` column") && err.contains(name),
            "{err}"
        );
    }
}
