//! Line charts (x-y plots of one or more series) as SVG.

use super::clip::clipped_runs;
use super::font::{fit_text, text_width, LABEL_SIZE, LEGEND_SIZE, TICK_SIZE, TITLE_SIZE};
use super::labels::{nearest_on, Placer};
use super::svg::{escape, Svg};
use super::ticks::{log_ticks, nice_ticks, tick_labels};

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
    /// Text labels at data coordinates (e.g. mission legs), set next to their point where
    /// they cover no line and no other label, with a leader line when they had to move away.
    pub annotations: Vec<Annotation>,
    /// A logarithmic y axis; points with y <= 0 cannot be drawn on it and are skipped.
    pub y_log: bool,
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
    /// The corner whose box covers the fewest of the drawn markers and line samples (ties
    /// in the order top left, top right, bottom left, bottom right): for data whose empty
    /// corner is not known in advance.
    Auto,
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

/// Renders the chart as an SVG document of `width` × `height` pixels.
pub fn line_chart_svg(c: &LineChart, width: u32, height: u32) -> String {
    let width = width.max(120);
    let height = height.max(90);
    let mut svg = Svg::new(width, height);
    draw_chart(&mut svg, c, width as f64, height as f64);
    svg.finish()
}

/// Where the plot area is, the data ranges it shows and the ticks of both axes. On a log
/// axis the y values (data, range, ticks) are decimal logarithms.
struct Frame {
    left: f64,
    top: f64,
    plot_w: f64,
    plot_h: f64,
    x: (f64, f64),
    y: (f64, f64),
    x_ticks: Vec<(f64, String)>,
    y_ticks: Vec<(f64, String)>,
}

impl Frame {
    fn px(&self, x: f64) -> f64 {
        self.left + (x - self.x.0) / (self.x.1 - self.x.0) * self.plot_w
    }
    fn py(&self, y: f64) -> f64 {
        self.bottom() - (y - self.y.0) / (self.y.1 - self.y.0) * self.plot_h
    }
    fn right(&self) -> f64 {
        self.left + self.plot_w
    }
    fn bottom(&self) -> f64 {
        self.top + self.plot_h
    }
    fn bounds(&self) -> (f64, f64, f64, f64) {
        (self.x.0, self.x.1, self.y.0, self.y.1)
    }
}

/// A y value as drawn: its decimal log on a log axis (NaN where y <= 0), else itself.
fn drawn_y(c: &LineChart, y: f64) -> f64 {
    if !c.y_log {
        y
    } else if y > 0.0 {
        y.log10()
    } else {
        f64::NAN
    }
}

/// The series' points with y as drawn: its decimal log on a log axis (NaN where y <= 0).
fn drawn_points(c: &LineChart) -> Vec<Vec<(f64, f64)>> {
    let ty = |y: f64| drawn_y(c, y);
    c.series.iter().map(|s| s.points.iter().map(|&(x, y)| (x, ty(y))).collect()).collect()
}

