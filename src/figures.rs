//! The figures rdaa draws: the thesis's hover analysis, mission profiles, and the
//! parallel-coordinates plots of a sweep. Data comes from the model modules and results;
//! drawing is `plot`'s job. Each figure is written as SVG and PNG.

use std::collections::BinaryHeap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use crate::check::{MissionData, ModelFn};
use crate::loader::{self, SearchPath};
use crate::plot::{self, Annotation, Axis, Legend, LineChart, ParallelCoordinates, Series, Style};

const W: u32 = 900;
const H: u32 = 600;

/// Writes `name.svg` and `name.png` into `dir` (atomically, together).
fn write_figure(dir: &Path, name: &str, svg: String) -> Result<Vec<PathBuf>, String> {
    let png = plot::svg_to_png(&svg, 1.5)?;
    let (s, p) = (format!("{name}.svg"), format!("{name}.png"));
    crate::output::write_atomically(dir, &[(s.as_str(), svg.into_bytes()), (p.as_str(), png)])
}

fn model(id: &str, search: &SearchPath) -> Result<crate::syntax::ast::Model, String> {
    let (world, diags) = loader::load_module(id, search);
    match world.models.get(id) {
        Some(m) if diags.is_empty() => Ok(m.item.clone()),
        _ => Err(format!("cannot load model `{id}`: {}", crate::diag::render(&world.sources, &diags).trim())),
    }
}

