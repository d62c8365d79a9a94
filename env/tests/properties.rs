//! Determinism, reward accounting, episode ends and bad input (docs/env.md#fidelity).

use env::{Action, Direction, EnvConfig, EnvError, MultiCarRacing, StartOrder};
use proptest::prelude::*;

fn config(n: usize) -> EnvConfig {
    EnvConfig {
        num_agents: n,
        ..Default::default()
    }
}

/// Pure pursuit on the privileged state (the `pure-pursuit` baseline's rule), to drive laps in
/// tests.
fn pursuit(env: &MultiCarRacing, car: usize, speed: f64, gas: f64) -> Action {
    let s = &env.state().cars[car];
    let pts = &env.track().points;
    let k = env.track().nearest_point(s.position);
    let cw = env.state().direction == Direction::Cw;
    let n = pts.len();
    let q = if cw {
        pts[(k + n - 6) % n]
    } else {
        pts[(k + 6) % n]
    };
    let desired = (-(q.x - s.position[0])).atan2(q.y - s.position[1]);
    let e = (s.angle - desired + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
        - std::f64::consts::PI;
    Action::new(
        (2.0 * e).clamp(-1.0, 1.0),
        if s.speed < speed { gas } else { 0.0 },
        0.0,
    )
}

fn run(seed: u64, actions: &[Vec<Action>], n: usize) -> (Vec<Vec<u8>>, Vec<f64>, Vec<String>) {
    let mut env = MultiCarRacing::new(config(n)).unwrap();
    let mut obs = env.reset(Some(seed)).unwrap();
    let mut rewards = vec![];
    let mut states = vec![];
    for a in actions {
        match env.step(a) {
            Ok(r) => {
                obs = r.observations;
                rewards.extend(r.rewards);
                states.push(format!("{:?}", env.state()));
            }
            Err(EnvError::EpisodeOver(_)) => break,
            Err(e) => panic!("{e}"),
        }
    }
    (obs, rewards, states)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    #[test]
    fn same_seed_same_actions_bit_identical(seed in 0u64..1000, acts in prop::collection::vec((-1.0f64..=1.0, 0.0f64..=1.0, 0.0f64..=1.0), 60)) {
        let actions: Vec<Vec<Action>> = acts.iter().map(|&(s, g, b)| vec![Action::new(s, g, b), Action::new(-s, g, b * 0.5)]).collect();
        let a = run(seed, &actions, 2);
        let b = run(seed, &actions, 2);
        prop_assert_eq!(a.0, b.0);
        prop_assert_eq!(a.1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), b.1.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        prop_assert_eq!(a.2, b.2);
    }

    #[test]
    fn any_actions_in_the_box_keep_the_state_finite_and_any_outside_it_are_refused(seed in 0u64..100, acts in prop::collection::vec((-1.0f64..=1.0, 0.0f64..=1.0, 0.0f64..=1.0, -1e6f64..1e6), 80)) {
        let mut env = MultiCarRacing::new(EnvConfig { render_observations: false, ..config(2) }).unwrap();
        env.reset(Some(seed)).unwrap();
        for &(s, g, b, wild) in &acts {
            if !(-1.0..=1.0).contains(&wild) {
                let before = format!("{:?}", env.state());
                let refused = matches!(env.step(&[Action::new(wild, g, b), Action::default()]), Err(EnvError::ActionOutOfRange { .. }));
                prop_assert!(refused);
                prop_assert_eq!(before, format!("{:?}", env.state()));
            }
            if env.step(&[Action::new(s, g, b), Action::new(g, 1.0 - g, 1.0 - b)]).is_err() { break; }
            for c in env.state().cars {
                prop_assert!(c.position.iter().chain(&c.velocity).chain(&c.wheel_omega).all(|v| v.is_finite()));
                prop_assert!(c.angle.is_finite() && c.angular_velocity.is_finite() && c.total_reward.is_finite());
                prop_assert!(c.speed <= 100.0 + 1e-9);
            }
        }
    }
}

#[test]
fn second_reset_changes_the_track_and_reseeding_restores_it() {
    let mut env = MultiCarRacing::new(config(2)).unwrap();
    env.reset(Some(0)).unwrap();
    assert_eq!(env.track().n_tiles(), 298);
    env.reset(None).unwrap();
    assert_eq!(env.track().n_tiles(), 281);
    env.reset(Some(0)).unwrap();
    assert_eq!(env.track().n_tiles(), 298);
}

#[test]
fn start_credit_is_paid_in_step_one() {
    // Seed 0, N = 2, identity order: first-step rewards [1, 2]·1000/298 − 0.1
    // (docs/env.md#start-credit).
    let mut env = MultiCarRacing::new(EnvConfig {
        use_random_direction: false,
        start_order: StartOrder::Identity,
        ..config(2)
    })
    .unwrap();
    env.reset(Some(0)).unwrap();
    let r = env.step(&[Action::default(); 2]).unwrap();
    let t = 1000.0 / 298.0;
    assert!(
        (r.rewards[0] - (t - 0.1)).abs() < 1e-9 && (r.rewards[1] - (2.0 * t - 0.1)).abs() < 1e-9,
        "{:?}",
        r.rewards
    );
    let r = env.step(&[Action::default(); 2]).unwrap();
    assert!(
        r.rewards.iter().all(|&x| (x + 0.1).abs() < 1e-12),
        "later zero-action steps pay −0.1"
    );
}

#[test]
fn reward_accounting_over_a_two_car_race() {
    let mut env = MultiCarRacing::new(EnvConfig {
        render_observations: false,
        max_episode_steps: 1000,
        ..config(2)
    })
    .unwrap();
    env.reset(Some(3)).unwrap();
    let t = env.track().n_tiles() as f64;
    let mut sum = [0.0; 2];
    let mut prev_total = [0.0; 2];
    loop {
        let a = [pursuit(&env, 0, 30.0, 0.3), pursuit(&env, 1, 25.0, 0.3)];
        let r = env.step(&a).unwrap();
        for c in 0..2 {
            sum[c] += r.rewards[c];
            let total = r.info.total_rewards[c];
            let d = total - prev_total[c] + 0.1;
            // Tile income per step is a multiple of 500/T (N = 2), never negative.
            let units = d / (500.0 / t);
            assert!(
                d > -1e-9 && (units - units.round()).abs() < 1e-6,
                "step income {d}"
            );
            prev_total[c] = total;
            assert!(r.info.tiles_visited[c] <= t as usize);
        }
        if r.terminated[0] || r.truncated[0] {
            assert!(r.truncated[0] && !r.terminated[0]);
            assert_eq!(r.info.step, 1000);
            break;
        }
    }
    for c in 0..2 {
        let income = env.state().cars[c].total_reward + 100.0;
        assert!(
            income <= 1000.0 + 1e-9 && (sum[c] - env.state().cars[c].total_reward).abs() < 1e-6
        );
    }
    let all: f64 = (0..2)
        .map(|c| env.state().cars[c].total_reward + 100.0)
        .sum();
    assert!(all <= 1000.0 * 1.5 + 1e-9, "sum over cars ≤ 1000·(N+1)/2");
}

#[test]
fn leaving_the_playfield_pays_minus_100_and_ends_the_race() {
    let mut env = MultiCarRacing::new(EnvConfig {
        render_observations: false,
        ..config(2)
    })
    .unwrap();
    env.reset(Some(1)).unwrap();
    for _ in 0..3000 {
        let r = env
            .step(&[Action::new(0.0, 1.0, 0.0), Action::default()])
            .unwrap();
        if r.terminated[0] {
            assert_eq!(r.rewards[0], -100.0);
            assert!(r.info.left_playfield[0] && !r.info.left_playfield[1]);
            assert!(r.terminated[1], "ends for everybody");
            assert!(matches!(
                env.step(&[Action::default(); 2]),
                Err(EnvError::EpisodeOver(_))
            ));
            return;
        }
    }
    panic!("a car at full gas never left the playfield");
}

#[test]
fn finishing_every_tile_ends_the_race() {
    let mut env = MultiCarRacing::new(EnvConfig {
        render_observations: false,
        max_episode_steps: 6000,
        num_agents: 1,
        ..Default::default()
    })
    .unwrap();
    env.reset(Some(0)).unwrap();
    for _ in 0..6000 {
        let a = pursuit(&env, 0, 25.0, 0.3);
        let r = env.step(&[a]).unwrap();
        if r.terminated[0] {
            assert_eq!(r.info.tiles_visited[0], env.track().n_tiles());
            return;
        }
    }
    panic!(
        "pure pursuit did not visit every tile: {} of {}",
        env.state().cars[0].tiles_visited,
        env.track().n_tiles()
    );
}

#[test]
fn bad_input_is_a_typed_error_and_the_env_stays_usable() {
    assert_eq!(
        MultiCarRacing::new(config(0)).err(),
        Some(EnvError::ZeroAgents)
    );
    assert!(matches!(
        MultiCarRacing::new(config(10_000)).err(),
        Some(EnvError::TooManyAgents { .. })
    ));
    assert!(
        MultiCarRacing::new(EnvConfig {
            h_ratio: f64::NAN,
            ..config(2)
        })
        .is_err()
    );
    let mut env = MultiCarRacing::new(config(2)).unwrap();
    assert_eq!(
        env.step(&[Action::default(); 2]).err(),
        Some(EnvError::NotReset)
    );
    env.reset(Some(0)).unwrap();
    let e = env.step(&[Action::default()]).unwrap_err();
    assert_eq!(
        e,
        EnvError::WrongActionCount {
            expected: 2,
            got: 1
        }
    );
    assert!(e.to_string().contains("expected 2 actions"));
    let e = env
        .step(&[Action::new(f64::NAN, 0.0, 0.0), Action::default()])
        .unwrap_err();
    assert!(matches!(
        e,
        EnvError::NonFiniteAction {
            car: 0,
            field: "steer",
            ..
        }
    ));
    for (a, field) in [
        (Action::new(50.0, 0.0, 0.0), "steer"),
        (Action::new(0.0, 7.0, 0.0), "gas"),
        (Action::new(0.0, 0.0, -3.0), "brake"),
        (Action::new(-1e6, 0.0, 0.0), "steer"),
    ] {
        let e = env.step(&[Action::default(), a]).unwrap_err();
        assert!(
            matches!(e, EnvError::ActionOutOfRange { car: 1, field: f, .. } if f == field),
            "{e}"
        );
        assert!(e.to_string().contains("outside ["), "{e}");
    }
    let r = env.step(&[Action::default(); 2]).unwrap();
    assert_eq!(r.info.step, 1, "errors did not advance the env");
    assert_eq!(
        Action::from_flat(&[0.0, 1.0, 0.0, 0.5, 0.5, 0.0])
            .unwrap()
            .len(),
        2
    );
    assert!(Action::from_flat(&[0.0, 1.0]).is_err());
}

#[test]
fn spaces_are_per_agent() {
    assert_eq!(env::OBS_SHAPE, [96, 96, 3]);
    assert_eq!(env::ACTION_LOW, [-1.0, 0.0, 0.0]);
    let mut env = MultiCarRacing::new(config(3)).unwrap();
    let obs = env.reset(Some(5)).unwrap();
    assert_eq!(obs.len(), 3);
    assert!(obs.iter().all(|o| o.len() == env::OBS_LEN));
}

#[test]
fn vec_env_matches_single_envs_for_any_thread_count() {
    let seeds = [Some(0u64), Some(1), Some(2), Some(3)];
    let steps = 40;
    let act = |k: usize| {
        vec![
            Action::new((k as f64 / 7.0).sin(), 0.7, 0.0),
            Action::new(0.2, 0.5, 0.0),
        ]
    };
    let mut single = vec![];
    for s in seeds {
        let mut e = MultiCarRacing::new(config(2)).unwrap();
        e.reset(s).unwrap();
        let mut last = vec![];
        for k in 0..steps {
            last = e.step(&act(k)).unwrap().observations;
        }
        single.push(last);
    }
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let got = pool.install(|| {
            let mut v = env::VecEnv::new(config(2), 4).unwrap();
            v.reset(&seeds);
            let mut last = vec![];
            for k in 0..steps {
                last = v
                    .step(&vec![act(k); 4])
                    .into_iter()
                    .map(|r| r.unwrap().observations)
                    .collect::<Vec<_>>();
            }
            last
        });
        assert_eq!(got, single, "{threads} threads");
    }
}

