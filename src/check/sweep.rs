//! Sweeps: a design space (`vary`), a sampling, and the post program that turns each point's
//! mission outputs into records, a cost and constraints. The pipeline is compiled once, with
//! the varied parameters as per-design input slots; `crate::sweep` runs the plan.
//!
//! The phases: choose the sweep; its pipeline, geometry, step and missions; the post
//! program's geometry (which gives each varied parameter's dimension); the levels of each
//! `vary`; the sampling and the number of points; the pipeline; records, cost, constraints
//! and rank; the fingerprint of the sources.

use std::collections::{HashMap, HashSet};

use crate::check::expr::{closest, fits, show_ty, Builder, Operand, Scope, Ty, Val, Var};
use crate::check::geometry::{self, GeometryDef};
use crate::check::mission::{integrator_step, MissionData};
use crate::check::pipeline::Program;
use crate::check::variant::{self, Target, Variant};
use crate::check::{si_label, source_text, table_path, Context};
use crate::diag::Diagnostic;
use crate::syntax::ast::{self, Expr, ExprKind, Sample};
use crate::units::{Dim, Unit};
use crate::vm::Code;

/// The levels of one varied parameter, in SI. Ranges are computed from the index, never
/// stored, so `linspace(a, b, 1e9)` costs nothing until a point asks for a level.
#[derive(Clone, Debug, PartialEq)]
pub enum Levels {
    /// `[a, b, ...]`: discrete choices.
    List(Vec<f64>),
    /// `linspace(a, z, n)`: continuous between a and z for random, Latin and optimize.
    Linspace { a: f64, z: f64, n: u64 },
    /// `range(a, z, step)`: `a + step*k` for k in 0..n, continuous between the first and last.
    Range { a: f64, step: f64, n: u64 },
}

