//! The reproduction's independent jobs (cases, fuzzy adaptations, sweep points, the zero-error
//! bisection, the integrator study) and the plants they run on.

use armsim_actuator::{
    DriveParams, ElasticJoint, FrictionIntegrator, FrictionModel, JointPlant, ParamError,
    RigidJoint, Sense,
};
use armsim_control::{run_move, FrictionNet, FuzzyGain, LoopSample};

use super::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Model {
    Rigid,
    Elastic,
}

impl Model {
    pub(crate) fn dir(self) -> &'static str {
        match self {
            Model::Rigid => "rigid",
            Model::Elastic => "elastic_k1e5",
        }
    }
}

pub(crate) struct Plants {
    pub(crate) rigid_nominal: RigidJoint,
    pub(crate) rigid_varied: RigidJoint,
    pub(crate) elastic_nominal: ElasticJoint,
    pub(crate) elastic_varied: ElasticJoint,
}

impl Plants {
    pub(crate) fn get(&self, model: Model, varied: bool) -> &dyn JointPlant {
        match (model, varied) {
            (Model::Rigid, false) => &self.rigid_nominal,
            (Model::Rigid, true) => &self.rigid_varied,
            (Model::Elastic, false) => &self.elastic_nominal,
            (Model::Elastic, true) => &self.elastic_varied,
        }
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) enum Job {
    /// One move: (model, case name, varied friction, network on, gain, sense).
    Case(Model, &'static str, bool, bool, f64, Sense),
    Fuzzy(Model, Sense),
    Sweep(f64, Sense),
    ZeroGain(Sense),
    Numerics,
}

/// One recorded run's samples and its count of physics steps beyond the friction fit.
pub(crate) type RecordedRun = (Vec<LoopSample>, usize);

#[derive(Debug, Clone)]
pub(crate) enum JobOut {
    Case(f64, CaseSeries),
    Fuzzy(FuzzyTrace, Vec<CaseSeries>),
    Value(f64),
}

pub(crate) fn run_job(
    sc: &PaperScenario,
    plants: &Plants,
    net: &FrictionNet,
    friction: &FrictionModel,
    job: Job,
) -> Result<JobOut, PaperError> {
    Ok(match job {
        Job::Case(model, name, varied, with_net, gain, sense) => {
            let run = run_move(
                plants.get(model, varied),
                &sc.trajectory(sense),
                &sc.loop_config(model),
                with_net.then_some(net),
                gain,
                true,
            )?;
            JobOut::Case(
                run.steady_state_error.to_degrees(),
                CaseSeries {
                    name: format!("{}/{name}_{}", model.dir(), sense.name()),
                    repetition: 0,
                    samples: run.samples,
                    beyond_fit_samples: run.beyond_fit_samples,
                },
            )
        }
        Job::Fuzzy(model, sense) => {
            let (trace, series) = fuzzy_adaptation(sc, plants.get(model, true), model, net, sense)?;
            JobOut::Fuzzy(
                trace,
                series
                    .into_iter()
                    .enumerate()
                    .map(|(i, (samples, beyond))| CaseSeries {
                        name: format!("{}/fuzzy_{}", model.dir(), sense.name()),
                        repetition: i + 1,
                        samples,
                        beyond_fit_samples: beyond,
                    })
                    .collect(),
            )
        }
        Job::Sweep(g, sense) => JobOut::Value(steady_error_deg(sc, plants, net, g, sense)?),
        Job::ZeroGain(sense) => JobOut::Value(zero_error_gain(sc, plants, net, sense)?),
        Job::Numerics => JobOut::Value(explicit_euler_max_sticking_dt(&sc.drive, friction)?),
    })
}

/// The fuzzy adaptation over `sc.repetitions` repetitions of the move in `sense` on `plant`.
pub(crate) fn fuzzy_adaptation(
    sc: &PaperScenario,
    plant: &dyn JointPlant,
    model: Model,
    net: &FrictionNet,
    sense: Sense,
) -> Result<(FuzzyTrace, Vec<RecordedRun>), PaperError> {
    let traj = sc.trajectory(sense);
    let move_sign = (traj.end - traj.start).signum();
    let mut gain = FuzzyGain::new(1.0);
    let mut trace = FuzzyTrace {
        gain: vec![gain.gain],
        error_deg: Vec::new(),
    };
    let mut series = Vec::new();
    for _ in 0..sc.repetitions {
        let run = run_move(
            plant,
            &traj,
            &sc.loop_config(model),
            Some(net),
            gain.gain,
            true,
        )?;
        let e = run.steady_state_error.to_degrees();
        trace.error_deg.push(e);
        trace.gain.push(gain.update(&sc.fuzzy, e, move_sign));
        series.push((run.samples, run.beyond_fit_samples));
    }
    Ok((trace, series))
}

pub(crate) fn steady_error_deg(
    sc: &PaperScenario,
    plants: &Plants,
    net: &FrictionNet,
    gain: f64,
    sense: Sense,
) -> Result<f64, PaperError> {
    let run = run_move(
        plants.get(Model::Rigid, true),
        &sc.trajectory(sense),
        &sc.loop_config(Model::Rigid),
        Some(net),
        gain,
        false,
    )?;
    Ok(run.steady_state_error.to_degrees())
}

/// Bisection for the fixed gain at which e_ss changes sign in `sense` (rigid, varied friction),
/// bracketed by the first sign change along the sweep. NaN when the sweep never crosses zero.
pub(crate) fn zero_error_gain(
    sc: &PaperScenario,
    plants: &Plants,
    net: &FrictionNet,
    sense: Sense,
) -> Result<f64, PaperError> {
    let mut prev: Option<(f64, f64)> = None;
    for &g in &sc.sweep_gains {
        let e = steady_error_deg(sc, plants, net, g, sense)?;
        if let Some((g0, e0)) = prev {
            if e0 == 0.0 {
                return Ok(g0);
            }
            if e0.signum() != e.signum() {
                let (mut lo, mut hi, mut elo) = (g0, g, e0);
                for _ in 0..30 {
                    let mid = 0.5 * (lo + hi);
                    let em = steady_error_deg(sc, plants, net, mid, sense)?;
                    if em.signum() == elo.signum() {
                        lo = mid;
                        elo = em;
                    } else {
                        hi = mid;
                    }
                    if hi - lo < 1e-5 {
                        break;
                    }
                }
                return Ok(0.5 * (lo + hi));
            }
        }
        prev = Some((g, e));
    }
    Ok(f64::NAN)
}

/// Whether the rigid joint under a constant 0.1 N·m (below f_s*) sticks with explicit Euler at `dt`:
/// the last 20 steps of 1 s all below θ̇_st.
pub fn explicit_euler_sticks(drive: &DriveParams, dt: f64) -> Result<bool, ParamError> {
    let mut plant = RigidJoint::new(*drive)?;
    plant.integrator = FrictionIntegrator::ExplicitEuler;
    let stick = plant.friction().stick_velocity();
    let mut s = plant.rest(0.0);
    let steps = (1.0 / dt).round() as usize;
    let mut ok = 0usize;
    for k in 0..steps {
        plant.step(&mut s, 0.1, 0.0, dt);
        if !s.rotor_velocity.is_finite() {
            return Ok(false);
        }
        if k + 20 >= steps && s.rotor_velocity.abs() < stick {
            ok += 1;
        }
    }
    Ok(ok == 20)
}

pub(crate) fn explicit_euler_max_sticking_dt(
    drive: &DriveParams,
    friction: &FrictionModel,
) -> Result<f64, PaperError> {
    let bound = 2.0 * drive.equivalent_inertia() / friction.limit_coefficient(Sense::Pos);
    let (mut lo, mut hi) = (bound / 20.0, bound * 20.0);
    if !explicit_euler_sticks(drive, lo)? {
        return Ok(f64::NAN);
    }
    for _ in 0..40 {
        let mid = (lo * hi).sqrt();
        if explicit_euler_sticks(drive, mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}
