//! `rdaa optimize`: a deterministic search of a sweep's design space for the feasible design
//! of least cost.
//!
//! A `sweep` item already declares what an optimizer needs: the design variables and their
//! bounds (`vary`), the objective (`cost`) and the constraints. `rdaa sweep` samples that
//! space; this module searches it:
//! 1. a Latin hypercube of `starts` designs (seeded) is evaluated;
//! 2. from each of the `searches` best feasible ones, a pattern search with an extreme
//!    barrier runs. It polls a step of +-delta along each column of an orthogonal basis of
//!    the continuous variables (each range scaled to [0, 1]; the basis turns from poll to
//!    poll) and the next level up and down of each listed variable. It moves to the best
//!    poll point that lowers the cost and doubles delta (up to 1/4), or after two failed
//!    polls halves it. When delta falls below `tol` the search restarts from its best
//!    design with the full step, as long as the last restart gained more than 0.01 %.
//!    Each search may spend an equal share of the evaluations the starts left.
//!
//! Infeasible designs and NaN costs count as +inf, so a search never leaves the feasible
//! region. Every batch of designs is evaluated in parallel, and each choice depends only on
//! the values (ties go to the earlier poll point), so the result and the trace are the same
//! for any thread count. Designs are remembered by their values and never evaluated twice.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::sample::{mix, permute, unit_f64};
use super::{Evaluator, PointRow};
use crate::check::sweep::{Levels, Sampling, SweepPlan};
use crate::check::variant::Variant;
use crate::output::{Cell, Table};
use crate::vm::LANES;

pub struct Options {
    /// Latin hypercube designs evaluated before the searches.
    pub starts: u64,
    /// Pattern searches, from the best distinct feasible starts.
    pub searches: usize,
    /// Evaluation budget over all phases.
    pub max_evals: u64,
    /// Smallest poll step, as a fraction of each continuous variable's range.
    pub tol: f64,
    pub seed: u64,
}

/// One design variable, as the search sees it.
#[derive(Clone, Debug)]
enum Var {
    /// Searched over [lo, hi] through u in [0, 1].
    Continuous { lo: f64, hi: f64 },
    /// One of these values (sorted, distinct), searched by index.
    Listed(Vec<f64>),
}

/// One evaluated design of the trace.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// 0 for the starting sample, then the search number from 1.
    pub phase: usize,
    pub row: PointRow,
}

/// The outcome of one pattern search.
#[derive(Clone, Debug)]
pub struct Search {
    pub start: u64,
    /// The evaluation number of the best design found.
    pub best: u64,
    pub iterations: u64,
    /// The last poll step (a fraction of the ranges).
    pub delta: f64,
    /// Why it stopped.
    pub stop: &'static str,
    /// Each move as (evaluations done when it was made, the new best evaluation). The best
    /// may be a design an earlier search evaluated, so the trace's `search` column alone
    /// does not give a search's progress.
    pub moves: Vec<(u64, u64)>,
}

pub struct Outcome {
    /// Every evaluation, in order (a design evaluated twice appears once).
    pub trace: Vec<Evaluation>,
    pub searches: Vec<Search>,
    /// The evaluation number of the best feasible design, if any was found.
    pub best: Option<u64>,
}

/// The objective the search minimises: the cost, or +inf where a constraint is violated or
/// the cost is not a number.
fn objective(r: &PointRow) -> f64 {
    if r.violated.is_empty() && !r.cost.is_nan() {
        r.cost
    } else {
        f64::INFINITY
    }
}

/// A position in the search space: u in [0, 1] per continuous variable, a level index per
/// listed one.
type Position = Vec<f64>;

struct Searcher<'a> {
    plan: &'a SweepPlan,
    vars: Vec<Var>,
    trace: Vec<Evaluation>,
    seen: HashMap<Vec<u64>, u64>,
    /// The trace length at which the current phase must stop (the whole budget, or a
    /// search's share of it).
    limit: u64,
    seed: u64,
    /// Set from outside (Ctrl-C in Python) to end the search early; its outcome is then
    /// dropped.
    stop: &'a AtomicBool,
}

