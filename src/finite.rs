//! A run whose outputs are not finite is an error, located at the expression that made the
//! value non-finite: the first op in the output's data flow that turned finite operands into
//! an infinity or a NaN (a division by zero, the square root of a negative number, an
//! overflow), found by running the case again op by op.

use std::collections::{HashMap, HashSet};

use crate::check::{Program, Study};
use crate::diag::{Diagnostic, Span};
use crate::exec::{steps_of, CaseResult};
use crate::numfmt::shortest;
use crate::syntax::ast::Reduction;
use crate::vm;

/// At most this many cases are traced: the first few say what is wrong.
const MAX_REPORTS: usize = 5;

/// E0480 for each (program, output) whose value is not finite in some case (the first case
/// it happens in), located where the value went non-finite.
pub fn check(study: &Study, results: &[CaseResult]) -> Vec<Diagnostic> {
    let mut reported: HashSet<(usize, usize)> = HashSet::new();
    let mut out = Vec::new();
    for (case, r) in study.cases.iter().zip(results) {
        let p = &study.programs[case.program];
        let rows = r.legs.iter().map(|row| row.as_slice()).chain([r.mission.as_slice()]);
        let Some(o) = rows.flat_map(|row| row.iter().enumerate()).find(|(_, v)| !v.is_finite()).map(|(i, _)| i) else {
            continue;
        };
        if !reported.insert((case.program, o)) {
            continue;
        }
        if out.len() == MAX_REPORTS {
            break;
        }
        let what = format!("{} / {} / {}", case.case, case.geometry, study.missions[case.mission].name);
        out.push(diagnose(p, &study.missions[case.mission], study.step, o, &what));
    }
    out
}

/// Where one op of the program sits: (code list, index) in `lane_code`.
type At = (usize, usize);

/// What the trace found: the op that went non-finite, or an Euler update that overflowed.
enum Origin {
    /// A constant folded when the study was checked.
    Constant {
        span: Span,
        value: f64,
    },
    Op {
        at: At,
        value: f64,
        operands: Vec<f64>,
    },
    Integration {
        state: usize,
        value: f64,
    },
    Reduction,
}

fn diagnose(p: &Program, m: &crate::check::MissionData, dt: f64, output: usize, what: &str) -> Diagnostic {
    let o = &p.outputs[output];
    let cone = cone(p, output);
    let (origin, when) = trace(p, m, dt, &cone);
    let mut d = Diagnostic::error("E0480", format!("output `{}` is not finite in case {what}", o.name));
    let place = |span: Option<Span>| span.unwrap_or(o.span);
    d = match origin {
        Origin::Constant { span, value } => d.at(span).label(format!("this is {} for every case of the program", shortest(value))),
        Origin::Op { at, value, operands } => {
            let shown: Vec<String> = operands.iter().map(|v| shortest(*v)).collect();
            d.at(place(p.op_spans[at.0][at.1])).label(format!(
                "this is {} {when}, from the finite value{} {}",
                shortest(value),
                plural(shown.len()),
                shown.join(", ")
            ))
        }
        Origin::Integration { state, value } => {
            let s = &p.states[state];
            let rate_span = s.rate.and_then(|r| writer(p, r)).and_then(|at| p.op_spans[at.0][at.1]);
            d.at(place(rate_span)).label(format!("integrating this rate takes state `{}` to {} {when}", s.name, shortest(value)))
        }
        Origin::Reduction => d.at(o.span).label(format!("the {} of finite values overflows", reduction_name(o.reduction))),
    };
    if d.span != Some(o.span) {
        d = d.note(o.span, format!("output `{}` reads it", o.name));
    }
    d.hint("look for a division by zero, the square root or logarithm of a negative number, or a value beyond about 1.8e308 in SI units")
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

fn reduction_name(r: Reduction) -> &'static str {
    match r {
        Reduction::Sum => "sum",
        Reduction::Mean => "mean",
        Reduction::Integral => "integral",
        _ => "reduction",
    }
}

