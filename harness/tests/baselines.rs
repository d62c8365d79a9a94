//! The committed baselines (`results/reference/{quick,long}/agents/`): they are the weights of the
//! runs whose CSVs are committed (their last stage's single-agent evaluation rows rerun to the digit
//! from the safetensors files), `baseline:` resolves them with clear errors, and `harness compare`
//! races them.
use baselines::{AgentSpec, LabeledSpec};
use dlc::Method;
use dlc::baseline_set::{BASELINE_SETS, BaselineSet};
use harness::compare::{self, CompareConfig};
use harness::race::default_registry;
use std::path::{Path, PathBuf};

mod common;
use common::same_cpu_class;

fn reference(set: &BaselineSet) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../results/reference")
        .join(set.name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mcr-baselines-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The first races of the committed last-stage evaluation of `method` seed `k` of a set, rerun
/// with `baseline:SET:METHOD:sK` in place of the training's checkpoint, give the committed rows.
fn evaluation_rows_rerun(set: &str, method: &str, k: usize, races: usize) {
    let set = BaselineSet::named(set).unwrap();
    let committed = reference(set).join(format!("single/{method}/s{k}/stage-{:05}", set.races));
    let mut cfg = harness::run_dir::read_config(&committed).unwrap();
    cfg.agents[0].spec = AgentSpec::parse(&format!("baseline:{}:{method}:s{k}", set.name)).unwrap();
    cfg.races = races;
    let out = tmp(&format!("eval-{}-{method}-{k}", set.name));
    harness::eval::run(&cfg, &out, &default_registry(), false).unwrap();
    let read = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p.join("scores.csv"))
            .unwrap()
            .lines()
            .map(String::from)
            .collect()
    };
    let (ours, theirs) = (read(&out), read(&committed));
    assert_eq!(ours[..], theirs[..=races], "{method} s{k}: scores.csv rows");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn committed_weights_rerun_the_reference_evaluation_rows() {
    if !same_cpu_class() {
        eprintln!(
            "skipped: the reference is bit-exact on Linux x86-64 CPUs with AVX2 and FMA only"
        );
        return;
    }
    evaluation_rows_rerun("quick", "dlc", 0, 3);
    evaluation_rows_rerun("quick", "joint", 2, 2);
    evaluation_rows_rerun("long", "individual", 0, 2);
    evaluation_rows_rerun("long", "dlc", 0, 1);
}

#[test]
fn every_committed_baseline_loads_and_bad_specs_say_what_exists() {
    let registry = default_registry();
    // Each set's seeds that are committed, counted from seed 0.
    for set in &BASELINE_SETS {
        let done = (0..set.seeds)
            .take_while(|&k| set.file(Method::Individual, k).is_file())
            .count();
        assert!(done > 0, "{}: no seed committed", set.name);
        for m in Method::ALL {
            for k in 0..done {
                let spec = AgentSpec::parse(&format!("baseline:{}:{m}:s{k}", set.name)).unwrap();
                registry.build(&spec).unwrap_or_else(|e| panic!("{e}"));
            }
        }
    }
    for m in ["individual", "joint", "dlc"] {
        for k in 0..3 {
            let spec = AgentSpec::parse(&format!("baseline:{m}:s{k}")).unwrap();
            registry.build(&spec).unwrap_or_else(|e| panic!("{e}"));
        }
    }
    registry
        .build(&AgentSpec::parse("baseline:dlc").unwrap())
        .expect("seed 0 by default");
    let err = |s: &str| match registry.build(&AgentSpec::parse(s).unwrap()) {
        Ok(_) => panic!("{s} built"),
        Err(e) => e.to_string(),
    };
    let e = err("baseline:dreamer");
    assert!(
        e.contains("unknown method") && e.contains("individual, joint, dlc"),
        "{e}"
    );
    let e = err("baseline:quick:dlc:s3");
    assert!(e.contains("no seed") && e.contains("s0–s2"), "{e}");
    let e = err("baseline:medium:dlc");
    assert!(
        e.contains("no baseline set") && e.contains("quick") && e.contains("long"),
        "{e}"
    );
    let e = err("baseline:dlc:seven");
    assert!(e.contains("no seed"), "{e}");
}

