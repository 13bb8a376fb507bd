//! Requirements: `require NAME: CONDITION`.
//!
//! - In a pipeline the condition is compiled into the pipeline's own code, at whatever
//!   variability it has; the executor (`exec::Watch`) reads its slot at every step and
//!   remembers the first one that is false.
//! - In a study the condition is over the mission-level outputs of each case (SI values,
//!   units checked). Each program gets a small program of its own whose inputs are its
//!   outputs, evaluated once per case after the run.
//! - In a sweep the condition joins the constraints: it is compiled into the sweep's post
//!   program, over the same `mission.output` names, and a pipeline's own requirements make a
//!   point infeasible too (named `mission.requirement` in `points.csv`).
//!
//! Codes: E0700 not a condition, E0701 a study requirement reads no output, E0702 a name
//! used twice, E0703 a study requirement named like one of its pipelines', E0704 (warning) a
//! plain number compared with a `%`-like output.

use std::collections::HashMap;
use std::sync::Arc;

use crate::atmosphere::Atmosphere;
use crate::check::expr::{show_ty, Builder, Operand, Scope, Ty, Val, Var, CONSTANTS};
use crate::check::pipeline::{OutputSpec, Program};
use crate::check::sweep::SweepPlan;
use crate::check::Context;
use crate::diag::{Diagnostic, Span};
use crate::syntax::ast::{self, BinOp, Expr, ExprKind, PipelineMember};
use crate::vm::Code;

/// A pipeline requirement compiled into its program: the slot holds 1 while it holds.
#[derive(Clone, Debug)]
pub struct Requirement {
    pub name: String,
    pub span: Span,
    pub slot: u32,
    /// When it can change: per design, per leg or per step (a constant counts as per design).
    pub var: Var,
}

/// Compiles the `require` members of a pipeline in its scope (after the rates and outputs,
/// so everything a rate may read is defined).
pub fn pipeline(b: &mut Builder, scope: &Scope, pipe: &ast::Pipeline) -> Vec<Requirement> {
    let mut out = Vec::new();
    let mut seen: HashMap<&str, Span> = HashMap::new();
    for m in &pipe.members {
        let PipelineMember::Require(r) = m else { continue };
        if !first_of_its_name(b, &mut seen, r, &format!("pipeline `{}`", pipe.name.name)) {
            continue;
        }
        let Some(v) = b.expr(&r.cond, scope) else { continue };
        if !is_condition(b, r, &v) {
            continue;
        }
        let var = if v.var == Var::Const { Var::Design } else { v.var };
        b.name_slot(v, &format!("require.{}", r.name.name));
        out.push(Requirement { name: r.name.name.clone(), span: r.name.span, slot: b.slot(v), var });
    }
    out
}

/// E0702 for a second requirement of one name in `owner`; true for the first.
pub(super) fn first_of_its_name<'a>(b: &mut Builder, seen: &mut HashMap<&'a str, Span>, r: &'a ast::Require, owner: &str) -> bool {
    match seen.get(r.name.name.as_str()) {
        Some(first) => {
            b.error(
                Diagnostic::error("E0702", format!("requirement `{}` is defined twice in {owner}", r.name.name))
                    .at(r.name.span)
                    .note(*first, "first defined here")
                    .hint("a violation is reported by the requirement's name, so each name must say which one failed"),
            );
            false
        }
        None => {
            seen.insert(&r.name.name, r.name.span);
            true
        }
    }
}

/// E0700 unless `v` is a bool.
pub(super) fn is_condition(b: &mut Builder, r: &ast::Require, v: &Val) -> bool {
    if v.ty == Ty::Bool {
        return true;
    }
    b.error(
        Diagnostic::error("E0700", format!("requirement `{}` must be a condition", r.name.name))
            .at(r.cond.span)
            .label(format!("this is {}", show_ty(&v.ty)))
            .hint("write a comparison, e.g. `require reserve: energy >= 0 J`"),
    );
    false
}

