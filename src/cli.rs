//! The command line: clap arguments, turned into calls of the library. Rendering of
//! diagnostics and exit codes live here and nowhere else: every command returns
//! `Result<(), Error>`, and `main` prints the error and exits with its code.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::diag::{self, Diagnostic};
use crate::error::{count, Error};
pub use crate::error::{EXIT_IO, EXIT_OK, EXIT_STUDY};
use crate::loader::{self, SearchPath, World};

/// Writes to standard output; a closed pipe is [`Error::StdoutClosed`].
fn say(s: &str) -> Result<(), Error> {
    let mut o = std::io::stdout().lock();
    o.write_all(s.as_bytes()).and_then(|_| o.flush()).map_err(|e| {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            Error::StdoutClosed
        } else {
            Error::Io(format!("cannot write to standard output: {e}"))
        }
    })
}

#[derive(Parser, Debug)]
#[command(
    name = "rdaa",
    version,
    about = "Rotorcraft Design using an Aeromechanics Analysis: units-checked studies of small rotorcraft UAVs",
    after_help = "Examples:\n  rdaa check studies/thesis.rdaa\n  rdaa run studies/thesis.rdaa --out results/\n  rdaa graph studies/thesis.rdaa | dot -Tsvg > graph.svg\n  rdaa models\n\nExit codes: 0 ok, 1 the study has errors, 2 usage, I/O or internal error, 130 interrupted."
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
    /// Worker threads (default: all cores; at most 64 per core). Results do not depend on it.
    #[arg(long, value_name = "N", global = true, value_parser = parse_threads)]
    pub threads: Option<usize>,
    /// The engine that runs compiled code: `native` (machine code, the default) or `interp`
    /// (the reference interpreter). Both give the same bits.
    #[arg(long, value_enum, value_name = "ENGINE", global = true)]
    pub engine: Option<EngineArg>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EngineArg {
    Interp,
    Native,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Check a study, model or mission file: syntax, names, dimensions, the stage graph.
    #[command(
        after_help = "Examples:\n  rdaa check studies/thesis.rdaa\n  rdaa check studies/thesis.rdaa --departures\n  rdaa check models/thesis/model_one.rdaa\n  rdaa check studies/thesis.rdaa --format json   # for editors: {\"diagnostics\": [...], \"summary\": {...}} on stdout"
    )]
    Check {
        /// The .rdaa file to check.
        file: PathBuf,
        /// List every deliberate dimension departure (`as UNIT because "reason"`).
        #[arg(long)]
        departures: bool,
        /// `text` (for people, on stderr) or `json` (one document on stdout, for editors and
        /// CI annotators; the exit codes are the same).
        #[arg(long, value_enum, default_value_t = CheckFormat::Text)]
        format: CheckFormat,
        /// Which study, when the file defines several.
        #[arg(long)]
        study: Option<String>,
    },
    /// Run a study and write legs and missions tables.
    #[command(
        after_help = "Examples:\n  rdaa run studies/thesis.rdaa\n  rdaa run studies/thesis.rdaa --out results/ --format json\n  rdaa run studies/thesis.rdaa --threads 1 --quiet --out results/\n  rdaa run studies/uav_challenge.rdaa --strict   # exit 1 if a design fails a requirement"
    )]
    Run {
        /// The study file to run.
        file: PathBuf,
        /// Folder for legs.csv and missions.csv (created if missing). Without it, only the
        /// summary tables are printed.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// File format of the tables in the --out folder.
        #[arg(long, value_enum, default_value_t = Format::Csv)]
        format: Format,
        /// Do not print the summary tables.
        #[arg(long, short)]
        quiet: bool,
        /// Which study, when the file defines several.
        #[arg(long)]
        study: Option<String>,
        /// Exit with 1 (after writing the tables) when any case fails a requirement.
        #[arg(long)]
        strict: bool,
    },
    /// Print the stage graph of the study's pipelines as Graphviz DOT.
    #[command(after_help = "Examples:\n  rdaa graph studies/thesis.rdaa\n  rdaa graph studies/thesis.rdaa | dot -Tpng > stages.png")]
    Graph {
        /// The study file whose pipelines are drawn.
        file: PathBuf,
        /// Which study, when the file defines several.
        #[arg(long)]
        study: Option<String>,
    },
    /// List the model modules on the search path, with inputs, outputs and units.
    #[command(after_help = "Examples:\n  rdaa models\n  rdaa models --models my_models/\n  RDAA_MODELS=lib/ rdaa models")]
    Models {
        /// Show only modules whose id starts with this prefix.
        prefix: Option<String>,
    },
    /// List the unit symbols the language knows, with the quantity each measures and its size in SI.
    #[command(after_help = "Example:\n  rdaa units")]
    Units,
    /// Run a design-space sweep, streaming points.csv in point order, then ranking.csv.
    #[command(
        after_help = "Examples:\n  rdaa sweep studies/thesis_sweep.rdaa --out sweep/ --limit 15500\n  rdaa sweep studies/thesis_sweep.rdaa --out sweep/ --resume\n  rdaa sweep studies/thesis_sweep.rdaa --out part3/ --shard 3/8\n\nCtrl-C stops after the current wave and leaves a valid partial points.csv; --resume finishes it.\nThe --out folder is locked while the sweep runs: a second rdaa writing there is refused."
    )]
    Sweep {
        /// The file that defines the sweep (`sweep NAME { ... }`).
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
        /// The file that defines the sweep whose design space is searched.
        file: PathBuf,
        /// Folder for optimum.csv, trace.csv and optimize.json.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Latin hypercube designs evaluated first (part of --max-evals, so at most that).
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
        /// Folder for the merged points.csv, ranking.csv and sweep.json.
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
    /// Evaluate one model module at given inputs and print every output with its unit.
    #[command(
        after_help = "MODULE is a model id on the search path (as after `use`) or a .rdaa file that defines one model.\nEach VALUE is an expression with its unit, as in the language; inputs with a default may be left out.\n\nExamples:\n  rdaa eval hover.momentum 'thrust=25 N' 'rho=1.225 kg/m^3' radius=190mm\n  rdaa eval hover.momentum thrust=25N rho=1.225kg/m^3 radius=0.19m kappa=1.15 --json\n  rdaa eval rotor.forward_flight --csv points.csv > outputs.csv\n\nWith --csv, the header names inputs with units (`thrust [N],V [km/h]`), every row is one point,\nand the outputs are written as CSV on stdout in row order; NAME=VALUE inputs hold for every row.\n\nA module's requirements (`require NAME: ...`) are printed after its outputs (`require NAME  holds`\nor `fails`; `\"requirements\"` in --json, a `require.NAME` column of true/false with --csv). A failed\nrequirement is a result: the exit code is still 0."
    )]
    Eval {
        /// A model id (`hover.momentum`) or a .rdaa file defining one model.
        module: String,
        /// Inputs as NAME=VALUE, the value with its unit (`thrust=25.2N`, 'rho=1.225 kg/m^3').
        #[arg(value_name = "NAME=VALUE")]
        inputs: Vec<String>,
        /// Print the outputs as JSON: {"outputs": {"NAME": {"value": X, "unit": "W"}, ...}}.
        #[arg(long, conflicts_with = "csv")]
        json: bool,
        /// Evaluate every row of this CSV file (header cells `name [unit]`) and write CSV.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
    },
    /// Run the validation cases (`validation/*.toml`): bundled models against published data.
    #[command(
        after_help = "Each case runs a study or evaluates a module (in this process, as `rdaa run` and `rdaa eval --csv`\nwould), compares the named quantities with its reference CSV row by row and says whether each is\nwithin its tolerance. validation.csv, validation.json and validation.svg/.png are written into --out.\nThe format of a case is in validation/README.md.\n\nExamples:\n  rdaa validate\n  rdaa validate ccblade_analytic atmosphere --verbose\n  rdaa validate --json --out /tmp/v > report.json\n\nExit codes: 0 every case passes, 1 a case fails, 2 a case has input errors (nothing is written)."
    )]
    Validate {
        /// Cases to run, by name (`atmosphere`) or as paths to case files; default: all of them.
        #[arg(value_name = "CASE")]
        cases: Vec<String>,
        /// Folder for validation.csv, validation.json and the figure.
        #[arg(long, value_name = "DIR", default_value = "validation-results")]
        out: PathBuf,
        /// Print the report as JSON (the content of validation.json) instead of the table.
        #[arg(long)]
        json: bool,
        /// One line per row in the printed table (default: each quantity's worst row).
        #[arg(long, short)]
        verbose: bool,
        /// The folder of case files.
        #[arg(long, value_name = "DIR", default_value = "validation")]
        dir: PathBuf,
    },
    /// Show the compiled register code of each (pipeline, geometry) of a study.
    #[command(after_help = "Example:\n  rdaa disasm studies/thesis.rdaa")]
    Disasm {
        /// The study file whose compiled code is shown.
        file: PathBuf,
        /// Which study, when the file defines several.
        #[arg(long)]
        study: Option<String>,
    },
    /// Serve the Language Server Protocol on stdin/stdout, for editors: diagnostics as
    /// `rdaa check` gives them, hover (a name's dimension), go to definition.
    #[command(
        after_help = "Started by an editor, not by hand; run it from the project's folder, or give --models.\nExample (any LSP client): command `rdaa lsp`, for files `*.rdaa`"
    )]
    Lsp,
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

