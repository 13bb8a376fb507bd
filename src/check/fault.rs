//! Run-time failures that a program reports where they happen: a solve that finds no root,
//! an interpolation outside its table. Each site owns a status slot (0 while all is well)
//! and two slots of numbers for the message; the step loop of a program that has sites
//! checks them after each code list runs.

use super::expr::SolveSite;
use crate::diag::{Diagnostic, Span};
use crate::numfmt::shortest;
use crate::units::Dim;

/// An interpolation: where, and the table's range on each axis (SI) for the message.
#[derive(Clone, Debug, PartialEq)]
pub struct InterpSite {
    pub span: Span,
    pub status: u32,
    pub info: u32,
    pub x: (f64, f64, Dim),
    pub y: Option<(f64, f64, Dim)>,
    /// The table's axes are written in the call: its range is a limit set on purpose (a
    /// module's check of an input), not data to extend.
    pub written: bool,
}

/// A site and the stages through which its model was inlined, innermost first (`model`
/// used at `span`), so a failure inside a module names the stage that used it.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultSite {
    pub kind: FaultKind,
    pub via: Vec<(String, Span)>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum FaultKind {
    Solve(SolveSite),
    Interp(InterpSite),
    /// A value bound to an `int` declaration: status 1 when it is not a whole number.
    Whole {
        span: Span,
        name: String,
        status: u32,
        info: u32,
    },
}

impl FaultSite {
    pub fn new(kind: FaultKind) -> FaultSite {
        FaultSite { kind, via: Vec::new() }
    }
    pub fn status(&self) -> u32 {
        match &self.kind {
            FaultKind::Solve(s) => s.status,
            FaultKind::Interp(s) => s.status,
            FaultKind::Whole { status, .. } => *status,
        }
    }
    pub fn info(&self) -> [u32; 2] {
        match &self.kind {
            FaultKind::Solve(s) => s.info,
            FaultKind::Interp(s) => [s.info, s.info],
            FaultKind::Whole { info, .. } => [*info, *info],
        }
    }
    /// The diagnostic for status `code` with the numbers `info`, `when` naming the case,
    /// leg and step, and a note at each stage its model was used through. None for a code
    /// that is not a failure.
    pub fn diagnostic(&self, code: f64, info: [f64; 2], when: &str) -> Option<Diagnostic> {
        let d = self.kind.diagnostic(code, info, when)?;
        Some(self.via.iter().fold(d, |d, (model, at)| d.note(*at, format!("in `{model}`, used here"))))
    }
}

impl FaultKind {
    fn diagnostic(&self, code: f64, info: [f64; 2], when: &str) -> Option<Diagnostic> {
        match self {
            FaultKind::Solve(s) => crate::solver::Failure::from_code(code, info[0], info[1]).map(|why| super::solve::failure(s, why, when)),
            FaultKind::Interp(s) => Some(outside_table(s, code, info[0], when)),
            FaultKind::Whole { span, name, .. } => Some(
                Diagnostic::error("E0486", format!("`{name}` is an int, and is {} {when}", shortest(info[0])))
                    .at(*span)
                    .hint("an int counts things (blades, rotors, cells): compute or sweep whole numbers"),
            ),
        }
    }
}

/// E0485: an interpolation at a point outside its table (`code` 1/2 below/above in x, 3/4
/// in y).
pub fn outside_table(s: &InterpSite, code: f64, at: f64, when: &str) -> Diagnostic {
    let ((lo, hi, dim), axis) = if code >= 3.0 { (s.y.expect("a 2-D table"), "second") } else { (s.x, "first") };
    let with = |v: f64| if dim.is_none() { shortest(v) } else { format!("{} {dim}", shortest(v)) };
    let side = if code == 1.0 || code == 3.0 { "below" } else { "above" };
    let d = Diagnostic::error("E0485", format!("interpolation outside its table {when}")).at(s.span).label(format!(
        "the {axis} coordinate is {}, {side} the table's range {} to {}",
        with(at),
        with(lo),
        with(hi)
    ));
    if s.written {
        return d.hint("this table's range is written on the line, a limit set on purpose (in a module, a check of its input: the comment on the line says why); change the input, or widen the range if the limit is yours");
    }
    d.hint("extend the table, or clamp the point explicitly: `interp(clamp(x, xs[0], xs[len(xs) - 1]), xs, ys)`")
}
