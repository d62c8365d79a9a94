//! The training loop (paper Algorithm 1, `docs/dlc.md#training-loop`):
//!
//! 1. fill the replay with `prefill_races` random-action races;
//! 2. for each of K races: a self-play race with both cars driven by the current learner (each car its
//!    own decentralised filter, exploration noise on), store both cars' transitions;
//! 3. after each race, S train steps (batch B × L), each a model update then a behaviour update;
//! 4. checkpoint at the protocol's stages (and a resumable checkpoint every `resume_every` races).
//!
//! Env details mirrored from the paper: colours and start positions randomised every race
//! (`randomize_colors`, `StartOrder::Random`), no backwards-driving penalty (the env has none).
//!
//! Output directory layout: `config.json`, `train.csv`, `episodes/*.ep` (the replay),
//! `checkpoints/ckpt-NNNNN.ckpt` (stages, after N races), `checkpoints/resume.ckpt`.
//! Rerunning the same command on the same directory resumes from `resume.ckpt` and ends with the same
//! `train.csv` (except the `wall_s` column) and the same weights as an uninterrupted run.

use crate::agent::{Policy, Racer, View, to_env_action};
use crate::checkpoint::{self, CheckpointMeta, RESUME, RaceRow};
use crate::config::DlcConfig;
use crate::replay::{Episode, Replay, downsample};
use crate::rng::{Purpose, Rng};
use crate::rssm::ACT;
use crate::train::{Losses, StepMetrics, Trainer};
use anyhow::{Context, Result, bail};
use foundation::files;
use foundation::seeds;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the loop needs from a two-car race env (frames are 96×96×3 HWC u8).
pub trait RaceEnv {
    /// New race from `seed` (track, colours, start slots); each car's first frame.
    fn reset(&mut self, seed: u64) -> Result<[Vec<u8>; 2]>;
    /// One env step with env-space actions (steer, gas, brake); frames, rewards, race over.
    fn step(&mut self, actions: [[f32; 3]; 2]) -> Result<([Vec<u8>; 2], [f64; 2], bool)>;
    /// Reward each car earned inside `reset` that the first `step` pays out whatever the action: the
    /// tiles under the spawned wheels (`docs/env.md#start-credit`). Envs without one: 0.
    fn start_credit(&self) -> [f64; 2] {
        [0.0; 2]
    }
}

/// The real env, configured as the paper's training races (`docs/dlc.md#training-loop`).
pub struct McrEnv(pub env::MultiCarRacing);

impl McrEnv {
    pub fn training(race_steps: u32) -> Result<Self> {
        let cfg = env::EnvConfig {
            num_agents: 2,
            randomize_colors: true,
            start_order: env::StartOrder::Random,
            max_episode_steps: race_steps,
            ..Default::default()
        };
        Ok(McrEnv(
            env::MultiCarRacing::new(cfg).map_err(|e| anyhow::anyhow!("{e}"))?,
        ))
    }
}

fn two(v: Vec<Vec<u8>>) -> Result<[Vec<u8>; 2]> {
    let n = v.len();
    <[Vec<u8>; 2]>::try_from(v).map_err(|_| anyhow::anyhow!("expected 2 observations, got {n}"))
}

impl RaceEnv for McrEnv {
    fn reset(&mut self, seed: u64) -> Result<[Vec<u8>; 2]> {
        two(self
            .0
            .reset(Some(seed))
            .map_err(|e| anyhow::anyhow!("{e}"))?)
    }

    fn step(&mut self, a: [[f32; 3]; 2]) -> Result<([Vec<u8>; 2], [f64; 2], bool)> {
        let acts: Vec<env::Action> = a
            .iter()
            .map(|x| env::Action::new(x[0] as f64, x[1] as f64, x[2] as f64))
            .collect();
        let r = self.0.step(&acts).map_err(|e| anyhow::anyhow!("{e}"))?;
        let done = r.terminated.iter().chain(&r.truncated).any(|&d| d);
        Ok((two(r.observations)?, [r.rewards[0], r.rewards[1]], done))
    }

    fn start_credit(&self) -> [f64; 2] {
        // After reset no step has been paid yet, so the running total is exactly the spawn credit.
        let st = self.0.state();
        [st.cars[0].total_reward, st.cars[1].total_reward]
    }
}

