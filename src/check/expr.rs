//! Checking and compiling expressions in one pass: every expression gets a type (a dimension,
//! `bool`, or the polymorphic literal zero) and a variability, and becomes register code.
//!
//! Variability orders how often a value changes: constant < per design < per leg < per step.
//! Constants fold at compile time (with the same `f64` operations the VM would run, so
//! results are bit-identical); everything else is emitted into the code list of its
//! variability, which is how per-design work is hoisted out of the step loop.

use std::collections::HashMap;
use std::sync::Arc;

use crate::atmosphere::{self, Atmosphere};
use crate::diag::{Diagnostic, Span};
use crate::syntax::ast::{self, BinOp, Expr, ExprKind, Ident, UnOp, UnitExpr};
use crate::unit_expr::{exponent_overflow, unit_value};
use crate::units::{self, Dim, Ratio, Unit};
use crate::vm::{self, Bin, Op, Un};

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Var {
    Const,
    Design,
    Leg,
    Step,
    /// Changes with the unknown of the `k`-th enclosing solve (1 outermost): computed in
    /// that solve's body, once per iteration.
    Inner(u8),
}

impl Var {
    pub fn name(self) -> &'static str {
        match self {
            Var::Const => "constant",
            Var::Design => "per design",
            Var::Leg => "per leg",
            Var::Step => "per step",
            Var::Inner(_) => "per iteration of a solve",
        }
    }
}

/// The ops of a solve's body under construction.
#[derive(Default)]
pub(super) struct Frame {
    pub ops: Vec<Op>,
}

/// What a run needs to say where a solve failed.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveSite {
    pub span: Span,
    pub unknown: String,
    pub bracket: bool,
    /// Slots: the status (0 success, else [`crate::solver::Failure::code`]) and its numbers.
    pub status: u32,
    pub info: [u32; 2],
    /// SI dimensions of the unknown and of the residual, for the message.
    pub unknown_dim: Dim,
    pub residual_dim: Dim,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ty {
    Num(Dim),
    Bool,
    /// A plain `0`: zero in any unit, so `if x <= 0 then 0 else x` needs no unit on the zeros.
    Zero,
    /// A fixed-length array of numbers of one dimension (its elements are values of their
    /// own, so arrays exist only when checking: the code sees scalars).
    Arr(Dim, u32),
    /// A data table (`Builder::table_refs[i]`), a family of tables by key
    /// (`Builder::family_refs[i]`), and an array of tables (one per blade station): values
    /// while checking only, read through their columns.
    Table(u32),
    Family(u32),
    Tables(u32),
}

