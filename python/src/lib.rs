//! `rdaa._native`: the compiled half of the Python package. It drives the library's own
//! entry points (the loader, `check::everything`, `check::study` then `exec::run_study`,
//! `rdaa eval`'s compiled models and batched lanes) and hands back plain Python values;
//! `rdaa/__init__.py` turns them into DataFrames, numpy arrays and exceptions.
//!
//! No panic crosses into Python: every entry point runs under `catch_unwind` and turns one
//! into a RuntimeError naming it as a bug of rdaa.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use rdaa::check::sweep::SweepPlan;
use rdaa::diag::{self, Diagnostic, Severity};
use rdaa::eval::embed::{Compiled, Embedded, Port};
use rdaa::loader::{self, SearchPath, World};
use rdaa::output::{Cell, Table};
use rdaa::sweep::optimize as search;

pyo3::create_exception!(
    _native,
    NativeStudyError,
    pyo3::exceptions::PyException,
    "A study or model with errors: args are (rendered text, list of diagnostic dicts)."
);

/// Runs `f`, turning a panic into a RuntimeError.
fn guarded<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let why = p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned()).unwrap_or_default();
            Err(PyRuntimeError::new_err(format!("internal error in rdaa ({what}): {why}; this is a bug of rdaa, please report it")))
        }
    }
}

fn search_dirs(models: Option<Vec<PathBuf>>) -> Vec<PathBuf> {
    models.unwrap_or_default()
}

/// One diagnostic as a dict: where it points (1-based line and column), and its rendered text.
fn diagnostic<'py>(py: Python<'py>, world: &World, d: &Diagnostic) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("code", d.code)?;
    out.set_item("severity", if d.severity == Severity::Error { "error" } else { "warning" })?;
    out.set_item("message", &d.message)?;
    let (file, line, column) = match d.span {
        Some(s) => {
            let (l, c) = world.sources.line_col(s.file, s.start);
            (Some(world.sources.get(s.file).name.clone()), Some(l), Some(c))
        }
        None => (None, None, None),
    };
    out.set_item("file", file)?;
    out.set_item("line", line)?;
    out.set_item("column", column)?;
    out.set_item("label", d.label.as_deref())?;
    out.set_item("hint", d.hint.as_deref())?;
    let one = diag::render(&world.sources, std::slice::from_ref(d));
    // `render` closes a list with its count of errors; one diagnostic needs no count.
    let one = one.strip_suffix("1 error found\n").unwrap_or(&one).trim_end().to_string();
    out.set_item("rendered", one)?;
    Ok(out)
}

fn diagnostics<'py>(py: Python<'py>, world: &World, diags: &[Diagnostic]) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for d in diags {
        list.append(diagnostic(py, world, d)?)?;
    }
    Ok(list)
}

/// A failed check or run: its diagnostics, or a message where there is no diagnostic (a
/// file that defines no study), as `rdaa run` reports them.
struct Failure {
    diags: Vec<Diagnostic>,
    message: Option<String>,
}

impl From<Vec<Diagnostic>> for Failure {
    fn from(diags: Vec<Diagnostic>) -> Failure {
        Failure { diags, message: None }
    }
}

fn study_error(py: Python<'_>, world: &World, failure: &Failure) -> PyErr {
    let diags = &failure.diags;
    let mut rendered = if diags.is_empty() { String::new() } else { diag::render(&world.sources, diags) };
    if let Some(m) = &failure.message {
        rendered.push_str(&format!("error: {m}\n"));
    }
    match diagnostics(py, world, diags) {
        Ok(list) => NativeStudyError::new_err((rendered, list.unbind())),
        Err(e) => e,
    }
}

fn has_errors(diags: &[Diagnostic]) -> bool {
    diags.iter().any(|d| d.severity == Severity::Error)
}

