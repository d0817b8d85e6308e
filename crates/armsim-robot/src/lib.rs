//! # armsim-robot
//!
//! Bring your own robot: harmonic drives sized from a URDF's dynamics ([`sizing`]) and a robot folder
//! written and checked ([`init`]: `armsim robot init` and `armsim robot check`).
//!
//! It is **not** where a robot is loaded (`armsim_model::robot` resolves a folder or a URDF for every
//! command) nor where one runs (`armsim-arm`): a written folder is put through the arm's checks
//! before it is kept.

pub mod init;
pub mod sizing;
