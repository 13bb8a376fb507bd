//! The native engine against the interpreter, bit for bit: random register programs (every
//! op, the fused register forms, solves with bodies, nested solves, interpolations, the
//! atmosphere) run scalar and in lanes through both, and every study and a sweep through the
//! binary with `--engine interp` and `--engine native`.
#![cfg(feature = "native")]

use std::sync::Arc;

use proptest::prelude::*;
use rdaa::atmosphere::Atmosphere;
use rdaa::vm::{self, Bin, Code, Engine, Interp, Lane, Method, Op, Solve, Tables, Un, LANES};

const UN: &[Un] = &[
    Un::Neg,
    Un::Abs,
    Un::Sqrt,
    Un::Cbrt,
    Un::Sin,
    Un::Cos,
    Un::Tan,
    Un::Asin,
    Un::Acos,
    Un::Atan,
    Un::Exp,
    Un::Ln,
    Un::Log10,
    Un::Floor,
    Un::Ceil,
    Un::Round,
    Un::Sign,
    Un::Sind,
    Un::Cosd,
    Un::Tand,
    Un::Atand,
    Un::Sinh,
    Un::Cosh,
    Un::Tanh,
    Un::Not,
    Un::IsNan,
];
const BIN: &[Bin] = &[
    Bin::Add,
    Bin::Sub,
    Bin::Mul,
    Bin::Div,
    Bin::Pow,
    Bin::Min,
    Bin::Max,
    Bin::Atan2,
    Bin::Hypot,
    Bin::Lt,
    Bin::Le,
    Bin::Gt,
    Bin::Ge,
    Bin::Eq,
    Bin::Ne,
    Bin::And,
    Bin::Or,
];

/// Inputs that find the corners: signed zeros, NaN, infinities, integers, halves (rounding),
/// multiples of 90 (degree trig), and ordinary values.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(2.0),
        Just(0.5),
        Just(-2.5),
        Just(90.0),
        Just(1.0),
        -1e3..1e3f64,
        -2.0..2.0f64,
    ]
}

/// One op of a single-assignment program: it writes slot `dst` and reads earlier slots
/// (chosen by the fractions, so any prefix is valid).
#[derive(Clone, Debug)]
enum Gen {
    Un(usize, f64),
    Bin(usize, f64, f64),
    Select(f64, f64, f64),
    Atmo(u16, f64),
    Interp(f64, Option<f64>),
    /// A solve for `x` in [lo, hi] of `x * x * a - b` (or by Newton), with a body of extra ops.
    Solve {
        newton: bool,
        a: f64,
        b: f64,
        extra: Vec<(usize, f64, f64)>,
        nested: bool,
    },
}

fn gen_op() -> impl Strategy<Value = Gen> {
    let f = 0.0..1.0f64;
    prop_oneof![
        4 => (0..UN.len(), f.clone()).prop_map(|(k, a)| Gen::Un(k, a)),
        8 => (0..BIN.len(), f.clone(), f.clone()).prop_map(|(k, a, b)| Gen::Bin(k, a, b)),
        2 => (f.clone(), f.clone(), f.clone()).prop_map(|(c, t, e)| Gen::Select(c, t, e)),
        1 => (0..6u16, f.clone()).prop_map(|(q, h)| Gen::Atmo(q, h)),
        1 => (f.clone(), proptest::option::of(f.clone())).prop_map(|(x, y)| Gen::Interp(x, y)),
        1 => (any::<bool>(), f.clone(), f.clone(), proptest::collection::vec((0..BIN.len(), f.clone(), f.clone()), 0..4), any::<bool>())
            .prop_map(|(newton, a, b, extra, nested)| Gen::Solve { newton, a, b, extra, nested }),
    ]
}

/// Builds the ops and tables of a generated program over `inputs` input slots.
struct Builder {
    next: u32,
    tables: Tables,
    /// The slots code outside solve bodies may read: inputs and the results of earlier ops.
    /// A body's temporaries are not among them (the checker never reads them outside the
    /// body: they depend on the unknown), and native code keeps them in registers.
    visible: Vec<u32>,
}

impl Builder {
    fn fresh(&mut self) -> u32 {
        self.next += 1;
        self.next - 1
    }
    fn pick(&self, f: f64) -> u32 {
        let n = self.visible.len();
        self.visible[((f * n as f64) as usize).min(n - 1)]
    }

