//! # armsim-arm
//!
//! The 6-DOF arm. An immutable [`model::ArmModel`] (built by [`setup::prepare`], networks by
//! [`networks::train_networks`]) and a mutable [`state::ArmState`], with one control period in
//! [`step::step`]; [`run`] is one repetition, [`experiment`] every mode and repetition with the fuzzy
//! adaptation, [`report`] what is written. [`engine`] names the two link engines (Featherstone in
//! `armsim-dynamics`, rapier in `armsim-rapier`) and [`loads`] the dynamics over sampled poses that
//! the sizing check reads.
//!
//! It is **not** the place for physics (the drive is `armsim-actuator`'s, the control law
//! `armsim-control`'s, the rigid bodies `armsim-dynamics`' and rapier's), nor for sweeps over
//! experiments (`armsim-sweep`), which know the arm while the arm does not know them.

pub mod ablation;
pub mod engine;
pub mod error;
pub mod experiment;
pub mod export;
pub mod hold;
pub mod loads;
pub mod model;
pub mod networks;
pub mod rehearsal;
pub mod report;
pub mod run;
pub mod setup;
pub mod spec;
pub mod state;
pub mod step;
pub mod studies;
pub mod trace;
pub mod trajectory;
