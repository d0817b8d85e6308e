//! The friction a plant's rotor feels: the paper's Gomes-Rosa law, or a law beside it (Stribeck,
//! LuGre), each optionally with a load-dependent term `μ·|τ_s|/n` (issue 29). The compensator is
//! trained on a law of its own, so a plant on another law is a model-mismatch study.

use serde::{Deserialize, Serialize};

use crate::coupling::ElasticDrive;
use crate::error::ParamError;
use crate::friction::{FrictionBranch, FrictionEval, FrictionModel, Sense};
use crate::lugre::{Lugre, LugreParams};
use crate::rotor::RotorState;
use crate::stribeck::StribeckParams;

/// A friction law's name, as specs and actuators.toml write it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionLawKind {
    /// The paper's law (Eqs. 3-7) with its stick/slip algorithm. The default.
    #[default]
    GomesRosa,
    /// Stribeck + Coulomb + viscous with separate static and dynamic levels ([`StribeckParams`]).
    Stribeck,
    /// LuGre with its bristle state on the Stribeck curve ([`LugreParams`]).
    Lugre,
}

impl FrictionLawKind {
    /// Every law, in a fixed order.
    pub const ALL: [FrictionLawKind; 3] = [
        FrictionLawKind::GomesRosa,
        FrictionLawKind::Stribeck,
        FrictionLawKind::Lugre,
    ];

    /// The name specs use: `gomes_rosa`, `stribeck`, `lugre`.
    pub fn name(self) -> &'static str {
        match self {
            FrictionLawKind::GomesRosa => "gomes_rosa",
            FrictionLawKind::Stribeck => "stribeck",
            FrictionLawKind::Lugre => "lugre",
        }
    }
}

/// The largest load-dependent coefficient μ accepted: a friction of the whole transmitted torque.
pub const LOAD_FRICTION_MAX: f64 = 1.0;

/// Checks a load-dependent friction coefficient μ named `field`.
pub fn check_load_friction(field: &str, mu: f64) -> Result<(), ParamError> {
    if mu.is_finite() && (0.0..=LOAD_FRICTION_MAX).contains(&mu) {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            mu,
            "a load-dependent friction coefficient from 0 to 1 (a fraction of |τ_s|/n)",
        ))
    }
}

/// The plant's friction, every constant known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantFriction {
    /// Which law the rotor feels.
    pub kind: FrictionLawKind,
    /// The Gomes-Rosa law (used when `kind` is `GomesRosa`).
    pub gomes_rosa: FrictionModel,
    /// The Stribeck curve (of the Stribeck law, and LuGre's steady state).
    pub stribeck: StribeckParams,
    /// The LuGre law.
    pub lugre: Lugre,
    /// The load-dependent coefficient μ: a Coulomb friction of `μ·|τ_s|/n` on the rotor, 0 for none.
    pub load_friction: f64,
}

impl PlantFriction {
    /// The paper's law alone: the plant every existing result runs.
    pub fn gomes_rosa(model: FrictionModel) -> Self {
        PlantFriction {
            kind: FrictionLawKind::GomesRosa,
            gomes_rosa: model,
            stribeck: StribeckParams::default(),
            lugre: LugreParams::default().law(StribeckParams::default(), 1.0),
            load_friction: 0.0,
        }
    }

    /// A plant law from its parts, checked; `prefix` names the table in errors.
    pub fn new(
        kind: FrictionLawKind,
        gomes_rosa: FrictionModel,
        stribeck: StribeckParams,
        lugre: LugreParams,
        load_friction: f64,
        rotor_inertia: f64,
        prefix: &str,
    ) -> Result<Self, ParamError> {
        stribeck.validate(&format!("{prefix}stribeck."))?;
        lugre.validate(&format!("{prefix}lugre."))?;
        check_load_friction(&format!("{prefix}load_friction"), load_friction)?;
        Ok(PlantFriction {
            kind,
            gomes_rosa,
            stribeck,
            lugre: lugre.law(stribeck, rotor_inertia),
            load_friction,
        })
    }

    /// Whether this is exactly the paper's plant (the Gomes-Rosa law, no load term): then the rotor
    /// step is [`ElasticDrive::rotor_step`]'s, bit for bit.
    pub fn is_paper(&self) -> bool {
        self.kind == FrictionLawKind::GomesRosa && self.load_friction == 0.0
    }

    /// The steady sliding friction at rotor `velocity` with no load \[N·m\], signed.
    pub fn sliding(&self, velocity: f64) -> f64 {
        match self.kind {
            FrictionLawKind::GomesRosa => self.gomes_rosa.sliding(velocity),
            FrictionLawKind::Stribeck | FrictionLawKind::Lugre => self.stribeck.sliding(velocity),
        }
    }

    /// One physics step of the rotor under `motor_torque` against `link_torque` (link side), like
    /// [`ElasticDrive::rotor_step`], on this law; `bristle` is LuGre's state (untouched by the
    /// others). Returns the friction evaluation (its `torque` is what acted over the step) and
    /// `T_res = T_m − τ_s/n` \[N·m\].
    pub fn rotor_step(
        &self,
        drive: &ElasticDrive,
        rotor: &mut RotorState,
        bristle: &mut f64,
        motor_torque: f64,
        link_torque: f64,
        dt: f64,
    ) -> (FrictionEval, f64) {
        if self.is_paper() {
            return drive.rotor_step(&self.gomes_rosa, rotor, motor_torque, link_torque, dt);
        }
        let resulting = motor_torque - link_torque / drive.gear_ratio;
        let load = self.load_friction * link_torque.abs() / drive.gear_ratio;
        let (next, eval) = self.velocity_step(
            bristle,
            drive.rotor_inertia,
            rotor.velocity,
            resulting,
            load,
            dt,
        );
        rotor.velocity = next;
        rotor.angle += dt * next;
        (eval, resulting)
    }