/// Who drives a race.
pub enum Driver<'a> {
    /// Uniform random actions in policy space (Dreamer's prefill).
    Random,
    Learner(&'a mut Racer),
}

/// One race of at most `cfg.agent_steps()` agent steps; returns the episode and both cars' scores
/// (cumulative env reward, −100 included) and the env steps taken.
pub fn run_race(
    cfg: &DlcConfig,
    envr: &mut dyn RaceEnv,
    driver: Driver,
    track_seed: u64,
    rng: &mut Rng,
) -> Result<(Episode, [f64; 2], u64)> {
    let s = cfg.image_size;
    let mut frames = envr.reset(track_seed)?;
    // Config `drop_start_credit`: the learner's first reward without the spawn credit (scores keep it).
    let mut credit = if cfg.drop_start_credit {
        envr.start_credit()
    } else {
        [0.0; 2]
    };
    let small = |f: &[Vec<u8>; 2]| [downsample(&f[0], 96, s), downsample(&f[1], 96, s)];
    let mut ep = Episode::new(s, small(&frames));
    let mut scores = [0.0f64; 2];
    let mut env_steps = 0u64;
    let mut prev: [[f32; ACT]; 2] = [[0.0; ACT]; 2];
    let mut racer = match driver {
        Driver::Random => None,
        Driver::Learner(r) => {
            r.reset();
            Some(r)
        }
    };
    for _ in 0..cfg.agent_steps() {
        let acts: [[f32; ACT]; 2] = match racer.as_mut() {
            None => {
                std::array::from_fn(|_| std::array::from_fn(|_| (rng.uniform() * 2.0 - 1.0) as f32))
            }
            Some(r) => {
                let views = [
                    View {
                        own: &frames[0],
                        opponent: Some((&frames[1], prev[1])),
                    },
                    View {
                        own: &frames[1],
                        opponent: Some((&frames[0], prev[0])),
                    },
                ];
                let a = r.act(&views, rng);
                [a[0], a[1]]
            }
        };
        let env_a = [to_env_action(cfg, acts[0]), to_env_action(cfg, acts[1])];
        let mut rew = [0.0f64; 2];
        let mut done = false;
        for _ in 0..cfg.action_repeat {
            let (f, r, d) = envr.step(env_a)?;
            env_steps += 1;
            frames = f;
            rew[0] += r[0];
            rew[1] += r[1];
            if d {
                done = true;
                break;
            }
        }
        scores[0] += rew[0];
        scores[1] += rew[1];
        let learn = [rew[0] - credit[0], rew[1] - credit[1]];
        credit = [0.0; 2];
        ep.push(small(&frames), acts, [learn[0] as f32, learn[1] as f32]);
        prev = acts;
        if done {
            break;
        }
    }
    Ok((ep, scores, env_steps))
}

/// Progress callback: a finished race's row and the total number of races.
pub type OnRace = Box<dyn FnMut(&RaceRow, usize)>;

/// Options of one `train` call that are not part of the config.
pub struct TrainOptions {
    pub out: PathBuf,
    /// Print one progress line per race to stderr.
    pub progress: bool,
    /// Stop (as if killed) after this many races of this call — for resume tests.
    pub stop_after: Option<usize>,
    /// Called after every race with its row and the total number of races (progress bars).
    pub on_race: Option<OnRace>,
}

impl TrainOptions {
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            progress: false,
            stop_after: None,
            on_race: None,
        }
    }
}

/// Summary of a finished `train` call.
#[derive(Debug, Clone)]
pub struct TrainSummary {
    pub races_done: usize,
    /// Races trained by this call (0: the directory was already done).
    pub races_run: usize,
    pub env_steps: u64,
    pub train_steps: u64,
}

fn write_csv(path: &Path, rows: &[RaceRow]) -> Result<()> {
    let mut s = RaceRow::header();
    s.push('\n');
    for r in rows {
        s.push_str(&r.csv());
        s.push('\n');
    }
    files::write_atomic(path, s.as_bytes())
}

