//! What a config, a `--set` override or a name can get wrong.

/// What is wrong with a method, device or preset name, a `--set` override, or a config's field.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    #[error("unknown method {0:?}: expected individual, joint or dlc")]
    UnknownMethod(String),
    #[error("unknown device {0:?}; valid devices: {valid}", valid = super::Device::NAMES.join(", "))]
    UnknownDevice(String),
    #[error("unknown preset {0:?}: expected paper, long, quick or smoke")]
    UnknownPreset(String),
    /// A `--set KEY=VALUE` that names no field or gives it a value of the wrong type.
    #[error("--set {set:?}: {why}")]
    BadOverride { set: String, why: String },
    /// A field out of its range; the message names the field.
    #[error("{0}")]
    Invalid(String),
}
