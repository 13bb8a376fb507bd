//! The convergence of an `rdaa optimize` run, from its `trace.csv` and `optimize.json`.

use std::collections::BTreeMap;
use std::path::Path;

use super::{write_figure, Drawn, FigureError, H, W};
use crate::loader;
use crate::plot::{self, Legend, LineChart, Series, Style};

/// Costs whose largest is more than this times the smallest (two decades) go on a log axis:
/// on a linear one the searches' progress near the optimum would be a flat line at the foot.
const LOG_RATIO: f64 = 100.0;

/// One evaluation of the trace: the search that made it (0: the starting sample), its cost,
/// and whether it is feasible.
struct Evaluation {
    search: usize,
    cost: f64,
    feasible: bool,
}

fn read_trace(path: &Path) -> Result<Vec<Evaluation>, FigureError> {
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read {}: {}", path.display(), loader::io_reason(&e)))?;
    let mut reader = csv::ReaderBuilder::new().from_reader(std::io::BufReader::new(file));
    let at = |e: csv::Error| {
        let line = e.position().map(|p| format!(" line {}", p.line())).unwrap_or_default();
        FigureError::Io(format!("{}{line}: {e}", path.display()))
    };
    let cols: Vec<String> = reader.headers().map_err(at)?.iter().map(String::from).collect();
    if cols.iter().all(|c| c.is_empty()) {
        return Err(FigureError::Io(format!("{} is empty", path.display())));
    }
    let col = |name: &str| {
        cols.iter().position(|c| c == name).ok_or_else(|| FigureError::Io(format!("{} has no `{name}` column", path.display())))
    };
    let (si, ci, fi) = (col("search")?, col("cost")?, col("feasible")?);
    let mut rows = Vec::new();
    for (row, r) in reader.into_records().enumerate() {
        let r = r.map_err(at)?;
        let Some(search) = r.get(si).and_then(|x| x.trim().parse::<usize>().ok()) else {
            return Err(FigureError::Io(format!("{}: line {} is not an evaluation", path.display(), row + 2)));
        };
        let cost = r.get(ci).and_then(|x| x.trim().parse().ok()).unwrap_or(f64::NAN);
        rows.push(Evaluation { search, cost, feasible: r.get(fi).map(str::trim) == Some("1") });
    }
    Ok(rows)
}

/// Each search's best cost so far against the evaluation number: from the manifest's moves
/// (its best may be a design another search evaluated), or without a manifest, the best of
/// its own feasible evaluations.
fn search_curves(rows: &[Evaluation], manifest: Option<&serde_json::Value>) -> Vec<(usize, Vec<(f64, f64)>)> {
    let cost_of = |id: u64| rows.get(id as usize).filter(|r| r.feasible).map_or(f64::NAN, |r| r.cost);
    let mut by_search: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (i, r) in rows.iter().enumerate().filter(|(_, r)| r.search > 0) {
        by_search.entry(r.search).or_default().push(i);
    }
    let mut out = Vec::new();
    for (&k, own) in &by_search {
        let (Some(&first), Some(&last)) = (own.first(), own.last()) else { continue };
        let info = manifest.map(|m| &m["searches"][k - 1]).filter(|v| v.is_object());
        let mut curve = Vec::new();
        match info.and_then(|v| Some((v["start"].as_u64()?, v["moves"].as_array()?))) {
            Some((start, moves)) => {
                let mut best = cost_of(start);
                curve.push((first as f64, best));
                for m in moves {
                    let (Some(done), Some(id)) = (m[0].as_u64(), m[1].as_u64()) else { continue };
                    let x = done.saturating_sub(1) as f64;
                    curve.push((x, best));
                    best = cost_of(id);
                    curve.push((x, best));
                }
                curve.push((last as f64, best));
            }
            None => {
                let mut best = f64::INFINITY;
                for &i in own {
                    if rows[i].feasible {
                        best = best.min(rows[i].cost);
                    }
                    if best.is_finite() {
                        curve.push((i as f64, best));
                    }
                }
            }
        }
        out.push((k, curve));
    }
    out
}

