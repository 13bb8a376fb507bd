//! Sweeps over variants (table inputs and stage counts) at their boundary: every point
//! equals the single-program sweep of its design, bit for bit; the bytes do not depend on
//! the thread count or on sharding; the lanes compute the scalar bits across variants; the
//! fingerprint covers the tables; the optimizer searches variants as listed choices.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const FIXTURE_DIR: &str = "tests/fixtures/sweeps/variants";
const FIXTURE: &str = "tests/fixtures/sweeps/variants/variants.rdaa";

fn rdaa(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rdaa")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("rdaa runs")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn read(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn sweep(file: &str, name: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sweep", file, "--sweep", name, "-q", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = rdaa(&args);
    assert!(o.status.success(), "{}", text(&o));
    o
}

fn rows(points: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(points).expect("points.csv");
    r.records().map(|x| x.expect("a row").iter().map(String::from).collect()).collect()
}

/// A copy of the fixture folder (the sweep file and its tables) in a new temporary
/// folder, with the sweep file's text changed by `edit`.
fn copy_fixture(edit: impl Fn(&str) -> String) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE_DIR);
    copy_tables(&src, dir.path());
    let text = std::fs::read_to_string(src.join("variants.rdaa")).unwrap();
    std::fs::write(dir.path().join("variants.rdaa"), edit(&text)).unwrap();
    dir
}

/// The CSV files of folder `from` and its subfolders, into `to`.
fn copy_tables(from: &Path, to: &Path) {
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            std::fs::create_dir(&dest).unwrap();
            copy_tables(&p, &dest);
        } else if p.extension().is_some_and(|x| x == "csv") {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

/// The fixture with its pipeline fixed to one blade table and rotor count, and one sweep
/// over the masses only: the design of a variant as a sweep without variants.
fn single_design(blade: &str, count: u32) -> tempfile::TempDir {
    copy_fixture(|t| {
        let head = &t[..t.find("sweep grid").expect("the grid sweep")];
        let head = head
            .replace("4 x test.blade_hover", &format!("{count} x test.blade_hover"))
            .replace("each blade = \"blades/short.csv\"", &format!("each blade = \"{blade}\""));
        assert!(head.contains(&format!("{count} x test.blade_hover")) && head.contains(blade));
        format!(
            "{head}sweep single {{\n  integrator euler step 1 s\n  run hover_energy on quad over short, hop\n  vary mass = [1.5, 2.5] in kg\n  \
             record E_short = short.E_Wh in Wh\n  record P_hop = hop.P_W in W\n  cost short.E_Wh + hop.E_Wh in Wh\n  \
             constraint light = short.P_W <= 600 W\n}}\n"
        )
    })
}

#[test]
fn every_variant_point_is_its_single_design_bit_for_bit() {
    let out = tempfile::tempdir().unwrap();
    sweep(FIXTURE, "grid", out.path(), &[]);
    let points = rows(&out.path().join("points.csv"));
    assert_eq!(points.len(), 12);
    let (blades, counts) = (["blades/short.csv", "blades/long.csv"], [4u32, 6, 8]);
    let mut distinct = std::collections::HashSet::new();
    for (b, blade) in blades.iter().enumerate() {
        for (c, count) in counts.iter().enumerate() {
            let single = single_design(blade, *count);
            let file = single.path().join("variants.rdaa");
            let res = single.path().join("out");
            sweep(file.to_str().unwrap(), "single", &res, &[]);
            let expected = rows(&res.join("points.csv"));
            for (m, want) in expected.iter().enumerate() {
                let got = &points[b * 6 + m * 3 + c];
                // point, blade, mass, count, then what the single design computes
                assert_eq!(got[0], (b * 6 + m * 3 + c).to_string());
                assert_eq!((got[1].as_str(), got[3].as_str()), (*blade, count.to_string().as_str()));
                assert_eq!(got[2], want[1], "the mass");
                assert_eq!(got[4..], want[2..], "point {} against {blade} x {count}", got[0]);
                distinct.insert(got[4].clone());
            }
        }
    }
    // Each variant computes its own numbers: a sweep that ignored them would repeat two.
    assert_eq!(distinct.len(), 12);
}

#[test]
fn threads_and_shards_do_not_change_the_bytes() {
    for name in ["grid", "latin"] {
        let (one, two) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        sweep(FIXTURE, name, one.path(), &["--threads", "1"]);
        sweep(FIXTURE, name, two.path(), &["--threads", "2"]);
        for f in ["points.csv", "ranking.csv", "sweep.json"] {
            assert_eq!(read(one.path().join(f)), read(two.path().join(f)), "{name}: {f}");
        }
        let parts: Vec<tempfile::TempDir> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
        for (k, d) in parts.iter().enumerate() {
            sweep(FIXTURE, name, d.path(), &["--shard", &format!("{}/3", k + 1), "--threads", "2"]);
        }
        let merged = tempfile::tempdir().unwrap();
        let mut args = vec!["merge", "--out", merged.path().to_str().unwrap()];
        args.extend(parts.iter().map(|d| d.path().to_str().unwrap()));
        let o = rdaa(&args);
        assert!(o.status.success(), "{}", text(&o));
        for f in ["points.csv", "ranking.csv", "sweep.json"] {
            assert_eq!(read(merged.path().join(f)), read(one.path().join(f)), "{name}: merged {f}");
        }
    }
}

#[test]
fn a_latin_sample_picks_listed_counts_and_tables() {
    let out = tempfile::tempdir().unwrap();
    sweep(FIXTURE, "latin", out.path(), &[]);
    let points = rows(&out.path().join("points.csv"));
    assert_eq!(points.len(), 40);
    let counts: std::collections::BTreeSet<&str> = points.iter().map(|r| r[2].as_str()).collect();
    let blades: std::collections::BTreeSet<&str> = points.iter().map(|r| r[3].as_str()).collect();
    // range(4, 8, 2) is three whole counts, never a value between them.
    assert_eq!(counts.into_iter().collect::<Vec<_>>(), ["4", "6", "8"]);
    assert_eq!(blades.into_iter().collect::<Vec<_>>(), ["blades/long.csv", "blades/short.csv"]);
}

fn plan(which: &str) -> rdaa::check::SweepPlan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    let (world, diags) = rdaa::loader::load(&path, &rdaa::loader::SearchPath::new(&[], Some(&path)));
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let (p, diags) = rdaa::check::sweep(&world, Some(which));
    p.unwrap_or_else(|| panic!("{}", rdaa::diag::render(&world.sources, &diags)))
}

