//! Section timings of one train step (forward parts, backward, optimizer): for profiling only.
use burn::optim::GradientsParams;
use dlc::harness_api::bench::synthetic_replay;
use dlc::seeds::Rng;
use dlc::train::Trainer;
use std::time::Instant;
fn main() {
    dlc::alloc::keep_freed_memory();
    let a: Vec<String> = std::env::args().collect();
    let method = dlc::Method::parse(a.get(1).map(|s| s.as_str()).unwrap_or("dlc")).unwrap();
    let cfg =
        dlc::DlcConfig::preset(a.get(2).map(|s| s.as_str()).unwrap_or("quick"), method, 0).unwrap();
    let device = dlc::default_device();
    let mut rng = Rng::new(0);
    let replay = synthetic_replay(&cfg, &mut rng);
    let mut tr = Trainer::new(cfg.clone(), device);
    let iters: usize = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(4);
    for _ in 0..iters {
        let batch = replay.sample(cfg.batch, cfg.seq_len, &mut rng);
        let noise = dlc::train::StepNoise::draw(&cfg, batch.b, &mut rng);
        let t0 = Instant::now();
        let rep = tr.representation(&tr.nets.world, &batch, &noise);
        let _ = rep.model_loss.clone().into_scalar::<f32>();
        let t1 = Instant::now();
        let beh = tr.behaviour(
            &tr.nets.world,
            &tr.nets.value,
            &tr.nets.actor,
            rep.starts.clone(),
            &noise,
        );
        let _ = beh.actor_loss.clone().into_scalar::<f32>();
        let t2 = Instant::now();
        let total = rep.model_loss + beh.actor_loss + beh.value_loss;
        let mut grads = total.backward();
        let t3 = Instant::now();
        let gw = GradientsParams::from_module(&mut grads, &tr.nets.world);
        let gv = GradientsParams::from_module(&mut grads, &tr.nets.value);
        let ga = GradientsParams::from_module(&mut grads, &tr.nets.actor);
        let (w, _) = tr.opt_model.step(tr.nets.world.clone(), gw);
        let (v, _) = tr.opt_value.step(tr.nets.value.clone(), gv);
        let (ac, _) = tr.opt_actor.step(tr.nets.actor.clone(), ga);
        tr.nets.world = w;
        tr.nets.value = v;
        tr.nets.actor = ac;
        let _ = dlc::nets::read_params(&tr.nets.actor);
        let t4 = Instant::now();
        println!(
            "repr {:.3} behav {:.3} backward {:.3} optim {:.3}",
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            (t3 - t2).as_secs_f64(),
            (t4 - t3).as_secs_f64()
        );
    }
}
