//! Executing a checked study: each case (pipeline x geometry x mission) is stepped through
//! its legs with explicit Euler. Cases run in parallel with rayon; each case is computed
//! by one thread from start to end, and results are collected in case order, so the output
//! bits do not depend on the thread count.

mod fast;

use rayon::prelude::*;

use crate::check::expr::Var;
use crate::check::mission::LegData;
use crate::check::pipeline::StateSpec;
use crate::check::{MissionData, Program, Study};
use crate::syntax::ast::Reduction;
use crate::vm::{Lane, LANES};
use fast::{FastLanes, FastSteps, Stops};

/// Per-output reduction state.
#[derive(Clone, Copy, Debug)]
struct Acc {
    first: f64,
    last: f64,
    sum: f64,
    min: f64,
    max: f64,
    n: u64,
}

impl Acc {
    const EMPTY: Acc = Acc { first: f64::NAN, last: f64::NAN, sum: 0.0, min: f64::NAN, max: f64::NAN, n: 0 };

    #[inline(always)]
    fn push(&mut self, v: f64, dt: f64, red: Reduction) {
        match red {
            Reduction::Last => self.last = v,
            Reduction::First => {
                if self.n == 0 {
                    self.first = v;
                }
            }
            Reduction::Sum | Reduction::Mean => self.sum += v,
            Reduction::Integral => self.sum += v * dt,
            Reduction::Min => {
                if self.n == 0 || v < self.min || v.is_nan() {
                    self.min = v;
                }
            }
            Reduction::Max => {
                if self.n == 0 || v > self.max || v.is_nan() {
                    self.max = v;
                }
            }
            Reduction::End => {}
        }
        self.n += 1;
    }

    fn value(&self, red: Reduction) -> f64 {
        match red {
            Reduction::Last => self.last,
            Reduction::First => self.first,
            Reduction::Sum | Reduction::Integral => self.sum,
            Reduction::Mean => {
                if self.n == 0 {
                    f64::NAN
                } else {
                    self.sum / self.n as f64
                }
            }
            Reduction::Min => self.min,
            Reduction::Max => self.max,
            Reduction::End => f64::NAN,
        }
    }
}

/// [`Acc::push`] in every lane, with the reduction matched once instead of once per lane:
/// after native code made the step code fast, the per-lane jump was a fifth of a sweep.
#[inline(always)]
fn push_lanes(acc: &mut [Acc; LANES], v: &Lane, h: f64, red: Reduction) {
    macro_rules! each {
        ($r:expr) => {
            for (a, &x) in acc.iter_mut().zip(v) {
                a.push(x, h, $r)
            }
        };
    }
    match red {
        Reduction::Last => each!(Reduction::Last),
        Reduction::First => each!(Reduction::First),
        Reduction::Sum => each!(Reduction::Sum),
        Reduction::Mean => each!(Reduction::Mean),
        Reduction::Integral => each!(Reduction::Integral),
        Reduction::Min => each!(Reduction::Min),
        Reduction::Max => each!(Reduction::Max),
        Reduction::End => each!(Reduction::End),
    }
}

/// Results of one case: one row of output values (SI) per leg, and one for the mission.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseResult {
    pub legs: Vec<Vec<f64>>,
    pub mission: Vec<f64>,
    pub steps: u64,
    /// The first solve or interpolation that failed, if one did (its result is NaN).
    pub fault: Option<RunFault>,
    /// The first step at which a requirement of the pipeline did not hold.
    pub violation: Option<Violation>,
    /// Each leg's duration as flown: the planned one, or where its `until` condition held.
    pub durations: Vec<f64>,
    /// The leg (from 0) whose `until` condition never held within its cap (E0727); its row,
    /// the rows after it and the mission's outputs are then NaN.
    pub unended: Option<usize>,
    /// The legs as flown, when a climb, cruise or descent ended early on its event and the
    /// legs after it started where it stopped (`check::course`); None: as planned.
    pub flown: Option<FlownLegs>,
}

/// The legs of a case as flown (`CaseResult::flown`), compared by the values its leg slots
/// take and where each leg starts and ends.
#[derive(Clone, Debug)]
pub struct FlownLegs(pub Vec<LegData>);

impl PartialEq for FlownLegs {
    fn eq(&self, other: &FlownLegs) -> bool {
        let key = |l: &LegData| (l.values(), l.course.from, l.course.to);
        self.0.len() == other.0.len() && self.0.iter().zip(&other.0).all(|(a, b)| key(a) == key(b))
    }
}

/// The mission as case `r` flew it: its legs re-derived after an early end.
pub fn flown_mission<'a>(m: &'a MissionData, r: &CaseResult) -> std::borrow::Cow<'a, MissionData> {
    match &r.flown {
        Some(legs) => std::borrow::Cow::Owned(MissionData { legs: legs.0.clone(), ..m.clone() }),
        None => std::borrow::Cow::Borrowed(m),
    }
}

/// Where a solve or an interpolation failed: which (an index into `Program::fault_sites`),
/// its status code and numbers, and when.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunFault {
    pub site: usize,
    pub code: f64,
    pub info: [f64; 2],
    /// None: in the per-design code.
    pub leg: Option<usize>,
    /// None: in the per-leg code.
    pub step: Option<u64>,
    /// Mission time at the start of that step, s.
    pub time: f64,
}

