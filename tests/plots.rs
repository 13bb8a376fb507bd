//! `rdaa plot` at its boundary: result folders and study files in, SVG and PNG figures and
//! diagnostics out, for the inputs that used to break or mislead the figures.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn rdaa_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rdaa")).args(args).current_dir(dir).output().expect("rdaa runs")
}

fn rdaa(args: &[&str]) -> Output {
    rdaa_in(Path::new(env!("CARGO_MANIFEST_DIR")), args)
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = match std::fs::read_dir(dir) {
        Ok(r) => r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect(),
        Err(_) => Vec::new(),
    };
    v.sort();
    v
}

/// The small grid sweep of the test fixtures (48 points, some infeasible) into `dir`.
fn small_sweep(dir: &Path) -> PathBuf {
    let res = dir.join("res");
    let o = rdaa(&["sweep", "tests/fixtures/sweeps/small.rdaa", "--sweep", "grid", "-q", "--out", s(&res)]);
    assert!(o.status.success(), "{}", text(&o));
    res
}

/// Texts of the SVG's `<text x=".." y="..">..</text>` elements inside the group whose opening
/// tag contains `marker`, as (x, y, text).
fn texts_in_group(svg: &str, marker: &str) -> Vec<Vec<(f64, f64, String)>> {
    let mut groups = Vec::new();
    for part in svg.split("<g ").skip(1).filter(|p| p.split('>').next().unwrap().contains(marker)) {
        let body = part.split("</g>").next().unwrap();
        let mut v = Vec::new();
        for t in body.split("<text ").skip(1) {
            let attr = |name: &str| -> f64 {
                let at = t.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
                t[at..].split('"').next().unwrap().parse().unwrap()
            };
            let content = t.split('>').nth(1).unwrap().split('<').next().unwrap().to_string();
            v.push((attr("x"), attr("y"), content));
        }
        groups.push(v);
    }
    groups
}

#[test]
fn a_huge_leg_label_is_shortened_and_cheap() {
    let d = tempfile::tempdir().unwrap();
    let label = "x".repeat(200_000);
    let study = format!(
        "mission long \"a mission\" {{\n  start (0 m, 0 m, 0 m)\n  climb \"{label}\" to (100 m, 0 m, 50 m) in 1 min\n  cruise \"{label}\" to (2000 m, 0 m, 50 m) in 5 min\n}}\n"
    );
    std::fs::write(d.path().join("long.rdaa"), study).unwrap();
    let out = d.path().join("plots");
    let t = Instant::now();
    let o = rdaa_in(d.path(), &["plot", "missions", "long.rdaa", "--out", s(&out)]);
    let took = t.elapsed();
    assert!(o.status.success(), "{}", text(&o));
    assert!(took < Duration::from_secs(20), "took {took:?}");
    let svg = std::fs::read_to_string(out.join("mission_long.svg")).unwrap();
    assert!(svg.len() < 100_000, "the SVG holds the whole label: {} bytes", svg.len());
    assert!(svg.contains("xxx…"), "the label is cut with an ellipsis");
}

#[test]
fn top_zero_is_a_usage_error_and_no_figure_is_written_twice() {
    let d = tempfile::tempdir().unwrap();
    let res = small_sweep(d.path());
    let out = d.path().join("plots");
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out), "--top", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(stderr(&o).contains("--top"), "{}", text(&o));
    assert!(files(&out).is_empty(), "nothing written: {:?}", files(&out));
    // The same N twice is one figure, written once.
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out), "--top", "5", "--top", "5"]);
    assert!(o.status.success(), "{}", text(&o));
    let wrote: Vec<&str> = std::str::from_utf8(&o.stdout).unwrap().lines().collect();
    let mut unique = wrote.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(wrote.len(), unique.len(), "a file written twice: {wrote:?}");
    assert_eq!(files(&out), ["sweep_parallel.png", "sweep_parallel.svg", "sweep_parallel_top5.png", "sweep_parallel_top5.svg"]);
}

