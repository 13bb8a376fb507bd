//! The evaluator: flat register code over numbered `f64` slots.
//!
//! A compiled program is a list of [`Op`]s per variability (once per design point, once per
//! leg, every step). No names, no allocation, no hashing at run time: an op reads slots and
//! writes one slot. Booleans are 1.0 / 0.0.

use crate::atmosphere::Atmosphere;

/// Unary functions. Degree variants follow MATLAB (`sind(180)` is exactly 0), because the
/// thesis code relies on them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Un {
    Neg,
    Abs,
    Sqrt,
    Cbrt,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Exp,
    Ln,
    Log10,
    Floor,
    Ceil,
    Round,
    Sign,
    Sind,
    Cosd,
    Tand,
    Atand,
    Sinh,
    Cosh,
    Tanh,
    Not,
    IsNan,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Min,
    Max,
    Atan2,
    Hypot,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

/// One instruction. Every op writes one slot, and the value it writes also stays in a
/// register, `r`, for the op after it: the `…R…` variants read `r` instead of reloading the
/// slot just written, which takes a store-to-load round trip off the critical path (see
/// [`fuse`]). Each arithmetic form has its own variant so the dispatch is one `match`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Op {
    Add(u32, u32, u32),
    Sub(u32, u32, u32),
    Mul(u32, u32, u32),
    Div(u32, u32, u32),
    Un(Un, u32, u32),
    Bin(Bin, u32, u32, u32),
    /// dst, condition, then, else (both branches are already computed: expressions are pure).
    Select(u32, u32, u32, u32),
    /// dst, atmosphere index, quantity index, altitude slot.
    Atmo(u32, u16, u16, u32),
    /// A comparison read only by the select after it, fused: `d = if x f y then t else e`.
    CmpSelect(Bin, u32, u32, u32, u32, u32),
    /// `d = r + c`: (d, c). IEEE addition and multiplication commute exactly (NaN payloads
    /// are unspecified anyway, and LLVM commutes them too), so one form serves both orders.
    AddR(u32, u32),
    /// `d = r * c`.
    MulR(u32, u32),
    /// `d = r - c`.
    SubRC(u32, u32),
    /// `d = c - r`.
    SubCR(u32, u32),
    /// `d = r / c`.
    DivRC(u32, u32),
    /// `d = c / r`.
    DivCR(u32, u32),
    /// `d = r * r`.
    SquareR(u32),
    /// Two products in a row, `d1 = r * c1`, then `d2 = d1 * c2`: (d1, c1, d2, c2). The most
    /// common pair in rotor models (chains of coefficients), fused to save a dispatch.
    MulR2(u32, u32, u32, u32),
    /// `d = sqrt(r)`.
    SqrtR(u32),
    /// `d = if r f y then (r or o) else (o or r)`: (f, d, y, o, r_then). With `r_then` the
    /// then-branch is `r` and the else-branch slot `o`; without, the other way round.
    CmpSelectR(Bin, u32, u32, u32, bool),
    /// `d = solve#i`: (i, d). Runs solve `i` of the code's table (see [`Solve`]).
    Solve(u32, u32),
    /// `d = interp#i`: (i, d). Linear interpolation `i` of the code's table (see [`Interp`]).
    Interp(u32, u32),
}

/// Tables for code without solves or interpolations.
pub const NO_TABLES: Tables = Tables { solves: Vec::new(), interps: Vec::new() };

/// The solves and interpolations a program's ops name by index.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tables {
    pub solves: Vec<Solve>,
    pub interps: Vec<Interp>,
}

/// Linear interpolation in a table of constants: 1-D over `xs` (`ys` empty), or bilinear
/// over the grid `xs` x `ys` with `z[j * xs.len() + i]` at (xs[i], ys[j]). A point outside
/// the table gives NaN and sets `status` (1: below, 2: above, in x; 3, 4: in y) with the
/// point in `info`, so the run reports where it left the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Interp {
    /// Shared between interpolations of the same table (a rotor's stations all read one
    /// polar): one copy stays in the cache where one per station did not.
    pub xs: std::sync::Arc<[f64]>,
    pub ys: std::sync::Arc<[f64]>,
    pub z: std::sync::Arc<[f64]>,
    pub x: u32,
    pub y: Option<u32>,
    pub status: u32,
    pub info: u32,
}

impl Interp {
    fn max_slot(&self) -> u32 {
        [self.x, self.y.unwrap_or(0), self.status, self.info].into_iter().fold(0, u32::max)
    }

    /// The value at (x, y), or the status code and the coordinate that left the table.
    pub fn at(&self, x: f64, y: f64) -> Result<f64, (f64, f64)> {
        self.at_segment(segment(&self.xs, x), x, y)
    }

    /// [`Interp::at`] with x's segment found.
    fn at_segment(&self, sx: Segment, x: f64, y: f64) -> Result<f64, (f64, f64)> {
        let (i, fx) = sx.map_err(|c| (c, x))?;
        if self.ys.is_empty() {
            return Ok(lerp(self.z[i], self.z[i + 1], fx));
        }
        // A grid at one y (a polar at one Reynolds number) holds at that y only.
        if let [only] = self.ys[..] {
            return if y < only {
                Err((3.0, y))
            } else if y > only {
                Err((4.0, y))
            } else {
                Ok(lerp(self.z[i], self.z[i + 1], fx))
            };
        }
        let (j, fy) = segment(&self.ys, y).map_err(|c| (c + 2.0, y))?;
        let n = self.xs.len();
        let lo = lerp(self.z[j * n + i], self.z[j * n + i + 1], fx);
        let hi = lerp(self.z[(j + 1) * n + i], self.z[(j + 1) * n + i + 1], fx);
        Ok(lerp(lo, hi, fy))
    }

    /// Runs the op on `get`'s slots: (value, status, info).
    fn eval(&self, get: impl Fn(u32) -> f64) -> (f64, f64, f64) {
        let (x, y) = (get(self.x), self.y.map_or(0.0, &get));
        self.eval_found(x, y, self.segment(x))
    }

    /// [`Interp::eval`] at (x, y), with x's [`Interp::segment`] already found (the native
    /// engine finds it once for the tables of one section at one angle).
    pub(crate) fn eval_found(&self, x: f64, y: f64, sx: Segment) -> (f64, f64, f64) {
        Self::outcome(x, y, || self.at_segment(sx, x, y))
    }

    /// Where `x` falls on this table's x axis.
    pub(crate) fn segment(&self, x: f64) -> Segment {
        segment(&self.xs, x)
    }

    /// [`Interp::segment`] in every lane, the searches side by side.
    pub(crate) fn segments(&self, x: &Lane) -> [Segment; LANES] {
        let pp = partition_lanes(&self.xs, x);
        std::array::from_fn(|l| segment_of(&self.xs, x[l], pp[l]))
    }

    /// [`Interp::eval`] in every lane: (values, statuses, infos). The x searches of the
    /// lanes run side by side ([`partition_lanes`]): one search is a chain of dependent
    /// loads, and a rotor's polar look-ups were half its time one lane after the other.
    fn eval_lanes(&self, get: impl Fn(u32) -> Lane) -> (Lane, Lane, Lane) {
        let (x, y) = (get(self.x), self.y.map_or([0.0; LANES], &get));
        self.eval_lanes_found(&x, &y, &self.segments(&x))
    }

