//! Writes the paper reproduction: `results.json`, `weights.json`, CSV series, PNG plots, `report.md`.

use std::fmt::Write as _;

use armsim_actuator::{FrictionModel, Sense};
use armsim_control::LoopSample;
use armsim_plot::{draw_png, Panel, Series, Style};

use crate::{CaseSeries, PaperOutput, PaperScenario};
pub use armsim_output::ReportError;
use armsim_output::StagedDir;

/// Keep every this many control instants in the CSV files (1 ms control -> 10 ms rows).
pub const CSV_EVERY: usize = 10;

/// CSV header of a case series (SI units; angles in rad).
pub const CSV_HEADER: &str = "repetition,t_s,theta_ref_rad,theta_s_rad,e_rad,rotor_velocity_rad_s,T_m_Nm,T_c_Nm,T_hat_at_Nm,T_at_Nm,friction_branch,g";

fn csv(series: &[&CaseSeries]) -> Vec<u8> {
    let header: Vec<String> = CSV_HEADER.split(',').map(str::to_string).collect();
    let rows = series.iter().flat_map(|cs| {
        cs.samples
            .iter()
            .enumerate()
            .filter(|(k, _)| k % CSV_EVERY == 0)
            .map(|(_, x)| {
                vec![
                    cs.repetition.to_string(),
                    format!("{:.3}", x.t),
                    format!("{:.9e}", x.reference),
                    format!("{:.9e}", x.link_angle),
                    format!("{:.9e}", x.error),
                    format!("{:.9e}", x.rotor_velocity),
                    format!("{:.9e}", x.motor_torque),
                    format!("{:.9e}", x.control_torque),
                    format!("{:.9e}", x.estimated_friction),
                    format!("{:.9e}", x.friction),
                    x.branch.code().to_string(),
                    format!("{:.9}", x.gain),
                ]
            })
    });
    armsim_output::csv_bytes(&header, rows)
}

fn find<'a>(out: &'a PaperOutput, name: &str) -> Vec<&'a CaseSeries> {
    out.series.iter().filter(|s| s.name == name).collect()
}

fn points(samples: &[LoopSample], f: impl Fn(&LoopSample) -> f64) -> Vec<(f64, f64)> {
    samples.iter().step_by(5).map(|s| (s.t, f(s))).collect()
}

/// Writes everything into `dir` (not yet committed).
pub fn write_paper_output(
    out: &PaperOutput,
    scenario: &PaperScenario,
    seed: u64,
    wall_time_s: f64,
    dir: &StagedDir,
) -> Result<(), ReportError> {
    let r = &out.results;
    dir.write(
        "results.json",
        serde_json::to_string_pretty(r)
            .expect("results serialise")
            .as_bytes(),
    )?;
    dir.write("weights.json", out.weights.to_json().as_bytes())?;
    let mut names: Vec<&str> = out.series.iter().map(|s| s.name.as_str()).collect();
    names.dedup();
    for name in names {
        dir.write(&format!("csv/{name}.csv"), &csv(&find(out, name)))?;
    }
    plot_friction(
        dir,
        &FrictionModel::new(scenario.drive.friction).expect("validated"),
    )?;
    plot_patterns(dir, out)?;
    plot_tracking(dir, out)?;
    plot_fuzzy(dir, out, "rigid", "fig9_fuzzy.png")?;
    plot_fuzzy(dir, out, "elastic_k1e5", "fig9_fuzzy_elastic.png")?;
    plot_sweep(dir, out)?;
    dir.write(
        "report.md",
        report_markdown(out, scenario, seed, wall_time_s).as_bytes(),
    )?;
    Ok(())
}

fn plot_friction(dir: &StagedDir, f: &FrictionModel) -> Result<(), ReportError> {
    let mut poly = Vec::new();
    let mut stationary = Vec::new();
    let n = 400;
    for i in 0..=n {
        let v = -2.6 + 5.2 * i as f64 / n as f64;
        if v.abs() >= f.velocity_limit() {
            poly.push((v, f.polynomial(v)));
        }
        stationary.push((v, f.evaluate(v, 0.0).torque));
    }
    let panel = Panel::new(
        "Fig. 2 - Gomes-Rosa friction: fitted polynomial (Eq. 3) and algorithm (7)",
        "rotor velocity [rad/s]",
        "friction torque T_at [N m]",
    )
    .with(Series::line("Eq. 3 polynomial, |v| >= v_lim", poly, 1).styled(Style::Points))
    .with(Series::line("algorithm (7), T_res = 0", stationary, 0))
    .hline(f.stiction_torque())
    .hline(-f.stiction_torque());
    draw_png(&dir.file("fig2_friction.png")?, 900, 500, &[panel])?;
    Ok(())
}

