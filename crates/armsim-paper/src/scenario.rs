//! The paper scenario's parameters (DESIGN §8) and what follows from them.

use armsim_actuator::{DriveParams, Sense};
use armsim_control::{
    FuzzyTable, LoopConfig, MinimumJerkMove, PatternProtocol, PdGains, TrainConfig,
};

use super::jobs::Model;

/// The scenario's parameters. Defaults are DESIGN §8.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperScenario {
    /// The drive (n = 100, I_r = 1e-3, I_s = 50, K = 1e5, ζ = 0, limit 0.44 N·m, paper friction).
    pub drive: DriveParams,
    /// Kp \[rotor N·m per link rad\]. Default 5.
    pub kp: f64,
    /// Kd \[rotor N·m per link rad/s\]. Default `None`: critically damped for the rigid joint,
    /// `2 √(Kp · I_eq · n)` ≈ 3.46.
    pub kd: Option<f64>,
    /// Control period \[s\]. Default 1e-3.
    pub control_period: f64,
    /// Physics sub-steps per control period for the elastic drive. Default 10 (0.1 ms).
    pub elastic_substeps: usize,
    /// Structural damping ratio ζ of the elastic drive (DESIGN §2). Default 0.05: undamped, the link
    /// rings on the drive's spring against a stuck rotor (√(K/I_s) ≈ 45 rad/s, no friction damps it
    /// while the rotor sticks) and the e_ss window averages part of that ringing.
    pub elastic_damping_ratio: f64,
    /// Size of the move \[deg\]. Default 2.
    pub move_deg: f64,
    /// Rest before the move \[s\]. Default 0.2.
    pub rest: f64,
    /// Duration of the minimum-jerk move \[s\]. Default 6.
    pub duration: f64,
    /// Hold after the move \[s\]. Default 6.
    pub hold: f64,
    /// Window at the end of the hold over which e_ss is averaged \[s\]. Default 0.2.
    pub window: f64,
    /// Repetitions of the fuzzy adaptation. Default 10.
    pub repetitions: usize,
    /// The friction variation of the fuzzy test (1.2 = +20%). Default 1.2.
    pub friction_variation: f64,
    /// Fixed gains of the sweep (under the varied friction). Default 0.9 to 1.25 by 0.05, then
    /// 1.3, 1.4, 1.5 to show what happens beyond.
    pub sweep_gains: Vec<f64>,
    /// Network training settings.
    pub training: TrainConfig,
    /// Pattern protocol.
    pub patterns: PatternProtocol,
    /// Fuzzy table (Table II).
    pub fuzzy: FuzzyTable,
}

impl Default for PaperScenario {
    fn default() -> Self {
        PaperScenario {
            drive: DriveParams::paper(),
            kp: 5.0,
            kd: None,
            control_period: 1e-3,
            elastic_substeps: 10,
            elastic_damping_ratio: 0.05,
            move_deg: 2.0,
            rest: 0.2,
            duration: 6.0,
            hold: 6.0,
            window: 0.2,
            repetitions: 10,
            friction_variation: 1.2,
            sweep_gains: vec![0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25, 1.3, 1.4, 1.5],
            training: TrainConfig::default(),
            patterns: PatternProtocol::default(),
            fuzzy: FuzzyTable::default(),
        }
    }
}

impl PaperScenario {
    /// The PD gains.
    pub fn pd(&self) -> PdGains {
        PdGains::for_drive(self.kp, self.kd, &self.drive)
    }

    /// The scenario on another joint: drive, gains, training and patterns from an actuator file. The
    /// elastic case uses the file's `drive.damping_ratio` (its default is 0, the paper's undamped
    /// Eq. 1), not the scenario's 0.05.
    pub fn with_actuator(mut self, file: &armsim_model::ActuatorFile) -> Self {
        self.drive = file.drive;
        self.elastic_damping_ratio = file.drive.damping_ratio;
        self.kp = file.pd.kp;
        self.kd = file.pd.kd;
        self.training = file.training;
        self.patterns = file.patterns;
        self
    }

    /// The move in `sense`: "+" is 0 -> move_deg, "−" is move_deg -> 0.
    pub fn trajectory(&self, sense: Sense) -> MinimumJerkMove {
        let a = self.move_deg.to_radians();
        let (start, end) = match sense {
            Sense::Pos => (0.0, a),
            Sense::Neg => (a, 0.0),
        };
        MinimumJerkMove {
            start,
            end,
            rest: self.rest,
            duration: self.duration,
            hold: self.hold,
        }
    }

    pub(crate) fn loop_config(&self, model: Model) -> LoopConfig {
        LoopConfig {
            control_period: self.control_period,
            substeps: match model {
                Model::Rigid => 1,
                Model::Elastic => self.elastic_substeps,
            },
            pd: self.pd(),
            steady_state_window: self.window,
            runaway_rotor_velocity: 50.0,
        }
    }
}
