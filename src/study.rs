//! The semantic phase: missions become legs, geometries become parameter lists, and each
//! (pipeline, geometry) pair is compiled into one [`Program`] with its model modules
//! inlined in stage-graph order.

use std::collections::HashMap;
use std::sync::Arc;

use crate::atmosphere::{self, Atmosphere};
use crate::compile::{fits, show_ty, Builder, Departure, Operand, Scope, Ty, Val, Var};
use crate::diag::{Diagnostic, FileId, Span};
use crate::loader::{Sourced, World};
use crate::plan;
use crate::syntax::ast::{self, Expr, ExprKind, LegKind, ModelMember, PipelineMember, Reduction};
use crate::units::{Dim, Ratio};
use crate::vm::{Code, Op};

// ---------------------------------------------------------------- legs

/// The quantities `leg.*` offers, their dimensions (m, kg, s exponents) and meaning.
pub const LEG_FIELDS: &[(&str, [i32; 3], &str)] = &[
    ("duration", [0, 0, 1], "leg time"),
    ("length", [1, 0, 0], "distance flown (waypoint distance unless `length` is given)"),
    ("speed", [1, 0, -1], "length / duration"),
    ("vrate", [1, 0, -1], "vertical rate dz / duration (negative when descending)"),
    ("dx", [1, 0, 0], "x change"),
    ("dy", [1, 0, 0], "y change"),
    ("dz", [1, 0, 0], "altitude change"),
    ("horizontal", [1, 0, 0], "horizontal distance between the waypoints"),
    ("fpa", [0, 0, 0], "flight-path angle atan2(dz, horizontal), radians (0 when hovering)"),
    ("z_start", [1, 0, 0], "altitude at the start"),
    ("z_end", [1, 0, 0], "altitude at the end"),
    ("index", [0, 0, 0], "leg number, from 1"),
];
/// Boolean leg flags, after [`LEG_FIELDS`] in the slot order.
pub const LEG_FLAGS: &[&str] = &["is_climb", "is_descend", "is_cruise", "is_hover"];

#[derive(Clone, Debug, serde::Serialize)]
pub struct LegData {
    pub index: usize,
    pub kind: LegKind,
    pub label: String,
    pub duration: f64,
    pub length: f64,
    pub length_overridden: bool,
    pub speed: f64,
    pub vrate: f64,
    pub dx: f64,
    pub dy: f64,
    pub dz: f64,
    pub horizontal: f64,
    pub fpa: f64,
    pub x_start: f64,
    pub x_end: f64,
    pub z_start: f64,
    pub z_end: f64,
}

impl LegData {
    /// Values in the slot order of [`LEG_FIELDS`] then [`LEG_FLAGS`].
    pub fn values(&self) -> Vec<f64> {
        let f = |b: bool| if b { 1.0 } else { 0.0 };
        vec![
            self.duration,
            self.length,
            self.speed,
            self.vrate,
            self.dx,
            self.dy,
            self.dz,
            self.horizontal,
            self.fpa,
            self.z_start,
            self.z_end,
            self.index as f64,
            f(self.kind == LegKind::Climb),
            f(self.kind == LegKind::Descend),
            f(self.kind == LegKind::Cruise),
            f(self.kind == LegKind::Hover),
        ]
    }
}

/// A `let` value against its declared unit, in a model or a pipeline: E0332 for a plain 0
/// in an offset unit, E0426 for another dimension; the value takes the declared dimension
/// (a plain `0` included). None when an error was reported.
fn declared_let(b: &mut Builder, name: &ast::Ident, unit: Option<&ast::UnitExpr>, value: &Expr, v: Val) -> Option<Val> {
    let Some(u) = unit else { return Some(v) };
    let Some(un) = b.unit(u) else { return Some(v) };
    crate::compile::plain_zero_in_offset_unit(b, &v.ty, &un, value.span, u.span);
    if !fits(&v.ty, &un.dim) {
        b.error(
            Diagnostic::error("E0426", format!("`{}` is declared {} but its value is {}", name.name, un.dim, show_ty(&v.ty)))
                .at(value.span)
                .label(format!("this is {}", show_ty(&v.ty)))
                .note(u.span, "declared here"),
        );
        return None;
    }
    Some(Val { ty: Ty::Num(un.dim), ..v })
}

/// The most Euler steps one mission may take: far beyond any preliminary-design need, and a
/// run stays within minutes per case.
pub const MAX_MISSION_STEPS: f64 = 1e9;

