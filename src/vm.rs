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

/// One instruction (16 bytes). The four arithmetic operators have their own variants so the
/// dispatch is one `match`, not two.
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
    /// A chain of arithmetic ops fused by [`fuse`]: `v = a k b`, then each link
    /// `v = v k c` (or `c k v`), then `d = v`; the intermediates are never stored (each
    /// was read by the next link only). (k, d, a, b, first link, number of links)
    Chain(Arith, u32, u32, u32, u32, u16),
    /// A comparison read only by the select after it, fused: `d = if x f y then t else e`.
    CmpSelect(Bin, u32, u32, u32, u32, u32),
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
    fn max_slot(&self) -> u32 {
        match *self {
            Op::Add(d, a, b) | Op::Sub(d, a, b) | Op::Mul(d, a, b) | Op::Div(d, a, b) | Op::Bin(_, d, a, b) => d.max(a).max(b),
            Op::Un(_, d, a) => d.max(a),
            Op::Select(d, c, t, e) => d.max(c).max(t).max(e),
            Op::Atmo(d, _, _, h) => d.max(h),
            Op::Chain(_, d, a, b, _, _) => d.max(a).max(b),
            Op::CmpSelect(_, d, x, y, t, e) => d.max(x).max(y).max(t).max(e),
        }
    }
}

/// One link of a fused chain: `v = v k c` when `left`, else `v = c k v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    pub k: Arith,
    pub left: bool,
    pub c: u32,
}

/// The four arithmetic operators, for fused ops.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arith {
    Add,
    Sub,
    Mul,
    Div,
    /// `v * v` (only as a chain link; its operand is ignored).
    Square,
    /// `sqrt(v)` (only as a chain link; its operand is ignored).
    Sqrt,
}

#[inline(always)]
pub fn arith(k: Arith, x: f64, y: f64) -> f64 {
    match k {
        Arith::Add => x + y,
        Arith::Sub => x - y,
        Arith::Mul => x * y,
        Arith::Div => x / y,
        Arith::Square => x * x,
        Arith::Sqrt => x.sqrt(),
    }
}

fn as_arith(op: &Op) -> Option<(Arith, u32, u32, u32)> {
    match *op {
        Op::Add(d, a, b) => Some((Arith::Add, d, a, b)),
        Op::Sub(d, a, b) => Some((Arith::Sub, d, a, b)),
        Op::Mul(d, a, b) => Some((Arith::Mul, d, a, b)),
        Op::Div(d, a, b) => Some((Arith::Div, d, a, b)),
        _ => None,
    }
}

/// The slots an op reads (for an unfused op; chains are built after this is needed).
pub fn reads(op: &Op) -> Vec<u32> {
    match *op {
        Op::Add(_, a, b) | Op::Sub(_, a, b) | Op::Mul(_, a, b) | Op::Div(_, a, b) | Op::Bin(_, _, a, b) => vec![a, b],
        Op::Un(_, _, a) => vec![a],
        Op::Select(_, c, t, e) => vec![c, t, e],
        Op::Atmo(_, _, _, h) => vec![h],
        Op::Chain(_, _, a, b, _, _) => vec![a, b],
        Op::CmpSelect(_, _, x, y, t, e) => vec![x, y, t, e],
    }
}

