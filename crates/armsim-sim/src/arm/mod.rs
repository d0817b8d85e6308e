//! The 6-DOF arm: experiment spec, setup (robot, actuators, networks), the control loop of one
//! repetition, whole experiments and their report.

pub mod experiment;
pub mod report;
pub mod run;
pub mod setup;
pub mod spec;
pub mod studies;
