//! # armsim-sim
//!
//! Experiments on top of the actuator and control crates: the paper's single-joint reproduction
//! ([`paper`]), its written report ([`paper_report`]) and atomic output ([`io`]).
//!
//! It is **not** the place for physics: plants live in `armsim-actuator`, control laws in
//! `armsim-control`; this crate composes them into runs and writes what they produce.

pub mod arm;
pub mod engine;
pub mod identify;
pub mod io;
pub mod paper;
pub mod paper_report;
pub mod robot;
pub mod robot_init;
pub mod sizing;
pub mod sweep;
