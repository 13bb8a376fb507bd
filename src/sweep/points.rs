//! The rows of `points.csv`, written through the one CSV dialect of
//! [`crate::output::csv_writer`]. (`optimize`'s `trace.csv` and `optimum.csv` share its
//! columns and are written as [`crate::output::Table`]s, in the same dialect.)
//!
//! The numbers are shortest round-trip `f64` ([`crate::numfmt::shortest`]), so the bytes are
//! a pure function of the values: threads, shards and `--resume` give the same file.

use std::io::Write;

use super::{PointRow, SweepPlan};

/// The column names of `points.csv`, in order.
pub fn header_fields(p: &SweepPlan) -> Vec<String> {
    let mut cols = vec!["point".to_string()];
    cols.extend(p.vary.iter().map(|v| v.name.clone()));
    cols.extend(p.records.iter().map(|c| c.name.clone()));
    cols.push("cost".into());
    cols.push("feasible".into());
    cols.push("violated".into());
    cols
}

/// The header line of `points.csv`, as written (with its newline).
pub fn header(p: &SweepPlan) -> String {
    let mut w = crate::output::csv_writer(Vec::new());
    w.write_record(header_fields(p)).expect("writing to memory");
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("column names are text")
}

/// Units of the `points.csv` columns, in order (for `sweep.json` and plots).
pub fn units(p: &SweepPlan) -> Vec<String> {
    let mut u = vec![String::new()];
    u.extend(p.vary.iter().map(|v| v.unit.clone()));
    u.extend(p.records.iter().map(|c| c.unit.clone()));
    u.push(p.cost.unit.clone());
    u.push(String::new());
    u.push(String::new());
    u
}

/// The levels of one text column of `points.csv`, as `sweep.json` lists them.
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
pub struct TextLevels {
    pub column: String,
    pub levels: Vec<String>,
}

/// The text columns (the table inputs a sweep varies) and their levels in the sweep's
/// order; a stage count is a number and is not listed.
pub fn text_levels(p: &SweepPlan) -> Vec<TextLevels> {
    p.vary
        .iter()
        .filter_map(|v| match v.variant.as_ref()? {
            crate::check::variant::Variant::Table { paths, .. } => {
                Some(TextLevels { column: v.name.clone(), levels: paths.iter().map(|s| s.value.clone()).collect() })
            }
            crate::check::variant::Variant::Count { .. } => None,
        })
        .collect()
}

/// Writes one point's row: the `lead` fields (its index), then the varied values, the records, the cost, `feasible` and `violated`.
pub fn write_row<W: Write>(w: &mut csv::Writer<W>, p: &SweepPlan, lead: &[String], r: &PointRow) -> csv::Result<()> {
    for f in lead {
        w.write_field(f)?;
    }
    for (k, v) in r.values.iter().enumerate() {
        match p.level_text(k, *v) {
            Some(text) => w.write_field(text)?,
            None => w.write_field(crate::numfmt::shortest(*v))?,
        }
    }
    w.write_field(crate::numfmt::shortest(r.cost))?;
    w.write_field(if r.violated.is_empty() { "1" } else { "0" })?;
    let names: Vec<String> = r.violated.iter().map(|i| p.constraint_name(*i)).collect();
    w.write_field(names.join(";"))?;
    w.write_record(None::<&[u8]>)
}

/// The rows of points `rows` as `points.csv` lines (index first).
pub fn rows_text(p: &SweepPlan, rows: &[PointRow]) -> Vec<u8> {
    let mut w = crate::output::csv_writer(Vec::with_capacity(rows.len() * 200));
    for r in rows {
        write_row(&mut w, p, &[r.index.to_string()], r).expect("writing to memory");
    }
    w.into_inner().expect("writing to memory")
}
