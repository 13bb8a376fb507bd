//! The command line: clap arguments, turned into calls of the library. Rendering of
//! diagnostics and exit codes live here and nowhere else.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::diag::{self, Diagnostic};
use crate::loader::{self, SearchPath, World};
use crate::study;

/// Writes to standard output; a closed pipe (`rdaa models | head`) ends the program
/// quietly with success, as it does for any well-behaved command-line tool.
fn emit(s: &str) {
    let mut o = std::io::stdout().lock();
    if let Err(e) = o.write_all(s.as_bytes()).and_then(|_| o.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to standard output: {e}");
        std::process::exit(EXIT_IO as i32);
    }
}

macro_rules! out {
    ($($t:tt)*) => { emit(&format!($($t)*)) };
}
macro_rules! outln {
    ($($t:tt)*) => { emit(&format!("{}\n", format_args!($($t)*))) };
}

/// Exit codes: 0 ok, 1 the study has errors, 2 usage, I/O or internal error.
pub const EXIT_OK: u8 = 0;
pub const EXIT_STUDY: u8 = 1;
pub const EXIT_IO: u8 = 2;

#[derive(Parser, Debug)]
#[command(
    name = "rdaa",
    version,
    about = "Rotorcraft Design using an Aeromechanics Analysis: units-checked studies of small rotorcraft UAVs",
    after_help = "Examples:\n  rdaa check studies/thesis.rdaa\n  rdaa run studies/thesis.rdaa --out results/\n  rdaa graph studies/thesis.rdaa | dot -Tsvg > graph.svg\n  rdaa models\n\nExit codes: 0 ok, 1 the study has errors, 2 usage, I/O or internal error."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    #[command(flatten)]
    pub global: Global,
}

