//! Study fixtures that carry their expected results: every `tests/fixtures/runs/*.rdaa`
//! has lines `// expect: PIPELINE/GEOMETRY/MISSION COLUMN = VALUE [± TOL]`, checked against
//! the `missions` table of a run (outputs in their display unit). A VALUE that is not a
//! number (`false`, `charge`, or nothing) is compared with the cell as CSV writes it.

use std::path::Path;

struct Expect {
    case: String,
    geometry: String,
    mission: String,
    output: String,
    value: Value,
    tol: f64,
}

#[derive(Debug)]
enum Value {
    Num(f64),
    Text(String),
}

fn expectations(text: &str) -> Vec<Expect> {
    text.lines()
        .filter_map(|l| l.strip_prefix("// expect: "))
        .map(|e| {
            let (lhs, rhs) = e.split_once('=').expect("expect: KEY OUTPUT = VALUE");
            let mut lw = lhs.split_whitespace();
            let key = lw.next().unwrap();
            let output = lw.next().unwrap().to_string();
            let parts: Vec<&str> = key.split('/').collect();
            let (v, tol) = match rhs.split_once('±') {
                Some((v, t)) => (Value::Num(v.trim().parse().unwrap()), t.trim().parse().unwrap()),
                None => match rhs.trim().parse() {
                    Ok(x) => (Value::Num(x), 0.0),
                    Err(_) => (Value::Text(rhs.trim().to_string()), 0.0),
                },
            };
            Expect { case: parts[0].into(), geometry: parts[1].into(), mission: parts[2].into(), output, value: v, tol }
        })
        .collect()
}

#[test]
fn run_fixtures_meet_their_expectations() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/runs");
    let mut files: Vec<_> =
        std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|e| e == "rdaa")).collect();
    files.sort();
    assert!(files.len() >= 4);
    let mut failures = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let exp = expectations(&text);
        assert!(!exp.is_empty(), "{} has no expectations", f.display());
        let search = rdaa::loader::SearchPath::new(&[], Some(f));
        let (world, mut diags) = rdaa::loader::load(f, &search);
        let (study, more) = rdaa::check::study(&world, None);
        diags.extend(more);
        let Some(study) = study else {
            failures.push(format!("{}: {}", f.display(), rdaa::diag::render(&world.sources, &diags)));
            continue;
        };
        let results = rdaa::exec::run_study(&study);
        let table = rdaa::output::missions_table(&study, &results);
        let col = |n: &str| table.columns.iter().position(|c| c.0 == n);
        for e in &exp {
            let row = table.rows.iter().find(|r| {
                let t = |i: usize| match &r[i] {
                    rdaa::output::Cell::Text(s) => s.clone(),
                    _ => String::new(),
                };
                t(0) == e.case && t(1) == e.geometry && t(2) == e.mission
            });
            let cell = row.zip(col(&e.output)).map(|(r, i)| &r[i]);
            let met = match (&e.value, cell) {
                (Value::Num(v), Some(rdaa::output::Cell::Num(x))) => (x - v).abs() <= e.tol,
                (Value::Num(v), Some(rdaa::output::Cell::Int(i))) => (*i as f64 - v).abs() <= e.tol,
                (Value::Text(t), Some(c)) => &c.csv() == t,
                _ => false,
            };
            match cell.map(|c| c.csv()) {
                _ if met => {}
                other => failures.push(format!(
                    "{}: {}/{}/{} {} = {:?}, expected {:?} ± {}",
                    f.file_name().unwrap().to_string_lossy(),
                    e.case,
                    e.geometry,
                    e.mission,
                    e.output,
                    other,
                    e.value,
                    e.tol
                )),
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