/// E0477 when `m` at step `dt` would take more than [`MAX_MISSION_STEPS`] steps (or an
/// uncountable number), reported at `at` (where the study or sweep names the mission).
pub fn check_step_count(m: &MissionData, dt: f64, at: Span, diags: &mut Vec<Diagnostic>) {
    let steps: f64 = m.legs.iter().map(|l| (l.duration / dt).ceil().max(1.0)).sum();
    if !(steps <= MAX_MISSION_STEPS) {
        diags.push(
            Diagnostic::error("E0477", format!("mission `{}` would take {steps:.3e} steps of {dt} s", m.name))
                .at(at)
                .label(format!("at most {MAX_MISSION_STEPS:.0e} steps per mission"))
                .hint("use a longer integrator step, or shorter legs"),
        );
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct MissionData {
    pub name: String,
    pub title: String,
    pub legs: Vec<LegData>,
}

fn dim3(e: [i32; 3]) -> Dim {
    let mut d = Dim::NONE;
    for i in 0..3 {
        d.0[i] = Ratio::int(e[i]);
    }
    d
}

fn const_expr(b: &mut Builder, e: &Expr, want: Dim, what: &str) -> Option<f64> {
    let v = b.expr(e, &Scope::default())?;
    if !fits(&v.ty, &want) {
        b.error(
            Diagnostic::error("E0401", format!("{what} must be {want}, found {}", show_ty(&v.ty)))
                .at(e.span)
                .label(format!("this is {}", show_ty(&v.ty))),
        );
        return None;
    }
    let x = v.const_value()?;
    if !x.is_finite() {
        b.error(Diagnostic::error("E0402", format!("{what} is not a finite number")).at(e.span).label(format!("evaluates to {x}")));
        return None;
    }
    Some(x)
}

/// Evaluates a mission's waypoints into legs with their derived quantities.
/// Checks and derives a mission; its dimension departures (if any) go to `departures`.
pub fn mission(m: &ast::Mission, diags: &mut Vec<Diagnostic>, departures: &mut Vec<Departure>) -> Option<MissionData> {
    let mut b = Builder::default();
    let length = Dim::base(0);
    let time = Dim::base(2);
    let point = |b: &mut Builder, p: &ast::Point| -> Option<[f64; 3]> {
        let c: Vec<Option<f64>> = p.coords.iter().map(|e| const_expr(b, e, length, "a waypoint coordinate")).collect();
        let c: Vec<f64> = c.into_iter().collect::<Option<Vec<_>>>()?;
        Some(if c.len() == 2 { [c[0], 0.0, c[1]] } else { [c[0], c[1], c[2]] })
    };
    let mut at = point(&mut b, &m.start);
    let mut legs = Vec::new();
    if m.legs.is_empty() {
        b.error(
            Diagnostic::error("E0403", format!("mission `{}` has no legs", m.name.name))
                .at(m.name.span)
                .hint("add legs such as `climb to (0 m, 0 m, 250 ft) in 1 min`"),
        );
    }
    for (i, leg) in m.legs.iter().enumerate() {
        let dur = const_expr(&mut b, &leg.duration, time, "a leg duration");
        if let Some(d) = dur {
            if d <= 0.0 {
                b.error(Diagnostic::error("E0404", "a leg must last longer than zero").at(leg.duration.span).label(format!("{d} s")));
            }
        }
        let to = match &leg.to {
            Some(p) => point(&mut b, p),
            None => at,
        };
        let len_override = leg.length.as_ref().map(|e| (const_expr(&mut b, e, length, "a leg length"), e.span));
        let (Some(from), Some(to), Some(dur)) = (at, to, dur) else {
            at = None;
            continue;
        };
        let (dx, dy, dz) = (to[0] - from[0], to[1] - from[1], to[2] - from[2]);
        let horizontal = (dx * dx + dy * dy).sqrt();
        let dist = (dx * dx + dy * dy + dz * dz).sqrt();
        let kind_ok = match leg.kind {
            LegKind::Climb => dz > 0.0,
            LegKind::Descend => dz < 0.0,
            LegKind::Cruise => dz == 0.0 && horizontal > 0.0,
            LegKind::Hover => true,
        };
        if !kind_ok {
            let why = match leg.kind {
                LegKind::Climb => format!("a climb must gain altitude, this leg changes z by {dz} m"),
                LegKind::Descend => format!("a descent must lose altitude, this leg changes z by {dz} m"),
                _ if dz != 0.0 => format!("a cruise is level flight, this leg changes z by {dz} m"),
                _ => "a cruise must move horizontally; use `hover ... for <time>` to stay in place".into(),
            };
            b.error(
                Diagnostic::error("E0405", format!("leg {} is not a {}", i + 1, leg.kind.name()))
                    .at(leg.span)
                    .label(why)
                    .hint("the leg kind must match its waypoints: climb (dz > 0), descend (dz < 0), cruise (level), hover (no motion)"),
            );
        }
        let (len, overridden) = match len_override {
            Some((Some(l), span)) => {
                if l < 0.0 {
                    b.error(Diagnostic::error("E0406", "a leg length cannot be negative").at(span));
                }
                (l, true)
            }
            Some((None, _)) => (dist, true),
            None => (dist, false),
        };
        legs.push(LegData {
            index: i + 1,
            kind: leg.kind,
            label: leg.label.as_ref().map(|s| s.value.clone()).unwrap_or_default(),
            duration: dur,
            length: len,
            length_overridden: overridden,
            speed: len / dur,
            vrate: dz / dur,
            dx,
            dy,
            dz,
            horizontal,
            fpa: dz.atan2(horizontal),
            x_start: from[0],
            x_end: to[0],
            z_start: from[2],
            z_end: to[2],
        });
        at = Some(to);
    }
    let ok = b.diags.is_empty();
    diags.append(&mut b.diags);
    departures.append(&mut b.departures);
    ok.then(|| MissionData { name: m.name.name.clone(), title: m.title.as_ref().map(|t| t.value.clone()).unwrap_or_default(), legs })
}

// ---------------------------------------------------------------- geometries

/// A geometry flattened: inherited parameters first (in their order), overrides in place.
#[derive(Clone, Debug)]
pub struct GeometryDef {
    pub name: String,
    pub params: Vec<ast::Param>,
    pub span: Span,
}

pub fn resolve_geometry(world: &World, name: &ast::Ident, overrides: &[ast::Param], diags: &mut Vec<Diagnostic>) -> Option<GeometryDef> {
    let mut chain = Vec::new();
    let mut cur = match world.geometry(&name.name) {
        Some(g) => g,
        None => {
            let names: Vec<String> = world.geometries.iter().map(|g| g.item.name.name.clone()).collect();
            let mut d = Diagnostic::error("E0410", format!("unknown geometry `{}`", name.name)).at(name.span);
            d = match crate::compile::closest(&name.name, names.iter()) {
                Some(s) => d.hint(format!("did you mean `{s}`?")),
                None => d.hint(format!(
                    "geometries defined: {}",
                    if names.is_empty() { "(none; import a file that defines some)".into() } else { names.join(", ") }
                )),
            };
            diags.push(d);
            return None;
        }
    };
    loop {
        if chain.iter().any(|c: &&Sourced<ast::Geometry>| c.item.name.name == cur.item.name.name) {
            let names: Vec<&str> = chain.iter().map(|c| c.item.name.name.as_str()).chain([cur.item.name.name.as_str()]).collect();
            // Report a cycle once, from its first-declared member.
            let first = world.geometries.iter().position(|g| chain.iter().any(|c| c.item.name.name == g.item.name.name)).unwrap_or(0);
            if world.geometries[first].item.name.name == name.name {
                diags.push(
                    Diagnostic::error("E0411", format!("geometry `{}` extends itself: {}", name.name, names.join(" -> ")))
                        .at(name.span)
                        .hint("remove one `extends` of the cycle"),
                );
            }
            return None;
        }
        chain.push(cur);
        match &cur.item.extends {
            None => break,
            Some(p) => match world.geometry(&p.name) {
                Some(g) => cur = g,
                None => {
                    diags.push(Diagnostic::error("E0410", format!("unknown geometry `{}`", p.name)).at(p.span).label("extended here"));
                    return None;
                }
            },
        }
    }
    let mut params: Vec<ast::Param> = Vec::new();
    let mut put = |p: &ast::Param, must_exist: bool, diags: &mut Vec<Diagnostic>| {
        if let Some(slot) = params.iter_mut().find(|x| x.name.name == p.name.name) {
            // A replacement without a unit of its own keeps the declared one, so its value is
            // checked against the dimension the parent promised.
            let unit = if p.unit.is_none() { slot.unit.clone() } else { p.unit.clone() };
            *slot = ast::Param { unit, ..p.clone() };
        } else if must_exist {
            diags.push(
                Diagnostic::error("E0412", format!("geometry `{}` has no parameter `{}` to override", name.name, p.name.name))
                    .at(p.name.span)
                    .hint("`with { ... }` can only replace parameters the geometry defines"),
            );
        } else {
            params.push(p.clone());
        }
    };
    for g in chain.iter().rev() {
        let mut seen: Vec<&str> = Vec::new();
        for p in &g.item.params {
            if seen.contains(&p.name.name.as_str()) {
                diags.push(
                    Diagnostic::error("E0413", format!("parameter `{}` is defined twice in geometry `{}`", p.name.name, g.item.name.name))
                        .at(p.name.span),
                );
            }
            seen.push(&p.name.name);
            put(p, false, diags);
        }
    }
    for o in overrides {
        put(o, true, diags);
    }
    Some(GeometryDef { name: name.name.clone(), params, span: chain[0].item.name.span })
}

/// Compiles geometry parameters; `design_inputs` become slots set per design point.
pub fn compile_geometry(b: &mut Builder, g: &GeometryDef, scope: &Scope, design_inputs: &[String]) -> HashMap<String, Val> {
    let mut sc = scope.clone();
    sc.what = "geometry parameter";
    sc.locals.clear();
    let mut out = HashMap::new();
    for p in g.params.iter().rev() {
        sc.below.insert(p.name.name.clone(), p.name.span);
    }
    for p in &g.params {
        sc.below.remove(&p.name.name);
        let Some(v) = b.expr(&p.value, &sc) else {
            sc.poisoned.insert(p.name.name.clone());
            continue;
        };
        let mut v = v;
        if let Some(u) = &p.unit {
            if let Some(unit) = b.unit(u) {
                crate::compile::plain_zero_in_offset_unit(b, &v.ty, &unit, p.value.span, u.span);
                if !fits(&v.ty, &unit.dim) {
                    b.error(
                        Diagnostic::error(
                            "E0414",
                            format!("parameter `{}` is declared {} but its value is {}", p.name.name, unit.dim, show_ty(&v.ty)),
                        )
                        .at(p.value.span)
                        .note(u.span, "declared here"),
                    );
                    sc.poisoned.insert(p.name.name.clone());
                    continue;
                }
                // The declared dimension is the parameter's (a plain `0` included).
                v = Val { ty: Ty::Num(unit.dim), ..v };
            }
        }
        if v.ty == Ty::Bool {
            b.error(Diagnostic::error("E0415", format!("parameter `{}` must be a number", p.name.name)).at(p.value.span));
            continue;
        }
        let v = if design_inputs.contains(&p.name.name) {
            let s = b.input_slot(&format!("geometry.{}", p.name.name), Var::Design);
            b.init[s as usize] = v.const_value().unwrap_or(f64::NAN);
            Val { ty: if v.ty == Ty::Zero { Ty::Num(Dim::NONE) } else { v.ty }, var: Var::Design, op: Operand::Slot(s) }
        } else {
            v
        };
        b.name_slot(v, &format!("geometry.{}", p.name.name));
        sc.locals.insert(p.name.name.clone(), v);
        out.insert(p.name.name.clone(), v);
    }
    out
}

// ---------------------------------------------------------------- models

/// Inlines a model module: binds inputs, compiles its definitions, returns its outputs.
pub fn inline_model(b: &mut Builder, model: &ast::Model, bindings: &[(ast::Ident, Val)], at: Span) -> Option<HashMap<String, Val>> {
    inline_model_with(b, model, bindings, at, &HashMap::new())
}

/// Like [`inline_model`]; an unbound input with a default that `varied` names is an input
/// slot set per design point instead (a swept model parameter).
pub fn inline_model_with(
    b: &mut Builder,
    model: &ast::Model,
    bindings: &[(ast::Ident, Val)],
    at: Span,
    varied: &HashMap<String, u32>,
) -> Option<HashMap<String, Val>> {
    let mut scope = Scope { what: "model", ..Scope::default() };
    let mut declared_out: HashMap<String, (Dim, Span)> = HashMap::new();
    // Outputs declared in `degC`/`degF`: a plain 0 assigned to one is E0332.
    let mut offset_out: HashMap<String, (crate::units::Unit, Span)> = HashMap::new();
    let mut outputs: HashMap<String, Val> = HashMap::new();
    let mut ok = true;
    let inputs: Vec<&str> = model
        .members
        .iter()
        .filter_map(|m| if let ModelMember::Input { name, .. } = m { Some(name.name.as_str()) } else { None })
        .collect();
    for (i, (name, _)) in bindings.iter().enumerate() {
        if let Some((first, _)) = bindings[..i].iter().find(|(n, _)| n.name == name.name) {
            b.error(
                Diagnostic::error("E0431", format!("input `{}` of `{}` is bound twice", name.name, model.id.name))
                    .at(name.span)
                    .note(first.span, "first bound here")
                    .hint("remove one of the bindings"),
            );
            ok = false;
        }
        if !inputs.contains(&name.name.as_str()) {
            let mut d = Diagnostic::error("E0420", format!("model `{}` has no input `{}`", model.id.name, name.name)).at(name.span);
            let c: Vec<String> = inputs.iter().map(|s| s.to_string()).collect();
            d = match crate::compile::closest(&name.name, c.iter()) {
                Some(s) => d.hint(format!("did you mean `{s}`?")),
                None => d.hint(format!("inputs of `{}`: {}", model.id.name, inputs.join(", "))),
            };
            b.error(d);
            ok = false;
        }
    }
    let define = |b: &mut Builder, scope: &mut Scope, name: &ast::Ident, v: Val| {
        if scope.locals.contains_key(&name.name) {
            b.error(Diagnostic::error("E0421", format!("`{}` is defined twice in model `{}`", name.name, model.id.name)).at(name.span));
        }
        b.name_slot(v, &name.name);
        scope.locals.insert(name.name.clone(), v);
    };
    for m in &model.members {
        'member: {
            match m {
                ModelMember::Input { name, unit, default } => {
                    let Some(u) = b.unit(unit) else {
                        ok = false;
                        break 'member;
                    };
                    let bound = bindings.iter().find(|(n, _)| n.name == name.name);
                    let v = match (bound, default) {
                        (Some((n, v)), _) => {
                            crate::compile::plain_zero_in_offset_unit(b, &v.ty, &u, n.span, unit.span);
                            if !fits(&v.ty, &u.dim) {
                                b.error(
                                Diagnostic::error("E0422", format!("input `{}` of `{}` expects {}, the binding is {}", name.name, model.id.name, u.dim, show_ty(&v.ty)))
                                    .at(n.span)
                                    .label(format!("bound to {}", show_ty(&v.ty)))
                                    .note(unit.span, format!("declared {}", u.dim))
                                    .hint("convert the bound value, or if the mismatch is deliberate write `(...) as UNIT because \"reason\"`"),
                            );
                                ok = false;
                                break 'member;
                            }
                            Val { ty: Ty::Num(u.dim), ..*v }
                        }
                        (None, Some(_)) if varied.contains_key(&name.name) => {
                            Val { ty: Ty::Num(u.dim), var: Var::Design, op: Operand::Slot(varied[&name.name]) }
                        }
                        (None, Some(def)) => {
                            let Some(v) = b.expr(def, &Scope { what: "model", ..Scope::default() }) else {
                                ok = false;
                                break 'member;
                            };
                            crate::compile::plain_zero_in_offset_unit(b, &v.ty, &u, def.span, unit.span);
                            if !fits(&v.ty, &u.dim) {
                                b.error(
                                    Diagnostic::error(
                                        "E0423",
                                        format!("the default of input `{}` is {}, declared {}", name.name, show_ty(&v.ty), u.dim),
                                    )
                                    .at(def.span),
                                );
                                ok = false;
                                break 'member;
                            }
                            Val { ty: Ty::Num(u.dim), ..v }
                        }
                        (None, None) => {
                            b.error(
                                Diagnostic::error("E0424", format!("input `{}` of model `{}` is not bound", name.name, model.id.name))
                                    .at(at)
                                    .label("in this stage")
                                    .note(name.span, format!("input declared here ({})", u.dim))
                                    .hint(format!("add `{} = <expression>` to the stage's bindings", name.name)),
                            );
                            ok = false;
                            break 'member;
                        }
                    };
                    define(b, &mut scope, name, v);
                }
                ModelMember::Output { name, unit } => {
                    if let Some(u) = b.unit(unit) {
                        if u.offset != 0.0 {
                            offset_out.insert(name.name.clone(), (u, unit.span));
                        }
                        if declared_out.insert(name.name.clone(), (u.dim, name.span)).is_some() {
                            b.error(Diagnostic::error("E0425", format!("output `{}` is declared twice", name.name)).at(name.span));
                        }
                    } else {
                        ok = false;
                    }
                }
                ModelMember::Let { name, unit, value } => {
                    let Some(v) = b.expr(value, &scope).and_then(|v| declared_let(b, name, unit.as_ref(), value, v)) else {
                        ok = false;
                        break 'member;
                    };
                    define(b, &mut scope, name, v);
                }
                ModelMember::Assign { name, value } => {
                    let Some(&(dim, _)) = declared_out.get(&name.name) else {
                        let msg = if inputs.contains(&name.name.as_str()) {
                            format!("`{}` is an input of `{}` and cannot be assigned", name.name, model.id.name)
                        } else {
                            format!("`{}` is not a declared output of `{}`", name.name, model.id.name)
                        };
                        b.error(
                            Diagnostic::error("E0427", msg)
                                .at(name.span)
                                .hint(format!("declare it first with `out {}: <unit>`, or use `let` for a local value", name.name)),
                        );
                        ok = false;
                        break 'member;
                    };
                    let Some(v) = b.expr(value, &scope) else {
                        ok = false;
                        break 'member;
                    };
                    if let Some((u, at)) = offset_out.get(&name.name) {
                        crate::compile::plain_zero_in_offset_unit(b, &v.ty, u, value.span, *at);
                    }
                    if !fits(&v.ty, &dim) {
                        b.error(
                            Diagnostic::error(
                                "E0428",
                                format!("output `{}` is declared {} but is assigned {}", name.name, dim, show_ty(&v.ty)),
                            )
                            .at(value.span)
                            .label(format!("this is {}", show_ty(&v.ty)))
                            .note(declared_out[&name.name].1, format!("declared {dim}"))
                            .hint(
                                "fix the formula, or if the printed model really mixes dimensions write `(...) as UNIT because \"reason\"`",
                            ),
                        );
                        ok = false;
                        break 'member;
                    }
                    if outputs.contains_key(&name.name) {
                        b.error(Diagnostic::error("E0429", format!("output `{}` is assigned twice", name.name)).at(name.span));
                    }
                    let v = Val { ty: Ty::Num(dim), ..v };
                    outputs.insert(name.name.clone(), v);
                    define(b, &mut scope, name, v);
                }
            }
        }
        // A definition that failed poisons its name, so its uses add no follow-on errors.
        if let ModelMember::Input { name, .. } | ModelMember::Let { name, .. } | ModelMember::Assign { name, .. } = m {
            if !scope.locals.contains_key(&name.name) {
                scope.poisoned.insert(name.name.clone());
            }
        }
    }
    for (n, (_, span)) in &declared_out {
        if !outputs.contains_key(n) && ok {
            b.error(
                Diagnostic::error("E0430", format!("output `{n}` of model `{}` is never assigned", model.id.name))
                    .at(*span)
                    .hint(format!("add `{n} = <expression>`")),
            );
            ok = false;
        }
    }
    ok.then_some(outputs)
}

/// Checks a model on its own, with every input an unknown per-step value.
pub fn check_model(model: &ast::Model, atmospheres: Vec<Atmosphere>) -> (Builder, Option<HashMap<String, Val>>) {
    let mut b = Builder::new(atmospheres);
    let mut binds = Vec::new();
    for m in &model.members {
        if let ModelMember::Input { name, unit, default: None } = m {
            if let Some(u) = b.unit(unit) {
                let s = b.input_slot(&name.name, Var::Step);
                binds.push((name.clone(), Val { ty: Ty::Num(u.dim), var: Var::Step, op: Operand::Slot(s) }));
            }
        }
    }
    let out = inline_model(&mut b, model, &binds, model.id.span);
    (b, out)
}

// ---------------------------------------------------------------- programs

#[derive(Clone, Debug)]
pub struct StateSpec {
    pub name: String,
    pub slot: u32,
    pub init: u32,
    pub rate: Option<u32>,
    /// The rate is minus the value in `rate` (a final negation folded into the update:
    /// `s + (-x)*h` and `s - x*h` are the same bits).
    pub negate: bool,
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
    /// Slot of each leg quantity, in [`LEG_FIELDS`] then [`LEG_FLAGS`] order.
    pub leg_slots: Vec<u32>,
    pub states: Vec<StateSpec>,
    pub outputs: Vec<OutputSpec>,
    /// Swept geometry parameters: (name, slot).
    pub design_inputs: Vec<(String, u32)>,
    pub atmospheres: Arc<Vec<Atmosphere>>,
    pub names: Vec<String>,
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

/// Graph of one pipeline for `rdaa graph`.
#[derive(Clone, Debug)]
pub struct PipelineGraph {
    pub name: String,
    pub nodes: Vec<plan::Node>,
    pub sinks: Vec<(String, Vec<usize>)>,
}

/// Names an expression reads: bare names and the heads of dotted paths.
fn refs(e: &Expr, out: &mut Vec<(String, Span)>) {
    match &e.kind {
        ExprKind::Path(p) => out.push((p[0].name.clone(), e.span)),
        ExprKind::Call { args, .. } => args.iter().for_each(|a| refs(a, out)),
        ExprKind::Unary(_, a) => refs(a, out),
        ExprKind::Binary(_, a, b) => {
            refs(a, out);
            refs(b, out);
        }
        ExprKind::If(a, b, c) => {
            refs(a, out);
            refs(b, out);
            refs(c, out);
        }
        ExprKind::Departure { expr, .. } => refs(expr, out),
        ExprKind::Number { .. } | ExprKind::Bool(_) => {}
    }
}

fn refs_poisoned(e: &Expr, scope: &Scope) -> bool {
    let mut r = Vec::new();
    refs(e, &mut r);
    r.iter().any(|(n, _)| scope.poisoned.contains(n))
}

pub struct Compiled {
    pub program: Option<Program>,
    pub diags: Vec<Diagnostic>,
    pub departures: Vec<Departure>,
    pub graph: Option<PipelineGraph>,
}

/// Compiles `pipe` for geometry `g`.
pub fn compile_pipeline(
    world: &World,
    pipe: &ast::Pipeline,
    g: &GeometryDef,
    atmospheres: &Arc<Vec<Atmosphere>>,
    design_inputs: &[String],
) -> Compiled {
    let mut b = Builder::new(atmospheres.as_ref().clone());
    let mut scope = Scope { what: "pipeline", ..Scope::default() };
    for (i, a) in world.atmospheres.iter().enumerate() {
        scope.atmospheres.insert(a.item.name.name.clone(), i);
    }
    let geo_scope = Scope { atmospheres: scope.atmospheres.clone(), ..Scope::default() };
    let params = compile_geometry(&mut b, g, &geo_scope, design_inputs);
    // Swept model parameters (`stage.input`) get their slots now; the stage reads them.
    let mut stage_inputs: HashMap<String, HashMap<String, u32>> = HashMap::new();
    for n in design_inputs {
        if let Some((stage, input)) = n.split_once('.') {
            let s = b.input_slot(n, Var::Design);
            stage_inputs.entry(stage.to_string()).or_default().insert(input.to_string(), s);
        }
    }
    // In the order of `design_inputs`, so a sweep can zip its values with them.
    let design_inputs_slots: Vec<(String, u32)> = design_inputs
        .iter()
        .filter_map(|n| match n.split_once('.') {
            Some((st, inp)) => stage_inputs.get(st).and_then(|m| m.get(inp)).map(|s| (n.clone(), *s)),
            None => match params.get(n).map(|v| v.op) {
                Some(Operand::Slot(s)) => Some((n.clone(), s)),
                _ => None,
            },
        })
        .collect();
    // A parameter whose definition failed (already reported) is silent when read.
    for p in &g.params {
        if !params.contains_key(&p.name.name) {
            scope.poisoned.insert(format!("geometry.{}", p.name.name));
        }
    }
    scope.groups.insert("geometry".into(), params);

    let mut leg = HashMap::new();
    let mut leg_slots = Vec::new();
    for (n, d, _) in LEG_FIELDS {
        let s = b.input_slot(&format!("leg.{n}"), Var::Leg);
        leg_slots.push(s);
        leg.insert(n.to_string(), Val { ty: Ty::Num(dim3(*d)), var: Var::Leg, op: Operand::Slot(s) });
    }
    for n in LEG_FLAGS {
        let s = b.input_slot(&format!("leg.{n}"), Var::Leg);
        leg_slots.push(s);
        leg.insert(n.to_string(), Val { ty: Ty::Bool, var: Var::Leg, op: Operand::Slot(s) });
    }
    scope.groups.insert("leg".into(), leg);

    // States first: every member may read them.
    let mut states: Vec<(StateSpec, Dim, Span)> = Vec::new();
    let mut state_group = HashMap::new();
    for m in &pipe.members {
        if let PipelineMember::State { name, unit, init } = m {
            scope.poisoned.insert(name.name.clone());
            let Some(u) = b.unit(unit) else { continue };
            // The state itself is not known yet: `state x: m = x` is an unknown name.
            let mut init_scope = Scope { locals: HashMap::new(), ..scope.clone() };
            init_scope.poisoned.remove(&name.name);
            let Some(iv) = b.expr(init, &init_scope) else { continue };
            crate::compile::plain_zero_in_offset_unit(&mut b, &iv.ty, &u, init.span, unit.span);
            if !fits(&iv.ty, &u.dim) {
                b.error(
                    Diagnostic::error("E0440", format!("state `{}` is declared {} but starts at {}", name.name, u.dim, show_ty(&iv.ty)))
                        .at(init.span)
                        .note(unit.span, "declared here"),
                );
                continue;
            }
            if iv.var > Var::Design {
                b.error(
                    Diagnostic::error("E0441", format!("the initial value of state `{}` must not depend on the leg", name.name))
                        .at(init.span)
                        .label(format!("this is {}", iv.var.name())),
                );
                continue;
            }
            if states.iter().any(|s| s.0.name == name.name) {
                b.error(Diagnostic::error("E0442", format!("state `{}` is declared twice", name.name)).at(name.span));
                continue;
            }
            let slot = b.input_slot(&name.name, Var::Step);
            let init_slot = b.slot(iv);
            let v = Val { ty: Ty::Num(u.dim), var: Var::Step, op: Operand::Slot(slot) };
            scope.poisoned.remove(&name.name);
            scope.locals.insert(name.name.clone(), v);
            state_group.insert(name.name.clone(), v);
            states.push((StateSpec { name: name.name.clone(), slot, init: init_slot, rate: None, negate: false }, u.dim, name.span));
        }
    }
    scope.groups.insert("state".into(), state_group);

    // Stage graph over stages and lets.
    let mut nodes: Vec<plan::Node> = Vec::new();
    let mut members: Vec<&PipelineMember> = Vec::new();
    for m in &pipe.members {
        match m {
            PipelineMember::Stage { name, span, .. } => {
                nodes.push(plan::Node { name: name.name.clone(), kind: "stage", span: *span, deps: Vec::new() });
                members.push(m);
            }
            PipelineMember::Let { name, .. } => {
                nodes.push(plan::Node { name: name.name.clone(), kind: "let", span: name.span, deps: Vec::new() });
                members.push(m);
            }
            _ => {}
        }
    }
    let index_of = |n: &str, nodes: &[plan::Node]| nodes.iter().position(|x| x.name == n);
    for (i, m) in members.iter().enumerate() {
        let mut r = Vec::new();
        match m {
            PipelineMember::Stage { bindings, .. } => bindings.iter().for_each(|(_, e)| refs(e, &mut r)),
            PipelineMember::Let { value, .. } => refs(value, &mut r),
            _ => {}
        }
        for (n, s) in r {
            if let Some(j) = index_of(&n, &nodes) {
                if !nodes[i].deps.iter().any(|(d, _)| *d == j) {
                    nodes[i].deps.push((j, s));
                }
            }
        }
    }
    for (i, n) in nodes.iter().enumerate() {
        if let Some(j) = nodes.iter().position(|x| x.name == n.name) {
            if j != i {
                b.error(
                    Diagnostic::error("E0443", format!("`{}` is defined twice in pipeline `{}`", n.name, pipe.name.name))
                        .at(n.span)
                        .note(nodes[j].span, "first definition"),
                );
            }
        }
        if scope.locals.contains_key(&n.name) {
            b.error(Diagnostic::error("E0443", format!("`{}` is already a state of pipeline `{}`", n.name, pipe.name.name)).at(n.span));
        }
        if (n.kind == "stage" && matches!(n.name.as_str(), "leg" | "geometry" | "state")) || scope.atmospheres.contains_key(&n.name) {
            b.error(
                Diagnostic::error("E0454", format!("a {} cannot be named `{}`", n.kind, n.name))
                    .at(n.span)
                    .hint("`leg`, `geometry`, `state` and atmosphere names are taken: `leg.speed` must keep meaning the leg"),
            );
        }
    }
    let order = match plan::order(&nodes) {
        Ok(o) => o,
        Err(ds) => {
            b.diags.extend(ds);
            return Compiled { program: None, diags: b.diags, departures: b.departures, graph: None };
        }
    };
    for i in order {
        // Poisoned until defined: a failed stage or let adds no follow-on errors.
        scope.poisoned.insert(nodes[i].name.clone());
        match members[i] {
            PipelineMember::Stage { name, module, bindings, span } => {
                let Some(model) = world.models.get(&module.name) else {
                    b.error(
                        Diagnostic::error("E0444", format!("model `{}` is not loaded", module.name))
                            .at(module.span)
                            .hint(format!("add `use {}` at the top of the file", module.name)),
                    );
                    continue;
                };
                let mut bound = Vec::new();
                let mut bind_ok = true;
                for (n, e) in bindings {
                    match b.expr(e, &scope) {
                        Some(v) => bound.push((n.clone(), v)),
                        None => bind_ok = false,
                    }
                }
                if !bind_ok {
                    continue;
                }
                let varied = stage_inputs.get(&name.name).cloned().unwrap_or_default();
                if let Some(outs) = inline_model_with(&mut b, &model.item, &bound, *span, &varied) {
                    for (k, v) in &outs {
                        b.name_slot(*v, &format!("{}.{k}", name.name));
                    }
                    scope.poisoned.remove(&name.name);
                    scope.groups.insert(name.name.clone(), outs);
                }
            }
            PipelineMember::Let { name, unit, value } => {
                let Some(v) = b.expr(value, &scope).and_then(|v| declared_let(&mut b, name, unit.as_ref(), value, v)) else { continue };
                b.name_slot(v, &name.name);
                scope.poisoned.remove(&name.name);
                scope.locals.insert(name.name.clone(), v);
            }
            _ => {}
        }
    }

    // Rates and outputs read everything above.
    let mut sinks: Vec<(String, Vec<usize>)> = Vec::new();
    let mut outputs = Vec::new();
    for m in &pipe.members {
        match m {
            PipelineMember::Rate { name, value } => {
                let Some(si) = states.iter().position(|s| s.0.name == name.name) else {
                    if scope.poisoned.contains(&name.name) {
                        continue;
                    }
                    b.error(
                        Diagnostic::error("E0445", format!("`rate {}` names no state", name.name))
                            .at(name.span)
                            .hint(format!("declare `state {}: <unit> = <initial value>`", name.name)),
                    );
                    continue;
                };
                let Some(v) = b.expr(value, &scope) else { continue };
                let want = states[si].1.div(&Dim::base(2)).unwrap_or(Dim::NONE);
                if !fits(&v.ty, &want) {
                    b.error(
                        Diagnostic::error(
                            "E0446",
                            format!("the rate of `{}` must be {} (its unit per second), found {}", name.name, want, show_ty(&v.ty)),
                        )
                        .at(value.span)
                        .label(format!("this is {}", show_ty(&v.ty))),
                    );
                    continue;
                }
                if states[si].0.rate.is_some() {
                    b.error(Diagnostic::error("E0447", format!("state `{}` has two rates", name.name)).at(name.span));
                    continue;
                }
                states[si].0.rate = Some(b.slot(v));
                let mut r = Vec::new();
                refs(value, &mut r);
                sinks.push((format!("d{}/dt", name.name), r.iter().filter_map(|(n, _)| index_of(n, &nodes)).collect()));
            }
            PipelineMember::Output { name, reduction, reduction_span, value, unit } => {
                let mut r = Vec::new();
                refs(value, &mut r);
                sinks.push((name.name.clone(), r.iter().filter_map(|(n, _)| index_of(n, &nodes)).collect()));
                let (dim, slot, state) = if *reduction == Reduction::End {
                    let st = match &value.kind {
                        ExprKind::Path(p) if p.len() == 1 => states.iter().position(|s| s.0.name == p[0].name),
                        ExprKind::Path(p) if p.len() == 2 && p[0].name == "state" => states.iter().position(|s| s.0.name == p[1].name),
                        _ => None,
                    };
                    let Some(si) = st else {
                        if refs_poisoned(value, &scope) {
                            continue;
                        }
                        b.error(
                            Diagnostic::error("E0448", "`end(...)` takes the name of a state")
                                .at(value.span)
                                .hint("`end(mass)` reports the state's value after the last step"),
                        );
                        continue;
                    };
                    (states[si].1, states[si].0.slot, Some(si))
                } else {
                    let Some(v) = b.expr(value, &scope) else { continue };
                    let Some(d) = (match v.ty {
                        Ty::Bool => None,
                        Ty::Zero => Some(Dim::NONE),
                        Ty::Num(d) => Some(d),
                    }) else {
                        b.error(Diagnostic::error("E0449", "an output must be a number").at(value.span));
                        continue;
                    };
                    let d = if *reduction == Reduction::Integral { d.mul(&Dim::base(2)).unwrap_or(d) } else { d };
                    (d, b.slot(v), None)
                };
                let (scale, offset, label) = match unit {
                    Some(u) => {
                        let Some(un) = b.unit(u) else { continue };
                        if un.dim != dim {
                            b.error(
                                Diagnostic::error("E0450", format!("output `{}` is {}, it cannot be shown in {}", name.name, dim, un.dim))
                                    .at(u.span)
                                    .note(
                                        *reduction_span,
                                        if *reduction == Reduction::Integral { "integral multiplies by time" } else { "reduced here" },
                                    ),
                            );
                            continue;
                        }
                        (un.scale, un.offset, world_text(world, u.span))
                    }
                    None => (1.0, 0.0, if dim.is_none() { "1".to_string() } else { si_label(&dim) }),
                };
                if outputs.iter().any(|o: &OutputSpec| o.name == name.name) {
                    b.error(Diagnostic::error("E0451", format!("output `{}` is defined twice", name.name)).at(name.span));
                    continue;
                }
                outputs.push(OutputSpec {
                    name: name.name.clone(),
                    span: name.span,
                    dim,
                    reduction: *reduction,
                    slot,
                    state,
                    scale,
                    offset,
                    unit: label,
                });
            }
            _ => {}
        }
    }
    const TABLE_COLUMNS: [&str; 16] = [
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
    ];
    for o in &outputs {
        if TABLE_COLUMNS.contains(&o.name.as_str()) {
            b.error(
                Diagnostic::error("E0455", format!("output `{}` would repeat a column of legs.csv / missions.csv", o.name))
                    .at(o.span)
                    .hint("the tables already have case, geometry, mission, leg, kind, label, duration_s, length_m, speed_m_s, vrate_m_s, fpa_deg, legs and steps; rename the output"),
            );
        }
    }
    // Every declared output must have compiled, or an error must say why (a failure that
    // reported nothing would silently drop a column).
    let declared = pipe.members.iter().filter(|m| matches!(m, PipelineMember::Output { .. })).count();
    if b.diags.is_empty() && outputs.len() != declared {
        b.error(
            Diagnostic::error(
                "E0001",
                format!(
                    "internal error: {} of the outputs of pipeline `{}` could not be compiled",
                    declared - outputs.len(),
                    pipe.name.name
                ),
            )
            .at(pipe.name.span),
        );
    }
    if outputs.is_empty() && b.diags.is_empty() {
        b.error(
            Diagnostic::error("E0452", format!("pipeline `{}` has no outputs", pipe.name.name))
                .at(pipe.name.span)
                .hint("add e.g. `output fuel_kg = integral(mdot) [kg]`"),
        );
    }
    let graph = PipelineGraph { name: pipe.name.name.clone(), nodes, sinks };
    if !b.diags.is_empty() {
        return Compiled { program: None, diags: b.diags, departures: b.departures, graph: Some(graph) };
    }
    let [design_code, leg_code, mut step_code] = std::mem::take(&mut b.code);
    // A per-step rate `r = -x` read by nothing but rates becomes "state -= x h": one op
    // fewer on the step's critical path, same bits. Equal rates share one slot (value
    // numbering), so every state whose rate is `r` is re-pointed together.
    for i in 0..states.len() {
        let Some(r) = states[i].0.rate else { continue };
        if states[i].0.negate {
            continue;
        }
        let readers = |code: &[Op]| code.iter().flat_map(crate::vm::reads).filter(|x| *x == r).count();
        // A state folded before may now read `r` as its (negated) rate: that is a reader.
        let folded = states.iter().filter(|(st, _, _)| st.rate == Some(r) && st.negate).count();
        let elsewhere =
            readers(&design_code) + readers(&leg_code) + readers(&step_code) + outputs.iter().filter(|o| o.slot == r).count() + folded;
        if let Some(pos) = step_code.iter().position(|op| matches!(op, Op::Un(crate::vm::Un::Neg, d, _) if *d == r)) {
            if elsewhere == 0 {
                if let Op::Un(_, _, x) = step_code.remove(pos) {
                    for (st, _, _) in states.iter_mut().filter(|(st, _, _)| st.rate == Some(r) && !st.negate) {
                        st.rate = Some(x);
                        st.negate = true;
                    }
                }
            }
        }
    }
    // Slots read outside a code list (by another list, outputs, rates, states) stay stored.
    let mut outside = HashMap::<u32, usize>::new();
    for o in &outputs {
        *outside.entry(o.slot).or_default() += 1;
    }
    for (s, _, _) in &states {
        *outside.entry(s.init).or_default() += 1;
        if let Some(r) = s.rate {
            *outside.entry(r).or_default() += 1;
        }
    }
    let lane_code = [Code::new(design_code.clone()), Code::new(leg_code.clone()), Code::new(step_code.clone())];
    let lists = [&design_code, &leg_code, &step_code];
    let fused: Vec<Code> = (0..3)
        .map(|k| {
            let mut other = outside.clone();
            for (j, l) in lists.iter().enumerate() {
                if j != k {
                    for op in l.iter() {
                        for r in crate::vm::reads(op) {
                            *other.entry(r).or_default() += 1;
                        }
                    }
                }
            }
            crate::vm::fuse(lists[k].clone(), &|s| other.get(&s).copied().unwrap_or(0))
        })
        .collect();
    let [design_code, leg_code, step_code]: [Code; 3] = fused.try_into().ok().expect("three code lists");
    let program = Program {
        pipeline: pipe.name.name.clone(),
        geometry: g.name.clone(),
        init: b.init.clone(),
        design_code,
        leg_code,
        step_code,
        lane_code,
        leg_slots,
        states: states.into_iter().map(|s| s.0).collect(),
        outputs,
        design_inputs: design_inputs_slots,
        atmospheres: Arc::clone(atmospheres),
        names: b.names.clone(),
    };
    Compiled { program: Some(program), diags: Vec::new(), departures: b.departures, graph: Some(graph) }
}

fn world_text(world: &World, span: Span) -> String {
    world.sources.text(span).trim().to_string()
}

fn si_label(d: &Dim) -> String {
    let s = d.to_string();
    match s.split_once(" (") {
        Some((named, _)) => named.to_string(),
        None => s,
    }
}

// ---------------------------------------------------------------- studies

#[derive(Clone, Debug, serde::Serialize)]
pub struct Case {
    pub case: String,
    pub geometry: String,
    pub mission: usize,
    pub program: usize,
}

/// A checked study, ready to execute.
pub struct Study {
    pub name: String,
    pub title: String,
    pub step: f64,
    pub programs: Vec<Program>,
    pub missions: Vec<MissionData>,
    pub cases: Vec<Case>,
    pub departures: Vec<(Departure, FileId)>,
    pub graphs: Vec<PipelineGraph>,
}

/// Loads the atmospheres the world declares.
pub fn atmospheres(world: &World, diags: &mut Vec<Diagnostic>) -> Vec<Atmosphere> {
    let mut out = Vec::new();
    for a in &world.atmospheres {
        let atm = match &a.item.source {
            ast::AtmosphereSource::Isa1976 => Atmosphere::Isa1976,
            ast::AtmosphereSource::Table(s) => {
                let base = world.sources.get(a.file).path.as_ref().and_then(|p| p.parent().map(|x| x.to_path_buf())).unwrap_or_default();
                let path = base.join(&s.value);
                let loaded = crate::loader::read_source(&path).and_then(|t| atmosphere::load_table(&a.item.name.name, &t));
                match loaded {
                    Ok(t) => Atmosphere::Table(t),
                    Err(msg) => {
                        diags.push(
                            Diagnostic::error("E0460", format!("cannot load atmosphere table `{}`: {msg}", s.value))
                                .at(s.span)
                                .label(format!("read from {}", crate::loader::shown_path(&path)))
                                .hint(
                                    "a table is a CSV with headers like `altitude [m],density [kg/m^3]`; paths are relative to this file",
                                ),
                        );
                        Atmosphere::Table(atmosphere::Table {
                            name: String::new(),
                            altitude: vec![0.0, 1.0],
                            columns: vec![None; atmosphere::QUANTITIES.len()],
                        })
                    }
                }
            }
        };
        out.push(atm);
    }
    out
}

/// Checks everything in the world; builds the study named `which` (or the only one).
/// Returns the study when there are no errors, plus every diagnostic found.
pub fn check(world: &World, which: Option<&str>) -> (Option<Study>, Vec<Diagnostic>) {
    let mut diags = Vec::new();
    let atms = Arc::new(atmospheres(world, &mut diags));
    let mut departures: Vec<(Departure, FileId)> = Vec::new();
    let note_deps = |deps: Vec<Departure>, departures: &mut Vec<(Departure, FileId)>| {
        for d in deps {
            if !departures.iter().any(|(x, _)| x.span == d.span) {
                let f = d.span.file;
                departures.push((d, f));
            }
        }
    };

    // Models on their own, so errors show even in unused modules.
    for m in world.models.values() {
        let (b, _) = check_model(&m.item, atms.as_ref().clone());
        diags.extend(b.diags);
        note_deps(b.departures, &mut departures);
    }
    let mut missions = Vec::new();
    for m in &world.missions {
        let mut deps = Vec::new();
        if let Some(md) = mission(&m.item, &mut diags, &mut deps) {
            missions.push(md);
        }
        note_deps(deps, &mut departures);
    }
    // Geometries on their own.
    for g in &world.geometries {
        if let Some(def) = resolve_geometry(world, &g.item.name, &[], &mut diags) {
            let mut b = Builder::new(atms.as_ref().clone());
            let mut sc = Scope::default();
            for (i, a) in world.atmospheres.iter().enumerate() {
                sc.atmospheres.insert(a.item.name.name.clone(), i);
            }
            compile_geometry(&mut b, &def, &sc, &[]);
            diags.extend(b.diags);
            note_deps(b.departures, &mut departures);
        }
    }
    let study = match (which, world.studies.len()) {
        (None, 0) => None,
        (None, 1) => Some(&world.studies[0]),
        (None, _) => {
            let names: Vec<&str> = world.studies.iter().map(|s| s.item.name.name.as_str()).collect();
            diags.push(
                Diagnostic::error("E0470", format!("the file defines {} studies; choose one with --study", names.len()))
                    .hint(format!("studies: {}", names.join(", "))),
            );
            None
        }
        (Some(n), _) => match world.studies.iter().find(|s| s.item.name.name == n) {
            Some(s) => Some(s),
            None => {
                diags.push(Diagnostic::error("E0471", format!("no study named `{n}`")));
                None
            }
        },
    };
    let Some(study) = study else {
        dedup(&mut diags);
        return (None, diags);
    };
    let s = &study.item;
    let mut b = Builder::default();
    let step = match &s.step {
        Some(e) => const_expr(&mut b, e, Dim::base(2), "the integrator step"),
        None => {
            b.error(
                Diagnostic::error("E0472", format!("study `{}` has no integrator", s.name.name))
                    .at(s.name.span)
                    .hint("add `integrator euler step 1 s`"),
            );
            None
        }
    };
    if let Some(st) = step {
        if st <= 0.0 {
            b.error(Diagnostic::error("E0473", "the integrator step must be positive").at(s.step.as_ref().unwrap().span));
        }
    }
    diags.append(&mut b.diags);
    note_deps(std::mem::take(&mut b.departures), &mut departures);
    let mut programs: Vec<Program> = Vec::new();
    let mut cases = Vec::new();
    let mut graphs: Vec<PipelineGraph> = Vec::new();
    if s.runs.is_empty() {
        diags.push(
            Diagnostic::error("E0474", format!("study `{}` runs nothing", s.name.name))
                .at(s.name.span)
                .hint("add `run <pipeline> on <geometries> over <missions>`"),
        );
    }
    for run in &s.runs {
        let Some(pipe) = world.pipeline(&run.pipeline.name) else {
            let names: Vec<String> = world.pipelines.iter().map(|p| p.item.name.name.clone()).collect();
            let mut d = Diagnostic::error("E0475", format!("unknown pipeline `{}`", run.pipeline.name)).at(run.pipeline.span);
            if let Some(c) = crate::compile::closest(&run.pipeline.name, names.iter()) {
                d = d.hint(format!("did you mean `{c}`?"));
            }
            diags.push(d);
            continue;
        };
        let mut mission_idx = Vec::new();
        for m in &run.missions {
            match missions.iter().position(|x| x.name == m.name) {
                Some(i) => {
                    if let Some(dt) = step.filter(|s| *s > 0.0) {
                        check_step_count(&missions[i], dt, m.span, &mut diags);
                    }
                    mission_idx.push(i)
                }
                None if world.mission(&m.name).is_some() => {} // it had errors, reported above
                None => {
                    let names: Vec<String> = world.missions.iter().map(|p| p.item.name.name.clone()).collect();
                    let mut d = Diagnostic::error("E0476", format!("unknown mission `{}`", m.name)).at(m.span);
                    d = match crate::compile::closest(&m.name, names.iter()) {
                        Some(c) => d.hint(format!("did you mean `{c}`?")),
                        None => d.hint("import the mission file, e.g. `import \"../missions/thesis/mission_1.rdaa\"`"),
                    };
                    diags.push(d);
                }
            }
        }
        for gref in &run.geometries {
            let Some(def) = resolve_geometry(world, &gref.name, &gref.overrides, &mut diags) else { continue };
            let c = compile_pipeline(world, &pipe.item, &def, &atms, &[]);
            diags.extend(c.diags);
            note_deps(c.departures, &mut departures);
            if let Some(g) = c.graph {
                if !graphs.iter().any(|x| x.name == g.name) {
                    graphs.push(g);
                }
            }
            if let Some(p) = c.program {
                programs.push(p);
                for &mi in &mission_idx {
                    cases.push(Case {
                        case: pipe.item.name.name.clone(),
                        geometry: def.name.clone(),
                        mission: mi,
                        program: programs.len() - 1,
                    });
                }
            }
        }
    }
    // One column per output name: its dimension must agree across pipelines.
    let mut seen: Vec<&OutputSpec> = Vec::new();
    for p in &programs {
        for o in &p.outputs {
            match seen.iter().find(|x| x.name == o.name) {
                Some(x) if x.dim != o.dim => diags.push(
                    Diagnostic::error("E0453", format!("output `{}` is {} here but {} in another pipeline", o.name, o.dim, x.dim))
                        .at(o.span)
                        .note(x.span, "first defined here")
                        .hint("outputs of the same name share one column; rename one of them"),
                ),
                Some(_) => {}
                None => seen.push(o),
            }
        }
    }
    dedup(&mut diags);
    departures.sort_by_key(|(d, _)| (d.span.file, d.span.start));
    let has_errors = diags.iter().any(|d| d.severity == crate::diag::Severity::Error);
    if has_errors {
        return (None, diags);
    }
    let st = Study {
        name: s.name.name.clone(),
        title: s.title.as_ref().map(|t| t.value.clone()).unwrap_or_default(),
        step: step.unwrap_or(1.0),
        programs,
        missions,
        cases,
        departures,
        graphs,
    };
    (Some(st), diags)
}

/// Every departure in the world's models, missions and geometries (for `rdaa check
/// --departures` without a study; sweeps add their own).
pub fn all_departures(world: &World) -> Vec<Departure> {
    let mut found: Vec<Departure> = Vec::new();
    let mut ignored = Vec::new();
    for m in world.models.values() {
        found.extend(check_model(&m.item, Vec::new()).0.departures);
    }
    for m in &world.missions {
        mission(&m.item, &mut ignored, &mut found);
    }
    let atms = atmospheres(world, &mut ignored);
    for g in &world.geometries {
        if let Some(def) = resolve_geometry(world, &g.item.name, &[], &mut ignored) {
            let mut b = Builder::new(atms.clone());
            let mut sc = Scope::default();
            for (i, a) in world.atmospheres.iter().enumerate() {
                sc.atmospheres.insert(a.item.name.name.clone(), i);
            }
            compile_geometry(&mut b, &def, &sc, &[]);
            found.extend(b.departures);
        }
    }
    let mut out: Vec<Departure> = Vec::new();
    for d in found {
        if !out.iter().any(|x| x.span == d.span) {
            out.push(d);
        }
    }
    out.sort_by_key(|d| (d.span.file, d.span.start));
    out
}

/// The same error reached through several (pipeline, geometry) pairs is reported once.
fn dedup(diags: &mut Vec<Diagnostic>) {
    let mut seen: Vec<(Option<Span>, String)> = Vec::new();
    diags.retain(|d| {
        let key = (d.span, d.message.clone());
        if seen.contains(&key) {
            false
        } else {
            seen.push(key);
            true
        }
    });
    diags.sort_by(|a, b| a.span.map(|s| (s.file, s.start)).cmp(&b.span.map(|s| (s.file, s.start))));
}

// ---------------------------------------------------------------- models as functions

/// A model module compiled as a plain function of some of its inputs (plots, tables of a
/// relation): the other inputs take their defaults.
pub struct ModelFn {
    init: Vec<f64>,
    code: Code,
    inputs: Vec<u32>,
    /// (output name, slot), in declaration order.
    pub outputs: Vec<(String, u32)>,
    atmospheres: Vec<Atmosphere>,
}

impl ModelFn {
    /// Compiles `model` with `inputs` (in SI, in this order) as the arguments.
    pub fn new(model: &ast::Model, inputs: &[&str]) -> Result<ModelFn, Vec<Diagnostic>> {
        let mut b = Builder::default();
        let mut binds = Vec::new();
        let mut slots = Vec::new();
        for want in inputs {
            let decl = model.members.iter().find_map(|m| match m {
                ModelMember::Input { name, unit, .. } if name.name == *want => Some((name, unit)),
                _ => None,
            });
            let Some((name, unit)) = decl else {
                return Err(vec![Diagnostic::error("E0420", format!("model `{}` has no input `{want}`", model.id.name)).at(model.id.span)]);
            };
            let Some(u) = b.unit(unit) else { return Err(b.diags) };
            let s = b.input_slot(want, Var::Design);
            slots.push(s);
            binds.push((name.clone(), Val { ty: Ty::Num(u.dim), var: Var::Design, op: Operand::Slot(s) }));
        }
        let outs = inline_model(&mut b, model, &binds, model.id.span);
        let Some(outs) = outs.filter(|_| b.diags.is_empty()) else { return Err(b.diags) };
        let mut outputs = Vec::new();
        for m in &model.members {
            if let ModelMember::Output { name, .. } = m {
                let v = outs[&name.name];
                outputs.push((name.name.clone(), b.slot(v)));
            }
        }
        let [design, leg, step] = std::mem::take(&mut b.code);
        debug_assert!(leg.is_empty() && step.is_empty());
        Ok(ModelFn { init: b.init.clone(), code: Code::new(design), inputs: slots, outputs, atmospheres: b.atmospheres })
    }

    /// The outputs (SI, declaration order) at the given input values (SI).
    pub fn eval(&self, x: &[f64], scratch: &mut Vec<f64>) -> Vec<f64> {
        scratch.clear();
        scratch.extend_from_slice(&self.init);
        for (s, v) in self.inputs.iter().zip(x) {
            scratch[*s as usize] = *v;
        }
        self.code.run(scratch, &self.atmospheres);
        self.outputs.iter().map(|(_, s)| scratch[*s as usize]).collect()
    }

    pub fn output(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|(n, _)| n == name)
    }
}