impl Levels {
    pub fn len(&self) -> u64 {
        match self {
            Levels::List(v) => v.len() as u64,
            Levels::Linspace { n, .. } | Levels::Range { n, .. } => *n,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Level `k` (< len).
    pub fn at(&self, k: u64) -> f64 {
        match self {
            Levels::List(v) => v[k as usize],
            Levels::Linspace { a, z, n } => {
                if *n == 1 {
                    *a
                } else if k == n - 1 {
                    *z
                } else {
                    a + (z - a) * k as f64 / (n - 1) as f64
                }
            }
            Levels::Range { a, step, .. } => a + step * k as f64,
        }
    }

    pub fn first(&self) -> f64 {
        self.at(0)
    }

    pub fn last(&self) -> f64 {
        self.at(self.len() - 1)
    }

    /// Whether the parameter is continuous between its first and last level (linspace and
    /// range) rather than a list of choices.
    pub fn continuous(&self) -> bool {
        !matches!(self, Levels::List(_))
    }
}

/// One varied parameter with its levels and its display unit.
#[derive(Clone, Debug)]
pub struct VarySpec {
    pub name: String,
    pub levels: Levels,
    pub scale: f64,
    pub offset: f64,
    pub unit: String,
    /// A table input or a stage's count: its levels pick the point's program.
    pub variant: Option<Variant>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    Grid,
    Random { n: u64, seed: u64 },
    Latin { n: u64, seed: u64 },
}

/// A column of `points.csv` computed per point after the missions ran.
#[derive(Clone, Debug)]
pub struct Column {
    pub name: String,
    pub slot: u32,
    pub scale: f64,
    pub offset: f64,
    pub unit: String,
}

/// Everything needed to evaluate any point of the sweep by index.
pub struct SweepPlan {
    pub name: String,
    pub title: String,
    pub step: f64,
    /// The pipeline compiled with the first level of every variant (the only program of a
    /// sweep without variants); `variant_programs` are the other combinations, in order.
    pub program: Program,
    pub variant_programs: Vec<Program>,
    /// The position in a point's values of each of the program's design inputs (the
    /// varied numbers; variants are not inputs of the program).
    pub inputs: Vec<usize>,
    pub missions: Vec<MissionData>,
    pub vary: Vec<VarySpec>,
    pub sampling: Sampling,
    pub points: u64,
    /// Post-mission code: geometry (per design) then records, cost, constraints (per "leg").
    pub post_init: Vec<f64>,
    pub post_design: Code,
    pub post_results: Code,
    /// Slots of the varied geometry parameters in the post program (None: model parameter).
    pub post_inputs: Vec<Option<u32>>,
    /// Slot of each (mission, pipeline output) in the post program.
    pub post_mission_slots: Vec<Vec<u32>>,
    pub records: Vec<Column>,
    pub cost: Column,
    pub constraints: Vec<(String, u32)>,
    pub rank: usize,
    /// A hash of everything that determines the results, to refuse resuming or merging
    /// results of a different sweep.
    pub fingerprint: u64,
}

/// The most levels one `linspace` or `range` may have (the grid's size is checked apart).
const MAX_LEVELS: f64 = 1e15;

/// Plans the sweep named `which` (or the only one). Errors go to `cx`.
pub fn plan(cx: &mut Context, which: Option<&str>) -> Option<SweepPlan> {
    let world = cx.world;
    let sw = select(cx, which)?;
    let mut b = cx.builder();
    let head = header(cx, sw);
    let (Some(head), Some(step)) = (head.0, head.1) else {
        cx.absorb(b.diags, b.departures);
        return None;
    };
    let Header { pipe, geo, missions } = head;
    // The post program starts with the geometry, the varied parameters as its inputs; its
    // compiled parameters also give each varied parameter's dimension.
    let names: Vec<String> = sw.vary.iter().map(|v| v.name.name.clone()).collect();
    let mut post = cx.builder();
    let params = geometry::compile(&mut post, &geo, &cx.geometry_scope(), &names);
    // What only the sweep's compile finds (a varied parameter that cannot vary) is said
    // before the sweep stops on the errors below.
    cx.absorb(std::mem::take(&mut post.diags), std::mem::take(&mut post.departures));
    let vary = vary_specs(cx, &mut b, sw, pipe, &geo, &params);
    let sampling = sampling(&mut b, sw);
    cx.absorb(std::mem::take(&mut b.diags), std::mem::take(&mut b.departures));
    if cx.has_errors() {
        return None;
    }
    let points = count_points(cx, sw, &vary, sampling)?;
    let programs = variant::count_programs(&mut b, sw, &vary);
    cx.absorb(std::mem::take(&mut b.diags), std::mem::take(&mut b.departures));
    let inputs: Vec<usize> = (0..vary.len()).filter(|k| vary[*k].variant.is_none()).collect();
    let names: Vec<String> = inputs.iter().map(|k| vary[*k].name.clone()).collect();
    let runs_over: Vec<&MissionData> = missions.iter().collect();
    let mut programs = variant::compile_all(cx, pipe, &geo, &names, &runs_over, &vary, programs?)?.into_iter();
    let mut program = programs.next()?;
    program.rk4 = sw.rk4;
    let variant_programs: Vec<Program> = programs.map(|p| Program { rk4: sw.rk4, ..p }).collect();
    let post_inputs: Vec<Option<u32>> = vary
        .iter()
        .map(|v| match params.get(&v.name).map(|v| v.op) {
            Some(Operand::Slot(s)) => Some(s),
            _ => None, // a model parameter: not part of the geometry
        })
        .collect();
    let results = post_results(cx, &mut post, sw, &vary, &missions, &program, params);
    cx.absorb(std::mem::take(&mut post.diags), std::mem::take(&mut post.departures));
    let results = results?;
    if cx.has_errors() {
        return None;
    }
    let [pd, pr, pstep] = std::mem::take(&mut post.code);
    debug_assert!(pstep.is_empty());
    Some(SweepPlan {
        name: sw.name.name.clone(),
        title: sw.title.as_ref().map(|t| t.value.clone()).unwrap_or_default(),
        step,
        program,
        variant_programs,
        inputs,
        missions,
        vary,
        sampling,
        points,
        post_init: post.init.clone(),
        post_design: Code::with_tables(pd, post.code_tables()),
        post_results: Code::with_tables(pr, post.code_tables()),
        post_inputs,
        post_mission_slots: results.mission_slots,
        records: results.records,
        cost: results.cost,
        constraints: results.constraints,
        rank: results.rank,
        fingerprint: fingerprint(world, sw),
    })
}

/// The sweep to plan: the one named, or the only one.
fn select<'w>(cx: &mut Context<'w>, which: Option<&str>) -> Option<&'w ast::Sweep> {
    let sweeps = &cx.world.sweeps;
    let found =
        match (which, sweeps.len()) {
            (_, 0) => {
                cx.diags.push(Diagnostic::error("E0602", "the file defines no sweep").hint(
                    "a sweep file has `sweep name { run <pipeline> on <geometry> over <missions>  vary <param> = linspace(...) ... }`",
                ));
                None
            }
            (None, 1) => Some(&sweeps[0].item),
            (None, _) => {
                let names: Vec<&str> = sweeps.iter().map(|s| s.item.name.name.as_str()).collect();
                cx.diags.push(
                    Diagnostic::error("E0603", "the file defines several sweeps; choose one with --sweep")
                        .hint(format!("sweeps: {}", names.join(", "))),
                );
                None
            }
            (Some(n), _) => {
                let found = sweeps.iter().find(|s| s.item.name.name == n).map(|s| &s.item);
                if found.is_none() {
                    let names: Vec<String> = sweeps.iter().map(|s| s.item.name.name.clone()).collect();
                    let d = Diagnostic::error("E0604", format!("no sweep named `{n}`"));
                    cx.diags.push(match closest(n, names.iter()) {
                        Some(c) => d.hint(format!("did you mean `{c}`?")),
                        None => d.hint(format!("sweeps: {}", names.join(", "))),
                    });
                }
                found
            }
        };
    found
}

