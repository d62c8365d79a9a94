//! The paper's figures (Figure "competition_combined", panels A–D; docs/protocol.md#figures) plus
//! the tournament's win-matrix heatmap and ratings chart (also the parts of `harness compare`'s
//! leaderboard), drawn with plotters into PNG and SVG.
//!
//! This is the one implementation of the figures: `report`, `tournament` and `reproduce` all call
//! it, so what a quick run shows is what the paper-scale run will show.
//!
//! Text is rendered from an embedded DejaVu Sans (assets/, Bitstream Vera licence) registered with
//! plotters' ab_glyph backend, so figures never depend on the machine's fontconfig. Every file is
//! rendered in memory and written atomically (temp file + rename).

use crate::stats::{self, Estimate, Scores};
use anyhow::{Context, Result, anyhow, ensure};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Once;

pub(crate) const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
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

fn pe<E: std::fmt::Display>(e: E) -> anyhow::Error {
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
// ---------------------------------------------------------------------------------------------

/// One panel's raw data: per method (in legend order), per stage (training races), one value per
/// seed.
#[derive(Debug, Clone, PartialEq)]
pub struct StagePanel {
    /// "A".."D" (or any tag), printed in the title.
    pub tag: String,
    pub title: String,
    pub y_label: String,
    pub x_label: String,
    /// Fixed y range, e.g. [0, 1] for win ratios; None fits the data.
    pub y_range: Option<(f64, f64)>,
    /// A dashed horizontal reference line (0.5 for win ratios).
    pub reference: Option<f64>,
    /// Dashed levels of the scripted references (`racer`, `random`): what they score or win on
    /// the same tracks, the mean over seeds (docs/protocol.md#figures).
    pub levels: Vec<(String, Level)>,
    pub series: Vec<(String, BTreeMap<u64, Vec<f64>>)>,
    /// Methods in colour order, shared by all panels of a figure so a method keeps its colour;
    /// empty = by series position.
    pub palette: Vec<String>,
}

/// A reference's dashed level in a stage panel.
#[derive(Debug, Clone, PartialEq)]
pub enum Level {
    /// One value for every stage (a score, which does not depend on the methods).
    Flat(f64),
    /// One value per stage (a win ratio against that stage's checkpoints).
    PerStage(BTreeMap<u64, f64>),
}

impl Level {
    fn values(&self) -> Vec<f64> {
        match self {
            Level::Flat(y) => vec![*y],
            Level::PerStage(m) => m.values().copied().collect(),
        }
    }

    /// The lowest and highest y of the line's last segment, which its label must clear.
    fn tail(&self) -> (f64, f64) {
        match self {
            Level::Flat(y) => (*y, *y),
            Level::PerStage(m) => {
                let mut back = m.values().rev().copied();
                let last = back.next().unwrap_or(0.0);
                let prev = back.next().unwrap_or(last);
                (last.min(prev), last.max(prev))
            }
        }
    }

    /// The line to draw between the x limits, and its right end (where its label goes).
    fn line(&self, x0: f64, x1: f64) -> (Vec<(f64, f64)>, (f64, f64)) {
        match self {
            Level::Flat(y) => (vec![(x0, *y), (x1, *y)], (x1, *y)),
            Level::PerStage(m) => {
                let pts: Vec<(f64, f64)> = m.iter().map(|(&s, &y)| (s as f64, y)).collect();
                let end = pts.last().copied().unwrap_or((x1, 0.0));
                (pts, end)
            }
        }
    }
}

impl StagePanel {
    fn color(&self, series: usize) -> RGBColor {
        let m = &self.series[series].0;
        let i = self.palette.iter().position(|p| p == m).unwrap_or(series);
        PALETTE[i % PALETTE.len()]
    }
}

/// Mean and IQM over seeds with 95 % stratified-bootstrap CIs (docs/protocol.md#figures).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StageSummary {
    pub method: String,
    pub stage: u64,
    pub seeds: usize,
    pub mean: Estimate,
    pub iqm: Estimate,
}

