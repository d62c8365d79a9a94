//! The tests `docs/dlc.md#what-is-tested` lists, on tiny configs (the whole file runs in well under
//! a minute on 2 cores in release; a few minutes in the test profile).

use burn::module::Module;
use burn::optim::GradientsParams;
use burn::tensor::{Distribution, Tensor};
use dlc::agent::{Policy, Racer, View};
use dlc::bench::synthetic_replay;
use dlc::checkpoint::{self, CheckpointMeta};
use dlc::config::{DlcConfig, Method, conv_geometry};
use dlc::nets::{frozen, read_params, swap_halves, write_params};
use dlc::replay::{Batch, Episode, Replay};
use dlc::rng::Rng;
use dlc::rssm::Rssm;
use dlc::train::{Behaviour, Representation, StepNoise, Trainer};
use dlc::train_loop::{Driver, McrEnv, RaceEnv, TrainOptions, run_race, train};

fn tiny(method: Method) -> DlcConfig {
    let mut c = DlcConfig::smoke(method, 11);
    c.batch = 3;
    c.seq_len = 5;
    c.horizon = 4;
    // The paper's bootstrap from the live value model; the slow copy has its own tests.
    c.value_target_every = 0;
    c
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mcr-dlc-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn layer_shapes_match_the_paper_table() {
    let d = dlc::default_device();
    let c = DlcConfig::paper(Method::Dlc, 0);
    let (enc, dec) = conv_geometry(96).unwrap();
    let world = dlc::model::WorldModel::new(&c, &d);
    let mut x: Tensor<4> = Tensor::zeros([1, 3, 96, 96], &d);
    let want = [[32, 31], [64, 14], [128, 6], [256, 2]];
    for (i, conv) in world.encoder.convs.iter().enumerate() {
        x = conv.forward(x);
        assert_eq!(
            x.dims(),
            [1, want[i][0], want[i][1], want[i][1]],
            "encoder layer {i} (k{} s{})",
            enc[i].kernel,
            enc[i].stride
        );
    }
    assert_eq!(
        world
            .encoder
            .forward(Tensor::zeros([2, 3, 96, 96], &d))
            .dims(),
        [2, 1024]
    );
    assert_eq!(
        world
            .observer
            .as_ref()
            .unwrap()
            .forward(Tensor::zeros([1, 3, 96, 96], &d))
            .dims(),
        [1, 1024]
    );
    let mut y: Tensor<4> = world
        .decoder
        .fc
        .forward(Tensor::<2>::zeros([1, 230], &d))
        .reshape([1, 1024, 1, 1]);
    let want = [[128, 5], [64, 13], [32, 31], [3, 96]];
    for (i, dc) in world.decoder.deconvs.iter().enumerate() {
        y = dc.forward(y);
        assert_eq!(
            y.dims(),
            [1, want[i][0], want[i][1], want[i][1]],
            "decoder layer {i} (k{} s{} op{})",
            dec[i].kernel,
            dec[i].stride,
            dec[i].out_pad
        );
    }
    // Dense layers: [in, out] per Linear (burn's row layout).
    let r = &world.rssm;
    assert_eq!(r.img_in.weight.val().dims(), [60 + 6, 600]);
    assert_eq!(r.gru.input.weight.val().dims(), [600, 3 * 400]);
    assert_eq!(r.gru.hidden.weight.val().dims(), [400, 3 * 400]);
    let dims = |m: &dlc::nets::Mlp| {
        m.layers
            .iter()
            .map(|l| l.weight.val().dims())
            .collect::<Vec<_>>()
    };
    assert_eq!(dims(&r.img_out), vec![[400, 600], [600, 120]]);
    assert_eq!(dims(&r.obs_out), vec![[400 + 2048, 600], [600, 120]]);
    assert_eq!(dims(&world.reward), vec![[230, 400], [400, 400], [400, 1]]);
    let v = dlc::model::ValueModel::new(&c, &d);
    assert_eq!(
        dims(&v.mlp),
        vec![[230, 400], [400, 400], [400, 400], [400, 1]]
    );
    let a = dlc::model::ActorModel::new(&c, &d);
    assert_eq!(
        dims(&a.mlp),
        vec![[230, 400], [400, 400], [400, 400], [400, 400], [400, 6]]
    );
    // individual: per-agent sizes, Dense 300, own embedding only.
    let ci = DlcConfig::paper(Method::Individual, 0);
    let wi = dlc::model::WorldModel::new(&ci, &d);
    assert!(wi.observer.is_none());
    assert_eq!(wi.rssm.img_in.weight.val().dims(), [30 + 3, 300]);
    assert_eq!(wi.rssm.gru.hidden.weight.val().dims(), [200, 600]);
    assert_eq!(dims(&wi.rssm.obs_out), vec![[200 + 1024, 300], [300, 60]]);
    // quick/smoke geometry (32×32)
    let cq = DlcConfig::quick(Method::Joint, 0);
    let wq = dlc::model::WorldModel::new(&cq, &d);
    assert_eq!(
        wq.decoder
            .forward(Tensor::zeros([2, cq.feat_size()], &d))
            .dims(),
        [2, 3, 32, 32]
    );
    assert_eq!(
        wq.encoder.forward(Tensor::zeros([2, 3, 32, 32], &d)).dims(),
        [2, cq.embed_size()]
    );
}

#[test]
fn joint_transition_is_order_independent() {
    let d = dlc::default_device();
    for symmetrize in [true, false] {
        let r = Rssm::new(2, 8, 4, 12, 10, 0.1, symmetrize, false, false, &d);
        let r = r.map(&mut dlc::nets::GlorotInit {
            rng: &mut Rng::new(5),
        });
        let n = 6;
        let s: Tensor<2> = Tensor::random([n, 8], Distribution::Normal(0.0, 1.0), &d);
        let a: Tensor<2> = Tensor::random([n, 6], Distribution::Uniform(-1.0, 1.0), &d);
        let h: Tensor<2> = Tensor::random([n, 16], Distribution::Normal(0.0, 1.0), &d);
        let e: Tensor<2> = Tensor::random([n, 20], Distribution::Normal(0.0, 1.0), &d);
        let (h1, m1, s1) = r.prior_params(s.clone(), a.clone(), h.clone());
        let (h2, m2, s2) = r.prior_params(swap_halves(s), swap_halves(a), swap_halves(h.clone()));
        let (qm1, qs1) = r.post_params(h.clone(), e.clone());
        let (qm2, qs2) = r.post_params(swap_halves(h), swap_halves(e));
        let diff = |x: Tensor<2>, y: Tensor<2>| -> f32 {
            (swap_halves(x) - y).abs().max().into_scalar::<f32>()
        };
        let worst = [
            diff(h1, h2),
            diff(m1, m2),
            diff(s1, s2),
            diff(qm1, qm2),
            diff(qs1, qs2),
        ]
        .into_iter()
        .fold(0.0f32, f32::max);
        if symmetrize {
            assert!(
                worst < 1e-5,
                "swapping the agents' inputs must swap the outputs (max diff {worst})"
            );
        } else {
            assert!(
                worst > 1e-3,
                "without symmetrisation the cell is order dependent (the test is meaningful)"
            );
        }
    }
}

/// Actor loss of `tr` at its current actor parameters, with fixed noise.
fn actor_loss(tr: &Trainer, actor: &dlc::model::ActorModel, batch: &Batch, seed: u64) -> Tensor<1> {
    let noise = StepNoise::draw(&tr.cfg, batch.b, &mut Rng::new(seed));
    let rep = tr.representation(&tr.nets.world, batch, &noise);
    tr.behaviour(&tr.nets.world, &tr.nets.value, actor, rep.starts, &noise)
        .actor_loss
}

#[test]
fn actor_gradient_flows_through_the_dynamics_and_never_reaches_the_model() {
    for method in [Method::Dlc, Method::Individual] {
        let mut c = tiny(method);
        c.action_init_std = 0.5; // away from tanh saturation, so the finite difference is well conditioned
        let d = dlc::default_device();
        let tr = Trainer::new(c.clone(), d.clone());
        let replay = synthetic_replay(&c, &mut Rng::new(1));
        let batch = replay.sample(c.batch, c.seq_len, &mut Rng::new(2));
        let loss = actor_loss(&tr, &tr.nets.actor, &batch, 3);
        let mut grads = loss.backward();
        // No gradient for the world model or the value model from the actor loss: imagination uses frozen
        // copies, starts are detached.
        assert_eq!(
            GradientsParams::from_module(&mut grads, &tr.nets.world).len(),
            0,
            "{method}: actor loss reached the world model"
        );
        assert_eq!(
            GradientsParams::from_module(&mut grads, &tr.nets.value).len(),
            0,
            "{method}: actor loss reached the value model"
        );
        let ga = GradientsParams::from_module(&mut grads, &tr.nets.actor);
        assert!(!ga.is_empty());
        // The actor loss depends on the actor only through the actions fed to the transition (rewards and
        // values read states), so a non-zero actor gradient *is* a gradient through the dynamics. Check
        // it against a central finite difference on the first-layer weight with the largest gradient.
        let w0 = tr.nets.actor.mlp.layers[0].weight.clone();
        let g: Vec<f32> = dlc::nets::to_vec(ga.get::<2>(w0.id).expect("first-layer gradient"));
        let (imax, gmax) =
            g.iter().enumerate().fold(
                (0, 0.0f32),
                |b, (i, &v)| if v.abs() > b.1.abs() { (i, v) } else { b },
            );
        assert!(gmax.abs() > 1e-6, "{method}: actor gradient is zero");
        let params = read_params(&tr.nets.actor);
        let eps = 1e-2f32;
        let eval = |delta: f32| -> f64 {
            let mut p = params.clone();
            p[0].1[imax] += delta;
            let a = write_params(tr.nets.actor.clone(), p).unwrap();
            actor_loss(&tr, &a, &batch, 3).into_scalar::<f32>() as f64
        };
        let fd = (eval(eps) - eval(-eps)) / (2.0 * eps as f64);
        let rel = (fd - gmax as f64).abs() / (gmax.abs() as f64).max(1e-8);
        assert!(
            rel < 0.05,
            "{method}: finite difference {fd} vs autodiff {gmax} (rel {rel})"
        );
    }
}

/// A train step's forward pass on the live parameters: representation, then imagined self-play from
/// its posterior states (what `Trainer::gradients` runs per shard).
fn forward(tr: &Trainer, batch: &Batch, rng: &mut Rng) -> (Representation, Behaviour) {
    let noise = StepNoise::draw(&tr.cfg, batch.b, rng);
    let rep = tr.representation(&tr.nets.world, batch, &noise);
    let beh = tr.behaviour(
        &tr.nets.world,
        &tr.nets.value,
        &tr.nets.actor,
        rep.starts.clone(),
        &noise,
    );
    (rep, beh)
}

#[test]
fn train_step_updates_groups_with_their_own_losses_only() {
    let c = tiny(Method::Joint);
    let d = dlc::default_device();
    let tr = Trainer::new(c.clone(), d);
    let batch = synthetic_replay(&c, &mut Rng::new(1)).sample(c.batch, c.seq_len, &mut Rng::new(2));
    // Gradient of the world model from the full train-step objective equals that of the model loss.
    let (rep, beh) = forward(&tr, &batch, &mut Rng::new(4));
    let mut g_all = (rep.model_loss.clone() + beh.actor_loss + beh.value_loss).backward();
    let noise = StepNoise::draw(&tr.cfg, batch.b, &mut Rng::new(4));
    let rep2 = tr.representation(&tr.nets.world, &batch, &noise);
    let mut g_model = rep2.model_loss.backward();
    let a = GradientsParams::from_module(&mut g_all, &tr.nets.world);
    let b = GradientsParams::from_module(&mut g_model, &tr.nets.world);
    let p = tr.nets.world.rssm.gru.hidden.weight.id;
    let (ga, gb) = (
        dlc::nets::to_vec(a.get::<2>(p).unwrap()),
        dlc::nets::to_vec(b.get::<2>(p).unwrap()),
    );
    let worst = ga
        .iter()
        .zip(&gb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst < 1e-5,
        "world-model gradient changed by the behaviour losses ({worst})"
    );
}

#[test]
fn actor_warmup_freezes_only_the_actor_and_only_for_its_steps() {
    let mut c = tiny(Method::Individual);
    c.actor_warmup = 2;
    let d = dlc::default_device();
    let mut tr = Trainer::new(c.clone(), d);
    let replay = synthetic_replay(&c, &mut Rng::new(1));
    let (mut rs, mut rn) = (Rng::new(2), Rng::new(3));
    let actor0 = read_params(&tr.nets.actor);
    let (world0, value0) = (read_params(&tr.nets.world), read_params(&tr.nets.value));
    for step in 0..2 {
        let m = tr.train_step(&replay.sample(c.batch, c.seq_len, &mut rs), &mut rn);
        assert!(
            m.actor_grad_norm > 0.0,
            "step {step}: the actor's gradient is still reported"
        );
        assert_eq!(
            read_params(&tr.nets.actor),
            actor0,
            "actor moved in warm-up step {step}"
        );
    }
    assert_ne!(
        read_params(&tr.nets.world),
        world0,
        "the world model trains in warm-up"
    );
    assert_ne!(
        read_params(&tr.nets.value),
        value0,
        "the value model trains in warm-up"
    );
    tr.train_step(&replay.sample(c.batch, c.seq_len, &mut rs), &mut rn);
    assert_ne!(
        read_params(&tr.nets.actor),
        actor0,
        "the actor trains after its warm-up"
    );
}

/// Config `value_target_every`: the λ-returns bootstrap from the value model as it was at the last
/// multiple of the period, and that copy is what the actor's loss sees.
#[test]
fn value_target_holds_the_value_model_of_the_last_refresh() {
    let mut c = tiny(Method::Individual);
    c.train_steps = 4;
    c.value_target_every = 2;
    let d = dlc::default_device();
    let mut tr = Trainer::new(c.clone(), d.clone());
    let target = |tr: &Trainer| read_params(tr.value_target.as_ref().expect("target on"));
    let replay = synthetic_replay(&c, &mut Rng::new(1));
    let (mut rs, mut rn) = (Rng::new(2), Rng::new(3));
    let v0 = read_params(&tr.nets.value);
    assert_eq!(target(&tr), v0, "a new trainer's copy is its value model");
    for step in 0..2 {
        tr.train_step(&replay.sample(c.batch, c.seq_len, &mut rs), &mut rn);
        assert_eq!(
            target(&tr),
            v0,
            "step {step}: refreshed only at multiples of 2"
        );
    }
    let v2 = read_params(&tr.nets.value);
    assert_ne!(v2, v0, "the value model trains");
    tr.train_step(&replay.sample(c.batch, c.seq_len, &mut rs), &mut rn);
    assert_eq!(target(&tr), v2, "step 2 refreshes the copy");
    assert_ne!(read_params(&tr.nets.value), v2);
    // The actor's objective uses the copy: the same trainer without it gives another loss.
    let batch = replay.sample(c.batch, c.seq_len, &mut rs);
    let with = dlc::nets::scalar(actor_loss(&tr, &tr.nets.actor, &batch, 5));
    let mut live = tr.clone();
    live.value_target = None;
    let without = dlc::nets::scalar(actor_loss(&live, &live.nets.actor, &batch, 5));
    assert!(with.is_finite() && without.is_finite());
    assert_ne!(with, without, "the bootstrap comes from the copy");
    // ... and from exactly the copy: a trainer whose live value model has the copy's weights, and no
    // copy, gives the same actor loss to the last bit (the actor's objective sees no other value).
    let mut same = live.clone();
    same.nets.value = write_params(same.nets.value, target(&tr)).unwrap();
    let via_live = dlc::nets::scalar(actor_loss(&same, &same.nets.actor, &batch, 5));
    assert_eq!(with, via_live, "the copy's weights are the bootstrap's");
    // Off (0): no copy, the live value model bootstraps.
    c.value_target_every = 0;
    assert!(Trainer::new(c.clone(), d).value_target.is_none());
    // A period that does not divide the train steps per race is refused up front.
    c.value_target_every = 3;
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("value_target_every") && e.contains("train_steps"),
        "{e}"
    );
}

