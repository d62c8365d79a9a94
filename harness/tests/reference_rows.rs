//! The committed references are what this machine computes: the first race of some of their
//! trainings, rerun here, gives the same `train.csv` row to the last digit (every column but
//! `wall_s`): `individual-s0` and `dlc-s0` of `quick`, and of `long` every training committed so
//! far of seed 0 (`long` runs on the `simd_math` and `direct_convs` kernels, `quick` without). This
//! is the check a user's rerun of `reproduce` relies on, and it catches any change to a training's
//! numbers (a kernel, the allocator, a dependency bump) that did not regenerate the reference. A
//! second test checks that the references' configs are this version's presets.
//!
//! Runs on Linux x86-64 CPUs with AVX2 and FMA only: other CPUs run the same maths with sums in
//! another order, and another C library has its own `expf` (vendor/README.md); there the test says
//! so and passes.
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{rows_without_wall, same_cpu_class};

fn reference_root(preset: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../results/reference")
        .join(preset)
}

fn reference_run(preset: &str, name: &str) -> PathBuf {
    reference_root(preset).join("train").join(name)
}

/// The finished trainings of `long` committed so far (it is committed unit by unit).
fn long_runs() -> Vec<String> {
    let dir = reference_root("long").join("train");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return vec![];
    };
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| dir.join(n).join("train.csv").is_file())
        .filter(|n| !dir.join(n).join("checkpoints/resume.ckpt").exists())
        .collect();
    names.sort();
    names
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

/// Reruns race 1 of each `(preset, run)` and compares it with the committed row.
fn first_races_rerun(runs: &[(&str, String)]) {
    // One directory per call: the tests of this file run at once.
    let tag = runs.first().map_or("none", |(p, _)| *p);
    let tmp = std::env::temp_dir().join(format!("mcr-reference-rows-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    for (preset, name) in runs {
        let reference = reference_run(preset, name);
        let (method, seed) = method_and_seed(&reference);
        let out = tmp.join(format!("{preset}-{name}"));
        let st = Command::new(env!("CARGO_BIN_EXE_harness"))
            .args(["train", "--method", &method, "--preset", preset])
            .args(["--seed", &seed.to_string(), "--set", "races=1"])
            .arg("--out")
            .arg(&out)
            .status()
            .expect("harness runs");
        assert!(st.success(), "{preset} {name}: harness train failed");
        let ours = rows_without_wall(&out.join("train.csv"));
        let theirs = rows_without_wall(&reference.join("train.csv"));
        assert_eq!(ours.len(), 2, "{name}: header and one race");
        assert_eq!(
            ours[..],
            theirs[..2],
            "{preset} {name}: race 1 differs from results/reference/{preset} (a change to the \
             numbers needs the reference regenerated, README)"
        );
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn first_race_of_the_quick_reference_reruns_to_the_last_digit() {
    if !same_cpu_class() {
        eprintln!(
            "skipped: the reference is bit-exact on Linux x86-64 CPUs with AVX2 and FMA only"
        );
        return;
    }
    first_races_rerun(&[
        ("quick", "individual-s0".into()),
        ("quick", "dlc-s0".into()),
    ]);
}

#[test]
fn first_race_of_the_long_reference_reruns_to_the_last_digit() {
    if !same_cpu_class() {
        eprintln!(
            "skipped: the reference is bit-exact on Linux x86-64 CPUs with AVX2 and FMA only"
        );
        return;
    }
    let runs: Vec<(&str, String)> = long_runs()
        .into_iter()
        .filter(|n| n.ends_with("-s0"))
        .map(|n| ("long", n))
        .collect();
    // The long reference is committed unit by unit (docs/protocol.md#the-long-run): until its
    // first seed-0 training is there, there is nothing to rerun.
    if runs.is_empty() {
        eprintln!("skipped: results/reference/long/train holds no finished seed-0 training yet");
        return;
    }
    first_races_rerun(&runs);
}

/// The committed references were made with this version's presets: each manifest is its preset,
/// and every committed training's `config.json` is the config reproduce gives that unit. A change
/// to a preset (a training field, or the evaluations' race length) that did not regenerate its
/// reference fails here on every CPU, before anyone compares their rerun with stale files.
#[test]
fn the_references_were_made_with_this_versions_presets() {
    use dlc::Method;
    use harness::reproduce::ReproduceConfig;
    for preset in ["quick", "long"] {
        let manifest = reference_root(preset).join("reproduce.json");
        let committed: ReproduceConfig = read_json(&manifest);
        let now = ReproduceConfig::preset(preset, committed.master_seed).unwrap();
        assert_eq!(
            committed,
            now,
            "{} is not this version's {preset} preset: regenerate the reference (README)",
            manifest.display()
        );
        for replicate in 0..now.seeds {
            for method in Method::ALL {
                let name = format!("{}-s{replicate}", method.name());
                let p = reference_run(preset, &name).join("config.json");
                if preset == "long" && !long_runs().contains(&name) {
                    continue;
                }
                let cfg: dlc::config::DlcConfig = read_json(&p);
                assert_eq!(cfg, now.train_config(method, replicate), "{}", p.display());
            }
        }
    }
}
