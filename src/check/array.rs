//! Fixed-length arrays: `[a, b, c]`, `linspace(a, b, n)`, `a[i]`, element-wise arithmetic
//! and functions, reductions, and user functions mapped over arrays.
//!
//! An array exists only while checking: it is a list of scalar values (each a constant or a
//! slot with its own variability), so element-wise code is ordinary register code, constants
//! fold per element, and value numbering shares what two elements compute alike. Lengths
//! are known when the model is checked; the VM never sees an array.

use super::expr::{fits, mismatch, Builder, Operand, Ty, Val, Var};
use crate::diag::{Diagnostic, Span};
use crate::syntax::ast::Expr;
use crate::syntax::lower::MAX_ARRAY_LEN;
use crate::units::Dim;
use crate::vm::Bin;

/// Functions of whole arrays (listed by `rdaa units` with the built-ins).
pub static ARRAY_FUNCTIONS: &[(&str, &str)] = &[
    ("linspace", "linspace(a, b, n): n evenly spaced values from a to b (both included)"),
    ("fill", "fill(x, n): n copies of x"),
    ("sum", "sum(a): the sum of the elements, in order"),
    ("mean", "mean(a): the sum divided by the length"),
    ("trapz", "trapz(y, x): the trapezoid-rule integral of y over x"),
    ("len", "len(a): the length, a dimensionless constant"),
    ("min", "min(a): the smallest element (NaN if any is NaN)"),
    ("max", "max(a): the largest element (NaN if any is NaN)"),
];

/// Whether a call is one of the array functions: by name, and for `min` and `max` only
/// with one array argument (with more arguments they are the element-wise built-ins).
pub fn is_array_function(name: &str, vals: &[Option<Val>]) -> bool {
    match name {
        "min" | "max" => vals.len() == 1 && vals[0].is_some_and(|v| v.ty.array_len().is_some()),
        _ => ARRAY_FUNCTIONS.iter().any(|f| f.0 == name),
    }
}

pub fn condition_on_array(span: Span, ty: &Ty) -> Diagnostic {
    Diagnostic::error("E0363", format!("a condition on a whole array ({})", ty.show())).at(span).hint(
        "conditions are on single numbers: compare elements inside a function and apply the function to the array, \
         or reduce the array first (`max(a) <= x`)",
    )
}

fn length_mismatch(span: Span, a: u32, b: u32) -> Diagnostic {
    Diagnostic::error("E0360", format!("arrays of different lengths: {a} and {b}"))
        .at(span)
        .hint("element-wise operations need arrays of one length (a single number is used for every element)")
}

impl Builder {
    /// An array value of these elements (which must be numbers of one dimension).
    pub fn array_of(&mut self, items: Vec<Val>, span: Span) -> Option<Val> {
        self.make_array(items, span)
    }

    pub(super) fn make_array(&mut self, items: Vec<Val>, span: Span) -> Option<Val> {
        let mut dim: Option<Dim> = None;
        let mut var = Var::Const;
        for v in &items {
            match v.ty {
                Ty::Num(d) => match dim {
                    Some(x) if x != d => {
                        self.error(
                            Diagnostic::error("E0360", format!("the elements of an array have different dimensions: {x} and {d}"))
                                .at(span)
                                .hint("an array holds numbers of one dimension"),
                        );
                        return None;
                    }
                    _ => dim = Some(d),
                },
                Ty::Zero => {}
                Ty::Bool => {
                    self.error(
                        Diagnostic::error("E0363", "an array of conditions")
                            .at(span)
                            .hint("arrays hold numbers: compare elements inside a function and apply the function to the array"),
                    );
                    return None;
                }
                Ty::Arr(..) => {
                    self.error(
                        Diagnostic::error("E0365", "an array of arrays").at(span).hint("arrays are one-dimensional: keep the rows apart"),
                    );
                    return None;
                }
            }
            var = var.max(v.var);
        }
        let n = items.len() as u32;
        if n > MAX_ARRAY_LEN {
            self.error(Diagnostic::error("E0364", format!("an array of {n} elements; at most {MAX_ARRAY_LEN}")).at(span));
            return None;
        }
        let id = self.arrays.len() as u32;
        self.arrays.push(items);
        Some(Val { ty: Ty::Arr(dim.unwrap_or(Dim::NONE), n), var, op: Operand::Array(id) })
    }

    /// The elements of an array value, each typed with the array's dimension.
    pub(super) fn elements(&self, v: &Val) -> Vec<Val> {
        let (Operand::Array(id), Ty::Arr(d, _)) = (v.op, v.ty) else { return vec![*v] };
        self.arrays[id as usize].iter().map(|e| Val { ty: if e.ty == Ty::Zero { Ty::Zero } else { Ty::Num(d) }, ..*e }).collect()
    }

    /// `f` on each element of an array.
    pub(super) fn map1(&mut self, v: Val, span: Span, mut f: impl FnMut(&mut Self, Val) -> Option<Val>) -> Option<Val> {
        let items: Vec<Val> = self.elements(&v).into_iter().map(|x| f(self, x)).collect::<Option<_>>()?;
        self.make_array(items, span)
    }