/// Structured frames (a moving bright square on a flat background) that a model can learn.
fn square_replay(c: &DlcConfig) -> Replay {
    let s = c.image_size;
    let frame = |t: usize, car: usize| -> Vec<u8> {
        let mut f = vec![60u8; s * s * 3];
        let (x0, y0) = ((t * 2 + car * 7) % (s - 6), (t + car * 11) % (s - 6));
        for y in y0..y0 + 6 {
            for x in x0..x0 + 6 {
                f[(y * s + x) * 3] = 230;
                f[(y * s + x) * 3 + 1] = 200 - car as u8 * 100;
            }
        }
        f
    };
    let mut r = Replay::new(4);
    let mut e = Episode::new(s, [frame(0, 0), frame(0, 1)]);
    for t in 1..c.seq_len + 3 {
        e.push(
            [frame(t, 0), frame(t, 1)],
            [[0.5, 0.2, -0.3], [-0.5, 0.1, 0.3]],
            [0.1 * t as f32, -0.1],
        );
    }
    r.add(e);
    r
}

#[test]
fn tiny_model_overfits_a_fixed_batch() {
    let mut c = tiny(Method::Dlc);
    c.cnn_depth = 8;
    c.deter = 32;
    c.stoch = 8;
    c.model_lr = 3e-3;
    let d = dlc::default_device();
    let mut tr = Trainer::new(c.clone(), d);
    let batch = square_replay(&c).sample(c.batch, c.seq_len, &mut Rng::new(2));
    let mut rng = Rng::new(3);
    let first = tr.train_step(&batch, &mut rng);
    let mut last = first.clone();
    for _ in 0..150 {
        last = tr.train_step(&batch, &mut rng);
    }
    assert!(
        last.losses.image_loss < first.losses.image_loss / 5.0,
        "image loss {} → {}",
        first.losses.image_loss,
        last.losses.image_loss
    );
    assert!(
        last.losses.model_loss < first.losses.model_loss / 4.0,
        "model loss {} → {}",
        first.losses.model_loss,
        last.losses.model_loss
    );
}

