//! `rdaa eval` for programs that embed rdaa (the Python package): the same module loading,
//! input checking, compiled `ModelFn` and batched lanes as `rdaa eval --csv`, with inputs
//! handed over as numbers instead of command-line text.

use std::path::{Path, PathBuf};

use super::{compile, is_file, load, value_of, Input, Module, Request};
use crate::check::expr::closest;
use crate::check::ModelFn;
use crate::diag::{self, Diagnostic, Severity};
use crate::error::Error;
use crate::loader::{self, SearchPath, World};
use crate::units::Unit;
use crate::vm::{Lane, LANES};

/// A model module loaded and checked, ready to be compiled for a set of given inputs.
pub struct Embedded {
    module: Module,
}

/// A declared input or output: its name and unit as written, and the unit's size in SI.
#[derive(Clone, Debug)]
pub struct Port {
    pub name: String,
    /// The unit as declared (`kg/m^3`, `m[]`, `1`).
    pub unit: String,
    /// The dimension in SI base units (`kg m^-3`).
    pub dimension: String,
    /// SI value = value in `unit` * scale + offset.
    pub scale: f64,
    pub offset: f64,
    pub has_default: bool,
    /// Declared as an array or a table: it can only keep its default here.
    pub fixed: bool,
}

/// A module that failed to load: what `rdaa eval` prints, and the diagnostics behind it
/// with the sources they point into.
pub struct LoadError {
    /// The text of the error: the diagnostics rendered, or `rdaa eval`'s own report when
    /// they are none (an error that points nowhere, such as a file that defines no model).
    pub report: String,
    /// The errors found loading and checking the module (none for such an error).
    pub diags: Vec<Diagnostic>,
    pub world: World,
}

impl std::fmt::Debug for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoadError").field("report", &self.report).field("diags", &self.diags).finish_non_exhaustive()
    }
}

impl LoadError {
    /// The diagnostics of a module that `rdaa eval` failed to load with `error`: `rdaa eval`
    /// reports them as text only, so the module is loaded and checked again, as `rdaa
    /// check` would, to keep each one with its place.
    fn diagnose(module: &str, models: &[PathBuf], error: Error) -> LoadError {
        let (world, mut diags) = if is_file(module) {
            let path = Path::new(module);
            loader::load(path, &SearchPath::new(models, Some(path)))
        } else {
            let search = SearchPath::new(models, None);
            match search.problems() {
                p if p.is_empty() => loader::load_module(module, &search),
                p => (World::default(), p),
            }
        };
        // As `rdaa eval`: the loader's diagnostics when it found errors, else the checker's
        // errors.
        if !diags.iter().any(|d| d.severity == Severity::Error) {
            diags = if world.models.is_empty() { Vec::new() } else { crate::check::Context::new(&world).finish_diags() };
            diags.retain(|d| d.severity == Severity::Error);
        }
        // A file that loads and checks cleanly but defines no model, or several (E0740).
        if diags.is_empty() && is_file(module) && world.root_file.is_some() {
            diags.extend(crate::eval::one_model_in_file(&world, Path::new(module)).err());
        }
        let report = if diags.is_empty() { error.report() } else { diag::render(&world.sources, &diags) };
        LoadError { report, diags, world }
    }
}

/// A model compiled for given inputs: outputs (SI) and requirement verdicts from
/// [`eval_columns`].
pub struct Compiled {
    pub f: ModelFn,
    /// Output names as compiled (an array output is one name per element).
    pub outputs: Vec<String>,
    /// Requirement names, in declaration order (a nested model's named by its stage,
    /// `front.thrust_limit`), as `rdaa eval` prints them.
    pub requirements: Vec<String>,
}