    /// [`Interp::eval_lanes`] with each lane's segment found.
    pub(crate) fn eval_lanes_found(&self, x: &Lane, y: &Lane, sx: &[Segment; LANES]) -> (Lane, Lane, Lane) {
        let (mut v, mut status, mut info) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            (v[l], status[l], info[l]) = self.eval_found(x[l], y[l], sx[l]);
        }
        (v, status, info)
    }

    fn outcome(x: f64, y: f64, at: impl FnOnce() -> Result<f64, (f64, f64)>) -> (f64, f64, f64) {
        if x.is_nan() || y.is_nan() {
            // A NaN coordinate came from elsewhere (and is traced there), not from the table.
            return (f64::NAN, 0.0, 0.0);
        }
        match at() {
            Ok(v) => (v, 0.0, 0.0),
            Err((code, at)) => (f64::NAN, code, at),
        }
    }
}

/// Where a point falls on an axis: the segment and the fraction along it, or the status
/// code of a point below (1.0) or above (2.0) the axis.
pub(crate) type Segment = Result<(usize, f64), f64>;

/// `xs.partition_point(|&v| v <= x)` for every lane's x, the searches interleaved. The
/// partition point of a sorted `xs` is unique, so any search finds the same index.
fn partition_lanes(xs: &[f64], x: &Lane) -> [usize; LANES] {
    let mut base = [0usize; LANES];
    let mut size = xs.len();
    while size > 1 {
        let half = size / 2;
        for (b, &xl) in base.iter_mut().zip(x) {
            let mid = *b + half;
            *b = if xs[mid] <= xl { mid } else { *b };
        }
        size -= half;
    }
    std::array::from_fn(|l| if xs.is_empty() { 0 } else { base[l] + usize::from(xs[base[l]] <= x[l]) })
}

/// The segment of the increasing `xs` holding `x` and the fraction along it; Err(1.0) below
/// the first point, Err(2.0) above the last.
fn segment(xs: &[f64], x: f64) -> Segment {
    segment_of(xs, x, xs.partition_point(|&v| v <= x))
}

/// [`segment`] given `pp`, the partition point of `v <= x` in `xs`.
fn segment_of(xs: &[f64], x: f64, pp: usize) -> Segment {
    let n = xs.len();
    if x < xs[0] {
        return Err(1.0);
    }
    if x > xs[n - 1] {
        return Err(2.0);
    }
    // The last point at or below x, kept inside so the segment has a right end.
    let i = pp.saturating_sub(1).min(n - 2);
    Ok((i, (x - xs[i]) / (xs[i + 1] - xs[i])))
}

/// `a + f (b - a)`, exactly `a` at f = 0 and exactly `b` at f = 1.
fn lerp(a: f64, b: f64, f: f64) -> f64 {
    if f == 1.0 {
        b
    } else {
        a + f * (b - a)
    }
}

/// How a solve finds its root.
#[derive(Clone, Debug, PartialEq)]
pub enum Method {
    /// Brent's method on the bracket `[lo, hi]` (slots).
    Bracket { lo: u32, hi: u32 },
    /// Newton's method from `guess`, with the derivative of the residual in slot `deriv`.
    Newton { guess: u32, deriv: u32 },
}

/// A `solve` expression: its body (the ops that depend on the unknown) runs once per
/// iteration with the unknown's slot set, and the root finder reads the residual slot.
/// Everything the body reads from outside was computed before the solve op runs, so the
/// body holds only the work that really changes with the unknown.
#[derive(Clone, Debug, PartialEq)]
pub struct Solve {
    pub method: Method,
    pub unknown: u32,
    pub residual: u32,
    /// An absolute tolerance on the unknown (its slot); None: to rounding.
    pub tol: Option<u32>,
    pub max_iter: u32,
    pub dst: u32,
    /// 0 after a success, else the failure's code ([`crate::solver::Failure::code`]), with its
    /// two numbers in `info`: the run checks these slots and reports where a solve failed.
    pub status: u32,
    pub info: [u32; 2],
    /// The body for scalar runs (fused) and for lanes (unfused).
    pub body: Vec<Op>,
    pub lane_body: Vec<Op>,
    /// Slots outside the body that the body reads.
    pub inputs: Vec<u32>,
}

impl Solve {
    /// The slots the solve op reads outside its body.
    fn outer_reads(&self) -> Vec<u32> {
        let mut r = match self.method {
            Method::Bracket { lo, hi } => vec![lo, hi],
            Method::Newton { guess, .. } => vec![guess],
        };
        r.extend(self.tol);
        r.extend(self.inputs.iter().copied());
        r
    }
    fn max_slot(&self) -> u32 {
        let body = self.body.iter().chain(&self.lane_body).map(|op| match op {
            Op::Solve(..) | Op::Interp(..) => op.dst(),
            _ => op.max_slot_plain(),
        });
        body.chain(self.outer_reads())
            .chain([self.unknown, self.residual, self.dst, self.status, self.info[0], self.info[1]])
            .fold(0, u32::max)
    }
    /// Fuses the scalar body (the lane body stays unfused).
    pub fn fuse_body(&mut self, table: &Tables) {
        let (residual, deriv) = (
            self.residual,
            match self.method {
                Method::Newton { deriv, .. } => Some(deriv),
                Method::Bracket { .. } => None,
            },
        );
        let elsewhere = |s: u32| usize::from(s == residual || Some(s) == deriv);
        self.body = fuse_ops(self.lane_body.clone(), table, &elsewhere);
    }
}

impl Op {
    /// The op for `f` on slots: arithmetic gets its direct variant.
    pub fn bin(f: Bin, d: u32, a: u32, b: u32) -> Op {
        match f {
            Bin::Add => Op::Add(d, a, b),
            Bin::Sub => Op::Sub(d, a, b),
            Bin::Mul => Op::Mul(d, a, b),
            Bin::Div => Op::Div(d, a, b),
            _ => Op::Bin(f, d, a, b),
        }
    }
    /// The slot the op writes.
    pub fn dst(&self) -> u32 {
        match *self {
            Op::Add(d, ..) | Op::Sub(d, ..) | Op::Mul(d, ..) | Op::Div(d, ..) | Op::Un(_, d, _) | Op::Bin(_, d, ..) => d,
            Op::Select(d, ..) | Op::Atmo(d, ..) | Op::CmpSelect(_, d, ..) | Op::CmpSelectR(_, d, ..) => d,
            Op::AddR(d, _) | Op::MulR(d, _) | Op::SubRC(d, _) | Op::SubCR(d, _) | Op::DivRC(d, _) | Op::DivCR(d, _) => d,
            Op::SquareR(d) | Op::SqrtR(d) | Op::MulR2(_, _, d, _) | Op::Solve(_, d) | Op::Interp(_, d) => d,
        }
    }
    /// The highest slot a non-solve op touches.
    fn max_slot_plain(&self) -> u32 {
        writes(self, &NO_TABLES).into_iter().chain(reads(self, &NO_TABLES)).fold(0, u32::max)
    }
}

#[inline(always)]
fn compare(f: Bin, x: f64, y: f64) -> bool {
    match f {
        Bin::Lt => x < y,
        Bin::Le => x <= y,
        Bin::Gt => x > y,
        Bin::Ge => x >= y,
        Bin::Eq => x == y,
        _ => x != y,
    }
}

fn is_compare(f: Bin) -> bool {
    matches!(f, Bin::Lt | Bin::Le | Bin::Gt | Bin::Ge | Bin::Eq | Bin::Ne)
}