    fn solve(&mut self, ops: &mut Vec<Op>, newton: bool, (a, b): (u32, u32), extra: &[(usize, f64, f64)], nested: bool) {
        let unknown = self.fresh();
        let mut body = Vec::new();
        let x2 = self.fresh();
        body.push(Op::Mul(x2, unknown, unknown));
        let ax2 = self.fresh();
        body.push(Op::Mul(ax2, x2, a));
        let mut last = ax2;
        for &(k, p, q) in extra {
            // Extra work that reads the unknown and the outer values: its result is added
            // times zero, so the residual keeps its root (unless it is NaN or infinite).
            let d = self.fresh();
            let (p, q) = (if p < 0.5 { unknown } else { self.pick(p) }, self.pick(q));
            body.push(Op::bin(BIN[k], d, p, q));
            let zero = self.fresh();
            body.push(Op::Bin(Bin::Mul, zero, d, 1));
            let sum = self.fresh();
            body.push(Op::Add(sum, last, zero));
            last = sum;
        }
        if nested && self.tables.solves.len() < 4 {
            // A solve inside the body, of another equation in the same unknown.
            let inner = self.fresh();
            self.solve(&mut body, false, (unknown, b), &[], false);
            let r = body.last().unwrap().dst();
            body.push(Op::Add(inner, last, r));
            let z = self.fresh();
            body.push(Op::Sub(z, inner, r));
            last = z;
        }
        let residual = self.fresh();
        body.push(Op::Sub(residual, last, b));
        let (lo, hi, tol) = (1, 3, None);
        let method = if newton {
            let deriv = self.fresh();
            body.push(Op::Add(deriv, ax2, ax2));
            Method::Newton { guess: hi, deriv }
        } else {
            Method::Bracket { lo, hi }
        };
        let (dst, status, info) = (self.fresh(), self.fresh(), [self.fresh(), self.fresh()]);
        // What the body reads from outside (the extra ops pick outer slots too): the
        // interpreter's scheduler and native liveness both rely on this list.
        let written: std::collections::HashSet<u32> = body.iter().flat_map(|op| vm::writes(op, &self.tables)).collect();
        let mut inputs: Vec<u32> =
            body.iter().flat_map(|op| vm::reads(op, &self.tables)).filter(|r| *r != unknown && !written.contains(r)).collect();
        inputs.sort_unstable();
        inputs.dedup();
        let sv = Solve { method, unknown, residual, tol, max_iter: 60, dst, status, info, body: body.clone(), lane_body: body, inputs };
        self.tables.solves.push(sv);
        ops.push(Op::Solve(self.tables.solves.len() as u32 - 1, dst));
    }

    fn program(gens: &[Gen], inputs: u32) -> (Vec<Op>, Tables, u32) {
        let mut b = Builder { next: inputs, tables: Tables::default(), visible: (0..inputs).collect() };
        let mut ops = Vec::new();
        for g in gens {
            let first = ops.len();
            match g {
                Gen::Un(k, a) => {
                    let a = b.pick(*a);
                    let d = b.fresh();
                    ops.push(Op::Un(UN[*k], d, a));
                }
                Gen::Bin(k, x, y) => {
                    let (x, y) = (b.pick(*x), b.pick(*y));
                    let d = b.fresh();
                    ops.push(Op::bin(BIN[*k], d, x, y));
                }
                Gen::Select(c, t, e) => {
                    let (c, t, e) = (b.pick(*c), b.pick(*t), b.pick(*e));
                    // A comparison before the select, so fusion can make a CmpSelect of it.
                    let m = b.fresh();
                    ops.push(Op::Bin(Bin::Lt, m, c, t));
                    let d = b.fresh();
                    ops.push(Op::Select(d, m, t, e));
                    let d2 = b.fresh();
                    ops.push(Op::Select(d2, c, d, e));
                }
                Gen::Atmo(q, h) => {
                    let h = b.pick(*h);
                    // Altitudes: scale an input into the table's range most of the time.
                    let k = b.fresh();
                    ops.push(Op::Mul(k, h, 2));
                    let d = b.fresh();
                    ops.push(Op::Atmo(d, 0, *q, k));
                }
                Gen::Interp(x, y) => {
                    let (x, y) = (b.pick(*x), y.map(|y| b.pick(y)));
                    let (status, info, d) = (b.fresh(), b.fresh(), b.fresh());
                    let (xs, ys) = (vec![-1e3, -1.0, 0.0, 0.5, 2.0, 1e3], y.map_or_else(Vec::new, |_| vec![-5.0, 0.0, 5.0]));
                    let n = xs.len() * ys.len().max(1);
                    let z: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() * 3.0).collect();
                    // Every table has the same x axis, shared as the checker shares one table's
                    // axis: the native engine then reuses a search at the same point.
                    let xs = b.tables.interps.first().map_or_else(|| xs.into(), |i| Arc::clone(&i.xs));
                    b.tables.interps.push(Interp { xs, ys: ys.into(), z: z.into(), x, y, status, info });
                    ops.push(Op::Interp(b.tables.interps.len() as u32 - 1, d));
                }
                Gen::Solve { newton, a, b: rhs, extra, nested } => {
                    let (a, rhs) = (b.pick(*a), b.pick(*rhs));
                    b.solve(&mut ops, *newton, (a, rhs), extra, *nested);
                }
            }
            let written: Vec<u32> = ops[first..].iter().flat_map(|op| vm::writes(op, &b.tables)).collect();
            b.visible.extend(written);
        }
        let n = b.next;
        (ops, b.tables, n)
    }
}

