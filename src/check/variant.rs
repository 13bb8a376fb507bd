//! Variant levels of a sweep: a table input bound to one of several files
//! (`vary rotor.blade = ["a.csv", "b.csv"]`) or the N of a stage of N copies
//! (`vary rotors.count = [4, 6, 8]`). Both are fixed when the pipeline is compiled (a table's
//! rows become constant arrays, N copies are inlined), so each combination of variant levels
//! is a program of its own, compiled once before any point runs. A point's value of a
//! variant `vary` is its level index (a table) or the count itself, and that value picks
//! the point's program.

use std::collections::HashSet;

use crate::check::expr::Builder;
use crate::check::geometry::GeometryDef;
use crate::check::mission::MissionData;
use crate::check::pipeline::{self, Program};
use crate::check::sweep::{LevelChecker, Levels, VarySpec};
use crate::check::Context;
use crate::diag::{Diagnostic, Span};
use crate::syntax::ast::{self, Expr, ExprKind, Ident};
use crate::units::Dim;

/// The most programs the variant levels of one sweep may ask for: each is a whole compile.
pub const MAX_VARIANTS: u64 = 256;
/// The most copies a stage may have, as for `N x model` written in the pipeline.
const MAX_COUNT: f64 = 10_000.0;

/// What one variant `vary` changes in the pipeline before it is compiled.
#[derive(Clone, Debug)]
pub enum Variant {
    /// Table input `input` of stage `stage`, bound to one of these paths (relative to the
    /// sweep's file); the point's value is the index of the path.
    Table { stage: String, input: String, paths: Vec<ast::Str> },
    /// The number of copies of stage `stage`; the point's value is the count. `spans` is
    /// where each level is written (the whole `range`/`linspace` for its levels).
    Count { stage: String, counts: Vec<u32>, spans: Vec<Span> },
}

impl Variant {
    pub fn len(&self) -> usize {
        match self {
            Variant::Table { paths, .. } => paths.len(),
            Variant::Count { counts, .. } => counts.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The level a point's value stands for.
    pub fn level_of(&self, value: f64) -> usize {
        match self {
            Variant::Table { .. } => value as usize,
            Variant::Count { counts, .. } => counts.iter().position(|c| *c as f64 == value).unwrap_or(0),
        }
    }

    /// A point's value as the tables show it: a table's path as written, a count as a whole
    /// number.
    pub fn text(&self, value: f64) -> String {
        match self {
            Variant::Table { paths, .. } => paths.get(value as usize).map_or_else(String::new, |p| p.value.clone()),
            Variant::Count { .. } => format!("{}", value as u32),
        }
    }

    fn span(&self, level: usize) -> Span {
        match self {
            Variant::Table { paths, .. } => paths[level].span,
            Variant::Count { spans, .. } => spans[level],
        }
    }

    fn shown(&self, level: usize) -> String {
        match self {
            Variant::Table { paths, .. } => format!("\"{}\"", paths[level].value),
            Variant::Count { counts, .. } => counts[level].to_string(),
        }
    }
}

/// What `vary STAGE.INPUT` names, when it is a variant.
pub(super) enum Target<'w> {
    Table(&'w ast::TableInput),
    Count,
}

/// Whether `vary stage.input` is a variant: a table input of the stage's model, or `count`
/// of a stage of N copies (which is N even if the model has an input of that name, as
/// `rotors.count` is in the pipeline). None: a number, checked as before.
pub(super) fn target<'w>(cx: &Context<'w>, pipe: &ast::Pipeline, stage: &str, input: &str) -> Option<Target<'w>> {
    let st = stage_of(pipe, stage)?;
    if input == "count" && st.group.is_some() {
        return Some(Target::Count);
    }
    let model = cx.world.models.get(&st.module.name)?;
    model.item.members.iter().find_map(|m| match m {
        ast::ModelMember::TableInput(ti) if ti.name.name == input => Some(Target::Table(ti)),
        _ => None,
    })
}

fn stage_of<'p>(pipe: &'p ast::Pipeline, stage: &str) -> Option<&'p ast::Stage> {
    pipe.members.iter().find_map(|m| match m {
        ast::PipelineMember::Stage(st) if st.name.name == stage => Some(st),
        _ => None,
    })
}