/// The slots an op reads (the register `r` is not a slot); a solve's and an interpolation's
/// come from the code's tables.
pub fn reads(op: &Op, t: &Tables) -> Vec<u32> {
    match *op {
        Op::Solve(i, _) => t.solves.get(i as usize).map_or_else(Vec::new, Solve::outer_reads),
        Op::Interp(i, _) => t.interps.get(i as usize).map_or_else(Vec::new, |ip| ip.y.into_iter().chain([ip.x]).collect()),
        Op::Add(_, a, b) | Op::Sub(_, a, b) | Op::Mul(_, a, b) | Op::Div(_, a, b) | Op::Bin(_, _, a, b) => vec![a, b],
        Op::Un(_, _, a) => vec![a],
        Op::Select(_, c, t, e) => vec![c, t, e],
        Op::Atmo(_, _, _, h) => vec![h],
        Op::CmpSelect(_, _, x, y, t, e) => vec![x, y, t, e],
        Op::AddR(_, c) | Op::MulR(_, c) | Op::SubRC(_, c) | Op::SubCR(_, c) | Op::DivRC(_, c) | Op::DivCR(_, c) => vec![c],
        Op::SquareR(_) | Op::SqrtR(_) => vec![],
        Op::MulR2(_, c1, _, c2) => vec![c1, c2],
        Op::CmpSelectR(_, _, y, o, _) => vec![y, o],
    }
}

/// The slots an op writes (one, except for a fused pair and a solve's status).
pub fn writes(op: &Op, t: &Tables) -> Vec<u32> {
    match *op {
        Op::MulR2(d1, _, d2, _) => vec![d1, d2],
        Op::Solve(i, d) => match t.solves.get(i as usize) {
            Some(sv) => vec![d, sv.status, sv.info[0], sv.info[1]],
            None => vec![d],
        },
        Op::Interp(i, d) => match t.interps.get(i as usize) {
            Some(ip) => vec![d, ip.status, ip.info],
            None => vec![d],
        },
        _ => vec![op.dst()],
    }
}

pub(crate) fn reads_register(op: &Op) -> bool {
    matches!(
        op,
        Op::AddR(..)
            | Op::MulR(..)
            | Op::MulR2(..)
            | Op::SubRC(..)
            | Op::SubCR(..)
            | Op::DivRC(..)
            | Op::DivCR(..)
            | Op::SquareR(_)
            | Op::SqrtR(_)
            | Op::CmpSelectR(..)
    )
}

/// `op` reading slot `t`, the result of the op before it, from the register where it can.
fn read_register(op: Op, t: u32) -> Op {
    match op {
        Op::Mul(d, x, y) if x == t && y == t => Op::SquareR(d),
        Op::Add(d, x, c) if x == t => Op::AddR(d, c),
        Op::Add(d, c, y) if y == t => Op::AddR(d, c),
        Op::Sub(d, x, c) if x == t => Op::SubRC(d, c),
        Op::Sub(d, c, y) if y == t => Op::SubCR(d, c),
        Op::Mul(d, x, c) if x == t => Op::MulR(d, c),
        Op::Mul(d, c, y) if y == t => Op::MulR(d, c),
        Op::Div(d, x, c) if x == t => Op::DivRC(d, c),
        Op::Div(d, c, y) if y == t => Op::DivCR(d, c),
        Op::Un(Un::Sqrt, d, x) if x == t => Op::SqrtR(d),
        Op::CmpSelect(f, d, x, y, th, el) if x == t && y != t && (th == t) != (el == t) => {
            let r_then = th == t;
            Op::CmpSelectR(f, d, y, if r_then { el } else { th }, r_then)
        }
        op => op,
    }
}

/// Reorders pure ops so that as many as possible read the result of the op just before
/// them (which [`fuse`] then passes in the register): a list schedule that, among the ops
/// whose inputs are ready, takes the first reader of the last result, else the first in
/// the original order. Every op still runs after the ops it reads, so the values (and
/// bits) are unchanged. A list that is not in single-assignment form is left as it is.
fn schedule(ops: Vec<Op>, t: &Tables) -> Vec<Op> {
    let mut writer = std::collections::HashMap::<u32, usize>::new();
    for (i, op) in ops.iter().enumerate() {
        for w in writes(op, t) {
            if writer.insert(w, i).is_some() {
                return ops;
            }
        }
    }
    let mut waits = vec![0usize; ops.len()];
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); ops.len()];
    for (j, op) in ops.iter().enumerate() {
        let mut producers: Vec<usize> = reads(op, t).into_iter().filter_map(|r| writer.get(&r).copied()).collect();
        producers.sort_unstable();
        producers.dedup();
        for i in producers {
            if i >= j {
                // Reads a value from the previous run of the list: order matters.
                return ops;
            }
            waits[j] += 1;
            users[i].push(j);
        }
    }
    let mut ready: std::collections::BTreeSet<usize> = (0..ops.len()).filter(|&j| waits[j] == 0).collect();
    let mut out = Vec::with_capacity(ops.len());
    let mut last: Option<usize> = None;
    while let Some(&first) = ready.first() {
        let pick = last.and_then(|i| users[i].iter().copied().filter(|u| ready.contains(u)).min()).unwrap_or(first);
        ready.remove(&pick);
        out.push(ops[pick]);
        for &u in &users[pick] {
            waits[u] -= 1;
            if waits[u] == 0 {
                ready.insert(u);
            }
        }
        last = Some(pick);
    }
    out
}

/// Peephole fusion, bit-identical by construction (the same operations on the same
/// operands; every result is still stored; NaN payloads aside, which IEEE leaves open):
/// - a comparison read only by the select right after it becomes one `CmpSelect`;
/// - the ops are reordered by [`schedule`] so that, where the data flow allows, each reads
///   the result of the op just before it, and takes it from the register.
///
/// `reads_elsewhere(slot)` counts the slot's reads outside `ops` (other code, outputs,
/// rates, states): a comparison read there keeps its own op.
pub fn fuse(ops: Vec<Op>, t: &std::sync::Arc<Tables>, reads_elsewhere: &dyn Fn(u32) -> usize) -> Code {
    Code::with_tables(fuse_ops(ops, t, reads_elsewhere), std::sync::Arc::clone(t))
}

fn fuse_ops(ops: Vec<Op>, t: &Tables, reads_elsewhere: &dyn Fn(u32) -> usize) -> Vec<Op> {
    let mut count = std::collections::HashMap::<u32, usize>::new();
    for r in ops.iter().flat_map(|op| reads(op, t)) {
        *count.entry(r).or_default() += 1;
    }
    let mut paired: Vec<Op> = Vec::with_capacity(ops.len());
    let mut i = 0;
    while i < ops.len() {
        let mut op = ops[i];
        i += 1;
        if let (Op::Bin(f, c, x, y), Some(Op::Select(d, c2, t, e))) = (op, ops.get(i).copied()) {
            if is_compare(f) && c2 == c && t != c && e != c && count.get(&c) == Some(&1) && reads_elsewhere(c) == 0 {
                op = Op::CmpSelect(f, d, x, y, t, e);
                i += 1;
            }
        }
        paired.push(op);
    }
    let mut out: Vec<Op> = Vec::with_capacity(paired.len());
    for op in schedule(paired, t) {
        let op = match out.last() {
            Some(prev) => read_register(op, prev.dst()),
            None => op,
        };
        // `r * c1` then `_ * c2`: one dispatch instead of two.
        if let (Some(&Op::MulR(d1, c1)), Op::MulR(d2, c2)) = (out.last(), op) {
            *out.last_mut().unwrap() = Op::MulR2(d1, c1, d2, c2);
            continue;
        }
        out.push(op);
    }
    out
}