fn atmospheres() -> Vec<Atmosphere> {
    vec![Atmosphere::Isa1976]
}

/// Equal bits, or both NaN (IEEE leaves NaN payloads open, and either engine may commute).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// The temporaries of solve bodies: results of a body's plain ops that only the body reads
/// (the root finder reads the residual and Newton's derivative, the code after the solve its
/// result). The interpreter leaves their last values in the slots; native code keeps them in
/// registers, so they are not compared.
fn body_temporaries(t: &Tables) -> std::collections::HashSet<usize> {
    let mut hidden = std::collections::HashSet::new();
    for sv in &t.solves {
        let deriv = match sv.method {
            Method::Newton { deriv, .. } => Some(deriv),
            Method::Bracket { .. } => None,
        };
        for op in sv.body.iter().chain(&sv.lane_body) {
            if !matches!(op, Op::Solve(..) | Op::Interp(..)) {
                hidden.extend(vm::writes(op, t).into_iter().filter(|&w| w != sv.residual && Some(w) != deriv).map(|w| w as usize));
            }
        }
    }
    hidden
}

fn check_scalar(code: &Code, init: &[f64]) -> Result<(), TestCaseError> {
    let atm = atmospheres();
    let hidden = body_temporaries(code.tables());
    let (mut a, mut b) = (init.to_vec(), init.to_vec());
    code.run_with(Engine::Interp, &mut a, &atm);
    code.run_with(Engine::Native, &mut b, &atm);
    for (i, (x, y)) in a.iter().zip(&b).enumerate().filter(|(i, _)| !hidden.contains(i)) {
        prop_assert!(same(*x, *y), "slot {i}: interpreter {x:e} ({:#x}), native {y:e} ({:#x})", x.to_bits(), y.to_bits());
    }
    Ok(())
}

fn check_lanes(code: &Code, init: &[Lane]) -> Result<(), TestCaseError> {
    let atm = atmospheres();
    let hidden = body_temporaries(code.tables());
    let (mut a, mut b) = (init.to_vec(), init.to_vec());
    code.run_lanes_with(Engine::Interp, &mut a, &atm);
    code.run_lanes_with(Engine::Native, &mut b, &atm);
    for (i, (x, y)) in a.iter().zip(&b).enumerate().filter(|(i, _)| !hidden.contains(i)) {
        for l in 0..LANES {
            prop_assert!(same(x[l], y[l]), "slot {i} lane {l}: interpreter {:e}, native {:e}", x[l], y[l]);
        }
    }
    Ok(())
}

