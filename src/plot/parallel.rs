//! Parallel-coordinates plots (as the thesis's Figure 9.1): one vertical axis per column,
//! every record a polyline through its values normalised per axis to [0, 1].

use super::chart::{num_fine, AXIS, GRID, INK};
use super::font::{fit_text, text_width, AXIS_LABEL_SIZE, LABEL_SIZE, LEGEND_SIZE, TICK_SIZE, TITLE_SIZE, VALUE_SIZE};
use super::svg::Svg;
use super::ticks::{compact, group_thousands, ordinal};

/// Above this many records the base set is subsampled (every k-th record); highlighted records
/// are always all drawn.
pub const MAX_BASE_LINES: usize = 20_000;

/// Base set colour (blue) and the contrasting highlight (vermillion): Okabe–Ito, so the pair
/// stays distinct for colour-blind readers.
const BASE_COLOR: &str = "#0072B2";
const HIGHLIGHT_COLOR: &str = "#D55E00";
/// Records that matter less (infeasible designs): light grey, drawn under the others.
const MUTED_COLOR: &str = "#9a9a9a";

#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParallelCoordinates {
    pub title: String,
    /// One vertical axis per column, left to right. Columns whose finite values are all equal
    /// get no axis; they are listed under the legend as "constant" with their value.
    pub axes: Vec<Axis>,
    /// Number of records; each axis has `lines` values (missing ones count as NaN).
    pub lines: usize,
    /// Record indices drawn on top, thicker, in a contrasting colour (e.g. the 200 best).
    pub highlight: Vec<usize>,
    /// Legend text for the highlighted set, e.g. "200 lowest Full-Sim fuel".
    pub highlight_label: String,
    /// Legend text for the other records, e.g. "all 15,500 designs".
    pub base_label: String,
    /// Record indices drawn first, in light grey (e.g. the infeasible designs).
    pub muted: Vec<usize>,
    /// Legend text for the muted set, e.g. "infeasible".
    pub muted_label: String,
    /// A line under the legend (what was left out, for example).
    pub note: String,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axis {
    pub label: String,
    pub values: Vec<f64>,
    pub scale: Scale,
    /// A categorical axis's level names, bottom to top, evenly spaced: its values are level
    /// indices (0, 1, ...). Empty for a numeric axis.
    pub levels: Vec<String>,
}

/// How an axis maps values to its height.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Logarithmic when every value is positive and they span more than [`AUTO_LOG_RATIO`].
    #[default]
    Auto,
    Linear,
    /// Logarithmic; an axis with a value <= 0 falls back to linear (callers check first).
    Log,
}

/// A positive column whose maximum is more than this times its minimum (about three
/// decades: 10^2.5) is drawn on a log axis, or its smallest values would all sit at the foot
/// of the axis.
pub const AUTO_LOG_RATIO: f64 = 316.227_766_016_837_94;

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

/// A drawn axis: its column, range, whether it is logarithmic, and its level names if it is
/// categorical.
struct Drawn<'a> {
    col: usize,
    lo: f64,
    hi: f64,
    log: bool,
    levels: &'a [String],
}

impl Drawn<'_> {
    /// `v` as a height in [0, 1] on this axis.
    fn norm(&self, v: f64) -> Option<f64> {
        if !v.is_finite() || (self.log && v <= 0.0) {
            return None;
        }
        Some(if self.log { (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln()) } else { (v - self.lo) / (self.hi - self.lo) })
    }
}

