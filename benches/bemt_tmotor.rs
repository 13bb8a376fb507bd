//! `rotor.bemt` (`models/rotor/bemt.rdaa`: Prandtl losses, swirl, tabulated polars, one
//! bracketed inflow solve per station) on the T-Motor 28" blade, against the same equations
//! written by hand in Rust, scalar and 8 operating points at a time, in one process.
//!
//!     cargo bench --bench bemt_tmotor
//!
//! Case: `data/validation/tmotor28/` (8 stations, 2 blades, the published polars at
//! Re = 1e5) in hover at the 30 measured speeds. The engine runs one point at a time
//! (`ModelFn::eval`), 8 points as lanes (`ModelFn::eval_lanes`, what `rdaa eval --csv`
//! runs per lane group) and the whole `--csv` path (`eval_rows_batched`, on one thread and
//! on all). The hand-written code uses the same root finder (`rdaa::solver::brent`, same
//! bracket, tolerance and cap) and the same interpolation, so it does the same iterations;
//! its 8-lane form runs one Brent machine per lane in lockstep, as the VM does, with the
//! arithmetic between the libm calls in loops over the lanes. Thrust and power of all four
//! are checked bit for bit before timing. The 30 speeds make 4 lane groups, the last padded
//! (as `--csv` pads), and every time is per operating point of the 30.
//! Reported: microseconds per operating point (best round) and the ratios (`common::rounds`:
//! best round, and the median of the per-round ratios; the candidates alternate).

use std::f64::consts::PI;
use std::hint::black_box;

use rdaa::check::ModelFn;

mod common;
use common::bemt::{blade, interp, root, rows, Station};

const RHO: f64 = 1.225;
const MU: f64 = 1.81e-5;
/// The module's default speed of sound, for the section Mach number.
const A: f64 = 340.3;
const R_HUB: f64 = 0.03;
const R_TIP: f64 = 0.3556;
const B: f64 = 2.0;

/// The same BEM by hand: (thrust, power) at `omega` rad/s, hover.
fn hand(stations: &[Station], omega: f64) -> (f64, f64) {
    let v = 0.0;
    let f_loss = |phi: f64, r: f64| {
        let tip = 2.0 / PI * (-B / 2.0 * (R_TIP - r).max(0.0) / (r * phi.sin())).exp().acos();
        let hub = 2.0 / PI * (-B / 2.0 * (r - R_HUB).max(0.0) / (R_HUB * phi.sin())).exp().acos();
        tip * hub
    };
    let (mut dt, mut dq) = (Vec::with_capacity(stations.len()), Vec::with_capacity(stations.len()));
    for s in stations {
        let (xs, cls, cds) = &s.polar;
        // The polar is at one Reynolds number, so the clamped Re reads it everywhere.
        // Lift with Prandtl-Glauert's factor at the swirl-free section speed, as the module.
        let coeffs = |phi: f64| {
            let mach = (omega * s.r / phi.cos() / A).min(0.95);
            (interp(xs, cls, s.theta - phi) / (1.0 - mach * mach).sqrt(), interp(xs, cds, s.theta - phi))
        };
        let k1 = |phi: f64, f: f64| {
            let (cl, cd) = coeffs(phi);
            1.0 + B * s.c / (2.0 * PI * s.r) * (cl * phi.sin() + cd * phi.cos()) / (4.0 * f.max(1e-6) * phi.sin() * phi.cos())
        };
        let residual = |phi: f64| {
            let f = f_loss(phi, s.r);
            let (cl, cd) = coeffs(phi);
            4.0 * PI * s.r * f * phi.sin() * (phi.sin() - v * k1(phi, f) / (omega * s.r) * phi.cos())
                - B / 2.0 * s.c * (cl * phi.cos() - cd * phi.sin())
        };
        let lo = (v / (omega * s.r)).atan() + 1e-9;
        let hi = (s.theta + 0.35).min(1.5);
        let phi = rdaa::solver::brent(residual, lo, hi, 0.0, 100).expect("a root in the bracket");
        let f = f_loss(phi, s.r);
        let u_t = omega * s.r / k1(phi, f);
        let qc = 0.5 * RHO * (u_t / phi.cos()).powi(2) * s.c;
        let (cl, cd) = coeffs(phi);
        dt.push(B * qc * (cl * phi.cos() - cd * phi.sin()));
        dq.push(B * qc * (cl * phi.sin() + cd * phi.cos()) * s.r);
    }
    let n = stations.len();
    let trapz = |y: &[f64]| (1..n).map(|i| 0.5 * (y[i] + y[i - 1]) * (stations[i].r - stations[i - 1].r)).sum::<f64>();
    let (ends, tips) = (0.5 * (stations[0].r - R_HUB), 0.5 * (R_TIP - stations[n - 1].r));
    let thrust = trapz(&dt) + ends * dt[0] + tips * dt[n - 1];
    let torque = trapz(&dq) + ends * dq[0] + tips * dq[n - 1];
    let _ = MU; // the Reynolds number only selects the polar, which has one
    (thrust, torque * omega)
}

