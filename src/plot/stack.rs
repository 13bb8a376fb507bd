//! Figures of several line charts stacked one above the other under a common title, with an
//! optional table below them (a mission profile: altitude against distance and against
//! time, and the legs listed with their numbers).

use super::chart::{draw_chart, LineChart, INK};
use super::font::{fit_text, text_width, TICK_SIZE, TITLE_SIZE};
use super::svg::Svg;

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Stacked {
    pub title: String,
    /// Drawn top to bottom, each `panel_height` pixels high (their own titles as subtitles).
    pub panels: Vec<LineChart>,
    pub panel_height: u32,
    pub table: Table,
}

/// Rows of text under the panels; an empty table draws nothing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub header: Vec<String>,
    /// Columns whose cells are numbers, set flush right.
    pub numeric: Vec<bool>,
    pub rows: Vec<Vec<String>>,
    /// A line under the table (e.g. "and 120 more legs").
    pub note: String,
}

const ROW: f64 = TICK_SIZE + 6.0;
const GAP: f64 = 16.0;
const MARGIN: f64 = 20.0;

/// Renders the figure `width` pixels wide; its height follows from the panels and the table.
pub fn stacked_svg(s: &Stacked, width: u32) -> String {
    let width = width.max(300);
    let w = width as f64;
    let title_h = if s.title.is_empty() { 8.0 } else { 14.0 + TITLE_SIZE + 4.0 };
    let panel_h = s.panel_height.max(120) as f64;
    let (cols, table_h) = table_layout(&s.table, w - 2.0 * MARGIN);
    let height = (title_h + panel_h * s.panels.len() as f64 + table_h + 10.0).ceil() as u32;
    let mut svg = Svg::new(width, height);
    if !s.title.is_empty() {
        let attrs = format!("text-anchor=\"middle\" font-size=\"{}\" fill=\"{INK}\"", TITLE_SIZE + 1.0);
        svg.text(w / 2.0, 14.0 + TITLE_SIZE * 0.85, &fit_text(&s.title, TITLE_SIZE + 1.0, w - 2.0 * MARGIN), &attrs);
    }
    for (i, p) in s.panels.iter().enumerate() {
        let y = title_h + panel_h * i as f64;
        svg.open_group(&format!("transform=\"translate(0 {})\"", y.round()));
        draw_chart(&mut svg, p, w, panel_h);
        svg.close_group();
    }
    draw_table(&mut svg, &s.table, &cols, title_h + panel_h * s.panels.len() as f64);
    svg.finish()
}

/// Column x positions (left edge, width) and the table's height. Cells are cut to fit: the
/// widest text column gives up room first.
fn table_layout(t: &Table, avail: f64) -> (Vec<(f64, f64)>, f64) {
    if t.rows.is_empty() {
        return (Vec::new(), 0.0);
    }
    let n = t.header.len();
    let mut widths: Vec<f64> = (0..n)
        .map(|j| {
            let cells = t.rows.iter().filter_map(|r| r.get(j)).chain(std::iter::once(&t.header[j]));
            cells.map(|c| text_width(&fit_text(c, TICK_SIZE, avail), TICK_SIZE)).fold(0.0, f64::max)
        })
        .collect();
    let total = |ws: &[f64]| ws.iter().sum::<f64>() + GAP * (n.saturating_sub(1)) as f64;
    let over = total(&widths) - avail;
    if over > 0.0 {
        if let Some((j, _)) =
            widths.iter().enumerate().filter(|(j, _)| !t.numeric.get(*j).copied().unwrap_or(false)).max_by(|a, b| a.1.total_cmp(b.1))
        {
            widths[j] = (widths[j] - over).max(40.0);
        }
    }
    let mut x = MARGIN;
    let cols = widths
        .iter()
        .map(|&cw| {
            let c = (x, cw);
            x += cw + GAP;
            c
        })
        .collect();
    let note_h = if t.note.is_empty() { 0.0 } else { ROW };
    (cols, 8.0 + ROW * (t.rows.len() + 1) as f64 + 6.0 + note_h)
}

fn draw_table(svg: &mut Svg, t: &Table, cols: &[(f64, f64)], y0: f64) {
    if cols.is_empty() {
        return;
    }
    let right_edge = cols.last().map_or(MARGIN, |c| c.0 + c.1);
    let cell = |svg: &mut Svg, j: usize, y: f64, text: &str, bold: bool| {
        let (x, cw) = cols[j];
        let numeric = t.numeric.get(j).copied().unwrap_or(false);
        let text = fit_text(text, TICK_SIZE, cw);
        let weight = if bold { " font-weight=\"bold\"" } else { "" };
        let (x, anchor) = if numeric { (x + cw, "end") } else { (x, "start") };
        svg.text(x, y, &text, &format!("text-anchor=\"{anchor}\"{weight}"));
    };
    svg.open_group(&format!("font-size=\"{TICK_SIZE}\" fill=\"{INK}\""));
    let mut y = y0 + 8.0 + TICK_SIZE;
    for (j, h) in t.header.iter().enumerate() {
        cell(svg, j, y, h, true);
    }
    svg.close_group();
    svg.line(MARGIN, y + 4.0, right_edge, y + 4.0, "stroke=\"#a0a0a0\" stroke-width=\"0.8\"");
    svg.open_group(&format!("font-size=\"{TICK_SIZE}\" fill=\"{INK}\""));
    for r in &t.rows {
        y += ROW;
        for (j, c) in r.iter().enumerate().take(cols.len()) {
            cell(svg, j, y, c, false);
        }
    }
    if !t.note.is_empty() {
        y += ROW + 2.0;
        svg.text(MARGIN, y, &fit_text(&t.note, TICK_SIZE, right_edge - MARGIN), "font-style=\"italic\"");
    }
    svg.close_group();
}