    /// One velocity step of a rotor of `inertia` \[kg·m²\] at `velocity` under the `resulting`
    /// torque (everything but friction, N·m) on this law, with a load-dependent friction of
    /// magnitude `load` \[N·m\] (`μ|τ_s|/n`); `bristle` is LuGre's state (untouched by the others).
    /// Returns `(v⁺, the friction evaluation)`: its `torque` is what acted over the step. Not the
    /// paper's path: [`PlantFriction::rotor_step`] takes that one for a law that [`Self::is_paper`].
    pub fn velocity_step(
        &self,
        bristle: &mut f64,
        inertia: f64,
        velocity: f64,
        resulting: f64,
        load: f64,
        dt: f64,
    ) -> (f64, FrictionEval) {
        let v = velocity;
        // The load-dependent part is a Coulomb friction of magnitude μ|τ_s|/n against the motion
        // (at rest: against the torque, which it takes up to its magnitude); the law then sees the
        // torque that is left, and a crossing of zero the load part caused ends at rest.
        let sense = if v != 0.0 {
            v.signum()
        } else {
            resulting.signum()
        };
        let driving = if load == 0.0 {
            resulting
        } else if v == 0.0 {
            sense * (resulting.abs() - load).max(0.0)
        } else {
            resulting - sense * load
        };
        let (mut next, mut eval) = match self.kind {
            FrictionLawKind::GomesRosa => crate::rotor::rotor_velocity_step(
                &self.gomes_rosa,
                crate::rotor::FrictionIntegrator::SemiImplicit,
                inertia,
                v,
                driving,
                driving,
                dt,
            ),
            FrictionLawKind::Stribeck => {
                let (next, torque) = self.stribeck.velocity_step(inertia, v, driving, dt);
                (next, plain_eval(next, torque))
            }
            FrictionLawKind::Lugre => {
                let (next, torque) = self.lugre.velocity_step(*bristle, inertia, v, driving, dt);
                (next, plain_eval(next, torque))
            }
        };
        if load > 0.0 {
            if v != 0.0 && next * sense < 0.0 {
                next = 0.0;
                eval.branch = FrictionBranch::Stick;
            }
            eval.torque = resulting - inertia * (next - v) / dt;
        }
        if self.kind == FrictionLawKind::Lugre {
            *bristle = self.lugre.bristle_after(*bristle, v, next, dt);
        }
        (next, eval)
    }
}

/// The friction law a joint's network is trained on, as its weights record it: the law and the
/// constants of the Stribeck and LuGre laws (the Gomes-Rosa law's are the drive's own
/// [`crate::FrictionParams`]). The default, the paper's: Gomes-Rosa.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrictionLaw {
    /// The law. Default `gomes_rosa`.
    pub kind: FrictionLawKind,
    /// The Stribeck curve (of the Stribeck law, and LuGre's steady state), rotor side. Default: the
    /// paper-sized curve ([`StribeckParams::default`]).
    pub stribeck: StribeckParams,
    /// LuGre's bristle constants. Default: [`LugreParams::default`].
    pub lugre: LugreParams,
}

impl FrictionLaw {
    /// The law `kind` with these constants; for Gomes-Rosa the constants are dropped (they play no
    /// part), so that every Gomes-Rosa law compares equal to [`FrictionLaw::default`].
    pub fn new(kind: FrictionLawKind, stribeck: StribeckParams, lugre: LugreParams) -> Self {
        if kind == FrictionLawKind::GomesRosa {
            return FrictionLaw::default();
        }
        FrictionLaw {
            kind,
            stribeck,
            lugre,
        }
    }

    /// Whether it is the paper's law (then the weights files leave it out).
    pub fn is_gomes_rosa(&self) -> bool {
        self.kind == FrictionLawKind::GomesRosa
    }

    /// The plant law of a drive whose Gomes-Rosa law is `gomes_rosa` and whose rotor has
    /// `rotor_inertia` \[kg·m²\] (LuGre's default bristle damping), with no load-dependent term.
    pub fn plant(
        &self,
        gomes_rosa: FrictionModel,
        rotor_inertia: f64,
    ) -> Result<PlantFriction, ParamError> {
        if self.is_gomes_rosa() {
            return Ok(PlantFriction::gomes_rosa(gomes_rosa));
        }
        PlantFriction::new(
            self.kind,
            gomes_rosa,
            self.stribeck,
            self.lugre,
            0.0,
            rotor_inertia,
            "",
        )
    }
}

/// The evaluation of a law without algorithm (7)'s branches: sliding, or stuck at rest.
fn plain_eval(velocity: f64, torque: f64) -> FrictionEval {
    FrictionEval {
        coefficient: if velocity != 0.0 {
            torque / velocity
        } else {
            0.0
        },
        torque,
        branch: if velocity == 0.0 {
            FrictionBranch::Stick
        } else {
            FrictionBranch::Sliding
        },
        sense: Sense::of(if velocity != 0.0 { velocity } else { torque }),
        beyond_fit: false,
    }
}
