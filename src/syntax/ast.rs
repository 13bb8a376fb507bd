//! The syntax tree: what the user wrote, with spans, and no pest types.

use crate::diag::Span;
use crate::units::Ratio;

#[derive(Clone, Debug)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Str {
    pub value: String,
    pub span: Span,
}

#[derive(Clone, Debug, Default)]
pub struct File {
    pub items: Vec<Item>,
}

#[derive(Clone, Debug)]
pub enum Item {
    Use(Ident),
    Import(Str),
    Function(Function),
    Table(TableDecl),
    Model(Model),
    Geometry(Geometry),
    Mission(Mission),
    Atmosphere(Atmosphere),
    Pipeline(Pipeline),
    Study(Study),
    /// Boxed: a sweep is several times larger than any other item.
    Sweep(Box<Sweep>),
}

#[derive(Clone, Debug)]
pub struct Model {
    /// Dotted id, e.g. `thesis.model_one`.
    pub id: Ident,
    pub title: Option<Str>,
    pub members: Vec<ModelMember>,
    pub span: Span,
}

/// `fn name(a: UNIT, ...): UNIT = expression`: pure, dimension-checked, inlined at each call.
#[derive(Clone, Debug)]
pub struct Function {
    pub name: Ident,
    pub params: Vec<(Ident, UnitExpr)>,
    pub ret: UnitExpr,
    pub body: Expr,
    pub span: Span,
}

/// `stage NAME = [N x] MODULE { bindings }`, in a pipeline or inside a model.
#[derive(Clone, Debug)]
pub struct Stage {
    pub name: Ident,
    pub module: Ident,
    pub bindings: Vec<(Ident, Expr)>,
    pub span: Span,
    /// `N x MODULE`: N identical copies, and each binding's mark (aligned with `bindings`).
    pub group: Option<StageGroup>,
}

/// The copies of a stage like `stage rotors = 4 x MODULE { ... }` and its bindings' marks.
#[derive(Clone, Debug)]
pub struct StageGroup {
    pub count: u32,
    pub span: Span,
    pub marks: Vec<Option<(Mark, Span)>>,
}

/// How a binding of a stage of several copies reaches each copy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// The same value for each copy (`each rho = ...`).
    Each,
    /// A vehicle total shared among the copies (`share thrust = W`: each gets W / N).
    Share,
}