#[test]
fn same_seed_gives_the_same_first_20_losses() {
    let c = tiny(Method::Dlc);
    let run = || {
        let d = dlc::default_device();
        let mut tr = Trainer::new(c.clone(), d);
        let replay = synthetic_replay(&c, &mut Rng::new(1));
        let mut rs = Rng::new(2);
        let mut rn = Rng::new(3);
        (0..20)
            .map(|_| tr.train_step(&replay.sample(c.batch, c.seq_len, &mut rs), &mut rn))
            .collect::<Vec<_>>()
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
}

fn frames(k: u8) -> [Vec<u8>; 2] {
    [
        (0..96 * 96 * 3)
            .map(|i| ((i * 7 + k as usize * 13) % 256) as u8)
            .collect(),
        (0..96 * 96 * 3)
            .map(|i| ((i * 3 + k as usize) % 256) as u8)
            .collect(),
    ]
}

/// Five evaluation steps of two cars (mode actions) on fixed frames, as bit patterns.
fn racer_actions(policy: Policy) -> Vec<Vec<u32>> {
    let mut r = Racer::new(policy, 2, false);
    let mut out = vec![];
    for k in 0..5 {
        let f = frames(k);
        let views = [
            View {
                own: &f[0],
                opponent: Some((&f[1], [0.1, 0.2, 0.3])),
            },
            View {
                own: &f[1],
                opponent: Some((&f[0], [0.0; 3])),
            },
        ];
        out.push(
            r.act(&views, &mut Rng::new(0))
                .iter()
                .flatten()
                .map(|x| x.to_bits())
                .collect::<Vec<u32>>(),
        );
    }
    out
}

/// Acting runs off the autodiff backend (a process that only races never runs a backward pass, so
/// autodiff records of its ops would never be freed), with the same actions as frozen autodiff
/// copies.
#[test]
fn acting_runs_without_autodiff_and_acts_as_the_autodiff_copies() {
    for method in Method::ALL {
        let c = tiny(method);
        let d = dlc::default_device();
        let tr = Trainer::new(c.clone(), d.clone());
        let p = Policy::new(&c, &d, &tr.nets.world, &tr.nets.actor);
        assert!(d.is_autodiff() && !p.device.is_autodiff());
        assert!(!p.actor.mlp.layers[0].weight.val().is_autodiff());
        assert!(!p.world.encoder.convs[0].weight.val().is_autodiff());
        let on_autodiff = Policy {
            cfg: c.clone(),
            device: d.clone(),
            world: frozen(&tr.nets.world),
            actor: frozen(&tr.nets.actor),
        };
        assert_eq!(racer_actions(p), racer_actions(on_autodiff), "{method}");
    }
}

#[test]
fn save_load_gives_bit_identical_actions_and_continuation() {
    for method in Method::ALL {
        let c = tiny(method);
        let d = dlc::default_device();
        let mut tr = Trainer::new(c.clone(), d.clone());
        let replay = synthetic_replay(&c, &mut Rng::new(1));
        let mut rs = Rng::new(2);
        let mut rn = Rng::new(3);
        for _ in 0..2 {
            tr.train_step(&replay.sample(c.batch, c.seq_len, &mut rs), &mut rn);
        }
        let dir = tmpdir(&format!("saveload-{method}"));
        let path = dir.join("x.ckpt");
        let meta = CheckpointMeta {
            config: c.clone(),
            races_done: 0,
            env_steps: 0,
            train_steps: tr.steps,
            wall_s: 0.0,
            rows: vec![],
            episodes: vec![],
            shapes: Default::default(),
            adam_t: [0; 3],
            adam_has: Default::default(),
        };
        checkpoint::save_checkpoint(&path, &meta, &tr).unwrap();
        let (mut tr2, _) = checkpoint::load_trainer(&path, Some(&c), &d).unwrap();
        let act = |t: &Trainer| racer_actions(Policy::new(&c, &d, &t.nets.world, &t.nets.actor));
        assert_eq!(
            act(&tr),
            act(&tr2),
            "{method}: actions differ after save → load"
        );
        // The optimizer state came along too: the next train step is identical.
        let b = replay.sample(c.batch, c.seq_len, &mut rs);
        let mut rn2 = rn.clone();
        assert_eq!(
            tr.train_step(&b, &mut rn),
            tr2.train_step(&b, &mut rn2),
            "{method}: train step differs after reload"
        );
        assert_eq!(read_params(&tr.nets.world), read_params(&tr2.nets.world));
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// A cheap deterministic stand-in for the env: each car moves along a line with its gas minus brake;
/// the reward is its progress; frames paint the position.
struct LineEnv {
    x: [f64; 2],
    t: u32,
    len: u32,
}

impl LineEnv {
    fn frames(&self) -> [Vec<u8>; 2] {
        std::array::from_fn(|i| {
            let mut f = vec![20u8; 96 * 96 * 3];
            let col = ((self.x[i] * 4.0).rem_euclid(90.0)) as usize;
            for y in 0..96 {
                for x in col..col + 6 {
                    f[(y * 96 + x) * 3 + i] = 220;
                }
            }
            f
        })
    }
}

impl RaceEnv for LineEnv {
    fn reset(&mut self, seed: u64) -> anyhow::Result<[Vec<u8>; 2]> {
        self.x = [(seed % 7) as f64, (seed % 5) as f64];
        self.t = 0;
        Ok(self.frames())
    }
    fn step(&mut self, a: [[f32; 3]; 2]) -> anyhow::Result<([Vec<u8>; 2], [f64; 2], bool)> {
        let mut r = [0.0; 2];
        for i in 0..2 {
            let v = a[i][1] as f64 - a[i][2] as f64;
            self.x[i] += v;
            r[i] = v - 0.1;
        }
        self.t += 1;
        Ok((self.frames(), r, self.t >= self.len))
    }
}

/// Loads the resume checkpoints of run directories `a` and `b` as config `c` and asserts equal
/// world-model and actor weights; returns both metas.
fn assert_same_resume_weights(
    a: &std::path::Path,
    b: &std::path::Path,
    c: &DlcConfig,
) -> (CheckpointMeta, CheckpointMeta) {
    let d = dlc::default_device();
    let load = |dir: &std::path::Path| {
        checkpoint::load_trainer(&dir.join("checkpoints/resume.ckpt"), Some(c), &d).unwrap()
    };
    let ((ta, ma), (tb, mb)) = (load(a), load(b));
    assert_eq!(read_params(&ta.nets.world), read_params(&tb.nets.world));
    assert_eq!(read_params(&ta.nets.actor), read_params(&tb.nets.actor));
    (ma, mb)
}

fn csv_without_wall(p: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect()
}

#[test]
fn interrupted_training_resumes_to_the_same_result() {
    let mut c = tiny(Method::Dlc);
    c.races = 3;
    c.race_steps = 16;
    c.checkpoint_every = 2;
    let mk = |len| {
        move || -> anyhow::Result<Box<dyn RaceEnv>> {
            Ok(Box::new(LineEnv {
                x: [0.0; 2],
                t: 0,
                len,
            }))
        }
    };
    let a = tmpdir("resume-a");
    let b = tmpdir("resume-b");
    let full = train(&c, &mut TrainOptions::new(a.clone()), &mut mk(c.race_steps)).unwrap();
    assert_eq!(full.races_done, 3);
    // "kill" after one race, then after one more, then finish.
    for stop in [Some(1), Some(1), None] {
        train(
            &c,
            &mut TrainOptions {
                stop_after: stop,
                ..TrainOptions::new(b.clone())
            },
            &mut mk(c.race_steps),
        )
        .unwrap();
    }
    assert_eq!(
        csv_without_wall(&a.join("train.csv")),
        csv_without_wall(&b.join("train.csv"))
    );
    assert_eq!(csv_without_wall(&a.join("train.csv")).len(), 4);
    let d = dlc::default_device();
    assert_same_resume_weights(&a, &b, &c);
    for n in [0, 2, 3] {
        assert!(
            a.join("checkpoints")
                .join(checkpoint::stage_name(n))
                .is_file(),
            "stage {n}"
        );
    }
    assert_eq!(
        checkpoint::resolve(a.to_str().unwrap()).unwrap(),
        a.join("checkpoints").join(checkpoint::stage_name(3))
    );
    assert_eq!(
        checkpoint::resolve(&format!("{}@2", a.display())).unwrap(),
        a.join("checkpoints").join(checkpoint::stage_name(2))
    );
    assert!(checkpoint::resolve(&format!("{}@1", a.display())).is_err());

    // A corrupted checkpoint is an error that names the file.
    let p = b.join("checkpoints/resume.ckpt");
    let mut bytes = std::fs::read(&p).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&p, &bytes).unwrap();
    let e = train(&c, &mut TrainOptions::new(b.clone()), &mut mk(c.race_steps)).unwrap_err();
    assert!(
        format!("{e:#}").contains("resume.ckpt")
            && format!("{e:#}").contains(&format!("delete {} and rerun", b.display())),
        "{e:#}"
    );
    let e = checkpoint::load_trainer(&p, None, &d).err().unwrap();
    assert!(
        format!("{e:#}").contains("resume.ckpt") && format!("{e:#}").contains("checksum"),
        "{e:#}"
    );
    // A checkpoint of another config is an error that names the file.
    let mut other = c.clone();
    other.seed += 1;
    let e = checkpoint::load_trainer(&a.join("checkpoints/resume.ckpt"), Some(&other), &d)
        .err()
        .unwrap();
    assert!(format!("{e:#}").contains("resume.ckpt"), "{e:#}");
    // ... and so is resuming into a directory of another config.
    let e = train(
        &other,
        &mut TrainOptions::new(a.clone()),
        &mut mk(c.race_steps),
    )
    .unwrap_err();
    assert!(format!("{e:#}").contains("config.json"), "{e:#}");
    let _ = std::fs::remove_dir_all(a);
    let _ = std::fs::remove_dir_all(b);
}

#[test]
fn a_pruned_training_keeps_its_rows_and_stage_weights_and_reads_as_done() {
    let mut c = tiny(Method::Individual);
    c.races = 2;
    c.race_steps = 16;
    c.checkpoint_every = 1;
    let mut mk = || -> anyhow::Result<Box<dyn RaceEnv>> {
        Ok(Box::new(LineEnv {
            x: [0.0; 2],
            t: 0,
            len: 16,
        }))
    };
    let a = tmpdir("prune");
    // An unfinished training is refused.
    train(
        &c,
        &mut TrainOptions {
            stop_after: Some(1),
            ..TrainOptions::new(a.clone())
        },
        &mut mk,
    )
    .unwrap();
    let e = dlc::train_loop::prune(&a, &c).unwrap_err();
    assert!(format!("{e:#}").contains("1 of 2 races"), "{e:#}");
    let full = train(&c, &mut TrainOptions::new(a.clone()), &mut mk).unwrap();
    let rows = csv_without_wall(&a.join("train.csv"));
    let ck = a.join("checkpoints");
    let stage2 = std::fs::read(ck.join(checkpoint::stage_weights_name(2))).unwrap();
    dlc::train_loop::prune(&a, &c).unwrap();
    let mut left: Vec<String> = std::fs::read_dir(&ck)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(
        left,
        (0..=2)
            .map(checkpoint::stage_weights_name)
            .collect::<Vec<_>>()
    );
    assert!(!a.join("episodes").exists());
    // A rerun is done, touches nothing, and recreates no replay folder.
    let again = train(&c, &mut TrainOptions::new(a.clone()), &mut mk).unwrap();
    assert_eq!(again.races_run, 0);
    assert_eq!(
        (again.races_done, again.env_steps, again.train_steps),
        (full.races_done, full.env_steps, full.train_steps)
    );
    assert_eq!(csv_without_wall(&a.join("train.csv")), rows);
    assert_eq!(
        std::fs::read(ck.join(checkpoint::stage_weights_name(2))).unwrap(),
        stage2
    );
    assert!(!a.join("episodes").exists());
    // Stages resolve to their weights files, and a second prune is a no-op.
    assert_eq!(
        checkpoint::resolve(a.to_str().unwrap()).unwrap(),
        ck.join(checkpoint::stage_weights_name(2))
    );
    assert_eq!(
        checkpoint::resolve(&format!("{}@1", a.display())).unwrap(),
        ck.join(checkpoint::stage_weights_name(1))
    );
    dlc::train_loop::prune(&a, &c).unwrap();
    // A deleted stage is an error that says how to recover, in the training and the evaluation.
    let w1 = ck.join(checkpoint::stage_weights_name(1));
    let saved = std::fs::read(&w1).unwrap();
    std::fs::remove_file(&w1).unwrap();
    let e = train(&c, &mut TrainOptions::new(a.clone()), &mut mk).unwrap_err();
    assert!(
        format!("{e:#}").contains("ckpt-00001.safetensors are missing")
            && format!("{e:#}").contains("delete"),
        "{e:#}"
    );
    let e = checkpoint::resolve(&format!("{}@1", a.display())).unwrap_err();
    assert!(format!("{e:#}").contains("rerun the training"), "{e:#}");
    // A corrupted (here truncated) stage says the same where the evaluation loads it.
    std::fs::write(&w1, &saved[..saved.len() / 2]).unwrap();
    let e = dlc::checkpoint_agent::load_policy(w1.to_str().unwrap()).unwrap_err();
    assert!(
        format!("{e:#}").contains("ckpt-00001.safetensors")
            && format!("{e:#}").contains(&format!("delete {} and rerun", a.display())),
        "{e:#}"
    );
    std::fs::write(&w1, saved).unwrap();
    // Training it longer is an error that says why.
    let longer = DlcConfig {
        races: 3,
        ..c.clone()
    };
    let e = train(&longer, &mut TrainOptions::new(a.clone()), &mut mk).unwrap_err();
    assert!(format!("{e:#}").contains("was pruned"), "{e:#}");
    assert_eq!(csv_without_wall(&a.join("train.csv")), rows);
    let _ = std::fs::remove_dir_all(a);
}

#[test]
fn drop_start_credit_removes_the_spawn_tiles_from_the_first_learned_reward_only() {
    let mut c = tiny(Method::Individual);
    c.race_steps = 8;
    let race = |drop: bool| {
        let cfg = DlcConfig {
            drop_start_credit: drop,
            ..c.clone()
        };
        let mut e = McrEnv::training(cfg.race_steps).unwrap();
        let (ep, scores, _) = run_race(&cfg, &mut e, Driver::Random, 3, &mut Rng::new(5)).unwrap();
        e.reset(3).unwrap();
        (ep.rewards, scores, e.start_credit())
    };
    let (kept, s_kept, credit) = race(false);
    let (dropped, s_dropped, _) = race(true);
    assert!(credit.iter().all(|&x| x > 1.0), "spawn credit {credit:?}");
    assert_eq!(s_kept, s_dropped, "race scores keep the credit");
    for car in 0..2 {
        let d = kept[1][car] - dropped[1][car];
        assert!(
            (d as f64 - credit[car]).abs() < 1e-4,
            "car {car}: {d} vs {credit:?}"
        );
        for t in 2..kept.len() {
            assert_eq!(kept[t][car], dropped[t][car], "step {t}");
        }
    }
}

#[test]
fn a_finished_run_trains_longer_to_the_result_of_a_longer_run() {
    let mut c = tiny(Method::Joint);
    c.race_steps = 16;
    c.checkpoint_every = 2;
    let mut mk = || -> anyhow::Result<Box<dyn RaceEnv>> {
        Ok(Box::new(LineEnv {
            x: [0.0; 2],
            t: 0,
            len: 16,
        }))
    };
    let long = DlcConfig {
        races: 3,
        ..c.clone()
    };
    let short = DlcConfig {
        races: 2,
        ..c.clone()
    };
    let a = tmpdir("longer-a");
    let b = tmpdir("longer-b");
    train(&long, &mut TrainOptions::new(a.clone()), &mut mk).unwrap();
    train(&short, &mut TrainOptions::new(b.clone()), &mut mk).unwrap();
    let done = train(&long, &mut TrainOptions::new(b.clone()), &mut mk).unwrap();
    assert_eq!(done.races_done, 3);
    assert_eq!(
        csv_without_wall(&a.join("train.csv")),
        csv_without_wall(&b.join("train.csv"))
    );
    let recorded: DlcConfig =
        serde_json::from_slice(&std::fs::read(b.join("config.json")).unwrap()).unwrap();
    assert_eq!(recorded, long, "config.json records the new race count");
    let (ma, mb) = assert_same_resume_weights(&a, &b, &long);
    assert_eq!((ma.config, mb.config), (long.clone(), long.clone()));
    // Fewer races than were trained, or any other field changed, is still an error.
    let e = train(&short, &mut TrainOptions::new(a.clone()), &mut mk).unwrap_err();
    assert!(format!("{e:#}").contains("only upwards"), "{e:#}");
    let other = DlcConfig {
        actor_lr: 1e-3,
        ..long.clone()
    };
    let e = train(&other, &mut TrainOptions::new(a.clone()), &mut mk).unwrap_err();
    assert!(
        format!("{e:#}").contains("actor_lr: ") && format!("{e:#}").contains("→ 0.001"),
        "the error names the changed field: {e:#}"
    );
    let _ = std::fs::remove_dir_all(a);
    let _ = std::fs::remove_dir_all(b);
}

/// Compares two gradient sets parameter by parameter: the largest difference relative to the largest
/// reference gradient of that parameter.
struct CompareGrads<'a> {
    got: &'a GradientsParams,
    want: &'a GradientsParams,
    worst: f32,
    compared: usize,
}

impl burn::module::ModuleVisitor for CompareGrads<'_> {
    fn visit_float<const D: usize>(&mut self, p: &burn::module::Param<Tensor<D>>) {
        match (self.got.get::<D>(p.id), self.want.get::<D>(p.id)) {
            (Some(g), Some(w)) => {
                let d = rel_diff(&dlc::nets::to_vec(g), &dlc::nets::to_vec(w));
                self.worst = self.worst.max(d);
                self.compared += 1;
            }
            (None, None) => {}
            (g, w) => panic!(
                "parameter {:?}: a gradient on one side only (got {}, want {})",
                p.id,
                g.is_some(),
                w.is_some()
            ),
        }
    }
}