/// The convergence of an `rdaa optimize` run: the cost of every starting design (feasible
/// ones in colour, infeasible ones in grey), and the best cost so far of each pattern
/// search, against the evaluation number. The y axis holds every point drawn.
pub fn optimize_plot(results: &Path, dir: &Path) -> Result<Drawn, FigureError> {
    let rows = read_trace(&results.join("trace.csv"))?;
    let manifest: Option<serde_json::Value> =
        std::fs::read_to_string(results.join("optimize.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
    let unit = manifest
        .as_ref()
        .and_then(|m| {
            let at = m["columns"].as_array()?.iter().position(|c| c == "cost")?;
            m["units"][at].as_str().map(String::from)
        })
        .unwrap_or_default();
    // The name goes into a file name: keep it to letters, digits, `_`, `-` and `.`.
    let name = manifest.as_ref().and_then(|m| m["sweep"].as_str().map(String::from)).unwrap_or_else(|| "optimize".into());
    let name: String =
        plot::clip_chars(&name, 80).chars().map(|c| if c.is_alphanumeric() || "_-.".contains(c) { c } else { '_' }).collect();
    let starts = |feasible: bool| -> Vec<(f64, f64)> {
        rows.iter().enumerate().filter(|(_, r)| r.search == 0 && r.feasible == feasible).map(|(i, r)| (i as f64, r.cost)).collect()
    };
    let (good, bad) = (starts(true), starts(false));
    let curves = search_curves(&rows, manifest.as_ref());
    let all = || good.iter().chain(&bad).chain(curves.iter().flat_map(|c| &c.1)).map(|p| p.1).filter(|c| c.is_finite());
    let (lo, hi) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| (a.min(c), b.max(c)));
    let y_log = lo > 0.0 && hi / lo > LOG_RATIO;
    let y_range = (lo.is_finite() && hi.is_finite()).then(|| padded(lo, hi, y_log)).flatten();
    let unplottable = good.iter().chain(&bad).filter(|p| !p.1.is_finite() || (y_log && p.1 <= 0.0)).count();
    let mut series = Vec::new();
    if !bad.is_empty() {
        let label = format!("infeasible starting designs ({})", bad.len());
        series.push(Series { style: Style::Points, color: Some("#b0b0b0".into()), ..Series::new(label, bad) });
    }
    let label = format!("feasible starting designs ({})", good.len());
    series.push(Series { style: Style::Points, color: Some(plot::PALETTE[0].into()), ..Series::new(label, good) });
    for (k, s) in curves {
        series.push(Series {
            width: 2.0,
            color: Some(plot::PALETTE[1 + (k - 1) % (plot::PALETTE.len() - 2)].into()),
            ..Series::new(format!("search {k}"), s)
        });
    }
    let mut warnings = Vec::new();
    if unplottable > 0 {
        warnings.push(format!("{unplottable} starting designs have a cost that cannot be drawn (not finite) and are left out"));
    }
    let best = rows.iter().filter(|r| r.feasible && r.cost.is_finite()).map(|r| r.cost).fold(f64::INFINITY, f64::min);
    let best = if best.is_finite() {
        format!(" (best {}{})", plot::compact(best), if unit.is_empty() || unit == "1" { String::new() } else { format!(" {unit}") })
    } else {
        " (no feasible design)".to_string()
    };
    let chart = LineChart {
        title: format!("Optimization of {name}: best cost so far{best}"),
        x_label: "Evaluation".into(),
        y_label: match (unit.as_str(), y_log) {
            ("" | "1", false) => "Cost".into(),
            ("" | "1", true) => "Cost, log scale".into(),
            (u, false) => format!("Cost ({u})"),
            (u, true) => format!("Cost ({u}), log scale"),
        },
        series,
        legend: Legend::TopRight,
        y_range,
        y_log,
        ..LineChart::default()
    };
    let paths = write_figure(dir, &format!("optimize_{name}"), plot::line_chart_svg(&chart, W, H))?;
    Ok(Drawn { paths, warnings })
}

/// `lo..hi` with 5 % of room each side (in log space on a log axis), or `None` when the span
/// is not drawable (the chart then picks its own).
fn padded(lo: f64, hi: f64, log: bool) -> Option<(f64, f64)> {
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let pad = 0.05 * (b - a);
        return Some((10f64.powf(a - pad), 10f64.powf(b + pad)));
    }
    let pad = 0.05 * (hi - lo);
    let r = (lo - pad, hi + pad);
    (r.0.is_finite() && r.1.is_finite() && r.1 > r.0).then_some(r)
}
