//! `harness export --checkpoint SPEC --out FILE.safetensors`: a checkpoint's parameters as a
//! safetensors file (docs/dlc.md#weights-files).

use anyhow::{Result, ensure};
use clap::Args as ClapArgs;
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// A checkpoint: a `harness train` directory (its newest stage), `DIR@N` (after N races) or a
    /// checkpoint file.
    #[arg(long)]
    pub checkpoint: String,
    /// The weights file to write (`.safetensors`).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    ensure!(
        a.out.extension().is_some_and(|e| e == "safetensors"),
        "--out {}: a weights file's name ends in .safetensors (that is how `checkpoint:FILE` tells it from a checkpoint)",
        a.out.display()
    );
    let (from, meta) = dlc::checkpoint::export_weights(&a.checkpoint, &a.out)?;
    let bytes = std::fs::metadata(&a.out)?.len();
    println!(
        "wrote {} ({} bytes): {} {} after {} races, from {}",
        a.out.display(),
        bytes,
        meta.config.method,
        meta.config.preset,
        meta.races_done,
        from.display()
    );
    Ok(())
}
