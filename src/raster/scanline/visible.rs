//! The visible segments of one sub-scanline (step 2 of the scanline method): Watkins' (1970)
//! depth-ordered sweep along the line over an active edge list kept sorted from sub-scanline to
//! sub-scanline, as in Sechrest & Greenberg (1981).
//!
//! **Active edge list** ([`ActiveList`]). Each active polygon keeps its current left and right
//! edge (Crow's edge blocks: the chains from the top vertex down, advanced as the sub-scanlines
//! pass vertices) with `x` linear in `y` along each, `x = x_top + (y − y_top)·slope`, the slope
//! taken once per edge: one multiply-add per edge per sub-scanline, and the same value for a
//! given sub-scanline whichever band sweeps it. The polygons stay sorted by the left ends of
//! their spans; from one sub-scanline to the next the ends move a little and the order hardly
//! changes (coherence), so an insertion sort restores it in time linear in the polygons plus
//! the few exchanges.
//!
//! **Depth-ordered sweep** ([`ActiveList::visible_segments`]). Spans enter at their left ends,
//! in that order, and leave at their right ends; the open ones are kept by right end. The
//! sweep holds the *front* span — the nearest at the sweep position: nearer depth, or equal
//! depth and nearer just to the right (the smaller slope), then the tie order
//! ([`super::super::ties`]) — and the first point ahead where an open span dips below it
//! (the crossing of their depth lines, where the surfaces interpenetrate). Between events the
//! front is a visible segment. A span that enters is compared with the front alone; only when
//! the front leaves or is overtaken are the open spans searched, so a sub-scanline costs time
//! linear in its spans times the few that overlap at a point, and nothing is allocated per
//! span: the list and the open set are reused.
//!
//! Segments are the same whatever the order of the polygons: the front is the least open span
//! in a total order (identical polygons, equal in it, draw the same), and events at one `x` are
//! all taken before the front is chosen.

use crate::geometry::ScreenPolygon;
use crate::raster::ties::{tie_key, tie_order_keyed};

/// A polygon's span on one sub-scanline: depth linear in `x`.
#[derive(Clone, Copy, Debug)]
pub(super) struct LineSpan {
    pub x0: f64,
    pub x1: f64,
    /// Depth `z(x) = z0 + dz·x`.
    pub z0: f64,
    pub dz: f64,
    /// The polygon's index in the scene.
    pub poly: usize,
    /// The polygon's [`tie_key`].
    pub tie: u64,
}

impl LineSpan {
    #[inline]
    pub fn z(&self, x: f64) -> f64 {
        self.z0 + self.dz * x
    }

    /// Whether `self` is in front of `other` where their depths are equal: the one nearer
    /// just to the right (the smaller slope), then the tie order.
    #[inline]
    pub fn wins_tie(&self, other: &LineSpan, polys: &[ScreenPolygon]) -> bool {
        self.dz < other.dz
            || self.dz == other.dz
                && tie_order_keyed(self.tie, &polys[self.poly], other.tie, &polys[other.poly])
                    .is_lt()
    }

    /// Whether `self` is in front of `other` at `x`.
    #[inline]
    pub fn nearer(&self, other: &LineSpan, x: f64, polys: &[ScreenPolygon]) -> bool {
        let (a, b) = (self.z(x), other.z(x));
        a < b || a == b && self.wins_tie(other, polys)
    }

    /// Where `self` dips below `front` ahead of `x`, while both are open: the crossing of
    /// their depth lines when `self` falls faster.
    #[inline]
    fn crossing(&self, front: &LineSpan, x: f64) -> Option<f64> {
        if self.dz < front.dz {
            let xc = (self.z0 - front.z0) / (front.dz - self.dz);
            (xc > x && xc < self.x1 && xc < front.x1).then_some(xc)
        } else {
            None
        }
    }
}

/// A visible piece of a sub-scanline owned by one polygon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Segment {
    pub x0: f64,
    pub x1: f64,
    pub poly: usize,
}