#[test]
fn lanes_of_mixed_variants_compute_the_scalar_bits() {
    for which in ["grid", "latin"] {
        let p = plan(which);
        // two tables x three counts
        assert_eq!(p.variant_programs.len() + 1, 6);
        let mut ev = rdaa::sweep::Evaluator::new(&p);
        let mut first = 0;
        while first < p.points {
            let n = (p.points - first).min(8) as usize;
            let batch = ev.eval_batch(first, n);
            for (k, row) in batch.iter().enumerate() {
                assert_eq!(*row, ev.eval(first + k as u64), "{which}: point {}", first + k as u64);
            }
            first += n as u64;
        }
    }
}

#[test]
fn the_fingerprint_covers_the_variant_tables() {
    let dir = copy_fixture(str::to_string);
    let file = dir.path().join("variants.rdaa");
    let out = dir.path().join("out");
    let file = file.to_str().unwrap();
    sweep(file, "grid", &out, &["--limit", "5"]);
    // Unchanged, the folder resumes (the limit is the manifest's).
    sweep(file, "grid", &out, &["--limit", "5", "--resume"]);
    let long = dir.path().join("blades/long.csv");
    let t = std::fs::read_to_string(&long).unwrap().replace("0.020", "0.021");
    std::fs::write(&long, t).unwrap();
    let o = rdaa(&["sweep", file, "--sweep", "grid", "-q", "--limit", "5", "--resume", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("different sweep"), "{}", text(&o));
}

#[test]
fn the_optimizer_chooses_among_the_variants() {
    let (one, two) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (d, n) in [(&one, "1"), (&two, "2")] {
        let args = ["optimize", FIXTURE, "--sweep", "latin", "--starts", "16", "--max-evals", "120", "--threads", n];
        let o = rdaa(&[&args[..], &["--out", d.path().to_str().unwrap()]].concat());
        assert!(o.status.success(), "{}", text(&o));
    }
    for f in ["optimum.csv", "trace.csv", "optimize.json"] {
        assert_eq!(read(one.path().join(f)), read(two.path().join(f)), "{f}");
    }
    let trace = rows(&one.path().join("trace.csv"));
    let blades: std::collections::BTreeSet<&str> = trace.iter().map(|r| r[4].as_str()).collect();
    let counts: std::collections::BTreeSet<&str> = trace.iter().map(|r| r[3].as_str()).collect();
    assert_eq!(blades.into_iter().collect::<Vec<_>>(), ["blades/long.csv", "blades/short.csv"]);
    assert_eq!(counts.into_iter().collect::<Vec<_>>(), ["4", "6", "8"]);
    // Hover energy falls with the mass and with kappa, so the best design sits at the lower
    // bounds of both; of the variants, four rotors of the long blades need the least power
    // (as the grid sweep's points show at 1.5 kg).
    let best = rows(&one.path().join("optimum.csv"));
    assert_eq!(best.len(), 1);
    let got: Vec<&str> = best[0][1..5].iter().map(String::as_str).collect();
    assert_eq!(got, ["1.0", "4", "blades/long.csv", "1.1"]);
}

/// A family of tables varied by its pattern: each point reads the polars of its folder
/// (the mean of the stations' interpolated drag, computed here from the fixture's files).
#[test]
fn a_family_of_tables_is_varied_by_its_pattern() {
    let out = tempfile::tempdir().unwrap();
    sweep(FIXTURE, "polars", out.path(), &[]);
    let points = rows(&out.path().join("points.csv"));
    // (cd at alpha 0, cd at alpha 0.2) of the thin and thick sections, per folder
    let folders = [("polars_a/{}.csv", (0.01, 0.03), (0.02, 0.06)), ("polars_b/{}.csv", (0.008, 0.016), (0.012, 0.052))];
    let mut k = 0;
    for (pattern, thin, thick) in folders {
        for alpha in [0.05, 0.15] {
            let at = |(a, b): (f64, f64)| a + (b - a) * alpha / 0.2;
            let want = (at(thick) + 2.0 * at(thin)) / 3.0; // stations: thick, thin, thin
            let got: f64 = points[k][3].parse().unwrap();
            assert_eq!((points[k][1].as_str(), points[k][2].parse::<f64>().unwrap()), (pattern, alpha));
            assert!((got - want).abs() <= 1e-12 * want, "point {k}: {got} against {want}");
            k += 1;
        }
    }
    assert_eq!(k, points.len());
}

/// `rdaa check` counts the programs a sweep with variants compiles.
#[test]
fn check_counts_the_programs_of_each_variant_sweep() {
    let o = rdaa(&["check", FIXTURE]);
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for line in [
        "ok: sweep `grid`: 12 points (6 programs)",
        "ok: sweep `latin`: 40 points (6 programs)",
        "ok: sweep `polars`: 4 points (2 programs)",
    ] {
        assert!(out.contains(line), "{out}");
    }
}

/// Each variant's program gives the same bytes on the interpreter and the native engine.
#[test]
fn both_engines_write_the_same_variant_points() {
    let (interp, native) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for name in ["grid", "latin", "polars"] {
        sweep(FIXTURE, name, interp.path(), &["--engine", "interp", "--force"]);
        sweep(FIXTURE, name, native.path(), &["--engine", "native", "--force"]);
        assert_eq!(read(interp.path().join("points.csv")), read(native.path().join("points.csv")), "{name}");
    }
}