const INPUTS: u32 = 6;

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Unfused code, as lanes run it, and the fused code of the scalar engine (register forms,
    /// compare-selects, paired products), from the same program.
    #[test]
    fn random_programs_compute_the_same_bits(
        gens in proptest::collection::vec(gen_op(), 1..40),
        vals in proptest::collection::vec(value(), (INPUTS as usize) * LANES),
    ) {
        let (ops, mut tables, n) = Builder::program(&gens, INPUTS);
        for sv in &mut tables.solves {
            let t = sv.clone();
            sv.body = t.lane_body.clone();
        }
        let t = Arc::new(tables.clone());
        let plain = Code::with_tables(ops.clone(), Arc::clone(&t));
        let mut fused_tables = tables;
        let snapshot = fused_tables.clone();
        for sv in &mut fused_tables.solves {
            sv.fuse_body(&snapshot);
        }
        let fused = vm::fuse(ops, &Arc::new(fused_tables), &|_| 0);
        let mut init = vec![f64::NAN; n as usize + 1];
        init[..INPUTS as usize].copy_from_slice(&vals[..INPUTS as usize]);
        // Slots 1 and 3 bound the solves: give them a bracket most of the time.
        init[1] = 0.0;
        init[3] = 10.0;
        check_scalar(&plain, &init)?;
        check_scalar(&fused, &init)?;
        let mut lanes = vec![[f64::NAN; LANES]; n as usize + 1];
        for l in 0..LANES {
            for i in 0..INPUTS as usize {
                lanes[i][l] = vals[l * INPUTS as usize + i];
            }
            lanes[1][l] = 0.0;
            lanes[3][l] = 10.0;
        }
        check_lanes(&plain, &lanes)?;
        check_lanes(&fused, &lanes)?;
    }

    /// A step loop compiled whole (`rdaa::steps`: step code, stops, reductions, Euler update,
    /// bounds) against its reference over the interpreter: the same steps taken, the same
    /// bits in every slot and accumulator, scalar and in lanes.
    #[test]
    fn step_loops_take_the_same_steps_with_the_same_bits(
        gens in proptest::collection::vec(gen_op(), 1..30),
        vals in proptest::collection::vec(value(), (INPUTS as usize) * LANES),
        accs in proptest::collection::vec(value(), 20 * LANES),
        g in gen_steps(),
    ) {
        let (ops, tables, n) = Builder::program(&gens, INPUTS);
        let visible: Vec<u32> = (0..n).filter(|s| !body_temporaries(&tables).contains(&(*s as usize))).collect();
        let spec = step_spec(&g, &visible);
        let hidden = body_temporaries(&tables);
        let code = Code::with_tables(ops, Arc::new(tables));
        let atm = atmospheres();
        let mut init = vec![f64::NAN; n as usize + 1];
        init[..INPUTS as usize].copy_from_slice(&vals[..INPUTS as usize]);
        (init[1], init[3]) = (0.0, 10.0);
        let acc0: Vec<f64> = accs[..4 * spec.every.len()].to_vec();
        let (mut a, mut b, mut acc_a, mut acc_b) = (init.clone(), init.clone(), acc0.clone(), acc0);
        let ta = spec.run_reference(&code, &mut a, &mut acc_a, g.n, g.h, &atm);
        let tb = spec.run(&code, &mut b, &mut acc_b, g.n, g.h, &atm).expect("a compiled loop");
        prop_assert_eq!(ta, tb);
        for (i, (x, y)) in a.iter().zip(&b).enumerate().filter(|(i, _)| !hidden.contains(i)) {
            prop_assert!(same(*x, *y), "slot {i}: reference {x:e}, native {y:e}");
        }
        for (i, (x, y)) in acc_a.iter().zip(&acc_b).enumerate() {
            prop_assert!(same(*x, *y), "accumulator {i}: reference {x:e}, native {y:e}");
        }
        let mut lanes = vec![[f64::NAN; LANES]; n as usize + 1];
        for l in 0..LANES {
            for i in 0..INPUTS as usize {
                lanes[i][l] = vals[l * INPUTS as usize + i];
            }
            (lanes[1][l], lanes[3][l]) = (0.0, 10.0);
        }
        let acc0: Vec<Lane> = (0..4 * spec.every.len()).map(|j| std::array::from_fn(|l| accs[j * LANES + l])).collect();
        let (mut a, mut b, mut acc_a, mut acc_b) = (lanes.clone(), lanes, acc0.clone(), acc0);
        let ta = spec.run_reference_lanes(&code, &mut a, &mut acc_a, g.n, g.h, &atm);
        let tb = spec.run_lanes(&code, &mut b, &mut acc_b, g.n, g.h, &atm).expect("a compiled loop");
        prop_assert_eq!(ta, tb);
        for (i, (x, y)) in a.iter().zip(&b).enumerate().filter(|(i, _)| !hidden.contains(i)) {
            for l in 0..LANES {
                prop_assert!(same(x[l], y[l]), "slot {i} lane {l}: reference {:e}, native {:e}", x[l], y[l]);
            }
        }
        for (i, (x, y)) in acc_a.iter().zip(&acc_b).enumerate() {
            for l in 0..LANES {
                prop_assert!(same(x[l], y[l]), "accumulator {i} lane {l}: reference {:e}, native {:e}", x[l], y[l]);
            }
        }
    }

    /// Code told which slots are read outside it (`Code::keeping`, as the pipeline tells its
    /// lists): native code may keep the others in registers only, and every kept slot must
    /// still have the interpreter's bits.
    #[test]
    fn kept_slots_have_the_same_bits_when_the_rest_stay_in_registers(
        gens in proptest::collection::vec(gen_op(), 1..40),
        vals in proptest::collection::vec(value(), (INPUTS as usize) * LANES),
        keep_one_in in 1u32..5,
        seed in 0u32..1000,
    ) {
        let (ops, tables, n) = Builder::program(&gens, INPUTS);
        let keep: std::collections::HashSet<u32> = (0..n).filter(|i| (i * 7919 + seed) % keep_one_in == 0).collect();
        let t = Arc::new(tables);
        let code = Code::with_tables(ops.clone(), Arc::clone(&t)).keeping(keep.clone());
        let fused = vm::fuse(ops.clone(), &t, &|s| usize::from(keep.contains(&s))).keeping(keep.clone());
        // The slots helpers write (results, status and info of solves and interpolations) are
        // always in memory; every other slot only if kept, solve bodies' temporaries never.
        let hidden = body_temporaries(&t);
        let shown: std::collections::HashSet<u32> = keep
            .iter()
            .copied()
            .chain(ops.iter().filter(|op| matches!(op, Op::Solve(..) | Op::Interp(..))).flat_map(|op| vm::writes(op, &t)))
            .filter(|s| !hidden.contains(&(*s as usize)))
            .collect();
        let atm = atmospheres();
        let mut init = vec![f64::NAN; n as usize + 1];
        init[..INPUTS as usize].copy_from_slice(&vals[..INPUTS as usize]);
        (init[1], init[3]) = (0.0, 10.0);
        for c in [&code, &fused] {
            let (mut a, mut b) = (init.clone(), init.clone());
            c.run_with(Engine::Interp, &mut a, &atm);
            c.run_with(Engine::Native, &mut b, &atm);
            for &i in &shown {
                let (x, y) = (a[i as usize], b[i as usize]);
                prop_assert!(same(x, y), "kept slot {i}: interpreter {x:e}, native {y:e}");
            }
        }
        let mut lanes = vec![[f64::NAN; LANES]; n as usize + 1];
        for l in 0..LANES {
            for i in 0..INPUTS as usize {
                lanes[i][l] = vals[l * INPUTS as usize + i];
            }
            (lanes[1][l], lanes[3][l]) = (0.0, 10.0);
        }
        let (mut a, mut b) = (lanes.clone(), lanes);
        code.run_lanes_with(Engine::Interp, &mut a, &atm);
        code.run_lanes_with(Engine::Native, &mut b, &atm);
        for &i in &shown {
            for l in 0..LANES {
                prop_assert!(same(a[i as usize][l], b[i as usize][l]), "kept slot {i} lane {l}");
            }
        }
    }
}

