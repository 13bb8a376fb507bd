//! Pipelines: one (pipeline, geometry) pair compiled into one [`Program`]. The phases, in
//! order: bind the inputs (geometry parameters, swept stage inputs, `leg.*`), declare the
//! states, order the stages and lets by their stage graph, inline each stage's model and
//! compile each let, then the rates and outputs, and finally split and fuse the code.

use std::collections::{HashMap, HashSet};
use std::sync::Arc;

use crate::atmosphere::Atmosphere;
use crate::check::event::{self, EventSlot};
use crate::check::expr::{fits, plain_zero_in_offset_unit, show_ty, Builder, Operand, Scope, Ty, Val, Var};
use crate::check::geometry::{self, GeometryDef};
pub use crate::check::graph::PipelineGraph;
use crate::check::graph::{self, refs, refs_poisoned, Node};
use crate::check::mission::{dim3, MissionData, LEG_FIELDS, LEG_FLAGS, WIND_FIELDS};
use crate::check::require::{self, Requirement};
use crate::check::{model, si_label, source_text, Context, Departure};
use crate::diag::{Diagnostic, Span};
use crate::numfmt::shortest;
use crate::syntax::ast::{self, Expr, ExprKind, PipelineMember, Reduction};
use crate::units::Dim;
use crate::vm::{Code, Op};

#[derive(Clone, Debug)]
pub struct StateSpec {
    pub name: String,
    pub slot: u32,
    pub init: u32,
    pub rate: Option<u32>,
    /// The rate is minus the value in `rate` (a final negation folded into the update:
    /// `s + (-x)*h` and `s - x*h` are the same bits).
    pub negate: bool,
    /// Slots of the bounds the state is clamped to after every update (`in [lo, hi]`).
    pub bounds: Option<(u32, u32)>,
}

impl StateSpec {
    /// `v` clamped to the state's bounds (NaN stays NaN: a bound never hides a failure).
    #[inline(always)]
    pub fn clamp(v: f64, lo: f64, hi: f64) -> f64 {
        if v < lo {
            lo
        } else if v > hi {
            hi
        } else {
            v
        }
    }
}

#[derive(Clone, Debug)]
pub struct OutputSpec {
    pub name: String,
    pub span: Span,
    /// SI dimension of the reduced value.
    pub dim: Dim,
    pub reduction: Reduction,
    /// The slot reduced each step; for `end`, the state's slot (`state` names the state).
    pub slot: u32,
    pub state: Option<usize>,
    pub scale: f64,
    pub offset: f64,
    pub unit: String,
}

/// One compiled (pipeline, geometry): everything the executor needs, nothing it must look up.
#[derive(Clone, Debug)]
pub struct Program {
    pub pipeline: String,
    pub geometry: String,
    pub init: Vec<f64>,
    pub design_code: Code,
    pub leg_code: Code,
    pub step_code: Code,
    /// The same three lists unfused, for lanes: a fused op's two-level `match` inside the
    /// lane loop would stop it vectorising, while separate ops vectorise.
    pub lane_code: [Code; 3],
    /// The expression each op of `lane_code` computes (None for ops of no expression).
    pub op_spans: [Vec<Option<Span>>; 3],
    /// Constant slots that hold a non-finite value, with the expression that folded to it.
    pub nonfinite_consts: Vec<(u32, Span)>,
    /// The solves and interpolations that run, with their status slots, so a failure is
    /// reported where it is.
    pub fault_sites: Vec<crate::check::fault::FaultSite>,
    /// Slot of each leg quantity, in [`LEG_FIELDS`] then [`LEG_FLAGS`] order.
    pub leg_slots: Vec<u32>,
    pub states: Vec<StateSpec>,
    pub outputs: Vec<OutputSpec>,
    /// Swept geometry parameters: (name, slot).
    pub design_inputs: Vec<(String, u32)>,
    pub atmospheres: Arc<Vec<Atmosphere>>,
    pub names: Vec<String>,
    /// The pipeline's `require`s, in declaration order.
    pub requires: Vec<Requirement>,
    /// The bool slot of each `until` condition of the missions this program runs.
    pub events: Vec<EventSlot>,
    /// Step the states by the classical Runge-Kutta method (`integrator rk4`) instead of
    /// explicit Euler; set by the study or sweep that runs the program.
    pub rk4: bool,
}

