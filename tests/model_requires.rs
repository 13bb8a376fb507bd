//! A model's `require` at the binary: it becomes a requirement of each stage that uses the
//! model (`stage.NAME`), and every consumer of requirements sees it: a sweep's points
//! (`mission.stage.NAME`), the optimizer's constraints, a run's `missions.csv`, and
//! `rdaa eval` on the module (verdicts printed, exit 0). The fixture is
//! `tests/fixtures/sweeps/model_require.rdaa` (its header says what fails where).

use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Output};

const FIXTURE: &str = "tests/fixtures/sweeps/model_require.rdaa";

fn rdaa(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rdaa")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("rdaa runs")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn rows(path: &Path) -> Vec<HashMap<String, String>> {
    let mut rdr = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = rdr.headers().expect("a header").iter().map(String::from).collect();
    rdr.records().map(|r| header.iter().cloned().zip(r.expect("valid CSV").iter().map(String::from)).collect()).collect()
}

fn num(row: &HashMap<String, String>, col: &str) -> f64 {
    row[col].parse().unwrap_or_else(|_| panic!("column {col}: {:?}", row[col]))
}

#[test]
fn a_models_requirement_prunes_a_sweeps_points_with_its_varied_input() {
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["sweep", FIXTURE, "--sweep", "cells", "-q", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let points = rows(&d.path().join("points.csv"));
    assert_eq!(points.len(), 18, "3 x 3 x 2 points");
    let mut kinds = (0, 0);
    for r in &points {
        let (c, p, reserve) = (num(r, "capacity"), num(r, "power"), num(r, "pack.reserve"));
        let fails = c - 30.0 * p < reserve;
        let want = if fails { ("0", "m.pack.charged") } else { ("1", "") };
        assert_eq!((r["feasible"].as_str(), r["violated"].as_str()), want, "point {} (C {c} J, P {p} W, reserve {reserve} J)", r["point"]);
        if fails {
            kinds.0 += 1
        } else {
            kinds.1 += 1
        }
    }
    // Both verdicts occur, and the varied reserve decides some: 100 J at 3 W keeps 10 J,
    // enough for a reserve of 0 J, not for 20 J.
    assert!(kinds.0 > 0 && kinds.1 > 0, "{kinds:?}");
    let at = |c: f64, p: f64, r: f64| {
        points.iter().find(|x| num(x, "capacity") == c && num(x, "power") == p && num(x, "pack.reserve") == r).unwrap()
    };
    assert_eq!(at(100.0, 3.0, 0.0)["feasible"], "1");
    assert_eq!(at(100.0, 3.0, 20.0)["feasible"], "0");
}

#[test]
fn a_models_requirement_is_a_constraint_of_the_search() {
    // Nothing in the sweep constrains the capacity: only `demo.pack`'s `require charged`
    // with its default reserve of 5 J does, so the least feasible capacity is 35 J.
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["optimize", FIXTURE, "--sweep", "cheapest", "-q", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let best = rows(&d.path().join("optimum.csv"));
    let c = num(&best[0], "capacity");
    assert!((35.0..35.01).contains(&c), "capacity = {c}");
    let trace = rows(&d.path().join("trace.csv"));
    let below: Vec<_> = trace.iter().filter(|r| num(r, "capacity") < 35.0).collect();
    assert!(!below.is_empty(), "the search tried designs below 35 J");
    for r in below {
        assert_eq!((r["feasible"].as_str(), r["violated"].as_str()), ("0", "m.pack.charged"), "capacity {}", r["capacity"]);
    }
}

#[test]
fn a_run_reports_a_stages_requirement_and_eval_prints_the_verdicts() {
    // The study's cell keeps 70 J of 100 J: feasible, and the columns are there.
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["run", FIXTURE, "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let m = rows(&d.path().join("missions.csv"));
    assert_eq!((m[0]["feasible"].as_str(), m[0]["violated"].as_str()), ("true", ""));
    assert!(text(&o).contains("battery / cell over m: feasible"), "{}", text(&o));
    // `rdaa eval` on the module: a violated requirement is printed and is not an error.
    let e = rdaa(&["eval", FIXTURE, "energy=3 J"]);
    assert_eq!(e.status.code(), Some(0), "{}", text(&e));
    let out = String::from_utf8_lossy(&e.stdout);
    assert!(out.contains("left = -2.0 J") && out.contains("require charged  fails"), "{out}");
    let j = rdaa(&["eval", FIXTURE, "energy=30 J", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(&j)));
    assert_eq!(v["requirements"]["charged"], serde_json::Value::Bool(true));
    assert_eq!(v["outputs"]["left"]["value"], serde_json::json!(25.0));
}

#[test]
fn eval_csv_has_a_column_per_requirement() {
    let d = tempfile::tempdir().unwrap();
    let input = d.path().join("in.csv");
    std::fs::write(&input, "energy [J],reserve [J]\n10,5\n4,5\n5,5\n").unwrap();
    let o = rdaa(&["eval", FIXTURE, "--csv", input.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout), "left [J],require.charged\n5.0,true\n-1.0,false\n0.0,true\n");
}
