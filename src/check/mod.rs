//! The checking phase: a loaded [`World`] becomes checked, compiled plans. Runs, sweeps, the
//! optimizer and the figures all get their plans from the entry points here, and each checks
//! the world once through one [`Context`].
//!
//! ```text
//! World ─▶ Context::new ─┬─▶ study::plan ─▶ Study       (rdaa run, graph, disasm, plot missions)
//!  (models, missions,    └─▶ sweep::plan ─▶ SweepPlan   (rdaa sweep, optimize)
//!   geometries checked
//!   once, on their own)      both compile pipelines with pipeline::compile
//! ```
//!
//! Expressions are checked and compiled in one walk (`expr`): the type (a dimension) and the
//! compiled value (a constant or a slot) come out together, and the checker needs the value
//! to type `x^y`.

use std::collections::{HashMap, HashSet};
use std::sync::Arc;

use crate::atmosphere::{self, Atmosphere};
use crate::diag::{Diagnostic, Severity, Span};
use crate::loader::World;
use crate::syntax::ast;
use crate::units::Dim;

pub mod array;
pub mod course;
pub mod event;
pub mod expr;
pub mod fault;
mod function;
pub mod geometry;
pub mod graph;
pub mod mission;
pub mod model;
pub mod model_fn;
pub mod pipeline;
pub mod query;
pub mod require;
pub mod solve;
pub mod study;
pub mod sweep;
mod table_value;
pub mod variant;

pub use expr::Departure;
pub use mission::{LegData, MissionData};
pub use model_fn::ModelFn;
pub use pipeline::{OutputSpec, PipelineGraph, Program, StateSpec};
pub use study::{Case, Study};
pub use sweep::SweepPlan;

/// What every plan shares, checked once per world: the atmospheres, the missions (derived
/// into legs), and the diagnostics and departures found so far.
pub struct Context<'w> {
    pub world: &'w World,
    pub atmospheres: Arc<Vec<Atmosphere>>,
    /// Atmosphere name -> index, the names `isa.density(h)` calls may use.
    pub atmosphere_names: HashMap<String, usize>,
    /// The functions defined outside models, callable from every expression.
    functions: HashMap<String, Arc<ast::Function>>,
    /// The tables declared outside models, readable from every expression, and each
    /// model's own.
    data: HashMap<String, Arc<crate::table::DataTable>>,
    model_data: Arc<HashMap<String, HashMap<String, Arc<crate::table::DataTable>>>>,
    models: Arc<HashMap<String, Arc<ast::Model>>>,
    failed_uses: Arc<HashSet<String>>,
    /// The missions that checked, in declaration order.
    pub missions: Vec<MissionData>,
    /// Mission name -> index in `missions`; `None` for one whose errors were reported.
    mission_index: HashMap<String, Option<usize>>,
    pub diags: Vec<Diagnostic>,
    departures: Vec<Departure>,
    departure_spans: HashSet<Span>,
    /// Tables declared outside models that failed to load (E0370, already reported).
    failed_tables: Arc<HashSet<String>>,
    bound_tables: Arc<HashMap<(crate::diag::FileId, String), crate::loader::BoundTable>>,
    /// Given to every builder made from here on (`check::query`), None otherwise.
    pub record: Option<query::Recorder>,
}

/// Names a pipeline's scope gives its own groups of quantities.
const PIPELINE_GROUPS: &[&str] = &["geometry", "leg", "state"];

