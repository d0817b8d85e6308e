//! Robustness sweeps: one experiment run over many points (friction drift, damping, stiffness,
//! payload, network seed, fuzzy dead band, the plant's friction law and compliance), on one machine or sharded across a cluster, merged into
//! one per-joint robustness report.
//!
//! A sweep spec is an experiment spec with a `[sweep]` table ([`spec::SweepSpec`]). Planning it
//! ([`runner::plan`]) checks the base experiment and draws the points into a manifest; each shard
//! runs its points ([`runner::SweepDir::run_points`]), writing one result file per point; the merge
//! ([`merge::merge`]) collects them. Nothing in a point's result depends on the machine, the thread
//! count or the shard, so the merged files are byte-identical however the points were spread.
//!
//! It is **not** a scheduler: Slurm job arrays and Kubernetes Indexed Jobs run the shards
//! (`deploy/`); this module only gives each shard its points and keeps the results.

pub mod merge;
pub mod mismatch;
pub mod plan;
pub mod point;
pub mod report;
pub mod runner;
pub mod spec;

pub use spec::SweepSpec;
