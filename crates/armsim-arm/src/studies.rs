//! Side studies of a run (one repetition each, Featherstone engine): what the network's torque input,
//! the drive damping and the gravity feed-forward change.

use armsim_control::{BlowUp, CompensationMode};
use serde::Serialize;

use crate::engine::FeatherstoneEngine;
use crate::run::run_repetition;
use crate::setup::{prepare, ArmModel, SetupError};
use crate::spec::{ExperimentSpec, NetworkInput};

/// e_ss per joint and sense \[deg\] of one variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variant {
    /// What was changed.
    pub label: String,
    /// The mode run.
    pub mode: String,
    /// Per joint: (name, e_ss +, e_ss −) \[deg\].
    pub e_ss_deg: Vec<(String, Option<f64>, Option<f64>)>,
    /// The run blew up: where.
    pub blow_up: Option<String>,
}

/// The studies.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Studies {
    /// Each variant.
    pub variants: Vec<Variant>,
}

fn one(arm: &ArmModel, label: &str, mode: CompensationMode) -> Variant {
    let n = arm.joints.len();
    let mut engine = FeatherstoneEngine::new(arm.multibody.clone(), &arm.home);
    let result: Result<_, BlowUp> = run_repetition(arm, &mut engine, mode, &vec![[1.0; 2]; n], 0);
    match result {
        Ok(rep) => Variant {
            label: label.into(),
            mode: mode.name().into(),
            e_ss_deg: arm
                .joints
                .iter()
                .zip(&rep.steady_state_error)
                .map(|(j, e)| {
                    (
                        j.name.clone(),
                        e[0].map(f64::to_degrees),
                        e[1].map(f64::to_degrees),
                    )
                })
                .collect(),
            blow_up: None,
        },
        Err(b) => Variant {
            label: label.into(),
            mode: mode.name().into(),
            e_ss_deg: Vec::new(),
            blow_up: Some(b.to_string()),
        },
    }
}

/// Runs the studies for `arm` (whose networks are trained); variants reuse its networks. After
/// Ctrl-C (`cancel` set) nothing more is simulated: `None`, so that an interrupted run writes what
/// is finished at once.
pub fn run_studies(
    arm: &ArmModel,
    source: &str,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<Option<Studies>, SetupError> {
    if cancel.load(std::sync::atomic::Ordering::SeqCst) {
        return Ok(None);
    }
    let variant = |f: &dyn Fn(&mut ExperimentSpec)| -> Result<ArmModel, SetupError> {
        let mut spec = arm.spec.clone();
        spec.outputs.video = false; // a study is not rendered
        f(&mut spec);
        let mut a = prepare(&spec, source)?;
        for (j, joint) in a.joints.iter_mut().enumerate() {
            joint.net = arm.joints[j].net.clone();
        }
        Ok(a)
    };
    let motor = variant(&|s| s.network_input = NetworkInput::Motor)?;
    let damped = variant(&|s| s.physics_dt = 1e-4)?;
    let undamped = variant(&|s| {
        s.physics_dt = 1e-4;
        s.damping_ratio = Some(0.0);
    })?;
    let no_g = variant(&|s| s.gravity_feedforward = false)?;
    let jobs: Vec<(&ArmModel, &str, CompensationMode)> = vec![
        (arm, "as specified", CompensationMode::Nn),
        (
            &motor,
            "network fed T_m instead of T_m − g_j/n",
            CompensationMode::Nn,
        ),
        (
            &damped,
            "drives as specified, physics step 0.1 ms",
            CompensationMode::Nn,
        ),
        (
            &undamped,
            "undamped drives (ζ = 0), physics step 0.1 ms",
            CompensationMode::Nn,
        ),
        (arm, "PD + G, no compensation", CompensationMode::None),
        (
            &no_g,
            "PD without gravity feed-forward, no compensation",
            CompensationMode::None,
        ),
        (
            &no_g,
            "PD without gravity feed-forward, network",
            CompensationMode::Nn,
        ),
    ];
    use rayon::prelude::*;
    Ok(Some(Studies {
        variants: jobs
            .par_iter()
            .map(|(a, label, mode)| one(a, label, *mode))
            .collect(),
    }))
}

/// What a run does after its repetitions: the side studies where the spec asks for them
/// ([`run_studies`]) and the rehearsal where it has one ([`crate::rehearsal::after_run`]). After
/// Ctrl-C nothing more is simulated, so that what is finished is written.
pub fn side_runs(
    arm: &ArmModel,
    source: &str,
    make_engine: &crate::experiment::EngineFactory,
    runs: &[crate::experiment::ModeRuns],
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<(Option<Studies>, Option<crate::rehearsal::Rehearsal>), SetupError> {
    let studies = if arm.spec.studies {
        run_studies(arm, source, cancel)?
    } else {
        None
    };
    let rehearsal = crate::rehearsal::after_run(arm, make_engine, runs, cancel);
    Ok((studies, rehearsal))
}
