//! `rdaa optimize` at its boundary: known optima, the bytes whatever the thread count, the
//! budget, a space with no feasible design, and the UAV Challenge against its own grid.

use std::path::Path;
use std::process::{Command, Output};

fn rdaa(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rdaa")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("rdaa runs")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

const FIXTURE: &str = "tests/fixtures/optimize/quadratic.rdaa";

fn optimize(file: &str, which: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["optimize", file, "--sweep", which, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = rdaa(&args);
    assert!(o.status.success(), "{}", text(&o));
    o
}

/// The rows of a CSV file as maps from column name to field.
fn rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut rdr = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = rdr.headers().expect("a header").iter().map(String::from).collect();
    rdr.records().map(|r| header.iter().cloned().zip(r.expect("valid CSV").iter().map(String::from)).collect()).collect()
}

fn num(row: &std::collections::HashMap<String, String>, col: &str) -> f64 {
    row[col].parse().unwrap_or_else(|_| panic!("column {col}: {:?}", row[col]))
}

#[test]
fn finds_the_optimum_on_a_slanted_constraint() {
    let d = tempfile::tempdir().unwrap();
    optimize(FIXTURE, "constrained", d.path(), &[]);
    let best = rows(&d.path().join("optimum.csv"));
    assert_eq!(best.len(), 1);
    let b = &best[0];
    // The closed-form optimum: x = 0.55 m, y = 0.45 m, n = 3, cost 0.125 m^2.
    assert!((num(b, "x") - 0.55).abs() < 1e-3, "x = {}", b["x"]);
    assert!((num(b, "y") - 0.45).abs() < 1e-3, "y = {}", b["y"]);
    assert_eq!(num(b, "n"), 3.0);
    assert!(num(b, "cost") - 0.125 < 1e-5 && num(b, "cost") >= 0.125 - 1e-12, "cost = {}", b["cost"]);
    assert_eq!(b["feasible"], "1");
    assert!(num(b, "s") >= 1.0, "the constraint holds");
    // The best row is the trace's row of the same evaluation.
    let trace = rows(&d.path().join("trace.csv"));
    let same = trace.iter().find(|r| r["evaluation"] == b["evaluation"]).expect("the optimum is in the trace");
    assert_eq!(same["cost"], b["cost"]);
    // Evaluations are numbered in order, the starting sample first, and none is repeated.
    for (i, r) in trace.iter().enumerate() {
        assert_eq!(r["evaluation"], i.to_string());
    }
    assert_eq!(trace.iter().filter(|r| r["search"] == "0").count(), 64, "--starts defaults to 64");
    let mut designs: Vec<(String, String, String)> = trace.iter().map(|r| (r["x"].clone(), r["y"].clone(), r["n"].clone())).collect();
    designs.sort();
    designs.dedup();
    assert_eq!(designs.len(), trace.len(), "no design is evaluated twice");
}

#[test]
fn threads_do_not_change_the_bytes() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    optimize(FIXTURE, "constrained", a.path(), &["--threads", "1"]);
    optimize(FIXTURE, "constrained", b.path(), &["--threads", "2"]);
    for f in ["optimum.csv", "trace.csv", "optimize.json"] {
        assert_eq!(std::fs::read(a.path().join(f)).unwrap(), std::fs::read(b.path().join(f)).unwrap(), "{f}");
    }
}

#[test]
fn the_budget_caps_the_evaluations() {
    let d = tempfile::tempdir().unwrap();
    optimize(FIXTURE, "constrained", d.path(), &["--starts", "10", "--max-evals", "40"]);
    let trace = rows(&d.path().join("trace.csv"));
    assert_eq!(trace.len(), 40);
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(d.path().join("optimize.json")).unwrap()).unwrap();
    assert_eq!(json["evaluations"], 40);
    assert!(json["searches"].as_array().unwrap().iter().any(|s| s["stop"] == "evaluation budget spent"), "{json}");
}

#[test]
fn no_feasible_design_is_said_and_leaves_an_empty_optimum() {
    let d = tempfile::tempdir().unwrap();
    let o = optimize(FIXTURE, "impossible", d.path(), &[]);
    assert!(text(&o).contains("no feasible design found"), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(d.path().join("optimum.csv")).unwrap(), "evaluation,x,cost,feasible,violated\n");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(d.path().join("optimize.json")).unwrap()).unwrap();
    assert!(json["best"].is_null());
    assert!(rows(&d.path().join("trace.csv")).iter().all(|r| r["violated"] == "out_of_reach"));
}

