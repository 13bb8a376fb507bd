//! Model modules inlined into the program that uses them: inputs bound to values, lets and
//! outputs compiled in order. Also a module checked on its own, every input an unknown.

use std::collections::{HashMap, HashSet};

use crate::check::array::{fits_decl, retyped, show_decl};
use crate::check::expr::{plain_zero_in_offset_unit, show_ty, Builder, Operand, Scope, Ty, Val, Var};
use crate::diag::{Diagnostic, Span};
use crate::syntax::ast::{self, Expr, ModelMember};
use crate::units::Dim;

/// A `let` value against its declared unit, in a model or a pipeline: E0332 for a plain 0
/// in an offset unit, E0426 for another dimension; the value takes the declared dimension
/// (a plain `0` included). None when an error was reported.
pub fn declared_let(b: &mut Builder, name: &ast::Ident, unit: Option<&ast::UnitExpr>, value: &Expr, v: Val) -> Option<Val> {
    let Some(u) = unit else { return Some(v) };
    let Some(un) = b.unit(u) else { return Some(v) };
    plain_zero_in_offset_unit(b, &v.ty, &un, value.span, u.span);
    if !fits_decl(&v.ty, &un.dim, u.shape) {
        b.error(
            Diagnostic::error(
                "E0426",
                format!("`{}` is declared {} but its value is {}", name.name, show_decl(&un.dim, u.shape), show_ty(&v.ty)),
            )
            .at(value.span)
            .label(format!("this is {}", show_ty(&v.ty)))
            .note(u.span, "declared here"),
        );
        return None;
    }
    b.declared(v, u, un.dim, value.span, &name.name)
}

/// The bindings of a stage of N copies as each copy sees them: a `share` binding is the
/// total divided by N, an `each` binding the value itself; a binding without a mark is E0458,
/// since only the user knows whether a drag area is the vehicle's or a rotor's.
pub fn share_among(b: &mut Builder, group: Option<&ast::StageGroup>, bound: Vec<(ast::Ident, Val)>) -> Option<Vec<(ast::Ident, Val)>> {
    let Some(g) = group else { return Some(bound) };
    let n = Val::constant(Ty::Num(Dim::NONE), g.count as f64);
    let mut out = Vec::with_capacity(bound.len());
    for ((name, v), mark) in bound.into_iter().zip(&g.marks) {
        let v = match mark {
            Some((ast::Mark::Each, _)) => v,
            Some((ast::Mark::Share, _)) => {
                if v.ty == Ty::Bool {
                    b.error(Diagnostic::error("E0458", format!("`share {}` divides a quantity, not a condition", name.name)).at(name.span));
                    return None;
                }
                if v.ty.array_len().is_some() {
                    b.map1(v, name.span, |b, x| Some(b.bin(crate::vm::Bin::Div, x, n, x.ty)))?
                } else {
                    b.bin(crate::vm::Bin::Div, v, n, v.ty)
                }
            }
            None => {
                b.error(
                    Diagnostic::error("E0458", format!("say whether `{}` is each copy's or the vehicle's, shared among the {}", name.name, g.count))
                        .at(name.span)
                        .note(g.span, format!("{} copies", g.count))
                        .hint(format!(
                            "write `each {0} = ...` for a value every copy has (a density, a speed), or `share {0} = ...` for a vehicle total divided among them (a weight, a drag area)",
                            name.name
                        )),
                );
                return None;
            }
        };
        out.push((name, v));
    }
    Some(out)
}

/// A stage's outputs, with `count` (the number of copies) for a stage of several.
pub fn with_count(mut outs: HashMap<String, Val>, group: Option<&ast::StageGroup>) -> HashMap<String, Val> {
    if let Some(g) = group {
        outs.entry("count".to_string()).or_insert(Val::constant(Ty::Num(Dim::NONE), g.count as f64));
    }
    outs
}