/// The first site whose status slot says it failed in the code just run.
fn failed_site(p: &Program, slots: &[f64]) -> Option<(usize, f64, [f64; 2])> {
    p.fault_sites.iter().enumerate().find_map(|(i, s)| {
        let code = slots[s.status() as usize];
        let [a, b] = s.info();
        // A status is 0 (or NaN before its code list first runs) while all is well.
        (code > 0.0).then(|| (i, code, [slots[a as usize], slots[b as usize]]))
    })
}

/// How a leg is stepped: at most `n` steps, the last one `last_dt` long, and for a leg with
/// `until`, the slot of its condition and whether not meeting it is an error.
#[derive(Clone, Copy, Debug)]
pub struct LegPlan {
    pub n: u64,
    pub last_dt: f64,
    pub event: Option<EventPlan>,
}

#[derive(Clone, Copy, Debug)]
pub struct EventPlan {
    /// None when the program was compiled without this mission's conditions
    /// (`pipeline::compile`): the leg then never ends on its event, and says so (E0727).
    pub slot: Option<u32>,
    pub open: bool,
}

/// The plan of leg `li` of `m`, when the mission has taken `used` steps so far: an uncapped
/// `hover until` may take the rest of the mission's step budget.
pub fn leg_plan(p: &Program, m: &MissionData, li: usize, dt: f64, used: u64) -> LegPlan {
    leg_plan_of(p, &m.name, &m.legs[li], li, dt, used)
}

/// [`leg_plan`] of `leg`, leg `li` of mission `mission` (as flown: `CaseResult::flown`).
fn leg_plan_of(p: &Program, mission: &str, leg: &LegData, li: usize, dt: f64, used: u64) -> LegPlan {
    let event = leg.event.as_ref().map(|e| EventPlan { slot: crate::check::event::slot_of(&p.events, mission, li), open: e.open });
    if leg.duration.is_finite() {
        let (n, last_dt) = steps_of(leg.duration, dt);
        LegPlan { n, last_dt, event }
    } else {
        let budget = crate::check::mission::MAX_MISSION_STEPS as u64;
        LegPlan { n: budget.saturating_sub(used).max(1), last_dt: dt, event }
    }
}

impl LegPlan {
    /// Whether the leg ends before step `k` (from 0): its condition holds on the values
    /// the step code computed from the state after `k` steps. A leg takes at least one step.
    #[inline(always)]
    pub fn ends_before(&self, k: u64, slots: &[f64]) -> bool {
        match self.event {
            Some(EventPlan { slot: Some(s), .. }) => k > 0 && slots[s as usize] != 0.0,
            _ => false,
        }
    }

    /// The leg's duration when it took `taken` of its steps (all but the last are whole).
    pub fn flown(&self, taken: u64, planned: f64, dt: f64) -> f64 {
        if taken == self.n && planned.is_finite() {
            planned
        } else {
            taken as f64 * dt
        }
    }
}

/// Number of steps of a leg and the length of its last step. A leg always takes at least
/// one step (a leg shorter than the step takes one of its own length).
pub fn steps_of(duration: f64, dt: f64) -> (u64, f64) {
    let n = duration / dt;
    let whole = n.round();
    // Durations within rounding of a whole number of steps take exactly that many.
    if whole >= 1.0 && (n - whole).abs() <= 1e-9 * n {
        (whole as u64, dt)
    } else {
        // At least one step, even when duration / dt underflows to 0.
        let k = (n.ceil() as u64).max(1);
        (k, duration - (k - 1) as f64 * dt)
    }
}

/// Runs one program over one mission. `slots` is scratch space (reused across calls).
pub fn run_case(p: &Program, m: &MissionData, dt: f64, slots: &mut Vec<f64>) -> CaseResult {
    slots.clear();
    slots.extend_from_slice(&p.init);
    run_design(p, m, dt, slots)
}

/// How an output is reduced, decided once per run rather than per step.
#[derive(Clone, Copy)]
enum Track {
    /// Read the slot after the leg's last step (`last`, `first` of a non-state slot).
    Deferred,
    /// Accumulate every step.
    EveryStep,
    /// `end(state)`: read the state after the leg.
    State(usize),
}

