//! A quadcopter mission with blade-element rotors trimmed to the weight, motors, ESCs and a
//! battery (`benches/studies/quad_bemt.rdaa`): three legs stepped every second (635 steps),
//! through the engine and written by hand in Rust, in one process.
//!
//!     cargo bench --bench quad_mission
//!
//! The hand-written mission (below) computes what `exec::run_case` computes for this study,
//! operation for operation: per leg, `rotor.bemt_trim` (a Brent solve on the speed, each of
//! its residuals 8 Brent inflow solves) and the motor and ESC; per step, the pack's current
//! solve, the requirements (the pipeline's two, the rotor's four), the Euler update of the
//! charge clamped to its bounds; the outputs' reductions. It skips what no output or
//! requirement reads (the rotor's FM, the motor's efficiency), as hand-written code would.
//! Before timing, its outputs are checked to have the engine's bits and its first violated
//! requirement to be the engine's. The bit check does not see everything: the inflow solves
//! (tolerance 0) end on the same float whatever path Brent takes, so in this mission the
//! old inflow bracket or a missing windmill arm leave the bits unchanged (tried); they are
//! written as the module has them because they set the path, and so the work timed.
//! (Prandtl-Glauert's factor does change the bits.) Reported: the time per mission and per
//! step of each, the ratio (`common::rounds`), and the check-and-compile time of the study.
//! The trims depend on the leg only (thrust, climb speed), so they run once per leg, and
//! the steps run the battery and the requirements. The 100,000-design sweep of the same
//! file is timed by `rdaa sweep benches/studies/quad_bemt.rdaa --out s/` (README,
//! Performance).

use std::f64::consts::PI;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use common::bemt::{blade, interp, root, rows, Station};
use rdaa::check::MissionData;

mod common;

fn main() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/studies/quad_bemt.rdaa");
    let search = rdaa::loader::SearchPath::new(&[], Some(&file));
    let (world, diags) = rdaa::loader::load(&file, &search);
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let t = Instant::now();
    let (study, diags) = rdaa::check::study(&world, None);
    let check = t.elapsed().as_secs_f64();
    assert!(diags.is_empty(), "{}", rdaa::diag::render(&world.sources, &diags));
    let study = study.unwrap();
    let (p, m) = (&study.programs[0], &study.missions[0]);
    let mut slots = Vec::new();
    let r = rdaa::exec::run_case(p, m, 1.0, &mut slots);
    assert!(r.fault.is_none() && r.violation.is_none(), "the benchmark mission flies and is feasible");
    println!(
        "check: {} steps over {} legs, final state of charge {:.4}",
        r.steps,
        m.legs.len(),
        r.mission.last().copied().unwrap_or(f64::NAN)
    );

    let hand_quad = quad();
    let (hand, hand_violation) = hand_mission(&hand_quad, m);
    for (name, h) in ["rpm", "P_W", "soc_end"].iter().zip(hand) {
        let e = r.mission[p.outputs.iter().position(|o| o.name == *name).unwrap()];
        assert_eq!(e.to_bits(), h.to_bits(), "{name}: engine {e:?}, hand-written {h:?}: the two must compute the same bits");
    }
    let names: Vec<&str> = p.requires.iter().map(|q| q.name.as_str()).collect();
    assert_eq!(names, REQUIRES, "the hand-written mission checks the pipeline's requirements in its order");
    let engine_violation = r.violation.map(|v| (REQUIRES[v.require], v.leg));
    assert_eq!(engine_violation, hand_violation, "the hand-written mission's first violation is the engine's");
    println!("check: the hand-written mission gives the engine's bits (mean rpm, mean power, final state of charge)");

    let reps = 20;
    let timings = common::rounds::alternate(
        9,
        &mut [
            &mut || {
                for _ in 0..reps {
                    black_box(rdaa::exec::run_case(black_box(p), m, 1.0, &mut slots));
                }
            },
            &mut || {
                for _ in 0..reps {
                    black_box(hand_mission(black_box(&hand_quad), m));
                }
            },
        ],
    );
    let per = |k: usize| timings.best(k) / reps as f64;
    println!(
        "quadcopter, 4 x rotor.bemt_trim (8 stations, T-Motor 28 in) + motor.dc + motor.esc + battery.pack, {} rounds alternating",
        timings.rounds()
    );
    println!("  checking and compiling the study   {:8.1} ms (once)", check * 1e3);
    println!(
        "  engine, one mission ({} steps)    {:8.3} ms (best round), {:.2} us per step",
        r.steps,
        per(0) * 1e3,
        per(0) / r.steps as f64 * 1e6
    );
    println!("  hand-written Rust, one mission     {:8.3} ms (best round), {:.2} us per step", per(1) * 1e3, per(1) / r.steps as f64 * 1e6);
    println!("  engine / hand-written: {}", timings.ratio(0, 1));
}

