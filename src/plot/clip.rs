//! Clipping polylines to a box (Liang–Barsky), for series drawn inside a chart's frame and for
//! testing whether a label would sit on a line.

/// Which box edge a clipped end lies on (so it can be set exactly, not interpolated).
#[derive(Clone, Copy)]
pub(crate) enum Edge {
    None,
    X(f64),
    Y(f64),
}

/// Liang–Barsky: the part of segment p→q inside the box, as parameters (t0, t1) in [0, 1]
/// with the edges they were cut at.
pub(crate) fn clip_segment(p: (f64, f64), q: (f64, f64), b: (f64, f64, f64, f64)) -> Option<(f64, Edge, f64, Edge)> {
    let (xmin, xmax, ymin, ymax) = b;
    let dx = q.0 - p.0;
    let dy = q.1 - p.1;
    let (mut t0, mut e0) = (0.0f64, Edge::None);
    let (mut t1, mut e1) = (1.0f64, Edge::None);
    for (pk, qk, edge) in [
        (-dx, p.0 - xmin, Edge::X(xmin)),
        (dx, xmax - p.0, Edge::X(xmax)),
        (-dy, p.1 - ymin, Edge::Y(ymin)),
        (dy, ymax - p.1, Edge::Y(ymax)),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let r = qk / pk;
            if pk < 0.0 {
                if r > t0 {
                    (t0, e0) = (r, edge);
                }
            } else if r < t1 {
                (t1, e1) = (r, edge);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    if t0.is_finite() && t1.is_finite() {
        Some((t0, e0, t1, e1))
    } else {
        None
    }
}

/// The point at parameter `t` on p→q, exactly on `edge` when it was cut there, kept in the box.
fn point_at(p: (f64, f64), q: (f64, f64), t: f64, edge: Edge, b: (f64, f64, f64, f64)) -> (f64, f64) {
    let lerp = |a: f64, c: f64| a + (c - a) * t;
    let (x, y) = match edge {
        Edge::None => return if t <= 0.0 { p } else { q },
        Edge::X(x) => (x, lerp(p.1, q.1)),
        Edge::Y(y) => (lerp(p.0, q.0), y),
    };
    (x.clamp(b.0, b.1), y.clamp(b.2, b.3))
}

/// Splits `points` into polylines inside the box: non-finite points break the line, segments
/// are clipped to the box, and a line leaving and re-entering the box becomes two polylines.
pub(crate) fn clipped_runs(points: &[(f64, f64)], b: (f64, f64, f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let flush = |run: &mut Vec<(f64, f64)>, runs: &mut Vec<Vec<(f64, f64)>>| {
        if run.len() >= 2 {
            runs.push(std::mem::take(run));
        } else {
            run.clear();
        }
    };
    for w in points.windows(2) {
        let (p, q) = (w[0], w[1]);
        if !(finite(&p) && finite(&q)) {
            flush(&mut run, &mut runs);
            continue;
        }
        match clip_segment(p, q, b) {
            None => flush(&mut run, &mut runs),
            Some((t0, e0, t1, e1)) => {
                let a = point_at(p, q, t0, e0, b);
                let e = point_at(p, q, t1, e1, b);
                if t0 > 0.0 || run.is_empty() {
                    flush(&mut run, &mut runs);
                    run.push(a);
                }
                run.push(e);
                if t1 < 1.0 {
                    flush(&mut run, &mut runs);
                }
            }
        }
    }
    flush(&mut run, &mut runs);
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_splits_and_trims() {
        let b = (0.0, 10.0, 0.0, 10.0);
        // Inside, out through the top, back in: two runs, each ending/starting on the edge.
        let pts = [(1.0, 1.0), (2.0, 5.0), (3.0, 20.0), (4.0, 5.0), (5.0, 1.0)];
        let runs = clipped_runs(&pts, b);
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0][0], (1.0, 1.0));
        let end = runs[0].last().unwrap();
        assert!((end.1 - 10.0).abs() < 1e-12);
        let start = runs[1][0];
        assert!((start.1 - 10.0).abs() < 1e-12);
        assert_eq!(*runs[1].last().unwrap(), (5.0, 1.0));
        // Entirely outside: nothing.
        assert!(clipped_runs(&[(20.0, 20.0), (30.0, 30.0)], b).is_empty());
        // Crossing the box from far outside: one segment from edge to edge.
        let r = clipped_runs(&[(-1e300, 5.0), (1e300, 5.0)], b);
        assert_eq!(r, vec![vec![(0.0, 5.0), (10.0, 5.0)]]);
    }

    #[test]
    fn non_finite_points_break_the_line() {
        let b = (0.0, 10.0, 0.0, 10.0);
        let pts = [(1.0, 1.0), (2.0, 2.0), (f64::NAN, 3.0), (4.0, 4.0), (5.0, f64::INFINITY), (6.0, 6.0), (7.0, 7.0)];
        let runs = clipped_runs(&pts, b);
        assert_eq!(runs, vec![vec![(1.0, 1.0), (2.0, 2.0)], vec![(6.0, 6.0), (7.0, 7.0)]]);
    }
}
