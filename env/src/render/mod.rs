//! Rendering (docs/env.md#observations-and-rendering): the observation renderer, shared by the env
//! and by `harness render`, and a top-down view of the whole track for pictures and replays.

pub mod font;
mod font_table;
pub mod raster;
pub mod recorded;
pub mod scene;
pub mod topdown;

pub use raster::Canvas;
pub use scene::{Camera, CarDrawing, Hud, Scene, View, WheelPose};