fn plot_patterns(dir: &StagedDir, out: &PaperOutput) -> Result<(), ReportError> {
    let net = &out.weights.network;
    // A representative slice: one random-step sequence, one sine, one closed-loop move.
    let pick: Vec<_> = out
        .pattern_sets
        .iter()
        .filter(|s| {
            s.name.starts_with("random steps")
                || s.name.starts_with("sine 0.440 N·m 1 Hz")
                || s.name.starts_with("PD move +2.00 deg, Kp x1")
        })
        .take(3)
        .collect();
    let mut torque = Vec::new();
    let mut velocity = Vec::new();
    let mut target = Vec::new();
    let mut nn = Vec::new();
    let mut k = 0usize;
    for set in pick {
        for p in set.patterns.iter().step_by(2).take(4000) {
            let x = k as f64;
            torque.push((x, p.torque));
            velocity.push((x, p.rotor_velocity));
            target.push((x, p.friction));
            nn.push((x, net.predict(p.torque, p.rotor_velocity)));
            k += 1;
        }
    }
    let panels = [
        Panel::new(
            "Fig. 5 - training patterns: motor torque",
            "pattern",
            "T_m [N m]",
        )
        .with(Series::line("T_m", torque, 0)),
        Panel::new("rotor velocity", "pattern", "rotor velocity [rad/s]").with(Series::line(
            "rotor velocity",
            velocity,
            2,
        )),
        Panel::new(
            "friction torque: model (red) and network",
            "pattern",
            "T_at [N m]",
        )
        .with(Series::line("model T_at", target, 1))
        .with(Series::line("network", nn, 0)),
    ];
    draw_png(&dir.file("fig5_patterns.png")?, 1000, 300, &panels)?;
    Ok(())
}

fn plot_tracking(dir: &StagedDir, out: &PaperOutput) -> Result<(), ReportError> {
    let mut panels = Vec::new();
    for sense in ["pos", "neg"] {
        let none = &find(out, &format!("rigid/no_compensation_{sense}"))[0].samples;
        let nn = &find(out, &format!("rigid/nn_nominal_{sense}"))[0].samples;
        panels.push(
            Panel::new(
                format!("Fig. 8 - tracking, {sense} move, nominal friction"),
                "t [s]",
                "link angle [deg]",
            )
            .with(Series::line(
                "reference",
                points(none, |s| s.reference.to_degrees()),
                7,
            ))
            .with(Series::line(
                "no compensation",
                points(none, |s| s.link_angle.to_degrees()),
                1,
            ))
            .with(Series::line(
                "NN compensation, g = 1",
                points(nn, |s| s.link_angle.to_degrees()),
                0,
            )),
        );
    }
    draw_png(&dir.file("fig8_tracking.png")?, 1000, 380, &panels)?;
    Ok(())
}

fn plot_fuzzy(
    dir: &StagedDir,
    out: &PaperOutput,
    model: &str,
    file: &str,
) -> Result<(), ReportError> {
    let mut panels = Vec::new();
    let fuzzy = if model == "rigid" {
        &out.results.fuzzy
    } else {
        &out.results.elastic_k1e5.fuzzy
    };
    for (sense, trace) in [("pos", &fuzzy.pos), ("neg", &fuzzy.neg)] {
        let reps = find(out, &format!("{model}/fuzzy_{sense}"));
        let mut panel = Panel::new(
            format!("Fig. 9 - {model}, +20% friction, {sense} move: error per repetition"),
            "t [s]",
            "e = theta_ref - theta_s [deg]",
        )
        .hline(0.0);
        for (i, rep) in reps.iter().enumerate() {
            let label = if i == 0 || i + 1 == reps.len() {
                format!("repetition {} (g = {:.4})", rep.repetition, trace.gain[i])
            } else {
                String::new()
            };
            panel = panel.with(Series::line(
                label,
                points(&rep.samples, |s| s.error.to_degrees()),
                i,
            ));
        }
        panels.push(panel);
        let gains: Vec<(f64, f64)> = trace
            .gain
            .iter()
            .enumerate()
            .map(|(i, g)| (i as f64, *g))
            .collect();
        let errs: Vec<(f64, f64)> = trace
            .error_deg
            .iter()
            .enumerate()
            .map(|(i, e)| (i as f64 + 1.0, *e))
            .collect();
        panels.push(
            Panel::new(
                format!("{sense}: fuzzy gain g (before repetition k) and e_ss"),
                "repetition",
                "g  /  e_ss [deg]",
            )
            .with(Series::line("gain g", gains, 0).styled(Style::LinePoints))
            .with(Series::line("e_ss [deg]", errs, 1).styled(Style::LinePoints))
            .hline(1.0)
            .hline(0.0),
        );
    }
    draw_png(&dir.file(file)?, 1000, 330, &panels)?;
    Ok(())
}

