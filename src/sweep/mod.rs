//! Design-space sweeps: geometry parameters varied over levels (full factorial, random or
//! Latin hypercube samples), each point run over the sweep's missions, recorded, costed,
//! constrained, streamed to `points.csv` in point order and ranked.
//!
//! Determinism: a point's values depend only on its index (random samples use a hash of
//! the seed and the index; Latin strata come from a keyed bijection on the indices), and
//! results are written in index order, so any thread count, `--shard` split or `--resume`
//! produces the same bytes.

use std::collections::HashMap;
use std::sync::Arc;

use crate::compile::{fits, show_ty, Builder, Departure, Operand, Scope, Ty, Val, Var};
use crate::diag::Diagnostic;
use crate::loader::World;
use crate::study::{self, MissionData, Program};
use crate::syntax::ast::{self, Expr, ExprKind, Levels, Sample};
use crate::units::Dim;
use crate::vm::{Code, Lane, LANES};

pub mod optimize;
pub mod points;
pub mod run;
pub use points::{header, units};
pub use run::{merge, rank_file, run, RunOptions, RunSummary};

/// One varied parameter with its levels in SI.
#[derive(Clone, Debug)]
pub struct VarySpec {
    pub name: String,
    pub levels: Vec<f64>,
    /// Continuous range for random / Latin sampling (linspace and range); lists are discrete.
    pub continuous: bool,
    pub scale: f64,
    pub offset: f64,
    pub unit: String,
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
    pub program: Program,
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
    /// The dimension departures the sweep uses (its pipeline, missions, levels, records).
    pub departures: Vec<Departure>,
}

