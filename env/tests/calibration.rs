//! The car against the original's single-car traces (`dynamics.json`, variant `env_prestep`;
//! docs/env.md#fidelity): speed within max(3 %, 0.3 m/s) over the first 50 steps of each program,
//! the steering sequence, braking time, the 100 m/s cap.

mod common;
use env::{Action, Flat, MultiCarRacing};
use serde_json::Value;

struct Run {
    speed: Vec<f64>,
    joint0: Vec<f64>,
    angle: Vec<f64>,
}

fn replay(steps: &[Value], surface: Flat) -> Run {
    let mut env = MultiCarRacing::new_flat(surface);
    let mut run = Run {
        speed: vec![0.0],
        joint0: vec![0.0],
        angle: vec![0.0],
    };
    for s in &steps[1..] {
        let a: Vec<f64> = s["action"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        env.step(&[Action::new(a[0], a[1], a[2])]).unwrap();
        let st = env.state();
        run.speed.push(st.cars[0].speed);
        run.joint0.push(st.cars[0].joint_angles[0]);
        run.angle.push(st.cars[0].angle);
    }
    run
}

fn program(name: &str) -> (Vec<Value>, Flat) {
    let d = common::load_json("dynamics.json");
    let p = &d["programs"][name];
    let surface = if p["surface"] == "road" {
        Flat::Road
    } else {
        Flat::Grass
    };
    (
        p["env_prestep"]["steps"].as_array().unwrap().clone(),
        surface,
    )
}

#[test]
fn speed_within_3_percent_over_first_50_steps_of_every_program() {
    let d = common::load_json("dynamics.json");
    for (name, _) in d["programs"].as_object().unwrap() {
        let (steps, surface) = program(name);
        let run = replay(&steps, surface);
        let mut worst: f64 = 0.0;
        for k in 1..steps.len().min(51) {
            let want = steps[k]["speed"].as_f64().unwrap();
            let got = run.speed[k];
            let tol = (0.03 * want).max(0.3);
            worst = worst.max((got - want).abs() / want.max(1e-9));
            assert!(
                (got - want).abs() <= tol,
                "{name} step {k}: speed {got} vs original {want}"
            );
        }
        println!(
            "{name}: worst relative speed error over 50 steps {:.4} %",
            100.0 * worst
        );
    }
}

#[test]
fn whole_full_gas_program_and_top_speed() {
    let (steps, surface) = program("a_full_gas_150");
    let run = replay(&steps, surface);
    for k in [10, 25, 50, 100, 150] {
        let want = steps[k]["speed"].as_f64().unwrap();
        assert!(
            (run.speed[k] - want).abs() <= 0.03 * want,
            "step {k}: {} vs {want}",
            run.speed[k]
        );
    }
    assert!(
        (run.speed[150] - 100.0).abs() < 1e-6,
        "pinned at Box2D's 100 m/s cap"
    );
}

#[test]
fn steering_sequence_matches() {
    let (steps, surface) = program("c_steer_right_10");
    let run = replay(&steps, surface);
    for k in 1..steps.len() {
        let want = steps[k]["joint_angle"][0].as_f64().unwrap();
        assert!(
            (run.joint0[k] - want).abs() < 2e-3,
            "step {k}: joint {} vs {want}",
            run.joint0[k]
        );
    }
}

#[test]
fn braking_time_matches() {
    let (steps, surface) = program("b_gas100_brake1_until_stopped");
    let run = replay(&steps, surface);
    let stop = |speeds: &[f64]| {
        speeds
            .iter()
            .skip(101)
            .position(|&s| s < 0.5)
            .map(|p| p + 101)
    };
    let want: Vec<f64> = steps.iter().map(|s| s["speed"].as_f64().unwrap()).collect();
    let (ours, theirs) = (stop(&run.speed).unwrap(), stop(&want).unwrap());
    assert!(
        ours.abs_diff(theirs) <= 1,
        "stopped at step {ours}, original at {theirs}"
    );
}

#[test]
fn grass_is_slower_than_road() {
    let mut speeds = vec![];
    for surface in [Flat::Road, Flat::Grass] {
        let mut env = MultiCarRacing::new_flat(surface);
        for _ in 0..50 {
            env.step(&[Action::new(0.0, 1.0, 0.0)]).unwrap();
        }
        speeds.push(env.state().cars[0].speed);
    }
    // The original: 45.2 m/s on road and 27.3 on grass after 50 steps (docs/env.md#physics-step).
    assert!(
        (speeds[0] - 45.2).abs() < 1.4 && (speeds[1] - 27.3).abs() < 0.9,
        "{speeds:?}"
    );
}