/// Prepares a training directory for `cfg`: its `checkpoints/` and `episodes/` folders, and
/// `config.json`, which must hold `cfg` or a config that `cfg` extends (more races). Returns the
/// checkpoint folder. A [pruned](prune) run gets no `episodes/` back.
fn open_run_dir(out: &Path, cfg: &DlcConfig, pruned: bool) -> Result<PathBuf> {
    let ck_dir = out.join("checkpoints");
    let ep_dir = out.join("episodes");
    let cfg_path = out.join("config.json");
    let found = if has_training(out)? {
        files::read_manifest::<DlcConfig>(&cfg_path, "DLC config")?
    } else {
        None
    };
    if let Some(old) = found {
        if !old.extended_by(cfg) {
            if old.device != cfg.device {
                bail!(
                    "{}: this directory was trained on --device {}; resume it with --device {} (the device changes the numbers, so a run stays on one)",
                    cfg_path.display(),
                    old.device.name(),
                    old.device.name()
                );
            }
            bail!(
                "{}: this directory was trained with a different config (method {}, preset {}, seed {}); it differs in {} (directory → now); use another --out, or `--set KEY=VALUE` with the directory's values to resume it (only `races` may change, and only upwards: train longer)",
                cfg_path.display(),
                old.method,
                old.preset,
                old.seed,
                old.differences(cfg).join(", ")
            );
        }
        if old != *cfg {
            // Training longer: config.json records the new race count.
            files::write_manifest(&cfg_path, cfg)?;
        }
    } else {
        // No config yet, or one whose training never wrote anything (a command killed or failed
        // right after writing it): this command's config becomes the directory's.
        files::write_manifest(&cfg_path, cfg)?;
    }
    let dirs = [out, ck_dir.as_path(), ep_dir.as_path()];
    for d in &dirs[..if pruned { 2 } else { 3 }] {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
        files::remove_temp_files(d)?;
    }
    Ok(ck_dir)
}

/// Whether a training has written anything into `out` beyond its config: `train.csv`, or a file in
/// `checkpoints/` or `episodes/` that is not a temp file.
fn has_training(out: &Path) -> Result<bool> {
    if out.join("train.csv").exists() {
        return Ok(true);
    }
    for sub in ["checkpoints", "episodes"] {
        let d = out.join(sub);
        if !d.is_dir() {
            continue;
        }
        for e in std::fs::read_dir(&d).with_context(|| format!("reading {}", d.display()))? {
            if !files::is_temp_name(&e?.file_name().to_string_lossy()) {
                return Ok(true);
            }
        }
    }
    Ok(false)
}

/// After a finished training: removes what only training on needs, the replay (`episodes/`) and
/// the checkpoints with optimiser state (`checkpoints/*.ckpt`), and keeps `config.json`,
/// `train.csv` and every stage's weights file, which the evaluations act from
/// (`docs/dlc.md#training-loop`). `resume.ckpt` goes first: a prune cut off halfway leaves a run that
/// reads as pruned, and the next prune removes the rest. A run that is not finished is refused.
pub fn prune(out: &Path, cfg: &DlcConfig) -> Result<()> {
    let ck_dir = out.join("checkpoints");
    let resume = ck_dir.join(RESUME);
    if resume.exists() {
        let meta = checkpoint::read_checkpoint(&resume)?.meta;
        if meta.races_done < cfg.races {
            bail!(
                "{}: the training has run {} of {} races; only a finished training is pruned",
                out.display(),
                meta.races_done,
                cfg.races
            );
        }
        let last = ck_dir.join(checkpoint::stage_weights_name(meta.races_done));
        if !last.is_file() {
            bail!(
                "{}: no weights file of the last stage; not pruned",
                last.display()
            );
        }
        std::fs::remove_file(&resume).with_context(|| format!("removing {}", resume.display()))?;
    } else if pruned_training(out)?.is_none() {
        bail!(
            "{}: neither a finished nor a pruned training",
            out.display()
        );
    }
    for e in std::fs::read_dir(&ck_dir).with_context(|| format!("reading {}", ck_dir.display()))? {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == "ckpt") {
            std::fs::remove_file(&p).with_context(|| format!("removing {}", p.display()))?;
        }
    }
    let ep = out.join("episodes");
    if ep.exists() {
        std::fs::remove_dir_all(&ep).with_context(|| format!("removing {}", ep.display()))?;
    }
    Ok(())
}

