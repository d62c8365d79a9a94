//! Every hyperparameter of DLC and its baselines in one struct, with named presets.
//!
//! `paper` is the paper's appendix table, Algorithm 1 and the protocol's stages (`docs/dlc.md#presets`).
//! `long`, `quick` and `smoke` keep the same pipeline with smaller numbers; whatever preset runs, its full
//! config is written beside the outputs (`config.json`), so a smaller preset can never claim the
//! paper's numbers.

mod action_map;
mod device;
mod error;
mod geometry;
mod method;
mod overrides;
mod preset;
mod validate;

pub use action_map::ActionMap;
pub use device::Device;
pub use error::ConfigError;
pub use geometry::{ConvLayer, conv_geometry};
pub use method::Method;
pub use preset::Preset;

use serde::{Deserialize, Serialize};

fn one() -> usize {
    1
}

/// All hyperparameters. Field docs give the paper value; `docs/dlc.md` describes what each part does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DlcConfig {
    /// Preset name this config started from (informational; the fields are what counts).
    pub preset: String,
    pub method: Method,
    /// Master seed: every RNG of training derives from it (the seed plan's trainer streams, `foundation::seeds::trainer`).
    pub seed: u64,

    // ---- images and networks (docs/dlc.md#networks) ----
    /// Side of the square image the networks see; env frames (96) are block-averaged down to it.
    pub image_size: usize,
    /// Conv depth multiplier d: encoder channels d, 2d, 4d, 8d; decoder 4d, 2d, d, 3 (paper 32).
    pub cnn_depth: usize,
    /// Deterministic state per agent (paper 200; the joint model has 2× this).
    pub deter: usize,
    /// Stochastic state per agent (paper 30).
    pub stoch: usize,
    /// RSSM dense width per agent (paper: 600 joint = 2 × 300; individual 300).
    pub rssm_hidden: usize,
    /// Width of the reward / value / action MLPs (paper 400).
    pub head_units: usize,
    /// Minimum std of the RSSM Gaussians: std = softplus(x) + min_std (paper 0.1).
    pub min_std: f64,
    /// Run the joint cell in both agent orders and average (order independence,
    /// `docs/dlc.md#networks`).
    pub symmetrize: bool,

    // ---- losses (docs/dlc.md#representation-learning, docs/dlc.md#behaviour-learning) ----
    pub free_nats: f64,
    pub kl_scale: f64,
    /// Weights of the three embedding combinations (z¹,z²), (z¹,z̃²), (z̃¹,z²) for `dlc` (paper 2:1:1).
    pub combo_weights: [f64; 3],
    pub horizon: usize,
    pub gamma: f64,
    pub lambda: f64,
    pub model_lr: f64,
    pub value_lr: f64,
    pub actor_lr: f64,
    /// Adam ε **[choice]**: 1e-7, the TF/Keras default that Dreamer v1's optimizer used.
    pub adam_eps: f64,
    /// Global-norm gradient clipping per optimizer (paper 100).
    pub grad_clip: f64,
    /// Action model: mean = scale·tanh(m/scale) (Dreamer 5).
    pub action_mean_scale: f64,
    /// Action model: initial std (Dreamer 5): std = softplus(s + softplus⁻¹(init)) + min.
    pub action_init_std: f64,
    pub action_min_std: f64,
    /// Policy gas/brake → env pedals (paper preset: affine, `docs/dlc.md#networks`).
    #[serde(default)]
    pub action_map: ActionMap,
    /// Train steps at the start during which only the world and value models are updated **[choice]**
    /// (0 in `paper`): so the actor does not saturate before the model knows what driving pays
    /// (`docs/experiments.md#why-quicks-actor-settings`).
    #[serde(default)]
    pub actor_warmup: usize,
    /// Store each training race's first reward without the spawn credit (`docs/env.md#start-credit`)
    /// **[choice]**; scores keep it. Off in every preset
    /// (`docs/experiments.md#options-that-did-not-help`).
    #[serde(default)]
    pub drop_start_credit: bool,
    /// Weight of a penalty mean((m/s)²) on the action model's raw mean m (s = `action_mean_scale`)
    /// in the actor loss **[choice]**, to keep s·tanh(m/s) out of saturation. 0 in every preset
    /// (`docs/experiments.md#options-that-did-not-help`).
    #[serde(default)]
    pub action_mean_reg: f64,
    /// Weight η of an entropy bonus −η·H(π) on the actor loss **[choice]** (Dreamer v1 has none),
    /// H the one-sample estimate `ActorModel::sample_entropy`. 0 in every preset
    /// (`docs/experiments.md#options-that-did-not-help`).
    #[serde(default)]
    pub actor_entropy: f64,
    /// Bootstrap the λ-returns from a copy of the value model refreshed every this many train steps
    /// (Dreamer v2's slow critic) **[choice]**; 0 (Dreamer v1's live critic) in `paper`
    /// (`docs/experiments.md#the-slow-value-copy`). Must divide `train_steps`, so every checkpoint
    /// falls on a refresh and the copy needs no storage.
    #[serde(default)]
    pub value_target_every: usize,

    // ---- data and loop (docs/dlc.md#training-loop, docs/protocol.md) ----
    /// Sequences per batch (paper 50).
    pub batch: usize,
    /// Data-parallel shards of every train batch **[choice]** (computation, not algorithm): each
    /// shard's forward and backward run on rayon's threads and their gradients are summed; the
    /// losses stay the whole batch's (`docs/dlc.md#determinism`). The count changes which noise a
    /// sequence draws and the rounding, the thread count nothing
    /// (`docs/experiments.md#data-parallel-shards`). Absent from older configs, which ran 1.
    #[serde(default = "one")]
    pub grad_shards: usize,
    /// The GRU cell's gate arithmetic as one fused autodiff node (`fused::gru_gates`) instead of
    /// burn's 18 **[choice]** (computation, not algorithm): the same values and gradients, summed in
    /// another order, so curves differ from `false` in the rounding. On in every preset
    /// (`docs/experiments.md#fused-elu-and-gru-gates`). Absent from older configs, which ran `false`.
    #[serde(default)]
    pub fused_gru: bool,
    /// The ELU's exponential and the GRU gates' sigmoids and tanh by `kernels::vmath` instead of
    /// glibc's `expf`/`tanhf` **[choice]** (computation, not algorithm), in training and acting;
    /// within a few ulp, the same bits on every CPU. On in `long` only, so `quick`'s reference reruns
    /// (`docs/experiments.md#vector-exp-sigmoid-and-tanh`). Written to `config.json` only when on.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub simd_math: bool,
    /// The encoder's and decoder's convs as im2col / col2im + one GEMM per chunk of images
    /// (`conv_gemm`) instead of burn-flex's convs **[choice]** (computation, not algorithm): the same
    /// sums in another order. On in every preset (`docs/experiments.md#gemm-convs`). Absent from
    /// older configs, which ran `false`.
    #[serde(default)]
    pub gemm_convs: bool,
    /// With `gemm_convs`, the encoder's first and the decoder's last layer by `conv_gemm` with their
    /// strides instead of `kernels::conv`'s space-to-depth / sub-pixel form **[choice]** (computation,
    /// not algorithm). On in `long` only (`docs/experiments.md#direct-image-layers`). Written to
    /// `config.json` only when on.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub direct_convs: bool,
    /// Sequence length (paper 50).
    pub seq_len: usize,
    /// Train steps after every race (paper S = 200).
    pub train_steps: usize,
    /// Self-play training races K (paper 500).
    pub races: usize,
    /// Env steps per race (paper T = 1000).
    pub race_steps: u32,
    /// Agent acts every `action_repeat` env steps, rewards summed (paper 1).
    pub action_repeat: usize,
    /// Random-action races that fill the replay first (paper 5).
    pub prefill_races: usize,
    /// Exploration noise std added to the sampled action while training (Dreamer 0.3, clipped).
    pub expl_noise: f64,
    /// Keep at most this many races in replay (oldest dropped) **[choice]**: the paper's 500 races of
    /// 96×96 frames (27 GB) do not fit a 24 GB machine, so `paper` keeps the newest 200 (11 GB).
    pub replay_races: usize,
    /// Checkpoint stages, in races trained (`docs/protocol.md`: 0, 50, …, 500).
    pub checkpoint_every: usize,
    /// A resumable checkpoint is also written after every `resume_every` races (kill -9 loses at most
    /// that many races of work; 1 = every race).
    pub resume_every: usize,
    /// The device the training runs on. Absent from the `config.json` of a CPU run, so every
    /// config written before the field existed reads as what it ran. It changes the numbers
    /// (other kernels, other rounding), so it is part of a run's identity.
    #[serde(default, skip_serializing_if = "Device::is_cpu")]
    pub device: Device,
}