/// Starting designs made and evaluated at a time.
const START_BLOCK: u64 = 4096;

impl<'a> Searcher<'a> {
    /// The `i`-th of the `n` designs of the starting Latin hypercube: a pure function of `i`,
    /// `n` and the seed.
    fn start_position(&self, i: u64, n: u64) -> Position {
        self.vars
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let key = mix(self.seed.wrapping_add(k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
                let u = (permute(i, n, key) as f64 + unit_f64(mix(key ^ i))) / n as f64;
                match v {
                    Var::Continuous { .. } => u,
                    Var::Listed(levels) => ((u * levels.len() as f64) as usize).min(levels.len() - 1) as f64,
                }
            })
            .collect()
    }

    fn values(&self, x: &Position) -> Vec<f64> {
        self.vars
            .iter()
            .zip(x)
            .map(|(v, &u)| match v {
                Var::Continuous { lo, hi } => {
                    if u >= 1.0 {
                        *hi
                    } else {
                        lo + u * (hi - lo)
                    }
                }
                Var::Listed(levels) => levels[u as usize],
            })
            .collect()
    }

    fn budget_left(&self) -> u64 {
        if self.stopped() {
            return 0;
        }
        self.limit.saturating_sub(self.trace.len() as u64)
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Evaluates the positions not seen before (as far as the budget allows), in parallel,
    /// and returns the evaluation number of each position, or None past the budget.
    fn evaluate(&mut self, phase: usize, xs: &[Position]) -> Vec<Option<u64>> {
        if self.stopped() {
            return vec![None; xs.len()];
        }
        let mut fresh: Vec<(u64, Vec<f64>)> = Vec::new();
        let mut ids = Vec::with_capacity(xs.len());
        for x in xs {
            let values = self.values(x);
            let key: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
            if let Some(&id) = self.seen.get(&key) {
                ids.push(Some(id));
            } else if (fresh.len() as u64) < self.budget_left() {
                let id = self.trace.len() as u64 + fresh.len() as u64;
                self.seen.insert(key, id);
                fresh.push((id, values));
                ids.push(Some(id));
            } else {
                ids.push(None);
            }
        }
        let (plan, stop) = (self.plan, self.stop);
        // A stop is looked for before each lane batch, so that a large block of starting
        // designs ends within a moment; what was evaluated then is dropped, with the rest.
        let rows: Vec<Option<Vec<PointRow>>> = fresh
            .par_chunks(LANES)
            .map_init(|| Evaluator::new(plan), |ev, chunk| (!stop.load(Ordering::Relaxed)).then(|| ev.eval_lanes(chunk)))
            .collect();
        if rows.iter().any(Option::is_none) {
            for (_, values) in &fresh {
                self.seen.remove(&values.iter().map(|v| v.to_bits()).collect::<Vec<u64>>());
            }
            return vec![None; xs.len()];
        }
        self.trace.extend(rows.into_iter().flatten().flatten().map(|row| Evaluation { phase, row }));
        ids
    }

    fn cost_of(&self, id: u64) -> f64 {
        objective(&self.trace[id as usize].row)
    }

    /// The poll points around `x` at step `delta`, in a fixed order: plus and minus each
    /// column of an orthogonal basis of the continuous variables, then the listed variables'
    /// neighbouring levels. The first poll of a search uses the coordinate axes; later ones a
    /// Householder reflection I - 2vv'/v'v of the axes, with v hashed from `turn`, so that
    /// over the iterations the directions cover every orientation and the search can creep
    /// along a constraint boundary that no axis follows (as in OrthoMADS).
    fn poll(&self, x: &Position, delta: f64, turn: Option<u64>) -> Vec<Position> {
        let cont: Vec<usize> = (0..self.vars.len()).filter(|&k| matches!(self.vars[k], Var::Continuous { .. })).collect();
        let n = cont.len();
        let mut basis: Vec<Vec<f64>> = (0..n).map(|j| (0..n).map(|i| if i == j { 1.0 } else { 0.0 }).collect()).collect();
        if let (Some(t), true) = (turn, n > 1) {
            let v: Vec<f64> = (0..n as u64).map(|i| 2.0 * unit_f64(mix(t ^ (i << 48))) - 1.0).collect();
            let vv: f64 = v.iter().map(|a| a * a).sum();
            if vv > 0.0 {
                for (j, col) in basis.iter_mut().enumerate() {
                    for (i, c) in col.iter_mut().enumerate() {
                        *c -= 2.0 * v[i] * v[j] / vv;
                    }
                    // Scale so the largest component is 1: a step of delta moves delta along
                    // the direction's main axis.
                    let m = col.iter().fold(0.0f64, |m, c| m.max(c.abs()));
                    col.iter_mut().for_each(|c| *c /= m);
                }
            }
        }
        let mut out = Vec::with_capacity(2 * self.vars.len());
        for col in &basis {
            for sign in [1.0, -1.0] {
                let mut y = x.clone();
                for (i, &k) in cont.iter().enumerate() {
                    y[k] = (x[k] + sign * delta * col[i]).clamp(0.0, 1.0);
                }
                if y != *x {
                    out.push(y);
                }
            }
        }
        for (k, v) in self.vars.iter().enumerate() {
            if let Var::Listed(levels) = v {
                for c in [x[k] + 1.0, x[k] - 1.0] {
                    if c >= 0.0 && c < levels.len() as f64 {
                        let mut y = x.clone();
                        y[k] = c;
                        out.push(y);
                    }
                }
            }
        }
        out
    }

    fn pattern_search(&mut self, phase: usize, start: (Position, u64), tol: f64) -> Search {
        let (mut x, mut best) = start.clone();
        let mut delta = 0.25;
        let mut iterations = 0;
        let mut failed_at_delta = 0;
        let mut restarted_at = best;
        let mut moves = Vec::new();
        let continuous = self.vars.iter().any(|v| matches!(v, Var::Continuous { .. }));
        let stop = loop {
            if self.budget_left() == 0 {
                break "evaluation budget spent";
            }
            let turn = (iterations > 0).then(|| mix(self.seed ^ (phase as u64) << 40 ^ iterations));
            iterations += 1;
            let polls = self.poll(&x, delta, turn);
            if polls.is_empty() {
                break "nothing to vary";
            }
            let ids = self.evaluate(phase, &polls);
            let mut moved = false;
            for (y, id) in polls.into_iter().zip(ids) {
                if let Some(id) = id {
                    if self.cost_of(id) < self.cost_of(best) {
                        x = y;
                        best = id;
                        moved = true;
                    }
                }
            }
            if moved {
                moves.push((self.trace.len() as u64, best));
                // A success suggests a longer step may pay too.
                delta = (2.0 * delta).min(0.25);
                failed_at_delta = 0;
            } else {
                if !continuous {
                    break "no listed neighbour is better";
                }
                // A failed poll is tried once more in other directions before the step
                // halves: near a constraint boundary the directions that still descend form
                // a narrow cone (measured on tests/fixtures/optimize and the UAV sweep over
                // five seeds, this gave the most consistent optima).
                failed_at_delta += 1;
                if failed_at_delta == 2 {
                    failed_at_delta = 0;
                    delta /= 2.0;
                    // (A tolerance of 0 or NaN still ends: at the resolution of f64.)
                    if delta < tol.max(f64::EPSILON) {
                        // Converged. A search that stalls early on a curved boundary often
                        // gets going again from the full step, so restart while a restart
                        // gains more than 0.01 % of the cost.
                        let (now, then) = (self.cost_of(best), self.cost_of(restarted_at));
                        // (A NaN gain is no gain: `partial_cmp` is then None.)
                        if (then - now).partial_cmp(&(1e-4 * now.abs())) != Some(std::cmp::Ordering::Greater) {
                            break "poll step below tolerance";
                        }
                        restarted_at = best;
                        delta = 0.25;
                    }
                }
            }
        };
        Search { start: start.1, best, iterations, delta, stop, moves }
    }
}

/// The seed of the starting sample when none is given: the sweep's own, else 1.
pub fn default_seed(plan: &SweepPlan) -> u64 {
    match plan.sampling {
        Sampling::Random { seed, .. } | Sampling::Latin { seed, .. } => seed,
        Sampling::Grid => 1,
    }
}

/// Runs the whole search. Deterministic for a given plan and options.
pub fn optimize(plan: &SweepPlan, o: &Options) -> Outcome {
    let never = AtomicBool::new(false);
    search(plan, o, &never)
}

/// [`optimize`], ended early when `stop` is set (by another thread): None then, and
/// otherwise the same outcome, bit for bit.
pub fn optimize_until(plan: &SweepPlan, o: &Options, stop: &AtomicBool) -> Option<Outcome> {
    let outcome = search(plan, o, stop);
    (!stop.load(Ordering::SeqCst)).then_some(outcome)
}

fn search(plan: &SweepPlan, o: &Options, stop: &AtomicBool) -> Outcome {
    let vars: Vec<Var> = plan
        .vary
        .iter()
        .map(|v| match &v.levels {
            Levels::List(listed) => {
                let mut levels = listed.clone();
                levels.sort_by(f64::total_cmp);
                levels.dedup();
                Var::Listed(levels)
            }
            range => {
                let (a, b) = (range.first(), range.last());
                Var::Continuous { lo: a.min(b), hi: a.max(b) }
            }
        })
        .collect();
    let mut s = Searcher { plan, vars, trace: Vec::new(), seen: HashMap::new(), limit: o.max_evals, seed: o.seed, stop };
    // Phase 0: a Latin hypercube over the whole space, made and evaluated a block at a time
    // so that memory follows the evaluations done, not the number asked for.
    let n = o.starts.max(1);
    let mut ranked: Vec<(Position, u64)> = Vec::new();
    let mut i = 0;
    while i < n && s.budget_left() > 0 {
        let block: Vec<Position> = (i..n.min(i + START_BLOCK)).map(|i| s.start_position(i, n)).collect();
        i += block.len() as u64;
        let ids = s.evaluate(0, &block);
        ranked.extend(block.into_iter().zip(ids).filter_map(|(x, id)| id.map(|id| (x, id))).filter(|(_, id)| s.cost_of(*id).is_finite()));
    }
    // The best distinct feasible starts, cheapest first (ties: earlier).
    ranked.sort_by(|a, b| s.cost_of(a.1).total_cmp(&s.cost_of(b.1)).then(a.1.cmp(&b.1)));
    ranked.dedup_by_key(|(_, id)| *id);
    let mut searches = Vec::new();
    // Each search may spend an equal share of what the starts left of the budget, plus
    // what the searches before it left unspent.
    let chosen: Vec<(Position, u64)> = ranked.into_iter().take(o.searches).collect();
    let count = chosen.len() as u64;
    for (k, start) in chosen.into_iter().enumerate() {
        let left = o.max_evals.saturating_sub(s.trace.len() as u64);
        s.limit = s.trace.len() as u64 + left / (count - k as u64);
        searches.push(s.pattern_search(k + 1, start, o.tol));
    }
    let best = s
        .trace
        .iter()
        .enumerate()
        .filter(|(_, e)| objective(&e.row).is_finite())
        .min_by(|a, b| objective(&a.1.row).total_cmp(&objective(&b.1.row)).then(a.0.cmp(&b.0)))
        .map(|(i, _)| i as u64);
    Outcome { trace: s.trace, searches, best }
}

#[derive(serde::Serialize)]
struct Manifest<'a> {
    sweep: &'a str,
    fingerprint: String,
    starts: u64,
    searches_asked: usize,
    max_evals: u64,
    tol: f64,
    seed: u64,
    evaluations: usize,
    /// The evaluation number of the best feasible design (None: no feasible design found).
    best: Option<u64>,
    columns: Vec<String>,
    units: Vec<String>,
    searches: Vec<SearchJson>,
}

