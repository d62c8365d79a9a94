//! The device a training runs on.

use super::ConfigError;
use serde::{Deserialize, Serialize};

/// The device a training runs on (`docs/dlc.md#devices`): burn's flex backend on the CPU, or burn's
/// wgpu backend (Vulkan, Metal, DX12) in a build with the `gpu` feature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Device {
    #[default]
    Cpu,
    Wgpu,
}

impl Device {
    pub const NAMES: [&'static str; 2] = ["cpu", "wgpu"];

    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "cpu" => Ok(Device::Cpu),
            "wgpu" => Ok(Device::Wgpu),
            other => Err(ConfigError::UnknownDevice(other.to_string())),
        }
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    pub fn is_cpu(&self) -> bool {
        *self == Device::Cpu
    }
}
