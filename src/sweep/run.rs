//! Running a sweep: waves of chunks on rayon, rows appended to `points.csv` in point order,
//! a manifest for `--resume` and merging, and the ranking.
//!
//! Memory is flat: only one wave of rows exists at a time. A kill leaves a valid prefix of
//! `points.csv` (at worst a torn last line, which `--resume` drops and recomputes).

use std::collections::BinaryHeap;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom, Write};

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::points::{header, header_fields, rows_text, text_levels, units, TextLevels};
use super::Evaluator;
use crate::check::SweepPlan;

/// Points per rayon task: enough work (each point is thousands of steps) to hide scheduling.
const CHUNK: u64 = 64;
/// Chunks per wave: bounds memory and sets how often rows reach the disk.
const WAVE_CHUNKS: u64 = 64;

pub struct RunOptions {
    pub limit: Option<u64>,
    /// (k, n) with 1 <= k <= n.
    pub shard: Option<(u64, u64)>,
    pub resume: bool,
    pub force: bool,
    pub progress: bool,
    pub interrupted: Arc<AtomicBool>,
}

#[derive(Debug)]
pub struct RunSummary {
    pub start: u64,
    pub end: u64,
    pub evaluated: u64,
    pub resumed_from: u64,
    pub complete: bool,
    pub seconds: f64,
    pub feasible: u64,
}

#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
struct Manifest {
    sweep: String,
    fingerprint: String,
    points_total: u64,
    start: u64,
    end: u64,
    shard: Option<(u64, u64)>,
    limit: Option<u64>,
    columns: Vec<String>,
    units: Vec<String>,
    /// The sweep's `rank`, so `merge` ranks as a single run would.
    rank: usize,
    /// The levels of each text column (a table input's files), in the sweep's order, so a
    /// plot of a shard spaces them as a plot of the whole sweep does. Absent without one.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    levels: Vec<TextLevels>,
    complete: bool,
}

/// The point range a run covers: the first `limit` points, then the `k`-th of `n` blocks.
pub fn range(total: u64, limit: Option<u64>, shard: Option<(u64, u64)>) -> (u64, u64) {
    let end = limit.map_or(total, |l| l.min(total));
    match shard {
        None => (0, end),
        Some((k, n)) => {
            let a = ((k - 1) as u128 * end as u128 / n as u128) as u64;
            let b = (k as u128 * end as u128 / n as u128) as u64;
            (a, b)
        }
    }
}

fn write_json_atomic(path: &Path, m: &Manifest) -> Result<(), String> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let mut bytes = serde_json::to_vec_pretty(m).map_err(|e| e.to_string())?;
    bytes.push(b'\n');
    crate::output::write_atomically(dir, &[(name.as_str(), bytes)]).map(|_| ())
}

fn read_manifest(dir: &Path) -> Result<Manifest, String> {
    let p = dir.join("sweep.json");
    let t = std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {}", p.display(), crate::loader::io_reason(&e)))?;
    serde_json::from_str(&t).map_err(|e| format!("{} is not a sweep manifest: {e}", p.display()))
}