// ---------------------------------------------------------------- the hand-written mission

const RHO: f64 = 1.225;
const R_HUB: f64 = 0.03;
const R_TIP: f64 = 0.3556;
const B: f64 = 2.0;
const G0: f64 = 9.80665;
const RPM: f64 = 2.0 * PI / 60.0;
/// The module's default speed of sound, for the section and tip Mach numbers.
const A_SOUND: f64 = 340.3;

/// The pipeline's requirements in the engine's order (`Program::requires`): the pipeline's
/// own, then `rotor.bemt_trim`'s.
const REQUIRES: [&str; 6] = ["cutoff", "c_rate", "rotors.hub_radius", "rotors.tip_radius", "rotors.tip_mach", "rotors.blade_loading"];

/// The vehicle's numbers, in SI, as `quad_bemt.rdaa` gives them.
struct Quad {
    stations: Vec<Station>,
    /// One rotor's share of the weight.
    thrust: f64,
    kv: f64,
    rm: f64,
    i0: f64,
    eta: f64,
    ocv: (Vec<f64>, Vec<f64>),
    series: f64,
    parallel: f64,
    cell_capacity: f64,
    r_cell: f64,
    v_cutoff: f64,
    c_max: f64,
}

fn quad() -> Quad {
    let ocv = rows(&root().join("data/batteries/enertech_lco/ocv.csv"));
    let col = |k: usize| ocv.iter().map(|r| r[k].parse::<f64>().unwrap()).collect::<Vec<f64>>();
    Quad {
        stations: blade(),
        thrust: 12.0 * G0 / 4.0,
        kv: 100.0 * RPM,
        rm: 0.12,
        i0: 0.6,
        eta: 0.95,
        ocv: (col(0), col(1)),
        series: 12.0,
        parallel: 10.0,
        cell_capacity: 2.28 * 3600.0,
        r_cell: 0.03,
        v_cutoff: 3.3,
        c_max: 10.0 / 3600.0,
    }
}

/// A station's section at inflow angle `phi` and rotor speed `w` (sin, cos, tan, Prandtl's
/// factor, cl, cd), as `bemt_loss`, `bemt_cl` and `bemt_cd` give them. The Reynolds number
/// the module computes is clamped to the polar's one, so it selects nothing; the Mach
/// number (`bemt_mach`) is the swirl-free section speed's (k1 = 1), as `bemt_residual`,
/// `bemt_dT` and `bemt_dQ` pass it.
struct Section {
    sin: f64,
    cos: f64,
    tan: f64,
    f: f64,
    cl: f64,
    cd: f64,
}

fn section(s: &Station, phi: f64, w: f64) -> Section {
    let (sin, cos) = (phi.sin(), phi.cos());
    let tip = 2.0 / PI * (-B / 2.0 * (R_TIP - s.r).max(0.0) / (s.r * sin)).exp().acos();
    let hub = 2.0 / PI * (-B / 2.0 * (s.r - R_HUB).max(0.0) / (R_HUB * sin)).exp().acos();
    // `bemt_cl`: Prandtl-Glauert's 1 / sqrt(1 - M^2), M held below 0.95.
    let mach = (w * s.r / cos / A_SOUND).min(0.95);
    let pg = (1.0 - mach * mach).sqrt();
    let (xs, cls, cds) = &s.polar;
    Section { sin, cos, tan: phi.tan(), f: tip * hub, cl: interp(xs, cls, s.theta - phi) / pg, cd: interp(xs, cds, s.theta - phi) }
}

impl Section {
    /// `bemt_swirl`: k1 = 1 + k'.
    fn swirl(&self, s: &Station) -> f64 {
        1.0 + B * s.c / (2.0 * PI * s.r) * self.ct() / (4.0 * self.f.max(1e-6) * self.sin * self.cos)
    }
    /// `bemt_cn`, `bemt_ct`.
    fn cn(&self) -> f64 {
        self.cl * self.cos - self.cd * self.sin
    }
    fn ct(&self) -> f64 {
        self.cl * self.sin + self.cd * self.cos
    }
}

/// `bemt_unloaded`: a station at or beyond the hub or tip radius (none of this blade's) has
/// Prandtl's factor 0 at every angle; its inflow is not solved and it carries no load.
fn unloaded(s: &Station) -> bool {
    s.r >= R_TIP || s.r <= R_HUB
}