#[test]
fn a_torn_sweep_is_reported_and_its_complete_points_drawn() {
    let d = tempfile::tempdir().unwrap();
    let res = small_sweep(d.path());
    let points = std::fs::read_to_string(res.join("points.csv")).unwrap();
    let lines: Vec<&str> = points.lines().collect();
    assert_eq!(lines.len(), 49);
    // Cut in the middle of the last line, as a kill leaves it.
    let last = lines[48];
    let torn = format!("{}\n{}", lines[..48].join("\n"), &last[..last.len() / 2]);
    std::fs::write(res.join("points.csv"), torn).unwrap();
    let out = d.path().join("plots");
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out), "--top", "5"]);
    assert!(o.status.success(), "{}", text(&o));
    let err = stderr(&o);
    assert!(err.contains("holds 47 complete points of the 48"), "{err}");
    assert!(err.contains("last line is cut off"), "{err}");
    let svg = std::fs::read_to_string(out.join("sweep_parallel.svg")).unwrap();
    assert!(svg.contains("an incomplete sweep: 47 of 48 points"), "the figure says so too");
    // Whole lines missing: fewer points than sweep.json says.
    std::fs::write(res.join("points.csv"), format!("{}\n", lines[..41].join("\n"))).unwrap();
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(stderr(&o).contains("holds 40 complete points of the 48"), "{}", text(&o));
    assert!(!stderr(&o).contains("cut off"), "{}", text(&o));
    // A complete sweep gets no warning.
    std::fs::write(res.join("points.csv"), &points).unwrap();
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out)]);
    assert!(o.status.success() && o.stderr.is_empty(), "{}", text(&o));
    // A short line in the middle is not a torn end: an error that names the line.
    let broken = points.replacen(lines[10], "9,1.0", 1);
    std::fs::write(res.join("points.csv"), broken).unwrap();
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&d.path().join("p2"))]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(stderr(&o).contains("line 11") && stderr(&o).contains("fields"), "{}", text(&o));
}

