//! `rdaa eval`: one model module evaluated as a calculator, at inputs given on the command
//! line (`thrust=25.2N`) or at every row of a CSV file (`--csv`, batched in lanes).
//!
//! Values are read by the language's own parser and checker, so `190 mm`, `1.225 kg/m^3`,
//! `15 degC` and `g0` mean what they mean in a study, and a wrong dimension is a located
//! diagnostic that points into the argument.

mod csv_in;
pub mod embed;

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::check::expr::{closest, fits, show_ty, Builder, Scope, Ty};
use crate::check::ModelFn;
use crate::diag::{self, Diagnostic, FileId, Span};
use crate::error::Error;
use crate::loader::{self, SearchPath, World};
use crate::numfmt::shortest;
use crate::syntax::ast::{self, ModelMember};
use crate::units::Unit;
use crate::vm::{Lane, LANES};

/// What `rdaa eval` was asked.
pub struct Request<'a> {
    /// A model id on the search path (`hover.momentum`) or a `.rdaa` file defining one model.
    pub module: &'a str,
    /// `NAME=VALUE` arguments.
    pub assignments: &'a [String],
    pub csv: Option<&'a Path>,
    pub json: bool,
    /// `--models` folders.
    pub models: &'a [PathBuf],
}

/// A declared input of the module.
struct Input {
    name: String,
    span: Span,
    unit: Unit,
    unit_text: String,
    has_default: bool,
    /// Declared as an array (`m[]`, `m[3]`): given as an array value (`r=[0.1 m, 0.2 m]`)
    /// or as `--csv` columns `r[0] [m]`, `r[1] [m]`, ... (its length: [`Module::shape`]).
    array: bool,
    /// A table input (`Some(true)` for a family): given as a path, `blade=apc.csv`.
    table: Option<bool>,
}

/// A declared output of the module: the unit its values are shown in.
#[derive(Clone)]
struct Output {
    name: String,
    unit: Unit,
    unit_text: String,
}

/// The value of one output at one point. Only scalars today; array outputs (the language's
/// coming arrays) become a variant holding the list.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Value {
    Scalar(f64),
}

impl Value {
    fn is_finite(&self) -> bool {
        match self {
            Value::Scalar(v) => v.is_finite(),
        }
    }
    fn text(&self) -> String {
        match self {
            Value::Scalar(v) => shortest(*v),
        }
    }
    fn json(&self) -> String {
        match self {
            Value::Scalar(v) if v.is_finite() => shortest(*v),
            Value::Scalar(_) => "null".into(),
        }
    }
}

/// The module loaded and its declarations read, with the world its diagnostics point into.
struct Module {
    world: World,
    model_key: String,
    inputs: Vec<Input>,
    outputs: Vec<Output>,
}

impl Module {
    fn model(&self) -> &ast::Model {
        &self.world.models[&self.model_key].item
    }

    /// The declared shape of input `name`: None for one number, `Some(None)` for an array
    /// of any length (`m[]`), `Some(Some(n))` for `m[n]`.
    fn shape(&self, name: &str) -> Option<Option<u32>> {
        self.model().members.iter().find_map(|m| match m {
            ModelMember::Input { name: n, unit, .. } if n.name == name => unit.shape,
            _ => None,
        })
    }
}

/// A request checked and compiled: the module, the function of the given inputs, the
/// `NAME=VALUE` values and the `--csv` rows.
struct Prepared {
    module: Module,
    f: ModelFn,
    fixed: Vec<f64>,
    table: Option<csv_in::Table>,
}

fn prepare(req: &Request) -> Result<Prepared, Error> {
    let mut module = load(req)?;
    let mut diags = Vec::new();
    let given = assignments(&mut module, req.assignments, &mut diags)?;
    let columns = match req.csv {
        Some(path) => {
            let shapes: Vec<(String, Option<Option<u32>>)> =
                module.inputs.iter().map(|i| (i.name.clone(), module.shape(&i.name))).collect();
            let shape = |n: &str| shapes.iter().find(|(m, _)| m == n).and_then(|(_, s)| *s);
            Some(csv_in::read(path, &mut module.world, &module.inputs, &shape, &mut diags)?)
        }
        None => None,
    };
    let mut names: Vec<(&str, Span)> = given.iter().map(|g| (g.name.as_str(), g.name_span)).collect();
    if let Some(c) = &columns {
        // An array input's columns give it once (their own checks are csv_in's).
        for (k, col) in c.columns.iter().enumerate() {
            if col.index.is_none() || !c.columns[..k].iter().any(|d| d.index.is_some() && d.name == col.name) {
                names.push((col.name.as_str(), col.span));
            }
        }
    }
    check_names(&module, &names, &mut diags);
    if !diags.is_empty() {
        return Err(study(&module.world, &diags));
    }
    let is_table = |n: &str| module.inputs.iter().any(|i| i.name == n && i.table.is_some());
    let mut args: Vec<(&str, Option<u32>)> = given.iter().filter(|g| !is_table(&g.name)).map(|g| (g.name.as_str(), g.len)).collect();
    if let Some(c) = &columns {
        args.extend(c.arguments());
    }
    let tables: Vec<(&str, loader::BoundTable)> = given.iter().filter_map(|g| Some((g.name.as_str(), g.table.clone()?))).collect();
    let f = compile_arrays(&module, &args, &tables)?;
    let fixed: Vec<f64> = given.iter().filter(|g| !is_table(&g.name)).flat_map(|g| g.si.iter().copied()).collect();
    module.outputs = by_element(&module.outputs, &f);
    Ok(Prepared { module, f, fixed, table: columns })
}