impl Program {
    /// Listing of the three code sections (snapshotted in tests).
    pub fn disassemble(&self) -> String {
        let name = |s: u32| {
            let n = &self.names[s as usize];
            if n.is_empty() {
                format!("t{s}")
            } else {
                n.clone()
            }
        };
        format!(
            "# design ({} instructions)\n{}# leg ({} instructions)\n{}# step ({} instructions)\n{}",
            self.design_code.len(),
            crate::vm::disassemble(&self.design_code, &name),
            self.leg_code.len(),
            crate::vm::disassemble(&self.leg_code, &name),
            self.step_code.len(),
            crate::vm::disassemble(&self.step_code, &name)
        )
    }
}

/// What compiling one (pipeline, geometry) gives: the program when there were no errors, and
/// the stage graph when the graph itself was sound.
pub struct Compiled {
    pub program: Option<Program>,
    pub diags: Vec<Diagnostic>,
    pub departures: Vec<Departure>,
    pub graph: Option<PipelineGraph>,
}

/// Columns `legs.csv`, `missions.csv` and `points.csv` already have: no output may be named so.
const TABLE_COLUMNS: [&str; 19] = [
    "case",
    "geometry",
    "mission",
    "leg",
    "kind",
    "label",
    "duration_s",
    "length_m",
    "speed_m_s",
    "vrate_m_s",
    "fpa_deg",
    "legs",
    "steps",
    "point",
    "cost",
    "feasible",
    "violated",
    "violated_leg",
    "violated_time_s",
];

/// Compiles `pipe` for geometry `g`; `design_inputs` name the geometry parameters (`mass`)
/// and stage inputs (`rotor.kappa`) a sweep sets per design point.
pub fn compile(cx: &Context, pipe: &ast::Pipeline, g: &GeometryDef, design_inputs: &[String]) -> Compiled {
    compile_for(cx, pipe, g, design_inputs, &[])
}

/// [`compile`] for a program that runs over `missions`: their `until` conditions are
/// compiled in the pipeline's scope too.
pub fn compile_for(cx: &Context, pipe: &ast::Pipeline, g: &GeometryDef, design_inputs: &[String], missions: &[&MissionData]) -> Compiled {
    let mut pc = PipelineCompiler::new(cx, pipe);
    let design_inputs = pc.bind_inputs(g, design_inputs);
    pc.bind_wind_fields(missions);
    pc.declare_states();
    let (nodes, members) = pc.stage_graph();
    let order = match graph::order(&nodes) {
        Ok(o) => o,
        Err(ds) => {
            pc.b.diags.extend(ds);
            return Compiled { program: None, diags: pc.b.diags, departures: pc.b.departures, graph: None };
        }
    };
    pc.stages_and_lets(&nodes, &members, &order);
    let node_index = first_index(&nodes);
    let sinks = pc.rates_and_outputs(&node_index);
    pc.check_outputs();
    // The pipeline's own requirements first, then its stages' (from their models), in the
    // order the stages were inlined: at one step the first false one in this order is the
    // violation, so a pipeline's own keeps its place.
    pc.requires = require::pipeline(&mut pc.b, &pc.scope, pipe);
    pc.requires.append(&mut pc.b.model_requires);
    pc.events = event::compile(&mut pc.b, &pc.scope, pipe, missions);
    let graph = PipelineGraph { name: pipe.name.name.clone(), nodes, sinks };
    // Warnings (a model's requirement false for every case) do not stop the program.
    if pc.b.diags.iter().any(|d| d.severity == crate::diag::Severity::Error) {
        return Compiled { program: None, diags: pc.b.diags, departures: pc.b.departures, graph: Some(graph) };
    }
    let diags = std::mem::take(&mut pc.b.diags);
    let (program, departures) = pc.finish(g, design_inputs);
    Compiled { program: Some(program), diags, departures, graph: Some(graph) }
}

/// The index of each name's first node.
fn first_index(nodes: &[Node]) -> HashMap<&str, usize> {
    let mut m = HashMap::new();
    for (i, n) in nodes.iter().enumerate() {
        m.entry(n.name.as_str()).or_insert(i);
    }
    m
}

/// A pipeline being compiled for one geometry.
struct PipelineCompiler<'c, 'w> {
    cx: &'c Context<'w>,
    pipe: &'w ast::Pipeline,
    b: Builder,
    scope: Scope,
    leg_slots: Vec<u32>,
    /// Swept stage inputs (`stage.input`): stage -> input -> slot.
    stage_inputs: HashMap<String, HashMap<String, u32>>,
    /// Each state with its declared dimension and where it is declared.
    states: Vec<(StateSpec, Dim, Span)>,
    state_index: HashMap<String, usize>,
    outputs: Vec<OutputSpec>,
    /// Where each state's rate is declared.
    rate_spans: HashMap<usize, Span>,
    /// A stage was skipped because its module failed to load: the loader said why.
    reported_by_loader: bool,
    requires: Vec<Requirement>,
    events: Vec<EventSlot>,
}

