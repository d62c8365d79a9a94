//! Tile overlap (docs/env.md#tile-visits): which tiles each wheel and hull fixture overlaps, by a
//! separating-axis test against the tile quads near the car, found through a uniform grid. Box2D's
//! sensor test includes each polygon's 0.01 m skin, so shapes closer than 0.02 m count as touching.

use crate::track::{Quad, Track, bbox};

/// Two 0.01 m polygon skins (b2_polygonRadius, docs/env.md#geometry-and-mass).
const SKIN: f64 = 0.02;
const CELL: f64 = 8.0;

/// Uniform grid over the tiles' bounding boxes. Cells list tile indices in ascending order.
#[derive(Debug, Clone)]
pub struct TileGrid {
    origin: [f64; 2],
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
}

impl TileGrid {
    pub fn new(track: &Track) -> Self {
        let mut all = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for t in &track.tiles {
            let b = bbox(t);
            all = [
                all[0].min(b[0]),
                all[1].min(b[1]),
                all[2].max(b[2]),
                all[3].max(b[3]),
            ];
        }
        let origin = [all[0] - CELL, all[1] - CELL];
        let nx = ((all[2] - origin[0]) / CELL).ceil() as usize + 2;
        let ny = ((all[3] - origin[1]) / CELL).ceil() as usize + 2;
        let mut cells = vec![Vec::new(); nx * ny];
        for (i, t) in track.tiles.iter().enumerate() {
            let b = bbox(t);
            let (x0, y0, x1, y1) = (
                ((b[0] - origin[0]) / CELL) as usize,
                ((b[1] - origin[1]) / CELL) as usize,
                ((b[2] - origin[0]) / CELL) as usize,
                ((b[3] - origin[1]) / CELL) as usize,
            );
            for cy in y0..=y1.min(ny - 1) {
                for cx in x0..=x1.min(nx - 1) {
                    cells[cy * nx + cx].push(i as u32);
                }
            }
        }
        TileGrid {
            origin,
            nx,
            ny,
            cells,
        }
    }

    /// Tiles overlapping the convex polygon `poly` (sorted, unique) appended to `out`.
    pub fn overlaps(&self, track: &Track, poly: &[[f64; 2]], out: &mut Vec<u32>) {
        let b = bbox(poly);
        let cx0 = ((b[0] - SKIN - self.origin[0]) / CELL).floor();
        let cy0 = ((b[1] - SKIN - self.origin[1]) / CELL).floor();
        let cx1 = ((b[2] + SKIN - self.origin[0]) / CELL).floor();
        let cy1 = ((b[3] + SKIN - self.origin[1]) / CELL).floor();
        if cx1 < 0.0 || cy1 < 0.0 || cx0 >= self.nx as f64 || cy0 >= self.ny as f64 {
            return;
        }
        let start = out.len();
        for cy in (cy0.max(0.0) as usize)..=(cy1 as usize).min(self.ny - 1) {
            for cx in (cx0.max(0.0) as usize)..=(cx1 as usize).min(self.nx - 1) {
                for &t in &self.cells[cy * self.nx + cx] {
                    if !out[start..].contains(&t) && convex_overlap(poly, &track.tiles[t as usize])
                    {
                        out.push(t);
                    }
                }
            }
        }
        out[start..].sort_unstable();
    }
}

fn project(poly: &[[f64; 2]], axis: [f64; 2]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for p in poly {
        let d = p[0] * axis[0] + p[1] * axis[1];
        lo = lo.min(d);
        hi = hi.max(d);
    }
    (lo, hi)
}

fn separated_on_edges(a: &[[f64; 2]], b: &[[f64; 2]]) -> bool {
    let n = a.len();
    for i in 0..n {
        let (p, q) = (a[i], a[(i + 1) % n]);
        let e = [q[0] - p[0], q[1] - p[1]];
        let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
        if len < 1e-12 {
            continue;
        }
        let axis = [-e[1] / len, e[0] / len];
        let (alo, ahi) = project(a, axis);
        let (blo, bhi) = project(b, axis);
        if ahi + SKIN < blo || bhi + SKIN < alo {
            return true;
        }
    }
    false
}

/// Separating-axis test of two convex polygons with the Box2D skin tolerance.
pub fn convex_overlap(a: &[[f64; 2]], b: &Quad) -> bool {
    !(separated_on_edges(a, b) || separated_on_edges(b, a))
}

/// True when `p` is strictly inside convex quad `q` (either winding).
pub fn point_in_quad(p: [f64; 2], q: &Quad) -> bool {
    let mut sign = 0.0;
    for i in 0..4 {
        let (a, b) = (q[i], q[(i + 1) % 4]);
        let c = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        if c == 0.0 {
            return false;
        }
        if sign == 0.0 {
            sign = c.signum();
        } else if c.signum() != sign {
            return false;
        }
    }
    true
}
