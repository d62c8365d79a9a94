//! Track generation of gym 0.17 `_create_track` (docs/env.md#track-generation), quirks included:
//! the component-wise glue check, the unwrapped −2π beta jump in the kerb test, the in-place kerb
//! propagation, the seam tile.

use crate::seeding::GymRng;
use serde::Serialize;
use std::f64::consts::PI;

/// Track constants (docs/env.md#constants).
pub const SCALE: f64 = 6.0;
pub const TRACK_RAD: f64 = 900.0 / SCALE;
pub const PLAYFIELD: f64 = 2000.0 / SCALE;
pub const TRACK_DETAIL_STEP: f64 = 21.0 / SCALE;
pub const TRACK_TURN_RATE: f64 = 0.31;
/// Half-width of the road.
pub const TRACK_WIDTH: f64 = 40.0 / SCALE;
/// Kerb width.
pub const BORDER: f64 = 8.0 / SCALE;
pub const BORDER_MIN_COUNT: usize = 4;
pub const CHECKPOINTS: usize = 12;
/// (0.4, 0.4, 0.4) on every channel.
pub const ROAD_COLOR: f64 = 0.4;

/// One centreline point as gym stores it: polar angle (may be slightly negative), heading beta (the
/// average of the pen's old and new beta), position.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackPoint {
    pub alpha: f64,
    pub beta: f64,
    pub x: f64,
    pub y: f64,
}

impl TrackPoint {
    pub fn as_array(&self) -> [f64; 4] {
        [self.alpha, self.beta, self.x, self.y]
    }
}

/// A quad in world metres, vertices in gym's order (L1, R1, R2, L2 for tiles, docs/env.md#tiles).
pub type Quad = [[f64; 2]; 4];

/// A render-only kerb quad following tile `tile` in the render list (docs/env.md#tiles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kerb {
    pub tile: usize,
    pub quad: Quad,
    /// White for even tile index, red for odd.
    pub color: [f64; 3],
}

/// A generated track: centreline, tile quads (one per point) and kerbs.
#[derive(Debug, Clone)]
pub struct Track {
    pub points: Vec<TrackPoint>,
    /// Tile i joins point i−1 to point i; tile 0 is the long seam tile.
    pub tiles: Vec<Quad>,
    /// Bounding box [x0, y0, x1, y1] of each tile (for culling).
    pub tile_bbox: Vec<[f64; 4]>,
    /// Kerb flag of each tile after the extension pass (docs/env.md#kerbs).
    pub border: Vec<bool>,
    /// Kerbs in render order (ascending tile index).
    pub kerbs: Vec<Kerb>,
    /// How many `_create_track` attempts this reset used (docs/env.md#retry).
    pub attempts: u32,
}

impl Track {
    pub fn n_tiles(&self) -> usize {
        self.tiles.len()
    }

    /// Base colour of tile i before any contact: 0.40 / 0.41 / 0.42, evaluated as gym does
    /// (docs/env.md#tiles).
    pub fn tile_base_color(i: usize) -> f64 {
        ROAD_COLOR + 0.01 * (i % 3) as f64
    }

    /// Generates a track, retrying with the same stream until an attempt succeeds
    /// (docs/env.md#retry).
    pub fn generate(rng: &mut GymRng) -> Track {
        let mut attempts = 0;
        loop {
            attempts += 1;
            if let Some(points) = trace_attempt(rng) {
                return Track::from_points(points, attempts);
            }
        }
    }

