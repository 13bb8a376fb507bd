//! Missions: waypoints and leg times become legs with their derived quantities (length,
//! speed, vertical rate, flight-path angle), the values the `leg.*` slots take.

use crate::check::expr::{fits, show_ty, Builder, Departure, Scope};
use crate::diag::{Diagnostic, Span};
use crate::syntax::ast::{self, Expr, LegKind};
use crate::units::{Dim, Ratio};

/// The quantities `leg.*` offers, their dimensions (m, kg, s exponents) and meaning.
pub const LEG_FIELDS: &[(&str, [i32; 3], &str)] = &[
    ("duration", [0, 0, 1], "leg time"),
    ("length", [1, 0, 0], "distance flown (waypoint distance unless `length` is given)"),
    ("speed", [1, 0, -1], "length / duration"),
    ("vrate", [1, 0, -1], "vertical rate dz / duration (negative when descending)"),
    ("dx", [1, 0, 0], "x change"),
    ("dy", [1, 0, 0], "y change"),
    ("dz", [1, 0, 0], "altitude change"),
    ("horizontal", [1, 0, 0], "horizontal distance between the waypoints"),
    ("fpa", [0, 0, 0], "flight-path angle atan2(dz, horizontal), radians (0 when hovering)"),
    ("z_start", [1, 0, 0], "altitude at the start"),
    ("z_end", [1, 0, 0], "altitude at the end"),
    ("index", [0, 0, 0], "leg number, from 1"),
];
/// Boolean leg flags, after [`LEG_FIELDS`] in the slot order.
pub const LEG_FLAGS: &[&str] = &["is_climb", "is_descend", "is_cruise", "is_hover"];

#[derive(Clone, Debug, serde::Serialize)]
pub struct LegData {
    pub index: usize,
    pub kind: LegKind,
    pub label: String,
    pub duration: f64,
    pub length: f64,
    pub length_overridden: bool,
    pub speed: f64,
    pub vrate: f64,
    pub dx: f64,
    pub dy: f64,
    pub dz: f64,
    pub horizontal: f64,
    pub fpa: f64,
    pub x_start: f64,
    pub x_end: f64,
    pub z_start: f64,
    pub z_end: f64,
}

impl LegData {
    /// Values in the slot order of [`LEG_FIELDS`] then [`LEG_FLAGS`].
    pub fn values(&self) -> Vec<f64> {
        let f = |b: bool| if b { 1.0 } else { 0.0 };
        vec![
            self.duration,
            self.length,
            self.speed,
            self.vrate,
            self.dx,
            self.dy,
            self.dz,
            self.horizontal,
            self.fpa,
            self.z_start,
            self.z_end,
            self.index as f64,
            f(self.kind == LegKind::Climb),
            f(self.kind == LegKind::Descend),
            f(self.kind == LegKind::Cruise),
            f(self.kind == LegKind::Hover),
        ]
    }
}

/// The most Euler steps one mission may take: far beyond any preliminary-design need, and a
/// run stays within minutes per case.
pub const MAX_MISSION_STEPS: f64 = 1e9;

