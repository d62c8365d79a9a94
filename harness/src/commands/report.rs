//! `harness report --run DIR`: rebuild every summary CSV and figure from the raw CSVs.

use anyhow::Result;
use clap::Args as ClapArgs;
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// A run directory, or a directory holding run directories (e.g. a reproduce run).
    #[arg(long)]
    pub run: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    let out = experiments::report::rebuild(&a.run)?;
    for f in &out.files {
        println!("wrote {}", f.display());
    }
    for m in &out.missing {
        eprintln!("missing: {m}");
    }
    println!(
        "{} run(s) rebuilt, {} file(s) written, {} unit(s) missing",
        out.runs.len(),
        out.files.len(),
        out.missing.len()
    );
    if let Some(page) = out.files.iter().find(|f| f.ends_with("index.html")) {
        println!("results page: {}", page.display());
    }
    Ok(())
}
