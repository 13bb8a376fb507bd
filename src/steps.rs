//! Many steps of a leg in one call: the step code, then the reductions of the outputs read
//! every step, then the explicit Euler update of the states and their bounds, repeated.
//!
//! The step loop of `exec.rs` does this one step at a time around a call of the step code;
//! with the native engine the whole loop is one compiled function (`native::step_loop`),
//! which keeps the states in registers from one step to the next and leaves out the call,
//! the loop over the rates and the loop over the reductions per step (a fifth of a sweep's
//! time went there once the step code itself was compiled). It does the same IEEE
//! operations in the same order as `exec.rs`, so the bits are the same: `tests/engines.rs`
//! compares random step loops against [`StepSpec::run_reference`], and every bundled study
//! on both engines.
//!
//! A loop stops early, before the step's reductions, when a watched slot says so (a
//! requirement false, a run-time fault): the caller then takes that step itself, with the
//! diagnostics that go with it.

use crate::atmosphere::Atmosphere;
use crate::vm::{Code, Engine, Lane, LANES};

/// What a reduction does with a step's value, once it holds a value (the caller takes the
/// first step of an accumulator itself: `first`, and `min`/`max` of nothing, are its).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Fold {
    /// `sum` and `mean`: sum += v.
    Sum,
    /// sum += v * h.
    Integral,
    /// last = v.
    Last,
    /// min = v when v < min or v is NaN.
    Min,
    /// max = v when v > max or v is NaN.
    Max,
}

/// An accumulator's numbers in the buffer the loop updates: four values (or lanes) each.
pub const ACC_SUM: usize = 0;
pub const ACC_LAST: usize = 1;
pub const ACC_MIN: usize = 2;
pub const ACC_MAX: usize = 3;
pub const ACC_WIDTH: usize = 4;

/// The work of each step after the step code. Slots are indices into the slot vector.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct StepSpec {
    /// (state, rate, negate): state += rate * h (or -(rate * h)); every rate is read before
    /// any state moves, since a rate may be another state.
    pub rates: Vec<(u32, u32, bool)>,
    /// (state, lo, hi): each clamped in this order after the update.
    pub bounded: Vec<(u32, u32, u32)>,
    /// The slots reduced every step, accumulator k at `acc[ACC_WIDTH * k ..]`.
    pub every: Vec<(u32, Fold)>,
    /// Stop before a step's reductions when one of these is 0 (a requirement that fails) ...
    pub stop_if_zero: Vec<u32>,
    /// ... or when one of these is above 0 (a fault site's status). In lanes: in any lane.
    pub stop_if_positive: Vec<u32>,
}

/// How a loop ended: the steps it took whole (reductions and update done), and whether it
/// stopped at the next one, whose step code has then run (its slots hold that step's values).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Taken {
    pub steps: u64,
    pub stopped: bool,
}

impl StepSpec {
    fn max_slot(&self) -> Option<u32> {
        let r = self.rates.iter().flat_map(|&(s, r, _)| [s, r]);
        let b = self.bounded.iter().flat_map(|&(s, l, h)| [s, l, h]);
        let e = self.every.iter().map(|&(s, _)| s);
        r.chain(b).chain(e).chain(self.stop_if_zero.iter().copied()).chain(self.stop_if_positive.iter().copied()).max()
    }

    fn check(&self, code: &Code, slots: usize, acc: usize) {
        assert!(slots >= code.needs() && self.max_slot().is_none_or(|m| (m as usize) < slots), "slot vector too short for these steps");
        assert!(acc >= ACC_WIDTH * self.every.len(), "accumulator buffer too short for these steps");
    }

    /// Up to `n` steps of `code` with step `h` on the current engine, natively; None where
    /// there is no compiled loop (the interpreter, or code that cannot be compiled as one):
    /// the caller steps itself.
    pub fn run(&self, code: &Code, slots: &mut [f64], acc: &mut [f64], n: u64, h: f64, atm: &[Atmosphere]) -> Option<Taken> {
        self.check(code, slots.len(), acc.len());
        code.steps_native(self, slots, acc, (n, h), atm)
    }

