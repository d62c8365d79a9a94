//! What one frame draws (docs/env.md#draw-order, docs/env.md#hud), independent of where the state
//! came from: the env builds a `Scene` from its simulation, `harness render` from a recorded golden
//! frame. One drawing code.

use super::font;
use super::raster::{Canvas, rgb, snap};
use crate::car::{SIZE, WHEEL_HALF, rotate};
use crate::track::{PLAYFIELD, Track, bbox};

pub const WINDOW_W: f64 = 1000.0;
pub const WINDOW_H: f64 = 800.0;
pub const STATE_W: usize = 96;
pub const STATE_H: usize = 96;

const BACKGROUND: [f64; 3] = [0.4, 0.8, 0.4];
const GRASS: [f64; 3] = [0.4, 0.9, 0.4];
const WHEEL_COLOR: [f64; 3] = [0.0, 0.0, 0.0];
const TREAD_COLOR: [f64; 3] = [0.3, 0.3, 0.3];

/// A car as drawn: world-space polygons in draw order (docs/env.md#draw-order).
#[derive(Debug, Clone, PartialEq)]
pub struct CarDrawing {
    /// The four hull fixtures (4, 8, 4, 4 vertices).
    pub hull: [Vec<[f64; 2]>; 4],
    /// Wheel boxes 0..3.
    pub wheels: [[[f64; 2]; 4]; 4],
    /// Tread stripes, `None` where the rule skips the draw call.
    pub stripes: [Option<[[f64; 2]; 4]>; 4],
}

/// One wheel's pose for drawing: centre, body angle, spin phase.
#[derive(Debug, Clone, Copy)]
pub struct WheelPose {
    pub position: [f64; 2],
    pub angle: f64,
    pub phase: f64,
}

fn to_world(pos: [f64; 2], angle: f64, local: [f64; 2]) -> [f64; 2] {
    let r = rotate(angle, local);
    [pos[0] + r[0], pos[1] + r[1]]
}

impl CarDrawing {
    /// Builds the polygons from poses (hull origin and angle, each wheel's pose and phase).
    pub fn from_poses(hull_pos: [f64; 2], hull_angle: f64, wheels: &[WheelPose; 4]) -> Self {
        let hull = crate::car::HULL_POLYS.map(|poly| {
            poly.iter()
                .map(|v| to_world(hull_pos, hull_angle, *v))
                .collect()
        });
        let [hx, hy] = WHEEL_HALF;
        let boxes = wheels.map(|w| {
            [[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]].map(|v| to_world(w.position, w.angle, v))
        });
        let stripes = wheels
            .map(|w| tread_stripe(w.phase).map(|q| q.map(|v| to_world(w.position, w.angle, v))));
        CarDrawing {
            hull,
            wheels: boxes,
            stripes,
        }
    }
}

/// The tread stripe (docs/env.md#draw-order) in wheel-local metres, or `None` when both sines are
/// positive.
pub fn tread_stripe(phase: f64) -> Option<[[f64; 2]; 4]> {
    let (a1, a2) = (phase, phase + 1.2);
    let (s1, s2) = (a1.sin(), a2.sin());
    let (mut c1, mut c2) = (a1.cos(), a2.cos());
    if s1 > 0.0 && s2 > 0.0 {
        return None;
    }
    if s1 > 0.0 {
        c1 = crate::track::np_sign(c1);
    }
    if s2 > 0.0 {
        c2 = crate::track::np_sign(c2);
    }
    let (w, r) = (14.0 * SIZE, 27.0 * SIZE);
    Some([[-w, r * c1], [w, r * c1], [w, r * c2], [-w, r * c2]])
}

/// gym `rendering.Transform`: window = translation + R(angle)·(zoom·world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub zoom: f64,
    pub angle: f64,
    pub translation: [f64; 2],
}

impl Camera {
    /// The env's camera (docs/env.md#camera): zoom animated over the first second, angle following
    /// the velocity above 0.5 m/s, ego origin at window (500, 800·h_ratio).
    pub fn follow(
        t: f64,
        position: [f64; 2],
        hull_angle: f64,
        velocity: [f64; 2],
        h_ratio: f64,
    ) -> Self {
        let zoom =
            0.1 * crate::track::SCALE * (1.0 - t).max(0.0) + 2.7 * crate::track::SCALE * t.min(1.0);
        let mut angle = -hull_angle;
        if (velocity[0] * velocity[0] + velocity[1] * velocity[1]).sqrt() > 0.5 {
            angle = velocity[0].atan2(velocity[1]);
        }
        let (sx, sy) = (position[0], position[1]);
        let translation = [
            WINDOW_W / 2.0 - (sx * zoom * angle.cos() - sy * zoom * angle.sin()),
            WINDOW_H * h_ratio - (sx * zoom * angle.sin() + sy * zoom * angle.cos()),
        ];
        Camera {
            zoom,
            angle,
            translation,
        }
    }