/// Appends `[x0, x1]` of polygon `poly`, merged into the last segment when it is the same
/// polygon's and ends at `x0`.
pub(super) fn push_segment(out: &mut Vec<Segment>, x0: f64, x1: f64, poly: usize) {
    if let Some(last) = out.last_mut()
        && last.poly == poly
        && last.x1 == x0
    {
        last.x1 = x1;
        return;
    }
    out.push(Segment { x0, x1, poly });
}

/// Where the spans of a sub-scanline may lie: a span counts when it is not empty and reaches
/// `(reach_lo, reach_hi)` (the footprints of the image's pixels), and is clamped to
/// `[clamp_lo, clamp_hi]`.
#[derive(Clone, Copy, Debug)]
pub(super) struct LineWindow {
    pub reach_lo: f64,
    pub reach_hi: f64,
    pub clamp_lo: f64,
    pub clamp_hi: f64,
}

impl LineWindow {
    /// The span `[x0, x1]` as it counts on the line, or `None`.
    #[inline]
    pub fn clip(&self, x0: f64, x1: f64) -> Option<(f64, f64)> {
        (x1 > x0 && x1 > self.reach_lo && x0 < self.reach_hi).then_some((
            if x0 < self.clamp_lo {
                self.clamp_lo
            } else {
                x0
            },
            if x1 > self.clamp_hi {
                self.clamp_hi
            } else {
                x1
            },
        ))
    }
}

/// The hidden-surface step of a band's sweep: polygons are activated in order of their top
/// vertex, and each sub-scanline, taken top to bottom, asks for its visible segments.
pub(super) trait Visibility: Default {
    /// Adds polygon `index` of the scene, `poly`, whose top vertex is at or above the
    /// sub-scanlines still to come.
    fn activate(&mut self, poly: &ScreenPolygon, index: usize);
    /// Appends the visible segments of the sub-scanline at `y` to `out`, left to right.
    fn segments(
        &mut self,
        polys: &[ScreenPolygon],
        y: f64,
        window: LineWindow,
        out: &mut Vec<Segment>,
    );
}

/// The index of a polygon's top vertex (the first of equal ones) and its bottom `y`: where
/// Crow's left and right edge blocks start and end.
pub(super) fn top_and_bottom(poly: &ScreenPolygon) -> (usize, f64) {
    let (top, _) = poly
        .vertices
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.pos.y.total_cmp(&b.1.pos.y).then(a.0.cmp(&b.0)))
        .expect("polygons have vertices");
    let y_bottom = poly
        .vertices
        .iter()
        .map(|v| v.pos.y)
        .fold(f64::MIN, f64::max);
    (top, y_bottom)
}

/// One side of an active polygon: the edge from the vertex at `(x, y)` down to vertex `to`,
/// whose `y` is `y_to`.
#[derive(Clone, Copy, Debug)]
struct Edge {
    to: u32,
    x: f64,
    y: f64,
    slope: f64,
    y_to: f64,
}

impl Edge {
    /// The edge from vertex `from` to vertex `to` of `poly`.
    #[inline]
    fn new(poly: &ScreenPolygon, from: usize, to: usize) -> Self {
        let (a, b) = (poly.vertices[from].pos, poly.vertices[to].pos);
        let dy = b.y - a.y;
        Self {
            to: to as u32,
            // Only an edge of a polygon of no height stays horizontal; such a polygon is
            // never active on a sub-scanline.
            x: if dy == 0.0 { a.x.min(b.x) } else { a.x },
            y: a.y,
            slope: if dy == 0.0 { 0.0 } else { (b.x - a.x) / dy },
            y_to: b.y,
        }
    }

    #[inline]
    fn x_at(&self, y: f64) -> f64 {
        self.x + (y - self.y) * self.slope
    }
}

