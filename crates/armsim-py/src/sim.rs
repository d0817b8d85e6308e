//! `armsim.Sim`: the arm of an experiment stepped one control period at a time, with the caller's
//! motor torques (a controller written in Python in the loop) or the built-in law; and
//! `armsim.JointCompensator`, one joint's PD and Eq. 12 with its trained network, to call from
//! Python or to replace.

use std::collections::BTreeMap;
use std::path::PathBuf;

use armsim_arm::engine::LinkEngine;
use armsim_arm::model::ArmModel;
use armsim_arm::setup::{check_engine, default_cache_dir, engine_factory, prepare, train_networks};
use armsim_arm::spec::{ExperimentSpec, Motion, Segment};
use armsim_arm::state::ArmState;
use armsim_arm::step::{feedforward, observe, step, step_with_motor_torques};
use armsim_control::{
    CompensationMode, Compensator, FrictionEstimator, FrictionNet, NetworkInput, PdGains,
    ReferencePhase, TorqueBounds,
};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::armsim_error;
use crate::arrays::vector;
use crate::experiment::Experiment;

/// The arm of an experiment at home, stepped by the caller.
#[pyclass(module = "armsim._native", unsendable)]
pub struct Sim {
    arm: ArmModel,
    state: ArmState,
    engine: Box<dyn LinkEngine>,
    mode: CompensationMode,
}

fn mode_of(name: &str) -> PyResult<CompensationMode> {
    [
        CompensationMode::None,
        CompensationMode::Nn,
        CompensationMode::NnFuzzy,
        CompensationMode::ModelFuzzy,
    ]
    .into_iter()
    .find(|m| m.name() == name)
    .ok_or_else(|| {
        PyValueError::new_err(format!(
            "mode = {name:?}: expected \"none\", \"nn\", \"nn_fuzzy\" or \"model_fuzzy\""
        ))
    })
}

/// The rows of `Sim.observe_into`, in order: what [`Sim::reading`] gives.
const READINGS: [&str; 16] = [
    "q",
    "qd",
    "q_ref",
    "qd_ref",
    "qdd_ref",
    "gravity_torque",
    "rotor_load",
    "feedforward",
    "holding",
    "sense",
    "rotor_angle",
    "rotor_velocity",
    "motor_torque",
    "friction_branch",
    "friction_torque",
    "link_torque",
];

impl Sim {
    /// Reading `row` of [`READINGS`] for joint `j`, from the last sensing (holding 1/0, sense ±1,
    /// the friction branch's code).
    fn reading(&self, row: usize, j: usize) -> f64 {
        let s = &self.state;
        let r = s.references()[j];
        let rotor = s.rotors[j];
        match row {
            0 => s.link_angles()[j],
            1 => s.link_velocities()[j],
            2 => r.position,
            3 => r.velocity,
            4 => r.acceleration,
            5 => s.gravity_torques()[j],
            6 => s.gravity_torques()[j] / self.arm.joints[j].gear_ratio(),
            7 => feedforward(&self.arm, s, j).unwrap_or(0.0),
            8 => f64::from(u8::from(s.holding[j])),
            9 => s.sense[j].signum(),
            10 => rotor.angle,
            11 => rotor.velocity,
            12 => s.compensators[j].motor_torque,
            13 => f64::from(s.friction[j].branch.code()),
            14 => s.friction[j].torque,
            _ => {
                let (q, qd) = (self.engine.q(), self.engine.qd());
                s.link_torque(&self.arm, j, q[j], qd[j])
            }
        }
    }

    fn array<'py>(&self, py: Python<'py>, f: impl Fn(usize) -> f64) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, (0..self.arm.joints.len()).map(f).collect())
    }

    /// The drive side of the state: rotors, the motor torques `applied` (or T_m now), friction,
    /// link torques.
    fn drive_state<'py>(
        &self,
        py: Python<'py>,
        d: &Bound<'py, PyDict>,
        applied: Option<&[f64]>,
    ) -> PyResult<()> {
        for (row, name) in READINGS.iter().enumerate().skip(10) {
            let value = match (row, applied) {
                (12, Some(a)) => PyArray1::from_slice(py, a),
                _ => self.array(py, |j| self.reading(row, j)),
            };
            d.set_item(*name, value)?;
        }
        Ok(())
    }

    /// The state after a step, at the period's end; `motor_torque` is what was `applied` over it.
    fn after_step<'py>(&self, py: Python<'py>, applied: &[f64]) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("t", self.state.time(&self.arm))?;
        d.set_item("q", PyArray1::from_slice(py, self.engine.q()))?;
        d.set_item("qd", PyArray1::from_slice(py, self.engine.qd()))?;
        self.drive_state(py, &d, Some(applied))?;
        Ok(d)
    }
}

