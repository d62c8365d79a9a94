//! `harness imagine --checkpoint PATH --track-seed S --context 5 --horizon 25 --png FILE`: the paper's
//! open-loop prediction figure: rows of car 1's true frames, its reconstruction / open-loop prediction,
//! car 2's true frames and car 2's view as predicted by car 1's model (red bar: open loop).

use anyhow::{Context, Result};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// A checkpoint: DIR (newest stage), DIR@N (after N races) or a .ckpt file.
    #[arg(long)]
    pub checkpoint: String,
    /// Track seed of the race; the checkpoint's policy drives both cars.
    #[arg(long, default_value_t = 0)]
    pub track_seed: u64,
    /// Steps the world model observes (filters) before it predicts.
    #[arg(long, default_value_t = 5)]
    pub context: usize,
    /// Steps it then predicts open loop, from the recorded actions alone.
    #[arg(long, default_value_t = 25)]
    pub horizon: usize,
    /// The figure's PNG.
    #[arg(long)]
    pub png: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    let img =
        dlc::harness_api::cli::imagine_command(&a.checkpoint, a.track_seed, a.context, a.horizon)?;
    let f =
        std::fs::File::create(&a.png).with_context(|| format!("creating {}", a.png.display()))?;
    let mut enc = png::Encoder::new(
        std::io::BufWriter::new(f),
        img.width as u32,
        img.height as u32,
    );
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header()?.write_image_data(&img.rgb)?;
    eprintln!("wrote {}", a.png.display());
    Ok(())
}
