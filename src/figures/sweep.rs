//! The normalised parallel-coordinates plots of a sweep (thesis Figures 9.1-9.3), streamed
//! from `points.csv` twice so that memory stays flat whatever the sweep's size.

use std::cell::RefCell;
use std::collections::{BinaryHeap, HashMap, HashSet};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use super::{write_figure, Drawn, FigureError};
use crate::loader;
use crate::plot::{self, Axis, ParallelCoordinates, Scale};

/// What `rdaa plot sweep` draws.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// One more figure per entry, with the N cheapest feasible designs highlighted (each N
    /// at least 1; repeats are drawn once).
    pub tops: Vec<usize>,
    /// Leave infeasible designs out.
    pub feasible_only: bool,
    /// Columns drawn on a log axis whatever their span.
    pub log: Vec<String>,
}

const COLUMNS_NOT_DRAWN: [&str; 4] = ["point", "cost", "feasible", "violated"];

/// `points.csv`: its header, the columns drawn, and how many bytes of it are whole lines.
struct Points {
    path: PathBuf,
    cols: Vec<String>,
    axes: Vec<usize>,
    cost: usize,
    feasible: usize,
    /// Bytes up to and including the last newline: a sweep appends whole lines, so anything
    /// after it is a line cut off by a kill (or still being written) and is left out.
    complete: u64,
    torn: bool,
    /// Per axis, the levels of a text column (a table input the sweep varies), in the
    /// sweep's order (from `sweep.json`), then any other text in the order it comes; empty
    /// for a numeric column. A text value is drawn as its level's index.
    levels: RefCell<Vec<Vec<String>>>,
}

/// A row of points.csv: (row number, axis values, cost, feasible).
type Row = (u64, Vec<f64>, f64, bool);

fn io_error(path: &Path, e: &std::io::Error) -> FigureError {
    FigureError::Io(format!("cannot read {}: {}", path.display(), loader::io_reason(e)))
}

/// The length of `file` up to and including its last newline.
fn complete_length(file: &mut File, path: &Path) -> Result<(u64, bool), FigureError> {
    let len = file.metadata().map_err(|e| io_error(path, &e))?.len();
    let mut end = len;
    let mut buf = vec![0u8; 64 * 1024];
    while end > 0 {
        let start = end.saturating_sub(buf.len() as u64);
        let chunk = &mut buf[..(end - start) as usize];
        file.seek(SeekFrom::Start(start)).and_then(|_| file.read_exact(chunk)).map_err(|e| io_error(path, &e))?;
        if let Some(i) = chunk.iter().rposition(|&b| b == b'\n') {
            return Ok((start + i as u64 + 1, start + i as u64 + 1 < len));
        }
        end = start;
    }
    Ok((0, len > 0))
}

impl Points {
    fn open(results: &Path) -> Result<Points, FigureError> {
        let path = results.join("points.csv");
        let mut file = File::open(&path).map_err(|e| io_error(&path, &e))?;
        let (complete, torn) = complete_length(&mut file, &path)?;
        if complete == 0 {
            return Err(FigureError::Io(format!("{} has no complete header line", path.display())));
        }
        let mut p = Points { path, cols: Vec::new(), axes: Vec::new(), cost: 0, feasible: 0, complete, torn, levels: RefCell::default() };
        let mut reader = p.reader()?;
        p.cols = reader.headers().map_err(|e| p.csv_error(&e))?.iter().map(String::from).collect();
        let col = |name: &str| {
            p.cols.iter().position(|c| c == name).ok_or_else(|| FigureError::Io(format!("{} has no `{name}` column", p.path.display())))
        };
        (p.cost, p.feasible) = (col("cost")?, col("feasible")?);
        p.axes = (0..p.cols.len()).filter(|i| !COLUMNS_NOT_DRAWN.contains(&p.cols[*i].as_str())).collect();
        let listed = manifest_levels(results);
        let levels = p.axes.iter().map(|&i| listed.get(&p.cols[i]).cloned().unwrap_or_default()).collect();
        p.levels = RefCell::new(levels);
        Ok(p)
    }

    /// A reader over the whole lines only.
    fn reader(&self) -> Result<csv::Reader<std::io::Take<BufReader<File>>>, FigureError> {
        let file = File::open(&self.path).map_err(|e| io_error(&self.path, &e))?;
        Ok(csv::ReaderBuilder::new().has_headers(true).from_reader(BufReader::new(file).take(self.complete)))
    }

