//! `harness track --seed S [--resets K] --json [--png FILE]`: the track a seed gives after K resets
//! (gym semantics: seed once, every reset continues the stream).

use anyhow::{Result, bail};
use env::render::{Scene, topdown};
use env::seeding::GymRng;
use env::track::{Track, pairwise_sum};
use serde_json::json;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Seed passed once to the gym-0.17 seeding.
    #[arg(long)]
    pub seed: u64,
    /// Number of resets after seeding; the last track is printed.
    #[arg(long, default_value_t = 1)]
    pub resets: u32,
    /// Print the track summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Draw the whole track (top-down) to this PNG.
    #[arg(long)]
    pub png: Option<std::path::PathBuf>,
    /// Size of the PNG in pixels.
    #[arg(long, default_value_t = 1024)]
    pub size: usize,
}

pub fn summary(t: &Track) -> serde_json::Value {
    let col =
        |f: fn(&env::TrackPoint) -> f64| pairwise_sum(&t.points.iter().map(f).collect::<Vec<_>>());
    json!({
        "n_tiles": t.n_tiles(),
        "attempts": t.attempts,
        "n_kerb_quads": t.kerbs.len(),
        "track0": t.points[0].as_array(),
        "track1": t.points[1].as_array(),
        "track_last": t.points[t.points.len() - 1].as_array(),
        "sum_x": col(|p| p.x),
        "sum_y": col(|p| p.y),
        "sum_beta": col(|p| p.beta),
    })
}

pub fn run(a: Args) -> Result<()> {
    if a.resets == 0 {
        bail!("--resets must be at least 1 (the track exists only after a reset)");
    }
    if !a.json && a.png.is_none() {
        bail!("nothing to do: pass --json to print the track and/or --png FILE to draw it");
    }
    let mut rng = GymRng::new(a.seed);
    let mut track = Track::generate(&mut rng);
    for _ in 1..a.resets {
        track = Track::generate(&mut rng);
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary(&track))?);
    }
    if let Some(path) = a.png {
        let touched = vec![false; track.n_tiles()];
        let scene = Scene {
            track: &track,
            touched: &touched,
            cars: &[],
        };
        topdown::topdown(&scene, &[], a.size.clamp(64, 8192)).write_png(&path)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
