//! `rdaa eval --csv`'s batched evaluation against a scalar loop over the same rows.
//!
//!     cargo bench --bench eval
//!
//! Case: `rotor.forward_flight` (Glauert inflow by Newton steps, profile, parasite and climb
//! power) at 10^5 operating points, every input a column. The batched path is what
//! `--csv` runs: 8 rows per lane group (`vm::Code::run_lanes`), chunks of rows on rayon.
//! The scalar path runs `ModelFn::eval` row by row. Both must give the same bits (checked
//! before timing). Reported: ns per row of each (best of the rounds) and their ratio, with
//! the batched path on one thread (the lanes alone) and on all threads. Rounds alternate
//! between the two so a change in the machine's load hits both alike.

use std::hint::black_box;
use std::time::Instant;

use rdaa::check::ModelFn;
use rdaa::syntax::ast::ModelMember;

const ROWS: usize = 100_000;

fn model() -> ModelFn {
    let search = rdaa::loader::SearchPath::new(&[], None);
    let (world, diags) = rdaa::loader::load_module("rotor.forward_flight", &search);
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let m = &world.models["rotor.forward_flight"].item;
    let ins: Vec<&str> =
        m.members.iter().filter_map(|x| if let ModelMember::Input { name, .. } = x { Some(name.name.as_str()) } else { None }).collect();
    ModelFn::new(m, &ins).expect("rotor.forward_flight compiles")
}

/// thrust, rho, radius, blades, chord, tip_speed, V_h, V_c, f, Cd0, kappa (SI).
fn rows() -> Vec<Vec<f64>> {
    (0..ROWS)
        .map(|i| {
            let t = i as f64;
            vec![
                10.0 + (t * 0.731) % 60.0,
                1.0 + (t % 23.0) * 0.01,
                0.3 + (t % 7.0) * 0.05,
                2.0 + t % 3.0,
                0.04,
                120.0 + t % 41.0,
                (t * 0.37) % 30.0,
                (t % 9.0) - 4.0,
                0.02,
                0.01,
                1.15,
            ]
        })
        .collect()
}

fn time<T>(f: impl FnOnce() -> T) -> f64 {
    let t = Instant::now();
    black_box(f());
    t.elapsed().as_secs_f64()
}

fn main() {
    let f = model();
    let rows = rows();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let batched = rdaa::eval::eval_rows_batched(&f, &[], &rows);
    let scalar = rdaa::eval::eval_rows_scalar(&f, &[], &rows);
    let same = batched.iter().zip(&scalar).all(|(a, b)| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(same && batched.len() == ROWS, "the batched and scalar paths must compute the same bits");
    println!("check: {ROWS} rows, batched = scalar bit for bit");

    let rounds = 7;
    let (mut t_scalar, mut t_lanes1, mut t_lanes) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for _ in 0..rounds {
        t_scalar = t_scalar.min(time(|| rdaa::eval::eval_rows_scalar(&f, &[], &rows)));
        t_lanes1 = t_lanes1.min(one.install(|| time(|| rdaa::eval::eval_rows_batched(&f, &[], &rows))));
        t_lanes = t_lanes.min(time(|| rdaa::eval::eval_rows_batched(&f, &[], &rows)));
    }
    let ns = |t: f64| t * 1e9 / ROWS as f64;
    println!("scalar loop           {:8.1} ns/row", ns(t_scalar));
    println!("lanes, 1 thread       {:8.1} ns/row   scalar / lanes = {:.2}x", ns(t_lanes1), t_scalar / t_lanes1);
    println!(
        "lanes, {:2} threads     {:8.1} ns/row   scalar / lanes = {:.2}x",
        rayon::current_num_threads(),
        ns(t_lanes),
        t_scalar / t_lanes
    );
}
