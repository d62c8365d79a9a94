//! A trained checkpoint as a harness agent: `checkpoint:DIR` (newest stage checkpoint of a `harness
//! train` output directory), `checkpoint:DIR@N` (the one taken after N races) or `checkpoint:FILE`.
//!
//! Evaluation mode (`docs/dlc.md#acting`): action mode and posterior mean, so the agent is
//! deterministic and needs no seed. Loaded policies are cached by path (the registry builds one agent
//! per race, in parallel).
//!
//! `joint` is privileged (`docs/dlc.md#acting`): it reads the opponent's true frame
//! (`obs.all_pixels`) and the action the opponent took at the previous step (`obs.prev_actions`).
//! With more than two cars the opponent is the next car index (cyclically) **[choice]**; racing alone
//! it sees its own frame and a zero action in the opponent slot **[choice]**. `individual` and `dlc`
//! read only `obs.pixels`.

use crate::agent::{Policy, Racer, View, to_env_action};
use crate::checkpoint;
use crate::config::{DlcConfig, Method};
use crate::rssm::ACT;
use crate::seeds::Rng;
use baselines::{Agent, AgentError, AgentKind, Observation, RaceInfo};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

static CACHE: OnceLock<Mutex<BTreeMap<PathBuf, Policy>>> = OnceLock::new();

/// Loads (once per process) the policy of a checkpoint spec `DIR[@N]` or a file.
pub fn load_policy(spec: &str) -> anyhow::Result<Policy> {
    let path = checkpoint::resolve(spec)?;
    let cache = CACHE.get_or_init(|| Mutex::new(BTreeMap::new()));
    if let Some(p) = cache.lock().unwrap().get(&path) {
        return Ok(p.clone());
    }
    let device = crate::default_device();
    let (tr, _) = checkpoint::load_trainer(&path, None, &device)?;
    let p = Policy::new(&tr.cfg, &device, &tr.nets.world, &tr.nets.actor);
    cache.lock().unwrap().insert(path, p.clone());
    Ok(p)
}

/// Env action → policy space (inverse of [`to_env_action`] under the checkpoint's action map).
pub fn from_env_action(cfg: &DlcConfig, a: &env::Action) -> [f32; ACT] {
    cfg.action_map.from_env(a.steer, a.gas, a.brake)
}

pub struct CheckpointAgent {
    racer: Racer,
    rng: Rng,
}

impl CheckpointAgent {
    pub fn new(policy: Policy) -> Self {
        Self {
            racer: Racer::new(policy, 1, false),
            rng: Rng::new(0),
        }
    }

    pub fn method(&self) -> Method {
        self.racer.policy.cfg.method
    }
}

impl Agent for CheckpointAgent {
    fn reset(&mut self, _seed: u64, _race: &RaceInfo<'_>) {
        self.racer.reset();
    }

    fn act(&mut self, obs: &Observation<'_>) -> env::Action {
        let n = obs.all_pixels.len();
        let opponent = if self.method() == Method::Joint && n > 1 {
            let j = (obs.car + 1) % n;
            let prev = obs
                .prev_actions
                .get(j)
                .map(|a| from_env_action(&self.racer.policy.cfg, a))
                .unwrap_or([0.0; ACT]);
            Some((obs.all_pixels[j].as_slice(), prev))
        } else {
            None
        };
        let view = View {
            own: obs.pixels,
            opponent,
        };
        let a = self.racer.act(&[view], &mut self.rng)[0];
        let a = to_env_action(&self.racer.policy.cfg, a);
        env::Action::new(a[0] as f64, a[1] as f64, a[2] as f64)
    }
}

/// The `checkpoint` agent kind for the harness registry.
pub fn checkpoint_kind() -> AgentKind {
    AgentKind {
        name: "checkpoint".into(),
        usage: "checkpoint:DIR[@N]".into(),
        about: "a trained individual/joint/dlc agent: the newest stage checkpoint of a `harness train` directory, or the one after N races".into(),
        factory: Arc::new(|spec| {
            let arg = spec.arg.as_deref().ok_or_else(|| AgentError("checkpoint needs a path: checkpoint:DIR[@N]".into()))?;
            let p = load_policy(arg).map_err(|e| AgentError(format!("{e:#}")))?;
            Ok(Box::new(CheckpointAgent::new(p)))
        }),
    }
}
