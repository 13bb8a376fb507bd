//! Fixed-length arrays: `[a, b, c]`, `linspace(a, b, n)`, `a[i]`, element-wise arithmetic
//! and functions, reductions, and user functions mapped over arrays.
//!
//! An array exists only while checking: it is a list of scalar values (each a constant or a
//! slot with its own variability), so element-wise code is ordinary register code, constants
//! fold per element, and value numbering shares what two elements compute alike. Lengths
//! are known when the model is checked; the VM never sees an array.

use super::expr::{fits, mismatch, Builder, Operand, Ty, Val, Var};
use super::fault::{outside_table, FaultSite, InterpSite};
use crate::diag::{Diagnostic, Span};
use crate::syntax::ast::Expr;
use crate::syntax::lower::MAX_ARRAY_LEN;
use crate::table::{ColumnData, DataTable};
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
    ("interp", "interp(x, xs, ys): linear interpolation in a table of constants (xs increasing)"),
    ("interp2", "interp2(x, y, xs, ys, zs): bilinear interpolation in a grid given in long form"),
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
                Ty::Table(_) | Ty::Family(_) | Ty::Tables(_) => {
                    self.error(
                        Diagnostic::error("E0365", format!("an array of {}", v.ty.show()))
                            .at(span)
                            .hint("arrays hold numbers; a table is read through its columns (`blade.r`)"),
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
        if let (Operand::Array(id), Ty::Tables(_)) = (v.op, v.ty) {
            return self.arrays[id as usize].clone();
        }
        let (Operand::Array(id), Ty::Arr(d, _)) = (v.op, v.ty) else { return vec![*v] };
        self.arrays[id as usize].iter().map(|e| Val { ty: if e.ty == Ty::Zero { Ty::Zero } else { Ty::Num(d) }, ..*e }).collect()
    }

    /// The numbers of a constant array value (None if an element is computed), in order.
    pub fn const_elements(&self, v: &Val) -> Option<Vec<f64>> {
        self.elements(v).iter().map(Val::const_value).collect()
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
            "linspace" | "interp" => 3,
            "interp2" => 5,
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
        if name == "interp" || name == "interp2" {
            return self.interp_call(name, vals, args, span);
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
        // The tables of a family call have a length but no numbers to add up.
        if let (Ty::Tables(n), "len") = (vals[0].ty, name) {
            return Some(Val::constant(Ty::Num(Dim::NONE), n as f64));
        }
        for (v, a) in vals.iter().zip(args) {
            if !matches!(v.ty, Ty::Arr(..)) {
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
                        .label(match nv.const_value() {
                            // The value, not the type: "this is constant 1" read as the length 1.
                            Some(k) if fits(&nv.ty, &Dim::NONE) => format!("this is {k}"),
                            _ => format!("this is {} {}", nv.var.name(), nv.ty.show()),
                        }),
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

impl Builder {
    /// `table.column`: a column of numbers as a constant array (E0371 for an unknown or
    /// text column).
    pub(super) fn table_column(&mut self, t: &DataTable, table: &str, col: &crate::syntax::ast::Ident) -> Option<Val> {
        let Some(c) = t.column(&col.name) else {
            let names: Vec<String> = t.names().into_iter().map(str::to_string).collect();
            let mut d = Diagnostic::error("E0371", format!("table `{table}` has no column `{}`", col.name)).at(col.span);
            d = match super::expr::closest(&col.name, names.iter()) {
                Some(s) => d.hint(format!("did you mean `{table}.{s}`?")),
                None => d.hint(format!("its columns: {}", names.join(", "))),
            };
            self.error(d);
            return None;
        };
        let ColumnData::Numbers { dim, values, .. } = &c.data else {
            self.error(
                Diagnostic::error("E0371", format!("column `{}` of table `{table}` holds text, not numbers", col.name))
                    .at(col.span)
                    .note(c.span, "its header has no unit")
                    .hint("a column of numbers has its unit in the header: `name [unit]`"),
            );
            return None;
        };
        let items: Vec<Val> = values.iter().map(|&v| Val::constant(Ty::Num(*dim), v)).collect();
        let n = items.len() as u32;
        let mut v = self.make_array(items, col.span)?;
        v.ty = Ty::Arr(*dim, n);
        Some(v)
    }

    /// The constants of an array, for `interp` (E0372 when an element is not a constant).
    fn constants(&mut self, v: &Val, arg: &Expr, name: &str) -> Option<Vec<f64>> {
        let out: Option<Vec<f64>> = self.elements(v).iter().map(|e| e.const_value()).collect();
        if out.is_none() {
            self.error(
                Diagnostic::error("E0372", format!("the table of `{name}` must be known when the study is checked"))
                    .at(arg.span)
                    .label(format!("this array is {}", v.var.name()))
                    .hint("interpolate in constant arrays: a table's columns, literals, or arrays computed from constants"),
            );
        }
        out
    }

    /// `interp(x, xs, ys)` and `interp2(x, y, xs, ys, zs)`: linear in a table of constants.
    pub(super) fn interp_call(&mut self, name: &str, vals: &[Val], args: &[Expr], span: Span) -> Option<Val> {
        let two = name == "interp2";
        let (points, data) = vals.split_at(if two { 2 } else { 1 });
        let data_args = &args[points.len()..];
        for (v, a) in data.iter().zip(data_args) {
            if !matches!(v.ty, Ty::Arr(..)) {
                self.error(mismatch(
                    "E0372",
                    &format!("`{name}` interpolates in arrays"),
                    a.span,
                    &v.ty,
                    Some("pass the table's columns, e.g. `polar.cl`"),
                ));
                return None;
            }
        }
        let n = self.common_length(data, span)?;
        let cols: Vec<Vec<f64>> = data.iter().zip(data_args).map(|(v, a)| self.constants(v, a, name)).collect::<Option<_>>()?;
        let dims: Vec<Dim> = data
            .iter()
            .map(|v| match v.ty {
                Ty::Arr(d, _) => d,
                _ => unreachable!("checked above"),
            })
            .collect();
        let (mut grid, value_dim) =
            if two { (self.grid(&cols, n, data_args, span)?, dims[2]) } else { (self.line(&cols, n, &data_args[0])?, dims[1]) };
        grid.written = data_args[..points.len()].iter().all(|a| matches!(a.kind, crate::syntax::ast::ExprKind::Array(_)));
        let axis_dims: Vec<Dim> = dims[..points.len()].to_vec();
        for (k, (p, d)) in points.iter().zip(&axis_dims).enumerate() {
            // An array of points is mapped below, element by element, with the same check.
            let ty = if let Ty::Arr(e, _) = p.ty { Ty::Num(e) } else { p.ty };
            if !fits(&ty, d) {
                self.error(
                    mismatch("E0372", &format!("`{name}` looks up a point in {d}"), args[k].span, &p.ty, None)
                        .note(data_args[k].span, format!("the table's axis is {d}")),
                );
                return None;
            }
        }
        let pts: Vec<Val> = points.to_vec();
        if pts.iter().any(|p| p.ty.array_len().is_some()) {
            return self.map_n(&pts, span, |me, xs| me.interp_point(&grid, xs, value_dim, span));
        }
        self.interp_point(&grid, &pts, value_dim, span)
    }

    /// The (xs, values) of a 1-D table, xs strictly increasing.
    fn line(&mut self, cols: &[Vec<f64>], n: u32, xs_arg: &Expr) -> Option<Grid> {
        let xs = cols[0].clone();
        if n < 2 || xs.windows(2).any(|w| w[1] <= w[0]) {
            self.error(
                Diagnostic::error("E0372", "the first column of an interpolation must have at least two strictly increasing values")
                    .at(xs_arg.span),
            );
            return None;
        }
        Some(Grid { xs, ys: Vec::new(), z: cols[1].clone(), written: false })
    }

    /// The grid of a 2-D table given in long form: every (x, y) pair of the grid once.
    fn grid(&mut self, cols: &[Vec<f64>], n: u32, args: &[Expr], span: Span) -> Option<Grid> {
        let uniq = |v: &[f64]| {
            let mut u = v.to_vec();
            u.sort_by(f64::total_cmp);
            u.dedup();
            u
        };
        let (xs, ys) = (uniq(&cols[0]), uniq(&cols[1]));
        let (nx, ny) = (xs.len(), ys.len());
        let mut z = vec![f64::NAN; nx * ny];
        let mut seen = vec![false; nx * ny];
        // One y value is a 1-D table along x that holds at that y (a polar at one Reynolds
        // number); a grid needs two x values to interpolate between.
        let complete = nx >= 2
            && ny >= 1
            && nx * ny == n as usize
            && (0..n as usize).all(|k| {
                let i = xs.partition_point(|&v| v < cols[0][k]);
                let j = ys.partition_point(|&v| v < cols[1][k]);
                let at = j * nx + i;
                let fresh = !seen[at];
                seen[at] = true;
                z[at] = cols[2][k];
                fresh
            });
        if !complete {
            self.error(
                Diagnostic::error(
                    "E0373",
                    format!("the points of `interp2` do not form a full grid: {n} rows, {nx} x values and {ny} y values"),
                )
                .at(span)
                .note(args[0].span, "x")
                .note(args[1].span, "y")
                .hint("a 2-D table lists every (x, y) pair of its grid once, at least 2 x values (long form: one row per pair)"),
            );
            return None;
        }
        Some(Grid { xs, ys, z, written: false })
    }

    /// One interpolation at scalar point(s): folded when the point is constant, else an op
    /// with a status slot for a point outside the table.
    fn interp_point(&mut self, g: &Grid, pts: &[Val], dim: Dim, span: Span) -> Option<Val> {
        let ty = Ty::Num(dim);
        let y = pts.get(1).copied();
        // The same data as an earlier interpolation's is that one's, shared.
        let shared = |pick: fn(&crate::vm::Interp) -> &std::sync::Arc<[f64]>, data: &[f64]| -> std::sync::Arc<[f64]> {
            let earlier = self.tables.interps.iter().rev().map(pick).find(|d| d.len() == data.len() && d[..] == *data);
            earlier.map_or_else(|| data.into(), std::sync::Arc::clone)
        };
        let (gx, gy, gz) = (shared(|i| &i.xs, &g.xs), shared(|i| &i.ys, &g.ys), shared(|i| &i.z, &g.z));
        let spec = |x: u32, y: Option<u32>, status: u32, info: u32| crate::vm::Interp {
            xs: std::sync::Arc::clone(&gx),
            ys: std::sync::Arc::clone(&gy),
            z: std::sync::Arc::clone(&gz),
            x,
            y,
            status,
            info,
        };
        let site = |status: u32, info: u32| InterpSite {
            span,
            status,
            info,
            x: (g.xs[0], g.xs[g.xs.len() - 1], pts[0].ty.dim().unwrap_or(Dim::NONE)),
            y: y.map(|y| (g.ys[0], g.ys[g.ys.len() - 1], y.ty.dim().unwrap_or(Dim::NONE))),
            written: g.written,
        };
        if let (Some(x), yc) = (pts[0].const_value(), y.map(|v| v.const_value())) {
            if yc.is_none_or(|c| c.is_some()) {
                let probe = spec(0, None, 0, 0);
                let yv = yc.flatten().unwrap_or(0.0);
                return match probe.at(x, yv) {
                    Ok(v) => Some(Val::constant(ty, v)),
                    Err((code, at)) => {
                        let d = self.in_stages(outside_table(&site(0, 0), code, at, "for every case (the point is a constant)"));
                        self.error(d);
                        None
                    }
                };
            }
        }
        let var = pts.iter().map(|p| p.var).max().unwrap_or(Var::Const).max(Var::Design);
        let xs = self.slot(pts[0]);
        let ys = y.map(|v| self.slot(v));
        let (dst, status, info) = (self.temp(var), self.temp(var), self.temp(var));
        self.init[status as usize] = 0.0;
        let index = self.tables.interps.len() as u32;
        self.tables.interps.push(spec(xs, ys, status, info));
        self.fault_sites.push(FaultSite::new(super::fault::FaultKind::Interp(site(status, info))));
        self.emit(var, crate::vm::Op::Interp(index, dst));
        Some(Val { ty, var, op: Operand::Slot(dst) })
    }
}

/// A table's grid, as `vm::Interp` holds it.
struct Grid {
    xs: Vec<f64>,
    ys: Vec<f64>,
    z: Vec<f64>,
    /// The axes are written in the call (`[0 m/s, 1e6 m/s]`), not read from a table.
    written: bool,
}

impl Builder {
    /// A value that passed [`fits_decl`] for `unit`, as the declaration makes it: a count
    /// checked whole (`int`), the declared dimension.
    pub fn declared(&mut self, v: Val, unit: &crate::syntax::ast::UnitExpr, dim: Dim, at: Span, name: &str) -> Option<Val> {
        let v = if super::expr::is_int(unit) { self.whole(v, at, name)? } else { v };
        Some(retyped(v, dim))
    }

    /// An unknown per-step value of a declared type (a function or model checked alone):
    /// one input slot, or an array of them. None for an array of any length, which only a
    /// use can give.
    pub fn unknown_of(&mut self, unit: &crate::syntax::ast::UnitExpr, dim: Dim, name: &crate::syntax::ast::Ident) -> Option<Val> {
        let one = |b: &mut Self| {
            let s = b.input_slot(&name.name, Var::Step);
            Val { ty: Ty::Num(dim), var: Var::Step, op: Operand::Slot(s) }
        };
        match unit.shape {
            None => Some(one(self)),
            Some(Some(n)) => {
                let items: Vec<Val> = (0..n).map(|_| one(self)).collect();
                self.make_array(items, name.span)
            }
            Some(None) => None,
        }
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