#[test]
fn a_broken_hover_module_gets_rendered_diagnostics() {
    let d = tempfile::tempdir().unwrap();
    let models = d.path().join("models");
    std::fs::create_dir_all(models.join("thesis")).unwrap();
    let good = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("models/thesis/hover_relations.rdaa")).unwrap();
    assert!(good.contains("power_loading = thrust / power"));
    let bad = good.replace("power_loading = thrust / power", "power_loading = thrust + radius");
    std::fs::write(models.join("thesis/hover_relations.rdaa"), bad).unwrap();
    let out = d.path().join("plots");
    let o = rdaa_in(d.path(), &["plot", "hover", "--models", "models", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = stderr(&o);
    assert!(!err.contains("Diagnostic {") && !err.contains("Span {"), "raw Debug output:\n{err}");
    assert!(err.contains("error[E0315]") && err.contains("hover_relations.rdaa:34:"), "{err}");
    assert!(err.contains("thrust + radius"), "the source line is shown:\n{err}");
    assert!(files(&out).is_empty());
    // A syntax error in the module: rendered too, exit 1.
    std::fs::write(models.join("thesis/hover_relations.rdaa"), good.replace("power_loading = thrust / power", "power_loading = = 1"))
        .unwrap();
    let o = rdaa_in(d.path(), &["plot", "hover", "--models", "models", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(stderr(&o).contains("hover_relations.rdaa:34:") && !stderr(&o).contains("Diagnostic {"), "{}", text(&o));
}

#[test]
fn mission_profiles_have_a_time_panel_si_units_and_labels_that_do_not_overlap() {
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["plot", "missions", "studies/thesis.rdaa", "--out", s(d.path())]);
    assert!(o.status.success(), "{}", text(&o));
    let svg = std::fs::read_to_string(d.path().join("mission_full_sim.svg")).unwrap();
    for want in
        ["Distance over the ground (km)", "Altitude against time", "Time (s)", "duration (s)", "climb rate (m/s)", "path angle (deg)"]
    {
        assert!(svg.contains(want), "the profile shows `{want}`");
    }
    assert!(!svg.contains("min)") && !svg.contains("ft/min"), "no minutes or feet in the figure's own text");
    // The 45-degree climb-out is listed with its angle, and the vertical exaggeration is said.
    assert!(svg.contains(">45</text>") && svg.contains("vertical scale exaggerated about"), "angle and exaggeration stated");
    // The leg numbers: seven in each panel, and no two overlap (digits are at most 7 px wide
    // and 11 px tall at the label size).
    let groups = texts_in_group(&svg, "paint-order=\"stroke\"");
    assert_eq!(groups.len(), 2, "one group of leg numbers per panel");
    for g in &groups {
        let numbers: Vec<&str> = g.iter().map(|t| t.2.as_str()).collect();
        assert_eq!(numbers, ["1", "2", "3", "4", "5", "6", "7"]);
        for (i, a) in g.iter().enumerate() {
            for b in &g[i + 1..] {
                assert!((a.0 - b.0).abs() >= 7.0 || (a.1 - b.1).abs() >= 11.0, "labels {a:?} and {b:?} overlap");
            }
        }
    }
    let svg = std::fs::read_to_string(d.path().join("mission_mission_5.svg")).unwrap();
    assert!(svg.contains(">dive</text>") && svg.contains(">300</text>"), "leg 3 `dive`, 5 min as 300 s");
}

/// A points.csv written by hand: `a` varies, `b` is constant, `fuel` spans eight decades;
/// `feasible` as given.
fn hand_sweep(dir: &Path, feasible: &[u8]) -> PathBuf {
    let res = dir.join("hand");
    std::fs::create_dir_all(&res).unwrap();
    let mut csv = String::from("point,a,b,fuel,\"mass, total\",cost,feasible,violated\n");
    for (i, f) in feasible.iter().enumerate() {
        let fuel = 10f64.powi(i as i32 - 2);
        let violated = if *f == 1 { String::new() } else { "\"tip,fuel\"".to_string() };
        csv.push_str(&format!("{i},{},4,{fuel},{},{fuel},{f},{violated}\n", i as f64 - 3.0, 1.0 + i as f64));
    }
    std::fs::write(res.join("points.csv"), csv).unwrap();
    res
}

#[test]
fn parallel_coordinates_mark_constants_log_axes_and_infeasible_designs() {
    let d = tempfile::tempdir().unwrap();
    let res = hand_sweep(d.path(), &[1, 1, 0, 1, 0, 0, 1, 1, 0, 1]);
    let out = d.path().join("plots");
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out), "--top", "3"]);
    assert!(o.status.success(), "{}", text(&o));
    let svg = std::fs::read_to_string(out.join("sweep_parallel_top3.svg")).unwrap();
    assert!(svg.contains("constant in every design: b = 4"), "the constant column is listed");
    assert!(!svg.contains(">b</text>"), "and gets no axis");
    assert!(svg.contains(">fuel, log</text>"), "fuel spans 8 decades: a log axis");
    assert!(svg.contains(">a</text>") && svg.contains(">mass, total</text>"), "a quoted header is one column");
    assert!(svg.contains("infeasible: 4") && svg.contains("feasible: 6 of all 10 designs"), "legend");
    assert!(svg.contains("3 lowest cost, feasible"));
    // Infeasible designs are drawn first (underneath), in grey; the feasible ones in blue.
    let grey = svg.find("stroke=\"#9a9a9a\"").expect("a grey group");
    let blue = svg.find("stroke=\"#0072B2\"").expect("a blue group");
    assert!(grey < blue, "infeasible designs are drawn under the feasible ones");
    let grey_lines = svg[grey..blue].matches("<polyline").count();
    assert_eq!(grey_lines, 4);
    // --log forces a log axis; a column with values <= 0 or an unknown one is refused.
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out), "--log", "mass, total"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(std::fs::read_to_string(out.join("sweep_parallel.svg")).unwrap().contains(">mass, total, log</text>"));
    for (col, says) in [("a", "values down to -3"), ("nope", "no such column")] {
        let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&d.path().join("p2")), "--log", col]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(stderr(&o).contains(says), "{}", text(&o));
    }
}

