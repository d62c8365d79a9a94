//! A trained checkpoint as a harness agent: `checkpoint:DIR` (newest stage checkpoint of a `harness
//! train` output directory), `checkpoint:DIR@N` (the one taken after N races), `checkpoint:FILE` (a
//! checkpoint, or weights exported as `FILE.safetensors`), and `baseline:[SET:]METHOD[:sK]`, a
//! committed set's weights ([`crate::baseline_set`], `docs/dlc.md#weights-files`).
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
use crate::baseline_set::{BaselineSet, DEFAULT_BASELINES, baseline_path};
use crate::checkpoint;
use crate::config::{Device, DlcConfig, Method};
use crate::rng::Rng;
use crate::rssm::ACT;
use crate::weights;
use baselines::{Agent, AgentError, AgentKind, Observation, RaceInfo};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

static CACHE: OnceLock<Mutex<BTreeMap<(PathBuf, Device), Policy>>> = OnceLock::new();

/// Loads (once per process) the policy of a checkpoint spec `DIR[@N]`, a checkpoint file or a
/// `.safetensors` weights file, on the CPU (what every agent acts on).
pub fn load_policy(spec: &str) -> anyhow::Result<Policy> {
    load_policy_on(spec, Device::Cpu)
}

/// [`load_policy`] on `device` (`harness imagine --device`).
pub fn load_policy_on(spec: &str, on: Device) -> anyhow::Result<Policy> {
    let weights = Path::new(spec);
    let path = if is_weights_file(weights) {
        weights.to_path_buf()
    } else {
        checkpoint::resolve(spec)?
    };
    let cache = CACHE.get_or_init(|| Mutex::new(BTreeMap::new()));
    let key = (path.clone(), on);
    if let Some(p) = cache.lock().unwrap().get(&key) {
        return Ok(p.clone());
    }
    let device = crate::device(on)?;
    let loaded = if is_weights_file(&path) {
        weights::load(&path, &device)
            .map(|(meta, nets)| Policy::new(&meta.config, &device, &nets.world, &nets.actor))
    } else {
        checkpoint::load_trainer(&path, None, &device)
            .map(|(tr, _)| Policy::new(&tr.cfg, &device, &tr.nets.world, &tr.nets.actor))
    };
    let p = match (loaded, training_of(&path)) {
        (Ok(p), _) => p,
        (Err(e), Some(dir)) => {
            return Err(e.context(format!(
                "{1}: a stage file of the training in {0}; it cannot be repaired: delete {0} and rerun the training (it is deterministic and recreates every file)",
                dir.display(),
                path.display()
            )));
        }
        (Err(e), None) => return Err(e),
    };
    cache.lock().unwrap().insert(key, p.clone());
    Ok(p)
}

/// The `harness train` directory a stage file `DIR/checkpoints/FILE` belongs to, if it is one.
fn training_of(file: &Path) -> Option<&Path> {
    let ck = file.parent()?;
    let dir = ck.parent()?;
    (ck.file_name()? == "checkpoints" && dir.join("config.json").is_file()).then_some(dir)
}

fn is_weights_file(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "safetensors")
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
        usage: "checkpoint:DIR[@N]|FILE".into(),
        about: "a trained individual/joint/dlc agent: the newest stage checkpoint of a `harness train` directory, the one after N races, a checkpoint file or exported FILE.safetensors".into(),
        factory: Arc::new(|spec| {
            let arg = spec.arg.as_deref().ok_or_else(|| AgentError("checkpoint needs a path: checkpoint:DIR[@N] or checkpoint:FILE".into()))?;
            let p = load_policy(arg).map_err(|e| AgentError(format!("{e:#}")))?;
            Ok(Box::new(CheckpointAgent::new(p)))
        }),
    }
}

/// The `baseline` agent kind: a committed set's weights of a method and seed.
pub fn baseline_kind() -> AgentKind {
    AgentKind {
        name: "baseline".into(),
        usage: "baseline:[SET:]METHOD[:sK]".into(),
        about: format!(
            "a committed trained agent: individual, joint or dlc of set {} (default {DEFAULT_BASELINES}), seed s0 by default",
            BaselineSet::listing()
        ),
        factory: Arc::new(|spec| {
            let arg = spec.arg.as_deref().ok_or_else(|| {
                AgentError(
                    "baseline needs a method: baseline:[SET:]METHOD[:sK], e.g. baseline:dlc".into(),
                )
            })?;
            let f = baseline_path(arg).map_err(|e| AgentError(format!("{e:#}")))?;
            let p = load_policy(&f.to_string_lossy()).map_err(|e| AgentError(format!("{e:#}")))?;
            Ok(Box::new(CheckpointAgent::new(p)))
        }),
    }
}
