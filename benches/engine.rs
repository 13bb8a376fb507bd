//! The compiled engine against hand-written Rust of the same formulas, in one process.
//!
//!     cargo bench --bench engine
//!
//! Case: the thesis's Model Three on the single rotor over the full simulation (3,180 one-
//! second steps), compiled from `studies/thesis.rdaa`, and the same pipeline written by hand
//! in Rust below. Both must produce bit-identical fuel totals (checked before timing). The
//! report is the time per step of each and their ratio; run-to-run noise on a shared
//! machine is a few percent, so each is the best of several rounds.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use rdaa::study::{MissionData, Program, Study};
use rdaa::vm::{cosd, sind};

fn load() -> Study {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/thesis.rdaa");
    let search = rdaa::loader::SearchPath::new(&[], Some(&path));
    let (world, diags) = rdaa::loader::load(&path, &search);
    assert!(diags.is_empty());
    let (study, diags) = rdaa::study::check(&world, None);
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    study.unwrap()
}

/// The printed Model Three pipeline on the single rotor, by hand: (fuel total, final mass).
fn hand_written(m: &MissionData, mass0: f64) -> (f64, f64) {
    const G: f64 = 9.806771;
    const RHO: f64 = 1.2163894;
    const E: f64 = 46e6;
    // Hover power and induced velocity do not depend on the vehicle (as printed).
    let r = 0.3;
    let a = 339.377285450868;
    let omega = 0.6 * 0.9 * a / r;
    let area = std::f64::consts::PI * (r * r);
    let omega_vi = omega / r;
    let c_t = 383.172714 * area / (RHO * area * (omega_vi * omega_vi));
    let v_i = (c_t / 2.0).sqrt() * omega_vi * r;
    let f = 2.0 * (v_i * v_i) * RHO * area;
    let p_i = f * (f / (2.0 * RHO * area)).sqrt();
    let (l, d) = (230.0 * 1e-3, 76.0 * 1e-3); // `230 mm`, `76 mm` in SI
    let cd = 1.10 + 0.02 * ((l / d) + (d / l));
    let p_0 = (1.0 / 8.0) * (RHO * 4.0 * omega.powf(3.0) * 0.08 * cd * 0.3f64.powf(4.0));
    let p_hover = p_i + p_0;
    let mut mass = mass0;
    let mut fuel = 0.0;
    for leg in &m.legs {
        let t = leg.duration;
        let v = leg.speed;
        let raw = (180.0 / std::f64::consts::PI) * (leg.dz / leg.dx).atan();
        let fp = if raw.is_nan() { 0.0 } else { raw };
        let (s, c) = (sind(-10.0 - fp), cosd(-10.0 - fp));
        let vz_t = leg.vrate.abs() / t;
        let e_hover = p_hover * t;
        let wake = (v_i + v) * (v_i + v);
        let dv_num = 0.3 * 2.0 * RHO * (v_i * v_i);
        for _ in 0..leg.duration as u64 {
            let e_dy = mass * G * vz_t * t;
            let num1 = 4.0 * (dv_num / mass) * (RHO / 2.0) * wake * (0.23 * 0.11);
            let num2 = 0.0 * 0.0 * (RHO / 2.0) * (v * v);
            let drag = (num1 + num2) / c;
            let ds = drag * s;
            let w = mass * G + drag * c;
            let p_climb = (ds * ds + w * w).sqrt() * v;
            let ein = (1.0 / 0.75) * (e_dy + e_hover + p_climb * t);
            let mut mdot = ein / (t * E);
            if mdot <= 0.0 {
                mdot = 0.0;
            }
            fuel += mdot * 1.0;
            mass += -mdot * 1.0;
        }
    }
    (fuel, mass)
}

fn best_of<F: FnMut() -> f64>(rounds: usize, mut f: F) -> f64 {
    (0..rounds).map(|_| f()).fold(f64::INFINITY, f64::min)
}

fn main() {
    let study = load();
    let p: &Program = study.programs.iter().find(|p| p.pipeline == "model_three" && p.geometry == "single_rotor").unwrap();
    let m = study.missions.iter().find(|m| m.name == "full_sim").unwrap();
    let steps: u64 = m.legs.iter().map(|l| l.duration as u64).sum();
    let mut slots = Vec::new();
    let r = rdaa::exec::run_case(p, m, 1.0, &mut slots);
    let fuel_i = p.outputs.iter().position(|o| o.name == "fuel_kg").unwrap();
    let mass0 = 4.8 + (737.22 / 1000.0) * 5.0;
    let (hf, hm) = hand_written(m, mass0);
    let engine_fuel = r.mission[fuel_i];
    let mass_i = p.outputs.iter().position(|o| o.name == "final_mass_kg").unwrap();
    println!("check: engine fuel {engine_fuel:?} kg, hand-written {hf:?} kg; final mass {:?} / {hm:?}", r.mission[mass_i]);
    assert_eq!(engine_fuel.to_bits(), hf.to_bits(), "the two implementations must compute the same bits");

    let reps = 200;
    let rounds = 7;
    let engine = best_of(rounds, || {
        let t = Instant::now();
        for _ in 0..reps {
            black_box(rdaa::exec::run_case(black_box(p), black_box(m), 1.0, &mut slots));
        }
        t.elapsed().as_secs_f64()
    });
    let hand = best_of(rounds, || {
        let t = Instant::now();
        for _ in 0..reps {
            black_box(hand_written(black_box(m), black_box(mass0)));
        }
        t.elapsed().as_secs_f64()
    });
    let total = (reps as u64 * steps) as f64;
    println!("model three / single rotor / full_sim: {steps} steps per run, {reps} runs, best of {rounds}");
    println!("  engine (compiled .rdaa)   {:8.2} ns/step", engine / total * 1e9);
    println!("  hand-written Rust         {:8.2} ns/step", hand / total * 1e9);
    println!("  ratio engine / hand       {:8.2}x", engine / hand);

    println!("  step code alone          {:8.2} ns/step", step_only(p, 2_000_000) * 1e9);
    // The whole thesis study, as `rdaa run` executes it (all cores).
    let all_steps: u64 = rdaa::exec::run_study(&study).iter().map(|r| r.steps).sum();
    let whole = best_of(5, || {
        let t = Instant::now();
        black_box(rdaa::exec::run_study(black_box(&study)));
        t.elapsed().as_secs_f64()
    });
    println!("whole thesis study: {} cases, {all_steps} steps in {:.2} ms ({:.1} M steps/s)", study.cases.len(), whole * 1e3, all_steps as f64 / whole / 1e6);
}

#[allow(dead_code)]
fn step_only(p: &Program, n: usize) -> f64 {
    let mut slots = p.init.clone();
    for (s, v) in p.leg_slots.iter().zip([60.0, 107.0, 1.79, 1.27, 76.2, 0.0, 76.2, 76.2, 0.78, 0.0, 76.2, 1.0, 1.0, 0.0, 0.0, 0.0]) {
        slots[*s as usize] = v;
    }
    p.leg_code.run(&mut slots, &[]);
    for st in &p.states {
        slots[st.slot as usize] = 8.0;
    }
    let t = Instant::now();
    for _ in 0..n {
        p.step_code.run(&mut slots, &[]);
        for st in &p.states {
            if let Some(r) = st.rate {
                slots[st.slot as usize] += slots[r as usize] * 1e-9;
            }
        }
    }
    t.elapsed().as_secs_f64() / n as f64
}