/// Runs `rdaa eval`, handing what goes to standard output to `print`. Non-finite outputs
/// are printed (they are the answer at those inputs) and then reported as an error, as
/// `rdaa run` does after writing its tables.
pub fn run(req: &Request, print: &dyn Fn(&str) -> Result<(), Error>) -> Result<(), Error> {
    let Prepared { module, f, fixed, table } = prepare(req)?;
    let required: Vec<&str> = f.requirements.iter().map(|(n, _)| n.as_str()).collect();
    match table {
        None => {
            let (values, verdicts) = split_row(f.eval(&fixed, &mut Vec::new()), &module.outputs);
            let text = if req.json {
                json_text(&module.outputs, &values, &required, &verdicts)
            } else {
                table_text(&module.outputs, &values) + &verdicts_text(&required, &verdicts)
            };
            print(&text)?;
            not_finite(&module.outputs, &[values], None, &|_, when| f.fault(&fixed, when), &module.world)
        }
        Some(table) => {
            let (rows, verdicts): (Vec<Vec<Value>>, Vec<Vec<bool>>) =
                eval_rows(&f, &fixed, &table.rows).into_iter().map(|r| split_row(r, &module.outputs)).unzip();
            let text = csv_text(&module.outputs, &rows, &required, &verdicts)?;
            print(&text)?;
            let why = |i: usize, when: &str| f.fault(&[fixed.as_slice(), table.rows[i].as_slice()].concat(), when);
            not_finite(&module.outputs, &rows, Some(&table.row_lines), &why, &module.world)
        }
    }
}

/// One evaluation's outputs in their declared units, and whether each requirement holds
/// (`ModelFn::eval` gives the verdicts after the outputs). A violated requirement is a
/// result: it is printed, and `rdaa eval` still exits 0.
fn split_row(mut si: Vec<f64>, outputs: &[Output]) -> (Vec<Value>, Vec<bool>) {
    let verdicts = si.split_off(outputs.len()).into_iter().map(|v| v != 0.0).collect();
    (si.into_iter().zip(outputs).map(|(v, o)| shown(v, o)).collect(), verdicts)
}

/// One column of an evaluation: an output, or an input the `--csv` file gives per row;
/// values in SI, with the unit the module declares it in.
pub struct Column {
    pub name: String,
    pub unit: Unit,
    pub unit_text: String,
    pub si: Vec<f64>,
}

/// What `rdaa eval` computes, as data (for `rdaa validate`): the outputs at every row (one
/// row without `--csv`), then the `--csv` columns. Non-finite outputs are values here, not
/// errors: the caller decides.
pub struct Evaluated {
    pub outputs: Vec<Column>,
    pub inputs: Vec<Column>,
    pub rows: usize,
    /// Why the first row with a value that is not finite has one, rendered (empty if none).
    pub remarks: String,
}

/// Evaluates as [`run`] does (same checks, same lanes), returning the values instead of
/// printing them.
pub fn evaluate(req: &Request) -> Result<Evaluated, Error> {
    let Prepared { module, f, fixed, table } = prepare(req)?;
    let rows = match &table {
        None => vec![f.eval(&fixed, &mut Vec::new())],
        Some(t) => eval_rows(&f, &fixed, &t.rows),
    };
    let outputs = module
        .outputs
        .iter()
        .enumerate()
        .map(|(i, o)| Column {
            name: o.name.clone(),
            unit: o.unit,
            unit_text: o.unit_text.clone(),
            si: rows.iter().map(|r| r[i]).collect(),
        })
        .collect();
    let mut inputs = Vec::new();
    for (j, c) in table.iter().flat_map(|t| t.columns.iter().enumerate()) {
        let Some(input) = module.inputs.iter().find(|i| i.name == c.name) else { continue };
        let si = table.as_ref().map(|t| t.rows.iter().map(|r| r[j]).collect()).unwrap_or_default();
        let unit_text = if input.array {
            input.unit_text.rsplit_once('[').map_or(input.unit_text.clone(), |(u, _)| u.to_string())
        } else {
            input.unit_text.clone()
        };
        inputs.push(Column { name: c.label(), unit: input.unit, unit_text, si });
    }
    let remarks = first_fault(&f, &fixed, table.as_ref(), &rows, &module.world);
    Ok(Evaluated { outputs, inputs, rows: rows.len(), remarks })
}