fn layout(c: &LineChart, pts: &[Vec<(f64, f64)>], w: f64, h: f64) -> Frame {
    let x = c.x_range.and_then(sane_range).unwrap_or_else(|| auto_range(pts.iter().flatten().map(|p| p.0)));
    let y_given = c.y_range.map(|(a, b)| if c.y_log { (a.log10(), b.log10()) } else { (a, b) });
    let y = y_given.and_then(sane_range).unwrap_or_else(|| auto_range(pts.iter().flatten().map(|p| p.1)));

    // Vertical layout first: it does not depend on the tick labels.
    let top = if c.title.is_empty() { 14.0 } else { 14.0 + TITLE_SIZE + 12.0 };
    let bottom_margin = 6.0 + 6.0 + TICK_SIZE + if c.x_label.is_empty() { 10.0 } else { 12.0 + LABEL_SIZE + 10.0 };
    let plot_h = (h - top - bottom_margin).max(20.0).round();
    let target = ((plot_h / 40.0).round() as usize).clamp(2, 10);
    let y_ticks = if c.y_log {
        log_ticks(y.0, y.1, target)
    } else {
        let (step, ticks) = nice_ticks(y.0, y.1, target);
        ticks.iter().copied().zip(tick_labels(&ticks, step)).collect()
    };
    let y_label_w = y_ticks.iter().map(|t| text_width(&t.1, TICK_SIZE)).fold(0.0, f64::max);
    let left = (10.0 + if c.y_label.is_empty() { 0.0 } else { LABEL_SIZE + 10.0 } + y_label_w + 6.0 + 6.0).round();

    // The last x tick label is centred on the right edge: leave room for half of it.
    let right_guess = 24.0;
    let plot_w_guess = (w - left - right_guess).max(20.0);
    // Fewer x ticks while their labels would crowd each other.
    let mut target = ((plot_w_guess / 80.0).round() as usize).clamp(2, 10);
    let x_ticks = loop {
        let (step, ticks) = nice_ticks(x.0, x.1, target);
        let labels = tick_labels(&ticks, step);
        let widest = labels.iter().map(|l| text_width(l, TICK_SIZE)).fold(0.0, f64::max);
        let spacing = step / (x.1 - x.0) * plot_w_guess;
        if widest + 12.0 <= spacing || target <= 2 {
            break ticks.into_iter().zip(labels).collect::<Vec<_>>();
        }
        target -= 1;
    };
    let last_half = x_ticks.last().map(|t| text_width(&t.1, TICK_SIZE) / 2.0).unwrap_or(0.0);
    let right = right_guess.max(last_half + 8.0);
    let plot_w = (w - left - right).max(20.0).round();
    Frame { left, top, plot_w, plot_h, x, y, x_ticks, y_ticks }
}

/// The chart drawn into `svg` in a `w` × `h` box at the origin (a caller stacking panels
/// translates it).
pub(crate) fn draw_chart(svg: &mut Svg, c: &LineChart, w: f64, h: f64) {
    let pts = drawn_points(c);
    let f = layout(c, &pts, w, h);
    draw_grid(svg, &f);
    let lines = draw_series(svg, c, &pts, &f);
    draw_frame(svg, &f);
    draw_titles(svg, c, &f);
    let legend = legend_layout(c, &f, &pts, &lines);
    let mut placer = Placer::new((f.left + 2.0, f.top + 2.0, f.right() - 2.0, f.bottom() - 2.0));
    for l in &lines {
        placer.avoid_polyline(l);
    }
    if let Some(l) = &legend {
        placer.avoid_box(l.rect);
    }
    draw_annotations(svg, c, &f, &mut placer);
    if let Some(l) = legend {
        draw_legend(svg, c, &l);
    }
}

fn draw_grid(svg: &mut Svg, f: &Frame) {
    svg.open_group(&format!("stroke=\"{GRID}\" stroke-width=\"1\""));
    for (t, _) in &f.x_ticks {
        let x = f.px(*t);
        if (x - f.left).abs() > 0.5 && (x - f.right()).abs() > 0.5 {
            svg.line(x, f.top, x, f.bottom(), "");
        }
    }
    for (t, _) in &f.y_ticks {
        let y = f.py(*t);
        if (y - f.top).abs() > 0.5 && (y - f.bottom()).abs() > 0.5 {
            svg.line(f.left, y, f.right(), y, "");
        }
    }
    svg.close_group();
}

/// The series, clipped to the plot area; returns the drawn polylines in pixels.
fn draw_series(svg: &mut Svg, c: &LineChart, pts: &[Vec<(f64, f64)>], f: &Frame) -> Vec<Vec<(f64, f64)>> {
    let mut drawn = Vec::new();
    let (x0, x1, y0, y1) = f.bounds();
    for (i, (s, points)) in c.series.iter().zip(pts).enumerate() {
        let color = series_color(s, i);
        let attrs = stroke_attrs(&color, s.width, s.style);
        let runs = if s.style == Style::Points { Vec::new() } else { clipped_runs(points, f.bounds()) };
        if !runs.is_empty() {
            svg.open_group(&attrs);
            for run in runs {
                let p: Vec<(f64, f64)> = run.iter().map(|&(x, y)| (f.px(x), f.py(y))).collect();
                svg.polyline(&p, "");
                drawn.push(p);
            }
            svg.close_group();
        }
        if s.markers || s.style == Style::Points {
            let r = marker_radius(s.width);
            svg.open_group(&format!("fill=\"{color}\""));
            for &(x, y) in points {
                if x.is_finite() && y.is_finite() && x >= x0 && x <= x1 && y >= y0 && y <= y1 {
                    svg.circle(f.px(x), f.py(y), r, "");
                }
            }
            svg.close_group();
        }
    }
    drawn
}

