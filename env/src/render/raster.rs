//! A scanline polygon filler with llvmpipe's coverage rule (docs/env.md#coverage-rule): vertices
//! snapped to 1/256 px, a pixel is covered when its centre is strictly inside or on a left or
//! bottom edge. Exact integer edge arithmetic, so no pixel depends on float rounding inside the
//! filler.

/// Sub-pixel bits of llvmpipe's rasteriser (docs/env.md#coverage-rule).
pub const SUBPIXEL: i64 = 256;
const HALF: i64 = SUBPIXEL / 2;

/// An RGB image, row 0 at the top, `width × height × 3` bytes.
#[derive(Debug, Clone)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
    /// Per-row span scratch of `fill_convex` (kept to avoid allocating per polygon).
    span_lo: Vec<i64>,
    span_hi: Vec<i64>,
}

/// round_half_even(f32(f32(c)·255)): 0.3 → 76, 0.9 → 230, as Mesa does
/// (docs/env.md#colour-quantisation).
pub fn quantize(c: f64) -> u8 {
    let v = (c as f32) * 255.0f32;
    v.clamp(0.0, 255.0).round_ties_even() as u8
}

pub fn rgb(c: [f64; 3]) -> [u8; 3] {
    [quantize(c[0]), quantize(c[1]), quantize(c[2])]
}

/// ceil(a / b) for b > 0.
#[inline]
fn ceil_div(a: i64, b: i64) -> i64 {
    -((-a).div_euclid(b))
}

/// Snaps a viewport-pixel coordinate (y up) to the 1/256 grid.
#[inline]
pub fn snap(v: f64) -> i64 {
    // Round half away from zero, without a libm call (a hot path: every vertex of every frame).
    let x = v * SUBPIXEL as f64;
    let r = (x.abs() + 0.5) as i64;
    if x < 0.0 { -r } else { r }
}

impl PartialEq for Canvas {
    fn eq(&self, other: &Self) -> bool {
        (self.width, self.height) == (other.width, other.height) && self.data == other.data
    }
}

impl Canvas {
    pub fn new(width: usize, height: usize) -> Self {
        Canvas {
            width,
            height,
            data: vec![0; width * height * 3],
            span_lo: Vec::new(),
            span_hi: Vec::new(),
        }
    }

    pub fn clear(&mut self, c: [u8; 3]) {
        for px in self.data.chunks_exact_mut(3) {
            px.copy_from_slice(&c);
        }
    }

    /// Fills a convex polygon given in snapped viewport coordinates (1/256 px, y up, origin at the
    /// bottom-left). Vertex order and winding do not matter under this coverage rule.
    ///
    /// Edge-driven: each edge walks its rows once with an exact incremental ceil-division (no
    /// per-row division), writing the first covered column (left boundary, inclusive) or the end
    /// column (right boundary, exclusive): for a convex polygon one formula gives both, and the
    /// row's span is [min, max) over the edges crossing it.
    pub fn fill_convex(&mut self, v: &[[i64; 2]], color: [u8; 3]) {
        if v.len() < 3 {
            return;
        }
        let (mut ymin, mut ymax) = (i64::MAX, i64::MIN);
        for p in v {
            ymin = ymin.min(p[1]);
            ymax = ymax.max(p[1]);
        }
        // Rows j whose centre Y = 256j + 128 satisfies ymin <= Y < ymax.
        let j0 = ceil_div(ymin - HALF, SUBPIXEL).max(0);
        let j1 = ceil_div(ymax - HALF, SUBPIXEL).min(self.height as i64);
        if j0 >= j1 {
            return;
        }
        let rows = (j1 - j0) as usize;
        self.span_lo.clear();
        self.span_lo.resize(rows, i64::MAX);
        self.span_hi.clear();
        self.span_hi.resize(rows, i64::MIN);
        let n = v.len();
        for k in 0..n {
            let (a, b) = (v[k], v[(k + 1) % n]);
            let (lo, hi) = if a[1] < b[1] { (a, b) } else { (b, a) };
            if lo[1] == hi[1] {
                continue;
            }
            // Rows of this edge: lo.y <= Y < hi.y, clipped to the polygon's visible rows.
            let e0 = ceil_div(lo[1] - HALF, SUBPIXEL).max(j0);
            let e1 = ceil_div(hi[1] - HALF, SUBPIXEL).min(j1);
            if e0 >= e1 {
                continue;
            }
            // Column bound c(Y) = ceil(A / D) with A = lo.x·den + dx·(Y − lo.y) − 128·den,
            // D = 256·den; A grows by 256·dx per row. Keep q = ceil(A / D), r = q·D − A ∈ [0, D).
            let den = hi[1] - lo[1];
            let dx = hi[0] - lo[0];
            let d = SUBPIXEL * den;
            let y = e0 * SUBPIXEL + HALF;
            let a0 = lo[0] * den + dx * (y - lo[1]) - HALF * den;
            let mut q = ceil_div(a0, d);
            let mut r = q * d - a0;
            let step = SUBPIXEL * dx;
            let qs = step.div_euclid(d);
            let rs = step.rem_euclid(d);
            for j in e0..e1 {
                let i = (j - j0) as usize;
                self.span_lo[i] = self.span_lo[i].min(q);
                self.span_hi[i] = self.span_hi[i].max(q);
                r -= rs;
                q += qs;
                if r < 0 {
                    r += d;
                    q += 1;
                }
            }
        }
        let w = self.width as i64;
        for i in 0..rows {
            let c0 = self.span_lo[i].max(0);
            let c1 = self.span_hi[i].min(w);
            if c0 >= c1 {
                continue;
            }
            let row = self.height - 1 - (j0 as usize + i);
            let start = (row * self.width + c0 as usize) * 3;
            let end = (row * self.width + c1 as usize) * 3;
            for px in self.data[start..end].chunks_exact_mut(3) {
                px.copy_from_slice(&color);
            }
        }
    }