/// Inlines a model module: binds inputs, compiles its definitions, returns its outputs. An
/// unbound input with a default that `varied` names is an input slot set per design point
/// instead (a swept model parameter).
pub fn inline(
    b: &mut Builder,
    model: &ast::Model,
    bindings: &[(ast::Ident, Val)],
    at: Span,
    varied: &HashMap<String, u32>,
) -> Option<HashMap<String, Val>> {
    let inputs: Vec<&str> = model
        .members
        .iter()
        .filter_map(|m| match m {
            ModelMember::Input { name, .. } | ModelMember::TableInput(ast::TableInput { name, .. }) => Some(name.name.as_str()),
            _ => None,
        })
        .collect();
    let mut m = Inliner {
        b,
        model,
        at,
        varied,
        input_set: inputs.iter().copied().collect(),
        bound_to: HashMap::new(),
        scope: Scope { what: "model", ..Scope::default() },
        declared_out: HashMap::new(),
        declared_order: Vec::new(),
        offset_out: HashMap::new(),
        outputs: HashMap::new(),
        required: HashMap::new(),
        ok: true,
    };
    let first_site = m.b.fault_sites.len();
    let first_reused = m.b.reused_sites.len();
    let first_diag = m.b.diags.len();
    // A model checked alone is used nowhere.
    let used = at != model.id.span;
    if used {
        m.b.used_at.push((model.id.name.clone(), at));
    }
    m.check_bindings(bindings, &inputs);
    let outer = m.local_functions();
    // The model sees the world's tables and its own, not those of a model it is used in.
    let outer_data = std::mem::replace(&mut m.b.data, (*m.b.world_data).clone());
    if let Some(own) = m.b.model_data.get(&model.id.name).cloned() {
        m.b.data.extend(own);
    }
    for member in &model.members {
        let name = match member {
            ModelMember::Function(_) | ModelMember::Table(_) => None,
            ModelMember::Stage(st) => {
                m.stage(st);
                None
            }
            ModelMember::Input { name, unit, default } => m.input(name, unit, default.as_ref()).map(|v| (name, v)),
            ModelMember::TableInput(ti) => m.table_input(ti).map(|v| (&ti.name, v)),
            ModelMember::Output { name, unit } => {
                m.output(name, unit);
                None
            }
            ModelMember::Let { name, unit, value } => m.let_(name, unit.as_ref(), value).map(|v| (name, v)),
            ModelMember::Assign { name, value } => m.assign(name, value).map(|v| (name, v)),
            ModelMember::Require(r) => {
                m.require(r);
                None
            }
        };
        match (name, member) {
            (Some((name, v)), _) => m.define(name, v),
            (
                None,
                ModelMember::Output { .. }
                | ModelMember::Function(_)
                | ModelMember::Table(_)
                | ModelMember::Stage(_)
                | ModelMember::Require(_),
            ) => {}
            // A definition that failed poisons its name, so its uses add no follow-on errors.
            (
                None,
                ModelMember::Input { name, .. }
                | ModelMember::TableInput(ast::TableInput { name, .. })
                | ModelMember::Let { name, .. }
                | ModelMember::Assign { name, .. },
            ) => {
                m.ok = false;
                if !m.scope.locals.contains_key(&name.name) {
                    m.scope.poisoned.insert(name.name.clone());
                }
            }
        }
    }
    m.unassigned_outputs();
    if used {
        m.b.note_stages_on(first_diag, at);
    }
    // A failure inside the model at run time names the stage that used it, also for the
    // sites of earlier solves that a shared solve of this model's code reused.
    if used {
        m.b.used_at.pop();
        let mut reused: Vec<usize> = m.b.reused_sites[first_reused..].iter().copied().filter(|&i| i < first_site).collect();
        reused.sort_unstable();
        reused.dedup();
        let sites = reused.into_iter().chain(first_site..m.b.fault_sites.len());
        for i in sites {
            m.b.fault_sites[i].via.push((model.id.name.clone(), at));
        }
    }
    m.b.functions = outer;
    m.b.data = outer_data;
    m.ok.then_some(m.outputs)
}

/// How deep models may use one another (each stage is inlined).
const MAX_MODEL_DEPTH: usize = 32;
/// How many stages inside models one program may inline (as functions' calls are capped):
/// a model that uses another twice, 20 levels deep, would otherwise inline a million.
const MAX_INLINED_STAGES: usize = 10_000;