/// The thesis's hover analysis (App. F "POWER LOADING AND DISK LOADING"): power loading vs
/// disk loading, C_P vs C_T for k = 1 and 1.15 with C_d0 = 0.01, and figure of merit vs
/// C_T, for the printed rotor (R = 0.3 m, 4 blades, chord 0.08 m, 960 Kv at 12.6 V in
/// hover, rho = 1.2163894 kg/m^3), sweeping v_i from 0 to 50 m/s in steps of 0.0625.
pub fn hover_analysis(dir: &Path, search: &SearchPath) -> Result<Vec<PathBuf>, String> {
    let rel = ModelFn::new(&model("thesis.hover_relations", search)?, &["radius", "v_i", "rho", "omega", "blades", "chord"])
        .map_err(|d| format!("{d:?}"))?;
    let speed = ModelFn::new(&model("thesis.rotor_speed", search)?, &["Kv", "battery", "radius", "a"]).map_err(|d| format!("{d:?}"))?;
    let mut scratch = Vec::new();
    let rpm_per_volt = 2.0 * std::f64::consts::PI / 60.0;
    let sp = speed.eval(&[960.0 * rpm_per_volt, 12.6, 0.3, 339.377285450868], &mut scratch);
    // The modules come from the search path, which the user controls: a module without the
    // outputs this figure needs is an error, not a crash.
    let missing = |m: &str, n: &str| format!("model `{m}` (on the search path) has no output `{n}`, which `plot hover` needs");
    let omega = sp[speed.output("omega").ok_or_else(|| missing("thesis.rotor_speed", "omega"))?];
    let col = |n: &str| rel.output(n).ok_or_else(|| missing("thesis.hover_relations", n));
    let (dl, pl, ct, cp, cp1, cp115, fm, fm1, fm115) = (
        col("disk_loading")?,
        col("power_loading")?,
        col("C_T")?,
        col("C_P")?,
        col("C_P_k1")?,
        col("C_P_k115")?,
        col("FM_simple")?,
        col("FM_k1")?,
        col("FM_k115")?,
    );
    let rows: Vec<Vec<f64>> = (0..=800).map(|i| rel.eval(&[0.3, i as f64 * 0.0625, 1.2163894, omega, 4.0, 0.08], &mut scratch)).collect();
    let pts = |x: usize, y: usize, ys: f64| rows.iter().map(|r| (r[x], r[y] * ys)).collect::<Vec<_>>();
    let mut out = Vec::new();
    let c1 = LineChart {
        title: "Power Loading (N/kW) vs Effective Disk Loading (N/m^2)".into(),
        x_label: "Effective Disk Loading (N/m^2)".into(),
        y_label: "Power Loading (N/kW)".into(),
        x_range: Some((300.0, 450.0)),
        y_range: Some((0.0, 100.0)),
        series: vec![Series::new("Ideal momentum theory, R = 0.3 m", pts(dl, pl, 1000.0))],
        legend: Legend::TopRight,
        annotations: Vec::new(),
    };
    out.extend(write_figure(dir, "hover_power_loading", plot::line_chart_svg(&c1, W, H))?);
    let c2 = LineChart {
        title: "Power Coefficient (C_P) vs Thrust Coefficient (C_T)".into(),
        x_label: "Thrust Coefficient (C_T)".into(),
        y_label: "Power Coefficient (C_P)".into(),
        x_range: Some((0.0, 0.01)),
        y_range: Some((0.0, rows.iter().filter(|r| r[ct] <= 0.01).map(|r| r[cp115]).fold(0.0f64, f64::max) * 1.1)),
        series: vec![
            Series { style: Style::Dashed, ..Series::new("Simplified Momentum Theory", pts(ct, cp, 1.0)) },
            Series {
                style: Style::Dotted,
                width: 2.5,
                ..Series::new("Modified Momentum Theory, k = 1, C_d0 = 0.01 (Ideal Losses)", pts(ct, cp1, 1.0))
            },
            Series::new("Modified Momentum Theory, k = 1.15, C_d0 = 0.01 (Non-Ideal Losses)", pts(ct, cp115, 1.0)),
        ],
        legend: Legend::TopLeft,
        annotations: Vec::new(),
    };
    out.extend(write_figure(dir, "hover_cp_vs_ct", plot::line_chart_svg(&c2, W, H))?);
    let c3 = LineChart {
        title: "Figure of Merit, FM vs Thrust Coefficient, C_T".into(),
        x_label: "Thrust Coefficient, C_T".into(),
        y_label: "Figure of Merit, FM".into(),
        x_range: Some((0.0, 0.025)),
        y_range: Some((0.0, 1.05)),
        series: vec![
            Series::new("Maximum FM = 1", pts(ct, fm, 1.0)),
            Series {
                style: Style::Dotted,
                width: 2.5,
                ..Series::new("Modified Momentum Theory, k = 1, C_d0 = 0.01 (Ideal Losses)", pts(ct, fm1, 1.0))
            },
            Series::new("Modified Momentum Theory, k = 1.15, C_d0 = 0.01 (Non-Ideal Losses)", pts(ct, fm115, 1.0)),
            Series {
                style: Style::Dashed,
                color: Some("#555555".into()),
                ..Series::new("FM = 1/k", vec![(0.0, 1.0 / 1.15), (0.025, 1.0 / 1.15)])
            },
        ],
        legend: Legend::BottomRight,
        annotations: Vec::new(),
    };
    out.extend(write_figure(dir, "hover_figure_of_merit", plot::line_chart_svg(&c3, W, H))?);
    Ok(out)
}

