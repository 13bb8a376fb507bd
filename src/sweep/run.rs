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

use super::{header, line, units, Evaluator};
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
    // Count rows and check the last index.
    f.seek(SeekFrom::Start(0)).map_err(|e| e.to_string())?;
    let mut rows = 0u64;
    for (i, l) in BufReader::new(&mut f).lines().enumerate() {
        let l = l.map_err(|e| e.to_string())?;
        if i == 0 {
            continue;
        }
        let idx: u64 = l
            .split(',')
            .next()
            .and_then(|x| x.parse().ok())
            .ok_or_else(|| format!("{}: row {} has no point index", path.display(), i + 1))?;
        if idx != start + rows {
            return Err(format!(
                "{}: row {} is point {idx}, expected {}; the file is not a clean prefix",
                path.display(),
                i + 1,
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
        columns: head.trim_end().split(',').map(String::from).collect(),
        units: units(plan),
        rank: plan.rank,
        complete: false,
    };
    let mut done = 0u64;
    // Whether the rows go after those of an earlier run (resume), or a new file starts.
    let mut append = false;
    if points_path.exists() {
        if opts.resume {
            let old = read_manifest(dir)?;
            let same = Manifest { complete: false, ..old.clone() } == manifest;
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
        let texts: Vec<String> = chunks
            .par_iter()
            .map(|&(a, b)| {
                let mut ev = Evaluator::new(plan);
                let mut s = String::with_capacity(((b - a) * 200) as usize);
                let mut i = a;
                while i < b {
                    let n = ((b - i) as usize).min(crate::vm::LANES);
                    for r in ev.eval_batch(i, n) {
                        line(plan, &r, &mut s);
                    }
                    i += n as u64;
                }
                s
            })
            .collect();
        for t in &texts {
            file.write_all(t.as_bytes())
                .map_err(|e| format!("cannot write {}: {}", points_path.display(), crate::loader::io_reason(&e)))?;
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
    crate::output::write_atomically(dir, &[(name.as_str(), text.into_bytes())])?;
    Ok(feasible)
}

/// The text of `ranking.csv` for the points in `points`, and the number of feasible points.
fn ranking(points: &Path, n: usize) -> Result<(String, u64), String> {
    #[derive(PartialEq)]
    struct Key(f64, u64, String);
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
    let f = std::fs::File::open(points).map_err(|e| format!("cannot read {}: {}", points.display(), crate::loader::io_reason(&e)))?;
    let mut lines = BufReader::new(f).lines();
    let head = lines.next().ok_or("points.csv is empty")?.map_err(|e| e.to_string())?;
    let cols: Vec<&str> = head.split(',').collect();
    let ci = cols.iter().position(|c| *c == "cost").ok_or("points.csv has no cost column")?;
    let fi = cols.iter().position(|c| *c == "feasible").ok_or("points.csv has no feasible column")?;
    let mut heap: BinaryHeap<Key> = BinaryHeap::new();
    let mut feasible = 0;
    for l in lines {
        let l = l.map_err(|e| e.to_string())?;
        let f: Vec<&str> = l.split(',').collect();
        if f.get(fi) != Some(&"1") {
            continue;
        }
        let Some(Ok(cost)) = f.get(ci).map(|x| x.parse::<f64>()) else { continue };
        if cost.is_nan() {
            continue;
        }
        feasible += 1;
        let idx: u64 = f[0].parse().unwrap_or(u64::MAX);
        heap.push(Key(cost, idx, l));
        if heap.len() > n {
            heap.pop();
        }
    }
    let mut best = heap.into_sorted_vec();
    best.truncate(n);
    let mut text = format!("rank,{head}\n");
    for (i, k) in best.iter().enumerate() {
        text.push_str(&format!("{},{}\n", i + 1, k.2));
    }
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
            return Err(format!("{} is not shard {}/{n} of this split (it is {:?})", d.display(), i + 1, m.shard));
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
        let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp).map_err(|e| e.to_string())?);
        let mut rows = 0u64;
        for (i, (m, d)) in ms.iter().enumerate() {
            let path = d.join("points.csv");
            let f = std::fs::File::open(&path).map_err(|e| format!("cannot read {}: {}", path.display(), crate::loader::io_reason(&e)))?;
            let mut next = m.start;
            let columns = m.columns.join(",");
            for (j, l) in BufReader::new(f).lines().enumerate() {
                let l = l.map_err(|e| e.to_string())?;
                if j == 0 {
                    // The header is the manifest's: a points.csv copied from another sweep
                    // (or edited) is not merged.
                    if l != columns {
                        return Err(format!("{}: its header is not the columns of its sweep.json", path.display()));
                    }
                    if i > 0 {
                        continue;
                    }
                } else {
                    if l.split(',').count() != m.columns.len() {
                        return Err(format!(
                            "{} line {}: {} fields, the header has {}",
                            path.display(),
                            j + 1,
                            l.split(',').count(),
                            m.columns.len()
                        ));
                    }
                    // Every row is the next point of its shard.
                    let index = l.split(',').next().and_then(|x| x.parse::<u64>().ok());
                    if index != Some(next) || next >= m.end {
                        return Err(format!("{} line {}: expected point {next} of {}..{}", path.display(), j + 1, m.start, m.end));
                    }
                    next += 1;
                    rows += 1;
                }
                w.write_all(l.as_bytes()).and_then(|_| w.write_all(b"\n")).map_err(|e| e.to_string())?;
            }
            if next != m.end {
                return Err(format!("{} holds points {}..{next}, its manifest says {}..{}", path.display(), m.start, m.start, m.end));
            }
        }
        w.flush().map_err(|e| e.to_string())?;
        w.get_ref().sync_all().map_err(|e| e.to_string())?;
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
    crate::output::write_set(out, &[("sweep.json", manifest), ("ranking.csv", ranking_text.into_bytes())], &[(tmp, "points.csv")])?;
    Ok((rows, feasible))
}