impl<'w> Context<'w> {
    /// Loads the atmospheres and checks every model, mission and geometry on its own, so
    /// errors show even in items no study uses.
    pub fn new(world: &'w World) -> Context<'w> {
        let mut cx = Context {
            world,
            atmospheres: Arc::new(Vec::new()),
            atmosphere_names: world.atmospheres.iter().enumerate().map(|(i, a)| (a.item.name.name.clone(), i)).collect(),
            functions: world.functions.iter().map(|f| (f.item.name.name.clone(), Arc::new(f.item.clone()))).collect(),
            data: world.tables.iter().filter_map(|t| Some((t.item.decl.name.name.clone(), Arc::clone(t.item.data.as_ref()?)))).collect(),
            model_data: Arc::new(world.model_tables.clone()),
            models: Arc::new(world.models.iter().map(|(k, m)| (k.clone(), Arc::new(m.item.clone()))).collect()),
            failed_uses: Arc::new(world.uses.iter().filter(|u| !world.models.contains_key(*u)).cloned().collect()),
            missions: Vec::new(),
            mission_index: HashMap::new(),
            diags: Vec::new(),
            departures: Vec::new(),
            departure_spans: HashSet::new(),
            failed_tables: Arc::new(world.tables.iter().filter(|t| t.item.data.is_none()).map(|t| t.item.decl.name.name.clone()).collect()),
            bound_tables: Arc::new(world.bound_tables.clone()),
            record: None,
        };
        cx.atmospheres = Arc::new(load_atmospheres(world, &mut cx.diags));
        for f in &world.functions {
            let mut b = cx.builder();
            b.check_function(&f.item);
            cx.absorb(b.diags, b.departures);
        }
        // A pipeline reads `geometry.x`, `leg.x` and `state.x` as its own quantities, so a
        // table of one of those names could never be read there.
        for t in &world.tables {
            let name = &t.item.decl.name;
            if PIPELINE_GROUPS.contains(&name.name.as_str()) {
                cx.diags.push(
                    Diagnostic::error("E0391", format!("a table named `{}` cannot be read", name.name))
                        .at(name.span)
                        .label(format!("`{}.*` names the {} quantities in every pipeline", name.name, name.name))
                        .hint("give the table another name"),
                );
            }
        }
        for m in world.models.values() {
            let mut b = cx.builder();
            model::check_alone(&m.item, &mut b);
            cx.absorb(b.diags, b.departures);
        }
        for m in &world.missions {
            let mut diags = Vec::new();
            let mut deps = Vec::new();
            let md = mission::derive(&m.item, &mut diags, &mut deps);
            cx.absorb(diags, deps);
            if cx.mission_index.contains_key(&m.item.name.name) {
                continue; // a duplicate name, reported by the loader
            }
            let i = md.map(|md| {
                cx.missions.push(md);
                cx.missions.len() - 1
            });
            cx.mission_index.insert(m.item.name.name.clone(), i);
        }
        let covered = geometry::covered(world);
        let mut failed = HashSet::new();
        for g in world.geometries.iter().filter(|g| !covered.contains(g.item.name.name.as_str())) {
            let mut diags = Vec::new();
            if let Some(def) = geometry::resolve_remembering(world, &g.item.name, &[], &mut diags, &mut failed) {
                let mut b = cx.builder();
                geometry::compile(&mut b, &def, &cx.geometry_scope(), &[]);
                diags.append(&mut b.diags);
                cx.absorb(diags, b.departures);
            } else {
                cx.absorb(diags, Vec::new());
            }
        }
        cx
    }

    /// A fresh expression compiler that knows the world's atmospheres and functions.
    pub fn builder(&self) -> expr::Builder {
        let mut b = expr::Builder::new(self.atmospheres.as_ref().clone());
        b.functions = self.functions.clone();
        b.data = self.data.clone();
        b.world_functions = Arc::new(self.functions.clone());
        b.world_data = Arc::new(self.data.clone());
        b.model_data = Arc::clone(&self.model_data);
        b.models = Arc::clone(&self.models);
        b.failed_uses = Arc::clone(&self.failed_uses);
        b.failed_tables = Arc::clone(&self.failed_tables);
        b.bound_tables = Arc::clone(&self.bound_tables);
        b.record = self.record.clone();
        b
    }

    /// The scope of geometry parameters: atmospheres only.
    pub fn geometry_scope(&self) -> expr::Scope {
        expr::Scope { atmospheres: self.atmosphere_names.clone(), ..expr::Scope::default() }
    }

    /// The mission a study or a sweep runs: its index in `missions`, once its step count at
    /// `step` is checked (E0477). None when it had errors (reported when the world was
    /// checked) or does not exist (E0476).
    pub fn run_mission(&mut self, m: &ast::Ident, step: Option<f64>) -> Option<usize> {
        match self.mission_index.get(&m.name) {
            Some(&Some(i)) => {
                if let Some(dt) = step {
                    mission::check_step_count(&self.missions[i], dt, m.span, &mut self.diags);
                }
                Some(i)
            }
            Some(None) => None,
            None => {
                let names: Vec<String> = self.world.missions.iter().map(|p| p.item.name.name.clone()).collect();
                let d = Diagnostic::error("E0476", format!("unknown mission `{}`", m.name)).at(m.span);
                self.diags.push(match expr::closest(&m.name, names.iter()) {
                    Some(c) => d.hint(format!("did you mean `{c}`?")),
                    None => d.hint("import the mission file, e.g. `import \"../missions/thesis/mission_1.rdaa\"`"),
                });
                None
            }
        }
    }

    /// Takes the diagnostics and departures of one checked piece.
    pub fn absorb(&mut self, diags: Vec<Diagnostic>, departures: Vec<Departure>) {
        self.diags.extend(diags);
        for d in departures {
            if self.departure_spans.insert(d.span) {
                self.departures.push(d);
            }
        }
    }

    pub fn has_errors(&self) -> bool {
        self.diags.iter().any(|d| d.severity == Severity::Error)
    }

    /// Every departure found so far, in file order.
    pub fn departures(&self) -> Vec<Departure> {
        let mut out = self.departures.clone();
        out.sort_by_key(|d| (d.span.file, d.span.start));
        out
    }

    /// The diagnostics, each reported once, in file order.
    pub fn finish_diags(&mut self) -> Vec<Diagnostic> {
        let mut diags = std::mem::take(&mut self.diags);
        dedup(&mut diags);
        diags
    }
}

/// Checks the world and builds the study named `which` (or the only one). Returns the study
/// when there are no errors, and every diagnostic found.
pub fn study(world: &World, which: Option<&str>) -> (Option<Study>, Vec<Diagnostic>) {
    let mut cx = Context::new(world);
    let st = study::plan(&mut cx, which);
    let st = st.filter(|_| !cx.has_errors());
    (st, cx.finish_diags())
}

/// Checks the world and plans the sweep named `which` (or the only one).
pub fn sweep(world: &World, which: Option<&str>) -> (Option<SweepPlan>, Vec<Diagnostic>) {
    let mut cx = Context::new(world);
    let plan = if cx.has_errors() { None } else { sweep::plan(&mut cx, which) };
    let plan = plan.filter(|_| !cx.has_errors());
    (plan, cx.finish_diags())
}

/// Everything a file defines, checked (`rdaa check`): its study (if it has one, or the one
/// named), then every sweep once the rest is clean.
pub struct Checked {
    pub study: Option<Study>,
    pub sweeps: Vec<SweepPlan>,
    /// Every dimension departure of the models, missions, geometries, study and sweeps.
    pub departures: Vec<Departure>,
    pub diags: Vec<Diagnostic>,
}

pub fn everything(world: &World, which: Option<&str>) -> Checked {
    let mut cx = Context::new(world);
    let study = study::plan(&mut cx, which);
    let mut sweeps = Vec::new();
    if !cx.has_errors() {
        for sw in &world.sweeps {
            if let Some(p) = sweep::plan(&mut cx, Some(&sw.item.name.name)) {
                sweeps.push(p);
            }
        }
    }
    let errors = cx.has_errors();
    Checked {
        study: study.filter(|_| !errors),
        sweeps: if errors { Vec::new() } else { sweeps },
        departures: cx.departures(),
        diags: cx.finish_diags(),
    }
}

/// Loads the atmospheres the world declares (a table that cannot be read is E0460, and a
/// placeholder keeps the indices of the others).
fn load_atmospheres(world: &World, diags: &mut Vec<Diagnostic>) -> Vec<Atmosphere> {
    let mut out = Vec::new();
    for a in &world.atmospheres {
        let atm = match &a.item.source {
            ast::AtmosphereSource::Isa1976 => Atmosphere::Isa1976,
            ast::AtmosphereSource::Table(s) => {
                let path = table_path(world, a.file, &s.value);
                let loaded = crate::loader::read_source(&path).and_then(|t| atmosphere::load_table(&a.item.name.name, &t));
                match loaded {
                    Ok(t) => Atmosphere::Table(t),
                    Err(msg) => {
                        diags.push(
                            Diagnostic::error("E0460", format!("cannot load atmosphere table `{}`: {msg}", s.value))
                                .at(s.span)
                                .label(format!("read from {}", crate::loader::shown_path(&path)))
                                .hint(
                                    "a table is a CSV with headers like `altitude [m],density [kg/m^3]`; paths are relative to this file",
                                ),
                        );
                        Atmosphere::Table(atmosphere::Table {
                            name: String::new(),
                            altitude: vec![0.0, 1.0],
                            columns: vec![None; atmosphere::QUANTITIES.len()],
                        })
                    }
                }
            }
        };
        out.push(atm);
    }
    out
}

/// A data file named in a source: relative to the folder of the file that names it.
pub fn table_path(world: &World, file: crate::diag::FileId, name: &str) -> std::path::PathBuf {
    let base = world.sources.get(file).path.as_ref().and_then(|p| p.parent().map(|x| x.to_path_buf())).unwrap_or_default();
    base.join(name)
}

/// The same error reached through several (pipeline, geometry) pairs is reported once.
/// One diagnostic per place and message. A repeat's notes that the first lacks are kept
/// on the first: the same failure of a model's code found for each stage that uses it (and
/// for the model checked alone) names every stage.
fn dedup(diags: &mut Vec<Diagnostic>) {
    let mut first: HashMap<(Option<Span>, String), usize> = HashMap::new();
    let mut kept: Vec<Diagnostic> = Vec::with_capacity(diags.len());
    for d in diags.drain(..) {
        match first.get(&(d.span, d.message.clone())) {
            Some(&i) => {
                for n in d.notes {
                    if !kept[i].notes.contains(&n) {
                        kept[i].notes.push(n);
                    }
                }
            }
            None => {
                first.insert((d.span, d.message.clone()), kept.len());
                kept.push(d);
            }
        }
    }
    *diags = kept;
    diags.sort_by_key(|d| d.span.map(|s| (s.file, s.start)));
}

/// The text of a unit as the user wrote it (column headers).
fn source_text(world: &World, span: Span) -> String {
    world.sources.text(span).trim().to_string()
}

/// The SI name of a dimension for a column header: `m/s`, not `m/s (velocity)`; `1` when
/// dimensionless.
pub fn si_label(d: &Dim) -> String {
    if d.is_none() {
        return "1".into();
    }
    let s = d.to_string();
    match s.split_once(" (") {
        Some((named, _)) => named.to_string(),
        None => s,
    }
}