/// The axes that vary (drawn) and the notes for those that do not ("mass (kg) = 2").
fn drawn_axes(p: &ParallelCoordinates) -> (Vec<Drawn<'_>>, Vec<String>) {
    let mut drawn = Vec::new();
    let mut constant = Vec::new();
    let mut empty = Vec::new();
    for (col, a) in p.axes.iter().enumerate() {
        if !a.levels.is_empty() {
            match categorical(a, p.lines, col) {
                Ok(d) => drawn.push(d),
                Err(Some(level)) => constant.push(format!("{} = {level}", a.label)),
                Err(None) => empty.push(a.label.clone()),
            }
            continue;
        }
        match min_max(&a.values, p.lines) {
            None => empty.push(a.label.clone()),
            Some((lo, hi)) if hi <= lo => constant.push(format!("{} = {}", a.label, compact(lo))),
            Some((lo, hi)) => {
                let log = lo > 0.0 && (a.scale == Scale::Log || (a.scale == Scale::Auto && hi / lo > AUTO_LOG_RATIO));
                drawn.push(Drawn { col, lo, hi, log, levels: &[] });
            }
        }
    }
    let mut notes = Vec::new();
    if !p.note.is_empty() {
        notes.push(p.note.clone());
    }
    if !constant.is_empty() {
        notes.push(format!("constant in every design: {}", constant.join(", ")));
    }
    if !empty.is_empty() {
        notes.push(format!("no finite value: {}", empty.join(", ")));
    }
    (drawn, notes)
}

/// A categorical axis spans all its levels (a shard's plot spaces them as the whole sweep's
/// does); one with a single level, or with a single level used, is constant.
fn categorical(a: &Axis, lines: usize, col: usize) -> Result<Drawn<'_>, Option<String>> {
    let (lo, hi) = min_max(&a.values, lines).ok_or(None)?;
    if a.levels.len() < 2 || hi <= lo {
        return Err(a.levels.get(lo as usize).cloned());
    }
    Ok(Drawn { col, lo: 0.0, hi: (a.levels.len() - 1) as f64, log: false, levels: &a.levels })
}

/// The base records drawn (not highlighted; every `k`-th record above [`MAX_BASE_LINES`]).
fn base_subsample(lines: usize, is_high: &[bool]) -> (usize, Vec<usize>) {
    let k = if lines > MAX_BASE_LINES { lines.div_ceil(MAX_BASE_LINES) } else { 1 };
    let base = (0..lines).step_by(k).filter(|&i| !is_high[i]).collect();
    (k, base)
}

/// The sets of records drawn, bottom to top: muted (grey), base (every `k`-th above
/// [`MAX_BASE_LINES`]), highlighted. Each record is in one set at most.
struct Sets {
    muted: Vec<usize>,
    base: Vec<usize>,
    high: Vec<usize>,
    every: usize,
}

fn sets(p: &ParallelCoordinates) -> Sets {
    let lines = p.lines;
    let mut class = vec![0u8; lines];
    let mut high = Vec::new();
    for &i in &p.highlight {
        if i < lines && class[i] != 2 {
            class[i] = 2;
            high.push(i);
        }
    }
    for &i in &p.muted {
        if i < lines && class[i] == 0 {
            class[i] = 1;
        }
    }
    let is_high: Vec<bool> = class.iter().map(|c| *c == 2).collect();
    let (every, sample) = base_subsample(lines, &is_high);
    let (muted, base) = sample.into_iter().partition(|&i| class[i] == 1);
    Sets { muted, base, high, every }
}

/// Pixel geometry of the plot area and the axes.
struct Layout {
    left: f64,
    top: f64,
    plot_w: f64,
    plot_h: f64,
    ax_x: Vec<f64>,
    labels: Vec<String>,
}

impl Layout {
    fn bottom(&self) -> f64 {
        self.top + self.plot_h
    }
    fn py(&self, t: f64) -> f64 {
        self.bottom() - t * self.plot_h
    }
}

const MIN_LABEL_H: f64 = 6.0 + VALUE_SIZE + 8.0;

