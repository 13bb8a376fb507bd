//! How rdaa writes numbers, in one place: shortest round-trip for the files, the thesis's
//! printed `%.4e` style for its tables, and trimmed scientific notation for axis labels.

/// Shortest representation that reads back to the same bits (`NaN`, `inf`, `-inf` for the
/// non-finite): every number in the CSV and JSON outputs.
pub fn shortest(x: f64) -> String {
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

/// Like MATLAB's `%.{decimals}e`: a two-digit exponent with its sign (`2.1504e-08`).
pub fn matlab_e(x: f64, decimals: usize) -> String {
    let s = format!("{:.*e}", decimals, x);
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let e: i32 = e.parse().unwrap_or(0);
    format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
}

/// Five significant figures, as the thesis prints its tables (`0` for zero).
pub fn five_figures(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.is_finite() {
        matlab_e(x, 4)
    } else {
        shortest(x)
    }
}

/// `v` as mantissa e exponent `e` with `d` mantissa decimals, trailing zeros trimmed
/// (`1.5e6`, `5e-4`): axis labels.
pub fn trimmed_e(v: f64, e: i32, d: usize) -> String {
    let mut e = e;
    let mut m = v / 10f64.powi(e);
    // Rounding may carry the mantissa to 10 (9.99 → "10.0"): renormalise.
    let rounded: f64 = format!("{m:.d$}").parse().unwrap_or(m);
    if rounded.abs() >= 10.0 {
        e += 1;
        m = v / 10f64.powi(e);
    }
    let ms = trim_zeros(format!("{m:.d$}"));
    format!("{ms}e{e}")
}

/// A decimal without trailing zeros (`2.50` → `2.5`, `3.0` → `3`), and never `-0`.
pub fn trim_zeros(s: String) -> String {
    if s.contains('.') {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        fix_neg_zero(t.to_string())
    } else {
        fix_neg_zero(s)
    }
}

/// `-0`, `-0.0` → `0`.
pub fn fix_neg_zero(s: String) -> String {
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats() {
        assert_eq!(matlab_e(2.1504e-8, 4), "2.1504e-08");
        assert_eq!(matlab_e(5.1009e10, 4), "5.1009e+10");
        assert_eq!(five_figures(0.0), "0");
        assert_eq!(five_figures(f64::INFINITY), "inf");
        assert_eq!(shortest(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(trimmed_e(9.996e5, 5, 2), "1e6");
        assert_eq!(trim_zeros("-0.00".into()), "0");
    }
}