#[derive(Args, Debug, Clone)]
pub struct Global {
    /// Extra folder of model modules, searched first (repeatable).
    #[arg(long = "models", value_name = "DIR", global = true)]
    pub models: Vec<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N", global = true)]
    pub threads: Option<usize>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Check a study, model or mission file: syntax, names, dimensions, the stage graph.
    #[command(
        after_help = "Examples:\n  rdaa check studies/thesis.rdaa\n  rdaa check studies/thesis.rdaa --departures\n  rdaa check models/thesis/model_one.rdaa"
    )]
    Check {
        /// The .rdaa file to check.
        file: PathBuf,
        /// List every deliberate dimension departure (`as UNIT because "reason"`).
        #[arg(long)]
        departures: bool,
        /// Which study, when the file defines several.
        #[arg(long)]
        study: Option<String>,
    },
    /// Run a study and write legs and missions tables.
    #[command(
        after_help = "Examples:\n  rdaa run studies/thesis.rdaa\n  rdaa run studies/thesis.rdaa --out results/ --format json\n  rdaa run studies/thesis.rdaa --threads 1 --quiet --out results/"
    )]
    Run {
        file: PathBuf,
        /// Folder for legs.csv and missions.csv (created if missing). Without it, only the
        /// summary tables are printed.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        #[arg(long, value_enum, default_value_t = Format::Csv)]
        format: Format,
        /// Do not print the summary tables.
        #[arg(long, short)]
        quiet: bool,
        #[arg(long)]
        study: Option<String>,
    },
    /// Print the stage graph of the study's pipelines as Graphviz DOT.
    #[command(after_help = "Examples:\n  rdaa graph studies/thesis.rdaa\n  rdaa graph studies/thesis.rdaa | dot -Tpng > stages.png")]
    Graph {
        file: PathBuf,
        #[arg(long)]
        study: Option<String>,
    },
    /// List the model modules on the search path, with inputs, outputs and units.
    #[command(after_help = "Examples:\n  rdaa models\n  rdaa models --models my_models/\n  RDAA_MODELS=lib/ rdaa models")]
    Models {
        /// Show only modules whose id starts with this prefix.
        prefix: Option<String>,
    },
    /// List the unit symbols the language knows.
    #[command(after_help = "Example:\n  rdaa units")]
    Units,
    /// Run a design-space sweep, streaming points.csv in point order, then ranking.csv.
    #[command(
        after_help = "Examples:\n  rdaa sweep studies/thesis_sweep.rdaa --out sweep/ --limit 15500\n  rdaa sweep studies/thesis_sweep.rdaa --out sweep/ --resume\n  rdaa sweep studies/thesis_sweep.rdaa --out part3/ --shard 3/8\n\nCtrl-C stops after the current wave and leaves a valid partial points.csv; --resume finishes it."
    )]
    Sweep {
        file: PathBuf,
        /// Folder for points.csv, ranking.csv and sweep.json.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Evaluate only the first N points (in index order).
        #[arg(long, value_name = "N")]
        limit: Option<u64>,
        /// Compute the K-th of N equal contiguous slices of the points (K from 1).
        #[arg(long, value_name = "K/N", value_parser = parse_shard)]
        shard: Option<(u64, u64)>,
        /// Continue a previous, interrupted run in the same folder.
        #[arg(long)]
        resume: bool,
        /// Replace an existing points.csv instead of refusing.
        #[arg(long, conflicts_with = "resume")]
        force: bool,
        /// Which sweep, when the file defines several.
        #[arg(long = "sweep", value_name = "NAME")]
        which: Option<String>,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Search a sweep's design space for the feasible design of least cost (pattern search).
    #[command(
        after_help = "The sweep's `vary` lines are the design variables and their bounds (linspace and range are\ncontinuous, lists are discrete), its `cost` is minimised and its constraints must hold.\nA Latin hypercube of --starts designs is evaluated, then a pattern search runs from each of\nthe --searches best feasible ones. The result does not depend on --threads.\n\nExamples:\n  rdaa optimize studies/uav_challenge.rdaa --out opt/\n  rdaa optimize studies/thesis_sweep.rdaa --out opt/ --starts 200 --searches 5"
    )]
    Optimize {
        file: PathBuf,
        /// Folder for optimum.csv, trace.csv and optimize.json.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Latin hypercube designs evaluated first.
        #[arg(long, value_name = "N", default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..))]
        starts: u64,
        /// Pattern searches, from the best distinct feasible starting designs.
        #[arg(long, value_name = "K", default_value_t = 3)]
        searches: usize,
        /// Evaluation budget, starting designs included.
        #[arg(long, value_name = "N", default_value_t = 5000, value_parser = clap::value_parser!(u64).range(1..))]
        max_evals: u64,
        /// Smallest poll step, as a fraction of each continuous variable's range.
        #[arg(long, value_name = "X", default_value_t = 1e-6, value_parser = parse_tol)]
        tol: f64,
        /// Seed of the starting sample (default: the sweep's seed, else 1).
        #[arg(long, value_name = "N")]
        seed: Option<u64>,
        /// Which sweep, when the file defines several.
        #[arg(long = "sweep", value_name = "NAME")]
        which: Option<String>,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Join the folders of a sharded sweep into the single-machine result.
    #[command(after_help = "Example:\n  rdaa merge --out sweep/ part1/ part2/ part3/ part4/")]
    Merge {
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// The shard folders (any order).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Size of the ranking (default: the sweep's `rank`).
        #[arg(long)]
        rank: Option<usize>,
        /// Replace an existing points.csv in the output folder.
        #[arg(long)]
        force: bool,
    },
    /// Draw figures as SVG and PNG: the thesis's hover analysis, mission profiles, sweep plots.
    #[command(
        after_help = "Examples:\n  rdaa plot hover --out plots/\n  rdaa plot missions studies/thesis.rdaa --out plots/\n  rdaa plot sweep sweep/ --out plots/ --top 200 --top 2000\n  rdaa plot optimize opt/ --out plots/"
    )]
    Plot {
        #[command(subcommand)]
        what: PlotWhat,
    },
    /// Compare a run of studies/thesis.rdaa with the thesis's published Tables 8.3-8.16.
    #[command(
        after_help = "Examples:\n  rdaa run studies/thesis.rdaa --out results/ -q && rdaa compare results/\n  rdaa compare results/ --json > comparison.json"
    )]
    Compare {
        /// Folder with legs.csv and missions.csv of the thesis study.
        dir: PathBuf,
        /// Print the cell-by-cell report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Show the compiled register code of each (pipeline, geometry) of a study.
    #[command(after_help = "Example:\n  rdaa disasm studies/thesis.rdaa")]
    Disasm {
        file: PathBuf,
        #[arg(long)]
        study: Option<String>,
    },
}