/// A random step loop: which inputs are states and which slots are their rates, bounds,
/// reduced values and stops (fractions, picked among the program's visible slots).
#[derive(Clone, Debug)]
struct GenSteps {
    rates: Vec<(f64, bool)>,
    bounds: Vec<(f64, f64)>,
    every: Vec<(f64, usize)>,
    zero: Vec<f64>,
    positive: Vec<f64>,
    n: u64,
    h: f64,
}

fn gen_steps() -> impl Strategy<Value = GenSteps> {
    let f = || 0.0..1.0f64;
    (
        proptest::collection::vec((f(), any::<bool>()), 0..3),
        proptest::collection::vec((f(), f()), 0..2),
        proptest::collection::vec((f(), 0..5usize), 0..5),
        proptest::collection::vec(f(), 0..2),
        proptest::collection::vec(f(), 0..2),
        0..12u64,
        prop_oneof![Just(1.0), Just(0.25), Just(0.1), Just(-0.5)],
    )
        .prop_map(|(rates, bounds, every, zero, positive, n, h)| GenSteps { rates, bounds, every, zero, positive, n, h })
}

/// States are inputs 0, 2, 4 (the program reads them and never writes them; 1 and 3
/// bound its solves).
const STATES: [u32; 3] = [0, 2, 4];