impl Ty {
    pub fn show(&self) -> String {
        match self {
            Ty::Num(d) => d.to_string(),
            Ty::Bool => "bool".into(),
            Ty::Zero => "0 (any dimension)".into(),
            // `W[2] (m^2*kg/s^3)`: the length right after the unit's name.
            Ty::Arr(d, n) => {
                let d = d.to_string();
                match d.split_once(" (") {
                    Some((name, si)) => format!("{name}[{n}] ({si}"),
                    None => format!("{d}[{n}]"),
                }
            }
            Ty::Table(_) => "a table".into(),
            Ty::Family(_) => "a family of tables".into(),
            Ty::Tables(n) => format!("{n} tables"),
        }
    }
    pub fn dim(&self) -> Option<Dim> {
        match self {
            Ty::Num(d) => Some(*d),
            Ty::Zero => Some(Dim::NONE),
            Ty::Bool | Ty::Arr(..) | Ty::Table(_) | Ty::Family(_) | Ty::Tables(_) => None,
        }
    }
    /// The length of an array type.
    pub fn array_len(&self) -> Option<u32> {
        match self {
            Ty::Arr(_, n) | Ty::Tables(n) => Some(*n),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    Const(f64),
    Slot(u32),
    /// An array: its elements are `Builder::arrays[i]`.
    Array(u32),
}

/// A checked, compiled value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Val {
    pub ty: Ty,
    pub var: Var,
    pub op: Operand,
}

impl Val {
    pub fn constant(ty: Ty, v: f64) -> Val {
        Val { ty, var: Var::Const, op: Operand::Const(v) }
    }
    pub fn const_value(&self) -> Option<f64> {
        match self.op {
            Operand::Const(v) => Some(v),
            Operand::Slot(_) | Operand::Array(_) => None,
        }
    }
}

/// A deliberate dimension departure, written `expr as UNIT because "reason"`.
#[derive(Clone, Debug, PartialEq)]
pub struct Departure {
    pub span: Span,
    pub from: Dim,
    pub to: Dim,
    pub reason: String,
}

/// Names visible to an expression.
#[derive(Default, Clone)]
pub struct Scope {
    /// Bare names.
    pub locals: HashMap<String, Val>,
    /// `prefix.name`: geometry, leg, stages, state.
    pub groups: HashMap<String, HashMap<String, Val>>,
    /// Atmosphere names, for `name.quantity(h)` calls.
    pub atmospheres: HashMap<String, usize>,
    /// What the bare names are, for messages ("model input", "geometry parameter").
    pub what: &'static str,
    /// Names (and dotted heads) whose definition failed with an error already reported:
    /// their uses fail silently instead of piling follow-on errors onto the real one.
    pub poisoned: std::collections::HashSet<String>,
    /// Names computed later in the same list (a geometry's later parameters), so that
    /// using one too early says where it is instead of only "unknown".
    pub below: HashMap<String, Span>,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum MemoKey {
    Un(Un, u32),
    Bin(Bin, u32, u32),
    Select(u32, u32, u32),
    Atmo(u16, u16, u32),
}

/// Register code under construction.
pub struct Builder {
    pub init: Vec<f64>,
    pub var_of: Vec<Var>,
    pub names: Vec<String>,
    pub code: [Vec<Op>; 3],
    consts: HashMap<u64, u32>,
    /// Value numbering: an op already emitted on the same operands is reused (expressions
    /// are pure, and every operand is read-only while a code section runs).
    memo: HashMap<MemoKey, u32>,
    pub diags: Vec<Diagnostic>,
    pub departures: Vec<Departure>,
    pub atmospheres: Vec<Atmosphere>,
    /// The expression each op of `code` was emitted for, so a run can say which one first
    /// made a value non-finite.
    pub spans: [Vec<Option<Span>>; 3],
    /// The expression being compiled.
    at: Option<Span>,
    /// Where each non-finite constant (by its bits) was folded from finite operands.
    nonfinite_at: HashMap<u64, Span>,
    /// Constant slots holding a non-finite value, with the expression that made it.
    pub nonfinite_consts: Vec<(u32, Span)>,
    /// The user functions a call may name: the world's, and those of the model being inlined.
    pub functions: HashMap<String, Arc<ast::Function>>,
    /// The tables a path `NAME.column` may read: the world's, and those of the model being
    /// inlined; and every model's own, to add while it is inlined.
    pub data: HashMap<String, Arc<crate::table::DataTable>>,
    pub model_data: Arc<HashMap<String, HashMap<String, Arc<crate::table::DataTable>>>>,
    /// The world's functions and tables alone: what a model inlined inside another sees
    /// besides its own (models are scoped lexically, not by where they are used).
    pub world_functions: Arc<HashMap<String, Arc<ast::Function>>>,
    pub world_data: Arc<HashMap<String, Arc<crate::table::DataTable>>>,
    /// Every loaded model, for stages inside models, and the ids of the models being
    /// inlined, innermost last (a model that uses itself is an error).
    pub models: Arc<HashMap<String, Arc<ast::Model>>>,
    pub(super) inlining: Vec<String>,
    /// Module ids a `use` named that failed to load (already reported).
    pub failed_uses: Arc<std::collections::HashSet<String>>,
    /// The functions being inlined, innermost last: a call of one of them is a recursion.
    pub(super) calls: Vec<String>,
    /// Calls inlined so far into this builder's code.
    pub(super) inlined: usize,
    /// The spans in `departures`, each recorded once.
    departure_spans: std::collections::HashSet<Span>,
    /// Every solve and interpolation compiled so far (`Op::Solve` and `Op::Interp` index
    /// these), and the bodies of the solves being compiled, innermost last.
    pub tables: vm::Tables,
    pub(super) frames: Vec<Frame>,
    /// The elements of every array value (`Operand::Array` indexes this).
    pub(super) arrays: Vec<Vec<Val>>,
    /// Where each solve and interpolation that runs (was not folded) is, for run-time
    /// failures.
    pub fault_sites: Vec<super::fault::FaultSite>,
    /// Stages inside models inlined so far into this builder's code (capped, E0457: a model
    /// that uses another twice, many levels deep, grows exponentially).
    pub(super) stages_inlined: usize,
    /// Tables that failed to load (already reported): reading their columns is silent,
    /// rather than a false "unknown name".
    pub failed_tables: Arc<std::collections::HashSet<String>>,
    /// Whether an expression read a column of such a table: its failure is reported, so
    /// a value missing because of it is not an internal error.
    pub read_failed_table: bool,
    /// Tables read where a table input is bound by path, by naming file and path.
    pub bound_tables: Arc<HashMap<(crate::diag::FileId, String), crate::loader::BoundTable>>,
    /// The tables and families that table values (`Ty::Table`, `Ty::Family`) index.
    pub(super) table_refs: Vec<Arc<crate::table::DataTable>>,
    /// Solves compiled so far, by what they compute from (`solve::solve_key`), with the
    /// fault sites each one made (its own and those nested in its equation).
    pub(super) solve_memo: HashMap<String, (Val, std::ops::Range<usize>)>,
    /// Fault sites of earlier solves that a shared solve used again, in order: the model
    /// being inlined adds its stage to them as to its own sites.
    pub(super) reused_sites: Vec<usize>,
    /// The stages whose models are being inlined, innermost last (`model` used at `span`),
    /// for failures found while checking (a constant solve).
    pub(super) used_at: Vec<(String, Span)>,
    /// The names of the stages being inlined, outermost first: a model's requirement is
    /// named by them (`rotor.tip_mach`).
    pub(super) stage_path: Vec<String>,
    /// The requirements of the models inlined so far, named by their stages, in the order
    /// they were inlined: the program that inlines them watches them as its own.
    pub model_requires: Vec<super::require::Requirement>,
    pub(super) family_refs: Vec<Arc<crate::table::TableFamily>>,
    /// Where defined names and their types are written down for editors (`check::query`);
    /// None (nothing recorded) everywhere else.
    pub record: Option<super::query::Recorder>,
}

impl Default for Builder {
    fn default() -> Self {
        Builder::new(Vec::new())
    }
}

impl Builder {
    pub fn new(atmospheres: Vec<Atmosphere>) -> Builder {
        Builder {
            init: Vec::new(),
            var_of: Vec::new(),
            names: Vec::new(),
            code: [Vec::new(), Vec::new(), Vec::new()],
            consts: HashMap::new(),
            memo: HashMap::new(),
            diags: Vec::new(),
            departures: Vec::new(),
            atmospheres,
            spans: [Vec::new(), Vec::new(), Vec::new()],
            at: None,
            nonfinite_at: HashMap::new(),
            nonfinite_consts: Vec::new(),
            functions: HashMap::new(),
            data: HashMap::new(),
            model_data: Arc::new(HashMap::new()),
            world_functions: Arc::new(HashMap::new()),
            world_data: Arc::new(HashMap::new()),
            models: Arc::new(HashMap::new()),
            inlining: Vec::new(),
            bound_tables: Arc::new(HashMap::new()),
            table_refs: Vec::new(),
            solve_memo: HashMap::new(),
            reused_sites: Vec::new(),
            used_at: Vec::new(),
            stage_path: Vec::new(),
            model_requires: Vec::new(),
            family_refs: Vec::new(),
            failed_uses: Arc::new(std::collections::HashSet::new()),
            calls: Vec::new(),
            inlined: 0,
            departure_spans: std::collections::HashSet::new(),
            tables: vm::Tables::default(),
            frames: Vec::new(),
            arrays: Vec::new(),
            fault_sites: Vec::new(),
            stages_inlined: 0,
            failed_tables: Arc::new(std::collections::HashSet::new()),
            read_failed_table: false,
            record: None,
        }
    }

    /// The tables every code list of this builder's program shares, solve bodies fused.
    pub fn code_tables(&self) -> Arc<vm::Tables> {
        let mut out = self.tables.clone();
        for sv in &mut out.solves {
            sv.fuse_body(&self.tables);
        }
        Arc::new(out)
    }

    /// A slot set from outside (leg quantities, states, swept parameters).
    pub fn input_slot(&mut self, name: &str, var: Var) -> u32 {
        self.init.push(f64::NAN);
        self.var_of.push(var);
        self.names.push(name.to_string());
        (self.init.len() - 1) as u32
    }