/// Like [`run_case`] but with the slots already initialised (design inputs set).
pub fn run_design(p: &Program, m: &MissionData, dt: f64, slots: &mut [f64]) -> CaseResult {
    let atm = p.atmospheres.as_slice();
    p.design_code.run(slots, atm);
    let solves = !p.fault_sites.is_empty();
    let mut fault: Option<RunFault> = None;
    let note = |fault: &mut Option<RunFault>, slots: &[f64], leg: Option<usize>, step: Option<u64>, time: f64| {
        if fault.is_none() {
            if let Some((site, code, info)) = failed_site(p, slots) {
                *fault = Some(RunFault { site, code, info, leg, step, time });
            }
        }
    };
    if solves {
        note(&mut fault, slots, None, None, 0.0);
    }
    let mut clock = 0.0;
    for s in &p.states {
        slots[s.slot as usize] = slots[s.init as usize];
    }
    let bounded = bounded_states(p);
    clamp_states(&bounded, slots);
    // A set, not a scan: it is asked once per state and output (20,000 states made it 4e8).
    let state_slots: std::collections::HashSet<u32> = p.states.iter().map(|s| s.slot).collect();
    let is_state = |slot: u32| state_slots.contains(&slot);
    // A leg that ends on its event runs the step code once more than it takes: the slots
    // then hold that untaken step, so every output is read step by step instead.
    // So does a Runge-Kutta step, which runs the step code at three more points.
    let events = p.rk4 || m.legs.iter().any(|l| l.event.is_some());
    let tracks: Vec<Track> = p
        .outputs
        .iter()
        .map(|o| match (o.state, o.reduction) {
            (Some(si), _) => Track::State(si),
            (None, Reduction::Last | Reduction::First) if !is_state(o.slot) && !events => Track::Deferred,
            _ => Track::EveryStep,
        })
        .collect();
    let every: Vec<(usize, u32, Reduction)> = p
        .outputs
        .iter()
        .enumerate()
        .filter(|(i, _)| matches!(tracks[*i], Track::EveryStep))
        .map(|(i, o)| (i, o.slot, o.reduction))
        .collect();
    let firsts: Vec<(usize, u32)> = p
        .outputs
        .iter()
        .enumerate()
        .filter(|(i, o)| matches!(tracks[*i], Track::Deferred) && o.reduction == Reduction::First)
        .map(|(i, o)| (i, o.slot))
        .collect();
    let rates: Vec<(usize, usize, bool)> =
        p.states.iter().filter_map(|s| s.rate.map(|r| (s.slot as usize, r as usize, s.negate))).collect();
    let mut incr = vec![0.0; rates.len()];
    let mut rk4 = Rk4::new(rates.len());
    let rates_read_states = rates.iter().any(|&(_, r, _)| is_state(r as u32));
    let nout = p.outputs.len();
    let mut mission_acc = vec![Acc::EMPTY; nout];
    let mut legs = Vec::with_capacity(m.legs.len());
    let mut durations = Vec::with_capacity(m.legs.len());
    let mut total_steps = 0;
    let mut watch = Watch::new(p);
    let mut fast = FastSteps::new(p, &every);
    let mut flown: Option<Vec<LegData>> = None;
    for li in 0..m.legs.len() {
        let leg = flown.as_ref().map_or(&m.legs[li], |f| &f[li]);
        for (slot, v) in p.leg_slots.iter().zip(leg.values()) {
            slots[*slot as usize] = v;
        }
        p.leg_code.run(slots, atm);
        if solves {
            note(&mut fault, slots, Some(li), None, clock);
        }
        watch.leg();
        let mut acc = vec![Acc::EMPTY; nout];
        let plan = leg_plan_of(p, &m.name, leg, li, dt, total_steps);
        let (n, last_dt) = (plan.n, plan.last_dt);
        let mut taken = n;
        let mut k = 0;
        // The step code has already run for step k: a compiled loop stopped there.
        let mut ran = false;
        while k < n {
            // After a leg's first step (firsts, and accumulators that hold nothing), whole
            // runs of equal steps go to a compiled loop where there is one.
            let upto = if last_dt == dt { n } else { n - 1 };
            if !ran && k > 0 && upto > k && plan.event.is_none() && !p.rk4 {
                let stops = Stops { requires: watch.on.then_some(&watch.lists.step[..]), faults: solves && fault.is_none() };
                if let Some(t) = fast.steps(p, slots, [&mut acc, &mut mission_acc], stops, upto - k, dt) {
                    watch.advance(t.steps, dt);
                    (k, ran) = (k + t.steps, t.stopped);
                    continue;
                }
            }
            let h = if k + 1 == n { last_dt } else { dt };
            if !std::mem::take(&mut ran) {
                p.step_code.run(slots, atm);
            }
            if plan.ends_before(k, slots) {
                taken = k;
                break;
            }
            if solves {
                note(&mut fault, slots, Some(li), Some(k), clock + k as f64 * dt);
            }
            watch.step(slots, h);
            if k == 0 {
                for &(i, s) in &firsts {
                    acc[i].first = slots[s as usize];
                }
            }
            for &(i, s, red) in &every {
                let v = slots[s as usize];
                acc[i].push(v, h, red);
                mission_acc[i].push(v, h, red);
            }
            // Euler: every rate is read before any state changes (a rate may be another
            // state's slot); when none is, the states update in place, without the
            // round trip through `incr` on the critical path.
            if p.rk4 {
                rk4.step(p, &rates, &bounded, slots, h);
            } else if rates_read_states {
                for (k, &(_, r, neg)) in rates.iter().enumerate() {
                    incr[k] = if neg { -(slots[r] * h) } else { slots[r] * h };
                }
                for (k, &(s, _, _)) in rates.iter().enumerate() {
                    slots[s] += incr[k];
                }
            } else {
                for &(s, r, neg) in &rates {
                    slots[s] += if neg { -(slots[r] * h) } else { slots[r] * h };
                }
            }
            clamp_states(&bounded, slots);
            k += 1;
        }
        if taken == n && plan.event.is_some() && !event_met_at_end(p, &plan, slots) {
            durations.push(plan.flown(n, leg.duration, dt));
            let r = unended(p, m, li, legs, durations, total_steps + n);
            return CaseResult { flown: flown.map(FlownLegs), ..r };
        }
        let ended_early = taken < n;
        let n = taken;
        total_steps += n;
        durations.push(plan.flown(n, leg.duration, dt));
        clock += durations[li];
        if ended_early && crate::check::course::moves_on(&m.legs, li) {
            let so_far = flown.as_deref().unwrap_or(&m.legs);
            flown = Some(crate::check::course::after_early_end(so_far, li, durations[li]));
        }
        let row: Vec<f64> = p
            .outputs
            .iter()
            .enumerate()
            .map(|(i, o)| match tracks[i] {
                Track::State(si) => slots[p.states[si].slot as usize],
                Track::Deferred if n == 0 => f64::NAN,
                Track::Deferred if o.reduction == Reduction::First => acc[i].first,
                Track::Deferred => slots[o.slot as usize],
                Track::EveryStep => acc[i].value(o.reduction),
            })
            .collect();
        if n > 0 {
            for (i, o) in p.outputs.iter().enumerate() {
                if let Track::Deferred = tracks[i] {
                    match o.reduction {
                        Reduction::First if mission_acc[i].n == 0 => {
                            mission_acc[i].first = row[i];
                            mission_acc[i].n = 1;
                        }
                        Reduction::Last => mission_acc[i].last = row[i],
                        _ => {}
                    }
                }
            }
        }
        legs.push(row);
    }
    let mission = p
        .outputs
        .iter()
        .enumerate()
        .map(|(i, o)| match tracks[i] {
            Track::State(si) => slots[p.states[si].slot as usize],
            _ => mission_acc[i].value(o.reduction),
        })
        .collect();
    let violation = watch.finish(slots, |s| p.step_code.run(s, atm));
    CaseResult { legs, mission, steps: total_steps, durations, unended: None, fault, violation, flown: flown.map(FlownLegs) }
}

