//! Comparison of a run of `studies/thesis.rdaa` with the published Tables 8.3-8.16.
//!
//! Every published cell is recomputed from the run's `legs.csv` and `missions.csv`, formatted
//! at the precision the thesis prints it with, and compared with the printed string. The
//! misprints the thesis is known to contain (errata, with their evidence) are data: a cell
//! listed there must differ from the print and equal the consistent value; any other cell must
//! match. Both files (`data/thesis/`, with their source) ship inside the binary so
//! `rdaa compare` works anywhere.

use crate::numfmt::matlab_e;
use std::collections::HashMap;
use std::path::Path;

use serde::Deserialize;

pub const TABLES_JSON: &str = include_str!("../data/thesis/tables.json");
pub const ERRATA_JSON: &str = include_str!("../data/thesis/errata.json");

#[derive(Deserialize)]
struct Tables {
    tables: std::collections::BTreeMap<String, TableDef>,
}

#[derive(Deserialize)]
struct TableDef {
    title: String,
    geometry: String,
    model: u32,
    quantity: String,
    has_total: bool,
    columns: std::collections::BTreeMap<String, Column>,
}

#[derive(Deserialize)]
struct Column {
    legs_text: Vec<String>,
    total_text: Option<String>,
}

#[derive(Deserialize)]
struct Errata {
    column_swaps: Vec<Swap>,
    cells: Vec<ErratumCell>,
}

#[derive(Deserialize)]
struct Swap {
    id: String,
    tables: Vec<String>,
    labels: Vec<String>,
}

#[derive(Deserialize, Clone)]
pub struct ErratumCell {
    pub id: String,
    pub table: String,
    pub column: String,
    pub row: serde_json::Value,
    pub printed: String,
    pub consistent: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Our value, at the printed precision, is the printed string.
    Match,
    /// Within one unit of the last printed digit.
    Near,
    Mismatch,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct CellResult {
    pub table: String,
    pub column: String,
    /// The mission the column holds (after label swaps).
    pub mission: String,
    /// "1".."7" or "total".
    pub row: String,
    pub printed: String,
    pub ours: String,
    pub value: f64,
    pub verdict: Verdict,
    /// Erratum id when the cell is a known misprint.
    pub erratum: Option<String>,
    /// For errata: whether our value is the erratum's consistent value.
    pub as_erratum_says: Option<bool>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct TableSummary {
    pub table: String,
    pub title: String,
    pub matched: usize,
    pub near: usize,
    pub mismatched: usize,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    pub cells: Vec<CellResult>,
    pub tables: Vec<TableSummary>,
    pub column_swaps: Vec<String>,
}

impl Report {
    pub fn count(&self, v: Verdict) -> usize {
        self.cells.iter().filter(|c| c.verdict == v).count()
    }
    /// Cells that behave unexpectedly: a non-erratum that does not match, or an erratum
    /// that matches the print or differs from its consistent value.
    pub fn surprises(&self) -> Vec<&CellResult> {
        self.cells
            .iter()
            .filter(|c| match &c.erratum {
                None => c.verdict != Verdict::Match,
                Some(_) => c.verdict == Verdict::Match || c.as_erratum_says != Some(true),
            })
            .collect()
    }
}

/// Our value in the printed style of `printed`.
pub fn format_like(x: f64, printed: &str) -> String {
    if !x.is_finite() {
        return crate::numfmt::shortest(x);
    }
    let p = printed.trim();
    if p == "0" {
        return if x == 0.0 { "0".into() } else { matlab_e(x, 4) };
    }
    if let Some((m, _)) = p.split_once(['e', 'E']) {
        let d = m.split_once('.').map(|(_, f)| f.len()).unwrap_or(0);
        let ours = matlab_e(x, d);
        // The thesis writes exponents like `e-08`; a misprint like `e10` is compared by value.
        return ours;
    }
    let d = p.split_once('.').map(|(_, f)| f.len()).unwrap_or(0);
    format!("{:.*}", d, x)
}

fn verdict(x: f64, printed: &str, ours: &str) -> Verdict {
    let norm = |s: &str| s.replace("e+", "e").replace("e0", "e").replace("e-0", "e-");
    if ours == printed || norm(ours) == norm(printed) {
        return Verdict::Match;
    }
    let Ok(pv) = printed.parse::<f64>() else { return Verdict::Mismatch };
    // One unit in the last printed place.
    let ulp = if let Some((m, e)) = printed.split_once(['e', 'E']) {
        let d = m.split_once('.').map(|(_, f)| f.len()).unwrap_or(0) as i32;
        10f64.powi(e.parse::<i32>().unwrap_or(0) - d)
    } else {
        let d = printed.split_once('.').map(|(_, f)| f.len()).unwrap_or(0) as i32;
        10f64.powi(-d)
    };
    if (x - pv).abs() <= ulp * 1.000001 {
        Verdict::Near
    } else {
        Verdict::Mismatch
    }
}

/// The mission a printed column label stands for.
fn mission_of(label: &str) -> String {
    match label {
        "Full Sim." => "full_sim".into(),
        l => l.to_lowercase().replace(' ', "_"),
    }
}

fn case_of(model: u32) -> &'static str {
    match model {
        1 => "model_one",
        2 => "model_two",
        _ => "model_three",
    }
}

/// Reads a CSV into rows of column -> text.
fn read_csv(path: &Path) -> Result<Vec<HashMap<String, String>>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {}", path.display(), crate::loader::io_reason(&e)))?;
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let headers = rdr.headers().map_err(|e| format!("{}: {e}", path.display()))?.clone();
    let mut out = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        out.push(headers.iter().zip(rec.iter()).map(|(h, v)| (h.to_string(), v.to_string())).collect());
    }
    Ok(out)
}

