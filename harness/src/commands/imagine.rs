//! `harness imagine --checkpoint PATH --track-seed S --context 5 --horizon 25 --png FILE`: the paper's
//! open-loop prediction figure: rows of car 1's true frames, its reconstruction / open-loop prediction,
//! car 2's true frames and car 2's view as predicted by car 1's model (red bar: open loop).

use anyhow::Result;
use experiments::figures::{self, Label, Rgb};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// A checkpoint: DIR (newest stage), DIR@N (after N races), a .ckpt or a .safetensors file.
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
    /// cpu, or wgpu (burn's GPU backend, in a build with `--features gpu`; docs/dlc.md#devices).
    #[arg(long, value_enum, default_value_t = dlc::config::Device::Cpu)]
    pub device: dlc::config::Device,
}

pub fn run(a: Args) -> Result<()> {
    let img = dlc::commands::imagine_command(
        &a.checkpoint,
        a.track_seed,
        a.context,
        a.horizon,
        a.device,
    )?;
    write_labelled(&img, &a.png)?;
    eprintln!("wrote {}", a.png.display());
    Ok(())
}

/// The strip with its rows named on the left and the two phases named above.
fn write_labelled(img: &dlc::imagine::Image, png: &Path) -> Result<()> {
    let (left, top) = (250, 24);
    let label = |x: usize, y: usize, text: &str| Label {
        x: x as i32,
        y: y as i32,
        text: text.to_string(),
        size: 14,
        ink: [20, 20, 20],
        swatch: None,
    };
    let mut labels: Vec<Label> = img
        .rows
        .iter()
        .map(|(y, text)| label(8, top + y + img.tile / 2 - 7, text))
        .collect();
    labels.push(label(left + 2, 4, "context: the model filters"));
    labels.push(label(
        left + img.open_loop_x + 2,
        4,
        "open loop: predicted from the actions alone (red bar)",
    ));
    let strip = Rgb {
        width: img.width,
        height: img.height,
        data: img.rgb.clone(),
    };
    figures::write_png(
        &figures::annotate(&strip, (left, top), (left, top), [255; 3], &labels)?,
        png,
    )
}