fn step_spec(g: &GenSteps, visible: &[u32]) -> rdaa::steps::StepSpec {
    use rdaa::steps::Fold;
    let pick = |f: f64| visible[((f * visible.len() as f64) as usize).min(visible.len() - 1)];
    const FOLDS: [Fold; 5] = [Fold::Sum, Fold::Integral, Fold::Last, Fold::Min, Fold::Max];
    rdaa::steps::StepSpec {
        rates: g.rates.iter().enumerate().map(|(i, &(r, neg))| (STATES[i], pick(r), neg)).collect(),
        bounded: g.bounds.iter().enumerate().map(|(i, &(lo, hi))| (STATES[2 - i], pick(lo), pick(hi))).collect(),
        every: g.every.iter().map(|&(s, k)| (pick(s), FOLDS[k])).collect(),
        stop_if_zero: g.zero.iter().map(|&s| pick(s)).collect(),
        stop_if_positive: g.positive.iter().map(|&s| pick(s)).collect(),
    }
}

/// A list longer than one compiled chunk: the register form at the chunk's start reads the
/// slot the chunk before wrote.
#[test]
fn long_lists_run_in_chunks_with_the_same_bits() {
    let n = rdaa::native::CHUNK + 17;
    let (mut ops, mut last) = (vec![Op::Add(2, 0, 1)], 2);
    for _ in 0..n as u32 {
        // x * 0.5 + 0.75, which stays finite (it tends to 1.5).
        ops.push(Op::Mul(last + 1, last, 1));
        ops.push(Op::Add(last + 2, last + 1, 0));
        last += 2;
    }
    // An interpolation and an atmosphere call across the first chunk boundary, read by the
    // ops after them: helpers write memory that the next function reads.
    let k = rdaa::native::CHUNK - 1;
    let (status, info, interp, alt) = (last + 1, last + 2, last + 3, last + 4);
    ops.insert(k, Op::Interp(0, interp));
    ops.insert(k + 1, Op::Atmo(alt, 0, 2, interp));
    ops.push(Op::Add(last + 5, alt, last));
    last += 5;
    let tables = Tables {
        solves: Vec::new(),
        interps: vec![Interp {
            xs: vec![0.0, 1.0, 2.0].into(),
            ys: Vec::new().into(),
            z: vec![0.0, 500.0, 900.0].into(),
            x: 1,
            y: None,
            status,
            info,
        }],
    };
    let t = Arc::new(tables);
    let lane_code = Code::with_tables(ops.clone(), Arc::clone(&t));
    let code = vm::fuse(ops, &t, &|_| 0);
    assert!(code.len() > rdaa::native::CHUNK * 2, "more than two chunks");
    assert!(code.ops().iter().any(|op| matches!(op, Op::AddR(..))), "fusion made register forms");
    let mut init = vec![0.0; last as usize + 1];
    (init[0], init[1]) = (0.75, 0.5);
    let n = last as usize - 2;
    let atm = atmospheres();
    let (mut a, mut b) = (init.clone(), init.clone());
    code.run_with(Engine::Interp, &mut a, &atm);
    code.run_with(Engine::Native, &mut b, &atm);
    assert_eq!(a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), b.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
    assert!(a[n + 2].is_finite() && a[n + 2] != 0.0);
    assert!(a[last as usize].is_finite());
    let lanes: Vec<Lane> = init.iter().map(|&x| [x; LANES]).collect();
    let (mut a, mut b) = (lanes.clone(), lanes);
    lane_code.run_lanes_with(Engine::Interp, &mut a, &atm);
    lane_code.run_lanes_with(Engine::Native, &mut b, &atm);
    assert!(a.iter().zip(&b).all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())), "lanes differ");
}