/// An active polygon: its two edges, its depth plane, and its span's ends on the current
/// sub-scanline (unclipped) — all that a sub-scanline reads, kept together.
#[derive(Clone, Copy, Debug)]
struct Active {
    left: Edge,
    right: Edge,
    y_bottom: f64,
    /// The depth plane `a·x + b·y + c`.
    depth: (f64, f64, f64),
    x0: f64,
    x1: f64,
    poly: usize,
    tie: u64,
}

/// The active edge list and the sweep's reused buffers (see the module doc).
#[derive(Default)]
pub(super) struct ActiveList {
    /// Active polygons by the left ends of their spans.
    active: Vec<Active>,
    /// The spans of the current sub-scanline, in the same order.
    spans: Vec<LineSpan>,
    /// The open spans of the sweep.
    open: Vec<LineSpan>,
}

impl Visibility for ActiveList {
    fn activate(&mut self, poly: &ScreenPolygon, index: usize) {
        let n = poly.vertices.len();
        let (top, y_bottom) = top_and_bottom(poly);
        // Screen-clockwise order: the vertex before the top starts the left chain.
        self.active.push(Active {
            left: Edge::new(poly, top, (top + n - 1) % n),
            right: Edge::new(poly, top, (top + 1) % n),
            y_bottom,
            depth: (poly.depth.a, poly.depth.b, poly.depth.c),
            x0: f64::NEG_INFINITY,
            x1: f64::NEG_INFINITY,
            poly: index,
            tie: tie_key(poly),
        });
    }

    fn segments(
        &mut self,
        polys: &[ScreenPolygon],
        y: f64,
        window: LineWindow,
        out: &mut Vec<Segment>,
    ) {
        self.advance(polys, y);
        self.spans.clear();
        self.spans.extend(self.active.iter().filter_map(|a| {
            let (x0, x1) = window.clip(a.x0, a.x1)?;
            Some(LineSpan {
                x0,
                x1,
                z0: a.depth.1 * y + a.depth.2,
                dz: a.depth.0,
                poly: a.poly,
                tie: a.tie,
            })
        }));
        sweep(&self.spans, polys, &mut self.open, out);
    }
}

impl ActiveList {
    /// Moves every active polygon to the sub-scanline at `y`: drops the finished ones,
    /// advances the edges past the vertices above `y`, takes the spans' ends, and restores
    /// the order by left end.
    fn advance(&mut self, polys: &[ScreenPolygon], y: f64) {
        self.active.retain(|a| a.y_bottom > y);
        for a in &mut self.active {
            // The edges move on past the vertices at or above `y` (the polygon's vertices are
            // read only then).
            while a.left.y_to <= y && a.left.y_to < a.y_bottom {
                let p = &polys[a.poly];
                let to = a.left.to as usize;
                a.left = Edge::new(p, to, (to + p.vertices.len() - 1) % p.vertices.len());
            }
            while a.right.y_to <= y && a.right.y_to < a.y_bottom {
                let p = &polys[a.poly];
                let to = a.right.to as usize;
                a.right = Edge::new(p, to, (to + 1) % p.vertices.len());
            }
            let (xl, xr) = (a.left.x_at(y), a.right.x_at(y));
            (a.x0, a.x1) = (xl.min(xr), xl.max(xr));
        }
        // Insertion sort by left end: linear on the nearly sorted list of a sub-scanline
        // below the last one (polygons activated since travel from the end to their places).
        for i in 1..self.active.len() {
            let key = self.active[i].x0;
            let mut j = i;
            while j > 0 && self.active[j - 1].x0 > key {
                j -= 1;
            }
            if j < i {
                self.active[j..=i].rotate_right(1);
            }
        }
    }
}