/// After a leg with `until` took all its steps: whether it may end there. A leg with a
/// planned end (`in`, `at`, `for`) always may; an open one only if its condition holds on
/// the last state (the step code runs once more to tell, and its values are not used).
#[inline(never)]
fn event_met_at_end(p: &Program, plan: &LegPlan, slots: &mut [f64]) -> bool {
    match plan.event {
        None => true,
        Some(EventPlan { open: false, slot: Some(_) }) => true,
        Some(EventPlan { slot: None, .. }) => false,
        Some(EventPlan { open: true, slot: Some(s) }) => {
            p.step_code.run(slots, p.atmospheres.as_slice());
            slots[s as usize] != 0.0
        }
    }
}

/// The result of a case stopped at leg `li`, whose condition never held: NaN from that leg on.
#[cold]
#[inline(never)]
fn unended(p: &Program, m: &MissionData, li: usize, mut legs: Vec<Vec<f64>>, mut durations: Vec<f64>, steps: u64) -> CaseResult {
    let nan = vec![f64::NAN; p.outputs.len()];
    legs.resize(m.legs.len(), nan.clone());
    durations.resize(m.legs.len(), f64::NAN);
    CaseResult { legs, mission: nan, steps, durations, unended: Some(li), fault: None, violation: None, flown: None }
}

