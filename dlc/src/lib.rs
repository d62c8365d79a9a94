//! Deep Latent Competition (Schwarting et al., CoRL 2020) and its two baselines, on burn.
//!
//! DLC is Dreamer v1 extended to two agents: a world model learned from both cars' pixels (a joint
//! RSSM, with an observer head that predicts the opponent's embedding from the ego image), and an
//! action model learned by imagined self-play through that model. `docs/dlc.md` describes what is
//! implemented (its sections are cited throughout), and every choice the paper leaves open is marked
//! **[choice]** where the code makes it.
//!
//! Map: [`config`] (hyperparameters and presets) → [`nets`], [`rssm`], [`model`] (networks) →
//! [`train`] (losses and one train step) with [`optim`] (Adam, global-norm clipping) and [`replay`] →
//! [`agent`] (acting) → [`train_loop`] (Algorithm 1) with [`checkpoint`] (exact resume) and [`weights`] (the parameters as safetensors).
//! [`kernels`] holds the faster CPU forms of burn ops (same maths); [`harness_api`] what the
//! harness calls (subcommands, the `checkpoint:` agent, benchmarks, the imagination figure).

pub mod agent;
pub mod alloc;
pub mod checkpoint;
pub mod config;
pub mod files;
pub mod harness_api;
pub mod kernels;
pub mod model;
pub mod nets;
pub mod optim;
pub mod replay;
pub mod rssm;
pub mod seeds;
pub mod shards;
pub mod train;
pub mod train_loop;
pub mod weights;

pub use config::{ActionMap, DlcConfig, Method};

use burn::tensor::Device;

/// The compute device: burn's pure-Rust `flex` CPU backend with autodiff. With the `gpu` feature and
/// `MCR_DLC_DEVICE=wgpu`, burn's wgpu backend instead.
pub fn default_device() -> Device {
    #[cfg(feature = "gpu")]
    if std::env::var("MCR_DLC_DEVICE").as_deref() == Ok("wgpu") {
        return Device::wgpu(burn::tensor::DeviceKind::DefaultDevice).autodiff();
    }
    Device::flex().autodiff()
}