    /// `f` element by element on two values, either an array (a single number is used for
    /// every element).
    pub(super) fn map2(&mut self, a: Val, b: Val, span: Span, mut f: impl FnMut(&mut Self, Val, Val) -> Option<Val>) -> Option<Val> {
        self.map_n(&[a, b], span, |me, xs| f(me, xs[0], xs[1]))
    }

    /// `f` element by element on any number of values.
    pub(super) fn map_n(&mut self, vals: &[Val], span: Span, mut f: impl FnMut(&mut Self, &[Val]) -> Option<Val>) -> Option<Val> {
        let n = self.common_length(vals, span)?;
        let columns: Vec<Vec<Val>> = vals.iter().map(|v| if v.ty.array_len().is_some() { self.elements(v) } else { vec![*v] }).collect();
        let mut items = Vec::with_capacity(n as usize);
        for i in 0..n as usize {
            let row: Vec<Val> = columns.iter().map(|c| if c.len() == 1 { c[0] } else { c[i] }).collect();
            items.push(f(self, &row)?);
        }
        self.make_array(items, span)
    }

    /// The one length of the arrays among `vals` (E0360 if they differ).
    pub(super) fn common_length(&mut self, vals: &[Val], span: Span) -> Option<u32> {
        let mut n: Option<u32> = None;
        for v in vals {
            if let Some(m) = v.ty.array_len() {
                match n {
                    Some(k) if k != m => {
                        self.error(length_mismatch(span, k, m));
                        return None;
                    }
                    _ => n = Some(m),
                }
            }
        }
        Some(n.unwrap_or(1))
    }

    pub(super) fn array_literal(&mut self, items: &[Expr], scope: &super::expr::Scope, span: Span) -> Option<Val> {
        let vals: Vec<Option<Val>> = items.iter().map(|e| self.expr(e, scope)).collect();
        let vals: Vec<Val> = vals.into_iter().collect::<Option<_>>()?;
        self.make_array(vals, span)
    }

    /// `a[i]`, `i` a whole constant from 0 to the length - 1.
    pub(super) fn index(&mut self, a: &Expr, i: &Expr, scope: &super::expr::Scope) -> Option<Val> {
        let av = self.expr(a, scope);
        let iv = self.expr(i, scope);
        let (av, iv) = (av?, iv?);
        let Some(n) = av.ty.array_len() else {
            self.error(mismatch("E0362", "only an array can be indexed", a.span, &av.ty, None));
            return None;
        };
        let k = match iv.const_value() {
            Some(k) if fits(&iv.ty, &Dim::NONE) && k.fract() == 0.0 && k >= 0.0 && k < n as f64 => k as usize,
            c => {
                let what = match c {
                    Some(k) if fits(&iv.ty, &Dim::NONE) => format!("this is {k}"),
                    _ => format!("this is {} {}", iv.var.name(), iv.ty.show()),
                };
                self.error(
                    Diagnostic::error("E0362", format!("an index into an array of {n} must be a whole constant from 0 to {}", n - 1))
                        .at(i.span)
                        .label(what)
                        .hint("indices count from 0: the first element is a[0], the last a[len(a) - 1]"),
                );
                return None;
            }
        };
        Some(self.elements(&av)[k])
    }

    /// `linspace`, `sum`, `mean`, `trapz`, `len`, and `min` / `max` of one array.
    pub(super) fn array_function(&mut self, name: &str, vals: &[Val], args: &[Expr], span: Span) -> Option<Val> {
        let want = match name {
            "linspace" => 3,
            "trapz" | "fill" => 2,
            _ => 1,
        };
        if vals.len() != want {
            self.error(super::expr::arity(span, name, &want.to_string(), vals.len()));
            return None;
        }
        if name == "linspace" {
            return self.linspace(vals, args, span);
        }
        if name == "fill" {
            let n = self.length_arg(vals[1], &args[1], "fill", 1)?;
            if vals[0].ty.array_len().is_some() || vals[0].ty == Ty::Bool {
                self.error(mismatch("E0362", "`fill(x, n)` repeats one number", args[0].span, &vals[0].ty, None));
                return None;
            }
            let x = vals[0];
            return self.make_array(vec![x; n], span);
        }
        for (v, a) in vals.iter().zip(args) {
            if v.ty.array_len().is_none() {
                self.error(mismatch(
                    "E0362",
                    &format!("`{name}` needs an array"),
                    a.span,
                    &v.ty,
                    Some("`[a, b, c]` or `linspace(a, b, n)` make arrays"),
                ));
                return None;
            }
        }
        let items = self.elements(&vals[0]);
        let Ty::Arr(dim, n) = vals[0].ty else { unreachable!("checked above") };
        let num = Ty::Num(dim);
        match name {
            "len" => Some(Val::constant(Ty::Num(Dim::NONE), n as f64)),
            "sum" | "mean" => {
                let mut acc = items[0];
                for x in &items[1..] {
                    acc = self.bin(Bin::Add, acc, *x, num);
                }
                Some(if name == "mean" {
                    self.bin(Bin::Div, acc, Val::constant(Ty::Num(Dim::NONE), n as f64), num)
                } else {
                    Val { ty: num, ..acc }
                })
            }
            "min" | "max" => {
                let f = if name == "min" { Bin::Min } else { Bin::Max };
                let mut acc = items[0];
                for x in &items[1..] {
                    acc = self.bin(f, acc, *x, num);
                }
                Some(Val { ty: num, ..acc })
            }
            _ => {
                // trapz(y, x) = sum over i of (x[i+1] - x[i]) (y[i] + y[i+1]) / 2
                let Ty::Arr(xd, m) = vals[1].ty else { unreachable!("checked above") };
                if m != n {
                    self.error(length_mismatch(span, n, m));
                    return None;
                }
                if n < 2 {
                    self.error(Diagnostic::error("E0364", "`trapz` needs at least two points").at(span));
                    return None;
                }
                let Some(d) = dim.mul(&xd) else {
                    self.error(crate::unit_expr::exponent_overflow(span));
                    return None;
                };
                let (ys, xs) = (items, self.elements(&vals[1]));
                let (ty, half) = (Ty::Num(d), Val::constant(Ty::Num(Dim::NONE), 0.5));
                let mut acc: Option<Val> = None;
                for i in 0..n as usize - 1 {
                    let dx = self.bin(Bin::Sub, xs[i + 1], xs[i], Ty::Num(xd));
                    let sy = self.bin(Bin::Add, ys[i], ys[i + 1], num);
                    let area = self.bin(Bin::Mul, dx, sy, ty);
                    let area = self.bin(Bin::Mul, area, half, ty);
                    acc = Some(match acc {
                        None => area,
                        Some(a) => self.bin(Bin::Add, a, area, ty),
                    });
                }
                acc
            }
        }
    }

