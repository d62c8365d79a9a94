//! A run's results page, `index.html` (docs/protocol.md#results-pages): one self-contained static
//! file (styles, script and data inline; figures are the PNGs beside it), which opens from
//! `file://` with no network. Its sections are HTML fragments built by the caller (`compare`,
//! `report`); its replays (`replay.rs` files) are embedded, and `page/player.js` plays them.

use anyhow::Result;
use arena::replay::Replay;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const STYLE: &str = include_str!("page/style.css");
const PLAYER: &str = include_str!("page/player.js");

/// The replay player's markup (`page/player.js` drives it).
const PLAYER_HTML: &str = "<section id=\"replay\"><h2>Race replay: <span id=\"mcr-race-title\"></span></h2>\
    <div class=\"player\"><div><canvas id=\"mcr-canvas\" width=\"640\" height=\"640\"></canvas>\
    <div class=\"controls\"><button id=\"mcr-play\">play</button>\
    <label>speed <select id=\"mcr-speed\"><option value=\"0.5\">½×</option>\
    <option value=\"1\" selected>1×</option><option value=\"2\">2×</option>\
    <option value=\"4\">4×</option></select></label>\
    <label>view <select id=\"mcr-view\"><option value=\"-1\">whole track</option></select></label></div>\
    <div class=\"controls\"><input id=\"mcr-step\" type=\"range\" min=\"0\" max=\"0\" value=\"0\">\
    <span id=\"mcr-step-label\"></span></div></div>\
    <div><table><thead><tr><th></th><th class=\"agent\">agent</th><th>position</th>\
    <th>score</th><th>tiles</th></tr></thead><tbody id=\"mcr-cars\"></tbody></table>\
    <p id=\"mcr-status\"></p><p class=\"note\">The env's colours and car shapes, top down; \
    one step is 1/50 s of race at 1×. Position: most tiles first, then the higher score. Scores are \
    the protocol's (−100 when a car leaves the field). Choose a race below to watch it.</p></div></div></section>";

/// The page's file name in a run directory.
pub const INDEX: &str = "index.html";

/// A results page being put together.
#[derive(Default)]
pub struct Page {
    pub title: String,
    pub subtitle: String,
    /// Headings and bodies; a `None` heading is where the replay player goes.
    sections: Vec<(Option<String>, String)>,
    /// Replays by name (the name the race list's buttons load).
    replays: BTreeMap<String, Replay>,
    /// The replay the player opens with: the first one added.
    first: Option<String>,
}

/// HTML-escaped text.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A table of escaped cells; columns named in `left` are left-aligned (labels), the rest numbers.
/// `id` lets tests and scripts find it.
pub fn table(id: &str, header: &[&str], rows: &[Vec<String>], left: &[&str]) -> String {
    let class = |h: &str| {
        if left.contains(&h) {
            " class=\"agent\""
        } else {
            ""
        }
    };
    let mut s = format!("<table id=\"{}\"><thead><tr>", esc(id));
    for h in header {
        s += &format!("<th{}>{}</th>", class(h), esc(h));
    }
    s += "</tr></thead><tbody>";
    for r in rows {
        s += "<tr>";
        for (h, c) in header.iter().zip(r) {
            s += &format!("<td{}>{}</td>", class(h), esc(c));
        }
        s += "</tr>";
    }
    s + "</tbody></table>"
}

/// A win matrix as a table `id`: row `i`'s win ratio against column `j` (`labels` in both orders),
/// `–` where `ratio` has none.
pub fn win_matrix(
    id: &str,
    labels: &[&str],
    ratio: impl Fn(usize, usize) -> Option<f64>,
) -> String {
    const BEATS: &str = "row beats column";
    let header: Vec<&str> = std::iter::once(BEATS)
        .chain(labels.iter().copied())
        .collect();
    let rows: Vec<Vec<String>> = (0..labels.len())
        .map(|i| {
            std::iter::once(labels[i].to_string())
                .chain((0..labels.len()).map(|j| match ratio(i, j) {
                    Some(r) => format!("{r:.2}"),
                    None => "–".into(),
                }))
                .collect()
        })
        .collect();
    table(id, &header, &rows, &[BEATS])
}

/// A button of the race list that loads replay `name` into the player.
pub fn watch_button(name: &str) -> String {
    format!("<button data-replay=\"{}\">watch</button>", esc(name))
}

/// A figure file beside the page, if it exists.
pub fn figure(dir: &Path, file: &str, alt: &str) -> String {
    if dir.join(file).is_file() {
        format!(
            "<img class=\"figure\" src=\"{}\" alt=\"{}\">",
            esc(file),
            esc(alt)
        )
    } else {
        String::new()
    }
}

impl Page {
    pub fn new(title: impl Into<String>, subtitle: impl Into<String>) -> Self {
        Page {
            title: title.into(),
            subtitle: subtitle.into(),
            ..Default::default()
        }
    }

    /// Adds a section: a heading and its HTML body.
    pub fn section(&mut self, heading: &str, body: String) {
        self.sections.push((Some(heading.into()), body));
    }

    /// Places the replay player here (it shows only if the page has replays).
    pub fn player(&mut self) {
        self.sections.push((None, String::new()));
    }

    /// Embeds a replay under `name`.
    pub fn replay(&mut self, name: String, r: Replay) {
        self.first.get_or_insert_with(|| name.clone());
        self.replays.insert(name, r);
    }

    /// The page as HTML.
    pub fn html(&self) -> Result<String> {
        #[derive(Serialize)]
        struct Data<'a> {
            first: &'a Option<String>,
            replays: &'a BTreeMap<String, Replay>,
        }
        // `</` cannot close the data block early: JSON allows `<\/`.
        let data = serde_json::to_string(&Data {
            first: &self.first,
            replays: &self.replays,
        })?
        .replace("</", "<\\/");
        let mut body = String::new();
        for (h, b) in &self.sections {
            match h {
                Some(h) => body += &format!("<section><h2>{}</h2>{b}</section>", esc(h)),
                None if !self.replays.is_empty() => body += PLAYER_HTML,
                None => {}
            }
        }
        Ok(format!(
            "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
             <title>{title}</title><style>{STYLE}</style></head><body>\
             <header><h1>{title}</h1><p>{subtitle}</p></header><main>{body}</main>\
             <script type=\"application/json\" id=\"mcr-data\">{data}</script>\
             <script>{PLAYER}</script></body></html>\n",
            title = esc(&self.title),
            subtitle = esc(&self.subtitle),
        ))
    }

    /// Writes the page as `dir/index.html` (atomically).
    pub fn write(&self, dir: &Path) -> Result<PathBuf> {
        let p = dir.join(INDEX);
        foundation::files::write_atomic(&p, self.html()?.as_bytes())?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_escaped_and_the_data_block_cannot_be_closed_early() {
        let t = table(
            "t",
            &["agent", "x"],
            &[vec!["<b>&".into(), "1".into()]],
            &["agent"],
        );
        assert!(
            t.contains("<td class=\"agent\">&lt;b&gt;&amp;</td><td>1</td>"),
            "{t}"
        );
        let mut p = Page::new("a <title>", "sub");
        p.section("S", "<p>body</p>".into());
        p.player();
        let h = p.html().unwrap();
        assert!(h.contains("<title>a &lt;title&gt;</title>"));
        assert!(h.contains("<section><h2>S</h2><p>body</p></section>"));
        assert_eq!(
            h.matches("</script>").count(),
            2,
            "only the two script blocks close"
        );
    }
}