impl<'c, 'w> PipelineCompiler<'c, 'w> {
    fn new(cx: &'c Context<'w>, pipe: &'w ast::Pipeline) -> Self {
        PipelineCompiler {
            cx,
            pipe,
            b: cx.builder(),
            scope: Scope { what: "pipeline", atmospheres: cx.atmosphere_names.clone(), ..Scope::default() },
            leg_slots: Vec::new(),
            stage_inputs: HashMap::new(),
            states: Vec::new(),
            state_index: HashMap::new(),
            outputs: Vec::new(),
            rate_spans: HashMap::new(),
            reported_by_loader: false,
            requires: Vec::new(),
            events: Vec::new(),
        }
    }

    /// The geometry's parameters, the swept stage inputs and the `leg.*` slots. Returns the
    /// design inputs' slots, in the order of `design_inputs`, so a sweep can zip its values
    /// with them.
    fn bind_inputs(&mut self, g: &GeometryDef, design_inputs: &[String]) -> Vec<(String, u32)> {
        let params = geometry::compile(&mut self.b, g, &self.cx.geometry_scope(), design_inputs);
        for n in design_inputs {
            if let Some((stage, input)) = n.split_once('.') {
                let s = self.b.input_slot(n, Var::Design);
                self.stage_inputs.entry(stage.to_string()).or_default().insert(input.to_string(), s);
            }
        }
        let slots = design_inputs
            .iter()
            .filter_map(|n| match n.split_once('.') {
                Some((st, inp)) => self.stage_inputs.get(st).and_then(|m| m.get(inp)).map(|s| (n.clone(), *s)),
                None => match params.get(n).map(|v| v.op) {
                    Some(Operand::Slot(s)) => Some((n.clone(), s)),
                    _ => None,
                },
            })
            .collect();
        // A parameter whose definition failed (already reported) is silent when read.
        for p in &g.params {
            if !params.contains_key(&p.name.name) {
                self.scope.poisoned.insert(format!("geometry.{}", p.name.name));
            }
        }
        self.scope.groups.insert("geometry".into(), params);
        let mut leg = HashMap::new();
        for (n, d, _) in LEG_FIELDS {
            let s = self.b.input_slot(&format!("leg.{n}"), Var::Leg);
            self.leg_slots.push(s);
            leg.insert(n.to_string(), Val { ty: Ty::Num(dim3(*d)), var: Var::Leg, op: Operand::Slot(s) });
        }
        for n in LEG_FLAGS {
            let s = self.b.input_slot(&format!("leg.{n}"), Var::Leg);
            self.leg_slots.push(s);
            leg.insert(n.to_string(), Val { ty: Ty::Bool, var: Var::Leg, op: Operand::Slot(s) });
        }
        self.scope.groups.insert("leg".into(), leg);
        slots
    }

    /// The wind quantities of `leg.*`, after the flags, for a pipeline that may read them
    /// (in its text or in a condition of its missions); the others keep the slots they had
    /// before these quantities existed.
    fn bind_wind_fields(&mut self, missions: &[&MissionData]) {
        let world = self.cx.world;
        let conditions = missions.iter().flat_map(|m| m.legs.iter()).filter_map(|l| l.event.as_ref());
        let reads = event::may_read_wind(world.sources.text(self.pipe.span))
            || conditions.into_iter().any(|e| event::may_read_wind(world.sources.text(e.condition.span)));
        if !reads {
            return;
        }
        let leg = self.scope.groups.get_mut("leg").expect("leg slots are bound first");
        for (n, d, _) in WIND_FIELDS {
            let s = self.b.input_slot(&format!("leg.{n}"), Var::Leg);
            self.leg_slots.push(s);
            leg.insert(n.to_string(), Val { ty: Ty::Num(dim3(*d)), var: Var::Leg, op: Operand::Slot(s) });
        }
    }

    /// States come first: every member may read them. An initial value may read the geometry
    /// and constants, not the leg and not another state.
    fn declare_states(&mut self) {
        // Names of states declared so far whose declaration failed: silent when read.
        let mut init_scope = Scope { locals: HashMap::new(), ..self.scope.clone() };
        let mut state_group = HashMap::new();
        for m in &self.pipe.members {
            let PipelineMember::State { name, unit, init, bounds } = m else { continue };
            let ok = self.declare_state(name, unit, init, &init_scope);
            if let (Some(_), Some(b)) = (ok, bounds) {
                self.state_bounds(name, unit, b, &init_scope);
            }
            if let Some(v) = ok {
                self.b.saw(name, &v.ty);
                self.scope.locals.insert(name.name.clone(), v);
                state_group.insert(name.name.clone(), v);
            } else {
                self.scope.poisoned.insert(name.name.clone());
                init_scope.poisoned.insert(name.name.clone());
            }
        }
        self.scope.groups.insert("state".into(), state_group);
    }