/// `bemt_phi_hi`: the inflow bracket's far end.
fn phi_hi(s: &Station, v: f64, w: f64) -> f64 {
    (s.theta + 0.35).max((v / (w * s.r)).atan() + 0.1).min(1.5)
}

/// `bemt_momentum`: the annulus's momentum thrust over rho W^2, with Buhl's
/// turbulent-windmill thrust where the flow through the disk would slow below 0.6 V. (The
/// module computes both arms and selects; only the selected one reaches the result.)
fn momentum(s: &Station, q: &Section, v: f64, w: f64, k1: f64) -> f64 {
    let u_p = w * s.r / k1 * q.tan;
    if v > 0.0 && u_p < 0.6 * v {
        let a = 1.0 - u_p / v;
        let x = v * k1 * q.cos / (w * s.r);
        -PI * s.r * (x * x) * (8.0 / 9.0 + (4.0 * q.f - 40.0 / 9.0) * a + (50.0 / 9.0 - 4.0 * q.f) * (a * a))
    } else {
        4.0 * PI * s.r * q.f * q.sin * (q.sin - v * k1 / (w * s.r) * q.cos)
    }
}

/// `bemt_inflow`: the inflow angle at one station, climb speed `v`, rotor speed `w`
/// (`bemt_residual` = 0 m in [1e-9, `bemt_phi_hi`]).
fn inflow(s: &Station, v: f64, w: f64) -> f64 {
    if unloaded(s) {
        return (v / (w * s.r)).atan();
    }
    let residual = |phi: f64| {
        let q = section(s, phi, w);
        momentum(s, &q, v, w, q.swirl(s)) - B / 2.0 * s.c * q.cn() - 0.0
    };
    rdaa::solver::brent(residual, 1e-9, phi_hi(s, v, w), 0.0, 100).expect("an inflow angle")
}

/// `bemt_swirl_at`: the swirl factor from the inflow angle (1 at an unloaded station).
fn swirl_at(s: &Station, q: &Section) -> f64 {
    if unloaded(s) {
        1.0
    } else {
        q.swirl(s)
    }
}

/// `1 - bemt_unloaded`: the factor on an unloaded station's loads.
fn loaded(s: &Station) -> f64 {
    if unloaded(s) {
        0.0
    } else {
        1.0
    }
}

/// `bemt_dT` and `bemt_dQ`'s common factor, B rho W^2 c / 2, with the swirl factor `k1`.
fn dynamic(s: &Station, q: &Section, w: f64, k1: f64) -> f64 {
    let u = w * s.r / k1 / q.cos;
    B * 0.5 * RHO * (u * u) * s.c
}

/// `bemt_span_T` / `bemt_span_Q`: trapezoids over the stations and the two ends.
fn span(st: &[Station], y: &[f64]) -> f64 {
    let n = st.len();
    let trapz = (1..n).map(|i| 0.5 * (y[i] + y[i - 1]) * (st[i].r - st[i - 1].r)).sum::<f64>();
    trapz + 0.5 * (st[0].r - R_HUB) * y[0] + 0.5 * (R_TIP - st[n - 1].r) * y[n - 1]
}

/// One trimmed rotor: its speed and torque, and what its two leg requirements read.
struct Trim {
    omega: f64,
    torque: f64,
    ct_sigma: f64,
    m_tip: f64,
}

/// `rotor.bemt_trim`: the speed at which one rotor gives `thrust` at climb speed `v`, its
/// torque there, its blade loading and its tip Mach number.
fn trim(st: &[Station], v: f64, thrust: f64) -> Trim {
    let mut dq = vec![0.0; st.len()];
    let w_floor = 1.05 * st.iter().map(|s| v / (s.r * (s.theta - 0.02).max(0.01).tan())).fold(f64::NEG_INFINITY, f64::max);
    let residual = |w: f64| {
        let mut dt = vec![0.0; st.len()];
        for (y, s) in dt.iter_mut().zip(st) {
            // `bemt_dT_at`.
            let q = section(s, inflow(s, v, w), w);
            *y = loaded(s) * (dynamic(s, &q, w, swirl_at(s, &q)) * q.cn());
        }
        span(st, &dt) - thrust
    };
    let omega = rdaa::solver::brent(residual, (300.0 * RPM).max(w_floor), 30000.0 * RPM, 0.0, 100).expect("a trim speed");
    for (y, s) in dq.iter_mut().zip(st) {
        let q = section(s, inflow(s, v, omega), omega);
        *y = loaded(s) * (dynamic(s, &q, omega, swirl_at(s, &q)) * q.ct() * s.r);
    }
    let area = PI * (R_TIP * R_TIP);
    let chords = (1..st.len()).map(|i| 0.5 * (st[i].c + st[i - 1].c) * (st[i].r - st[i - 1].r)).sum::<f64>();
    let tip_speed = omega * R_TIP;
    Trim {
        omega,
        torque: span(st, &dq),
        ct_sigma: thrust / (RHO * area * (tip_speed * tip_speed)) / (B * chords / area),
        m_tip: tip_speed / A_SOUND,
    }
}

