//! Placing text labels next to the points they name without covering the plotted lines or
//! each other: candidate positions around the point, nearest first, and the first free one
//! wins. The search is deterministic, so the same figure always gets the same layout.

use super::clip::clip_segment;

/// An axis-aligned box in pixels: (x0, y0, x1, y1).
pub(crate) type Rect = (f64, f64, f64, f64);

pub(crate) struct Placer {
    /// Where labels may go (the plot frame).
    bounds: Rect,
    /// Line segments in pixels that a label must not cover.
    segments: Vec<((f64, f64), (f64, f64))>,
    placed: Vec<Rect>,
}

/// Offsets from the point, nearest first; each direction is (dx, dy) of the box's near edge.
const RINGS: [f64; 7] = [6.0, 14.0, 24.0, 36.0, 50.0, 68.0, 90.0];
const DIRECTIONS: [(f64, f64); 8] = [(0.0, -1.0), (0.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (1.0, 0.0), (-1.0, 0.0)];

impl Placer {
    pub(crate) fn new(bounds: Rect) -> Placer {
        Placer { bounds, segments: Vec::new(), placed: Vec::new() }
    }

    /// Lines (pixel polylines) that labels keep off.
    pub(crate) fn avoid_polyline(&mut self, pts: &[(f64, f64)]) {
        self.segments.extend(pts.windows(2).map(|w| (w[0], w[1])));
    }

    /// Keeps labels off a box that is already drawn (a legend).
    pub(crate) fn avoid_box(&mut self, b: Rect) {
        self.placed.push(b);
    }

    fn is_free(&self, b: Rect) -> bool {
        let inside = b.0 >= self.bounds.0 && b.1 >= self.bounds.1 && b.2 <= self.bounds.2 && b.3 <= self.bounds.3;
        inside
            && self.placed.iter().all(|p| b.2 <= p.0 || b.0 >= p.2 || b.3 <= p.1 || b.1 >= p.3)
            && self.segments.iter().all(|&(p, q)| clip_segment(p, q, (b.0, b.2, b.1, b.3)).is_none())
    }

    /// The box (`w` × `h`) for a label naming `anchor`: the nearest free candidate, or when
    /// every one is taken, the one just above the point kept inside the bounds.
    pub(crate) fn place(&mut self, anchor: (f64, f64), w: f64, h: f64) -> Rect {
        let boxed = |(dx, dy): (f64, f64), r: f64| -> Rect {
            let cx = anchor.0 + dx * (r + w / 2.0) * if dy == 0.0 { 1.0 } else { 0.6 };
            let cy = anchor.1 + dy * (r + h / 2.0);
            (cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0)
        };
        let found =
            RINGS.iter().flat_map(|&r| DIRECTIONS.iter().map(move |&d| (d, r))).map(|(d, r)| boxed(d, r)).find(|&b| self.is_free(b));
        let b = found.unwrap_or_else(|| {
            let b = boxed((0.0, -1.0), RINGS[0]);
            let dx = (self.bounds.0 - b.0).max(0.0) - (b.2 - self.bounds.2).max(0.0);
            let dy = (self.bounds.1 - b.1).max(0.0) - (b.3 - self.bounds.3).max(0.0);
            (b.0 + dx, b.1 + dy, b.2 + dx, b.3 + dy)
        });
        self.placed.push(b);
        b
    }
}

/// The point of `b` nearest to `p` (where a leader line from `p` meets the label).
pub(crate) fn nearest_on(b: Rect, p: (f64, f64)) -> (f64, f64) {
    (p.0.clamp(b.0, b.2), p.1.clamp(b.1, b.3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_keep_off_lines_and_each_other() {
        let mut p = Placer::new((0.0, 0.0, 400.0, 300.0));
        // A vertical line through the anchor and a horizontal one just above it.
        p.avoid_polyline(&[(100.0, 0.0), (100.0, 300.0)]);
        p.avoid_polyline(&[(0.0, 140.0), (400.0, 140.0)]);
        let a = p.place((100.0, 150.0), 30.0, 12.0);
        let b = p.place((100.0, 150.0), 30.0, 12.0);
        for r in [a, b] {
            assert!(r.2 <= 100.0 || r.0 >= 100.0, "label {r:?} crosses the vertical line");
            assert!(r.3 <= 140.0 || r.1 >= 140.0, "label {r:?} crosses the horizontal line");
            assert!(r.0 >= 0.0 && r.2 <= 400.0 && r.1 >= 0.0 && r.3 <= 300.0);
        }
        assert!(a.2 <= b.0 || a.0 >= b.2 || a.3 <= b.1 || a.1 >= b.3, "{a:?} and {b:?} overlap");
    }
}