/// Which engine runs code: the interpreter of this file, or the same ops compiled to machine
/// code (`src/native/`), which computes the same bits. Chosen once per process
/// (`rdaa --engine`); tests that compare the two call [`Code::run_with`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Engine {
    Interp,
    Native,
}

/// 0: interpreter, 1: native.
static ENGINE: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(if cfg!(feature = "native") { 1 } else { 0 });

impl Engine {
    /// The engine code runs on unless told otherwise.
    pub fn current() -> Engine {
        if ENGINE.load(std::sync::atomic::Ordering::Relaxed) == 1 {
            Engine::Native
        } else {
            Engine::Interp
        }
    }
    /// Makes `self` the engine of every later run; Err for the native engine in a build
    /// without it.
    pub fn select(self) -> Result<(), &'static str> {
        if self == Engine::Native && !cfg!(feature = "native") {
            return Err("this rdaa was built without the native engine (cargo feature `native`)");
        }
        ENGINE.store(u8::from(self == Engine::Native), std::sync::atomic::Ordering::Relaxed);
        Ok(())
    }
}

/// A list of ops with the highest slot it touches, so a run checks the slot vector once
/// instead of at every access.
#[derive(Clone, Debug)]
pub struct Code {
    ops: Vec<Op>,
    /// One past the highest slot index used, bodies of solves included (0 when empty).
    needs: usize,
    /// The solves and interpolations the code's ops name (shared by a program's code lists).
    tables: std::sync::Arc<Tables>,
    /// The ops compiled to machine code on first use, shared by clones (which have the same
    /// ops and tables).
    #[cfg(feature = "native")]
    native: std::sync::Arc<crate::native::Cache>,
    /// The slots read outside this list (other lists, the step loop, outputs), when known:
    /// compiled code then keeps the others in registers only. None: every result of the
    /// list is stored. A solve body's results are stored only for the root finder (the
    /// residual, Newton's derivative) either way: the checker puts in a body only what
    /// depends on its unknown, which nothing outside the body can name.
    outside: Option<std::sync::Arc<std::collections::HashSet<u32>>>,
}

impl PartialEq for Code {
    fn eq(&self, other: &Code) -> bool {
        self.ops == other.ops && self.needs == other.needs && self.tables == other.tables
    }
}

impl Default for Code {
    fn default() -> Self {
        Code::new(Vec::new())
    }
}

impl Code {
    pub fn new(ops: Vec<Op>) -> Code {
        Code::with_tables(ops, std::sync::Arc::new(Tables::default()))
    }
    pub fn with_tables(ops: Vec<Op>, tables: std::sync::Arc<Tables>) -> Code {
        // The register holds the previous op's result: the first op has none to read (`run`
        // and `run_lanes` would disagree on what it reads).
        assert!(ops.first().is_none_or(|op| !reads_register(op)), "the first op of a code list reads the result register");
        for sv in tables.solves.iter() {
            assert!(sv.body.first().is_none_or(|op| !reads_register(op)), "the first op of a solve's body reads the result register");
        }
        let plain = ops.iter().map(|o| if let Op::Solve(..) | Op::Interp(..) = o { o.dst() } else { o.max_slot_plain() });
        let bodies = tables.solves.iter().map(Solve::max_slot).chain(tables.interps.iter().map(Interp::max_slot));
        let needs = plain.chain(bodies).map(|m| m as usize + 1).max().unwrap_or(0);
        Code {
            ops,
            needs,
            tables,
            #[cfg(feature = "native")]
            native: Default::default(),
            outside: None,
        }
    }

    /// The same code, told which slots are read outside it: the only results a run must leave
    /// in the slot vector (the interpreter leaves them all). Before the code first runs.
    pub fn keeping(mut self, outside: std::collections::HashSet<u32>) -> Code {
        self.outside = Some(std::sync::Arc::new(outside));
        #[cfg(feature = "native")]
        {
            self.native = Default::default();
        }
        self
    }
    pub fn ops(&self) -> &[Op] {
        &self.ops
    }
    /// One past the highest slot the code touches.
    pub fn needs(&self) -> usize {
        self.needs
    }
    pub fn tables(&self) -> &Tables {
        &self.tables
    }
    pub fn len(&self) -> usize {
        self.ops.len()
    }
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// Runs the code over `slots` on the current engine. Hot: called once per step.
    pub fn run(&self, slots: &mut [f64], atmospheres: &[Atmosphere]) {
        self.run_with(Engine::current(), slots, atmospheres)
    }

    /// Runs the code over `slots` on `engine` (the interpreter where native code cannot be
    /// made).
    pub fn run_with(&self, engine: Engine, slots: &mut [f64], atmospheres: &[Atmosphere]) {
        assert!(slots.len() >= self.needs, "slot vector too short for this code");
        #[cfg(feature = "native")]
        if engine == Engine::Native {
            if let Some(f) = self.native.get(crate::native::Shape::Scalar, &self.ops, &self.tables, self.outside.as_deref()) {
                // SAFETY: as below; the native code touches the slots the ops name.
                unsafe { f.run(crate::native::bytes(slots), &self.tables, atmospheres) };
                return;
            }
        }
        let _ = engine;
        // SAFETY: every index in `ops` and in the bodies of `solves` is below `self.needs`
        // (computed in `with_tables`, the only constructor), and `slots.len() >= self.needs`.
        unsafe { run_ops(&self.ops, &self.tables, slots.as_mut_ptr(), atmospheres) }
    }
}

/// Runs `ops` over the slots at `s`. Kept out of line: inlined into the step loop, the
/// dispatch loop got worse registers and ran 1.2x slower (`cargo bench --bench engine`).
///
/// # Safety
/// Every slot `ops` (and the bodies of the solves they name) touches is in bounds of `s`.
#[inline(never)]
unsafe fn run_ops(ops: &[Op], t: &Tables, s: *mut f64, atmospheres: &[Atmosphere]) {
    {
        let get = |i: u32| unsafe { *s.add(i as usize) };
        let set = |i: u32, v: f64| unsafe { *s.add(i as usize) = v };
        // The result of the op before (never read by the first op: `fuse` sees to that).
        let mut r = 0.0;
        for op in ops {
            let (d, v) = match *op {
                Op::Add(d, a, b) => (d, get(a) + get(b)),
                Op::Sub(d, a, b) => (d, get(a) - get(b)),
                Op::Mul(d, a, b) => (d, get(a) * get(b)),
                Op::Div(d, a, b) => (d, get(a) / get(b)),
                Op::Un(f, d, a) => (d, un(f, get(a))),
                Op::Bin(f, d, a, b) => (d, bin(f, get(a), get(b))),
                Op::Select(d, c, t, e) => (d, if get(c) != 0.0 { get(t) } else { get(e) }),
                Op::Atmo(d, atm, q, h) => (d, atmospheres[atm as usize].eval(q as usize, get(h))),
                Op::CmpSelect(f, d, x, y, t, e) => (d, if compare(f, get(x), get(y)) { get(t) } else { get(e) }),
                Op::AddR(d, c) => (d, r + get(c)),
                Op::SubRC(d, c) => (d, r - get(c)),
                Op::SubCR(d, c) => (d, get(c) - r),
                Op::MulR(d, c) => (d, r * get(c)),
                Op::DivRC(d, c) => (d, r / get(c)),
                Op::DivCR(d, c) => (d, get(c) / r),
                Op::SquareR(d) => (d, r * r),
                Op::SqrtR(d) => (d, r.sqrt()),
                Op::MulR2(d1, c1, d2, c2) => {
                    let v = r * get(c1);
                    set(d1, v);
                    (d2, v * get(c2))
                }
                Op::CmpSelectR(f, d, y, o, r_then) => (d, if compare(f, r, get(y)) == r_then { r } else { get(o) }),
                // Out of line: the dispatch loop of plain code must not pay for them.
                // SAFETY: the caller's bounds cover the solve's body and the table's slots.
                Op::Solve(..) | Op::Interp(..) => unsafe { rare_op(op, t, s, atmospheres) },
            };
            set(d, v);
            r = v;
        }
    }
}

