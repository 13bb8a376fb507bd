//! Line charts (x-y plots of one or more series) as SVG.

use super::svg::{escape, text_width, Svg};
use super::ticks::{nice_ticks, tick_labels};

/// A colour-blind-friendly palette (Okabe & Ito, 2008), in the order series take it. Yellow,
/// hard to see on white, comes last.
pub const PALETTE: [&str; 8] = [
    "#0072B2", // blue
    "#D55E00", // vermillion
    "#009E73", // bluish green
    "#CC79A7", // reddish purple
    "#E69F00", // orange
    "#56B4E9", // sky blue
    "#000000", // black
    "#F0E442", // yellow
];

/// An x-y chart with one or more series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// `None`: from the finite data, with 5% padding each side.
    pub x_range: Option<(f64, f64)>,
    /// `None`: from the finite data, with 5% padding each side.
    pub y_range: Option<(f64, f64)>,
    pub series: Vec<Series>,
    pub legend: Legend,
    /// Text labels at data coordinates (e.g. mission legs), drawn just above the point.
    pub annotations: Vec<Annotation>,
}

/// One polyline. Non-finite points (NaN, ±inf) are skipped and break the line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; an empty label keeps the series out of the legend.
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// A CSS colour (`"#1f77b4"`, `"black"`); `None` takes the palette colour of the series'
    /// position.
    pub color: Option<String>,
    /// Stroke width in pixels (SVG user units).
    pub width: f64,
    /// A dot at every point.
    pub markers: bool,
}

impl Series {
    /// A solid, 1.5 px, palette-coloured series without markers.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series { label: label.into(), points, ..Series::default() }
    }
}

impl Default for Series {
    fn default() -> Series {
        Series { label: String::new(), points: Vec::new(), style: Style::Solid, color: None, width: 1.5, markers: false }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    #[default]
    Solid,
    Dashed,
    Dotted,
    /// No line at all: only the markers (a scatter).
    Points,
}

/// Where the legend box goes, inside the plot area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    TopLeft,
    #[default]
    TopRight,
    BottomLeft,
    BottomRight,
    /// No legend.
    None,
}

/// A text label at data coordinates (x, y).
#[derive(Debug, Clone, PartialEq)]
pub struct Annotation {
    pub x: f64,
    pub y: f64,
    pub text: String,
}

pub(crate) const TITLE_SIZE: f64 = 16.0;
pub(crate) const LABEL_SIZE: f64 = 13.0;
pub(crate) const TICK_SIZE: f64 = 11.0;
pub(crate) const LEGEND_SIZE: f64 = 11.5;
pub(crate) const INK: &str = "#222222";
pub(crate) const AXIS: &str = "#333333";
pub(crate) const GRID: &str = "#e2e2e2";

/// An axis range that can be drawn: finite, ordered, with a non-zero span.
pub(crate) fn sane_range(r: (f64, f64)) -> Option<(f64, f64)> {
    let (a, b) = r;
    if !(a.is_finite() && b.is_finite()) {
        return None;
    }
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - d, hi + d)
    };
    // Ends near the f64 limits can have a span that is not finite: not drawable.
    ((hi - lo).is_finite() && lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// The data's finite min..max padded by 5% of the span each side (0..1 without data).
fn auto_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = (hi - lo) * 0.05;
    sane_range((lo - pad, hi + pad)).unwrap_or((0.0, 1.0))
}

/// Stroke attributes for a series (colour already escaped).
fn stroke_attrs(color: &str, width: f64, style: Style) -> String {
    let w = if width.is_finite() && width > 0.0 { width } else { 1.5 };
    let mut a = format!("fill=\"none\" stroke=\"{color}\" stroke-width=\"{}\" stroke-linejoin=\"round\"", num_fine(w));
    match style {
        Style::Solid => a.push_str(" stroke-linecap=\"round\""),
        Style::Dashed => {
            a.push_str(&format!(" stroke-dasharray=\"{} {}\"", num_fine(3.5 * w + 3.0), num_fine(2.0 * w + 2.0)));
        }
        Style::Dotted => {
            // Round caps on near-zero dashes give round dots.
            a.push_str(&format!(" stroke-linecap=\"round\" stroke-dasharray=\"0.1 {}\"", num_fine(1.8 * w + 1.5)));
        }
        Style::Points => {}
    }
    a
}

