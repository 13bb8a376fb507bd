//! "Nice" axis ticks (steps of 1, 2 or 5 times a power of ten) and compact number labels.

use crate::numfmt::{fix_neg_zero, trim_zeros, trimmed_e};

/// The nice step (1, 2 or 5 × 10^k) giving at most about `target` intervals over `span`.
pub fn nice_step(span: f64, target: usize) -> f64 {
    let target = target.max(1) as f64;
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let raw = span / target;
    let mag = 10f64.powf(raw.log10().floor());
    let n = raw / mag;
    // Smallest nice multiple not below the raw step (tolerance for n = 2.0000000001 etc.).
    let m = if n <= 1.0 + 1e-9 {
        1.0
    } else if n <= 2.0 + 1e-9 {
        2.0
    } else if n <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// Tick positions: every multiple of a nice step inside `[lo, hi]` (ends included when they
/// fall on a multiple), aiming for about `target` intervals.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> (f64, Vec<f64>) {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let step = nice_step(hi - lo, target);
    let eps = step * 1e-7;
    let first = ((lo - eps) / step).ceil() as i64;
    let last = ((hi + eps) / step).floor() as i64;
    let mut v = Vec::new();
    // In i128: near the f64 limits the indices saturate and an i64 difference would wrap.
    if last >= first && (last as i128 - first as i128) <= 1000 {
        for i in first..=last {
            // i * step (not an accumulated sum): no drift, and exact zero at i = 0.
            v.push(i as f64 * step);
        }
    }
    (step, v)
}

/// Labels for ticks of a given step: plain decimals with just the digits the step needs
/// (`0.25` → not produced; steps are 1/2/5 so `0.002` has 3 decimals), and scientific notation
/// (`5e-4`, `1.2e-3`, `1.5e6`) only when plain decimals would need more than 3 decimals or the
/// numbers reach a million.
pub fn tick_labels(values: &[f64], step: f64) -> Vec<String> {
    let e_step = step.abs().log10().floor() as i32;
    let max_abs = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let scientific = e_step < -3 || max_abs >= 1e6;
    values
        .iter()
        .map(|&v| {
            let q = (v / step).round() * step;
            if q == 0.0 || q.abs() < step * 1e-6 {
                return "0".to_string();
            }
            if scientific {
                let e = q.abs().log10().floor() as i32;
                let d = (e - e_step).clamp(0, 6) as usize;
                trimmed_e(q, e, d)
            } else {
                let d = (-e_step).max(0) as usize;
                trim_zeros(format!("{q:.d$}"))
            }
        })
        .collect()
}

/// A short label for one arbitrary value (axis minima/maxima): about 4 significant digits,
/// scientific below 1e-3 and from 1e5 on, integers between 1000 and 1e5.
pub fn compact(v: f64) -> String {
    if v.is_nan() {
        return "NaN".to_string();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".to_string() } else { "-inf".to_string() };
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let e = a.log10().floor() as i32;
        return trimmed_e(v, e, 2);
    }
    if a >= 1000.0 {
        return fix_neg_zero(format!("{v:.0}"));
    }
    let d = (3 - a.log10().floor() as i32).max(0) as usize;
    trim_zeros(format!("{v:.d$}"))
}

/// `n` with thousands separators: 1400000 → "1,400,000".
pub fn group_thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::with_capacity(s.len() + s.len() / 3);
    for (i, ch) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(ch);
    }
    out
}

/// English ordinal: 1st, 2nd, 3rd, 4th, 11th, 12th, 13th, 21st...
pub fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// Ticks of a logarithmic axis spanning `10^lo .. 10^hi`, as (decimal log, label): every
/// decade (every k-th when there are more than `target`), and when the span is under about
/// two decades, the 2s and 5s too, so that a log axis always has at least two labels.
pub fn log_ticks(lo: f64, hi: f64, target: usize) -> Vec<(f64, String)> {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    if !(lo.is_finite() && hi.is_finite()) || hi - lo > 600.0 {
        return Vec::new();
    }
    let eps = 1e-9;
    let (first, last) = ((lo - eps).ceil() as i64, (hi + eps).floor() as i64);
    let decades = (last - first + 1).max(0) as usize;
    let at = |e: i64, m: f64| (m.log10() + e as f64, compact(m * 10f64.powi(e as i32)));
    if decades >= 3 {
        let k = decades.div_ceil(target.max(1)).max(1) as i64;
        return (first..=last).filter(|e| e.rem_euclid(k) == 0).map(|e| at(e, 1.0)).collect();
    }
    for mantissas in [&[1.0, 2.0, 5.0][..], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0][..]] {
        let ticks: Vec<(f64, String)> = ((lo.floor() as i64)..=(hi.ceil() as i64))
            .flat_map(|e| mantissas.iter().map(move |&m| at(e, m)))
            .filter(|(p, _)| *p >= lo - eps && *p <= hi + eps)
            .collect();
        if ticks.len() >= 3 {
            return ticks;
        }
    }
    // Under a factor of two: plain ticks at nice values, placed by their logarithm.
    let (step, ticks) = nice_ticks(10f64.powf(lo), 10f64.powf(hi), target);
    let labels = tick_labels(&ticks, step);
    ticks.iter().zip(labels).filter(|(t, _)| **t > 0.0).map(|(t, l)| (t.log10(), l)).collect()
}