#[test]
fn a_sweep_without_a_feasible_design_says_so() {
    let d = tempfile::tempdir().unwrap();
    let res = hand_sweep(d.path(), &[0; 6]);
    let out = d.path().join("plots");
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out), "--top", "200"]);
    assert!(o.status.success(), "{}", text(&o));
    for f in ["sweep_parallel.svg", "sweep_parallel_top200.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(svg.contains("no feasible design"), "{f} says there is no feasible design");
        assert!(!svg.contains("0 lowest cost"), "{f}");
    }
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out), "--feasible"]);
    assert!(o.status.success(), "{}", text(&o));
    let svg = std::fs::read_to_string(out.join("sweep_parallel.svg")).unwrap();
    assert!(svg.contains("no feasible design (--feasible leaves out all 6 designs)") && !svg.contains("all 0 feasible"), "--feasible");
}

#[test]
fn every_starting_design_of_an_optimization_is_inside_the_axes() {
    let d = tempfile::tempdir().unwrap();
    // 14 feasible starts with costs from 1 to 10^4, 3 infeasible ones, and one search.
    let mut trace = String::from("evaluation,search,x,cost,feasible,violated\n");
    for i in 0..17 {
        let (cost, f) = if i < 14 { (10f64.powf(i as f64 * 4.0 / 13.0), 1) } else { (50.0 * i as f64, 0) };
        trace.push_str(&format!("{i},0,{i},{cost},{f},{}\n", if f == 1 { "" } else { "c" }));
    }
    for i in 17..40 {
        trace.push_str(&format!("{i},1,{i},{},1,\n", 1.0 - 0.01 * (i - 17) as f64));
    }
    std::fs::write(d.path().join("trace.csv"), trace).unwrap();
    let out = d.path().join("plots");
    let o = rdaa(&["plot", "optimize", s(d.path()), "--out", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    let svg = std::fs::read_to_string(out.join("optimize_optimize.svg")).unwrap();
    assert!(svg.contains("log scale"), "costs over four decades: a log y axis");
    assert!(svg.contains("feasible starting designs (14)") && svg.contains("infeasible starting designs (3)"));
    // The frame is the first <rect> after the background; every data dot lies inside it.
    let frame = svg.split("<rect x=\"").nth(1).unwrap();
    let n: Vec<f64> = frame.split('"').filter_map(|v| v.parse().ok()).take(4).collect();
    let legend_dots = 2;
    let dots: Vec<(f64, f64)> = svg
        .split("<circle cx=\"")
        .skip(1)
        .map(|c| {
            let v: Vec<f64> = c.split('"').filter_map(|x| x.parse().ok()).take(2).collect();
            (v[0], v[1])
        })
        .collect();
    assert_eq!(dots.len(), 17 + legend_dots, "every start drawn");
    for (x, y) in &dots[..17] {
        assert!(*x >= n[0] && *x <= n[0] + n[2] && *y >= n[1] && *y <= n[1] + n[3], "dot ({x}, {y}) outside the frame {n:?}");
    }
}

#[test]
fn figures_do_not_depend_on_the_thread_count() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (dir, n) in [(&a, "1"), (&b, "3")] {
        let o = rdaa(&["plot", "missions", "studies/thesis.rdaa", "--threads", n, "--out", s(dir.path())]);
        assert!(o.status.success(), "{}", text(&o));
    }
    for f in ["mission_full_sim.png", "mission_full_sim.svg"] {
        assert!(std::fs::read(a.path().join(f)).unwrap() == std::fs::read(b.path().join(f)).unwrap(), "{f} differs");
    }
}

/// Polylines per stroke colour: (grey infeasible, blue feasible, vermillion highlighted).
fn polylines_by_colour(svg: &str) -> (usize, usize, usize) {
    let count = |colour: &str| {
        svg.split("<g ")
            .filter(|g| g.split('>').next().unwrap().contains(&format!("stroke=\"{colour}\"")))
            .map(|g| g.split("</g>").next().unwrap().matches("<polyline").count())
            .sum()
    };
    (count("#9a9a9a"), count("#0072B2"), count("#D55E00"))
}

/// The level names beside the axes (on their white halo), as (height on the page, name).
fn level_labels(svg: &str) -> Vec<(f64, String)> {
    texts_in_group(svg, "stroke=\"#ffffff\"").concat().into_iter().map(|(_, y, t)| (y, t)).collect()
}

#[test]
fn a_sweep_over_table_inputs_draws_each_file_as_a_level_of_its_axis() {
    let d = tempfile::tempdir().unwrap();
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sweeps/variants");
    let res = d.path().join("grid");
    let o = rdaa_in(&fixture, &["sweep", "variants.rdaa", "--sweep", "grid", "-q", "--out", s(&res)]);
    assert!(o.status.success(), "{}", text(&o));
    let points = std::fs::read_to_string(res.join("points.csv")).unwrap();
    assert!(points.contains(",blades/short.csv,"), "the blade column holds the table's path:\n{points}");
    let feasible = points.lines().skip(1).filter(|l| l.split(',').rev().nth(1) == Some("1")).count();
    let infeasible = points.lines().count() - 1 - feasible;
    let out = d.path().join("plots");
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out), "--top", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let all = std::fs::read_to_string(out.join("sweep_parallel.svg")).unwrap();
    assert_eq!(polylines_by_colour(&all), (infeasible, feasible, 0), "one polyline per design");
    assert!(!all.contains("non-finite") && !all.contains("no finite value"), "no design or column is left out");
    let top = std::fs::read_to_string(out.join("sweep_parallel_top2.svg")).unwrap();
    assert_eq!(polylines_by_colour(&top), (infeasible, feasible - 2, 2), "the two cheapest on top");
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out), "--feasible"]);
    assert!(o.status.success(), "{}", text(&o));
    let only = std::fs::read_to_string(out.join("sweep_parallel.svg")).unwrap();
    assert_eq!(polylines_by_colour(&only), (0, feasible, 0), "--feasible");
    // The sweep lists short.csv first: it is the foot of the axis, long.csv its top.
    let labels = level_labels(&all);
    let names: Vec<&str> = labels.iter().map(|(_, t)| t.as_str()).collect();
    assert_eq!(names, ["short.csv", "long.csv"], "the blade axis is labelled by file name");
    assert!(labels[0].0 > labels[1].0, "short.csv below long.csv: {labels:?}");
    // A log axis needs numbers.
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out), "--log", "rotors.blade"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(stderr(&o).contains("holds text"), "{}", text(&o));
}

