//! The command line at its boundary: exit codes, output files, determinism across thread
//! counts, and model modules added at run time without a rebuild.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rdaa(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rdaa")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("rdaa runs")
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// The records of a CSV file (header first), read with the csv crate.
fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .records()
        .map(|r| r.expect("valid CSV").iter().map(String::from).collect())
        .collect()
}

#[test]
fn same_bytes_with_one_and_two_threads() {
    let d1 = tempfile::tempdir().unwrap();
    let d2 = tempfile::tempdir().unwrap();
    for (dir, n) in [(&d1, "1"), (&d2, "2")] {
        let o = rdaa(&["run", "studies/thesis.rdaa", "--threads", n, "-q", "--out", dir.path().to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
    }
    for f in ["legs.csv", "missions.csv"] {
        let a = std::fs::read(d1.path().join(f)).unwrap();
        let b = std::fs::read(d2.path().join(f)).unwrap();
        assert!(a.len() > 1000, "{f} has content");
        assert!(a == b, "{f} differs between --threads 1 and --threads 2");
    }
}

#[test]
fn json_output_has_the_same_numbers() {
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["run", "studies/thesis.rdaa", "-q", "--format", "json", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(d.path().join("missions.json")).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 63, "9 (pipeline, geometry) pairs x 7 missions");
    let cols: Vec<&str> = v["columns"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    for c in ["case", "geometry", "mission", "fuel_kg", "final_mass_kg"] {
        assert!(cols.contains(&c), "missions.json has column {c}");
    }
    let units: Vec<&str> = v["columns"].as_array().unwrap().iter().map(|c| c["unit"].as_str().unwrap()).collect();
    assert_eq!(units[cols.iter().position(|c| *c == "fuel_kg").unwrap()], "kg");
}

#[test]
fn output_contract_columns() {
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["run", "studies/thesis.rdaa", "-q", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let legs = csv_rows(&d.path().join("legs.csv"));
    for c in ["case", "geometry", "mission", "leg", "duration_s", "mdot_end_kg_s", "fuel_kg"] {
        assert!(legs[0].iter().any(|h| h == c), "legs.csv has {c}");
    }
    let missions = csv_rows(&d.path().join("missions.csv"));
    for c in ["case", "geometry", "mission", "fuel_kg", "final_mass_kg"] {
        assert!(missions[0].iter().any(|h| h == c), "missions.csv has {c}");
    }
    // Legs are numbered from 1 and cases are the three models.
    assert_eq!(legs[1][..4], ["model_one", "point_mass", "mission_1", "1"]);
    for case in ["model_one", "model_two", "model_three"] {
        assert!(missions.iter().any(|r| r[0] == case), "missions.csv has case {case}");
    }
}

#[test]
fn a_new_model_module_in_a_models_folder_needs_no_rebuild() {
    let dir = tempfile::tempdir().unwrap();
    let models = dir.path().join("lib");
    std::fs::create_dir_all(models.join("forward")).unwrap();
    // A forward-flight induced velocity module the binary has never seen (Glauert, solved
    // by fixed-point iteration unrolled a few times: a file, not Rust).
    std::fs::write(
        models.join("forward/induced.rdaa"),
        r#"model forward.induced "Hover induced velocity and power, ideal momentum theory" {
  in thrust: N
  in rho: kg/m^3
  in radius: m
  out v_i: m/s
  out power: W
  let area = pi * radius^2
  v_i = sqrt(thrust / (2 * rho * area))
  power = thrust * v_i
}
"#,
    )
    .unwrap();
    let study = dir.path().join("study.rdaa");
    std::fs::write(
        &study,
        format!(
            r#"use forward.induced
import "{}"
geometry quad {{
  mass = 2 kg
  radius = 0.2 m
}}
pipeline hover_only {{
  stage rotor = forward.induced {{ thrust = geometry.mass * 9.80665 m/s^2, rho = 1.225 kg/m^3, radius = geometry.radius }}
  output P_W = last(rotor.power) [W]
  output E_Wh = integral(rotor.power) [Wh]
}}
study s {{
  integrator euler step 1 s
  run hover_only on quad over vertical_climb
}}
"#,
            repo("missions/thesis/vertical_climb.rdaa").display()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = rdaa(&["run", study.to_str().unwrap(), "--models", models.to_str().unwrap(), "-q", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let missions = csv_rows(&out.join("missions.csv"));
    let p: f64 = missions[1][missions[1].len() - 2].parse().unwrap();
    let t: f64 = 2.0 * 9.80665;
    let expect = t * (t / (2.0 * 1.225 * std::f64::consts::PI * 0.04)).sqrt();
    assert!((p - expect).abs() < 1e-9 * expect, "hover power {p} W, expected {expect} W");
    // Without the folder the module is not found: a located error, exit 1.
    let o = rdaa(&["check", study.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("model module `forward.induced` not found"), "{}", text(&o));
    // `rdaa models` lists it with its units.
    let o = rdaa(&["models", "--models", models.to_str().unwrap(), "forward"]);
    let t = text(&o);
    assert!(t.contains("forward.induced") && t.contains("in  thrust: N") && t.contains("out power: W"), "{t}");
}

#[test]
fn models_lists_array_inputs_and_outputs_with_their_shape() {
    // rotor.bem_linear takes its stations as arrays (`in r: m[]`) and gives per-station
    // loads (`out Np: N/m[]`); the listing used to drop the `[]` and show one number.
    let o = rdaa(&["models", "rotor.bem_linear"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(t.contains("  in  r: m[]\n") && t.contains("  out Np: N/m[]\n"), "{t}");
    assert!(t.contains("  in  blades: 1\n") && t.contains("  out thrust: N\n"), "{t}");
}

#[test]
fn a_failed_run_keeps_the_previous_results() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("legs.csv"), "previous good result\n").unwrap();
    let bad = dir.path().join("bad.rdaa");
    std::fs::write(&bad, "geometry g { mass = 1 kg + 1 m }\n").unwrap();
    let o = rdaa(&["run", bad.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(out.join("legs.csv")).unwrap(), "previous good result\n");
    let names: Vec<String> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, vec!["legs.csv".to_string()], "no partial or temporary files");
}

#[test]
fn output_into_a_file_path_is_an_io_error() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not_a_dir");
    std::fs::write(&file, "keep me").unwrap();
    let o = rdaa(&["run", "studies/thesis.rdaa", "-q", "--out", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
}

#[test]
fn exit_codes() {
    assert_eq!(rdaa(&[]).status.code(), Some(2), "no subcommand is a usage error");
    assert_eq!(rdaa(&["run", "no/such/file.rdaa"]).status.code(), Some(2), "a missing file is an I/O error");
    assert_eq!(rdaa(&["check", "studies"]).status.code(), Some(2), "a directory is an I/O error");
    assert_eq!(rdaa(&["check", "studies/thesis.rdaa"]).status.code(), Some(0));
    assert_eq!(rdaa(&["run", "studies/thesis.rdaa", "--threads", "0"]).status.code(), Some(2));
    // Defect 6: a thread count no machine has is a usage error, not threads spawned without end.
    let o = rdaa(&["run", "studies/thesis.rdaa", "--threads", "99999999999"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("at most") && text(&o).contains("threads"), "{}", text(&o));
    let o = rdaa(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    for sub in ["check", "run", "graph", "models", "units", "compare", "sweep", "merge", "optimize", "plot", "disasm"] {
        let o = rdaa(&[sub, "--help"]);
        assert_eq!(o.status.code(), Some(0), "`rdaa {sub} --help`");
        assert!(text(&o).contains("Example"), "`rdaa {sub} --help` shows examples");
    }
}

#[test]
fn check_lists_the_departures() {
    let o = rdaa(&["check", "studies/thesis.rdaa", "--departures"]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("6 dimension departures"), "{t}");
    assert_eq!(t.matches("because:").count(), 6, "{t}");
    assert!(t.contains("models/thesis/hover_power.rdaa"), "{t}");
}

#[test]
fn graph_is_dot() {
    let o = rdaa(&["graph", "studies/thesis.rdaa"]);
    let t = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success());
    assert!(t.starts_with("digraph"), "{t}");
    assert!(t.contains("cluster_model_three") && t.contains("energy") && t.contains("->"), "{t}");
}

#[test]
fn compare_reports_the_thesis_match() {
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["run", "studies/thesis.rdaa", "-q", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success());
    let o = rdaa(&["compare", d.path().to_str().unwrap()]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("all        342     0           6  (348 cells)"), "{t}");
    assert!(!t.contains("UNEXPECTED"), "{t}");
    // Tables in number order, not as strings (8.16 used to come before 8.3).
    let differing: Vec<&str> =
        t.lines().skip_while(|l| !l.starts_with("cells that differ")).skip(1).map(|l| l.split_whitespace().next().unwrap()).collect();
    assert_eq!(differing, ["8.3", "8.4", "8.5", "8.5", "8.6", "8.16"], "{t}");
    let json = String::from_utf8(rdaa(&["compare", "--json", d.path().to_str().unwrap()]).stdout).unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let tables: Vec<&str> = v["cells"].as_array().unwrap().iter().map(|c| c["table"].as_str().unwrap()).collect();
    let key = |t: &str| -> (u32, u32) {
        let (a, b) = t.split_once('.').unwrap();
        (a.parse().unwrap(), b.parse().unwrap())
    };
    assert!(tables.windows(2).all(|w| key(w[0]) <= key(w[1])), "cells in table order");
}

/// Width and height of a PNG, from its IHDR chunk.
fn png_size(png: &[u8]) -> (u32, u32) {
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    (u32::from_be_bytes(png[16..20].try_into().unwrap()), u32::from_be_bytes(png[20..24].try_into().unwrap()))
}

#[test]
fn plots_are_written_as_svg_and_png() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().to_str().unwrap();
    let o = rdaa(&["plot", "hover", "--out", out]);
    assert!(o.status.success(), "{}", text(&o));
    let o = rdaa(&["plot", "missions", "studies/thesis.rdaa", "--out", out]);
    assert!(o.status.success(), "{}", text(&o));
    for name in ["hover_power_loading", "hover_cp_vs_ct", "hover_figure_of_merit", "mission_full_sim", "mission_vertical_climb"] {
        let svg = std::fs::read_to_string(d.path().join(format!("{name}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{name}.svg");
        let png = std::fs::read(d.path().join(format!("{name}.png"))).unwrap();
        let (w, h) = png_size(&png);
        assert!(w >= 900 && h >= 600, "{name}.png is {w}x{h}");
    }
    let svg = std::fs::read_to_string(d.path().join("hover_cp_vs_ct.svg")).unwrap();
    for label in ["Thrust Coefficient (C_T)", "Power Coefficient (C_P)", "k = 1.15", "Simplified Momentum Theory"] {
        assert!(svg.contains(label), "C_P vs C_T figure shows `{label}`");
    }
    let svg = std::fs::read_to_string(d.path().join("mission_mission_5.svg")).unwrap();
    assert!(svg.contains(">dive</text>") && svg.contains(">300</text>"), "legs are listed, in seconds");
}

#[test]
fn sweep_parallel_coordinates() {
    let d = tempfile::tempdir().unwrap();
    let res = d.path().join("res");
    let o = rdaa(&["sweep", "tests/fixtures/sweeps/small.rdaa", "--sweep", "grid", "-q", "--out", res.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let out = d.path().join("plots");
    let o = rdaa(&["plot", "sweep", res.to_str().unwrap(), "--out", out.to_str().unwrap(), "--top", "5"]);
    assert!(o.status.success(), "{}", text(&o));
    let svg = std::fs::read_to_string(out.join("sweep_parallel_top5.svg")).unwrap();
    for label in ["mass (kg)", "radius (m)", "E_short (Wh)", "5 lowest cost, feasible", "all 48 designs"] {
        assert!(svg.contains(label), "parallel plot shows `{label}`");
    }
    assert!(png_size(&std::fs::read(out.join("sweep_parallel.png")).unwrap()).0 >= 1400);
}

#[test]
fn the_project_models_folder_named_again_is_not_a_duplicate() {
    let o = rdaa(&["check", "studies/thesis.rdaa", "--models", "models"]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn a_closed_pipe_is_not_an_error() {
    use std::io::Read;
    let d = tempfile::tempdir().unwrap();
    assert!(rdaa(&["run", "studies/thesis.rdaa", "-q", "--out", d.path().to_str().unwrap()]).status.success());
    // `compare --json` writes ~100 kB, more than a pipe holds, so the write really hits EPIPE.
    let mut child = Command::new(env!("CARGO_BIN_EXE_rdaa"))
        .args(["compare", "--json", d.path().to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap(); // then the pipe closes
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
}

/// The UAV Challenge study answers its question: one design runs out of energy, the other
/// lands with a reserve.
#[test]
fn uav_challenge_study_tells_which_design_meets_the_mission() {
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["run", "studies/uav_challenge.rdaa", "-q", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let m = csv_rows(&d.path().join("missions.csv"));
    let ri = m[0].iter().position(|c| c == "reserve_pct").unwrap();
    let reserve = |geo: &str| -> f64 { m.iter().find(|r| r[1] == geo).unwrap()[ri].parse().unwrap() };
    assert!(reserve("heli_small") < 0.0, "the small battery runs out");
    assert!(reserve("heli_long") > 10.0, "the long rotor lands with a reserve");
    // The requirements say the same: the small battery runs out on the way back (leg 4).
    let col = |n: &str| m[0].iter().position(|c| c == n).unwrap();
    let row = |geo: &str| m.iter().find(|r| r[1] == geo).unwrap();
    let small = row("heli_small");
    assert_eq!((small[col("feasible")].as_str(), small[col("violated")].as_str()), ("false", "charge"));
    assert_eq!(small[col("violated_leg")], "4");
    assert_eq!(row("heli_long")[col("feasible")], "true");
}

#[test]
fn modules_that_use_each_other_or_themselves_load_once() {
    let dir = tempfile::tempdir().unwrap();
    let models = dir.path().join("lib");
    std::fs::create_dir_all(&models).unwrap();
    let module = |id: &str, uses: &str| format!("use {uses}\nmodel {id} {{\n  in x: m\n  out y: m\n  y = 2 * x\n}}\n");
    std::fs::write(models.join("ping.rdaa"), module("ping", "pong")).unwrap();
    std::fs::write(models.join("pong.rdaa"), module("pong", "ping")).unwrap();
    std::fs::write(models.join("narcissus.rdaa"), module("narcissus", "narcissus")).unwrap();
    let study = dir.path().join("s.rdaa");
    std::fs::write(&study, "use ping\nuse narcissus\n").unwrap();
    let o = rdaa(&["check", study.to_str().unwrap(), "--models", models.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("3 model modules"), "{}", text(&o));
}

#[test]
fn a_device_or_a_pipe_is_refused_not_read_forever() {
    if !Path::new("/dev/zero").exists() {
        return;
    }
    let o = rdaa(&["check", "/dev/zero"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("not a regular file"), "{}", text(&o));
    // A named pipe with no writer would block the open itself: refused before opening.
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("study.rdaa");
    if Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()) {
        let o = rdaa(&["check", fifo.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains("not a regular file"), "{}", text(&o));
    }
}

#[test]
fn departures_outside_models_are_listed_too() {
    // A departure in a mission, in a geometry, in a pipeline `let` and in a sweep record: all
    // four are the file's deliberate departures, so `check --departures` lists each.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.rdaa");
    std::fs::write(
        &f,
        r#"mission m { start (0 m, 0 m) hover "h" for ((10 m) as s because "ten metres of hover, as printed") }
geometry g { mass = 1 kg, area = (2 m) as m^2 because "a printed length used as an area" }
pipeline p {
  state e: J = 0 J
  let burn = (geometry.mass) as W because "mass read as power"
  rate e = burn
  output E = end(e) [J]
}
sweep sw {
  integrator euler step 1 s
  run p on g over m
  vary mass = [1 kg, 2 kg]
  record E_kg = (m.E) as kg because "energy recorded as mass" in kg
  cost m.E in J
}
"#,
    )
    .unwrap();
    let o = rdaa(&["check", f.to_str().unwrap(), "--departures"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    for reason in ["ten metres of hover", "a printed length used as an area", "mass read as power", "energy recorded as mass"] {
        assert!(text(&o).contains(reason), "`{reason}` listed:\n{}", text(&o));
    }
    assert!(text(&o).contains("4 dimension departures"), "{}", text(&o));
}

#[test]
fn odd_result_files_give_errors_not_crashes_or_hangs() {
    let d = tempfile::tempdir().unwrap();
    let p = tempfile::tempdir().unwrap();
    let dir = d.path().to_str().unwrap();
    // Costs near the f64 limits (their span overflows) and a huge search number.
    std::fs::write(
        d.path().join("trace.csv"),
        "evaluation,search,cost,feasible,violated\n0,0,-8.5e307,1,\n1,0,8.5e307,1,\n2,18446744073709551615,1,1,\n",
    )
    .unwrap();
    let o = rdaa(&["plot", "optimize", dir, "--out", p.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    // A legs.csv saved with `;` as the separator.
    std::fs::write(d.path().join("legs.csv"), "case;geometry;mission;leg\n1;2;3;4\n").unwrap();
    std::fs::write(d.path().join("missions.csv"), "case;geometry;mission\n1;2;3\n").unwrap();
    let o = rdaa(&["compare", dir]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("has no `case` column"), "{}", text(&o));
}

#[test]
fn plot_hover_with_a_module_lacking_an_output_is_an_error() {
    let d = tempfile::tempdir().unwrap();
    let models = d.path().join("lib");
    std::fs::create_dir_all(models.join("thesis")).unwrap();
    // The inputs `plot hover` binds, but none of the outputs it draws.
    std::fs::write(
        models.join("thesis/hover_relations.rdaa"),
        "model thesis.hover_relations {\n  in radius: m\n  in v_i: m/s\n  in rho: kg/m^3\n  in omega: 1/s\n  in blades: 1\n  in chord: m\n  out twice: m\n  twice = 2 * radius\n}\n",
    )
    .unwrap();
    let out = d.path().join("plots");
    let o = Command::new(env!("CARGO_BIN_EXE_rdaa"))
        .args(["plot", "hover", "--models", models.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .current_dir(d.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("has no output `disk_loading`"), "{}", text(&o));
}

/// Defect 2: `rdaa run ... --out DIR | true` wrote nothing. The files come first; a closed
/// standard output then stops the printing quietly.
#[test]
fn a_closed_stdout_does_not_stop_the_files() {
    let (d, reference) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    assert!(rdaa(&["run", "studies/thesis.rdaa", "-q", "--out", reference.path().to_str().unwrap()]).status.success());
    let mut child = Command::new(env!("CARGO_BIN_EXE_rdaa"))
        .args(["run", "studies/thesis.rdaa", "--out", d.path().to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // closed before rdaa prints anything
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "stopped quietly: {err}");
    for f in ["legs.csv", "missions.csv"] {
        assert_eq!(std::fs::read(d.path().join(f)).unwrap(), std::fs::read(reference.path().join(f)).unwrap(), "{f}");
    }
}

/// Every positional argument of every subcommand says what it is in `--help`.
#[test]
fn positional_arguments_are_described() {
    for sub in ["check", "run", "graph", "models", "sweep", "merge", "optimize", "compare", "disasm"] {
        let help = String::from_utf8(rdaa(&[sub, "--help"]).stdout).unwrap();
        let args: Vec<&str> = help.lines().skip_while(|l| *l != "Arguments:").skip(1).take_while(|l| !l.is_empty()).collect();
        assert!(!args.is_empty(), "`rdaa {sub} --help` lists its arguments:\n{help}");
        for a in args {
            let (name, what) = a.trim().split_once("  ").unwrap_or((a.trim(), ""));
            assert!(!what.trim().is_empty(), "`rdaa {sub} --help`: {name} has no description");
        }
    }
}

#[test]
fn units_shows_each_symbols_quantity_and_size() {
    let o = rdaa(&["units"]);
    assert!(o.status.success());
    let t = String::from_utf8(o.stdout).unwrap();
    let line = |start: &str| {
        t.lines()
            .find(|l| l.trim_start().starts_with(start))
            .unwrap_or_else(|| panic!("{start}:\n{t}"))
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
    };
    assert_eq!(line("ft,"), "ft, foot, feet length 0.3048 m");
    assert_eq!(line("W *"), "W * power 1 W");
    assert_eq!(line("min "), "min time 60 s");
    assert!(t.contains("functions: "), "{t}");
}

/// "1 missions" and friends: counts agree with their nouns.
#[test]
fn counts_agree_with_their_nouns() {
    let o = rdaa(&["check", "studies/hover_energy.rdaa"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("1 case (1 program), 1 mission, 1 model module, 0 dimension departures"), "{}", text(&o));
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("one.rdaa");
    std::fs::write(&f, "mission m { start (0 m, 0 m) hover \"h\" for 10 s }\ngeometry g { mass = 1 kg }\n").unwrap();
    let o = rdaa(&["check", f.to_str().unwrap()]);
    assert!(text(&o).contains("1 geometry, 1 mission"), "{}", text(&o));
}

/// A label with a comma (strings cannot hold a quote) is quoted in legs.csv and read back whole.
#[test]
fn a_label_with_a_comma_is_quoted() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("s.rdaa");
    std::fs::write(
        &f,
        r#"mission m { start (0 m, 0 m) hover "wait, then go" for 10 s }
geometry g { mass = 1 kg }
pipeline p {
  state e: J = 0 J
  rate e = geometry.mass * 1 W/kg
  output E = end(e) [J]
}
study s {
  integrator euler step 1 s
  run p on g over m
}
"#,
    )
    .unwrap();
    let out = d.path().join("out");
    let o = rdaa(&["run", f.to_str().unwrap(), "-q", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let legs = csv_rows(&out.join("legs.csv"));
    let li = legs[0].iter().position(|c| c == "label").unwrap();
    assert_eq!(legs[1][li], "wait, then go");
    assert!(std::fs::read_to_string(out.join("legs.csv")).unwrap().contains(",\"wait, then go\","));
}

/// The folders the README's examples write are ignored by git, and the library embeds no
/// file from tests/ (the data the binary needs lives under data/).
#[test]
fn readme_outputs_are_ignored_and_the_library_embeds_no_test_data() {
    let readme = std::fs::read_to_string(repo("README.md")).unwrap();
    let ignore = std::fs::read_to_string(repo(".gitignore")).unwrap();
    let mut folders: Vec<&str> = readme
        .split("--out ")
        .skip(1)
        .filter_map(|r| r.split_whitespace().next())
        .filter(|f| f.ends_with('/') && !f.contains('<'))
        .collect();
    folders.sort();
    folders.dedup();
    assert!(folders.len() >= 4, "{folders:?}");
    for f in folders {
        let top = f.split('/').next().unwrap();
        assert!(
            ignore.lines().any(|l| l.trim_end_matches('/') == format!("/{top}")),
            "README writes {f}; .gitignore does not list /{top}/"
        );
    }
    assert!(readme.contains("cargo install --path ."), "the README says how to put rdaa on the PATH");
    let mut stack = vec![repo("src")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let t = std::fs::read_to_string(&p).unwrap();
                assert!(
                    !t.contains("include_str!(\"../tests") && !t.contains("include_bytes!(\"../tests"),
                    "{} embeds a file from tests/",
                    p.display()
                );
            }
        }
    }
}

const BATTERY: &str = "tests/fixtures/runs/battery_runs_out.rdaa";

#[test]
fn strict_exits_1_after_writing_the_tables_when_a_case_is_infeasible() {
    let (loose, strict) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let o = rdaa(&["run", BATTERY, "--out", loose.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "infeasible cases alone do not fail a run: {}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("battery / small over m: infeasible: `charge` fails in leg 2 \"b\" at t = 16.0 s"), "{out}");
    assert!(out.contains("battery / huge over m: feasible"), "{out}");
    assert!(out.contains("battery / big over m: infeasible: `reserve` fails\n"), "{out}");

    let o = rdaa(&["run", BATTERY, "-q", "--strict", "--out", strict.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err, "error: 5 of 6 cases are infeasible (--strict); the first fails `charge`\n");
    assert!(o.stdout.is_empty(), "-q prints nothing");
    for f in ["legs.csv", "missions.csv"] {
        assert_eq!(std::fs::read(loose.path().join(f)).unwrap(), std::fs::read(strict.path().join(f)).unwrap(), "{f}");
    }
    let rows = csv_rows(&strict.path().join("missions.csv"));
    let n = rows[0].len();
    assert_eq!(rows[0][n - 4..], ["feasible", "violated", "violated_leg", "violated_time_s"]);
    assert_eq!(rows[1][n - 4..], ["false", "charge", "2", "16.0"]);
    assert_eq!(rows[3][n - 4..], ["false", "reserve", "", ""]);
    assert_eq!(rows[4][n - 4..], ["true", "", "", ""]);
}

#[test]
fn strict_exits_0_when_every_case_is_feasible() {
    // A study without requirements: --strict changes nothing, and its tables keep the
    // columns they always had.
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["run", "studies/hover_energy.rdaa", "-q", "--strict", "--out", d.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let rows = csv_rows(&d.path().join("missions.csv"));
    assert!(!rows[0].iter().any(|c| c == "feasible" || c == "violated"), "{:?}", rows[0]);
    // A study with requirements that every case meets.
    let d = tempfile::tempdir().unwrap();
    let study = d.path().join("ok.rdaa");
    std::fs::write(
        &study,
        "mission m { start (0 m, 0 m) hover \"a\" for 5 s }\ngeometry g { capacity = 10 J }\n\
         pipeline p { state e: J = geometry.capacity  rate e = -1 W  require charge: e >= 0 J  output E = end(e) [J] }\n\
         study s { integrator euler step 1 s  run p on g over m  require left: E >= 5 J }\n",
    )
    .unwrap();
    let out = d.path().join("out");
    let o = rdaa(&["run", study.to_str().unwrap(), "--strict", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("p / g over m: feasible"), "{}", text(&o));
    let rows = csv_rows(&out.join("missions.csv"));
    assert_eq!(rows[1][rows[0].len() - 4..], ["true", "", "", ""]);
}

#[test]
fn json_feasible_is_a_boolean() {
    let d = tempfile::tempdir().unwrap();
    let o = rdaa(&["run", BATTERY, "-q", "--format", "json", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(d.path().join("missions.json")).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows[0]["feasible"], serde_json::Value::Bool(false));
    assert_eq!(rows[0]["violated"], "charge");
    assert_eq!(rows[0]["violated_leg"], 2);
    assert_eq!(rows[0]["violated_time_s"], 16.0);
    assert_eq!(rows[3]["feasible"], serde_json::Value::Bool(true));
}

#[test]
fn violations_do_not_depend_on_the_thread_count() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (d, n) in [(&a, "1"), (&b, "3")] {
        let o = rdaa(&["run", BATTERY, "-q", "--threads", n, "--out", d.path().to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let (x, y) = (std::fs::read(a.path().join("missions.csv")).unwrap(), std::fs::read(b.path().join("missions.csv")).unwrap());
    assert!(String::from_utf8_lossy(&x).contains("violated_time_s"));
    assert_eq!(x, y, "missions.csv differs between --threads 1 and 3");
}