/// The levels of a table input: a list of paths, with no display unit (E0790).
pub(super) fn table_levels(b: &mut Builder, v: &ast::Vary, stage: &str, ti: &ast::TableInput) -> Option<VarySpec> {
    let kind = if ti.family { "a family of tables" } else { "a table" };
    let example = if ti.family { "[\"polars_a/{}.csv\", \"polars_b/{}.csv\"]" } else { "[\"a.csv\", \"b.csv\"]" };
    let refuse = |b: &mut Builder, at: Span, msg: String| {
        b.error(
            Diagnostic::error("E0790", msg)
                .at(at)
                .note(ti.name.span, "the model declares the input here")
                .hint(format!("give the files as a list of paths relative to this file: `vary {} = {example}`", v.name.name)),
        );
        None
    };
    if let Some(u) = &v.unit {
        return refuse(b, u.span, format!("`{}` is {kind}; its levels are paths and take no display unit", v.name.name));
    }
    let ast::Levels::List(items) = &v.levels else {
        let ast::Levels::Call(e) = &v.levels else { unreachable!() };
        return refuse(b, e.span, format!("`{}` is {kind}; its levels are a list of paths", v.name.name));
    };
    let mut paths = Vec::with_capacity(items.len());
    for e in items {
        match &e.kind {
            ExprKind::Text(s) => paths.push(s.clone()),
            _ => return refuse(b, e.span, format!("`{}` is {kind}; this level is not a path", v.name.name)),
        }
    }
    let variant = Variant::Table { stage: stage.to_string(), input: ti.name.name.clone(), paths };
    let levels = Levels::List((0..variant.len()).map(|i| i as f64).collect());
    Some(VarySpec { name: v.name.name.clone(), levels, scale: 1.0, offset: 0.0, unit: String::new(), variant: Some(variant) })
}

/// The levels of `vary STAGE.count`: whole numbers from 1 to 10000 (E0791), as a list or a
/// `range`/`linspace`, each level a program.
pub(super) fn count_levels(b: &mut Builder, v: &ast::Vary, stage: &str) -> Option<VarySpec> {
    let bad = |b: &mut Builder, at: Span, msg: String| {
        b.error(
            Diagnostic::error("E0791", msg)
                .at(at)
                .hint(format!("the copies of a stage are a whole number from 1 to 10000: `vary {} = [4, 6, 8]`", v.name.name)),
        );
        None
    };
    if let Some(u) = &v.unit {
        return bad(b, u.span, format!("`{}` is a number of copies; it takes no display unit", v.name.name));
    }
    if let ast::Levels::List(items) = &v.levels {
        if let Some(e) = items.iter().find(|e| matches!(e.kind, ExprKind::Text(_))) {
            return bad(b, e.span, format!("`{}` is a number of copies, not a table", v.name.name));
        }
    }
    let checker = LevelChecker { name: &v.name.name, dim: Dim::NONE, display: None };
    let levels = checker.levels(b, &v.levels)?;
    let spans: Vec<Span> = match &v.levels {
        ast::Levels::List(items) => items.iter().map(|e| e.span).collect(),
        ast::Levels::Call(e) => vec![e.span; levels.len().min(MAX_VARIANTS + 1) as usize],
    };
    if levels.len() > MAX_VARIANTS {
        return too_many(b, v.name.span, &format!("`{}` has {} levels", v.name.name, levels.len()));
    }
    let mut counts = Vec::with_capacity(levels.len() as usize);
    for k in 0..levels.len() {
        let n = levels.at(k);
        if n.fract() != 0.0 || !(1.0..=MAX_COUNT).contains(&n) {
            let which = if matches!(v.levels, ast::Levels::Call(_)) { format!("level {} ({n})", k + 1) } else { format!("{n}") };
            return bad(b, spans[k as usize], format!("`{}` must be a whole number from 1 to 10000, {which} is not", v.name.name));
        }
        counts.push(n as u32);
    }
    let variant = Variant::Count { stage: stage.to_string(), counts, spans };
    let levels = Levels::List(match &variant {
        Variant::Count { counts, .. } => counts.iter().map(|c| *c as f64).collect(),
        Variant::Table { .. } => unreachable!(),
    });
    Some(VarySpec { name: v.name.name.clone(), levels, scale: 1.0, offset: 0.0, unit: "1".into(), variant: Some(variant) })
}

fn too_many<T>(b: &mut Builder, at: Span, what: &str) -> Option<T> {
    b.error(
        Diagnostic::error("E0792", format!("{what}: more than {MAX_VARIANTS} programs to compile"))
            .at(at)
            .hint("each table path and each count is a program of its own; sweep fewer of them, or split the sweep"),
    );
    None
}