/// Peephole fusion: a run of arithmetic ops in which each result is read exactly once, by
/// the very next op, becomes one chain, so the intermediates stay in a register instead of
/// a store and a load on the critical path. Same operations in the same order, so the
/// results are bit-identical. `reads_elsewhere(slot)` counts the slot's reads outside `ops`
/// (other code, outputs, rates, states); such slots are never fused away.
pub fn fuse(ops: Vec<Op>, reads_elsewhere: &dyn Fn(u32) -> usize) -> Code {
    let mut count = std::collections::HashMap::<u32, usize>::new();
    for op in &ops {
        for r in reads(op) {
            *count.entry(r).or_default() += 1;
        }
    }
    // t is read only by the next op (twice if that op squares it) and nowhere else.
    let single = |t: u32| matches!(count.get(&t).copied().unwrap_or(0), 1 | 2) && reads_elsewhere(t) == 0;
    let mut out = Vec::with_capacity(ops.len());
    let mut links: Vec<Link> = Vec::new();
    let mut i = 0;
    while i < ops.len() {
        if let (Op::Bin(f, c, x, y), Some(Op::Select(d, c2, t, e))) = (ops[i], ops.get(i + 1).copied()) {
            let compare = matches!(f, Bin::Lt | Bin::Le | Bin::Gt | Bin::Ge | Bin::Eq | Bin::Ne);
            if compare && c2 == c && t != c && e != c && count.get(&c).copied() == Some(1) && reads_elsewhere(c) == 0 {
                out.push(Op::CmpSelect(f, d, x, y, t, e));
                i += 2;
                continue;
            }
        }
        let Some((k0, mut t, a, b)) = as_arith(&ops[i]) else {
            out.push(ops[i]);
            i += 1;
            continue;
        };
        let start = links.len();
        let mut j = i + 1;
        while j < ops.len() && single(t) {
            if let Op::Un(Un::Sqrt, d, x) = ops[j] {
                if x != t || count.get(&t).copied() != Some(1) {
                    break;
                }
                links.push(Link { k: Arith::Sqrt, left: true, c: t });
                t = d;
                j += 1;
                continue;
            }
            let Some((k, d, x, y)) = as_arith(&ops[j]) else { break };
            if k == Arith::Mul && x == t && y == t {
                // A square reads t twice; those must be all of its reads.
                if count.get(&t).copied() != Some(2) {
                    break;
                }
                links.push(Link { k: Arith::Square, left: true, c: t });
                t = d;
                j += 1;
                continue;
            }
            if (x == t) == (y == t) || count.get(&t).copied() != Some(1) {
                break;
            }
            let (left, c) = if x == t { (true, y) } else { (false, x) };
            links.push(Link { k, left, c });
            t = d;
            j += 1;
        }
        let n = links.len() - start;
        if n == 0 || n > u16::MAX as usize {
            links.truncate(start);
            out.push(ops[i]);
            i += 1;
        } else {
            out.push(Op::Chain(k0, t, a, b, start as u32, n as u16));
            i = j;
        }
    }
    Code::with_links(out, links)
}

/// A list of ops with the highest slot it touches, so a run checks the slot vector once
/// instead of at every access.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Code {
    ops: Vec<Op>,
    links: Vec<Link>,
    /// One past the highest slot index used (0 when empty).
    needs: usize,
}