fn num(row: &HashMap<String, String>, col: &str) -> Result<f64, String> {
    row.get(col).ok_or_else(|| format!("column `{col}` is missing"))?.parse().map_err(|_| format!("column `{col}` is not a number"))
}

/// Compares the results in `dir` (legs.csv, missions.csv of the thesis study) with the tables.
pub fn compare(dir: &Path) -> Result<Report, String> {
    let legs = read_csv(&dir.join("legs.csv"))?;
    let missions = read_csv(&dir.join("missions.csv"))?;
    let tables: Tables = serde_json::from_str(TABLES_JSON).map_err(|e| format!("tables.json: {e}"))?;
    let errata: Errata = serde_json::from_str(ERRATA_JSON).map_err(|e| format!("errata.json: {e}"))?;
    // The key columns must be there (a table saved with `;` as the separator has none).
    // A geometry run with overrides is shown as `point_mass{fuel_litres=0.001}`; the printed
    // tables name the geometry alone (the thesis study runs one variant of each).
    let key = |r: &HashMap<String, String>, file: &str, cols: &[&str]| -> Result<Vec<String>, String> {
        cols.iter()
            .map(|c| {
                let v =
                    r.get(*c).ok_or_else(|| format!("{file} has no `{c}` column; is it the output of `rdaa run studies/thesis.rdaa`?"))?;
                Ok(if *c == "geometry" { v.split('{').next().unwrap_or(v).to_string() } else { v.clone() })
            })
            .collect()
    };
    let mut leg_index: HashMap<(String, String, String, String), &HashMap<String, String>> = HashMap::new();
    for r in &legs {
        let k = key(r, "legs.csv", &["case", "geometry", "mission", "leg"])?;
        leg_index.insert((k[0].clone(), k[1].clone(), k[2].clone(), k[3].clone()), r);
    }
    let mut mission_index: HashMap<(String, String, String), &HashMap<String, String>> = HashMap::new();
    for r in &missions {
        let k = key(r, "missions.csv", &["case", "geometry", "mission"])?;
        mission_index.insert((k[0].clone(), k[1].clone(), k[2].clone()), r);
    }
    let mut cells = Vec::new();
    let mut summaries = Vec::new();
    for (tid, t) in &tables.tables {
        let swap = errata.column_swaps.iter().find(|s| s.tables.contains(tid));
        let case = case_of(t.model);
        let mut sum = TableSummary { table: tid.clone(), title: t.title.clone(), matched: 0, near: 0, mismatched: 0 };
        for (label, col) in &t.columns {
            let held = match swap {
                Some(s) if s.labels.len() == 2 && label == &s.labels[0] => s.labels[1].clone(),
                Some(s) if s.labels.len() == 2 && label == &s.labels[1] => s.labels[0].clone(),
                _ => label.clone(),
            };
            let mission = mission_of(&held);
            let mut rows: Vec<(String, String)> = col
                .legs_text
                .iter()
                .enumerate()
                .filter(|(_, s)| s.as_str() != "-")
                .map(|(i, s)| ((i + 1).to_string(), s.clone()))
                .collect();
            if t.has_total {
                if let Some(tt) = &col.total_text {
                    rows.push(("total".into(), tt.clone()));
                }
            }
            for (row, printed) in rows {
                let value = if row == "total" {
                    let r = mission_index
                        .get(&(case.into(), t.geometry.clone(), mission.clone()))
                        .ok_or_else(|| format!("missions.csv has no row for {case}/{}/{mission}", t.geometry))?;
                    num(r, "fuel_kg")?
                } else {
                    let r = leg_index
                        .get(&(case.into(), t.geometry.clone(), mission.clone(), row.clone()))
                        .ok_or_else(|| format!("legs.csv has no row for {case}/{}/{mission} leg {row}", t.geometry))?;
                    let rate = num(r, "mdot_end_kg_s")?;
                    // A per-leg fuel cell is the printed delta_mass_fuel: the last second's
                    // rate times the leg's seconds (NOTES.md, reading 4).
                    if t.quantity == "fuel" {
                        rate * num(r, "duration_s")?
                    } else {
                        rate
                    }
                };
                let ours = format_like(value, &printed);
                let v = verdict(value, &printed, &ours);
                let erratum = errata.cells.iter().find(|e| {
                    e.table == *tid
                        && e.column == *label
                        && match &e.row {
                            serde_json::Value::Number(n) => n.as_u64().map(|x| x.to_string()) == Some(row.clone()),
                            serde_json::Value::String(s) => *s == row,
                            _ => false,
                        }
                });
                match v {
                    Verdict::Match => sum.matched += 1,
                    Verdict::Near => sum.near += 1,
                    Verdict::Mismatch => sum.mismatched += 1,
                }
                cells.push(CellResult {
                    table: tid.clone(),
                    column: label.clone(),
                    mission: mission.clone(),
                    row,
                    printed: printed.clone(),
                    as_erratum_says: erratum.map(|e| ours == e.consistent),
                    erratum: erratum.map(|e| e.id.clone()),
                    ours,
                    value,
                    verdict: v,
                });
            }
        }
        summaries.push(sum);
    }
    // Table ids are numbers with a dot ("8.3" before "8.16"), not strings; the sort is stable,
    // so a table's cells keep their column and row order.
    summaries.sort_by_key(|t| table_order(&t.table));
    cells.sort_by_key(|c| table_order(&c.table));
    Ok(Report {
        cells,
        tables: summaries,
        column_swaps: errata
            .column_swaps
            .iter()
            .map(|s| format!("{}: {} swapped in {}", s.id, s.labels.join(" <-> "), s.tables.join(", ")))
            .collect(),
    })
}

