//! Physical dimensions with rational exponents, and the table of unit symbols.
//!
//! Every quantity is converted to SI when a file is loaded; from then on the engine runs on
//! plain `f64` and dimensions exist only in the checker. Exponents are rationals so that
//! `sqrt(m^3)` is `m^(3/2)` rather than an error.

use std::fmt;

/// A reduced fraction with a positive denominator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Ratio {
    pub num: i32,
    pub den: i32,
}

fn gcd(a: i64, b: i64) -> i64 {
    if b == 0 {
        a.abs()
    } else {
        gcd(b, a % b)
    }
}

impl Ratio {
    pub const ZERO: Ratio = Ratio { num: 0, den: 1 };
    pub const ONE: Ratio = Ratio { num: 1, den: 1 };

    /// `None` when the result does not fit (exponents beyond ±2^31 are not physics).
    pub fn new(num: i64, den: i64) -> Option<Ratio> {
        if den == 0 {
            return None;
        }
        let g = gcd(num, den).max(1);
        let (mut n, mut d) = (num / g, den / g);
        if d < 0 {
            n = -n;
            d = -d;
        }
        Some(Ratio { num: i32::try_from(n).ok()?, den: i32::try_from(d).ok()? })
    }
    pub fn int(n: i32) -> Ratio {
        Ratio { num: n, den: 1 }
    }
    pub fn checked_add(self, o: Ratio) -> Option<Ratio> {
        Ratio::new(self.num as i64 * o.den as i64 + o.num as i64 * self.den as i64, self.den as i64 * o.den as i64)
    }
    pub fn checked_mul(self, o: Ratio) -> Option<Ratio> {
        Ratio::new(self.num as i64 * o.num as i64, self.den as i64 * o.den as i64)
    }
    pub fn is_zero(self) -> bool {
        self.num == 0
    }
    pub fn to_f64(self) -> f64 {
        self.num as f64 / self.den as f64
    }
    /// The exact rational value of `x` when it is a small fraction (used for `x^(1/2)` etc.).
    pub fn from_f64(x: f64) -> Option<Ratio> {
        for den in 1..=12i64 {
            let n = x * den as f64;
            // Within rounding of a whole numerator; a numerator of 0 only for x = 0 exactly
            // (else a tiny exponent like 1e-10 would read as 0 and drop the dimension).
            if n.is_finite() && (n - n.round()).abs() < 1e-9 && n.abs() < 1e6 && (n.round() != 0.0 || x == 0.0) {
                return Ratio::new(n.round() as i64, den);
            }
        }
        None
    }
}

impl fmt::Display for Ratio {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "({}/{})", self.num, self.den)
        }
    }
}

pub const BASE_NAMES: [&str; 7] = ["m", "kg", "s", "A", "K", "mol", "cd"];

/// Exponents of the seven SI base dimensions: length, mass, time, current, temperature,
/// amount, luminous intensity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dim(pub [Ratio; 7]);

impl Dim {
    pub const NONE: Dim = Dim([Ratio::ZERO; 7]);
    pub fn base(i: usize) -> Dim {
        let mut d = Dim::NONE;
        d.0[i] = Ratio::ONE;
        d
    }
    pub fn is_none(&self) -> bool {
        self.0.iter().all(|r| r.is_zero())
    }
    pub fn mul(&self, o: &Dim) -> Option<Dim> {
        let mut d = Dim::NONE;
        for i in 0..7 {
            d.0[i] = self.0[i].checked_add(o.0[i])?;
        }
        Some(d)
    }
    pub fn pow(&self, e: Ratio) -> Option<Dim> {
        let mut d = Dim::NONE;
        for i in 0..7 {
            d.0[i] = self.0[i].checked_mul(e)?;
        }
        Some(d)
    }
    pub fn inv(&self) -> Dim {
        self.pow(Ratio::int(-1)).expect("negating a ratio cannot overflow after reduction")
    }
    pub fn div(&self, o: &Dim) -> Option<Dim> {
        self.mul(&o.inv())
    }
}

/// Shown as a product of base units, `kg*m^2/s^3`, or a named unit where one fits
/// exactly (`W`), so mismatch messages read like the user's own units.
impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_none() {
            return write!(f, "1 (dimensionless)");
        }
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (i, r) in self.0.iter().enumerate() {
            if r.num > 0 {
                num.push(if *r == Ratio::ONE { BASE_NAMES[i].to_string() } else { format!("{}^{}", BASE_NAMES[i], r) });
            } else if r.num < 0 {
                let p = Ratio { num: -r.num, den: r.den };
                den.push(if p == Ratio::ONE { BASE_NAMES[i].to_string() } else { format!("{}^{}", BASE_NAMES[i], p) });
            }
        }
        let n = if num.is_empty() { "1".to_string() } else { num.join("*") };
        let base = if den.is_empty() {
            n
        } else if den.len() == 1 {
            format!("{n}/{}", den[0])
        } else {
            format!("{n}/({})", den.join("*"))
        };
        match named_for(self) {
            Some(name) => write!(f, "{name} ({base})"),
            None => write!(f, "{base}"),
        }
    }
}

