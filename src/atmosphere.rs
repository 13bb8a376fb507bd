//! Atmosphere models: linear interpolation in a CSV table with declared units, and the
//! analytic U.S. Standard Atmosphere 1976 (ISA) up to 86 km.
//!
//! Both answer the same quantities, by index, so the compiled code is model-agnostic.

use crate::units::{Dim, Ratio};

/// The quantities an atmosphere provides: (name, aliases, dimension exponents m,kg,s,K).
pub const QUANTITIES: &[(&str, &[&str], [i32; 4])] = &[
    ("temperature", &["T"], [0, 0, 0, 1]),
    ("pressure", &["p"], [-1, 1, -2, 0]),
    ("density", &["rho", "ρ"], [-3, 1, 0, 0]),
    ("gravity", &["g"], [1, 0, -2, 0]),
    ("viscosity", &["mu", "µ", "μ"], [-1, 1, -1, 0]),
    ("speed_of_sound", &["a"], [1, 0, -1, 0]),
];

pub fn quantity_index(name: &str) -> Option<usize> {
    QUANTITIES.iter().position(|(n, al, _)| *n == name || al.contains(&name))
}

pub fn quantity_dim(i: usize) -> Dim {
    let e = QUANTITIES[i].2;
    let mut d = Dim::NONE;
    d.0[0] = Ratio::int(e[0]);
    d.0[1] = Ratio::int(e[1]);
    d.0[2] = Ratio::int(e[2]);
    d.0[4] = Ratio::int(e[3]);
    d
}

/// Ratio of specific heats and specific gas constant of dry air (ISA 1976).
pub const GAMMA: f64 = 1.4;
pub const R_AIR: f64 = 287.052_87;

#[derive(Clone, Debug)]
pub enum Atmosphere {
    Table(Table),
    Isa1976,
}

/// A table in SI: altitudes ascending, one column per quantity (NaN where absent).
#[derive(Clone, Debug)]
pub struct Table {
    pub name: String,
    pub altitude: Vec<f64>,
    pub columns: Vec<Option<Vec<f64>>>,
}

impl Atmosphere {
    /// Quantity `q` at geometric altitude `h` (m). Outside a table's range: NaN.
    #[inline]
    pub fn eval(&self, q: usize, h: f64) -> f64 {
        match self {
            Atmosphere::Table(t) => t.eval(q, h),
            Atmosphere::Isa1976 => isa1976(h)[q],
        }
    }
    pub fn has(&self, q: usize) -> bool {
        match self {
            Atmosphere::Table(t) => t.columns[q].is_some() || (q == 5 && t.columns[0].is_some()),
            Atmosphere::Isa1976 => true,
        }
    }
}

impl Table {
    fn eval(&self, q: usize, h: f64) -> f64 {
        if q == 5 {
            return (GAMMA * R_AIR * self.eval(0, h)).sqrt();
        }
        let Some(col) = &self.columns[q] else { return f64::NAN };
        let a = &self.altitude;
        if !(h >= a[0] && h <= a[a.len() - 1]) {
            return f64::NAN;
        }
        // First row above h; tables are short, a linear scan beats bookkeeping.
        let mut i = 1;
        while i < a.len() - 1 && a[i] < h {
            i += 1;
        }
        let (h0, h1) = (a[i - 1], a[i]);
        let f = (h - h0) / (h1 - h0);
        col[i - 1] + f * (col[i] - col[i - 1])
    }
}