/// The largest difference of `got` from `want`, relative to the largest magnitude in `want`.
fn rel_diff(got: &[f32], want: &[f32]) -> f32 {
    let scale = want.iter().fold(1e-12f32, |m, x| m.max(x.abs()));
    let diff = got
        .iter()
        .zip(want)
        .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
    diff / scale
}

fn worst_grad_diff<M: Module>(
    m: &M,
    got: &GradientsParams,
    want: &GradientsParams,
) -> (f32, usize) {
    let mut v = CompareGrads {
        got,
        want,
        worst: 0.0,
        compared: 0,
    };
    m.visit(&mut v);
    (v.worst, v.compared)
}

#[test]
fn one_shard_is_the_plain_step_objective() {
    for method in [Method::Individual, Method::Dlc] {
        let mut c = tiny(method);
        c.grad_shards = 1;
        let tr = Trainer::new(c.clone(), dlc::default_device());
        let batch =
            synthetic_replay(&c, &mut Rng::new(1)).sample(c.batch, c.seq_len, &mut Rng::new(2));
        let mut rng = Rng::new(4);
        let got = tr.gradients(&batch, &mut rng);
        let after = rng.next_u64();
        let mut rng = Rng::new(4);
        let (rep, beh) = forward(&tr, &batch, &mut rng);
        assert_eq!(
            after,
            rng.next_u64(),
            "{method:?}: one shard draws what the plain step draws"
        );
        let mut g = (rep.model_loss + beh.actor_loss + beh.value_loss).backward();
        for (name, (worst, n)) in [
            (
                "world",
                worst_grad_diff(
                    &tr.nets.world,
                    &got.world,
                    &GradientsParams::from_module(&mut g, &tr.nets.world),
                ),
            ),
            (
                "value",
                worst_grad_diff(
                    &tr.nets.value,
                    &got.value,
                    &GradientsParams::from_module(&mut g, &tr.nets.value),
                ),
            ),
            (
                "actor",
                worst_grad_diff(
                    &tr.nets.actor,
                    &got.actor,
                    &GradientsParams::from_module(&mut g, &tr.nets.actor),
                ),
            ),
        ] {
            assert!(n > 0, "{method:?} {name}: no gradient compared");
            assert_eq!(
                worst, 0.0,
                "{method:?} {name}: one shard differs from the plain step"
            );
        }
    }
}