impl Embedded {
    /// Loads `module` (an id on the search path, or a `.rdaa` file defining one model) as
    /// `rdaa eval` does, with `models` searched first.
    pub fn load(module: &str, models: &[PathBuf]) -> Result<Embedded, LoadError> {
        let req = Request { module, assignments: &[], csv: None, json: false, models };
        match load(&req) {
            Ok(module) => Ok(Embedded { module }),
            Err(e) => Err(LoadError::diagnose(module, models, e)),
        }
    }

    pub fn id(&self) -> &str {
        &self.module.model().id.name
    }

    pub fn title(&self) -> &str {
        self.module.model().title.as_ref().map(|t| t.value.as_str()).unwrap_or("")
    }

    pub fn inputs(&self) -> Vec<Port> {
        self.module
            .inputs
            .iter()
            .map(|i| Port {
                name: i.name.clone(),
                unit: i.unit_text.clone(),
                dimension: i.unit.dim.to_string(),
                scale: i.unit.scale,
                offset: i.unit.offset,
                has_default: i.has_default,
                fixed: i.array || i.table.is_some(),
            })
            .collect()
    }

    pub fn outputs(&self) -> Vec<Port> {
        self.module
            .outputs
            .iter()
            .map(|o| Port {
                name: o.name.clone(),
                unit: o.unit_text.clone(),
                dimension: o.unit.dim.to_string(),
                scale: o.unit.scale,
                offset: o.unit.offset,
                has_default: false,
                fixed: false,
            })
            .collect()
    }

    fn input(&self, name: &str) -> Result<&Input, String> {
        if let Some(i) = self.module.inputs.iter().find(|i| i.name == name) {
            if i.array || i.table.is_some() {
                return Err(format!(
                    "input `{name}` of `{}` is declared as {}: it keeps its default here (run the model as a stage of a study to bind it)",
                    self.id(),
                    i.unit_text
                ));
            }
            return Ok(i);
        }
        let declared: Vec<String> = self.module.inputs.iter().map(|i| i.name.clone()).collect();
        let guess = closest(name, declared.iter()).map(|c| format!("did you mean `{c}`? ")).unwrap_or_default();
        Err(format!("model `{}` has no input `{}`; {guess}its inputs are {}", self.id(), diag::shorten(name), declared.join(", ")))
    }

    /// The SI value of a value written as in the language (`"25.2 N"`, `"15 degC"`,
    /// `"190 mm"`) for input `name`, dimension-checked as `rdaa eval NAME=VALUE` checks it.
    /// The error is the rendered diagnostic.
    pub fn si_of_text(&mut self, name: &str, text: &str) -> Result<f64, String> {
        let input = self.input(name)?.clone_for_value();
        let arg = format!("{name}={text}");
        let fid = self.module.world.sources.add(format!("value of `{}`", diag::shorten(name)), None, arg);
        let mut diags = Vec::new();
        match value_of(fid, name.len() + 1, text, &input, &mut diags) {
            Some(v) if diags.is_empty() => Ok(v),
            _ => Err(diag::render(&self.module.world.sources, &diags)),
        }
    }

    /// The unit `unit_text` (`"km/h"`) for input `name`: its scale and offset to SI, after
    /// checking that it measures what the input measures.
    pub fn unit_for(&self, name: &str, unit_text: &str) -> Result<Unit, String> {
        let input = self.input(name)?;
        let u = crate::unit_expr::parse_unit_text(unit_text).map_err(|e| format!("`{}` is not a unit: {e}", diag::shorten(unit_text)))?;
        if u.dim != input.unit.dim {
            return Err(format!(
                "input `{name}` is {} (declared in {}), but `{}` is {}",
                input.unit.dim,
                input.unit_text,
                diag::shorten(unit_text),
                u.dim
            ));
        }
        Ok(u)
    }

