//! `cargo run --release -p mcr-dlc --example vs_random -- CHECKPOINT [RACES] [STEPS]`: the checkpoint
//! agent (evaluation mode) against `random` in two-car races on tracks 0..RACES, cars swapped on every
//! other race; prints both mean scores and the checkpoint's win ratio. A quick check without the
//! harness (which races checkpoints as `checkpoint:DIR[@N]`).
use baselines::{Agent, Observation, RaceInfo, RandomAgent};
use dlc::checkpoint_agent::{CheckpointAgent, load_policy};
fn main() -> anyhow::Result<()> {
    dlc::alloc::keep_freed_memory();
    let a: Vec<String> = std::env::args().collect();
    let spec = a.get(1).expect("checkpoint spec");
    let races: u64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let steps: u32 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let policy = load_policy(spec)?;
    let (mut sc, mut sr, mut wins) = (0.0, 0.0, 0.0);
    let mut mean_act = [0.0f64; 3];
    for k in 0..races {
        let mut e = env::MultiCarRacing::new(env::EnvConfig {
            num_agents: 2,
            max_episode_steps: steps,
            start_order: env::StartOrder::Identity,
            ..Default::default()
        })?;
        let mut obs = e.reset(Some(1000 + k))?;
        let track = e.track().clone();
        let dir = e.state().direction;
        let ck_car = (k % 2) as usize;
        let mut agents: Vec<Box<dyn Agent>> = vec![
            Box::new(CheckpointAgent::new(policy.clone())),
            Box::new(RandomAgent::new(7)),
        ];
        if ck_car == 1 {
            agents.swap(0, 1);
        }
        for (i, ag) in agents.iter_mut().enumerate() {
            ag.reset(
                k * 10 + i as u64,
                &RaceInfo {
                    car: i,
                    num_agents: 2,
                    track: &track,
                    direction: dir,
                },
            );
        }
        let mut ret = [0.0; 2];
        let mut prev = vec![env::Action::default(); 2];
        loop {
            let acts: Vec<env::Action> = agents
                .iter_mut()
                .enumerate()
                .map(|(i, ag)| {
                    ag.act(&Observation {
                        car: i,
                        pixels: &obs[i],
                        state: None,
                        track: &track,
                        all_pixels: &obs,
                        prev_actions: &prev,
                    })
                })
                .collect();
            prev = acts.clone();
            for (j, v) in [acts[ck_car].steer, acts[ck_car].gas, acts[ck_car].brake]
                .into_iter()
                .enumerate()
            {
                mean_act[j] += v / steps as f64 / races as f64;
            }
            let r = e.step(&acts)?;
            ret[0] += r.rewards[0];
            ret[1] += r.rewards[1];
            obs = r.observations;
            if r.terminated[0] || r.truncated[0] {
                break;
            }
        }
        let (c, rnd) = (ret[ck_car], ret[1 - ck_car]);
        sc += c;
        sr += rnd;
        wins += if (c - rnd).abs() < 1e-9 {
            0.5
        } else if c > rnd {
            1.0
        } else {
            0.0
        };
        eprintln!("race {k}: checkpoint {c:.1} random {rnd:.1}");
    }
    let n = races as f64;
    eprintln!("checkpoint's mean env action (steer, gas, brake): {mean_act:.3?}");
    println!(
        "{{\"checkpoint\":\"{spec}\",\"races\":{races},\"steps\":{steps},\"checkpoint_mean\":{:.2},\"random_mean\":{:.2},\"checkpoint_win_ratio\":{:.3}}}",
        sc / n,
        sr / n,
        wins / n
    );
    Ok(())
}