#[derive(Subcommand, Debug)]
pub enum PlotWhat {
    /// Power loading vs disk loading, C_P vs C_T, figure of merit vs C_T (thesis hover analysis).
    Hover {
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Altitude vs distance of every mission a file defines or imports, legs labelled.
    Missions {
        file: PathBuf,
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Normalised parallel coordinates of a sweep result (thesis Figures 9.1-9.3).
    Sweep {
        /// Folder with points.csv (and sweep.json) from `rdaa sweep`.
        results: PathBuf,
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Also draw a figure with the N lowest-cost feasible designs highlighted (N >= 1;
        /// repeatable; default 200 and 2000).
        #[arg(long, value_name = "N", value_parser = top_count)]
        top: Vec<usize>,
        /// Draw only feasible designs (infeasible ones are otherwise drawn in grey, under
        /// the feasible ones).
        #[arg(long)]
        feasible: bool,
        /// Draw column COL on a log axis (repeatable). A positive column spanning more than
        /// three decades gets one anyway.
        #[arg(long, value_name = "COL")]
        log: Vec<String>,
    },
    /// Convergence of an `rdaa optimize` run: starting designs and each search's best cost.
    Optimize {
        /// Folder with trace.csv (and optimize.json) from `rdaa optimize`.
        results: PathBuf,
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

/// `--top N` of `plot sweep`: a whole number of at least 1 (0 would name the main figure).
fn top_count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("must be at least 1: the figure without a highlight is always drawn, as sweep_parallel".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("`{s}` is not a whole number")),
    }
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Csv,
    Json,
}

pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { EXIT_IO } else { EXIT_OK });
        }
    };
    if let Some(n) = cli.global.threads {
        if n == 0 {
            eprintln!("error: --threads must be at least 1");
            return ExitCode::from(EXIT_IO);
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
            eprintln!("error: cannot start {n} threads: {e}");
            return ExitCode::from(EXIT_IO);
        }
    }
    ExitCode::from(dispatch(&cli))
}

fn dispatch(cli: &Cli) -> u8 {
    match &cli.command {
        Command::Check { file, departures, study } => cmd_check(&cli.global, file, *departures, study.as_deref()),
        Command::Run { file, out, format, quiet, study } => cmd_run(&cli.global, file, out.as_deref(), *format, *quiet, study.as_deref()),
        Command::Graph { file, study } => cmd_graph(&cli.global, file, study.as_deref()),
        Command::Models { prefix } => cmd_models(&cli.global, prefix.as_deref()),
        Command::Units => cmd_units(),
        Command::Disasm { file, study } => cmd_disasm(&cli.global, file, study.as_deref()),
        Command::Compare { dir, json } => cmd_compare(dir, *json),
        Command::Sweep { file, out, limit, shard, resume, force, which, quiet } => {
            cmd_sweep(&cli.global, file, out, *limit, *shard, *resume, *force, which.as_deref(), *quiet)
        }
        Command::Merge { out, shards, rank, force } => cmd_merge(out, shards, *rank, *force),
        Command::Optimize { file, out, starts, searches, max_evals, tol, seed, which, quiet } => {
            let opts = OptimizeArgs { starts: *starts, searches: *searches, max_evals: *max_evals, tol: *tol, seed: *seed };
            cmd_optimize(&cli.global, file, out, &opts, which.as_deref(), *quiet)
        }
        Command::Plot { what } => cmd_plot(&cli.global, what),
    }
}

fn print_diags(world: &World, diags: &[Diagnostic]) {
    if !diags.is_empty() {
        let mut e = std::io::stderr().lock();
        let _ = e.write_all(diag::render(&world.sources, diags).as_bytes());
    }
}

