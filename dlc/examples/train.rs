//! `cargo run --release -p mcr-dlc --example train -- METHOD PRESET SEED OUT`: `harness train` without
//! the harness (same function).
fn main() -> anyhow::Result<()> {
    dlc::alloc::keep_freed_memory();
    let a: Vec<String> = std::env::args().collect();
    let get = |i: usize, d: &str| a.get(i).cloned().unwrap_or_else(|| d.to_string());
    let cfg = dlc::commands::config(
        dlc::Method::parse(&get(1, "dlc"))?,
        &get(2, "quick"),
        get(3, "0").parse()?,
        &[],
        dlc::config::Device::Cpu,
    )?;
    let mut opts = dlc::train_loop::TrainOptions::new(get(4, "/tmp/dlc-train"));
    opts.progress = true;
    let s = dlc::commands::train_command(&cfg, &mut opts)?;
    eprintln!(
        "done: {} races, {} env steps, {} train steps",
        s.races_done, s.env_steps, s.train_steps
    );
    Ok(())
}