/// One model being inlined.
struct Inliner<'a, 'm> {
    b: &'a mut Builder,
    model: &'m ast::Model,
    /// The stage that uses the model.
    at: Span,
    varied: &'a HashMap<String, u32>,
    input_set: HashSet<&'m str>,
    /// Each input's binding: the first, when an input is bound twice (E0431).
    bound_to: HashMap<&'a str, &'a (ast::Ident, Val)>,
    scope: Scope,
    declared_out: HashMap<String, (Dim, Span, Option<Option<u32>>)>,
    declared_order: Vec<String>,
    /// Outputs declared in `degC`/`degF`: a plain 0 assigned to one is E0332.
    offset_out: HashMap<String, (crate::units::Unit, Span)>,
    outputs: HashMap<String, Val>,
    /// Each requirement's name, where first defined (E0702 for a second).
    required: HashMap<&'m str, Span>,
    ok: bool,
}

impl<'a, 'm> Inliner<'a, 'm> {
    /// Makes the model's own functions callable (hiding world functions of the same name)
    /// and returns the functions as they were, to restore after the model.
    fn local_functions(&mut self) -> HashMap<String, std::sync::Arc<ast::Function>> {
        // The world's functions and the model's own: not those of a model it is used in.
        let outer = std::mem::replace(&mut self.b.functions, (*self.b.world_functions).clone());
        let mut local: HashMap<&str, Span> = HashMap::new();
        for member in &self.model.members {
            let ModelMember::Function(f) = member else { continue };
            if let Some(first) = local.insert(f.name.name.as_str(), f.name.span) {
                self.b.error(
                    Diagnostic::error("E0421", format!("`{}` is defined twice in model `{}`", f.name.name, self.model.id.name))
                        .at(f.name.span)
                        .note(first, "first defined here"),
                );
                continue;
            }
            self.b.functions.insert(f.name.name.clone(), std::sync::Arc::new(f.clone()));
        }
        outer
    }

    fn check_bindings(&mut self, bindings: &'a [(ast::Ident, Val)], inputs: &[&str]) {
        let model = &self.model.id.name;
        for binding @ (name, _) in bindings {
            if let Some((first, _)) = self.bound_to.get(name.name.as_str()).copied() {
                self.b.error(
                    Diagnostic::error("E0431", format!("input `{}` of `{model}` is bound twice", name.name))
                        .at(name.span)
                        .note(first.span, "first bound here")
                        .hint("remove one of the bindings"),
                );
                self.ok = false;
            }
            self.bound_to.entry(name.name.as_str()).or_insert(binding);
            if !self.input_set.contains(name.name.as_str()) {
                let d = Diagnostic::error("E0420", format!("model `{model}` has no input `{}`", name.name)).at(name.span);
                let c: Vec<String> = inputs.iter().map(|s| s.to_string()).collect();
                self.b.error(match crate::check::expr::closest(&name.name, c.iter()) {
                    Some(s) => d.hint(format!("did you mean `{s}`?")),
                    None => d.hint(format!("inputs of `{model}`: {}", inputs.join(", "))),
                });
                self.ok = false;
            }
        }
    }