    /// Compiles the model with `given` as its arguments in this order (every other input
    /// keeps its default). Missing required inputs and unknown names are errors.
    pub fn compile(&self, given: &[&str]) -> Result<Compiled, String> {
        for (k, name) in given.iter().enumerate() {
            self.input(name)?;
            if given[..k].contains(name) {
                return Err(format!("input `{name}` is given twice"));
            }
        }
        let missing: Vec<&str> =
            self.module.inputs.iter().filter(|i| !i.has_default && !given.contains(&i.name.as_str())).map(|i| i.name.as_str()).collect();
        if !missing.is_empty() {
            return Err(format!("model `{}` needs {}: they have no default", self.id(), missing.join(", ")));
        }
        let f = compile(&self.module, given, &[]).map_err(|e| e.report())?;
        let outputs = f.outputs.iter().map(|(n, _)| n.clone()).collect();
        let requirements = f.requirements.iter().map(|(n, _)| n.clone()).collect();
        Ok(Compiled { f, outputs, requirements })
    }
}

impl Input {
    /// The parts of an input that checking a value needs (the world is borrowed mutably
    /// meanwhile, to hold the value's text).
    fn clone_for_value(&self) -> Input {
        Input {
            name: self.name.clone(),
            span: self.span,
            unit: self.unit,
            unit_text: self.unit_text.clone(),
            has_default: self.has_default,
            array: self.array,
            table: self.table,
        }
    }
}

/// The outputs (SI) at `n` points given as columns: `fixed` inputs first, then one column
/// of `n` values per remaining argument, as [`Embedded::compile`] was given them. The same
/// lanes and chunks as `rdaa eval --csv` ([`super::eval_rows_batched`]), read from columns
/// instead of rows (no allocation per point); each point gets the bits of a one-point
/// evaluation, whatever the thread count. One column of `n` values per output, then one per
/// requirement (1.0 where it holds, 0.0 where it fails), as [`ModelFn::eval_lanes`] gives them.
pub fn eval_columns(f: &ModelFn, fixed: &[f64], columns: &[&[f64]], n: usize) -> Vec<Vec<f64>> {
    use rayon::prelude::*;
    let width = f.outputs.len() + f.requirements.len();
    let starts: Vec<usize> = (0..n).step_by(super::ROWS_PER_TASK).collect();
    let parts: Vec<Vec<Vec<f64>>> = starts
        .par_iter()
        .map(|&start| {
            let end = (start + super::ROWS_PER_TASK).min(n);
            let mut scratch = Vec::new();
            let mut out: Vec<Vec<f64>> = vec![Vec::with_capacity(end - start); width];
            for group in (start..end).step_by(LANES) {
                let len = (end - group).min(LANES);
                let x = lanes_at(fixed, columns, group, len);
                let y = f.eval_lanes(&x, &mut scratch);
                for (col, lane) in out.iter_mut().zip(&y) {
                    col.extend_from_slice(&lane[..len]);
                }
            }
            out
        })
        .collect();
    let mut out: Vec<Vec<f64>> = vec![Vec::with_capacity(n); width];
    for part in parts {
        for (col, piece) in out.iter_mut().zip(part) {
            col.extend(piece);
        }
    }
    out
}

