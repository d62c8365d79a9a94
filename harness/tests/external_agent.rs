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

/// Runs a race of `external:SPEC` against `random` and returns (success, stderr).
fn bad_race(spec: &str) -> (bool, String) {
    let (ok, _, err) = race(&format!("external:{spec},random"));
    (ok, err)
}

#[test]
fn malformed_replies_are_errors_naming_the_agent_race_and_step() {
    for reply in [
        "NaN",
        "{\"steer\": 1e999}",
        "null",
        "\"left\"",
        "{\"steer\": 0}",
    ] {
        let (ok, err) = bad_race(&format!(
            "sh -c 'echo {{}}; read l; read l; echo {reply}; sleep 5'"
        ));
        assert!(!ok, "{reply}: {err}");
        assert!(!err.contains("panicked"), "{reply}: {err}");
        assert!(
            err.contains("external agent")
                && err.contains("track seed 4")
                && err.contains("step 1"),
            "{reply}: {err}"
        );
    }
    // A crash after the reset.
    let (ok, err) = bad_race("sh -c 'echo {}; read l; exit 1'");
    assert!(
        !ok && !err.contains("panicked") && err.contains("step 1"),
        "{err}"
    );
}

#[test]
fn a_silent_agent_times_out_and_its_process_group_is_ended() {
    let t = std::time::Instant::now();
    let (ok, err) = bad_race("handshake=1:sleep 30");
    assert!(!ok && err.contains("no reply within 1 s"), "{err}");
    // A reply that never comes: the step timeout, and the agent's grandchild goes with it.
    let (ok, err) = bad_race("timeout=0.5:sh -c 'sleep 3187 & echo {}; sleep 3188'");
    assert!(!ok && err.contains("no reply within 0.5 s"), "{err}");
    assert!(t.elapsed().as_secs() < 20, "{:?}", t.elapsed());
    std::thread::sleep(std::time::Duration::from_millis(300));
    let left = Command::new("pgrep")
        .args(["-f", "sleep 318[78]"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_default();
    assert!(left.trim().is_empty(), "orphans left running: {left}");
}

#[test]
fn an_endless_reply_line_is_cut_and_refused() {
    let (ok, err) = bad_race("python3 -c \"print('x' * 2000000)\"");
    assert!(!ok && err.contains("longer than 65536 bytes"), "{err}");
    assert!(
        err.len() < 4000,
        "the error echoes the line: {} bytes",
        err.len()
    );
}