/// A solve or an interpolation: (slot written, value).
///
/// # Safety
/// As [`run_ops`].
#[cold]
#[inline(never)]
pub(crate) unsafe fn rare_op(op: &Op, t: &Tables, s: *mut f64, atmospheres: &[Atmosphere]) -> (u32, f64) {
    let set = |i: u32, v: f64| unsafe { *s.add(i as usize) = v };
    match *op {
        Op::Solve(i, d) => (d, unsafe { run_solve(&t.solves[i as usize], t, s, atmospheres) }),
        Op::Interp(i, d) => {
            let ip = &t.interps[i as usize];
            let (v, status, at) = ip.eval(|k| unsafe { *s.add(k as usize) });
            set(ip.status, status);
            set(ip.info, at);
            (d, v)
        }
        _ => unreachable!("only solves and interpolations are rare"),
    }
}

/// [`rare_op`] over lanes; returns the slot written.
///
/// # Safety
/// As [`run_ops_lanes`].
#[cold]
#[inline(never)]
pub(crate) unsafe fn rare_op_lanes(op: &Op, t: &Tables, s: *mut Lane, atmospheres: &[Atmosphere]) -> u32 {
    let get = |i: u32| unsafe { *s.add(i as usize) };
    let set = |i: u32, v: Lane| unsafe { *s.add(i as usize) = v };
    match *op {
        Op::Solve(i, d) => {
            let v = unsafe { run_solve_lanes(&t.solves[i as usize], t, s, atmospheres) };
            set(d, v);
            d
        }
        Op::Interp(i, d) => {
            let ip = &t.interps[i as usize];
            let (v, status, at) = ip.eval_lanes(get);
            set(ip.status, status);
            set(ip.info, at);
            set(d, v);
            d
        }
        _ => unreachable!("only solves and interpolations are rare"),
    }
}

/// The root finder for one solve, as a state machine the body feeds.
enum Machine {
    Brent(crate::solver::Brent),
    Newton(crate::solver::Newton),
}

impl Machine {
    /// The machine for `sv` with its inputs read by `get`, and the first thing it wants.
    fn start(sv: &Solve, get: impl Fn(u32) -> f64) -> (Machine, crate::solver::Next) {
        let tol = sv.tol.map_or(0.0, &get);
        match sv.method {
            Method::Bracket { lo, hi } => {
                let (m, n) = crate::solver::Brent::new(get(lo), get(hi), tol, sv.max_iter);
                (Machine::Brent(m), n)
            }
            Method::Newton { guess, .. } => {
                let (m, n) = crate::solver::Newton::new(get(guess), tol, sv.max_iter);
                (Machine::Newton(m), n)
            }
        }
    }
    fn feed(&mut self, f: f64, df: f64) -> crate::solver::Next {
        match self {
            Machine::Brent(m) => m.feed(f),
            Machine::Newton(m) => m.feed(f, df),
        }
    }
}

fn deriv_slot(sv: &Solve) -> Option<u32> {
    match sv.method {
        Method::Newton { deriv, .. } => Some(deriv),
        Method::Bracket { .. } => None,
    }
}

/// Runs a solve to its root (or failure, which leaves NaN and sets the status slots).
///
/// # Safety
/// As [`run_ops`]: every slot of the solve and its body is in bounds of `s`.
unsafe fn run_solve(sv: &Solve, t: &Tables, s: *mut f64, atmospheres: &[Atmosphere]) -> f64 {
    unsafe { run_solve_with(sv, s, || run_ops(&sv.body, t, s, atmospheres)) }
}

/// [`run_solve`] with the body run by `body` (interpreted or compiled).
///
/// # Safety
/// As [`run_ops`], and `body` runs the solve's body over the slots at `s`.
pub(crate) unsafe fn run_solve_with(sv: &Solve, s: *mut f64, mut body: impl FnMut()) -> f64 {
    use crate::solver::Next;
    let get = |i: u32| unsafe { *s.add(i as usize) };
    let set = |i: u32, v: f64| unsafe { *s.add(i as usize) = v };
    let (mut m, mut next) = Machine::start(sv, get);
    loop {
        match next {
            Next::Eval(x) => {
                set(sv.unknown, x);
                body();
                next = m.feed(get(sv.residual), deriv_slot(sv).map_or(0.0, get));
            }
            Next::Done(x) => {
                set(sv.status, 0.0);
                return x;
            }
            Next::Fail(why) => {
                let (a, b) = why.values();
                set(sv.status, why.code());
                set(sv.info[0], a);
                set(sv.info[1], b);
                return f64::NAN;
            }
        }
    }
}

/// Runs one solve over `slots` (grown to cover its body if need be) and says how it ended:
/// constants folded when a study is checked, and the trace of a failed run.
pub fn solve_once(sv: &Solve, t: &Tables, slots: &mut Vec<f64>, atmospheres: &[Atmosphere]) -> Result<f64, crate::solver::Failure> {
    let needs = t.solves.iter().map(Solve::max_slot).chain([sv.max_slot()]).max().unwrap_or(0) as usize + 1;
    if slots.len() < needs {
        slots.resize(needs, f64::NAN);
    }
    // SAFETY: `slots` covers every slot of the solve and of every solve in the table.
    let v = unsafe { run_solve(sv, t, slots.as_mut_ptr(), atmospheres) };
    let (code, a, b) = (slots[sv.status as usize], slots[sv.info[0] as usize], slots[sv.info[1] as usize]);
    match crate::solver::Failure::from_code(code, a, b) {
        Some(why) => Err(why),
        None => Ok(v),
    }
}

/// [`run_solve`] for lanes: one machine per lane in lockstep, each fed exactly the values a
/// scalar run would compute for it; a lane that has finished keeps its last point (its
/// body reruns there, harmlessly) until every lane has.
///
/// # Safety
/// As [`run_ops_lanes`].
unsafe fn run_solve_lanes(sv: &Solve, t: &Tables, s: *mut Lane, atmospheres: &[Atmosphere]) -> Lane {
    unsafe { run_solve_lanes_with(sv, s, || run_ops_lanes(&sv.lane_body, t, s, atmospheres)) }
}

