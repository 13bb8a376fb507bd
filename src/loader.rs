//! Where source comes from: the study file, the files it imports, and model modules found
//! by id on a search path (`--models` folders, `RDAA_MODELS`, the project's `models/`, and
//! the modules embedded in the binary).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::diag::{Diagnostic, FileId, Sources, Span};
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
}

impl SearchPath {
    /// `--models` folders first, then `RDAA_MODELS`, then the project's `models/` (the nearest
    /// folder named `models` beside or above `anchor`), then the embedded modules.
    pub fn new(cli_dirs: &[PathBuf], anchor: Option<&Path>) -> SearchPath {
        let mut roots = Vec::new();
        for d in cli_dirs {
            roots.push(Root::Dir { path: d.clone(), origin: "--models" });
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
        SearchPath { roots }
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
        Some(parts.join("."))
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
    pub sources: Sources,
    pub models: BTreeMap<String, Sourced<ast::Model>>,
    pub geometries: Vec<Sourced<ast::Geometry>>,
    pub missions: Vec<Sourced<ast::Mission>>,
    pub atmospheres: Vec<Sourced<ast::Atmosphere>>,
    pub pipelines: Vec<Sourced<ast::Pipeline>>,
    pub studies: Vec<Sourced<ast::Study>>,
    pub sweeps: Vec<Sourced<ast::Sweep>>,
    /// The file the user named.
    pub root_file: Option<FileId>,
    /// Every module id a `use` named, loaded or not: a stage of a module that failed to load
    /// needs no second error telling the user to `use` it.
    pub uses: std::collections::BTreeSet<String>,
}

impl World {
    pub fn geometry(&self, name: &str) -> Option<&Sourced<ast::Geometry>> {
        self.geometries.iter().find(|g| g.item.name.name == name)
    }
    pub fn mission(&self, name: &str) -> Option<&Sourced<ast::Mission>> {
        self.missions.iter().find(|g| g.item.name.name == name)
    }
    pub fn pipeline(&self, name: &str) -> Option<&Sourced<ast::Pipeline>> {
        self.pipelines.iter().find(|g| g.item.name.name == name)
    }
    pub fn atmosphere(&self, name: &str) -> Option<&Sourced<ast::Atmosphere>> {
        self.atmospheres.iter().find(|g| g.item.name.name == name)
    }
}

/// Loads `path` and everything it imports and uses. Returns the world even when there were
/// errors, so that later phases can still report theirs ("all errors of a file at once").
pub fn load(path: &Path, search: &SearchPath) -> (World, Vec<Diagnostic>) {
    let mut l =
        Loader { world: World::default(), errors: Vec::new(), search, stack: Vec::new(), done: Vec::new(), used: Default::default() };
    match read_source(path) {
        Ok(text) => {
            let fid = l.world.sources.add(path.display().to_string(), Some(canonical(path)), text);
            l.world.root_file = Some(fid);
            l.load_file(fid);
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
    let mut l =
        Loader { world: World::default(), errors: Vec::new(), search, stack: Vec::new(), done: Vec::new(), used: Default::default() };
    let fid = l.world.sources.add(name.to_string(), None, text.to_string());
    l.world.root_file = Some(fid);
    l.load_file(fid);
    (l.world, l.errors)
}

/// Loads one model module by id (for `rdaa models` and standalone checks).
pub fn load_module(id: &str, search: &SearchPath) -> (World, Vec<Diagnostic>) {
    let mut l =
        Loader { world: World::default(), errors: Vec::new(), search, stack: Vec::new(), done: Vec::new(), used: Default::default() };
    l.use_module(&ast::Ident { name: id.into(), span: Span::new(FileId(u32::MAX), 0, 0) }, None);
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
    /// Files being loaded (for import cycles).
    stack: Vec<PathBuf>,
    /// Files already loaded (a file imported twice is read once).
    done: Vec<PathBuf>,
    /// Module ids already looked up: a module is loaded once, even when modules `use` each
    /// other (or themselves) before their `model` item is reached.
    used: std::collections::HashSet<String>,
}

impl Loader<'_> {
    fn load_file(&mut self, fid: FileId) {
        let text = self.world.sources.get(fid).text.clone();
        // Recorded before parsing, so a broken file reached twice is reported once.
        if let Some(p) = self.world.sources.get(fid).path.clone() {
            self.done.push(p);
        }
        let file = match syntax::parse_file(fid, &text) {
            Ok(f) => f,
            Err(ds) => {
                self.errors.extend(ds);
                return;
            }
        };
        if let Some(p) = self.world.sources.get(fid).path.clone() {
            self.stack.push(p);
        }
        for item in file.items {
            self.add_item(item, fid);
        }
        if self.world.sources.get(fid).path.is_some() {
            self.stack.pop();
        }
    }

    fn add_item(&mut self, item: ast::Item, fid: FileId) {
        match item {
            ast::Item::Use(id) => self.use_module(&id, Some(fid)),
            ast::Item::Import(s) => self.import(&s, fid),
            ast::Item::Model(m) => {
                let key = m.id.name.clone();
                if let Some(prev) = self.world.models.get(&key) {
                    if prev.file != fid || prev.item.span != m.span {
                        self.errors.push(
                            Diagnostic::error("E0202", format!("model `{key}` is defined twice"))
                                .at(m.id.span)
                                .label("second definition")
                                .note(prev.item.id.span, "first definition"),
                        );
                    }
                    return;
                }
                self.world.models.insert(key, Sourced { item: m, file: fid });
            }
            ast::Item::Geometry(g) => push_unique(&mut self.world.geometries, g, |x| &x.name, "geometry", fid, &mut self.errors),
            ast::Item::Mission(m) => push_unique(&mut self.world.missions, m, |x| &x.name, "mission", fid, &mut self.errors),
            ast::Item::Atmosphere(x) => push_unique(&mut self.world.atmospheres, x, |x| &x.name, "atmosphere", fid, &mut self.errors),
            ast::Item::Pipeline(x) => push_unique(&mut self.world.pipelines, x, |x| &x.name, "pipeline", fid, &mut self.errors),
            ast::Item::Sweep(x) => push_unique(&mut self.world.sweeps, x, |x| &x.name, "sweep", fid, &mut self.errors),
            ast::Item::Study(x) => push_unique(&mut self.world.studies, x, |x| &x.name, "study", fid, &mut self.errors),
        }
    }

    fn import(&mut self, s: &ast::Str, fid: FileId) {
        let base = self.world.sources.get(fid).path.clone().and_then(|p| p.parent().map(Path::to_path_buf)).unwrap_or_default();
        let path = base.join(&s.value);
        let canon = canonical(&path);
        if self.stack.contains(&canon) {
            let chain: Vec<String> = self.stack.iter().map(|p| shown_path(p)).collect();
            self.errors.push(
                Diagnostic::error("E0204", format!("import cycle: `{}` imports itself through other files", s.value))
                    .at(s.span)
                    .label("closes the cycle")
                    .hint(format!("import chain: {}", chain.join(" -> "))),
            );
            return;
        }
        if self.done.contains(&canon) {
            return;
        }
        match read_source(&path) {
            Ok(text) => {
                let shown = shown_path(&path);
                let nf = self.world.sources.add(shown, Some(canon), text);
                self.load_file(nf);
            }
            Err(msg) => self.errors.push(
                Diagnostic::error("E0205", format!("cannot import `{}`: {msg}", s.value))
                    .at(s.span)
                    .label(format!("looked for {}", shown_path(&path)))
                    .hint("import paths are relative to the file that imports them"),
            ),
        }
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
            let mut d = at(Diagnostic::error("E0206", format!("model module `{}` not found", id.name)))
                .label(format!("looked for {}", id_to_rel(&id.name)));
            let near = self
                .search
                .all_ids()
                .into_iter()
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
                at(Diagnostic::error("E0207", format!("model module `{}` is found in more than one folder", id.name)))
                    .label(places.join(" and "))
                    .hint("rename one of them or drop a --models folder; ids must be unique on the search path"),
            );
            return;
        }
        let loc = &found[0];
        let text = match (&loc.path, loc.text) {
            (Some(p), _) => match read_source(p) {
                Ok(t) => t,
                Err(msg) => {
                    self.errors.push(at(Diagnostic::error("E0205", format!("cannot read module `{}` at {}: {msg}", id.name, loc.display))));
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
        let before = self.world.models.len();
        self.load_file(nf);
        if !self.world.models.contains_key(&id.name) && self.world.models.len() >= before {
            let d = Diagnostic::error("E0208", format!("module file {} does not define model `{}`", loc.display, id.name))
                .hint(format!("the file for id `{}` must contain `model {} {{ ... }}`", id.name, id.name));
            self.errors.push(at(d));
        }
    }
}

/// Adds a named item, or reports a second definition of its name (both places shown).
fn push_unique<T>(
    list: &mut Vec<Sourced<T>>,
    item: T,
    name: fn(&T) -> &ast::Ident,
    what: &str,
    file: FileId,
    errors: &mut Vec<Diagnostic>,
) {
    if let Some(prev) = list.iter().find(|p| name(&p.item).name == name(&item).name) {
        let n = name(&item);
        errors.push(
            Diagnostic::error("E0203", format!("{what} `{}` is defined twice", n.name))
                .at(n.span)
                .label("second definition")
                .note(name(&prev.item).span, "first definition")
                .hint("names of geometries, missions, atmospheres, pipelines, studies and sweeps must be unique across all imported files"),
        );
        return;
    }
    list.push(Sourced { item, file });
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