fn layout(p: &ParallelCoordinates, axes: &[Drawn], header_rows: usize, w: f64, h: f64) -> Layout {
    let title_h = if p.title.is_empty() { 0.0 } else { TITLE_SIZE + 10.0 };
    let top = (14.0 + title_h + header_rows as f64 * (LEGEND_SIZE + 8.0) + 4.0 + VALUE_SIZE + 10.0).round();
    let diag = std::f64::consts::FRAC_1_SQRT_2;
    let max_label_w = ((h * 0.42 - MIN_LABEL_H - 12.0) / diag).max(30.0);
    let labels: Vec<String> = axes
        .iter()
        .map(|a| {
            let l = &p.axes[a.col].label;
            fit_text(&if a.log { format!("{l}, log") } else { l.clone() }, AXIS_LABEL_SIZE, max_label_w)
        })
        .collect();
    let label_ws: Vec<f64> = labels.iter().map(|l| text_width(l, AXIS_LABEL_SIZE)).collect();
    let longest = label_ws.iter().cloned().fold(0.0, f64::max);
    let bottom_margin = (MIN_LABEL_H + (longest + AXIS_LABEL_SIZE) * diag + 10.0).round();
    let plot_h = (h - top - bottom_margin).max(40.0).round();
    let ytick_w = text_width("0.8", TICK_SIZE);
    let y_area = 10.0 + LABEL_SIZE + 10.0 + ytick_w + 6.0 + 6.0;
    // The first axis's label runs down-left from its foot: the left margin must hold it.
    let first_label = label_ws.first().copied().unwrap_or(0.0) * diag + 8.0;
    let left = y_area.max(first_label).round();
    let right = match axes.last() {
        Some(a) if !a.levels.is_empty() => {
            let widest = decades(a).iter().map(|(_, t)| text_width(t, VALUE_SIZE - 1.0)).fold(0.0, f64::max);
            (widest + 5.0 + 10.0).max(20.0)
        }
        Some(a) => (text_width(&compact(a.lo), VALUE_SIZE).max(text_width(&compact(a.hi), VALUE_SIZE)) / 2.0 + 10.0).max(20.0),
        None => 20.0,
    };
    let plot_w = (w - left - right).max(40.0).round();
    let n = axes.len();
    let ax_x = (0..n).map(|j| if n == 1 { left + plot_w / 2.0 } else { left + plot_w * j as f64 / (n - 1) as f64 }).collect();
    Layout { left, top, plot_w, plot_h, ax_x, labels }
}

/// Renders the plot as an SVG document of `width` × `height` pixels.
pub fn parallel_coordinates_svg(p: &ParallelCoordinates, width: u32, height: u32) -> String {
    let width = width.max(200);
    let height = height.max(150);
    let mut svg = Svg::new(width, height);
    let (w, h) = (svg.width(), svg.height());
    let (axes, notes) = drawn_axes(p);
    let sets = sets(p);
    let legend = legend_entries(p, &sets);
    let header_rows = legend_rows(&legend, w - 16.0).len() + notes.len();
    let l = layout(p, &axes, header_rows, w, h);

    // Grid.
    svg.open_group(&format!("stroke=\"{GRID}\" stroke-width=\"1\""));
    for t in [0.0, 0.2, 0.4, 0.6, 0.8, 1.0] {
        svg.line(l.left, l.py(t), l.left + l.plot_w, l.py(t), "");
    }
    svg.close_group();
    let alphas = draw_records(&mut svg, p, &axes, &l, &sets);
    draw_axes(&mut svg, &axes, &l);
    draw_header(&mut svg, p, &legend, &notes, &alphas, &l);
    svg.finish()
}

/// Opacity of the muted and the base set, for the legend samples.
struct Alphas {
    muted: f64,
    base: f64,
    high: f64,
}

