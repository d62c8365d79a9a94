//! The external-agent protocol end to end: `scripts/external_agent.py` (pure pursuit in Python, over
//! JSON lines) must race exactly like the built-in `pure-pursuit`, and a broken command must fail
//! with an error naming it.

use std::process::Command;

fn race(agents: &str) -> (bool, String, String) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .current_dir(root)
        .args(["race", "--track-seed", "4", "--agents", agents, "--json"])
        .output()
        .expect("harness runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn scores(json: &str) -> Vec<(f64, u64)> {
    let v: serde_json::Value = serde_json::from_str(json).expect("race JSON");
    v["cars"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["total_reward"].as_f64().unwrap(),
                c["tiles"].as_u64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn python_pure_pursuit_races_exactly_like_the_builtin() {
    let (ok_a, a, err_a) = race("pure-pursuit,racer");
    let (ok_b, b, err_b) = race("external:python3 scripts/external_agent.py,racer");
    assert!(ok_a && ok_b, "{err_a}\n{err_b}");
    let (sa, sb) = (scores(&a), scores(&b));
    assert_eq!(sa.len(), 2);
    for (x, y) in sa.iter().zip(&sb) {
        assert_eq!(x.0.to_bits(), y.0.to_bits(), "scores {sa:?} vs {sb:?}");
        assert_eq!(x.1, y.1);
    }
}

#[test]
fn a_broken_external_agent_is_a_clear_error() {
    let (ok, _, err) = race("external:sh -c 'echo not-json',random");
    assert!(!ok);
    assert!(err.contains("external agent"), "{err}");
}
