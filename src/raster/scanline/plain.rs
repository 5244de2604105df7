//! The plain twin of the scanline method's visible segments, kept for the tests: the
//! per-interval envelope it had before the active edge list — every span's ends taken with a
//! division per edge and sub-scanline, and on every sub-scanline the spans' ends sorted into
//! events and the nearest span searched between each two (its candidates kept by span order).
//! The depth-ordered sweep must agree with it to rounding (`super::tests`).

use glam::DVec2;

use super::visible::{LineSpan, LineWindow, Segment, Visibility, push_segment, top_and_bottom};
use crate::geometry::ScreenPolygon;
use crate::raster::ties::tie_key;

/// The spans of each sub-scanline from Crow's edge blocks, and their envelope.
#[derive(Default)]
pub(super) struct PlainLines {
    active: Vec<ActivePolygon>,
    spans: Vec<LineSpan>,
    envelope: EnvelopeScratch,
}

impl Visibility for PlainLines {
    fn activate(&mut self, poly: &ScreenPolygon, index: usize) {
        self.active.push(ActivePolygon::new(poly, index));
    }

    fn segments(
        &mut self,
        polys: &[ScreenPolygon],
        y: f64,
        window: LineWindow,
        out: &mut Vec<Segment>,
    ) {
        self.active.retain(|a| a.y_bottom > y);
        self.spans.clear();
        for a in &mut self.active {
            let p = &polys[a.poly];
            let (x0, x1) = a.span_at(p, y);
            if let Some((x0, x1)) = window.clip(x0, x1) {
                self.spans.push(LineSpan {
                    x0,
                    x1,
                    z0: p.depth.b * y + p.depth.c,
                    dz: p.depth.a,
                    poly: a.poly,
                    tie: a.tie,
                });
            }
        }
        visible_segments(&self.spans, polys, &mut self.envelope, out);
    }
}

/// Crow's edge blocks for one polygon: the left and right chains from the top vertex down.
#[derive(Clone, Debug)]
struct ActivePolygon {
    poly: usize,
    /// The polygon's [`tie_key`].
    tie: u64,
    /// Vertex indices of the current left and right edges (from, to).
    left: (usize, usize),
    right: (usize, usize),
    y_bottom: f64,
}

impl ActivePolygon {
    fn new(p: &ScreenPolygon, poly: usize) -> Self {
        let n = p.vertices.len();
        let (top, y_bottom) = top_and_bottom(p);
        // Screen-clockwise order: the vertex before the top starts the left chain.
        Self {
            poly,
            tie: tie_key(p),
            left: (top, (top + n - 1) % n),
            right: (top, (top + 1) % n),
            y_bottom,
        }
    }

    /// Advances both edge blocks so that they span `y`, and returns the span's ends.
    fn span_at(&mut self, p: &ScreenPolygon, y: f64) -> (f64, f64) {
        let n = p.vertices.len();
        let pos = |i: usize| p.vertices[i].pos;
        while pos(self.left.1).y <= y && pos(self.left.1).y < self.y_bottom {
            self.left = (self.left.1, (self.left.1 + n - 1) % n);
        }
        while pos(self.right.1).y <= y && pos(self.right.1).y < self.y_bottom {
            self.right = (self.right.1, (self.right.1 + 1) % n);
        }
        let x_on = |(a, b): (usize, usize)| edge_x(pos(a), pos(b), y);
        let (xl, xr) = (x_on(self.left), x_on(self.right));
        (xl.min(xr), xl.max(xr))
    }
}

/// `x` of the segment `a–b` at height `y` (clamped to the segment).
#[inline]
fn edge_x(a: DVec2, b: DVec2, y: f64) -> f64 {
    let dy = b.y - a.y;
    if dy == 0.0 {
        return a.x.min(b.x);
    }
    let t = ((y - a.y) / dy).clamp(0.0, 1.0);
    a.x + (b.x - a.x) * t
}

/// Reusable buffers of [`visible_segments`].
#[derive(Default)]
pub(super) struct EnvelopeScratch {
    events: Vec<f64>,
    /// Span indices by `x0`.
    by_start: Vec<usize>,
    /// Spans over the current interval, in index order.
    active: Vec<usize>,
}

/// Appends the lower envelope of `spans` (nearest depth wins; equal depth: the one nearer to
/// the right, then the tie order, [`LineSpan::wins_tie`]) to `out`, merging touching pieces of
/// one polygon. `polys` are the scene's polygons, which the spans index.
///
/// Between consecutive span ends the candidates are the spans over the interval's midpoint.
/// The midpoints increase, so the candidate set is kept incrementally — spans enter in order
/// of `x0` and leave once `x1` falls behind — and is visited in index order, as the naive
/// scan over all spans (the naive twin in the tests) visits it: the same comparisons
/// in the same order, hence the same segments, in time linear in the spans over each interval
/// rather than in all spans of the line.
pub(super) fn visible_segments(
    spans: &[LineSpan],
    polys: &[ScreenPolygon],
    s: &mut EnvelopeScratch,
    out: &mut Vec<Segment>,
) {
    s.events.clear();
    for sp in spans {
        s.events.push(sp.x0);
        s.events.push(sp.x1);
    }
    s.events.sort_by(f64::total_cmp);
    s.events.dedup();
    s.by_start.clear();
    s.by_start
        .extend((0..spans.len()).filter(|&i| !spans[i].x0.is_nan() && !spans[i].x1.is_nan()));
    s.by_start
        .sort_by(|&i, &j| spans[i].x0.total_cmp(&spans[j].x0));
    s.active.clear();
    let mut entered = 0;
    for w in s.events.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let mid = 0.5 * (a + b);
        while entered < s.by_start.len() && spans[s.by_start[entered]].x0 <= mid {
            let i = s.by_start[entered];
            let at = s.active.partition_point(|&k| k < i);
            s.active.insert(at, i);
            entered += 1;
        }
        s.active.retain(|&i| spans[i].x1 >= mid);
        let mut active = s.active.iter().map(|&i| &spans[i]);
        let Some(first) = active.next() else {
            continue;
        };
        let mut cur = *active.fold(
            first,
            |best, s| {
                if s.nearer(best, a, polys) { s } else { best }
            },
        );
        let mut x = a;
        loop {
            // The earliest point in (x, b) where another span dips below the current one; of
            // several there, the one in front just after it.
            let mut next: Option<(f64, LineSpan)> = None;
            for sp in s.active.iter().map(|&i| &spans[i]) {
                if sp.dz < cur.dz {
                    let xc = (sp.z0 - cur.z0) / (cur.dz - sp.dz);
                    if xc > x
                        && xc < b
                        && next
                            .is_none_or(|(bx, bs)| xc < bx || xc == bx && sp.wins_tie(&bs, polys))
                    {
                        next = Some((xc, *sp));
                    }
                }
            }
            let end = next.map_or(b, |(xc, _)| xc);
            push_segment(out, x, end, cur.poly);
            match next {
                Some((xc, sp)) => {
                    x = xc;
                    cur = sp;
                }
                None => break,
            }
        }
    }
}
