//! `harness render --scene FILE.json --car C --png OUT [--scale K]`: redraw car C's observation of a
//! recorded scene (`{"seed", "constructor_args", "frame"}`, a frame of a golden index.json case) with
//! the env's own renderer.

use anyhow::{Context, Result};
use env::render::recorded;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[arg(long)]
    pub scene: std::path::PathBuf,
    #[arg(long, default_value_t = 0)]
    pub car: usize,
    #[arg(long)]
    pub png: std::path::PathBuf,
    /// Integer upscale for viewing (nearest neighbour).
    #[arg(long, default_value_t = 1)]
    pub scale: usize,
}

pub fn run(a: Args) -> Result<()> {
    let text = std::fs::read_to_string(&a.scene).with_context(|| format!("reading {}", a.scene.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not valid JSON", a.scene.display()))?;
    let frame = recorded::from_json(&v).map_err(anyhow::Error::msg).with_context(|| a.scene.display().to_string())?;
    let canvas = frame.draw(a.car).map_err(anyhow::Error::msg)?;
    if !(1..=64).contains(&a.scale) {
        anyhow::bail!("--scale must be in 1..=64, got {}", a.scale);
    }
    canvas.upscale(a.scale).write_png(&a.png).with_context(|| format!("writing {}", a.png.display()))?;
    eprintln!("wrote {}", a.png.display());
    Ok(())
}