    fn declare_state(&mut self, name: &ast::Ident, unit: &ast::UnitExpr, init: &Expr, init_scope: &Scope) -> Option<Val> {
        let b = &mut self.b;
        let u = b.unit(unit)?;
        // The state itself is not known yet: `state x: m = x` is an unknown name.
        let iv = b.expr(init, init_scope)?;
        plain_zero_in_offset_unit(b, &iv.ty, &u, init.span, unit.span);
        if !fits(&iv.ty, &u.dim) {
            b.error(
                Diagnostic::error("E0440", format!("state `{}` is declared {} but starts at {}", name.name, u.dim, show_ty(&iv.ty)))
                    .at(init.span)
                    .note(unit.span, "declared here"),
            );
            return None;
        }
        if iv.var > Var::Design {
            b.error(
                Diagnostic::error("E0441", format!("the initial value of state `{}` must not depend on the leg", name.name))
                    .at(init.span)
                    .label(format!("this is {}", iv.var.name())),
            );
            return None;
        }
        if let Some(&first) = self.state_index.get(&name.name) {
            b.error(
                Diagnostic::error("E0442", format!("state `{}` is declared twice", name.name))
                    .at(name.span)
                    .note(self.states[first].2, "first declared here"),
            );
            return None;
        }
        let slot = b.input_slot(&name.name, Var::Step);
        let init_slot = b.slot(iv);
        self.state_index.insert(name.name.clone(), self.states.len());
        self.states.push((
            StateSpec { name: name.name.clone(), slot, init: init_slot, rate: None, negate: false, bounds: None },
            u.dim,
            name.span,
        ));
        Some(Val { ty: Ty::Num(u.dim), var: Var::Step, op: Operand::Slot(slot) })
    }

    /// The bounds of the state just declared: of its dimension (E0456), per design at most,
    /// and in order when known. The initial value is clamped as every update is.
    fn state_bounds(&mut self, name: &ast::Ident, unit: &ast::UnitExpr, (lo, hi): &(Expr, Expr), scope: &Scope) {
        let b = &mut self.b;
        let Some(u) = b.unit(unit) else { return };
        let (lv, hv) = (b.expr(lo, scope), b.expr(hi, scope));
        let (Some(lv), Some(hv)) = (lv, hv) else { return };
        for (v, e) in [(lv, lo), (hv, hi)] {
            let why = if !fits(&v.ty, &u.dim) {
                format!("a bound of state `{}` must be {}, this is {}", name.name, u.dim, show_ty(&v.ty))
            } else if v.var > Var::Design {
                format!("a bound of state `{}` must not depend on the leg or a state (this is {})", name.name, v.var.name())
            } else {
                continue;
            };
            b.error(Diagnostic::error("E0456", why).at(e.span).note(unit.span, "declared here"));
            return;
        }
        if let (Some(l), Some(h)) = (lv.const_value(), hv.const_value()) {
            if !(l <= h) {
                b.error(
                    Diagnostic::error("E0456", format!("the bounds of state `{}` are in the wrong order", name.name))
                        .at(lo.span.to(hi.span))
                        .label(format!("{} is above {}", shortest(l), shortest(h))),
                );
                return;
            }
        }
        let (ls, hs) = (b.slot(lv), b.slot(hv));
        let st = &mut self.states.last_mut().expect("the state just declared").0;
        st.bounds = Some((ls, hs));
    }

