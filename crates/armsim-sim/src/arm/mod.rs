//! The 6-DOF arm. An immutable [`model::ArmModel`] (built by [`setup::prepare`], networks by
//! [`networks::train_networks`]) and a mutable [`state::ArmState`], with one control period in
//! [`step::step`]; [`run`] is one repetition, [`experiment`] every mode and repetition with the fuzzy
//! adaptation, [`report`] what is written.

pub mod error;
pub mod experiment;
pub mod hold;
pub mod ik;
pub mod model;
pub mod networks;
pub mod report;
pub mod run;
pub mod setup;
pub mod spec;
pub mod state;
pub mod step;
pub mod studies;
pub mod trajectory;