struct Header<'w> {
    pipe: &'w ast::Pipeline,
    geo: GeometryDef<'w>,
    missions: Vec<MissionData>,
}

/// The sweep's pipeline, geometry and missions, and its integrator step.
fn header<'w>(cx: &mut Context<'w>, sw: &'w ast::Sweep) -> (Option<Header<'w>>, Option<f64>) {
    let world = cx.world;
    let step = integrator_step(cx, sw.step.as_ref(), "sweep", &sw.name);
    let (Some(pipe_id), Some(geo_id)) = (&sw.pipeline, &sw.geometry) else {
        // One error for the missing `run` line, however many of its parts are missing.
        let what = match (&sw.pipeline, &sw.geometry) {
            (None, None) => "pipeline and no geometry",
            (None, _) => "pipeline",
            _ => "geometry",
        };
        cx.diags.push(
            Diagnostic::error("E0605", format!("sweep `{}` names no {what}", sw.name.name))
                .at(sw.name.span)
                .hint("add `run <pipeline> on <geometry> over <mission>, ...`"),
        );
        return (None, step);
    };
    let Some(pipe) = world.pipeline(&pipe_id.name) else {
        let names: Vec<String> = world.pipelines.iter().map(|p| p.item.name.name.clone()).collect();
        let mut d = Diagnostic::error("E0475", format!("unknown pipeline `{}`", pipe_id.name)).at(pipe_id.span);
        if let Some(c) = closest(&pipe_id.name, names.iter()) {
            d = d.hint(format!("did you mean `{c}`?"));
        }
        cx.diags.push(d);
        return (None, step);
    };
    let mut diags = Vec::new();
    let geo = geometry::resolve(world, geo_id, &[], &mut diags);
    cx.absorb(diags, Vec::new());
    let Some(geo) = geo else { return (None, step) };
    let indices: Vec<usize> = sw.missions.iter().filter_map(|m| cx.run_mission(m, step)).collect();
    let missions: Vec<MissionData> = indices.into_iter().map(|i| cx.missions[i].clone()).collect();
    if sw.missions.is_empty() {
        cx.diags.push(Diagnostic::error("E0606", "a sweep needs at least one mission").at(sw.name.span));
    }
    (Some(Header { pipe: &pipe.item, geo, missions }), step)
}

