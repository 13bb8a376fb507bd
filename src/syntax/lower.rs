//! Pest pairs to the syntax tree: one function per grammar rule, binary operators folded with
//! explicit stacks, the tree's depth bounded.

use pest::iterators::Pair;

use super::ast::*;
use super::parse::{Rule, MAX_EXPR_DEPTH};

/// The longest array a declaration may name (and `linspace` may make): arrays are unrolled
/// into slots, so this bounds a program's size.
pub const MAX_ARRAY_LEN: u32 = 100_000;
use crate::diag::{shorten, Diagnostic, FileId, Span};
use crate::units::Ratio;

pub(super) struct Lower {
    file: FileId,
    pub(super) errors: Vec<Diagnostic>,
    /// Current recursion depth of `expr_d`; past the limit lowering stops descending.
    depth: usize,
}

type P<'a> = Pair<'a, Rule>;

impl Lower {
    pub(super) fn new(file: FileId) -> Lower {
        Lower { file, errors: Vec::new(), depth: 0 }
    }

    fn span(&self, p: &P) -> Span {
        let s = p.as_span();
        Span::new(self.file, s.start(), s.end())
    }
    /// Names are kept in NFC; the span still points at the text as written.
    fn ident(&self, p: P) -> Ident {
        Ident { name: super::nfc(p.as_str()).into_owned(), span: self.span(&p) }
    }
    fn string(&self, p: P) -> Str {
        let span = self.span(&p);
        let body = p.into_inner().next().map(|b| b.as_str().to_string()).unwrap_or_default();
        Str { value: body, span }
    }

    /// A level of a `vary` list: a number expression, or a path (a table input's level).
    fn level_item(&mut self, p: P) -> Expr {
        if p.as_rule() == Rule::string {
            let text = self.string(p);
            Expr { kind: ExprKind::Text(text.clone()), span: text.span }
        } else {
            self.expr(p)
        }
    }

    pub(super) fn item(&mut self, p: P) -> Option<Item> {
        let span = self.span(&p);
        let rule = p.as_rule();
        let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
        Some(match rule {
            Rule::use_item => Item::Use(self.ident(it.next()?)),
            Rule::function_item => Item::Function(self.function(it, span)?),
            Rule::table_item => Item::Table(self.table_decl(it, span)?),
            Rule::import_item => Item::Import(self.string(it.next()?)),
            Rule::model_item => {
                let id = self.ident(it.next()?);
                let mut title = None;
                let mut members = Vec::new();
                for m in it {
                    match m.as_rule() {
                        Rule::string => title = Some(self.string(m)),
                        _ => members.push(self.model_member(m)),
                    }
                }
                Item::Model(Model { id, title, members, span })
            }
            Rule::geometry_item => {
                let name = self.ident(it.next()?);
                let (mut title, mut extends, mut params) = (None, None, Vec::new());
                for m in it {
                    match m.as_rule() {
                        Rule::string => title = Some(self.string(m)),
                        Rule::extends_clause => extends = m.into_inner().find(|x| x.as_rule() == Rule::ident).map(|x| self.ident(x)),
                        _ => params.push(self.param(m)),
                    }
                }
                Item::Geometry(Geometry { name, title, extends, params, span })
            }
            Rule::mission_item => {
                let name = self.ident(it.next()?);
                let mut title = None;
                let mut start = None;
                let mut legs = Vec::new();
                let mut wind = None;
                for m in it {
                    match m.as_rule() {
                        Rule::string => title = Some(self.string(m)),
                        Rule::start_point => {
                            let pt = m.into_inner().find(|x| x.as_rule() == Rule::point)?;
                            start = Some(self.point(pt));
                        }
                        Rule::wind_clause => wind = Some(self.wind(m)),
                        _ => legs.push(self.leg(m)),
                    }
                }
                Item::Mission(Mission { name, title, start: start?, legs, span, wind })
            }
            Rule::atmosphere_item => {
                let name = self.ident(it.next()?);
                let src = it.next()?;
                let source = match src.as_rule() {
                    Rule::table_source => AtmosphereSource::Table(self.string(src.into_inner().find(|x| x.as_rule() == Rule::string)?)),
                    _ => AtmosphereSource::Isa1976,
                };
                Item::Atmosphere(Atmosphere { name, source, span })
            }
            Rule::pipeline_item => {
                let name = self.ident(it.next()?);
                let mut title = None;
                let mut members = Vec::new();
                for m in it {
                    match m.as_rule() {
                        Rule::string => title = Some(self.string(m)),
                        _ => members.push(self.pipeline_member(m)),
                    }
                }
                Item::Pipeline(Pipeline { name, title, members, span })
            }
            Rule::study_item => {
                let name = self.ident(it.next()?);
                let (mut title, mut step, mut runs, mut requires, mut rk4) = (None, None, Vec::new(), Vec::new(), false);
                for m in it {
                    match m.as_rule() {
                        Rule::string => title = Some(self.string(m)),
                        Rule::require_def => requires.push(self.require(m)),
                        Rule::integrator_def => {
                            rk4 = m.clone().into_inner().any(|x| x.as_rule() == Rule::rk4_kw);
                            let e = m.into_inner().find(|x| x.as_rule() == Rule::expr)?;
                            step = Some(self.expr(e));
                        }
                        _ => runs.push(self.run(m)),
                    }
                }
                Item::Study(Study { name, title, step, runs, span, requires, rk4 })
            }
            Rule::sweep_item => Item::Sweep(Box::new(self.sweep(it, span)?)),
            _ => return None,
        })
    }