/// Finds where a previous run stopped: truncates a torn last line and returns the number
/// of complete rows (checked to be the contiguous indices `start..start+rows`), or None
/// when the run was killed before its header was complete (the file must be started over).
fn resume_point(path: &Path, head: &str, start: u64) -> Result<Option<u64>, String> {
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .map_err(|e| format!("cannot open {}: {}", path.display(), crate::loader::io_reason(&e)))?;
    let mut first = String::new();
    BufReader::new(&mut f).read_line(&mut first).map_err(|e| e.to_string())?;
    if first != head {
        if !first.ends_with('\n') && head.starts_with(&first) {
            return Ok(None);
        }
        if first.ends_with("\r\n") && first.replace("\r\n", "\n") == head {
            return Err(format!(
                "{} has Windows line endings (CRLF), so it was converted after the run; convert it back (LF) to resume",
                path.display()
            ));
        }
        return Err(format!("{} has other columns than this sweep; it is not a partial result of it", path.display()));
    }
    let len = f.metadata().map_err(|e| e.to_string())?.len();
    // The last complete line ends at the last '\n'.
    let mut end = len;
    let mut buf = vec![0u8; 1 << 16];
    let mut last_nl = None;
    while end > 0 && last_nl.is_none() {
        let from = end.saturating_sub(buf.len() as u64);
        let n = (end - from) as usize;
        f.seek(SeekFrom::Start(from)).map_err(|e| e.to_string())?;
        f.read_exact(&mut buf[..n]).map_err(|e| e.to_string())?;
        last_nl = buf[..n].iter().rposition(|&b| b == b'\n').map(|i| from + i as u64);
        end = from;
    }
    let keep = last_nl.map_or(0, |i| i + 1);
    if keep < len {
        f.set_len(keep).map_err(|e| e.to_string())?;
    }
    // Count rows and check that each is the next point.
    f.seek(SeekFrom::Start(0)).map_err(|e| e.to_string())?;
    let mut rows = 0u64;
    let mut rdr = crate::output::csv_reader(BufReader::new(&mut f));
    let mut rec = csv::StringRecord::new();
    let mut first = true;
    while rdr.read_record(&mut rec).map_err(|e| format!("{}: {e}", path.display()))? {
        if std::mem::take(&mut first) {
            continue;
        }
        let line = rec.position().map_or(0, |p| p.line());
        let idx: u64 =
            rec.get(0).and_then(|x| x.parse().ok()).ok_or_else(|| format!("{}: line {line} has no point index", path.display()))?;
        if idx != start + rows {
            return Err(format!(
                "{}: line {line} is point {idx}, expected {}; the file is not a clean prefix",
                path.display(),
                start + rows
            ));
        }
        rows += 1;
    }
    Ok(Some(rows))
}