/// Each `vary`: its dimension (the geometry parameter's or the model input's), its display
/// unit, and its levels checked against both.
fn vary_specs(
    cx: &mut Context,
    b: &mut Builder,
    sw: &ast::Sweep,
    pipe: &ast::Pipeline,
    geo: &GeometryDef,
    params: &HashMap<String, Val>,
) -> Vec<VarySpec> {
    let mut vary: Vec<VarySpec> = Vec::new();
    let mut varied: HashSet<&str> = HashSet::new();
    for v in &sw.vary {
        let dim = if let Some((stage, input)) = v.name.name.split_once('.') {
            if let Some(t) = variant::target(cx, pipe, stage, input) {
                let spec = match t {
                    Target::Table(ti) => variant::table_levels(b, v, stage, ti),
                    Target::Count => variant::count_levels(b, v, stage),
                };
                if let Some(spec) = spec {
                    if varied.insert(&v.name.name) {
                        vary.push(spec);
                    } else {
                        b.error(Diagnostic::error("E0613", format!("`{}` is varied twice", v.name.name)).at(v.name.span));
                    }
                }
                continue;
            }
            // A model parameter: an unbound input with a default of one of the stages.
            match model_parameter_dim(cx, pipe, stage, input) {
                Ok(d) => d,
                Err(mut msg) => {
                    if input == "count" {
                        msg.push_str(&format!("; `{stage}` is a stage of one model, and only a stage of N copies has a count to vary"));
                    }
                    b.error(
                        Diagnostic::error("E0619", msg)
                            .at(v.name.span)
                            .hint("`vary STAGE.INPUT` needs a stage of the pipeline and a number input of its model with a default that the stage does not bind, a table input, or `count` of a stage of N copies (`stage rotors = 4 x ...`)"),
                    );
                    continue;
                }
            }
        } else {
            let Some(def) = params.get(&v.name.name) else {
                if geo.params.iter().any(|p| p.name.name == v.name.name) {
                    continue; // the parameter failed to compile, and that error is reported
                }
                let names: Vec<String> = geo.params.iter().map(|p| p.name.name.clone()).collect();
                let mut d = Diagnostic::error("E0607", format!("geometry `{}` has no parameter `{}` to vary", geo.name, v.name.name))
                    .at(v.name.span);
                if let Some(c) = closest(&v.name.name, names.iter()) {
                    d = d.hint(format!("did you mean `{c}`?"));
                }
                b.error(d);
                continue;
            };
            match def.ty {
                Ty::Num(d) => d,
                _ => Dim::NONE,
            }
        };
        if let Some(e) = path_level(&v.levels) {
            b.error(
                Diagnostic::error("E0790", format!("`{}` is a number; this level is a path", v.name.name))
                    .at(e.span)
                    .hint("a list of paths varies a table input of a stage (`vary rotor.blade = [\"a.csv\", \"b.csv\"]`)"),
            );
            continue;
        }
        let display = match &v.unit {
            Some(u) => match b.unit(u) {
                Some(un) if un.dim == dim => Some((un, source_text(cx.world, u.span))),
                Some(un) => {
                    b.error(Diagnostic::error("E0608", format!("`{}` is {dim}, it cannot be shown in {}", v.name.name, un.dim)).at(u.span));
                    continue; // its levels would be read in a unit it does not have
                }
                None => continue,
            },
            None => None,
        };
        let lv = LevelChecker { name: &v.name.name, dim, display: display.as_ref() };
        let Some(levels) = lv.levels(b, &v.levels) else { continue };
        if !varied.insert(&v.name.name) {
            b.error(Diagnostic::error("E0613", format!("`{}` is varied twice", v.name.name)).at(v.name.span));
            continue;
        }
        let (scale, offset, unit) = match display {
            Some((un, t)) => (un.scale, un.offset, t),
            None => (1.0, 0.0, si_label(&dim)),
        };
        vary.push(VarySpec { name: v.name.name.clone(), levels, scale, offset, unit, variant: None });
    }
    vary
}