#[derive(serde::Serialize)]
struct SearchJson {
    start: u64,
    best: u64,
    cost: f64,
    iterations: u64,
    delta: f64,
    stop: &'static str,
    /// [evaluations done, new best evaluation] per move.
    moves: Vec<(u64, u64)>,
}

/// `lead` and then the columns of `points.csv` after its index, with their units.
fn columns(plan: &SweepPlan, lead: &[&str]) -> Vec<(String, String)> {
    let rest = super::points::header_fields(plan).into_iter().zip(super::units(plan)).skip(1);
    lead.iter().map(|s| (s.to_string(), String::new())).chain(rest).collect()
}

/// One evaluation as a row of `optimum.csv` or `trace.csv`: `lead` first, then the cells
/// of its `points.csv` row after the index.
fn row(plan: &SweepPlan, lead: &[u64], r: &PointRow) -> Vec<Cell> {
    let names: Vec<String> = r.violated.iter().map(|i| plan.constraint_name(*i)).collect();
    let lead = lead.iter().map(|&n| Cell::Int(n as i64));
    let text = |k: usize, v: f64| match plan.vary.get(k).and_then(|s| s.variant.as_ref()) {
        Some(Variant::Table { .. }) => Cell::Text(plan.level_text(k, v).unwrap_or_default()),
        Some(Variant::Count { .. }) => Cell::Int(v as i64),
        None => Cell::Num(v),
    };
    let values = r.values.iter().enumerate().map(|(k, &v)| text(k, v)).chain([Cell::Num(r.cost)]);
    lead.chain(values).chain([Cell::Int(r.violated.is_empty() as i64), Cell::Text(names.join(";"))]).collect()
}

