//! A blade-element momentum rotor written in `.rdaa` (`models/rotor/bem_linear.rdaa`, one
//! inflow solve per station) against the same equations written by hand in Rust, in one
//! process.
//!
//!     cargo bench --bench bemt
//!
//! Case: the CCBlade.jl analytic propeller (`data/validation/ccblade_analytic.json`: 2
//! blades, 11 stations, 2100 rpm) at 60 axial speeds, one operating point per leg of a
//! study. The hand-written code uses the same root finder (`rdaa::solver::brent`, same
//! bracket and tolerance), so both do the same iterations; the thrusts are checked to agree
//! before timing. Reported: time per operating point of each (best round) and the median of
//! the per-round ratios (the two alternate round by round, as in `benches/engine.rs`).

use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Instant;

const RPM: f64 = 2100.0;
const RHO: f64 = 1.225;
const R: f64 = 0.8;
const N: usize = 11;
const CHORD: f64 = 0.10;
const BLADES: f64 = 2.0;

fn study_text() -> String {
    let mut mission = String::from("mission speeds {\n  start (0 m, 0 m, 0 m)\n");
    let mut x = 0.0;
    for v in 1..=60 {
        x += v as f64;
        mission.push_str(&format!("  cruise to ({x} m, 0 m, 0 m) in 1 s\n"));
    }
    mission.push('}');
    format!(
        r#"use rotor.bem_linear
{mission}
geometry prop {{ diameter = 1.6 m }}
pipeline bem {{
  let R = geometry.diameter / 2
  let r = linspace(R / 10, R, 11)
  stage rotor = rotor.bem_linear {{
    r = r, chord = fill(0.10 m, 11), twist = atan(1 m / (2 * pi * r)), blades = 2,
    rpm = 2100 / 1 min, V = leg.speed, rho = 1.225 kg/m^3, R_hub = R / 10, R_tip = R,
    cl_alpha = 6.2, alpha0 = 0, cd0 = 0.008, cd1 = -0.003, cd2 = 0.01, prandtl = 0
  }}
  output T = last(2 * sum(rotor.Np) * (r[1] - r[0])) [N]
}}
study ccblade {{
  integrator euler step 1 s
  run bem on prop over speeds
}}
"#
    )
}

/// The same BEM by hand: thrust at axial speed `v` by rectangle sums.
fn hand_thrust(v: f64) -> f64 {
    let omega = RPM / 60.0 * 2.0 * PI;
    let dr = (R - R / 10.0) / (N as f64 - 1.0);
    let mut sum = 0.0;
    for i in 0..N {
        let r = if i == N - 1 { R } else { R / 10.0 + i as f64 * dr };
        let theta = (1.0 / (2.0 * PI * r)).atan();
        let sig = BLADES * CHORD / (2.0 * PI * r);
        let coeffs = |p: f64| {
            let cl = 6.2 * (theta - p);
            let cd = 0.008 - 0.003 * cl + 0.01 * cl * cl;
            let cn = cl * p.cos() - cd * p.sin();
            let ct = cl * p.sin() + cd * p.cos();
            let kn = sig * cn / (4.0 * p.sin() * p.sin());
            let kt = sig * ct / (4.0 * p.sin() * p.cos());
            (cn, kn, kt)
        };
        let residual = |p: f64| {
            let (_, kn, kt) = coeffs(p);
            p.sin() * (1.0 - kn) - v / (omega * r) * p.cos() * (1.0 + kt)
        };
        let phi = rdaa::solver::brent(residual, 1e-6, PI / 2.0, 0.0, 100).expect("a root in the bracket");
        let (cn, kn, kt) = coeffs(phi);
        let w2 = (v / (1.0 - kn)).powi(2) + (omega * r / (1.0 + kt)).powi(2);
        sum += cn * 0.5 * RHO * CHORD * w2;
    }
    BLADES * sum * dr
}

fn main() {
    let dir = std::env::temp_dir().join(format!("rdaa-bemt-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("ccblade.rdaa");
    std::fs::write(&file, study_text()).unwrap();
    let search = rdaa::loader::SearchPath::new(&[], Some(&file));
    let (world, diags) = rdaa::loader::load(&file, &search);
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let (study, diags) = rdaa::check::study(&world, None);
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let study = study.unwrap();
    let (p, m) = (&study.programs[0], &study.missions[0]);
    let points = m.legs.len();

    let mut slots = Vec::new();
    let r = rdaa::exec::run_case(p, m, 1.0, &mut slots);
    let mut worst: f64 = 0.0;
    for (k, row) in r.legs.iter().enumerate() {
        let hand = hand_thrust((k + 1) as f64);
        worst = worst.max(((row[0] - hand) / hand).abs());
    }
    println!("check: {points} operating points, largest relative thrust difference engine vs hand-written {worst:.1e}");
    assert!(worst < 1e-9, "the two implementations must agree");

    let rounds = 15;
    let reps = 40;
    let (mut best_e, mut best_h, mut ratios) = (f64::INFINITY, f64::INFINITY, Vec::new());
    for _ in 0..rounds {
        let t = Instant::now();
        for _ in 0..reps {
            black_box(rdaa::exec::run_case(black_box(p), m, 1.0, &mut slots));
        }
        let e = t.elapsed().as_secs_f64() / (reps * points) as f64;
        let t = Instant::now();
        for _ in 0..reps {
            for v in 1..=points {
                black_box(hand_thrust(black_box(v as f64)));
            }
        }
        let h = t.elapsed().as_secs_f64() / (reps * points) as f64;
        best_e = best_e.min(e);
        best_h = best_h.min(h);
        ratios.push(e / h);
    }
    ratios.sort_by(f64::total_cmp);
    println!("rotor.bem_linear, 11 stations, one inflow solve each: {rounds} rounds alternating");
    println!("  engine (compiled .rdaa)   {:9.2} us per operating point (best round)", best_e * 1e6);
    println!("  hand-written Rust         {:9.2} us per operating point (best round)", best_h * 1e6);
    println!("  ratio engine / hand          {:.2}x best round against best round", best_e / best_h);
    println!(
        "                               {:.2}x median of the per-round ratios (range {:.2}-{:.2}x)",
        ratios[rounds / 2],
        ratios[0],
        ratios[rounds - 1]
    );
    let _ = std::fs::remove_dir_all(&dir);
}