/// How `rdaa check` reports its diagnostics.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CheckFormat {
    Text,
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
    let result = start_threads(&cli.global).and_then(|_| dispatch(&cli));
    match result {
        Ok(()) => ExitCode::from(EXIT_OK),
        Err(e) => {
            eprint!("{}", e.report());
            ExitCode::from(e.exit_code())
        }
    }
}

fn start_threads(g: &Global) -> Result<(), Error> {
    if let Some(e) = g.engine {
        let engine = match e {
            EngineArg::Interp => crate::vm::Engine::Interp,
            EngineArg::Native => crate::vm::Engine::Native,
        };
        engine.select().map_err(|why| Error::Usage(format!("--engine native: {why}")))?;
    }
    if let Some(n) = g.threads {
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global().map_err(|e| Error::Io(format!("cannot start {n} threads: {e}")))?;
    }
    Ok(())
}

/// The most worker threads `--threads` accepts: far more than helps (the work is
/// CPU-bound), yet a number the machine can start.
fn max_threads() -> usize {
    64 * std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn parse_threads(s: &str) -> Result<usize, String> {
    let n: usize = s.trim().parse().map_err(|_| format!("`{s}` is not a number of threads"))?;
    let cap = max_threads();
    if n == 0 {
        return Err("at least 1 thread is needed".into());
    }
    if n > cap {
        return Err(format!("at most {cap} threads (64 per core of this machine); the results do not depend on the number"));
    }
    Ok(n)
}

/// This process's command line, for the lock file of an output folder.
fn command_line() -> String {
    std::iter::once("rdaa".to_string()).chain(std::env::args().skip(1)).collect::<Vec<_>>().join(" ")
}

fn dispatch(cli: &Cli) -> Result<(), Error> {
    match &cli.command {
        Command::Check { file, departures, format: CheckFormat::Text, study } => {
            cmd_check(&cli.global, file, *departures, study.as_deref())
        }
        Command::Check { departures: true, format: CheckFormat::Json, .. } => {
            Err(Error::Usage("--departures lists the departures as text; leave out --format json for it".into()))
        }
        Command::Check { file, format: CheckFormat::Json, study, .. } => cmd_check_json(&cli.global, file, study.as_deref()),
        Command::Run { file, out, format, quiet, study, strict } => {
            let how = RunArgs { format: *format, quiet: *quiet, strict: *strict };
            cmd_run(&cli.global, file, out.as_deref(), &how, study.as_deref())
        }
        Command::Graph { file, study } => cmd_graph(&cli.global, file, study.as_deref()),
        Command::Models { prefix } => cmd_models(&cli.global, prefix.as_deref()),
        Command::Units => cmd_units(),
        Command::Disasm { file, study } => cmd_disasm(&cli.global, file, study.as_deref()),
        Command::Compare { dir, json } => cmd_compare(dir, *json),
        Command::Eval { module, inputs, json, csv } => {
            let req = crate::eval::Request { module, assignments: inputs, csv: csv.as_deref(), json: *json, models: &cli.global.models };
            crate::eval::run(&req, &say)
        }
        Command::Validate { cases, out, json, verbose, dir } => {
            let command = command_line();
            let req =
                crate::validate::Request { dir, cases, out, json: *json, verbose: *verbose, models: &cli.global.models, command: &command };
            crate::validate::run(&req, &say)
        }
        Command::Sweep { file, out, limit, shard, resume, force, which, quiet } => {
            let opts = SweepArgs { limit: *limit, shard: *shard, resume: *resume, force: *force, quiet: *quiet };
            cmd_sweep(&cli.global, file, out, &opts, which.as_deref())
        }
        Command::Merge { out, shards, rank, force } => cmd_merge(out, shards, *rank, *force),
        Command::Optimize { file, out, starts, searches, max_evals, tol, seed, which, quiet } => {
            let opts = OptimizeArgs { starts: *starts, searches: *searches, max_evals: *max_evals, tol: *tol, seed: *seed };
            cmd_optimize(&cli.global, file, out, &opts, which.as_deref(), *quiet)
        }
        Command::Lsp => crate::lsp::serve(&cli.global.models),
        Command::Plot { what } => {
            let _lock = crate::output::lock_folder(plot_out(what), &command_line())?;
            cmd_plot(&cli.global, what)
        }
    }
}

/// The folder a `plot` writes into (locked like every output folder).
fn plot_out(what: &PlotWhat) -> &Path {
    match what {
        PlotWhat::Hover { out } | PlotWhat::Missions { out, .. } | PlotWhat::Sweep { out, .. } | PlotWhat::Optimize { out, .. } => out,
    }
}

/// The diagnostics of a failed check as an error: exit 1, or 2 when the named file itself
/// could not be read. Warnings of a check that passed are printed at once.
fn check_result(world: &World, diags: &[Diagnostic]) -> Result<(), Error> {
    let rendered = if diags.is_empty() { String::new() } else { diag::render(&world.sources, diags) };
    if world.root_file.is_none() {
        return Err(Error::Unreadable { rendered });
    }
    if diags.iter().any(|d| d.severity == diag::Severity::Error) {
        return Err(Error::Study { rendered, message: None });
    }
    eprint!("{rendered}");
    Ok(())
}

/// Loads and checks a file.
fn load_and_check(g: &Global, file: &Path, which: Option<&str>) -> Result<(World, Option<crate::check::Study>), Error> {
    let search = SearchPath::new(&g.models, Some(file));
    let (world, mut diags) = loader::load(file, &search);
    if world.root_file.is_none() {
        check_result(&world, &diags)?;
    }
    let (st, more) = crate::check::study(&world, which);
    diags.extend(more);
    check_result(&world, &diags)?;
    Ok((world, st))
}

/// Loads and checks a file that must define a study.
fn load_study(g: &Global, file: &Path, which: Option<&str>) -> Result<crate::check::Study, Error> {
    let (_world, st) = load_and_check(g, file, which)?;
    st.ok_or_else(|| no_study(file))
}

fn no_study(file: &Path) -> Error {
    Error::study(format!("{} defines no study\n  = hint: a study file has `study name {{ integrator euler step 1 s  run <pipeline> on <geometries> over <missions> }}`", file.display()))
}

fn cmd_check(g: &Global, file: &Path, departures: bool, which: Option<&str>) -> Result<(), Error> {
    let search = SearchPath::new(&g.models, Some(file));
    let (world, mut diags) = loader::load(file, &search);
    if world.root_file.is_none() {
        check_result(&world, &diags)?;
    }
    // The study and every sweep (levels, records, cost and constraints), checked once.
    let checked = crate::check::everything(&world, which);
    diags.extend(checked.diags);
    check_result(&world, &diags)?;
    let st = checked.study;
    let sweep_points: Vec<(String, u64, usize)> =
        checked.sweeps.iter().map(|p| (p.name.clone(), p.points, 1 + p.variant_programs.len())).collect();
    let all = checked.departures;
    let deps: Vec<study_dep::Dep> = all.iter().map(|d| study_dep::from(&world, d)).collect();
    let n = |x: usize| x as u64;
    let departures_n = count(n(deps.len()), "dimension departure", "dimension departures");
    let mut out = match &st {
        Some(s) => format!(
            "ok: study `{}`: {} ({}), {}, {}, {departures_n}\n",
            s.name,
            count(n(s.cases.len()), "case", "cases"),
            count(n(s.programs.len()), "program", "programs"),
            count(n(s.missions.len()), "mission", "missions"),
            count(n(world.models.len()), "model module", "model modules"),
        ),
        None => format!(
            "ok: {}, {}, {}, {departures_n}\n",
            count(n(world.models.len()), "model module", "model modules"),
            count(n(world.geometries.len()), "geometry", "geometries"),
            count(n(world.missions.len()), "mission", "missions"),
        ),
    };
    for (name, points, programs) in &sweep_points {
        // A sweep over tables or counts compiles a program per variant.
        let programs = if *programs > 1 { format!(" ({programs} programs)") } else { String::new() };
        out.push_str(&format!("ok: sweep `{name}`: {}{programs}\n", count(*points, "point", "points")));
    }
    if departures {
        for d in &deps {
            out.push_str(&format!("  {}:{}:{}  {} -> {}\n      because: {}\n", d.file, d.line, d.col, d.from, d.to, d.reason));
        }
    } else if !deps.is_empty() {
        out.push_str("  (list them with --departures)\n");
    }
    say(&out)
}

/// `rdaa check --format json`: the same checks, every diagnostic in one JSON document on
/// standard output whatever the outcome, and the exit code of the text form (nothing on
/// standard error, so a caller parses one stream).
fn cmd_check_json(g: &Global, file: &Path, which: Option<&str>) -> Result<(), Error> {
    let search = SearchPath::new(&g.models, Some(file));
    let (world, mut diags) = loader::load(file, &search);
    if world.root_file.is_some() {
        diags.extend(crate::check::everything(&world, which).diags);
    }
    let outcome = if world.root_file.is_none() {
        Err(Error::Unreadable { rendered: String::new() })
    } else if diags.iter().any(|d| d.severity == diag::Severity::Error) {
        Err(Error::Study { rendered: String::new(), message: None })
    } else {
        Ok(())
    };
    let code = outcome.as_ref().err().map_or(EXIT_OK, Error::exit_code);
    // A reader that stops early (`| head`) does not turn a failed check into exit 0.
    match say(&crate::diag_json::render(&world.sources, &diags, code)) {
        Ok(()) | Err(Error::StdoutClosed) => outcome,
        Err(e) => Err(e),
    }
}

mod study_dep {
    use crate::check::Departure;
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

/// How `rdaa run` writes and reports.
struct RunArgs {
    format: Format,
    quiet: bool,
    strict: bool,
}

fn cmd_run(g: &Global, file: &Path, out: Option<&Path>, how: &RunArgs, which: Option<&str>) -> Result<(), Error> {
    let (format, quiet) = (how.format, how.quiet);
    let (world, st) = load_and_check(g, file, which)?;
    let st = st.ok_or_else(|| no_study(file))?;
    let _lock = out.map(|dir| crate::output::lock_folder(dir, &command_line())).transpose()?;
    let results = crate::exec::run_study(&st);
    // Outputs that are not finite make the run fail, after the tables are written.
    let mut not_finite = crate::finite::check(&st, &results);
    not_finite.extend(crate::unended::check(&st, &results, &world.sources));
    // The files first: a closed standard output (`rdaa run ... --out DIR | head`) then
    // stops only the printing.
    let mut written = Vec::new();
    if let Some(dir) = out {
        let legs = crate::output::legs_table(&st, &results);
        let missions = crate::output::missions_table(&st, &results);
        let files = match format {
            Format::Csv => vec![("legs.csv", crate::output::to_csv(&legs)), ("missions.csv", crate::output::to_csv(&missions))],
            Format::Json => vec![("legs.json", crate::output::to_json(&legs)), ("missions.json", crate::output::to_json(&missions))],
        };
        written = crate::output::write_atomically(dir, &files).map_err(Error::Io)?;
    }
    if !quiet {
        let title = if st.title.is_empty() { String::new() } else { format!(": {}", st.title) };
        say(&format!("study {}{title}\n", st.name))?;
        say(&crate::output::summary(&st, &results))?;
        say(&crate::output::feasibility(&st, &results))?;
        for p in written {
            say(&format!("wrote {}\n", p.display()))?;
        }
    }
    if !not_finite.is_empty() {
        return Err(Error::Study { rendered: diag::render(&world.sources, &not_finite), message: None });
    }
    if how.strict {
        strict_verdict(&st, &results)?;
    }
    Ok(())
}

/// `--strict`: an error naming how many cases failed a requirement, if any did.
fn strict_verdict(st: &crate::check::Study, results: &[crate::exec::CaseResult]) -> Result<(), Error> {
    let verdicts = crate::check::require::verdicts(st, results);
    let failed: Vec<&crate::check::require::Violated> = verdicts.iter().filter_map(|v| v.violated.as_ref()).collect();
    let Some(first) = failed.first() else { return Ok(()) };
    Err(Error::study(format!(
        "{} of {} cases are infeasible (--strict); the first fails `{}`",
        failed.len(),
        verdicts.len(),
        first.requirement
    )))
}

fn cmd_graph(g: &Global, file: &Path, which: Option<&str>) -> Result<(), Error> {
    let st = load_study(g, file, which)?;
    let mut s = format!("digraph \"{}\" {{\n  rankdir=LR;\n", st.name);
    for gr in &st.graphs {
        s.push_str(&gr.dot());
    }
    s.push_str("}\n");
    say(&s)
}

/// A declared unit as written, with its array shape (`m[]`, `N/m[11]`): the unit's span
/// leaves the shape out, and `rdaa models` must not list an array input as one number.
fn declared_unit(world: &crate::loader::World, unit: &crate::syntax::ast::UnitExpr) -> String {
    let text = world.sources.text(unit.span);
    match unit.shape {
        None => text.to_string(),
        Some(None) => format!("{text}[]"),
        Some(Some(n)) => format!("{text}[{n}]"),
    }
}

/// Lists the search path and every module on it. All modules load into one world (each
/// file once, however long a chain of `use`s) and are checked as `rdaa check` would; a
/// module with errors is marked, its diagnostics go to stderr and the exit code is 1.
fn cmd_models(g: &Global, prefix: Option<&str>) -> Result<(), Error> {
    let search = SearchPath::new(&g.models, None);
    let problems = search.problems();
    if !problems.is_empty() {
        return Err(Error::Unreadable { rendered: diag::render(&World::default().sources, &problems) });
    }
    let mut out = String::from("search path:\n");
    for r in &search.roots {
        out.push_str(&format!("  {}\n", r.describe()));
    }
    out.push('\n');
    let ids: Vec<String> = search.all_ids().into_iter().filter(|id| prefix.is_none_or(|p| id.starts_with(p))).collect();
    let (world, mut diags) = loader::load_modules(&ids, &search);
    // Every module checked on its own (what a study using it would find first).
    diags.extend(crate::check::Context::new(&world).finish_diags());
    let failed_files: std::collections::HashSet<diag::FileId> =
        diags.iter().filter(|d| d.severity == diag::Severity::Error).filter_map(|d| d.span.map(|s| s.file)).collect();
    let mut failed = 0;
    for id in &ids {
        let loc = search.locate(id);
        let place = loc.first().map(|l| l.display.clone()).unwrap_or_default();
        let Some(m) = world.models.get(id) else {
            out.push_str(&format!("{id}  ({place})\n  error: cannot be loaded (the errors are listed on stderr)\n\n"));
            failed += 1;
            continue;
        };
        let title = m.item.title.as_ref().map(|t| t.value.as_str()).unwrap_or("");
        out.push_str(&format!("{id}  {title}\n  from {place}\n"));
        if failed_files.contains(&m.file) {
            out.push_str("  error: this module has errors (listed on stderr)\n");
            failed += 1;
        }
        for mem in &m.item.members {
            match mem {
                crate::syntax::ast::ModelMember::Input { name, unit, default } => {
                    let d = default.as_ref().map(|e| format!(" = {}", world.sources.text(e.span))).unwrap_or_default();
                    out.push_str(&format!("  in  {}: {}{d}\n", name.name, declared_unit(&world, unit)));
                }
                crate::syntax::ast::ModelMember::Output { name, unit } => {
                    out.push_str(&format!("  out {}: {}\n", name.name, declared_unit(&world, unit)));
                }
                _ => {}
            }
        }
        out.push('\n');
    }
    if failed > 0 {
        out.push_str(&format!("{failed} of {} modules have errors\n", ids.len()));
    }
    say(&out)?;
    let rendered = if diags.is_empty() { String::new() } else { diag::render(&world.sources, &diags) };
    if failed > 0 || diags.iter().any(|d| d.severity == diag::Severity::Error) {
        return Err(Error::Study { rendered, message: None });
    }
    eprint!("{rendered}");
    Ok(())
}
fn cmd_units() -> Result<(), Error> {
    let mut out = crate::units::listing();
    out.push_str("\nprefixes: Y Z E P T G M k h da d c m µ (or u) n p f\nfunctions: ");
    out.push_str(&crate::check::expr::builtin_names().join(", "));
    out.push_str("\nconstants (a local definition of the same name hides them):\n");
    for (name, value, dim, meaning) in crate::check::expr::CONSTANTS {
        out.push_str(&format!("  {name:<4} = {value} {}  {meaning}\n", crate::check::si_label(&crate::check::mission::dim3(*dim))));
    }
    say(&out)
}

fn cmd_disasm(g: &Global, file: &Path, which: Option<&str>) -> Result<(), Error> {
    let st = load_study(g, file, which)?;
    for p in &st.programs {
        say(&format!("## pipeline {} / geometry {}\n{}\n", p.pipeline, p.geometry, p.disassemble()))?;
    }
    Ok(())
}

fn cmd_compare(dir: &Path, json: bool) -> Result<(), Error> {
    let report = crate::thesis::compare(dir)
        .map_err(|msg| Error::Io(format!("{msg}\n  = hint: run `rdaa run studies/thesis.rdaa --out {}` first", dir.display())))?;
    if json {
        let s = serde_json::to_string_pretty(&report).map_err(|e| Error::Internal(e.to_string()))?;
        say(&format!("{s}\n"))?;
    } else {
        say(&crate::thesis::render(&report))?;
    }
    match report.surprises().len() {
        0 => Ok(()),
        n => Err(Error::study(format!("{} the errata do not explain", count(n as u64, "cell differs in a way", "cells differ in ways")))),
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

/// Loads a study file and plans its sweep `which`.
fn load_sweep(g: &Global, file: &Path, which: Option<&str>) -> Result<crate::check::SweepPlan, Error> {
    let search = SearchPath::new(&g.models, Some(file));
    let (world, mut diags) = loader::load(file, &search);
    if world.root_file.is_none() || diags.iter().any(|d| d.severity == diag::Severity::Error) {
        check_result(&world, &diags)?;
    }
    let (plan, more) = crate::check::sweep(&world, which);
    diags.extend(more);
    check_result(&world, &diags)?;
    plan.ok_or_else(|| Error::Internal(format!("the sweep of {} was checked without errors but not planned", file.display())))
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

fn cmd_optimize(g: &Global, file: &Path, out: &Path, a: &OptimizeArgs, which: Option<&str>, quiet: bool) -> Result<(), Error> {
    if a.starts > a.max_evals {
        return Err(Error::Usage(format!(
            "--starts {} is more than --max-evals {}: the starting designs are evaluations too; ask for fewer starts or a larger budget",
            a.starts, a.max_evals
        )));
    }
    let plan = load_sweep(g, file, which)?;
    let _lock = crate::output::lock_folder(out, &command_line())?;
    let seed = a.seed.unwrap_or_else(|| crate::sweep::optimize::default_seed(&plan));
    let opts = crate::sweep::optimize::Options { starts: a.starts, searches: a.searches, max_evals: a.max_evals, tol: a.tol, seed };
    let t = std::time::Instant::now();
    let outcome = crate::sweep::optimize::optimize(&plan, &opts);
    let seconds = t.elapsed().as_secs_f64();
    let paths = crate::sweep::optimize::write(&plan, &opts, &outcome, out).map_err(Error::Io)?;
    if !quiet {
        say(&crate::sweep::optimize::report(&plan, &outcome))?;
        let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
        eprintln!("{} in {seconds:.2} s; wrote {}", count(outcome.trace.len() as u64, "evaluation", "evaluations"), names.join(", "));
    }
    Ok(())
}

struct SweepArgs {
    limit: Option<u64>,
    shard: Option<(u64, u64)>,
    resume: bool,
    force: bool,
    quiet: bool,
}

fn cmd_sweep(g: &Global, file: &Path, out: &Path, a: &SweepArgs, which: Option<&str>) -> Result<(), Error> {
    let plan = load_sweep(g, file, which)?;
    // Held until the ranking is written: a second sweep into this folder would append its
    // rows to ours.
    let _lock = crate::output::lock_folder(out, &command_line())?;
    let interrupted = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = interrupted.clone();
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, std::sync::atomic::Ordering::SeqCst) {
            // The second Ctrl-C asks to stop at once; the rows on disk are a valid prefix and
            // the lock dies with the process.
            std::process::exit(crate::error::EXIT_INTERRUPTED as i32);
        }
        eprintln!("\ninterrupted: finishing the current wave (Ctrl-C again to stop at once)");
    });
    let progress = !a.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let opts = crate::sweep::RunOptions {
        limit: a.limit,
        shard: a.shard,
        resume: a.resume,
        force: a.force,
        progress,
        interrupted: interrupted.clone(),
    };
    let (start, end) = crate::sweep::run::range(plan.points, a.limit, a.shard);
    if !a.quiet {
        eprintln!(
            "sweep {}: {} in all; this run: points {start}..{end} ({}, {} s steps)",
            plan.name,
            count(plan.points, "point", "points"),
            count(plan.missions.len() as u64, "mission", "missions"),
            plan.step
        );
    }
    let sum = crate::sweep::run(&plan, out, &opts).map_err(Error::Io)?;
    if !a.quiet {
        let rate = sum.evaluated as f64 / sum.seconds.max(1e-9);
        eprintln!(
            "{} evaluated in {:.2} s ({rate:.0} points/s){}",
            count(sum.evaluated, "point", "points"),
            sum.seconds,
            if sum.resumed_from > sum.start { format!(", resumed at point {}", sum.resumed_from) } else { String::new() }
        );
        if sum.complete {
            eprintln!("{} feasible; wrote {}, {}", sum.feasible, out.join("points.csv").display(), out.join("ranking.csv").display());
        }
    }
    if !sum.complete {
        return Err(Error::Interrupted(format!(
            "stopped early: {} holds a valid partial result; continue with --resume",
            out.join("points.csv").display()
        )));
    }
    Ok(())
}

fn cmd_merge(out: &Path, shards: &[PathBuf], rank: Option<usize>, force: bool) -> Result<(), Error> {
    let _lock = crate::output::lock_folder(out, &command_line())?;
    let (rows, feasible) = crate::sweep::merge(shards, out, rank, force).map_err(Error::Io)?;
    say(&format!(
        "merged {}: {} ({feasible} feasible) into {}\n",
        count(shards.len() as u64, "shard", "shards"),
        count(rows, "point", "points"),
        out.join("points.csv").display()
    ))
}

fn cmd_plot(g: &Global, what: &PlotWhat) -> Result<(), Error> {
    let res = match what {
        PlotWhat::Hover { out } => {
            let search = SearchPath::new(&g.models, None);
            crate::figures::hover_analysis(out, &search)
        }
        PlotWhat::Missions { file, out } => {
            let search = SearchPath::new(&g.models, Some(file));
            let (world, mut diags) = loader::load(file, &search);
            if world.root_file.is_none() {
                check_result(&world, &diags)?;
            }
            // The missions as every plan sees them: checked once with the rest of the file.
            let mut cx = crate::check::Context::new(&world);
            diags.extend(cx.finish_diags());
            check_result(&world, &diags)?;
            if cx.missions.is_empty() {
                return Err(Error::study(format!("{} defines or imports no mission", file.display())));
            }
            crate::figures::mission_profiles(out, &cx.missions)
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
                say(&format!("wrote {}\n", p.display()))?;
            }
            Ok(())
        }
        Err(crate::figures::FigureError::Study(rendered)) => Err(Error::Study { rendered, message: None }),
        Err(e) if e.exit_code() == EXIT_STUDY => Err(Error::study(e.message())),
        Err(e) => Err(Error::Io(e.message().to_string())),
    }
}
