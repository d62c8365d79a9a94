//! `harness step-case --method M --preset P --out DIR`: one train step's weights, batch, noise,
//! gradients, losses and updated weights as files, for another implementation of the step to be
//! checked against (`scripts/reference/check_torch_step.py`, docs/dlc.md#checking-the-train-step).

use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// individual, joint or dlc.
    #[arg(long, value_enum, default_value = "dlc")]
    pub method: dlc::Method,
    /// paper, long, quick or smoke.
    #[arg(long, value_enum, default_value_t = dlc::Preset::Quick)]
    pub preset: dlc::Preset,
    /// Master seed: the initial weights, the synthetic batch and the step's noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Override one config field, e.g. `--set actor_warmup=0` (repeatable; the keys are
    /// `config.json`'s).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Directory the case's files are written into (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    let cfg = dlc::commands::config(
        a.method,
        a.preset.name(),
        a.seed,
        &a.sets,
        dlc::config::Device::Cpu,
    )?;
    let case = dlc::step_case::write_step_case(&cfg, &a.out)?;
    let l = &case.metrics.losses;
    println!(
        "{}",
        serde_json::json!({
            "out": a.out,
            "method": cfg.method.name(),
            "preset": cfg.preset,
            "shards": case.shards,
            "model_loss": l.model_loss,
            "actor_loss": l.actor_loss,
            "value_loss": l.value_loss,
        })
    );
    Ok(())
}