/// `battery.pack` at charge `q` drawing `p`: (soc, terminal voltage, current, C_use).
fn pack(b: &Quad, q: f64, p: f64) -> (f64, f64, f64, f64) {
    let soc = q / (b.parallel * b.cell_capacity);
    let v_oc = b.series * interp(&b.ocv.0, &b.ocv.1, soc);
    let r = b.series * b.r_cell / b.parallel;
    let i = rdaa::solver::brent(|i| i * (v_oc - i * r) - p, (2.0 * p / v_oc).min(0.0), v_oc / (2.0 * r), 0.0, 100).expect("a current");
    let c_rate = i / (b.parallel * b.cell_capacity);
    (soc, v_oc - i * r, i, c_rate / b.c_max)
}

/// The mission's outputs (mean rpm, mean electric power, last state of charge, SI) and its
/// first violated requirement (its name and leg), as `exec::run_case` computes them: legs'
/// trims once per leg, the pack every step, Euler on the charge clamped to [0, capacity].
/// The requirements in the engine's order (the pipeline's two, then the rotors' four), as
/// `exec`'s watch checks them: all at the mission's first step, the per-leg and per-step
/// ones at a leg's first step, the per-step ones at every other step and once more on the
/// final charge.
fn hand_mission(b: &Quad, m: &MissionData) -> ([f64; 3], Option<(&'static str, usize)>) {
    let capacity = b.parallel * b.cell_capacity;
    let v_min = b.series * b.v_cutoff;
    let st = &b.stations;
    // `rotor.bemt_trim`'s hub_radius and tip_radius: constants, checked at the first step.
    let radii = [("rotors.hub_radius", R_HUB <= st[0].r), ("rotors.tip_radius", R_TIP >= st[st.len() - 1].r)];
    let mut q = capacity;
    let (mut rpm_sum, mut p_sum, mut n, mut soc_last) = (0.0, 0.0, 0u64, f64::NAN);
    let mut violated = None;
    let check = |list: &[(&'static str, bool)], leg: usize, violated: &mut Option<(&'static str, usize)>| {
        // The first requirement that does not hold (NaN fails).
        if violated.is_none() {
            *violated = list.iter().find(|(_, holds)| !holds).map(|(name, _)| (*name, leg));
        }
    };
    let steps_list = |v: f64, c_use: f64| [("cutoff", v >= v_min), ("c_rate", c_use <= 1.0)];
    let mut p = 0.0;
    for (li, leg) in m.legs.iter().enumerate() {
        let rotor = trim(st, leg.vrate, b.thrust);
        let legs_list = [("rotors.tip_mach", rotor.m_tip <= 0.7), ("rotors.blade_loading", rotor.ct_sigma <= 0.15)];
        // motor.dc and motor.esc: leg quantities.
        let i_motor = rotor.torque / (1.0 / b.kv) + b.i0;
        let v_motor = rotor.omega / b.kv + i_motor * b.rm;
        p = 4.0 * ((v_motor + i_motor * 0.0) * i_motor / b.eta);
        let (steps, last_h) = rdaa::exec::steps_of(leg.duration, 1.0);
        for k in 0..steps {
            let h = if k + 1 == steps { last_h } else { 1.0 };
            let (soc, v, i, c_use) = pack(b, q, p);
            match (li, k) {
                (0, 0) => check(&[&steps_list(v, c_use)[..], &radii, &legs_list].concat(), li, &mut violated),
                (_, 0) => check(&[&steps_list(v, c_use)[..], &legs_list].concat(), li, &mut violated),
                _ => check(&steps_list(v, c_use), li, &mut violated),
            }
            rpm_sum += rotor.omega;
            p_sum += p;
            n += 1;
            soc_last = soc;
            q += -(i * h);
            q = if q < 0.0 {
                0.0
            } else if q > capacity {
                capacity
            } else {
                q
            };
        }
    }
    let (_, v, _, c_use) = pack(b, q, p);
    check(&steps_list(v, c_use), m.legs.len() - 1, &mut violated);
    ([rpm_sum / n as f64, p_sum / n as f64, soc_last], violated)
}