    pub(super) fn temp(&mut self, var: Var) -> u32 {
        self.input_slot("", var)
    }

    pub fn const_slot(&mut self, v: f64) -> u32 {
        let key = v.to_bits();
        if let Some(&s) = self.consts.get(&key) {
            return s;
        }
        self.init.push(v);
        self.var_of.push(Var::Const);
        self.names.push(format!("{v:?}"));
        let s = (self.init.len() - 1) as u32;
        self.consts.insert(key, s);
        if let Some(&at) = self.nonfinite_at.get(&key) {
            self.nonfinite_consts.push((s, at));
        }
        s
    }

    /// A folded constant; a non-finite one from finite operands remembers where it was made.
    fn folded(&mut self, ty: Ty, v: f64, operands: &[f64]) -> Val {
        if !v.is_finite() && operands.iter().all(|x| x.is_finite()) {
            if let Some(at) = self.at {
                self.nonfinite_at.entry(v.to_bits()).or_insert(at);
            }
        }
        Val::constant(ty, v)
    }

    /// The slot holding `v` (materialising constants).
    pub fn slot(&mut self, v: Val) -> u32 {
        match v.op {
            Operand::Slot(s) => s,
            Operand::Const(c) => self.const_slot(c),
            Operand::Array(_) => {
                let mut d = Diagnostic::error("E0361", format!("an array ({}) where one number is needed", v.ty.show()))
                    .hint("reduce it (`sum(a)`, `max(a)`, `mean(a)`, `trapz(y, x)`) or take one element (`a[0]`)");
                if let Some(at) = self.at {
                    d = d.at(at);
                }
                self.error(d);
                self.const_slot(f64::NAN)
            }
        }
    }

    /// Names a slot for disassembly (the first name wins).
    pub fn name_slot(&mut self, v: Val, name: &str) {
        if let Operand::Slot(s) = v.op {
            if self.names[s as usize].is_empty() {
                self.names[s as usize] = name.to_string();
            }
        }
    }

    pub(super) fn emit(&mut self, var: Var, op: Op) {
        let list = match var {
            Var::Const => unreachable!("constants fold; they emit no op"),
            Var::Design => 0,
            Var::Leg => 1,
            Var::Step => 2,
            Var::Inner(k) => {
                self.frames[k as usize - 1].ops.push(op);
                return;
            }
        };
        self.code[list].push(op);
        self.spans[list].push(self.at);
    }

    /// The slot of an equal op emitted before, or a new one from `make`.
    fn memoised(&mut self, key: MemoKey, var: Var, make: impl FnOnce(u32) -> Op) -> u32 {
        if let Some(&d) = self.memo.get(&key) {
            return d;
        }
        let d = self.temp(var);
        self.emit(var, make(d));
        self.memo.insert(key, d);
        d
    }

    pub fn un(&mut self, f: Un, a: Val, ty: Ty) -> Val {
        if let Operand::Const(x) = a.op {
            return self.folded(ty, vm::un(f, x), &[x]);
        }
        let sa = self.slot(a);
        let d = self.memoised(MemoKey::Un(f, sa), a.var, |d| Op::Un(f, d, sa));
        Val { ty, var: a.var, op: Operand::Slot(d) }
    }

    pub fn bin(&mut self, f: Bin, a: Val, b: Val, ty: Ty) -> Val {
        if let (Operand::Const(x), Operand::Const(y)) = (a.op, b.op) {
            return self.folded(ty, vm::bin(f, x, y), &[x, y]);
        }
        let var = a.var.max(b.var);
        let (sa, sb) = (self.slot(a), self.slot(b));
        // `x^2` runs as `x*x` (the VM's definition of a square), without the call.
        let d = if f == Bin::Pow && b.const_value() == Some(2.0) {
            self.memoised(MemoKey::Bin(Bin::Mul, sa, sa), var, |d| Op::Mul(d, sa, sa))
        } else {
            self.memoised(MemoKey::Bin(f, sa, sb), var, |d| Op::bin(f, d, sa, sb))
        };
        Val { ty, var, op: Operand::Slot(d) }
    }

    pub(super) fn select(&mut self, c: Val, t: Val, e: Val, ty: Ty) -> Val {
        if let Some(cv) = c.const_value() {
            let chosen = if cv != 0.0 { t } else { e };
            return Val { ty, ..chosen };
        }
        let var = c.var.max(t.var).max(e.var);
        let (sc, st, se) = (self.slot(c), self.slot(t), self.slot(e));
        let d = self.memoised(MemoKey::Select(sc, st, se), var, |d| Op::Select(d, sc, st, se));
        Val { ty, var, op: Operand::Slot(d) }
    }

    fn atmo(&mut self, atm: usize, q: usize, h: Val) -> Val {
        let ty = Ty::Num(atmosphere::quantity_dim(q));
        if let Some(hv) = h.const_value() {
            let v = self.atmospheres[atm].eval(q, hv);
            return self.folded(ty, v, &[hv]);
        }
        let sh = self.slot(h);
        let d = self.memoised(MemoKey::Atmo(atm as u16, q as u16, sh), h.var, |d| Op::Atmo(d, atm as u16, q as u16, sh));
        Val { ty, var: h.var, op: Operand::Slot(d) }
    }

