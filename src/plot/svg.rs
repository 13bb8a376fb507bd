//! A tiny SVG writer: elements are appended to a `String` in the order they are drawn, numbers
//! are written with at most one decimal, text is XML-escaped. Nothing here allocates per number
//! beyond the output string, which keeps plots with hundreds of thousands of vertices cheap.

use std::fmt::Write as _;

use super::font::{clip_chars, FONT_FAMILY, MAX_TEXT_CHARS};

/// Escapes `& < > " '` for use in text content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Control characters other than tab/newline are not allowed in XML 1.0.
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' && c != '\r' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// Appends `v` rounded to one decimal, without a trailing `.0` and never as `-0`.
pub fn push_num(out: &mut String, v: f64) {
    let tenths = (v * 10.0).round();
    if !tenths.is_finite() {
        out.push('0');
        return;
    }
    // Coordinates are pixels: anything this large is clipped or a bug, keep it printable.
    let tenths = tenths.clamp(-1.0e12, 1.0e12) as i64;
    if tenths == 0 {
        out.push('0');
        return;
    }
    let neg = tenths < 0;
    let a = tenths.unsigned_abs();
    if neg {
        out.push('-');
    }
    let _ = write!(out, "{}", a / 10);
    if !a.is_multiple_of(10) {
        let _ = write!(out, ".{}", a % 10);
    }
}

/// `v` rounded to one decimal as a string (see [`push_num`]).
#[cfg(test)]
pub fn num(v: f64) -> String {
    let mut s = String::new();
    push_num(&mut s, v);
    s
}

/// An SVG document being written.
pub struct Svg {
    out: String,
    width: u32,
    height: u32,
}

impl Svg {
    pub fn new(width: u32, height: u32) -> Svg {
        let mut out = String::with_capacity(16 * 1024);
        let _ = writeln!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
             viewBox=\"0 0 {width} {height}\" font-family=\"{FONT_FAMILY}\">"
        );
        // An opaque background so the PNG does not depend on the viewer's canvas colour.
        let _ = writeln!(out, "<rect width=\"{width}\" height=\"{height}\" fill=\"#ffffff\"/>");
        Svg { out, width, height }
    }

    pub fn width(&self) -> f64 {
        self.width as f64
    }

    pub fn height(&self) -> f64 {
        self.height as f64
    }

    pub fn open_group(&mut self, attrs: &str) {
        self.out.push_str("<g");
        if !attrs.is_empty() {
            self.out.push(' ');
            self.out.push_str(attrs);
        }
        self.out.push_str(">\n");
    }

    pub fn close_group(&mut self) {
        self.out.push_str("</g>\n");
    }

    pub fn line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, attrs: &str) {
        self.out.push_str("<line x1=\"");
        push_num(&mut self.out, x1);
        self.out.push_str("\" y1=\"");
        push_num(&mut self.out, y1);
        self.out.push_str("\" x2=\"");
        push_num(&mut self.out, x2);
        self.out.push_str("\" y2=\"");
        push_num(&mut self.out, y2);
        self.out.push('"');
        self.attrs(attrs);
        self.out.push_str("/>\n");
    }

    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, attrs: &str) {
        self.out.push_str("<rect x=\"");
        push_num(&mut self.out, x);
        self.out.push_str("\" y=\"");
        push_num(&mut self.out, y);
        self.out.push_str("\" width=\"");
        push_num(&mut self.out, w.max(0.0));
        self.out.push_str("\" height=\"");
        push_num(&mut self.out, h.max(0.0));
        self.out.push('"');
        self.attrs(attrs);
        self.out.push_str("/>\n");
    }

    pub fn circle(&mut self, cx: f64, cy: f64, r: f64, attrs: &str) {
        self.out.push_str("<circle cx=\"");
        push_num(&mut self.out, cx);
        self.out.push_str("\" cy=\"");
        push_num(&mut self.out, cy);
        self.out.push_str("\" r=\"");
        push_num(&mut self.out, r);
        self.out.push('"');
        self.attrs(attrs);
        self.out.push_str("/>\n");
    }

    /// A polyline through `pts` (pixel coordinates). Consecutive points that round to the same
    /// position are written once; fewer than two distinct points write nothing.
    pub fn polyline(&mut self, pts: &[(f64, f64)], attrs: &str) {
        if pts.len() < 2 {
            return;
        }
        let mut body = String::with_capacity(pts.len() * 12);
        let mut last: Option<(i64, i64)> = None;
        let mut count = 0usize;
        for &(x, y) in pts {
            let key = ((x * 10.0).round() as i64, (y * 10.0).round() as i64);
            if last == Some(key) {
                continue;
            }
            last = Some(key);
            if count > 0 {
                body.push(' ');
            }
            push_num(&mut body, x);
            body.push(',');
            push_num(&mut body, y);
            count += 1;
        }
        if count < 2 {
            return;
        }
        self.out.push_str("<polyline points=\"");
        self.out.push_str(&body);
        self.out.push('"');
        self.attrs(attrs);
        self.out.push_str("/>\n");
    }

    /// Text at (x, y) (the baseline). `attrs` carries anchor, size, fill, transform...
    pub fn text(&mut self, x: f64, y: f64, text: &str, attrs: &str) {
        self.out.push_str("<text x=\"");
        push_num(&mut self.out, x);
        self.out.push_str("\" y=\"");
        push_num(&mut self.out, y);
        self.out.push('"');
        self.attrs(attrs);
        self.out.push('>');
        // Callers fit their text to the layout; this cap only keeps a forgotten one cheap.
        self.out.push_str(&escape(&clip_chars(text, MAX_TEXT_CHARS)));
        self.out.push_str("</text>\n");
    }

    /// Text rotated by `deg` degrees (clockwise, SVG convention) about its anchor point.
    pub fn text_rotated(&mut self, x: f64, y: f64, deg: f64, text: &str, attrs: &str) {
        let mut a = String::from("transform=\"rotate(");
        push_num(&mut a, deg);
        a.push(' ');
        push_num(&mut a, x);
        a.push(' ');
        push_num(&mut a, y);
        a.push_str(")\"");
        if !attrs.is_empty() {
            a.push(' ');
            a.push_str(attrs);
        }
        self.text(x, y, text, &a);
    }

    fn attrs(&mut self, attrs: &str) {
        if !attrs.is_empty() {
            self.out.push(' ');
            self.out.push_str(attrs);
        }
    }

    pub fn finish(mut self) -> String {
        self.out.push_str("</svg>\n");
        self.out
    }
}
