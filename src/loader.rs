//! Where source comes from: the study file, the files it imports, and model modules found
//! by id on a search path (`--models` folders, `RDAA_MODELS`, the project's `models/`, and
//! the modules embedded in the binary).

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::table::DataTable;

use crate::diag::{shorten, shorten_to, Diagnostic, FileId, Sources, Span, MAX_ECHO_PATH_CHARS};
use crate::syntax::{self, ast};

/// Environment variable with extra model folders, separated like `PATH`.
pub const MODELS_ENV: &str = "RDAA_MODELS";

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded_models.rs"));
}

/// One place model modules are looked up.
#[derive(Clone, Debug)]
pub enum Root {
    Dir { path: PathBuf, origin: &'static str },
    Embedded,
}

impl Root {
    pub fn describe(&self) -> String {
        match self {
            Root::Dir { path, origin } => format!("{} ({origin})", shown_path(path)),
            Root::Embedded => "<builtin> (embedded in the rdaa binary)".into(),
        }
    }
}

/// The model search path, in priority order.
#[derive(Clone, Debug, Default)]
pub struct SearchPath {
    pub roots: Vec<Root>,
    /// `--models` arguments that are not folders, with what is wrong: loading refuses to
    /// start, since a mistyped folder would otherwise be skipped without a word.
    pub bad_dirs: Vec<(PathBuf, String)>,
}

impl SearchPath {
    /// `--models` folders first, then `RDAA_MODELS`, then the project's `models/` (the nearest
    /// folder named `models` beside or above `anchor`), then the embedded modules.
    pub fn new(cli_dirs: &[PathBuf], anchor: Option<&Path>) -> SearchPath {
        let mut roots = Vec::new();
        let mut bad_dirs = Vec::new();
        for d in cli_dirs {
            match std::fs::metadata(d) {
                Ok(m) if m.is_dir() => roots.push(Root::Dir { path: d.clone(), origin: "--models" }),
                Ok(_) => bad_dirs.push((d.clone(), "it is a file, not a folder".to_string())),
                Err(e) => bad_dirs.push((d.clone(), io_reason(&e).replace("file", "folder"))),
            }
        }
        if let Some(v) = std::env::var_os(MODELS_ENV) {
            for d in std::env::split_paths(&v) {
                if !d.as_os_str().is_empty() {
                    roots.push(Root::Dir { path: d, origin: MODELS_ENV });
                }
            }
        }
        if let Some(p) = project_models_dir(anchor) {
            roots.push(Root::Dir { path: p, origin: "project models/" });
        }
        // The same folder named twice (say --models models/ in the project) is one root.
        let mut seen: Vec<PathBuf> = Vec::new();
        roots.retain(|r| match r {
            Root::Dir { path, .. } => {
                let c = canonical(path);
                let new = !seen.contains(&c);
                seen.push(c);
                new
            }
            Root::Embedded => true,
        });
        roots.push(Root::Embedded);
        SearchPath { roots, bad_dirs }
    }

    /// One diagnostic per `--models` argument that is not a folder (E0209).
    pub fn problems(&self) -> Vec<Diagnostic> {
        self.bad_dirs
            .iter()
            .map(|(p, why)| {
                Diagnostic::error("E0209", format!("--models `{}`: {why}", shorten_to(&p.display().to_string(), MAX_ECHO_PATH_CHARS)))
                    .hint("--models names a folder that holds model modules (`<area>/<name>.rdaa`); check the path")
            })
            .collect()
    }
}

fn project_models_dir(anchor: Option<&Path>) -> Option<PathBuf> {
    let start = match anchor {
        Some(a) => {
            let a = std::fs::canonicalize(a).unwrap_or_else(|_| a.to_path_buf());
            if a.is_dir() {
                a
            } else {
                a.parent()?.to_path_buf()
            }
        }
        None => std::env::current_dir().ok()?,
    };
    let mut dir = Some(start.as_path());
    for _ in 0..8 {
        let d = dir?;
        let m = d.join("models");
        if m.is_dir() {
            return Some(m);
        }
        dir = d.parent();
    }
    None
}

/// A module file located on the search path.
#[derive(Clone, Debug)]
pub struct Located {
    pub id: String,
    pub root: usize,
    /// Path on disk, or `<builtin>/rel` for embedded modules.
    pub display: String,
    pub path: Option<PathBuf>,
    pub text: Option<&'static str>,
}

fn id_to_rel(id: &str) -> String {
    format!("{}.rdaa", id.replace('.', "/"))
}

fn rel_to_id(rel: &str) -> Option<String> {
    let stem = rel.strip_suffix(".rdaa")?;
    let parts: Vec<&str> = stem.split('/').collect();
    if parts.iter().all(|p| !p.is_empty() && p.chars().all(|c| c.is_alphanumeric() || c == '_')) {
        // As the parser does with names: an id from an NFD file name equals its NFC spelling.
        Some(crate::syntax::nfc(&parts.join(".")).into_owned())
    } else {
        None
    }
}

impl SearchPath {
    /// Every root holding `id`, in priority order. Embedded copies are only a fallback:
    /// they are dropped when any folder has the module.
    pub fn locate(&self, id: &str) -> Vec<Located> {
        let rel = id_to_rel(id);
        let mut found = Vec::new();
        for (i, r) in self.roots.iter().enumerate() {
            match r {
                Root::Dir { path, .. } => {
                    let p = path.join(&rel);
                    if p.is_file() {
                        found.push(Located { id: id.into(), root: i, display: p.display().to_string(), path: Some(p), text: None });
                    }
                }
                Root::Embedded => {
                    if found.is_empty() {
                        if let Some((r, t)) = embedded::EMBEDDED.iter().find(|(r, _)| *r == rel) {
                            found.push(Located { id: id.into(), root: i, display: format!("<builtin>/{r}"), path: None, text: Some(t) });
                        }
                    }
                }
            }
        }
        found
    }

