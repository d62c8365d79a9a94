//! Every hyperparameter of DLC and its baselines in one struct, with named presets.
//!
//! `paper` is the paper's appendix table, Algorithm 1 and the protocol's stages (`docs/dlc.md#presets`).
//! `quick` and `smoke` keep the same pipeline with smaller numbers; whatever preset runs, its full
//! config is written beside the outputs (`config.json`), so a smaller preset can never claim the
//! paper's numbers.

use serde::{Deserialize, Serialize};

/// Which of the three methods (`docs/dlc.md#the-three-methods`). One code path; this switch picks the
/// transition and the inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash, PartialOrd, Ord)]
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

fn one() -> usize {
    1
}

/// One conv / transposed-conv layer: kernel, stride, output padding (transposed only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ConvLayer {
    pub kernel: usize,
    pub stride: usize,
    #[serde(default)]
    pub out_pad: usize,
}

const fn cl(kernel: usize, stride: usize, out_pad: usize) -> ConvLayer {
    ConvLayer {
        kernel,
        stride,
        out_pad,
    }
}

/// Encoder and decoder layer geometry for an image size.
///
/// * 96 (paper, `docs/dlc.md#networks`): encoder k4 s3, k4 s2 ×3 → 31, 14, 6, 2 (2×2×8d = 1024 for
///   d = 32); decoder 1 → k5 s2 → 5 → k5 s2 → 13 → k6 s2 (+output_padding 1 **[choice]**: the table's
///   31 is unreachable otherwise) → 31 → k6 s3 → 96.
/// * 32 (`quick`, `smoke`: the env's 96×96 frame block-averaged 3×3) **[choice]**: encoder k4 s2 ×3 then
///   k2 s1 → 15, 6, 2, 1 (1×1×8d); decoder 1 → k2 s1 → 2 → k4 s2 → 6 → k4 s2 → 14 → k6 s2 → 32. Same
///   number of layers as the paper so the code path is the same; this decoder costs about a third of
///   Dreamer's 64 px stack adapted to 32 (`docs/experiments.md#the-32-px-decoder`).
pub fn conv_geometry(image_size: usize) -> Option<([ConvLayer; 4], [ConvLayer; 4])> {
    match image_size {
        96 => Some((
            [cl(4, 3, 0), cl(4, 2, 0), cl(4, 2, 0), cl(4, 2, 0)],
            [cl(5, 2, 0), cl(5, 2, 0), cl(6, 2, 1), cl(6, 3, 0)],
        )),
        32 => Some((
            [cl(4, 2, 0), cl(4, 2, 0), cl(4, 2, 0), cl(2, 1, 0)],
            [cl(2, 1, 0), cl(4, 2, 0), cl(4, 2, 0), cl(6, 2, 0)],
        )),
        _ => None,
    }
}