/// `rdaa check FILE`: every diagnostic (errors and warnings) of the file, its study and
/// its sweeps, as `rdaa check` finds them.
#[pyfunction]
#[pyo3(signature = (path, models=None, study=None))]
fn check<'py>(py: Python<'py>, path: PathBuf, models: Option<Vec<PathBuf>>, study: Option<String>) -> PyResult<Bound<'py, PyList>> {
    guarded("check", || {
        let dirs = search_dirs(models);
        let (world, diags) = py.allow_threads(|| {
            let search = SearchPath::new(&dirs, Some(&path));
            let (world, mut diags) = loader::load(&path, &search);
            if world.root_file.is_some() {
                diags.extend(rdaa::check::everything(&world, study.as_deref()).diags);
            }
            (world, diags)
        });
        diagnostics(py, &world, &diags)
    })
}

/// A results table by columns: names, units and one list of values per column.
fn table<'py>(py: Python<'py>, t: &Table) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let names: Vec<&str> = t.columns.iter().map(|(n, _)| n.as_str()).collect();
    let units: Vec<&str> = t.columns.iter().map(|(_, u)| u.as_str()).collect();
    out.set_item("columns", names)?;
    out.set_item("units", units)?;
    let values = PyList::empty(py);
    for c in 0..t.columns.len() {
        let col = PyList::empty(py);
        for row in &t.rows {
            match &row[c] {
                Cell::Text(s) => col.append(s)?,
                Cell::Int(i) => col.append(*i)?,
                Cell::Num(x) => col.append(*x)?,
                Cell::Bool(b) => col.append(*b)?,
            }
        }
        values.append(col)?;
    }
    out.set_item("values", values)?;
    Ok(out)
}

/// What a run produced, before it is handed to Python.
struct Ran {
    name: String,
    title: String,
    legs: Table,
    missions: Table,
    /// Outputs that are not finite, legs that did not end: the run's own errors.
    faults: Vec<Diagnostic>,
}

fn run_checked(world: &World, path: &Path, threads: Option<usize>, which: Option<&str>) -> Result<Ran, Failure> {
    let (st, diags) = rdaa::check::study(world, which);
    if has_errors(&diags) {
        return Err(diags.into());
    }
    let Some(st) = st else {
        let message = format!(
            "{} defines no study\n  = hint: a study file has `study name {{ integrator euler step 1 s  run <pipeline> on <geometries> over <missions> }}`",
            loader::shown_path(path)
        );
        return Err(Failure { diags: Vec::new(), message: Some(message) });
    };
    let results = match threads {
        // The results do not depend on the thread count; a pool of the asked size runs it.
        Some(n) => match rayon::ThreadPoolBuilder::new().num_threads(n).build() {
            Ok(pool) => pool.install(|| rdaa::exec::run_study(&st)),
            Err(e) => return Err(Failure { diags: Vec::new(), message: Some(format!("cannot start {n} threads: {e}")) }),
        },
        None => rdaa::exec::run_study(&st),
    };
    let mut faults = rdaa::finite::check(&st, &results);
    faults.extend(rdaa::unended::check(&st, &results, &world.sources));
    Ok(Ran {
        name: st.name.clone(),
        title: st.title.clone(),
        legs: rdaa::output::legs_table(&st, &results),
        missions: rdaa::output::missions_table(&st, &results),
        faults,
    })
}

/// `rdaa run FILE`: load, check, plan the study, run it; the legs and missions tables by
/// columns. A study with errors raises NativeStudyError; so do a run's own faults (outputs
/// not finite), with the tables as a third argument, as `rdaa run` writes them and exits 1.
#[pyfunction]
#[pyo3(signature = (path, threads=None, models=None, study=None))]
fn run<'py>(
    py: Python<'py>,
    path: PathBuf,
    threads: Option<usize>,
    models: Option<Vec<PathBuf>>,
    study: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded("run", || {
        if threads == Some(0) {
            return Err(PyValueError::new_err("threads must be at least 1 (the results do not depend on it)"));
        }
        let dirs = search_dirs(models);
        let (world, ran) = py.allow_threads(|| {
            let search = SearchPath::new(&dirs, Some(&path));
            let (world, diags) = loader::load(&path, &search);
            if world.root_file.is_none() || has_errors(&diags) {
                return (world, Err(diags.into()));
            }
            let ran = run_checked(&world, &path, threads, study.as_deref());
            (world, ran)
        });
        let ran = ran.map_err(|d| study_error(py, &world, &d))?;
        let out = PyDict::new(py);
        out.set_item("study", &ran.name)?;
        out.set_item("title", &ran.title)?;
        out.set_item("legs", table(py, &ran.legs)?)?;
        out.set_item("missions", table(py, &ran.missions)?)?;
        out.set_item("faults", diagnostics(py, &world, &ran.faults)?)?;
        out.set_item("faults_rendered", if ran.faults.is_empty() { String::new() } else { diag::render(&world.sources, &ran.faults) })?;
        Ok(out)
    })
}