/// Loads and checks; on errors prints them and returns the exit code.
fn load_and_check(g: &Global, file: &Path, which: Option<&str>) -> Result<(World, Option<study::Study>), u8> {
    let search = SearchPath::new(&g.models, Some(file));
    let (world, mut diags) = loader::load(file, &search);
    if world.root_file.is_none() {
        print_diags(&world, &diags);
        return Err(EXIT_IO);
    }
    let (st, more) = study::check(&world, which);
    diags.extend(more);
    let errors = diags.iter().any(|d| d.severity == diag::Severity::Error);
    print_diags(&world, &diags);
    if errors {
        return Err(EXIT_STUDY);
    }
    Ok((world, st))
}

/// Loads and checks a file that must define a study.
fn load_study(g: &Global, file: &Path, which: Option<&str>) -> Result<study::Study, u8> {
    let (_world, st) = load_and_check(g, file, which)?;
    st.ok_or_else(|| {
        eprintln!("error: {} defines no study\n  = hint: a study file has `study name {{ integrator euler step 1 s  run <pipeline> on <geometries> over <missions> }}`", file.display());
        EXIT_STUDY
    })
}

fn cmd_check(g: &Global, file: &Path, departures: bool, which: Option<&str>) -> u8 {
    let (world, st) = match load_and_check(g, file, which) {
        Ok(x) => x,
        Err(code) => return code,
    };
    // Sweeps are checked too (their levels, records, cost and constraints).
    let mut sweep_diags = Vec::new();
    let mut sweep_points = Vec::new();
    let mut sweep_departures = Vec::new();
    for sw in &world.sweeps {
        let (plan, ds) = crate::sweep::plan(&world, Some(&sw.item.name.name));
        // The study-level checks already passed, so whatever `plan` reports is the sweep's.
        sweep_diags.extend(ds);
        if let Some(p) = plan {
            sweep_points.push((p.name.clone(), p.points));
            sweep_departures.extend(p.departures);
        }
    }
    if !sweep_diags.is_empty() {
        print_diags(&world, &sweep_diags);
        if sweep_diags.iter().any(|d| d.severity == diag::Severity::Error) {
            return EXIT_STUDY;
        }
    }
    let mut all: Vec<crate::compile::Departure> = match &st {
        Some(s) => s.departures.iter().map(|(d, _)| d.clone()).collect(),
        None => study::all_departures(&world),
    };
    for d in sweep_departures {
        if !all.iter().any(|x| x.span == d.span) {
            all.push(d);
        }
    }
    all.sort_by_key(|d| (d.span.file, d.span.start));
    let deps: Vec<study_dep::Dep> = all.iter().map(|d| study_dep::from(&world, d)).collect();
    let mut out = String::new();
    match &st {
        Some(s) => out.push_str(&format!(
            "ok: study `{}`: {} cases ({} programs), {} missions, {} model modules, {} dimension departure{}\n",
            s.name,
            s.cases.len(),
            s.programs.len(),
            s.missions.len(),
            world.models.len(),
            deps.len(),
            if deps.len() == 1 { "" } else { "s" }
        )),
        None => out.push_str(&format!(
            "ok: {} model modules, {} geometries, {} missions, {} dimension departure{}\n",
            world.models.len(),
            world.geometries.len(),
            world.missions.len(),
            deps.len(),
            if deps.len() == 1 { "" } else { "s" }
        )),
    }
    for (name, n) in &sweep_points {
        out.push_str(&format!("ok: sweep `{name}`: {n} points\n"));
    }
    if departures {
        for d in &deps {
            out.push_str(&format!("  {}:{}:{}  {} -> {}\n      because: {}\n", d.file, d.line, d.col, d.from, d.to, d.reason));
        }
    } else if !deps.is_empty() {
        out.push_str("  (list them with --departures)\n");
    }
    out!("{out}");
    EXIT_OK
}

mod study_dep {
    use crate::compile::Departure;
    use crate::loader::World;

    pub struct Dep {
        pub file: String,
        pub line: usize,
        pub col: usize,
        pub from: String,
        pub to: String,
        pub reason: String,
    }

    pub fn from(world: &World, d: &Departure) -> Dep {
        let (line, col) = world.sources.line_col(d.span.file, d.span.start);
        Dep {
            file: world.sources.get(d.span.file).name.clone(),
            line,
            col,
            from: d.from.to_string(),
            to: d.to.to_string(),
            reason: d.reason.clone(),
        }
    }
}

