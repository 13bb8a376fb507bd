//! Legs that end on an event (`hover until ...`) whose condition never held within their
//! cap: a run-time error (E0727) located at the condition, naming the case and the leg.
//! Such a case stops at that leg, and its later rows and mission outputs are NaN.

use crate::check::Study;
use crate::diag::{Diagnostic, Sources};
use crate::exec::CaseResult;

/// At most this many cases are reported: the first few say what is wrong.
const MAX_REPORTS: usize = 5;

/// E0727 for each case stopped by a leg whose condition never held.
pub fn check(study: &Study, results: &[CaseResult], sources: &Sources) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    for (case, r) in study.cases.iter().zip(results) {
        let Some(li) = r.unended else { continue };
        if out.len() == MAX_REPORTS {
            break;
        }
        let m = &study.missions[case.mission];
        let leg = &m.legs[li];
        let Some(ev) = &leg.event else { continue };
        let cap = if leg.duration.is_finite() {
            format!("within its {} s", leg.duration)
        } else {
            format!("within the mission's budget of {:.0e} steps", crate::check::mission::MAX_MISSION_STEPS)
        };
        let condition = sources.text(ev.condition.span).trim().to_string();
        out.push(
            Diagnostic::error(
                "E0727",
                format!(
                    "leg {} ({}) of mission `{}` never ended in case {} / {} / {}",
                    leg.index,
                    leg.kind.name(),
                    m.name,
                    case.case,
                    case.geometry,
                    m.name
                ),
            )
            .at(ev.condition.span)
            .label(format!("`{condition}` did not hold {cap}"))
            .hint("give the leg a longer `within` time, or check the condition can be met (its rows and the mission's outputs are NaN)"),
        );
    }
    out
}
