//! Model modules inlined into the program that uses them: inputs bound to values, lets and
//! outputs compiled in order. Also a module checked on its own, every input an unknown.

use std::collections::{HashMap, HashSet};

use crate::atmosphere::Atmosphere;
use crate::check::expr::{fits, plain_zero_in_offset_unit, show_ty, Builder, Operand, Scope, Ty, Val, Var};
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
    let input_set: HashSet<&str> = inputs.iter().copied().collect();
    // Each input's binding: the first, when an input is bound twice (E0431).
    let mut bound_to: HashMap<&str, &(ast::Ident, Val)> = HashMap::new();
    for binding @ (name, _) in bindings {
        if let Some((first, _)) = bound_to.get(name.name.as_str()).copied() {
            b.error(
                Diagnostic::error("E0431", format!("input `{}` of `{}` is bound twice", name.name, model.id.name))
                    .at(name.span)
                    .note(first.span, "first bound here")
                    .hint("remove one of the bindings"),
            );
            ok = false;
        }
        bound_to.entry(name.name.as_str()).or_insert(binding);
        if !input_set.contains(name.name.as_str()) {
            let mut d = Diagnostic::error("E0420", format!("model `{}` has no input `{}`", model.id.name, name.name)).at(name.span);
            let c: Vec<String> = inputs.iter().map(|s| s.to_string()).collect();
            d = match crate::check::expr::closest(&name.name, c.iter()) {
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
                    let bound = bound_to.get(name.name.as_str()).copied();
                    let v = match (bound, default) {
                        (Some((n, v)), _) => {
                            plain_zero_in_offset_unit(b, &v.ty, &u, n.span, unit.span);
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
                            plain_zero_in_offset_unit(b, &v.ty, &u, def.span, unit.span);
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
                        let msg = if input_set.contains(name.name.as_str()) {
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
                        plain_zero_in_offset_unit(b, &v.ty, u, value.span, *at);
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

/// Checks a model on its own, with every input an unknown per-step value; the builder keeps
/// the diagnostics and departures.
pub fn check_alone(model: &ast::Model, atmospheres: Vec<Atmosphere>) -> Builder {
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
    inline(&mut b, model, &binds, model.id.span, &HashMap::new());
    b
}