/// The tables of `optimum.csv` (the best feasible design, or no row) and `trace.csv`
/// (every evaluation, with the search it belongs to, 0 for the starting sample), with the
/// unit of each column: the values the files hold, for programs that embed rdaa.
pub fn tables(plan: &SweepPlan, out: &Outcome) -> (Table, Table) {
    let best = out.best.map(|b| &out.trace[b as usize].row);
    let optimum = Table { columns: columns(plan, &["evaluation"]), rows: best.iter().map(|r| row(plan, &[r.index], r)).collect() };
    let trace = Table {
        columns: columns(plan, &["evaluation", "search"]),
        rows: out.trace.iter().map(|e| row(plan, &[e.row.index, e.phase as u64], &e.row)).collect(),
    };
    (optimum, trace)
}

/// The text of `optimize.json`: the options, the searches and the best evaluation.
pub fn manifest(plan: &SweepPlan, o: &Options, out: &Outcome) -> Result<Vec<u8>, String> {
    let (columns, units) = columns(plan, &["evaluation"]).into_iter().unzip();
    let manifest = Manifest {
        sweep: &plan.name,
        fingerprint: format!("{:016x}", plan.fingerprint),
        starts: o.starts,
        searches_asked: o.searches,
        max_evals: o.max_evals,
        tol: o.tol,
        seed: o.seed,
        evaluations: out.trace.len(),
        best: out.best,
        columns,
        units,
        searches: out
            .searches
            .iter()
            .map(|s| SearchJson {
                start: s.start,
                best: s.best,
                cost: out.trace[s.best as usize].row.cost,
                iterations: s.iterations,
                delta: s.delta,
                stop: s.stop,
                moves: s.moves.clone(),
            })
            .collect(),
    };
    let mut json = serde_json::to_vec_pretty(&manifest).map_err(|e| e.to_string())?;
    json.push(b'\n');
    Ok(json)
}