/// Mission-level outputs of one program over one mission for `LANES` design points at once
/// (sweeps). `slots` holds the program's slots per lane, design inputs already set.
/// Each lane's results (and first violation) are bit-identical to [`run_design`] for that lane.
pub fn run_mission_lanes(p: &Program, m: &MissionData, dt: f64, slots: &mut [Lane]) -> (Vec<Lane>, [Option<Violation>; LANES]) {
    if (0..m.legs.len()).any(|li| m.legs[li].event.is_some() && crate::check::course::moves_on(&m.legs, li)) {
        return lanes_one_by_one(p, m, dt, slots);
    }
    let atm = p.atmospheres.as_slice();
    p.lane_code[0].run_lanes(slots, atm);
    for s in &p.states {
        slots[s.slot as usize] = slots[s.init as usize];
    }
    clamp_lanes(&bounded_states(p), slots);
    // A set, not a scan: it is asked once per state and output (20,000 states made it 4e8).
    let state_slots: std::collections::HashSet<u32> = p.states.iter().map(|s| s.slot).collect();
    let is_state = |slot: u32| state_slots.contains(&slot);
    // As in `run_design`: with event legs, `first` and `last` are read step by step.
    let events = p.rk4 || m.legs.iter().any(|l| l.event.is_some());
    let deferred = |o: &crate::check::OutputSpec| !events && !is_state(o.slot);
    let mut run = LaneRun::new(p, |o| o.state.is_none() && (!matches!(o.reduction, Reduction::Last | Reduction::First) || !deferred(o)));
    let nout = p.outputs.len();
    let mut last: Vec<Lane> = vec![[f64::NAN; LANES]; nout];
    let mut used = [0u64; LANES];
    let mut dead = [false; LANES];
    let mut watch = LaneWatch::new(p);
    let mut fast = FastLanes::new(p, &run.every);
    for (li, leg) in m.legs.iter().enumerate() {
        for (slot, v) in p.leg_slots.iter().zip(leg.values()) {
            slots[*slot as usize] = [v; LANES];
        }
        p.lane_code[1].run_lanes(slots, atm);
        watch.leg();
        if leg.event.is_some() {
            run.event_leg(slots, (m, li, dt), (&mut used, &mut dead), &mut watch);
            continue;
        }
        let (n, last_dt) = steps_of(leg.duration, dt);
        let (mut k, mut ran) = (0, false);
        while k < n {
            // As in `run_design`: after a leg's first step, runs of equal steps in a compiled
            // loop, while every lane or none has failed a requirement.
            let upto = if last_dt == dt { n } else { n - 1 };
            if !ran && k > 0 && upto > k && watch.open.is_multiple_of(LANES) {
                let stops = Stops { requires: (watch.open > 0).then_some(&watch.lists.step[..]), faults: false };
                if let Some(t) = fast.steps(p, slots, &mut run.acc, stops, upto - k, dt) {
                    watch.advance(t.steps, dt);
                    (k, ran) = (k + t.steps, t.stopped);
                    continue;
                }
            }
            let h = if k + 1 == n { last_dt } else { dt };
            if !std::mem::take(&mut ran) {
                p.lane_code[2].run_lanes(slots, atm);
            }
            watch.step(slots, h, None);
            run.take_step(slots, h, None);
            k += 1;
        }
        used.iter_mut().for_each(|u| *u += n);
        if n > 0 {
            for (i, o) in p.outputs.iter().enumerate() {
                last[i] = slots[o.slot as usize];
            }
        }
    }
    let mut out: Vec<Lane> = p
        .outputs
        .iter()
        .enumerate()
        .map(|(i, o)| match (o.state, o.reduction) {
            (Some(si), _) => slots[p.states[si].slot as usize],
            (None, Reduction::First) if deferred(o) => run.first[i],
            (None, Reduction::Last) if deferred(o) => last[i],
            _ => std::array::from_fn(|l| run.acc[i][l].value(o.reduction)),
        })
        .collect();
    // A lane whose event never held has no results, as in `run_design`.
    for lane in &mut out {
        for l in (0..LANES).filter(|&l| dead[l]) {
            lane[l] = f64::NAN;
        }
    }
    let violations = watch.finish(slots, |s| p.lane_code[2].run_lanes(s, atm));
    (out, violations)
}

/// [`run_mission_lanes`] for a mission whose legs after an early end start where each lane
/// stopped: lanes would need legs of their own (lengths, times, step counts), so each lane
/// runs alone through [`run_design`], which gives it the bits of a one-design run.
#[cold]
fn lanes_one_by_one(p: &Program, m: &MissionData, dt: f64, slots: &mut [Lane]) -> (Vec<Lane>, [Option<Violation>; LANES]) {
    let mut out = vec![[f64::NAN; LANES]; p.outputs.len()];
    let mut violations = [None; LANES];
    let mut one = Vec::with_capacity(slots.len());
    for l in 0..LANES {
        one.clear();
        one.extend(slots.iter().map(|s| s[l]));
        let r = run_design(p, m, dt, &mut one);
        for (o, v) in out.iter_mut().zip(&r.mission) {
            o[l] = *v;
        }
        violations[l] = r.violation;
        for (s, v) in slots.iter_mut().zip(&one) {
            s[l] = *v;
        }
    }
    (out, violations)
}

/// The accumulators and Euler updates of [`run_mission_lanes`].
struct LaneRun<'p> {
    p: &'p Program,
    every: Vec<(usize, u32, Reduction)>,
    rates: Vec<(usize, usize, bool)>,
    incr: Vec<Lane>,
    acc: Vec<[Acc; LANES]>,
    first: Vec<Lane>,
    started: bool,
    bounded: Vec<(usize, usize, usize)>,
}

impl<'p> LaneRun<'p> {
    /// `every_step` tells the outputs reduced at every step.
    fn new(p: &'p Program, every_step: impl Fn(&crate::check::OutputSpec) -> bool) -> Self {
        let rates: Vec<(usize, usize, bool)> =
            p.states.iter().filter_map(|s| s.rate.map(|r| (s.slot as usize, r as usize, s.negate))).collect();
        let nout = p.outputs.len();
        LaneRun {
            p,
            every: p.outputs.iter().enumerate().filter(|(_, o)| every_step(o)).map(|(i, o)| (i, o.slot, o.reduction)).collect(),
            incr: vec![[0.0; LANES]; rates.len()],
            rates,
            acc: vec![[Acc::EMPTY; LANES]; nout],
            first: vec![[f64::NAN; LANES]; nout],
            started: false,
            bounded: bounded_states(p),
        }
    }