/// Inputs of the `len` points from `first` as lanes; a short group repeats its last point,
/// as `rdaa eval --csv` does (the extra lanes are computed and dropped).
fn lanes_at(fixed: &[f64], columns: &[&[f64]], first: usize, len: usize) -> Vec<Lane> {
    let mut x: Vec<Lane> = fixed.iter().map(|&v| [v; LANES]).collect();
    for c in columns {
        let mut lane = [0.0; LANES];
        for (l, v) in lane.iter_mut().enumerate() {
            *v = c[first + l.min(len - 1)];
        }
        x.push(lane);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Columns give the bits of `rdaa eval --csv`'s rows, with fixed inputs, a point count
    /// that is a multiple of neither 8 nor the task size, and no point at all.
    #[test]
    fn columns_match_rows_bit_for_bit() {
        let m = Embedded::load("rotor.forward_flight", &[]).unwrap();
        let c = m.compile(&["radius", "blades", "chord", "f", "thrust", "rho", "tip_speed", "V_h"]).unwrap();
        let fixed = [0.19, 2.0, 0.03, 0.01];
        let n = 1037;
        let cols: Vec<Vec<f64>> =
            (0..4).map(|k| (0..n).map(|i| [5.0, 1.0, 120.0, 0.0][k] + (i as f64 * 0.37) % [50.0, 0.3, 40.0, 25.0][k]).collect()).collect();
        let rows: Vec<Vec<f64>> = (0..n).map(|i| cols.iter().map(|c| c[i]).collect()).collect();
        let by_rows = super::super::eval_rows_batched(&c.f, &fixed, &rows);
        let slices: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
        let by_cols = eval_columns(&c.f, &fixed, &slices, n);
        assert_eq!(by_cols.len(), c.outputs.len() + c.requirements.len());
        for (o, col) in by_cols.iter().enumerate() {
            assert_eq!(col.len(), n);
            for (i, v) in col.iter().enumerate() {
                assert_eq!(v.to_bits(), by_rows[i][o].to_bits(), "output {o} row {i}");
            }
        }
        assert!(by_cols.iter().flatten().any(|v| v.is_finite() && *v != 0.0));
        assert!(eval_columns(&c.f, &fixed, &slices, 0).iter().all(Vec::is_empty));
    }

    /// A requirement's verdict follows the outputs, one column per requirement, with the
    /// bits of `rdaa eval --csv`'s rows (`demo.pack`: `charged` is energy >= reserve).
    #[test]
    fn columns_carry_the_requirement_verdicts() {
        let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/sweeps/model_require.rdaa");
        let c = Embedded::load(file, &[]).unwrap().compile(&["energy"]).unwrap();
        assert_eq!((c.outputs.as_slice(), c.requirements.as_slice()), (&["left".to_string()][..], &["charged".to_string()][..]));
        let energy: Vec<f64> = (0..11).map(|i| i as f64).collect();
        let cols = eval_columns(&c.f, &[], &[&energy], energy.len());
        let rows: Vec<Vec<f64>> = energy.iter().map(|e| vec![*e]).collect();
        let by_rows = super::super::eval_rows_batched(&c.f, &[], &rows);
        for (i, e) in energy.iter().enumerate() {
            assert_eq!(cols[0][i], e - 5.0, "left at {e} J");
            assert_eq!(cols[1][i], if *e >= 5.0 { 1.0 } else { 0.0 }, "charged at {e} J");
            assert_eq!([cols[0][i].to_bits(), cols[1][i].to_bits()], [by_rows[i][0].to_bits(), by_rows[i][1].to_bits()]);
        }
    }

    /// A module that fails to load keeps its diagnostics, each with its place when it has one.
    #[test]
    fn load_errors_keep_their_diagnostics() {
        let Err(e) = Embedded::load("rotor.no_such_model", &[]) else { panic!("an unknown module loaded") };
        assert_eq!(e.diags.iter().map(|d| d.code).collect::<Vec<_>>(), ["E0206"]);
        assert_eq!(e.report, diag::render(&e.world.sources, &e.diags));
        let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/errors/001_missing_closing_brace.rdaa");
        let Err(e) = Embedded::load(file, &[]) else { panic!("a file with a syntax error loaded") };
        let places: Vec<_> = e.diags.iter().map(|d| (d.code, d.span.map(|s| e.world.sources.line_col(s.file, s.start)))).collect();
        assert_eq!(places, [("E0100", Some((7, 1)))]);
        // A clean file that defines no model: E0740, a diagnostic without a place.
        let study = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/thesis.rdaa");
        let Err(e) = Embedded::load(study, &[]) else { panic!("a study file loaded as a model") };
        assert_eq!(e.diags.iter().map(|d| (d.code, d.span.is_some())).collect::<Vec<_>>(), [("E0740", false)]);
        assert!(e.report.contains("defines no model"), "{}", e.report);
    }
}