/// [`run_solve_lanes`] with the body run by `body` (interpreted or compiled).
///
/// # Safety
/// As [`run_ops_lanes`], and `body` runs the solve's lane body over the slots at `s`.
pub(crate) unsafe fn run_solve_lanes_with(sv: &Solve, s: *mut Lane, mut body: impl FnMut()) -> Lane {
    use crate::solver::Next;
    let get = |i: u32| unsafe { *s.add(i as usize) };
    let set = |i: u32, v: Lane| unsafe { *s.add(i as usize) = v };
    let mut machines: Vec<Machine> = Vec::with_capacity(LANES);
    let mut next = [Next::Done(0.0); LANES];
    for (l, n) in next.iter_mut().enumerate() {
        let (m, first) = Machine::start(sv, |i| get(i)[l]);
        machines.push(m);
        *n = first;
    }
    loop {
        let mut x = get(sv.unknown);
        let mut any = false;
        for l in 0..LANES {
            if let Next::Eval(v) = next[l] {
                x[l] = v;
                any = true;
            }
        }
        if !any {
            break;
        }
        set(sv.unknown, x);
        body();
        let f = get(sv.residual);
        let df = deriv_slot(sv).map_or([0.0; LANES], get);
        for l in 0..LANES {
            if let Next::Eval(_) = next[l] {
                next[l] = machines[l].feed(f[l], df[l]);
            }
        }
    }
    let (mut out, mut status, mut info0, mut info1) = ([0.0; LANES], [0.0; LANES], get(sv.info[0]), get(sv.info[1]));
    for l in 0..LANES {
        match next[l] {
            Next::Done(v) => out[l] = v,
            Next::Fail(why) => {
                out[l] = f64::NAN;
                status[l] = why.code();
                (info0[l], info1[l]) = why.values();
            }
            Next::Eval(_) => unreachable!("the loop runs until no lane evaluates"),
        }
    }
    set(sv.status, status);
    set(sv.info[0], info0);
    set(sv.info[1], info1);
    out
}

/// The value an unfused op computes from `slots` (the ops of `Program::lane_code`). None for
/// the register forms, which only fused code has. Not on a hot path: the reference for
/// tracing where a value went non-finite.
pub fn eval(op: &Op, slots: &[f64], atmospheres: &[Atmosphere], t: &Tables) -> Option<f64> {
    let g = |i: u32| slots[i as usize];
    Some(match *op {
        Op::Interp(i, _) => t.interps[i as usize].eval(g).0,
        Op::Solve(i, _) => {
            // The body's scratch slots are written: run on a copy.
            let mut scratch = slots.to_vec();
            solve_once(&t.solves[i as usize], t, &mut scratch, atmospheres).unwrap_or(f64::NAN)
        }
        Op::Add(_, a, b) => g(a) + g(b),
        Op::Sub(_, a, b) => g(a) - g(b),
        Op::Mul(_, a, b) => g(a) * g(b),
        Op::Div(_, a, b) => g(a) / g(b),
        Op::Un(f, _, a) => un(f, g(a)),
        Op::Bin(f, _, a, b) => bin(f, g(a), g(b)),
        Op::Select(_, c, t, e) => {
            if g(c) != 0.0 {
                g(t)
            } else {
                g(e)
            }
        }
        Op::Atmo(_, atm, q, h) => atmospheres[atm as usize].eval(q as usize, g(h)),
        Op::CmpSelect(f, _, x, y, t, e) => {
            if compare(f, g(x), g(y)) {
                g(t)
            } else {
                g(e)
            }
        }
        _ => return None,
    })
}

/// Points evaluated together by [`Code::run_lanes`]: a slot holds one value per lane, so
/// every op is dispatched once for `LANES` design points and its loop vectorises.
pub const LANES: usize = 8;
pub type Lane = [f64; LANES];

impl Code {
    /// Runs the code over lanes of slots: each lane computes exactly what [`Code::run`]
    /// computes for it (same ops, same order), so results are bit-identical.
    #[inline]
    pub fn run_lanes(&self, slots: &mut [Lane], atmospheres: &[Atmosphere]) {
        self.run_lanes_with(Engine::current(), slots, atmospheres)
    }

    /// [`Code::run_lanes`] on `engine`.
    pub fn run_lanes_with(&self, engine: Engine, slots: &mut [Lane], atmospheres: &[Atmosphere]) {
        assert!(slots.len() >= self.needs, "slot vector too short for this code");
        #[cfg(feature = "native")]
        if engine == Engine::Native {
            if let Some(f) = self.native.get(crate::native::Shape::Lanes, &self.ops, &self.tables, self.outside.as_deref()) {
                // SAFETY: as below; the native code touches the slots the ops name.
                unsafe { f.run(crate::native::lane_bytes(slots), &self.tables, atmospheres) };
                return;
            }
        }
        let _ = engine;
        // SAFETY: as in `run`: every index is below `self.needs <= slots.len()`.
        unsafe { run_ops_lanes(&self.ops, &self.tables, slots.as_mut_ptr(), atmospheres) }
    }
}

impl Code {
    /// `spec`'s steps as one compiled loop (`crate::steps`), when the native engine is
    /// selected and the loop compiles. The caller has checked the slots and the buffer.
    pub(crate) fn steps_native(
        &self,
        spec: &crate::steps::StepSpec,
        slots: &mut [f64],
        acc: &mut [f64],
        (n, h): (u64, f64),
        atmospheres: &[Atmosphere],
    ) -> Option<crate::steps::Taken> {
        // SAFETY: `StepSpec::run` checked that every slot of the code and the spec is in
        // `slots` and that `acc` holds the spec's accumulators.
        unsafe { self.steps_at(false, slots.as_mut_ptr().cast(), acc.as_mut_ptr().cast(), spec, (n, h), atmospheres) }
    }

    /// [`Code::steps_native`] over lanes.
    pub(crate) fn steps_native_lanes(
        &self,
        spec: &crate::steps::StepSpec,
        slots: &mut [Lane],
        acc: &mut [Lane],
        (n, h): (u64, f64),
        atmospheres: &[Atmosphere],
    ) -> Option<crate::steps::Taken> {
        // SAFETY: as in `steps_native`.
        unsafe { self.steps_at(true, slots.as_mut_ptr().cast(), acc.as_mut_ptr().cast(), spec, (n, h), atmospheres) }
    }

    /// # Safety
    /// `s` and `acc` cover the code's and the spec's slots and accumulators, in lanes or not.
    unsafe fn steps_at(
        &self,
        lanes: bool,
        s: *mut u8,
        acc: *mut u8,
        spec: &crate::steps::StepSpec,
        (n, h): (u64, f64),
        atmospheres: &[Atmosphere],
    ) -> Option<crate::steps::Taken> {
        #[cfg(feature = "native")]
        if Engine::current() == Engine::Native {
            let shape = if lanes { crate::native::Shape::Lanes } else { crate::native::Shape::Scalar };
            let f = self.native.steps(shape, spec, &self.ops, &self.tables, self.outside.as_deref())?;
            return Some(unsafe { f.run_steps(s, acc, n, h, &self.tables, atmospheres) });
        }
        let _ = (lanes, s, acc, spec, n, h, atmospheres);
        None
    }
}

