//! `external:CMD`: an agent written in any language, run as a child process that speaks JSON lines
//! on stdin/stdout, so researchers can race their own agents against the baselines and DLC.
//!
//! Protocol (one JSON object per line; `scripts/external_agent.py` is a complete client):
//! 1. The agent starts by printing `{"name": "...", "uses_pixels": bool, "uses_state": bool}`.
//! 2. Per race the harness sends `{"type": "reset", "seed": S, "car": c, "num_agents": N,
//!    "direction": "ccw"|"cw", "track": [[x, y, beta], ...]}`; the agent replies nothing.
//! 3. Per step the harness sends `{"type": "act", "car": c, "pixels": "<base64 96·96·3 RGB>"
//!    (only if uses_pixels), "state": {...} (only if uses_state; the env's `RaceState`)}` and
//!    reads back `{"steer": s, "gas": g, "brake": b}`.
//!
//! The agent must be deterministic given the reset seed for races to replay exactly. A protocol
//! error (a crash, malformed JSON, a non-finite action, a reply line over [`MAX_LINE`] bytes, no
//! reply within the timeout) ends the race with an error naming the command and what it sent.
//!
//! Timeouts: the handshake must arrive within [`HANDSHAKE_TIMEOUT`] and each reply within
//! [`STEP_TIMEOUT`]; `external:timeout=S:CMD` sets the step timeout to S seconds and
//! `external:handshake=S:CMD` the handshake's (both may be given, in either order).
//!
//! Processes: on Linux the command runs under a guardian ([`crate::guardian`]) that ends its whole
//! process tree when the agent is dropped, when a protocol error ends the race, and when the
//! process holding the agent dies by any means, SIGKILL included. No signal handler is installed:
//! the host's (the harness's, Python's) stay its own. Elsewhere the command runs in its own
//! process group, killed when the agent is dropped.

use crate::{Agent, AgentError, AgentKind, Observation, RaceInfo};
use base64::Engine;
use base64::engine::general_purpose::STANDARD as BASE64;
use env::Action;
use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, RecvTimeoutError, sync_channel};
use std::time::Duration;

/// Default time for the agent's handshake line (it may load a model).
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(30);
/// Default time for one step's reply.
pub const STEP_TIMEOUT: Duration = Duration::from_secs(5);
/// The longest reply line read; a longer one is an error (an action is a few dozen bytes).
pub const MAX_LINE: usize = 64 * 1024;
/// How much of an offending line an error quotes.
const QUOTE: usize = 200;

pub struct ExternalAgent {
    command: String,
    child: Child,
    lifeline: Option<group::Lifeline>,
    stdin: ChildStdin,
    lines: Receiver<Result<String, String>>,
    uses_pixels: bool,
    uses_state: bool,
    step_timeout: Duration,
}

/// The command and timeouts of an `external:` spec argument.
fn parse_arg(arg: &str) -> Result<(String, Duration, Duration), AgentError> {
    let (mut handshake, mut step) = (HANDSHAKE_TIMEOUT, STEP_TIMEOUT);
    let mut rest = arg.trim();
    while let Some((head, tail)) = rest.split_once(':') {
        let Some((key, value)) = head.split_once('=') else {
            break;
        };
        let slot = match key.trim() {
            "timeout" => &mut step,
            "handshake" => &mut handshake,
            _ => break,
        };
        let secs: f64 = value.trim().parse().ok().filter(|s: &f64| *s > 0.0 && s.is_finite()).ok_or_else(|| {
            AgentError(format!(
                "external: `{key}={value}` must be a positive number of seconds (e.g. external:timeout=60:python3 agent.py)"
            ))
        })?;
        *slot = Duration::from_secs_f64(secs);
        rest = tail.trim_start();
    }
    if rest.is_empty() {
        return Err(AgentError(
            "external needs a command: external:python3 scripts/external_agent.py".into(),
        ));
    }
    Ok((rest.to_string(), handshake, step))
}

/// Cuts `s` to [`QUOTE`] characters for an error message.
fn quote(s: &str) -> String {
    let s = s.trim_end();
    match s.char_indices().nth(QUOTE) {
        Some((i, _)) => format!("{:?}… ({} bytes)", &s[..i], s.len()),
        None => format!("{s:?}"),
    }
}

/// Reads `out` line by line into `tx` until EOF, an error or an over-long line.
fn read_lines(out: impl std::io::Read, tx: std::sync::mpsc::SyncSender<Result<String, String>>) {
    let mut rd = BufReader::new(out);
    loop {
        let mut line = Vec::new();
        let res = std::io::Read::take(&mut rd, MAX_LINE as u64 + 1).read_until(b'\n', &mut line);
        let msg = match res {
            Ok(0) => Err("the process closed its stdout (did it crash?)".to_string()),
            Ok(_) if line.len() > MAX_LINE && !line.ends_with(b"\n") => Err(format!(
                "a reply line is longer than {MAX_LINE} bytes (starts {})",
                quote(&String::from_utf8_lossy(&line[..QUOTE.min(line.len())]))
            )),
            Ok(_) => Ok(String::from_utf8_lossy(&line).into_owned()),
            Err(e) => Err(format!("read failed: {e}")),
        };
        let last = msg.is_err();
        if tx.send(msg).is_err() || last {
            return;
        }
    }
}