fn plot_sweep(dir: &StagedDir, out: &PaperOutput) -> Result<(), ReportError> {
    let sw = &out.results.gain_sweep;
    let panel = Panel::new(
        "e_ss against a fixed gain g, +20% friction (rigid)",
        "g",
        "e_ss [deg]",
    )
    .with(
        Series::line(
            "pos (0 -> 2 deg)",
            sw.iter().map(|p| (p.g, p.pos)).collect(),
            0,
        )
        .styled(Style::LinePoints),
    )
    .with(
        Series::line(
            "neg (2 -> 0 deg)",
            sw.iter().map(|p| (p.g, p.neg)).collect(),
            1,
        )
        .styled(Style::LinePoints),
    )
    .hline(0.0);
    draw_png(&dir.file("gain_sweep.png")?, 900, 450, &[panel])?;
    Ok(())
}

fn f4(x: f64) -> String {
    format!("{x:.4}")
}

/// "Where and why we differ": every sentence that states a result is computed from, or
/// conditioned on, this run's numbers.
///
/// Long by design: one paragraph per finding, each computing the figures it states.
fn differences(s: &mut String, out: &PaperOutput, sc: &PaperScenario) {
    let r = &out.results;
    let c = &r.steady_state_error_deg;
    let ec = &r.elastic_k1e5.steady_state_error_deg;
    let (fp, fnn) = (&r.fuzzy.pos, &r.fuzzy.neg);
    let (ep, en) = (&r.elastic_k1e5.fuzzy.pos, &r.elastic_k1e5.fuzzy.neg);
    let last = |v: &Vec<f64>| *v.last().unwrap_or(&f64::NAN);
    let dead_band = sc.fuzzy.error_deg[0];
    let (gp, gn) = (last(&fp.gain), last(&fnn.gain));
    let (zp, zn) = (r.zero_error_gain.pos, r.zero_error_gain.neg);
    let relation = |g: f64, z: f64| {
        if !z.is_finite() {
            "(the sweep never crosses zero)"
        } else if g < z {
            "short of"
        } else if g > z {
            "past"
        } else {
            "on"
        }
    };
    let inside = |e: f64| e.abs() < dead_band;
    let final_e = (last(&fp.error_deg), last(&fnn.error_deg));
    let _ = writeln!(
        s,
        "- **The converged gain.** The fuzzy gain stops once |e| falls inside the dead band (Z is flat up to \
         e1 = {dead_band}°). The last repetitions end at e_ss = {} (+, {}) and {} (−, {}), with gains {} (+) and {} (−): \
         {} the sweep's zero-error gain {} (+), and {} its {} (−). Both depend on the network: at rest \
         the friction equals the applied torque (static friction), so a network that fitted the stick samples perfectly \
         would be the identity there (∂NN/∂T = 1) and Eq. 12 would integrate the PD torque. Ours has ∂NN/∂T = {:.3} at \
         rest. A {:.0}% friction rise needs {:.1}% (+) and {:.1}% (−) more gain here (the zero-error gains); the paper \
         reports 1.1991 for its +20%.",
        f4(final_e.0),
        if inside(final_e.0) { "inside the dead band" } else { "outside the dead band" },
        f4(final_e.1),
        if inside(final_e.1) { "inside the dead band" } else { "outside the dead band" },
        f4(gp),
        f4(gn),
        relation(gp, zp),
        f4(zp),
        relation(gn, zn),
        f4(zn),
        r.nn.dnn_dtorque_at_rest,
        (sc.friction_variation - 1.0) * 100.0,
        (zp - 1.0) * 100.0,
        (zn - 1.0) * 100.0,
    );
    if let Ok(friction) = FrictionModel::new(sc.drive.friction) {
        let sliding = friction.polynomial(sc.drive.friction.velocity_limit);
        let fs = friction.stiction_torque();
        let crossed = |a: f64, b: f64| a.signum() != b.signum();
        let sign_change = crossed(c.no_compensation.pos, c.nn_nominal.pos)
            || crossed(c.no_compensation.neg, c.nn_nominal.neg);
        let _ = writeln!(
            s,
            "- **Nominal compensation.** Sliding slowly, the friction is the polynomial's value near θ̇_lim: \
             {sliding:.3} N·m, {} the breakaway threshold f_s* = {fs:.3} N·m of this drive. With the network at g = 1 \
             the nominal e_ss is {} (+) and {} (−): {}.",
            if sliding > fs { "above" } else { "not above" },
            f4(c.nn_nominal.pos),
            f4(c.nn_nominal.neg),
            match (sign_change, sliding > fs) {
                (true, true) => {
                    "it changes sign against the uncompensated error (the joint stops on the far side of \
                     the reference), as a faithful estimate of a sliding friction above f_s* makes it"
                }
                (true, false) => {
                    "it changes sign against the uncompensated error (the joint stops on the far side of \
                     the reference)"
                }
                (false, _) => "it keeps the sign of the uncompensated error",
            }
        );
    }
    let high: Vec<_> = r.gain_sweep.iter().filter(|p| p.g > 1.25).collect();
    if !high.is_empty() {
        let list = high
            .iter()
            .map(|p| format!("g = {:.2}: {} / {}", p.g, f4(p.pos), f4(p.neg)))
            .collect::<Vec<_>>()
            .join("; ");
        // Monotone: e_ss falls with g in the + sense and rises in the − sense.
        let broken = r
            .gain_sweep
            .windows(2)
            .find(|w| w[1].pos > w[0].pos + 1e-9 || w[1].neg < w[0].neg - 1e-9);
        let pole = high
            .last()
            .map_or(f64::NAN, |p| p.g * r.nn.dnn_dtorque_at_rest);
        let _ = writeln!(
            s,
            "- **Beyond g = 1.25.** {list}. {} The loop at rest has the pole g·∂NN/∂T, {pole:.3} at the largest \
             gain of the sweep; as it approaches 1 the compensation integrates the PD torque.",
            match broken {
                Some(w) => format!(
                    "The sweep stops being monotone between g = {:.2} and {:.2}.",
                    w[0].g, w[1].g
                ),
                None => "The sweep stays monotone up to its largest gain.".to_string(),
            }
        );
    }
    let diff_ess = [
        (c.no_compensation.pos - ec.no_compensation.pos).abs(),
        (c.no_compensation.neg - ec.no_compensation.neg).abs(),
        (c.nn_nominal.pos - ec.nn_nominal.pos).abs(),
        (c.nn_nominal.neg - ec.nn_nominal.neg).abs(),
        (c.nn_friction_plus20_g1.pos - ec.nn_friction_plus20_g1.pos).abs(),
        (c.nn_friction_plus20_g1.neg - ec.nn_friction_plus20_g1.neg).abs(),
        (c.fuzzy_final.pos - ec.fuzzy_final.pos).abs(),
        (c.fuzzy_final.neg - ec.fuzzy_final.neg).abs(),
    ]
    .iter()
    .fold(0.0_f64, |a, b| a.max(*b));
    let diff_gain = (gp - last(&ep.gain)).abs().max((gn - last(&en.gain)).abs());
    let torsion = armsim_actuator::ElasticJoint::new(sc.drive)
        .map(|j| j.natural_frequency())
        .unwrap_or(f64::NAN);
    let pd = sc.pd();
    let loop_frequency = (pd.kp / (sc.drive.gear_ratio * sc.drive.equivalent_inertia())).sqrt();
    let _ = writeln!(
        s,
        "- **Elastic drive.** K = {} N·m/rad with ζ = {} differs from the rigid joint by at most {diff_ess:.4}° in \
         e_ss and {diff_gain:.4} in the final gain. Its torsion mode is at ≈ {torsion:.0} rad/s, the PD loop's \
         √(Kp/(n·I_eq)) at ≈ {loop_frequency:.1} rad/s. The undamped drive (ζ = 0) is not run here; `armsim run`'s \
         side studies run it on the arm.",
        sc.drive.stiffness, sc.elastic_damping_ratio
    );
    let _ = writeln!(
        s,
        "- **The friction fit's range.** The rotor ran beyond it in {} physics steps of the recorded cases.",
        r.beyond_fit_samples
    );
}