    /// `stage NAME = MODULE { ... }` inside a model: the other model inlined with bindings
    /// from this one's scope, its outputs readable as `NAME.output`. A model that uses
    /// itself, directly or through others, is E0457.
    fn stage(&mut self, st: &ast::Stage) {
        let ast::Stage { name, module, bindings, span, group } = st;
        let (span, group) = (*span, group.as_ref());
        let fail = |me: &mut Self| {
            me.ok = false;
            me.scope.poisoned.insert(name.name.clone());
        };
        let Some(sub) = self.b.models.get(&module.name).cloned() else {
            if !self.b.failed_uses.contains(&module.name) {
                self.b.error(
                    Diagnostic::error("E0444", format!("model `{}` is not loaded", module.name))
                        .at(module.span)
                        .hint(format!("add `use {}` at the top of the file that defines `{}`", module.name, self.model.id.name)),
                );
            }
            return fail(self);
        };
        let here = &self.model.id.name;
        if sub.id.name == *here || self.b.inlining.contains(&sub.id.name) {
            let chain: Vec<String> = self.b.inlining.iter().chain([here, &sub.id.name]).map(|m| format!("`{m}`")).collect();
            self.b.error(
                Diagnostic::error("E0457", format!("models use each other in a cycle: {}", chain.join(" -> ")))
                    .at(module.span)
                    .hint("models are inlined where they are used, so they cannot use themselves; pass the value in as an input"),
            );
            return fail(self);
        }
        if self.b.inlining.len() >= MAX_MODEL_DEPTH {
            self.b.error(
                Diagnostic::error("E0457", format!("models use each other more than {MAX_MODEL_DEPTH} deep at `{}`", sub.id.name))
                    .at(module.span)
                    .hint("each stage is inlined; a chain this deep is almost certainly a mistake"),
            );
            return fail(self);
        }
        self.b.stages_inlined += 1;
        if self.b.stages_inlined > MAX_INLINED_STAGES {
            // Once: every stage still to come fails too, and would repeat it.
            if self.b.stages_inlined == MAX_INLINED_STAGES + 1 {
                self.b.error(
                    Diagnostic::error("E0457", format!("the models used here expand to more than {MAX_INLINED_STAGES} inlined stages"))
                        .at(module.span)
                        .note(sub.id.span, format!("`{}` is defined here", sub.id.name))
                        .hint("each stage is inlined: a model that uses another several times, many levels deep, grows exponentially"),
                );
            }
            return fail(self);
        }
        if self.scope.locals.contains_key(&name.name) || self.scope.groups.contains_key(&name.name) {
            self.b.error(Diagnostic::error("E0421", format!("`{}` is defined twice in model `{here}`", name.name)).at(name.span));
            return fail(self);
        }
        let mut bound = Vec::new();
        for (n, e) in bindings {
            match self.b.expr(e, &self.scope) {
                Some(v) => bound.push((n.clone(), v)),
                None => return fail(self),
            }
        }
        let Some(bound) = share_among(self.b, group, bound) else { return fail(self) };
        self.b.inlining.push(here.clone());
        self.b.stage_path.push(name.name.clone());
        let outs = inline(self.b, &sub, &bound, span, &HashMap::new());
        self.b.stage_path.pop();
        self.b.inlining.pop();
        match outs {
            Some(outs) => {
                self.scope.groups.insert(name.name.clone(), with_count(outs, group));
            }
            None => fail(self),
        }
    }

    fn define(&mut self, name: &ast::Ident, v: Val) {
        if self.scope.locals.contains_key(&name.name) {
            self.b.error(
                Diagnostic::error("E0421", format!("`{}` is defined twice in model `{}`", name.name, self.model.id.name)).at(name.span),
            );
        }
        self.b.name_slot(v, &name.name);
        self.b.saw(name, &v.ty);
        self.scope.locals.insert(name.name.clone(), v);
    }

    /// An input: its binding, a swept slot, or its default.
    fn input(&mut self, name: &ast::Ident, unit: &ast::UnitExpr, default: Option<&Expr>) -> Option<Val> {
        let b = &mut *self.b;
        let u = b.unit(unit)?;
        let model = &self.model.id.name;
        match (self.bound_to.get(name.name.as_str()).copied(), default) {
            (Some((n, v)), _) => {
                plain_zero_in_offset_unit(b, &v.ty, &u, n.span, unit.span);
                if !fits_decl(&v.ty, &u.dim, unit.shape) {
                    let declared = show_decl(&u.dim, unit.shape);
                    b.error(
                        Diagnostic::error(
                            "E0422",
                            format!("input `{}` of `{model}` expects {declared}, the binding is {}", name.name, show_ty(&v.ty)),
                        )
                        .at(n.span)
                        .label(format!("bound to {}", show_ty(&v.ty)))
                        .note(unit.span, format!("declared {declared}"))
                        .hint("convert the bound value, or if the mismatch is deliberate write `(...) as UNIT because \"reason\"`"),
                    );
                    return None;
                }
                b.declared(*v, unit, u.dim, n.span, &name.name)
            }
            (None, Some(_)) if self.varied.contains_key(&name.name) => {
                let v = Val { ty: Ty::Num(u.dim), var: Var::Design, op: Operand::Slot(self.varied[&name.name]) };
                b.declared(v, unit, u.dim, name.span, &name.name)
            }
            (None, Some(def)) => {
                let v = b.expr(def, &Scope { what: "model", ..Scope::default() })?;
                plain_zero_in_offset_unit(b, &v.ty, &u, def.span, unit.span);
                if !fits_decl(&v.ty, &u.dim, unit.shape) {
                    b.error(
                        Diagnostic::error(
                            "E0423",
                            format!(
                                "the default of input `{}` is {}, declared {}",
                                name.name,
                                show_ty(&v.ty),
                                show_decl(&u.dim, unit.shape)
                            ),
                        )
                        .at(def.span),
                    );
                    return None;
                }
                b.declared(v, unit, u.dim, def.span, &name.name)
            }
            (None, None) => {
                b.error(
                    Diagnostic::error("E0424", format!("input `{}` of model `{model}` is not bound", name.name))
                        .at(self.at)
                        .label("in this stage")
                        .note(name.span, format!("input declared here ({})", u.dim))
                        .hint(format!("add `{} = <expression>` to the stage's bindings", name.name)),
                );
                None
            }
        }
    }