fn cmd_run(g: &Global, file: &Path, out: Option<&Path>, format: Format, quiet: bool, which: Option<&str>) -> u8 {
    let st = match load_study(g, file, which) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let results = crate::exec::run_study(&st);
    if !quiet {
        let text = crate::output::summary(&st, &results);
        let mut so = std::io::stdout().lock();
        if so
            .write_all(
                format!("study {}{}\n", st.name, if st.title.is_empty() { String::new() } else { format!(": {}", st.title) }).as_bytes(),
            )
            .is_err()
            || so.write_all(text.as_bytes()).is_err()
        {
            return EXIT_OK; // a closed pipe is not an error
        }
    }
    if let Some(dir) = out {
        let legs = crate::output::legs_table(&st, &results);
        let missions = crate::output::missions_table(&st, &results);
        let files = match format {
            Format::Csv => vec![("legs.csv", crate::output::to_csv(&legs)), ("missions.csv", crate::output::to_csv(&missions))],
            Format::Json => vec![("legs.json", crate::output::to_json(&legs)), ("missions.json", crate::output::to_json(&missions))],
        };
        match crate::output::write_atomically(dir, &files) {
            Ok(paths) => {
                if !quiet {
                    for p in paths {
                        outln!("wrote {}", p.display());
                    }
                }
            }
            Err(msg) => {
                eprintln!("error: {msg}");
                return EXIT_IO;
            }
        }
    }
    EXIT_OK
}

fn cmd_graph(g: &Global, file: &Path, which: Option<&str>) -> u8 {
    let st = match load_study(g, file, which) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let mut s = format!("digraph \"{}\" {{\n  rankdir=LR;\n", st.name);
    for gr in &st.graphs {
        s.push_str(&crate::plan::dot(&gr.name, &gr.nodes, &[], &gr.sinks));
    }
    s.push_str("}\n");
    out!("{s}");
    EXIT_OK
}

fn cmd_models(g: &Global, prefix: Option<&str>) -> u8 {
    let search = SearchPath::new(&g.models, None);
    let mut out = String::from("search path:\n");
    for r in &search.roots {
        out.push_str(&format!("  {}\n", r.describe()));
    }
    out.push('\n');
    let mut code = EXIT_OK;
    for id in search.all_ids() {
        if prefix.is_some_and(|p| !id.starts_with(p)) {
            continue;
        }
        let (world, diags) = loader::load_module(&id, &search);
        let loc = search.locate(&id);
        let place = loc.first().map(|l| l.display.clone()).unwrap_or_default();
        let Some(m) = world.models.get(&id) else {
            out.push_str(&format!("{id}  ({place})\n  error: {}\n\n", diags.first().map(|d| d.message.as_str()).unwrap_or("cannot load")));
            code = EXIT_STUDY;
            continue;
        };
        let title = m.item.title.as_ref().map(|t| t.value.as_str()).unwrap_or("");
        out.push_str(&format!("{id}  {title}\n  from {place}\n"));
        for mem in &m.item.members {
            match mem {
                crate::syntax::ast::ModelMember::Input { name, unit, default } => {
                    let d = default.as_ref().map(|e| format!(" = {}", world.sources.text(e.span))).unwrap_or_default();
                    out.push_str(&format!("  in  {}: {}{d}\n", name.name, world.sources.text(unit.span)));
                }
                crate::syntax::ast::ModelMember::Output { name, unit } => {
                    out.push_str(&format!("  out {}: {}\n", name.name, world.sources.text(unit.span)));
                }
                _ => {}
            }
        }
        out.push('\n');
    }
    out!("{out}");
    code
}

fn cmd_units() -> u8 {
    let mut out = String::from("unit symbols (SI prefixes apply where marked *):\n");
    for (s, p) in crate::units::all_symbols() {
        out.push_str(&format!("  {s}{}\n", if p { " *" } else { "" }));
    }
    out.push_str("\nprefixes: Y Z E P T G M k h da d c m µ (or u) n p f\nfunctions: ");
    out.push_str(&crate::compile::builtin_names().join(", "));
    out.push('\n');
    out!("{out}");
    EXIT_OK
}