    pub fn apply(&self, w: [f64; 2]) -> [f64; 2] {
        let r = rotate(self.angle, [w[0] * self.zoom, w[1] * self.zoom]);
        [self.translation[0] + r[0], self.translation[1] + r[1]]
    }

    /// World-space bounding box of the window (for culling).
    fn visible_world_box(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for c in [
            [0.0, 0.0],
            [WINDOW_W, 0.0],
            [WINDOW_W, WINDOW_H],
            [0.0, WINDOW_H],
        ] {
            let d = [c[0] - self.translation[0], c[1] - self.translation[1]];
            let r = rotate(-self.angle, d);
            let w = [r[0] / self.zoom, r[1] / self.zoom];
            b = [
                b[0].min(w[0]),
                b[1].min(w[1]),
                b[2].max(w[0]),
                b[3].max(w[1]),
            ];
        }
        b
    }
}

/// HUD bar values as `render_indicators` computes them (docs/env.md#hud).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Hud {
    /// 0.02·|v|.
    pub speed: f64,
    /// 0.01·ω of wheels 0..3.
    pub abs: [f64; 4],
    /// −10·(joint angle of wheel 0).
    pub steer: f64,
    /// −0.8·(hull angular velocity).
    pub gyro: f64,
}

/// The per-view part of a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    pub camera: Camera,
    pub hud: Hud,
    pub score_text: String,
    pub backwards: bool,
    /// Hull colour of every car as drawn in this view (differs per view under `use_ego_color`).
    pub hull_colors: Vec<[f64; 3]>,
}

/// The shared part of a frame: track, tile colours, cars.
pub struct Scene<'a> {
    pub track: &'a Track,
    /// `touched[i]`: tile i's colour has been reset to 0.4 by a contact (docs/env.md#tile-visits).
    pub touched: &'a [bool],
    pub cars: &'a [CarDrawing],
}

fn bbox_disjoint(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[2] < b[0] || b[2] < a[0] || a[3] < b[1] || b[3] < a[1]
}

/// Draws the world (background, grass, road and kerbs, cars) through `to_px` (world → viewport
/// pixels, y up), skipping polygons whose world bounding box misses `visible`.
pub fn draw_world(
    canvas: &mut Canvas,
    scene: &Scene,
    hull_colors: &[[f64; 3]],
    visible: [f64; 4],
    to_px: &dyn Fn([f64; 2]) -> [f64; 2],
) {
    let mut buf: Vec<[i64; 2]> = Vec::with_capacity(8);
    let mut fill = |canvas: &mut Canvas, poly: &[[f64; 2]], color: [u8; 3]| {
        buf.clear();
        buf.extend(poly.iter().map(|w| {
            let p = to_px(*w);
            [snap(p[0]), snap(p[1])]
        }));
        canvas.fill_convex(&buf, color);
    };
    let pf = PLAYFIELD;
    fill(
        canvas,
        &[[pf, pf], [pf, -pf], [-pf, -pf], [-pf, pf]],
        rgb(BACKGROUND),
    );
    let k = PLAYFIELD / 20.0;
    let grass = rgb(GRASS);
    // Only the lattice cells the view can see (squares never overlap, so skipping keeps the order).
    let lo = |v: f64| (((v / k).floor() as i64 - 1).clamp(-20, 20) as i32) & !1;
    let (x0, y0) = (lo(visible[0]), lo(visible[1]));
    let (x1, y1) = (
        (visible[2] / k).ceil().clamp(-20.0, 20.0) as i32,
        (visible[3] / k).ceil().clamp(-20.0, 20.0) as i32,
    );
    for x in (x0.max(-20)..x1.min(20)).step_by(2) {
        for y in (y0.max(-20)..y1.min(20)).step_by(2) {
            let (x, y) = (x as f64, y as f64);
            let b = [k * x, k * y, k * x + k, k * y + k];
            if bbox_disjoint(&b, &visible) {
                continue;
            }
            fill(
                canvas,
                &[
                    [k * x + k, k * y],
                    [k * x, k * y],
                    [k * x, k * y + k],
                    [k * x + k, k * y + k],
                ],
                grass,
            );
        }
    }
    let mut kerbs = scene.track.kerbs.iter().peekable();
    for (i, tile) in scene.track.tiles.iter().enumerate() {
        let tile_visible = !bbox_disjoint(&scene.track.tile_bbox[i], &visible);
        if tile_visible {
            let c = if scene.touched.get(i).copied().unwrap_or(false) {
                0.4
            } else {
                Track::tile_base_color(i)
            };
            fill(canvas, tile, rgb([c, c, c]));
        }
        while let Some(kerb) = kerbs.peek() {
            if kerb.tile != i {
                break;
            }
            if tile_visible || !bbox_disjoint(&bbox(&kerb.quad), &visible) {
                fill(canvas, &kerb.quad, rgb(kerb.color));
            }
            kerbs.next();
        }
    }
    for (j, car) in scene.cars.iter().enumerate() {
        if bbox_disjoint(&bbox(&car.hull[2]).map2(3.0), &visible) {
            continue;
        }
        for w in 0..4 {
            fill(canvas, &car.wheels[w], rgb(WHEEL_COLOR));
            if let Some(s) = &car.stripes[w] {
                fill(canvas, s, rgb(TREAD_COLOR));
            }
        }
        let color = rgb(hull_colors.get(j).copied().unwrap_or([0.8, 0.0, 0.0]));
        for poly in &car.hull {
            fill(canvas, poly, color);
        }
    }
}

