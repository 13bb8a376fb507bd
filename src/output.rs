//! Results as tables: `legs` and `missions`, written as CSV or JSON, atomically.
//!
//! Numbers are written with Rust's shortest round-trip formatting, so reading a CSV back
//! gives the exact `f64` the engine computed.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::exec::CaseResult;
use crate::study::Study;

/// A column-major-free, row-based table with typed cells.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    pub columns: Vec<(String, String)>,
    pub rows: Vec<Vec<Cell>>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    Text(String),
    Int(i64),
    Num(f64),
}

impl Cell {
    pub fn csv(&self) -> String {
        match self {
            Cell::Text(s) => s.clone(),
            Cell::Int(i) => i.to_string(),
            Cell::Num(x) => fmt_f64(*x),
        }
    }
    fn json(&self) -> serde_json::Value {
        match self {
            Cell::Text(s) => serde_json::Value::String(s.clone()),
            Cell::Int(i) => serde_json::Value::from(*i),
            Cell::Num(x) => serde_json::Number::from_f64(*x).map(serde_json::Value::Number).unwrap_or(serde_json::Value::Null),
        }
    }
}

/// Shortest representation that reads back to the same bits.
pub fn fmt_f64(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{x:?}")
    }
}

fn display(v: f64, scale: f64, offset: f64) -> f64 {
    if scale == 1.0 && offset == 0.0 {
        v
    } else {
        (v - offset) / scale
    }
}

/// The per-leg table.
pub fn legs_table(study: &Study, results: &[CaseResult]) -> Table {
    let mut t = Table::default();
    for (c, u) in [
        ("case", ""),
        ("geometry", ""),
        ("mission", ""),
        ("leg", ""),
        ("kind", ""),
        ("label", ""),
        ("duration_s", "s"),
        ("length_m", "m"),
        ("speed_m_s", "m/s"),
        ("vrate_m_s", "m/s"),
        ("fpa_deg", "deg"),
    ] {
        t.columns.push((c.into(), u.into()));
    }
    let extra = output_columns(study, &mut t);
    for (case, r) in study.cases.iter().zip(results) {
        let p = &study.programs[case.program];
        let m = &study.missions[case.mission];
        for (leg, vals) in m.legs.iter().zip(&r.legs) {
            let mut row = vec![
                Cell::Text(case.case.clone()),
                Cell::Text(case.geometry.clone()),
                Cell::Text(m.name.clone()),
                Cell::Int(leg.index as i64),
                Cell::Text(leg.kind.name().into()),
                Cell::Text(leg.label.clone()),
                Cell::Num(leg.duration),
                Cell::Num(leg.length),
                Cell::Num(leg.speed),
                Cell::Num(leg.vrate),
                Cell::Num(leg.fpa.to_degrees()),
            ];
            row.extend(fill(p, vals, &extra));
            t.rows.push(row);
        }
    }
    t
}

/// The per-mission table.
pub fn missions_table(study: &Study, results: &[CaseResult]) -> Table {
    let mut t = Table::default();
    for (c, u) in [("case", ""), ("geometry", ""), ("mission", ""), ("legs", ""), ("duration_s", "s"), ("steps", "")] {
        t.columns.push((c.into(), u.into()));
    }
    let extra = output_columns(study, &mut t);
    for (case, r) in study.cases.iter().zip(results) {
        let p = &study.programs[case.program];
        let m = &study.missions[case.mission];
        let mut row = vec![
            Cell::Text(case.case.clone()),
            Cell::Text(case.geometry.clone()),
            Cell::Text(m.name.clone()),
            Cell::Int(m.legs.len() as i64),
            Cell::Num(m.legs.iter().map(|l| l.duration).sum()),
            Cell::Int(r.steps as i64),
        ];
        row.extend(fill(p, &r.mission, &extra));
        t.rows.push(row);
    }
    t
}

/// Union of output names over all pipelines, in first-seen order, each shown in the unit of
/// its first definition (the checker makes sure every pipeline's output of that name has the
/// same dimension).
fn output_columns(study: &Study, t: &mut Table) -> Vec<(String, f64, f64)> {
    let mut cols: Vec<(String, f64, f64)> = Vec::new();
    for p in &study.programs {
        for o in &p.outputs {
            if !cols.iter().any(|c| c.0 == o.name) {
                cols.push((o.name.clone(), o.scale, o.offset));
                t.columns.push((o.name.clone(), o.unit.clone()));
            }
        }
    }
    cols
}

fn fill(p: &crate::study::Program, vals: &[f64], cols: &[(String, f64, f64)]) -> Vec<Cell> {
    cols.iter()
        .map(|(n, scale, offset)| match p.outputs.iter().position(|o| &o.name == n) {
            Some(i) => Cell::Num(display(vals[i], *scale, *offset)),
            None => Cell::Text(String::new()),
        })
        .collect()
}

pub fn to_csv(t: &Table) -> Vec<u8> {
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    w.write_record(t.columns.iter().map(|c| c.0.as_str())).expect("writing to memory");
    for r in &t.rows {
        w.write_record(r.iter().map(Cell::csv)).expect("writing to memory");
    }
    w.into_inner().expect("writing to memory")
}