/// What made the first row with an output that is not finite so (a failing solve or
/// interpolation, located), rendered as a warning: for a caller that treats such rows as
/// results, not errors.
fn first_fault(f: &ModelFn, fixed: &[f64], table: Option<&csv_in::Table>, rows: &[Vec<f64>], world: &World) -> String {
    let Some(i) = rows.iter().position(|r| r.iter().any(|v| !v.is_finite())) else { return String::new() };
    let (inputs, when) = match table {
        Some(t) => ([fixed, t.rows[i].as_slice()].concat(), format!("in row {} (line {})", i + 1, t.row_lines[i])),
        None => (fixed.to_vec(), "at these inputs".to_string()),
    };
    match f.fault(&inputs, &when) {
        Some(d) => diag::render(&world.sources, &[Diagnostic { severity: diag::Severity::Warning, ..d }]),
        None => String::new(),
    }
}

/// An SI value in the output's declared unit.
fn shown(si: f64, o: &Output) -> Value {
    Value::Scalar((si - o.unit.offset) / o.unit.scale)
}

fn study(world: &World, diags: &[Diagnostic]) -> Error {
    Error::Study { rendered: diag::render(&world.sources, diags), message: None }
}

/// The first row with an output that is not finite, as an error: the failing solve or
/// interpolation's own diagnostic where one failed (`inputs` gives the row's inputs again),
/// else the names of the outputs.
fn not_finite(
    outputs: &[Output],
    rows: &[Vec<Value>],
    lines: Option<&[usize]>,
    why: &dyn Fn(usize, &str) -> Option<Diagnostic>,
    world: &World,
) -> Result<(), Error> {
    let failing: Vec<usize> = rows.iter().enumerate().filter(|(_, r)| r.iter().any(|v| !v.is_finite())).map(|(i, _)| i).collect();
    let Some(&i) = failing.first() else { return Ok(()) };
    let bad: Vec<&str> = rows[i].iter().zip(outputs).filter(|(v, _)| !v.is_finite()).map(|(_, o)| o.name.as_str()).collect();
    let place = lines.map(|l| format!(" in row {} (line {})", i + 1, l[i])).unwrap_or_default();
    let when = if place.is_empty() { "at these inputs".to_string() } else { place.trim_start().to_string() };
    // Only the first failing row is explained; the count says whether it is the only one.
    let others = (failing.len() > 1).then(|| other_rows(&failing, rows.len()));
    if let Some(d) = why(i, &when) {
        return Err(Error::Study { rendered: diag::render(&world.sources, &[d]), message: others });
    }
    let mut message = format!(
        "{} not finite{place}: {}; the inputs are outside where the model is defined",
        if bad.len() == 1 { "an output is" } else { "outputs are" },
        bad.join(", ")
    );
    if let Some(o) = others {
        message.push_str(&format!("\nerror: {o}"));
    }
    Err(Error::study(message))
}

/// "3 of 40 rows have outputs that are not finite (rows 2, 7, 9)", at most ten rows named.
fn other_rows(failing: &[usize], total: usize) -> String {
    const SHOWN: usize = 10;
    let mut named: Vec<String> = failing.iter().take(SHOWN).map(|i| (i + 1).to_string()).collect();
    if failing.len() > SHOWN {
        named.push("...".into());
    }
    format!("{} of {total} rows have outputs that are not finite (rows {}); the first is explained above", failing.len(), named.join(", "))
}

// ------------------------------------------------------------------ loading the module

/// Whether the MODULE argument names a file rather than a module id.
pub(crate) fn is_file(module: &str) -> bool {
    module.ends_with(".rdaa") || module.contains('/') || module.contains('\\')
}

fn load(req: &Request) -> Result<Module, Error> {
    let (world, diags, key) = if is_file(req.module) {
        let path = Path::new(req.module);
        let search = SearchPath::new(req.models, Some(path));
        let (world, diags) = loader::load(path, &search);
        if world.root_file.is_none() {
            return Err(Error::Unreadable { rendered: diag::render(&world.sources, &diags) });
        }
        // A file that does not parse has no models to count: its own errors come first.
        if diags.iter().any(|d| d.severity == diag::Severity::Error) {
            return Err(study(&world, &diags));
        }
        let key = model_in_file(&world, path)?;
        (world, diags, key)
    } else {
        let search = SearchPath::new(req.models, None);
        let problems = search.problems();
        if !problems.is_empty() {
            return Err(Error::Unreadable { rendered: diag::render(&World::default().sources, &problems) });
        }
        let (world, diags) = loader::load_module(req.module, &search);
        (world, diags, req.module.to_string())
    };
    if diags.iter().any(|d| d.severity == diag::Severity::Error) || !world.models.contains_key(&key) {
        return Err(study(&world, &diags));
    }
    let mut module = Module { world, model_key: key, inputs: Vec::new(), outputs: Vec::new() };
    declarations(&mut module)?;
    Ok(module)
}

