//! Bad-input fixtures and snapshots of their diagnostics.
//!
//! Every `tests/fixtures/errors/*.rdaa` starts with its expectation:
//!
//! ```text
//! // expect: E0315 at 7:12      code and line:col of the first diagnostic's primary span
//! // expect: E0312 at 9:3       further diagnostics, in the order they are reported
//! // expect: E0470              a diagnostic without a span
//! // why: what the fixture tests
//! ```
//!
//! The test checks the codes and positions, then snapshots the rendered text in
//! `snapshots/diagnostics/<fixture stem>.snap`. Update the snapshots with
//! `INSTA_UPDATE=always cargo test --test diagnostics`, then read every changed one.
//! Files imported by fixtures live in `tests/fixtures/errors/support/` (not fixtures).
//! Run with `RDAA_MODELS` unset: 033 snapshots the model search path.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use rdaa::diag::{Diagnostic, Severity};
use rdaa::loader::{self, SearchPath, World};

const FIXTURES: &str = "tests/fixtures/errors";

/// One `// expect:` line.
#[derive(Debug, PartialEq)]
struct Expect {
    code: String,
    at: Option<(usize, usize)>,
}

impl std::fmt::Display for Expect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.at {
            Some((l, c)) => write!(f, "{} at {l}:{c}", self.code),
            None => write!(f, "{}", self.code),
        }
    }
}

/// Reads the header: `// expect:` lines from the first line on, then a `// why:` line.
fn parse_header(text: &str) -> Result<Vec<Expect>, String> {
    let mut expects = Vec::new();
    let mut lines = text.lines().map(|l| l.trim_end_matches('\r'));
    let mut why = false;
    for line in lines.by_ref() {
        if let Some(rest) = line.strip_prefix("// expect:") {
            let rest = rest.trim();
            let (code, at) = match rest.split_once(" at ") {
                Some((code, pos)) => {
                    let (l, c) = pos.trim().split_once(':').ok_or_else(|| format!("bad position in `{line}`"))?;
                    let l = l.parse().map_err(|_| format!("bad line in `{line}`"))?;
                    let c = c.parse().map_err(|_| format!("bad column in `{line}`"))?;
                    (code.trim(), Some((l, c)))
                }
                None => (rest, None),
            };
            if !(code.len() == 5 && code.starts_with('E') && code[1..].chars().all(|c| c.is_ascii_digit())) {
                return Err(format!("bad code in `{line}`"));
            }
            expects.push(Expect { code: code.to_string(), at });
        } else {
            why = line.starts_with("// why:");
            break;
        }
    }
    if expects.is_empty() {
        return Err("the first line must be `// expect: EXXXX at LINE:COL`".into());
    }
    if !why {
        return Err("the `// expect:` lines must be followed by a `// why:` line".into());
    }
    Ok(expects)
}

/// Loads and checks a file the way `rdaa check` does.
fn check(path: &Path) -> (World, Vec<Diagnostic>) {
    let search = SearchPath::new(&[], Some(path));
    let (world, mut diags) = loader::load(path, &search);
    if world.root_file.is_some() {
        let (_study, more) = rdaa::check::study(&world, None);
        let study_errors = more.iter().any(|d| d.severity == rdaa::diag::Severity::Error);
        diags.extend(more);
        // As `rdaa check`: sweeps are checked once the rest is clean.
        if !study_errors && diags.is_empty() {
            for sw in &world.sweeps {
                let (_plan, ds) = rdaa::check::sweep(&world, Some(&sw.item.name.name));
                diags.extend(ds);
            }
        }
    }
    (world, diags)
}

/// What the diagnostics say, in the form of `// expect:` lines.
fn actual(world: &World, diags: &[Diagnostic]) -> Vec<Expect> {
    diags.iter().map(|d| Expect { code: d.code.to_string(), at: d.span.map(|s| world.sources.line_col(s.file, s.start)) }).collect()
}

/// The rendered text with machine-specific paths replaced by `[REPO]`.
fn normalise(text: &str) -> String {
    let repo = env!("CARGO_MANIFEST_DIR");
    let mut out = text.to_string();
    if let Ok(canon) = std::fs::canonicalize(repo) {
        out = out.replace(&canon.display().to_string(), "[REPO]");
    }
    out.replace(repo, "[REPO]")
}

