//! The committed `quick` reference is what this machine computes: the first race of the
//! reference's `individual-s0` and `dlc-s0` trainings, rerun here, gives the same `train.csv` row
//! to the last digit (every column but `wall_s`). This is the check a user's rerun of
//! `reproduce --preset quick` relies on, and it catches any change to a training's numbers (a
//! kernel, the allocator, a dependency bump) that did not regenerate the reference. A second test
//! checks that the reference's configs are this version's `quick` preset.
//!
//! Runs on Linux x86-64 CPUs with AVX2 and FMA only: other CPUs run the same maths with sums in
//! another order, and another C library has its own `expf` (vendor/README.md); there the test says
//! so and passes.
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{rows_without_wall, same_cpu_class};

fn reference_run(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../results/reference/quick/train")
        .join(name)
}

/// A committed JSON file, parsed as `T` (a test failure naming the file otherwise).
fn read_json<T: serde::de::DeserializeOwned>(p: &Path) -> T {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The `"method"` and `"seed"` of a reference run's config.json.
fn method_and_seed(run: &Path) -> (String, u64) {
    let cfg: serde_json::Value = read_json(&run.join("config.json"));
    let method = cfg["method"]
        .as_str()
        .expect("config.json has a method")
        .to_string();
    let seed = cfg["seed"].as_u64().expect("config.json has a u64 seed");
    (method, seed)
}

#[test]
fn first_race_of_the_quick_reference_reruns_to_the_last_digit() {
    if !same_cpu_class() {
        eprintln!(
            "skipped: the reference is bit-exact on Linux x86-64 CPUs with AVX2 and FMA only"
        );
        return;
    }
    let tmp = std::env::temp_dir().join(format!("mcr-reference-rows-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    for name in ["individual-s0", "dlc-s0"] {
        let reference = reference_run(name);
        let (method, seed) = method_and_seed(&reference);
        let out = tmp.join(name);
        let st = Command::new(env!("CARGO_BIN_EXE_harness"))
            .args(["train", "--method", &method, "--preset", "quick"])
            .args(["--seed", &seed.to_string(), "--set", "races=1"])
            .arg("--out")
            .arg(&out)
            .status()
            .expect("harness runs");
        assert!(st.success(), "{name}: harness train failed");
        let ours = rows_without_wall(&out.join("train.csv"));
        let theirs = rows_without_wall(&reference.join("train.csv"));
        assert_eq!(ours.len(), 2, "{name}: header and one race");
        assert_eq!(
            ours[..],
            theirs[..2],
            "{name}: race 1 differs from results/reference/quick (a change to the numbers \
             needs the reference regenerated, README)"
        );
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

/// The committed reference was made with this version's `quick`: its manifest is the preset, and
/// every training's `config.json` is the config reproduce gives that unit. A change to `quick`
/// (a training field, or the evaluations' race length) that did not regenerate the reference
/// fails here on every CPU, before anyone compares their rerun with stale files.
#[test]
fn the_reference_was_made_with_this_versions_quick_preset() {
    use dlc::Method;
    use harness::reproduce::ReproduceConfig;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../results/reference/quick");
    let manifest = root.join("reproduce.json");
    let committed: ReproduceConfig = read_json(&manifest);
    let now = ReproduceConfig::preset("quick", committed.master_seed).unwrap();
    assert_eq!(
        committed,
        now,
        "{} is not this version's quick preset: regenerate the reference (README)",
        manifest.display()
    );
    for replicate in 0..now.seeds {
        for method in Method::ALL {
            let p = reference_run(&format!("{}-s{replicate}", method.name())).join("config.json");
            let cfg: dlc::config::DlcConfig = read_json(&p);
            assert_eq!(cfg, now.train_config(method, replicate), "{}", p.display());
        }
    }
}
