//! The HUD score text (docs/env.md#score-text): "%04i" of the running reward, drawn with per-cell
//! glyph coverage sampled from the original's DejaVu Sans rendering (`font_table.rs`). The original
//! alpha-blends a 36 pt TrueType label; any glyph the golden frames never showed at a position
//! falls back to the same character at another position, then to a plain 3×5 pattern of the same
//! footprint.

use super::font_table::{GLYPHS, NEG_GLYPHS};
use super::raster::Canvas;

/// First image row and column of the score cells (rows 88–92, columns 2–13 in every golden frame).
const TOP_ROW: usize = 88;
const LEFT_COL: usize = 2;
const CELL_W: usize = 3;

/// 3×5 fallback digits (full coverage where lit).
fn plain(ch: char) -> [[u8; 3]; 5] {
    let rows: [&str; 5] = match ch {
        '0' => ["###", "#.#", "#.#", "#.#", "###"],
        '1' => [".#.", "##.", ".#.", ".#.", "###"],
        '2' => ["###", "..#", "###", "#..", "###"],
        '3' => ["###", "..#", ".##", "..#", "###"],
        '4' => ["#.#", "#.#", "###", "..#", "..#"],
        '5' => ["###", "#..", "###", "..#", "###"],
        '6' => ["###", "#..", "###", "#.#", "###"],
        '7' => ["###", "..#", ".#.", ".#.", ".#."],
        '8' => ["###", "#.#", "###", "#.#", "###"],
        '9' => ["###", "#.#", "###", "..#", "###"],
        '-' => ["...", "...", "###", "...", "..."],
        _ => ["...", "...", "...", "...", "..."],
    };
    let mut g = [[0u8; 3]; 5];
    for (r, row) in rows.iter().enumerate() {
        for (c, b) in row.bytes().enumerate() {
            g[r][c] = if b == b'#' { 255 } else { 0 };
        }
    }
    g
}

fn glyph(neg: bool, pos: usize, ch: char) -> [[u8; 3]; 5] {
    let find = |table: &[(usize, char, [[u8; 3]; 5])], any_pos: bool| {
        table
            .iter()
            .find(|(p, c, _)| *c == ch && (any_pos || *p == pos))
            .map(|g| g.2)
    };
    let primary = if neg { NEG_GLYPHS } else { GLYPHS };
    find(primary, false)
        .or_else(|| find(GLYPHS, false))
        .or_else(|| find(GLYPHS, true))
        .unwrap_or_else(|| plain(ch))
}

/// gym's `"%04i" % reward`: truncation toward zero, zero-padded to width 4 (sign included).
pub fn score_text(reward: f64) -> String {
    let v = reward.trunc() as i64;
    format!("{v:04}")
}

/// Draws the score text into a 96×96 observation.
pub fn draw_score(canvas: &mut Canvas, text: &str) {
    let neg = text.starts_with('-');
    for (pos, ch) in text.chars().enumerate() {
        let g = glyph(neg, pos, ch);
        for (r, row) in g.iter().enumerate() {
            for (c, &a) in row.iter().enumerate() {
                canvas.blend_white(LEFT_COL + CELL_W * pos + c, TOP_ROW + r, a);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn score_text_matches_python_format() {
        assert_eq!(score_text(3.3557), "0003");
        assert_eq!(score_text(-1.5), "-001");
        assert_eq!(score_text(-0.5), "0000");
        assert_eq!(score_text(912.0), "0912");
        assert_eq!(score_text(-123.0), "-123");
    }
}
