//! Checkpoints that resume exactly (`docs/dlc.md#training-loop`), and the episode files of the replay.
//!
//! A checkpoint holds the config, the counters, the train.csv rows so far, the names of the episode files
//! that make up the replay, every parameter of the three groups and the three Adam states. RNG states
//! need no storage: every stream is re-derived from (seed, race) at race boundaries, which is where
//! checkpoints are taken (see `seeds`). The replay's episodes are immutable files written once, when
//! their race ends, so a checkpoint names them rather than copying gigabytes of frames every time.
//!
//! File format (all little-endian): magic `MCRDLC-CKPT-1\n` or `MCRDLC-EPIS-1\n`, u64 length + JSON
//! header, u64 length + binary payload, u64 FNV-1a-64 of everything before it. Any mismatch (magic,
//! truncation, checksum, config) is an error that names the file. Writes are atomic: temp file, fsync,
//! rename, fsync of the directory.

use crate::config::DlcConfig;
use crate::optim::AdamState;
use crate::replay::Episode;
use crate::rssm::ACT;
use crate::train::{Losses, Trainer};
use anyhow::{Context, Result, anyhow, bail};
use foundation::files::write_atomic;
use foundation::seeds::fnv1a;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

const CKPT_MAGIC: &[u8] = b"MCRDLC-CKPT-1\n";
const EPIS_MAGIC: &[u8] = b"MCRDLC-EPIS-1\n";

fn encode(magic: &[u8], header: &[u8], payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(magic.len() + header.len() + payload.len() + 24);
    out.extend_from_slice(magic);
    out.extend_from_slice(&(header.len() as u64).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let h = fnv1a(&out);
    out.extend_from_slice(&h.to_le_bytes());
    out
}

fn decode<'a>(magic: &[u8], bytes: &'a [u8], path: &Path) -> Result<(&'a [u8], &'a [u8])> {
    let bad = |why: &str| {
        anyhow!(
            "{}: not a valid {} file ({why})",
            path.display(),
            if magic == CKPT_MAGIC {
                "checkpoint"
            } else {
                "episode"
            }
        )
    };
    if bytes.len() < magic.len() + 24 || &bytes[..magic.len()] != magic {
        return Err(bad("wrong magic or too short"));
    }
    let body = &bytes[..bytes.len() - 8];
    let sum = u64::from_le_bytes(bytes[bytes.len() - 8..].try_into().unwrap());
    if fnv1a(body) != sum {
        return Err(bad("checksum mismatch: the file is corrupted or truncated"));
    }
    let mut p = magic.len();
    let take = |p: &mut usize| -> Result<&'a [u8]> {
        if *p + 8 > body.len() {
            return Err(bad("truncated"));
        }
        let n = u64::from_le_bytes(body[*p..*p + 8].try_into().unwrap()) as usize;
        *p += 8;
        if *p + n > body.len() {
            return Err(bad("truncated"));
        }
        let s = &body[*p..*p + n];
        *p += n;
        Ok(s)
    };
    let header = take(&mut p)?;
    let payload = take(&mut p)?;
    Ok((header, payload))
}

fn push_f32s(out: &mut Vec<u8>, v: &[f32]) {
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn f32s(&mut self, n: usize) -> Option<Vec<f32>> {
        let end = self.pos.checked_add(n.checked_mul(4)?)?;
        let s = self.data.get(self.pos..end)?;
        self.pos = end;
        Some(
            s.chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect(),
        )
    }
    fn bytes(&mut self, n: usize) -> Option<&[u8]> {
        let end = self.pos.checked_add(n)?;
        let s = self.data.get(self.pos..end)?;
        self.pos = end;
        Some(s)
    }
}

// ---------------------------------------------------------------- episodes

#[derive(Serialize, Deserialize)]
struct EpisodeHeader {
    size: usize,
    len: usize,
}

pub fn save_episode(path: &Path, e: &Episode) -> Result<()> {
    let frame = e.size * e.size * 3;
    let mut payload = Vec::with_capacity(2 * e.len() * (frame + 4 * (ACT + 1)));
    for car in 0..2 {
        for o in &e.obs[car] {
            payload.extend_from_slice(o);
        }
    }
    for a in &e.actions {
        push_f32s(&mut payload, &a[0]);
        push_f32s(&mut payload, &a[1]);
    }
    for r in &e.rewards {
        push_f32s(&mut payload, r);
    }
    let header = serde_json::to_vec(&EpisodeHeader {
        size: e.size,
        len: e.len(),
    })?;
    write_atomic(path, &encode(EPIS_MAGIC, &header, &payload))
}