/// The one model a file defines (E0740 when it defines none or several).
fn model_in_file(world: &World, path: &Path) -> Result<String, Error> {
    one_model_in_file(world, path).map_err(|d| study(world, &[d]))
}

/// The id of the one model the loaded file defines, or E0740 (none, or several).
pub(crate) fn one_model_in_file(world: &World, path: &Path) -> Result<String, Diagnostic> {
    let root = world.root_file;
    let mut here: Vec<&String> = world.models.iter().filter(|(_, m)| Some(m.file) == root).map(|(k, _)| k).collect();
    here.sort();
    match here.as_slice() {
        [one] => Ok((*one).clone()),
        _ => {
            let found = if here.is_empty() {
                "defines no model".to_string()
            } else {
                format!("defines {} models: {}", here.len(), here.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", "))
            };
            Err(Diagnostic::error("E0740", format!("{} {found}; `rdaa eval` evaluates one model", loader::shown_path(path)))
                .hint("name a file with one `model`, or give the model's id (`rdaa eval hover.momentum ...`) with --models for its folder"))
        }
    }
}

/// Reads the module's input and output declarations and their units, after checking the
/// module as `rdaa check` would.
fn declarations(module: &mut Module) -> Result<(), Error> {
    let mut diags = crate::check::Context::new(&module.world).finish_diags();
    diags.retain(|d| d.severity == diag::Severity::Error);
    if !diags.is_empty() {
        return Err(study(&module.world, &diags));
    }
    let mut b = Builder::default();
    let model = module.model();
    let text = |span: Span| module.world.sources.text(span).trim().to_string();
    let mut inputs = Vec::new();
    let mut outputs = Vec::new();
    for m in &model.members {
        match m {
            ModelMember::Input { name, unit, default } => {
                let Some(u) = b.unit(unit) else { continue };
                inputs.push(Input {
                    name: name.name.clone(),
                    span: name.span,
                    unit: u,
                    unit_text: declared(&text(unit.span), unit),
                    has_default: default.is_some(),
                    array: unit.shape.is_some(),
                    table: None,
                });
            }
            ModelMember::TableInput(ti) => {
                let what = if ti.family { "a family of tables (a path with `{}`)" } else { "a table (a CSV path)" };
                inputs.push(Input {
                    name: ti.name.name.clone(),
                    span: ti.name.span,
                    unit: crate::units::Unit::one(),
                    unit_text: what.to_string(),
                    has_default: ti.default.is_some(),
                    array: false,
                    table: Some(ti.family),
                });
            }
            ModelMember::Output { name, unit } => {
                let Some(u) = b.unit(unit) else { continue };
                outputs.push(Output { name: name.name.clone(), unit: u, unit_text: text(unit.span) });
            }
            _ => {}
        }
    }
    if !b.diags.is_empty() {
        return Err(study(&module.world, &b.diags));
    }
    module.inputs = inputs;
    module.outputs = outputs;
    Ok(())
}

/// A declared unit as written, with its array shape (`m[3]`, `m[]`), which the unit's
/// span leaves out.
fn declared(unit_text: &str, unit: &ast::UnitExpr) -> String {
    match unit.shape {
        None => unit_text.to_string(),
        Some(None) => format!("{unit_text}[]"),
        Some(Some(n)) => format!("{unit_text}[{n}]"),
    }
}

/// The outputs as compiled: an array output is one output per element (`phi[0]`, ...), in
/// the array's unit.
fn by_element(declared: &[Output], f: &ModelFn) -> Vec<Output> {
    f.outputs
        .iter()
        .filter_map(|(name, _)| {
            let base = name.split('[').next().unwrap_or(name);
            let o = declared.iter().find(|o| o.name == base)?;
            Some(Output { name: name.clone(), ..o.clone() })
        })
        .collect()
}

fn compile(module: &Module, names: &[&str], tables: &[(&str, loader::BoundTable)]) -> Result<ModelFn, Error> {
    let args: Vec<(&str, Option<u32>)> = names.iter().map(|n| (*n, None)).collect();
    compile_arrays(module, &args, tables)
}

/// As [`compile`], an argument `(name, Some(n))` being an array input given as `n` numbers.
fn compile_arrays(module: &Module, args: &[(&str, Option<u32>)], tables: &[(&str, loader::BoundTable)]) -> Result<ModelFn, Error> {
    let cx = crate::check::Context::new(&module.world);
    ModelFn::with_arrays(cx.builder(), module.model(), args, tables).map_err(|d| study(&module.world, &d))
}

