//! The step loops' fast path: runs of equal steps handed to a compiled loop
//! (`crate::steps`), with the accumulators and the requirement clock kept as the
//! step-by-step path keeps them, so the bits do not depend on which path took a step.

use super::{Acc, Program};
use crate::steps::{Fold, StepSpec, Taken, ACC_LAST, ACC_MAX, ACC_MIN, ACC_SUM, ACC_WIDTH};
use crate::syntax::ast::Reduction;
use crate::vm::{Engine, Lane, LANES};

/// What may stop a run of steps early: the per-step requirements (while none has failed)
/// and the fault sites (while none has).
#[derive(Clone, Copy)]
pub(super) struct Stops<'a> {
    pub requires: Option<&'a [(usize, u32)]>,
    pub faults: bool,
}

/// A reduction as a compiled loop folds it; None for those that do nothing once an
/// accumulator holds a value (`first`, `end`).
fn fold(red: Reduction) -> Option<Fold> {
    match red {
        Reduction::Sum | Reduction::Mean => Some(Fold::Sum),
        Reduction::Integral => Some(Fold::Integral),
        Reduction::Last => Some(Fold::Last),
        Reduction::Min => Some(Fold::Min),
        Reduction::Max => Some(Fold::Max),
        Reduction::First | Reduction::End => None,
    }
}

/// Which stops a spec has: the requirement slots watched, and whether faults stop it.
type StopKey = (Option<Vec<u32>>, bool);

/// The spec of a program's steps without stops, and the outputs its accumulators are.
struct Base {
    spec: StepSpec,
    /// (output, fold) of each accumulator entry of one set of accumulators.
    folds: Vec<(usize, Fold)>,
    /// Every output reduced each step, whose count grows by the steps taken.
    counted: Vec<usize>,
    /// Specs with stops, made when first needed: (requires, faults).
    with: Vec<(StopKey, StepSpec)>,
    off: bool,
}

impl Base {
    /// `sets` sets of accumulators (the scalar path keeps the leg's and the mission's).
    fn new(p: &Program, every: &[(usize, u32, Reduction)], sets: usize) -> Base {
        let folds: Vec<(usize, Fold)> = every.iter().filter_map(|&(i, _, r)| fold(r).map(|f| (i, f))).collect();
        let slot = |i: usize| p.outputs[i].slot;
        let spec = StepSpec {
            rates: p.states.iter().filter_map(|s| s.rate.map(|r| (s.slot, r, s.negate))).collect(),
            bounded: p.states.iter().filter_map(|s| s.bounds.map(|(lo, hi)| (s.slot, lo, hi))).collect(),
            every: (0..sets).flat_map(|_| folds.iter().map(|&(i, f)| (slot(i), f))).collect(),
            ..StepSpec::default()
        };
        let off = Engine::current() != Engine::Native || p.rk4;
        Base { spec, folds, counted: every.iter().map(|e| e.0).collect(), with: Vec::new(), off }
    }

    fn spec(&mut self, p: &Program, stops: Stops) -> &StepSpec {
        let requires: Option<Vec<u32>> = stops.requires.map(|r| r.iter().map(|&(_, s)| s).collect());
        if requires.as_ref().is_none_or(|r| r.is_empty()) && !stops.faults {
            return &self.spec;
        }
        let key: StopKey = (requires, stops.faults);
        let at = match self.with.iter().position(|(k, _)| *k == key) {
            Some(at) => at,
            None => {
                let spec = StepSpec {
                    stop_if_zero: key.0.clone().unwrap_or_default(),
                    stop_if_positive: if stops.faults { p.fault_sites.iter().map(|s| s.status()).collect() } else { Vec::new() },
                    ..self.spec.clone()
                };
                self.with.push((key, spec));
                self.with.len() - 1
            }
        };
        &self.with[at].1
    }
}

/// [`Base`] for one design's steps (`run_design`).
pub(super) struct FastSteps {
    base: Base,
    buf: Vec<f64>,
}

impl FastSteps {
    pub fn new(p: &Program, every: &[(usize, u32, Reduction)]) -> FastSteps {
        FastSteps { base: Base::new(p, every, 2), buf: Vec::new() }
    }

    /// Up to `n` steps of `h` in a compiled loop, updating `accs` (the leg's, the mission's),
    /// each of which already holds a value; None where there is no compiled loop.
    pub fn steps(&mut self, p: &Program, slots: &mut [f64], accs: [&mut Vec<Acc>; 2], stops: Stops, n: u64, h: f64) -> Option<Taken> {
        if self.base.off {
            return None;
        }
        let nf = self.base.folds.len();
        self.buf.clear();
        self.buf.resize(2 * ACC_WIDTH * nf, 0.0);
        for (set, acc) in accs.iter().enumerate() {
            for (j, &(i, _)) in self.base.folds.iter().enumerate() {
                let a = &acc[i];
                self.buf[ACC_WIDTH * (set * nf + j)..][..ACC_WIDTH].copy_from_slice(&[a.sum, a.last, a.min, a.max]);
            }
        }
        let spec = self.base.spec(p, stops);
        let Some(t) = spec.run(&p.step_code, slots, &mut self.buf, n, h, &p.atmospheres) else {
            self.base.off = true;
            return None;
        };
        for (set, acc) in accs.into_iter().enumerate() {
            for (j, &(i, _)) in self.base.folds.iter().enumerate() {
                let b = &self.buf[ACC_WIDTH * (set * nf + j)..];
                (acc[i].sum, acc[i].last, acc[i].min, acc[i].max) = (b[ACC_SUM], b[ACC_LAST], b[ACC_MIN], b[ACC_MAX]);
            }
            for &i in &self.base.counted {
                acc[i].n += t.steps;
            }
        }
        Some(t)
    }
}

/// [`Base`] for the lanes of a batch (`run_mission_lanes`).
pub(super) struct FastLanes {
    base: Base,
    buf: Vec<Lane>,
}

impl FastLanes {
    pub fn new(p: &Program, every: &[(usize, u32, Reduction)]) -> FastLanes {
        FastLanes { base: Base::new(p, every, 1), buf: Vec::new() }
    }

    /// [`FastSteps::steps`] over lanes, every lane stepping (no event leg).
    pub fn steps(&mut self, p: &Program, slots: &mut [Lane], acc: &mut [[Acc; LANES]], stops: Stops, n: u64, h: f64) -> Option<Taken> {
        if self.base.off {
            return None;
        }
        self.buf.clear();
        for &(i, _) in &self.base.folds {
            let a = &acc[i];
            self.buf.push(std::array::from_fn(|l| a[l].sum));
            self.buf.push(std::array::from_fn(|l| a[l].last));
            self.buf.push(std::array::from_fn(|l| a[l].min));
            self.buf.push(std::array::from_fn(|l| a[l].max));
        }
        let spec = self.base.spec(p, stops);
        let Some(t) = spec.run_lanes(&p.lane_code[2], slots, &mut self.buf, n, h, &p.atmospheres) else {
            self.base.off = true;
            return None;
        };
        for (j, &(i, _)) in self.base.folds.iter().enumerate() {
            let b = &self.buf[ACC_WIDTH * j..];
            for (l, a) in acc[i].iter_mut().enumerate() {
                (a.sum, a.last, a.min, a.max) = (b[ACC_SUM][l], b[ACC_LAST][l], b[ACC_MIN][l], b[ACC_MAX][l]);
            }
        }
        for &i in &self.base.counted {
            for a in acc[i].iter_mut() {
                a.n += t.steps;
            }
        }
        Some(t)
    }
}
