//! `harness bench-gemm [--threads 1 2] --json`: this machine's f32 GEMM peak with the GEMM the train
//! step uses, the yardstick `bench-train` holds a step's FLOPs against.

use anyhow::Result;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Thread counts to measure (default 1 and 2).
    #[arg(long, num_args = 1.., default_values_t = [1, 2])]
    pub threads: Vec<usize>,
    /// Print one line of JSON per thread count (otherwise a sentence).
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<()> {
    for &t in &a.threads {
        anyhow::ensure!(t >= 1, "--threads {t}: a thread count is at least 1");
        let p = dlc::bench::sgemm_peak(t);
        if a.json {
            println!("{}", serde_json::to_string(&p)?);
        } else {
            println!(
                "sgemm peak on {} thread(s): {:.1} GFLOP/s (at {n}x{n}x{n})",
                p.threads,
                p.gflops,
                n = p.n
            );
        }
    }
    Ok(())
}