fn named_for(d: &Dim) -> Option<&'static str> {
    const NAMED: [&str; 6] = ["N", "Pa", "J", "W", "Hz", "V"];
    NAMED.iter().copied().find(|n| lookup_unit(n).is_some_and(|u| u.dim == *d))
}

/// A unit: value in SI = value * scale + offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub dim: Dim,
    pub scale: f64,
    /// Non-zero only for affine temperature scales (`degC`, `degF`), which may not be
    /// combined with other units.
    pub offset: f64,
}

impl Unit {
    pub fn one() -> Unit {
        Unit { dim: Dim::NONE, scale: 1.0, offset: 0.0 }
    }
}

struct UnitDef {
    symbols: &'static [&'static str],
    /// Dimension exponents (m, kg, s, A, K, mol, cd).
    dim: [i32; 7],
    scale: f64,
    offset: f64,
    /// Whether SI prefixes apply (`km`, `mm`, `MJ`, `µs`).
    prefixable: bool,
}

const fn u(symbols: &'static [&'static str], dim: [i32; 7], scale: f64, prefixable: bool) -> UnitDef {
    UnitDef { symbols, dim, scale, offset: 0.0, prefixable }
}

const DEG: f64 = std::f64::consts::PI / 180.0;

// `g` (gram) is the prefixable mass unit so that `kg`, `mg` work; `kg` is the SI base.
static UNITS: &[UnitDef] = &[
    u(&["m", "metre", "meter"], [1, 0, 0, 0, 0, 0, 0], 1.0, true),
    u(&["g", "gram"], [0, 1, 0, 0, 0, 0, 0], 1e-3, true),
    u(&["s", "sec"], [0, 0, 1, 0, 0, 0, 0], 1.0, true),
    u(&["A"], [0, 0, 0, 1, 0, 0, 0], 1.0, true),
    u(&["K"], [0, 0, 0, 0, 1, 0, 0], 1.0, true),
    u(&["mol"], [0, 0, 0, 0, 0, 1, 0], 1.0, true),
    u(&["cd"], [0, 0, 0, 0, 0, 0, 1], 1.0, false),
    u(&["N"], [1, 1, -2, 0, 0, 0, 0], 1.0, true),
    u(&["Pa"], [-1, 1, -2, 0, 0, 0, 0], 1.0, true),
    u(&["J"], [2, 1, -2, 0, 0, 0, 0], 1.0, true),
    u(&["W"], [2, 1, -3, 0, 0, 0, 0], 1.0, true),
    u(&["Wh"], [2, 1, -2, 0, 0, 0, 0], 3600.0, true),
    u(&["Hz"], [0, 0, -1, 0, 0, 0, 0], 1.0, true),
    u(&["C"], [0, 0, 1, 1, 0, 0, 0], 1.0, true),
    u(&["Ah"], [0, 0, 1, 1, 0, 0, 0], 3600.0, true),
    u(&["V"], [2, 1, -3, -1, 0, 0, 0], 1.0, true),
    u(&["Ω", "ohm"], [2, 1, -3, -2, 0, 0, 0], 1.0, true),
    u(&["L", "l", "litre", "liter"], [3, 0, 0, 0, 0, 0, 0], 1e-3, true),
    u(&["min"], [0, 0, 1, 0, 0, 0, 0], 60.0, false),
    u(&["h", "hr"], [0, 0, 1, 0, 0, 0, 0], 3600.0, false),
    u(&["ft", "foot", "feet"], [1, 0, 0, 0, 0, 0, 0], 0.3048, false),
    u(&["inch"], [1, 0, 0, 0, 0, 0, 0], 0.0254, false),
    u(&["mi", "mile"], [1, 0, 0, 0, 0, 0, 0], 1609.344, false),
    u(&["nmi"], [1, 0, 0, 0, 0, 0, 0], 1852.0, false),
    u(&["kn", "knot"], [1, 0, -1, 0, 0, 0, 0], 1852.0 / 3600.0, false),
    u(&["lb", "lbm"], [0, 1, 0, 0, 0, 0, 0], 0.45359237, false),
    u(&["lbf"], [1, 1, -2, 0, 0, 0, 0], 4.4482216152605, false),
    u(&["t", "tonne"], [0, 1, 0, 0, 0, 0, 0], 1000.0, false),
    u(&["bar"], [-1, 1, -2, 0, 0, 0, 0], 1e5, true),
    u(&["atm"], [-1, 1, -2, 0, 0, 0, 0], 101325.0, false),
    u(&["rad"], [0, 0, 0, 0, 0, 0, 0], 1.0, true),
    u(&["deg", "°"], [0, 0, 0, 0, 0, 0, 0], DEG, false),
    u(&["rev", "turn"], [0, 0, 0, 0, 0, 0, 0], 2.0 * std::f64::consts::PI, false),
    u(&["rpm"], [0, 0, -1, 0, 0, 0, 0], 2.0 * std::f64::consts::PI / 60.0, false),
    u(&["percent", "%"], [0, 0, 0, 0, 0, 0, 0], 0.01, false),
    u(&["degC", "°C"], [0, 0, 0, 0, 1, 0, 0], 1.0, false),
    u(&["degF", "°F"], [0, 0, 0, 0, 1, 0, 0], 5.0 / 9.0, false),
];