/// Runs (or resumes) the sweep into `dir`.
pub fn run(plan: &SweepPlan, dir: &Path, opts: &RunOptions) -> Result<RunSummary, String> {
    let (start, end) = range(plan.points, opts.limit, opts.shard);
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {}", dir.display(), crate::loader::io_reason(&e)))?;
    let points_path = dir.join("points.csv");
    let head = header(plan);
    let manifest = Manifest {
        sweep: plan.name.clone(),
        fingerprint: format!("{:016x}", plan.fingerprint),
        points_total: plan.points,
        start,
        end,
        shard: opts.shard,
        limit: opts.limit,
        columns: header_fields(plan),
        units: units(plan),
        rank: plan.rank,
        levels: text_levels(plan),
        complete: false,
    };
    let mut done = 0u64;
    // Whether the rows go after those of an earlier run (resume), or a new file starts.
    let mut append = false;
    if points_path.exists() {
        if opts.resume {
            let old = read_manifest(dir)?;
            // The levels follow from the fingerprint; a folder written before they were
            // recorded resumes as well.
            let same = Manifest { complete: false, levels: manifest.levels.clone(), ..old.clone() } == manifest;
            if !same {
                return Err(format!(
                    "{} holds results of a different sweep or range (fingerprint {}, points {}..{}); not resuming",
                    dir.display(),
                    old.fingerprint,
                    old.start,
                    old.end
                ));
            }
            match resume_point(&points_path, &head, start)? {
                Some(rows) if rows > end - start => {
                    return Err(format!("{} holds {rows} points, more than the {} of this run", points_path.display(), end - start));
                }
                Some(rows) => {
                    done = rows;
                    append = true;
                }
                None => {}
            }
        } else if !opts.force {
            return Err(format!("{} already exists; use --resume to continue it or --force to start over", points_path.display()));
        }
    }
    let mut file = if append {
        write_json_atomic(&dir.join("sweep.json"), &manifest)?;
        std::fs::OpenOptions::new().append(true).open(&points_path).map_err(|e| e.to_string())?
    } else {
        // A fresh start: the header and the manifest replace the old files as one set (by
        // rename, so another hard link to the old points.csv keeps its content), and only
        // then does anything else change.
        let ours = read_manifest(dir).is_ok();
        let tmp = crate::output::temp_name(dir, "points.csv");
        let header = (|| -> std::io::Result<()> {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(head.as_bytes())?;
            f.sync_all()
        })();
        if let Err(e) = header {
            let _ = std::fs::remove_file(&tmp);
            return Err(format!("cannot write {}: {}", tmp.display(), crate::loader::io_reason(&e)));
        }
        let mut json = serde_json::to_vec_pretty(&manifest).map_err(|e| e.to_string())?;
        json.push(b'\n');
        crate::output::write_set(dir, &[("sweep.json", json)], &[(tmp, "points.csv")])?;
        // A ranking of an earlier run in this folder (it has our manifest) would otherwise
        // sit next to the new, still partial points.csv.
        let ranking = dir.join("ranking.csv");
        if ours && ranking.is_file() {
            std::fs::remove_file(&ranking)
                .map_err(|e| format!("cannot remove the old {}: {}", ranking.display(), crate::loader::io_reason(&e)))?;
        }
        std::fs::OpenOptions::new().append(true).open(&points_path).map_err(|e| e.to_string())?
    };
    let resumed_from = start + done;
    let t0 = Instant::now();
    let bar = opts.progress.then(|| {
        let b = indicatif::ProgressBar::new(end - start);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} points  {per_sec}  ETA {eta}  {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_position(done);
        b
    });
    let mut next = resumed_from;
    let mut last_sync = Instant::now();
    while next < end {
        if opts.interrupted.load(Ordering::SeqCst) {
            break;
        }
        let wave_end = (next + CHUNK * WAVE_CHUNKS).min(end);
        let chunks: Vec<(u64, u64)> = (next..wave_end).step_by(CHUNK as usize).map(|a| (a, (a + CHUNK).min(wave_end))).collect();
        let texts: Vec<Vec<u8>> = chunks
            .par_iter()
            .map(|&(a, b)| {
                let mut ev = Evaluator::new(plan);
                let mut rows = Vec::with_capacity((b - a) as usize);
                let mut i = a;
                while i < b {
                    let n = ((b - i) as usize).min(crate::vm::LANES);
                    rows.extend(ev.eval_batch(i, n));
                    i += n as u64;
                }
                rows_text(plan, &rows)
            })
            .collect();
        for t in &texts {
            file.write_all(t).map_err(|e| format!("cannot write {}: {}", points_path.display(), crate::loader::io_reason(&e)))?;
        }
        if last_sync.elapsed().as_secs() >= 10 {
            let _ = file.sync_data();
            last_sync = Instant::now();
        }
        next = wave_end;
        if let Some(b) = &bar {
            b.set_position(next - start);
        }
    }
    file.sync_data().map_err(|e| e.to_string())?;
    drop(file);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let complete = next >= end;
    let mut feasible = 0;
    if complete {
        write_json_atomic(&dir.join("sweep.json"), &Manifest { complete: true, ..manifest })?;
        feasible = rank_file(&points_path, &dir.join("ranking.csv"), plan.rank)?;
    }
    Ok(RunSummary { start, end, evaluated: next - resumed_from, resumed_from, complete, seconds: t0.elapsed().as_secs_f64(), feasible })
}

/// Writes the top `n` feasible points of `points` (lowest cost first, ties by index) to
/// `out` atomically. Returns the number of feasible points.
pub fn rank_file(points: &Path, out: &Path, n: usize) -> Result<u64, String> {
    let (text, feasible) = ranking(points, n)?;
    let dir = out.parent().unwrap_or(Path::new("."));
    let name = out.file_name().unwrap().to_string_lossy().into_owned();
    crate::output::write_atomically(dir, &[(name.as_str(), text)])?;
    Ok(feasible)
}

