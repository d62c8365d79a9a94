//! MultiCarRacing-v0 (igilitschenski/multi_car_racing on gym 0.17) re-implemented in Rust.
//!
//! Data flows one way: `seeding` → `track` → `car`/`physics` → `contact` (tiles, rewards) →
//! `render`. `env` ties them into reset/step; `vec_env` steps many envs across threads.
//! Every constant cites its section of `../shared/spec/multicar-racing.md`; deviations that rapier
//! forces are listed in `DEVIATIONS` below.
//!
//! # Deviations from the original (measured; see the calibration tests)
//! - The car is spec §3.7's "Option B": one rapier body with the whole car's mass; wheels are
//!   kinematic state. Box2D's 5-body joint solver is not reproduced; the single-car traces agree
//!   within the tolerances the calibration tests state.
//! - Car–car contacts are rapier's soft contacts (friction 0.2, restitution 0), not Box2D's.
//! - Tile overlap is a geometric separating-axis test with Box2D's 0.02 m skin tolerance, run with
//!   Box2D's event timing; mid-race simultaneous first touches are credited in descending car id.
//! - Direction, start permutation and colour permutation come from the env's own ChaCha8 generator
//!   seeded from the reset seed, not numpy's global RNG (§1).
//! - The HUD score digits use glyph coverage sampled from the original's frames (§7.4).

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
    Action, CarState, Flat, MultiCarRacing, RaceState, StepInfo, StepResult, ACTION_HIGH, ACTION_LOW, CAR_COLORS, OBS_C,
    OBS_H, OBS_LEN, OBS_SHAPE, OBS_W,
};
pub use error::EnvError;
pub use track::{Track, TrackPoint};
pub use vec_env::VecEnv;
