//! The env's own observations (its physics, contacts and renderer together) against the original's
//! frames for the zero-action cases: the same renderer as the recorded-scene test, fed by our state.

mod common;
use env::render::raster::read_png;
use env::{Action, Direction, EnvConfig, MultiCarRacing, StartOrder};

#[test]
fn zero_action_races_reproduce_the_golden_frames() {
    let index = common::load_json("frames/index.json");
    let dir = common::reference_dir().join("frames");
    for case in index["cases"].as_array().unwrap() {
        if case["kind"] != "static" {
            continue;
        }
        let n = case["constructor_args"]["num_agents"].as_u64().unwrap() as usize;
        let config = EnvConfig {
            num_agents: n,
            use_random_direction: false,
            direction: Direction::Ccw,
            start_order: StartOrder::Identity,
            ..Default::default()
        };
        let mut env = MultiCarRacing::new(config).unwrap();
        let mut obs = env.reset(Some(case["seed"].as_u64().unwrap())).unwrap();
        let mut step = 0;
        for frame in case["frame_data"].as_array().unwrap() {
            let target = frame["frame"].as_u64().unwrap();
            while step < target {
                obs = env.step(&vec![Action::default(); n]).unwrap().observations;
                step += 1;
            }
            // Scores and tile counts as the original's.
            for (c, car) in frame["cars"].as_array().unwrap().iter().enumerate() {
                let st = &env.state().cars[c];
                assert_eq!(
                    st.tiles_visited as u64,
                    car["tile_visited_count"].as_u64().unwrap(),
                    "{} f{target} car {c} tiles",
                    case["name"]
                );
                let want = car["reward_accumulator"].as_f64().unwrap();
                assert!(
                    (st.total_reward - want).abs() < 1e-9,
                    "{} f{target} car {c}: reward {} vs {want}",
                    case["name"],
                    st.total_reward
                );
            }
            for (c, file) in frame["files"].as_array().unwrap().iter().enumerate() {
                let golden = read_png(&dir.join(file.as_str().unwrap())).unwrap();
                let mut diff = 0;
                for r in 0..96 {
                    for col in 0..96 {
                        let i = (r * 96 + col) * 3;
                        if !(r >= 84 && col <= 16) && golden.data[i..i + 3] != obs[c][i..i + 3] {
                            diff += 1;
                        }
                    }
                }
                println!(
                    "{}: {diff} pixels differ outside the score box",
                    file.as_str().unwrap()
                );
                // The car pose comes from our physics (the snap of docs/env.md#spawn-snap is a
                // fit, not Box2D's solver), so a pixel or two along a car edge may differ; the rest
                // must be identical.
                assert!(
                    diff <= 12,
                    "{}: {diff} pixels differ",
                    file.as_str().unwrap()
                );
            }
        }
    }
}