/// What is wrong with a method, device or preset name, a `--set` override, or a config's field.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    #[error("unknown method {0:?}: expected individual, joint or dlc")]
    UnknownMethod(String),
    #[error("unknown device {0:?}; valid devices: cpu, wgpu")]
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

    pub const PRESETS: [&'static str; 4] = ["paper", "long", "quick", "smoke"];

    /// Applies `KEY=VALUE` overrides (`harness train --set actor_lr=4e-4 --set races=40`): VALUE is read
    /// as JSON (numbers, booleans, `[2,1,1]`), else as a string. An unknown key or a value of the wrong
    /// type is an error naming the valid keys; the result is validated. `method` and `seed` have their
    /// own flags and cannot be set here. The overridden config is what `config.json` records.
    pub fn with_overrides<S: AsRef<str>>(&self, sets: &[S]) -> Result<Self, ConfigError> {
        if sets.is_empty() {
            return Ok(self.clone());
        }
        let mut v = serde_json::to_value(self).expect("config serialises");
        let obj = v.as_object_mut().expect("config is an object");
        // A field `config.json` leaves out at its default can be set too.
        obj.entry("simd_math").or_insert(self.simd_math.into());
        obj.entry("direct_convs")
            .or_insert(self.direct_convs.into());
        let keys: Vec<String> = obj
            .keys()
            .filter(|k| !matches!(k.as_str(), "method" | "seed"))
            .cloned()
            .collect();
        let mut out = self.clone();
        for set in sets {
            let set = set.as_ref();
            let bad = |why: String| ConfigError::BadOverride {
                set: set.to_string(),
                why,
            };
            let (key, val) = set
                .split_once('=')
                .ok_or_else(|| bad("expected KEY=VALUE".into()))?;
            let key = key.trim();
            if !keys.iter().any(|k| k == key) {
                return Err(bad(format!(
                    "unknown key {key:?}; valid keys: {}",
                    keys.join(", ")
                )));
            }
            let val = serde_json::from_str(val.trim())
                .unwrap_or_else(|_| serde_json::Value::String(val.trim().to_string()));
            let old = obj.insert(key.to_string(), val);
            // Parse after every key, so a bad value's error names its key.
            out = serde_json::from_value(serde_json::Value::Object(obj.clone())).map_err(|e| {
                let was = old.map(|o| o.to_string()).unwrap_or_default();
                bad(format!("{e} (the preset has {key}={was})"))
            })?;
        }
        out.validate()?;
        Ok(out)
    }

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

    /// Every field checked; the message names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if conv_geometry(self.image_size).is_none() {
            return Err(ConfigError::Invalid(format!(
                "image_size must be 96 or 32 (got {})",
                self.image_size
            )));
        }
        let pos = [
            ("cnn_depth", self.cnn_depth),
            ("deter", self.deter),
            ("stoch", self.stoch),
            ("rssm_hidden", self.rssm_hidden),
            ("head_units", self.head_units),
            ("horizon", self.horizon),
            ("batch", self.batch),
            ("seq_len", self.seq_len),
            ("action_repeat", self.action_repeat),
            ("replay_races", self.replay_races),
            ("checkpoint_every", self.checkpoint_every),
            ("resume_every", self.resume_every),
            ("race_steps", self.race_steps as usize),
        ];
        for (name, v) in pos {
            if v == 0 {
                return Err(ConfigError::Invalid(format!("{name} must be at least 1")));
            }
        }
        // Sizes far beyond `paper`'s are refused before anything is allocated: a typo, or a hostile
        // weights file, would otherwise abort the process on an allocation of hundreds of GB.
        let max = [
            ("cnn_depth", self.cnn_depth, 256),
            ("deter", self.deter, 2048),
            ("stoch", self.stoch, 2048),
            ("rssm_hidden", self.rssm_hidden, 2048),
            ("head_units", self.head_units, 2048),
            ("horizon", self.horizon, 1000),
            ("batch", self.batch, 4096),
            ("seq_len", self.seq_len, 10_000),
            ("action_repeat", self.action_repeat, 1000),
            ("race_steps", self.race_steps as usize, 1_000_000),
        ];
        for (name, v, most) in max {
            if v > most {
                return Err(ConfigError::Invalid(format!(
                    "{name} must be at most {most} (got {v})"
                )));
            }
        }
        if !(1..=self.batch).contains(&self.grad_shards) {
            return Err(ConfigError::Invalid(format!(
                "grad_shards must be between 1 and batch ({}) (got {})",
                self.batch, self.grad_shards
            )));
        }
        if self.value_target_every > 0 && !self.train_steps.is_multiple_of(self.value_target_every)
        {
            return Err(ConfigError::Invalid(format!(
                "value_target_every ({}) must divide train_steps ({}) or be 0 (off): a checkpoint between races must fall on a refresh of the target copy",
                self.value_target_every, self.train_steps
            )));
        }
        if self.horizon < 2 {
            return Err(ConfigError::Invalid(
                "horizon must be at least 2 (λ-returns need a bootstrap step)".into(),
            ));
        }
        if self.prefill_races == 0 {
            return Err(ConfigError::Invalid(
                "prefill_races must be at least 1 (training needs data)".into(),
            ));
        }
        if self.seq_len > self.agent_steps() + 1 {
            return Err(ConfigError::Invalid(format!(
                "seq_len {} is longer than a race ({} agent steps + the first frame)",
                self.seq_len,
                self.agent_steps()
            )));
        }
        for (name, v) in [("gamma", self.gamma), ("lambda", self.lambda)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(ConfigError::Invalid(format!(
                    "{name} must be in [0, 1] (got {v})"
                )));
            }
        }
        for (name, v) in [
            ("model_lr", self.model_lr),
            ("value_lr", self.value_lr),
            ("actor_lr", self.actor_lr),
            ("grad_clip", self.grad_clip),
            ("min_std", self.min_std),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::Invalid(format!(
                    "{name} must be a positive number (got {v})"
                )));
            }
        }
        for (name, v) in [
            ("action_mean_reg", self.action_mean_reg),
            ("actor_entropy", self.actor_entropy),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::Invalid(format!(
                    "{name} must be 0 (off) or a positive number (got {v})"
                )));
            }
        }
        Ok(())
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