fn fixtures() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(FIXTURES)
        .expect("tests/fixtures/errors exists")
        .map(|e| e.expect("readable directory entry").path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "rdaa"))
        .collect();
    files.sort();
    files
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_else(|| "(no message)".into())
}

#[test]
fn error_fixtures() {
    let files = fixtures();
    assert!(files.len() >= 40, "expected at least 40 fixtures in {FIXTURES}, found {}", files.len());
    let mut failures: Vec<String> = Vec::new();
    for path in &files {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let bytes = std::fs::read(path).unwrap();
        let expects = match parse_header(&String::from_utf8_lossy(&bytes)) {
            Ok(e) => e,
            Err(msg) => {
                failures.push(format!("{name}: {msg}"));
                continue;
            }
        };
        let (world, diags) = match catch_unwind(AssertUnwindSafe(|| check(path))) {
            Ok(x) => x,
            Err(p) => {
                failures.push(format!("{name}: PANIC while checking: {}", panic_text(&*p)));
                continue;
            }
        };
        let got = actual(&world, &diags);
        if got != expects {
            let show = |v: &[Expect]| v.iter().map(|e| e.to_string()).collect::<Vec<_>>().join(", ");
            failures.push(format!("{name}: expected [{}], got [{}]", show(&expects), show(&got)));
        }
        if !diags.iter().any(|d| d.severity == Severity::Error) {
            failures.push(format!("{name}: a bad-input fixture must produce at least one error"));
        }
        let text = normalise(&rdaa::diag::render(&world.sources, &diags));
        let snap = catch_unwind(AssertUnwindSafe(|| {
            insta::with_settings!({
                snapshot_path => "../snapshots/diagnostics",
                prepend_module_to_snapshot => false,
                omit_expression => true,
                input_file => path,
            }, {
                insta::assert_snapshot!(name.as_str(), text);
            });
        }));
        if snap.is_err() {
            failures.push(format!("{name}: the rendered diagnostics differ from snapshots/diagnostics/{name}.snap"));
        }
    }
    assert!(failures.is_empty(), "{} of {} fixtures failed:\n  {}", failures.len(), files.len(), failures.join("\n  "));
}

#[test]
fn empty_file_checks_clean() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.rdaa");
    std::fs::write(&path, "").unwrap();
    let (world, diags) = check(&path);
    assert!(world.root_file.is_some());
    assert!(diags.is_empty(), "an empty file has no errors, got: {}", rdaa::diag::render(&world.sources, &diags));

    // The command line agrees: `rdaa check empty.rdaa` says ok and exits 0.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rdaa")).arg("check").arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("ok:"));
}

#[test]
fn directory_as_study_file() {
    let dir = tempfile::tempdir().unwrap();
    let (world, diags) = check(dir.path());
    assert!(world.root_file.is_none());
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert_eq!(diags[0].code, "E0201");
    assert!(diags[0].message.contains("directory"), "message: {}", diags[0].message);
}

#[test]
fn missing_study_file() {
    let dir = tempfile::tempdir().unwrap();
    let (world, diags) = check(&dir.path().join("no_such_study.rdaa"));
    assert!(world.root_file.is_none());
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert_eq!(diags[0].code, "E0201");
    assert!(diags[0].message.contains("no such file"), "message: {}", diags[0].message);
}

#[test]
fn exit_codes() {
    let run = |p: &str| std::process::Command::new(env!("CARGO_BIN_EXE_rdaa")).arg("check").arg(p).output().unwrap().status.code();
    assert_eq!(run("tests/fixtures/errors/009_mismatch_add.rdaa"), Some(1), "a study with errors exits 1");
    assert_eq!(run("tests/fixtures/errors/no_such_fixture.rdaa"), Some(2), "an unreadable file exits 2");
    assert_eq!(run("tests/fixtures/errors"), Some(2), "a directory exits 2");
}

#[test]
fn header_parser() {
    let e = parse_header("// expect: E0315 at 7:12\r\n// expect: E0470\n// why: x\nmodel").unwrap();
    assert_eq!(e, vec![Expect { code: "E0315".into(), at: Some((7, 12)) }, Expect { code: "E0470".into(), at: None }]);
    assert!(parse_header("// why: x\n").is_err());
    assert!(parse_header("// expect: E0315 at 7:12\nmodel").is_err());
    assert!(parse_header("// expect: X1 at 7:12\n// why: x").is_err());
}
