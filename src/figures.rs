//! The figures rdaa draws: the thesis's hover analysis, mission profiles, the
//! parallel-coordinates plots of a sweep and the convergence of an optimization. Data comes
//! from the model modules and results; drawing is `plot`'s job. Each figure is written as SVG
//! and PNG.

mod missions;
mod optimize;
mod sweep;

use std::path::{Path, PathBuf};

use crate::check::ModelFn;
use crate::loader::{self, SearchPath};
use crate::plot::{self, Legend, LineChart, Series, Style};

pub use missions::mission_profiles;
pub use optimize::optimize_plot;
pub use sweep::{sweep_plots, SweepOptions};

const W: u32 = 900;
const H: u32 = 600;

/// Why a figure could not be drawn; each kind has its exit code.
#[derive(Debug, Clone, PartialEq)]
pub enum FigureError {
    /// A model module or study has errors (exit 1); the text is the rendered diagnostics.
    Study(String),
    /// A missing or malformed input file, a bad option, or a failed write (exit 2).
    Io(String),
}

impl FigureError {
    pub fn exit_code(&self) -> u8 {
        match self {
            FigureError::Study(_) => 1,
            FigureError::Io(_) => 2,
        }
    }

    pub fn message(&self) -> &str {
        match self {
            FigureError::Study(m) | FigureError::Io(m) => m,
        }
    }
}

impl From<String> for FigureError {
    fn from(m: String) -> FigureError {
        FigureError::Io(m)
    }
}

impl From<&str> for FigureError {
    fn from(m: &str) -> FigureError {
        FigureError::Io(m.to_string())
    }
}

/// What a plot command wrote, and what the user should know about its input (a torn sweep,
/// rows left out), for stderr.
#[derive(Debug, Default)]
pub struct Drawn {
    pub paths: Vec<PathBuf>,
    pub warnings: Vec<String>,
}

/// Writes `name.svg` and `name.png` into `dir` (atomically, together).
fn write_figure(dir: &Path, name: &str, svg: String) -> Result<Vec<PathBuf>, String> {
    let png = plot::svg_to_png(&svg, 1.5)?;
    let (s, p) = (format!("{name}.svg"), format!("{name}.png"));
    crate::output::write_atomically(dir, &[(s.as_str(), svg.into_bytes()), (p.as_str(), png)])
}

/// A model module from the search path, compiled as a function of `inputs`. Its errors
/// (syntax, names, dimensions) are rendered as `rdaa check` renders them.
fn model_fn(id: &str, inputs: &[&str], search: &SearchPath) -> Result<ModelFn, FigureError> {
    let (world, diags) = loader::load_module(id, search);
    let render = |d: &[crate::diag::Diagnostic]| FigureError::Study(crate::diag::render(&world.sources, d));
    match world.models.get(id) {
        Some(m) if diags.is_empty() => ModelFn::new(&m.item, inputs).map_err(|d| render(&d)),
        _ => Err(render(&diags)),
    }
}