/// The study requirements of one program: a small program whose inputs are the program's
/// mission-level outputs.
#[derive(Clone, Debug)]
pub struct ProgramCheck {
    init: Vec<f64>,
    code: Code,
    /// The input slot of each output of the program, in output order.
    inputs: Vec<u32>,
    /// The slot of each study requirement, in declaration order.
    results: Vec<u32>,
    atmospheres: Arc<Vec<Atmosphere>>,
}

/// A study's requirements, compiled per program.
#[derive(Clone, Debug, Default)]
pub struct StudyRequires {
    pub names: Vec<String>,
    /// By program index; None when the study has no requirements.
    pub programs: Vec<Option<ProgramCheck>>,
}

impl StudyRequires {
    /// The first study requirement (index into `names`) that the mission-level outputs of a
    /// case of `program` violate.
    pub fn first_violated(&self, program: usize, mission_outputs: &[f64]) -> Option<usize> {
        let c = self.programs.get(program)?.as_ref()?;
        let mut slots = c.init.clone();
        for (s, v) in c.inputs.iter().zip(mission_outputs) {
            slots[*s as usize] = *v;
        }
        c.code.run(&mut slots, &c.atmospheres);
        c.results.iter().position(|s| slots[*s as usize] == 0.0)
    }

    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
}

/// Compiles the study's requirements for each of its programs (errors go to `cx`).
pub fn study(cx: &mut Context, s: &ast::Study, programs: &[Program]) -> StudyRequires {
    if s.requires.is_empty() {
        return StudyRequires::default();
    }
    let mut names = Vec::new();
    let mut b = cx.builder();
    let mut seen: HashMap<&str, Span> = HashMap::new();
    let mut unique: Vec<&ast::Require> = Vec::new();
    for r in &s.requires {
        if first_of_its_name(&mut b, &mut seen, r, &format!("study `{}`", s.name.name)) {
            names.push(r.name.name.clone());
            unique.push(r);
        }
    }
    cx.absorb(std::mem::take(&mut b.diags), Vec::new());
    let checks = programs.iter().map(|p| program_check(cx, &unique, p)).collect();
    StudyRequires { names, programs: checks }
}

/// The study requirements `reqs` compiled over the outputs of program `p`.
fn program_check(cx: &mut Context, reqs: &[&ast::Require], p: &Program) -> Option<ProgramCheck> {
    let mut b = cx.builder();
    let mut scope = Scope { what: "pipeline output", ..cx.geometry_scope() };
    let mut inputs = Vec::new();
    for o in &p.outputs {
        let s = b.input_slot(&o.name, Var::Leg);
        inputs.push(s);
        scope.locals.insert(o.name.clone(), Val { ty: Ty::Num(o.dim), var: Var::Leg, op: Operand::Slot(s) });
    }
    let mut results = Vec::new();
    for r in reqs {
        if let Some(pr) = p.requires.iter().find(|x| x.name == r.name.name) {
            b.error(
                Diagnostic::error(
                    "E0703",
                    format!("requirement `{}` of the study has the name of a requirement of pipeline `{}`", r.name.name, p.pipeline),
                )
                .at(r.name.span)
                .note(pr.span, "the pipeline's requirement")
                .hint("the `violated` column names the failed requirement: rename one of them"),
            );
            continue;
        }
        if !reads_only_outputs(&mut b, r, &scope, p) {
            continue;
        }
        let Some(v) = b.expr(&r.cond, &scope) else { continue };
        if !is_condition(&mut b, r, &v) {
            continue;
        }
        warn_percent(&mut b, &r.cond, &|parts| match parts {
            [name] => p.outputs.iter().find(|o| o.name == name.name),
            _ => None,
        });
        results.push(b.slot(v));
    }
    let failed = !b.diags.iter().all(|d| d.severity == crate::diag::Severity::Warning);
    let [d, l, st] = std::mem::take(&mut b.code);
    cx.absorb(std::mem::take(&mut b.diags), std::mem::take(&mut b.departures));
    if failed {
        return None;
    }
    let ops: Vec<_> = d.into_iter().chain(l).chain(st).collect();
    Some(ProgramCheck { init: b.init.clone(), code: Code::new(ops), inputs, results, atmospheres: Arc::clone(&p.atmospheres) })
}