    /// Feeds one step's values to the reductions and advances the states, in the lanes that
    /// are `active` (all when None): a lane whose leg has ended keeps its state.
    #[inline(always)]
    fn take_step(&mut self, slots: &mut [Lane], h: f64, active: Option<&[bool; LANES]>) {
        if !self.started {
            for (i, o) in self.p.outputs.iter().enumerate() {
                self.first[i] = slots[o.slot as usize];
            }
            self.started = true;
        }
        for &(i, s, red) in &self.every {
            let v = slots[s as usize];
            match active {
                None => push_lanes(&mut self.acc[i], &v, h, red),
                Some(a) => {
                    for l in (0..LANES).filter(|&l| a[l]) {
                        self.acc[i][l].push(v[l], h, red);
                    }
                }
            }
        }
        if self.p.rk4 {
            self.rk4_lanes(slots, h, active);
            return;
        }
        for (k, &(_, r, neg)) in self.rates.iter().enumerate() {
            for (x, v) in self.incr[k].iter_mut().zip(slots[r]) {
                *x = if neg { -(v * h) } else { v * h };
            }
        }
        match active {
            None => {
                for (k, &(s, _, _)) in self.rates.iter().enumerate() {
                    for (x, d) in slots[s].iter_mut().zip(&self.incr[k]) {
                        *x += d;
                    }
                }
            }
            Some(a) => {
                for (k, &(s, _, _)) in self.rates.iter().enumerate() {
                    for l in (0..LANES).filter(|&l| a[l]) {
                        slots[s][l] += self.incr[k][l];
                    }
                }
            }
        }
        // A lane that has ended its leg keeps its (already bounded) state untouched anyway.
        clamp_lanes(&self.bounded, slots);
    }

    /// A Runge-Kutta step in every active lane (the others keep their states): the step code
    /// has run at the state (k1); it runs at three more points, as [`Rk4::step`] does.
    fn rk4_lanes(&mut self, slots: &mut [Lane], h: f64, active: Option<&[bool; LANES]>) {
        let (p, rates) = (self.p, &self.rates);
        let atm = p.atmospheres.as_slice();
        let rate = |slots: &[Lane], r: usize, neg: bool| -> Lane { std::array::from_fn(|l| if neg { -slots[r][l] } else { slots[r][l] }) };
        let y0: Vec<Lane> = rates.iter().map(|&(s, _, _)| slots[s]).collect();
        let mut k: [Vec<Lane>; 4] = std::array::from_fn(|_| Vec::with_capacity(rates.len()));
        k[0] = rates.iter().map(|&(_, r, neg)| rate(slots, r, neg)).collect();
        for stage in 1..4 {
            let f = if stage == 3 { h } else { 0.5 * h };
            for (j, &(s, _, _)) in rates.iter().enumerate() {
                slots[s] = std::array::from_fn(|l| y0[j][l] + f * k[stage - 1][j][l]);
            }
            clamp_lanes(&self.bounded, slots);
            p.lane_code[2].run_lanes(slots, atm);
            k[stage] = rates.iter().map(|&(_, r, neg)| rate(slots, r, neg)).collect();
        }
        for (j, &(s, _, _)) in rates.iter().enumerate() {
            slots[s] = std::array::from_fn(|l| {
                if active.is_none_or(|a| a[l]) {
                    rk4_combine(y0[j][l], h, [k[0][j][l], k[1][j][l], k[2][j][l], k[3][j][l]])
                } else {
                    y0[j][l]
                }
            });
        }
        clamp_lanes(&self.bounded, slots);
    }

    /// Leg `li` of `m`, which ends on an event: each lane stops where its own condition
    /// holds (or at its cap), exactly as `run_design` stops for that design; the step code
    /// keeps running while any lane flies. A lane whose open leg never ends is `dead`.
    fn event_leg(
        &mut self,
        slots: &mut [Lane],
        (m, li, dt): (&MissionData, usize, f64),
        (used, dead): (&mut [u64; LANES], &mut [bool; LANES]),
        watch: &mut LaneWatch,
    ) {
        let p = self.p;
        let atm = p.atmospheres.as_slice();
        let plans: [LegPlan; LANES] = std::array::from_fn(|l| leg_plan(p, m, li, dt, used[l]));
        let mut active: [bool; LANES] = std::array::from_fn(|l| !dead[l]);
        let mut taken: [u64; LANES] = std::array::from_fn(|l| plans[l].n);
        let mut capped = [false; LANES];
        let n_max = (0..LANES).filter(|&l| active[l]).map(|l| plans[l].n).max().unwrap_or(0);
        let slot = plans[0].event.and_then(|e| e.slot);
        for k in 0..n_max {
            p.lane_code[2].run_lanes(slots, atm);
            for l in 0..LANES {
                if !active[l] {
                    continue;
                }
                if k == plans[l].n {
                    capped[l] = true;
                    active[l] = false;
                } else if k > 0 && slot.is_some_and(|s| slots[s as usize][l] != 0.0) {
                    taken[l] = k;
                    active[l] = false;
                }
            }
            if !active.iter().any(|a| *a) {
                break;
            }
            // Lanes share the leg's planned steps; an open leg's steps are all whole.
            let h = if k + 1 == plans[0].n { plans[0].last_dt } else { dt };
            watch.step(slots, h, Some(&active));
            self.take_step(slots, h, Some(&active));
        }
        for l in 0..LANES {
            capped[l] |= active[l];
        }
        let open = plans[0].event.is_some_and(|e| e.open);
        if (open || slot.is_none()) && capped.iter().any(|c| *c) {
            p.lane_code[2].run_lanes(slots, atm);
            for l in 0..LANES {
                if capped[l] {
                    dead[l] = !slot.is_some_and(|s| slots[s as usize][l] != 0.0);
                }
            }
        }
        for l in 0..LANES {
            used[l] += taken[l];
        }
    }
}

