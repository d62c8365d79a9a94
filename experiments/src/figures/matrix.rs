//! The tournament's pairwise win matrix as a heatmap.

use super::drawing::{FONT, Figure, centered, label_area, local, pe, right_aligned, short_label};
use anyhow::{Result, ensure};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Pixels under the win matrix (and a chart beside it) for the column labels and axis text.
pub(crate) const MATRIX_X_LABELS: u32 = 56;

/// Pairwise win matrix: `ratio[i][j]` = row agent i's win ratio against column agent j (draws ½),
/// None where they did not meet (and on the diagonal).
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

/// Diverging blue (0) – white (0.5) – red (1) scale.
pub(crate) fn diverging(v: f64) -> RGBColor {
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
pub(crate) fn ink_on(fill: RGBColor) -> (RGBColor, RGBColor) {
    let luma = 0.299 * fill.0 as f64 + 0.587 * fill.1 as f64 + 0.114 * fill.2 as f64;
    if luma < 140.0 {
        (WHITE, RGBColor(235, 235, 235))
    } else {
        (BLACK, RGBColor(50, 50, 50))
    }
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