/// `optimum.csv`, `trace.csv` and `optimize.json`, written as one set.
pub fn write(plan: &SweepPlan, o: &Options, out: &Outcome, dir: &std::path::Path) -> Result<Vec<std::path::PathBuf>, String> {
    let (optimum, trace) = tables(plan, out);
    let files = [
        ("optimum.csv", crate::output::to_csv(&optimum)),
        ("trace.csv", crate::output::to_csv(&trace)),
        ("optimize.json", manifest(plan, o, out)?),
    ];
    crate::output::write_atomically(dir, &files)
}

/// A short report of the outcome for the terminal.
pub fn report(plan: &SweepPlan, out: &Outcome) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let starts = out.trace.iter().filter(|e| e.phase == 0).count();
    let feasible = out.trace.iter().filter(|e| e.phase == 0 && objective(&e.row).is_finite()).count();
    let plural = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let _ = writeln!(
        s,
        "optimize {}: {} ({}, {feasible} feasible; {})",
        plan.name,
        plural(out.trace.len(), "evaluation", "evaluations"),
        plural(starts, "starting design", "starting designs"),
        plural(out.searches.len(), "pattern search", "pattern searches")
    );
    for (k, r) in out.searches.iter().enumerate() {
        let _ = writeln!(
            s,
            "  search {}: from evaluation {} to {}, cost {} after {} polls ({})",
            k + 1,
            r.start,
            r.best,
            with_unit(out.trace[r.best as usize].row.cost, &plan.cost.unit),
            r.iterations,
            r.stop
        );
    }
    let Some(b) = out.best else {
        let _ = writeln!(s, "no feasible design found: every design tried violates a constraint (see trace.csv)");
        return s;
    };
    let r = &out.trace[b as usize].row;
    let _ = writeln!(s, "best feasible design: evaluation {b}");
    let names = plan.vary.iter().map(|v| (&v.name, &v.unit)).chain(plan.records.iter().map(|c| (&c.name, &c.unit)));
    let width = plan.vary.iter().map(|v| v.name.len()).chain(plan.records.iter().map(|c| c.name.len())).max().unwrap_or(4).max(4);
    for (k, ((name, unit), v)) in names.zip(&r.values).enumerate() {
        let shown = plan.level_text(k, *v).unwrap_or_else(|| with_unit(*v, unit));
        let _ = writeln!(s, "  {name:<width$}  {shown}");
    }
    let _ = writeln!(s, "  {:<width$}  {}", "cost", with_unit(r.cost, &plan.cost.unit));
    s
}