#[test]
fn bad_options_are_usage_errors() {
    for args in [["--tol", "0"], ["--tol", "abc"], ["--starts", "0"], ["--max-evals", "0"]] {
        let d = tempfile::tempdir().unwrap();
        let mut all = vec!["optimize", FIXTURE, "--out", d.path().to_str().unwrap()];
        all.extend_from_slice(&args);
        let o = rdaa(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(std::fs::read_dir(d.path()).unwrap().next().is_none(), "{args:?} wrote files");
    }
    // More starting designs than the whole budget is refused before anything is allocated
    // (4e9 starts used to ask for 96 GB).
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&[
        "optimize",
        FIXTURE,
        "--sweep",
        "constrained",
        "--starts",
        "4000000000",
        "--max-evals",
        "100",
        "--out",
        d.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--starts 4000000000 is more than --max-evals 100"), "{}", text(&o));
    assert!(std::fs::read_dir(d.path()).unwrap().next().is_none(), "nothing written");
    // A file with several sweeps needs --sweep, and says which there are.
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["optimize", FIXTURE, "--out", d.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("constrained") && text(&o).contains("impossible"), "{}", text(&o));
}

/// The UAV Challenge sweep: the optimizer beats the best of the sweep's own 25,920-point
/// grid, with a fraction of the evaluations.
#[test]
fn beats_the_uav_challenge_grid() {
    let (s, o) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let run = rdaa(&["sweep", "studies/uav_challenge.rdaa", "-q", "--out", s.path().to_str().unwrap()]);
    assert!(run.status.success(), "{}", text(&run));
    let grid_best = num(&rows(&s.path().join("ranking.csv"))[0], "cost");
    optimize("studies/uav_challenge.rdaa", "lightest", o.path(), &[]);
    let best = &rows(&o.path().join("optimum.csv"))[0];
    let evaluations = rows(&o.path().join("trace.csv")).len();
    assert_eq!(best["feasible"], "1");
    assert!(num(best, "reserve") >= 20.0 && num(best, "blade_loading") <= 0.12);
    assert!(num(best, "cost") < grid_best, "optimizer {} kg against the grid's {grid_best} kg", best["cost"]);
    assert!(evaluations <= 5000 && evaluations * 5 < 25_920, "{evaluations} evaluations");
}

#[test]
fn plot_optimize_draws_the_convergence() {
    let (d, p) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    optimize(FIXTURE, "constrained", d.path(), &["--searches", "2"]);
    let o = rdaa(&["plot", "optimize", d.path().to_str().unwrap(), "--out", p.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let svg = std::fs::read_to_string(p.path().join("optimize_constrained.svg")).unwrap();
    for label in ["Optimization of constrained", "starting designs", "search 1", "search 2", "Cost (m^2)"] {
        assert!(svg.contains(label), "the figure shows `{label}`");
    }
    assert!(!svg.contains("search 3"), "two searches, two curves");
    assert!(p.path().join("optimize_constrained.png").metadata().unwrap().len() > 1000);
    // A folder without a trace is an I/O error that names the file.
    let e = tempfile::tempdir().unwrap();
    let o = rdaa(&["plot", "optimize", e.path().to_str().unwrap(), "--out", p.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("trace.csv"), "{}", text(&o));
}

#[test]
fn a_pipeline_requirement_is_a_constraint_of_the_search() {
    // Nothing in the sweep constrains the capacity: only the pipeline's `require charge`
    // (the battery-like state stays >= 0 J over 30 s at 1 W) does, so the least feasible
    // capacity is 30 J. Below it the design is infeasible, named `m.charge` in the trace.
    let d = tempfile::tempdir().unwrap();
    optimize("tests/fixtures/sweeps/require.rdaa", "cheapest", d.path(), &[]);
    let best = rows(&d.path().join("optimum.csv"));
    assert_eq!(best.len(), 1);
    let c = num(&best[0], "capacity");
    assert!((30.0..30.01).contains(&c), "capacity = {c}");
    assert_eq!(best[0]["feasible"], "1");
    let trace = rows(&d.path().join("trace.csv"));
    let below: Vec<_> = trace.iter().filter(|r| num(r, "capacity") < 30.0).collect();
    assert!(!below.is_empty(), "the search tried designs below 30 J");
    for r in below {
        assert_eq!((r["feasible"].as_str(), r["violated"].as_str()), ("0", "m.charge"), "capacity {}", r["capacity"]);
    }
}