pub fn load_episode(path: &Path) -> Result<Episode> {
    let bytes =
        std::fs::read(path).with_context(|| format!("reading episode {}", path.display()))?;
    let (h, payload) = decode(EPIS_MAGIC, &bytes, path)?;
    let h: EpisodeHeader =
        serde_json::from_slice(h).with_context(|| format!("{}: bad header", path.display()))?;
    let frame = h.size * h.size * 3;
    let mut r = Reader {
        data: payload,
        pos: 0,
    };
    let bad = || anyhow!("{}: payload does not match its header", path.display());
    let mut obs: [Vec<Vec<u8>>; 2] = [vec![], vec![]];
    for o in obs.iter_mut() {
        for _ in 0..h.len {
            o.push(r.bytes(frame).ok_or_else(bad)?.to_vec());
        }
    }
    let mut actions = Vec::with_capacity(h.len);
    for _ in 0..h.len {
        let v = r.f32s(2 * ACT).ok_or_else(bad)?;
        actions.push([[v[0], v[1], v[2]], [v[3], v[4], v[5]]]);
    }
    let mut rewards = Vec::with_capacity(h.len);
    for _ in 0..h.len {
        let v = r.f32s(2).ok_or_else(bad)?;
        rewards.push([v[0], v[1]]);
    }
    if r.pos != payload.len() {
        return Err(bad());
    }
    Ok(Episode {
        size: h.size,
        obs,
        actions,
        rewards,
    })
}

// ---------------------------------------------------------------- checkpoints

/// One train.csv row (one per race).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RaceRow {
    pub race: usize,
    pub env_steps: u64,
    pub train_steps: u64,
    /// The race's train steps' mean losses.
    #[serde(flatten)]
    pub losses: Losses,
    pub score_car1: f64,
    pub score_car2: f64,
    /// Wall-clock seconds since training started (the only column that differs after a resume).
    pub wall_s: f64,
}

impl RaceRow {
    /// train.csv's header line.
    pub fn header() -> String {
        ["race", "env_steps", "train_steps"]
            .into_iter()
            .chain(Losses::NAMES)
            .chain(["score_car1", "score_car2", "wall_s"])
            .collect::<Vec<_>>()
            .join(",")
    }

    /// The row as a train.csv line: floats in Rust's shortest round-trip form, `wall_s` to ms.
    pub fn csv(&self) -> String {
        let mut cells = vec![
            self.race.to_string(),
            self.env_steps.to_string(),
            self.train_steps.to_string(),
        ];
        cells.extend(self.losses.values().iter().map(f64::to_string));
        cells.push(self.score_car1.to_string());
        cells.push(self.score_car2.to_string());
        cells.push(format!("{:.3}", self.wall_s));
        cells.join(",")
    }
}

/// Everything of a checkpoint except the tensors.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CheckpointMeta {
    pub config: DlcConfig,
    /// Self-play races trained (the protocol's stage).
    pub races_done: usize,
    pub env_steps: u64,
    pub train_steps: u64,
    pub wall_s: f64,
    pub rows: Vec<RaceRow>,
    /// Episode files (relative to the run directory) in replay order, oldest first.
    pub episodes: Vec<String>,
    /// Shapes of the parameters of world, value, actor, in visit order.
    pub shapes: [Vec<Vec<usize>>; 3],
    /// Adam step counts and which parameters have moments, per group.
    pub adam_t: [u64; 3],
    pub adam_has: [Vec<bool>; 3],
}

pub fn save_checkpoint(path: &Path, meta_in: &CheckpointMeta, tr: &Trainer) -> Result<()> {
    let mut meta = meta_in.clone();
    let groups = [
        crate::nets::read_params(&tr.nets.world),
        crate::nets::read_params(&tr.nets.value),
        crate::nets::read_params(&tr.nets.actor),
    ];
    let opts = [
        tr.opt_model.state(),
        tr.opt_value.state(),
        tr.opt_actor.state(),
    ];
    let mut payload = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        meta.shapes[gi] = g.iter().map(|(s, _)| s.clone()).collect();
        for (_, v) in g {
            push_f32s(&mut payload, v);
        }
    }
    for (gi, o) in opts.iter().enumerate() {
        meta.adam_t[gi] = o.t;
        meta.adam_has[gi] = (0..groups[gi].len())
            .map(|i| matches!(o.moments.get(i), Some(Some(_))))
            .collect();
        for (i, (_, v)) in groups[gi].iter().enumerate() {
            if let Some(Some((m, s))) = o.moments.get(i) {
                assert_eq!(m.len(), v.len());
                push_f32s(&mut payload, m);
                push_f32s(&mut payload, s);
            }
        }
    }
    let header = serde_json::to_vec(&meta)?;
    write_atomic(path, &encode(CKPT_MAGIC, &header, &payload))
}

