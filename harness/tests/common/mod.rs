//! Helpers shared by the harness's integration tests (each `tests/*.rs` is its own binary).
use std::path::Path;

/// The lines of a train.csv without their last column (`wall_s`, the one column that differs
/// between two runs of the same training).
pub fn rows_without_wall(p: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    text.lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string())
        .collect()
}