impl DlcConfig {
    /// The paper's numbers and the protocol's stages (`docs/dlc.md#presets`, `docs/protocol.md`).
    pub fn paper(method: Method, seed: u64) -> Self {
        Self {
            preset: "paper".into(),
            method,
            seed,
            image_size: 96,
            cnn_depth: 32,
            deter: 200,
            stoch: 30,
            rssm_hidden: 300,
            head_units: 400,
            min_std: 0.1,
            symmetrize: true,
            free_nats: 3.0,
            kl_scale: 1.0,
            combo_weights: [2.0, 1.0, 1.0],
            horizon: 15,
            gamma: 0.99,
            lambda: 0.95,
            model_lr: 6e-4,
            value_lr: 6e-4,
            actor_lr: 8e-5,
            adam_eps: 1e-7,
            grad_clip: 100.0,
            action_mean_scale: 5.0,
            action_init_std: 5.0,
            action_min_std: 1e-4,
            action_map: ActionMap::Affine,
            actor_warmup: 0,
            drop_start_credit: false,
            action_mean_reg: 0.0,
            actor_entropy: 0.0,
            value_target_every: 0,
            batch: 50,
            grad_shards: 2,
            fused_gru: true,
            simd_math: false,
            gemm_convs: true,
            direct_convs: false,
            seq_len: 50,
            train_steps: 200,
            races: 500,
            race_steps: 1000,
            action_repeat: 1,
            prefill_races: 5,
            expl_noise: 0.3,
            replay_races: 200,
            checkpoint_every: 50,
            resume_every: 1,
            device: Device::Cpu,
        }
    }