/// Parameters and optimizer states read from a checkpoint.
pub struct Loaded {
    pub meta: CheckpointMeta,
    pub params: [Vec<(Vec<usize>, Vec<f32>)>; 3],
    pub adam: [AdamState; 3],
}

pub fn read_checkpoint(path: &Path) -> Result<Loaded> {
    let bytes =
        std::fs::read(path).with_context(|| format!("reading checkpoint {}", path.display()))?;
    let (h, payload) = decode(CKPT_MAGIC, &bytes, path)?;
    let meta: CheckpointMeta = serde_json::from_slice(h)
        .with_context(|| format!("{}: bad checkpoint header", path.display()))?;
    let bad = || {
        anyhow!(
            "{}: checkpoint payload does not match its header",
            path.display()
        )
    };
    let mut r = Reader {
        data: payload,
        pos: 0,
    };
    let mut params: [Vec<(Vec<usize>, Vec<f32>)>; 3] = [vec![], vec![], vec![]];
    for gi in 0..3 {
        for s in &meta.shapes[gi] {
            let n = s.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
            params[gi].push((s.clone(), r.f32s(n.ok_or_else(bad)?).ok_or_else(bad)?));
        }
    }
    let mut adam: [AdamState; 3] = std::array::from_fn(|_| AdamState {
        t: 0,
        moments: vec![],
    });
    for gi in 0..3 {
        if meta.adam_has[gi].len() != params[gi].len() {
            return Err(bad());
        }
        adam[gi].t = meta.adam_t[gi];
        for (i, &has) in meta.adam_has[gi].iter().enumerate() {
            let n = params[gi][i].1.len();
            adam[gi].moments.push(if has {
                Some((r.f32s(n).ok_or_else(bad)?, r.f32s(n).ok_or_else(bad)?))
            } else {
                None
            });
        }
    }
    if r.pos != payload.len() {
        return Err(bad());
    }
    const GROUPS: [&str; 3] = ["world", "value", "actor"];
    for (gi, group) in GROUPS.iter().enumerate() {
        for (i, (_, vals)) in params[gi].iter().enumerate() {
            crate::weights::finite(&format!("{group} parameter {i}"), vals)
                .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        }
    }
    Ok(Loaded { meta, params, adam })
}

/// Loads a checkpoint into a fresh trainer. Without `expect` the trainer has the checkpoint's own
/// config. With it, the checkpoint must be of the same run, or of a run that `expect` extends
/// ([`DlcConfig::extended_by`]: more races), and trainer and meta take `expect`; any other config is
/// an error naming the file.
pub fn load_trainer(
    path: &Path,
    expect: Option<&DlcConfig>,
    device: &burn::tensor::Device,
) -> Result<(Trainer, CheckpointMeta)> {
    let mut l = read_checkpoint(path)?;
    if let Some(c) = expect
        && !l.meta.config.extended_by(c)
    {
        bail!(
            "{}: checkpoint was written by a different config (method {}, preset {}, seed {}); this run is method {}, preset {}, seed {} — use another --out or delete the directory",
            path.display(),
            l.meta.config.method,
            l.meta.config.preset,
            l.meta.config.seed,
            c.method,
            c.preset,
            c.seed
        );
    }
    l.meta
        .config
        .validate()
        .map_err(|e| anyhow!("{}: invalid config in checkpoint: {e}", path.display()))?;
    if let Some(c) = expect {
        l.meta.config = c.clone();
    }
    let mut tr = Trainer::new(l.meta.config.clone(), device.clone());
    let [pw, pv, pa] = l.params;
    let ctx = |g: &str, e: String| {
        anyhow!(
            "{}: {g} parameters do not fit the model of its config: {e}",
            path.display()
        )
    };
    tr.nets.world =
        crate::nets::write_params(tr.nets.world, pw).map_err(|e| ctx("world-model", e))?;
    tr.nets.value = crate::nets::write_params(tr.nets.value, pv).map_err(|e| ctx("value", e))?;
    tr.nets.actor = crate::nets::write_params(tr.nets.actor, pa).map_err(|e| ctx("actor", e))?;
    let [aw, av, aa] = l.adam;
    tr.opt_model.load_state(aw);
    tr.opt_value.load_state(av);
    tr.opt_actor.load_state(aa);
    tr.steps = l.meta.train_steps;
    let every = tr.cfg.value_target_every as u64;
    if every > 0 && !tr.steps.is_multiple_of(every) {
        bail!(
            "{}: checkpoint after {} train steps, not a multiple of value_target_every ({every}): the slow value copy its next train step needs is the value model of an earlier step, which a checkpoint does not store",
            path.display(),
            tr.steps
        );
    }
    tr.refresh_value_target();
    Ok((tr, l.meta))
}