/// `k` states (slots 0..k), each with the rate `-0.25 * the next state` (slots k..2k, so every
/// rate reads another state), every fifth one bounded to [-1, 1], the rates reduced in turn
/// by each fold: the step code, its spec and the first values of the slots.
fn chained_states(k: u32) -> (Code, rdaa::steps::StepSpec, Vec<f64>) {
    use rdaa::steps::{Fold, StepSpec};
    let (c, lo, hi) = (2 * k, 2 * k + 1, 2 * k + 2);
    let ops: Vec<Op> = (0..k).map(|i| Op::Mul(k + i, (i + 1) % k, c)).collect();
    const FOLDS: [Fold; 5] = [Fold::Sum, Fold::Integral, Fold::Last, Fold::Min, Fold::Max];
    let spec = StepSpec {
        rates: (0..k).map(|i| (i, k + i, i % 3 == 0)).collect(),
        bounded: (0..k).filter(|i| i % 5 == 0).map(|i| (i, lo, hi)).collect(),
        every: (0..k).map(|i| (k + i, FOLDS[i as usize % 5])).collect(),
        ..StepSpec::default()
    };
    let mut init: Vec<f64> = (0..k).map(|i| 0.9 - 0.05 * i as f64).collect();
    init.extend(std::iter::repeat_n(0.0, k as usize));
    init.extend([-0.25, -1.0, 1.0]);
    (Code::with_tables(ops, Arc::new(Tables::default())), spec, init)
}

/// More states than a compiled loop carries from step to step in registers: the others are
/// read back from their slots at each step, with the bits of the reference, scalar and in
/// lanes (the proptest above has at most three states).
#[test]
fn step_loops_over_many_states_have_the_reference_bits() {
    let (code, spec, init) = chained_states(40);
    let atm = atmospheres();
    let acc0 = vec![0.5; 4 * spec.every.len()];
    let (mut a, mut b, mut acc_a, mut acc_b) = (init.clone(), init.clone(), acc0.clone(), acc0);
    let ta = spec.run_reference(&code, &mut a, &mut acc_a, 25, 0.1, &atm);
    let tb = spec.run(&code, &mut b, &mut acc_b, 25, 0.1, &atm).expect("a compiled loop");
    assert_eq!(ta, tb);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b), "slots");
    assert_eq!(bits(&acc_a), bits(&acc_b), "accumulators");
    assert_ne!(a[..40], init[..40], "the states moved");
    let lanes: Vec<Lane> = init.iter().map(|&x| std::array::from_fn(|l| x * (1.0 + 0.1 * l as f64))).collect();
    let acc0 = vec![[0.5; LANES]; 4 * spec.every.len()];
    let (mut a, mut b, mut acc_a, mut acc_b) = (lanes.clone(), lanes, acc0.clone(), acc0);
    let ta = spec.run_reference_lanes(&code, &mut a, &mut acc_a, 25, 0.1, &atm);
    let tb = spec.run_lanes(&code, &mut b, &mut acc_b, 25, 0.1, &atm).expect("a compiled loop");
    assert_eq!(ta, tb);
    assert!(a.iter().zip(&b).all(|(x, y)| bits(x) == bits(y)), "lane slots differ");
    assert!(acc_a.iter().zip(&acc_b).all(|(x, y)| bits(x) == bits(y)), "lane accumulators differ");
}

/// The update and the reductions go into the loop's function with the step code, so a loop
/// whose work is more than one function holds is not compiled: the caller takes its steps
/// (a loop over 10,000 states took 50 s to compile, most of it in register allocation).
#[test]
fn step_loops_larger_than_a_function_are_left_to_the_caller() {
    let (code, spec, mut init) = chained_states(rdaa::native::CHUNK as u32 / 2 + 1);
    let mut acc = vec![0.0; 4 * spec.every.len()];
    assert_eq!(spec.run(&code, &mut init, &mut acc, 3, 0.1, &atmospheres()), None);
    let mut lanes: Vec<Lane> = init.iter().map(|&x| [x; LANES]).collect();
    let mut acc = vec![[0.0; LANES]; 4 * spec.every.len()];
    assert_eq!(spec.run_lanes(&code, &mut lanes, &mut acc, 3, 0.1, &atmospheres()), None);
}