    /// A real training on 2 cores in minutes per run: 32×32 images, small networks, 400-step races
    /// with action repeat 2, 60 train steps per race, 60 races. Its actor settings (`action_init_std`,
    /// `action_map`, `actor_warmup`, `actor_lr`, `train_steps`, `value_target_every`) are
    /// **[choice]**s that make the actor learn to drive at this budget (`docs/dlc.md#presets`,
    /// `docs/experiments.md#why-quicks-actor-settings`).
    pub fn quick(method: Method, seed: u64) -> Self {
        Self {
            preset: "quick".into(),
            image_size: 32,
            cnn_depth: 8,
            deter: 64,
            stoch: 16,
            rssm_hidden: 64,
            head_units: 64,
            horizon: 10,
            batch: 12,
            seq_len: 16,
            train_steps: 60,
            races: 60,
            race_steps: 400,
            action_repeat: 2,
            prefill_races: 2,
            model_lr: 1e-3,
            value_lr: 1e-3,
            actor_lr: 4e-4,
            action_init_std: 1.0,
            action_map: ActionMap::Clip,
            actor_warmup: 240,
            value_target_every: 60,
            replay_races: 1000,
            checkpoint_every: 12,
            resume_every: 1,
            ..Self::paper(method, seed)
        }
    }

    /// The protocol's length at `quick`'s size (`docs/dlc.md#presets`): `quick`'s networks, images,
    /// train steps per race, race length and learning rates, over the paper's 500 races with its
    /// stages every 50, on the kernels `simd_math` and `direct_convs` (`quick` keeps them off, so its
    /// committed reference reruns bit for bit).
    pub fn long(method: Method, seed: u64) -> Self {
        Self {
            preset: "long".into(),
            races: 500,
            checkpoint_every: 50,
            simd_math: true,
            direct_convs: true,
            ..Self::quick(method, seed)
        }
    }

    /// Under a minute, for CI: tiny networks, a handful of steps. Not expected to learn.
    pub fn smoke(method: Method, seed: u64) -> Self {
        Self {
            preset: "smoke".into(),
            image_size: 32,
            cnn_depth: 4,
            deter: 16,
            stoch: 4,
            rssm_hidden: 16,
            head_units: 16,
            horizon: 4,
            batch: 3,
            seq_len: 6,
            train_steps: 2,
            races: 2,
            race_steps: 40,
            action_repeat: 2,
            prefill_races: 1,
            value_target_every: 2,
            replay_races: 1000,
            checkpoint_every: 1,
            resume_every: 1,
            ..Self::paper(method, seed)
        }
    }

    pub fn preset(name: &str, method: Method, seed: u64) -> Result<Self, ConfigError> {
        match name {
            "paper" => Ok(Self::paper(method, seed)),
            "quick" => Ok(Self::quick(method, seed)),
            "long" => Ok(Self::long(method, seed)),
            "smoke" => Ok(Self::smoke(method, seed)),
            _ => Err(ConfigError::UnknownPreset(name.to_string())),
        }
    }