/// The sort key of a table id: `8.16` is (8, 16).
fn table_order(t: &str) -> (u32, u32) {
    let (a, b) = t.split_once('.').unwrap_or((t, "0"));
    (a.parse().unwrap_or(0), b.parse().unwrap_or(0))
}

/// The report as text for `rdaa compare`.
pub fn render(r: &Report) -> String {
    let mut s = String::from("table  matched  near  mismatched  title\n");
    for t in &r.tables {
        s.push_str(&format!("{:<6} {:>7} {:>5} {:>11}  {}\n", t.table, t.matched, t.near, t.mismatched, t.title));
    }
    s.push_str(&format!(
        "all    {:>7} {:>5} {:>11}  ({} cells)\n",
        r.count(Verdict::Match),
        r.count(Verdict::Near),
        r.count(Verdict::Mismatch),
        r.cells.len()
    ));
    for sw in &r.column_swaps {
        s.push_str(&format!("\ncolumn labels read as swapped: {sw}"));
    }
    s.push_str("\n\ncells that differ from the print:\n");
    for c in r.cells.iter().filter(|c| c.verdict != Verdict::Match) {
        let note = match (&c.erratum, c.as_erratum_says) {
            (Some(id), Some(true)) => format!("erratum {id} (our value is the consistent one)"),
            (Some(id), _) => format!("erratum {id}, but NOT the value it predicts"),
            (None, _) => "UNEXPECTED: no erratum explains this".into(),
        };
        s.push_str(&format!("  {} {:<10} row {:<5} printed {:<12} ours {:<12} {}\n", c.table, c.column, c.row, c.printed, c.ours, note));
    }
    for c in r.cells.iter().filter(|c| c.verdict == Verdict::Match && c.erratum.is_some()) {
        s.push_str(&format!(
            "  {} {} row {}: erratum {} but matches the print (UNEXPECTED)\n",
            c.table,
            c.column,
            c.row,
            c.erratum.as_deref().unwrap_or("")
        ));
    }
    s
}