/// The race count of a [pruned](prune) training in `out`: no `resume.ckpt`, a `train.csv` with rows,
/// and the weights file of its last race. `None` for anything else.
fn pruned_training(out: &Path) -> Result<Option<usize>> {
    let csv = out.join("train.csv");
    if out.join("checkpoints").join(RESUME).exists() || !csv.is_file() {
        return Ok(None);
    }
    let text =
        std::fs::read_to_string(&csv).with_context(|| format!("reading {}", csv.display()))?;
    let races = text.lines().skip(1).filter(|l| !l.is_empty()).count();
    let last = out
        .join("checkpoints")
        .join(checkpoint::stage_weights_name(races));
    Ok((races > 0 && last.is_file()).then_some(races))
}

/// What a rerun of a pruned training reports: done, if it ran `cfg.races`; an error if more are
/// asked of it, since its replay and optimiser state are gone.
fn finished_summary(
    out: &Path,
    cfg: &DlcConfig,
    done: usize,
    progress: bool,
) -> Result<TrainSummary> {
    if done < cfg.races {
        bail!(
            "{}: this training finished after {done} races and was pruned (its replay and optimiser state were removed), so it cannot train to {}; train into a new --out",
            out.display(),
            cfg.races
        );
    }
    stages_present(out, cfg, done)?;
    if progress {
        eprintln!("{}: already done ({done} races)", out.display());
    }
    let (env_steps, train_steps) = last_counts(out)?;
    Ok(TrainSummary {
        races_done: done,
        races_run: 0,
        env_steps,
        train_steps,
    })
}

/// A finished training's stages must all be there, since the evaluations act from them: a missing
/// one is an error that says how to recover (a training is deterministic, so rerunning recreates
/// it exactly).
fn stages_present(out: &Path, cfg: &DlcConfig, done: usize) -> Result<()> {
    let ck = out.join("checkpoints");
    let every = cfg.checkpoint_every.max(1);
    let missing: Vec<String> = (0..=done)
        .filter(|r| r % every == 0 || *r == done)
        .filter(|&r| {
            !ck.join(checkpoint::stage_weights_name(r)).is_file()
                && !ck.join(checkpoint::stage_name(r)).is_file()
        })
        .map(checkpoint::stage_weights_name)
        .collect();
    if !missing.is_empty() {
        bail!(
            "{}: the training is done, but its stage file(s) {} are missing (deleted?), and the evaluations act from them; delete {} and rerun: training is deterministic and recreates every file",
            ck.display(),
            missing.join(", "),
            out.display()
        );
    }
    Ok(())
}

/// The `env_steps` and `train_steps` of `train.csv`'s last row, read by column name and type.
fn last_counts(out: &Path) -> Result<(u64, u64)> {
    #[derive(serde::Deserialize)]
    struct Counts {
        env_steps: u64,
        train_steps: u64,
    }
    let csv = out.join("train.csv");
    let mut last = None;
    let mut rd =
        ::csv::Reader::from_path(&csv).with_context(|| format!("reading {}", csv.display()))?;
    for row in rd.deserialize::<Counts>() {
        last = Some(row.with_context(|| format!("{}: a row without step counts", csv.display()))?);
    }
    let c = last.ok_or_else(|| anyhow::anyhow!("{}: no rows", csv.display()))?;
    Ok((c.env_steps, c.train_steps))
}

