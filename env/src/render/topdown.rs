//! A top-down picture of the whole playfield with every car, at any resolution (for README pictures,
//! `harness track --png` and race replays). Same polygons and coverage rule as the observations.

use super::raster::Canvas;
use super::scene::{Scene, draw_world};
use crate::track::PLAYFIELD;

/// Renders the playfield (±333 m, plus a small margin) into a `size × size` image. `hull_colors`
/// gives each car's colour.
pub fn topdown(scene: &Scene, hull_colors: &[[f64; 3]], size: usize) -> Canvas {
    let mut canvas = Canvas::new(size, size);
    canvas.clear([0, 0, 0]);
    let half = PLAYFIELD * 1.02;
    let k = size as f64 / (2.0 * half);
    let to_px = move |w: [f64; 2]| [(w[0] + half) * k, (w[1] + half) * k];
    draw_world(
        &mut canvas,
        scene,
        hull_colors,
        [-half, -half, half, half],
        &to_px,
    );
    canvas
}

/// Like `topdown` but centred on `center` with `span` metres across (a closer look at a race).
pub fn topdown_window(
    scene: &Scene,
    hull_colors: &[[f64; 3]],
    size: usize,
    center: [f64; 2],
    span: f64,
) -> Canvas {
    let mut canvas = Canvas::new(size, size);
    canvas.clear([0, 0, 0]);
    let half = span / 2.0;
    let k = size as f64 / span;
    let to_px = move |w: [f64; 2]| [(w[0] - center[0] + half) * k, (w[1] - center[1] + half) * k];
    let vis = [
        center[0] - half,
        center[1] - half,
        center[0] + half,
        center[1] + half,
    ];
    draw_world(&mut canvas, scene, hull_colors, vis, &to_px);
    canvas
}
