//! Unit expressions (`kg/m^3`, `Pa*s`, `degC`) to their SI scale, offset and dimension: for
//! units written in the language and for unit text from outside it (CSV column headers).

use crate::diag::{Diagnostic, FileId};
use crate::syntax::ast::{UnitExpr, UnitKind};
use crate::units::{self, Unit};

/// Converts a unit expression to its SI scale and dimension.
pub fn unit_value(u: &UnitExpr) -> Result<Unit, Diagnostic> {
    fn go(u: &UnitExpr, top: bool) -> Result<Unit, Diagnostic> {
        let combine_err = |span| {
            Diagnostic::error("E0331", "temperature scales with an offset (degC, degF) cannot be combined with other units")
                .at(span)
                .hint("use K for temperature differences and in compound units")
        };
        Ok(match &u.kind {
            UnitKind::One => Unit::one(),
            UnitKind::Symbol(s) => {
                let Some(v) = units::lookup_unit(s) else {
                    let mut d = Diagnostic::error("E0330", format!("unknown unit `{s}`")).at(u.span).label("not a unit rdaa knows");
                    d = match units::suggest_unit(s) {
                        Some(x) => d.hint(format!("did you mean `{x}`? (if `{s}` is a name, write `(value) / {s}` or put the unit in brackets)")),
                        None => d.hint(format!("see `rdaa units` for the list; if `{s}` is a name, a unit directly after a number swallows `/ {s}`: write `(2 m) / {s}`")),
                    };
                    return Err(d);
                };
                if v.offset != 0.0 && !top {
                    return Err(combine_err(u.span));
                }
                v
            }
            UnitKind::Pow(b, r) => {
                let b = go(b, false)?;
                let d = b.dim.pow(*r).ok_or_else(|| exponent_overflow(u.span))?;
                Unit { dim: d, scale: b.scale.powf(r.to_f64()), offset: 0.0 }
            }
            UnitKind::Mul(a, b) | UnitKind::Div(a, b) => {
                let (x, y) = (go(a, false)?, go(b, false)?);
                let div = matches!(u.kind, UnitKind::Div(..));
                let d = if div { x.dim.div(&y.dim) } else { x.dim.mul(&y.dim) };
                let d = d.ok_or_else(|| exponent_overflow(u.span))?;
                Unit { dim: d, scale: if div { x.scale / y.scale } else { x.scale * y.scale }, offset: 0.0 }
            }
        })
    }
    go(u, true)
}

/// Parses unit text from outside the language (CSV headers): `kg/m^3`, `Pa*s`, `degC`.
pub fn parse_unit_text(text: &str) -> Result<Unit, String> {
    let e = crate::syntax::parse_unit(FileId(u32::MAX), text).map_err(|_| format!("`{text}` is not a unit expression"))?;
    unit_value(&e).map_err(|d| d.message)
}

/// E0316: a dimension whose exponent no longer fits (beyond ±2^31, or a fraction with such a
/// denominator): a power applied again and again, not physics.
pub fn exponent_overflow(span: crate::diag::Span) -> Diagnostic {
    Diagnostic::error("E0316", "dimension exponent overflow")
        .at(span)
        .label("the exponents of this dimension do not fit in 32 bits")
        .hint("a dimension is a product of powers of m, kg, s, ...; check for a power raised again and again (`(x^1000)^1000`)")
}
