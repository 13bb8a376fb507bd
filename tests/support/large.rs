//! Large generated inputs for the checker's scaling: the shapes a hostile review found
//! quadratic (issue 8, defect 7). Shared by `tests/scaling.rs` (what the checker says about
//! them) and `benches/check.rs` (how its time grows with their size).

use std::fmt::Write as _;

/// A mission and a pipeline every study below can run.
const COMMON: &str = "mission hop {\n  start (0 m, 0 m, 0 m)\n  climb \"up\" to (0 m, 0 m, 10 m) in 10 s\n}\n";

fn study(pipeline: &str, geometry: &str) -> String {
    format!("study s {{\n  integrator euler step 1 s\n  run {pipeline} on {geometry} over hop\n}}\n")
}

/// A pipeline reading one geometry parameter.
fn reads(param: &str) -> String {
    format!("pipeline p {{\n  state e: J = 0 J\n  rate e = geometry.{param} * 9.81 m/s^2 * leg.vrate\n  output E = end(e) [J]\n}}\n")
}

/// `g0 <- g1 <- ... <- g(n-1)`, each adding one parameter computed from its parent's.
pub fn extends_chain(n: usize) -> String {
    let mut s = String::from(COMMON);
    s.push_str("geometry g0 { p0 = 1 kg }\n");
    for i in 1..n {
        let _ = writeln!(s, "geometry g{i} extends g{} {{ p{i} = p{} + 1 kg }}", i - 1, i - 1);
    }
    s + &reads(&format!("p{}", n - 1)) + &study("p", &format!("g{}", n - 1))
}

/// One geometry with `n` parameters, each computed from the one before.
pub fn many_parameters(n: usize) -> String {
    let mut s = String::from(COMMON);
    s.push_str("geometry big {\n  p0 = 1 kg\n");
    for i in 1..n {
        let _ = writeln!(s, "  p{i} = p{} + 1 kg", i - 1);
    }
    s.push_str("}\n");
    s + &reads(&format!("p{}", n - 1)) + &study("p", "big")
}

/// `n` one-line geometries.
pub fn many_geometries(n: usize) -> String {
    let mut s = String::from(COMMON);
    for i in 0..n {
        let _ = writeln!(s, "geometry g{i} {{ mass = {} kg }}", i + 1);
    }
    s + &reads("mass") + &study("p", &format!("g{}", n - 1))
}

/// A model with `n` inputs, all bound by the stage that uses it.
pub fn model_inputs(n: usize) -> String {
    let mut s = String::from(COMMON);
    s.push_str("model wide.sum {\n");
    for i in 0..n {
        let _ = writeln!(s, "  in x{i}: W");
    }
    let _ = writeln!(s, "  out total: W\n  total = x0 + x{}\n}}", n - 1);
    s.push_str("geometry g { mass = 1 kg }\npipeline p {\n  state e: J = 0 J\n  stage w = wide.sum {");
    for i in 0..n {
        let _ = write!(s, "{} x{i} = {i} W", if i == 0 { "" } else { "," });
    }
    s.push_str(" }\n  rate e = w.total\n  output E = end(e) [J]\n}\n");
    s + &study("p", "g")
}

/// A pipeline with `n` states, each with a rate.
pub fn many_states(n: usize) -> String {
    let mut s = String::from(COMMON);
    s.push_str("geometry g { mass = 1 kg }\npipeline p {\n");
    for i in 0..n {
        let _ = writeln!(s, "  state s{i}: J = {i} J");
    }
    for i in 0..n {
        let _ = writeln!(s, "  rate s{i} = {} W * leg.vrate / (1 m/s)", i + 1);
    }
    let _ = writeln!(s, "  output E = end(s{}) [J]\n}}", n - 1);
    s + &study("p", "g")
}

/// A pipeline with `n` lets, each reading the one before.
pub fn chained_lets(n: usize) -> String {
    let mut s = String::from(COMMON);
    s.push_str("geometry g { mass = 1 kg }\npipeline p {\n  state e: J = 0 J\n  let l0 = geometry.mass * 9.81 m/s^2 * leg.vrate\n");
    for i in 1..n {
        let _ = writeln!(s, "  let l{i} = l{} + 1 W", i - 1);
    }
    let _ = writeln!(s, "  rate e = l{}\n  output E = end(e) [J]\n}}", n - 1);
    s + &study("p", "g")
}

/// `n` legs that all fail the same check (a climb that loses altitude, E0405), in missions of
/// 500 legs. The first leg of each mission is on line `first_line(k)` of mission `k`.
pub fn erroneous_legs(n: usize) -> String {
    let mut s = String::new();
    let per = 500;
    for m in 0..n.div_ceil(per) {
        let _ = writeln!(s, "mission m{m} {{\n  start (0 m, 0 m, 100 m)");
        for _ in 0..per.min(n - m * per) {
            s.push_str("  climb to (0 m, 0 m, 50 m) in 10 s\n");
        }
        s.push_str("}\n");
    }
    s
}

/// A generator of an input with `n` items.
#[allow(dead_code)] // used by benches/check.rs, not by every includer
pub type Generator = fn(usize) -> String;

/// Every generator, by name, with the size the bench checks.
#[allow(dead_code)]
pub const ALL: &[(&str, Generator, usize)] = &[
    ("extends chain", extends_chain, 4_000),
    ("geometry parameters", many_parameters, 50_000),
    ("one-line geometries", many_geometries, 40_000),
    ("model inputs", model_inputs, 40_000),
    ("states with rates", many_states, 20_000),
    ("chained lets", chained_lets, 40_000),
    ("erroneous legs", erroneous_legs, 50_000),
];