// ------------------------------------------------------------------ NAME=VALUE

/// One `NAME=VALUE` argument, checked: its value in SI (the elements of an array).
struct Given {
    name: String,
    name_span: Span,
    si: Vec<f64>,
    /// The length of an array value.
    len: Option<u32>,
    /// The table read for a table input (None for a number, or when reading failed).
    table: Option<loader::BoundTable>,
}

/// Parses and checks every `NAME=VALUE`. An argument without `=` is a usage error (exit
/// 2); a value that does not parse or check is a located diagnostic (collected in `diags`).
fn assignments(module: &mut Module, args: &[String], diags: &mut Vec<Diagnostic>) -> Result<Vec<Given>, Error> {
    let mut out = Vec::new();
    for (i, arg) in args.iter().enumerate() {
        let Some((name, value)) = arg.split_once('=') else {
            return Err(Error::Usage(format!(
                "`{}` is not an input: write NAME=VALUE with the value's unit, e.g. `thrust=25 N` (quote it when it has spaces)",
                diag::shorten(arg)
            )));
        };
        let trimmed = name.trim();
        if trimmed.is_empty() || value.trim().is_empty() {
            return Err(Error::Usage(format!("`{}`: both the NAME and the VALUE of NAME=VALUE are needed", diag::shorten(arg))));
        }
        let fid = module.world.sources.add(format!("argument {}", i + 1), None, arg.clone());
        let lead = name.len() - name.trim_start().len();
        let name_span = Span::new(fid, lead, lead + trimmed.len());
        let Some(input) = module.inputs.iter().find(|x| x.name == trimmed) else {
            // Reported with the other names once all are known (check_names).
            out.push(Given { name: trimmed.to_string(), name_span, si: Vec::new(), len: None, table: None });
            continue;
        };
        if let Some(family) = input.table {
            // The path as given, relative to the working folder.
            let at = name.len() + 1;
            let lead = value.len() - value.trim_start().len();
            let path = crate::syntax::ast::Str {
                value: value.trim().to_string(),
                span: Span::new(fid, at + lead, at + lead + value.trim().len()),
            };
            let table =
                loader::read_bound_table(&mut module.world.sources, diags, &loader::Base::Disk(std::path::PathBuf::new()), &path, family);
            out.push(Given { name: trimmed.to_string(), name_span, si: Vec::new(), len: None, table });
            continue;
        }
        // A value with errors still counts as given: it is not also "missing".
        let shape = module.shape(trimmed);
        let si = values_of(fid, name.len() + 1, value, input, shape, diags).unwrap_or_default();
        let len = shape.map(|_| si.len() as u32);
        out.push(Given { name: trimmed.to_string(), name_span, si, len, table: None });
    }
    Ok(out)
}

/// The value text of an argument, parsed and checked against the input's dimension. The
/// text is parsed at its place in the argument, so spans point into the argument itself.
fn value_of(fid: FileId, at: usize, value: &str, input: &Input, diags: &mut Vec<Diagnostic>) -> Option<f64> {
    values_of(fid, at, value, input, None, diags).map(|v| v[0])
}

/// As [`value_of`], for an input of the declared `shape` (`Module::shape`): an array input
/// takes an array value (`[0.1 m, 0.2 m]`, `linspace(0.1 m, 0.3 m, 3)`) of its declared
/// length, its elements returned in order; a one-number input, one number.
fn values_of(
    fid: FileId,
    at: usize,
    value: &str,
    input: &Input,
    shape: Option<Option<u32>>,
    diags: &mut Vec<Diagnostic>,
) -> Option<Vec<f64>> {
    let padded = format!("{}{value}", " ".repeat(at));
    let e = match crate::syntax::parse_expr(fid, &padded) {
        Ok(e) => e,
        Err(d) => {
            diags.extend(d);
            return None;
        }
    };
    let mut b = Builder::default();
    let v = b.expr(&e, &Scope { what: "constant", ..Scope::default() });
    diags.append(&mut b.diags);
    let v = v?;
    if let Some(d) = shape_mismatch(&v.ty, input, shape, e.span) {
        diags.push(d);
        return None;
    }
    let dim_fits = match v.ty {
        Ty::Arr(d, _) => d == input.unit.dim || b.const_elements(&v).is_some_and(|x| x.iter().all(|x| *x == 0.0)),
        _ => fits(&v.ty, &input.unit.dim),
    };
    if !dim_fits {
        diags.push(wrong_dimension(&v.ty, input, value, e.span));
        return None;
    }
    let values = match v.ty {
        Ty::Arr(..) => b.const_elements(&v),
        _ => v.const_value().map(|x| vec![x]),
    };
    if values.is_none() {
        diags.push(Diagnostic::error("E0001", "an input value compiled to code instead of a constant").at(e.span));
    }
    values
}