/// Summaries of every (method, stage) of a panel, in legend then stage order. `seed` seeds the
/// bootstrap (each cell gets its own stream derived from it and the cell's position).
pub fn summarize(panel: &StagePanel, reps: usize, seed: u64) -> Result<Vec<StageSummary>> {
    let mut out = Vec::new();
    for (mi, (method, stages)) in panel.series.iter().enumerate() {
        for (&stage, vals) in stages {
            ensure!(
                !vals.is_empty(),
                "panel {}: {method} has no value at stage {stage}",
                panel.tag
            );
            let s = Scores::single_task(vals.clone())?;
            let cell_seed = foundation::seeds::stage_cell_bootstrap(seed, mi as u64, stage);
            let est = stats::aggregate_estimates(&s, reps, cell_seed)?;
            out.push(StageSummary {
                method: method.clone(),
                stage,
                seeds: vals.len(),
                iqm: est[0].1,
                mean: est[1].1,
            });
        }
    }
    Ok(out)
}

/// One panel with its summaries and the run's preset name (printed in the title).
pub struct StageFigure<'a> {
    pub panel: &'a StagePanel,
    pub summary: &'a [StageSummary],
    pub preset: &'a str,
}

impl Figure for StageFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 600)
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()> {
        draw_stage_panel(area, self.panel, self.summary, self.preset)
    }
}

/// Panels A–D side by side (2 × 2): the paper's Figure "competition_combined".
pub struct CombinedFigure<'a> {
    pub panels: Vec<(&'a StagePanel, &'a [StageSummary])>,
    pub preset: &'a str,
}

impl Figure for CombinedFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1600, 1150)
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()> {
        let (top, body) = area.split_vertically(50);
        top.draw(&Text::new(
            format!("competition_combined — preset {}", self.preset),
            (20, 12),
            (FONT, 26).into_font().style(FontStyle::Bold),
        ))
        .map_err(pe)?;
        if let Some(note) = preset_note(self.preset) {
            top.draw(&Text::new(note, (560, 18), (FONT, 17).into_font()))
                .map_err(pe)?;
        }
        let cells = body.split_evenly((2, 2));
        for (cell, (panel, summary)) in cells.iter().zip(&self.panels) {
            draw_stage_panel(cell, panel, summary, self.preset)?;
        }
        Ok(())
    }
}

/// What a preset's figure can and cannot show, where a reader might take it for a result.
fn preset_note(preset: &str) -> Option<&'static str> {
    (preset == "smoke").then_some(
        "smoke checks the pipeline, not learning: 2 training races, so the methods drive alike",
    )
}

fn draw_stage_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &StagePanel,
    summary: &[StageSummary],
    preset: &str,
) -> Result<()> {
    ensure!(
        !summary.is_empty(),
        "panel {} has no data to plot",
        panel.tag
    );
    let StageAxes {
        x0,
        x1,
        pad,
        y0,
        y1,
        n_stages,
    } = StageAxes::of(panel, summary);
    let (w, _) = area.dim_in_pixel();
    let (plot, legend) = area.split_horizontally(w.saturating_sub(170));
    let mut chart = ChartBuilder::on(&plot)
        .caption(
            format!("{}  {}  [{}]", panel.tag, panel.title, preset),
            (FONT, 22).into_font(),
        )
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), y0..y1)
        .map_err(pe)?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        // Stages are whole race counts: one tick per stage at most, never a repeated rounded label.
        .x_labels(n_stages.clamp(2, 12))
        .x_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-6 {
                format!("{v:.0}")
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|v| tick(*v))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(222, 222, 222))
        .draw()
        .map_err(pe)?;
    if let Some(r) = panel.reference {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0 - pad, r), (x1 + pad, r)],
                6,
                4,
                RGBColor(90, 90, 90).stroke_width(1),
            ))
            .map_err(pe)?;
    }
    for (li, (_, level)) in panel.levels.iter().enumerate() {
        let ink = level_ink(li);
        let (line, _) = level.line(x0 - pad, x1 + pad);
        chart
            .draw_series(DashedLineSeries::new(
                line.clone(),
                10,
                5,
                ink.stroke_width(2),
            ))
            .map_err(pe)?;
        if matches!(level, Level::PerStage(_)) {
            chart
                .draw_series(line.iter().map(|&p| Cross::new(p, 4, ink.stroke_width(2))))
                .map_err(pe)?;
        }
    }
    let drawn = draw_methods(&mut chart, panel, summary)?;
    // The levels' labels last, so no band covers them.
    for (li, (agent, level)) in panel.levels.iter().enumerate() {
        let ink = level_ink(li);
        use plotters::style::text_anchor::{HPos, Pos, VPos};
        let (_, (x, y)) = level.line(x0 - pad, x1 + pad);
        // At the right end (the last stage, where trained curves have left the start), on the
        // side of the line away from the panel's middle, unless that side has no room, and clear
        // of the line's last segment.
        let room = 0.05 * (y1 - y0);
        let above = if y > (y0 + y1) / 2.0 {
            y1 - y > room
        } else {
            y - y0 < room
        };
        let (lo, hi) = level.tail();
        let at = local(
            &plot,
            chart.backend_coord(&(x, if above { hi } else { lo })),
        );
        let (dy, v) = if above {
            (-4, VPos::Bottom)
        } else {
            (4, VPos::Top)
        };
        plot.draw(&Text::new(
            format!("{agent} {}", tick(y)),
            (at.0 - 6, at.1 + dy),
            (FONT, 14)
                .into_font()
                .color(&ink)
                .pos(Pos::new(HPos::Right, v)),
        ))
        .map_err(pe)?;
    }
    let seeds = summary.iter().map(|r| r.seeds).max().unwrap_or(0);
    draw_stage_legend(&legend, panel, &drawn, seeds)
}