/// E0701 for a name in a study requirement that is not an output of `p` (nor a constant
/// such as `g0`): the condition is over the mission-level outputs only.
fn reads_only_outputs(b: &mut Builder, r: &ast::Require, scope: &Scope, p: &Program) -> bool {
    let mut names = Vec::new();
    paths(&r.cond, &mut names);
    let mut ok = true;
    for (parts, span) in names {
        let n = ast::path_name(parts);
        if parts.len() == 1 && (scope.locals.contains_key(&n) || CONSTANTS.iter().any(|c| c.0 == n)) {
            continue;
        }
        let mut outs: Vec<&str> = p.outputs.iter().map(|o| o.name.as_str()).collect();
        outs.sort_unstable();
        b.error(
            Diagnostic::error("E0701", format!("requirement `{}` reads `{n}`, which is not an output of pipeline `{}`", r.name.name, p.pipeline))
                .at(span)
                .label("not an output")
                .hint(format!(
                    "a study's requirement is over the mission-level outputs of each case ({}); a condition on states, stages or legs belongs in the pipeline",
                    outs.join(", ")
                )),
        );
        ok = false;
    }
    ok
}

/// Every name an expression reads, with its span (a callee is not read).
fn paths<'e>(e: &'e Expr, out: &mut Vec<(&'e [ast::Ident], Span)>) {
    match &e.kind {
        ExprKind::Path(p) => out.push((p, e.span)),
        ExprKind::Call { args, .. } => args.iter().for_each(|a| paths(a, out)),
        ExprKind::Unary(_, a) => paths(a, out),
        ExprKind::Binary(_, a, b) => {
            paths(a, out);
            paths(b, out);
        }
        ExprKind::If(a, b, c) => {
            paths(a, out);
            paths(b, out);
            paths(c, out);
        }
        ExprKind::Departure { expr, .. } => paths(expr, out),
        _ => {}
    }
}

/// Compiles a sweep's `require` lines into its post program, as constraints (the scope has
/// the `mission.output` names), after its constraints, whose names they must not repeat.
pub fn sweep(post: &mut Builder, scope: &Scope, sw: &ast::Sweep, program: &Program) -> Vec<(String, u32)> {
    let mut out: Vec<(String, u32)> = Vec::new();
    let mut seen: HashMap<&str, Span> = HashMap::new();
    for (n, e) in &sw.constraints {
        seen.entry(&n.name).or_insert(n.span);
        warn_percent(post, e, &|parts| mission_output(program, scope, parts));
    }
    for r in &sw.requires {
        if !first_of_its_name(post, &mut seen, r, &format!("sweep `{}` (constraints and requirements share names)", sw.name.name)) {
            continue;
        }
        let Some(v) = post.expr(&r.cond, scope) else { continue };
        if !is_condition(post, r, &v) {
            continue;
        }
        warn_percent(post, &r.cond, &|parts| mission_output(program, scope, parts));
        out.push((r.name.name.clone(), post.slot(v)));
    }
    out
}

/// The output a sweep's `mission.output` path names.
fn mission_output<'p>(program: &'p Program, scope: &Scope, parts: &[ast::Ident]) -> Option<&'p OutputSpec> {
    match parts {
        [m, o] if scope.groups.contains_key(&m.name) => program.outputs.iter().find(|x| x.name == o.name),
        _ => None,
    }
}

