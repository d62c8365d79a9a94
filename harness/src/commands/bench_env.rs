//! `harness bench-env --agents N --steps K --json`: single-thread env throughput (both views rendered)
//! and reset time, plus peak memory.

use anyhow::{Result, bail};
use env::{Action, EnvConfig, MultiCarRacing};
use serde_json::json;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Number of cars.
    #[arg(long, default_value_t = 2)]
    pub agents: usize,
    /// Env steps timed (a race that ends is reset and the count goes on).
    #[arg(long, default_value_t = 20000)]
    pub steps: u64,
    /// Skip rendering observations (privileged-state agents).
    #[arg(long)]
    pub no_render: bool,
    /// Print the result as indented JSON (otherwise as one line of JSON).
    #[arg(long)]
    pub json: bool,
}

/// Peak resident memory of this process in MiB (Linux VmHWM), if known.
pub fn peak_memory_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

pub fn run(a: Args) -> Result<()> {
    if a.steps == 0 {
        bail!("--steps must be at least 1");
    }
    let config = EnvConfig {
        num_agents: a.agents,
        render_observations: !a.no_render,
        ..Default::default()
    };
    let mut env = MultiCarRacing::new(config)?;
    let resets = 50;
    let t0 = Instant::now();
    for s in 0..resets {
        env.reset(Some(s))?;
    }
    let reset_ms = t0.elapsed().as_secs_f64() * 1000.0 / resets as f64;
    env.reset(Some(0))?;
    let t0 = Instant::now();
    let mut checksum = 0u64;
    for k in 0..a.steps {
        // A steering pattern that keeps cars moving, turning and touching new tiles.
        let steer = (k as f64 / 25.0).sin() * 0.6;
        let actions: Vec<Action> = (0..a.agents)
            .map(|i| Action::new(if i % 2 == 0 { steer } else { -steer }, 0.6, 0.0))
            .collect();
        let r = env.step(&actions)?;
        checksum = checksum.wrapping_add(
            r.observations
                .first()
                .map_or(0, |o| o.iter().map(|&b| b as u64).sum()),
        );
        if r.terminated[0] || r.truncated[0] {
            env.reset(None)?;
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    let out = json!({
        "agents": a.agents,
        "steps": a.steps,
        "render": !a.no_render,
        "env_steps_per_s": a.steps as f64 / secs,
        "agent_steps_per_s": (a.steps * a.agents as u64) as f64 / secs,
        "reset_ms": reset_ms,
        "peak_memory_mib": peak_memory_mib(),
        "checksum": checksum,
    });
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!("{out}");
    }
    Ok(())
}
