//! Mission profiles: altitude against distance over the ground and against time, the legs
//! numbered on both and listed in a table, all in SI units.

use std::path::Path;

use super::{write_figure, Drawn, FigureError};
use crate::check::MissionData;
use crate::plot::{self, Annotation, Legend, LineChart, Series, Stacked, Table};

/// Above this many legs the legs are not numbered on the panels, and the table lists only
/// the first ones: a figure has room for about this many labels.
const MAX_LABELLED_LEGS: usize = 30;
const WIDTH: u32 = 1000;
const PANEL_HEIGHT: u32 = 320;

/// One figure per mission.
pub fn mission_profiles(dir: &Path, missions: &[MissionData]) -> Result<Drawn, FigureError> {
    let mut drawn = Drawn::default();
    for m in missions {
        let svg = plot::stacked_svg(&profile(m), WIDTH);
        drawn.paths.extend(write_figure(dir, &format!("mission_{}", m.name), svg)?);
    }
    Ok(drawn)
}

fn profile(m: &MissionData) -> Stacked {
    let z0 = m.legs.first().map_or(0.0, |l| l.z_start);
    // Distance over the ground and time at the end of each leg.
    let (mut s, mut t) = (0.0, 0.0);
    let mut by_distance = vec![(0.0, z0)];
    let mut by_time = vec![(0.0, z0)];
    let mut mids = Vec::new();
    for l in &m.legs {
        let (s0, t0) = (s, t);
        s += l.horizontal;
        // An uncapped `hover until` has no planned end: it is drawn as an instant.
        t += if l.duration.is_finite() { l.duration } else { 0.0 };
        by_distance.push((s, l.z_end));
        by_time.push((t, l.z_end));
        mids.push(((s0 + s) / 2.0, (t0 + t) / 2.0, (l.z_start + l.z_end) / 2.0));
    }
    let km = s >= 5000.0;
    let scale = if km { 1e-3 } else { 1.0 };
    let by_distance: Vec<(f64, f64)> = by_distance.into_iter().map(|(x, z)| (x * scale, z)).collect();
    let labelled = m.legs.len() <= MAX_LABELLED_LEGS;
    let numbers = |x: &dyn Fn(&(f64, f64, f64)) -> f64| -> Vec<Annotation> {
        if !labelled {
            return Vec::new();
        }
        mids.iter().enumerate().map(|(i, p)| Annotation { x: x(p), y: p.2, text: (i + 1).to_string() }).collect()
    };
    let zs = by_time.iter().map(|p| p.1);
    let (zmin, zmax) = zs.fold((0.0f64, 0.0f64), |(a, b), z| (a.min(z), b.max(z)));
    let y_range = Some((zmin, zmin + (zmax - zmin).max(1.0) * 1.2));
    let markers = m.legs.len() <= 500;
    let line = |pts| vec![Series { markers, width: 2.0, ..Series::new("", pts) }];
    // How much steeper a climb looks than it is: the panel's pixels per metre up over its
    // pixels per metre along (the plot area is about 0.88 of the width and 0.7 of the height).
    let exaggeration = (0.7 * PANEL_HEIGHT as f64 / (1.2 * (zmax - zmin).max(1.0))) / (0.88 * WIDTH as f64 / s.max(1.0));
    let distance_title = if exaggeration >= 2.0 {
        format!("Altitude against distance over the ground (vertical scale exaggerated about {}x)", two_digits(exaggeration))
    } else {
        "Altitude against distance over the ground".to_string()
    };
    let distance = LineChart {
        title: distance_title,
        x_label: if km { "Distance over the ground (km)".into() } else { "Distance over the ground (m)".into() },
        y_label: "Altitude (m)".into(),
        x_range: Some((0.0, (s * scale).max(1.0 * scale))),
        y_range,
        series: line(by_distance),
        legend: Legend::None,
        annotations: numbers(&|p| p.0 * scale),
        ..LineChart::default()
    };
    let time = LineChart {
        title: "Altitude against time".into(),
        x_label: "Time (s)".into(),
        y_label: "Altitude (m)".into(),
        x_range: Some((0.0, t.max(1.0))),
        y_range,
        series: line(by_time),
        legend: Legend::None,
        annotations: numbers(&|p| p.1),
        ..LineChart::default()
    };
    let title = if m.title.is_empty() { format!("Mission profile: {}", m.name) } else { format!("Mission profile: {}", m.title) };
    let legs = if m.legs.len() == 1 { "1 leg".to_string() } else { format!("{} legs", m.legs.len()) };
    let length = if km { format!("{} km", round2(s / 1000.0)) } else { format!("{} m", round2(s)) };
    let title = format!("{title} ({legs}, {length} over the ground, {} s)", round2(t));
    // A mission that never moves over the ground has nothing to show against distance.
    let panels = if s > 0.0 { vec![distance, time] } else { vec![time] };
    Stacked { title, panels, panel_height: PANEL_HEIGHT, table: leg_table(m) }
}

fn leg_table(m: &MissionData) -> Table {
    let header =
        ["#", "leg", "kind", "duration (s)", "over ground (m)", "altitude (m)", "climb rate (m/s)", "speed (m/s)", "path angle (deg)"];
    let rows = m
        .legs
        .iter()
        .take(MAX_LABELLED_LEGS)
        .enumerate()
        .map(|(i, l)| {
            vec![
                (i + 1).to_string(),
                if l.label.is_empty() { format!("leg {}", l.index) } else { l.label.clone() },
                l.kind.name().to_string(),
                round2(l.duration),
                round2(l.horizontal),
                format!("{} to {}", round2(l.z_start), round2(l.z_end)),
                round2(l.vrate),
                round2(l.speed),
                round2(l.fpa.to_degrees()),
            ]
        })
        .collect();
    let more = m.legs.len().saturating_sub(MAX_LABELLED_LEGS);
    let note = if more > 0 {
        format!("and {more} more legs (the panels number the legs of missions of up to {MAX_LABELLED_LEGS} legs)")
    } else {
        String::new()
    };
    Table {
        header: header.iter().map(|h| h.to_string()).collect(),
        numeric: vec![true, false, false, true, true, false, true, true, true],
        rows,
        note,
    }
}

/// Four significant digits at most, without trailing zeros (legs are printed to the metre
/// and second they were given in).
fn round2(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    let digits = if x.abs() >= 1000.0 {
        0
    } else if x.abs() >= 100.0 {
        1
    } else {
        2
    };
    let s = format!("{x:.digits$}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// `x` rounded to two significant digits (an estimate, not a measurement).
fn two_digits(x: f64) -> String {
    let mag = 10f64.powi(x.abs().log10().floor() as i32 - 1);
    round2((x / mag).round() * mag)
}
