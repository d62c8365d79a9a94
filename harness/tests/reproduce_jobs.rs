//! `reproduce --jobs 2` runs training units concurrently, each on a one-thread pool (2 cores / 2
//! jobs); its train.csv files must equal a sequential run on one thread, apart from wall-clock seconds.
use std::path::Path;
use std::process::Command;

mod common;
use common::rows_without_wall;

fn train_phase(out: &Path, jobs: &str) {
    let st = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args([
            "reproduce",
            "--preset",
            "smoke",
            "--phase",
            "0",
            "--log",
            "--jobs",
            jobs,
        ])
        .arg("--out")
        .arg(out)
        // The sequential reference runs on one thread, as each parallel unit does on 2 cores.
        .env("RAYON_NUM_THREADS", "1")
        .status()
        .expect("harness runs");
    assert!(st.success(), "reproduce --jobs {jobs} failed");
}

#[test]
fn parallel_training_units_match_a_sequential_run() {
    let tmp = std::env::temp_dir().join(format!("mcr-repro-jobs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let (seq, par) = (tmp.join("seq"), tmp.join("par"));
    train_phase(&seq, "1");
    train_phase(&par, "2");
    let mut n = 0;
    for entry in std::fs::read_dir(seq.join("train")).unwrap() {
        let run = entry.unwrap().file_name();
        let a = rows_without_wall(&seq.join("train").join(&run).join("train.csv"));
        let b = rows_without_wall(&par.join("train").join(&run).join("train.csv"));
        assert!(a.len() > 1, "{run:?}: no races");
        assert_eq!(a, b, "{run:?}: --jobs 2 differs from the sequential run");
        n += 1;
    }
    assert_eq!(n, 6, "3 methods × 2 seeds");
    let _ = std::fs::remove_dir_all(&tmp);
}