/// One profile per mission: altitude against distance flown over the ground, legs labelled.
pub fn mission_profiles(dir: &Path, missions: &[MissionData]) -> Result<Vec<PathBuf>, String> {
    let mut out = Vec::new();
    for m in missions {
        let mut pts = vec![(0.0, m.legs.first().map_or(0.0, |l| l.z_start))];
        let mut notes = Vec::new();
        let mut s = 0.0;
        for l in &m.legs {
            let x0 = s;
            s += l.horizontal;
            pts.push((s, l.z_end));
            let label = if l.label.is_empty() { format!("leg {}", l.index) } else { format!("{}: {}", l.index, l.label) };
            let mins = l.duration / 60.0;
            notes.push(Annotation { x: (x0 + s) / 2.0, y: (l.z_start + l.z_end) / 2.0, text: format!("{label} ({} min)", trim(mins)) });
        }
        let top = pts.iter().map(|p| p.1).fold(0.0f64, f64::max).max(1.0);
        // Labels of legs close together are staggered so they do not overlap.
        for i in 1..notes.len() {
            let (px, py) = (notes[i - 1].x, notes[i - 1].y);
            if (notes[i].x - px).abs() < 0.12 * s.max(1.0) && (notes[i].y - py).abs() < 0.06 * top {
                notes[i].y = py - 0.08 * top;
            }
        }
        let chart = LineChart {
            title: if m.title.is_empty() { format!("Mission profile: {}", m.name) } else { format!("Mission profile: {}", m.title) },
            x_label: "Distance over ground (m)".into(),
            y_label: "Altitude (m)".into(),
            x_range: Some((0.0, s.max(1.0))),
            y_range: Some((0.0, top * 1.25)),
            series: vec![Series { markers: true, width: 2.0, ..Series::new(format!("{} ({} legs)", m.name, m.legs.len()), pts) }],
            legend: Legend::BottomRight,
            annotations: notes,
        };
        out.extend(write_figure(dir, &format!("mission_{}", m.name), plot::line_chart_svg(&chart, W, H))?);
    }
    Ok(out)
}