    fn csv_error(&self, e: &csv::Error) -> FigureError {
        let line = e.position().map(|p| format!(" line {}", p.line())).unwrap_or_default();
        let what = match e.kind() {
            csv::ErrorKind::UnequalLengths { expected_len, len, .. } => {
                format!("has {len} fields where the header has {expected_len}")
            }
            _ => e.to_string(),
        };
        FigureError::Io(format!("{}{line}: {what}", self.path.display()))
    }

    /// A field of axis `k` as drawn: a number, or the index of its level on a text axis.
    fn value(&self, field: &str, k: usize) -> f64 {
        let mut levels = self.levels.borrow_mut();
        let text = field.trim();
        if levels[k].is_empty() {
            if let Ok(x) = text.parse::<f64>() {
                return x;
            }
            if text.is_empty() {
                return f64::NAN;
            }
        }
        let at = levels[k].iter().position(|l| l == field).unwrap_or_else(|| {
            levels[k].push(field.to_string());
            levels[k].len() - 1
        });
        at as f64
    }

    /// Every whole row in order.
    fn rows(&self) -> Result<impl Iterator<Item = Result<Row, FigureError>> + '_, FigureError> {
        let reader = self.reader()?;
        let num = |r: &csv::StringRecord, i: usize| r.get(i).and_then(|x| x.trim().parse::<f64>().ok()).unwrap_or(f64::NAN);
        Ok(reader.into_records().enumerate().map(move |(row, r)| {
            let r = r.map_err(|e| self.csv_error(&e))?;
            let values = self.axes.iter().enumerate().map(|(k, &i)| self.value(r.get(i).unwrap_or(""), k)).collect();
            Ok((row as u64, values, num(&r, self.cost), r.get(self.feasible).map(str::trim) == Some("1")))
        }))
    }
}

