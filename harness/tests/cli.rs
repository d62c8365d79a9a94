//! The command line on bad input: clear errors, no panics, nothing written.

use std::io::Read;
use std::process::{Command, Stdio};

fn harness(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .output()
        .expect("harness runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The exit status, stdout and stderr of `harness ARGS`.
fn harness_full(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .output()
        .expect("harness runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A results page loads nothing from the network: no remote `src`, `href` or `url(…)`.
fn assert_self_contained(page: &str) {
    for remote in [
        "src=\"http",
        "href=\"http",
        "url(http",
        "src=\"//",
        "href=\"//",
    ] {
        assert!(
            !page.contains(remote),
            "the page loads from the network: {remote}"
        );
    }
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mcr-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `harness train` of `individual` at the smoke preset with training seed `seed` into `out`.
fn smoke_train(seed: &str, out: &str) -> (i32, String) {
    harness(&[
        "train",
        "--method",
        "individual",
        "--preset",
        "smoke",
        "--seed",
        seed,
        "--out",
        out,
    ])
}

/// A finished smoke reproduce in a fresh temp directory, as (path, path as a string).
fn smoke_reproduce(name: &str) -> (std::path::PathBuf, String) {
    let d = tmp(name);
    let s = d.to_string_lossy().into_owned();
    let (rc, err) = harness(&["reproduce", "--preset", "smoke", "--out", &s]);
    assert_eq!(rc, 0, "{err}");
    // Finished trainings keep their rows and stage weights, not their replay or Adam state.
    let ck = d.join("train/dlc-s1/checkpoints");
    let mut kept: Vec<String> = std::fs::read_dir(&ck)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    kept.sort();
    assert_eq!(
        kept,
        [
            "ckpt-00000.safetensors",
            "ckpt-00001.safetensors",
            "ckpt-00002.safetensors"
        ]
    );
    assert!(!d.join("train/dlc-s1/episodes").exists());
    // The results page, with the stage table and the round robins' first races.
    let page = std::fs::read_to_string(d.join("index.html")).unwrap();
    assert!(page.contains("<table id=\"stage-summary\">"));
    assert!(page.contains("data-replay=\"tournament/s0/stage-00000 race 0: "));
    // A win matrix per stage, the last one open.
    assert!(
        page.contains(
            "<details open><summary>stage 2 (2 seeds)</summary><table id=\"win-matrix-2\">"
        )
    );
    assert!(page.contains("<table id=\"win-matrix-0\">"));
    assert_self_contained(&page);
    (d, s)
}

/// `harness report` on one tournament run writes its own results page (standings, win matrix,
/// races with replays) and names it on its last line.
#[test]
fn report_writes_a_single_round_robins_page() {
    let d = tmp("report-page");
    let s = d.to_string_lossy().into_owned();
    let (rc, _, err) = harness_full(&[
        "tournament",
        "--agents",
        "racer,pure-pursuit,random",
        "--races-per-pairing",
        "2",
        "--seed",
        "0",
        "--max-steps",
        "300",
        "--out",
        &s,
    ]);
    assert_eq!(rc, 0, "{err}");
    let (rc, out, err) = harness_full(&["report", "--run", &s]);
    assert_eq!(rc, 0, "{err}");
    assert_eq!(
        out.lines().last().unwrap(),
        format!("results page: {}", d.join("index.html").display())
    );
    let page = std::fs::read_to_string(d.join("index.html")).unwrap();
    for want in [
        "<table id=\"summary\">",
        "<table id=\"win-matrix\">",
        "<td class=\"agent\">racer</td><td>–</td><td>1.00</td><td>1.00</td>",
        "data-replay=\"race 0: racer vs pure-pursuit\"",
        "<img class=\"figure\" src=\"win_matrix.png\"",
    ] {
        assert!(page.contains(want), "{want}");
    }
    assert_self_contained(&page);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_negative_number_says_what_is_valid() {
    let (rc, err) = harness(&["track", "--seed", "-1", "--json"]);
    assert_eq!(rc, 2, "{err}");
    assert!(
        err.contains("non-negative integer") && err.contains("-1"),
        "{err}"
    );
}

#[test]
fn huge_race_counts_are_refused_before_anything_is_written() {
    for (args, dir) in [
        (
            vec![
                "tournament",
                "--agents",
                "random,racer",
                "--races-per-pairing",
                "18446744073709551614",
                "--seed",
                "0",
            ],
            tmp("t"),
        ),
        (
            vec![
                "tournament",
                "--agents",
                "random,racer",
                "--races-per-pairing",
                "2000000000",
                "--seed",
                "0",
            ],
            tmp("t2"),
        ),
        (
            vec![
                "eval",
                "--agent",
                "racer",
                "--races",
                "99999999999999",
                "--seed",
                "0",
            ],
            tmp("e"),
        ),
    ] {
        let d = dir.to_string_lossy().into_owned();
        let mut a = args.clone();
        a.extend(["--out", &d]);
        let (rc, err) = harness(&a);
        assert_eq!(rc, 2, "{err}");
        assert!(
            err.contains("at most") && !err.contains("panicked"),
            "{err}"
        );
        assert!(!dir.exists(), "{} was created", dir.display());
    }
}

#[test]
fn a_closed_stdout_ends_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["reproduce", "--preset", "paper", "--plan"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("harness runs");
    drop(child.stdout.take()); // like `| head -0`
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    child.wait().unwrap();
    assert!(
        !err.contains("panicked") && !err.contains("Broken pipe"),
        "{err}"
    );
}

#[test]
fn a_directory_of_other_files_is_refused_by_every_command() {
    let d = tmp("foreign");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("notes.txt"), "mine").unwrap();
    let s = d.to_string_lossy().into_owned();
    for args in [
        vec![
            "tournament",
            "--agents",
            "random,racer",
            "--races-per-pairing",
            "2",
            "--seed",
            "0",
            "--out",
            &s,
        ],
        vec![
            "eval", "--agent", "racer", "--races", "1", "--seed", "0", "--out", &s,
        ],
        vec!["train", "--method", "dlc", "--preset", "smoke", "--out", &s],
        vec!["reproduce", "--preset", "smoke", "--out", &s],
    ] {
        let (rc, err) = harness(&args);
        assert_eq!(rc, 2, "{args:?}: {err}");
        assert!(
            err.contains("notes.txt") && err.contains("refusing"),
            "{args:?}: {err}"
        );
    }
    let left: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("notes.txt")]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn trace_streams_refuses_actions_outside_the_box_and_says_what_it_ignored() {
    let d = tmp("trace");
    std::fs::create_dir_all(&d).unwrap();
    let long = d.join("long.csv");
    std::fs::write(
        &long,
        "steer,gas,brake\n".to_string() + &"0,0,0\n".repeat(1100),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["trace", "--seed", "0", "--csv", "--actions"])
        .arg(&long)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).lines().count(),
        1 + 1000
    );
    assert!(
        err.contains("ended at step 1000") && err.contains("100 row(s)"),
        "{err}"
    );
    for (row, field) in [("0,7,0", "gas"), ("50,0,0", "steer"), ("0,0,-3", "brake")] {
        let bad = d.join("bad.csv");
        std::fs::write(&bad, format!("0,0.5,0\n{row}\n")).unwrap();
        let (rc, err) = harness(&["trace", "--csv", "--actions", bad.to_str().unwrap()]);
        assert_eq!(rc, 2, "{err}");
        assert!(
            err.contains(&format!("{field} = ")) && err.contains("outside ["),
            "{err}"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// What a kill mid-write leaves (a temp file at the root, in a unit and in a training) never
/// blocks the rerun, and the rerun leaves none of it.
#[test]
fn a_resumed_reproduce_removes_the_temp_files_a_kill_left() {
    let (d, s) = smoke_reproduce("resume");
    let stale = [
        d.join(".panel_A.png.999999.tmp"),
        d.join("tournament/s0/stage-00002/.races.csv.999999.tmp"),
        d.join("train/dlc-s0/checkpoints/.ckpt-00001.ckpt.999999.tmp"),
    ];
    for p in &stale {
        std::fs::write(p, "half").unwrap();
    }
    // A unit directory holding only a temp manifest (a kill before its rename) is not foreign.
    let unit = d.join("single/dlc/s0/stage-00002");
    std::fs::remove_dir_all(&unit).unwrap();
    std::fs::create_dir_all(&unit).unwrap();
    std::fs::write(unit.join(".run.json.999999.tmp"), "{").unwrap();
    let (rc, err) = harness(&["reproduce", "--preset", "smoke", "--out", &s]);
    assert_eq!(rc, 0, "{err}");
    // Finished units say so; the lost one runs afresh.
    for done in [
        "train:dlc:s0: already done (2 races)",
        "tournament:s0:2: already done (6 races)",
        "references:s1:0: already done (12 races)",
        "references:s0: already done (6 races)",
    ] {
        assert!(err.contains(done), "{done}: {err}");
    }
    assert!(!err.contains("single:dlc:s0:2: already"), "{err}");
    let mut left = Vec::new();
    let mut stack = vec![d.clone()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.to_string_lossy().ends_with(".tmp") {
                left.push(p);
            }
        }
    }
    assert!(left.is_empty(), "temp files left: {left:?}");
    assert!(unit.join("eval_summary.csv").is_file());
    std::fs::remove_dir_all(&d).unwrap();
}

/// A run is its content, not the path it was reached by: a reproduce moved elsewhere, with one unit
/// lost, resumes under another spelling of `--out` (relative to another working directory) and
/// reruns the lost unit to the same rows.
#[test]
fn a_moved_reproduce_resumes_under_another_spelling_of_its_path() {
    let (d, _) = smoke_reproduce("moved-from");
    // The references units give every panel its dashed levels: in A and B a win ratio against
    // each stage's checkpoints, in C and D one score for all stages; racer above random in each.
    let levels = std::fs::read_to_string(d.join("reference_levels.csv")).unwrap();
    assert!(
        levels.starts_with("panel,agent,stage,seeds,mean\n"),
        "{levels}"
    );
    let rows: Vec<Vec<&str>> = levels
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let keys: Vec<String> = rows
        .iter()
        .map(|r| format!("{}{}{}", r[0], r[1], r[2]))
        .collect();
    let mut want = Vec::new();
    for panel in ["A", "B"] {
        for agent in ["racer", "random"] {
            want.extend(["0", "1", "2"].map(|st| format!("{panel}{agent}{st}")));
        }
    }
    want.extend(["Cracer", "Crandom", "Dracer", "Drandom"].map(String::from));
    assert_eq!(keys, want, "{levels}");
    assert!(
        rows.iter().all(|r| r[3] == "2"),
        "a level per seed: {levels}"
    );
    let mean = |panel: &str, agent: &str, stage: &str| -> f64 {
        let r = rows
            .iter()
            .find(|r| (r[0], r[1], r[2]) == (panel, agent, stage))
            .unwrap();
        r[4].parse().unwrap()
    };
    for panel in ["A", "B"] {
        for st in ["0", "1", "2"] {
            let (hi, lo) = (mean(panel, "racer", st), mean(panel, "random", st));
            assert!((0.0..=1.0).contains(&hi) && (0.0..=1.0).contains(&lo));
            assert!(hi > lo, "{panel} stage {st}: {levels}");
        }
    }
    for panel in ["C", "D"] {
        assert!(
            mean(panel, "racer", "") > mean(panel, "random", "") + 50.0,
            "{levels}"
        );
    }
    let unit = "tournament/s0/stage-00002";
    let races = std::fs::read(d.join(unit).join("races.csv")).unwrap();
    let summary = std::fs::read(d.join("stage_summary.csv")).unwrap();
    std::fs::remove_dir_all(d.join(unit)).unwrap();
    let moved = tmp("moved-to");
    std::fs::rename(&d, &moved).unwrap();
    let parent = moved.parent().unwrap();
    let relative = format!("./{}/", moved.file_name().unwrap().to_string_lossy());
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["reproduce", "--preset", "smoke", "--out", &relative])
        .current_dir(parent)
        .output()
        .expect("harness runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("already done"), "{err}");
    assert_eq!(
        std::fs::read(moved.join(unit).join("races.csv")).unwrap(),
        races
    );
    assert_eq!(
        std::fs::read(moved.join("stage_summary.csv")).unwrap(),
        summary
    );
    std::fs::remove_dir_all(&moved).unwrap();
}

/// A config.json with no training beside it (a wrong command killed, or failed, right after writing
/// it) does not claim the directory: the right command trains there. Once a training has written
/// its rows, another config is refused as before.
#[test]
fn a_config_without_a_training_does_not_poison_the_directory() {
    let wrong = tmp("poison-wrong");
    let w = wrong.to_string_lossy().into_owned();
    let train = smoke_train;
    let (rc, err) = train("1", &w);
    assert_eq!(rc, 0, "{err}");
    // What a kill just after writing the wrong command's config leaves.
    let d = tmp("poison");
    let s = d.to_string_lossy().into_owned();
    std::fs::create_dir_all(d.join("checkpoints")).unwrap();
    std::fs::copy(wrong.join("config.json"), d.join("config.json")).unwrap();
    std::fs::write(d.join("checkpoints/.ckpt-00000.ckpt.4242.tmp"), "half").unwrap();
    let (rc, err) = train("0", &s);
    assert_eq!(rc, 0, "{err}");
    let cfg = std::fs::read_to_string(d.join("config.json")).unwrap();
    assert!(cfg.contains("\"seed\": 0"), "{cfg}");
    // A directory that holds a finished training of seed 1 is still refused for seed 0.
    let (rc, err) = train("0", &w);
    assert_eq!(rc, 2, "{err}");
    assert!(err.contains("different config"), "{err}");
    std::fs::remove_dir_all(&d).unwrap();
    std::fs::remove_dir_all(&wrong).unwrap();
}

/// `--device wgpu` in a build without the `gpu` feature, or an unknown device, is an error that says
/// what to do, before anything is written.
#[test]
fn a_device_this_build_cannot_run_is_refused_before_anything_is_written() {
    let d = tmp("device");
    let s = d.to_string_lossy().into_owned();
    for args in [
        vec![
            "train", "--method", "dlc", "--preset", "smoke", "--device", "wgpu", "--out", &s,
        ],
        vec![
            "reproduce",
            "--preset",
            "smoke",
            "--device",
            "wgpu",
            "--out",
            &s,
        ],
        vec![
            "bench-train",
            "--preset",
            "smoke",
            "--device",
            "wgpu",
            "--steps",
            "1",
        ],
    ] {
        if cfg!(feature = "gpu") {
            break; // that build runs them
        }
        let (rc, err) = harness(&args);
        assert_eq!(rc, 2, "{args:?}: {err}");
        assert!(err.contains("--features gpu"), "{args:?}: {err}");
        assert!(!d.exists(), "{args:?} wrote {}", d.display());
    }
    let (rc, err) = harness(&["train", "--method", "dlc", "--device", "tpu", "--out", &s]);
    assert_eq!(rc, 2, "{err}");
    assert!(err.contains("possible values: cpu, wgpu"), "{err}");
    assert!(!d.exists());
}

/// A training resumed on another device is refused, naming the device it ran on.
#[test]
fn a_training_resumed_on_another_device_is_refused() {
    let d = tmp("other-device");
    let s = d.to_string_lossy().into_owned();
    let train = || smoke_train("0", &s);
    let (rc, err) = train();
    assert_eq!(rc, 0, "{err}");
    // What `--device wgpu` writes: the device, and the flex-only kernels off.
    let p = d.join("config.json");
    let mut cfg: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    cfg["device"] = "wgpu".into();
    cfg["fused_gru"] = false.into();
    cfg["gemm_convs"] = false.into();
    std::fs::write(&p, serde_json::to_string_pretty(&cfg).unwrap()).unwrap();
    let (rc, err) = train();
    assert_eq!(rc, 2, "{err}");
    assert!(
        err.contains("trained on --device wgpu; resume it with --device wgpu"),
        "{err}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// `harness compare --run DIR --stage N --no-references` is the protocol's rerun of one stage: for
/// each seed it writes the same run directory, to the byte, as the `harness tournament` command
/// `scripts/protocol_tournament.sh` ran before it became a wrapper of compare (the command that
/// made `results/reference/quick-r60-protocol/`).
#[test]
fn compare_on_a_reproduce_stage_is_the_protocol_tournament() {
    let (d, s) = smoke_reproduce("protocol-run");
    let out = tmp("protocol-compare");
    let o = out.to_string_lossy().into_owned();
    let (rc, stdout, err) = harness_full(&[
        "compare",
        "--run",
        &s,
        "--stage",
        "2",
        "--no-references",
        "--races-per-pairing",
        "2",
        "--out",
        &o,
    ]);
    assert_eq!(rc, 0, "{err}");
    assert_eq!(
        stdout.lines().last().unwrap(),
        format!("results page: {}", out.join("index.html").display())
    );
    // The results page: the leaderboard's agents, the races, and the pairings' first replays.
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    for want in [
        "<table id=\"leaderboard\">",
        "<table id=\"races\">",
        "<td class=\"agent\">dlc</td>",
        "\"format\":\"mcr-replay-1\"",
        "data-replay=\"s1 race 0: ",
    ] {
        assert!(page.contains(want), "{want}");
    }
    assert_self_contained(&page);
    assert_eq!(
        page.matches("data-replay=").count(),
        2 * 3,
        "3 pairings × 2 seeds"
    );
    let old = tmp("protocol-tournament");
    for k in 0..2 {
        let t = format!("{s}/train");
        let agents = format!(
            "individual@checkpoint:{t}/individual-s{k}@2,joint@checkpoint:{t}/joint-s{k}@2,dlc@checkpoint:{t}/dlc-s{k}@2"
        );
        let dir = old.join(format!("s{k}"));
        let (rc, err) = harness(&[
            "tournament",
            "--agents",
            &agents,
            "--races-per-pairing",
            "2",
            "--seed",
            &(1000 + k).to_string(),
            "--max-steps",
            "1000",
            "--meta",
            "preset=smoke",
            "--meta",
            "stage=2",
            "--meta",
            &format!("replicate={k}"),
            "--out",
            &dir.to_string_lossy(),
        ]);
        assert_eq!(rc, 0, "{err}");
        for f in ["run.json", "races.csv", "summary.csv", "win_matrix.csv"] {
            let a = std::fs::read(out.join(format!("s{k}")).join(f)).unwrap();
            let b = std::fs::read(dir.join(f)).unwrap();
            assert!(a == b, "s{k}/{f} differs from the tournament command's");
        }
    }
    assert!(out.join("leaderboard.csv").is_file());
    let (rc, err) = harness(&["compare", "--run", &s, "--stage", "3", "--out", &o]);
    assert_eq!(rc, 2, "{err}");
    assert!(err.contains("the stages of"), "{err}");
    let (rc, err) = harness(&[
        "compare", "--run", &s, "--stage", "2", "--seeds", "5", "--out", &o,
    ]);
    assert_eq!(rc, 2, "{err}");
    assert!(err.contains("has seeds 0..2"), "{err}");
    for p in [&d, &out, &old] {
        std::fs::remove_dir_all(p).unwrap();
    }
}

/// Arguments that were accepted silently, or answered with the wrong words, say what is valid.
#[test]
fn compare_refuses_repeated_seeds_zero_threads_and_a_file_for_out() {
    let d = tmp("compare-args");
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let out = d.join("out");
    let (o, f) = (out.to_str().unwrap(), file.to_str().unwrap());
    let base = [
        "compare",
        "--agent",
        "racer",
        "--races-per-pairing",
        "2",
        "--max-steps",
        "20",
    ];
    for (extra, want) in [
        (vec!["--seeds", "0,0", "--out", o], "seed 0 is given twice"),
        (
            vec!["--threads", "0", "--out", o],
            "--threads must be at least 1",
        ),
        (vec!["--out", f], "is a file, not a directory"),
    ] {
        let args: Vec<&str> = base.iter().copied().chain(extra).collect();
        let (rc, err) = harness(&args);
        assert_ne!(rc, 0, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    assert!(!out.exists(), "nothing was written for a refused command");
    let (rc, err) = harness(&[
        "race",
        "--track-seed",
        "0",
        "--agents",
        "racer:vmax=-5,racer",
    ]);
    assert_ne!(rc, 0);
    assert!(err.contains("`vmax` must be greater than 0"), "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// A report killed mid-write left `.NAME.PID.tmp` files: the next report removes those of dead
/// processes, at the root and in the runs, and leaves a live writer's alone.
#[test]
fn a_report_removes_the_temp_files_a_killed_report_left() {
    let (d, s) = smoke_reproduce("report-temps");
    let dead = [
        d.join(".panel_A.png.999999.tmp"),
        d.join("tournament/s0/stage-00001/.win_matrix.png.999999.tmp"),
    ];
    let live = d.join(format!(".stage_summary.csv.{}.tmp", std::process::id()));
    for p in dead.iter().chain([&live]) {
        std::fs::write(p, "half").unwrap();
    }
    let (rc, err) = harness(&["report", "--run", &s]);
    assert_eq!(rc, 0, "{err}");
    for p in &dead {
        assert!(!p.exists(), "{} left", p.display());
    }
    assert!(live.exists(), "a live process's write is not removed");
    std::fs::remove_dir_all(&d).unwrap();
}

/// `race --replay` writes a race's replay; `replay --run DIR --race N` reruns a tournament's race
/// from its own seeds to the same rows and writes the same kind of file; a race that does not exist
/// says which do.
#[test]
fn replays_of_a_race_and_of_a_tournaments_race() {
    let d = tmp("replays");
    std::fs::create_dir_all(&d).unwrap();
    let one = d.join("one.json");
    let (rc, err) = harness(&[
        "race",
        "--track-seed",
        "2",
        "--agents",
        "racer,random",
        "--max-steps",
        "200",
        "--replay",
        one.to_str().unwrap(),
    ]);
    assert_eq!(rc, 0, "{err}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&one).unwrap()).unwrap();
    assert_eq!(r["format"], "mcr-replay-1");
    assert_eq!(r["frames"], 201);
    assert_eq!(r["cars"][0]["agent"], "racer");
    let run = d.join("t");
    let (rc, err) = harness(&[
        "tournament",
        "--agents",
        "racer,random",
        "--races-per-pairing",
        "2",
        "--max-steps",
        "100",
        "--seed",
        "1",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(rc, 0, "{err}");
    // The tournament wrote its pairing's first race; replay writes any other.
    assert!(run.join("replays/race-00000.json").is_file());
    let (rc, err) = harness(&["replay", "--run", run.to_str().unwrap(), "--race", "1"]);
    assert_eq!(rc, 0, "{err}");
    let p = run.join("replays/race-00001.json");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    assert_eq!(r["frames"], 101);
    let (rc, err) = harness(&["replay", "--run", run.to_str().unwrap(), "--race", "7"]);
    assert_ne!(rc, 0);
    assert!(err.contains("no race 7; its races are 0..2"), "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}