    /// The presets' names ([`Preset`]).
    pub const PRESETS: [&'static str; 4] = ["paper", "long", "quick", "smoke"];

    /// Embedding size of one encoder (8d·side², the last conv's output flattened).
    pub fn embed_size(&self) -> usize {
        let (enc, _) = conv_geometry(self.image_size).expect("validated image size");
        let mut side = self.image_size;
        for l in enc {
            side = (side - l.kernel) / l.stride + 1;
        }
        8 * self.cnn_depth * side * side
    }

    /// Feature of one agent for the heads: deter + stoch (paper 230).
    pub fn feat_size(&self) -> usize {
        self.deter + self.stoch
    }

    /// Agent steps in one race.
    pub fn agent_steps(&self) -> usize {
        (self.race_steps as usize).div_ceil(self.action_repeat)
    }

    /// True when a run trained with `self` may be continued as `new`: every field equal except
    /// `races`, which may grow (`harness train … --set races=60` on a 30-race directory trains 30
    /// more). Every race and train step draws from streams derived from (seed, purpose, race), so the
    /// continued run equals a 60-race run from scratch (tested).
    pub fn extended_by(&self, new: &DlcConfig) -> bool {
        new.races >= self.races
            && DlcConfig {
                races: new.races,
                ..self.clone()
            } == *new
    }

    /// The fields whose values differ from `other`'s, as `key: self → other` (in key order), for an
    /// error that says what changed.
    pub fn differences(&self, other: &DlcConfig) -> Vec<String> {
        // `device` is omitted from a CPU config's JSON (config.json stays as before); compare it
        // on both sides all the same.
        let json = |c: &DlcConfig| {
            let mut v = serde_json::to_value(c).expect("config serialises");
            v["device"] = c.device.name().into();
            v
        };
        foundation::files::field_changes(&json(self), &json(other))
            .iter()
            .map(|c| c.to_string())
            .collect()
    }

    /// This config on `device`. On wgpu the flex-only kernels are off (`fused_gru`, `simd_math`,
    /// `gemm_convs`, `direct_convs`:
    /// burn's composition runs there), so that `config.json` records what ran.
    pub fn on_device(mut self, device: Device) -> Self {
        self.device = device;
        if device == Device::Wgpu {
            self.fused_gru = false;
            self.simd_math = false;
            self.gemm_convs = false;
            self.direct_convs = false;
        }
        self
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("config serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_apply_and_bad_ones_say_why() {
        let base = DlcConfig::quick(Method::Dlc, 3);
        let c = base
            .with_overrides(&[
                "actor_lr=4e-4",
                "races=7",
                "combo_weights=[1,1,1]",
                "preset=mine",
            ])
            .unwrap();
        assert_eq!(
            (c.actor_lr, c.races, c.combo_weights),
            (4e-4, 7, [1.0, 1.0, 1.0])
        );
        assert_eq!(
            (c.preset.as_str(), c.method, c.seed),
            ("mine", Method::Dlc, 3)
        );
        assert_eq!(base.with_overrides::<&str>(&[]).unwrap(), base);
        let msg = |sets: &[&str]| base.with_overrides(sets).unwrap_err().to_string();
        let e = msg(&["actor_rate=1"]);
        assert!(e.contains("unknown key") && e.contains("actor_lr"), "{e}");
        assert!(msg(&["seed=1"]).contains("unknown key"));
        let e = msg(&["races=many"]);
        assert!(e.contains("races=many") && e.contains("races=60"), "{e}");
        assert!(matches!(
            base.with_overrides(&["races=many"]),
            Err(ConfigError::BadOverride { set, .. }) if set == "races=many"
        ));
        assert_eq!(
            base.with_overrides(&["batch=0"]),
            Err(ConfigError::Invalid("batch must be at least 1".into()))
        );
        assert!(msg(&["batch"]).contains("KEY=VALUE"));
    }

    #[test]
    fn action_maps_send_policy_actions_to_pedals_and_back() {
        let a = [0.3f32, -0.6, -0.2];
        let cases = [
            (ActionMap::Affine, [0.3, 0.2, 0.4]),
            (ActionMap::Clip, [0.3, 0.0, 0.0]),
        ];
        for (map, want) in cases {
            let env = map.to_env(a);
            for (g, w) in env.iter().zip(want) {
                assert!((g - w).abs() < 1e-6, "{map:?}: {env:?} != {want:?}");
            }
            // from_env inverts to_env wherever to_env is one-to-one (a pressed pedal).
            let back = map.from_env(0.3, 0.8, 0.5);
            let again = map.to_env(back);
            for (g, w) in again.iter().zip([0.3, 0.8, 0.5]) {
                assert!((g - w).abs() < 1e-6, "{map:?}: {again:?}");
            }
            // Out-of-range policy actions are clamped into the env's box.
            assert_eq!(map.to_env([-3.0, 5.0, 5.0]), [-1.0, 1.0, 1.0]);
        }
        assert_eq!(serde_json::to_string(&ActionMap::Clip).unwrap(), "\"clip\"");
    }

    #[test]
    fn presets_validate_and_roundtrip() {
        let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
        assert_eq!(names, DlcConfig::PRESETS);
        assert_eq!(Preset::parse("long").unwrap(), Preset::Long);
        assert!(Preset::parse("medium").is_err());
        for p in DlcConfig::PRESETS {
            for m in Method::ALL {
                let c = DlcConfig::preset(p, m, 7).unwrap();
                c.validate().unwrap();
                let back: DlcConfig = serde_json::from_str(&c.to_json()).unwrap();
                assert_eq!(back, c);
            }
        }
    }

    #[test]
    fn the_device_is_recorded_only_off_the_cpu_and_is_part_of_the_identity() {
        let cpu = DlcConfig::quick(Method::Dlc, 7);
        assert!(
            !cpu.to_json().contains("device"),
            "a CPU config.json is as before"
        );
        let gpu = cpu.clone().on_device(Device::Wgpu);
        assert!(gpu.to_json().contains("\"device\": \"wgpu\""));
        // What runs there: burn's own ops in place of the flex-only kernels.
        assert!(!gpu.fused_gru && !gpu.simd_math && !gpu.gemm_convs && !gpu.direct_convs);
        let back: DlcConfig = serde_json::from_str(&gpu.to_json()).unwrap();
        assert_eq!(back, gpu);
        assert!(!cpu.extended_by(&gpu) && !gpu.extended_by(&cpu));
        for (a, b) in [(&cpu, &gpu), (&gpu, &cpu)] {
            let d = a.differences(b);
            assert!(d.iter().any(|l| l.starts_with("device:")), "{d:?}");
        }
        let e = Device::parse("tpu").unwrap_err();
        assert_eq!(e, ConfigError::UnknownDevice("tpu".into()));
        assert!(e.to_string().contains("cpu, wgpu"));
    }

    #[test]
    fn a_config_written_before_the_computation_fields_reads_as_what_it_ran() {
        let c = DlcConfig::quick(Method::Dlc, 7);
        let mut v: serde_json::Value = serde_json::from_str(&c.to_json()).unwrap();
        let obj = v.as_object_mut().unwrap();
        obj.remove("grad_shards").unwrap();
        obj.remove("fused_gru").unwrap();
        obj.remove("gemm_convs").unwrap();
        obj.remove("value_target_every").unwrap();
        let old: DlcConfig = serde_json::from_value(v).unwrap();
        assert_eq!(
            (old.grad_shards, old.fused_gru, old.gemm_convs),
            (1, false, false)
        );
        assert_eq!(old.value_target_every, 0, "the live value model bootstraps");
        assert!(!old.simd_math && !old.direct_convs);
        assert!(!c.to_json().contains("simd_math"), "written only when on");
        assert!(
            !c.to_json().contains("direct_convs"),
            "written only when on"
        );
    }

    #[test]
    fn paper_matches_spec() {
        let c = DlcConfig::paper(Method::Dlc, 0);
        assert_eq!(
            (
                c.image_size,
                c.deter,
                c.stoch,
                c.feat_size(),
                c.embed_size()
            ),
            (96, 200, 30, 230, 1024)
        );
        assert_eq!(
            (c.train_steps, c.batch, c.seq_len, c.horizon, c.race_steps),
            (200, 50, 50, 15, 1000)
        );
        assert_eq!(
            (c.model_lr, c.value_lr, c.actor_lr, c.free_nats, c.grad_clip),
            (6e-4, 6e-4, 8e-5, 3.0, 100.0)
        );
        assert_eq!(
            (
                c.gamma,
                c.lambda,
                c.prefill_races,
                c.checkpoint_every,
                c.races
            ),
            (0.99, 0.95, 5, 50, 500)
        );
    }
}