fn draw_records(svg: &mut Svg, p: &ParallelCoordinates, axes: &[Drawn], l: &Layout, sets: &Sets) -> Alphas {
    let record_points = |r: usize, out: &mut Vec<Vec<(f64, f64)>>| {
        let mut run: Vec<(f64, f64)> = Vec::with_capacity(axes.len());
        for (j, a) in axes.iter().enumerate() {
            match p.axes[a.col].values.get(r).and_then(|&v| a.norm(v)) {
                Some(t) => run.push((l.ax_x[j], l.py(t))),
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
    let alpha_for = |n: usize, width: f64| (0.3 / (n.max(1) as f64 * width / l.plot_h)).clamp(0.012, 0.6);
    let width_for = |n: usize| if n > 2000 { 0.6 } else { 0.9 };
    let (muted_w, base_w) = (width_for(sets.muted.len()), width_for(sets.base.len()));
    let alphas = Alphas {
        muted: alpha_for(sets.muted.len(), muted_w).max(0.05),
        base: alpha_for(sets.base.len(), base_w),
        high: if sets.high.len() > 100 { 0.65 } else { 0.9 },
    };
    let high_w = if sets.high.len() > 1000 {
        0.7
    } else if sets.high.len() > 100 {
        0.9
    } else {
        1.2
    };
    let mut runs = Vec::new();
    for (rows, color, width, alpha) in [
        (&sets.muted, MUTED_COLOR, muted_w, alphas.muted),
        (&sets.base, BASE_COLOR, base_w, alphas.base),
        (&sets.high, HIGHLIGHT_COLOR, high_w, alphas.high),
    ] {
        if rows.is_empty() {
            continue;
        }
        svg.open_group(&format!(
            "fill=\"none\" stroke=\"{color}\" stroke-width=\"{}\" stroke-opacity=\"{}\" stroke-linejoin=\"round\"",
            num_fine(width),
            num_fine(alpha)
        ));
        for &r in rows {
            runs.clear();
            record_points(r, &mut runs);
            for run in &runs {
                svg.polyline(run, "");
            }
        }
        svg.close_group();
    }
    alphas
}

/// The normalised scale on the left, each column's axis with its minimum and maximum (and
/// its decades on a log axis), and the column names rotated under the axes.
fn draw_axes(svg: &mut Svg, axes: &[Drawn], l: &Layout) {
    let ticks = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0];
    svg.open_group(&format!("stroke=\"{AXIS}\" stroke-width=\"1\""));
    svg.line(l.left, l.top, l.left, l.bottom(), "");
    for t in ticks {
        svg.line(l.left - 5.0, l.py(t), l.left, l.py(t), "");
    }
    for &x in &l.ax_x {
        svg.line(x, l.top, x, l.bottom(), "");
    }
    for (a, &x) in axes.iter().zip(&l.ax_x) {
        for (t, _) in decades(a) {
            svg.line(x - 4.0, l.py(t), x + 4.0, l.py(t), "");
        }
    }
    svg.close_group();
    svg.open_group(&format!("font-size=\"{TICK_SIZE}\" fill=\"{INK}\" text-anchor=\"end\""));
    for (t, lab) in ticks.iter().zip(["0", "0.2", "0.4", "0.6", "0.8", "1"]) {
        svg.text(l.left - 8.0, l.py(*t) + TICK_SIZE * 0.36, lab, "");
    }
    svg.close_group();
    svg.text_rotated(
        10.0 + LABEL_SIZE * 0.8,
        l.top + l.plot_h / 2.0,
        -90.0,
        "Normalised value",
        &format!("text-anchor=\"middle\" font-size=\"{LABEL_SIZE}\" fill=\"{INK}\""),
    );
    svg.open_group(&format!("font-size=\"{VALUE_SIZE}\" fill=\"{INK}\" text-anchor=\"middle\""));
    for (a, &x) in axes.iter().zip(&l.ax_x).filter(|(a, _)| a.levels.is_empty()) {
        svg.text(x, l.top - 6.0, &compact(a.hi), "");
        svg.text(x, l.bottom() + 6.0 + VALUE_SIZE * 0.8, &compact(a.lo), "");
    }
    svg.close_group();
    // Decade labels beside a log axis, on a white halo so that the lines do not hide them.
    svg.open_group(&format!(
        "font-size=\"{}\" fill=\"{INK}\" stroke=\"#ffffff\" stroke-width=\"2.5\" paint-order=\"stroke\" text-anchor=\"start\"",
        VALUE_SIZE - 1.0
    ));
    for (a, &x) in axes.iter().zip(&l.ax_x) {
        for (t, lab) in decades(a) {
            svg.text(x + 5.0, l.py(t) + (VALUE_SIZE - 1.0) * 0.36, &lab, "");
        }
    }
    svg.close_group();
    svg.open_group(&format!("font-size=\"{AXIS_LABEL_SIZE}\" fill=\"{INK}\" text-anchor=\"end\""));
    for (lab, &x) in l.labels.iter().zip(&l.ax_x) {
        let y = l.bottom() + MIN_LABEL_H + AXIS_LABEL_SIZE * 0.5;
        // Nudge right by a little so the text's top-right corner sits under the axis.
        svg.text_rotated(x + AXIS_LABEL_SIZE * 0.35, y, -45.0, lab, "");
    }
    svg.close_group();
}

/// The marks beside an axis, as (height, label): a categorical axis's levels, or the
/// decades strictly inside a log axis; none on a linear axis or when there are too many
/// decades to label.
fn decades(a: &Drawn) -> Vec<(f64, String)> {
    if !a.levels.is_empty() {
        return level_marks(a.levels);
    }
    if !a.log {
        return Vec::new();
    }
    let (l0, l1) = (a.lo.log10(), a.hi.log10());
    let first = l0.floor() as i64 + 1;
    let last = l1.ceil() as i64 - 1;
    if last < first {
        return Vec::new();
    }
    let step = ((last - first + 1) as usize).div_ceil(8).max(1);
    (first..=last).step_by(step).map(|e| ((e as f64 - l0) / (l1 - l0), compact(10f64.powi(e as i32)))).collect()
}

/// The most level names written beside a categorical axis; with more, every k-th (the ends
/// always), so that the names do not overprint.
const MAX_LEVEL_LABELS: usize = 12;

/// Each level at its even spacing, named by its file name (a table input's level is a
/// path), with as many parent folders as tell the levels apart (`apc_sf_10x47/blade.csv`
/// against `apc_sf_11x47/blade.csv`), cut to fit beside the axis.
fn level_marks(levels: &[String]) -> Vec<(f64, String)> {
    let last = levels.len() - 1;
    let step = levels.len().div_ceil(MAX_LEVEL_LABELS).max(1);
    let names = level_names(levels);
    names
        .into_iter()
        .enumerate()
        .filter(|(i, _)| i % step == 0 || *i == last)
        .map(|(i, name)| (i as f64 / last as f64, fit_text(name, VALUE_SIZE - 1.0, LEVEL_LABEL_W)))
        .collect()
}

/// The widest a level's name beside its axis may be.
const LEVEL_LABEL_W: f64 = 150.0;

/// The shortest path tails (the same number of components for each) that are all distinct;
/// the levels as written if only the whole paths are.
pub fn level_names(levels: &[String]) -> Vec<&str> {
    let most = levels.iter().map(|l| l.split(['/', '\\']).count()).max().unwrap_or(1);
    for k in 1..most {
        let tails: Vec<&str> = levels.iter().map(|l| path_tail(l, k)).collect();
        let distinct: std::collections::HashSet<&str> = tails.iter().copied().collect();
        if distinct.len() == levels.len() {
            return tails;
        }
    }
    levels.iter().map(String::as_str).collect()
}

/// The last `k` components of a path (all of it if it has fewer).
fn path_tail(path: &str, k: usize) -> &str {
    let cut = path.rmatch_indices(['/', '\\']).nth(k - 1).map_or(0, |(i, _)| i + 1);
    &path[cut..]
}

const LEGEND_SAMPLE: f64 = 28.0;
const LEGEND_GAP: f64 = 7.0;
const LEGEND_SEP: f64 = 28.0;

fn legend_item_width(text: &str) -> f64 {
    LEGEND_SAMPLE + LEGEND_GAP + text_width(text, LEGEND_SIZE)
}

/// The legend entries in rows that fit `avail` pixels, each text cut to fit a row alone.
fn legend_rows(legend: &[(&'static str, String)], avail: f64) -> Vec<Vec<(&'static str, String)>> {
    let mut rows: Vec<Vec<(&'static str, String)>> = Vec::new();
    let mut used = f64::INFINITY;
    for (color, text) in legend {
        let text = fit_text(text, LEGEND_SIZE, (avail - LEGEND_SAMPLE - LEGEND_GAP).max(40.0));
        let w = legend_item_width(&text);
        match rows.last_mut() {
            Some(row) if used + LEGEND_SEP + w <= avail => {
                used += LEGEND_SEP + w;
                row.push((color, text));
            }
            _ => {
                used = w;
                rows.push(vec![(color, text)]);
            }
        }
    }
    rows
}

/// Legend entries (colour, text) for the sets that have a label.
fn legend_entries(p: &ParallelCoordinates, sets: &Sets) -> Vec<(&'static str, String)> {
    let mut base_text = p.base_label.clone();
    if sets.every > 1 {
        let note = format!("every {} of {} shown", ordinal(sets.every), group_thousands(p.lines));
        base_text = if base_text.is_empty() { note } else { format!("{base_text} ({note})") };
    }
    [(MUTED_COLOR, p.muted_label.clone()), (BASE_COLOR, base_text), (HIGHLIGHT_COLOR, p.highlight_label.clone())]
        .into_iter()
        .filter(|(_, t)| !t.is_empty())
        .collect()
}

fn draw_header(svg: &mut Svg, p: &ParallelCoordinates, legend: &[(&'static str, String)], notes: &[String], a: &Alphas, l: &Layout) {
    let cx = l.left + l.plot_w / 2.0;
    let avail = svg.width() - 16.0;
    let mut y = 14.0;
    if !p.title.is_empty() {
        let attrs = format!("text-anchor=\"middle\" font-size=\"{TITLE_SIZE}\" fill=\"{INK}\"");
        svg.text(cx, y + TITLE_SIZE * 0.8, &fit_text(&p.title, TITLE_SIZE, avail), &attrs);
        y += TITLE_SIZE + 10.0;
    }
    for row in legend_rows(legend, avail) {
        let total: f64 = row.iter().map(|(_, t)| legend_item_width(t)).sum::<f64>() + LEGEND_SEP * (row.len() - 1) as f64;
        let mut x = (cx - total / 2.0).max(8.0);
        let cy = y + LEGEND_SIZE * 0.5 + 2.0;
        for (color, text) in row {
            let (sw, op) = match color {
                MUTED_COLOR => (2.0, a.muted.max(0.6)),
                BASE_COLOR => (2.0, a.base.max(0.5)),
                _ => (2.5, a.high),
            };
            let attrs = format!("stroke=\"{color}\" stroke-width=\"{}\" stroke-opacity=\"{}\"", num_fine(sw), num_fine(op));
            svg.line(x, cy, x + LEGEND_SAMPLE, cy, &attrs);
            let at = x + LEGEND_SAMPLE + LEGEND_GAP;
            svg.text(at, cy + LEGEND_SIZE * 0.36, &text, &format!("font-size=\"{LEGEND_SIZE}\" fill=\"{INK}\""));
            x += legend_item_width(&text) + LEGEND_SEP;
        }
        y += LEGEND_SIZE + 8.0;
    }
    for n in notes {
        let attrs = format!("text-anchor=\"middle\" font-size=\"{LEGEND_SIZE}\" fill=\"{INK}\"");
        svg.text(cx, y + LEGEND_SIZE, &fit_text(n, LEGEND_SIZE, avail), &attrs);
        y += LEGEND_SIZE + 8.0;
    }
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
}