    /// A length argument: a whole constant from `least` to [`MAX_ARRAY_LEN`] (E0364).
    fn length_arg(&mut self, nv: Val, arg: &Expr, name: &str, least: usize) -> Option<usize> {
        match nv.const_value() {
            Some(n) if fits(&nv.ty, &Dim::NONE) && n.fract() == 0.0 && n >= least as f64 && n <= MAX_ARRAY_LEN as f64 => Some(n as usize),
            _ => {
                self.error(
                    Diagnostic::error("E0364", format!("the length of `{name}` must be a whole constant from {least} to {MAX_ARRAY_LEN}"))
                        .at(arg.span)
                        .label(format!("this is {} {}", nv.var.name(), nv.ty.show())),
                );
                None
            }
        }
    }

    /// `linspace(a, b, n)`: a + i (b - a) / (n - 1), with the last element exactly b.
    fn linspace(&mut self, vals: &[Val], args: &[Expr], span: Span) -> Option<Val> {
        let (a, b, nv) = (vals[0], vals[1], vals[2]);
        let Some(ty) = super::expr::unify(&a.ty, &b.ty).filter(|t| t.dim().is_some()) else {
            self.error(
                Diagnostic::error("E0326", "`linspace(a, b, n)` needs two ends of one dimension")
                    .at(args[0].span)
                    .label(a.ty.show())
                    .note(args[1].span, b.ty.show()),
            );
            return None;
        };
        let n = self.length_arg(nv, &args[2], "linspace", 2)?;
        let dim = ty.dim().unwrap_or(Dim::NONE);
        let num = Ty::Num(dim);
        let span_ = self.bin(Bin::Sub, b, a, num);
        let step = self.bin(Bin::Div, span_, Val::constant(Ty::Num(Dim::NONE), (n - 1) as f64), num);
        let mut items = Vec::with_capacity(n);
        for i in 0..n {
            items.push(if i == 0 {
                Val { ty: num, ..a }
            } else if i == n - 1 {
                Val { ty: num, ..b }
            } else {
                let k = self.bin(Bin::Mul, step, Val::constant(Ty::Num(Dim::NONE), i as f64), num);
                self.bin(Bin::Add, a, k, num)
            });
        }
        let mut v = self.make_array(items, span)?;
        v.ty = Ty::Arr(dim, n as u32);
        Some(v)
    }
}

/// Whether a value fits a declared unit and shape (`m`, `m[11]`, `m[]`).
pub fn fits_decl(t: &Ty, want: &Dim, shape: Option<Option<u32>>) -> bool {
    match (shape, t) {
        (None, _) => fits(t, want),
        (Some(n), Ty::Arr(d, m)) => d == want && n.is_none_or(|n| n == *m),
        (Some(_), _) => false,
    }
}

/// The declared type a value takes after [`fits_decl`] passed.
pub fn retyped(v: Val, dim: Dim) -> Val {
    match v.ty {
        Ty::Arr(_, n) => Val { ty: Ty::Arr(dim, n), ..v },
        _ => Val { ty: Ty::Num(dim), ..v },
    }
}

/// The declared type for messages: `m`, `m[11]`, `m[]`.
pub fn show_decl(dim: &Dim, shape: Option<Option<u32>>) -> String {
    match shape {
        None => dim.to_string(),
        Some(None) => format!("{dim}[]"),
        Some(Some(n)) => format!("{dim}[{n}]"),
    }
}