#[pymethods]
impl Sim {
    /// The experiment's arm at home, in static equilibrium, with its networks (trained or from
    /// the cache, as `armsim run` does) for `mode`'s compensators; `engine` overrides the spec's.
    #[new]
    #[pyo3(signature = (experiment, mode = "nn_fuzzy", engine = None))]
    fn new(experiment: &Experiment, mode: &str, engine: Option<&str>) -> PyResult<Self> {
        let mode = mode_of(mode)?;
        let mut spec = experiment.spec.clone();
        if let Some(e) = engine {
            spec.engine = crate::engine_kind(e)?;
        }
        let mut arm = prepare(&spec, &experiment.source).map_err(armsim_error)?;
        check_engine(&arm).map_err(armsim_error)?;
        if matches!(mode, CompensationMode::Nn | CompensationMode::NnFuzzy) {
            train_networks(&mut arm, default_cache_dir().as_deref()).map_err(armsim_error)?;
        }
        let mut engine = engine_factory(arm.spec.engine)(&arm);
        let state = ArmState::at_home(&arm, engine.as_mut());
        Ok(Sim {
            arm,
            state,
            engine,
            mode,
        })
    }

    /// The link angles now \[rad or m\], shape (dof,).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.engine.q())
    }

    /// The link velocities now \[rad/s or m/s\], shape (dof,).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.engine.qd())
    }

    /// A robot (a robot folder, or a URDF) with its drives (`actuators`, an actuators.toml;
    /// default: the folder's, else the paper's drive on every joint), at home and holding still
    /// for `duration` \[s\] (at least a control period and the steady-state window), the rest of
    /// the spec at its defaults (docs/reference/spec.md): the arm without an experiment, for a
    /// controller that brings its own references. Relative paths are from the current directory.
    #[staticmethod]
    #[pyo3(signature = (robot, actuators = None, mode = "nn_fuzzy", engine = None, duration = 10.0, package_paths = None))]
    fn from_robot(
        robot: PathBuf,
        actuators: Option<PathBuf>,
        mode: &str,
        engine: Option<&str>,
        duration: f64,
        package_paths: Option<BTreeMap<String, PathBuf>>,
    ) -> PyResult<Self> {
        let mut spec = ExperimentSpec {
            robot,
            actuators,
            package_paths: package_paths.unwrap_or_default(),
            modes: vec![mode_of(mode)?],
            ..Default::default()
        };
        // One control period of "motion" to nowhere, then the hold: e_ss is measured over its end.
        let (dt, window) = (spec.control_period, spec.steady_state_window);
        if !(duration.is_finite() && duration >= dt + window && duration <= 86400.0) {
            return Err(PyValueError::new_err(format!(
                "duration = {duration}: expected from {} s (a control period and the steady-state window) to 86400 s",
                dt + window
            )));
        }
        spec.trajectory.rest = 0.0;
        spec.trajectory.segments = vec![Segment {
            duration: Some(dt),
            hold: duration - dt,
            hold_max: None,
            motion: Motion::Targets(BTreeMap::new()),
        }];
        let source = "<Sim.from_robot>".to_string();
        spec.validate(&source).map_err(armsim_error)?;
        Sim::new(&Experiment { spec, source }, mode, engine)
    }

    /// The moving joints' names, in the order of every array.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.arm.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Control periods done.
    #[getter]
    fn period(&self) -> usize {
        self.state.period
    }

    /// The control period \[s\].
    #[getter]
    fn control_period(&self) -> f64 {
        self.arm.settings.control_period
    }

    /// The trajectory's length in control periods (holds at their nominal length).
    #[getter]
    fn steps(&self) -> usize {
        self.arm.control_steps()
    }

    /// The trajectory's reference at trajectory time `t` \[s\]: `q_ref`, `qd_ref`, `qdd_ref`
    /// (rad, rad/s, rad/s², shape (dof,)). The trajectory's clock is `observe()["t_trajectory"]`:
    /// the Sim's time less what extended holds have added (the settling law's longer holds).
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyDict>> {
        if !t.is_finite() {
            return Err(PyValueError::new_err(format!(
                "t = {t}: expected a finite time in seconds"
            )));
        }
        let traj = &self.arm.trajectory;
        let r: Vec<_> = (0..self.arm.joints.len())
            .map(|j| traj.reference(j, t))
            .collect();
        let d = PyDict::new(py);
        d.set_item("q_ref", self.array(py, |j| r[j].position))?;
        d.set_item("qd_ref", self.array(py, |j| r[j].velocity))?;
        d.set_item("qdd_ref", self.array(py, |j| r[j].acceleration))?;
        Ok(d)
    }

    /// Whether the built-in controller adds a feed-forward to PD (`observe()["feedforward"]`).
    #[getter]
    fn has_feedforward(&self) -> bool {
        self.arm.settings.inverse_dynamics || self.arm.settings.gravity_feedforward
    }

    /// What a controller reads at the start of the period: `t` \[s\], `t_trajectory` (the
    /// trajectory's clock \[s\], which extended holds stop), `q`, `qd`, `q_ref`,
    /// `qd_ref`, `qdd_ref` (rad, rad/s, rad/s²), `gravity_torque` g(q) (N·m, link side),
    /// `rotor_load` g/n and `feedforward` (N·m, rotor side; 0 where `has_feedforward` is false),
    /// `holding` (the reference holds still), `sense` (+1/−1, the move's), and the drive state
    /// (`rotor_angle`, `rotor_velocity`, `motor_torque` T_m applied now, `friction_branch`
    /// 0 sliding 1 slip 2 stick 3 final stick, `friction_torque`, `link_torque` τ_s).
    fn observe<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        observe(&self.arm, &mut self.state, self.engine.as_mut());
        let n = self.arm.joints.len();
        let d = PyDict::new(py);
        d.set_item("t", self.state.time(&self.arm))?;
        d.set_item("t_trajectory", self.state.trajectory_time(&self.arm))?;
        for (row, name) in READINGS.iter().enumerate().take(8) {
            d.set_item(*name, self.array(py, |j| self.reading(row, j)))?;
        }
        d.set_item("holding", self.state.holding.clone())?;
        let senses: Vec<i8> = (0..n).map(|j| self.reading(9, j) as i8).collect();
        d.set_item("sense", senses)?;
        self.drive_state(py, &d, None)?;
        Ok(d)
    }

    /// The names of `observe_into`'s rows, in order (as `observe()`'s keys; holding is 1.0/0.0 and
    /// sense ±1.0 there).
    #[getter]
    fn readings(&self) -> Vec<&'static str> {
        READINGS.to_vec()
    }

    /// `observe()` into `out`, a float64 array of shape (len(readings), dof) that the caller keeps
    /// (C-contiguous, written in place: no arrays made, as `mujoco.MjData`'s fields are read),
    /// rows in the order of `readings`; returns the time \[s\].
    fn observe_into(&mut self, out: &Bound<'_, PyArray2<f64>>) -> PyResult<f64> {
        let n = self.arm.joints.len();
        if !out.is_c_contiguous() {
            return Err(PyValueError::new_err(
                "out: expected a C-contiguous array (numpy.zeros((rows, dof)))",
            ));
        }
        let mut view = out.try_readwrite().map_err(|e| {
            PyValueError::new_err(format!("out: expected a writable float64 array: {e}"))
        })?;
        let shape = view.as_array().shape().to_vec();
        if shape != [READINGS.len(), n] {
            return Err(PyValueError::new_err(format!(
                "out has shape {shape:?}: expected ({}, {n}), a row per reading and a column per joint",
                READINGS.len()
            )));
        }
        let flat = view.as_slice_mut().map_err(|_| {
            PyValueError::new_err("out: expected a C-contiguous array (numpy.zeros((rows, dof)))")
        })?;
        observe(&self.arm, &mut self.state, self.engine.as_mut());
        for row in 0..READINGS.len() {
            for j in 0..n {
                flat[row * n + j] = self.reading(row, j);
            }
        }
        Ok(self.state.time(&self.arm))
    }

    /// One control period under `motor_torques` T_m (N·m, rotor side, one per joint; an ideal
    /// joint's is ignored), applied over the whole period; returns the state at its end (`t`,
    /// `q`, `qd` and the drive state, `motor_torque` the torques applied). A blow-up raises ArmsimError with the time, the joint and
    /// the quantity. With `state=False` it returns None (as `mujoco.mj_step` does), saving the
    /// arrays' cost where the caller reads only what it needs (`observe()`, `q`, `qd`).
    #[pyo3(signature = (motor_torques, state = true))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        motor_torques: &Bound<'py, PyAny>,
        state: bool,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let n = self.arm.joints.len();
        let tm = vector(
            motor_torques,
            "motor_torques",
            n,
            "one per moving joint, N·m",
        )?;
        step_with_motor_torques(&self.arm, &mut self.state, self.engine.as_mut(), &tm)
            .map_err(armsim_error)?;
        if !state {
            return Ok(None);
        }
        // An ideal joint's servo torque, not the caller's number, is what it applied.
        let applied: Vec<f64> = (0..n)
            .map(|j| self.state.compensators[j].motor_torque)
            .collect();
        self.after_step(py, &applied).map(Some)
    }

    /// One control period of the built-in controller in the Sim's mode (PD, the feed-forward and
    /// Eq. 12 with the settling law), with `gains` \[[g+, g−] per joint\] on the network (default 1);
    /// None with `state=False`.
    #[pyo3(signature = (gains = None, state = true))]
    fn step_builtin<'py>(
        &mut self,
        py: Python<'py>,
        gains: Option<Vec<[f64; 2]>>,
        state: bool,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let n = self.arm.joints.len();
        let gains = gains.unwrap_or_else(|| vec![[1.0; 2]; n]);
        if gains.len() != n || gains.iter().flatten().any(|g| !g.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "gains: expected {n} finite pairs [g+, g-], one per moving joint"
            )));
        }
        let applied: Vec<f64> = self
            .state
            .compensators
            .iter()
            .map(|c| c.motor_torque)
            .collect();
        step(
            &self.arm,
            &mut self.state,
            self.engine.as_mut(),
            self.mode,
            &gains,
        )
        .map_err(armsim_error)?;
        if !state {
            return Ok(None);
        }
        self.after_step(py, &applied).map(Some)
    }

    /// A fuzzy gain at 1 (N = g = 1), with the experiment's table (`fuzzy_dead_band_deg`, Tables
    /// I-II), rule and hunting step, as `armsim run` starts each joint's gain in each sense: feed
    /// it a hold's e_ss with `update` and pass its `gain` to `JointCompensator.next`. (Which error
    /// a run learns from, and when a window counts as settled, are the run's metrics:
    /// docs/guide/experiments.md.)
    fn fuzzy_gain(&self) -> crate::fuzzy::FuzzyGain {
        let spec = &self.arm.spec;
        let gain =
            armsim_control::GuardedGain::with_rule(1.0, spec.fuzzy_rule, spec.fuzzy_hunting_step);
        crate::fuzzy::FuzzyGain {
            table: spec.fuzzy_table(),
            gain,
        }
    }

    /// Joint `joint`'s built-in controller (a name or an index) as the Sim's mode sets it up,
    /// with its T_m(k) as the Sim holds it now.
    fn compensator(&self, joint: &Bound<'_, PyAny>) -> PyResult<JointCompensator> {
        let n = self.arm.joints.len();
        let j = match joint.extract::<usize>() {
            Ok(j) if j < n => j,
            Ok(j) => {
                return Err(PyValueError::new_err(format!(
                    "joint {j}: expected an index below {n}"
                )))
            }
            Err(_) => {
                let name: String = joint.extract()?;
                self.arm
                    .joints
                    .iter()
                    .position(|jt| jt.name == name)
                    .ok_or_else(|| {
                        PyValueError::new_err(format!(
                            "joint `{name}`: expected one of {}",
                            self.joints().join(", ")
                        ))
                    })?
            }
        };
        let jt = &self.arm.joints[j];
        let estimator = match self.mode {
            CompensationMode::None => None,
            CompensationMode::Nn | CompensationMode::NnFuzzy => jt.net.clone().map(Estimator::Net),
            CompensationMode::ModelFuzzy => Some(Estimator::Model(jt.nominal_friction)),
        };
        Ok(JointCompensator {
            name: jt.name.clone(),
            ideal: jt.is_ideal(),
            estimator,
            bounds: jt.bounds,
            input: self.arm.settings.network_input,
            pd: jt.pd,
            gear_ratio: jt.gear_ratio(),
            law: self.state.compensators[j],
        })
    }
}

