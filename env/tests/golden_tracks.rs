//! Tracks identical to the original for seeds 0–9 of tracks.json, and track invariants over many
//! seeds (docs/env.md#track-generation, docs/env.md#fidelity).

mod common;
use env::seeding::GymRng;
use env::track::{Track, pairwise_sum};

#[test]
fn golden_tracks_seeds_0_to_9() {
    let golden = common::load_json("tracks.json");
    let tracks = golden["tracks"].as_array().unwrap();
    assert!(tracks.len() >= 10);
    for g in tracks {
        let seed = g["seed"].as_u64().unwrap();
        let t = Track::generate(&mut GymRng::new(seed));
        assert_eq!(
            t.n_tiles() as u64,
            g["n_tiles"].as_u64().unwrap(),
            "seed {seed} n_tiles"
        );
        assert_eq!(
            t.attempts as u64,
            g["attempts"].as_u64().unwrap(),
            "seed {seed} attempts"
        );
        assert_eq!(
            t.kerbs.len() as u64,
            g["n_kerb_quads"].as_u64().unwrap(),
            "seed {seed} kerbs"
        );
        let n = t.points.len();
        for (key, p) in [
            ("track0", t.points[0]),
            ("track1", t.points[1]),
            ("track_last", t.points[n - 1]),
        ] {
            let e: Vec<f64> = g[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            for (a, b) in p.as_array().iter().zip(&e) {
                assert!((a - b).abs() < 1e-9, "seed {seed} {key}: {a} vs {b}");
            }
        }
        let xs: Vec<f64> = t.points.iter().map(|p| p.x).collect();
        let ys: Vec<f64> = t.points.iter().map(|p| p.y).collect();
        let bs: Vec<f64> = t.points.iter().map(|p| p.beta).collect();
        for (key, s) in [
            ("sum_x", pairwise_sum(&xs)),
            ("sum_y", pairwise_sum(&ys)),
            ("sum_beta", pairwise_sum(&bs)),
        ] {
            let e = g[key].as_f64().unwrap();
            assert!((s - e).abs() < 1e-9, "seed {seed} {key}: {s} vs {e}");
        }
    }
}

#[test]
fn track_invariants_over_many_seeds() {
    for seed in 0..60u64 {
        let t = Track::generate(&mut GymRng::new(seed));
        let n = t.n_tiles();
        assert!((230..=370).contains(&n), "seed {seed}: {n} tiles");
        let mut jumps = 0;
        for i in 1..n {
            let (a, b) = (t.points[i - 1], t.points[i]);
            let d = ((b.x - a.x).powi(2) + (b.y - a.y).powi(2)).sqrt();
            assert!((d - 3.5).abs() < 1e-9, "seed {seed} segment {i} is {d} m");
            if b.beta - a.beta < -5.0 {
                jumps += 1;
            }
        }
        assert_eq!(jumps, 1, "seed {seed}: exactly one -2π beta jump");
        let (a, b) = (t.points[n - 1], t.points[0]);
        let seam = ((b.x - a.x).powi(2) + (b.y - a.y).powi(2)).sqrt();
        assert!((3.4..16.0).contains(&seam), "seed {seed}: seam {seam}");
        for k in &t.kerbs {
            let expect = if k.tile % 2 == 0 {
                [1.0, 1.0, 1.0]
            } else {
                [1.0, 0.0, 0.0]
            };
            assert_eq!(k.color, expect);
        }
        for q in &t.tiles {
            let w = ((q[0][0] - q[1][0]).powi(2) + (q[0][1] - q[1][1]).powi(2)).sqrt();
            assert!((w - 40.0 / 3.0).abs() < 1e-9);
        }
    }
}

#[test]
fn seed6_kerb_wraps_six_points_back() {
    // A kerb touching index 0 propagates twice through the wrap (seed 6: kerbs at 291–296;
    // docs/env.md#kerbs).
    let t = Track::generate(&mut GymRng::new(6));
    let n = t.n_tiles();
    for i in 291..=296.min(n - 1) {
        assert!(t.border[i], "seed 6 tile {i} should carry a kerb");
    }
}