#[test]
fn random_options_come_from_the_seed() {
    let cfg = EnvConfig {
        randomize_colors: true,
        num_agents: 4,
        ..Default::default()
    };
    let pick = |seed| {
        let mut e = MultiCarRacing::new(cfg.clone()).unwrap();
        e.reset(Some(seed)).unwrap();
        let s = e.state();
        (
            s.direction,
            s.cars
                .iter()
                .map(|c| (c.start_slot, c.color.map(|x| x.to_bits())))
                .collect::<Vec<_>>(),
        )
    };
    assert_eq!(pick(7), pick(7));
    let distinct: std::collections::BTreeSet<_> =
        (0..20).map(|s| format!("{:?}", pick(s))).collect();
    assert!(
        distinct.len() > 10,
        "direction, start order and colours vary with the seed"
    );
}

#[test]
fn cars_collide_through_rapier_contacts_and_never_interpenetrate() {
    // Seed 0 grid: car 0 starts front-left of car 1. Car 0 turning right drives into car 1.
    let run = |steer0: f64| {
        let mut env = MultiCarRacing::new(EnvConfig {
            use_random_direction: false,
            start_order: StartOrder::Identity,
            render_observations: false,
            ..config(2)
        })
        .unwrap();
        env.reset(Some(0)).unwrap();
        let mut min_dist = f64::INFINITY;
        for _ in 0..40 {
            env.step(&[Action::new(steer0, 0.5, 0.0), Action::new(-1.0, 0.5, 0.0)])
                .unwrap();
            let s = env.state();
            let d = ((s.cars[0].position[0] - s.cars[1].position[0]).powi(2)
                + (s.cars[0].position[1] - s.cars[1].position[1]).powi(2))
            .sqrt();
            min_dist = min_dist.min(d);
        }
        (min_dist, env.state().cars[1].speed)
    };
    let (d_hit, v_hit) = run(1.0);
    let (_, v_free) = run(-1.0);
    assert!(
        d_hit >= 2.3,
        "hull centres {d_hit} m apart: cars overlapped (2.4 m wide)"
    );
    assert!(
        v_hit < v_free - 1.0,
        "the contact slowed car 1 ({v_hit} vs {v_free} m/s)"
    );
}