/// A stage panel's axes: the stages' x range with its padding, the y range, and the number of
/// distinct stages (at most one x tick each).
struct StageAxes {
    x0: f64,
    x1: f64,
    pad: f64,
    y0: f64,
    y1: f64,
    n_stages: usize,
}

impl StageAxes {
    fn of(panel: &StagePanel, summary: &[StageSummary]) -> Self {
        let xs: Vec<f64> = summary.iter().map(|s| s.stage as f64).collect();
        let n_stages = xs
            .iter()
            .map(|x| x.to_bits())
            .collect::<std::collections::BTreeSet<_>>()
            .len();
        let (mut x0, mut x1) = min_max(&xs);
        if x1 - x0 < 1e-9 {
            x0 -= 1.0;
            x1 += 1.0;
        }
        let pad = (x1 - x0) * 0.03;
        let (y0, y1) = match panel.y_range {
            Some(r) => r,
            None => {
                let ys: Vec<f64> = summary
                    .iter()
                    .flat_map(|s| [s.mean.ci[0], s.mean.ci[1], s.iqm.point, s.mean.point])
                    .chain(panel.reference)
                    .chain(panel.levels.iter().flat_map(|l| l.1.values()))
                    .collect();
                let (lo, hi) = min_max(&ys);
                let m = ((hi - lo) * 0.08).max(1e-6);
                (lo - m, hi + m)
            }
        };
        StageAxes {
            x0,
            x1,
            pad,
            y0,
            y1,
            n_stages,
        }
    }
}