/// [`run_ops`] over lanes.
///
/// # Safety
/// Every slot `ops` (and the bodies of the solves they name) touches is in bounds of `s`.
#[inline]
unsafe fn run_ops_lanes(ops: &[Op], t: &Tables, s: *mut Lane, atmospheres: &[Atmosphere]) {
    {
        let get = |i: u32| unsafe { *s.add(i as usize) };
        let set = |i: u32, v: Lane| unsafe { *s.add(i as usize) = v };
        // The slot the op before wrote: the register forms read it.
        let mut prev = 0;
        macro_rules! lanes {
            ($d:expr, $x:ident, $body:expr) => {{
                let mut r = [0.0; LANES];
                for l in 0..LANES {
                    let $x = l;
                    r[l] = $body;
                }
                set($d, r);
                prev = $d;
            }};
        }

        for op in ops {
            match *op {
                Op::Add(d, a, b) => {
                    let (x, y) = (get(a), get(b));
                    lanes!(d, l, x[l] + y[l])
                }
                Op::Sub(d, a, b) => {
                    let (x, y) = (get(a), get(b));
                    lanes!(d, l, x[l] - y[l])
                }
                Op::Mul(d, a, b) => {
                    let (x, y) = (get(a), get(b));
                    lanes!(d, l, x[l] * y[l])
                }
                Op::Div(d, a, b) => {
                    let (x, y) = (get(a), get(b));
                    lanes!(d, l, x[l] / y[l])
                }
                Op::Un(Un::Sqrt, d, a) => {
                    let x = get(a);
                    lanes!(d, l, x[l].sqrt())
                }
                Op::Un(f, d, a) => {
                    let x = get(a);
                    lanes!(d, l, un(f, x[l]))
                }
                Op::Bin(f, d, a, b) => {
                    let (x, y) = (get(a), get(b));
                    lanes!(d, l, bin(f, x[l], y[l]))
                }
                Op::Select(d, c, t, e) => {
                    let (c, t, e) = (get(c), get(t), get(e));
                    lanes!(d, l, if c[l] != 0.0 { t[l] } else { e[l] })
                }
                Op::Atmo(d, atm, q, h) => {
                    let x = get(h);
                    lanes!(d, l, atmospheres[atm as usize].eval(q as usize, x[l]))
                }
                Op::CmpSelect(f, d, x, y, t, e) => {
                    let (x, y, t, e) = (get(x), get(y), get(t), get(e));
                    lanes!(d, l, if compare(f, x[l], y[l]) { t[l] } else { e[l] })
                }
                // Lanes normally run unfused code (see `Program::lane_code`); the register
                // forms read the previous op's slot, which holds the same value.
                Op::AddR(d, c) | Op::MulR(d, c) | Op::SubRC(d, c) | Op::SubCR(d, c) | Op::DivRC(d, c) | Op::DivCR(d, c) => {
                    let (r, y) = (get(prev), get(c));
                    match *op {
                        Op::AddR(..) => lanes!(d, l, r[l] + y[l]),
                        Op::MulR(..) => lanes!(d, l, r[l] * y[l]),
                        Op::SubRC(..) => lanes!(d, l, r[l] - y[l]),
                        Op::SubCR(..) => lanes!(d, l, y[l] - r[l]),
                        Op::DivRC(..) => lanes!(d, l, r[l] / y[l]),
                        _ => lanes!(d, l, y[l] / r[l]),
                    }
                }
                Op::SquareR(d) => {
                    let r = get(prev);
                    lanes!(d, l, r[l] * r[l])
                }
                Op::SqrtR(d) => {
                    let r = get(prev);
                    lanes!(d, l, r[l].sqrt())
                }
                Op::MulR2(d1, c1, d2, c2) => {
                    let (r, y) = (get(prev), get(c1));
                    let mut v = [0.0; LANES];
                    for l in 0..LANES {
                        v[l] = r[l] * y[l];
                    }
                    set(d1, v);
                    let y = get(c2);
                    lanes!(d2, l, v[l] * y[l])
                }
                Op::CmpSelectR(f, d, y, o, r_then) => {
                    let (r, y, o) = (get(prev), get(y), get(o));
                    lanes!(d, l, if compare(f, r[l], y[l]) == r_then { r[l] } else { o[l] })
                }
                Op::Solve(..) | Op::Interp(..) => {
                    // SAFETY: the caller's bounds cover the solve's body and the table's slots.
                    prev = unsafe { rare_op_lanes(op, t, s, atmospheres) };
                }
            }
        }
    }
}

#[inline(always)]
pub fn un(f: Un, x: f64) -> f64 {
    match f {
        Un::Neg => -x,
        Un::Abs => x.abs(),
        Un::Sqrt => x.sqrt(),
        Un::Cbrt => x.cbrt(),
        Un::Sin => x.sin(),
        Un::Cos => x.cos(),
        Un::Tan => x.tan(),
        Un::Asin => x.asin(),
        Un::Acos => x.acos(),
        Un::Atan => x.atan(),
        Un::Exp => x.exp(),
        Un::Ln => x.ln(),
        Un::Log10 => x.log10(),
        Un::Floor => x.floor(),
        Un::Ceil => x.ceil(),
        Un::Round => x.round(),
        Un::Sign => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                x
            }
        }
        Un::Sind => sind(x),
        Un::Cosd => cosd(x),
        Un::Tand => sind(x) / cosd(x),
        Un::Atand => (180.0 / std::f64::consts::PI) * x.atan(),
        Un::Sinh => x.sinh(),
        Un::Cosh => x.cosh(),
        Un::Tanh => x.tanh(),
        Un::Not => b(x == 0.0),
        Un::IsNan => b(x.is_nan()),
    }
}

#[inline(always)]
fn b(v: bool) -> f64 {
    if v {
        1.0
    } else {
        0.0
    }
}

/// `min`/`max` propagate NaN (unlike `f64::min`), so a NaN never hides behind a clamp.
#[inline(always)]
pub fn bin(f: Bin, x: f64, y: f64) -> f64 {
    match f {
        Bin::Add => x + y,
        Bin::Sub => x - y,
        Bin::Mul => x * y,
        Bin::Div => x / y,
        // Squares are exact products (as LLVM assumes when it folds `powf(x, 2.0)`), and the
        // fast path matters: squares are the most common power in rotor models.
        Bin::Pow => {
            if y == 2.0 {
                x * x
            } else {
                x.powf(y)
            }
        }
        Bin::Min => {
            if x.is_nan() || y.is_nan() {
                f64::NAN
            } else if y < x {
                y
            } else {
                x
            }
        }
        Bin::Max => {
            if x.is_nan() || y.is_nan() {
                f64::NAN
            } else if y > x {
                y
            } else {
                x
            }
        }
        Bin::Atan2 => x.atan2(y),
        Bin::Hypot => x.hypot(y),
        Bin::Lt => b(x < y),
        Bin::Le => b(x <= y),
        Bin::Gt => b(x > y),
        Bin::Ge => b(x >= y),
        Bin::Eq => b(x == y),
        Bin::Ne => b(x != y),
        Bin::And => b(x != 0.0 && y != 0.0),
        Bin::Or => b(x != 0.0 || y != 0.0),
    }
}

/// `x` degrees as (quarter turns mod 4, remainder in radians), reducing by whole quarter
/// turns first so that multiples of 90 degrees are exact (MATLAB's `sind` / `cosd`).
fn quarter_turns(x: f64) -> Option<(i64, f64)> {
    if !x.is_finite() {
        return None;
    }
    // Whole turns first, exactly (fmod is exact): for huge x, x / 90 loses the quarter and
    // the i64 cast below would saturate.
    let x = x % 360.0;
    let n = (x / 90.0).round();
    let r = x - n * 90.0;
    Some(((n as i64).rem_euclid(4), std::f64::consts::PI / 180.0 * r))
}

/// Zeros of sind and cosd are +0, never -0.
fn positive_zero(v: f64) -> f64 {
    if v == 0.0 {
        0.0
    } else {
        v
    }
}

/// Sine of `x` degrees, exact at multiples of 90.
pub fn sind(x: f64) -> f64 {
    let Some((q, rad)) = quarter_turns(x) else { return f64::NAN };
    positive_zero(match q {
        0 => rad.sin(),
        1 => rad.cos(),
        2 => -rad.sin(),
        _ => -rad.cos(),
    })
}

/// Cosine of `x` degrees, exact at multiples of 90.
pub fn cosd(x: f64) -> f64 {
    let Some((q, rad)) = quarter_turns(x) else { return f64::NAN };
    positive_zero(match q {
        0 => rad.cos(),
        1 => -rad.sin(),
        2 => -rad.cos(),
        _ => rad.sin(),
    })
}