const LANES: usize = 8;
type L8 = [f64; LANES];

/// `rdaa::solver::Brent` on 8 brackets in lockstep, as `vm::run_solve_lanes` runs a solve:
/// each lane's machine is fed the residual at the point it asked for, so it takes the steps
/// a scalar run takes; a lane that has finished keeps its last point (the residual is
/// computed there again, unused) until every lane has.
fn brent_lanes(lo: L8, hi: f64, mut residual: impl FnMut(&L8) -> L8) -> L8 {
    use rdaa::solver::{Brent, Next};
    let mut machines = Vec::with_capacity(LANES);
    let mut next = [Next::Done(0.0); LANES];
    for (l, n) in next.iter_mut().enumerate() {
        let (m, first) = Brent::new(lo[l], hi, 0.0, 100);
        machines.push(m);
        *n = first;
    }
    let mut x = lo;
    loop {
        let mut any = false;
        for (xl, n) in x.iter_mut().zip(&next) {
            if let Next::Eval(v) = *n {
                *xl = v;
                any = true;
            }
        }
        if !any {
            break;
        }
        let f = residual(&x);
        for (l, (m, n)) in machines.iter_mut().zip(&mut next).enumerate() {
            if let Next::Eval(_) = *n {
                *n = m.feed(f[l]);
            }
        }
    }
    next.map(|n| match n {
        Next::Done(v) => v,
        other => panic!("a root in the bracket: {other:?}"),
    })
}

/// One station's per-lane quantities at inflow angles `phi`: the libm calls (sin, cos, the
/// loss factor's exp and acos) and the table look-ups, which stay scalar.
struct Section {
    sin: L8,
    cos: L8,
    f: L8,
    cl: L8,
    cd: L8,
}

fn section(s: &Station, phi: &L8, omega: &L8) -> Section {
    let (xs, cls, cds) = &s.polar;
    let mut q = Section { sin: [0.0; LANES], cos: [0.0; LANES], f: [0.0; LANES], cl: [0.0; LANES], cd: [0.0; LANES] };
    for (l, p) in phi.iter().enumerate() {
        q.sin[l] = p.sin();
        q.cos[l] = p.cos();
        let tip = 2.0 / PI * (-B / 2.0 * (R_TIP - s.r).max(0.0) / (s.r * q.sin[l])).exp().acos();
        let hub = 2.0 / PI * (-B / 2.0 * (s.r - R_HUB).max(0.0) / (R_HUB * q.sin[l])).exp().acos();
        q.f[l] = tip * hub;
        // Prandtl-Glauert at the swirl-free section speed, as in `hand`.
        let mach = (omega[l] * s.r / p.cos() / A).min(0.95);
        q.cl[l] = interp(xs, cls, s.theta - p) / (1.0 - mach * mach).sqrt();
        q.cd[l] = interp(xs, cds, s.theta - p);
    }
    q
}

/// The swirl factor k1 of every lane, [`hand`]'s `k1` lane by lane.
fn swirl_lanes(s: &Station, q: &Section) -> L8 {
    std::array::from_fn(|l| {
        1.0 + B * s.c / (2.0 * PI * s.r) * (q.cl[l] * q.sin[l] + q.cd[l] * q.cos[l]) / (4.0 * q.f[l].max(1e-6) * q.sin[l] * q.cos[l])
    })
}

