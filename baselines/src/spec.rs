//! Agent spec strings (`random`, `random:seed=3`, `pure-pursuit:k=6,gain=2,speed=30,gas=0.3`,
//! `racer`, `checkpoint:PATH`) and the registry that turns them into agents.
//!
//! Grammar: `NAME[:ARG]`. For scripted agents ARG is `key=value` pairs joined by commas; a kind may
//! instead take ARG verbatim (`checkpoint:PATH`). In a list (`--agents A,B,C`) commas separate
//! agents *and* parameters, so a comma-separated piece continues the previous agent when it is a
//! bare `key=value` (has `=` and no `:`), and starts a new agent otherwise.

use crate::Agent;
use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

/// A bad spec string or parameter; the message says what is valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct AgentError(pub String);

/// A parsed spec: the kind's name and the raw text after the first `:`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct AgentSpec {
    pub name: String,
    pub arg: Option<String>,
}

impl AgentSpec {
    pub fn parse(s: &str) -> Result<Self, AgentError> {
        let s = s.trim();
        let (name, arg) = match s.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a.trim().to_string())),
            None => (s, None),
        };
        if name.is_empty() {
            return Err(AgentError(format!(
                "agent spec {s:?} has no name (e.g. `random`, `pure-pursuit:k=6`)"
            )));
        }
        Ok(Self {
            name: name.to_string(),
            arg,
        })
    }

    /// `key=value` parameters of ARG, checked against `allowed` (what the error lists as valid).
    pub fn params(&self, allowed: &[(&str, &str)]) -> Result<Params, AgentError> {
        let mut map = BTreeMap::new();
        let valid = || {
            allowed
                .iter()
                .map(|(k, d)| format!("{k} (default {d})"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if let Some(arg) = &self.arg {
            for piece in arg.split(',').map(str::trim).filter(|p| !p.is_empty()) {
                let (k, v) = piece.split_once('=').ok_or_else(|| {
                    AgentError(format!(
                        "agent `{}`: parameter {piece:?} is not key=value; valid parameters: {}",
                        self.name,
                        valid()
                    ))
                })?;
                let (k, v) = (k.trim(), v.trim());
                if !allowed.iter().any(|(a, _)| *a == k) {
                    return Err(AgentError(format!(
                        "agent `{}` has no parameter `{k}`; valid parameters: {}",
                        self.name,
                        if allowed.is_empty() {
                            "none".to_string()
                        } else {
                            valid()
                        }
                    )));
                }
                if map.insert(k.to_string(), v.to_string()).is_some() {
                    return Err(AgentError(format!(
                        "agent `{}`: parameter `{k}` given twice",
                        self.name
                    )));
                }
            }
        }
        Ok(Params {
            agent: self.name.clone(),
            map,
        })
    }
}

impl fmt::Display for AgentSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.arg {
            Some(a) => write!(f, "{}:{a}", self.name),
            None => write!(f, "{}", self.name),
        }
    }
}

// A spec is stored (run.json) as the string it was written as.
impl serde::Serialize for AgentSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for AgentSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        AgentSpec::parse(&s).map_err(serde::de::Error::custom)
    }
}

/// An agent as a run names it: a label (its name in reports, unique in a run) and its spec.
/// Written `SPEC` (labelled by the spec itself) or `LABEL@SPEC`, e.g. `dlc@checkpoint:runs/x@60`;
/// an `@` after a `:` belongs to the spec (`checkpoint:DIR@N`).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct LabeledSpec {
    pub label: String,
    pub spec: AgentSpec,
}

impl LabeledSpec {
    /// An agent labelled by its own spec string.
    pub fn unlabeled(spec: AgentSpec) -> Self {
        Self {
            label: spec.to_string(),
            spec,
        }
    }

    /// Parses one entry, `SPEC` or `LABEL@SPEC`.
    pub fn parse(entry: &str) -> Result<Self, AgentError> {
        let entry = entry.trim();
        match entry.split_once('@') {
            Some((label, spec)) if !label.contains(':') => {
                let (label, spec) = (label.trim(), spec.trim());
                if label.is_empty() || spec.is_empty() {
                    return Err(AgentError(format!(
                        "agent entry {entry:?}: write LABEL@SPEC (e.g. mine@racer)"
                    )));
                }
                Ok(Self {
                    label: label.to_string(),
                    spec: AgentSpec::parse(spec)?,
                })
            }
            _ => Ok(Self::unlabeled(AgentSpec::parse(entry)?)),
        }
    }
}