impl Code {
    pub fn new(ops: Vec<Op>) -> Code {
        Code::with_links(ops, Vec::new())
    }
    fn with_links(ops: Vec<Op>, links: Vec<Link>) -> Code {
        for op in &ops {
            if let Op::Chain(_, _, _, _, start, n) = *op {
                assert!(start as usize + n as usize <= links.len(), "chain links out of range");
            }
        }
        let needs = ops.iter().map(|o| o.max_slot() as usize + 1).chain(links.iter().map(|l| l.c as usize + 1)).max().unwrap_or(0);
        Code { ops, links, needs }
    }
    pub fn links(&self) -> &[Link] {
        &self.links
    }
    pub fn ops(&self) -> &[Op] {
        &self.ops
    }
    pub fn len(&self) -> usize {
        self.ops.len()
    }
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// Runs the code over `slots`. Hot: called once per step.
    #[inline]
    pub fn run(&self, slots: &mut [f64], atmospheres: &[Atmosphere]) {
        assert!(slots.len() >= self.needs, "slot vector too short for this code");
        let s = slots.as_mut_ptr();
        // SAFETY: every index in `ops` is below `self.needs` (computed in `new`, the only
        // constructor), and `slots.len() >= self.needs` was just checked.
        let get = |i: u32| unsafe { *s.add(i as usize) };
        let set = |i: u32, v: f64| unsafe { *s.add(i as usize) = v };
        for op in &self.ops {
            match *op {
                Op::Add(d, a, b) => set(d, get(a) + get(b)),
                Op::Sub(d, a, b) => set(d, get(a) - get(b)),
                Op::Mul(d, a, b) => set(d, get(a) * get(b)),
                Op::Div(d, a, b) => set(d, get(a) / get(b)),
                Op::Un(f, d, a) => set(d, un(f, get(a))),
                Op::Bin(f, d, a, b) => set(d, bin(f, get(a), get(b))),
                Op::Select(d, c, t, e) => set(d, if get(c) != 0.0 { get(t) } else { get(e) }),
                Op::Atmo(d, atm, q, h) => set(d, atmospheres[atm as usize].eval(q as usize, get(h))),
                Op::CmpSelect(f, d, x, y, t, e) => {
                    let (x, y) = (get(x), get(y));
                    let cond = match f {
                        Bin::Lt => x < y,
                        Bin::Le => x <= y,
                        Bin::Gt => x > y,
                        Bin::Ge => x >= y,
                        Bin::Eq => x == y,
                        _ => x != y,
                    };
                    set(d, if cond { get(t) } else { get(e) })
                }
                Op::Chain(k, d, a, b, start, n) => {
                    let mut v = arith(k, get(a), get(b));
                    // SAFETY of the indexing: checked in `with_links`.
                    for l in &self.links[start as usize..start as usize + n as usize] {
                        v = if l.left { arith(l.k, v, get(l.c)) } else { arith(l.k, get(l.c), v) };
                    }
                    set(d, v)
                }
            }
        }
    }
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
        assert!(slots.len() >= self.needs, "slot vector too short for this code");
        let s = slots.as_mut_ptr();
        // SAFETY: as in `run`: every index is below `self.needs <= slots.len()`.
        let get = |i: u32| unsafe { *s.add(i as usize) };
        let set = |i: u32, v: Lane| unsafe { *s.add(i as usize) = v };
        macro_rules! lanes {
            ($d:expr, $x:ident, $body:expr) => {{
                let mut r = [0.0; LANES];
                for l in 0..LANES {
                    let $x = l;
                    r[l] = $body;
                }
                set($d, r);
            }};
        }
        for op in &self.ops {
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
                    lanes!(d, l, if bin(f, x[l], y[l]) != 0.0 { t[l] } else { e[l] })
                }
                Op::Chain(k, d, a, b, start, n) => {
                    // Lanes normally run unfused code (see `Program::lane_code`); this is
                    // the correct, slower fallback.
                    let (x, y) = (get(a), get(b));
                    let mut v = [0.0; LANES];
                    for l in 0..LANES {
                        v[l] = arith(k, x[l], y[l]);
                    }
                    for link in &self.links[start as usize..start as usize + n as usize] {
                        let c = get(link.c);
                        for l in 0..LANES {
                            v[l] = if link.left { arith(link.k, v[l], c[l]) } else { arith(link.k, c[l], v[l]) };
                        }
                    }
                    set(d, v)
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
pub fn disassemble(code: &Code, name: &dyn Fn(u32) -> String) -> String {
    let mut out = String::new();
    for op in code.ops() {
        let line = match *op {
            Op::Add(d, a, c) => format!("{} = Add {} {}", name(d), name(a), name(c)),
            Op::Sub(d, a, c) => format!("{} = Sub {} {}", name(d), name(a), name(c)),
            Op::Mul(d, a, c) => format!("{} = Mul {} {}", name(d), name(a), name(c)),
            Op::Div(d, a, c) => format!("{} = Div {} {}", name(d), name(a), name(c)),
            Op::Bin(f, d, a, c) => format!("{} = {:?} {} {}", name(d), f, name(a), name(c)),
            Op::Un(f, d, a) => format!("{} = {:?} {}", name(d), f, name(a)),
            Op::Select(d, c, t, e) => format!("{} = if {} then {} else {}", name(d), name(c), name(t), name(e)),
            Op::Atmo(d, atm, q, h) => format!("{} = atmosphere#{atm}.q{q}({})", name(d), name(h)),
            Op::CmpSelect(f, d, x, y, t, e) => format!("{} = if {:?} {} {} then {} else {}", name(d), f, name(x), name(y), name(t), name(e)),
            Op::Chain(k, d, a, b, start, n) => {
                let mut e = format!("{:?} {} {}", k, name(a), name(b));
                for l in &code.links()[start as usize..start as usize + n as usize] {
                    e = match (l.k, l.left) {
                        (Arith::Square | Arith::Sqrt, _) => format!("{:?} ({e})", l.k),
                        (_, true) => format!("{:?} ({e}) {}", l.k, name(l.c)),
                        (_, false) => format!("{:?} {} ({e})", l.k, name(l.c)),
                    };
                }
                format!("{} = {e}", name(d))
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
    }

    #[test]
    fn min_max_propagate_nan() {
        assert!(bin(Bin::Max, f64::NAN, 0.0).is_nan());
        assert_eq!(bin(Bin::Min, 2.0, 1.0), 1.0);
    }
}