#[test]
fn a_shard_spaces_the_table_levels_in_the_sweeps_order() {
    let d = tempfile::tempdir().unwrap();
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sweeps/variants");
    let res = d.path().join("shard");
    let o = rdaa_in(&fixture, &["sweep", "variants.rdaa", "--sweep", "latin", "-q", "--shard", "2/3", "--out", s(&res)]);
    assert!(o.status.success(), "{}", text(&o));
    let points = std::fs::read_to_string(res.join("points.csv")).unwrap();
    let first = points.lines().nth(1).unwrap();
    assert!(first.contains("blades/short.csv"), "this shard meets short.csv first: {first}");
    let out = d.path().join("plots");
    let o = rdaa(&["plot", "sweep", s(&res), "--out", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    let svg = std::fs::read_to_string(out.join("sweep_parallel.svg")).unwrap();
    let labels = level_labels(&svg);
    let names: Vec<&str> = labels.iter().map(|(_, t)| t.as_str()).collect();
    assert_eq!(names, ["long.csv", "short.csv"], "the latin sweep lists long.csv first, and so does its axis");
    assert!(labels[0].0 > labels[1].0, "{labels:?}");
    let (grey, blue, _) = polylines_by_colour(&svg);
    assert_eq!(grey + blue, points.lines().count() - 1, "every design is drawn");
}