/// Reads a CSV whose header names each column and its unit: `density [kg/m^3]`.
/// Unknown columns are ignored; `altitude` is required.
pub fn load_table(name: &str, text: &str) -> Result<Table, String> {
    let mut rdr = csv::ReaderBuilder::new().has_headers(true).trim(csv::Trim::All).from_reader(text.as_bytes());
    let headers = rdr.headers().map_err(|e| format!("cannot read the CSV header: {e}"))?.clone();
    let mut cols: Vec<(Option<usize>, f64, f64)> = Vec::new(); // (quantity or altitude=None?, scale, offset)
    let mut alt_col = None;
    for (i, h) in headers.iter().enumerate() {
        let (qname, unit_text) = match (h.find('['), h.rfind(']')) {
            (Some(a), Some(b)) if b > a => (h[..a].trim(), h[a + 1..b].trim()),
            _ => return Err(format!("column {} header `{h}` has no unit; write it as `name [unit]`", i + 1)),
        };
        let unit = crate::unit_expr::parse_unit_text(unit_text).map_err(|e| format!("column `{qname}`: {e}"))?;
        if qname == "altitude" {
            if unit.dim != Dim::base(0) {
                return Err(format!("column `altitude` must be a length, found {}", unit.dim));
            }
            if alt_col.is_some() {
                return Err(format!("column {} is a second `altitude` column", i + 1));
            }
            alt_col = Some(i);
            cols.push((None, unit.scale, unit.offset));
            continue;
        }
        match quantity_index(qname) {
            Some(q) => {
                // The speed of sound is recomputed from the temperature, but a column for it
                // must still be a speed: a wrong unit is a wrong table.
                if unit.dim != quantity_dim(q) {
                    return Err(format!(
                        "column `{qname}` must have dimension {}, its unit `{unit_text}` is {}",
                        quantity_dim(q),
                        unit.dim
                    ));
                }
                if cols.iter().any(|c| c.0 == Some(q)) {
                    return Err(format!("column {} (`{qname}`) is a second column for {}", i + 1, QUANTITIES[q].0));
                }
                cols.push(if q == 5 { (None, f64::NAN, 0.0) } else { (Some(q), unit.scale, unit.offset) });
            }
            None => cols.push((None, f64::NAN, 0.0)),
        }
    }
    let alt_col = alt_col.ok_or("the table has no `altitude [m]` column")?;
    let mut t = Table { name: name.into(), altitude: Vec::new(), columns: vec![None; QUANTITIES.len()] };
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); QUANTITIES.len()];
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| format!("row {}: {e}", row + 2))?;
        if rec.len() != headers.len() {
            return Err(format!("row {} has {} fields, the header has {}", row + 2, rec.len(), headers.len()));
        }
        for (i, field) in rec.iter().enumerate() {
            let (q, scale, offset) = cols[i];
            if i != alt_col && q.is_none() {
                continue;
            }
            let v: f64 = field.parse().map_err(|_| format!("row {}, column {}: `{field}` is not a number", row + 2, i + 1))?;
            if !v.is_finite() {
                return Err(format!("row {}, column {}: `{field}` is not finite", row + 2, i + 1));
            }
            let si = v * scale + offset;
            if i == alt_col {
                t.altitude.push(si);
            } else if let Some(q) = q {
                data[q].push(si);
            }
        }
    }
    if t.altitude.len() < 2 {
        return Err("the table needs at least two rows".into());
    }
    if t.altitude.windows(2).any(|w| w[1] <= w[0]) {
        return Err("altitudes must be strictly increasing".into());
    }
    for (q, d) in data.into_iter().enumerate() {
        if !d.is_empty() {
            t.columns[q] = Some(d);
        }
    }
    Ok(t)
}

/// U.S. Standard Atmosphere 1976 at geometric altitude `h` (m), up to 86 km:
/// [T, p, rho, g, mu, a] in SI.
pub fn isa1976(h: f64) -> [f64; 6] {
    const R0: f64 = 6_356_766.0;
    const G0: f64 = 9.806_65;
    const RSTAR: f64 = 8.314_32;
    const M0: f64 = 0.028_964_4;
    // Geopotential base heights (m) and lapse rates (K/m) of the seven layers.
    const HB: [f64; 7] = [0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0];
    const LB: [f64; 7] = [-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002];
    if !(-5000.0..=86_000.0).contains(&h) {
        return [f64::NAN; 6];
    }
    let hp = R0 * h / (R0 + h);
    let mut tb = 288.15;
    let mut pb = 101_325.0;
    let mut layer = 0;
    for i in 0..6 {
        if hp < HB[i + 1] {
            break;
        }
        let dh = HB[i + 1] - HB[i];
        let t_next = tb + LB[i] * dh;
        pb = if LB[i] == 0.0 { pb * (-G0 * M0 * dh / (RSTAR * tb)).exp() } else { pb * (tb / t_next).powf(G0 * M0 / (RSTAR * LB[i])) };
        tb = t_next;
        layer = i + 1;
    }
    let dh = hp - HB[layer];
    let t = tb + LB[layer] * dh;
    let p = if LB[layer] == 0.0 { pb * (-G0 * M0 * dh / (RSTAR * tb)).exp() } else { pb * (tb / t).powf(G0 * M0 / (RSTAR * LB[layer])) };
    let rho = p * M0 / (RSTAR * t);
    let g = G0 * (R0 / (R0 + h)).powi(2);
    let mu = 1.458e-6 * t.powf(1.5) / (t + 110.4);
    let a = (GAMMA * R_AIR * t).sqrt();
    [t, p, rho, g, mu, a]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isa_sea_level_and_tropopause() {
        let s = isa1976(0.0);
        assert!((s[0] - 288.15).abs() < 1e-9);
        assert!((s[1] - 101_325.0).abs() < 1e-6);
        assert!((s[2] - 1.225).abs() < 1e-3);
        assert!((s[5] - 340.294).abs() < 1e-2);
        let t11 = isa1976(11_019.0);
        assert!((t11[0] - 216.65).abs() < 0.01);
    }

    #[test]
    fn tables_refuse_two_columns_for_one_quantity_and_a_speed_that_is_not_a_speed() {
        let ok = "altitude [m],T [K],a [m/s]\n0,288.15,340\n1000,281.65,336\n";
        assert!(load_table("t", ok).is_ok());
        let twice = "altitude [m],T [K],temperature [degC]\n0,288.15,15\n1000,281.65,8.5\n";
        assert!(load_table("t", twice).unwrap_err().contains("second column for temperature"), "{:?}", load_table("t", twice).err());
        let speed = "altitude [m],T [K],a [s]\n0,288.15,340\n1000,281.65,336\n";
        assert!(load_table("t", speed).unwrap_err().contains("must have dimension"));
        let alt = "altitude [m],altitude [ft],T [K]\n0,0,288.15\n1000,3281,281.65\n";
        assert!(load_table("t", alt).unwrap_err().contains("second `altitude`"));
    }
}
