//! A step loop as one compiled function (`crate::steps`): the step code, the stops, the
//! reductions and the Euler update with the bounds, repeated. The states (the first
//! [`CARRIED`] of them) are parameters of the loop's head block, so each step reads them from
//! registers; they are stored too, every step, because helpers (and the caller, when the loop
//! stops) read them from the slots, and so do the steps for the states not carried.

use std::collections::HashSet;

use cranelift_codegen::ir::condcodes::{FloatCC, IntCC};
use cranelift_codegen::ir::{types, BlockArg, InstBuilder, MemFlags, Value};
use cranelift_module::FuncId;

use super::emit::{Emitter, Unit, Val};
use super::{liveness, Shape, CHUNK};
use crate::steps::{Fold, StepSpec, ACC_LAST, ACC_MAX, ACC_MIN, ACC_SUM, ACC_WIDTH};
use crate::vm::{self, Op, Tables};

/// The most states carried from step to step as parameters of the loop's head. Register
/// allocation takes time that grows faster than the number of values live around the loop:
/// 10,000 carried states took 50 s to compile, for a loop that ran 10 steps.
const CARRIED: usize = 16;

impl Unit<'_> {
    /// `ops` as a loop of `spec`'s steps: fn(slots, ctx, n, h, acc) -> steps taken. None
    /// (the caller steps itself) for code longer than one function or code that writes a
    /// state, which the update owns.
    pub fn step_loop(&mut self, ops: &[Op], tables: &Tables, spec: &StepSpec, outside: Option<&HashSet<u32>>) -> Option<FuncId> {
        // The update and the reductions are emitted into the same function as the ops: the
        // bound on a function's size counts them too.
        let work = spec.rates.len() + spec.bounded.len() + spec.every.len();
        if ops.len() + work > CHUNK || ops.first().is_some_and(vm::reads_register) {
            return None;
        }
        let mut states: Vec<u32> = Vec::new();
        let mut seen: HashSet<u32> = HashSet::new();
        for s in spec.rates.iter().map(|r| r.0).chain(spec.bounded.iter().map(|b| b.0)) {
            if seen.insert(s) {
                states.push(s);
            }
        }
        let mut written: HashSet<u32> = ops.iter().flat_map(|op| liveness::clobbers(op, tables)).collect();
        if states.iter().any(|s| written.contains(s)) {
            return None;
        }
        written.extend(&states);
        // The update stores every state each step, so a state not carried is read back from
        // its slot at the next step's head, with the same bits.
        let states = &states[..states.len().min(CARRIED)];
        let shape = self.shape();
        let elide = outside.map(|o| liveness::temporaries(ops, tables, shape, o)).unwrap_or_default();
        // What the loop itself reads after the step code is needed as much as what is read
        // outside.
        let dead = outside.map_or_else(
            || vec![false; ops.len()],
            |o| {
                let mut needed = o.clone();
                needed.extend(spec.rates.iter().flat_map(|&(s, r, _)| [s, r]));
                needed.extend(spec.bounded.iter().flat_map(|&(s, l, h)| [s, l, h]));
                needed.extend(spec.every.iter().map(|e| e.0));
                needed.extend(spec.stop_if_zero.iter().chain(&spec.stop_if_positive));
                liveness::dead(ops, tables, &needed)
            },
        );
        self.define(&[types::I64, types::F64, types::I64], Some(types::I64), |b, params, ptr| {
            let (s, cx, n, h, acc) = (params[0], params[1], params[2], params[3], params[4]);
            let head = b.create_block();
            let body = b.create_block();
            let exit = b.create_block();
            b.append_block_param(head, types::I64);
            b.append_block_param(exit, types::I64);
            let mut e = Emitter::new(b, shape, s, cx, ptr, &elide, written);
            let h = e.splat(h);
            let first: Vec<Val> = states.iter().map(|&st| e.get(st)).collect();
            let parts = e.parts();
            for _ in 0..states.len() * parts {
                e.b.append_block_param(head, e.ty());
            }
            let zero = e.b.ins().iconst(types::I64, 0);
            let none = e.b.ins().icmp_imm(IntCC::Equal, n, 0);
            let start: Vec<BlockArg> = std::iter::once(zero).chain(first.into_iter().flatten()).map(BlockArg::Value).collect();
            e.b.ins().brif(none, exit, &[BlockArg::Value(zero)], head, &start);

            // One step: the step code on the states the head holds.
            e.b.switch_to_block(head);
            let hp = e.b.block_params(head).to_vec();
            let k = hp[0];
            e.reset(states.iter().enumerate().map(|(i, &st)| (st, hp[1 + i * parts..1 + (i + 1) * parts].to_vec())));
            e.ops(ops, &dead, None, tables);
            match e.stops(spec) {
                Some(stop) => {
                    e.b.ins().brif(stop, exit, &[BlockArg::Value(k)], body, &[]);
                }
                None => {
                    e.b.ins().jump(body, &[]);
                }
            }
            e.b.switch_to_block(body);
            e.folds(spec, acc, &h);
            e.update(spec, &h);
            let next = e.b.ins().iadd_imm(k, 1);
            let more = e.b.ins().icmp(IntCC::UnsignedLessThan, next, n);
            let carried: Vec<Val> = states.iter().map(|&st| e.get(st)).collect();
            let again: Vec<BlockArg> = std::iter::once(next).chain(carried.into_iter().flatten()).map(BlockArg::Value).collect();
            e.b.ins().brif(more, head, &again, exit, &[BlockArg::Value(next)]);

            e.b.switch_to_block(exit);
            let taken = e.b.block_params(exit)[0];
            e.b.ins().return_(&[taken]);
        })
    }
}