/// Loads, checks and plans the sweep of `path` (`which` when the file defines several), as
/// `rdaa sweep` and `rdaa optimize` do.
fn load_plan(py: Python<'_>, path: &Path, models: Option<Vec<PathBuf>>, which: Option<&str>) -> PyResult<SweepPlan> {
    let dirs = search_dirs(models);
    let (world, plan) = py.allow_threads(|| {
        let search = SearchPath::new(&dirs, Some(path));
        let (world, mut diags) = loader::load(path, &search);
        if world.root_file.is_none() || has_errors(&diags) {
            return (world, Err(diags));
        }
        let (plan, more) = rdaa::check::sweep(&world, which);
        diags.extend(more);
        match plan {
            Some(p) if !has_errors(&diags) => (world, Ok(p)),
            _ => (world, Err(diags)),
        }
    });
    plan.map_err(|d| {
        let message = d.is_empty().then(|| format!("{} defines no sweep", loader::shown_path(path)));
        study_error(py, &world, &Failure { diags: d, message })
    })
}

fn check_threads(threads: Option<usize>) -> PyResult<()> {
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be at least 1 (the results do not depend on it)"));
    }
    Ok(())
}

/// A pool of `threads` workers (default: one per core).
fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the threads: {e}")))
}

/// Runs `job` in `pool` on a thread of its own while this one, with the GIL released
/// between looks, checks for Ctrl-C. The first Ctrl-C sets `stop` (the job then ends soon,
/// leaving nothing half-written) and is returned, as the KeyboardInterrupt to raise, once
/// the job has ended.
fn interruptible<T: Send>(
    py: Python<'_>,
    pool: &rayon::ThreadPool,
    stop: &AtomicBool,
    job: impl FnOnce() -> T + Send,
) -> (T, Option<PyErr>) {
    let mut stopped_by = None;
    let result = std::thread::scope(|s| {
        let job = s.spawn(|| pool.install(job));
        while !job.is_finished() {
            py.allow_threads(|| std::thread::sleep(std::time::Duration::from_millis(20)));
            if stopped_by.is_none() {
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::SeqCst);
                    stopped_by = Some(e);
                }
            }
        }
        job.join()
    });
    match result {
        Ok(r) => (r, stopped_by),
        Err(p) => std::panic::resume_unwind(p),
    }
}

/// What a sweep from Python returns: (points in all, evaluated, complete, the columns of
/// points.csv, their units).
type SweepDone = (u64, u64, bool, Vec<String>, Vec<String>);

/// `rdaa sweep FILE --out DIR [--limit N] [--sweep NAME]`: plans the sweep as `rdaa sweep` does and runs
/// it into `out` (points.csv, ranking.csv, sweep.json). A KeyboardInterrupt stops it after
/// the current wave, with a valid partial points.csv, as Ctrl-C does to `rdaa sweep`.
/// Returns (points in all, evaluated, complete, the columns of points.csv and their units).
#[pyfunction]
#[pyo3(signature = (path, out, limit=None, threads=None, models=None, force=false, sweep=None))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    path: PathBuf,
    out: PathBuf,
    limit: Option<u64>,
    threads: Option<usize>,
    models: Option<Vec<PathBuf>>,
    force: bool,
    sweep: Option<String>,
) -> PyResult<SweepDone> {
    guarded("sweep", || {
        check_threads(threads)?;
        let plan = load_plan(py, &path, models, sweep.as_deref())?;
        let interrupted = Arc::new(AtomicBool::new(false));
        let opts = rdaa::sweep::RunOptions { limit, shard: None, resume: false, force, progress: false, interrupted: interrupted.clone() };
        let (result, stopped_by) = interruptible(py, &pool(threads)?, &interrupted, || rdaa::sweep::run(&plan, &out, &opts));
        let summary = result.map_err(pyo3::exceptions::PyOSError::new_err)?;
        if let Some(e) = stopped_by {
            return Err(e);
        }
        let columns = rdaa::sweep::points::header_fields(&plan);
        Ok((plan.points, summary.evaluated, summary.complete, columns, rdaa::sweep::units(&plan)))
    })
}

