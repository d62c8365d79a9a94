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
//! The agent must be deterministic given the reset seed for races to replay exactly. Any protocol
//! error (a crash, malformed JSON, a non-finite action) ends the race with an error naming the command.

use crate::{Agent, AgentError, AgentKind, Observation, RaceInfo};
use base64::Engine;
use base64::engine::general_purpose::STANDARD as BASE64;
use env::Action;
use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::Arc;

pub struct ExternalAgent {
    command: String,
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    uses_pixels: bool,
    uses_state: bool,
}

impl ExternalAgent {
    /// Starts `command` with `sh -c` and reads its handshake line.
    pub fn spawn(command: &str) -> Result<Self, AgentError> {
        let err = |m: String| AgentError(format!("external agent `{command}`: {m}"));
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(command)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| err(format!("cannot start: {e}")))?;
        let stdin = child.stdin.take().expect("piped stdin");
        let stdout = BufReader::new(child.stdout.take().expect("piped stdout"));
        let mut agent = ExternalAgent {
            command: command.into(),
            child,
            stdin,
            stdout,
            uses_pixels: false,
            uses_state: false,
        };
        let hello = agent
            .read()
            .map_err(|e| err(format!("no handshake line: {e}")))?;
        agent.uses_pixels = hello["uses_pixels"].as_bool().unwrap_or(false);
        agent.uses_state = hello["uses_state"].as_bool().unwrap_or(false);
        Ok(agent)
    }

    fn send(&mut self, v: &Value) -> Result<(), String> {
        writeln!(self.stdin, "{v}")
            .and_then(|_| self.stdin.flush())
            .map_err(|e| format!("write failed: {e}"))
    }

    fn read(&mut self) -> Result<Value, String> {
        let mut line = String::new();
        let n = self
            .stdout
            .read_line(&mut line)
            .map_err(|e| format!("read failed: {e}"))?;
        if n == 0 {
            return Err("the process closed its stdout (did it crash?)".into());
        }
        serde_json::from_str(&line).map_err(|e| format!("malformed JSON line {line:?}: {e}"))
    }

    fn fail(&self, m: String) -> ! {
        panic!("external agent `{}`: {m}", self.command)
    }
}

impl Drop for ExternalAgent {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Agent for ExternalAgent {
    fn reset(&mut self, seed: u64, race: &RaceInfo<'_>) {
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
        if let Err(e) = self.send(&msg) {
            self.fail(e);
        }
    }

    fn act(&mut self, obs: &Observation<'_>) -> Action {
        let mut msg = json!({"type": "act", "car": obs.car});
        if self.uses_pixels {
            msg["pixels"] = Value::String(BASE64.encode(obs.pixels));
        }
        if let (true, Some(s)) = (self.uses_state, obs.state) {
            msg["state"] = serde_json::to_value(s).unwrap_or(Value::Null);
        }
        let reply = self
            .send(&msg)
            .and_then(|_| self.read())
            .unwrap_or_else(|e| self.fail(e));
        let get = |k: &str| reply[k].as_f64().filter(|v| v.is_finite());
        match (get("steer"), get("gas"), get("brake")) {
            (Some(s), Some(g), Some(b)) => Action::new(s, g, b),
            _ => self.fail(format!(
                "reply {reply} is not {{\"steer\", \"gas\", \"brake\"}} with finite numbers"
            )),
        }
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
        usage: "external:COMMAND (a process speaking JSON lines; no commas in COMMAND)".into(),
        about: "your own agent in any language, e.g. external:python3 scripts/external_agent.py"
            .into(),
        factory: Arc::new(|spec| {
            let cmd = spec
                .arg
                .as_deref()
                .filter(|c| !c.is_empty())
                .ok_or_else(|| {
                    AgentError(
                        "external needs a command: external:python3 scripts/external_agent.py"
                            .into(),
                    )
                })?;
            Ok(Box::new(ExternalAgent::spawn(cmd)?))
        }),
    }
}
