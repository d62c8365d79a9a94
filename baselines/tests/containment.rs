//! An external agent's whole process tree ends with the process that holds the agent, however
//! that process ends (`guardian.rs`). The holder is this test binary run again as a "host" (the
//! `host` test, inert unless `MCR_CONTAIN_HOST` is set), so it can be killed or made to panic,
//! exit or abort. The agent forks a child, a grandchild in its own session (out of the process
//! group) and a great-grandchild, and every process of the tree records its pid, the wrapper's
//! included.
#![cfg(target_os = "linux")]

use baselines::external::ExternalAgent;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const AGENT: &str = r#"#!/bin/sh
echo $$ >> "$PIDS"
sh "$(dirname "$0")/tree.sh" 2 &
while [ "$(wc -l < "$PIDS")" -lt "${TREE:-4}" ]; do sleep 0.02; done
printf '{"name": "tree", "uses_pixels": false, "uses_state": false}\n'
while read -r line; do
  case "$line" in *'"act"'*) printf '{"steer": 0, "gas": 0, "brake": 0}\n';; esac
done
"#;

/// `tree.sh D`: one level of the agent's descendants. It records its pid and forks the next level
/// until D is 0; the agent's grandchild (level 1) starts a session of its own by `setsid`, out of
/// the agent's process group, and its child, the great-grandchild, lives in that session.
const TREE: &str = r#"#!/bin/sh
echo $$ >> "$PIDS"
next="$(dirname "$0")/tree.sh"
case "$1" in
  2) setsid sh "$next" 1 & ;;
  1) sh "$next" 0 & ;;
esac
exec sleep 1000
"#;

/// A wrapper that forks the agent (the trailing command keeps `sh` from exec'ing it), as pyenv's
/// shims, `conda run` and `uv run` do.
const WRAPPER: &str = r#"#!/bin/sh
echo $$ >> "$PIDS"
TREE=5 sh "$(dirname "$0")/agent.sh"
echo "wrapper: agent ended" >&2
"#;

#[test]
fn host() {
    let (Ok(mode), Ok(cmd)) = (
        std::env::var("MCR_CONTAIN_HOST"),
        std::env::var("MCR_CONTAIN_CMD"),
    ) else {
        return;
    };
    let agent = ExternalAgent::spawn(&cmd).expect("the agent starts");
    println!("ready");
    // The test checks the tree is alive, then says go.
    let mut go = String::new();
    std::io::stdin().read_line(&mut go).unwrap();
    match mode.as_str() {
        "wait" => std::thread::sleep(Duration::from_secs(60)),
        "drop" => {
            drop(agent);
            println!("dropped");
            std::thread::sleep(Duration::from_secs(60));
        }
        "exit" => std::process::exit(0),
        "abort" => std::process::abort(),
        "panic" => panic!("the host panics with a live agent"),
        other => panic!("unknown mode {other}"),
    }
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mcr-contain-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("agent.sh"), AGENT).unwrap();
    std::fs::write(d.join("wrapper.sh"), WRAPPER).unwrap();
    std::fs::write(d.join("tree.sh"), TREE).unwrap();
    d
}

/// Whether `pid` is a live process (a zombie is not).
fn alive(pid: i32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => stat
            .rsplit_once(')')
            .is_some_and(|(_, rest)| !rest.trim_start().starts_with(['Z', 'X'])),
        Err(_) => false,
    }
}

fn pids(file: &Path) -> Vec<i32> {
    std::fs::read_to_string(file)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.trim().parse().ok())
        .collect()
}

