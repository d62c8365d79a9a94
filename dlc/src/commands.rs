//! Entry points of the harness subcommands `train`, `bench-train` and `imagine` (the harness parses
//! arguments and writes files; the work is here).

use crate::bench::{BenchResult, bench_train};
use crate::config::{Device, DlcConfig, Method};
use crate::imagine::Image;
use crate::train_loop::{McrEnv, RaceEnv, TrainOptions, TrainSummary, train};
use anyhow::Result;

/// The config of `--method M --preset P --seed S [--set KEY=VALUE ...] [--device D]`.
pub fn config(
    method: Method,
    preset: &str,
    seed: u64,
    sets: &[String],
    device: Device,
) -> Result<DlcConfig> {
    let c = DlcConfig::preset(preset, method, seed)?.with_overrides(sets)?;
    Ok(c.on_device(device))
}

/// `harness train --method M --preset P --seed S --out DIR`: runs or resumes Algorithm 1 in DIR.
pub fn train_command(cfg: &DlcConfig, opts: &mut TrainOptions) -> Result<TrainSummary> {
    let steps = cfg.race_steps;
    train(cfg, opts, &mut || {
        Ok(Box::new(McrEnv::training(steps)?) as Box<dyn RaceEnv>)
    })
}

/// `harness bench-train --method M --preset P [--steps N] [--profile] --json`.
pub fn bench_command(cfg: &DlcConfig, steps: usize, profile: bool) -> Result<BenchResult> {
    let device = crate::device(cfg.device)?;
    if let Some(note) = crate::device_note(cfg) {
        eprintln!("{note}");
    }
    Ok(bench_train(cfg, steps.max(1), profile, device))
}

/// `harness imagine --checkpoint SPEC --track-seed S --context C --horizon H`: the figure's pixels.
pub fn imagine_command(
    checkpoint: &str,
    track_seed: u64,
    context: usize,
    horizon: usize,
    device: Device,
) -> Result<Image> {
    let policy = crate::checkpoint_agent::load_policy_on(checkpoint, device)?;
    let mut envr = McrEnv::training(((context + horizon) * policy.cfg.action_repeat) as u32)?;
    crate::imagine::imagine(&policy, &mut envr, track_seed, context, horizon)
}