    pub fn error(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    // ------------------------------------------------------------ units

    pub fn unit(&mut self, u: &UnitExpr) -> Option<Unit> {
        // `int`: a dimensionless whole number (checked where a value is bound to it).
        if is_int(u) {
            return Some(Unit::one());
        }
        match unit_value(u) {
            Ok(v) => Some(v),
            Err(d) => {
                self.error(d);
                None
            }
        }
    }

    // ------------------------------------------------------------ expressions

    /// Checks and compiles `e`. `None` when an error was reported (already in `diags`).
    pub fn expr(&mut self, e: &Expr, scope: &Scope) -> Option<Val> {
        let outer = self.at.replace(e.span);
        let v = self.expr_here(e, scope);
        self.at = outer;
        v
    }

    fn expr_here(&mut self, e: &Expr, scope: &Scope) -> Option<Val> {
        match &e.kind {
            ExprKind::Number { value, unit, .. } => {
                let Some(u) = unit else {
                    return Some(Val::constant(if *value == 0.0 { Ty::Zero } else { Ty::Num(Dim::NONE) }, *value));
                };
                let un = self.unit(u)?;
                Some(Val::constant(Ty::Num(un.dim), value * un.scale + un.offset))
            }
            ExprKind::Bool(b) => Some(Val::constant(Ty::Bool, if *b { 1.0 } else { 0.0 })),
            ExprKind::Text(t) => self.text_value(t),
            ExprKind::Path(parts) => self.lookup(parts, scope, e.span),
            ExprKind::Call { callee, args } => self.call(callee, args, scope, e.span),
            ExprKind::Unary(op, a) => {
                // `-5 degC` is the temperature -5 degC, not -(278.15 K): the sign belongs to
                // the number before the offset is added.
                if let (UnOp::Neg, ExprKind::Number { value, unit: Some(u), .. }) = (op, &a.kind) {
                    let un = self.unit(u)?;
                    if un.offset != 0.0 {
                        return Some(Val::constant(Ty::Num(un.dim), -value * un.scale + un.offset));
                    }
                }
                let v = self.expr(a, scope)?;
                if v.ty.array_len().is_some() {
                    return self.map1(v, e.span, |b, x| b.unary_val(*op, x, e.span, a.span));
                }
                self.unary_val(*op, v, e.span, a.span)
            }
            ExprKind::Array(items) => self.array_literal(items, scope, e.span),
            ExprKind::Index(a, i) => self.index(a, i, scope),
            ExprKind::Binary(op, a, b) => self.binary(*op, a, b, scope, e.span),
            ExprKind::If(c, t, f) => self.if_expr(c, t, f, scope),
            ExprKind::Solve(s) => self.solve(s, scope, e.span),
            ExprKind::Departure { expr, unit, reason } => {
                let v = self.expr(expr, scope)?;
                if v.ty.array_len().is_some() {
                    return self.map1(v, e.span, |b, x| b.departure(x, expr, unit, reason, e.span));
                }
                self.departure(v, expr, unit, reason, e.span)
            }
        }
    }

    fn unary_val(&mut self, op: UnOp, v: Val, span: Span, arg: Span) -> Option<Val> {
        match op {
            UnOp::Neg => {
                if v.ty == Ty::Bool {
                    self.error(mismatch("E0301", "`-` needs a number", span, &v.ty, None));
                    return None;
                }
                Some(self.un(Un::Neg, v, v.ty))
            }
            UnOp::Not => {
                if v.ty != Ty::Bool {
                    self.error(mismatch("E0302", "`not` needs a condition (bool)", arg, &v.ty, None));
                    return None;
                }
                Some(self.un(Un::Not, v, Ty::Bool))
            }
        }
    }

    fn if_expr(&mut self, c: &Expr, t: &Expr, f: &Expr, scope: &Scope) -> Option<Val> {
        let cv = self.expr(c, scope);
        let tv = self.expr(t, scope);
        let fv = self.expr(f, scope);
        let (cv, tv, fv) = (cv?, tv?, fv?);
        if cv.ty.array_len().is_some() {
            self.error(super::array::condition_on_array(c.span, &cv.ty));
            return None;
        }
        if tv.ty.array_len().is_some() || fv.ty.array_len().is_some() {
            return self.map2(tv, fv, t.span.to(f.span), |b, x, y| b.if_val(cv, x, y, c, t, f));
        }
        self.if_val(cv, tv, fv, c, t, f)
    }

    fn if_val(&mut self, cv: Val, tv: Val, fv: Val, c: &Expr, t: &Expr, f: &Expr) -> Option<Val> {
        if cv.ty != Ty::Bool {
            self.error(mismatch("E0303", "the condition of `if` must be a comparison or bool", c.span, &cv.ty, None));
            return None;
        }
        let ty = match unify(&tv.ty, &fv.ty) {
            Some(t) => t,
            None => {
                self.error(
                    Diagnostic::error("E0304", "the branches of `if` have different dimensions")
                        .at(t.span)
                        .label(format!("this is {}", tv.ty.show()))
                        .note(f.span, format!("this is {}", fv.ty.show()))
                        .hint("both branches must have the same unit dimension"),
                );
                return None;
            }
        };
        Some(self.select(cv, tv, fv, ty))
    }

    fn departure(&mut self, v: Val, expr: &Expr, unit: &UnitExpr, reason: &ast::Str, span: Span) -> Option<Val> {
        let u = self.unit(unit)?;
        if v.ty == Ty::Bool {
            self.error(mismatch(
                "E0308",
                "a condition cannot be departed to a quantity",
                expr.span,
                &v.ty,
                Some("departures relabel the dimension of a number"),
            ));
            return None;
        }
        if u.scale != 1.0 || u.offset != 0.0 {
            let why = if u.offset != 0.0 { "this unit has an offset".to_string() } else { format!("this unit has scale {}", u.scale) };
            self.error(
                Diagnostic::error("E0305", "a departure must name a coherent SI unit")
                    .at(unit.span)
                    .label(why)
                    .hint("departures relabel a dimension without converting the value: use m, kg, s, N, W, J, 1, ..."),
            );
            return None;
        }
        let from = v.ty.dim().unwrap_or(Dim::NONE);
        if from == u.dim {
            self.error(
                Diagnostic::error("E0306", "this departure changes nothing")
                    .at(span)
                    .label(format!("the expression already is {}", u.dim))
                    .hint("remove `as ... because ...`: departures are for real dimension mismatches only"),
            );
        }
        if reason.value.trim().is_empty() {
            self.error(
                Diagnostic::error("E0307", "a departure needs a reason")
                    .at(reason.span)
                    .hint("say why the printed formula mixes dimensions"),
            );
        }
        if self.departure_spans.insert(span) {
            self.departures.push(Departure { span, from, to: u.dim, reason: reason.value.clone() });
        }
        Some(Val { ty: Ty::Num(u.dim), ..v })
    }

    fn lookup(&mut self, parts: &[Ident], scope: &Scope, span: Span) -> Option<Val> {
        let first = &parts[0];
        if scope.poisoned.contains(&first.name)
            || (parts.len() == 2 && scope.poisoned.contains(&format!("{}.{}", first.name, parts[1].name)))
        {
            return None;
        }
        if parts.len() == 1 {
            if let Some(v) = scope.locals.get(&first.name) {
                return Some(*v);
            }
            if let Some(&(_, value, [m, kg, s], _)) = CONSTANTS.iter().find(|c| c.0 == first.name) {
                return Some(Val::constant(Ty::Num(crate::check::mission::dim3([m, kg, s])), value));
            }
            // A declared table named whole, as the binding of a table input.
            if let Some(t) = self.data.get(&first.name).cloned() {
                return Some(self.table_value(t));
            }
            let mut d = Diagnostic::error("E0310", format!("unknown name `{}`", first.name)).at(span).label("not defined here");
            let cands: Vec<&String> = scope.locals.keys().collect();
            if let Some(&later) = scope.below.get(&first.name) {
                d = d.note(later, "defined here, but computed later").hint(
                    "parameters are computed in order and can use only those above them; in a geometry that `extends` \
                     another, an override keeps the place of the parameter it replaces and new parameters come after \
                     the inherited ones",
                );
            } else if let Some(s) = closest(&first.name, cands.into_iter()) {
                d = d.hint(format!("did you mean `{s}`?"));
            } else if units::lookup_unit(&first.name).is_some() {
                d = d.hint(format!("`{}` is a unit: units follow a number, as in `1 {}`", first.name, first.name));
            } else if !scope.groups.is_empty() {
                let mut g: Vec<&String> = scope.groups.keys().collect();
                g.sort();
                d = d.hint(format!(
                    "{} names: {}; qualified names: {}",
                    scope.what,
                    sorted_keys(&scope.locals),
                    g.iter().map(|s| format!("{s}.*")).collect::<Vec<_>>().join(", ")
                ));
            }
            self.error(d);
            return None;
        }
        if parts.len() == 2 {
            if let Some(Ty::Table(t)) = scope.locals.get(&first.name).map(|v| v.ty) {
                return self.column_of(t, &first.name, &parts[1]);
            }
            if let Some(g) = scope.groups.get(&first.name) {
                if let Some(v) = g.get(&parts[1].name) {
                    return Some(*v);
                }
                let mut d =
                    Diagnostic::error("E0311", format!("`{}` has no `{}`", first.name, parts[1].name)).at(parts[1].span).label("not found");
                let names = crate::check::mission::group_names(&first.name, g.keys());
                d = match closest(&parts[1].name, names.iter()) {
                    Some(s) => d.hint(format!("did you mean `{}.{s}`?", first.name)),
                    None => d.hint(format!("`{}` has: {}", first.name, names.join(", "))),
                };
                self.error(d);
                return None;
            }
        }
        if parts.len() == 2 {
            if let Some(t) = self.data.get(&first.name).cloned() {
                return self.table_column(&t, &first.name, &parts[1]);
            }
            if self.failed_tables.contains(&first.name) {
                self.read_failed_table = true;
                return None;
            }
        }
        let mut d = Diagnostic::error("E0312", format!("unknown name `{}`", ast::path_name(parts))).at(span);
        let mut g: Vec<&String> = scope.groups.keys().collect();
        g.sort();
        if !g.is_empty() {
            d = d.hint(format!("qualified names start with one of: {}", g.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")));
        }
        self.error(d);
        None
    }

    fn binary(&mut self, op: BinOp, a: &Expr, b: &Expr, scope: &Scope, span: Span) -> Option<Val> {
        let av = self.expr(a, scope);
        let bv = self.expr(b, scope);
        let (av, bv) = (av?, bv?);
        if av.ty.array_len().is_some() || bv.ty.array_len().is_some() {
            return self.map2(av, bv, span, |me, x, y| me.binary_val(op, x, y, a, b, span));
        }
        self.binary_val(op, av, bv, a, b, span)
    }

    fn binary_val(&mut self, op: BinOp, av: Val, bv: Val, a: &Expr, b: &Expr, span: Span) -> Option<Val> {
        use BinOp::*;
        match op {
            And | Or => {
                for (v, x) in [(&av, a), (&bv, b)] {
                    if v.ty != Ty::Bool {
                        self.error(mismatch("E0313", &format!("`{}` needs conditions on both sides", op.symbol()), x.span, &v.ty, None));
                        return None;
                    }
                }
                Some(self.bin(if op == And { Bin::And } else { Bin::Or }, av, bv, Ty::Bool))
            }
            Add | Sub | Lt | Le | Gt | Ge | Eq | Ne => {
                if av.ty == Ty::Bool || bv.ty == Ty::Bool {
                    if matches!(op, Eq | Ne) && av.ty == bv.ty {
                        return Some(self.bin(if op == Eq { Bin::Eq } else { Bin::Ne }, av, bv, Ty::Bool));
                    }
                    let (bad, sp) = if av.ty == Ty::Bool { (av, a.span) } else { (bv, b.span) };
                    self.error(mismatch("E0314", &format!("`{}` needs numbers", op.symbol()), sp, &bad.ty, None));
                    return None;
                }
                let Some(ty) = unify(&av.ty, &bv.ty) else {
                    self.error(
                        Diagnostic::error("E0315", format!("dimension mismatch: `{}` of {} and {}", op.symbol(), av.ty.show(), bv.ty.show()))
                            .at(span)
                            .label(format!("left is {}, right is {}", av.ty.show(), bv.ty.show()))
                            .note(a.span, format!("left: {}", av.ty.show()))
                            .note(b.span, format!("right: {}", bv.ty.show()))
                            .hint("both sides must have the same dimension; if the printed formula really mixes them, write `(...) as UNIT because \"reason\"`"),
                    );
                    return None;
                };
                let f = match op {
                    Add => Bin::Add,
                    Sub => Bin::Sub,
                    Lt => Bin::Lt,
                    Le => Bin::Le,
                    Gt => Bin::Gt,
                    Ge => Bin::Ge,
                    Eq => Bin::Eq,
                    _ => Bin::Ne,
                };
                let out = if matches!(op, Add | Sub) { ty } else { Ty::Bool };
                Some(self.bin(f, av, bv, out))
            }
            Mul | Div => {
                let (Some(da), Some(db)) = (av.ty.dim(), bv.ty.dim()) else {
                    let (bad, sp) = if av.ty == Ty::Bool { (av, a.span) } else { (bv, b.span) };
                    self.error(mismatch("E0314", &format!("`{}` needs numbers", op.symbol()), sp, &bad.ty, None));
                    return None;
                };
                let d = if op == Mul { da.mul(&db) } else { da.div(&db) };
                let Some(d) = d else {
                    self.error(exponent_overflow(span));
                    return None;
                };
                Some(self.bin(if op == Mul { Bin::Mul } else { Bin::Div }, av, bv, Ty::Num(d)))
            }
            Pow => {
                let Some(da) = av.ty.dim() else {
                    self.error(mismatch("E0314", "`^` needs a number", a.span, &av.ty, None));
                    return None;
                };
                match bv.ty.dim() {
                    Some(d) if d.is_none() => {}
                    _ => {
                        self.error(mismatch(
                            "E0317",
                            "an exponent must be dimensionless",
                            b.span,
                            &bv.ty,
                            Some("write the exponent as a plain number"),
                        ));
                        return None;
                    }
                }
                let ty = if da.is_none() {
                    Ty::Num(Dim::NONE)
                } else {
                    let Some(ev) = bv.const_value() else {
                        self.error(
                            Diagnostic::error("E0318", format!("the exponent of a dimensioned base ({da}) must be a constant"))
                                .at(b.span)
                                .label(format!("this is {}", bv.var.name()))
                                .hint("the dimension of x^y depends on y, so y must be known when the model is checked"),
                        );
                        return None;
                    };
                    let Some(r) = Ratio::from_f64(ev) else {
                        self.error(
                            Diagnostic::error("E0319", format!("exponent {ev} of a dimensioned base is not a simple fraction"))
                                .at(b.span)
                                .label(format!("the base is {da}"))
                                .hint("raise a ratio to the power instead, so the unit stays exact: Peukert's `I^1.05` is `(I / 1 A)^1.05`, a plain number, times the unit it should have"),
                        );
                        return None;
                    };
                    match da.pow(r) {
                        Some(d) => Ty::Num(d),
                        None => {
                            self.error(exponent_overflow(span));
                            return None;
                        }
                    }
                };
                Some(self.bin(Bin::Pow, av, bv, ty))
            }
        }
    }

    fn call(&mut self, callee: &[Ident], args: &[Expr], scope: &Scope, span: Span) -> Option<Val> {
        // `atmosphere.quantity(h)`
        if callee.len() == 2 {
            if let Some(&atm) = scope.atmospheres.get(&callee[0].name) {
                let Some(q) = atmosphere::quantity_index(&callee[1].name) else {
                    let names: Vec<&str> = atmosphere::QUANTITIES.iter().map(|q| q.0).collect();
                    self.error(
                        Diagnostic::error("E0320", format!("atmosphere `{}` has no quantity `{}`", callee[0].name, callee[1].name))
                            .at(callee[1].span)
                            .hint(format!("quantities: {}", names.join(", "))),
                    );
                    return None;
                };
                if args.len() != 1 {
                    self.error(arity(span, &format!("{}.{}", callee[0].name, callee[1].name), "1 (the altitude)", args.len()));
                    return None;
                }
                let h = self.expr(&args[0], scope)?;
                if h.ty.dim() != Some(Dim::base(0)) {
                    self.error(mismatch(
                        "E0321",
                        "an atmosphere is evaluated at an altitude (a length)",
                        args[0].span,
                        &h.ty,
                        Some("write the altitude with a length unit, e.g. `76.2 m` or `250 ft`"),
                    ));
                    return None;
                }
                if !self.atmospheres[atm].has(q) {
                    self.error(
                        Diagnostic::error(
                            "E0322",
                            format!("atmosphere `{}` has no column for `{}`", callee[0].name, atmosphere::QUANTITIES[q].0),
                        )
                        .at(span),
                    );
                    return None;
                }
                return Some(self.atmo(atm, q, h));
            }
        }
        let name = ast::path_name(callee);
        if matches!(name.as_str(), "sind" | "cosd" | "tand") && !self.functions.contains_key(&name) {
            if let Some((at, unit)) = args.first().and_then(angle_literal) {
                self.error(
                    Diagnostic::error("E0328", format!("`{name}` takes a plain number of degrees, not an angle in `{unit}`"))
                        .at(at)
                        .label(format!("`{unit}` already converts to radians, so `{name}` would read it as degrees again"))
                        .hint(format!("write `{name}(30)` for 30 degrees, or `{}(30 deg)`", &name[..name.len() - 1])),
                );
                return None;
            }
        }
        if let [one] = callee {
            // A family input that failed to bind (reported) poisons its name.
            if scope.poisoned.contains(&one.name) {
                return None;
            }
            if let Some(Ty::Family(f)) = scope.locals.get(&one.name).map(|v| v.ty) {
                return self.family_call(f, &name, args, scope, span);
            }
        }
        if let Some(f) = self.functions.get(&name).cloned() {
            return self.call_function(&f, args, scope, span);
        }
        let vals: Vec<Option<Val>> = args.iter().map(|a| self.expr(a, scope)).collect();
        if super::array::is_array_function(&name, &vals) {
            let vals: Vec<Val> = vals.into_iter().collect::<Option<Vec<_>>>()?;
            return self.array_function(&name, &vals, args, span);
        }
        let Some(info) = builtin(&name) else {
            let all: Vec<String> = builtin_names().into_iter().map(str::to_string).collect();
            let mut d =
                Diagnostic::error("E0323", format!("unknown function `{name}`")).at(callee[0].span.to(callee[callee.len() - 1].span));
            d = match closest(&name, all.iter()) {
                Some(s) => d.hint(format!("did you mean `{s}`?")),
                None => d.hint(format!("functions: {}", all.join(", "))),
            };
            self.error(d);
            return None;
        };
        let vals: Vec<Val> = vals.into_iter().collect::<Option<Vec<_>>>()?;
        if vals.iter().any(|v| v.ty.array_len().is_some()) {
            return self.map_n(&vals, span, |me, xs| me.builtin_val(info, xs, args, span));
        }
        self.builtin_val(info, &vals, args, span)
    }

    fn builtin_val(&mut self, info: (&'static str, F), vals: &[Val], args: &[Expr], span: Span) -> Option<Val> {
        let (fname, kind) = (info.0, info.1);
        let want = match kind {
            F::Un(..) | F::IsNan => 1,
            F::Bin(..) => 2,
            F::Clamp => 3,
            F::MinMax(..) => usize::MAX,
        };
        if (want == usize::MAX && vals.len() < 2) || (want != usize::MAX && vals.len() != want) {
            self.error(arity(span, fname, &if want == usize::MAX { "2 or more".to_string() } else { want.to_string() }, vals.len()));
            return None;
        }
        for (v, a) in vals.iter().zip(args) {
            if v.ty == Ty::Bool && !matches!(kind, F::IsNan) {
                self.error(mismatch("E0324", &format!("`{fname}` needs numbers"), a.span, &v.ty, None));
                return None;
            }
        }
        let dim_of = |v: &Val| v.ty.dim().unwrap_or(Dim::NONE);
        match kind {
            F::Un(f, rule) => {
                let v = vals[0];
                let d = dim_of(&v);
                let ty = match rule {
                    DimRule::Same => v.ty,
                    DimRule::Root(n) => Ty::Num(d.pow(Ratio::new(1, n).unwrap()).unwrap_or(d)),
                    DimRule::Dimensionless => {
                        if !d.is_none() {
                            let hint = if matches!(fname, "sin" | "cos" | "tan") {
                                "angles are dimensionless: write `30 deg` or a plain number of radians"
                            } else {
                                "transcendental functions take plain numbers"
                            };
                            self.error(mismatch(
                                "E0325",
                                &format!("`{fname}` needs a dimensionless argument"),
                                args[0].span,
                                &v.ty,
                                Some(hint),
                            ));
                            return None;
                        }
                        Ty::Num(Dim::NONE)
                    }
                };
                Some(self.un(f, v, ty))
            }
            F::IsNan => Some(self.un(Un::IsNan, vals[0], Ty::Bool)),
            F::Bin(f, rule) => {
                let (a, b) = (vals[0], vals[1]);
                let Some(t) = unify(&a.ty, &b.ty) else {
                    self.error(
                        Diagnostic::error("E0326", format!("`{fname}` needs two arguments of the same dimension"))
                            .at(args[0].span)
                            .label(a.ty.show())
                            .note(args[1].span, b.ty.show()),
                    );
                    return None;
                };
                let ty = match rule {
                    DimRule::Dimensionless => Ty::Num(Dim::NONE),
                    _ => t,
                };
                Some(self.bin(f, a, b, ty))
            }
            F::MinMax(f) => {
                let mut acc = vals[0];
                for (i, v) in vals.iter().enumerate().skip(1) {
                    let Some(t) = unify(&acc.ty, &v.ty) else {
                        self.error(
                            Diagnostic::error("E0326", format!("`{fname}` needs arguments of one dimension"))
                                .at(args[0].span)
                                .label(vals[0].ty.show())
                                .note(args[i].span, v.ty.show()),
                        );
                        return None;
                    };
                    acc = self.bin(f, acc, *v, t);
                }
                Some(acc)
            }
            F::Clamp => {
                let (x, lo, hi) = (vals[0], vals[1], vals[2]);
                let Some(t) = unify(&x.ty, &lo.ty).and_then(|t| unify(&t, &hi.ty)) else {
                    self.error(Diagnostic::error("E0326", "`clamp(x, lo, hi)` needs arguments of one dimension").at(span));
                    return None;
                };
                let m = self.bin(Bin::Max, x, lo, t);
                Some(self.bin(Bin::Min, m, hi, t))
            }
        }
    }
}

/// Whether a declared type is `int` (a count: blades, rotors, cells).
pub fn is_int(u: &UnitExpr) -> bool {
    matches!(&u.kind, ast::UnitKind::Symbol(s) if s == "int")
}

impl Builder {
    /// `v` bound to a declaration of type `int`: a whole number, checked now when constant
    /// (E0366) and else at run time (E0486, a fault site whose status is `v != floor(v)`;
    /// the value is then NaN).
    pub fn whole(&mut self, v: Val, span: Span, name: &str) -> Option<Val> {
        if v.ty.array_len().is_some() {
            return self.map1(v, span, |b, x| b.whole(x, span, name));
        }
        let ty = Ty::Num(Dim::NONE);
        if let Some(c) = v.const_value() {
            if c.is_finite() && c.fract() == 0.0 {
                return Some(v);
            }
            self.error(
                Diagnostic::error("E0366", format!("`{name}` is an int, and this is {}", crate::numfmt::shortest(c)))
                    .at(span)
                    .hint("an int counts things (blades, rotors, cells): give a whole number"),
            );
            return None;
        }
        let f = self.un(Un::Floor, v, ty);
        let not_whole = self.bin(Bin::Ne, v, f, Ty::Bool);
        let (status, info) = (self.slot(not_whole), self.slot(v));
        self.fault_sites.push(super::fault::FaultSite::new(super::fault::FaultKind::Whole { span, name: name.to_string(), status, info }));
        // As a failed solve, the value is NaN from there on: never a silent number.
        let nan = Val::constant(v.ty, f64::NAN);
        Some(self.select(not_whole, nan, v, v.ty))
    }
}

/// The first number in `e` written with an angle unit (`30 deg`, `0.5 rad`), if any.
fn angle_literal(e: &Expr) -> Option<(Span, String)> {
    const ANGLES: [&str; 7] = ["rad", "mrad", "deg", "°", "rev", "turn", "arcmin"];
    let mut found = None;
    walk_units(e, &mut |u: &UnitExpr| {
        if found.is_none() {
            if let ast::UnitKind::Symbol(s) = &u.kind {
                if ANGLES.contains(&s.as_str()) {
                    found = Some((u.span, s.clone()));
                }
            }
        }
    });
    found
}

/// Every unit symbol written in a number literal of `e`.
fn walk_units(e: &Expr, f: &mut dyn FnMut(&UnitExpr)) {
    fn unit(u: &UnitExpr, f: &mut dyn FnMut(&UnitExpr)) {
        match &u.kind {
            ast::UnitKind::Pow(b, _) => unit(b, f),
            ast::UnitKind::Mul(a, b) | ast::UnitKind::Div(a, b) => {
                unit(a, f);
                unit(b, f);
            }
            _ => f(u),
        }
    }
    match &e.kind {
        ExprKind::Number { unit: Some(u), .. } => unit(u, f),
        ExprKind::Number { .. } | ExprKind::Bool(_) | ExprKind::Path(_) | ExprKind::Text(_) => {}
        ExprKind::Call { args, .. } | ExprKind::Array(args) => args.iter().for_each(|a| walk_units(a, f)),
        ExprKind::Unary(_, a) => walk_units(a, f),
        ExprKind::Binary(_, a, b) | ExprKind::Index(a, b) => {
            walk_units(a, f);
            walk_units(b, f);
        }
        ExprKind::If(a, b, c) => {
            walk_units(a, f);
            walk_units(b, f);
            walk_units(c, f);
        }
        // A departure or a solve states its own units: not looked into.
        ExprKind::Departure { .. } | ExprKind::Solve(_) => {}
    }
}

pub(super) fn unify(a: &Ty, b: &Ty) -> Option<Ty> {
    match (a, b) {
        (Ty::Zero, Ty::Zero) => Some(Ty::Zero),
        (Ty::Zero, t @ Ty::Num(_)) | (t @ Ty::Num(_), Ty::Zero) => Some(*t),
        (Ty::Num(x), Ty::Num(y)) if x == y => Some(Ty::Num(*x)),
        (Ty::Bool, Ty::Bool) => Some(Ty::Bool),
        _ => None,
    }
}

/// Whether a value of type `t` may be used where dimension `want` is declared.
/// E0332 when a plain `0` is declared in an offset unit: `state T: degC = 0` would start at
/// 0 K (-273.15 degC), since a declared unit checks the dimension and converts nothing.
pub fn plain_zero_in_offset_unit(b: &mut Builder, ty: &Ty, unit: &crate::units::Unit, value: Span, declared: Span) {
    if *ty == Ty::Zero && unit.offset != 0.0 {
        b.error(
            Diagnostic::error("E0332", "a plain `0` here is absolute zero, not zero degrees")
                .at(value)
                .note(declared, "declared in a unit with an offset")
                .hint("write the value with its unit, e.g. `0 degC`; a declared unit checks the dimension and converts nothing"),
        );
    }
}

pub fn fits(t: &Ty, want: &Dim) -> bool {
    match t {
        Ty::Zero => true,
        Ty::Num(d) => d == want,
        _ => false,
    }
}

pub fn show_ty(t: &Ty) -> String {
    t.show()
}

pub(super) fn mismatch(code: &'static str, msg: &str, span: Span, found: &Ty, hint: Option<&str>) -> Diagnostic {
    let d = Diagnostic::error(code, msg.to_string()).at(span).label(format!("this is {}", found.show()));
    match hint {
        Some(h) => d.hint(h.to_string()),
        None => d,
    }
}

pub(super) fn arity(span: Span, name: &str, want: &str, got: usize) -> Diagnostic {
    Diagnostic::error("E0327", format!("`{name}` takes {want} argument{}, found {got}", if want == "1" { "" } else { "s" })).at(span)
}

fn sorted_keys(m: &HashMap<String, Val>) -> String {
    let mut k: Vec<&str> = m.keys().map(|s| s.as_str()).collect();
    k.sort();
    if k.is_empty() {
        "(none)".into()
    } else {
        k.join(", ")
    }
}

pub fn closest<'a>(name: &str, cands: impl Iterator<Item = &'a String>) -> Option<String> {
    let limit = if name.chars().count() <= 3 { 1 } else { 2 };
    cands.map(|c| (units::edit_distance(name, c), c)).filter(|(d, _)| *d <= limit).min().map(|(_, c)| c.clone())
}

/// Named constants every expression may read unless a local definition hides them: (name,
/// value in SI, dimension as exponents of m, kg and s, meaning). Listed by `rdaa units`.
pub static CONSTANTS: &[(&str, f64, [i32; 3], &str)] = &[
    ("pi", std::f64::consts::PI, [0, 0, 0], "the ratio of a circle's circumference to its diameter"),
    ("π", std::f64::consts::PI, [0, 0, 0], "the same as pi"),
    ("g0", 9.80665, [1, 0, -2], "standard acceleration of gravity, 9.80665 m/s^2 (exact, CGPM 1901)"),
];

#[derive(Clone, Copy)]
enum DimRule {
    Same,
    Root(i64),
    Dimensionless,
}

#[derive(Clone, Copy)]
enum F {
    Un(Un, DimRule),
    Bin(Bin, DimRule),
    MinMax(Bin),
    Clamp,
    IsNan,
}

/// Built-in functions and the dimension rule of each (documented in GRAMMAR.md).
static BUILTINS: &[(&str, F)] = &[
    ("sqrt", F::Un(Un::Sqrt, DimRule::Root(2))),
    ("cbrt", F::Un(Un::Cbrt, DimRule::Root(3))),
    ("abs", F::Un(Un::Abs, DimRule::Same)),
    ("sign", F::Un(Un::Sign, DimRule::Dimensionless)),
    ("floor", F::Un(Un::Floor, DimRule::Dimensionless)),
    ("ceil", F::Un(Un::Ceil, DimRule::Dimensionless)),
    ("round", F::Un(Un::Round, DimRule::Dimensionless)),
    ("sin", F::Un(Un::Sin, DimRule::Dimensionless)),
    ("cos", F::Un(Un::Cos, DimRule::Dimensionless)),
    ("tan", F::Un(Un::Tan, DimRule::Dimensionless)),
    ("asin", F::Un(Un::Asin, DimRule::Dimensionless)),
    ("acos", F::Un(Un::Acos, DimRule::Dimensionless)),
    ("atan", F::Un(Un::Atan, DimRule::Dimensionless)),
    ("exp", F::Un(Un::Exp, DimRule::Dimensionless)),
    ("ln", F::Un(Un::Ln, DimRule::Dimensionless)),
    ("log10", F::Un(Un::Log10, DimRule::Dimensionless)),
    ("sind", F::Un(Un::Sind, DimRule::Dimensionless)),
    ("cosd", F::Un(Un::Cosd, DimRule::Dimensionless)),
    ("tand", F::Un(Un::Tand, DimRule::Dimensionless)),
    ("atand", F::Un(Un::Atand, DimRule::Dimensionless)),
    ("sinh", F::Un(Un::Sinh, DimRule::Dimensionless)),
    ("cosh", F::Un(Un::Cosh, DimRule::Dimensionless)),
    ("tanh", F::Un(Un::Tanh, DimRule::Dimensionless)),
    ("atan2", F::Bin(Bin::Atan2, DimRule::Dimensionless)),
    ("hypot", F::Bin(Bin::Hypot, DimRule::Same)),
    ("min", F::MinMax(Bin::Min)),
    ("max", F::MinMax(Bin::Max)),
    ("clamp", F::Clamp),
    ("isnan", F::IsNan),
];

fn builtin(name: &str) -> Option<(&'static str, F)> {
    BUILTINS.iter().find(|b| b.0 == name).map(|b| (b.0, b.1))
}

/// Whether `name` is a built-in function.
pub fn is_builtin(name: &str) -> bool {
    builtin(name).is_some()
}

pub fn builtin_names() -> Vec<&'static str> {
    BUILTINS.iter().map(|b| b.0).chain(super::array::ARRAY_FUNCTIONS.iter().map(|f| f.0)).collect()
}
