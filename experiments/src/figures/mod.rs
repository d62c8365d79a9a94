//! The paper's figures (Figure "competition_combined", panels A–D; docs/protocol.md#figures) plus
//! the tournament's win-matrix heatmap and ratings chart (also the parts of `harness compare`'s
//! leaderboard), drawn with plotters into PNG and SVG.
//!
//! This is the one implementation of the figures: `report`, `tournament` and `reproduce` all call
//! it, so what a quick run shows is what the paper-scale run will show.
//!
//! [`drawing`] holds what they and the race GIF share (the font, the `Figure` trait and its
//! writer, labels); [`stages`], [`matrix`] and [`intervals`] are the figure kinds.

pub mod drawing;
pub mod intervals;
pub mod matrix;
pub mod stages;

pub(crate) use drawing::FONT;
pub use drawing::{
    Figure, Label, PALETTE, Rgb, annotate, ensure_font, save, short_label, write_png,
};
pub use intervals::IntervalsFigure;
pub use matrix::WinMatrixFigure;
pub use stages::{CombinedFigure, Level, StageFigure, StagePanel, StageSummary, summarize};

#[cfg(test)]
mod tests {
    use super::matrix::{diverging, ink_on};
    use super::*;
    use plotters::prelude::{BLACK, RGBColor, WHITE};
    use std::collections::BTreeMap;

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
