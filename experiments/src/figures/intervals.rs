//! Estimates with CIs as horizontal error bars (a tournament's ratings, the leaderboard's win
//! ratios).

use super::drawing::{
    FONT, Figure, PALETTE, centered, label_area, local, min_max, pe, right_aligned, short_label,
};
use super::matrix::MATRIX_X_LABELS;
use crate::stats::Estimate;
use anyhow::{Result, ensure};
use plotters::coord::Shift;
use plotters::prelude::*;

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
        let (w, h) = area.dim_in_pixel();
        // The same caption, margin and x-label area as the win matrix, so that beside it (the
        // leaderboard) the rows of both line up.
        let note_font = (FONT, 13).into_font().color(&RGBColor(80, 80, 80));
        let note = self.note.as_deref().map(|n| {
            wrap(n, |line| {
                area.estimate_text_size(line, &note_font)
                    .map_or(true, |(lw, _)| lw + 40 <= w)
            })
        });
        let foot_h = note
            .as_ref()
            .map_or(0, |lines| 30 + 16 * (lines.len() as u32 - 1));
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
        for (i, line) in note.iter().flatten().enumerate() {
            foot.draw(&Text::new(
                line.clone(),
                (20, 4 + 16 * i as i32),
                note_font.clone(),
            ))
            .map_err(pe)?;
        }
        Ok(())
    }
}

/// `text` in lines broken at spaces, each line as long as `fits` allows (a word longer than a line
/// has a line of its own).
fn wrap(text: &str, fits: impl Fn(&str) -> bool) -> Vec<String> {
    let mut lines: Vec<String> = vec![String::new()];
    for word in text.split(' ') {
        let line = lines.last_mut().expect("one line at least");
        let longer = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if line.is_empty() || fits(&longer) {
            *line = longer;
        } else {
            lines.push(word.to_string());
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::wrap;

    #[test]
    fn a_footnote_wraps_at_spaces_within_its_width() {
        let within = |n: usize| move |l: &str| l.len() <= n;
        assert_eq!(wrap("short note", within(100)), ["short note"]);
        let text = "word ".repeat(40);
        let lines = wrap(text.trim_end(), within(54));
        assert!(
            lines.len() > 1 && lines.iter().all(|l| l.len() <= 54),
            "{lines:?}"
        );
        assert_eq!(lines.join(" "), text.trim_end());
        assert_eq!(wrap("a enormous b", within(3)), ["a", "enormous", "b"]);
    }
}