/// `table NAME = "path.csv"`.
#[derive(Clone, Debug)]
pub struct TableDecl {
    pub name: Ident,
    pub path: Str,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum ModelMember {
    /// A function local to the model.
    Function(Function),
    /// A data table local to the model.
    Table(TableDecl),
    /// `in blade: table { r: m, ... }`: a table the user of the model provides.
    TableInput(TableInput),
    /// `stage rotor = rotor.bem_linear { ... }`: another model inlined into this one.
    Stage(Stage),
    Input {
        name: Ident,
        unit: UnitExpr,
        default: Option<Expr>,
    },
    Output {
        name: Ident,
        unit: UnitExpr,
    },
    Let {
        name: Ident,
        unit: Option<UnitExpr>,
        value: Expr,
    },
    Assign {
        name: Ident,
        value: Expr,
    },
    /// `require NAME: CONDITION`: a requirement of every stage that uses the model.
    Require(Require),
}

/// A model input that is a table (or a family of tables, one per key), with the columns the
/// model reads: each has a unit, or none for a column of names.
#[derive(Clone, Debug)]
pub struct TableInput {
    pub name: Ident,
    /// `tables`: a family, the path's `{}` standing for the key.
    pub family: bool,
    pub columns: Vec<(Ident, Option<UnitExpr>)>,
    /// The path bound when the user binds none, relative to the model's file.
    pub default: Option<Str>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Geometry {
    pub name: Ident,
    pub title: Option<Str>,
    pub extends: Option<Ident>,
    pub params: Vec<Param>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Param {
    pub name: Ident,
    pub unit: Option<UnitExpr>,
    pub value: Expr,
}

#[derive(Clone, Debug)]
pub struct Mission {
    pub name: Ident,
    pub title: Option<Str>,
    pub start: Point,
    pub legs: Vec<Leg>,
    pub span: Span,
    /// `wind SPEED from DIRECTION` after `start`: the wind of every leg without its own.
    pub wind: Option<Wind>,
}

/// `wind SPEED from DIRECTION`: the direction the wind blows from, clockwise from north (+y).
#[derive(Clone, Debug)]
pub struct Wind {
    pub speed: Expr,
    pub from: Expr,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Point {
    pub coords: Vec<Expr>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LegKind {
    Climb,
    Descend,
    Cruise,
    Hover,
}

impl LegKind {
    pub fn name(self) -> &'static str {
        match self {
            LegKind::Climb => "climb",
            LegKind::Descend => "descend",
            LegKind::Cruise => "cruise",
            LegKind::Hover => "hover",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Leg {
    pub kind: LegKind,
    pub label: Option<Str>,
    /// `None` for hover legs and for legs to an altitude.
    pub to: Option<Point>,
    /// `in TIME` (or a hover's `for TIME`); `None` when the leg is given by speed or event.
    pub duration: Option<Expr>,
    pub length: Option<Expr>,
    pub span: Span,
    /// `to Z`: an altitude, x and y unchanged.
    pub altitude: Option<Expr>,
    /// `at SPEED`: the speed along the path.
    pub speed: Option<Expr>,
    /// `until CONDITION`: the leg ends at the first step at which it holds.
    pub until: Option<Expr>,
    /// `within TIME`: the cap of an open-ended `hover until`.
    pub within: Option<Expr>,
    pub wind: Option<Wind>,
}

#[derive(Clone, Debug)]
pub struct Atmosphere {
    pub name: Ident,
    pub source: AtmosphereSource,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum AtmosphereSource {
    Table(Str),
    Isa1976,
}

#[derive(Clone, Debug)]
pub struct Pipeline {
    pub name: Ident,
    pub title: Option<Str>,
    pub members: Vec<PipelineMember>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reduction {
    Last,
    First,
    Sum,
    Mean,
    Integral,
    Min,
    Max,
    /// A state's value after the last step.
    End,
}

#[derive(Clone, Debug)]
pub enum PipelineMember {
    /// `state x: U = init` with optional bounds `in [lo, hi]`.
    State {
        name: Ident,
        unit: UnitExpr,
        init: Expr,
        bounds: Option<Box<(Expr, Expr)>>,
    },
    Stage(Stage),
    Let {
        name: Ident,
        unit: Option<UnitExpr>,
        value: Expr,
    },
    Rate {
        name: Ident,
        value: Expr,
    },
    Output {
        name: Ident,
        reduction: Reduction,
        reduction_span: Span,
        value: Expr,
        unit: Option<UnitExpr>,
    },
    Require(Require),
}

/// `require NAME: CONDITION`, in a pipeline, a model, a study or a sweep.
#[derive(Clone, Debug)]
pub struct Require {
    pub name: Ident,
    pub cond: Expr,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Study {
    pub name: Ident,
    pub title: Option<Str>,
    pub step: Option<Expr>,
    /// `integrator rk4 ...` (else Euler).
    pub rk4: bool,
    pub runs: Vec<Run>,
    pub span: Span,
    pub requires: Vec<Require>,
}

#[derive(Clone, Debug)]
pub struct Run {
    pub pipeline: Ident,
    pub geometries: Vec<GeometryRef>,
    pub missions: Vec<Ident>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct GeometryRef {
    pub name: Ident,
    pub overrides: Vec<Param>,
}

#[derive(Clone, Debug)]
pub struct UnitExpr {
    pub kind: UnitKind,
    pub span: Span,
    /// In a declaration, an array of values in this unit: `Some(Some(n))` for `UNIT[n]`,
    /// `Some(None)` for `UNIT[]` (any length). None for one number.
    pub shape: Option<Option<u32>>,
}

#[derive(Clone, Debug)]
pub enum UnitKind {
    One,
    Symbol(String),
    Pow(Box<UnitExpr>, Ratio),
    Mul(Box<UnitExpr>, Box<UnitExpr>),
    Div(Box<UnitExpr>, Box<UnitExpr>),
}

#[derive(Clone, Debug)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

impl BinOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Pow => "^",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::Eq => "==",
            BinOp::Ne => "!=",
            BinOp::And => "and",
            BinOp::Or => "or",
        }
    }
    pub fn precedence(self) -> u8 {
        match self {
            BinOp::Or => 1,
            BinOp::And => 2,
            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne => 3,
            BinOp::Add | BinOp::Sub => 4,
            BinOp::Mul | BinOp::Div => 5,
            BinOp::Pow => 6,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnOp {
    Neg,
    Not,
}

#[derive(Clone, Debug)]
pub enum ExprKind {
    /// A number literal with its optional unit, as written (converted by the checker).
    Number {
        value: f64,
        text_span: Span,
        unit: Option<UnitExpr>,
    },
    Bool(bool),
    Path(Vec<Ident>),
    Call {
        callee: Vec<Ident>,
        args: Vec<Expr>,
    },
    Unary(UnOp, Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    If(Box<Expr>, Box<Expr>, Box<Expr>),
    /// `expr as UNIT because "reason"`: a deliberate, documented dimension departure.
    Departure {
        expr: Box<Expr>,
        unit: UnitExpr,
        reason: Str,
    },
    /// `solve x in [lo, hi]: lhs = rhs` or `solve x from guess: lhs = rhs`.
    Solve(Box<Solve>),
    /// `[a, b, c]`.
    Array(Vec<Expr>),
    /// `a[i]`.
    Index(Box<Expr>, Box<Expr>),
    /// `"rotors/apc.csv"`, only as the binding of a table input: the file to read.
    Text(Str),
}

/// A root of `lhs = rhs` in the unknown `var`, which only the equation sees.
#[derive(Clone, Debug)]
pub struct Solve {
    pub var: Ident,
    pub method: SolveMethod,
    /// An absolute tolerance on the unknown, in its unit.
    pub tol: Option<Expr>,
    pub max_iter: Option<Expr>,
    pub lhs: Expr,
    pub rhs: Expr,
}

#[derive(Clone, Debug)]
pub enum SolveMethod {
    /// Brent's method between two ends whose residuals differ in sign.
    Bracket(Expr, Expr),
    /// Newton's method from a guess.
    Newton(Expr),
}

/// Joins a dotted path for messages.
pub fn path_name(parts: &[Ident]) -> String {
    parts.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(".")
}

/// A design-space sweep (`sweep name { ... }`).
#[derive(Clone, Debug)]
pub struct Sweep {
    pub name: Ident,
    pub title: Option<Str>,
    pub step: Option<Expr>,
    /// `integrator rk4 ...` (else Euler).
    pub rk4: bool,
    pub pipeline: Option<Ident>,
    pub geometry: Option<Ident>,
    pub missions: Vec<Ident>,
    pub vary: Vec<Vary>,
    pub sample: Sample,
    pub records: Vec<Record>,
    pub cost: Option<(Expr, Option<UnitExpr>)>,
    pub constraints: Vec<(Ident, Expr)>,
    pub rank: Option<Expr>,
    pub span: Span,
    pub requires: Vec<Require>,
}

#[derive(Clone, Debug)]
pub struct Vary {
    pub name: Ident,
    pub levels: Levels,
    /// Display unit; also the unit of plain numbers in a list.
    pub unit: Option<UnitExpr>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum Levels {
    List(Vec<Expr>),
    /// `linspace(a, b, n)` or `range(a, b, step)`, as written (checked later).
    Call(Expr),
}

#[derive(Clone, Debug)]
pub enum Sample {
    Grid,
    Random { n: Expr, seed: Expr },
    Latin { n: Expr, seed: Expr },
}

#[derive(Clone, Debug)]
pub struct Record {
    pub name: Ident,
    pub value: Expr,
    pub unit: Option<UnitExpr>,
}
