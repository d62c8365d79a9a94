//! Observations pixel-identical to the original (docs/env.md#fidelity): every public golden frame
//! is redrawn from its recorded state and compared with its PNG. Outside the score box
//! (rows 84–95 × columns 0–16) every pixel must be identical; the score box is reported and must
//! stay close.

mod common;
use env::render::raster::read_png;
use env::render::recorded;
use serde_json::json;

#[test]
fn every_public_frame_is_pixel_identical_outside_the_score_box() {
    let index = common::load_json("frames/index.json");
    let dir = common::reference_dir().join("frames");
    let mut frames = 0;
    let mut failures = Vec::new();
    let (mut score_same, mut score_total) = (0usize, 0usize);
    for case in index["cases"].as_array().unwrap() {
        for frame in case["frame_data"].as_array().unwrap() {
            let scene = json!({"seed": case["seed"], "constructor_args": case["constructor_args"], "frame": frame});
            let rec = recorded::from_json(&scene).expect("scene parses");
            for (car, file) in frame["files"].as_array().unwrap().iter().enumerate() {
                let file = file.as_str().unwrap();
                let golden = read_png(&dir.join(file)).unwrap();
                let ours = rec.draw(car).unwrap();
                let (mut diff, mut n) = (0, 0);
                for r in 0..96 {
                    for c in 0..96 {
                        let i = (r * 96 + c) * 3;
                        let same = golden.data[i..i + 3] == ours.data[i..i + 3];
                        if r >= 84 && c <= 16 {
                            score_total += 1;
                            score_same += same as usize;
                        } else {
                            n += 1;
                            diff += (!same) as usize;
                        }
                    }
                }
                println!(
                    "{file}: {:.3} % identical outside the score box",
                    100.0 * (n - diff) as f64 / n as f64
                );
                if diff > 0 {
                    failures.push(format!("{file}: {diff} pixels differ"));
                }
                frames += 1;
            }
        }
    }
    let score_agreement = score_same as f64 / score_total as f64;
    println!(
        "{frames} frames; score box agreement {:.2} %",
        100.0 * score_agreement
    );
    assert_eq!(frames, 36, "all public frames were checked");
    assert!(
        failures.is_empty(),
        "frames differ:\n{}",
        failures.join("\n")
    );
    assert!(
        score_agreement > 0.95,
        "score box agreement {score_agreement}"
    );
}