/// Runs (or resumes) Algorithm 1 in `opts.out` with `env_factory` building the race env.
pub fn train(
    cfg: &DlcConfig,
    opts: &mut TrainOptions,
    env_factory: &mut dyn FnMut() -> Result<Box<dyn RaceEnv>>,
) -> Result<TrainSummary> {
    cfg.validate()
        .map_err(|e| anyhow::anyhow!("invalid config: {e}"))?;
    let out = &opts.out;
    // The device and the env are set up before anything is written, so a config they refuse
    // leaves no trace.
    let device = crate::device(cfg.device)?;
    if let Some(note) = crate::device_note(cfg) {
        eprintln!("{note}");
    }
    // Nothing is written into a directory of something else, not even the lock.
    files::ensure_ours(out, "config.json", "training run", &[])?;
    let _lock = files::DirLock::acquire(out)?;
    let mut envr = env_factory()?;
    let finished = pruned_training(out)?;
    let ck_dir = open_run_dir(out, cfg, finished.is_some())?;
    let resume_path = ck_dir.join(RESUME);
    if let Some(done) = finished {
        return finished_summary(out, cfg, done, opts.progress);
    }
    let t_start = Instant::now();
    let (mut tr, mut meta, mut replay) = if resume_path.exists() {
        resume(out, cfg, &resume_path, &device, opts.progress)?
    } else {
        start(out, cfg, &ck_dir, &device, envr.as_mut())?
    };
    let wall0 = meta.wall_s;
    write_csv(&out.join("train.csv"), &meta.rows)?;
    let mut this_call = 0;
    while meta.races_done < cfg.races {
        if opts.stop_after.is_some_and(|n| this_call >= n) {
            break;
        }
        let race = meta.races_done;
        let policy = Policy::new(cfg, &device, &tr.nets.world, &tr.nets.actor);
        let mut racer = Racer::new(policy, 2, true);
        let mut rng = Rng::derived(cfg.seed, Purpose::Explore, race as u64);
        let (ep, scores, n) = run_race(
            cfg,
            envr.as_mut(),
            Driver::Learner(&mut racer),
            seeds::trainer(cfg.seed, Purpose::Track, race as u64),
            &mut rng,
        )?;
        meta.env_steps += n;
        let name = format!("episodes/race-{race:05}.ep");
        checkpoint::save_episode(&out.join(&name), &ep)?;
        replay.add(ep);
        meta.episodes.push(name);
        let keep = meta.episodes.len().saturating_sub(cfg.replay_races);
        meta.episodes.drain(..keep);
        let ms = train_steps(cfg, &mut tr, &replay, race, &ck_dir)?;
        meta.train_steps = tr.steps;
        meta.races_done += 1;
        meta.wall_s = wall0 + t_start.elapsed().as_secs_f64();
        let losses = Losses::mean(ms.iter().map(|m| &m.losses));
        let row = RaceRow {
            race: meta.races_done,
            env_steps: meta.env_steps,
            train_steps: meta.train_steps,
            losses,
            score_car1: scores[0],
            score_car2: scores[1],
            wall_s: meta.wall_s,
        };
        if opts.progress {
            eprintln!(
                "[{} {}] race {}/{}: scores {:.1} {:.1}  model {:.2} (img {:.2} rew {:.3} kl {:.2})  actor {:.3} value {:.3}  {:.0}s",
                cfg.method,
                cfg.preset,
                row.race,
                cfg.races,
                row.score_car1,
                row.score_car2,
                row.losses.model_loss,
                row.losses.image_loss,
                row.losses.reward_loss,
                row.losses.kl,
                row.losses.actor_loss,
                row.losses.value_loss,
                row.wall_s
            );
        }
        if let Some(f) = opts.on_race.as_mut() {
            f(&row, cfg.races);
        }
        meta.rows.push(row);
        if meta.races_done % cfg.checkpoint_every == 0 || meta.races_done == cfg.races {
            checkpoint::save_stage(&ck_dir, &meta, &tr)?;
        }
        if meta.races_done % cfg.resume_every == 0 || meta.races_done == cfg.races {
            checkpoint::save_checkpoint(&resume_path, &meta, &tr)?;
            write_csv(&out.join("train.csv"), &meta.rows)?;
        }
        this_call += 1;
    }
    Ok(TrainSummary {
        races_done: meta.races_done,
        races_run: this_call,
        env_steps: meta.env_steps,
        train_steps: meta.train_steps,
    })
}