/// `y + h/6 (k1 + 2 k2 + 2 k3 + k4)`, in one order for every path (scalar, lanes, trace).
#[inline(always)]
pub fn rk4_combine(y: f64, h: f64, k: [f64; 4]) -> f64 {
    y + h / 6.0 * (k[0] + 2.0 * k[1] + 2.0 * k[2] + k[3])
}

/// Scratch for a Runge-Kutta step of a case's states.
struct Rk4 {
    y0: Vec<f64>,
    k: [Vec<f64>; 4],
}

impl Rk4 {
    fn new(n: usize) -> Rk4 {
        Rk4 { y0: vec![0.0; n], k: std::array::from_fn(|_| vec![0.0; n]) }
    }

    /// One classical Runge-Kutta step: the step code has run at the state (k1); it runs at
    /// y + h/2 k1, y + h/2 k2 and y + h k3 (each clamped to the states' bounds), and the
    /// states move by h/6 (k1 + 2 k2 + 2 k3 + k4). Leg quantities are constant in a step.
    fn step(&mut self, p: &Program, rates: &[(usize, usize, bool)], bounded: &[(usize, usize, usize)], slots: &mut [f64], h: f64) {
        let atm = p.atmospheres.as_slice();
        let rate = |slots: &[f64], r: usize, neg: bool| if neg { -slots[r] } else { slots[r] };
        for (j, &(s, r, neg)) in rates.iter().enumerate() {
            self.y0[j] = slots[s];
            self.k[0][j] = rate(slots, r, neg);
        }
        for stage in 1..4 {
            let f = if stage == 3 { h } else { 0.5 * h };
            for (j, &(s, _, _)) in rates.iter().enumerate() {
                slots[s] = self.y0[j] + f * self.k[stage - 1][j];
            }
            clamp_states(bounded, slots);
            p.step_code.run(slots, atm);
            for (j, &(_, r, neg)) in rates.iter().enumerate() {
                self.k[stage][j] = rate(slots, r, neg);
            }
        }
        for (j, &(s, _, _)) in rates.iter().enumerate() {
            slots[s] = rk4_combine(self.y0[j], h, [self.k[0][j], self.k[1][j], self.k[2][j], self.k[3][j]]);
        }
    }
}

/// The bounded states: (state slot, low bound slot, high bound slot).
fn bounded_states(p: &Program) -> Vec<(usize, usize, usize)> {
    p.states.iter().filter_map(|s| s.bounds.map(|(lo, hi)| (s.slot as usize, lo as usize, hi as usize))).collect()
}

/// Clamps each bounded state to its bounds (after the initial value and every update).
#[inline(always)]
fn clamp_states(bounded: &[(usize, usize, usize)], slots: &mut [f64]) {
    for &(s, lo, hi) in bounded {
        slots[s] = StateSpec::clamp(slots[s], slots[lo], slots[hi]);
    }
}

/// [`clamp_states`] over lanes.
fn clamp_lanes(bounded: &[(usize, usize, usize)], slots: &mut [Lane]) {
    for &(s, lo, hi) in bounded {
        let (l, h) = (slots[lo], slots[hi]);
        for ((x, lo), hi) in slots[s].iter_mut().zip(l).zip(h) {
            *x = StateSpec::clamp(*x, lo, hi);
        }
    }
}

/// Runs every case of the study, in parallel, results in case order.
pub fn run_study(study: &Study) -> Vec<CaseResult> {
    study
        .cases
        .par_iter()
        .map_init(Vec::new, |slots, c| run_case(&study.programs[c.program], &study.missions[c.mission], study.step, slots))
        .collect()
}

// ---------------------------------------------------------------- requirements

/// Where a case first failed a requirement of its pipeline: the requirement (index into
/// `Program::requires`), the leg (index into the mission's legs) and the mission time in
/// seconds at the start of that step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    pub require: usize,
    pub leg: usize,
    pub time: f64,
}

/// A pipeline's requirements split by when they can change, each list in declaration
/// order: at a step, the first false requirement of the list is the violation.
struct WatchLists {
    /// Every requirement: the mission's first step.
    all: Vec<(usize, u32)>,
    /// Per-leg and per-step ones: the first step of a leg.
    leg: Vec<(usize, u32)>,
    /// Per-step ones: every other step, and once more after the last step.
    step: Vec<(usize, u32)>,
}

impl WatchLists {
    fn new(p: &Program) -> WatchLists {
        let of = |keep: &dyn Fn(Var) -> bool| -> Vec<(usize, u32)> {
            p.requires.iter().enumerate().filter(|(_, r)| keep(r.var)).map(|(i, r)| (i, r.slot)).collect()
        };
        WatchLists { all: of(&|_| true), leg: of(&|v| v >= Var::Leg), step: of(&|v| v == Var::Step) }
    }