/// A path among a list of levels, if any (only a table input's levels are paths).
fn path_level(levels: &ast::Levels) -> Option<&Expr> {
    match levels {
        ast::Levels::List(items) => items.iter().find(|e| matches!(e.kind, ExprKind::Text(_))),
        ast::Levels::Call(_) => None,
    }
}

/// Checks the levels of one `vary` against its dimension and display unit.
pub(super) struct LevelChecker<'a> {
    pub(super) name: &'a str,
    pub(super) dim: Dim,
    pub(super) display: Option<&'a (Unit, String)>,
}

impl LevelChecker<'_> {
    pub(super) fn levels(&self, b: &mut Builder, levels: &ast::Levels) -> Option<Levels> {
        match levels {
            ast::Levels::List(items) => {
                let mut out = Vec::with_capacity(items.len());
                let mut ok = true;
                for e in items {
                    match self.level(b, e, false) {
                        Some(x) => out.push(x),
                        None => ok = false,
                    }
                }
                (ok && !out.is_empty()).then_some(Levels::List(out))
            }
            ast::Levels::Call(e) => {
                let bad = |b: &mut Builder| {
                    b.error(Diagnostic::error("E0610", "levels are `[a, b, ...]`, `linspace(a, b, n)` or `range(a, b, step)`").at(e.span));
                    None
                };
                let ExprKind::Call { callee, args } = &e.kind else { return bad(b) };
                let f = ast::path_name(callee);
                if !matches!(f.as_str(), "linspace" | "range") || args.len() != 3 {
                    return bad(b);
                }
                let a = self.level(b, &args[0], false);
                let z = self.level(b, &args[1], false);
                let (a, z) = (a?, z?);
                if f == "linspace" {
                    let (n, ty) = const_num(b, &args[2], &Scope::default())?;
                    if !fits(&ty, &Dim::NONE) || n < 1.0 || n.fract() != 0.0 || n > MAX_LEVELS {
                        b.error(Diagnostic::error("E0611", "linspace needs a whole number of points (1 to 10^15)").at(args[2].span));
                        return None;
                    }
                    Some(Levels::Linspace { a, z, n: n as u64 })
                } else {
                    let step = self.level(b, &args[2], true)?;
                    let count = (z - a) / step;
                    if step <= 0.0 || z < a || !(count < MAX_LEVELS) {
                        b.error(
                            Diagnostic::error("E0612", "range(a, b, step) needs a <= b and a positive step giving at most 10^15 levels")
                                .at(e.span),
                        );
                        return None;
                    }
                    let n = (count * (1.0 + 1e-12)).floor() as u64;
                    Some(Levels::Range { a, step, n: n + 1 })
                }
            }
        }
    }

    /// One level in SI. A plain number (no unit written) is read in the display unit, when
    /// there is one; `difference` levels (a range step) take its scale but not its offset.
    fn level(&self, b: &mut Builder, e: &Expr, difference: bool) -> Option<f64> {
        let (x, ty) = const_num(b, e, &Scope::default())?;
        if let (true, Some((un, _))) = (is_plain_number(e), self.display) {
            return Some(if difference { x * un.scale } else { x * un.scale + un.offset });
        }
        if difference && is_offset_literal(b, e) {
            b.error(
                Diagnostic::error("E0612", "a range step is a difference, and `degC`/`degF` are absolute temperatures")
                    .at(e.span)
                    .hint("write the step in K (`5 K`), or as a plain number read in the display unit"),
            );
            return None;
        }
        // A computed level with no unit written is ambiguous when the display unit is a
        // scaled dimensionless one (`deg`, `%`): `2*10` would be read in SI, not in it.
        if let Some((un, shown)) = self.display {
            if self.dim == Dim::NONE && (un.scale != 1.0 || un.offset != 0.0) && !writes_a_unit(e) {
                b.error(
                    Diagnostic::error("E0609", format!("this level has no unit, and it is not a plain number read in {shown}"))
                        .at(e.span)
                        .hint(format!("write it as a plain number (read in {shown}) or with its unit, e.g. `20 {shown}`")),
                );
                return None;
            }
        }
        if fits(&ty, &self.dim) {
            Some(x)
        } else {
            b.error(
                Diagnostic::error("E0609", format!("`{}` is {}, this level is {}", self.name, self.dim, show_ty(&ty)))
                    .at(e.span)
                    .hint(format!("give the level a unit, or the vary a display unit: `vary {} = [...] in UNIT`", self.name)),
            );
            None
        }
    }
}