fn with_unit(v: f64, unit: &str) -> String {
    match unit {
        "" | "1" => sig(v),
        u => format!("{} {u}", sig(v)),
    }
}

/// Six significant digits, for reading (the files keep every digit); whole numbers as such.
fn sig(v: f64) -> String {
    if !v.is_finite() || (v.fract() == 0.0 && v.abs() < 1e15) {
        return format!("{v}");
    }
    let digits = (5 - v.abs().log10().floor() as i32).max(0) as usize;
    if !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:.5e}")
    } else {
        format!("{v:.digits$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> SweepPlan {
        let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/optimize/quadratic.rdaa"));
        let (world, diags) = crate::loader::load(path, &crate::loader::SearchPath::new(&[], Some(path)));
        assert!(diags.is_empty(), "{diags:?}");
        crate::check::sweep(&world, Some("constrained")).0.expect("the fixture's sweep is planned")
    }

    /// A flag never set changes nothing; a flag set ends the search with no outcome.
    #[test]
    fn a_stop_drops_the_outcome_and_no_stop_changes_nothing() {
        let p = plan();
        let o = Options { starts: 16, searches: 2, max_evals: 200, tol: 1e-6, seed: 1 };
        let whole = optimize(&p, &o);
        assert_eq!(whole.trace.len(), 200);
        let never = AtomicBool::new(false);
        let same = optimize_until(&p, &o, &never).expect("not stopped");
        assert_eq!(tables(&p, &same), tables(&p, &whole));
        assert!(optimize_until(&p, &o, &AtomicBool::new(true)).is_none());
    }
}