    /// A table input: its binding (a file or a declared table) or its default path, with
    /// the columns the model declares.
    fn table_input(&mut self, ti: &ast::TableInput) -> Option<Val> {
        let model = &self.model.id.name;
        if let Some((n, v)) = self.bound_to.get(ti.name.name.as_str()).copied() {
            return self.b.bound_table_input(ti, *v, model, n.span);
        }
        let Some(path) = &ti.default else {
            let example = if ti.family { "\"polars/{}.csv\"" } else { "\"blade.csv\"" };
            self.b.error(
                Diagnostic::error("E0424", format!("input `{}` of model `{model}` is not bound", ti.name.name))
                    .at(self.at)
                    .label("in this stage")
                    .note(ti.name.span, "a table input, declared here")
                    .hint(format!("add `{} = {example}` to the stage's bindings (the path relative to the study file)", ti.name.name)),
            );
            return None;
        };
        let v = self.b.text_value(path)?;
        self.b.bound_table_input(ti, v, model, path.span)
    }

    fn output(&mut self, name: &ast::Ident, unit: &ast::UnitExpr) {
        let Some(u) = self.b.unit(unit) else {
            self.ok = false;
            return;
        };
        if u.offset != 0.0 {
            self.offset_out.insert(name.name.clone(), (u, unit.span));
        }
        if self.declared_out.insert(name.name.clone(), (u.dim, name.span, unit.shape)).is_some() {
            self.b.error(Diagnostic::error("E0425", format!("output `{}` is declared twice", name.name)).at(name.span));
        } else {
            self.declared_order.push(name.name.clone());
        }
    }

    fn let_(&mut self, name: &ast::Ident, unit: Option<&ast::UnitExpr>, value: &Expr) -> Option<Val> {
        let v = self.b.expr(value, &self.scope)?;
        declared_let(self.b, name, unit, value, v)
    }

    fn assign(&mut self, name: &ast::Ident, value: &Expr) -> Option<Val> {
        let model = &self.model.id.name;
        let Some(&(dim, declared, shape)) = self.declared_out.get(&name.name) else {
            let msg = if self.input_set.contains(name.name.as_str()) {
                format!("`{}` is an input of `{model}` and cannot be assigned", name.name)
            } else {
                format!("`{}` is not a declared output of `{model}`", name.name)
            };
            self.b.error(
                Diagnostic::error("E0427", msg)
                    .at(name.span)
                    .hint(format!("declare it first with `out {}: <unit>`, or use `let` for a local value", name.name)),
            );
            return None;
        };
        let b = &mut *self.b;
        let v = b.expr(value, &self.scope)?;
        if let Some((u, at)) = self.offset_out.get(&name.name) {
            plain_zero_in_offset_unit(b, &v.ty, u, value.span, *at);
        }
        if !fits_decl(&v.ty, &dim, shape) {
            let want = show_decl(&dim, shape);
            b.error(
                Diagnostic::error("E0428", format!("output `{}` is declared {want} but is assigned {}", name.name, show_ty(&v.ty)))
                    .at(value.span)
                    .label(format!("this is {}", show_ty(&v.ty)))
                    .note(declared, format!("declared {want}"))
                    .hint("fix the formula, or if the printed model really mixes dimensions write `(...) as UNIT because \"reason\"`"),
            );
            return None;
        }
        if self.outputs.contains_key(&name.name) {
            b.error(Diagnostic::error("E0429", format!("output `{}` is assigned twice", name.name)).at(name.span));
            return None; // and not defined a second time (no E0421 on top)
        }
        let v = retyped(v, dim);
        self.outputs.insert(name.name.clone(), v);
        Some(v)
    }