/// Each method's CI band, mean line and IQM markers; returns the methods drawn with their colours.
fn draw_methods<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    panel: &StagePanel,
    summary: &[StageSummary],
) -> Result<Vec<(String, RGBColor)>> {
    let mut drawn = Vec::new();
    for (mi, (method, _)) in panel.series.iter().enumerate() {
        let color = panel.color(mi);
        let rows: Vec<&StageSummary> = summary.iter().filter(|s| &s.method == method).collect();
        if rows.is_empty() {
            continue;
        }
        // CI band: upper bound forwards, lower bound backwards.
        let mut band: Vec<(f64, f64)> = rows
            .iter()
            .map(|s| (s.stage as f64, s.mean.ci[1]))
            .collect();
        band.extend(rows.iter().rev().map(|s| (s.stage as f64, s.mean.ci[0])));
        chart
            .draw_series(std::iter::once(Polygon::new(
                band,
                color.mix(0.18).filled(),
            )))
            .map_err(pe)?;
        let line: Vec<(f64, f64)> = rows
            .iter()
            .map(|s| (s.stage as f64, s.mean.point))
            .collect();
        chart
            .draw_series(LineSeries::new(line.clone(), color.stroke_width(3)))
            .map_err(pe)?;
        drawn.push((method.clone(), color));
        chart
            .draw_series(line.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(pe)?;
        chart
            .draw_series(rows.iter().map(|s| {
                TriangleMarker::new((s.stage as f64, s.iqm.point), 7, color.stroke_width(2))
            }))
            .map_err(pe)?;
    }
    Ok(drawn)
}

/// A stage panel's legend, beside the plot so it never hides data: the methods, the line, band and
/// marker conventions, and the reference levels.
fn draw_stage_legend<DB: DrawingBackend>(
    legend: &DrawingArea<DB, Shift>,
    panel: &StagePanel,
    drawn: &[(String, RGBColor)],
    seeds: usize,
) -> Result<()> {
    let text = (FONT, 15).into_font();
    let say = |s: &str, at: (i32, i32)| legend.draw(&Text::new(s, at, text.clone())).map_err(pe);
    let stroke = |from: i32, to: i32, y: i32, style: ShapeStyle| {
        legend
            .draw(&PathElement::new(vec![(from, y), (to, y)], style))
            .map_err(pe)
    };
    let mut y = 70;
    for (method, color) in drawn {
        legend
            .draw(&Rectangle::new(
                [(4, y - 7), (30, y + 7)],
                color.mix(0.18).filled(),
            ))
            .map_err(pe)?;
        stroke(4, 30, y, color.stroke_width(3))?;
        say(&short_label(method, 16), (38, y - 8))?;
        y += 26;
    }
    y += 6;
    say("line: mean", (4, y - 8))?;
    say("band: 95% CI", (4, y + 14))?;
    say(&format!("  over {seeds} seed(s)"), (4, y + 34))?;
    legend
        .draw(&TriangleMarker::new((14, y + 66), 7, BLACK.stroke_width(2)))
        .map_err(pe)?;
    say("IQM", (30, y + 58))?;
    let mut y = y + 92;
    for (li, (agent, _)) in panel.levels.iter().enumerate() {
        let ink = level_ink(li);
        stroke(4, 12, y, ink.stroke_width(2))?;
        stroke(18, 26, y, ink.stroke_width(2))?;
        say(&short_label(agent, 14), (32, y - 8))?;
        y += 24;
    }
    if let Some((_, level)) = panel.levels.first() {
        let note = match level {
            Level::Flat(_) => "  same tracks",
            Level::PerStage(_) => "  vs the methods",
        };
        say(note, (4, y - 8))?;
    }
    Ok(())
}

/// The ink of the `i`-th reference level: dark, then light grey.
fn level_ink(i: usize) -> RGBColor {
    [RGBColor(70, 70, 70), RGBColor(150, 150, 150)][i % 2]
}

/// Tick text without spurious decimals ("500", "0.25").
fn tick(v: f64) -> String {
    if v.abs() >= 10.0 || v == v.round() {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

// ---------------------------------------------------------------------------------------------
// Tournament figures
// ---------------------------------------------------------------------------------------------

/// Shortens a long agent spec for an axis label.
pub fn short_label(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        let head: String = s.chars().take(max.saturating_sub(1)).collect();
        format!("{head}…")
    }
}

/// Pairwise win matrix: `ratio[i][j]` = row agent i's win ratio against column agent j (draws ½),
/// None where they did not meet (and on the diagonal).
/// Pixels under the win matrix (and a chart beside it) for the column labels and axis text.
const MATRIX_X_LABELS: u32 = 56;

pub struct WinMatrixFigure<'a> {
    pub labels: &'a [String],
    pub ratio: &'a [Vec<Option<f64>>],
    pub races: &'a [Vec<usize>],
    pub title: String,
}

impl WinMatrixFigure<'_> {
    /// The row labels' width: they are right-aligned against the grid, the axis description
    /// just left of them.
    fn label_area(&self) -> u32 {
        label_area(self.labels, 32)
    }
}

/// Pixels for row labels of at most `max` characters at 15 pt, with room for an axis text.
fn label_area(labels: &[String], max: usize) -> u32 {
    let widest = labels
        .iter()
        .map(|l| short_label(l, max).chars().count())
        .max()
        .unwrap_or(0) as u32;
    (widest * 9 + 50).clamp(120, 340)
}

