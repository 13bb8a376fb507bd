//! Parallel-coordinates plots (as the thesis's Figure 9.1): one vertical axis per column,
//! every record a polyline through its values normalised per axis to [0, 1].

use super::chart::{num_fine, AXIS, GRID, INK, LABEL_SIZE, LEGEND_SIZE, TICK_SIZE, TITLE_SIZE};
use super::svg::{text_width, Svg};
use super::ticks::{compact, group_thousands, nice_ticks, ordinal, tick_labels};

/// Above this many records the base set is subsampled (every k-th record); highlighted records
/// are always all drawn.
pub const MAX_BASE_LINES: usize = 20_000;

/// Base set colour (blue) and the contrasting highlight (vermillion): Okabe–Ito, so the pair
/// stays distinct for colour-blind readers.
const BASE_COLOR: &str = "#0072B2";
const HIGHLIGHT_COLOR: &str = "#D55E00";
const VALUE_SIZE: f64 = 10.0;
const AXIS_LABEL_SIZE: f64 = 11.0;

#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParallelCoordinates {
    pub title: String,
    /// One vertical axis per column, left to right.
    pub axes: Vec<Axis>,
    /// Number of records; each axis has `lines` values (missing ones count as NaN).
    pub lines: usize,
    /// Record indices drawn on top, thicker, in a contrasting colour (e.g. the 200 best).
    pub highlight: Vec<usize>,
    /// Legend text for the highlighted set, e.g. "200 lowest Full-Sim fuel".
    pub highlight_label: String,
    /// Legend text for the other records, e.g. "all 15,500 designs".
    pub base_label: String,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axis {
    pub label: String,
    pub values: Vec<f64>,
}