impl ExternalAgent {
    /// Starts `command` with `sh -c` in its own process group and reads its handshake line.
    pub fn spawn(command: &str) -> Result<Self, AgentError> {
        Self::spawn_with(command, HANDSHAKE_TIMEOUT, STEP_TIMEOUT)
    }

    fn spawn_with(
        command: &str,
        handshake: Duration,
        step_timeout: Duration,
    ) -> Result<Self, AgentError> {
        let err = |m: String| AgentError(format!("external agent `{command}`: {m}"));
        let mut cmd = Command::new("sh");
        cmd.arg("-c")
            .arg(command)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        let (mut child, lifeline) =
            group::spawn(&mut cmd).map_err(|e| err(format!("cannot start: {e}")))?;
        let stdin = child.stdin.take().expect("piped stdin");
        let stdout = child.stdout.take().expect("piped stdout");
        let (tx, lines) = sync_channel(4);
        std::thread::spawn(move || read_lines(stdout, tx));
        let mut agent = ExternalAgent {
            command: command.into(),
            child,
            lifeline: Some(lifeline),
            stdin,
            lines,
            uses_pixels: false,
            uses_state: false,
            step_timeout,
        };
        let hello = agent.read(handshake, "handshake").map_err(|e| {
            let e = agent.with_exit_status(e);
            agent.stop();
            err(format!("no handshake line: {e}"))
        })?;
        agent.uses_pixels = hello["uses_pixels"].as_bool().unwrap_or(false);
        agent.uses_state = hello["uses_state"].as_bool().unwrap_or(false);
        Ok(agent)
    }

    fn send(&mut self, v: &Value) -> Result<(), String> {
        writeln!(self.stdin, "{v}")
            .and_then(|_| self.stdin.flush())
            .map_err(|e| format!("write failed (did it crash?): {e}"))
    }

    /// The next line as JSON; `option` names the spec option that sets this wait's limit.
    fn read(&mut self, timeout: Duration, option: &str) -> Result<Value, String> {
        let line = match self.lines.recv_timeout(timeout) {
            Ok(line) => line?,
            Err(RecvTimeoutError::Timeout) => {
                return Err(format!(
                    "no reply within {} s (set another limit with external:{option}=S:CMD)",
                    timeout.as_secs_f64()
                ));
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err("the process closed its stdout (did it crash?)".into());
            }
        };
        serde_json::from_str(&line)
            .map_err(|e| format!("malformed JSON line {}: {e}", quote(&line)))
    }