const PREFIXES: &[(&str, f64)] = &[
    ("Y", 1e24),
    ("Z", 1e21),
    ("E", 1e18),
    ("P", 1e15),
    ("T", 1e12),
    ("G", 1e9),
    ("M", 1e6),
    ("k", 1e3),
    ("h", 1e2),
    ("da", 1e1),
    ("d", 1e-1),
    ("c", 1e-2),
    ("m", 1e-3),
    ("µ", 1e-6),
    ("μ", 1e-6),
    ("u", 1e-6),
    ("n", 1e-9),
    ("p", 1e-12),
    ("f", 1e-15),
];

fn def_unit(d: &UnitDef, prefix: f64) -> Unit {
    let mut dim = Dim::NONE;
    for i in 0..7 {
        dim.0[i] = Ratio::int(d.dim[i]);
    }
    let offset = match d.symbols[0] {
        "degC" => 273.15,
        "degF" => 273.15 - 32.0 * 5.0 / 9.0,
        _ => d.offset,
    };
    Unit { dim, scale: d.scale * prefix, offset }
}

/// Looks a unit symbol up, with SI prefixes where they apply. Exact symbols win over
/// prefixed readings (`min` is minutes, not milli-inches; `Pa` is pascal, not peta-years).
pub fn lookup_unit(sym: &str) -> Option<Unit> {
    for d in UNITS {
        if d.symbols.contains(&sym) {
            return Some(def_unit(d, 1.0));
        }
    }
    for (p, f) in PREFIXES {
        if let Some(rest) = sym.strip_prefix(p) {
            for d in UNITS {
                if d.prefixable && d.symbols.contains(&rest) {
                    return Some(def_unit(d, *f));
                }
            }
        }
    }
    None
}

/// Symbols close to an unknown one, for a "did you mean" hint.
pub fn suggest_unit(sym: &str) -> Option<String> {
    let lower = sym.to_lowercase();
    let mut best: Option<(usize, &str)> = None;
    for d in UNITS {
        for s in d.symbols {
            let dist = edit_distance(&lower, &s.to_lowercase());
            if dist <= 2 && best.is_none_or(|(b, _)| dist < b) {
                best = Some((dist, s));
            }
        }
    }
    best.map(|(_, s)| s.to_string())
}

pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            cur[j] = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + cost);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Every unit symbol, for `rdaa units` and the documentation.
pub fn all_symbols() -> Vec<(&'static str, bool)> {
    UNITS.iter().flat_map(|d| d.symbols.iter().map(move |s| (*s, d.prefixable))).collect()
}

/// The name of the physical quantity a dimension measures, where it has a common one.
fn quantity_name(d: &Dim) -> Option<&'static str> {
    const NAMES: [([i32; 7], &str); 18] = [
        ([0, 0, 0, 0, 0, 0, 0], "dimensionless"),
        ([1, 0, 0, 0, 0, 0, 0], "length"),
        ([0, 1, 0, 0, 0, 0, 0], "mass"),
        ([0, 0, 1, 0, 0, 0, 0], "time"),
        ([0, 0, 0, 1, 0, 0, 0], "current"),
        ([0, 0, 0, 0, 1, 0, 0], "temperature"),
        ([0, 0, 0, 0, 0, 1, 0], "amount"),
        ([0, 0, 0, 0, 0, 0, 1], "luminous intensity"),
        ([1, 1, -2, 0, 0, 0, 0], "force"),
        ([-1, 1, -2, 0, 0, 0, 0], "pressure"),
        ([2, 1, -2, 0, 0, 0, 0], "energy"),
        ([2, 1, -3, 0, 0, 0, 0], "power"),
        ([0, 0, -1, 0, 0, 0, 0], "frequency"),
        ([0, 0, 1, 1, 0, 0, 0], "charge"),
        ([2, 1, -3, -1, 0, 0, 0], "voltage"),
        ([2, 1, -3, -2, 0, 0, 0], "resistance"),
        ([3, 0, 0, 0, 0, 0, 0], "volume"),
        ([1, 0, -1, 0, 0, 0, 0], "speed"),
    ];
    NAMES.iter().find(|(e, _)| e.iter().zip(&d.0).all(|(a, r)| *r == Ratio::int(*a))).map(|(_, n)| *n)
}

