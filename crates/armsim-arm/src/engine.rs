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
    /// Every engine, in the order the CLI lists them.
    pub const ALL: [EngineKind; 2] = [EngineKind::Rapier, EngineKind::Featherstone];

    /// The engine `name` names (`rapier` or `featherstone`), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.name() == name)
    }

    /// `rapier` or `featherstone`.
    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Rapier => "rapier",
            EngineKind::Featherstone => "featherstone",
        }
    }
}
