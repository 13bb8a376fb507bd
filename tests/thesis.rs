//! The thesis reproduction: `studies/thesis.rdaa` against every published cell of
//! Tables 8.3-8.6, 8.8-8.13, 8.15 and 8.16, and snapshots of the tables and of the
//! per-leg outputs of the whole study.

use std::path::Path;

use rdaa::thesis::{self, Verdict};

/// Loads, checks and runs a study, writing legs.csv and missions.csv into `dir`.
fn run_study(file: &str, dir: &Path) -> rdaa::check::Study {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let search = rdaa::loader::SearchPath::new(&[], Some(&path));
    let (world, mut diags) = rdaa::loader::load(&path, &search);
    let (study, more) = rdaa::check::study(&world, None);
    diags.extend(more);
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let study = study.expect("the thesis study checks");
    let results = rdaa::exec::run_study(&study);
    let legs = rdaa::output::legs_table(&study, &results);
    let missions = rdaa::output::missions_table(&study, &results);
    rdaa::output::write_atomically(dir, &[("legs.csv", rdaa::output::to_csv(&legs)), ("missions.csv", rdaa::output::to_csv(&missions))])
        .unwrap();
    study
}

#[test]
fn published_cells_match_except_the_errata() {
    let dir = tempfile::tempdir().unwrap();
    run_study("studies/thesis.rdaa", dir.path());
    let report = thesis::compare(dir.path()).unwrap();
    assert_eq!(report.cells.len(), 348, "every published cell of the twelve tables is compared");
    let surprises = report.surprises();
    assert!(surprises.is_empty(), "unexpected cells:\n{}", thesis::render(&report));
    assert_eq!(report.count(Verdict::Match), 342);
    let errata: Vec<&str> = report.cells.iter().filter_map(|c| c.erratum.as_deref()).collect();
    assert_eq!(errata.len(), 6, "the six misprinted cells of errata.json are all compared");
    for c in report.cells.iter().filter(|c| c.erratum.is_some()) {
        assert_eq!(c.verdict, Verdict::Mismatch, "{} {} {} is a misprint", c.table, c.column, c.row);
        assert_eq!(c.as_erratum_says, Some(true), "{} {} {}: ours {} is not the erratum's value", c.table, c.column, c.row, c.ours);
    }
}

#[test]
fn tables_in_thesis_layout() {
    let dir = tempfile::tempdir().unwrap();
    run_study("studies/thesis.rdaa", dir.path());
    let report = thesis::compare(dir.path()).unwrap();
    for id in thesis::table_ids(&report) {
        insta::with_settings!({snapshot_path => "../snapshots/thesis", prepend_module_to_snapshot => false, omit_expression => true}, {
            insta::assert_snapshot!(format!("table_{}", id.replace('.', "_")), thesis::layout(&report, &id));
        });
    }
}

/// Per-leg outputs of the whole study at 10 significant figures (libm may differ in the last
/// bits across platforms; the cell comparison above is the exact check).
#[test]
fn per_leg_outputs_of_the_whole_study() {
    let dir = tempfile::tempdir().unwrap();
    run_study("studies/thesis.rdaa", dir.path());
    let mut rdr = csv::ReaderBuilder::new().has_headers(false).from_path(dir.path().join("legs.csv")).unwrap();
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.unwrap();
        let cells: Vec<String> = rec
            .iter()
            .map(|c| match c.parse::<f64>() {
                Ok(x) if i > 0 && (c.contains('.') || c.contains('e') || c == "NaN") => format!("{x:.9e}"),
                _ => c.to_string(),
            })
            .collect();
        w.write_record(&cells).unwrap();
    }
    let out = String::from_utf8(w.into_inner().unwrap()).unwrap();
    insta::with_settings!({snapshot_path => "../snapshots/thesis", prepend_module_to_snapshot => false, omit_expression => true}, {
        insta::assert_snapshot!("legs_all_cases", out);
    });
}

/// The atmosphere table interpolated at the flight altitude gives Table 8.1 and the
/// constants the printed model functions hard-code.
#[test]
fn atmosphere_at_flight_altitude_matches_table_8_1() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("data/atmosphere/us_standard_1976.csv")).unwrap();
    let atm = rdaa::atmosphere::Atmosphere::Table(rdaa::atmosphere::load_table("std", &text).unwrap());
    let q = |n: &str| atm.eval(rdaa::atmosphere::quantity_index(n).unwrap(), 76.2);
    assert_eq!(format!("{:.2}", q("temperature") - 273.15), "14.50");
    assert_eq!(format!("{:.2}", q("gravity")), "9.81");
    assert_eq!(format!("{:.2}", q("density")), "1.22");
    assert!((q("density") - 1.2163894).abs() < 1e-12, "rho at 76.2 m is the printed 1.2163894");
    let a = (1.4 * 286.0 * q("temperature")).sqrt();
    assert!((a - 339.377285450868).abs() < 1e-9, "the printed speed of sound uses R = 286: {a}");
}

/// The compiled code of Model Three on the single rotor: compiler changes (folding, hoisting,
/// value numbering) show up here in review.
#[test]
fn compiled_model_three_code() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/thesis.rdaa");
    let search = rdaa::loader::SearchPath::new(&[], Some(&path));
    let (world, _) = rdaa::loader::load(&path, &search);
    let (study, _) = rdaa::check::study(&world, None);
    let study = study.unwrap();
    let p = study.programs.iter().find(|p| p.pipeline == "model_three" && p.geometry == "single_rotor").unwrap();
    // Hover and profile power fold to constants; only mass-dependent work is per step.
    assert_eq!(p.design_code.len(), 0);
    assert!(p.step_code.len() <= 26, "step code grew to {} ops", p.step_code.len());
    insta::with_settings!({snapshot_path => "../snapshots/thesis", prepend_module_to_snapshot => false, omit_expression => true}, {
        insta::assert_snapshot!("disasm_model_three_single_rotor", p.disassemble());
    });
}
