//! `run.json`: a run directory's identity. A directory holding another config is refused untouched;
//! the same config resumes.

use super::RunConfig;
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The manifest's format version.
pub const RUN_FORMAT: u32 = 1;
pub const MANIFEST: &str = "run.json";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    format: u32,
    config: RunConfig,
}

/// Prepares `dir` for `cfg`: creates it, or checks that it holds the same config (resume), and
/// removes the temp files an interrupted run left. Call it holding the directory's lock.
pub fn open_run_dir(dir: &Path, cfg: &RunConfig) -> Result<()> {
    dlc::files::ensure_ours(dir, MANIFEST, "run", &[])?;
    dlc::files::remove_temp_files(dir)?;
    let manifest_path = dir.join(MANIFEST);
    let want = Manifest {
        format: RUN_FORMAT,
        config: cfg.clone(),
    };
    if manifest_path.exists() {
        let text = std::fs::read_to_string(&manifest_path)
            .with_context(|| format!("reading {}", manifest_path.display()))?;
        let have: Manifest = serde_json::from_str(&text).with_context(|| {
            format!(
                "{} is not a run manifest of this harness",
                manifest_path.display()
            )
        })?;
        if have != want {
            bail!(
                "{} holds a different run; refusing to touch it (use another --out, or delete it).\n  existing: {}\n  requested: {}",
                dir.display(),
                serde_json::to_string(&have.config)?,
                serde_json::to_string(&want.config)?
            );
        }
        return Ok(());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    dlc::files::write_atomic(
        &manifest_path,
        serde_json::to_string_pretty(&want)?.as_bytes(),
    )
}

/// Reads a run directory's config.
pub fn read_config(dir: &Path) -> Result<RunConfig> {
    let p = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&p)
        .with_context(|| format!("{} is not a run directory (no {MANIFEST})", dir.display()))?;
    let m: Manifest =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", p.display()))?;
    ensure!(
        m.format == RUN_FORMAT,
        "{} has format {}, this harness reads {RUN_FORMAT}",
        p.display(),
        m.format
    );
    Ok(m.config)
}