#[derive(Clone)]
enum Estimator {
    Net(FrictionNet),
    Model(armsim_actuator::FrictionModel),
}

/// One joint's PD and compensation law (Eq. 12 with the settling law and the torque bounds), with
/// its own T_m(k).
#[pyclass(module = "armsim._native")]
pub struct JointCompensator {
    name: String,
    ideal: bool,
    estimator: Option<Estimator>,
    bounds: TorqueBounds,
    input: NetworkInput,
    pd: PdGains,
    gear_ratio: f64,
    law: Compensator,
}

impl JointCompensator {
    fn net(&self) -> Option<&dyn FrictionEstimator> {
        match &self.estimator {
            Some(Estimator::Net(n)) => Some(n as &dyn FrictionEstimator),
            Some(Estimator::Model(m)) => Some(m as &dyn FrictionEstimator),
            None => None,
        }
    }
}

#[pymethods]
impl JointCompensator {
    /// The joint's name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    /// T_m(k), the motor torque applied now \[N·m\]; set it to `next()`'s result after each step.
    #[getter]
    fn get_motor_torque(&self) -> f64 {
        self.law.motor_torque
    }

    #[setter]
    fn set_motor_torque(&mut self, value: f64) -> PyResult<()> {
        if !value.is_finite() {
            return Err(PyValueError::new_err(format!(
                "motor_torque = {value}: expected a finite torque"
            )));
        }
        self.law.motor_torque = value;
        Ok(())
    }

