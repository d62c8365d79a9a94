//! Panels A–D and the combined figure: a value per (method, training stage, seed), summarised over
//! the seeds (docs/protocol.md#figures).

use super::drawing::{FONT, Figure, PALETTE, local, min_max, pe, short_label, tick};
use crate::stats::{self, Estimate, Scores};
use anyhow::{Result, ensure};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::collections::BTreeMap;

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