/// [`hand`] for 8 speeds at once: (thrust, power) per lane. The arithmetic between the
/// libm calls runs in loops over the lanes, in the scalar code's order.
fn hand_lanes(stations: &[Station], omega: &L8) -> (L8, L8) {
    let v = 0.0;
    let n = stations.len();
    let (mut dt, mut dq) = (vec![[0.0; LANES]; n], vec![[0.0; LANES]; n]);
    for (k, s) in stations.iter().enumerate() {
        let mut lo = [0.0; LANES];
        for l in 0..LANES {
            lo[l] = (v / (omega[l] * s.r)).atan() + 1e-9;
        }
        let hi = (s.theta + 0.35).min(1.5);
        let phi = brent_lanes(lo, hi, |phi| {
            let q = section(s, phi, omega);
            let k1 = swirl_lanes(s, &q);
            let mut res = [0.0; LANES];
            for l in 0..LANES {
                res[l] = 4.0 * PI * s.r * q.f[l] * q.sin[l] * (q.sin[l] - v * k1[l] / (omega[l] * s.r) * q.cos[l])
                    - B / 2.0 * s.c * (q.cl[l] * q.cos[l] - q.cd[l] * q.sin[l]);
            }
            res
        });
        let q = section(s, &phi, omega);
        let k1 = swirl_lanes(s, &q);
        for l in 0..LANES {
            let u_t = omega[l] * s.r / k1[l];
            let qc = 0.5 * RHO * (u_t / q.cos[l]).powi(2) * s.c;
            dt[k][l] = B * qc * (q.cl[l] * q.cos[l] - q.cd[l] * q.sin[l]);
            dq[k][l] = B * qc * (q.cl[l] * q.sin[l] + q.cd[l] * q.cos[l]) * s.r;
        }
    }
    let (ends, tips) = (0.5 * (stations[0].r - R_HUB), 0.5 * (R_TIP - stations[n - 1].r));
    let (mut thrust, mut power) = ([0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        // The scalar code's sums, term for term.
        let dr = |i: usize| stations[i].r - stations[i - 1].r;
        let t = (1..n).map(|i| 0.5 * (dt[i][l] + dt[i - 1][l]) * dr(i)).sum::<f64>();
        let q = (1..n).map(|i| 0.5 * (dq[i][l] + dq[i - 1][l]) * dr(i)).sum::<f64>();
        thrust[l] = t + ends * dt[0][l] + tips * dt[n - 1][l];
        power[l] = (q + ends * dq[0][l] + tips * dq[n - 1][l]) * omega[l];
    }
    (thrust, power)
}

/// `rotor.bemt` on the T-Motor blade as a function of the speed, compiled as `rdaa eval`
/// compiles a module.
fn engine() -> ModelFn {
    let dir = std::env::temp_dir().join(format!("rdaa-bemt-tmotor-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let data = root().join("data/validation/tmotor28");
    let file = dir.join("tmotor.rdaa");
    let text = format!(
        r#"use rotor.bemt
model bench.tmotor {{
  in rpm: rpm
  out thrust: N
  out power: W
  stage rotor = rotor.bemt {{
    blade = "{0}/blade.csv", polar = "{0}/polars/{{}}.csv", blades = 2, rpm = rpm,
    rho = 1.225 kg/m^3, mu = 1.81e-5 Pa*s, R_hub = 0.03 m, R_tip = 0.3556 m
  }}
  thrust = rotor.thrust
  power = rotor.power
}}
"#,
        data.display()
    );
    std::fs::write(&file, text).unwrap();
    let models = root().join("models");
    let search = rdaa::loader::SearchPath::new(&[models], Some(&file));
    let (world, diags) = rdaa::loader::load(&file, &search);
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let cx = rdaa::check::Context::new(&world);
    let f = ModelFn::with_builder(cx.builder(), &world.models["bench.tmotor"].item, &["rpm"])
        .unwrap_or_else(|d| panic!("{}", rdaa::diag::render(&world.sources, &d)));
    let _ = std::fs::remove_dir_all(&dir);
    f
}

/// The speeds in batches of 8 lanes, the last padded with its last speed (as `eval --csv`
/// pads its last lane group).
fn lane_batches(speeds: &[f64]) -> Vec<L8> {
    speeds.chunks(LANES).map(|c| std::array::from_fn(|l| c[l.min(c.len() - 1)])).collect()
}

/// Thrust and power of every speed, bit for bit: the engine one point at a time against the
/// hand-written scalar code, and the hand-written 8 lanes and the engine's lanes (and its
/// `eval --csv` rows) against those.
fn check(f: &ModelFn, stations: &[Station], speeds: &[f64], batches: &[L8]) {
    let mut scratch = Vec::new();
    let bits = |t: f64, p: f64| [t.to_bits(), p.to_bits()];
    for w in speeds {
        let e = f.eval(&[*w], &mut scratch);
        let (t, p) = hand(stations, *w);
        assert_eq!(bits(e[0], e[1]), bits(t, p), "at {w} rad/s: engine ({}, {}) and hand-written ({t}, {p}) differ", e[0], e[1]);
    }
    let mut lane_scratch = Vec::new();
    for b in batches {
        let (t, p) = hand_lanes(stations, b);
        let e = f.eval_lanes(&[*b], &mut lane_scratch);
        for (l, w) in b.iter().enumerate() {
            let (ts, ps) = hand(stations, *w);
            assert_eq!(bits(t[l], p[l]), bits(ts, ps), "hand-written 8 lanes give the scalar bits");
            assert_eq!(bits(e[0][l], e[1][l]), bits(ts, ps), "engine lanes give the scalar bits");
        }
    }
    let points: Vec<Vec<f64>> = speeds.iter().map(|w| vec![*w]).collect();
    for (row, w) in rdaa::eval::eval_rows_batched(f, &[], &points).iter().zip(speeds) {
        assert_eq!(row, &f.eval(&[*w], &mut scratch), "batched rows give the one-point bits");
    }
}

fn main() {
    let stations = blade();
    let f = engine();
    let speeds: Vec<f64> =
        rows(&root().join("data/validation/tmotor28/points.csv")).iter().map(|r| r[0].parse::<f64>().unwrap() * 2.0 * PI / 60.0).collect();
    let points: Vec<Vec<f64>> = speeds.iter().map(|w| vec![*w]).collect();
    let batches = lane_batches(&speeds);
    check(&f, &stations, &speeds, &batches);
    println!(
        "check: {} operating points, thrust and power: engine (one point, lanes, --csv rows), hand-written scalar and hand-written 8 lanes give the same bits",
        speeds.len()
    );

    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let reps = 40;
    let (mut scratch, mut lane_scratch) = (Vec::new(), Vec::new());
    let timings = common::rounds::alternate(
        15,
        &mut [
            &mut || {
                for _ in 0..reps {
                    for w in &speeds {
                        black_box(hand(&stations, black_box(*w)));
                    }
                }
            },
            &mut || {
                for _ in 0..reps {
                    for b in &batches {
                        black_box(hand_lanes(&stations, black_box(b)));
                    }
                }
            },
            &mut || {
                for _ in 0..reps {
                    for w in &speeds {
                        black_box(f.eval(&[black_box(*w)], &mut scratch));
                    }
                }
            },
            &mut || {
                for _ in 0..reps {
                    for b in &batches {
                        black_box(f.eval_lanes(&[*black_box(b)], &mut lane_scratch));
                    }
                }
            },
            &mut || {
                one_thread.install(|| {
                    for _ in 0..reps {
                        black_box(rdaa::eval::eval_rows_batched(&f, &[], black_box(&points)));
                    }
                })
            },
            &mut || {
                for _ in 0..reps {
                    black_box(rdaa::eval::eval_rows_batched(&f, &[], black_box(&points)));
                }
            },
        ],
    );
    let us = |k: usize| timings.best(k) / (reps * speeds.len()) as f64 * 1e6;
    println!(
        "rotor.bemt, T-Motor 28 in, 8 stations, hover, {} speeds ({} lane groups of 8): {} rounds alternating, best round",
        speeds.len(),
        batches.len(),
        timings.rounds()
    );
    let threads = rayon::current_num_threads();
    let names = [
        "hand-written scalar".to_string(),
        "hand-written 8 lanes".to_string(),
        "engine, one point at a time".to_string(),
        "engine lanes (ModelFn::eval_lanes)".to_string(),
        "engine, eval --csv path, 1 thread".to_string(),
        format!("engine, eval --csv path, {threads} threads"),
    ];
    for (k, name) in names.iter().enumerate() {
        println!("  {name:<38}{:8.2} us per operating point", us(k));
    }
    println!("  engine lanes / hand 8-lane:            {}", timings.ratio(3, 1));
    println!("  engine --csv, 1 thread / hand 8-lane:  {}", timings.ratio(4, 1));
    println!("  engine lanes / hand scalar:            {}", timings.ratio(3, 0));
    println!("  engine --csv, 1 thread / hand scalar:  {}", timings.ratio(4, 0));
    println!("  engine one point / hand scalar:        {}", timings.ratio(2, 0));
}