/// The op that writes `slot`, if one does.
fn writer(p: &Program, slot: u32) -> Option<At> {
    (0..3).find_map(|k| p.lane_code[k].ops().iter().position(|op| vm::writes(op).contains(&slot)).map(|i| (k, i)))
}

/// Every slot the output depends on: through ops, and from a state to its rate and initial
/// value.
fn cone(p: &Program, output: usize) -> HashSet<u32> {
    let mut writers: HashMap<u32, At> = HashMap::new();
    for k in 0..3 {
        for (i, op) in p.lane_code[k].ops().iter().enumerate() {
            for w in vm::writes(op) {
                writers.entry(w).or_insert((k, i));
            }
        }
    }
    let state_of: HashMap<u32, usize> = p.states.iter().enumerate().map(|(i, s)| (s.slot, i)).collect();
    let o = &p.outputs[output];
    let mut todo = vec![o.state.map_or(o.slot, |si| p.states[si].slot)];
    let mut seen = HashSet::new();
    while let Some(s) = todo.pop() {
        if !seen.insert(s) {
            continue;
        }
        if let Some(&(k, i)) = writers.get(&s) {
            todo.extend(vm::reads(&p.lane_code[k].ops()[i]));
        }
        if let Some(&si) = state_of.get(&s) {
            todo.push(p.states[si].init);
            todo.extend(p.states[si].rate);
        }
    }
    seen
}

/// Runs the case op by op until a value of the cone goes non-finite from finite operands.
/// Returns the origin and when it happened ("at leg 2 (climb), step 3").
fn trace(p: &Program, m: &crate::check::MissionData, dt: f64, cone: &HashSet<u32>) -> (Origin, String) {
    let atm = p.atmospheres.as_slice();
    let mut slots = p.init.clone();
    if let Some(&(slot, span)) = p.nonfinite_consts.iter().find(|(s, _)| cone.contains(s)) {
        return (Origin::Constant { span, value: slots[slot as usize] }, String::new());
    }
    let run = |k: usize, slots: &mut Vec<f64>| -> Option<Origin> {
        for (i, op) in p.lane_code[k].ops().iter().enumerate() {
            let v = vm::eval(op, slots, atm)?;
            let operands: Vec<f64> = vm::reads(op).iter().map(|r| slots[*r as usize]).collect();
            let d = op.dst();
            slots[d as usize] = v;
            if !v.is_finite() && cone.contains(&d) && operands.iter().all(|x| x.is_finite()) {
                return Some(Origin::Op { at: (k, i), value: v, operands });
            }
        }
        None
    };
    if let Some(o) = run(0, &mut slots) {
        return (o, "for this design".into());
    }
    for s in &p.states {
        slots[s.slot as usize] = slots[s.init as usize];
    }
    for leg in &m.legs {
        let when = |step: Option<u64>| match step {
            None => format!("in leg {} ({})", leg.index, leg.kind.name()),
            Some(k) => format!("in leg {} ({}), step {}", leg.index, leg.kind.name(), k + 1),
        };
        for (slot, v) in p.leg_slots.iter().zip(leg.values()) {
            slots[*slot as usize] = v;
        }
        if let Some(o) = run(1, &mut slots) {
            return (o, when(None));
        }
        let (n, last_dt) = steps_of(leg.duration, dt);
        for k in 0..n {
            let h = if k + 1 == n { last_dt } else { dt };
            if let Some(o) = run(2, &mut slots) {
                return (o, when(Some(k)));
            }
            let incr: Vec<f64> = p
                .states
                .iter()
                .map(|s| s.rate.map_or(0.0, |r| if s.negate { -(slots[r as usize] * h) } else { slots[r as usize] * h }))
                .collect();
            for (si, s) in p.states.iter().enumerate() {
                let old = slots[s.slot as usize];
                let new = old + incr[si];
                slots[s.slot as usize] = new;
                if !new.is_finite() && old.is_finite() && cone.contains(&s.slot) {
                    return (Origin::Integration { state: si, value: new }, when(Some(k)));
                }
            }
        }
    }
    (Origin::Reduction, String::new())
}