/// The options of `rdaa optimize`, refused as its command line refuses them.
/// (The seed is set once the sweep is planned: its default is the sweep's.)
fn optimize_options(starts: u64, searches: usize, max_evals: u64, tol: f64, seed: u64) -> PyResult<search::Options> {
    if starts == 0 || max_evals == 0 {
        return Err(PyValueError::new_err("starts and max_evals must be at least 1"));
    }
    if starts > max_evals {
        return Err(PyValueError::new_err(format!(
            "starts={starts} is more than max_evals={max_evals}: the starting designs are evaluations too; ask for fewer starts or a larger budget"
        )));
    }
    if !(tol > 0.0 && tol < 1.0) {
        return Err(PyValueError::new_err(format!("tol={tol}: the tolerance must be a number between 0 and 1, e.g. 1e-6")));
    }
    Ok(search::Options { starts, searches, max_evals, tol, seed })
}

/// `rdaa optimize FILE [--out DIR]`: searches the sweep's design space as `rdaa optimize`
/// does, with the same options and defaults, and returns its tables (optimum, trace, by
/// columns with units), the text of optimize.json and the report it prints. With `out`, the
/// three files are written there too, as `rdaa optimize --out` writes them; a Ctrl-C
/// (KeyboardInterrupt) ends the search within a moment and writes nothing.
#[pyfunction]
#[pyo3(signature = (path, out=None, starts=64, searches=3, max_evals=5000, tol=1e-6, seed=None, threads=None, models=None, sweep=None))]
#[allow(clippy::too_many_arguments)]
fn optimize<'py>(
    py: Python<'py>,
    path: PathBuf,
    out: Option<PathBuf>,
    starts: u64,
    searches: usize,
    max_evals: u64,
    tol: f64,
    seed: Option<u64>,
    threads: Option<usize>,
    models: Option<Vec<PathBuf>>,
    sweep: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded("optimize", || {
        check_threads(threads)?;
        let mut opts = optimize_options(starts, searches, max_evals, tol, 0)?;
        let plan = load_plan(py, &path, models, sweep.as_deref())?;
        opts.seed = seed.unwrap_or_else(|| search::default_seed(&plan));
        let os_error = |e: String| pyo3::exceptions::PyOSError::new_err(e);
        let _lock = match &out {
            Some(dir) => Some(
                rdaa::output::lock_folder(dir, "rdaa.optimize (Python)")
                    .map_err(|e| os_error(e.to_string().trim_start_matches("error: ").to_string()))?,
            ),
            None => None,
        };
        let stop = AtomicBool::new(false);
        let (outcome, stopped_by) = interruptible(py, &pool(threads)?, &stop, || search::optimize_until(&plan, &opts, &stop));
        if let Some(e) = stopped_by {
            return Err(e);
        }
        let outcome = outcome.ok_or_else(|| PyRuntimeError::new_err("the search stopped without a Ctrl-C"))?;
        let written = match &out {
            Some(dir) => Some(search::write(&plan, &opts, &outcome, dir).map_err(os_error)?),
            None => None,
        };
        let (optimum, trace) = search::tables(&plan, &outcome);
        let manifest = search::manifest(&plan, &opts, &outcome).map_err(PyRuntimeError::new_err)?;
        let result = PyDict::new(py);
        result.set_item("optimum", table(py, &optimum)?)?;
        result.set_item("trace", table(py, &trace)?)?;
        result.set_item("manifest", String::from_utf8_lossy(&manifest))?;
        result.set_item("report", search::report(&plan, &outcome))?;
        result.set_item("files", written.map(|w| w.iter().map(|p| p.display().to_string()).collect::<Vec<_>>()))?;
        Ok(result)
    })
}

fn port_tuple(p: &Port) -> (String, String, String, f64, f64, bool, bool) {
    (p.name.clone(), p.unit.clone(), p.dimension.clone(), p.scale, p.offset, p.has_default, p.fixed)
}

