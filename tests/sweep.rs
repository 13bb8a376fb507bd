//! Sweeps at their boundary: determinism across threads, shards and resume; sampling
//! invariants; the lane-batched evaluation against the scalar reference.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rdaa(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rdaa")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("rdaa runs")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

const SMALL: &str = "tests/fixtures/sweeps/small.rdaa";

fn sweep(name: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sweep", SMALL, "--sweep", name, "-q", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    rdaa(&args)
}

fn read(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The records of a CSV text (header first), read with the csv crate as rdaa writes them.
fn csv_rows(text: &str) -> Vec<Vec<String>> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(text.as_bytes())
        .records()
        .map(|r| r.expect("valid CSV").iter().map(String::from).collect())
        .collect()
}

fn plan(file: &str, which: &str) -> rdaa::check::SweepPlan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let search = rdaa::loader::SearchPath::new(&[], Some(&path));
    let (world, diags) = rdaa::loader::load(&path, &search);
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let (p, diags) = rdaa::check::sweep(&world, Some(which));
    assert!(p.is_some(), "{}", rdaa::diag::render(&world.sources, &diags));
    p.unwrap()
}

#[test]
fn threads_do_not_change_the_bytes() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (d, n) in [(&a, "1"), (&b, "2")] {
        let o = sweep("grid", d.path(), &["--threads", n]);
        assert!(o.status.success(), "{}", text(&o));
    }
    assert_eq!(read(a.path().join("points.csv")), read(b.path().join("points.csv")));
    assert_eq!(read(a.path().join("ranking.csv")), read(b.path().join("ranking.csv")));
}

#[test]
fn points_csv_contract() {
    let d = tempfile::tempdir().unwrap();
    let o = sweep("grid", d.path(), &[]);
    assert!(o.status.success(), "{}", text(&o));
    let points = String::from_utf8(read(d.path().join("points.csv"))).unwrap();
    assert_eq!(points.lines().next().unwrap(), "point,mass,radius,kappa,area,E_short,E_hop,cost,feasible,violated");
    let all = csv_rows(&points);
    let rows: Vec<Vec<&str>> = all[1..].iter().map(|r| r.iter().map(String::as_str).collect()).collect();
    assert_eq!(rows.len(), 4 * 4 * 3, "full factorial of 4 x 4 x 3 levels");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i.to_string(), "rows are in point order");
    }
    // The first varied parameter is the outermost loop; the last is the innermost.
    assert_eq!((rows[0][1], rows[0][3]), ("1.0", "1.0"));
    assert_eq!(rows[1][3], "1.1");
    assert_eq!(rows[12][1], "2.0");
    // Radius 0.2 m and 0.3 m violate the disk-area constraint and are kept, flagged.
    assert!(rows.iter().all(|r| r.len() == 10), "every row has the header's fields");
    let infeasible: Vec<&Vec<&str>> = rows.iter().filter(|r| r[8] == "0").collect();
    assert_eq!(infeasible.len(), 24);
    assert!(infeasible.iter().all(|r| r[9] == "small_disk" && (r[2] == "0.2" || r[2] == "0.3")));
    // The cost is the sum of the two mission energies (summed in J, shown in Wh).
    for r in &rows {
        let (a, b, c): (f64, f64, f64) = (r[5].parse().unwrap(), r[6].parse().unwrap(), r[7].parse().unwrap());
        assert!((c - (a + b)).abs() <= 1e-12 * c, "{c} vs {a} + {b}");
    }
    // The ranking holds the 5 cheapest feasible points, cheapest first.
    let ranking = csv_rows(&String::from_utf8(read(d.path().join("ranking.csv"))).unwrap());
    let ranked: Vec<Vec<&str>> = ranking[1..].iter().map(|r| r.iter().map(String::as_str).collect()).collect();
    assert_eq!(ranked.len(), 5);
    let mut feasible: Vec<(f64, usize)> =
        rows.iter().filter(|r| r[8] == "1").map(|r| (r[7].parse().unwrap(), r[0].parse().unwrap())).collect();
    feasible.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (k, r) in ranked.iter().enumerate() {
        assert_eq!(r[0], (k + 1).to_string());
        assert_eq!(r[1], feasible[k].1.to_string());
    }
}