/// `sample grid`, `random(n, seed)` or `latin(n, seed)`.
fn sampling(b: &mut Builder, sw: &ast::Sweep) -> Sampling {
    match &sw.sample {
        Sample::Grid => Sampling::Grid,
        Sample::Random { n, seed } | Sample::Latin { n, seed } => {
            let nv = count(b, n, "the sample size");
            let sv = count(b, seed, "the seed");
            match (nv, sv) {
                (Some(n), Some(seed)) if n >= 1 => {
                    if matches!(sw.sample, Sample::Random { .. }) {
                        Sampling::Random { n, seed }
                    } else {
                        Sampling::Latin { n, seed }
                    }
                }
                _ => Sampling::Grid,
            }
        }
    }
}

/// The number of points: the product of the level counts for a grid (E0621 past 2^64), the
/// sample size otherwise.
fn count_points(cx: &mut Context, sw: &ast::Sweep, vary: &[VarySpec], sampling: Sampling) -> Option<u64> {
    match sampling {
        Sampling::Random { n, .. } | Sampling::Latin { n, .. } => Some(n),
        Sampling::Grid => {
            let total = vary.iter().try_fold(1u64, |acc, v| acc.checked_mul(v.levels.len()));
            if total.is_none() {
                let sizes: Vec<String> = vary.iter().map(|v| format!("{} {}", v.name, v.levels.len())).collect();
                cx.diags.push(
                    Diagnostic::error("E0621", format!("the grid of sweep `{}` has more than 2^64 points", sw.name.name))
                        .at(sw.name.span)
                        .label(format!("levels: {}", sizes.join(" x ")))
                        .hint("use fewer levels, or sample the space with `sample latin(n, seed)` or `sample random(n, seed)`"),
                );
            }
            total
        }
    }
}

/// The post program's results part: records, cost, constraints and rank, read from the
/// missions' outputs.
struct PostResults {
    mission_slots: Vec<Vec<u32>>,
    records: Vec<Column>,
    cost: Column,
    constraints: Vec<(String, u32)>,
    rank: usize,
}