/// E0477 when `m` at step `dt` would take more than [`MAX_MISSION_STEPS`] steps (or an
/// uncountable number), reported at `at` (where the study or sweep names the mission).
pub fn check_step_count(m: &MissionData, dt: f64, at: Span, diags: &mut Vec<Diagnostic>) {
    let steps: f64 = m.legs.iter().map(|l| (l.duration / dt).ceil().max(1.0)).sum();
    if !(steps <= MAX_MISSION_STEPS) {
        diags.push(
            Diagnostic::error("E0477", format!("mission `{}` would take {steps:.3e} steps of {dt} s", m.name))
                .at(at)
                .label(format!("at most {MAX_MISSION_STEPS:.0e} steps per mission"))
                .hint("use a longer integrator step, or shorter legs"),
        );
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct MissionData {
    pub name: String,
    pub title: String,
    pub legs: Vec<LegData>,
}

pub fn dim3(e: [i32; 3]) -> Dim {
    let mut d = Dim::NONE;
    for (x, k) in d.0.iter_mut().zip(e) {
        *x = Ratio::int(k);
    }
    d
}

pub fn const_expr(b: &mut Builder, e: &Expr, want: Dim, what: &str) -> Option<f64> {
    let v = b.expr(e, &Scope::default())?;
    if !fits(&v.ty, &want) {
        b.error(
            Diagnostic::error("E0401", format!("{what} must be {want}, found {}", show_ty(&v.ty)))
                .at(e.span)
                .label(format!("this is {}", show_ty(&v.ty))),
        );
        return None;
    }
    let x = v.const_value()?;
    if !x.is_finite() {
        b.error(Diagnostic::error("E0402", format!("{what} is not a finite number")).at(e.span).label(format!("evaluates to {x}")));
        return None;
    }
    Some(x)
}

/// Checks a mission and derives its legs; its dimension departures (if any) go to
/// `departures`. None when an error was reported.
pub fn derive(m: &ast::Mission, diags: &mut Vec<Diagnostic>, departures: &mut Vec<Departure>) -> Option<MissionData> {
    let mut b = Builder::default();
    let length = Dim::base(0);
    let time = Dim::base(2);
    let point = |b: &mut Builder, p: &ast::Point| -> Option<[f64; 3]> {
        let c: Vec<Option<f64>> = p.coords.iter().map(|e| const_expr(b, e, length, "a waypoint coordinate")).collect();
        let c: Vec<f64> = c.into_iter().collect::<Option<Vec<_>>>()?;
        Some(if c.len() == 2 { [c[0], 0.0, c[1]] } else { [c[0], c[1], c[2]] })
    };
    let mut at = point(&mut b, &m.start);
    let mut legs = Vec::new();
    if m.legs.is_empty() {
        b.error(
            Diagnostic::error("E0403", format!("mission `{}` has no legs", m.name.name))
                .at(m.name.span)
                .hint("add legs such as `climb to (0 m, 0 m, 250 ft) in 1 min`"),
        );
    }
    for (i, leg) in m.legs.iter().enumerate() {
        let dur = const_expr(&mut b, &leg.duration, time, "a leg duration");
        if let Some(d) = dur {
            if d <= 0.0 {
                b.error(Diagnostic::error("E0404", "a leg must last longer than zero").at(leg.duration.span).label(format!("{d} s")));
            }
        }
        let to = match &leg.to {
            Some(p) => point(&mut b, p),
            None => at,
        };
        let len_override = leg.length.as_ref().map(|e| (const_expr(&mut b, e, length, "a leg length"), e.span));
        let (Some(from), Some(to), Some(dur)) = (at, to, dur) else {
            at = None;
            continue;
        };
        let (dx, dy, dz) = (to[0] - from[0], to[1] - from[1], to[2] - from[2]);
        let horizontal = (dx * dx + dy * dy).sqrt();
        let dist = (dx * dx + dy * dy + dz * dz).sqrt();
        let kind_ok = match leg.kind {
            LegKind::Climb => dz > 0.0,
            LegKind::Descend => dz < 0.0,
            LegKind::Cruise => dz == 0.0 && horizontal > 0.0,
            LegKind::Hover => true,
        };
        if !kind_ok {
            let why = match leg.kind {
                LegKind::Climb => format!("a climb must gain altitude, this leg changes z by {dz} m"),
                LegKind::Descend => format!("a descent must lose altitude, this leg changes z by {dz} m"),
                _ if dz != 0.0 => format!("a cruise is level flight, this leg changes z by {dz} m"),
                _ => "a cruise must move horizontally; use `hover ... for <time>` to stay in place".into(),
            };
            b.error(
                Diagnostic::error("E0405", format!("leg {} is not a {}", i + 1, leg.kind.name()))
                    .at(leg.span)
                    .label(why)
                    .hint("the leg kind must match its waypoints: climb (dz > 0), descend (dz < 0), cruise (level), hover (no motion)"),
            );
        }
        let (len, overridden) = match len_override {
            Some((Some(l), span)) => {
                if l < 0.0 {
                    b.error(Diagnostic::error("E0406", "a leg length cannot be negative").at(span));
                }
                (l, true)
            }
            Some((None, _)) => (dist, true),
            None => (dist, false),
        };
        legs.push(LegData {
            index: i + 1,
            kind: leg.kind,
            label: leg.label.as_ref().map(|s| s.value.clone()).unwrap_or_default(),
            duration: dur,
            length: len,
            length_overridden: overridden,
            speed: len / dur,
            vrate: dz / dur,
            dx,
            dy,
            dz,
            horizontal,
            fpa: dz.atan2(horizontal),
            x_start: from[0],
            x_end: to[0],
            z_start: from[2],
            z_end: to[2],
        });
        at = Some(to);
    }
    let ok = b.diags.is_empty();
    diags.append(&mut b.diags);
    departures.append(&mut b.departures);
    ok.then(|| MissionData { name: m.name.name.clone(), title: m.title.as_ref().map(|t| t.value.clone()).unwrap_or_default(), legs })
}

/// The integrator step of a study or a sweep (`what`, named `name`): a positive time (E0472
/// when missing, E0401 when not a time, E0473 when not positive).
pub fn integrator_step(cx: &mut crate::check::Context, step: Option<&Expr>, what: &str, name: &ast::Ident) -> Option<f64> {
    let mut b = cx.builder();
    let step = match step {
        Some(e) => const_expr(&mut b, e, Dim::base(2), "the integrator step").filter(|st| {
            if *st <= 0.0 {
                b.error(Diagnostic::error("E0473", "the integrator step must be positive").at(e.span));
            }
            *st > 0.0
        }),
        None => {
            b.error(
                Diagnostic::error("E0472", format!("{what} `{}` has no integrator", name.name))
                    .at(name.span)
                    .hint("add `integrator euler step 1 s`"),
            );
            None
        }
    };
    cx.absorb(b.diags, b.departures);
    step
}