/// The number of programs the variants ask for (E0792 past [`MAX_VARIANTS`]).
pub(super) fn count_programs(b: &mut Builder, sw: &ast::Sweep, vary: &[VarySpec]) -> Option<u64> {
    let variants: Vec<(&str, usize)> = vary.iter().filter_map(|v| v.variant.as_ref().map(|x| (v.name.as_str(), x.len()))).collect();
    let total = variants.iter().try_fold(1u64, |acc, (_, n)| acc.checked_mul(*n as u64).filter(|t| *t <= MAX_VARIANTS));
    if total.is_none() {
        let sizes: Vec<String> = variants.iter().map(|(n, k)| format!("{n} {k}")).collect();
        return too_many(b, sw.name.span, &format!("the variant levels of sweep `{}` ({}) combine", sw.name.name, sizes.join(" x ")));
    }
    total
}

/// The pipeline's programs, one per combination of variant levels (the first variant the
/// outermost, as in a grid), each compiled once. A variant that fails to check reports its
/// errors with a note at each level that makes it; an error every variant has is reported
/// once. None when any failed.
pub(super) fn compile_all(
    cx: &mut Context,
    pipe: &ast::Pipeline,
    geo: &GeometryDef,
    names: &[String],
    missions: &[&MissionData],
    vary: &[VarySpec],
    programs: u64,
) -> Option<Vec<Program>> {
    let variants: Vec<&Variant> = vary.iter().filter_map(|v| v.variant.as_ref()).collect();
    let mut out = Vec::with_capacity(programs as usize);
    let mut seen: HashSet<(&'static str, String, Option<Span>)> = HashSet::new();
    let mut failed = false;
    for index in 0..programs {
        let levels = levels_of(&variants, index);
        let modified;
        let compiled_pipe = if variants.is_empty() {
            pipe
        } else {
            modified = with_levels(pipe, &variants, &levels);
            &modified
        };
        let compiled = pipeline::compile_for(cx, compiled_pipe, geo, names, missions);
        let diags: Vec<Diagnostic> = if variants.is_empty() {
            compiled.diags
        } else {
            let fresh = compiled.diags.into_iter().filter(|d| seen.insert((d.code, d.message.clone(), d.span)));
            fresh.map(|d| name_the_levels(d, vary, &variants, &levels)).collect()
        };
        cx.absorb(diags, compiled.departures);
        match compiled.program {
            Some(p) if !failed => out.push(p),
            _ => failed = true,
        }
    }
    (!failed).then_some(out)
}

/// A variant's diagnostic with a note at each level that makes the variant.
fn name_the_levels(d: Diagnostic, vary: &[VarySpec], variants: &[&Variant], levels: &[usize]) -> Diagnostic {
    variants
        .iter()
        .zip(levels)
        .fold(d, |d, (v, &k)| d.note(v.span(k), format!("in the variant where `{}` is {}", variant_name(vary, v), v.shown(k))))
}

fn variant_name<'a>(vary: &'a [VarySpec], v: &Variant) -> &'a str {
    vary.iter().find(|s| s.variant.as_ref().is_some_and(|x| std::ptr::eq(x, v))).map_or("", |s| s.name.as_str())
}

/// The level of each variant in program `index` (mixed radix, the first variant outermost).
pub(super) fn levels_of(variants: &[&Variant], mut index: u64) -> Vec<usize> {
    let mut levels = vec![0; variants.len()];
    for (k, v) in variants.iter().enumerate().rev() {
        let n = v.len() as u64;
        levels[k] = (index % n) as usize;
        index /= n;
    }
    levels
}

/// The pipeline as one variant compiles it: each table input bound to its level's path
/// (replacing the stage's binding, or added as an `each` binding in a stage of copies), each
/// count set.
fn with_levels(pipe: &ast::Pipeline, variants: &[&Variant], levels: &[usize]) -> ast::Pipeline {
    let mut p = pipe.clone();
    for (v, &k) in variants.iter().zip(levels) {
        let (Variant::Table { stage, .. } | Variant::Count { stage, .. }) = v;
        let Some(st) = p.members.iter_mut().find_map(|m| match m {
            ast::PipelineMember::Stage(st) if st.name.name == *stage => Some(st),
            _ => None,
        }) else {
            continue; // the target was found in this pipeline; nothing else removes a stage
        };
        match v {
            Variant::Table { input, paths, .. } => {
                let path = &paths[k];
                let e = Expr { kind: ExprKind::Text(path.clone()), span: path.span };
                // The binding is the level, where its errors are located.
                let binding = (Ident { name: input.clone(), span: path.span }, e);
                match st.bindings.iter().position(|(n, _)| n.name == *input) {
                    Some(i) => st.bindings[i] = binding,
                    None => {
                        st.bindings.push(binding);
                        if let Some(g) = &mut st.group {
                            g.marks.push(Some((ast::Mark::Each, path.span)));
                        }
                    }
                }
            }
            Variant::Count { counts, .. } => {
                if let Some(g) = &mut st.group {
                    g.count = counts[k];
                }
            }
        }
    }
    p
}