    fn sweep<'a>(&mut self, mut it: impl Iterator<Item = P<'a>>, span: Span) -> Option<Sweep> {
        let name = self.ident(it.next()?);
        let mut sw = Sweep {
            rk4: false,
            name,
            title: None,
            step: None,
            pipeline: None,
            geometry: None,
            missions: Vec::new(),
            vary: Vec::new(),
            sample: Sample::Grid,
            records: Vec::new(),
            cost: None,
            constraints: Vec::new(),
            rank: None,
            span,
            requires: Vec::new(),
        };
        for m in it {
            let mspan = self.span(&m);
            match m.as_rule() {
                Rule::string => sw.title = Some(self.string(m)),
                Rule::integrator_def => {
                    sw.rk4 = m.clone().into_inner().any(|x| x.as_rule() == Rule::rk4_kw);
                    sw.step = m.into_inner().find(|x| x.as_rule() == Rule::expr).map(|e| self.expr(e));
                }
                Rule::sweep_run => {
                    let mut ids = m.into_inner().filter(|x| x.as_rule() == Rule::ident).map(|x| self.ident(x));
                    sw.pipeline = ids.next();
                    sw.geometry = ids.next();
                    sw.missions = ids.collect();
                }
                Rule::vary_def => {
                    let mut vi = m.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let name = self.ident(vi.next()?);
                    let lv = vi.next()?.into_inner().next()?;
                    let levels = if lv.as_rule() == Rule::list_levels {
                        Levels::List(lv.into_inner().map(|e| self.level_item(e)).collect())
                    } else {
                        Levels::Call(self.expr(lv))
                    };
                    let unit = vi.next().map(|u| self.unit_expr(u));
                    sw.vary.push(Vary { name, levels, unit, span: mspan });
                }
                Rule::sample_def => {
                    let inner = m.into_inner().find(|x| !is_kw(x.as_rule()));
                    sw.sample = match inner {
                        Some(r) if r.as_rule() == Rule::sample_random => {
                            let mut ri = r.into_inner();
                            let latin = ri.next().map(|k| k.as_rule() == Rule::latin_kw).unwrap_or(false);
                            let mut exprs = ri.filter(|x| x.as_rule() == Rule::expr).map(|e| self.expr(e));
                            let (n, seed) = (exprs.next()?, exprs.next()?);
                            if latin {
                                Sample::Latin { n, seed }
                            } else {
                                Sample::Random { n, seed }
                            }
                        }
                        _ => Sample::Grid,
                    };
                }
                Rule::record_def => {
                    let mut ri = m.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let name = self.ident(ri.next()?);
                    let value = self.expr(ri.next()?);
                    let unit = ri.next().map(|u| self.unit_expr(u));
                    sw.records.push(Record { name, value, unit });
                }
                Rule::cost_def => {
                    let mut ci = m.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let e = self.expr(ci.next()?);
                    let unit = ci.next().map(|u| self.unit_expr(u));
                    sw.cost = Some((e, unit));
                }
                Rule::constraint_def => {
                    let mut ci = m.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let n = self.ident(ci.next()?);
                    sw.constraints.push((n, self.expr(ci.next()?)));
                }
                Rule::require_def => sw.requires.push(self.require(m)),
                Rule::rank_def => sw.rank = m.into_inner().find(|x| x.as_rule() == Rule::expr).map(|e| self.expr(e)),
                _ => {}
            }
        }
        Some(sw)
    }

    fn function<'a>(&mut self, mut it: impl Iterator<Item = P<'a>>, span: Span) -> Option<Function> {
        let name = self.ident(it.next()?);
        let mut params = Vec::new();
        let mut ret = None;
        let mut body = None;
        for x in it {
            match x.as_rule() {
                Rule::fn_param => {
                    let mut pi = x.into_inner();
                    let n = self.ident(pi.next()?);
                    let mut u = self.unit_expr(pi.next()?);
                    u.shape = pi.next().map(|s| self.shape(s));
                    params.push((n, u));
                }
                Rule::unit_expr => ret = Some(self.unit_expr(x)),
                Rule::shape => {
                    let sh = self.shape(x);
                    if let Some(r) = ret.as_mut() {
                        r.shape = Some(sh);
                    }
                }
                _ => body = Some(self.expr(x)),
            }
        }
        Some(Function { name, params, ret: ret?, body: body?, span })
    }

    fn table_decl<'a>(&mut self, mut it: impl Iterator<Item = P<'a>>, span: Span) -> Option<TableDecl> {
        let name = self.ident(it.next()?);
        let path = self.string(it.next()?);
        Some(TableDecl { name, path, span })
    }

    /// `table { col: UNIT, ... } = "path"` or `tables { ... }` after `in NAME:`.
    fn table_input(&mut self, name: Ident, p: P, span: Span) -> TableInput {
        let mut family = false;
        let (mut columns, mut default) = (Vec::new(), None);
        for x in p.into_inner() {
            match x.as_rule() {
                Rule::tables_kw => family = true,
                Rule::column_decl => {
                    let mut c = x.into_inner();
                    let col = self.ident(c.next().unwrap());
                    let unit = self.unit_expr(c.next().unwrap());
                    // `text`: a column of names, which has no unit.
                    let unit = match &unit.kind {
                        UnitKind::Symbol(s) if s == "text" => None,
                        _ => Some(unit),
                    };
                    columns.push((col, unit));
                }
                Rule::string => default = Some(self.string(x)),
                _ => {}
            }
        }
        TableInput { name, family, columns, default, span }
    }

    /// A stage's module and bindings (after its name).
    fn stage_parts<'a>(&mut self, it: impl Iterator<Item = P<'a>>) -> (Ident, Vec<(Ident, Expr)>, Option<StageGroup>) {
        let mut it = it.peekable();
        let mut group = None;
        if it.peek().is_some_and(|x| x.as_rule() == Rule::stage_count) {
            let c = it.next().unwrap();
            let span = self.span(&c);
            let digits = c.into_inner().find(|x| x.as_rule() == Rule::count_digits).map(|d| d.as_str().to_string()).unwrap_or_default();
            let count = match digits.parse::<u32>() {
                Ok(n) if (1..=10_000).contains(&n) => n,
                _ => {
                    self.errors.push(
                        Diagnostic::error("E0106", format!("a stage's count `{}` is not a whole number from 1 to 10000", shorten(&digits)))
                            .at(span),
                    );
                    1
                }
            };
            group = Some(StageGroup { count, span, marks: Vec::new() });
        }
        let module = self.ident(it.next().unwrap());
        let mut marks = Vec::new();
        let bindings = it
            .map(|b| {
                let mut bi = b.into_inner().peekable();
                let mark = if bi.peek().is_some_and(|x| x.as_rule() == Rule::binding_mark) {
                    let m = bi.next().unwrap();
                    let span = self.span(&m);
                    let kind = if m.into_inner().next().is_some_and(|k| k.as_rule() == Rule::share_kw) { Mark::Share } else { Mark::Each };
                    Some((kind, span))
                } else {
                    None
                };
                marks.push(mark);
                let n = self.ident(bi.next().unwrap());
                let value = bi.next().unwrap();
                let value = if value.as_rule() == Rule::string {
                    let text = self.string(value);
                    Expr { kind: ExprKind::Text(text.clone()), span: text.span }
                } else {
                    self.expr(value)
                };
                (n, value)
            })
            .collect();
        match group.as_mut() {
            Some(g) => g.marks = marks,
            None => {
                // Marks belong to stages of several copies only.
                if let Some((_, span)) = marks.into_iter().flatten().next() {
                    self.errors.push(
                        Diagnostic::error("E0106", "`each` and `share` mark the bindings of a stage of several copies")
                            .at(span)
                            .hint("write `stage rotors = 4 x MODULE { share thrust = W, each rho = ... }`, or drop the mark"),
                    );
                }
            }
        }
        (module, bindings, group)
    }

    fn model_member(&mut self, p: P) -> ModelMember {
        let rule = p.as_rule();
        if rule == Rule::require_def {
            return ModelMember::Require(self.require(p));
        }
        if rule == Rule::stage_decl {
            let span = self.span(&p);
            let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
            let name = self.ident(it.next().unwrap());
            let (module, bindings, group) = self.stage_parts(it);
            return ModelMember::Stage(Stage { name, module, bindings, span, group });
        }
        if rule == Rule::table_item {
            let span = self.span(&p);
            let it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
            return ModelMember::Table(self.table_decl(it, span).expect("the grammar gives a table its name and path"));
        }
        if rule == Rule::function_item {
            let span = self.span(&p);
            let it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
            if let Some(f) = self.function(it, span) {
                return ModelMember::Function(f);
            }
            unreachable!("the grammar gives a function its name, unit and body")
        }
        let span = self.span(&p);
        let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule())).peekable();
        let name = self.ident(it.next().unwrap());
        match rule {
            Rule::input_decl => {
                if it.peek().is_some_and(|x| x.as_rule() == Rule::table_type) {
                    return ModelMember::TableInput(self.table_input(name, it.next().unwrap(), span));
                }
                let mut unit = self.unit_expr(it.next().unwrap());
                let mut next = it.next();
                if let Some(s) = next.clone().filter(|s| s.as_rule() == Rule::shape) {
                    unit.shape = Some(self.shape(s));
                    next = it.next();
                }
                let default = next.map(|e| self.expr(e));
                ModelMember::Input { name, unit, default }
            }
            Rule::output_decl => {
                let mut unit = self.unit_expr(it.next().unwrap());
                unit.shape = it.next().map(|s| self.shape(s));
                ModelMember::Output { name, unit }
            }
            Rule::let_decl => {
                let (unit, value) = self.opt_unit_then_expr(it);
                ModelMember::Let { name, unit, value }
            }
            _ => ModelMember::Assign { name, value: self.expr(it.next().unwrap()) },
        }
    }

    fn opt_unit_then_expr<'a>(&mut self, mut it: impl Iterator<Item = P<'a>>) -> (Option<UnitExpr>, Expr) {
        let a = it.next().unwrap();
        if a.as_rule() == Rule::unit_expr {
            let mut u = self.unit_expr(a);
            let mut next = it.next().unwrap();
            if next.as_rule() == Rule::shape {
                u.shape = Some(self.shape(next));
                next = it.next().unwrap();
            }
            (Some(u), self.expr(next))
        } else {
            (None, self.expr(a))
        }
    }

    fn param(&mut self, p: P) -> Param {
        let mut it = p.into_inner();
        let name = self.ident(it.next().unwrap());
        let (unit, value) = self.opt_unit_then_expr(it);
        Param { name, unit, value }
    }

    fn point(&mut self, p: P) -> Point {
        let span = self.span(&p);
        Point { coords: p.into_inner().map(|e| self.expr(e)).collect(), span }
    }

    fn leg(&mut self, p: P) -> Leg {
        let span = self.span(&p);
        let inner = p.into_inner().next().unwrap();
        let hover = inner.as_rule() == Rule::hover_leg;
        let mut kind = LegKind::Hover;
        let mut leg = Leg {
            kind,
            label: None,
            to: None,
            duration: None,
            length: None,
            span,
            altitude: None,
            speed: None,
            until: None,
            within: None,
            wind: None,
        };
        for m in inner.into_inner() {
            match m.as_rule() {
                Rule::leg_kind => {
                    kind = match m.into_inner().next().unwrap().as_rule() {
                        Rule::climb_kw => LegKind::Climb,
                        Rule::descend_kw => LegKind::Descend,
                        _ => LegKind::Cruise,
                    }
                }
                Rule::string => leg.label = Some(self.string(m)),
                Rule::point => leg.to = Some(self.point(m)),
                Rule::altitude => leg.altitude = self.clause_expr(m),
                Rule::in_clause | Rule::for_clause => leg.duration = self.clause_expr(m),
                Rule::at_clause => leg.speed = self.clause_expr(m),
                Rule::length_clause => leg.length = self.clause_expr(m),
                Rule::until_clause => leg.until = self.clause_expr(m),
                Rule::within_clause => leg.within = self.clause_expr(m),
                Rule::wind_clause => leg.wind = Some(self.wind(m)),
                _ => {}
            }
        }
        leg.kind = if hover { LegKind::Hover } else { kind };
        leg
    }

    /// The expression of a clause such as `at 2 m/s` or `until x > 0`.
    fn clause_expr(&mut self, p: P) -> Option<Expr> {
        p.into_inner().find(|x| x.as_rule() == Rule::expr).map(|e| self.expr(e))
    }

    fn wind(&mut self, p: P) -> Wind {
        let span = self.span(&p);
        let mut e = p.into_inner().filter(|x| x.as_rule() == Rule::expr);
        let speed = self.expr(e.next().unwrap());
        let from = self.expr(e.next().unwrap());
        Wind { speed, from, span }
    }

    /// `require NAME: CONDITION`.
    fn require(&mut self, p: P) -> Require {
        let span = self.span(&p);
        let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
        let name = self.ident(it.next().unwrap());
        Require { name, cond: self.expr(it.next().unwrap()), span }
    }

    fn pipeline_member(&mut self, p: P) -> PipelineMember {
        if p.as_rule() == Rule::require_def {
            return PipelineMember::Require(self.require(p));
        }
        let span = self.span(&p);
        let rule = p.as_rule();
        let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
        let name = self.ident(it.next().unwrap());
        match rule {
            Rule::state_decl => {
                let unit = self.unit_expr(it.next().unwrap());
                let init = self.expr(it.next().unwrap());
                let bounds = it.next().map(|b| {
                    let mut ends = b.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let lo = self.expr(ends.next().unwrap());
                    Box::new((lo, self.expr(ends.next().unwrap())))
                });
                PipelineMember::State { name, unit, init, bounds }
            }
            Rule::stage_decl => {
                let (module, bindings, group) = self.stage_parts(it);
                PipelineMember::Stage(Stage { name, module, bindings, span, group })
            }
            Rule::let_decl => {
                let (unit, value) = self.opt_unit_then_expr(it);
                PipelineMember::Let { name, unit, value }
            }
            Rule::rate_decl => PipelineMember::Rate { name, value: self.expr(it.next().unwrap()) },
            _ => {
                let red = it.next().unwrap();
                let reduction_span = self.span(&red);
                let reduction = match red.into_inner().next().unwrap().as_rule() {
                    Rule::last_kw => Reduction::Last,
                    Rule::first_kw => Reduction::First,
                    Rule::sum_kw => Reduction::Sum,
                    Rule::mean_kw => Reduction::Mean,
                    Rule::integral_kw => Reduction::Integral,
                    Rule::min_kw => Reduction::Min,
                    Rule::max_kw => Reduction::Max,
                    _ => Reduction::End,
                };
                let value = self.expr(it.next().unwrap());
                let unit = it.next().map(|u| self.unit_expr(u));
                PipelineMember::Output { name, reduction, reduction_span, value, unit }
            }
        }
    }

    fn run(&mut self, p: P) -> Run {
        let span = self.span(&p);
        let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
        let pipeline = self.ident(it.next().unwrap());
        let mut geometries = Vec::new();
        let mut missions = Vec::new();
        for m in it {
            match m.as_rule() {
                Rule::geometry_ref => {
                    let mut gi = m.into_inner().filter(|x| !is_kw(x.as_rule()));
                    let name = self.ident(gi.next().unwrap());
                    let overrides = gi.map(|pd| self.param(pd)).collect();
                    geometries.push(GeometryRef { name, overrides });
                }
                _ => missions.push(self.ident(m)),
            }
        }
        Run { pipeline, geometries, missions, span }
    }

    // ------------------------------------------------------------ units

    pub(super) fn unit_expr(&mut self, p: P) -> UnitExpr {
        let span = self.span(&p);
        match p.as_rule() {
            Rule::unit_expr => {
                let mut it = p.into_inner();
                let mut acc = self.unit_expr(it.next().unwrap());
                // unit_product (unit_div unit_product)*
                while it.next().is_some() {
                    let rhs = self.unit_expr(it.next().unwrap());
                    let s = acc.span.to(rhs.span);
                    acc = UnitExpr { kind: UnitKind::Div(Box::new(acc), Box::new(rhs)), span: s, shape: None };
                }
                acc
            }
            Rule::unit_product => {
                let mut it = p.into_inner();
                let mut acc = self.unit_expr(it.next().unwrap());
                for rhs in it {
                    let rhs = self.unit_expr(rhs);
                    let s = acc.span.to(rhs.span);
                    acc = UnitExpr { kind: UnitKind::Mul(Box::new(acc), Box::new(rhs)), span: s, shape: None };
                }
                acc
            }
            Rule::simple_unit_chain => {
                // unit_power (unit_times unit_power)* ("/" unit_power)*
                let mut it = p.into_inner();
                let mut acc = self.unit_expr(it.next().unwrap());
                let mut times = false;
                for x in it {
                    if x.as_rule() == Rule::unit_times {
                        times = true;
                        continue;
                    }
                    let rhs = self.unit_expr(x);
                    let s = acc.span.to(rhs.span);
                    let kind =
                        if times { UnitKind::Mul(Box::new(acc), Box::new(rhs)) } else { UnitKind::Div(Box::new(acc), Box::new(rhs)) };
                    acc = UnitExpr { kind, span: s, shape: None };
                    times = false;
                }
                acc
            }
            Rule::literal_unit | Rule::bracket_unit | Rule::unit_expr_ws => self.unit_expr(p.into_inner().next().unwrap()),
            Rule::unit_power => {
                let mut it = p.into_inner();
                let base = self.unit_expr(it.next().unwrap());
                match it.next() {
                    None => base,
                    Some(e) => {
                        let txt: String = e.as_str().chars().filter(|c| *c != '(' && *c != ')').collect();
                        let ratio = parse_ratio(&txt);
                        match ratio {
                            Some(r) => UnitExpr { kind: UnitKind::Pow(Box::new(base), r), span, shape: None },
                            None => {
                                self.errors.push(
                                    Diagnostic::error("E0101", format!("unit exponent `{}` is out of range", e.as_str())).at(self.span(&e)),
                                );
                                base
                            }
                        }
                    }
                }
            }
            Rule::unit_atom => {
                let inner = p.into_inner().next().unwrap();
                match inner.as_rule() {
                    Rule::unit_one => UnitExpr { kind: UnitKind::One, span, shape: None },
                    Rule::unit_symbol => UnitExpr { kind: UnitKind::Symbol(inner.as_str().to_string()), span, shape: None },
                    _ => self.unit_expr(inner),
                }
            }
            _ => UnitExpr { kind: UnitKind::One, span, shape: None },
        }
    }

    // ------------------------------------------------------------ expressions

    fn depth_check(&mut self, e: &Expr, depth: usize) {
        if depth == MAX_EXPR_DEPTH + 1 {
            self.errors.push(
                Diagnostic::error("E0006", format!("expression nested more than {MAX_EXPR_DEPTH} levels deep"))
                    .at(e.span)
                    .hint("each operator of a chain like `a + b + c` counts as a level; split it with `let` definitions"),
            );
        }
    }

    pub(super) fn expr(&mut self, p: P) -> Expr {
        self.expr_d(p).0
    }

    /// Lowers an expression and returns its tree depth, so over-deep trees are rejected here
    /// and later phases may recurse freely.
    fn expr_d(&mut self, p: P) -> (Expr, usize) {
        let span = self.span(&p);
        // Chained `^` and nested `if` nest in the parse tree itself; stop before the stack
        // does, with one diagnostic for the whole expression.
        if self.depth > 4 * MAX_EXPR_DEPTH {
            if !self.errors.iter().any(|d| d.code == "E0006") {
                self.errors.push(
                    Diagnostic::error("E0006", format!("expression nested more than {MAX_EXPR_DEPTH} levels deep"))
                        .at(Span::new(self.file, span.start as usize, span.start as usize + 1))
                        .label("too deep from here on")
                        .hint("split it with `let` definitions"),
                );
            }
            return (Expr { kind: ExprKind::Bool(false), span }, MAX_EXPR_DEPTH + 1);
        }
        self.depth += 1;
        let out = self.expr_inner(p, span);
        self.depth -= 1;
        out
    }

    fn expr_inner(&mut self, p: P, span: Span) -> (Expr, usize) {
        match p.as_rule() {
            Rule::expr => {
                let mut it = p.into_inner();
                let (e, d) = self.expr_d(it.next().unwrap());
                match it.next() {
                    None => (e, d),
                    Some(dep) => {
                        let mut di = dep.into_inner().filter(|x| !is_kw(x.as_rule()));
                        let unit = self.unit_expr(di.next().unwrap());
                        let reason = self.string(di.next().unwrap());
                        let out = Expr { kind: ExprKind::Departure { expr: Box::new(e), unit, reason }, span };
                        self.depth_check(&out, d + 1);
                        (out, d + 1)
                    }
                }
            }
            Rule::if_expr => {
                let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
                let first = it.next().unwrap();
                if first.as_rule() == Rule::binary {
                    return self.expr_d(first);
                }
                if first.as_rule() == Rule::solve_expr {
                    return self.solve(first, span);
                }
                let (c, d1) = self.expr_d(first);
                let (a, d2) = self.expr_d(it.next().unwrap());
                let (b, d3) = self.expr_d(it.next().unwrap());
                let d = 1 + d1.max(d2).max(d3);
                let out = Expr { kind: ExprKind::If(Box::new(c), Box::new(a), Box::new(b)), span };
                self.depth_check(&out, d);
                (out, d)
            }
            Rule::binary => self.binary(p),
            Rule::unary => {
                let mut ops = Vec::new();
                let mut operand = None;
                for x in p.into_inner() {
                    match x.as_rule() {
                        Rule::neg_op => ops.push((UnOp::Neg, self.span(&x))),
                        Rule::not_op => ops.push((UnOp::Not, self.span(&x))),
                        _ => operand = Some(self.expr_d(x)),
                    }
                }
                let (mut e, mut d) = operand.unwrap();
                for (op, s) in ops.into_iter().rev() {
                    let sp = s.to(e.span);
                    e = Expr { kind: ExprKind::Unary(op, Box::new(e)), span: sp };
                    d += 1;
                    self.depth_check(&e, d);
                }
                (e, d)
            }
            Rule::power => {
                let mut it = p.into_inner();
                let (base, d1) = self.expr_d(it.next().unwrap());
                match it.next() {
                    None => (base, d1),
                    Some(ex) => {
                        let (ex, d2) = self.expr_d(ex);
                        let d = 1 + d1.max(d2);
                        let out = Expr { kind: ExprKind::Binary(BinOp::Pow, Box::new(base), Box::new(ex)), span };
                        self.depth_check(&out, d);
                        (out, d)
                    }
                }
            }
            Rule::postfix => {
                let mut it = p.into_inner();
                let (mut e, mut d) = self.expr_d(it.next().unwrap());
                for ix in it {
                    let is = self.span(&ix);
                    let (i, di) = self.expr_d(ix.into_inner().next().unwrap());
                    d = 1 + d.max(di);
                    e = Expr { kind: ExprKind::Index(Box::new(e), Box::new(i)), span: span.to(is) };
                    self.depth_check(&e, d);
                }
                (e, d)
            }
            Rule::array_lit => {
                let mut d = 1;
                let items = p
                    .into_inner()
                    .map(|x| {
                        let (e, de) = self.expr_d(x);
                        d = d.max(de + 1);
                        e
                    })
                    .collect();
                let out = Expr { kind: ExprKind::Array(items), span };
                self.depth_check(&out, d);
                (out, d)
            }
            Rule::quantity => {
                let mut it = p.into_inner();
                let num = it.next().unwrap();
                let text_span = self.span(&num);
                // A literal whose digits are not all zero but which reads as 0 (`1e-400`) has
                // underflowed: it would silently become zero.
                let underflows = |t: &str| t.split(['e', 'E']).next().is_some_and(|m| m.bytes().any(|b| (b'1'..=b'9').contains(&b)));
                let value = match num.as_str().parse::<f64>() {
                    Ok(v) if v == 0.0 && underflows(num.as_str()) => {
                        self.errors.push(
                            Diagnostic::error("E0102", format!("number `{}` is out of range", shorten(num.as_str())))
                                .at(text_span)
                                .label("too small for a 64-bit float: it would be read as 0")
                                .hint("numbers other than 0 must be at least about 4.9e-324 in size; write 0 if zero is meant"),
                        );
                        0.0
                    }
                    Ok(v) if v.is_finite() => v,
                    _ => {
                        self.errors.push(
                            Diagnostic::error("E0102", format!("number `{}` is out of range", shorten(num.as_str())))
                                .at(text_span)
                                .label("not representable as a finite 64-bit float")
                                .hint("numbers must lie within about ±1.8e308"),
                        );
                        0.0
                    }
                };
                let unit = it.next().map(|u| self.unit_expr(u));
                (Expr { kind: ExprKind::Number { value, text_span, unit }, span }, 1)
            }
            Rule::bool_lit => {
                let v = p.into_inner().next().unwrap().as_rule() == Rule::true_kw;
                (Expr { kind: ExprKind::Bool(v), span }, 1)
            }
            Rule::path => {
                let parts: Vec<Ident> = p.into_inner().map(|x| self.ident(x)).collect();
                (Expr { kind: ExprKind::Path(parts), span }, 1)
            }
            Rule::call => {
                let mut it = p.into_inner();
                let callee: Vec<Ident> = it.next().unwrap().into_inner().map(|x| self.ident(x)).collect();
                let mut d = 1;
                let args = it
                    .map(|a| {
                        let (e, da) = self.expr_d(a);
                        d = d.max(da + 1);
                        e
                    })
                    .collect();
                let out = Expr { kind: ExprKind::Call { callee, args }, span };
                self.depth_check(&out, d);
                (out, d)
            }
            _ => self.expr_d(p.into_inner().next().unwrap()),
        }
    }

    /// `[n]` or `[]` after a declared unit: the array's length, if given.
    fn shape(&mut self, p: P) -> Option<u32> {
        let n = p.into_inner().next()?;
        let text = n.as_str();
        match text.parse::<u32>() {
            Ok(v) if (1..=MAX_ARRAY_LEN).contains(&v) => Some(v),
            _ => {
                self.errors.push(
                    Diagnostic::error("E0105", format!("array length `{}` is not a whole number from 1 to {MAX_ARRAY_LEN}", shorten(text)))
                        .at(self.span(&n))
                        .hint("write `m[11]` for 11 values in metres, or `m[]` for any length"),
                );
                None
            }
        }
    }

    /// `solve x (in [lo, hi] | from guess) (tol t)? (maxiter n)?: lhs = rhs`.
    fn solve(&mut self, p: P, span: Span) -> (Expr, usize) {
        let mut it = p.into_inner().filter(|x| !is_kw(x.as_rule()));
        let var = self.ident(it.next().unwrap());
        let mut d = 1;
        let mut sub = |me: &mut Self, x: P| {
            let (e, de) = me.expr_d(x);
            d = d.max(de + 1);
            e
        };
        let how = it.next().unwrap();
        let method = match how.as_rule() {
            Rule::solve_bracket => {
                let mut ends = how.into_inner().filter(|x| !is_kw(x.as_rule()));
                let lo = sub(self, ends.next().unwrap());
                let hi = sub(self, ends.next().unwrap());
                SolveMethod::Bracket(lo, hi)
            }
            _ => {
                let g = how.into_inner().find(|x| !is_kw(x.as_rule())).unwrap();
                SolveMethod::Newton(sub(self, g))
            }
        };
        let (mut tol, mut max_iter) = (None, None);
        let mut rest: Vec<Expr> = Vec::new();
        for x in it {
            match x.as_rule() {
                Rule::solve_tol => tol = Some(sub(self, x.into_inner().find(|y| !is_kw(y.as_rule())).unwrap())),
                Rule::solve_maxiter => max_iter = Some(sub(self, x.into_inner().find(|y| !is_kw(y.as_rule())).unwrap())),
                _ => rest.push(sub(self, x)),
            }
        }
        let rhs = rest.pop().unwrap();
        let lhs = rest.pop().unwrap();
        let out = Expr { kind: ExprKind::Solve(Box::new(Solve { var, method, tol, max_iter, lhs, rhs })), span };
        self.depth_check(&out, d);
        (out, d)
    }

    /// Precedence climbing over the flat `unary (op unary)*` list, with explicit stacks.
    fn binary(&mut self, p: P) -> (Expr, usize) {
        let mut operands: Vec<(Expr, usize)> = Vec::new();
        let mut ops: Vec<BinOp> = Vec::new();
        for x in p.into_inner() {
            let op = match x.as_rule() {
                Rule::or_op => Some(BinOp::Or),
                Rule::and_op => Some(BinOp::And),
                Rule::le_op => Some(BinOp::Le),
                Rule::ge_op => Some(BinOp::Ge),
                Rule::eq_op => Some(BinOp::Eq),
                Rule::ne_op => Some(BinOp::Ne),
                Rule::lt_op => Some(BinOp::Lt),
                Rule::gt_op => Some(BinOp::Gt),
                Rule::add_op => Some(BinOp::Add),
                Rule::sub_op => Some(BinOp::Sub),
                Rule::mul_op => Some(BinOp::Mul),
                Rule::div_op => Some(BinOp::Div),
                _ => None,
            };
            match op {
                Some(op) => {
                    while let Some(&top) = ops.last() {
                        if top.precedence() >= op.precedence() {
                            ops.pop();
                            self.reduce(&mut operands, top);
                        } else {
                            break;
                        }
                    }
                    ops.push(op);
                }
                None => {
                    let e = self.expr_d(x);
                    operands.push(e);
                }
            }
        }
        while let Some(top) = ops.pop() {
            self.reduce(&mut operands, top);
        }
        operands.pop().unwrap()
    }

    fn reduce(&mut self, operands: &mut Vec<(Expr, usize)>, op: BinOp) {
        let (b, db) = operands.pop().unwrap();
        let (a, da) = operands.pop().unwrap();
        let span = a.span.to(b.span);
        let d = 1 + da.max(db);
        let e = Expr { kind: ExprKind::Binary(op, Box::new(a), Box::new(b)), span };
        self.depth_check(&e, d);
        operands.push((e, d));
    }
}