#[test]
fn sharded_gradients_equal_one_backward_of_the_weighted_shard_losses() {
    for method in [Method::Individual, Method::Joint, Method::Dlc] {
        let mut c = tiny(method);
        c.batch = 5;
        c.grad_shards = 2;
        let tr = Trainer::new(c.clone(), dlc::default_device());
        let batch =
            synthetic_replay(&c, &mut Rng::new(1)).sample(c.batch, c.seq_len, &mut Rng::new(2));
        let got = tr.gradients(&batch, &mut Rng::new(4));
        // The reference: every shard on the live parameters, with the noise streams the step gives
        // its shards, the free-nats mask from the whole batch's KL, one graph and one backward pass.
        let mut r = Rng::new(4);
        let shards = batch.shards(2);
        assert_eq!(shards.iter().map(|s| s.b).collect::<Vec<_>>(), [3, 2]);
        let passes: Vec<_> = shards
            .iter()
            .map(|s| {
                let (rep, beh) = forward(&tr, s, &mut Rng::new(r.next_u64()));
                (s.b as f64 / batch.b as f64, rep, beh)
            })
            .collect();
        let mut kl = vec![];
        for (frac, rep, _) in &passes {
            let v = dlc::nets::to_vec(rep.kl_groups.clone());
            kl.resize(v.len(), 0.0);
            for (a, x) in kl.iter_mut().zip(v) {
                *a += frac * x as f64;
            }
        }
        let active: Vec<bool> = kl.iter().map(|&v| v > c.free_nats).collect();
        let total = passes
            .iter()
            .map(|(frac, rep, beh)| {
                (tr.masked_model_loss(rep, &active)
                    + beh.actor_loss.clone()
                    + beh.value_loss.clone())
                .mul_scalar(*frac)
            })
            .reduce(|a, b| a + b)
            .unwrap();
        let mut g = total.backward();
        let want_world = GradientsParams::from_module(&mut g, &tr.nets.world);
        let want_value = GradientsParams::from_module(&mut g, &tr.nets.value);
        let want_actor = GradientsParams::from_module(&mut g, &tr.nets.actor);
        for (name, (worst, n)) in [
            (
                "world",
                worst_grad_diff(&tr.nets.world, &got.world, &want_world),
            ),
            (
                "value",
                worst_grad_diff(&tr.nets.value, &got.value, &want_value),
            ),
            (
                "actor",
                worst_grad_diff(&tr.nets.actor, &got.actor, &want_actor),
            ),
        ] {
            assert!(n > 0, "{method:?} {name}: no gradient compared");
            assert!(
                worst < 1e-4,
                "{method:?} {name}: sharded gradient off by {worst} of its scale"
            );
        }
    }
}

