//! MultiCarRacing-v0 (igilitschenski/multi_car_racing on gym 0.17) re-implemented in Rust.
//!
//! Data flows one way: `seeding` → `track` → `car`/`physics` → `contact` (tiles, rewards) →
//! `render`. `env` ties them into reset/step; `vec_env` steps many envs across threads.
//! `docs/env.md` describes the behaviour the crate implements; constants cite its sections. The
//! deviations that rapier forces are listed below (more in docs/env.md#deviations).
//!
//! # Deviations from the original, with their measured size
//! - **Car model.** The "Option B" of docs/env.md#option-b-recipe: one rapier body with the whole
//!   car's mass; the wheels are kinematic state. Against `dynamics.json` (`env_prestep`), speed
//!   agrees to 0.0001 % over the first 50 steps of every program, the steering sequence to
//!   2e-3 rad, and the braking stop to ±1 step (`tests/calibration.rs`). Box2D's 5-body joint
//!   solver itself is not reproduced.
//! - **Reset snap.** The reset step's joint snap is the fit Δ(θ) of docs/env.md#spawn-snap, applied
//!   about the car's centre of mass; Box2D's exact pose differs by a few mm / 1e-4 rad. In the
//!   golden zero-action races this moves 0–9 pixels along car edges of a 96×96 frame; tiles and
//!   scores are identical (`tests/env_vs_golden.rs`).
//! - **Car–car contacts** are rapier's soft contacts (friction 0.2, restitution 0), not Box2D's.
//! - **Tile overlap** is a separating-axis test with Box2D's 0.02 m skin tolerance, run with Box2D's
//!   event timing; simultaneous first touches are credited in descending car id
//!   (docs/env.md#simultaneous-first-touches).
//! - **Randomness.** Direction, start permutation and colour permutation come from the env's own
//!   ChaCha8 generator seeded from the reset seed, not numpy's global RNG
//!   (docs/env.md#seeding-and-rng).
//! - **Score digits** use glyph coverage sampled from the original's frames: 99.5 % of the score box
//!   pixels agree over the 36 golden frames; every other pixel is identical (`tests/golden_frames.rs`).
//! - **Step after the end** of an episode is an error here (the original allows it).

pub mod car;
pub mod config;
pub mod contact;
pub mod env;
pub mod error;
pub mod physics;
pub mod render;
pub mod seeding;
pub mod track;
pub mod vec_env;

pub use config::{Direction, EnvConfig, StartOrder};
pub use env::{
    ACTION_HIGH, ACTION_LOW, Action, CAR_COLORS, CarState, Flat, MultiCarRacing, OBS_C, OBS_H,
    OBS_LEN, OBS_SHAPE, OBS_W, RaceState, StepInfo, StepResult,
};
pub use error::EnvError;
pub use track::{Track, TrackPoint};
pub use vec_env::VecEnv;
