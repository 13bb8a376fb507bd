//! The checker on large generated inputs (issue 8, defect 7): what it says about them. How its
//! time grows with their size is measured by `cargo bench --bench check` (it printed ratios
//! near 4 for 4x the input, i.e. linear; see the README).

#[path = "support/large.rs"]
mod large;

use rdaa::loader::{self, SearchPath};

fn check(text: &str) -> (rdaa::loader::World, rdaa::check::Checked) {
    let (world, diags) = loader::load_text("large.rdaa", text, &SearchPath::new(&[], None));
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let checked = rdaa::check::everything(&world, None);
    (world, checked)
}

fn clean(text: &str) -> rdaa::check::Study {
    let (world, c) = check(text);
    assert!(c.diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &c.diags[..c.diags.len().min(3)]));
    c.study.expect("the study checks")
}

/// Runs the study's only case and returns its mission output E.
fn energy(st: &rdaa::check::Study) -> f64 {
    let r = rdaa::exec::run_study(st);
    r[0].mission[0]
}

#[test]
fn a_long_extends_chain_resolves_every_parameter() {
    let n = 2_000;
    let st = clean(&large::extends_chain(n));
    // The leaf's last parameter is n kg: E = n kg * g * 10 m.
    assert!((energy(&st) - n as f64 * 9.81 * 10.0).abs() < 1e-6 * n as f64);
}

#[test]
fn a_geometry_with_many_parameters() {
    let n = 20_000;
    let st = clean(&large::many_parameters(n));
    assert!((energy(&st) - n as f64 * 9.81 * 10.0).abs() < 1e-6 * n as f64);
}

#[test]
fn many_one_line_geometries() {
    let n = 20_000;
    let st = clean(&large::many_geometries(n));
    assert!((energy(&st) - n as f64 * 9.81 * 10.0).abs() < 1e-6 * n as f64);
}

#[test]
fn a_model_with_many_inputs() {
    let n = 20_000;
    let st = clean(&large::model_inputs(n));
    // total = x0 + x(n-1) = (n - 1) W over 10 s.
    assert!((energy(&st) - (n - 1) as f64 * 10.0).abs() < 1e-9 * n as f64);
}

#[test]
fn many_states_with_rates() {
    let n = 10_000;
    let st = clean(&large::many_states(n));
    // s(n-1) starts at (n-1) J and gains n W * 1 for 10 s.
    assert!((energy(&st) - ((n - 1) as f64 + n as f64 * 10.0)).abs() < 1e-9 * n as f64);
    assert_eq!(st.programs[0].states.len(), n);
}

#[test]
fn a_long_chain_of_lets() {
    let n = 20_000;
    let st = clean(&large::chained_lets(n));
    // l(n-1) = m g vrate + (n-1) W, for 10 s.
    assert!((energy(&st) - (9.81 + (n - 1) as f64) * 10.0).abs() < 1e-6 * n as f64);
}

#[test]
fn every_erroneous_leg_is_reported_where_it_is() {
    let n = 20_000;
    let (world, c) = check(&large::erroneous_legs(n));
    assert_eq!(c.diags.len(), n);
    assert!(c.diags.iter().all(|d| d.code == "E0405"));
    // Missions of 500 legs, 3 lines of frame each: leg j of mission k is on line k*503 + 3 + j.
    for (i, d) in c.diags.iter().enumerate().step_by(997) {
        let (k, j) = (i / 500, i % 500);
        let (line, col) = world.sources.line_col(d.span.unwrap().file, d.span.unwrap().start);
        assert_eq!((line, col), (k * 503 + 3 + j, 3), "diagnostic {i}");
    }
}

/// A function that calls another twice, 40 deep, would inline 2^40 copies: it is refused
/// (E0342) after a bounded number of inlined calls instead of running for ever.
#[test]
fn exponentially_expanding_functions_are_refused() {
    let mut text = String::from("fn f0(x: m): m = x + 1 m\n");
    for k in 1..40 {
        text.push_str(&format!("fn f{k}(x: m): m = f{}(x) + f{}(x)\n", k - 1, k - 1));
    }
    text.push_str("geometry g { a = f39(1 m) }\n");
    let (world, c) = check(&text);
    assert!(c.diags.iter().all(|d| d.code == "E0342"), "{}", rdaa::diag::render(&world.sources, &c.diags[..3]));
    assert!(c.diags.iter().any(|d| d.message.contains("inlined calls")));
    assert!(c.diags.len() < 200, "{} diagnostics", c.diags.len());
}

/// A long `extends` chain that ends in an unknown geometry, and one long cycle: each is
/// reported once (E0410 at the unknown parent, E0411 from the cycle's first member), and
/// each chain is walked once, not once per member.
#[test]
fn a_long_broken_chain_and_a_long_cycle_are_reported_once() {
    let n = 4_000;
    let unknown: String = (0..n).map(|i| format!("geometry g{i} extends g{} {{ a{i} = 1 m }}\n", i + 1)).collect();
    let (_, c) = check(&unknown);
    let codes: Vec<&str> = c.diags.iter().map(|d| d.code).collect();
    assert_eq!(codes, ["E0410"], "{:?}", c.diags.iter().map(|d| &d.message).collect::<Vec<_>>());
    let cycle: String = (0..n).map(|i| format!("geometry g{i} extends g{} {{ a{i} = 1 m }}\n", (i + 1) % n)).collect();
    let (world, c) = check(&cycle);
    assert_eq!(c.diags.len(), 1);
    assert_eq!(c.diags[0].code, "E0411");
    assert_eq!(world.sources.line_col(c.diags[0].span.unwrap().file, c.diags[0].span.unwrap().start), (1, 10));
}
