//! `harness train --method individual|joint|dlc --preset paper|quick|smoke --seed S --out DIR`:
//! DLC's Algorithm 1 (the `dlc` crate does the work). Rerunning the same command on the same DIR
//! resumes from its last checkpoint and ends as an uninterrupted run would. Rerunning it with
//! `--set races=N` for a larger N trains a finished run longer, to what an N-race run would give.

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// individual, joint or dlc.
    #[arg(long, value_enum)]
    pub method: dlc::Method,
    /// paper, long, quick or smoke (the full config is written to DIR/config.json).
    #[arg(long, value_enum, default_value_t = dlc::Preset::Quick)]
    pub preset: dlc::Preset,
    /// Training seed: every random draw of the run (weights, tracks, noise, minibatches) derives
    /// from it.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory: config.json, train.csv, checkpoints/, episodes/ (an existing one resumes).
    #[arg(long)]
    pub out: PathBuf,
    /// One log line per race on stderr instead of the progress bar.
    #[arg(long)]
    pub log: bool,
    /// Override one config field, e.g. `--set actor_lr=4e-4 --set races=40` (repeatable; the keys
    /// are those of `config.json`, which records the result).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// cpu, or wgpu (burn's GPU backend, in a build with `--features gpu`; docs/dlc.md#devices).
    #[arg(long, value_enum, default_value_t = dlc::config::Device::Cpu)]
    pub device: dlc::config::Device,
}

pub fn run(a: Args) -> Result<()> {
    let cfg = dlc::commands::config(a.method, a.preset.name(), a.seed, &a.sets, a.device)?;
    let mut opts = dlc::train_loop::TrainOptions::new(&a.out);
    opts.progress = a.log;
    if !a.log {
        let bar = ProgressBar::new(cfg.races as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} races {elapsed} (eta {eta}) {msg}",
            )
            .unwrap()
            .progress_chars("=> "),
        );
        bar.set_prefix(format!(
            "train {} {} seed {}",
            cfg.method, cfg.preset, cfg.seed
        ));
        opts.on_race = Some(Box::new(move |row, _| {
            bar.set_position(row.race as u64);
            bar.set_message(format!(
                "scores {:.0} {:.0} model {:.1}",
                row.score_car1, row.score_car2, row.losses.model_loss
            ));
        }));
    }
    let s = dlc::commands::train_command(&cfg, &mut opts)?;
    eprintln!(
        "{}: {} races, {} env steps, {} train steps; train.csv and checkpoints/ written",
        a.out.display(),
        s.races_done,
        s.env_steps,
        s.train_steps
    );
    Ok(())
}
