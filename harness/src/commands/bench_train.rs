//! `harness bench-train --method M --preset P [--steps N] --json`: seconds per DLC train step (model +
//! behaviour update) and per acting step, on synthetic data.

use anyhow::Result;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// individual, joint or dlc.
    #[arg(long, value_enum, default_value = "dlc")]
    pub method: dlc::Method,
    /// paper, long, quick or smoke: the network sizes, batch and sequence length timed.
    #[arg(long, value_enum, default_value_t = dlc::Preset::Quick)]
    pub preset: dlc::Preset,
    /// Train steps timed (after one warm-up step).
    #[arg(long, default_value_t = 5)]
    pub steps: usize,
    /// Print the result as one line of JSON (otherwise as a sentence).
    #[arg(long)]
    pub json: bool,
    /// Then time as many steps again phase by phase (world model forward and backward,
    /// imagination, actor and value backward, optimizer): the JSON's `phases`.
    #[arg(long)]
    pub profile: bool,
    /// Override one config field, e.g. `--set batch=8` (repeatable; the keys are `config.json`'s).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// cpu, or wgpu (burn's GPU backend, in a build with `--features gpu`; docs/dlc.md#devices).
    #[arg(long, value_enum, default_value_t = dlc::config::Device::Cpu)]
    pub device: dlc::config::Device,
}

pub fn run(a: Args) -> Result<()> {
    let cfg = dlc::commands::config(a.method, a.preset.name(), 0, &a.sets, a.device)?;
    let r = dlc::commands::bench_command(&cfg, a.steps, a.profile)?;
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "{} {} on {}: {:.3} s per train step (median of {}, min {:.3}; {:.2} GFLOP, {:.1} GFLOP/s, {:.2}x the limit at this machine's {:.0} GFLOP/s GEMM peak), {:.5} s per acting step (2 cars), {} params, peak {:.0} MiB, {} threads, {} grad shards, {} GRU gates, {} exp, {} convs, final model loss {}",
            r.method,
            r.preset,
            r.device,
            r.train_step_s,
            r.train_steps_timed,
            r.train_step_min_s,
            r.flops / 1e9,
            r.gflops_per_s,
            r.multiple_of_limit,
            r.sgemm_peak_gflops,
            r.act_step_s,
            r.params,
            r.peak_rss_mb,
            r.threads,
            r.grad_shards,
            if r.fused_gru { "fused" } else { "composed" },
            if r.simd_math { "vector" } else { "glibc" },
            if r.gemm_convs { "GEMM" } else { "burn's" },
            r.final_model_loss
        );
        if let Some(p) = r.phases {
            println!(
                "phases, ms per step: world forward {:.1}, world backward {:.1}, imagination forward {:.1}, actor backward {:.1}, value backward {:.1}, optimizer {:.1}, other {:.1}; total {:.1}",
                p.world_forward_ms,
                p.world_backward_ms,
                p.imagination_forward_ms,
                p.actor_backward_ms,
                p.value_backward_ms,
                p.optimizer_ms,
                p.other_ms,
                p.total_ms
            );
        }
    }
    Ok(())
}
