//! Studies: `run PIPELINE on GEOMETRIES over MISSIONS` lines become cases, each one program
//! (a pipeline compiled for one geometry) run over one mission.

use std::collections::HashMap;

use crate::check::expr::{closest, Departure};
use crate::check::mission::{integrator_step, MissionData};
use crate::check::pipeline::{self, OutputSpec, PipelineGraph, Program};
use crate::check::require::{self, StudyRequires};
use crate::check::{geometry, Context};
use crate::diag::{Diagnostic, Span};
use crate::syntax::ast;

/// One row group of the tables: a program over a mission.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Case {
    /// The pipeline's name.
    pub case: String,
    /// The geometry, with its overrides when it has some (`point_mass{fuel_litres=0.001}`),
    /// so that variants of one geometry are told apart.
    pub geometry: String,
    pub mission: usize,
    pub program: usize,
}

/// A checked study, ready to execute.
pub struct Study {
    pub name: String,
    pub title: String,
    pub step: f64,
    pub programs: Vec<Program>,
    pub missions: Vec<MissionData>,
    pub cases: Vec<Case>,
    pub departures: Vec<Departure>,
    pub graphs: Vec<PipelineGraph>,
    /// The study's own `require`s, compiled per program.
    pub requires: StudyRequires,
}

/// Plans the study named `which` (or the only one); None when the world has none to plan or
/// it has errors (reported to `cx`).
pub fn plan(cx: &mut Context, which: Option<&str>) -> Option<Study> {
    let world = cx.world;
    let study = select(cx, which)?;
    let s = &study.item;
    let step = integrator_step(cx, s.step.as_ref(), "study", &s.name);
    if s.runs.is_empty() {
        cx.diags.push(
            Diagnostic::error("E0474", format!("study `{}` runs nothing", s.name.name))
                .at(s.name.span)
                .hint("add `run <pipeline> on <geometries> over <missions>`"),
        );
    }
    let mut programs: Vec<Program> = Vec::new();
    let mut cases = Vec::new();
    let mut graphs: Vec<PipelineGraph> = Vec::new();
    // Each (pipeline, geometry as shown) once: a second one would make rows nobody can tell apart.
    let mut case_names: HashMap<(String, String), Span> = HashMap::new();
    for run in &s.runs {
        let Some(pipe) = world.pipeline(&run.pipeline.name) else {
            let names: Vec<String> = world.pipelines.iter().map(|p| p.item.name.name.clone()).collect();
            let mut d = Diagnostic::error("E0475", format!("unknown pipeline `{}`", run.pipeline.name)).at(run.pipeline.span);
            if let Some(c) = closest(&run.pipeline.name, names.iter()) {
                d = d.hint(format!("did you mean `{c}`?"));
            }
            cx.diags.push(d);
            continue;
        };
        let mission_idx: Vec<usize> = run.missions.iter().filter_map(|m| cx.run_mission(m, step)).collect();
        for gref in &run.geometries {
            let mut diags = Vec::new();
            let def = geometry::resolve(world, &gref.name, &gref.overrides, &mut diags);
            cx.absorb(diags, Vec::new());
            let Some(def) = def else { continue };
            let shown = geometry::display_name(world, &def);
            let span = gref.overrides.last().map_or(gref.name.span, |o| gref.name.span.to(o.value.span));
            if let Some(first) = case_names.insert((pipe.item.name.name.clone(), shown.clone()), span) {
                cx.diags.push(
                    Diagnostic::error("E0478", format!("`{}` runs on geometry `{shown}` twice", pipe.item.name.name))
                        .at(span)
                        .note(first, "first here")
                        .hint("each case must be told apart in the tables: remove one, or give it different overrides"),
                );
                continue;
            }
            let runs_over: Vec<&MissionData> = mission_idx.iter().map(|&i| &cx.missions[i]).collect();
            let c = pipeline::compile_for(cx, &pipe.item, &def, &[], &runs_over);
            cx.absorb(c.diags, c.departures);
            if let Some(g) = c.graph {
                if !graphs.iter().any(|x| x.name == g.name) {
                    graphs.push(g);
                }
            }
            if let Some(mut p) = c.program {
                p.rk4 = s.rk4;
                programs.push(p);
                for &mi in &mission_idx {
                    cases.push(Case {
                        case: pipe.item.name.name.clone(),
                        geometry: shown.clone(),
                        mission: mi,
                        program: programs.len() - 1,
                    });
                }
            }
        }
    }
    check_output_dims(cx, &programs);
    let requires = require::study(cx, s, &programs);
    Some(Study {
        name: s.name.name.clone(),
        title: s.title.as_ref().map(|t| t.value.clone()).unwrap_or_default(),
        step: step.unwrap_or(1.0),
        programs,
        missions: cx.missions.clone(),
        cases,
        departures: cx.departures(),
        graphs,
        requires,
    })
}

/// The study to plan: the one named, or the only one; None (and no error) without studies.
fn select<'w>(cx: &mut Context<'w>, which: Option<&str>) -> Option<&'w crate::loader::Sourced<ast::Study>> {
    let studies = &cx.world.studies;
    match (which, studies.len()) {
        (None, 0) => None,
        (None, 1) => Some(&studies[0]),
        (None, _) => {
            let names: Vec<&str> = studies.iter().map(|s| s.item.name.name.as_str()).collect();
            cx.diags.push(
                Diagnostic::error("E0470", format!("the file defines {} studies; choose one with --study", names.len()))
                    .hint(format!("studies: {}", names.join(", "))),
            );
            None
        }
        (Some(n), _) => {
            let found = studies.iter().find(|s| s.item.name.name == n);
            if found.is_none() {
                let names: Vec<String> = studies.iter().map(|s| s.item.name.name.clone()).collect();
                let d = Diagnostic::error("E0471", format!("no study named `{}`", n));
                cx.diags.push(match closest(n, names.iter()) {
                    Some(c) => d.hint(format!("did you mean `{c}`?")),
                    None if names.is_empty() => d.hint("the file defines no study"),
                    None => d.hint(format!("studies: {}", names.join(", "))),
                });
            }
            found
        }
    }
}

/// One column per output name: its dimension must agree across pipelines (E0453).
fn check_output_dims(cx: &mut Context, programs: &[Program]) {
    let mut seen: HashMap<&str, &OutputSpec> = HashMap::new();
    for p in programs {
        for o in &p.outputs {
            match seen.get(o.name.as_str()) {
                Some(x) if x.dim != o.dim => cx.diags.push(
                    Diagnostic::error("E0453", format!("output `{}` is {} here but {} in another pipeline", o.name, o.dim, x.dim))
                        .at(o.span)
                        .note(x.span, "first defined here")
                        .hint("outputs of the same name share one column; rename one of them"),
                ),
                Some(_) => {}
                None => {
                    seen.insert(&o.name, o);
                }
            }
        }
    }
}