    /// [`StepSpec::run`] over lanes.
    pub fn run_lanes(&self, code: &Code, slots: &mut [Lane], acc: &mut [Lane], n: u64, h: f64, atm: &[Atmosphere]) -> Option<Taken> {
        self.check(code, slots.len(), acc.len());
        code.steps_native_lanes(self, slots, acc, (n, h), atm)
    }

    /// What [`StepSpec::run`] computes, in Rust over the interpreter: the reference the
    /// compiled loops are tested against (`exec.rs` does the same arithmetic inline).
    pub fn run_reference(&self, code: &Code, slots: &mut [f64], acc: &mut [f64], n: u64, h: f64, atm: &[Atmosphere]) -> Taken {
        self.check(code, slots.len(), acc.len());
        for k in 0..n {
            code.run_with(Engine::Interp, slots, atm);
            let at = |s: &u32| slots[*s as usize];
            if self.stop_if_zero.iter().any(|s| at(s) == 0.0) || self.stop_if_positive.iter().any(|s| at(s) > 0.0) {
                return Taken { steps: k, stopped: true };
            }
            for (j, &(s, fold)) in self.every.iter().enumerate() {
                fold_one(&mut acc[ACC_WIDTH * j..ACC_WIDTH * (j + 1)], slots[s as usize], h, fold);
            }
            let incr: Vec<f64> =
                self.rates.iter().map(|&(_, r, neg)| if neg { -(slots[r as usize] * h) } else { slots[r as usize] * h }).collect();
            for (&(s, _, _), d) in self.rates.iter().zip(incr) {
                slots[s as usize] += d;
            }
            for &(s, lo, hi) in &self.bounded {
                slots[s as usize] = crate::check::pipeline::StateSpec::clamp(slots[s as usize], slots[lo as usize], slots[hi as usize]);
            }
        }
        Taken { steps: n, stopped: false }
    }

    /// [`StepSpec::run_reference`] lane by lane.
    pub fn run_reference_lanes(&self, code: &Code, slots: &mut [Lane], acc: &mut [Lane], n: u64, h: f64, atm: &[Atmosphere]) -> Taken {
        self.check(code, slots.len(), acc.len());
        let mut one = vec![0.0; slots.len()];
        let mut one_acc = vec![0.0; acc.len()];
        let mut taken = Taken { steps: n, stopped: false };
        // A lane that stops stops them all, at the first such step.
        let mut stop = n;
        for l in 0..LANES {
            one.iter_mut().zip(slots.iter()).for_each(|(o, s)| *o = s[l]);
            one_acc.iter_mut().zip(acc.iter()).for_each(|(o, s)| *o = s[l]);
            let t = self.run_reference(code, &mut one, &mut one_acc, n, h, atm);
            if t.stopped && t.steps < stop {
                stop = t.steps;
            }
        }
        if stop < n {
            taken = Taken { steps: stop, stopped: true };
        }
        // Run again for exactly the steps the lanes take together (and the stopped step's code).
        for l in 0..LANES {
            one.iter_mut().zip(slots.iter()).for_each(|(o, s)| *o = s[l]);
            one_acc.iter_mut().zip(acc.iter()).for_each(|(o, s)| *o = s[l]);
            let probe = StepSpec { stop_if_zero: Vec::new(), stop_if_positive: Vec::new(), ..self.clone() };
            probe.run_reference(code, &mut one, &mut one_acc, taken.steps, h, atm);
            if taken.stopped {
                code.run_with(Engine::Interp, &mut one, atm);
            }
            slots.iter_mut().zip(&one).for_each(|(s, o)| s[l] = *o);
            acc.iter_mut().zip(&one_acc).for_each(|(s, o)| s[l] = *o);
        }
        taken
    }
}

/// One step's value into an accumulator's four numbers (`exec::Acc::push` once it holds one).
#[inline(always)]
pub fn fold_one(a: &mut [f64], v: f64, h: f64, fold: Fold) {
    match fold {
        Fold::Sum => a[ACC_SUM] += v,
        Fold::Integral => a[ACC_SUM] += v * h,
        Fold::Last => a[ACC_LAST] = v,
        Fold::Min => {
            if v < a[ACC_MIN] || v.is_nan() {
                a[ACC_MIN] = v
            }
        }
        Fold::Max => {
            if v > a[ACC_MAX] || v.is_nan() {
                a[ACC_MAX] = v
            }
        }
    }
}