    /// Every module id reachable on the path (for `rdaa models`), first location wins.
    pub fn all_ids(&self) -> Vec<String> {
        let mut ids = std::collections::BTreeSet::new();
        for r in &self.roots {
            match r {
                Root::Dir { path, .. } => {
                    let mut files = Vec::new();
                    walk(path, path, &mut files, 0);
                    ids.extend(files.iter().filter_map(|f| rel_to_id(f)));
                }
                Root::Embedded => ids.extend(embedded::EMBEDDED.iter().filter_map(|(r, _)| rel_to_id(r))),
            }
        }
        ids.into_iter().collect()
    }
}

fn walk(dir: &Path, root: &Path, out: &mut Vec<String>, depth: usize) {
    if depth > 16 {
        return;
    }
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            walk(&p, root, out, depth + 1);
        } else if p.extension().is_some_and(|x| x == "rdaa") {
            if let Ok(rel) = p.strip_prefix(root) {
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
}

/// An item together with the file it came from.
#[derive(Clone, Debug)]
pub struct Sourced<T> {
    pub item: T,
    pub file: FileId,
}

/// Everything a study can name, gathered from all files, duplicates already reported.
#[derive(Debug, Default)]
pub struct World {
    /// Position of each item by name in its list: the checker looks names up once per
    /// reference, so a linear search made 40,000 references quadratic.
    index: Index,
    pub sources: Sources,
    pub models: BTreeMap<String, Sourced<ast::Model>>,
    pub geometries: Vec<Sourced<ast::Geometry>>,
    pub missions: Vec<Sourced<ast::Mission>>,
    pub atmospheres: Vec<Sourced<ast::Atmosphere>>,
    pub pipelines: Vec<Sourced<ast::Pipeline>>,
    pub studies: Vec<Sourced<ast::Study>>,
    pub sweeps: Vec<Sourced<ast::Sweep>>,
    /// Functions defined outside a model: callable from every expression.
    pub functions: Vec<Sourced<ast::Function>>,
    /// Data tables declared outside a model, read with their file (None when it failed,
    /// with the error reported).
    pub tables: Vec<Sourced<LoadedTable>>,
    /// Each model's own tables, by model id then table name.
    pub model_tables: HashMap<String, HashMap<String, Arc<DataTable>>>,
    /// The tables named by path where a table input is bound (`blade = "apc.csv"`) or
    /// defaulted, by the file that names them and the path as written; absent when reading
    /// failed (reported).
    pub bound_tables: HashMap<(FileId, String), BoundTable>,
    /// The file the user named.
    pub root_file: Option<FileId>,
    /// Every module id a `use` named, loaded or not: a stage of a module that failed to load
    /// needs no second error telling the user to `use` it.
    pub uses: std::collections::BTreeSet<String>,
}

#[derive(Debug, Default)]
struct Index {
    geometries: HashMap<String, usize>,
    missions: HashMap<String, usize>,
    atmospheres: HashMap<String, usize>,
    pipelines: HashMap<String, usize>,
    functions: HashMap<String, usize>,
    tables: HashMap<String, usize>,
    studies: HashMap<String, usize>,
    sweeps: HashMap<String, usize>,
}

impl World {
    pub fn geometry(&self, name: &str) -> Option<&Sourced<ast::Geometry>> {
        self.index.geometries.get(name).map(|&i| &self.geometries[i])
    }
    pub fn mission(&self, name: &str) -> Option<&Sourced<ast::Mission>> {
        self.index.missions.get(name).map(|&i| &self.missions[i])
    }
    pub fn function(&self, name: &str) -> Option<&Sourced<ast::Function>> {
        self.index.functions.get(name).map(|&i| &self.functions[i])
    }
    pub fn pipeline(&self, name: &str) -> Option<&Sourced<ast::Pipeline>> {
        self.index.pipelines.get(name).map(|&i| &self.pipelines[i])
    }
    pub fn atmosphere(&self, name: &str) -> Option<&Sourced<ast::Atmosphere>> {
        self.index.atmospheres.get(name).map(|&i| &self.atmospheres[i])
    }
}

/// Loads `path` and everything it imports and uses. Returns the world even when there were
/// errors, so that later phases can still report theirs ("all errors of a file at once").
/// A `--models` argument that is not a folder stops loading before it starts: the world
/// then has no `root_file`, as when the file cannot be read.
pub fn load(path: &Path, search: &SearchPath) -> (World, Vec<Diagnostic>) {
    load_overlaid(path, search, &HashMap::new())
}

/// [`load`] with some files' text given instead of read from disk: an editor's unsaved
/// buffers, by path (compared after canonicalizing, as imports are). Every file not in
/// `open` is read from disk as `load` reads it.
pub fn load_overlaid(path: &Path, search: &SearchPath, open: &HashMap<PathBuf, String>) -> (World, Vec<Diagnostic>) {
    let mut l = Loader::new(search);
    if !l.errors.is_empty() {
        return (l.world, l.errors);
    }
    l.overlay = open.iter().map(|(p, t)| (canonical(p), t.as_str())).collect();
    match l.read(path) {
        Ok(text) => {
            let fid = l.world.sources.add(path.display().to_string(), Some(canonical(path)), text);
            l.world.root_file = Some(fid);
            l.load_file(fid, None);
            l.run();
        }
        Err(msg) => l.errors.push(
            Diagnostic::error("E0201", format!("cannot read `{}`: {msg}", path.display()))
                .hint("check the path; rdaa reads .rdaa text files"),
        ),
    }
    (l.world, l.errors)
}

/// Loads source text that is not in a file (tests, fuzzing). Imports resolve against the
/// current folder.
pub fn load_text(name: &str, text: &str, search: &SearchPath) -> (World, Vec<Diagnostic>) {
    let mut l = Loader::new(search);
    if !l.errors.is_empty() {
        return (l.world, l.errors);
    }
    let fid = l.world.sources.add(name.to_string(), None, text.to_string());
    l.world.root_file = Some(fid);
    l.load_file(fid, None);
    l.run();
    (l.world, l.errors)
}

/// Loads one model module by id (standalone checks, the figures).
pub fn load_module(id: &str, search: &SearchPath) -> (World, Vec<Diagnostic>) {
    load_modules(&[id.to_string()], search)
}

/// Loads model modules by id into one world, each file once however many modules `use`
/// it (for `rdaa models`: loading each id on its own made a chain of `use`s quadratic).
pub fn load_modules(ids: &[String], search: &SearchPath) -> (World, Vec<Diagnostic>) {
    let mut l = Loader::new(search);
    if !l.errors.is_empty() {
        return (l.world, l.errors);
    }
    for id in ids {
        l.use_module(&ast::Ident { name: id.clone(), span: Span::new(FileId(u32::MAX), 0, 0) }, None);
        l.run();
    }
    (l.world, l.errors)
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// Reads a text file, turning every failure into a sentence for the user.
pub fn read_source(path: &Path) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| io_reason(&e))?;
    if meta.is_dir() {
        return Err("it is a directory, not a file".into());
    }
    if !meta.is_file() {
        // A device, a pipe or a socket: reading it could block or never end.
        return Err("it is not a regular file (a device or a pipe?)".into());
    }
    if meta.len() > syntax_limit() as u64 {
        return Err(format!("the file is {} bytes, more than the {} bytes rdaa accepts", meta.len(), syntax_limit()));
    }
    // Read at most one byte past the limit: the file may grow after `metadata`.
    let mut bytes = Vec::new();
    let file = std::fs::File::open(path).map_err(|e| io_reason(&e))?;
    std::io::Read::read_to_end(&mut std::io::Read::take(file, syntax_limit() as u64 + 1), &mut bytes).map_err(|e| io_reason(&e))?;
    if bytes.len() > syntax_limit() {
        return Err(format!("it holds more than the {} bytes rdaa accepts", syntax_limit()));
    }
    String::from_utf8(bytes)
        .map_err(|e| format!("it is not UTF-8 text (invalid byte at offset {}); is it a binary file?", e.utf8_error().valid_up_to()))
}

fn syntax_limit() -> usize {
    8 << 20
}

pub fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        _ => e.to_string(),
    }
}