/// The fuzzy adaptation under +20% friction: the gain and e_ss per repetition, rigid and elastic.
fn fuzzy_section(s: &mut String, r: &crate::PaperResults) {
    let _ = writeln!(s, "## Fuzzy adaptation under +20% friction\n");
    let _ = writeln!(s, "| repetition | g (+) | e_ss (+) | g (−) | e_ss (−) | g elastic (+) | g elastic (−) |\n|---|---|---|---|---|---|---|");
    let (fp, fnn) = (&r.fuzzy.pos, &r.fuzzy.neg);
    let (ep, en) = (&r.elastic_k1e5.fuzzy.pos, &r.elastic_k1e5.fuzzy.neg);
    for i in 0..fp.error_deg.len() {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            i + 1,
            f4(fp.gain[i]),
            f4(fp.error_deg[i]),
            f4(fnn.gain[i]),
            f4(fnn.error_deg[i]),
            f4(ep.gain[i]),
            f4(en.gain[i])
        );
    }
    let _ = writeln!(
        s,
        "| final | {} | | {} | | {} | {} |\n",
        f4(*fp.gain.last().unwrap_or(&f64::NAN)),
        f4(*fnn.gain.last().unwrap_or(&f64::NAN)),
        f4(*ep.gain.last().unwrap_or(&f64::NAN)),
        f4(*en.gain.last().unwrap_or(&f64::NAN))
    );
    let _ = writeln!(
        s,
        "Paper: the gain grows from 1 to **1.1991** in six trajectories. Ours: {} (+), {} (−).\n",
        f4(*fp.gain.last().unwrap_or(&f64::NAN)),
        f4(*fnn.gain.last().unwrap_or(&f64::NAN))
    );
    let _ = writeln!(s, "![fuzzy](fig9_fuzzy.png)\n");
}