/// Human-readable listing of compiled code (snapshotted, so compiler changes show in review).
/// One instruction per line; `_` is the result of the one before, read from the register.
pub fn disassemble(code: &Code, name: &dyn Fn(u32) -> String) -> String {
    let mut out = String::new();
    for op in code.ops() {
        let n = |s: u32| name(s);
        let line = match *op {
            Op::Add(d, a, c) => format!("{} = Add {} {}", n(d), n(a), n(c)),
            Op::Sub(d, a, c) => format!("{} = Sub {} {}", n(d), n(a), n(c)),
            Op::Mul(d, a, c) => format!("{} = Mul {} {}", n(d), n(a), n(c)),
            Op::Div(d, a, c) => format!("{} = Div {} {}", n(d), n(a), n(c)),
            Op::Bin(f, d, a, c) => format!("{} = {:?} {} {}", n(d), f, n(a), n(c)),
            Op::Un(f, d, a) => format!("{} = {:?} {}", n(d), f, n(a)),
            Op::Select(d, c, t, e) => format!("{} = if {} then {} else {}", n(d), n(c), n(t), n(e)),
            Op::Atmo(d, atm, q, h) => format!("{} = atmosphere#{atm}.q{q}({})", n(d), n(h)),
            Op::CmpSelect(f, d, x, y, t, e) => format!("{} = if {:?} {} {} then {} else {}", n(d), f, n(x), n(y), n(t), n(e)),
            Op::AddR(d, c) => format!("{} = Add _ {}", n(d), n(c)),
            Op::SubRC(d, c) => format!("{} = Sub _ {}", n(d), n(c)),
            Op::SubCR(d, c) => format!("{} = Sub {} _", n(d), n(c)),
            Op::MulR(d, c) => format!("{} = Mul _ {}", n(d), n(c)),
            Op::DivRC(d, c) => format!("{} = Div _ {}", n(d), n(c)),
            Op::DivCR(d, c) => format!("{} = Div {} _", n(d), n(c)),
            Op::SquareR(d) => format!("{} = Square _", n(d)),
            Op::SqrtR(d) => format!("{} = Sqrt _", n(d)),
            Op::MulR2(d1, c1, d2, c2) => format!("{} = Mul _ {} ; {} = Mul _ {}", n(d1), n(c1), n(d2), n(c2)),
            Op::CmpSelectR(f, d, y, o, r_then) => {
                let (t, e) = if r_then { ("_".to_string(), n(o)) } else { (n(o), "_".to_string()) };
                format!("{} = if {:?} _ {} then {t} else {e}", n(d), f, n(y))
            }
            Op::Interp(i, d) => {
                let ip = &code.tables.interps[i as usize];
                match ip.y {
                    None => format!("{} = interp#{i}({}) over {} points", n(d), n(ip.x), ip.xs.len()),
                    Some(y) => format!("{} = interp#{i}({}, {}) over {} x {} points", n(d), n(ip.x), n(y), ip.xs.len(), ip.ys.len()),
                }
            }
            Op::Solve(i, d) => {
                let sv = &code.tables.solves[i as usize];
                let how = match sv.method {
                    Method::Bracket { lo, hi } => format!("in [{}, {}]", n(lo), n(hi)),
                    Method::Newton { guess, deriv } => format!("from {} (derivative {})", n(guess), n(deriv)),
                };
                let body = disassemble(&Code::with_tables(sv.body.clone(), std::sync::Arc::clone(&code.tables)), name);
                let body: String = body.lines().map(|l| format!("    {l}\n")).collect();
                format!(
                    "{} = solve {} {how} for {} = 0, {} iterations at most:\n{}",
                    n(d),
                    n(sv.unknown),
                    n(sv.residual),
                    sv.max_iter,
                    body.trim_end()
                )
            }
        };
        out.push_str(&line);
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degree_trig_is_exact_at_quarter_turns() {
        assert_eq!(sind(180.0), 0.0);
        assert!(sind(180.0).is_sign_positive() && sind(-180.0).is_sign_positive() && sind(540.0).is_sign_positive());
        assert_eq!(sind(90.0), 1.0);
        assert_eq!(sind(-90.0), -1.0);
        assert_eq!(cosd(90.0), 0.0);
        assert_eq!(cosd(-100.0), (std::f64::consts::PI / 180.0 * -10.0).sin());
        assert_eq!(un(Un::Atand, f64::INFINITY), 90.0);
        // Huge arguments reduce by whole turns exactly: 1e21 = 280 and 1e300 = 0 (mod 360).
        assert_eq!(sind(1e21), sind(280.0));
        assert_eq!(sind(-1e21), sind(-280.0));
        assert_eq!(cosd(1e300), cosd(1e300 % 360.0));
        assert!((sind(1e17) - sind(1e17 % 360.0)).abs() < 1e-15);
    }

    /// The side-by-side searches of lanes find the segments one search finds: knots, points
    /// between, both ends, outside, NaN, repeated knots, tables of 2 to 40 points, 2-D.
    #[test]
    fn interpolation_in_lanes_gives_each_lane_the_scalar_bits() {
        for n in [2usize, 3, 5, 17, 40] {
            let mut xs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).powf(1.3) - 3.0).collect();
            if n > 4 {
                xs[3] = xs[2];
            }
            let z: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 1.37).sin()).collect();
            let probes: Vec<f64> = xs
                .iter()
                .flat_map(|&x| [x, x + 1e-3, x - 1e-12])
                .chain([xs[0] - 1.0, xs[n - 1] + 1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0])
                .collect();
            for ys in [vec![], vec![0.5], vec![0.0, 1.0]] {
                let ip = Interp {
                    xs: xs.clone().into(),
                    ys: ys.clone().into(),
                    z: z[..n * ys.len().max(1)].into(),
                    x: 0,
                    y: Some(1),
                    status: 2,
                    info: 3,
                };
                for chunk in probes.chunks(LANES) {
                    let mut x = [0.0; LANES];
                    x[..chunk.len()].copy_from_slice(chunk);
                    let y: Lane = std::array::from_fn(|l| [0.5, 0.25, 1.5, f64::NAN][l % 4]);
                    let (v, st, at) = ip.eval_lanes(|k| if k == 0 { x } else { y });
                    for l in 0..LANES {
                        let (v1, s1, a1) = ip.eval(|k| if k == 0 { x[l] } else { y[l] });
                        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
                        assert!(same(v[l], v1) && same(st[l], s1) && same(at[l], a1), "n {n}, ys {ys:?}, x {}", x[l]);
                    }
                }
            }
        }
    }

    #[test]
    fn min_max_propagate_nan() {
        assert!(bin(Bin::Max, f64::NAN, 0.0).is_nan());
        assert_eq!(bin(Bin::Min, 2.0, 1.0), 1.0);
    }

    #[test]
    fn schedule_keeps_the_order_of_code_that_reads_a_slot_before_writing_it() {
        // Slot 2 is read (its value from the previous run) before it is written.
        let ops = vec![Op::Add(3, 2, 0), Op::Mul(2, 0, 1), Op::Add(4, 2, 1)];
        assert_eq!(schedule(ops.clone(), &NO_TABLES), ops);
        // In single-assignment form, a reader of the last result moves up behind it.
        let ops = vec![Op::Mul(2, 0, 0), Op::Add(3, 1, 1), Op::Sub(4, 2, 1)];
        assert_eq!(schedule(ops, &NO_TABLES), vec![Op::Mul(2, 0, 0), Op::Sub(4, 2, 1), Op::Add(3, 1, 1)]);
    }
}
