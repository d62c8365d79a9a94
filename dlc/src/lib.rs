//! Deep Latent Competition (Schwarting et al., CoRL 2020) and its two baselines, on burn.
//!
//! DLC is Dreamer v1 extended to two agents: a world model learned from both cars' pixels (a joint
//! RSSM, with an observer head that predicts the opponent's embedding from the ego image), and an
//! action model learned by imagined self-play through that model. `docs/dlc.md` describes what is
//! implemented (its sections are cited throughout), and every choice the paper leaves open is marked
//! **[choice]** where the code makes it.
//!
//! Map: [`config`] (hyperparameters and presets) → [`nets`], [`rssm`], [`model`] (networks) →
//! [`train`] (losses and one train step) with [`optim`] (Adam, global-norm clipping), [`replay`] and
//! [`flops`] (the step's FLOP count) and [`rng`] (the trainer's random streams) →
//! [`agent`] (acting) → [`train_loop`] (Algorithm 1) with [`checkpoint`] (exact resume) and [`weights`] (the parameters as safetensors).
//! [`kernels`] holds the faster CPU forms of burn ops (same maths). A trained DLC outside
//! training: [`checkpoint_agent`] (the `checkpoint:` and `baseline:` agents) with
//! [`baseline_set`] (the committed sets of trained agents), [`bench`] and
//! [`profile`] (train-step timings and phases), [`imagine`] (the open-loop prediction figure),
//! [`step_case`] (one train step as files) and [`commands`] (what the harness's `train`,
//! `bench-train` and `imagine` subcommands call).

pub mod agent;
pub mod alloc;
pub mod baseline_set;
pub mod bench;
pub mod checkpoint;
pub mod checkpoint_agent;
pub mod commands;
pub mod config;
pub mod flops;
pub mod imagine;
pub mod kernels;
pub mod model;
pub mod nets;
pub mod optim;
pub mod profile;
pub mod replay;
pub mod rng;
pub mod rssm;
pub mod shards;
pub mod step_case;
pub mod train;
pub mod train_loop;
pub mod weights;

pub use config::{ActionMap, ConfigError, DlcConfig, Method, Preset};

use burn::tensor::Device;

/// The CPU device training and acting use: burn's pure-Rust `flex` backend with autodiff.
pub fn default_device() -> Device {
    Device::flex().autodiff()
}

/// The compute device of `choice` (`docs/dlc.md#devices`). `wgpu` needs a build with the `gpu`
/// feature; without it, an error that says how to build one.
pub fn device(choice: config::Device) -> anyhow::Result<Device> {
    match choice {
        config::Device::Cpu => Ok(default_device()),
        #[cfg(feature = "gpu")]
        config::Device::Wgpu => {
            Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice).autodiff())
        }
        #[cfg(not(feature = "gpu"))]
        config::Device::Wgpu => anyhow::bail!(
            "--device wgpu: this harness was built without its GPU backend; build it with \
             `cargo build --release -p harness --features gpu` (burn's wgpu backend: Vulkan, Metal \
             or DX12) and run target/release/harness"
        ),
    }
}

/// The line `train` and `bench-train` print on a GPU device: what runs there.
pub fn device_note(cfg: &DlcConfig) -> Option<String> {
    (cfg.device == config::Device::Wgpu).then(|| {
        "device wgpu: the flex-only kernels (fused GRU gates and ELU, GEMM convs) are off and burn's \
         own ops run in their place (config.json: fused_gru false, gemm_convs false; docs/dlc.md#devices)"
            .to_string()
    })
}
