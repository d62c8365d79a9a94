//! The policy's pedal outputs → the env's pedals.

use serde::{Deserialize, Serialize};

/// How the policy's [−1, 1] gas and brake outputs become the env's [0, 1] pedals (steering is [−1, 1] in
/// both). The paper is silent; Dreamer's `NormalizeActions` wrapper is affine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ActionMap {
    /// (a + 1)/2 (**[choice]**, Dreamer's wrapper; `docs/dlc.md#networks`): a zero-mean policy presses
    /// both pedals half-way, and a half-braked car barely moves.
    #[default]
    Affine,
    /// max(a, 0) **[choice]**: a zero-mean policy releases each pedal half of the time, so an
    /// untrained car moves and the replay holds tile rewards. `quick`'s
    /// (`docs/experiments.md#why-quicks-actor-settings`).
    Clip,
}

impl ActionMap {
    /// Policy space → env action (steer, gas, brake).
    pub fn to_env(self, a: [f32; 3]) -> [f32; 3] {
        let affine = |x: f32| ((x + 1.0) / 2.0).clamp(0.0, 1.0);
        let clip = |x: f32| x.clamp(0.0, 1.0);
        let (gas, brake) = match self {
            ActionMap::Affine => (affine(a[1]), affine(a[2])),
            ActionMap::Clip => (clip(a[1]), clip(a[2])),
        };
        [a[0].clamp(-1.0, 1.0), gas, brake]
    }

    /// Env action → policy space: the inverse of [`Self::to_env`] (for `Clip`, the preimage of pedal p
    /// is taken to be p itself; a released pedal maps to 0). Used for the privileged opponent action of
    /// `joint` when the opponent is not a DLC agent.
    pub fn from_env(self, steer: f64, gas: f64, brake: f64) -> [f32; 3] {
        let affine = |x: f64| (2.0 * x - 1.0).clamp(-1.0, 1.0) as f32;
        let clip = |x: f64| x.clamp(0.0, 1.0) as f32;
        let (g, b) = match self {
            ActionMap::Affine => (affine(gas), affine(brake)),
            ActionMap::Clip => (clip(gas), clip(brake)),
        };
        [steer.clamp(-1.0, 1.0) as f32, g, b]
    }
}