/// The fused GRU gates (config `fused_gru`) change no value or gradient of the op (`fused.rs` tests);
/// in a whole model only the order of some gradient sums changes, so the step's gradients agree to
/// float rounding.
#[test]
fn a_fused_gru_model_has_the_composed_models_gradients() {
    same_gradients_with("fused_gru", |c, on| c.fused_gru = on);
}

/// The GEMM conv kernel gradients (config `gemm_convs`) are burn's sums in another order
/// (`conv_gemm.rs` tests); through a whole model the step's gradients agree to float rounding.
#[test]
fn a_gemm_convs_model_has_burns_convs_gradients() {
    same_gradients_with("gemm_convs", |c, on| c.gemm_convs = on);
}

/// A train step's gradients with a computation field `set` on against off, to 1e-5 of scale.
fn same_gradients_with(field: &str, set: fn(&mut DlcConfig, bool)) {
    for method in [Method::Individual, Method::Dlc] {
        let mut c = tiny(method);
        set(&mut c, false);
        let off = Trainer::new(c.clone(), dlc::default_device());
        set(&mut c, true);
        let on = Trainer::new(c.clone(), dlc::default_device());
        assert_eq!(
            read_params(&on.nets.world),
            read_params(&off.nets.world),
            "{method:?}: the flag changes no initial weight"
        );
        let batch =
            synthetic_replay(&c, &mut Rng::new(1)).sample(c.batch, c.seq_len, &mut Rng::new(2));
        let got = on.gradients(&batch, &mut Rng::new(4));
        let want = off.gradients(&batch, &mut Rng::new(4));
        // The two models' parameters have their own ids: compare them in module order.
        for (name, g, w) in [
            (
                "world",
                grads_in_order(&on.nets.world, &got.world),
                grads_in_order(&off.nets.world, &want.world),
            ),
            (
                "value",
                grads_in_order(&on.nets.value, &got.value),
                grads_in_order(&off.nets.value, &want.value),
            ),
            (
                "actor",
                grads_in_order(&on.nets.actor, &got.actor),
                grads_in_order(&off.nets.actor, &want.actor),
            ),
        ] {
            assert_eq!(g.len(), w.len());
            let mut compared = 0;
            for (i, (a, b)) in g.iter().zip(&w).enumerate() {
                match (a, b) {
                    (Some(a), Some(b)) => {
                        let d = rel_diff(a, b);
                        assert!(
                            d < 1e-5,
                            "{method:?} {name} parameter {i}: {field} gradient off by {d} of its scale"
                        );
                        compared += 1;
                    }
                    (None, None) => {}
                    _ => panic!("{method:?} {name} parameter {i}: a gradient on one side only"),
                }
            }
            assert!(compared > 0, "{method:?} {name}: no gradient compared");
        }
    }
}