trait Grow {
    fn map2(self, m: f64) -> Self;
}
impl Grow for [f64; 4] {
    /// Grows a bounding box by `m` metres on every side (a car's wheels reach past its body).
    fn map2(self, m: f64) -> Self {
        [self[0] - m, self[1] - m, self[2] + m, self[3] + m]
    }
}

/// Draws car `view`'s 96×96 observation (docs/env.md#state_pixels): world through the camera, then
/// the HUD.
pub fn draw_observation(canvas: &mut Canvas, scene: &Scene, view: &View) {
    debug_assert_eq!((canvas.width, canvas.height), (STATE_W, STATE_H));
    canvas.clear([0, 0, 0]);
    let sx = STATE_W as f64 / WINDOW_W;
    let sy = STATE_H as f64 / WINDOW_H;
    let cam = view.camera;
    // The rotation of `Camera::apply`, with its sine and cosine taken once per view.
    let (sin, cos) = cam.angle.sin_cos();
    let to_px = move |w: [f64; 2]| {
        let (x, y) = (w[0] * cam.zoom, w[1] * cam.zoom);
        [
            (cam.translation[0] + (cos * x - sin * y)) * sx,
            (cam.translation[1] + (sin * x + cos * y)) * sy,
        ]
    };
    draw_world(
        canvas,
        scene,
        &view.hull_colors,
        cam.visible_world_box(),
        &to_px,
    );
    draw_hud(canvas, view, sx, sy);
}

fn draw_hud(canvas: &mut Canvas, view: &View, sx: f64, sy: f64) {
    let (w, h) = (WINDOW_W, WINDOW_H);
    let s = w / 40.0;
    let hh = h / 40.0;
    let quad = |canvas: &mut Canvas, q: [[f64; 2]; 4], color: [f64; 3]| {
        let v = q.map(|p| [snap(p[0] * sx), snap(p[1] * sy)]);
        canvas.fill_convex(&v, rgb(color));
    };
    quad(
        canvas,
        [[w, 0.0], [w, 5.0 * hh], [0.0, 5.0 * hh], [0.0, 0.0]],
        [0.0, 0.0, 0.0],
    );
    let vertical = |place: f64, val: f64| {
        [
            [place * s, hh + hh * val],
            [(place + 1.0) * s, hh + hh * val],
            [(place + 1.0) * s, hh],
            [place * s, hh],
        ]
    };
    let horizontal = |place: f64, val: f64| {
        [
            [place * s, 4.0 * hh],
            [(place + val) * s, 4.0 * hh],
            [(place + val) * s, 2.0 * hh],
            [place * s, 2.0 * hh],
        ]
    };
    let hud = view.hud;
    quad(canvas, vertical(5.0, hud.speed), [1.0, 1.0, 1.0]);
    quad(canvas, vertical(7.0, hud.abs[0]), [0.0, 0.0, 1.0]);
    quad(canvas, vertical(8.0, hud.abs[1]), [0.0, 0.0, 1.0]);
    quad(canvas, vertical(9.0, hud.abs[2]), [0.2, 0.0, 1.0]);
    quad(canvas, vertical(10.0, hud.abs[3]), [0.2, 0.0, 1.0]);
    quad(canvas, horizontal(20.0, hud.steer), [0.0, 1.0, 0.0]);
    quad(canvas, horizontal(30.0, hud.gyro), [1.0, 0.0, 0.0]);
    font::draw_score(canvas, &view.score_text);
    if view.backwards {
        let tri = [[900.0, 30.0], [925.0, 70.0], [950.0, 30.0]]
            .map(|p: [f64; 2]| [snap(p[0] * sx), snap(p[1] * sy)]);
        canvas.fill_convex(&tri, [0, 0, 255]);
    }
}