#[test]
fn shards_merge_into_the_single_run_bytes() {
    let whole = tempfile::tempdir().unwrap();
    assert!(sweep("grid", whole.path(), &[]).status.success());
    let parts: Vec<tempfile::TempDir> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
    for (k, d) in parts.iter().enumerate() {
        let o = sweep("grid", d.path(), &["--shard", &format!("{}/3", k + 1)]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let merged = tempfile::tempdir().unwrap();
    // No --rank: the manifests carry the sweep's rank.
    let mut args = vec!["merge", "--out", merged.path().to_str().unwrap()];
    // Any order of the shard folders.
    let order = [2usize, 0, 1];
    let paths: Vec<String> = order.iter().map(|i| parts[*i].path().to_str().unwrap().to_string()).collect();
    args.extend(paths.iter().map(|s| s.as_str()));
    let o = rdaa(&args);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(read(merged.path().join("points.csv")), read(whole.path().join("points.csv")));
    assert_eq!(read(merged.path().join("ranking.csv")), read(whole.path().join("ranking.csv")));
    // A missing shard is refused, and so are shards of different splits.
    let o = rdaa(&["merge", "--out", merged.path().to_str().unwrap(), &paths[0], &paths[1]]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let (h1, q3) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    assert!(sweep("grid", h1.path(), &["--shard", "1/2"]).status.success());
    assert!(sweep("grid", q3.path(), &["--shard", "3/4"]).status.success());
    let o = rdaa(&["merge", "--out", merged.path().to_str().unwrap(), h1.path().to_str().unwrap(), q3.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    // One shard given twice: said in words, not as Rust's Debug output.
    let o = rdaa(&["merge", "--out", merged.path().to_str().unwrap(), h1.path().to_str().unwrap(), h1.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("is not shard 2/2 of this split (it is shard 1/2)"), "{}", text(&o));
    assert!(!text(&o).contains("Some("), "{}", text(&o));
}

#[test]
fn resume_completes_a_killed_run_without_losing_points() {
    let whole = tempfile::tempdir().unwrap();
    assert!(sweep("grid", whole.path(), &[]).status.success());
    let full = read(whole.path().join("points.csv"));
    // A run killed mid-write: a prefix of the rows with a torn last line, not complete.
    let d = tempfile::tempdir().unwrap();
    let o = sweep("grid", d.path(), &[]);
    assert!(o.status.success(), "{}", text(&o));
    let cut = full.len() * 2 / 5;
    std::fs::write(d.path().join("points.csv"), &full[..cut]).unwrap();
    let manifest = std::fs::read_to_string(d.path().join("sweep.json")).unwrap().replace("\"complete\": true", "\"complete\": false");
    std::fs::write(d.path().join("sweep.json"), manifest).unwrap();
    std::fs::remove_file(d.path().join("ranking.csv")).unwrap();
    // Without --resume the partial result is protected.
    let o = sweep("grid", d.path(), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert_eq!(read(d.path().join("points.csv")), full[..cut].to_vec());
    let o = sweep("grid", d.path(), &["--resume"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(read(d.path().join("points.csv")), full);
    assert_eq!(read(d.path().join("ranking.csv")), read(whole.path().join("ranking.csv")));
    // Resuming another sweep's results is refused.
    let o = sweep("latin", d.path(), &["--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn limit_evaluates_the_first_points() {
    let whole = tempfile::tempdir().unwrap();
    assert!(sweep("grid", whole.path(), &[]).status.success());
    let d = tempfile::tempdir().unwrap();
    assert!(sweep("grid", d.path(), &["--limit", "7"]).status.success());
    let full = csv_rows(&String::from_utf8(read(whole.path().join("points.csv"))).unwrap());
    let part = csv_rows(&String::from_utf8(read(d.path().join("points.csv"))).unwrap());
    assert_eq!(part, full[..8]);
}

#[test]
fn latin_hypercube_uses_every_stratum_once() {
    let p = plan(SMALL, "latin");
    let n = 50;
    for (k, v) in p.vary.iter().enumerate() {
        let mut counts = vec![0usize; v.levels.len() as usize];
        let mut strata = vec![false; n];
        for i in 0..n as u64 {
            let x = p.point(i)[k];
            if v.levels.continuous() {
                let (lo, hi) = (v.levels.first(), v.levels.last());
                let s = (((x - lo) / (hi - lo)) * n as f64).floor() as usize;
                assert!(!strata[s.min(n - 1)], "stratum {s} of {} used twice", v.name);
                strata[s.min(n - 1)] = true;
            } else {
                counts[(0..v.levels.len()).position(|k| v.levels.at(k) == x).unwrap()] += 1;
            }
        }
        if !v.levels.continuous() {
            // 50 strata over 4 levels: each level 12 or 13 times.
            assert!(counts.iter().all(|c| (12..=13).contains(c)), "{counts:?}");
        }
    }
    for key in [1u64, 99, 12345] {
        for n in [1u64, 2, 7, 50, 1000] {
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let j = rdaa::sweep::sample::permute(i, n, key) as usize;
                assert!(!seen[j]);
                seen[j] = true;
            }
        }
    }
}

#[test]
fn random_samples_are_reproducible_and_in_range() {
    let p = plan(SMALL, "random");
    let a: Vec<Vec<f64>> = (0..30).map(|i| p.point(i)).collect();
    let b: Vec<Vec<f64>> = (0..30).map(|i| p.point(i)).collect();
    assert_eq!(a, b);
    for v in &a {
        assert!((1.0..=4.0).contains(&v[0]) && (0.1..=0.3).contains(&v[1]));
    }
    assert!(a.iter().any(|v| v[0] != a[0][0]), "points differ");
}

#[test]
fn lanes_compute_the_scalar_bits() {
    let p = plan("studies/thesis_sweep.rdaa", "thesis_sweep");
    let mut ev = rdaa::sweep::Evaluator::new(&p);
    // A batch spanning radius, mass, Kv and volts changes, and a partial batch.
    for first in [0u64, 3, 995, 40_000 * 7 + 5] {
        let batch = ev.eval_batch(first, 8);
        for r in &batch {
            let s = ev.eval(r.index);
            assert_eq!(
                r.values.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                s.values.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                "point {}",
                r.index
            );
            assert_eq!(r.cost.to_bits(), s.cost.to_bits());
        }
    }
    let partial = ev.eval_batch(17, 3);
    assert_eq!(partial.len(), 3);
    assert_eq!(partial[2].index, 19);
}

/// Solves run per lane, each with its own iteration: a batch gives the scalar bits, for
/// designs whose solves succeed and for those whose solve fails (NaN).
#[test]
fn lanes_with_solves_compute_the_scalar_bits() {
    let p = plan("tests/fixtures/sweeps/solves.rdaa", "s");
    let mut ev = rdaa::sweep::Evaluator::new(&p);
    let (mut failed, mut solved) = (0, 0);
    for first in (0..77).step_by(8) {
        for r in ev.eval_batch(first, 8) {
            let s = ev.eval(r.index);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&r.values), bits(&s.values), "point {}", r.index);
            if r.values.iter().any(|x| x.is_nan()) {
                failed += 1;
            } else {
                solved += 1;
            }
        }
    }
    assert!(failed > 0 && solved > 0, "the fixture should have both kinds of design: {failed} failed, {solved} solved");
}

/// Runge-Kutta in lanes: each lane's four stages give the scalar bits, bounded state included.
#[test]
fn lanes_with_runge_kutta_compute_the_scalar_bits() {
    let p = plan("tests/fixtures/sweeps/rk4.rdaa", "s");
    assert!(p.program.rk4);
    let mut ev = rdaa::sweep::Evaluator::new(&p);
    let mut clamped = 0;
    for first in (0..20).step_by(8) {
        for r in ev.eval_batch(first, (20 - first).min(8) as usize) {
            let s = ev.eval(r.index);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&r.values), bits(&s.values), "point {}", r.index);
            clamped += usize::from(r.values[3] == 0.0);
        }
    }
    assert!(clamped > 0 && clamped < 20, "{clamped} of 20 designs empty their reserve: the bound must matter for some");
}

/// A sweep whose designs solve (some failing) writes the same bytes with 1 and 2 threads.
#[test]
fn sweeps_with_solves_do_not_depend_on_the_thread_count() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (dir, n) in [(&a, "1"), (&b, "2")] {
        let o = rdaa(&["sweep", "tests/fixtures/sweeps/solves.rdaa", "-q", "--threads", n, "--out", dir.path().to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
    }
    for f in ["points.csv", "ranking.csv"] {
        let (x, y) = (std::fs::read(a.path().join(f)).unwrap(), std::fs::read(b.path().join(f)).unwrap());
        assert!(x.len() > 100, "{f} has content");
        assert!(x == y, "{f} differs between --threads 1 and --threads 2");
    }
}

/// The sweep of 10 waves (40,960 points) the interruption and locking tests stop part-way.
const WAVES: &str = "tests/fixtures/sweeps/waves.rdaa";
const WAVE: usize = 4096;
const WAVES_POINTS: usize = 40_960;

fn spawn_sweep(file: &str, out: &Path, extra: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_rdaa"))
        .args(["sweep", file, "-q", "--out", out.to_str().unwrap()])
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// Complete rows in a points.csv (lines after the header).
fn rows_on_disk(points: &Path) -> usize {
    std::fs::read(points).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count().saturating_sub(1))
}

/// Waits until the first wave of the sweep is on disk; the run must still be going.
fn wait_for_first_wave(points: &Path, child: &mut std::process::Child) {
    let t = std::time::Instant::now();
    while rows_on_disk(points) < WAVE {
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended before its first wave was seen");
        assert!(t.elapsed().as_secs() < 300, "no wave on disk after 5 minutes");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

/// A real kill (SIGKILL, no chance to clean up) after the first wave is on disk, then
/// `--resume`: the same bytes as an uninterrupted run.
#[cfg(unix)]
#[test]
fn a_killed_sweep_resumes_to_the_same_bytes() {
    use std::os::unix::process::ExitStatusExt as _;
    let whole = tempfile::tempdir().unwrap();
    let o = rdaa(&["sweep", WAVES, "-q", "--out", whole.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let d = tempfile::tempdir().unwrap();
    let mut child = spawn_sweep(WAVES, d.path(), &[]);
    wait_for_first_wave(&d.path().join("points.csv"), &mut child);
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(9), "killed, not finished: {status:?}");
    let rows = rows_on_disk(&d.path().join("points.csv"));
    assert!((WAVE..WAVES_POINTS).contains(&rows), "{rows} rows after the kill");
    assert!(!d.path().join("ranking.csv").exists(), "no ranking for an incomplete run");
    // The killed process's lock file is left behind; its lock died with it.
    assert!(d.path().join(".rdaa.lock").exists());
    let o = rdaa(&["sweep", WAVES, "-q", "--resume", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(read(d.path().join("points.csv")), read(whole.path().join("points.csv")));
    assert_eq!(read(d.path().join("ranking.csv")), read(whole.path().join("ranking.csv")));
    assert!(!d.path().join(".rdaa.lock").exists(), "the lock file goes with the lock");
}

/// Two sweeps into one folder at once: the second is refused with the holder's pid and
/// command, and the first one's result is whole (defect 1: it held every point twice).
#[test]
fn a_second_sweep_into_a_busy_folder_is_refused_and_nothing_is_lost() {
    let whole = tempfile::tempdir().unwrap();
    assert!(rdaa(&["sweep", WAVES, "-q", "--out", whole.path().to_str().unwrap()]).status.success());
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().to_str().unwrap();
    let mut first = spawn_sweep(WAVES, d.path(), &[]);
    wait_for_first_wave(&d.path().join("points.csv"), &mut first);
    let holder = format!("is in use by rdaa sweep {WAVES} -q --out {dir} (pid {})", first.id());
    for args in [vec!["sweep", WAVES, "-q", "--out", dir], vec!["sweep", WAVES, "-q", "--resume", "--out", dir]] {
        let o = rdaa(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(&holder) && text(&o).contains("use another --out"), "{args:?}: {}", text(&o));
    }
    let out = first.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(read(d.path().join("points.csv")), read(whole.path().join("points.csv")));
    assert_eq!(read(d.path().join("ranking.csv")), read(whole.path().join("ranking.csv")));
    let mut names: Vec<String> =
        std::fs::read_dir(d.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["points.csv", "ranking.csv", "sweep.json"], "no lock file or anything else is left");
}

#[test]
fn a_model_parameter_can_be_swept() {
    // `vary rotor.kappa` (the model input's default) gives what varying the geometry
    // parameter bound to kappa gives.
    let a = plan(SMALL, "grid");
    let b = plan(SMALL, "model_param");
    let (mut ea, mut eb) = (rdaa::sweep::Evaluator::new(&a), rdaa::sweep::Evaluator::new(&b));
    let ka = a.records.iter().position(|c| c.name == "E_short").unwrap() + a.vary.len();
    let kb = b.records.iter().position(|c| c.name == "E_short").unwrap() + b.vary.len();
    for i in 0..48 {
        let (ra, rb) = (ea.eval(i), eb.eval(i));
        assert_eq!(ra.values[..3], rb.values[..3], "same point {i}");
        assert_eq!(ra.values[ka].to_bits(), rb.values[kb].to_bits(), "point {i}");
    }
    let d = tempfile::tempdir().unwrap();
    let o = sweep("model_param", d.path(), &[]);
    assert!(o.status.success(), "{}", text(&o));
    let head = String::from_utf8(read(d.path().join("points.csv"))).unwrap();
    assert!(head.starts_with("point,mass,radius,rotor.kappa,E_short,cost"), "{}", head.lines().next().unwrap());
}

/// Every command that writes a folder takes its lock: with the lock held (here by the test
/// itself, so the timing is certain), each is refused and writes nothing.
#[test]
fn every_writing_command_respects_the_folder_lock() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().to_str().unwrap();
    let lock = rdaa::output::lock_folder(d.path(), "rdaa sweep held.rdaa --out d").unwrap();
    let holder = format!("is in use by rdaa sweep held.rdaa --out d (pid {})", std::process::id());
    for args in [
        vec!["sweep", WAVES, "-q", "--out", dir],
        vec!["optimize", WAVES, "-q", "--out", dir],
        vec!["run", "studies/hover_energy.rdaa", "-q", "--out", dir],
        vec!["merge", "--out", dir, dir],
        vec!["plot", "hover", "--out", dir],
    ] {
        let o = rdaa(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(&holder) && text(&o).contains("use another --out"), "{args:?}: {}", text(&o));
        let names: Vec<String> =
            std::fs::read_dir(d.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert_eq!(names, [".rdaa.lock"], "{args:?} wrote into the locked folder");
    }
    drop(lock);
    let o = rdaa(&["run", "studies/hover_energy.rdaa", "-q", "--out", dir]);
    assert!(o.status.success(), "free again: {}", text(&o));
}

/// Ctrl-C (SIGINT) after the first wave is on disk stops at a wave's end with exit status
/// 130 and a valid partial result; `--resume` then completes it to the uninterrupted bytes.
#[test]
fn ctrl_c_leaves_a_resumable_result() {
    let whole = tempfile::tempdir().unwrap();
    assert!(rdaa(&["sweep", WAVES, "-q", "--out", whole.path().to_str().unwrap()]).status.success());
    let d = tempfile::tempdir().unwrap();
    // An earlier, complete run in the folder: its ranking must not sit next to the new
    // partial points once --force starts over.
    assert!(rdaa(&["sweep", WAVES, "-q", "--limit", "20", "--out", d.path().to_str().unwrap()]).status.success());
    assert!(d.path().join("ranking.csv").exists());
    let mut child = spawn_sweep(WAVES, d.path(), &["--force"]);
    wait_for_first_wave(&d.path().join("points.csv"), &mut child);
    let _ = Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "stopped by Ctrl-C: {err}");
    assert!(err.contains("--resume"), "the message says how to continue: {err}");
    assert!(!d.path().join("ranking.csv").exists(), "no ranking for an incomplete run");
    let rows = rows_on_disk(&d.path().join("points.csv"));
    assert!((WAVE..WAVES_POINTS).contains(&rows) && rows.is_multiple_of(WAVE), "{rows} rows: whole waves, not all of them");
    let o = rdaa(&["sweep", WAVES, "-q", "--resume", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(read(d.path().join("points.csv")), read(whole.path().join("points.csv")));
    assert_eq!(read(d.path().join("ranking.csv")), read(whole.path().join("ranking.csv")));
}

#[test]
fn merge_orders_empty_shards_by_number_and_checks_every_row() {
    let whole = tempfile::tempdir().unwrap();
    assert!(sweep("grid", whole.path(), &["--limit", "3"]).status.success());
    // --limit 3 in 4 shards: shard 1 is empty and shares its start with shard 2.
    let parts: Vec<tempfile::TempDir> = (0..4).map(|_| tempfile::tempdir().unwrap()).collect();
    for (k, d) in parts.iter().enumerate() {
        let o = sweep("grid", d.path(), &["--limit", "3", "--shard", &format!("{}/4", k + 1)]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let p: Vec<&str> = parts.iter().map(|d| d.path().to_str().unwrap()).collect();
    let merged = tempfile::tempdir().unwrap();
    let o = rdaa(&["merge", "--out", merged.path().to_str().unwrap(), p[1], p[0], p[2], p[3]]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(read(merged.path().join("points.csv")), read(whole.path().join("points.csv")));
    assert_eq!(read(merged.path().join("ranking.csv")), read(whole.path().join("ranking.csv")));
    // The merged folder now holds a result: merging again needs --force, and --force
    // gives the same bytes and leaves no temporary file.
    let o = rdaa(&["merge", "--out", merged.path().to_str().unwrap(), p[0], p[1], p[2], p[3]]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--force"), "{}", text(&o));
    let o = rdaa(&["merge", "--force", "--out", merged.path().to_str().unwrap(), p[0], p[1], p[2], p[3]]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(read(merged.path().join("points.csv")), read(whole.path().join("points.csv")));
    let mut names: Vec<String> =
        std::fs::read_dir(merged.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["points.csv", "ranking.csv", "sweep.json"]);
    // A shard whose rows are not its points is refused, and the target is left alone.
    let points = parts[2].path().join("points.csv");
    let edited = String::from_utf8(read(points.clone())).unwrap().replacen("\n1,", "\n7,", 1);
    std::fs::write(&points, edited).unwrap();
    let fresh = tempfile::tempdir().unwrap();
    let o = rdaa(&["merge", "--out", fresh.path().to_str().unwrap(), p[0], p[1], p[2], p[3]]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("expected point 1"), "{}", text(&o));
    assert_eq!(std::fs::read_dir(fresh.path()).unwrap().count(), 0, "nothing written");
}

#[test]
fn resume_after_a_kill_inside_the_header_starts_over() {
    let whole = tempfile::tempdir().unwrap();
    assert!(sweep("grid", whole.path(), &["--limit", "10"]).status.success());
    let d = tempfile::tempdir().unwrap();
    assert!(sweep("grid", d.path(), &["--limit", "10"]).status.success());
    std::fs::write(d.path().join("points.csv"), "point,ma").unwrap();
    let o = sweep("grid", d.path(), &["--limit", "10", "--resume"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(read(d.path().join("points.csv")), read(whole.path().join("points.csv")));
    // A file converted to CRLF says so.
    let crlf = String::from_utf8(read(whole.path().join("points.csv"))).unwrap().replace('\n', "\r\n");
    std::fs::write(d.path().join("points.csv"), crlf).unwrap();
    let o = sweep("grid", d.path(), &["--limit", "10", "--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("CRLF"), "{}", text(&o));
}

#[test]
fn ranking_ties_at_zero_go_to_the_lower_point() {
    let d = tempfile::tempdir().unwrap();
    let points = d.path().join("points.csv");
    std::fs::write(&points, "point,cost,feasible,violated\n0,1,1,\n1,0,1,\n2,-0,1,\n3,-1,0,c\n").unwrap();
    let feasible = rdaa::sweep::rank_file(&points, &d.path().join("ranking.csv"), 2).unwrap();
    assert_eq!(feasible, 3);
    let ranking = String::from_utf8(read(d.path().join("ranking.csv"))).unwrap();
    assert_eq!(ranking, "rank,point,cost,feasible,violated\n1,1,0,1,\n2,2,-0,1,\n");
}

#[test]
fn force_replaces_points_by_rename_so_a_hard_linked_copy_keeps_its_content() {
    let f = tempfile::tempdir().unwrap();
    assert!(sweep("grid", f.path(), &["--limit", "5"]).status.success());
    let copy = f.path().join("copy.csv");
    std::fs::hard_link(f.path().join("points.csv"), &copy).unwrap();
    let before = read(copy.clone());
    assert!(sweep("grid", f.path(), &["--limit", "7", "--force"]).status.success());
    assert_eq!(read(copy), before, "the hard-linked copy is untouched");
    assert_eq!(String::from_utf8(read(f.path().join("points.csv"))).unwrap().lines().count(), 8);
}

#[test]
fn merge_refuses_a_shard_whose_header_is_not_its_sweeps() {
    let parts: Vec<tempfile::TempDir> = (0..2).map(|_| tempfile::tempdir().unwrap()).collect();
    for (k, d) in parts.iter().enumerate() {
        assert!(sweep("grid", d.path(), &["--shard", &format!("{}/2", k + 1)]).status.success());
    }
    let points = parts[1].path().join("points.csv");
    let text0 = String::from_utf8(read(points.clone())).unwrap();
    let (head, rest) = text0.split_once('\n').unwrap();
    std::fs::write(&points, format!("{}\n{rest}", head.replace("cost", "price"))).unwrap();
    let out = tempfile::tempdir().unwrap();
    let p: Vec<&str> = parts.iter().map(|d| d.path().to_str().unwrap()).collect();
    let o = rdaa(&["merge", "--out", out.path().to_str().unwrap(), p[0], p[1]]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("header is not the columns"), "{}", text(&o));
    assert_eq!(std::fs::read_dir(out.path()).unwrap().count(), 0, "nothing written");
}

const REQUIRE: &str = "tests/fixtures/sweeps/require.rdaa";

/// What `violated` must say for capacity `c` and power `p` (see the fixture): the sweep's
/// `margin` where c - 30 p < 5 J, and the pipeline's `charge` in mission m where c < 30 p.
fn expected_violations(c: f64, p: f64) -> String {
    let mut v = Vec::new();
    if c - 30.0 * p < 5.0 {
        v.push("margin");
    }
    if c < 30.0 * p {
        v.push("m.charge");
    }
    v.join(";")
}

#[test]
fn requirements_prune_designs_the_same_for_any_thread_count() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (d, n) in [(&a, "1"), (&b, "2")] {
        let o = rdaa(&["sweep", REQUIRE, "--sweep", "cells", "-q", "--threads", n, "--out", d.path().to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let points = read(a.path().join("points.csv"));
    assert_eq!(points, read(b.path().join("points.csv")), "points.csv differs between --threads 1 and 2");
    assert_eq!(read(a.path().join("ranking.csv")), read(b.path().join("ranking.csv")));
    let rows = csv_rows(std::str::from_utf8(&points).unwrap());
    assert_eq!(rows[0], ["point", "capacity", "power", "E_end", "cost", "feasible", "violated"]);
    assert_eq!(rows.len(), 21, "4 x 5 points");
    let mut feasible = Vec::new();
    for r in &rows[1..] {
        let (c, p): (f64, f64) = (r[1].parse().unwrap(), r[2].parse().unwrap());
        let want = expected_violations(c, p);
        assert_eq!(r[6], want, "point {} (capacity {c} J, power {p} W)", r[0]);
        assert_eq!(r[5], if want.is_empty() { "1" } else { "0" }, "point {}", r[0]);
        if want.is_empty() {
            feasible.push((c, r[0].clone()));
        }
    }
    // Both kinds occur, and apart: the boundary point (150 J at 5 W ends at exactly 0 J)
    // meets `charge` and fails `margin` only.
    assert!(rows.iter().any(|r| r[6] == "margin") && rows.iter().any(|r| r[6] == "margin;m.charge"));
    // The ranking holds the 5 cheapest feasible points, cheapest first, ties by index.
    let ranking = csv_rows(std::str::from_utf8(&read(a.path().join("ranking.csv"))).unwrap());
    feasible.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap().then(x.1.parse::<u64>().unwrap().cmp(&y.1.parse().unwrap())));
    let ranked: Vec<&str> = ranking[1..].iter().map(|r| r[1].as_str()).collect();
    let want: Vec<&str> = feasible.iter().take(5).map(|f| f.1.as_str()).collect();
    assert_eq!(ranked, want);
}

#[test]
fn lanes_find_the_scalar_violations() {
    // Capacities from 10 J up: each lane fails `charge` at its own step (or, near 30 J,
    // only after the last one), and the lanes must agree with the scalar path bit for bit.
    let p = plan(REQUIRE, "cheapest");
    let lanes = rdaa::vm::LANES;
    let m = &p.missions[0];
    for first in [0u64, 8, 16, 19, 20] {
        let values: Vec<Vec<f64>> = (0..lanes as u64).map(|l| p.point(first + l)).collect();
        let mut slots: Vec<rdaa::vm::Lane> = p.program.init.iter().map(|v| [*v; 8]).collect();
        for (k, (_, s)) in p.program.design_inputs.iter().enumerate() {
            for (l, v) in values.iter().enumerate() {
                slots[*s as usize][l] = v[k];
            }
        }
        let (outs, viol) = rdaa::exec::run_mission_lanes(&p.program, m, p.step, &mut slots);
        for (l, v) in values.iter().enumerate() {
            let mut scalar = p.program.init.clone();
            for (k, (_, s)) in p.program.design_inputs.iter().enumerate() {
                scalar[*s as usize] = v[k];
            }
            let r = rdaa::exec::run_design(&p.program, m, p.step, &mut scalar);
            assert_eq!(viol[l], r.violation, "capacity {} J", v[0]);
            assert_eq!(outs[0][l].to_bits(), r.mission[0].to_bits());
            // The violation itself, from the capacity: energy at the start of step k is
            // c - k J, so it first goes negative at k = floor(c) + 1 (t = k s); at 30 J and
            // above it never does.
            let c = v[0];
            let want_time = (c.floor() + 1.0).min(30.0);
            match r.violation {
                Some(x) => {
                    assert!(c < 30.0, "capacity {c} J is enough");
                    assert_eq!(x.time, want_time, "capacity {c} J");
                    assert_eq!(x.leg, if want_time < 10.0 { 0 } else { 1 }, "capacity {c} J");
                }
                None => assert!(c >= 30.0, "capacity {c} J runs out"),
            }
        }
    }
    // And through the evaluator: the rows of a batch are those of one point at a time.
    let mut ev = rdaa::sweep::Evaluator::new(&p);
    for r in ev.eval_batch(16, 8) {
        assert_eq!(r.violated, ev.eval(r.index).violated, "point {}", r.index);
    }
}
