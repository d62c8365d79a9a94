//! `harness step-case`: one train step's inputs and outputs as files, so that another implementation
//! of the step can be held against this one (`scripts/reference/check_torch_step.py`,
//! `docs/dlc.md#checking-the-train-step`). The batch and the trainer are `bench-train`'s first step:
//! the synthetic replay and the config's initial weights.
//!
//! Files written into DIR (tensors in safetensors, f32, burn's layouts as in weights files):
//! - `before.safetensors`, `after.safetensors`: the weights before and after the step (weights files);
//! - `inputs.safetensors`: per shard `s` (config `grad_shards`), `shard{s}.images` [2, L, b, 3, S, S],
//!   `shard{s}.actions` [L, b, 2, 3], `shard{s}.rewards` [2, L, b], and the standard normals its pass
//!   draws, `shard{s}.noise.posterior` [L, M, n·stoch], `.state` [H, cells, n·stoch], `.action`
//!   [H, n·cells, 3] (`train::StepNoise`);
//! - `grads.safetensors`: each parameter's gradient of the step's objective, summed over the shards,
//!   before clipping;
//! - `case.json`: the config, the shards' sizes, the step's losses and gradient norms.

use crate::bench::synthetic_replay;
use crate::config::DlcConfig;
use crate::rng::Rng;
use crate::train::{StepMetrics, Trainer};
use crate::weights::{self, NamedParam, WeightsMeta};
use anyhow::{Context, Result};
use foundation::files::write_atomic;
use serde::Serialize;
use std::path::Path;

/// `case.json`.
#[derive(Clone, Debug, Serialize)]
pub struct StepCase {
    pub config: DlcConfig,
    /// Sequences in each shard, in shard order.
    pub shards: Vec<usize>,
    /// Train steps the trainer had taken before this one (Adam's step count, `actor_warmup`).
    pub steps_before: u64,
    pub metrics: StepMetrics,
}

fn tensor(name: String, shape: Vec<usize>, values: Vec<f32>) -> NamedParam {
    debug_assert_eq!(shape.iter().product::<usize>(), values.len());
    NamedParam {
        name,
        shape,
        values,
    }
}

/// Runs one train step of `cfg` on the CPU and writes its case into `dir` (created if missing).
pub fn write_step_case(cfg: &DlcConfig, dir: &Path) -> Result<StepCase> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let device = crate::device(cfg.device)?;
    let mut rng = Rng::new(cfg.seed);
    let replay = synthetic_replay(cfg, &mut rng);
    let batch = replay.sample(cfg.batch, cfg.seq_len, &mut rng);
    let mut tr = Trainer::new(cfg.clone(), device);
    let meta = |steps: u64| WeightsMeta {
        format: weights::FORMAT.into(),
        races_done: 0,
        train_steps: steps,
        config: cfg.clone(),
    };
    weights::save(&dir.join("before.safetensors"), &meta(0), &tr.nets)?;

    let (l, h, ks) = (
        cfg.seq_len,
        cfg.horizon,
        cfg.method.cell_agents() * cfg.stoch,
    );
    let px = [3, cfg.image_size, cfg.image_size];
    let mut inputs = vec![];
    let mut shards = vec![];
    for (s, (shard, noise)) in tr
        .step_inputs(&batch, &mut rng.clone())
        .into_iter()
        .enumerate()
    {
        let b = shard.b;
        shards.push(b);
        let name = |what: &str| format!("shard{s}.{what}");
        inputs.push(tensor(
            name("images"),
            [vec![2, l, b], px.to_vec()].concat(),
            shard.images,
        ));
        inputs.push(tensor(name("actions"), vec![l, b, 2, 3], shard.actions));
        inputs.push(tensor(name("rewards"), vec![2, l, b], shard.rewards));
        let cells = noise.state.len() / (h * ks);
        let m = noise.posterior.len() / (l * ks);
        inputs.push(tensor(
            name("noise.posterior"),
            vec![l, m, ks],
            noise.posterior,
        ));
        inputs.push(tensor(name("noise.state"), vec![h, cells, ks], noise.state));
        let rows = noise.action.len() / (h * 3);
        inputs.push(tensor(name("noise.action"), vec![h, rows, 3], noise.action));
    }
    let shards_json = serde_json::to_string(&serde_json::json!({ "shards": shards }))?;
    write_atomic(
        &dir.join("inputs.safetensors"),
        &weights::encode_tensors(&inputs, &shards_json)?,
    )?;

    let grads = tr.gradients(&batch, &mut rng.clone());
    let mut named = weights::named_grads("world", &tr.nets.world, &grads.world);
    named.extend(weights::named_grads("value", &tr.nets.value, &grads.value));
    named.extend(weights::named_grads("actor", &tr.nets.actor, &grads.actor));
    write_atomic(
        &dir.join("grads.safetensors"),
        &weights::encode_tensors(&named, &shards_json)?,
    )?;

    let steps_before = tr.steps;
    let metrics = tr.train_step(&batch, &mut rng);
    weights::save(&dir.join("after.safetensors"), &meta(tr.steps), &tr.nets)?;
    let case = StepCase {
        config: cfg.clone(),
        shards,
        steps_before,
        metrics,
    };
    write_atomic(
        &dir.join("case.json"),
        (serde_json::to_string_pretty(&case)? + "\n").as_bytes(),
    )?;
    Ok(case)
}