/// A module's gradients in parameter order (`None` where a parameter has none).
fn grads_in_order<M: Module>(m: &M, g: &GradientsParams) -> Vec<Option<Vec<f32>>> {
    struct Collect<'a>(&'a GradientsParams, Vec<Option<Vec<f32>>>);
    impl burn::module::ModuleVisitor for Collect<'_> {
        fn visit_float<const D: usize>(&mut self, p: &burn::module::Param<Tensor<D>>) {
            self.1.push(self.0.get::<D>(p.id).map(dlc::nets::to_vec));
        }
    }
    let mut c = Collect(g, vec![]);
    m.visit(&mut c);
    c.1
}

#[test]
fn a_sharded_step_gives_the_same_result_on_one_and_two_threads() {
    for (fused_gru, gemm_convs) in [(false, false), (true, false), (false, true), (true, true)] {
        a_sharded_step_is_thread_independent(fused_gru, gemm_convs);
    }
}

fn a_sharded_step_is_thread_independent(fused_gru: bool, gemm_convs: bool) {
    let mut c = tiny(Method::Dlc);
    c.grad_shards = 2;
    c.fused_gru = fused_gru;
    c.gemm_convs = gemm_convs;
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut tr = Trainer::new(c.clone(), dlc::default_device());
                let replay = synthetic_replay(&c, &mut Rng::new(1));
                let (mut rs, mut rn) = (Rng::new(2), Rng::new(3));
                let m: Vec<_> = (0..3)
                    .map(|_| tr.train_step(&replay.sample(c.batch, c.seq_len, &mut rs), &mut rn))
                    .collect();
                (m, read_params(&tr.nets.world), read_params(&tr.nets.actor))
            })
    };
    assert_eq!(
        run(1),
        run(2),
        "fused_gru {fused_gru}, gemm_convs {gemm_convs}"
    );
}