fn fnv(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

/// splitmix64: a good 64-bit mix, used for per-point random numbers.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn unit_f64(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// A keyed bijection of `0..n` (a 4-round Feistel network with cycle walking), so Latin
/// hypercube strata need no stored permutation: memory stays flat for any n.
pub fn permute(i: u64, n: u64, key: u64) -> u64 {
    if n <= 1 {
        return 0;
    }
    let bits = 64 - (n - 1).leading_zeros();
    let half = bits.div_ceil(2);
    let mask = (1u64 << half) - 1;
    let mut x = i;
    loop {
        let (mut l, mut r) = (x >> half, x & mask);
        for round in 0..4u64 {
            let f = mix(r ^ key.rotate_left(round as u32 * 16) ^ round) & mask;
            let nl = r;
            r = (l ^ f) & mask;
            l = nl;
        }
        x = (l << half) | r;
        if x < n {
            return x;
        }
    }
}

impl SweepPlan {
    /// The varied values (SI) of point `i`.
    pub fn point(&self, i: u64) -> Vec<f64> {
        let d = self.vary.len();
        let mut out = vec![0.0; d];
        match self.sampling {
            Sampling::Grid => {
                let mut rest = i;
                for k in (0..d).rev() {
                    let n = self.vary[k].levels.len() as u64;
                    out[k] = self.vary[k].levels[(rest % n) as usize];
                    rest /= n;
                }
            }
            Sampling::Random { seed, .. } => {
                for (k, v) in self.vary.iter().enumerate() {
                    let u = unit_f64(mix(mix(seed ^ (k as u64) << 56) ^ i));
                    out[k] = level_at(v, u);
                }
            }
            Sampling::Latin { n, seed } => {
                for (k, v) in self.vary.iter().enumerate() {
                    let key = mix(seed.wrapping_add(k as u64));
                    let stratum = permute(i, n, key);
                    let u = unit_f64(mix(key ^ i.wrapping_mul(0x9E37_79B9)));
                    out[k] = level_at(v, (stratum as f64 + u) / n as f64);
                }
            }
        }
        out
    }
}

/// The value at fraction `u` in [0, 1) of a parameter's range (continuous) or list.
fn level_at(v: &VarySpec, u: f64) -> f64 {
    let (lo, hi) = (v.levels[0], v.levels[v.levels.len() - 1]);
    if v.continuous {
        lo + u * (hi - lo)
    } else {
        let i = ((u * v.levels.len() as f64) as usize).min(v.levels.len() - 1);
        v.levels[i]
    }
}

/// Whether a unit is written anywhere in `e` (a literal's or a departure's).
fn writes_a_unit(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number { unit, .. } => unit.is_some(),
        ExprKind::Bool(_) | ExprKind::Path(_) => false,
        ExprKind::Call { args, .. } => args.iter().any(writes_a_unit),
        ExprKind::Unary(_, a) => writes_a_unit(a),
        ExprKind::Binary(_, a, b) => writes_a_unit(a) || writes_a_unit(b),
        ExprKind::If(c, t, f) => writes_a_unit(c) || writes_a_unit(t) || writes_a_unit(f),
        ExprKind::Departure { .. } => true,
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

/// Checks and plans the sweep named `which` (or the only one).
pub fn plan(world: &World, which: Option<&str>) -> (Option<SweepPlan>, Vec<Diagnostic>) {
    let mut diags = Vec::new();
    let mut departures: Vec<Departure> = Vec::new();
    let sw =
        match (which, world.sweeps.len()) {
            (_, 0) => {
                diags.push(Diagnostic::error("E0602", "the file defines no sweep").hint(
                    "a sweep file has `sweep name { run <pipeline> on <geometry> over <missions>  vary <param> = linspace(...) ... }`",
                ));
                return (None, diags);
            }
            (None, 1) => &world.sweeps[0].item,
            (None, _) => {
                let names: Vec<&str> = world.sweeps.iter().map(|s| s.item.name.name.as_str()).collect();
                diags.push(
                    Diagnostic::error("E0603", "the file defines several sweeps; choose one with --sweep")
                        .hint(format!("sweeps: {}", names.join(", "))),
                );
                return (None, diags);
            }
            (Some(n), _) => match world.sweeps.iter().find(|s| s.item.name.name == n) {
                Some(s) => &s.item,
                None => {
                    diags.push(Diagnostic::error("E0604", format!("no sweep named `{n}`")));
                    return (None, diags);
                }
            },
        };
    // Everything else in the world is checked as for a study (models, missions, geometries).
    let (_, more) = study::check(world, None);
    diags.extend(more.into_iter().filter(|d| !matches!(d.code, "E0470" | "E0471")));
    let mut b = Builder::default();
    let need = |x: &Option<ast::Ident>, what: &str, diags: &mut Vec<Diagnostic>| -> Option<ast::Ident> {
        if x.is_none() {
            diags.push(
                Diagnostic::error("E0605", format!("sweep `{}` names no {what}", sw.name.name))
                    .at(sw.name.span)
                    .hint("add `run <pipeline> on <geometry> over <mission>, ...`"),
            );
        }
        x.clone()
    };
    let (Some(pipe_id), Some(geo_id)) = (need(&sw.pipeline, "pipeline", &mut diags), need(&sw.geometry, "geometry", &mut diags)) else {
        return (None, diags);
    };
    let step = match &sw.step {
        Some(e) => const_num(&mut b, e, &Scope::default()).and_then(|(v, ty)| {
            if fits(&ty, &Dim::base(2)) && v > 0.0 {
                Some(v)
            } else {
                b.error(Diagnostic::error("E0473", "the integrator step must be a positive time").at(e.span));
                None
            }
        }),
        None => {
            b.error(
                Diagnostic::error("E0472", format!("sweep `{}` has no integrator", sw.name.name))
                    .at(sw.name.span)
                    .hint("add `integrator euler step 1 s`"),
            );
            None
        }
    };
    let Some(pipe) = world.pipeline(&pipe_id.name) else {
        diags.push(Diagnostic::error("E0475", format!("unknown pipeline `{}`", pipe_id.name)).at(pipe_id.span));
        return (None, diags);
    };
    let Some(geo) = study::resolve_geometry(world, &geo_id, &[], &mut diags) else { return (None, diags) };
    let mut missions = Vec::new();
    for m in &sw.missions {
        match world.mission(&m.name) {
            Some(md) => {
                let mut tmp = Vec::new();
                if let Some(x) = study::mission(&md.item, &mut tmp, &mut departures) {
                    if let Some(dt) = step {
                        study::check_step_count(&x, dt, m.span, &mut diags);
                    }
                    missions.push(x);
                }
            }
            None => {
                diags.push(Diagnostic::error("E0476", format!("unknown mission `{}`", m.name)).at(m.span).hint("import the mission file"))
            }
        }
    }
    if sw.missions.is_empty() {
        diags.push(Diagnostic::error("E0606", "a sweep needs at least one mission").at(sw.name.span));
    }

    // Levels, checked against the parameter's own dimension.
    let atms = Arc::new(study::atmospheres(world, &mut diags));
    let mut probe = Builder::new(atms.as_ref().clone());
    let mut gscope = Scope::default();
    for (i, a) in world.atmospheres.iter().enumerate() {
        gscope.atmospheres.insert(a.item.name.name.clone(), i);
    }
    let defaults = study::compile_geometry(&mut probe, &geo, &gscope, &[]);
    let mut vary = Vec::new();
    for v in &sw.vary {
        let dim = if let Some((stage, input)) = v.name.name.split_once('.') {
            // A model parameter: an unbound input with a default of one of the stages.
            match model_parameter_dim(world, &pipe.item, stage, input) {
                Ok(d) => d,
                Err(msg) => {
                    diags.push(
                        Diagnostic::error("E0619", msg)
                            .at(v.name.span)
                            .hint("`vary STAGE.INPUT` needs a stage of the pipeline whose model input has a default and is not bound"),
                    );
                    continue;
                }
            }
        } else {
            let Some(def) = defaults.get(&v.name.name) else {
                let names: Vec<String> = geo.params.iter().map(|p| p.name.name.clone()).collect();
                let mut d = Diagnostic::error("E0607", format!("geometry `{}` has no parameter `{}` to vary", geo.name, v.name.name))
                    .at(v.name.span);
                if let Some(c) = crate::compile::closest(&v.name.name, names.iter()) {
                    d = d.hint(format!("did you mean `{c}`?"));
                }
                diags.push(d);
                continue;
            };
            match def.ty {
                Ty::Num(d) => d,
                _ => Dim::NONE,
            }
        };
        let disp = match &v.unit {
            Some(u) => match b.unit(u) {
                Some(un) if un.dim == dim => Some((un, world.sources.text(u.span).trim().to_string())),
                Some(un) => {
                    b.error(Diagnostic::error("E0608", format!("`{}` is {dim}, it cannot be shown in {}", v.name.name, un.dim)).at(u.span));
                    None
                }
                None => None,
            },
            None => None,
        };
        let mut levels = Vec::new();
        let mut ok = true;
        // A plain number (no unit written) is read in the display unit, when there is one;
        // `difference` levels (a range step) take its scale but not its offset.
        let check_dim = |b: &mut Builder, x: (f64, Ty), e: &Expr, difference: bool| -> Option<f64> {
            if let (true, Some((un, _))) = (is_plain_number(e), disp.as_ref()) {
                return Some(if difference { x.0 * un.scale } else { x.0 * un.scale + un.offset });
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
            if let Some((un, shown)) = disp.as_ref() {
                if dim == Dim::NONE && (un.scale != 1.0 || un.offset != 0.0) && !writes_a_unit(e) {
                    b.error(
                        Diagnostic::error("E0609", format!("this level has no unit, and it is not a plain number read in {shown}"))
                            .at(e.span)
                            .hint(format!("write it as a plain number (read in {shown}) or with its unit, e.g. `20 {shown}`")),
                    );
                    return None;
                }
            }
            if fits(&x.1, &dim) {
                Some(x.0)
            } else {
                b.error(
                    Diagnostic::error("E0609", format!("`{}` is {dim}, this level is {}", v.name.name, show_ty(&x.1)))
                        .at(e.span)
                        .hint(format!("give the level a unit, or the vary a display unit: `vary {} = [...] in UNIT`", v.name.name)),
                );
                None
            }
        };
        let continuous = match &v.levels {
            Levels::List(items) => {
                for e in items {
                    match const_num(&mut b, e, &Scope::default()).and_then(|x| check_dim(&mut b, x, e, false)) {
                        Some(x) => levels.push(x),
                        None => ok = false,
                    }
                }
                false
            }
            Levels::Call(e) => {
                let ExprKind::Call { callee, args } = &e.kind else {
                    b.error(Diagnostic::error("E0610", "levels are `[a, b, ...]`, `linspace(a, b, n)` or `range(a, b, step)`").at(e.span));
                    continue;
                };
                let f = ast::path_name(callee);
                if !matches!(f.as_str(), "linspace" | "range") || args.len() != 3 {
                    b.error(Diagnostic::error("E0610", "levels are `[a, b, ...]`, `linspace(a, b, n)` or `range(a, b, step)`").at(e.span));
                    continue;
                }
                let a = const_num(&mut b, &args[0], &Scope::default()).and_then(|x| check_dim(&mut b, x, &args[0], false));
                let z = const_num(&mut b, &args[1], &Scope::default()).and_then(|x| check_dim(&mut b, x, &args[1], false));
                let (Some(a), Some(z)) = (a, z) else { continue };
                if f == "linspace" {
                    let Some((n, ty)) = const_num(&mut b, &args[2], &Scope::default()) else { continue };
                    if !fits(&ty, &Dim::NONE) || n < 1.0 || n.fract() != 0.0 || n > 1e9 {
                        b.error(Diagnostic::error("E0611", "linspace needs a whole number of points (1 to 10^9)").at(args[2].span));
                        continue;
                    }
                    let n = n as u64;
                    for k in 0..n {
                        levels.push(if n == 1 {
                            a
                        } else if k == n - 1 {
                            z
                        } else {
                            a + (z - a) * k as f64 / (n - 1) as f64
                        });
                    }
                } else {
                    let Some(st) = const_num(&mut b, &args[2], &Scope::default()).and_then(|x| check_dim(&mut b, x, &args[2], true)) else {
                        continue;
                    };
                    if st <= 0.0 || z < a || (z - a) / st > 1e9 {
                        b.error(
                            Diagnostic::error("E0612", "range(a, b, step) needs a <= b and a positive step giving at most 10^9 levels")
                                .at(e.span),
                        );
                        continue;
                    }
                    let n = ((z - a) / st * (1.0 + 1e-12)).floor() as u64;
                    for k in 0..=n {
                        levels.push(a + st * k as f64);
                    }
                }
                true
            }
        };
        if !ok || levels.is_empty() {
            continue;
        }
        if vary.iter().any(|x: &VarySpec| x.name == v.name.name) {
            b.error(Diagnostic::error("E0613", format!("`{}` is varied twice", v.name.name)).at(v.name.span));
            continue;
        }
        let (scale, offset, unit) = match disp {
            Some((un, t)) => (un.scale, un.offset, t),
            None => (1.0, 0.0, si_unit(&dim)),
        };
        vary.push(VarySpec { name: v.name.name.clone(), levels, continuous, scale, offset, unit });
    }
    let sampling = match &sw.sample {
        Sample::Grid => Sampling::Grid,
        Sample::Random { n, seed } | Sample::Latin { n, seed } => {
            let nv = count(&mut b, n, "the sample size");
            let sv = count(&mut b, seed, "the seed");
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
    };
    diags.append(&mut b.diags);
    departures.append(&mut b.departures);
    if diags.iter().any(|d| d.severity == crate::diag::Severity::Error) {
        return (None, diags);
    }
    let names: Vec<String> = vary.iter().map(|v| v.name.clone()).collect();
    let compiled = study::compile_pipeline(world, &pipe.item, &geo, &atms, &names);
    diags.extend(compiled.diags);
    departures.extend(compiled.departures);
    let Some(program) = compiled.program else { return (None, diags) };

    // The post program: geometry from the varied values, then records, cost, constraints.
    let mut post = Builder::new(atms.as_ref().clone());
    let params = study::compile_geometry(&mut post, &geo, &gscope, &names);
    let post_inputs: Vec<Option<u32>> = names
        .iter()
        .map(|n| match params.get(n).map(|v| v.op) {
            Some(Operand::Slot(s)) => Some(s),
            _ => None, // a model parameter: not part of the geometry
        })
        .collect();
    let mut scope = Scope { what: "geometry parameter or mission", ..gscope.clone() };
    scope.locals = params;
    let mut post_mission_slots = Vec::new();
    for m in &missions {
        let mut g = HashMap::new();
        let mut slots = Vec::new();
        for o in &program.outputs {
            let s = post.input_slot(&format!("{}.{}", m.name, o.name), Var::Leg);
            slots.push(s);
            let dim = o.dim;
            g.insert(o.name.clone(), Val { ty: Ty::Num(dim), var: Var::Leg, op: Operand::Slot(s) });
        }
        post_mission_slots.push(slots);
        scope.groups.insert(m.name.clone(), g);
    }
    let column = |post: &mut Builder, name: &str, e: &Expr, unit: &Option<ast::UnitExpr>| -> Option<Column> {
        let v = post.expr(e, &scope)?;
        let Some(dim) = (match v.ty {
            Ty::Num(d) => Some(d),
            Ty::Zero => Some(Dim::NONE),
            Ty::Bool => None,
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
                (un.scale, un.offset, world.sources.text(u.span).trim().to_string())
            }
            None => (1.0, 0.0, si_unit(&dim)),
        };
        let slot = post.slot(v);
        Some(Column { name: name.to_string(), slot, scale, offset, unit: label })
    };
    let mut records = Vec::new();
    for r in &sw.records {
        if let Some(c) = column(&mut post, &r.name.name, &r.value, &r.unit) {
            records.push(c);
        }
    }
    let cost = match &sw.cost {
        Some((e, u)) => column(&mut post, "cost", e, u),
        None => {
            post.error(
                Diagnostic::error("E0616", format!("sweep `{}` has no cost", sw.name.name))
                    .at(sw.name.span)
                    .hint("add e.g. `cost full_sim.fuel_kg [kg]`"),
            );
            None
        }
    };
    let mut constraints = Vec::new();
    for (n, e) in &sw.constraints {
        if let Some(v) = post.expr(e, &scope) {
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
    }
    let rank = match &sw.rank {
        Some(e) => count(&mut post, e, "rank").filter(|n| *n >= 1).map_or(100, |n| n as usize),
        None => 100,
    };
    // Column names must be unique and must not shadow the fixed columns.
    let mut taken: Vec<&str> = vec!["point", "cost", "feasible", "violated"];
    for v in &sw.vary {
        let name = &v.name.name;
        if taken.contains(&name.as_str()) {
            post.error(
                Diagnostic::error("E0620", format!("varied parameter `{name}` would repeat a column of points.csv"))
                    .at(v.name.span)
                    .hint("`point`, `cost`, `feasible` and `violated` are fixed columns; rename the parameter"),
            );
        }
    }
    taken.extend(vary.iter().map(|v| v.name.as_str()));
    for r in &sw.records {
        if taken.contains(&r.name.name.as_str()) {
            post.error(
                Diagnostic::error("E0620", format!("record `{}` would repeat a column of points.csv", r.name.name))
                    .at(r.name.span)
                    .hint("points.csv already has `point`, the varied parameters, `cost`, `feasible` and `violated`; rename the record"),
            );
        }
        taken.push(&r.name.name);
    }
    diags.append(&mut post.diags);
    departures.append(&mut post.departures);
    let Some(cost) = cost else { return (None, diags) };
    if diags.iter().any(|d| d.severity == crate::diag::Severity::Error) {
        return (None, diags);
    }
    let points = match sampling {
        Sampling::Grid => vary.iter().try_fold(1u64, |acc, v| acc.checked_mul(v.levels.len() as u64)).unwrap_or(u64::MAX),
        Sampling::Random { n, .. } | Sampling::Latin { n, .. } => n,
    };
    let [pd, pr, pstep] = std::mem::take(&mut post.code);
    debug_assert!(pstep.is_empty());
    // Every source the sweep was built from (study, imports, modules, tables).
    let mut fp = 0xcbf2_9ce4_8422_2325;
    for f in world.sources.all() {
        fp = fnv(f.text.as_bytes(), fp);
    }
    for a in world.atmospheres.iter() {
        if let ast::AtmosphereSource::Table(t) = &a.item.source {
            let base = world.sources.get(a.file).path.as_ref().and_then(|p| p.parent().map(|x| x.to_path_buf())).unwrap_or_default();
            fp = fnv(&std::fs::read(base.join(&t.value)).unwrap_or_default(), fp);
        }
    }
    fp = fnv(sw.name.name.as_bytes(), fp);
    let plan = SweepPlan {
        name: sw.name.name.clone(),
        title: sw.title.as_ref().map(|t| t.value.clone()).unwrap_or_default(),
        step: step.unwrap_or(1.0),
        program,
        missions,
        vary,
        sampling,
        points,
        post_init: post.init.clone(),
        post_design: Code::new(pd),
        post_results: Code::new(pr),
        post_inputs,
        post_mission_slots,
        records,
        cost,
        constraints,
        rank,
        fingerprint: fp,
        departures: {
            let mut unique: Vec<Departure> = Vec::new();
            for d in departures {
                if !unique.iter().any(|x| x.span == d.span) {
                    unique.push(d);
                }
            }
            unique
        },
    };
    (Some(plan), diags)
}

/// The dimension of model input `input` of stage `stage`, if it can be swept.
fn model_parameter_dim(world: &World, pipe: &ast::Pipeline, stage: &str, input: &str) -> Result<Dim, String> {
    let (module, bindings) = pipe
        .members
        .iter()
        .find_map(|m| match m {
            ast::PipelineMember::Stage { name, module, bindings, .. } if name.name == stage => Some((module, bindings)),
            _ => None,
        })
        .ok_or_else(|| format!("pipeline `{}` has no stage `{stage}`", pipe.name.name))?;
    let model = world.models.get(&module.name).ok_or_else(|| format!("model `{}` is not loaded", module.name))?;
    if bindings.iter().any(|(n, _)| n.name == input) {
        return Err(format!("input `{input}` of stage `{stage}` is bound in the pipeline; vary what it is bound to instead"));
    }
    for m in &model.item.members {
        if let ast::ModelMember::Input { name, unit, default } = m {
            if name.name == input {
                if default.is_none() {
                    return Err(format!("input `{input}` of `{}` has no default", module.name));
                }
                return crate::compile::unit_value(unit).map(|u| u.dim).map_err(|d| d.message);
            }
        }
    }
    Err(format!("model `{}` has no input `{input}`", module.name))
}

fn si_unit(d: &Dim) -> String {
    if d.is_none() {
        return "1".into();
    }
    let s = d.to_string();
    match s.split_once(" (") {
        Some((named, _)) => named.to_string(),
        None => s,
    }
}

/// One evaluated point: the values of every `points.csv` column after `point`.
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
    pub fn eval_lanes(&mut self, points: &[(u64, Vec<f64>)]) -> Vec<PointRow> {
        let p = self.plan;
        assert!(!points.is_empty() && points.len() <= LANES, "1 to {LANES} points per lane batch");
        let n = points.len();
        // Spare lanes repeat the last point, so they compute ordinary numbers.
        let values: Vec<&[f64]> = (0..LANES).map(|l| points[l.min(n - 1)].1.as_slice()).collect();
        let mut mission_out: Vec<Vec<Lane>> = Vec::with_capacity(p.missions.len());
        for m in &p.missions {
            self.lanes.clear();
            self.lanes.extend(p.program.init.iter().map(|v| [*v; LANES]));
            for (k, (_, s)) in p.program.design_inputs.iter().enumerate() {
                for (l, vals) in values.iter().enumerate() {
                    self.lanes[*s as usize][l] = vals[k];
                }
            }
            mission_out.push(crate::exec::run_mission_lanes(&p.program, m, p.step, &mut self.lanes));
        }
        (0..n)
            .map(|l| {
                let outs: Vec<Vec<f64>> = mission_out.iter().map(|mo| mo.iter().map(|lane| lane[l]).collect()).collect();
                self.post_row(points[l].0, values[l], &outs)
            })
            .collect()
    }

    /// Records, cost and constraints of one point from its mission outputs (SI).
    fn post_row(&mut self, index: u64, values: &[f64], mission_outputs: &[Vec<f64>]) -> PointRow {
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
        let violated = p.constraints.iter().enumerate().filter(|(_, (_, s))| self.post[*s as usize] == 0.0).map(|(i, _)| i).collect();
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
        let mut outs = Vec::with_capacity(p.missions.len());
        for m in &p.missions {
            self.slots.clear();
            self.slots.extend_from_slice(&p.program.init);
            for ((_, s), v) in p.program.design_inputs.iter().zip(values) {
                self.slots[*s as usize] = *v;
            }
            outs.push(crate::exec::run_design(&p.program, m, p.step, &mut self.slots).mission);
        }
        self.post_row(index, values, &outs)
    }
}

fn show(v: f64, scale: f64, offset: f64) -> f64 {
    if scale == 1.0 && offset == 0.0 {
        v
    } else {
        (v - offset) / scale
    }
}