/// The bytes of `ranking.csv` for the points in `points`, and the number of feasible points.
fn ranking(points: &Path, n: usize) -> Result<(Vec<u8>, u64), String> {
    struct Key(f64, u64, csv::StringRecord);
    impl PartialEq for Key {
        fn eq(&self, o: &Self) -> bool {
            self.cmp(o) == std::cmp::Ordering::Equal
        }
    }
    impl Eq for Key {}
    impl PartialOrd for Key {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Key {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            // NaN costs never get here, so partial_cmp is total; it also makes -0 and +0
            // one cost, so their tie goes to the lower index.
            self.0.partial_cmp(&o.0).unwrap_or(std::cmp::Ordering::Equal).then(self.1.cmp(&o.1))
        }
    }
    let bad = |e: csv::Error| format!("{}: {e}", points.display());
    let f = std::fs::File::open(points).map_err(|e| format!("cannot read {}: {}", points.display(), crate::loader::io_reason(&e)))?;
    let mut rdr = crate::output::csv_reader(BufReader::new(f));
    let mut head = csv::StringRecord::new();
    if !rdr.read_record(&mut head).map_err(bad)? {
        return Err(format!("{} is empty", points.display()));
    }
    let ci = head.iter().position(|c| c == "cost").ok_or_else(|| format!("{} has no cost column", points.display()))?;
    let fi = head.iter().position(|c| c == "feasible").ok_or_else(|| format!("{} has no feasible column", points.display()))?;
    let mut heap: BinaryHeap<Key> = BinaryHeap::new();
    let mut feasible = 0;
    let mut rec = csv::StringRecord::new();
    while rdr.read_record(&mut rec).map_err(bad)? {
        if rec.get(fi) != Some("1") {
            continue;
        }
        let Some(Ok(cost)) = rec.get(ci).map(|x| x.parse::<f64>()) else { continue };
        if cost.is_nan() {
            continue;
        }
        feasible += 1;
        let idx: u64 = rec.get(0).and_then(|x| x.parse().ok()).unwrap_or(u64::MAX);
        heap.push(Key(cost, idx, rec.clone()));
        if heap.len() > n {
            heap.pop();
        }
    }
    let mut best = heap.into_sorted_vec();
    best.truncate(n);
    let mut w = crate::output::csv_writer(Vec::new());
    let written = (|| -> csv::Result<()> {
        w.write_record(std::iter::once("rank").chain(head.iter()))?;
        for (i, k) in best.iter().enumerate() {
            w.write_record(std::iter::once((i + 1).to_string().as_str()).chain(k.2.iter()))?;
        }
        w.flush()?;
        Ok(())
    })();
    written.map_err(|e| format!("internal error: cannot write a ranking to memory: {e}"))?;
    let text = w.into_inner().map_err(|e| format!("internal error: {e}"))?;
    Ok((text, feasible))
}