/// The thesis's hover analysis (App. F "POWER LOADING AND DISK LOADING"): power loading vs
/// disk loading, C_P vs C_T for k = 1 and 1.15 with C_d0 = 0.01, and figure of merit vs
/// C_T, for the printed rotor (R = 0.3 m, 4 blades, chord 0.08 m, 960 Kv at 12.6 V in
/// hover, rho = 1.2163894 kg/m^3), sweeping v_i from 0 to 50 m/s in steps of 0.0625.
pub fn hover_analysis(dir: &Path, search: &SearchPath) -> Result<Drawn, FigureError> {
    let rel = model_fn("thesis.hover_relations", &["radius", "v_i", "rho", "omega", "blades", "chord"], search)?;
    let speed = model_fn("thesis.rotor_speed", &["Kv", "battery", "radius", "a"], search)?;
    let mut scratch = Vec::new();
    let rpm_per_volt = 2.0 * std::f64::consts::PI / 60.0;
    let sp = speed.eval(&[960.0 * rpm_per_volt, 12.6, 0.3, 339.377285450868], &mut scratch);
    // The modules come from the search path, which the user controls: a module without the
    // outputs this figure needs is an error, not a crash.
    let missing = |m: &str, n: &str| format!("model `{m}` (on the search path) has no output `{n}`, which `plot hover` needs");
    let omega = sp[speed.output("omega").ok_or_else(|| missing("thesis.rotor_speed", "omega"))?];
    let col = |n: &str| rel.output(n).ok_or_else(|| missing("thesis.hover_relations", n));
    let (dl, pl, ct, cp, cp1, cp115, fm, fm1, fm115) = (
        col("disk_loading")?,
        col("power_loading")?,
        col("C_T")?,
        col("C_P")?,
        col("C_P_k1")?,
        col("C_P_k115")?,
        col("FM_simple")?,
        col("FM_k1")?,
        col("FM_k115")?,
    );
    let rows: Vec<Vec<f64>> = (0..=800).map(|i| rel.eval(&[0.3, i as f64 * 0.0625, 1.2163894, omega, 4.0, 0.08], &mut scratch)).collect();
    let pts = |x: usize, y: usize, ys: f64| rows.iter().map(|r| (r[x], r[y] * ys)).collect::<Vec<_>>();
    let mut out = Vec::new();
    let c1 = LineChart {
        title: "Power Loading (N/kW) vs Effective Disk Loading (N/m^2)".into(),
        x_label: "Effective Disk Loading (N/m^2)".into(),
        y_label: "Power Loading (N/kW)".into(),
        x_range: Some((300.0, 450.0)),
        y_range: Some((0.0, 100.0)),
        series: vec![Series::new("Ideal momentum theory, R = 0.3 m", pts(dl, pl, 1000.0))],
        legend: Legend::TopRight,
        ..LineChart::default()
    };
    out.extend(write_figure(dir, "hover_power_loading", plot::line_chart_svg(&c1, W, H))?);
    let c2 = LineChart {
        title: "Power Coefficient (C_P) vs Thrust Coefficient (C_T)".into(),
        x_label: "Thrust Coefficient (C_T)".into(),
        y_label: "Power Coefficient (C_P)".into(),
        x_range: Some((0.0, 0.01)),
        y_range: Some((0.0, rows.iter().filter(|r| r[ct] <= 0.01).map(|r| r[cp115]).fold(0.0f64, f64::max) * 1.1)),
        series: vec![
            Series { style: Style::Dashed, ..Series::new("Simplified Momentum Theory", pts(ct, cp, 1.0)) },
            Series {
                style: Style::Dotted,
                width: 2.5,
                ..Series::new("Modified Momentum Theory, k = 1, C_d0 = 0.01 (Ideal Losses)", pts(ct, cp1, 1.0))
            },
            Series::new("Modified Momentum Theory, k = 1.15, C_d0 = 0.01 (Non-Ideal Losses)", pts(ct, cp115, 1.0)),
        ],
        legend: Legend::TopLeft,
        ..LineChart::default()
    };
    out.extend(write_figure(dir, "hover_cp_vs_ct", plot::line_chart_svg(&c2, W, H))?);
    let c3 = LineChart {
        title: "Figure of Merit, FM vs Thrust Coefficient, C_T".into(),
        x_label: "Thrust Coefficient, C_T".into(),
        y_label: "Figure of Merit, FM".into(),
        x_range: Some((0.0, 0.025)),
        y_range: Some((0.0, 1.05)),
        series: vec![
            Series::new("Maximum FM = 1", pts(ct, fm, 1.0)),
            Series {
                style: Style::Dotted,
                width: 2.5,
                ..Series::new("Modified Momentum Theory, k = 1, C_d0 = 0.01 (Ideal Losses)", pts(ct, fm1, 1.0))
            },
            Series::new("Modified Momentum Theory, k = 1.15, C_d0 = 0.01 (Non-Ideal Losses)", pts(ct, fm115, 1.0)),
            Series {
                style: Style::Dashed,
                color: Some("#555555".into()),
                ..Series::new("FM = 1/k", vec![(0.0, 1.0 / 1.15), (0.025, 1.0 / 1.15)])
            },
        ],
        legend: Legend::BottomRight,
        ..LineChart::default()
    };
    out.extend(write_figure(dir, "hover_figure_of_merit", plot::line_chart_svg(&c3, W, H))?);
    Ok(Drawn { paths: out, warnings: Vec::new() })
}