    /// The stage graph over stages and lets, with the duplicate and reserved-name checks.
    fn stage_graph(&mut self) -> (Vec<Node>, Vec<&'w PipelineMember>) {
        let mut nodes: Vec<Node> = Vec::new();
        let mut members: Vec<&PipelineMember> = Vec::new();
        for m in &self.pipe.members {
            match m {
                PipelineMember::Stage(ast::Stage { name, span, .. }) => {
                    nodes.push(Node { name: name.name.clone(), kind: "stage", span: *span, deps: Vec::new() });
                    members.push(m);
                }
                PipelineMember::Let { name, .. } => {
                    nodes.push(Node { name: name.name.clone(), kind: "let", span: name.span, deps: Vec::new() });
                    members.push(m);
                }
                _ => {}
            }
        }
        let index: HashMap<String, usize> = first_index(&nodes).into_iter().map(|(k, v)| (k.to_string(), v)).collect();
        let mut deps: Vec<Vec<(usize, Span)>> = Vec::with_capacity(nodes.len());
        for m in &members {
            let mut r = Vec::new();
            match m {
                PipelineMember::Stage(st) => st.bindings.iter().for_each(|(_, e)| refs(e, &mut r)),
                PipelineMember::Let { value, .. } => refs(value, &mut r),
                _ => {}
            }
            let mut d: Vec<(usize, Span)> = Vec::new();
            let mut seen = HashSet::new();
            for (n, s) in r {
                if let Some(&j) = index.get(&n) {
                    if seen.insert(j) {
                        d.push((j, s));
                    }
                }
            }
            deps.push(d);
        }
        for (n, d) in nodes.iter_mut().zip(deps) {
            n.deps = d;
        }
        for (i, n) in nodes.iter().enumerate() {
            let j = index[&n.name];
            if j != i {
                self.b.error(
                    Diagnostic::error("E0443", format!("`{}` is defined twice in pipeline `{}`", n.name, self.pipe.name.name))
                        .at(n.span)
                        .note(nodes[j].span, "first definition"),
                );
            }
            if self.scope.locals.contains_key(&n.name) {
                self.b.error(
                    Diagnostic::error("E0443", format!("`{}` is already a state of pipeline `{}`", n.name, self.pipe.name.name)).at(n.span),
                );
            }
            if (n.kind == "stage" && matches!(n.name.as_str(), "leg" | "geometry" | "state"))
                || self.scope.atmospheres.contains_key(&n.name)
            {
                self.b.error(
                    Diagnostic::error("E0454", format!("a {} cannot be named `{}`", n.kind, n.name))
                        .at(match members[i] {
                            PipelineMember::Stage(st) => st.name.span,
                            _ => n.span,
                        })
                        .hint("`leg`, `geometry`, `state` and atmosphere names are taken: `leg.speed` must keep meaning the leg"),
                );
            }
        }
        (nodes, members)
    }