/// E0390 for a value of the wrong shape (one number for an array input, or an array for
/// a one-number input), E0750 for an array of another length than declared.
fn shape_mismatch(ty: &Ty, input: &Input, shape: Option<Option<u32>>, span: Span) -> Option<Diagnostic> {
    let d = match (shape, ty) {
        (None, Ty::Arr(_, n)) => {
            Diagnostic::error("E0390", format!("input `{}` is one number, but the value is an array of {n}", input.name))
                .label(format!("this is {}", show_ty(ty)))
                .note(input.span, format!("declared in {}", input.unit_text))
                .hint("give one number; `rdaa eval --csv` evaluates many")
        }
        (Some(_), Ty::Num(_) | Ty::Zero) => {
            let unit = element_unit(input);
            Diagnostic::error("E0390", format!("input `{}` is an array, but the value is one number", input.name))
                .label("one number")
                .note(input.span, format!("declared as {}", input.unit_text))
                .hint(format!(
                    "write the elements in brackets, each with its unit (`{0}=[0.1 {unit}, 0.2 {unit}]`), or `{0}=linspace(a, b, n)`; one number is not repeated",
                    input.name
                ))
        }
        (Some(Some(want)), Ty::Arr(_, n)) if want != *n => {
            Diagnostic::error("E0750", format!("input `{}` has {want} elements, but the value has {n}", input.name))
                .label(format!("{n} elements"))
                .note(input.span, format!("declared as {}", input.unit_text))
                .hint(format!("give `{}` an array of {want} elements", input.name))
        }
        _ => return None,
    };
    Some(d.at(span))
}

/// E0741: a value of another dimension than the input's.
fn wrong_dimension(ty: &Ty, input: &Input, value: &str, span: Span) -> Diagnostic {
    let hint = match ty {
        Ty::Num(d) if *d == crate::units::Dim::NONE => {
            format!("write the value with its unit, e.g. `{}={} {}`", input.name, value.trim(), input.unit_text)
        }
        Ty::Arr(d, _) if *d == crate::units::Dim::NONE => {
            format!("write each element with its unit, e.g. `{}=[0.1 {1}, 0.2 {1}]`", input.name, element_unit(input))
        }
        _ => format!("give `{}` a value in {} or another unit of the same dimension", input.name, input.unit_text),
    };
    let what = if input.array { format!("an array of {}", input.unit.dim) } else { input.unit.dim.to_string() };
    Diagnostic::error("E0741", format!("input `{}` is {what}, but the value is {}", input.name, show_ty(ty)))
        .at(span)
        .label(format!("this is {}", show_ty(ty)))
        .note(input.span, format!("declared in {}", input.unit_text))
        .hint(hint)
}

/// The unit of one element of an input: `m` for one declared `m[3]`.
fn element_unit(input: &Input) -> &str {
    if input.array {
        input.unit_text.rsplit_once('[').map_or(&input.unit_text, |(u, _)| u)
    } else {
        &input.unit_text
    }
}

/// Unknown names (with a "did you mean"), names given twice, required inputs not given.
fn check_names(module: &Module, names: &[(&str, Span)], diags: &mut Vec<Diagnostic>) {
    let declared: Vec<String> = module.inputs.iter().map(|i| i.name.clone()).collect();
    let model = &module.model().id.name;
    for (k, (name, span)) in names.iter().enumerate() {
        if !declared.iter().any(|d| d == name) {
            let hint = match closest(name, declared.iter()) {
                Some(c) => format!("did you mean `{c}`? the inputs of `{model}` are {}", declared.join(", ")),
                None => format!("the inputs of `{model}` are {}", if declared.is_empty() { "(none)".into() } else { declared.join(", ") }),
            };
            diags.push(
                Diagnostic::error("E0742", format!("model `{model}` has no input `{name}`")).at(*span).label("not an input").hint(hint),
            );
        } else if let Some((_, first)) = names[..k].iter().find(|(n, _)| n == name) {
            diags.push(
                Diagnostic::error("E0743", format!("input `{name}` is given twice"))
                    .at(*span)
                    .label("given again here")
                    .note(*first, "first given here")
                    .hint("give each input once (a CSV column and a NAME=VALUE count alike)"),
            );
        }
    }
    for input in module.inputs.iter().filter(|i| !i.has_default) {
        if !names.iter().any(|(n, _)| *n == input.name) {
            let d =
                Diagnostic::error("E0744", format!("input `{}` of `{model}` has no default and is not given", input.name)).at(input.span);
            diags.push(match input.table {
                Some(_) => d
                    .label(format!("declared as {}, without a default", input.unit_text))
                    .hint(format!("add `{}=PATH` (a CSV file, relative to the working folder)", input.name)),
                None if input.array => d.label(format!("declared as {}, without a default", input.unit_text)).hint(format!(
                    "add `{0}=[...]` (e.g. `{0}=[1 {1}, 2 {1}]`), or the columns `{0}[0] [{1}]`, `{0}[1] [{1}]`, ... to the --csv file",
                    input.name,
                    element_unit(input)
                )),
                None => d.label(format!("declared in {}, without a default", input.unit_text)).hint(format!(
                    "add `{}=VALUE` (e.g. `{}=1 {}`), or a `{} [{}]` column to the --csv file",
                    input.name, input.name, input.unit_text, input.name, input.unit_text
                )),
            });
        }
    }
}

