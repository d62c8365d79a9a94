//! The named starting points of a config (`docs/dlc.md#presets`), and of a reproduce experiment.

use super::ConfigError;

/// A preset's name, as `--preset` takes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Preset {
    /// The paper's networks at 96 px and its protocol.
    Paper,
    /// `quick`'s networks over the paper's 500 races.
    Long,
    /// Reduced networks at 32 px, 60 races.
    Quick,
    /// The smallest that runs every code path.
    Smoke,
}

impl Preset {
    pub const ALL: [Preset; 4] = [Preset::Paper, Preset::Long, Preset::Quick, Preset::Smoke];

    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Long => "long",
            Preset::Quick => "quick",
            Preset::Smoke => "smoke",
        }
    }

    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| ConfigError::UnknownPreset(s.to_string()))
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
