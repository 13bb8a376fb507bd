//! Design-space sweeps at run time: each point run over the sweep's missions (8 points at a
//! time as lanes), recorded, costed, constrained, streamed to `points.csv` in point order and
//! ranked. The plan itself comes from `crate::check::sweep`.
//!
//! Determinism: a point's values depend only on its index (`sample`), and results are
//! written in index order, so any thread count, `--shard` split or `--resume` produces the
//! same bytes.

use crate::check::pipeline::Program;
use crate::check::sweep::SweepPlan;
use crate::exec::Violation;
use crate::vm::{Lane, LANES};

pub mod optimize;
pub mod points;
pub mod run;
pub mod sample;
pub use points::{header, units};
pub use run::{merge, rank_file, run, RunOptions, RunSummary};

#[derive(Clone, Debug, PartialEq)]
pub struct PointRow {
    pub index: u64,
    pub values: Vec<f64>,
    pub cost: f64,
    pub violated: Vec<usize>,
}

/// Scratch space for evaluating points, reused across a chunk.
pub struct Evaluator<'a> {
    plan: &'a SweepPlan,
    slots: Vec<f64>,
    post: Vec<f64>,
    lanes: Vec<Lane>,
}

impl<'a> Evaluator<'a> {
    pub fn new(plan: &'a SweepPlan) -> Self {
        Evaluator { plan, slots: Vec::new(), post: Vec::new(), lanes: Vec::new() }
    }

    /// Evaluates points `first .. first + count` (count <= LANES) together, one lane each.
    /// Each row is bit-identical to [`Evaluator::eval`] of the same index.
    pub fn eval_batch(&mut self, first: u64, count: usize) -> Vec<PointRow> {
        let n = count.clamp(1, LANES);
        let points: Vec<(u64, Vec<f64>)> = (0..n as u64).map(|l| (first + l, self.plan.point(first + l))).collect();
        self.eval_lanes(&points)
    }

    /// Evaluates up to `LANES` points given by their varied values (SI), one lane each; the
    /// rows carry the given indices. Each row is bit-identical to [`Evaluator::eval_values`].
    /// Points of different variants run as separate lane batches, each with its program
    /// (a lane's bits do not depend on the other lanes), and come back in the given order.
    pub fn eval_lanes(&mut self, points: &[(u64, Vec<f64>)]) -> Vec<PointRow> {
        assert!(!points.is_empty() && points.len() <= LANES, "1 to {LANES} points per lane batch");
        if self.plan.variant_programs.is_empty() {
            return self.eval_program_lanes(&self.plan.program, points);
        }
        let variants: Vec<usize> = points.iter().map(|(_, v)| self.plan.variant_of(v)).collect();
        let mut rows: Vec<Option<PointRow>> = vec![None; points.len()];
        for (i, v) in variants.iter().enumerate() {
            if rows[i].is_some() {
                continue;
            }
            let group: Vec<usize> = (i..points.len()).filter(|j| variants[*j] == *v).collect();
            let batch: Vec<(u64, Vec<f64>)> = group.iter().map(|j| points[*j].clone()).collect();
            let done = self.eval_program_lanes(self.plan.program_of(*v), &batch);
            for (j, r) in group.into_iter().zip(done) {
                rows[j] = Some(r);
            }
        }
        rows.into_iter().map(|r| r.expect("every point is in its variant's batch")).collect()
    }

    /// [`Evaluator::eval_lanes`] of points that all run `program`.
    fn eval_program_lanes(&mut self, program: &Program, points: &[(u64, Vec<f64>)]) -> Vec<PointRow> {
        let p = self.plan;
        let n = points.len();
        // Spare lanes repeat the last point, so they compute ordinary numbers.
        let values: Vec<&[f64]> = (0..LANES).map(|l| points[l.min(n - 1)].1.as_slice()).collect();
        let mut mission_out: Vec<Vec<Lane>> = Vec::with_capacity(p.missions.len());
        let mut violations: Vec<[Option<Violation>; LANES]> = Vec::with_capacity(p.missions.len());
        for m in &p.missions {
            self.lanes.clear();
            self.lanes.extend(program.init.iter().map(|v| [*v; LANES]));
            for (k, (_, s)) in program.design_inputs.iter().enumerate() {
                for (l, vals) in values.iter().enumerate() {
                    self.lanes[*s as usize][l] = vals[p.inputs[k]];
                }
            }
            let (outs, viol) = crate::exec::run_mission_lanes(program, m, p.step, &mut self.lanes);
            mission_out.push(outs);
            violations.push(viol);
        }
        (0..n)
            .map(|l| {
                let outs: Vec<Vec<f64>> = mission_out.iter().map(|mo| mo.iter().map(|lane| lane[l]).collect()).collect();
                let failed: Vec<Option<usize>> = violations.iter().map(|v| v[l].map(|x| x.require)).collect();
                self.post_row(points[l].0, values[l], &outs, &failed)
            })
            .collect()
    }

