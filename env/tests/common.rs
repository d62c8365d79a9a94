//! Shared helpers for the golden tests: where the reference data lives.
#![allow(dead_code)]

use std::path::PathBuf;

/// The committed golden data, `env/tests/golden/` (MCR_REFERENCE points elsewhere).
pub fn reference_dir() -> PathBuf {
    if let Ok(p) = std::env::var("MCR_REFERENCE") {
        return PathBuf::from(p);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

pub fn load_json(name: &str) -> serde_json::Value {
    let path = reference_dir().join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "reading golden data {}: {e} (set MCR_REFERENCE)",
            path.display()
        )
    });
    serde_json::from_str(&text).expect("golden JSON parses")
}