fn draw_frame(svg: &mut Svg, f: &Frame) {
    svg.rect(f.left, f.top, f.plot_w, f.plot_h, &format!("fill=\"none\" stroke=\"{AXIS}\" stroke-width=\"1\""));
    svg.open_group(&format!("stroke=\"{AXIS}\" stroke-width=\"1\""));
    for (t, _) in &f.x_ticks {
        svg.line(f.px(*t), f.bottom(), f.px(*t), f.bottom() + 5.0, "");
    }
    for (t, _) in &f.y_ticks {
        svg.line(f.left - 5.0, f.py(*t), f.left, f.py(*t), "");
    }
    svg.close_group();
    svg.open_group(&format!("font-size=\"{TICK_SIZE}\" fill=\"{INK}\""));
    for (t, l) in &f.x_ticks {
        svg.text(f.px(*t), f.bottom() + 6.0 + 4.0 + TICK_SIZE * 0.8, l, "text-anchor=\"middle\"");
    }
    for (t, l) in &f.y_ticks {
        svg.text(f.left - 8.0, f.py(*t) + TICK_SIZE * 0.36, l, "text-anchor=\"end\"");
    }
    svg.close_group();
}

fn draw_titles(svg: &mut Svg, c: &LineChart, f: &Frame) {
    let mid = f.left + f.plot_w / 2.0;
    if !c.title.is_empty() {
        let t = fit_text(&c.title, TITLE_SIZE, f.plot_w + f.left);
        let attrs = format!("text-anchor=\"middle\" font-size=\"{TITLE_SIZE}\" fill=\"{INK}\"");
        svg.text(mid, 14.0 + TITLE_SIZE * 0.8, &t, &attrs);
    }
    let label_attrs = format!("text-anchor=\"middle\" font-size=\"{LABEL_SIZE}\" fill=\"{INK}\"");
    if !c.x_label.is_empty() {
        let y = f.bottom() + 6.0 + 4.0 + TICK_SIZE + 10.0 + LABEL_SIZE * 0.8;
        svg.text(mid, y, &fit_text(&c.x_label, LABEL_SIZE, f.plot_w), &label_attrs);
    }
    if !c.y_label.is_empty() {
        let x = 10.0 + LABEL_SIZE * 0.8;
        svg.text_rotated(x, f.top + f.plot_h / 2.0, -90.0, &fit_text(&c.y_label, LABEL_SIZE, f.plot_h), &label_attrs);
    }
}

/// Annotations next to their point, off the lines, the legend and each other, with a white
/// halo; a label that had to move away from its point gets a thin leader line to it.
fn draw_annotations(svg: &mut Svg, c: &LineChart, f: &Frame, placer: &mut Placer) {
    let (x0, x1, y0, y1) = f.bounds();
    let ty = |y: f64| drawn_y(c, y);
    let visible: Vec<(f64, f64, String)> = c
        .annotations
        .iter()
        .map(|a| (a.x, ty(a.y), a))
        .filter(|(x, y, _)| x.is_finite() && y.is_finite() && *x >= x0 && *x <= x1 && *y >= y0 && *y <= y1)
        .map(|(x, y, a)| (f.px(x), f.py(y), fit_text(&a.text, TICK_SIZE, f.plot_w - 8.0)))
        .collect();
    if visible.is_empty() {
        return;
    }
    let mut leaders = Vec::new();
    let mut texts = Vec::new();
    for (x, y, text) in visible {
        let b = placer.place((x, y), text_width(&text, TICK_SIZE) + 4.0, TICK_SIZE + 2.0);
        let near = nearest_on(b, (x, y));
        if (near.0 - x).hypot(near.1 - y) > 10.0 {
            leaders.push(((x, y), near));
        }
        texts.push(((b.0 + b.2) / 2.0, b.3 - 1.0 - TICK_SIZE * 0.25, text));
    }
    if !leaders.is_empty() {
        svg.open_group("stroke=\"#888888\" stroke-width=\"0.7\"");
        for (p, q) in leaders {
            svg.line(p.0, p.1, q.0, q.1, "");
        }
        svg.close_group();
    }
    svg.open_group(&format!(
        "font-size=\"{TICK_SIZE}\" fill=\"{INK}\" stroke=\"#ffffff\" stroke-width=\"3\" \
         stroke-linejoin=\"round\" paint-order=\"stroke\" text-anchor=\"middle\""
    ));
    for (x, y, text) in texts {
        svg.text(x, y, &text, "");
    }
    svg.close_group();
}