    /// Records, cost and constraints of one point from its mission outputs (SI) and the
    /// pipeline requirement each mission failed first, if any.
    fn post_row(&mut self, index: u64, values: &[f64], mission_outputs: &[Vec<f64>], failed: &[Option<usize>]) -> PointRow {
        let p = self.plan;
        self.post.clear();
        self.post.extend_from_slice(&p.post_init);
        for (s, v) in p.post_inputs.iter().zip(values) {
            if let Some(s) = s {
                self.post[*s as usize] = *v;
            }
        }
        p.post_design.run(&mut self.post, &p.program.atmospheres);
        for (mi, outs) in mission_outputs.iter().enumerate() {
            for (s, v) in p.post_mission_slots[mi].iter().zip(outs) {
                self.post[*s as usize] = *v;
            }
        }
        p.post_results.run(&mut self.post, &p.program.atmospheres);
        let mut row = Vec::with_capacity(values.len() + p.records.len());
        for (v, spec) in values.iter().zip(&p.vary) {
            row.push(show(*v, spec.scale, spec.offset));
        }
        for c in &p.records {
            row.push(show(self.post[c.slot as usize], c.scale, c.offset));
        }
        let cost = show(self.post[p.cost.slot as usize], p.cost.scale, p.cost.offset);
        let mut violated: Vec<usize> =
            p.constraints.iter().enumerate().filter(|(_, (_, s))| self.post[*s as usize] == 0.0).map(|(i, _)| i).collect();
        let nreq = p.program.requires.len();
        violated.extend(failed.iter().enumerate().filter_map(|(mi, f)| f.map(|r| p.constraints.len() + mi * nreq + r)));
        PointRow { index, values: row, cost, violated }
    }

    /// Evaluates one point, one mission after another (the reference for `eval_batch`).
    pub fn eval(&mut self, index: u64) -> PointRow {
        let values = self.plan.point(index);
        self.eval_values(index, &values)
    }

    /// Evaluates the design with the given varied values (SI), labelled `index`.
    pub fn eval_values(&mut self, index: u64, values: &[f64]) -> PointRow {
        let p = self.plan;
        let program = p.program_of(p.variant_of(values));
        let mut outs = Vec::with_capacity(p.missions.len());
        let mut failed = Vec::with_capacity(p.missions.len());
        for m in &p.missions {
            self.slots.clear();
            self.slots.extend_from_slice(&program.init);
            for ((_, s), k) in program.design_inputs.iter().zip(&p.inputs) {
                self.slots[*s as usize] = values[*k];
            }
            let r = crate::exec::run_design(program, m, p.step, &mut self.slots);
            outs.push(r.mission);
            failed.push(r.violation.map(|v| v.require));
        }
        self.post_row(index, values, &outs, &failed)
    }
}

impl SweepPlan {
    /// The variant a point's values select: its index among the programs (the first
    /// variant `vary` the outermost, as in a grid); 0 without variants.
    pub fn variant_of(&self, values: &[f64]) -> usize {
        let variants = self.vary.iter().zip(values).filter_map(|(s, v)| s.variant.as_ref().map(|x| (x, *v)));
        variants.fold(0, |acc, (x, v)| acc * x.len() + x.level_of(v))
    }

    /// The program of variant `v` ([`SweepPlan::variant_of`]).
    pub fn program_of(&self, v: usize) -> &Program {
        if v == 0 {
            &self.program
        } else {
            &self.variant_programs[v - 1]
        }
    }

    /// The text of varied value `v` of `vary` number `k` in the tables: a table variant's
    /// path as written or a count; None for a number (or a column past the varied ones).
    pub fn level_text(&self, k: usize, v: f64) -> Option<String> {
        Some(self.vary.get(k)?.variant.as_ref()?.text(v))
    }
}

fn show(v: f64, scale: f64, offset: f64) -> f64 {
    if scale == 1.0 && offset == 0.0 {
        v
    } else {
        (v - offset) / scale
    }
}