fn post_results(
    cx: &Context,
    post: &mut Builder,
    sw: &ast::Sweep,
    vary: &[VarySpec],
    missions: &[MissionData],
    program: &Program,
    params: HashMap<String, Val>,
) -> Option<PostResults> {
    let mut scope = Scope { what: "geometry parameter or mission", ..cx.geometry_scope() };
    scope.locals = params;
    let mut mission_slots = Vec::new();
    for m in missions {
        let mut g = HashMap::new();
        let mut slots = Vec::new();
        for o in &program.outputs {
            let s = post.input_slot(&format!("{}.{}", m.name, o.name), Var::Leg);
            slots.push(s);
            g.insert(o.name.clone(), Val { ty: Ty::Num(o.dim), var: Var::Leg, op: Operand::Slot(s) });
        }
        mission_slots.push(slots);
        scope.groups.insert(m.name.clone(), g);
    }
    let column = |post: &mut Builder, name: &str, e: &Expr, unit: &Option<ast::UnitExpr>| -> Option<Column> {
        let v = post.expr(e, &scope)?;
        let Some(dim) = (match v.ty {
            Ty::Num(d) => Some(d),
            Ty::Zero => Some(Dim::NONE),
            _ => None,
        }) else {
            post.error(Diagnostic::error("E0615", format!("`{name}` must be a number")).at(e.span));
            return None;
        };
        let (scale, offset, label) = match unit {
            Some(u) => {
                let un = post.unit(u)?;
                if un.dim != dim {
                    post.error(Diagnostic::error("E0450", format!("`{name}` is {dim}, it cannot be shown in {}", un.dim)).at(u.span));
                    return None;
                }
                (un.scale, un.offset, source_text(cx.world, u.span))
            }
            None => (1.0, 0.0, si_label(&dim)),
        };
        let slot = post.slot(v);
        Some(Column { name: name.to_string(), slot, scale, offset, unit: label })
    };
    let records: Vec<Column> = sw.records.iter().filter_map(|r| column(post, &r.name.name, &r.value, &r.unit)).collect();
    let cost = match &sw.cost {
        Some((e, u)) => column(post, "cost", e, u),
        None => {
            post.error(
                Diagnostic::error("E0616", format!("sweep `{}` has no cost", sw.name.name))
                    .at(sw.name.span)
                    .hint("add e.g. `cost full_sim.fuel_kg in kg`"),
            );
            None
        }
    };
    let mut constraints = Vec::new();
    for (n, e) in &sw.constraints {
        let Some(v) = post.expr(e, &scope) else { continue };
        if v.ty != Ty::Bool {
            post.error(
                Diagnostic::error("E0617", format!("constraint `{}` must be a condition", n.name))
                    .at(e.span)
                    .label(format!("this is {}", show_ty(&v.ty)))
                    .hint("write a comparison, e.g. `tip_mach <= 0.78`"),
            );
            continue;
        }
        let s = post.slot(v);
        constraints.push((n.name.clone(), s));
    }
    constraints.extend(crate::check::require::sweep(post, &scope, sw, program));
    let rank = match &sw.rank {
        Some(e) => count(post, e, "rank").filter(|n| *n >= 1).map_or(100, |n| n as usize),
        None => 100,
    };
    check_column_names(post, sw, vary);
    Some(PostResults { mission_slots, records, cost: cost?, constraints, rank })
}

/// Column names must be unique and must not shadow the fixed columns (E0620).
fn check_column_names(post: &mut Builder, sw: &ast::Sweep, vary: &[VarySpec]) {
    const FIXED: [&str; 4] = ["point", "cost", "feasible", "violated"];
    for v in &sw.vary {
        let name = &v.name.name;
        if FIXED.contains(&name.as_str()) {
            post.error(
                Diagnostic::error("E0620", format!("varied parameter `{name}` would repeat a column of points.csv"))
                    .at(v.name.span)
                    .hint("`point`, `cost`, `feasible` and `violated` are fixed columns; rename the parameter"),
            );
        }
    }
    let mut taken: HashSet<&str> = FIXED.into_iter().collect();
    taken.extend(vary.iter().map(|v| v.name.as_str()));
    for r in &sw.records {
        if !taken.insert(&r.name.name) {
            post.error(
                Diagnostic::error("E0620", format!("record `{}` would repeat a column of points.csv", r.name.name))
                    .at(r.name.span)
                    .hint("points.csv already has `point`, the varied parameters, `cost`, `feasible` and `violated`; rename the record"),
            );
        }
    }
}

/// A hash of every source the sweep was built from (study, imports, modules, tables).
fn fingerprint(world: &crate::loader::World, sw: &ast::Sweep) -> u64 {
    let mut fp = 0xcbf2_9ce4_8422_2325;
    for f in world.sources.all() {
        fp = fnv(f.text.as_bytes(), fp);
    }
    for a in world.atmospheres.iter() {
        if let ast::AtmosphereSource::Table(t) = &a.item.source {
            fp = fnv(&std::fs::read(table_path(world, a.file, &t.value)).unwrap_or_default(), fp);
        }
    }
    fnv(sw.name.name.as_bytes(), fp)
}