    /// The PD gains: Kp \[rotor N·m per link rad\].
    #[getter]
    fn kp(&self) -> f64 {
        self.pd.kp
    }

    /// Kd \[rotor N·m per link rad/s\].
    #[getter]
    fn kd(&self) -> f64 {
        self.pd.kd
    }

    /// The gear ratio n.
    #[getter]
    fn gear_ratio(&self) -> f64 {
        self.gear_ratio
    }

    /// Whether a network (or the nominal model in model_fuzzy) is on: false in mode none and on
    /// an ideal joint.
    #[getter]
    fn compensates(&self) -> bool {
        self.estimator.is_some() && !self.ideal
    }

    /// The last estimate T̂_at as applied \[N·m\].
    #[getter]
    fn estimated_friction(&self) -> f64 {
        self.law.estimated_friction
    }

    /// Whether the last command was clamped by the torque limit or the friction envelope.
    #[getter]
    fn saturated(&self) -> bool {
        self.law.saturated
    }

    /// PD's torque `Kp e + Kd ė` \[N·m\], rotor side.
    fn pd_torque(&self, position_error: f64, velocity_error: f64) -> f64 {
        self.pd.torque(position_error, velocity_error)
    }

    /// The network's (or model's) estimate NN(T_in, θ̇_r) \[N·m\]; 0 without one.
    fn estimate(&self, torque_input: f64, rotor_velocity: f64) -> f64 {
        self.net()
            .map_or(0.0, |n| n.estimate(torque_input, rotor_velocity))
    }

    /// T_m(k+1) from the control torque T_c(k) (PD plus the feed-forward), θ̇_r(k), the rotor-side
    /// load g/n and whether the reference holds: Eq. 12 with the gain on the estimate, the
    /// settling law and the bounds, as the arm's step computes it. An ideal joint keeps T_m.
    #[pyo3(signature = (control_torque, rotor_velocity, rotor_load, holding, gain = 1.0))]
    fn next(
        &mut self,
        control_torque: f64,
        rotor_velocity: f64,
        rotor_load: f64,
        holding: bool,
        gain: f64,
    ) -> f64 {
        if self.ideal {
            return self.law.motor_torque;
        }
        let net = self.net();
        let gain = if net.is_some() { gain } else { 1.0 };
        let phase = if holding && self.bounds.rest.is_some() {
            ReferencePhase::Holding
        } else {
            ReferencePhase::Moving
        };
        let (bounds, input) = (self.bounds, self.input);
        // The estimator is borrowed from self while the law (a copy) is advanced.
        let mut law = self.law;
        let next = law.next_motor_torque(
            net,
            gain,
            control_torque,
            rotor_velocity,
            rotor_load,
            input,
            &bounds,
            phase,
        );
        self.law = law;
        next
    }
}