fn parse_ratio(s: &str) -> Option<Ratio> {
    let (n, d) = match s.split_once('/') {
        Some((n, d)) => (n.parse::<i64>().ok()?, d.parse::<i64>().ok()?),
        None => (s.parse::<i64>().ok()?, 1),
    };
    if n.abs() > 1000 || d == 0 || d > 1000 {
        return None;
    }
    Ratio::new(n, d)
}

fn is_kw(r: Rule) -> bool {
    use Rule::*;
    matches!(
        r,
        use_kw
            | import_kw
            | fn_kw
            | model_kw
            | in_kw
            | out_kw
            | let_kw
            | geometry_kw
            | extends_kw
            | mission_kw
            | start_kw
            | to_kw
            | for_kw
            | length_kw
            | atmosphere_kw
            | table_kw
            | pipeline_kw
            | state_kw
            | stage_kw
            | rate_kw
            | output_kw
            | study_kw
            | integrator_kw
            | euler_kw
            | rk4_kw
            | each_kw
            | share_kw
            | step_kw
            | run_kw
            | on_kw
            | over_kw
            | with_kw
            | as_kw
            | because_kw
            | if_kw
            | then_kw
            | else_kw
            | hover_kw
            | sweep_kw
            | vary_kw
            | sample_kw
            | grid_kw
            | seed_kw
            | record_kw
            | cost_kw
            | constraint_kw
            | rank_kw
            | solve_kw
            | from_kw
            | tol_kw
            | maxiter_kw
            | require_kw
    )
}