struct Loader<'a> {
    world: World,
    errors: Vec<Diagnostic>,
    search: &'a SearchPath,
    /// Files whose items are being added, innermost last. Loading is this explicit stack,
    /// not recursion: a chain of 5,000 imports must not overflow the main thread's stack.
    frames: Vec<Frame>,
    /// How many open frames hold each path (for import cycles).
    open: HashMap<PathBuf, usize>,
    /// Files already loaded (a file imported twice is read once).
    done: HashSet<PathBuf>,
    /// Module ids already looked up: a module is loaded once, even when modules `use` each
    /// other (or themselves) before their `model` item is reached.
    used: HashSet<String>,
    /// Text that stands in for a file's on disk, by canonical path ([`load_overlaid`]).
    overlay: HashMap<PathBuf, &'a str>,
}

/// A parsed file whose items are still being added.
struct Frame {
    items: std::vec::IntoIter<ast::Item>,
    fid: FileId,
    path: Option<PathBuf>,
    /// For a module file: the model it must define, checked once all its items are in.
    module: Option<ModuleCheck>,
}

struct ModuleCheck {
    id: ast::Ident,
    from: Option<FileId>,
    display: String,
}

impl<'a> Loader<'a> {
    fn new(search: &'a SearchPath) -> Loader<'a> {
        Loader {
            world: World::default(),
            errors: search.problems(),
            search,
            frames: Vec::new(),
            open: HashMap::new(),
            done: HashSet::new(),
            used: HashSet::new(),
            overlay: HashMap::new(),
        }
    }

    /// A source file's text: the overlay's, else the file's on disk, within the same size limit.
    fn read(&self, path: &Path) -> Result<String, String> {
        match self.overlay.get(&canonical(path)) {
            Some(t) if t.len() > syntax_limit() => Err(format!("it holds more than the {} bytes rdaa accepts", syntax_limit())),
            Some(t) => Ok(t.to_string()),
            None => read_source(path),
        }
    }

    /// Adds the items of the open files, depth first: an imported file's items come in at
    /// the place of its `import`, as they would with recursion.
    fn run(&mut self) {
        while let Some(top) = self.frames.last_mut() {
            match top.items.next() {
                Some(item) => {
                    let fid = top.fid;
                    self.add_item(item, fid);
                }
                None => {
                    let f = self.frames.pop().expect("the loop saw a frame");
                    if let Some(p) = &f.path {
                        if let Some(n) = self.open.get_mut(p) {
                            *n -= 1;
                            if *n == 0 {
                                self.open.remove(p);
                            }
                        }
                    }
                    if let Some(m) = f.module {
                        self.check_module_defined(&m);
                    }
                }
            }
        }
    }

    /// Parses a file and opens it; `run` then adds its items.
    fn load_file(&mut self, fid: FileId, module: Option<ModuleCheck>) {
        let path = self.world.sources.get(fid).path.clone();
        // Recorded before parsing, so a broken file reached twice is reported once.
        if let Some(p) = &path {
            self.done.insert(p.clone());
        }
        match syntax::parse_file(fid, &self.world.sources.get(fid).text) {
            Ok(f) => {
                if let Some(p) = &path {
                    *self.open.entry(p.clone()).or_insert(0) += 1;
                }
                self.frames.push(Frame { items: f.items.into_iter(), fid, path, module });
            }
            Err(ds) => {
                self.errors.extend(ds);
                if let Some(m) = module {
                    self.check_module_defined(&m);
                }
            }
        }
    }

    fn check_module_defined(&mut self, m: &ModuleCheck) {
        if !self.world.models.contains_key(&m.id.name) {
            let id = shorten(&m.id.name);
            let d = Diagnostic::error("E0208", format!("module file {} does not define model `{id}`", m.display))
                .hint(format!("the file for id `{id}` must contain `model {id} {{ ... }}`"));
            self.errors.push(if m.from.is_some() { d.at(m.id.span) } else { d });
        }
    }

    fn add_item(&mut self, item: ast::Item, fid: FileId) {
        match item {
            ast::Item::Use(id) => self.use_module(&id, Some(fid)),
            ast::Item::Import(s) => self.import(&s, fid),
            ast::Item::Table(t) => {
                let data = self.read_table(&t, fid);
                let loaded = LoadedTable { decl: t, data };
                push_unique(&mut self.world.tables, &mut self.world.index.tables, loaded, |x| &x.decl.name, "table", fid, &mut self.errors)
            }
            ast::Item::Model(m) => {
                let key = m.id.name.clone();
                let mut own = HashMap::new();
                for member in &m.members {
                    match member {
                        ast::ModelMember::Table(t) => {
                            if let Some(data) = self.read_table(t, fid) {
                                own.insert(t.name.name.clone(), data);
                            }
                        }
                        ast::ModelMember::TableInput(ti) => {
                            if let Some(d) = &ti.default {
                                self.read_bound(d, ti.family, fid);
                            }
                        }
                        ast::ModelMember::Stage(st) => self.read_bindings(st, fid),
                        _ => {}
                    }
                }
                if !own.is_empty() {
                    self.world.model_tables.insert(key.clone(), own);
                }
                if let Some(prev) = self.world.models.get(&key) {
                    if prev.file != fid || prev.item.span != m.span {
                        self.errors.push(
                            Diagnostic::error("E0202", format!("model `{}` is defined twice", shorten(&key)))
                                .at(m.id.span)
                                .label("second definition")
                                .note(prev.item.id.span, "first definition"),
                        );
                    }
                    return;
                }
                self.world.models.insert(key, Sourced { item: m, file: fid });
            }
            ast::Item::Geometry(g) => {
                push_unique(&mut self.world.geometries, &mut self.world.index.geometries, g, |x| &x.name, "geometry", fid, &mut self.errors)
            }
            ast::Item::Mission(m) => {
                push_unique(&mut self.world.missions, &mut self.world.index.missions, m, |x| &x.name, "mission", fid, &mut self.errors)
            }
            ast::Item::Atmosphere(x) => push_unique(
                &mut self.world.atmospheres,
                &mut self.world.index.atmospheres,
                x,
                |x| &x.name,
                "atmosphere",
                fid,
                &mut self.errors,
            ),
            ast::Item::Pipeline(x) => {
                for m in &x.members {
                    if let ast::PipelineMember::Stage(st) = m {
                        self.read_bindings(st, fid);
                    }
                }
                push_unique(&mut self.world.pipelines, &mut self.world.index.pipelines, x, |x| &x.name, "pipeline", fid, &mut self.errors)
            }
            ast::Item::Sweep(x) => {
                self.read_vary_tables(&x, fid);
                push_unique(&mut self.world.sweeps, &mut self.world.index.sweeps, *x, |x| &x.name, "sweep", fid, &mut self.errors)
            }
            ast::Item::Study(x) => {
                push_unique(&mut self.world.studies, &mut self.world.index.studies, x, |x| &x.name, "study", fid, &mut self.errors)
            }
            ast::Item::Function(x) => {
                push_unique(&mut self.world.functions, &mut self.world.index.functions, x, |x| &x.name, "function", fid, &mut self.errors)
            }
        }
    }

    /// The tables a stage's bindings name by path (`blade = "apc.csv"`). Whether the input
    /// is a family is known only from the model, so a path with `{}` is read as one.
    fn read_bindings(&mut self, st: &ast::Stage, fid: FileId) {
        for (_, e) in &st.bindings {
            if let ast::ExprKind::Text(s) = &e.kind {
                self.read_bound(s, s.value.contains("{}"), fid);
            }
        }
    }

    /// The tables a sweep's `vary stage.input = ["a.csv", ...]` names, relative to the
    /// sweep's file as a stage's binding is to its own: each level is a binding of its own
    /// compiled variant. Only the checker knows whether the input takes a table; a path level
    /// of a number is refused there.
    fn read_vary_tables(&mut self, sw: &ast::Sweep, fid: FileId) {
        for v in sw.vary.iter().filter(|v| v.name.name.contains('.')) {
            if let ast::Levels::List(items) = &v.levels {
                for e in items {
                    if let ast::ExprKind::Text(s) = &e.kind {
                        self.read_bound(s, s.value.contains("{}"), fid);
                    }
                }
            }
        }
    }

    fn read_bound(&mut self, s: &ast::Str, family: bool, fid: FileId) {
        let key = (fid, s.value.clone());
        if self.world.bound_tables.contains_key(&key) {
            return;
        }
        let base = Base::of(&self.world.sources, fid);
        if let Some(b) = read_bound_table(&mut self.world.sources, &mut self.errors, &base, s, family) {
            self.world.bound_tables.insert(key, b);
        }
    }

    /// Reads and parses a table's file, relative to the file that declares it.
    fn read_table(&mut self, t: &ast::TableDecl, fid: FileId) -> Option<Arc<DataTable>> {
        let base = Base::of(&self.world.sources, fid);
        read_table_file(&mut self.world.sources, &mut self.errors, &base, &t.path)
    }

    fn import(&mut self, s: &ast::Str, fid: FileId) {
        let base = self.world.sources.get(fid).path.clone().and_then(|p| p.parent().map(Path::to_path_buf)).unwrap_or_default();
        let path = base.join(&s.value);
        let canon = canonical(&path);
        if self.open.contains_key(&canon) {
            self.errors.push(
                Diagnostic::error(
                    "E0204",
                    format!("import cycle: `{}` imports itself through other files", shorten_to(&s.value, MAX_ECHO_PATH_CHARS)),
                )
                .at(s.span)
                .label("closes the cycle")
                .hint(format!("import chain: {}", self.open_chain())),
            );
            return;
        }
        if self.done.contains(&canon) {
            return;
        }
        match self.read(&path) {
            Ok(text) => {
                let shown = shown_path(&path);
                let nf = self.world.sources.add(shown, Some(canon), text);
                self.load_file(nf, None);
            }
            Err(msg) => self.errors.push(
                Diagnostic::error("E0205", format!("cannot import `{}`: {msg}", shorten_to(&s.value, MAX_ECHO_PATH_CHARS)))
                    .at(s.span)
                    .label(format!("looked for {}", shorten_to(&shown_path(&path), MAX_ECHO_PATH_CHARS)))
                    .hint("import paths are relative to the file that imports them"),
            ),
        }
    }

    /// The files of the open frames, outermost first; long chains keep their two ends.
    fn open_chain(&self) -> String {
        let paths: Vec<String> = self.frames.iter().filter_map(|f| f.path.as_deref()).map(shown_path).collect();
        if paths.len() <= 12 {
            return paths.join(" -> ");
        }
        let (head, tail) = (&paths[..5], &paths[paths.len() - 5..]);
        format!("{} -> ... ({} more) -> {}", head.join(" -> "), paths.len() - 10, tail.join(" -> "))
    }

    fn use_module(&mut self, id: &ast::Ident, from: Option<FileId>) {
        self.world.uses.insert(id.name.clone());
        if self.world.models.contains_key(&id.name) || !self.used.insert(id.name.clone()) {
            return;
        }
        let found = self.search.locate(&id.name);
        let at = |d: Diagnostic| if from.is_some() { d.at(id.span) } else { d };
        if found.is_empty() {
            let roots: Vec<String> = self.search.roots.iter().map(|r| r.describe()).collect();
            let mut d = at(Diagnostic::error("E0206", format!("model module `{}` not found", shorten(&id.name))))
                .label(format!("looked for {}", shorten_to(&id_to_rel(&id.name), MAX_ECHO_PATH_CHARS)));
            // An edit distance of at most 3 needs lengths within 3: checking that first keeps
            // a 5 MB id from costing an edit distance against every module.
            let n = id.name.chars().count();
            let near = self
                .search
                .all_ids()
                .into_iter()
                .filter(|c| c.chars().count().abs_diff(n) <= 3)
                .filter(|c| crate::units::edit_distance(c, &id.name) <= 3)
                .min_by_key(|c| crate::units::edit_distance(c, &id.name));
            d = d.hint(match near {
                Some(n) => format!("did you mean `{n}`? searched: {}", roots.join("; ")),
                None => format!("searched: {}; add a folder with --models DIR", roots.join("; ")),
            });
            self.errors.push(d);
            return;
        }
        let user: Vec<&Located> = found.iter().filter(|f| f.path.is_some()).collect();
        if user.len() > 1 {
            let places: Vec<&str> = user.iter().map(|f| f.display.as_str()).collect();
            self.errors.push(
                at(Diagnostic::error("E0207", format!("model module `{}` is found in more than one folder", shorten(&id.name))))
                    .label(places.join(" and "))
                    .hint("rename one of them or drop a --models folder; ids must be unique on the search path"),
            );
            return;
        }
        let loc = &found[0];
        let text = match (&loc.path, loc.text) {
            (Some(p), _) => match self.read(p) {
                Ok(t) => t,
                Err(msg) => {
                    self.errors.push(at(Diagnostic::error(
                        "E0205",
                        format!("cannot read module `{}` at {}: {msg}", shorten(&id.name), loc.display),
                    )));
                    return;
                }
            },
            (None, Some(t)) => t.to_string(),
            (None, None) => return,
        };
        let nf = self.world.sources.add(
            match &loc.path {
                Some(p) => shown_path(p),
                None => loc.display.clone(),
            },
            loc.path.as_ref().map(|p| canonical(p)),
            text,
        );
        let check = ModuleCheck { id: id.clone(), from, display: loc.display.clone() };
        self.load_file(nf, Some(check));
    }
}

/// Adds a named item, or reports a second definition of its name (both places shown).
fn push_unique<T>(
    list: &mut Vec<Sourced<T>>,
    index: &mut HashMap<String, usize>,
    item: T,
    name: fn(&T) -> &ast::Ident,
    what: &str,
    file: FileId,
    errors: &mut Vec<Diagnostic>,
) {
    if let Some(&i) = index.get(&name(&item).name) {
        let prev = &list[i];
        let n = name(&item);
        errors.push(
            Diagnostic::error("E0203", format!("{what} `{}` is defined twice", shorten(&n.name)))
                .at(n.span)
                .label("second definition")
                .note(name(&prev.item).span, "first definition")
                .hint("names of functions, geometries, missions, atmospheres, pipelines, studies and sweeps must be unique across all imported files"),
        );
        return;
    }
    index.insert(name(&item).name.clone(), list.len());
    list.push(Sourced { item, file });
}

/// Where the paths a file names are resolved: a folder on disk, or, for a module embedded in
/// the binary, its place in the repository (`models/rotor`), whose data is embedded too.
#[derive(Clone, Debug)]
pub enum Base {
    Disk(PathBuf),
    Embedded(String),
}

impl Base {
    /// The base of the paths file `fid` names.
    pub fn of(sources: &Sources, fid: FileId) -> Base {
        let f = sources.get(fid);
        match (&f.path, f.name.strip_prefix("<builtin>/")) {
            (Some(p), _) => Base::Disk(p.parent().map(Path::to_path_buf).unwrap_or_default()),
            (None, Some(rel)) => Base::Embedded(format!("models/{}", rel.rsplit_once('/').map_or("", |(d, _)| d))),
            (None, None) => Base::Disk(PathBuf::new()),
        }
    }
}

/// `base/rel` with `.` and `..` resolved, for the embedded files (which have no disk to ask).
fn embedded_path(base: &str, rel: &str) -> String {
    let mut parts: Vec<&str> = base.split('/').filter(|p| !p.is_empty()).collect();
    for p in rel.split('/') {
        match p {
            "" | "." => {}
            ".." => {
                parts.pop();
            }
            _ => parts.push(p),
        }
    }
    parts.join("/")
}

/// The table (or, with `family`, every table of the pattern) a table input is bound to,
/// relative to `base`.
pub fn read_bound_table(
    sources: &mut Sources,
    errors: &mut Vec<Diagnostic>,
    base: &Base,
    s: &ast::Str,
    family: bool,
) -> Option<BoundTable> {
    if family {
        read_family(sources, errors, base, s).map(|f| BoundTable::Family(Arc::new(f)))
    } else {
        read_table_file(sources, errors, base, s).map(BoundTable::One)
    }
}

/// Every file that the pattern's `{}` matches, in its folder, each a table keyed by the
/// part `{}` stands for (E0374 when the pattern is malformed or matches nothing).
fn read_family(sources: &mut Sources, errors: &mut Vec<Diagnostic>, base: &Base, s: &ast::Str) -> Option<crate::table::TableFamily> {
    let (file, folder_shown, listing) = match base {
        Base::Disk(b) => {
            let path = b.join(&s.value);
            let file = path.file_name().and_then(|f| f.to_str()).unwrap_or_default().to_string();
            let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
            let listing = std::fs::read_dir(&folder)
                .map(|rd| rd.filter_map(|e| e.ok()?.file_name().into_string().ok()).collect::<Vec<String>>())
                .map_err(|e| e.to_string());
            (file, shown_path(&folder), listing)
        }
        Base::Embedded(b) => {
            let path = embedded_path(b, &s.value);
            let (folder, file) = path.rsplit_once('/').map_or((String::new(), path.clone()), |(d, f)| (d.to_string(), f.to_string()));
            let listing = embedded::EMBEDDED_DATA
                .iter()
                .filter_map(|(p, _)| p.rsplit_once('/').filter(|(d, _)| *d == folder).map(|(_, f)| f.to_string()))
                .collect();
            (file, format!("<builtin>/{folder}"), Ok(listing))
        }
    };
    let fail = |errors: &mut Vec<Diagnostic>, why: String| {
        errors.push(
            Diagnostic::error("E0374", why)
                .at(s.span)
                .hint("a family of tables is a path whose file name has one `{}` standing for the key: `\"polars/{}.csv\"`"),
        );
        None
    };
    let Some((prefix, suffix)) = file.split_once("{}").filter(|(_, b)| !b.contains("{}")) else {
        return fail(errors, format!("`{}` does not name a family of tables", shorten_to(&s.value, MAX_ECHO_PATH_CHARS)));
    };
    let mut names: Vec<String> = match listing {
        Ok(names) => names,
        Err(e) => return fail(errors, format!("cannot list {}: {e}", shorten_to(&folder_shown, MAX_ECHO_PATH_CHARS))),
    };
    // Sorted, so the members (and any error) come in the same order everywhere.
    names.sort();
    let mut members = Vec::new();
    for name in names {
        let Some(key) = name.strip_prefix(prefix).and_then(|r| r.strip_suffix(suffix)).filter(|k| !k.is_empty()) else { continue };
        let one = ast::Str { value: s.value.replace("{}", key), span: s.span };
        if let Some(t) = read_table_file(sources, errors, base, &one) {
            members.push((key.to_string(), t));
        }
    }
    if members.is_empty() {
        return fail(
            errors,
            format!("no file matches `{}` in {}", shorten_to(&file, MAX_ECHO_PATH_CHARS), shorten_to(&folder_shown, MAX_ECHO_PATH_CHARS)),
        );
    }
    let family = crate::table::TableFamily { pattern: s.value.clone(), members };
    if let Some((a, b)) = family.same_key() {
        let file_of = |k: &str| format!("{prefix}{k}{suffix}");
        errors.push(
            Diagnostic::error(
                "E0374",
                format!("{} and {} in {} stand for the same name", file_of(a), file_of(b), shorten_to(&folder_shown, MAX_ECHO_PATH_CHARS)),
            )
            .at(s.span)
            .hint("names match ignoring case and everything but letters and digits, so only one of the two could ever be read: remove or rename one"),
        );
        return None;
    }
    Some(family)
}

/// Reads and parses a table's file, relative to `base`; the text joins the sources so errors
/// can point into it.
pub fn read_table_file(sources: &mut Sources, errors: &mut Vec<Diagnostic>, base: &Base, t: &ast::Str) -> Option<Arc<DataTable>> {
    let (path, read) = match base {
        Base::Disk(b) => {
            let path = b.join(&t.value);
            let read = read_source(&path).map(|text| (shown_path(&path), Some(canonical(&path)), text));
            (path, read)
        }
        Base::Embedded(b) => {
            let rel = embedded_path(b, &t.value);
            let read = match embedded::EMBEDDED_DATA.iter().find(|(p, _)| *p == rel) {
                Some((_, text)) => Ok((format!("<builtin>/{rel}"), None, text.to_string())),
                None => Err("not among the data embedded in the binary".to_string()),
            };
            (PathBuf::from(format!("<builtin>/{rel}")), read)
        }
    };
    match read {
        Ok((shown, canon, text)) => {
            let nf = sources.add(shown, canon, text);
            match crate::table::parse(nf, &sources.get(nf).text) {
                Ok(table) => Some(Arc::new(table)),
                Err(ds) => {
                    errors.extend(ds);
                    None
                }
            }
        }
        Err(msg) => {
            errors.push(
                Diagnostic::error("E0370", format!("cannot read table `{}`: {msg}", shorten_to(&t.value, MAX_ECHO_PATH_CHARS)))
                    .at(t.span)
                    .label(format!("looked for {}", shorten_to(&shown_path(&path), MAX_ECHO_PATH_CHARS)))
                    .hint("table paths are relative to the file that names them (on the command line, to the working folder)"),
            );
            None
        }
    }
}

/// A table named by path where a table input is bound: one table, or a family.
#[derive(Clone, Debug)]
pub enum BoundTable {
    One(Arc<DataTable>),
    Family(Arc<crate::table::TableFamily>),
}

/// A declared table and its data.
#[derive(Clone, Debug)]
pub struct LoadedTable {
    pub decl: ast::TableDecl,
    pub data: Option<Arc<DataTable>>,
}

/// A path as the user would like to read it: relative to the current folder when inside it.
pub fn shown_path(p: &Path) -> String {
    if let Ok(cwd) = std::env::current_dir() {
        let cwd = std::fs::canonicalize(&cwd).unwrap_or(cwd);
        let abs = std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        if let Ok(rel) = abs.strip_prefix(&cwd) {
            return rel.display().to_string();
        }
    }
    p.display().to_string()
}