    /// Builds tiles and kerbs from a centreline (docs/env.md#kerbs, docs/env.md#tiles).
    pub fn from_points(points: Vec<TrackPoint>, attempts: u32) -> Track {
        let n = points.len();
        let at = |i: isize| points[i.rem_euclid(n as isize) as usize];
        // Kerb detection: raw (unwrapped) beta differences, four in a row, all one way
        // (docs/env.md#kerbs).
        let mut border = vec![false; n];
        for (i, b) in border.iter_mut().enumerate() {
            let mut good = true;
            let mut oneside = 0.0;
            for neg in 0..BORDER_MIN_COUNT as isize {
                let d = at(i as isize - neg).beta - at(i as isize - neg - 1).beta;
                good &= d.abs() > TRACK_TURN_RATE * 0.2;
                oneside += np_sign(d);
            }
            *b = good && oneside.abs() == BORDER_MIN_COUNT as f64;
        }
        // Second pass, sequential and in place: wrap-around makes the order matter.
        for i in 0..n {
            for neg in 0..BORDER_MIN_COUNT {
                let j = (i as isize - neg as isize).rem_euclid(n as isize) as usize;
                border[j] |= border[i];
            }
        }
        let mut tiles = Vec::with_capacity(n);
        let mut kerbs = Vec::new();
        for i in 0..n {
            let p1 = at(i as isize);
            let p2 = at(i as isize - 1);
            let (c1, s1) = (p1.beta.cos(), p1.beta.sin());
            let (c2, s2) = (p2.beta.cos(), p2.beta.sin());
            let l1 = [p1.x - TRACK_WIDTH * c1, p1.y - TRACK_WIDTH * s1];
            let r1 = [p1.x + TRACK_WIDTH * c1, p1.y + TRACK_WIDTH * s1];
            let r2 = [p2.x + TRACK_WIDTH * c2, p2.y + TRACK_WIDTH * s2];
            let l2 = [p2.x - TRACK_WIDTH * c2, p2.y - TRACK_WIDTH * s2];
            tiles.push([l1, r1, r2, l2]);
            if border[i] {
                let side = np_sign(p2.beta - p1.beta);
                let b1l = [
                    p1.x + side * TRACK_WIDTH * c1,
                    p1.y + side * TRACK_WIDTH * s1,
                ];
                let b1r = [
                    p1.x + side * (TRACK_WIDTH + BORDER) * c1,
                    p1.y + side * (TRACK_WIDTH + BORDER) * s1,
                ];
                let b2l = [
                    p2.x + side * TRACK_WIDTH * c2,
                    p2.y + side * TRACK_WIDTH * s2,
                ];
                let b2r = [
                    p2.x + side * (TRACK_WIDTH + BORDER) * c2,
                    p2.y + side * (TRACK_WIDTH + BORDER) * s2,
                ];
                let color = if i % 2 == 0 {
                    [1.0, 1.0, 1.0]
                } else {
                    [1.0, 0.0, 0.0]
                };
                kerbs.push(Kerb {
                    tile: i,
                    quad: [b1l, b1r, b2r, b2l],
                    color,
                });
            }
        }
        let tile_bbox = tiles.iter().map(|q| bbox(q)).collect();
        Track {
            points,
            tiles,
            tile_bbox,
            border,
            kerbs,
            attempts,
        }
    }

    /// Index of the nearest centreline point (lowest index on ties), Euclidean.
    pub fn nearest_point(&self, p: [f64; 2]) -> usize {
        let mut best = 0;
        let mut best_d = f64::INFINITY;
        for (i, q) in self.points.iter().enumerate() {
            let d = (q.x - p[0]).powi(2) + (q.y - p[1]).powi(2);
            if d < best_d {
                best_d = d;
                best = i;
            }
        }
        best
    }
}

/// Axis-aligned bounding box [x0, y0, x1, y1] of a polygon (culling and the tile grid).
pub fn bbox(v: &[[f64; 2]]) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for p in v {
        b = [
            b[0].min(p[0]),
            b[1].min(p[1]),
            b[2].max(p[0]),
            b[3].max(p[1]),
        ];
    }
    b
}

/// numpy's `sign`: 0 for 0 (`f64::signum` returns 1 for +0).
pub fn np_sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// numpy's pairwise summation (`np.sum` of a float64 vector), so reported sums match the golden data.
pub fn pairwise_sum(v: &[f64]) -> f64 {
    let n = v.len();
    if n < 8 {
        let mut s = 0.0;
        for x in v {
            s += x;
        }
        s
    } else if n <= 128 {
        let mut r = [0.0; 8];
        r.copy_from_slice(&v[..8]);
        let mut i = 8;
        while i < n - n % 8 {
            for k in 0..8 {
                r[k] += v[i + k];
            }
            i += 8;
        }
        let mut s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        while i < n {
            s += v[i];
            i += 1;
        }
        s
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        pairwise_sum(&v[..n2]) + pairwise_sum(&v[n2..])
    }
}