/// One table in the thesis's layout: legs down, the printed column labels across, our values
/// at the printed precision; `*` marks a cell that differs from the print (with its erratum).
pub fn layout(r: &Report, table: &str) -> String {
    let cells: Vec<&CellResult> = r.cells.iter().filter(|c| c.table == table).collect();
    let mut labels: Vec<&str> = Vec::new();
    for c in &cells {
        if !labels.contains(&c.column.as_str()) {
            labels.push(&c.column);
        }
    }
    let order = ["Mission 1", "Mission 2", "Mission 3", "Mission 4", "Mission 5", "Full Sim."];
    labels.sort_by_key(|l| order.iter().position(|o| o == l).unwrap_or(99));
    let title = r.tables.iter().find(|t| t.table == table).map(|t| t.title.as_str()).unwrap_or("");
    let mut s = format!("Table {table}: {title}\n{:<6}", "leg");
    for l in &labels {
        s.push_str(&format!("{l:>17}"));
    }
    s.push('\n');
    let rows = ["1", "2", "3", "4", "5", "6", "7", "total"];
    for row in rows {
        let present: Vec<Option<&&CellResult>> = labels.iter().map(|l| cells.iter().find(|c| c.column == *l && c.row == row)).collect();
        if present.iter().all(|p| p.is_none()) {
            continue;
        }
        s.push_str(&format!("{row:<6}"));
        for p in present {
            let txt = match p {
                None => "-".to_string(),
                Some(c) => match (&c.erratum, c.verdict) {
                    (Some(id), v) if v != Verdict::Match => format!("{}*{id}", c.ours),
                    (None, v) if v != Verdict::Match => format!("{}*?", c.ours),
                    _ => c.ours.clone(),
                },
            };
            s.push_str(&format!("{txt:>17}"));
        }
        s.push('\n');
    }
    s
}

/// Table ids in the comparison, in thesis order.
pub fn table_ids(r: &Report) -> Vec<String> {
    r.tables.iter().map(|t| t.table.clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_in_the_printed_style() {
        assert_eq!(format_like(3.74274, "3.7467"), "3.7427");
        assert_eq!(format_like(0.0, "0"), "0");
    }

    #[test]
    fn tables_sort_by_number() {
        let mut ids = vec!["8.16", "8.3", "8.10", "8.9"];
        ids.sort_by_key(|t| table_order(t));
        assert_eq!(ids, ["8.3", "8.9", "8.10", "8.16"]);
    }

    #[test]
    fn verdicts() {
        assert_eq!(verdict(9.564250264e-06, "9.5643e-06", &format_like(9.564250264e-06, "9.5643e-06")), Verdict::Match);
        assert_eq!(verdict(3.7427, "3.7428", "3.7427"), Verdict::Near);
        assert_eq!(verdict(3.7427, "3.7467", "3.7427"), Verdict::Mismatch);
    }
}