pub fn to_json(t: &Table) -> Vec<u8> {
    let cols: Vec<serde_json::Value> = t.columns.iter().map(|(n, u)| serde_json::json!({"name": n, "unit": u})).collect();
    let rows: Vec<serde_json::Value> = t
        .rows
        .iter()
        .map(|r| {
            let mut o = serde_json::Map::new();
            for ((n, _), c) in t.columns.iter().zip(r) {
                o.insert(n.clone(), c.json());
            }
            serde_json::Value::Object(o)
        })
        .collect();
    let mut v = serde_json::to_vec_pretty(&serde_json::json!({"columns": cols, "rows": rows})).expect("serialising to memory");
    v.push(b'\n');
    v
}

/// Writes several files as one result: every file is first written and synced under a
/// temporary name in the same folder; then the previous files are moved aside, the new ones
/// renamed into place, and the old ones deleted. If any step fails, the new files are
/// removed and the previous ones restored, so the folder holds either the whole previous
/// result or the whole new one, never a mix or a partial file.
pub fn write_atomically(dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create output folder {}: {}", dir.display(), crate::loader::io_reason(&e)))?;
    let pid = std::process::id();
    let mut temps: Vec<(PathBuf, PathBuf)> = Vec::new();
    let remove_all = |paths: &mut dyn Iterator<Item = &PathBuf>| {
        for p in paths {
            let _ = std::fs::remove_file(p);
        }
    };
    for (name, bytes) in files {
        let target = dir.join(name);
        if target.is_dir() {
            remove_all(&mut temps.iter().map(|t| &t.0));
            return Err(format!("{} is a folder; cannot write results there", target.display()));
        }
        let tmp = dir.join(format!(".{name}.tmp-{pid}"));
        let res = (|| -> std::io::Result<()> {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(bytes)?;
            f.sync_all()
        })();
        if let Err(e) = res {
            let _ = std::fs::remove_file(&tmp);
            remove_all(&mut temps.iter().map(|t| &t.0));
            return Err(format!("cannot write {}: {}", tmp.display(), crate::loader::io_reason(&e)));
        }
        temps.push((tmp, target));
    }
    // Move the previous result aside, then put the new one in place.
    let mut backups: Vec<(PathBuf, PathBuf)> = Vec::new();
    let mut placed: Vec<PathBuf> = Vec::new();
    let mut failure = None;
    for (tmp, target) in &temps {
        if target.exists() {
            let bak = dir.join(format!(".{}.bak-{pid}", target.file_name().unwrap().to_string_lossy()));
            if let Err(e) = std::fs::rename(target, &bak) {
                failure = Some(format!("cannot move the previous {} aside: {}", target.display(), crate::loader::io_reason(&e)));
                break;
            }
            backups.push((bak, target.clone()));
        }
        if let Err(e) = std::fs::rename(tmp, target) {
            failure = Some(format!("cannot move results into {}: {}", target.display(), crate::loader::io_reason(&e)));
            break;
        }
        placed.push(target.clone());
    }
    if let Some(msg) = failure {
        remove_all(&mut placed.iter());
        for (bak, target) in &backups {
            let _ = std::fs::rename(bak, target);
        }
        remove_all(&mut temps.iter().map(|t| &t.0));
        return Err(msg);
    }
    remove_all(&mut backups.iter().map(|b| &b.0));
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(placed)
}

/// Thesis-style text tables: for each (case, geometry) and output, legs down, missions across.
pub fn summary(study: &Study, results: &[CaseResult]) -> String {
    let mut out = String::new();
    let mut groups: Vec<(String, String, usize)> = Vec::new();
    for c in &study.cases {
        if !groups.iter().any(|g| g.0 == c.case && g.1 == c.geometry) {
            groups.push((c.case.clone(), c.geometry.clone(), c.program));
        }
    }
    for (case, geo, prog) in groups {
        let p = &study.programs[prog];
        let idx: Vec<usize> = (0..study.cases.len()).filter(|i| study.cases[*i].case == case && study.cases[*i].geometry == geo).collect();
        let max_legs = idx.iter().map(|i| study.missions[study.cases[*i].mission].legs.len()).max().unwrap_or(0);
        for (oi, o) in p.outputs.iter().enumerate() {
            out.push_str(&format!("\n{case} / {geo}: {} [{}]\n", o.name, o.unit));
            let w = idx.iter().map(|i| study.missions[study.cases[*i].mission].name.chars().count() + 2).max().unwrap_or(0).max(12);
            out.push_str(&format!("{:<7}", "leg"));
            for i in &idx {
                out.push_str(&format!("{:>w$}", study.missions[study.cases[*i].mission].name));
            }
            out.push('\n');
            for l in 0..max_legs {
                out.push_str(&format!("{:<7}", l + 1));
                for i in &idx {
                    let cell = results[*i].legs.get(l).map(|v| sci(display(v[oi], o.scale, o.offset))).unwrap_or_else(|| "-".into());
                    out.push_str(&format!("{cell:>w$}"));
                }
                out.push('\n');
            }
            out.push_str(&format!("{:<7}", "mission"));
            for i in &idx {
                out.push_str(&format!("{:>w$}", sci(display(results[*i].mission[oi], o.scale, o.offset))));
            }
            out.push('\n');
        }
    }
    out
}

/// Five significant figures, as the thesis prints.
pub fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.is_finite() {
        crate::thesis::sci(x, 4)
    } else {
        fmt_f64(x)
    }
}