/// Diverging blue (0) – white (0.5) – red (1) scale.
fn diverging(v: f64) -> RGBColor {
    let v = v.clamp(0.0, 1.0);
    let (lo, mid, hi) = (
        (33.0, 102.0, 172.0),
        (247.0, 247.0, 247.0),
        (178.0, 24.0, 43.0),
    );
    let (a, b, t) = if v < 0.5 {
        (lo, mid, v / 0.5)
    } else {
        (mid, hi, (v - 0.5) / 0.5)
    };
    let l = |x: f64, y: f64| (x + (y - x) * t).round() as u8;
    RGBColor(l(a.0, b.0), l(a.1, b.1), l(a.2, b.2))
}

/// Text colour that reads on `fill`: white on dark cells, black on light ones (by luma).
fn ink_on(fill: RGBColor) -> (RGBColor, RGBColor) {
    let luma = 0.299 * fill.0 as f64 + 0.587 * fill.1 as f64 + 0.114 * fill.2 as f64;
    if luma < 140.0 {
        (WHITE, RGBColor(235, 235, 235))
    } else {
        (BLACK, RGBColor(50, 50, 50))
    }
}

/// A chart's backend coordinate in `area`'s own coordinates (they differ when the figure is drawn
/// into part of a larger one, as the leaderboard draws its two halves).
fn local<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, c: (i32, i32)) -> (i32, i32) {
    let b = area.get_base_pixel();
    (c.0 - b.0, c.1 - b.1)
}

fn centered(size: u32, color: RGBColor) -> TextStyle<'static> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    (FONT, size)
        .into_font()
        .color(&color)
        .pos(Pos::new(HPos::Center, VPos::Center))
}

fn right_aligned(size: u32) -> TextStyle<'static> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    (FONT, size)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Right, VPos::Center))
}

impl Figure for WinMatrixFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let k = self.labels.len() as u32;
        let side = (k * 120).clamp(360, 1400);
        (side + self.label_area() + 170, side + 170)
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()> {
        let k = self.labels.len();
        ensure!(k > 0, "the win matrix has no agents");
        ensure!(self.ratio.len() == k, "the win matrix needs {k} rows");
        let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 - 110);
        let labels: Vec<String> = self.labels.iter().map(|l| short_label(l, 32)).collect();
        let col_labels: Vec<String> = self.labels.iter().map(|l| short_label(l, 15)).collect();
        let kf = k as f64;
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, (FONT, 22).into_font())
            .margin(16)
            .x_label_area_size(MATRIX_X_LABELS)
            .y_label_area_size(self.label_area())
            .build_cartesian_2d(0f64..kf, 0f64..kf)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(0)
            .y_labels(0)
            .x_desc("opponent (column)")
            .y_desc("agent (row): win ratio against the column, draws count 1/2")
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(pe)?;
        for i in 0..k {
            // Row 0 at the top.
            let y = kf - 1.0 - i as f64;
            let at = local(&main, chart.backend_coord(&(0.0, y + 0.5)));
            main.draw(&Text::new(
                labels[i].clone(),
                (at.0 - 10, at.1),
                right_aligned(15),
            ))
            .map_err(pe)?;
            for j in 0..k {
                let x = j as f64;
                let (fill, text) = match self.ratio[i].get(j).copied().flatten() {
                    Some(v) => (diverging(v), format!("{v:.2}")),
                    None => (
                        RGBColor(225, 225, 225),
                        if i == j { "—".into() } else { "n/a".into() },
                    ),
                };
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x, y), (x + 1.0, y + 1.0)],
                        fill.filled(),
                    )))
                    .map_err(pe)?;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x, y), (x + 1.0, y + 1.0)],
                        WHITE.stroke_width(2),
                    )))
                    .map_err(pe)?;
                let c = local(&main, chart.backend_coord(&(x + 0.5, y + 0.5)));
                let (ink, faint) = ink_on(fill);
                main.draw(&Text::new(text, (c.0, c.1 - 6), centered(20, ink)))
                    .map_err(pe)?;
                let n = self
                    .races
                    .get(i)
                    .and_then(|r| r.get(j))
                    .copied()
                    .unwrap_or(0);
                if n > 0 {
                    main.draw(&Text::new(
                        format!("n = {n}"),
                        (c.0, c.1 + 16),
                        centered(13, faint),
                    ))
                    .map_err(pe)?;
                }
            }
        }
        for j in 0..k {
            let c = local(&main, chart.backend_coord(&(j as f64 + 0.5, 0.0)));
            main.draw(&Text::new(
                col_labels[j].clone(),
                (c.0, c.1 + 16),
                centered(15, BLACK),
            ))
            .map_err(pe)?;
        }
        // Colour bar: 0 (blue, always loses) to 1 (red, always wins).
        let (bw, bh) = bar.dim_in_pixel();
        let (top, bottom) = (70i32, bh as i32 - 90);
        let x0 = 10i32;
        for py in top..bottom {
            let v = 1.0 - (py - top) as f64 / (bottom - top) as f64;
            bar.draw(&Rectangle::new(
                [(x0, py), (x0 + 22, py + 1)],
                diverging(v).filled(),
            ))
            .map_err(pe)?;
        }
        bar.draw(&Rectangle::new(
            [(x0, top), (x0 + 22, bottom)],
            BLACK.stroke_width(1),
        ))
        .map_err(pe)?;
        for (v, label) in [(1.0, "1.0"), (0.5, "0.5"), (0.0, "0.0")] {
            let py = top + ((1.0 - v) * (bottom - top) as f64) as i32;
            bar.draw(&Text::new(label, (x0 + 30, py - 7), (FONT, 14).into_font()))
                .map_err(pe)?;
        }
        let _ = bw;
        Ok(())
    }
}