/// Joins shard results into `out`: exactly the bytes a single-machine run writes. The three
/// files are written as one set; an existing `points.csv` in `out` is replaced only with
/// `force`.
pub fn merge(shards: &[PathBuf], out: &Path, rank: Option<usize>, force: bool) -> Result<(u64, u64), String> {
    let mut ms: Vec<(Manifest, &PathBuf)> = Vec::new();
    for d in shards {
        ms.push((read_manifest(d)?, d));
    }
    if ms.is_empty() {
        return Err("no shard folders given".into());
    }
    // By shard number: empty shards share a start, so the start alone does not order them.
    ms.sort_by_key(|(m, _)| (m.shard.map_or(0, |s| s.0), m.start));
    let first = ms[0].0.clone();
    let n = first.shard.map(|s| s.1).ok_or("the first folder is not a shard (run with --shard K/N)")?;
    if ms.len() as u64 != n {
        return Err(format!("{} shard folders given, the sweep was split into {n}", ms.len()));
    }
    let mut expect = 0;
    for (i, (m, d)) in ms.iter().enumerate() {
        if m.shard != Some((i as u64 + 1, n)) {
            let is = match m.shard {
                Some((k, of)) => format!("it is shard {k}/{of}"),
                None => "it is not a shard".into(),
            };
            return Err(format!("{} is not shard {}/{n} of this split ({is})", d.display(), i + 1));
        }
        if m.fingerprint != first.fingerprint || m.columns != first.columns || m.limit != first.limit {
            return Err(format!("{} holds a different sweep than {}", d.display(), ms[0].1.display()));
        }
        if !m.complete {
            return Err(format!("{} is not complete; finish it with --resume first", d.display()));
        }
        if m.start != expect {
            return Err(format!("shards do not cover the points contiguously: {} starts at {}, expected {expect}", d.display(), m.start));
        }
        expect = m.end;
    }
    let full = range(first.points_total, first.limit, None).1;
    if expect != full {
        return Err(format!("the shards cover points 0..{expect}, the sweep has {full}"));
    }
    if out.join("points.csv").exists() && !force {
        return Err(format!(
            "{} already exists; merge into another folder, or pass --force to replace it",
            out.join("points.csv").display()
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {}", out.display(), crate::loader::io_reason(&e)))?;
    let tmp = crate::output::temp_name(out, "points.csv");
    let res = (|| -> Result<u64, String> {
        let file = std::fs::File::create(&tmp).map_err(|e| format!("cannot write {}: {}", tmp.display(), crate::loader::io_reason(&e)))?;
        let mut w = crate::output::csv_writer(std::io::BufWriter::new(file));
        let mut rows = 0u64;
        for (i, (m, d)) in ms.iter().enumerate() {
            rows += copy_shard(&mut w, m, &d.join("points.csv"), i == 0)?;
        }
        let file = w.into_inner().map_err(|e| format!("cannot write {}: {}", tmp.display(), e.error()))?;
        let file = file.into_inner().map_err(|e| format!("cannot write {}: {}", tmp.display(), e.error()))?;
        file.sync_all().map_err(|e| e.to_string())?;
        Ok(rows)
    })();
    let merged = Manifest { shard: None, start: 0, end: expect, complete: true, ..first };
    let ranked = res.and_then(|rows| ranking(&tmp, rank.unwrap_or(merged.rank)).map(|r| (rows, r)));
    let (rows, (ranking_text, feasible)) = match ranked {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
    };
    let mut manifest = serde_json::to_vec_pretty(&merged).map_err(|e| e.to_string())?;
    manifest.push(b'\n');
    crate::output::write_set(out, &[("sweep.json", manifest), ("ranking.csv", ranking_text)], &[(tmp, "points.csv")])?;
    Ok((rows, feasible))
}

/// Appends the rows of one shard's `points.csv` to `w` (and its header, for the first),
/// checking that the header is its manifest's columns and that every row is the shard's
/// next point. Returns the number of rows.
fn copy_shard<W: Write>(w: &mut csv::Writer<W>, m: &Manifest, path: &Path, with_header: bool) -> Result<u64, String> {
    let f = std::fs::File::open(path).map_err(|e| format!("cannot read {}: {}", path.display(), crate::loader::io_reason(&e)))?;
    let mut rdr = crate::output::csv_reader(BufReader::new(f));
    let mut rec = csv::ByteRecord::new();
    let written = |e: csv::Error| format!("cannot write the merged points: {e}");
    // The header is the manifest's: a points.csv copied from another sweep (or edited) is
    // not merged.
    if !rdr.read_byte_record(&mut rec).map_err(|e| format!("{}: {e}", path.display()))?
        || rec.iter().ne(m.columns.iter().map(|c| c.as_bytes()))
    {
        return Err(format!("{}: its header is not the columns of its sweep.json", path.display()));
    }
    if with_header {
        w.write_byte_record(&rec).map_err(written)?;
    }
    let mut next = m.start;
    while rdr.read_byte_record(&mut rec).map_err(|e| format!("{}: {e}", path.display()))? {
        let line = rec.position().map_or(0, |p| p.line());
        if rec.len() != m.columns.len() {
            return Err(format!("{} line {line}: {} fields, the header has {}", path.display(), rec.len(), m.columns.len()));
        }
        // Every row is the next point of its shard.
        let index = std::str::from_utf8(&rec[0]).ok().and_then(|x| x.parse::<u64>().ok());
        if index != Some(next) || next >= m.end {
            return Err(format!("{} line {line}: expected point {next} of {}..{}", path.display(), m.start, m.end));
        }
        next += 1;
        w.write_byte_record(&rec).map_err(written)?;
    }
    if next != m.end {
        return Err(format!("{} holds points {}..{next}, its manifest says {}..{}", path.display(), m.start, m.start, m.end));
    }
    Ok(next - m.start)
}
