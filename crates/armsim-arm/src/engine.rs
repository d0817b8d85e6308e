//! Which engine integrates the arm's links, as the spec names it, and the engine built for it.

pub use armsim_dynamics::{DriveSprings, FeatherstoneEngine, LinkEngine};
pub use armsim_rapier::RapierEngine;

/// Which engine integrates the multibody.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EngineKind {
    /// rapier3d-f64 multibody (reduced coordinates).
    Rapier,
    /// armsim's own Featherstone engine.
    Featherstone,
}

impl EngineKind {
    /// `rapier` or `featherstone`.
    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Rapier => "rapier",
            EngineKind::Featherstone => "featherstone",
        }
    }
}