    /// The list to check at a step; `legs` counts the legs started so far.
    fn at(&self, legs: usize, first_step_of_leg: bool) -> &[(usize, u32)] {
        match (legs, first_step_of_leg) {
            (1, true) => &self.all,
            (_, true) => &self.leg,
            _ => &self.step,
        }
    }
}

/// Follows one case's requirements through its steps; the step loop calls [`Watch::leg`]
/// when a leg starts and [`Watch::step`] after each step's code, before the states move.
struct Watch {
    lists: WatchLists,
    /// Still looking: there are requirements and none has failed yet.
    on: bool,
    legs: usize,
    first_step: bool,
    time: f64,
    first: Option<Violation>,
}

impl Watch {
    fn new(p: &Program) -> Watch {
        Watch { lists: WatchLists::new(p), on: !p.requires.is_empty(), legs: 0, first_step: false, time: 0.0, first: None }
    }

    #[inline(always)]
    fn leg(&mut self) {
        self.legs += 1;
        self.first_step = true;
    }

    #[inline(always)]
    fn step(&mut self, slots: &[f64], h: f64) {
        if !self.on {
            return;
        }
        self.check(slots);
        self.first_step = false;
        self.time += h;
    }

    /// `steps` steps of `h` taken without a violation (by a compiled loop): the clock
    /// moves as [`Watch::step`] moves it, one addition a step.
    fn advance(&mut self, steps: u64, h: f64) {
        if self.on {
            for _ in 0..steps {
                self.time += h;
            }
        }
    }

    fn check(&mut self, slots: &[f64]) {
        let list = self.lists.at(self.legs, self.first_step);
        if let Some(&(require, _)) = list.iter().find(|(_, s)| slots[*s as usize] == 0.0) {
            self.first = Some(Violation { require, leg: self.legs - 1, time: self.time });
            self.on = false;
        }
    }

    /// The first violation, after checking the per-step requirements once more on the
    /// final states (the last step's update is not seen by any step's code). `step_code`
    /// runs on a copy, so the outputs read from `slots` are untouched.
    fn finish(mut self, slots: &[f64], step_code: impl FnOnce(&mut [f64])) -> Option<Violation> {
        if self.on && self.legs > 0 && !self.lists.step.is_empty() {
            let mut end = slots.to_vec();
            step_code(&mut end);
            self.first_step = false;
            self.check(&end);
        }
        self.first
    }
}

/// [`Watch`] for `LANES` designs at once: the same checks, lane by lane.
struct LaneWatch {
    lists: WatchLists,
    /// Lanes without a violation yet (0 when there are no requirements).
    open: usize,
    legs: usize,
    first_step: bool,
    /// Each lane's mission time: lanes part where an event leg ends them at different steps.
    time: [f64; LANES],
    first: [Option<Violation>; LANES],
}

impl LaneWatch {
    fn new(p: &Program) -> LaneWatch {
        let open = if p.requires.is_empty() { 0 } else { LANES };
        LaneWatch { lists: WatchLists::new(p), open, legs: 0, first_step: false, time: [0.0; LANES], first: [None; LANES] }
    }

    #[inline(always)]
    fn leg(&mut self) {
        self.legs += 1;
        self.first_step = true;
    }

    /// A step the lanes in `active` (all when None) take.
    #[inline(always)]
    fn step(&mut self, slots: &[Lane], h: f64, active: Option<&[bool; LANES]>) {
        if self.open == 0 {
            return;
        }
        self.check(slots, active);
        self.first_step = false;
        for l in 0..LANES {
            if active.is_none_or(|a| a[l]) {
                self.time[l] += h;
            }
        }
    }

    /// [`Watch::advance`] in every lane.
    fn advance(&mut self, steps: u64, h: f64) {
        if self.open > 0 {
            for t in &mut self.time {
                for _ in 0..steps {
                    *t += h;
                }
            }
        }
    }

    fn check(&mut self, slots: &[Lane], active: Option<&[bool; LANES]>) {
        let list = self.lists.at(self.legs, self.first_step);
        for &(require, s) in list {
            for (l, (first, v)) in self.first.iter_mut().zip(&slots[s as usize]).enumerate() {
                if first.is_none() && *v == 0.0 && active.is_none_or(|a| a[l]) {
                    *first = Some(Violation { require, leg: self.legs - 1, time: self.time[l] });
                    self.open -= 1;
                }
            }
        }
    }

    fn finish(mut self, slots: &[Lane], step_code: impl FnOnce(&mut [Lane])) -> [Option<Violation>; LANES] {
        if self.open > 0 && self.legs > 0 && !self.lists.step.is_empty() {
            let mut end = slots.to_vec();
            step_code(&mut end);
            self.first_step = false;
            self.check(&end, None);
        }
        self.first
    }
}

#[cfg(test)]
mod tests {
    use super::steps_of;

    #[test]
    fn whole_and_partial_steps() {
        assert_eq!(steps_of(60.0, 1.0), (60, 1.0));
        assert_eq!(steps_of(30.0, 1.0), (30, 1.0));
        let (n, last) = steps_of(2.5, 1.0);
        assert_eq!(n, 3);
        assert!((last - 0.5).abs() < 1e-12);
    }
}
