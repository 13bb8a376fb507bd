//! The one font every figure is set in, and the text sizes and measures layout uses.
//!
//! DejaVu Sans is bundled (`assets/fonts/`, with its licence) and embedded in the binary; the
//! SVG asks for it by name and the rasteriser is given these bytes and nothing else, so a
//! figure renders to the same PNG bytes on every machine.

use std::sync::OnceLock;

/// DejaVu Sans 2.37 (see assets/fonts/README.md and LICENSE).
pub(crate) static FONT_DATA: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The family every chart asks for; `raster` maps every generic family to it.
pub const FONT_FAMILY: &str = "DejaVu Sans";

pub(crate) const TITLE_SIZE: f64 = 16.0;
pub(crate) const LABEL_SIZE: f64 = 13.0;
pub(crate) const TICK_SIZE: f64 = 11.0;
pub(crate) const LEGEND_SIZE: f64 = 11.5;
/// Axis minima and maxima in parallel coordinates.
pub(crate) const VALUE_SIZE: f64 = 10.0;
/// Column names under the axes of parallel coordinates.
pub(crate) const AXIS_LABEL_SIZE: f64 = 11.0;

/// Text longer than this many characters is cut before any measuring or layout: no figure has
/// room for more, and measuring, escaping and shaping a 200,000-character label would cost
/// seconds and hundreds of megabytes.
pub const MAX_TEXT_CHARS: usize = 200;

fn face() -> Option<&'static ttf_parser::Face<'static>> {
    static FACE: OnceLock<Option<ttf_parser::Face<'static>>> = OnceLock::new();
    FACE.get_or_init(|| ttf_parser::Face::parse(FONT_DATA, 0).ok()).as_ref()
}

/// Text width in pixels for `text` set in the bundled font at `size` px, from the font's
/// horizontal advances (no kerning: a slight overestimate, which is what layout wants).
pub fn text_width(text: &str, size: f64) -> f64 {
    match face() {
        Some(face) => {
            let upem = face.units_per_em() as f64;
            let units: f64 = text
                .chars()
                .map(|c| face.glyph_index(c).and_then(|g| face.glyph_hor_advance(g)).map(|a| a as f64).unwrap_or(upem * 0.6))
                .sum();
            units / upem * size
        }
        None => text.chars().count() as f64 * size * 0.6,
    }
}

/// `text` cut to at most `max` characters, the cut marked with an ellipsis.
pub fn clip_chars(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        None => text.to_string(),
        Some(_) => {
            let keep: String = text.chars().take(max.saturating_sub(1)).collect();
            keep + "…"
        }
    }
}

/// `text` shortened with an ellipsis so that it is at most `max_w` pixels wide at `size`.
pub fn fit_text(text: &str, size: f64, max_w: f64) -> String {
    let text = clip_chars(text, MAX_TEXT_CHARS);
    if text_width(&text, size) <= max_w {
        return text;
    }
    // Widths of the prefixes, once: the longest prefix that fits with the ellipsis wins.
    let ell = text_width("…", size);
    let mut w = 0.0;
    let mut end = 0;
    for (i, c) in text.char_indices() {
        w += text_width(c.encode_utf8(&mut [0; 4]), size);
        if w + ell > max_w {
            break;
        }
        end = i + c.len_utf8();
    }
    format!("{}…", text[..end].trim_end())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_text_is_cut_with_an_ellipsis() {
        assert_eq!(clip_chars("abc", 3), "abc");
        assert_eq!(clip_chars("abcd", 3), "ab…");
        assert_eq!(fit_text("rpm", 11.0, 100.0), "rpm");
        let s = fit_text("a very long column label indeed", 11.0, 60.0);
        assert!(s.ends_with('…') && text_width(&s, 11.0) <= 60.0, "{s}");
        let huge = "é".repeat(300_000);
        let s = fit_text(&huge, 11.0, 500.0);
        assert!(s.chars().count() < MAX_TEXT_CHARS && text_width(&s, 11.0) <= 500.0);
    }
}
