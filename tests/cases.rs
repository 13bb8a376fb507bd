//! Cases at the output boundary: variants of one geometry (`g, g with { ... }`) are told
//! apart in the CSV and JSON tables and in the printed tables.

use std::process::Command;

const STUDY: &str = "tests/fixtures/cases/variants.rdaa";

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rdaa")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap()
}

#[test]
fn with_variants_get_distinct_stable_names() {
    let d = tempfile::tempdir().unwrap();
    let out = run(&["run", STUDY, "--out", d.path().to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut r = csv::Reader::from_path(d.path().join("missions.csv")).unwrap();
    let rows: Vec<(String, String, f64)> = r
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            (rec[0].to_string(), rec[1].to_string(), rec[6].parse().unwrap())
        })
        .collect();
    let names: Vec<&str> = rows.iter().map(|r| r.1.as_str()).collect();
    assert_eq!(names, ["g", "g{mass=3 kg}", "g{mass=3 kg, radius=1 m}"]);
    // The overrides took effect: E = m g h.
    assert!((rows[0].2 - 2.0 * 9.81 * 10.0).abs() < 1e-9, "{}", rows[0].2);
    assert_eq!(rows[1].2, rows[2].2);
    assert!(rows[1].2 > rows[0].2);
    // The printed tables head each variant by its name.
    let text = String::from_utf8_lossy(&out.stdout);
    for n in &names {
        assert!(text.contains(&format!("p / {n}: E [J]")), "{text}");
    }
    // JSON carries the same names.
    let j = run(&["run", STUDY, "-q", "--format", "json", "--out", d.path().to_str().unwrap()]);
    assert!(j.status.success());
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(d.path().join("missions.json")).unwrap()).unwrap();
    let json_names: Vec<&str> = v["rows"].as_array().unwrap().iter().map(|r| r["geometry"].as_str().unwrap()).collect();
    assert_eq!(json_names, names);
}

/// The same variant written with other spacing is the same case: E0478.
#[test]
fn a_case_listed_twice_is_an_error() {
    let out = run(&["check", "tests/fixtures/errors/141_case_listed_twice.rdaa"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("E0478"));
}