/// One `_create_track` attempt (docs/env.md#track-generation): exactly 24 uniform draws, then the
/// trace, the lap cut and the glue check. `None` when the attempt fails.
fn trace_attempt(rng: &mut GymRng) -> Option<Vec<TrackPoint>> {
    // Checkpoints (docs/env.md#checkpoints).
    let mut checkpoints = [(0.0f64, 0.0f64, 0.0f64); CHECKPOINTS];
    let start_alpha = 2.0 * PI * (-0.5) / CHECKPOINTS as f64;
    for (c, cp) in checkpoints.iter_mut().enumerate() {
        let noise = rng.uniform(0.0, 2.0 * PI * 1.0 / CHECKPOINTS as f64);
        let mut alpha = 2.0 * PI * c as f64 / CHECKPOINTS as f64 + noise;
        let mut rad = rng.uniform(TRACK_RAD / 3.0, TRACK_RAD);
        if c == 0 {
            alpha = 0.0;
            rad = 1.5 * TRACK_RAD;
        }
        if c == CHECKPOINTS - 1 {
            alpha = 2.0 * PI * c as f64 / CHECKPOINTS as f64;
            rad = 1.5 * TRACK_RAD;
        }
        *cp = (alpha, rad * alpha.cos(), rad * alpha.sin());
    }
    // The pen (docs/env.md#pen-trace).
    let (mut x, mut y, mut beta) = (1.5 * TRACK_RAD, 0.0f64, 0.0f64);
    let mut dest_i = 0usize;
    let mut laps = 0;
    let mut no_freeze = 2500;
    let mut visited_other_side = false;
    let mut track: Vec<TrackPoint> = Vec::with_capacity(2500);
    loop {
        let mut alpha = y.atan2(x);
        if visited_other_side && alpha > 0.0 {
            laps += 1;
            visited_other_side = false;
        }
        if alpha < 0.0 {
            visited_other_side = true;
            alpha += 2.0 * PI;
        }
        let (dest_x, dest_y);
        'search: loop {
            loop {
                let cp = checkpoints[dest_i % CHECKPOINTS];
                if alpha <= cp.0 {
                    dest_x = cp.1;
                    dest_y = cp.2;
                    break 'search;
                }
                dest_i += 1;
                if dest_i.is_multiple_of(CHECKPOINTS) {
                    break;
                }
            }
            alpha -= 2.0 * PI;
        }
        let r1x = beta.cos();
        let r1y = beta.sin();
        let p1x = -r1y;
        let p1y = r1x;
        let dest_dx = dest_x - x;
        let dest_dy = dest_y - y;
        let mut proj = r1x * dest_dx + r1y * dest_dy;
        while beta - alpha > 1.5 * PI {
            beta -= 2.0 * PI;
        }
        while beta - alpha < -1.5 * PI {
            beta += 2.0 * PI;
        }
        let prev_beta = beta;
        proj *= SCALE;
        if proj > 0.3 {
            beta -= TRACK_TURN_RATE.min((0.001 * proj).abs());
        }
        if proj < -0.3 {
            beta += TRACK_TURN_RATE.min((0.001 * proj).abs());
        }
        x += p1x * TRACK_DETAIL_STEP;
        y += p1y * TRACK_DETAIL_STEP;
        track.push(TrackPoint {
            alpha,
            beta: prev_beta * 0.5 + beta * 0.5,
            x,
            y,
        });
        if laps > 4 {
            break;
        }
        no_freeze -= 1;
        if no_freeze == 0 {
            break;
        }
    }
    // Cut one lap (docs/env.md#lap-cut).
    let (mut i1, mut i2): (Option<usize>, Option<usize>) = (None, None);
    let mut i = track.len();
    loop {
        i -= 1;
        if i == 0 {
            return None;
        }
        let pass = track[i].alpha > start_alpha && track[i - 1].alpha <= start_alpha;
        if pass && i2.is_none() {
            i2 = Some(i);
        } else if pass && i1.is_none() {
            i1 = Some(i);
            break;
        }
    }
    let (i1, i2) = (i1?, i2?);
    let track: Vec<TrackPoint> = track[i1..i2 - 1].to_vec();
    // The component-wise glue "distance" (docs/env.md#glue-check).
    let first = track[0];
    let last = track[track.len() - 1];
    let gx = first.beta.cos() * (first.x - last.x);
    let gy = first.beta.sin() * (first.y - last.y);
    if (gx * gx + gy * gy).sqrt() > TRACK_DETAIL_STEP {
        return None;
    }
    Some(track)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed0_matches_spec_example() {
        let mut rng = GymRng::new(0);
        let t = Track::generate(&mut rng);
        assert_eq!(t.n_tiles(), 298);
        assert_eq!(t.kerbs.len(), 63);
        let p = t.points[0];
        assert!((p.x - 71.095324).abs() < 1e-6 && (p.beta + 1.459912).abs() < 1e-6);
        let t2 = Track::generate(&mut rng);
        assert_eq!(t2.n_tiles(), 281, "a second reset continues the stream");
    }

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(np_sign(0.0), 0.0);
        assert_eq!(np_sign(-0.0), 0.0);
    }
}