fn cmd_disasm(g: &Global, file: &Path, which: Option<&str>) -> u8 {
    let st = match load_study(g, file, which) {
        Ok(s) => s,
        Err(code) => return code,
    };
    for p in &st.programs {
        outln!("## pipeline {} / geometry {}\n{}", p.pipeline, p.geometry, p.disassemble());
    }
    EXIT_OK
}

fn cmd_compare(dir: &Path, json: bool) -> u8 {
    let report = match crate::thesis::compare(dir) {
        Ok(r) => r,
        Err(msg) => {
            eprintln!("error: {msg}\n  = hint: run `rdaa run studies/thesis.rdaa --out {}` first", dir.display());
            return EXIT_IO;
        }
    };
    if json {
        match serde_json::to_string_pretty(&report) {
            Ok(s) => outln!("{s}"),
            Err(e) => {
                eprintln!("error: {e}");
                return EXIT_IO;
            }
        }
    } else {
        out!("{}", crate::thesis::render(&report));
    }
    if report.surprises().is_empty() {
        EXIT_OK
    } else {
        EXIT_STUDY
    }
}

fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (k, n) = s.split_once('/').ok_or("write the shard as K/N, e.g. 3/8")?;
    let k: u64 = k.trim().parse().map_err(|_| format!("`{k}` is not a shard number"))?;
    let n: u64 = n.trim().parse().map_err(|_| format!("`{n}` is not a shard count"))?;
    if n == 0 || k == 0 || k > n {
        return Err(format!("shard {k}/{n}: K must be between 1 and N"));
    }
    Ok((k, n))
}

/// Loads a study file and plans its sweep `which`, printing the diagnostics; the error is
/// the exit code.
fn load_sweep(g: &Global, file: &Path, which: Option<&str>) -> Result<crate::sweep::SweepPlan, u8> {
    let search = SearchPath::new(&g.models, Some(file));
    let (world, mut diags) = loader::load(file, &search);
    if world.root_file.is_none() {
        print_diags(&world, &diags);
        return Err(EXIT_IO);
    }
    if diags.iter().any(|d| d.severity == diag::Severity::Error) {
        print_diags(&world, &diags);
        return Err(EXIT_STUDY);
    }
    let (plan, more) = crate::sweep::plan(&world, which);
    diags.extend(more);
    print_diags(&world, &diags);
    plan.ok_or(EXIT_STUDY)
}

fn parse_tol(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t > 0.0 && t < 1.0 => Ok(t),
        _ => Err(format!("`{s}`: the tolerance must be a number between 0 and 1, e.g. 1e-6")),
    }
}

struct OptimizeArgs {
    starts: u64,
    searches: usize,
    max_evals: u64,
    tol: f64,
    seed: Option<u64>,
}