    /// `require NAME: CONDITION`: compiled in the model's scope and handed to the program
    /// that inlines the model as a requirement of the stage, named by the stages that lead
    /// to it (`rotor.tip_mach`, `vehicle.rotor.tip_mach`).
    fn require(&mut self, r: &'m ast::Require) {
        let owner = format!("model `{}`", self.model.id.name);
        if !crate::check::require::first_of_its_name(self.b, &mut self.required, r, &owner) {
            return;
        }
        let Some(v) = self.b.expr(&r.cond, &self.scope) else { return };
        if !crate::check::require::is_condition(self.b, r, &v) {
            return;
        }
        if v.op == Operand::Const(0.0) {
            self.b.error(
                Diagnostic::warning(
                    "E0780",
                    format!("requirement `{}` of `{}` is false for every case (its inputs are constants)", r.name.name, self.model.id.name),
                )
                .at(r.cond.span)
                .label("false")
                .hint("every case that uses the model here is infeasible; change the inputs the stage binds, or the model's defaults"),
            );
        }
        let name: Vec<&str> = self.b.stage_path.iter().map(String::as_str).chain([r.name.name.as_str()]).collect();
        let name = name.join(".");
        let var = if v.var == Var::Const { Var::Design } else { v.var };
        self.b.name_slot(v, &format!("require.{name}"));
        let slot = self.b.slot(v);
        self.b.model_requires.push(crate::check::require::Requirement { name, span: r.name.span, slot, var });
    }

    /// E0430 for each declared output never assigned, in declaration order, when nothing
    /// else failed (a failed assignment already said why).
    fn unassigned_outputs(&mut self) {
        if !self.ok {
            return;
        }
        for n in &self.declared_order {
            if !self.outputs.contains_key(n) {
                self.b.error(
                    Diagnostic::error("E0430", format!("output `{n}` of model `{}` is never assigned", self.model.id.name))
                        .at(self.declared_out[n].1)
                        .hint(format!("add `{n} = <expression>`")),
                );
                self.ok = false;
            }
        }
    }
}

/// Checks a model on its own, with every input an unknown per-step value; the builder keeps
/// the diagnostics and departures.
pub fn check_alone(model: &ast::Model, b: &mut Builder) {
    let mut binds = Vec::new();
    let mut any_length = false;
    for m in &model.members {
        // A table input is known only where the model is used, like an array of any length.
        if matches!(m, ModelMember::TableInput(_)) {
            any_length = true;
        }
        if let ModelMember::Input { name, unit, default: None } = m {
            if let Some(u) = b.unit(unit) {
                match b.unknown_of(unit, u.dim, name) {
                    Some(v) => binds.push((name.clone(), v)),
                    None if unit.shape == Some(None) => any_length = true,
                    None => {}
                }
            }
        }
    }
    // An input of any length is known only where the model is used: it is checked there.
    if !any_length {
        inline(b, model, &binds, model.id.span, &HashMap::new());
    }
    // The model's own functions, each on its own (with the others callable).
    let outer = b.functions.clone();
    for member in &model.members {
        if let ModelMember::Function(f) = member {
            b.functions.entry(f.name.name.clone()).or_insert_with(|| std::sync::Arc::new(f.clone()));
        }
    }
    for member in &model.members {
        if let ModelMember::Function(f) = member {
            b.check_function(f);
        }
    }
    b.functions = outer;
}