/// Two decimals, trailing zeros trimmed (stroke widths like 0.75 deserve both digits).
pub(crate) fn num_fine(v: f64) -> String {
    let s = format!("{:.2}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// Which box edge a clipped end lies on (so it can be set exactly, not interpolated).
#[derive(Clone, Copy)]
enum Edge {
    None,
    X(f64),
    Y(f64),
}

/// Liang–Barsky: the part of segment p→q inside the box, as parameters (t0, t1) in [0, 1]
/// with the edges they were cut at.
fn clip_segment(p: (f64, f64), q: (f64, f64), b: (f64, f64, f64, f64)) -> Option<(f64, Edge, f64, Edge)> {
    let (xmin, xmax, ymin, ymax) = b;
    let dx = q.0 - p.0;
    let dy = q.1 - p.1;
    let (mut t0, mut e0) = (0.0f64, Edge::None);
    let (mut t1, mut e1) = (1.0f64, Edge::None);
    for (pk, qk, edge) in [
        (-dx, p.0 - xmin, Edge::X(xmin)),
        (dx, xmax - p.0, Edge::X(xmax)),
        (-dy, p.1 - ymin, Edge::Y(ymin)),
        (dy, ymax - p.1, Edge::Y(ymax)),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let r = qk / pk;
            if pk < 0.0 {
                if r > t0 {
                    (t0, e0) = (r, edge);
                }
            } else if r < t1 {
                (t1, e1) = (r, edge);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    if t0.is_finite() && t1.is_finite() {
        Some((t0, e0, t1, e1))
    } else {
        None
    }
}

/// The point at parameter `t` on p→q, exactly on `edge` when it was cut there, kept in the box.
fn point_at(p: (f64, f64), q: (f64, f64), t: f64, edge: Edge, b: (f64, f64, f64, f64)) -> (f64, f64) {
    let lerp = |a: f64, c: f64| a + (c - a) * t;
    let (x, y) = match edge {
        Edge::None => return if t <= 0.0 { p } else { q },
        Edge::X(x) => (x, lerp(p.1, q.1)),
        Edge::Y(y) => (lerp(p.0, q.0), y),
    };
    (x.clamp(b.0, b.1), y.clamp(b.2, b.3))
}

/// Splits `points` into polylines inside the box: non-finite points break the line, segments
/// are clipped to the box, and a line leaving and re-entering the box becomes two polylines.
pub(crate) fn clipped_runs(points: &[(f64, f64)], b: (f64, f64, f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let flush = |run: &mut Vec<(f64, f64)>, runs: &mut Vec<Vec<(f64, f64)>>| {
        if run.len() >= 2 {
            runs.push(std::mem::take(run));
        } else {
            run.clear();
        }
    };
    for w in points.windows(2) {
        let (p, q) = (w[0], w[1]);
        if !(finite(&p) && finite(&q)) {
            flush(&mut run, &mut runs);
            continue;
        }
        match clip_segment(p, q, b) {
            None => flush(&mut run, &mut runs),
            Some((t0, e0, t1, e1)) => {
                let a = point_at(p, q, t0, e0, b);
                let e = point_at(p, q, t1, e1, b);
                if t0 > 0.0 || run.is_empty() {
                    flush(&mut run, &mut runs);
                    run.push(a);
                }
                run.push(e);
                if t1 < 1.0 {
                    flush(&mut run, &mut runs);
                }
            }
        }
    }
    flush(&mut run, &mut runs);
    runs
}

/// Renders the chart as an SVG document of `width` × `height` pixels.
pub fn line_chart_svg(c: &LineChart, width: u32, height: u32) -> String {
    let width = width.max(120);
    let height = height.max(90);
    let mut svg = Svg::new(width, height);
    let (w, h) = (svg.width(), svg.height());

    let (x0, x1) = c.x_range.and_then(sane_range).unwrap_or_else(|| auto_range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0))));
    let (y0, y1) = c.y_range.and_then(sane_range).unwrap_or_else(|| auto_range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1))));

    // Vertical layout first: it does not depend on the tick labels.
    let top = if c.title.is_empty() { 14.0 } else { 14.0 + TITLE_SIZE + 12.0 };
    let bottom_margin = 6.0 + 6.0 + TICK_SIZE + if c.x_label.is_empty() { 10.0 } else { 12.0 + LABEL_SIZE + 10.0 };
    let plot_h = (h - top - bottom_margin).max(20.0).round();
    let bottom = top + plot_h;

    let (y_step, y_ticks) = nice_ticks(y0, y1, ((plot_h / 50.0).round() as usize).clamp(2, 10));
    let y_labels = tick_labels(&y_ticks, y_step);
    let y_label_w = y_labels.iter().map(|s| text_width(s, TICK_SIZE)).fold(0.0, f64::max);
    let left = (10.0 + if c.y_label.is_empty() { 0.0 } else { LABEL_SIZE + 10.0 } + y_label_w + 6.0 + 6.0).round();

    // The last x tick label is centred on the right edge: leave room for half of it.
    let right_guess = 24.0;
    let plot_w_guess = (w - left - right_guess).max(20.0);
    // Fewer x ticks while their labels would crowd each other.
    let mut target = ((plot_w_guess / 80.0).round() as usize).clamp(2, 10);
    let (x_ticks, x_labels) = loop {
        let (step, ticks) = nice_ticks(x0, x1, target);
        let labels = tick_labels(&ticks, step);
        let widest = labels.iter().map(|l| text_width(l, TICK_SIZE)).fold(0.0, f64::max);
        let spacing = step / (x1 - x0) * plot_w_guess;
        if widest + 12.0 <= spacing || target <= 2 {
            break (ticks, labels);
        }
        target -= 1;
    };
    let last_half = x_labels.last().map(|s| text_width(s, TICK_SIZE) / 2.0).unwrap_or(0.0);
    let right = right_guess.max(last_half + 8.0);
    let plot_w = (w - left - right).max(20.0).round();
    let plot_right = left + plot_w;

    let px = |x: f64| left + (x - x0) / (x1 - x0) * plot_w;
    let py = |y: f64| bottom - (y - y0) / (y1 - y0) * plot_h;

    // Grid.
    svg.open_group(&format!("stroke=\"{GRID}\" stroke-width=\"1\""));
    for &t in &x_ticks {
        let x = px(t);
        if (x - left).abs() > 0.5 && (x - plot_right).abs() > 0.5 {
            svg.line(x, top, x, bottom, "");
        }
    }
    for &t in &y_ticks {
        let y = py(t);
        if (y - top).abs() > 0.5 && (y - bottom).abs() > 0.5 {
            svg.line(left, y, plot_right, y, "");
        }
    }
    svg.close_group();

    // Series, clipped to the plot area.
    let bounds = (x0, x1, y0, y1);
    for (i, s) in c.series.iter().enumerate() {
        let color = series_color(s, i);
        let attrs = stroke_attrs(&color, s.width, s.style);
        let runs = if s.style == Style::Points { Vec::new() } else { clipped_runs(&s.points, bounds) };
        if !runs.is_empty() {
            svg.open_group(&attrs);
            for run in runs {
                let pts: Vec<(f64, f64)> = run.iter().map(|&(x, y)| (px(x), py(y))).collect();
                svg.polyline(&pts, "");
            }
            svg.close_group();
        }
        if s.markers || s.style == Style::Points {
            let r = marker_radius(s.width);
            svg.open_group(&format!("fill=\"{color}\""));
            for &(x, y) in &s.points {
                if x.is_finite() && y.is_finite() && x >= x0 && x <= x1 && y >= y0 && y <= y1 {
                    svg.circle(px(x), py(y), r, "");
                }
            }
            svg.close_group();
        }
    }

    // Frame, ticks and tick labels.
    svg.rect(left, top, plot_w, plot_h, &format!("fill=\"none\" stroke=\"{AXIS}\" stroke-width=\"1\""));
    svg.open_group(&format!("stroke=\"{AXIS}\" stroke-width=\"1\""));
    for &t in &x_ticks {
        svg.line(px(t), bottom, px(t), bottom + 5.0, "");
    }
    for &t in &y_ticks {
        svg.line(left - 5.0, py(t), left, py(t), "");
    }
    svg.close_group();
    svg.open_group(&format!("font-size=\"{TICK_SIZE}\" fill=\"{INK}\""));
    for (t, l) in x_ticks.iter().zip(&x_labels) {
        svg.text(px(*t), bottom + 6.0 + 4.0 + TICK_SIZE * 0.8, l, "text-anchor=\"middle\"");
    }
    for (t, l) in y_ticks.iter().zip(&y_labels) {
        svg.text(left - 8.0, py(*t) + TICK_SIZE * 0.36, l, "text-anchor=\"end\"");
    }
    svg.close_group();

    // Title and axis labels.
    if !c.title.is_empty() {
        svg.text(
            left + plot_w / 2.0,
            14.0 + TITLE_SIZE * 0.8,
            &c.title,
            &format!("text-anchor=\"middle\" font-size=\"{TITLE_SIZE}\" fill=\"{INK}\""),
        );
    }
    if !c.x_label.is_empty() {
        svg.text(
            left + plot_w / 2.0,
            bottom + 6.0 + 4.0 + TICK_SIZE + 10.0 + LABEL_SIZE * 0.8,
            &c.x_label,
            &format!("text-anchor=\"middle\" font-size=\"{LABEL_SIZE}\" fill=\"{INK}\""),
        );
    }
    if !c.y_label.is_empty() {
        let x = 10.0 + LABEL_SIZE * 0.8;
        svg.text_rotated(
            x,
            top + plot_h / 2.0,
            -90.0,
            &c.y_label,
            &format!("text-anchor=\"middle\" font-size=\"{LABEL_SIZE}\" fill=\"{INK}\""),
        );
    }

    // Annotations: above their point, kept inside the plot area, with a white halo.
    let visible: Vec<&Annotation> =
        c.annotations.iter().filter(|a| a.x.is_finite() && a.y.is_finite() && a.x >= x0 && a.x <= x1 && a.y >= y0 && a.y <= y1).collect();
    if !visible.is_empty() {
        svg.open_group(&format!(
            "font-size=\"{TICK_SIZE}\" fill=\"{INK}\" stroke=\"#ffffff\" stroke-width=\"3\" \
             stroke-linejoin=\"round\" paint-order=\"stroke\" text-anchor=\"middle\""
        ));
        // Boxes (x0, y0, x1, y1) of the labels placed so far: a label that would overlap one
        // moves up a line (then below its point) instead, deterministically.
        let mut placed: Vec<(f64, f64, f64, f64)> = Vec::new();
        let row = TICK_SIZE + 3.0;
        for a in visible {
            let tw = text_width(&a.text, TICK_SIZE);
            let lo = left + tw / 2.0 + 3.0;
            let hi = plot_right - tw / 2.0 - 3.0;
            let x = if lo <= hi { px(a.x).clamp(lo, hi) } else { left + plot_w / 2.0 };
            let ymin = top + TICK_SIZE + 3.0;
            let ymax = bottom - 4.0;
            let above = py(a.y) - 6.0;
            let below = py(a.y) + 6.0 + TICK_SIZE * 0.8;
            let candidates = (0..4).map(|m| above - m as f64 * row).chain((0..3).map(|m| below + m as f64 * row));
            let boxed = |y: f64| (x - tw / 2.0 - 2.0, y - TICK_SIZE * 0.8 - 1.0, x + tw / 2.0 + 2.0, y + TICK_SIZE * 0.25 + 1.0);
            let free = |b: (f64, f64, f64, f64)| placed.iter().all(|p| b.2 <= p.0 || b.0 >= p.2 || b.3 <= p.1 || b.1 >= p.3);
            let y = candidates
                .filter(|&y| y >= ymin && y <= ymax)
                .find(|&y| free(boxed(y)))
                .unwrap_or_else(|| above.clamp(ymin, ymax.max(ymin)));
            placed.push(boxed(y));
            svg.text(x, y, &a.text, "");
        }
        svg.close_group();
    }

    // Legend.
    if c.legend != Legend::None {
        let entries: Vec<(usize, &Series)> = c.series.iter().enumerate().filter(|(_, s)| !s.label.is_empty()).collect();
        if !entries.is_empty() {
            let pad = 8.0;
            let sample = 30.0;
            let row = LEGEND_SIZE * 1.55;
            let text_w = entries.iter().map(|(_, s)| text_width(&s.label, LEGEND_SIZE)).fold(0.0, f64::max);
            let bw = pad + sample + 7.0 + text_w + pad;
            let bh = pad * 2.0 + row * entries.len() as f64 - (row - LEGEND_SIZE) + 2.0;
            let inset = 10.0;
            let bx = match c.legend {
                Legend::TopLeft | Legend::BottomLeft => left + inset,
                _ => plot_right - inset - bw,
            };
            let by = match c.legend {
                Legend::TopLeft | Legend::TopRight => top + inset,
                _ => bottom - inset - bh,
            };
            svg.rect(bx, by, bw, bh, "fill=\"#ffffff\" fill-opacity=\"0.9\" stroke=\"#a0a0a0\" stroke-width=\"0.8\"");
            for (k, (i, s)) in entries.iter().enumerate() {
                let color = series_color(s, *i);
                let cy = by + pad + 1.0 + LEGEND_SIZE / 2.0 + row * k as f64;
                let sx = bx + pad;
                if s.style != Style::Points {
                    svg.line(sx, cy, sx + sample, cy, &stroke_attrs(&color, s.width, s.style));
                }
                if s.markers || s.style == Style::Points {
                    svg.circle(sx + sample / 2.0, cy, marker_radius(s.width), &format!("fill=\"{color}\""));
                }
                svg.text(sx + sample + 7.0, cy + LEGEND_SIZE * 0.36, &s.label, &format!("font-size=\"{LEGEND_SIZE}\" fill=\"{INK}\""));
            }
        }
    }

    svg.finish()
}