fn cmd_optimize(g: &Global, file: &Path, out: &Path, a: &OptimizeArgs, which: Option<&str>, quiet: bool) -> u8 {
    let plan = match load_sweep(g, file, which) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let seed = a.seed.unwrap_or(match plan.sampling {
        crate::sweep::Sampling::Random { seed, .. } | crate::sweep::Sampling::Latin { seed, .. } => seed,
        crate::sweep::Sampling::Grid => 1,
    });
    let opts = crate::sweep::optimize::Options { starts: a.starts, searches: a.searches, max_evals: a.max_evals, tol: a.tol, seed };
    let t = std::time::Instant::now();
    let outcome = crate::sweep::optimize::optimize(&plan, &opts);
    let seconds = t.elapsed().as_secs_f64();
    match crate::sweep::optimize::write(&plan, &opts, &outcome, out) {
        Ok(paths) => {
            if !quiet {
                emit(&crate::sweep::optimize::report(&plan, &outcome));
                let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
                eprintln!("{} evaluations in {seconds:.2} s; wrote {}", outcome.trace.len(), names.join(", "));
            }
            EXIT_OK
        }
        Err(e) => {
            eprintln!("error: {e}");
            EXIT_IO
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn cmd_sweep(
    g: &Global,
    file: &Path,
    out: &Path,
    limit: Option<u64>,
    shard: Option<(u64, u64)>,
    resume: bool,
    force: bool,
    which: Option<&str>,
    quiet: bool,
) -> u8 {
    let plan = match load_sweep(g, file, which) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let interrupted = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = interrupted.clone();
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, std::sync::atomic::Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ninterrupted: finishing the current wave (Ctrl-C again to stop at once)");
    });
    let progress = !quiet && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let opts = crate::sweep::RunOptions { limit, shard, resume, force, progress, interrupted: interrupted.clone() };
    let (a, b) = crate::sweep::run::range(plan.points, limit, shard);
    if !quiet {
        eprintln!(
            "sweep {}: {} points in all; this run: points {a}..{b} ({} missions, {} s steps)",
            plan.name,
            plan.points,
            plan.missions.len(),
            plan.step
        );
    }
    match crate::sweep::run(&plan, out, &opts) {
        Ok(sum) => {
            if !quiet {
                let rate = sum.evaluated as f64 / sum.seconds.max(1e-9);
                eprintln!(
                    "{} points evaluated in {:.2} s ({rate:.0} points/s){}",
                    sum.evaluated,
                    sum.seconds,
                    if sum.resumed_from > sum.start { format!(", resumed at point {}", sum.resumed_from) } else { String::new() }
                );
                if sum.complete {
                    eprintln!(
                        "{} feasible; wrote {}, {}",
                        sum.feasible,
                        out.join("points.csv").display(),
                        out.join("ranking.csv").display()
                    );
                }
            }
            if sum.complete {
                EXIT_OK
            } else {
                eprintln!("stopped early: {} holds a valid partial result; continue with --resume", out.join("points.csv").display());
                130
            }
        }
        Err(msg) => {
            eprintln!("error: {msg}");
            EXIT_IO
        }
    }
}

fn cmd_merge(out: &Path, shards: &[PathBuf], rank: Option<usize>, force: bool) -> u8 {
    match crate::sweep::merge(shards, out, rank, force) {
        Ok((rows, feasible)) => {
            outln!("merged {} shards: {rows} points ({feasible} feasible) into {}", shards.len(), out.join("points.csv").display());
            EXIT_OK
        }
        Err(msg) => {
            eprintln!("error: {msg}");
            EXIT_IO
        }
    }
}

fn cmd_plot(g: &Global, what: &PlotWhat) -> u8 {
    let res = match what {
        PlotWhat::Hover { out } => {
            let search = SearchPath::new(&g.models, None);
            crate::figures::hover_analysis(out, &search)
        }
        PlotWhat::Missions { file, out } => {
            let search = SearchPath::new(&g.models, Some(file));
            let (world, diags) = loader::load(file, &search);
            if world.root_file.is_none() || diags.iter().any(|d| d.severity == diag::Severity::Error) {
                print_diags(&world, &diags);
                return if world.root_file.is_none() { EXIT_IO } else { EXIT_STUDY };
            }
            let mut ds = Vec::new();
            let missions: Vec<_> = world.missions.iter().filter_map(|m| study::mission(&m.item, &mut ds, &mut Vec::new())).collect();
            if !ds.is_empty() {
                print_diags(&world, &ds);
                return EXIT_STUDY;
            }
            if missions.is_empty() {
                eprintln!("error: {} defines or imports no mission", file.display());
                return EXIT_STUDY;
            }
            crate::figures::mission_profiles(out, &missions)
        }
        PlotWhat::Sweep { results, out, top, feasible, log } => {
            let tops: Vec<usize> = if top.is_empty() { vec![200, 2000] } else { top.clone() };
            let opts = crate::figures::SweepOptions { tops, feasible_only: *feasible, log: log.clone() };
            crate::figures::sweep_plots(results, out, &opts)
        }
        PlotWhat::Optimize { results, out } => crate::figures::optimize_plot(results, out),
    };
    match res {
        Ok(drawn) => {
            for w in &drawn.warnings {
                eprintln!("warning: {w}");
            }
            for p in drawn.paths {
                outln!("wrote {}", p.display());
            }
            EXIT_OK
        }
        Err(crate::figures::FigureError::Study(rendered)) => {
            eprint!("{rendered}");
            EXIT_STUDY
        }
        Err(e) => {
            eprintln!("error: {}", e.message());
            e.exit_code()
        }
    }
}
