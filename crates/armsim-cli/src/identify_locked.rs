//! `armsim identify --method locked`: a drive's compliance (K1/K2/K3, T1/T2, hysteresis, lost
//! motion) from a locked-output test, or `--synthesize` such a test from a compliance table
//! (docs/guide/identification.md).

use std::path::Path;

use anyhow::{bail, Result};
use armsim_actuator::ComplianceParams;
use armsim_identify::locked::{
    compliance_toml, fit_locked, synthesize_locked, LockedBench, LockedLog,
};
use armsim_output::write_atomic;

use crate::identify_cmd::IdentifyJob;

/// A compliance table file: the keys of `[joints.NAME.compliance]` at its top level.
fn read_compliance(path: &Path) -> Result<ComplianceParams> {
    let text = crate::read_text(path)?;
    let params: ComplianceParams = toml::from_str(&text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        anyhow::anyhow!(
            "{}{}: {}",
            path.display(),
            line.map_or(String::new(), |l| format!(":{l}")),
            e.message().trim()
        )
    })?;
    params
        .validate("")
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    if params.segments().is_none() {
        bail!(
            "{}: a locked test is rehearsed on the three segments: give `stiffness = [K1, K2, K3]` and `limit_torques = [T1, T2]`",
            path.display()
        );
    }
    Ok(params)
}

/// `--method locked`, fitting a log or (`--synthesize`) writing one.
pub fn locked(a: &IdentifyJob<'_>) -> Result<()> {
    if let Some(table) = a.synthesize {
        let out = crate::identify_cmd::synthesis_out(a)?;
        let params = read_compliance(table)?;
        let c = params.compliance(1.0, params.stiffness.map_or(1.0, |k| k[0]), 0.0);
        let [_, p2] = c.segments.map(|s| s.limit_twists()).unwrap_or([0.0, 0.0]);
        let amplitude = 1.5 * (p2 + 0.5 * params.lost_motion);
        let peak = c.static_torque(0.0, amplitude).abs();
        let bench = LockedBench {
            amplitude,
            cycles: 3,
            samples_per_cycle: 2000,
            torque_noise: a.bench.torque_noise * peak,
            encoder_counts: a.twist_counts as f64,
            seed: a.bench.seed,
        };
        let log = synthesize_locked(&c, &bench);
        write_atomic(&out, log.to_csv().as_bytes(), a.force)?;
        println!(
            "armsim identify --synthesize --method locked: {} rows from {} -> {} (twist ±{amplitude:.3e} rad, 2 slow cycles after one that settles; torque noise {:.3} N·m, twist encoder {} counts/rev, seed {})",
            log.twist.len(),
            table.display(),
            out.display(),
            bench.torque_noise,
            a.twist_counts,
            a.bench.seed
        );
        return Ok(());
    }
    let Some(path) = a.log else {
        bail!("give a locked test's log (`armsim identify LOG.csv --method locked`) or `--synthesize COMPLIANCE.toml --method locked --out LOG.csv`");
    };
    let out = crate::identify_cmd::fresh_out(a, path.with_extension("compliance.toml"))?;
    let log = LockedLog::read(path)?;
    let Some(fit) = fit_locked(&log) else {
        bail!(
            "{}: the locked test does not give the three segments (too few samples away from zero torque and the reversals, or a segment without any): cycle the twist slowly past T2 in both senses",
            path.display()
        );
    };
    write_atomic(&out, compliance_toml(&fit, path).as_bytes(), a.force)?;
    println!(
        "armsim identify --method locked: {} -> {}\n  K1, K2, K3 = {:.4e} ± {:.1e}, {:.4e} ± {:.1e}, {:.4e} ± {:.1e} N·m/rad; T1, T2 = {:.2}, {:.2} N·m\n  hysteresis {:.3e} ± {:.1e} rad, lost motion {:.3e} ± {:.1e} rad; residual RMS {:.3} N·m over {} samples",
        path.display(),
        out.display(),
        fit.stiffness[0],
        fit.stiffness_se[0],
        fit.stiffness[1],
        fit.stiffness_se[1],
        fit.stiffness[2],
        fit.stiffness_se[2],
        fit.limit_torques[0],
        fit.limit_torques[1],
        fit.hysteresis,
        fit.hysteresis_se,
        fit.lost_motion,
        fit.lost_motion_se,
        fit.rms,
        fit.points
    );
    Ok(())
}
