//! Constructor options of MultiCarRacing-v0 (docs/env.md#spaces-and-options) plus the port's own,
//! documented additions.

use crate::error::EnvError;
use serde::{Deserialize, Serialize};

/// More cars than this is a configuration mistake, not a race (colours repeat after 8,
/// docs/env.md#constants).
pub const MAX_AGENTS: usize = 64;

/// Driving direction of a race (docs/env.md#start-grid): CCW follows the generation direction, CW
/// faces against it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Ccw,
    Cw,
}

/// How cars are assigned to start-grid slots on reset (docs/env.md#start-grid).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StartOrder {
    /// Car i starts in slot i (what the golden frames use).
    Identity,
    /// A seeded random permutation every reset (the original's behaviour, from its own RNG here).
    Random,
}

/// Everything that configures an env. `Default` is the original's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// Number of cars (default 2).
    pub num_agents: usize,
    /// Used when `use_random_direction` is false.
    pub direction: Direction,
    /// Draw CW/CCW every reset (the original's default: true).
    pub use_random_direction: bool,
    /// Draw the blue backwards triangle in the HUD (docs/env.md#hud).
    pub backwards_flag: bool,
    /// Vertical window position of the ego car (docs/env.md#camera, default 0.25).
    pub h_ratio: f64,
    /// Each view draws its own car red and all others blue (docs/env.md#start-grid).
    pub use_ego_color: bool,
    /// Port addition (docs/env.md#start-grid, off by default): a seeded permutation of the car
    /// colours every reset, as the paper's training harness did.
    pub randomize_colors: bool,
    /// Start-grid assignment.
    pub start_order: StartOrder,
    /// gym TimeLimit (default 1000). Reaching it sets `truncated`
    /// (docs/env.md#termination-and-truncation).
    pub max_episode_steps: u32,
    /// Render the 96×96 observations. Off saves ~all of the step time for agents that read only the
    /// privileged state (scripted baselines); observations are then empty.
    pub render_observations: bool,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            num_agents: 2,
            direction: Direction::Ccw,
            use_random_direction: true,
            backwards_flag: true,
            h_ratio: 0.25,
            use_ego_color: false,
            randomize_colors: false,
            start_order: StartOrder::Random,
            max_episode_steps: 1000,
            render_observations: true,
        }
    }
}

impl EnvConfig {
    /// Checks every field; the error names the field and the valid range.
    pub fn validate(&self) -> Result<(), EnvError> {
        if self.num_agents == 0 {
            return Err(EnvError::ZeroAgents);
        }
        if self.num_agents > MAX_AGENTS {
            return Err(EnvError::TooManyAgents {
                got: self.num_agents,
                max: MAX_AGENTS,
            });
        }
        if !(self.h_ratio.is_finite() && (0.0..=1.0).contains(&self.h_ratio)) {
            return Err(EnvError::InvalidConfig(format!(
                "h_ratio must be in [0, 1] (default 0.25), got {}",
                self.h_ratio
            )));
        }
        if self.max_episode_steps == 0 {
            return Err(EnvError::InvalidConfig(
                "max_episode_steps must be at least 1 (default 1000)".into(),
            ));
        }
        Ok(())
    }
}