    /// Blends white over pixel (col, row) with coverage `alpha` / 255 (the score text,
    /// docs/env.md#score-text).
    pub fn blend_white(&mut self, col: usize, row: usize, alpha: u8) {
        if col >= self.width || row >= self.height || alpha == 0 {
            return;
        }
        let i = (row * self.width + col) * 3;
        for ch in &mut self.data[i..i + 3] {
            let d = *ch as u32;
            *ch = (d + ((255 - d) * alpha as u32 + 127) / 255) as u8;
        }
    }

    /// Writes the canvas as an 8-bit RGB PNG.
    pub fn write_png(&self, path: &std::path::Path) -> std::io::Result<()> {
        write_png(path, self.width, self.height, &self.data)
    }

    /// Nearest-neighbour upscale by an integer factor (for viewing small observations).
    pub fn upscale(&self, k: usize) -> Canvas {
        let k = k.max(1);
        let mut out = Canvas::new(self.width * k, self.height * k);
        for r in 0..out.height {
            for c in 0..out.width {
                let s = ((r / k) * self.width + c / k) * 3;
                let d = (r * out.width + c) * 3;
                out.data[d..d + 3].copy_from_slice(&self.data[s..s + 3]);
            }
        }
        out
    }
}

/// Writes RGB bytes as a PNG file.
pub fn write_png(
    path: &std::path::Path,
    width: usize,
    height: usize,
    rgb: &[u8],
) -> std::io::Result<()> {
    let file = std::fs::File::create(path)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width as u32, height as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(std::io::Error::other)?;
    w.write_image_data(rgb).map_err(std::io::Error::other)?;
    Ok(())
}

/// Reads an 8-bit RGB or RGBA PNG into RGB bytes.
pub fn read_png(path: &std::path::Path) -> std::io::Result<Canvas> {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path)?));
    let mut reader = dec.read_info().map_err(std::io::Error::other)?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).map_err(std::io::Error::other)?;
    let (w, h) = (info.width as usize, info.height as usize);
    let data = match info.color_type {
        png::ColorType::Rgb => buf[..w * h * 3].to_vec(),
        png::ColorType::Rgba => buf[..w * h * 4]
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect(),
        other => {
            return Err(std::io::Error::other(format!(
                "unsupported PNG colour type {other:?}"
            )));
        }
    };
    Ok(Canvas {
        width: w,
        height: h,
        data,
        span_lo: Vec::new(),
        span_hi: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tie_values_round_like_mesa() {
        assert_eq!(quantize(0.3), 76);
        assert_eq!(quantize(0.9), 230);
        assert_eq!(quantize(0.4), 102);
        assert_eq!(quantize(0.4 + 0.01), 105);
        assert_eq!(quantize(0.4 + 0.02), 107);
        assert_eq!(quantize(0.8), 204);
    }

    #[test]
    fn left_and_bottom_edges_are_inclusive() {
        let mut c = Canvas::new(4, 4);
        // Square from pixel centre (0.5, 0.5) to (2.5, 2.5): left/bottom centres in, right/top out.
        let s = |x: f64, y: f64| [snap(x), snap(y)];
        c.fill_convex(
            &[s(0.5, 0.5), s(2.5, 0.5), s(2.5, 2.5), s(0.5, 2.5)],
            [9, 9, 9],
        );
        let covered: Vec<(usize, usize)> = (0..4)
            .flat_map(|r| (0..4).map(move |col| (col, r)))
            .filter(|&(col, r)| c.data[(r * 4 + col) * 3] == 9)
            .collect();
        // y-up rows 0 and 1 are image rows 3 and 2; columns 0 and 1.
        assert_eq!(covered, vec![(0, 2), (1, 2), (0, 3), (1, 3)]);
    }
}