/// E0704 (a warning): a plain number compared with an output shown in a scaled
/// dimensionless unit (`%`, `deg`). The output is compared in SI (0.3 for 30 %), so
/// `reserve_pct >= 30` is never true; the user meant `30 %`.
fn warn_percent<'p>(b: &mut Builder, e: &Expr, output: &dyn Fn(&[ast::Ident]) -> Option<&'p OutputSpec>) {
    match &e.kind {
        ExprKind::Binary(BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne, x, y) => {
            for (a, n) in [(x, y), (y, x)] {
                let ExprKind::Path(parts) = &a.kind else { continue };
                let Some(o) = output(parts) else { continue };
                if o.dim.is_none() && o.scale != 1.0 && plain_number(n) {
                    let x = plain_value(n);
                    let shown = ((x - o.offset) / o.scale * 1e9).round() / 1e9;
                    b.error(
                        Diagnostic::warning(
                            "E0704",
                            format!(
                                "`{}` is shown in {}, but a number without a unit is read in SI: {x} is {shown} {}",
                                ast::path_name(parts),
                                o.unit,
                                o.unit
                            ),
                        )
                        .at(n.span)
                        .label("a number without a unit")
                        .hint(format!("write the unit: `{} {}`", plain_value(n), o.unit)),
                    );
                }
            }
        }
        ExprKind::Binary(_, x, y) => {
            warn_percent(b, x, output);
            warn_percent(b, y, output);
        }
        ExprKind::Unary(_, x) => warn_percent(b, x, output),
        ExprKind::If(c, t, f) => {
            warn_percent(b, c, output);
            warn_percent(b, t, output);
            warn_percent(b, f, output);
        }
        _ => {}
    }
}

/// A number literal without a unit, possibly negated.
fn plain_number(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number { unit: None, .. } => true,
        ExprKind::Unary(ast::UnOp::Neg, x) => plain_number(x),
        _ => false,
    }
}

/// The value of a plain number.
fn plain_value(e: &Expr) -> f64 {
    match &e.kind {
        ExprKind::Number { value, .. } => *value,
        ExprKind::Unary(ast::UnOp::Neg, x) => -plain_value(x),
        _ => f64::NAN,
    }
}

impl SweepPlan {
    /// How many ways a point can be infeasible: the constraints (with the sweep's
    /// requirements), then each pipeline requirement in each mission.
    pub fn constraint_count(&self) -> usize {
        self.constraints.len() + self.missions.len() * self.program.requires.len()
    }

    /// The name of violation `i` in `points.csv`: a constraint's or sweep requirement's own
    /// name, or `mission.requirement` for a pipeline's requirement.
    pub fn constraint_name(&self, i: usize) -> String {
        if let Some((n, _)) = self.constraints.get(i) {
            return n.clone();
        }
        let k = i - self.constraints.len();
        let nreq = self.program.requires.len();
        format!("{}.{}", self.missions[k / nreq].name, self.program.requires[k % nreq].name)
    }
}

/// Whether a case of a study met every requirement, and if not, the first it failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// None: feasible.
    pub violated: Option<Violated>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Violated {
    pub requirement: String,
    /// For a pipeline requirement: the leg (its 1-based index and label) and the mission
    /// time in seconds at the step where it first failed.
    pub at: Option<(usize, String, f64)>,
}

impl crate::check::Study {
    /// Whether any program or the study itself has a requirement (the tables then get the
    /// feasibility columns).
    pub fn has_requirements(&self) -> bool {
        !self.requires.is_empty() || self.programs.iter().any(|p| !p.requires.is_empty())
    }
}

/// The verdict of every case: its pipeline's first violation in time, else the first study
/// requirement (in declaration order) its mission-level outputs fail.
pub fn verdicts(study: &crate::check::Study, results: &[crate::exec::CaseResult]) -> Vec<Verdict> {
    study
        .cases
        .iter()
        .zip(results)
        .map(|(c, r)| {
            let p = &study.programs[c.program];
            let violated = match r.violation {
                Some(v) => {
                    let leg = &study.missions[c.mission].legs[v.leg];
                    Some(Violated { requirement: p.requires[v.require].name.clone(), at: Some((leg.index, leg.label.clone(), v.time)) })
                }
                None => study
                    .requires
                    .first_violated(c.program, &r.mission)
                    .map(|i| Violated { requirement: study.requires.names[i].clone(), at: None }),
            };
            Verdict { violated }
        })
        .collect()
}
