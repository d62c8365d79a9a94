//! Developer probe: drives `racer` (or a spec given as argv[1]) alone on a few tracks and prints
//! speed / lateral error / tile progress, to tune the racer's constants.
use baselines::{Observation, RaceInfo, Registry};
use env::{EnvConfig, MultiCarRacing};

fn main() {
    let spec = std::env::args().nth(1).unwrap_or_else(|| "racer".into());
    let seeds: Vec<u64> = std::env::args()
        .nth(2)
        .map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or(vec![0, 1, 2, 3]);
    let verbose = std::env::args().nth(3).is_some();
    let reg = Registry::builtin();
    let spec = baselines::AgentSpec::parse(&spec).unwrap();
    let mut total = 0.0;
    for &seed in &seeds {
        let mut e = MultiCarRacing::new(EnvConfig {
            num_agents: 1,
            render_observations: false,
            ..Default::default()
        })
        .unwrap();
        e.reset(Some(seed)).unwrap();
        let track = e.track().clone();
        let mut a = reg.build(&spec).unwrap();
        let st = e.state();
        a.reset(
            0,
            &RaceInfo {
                car: 0,
                num_agents: 1,
                track: &track,
                direction: st.direction,
            },
        );
        let (mut vmax, mut lat_max) = (0.0f64, 0.0f64);
        let mut ret;
        let mut steps;
        loop {
            let s = e.state();
            let act = a.act(&Observation {
                car: 0,
                pixels: &[],
                state: Some(&s),
                track: &track,
                all_pixels: &[],
                prev_actions: &[],
            });
            let r = e.step(&[act]).unwrap();
            let c = &e.state().cars[0];
            let k = track.nearest_point(c.position);
            let q = &track.points[k];
            let lat = ((q.x - c.position[0]).powi(2) + (q.y - c.position[1]).powi(2)).sqrt();
            vmax = vmax.max(c.speed);
            lat_max = lat_max.max(lat);
            steps = r.info.step;
            ret = r.info.returns[0];
            if verbose && steps % 10 == 0 {
                println!(
                    "{steps:4} v={:6.1} lat={:5.2} steer={:5.2} gas={:4.2} brake={:4.2} tiles={} k={k}",
                    c.speed, lat, act.steer, act.gas, act.brake, r.info.tiles_visited[0]
                );
            }
            if r.terminated[0] || r.truncated[0] {
                println!(
                    "seed {seed} {:?}: steps {steps} score {ret:.1} tiles {}/{} vmax {vmax:.1} max lateral {lat_max:.2}",
                    st.direction,
                    r.info.tiles_visited[0],
                    track.n_tiles()
                );
                break;
            }
        }
        total += ret;
    }
    println!("mean score {:.1}", total / seeds.len() as f64);
}