    /// Where the process closed its stdout, how it exited (waiting up to 1 s for it).
    fn with_exit_status(&mut self, m: String) -> String {
        if !m.contains("closed its stdout") && !m.contains("write failed") {
            return m;
        }
        let t = std::time::Instant::now();
        while t.elapsed() < Duration::from_secs(1) {
            if let Ok(Some(status)) = self.child.try_wait() {
                return format!("{m}; it ended with {status}");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        m
    }

    /// Ends the child's whole process tree and names the agent in the error.
    fn fail(&mut self, m: String) -> AgentError {
        let m = self.with_exit_status(m);
        self.stop();
        AgentError(format!("external agent `{}`: {m}", self.command))
    }

    fn stop(&mut self) {
        if let Some(lifeline) = self.lifeline.take() {
            group::end(&mut self.child, lifeline);
        }
    }

    /// The action in a reply, or why it is not one.
    fn action(reply: &Value, line: &str) -> Result<Action, String> {
        let get = |k: &str| {
            reply
                .get(k)
                .and_then(Value::as_f64)
                .filter(|v| v.is_finite())
        };
        match (get("steer"), get("gas"), get("brake")) {
            (Some(s), Some(g), Some(b)) => Ok(Action::new(s, g, b)),
            _ => Err(format!(
                "reply {} is not {{\"steer\", \"gas\", \"brake\"}} with finite numbers",
                quote(line)
            )),
        }
    }
}

impl Drop for ExternalAgent {
    fn drop(&mut self) {
        self.stop();
    }
}

impl Agent for ExternalAgent {
    fn reset(&mut self, seed: u64, race: &RaceInfo<'_>) {
        if let Err(e) = self.try_reset(seed, race) {
            panic!("{e}");
        }
    }

    fn act(&mut self, obs: &Observation<'_>) -> Action {
        self.try_act(obs).unwrap_or_else(|e| panic!("{e}"))
    }

    fn try_reset(&mut self, seed: u64, race: &RaceInfo<'_>) -> Result<(), AgentError> {
        let track: Vec<[f64; 3]> = race
            .track
            .points
            .iter()
            .map(|p| [p.x, p.y, p.beta])
            .collect();
        let dir = if race.direction == env::Direction::Cw {
            "cw"
        } else {
            "ccw"
        };
        let msg = json!({"type": "reset", "seed": seed, "car": race.car, "num_agents": race.num_agents, "direction": dir, "track": track});
        self.send(&msg).map_err(|e| self.fail(e))
    }

    fn try_act(&mut self, obs: &Observation<'_>) -> Result<Action, AgentError> {
        let mut msg = json!({"type": "act", "car": obs.car});
        if self.uses_pixels {
            msg["pixels"] = Value::String(BASE64.encode(obs.pixels));
        }
        if let (true, Some(s)) = (self.uses_state, obs.state) {
            msg["state"] = serde_json::to_value(s).unwrap_or(Value::Null);
        }
        let timeout = self.step_timeout;
        let reply = self
            .send(&msg)
            .and_then(|_| self.read(timeout, "timeout"))
            .map_err(|e| self.fail(e))?;
        Self::action(&reply, &reply.to_string()).map_err(|e| self.fail(e))
    }

    fn uses_pixels(&self) -> bool {
        self.uses_pixels
    }

    fn uses_state(&self) -> bool {
        self.uses_state
    }
}

pub fn kind() -> AgentKind {
    AgentKind {
        name: "external".into(),
        usage: "external:[timeout=S:][handshake=S:]COMMAND (a process speaking JSON lines; no commas in COMMAND)".into(),
        about: "your own agent in any language, e.g. external:python3 scripts/external_agent.py"
            .into(),
        factory: Arc::new(|spec| {
            let (cmd, handshake, step) = parse_arg(spec.arg.as_deref().unwrap_or(""))?;
            Ok(Box::new(ExternalAgent::spawn_with(&cmd, handshake, step)?))
        }),
    }
}

/// How the command's processes are started and ended on this platform.
#[cfg(target_os = "linux")]
mod group {
    pub use crate::guardian::Lifeline;
    use std::process::{Child, Command};
    use std::time::{Duration, Instant};

    pub fn spawn(cmd: &mut Command) -> std::io::Result<(Child, Lifeline)> {
        crate::guardian::spawn(cmd)
    }

    /// Breaks the lifeline and waits for the guardian to end the tree (it takes milliseconds);
    /// after 2 s the guardian itself is killed.
    pub fn end(child: &mut Child, lifeline: Lifeline) {
        drop(lifeline);
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(2) {
            if !matches!(child.try_wait(), Ok(None)) {
                return;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
}

/// Other Unixes: the command's own process group, killed when the agent ends.
#[cfg(all(unix, not(target_os = "linux")))]
mod group {
    use std::os::unix::process::CommandExt;
    use std::process::{Child, Command};

    pub struct Lifeline;

    pub fn spawn(cmd: &mut Command) -> std::io::Result<(Child, Lifeline)> {
        cmd.process_group(0);
        Ok((cmd.spawn()?, Lifeline))
    }

    pub fn end(child: &mut Child, _: Lifeline) {
        // SAFETY: plain syscall on the group of a child we started.
        unsafe { libc::kill(-(child.id() as i32), libc::SIGKILL) };
        let _ = child.kill();
        let _ = child.wait();
    }
}

#[cfg(not(unix))]
mod group {
    use std::process::{Child, Command};

    pub struct Lifeline;

    pub fn spawn(cmd: &mut Command) -> std::io::Result<(Child, Lifeline)> {
        Ok((cmd.spawn()?, Lifeline))
    }

    pub fn end(child: &mut Child, _: Lifeline) {
        let _ = child.kill();
        let _ = child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timeouts_parse_before_the_command() {
        let (c, h, s) = parse_arg("timeout=60:handshake=2.5:python3 a.py --x=1:2").unwrap();
        assert_eq!(c, "python3 a.py --x=1:2");
        assert_eq!(
            (h, s),
            (Duration::from_secs_f64(2.5), Duration::from_secs(60))
        );
        let (c, h, s) = parse_arg("python3 a.py").unwrap();
        assert_eq!(
            (c.as_str(), h, s),
            ("python3 a.py", HANDSHAKE_TIMEOUT, STEP_TIMEOUT)
        );
        assert!(
            parse_arg("timeout=-1:x")
                .unwrap_err()
                .0
                .contains("positive")
        );
        assert!(
            parse_arg("timeout=5:")
                .unwrap_err()
                .0
                .contains("needs a command")
        );
    }

    /// A process that dies says how; a silent one names the option that sets its limit.
    #[test]
    fn failures_say_how_the_process_ended_and_which_limit_to_raise() {
        let e = ExternalAgent::spawn("echo oops >&2; exit 3")
            .err()
            .unwrap()
            .0;
        assert!(
            e.contains("no handshake line") && e.contains("exit status: 3"),
            "{e}"
        );
        let e = ExternalAgent::spawn_with("sleep 5", Duration::from_millis(200), STEP_TIMEOUT)
            .err()
            .unwrap()
            .0;
        assert!(e.contains("external:handshake=S:CMD"), "{e}");
        let e = ExternalAgent::spawn("kill -9 $$").err().unwrap().0;
        assert!(e.contains("signal: 9"), "{e}");
    }

    #[test]
    fn quotes_are_cut_to_200_characters() {
        let q = quote(&"x".repeat(5000));
        assert!(q.len() < 260 && q.contains("5000 bytes"), "{q}");
    }
}