/// Finite min and max of a column (`None` if it has no finite value).
fn min_max(values: &[f64], lines: usize) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &v in values.iter().take(lines) {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// `label` shortened with an ellipsis so it is at most `max_w` pixels wide at `size`.
fn fit_label(label: &str, size: f64, max_w: f64) -> String {
    if text_width(label, size) <= max_w {
        return label.to_string();
    }
    // No glyph is narrower than a tenth of the font size, so a label of more characters
    // than that can never fit: cut it there first (a huge header must not take quadratic
    // time).
    let most = (max_w / (0.1 * size)).max(0.0) as usize + 1;
    let mut chars: Vec<char> = label.chars().take(most).collect();
    while !chars.is_empty() {
        chars.pop();
        let s: String = chars.iter().collect::<String>() + "…";
        if text_width(&s, size) <= max_w {
            return s;
        }
    }
    "…".to_string()
}

/// The base records drawn (not highlighted; every `k`-th record above [`MAX_BASE_LINES`]).
fn base_subsample(lines: usize, is_high: &[bool]) -> (usize, Vec<usize>) {
    let k = if lines > MAX_BASE_LINES { lines.div_ceil(MAX_BASE_LINES) } else { 1 };
    let base = (0..lines).step_by(k).filter(|&i| !is_high[i]).collect();
    (k, base)
}

/// Renders the plot as an SVG document of `width` × `height` pixels.
pub fn parallel_coordinates_svg(p: &ParallelCoordinates, width: u32, height: u32) -> String {
    let width = width.max(200);
    let height = height.max(150);
    let mut svg = Svg::new(width, height);
    let (w, h) = (svg.width(), svg.height());
    let n_axes = p.axes.len();
    let lines = p.lines;

    // Highlighted set: valid indices, each once, in the given order.
    let mut is_high = vec![false; lines];
    let mut high: Vec<usize> = Vec::new();
    for &i in &p.highlight {
        if i < lines && !is_high[i] {
            is_high[i] = true;
            high.push(i);
        }
    }
    let (k, base) = base_subsample(lines, &is_high);

    // Legend texts.
    let mut base_text = p.base_label.clone();
    if k > 1 {
        let note = format!("every {} of {} shown", ordinal(k), group_thousands(lines));
        base_text = if base_text.is_empty() { note } else { format!("{base_text} ({note})") };
    }
    let legend: Vec<(&str, String)> =
        [(BASE_COLOR, base_text), (HIGHLIGHT_COLOR, p.highlight_label.clone())].into_iter().filter(|(_, t)| !t.is_empty()).collect();

    // Per-axis normalisation and labels.
    let ranges: Vec<Option<(f64, f64)>> = p.axes.iter().map(|a| min_max(&a.values, lines)).collect();
    let norm = |j: usize, v: f64| -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        let (lo, hi) = ranges[j]?;
        Some(if hi > lo { (v - lo) / (hi - lo) } else { 0.5 })
    };

    // Layout. Top: title, legend row, the max labels. Bottom: min labels, rotated axis labels.
    let title_h = if p.title.is_empty() { 0.0 } else { TITLE_SIZE + 10.0 };
    let legend_h = if legend.is_empty() { 0.0 } else { LEGEND_SIZE + 12.0 };
    let top = (14.0 + title_h + legend_h + VALUE_SIZE + 10.0).round();
    let min_label_h = 6.0 + VALUE_SIZE + 8.0;
    let diag = std::f64::consts::FRAC_1_SQRT_2;
    let max_label_w_allowed = ((h * 0.42 - min_label_h - 12.0) / diag).max(30.0);
    let labels: Vec<String> = p.axes.iter().map(|a| fit_label(&a.label, AXIS_LABEL_SIZE, max_label_w_allowed)).collect();
    let label_ws: Vec<f64> = labels.iter().map(|l| text_width(l, AXIS_LABEL_SIZE)).collect();
    let longest = label_ws.iter().cloned().fold(0.0, f64::max);
    let bottom_margin = (min_label_h + (longest + AXIS_LABEL_SIZE) * diag + 10.0).round();
    let plot_h = (h - top - bottom_margin).max(40.0).round();
    let bottom = top + plot_h;

    let (y_step, y_ticks) = nice_ticks(0.0, 1.0, 5);
    let y_labels = tick_labels(&y_ticks, y_step);
    let ytick_w = y_labels.iter().map(|s| text_width(s, TICK_SIZE)).fold(0.0, f64::max);
    let y_area = 10.0 + LABEL_SIZE + 10.0 + ytick_w + 6.0 + 6.0;
    // The first axis's label runs down-left from its foot: the left margin must hold it.
    let first_label = label_ws.first().copied().unwrap_or(0.0) * diag + 8.0;
    let left = y_area.max(first_label).round();
    let value_half = |j: usize| -> f64 {
        match ranges[j] {
            Some((lo, hi)) => text_width(&compact(lo), VALUE_SIZE).max(text_width(&compact(hi), VALUE_SIZE)) / 2.0,
            None => 0.0,
        }
    };
    let right = if n_axes > 0 { (value_half(n_axes - 1) + 10.0).max(20.0) } else { 20.0 };
    let plot_w = (w - left - right).max(40.0).round();
    let ax_x: Vec<f64> =
        (0..n_axes).map(|j| if n_axes == 1 { left + plot_w / 2.0 } else { left + plot_w * j as f64 / (n_axes - 1) as f64 }).collect();
    let py = |t: f64| bottom - t * plot_h;

    // Grid.
    svg.open_group(&format!("stroke=\"{GRID}\" stroke-width=\"1\""));
    for &t in &y_ticks {
        svg.line(left, py(t), left + plot_w, py(t), "");
    }
    svg.close_group();

    // Records.
    let record_points = |r: usize, out: &mut Vec<Vec<(f64, f64)>>| {
        let mut run: Vec<(f64, f64)> = Vec::with_capacity(n_axes);
        for (j, a) in p.axes.iter().enumerate() {
            match a.values.get(r).and_then(|&v| norm(j, v)) {
                Some(t) => run.push((ax_x[j], py(t))),
                None => {
                    if run.len() >= 2 {
                        out.push(std::mem::take(&mut run));
                    } else {
                        run.clear();
                    }
                }
            }
        }
        if run.len() >= 2 {
            out.push(run);
        }
    };
    // Base opacity from the expected overlap: `n` lines of width `w` spread over `plot_h`
    // pixels stack about n·w/plot_h deep, and the opacity is chosen so that a column of
    // average density comes out about a quarter inked (bundles are several times denser than
    // average). Dense bundles stay darker than sparse regions instead of everything
    // saturating into one block of colour. 0.012 is about 3/255, the faintest step an 8-bit
    // renderer still accumulates.
    let base_width = if base.len() > 2000 { 0.6 } else { 0.9 };
    let overlap = base.len().max(1) as f64 * base_width / plot_h;
    let base_alpha = (0.3 / overlap).clamp(0.012, 0.6);
    let high_alpha = if high.len() > 100 { 0.65 } else { 0.9 };
    let high_width = if high.len() > 1000 {
        0.7
    } else if high.len() > 100 {
        0.9
    } else {
        1.2
    };
    let mut runs = Vec::new();
    if !base.is_empty() {
        svg.open_group(&format!(
            "fill=\"none\" stroke=\"{BASE_COLOR}\" stroke-width=\"{}\" stroke-opacity=\"{}\" stroke-linejoin=\"round\"",
            num_fine(base_width),
            num_fine(base_alpha)
        ));
        for &r in &base {
            runs.clear();
            record_points(r, &mut runs);
            for run in &runs {
                svg.polyline(run, "");
            }
        }
        svg.close_group();
    }
    if !high.is_empty() {
        svg.open_group(&format!(
            "fill=\"none\" stroke=\"{HIGHLIGHT_COLOR}\" stroke-width=\"{}\" stroke-opacity=\"{}\" stroke-linejoin=\"round\"",
            num_fine(high_width),
            num_fine(high_alpha)
        ));
        for &r in &high {
            runs.clear();
            record_points(r, &mut runs);
            for run in &runs {
                svg.polyline(run, "");
            }
        }
        svg.close_group();
    }

    // Normalised-value axis (left) with ticks.
    svg.open_group(&format!("stroke=\"{AXIS}\" stroke-width=\"1\""));
    svg.line(left, top, left, bottom, "");
    for &t in &y_ticks {
        svg.line(left - 5.0, py(t), left, py(t), "");
    }
    svg.close_group();
    svg.open_group(&format!("font-size=\"{TICK_SIZE}\" fill=\"{INK}\" text-anchor=\"end\""));
    for (t, l) in y_ticks.iter().zip(&y_labels) {
        svg.text(left - 8.0, py(*t) + TICK_SIZE * 0.36, l, "");
    }
    svg.close_group();
    svg.text_rotated(
        10.0 + LABEL_SIZE * 0.8,
        top + plot_h / 2.0,
        -90.0,
        "Normalised value",
        &format!("text-anchor=\"middle\" font-size=\"{LABEL_SIZE}\" fill=\"{INK}\""),
    );

    // Column axes: line, max above, min below, label rotated 45° down-left from the foot.
    svg.open_group(&format!("stroke=\"{AXIS}\" stroke-width=\"1\""));
    for &x in &ax_x {
        svg.line(x, top, x, bottom, "");
    }
    svg.close_group();
    svg.open_group(&format!("font-size=\"{VALUE_SIZE}\" fill=\"{INK}\" text-anchor=\"middle\""));
    for (j, &x) in ax_x.iter().enumerate() {
        let (lo, hi) = match ranges[j] {
            Some((lo, hi)) => (compact(lo), compact(hi)),
            None => ("no data".to_string(), "no data".to_string()),
        };
        svg.text(x, top - 6.0, &hi, "");
        svg.text(x, bottom + 6.0 + VALUE_SIZE * 0.8, &lo, "");
    }
    svg.close_group();
    svg.open_group(&format!("font-size=\"{AXIS_LABEL_SIZE}\" fill=\"{INK}\" text-anchor=\"end\""));
    for (j, &x) in ax_x.iter().enumerate() {
        let y = bottom + min_label_h + AXIS_LABEL_SIZE * 0.5;
        // Nudge right by a little so the text's top-right corner sits under the axis.
        svg.text_rotated(x + AXIS_LABEL_SIZE * 0.35, y, -45.0, &labels[j], "");
    }
    svg.close_group();

    // Title and legend.
    let cx = left + plot_w / 2.0;
    let mut y = 14.0;
    if !p.title.is_empty() {
        svg.text(cx, y + TITLE_SIZE * 0.8, &p.title, &format!("text-anchor=\"middle\" font-size=\"{TITLE_SIZE}\" fill=\"{INK}\""));
        y += TITLE_SIZE + 10.0;
    }
    if !legend.is_empty() {
        let sample = 28.0;
        let gap = 7.0;
        let sep = 28.0;
        let item_w: Vec<f64> = legend.iter().map(|(_, t)| sample + gap + text_width(t, LEGEND_SIZE)).collect();
        let total: f64 = item_w.iter().sum::<f64>() + sep * (legend.len() - 1) as f64;
        let mut x = (cx - total / 2.0).max(8.0);
        let cy = y + LEGEND_SIZE * 0.5 + 2.0;
        for (i, (color, text)) in legend.iter().enumerate() {
            let (sw, op) = if *color == BASE_COLOR { (2.0, base_alpha.max(0.5)) } else { (2.5, high_alpha) };
            svg.line(
                x,
                cy,
                x + sample,
                cy,
                &format!("stroke=\"{color}\" stroke-width=\"{}\" stroke-opacity=\"{}\"", num_fine(sw), num_fine(op)),
            );
            svg.text(x + sample + gap, cy + LEGEND_SIZE * 0.36, text, &format!("font-size=\"{LEGEND_SIZE}\" fill=\"{INK}\""));
            x += item_w[i] + sep;
        }
    }

    svg.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsample_is_every_kth_and_skips_highlighted() {
        let mut high = vec![false; 50_000];
        high[0] = true;
        let (k, base) = base_subsample(50_000, &high);
        assert_eq!(k, 3);
        assert_eq!(&base[..3], &[3, 6, 9]);
        assert!(base.iter().all(|i| i % 3 == 0));
        let (k, base) = base_subsample(20_000, &vec![false; 20_000]);
        assert_eq!((k, base.len()), (1, 20_000));
    }

    #[test]
    fn fit_label_shortens_with_ellipsis() {
        assert_eq!(fit_label("rpm", 11.0, 100.0), "rpm");
        let s = fit_label("a very long column label indeed", 11.0, 60.0);
        assert!(s.ends_with('…') && text_width(&s, 11.0) <= 60.0, "{s}");
    }
}