// ------------------------------------------------------------------ evaluation

/// Rows per rayon task: many lanes per task keep the scheduling cost small, and the
/// chunking does not change any value (each row is computed alone).
const ROWS_PER_TASK: usize = 512;

/// The outputs (SI) at every row: `fixed` inputs first, then the row's cells, as
/// `ModelFn` was compiled. Rows run 8 at a time as lanes, chunks of rows on rayon, and come
/// back in row order, so the result does not depend on the thread count and each row has
/// exactly the bits of a scalar evaluation.
fn eval_rows(f: &ModelFn, fixed: &[f64], rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    rows.par_chunks(ROWS_PER_TASK)
        .flat_map_iter(|task| {
            let mut scratch = Vec::new();
            let mut out = Vec::with_capacity(task.len());
            for group in task.chunks(LANES) {
                let x = lanes_of(fixed, group);
                let y = f.eval_lanes(&x, &mut scratch);
                for l in 0..group.len() {
                    out.push(y.iter().map(|lane| lane[l]).collect());
                }
            }
            out
        })
        .collect()
}

/// Inputs of up to [`LANES`] rows as lanes; a short last group repeats its last row (the
/// extra lanes are computed and dropped).
fn lanes_of(fixed: &[f64], group: &[Vec<f64>]) -> Vec<Lane> {
    let width = fixed.len() + group[0].len();
    (0..width)
        .map(|i| {
            let mut lane = [0.0; LANES];
            for (l, v) in lane.iter_mut().enumerate() {
                let row = &group[l.min(group.len() - 1)];
                *v = if i < fixed.len() { fixed[i] } else { row[i - fixed.len()] };
            }
            lane
        })
        .collect()
}

/// The same rows one at a time ([`ModelFn::eval`]): the reference the lanes must match.
pub fn eval_rows_scalar(f: &ModelFn, fixed: &[f64], rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut scratch = Vec::new();
    let mut x = Vec::new();
    rows.iter()
        .map(|r| {
            x.clear();
            x.extend_from_slice(fixed);
            x.extend_from_slice(r);
            f.eval(&x, &mut scratch)
        })
        .collect()
}

/// Batched evaluation as `rdaa eval --csv` does it, for benchmarks and tests.
pub fn eval_rows_batched(f: &ModelFn, fixed: &[f64], rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    eval_rows(f, fixed, rows)
}

// ------------------------------------------------------------------ output

fn table_text(outputs: &[Output], values: &[Value]) -> String {
    let name_w = outputs.iter().map(|o| o.name.chars().count()).max().unwrap_or(0);
    let texts: Vec<String> = values.iter().map(Value::text).collect();
    let value_w = texts.iter().map(|t| t.chars().count()).max().unwrap_or(0);
    let mut s = String::new();
    for (o, t) in outputs.iter().zip(&texts) {
        let unit = if o.unit_text == "1" { String::new() } else { format!(" {}", o.unit_text) };
        s.push_str(format!("{:<name_w$} = {:<value_w$}{unit}", o.name, t).trim_end());
        s.push('\n');
    }
    s
}

/// The verdicts after the outputs' lines: `require NAME  holds` (or `fails`), names aligned.
fn verdicts_text(names: &[&str], verdicts: &[bool]) -> String {
    let w = names.iter().map(|n| n.chars().count()).max().unwrap_or(0);
    let mut s = String::new();
    for (n, ok) in names.iter().zip(verdicts) {
        s.push_str(&format!("require {n:<w$}  {}\n", if *ok { "holds" } else { "fails" }));
    }
    s
}

fn json_text(outputs: &[Output], values: &[Value], names: &[&str], verdicts: &[bool]) -> String {
    let fields: Vec<String> = outputs
        .iter()
        .zip(values)
        .map(|(o, v)| format!("    {}: {{\"value\": {}, \"unit\": {}}}", json_string(&o.name), v.json(), json_string(&o.unit_text)))
        .collect();
    let mut s = format!("{{\n  \"outputs\": {{\n{}\n  }}", fields.join(",\n"));
    if !names.is_empty() {
        let verdicts: Vec<String> = names.iter().zip(verdicts).map(|(n, ok)| format!("    {}: {ok}", json_string(n))).collect();
        s.push_str(&format!(",\n  \"requirements\": {{\n{}\n  }}", verdicts.join(",\n")));
    }
    s + "\n}\n"
}

fn json_string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