fn fnv(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

/// The dimension of model input `input` of stage `stage`, if it can be swept.
fn model_parameter_dim(cx: &Context, pipe: &ast::Pipeline, stage: &str, input: &str) -> Result<Dim, String> {
    let (module, bindings) = pipe
        .members
        .iter()
        .find_map(|m| match m {
            ast::PipelineMember::Stage(st) if st.name.name == stage => Some((&st.module, &st.bindings)),
            _ => None,
        })
        .ok_or_else(|| format!("pipeline `{}` has no stage `{stage}`", pipe.name.name))?;
    let model = cx.world.models.get(&module.name).ok_or_else(|| format!("model `{}` is not loaded", module.name))?;
    if bindings.iter().any(|(n, _)| n.name == input) {
        return Err(format!("input `{input}` of stage `{stage}` is bound in the pipeline; vary what it is bound to instead"));
    }
    for m in &model.item.members {
        if let ast::ModelMember::Input { name, unit, default } = m {
            if name.name == input {
                if default.is_none() {
                    return Err(format!("input `{input}` of `{}` has no default", module.name));
                }
                if unit.shape.is_some() {
                    // Levels are single numbers: as a binding of the array input, one would
                    // fail inside the model ("`sum` needs an array"), far from this `vary`.
                    return Err(format!("input `{input}` of `{}` is an array; a sweep varies single numbers", module.name));
                }
                return crate::unit_expr::unit_value(unit).map(|u| u.dim).map_err(|d| d.message);
            }
        }
    }
    Err(format!("model `{}` has no input `{input}`", module.name))
}

/// Whether a unit is written anywhere in `e` (a literal's or a departure's).
fn writes_a_unit(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number { unit, .. } => unit.is_some(),
        ExprKind::Bool(_) | ExprKind::Path(_) | ExprKind::Text(_) => false,
        ExprKind::Call { args, .. } => args.iter().any(writes_a_unit),
        ExprKind::Unary(_, a) => writes_a_unit(a),
        ExprKind::Binary(_, a, b) => writes_a_unit(a) || writes_a_unit(b),
        ExprKind::If(c, t, f) => writes_a_unit(c) || writes_a_unit(t) || writes_a_unit(f),
        ExprKind::Departure { .. } => true,
        ExprKind::Array(items) => items.iter().any(writes_a_unit),
        ExprKind::Index(a, i) => writes_a_unit(a) || writes_a_unit(i),
        ExprKind::Solve(s) => {
            let ends = match &s.method {
                ast::SolveMethod::Bracket(lo, hi) => writes_a_unit(lo) || writes_a_unit(hi),
                ast::SolveMethod::Newton(g) => writes_a_unit(g),
            };
            ends || writes_a_unit(&s.lhs) || writes_a_unit(&s.rhs)
        }
    }
}

/// A number literal with an offset unit (`5 degC`), possibly negated.
fn is_offset_literal(b: &mut Builder, e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number { unit: Some(u), .. } => b.unit(u).is_some_and(|un| un.offset != 0.0),
        ExprKind::Unary(ast::UnOp::Neg, x) => is_offset_literal(b, x),
        _ => false,
    }
}

/// A number literal without a unit, possibly negated.
fn is_plain_number(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number { unit: None, .. } => true,
        ExprKind::Unary(ast::UnOp::Neg, x) => is_plain_number(x),
        _ => false,
    }
}

/// A whole, non-negative, dimensionless constant (sample sizes, seeds, ranks).
fn count(b: &mut Builder, e: &Expr, what: &str) -> Option<u64> {
    let (v, ty) = const_num(b, e, &Scope::default())?;
    if !fits(&ty, &Dim::NONE) || v < 0.0 || v.fract() != 0.0 || v > 9.0e15 {
        b.error(
            Diagnostic::error("E0614", format!("{what} must be a whole, dimensionless number"))
                .at(e.span)
                .label(format!("this is {v} ({})", show_ty(&ty))),
        );
        return None;
    }
    Some(v as u64)
}

fn const_num(b: &mut Builder, e: &Expr, scope: &Scope) -> Option<(f64, Ty)> {
    let v = b.expr(e, scope)?;
    match v.const_value() {
        Some(x) if x.is_finite() => Some((x, v.ty)),
        Some(x) => {
            b.error(Diagnostic::error("E0402", format!("a sweep level must be finite, this is {x}")).at(e.span));
            None
        }
        None => {
            b.error(Diagnostic::error("E0601", "sweep levels must be constants").at(e.span).label(format!("this is {}", v.var.name())));
            None
        }
    }
}