/// Estimates with 95 % CIs as horizontal error bars, best at the top: a tournament's ratings, the
/// leaderboard's win ratios.
pub struct IntervalsFigure<'a> {
    pub labels: &'a [String],
    pub estimates: &'a [Estimate],
    pub title: String,
    /// The x axis' description.
    pub x_desc: String,
    /// A dashed vertical line (the mean rating 1000, a win ratio of 0.5), always in view.
    pub reference: f64,
    /// The least margin left and right of the data, in x units.
    pub min_margin: f64,
    /// Decimals of the axis labels and the printed values.
    pub decimals: usize,
    /// A footnote under the chart (e.g. that clean sweeps are rated by the prior alone).
    pub note: Option<String>,
}

impl IntervalsFigure<'_> {
    /// A tournament's Bradley–Terry ratings.
    pub fn ratings<'a>(
        labels: &'a [String],
        ratings: &'a [Estimate],
        title: String,
        note: Option<String>,
    ) -> IntervalsFigure<'a> {
        IntervalsFigure {
            labels,
            estimates: ratings,
            title,
            x_desc: "Bradley–Terry rating (Elo scale, mean 1000; 1 virtual draw per pair), 95% bootstrap CI over races".into(),
            reference: 1000.0,
            min_margin: 20.0,
            decimals: 0,
            note,
        }
    }
}

