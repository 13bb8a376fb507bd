//! Sweep benchmarks, all in one process so the ratios compare like with like:
//!
//!     cargo bench --bench sweep            # ~1-2 minutes on 2 cores
//!
//! 1. points per second on the thesis sweep model (generalized Model Three, six missions,
//!    18,120 one-second steps per point): the engine's lane-batched evaluation against a
//!    hand-written scalar Rust implementation of the same per-second model (bit-identical
//!    results checked first), both on one thread;
//! 2. the thesis's 15,500 points through the full sweep runner (streaming points.csv), on
//!    1 and 2 threads;
//! 3. scaling with sweep size (10^3 to 10^6 points of a light model): time should grow
//!    linearly and peak memory stay flat.

use std::hint::black_box;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use rdaa::check::MissionData;
use rdaa::check::SweepPlan;
use rdaa::sweep::{Evaluator, RunOptions};

mod common;

fn plan(file: &str, which: &str) -> SweepPlan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let search = rdaa::loader::SearchPath::new(&[], Some(&path));
    let (world, diags) = rdaa::loader::load(&path, &search);
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let (p, diags) = rdaa::check::sweep(&world, Some(which));
    p.unwrap_or_else(|| panic!("{}", rdaa::diag::render(&world.sources, &diags)))
}

/// The generalized thesis Model Three for one design point, by hand: fuel of each mission.
/// `x` = [radius m, mass kg, Kv (SI, rad/s/V), volts].
fn hand_point(missions: &[MissionData], x: &[f64]) -> Vec<f64> {
    let (r, mass_i, kv, volts) = (x[0], x[1], x[2], x[3]);
    let omega = kv * volts * 0.625;
    let (p_hover, v_i) = common::hover(r, omega, 0.135, 4.0, common::brick_cd());
    let mass0 = mass_i + 737.22 / 1000.0 * 5.0;
    missions.iter().map(|m| common::model_three_mission(m, mass0, p_hover, v_i).0).collect()
}

fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok()))
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn run_sweep(p: &SweepPlan, limit: u64, threads: usize) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let opts = RunOptions {
        limit: Some(limit),
        shard: None,
        resume: false,
        force: true,
        progress: false,
        interrupted: Arc::new(AtomicBool::new(false)),
    };
    let t = Instant::now();
    let s = pool.install(|| rdaa::sweep::run(p, dir.path(), &opts)).unwrap();
    assert!(s.complete);
    t.elapsed().as_secs_f64()
}

fn main() {
    let thesis = plan("studies/thesis_sweep.rdaa", "thesis_sweep");
    let steps: u64 = thesis.missions.iter().flat_map(|m| &m.legs).map(|l| l.duration as u64).sum();

    // 1. Engine vs hand-written, one thread, the same points.
    let n = 400u64;
    let fuel_col = thesis.records.iter().position(|c| c.name == "fuel_full_sim").unwrap() + thesis.vary.len();
    let mut ev = Evaluator::new(&thesis);
    for i in [0u64, 123, 399] {
        let row = ev.eval(i);
        let hand = hand_point(&thesis.missions, &thesis.point(i));
        assert_eq!(row.values[fuel_col].to_bits(), hand[5].to_bits(), "point {i}: engine and hand-written differ");
    }
    let best = |f: &mut dyn FnMut()| {
        (0..3)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let engine = best(&mut || {
        let mut i = 0;
        while i < n {
            black_box(ev.eval_batch(i, 8));
            i += 8;
        }
    });
    let scalar = best(&mut || {
        for i in 0..n {
            black_box(ev.eval(i));
        }
    });
    let hand = best(&mut || {
        for i in 0..n {
            black_box(hand_point(black_box(&thesis.missions), &thesis.point(i)));
        }
    });
    println!("thesis sweep model: {} missions, {steps} steps per point, {n} points, one thread, best of 3", thesis.missions.len());
    println!("  engine, 8 lanes       {:9.0} points/s  {:6.2} ns/step", n as f64 / engine, engine / (n * steps) as f64 * 1e9);
    println!("  engine, scalar        {:9.0} points/s  {:6.2} ns/step", n as f64 / scalar, scalar / (n * steps) as f64 * 1e9);
    println!("  hand-written scalar   {:9.0} points/s  {:6.2} ns/step", n as f64 / hand, hand / (n * steps) as f64 * 1e9);
    println!("  ratio engine (lanes) / hand-written: {:.2}x the speed", hand / engine);

    // 2. The thesis's 15,500 points through the runner.
    let t1 = run_sweep(&thesis, 15_500, 1);
    let t2 = run_sweep(&thesis, 15_500, 2);
    println!("15,500 thesis points (points.csv streamed): 1 thread {t1:.2} s, 2 threads {t2:.2} s (speed-up {:.2}x)", t1 / t2);

    // 3. Scaling: a light model (two short missions) at 10^3..10^6 points.
    let light = plan("benches/scale.rdaa", "scale");
    println!("scaling (benches/scale.rdaa, 2 threads): points, seconds, us/point, peak RSS MiB");
    for k in 3..=6 {
        let n = 10u64.pow(k);
        let t = run_sweep(&light, n, 2);
        println!("  10^{k}  {t:8.3}  {:8.2}  {:8.1}", t / n as f64 * 1e6, peak_rss_mib());
    }
}