/// The SI unit a dimension is shown in by `rdaa units`: a named unit where one fits (`J`),
/// else the product of base units (`m/s`; `1/s` rather than `Hz` for rotation rates).
fn si_reference(d: &Dim) -> String {
    if d.is_none() {
        return String::new();
    }
    match named_for(d) {
        Some(n) if n != "Hz" => n.to_string(),
        _ => {
            let s = d.to_string();
            match s.split_once(" (") {
                Some((_, base)) => base.trim_end_matches(')').to_string(),
                None => s,
            }
        }
    }
}

/// What `rdaa units` prints about the symbols: each unit with its spellings, the quantity it
/// measures and what one of it is in SI.
pub fn listing() -> String {
    let rows: Vec<(String, String, String)> = UNITS
        .iter()
        .map(|d| {
            let unit = def_unit(d, 1.0);
            let symbols = format!("{}{}", d.symbols.join(", "), if d.prefixable { " *" } else { "" });
            let quantity = quantity_name(&unit.dim).map_or_else(|| unit.dim.to_string(), String::from);
            let reference = si_reference(&unit.dim);
            let mut scale = if reference.is_empty() { format!("{}", unit.scale) } else { format!("{} {reference}", unit.scale) };
            if unit.offset != 0.0 {
                scale.push_str(&format!(", zero at {} {reference}", unit.offset));
            }
            (symbols, quantity, scale)
        })
        .collect();
    let w0 = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0).max("symbols".len());
    let w1 = rows.iter().map(|r| r.1.chars().count()).max().unwrap_or(0).max("quantity".len());
    let mut out = String::from("unit symbols (SI prefixes apply where marked *):\n");
    out.push_str(&format!("  {:<w0$}  {:<w1$}  one unit in SI\n", "symbols", "quantity"));
    for (s, q, sc) in rows {
        // `{:<w$}` pads by chars, so `Ω` and `°C` line up.
        out.push_str(&format!("  {s:<w0$}  {q:<w1$}  {sc}\n"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_and_exact_symbols() {
        assert_eq!(lookup_unit("mm").unwrap().scale, 1e-3);
        assert_eq!(lookup_unit("kg").unwrap().scale, 1.0);
        assert_eq!(lookup_unit("MJ").unwrap().scale, 1e6);
        assert_eq!(lookup_unit("min").unwrap().scale, 60.0);
        assert_eq!(lookup_unit("µm").unwrap().scale, 1e-6);
        assert!(lookup_unit("furlong").is_none());
        assert_eq!(lookup_unit("ft").unwrap().scale * 250.0, 76.2);
    }

    #[test]
    fn rational_exponents() {
        let m3 = Dim::base(0).pow(Ratio::int(3)).unwrap();
        let half = m3.pow(Ratio::new(1, 2).unwrap()).unwrap();
        assert_eq!(half.0[0], Ratio::new(3, 2).unwrap());
        assert_eq!(format!("{}", lookup_unit("W").unwrap().dim), "W (m^2*kg/s^3)");
    }

    #[test]
    fn the_listing_shows_quantity_and_scale() {
        let l = listing();
        let line = |sym: &str| l.lines().find(|x| x.trim_start().starts_with(sym)).unwrap_or_else(|| panic!("{sym} in\n{l}")).to_string();
        let words = |sym: &str| line(sym).split_whitespace().map(String::from).collect::<Vec<_>>().join(" ");
        assert_eq!(words("ft,"), "ft, foot, feet length 0.3048 m");
        assert_eq!(words("Wh"), "Wh * energy 3600 J");
        assert_eq!(words("L,"), "L, l, litre, liter * volume 0.001 m^3");
        assert_eq!(words("rpm"), "rpm frequency 0.10471975511965977 1/s");
        assert_eq!(words("kn,"), "kn, knot speed 0.5144444444444445 m/s");
        assert_eq!(words("degC"), "degC, °C temperature 1 K, zero at 273.15 K");
        assert_eq!(words("deg,"), "deg, ° dimensionless 0.017453292519943295");
        assert!(line("g,").contains(" mass ") && line("g,").ends_with("0.001 kg"), "{}", line("g,"));
    }
}