/// Splits `--agents A,B,…` into labelled entries (each `SPEC` or `LABEL@SPEC`; the comma rule of
/// the module docs).
pub fn parse_labeled_list(s: &str) -> Result<Vec<LabeledSpec>, AgentError> {
    parse_agent_list(s)?
        .iter()
        .map(|spec| LabeledSpec::parse(&spec.to_string()))
        .collect()
}

/// Splits `--agents A,B,…` into specs (see the module docs for the comma rule).
pub fn parse_agent_list(s: &str) -> Result<Vec<AgentSpec>, AgentError> {
    let mut out: Vec<String> = Vec::new();
    for piece in s.split(',') {
        let p = piece.trim();
        if p.is_empty() {
            return Err(AgentError(format!(
                "agent list {s:?} has an empty entry (two commas in a row?)"
            )));
        }
        let continues = p.contains('=') && !p.contains(':');
        match out.last_mut() {
            Some(last) if continues => {
                last.push(',');
                last.push_str(p);
            }
            _ if continues => {
                return Err(AgentError(format!(
                    "agent list {s:?} starts with parameter {p:?}; write NAME:key=value (e.g. random:seed=3)"
                )));
            }
            _ => out.push(p.to_string()),
        }
    }
    out.iter().map(|a| AgentSpec::parse(a)).collect()
}

/// Checked `key=value` parameters of one spec.
#[derive(Debug, Clone)]
pub struct Params {
    agent: String,
    map: BTreeMap<String, String>,
}

impl Params {
    fn get<T: std::str::FromStr>(
        &self,
        key: &str,
        default: T,
        what: &str,
    ) -> Result<T, AgentError> {
        match self.map.get(key) {
            None => Ok(default),
            Some(v) => v.parse().map_err(|_| {
                AgentError(format!(
                    "agent `{}`: parameter `{key}` must be {what}, got {v:?}",
                    self.agent
                ))
            }),
        }
    }
    pub fn f64(&self, key: &str, default: f64) -> Result<f64, AgentError> {
        let v: f64 = self.get(key, default, "a number")?;
        if !v.is_finite() {
            return Err(AgentError(format!(
                "agent `{}`: parameter `{key}` must be finite",
                self.agent
            )));
        }
        Ok(v)
    }
    pub fn u64(&self, key: &str, default: u64) -> Result<u64, AgentError> {
        self.get(key, default, "a non-negative integer")
    }
    pub fn usize(&self, key: &str, default: usize) -> Result<usize, AgentError> {
        self.get(key, default, "a non-negative integer")
    }
    /// A number that must be greater than 0 (a speed, a grip, a deceleration).
    pub fn positive(&self, key: &str, default: f64) -> Result<f64, AgentError> {
        let v = self.f64(key, default)?;
        if v <= 0.0 {
            return Err(AgentError(format!(
                "agent `{}`: parameter `{key}` must be greater than 0, got {v}",
                self.agent
            )));
        }
        Ok(v)
    }
    /// A number that must be 0 or more (a gain, a distance).
    pub fn non_negative(&self, key: &str, default: f64) -> Result<f64, AgentError> {
        let v = self.f64(key, default)?;
        if v < 0.0 {
            return Err(AgentError(format!(
                "agent `{}`: parameter `{key}` must be 0 or more, got {v}",
                self.agent
            )));
        }
        Ok(v)
    }
    /// A number that must lie in `[lo, hi]`.
    pub fn f64_in(&self, key: &str, default: f64, lo: f64, hi: f64) -> Result<f64, AgentError> {
        let v = self.f64(key, default)?;
        if !(lo..=hi).contains(&v) {
            return Err(AgentError(format!(
                "agent `{}`: parameter `{key}` must be in [{lo}, {hi}], got {v}",
                self.agent
            )));
        }
        Ok(v)
    }
}

/// Builds an agent from its spec; called once per race (in parallel), so it must be cheap or cache.
pub type Factory = Arc<dyn Fn(&AgentSpec) -> Result<Box<dyn Agent>, AgentError> + Send + Sync>;

/// One kind of agent the command line knows.
#[derive(Clone)]
pub struct AgentKind {
    pub name: String,
    /// Usage line shown in errors, e.g. `pure-pursuit[:k=6,gain=2,speed=30,gas=0.3]`.
    pub usage: String,
    pub about: String,
    pub factory: Factory,
}

/// Known agent kinds by name. `Registry::builtin()` has the scripted ones; the harness adds
/// `checkpoint` from the DLC crate with [`Registry::register`].
#[derive(Clone, Default)]
pub struct Registry {
    kinds: BTreeMap<String, AgentKind>,
}