    /// Stages (their models inlined) and lets, in graph order.
    fn stages_and_lets(&mut self, nodes: &[Node], members: &[&'w PipelineMember], order: &[usize]) {
        for &i in order {
            // Poisoned until defined: a failed stage or let adds no follow-on errors.
            self.scope.poisoned.insert(nodes[i].name.clone());
            match members[i] {
                PipelineMember::Stage(st) => self.stage(st),
                PipelineMember::Let { name, unit, value } => {
                    let b = &mut self.b;
                    let Some(v) = b.expr(value, &self.scope).and_then(|v| model::declared_let(b, name, unit.as_ref(), value, v)) else {
                        continue;
                    };
                    b.name_slot(v, &name.name);
                    b.saw(name, &v.ty);
                    self.scope.poisoned.remove(&name.name);
                    self.scope.locals.insert(name.name.clone(), v);
                }
                _ => {}
            }
        }
    }

    fn stage(&mut self, st: &ast::Stage) {
        let ast::Stage { name, module, bindings, span, group } = st;
        let (span, group) = (*span, group.as_ref());
        let Some(model) = self.cx.world.models.get(&module.name) else {
            // A module that failed to load was reported by the loader; one never named by a
            // `use` needs one.
            if self.cx.world.uses.contains(&module.name) {
                self.reported_by_loader = true;
            } else {
                self.b.error(
                    Diagnostic::error("E0444", format!("model `{}` is not loaded", module.name))
                        .at(module.span)
                        .hint(format!("add `use {}` at the top of the file", module.name)),
                );
            }
            return;
        };
        let mut bound = Vec::new();
        let mut bind_ok = true;
        for (n, e) in bindings {
            match self.b.expr(e, &self.scope) {
                Some(v) => bound.push((n.clone(), v)),
                None => bind_ok = false,
            }
        }
        if !bind_ok {
            return;
        }
        let Some(bound) = model::share_among(&mut self.b, group, bound) else { return };
        let varied = self.stage_inputs.get(&name.name).cloned().unwrap_or_default();
        self.b.stage_path.push(name.name.clone());
        let outs = model::inline(&mut self.b, &model.item, &bound, span, &varied);
        self.b.stage_path.pop();
        if let Some(outs) = outs {
            for (k, v) in &outs {
                self.b.name_slot(*v, &format!("{}.{k}", name.name));
            }
            self.scope.poisoned.remove(&name.name);
            self.scope.groups.insert(name.name.clone(), model::with_count(outs, group));
        }
    }

    /// Rates and outputs read everything above. Returns the graph's sinks.
    fn rates_and_outputs(&mut self, node_index: &HashMap<&str, usize>) -> Vec<(String, Vec<usize>)> {
        let mut sinks = Vec::new();
        let mut output_names: HashMap<String, Span> = HashMap::new();
        let reads = |value: &Expr| -> Vec<usize> {
            let mut r = Vec::new();
            refs(value, &mut r);
            r.iter().filter_map(|(n, _)| node_index.get(n.as_str()).copied()).collect()
        };
        for m in &self.pipe.members {
            match m {
                PipelineMember::Rate { name, value } if self.rate(name, value) => {
                    sinks.push((format!("d{}/dt", name.name), reads(value)));
                }
                PipelineMember::Output { name, reduction, reduction_span, value, unit } => {
                    sinks.push((name.name.clone(), reads(value)));
                    let Some(o) = self.output(name, *reduction, *reduction_span, value, unit.as_ref()) else { continue };
                    self.b.saw(name, &crate::check::expr::Ty::Num(o.dim));
                    if let Some(first) = output_names.insert(o.name.clone(), name.span) {
                        self.b.error(
                            Diagnostic::error("E0451", format!("output `{}` is defined twice", name.name))
                                .at(name.span)
                                .note(first, "first defined here"),
                        );
                        continue;
                    }
                    self.outputs.push(o);
                }
                _ => {}
            }
        }
        sinks
    }

    /// `rate NAME = value`; false when it was not compiled (an error, reported or poisoned).
    fn rate(&mut self, name: &ast::Ident, value: &Expr) -> bool {
        let Some(&si) = self.state_index.get(&name.name) else {
            if !self.scope.poisoned.contains(&name.name) {
                self.b.error(
                    Diagnostic::error("E0445", format!("`rate {}` names no state", name.name))
                        .at(name.span)
                        .hint(format!("declare `state {}: <unit> = <initial value>`", name.name)),
                );
            }
            return false;
        };
        let Some(v) = self.b.expr(value, &self.scope) else { return false };
        let want = self.states[si].1.div(&Dim::base(2)).unwrap_or(Dim::NONE);
        if !fits(&v.ty, &want) {
            self.b.error(
                Diagnostic::error(
                    "E0446",
                    format!("the rate of `{}` must be {} (its unit per second), found {}", name.name, want, show_ty(&v.ty)),
                )
                .at(value.span)
                .label(format!("this is {}", show_ty(&v.ty))),
            );
            return false;
        }
        if let Some(first) = self.rate_spans.get(&si) {
            self.b.error(
                Diagnostic::error("E0447", format!("state `{}` has two rates", name.name)).at(name.span).note(*first, "first rate here"),
            );
            return false;
        }
        self.rate_spans.insert(si, name.span);
        self.states[si].0.rate = Some(self.b.slot(v));
        true
    }

    fn output(
        &mut self,
        name: &ast::Ident,
        reduction: Reduction,
        reduction_span: Span,
        value: &Expr,
        unit: Option<&ast::UnitExpr>,
    ) -> Option<OutputSpec> {
        let (dim, slot, state) = if reduction == Reduction::End {
            let st = match &value.kind {
                ExprKind::Path(p) if p.len() == 1 => self.state_index.get(&p[0].name),
                ExprKind::Path(p) if p.len() == 2 && p[0].name == "state" => self.state_index.get(&p[1].name),
                _ => None,
            };
            let Some(&si) = st else {
                if !refs_poisoned(value, &self.scope) {
                    self.b.error(
                        Diagnostic::error("E0448", "`end(...)` takes the name of a state")
                            .at(value.span)
                            .hint("`end(mass)` reports the state's value after the last step"),
                    );
                }
                return None;
            };
            (self.states[si].1, self.states[si].0.slot, Some(si))
        } else {
            let v = self.b.expr(value, &self.scope)?;
            let Some(d) = (match v.ty {
                Ty::Zero => Some(Dim::NONE),
                Ty::Num(d) => Some(d),
                _ => None,
            }) else {
                let hint = if v.ty == Ty::Bool {
                    "outputs are numbers: `if CONDITION then 1 else 0` counts a condition"
                } else {
                    "an output reduces one number per step: reduce an array first (`sum(a)`, `max(a)`) or take an element (`a[0]`)"
                };
                self.b.error(
                    Diagnostic::error("E0449", "an output must be a number")
                        .at(value.span)
                        .label(format!("this is {}", v.ty.show()))
                        .hint(hint),
                );
                return None;
            };
            let d = if reduction == Reduction::Integral { d.mul(&Dim::base(2)).unwrap_or(d) } else { d };
            (d, self.b.slot(v), None)
        };
        let (scale, offset, label) = match unit {
            Some(u) => {
                let un = self.b.unit(u)?;
                if un.dim != dim {
                    self.b.error(
                        Diagnostic::error("E0450", format!("output `{}` is {}, it cannot be shown in {}", name.name, dim, un.dim))
                            .at(u.span)
                            .note(
                                reduction_span,
                                if reduction == Reduction::Integral { "integral multiplies by time" } else { "reduced here" },
                            ),
                    );
                    return None;
                }
                (un.scale, un.offset, source_text(self.cx.world, u.span))
            }
            None => (1.0, 0.0, si_label(&dim)),
        };
        Some(OutputSpec { name: name.name.clone(), span: name.span, dim, reduction, slot, state, scale, offset, unit: label })
    }

    /// Output names that would repeat a table column; a pipeline with no outputs.
    fn check_outputs(&mut self) {
        for o in &self.outputs {
            if TABLE_COLUMNS.contains(&o.name.as_str()) {
                self.b.error(
                    Diagnostic::error("E0455", format!("output `{}` would repeat a column of legs.csv / missions.csv", o.name))
                        .at(o.span)
                        .hint("the tables already have case, geometry, mission, leg, kind, label, duration_s, length_m, speed_m_s, vrate_m_s, fpa_deg, legs and steps; rename the output"),
                );
            }
        }
        // Every declared output must have compiled, or an error must say why (a failure that
        // reported nothing would silently drop a column).
        let declared = self.pipe.members.iter().filter(|m| matches!(m, PipelineMember::Output { .. })).count();
        let reported = !self.b.diags.is_empty() || self.reported_by_loader || self.b.read_failed_table;
        if !reported && self.outputs.len() != declared {
            self.b.error(
                Diagnostic::error(
                    "E0001",
                    format!(
                        "internal error: {} of the outputs of pipeline `{}` could not be compiled",
                        declared - self.outputs.len(),
                        self.pipe.name.name
                    ),
                )
                .at(self.pipe.name.span),
            );
        }
        if self.outputs.is_empty() && !reported {
            self.b.error(
                Diagnostic::error("E0452", format!("pipeline `{}` has no outputs", self.pipe.name.name))
                    .at(self.pipe.name.span)
                    .hint("add e.g. `output fuel_kg = integral(mdot) [kg]`"),
            );
        }
    }

    /// The error-free program: negated rates folded into the update, then each code list
    /// fused (the lanes keep the unfused lists).
    fn finish(mut self, g: &GeometryDef, design_inputs: Vec<(String, u32)>) -> (Program, Vec<Departure>) {
        let [design_code, leg_code, mut step_code] = std::mem::take(&mut self.b.code);
        let [design_spans, leg_spans, mut step_spans] = std::mem::take(&mut self.b.spans);
        let solves = self.b.code_tables();
        fold_negated_rates(&mut self.states, &design_code, &leg_code, (&mut step_code, &mut step_spans), &self.outputs, &solves);
        // Slots read outside a code list (by another list, outputs, rates, states) stay stored.
        let mut outside = HashMap::<u32, usize>::new();
        for o in &self.outputs {
            *outside.entry(o.slot).or_default() += 1;
        }
        for r in &self.requires {
            *outside.entry(r.slot).or_default() += 1;
        }
        for e in &self.events {
            *outside.entry(e.slot).or_default() += 1;
        }
        // Fault sites' status slots are read by the step loop: a fused comparison must keep them.
        for site in &self.b.fault_sites {
            for slot in [site.status()].into_iter().chain(site.info()) {
                *outside.entry(slot).or_default() += 1;
            }
        }
        for (s, _, _) in &self.states {
            *outside.entry(s.init).or_default() += 1;
            if let Some((lo, hi)) = s.bounds {
                *outside.entry(lo).or_default() += 1;
                *outside.entry(hi).or_default() += 1;
            }
            if let Some(r) = s.rate {
                *outside.entry(r).or_default() += 1;
            }
        }
        let lists = [&design_code, &leg_code, &step_code];
        let others: Vec<HashMap<u32, usize>> = (0..3)
            .map(|k| {
                let mut other = outside.clone();
                for (j, l) in lists.iter().enumerate() {
                    if j != k {
                        for op in l.iter() {
                            for r in crate::vm::reads(op, &solves) {
                                *other.entry(r).or_default() += 1;
                            }
                        }
                    }
                }
                other
            })
            .collect();
        // What the step loop and the sweep write or read besides the lists: the rest of a
        // list's results may live in registers only (native code).
        let written_outside: Vec<u32> = self
            .states
            .iter()
            .map(|(s, _, _)| s.slot)
            .chain(self.leg_slots.iter().copied())
            .chain(design_inputs.iter().map(|(_, s)| *s))
            .collect();
        let keep =
            |k: usize| -> std::collections::HashSet<u32> { others[k].keys().copied().chain(written_outside.iter().copied()).collect() };
        let lane = |k: usize, ops: &Vec<Op>| Code::with_tables(ops.clone(), Arc::clone(&solves)).keeping(keep(k));
        let lane_code = [lane(0, &design_code), lane(1, &leg_code), lane(2, &step_code)];
        let fused: Vec<Code> = (0..3)
            .map(|k| crate::vm::fuse(lists[k].clone(), &solves, &|s| others[k].get(&s).copied().unwrap_or(0)).keeping(keep(k)))
            .collect();
        let Ok([design_code, leg_code, step_code]): Result<[Code; 3], _> = fused.try_into() else { unreachable!("three code lists") };
        let program = Program {
            pipeline: self.pipe.name.name.clone(),
            geometry: g.name.clone(),
            init: self.b.init.clone(),
            design_code,
            leg_code,
            step_code,
            lane_code,
            op_spans: [design_spans, leg_spans, step_spans],
            nonfinite_consts: std::mem::take(&mut self.b.nonfinite_consts),
            fault_sites: std::mem::take(&mut self.b.fault_sites),
            leg_slots: self.leg_slots,
            states: self.states.into_iter().map(|s| s.0).collect(),
            outputs: self.outputs,
            design_inputs,
            atmospheres: Arc::clone(&self.cx.atmospheres),
            names: self.b.names,
            requires: self.requires,
            events: self.events,
            rk4: false,
        };
        (program, self.b.departures)
    }
}

/// A per-step rate `r = -x` read by nothing but rates becomes "state -= x h": one op fewer
/// on the step's critical path, same bits. Equal rates share one slot (value numbering), so
/// every state whose rate is `r` is re-pointed together. Read counts are kept up to date as
/// ops go, so this is linear in the code and the states.
fn fold_negated_rates(
    states: &mut [(StateSpec, Dim, Span)],
    design: &[Op],
    leg: &[Op],
    (step, step_spans): (&mut Vec<Op>, &mut Vec<Option<Span>>),
    outputs: &[OutputSpec],
    solves: &crate::vm::Tables,
) {
    let mut reads: HashMap<u32, usize> = HashMap::new();
    for op in design.iter().chain(leg.iter()).chain(step.iter()) {
        for r in crate::vm::reads(op, solves) {
            *reads.entry(r).or_default() += 1;
        }
    }
    for o in outputs {
        *reads.entry(o.slot).or_default() += 1;
    }
    // The step op that writes each negation's result: (position, operand).
    let mut negation: HashMap<u32, (usize, u32)> = HashMap::new();
    for (pos, op) in step.iter().enumerate() {
        if let Op::Un(crate::vm::Un::Neg, d, x) = op {
            negation.entry(*d).or_insert((pos, *x));
        }
    }
    let mut by_rate: HashMap<u32, Vec<usize>> = HashMap::new();
    for (i, (st, _, _)) in states.iter().enumerate() {
        if let Some(r) = st.rate {
            by_rate.entry(r).or_default().push(i);
        }
    }
    let mut removed = vec![false; step.len()];
    for i in 0..states.len() {
        let Some(r) = states[i].0.rate else { continue };
        if states[i].0.negate {
            continue;
        }
        // A state folded before reads `r` as its (negated) rate: that counts as a reader.
        if reads.get(&r).copied().unwrap_or(0) != 0 {
            continue;
        }
        let Some(&(pos, x)) = negation.get(&r) else { continue };
        removed[pos] = true;
        *reads.get_mut(&x).expect("the negation reads x") -= 1;
        let sharing: Vec<usize> = by_rate.remove(&r).unwrap_or_default();
        for &k in &sharing {
            states[k].0.rate = Some(x);
            states[k].0.negate = true;
        }
        *reads.entry(x).or_default() += sharing.len();
    }
    let mut k = 0;
    step.retain(|_| {
        k += 1;
        !removed[k - 1]
    });
    let mut k = 0;
    step_spans.retain(|_| {
        k += 1;
        !removed[k - 1]
    });
}