fn rdaa(args: &[&str]) -> std::process::Output {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rdaa")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap();
    assert!(out.status.success(), "rdaa {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

fn files(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    v.sort();
    v
}

/// Every bundled study with a `run`, through the binary on both engines: the same bytes.
#[test]
fn every_study_writes_the_same_bytes_on_both_engines() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    for name in ["thesis", "uav_challenge", "uav_challenge_electric", "quadcopter", "hexacopter", "helicopter", "sizing", "hover_energy"] {
        let study = root.join("studies").join(format!("{name}.rdaa"));
        let mut outs = Vec::new();
        for engine in ["interp", "native"] {
            let out = tmp.path().join(format!("{name}-{engine}"));
            rdaa(&["run", study.to_str().unwrap(), "--engine", engine, "--out", out.to_str().unwrap(), "-q"]);
            outs.push(files(&out));
        }
        assert!(!outs[0].is_empty(), "{name}: no tables written");
        assert!(outs[0] == outs[1], "{name}: the engines wrote different tables");
    }
}

/// A thesis sweep slice (lanes, six missions) and an optimizer run: the same bytes.
#[test]
fn sweeps_and_the_optimizer_write_the_same_bytes_on_both_engines() {
    let tmp = tempfile::tempdir().unwrap();
    let mut points = Vec::new();
    for engine in ["interp", "native"] {
        let out = tmp.path().join(format!("sweep-{engine}"));
        rdaa(&["sweep", "studies/thesis_sweep.rdaa", "--limit", "40", "--engine", engine, "--out", out.to_str().unwrap(), "-q"]);
        points.push(std::fs::read(out.join("points.csv")).unwrap());
        let opt = tmp.path().join(format!("opt-{engine}"));
        rdaa(&["optimize", "studies/uav_challenge.rdaa", "--max-evals", "300", "--engine", engine, "--out", opt.to_str().unwrap(), "-q"]);
        points.push(std::fs::read(opt.join("trace.csv")).unwrap());
    }
    assert!(points[0].len() > 1000);
    assert!(points[0] == points[2], "points.csv differs between engines");
    assert!(points[1] == points[3], "the optimizer's trace differs between engines");
}

/// What one engine made of a fixture: the exit code, what it printed (the output folder's
/// name and the timing taken out) and the files it wrote.
type Made = (Option<i32>, String, String, Vec<(String, Vec<u8>)>);

fn made_by(engine: &str, args: &[&str], out: &std::path::Path) -> Made {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rdaa"))
        .args(["--engine", engine])
        .args(args)
        .args(["--out", out.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let text = |b: &[u8]| -> String {
        String::from_utf8_lossy(b)
            .replace(out.to_str().unwrap(), "OUT")
            .lines()
            .filter(|l| !l.contains(" evaluated in "))
            .collect::<Vec<_>>()
            .join("\n")
    };
    (o.status.code(), text(&o.stdout), text(&o.stderr), if out.is_dir() { files(out) } else { Vec::new() })
}

/// The edge cases of the compiled step loops (`tests/fixtures/engines/`: NaN in every
/// reduction, bounds, rates that are states, short last steps, requirements and faults in the
/// middle of legs, event legs around plain ones, lanes that part): `rdaa run` and
/// `rdaa sweep` write and print the same bytes on both engines, and say what each fixture's
/// `// says:` lines expect.
#[test]
fn step_loop_fixtures_write_the_same_bytes_on_both_engines() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/engines");
    let mut fixtures: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    fixtures.sort();
    assert!(fixtures.len() >= 4);
    let tmp = tempfile::tempdir().unwrap();
    for f in &fixtures {
        let text = std::fs::read_to_string(f).unwrap();
        let name = f.file_stem().unwrap().to_string_lossy().into_owned();
        let path = format!("tests/fixtures/engines/{name}.rdaa");
        let mut commands = vec!["run"];
        if text.lines().any(|l| l.starts_with("sweep ")) {
            commands.push("sweep");
        }
        for cmd in commands {
            let out = |engine: &str| tmp.path().join(format!("{name}-{cmd}-{engine}"));
            let interp = made_by("interp", &[cmd, &path], &out("interp"));
            let native = made_by("native", &[cmd, &path], &out("native"));
            assert!(!native.3.is_empty(), "{name}: rdaa {cmd} wrote nothing: {}", native.2);
            assert_eq!(interp, native, "{name}: rdaa {cmd} differs between the engines");
            if cmd == "run" {
                for says in text.lines().filter_map(|l| l.strip_prefix("// says: ")) {
                    assert!(native.1.contains(says) || native.2.contains(says), "{name}: no `{says}` in\n{}\n{}", native.1, native.2);
                }
            }
        }
    }
}