/// The markdown report: our numbers beside the paper's claims.
///
/// Long by design: it writes the report's sections in reading order, each a few lines of formatting.
pub fn report_markdown(
    out: &PaperOutput,
    sc: &PaperScenario,
    seed: u64,
    wall_time_s: f64,
) -> String {
    let r = &out.results;
    let c = &r.steady_state_error_deg;
    let ec = &r.elastic_k1e5.steady_state_error_deg;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# armsim paper: neuro-fuzzy friction compensation of one harmonic-drive joint\n"
    );
    let _ = writeln!(
        s,
        "Scenario (DESIGN §8): n = {}, I_r = {} kg·m², I_s = {} kg·m², K = {} N·m/rad (elastic case), ζ = {} (elastic case), \
         torque limit {} N·m, Kp = {}, Kd = {:.4}, control period {} s (elastic sub-steps {}), minimum-jerk move \
         0 -> {}° in {} s after {} s rest, {} s hold, e_ss = mean error over the last {} s. Seed {seed}; \
         wall time {wall_time_s:.1} s.\n",
        sc.drive.gear_ratio, sc.drive.rotor_inertia, sc.drive.link_inertia, sc.drive.stiffness,
        sc.elastic_damping_ratio, sc.drive.torque_limit, sc.kp, sc.pd().kd, sc.control_period,
        sc.elastic_substeps, sc.move_deg, sc.duration, sc.rest, sc.hold, sc.window
    );
    let _ = writeln!(s, "## Friction model (Eqs. 3-7)\n");
    let _ = writeln!(s, "| constant | ours | DESIGN §3 |\n|---|---|---|");
    let _ = writeln!(s, "| f_s* [N·m] | {:.6} | 0.163374 |", r.friction.fs_star);
    let _ = writeln!(
        s,
        "| f_lim + / − [N·m/(rad/s)] | {:.3} / {:.3} | 101.770 / 99.489 |",
        r.friction.flim_pos, r.friction.flim_neg
    );
    let _ = writeln!(
        s,
        "| slip slope + / − | {:.3} / {:.3} | 2.790 / 2.714 |\n",
        r.friction.slip_slope_pos, r.friction.slip_slope_neg
    );
    let _ = writeln!(s, "![friction](fig2_friction.png)\n");
    let _ = writeln!(s, "## Network (2-4-1, tanh)\n");
    let _ = writeln!(
        s,
        "Trained on {} simulated patterns (open-loop staircases, random steps and sines; closed-loop PD moves; \
         stick samples thinned 1 in {}). Accuracy 1 − RMS/range = **{:.4}** (paper: 98%), R² = {:.5}, \
         RMS = {:.5} N·m, ∂NN/∂T at rest = {:.3}.\n",
        r.nn.patterns, sc.patterns.stick_keep_every, r.nn.accuracy, r.nn.r2, r.nn.rmse_nm, r.nn.dnn_dtorque_at_rest
    );
    let _ = writeln!(s, "![patterns](fig5_patterns.png)\n");
    let _ = writeln!(s, "## Steady-state error e_ss [deg] (e = θ_ref − θ_s)\n");
    let _ = writeln!(
        s,
        "| case | rigid + | rigid − | elastic + | elastic − | paper |\n|---|---|---|---|---|---|"
    );
    let row = |s: &mut String, name: &str, a: &crate::PosNeg, b: &crate::PosNeg, claim: &str| {
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} | {claim} |",
            f4(a.pos),
            f4(a.neg),
            f4(b.pos),
            f4(b.neg)
        );
    };
    row(
        &mut s,
        "no compensation",
        &c.no_compensation,
        &ec.no_compensation,
        "large error (Fig. 8)",
    );
    row(
        &mut s,
        "NN, nominal friction, g = 1",
        &c.nn_nominal,
        &ec.nn_nominal,
        "error nearly removed (Fig. 8)",
    );
    row(
        &mut s,
        "NN, +20% friction, g = 1",
        &c.nn_friction_plus20_g1,
        &ec.nn_friction_plus20_g1,
        "significant residual (Fig. 9, first)",
    );
    row(
        &mut s,
        "NN × fuzzy gain, after the last repetition",
        &c.fuzzy_final,
        &ec.fuzzy_final,
        "performance re-established (Fig. 9, last)",
    );
    let ratio = |a: f64, b: f64| (a / b).abs();
    let _ = writeln!(
        s,
        "\nNN against no compensation: {:.1}× (+) and {:.1}× (−) smaller.\n",
        ratio(c.no_compensation.pos, c.nn_nominal.pos),
        ratio(c.no_compensation.neg, c.nn_nominal.neg)
    );
    let _ = writeln!(s, "![tracking](fig8_tracking.png)\n");
    fuzzy_section(&mut s, r);
    let _ = writeln!(s, "## Fixed-gain sweep (+20% friction, rigid)\n");
    let _ = writeln!(s, "| g | e_ss + | e_ss − |\n|---|---|---|");
    for p in &r.gain_sweep {
        let _ = writeln!(s, "| {:.2} | {} | {} |", p.g, f4(p.pos), f4(p.neg));
    }
    let _ = writeln!(
        s,
        "\nZero-error gain (bisection): {} (+), {} (−).\n\n![sweep](gain_sweep.png)\n",
        f4(r.zero_error_gain.pos),
        f4(r.zero_error_gain.neg)
    );
    let _ = writeln!(s, "## Where and why we differ from the paper\n");
    differences(&mut s, out, sc);
    let bound = 2.0 * sc.drive.equivalent_inertia()
        / FrictionModel::new(sc.drive.friction)
            .map(|f| f.limit_coefficient(Sense::Pos))
            .unwrap_or(f64::NAN);
    let _ = writeln!(
        s,
        "\n## Numerics\n\nExplicit Euler sticks only up to dt = {:.3e} s (2I/f_lim = {:.3e} s); the semi-implicit step \
         `v⁺ = (I v + dt·T)/(I + dt·f_v*)` sticks at dt = {} s, used for every rigid run.",
        r.numerics.explicit_euler_max_sticking_dt, bound, r.numerics.semi_implicit_dt
    );
    s
}