/// Reloads an interrupted training from its resume checkpoint: the trainer, its metadata and the
/// replay buffer's episodes.
fn resume(
    out: &Path,
    cfg: &DlcConfig,
    resume_path: &Path,
    device: &burn::tensor::Device,
    progress: bool,
) -> Result<(Trainer, CheckpointMeta, Replay)> {
    // A corrupted resume checkpoint or episode cannot be repaired, but the training is
    // deterministic: rerun from scratch, it recreates the same rows and files.
    let recover = || {
        format!(
            "cannot resume the training in {0} from its files; delete {0} and rerun the training (it is deterministic and recreates the same rows and files)",
            out.display()
        )
    };
    let (tr, meta) =
        checkpoint::load_trainer(resume_path, Some(cfg), device).with_context(recover)?;
    let mut replay = Replay::new(cfg.replay_races);
    for name in &meta.episodes {
        replay.add(checkpoint::load_episode(&out.join(name)).with_context(recover)?);
    }
    if meta.races_done >= cfg.races {
        stages_present(out, cfg, meta.races_done)?;
    }
    if progress && meta.races_done >= cfg.races {
        eprintln!(
            "{}: already done ({} races)",
            out.display(),
            meta.races_done
        );
    } else if progress {
        eprintln!(
            "resuming {} after {} races from {}",
            out.display(),
            meta.races_done,
            resume_path.display()
        );
    }
    Ok((tr, meta, replay))
}

/// Starts a training: the untrained trainer, the random prefill races in the replay buffer, and
/// stage 0 and the first resume checkpoint written.
fn start(
    out: &Path,
    cfg: &DlcConfig,
    ck_dir: &Path,
    device: &burn::tensor::Device,
    envr: &mut dyn RaceEnv,
) -> Result<(Trainer, CheckpointMeta, Replay)> {
    let tr = Trainer::new(cfg.clone(), device.clone());
    let mut replay = Replay::new(cfg.replay_races);
    let mut episodes = vec![];
    let mut env_steps = 0;
    for k in 0..cfg.prefill_races {
        let mut rng = Rng::derived(cfg.seed, Purpose::Prefill, k as u64);
        let (ep, _, n) = run_race(
            cfg,
            envr,
            Driver::Random,
            seeds::trainer(cfg.seed, Purpose::PrefillTrack, k as u64),
            &mut rng,
        )?;
        env_steps += n;
        let name = format!("episodes/prefill-{k:04}.ep");
        checkpoint::save_episode(&out.join(&name), &ep)?;
        replay.add(ep);
        episodes.push(name);
    }
    let meta = CheckpointMeta {
        config: cfg.clone(),
        races_done: 0,
        env_steps,
        train_steps: 0,
        wall_s: 0.0,
        rows: vec![],
        episodes,
        shapes: Default::default(),
        adam_t: [0; 3],
        adam_has: Default::default(),
    };
    // Stage 0: the untrained agent (docs/protocol.md: stages start at 0 races).
    checkpoint::save_stage(ck_dir, &meta, &tr)?;
    checkpoint::save_checkpoint(&ck_dir.join(RESUME), &meta, &tr)?;
    Ok((tr, meta, replay))
}

/// The train steps after race `race` (0-based): batches from the replay buffer, refused once a loss
/// is not finite.
fn train_steps(
    cfg: &DlcConfig,
    tr: &mut Trainer,
    replay: &Replay,
    race: usize,
    ck_dir: &Path,
) -> Result<Vec<StepMetrics>> {
    let mut sample_rng = Rng::derived(cfg.seed, Purpose::Sample, race as u64);
    let mut noise_rng = Rng::derived(cfg.seed, Purpose::Noise, race as u64);
    let mut ms = Vec::with_capacity(cfg.train_steps);
    for _ in 0..cfg.train_steps {
        let batch = replay.sample(cfg.batch, cfg.seq_len, &mut sample_rng);
        let m = tr.train_step(&batch, &mut noise_rng);
        let losses = [
            ("model", m.losses.model_loss),
            ("actor", m.losses.actor_loss),
            ("value", m.losses.value_loss),
        ];
        if let Some((name, v)) = losses.iter().find(|(_, v)| !v.is_finite()) {
            bail!(
                "training diverged: the {name} loss is {v} at train step {} (race {}); the checkpoints in {} are intact, but a rerun is deterministic and diverges again: train with lower learning rates (--set actor_lr=...) or another seed into a new --out",
                tr.steps,
                race + 1,
                ck_dir.display()
            );
        }
        ms.push(m);
    }
    Ok(ms)
}