/// A model module, loaded and checked as `rdaa eval` loads it.
#[pyclass(module = "rdaa._native", unsendable)]
struct NativeModel {
    inner: Embedded,
}

fn f64s(bytes: &[u8]) -> Vec<f64> {
    bytes.chunks_exact(8).map(|c| f64::from_ne_bytes(c.try_into().unwrap_or([0; 8]))).collect()
}

#[pymethods]
impl NativeModel {
    #[new]
    #[pyo3(signature = (module, models=None))]
    fn new(py: Python<'_>, module: &str, models: Option<Vec<PathBuf>>) -> PyResult<NativeModel> {
        guarded("Model", || {
            let dirs = search_dirs(models);
            match Embedded::load(module, &dirs) {
                Ok(inner) => Ok(NativeModel { inner }),
                Err(e) => Err(NativeStudyError::new_err((e.report, diagnostics(py, &e.world, &e.diags)?.unbind()))),
            }
        })
    }

    fn id(&self) -> String {
        self.inner.id().to_string()
    }

    fn title(&self) -> String {
        self.inner.title().to_string()
    }

    /// (name, unit, dimension, scale, offset, has_default, fixed) of every input.
    fn inputs(&self) -> Vec<(String, String, String, f64, f64, bool, bool)> {
        self.inner.inputs().iter().map(port_tuple).collect()
    }

    fn outputs(&self) -> Vec<(String, String, String, f64, f64, bool, bool)> {
        self.inner.outputs().iter().map(port_tuple).collect()
    }

    /// The SI value of `"25.2 N"` for input `name` (ValueError with the rendered diagnostic).
    fn si_of_text(&mut self, name: &str, text: &str) -> PyResult<f64> {
        guarded("si_of_text", || self.inner.si_of_text(name, text).map_err(PyValueError::new_err))
    }

    /// (scale, offset) of `unit` to SI, checked against the dimension of input `name`.
    fn unit_for(&self, name: &str, unit: &str) -> PyResult<(f64, f64)> {
        guarded("unit_for", || self.inner.unit_for(name, unit).map(|u| (u.scale, u.offset)).map_err(PyValueError::new_err))
    }

    /// Evaluates the model: `fixed` inputs hold for every row (one SI number each), `rows`
    /// inputs are columns of `n` SI numbers (native-endian f64 bytes). Returns the output
    /// names, the requirement names, and one column of `n` numbers (bytes) each, the outputs'
    /// (SI) then the requirements' (1.0 where it holds, 0.0 where it fails), through the
    /// lanes of `rdaa eval --csv` (`eval_columns`), with the GIL released.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        fixed: Vec<(String, f64)>,
        rows: Vec<(String, Vec<u8>)>,
        n: usize,
    ) -> PyResult<(Vec<String>, Vec<String>, Vec<Bound<'py, PyBytes>>)> {
        guarded("evaluate", || {
            let names: Vec<&str> = fixed.iter().map(|(k, _)| k.as_str()).chain(rows.iter().map(|(k, _)| k.as_str())).collect();
            let Compiled { f, outputs, requirements } = self.inner.compile(&names).map_err(PyValueError::new_err)?;
            let fixed_si: Vec<f64> = fixed.iter().map(|(_, v)| *v).collect();
            let columns: Vec<Vec<f64>> = rows.iter().map(|(_, b)| f64s(b)).collect();
            if let Some((name, _)) = rows.iter().zip(&columns).find(|(_, c)| c.len() != n).map(|(r, _)| r) {
                return Err(PyValueError::new_err(format!("input `{name}` does not have {n} values")));
            }
            let out_columns = py.allow_threads(|| {
                let cols: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
                let values = rdaa::eval::embed::eval_columns(&f, &fixed_si, &cols, n);
                values.iter().map(|c| c.iter().flat_map(|v| v.to_ne_bytes()).collect::<Vec<u8>>()).collect::<Vec<_>>()
            });
            Ok((outputs, requirements, out_columns.iter().map(|c| PyBytes::new(py, c)).collect()))
        })
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_class::<NativeModel>()?;
    m.add("NativeStudyError", m.py().get_type::<NativeStudyError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