/// Starts a host holding an agent run as `shape` and ends it by `how`; every agent process must
/// be gone within 2 s.
fn check(shape: &str, how: &str) {
    let d = dir(&format!("{shape}-{how}"));
    let cmd = match shape {
        "direct" => format!("sh {}/agent.sh", d.display()),
        "wrapper" => format!("sh {}/wrapper.sh", d.display()),
        "cd" => format!("cd {} && sh agent.sh", d.display()),
        other => panic!("{other}"),
    };
    let mode = match how {
        "sigkill" | "sigterm" | "sigint" => "wait",
        m => m,
    };
    let pid_file = d.join("pids");
    let mut host = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "host", "--nocapture", "--test-threads=1"])
        .env("MCR_CONTAIN_HOST", mode)
        .env("MCR_CONTAIN_CMD", &cmd)
        .env("PIDS", &pid_file)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(host.stdout.take().unwrap());
    let mut line = String::new();
    // libtest prints "test host ... " before the host's own output.
    while !line.contains("ready") {
        line.clear();
        assert!(
            out.read_line(&mut line).unwrap() > 0,
            "{shape}/{how}: the host ended before its agent was ready"
        );
    }
    let tree = pids(&pid_file);
    // The agent, its child, grandchild and great-grandchild, and the wrapper that forked the agent.
    let expected = if shape == "wrapper" { 5 } else { 4 };
    assert_eq!(tree.len(), expected, "{shape}/{how}: {tree:?}");
    assert!(tree.iter().all(|&p| alive(p)), "{shape}/{how}: {tree:?}");
    writeln!(host.stdin.as_mut().unwrap(), "go").unwrap();
    let sig = match how {
        "sigkill" => Some(libc::SIGKILL),
        "sigterm" => Some(libc::SIGTERM),
        "sigint" => Some(libc::SIGINT),
        _ => None,
    };
    if let Some(sig) = sig {
        // SAFETY: plain syscall on our own child.
        unsafe { libc::kill(host.id() as i32, sig) };
    }
    let t = Instant::now();
    while tree.iter().any(|&p| alive(p)) && t.elapsed() < Duration::from_secs(2) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let left: Vec<i32> = tree.iter().copied().filter(|&p| alive(p)).collect();
    // Clean up before failing, so a failure leaves no processes behind.
    for &p in &left {
        // SAFETY: plain syscall on processes this test started.
        unsafe { libc::kill(p, libc::SIGKILL) };
    }
    if how == "drop" {
        // The host lives on; only its agent is gone.
        assert!(matches!(host.try_wait(), Ok(None)), "{shape}/{how}");
    }
    let _ = host.kill();
    let _ = host.wait();
    assert!(
        left.is_empty(),
        "{shape}/{how}: agent processes {left:?} outlived their holder by 2 s"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_tree_ends_when_its_holder_is_killed() {
    for shape in ["direct", "wrapper", "cd"] {
        for how in ["sigkill", "sigterm", "sigint"] {
            check(shape, how);
        }
    }
}

#[test]
fn the_tree_ends_when_its_holder_panics_exits_or_aborts() {
    for shape in ["direct", "wrapper", "cd"] {
        for how in ["panic", "exit", "abort"] {
            check(shape, how);
        }
    }
}

#[test]
fn the_tree_ends_when_the_agent_is_dropped() {
    for shape in ["direct", "wrapper", "cd"] {
        check(shape, "drop");
    }
}

/// Creating an external agent leaves the process's signal handlers as they were.
#[test]
fn no_signal_handler_is_installed() {
    let d = dir("signals");
    let before = handler(libc::SIGINT);
    let agent = ExternalAgent::spawn(&format!(
        "PIDS={}/p sh {}/agent.sh",
        d.display(),
        d.display()
    ))
    .expect("the agent starts");
    assert_eq!(handler(libc::SIGINT), before);
    assert_eq!(handler(libc::SIGTERM), libc::SIG_DFL);
    drop(agent);
    let _ = std::fs::remove_dir_all(&d);
}

fn handler(sig: libc::c_int) -> libc::sighandler_t {
    // SAFETY: sigaction with a null new action only reads the current one.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(sig, std::ptr::null(), &mut old);
        old.sa_sigaction
    }
}
