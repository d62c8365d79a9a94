//! `harness render --scene FILE.json --car C --png OUT [--scale K]`: redraw car C's observation of a
//! recorded scene (`{"seed", "constructor_args", "frame"}`, a frame of a golden index.json case) with
//! the env's own renderer. `--index FILE --case NAME --frame K` picks the scene straight out of an
//! index.json; `--compare GOLDEN.png` writes golden | ours | difference side by side instead.

use anyhow::{Context, Result, bail};
use env::render::raster::{Canvas, read_png};
use env::render::recorded;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene JSON: {"seed": S, "constructor_args": {...}, "frame": {...}}.
    #[arg(long, conflicts_with = "index")]
    pub scene: Option<PathBuf>,
    /// A golden index.json to take the scene from (with --case and --frame).
    #[arg(long, requires_all = ["case", "frame"])]
    pub index: Option<PathBuf>,
    /// The case of the index to take the scene from (with --index).
    #[arg(long)]
    pub case: Option<String>,
    /// The step of that case whose recorded frame is drawn (with --index).
    #[arg(long)]
    pub frame: Option<u64>,
    /// The car whose 96x96 observation is drawn.
    #[arg(long, default_value_t = 0)]
    pub car: usize,
    /// Output PNG.
    #[arg(long)]
    pub png: PathBuf,
    /// Integer upscale for viewing (nearest neighbour).
    #[arg(long, default_value_t = 1)]
    pub scale: usize,
    /// Write [golden | ours | difference] side by side; differing pixels are magenta in the third panel.
    #[arg(long)]
    pub compare: Option<PathBuf>,
}

fn read_json(p: &Path) -> Result<Value> {
    let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} is not valid JSON", p.display()))
}

fn scene_from_index(index: &Value, case: &str, frame: u64) -> Result<Value> {
    let cases = index["cases"]
        .as_array()
        .context("index.json has no `cases` array")?;
    let names: Vec<&str> = cases.iter().filter_map(|c| c["name"].as_str()).collect();
    let c = cases.iter().find(|c| c["name"] == case).with_context(|| {
        format!(
            "no case `{case}` in the index; cases are: {}",
            names.join(", ")
        )
    })?;
    let frames = c["frame_data"]
        .as_array()
        .context("case has no frame_data")?;
    let f = frames
        .iter()
        .find(|f| f["frame"].as_u64() == Some(frame))
        .with_context(|| {
            let have: Vec<String> = frames
                .iter()
                .filter_map(|f| f["frame"].as_u64())
                .map(|k| k.to_string())
                .collect();
            format!(
                "case `{case}` has no frame {frame}; it has frames {}",
                have.join(", ")
            )
        })?;
    Ok(json!({"seed": c["seed"], "constructor_args": c["constructor_args"], "frame": f}))
}

/// golden | ours | difference (magenta where any channel differs, dimmed golden elsewhere).
pub fn side_by_side(golden: &Canvas, ours: &Canvas) -> Canvas {
    let (w, h) = (ours.width, ours.height);
    let gap = 2;
    let mut out = Canvas::new(3 * w + 2 * gap, h);
    out.clear([255, 255, 255]);
    for r in 0..h {
        for c in 0..w {
            let i = (r * w + c) * 3;
            let (g, o) = (&golden.data[i..i + 3], &ours.data[i..i + 3]);
            let d = if g == o {
                [g[0] / 4, g[1] / 4, g[2] / 4]
            } else {
                [255, 0, 255]
            };
            for (k, px) in [[g[0], g[1], g[2]], [o[0], o[1], o[2]], d]
                .iter()
                .enumerate()
            {
                let j = (r * out.width + k * (w + gap) + c) * 3;
                out.data[j..j + 3].copy_from_slice(px);
            }
        }
    }
    out
}

pub fn run(a: Args) -> Result<()> {
    let scene = match (&a.scene, &a.index) {
        (Some(p), None) => read_json(p)?,
        (None, Some(p)) => scene_from_index(
            &read_json(p)?,
            a.case.as_deref().unwrap_or(""),
            a.frame.unwrap_or(0),
        )?,
        _ => bail!("give either --scene FILE.json or --index index.json --case NAME --frame K"),
    };
    let frame = recorded::from_json(&scene).map_err(anyhow::Error::msg)?;
    let canvas = frame.draw(a.car).map_err(anyhow::Error::msg)?;
    if !(1..=64).contains(&a.scale) {
        bail!("--scale must be in 1..=64, got {}", a.scale);
    }
    let out = match &a.compare {
        Some(g) => {
            let golden = read_png(g).with_context(|| format!("reading {}", g.display()))?;
            if (golden.width, golden.height) != (canvas.width, canvas.height) {
                bail!(
                    "{} is {}x{}, the observation is 96x96",
                    g.display(),
                    golden.width,
                    golden.height
                );
            }
            let differ = golden
                .data
                .chunks(3)
                .zip(canvas.data.chunks(3))
                .filter(|(x, y)| x != y)
                .count();
            eprintln!("{differ} of {} pixels differ", 96 * 96);
            side_by_side(&golden, &canvas)
        }
        None => canvas,
    };
    out.upscale(a.scale)
        .write_png(&a.png)
        .with_context(|| format!("writing {}", a.png.display()))?;
    eprintln!("wrote {}", a.png.display());
    Ok(())
}
