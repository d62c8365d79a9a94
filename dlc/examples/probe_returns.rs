//! What the learned model believes: `cargo run --release -p mcr-dlc --example probe_returns -- DIR[@N]`.
//! From real posterior states of replayed races, imagine H steps with *constant* actions and print the
//! mean predicted reward per step and the λ-free return Σγ^k r_k + γ^H v_H, next to the same for the
//! actor's own samples. A sanity probe of the world model (does it think driving pays?), not a test.
use dlc::rng::Rng;
use dlc::rssm::ACT;
use std::path::Path;

fn main() -> anyhow::Result<()> {
    dlc::alloc::keep_freed_memory();
    let spec = std::env::args().nth(1).expect("DIR[@N]");
    let path = dlc::checkpoint::resolve(&spec)?;
    let device = dlc::default_device();
    let (tr, meta) = dlc::checkpoint::load_trainer(&path, None, &device)?;
    let dir = path
        .parent()
        .and_then(Path::parent)
        .expect("DIR/checkpoints/F");
    let cfg = tr.cfg.clone();
    let mut replay = dlc::replay::Replay::new(cfg.replay_races);
    for name in &meta.episodes {
        replay.add(dlc::checkpoint::load_episode(&dir.join(name))?);
    }
    let mut rng = Rng::new(99);
    let batch = replay.sample(cfg.batch, cfg.seq_len, &mut rng);
    let noise = dlc::train::StepNoise::draw(&cfg, batch.b, &mut rng);
    let rep = tr.representation(&tr.nets.world, &batch, &noise);
    let world = tr.nets.world.clone();
    let rssm = &world.rssm;
    let starts = rep.starts.detach();
    let rows = starts.rows() * rssm.agents;
    let h = cfg.horizon;
    // Constant env actions (steer, gas, brake), taken to policy space by the run's own action map.
    let env_probes: [(&str, Option<[f64; 3]>); 6] = [
        ("actor sample", None),
        ("steer 0, gas 1, brake 0", Some([0.0, 1.0, 0.0])),
        ("steer 0, gas .5, brake .5", Some([0.0, 0.5, 0.5])),
        ("steer 0, gas 0, brake 1", Some([0.0, 0.0, 1.0])),
        ("steer -1, gas 1, brake 0", Some([-1.0, 1.0, 0.0])),
        ("steer 1, gas 1, brake 0", Some([1.0, 1.0, 0.0])),
    ];
    let probes = env_probes.map(|(n, e)| (n, e.map(|[s, g, b]| cfg.action_map.from_env(s, g, b))));
    println!(
        "{} races trained; {} starts; horizon {h}; data reward mean {:.3}",
        meta.races_done,
        rows,
        batch.rewards.iter().sum::<f32>() / batch.rewards.len() as f32
    );
    for (name, act) in probes {
        let mut st = starts.clone();
        let mut rsum = 0.0f64;
        let mut ret = 0.0f64;
        for k in 0..h {
            let f = rssm.agent_feats(&st);
            let a = match act {
                Some(a) => burn::tensor::Tensor::<2>::from_data(
                    burn::tensor::TensorData::new(a.repeat(rows).to_vec(), [rows, ACT]),
                    &device,
                ),
                None => tr.nets.actor.sample(
                    f,
                    dlc::nets::tensor2(rng.normals(rows * ACT), [rows, ACT], &device),
                ),
            };
            let ks = rssm.agents * cfg.stoch;
            let eps = dlc::nets::tensor2(rng.normals(st.rows() * ks), [st.rows(), ks], &device);
            st = rssm.img_step(&st, rssm.to_cell(a), eps);
            let f = rssm.agent_feats(&st);
            let r: f64 = world.reward.forward(f.clone()).mean().into_scalar::<f32>() as f64;
            rsum += r;
            ret += cfg.gamma.powi(k as i32) * r;
            if k + 1 == h {
                let v: f64 = tr.nets.value.forward(f).mean().into_scalar::<f32>() as f64;
                ret += cfg.gamma.powi(h as i32) * v;
            }
        }
        println!(
            "{name:<28} reward/step {:+.4}  return {:+.3}",
            rsum / h as f64,
            ret
        );
    }
    // Actor-only steps on this fixed batch and model: does the actor's own objective improve, and
    // where do its actions go?
    let steps: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let mut tr = tr;
    for i in 0..=steps {
        let beh = tr.behaviour(
            &tr.nets.world,
            &tr.nets.value,
            &tr.nets.actor,
            starts.clone(),
            &noise,
        );
        if i % 10 == 0 {
            let f = rssm.agent_feats(&starts);
            let m: Vec<f32> = tr
                .nets
                .actor
                .mode(f)
                .mean_dim(0)
                .into_data()
                .try_to_vec()
                .unwrap();
            println!(
                "actor step {i:3}: actor loss {:+.4}  mean mode action {:+.3?}",
                beh.actor_loss.clone().into_scalar::<f32>(),
                m
            );
        }
        let mut g = beh.actor_loss.backward();
        let ga = burn::optim::GradientsParams::from_module(&mut g, &tr.nets.actor);
        let (a, _) = tr.opt_actor.step(tr.nets.actor.clone(), ga);
        tr.nets.actor = a;
    }
    Ok(())
}