impl Emitter<'_, '_> {
    /// `h` as a value of the shape.
    fn splat(&mut self, h: Value) -> Val {
        match self.shape_of() {
            Shape::Scalar => vec![h],
            Shape::Lanes => {
                let v = self.b.ins().splat(types::F64X2, h);
                vec![v; self.parts()]
            }
        }
    }

    /// Whether the step must stop before its reductions (in any lane): None when it never does.
    fn stops(&mut self, spec: &StepSpec) -> Option<Value> {
        let mut any: Option<Vec<Value>> = None;
        let tests =
            spec.stop_if_zero.iter().map(|&s| (s, FloatCC::Equal)).chain(spec.stop_if_positive.iter().map(|&s| (s, FloatCC::GreaterThan)));
        for (slot, cc) in tests.collect::<Vec<_>>() {
            let (v, z) = (self.get(slot), self.constant(0.0));
            let m = self.cmp(cc, &v, &z);
            any = Some(match any {
                None => m,
                Some(a) => self.or(&a, &m),
            });
        }
        let any = any?;
        Some(match self.shape_of() {
            Shape::Scalar => any[0],
            Shape::Lanes => {
                let mut all = any[0];
                for &m in &any[1..] {
                    all = self.b.ins().bor(all, m);
                }
                self.b.ins().vany_true(all)
            }
        })
    }

    /// The address of part `k` of accumulator number `which` of entry `j`.
    fn acc_addr(&self, j: usize, which: usize, k: usize) -> i32 {
        let unit = match self.shape_of() {
            Shape::Scalar => 8,
            Shape::Lanes => 64,
        };
        i32::try_from((ACC_WIDTH * j + which) * unit + 16 * k).expect("accumulators fit in 2 GiB")
    }

    /// Each reduced slot's value into its accumulator (`crate::steps::fold_one`).
    fn folds(&mut self, spec: &StepSpec, acc: Value, h: &Val) {
        let (ty, flags) = (self.ty(), self.acc_flags());
        for (j, &(slot, fold)) in spec.every.iter().enumerate() {
            let v = self.get(slot);
            let which = match fold {
                Fold::Sum | Fold::Integral => ACC_SUM,
                Fold::Last => ACC_LAST,
                Fold::Min => ACC_MIN,
                Fold::Max => ACC_MAX,
            };
            let offs: Vec<i32> = (0..self.parts()).map(|k| self.acc_addr(j, which, k)).collect();
            let new: Val = match fold {
                Fold::Last => v,
                _ => {
                    let a: Val = offs.iter().map(|&o| self.b.ins().load(ty, flags, acc, o)).collect();
                    match fold {
                        Fold::Sum => self.map2(&a, &v, |b, p, q| b.ins().fadd(p, q)),
                        Fold::Integral => {
                            let vh = self.map2(&v, h, |b, p, q| b.ins().fmul(p, q));
                            self.map2(&a, &vh, |b, p, q| b.ins().fadd(p, q))
                        }
                        _ => {
                            let cc = if fold == Fold::Min { FloatCC::LessThan } else { FloatCC::GreaterThan };
                            let better = self.cmp(cc, &v, &a);
                            let nan = self.cmp(FloatCC::Unordered, &v, &v);
                            let take = self.or(&better, &nan);
                            self.select(&take, &v, &a)
                        }
                    }
                }
            };
            for (&x, &o) in new.iter().zip(&offs) {
                self.b.ins().store(flags, x, acc, o);
            }
        }
    }

    /// Euler: every increment from the rates as they are, then the states, then the bounds.
    fn update(&mut self, spec: &StepSpec, h: &Val) {
        let incr: Vec<Val> = spec
            .rates
            .iter()
            .map(|&(_, r, neg)| {
                let v = self.get(r);
                let d = self.map2(&v, h, |b, p, q| b.ins().fmul(p, q));
                if neg {
                    self.map1(&d, |b, p| b.ins().fneg(p))
                } else {
                    d
                }
            })
            .collect();
        for (&(st, _, _), d) in spec.rates.iter().zip(&incr) {
            let x = self.get(st);
            let v = self.map2(&x, d, |b, p, q| b.ins().fadd(p, q));
            self.set(st, v);
        }
        for &(st, lo, hi) in &spec.bounded {
            let (x, l, u) = (self.get(st), self.get(lo), self.get(hi));
            // `StateSpec::clamp`: below lo gives lo, else above hi gives hi.
            let above = self.cmp(FloatCC::GreaterThan, &x, &u);
            let inner = self.select(&above, &u, &x);
            let below = self.cmp(FloatCC::LessThan, &x, &l);
            let v = self.select(&below, &l, &inner);
            self.set(st, v);
        }
    }

    fn acc_flags(&self) -> MemFlags {
        match self.shape_of() {
            Shape::Scalar => MemFlags::trusted(),
            Shape::Lanes => MemFlags::new().with_notrap(),
        }
    }
}