fn series_color(s: &Series, i: usize) -> String {
    match &s.color {
        Some(c) if !c.trim().is_empty() => escape(c.trim()),
        _ => PALETTE[i % PALETTE.len()].to_string(),
    }
}

fn marker_radius(width: f64) -> f64 {
    let w = if width.is_finite() && width > 0.0 { width } else { 1.5 };
    (w * 1.4).max(2.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_splits_and_trims() {
        let b = (0.0, 10.0, 0.0, 10.0);
        // Inside, out through the top, back in: two runs, each ending/starting on the edge.
        let pts = [(1.0, 1.0), (2.0, 5.0), (3.0, 20.0), (4.0, 5.0), (5.0, 1.0)];
        let runs = clipped_runs(&pts, b);
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0][0], (1.0, 1.0));
        let end = runs[0].last().unwrap();
        assert!((end.1 - 10.0).abs() < 1e-12);
        let start = runs[1][0];
        assert!((start.1 - 10.0).abs() < 1e-12);
        assert_eq!(*runs[1].last().unwrap(), (5.0, 1.0));
        // Entirely outside: nothing.
        assert!(clipped_runs(&[(20.0, 20.0), (30.0, 30.0)], b).is_empty());
        // Crossing the box from far outside: one segment from edge to edge.
        let r = clipped_runs(&[(-1e300, 5.0), (1e300, 5.0)], b);
        assert_eq!(r, vec![vec![(0.0, 5.0), (10.0, 5.0)]]);
    }

    #[test]
    fn non_finite_points_break_the_line() {
        let b = (0.0, 10.0, 0.0, 10.0);
        let pts = [(1.0, 1.0), (2.0, 2.0), (f64::NAN, 3.0), (4.0, 4.0), (5.0, f64::INFINITY), (6.0, 6.0), (7.0, 7.0)];
        let runs = clipped_runs(&pts, b);
        assert_eq!(runs, vec![vec![(1.0, 1.0), (2.0, 2.0)], vec![(6.0, 6.0), (7.0, 7.0)]]);
    }

    #[test]
    fn auto_range_pads_and_ignores_non_finite() {
        let (lo, hi) = auto_range([0.0, f64::NAN, 10.0, f64::INFINITY].into_iter());
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
        assert_eq!(auto_range([f64::NAN].into_iter()), (0.0, 1.0));
        let (lo, hi) = auto_range([3.0, 3.0].into_iter());
        assert!(lo < 3.0 && hi > 3.0);
    }
}