impl Figure for IntervalsFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (
            740 + label_area(self.labels, 34),
            (self.labels.len() as u32 * 60 + 200).max(350),
        )
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()> {
        let k = self.labels.len();
        ensure!(
            k > 0 && k == self.estimates.len(),
            "the chart needs one estimate per agent"
        );
        // Best at the top: position k-1 is drawn highest.
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| {
            self.estimates[a]
                .point
                .total_cmp(&self.estimates[b].point)
                .then(b.cmp(&a))
        });
        let vals: Vec<f64> = self
            .estimates
            .iter()
            .flat_map(|e| [e.ci[0], e.ci[1], e.point, self.reference])
            .collect();
        let (lo, hi) = min_max(&vals);
        let m = ((hi - lo) * 0.1).max(self.min_margin);
        let kf = k as f64;
        let (_, h) = area.dim_in_pixel();
        // The same caption, margin and x-label area as the win matrix, so that beside it (the
        // leaderboard) the rows of both line up.
        let foot_h = if self.note.is_some() { 30 } else { 0 };
        let (chart_area, foot) = area.split_vertically(h.saturating_sub(foot_h));
        let mut chart = ChartBuilder::on(&chart_area)
            .caption(&self.title, (FONT, 22).into_font())
            .margin(16)
            .margin_right(30)
            .x_label_area_size(MATRIX_X_LABELS)
            .y_label_area_size(label_area(self.labels, 34))
            .build_cartesian_2d((lo - m)..(hi + m), 0f64..kf)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_label_formatter(&|v| format!("{v:.*}", self.decimals))
            .x_desc(&self.x_desc)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(pe)?;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(self.reference, 0.0), (self.reference, kf)],
                6,
                4,
                RGBColor(120, 120, 120).stroke_width(1),
            ))
            .map_err(pe)?;
        for (pos, &i) in order.iter().enumerate() {
            let e = self.estimates[i];
            let color = PALETTE[i % PALETTE.len()];
            let y = pos as f64 + 0.5;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(e.ci[0], y), (e.ci[1], y)],
                    color.stroke_width(3),
                )))
                .map_err(pe)?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (e.point, y),
                    7,
                    color.filled(),
                )))
                .map_err(pe)?;
            let at = local(area, chart.backend_coord(&(e.point, y)));
            area.draw(&Text::new(
                format!(
                    "{:.*}  [{:.*}, {:.*}]",
                    self.decimals, e.point, self.decimals, e.ci[0], self.decimals, e.ci[1]
                ),
                (at.0, at.1 - 20),
                centered(14, BLACK),
            ))
            .map_err(pe)?;
            let left = local(area, chart.backend_coord(&(lo - m, y)));
            area.draw(&Text::new(
                short_label(&self.labels[i], 34),
                (left.0 - 10, left.1),
                right_aligned(15),
            ))
            .map_err(pe)?;
        }
        if let Some(note) = &self.note {
            foot.draw(&Text::new(
                note.clone(),
                (20, 4),
                (FONT, 13).into_font().color(&RGBColor(80, 80, 80)),
            ))
            .map_err(pe)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panel() -> StagePanel {
        let mut a = BTreeMap::new();
        let mut b = BTreeMap::new();
        for (k, stage) in [0u64, 50, 100, 150, 200].iter().enumerate() {
            a.insert(
                *stage,
                (0..5)
                    .map(|s| 0.3 + 0.08 * k as f64 + 0.02 * s as f64)
                    .collect(),
            );
            b.insert(
                *stage,
                (0..5)
                    .map(|s| 0.7 - 0.08 * k as f64 + 0.03 * s as f64)
                    .collect(),
            );
        }
        StagePanel {
            tag: "A".into(),
            title: "win ratio vs training stage".into(),
            y_label: "win ratio".into(),
            x_label: "training races".into(),
            y_range: Some((0.0, 1.0)),
            reference: Some(0.5),
            levels: vec![("racer".into(), Level::Flat(0.9))],
            series: vec![("dlc".into(), a), ("individual".into(), b)],
            palette: vec![],
        }
    }

    #[test]
    fn summaries_and_files() {
        let p = panel();
        let s = summarize(&p, 2000, 1).unwrap();
        assert_eq!(s.len(), 10);
        assert!((s[0].mean.point - 0.34).abs() < 1e-12);
        assert!(
            s.iter()
                .all(|r| r.mean.ci[0] <= r.mean.point && r.mean.point <= r.mean.ci[1])
        );
        let dir = std::env::temp_dir().join(format!("mcr-fig-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let [png_p, svg_p] = save(
            &StageFigure {
                panel: &p,
                summary: &s,
                preset: "test",
            },
            &dir.join("a"),
        )
        .unwrap();
        let bytes = std::fs::read(&png_p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let svg = std::fs::read_to_string(&svg_p).unwrap();
        assert!(svg.contains("win ratio") && svg.contains("[test]"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn cell_text_reads_on_dark_and_light_cells() {
        assert_eq!(ink_on(diverging(0.0)).0, WHITE);
        assert_eq!(ink_on(diverging(1.0)).0, WHITE);
        assert_eq!(ink_on(diverging(0.5)).0, BLACK);
        assert_eq!(ink_on(RGBColor(225, 225, 225)).0, BLACK);
    }

    #[test]
    fn diverging_scale_endpoints() {
        assert_eq!(diverging(0.5), RGBColor(247, 247, 247));
        assert_eq!(diverging(0.0), RGBColor(33, 102, 172));
        assert_eq!(diverging(1.0), RGBColor(178, 24, 43));
        assert_eq!(short_label("abcdef", 4), "abc…");
    }
}
