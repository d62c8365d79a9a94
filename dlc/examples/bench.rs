//! `cargo run --release -p mcr-dlc --example bench -- METHOD PRESET [STEPS]`: the same numbers as
//! `harness bench-train --json`, without the harness.
fn main() {
    dlc::alloc::keep_freed_memory();
    let a: Vec<String> = std::env::args().collect();
    let method = dlc::Method::parse(a.get(1).map(|s| s.as_str()).unwrap_or("dlc")).unwrap();
    let cfg =
        dlc::DlcConfig::preset(a.get(2).map(|s| s.as_str()).unwrap_or("quick"), method, 0).unwrap();
    let steps = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(5);
    let r = dlc::bench::bench_train(&cfg, steps, false, dlc::default_device());
    println!("{}", serde_json::to_string(&r).unwrap());
}