/// Stage checkpoint file name after `races` races.
pub fn stage_name(races: usize) -> String {
    format!("ckpt-{races:05}.ckpt")
}

/// The weights file written beside the stage checkpoint after `races` races.
pub fn stage_weights_name(races: usize) -> String {
    format!("ckpt-{races:05}.safetensors")
}

/// A stage checkpoint in `ck_dir` and its parameters as safetensors beside it (written first, so a
/// stage checkpoint that exists has its weights file).
pub fn save_stage(ck_dir: &Path, meta: &CheckpointMeta, tr: &Trainer) -> Result<()> {
    crate::weights::save(
        &ck_dir.join(stage_weights_name(meta.races_done)),
        &weights_meta(meta),
        &tr.nets,
    )?;
    save_checkpoint(&ck_dir.join(stage_name(meta.races_done)), meta, tr)
}

fn weights_meta(meta: &CheckpointMeta) -> crate::weights::WeightsMeta {
    crate::weights::WeightsMeta {
        format: crate::weights::FORMAT.into(),
        races_done: meta.races_done,
        train_steps: meta.train_steps,
        config: meta.config.clone(),
    }
}

/// `harness export`: the parameters of the checkpoint `spec` (`DIR`, `DIR@N` or a file) as a
/// safetensors file at `out`. Returns the checkpoint's path and its metadata.
pub fn export_weights(spec: &str, out: &Path) -> Result<(PathBuf, crate::weights::WeightsMeta)> {
    let path = resolve(spec)?;
    let device = crate::default_device();
    let (wm, nets) = if path.extension().is_some_and(|e| e == "safetensors") {
        crate::weights::load(&path, &device)?
    } else {
        let (tr, meta) = load_trainer(&path, None, &device)?;
        (weights_meta(&meta), tr.nets)
    };
    crate::weights::save(out, &wm, &nets)?;
    Ok((path, wm))
}

/// The resumable checkpoint of a run directory.
pub const RESUME: &str = "resume.ckpt";

/// Resolves `DIR` (newest stage checkpoint) or `DIR@N` (the one after N races) or a checkpoint file.
/// In a pruned training (`train_loop::prune`) a stage is its weights file.
pub fn resolve(spec: &str) -> Result<PathBuf> {
    let (dir, n) =
        match spec.rsplit_once('@') {
            Some((d, n)) => (
                d,
                Some(n.parse::<usize>().map_err(|_| {
                    anyhow!("checkpoint spec {spec:?}: after @ must be a race count")
                })?),
            ),
            None => (spec, None),
        };
    let p = Path::new(dir);
    if p.is_file() && n.is_none() {
        return Ok(p.to_path_buf());
    }
    let ck = p.join("checkpoints");
    if let Some(n) = n {
        let f = ck.join(stage_name(n));
        let w = ck.join(stage_weights_name(n));
        if f.is_file() {
            return Ok(f);
        }
        if w.is_file() {
            return Ok(w);
        }
        bail!(
            "{}: no checkpoint after {n} races (expected {} or {}; if the training ran that far and the file was deleted, delete {dir} and rerun the training: it is deterministic and recreates it)",
            dir,
            f.display(),
            w.display()
        );
    }
    // The newest stage; its checkpoint where both files exist.
    let mut stages: Vec<(String, bool)> = std::fs::read_dir(&ck)
        .with_context(|| format!("{}: not a training output directory (no checkpoints/)", dir))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("ckpt-"))
        .filter_map(|n| {
            let ckpt = n.ends_with(".ckpt");
            let stem = n.strip_suffix(".ckpt").or(n.strip_suffix(".safetensors"))?;
            Some((stem.to_string(), ckpt))
        })
        .collect();
    stages.sort();
    let (stem, ckpt) = stages
        .pop()
        .ok_or_else(|| anyhow!("{}: no stage checkpoints in {}", dir, ck.display()))?;
    Ok(ck.join(format!(
        "{stem}.{}",
        if ckpt { "ckpt" } else { "safetensors" }
    )))
}
