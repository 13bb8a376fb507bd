//! Event-ended legs (`hover until charge <= 0.2 * capacity`). Missions are checked apart from
//! pipelines, so each `until` condition is compiled for every pipeline that runs its
//! mission, in that pipeline's scope (states, stage outputs, lets, `geometry.*`, `leg.*`),
//! into a bool slot that the executor reads after each step.

use crate::check::expr::{show_ty, Builder, Scope, Ty};
use crate::check::mission::{MissionData, WIND_FIELDS};
use crate::diag::Diagnostic;
use crate::syntax::ast;

/// The slot that holds one leg's `until` condition in one program.
#[derive(Clone, Debug)]
pub struct EventSlot {
    pub mission: String,
    /// The leg's position in the mission (from 0).
    pub leg: usize,
    pub slot: u32,
}

/// The slot of leg `leg` (from 0) of mission `mission` in `events`, if it has one.
pub fn slot_of(events: &[EventSlot], mission: &str, leg: usize) -> Option<u32> {
    events.iter().find(|e| e.leg == leg && e.mission == mission).map(|e| e.slot)
}

/// Compiles the conditions of `missions` for `pipe`: a condition must be a bool (E0724), and
/// an error in it says which pipeline it was read in.
pub fn compile(b: &mut Builder, scope: &Scope, pipe: &ast::Pipeline, missions: &[&MissionData]) -> Vec<EventSlot> {
    let mut out: Vec<EventSlot> = Vec::new();
    for m in missions {
        if out.iter().any(|e| e.mission == m.name) {
            continue;
        }
        for (i, leg) in m.legs.iter().enumerate() {
            let Some(ev) = &leg.event else { continue };
            let before = b.diags.len();
            let v = b.expr(&ev.condition, scope);
            let note = format!("the condition is read in pipeline `{}`, which runs over mission `{}`", pipe.name.name, m.name);
            for d in &mut b.diags[before..] {
                *d = d.clone().note(pipe.name.span, note.clone());
            }
            let Some(v) = v else { continue };
            if v.ty != Ty::Bool {
                b.error(
                    Diagnostic::error("E0724", format!("the `until` condition of leg {} is not a condition", i + 1))
                        .at(ev.condition.span)
                        .label(format!("this is {}", show_ty(&v.ty)))
                        .note(pipe.name.span, note)
                        .hint("write a comparison, e.g. `until charge <= 0.2 * capacity`"),
                );
                continue;
            }
            out.push(EventSlot { mission: m.name.clone(), leg: i, slot: b.slot(v) });
        }
    }
    out
}

/// Whether `text` (a pipeline's source, or a condition's) may name a wind quantity of
/// `leg.*`. A text search, not a walk over the expressions: it can only err towards giving
/// the pipeline slots it does not read, and it sees every kind of expression.
pub fn may_read_wind(text: &str) -> bool {
    WIND_FIELDS.iter().any(|(n, _, _)| text.contains(n))
}
