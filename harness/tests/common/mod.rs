//! Helpers shared by the harness's integration tests (each `tests/*.rs` is its own binary).
use std::path::Path;

#[allow(dead_code)]
/// The lines of a train.csv without their last column (`wall_s`, the one column that differs
/// between two runs of the same training).
pub fn rows_without_wall(p: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    text.lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string())
        .collect()
}

/// Whether this machine computes the committed references to the last digit: Linux x86-64 with
/// AVX2 and FMA (vendor/README.md). Elsewhere the same maths sums in another order.
#[allow(dead_code)]
pub fn same_cpu_class() -> bool {
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
    {
        false
    }
}