/// Appends the visible segments of `spans` (in order of left end) to `out`, left to right:
/// the depth-ordered sweep of the module doc; `open` is the sweep's reused buffer, `polys`
/// the scene's polygons, which the spans index.
pub(super) fn sweep(
    spans: &[LineSpan],
    polys: &[ScreenPolygon],
    open: &mut Vec<LineSpan>,
    out: &mut Vec<Segment>,
) {
    open.clear();
    // The next span to enter.
    let mut next = 0;
    let mut front: Option<LineSpan> = None;
    // The next point where an open span overtakes the front, and that span.
    let mut ahead: Option<(f64, LineSpan)> = None;
    // The least right end of the open spans.
    let mut leaving = f64::INFINITY;
    let mut x = f64::NEG_INFINITY;
    loop {
        let entering = spans.get(next).map_or(f64::INFINITY, |s| s.x0);
        let e = if entering < leaving {
            entering
        } else {
            leaving
        };
        if e == f64::INFINITY {
            break;
        }
        // The front up to `e`, overtaken on the way.
        if let Some(mut f) = front {
            while let Some((xc, g)) = ahead.filter(|&(xc, _)| xc <= e) {
                push_segment(out, x, xc, f.poly);
                (x, f) = (xc, g);
                ahead = overtaking(open, &f, x, polys);
            }
            if e > x {
                push_segment(out, x, e, f.poly);
            }
            front = Some(f);
        }
        x = e;
        // Every event at `e`: the spans ending, then the spans starting.
        let mut choose = front.is_none();
        if leaving <= e {
            leaving = f64::INFINITY;
            let mut kept = 0;
            for k in 0..open.len() {
                let s = open[k];
                if s.x1 <= e {
                    choose |= front.is_some_and(|f| f.poly == s.poly);
                } else {
                    open[kept] = s;
                    kept += 1;
                    leaving = nearer_end(leaving, s.x1);
                }
            }
            open.truncate(kept);
        }
        let mut changed = false;
        while let Some(&s) = spans.get(next).filter(|s| s.x0 <= e) {
            next += 1;
            open.push(s);
            leaving = nearer_end(leaving, s.x1);
            if let (false, Some(f)) = (choose, front) {
                if s.nearer(&f, e, polys) {
                    front = Some(s);
                    changed = true;
                } else if let Some(xc) = s.crossing(&f, e)
                    && !changed
                {
                    ahead = earlier(ahead, (xc, s), polys);
                }
            }
        }
        if choose {
            front = least(open, e, polys);
            changed = true;
        }
        if changed {
            ahead = front.and_then(|f| overtaking(open, &f, e, polys));
        }
    }
}

/// The lesser of two span ends (which are never NaN).
#[inline]
fn nearer_end(a: f64, b: f64) -> f64 {
    if b < a { b } else { a }
}

/// The open span in front at `x` (of identical ones, the first).
#[inline]
fn least(open: &[LineSpan], x: f64, polys: &[ScreenPolygon]) -> Option<LineSpan> {
    let (first, rest) = open.split_first()?;
    Some(*rest.iter().fold(
        first,
        |best, s| {
            if s.nearer(best, x, polys) { s } else { best }
        },
    ))
}

/// The first point after `x` where an open span dips below `front`, and that span; of several
/// at one point, the one in front just after it.
#[inline]
fn overtaking(
    open: &[LineSpan],
    front: &LineSpan,
    x: f64,
    polys: &[ScreenPolygon],
) -> Option<(f64, LineSpan)> {
    let mut next = None;
    for s in open {
        if let Some(xc) = s.crossing(front, x) {
            next = earlier(next, (xc, *s), polys);
        }
    }
    next
}

/// The earlier of two crossings `(x, span)`; at one point the one in front just after it,
/// else the one held.
#[inline]
fn earlier(
    held: Option<(f64, LineSpan)>,
    new: (f64, LineSpan),
    polys: &[ScreenPolygon],
) -> Option<(f64, LineSpan)> {
    match held {
        Some((x, s)) if x < new.0 || x == new.0 && !new.1.wins_tie(&s, polys) => held,
        _ => Some(new),
    }
}