/// A small comparison: the leaderboard holds the given agent once (a given `racer` is the
/// reference), the three methods and `random`; a rerun races nothing new; a taken label and an
/// unknown seed are errors that say what is valid.
#[test]
fn compare_races_the_baselines_and_resumes() {
    let out = tmp("compare");
    let cfg = CompareConfig {
        agents: vec![
            LabeledSpec::parse("racer").unwrap(),
            LabeledSpec::parse("pp@pure-pursuit").unwrap(),
        ],
        baselines: "quick".into(),
        seeds: vec![1],
        races_per_pairing: 2,
        max_steps: 300,
        run: None,
        references: true,
    };
    let registry = default_registry();
    let lb = compare::run(&cfg, &out, &registry, false).unwrap();
    let mut names: Vec<&str> = lb.standings.iter().map(|s| s.agent.as_str()).collect();
    names.sort();
    assert_eq!(
        names,
        ["dlc", "individual", "joint", "pp", "racer", "random"]
    );
    let csv = std::fs::read_to_string(out.join("leaderboard.csv")).unwrap();
    assert!(
        csv.starts_with("rank,agent,seeds,races,win_ratio,"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 7);
    let header = csv.lines().next().unwrap();
    for col in [
        "elo,elo_lo,elo_hi",
        "p_improve_vs_dlc,p_improve_vs_dlc_lo",
        ",cycle",
    ] {
        assert!(header.contains(col), "{header}");
    }
    // Every ordered pair of the 6 agents, each the mirror of its reverse.
    let pairs = std::fs::read_to_string(out.join("improvement.csv")).unwrap();
    assert_eq!(pairs.lines().count(), 1 + 6 * 5, "{pairs}");
    for s in &lb.standings {
        for o in &lb.standings {
            let (a, b) = (s.agent.as_str(), o.agent.as_str());
            match (lb.improvement_of(a, b), lb.improvement_of(b, a)) {
                (Some(x), Some(y)) => {
                    assert!((x.point + y.point - 1.0).abs() < 1e-12, "{a} {b}");
                    assert!(
                        x.ci[0] <= x.point && x.point <= x.ci[1],
                        "{a} over {b}: {x:?}"
                    );
                }
                (None, None) => assert_eq!(a, b),
                other => panic!("{a} {b}: {other:?}"),
            }
        }
    }
    let imp = lb.improvement_of("racer", "random").unwrap();
    assert_eq!(
        imp.point, 1.0,
        "racer scores more than random on every track"
    );
    assert!(out.join("leaderboard.png").is_file());
    assert!(out.join("s1/races.csv").is_file());
    let rank = |a: &str| lb.standings.iter().position(|s| s.agent == a).unwrap();
    assert!(rank("dlc") < rank("random"), "{csv}");
    for s in &lb.standings {
        assert_eq!(s.races, 5 * 2, "{}: 5 opponents × 2 races", s.agent);
        let lo_hi = s.win_ratio.ci;
        assert!(lo_hi[0] <= s.win_ratio.point && s.win_ratio.point <= lo_hi[1]);
    }
    let races = std::fs::read_to_string(out.join("s1/races.csv")).unwrap();
    // A compare killed mid-write leaves its temp files; the rerun removes them.
    let debris = [
        out.join(".leaderboard.png.4000000.tmp"),
        out.join("s1/.races.csv.4000000.tmp"),
    ];
    for d in &debris {
        std::fs::write(d, "half a file").unwrap();
    }
    let again = compare::run(&cfg, &out, &registry, false).unwrap();
    assert_eq!(again, lb);
    for d in &debris {
        assert!(!d.exists(), "{} is left", d.display());
    }
    assert_eq!(
        std::fs::read_to_string(out.join("s1/races.csv")).unwrap(),
        races
    );

    let mut taken = cfg.clone();
    taken.agents = vec![LabeledSpec::parse("dlc@racer").unwrap()];
    let e = compare::run(&taken, &tmp("taken"), &registry, false).unwrap_err();
    assert!(format!("{e:#}").contains("another label"), "{e:#}");
    let mut seed = cfg.clone();
    seed.seeds = vec![4];
    let e = compare::run(&seed, &tmp("seed"), &registry, false).unwrap_err();
    assert!(format!("{e:#}").contains("seeds 0..3"), "{e:#}");
    let _ = std::fs::remove_dir_all(&out);
}
