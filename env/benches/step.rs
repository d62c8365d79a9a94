//! Criterion benches of the env: step with every observation rendered for N = 1, 2, 4 cars,
//! step without rendering, and reset. `cargo bench -p mcr-env`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use env::{Action, EnvConfig, MultiCarRacing};
use std::hint::black_box;

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    for &(n, render) in &[(1usize, true), (2, true), (4, true), (2, false)] {
        let mut env = MultiCarRacing::new(EnvConfig {
            num_agents: n,
            render_observations: render,
            ..Default::default()
        })
        .unwrap();
        env.reset(Some(0)).unwrap();
        let mut k = 0u64;
        let name = if render {
            format!("{n}_cars")
        } else {
            format!("{n}_cars_no_render")
        };
        g.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                k += 1;
                let steer = (k as f64 / 25.0).sin() * 0.6;
                let actions: Vec<Action> = (0..n)
                    .map(|i| Action::new(if i % 2 == 0 { steer } else { -steer }, 0.6, 0.0))
                    .collect();
                let r = env.step(&actions).unwrap();
                if r.terminated[0] || r.truncated[0] {
                    env.reset(None).unwrap();
                }
                black_box(r.rewards[0])
            })
        });
    }
    g.finish();
}

fn reset(c: &mut Criterion) {
    let mut env = MultiCarRacing::new(EnvConfig::default()).unwrap();
    let mut s = 0;
    c.bench_function("reset_2_cars", |b| {
        b.iter(|| {
            s += 1;
            black_box(env.reset(Some(s)).unwrap().len())
        })
    });
}

criterion_group!(benches, step, reset);
criterion_main!(benches);
