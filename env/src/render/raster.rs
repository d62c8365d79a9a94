//! A scanline polygon filler with llvmpipe's coverage rule (spec §7.1): vertices snapped to 1/256 px,
//! a pixel is covered when its centre is strictly inside or on a left or bottom edge. Exact integer
//! edge arithmetic, so no pixel depends on float rounding inside the filler.

/// Sub-pixel bits of llvmpipe's rasteriser (§7.1).
pub const SUBPIXEL: i64 = 256;
const HALF: i64 = SUBPIXEL / 2;

/// An RGB image, row 0 at the top, `width × height × 3` bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

/// round_half_even(f32(f32(c)·255)) (§7.5): 0.3 → 76, 0.9 → 230, as Mesa does.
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
    (v * SUBPIXEL as f64).round() as i64
}

impl Canvas {
    pub fn new(width: usize, height: usize) -> Self {
        Canvas { width, height, data: vec![0; width * height * 3] }
    }

    pub fn clear(&mut self, c: [u8; 3]) {
        for px in self.data.chunks_exact_mut(3) {
            px.copy_from_slice(&c);
        }
    }

    /// Fills a convex polygon given in snapped viewport coordinates (1/256 px, y up, origin at the
    /// bottom-left). Vertex order and winding do not matter under this coverage rule.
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
        let n = v.len();
        for j in j0..j1 {
            let yc = j * SUBPIXEL + HALF;
            let (mut c0, mut c1) = (i64::MAX, i64::MIN);
            for k in 0..n {
                let (a, b) = (v[k], v[(k + 1) % n]);
                let (lo, hi) = if a[1] < b[1] { (a, b) } else { (b, a) };
                if lo[1] == hi[1] || yc < lo[1] || yc >= hi[1] {
                    continue;
                }
                // x(yc) = num / den exactly; the first covered column is ceil((x − 128) / 256) for a
                // left boundary (inclusive) and the end column for a right one (exclusive): one formula.
                let den = hi[1] - lo[1];
                let num = lo[0] * den + (hi[0] - lo[0]) * (yc - lo[1]);
                let c = ceil_div(num - HALF * den, SUBPIXEL * den);
                c0 = c0.min(c);
                c1 = c1.max(c);
            }
            let c0 = c0.max(0);
            let c1 = c1.min(self.width as i64);
            if c0 >= c1 {
                continue;
            }
            let row = self.height - 1 - j as usize;
            let start = (row * self.width + c0 as usize) * 3;
            let end = (row * self.width + c1 as usize) * 3;
            for px in self.data[start..end].chunks_exact_mut(3) {
                px.copy_from_slice(&color);
            }
        }
    }

    /// Blends white over pixel (col, row) with coverage `alpha` / 255 (the score text, §7.4).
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
pub fn write_png(path: &std::path::Path, width: usize, height: usize, rgb: &[u8]) -> std::io::Result<()> {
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
        png::ColorType::Rgba => buf[..w * h * 4].chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect(),
        other => return Err(std::io::Error::other(format!("unsupported PNG colour type {other:?}"))),
    };
    Ok(Canvas { width: w, height: h, data })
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
        c.fill_convex(&[s(0.5, 0.5), s(2.5, 0.5), s(2.5, 2.5), s(0.5, 2.5)], [9, 9, 9]);
        let covered: Vec<(usize, usize)> = (0..4)
            .flat_map(|r| (0..4).map(move |col| (col, r)))
            .filter(|&(col, r)| c.data[(r * 4 + col) * 3] == 9)
            .collect();
        // y-up rows 0 and 1 are image rows 3 and 2; columns 0 and 1.
        assert_eq!(covered, vec![(0, 2), (1, 2), (0, 3), (1, 3)]);
    }
}
