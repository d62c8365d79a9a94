//! What every figure and the race GIF share: the embedded font, the palette, the `Figure` trait
//! and its PNG + SVG writer, labels drawn onto an image, and the small text helpers (ticks, short
//! labels, anchored text styles).
//!
//! Text is rendered from an embedded DejaVu Sans (assets/, Bitstream Vera licence) registered with
//! plotters' ab_glyph backend, so figures never depend on the machine's fontconfig. Every file is
//! rendered in memory and written atomically (temp file + rename).

use anyhow::{Context, Result, anyhow, ensure};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

pub(crate) const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static FONT_ONCE: Once = Once::new();

/// Registers the embedded font once per process (plotters keeps a global font table).
pub fn ensure_font() {
    FONT_ONCE.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
            .map_err(|_| ())
            .expect("embedded DejaVuSans.ttf is a valid TrueType font");
        plotters::style::register_font(FONT, FontStyle::Bold, FONT_BYTES)
            .map_err(|_| ())
            .expect("embedded DejaVuSans.ttf is a valid TrueType font");
    });
}

/// Colour-blind-safe palette (Okabe–Ito), assigned to methods in the order they are given.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(240, 228, 66),
];

pub(crate) fn pe<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

/// Something drawable at a fixed size into any plotters backend.
pub trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Renders `fig` to `base.png` and `base.svg` (atomically); returns both paths.
pub fn save<F: Figure>(fig: &F, base: &Path) -> Result<[PathBuf; 2]> {
    ensure_font();
    let (w, h) = fig.size();
    let png_path = base.with_extension("png");
    let svg_path = base.with_extension("svg");
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        fig.draw(&root)?;
        root.present().map_err(pe)?;
    }
    write_png(
        &Rgb {
            width: w as usize,
            height: h as usize,
            data: rgb,
        },
        &png_path,
    )?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        fig.draw(&root)?;
        root.present().map_err(pe)?;
    }
    foundation::files::write_atomic(&svg_path, svg.as_bytes())?;
    Ok([png_path, svg_path])
}

/// An RGB image in memory, row-major, 3 bytes a pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Rgb {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

/// A text (with an optional colour swatch before it) drawn onto an [`Rgb`] by [`annotate`]; (x, y)
/// is the text's top-left corner in the output image.
pub struct Label {
    pub x: i32,
    pub y: i32,
    pub text: String,
    pub size: u32,
    pub ink: [u8; 3],
    pub swatch: Option<[u8; 3]>,
}

/// `img` placed `left` pixels right and `top` pixels down in a larger image of `extra_w × extra_h`
/// more pixels filled with `background`, with `labels` drawn on it (legends, row names, counters).
pub fn annotate(
    img: &Rgb,
    (left, top): (usize, usize),
    (extra_w, extra_h): (usize, usize),
    background: [u8; 3],
    labels: &[Label],
) -> Result<Rgb> {
    ensure_font();
    let (w, h) = (img.width + extra_w, img.height + extra_h);
    ensure!(
        left <= extra_w && top <= extra_h,
        "annotate: the offset must lie inside the margin"
    );
    let mut data = background.repeat(w * h);
    for y in 0..img.height {
        let src = &img.data[y * img.width * 3..(y + 1) * img.width * 3];
        let at = ((y + top) * w + left) * 3;
        data[at..at + img.width * 3].copy_from_slice(src);
    }
    {
        let root = BitMapBackend::with_buffer(&mut data, (w as u32, h as u32)).into_drawing_area();
        for l in labels {
            let mut x = l.x;
            if let Some(c) = l.swatch {
                let s = l.size as i32;
                root.draw(&Rectangle::new(
                    [(x, l.y + 1), (x + s - 2, l.y + s - 1)],
                    RGBColor(c[0], c[1], c[2]).filled(),
                ))
                .map_err(pe)?;
                x += s + 4;
            }
            let [r, g, b] = l.ink;
            root.draw(&Text::new(
                l.text.clone(),
                (x, l.y),
                (FONT, l.size).into_font().color(&RGBColor(r, g, b)),
            ))
            .map_err(pe)?;
        }
        root.present().map_err(pe)?;
    }
    Ok(Rgb {
        width: w,
        height: h,
        data,
    })
}

/// Writes `img` as a PNG, atomically.
pub fn write_png(img: &Rgb, path: &Path) -> Result<()> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, img.width as u32, img.height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().context("encoding PNG")?;
        wr.write_image_data(&img.data).context("encoding PNG")?;
    }
    foundation::files::write_atomic(path, &bytes)
}

// ---------------------------------------------------------------------------------------------
// Panels A–D: a value per (method, training stage, seed)

/// Tick text without spurious decimals ("500", "0.25").
pub(crate) fn tick(v: f64) -> String {
    if v.abs() >= 10.0 || v == v.round() {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

pub(crate) fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

/// Shortens a long agent spec for an axis label.
pub fn short_label(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        let head: String = s.chars().take(max.saturating_sub(1)).collect();
        format!("{head}…")
    }
}

/// Pixels for row labels of at most `max` characters at 15 pt, with room for an axis text.
pub(crate) fn label_area(labels: &[String], max: usize) -> u32 {
    let widest = labels
        .iter()
        .map(|l| short_label(l, max).chars().count())
        .max()
        .unwrap_or(0) as u32;
    (widest * 9 + 50).clamp(120, 340)
}
/// A chart's backend coordinate in `area`'s own coordinates (they differ when the figure is drawn
/// into part of a larger one, as the leaderboard draws its two halves).
pub(crate) fn local<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: (i32, i32),
) -> (i32, i32) {
    let b = area.get_base_pixel();
    (c.0 - b.0, c.1 - b.1)
}

pub(crate) fn centered(size: u32, color: RGBColor) -> TextStyle<'static> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    (FONT, size)
        .into_font()
        .color(&color)
        .pos(Pos::new(HPos::Center, VPos::Center))
}

pub(crate) fn right_aligned(size: u32) -> TextStyle<'static> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    (FONT, size)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Right, VPos::Center))
}