fn trim(x: f64) -> String {
    let s = format!("{x:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The normalised parallel-coordinates plots of a sweep (thesis Figures 9.1-9.3): all
/// designs, and the `top` cheapest feasible designs highlighted on top, one figure per entry
/// of `tops` (0 = no highlight).
pub fn sweep_plots(results: &Path, dir: &Path, tops: &[usize], feasible_only: bool) -> Result<Vec<PathBuf>, String> {
    let path = results.join("points.csv");
    let open = || std::fs::File::open(&path).map_err(|e| format!("cannot read {}: {}", path.display(), loader::io_reason(&e)));
    let mut lines = BufReader::new(open()?).lines();
    let head = lines.next().ok_or("points.csv is empty")?.map_err(|e| e.to_string())?;
    let cols: Vec<String> = head.split(',').map(String::from).collect();
    let skip = ["point", "cost", "feasible", "violated"];
    let axes: Vec<usize> = (0..cols.len()).filter(|i| !skip.contains(&cols[*i].as_str())).collect();
    let (ci, fi) = (
        cols.iter().position(|c| c == "cost").ok_or("no cost column")?,
        cols.iter().position(|c| c == "feasible").ok_or("no feasible column")?,
    );
    let units: Vec<String> = std::fs::read_to_string(results.join("sweep.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["units"].as_array().map(|a| a.iter().map(|u| u.as_str().unwrap_or("").to_string()).collect()))
        .unwrap_or_else(|| vec![String::new(); cols.len()]);
    // Pass 1: count, per-axis extremes (their rows are always drawn, so the axis labels are
    // the whole sweep's), and the cheapest feasible rows.
    let maxtop = tops.iter().copied().max().unwrap_or(0);
    let mut total = 0u64;
    let mut nonfinite = 0u64;
    let mut ext: Vec<(f64, u64, f64, u64)> = vec![(f64::INFINITY, 0, f64::NEG_INFINITY, 0); axes.len()];
    let mut best: BinaryHeap<(OrdF, u64)> = BinaryHeap::new();
    let parse = |l: &str| -> (Vec<f64>, f64, bool) {
        let f: Vec<&str> = l.split(',').collect();
        let v = axes.iter().map(|i| f.get(*i).and_then(|x| x.parse().ok()).unwrap_or(f64::NAN)).collect();
        (v, f.get(ci).and_then(|x| x.parse().ok()).unwrap_or(f64::NAN), f.get(fi) == Some(&"1"))
    };
    for (row, l) in lines.enumerate() {
        let l = l.map_err(|e| e.to_string())?;
        let (v, cost, feasible) = parse(&l);
        if feasible_only && !feasible {
            continue;
        }
        total += 1;
        if v.iter().any(|x| !x.is_finite()) {
            nonfinite += 1;
            continue;
        }
        for (k, x) in v.iter().enumerate() {
            if *x < ext[k].0 {
                ext[k].0 = *x;
                ext[k].1 = row as u64;
            }
            if *x > ext[k].2 {
                ext[k].2 = *x;
                ext[k].3 = row as u64;
            }
        }
        if feasible && cost.is_finite() && maxtop > 0 {
            best.push((OrdF(cost), row as u64));
            if best.len() > maxtop {
                best.pop();
            }
        }
    }
    let mut ranked: Vec<(OrdF, u64)> = best.into_vec();
    ranked.sort();
    // The drawn set (subsample + extremes + highlighted) must fit the plot's own budget, or
    // it would be subsampled twice.
    let budget = (plot::MAX_BASE_LINES as u64).saturating_sub((2 * axes.len() as u64).saturating_add(maxtop as u64)).max(1000);
    let every = total.div_ceil(budget).max(1);
    let keep_extreme: std::collections::HashSet<u64> = ext.iter().flat_map(|e| [e.1, e.3]).collect();
    let top_rows: std::collections::HashMap<u64, usize> = ranked.iter().enumerate().map(|(k, (_, r))| (*r, k)).collect();
    // Pass 2: the drawn rows.
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); axes.len()];
    let mut rank_of_line: Vec<Option<usize>> = Vec::new();
    let mut lines = BufReader::new(open()?).lines();
    lines.next();
    for (row, l) in lines.enumerate() {
        let row = row as u64;
        let rank = top_rows.get(&row).copied();
        if !(row % every == 0 || rank.is_some() || keep_extreme.contains(&row)) {
            continue;
        }
        let l = l.map_err(|e| e.to_string())?;
        let (v, _, feasible) = parse(&l);
        if v.iter().any(|x| !x.is_finite()) || (feasible_only && !feasible) {
            continue;
        }
        for (k, x) in v.into_iter().enumerate() {
            values[k].push(x);
        }
        rank_of_line.push(rank);
    }
    let labels: Vec<String> = axes
        .iter()
        .map(|i| {
            let u = units.get(*i).map(|s| s.as_str()).unwrap_or("");
            if u.is_empty() || u == "1" {
                cols[*i].clone()
            } else {
                format!("{} ({u})", cols[*i])
            }
        })
        .collect();
    let which = if feasible_only { "feasible designs" } else { "designs" };
    let shown = if every > 1 { format!("every {}th of {} {which}", every, group(total)) } else { format!("all {} {which}", group(total)) };
    let skipped = if nonfinite > 0 { format!("; {} with non-finite values left out", group(nonfinite)) } else { String::new() };
    let mut out = Vec::new();
    for &top in tops {
        let highlight: Vec<usize> = rank_of_line.iter().enumerate().filter(|(_, r)| r.is_some_and(|k| k < top)).map(|(i, _)| i).collect();
        let p = ParallelCoordinates {
            title: if top == 0 {
                "Normalised parallel coordinates of the design sweep".into()
            } else {
                format!("Normalised parallel coordinates: the {} lowest-cost feasible designs", group(top as u64))
            },
            axes: labels.iter().zip(&values).map(|(l, v)| Axis { label: l.clone(), values: v.clone() }).collect(),
            lines: rank_of_line.len(),
            highlight,
            highlight_label: format!("{} lowest cost, feasible", group(top as u64)),
            base_label: format!("{shown}{skipped}"),
        };
        let name = if top == 0 { "sweep_parallel".to_string() } else { format!("sweep_parallel_top{top}") };
        out.extend(write_figure(dir, &name, plot::parallel_coordinates_svg(&p, 1400, 760))?);
    }
    Ok(out)
}

fn group(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[derive(PartialEq, PartialOrd, Clone, Copy)]
struct OrdF(f64);
impl Eq for OrdF {}
impl Ord for OrdF {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// The convergence of an `rdaa optimize` run: the cost of every feasible starting design,
/// and the best cost so far of each pattern search, against the evaluation number.
pub fn optimize_plot(results: &Path, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let path = results.join("trace.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {}", path.display(), loader::io_reason(&e)))?;
    let mut lines = text.lines();
    let cols: Vec<&str> = lines.next().ok_or_else(|| format!("{} is empty", path.display()))?.split(',').collect();
    let col = |name: &str| cols.iter().position(|c| *c == name).ok_or_else(|| format!("{} has no `{name}` column", path.display()));
    let (si, ci, fi) = (col("search")?, col("cost")?, col("feasible")?);
    // Per evaluation (its row number): the search that made it and its cost (+inf when
    // infeasible).
    let mut rows: Vec<(usize, f64)> = Vec::new();
    for (row, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        let Some(search) = f.get(si).and_then(|x| x.parse::<usize>().ok()) else {
            return Err(format!("{}: line {} is not an evaluation", path.display(), row + 2));
        };
        let cost = if f.get(fi) == Some(&"1") { f.get(ci).and_then(|x| x.parse().ok()).unwrap_or(f64::NAN) } else { f64::INFINITY };
        rows.push((search, cost));
    }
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
    let name: String = name.chars().map(|c| if c.is_alphanumeric() || "_-.".contains(c) { c } else { '_' }).collect();
    let cost_of = |id: u64| rows.get(id as usize).map_or(f64::NAN, |r| r.1);
    let starts: Vec<(f64, f64)> =
        rows.iter().enumerate().filter(|(_, r)| r.0 == 0 && r.1.is_finite()).map(|(i, r)| (i as f64, r.1)).collect();
    // The searches that occur, in order (a trace names each by its number).
    let mut by_search: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
    for (i, r) in rows.iter().enumerate().filter(|(_, r)| r.0 > 0) {
        by_search.entry(r.0).or_default().push(i);
    }
    let mut searches: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
    for (&k, own) in &by_search {
        let (Some(&first), Some(&last)) = (own.first(), own.last()) else { continue };
        let info = manifest.as_ref().map(|m| &m["searches"][k - 1]).filter(|v| v.is_object());
        let mut curve = Vec::new();
        match info.and_then(|v| Some((v["start"].as_u64()?, v["moves"].as_array()?))) {
            // The search's own moves: its best may be a design another search evaluated.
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
            // Without the manifest: the best of the search's own evaluations so far.
            None => {
                let mut best = f64::INFINITY;
                for &i in own {
                    best = best.min(rows[i].1);
                    if best.is_finite() {
                        curve.push((i as f64, best));
                    }
                }
            }
        }
        searches.push((k, curve));
    }
    // The y axis spans the searches (their starts at the top), so that their progress is
    // visible; costlier starting designs fall off the top.
    let lo = searches.iter().flat_map(|s| &s.1).chain(&starts).map(|p| p.1).filter(|c| c.is_finite()).fold(f64::INFINITY, f64::min);
    let hi = searches.iter().filter_map(|s| s.1.first().map(|p| p.1)).filter(|c| c.is_finite()).fold(f64::NEG_INFINITY, f64::max);
    let hi = if hi.is_finite() { hi } else { starts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max) };
    let y_range = (lo.is_finite() && hi > lo).then(|| (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)));
    let mut series = vec![Series { style: Style::Points, ..Series::new(format!("starting designs ({} feasible)", starts.len()), starts) }];
    for (k, s) in searches {
        series.push(Series { width: 2.0, ..Series::new(format!("search {k}"), s) });
    }
    let chart = LineChart {
        title: format!("Optimization of {name}: best cost so far"),
        x_label: "Evaluation".into(),
        y_label: if unit.is_empty() || unit == "1" { "Cost".into() } else { format!("Cost ({unit})") },
        series,
        legend: Legend::TopRight,
        y_range,
        ..LineChart::default()
    };
    write_figure(dir, &format!("optimize_{name}"), plot::line_chart_svg(&chart, W, H))
}
