//! Which of the three methods a config trains.

use super::ConfigError;
use serde::{Deserialize, Serialize};

/// Which of the three methods (`docs/dlc.md#the-three-methods`). One code path; this switch picks the
/// transition and the inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// One RSSM per agent over its own latent state (parameters shared by the two cars: self-play).
    Individual,
    /// One joint RSSM over both agents; when racing it sees the opponent's true image (privileged).
    Joint,
    /// Joint RSSM plus the observer head that predicts the opponent's embedding from the ego image.
    Dlc,
}

impl Method {
    pub const ALL: [Method; 3] = [Method::Individual, Method::Joint, Method::Dlc];

    pub fn name(self) -> &'static str {
        match self {
            Method::Individual => "individual",
            Method::Joint => "joint",
            Method::Dlc => "dlc",
        }
    }

    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "individual" => Ok(Method::Individual),
            "joint" => Ok(Method::Joint),
            "dlc" => Ok(Method::Dlc),
            _ => Err(ConfigError::UnknownMethod(s.to_string())),
        }
    }

    /// Agents inside one RSSM cell: 2 for the joint transition, 1 for `individual`.
    pub fn cell_agents(self) -> usize {
        match self {
            Method::Individual => 1,
            Method::Joint | Method::Dlc => 2,
        }
    }

    pub fn is_joint(self) -> bool {
        self.cell_agents() == 2
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