struct LegendBox {
    rect: (f64, f64, f64, f64),
    entries: Vec<(usize, String)>,
}

const LEGEND_PAD: f64 = 8.0;
const LEGEND_SAMPLE: f64 = 30.0;

fn legend_layout(c: &LineChart, f: &Frame, pts: &[Vec<(f64, f64)>], lines: &[Vec<(f64, f64)>]) -> Option<LegendBox> {
    if c.legend == Legend::None {
        return None;
    }
    let max_text = (f.plot_w - 2.0 * LEGEND_PAD - LEGEND_SAMPLE - 27.0).max(40.0);
    let entries: Vec<(usize, String)> = c
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.label.is_empty())
        .map(|(i, s)| (i, fit_text(&s.label, LEGEND_SIZE, max_text)))
        .collect();
    if entries.is_empty() {
        return None;
    }
    let row = LEGEND_SIZE * 1.55;
    let text_w = entries.iter().map(|(_, t)| text_width(t, LEGEND_SIZE)).fold(0.0, f64::max);
    let bw = LEGEND_PAD + LEGEND_SAMPLE + 7.0 + text_w + LEGEND_PAD;
    let bh = LEGEND_PAD * 2.0 + row * entries.len() as f64 - (row - LEGEND_SIZE) + 2.0;
    let inset = 10.0;
    let at = |corner: Legend| {
        let bx = match corner {
            Legend::TopLeft | Legend::BottomLeft => f.left + inset,
            _ => f.right() - inset - bw,
        };
        let by = match corner {
            Legend::TopLeft | Legend::TopRight => f.top + inset,
            _ => f.bottom() - inset - bh,
        };
        (bx, by, bx + bw, by + bh)
    };
    let rect = match c.legend {
        Legend::Auto => {
            let corners = [Legend::TopLeft, Legend::TopRight, Legend::BottomLeft, Legend::BottomRight];
            let marks = drawn_marks(c, f, pts);
            // `min_by_key` keeps the first of equal counts: the order above breaks ties.
            let best = corners.into_iter().min_by_key(|&k| covered(at(k), &marks, lines)).unwrap_or(Legend::TopRight);
            at(best)
        }
        corner => at(corner),
    };
    Some(LegendBox { rect, entries })
}

/// The markers as drawn (pixels, with their radius), for placing the legend off them.
fn drawn_marks(c: &LineChart, f: &Frame, pts: &[Vec<(f64, f64)>]) -> Vec<(f64, f64, f64)> {
    let (x0, x1, y0, y1) = f.bounds();
    let mut out = Vec::new();
    for (s, points) in c.series.iter().zip(pts) {
        if !(s.markers || s.style == Style::Points) {
            continue;
        }
        let r = marker_radius(s.width);
        let inside = |&&(x, y): &&(f64, f64)| x.is_finite() && y.is_finite() && x >= x0 && x <= x1 && y >= y0 && y <= y1;
        out.extend(points.iter().filter(inside).map(|&(x, y)| (f.px(x), f.py(y), r)));
    }
    out
}

/// How much of the data a box would hide: the markers it touches and the samples, every
/// 2 px, of the lines that cross it.
fn covered((x0, y0, x1, y1): (f64, f64, f64, f64), marks: &[(f64, f64, f64)], lines: &[Vec<(f64, f64)>]) -> usize {
    let touches = |&&(x, y, r): &&(f64, f64, f64)| x + r >= x0 && x - r <= x1 && y + r >= y0 && y - r <= y1;
    let inside = |(x, y): (f64, f64)| x >= x0 && x <= x1 && y >= y0 && y <= y1;
    let mut n = marks.iter().filter(touches).count();
    for line in lines {
        for w in line.windows(2) {
            let (a, b) = (w[0], w[1]);
            let steps = ((b.0 - a.0).hypot(b.1 - a.1) / 2.0).ceil().max(1.0) as usize;
            n += (0..steps)
                .filter(|&k| inside((a.0 + (b.0 - a.0) * k as f64 / steps as f64, a.1 + (b.1 - a.1) * k as f64 / steps as f64)))
                .count();
        }
    }
    n
}