/// A cost ordered by `total_cmp`, for the heap of the cheapest rows.
#[derive(Clone, Copy)]
struct OrdF(f64);
impl PartialEq for OrdF {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o).is_eq()
    }
}
impl Eq for OrdF {}
impl PartialOrd for OrdF {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for OrdF {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// Pass 1 over the rows: counts, the rows holding each axis's extremes (always drawn, so the
/// axis labels are the whole sweep's), and the cheapest feasible rows.
#[derive(Default)]
struct Survey {
    rows: u64,
    drawn: u64,
    feasible: u64,
    nonfinite: u64,
    extremes: HashSet<u64>,
    /// The cheapest feasible rows, cheapest first.
    ranked: Vec<u64>,
    /// The least value of each axis (to check a forced log axis).
    minima: Vec<f64>,
}

fn survey(p: &Points, opts: &SweepOptions, most: usize) -> Result<Survey, FigureError> {
    let n = p.axes.len();
    let mut ext: Vec<(f64, u64, f64, u64)> = vec![(f64::INFINITY, 0, f64::NEG_INFINITY, 0); n];
    let mut best: BinaryHeap<(OrdF, u64)> = BinaryHeap::new();
    let mut s = Survey::default();
    for r in p.rows()? {
        let (row, v, cost, feasible) = r?;
        s.rows += 1;
        s.feasible += u64::from(feasible);
        if opts.feasible_only && !feasible {
            continue;
        }
        s.drawn += 1;
        if v.iter().any(|x| !x.is_finite()) {
            s.nonfinite += 1;
            continue;
        }
        for (k, x) in v.iter().enumerate() {
            if *x < ext[k].0 {
                ext[k] = (*x, row, ext[k].2, ext[k].3);
            }
            if *x > ext[k].2 {
                ext[k] = (ext[k].0, ext[k].1, *x, row);
            }
        }
        if feasible && cost.is_finite() && most > 0 {
            best.push((OrdF(cost), row));
            if best.len() > most {
                best.pop();
            }
        }
    }
    s.extremes = ext.iter().filter(|e| e.0.is_finite()).flat_map(|e| [e.1, e.3]).collect();
    s.minima = ext.iter().map(|e| e.0).collect();
    let mut ranked = best.into_vec();
    ranked.sort();
    s.ranked = ranked.into_iter().map(|(_, r)| r).collect();
    Ok(s)
}

/// How many points the sweep's manifest says this folder should hold (`end - start`).
fn expected_points(results: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(results.join("sweep.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    Some(v["end"].as_u64()?.saturating_sub(v["start"].as_u64()?))
}

/// The levels `sweep.json` lists per text column (none in a folder written before they were
/// recorded: the levels are then taken in the order they come).
fn manifest_levels(results: &Path) -> HashMap<String, Vec<String>> {
    let Some(v) = std::fs::read_to_string(results.join("sweep.json")).ok().and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
    else {
        return HashMap::new();
    };
    let texts = |l: &serde_json::Value| l.as_array().map(|a| a.iter().filter_map(|x| x.as_str().map(String::from)).collect::<Vec<_>>());
    v["levels"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|c| Some((c["column"].as_str()?.to_string(), texts(&c["levels"])?)))
        .filter(|(_, l)| !l.is_empty())
        .collect()
}

fn units(results: &Path, n: usize) -> Vec<String> {
    std::fs::read_to_string(results.join("sweep.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["units"].as_array().map(|a| a.iter().map(|u| u.as_str().unwrap_or("").to_string()).collect()))
        .unwrap_or_else(|| vec![String::new(); n])
}

/// The columns `--log` names, as axis positions; each must exist and be positive.
fn forced_log(p: &Points, opts: &SweepOptions, s: &Survey) -> Result<HashSet<usize>, FigureError> {
    let mut out = HashSet::new();
    for name in &opts.log {
        let Some(k) = p.axes.iter().position(|&i| p.cols[i] == *name) else {
            let names: Vec<&str> = p.axes.iter().map(|&i| p.cols[i].as_str()).collect();
            let names = plot::clip_chars(&names.join(", "), 400);
            return Err(FigureError::Io(format!("--log {name}: {} has no such column; its columns are {names}", p.path.display())));
        };
        if !p.levels.borrow()[k].is_empty() {
            return Err(FigureError::Io(format!(
                "--log {name}: the column holds text (a table input's files), and a log axis needs numbers"
            )));
        }
        if s.minima[k].is_finite() && s.minima[k] <= 0.0 {
            return Err(FigureError::Io(format!(
                "--log {name}: the column has values down to {}, and a log axis needs every value above 0",
                s.minima[k]
            )));
        }
        out.insert(k);
    }
    Ok(out)
}

/// The normalised parallel-coordinates plots of a sweep: all designs (infeasible ones in grey
/// under the feasible ones), and one figure per `opts.tops` entry with the N cheapest
/// feasible designs highlighted on top.
pub fn sweep_plots(results: &Path, dir: &Path, opts: &SweepOptions) -> Result<Drawn, FigureError> {
    let p = Points::open(results)?;
    let mut tops: Vec<usize> = Vec::new();
    for &t in &opts.tops {
        if t == 0 {
            return Err(FigureError::Io("--top must be at least 1 (the main figure, without a highlight, is always drawn)".into()));
        }
        if !tops.contains(&t) {
            tops.push(t);
        }
    }
    let most = tops.iter().copied().max().unwrap_or(0);
    let s = survey(&p, opts, most)?;
    let logs = forced_log(&p, opts, &s)?;
    let mut warnings = Vec::new();
    let expected = expected_points(results);
    if p.torn || expected.is_some_and(|e| s.rows < e) {
        let of = expected.map_or(String::new(), |e| format!(" of the {} the sweep's sweep.json expects", group(e)));
        let cut = if p.torn { "; its last line is cut off and is left out" } else { "" };
        warnings.push(format!(
            "{} holds {} complete points{of}{cut}: the sweep was stopped or is still running (`rdaa sweep --resume` completes it); plotting the {} complete points",
            p.path.display(),
            group(s.rows),
            group(s.rows)
        ));
    }
    let (values, rank_of_line, infeasible) = gather(&p, opts, &s)?;
    let labels = axis_labels(&p, &units(results, p.cols.len()));
    let axes: Vec<Axis> = labels
        .into_iter()
        .zip(values)
        .enumerate()
        .map(|(k, (label, values))| Axis {
            label,
            values,
            scale: if logs.contains(&k) { Scale::Log } else { Scale::Auto },
            levels: p.levels.borrow()[k].clone(),
        })
        .collect();
    let lines = rank_of_line.len();
    let (base_label, muted_label, note) = legend(&s, opts, expected, every(&s, p.axes.len()));
    let mut figure = ParallelCoordinates {
        title: "Normalised parallel coordinates of the design sweep".into(),
        axes,
        lines,
        base_label,
        muted: infeasible,
        muted_label,
        note,
        ..ParallelCoordinates::default()
    };
    let mut paths = write_figure(dir, "sweep_parallel", plot::parallel_coordinates_svg(&figure, 1400, 760))?;
    for &top in &tops {
        let shown = top.min(s.ranked.len());
        figure.highlight = rank_of_line.iter().enumerate().filter(|(_, r)| r.is_some_and(|k| k < top)).map(|(i, _)| i).collect();
        (figure.title, figure.highlight_label) = match shown {
            0 => ("Normalised parallel coordinates: no feasible design to highlight".into(), String::new()),
            n if n < top => (
                format!(
                    "Normalised parallel coordinates: all {} feasible designs (of the {} asked for)",
                    group(n as u64),
                    group(top as u64)
                ),
                format!("all {} feasible designs", group(n as u64)),
            ),
            n => (
                format!("Normalised parallel coordinates: the {} lowest-cost feasible designs", group(n as u64)),
                format!("{} lowest cost, feasible", group(n as u64)),
            ),
        };
        paths.extend(write_figure(dir, &format!("sweep_parallel_top{top}"), plot::parallel_coordinates_svg(&figure, 1400, 760))?);
    }
    Ok(Drawn { paths, warnings })
}

/// Pass 2: the drawn rows (a deterministic subsample, every extreme and every ranked row):
/// their values per axis, their rank among the cheapest feasible, and which are infeasible.
type Gathered = (Vec<Vec<f64>>, Vec<Option<usize>>, Vec<usize>);

fn gather(p: &Points, opts: &SweepOptions, s: &Survey) -> Result<Gathered, FigureError> {
    let every = every(s, p.axes.len());
    let ranks: HashMap<u64, usize> = s.ranked.iter().enumerate().map(|(k, r)| (*r, k)).collect();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); p.axes.len()];
    let mut rank_of_line = Vec::new();
    let mut infeasible = Vec::new();
    for r in p.rows()? {
        let (row, v, _, feasible) = r?;
        let rank = ranks.get(&row).copied();
        if !(row % every == 0 || rank.is_some() || s.extremes.contains(&row)) {
            continue;
        }
        if v.iter().any(|x| !x.is_finite()) || (opts.feasible_only && !feasible) {
            continue;
        }
        if !feasible {
            infeasible.push(rank_of_line.len());
        }
        for (k, x) in v.into_iter().enumerate() {
            values[k].push(x);
        }
        rank_of_line.push(rank);
    }
    Ok((values, rank_of_line, infeasible))
}

fn axis_labels(p: &Points, units: &[String]) -> Vec<String> {
    p.axes
        .iter()
        .map(|&i| {
            let name = plot::clip_chars(&p.cols[i], plot::MAX_TEXT_CHARS);
            match units.get(i).map(String::as_str).unwrap_or("") {
                "" | "1" => name,
                u => format!("{name} ({})", plot::clip_chars(u, 40)),
            }
        })
        .collect()
}

/// The legend texts of the feasible (base) and infeasible (muted) sets, and a note on what
/// is left out.
fn legend(s: &Survey, opts: &SweepOptions, expected: Option<u64>, every: u64) -> (String, String, String) {
    let n = group(s.drawn);
    let (base, muted) = if opts.feasible_only && s.feasible == 0 {
        (String::new(), format!("no feasible design (--feasible leaves out all {} designs)", group(s.rows)))
    } else if opts.feasible_only {
        (format!("all {n} feasible designs"), String::new())
    } else if s.feasible == 0 {
        (String::new(), format!("infeasible: all {n} designs (no feasible design)"))
    } else if s.feasible == s.rows {
        (format!("feasible: all {n} designs"), String::new())
    } else {
        (format!("feasible: {} of all {n} designs", group(s.feasible)), format!("infeasible: {}", group(s.rows - s.feasible)))
    };
    let mut notes = Vec::new();
    if every > 1 {
        notes.push(format!("every {} design drawn, and each axis's extremes", plot::ordinal(every as usize)));
    }
    if let Some(e) = expected.filter(|e| s.rows < *e) {
        notes.push(format!("an incomplete sweep: {} of {} points", group(s.rows), group(e)));
    }
    if s.nonfinite > 0 {
        notes.push(format!("{} designs with non-finite values left out", group(s.nonfinite)));
    }
    (base, muted, notes.join("; "))
}

/// Every how many rows one is drawn: the drawn set (subsample + extremes + highlighted) must
/// fit the plot's own budget, or it would be subsampled twice.
fn every(s: &Survey, n_axes: usize) -> u64 {
    let budget = (plot::MAX_BASE_LINES as u64).saturating_sub((2 * n_axes as u64).saturating_add(s.ranked.len() as u64)).max(1000);
    s.drawn.div_ceil(budget).max(1)
}

fn group(n: u64) -> String {
    plot::group_thousands(n as usize)
}