/// The rows as CSV: a column per output, then one per requirement (`require.NAME`, `true`
/// or `false`).
fn csv_text(outputs: &[Output], rows: &[Vec<Value>], names: &[&str], verdicts: &[Vec<bool>]) -> Result<String, Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = outputs.iter().map(|o| format!("{} [{}]", o.name, o.unit_text)).collect();
    header.extend(names.iter().map(|n| format!("require.{n}")));
    let internal = |e: csv::Error| Error::Internal(format!("writing CSV: {e}"));
    w.write_record(&header).map_err(internal)?;
    for (r, v) in rows.iter().zip(verdicts) {
        w.write_record(r.iter().map(Value::text).chain(v.iter().map(bool::to_string))).map_err(internal)?;
    }
    let bytes = w.into_inner().map_err(|e| Error::Internal(format!("writing CSV: {e}")))?;
    String::from_utf8(bytes).map_err(|e| Error::Internal(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `rotor.forward_flight` with every input an argument, in declaration order.
    fn forward_flight() -> ModelFn {
        let search = SearchPath::new(&[], None);
        let (world, diags) = loader::load_module("rotor.forward_flight", &search);
        assert!(diags.is_empty(), "{diags:?}");
        let m = &world.models["rotor.forward_flight"].item;
        let ins: Vec<&str> = m
            .members
            .iter()
            .filter_map(|x| if let ModelMember::Input { name, .. } = x { Some(name.name.as_str()) } else { None })
            .collect();
        assert_eq!(ins.len(), 11, "the operating points below give 11 inputs");
        ModelFn::new(m, &ins).unwrap()
    }

    #[test]
    fn lanes_match_scalar_bit_for_bit() {
        let f = forward_flight();
        // 1001 rows: not a multiple of 8 nor of ROWS_PER_TASK, so short groups are covered.
        // thrust, rho, radius, blades, chord, tip_speed, V_h, V_c, f, Cd0, kappa.
        let rows: Vec<Vec<f64>> = (0..1001)
            .map(|i| {
                let t = i as f64;
                vec![
                    5.0 + t * 0.037,
                    1.0 + (t % 17.0) * 0.01,
                    0.3 + (t % 7.0) * 0.05,
                    2.0 + t % 3.0,
                    0.04,
                    120.0 + t % 11.0,
                    (t % 29.0) * 0.71,
                    (t % 5.0) - 2.0,
                    0.02,
                    0.01,
                    1.15,
                ]
            })
            .collect();
        let lanes = eval_rows(&f, &[], &rows);
        let scalar = eval_rows_scalar(&f, &[], &rows);
        assert_eq!(lanes.len(), rows.len());
        for (i, (a, b)) in lanes.iter().zip(&scalar).enumerate() {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(b), "row {i}");
        }
        assert!(scalar.iter().flatten().any(|v| *v != 0.0 && v.is_finite()), "the rows computed something");
    }

    #[test]
    fn table_aligns_names_and_values() {
        let u = Unit { dim: crate::units::Dim::NONE, scale: 1.0, offset: 0.0 };
        let outs = vec![
            Output { name: "v_i".into(), unit: u, unit_text: "m/s".into() },
            Output { name: "power".into(), unit: u, unit_text: "W".into() },
            Output { name: "FM".into(), unit: u, unit_text: "1".into() },
        ];
        let t = table_text(&outs, &[Value::Scalar(1.5), Value::Scalar(300.25), Value::Scalar(0.7)]);
        assert_eq!(t, "v_i   = 1.5    m/s\npower = 300.25 W\nFM    = 0.7\n");
        let j = json_text(&outs[..1], &[Value::Scalar(f64::NAN)], &[], &[]);
        assert_eq!(j, "{\n  \"outputs\": {\n    \"v_i\": {\"value\": null, \"unit\": \"m/s\"}\n  }\n}\n");
    }

    #[test]
    fn verdicts_follow_the_outputs() {
        let u = Unit { dim: crate::units::Dim::NONE, scale: 1.0, offset: 0.0 };
        let outs = vec![Output { name: "FM".into(), unit: u, unit_text: "1".into() }];
        assert_eq!(
            verdicts_text(&["tip_mach", "rpm_positive"], &[false, true]),
            "require tip_mach      fails\nrequire rpm_positive  holds\n"
        );
        let j = json_text(&outs, &[Value::Scalar(0.5)], &["tip_mach"], &[false]);
        assert_eq!(j, "{\n  \"outputs\": {\n    \"FM\": {\"value\": 0.5, \"unit\": \"1\"}\n  },\n  \"requirements\": {\n    \"tip_mach\": false\n  }\n}\n");
        let c = csv_text(&outs, &[vec![Value::Scalar(0.5)]], &["tip_mach"], &[vec![true]]).unwrap();
        assert_eq!(c, "FM [1],require.tip_mach\n0.5,true\n");
    }
}