fn draw_legend(svg: &mut Svg, c: &LineChart, l: &LegendBox) {
    let (bx, by, bx1, by1) = l.rect;
    svg.rect(bx, by, bx1 - bx, by1 - by, "fill=\"#ffffff\" fill-opacity=\"0.9\" stroke=\"#a0a0a0\" stroke-width=\"0.8\"");
    let row = LEGEND_SIZE * 1.55;
    for (k, (i, text)) in l.entries.iter().enumerate() {
        let s = &c.series[*i];
        let color = series_color(s, *i);
        let cy = by + LEGEND_PAD + 1.0 + LEGEND_SIZE / 2.0 + row * k as f64;
        let sx = bx + LEGEND_PAD;
        if s.style != Style::Points {
            svg.line(sx, cy, sx + LEGEND_SAMPLE, cy, &stroke_attrs(&color, s.width, s.style));
        }
        if s.markers || s.style == Style::Points {
            svg.circle(sx + LEGEND_SAMPLE / 2.0, cy, marker_radius(s.width), &format!("fill=\"{color}\""));
        }
        svg.text(sx + LEGEND_SAMPLE + 7.0, cy + LEGEND_SIZE * 0.36, text, &format!("font-size=\"{LEGEND_SIZE}\" fill=\"{INK}\""));
    }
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
    fn auto_range_pads_and_ignores_non_finite() {
        let (lo, hi) = auto_range([0.0, f64::NAN, 10.0, f64::INFINITY].into_iter());
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
        assert_eq!(auto_range([f64::NAN].into_iter()), (0.0, 1.0));
        let (lo, hi) = auto_range([3.0, 3.0].into_iter());
        assert!(lo < 3.0 && hi > 3.0);
    }

    /// The top left corner of the legend's box in the SVG.
    fn legend_x(svg: &str) -> (f64, f64) {
        let at = svg.find("fill=\"#ffffff\" fill-opacity=\"0.9\"").expect("a legend box");
        let tag = &svg[svg[..at].rfind("<rect").unwrap()..at];
        let attr = |name: &str| -> f64 {
            let s = &tag[tag.find(&format!(" {name}=\"")).unwrap() + name.len() + 3..];
            s[..s.find('"').unwrap()].parse().unwrap()
        };
        (attr("x"), attr("y"))
    }

    fn chart(points: Vec<(f64, f64)>) -> LineChart {
        LineChart {
            series: vec![Series { style: Style::Points, ..Series::new("reference", points) }],
            legend: Legend::Auto,
            ..LineChart::default()
        }
    }

    #[test]
    fn an_automatic_legend_takes_an_empty_corner() {
        // Falling from the top left: the top right is free (and first of the free corners).
        let falling: Vec<(f64, f64)> = (0..20).map(|i| (i as f64, 20.0 - i as f64)).collect();
        let (x, y) = legend_x(&line_chart_svg(&chart(falling), 800, 500));
        assert!(x > 400.0 && y < 250.0, "top right: ({x}, {y})");
        // Rising: the top left is free.
        let rising: Vec<(f64, f64)> = (0..20).map(|i| (i as f64, i as f64)).collect();
        let (x, y) = legend_x(&line_chart_svg(&chart(rising), 800, 500));
        assert!(x < 400.0 && y < 250.0, "top left: ({x}, {y})");
        // Points along the top and the right edge leave only the bottom left.
        let mut edge: Vec<(f64, f64)> = (0..=20).map(|i| (i as f64, 20.0)).collect();
        edge.extend((0..=20).map(|i| (20.0, i as f64)));
        let (x, y) = legend_x(&line_chart_svg(&chart(edge), 800, 500));
        assert!(x < 400.0 && y > 250.0, "bottom left: ({x}, {y})");
    }
}