impl Registry {
    pub fn builtin() -> Self {
        let mut r = Registry::default();
        r.register(crate::random::kind());
        r.register(crate::pure_pursuit::kind());
        r.register(crate::racer::kind());
        r.register(crate::external::kind());
        r
    }

    /// Adds (or replaces) a kind.
    pub fn register(&mut self, kind: AgentKind) {
        self.kinds.insert(kind.name.clone(), kind);
    }

    pub fn kinds(&self) -> impl Iterator<Item = &AgentKind> {
        self.kinds.values()
    }

    /// What is valid, one kind a line (used in every "unknown agent" error).
    pub fn usage(&self) -> String {
        self.kinds
            .values()
            .map(|k| format!("  {}  — {}", k.usage, k.about))
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// A fresh agent for one race.
    pub fn build(&self, spec: &AgentSpec) -> Result<Box<dyn Agent>, AgentError> {
        match self.kinds.get(&spec.name) {
            Some(k) => (k.factory)(spec),
            None => Err(AgentError(format!(
                "unknown agent `{}`; valid agents:\n{}",
                spec.name,
                self.usage()
            ))),
        }
    }

    /// Parses and builds once, so bad specs fail before any race starts.
    pub fn check(&self, spec: &str) -> Result<AgentSpec, AgentError> {
        let s = AgentSpec::parse(spec)?;
        self.build(&s)?;
        Ok(s)
    }

    /// Builds an already parsed spec once, so a bad one fails before any race starts.
    pub fn check_spec(&self, spec: &AgentSpec) -> Result<(), AgentError> {
        self.build(spec).map(drop)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn list_splitting_keeps_parameters_with_their_agent() {
        let l = parse_agent_list("random:seed=3,pure-pursuit:k=6,gain=2,speed=30,gas=0.3,racer")
            .unwrap();
        let s: Vec<String> = l.iter().map(|a| a.to_string()).collect();
        assert_eq!(
            s,
            [
                "random:seed=3",
                "pure-pursuit:k=6,gain=2,speed=30,gas=0.3",
                "racer"
            ]
        );
        assert_eq!(parse_agent_list("random,random").unwrap().len(), 2);
        assert_eq!(
            parse_agent_list("checkpoint:runs/a/b.ckpt,racer").unwrap()[0]
                .arg
                .as_deref(),
            Some("runs/a/b.ckpt")
        );
        assert!(parse_agent_list("seed=3,random").is_err());
        assert!(parse_agent_list("random,,racer").is_err());
    }

    #[test]
    fn labels_and_specs_parse_once_and_round_trip() {
        let e = parse_labeled_list("dlc@racer:vmax=50,lat=100,pure-pursuit,joint@random:seed=2")
            .unwrap();
        let got: Vec<(String, String)> = e
            .iter()
            .map(|l| (l.label.clone(), l.spec.to_string()))
            .collect();
        assert_eq!(
            got,
            [
                ("dlc".into(), "racer:vmax=50,lat=100".into()),
                ("pure-pursuit".into(), "pure-pursuit".into()),
                ("joint".into(), "random:seed=2".into()),
            ]
        );
        // An `@` after the kind's colon is the spec's own (a checkpoint's stage).
        let c = LabeledSpec::parse("checkpoint:runs/a@60").unwrap();
        assert_eq!(c.label, "checkpoint:runs/a@60");
        assert_eq!(c.spec.arg.as_deref(), Some("runs/a@60"));
        assert!(parse_labeled_list("@racer").is_err());
        assert!(LabeledSpec::parse("mine@").is_err());
        let json = serde_json::to_string(&e[0]).unwrap();
        assert_eq!(json, r#"{"label":"dlc","spec":"racer:vmax=50,lat=100"}"#);
        assert_eq!(serde_json::from_str::<LabeledSpec>(&json).unwrap(), e[0]);
    }

    #[test]
    fn unknown_agents_and_parameters_list_what_is_valid() {
        let r = Registry::builtin();
        let e = r.check("rnadom").err().unwrap().0;
        assert!(
            e.contains("unknown agent `rnadom`")
                && e.contains("pure-pursuit")
                && e.contains("racer"),
            "{e}"
        );
        let e = r.check("pure-pursuit:kk=3").err().unwrap().0;
        assert!(
            e.contains("no parameter `kk`") && e.contains("gain (default 2)"),
            "{e}"
        );
        let e = r.check("pure-pursuit:gain=fast").err().unwrap().0;
        assert!(e.contains("must be a number"), "{e}");
        let e = r.check("random:seed=1,seed=2").err().unwrap().0;
        assert!(e.contains("given twice"), "{e}");
        assert!(r.check("racer").is_ok());
        assert!(r.check("random:seed=3").is_ok());
    }
}
