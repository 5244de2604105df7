//! The edge walk shared by the tilers: Crow's conventional tiler for convex polygons
//! (Fig. 10–11), generalized from pixel centres to any rectangular lattice of sample points.
//!
//! **Algorithm.** The polygon is searched for its highest vertex. Its vertices are stored
//! screen-clockwise (positive shoelace area, y down; see [`ScreenPolygon`]), so the edge ending
//! at the top vertex — walked backwards, from the vertex *preceding* the top one — is the
//! left edge and the edge leaving the top vertex is the right edge (Fig. 10). Each side keeps an
//! **edge block**: present `x` at the current sample row, the increment of `x` per sample row,
//! and the count of sample rows remaining until the edge's lower vertex. After each row the
//! blocks are incremented; when a count runs out, the block is rebuilt from the next edge of
//! its side (edges spanning no sample row are skipped, as the conventional tiler "ignores"
//! them). The walk ends at the row of the bottom-most vertex. Each row's segment between the
//! two blocks becomes a [`Span`] of sample columns, handed to a callback — usually a
//! [`ShaderInterpolator`], Crow's shader-interpolator, which evaluates the depth and colour
//! planes per sample.
//!
//! **Lattice.** Samples sit at `(x0 + m·dx, y0 + k·dy)` for columns `m < nx` and rows `k < ny`
//! ([`SampleLattice`]): pixel centres for point sampling, a finer grid or one offset of a
//! pattern per pixel for supersampling, so there is one rasterizer for every method.
//!
//! **Fill rule (top-left).** A sample exactly on an edge belongs to the polygon only when the
//! edge is a top edge (horizontal, interior below) or a left edge (interior to its right). In
//! scanline form: rows with `y_top ≤ y < y_bottom` and, within a row, columns with
//! `x_left ≤ x < x_right`. Every edge block is computed from the edge's upper endpoint, in the
//! same floating-point operations whichever polygon it belongs to, so a sample on an edge
//! shared by two polygons falls to exactly one of them — no cracks, no double hits
//! (watertight), at shared vertices too. Row and column indices are found by rounding up and
//! then correcting against the lattice positions as they are evaluated (`x0 + m·dx`), so the
//! rule holds for the computed positions, not only for exact ones.
//!
//! The walk allocates nothing: two edge blocks on the stack per polygon.

use glam::DVec2;

use crate::geometry::floor::ceil_i64;
use crate::geometry::{ColorPlane, Plane, ScreenPolygon};
use crate::scene::Rgb;

/// Sample points `(x0 + m·dx, y0 + k·dy)` for `m < nx`, `k < ny`, in pixel coordinates.
/// `dx` and `dy` must be positive and finite; a lattice that is not walks nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleLattice {
    /// `x` of column 0, pixels.
    pub x0: f64,
    /// Column spacing, pixels.
    pub dx: f64,
    /// Number of columns.
    pub nx: u32,
    /// `y` of row 0, pixels.
    pub y0: f64,
    /// Row spacing, pixels.
    pub dy: f64,
    /// Number of rows.
    pub ny: u32,
}

impl SampleLattice {
    /// One sample at each pixel centre `(i + ½, j + ½)` of a `width × height` image.
    pub fn pixel_centres(width: u32, height: u32) -> Self {
        Self {
            x0: 0.5,
            dx: 1.0,
            nx: width,
            y0: 0.5,
            dy: 1.0,
            ny: height,
        }
    }

    /// `x` of column `m`.
    #[inline]
    pub fn x(&self, m: u32) -> f64 {
        self.x0 + m as f64 * self.dx
    }

    /// `y` of row `k`.
    #[inline]
    pub fn y(&self, k: u32) -> f64 {
        self.y0 + k as f64 * self.dy
    }

    /// Number of sample points.
    pub fn len(&self) -> usize {
        self.nx as usize * self.ny as usize
    }

    /// True when the lattice has no sample points.
    pub fn is_empty(&self) -> bool {
        self.nx == 0 || self.ny == 0
    }

    fn is_valid(&self) -> bool {
        self.dx > 0.0
            && self.dy > 0.0
            && self.dx.is_finite()
            && self.dy.is_finite()
            && self.x0.is_finite()
            && self.y0.is_finite()
    }

    /// The first row `k` in `[0, ny]` with `y(k) ≥ y` (`ny` when there is none).
    #[inline]
    fn row_at_or_after(&self, y: f64) -> u32 {
        first_at_or_after(y, self.y0, self.dy, self.ny)
    }

    /// The first column `m` in `[0, nx]` with `x(m) ≥ x` (`nx` when there is none).
    #[inline]
    fn column_at_or_after(&self, x: f64) -> u32 {
        first_at_or_after(x, self.x0, self.dx, self.nx)
    }
}

/// Smallest `i` in `[0, n]` with `origin + i·step ≥ v`, or `n`; exact for the positions as
/// computed in floating point (the estimate from `ceil` is corrected by at most a step or two).
/// The positions grow with `i` (rounding is monotone), so the estimate moves one way only.
#[inline]
fn first_at_or_after(v: f64, origin: f64, step: f64, n: u32) -> u32 {
    let estimate = ceil_i64((v - origin) / step);
    // NaN (not produced by valid input) lands on 0 and stays there: no comparison holds.
    let i = estimate.clamp(0, i64::from(n)) as u32;
    if i > 0 && lattice_at(origin, step, i - 1) >= v {
        step_down(v, origin, step, i - 1)
    } else if i < n && lattice_at(origin, step, i) < v {
        step_up(v, origin, step, n, i + 1)
    } else {
        i
    }
}

/// The position `origin + i·step` of lattice index `i`.
#[inline(always)]
fn lattice_at(origin: f64, step: f64, i: u32) -> f64 {
    origin + i as f64 * step
}

/// [`first_at_or_after`] below an estimate `i` at or after `v`. Out of line: the search loops
/// rarely run a step, and inlined the compiler vectorized them sixteen steps at a time, which
/// was half of the point sampler's instructions.
#[cold]
#[inline(never)]
fn step_down(v: f64, origin: f64, step: f64, mut i: u32) -> u32 {
    while i > 0 && lattice_at(origin, step, i - 1) >= v {
        i -= 1;
    }
    i
}

/// [`first_at_or_after`] above an estimate `i − 1` before `v` (see [`step_down`]).
#[cold]
#[inline(never)]
fn step_up(v: f64, origin: f64, step: f64, n: u32, mut i: u32) -> u32 {
    while i < n && lattice_at(origin, step, i) < v {
        i += 1;
    }
    i
}

/// The samples `start..end` of lattice row `row` (at height `y`) inside a polygon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// Lattice row `k`.
    pub row: u32,
    /// `y` of the row, pixels.
    pub y: f64,
    /// First lattice column inside.
    pub start: u32,
    /// One past the last lattice column inside (`start < end`).
    pub end: u32,
}

impl Span {
    /// Number of samples.
    pub fn len(&self) -> u32 {
        self.end - self.start
    }

    /// Always false for spans the walk emits.
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

/// Walks a convex screen polygon over `lattice`, calling `emit` once per non-empty sample row,
/// top to bottom, with the top-left fill rule. Draws nothing for polygons with fewer than three
/// vertices or in the wrong (counter-clockwise) order.
pub fn walk(poly: &ScreenPolygon, lattice: &SampleLattice, emit: impl FnMut(Span)) {
    walk_with(poly.vertices.len(), |i| poly.vertices[i].pos, lattice, emit);
}

/// [`walk`] for a bare convex vertex list in screen-clockwise order (positive signed area).
pub fn walk_points(points: &[DVec2], lattice: &SampleLattice, emit: impl FnMut(Span)) {
    walk_with(points.len(), |i| points[i], lattice, emit);
}

/// One side's edge block (Crow Fig. 11): present `x`, increment per sample row, rows left.
struct EdgeBlock {
    /// The vertex at the lower end of the current edge (the start of the next one).
    vertex: usize,
    /// `1` for the right side (forward through the vertices), `n − 1` for the left (backward).
    step: usize,
    x: f64,
    increment: f64,
    remaining: u32,
}

impl EdgeBlock {
    fn new(top: usize, step: usize) -> Self {
        Self {
            vertex: top,
            step,
            x: 0.0,
            increment: 0.0,
            remaining: 0,
        }
    }

    /// Makes the block describe the edge that covers row `k`, moving down this side's edges
    /// while the current one has no rows left. False when the side runs out of edges (only for
    /// input that breaks the convexity invariant).
    fn ensure_row(
        &mut self,
        k: u32,
        n: usize,
        pos: &impl Fn(usize) -> DVec2,
        lattice: &SampleLattice,
    ) -> bool {
        let mut edges_left = n;
        while self.remaining == 0 {
            if edges_left == 0 {
                return false;
            }
            edges_left -= 1;
            let upper = pos(self.vertex);
            self.vertex = (self.vertex + self.step) % n;
            let lower = pos(self.vertex);
            let end = lattice.row_at_or_after(lower.y);
            if end > k {
                // Row k lies in [upper.y, lower.y), so the edge is not horizontal. Computed from
                // the upper endpoint, as the neighbour across this edge computes it.
                let slope = (lower.x - upper.x) / (lower.y - upper.y);
                self.x = upper.x + (lattice.y(k) - upper.y) * slope;
                self.increment = slope * lattice.dy;
                self.remaining = end - k;
            }
        }
        true
    }

    #[inline]
    fn next_row(&mut self) {
        self.x += self.increment;
        self.remaining -= 1;
    }
}

fn walk_with(
    n: usize,
    pos: impl Fn(usize) -> DVec2,
    lattice: &SampleLattice,
    mut emit: impl FnMut(Span),
) {
    if n < 3 || !lattice.is_valid() || lattice.is_empty() {
        return;
    }
    let mut top = 0;
    let mut y_min = pos(0).y;
    let mut y_max = y_min;
    for i in 1..n {
        let y = pos(i).y;
        if y < y_min {
            y_min = y;
            top = i;
        }
        y_max = y_max.max(y);
    }
    let first = lattice.row_at_or_after(y_min);
    let end = lattice.row_at_or_after(y_max);
    let mut left = EdgeBlock::new(top, n - 1);
    let mut right = EdgeBlock::new(top, 1);
    for k in first..end {
        if !left.ensure_row(k, n, &pos, lattice) || !right.ensure_row(k, n, &pos, lattice) {
            return;
        }
        let start = lattice.column_at_or_after(left.x);
        let stop = lattice.column_at_or_after(right.x);
        if start < stop {
            emit(Span {
                row: k,
                y: lattice.y(k),
                start,
                end: stop,
            });
        }
        left.next_row();
        right.next_row();
    }
}

/// A plane sampled along lattice rows: `value(m) = base + m·step` on the current row.
#[derive(Clone, Copy, Debug)]
struct LatticePlane {
    plane: Plane,
    x0: f64,
    step: f64,
}

impl LatticePlane {
    fn new(plane: Plane, lattice: &SampleLattice) -> Self {
        Self {
            plane,
            x0: lattice.x0,
            step: plane.a * lattice.dx,
        }
    }

    #[inline]
    fn row_base(&self, y: f64) -> f64 {
        self.plane.at(self.x0, y)
    }
}

/// Crow's shader-interpolator: the depth and colour planes of one polygon evaluated at the
/// samples of a span. Per row it takes the planes' values at column 0 of the lattice and adds
/// `m` times the per-column increment, so the value at a sample depends only on the plane and
/// the sample — two polygons with the same plane get bit-identical depths where they meet, and
/// depth ties then fall to the tie order (DESIGN §1, [`super::ties`]), never to rounding.
#[derive(Clone, Copy, Debug)]
pub struct ShaderInterpolator {
    depth: LatticePlane,
    r: LatticePlane,
    g: LatticePlane,
    b: LatticePlane,
}

impl ShaderInterpolator {
    /// The interpolator of `poly`'s planes on `lattice`.
    pub fn new(poly: &ScreenPolygon, lattice: &SampleLattice) -> Self {
        Self::from_planes(poly.depth, poly.color, lattice)
    }

    /// The interpolator of a depth plane and a colour plane on `lattice`.
    pub fn from_planes(depth: Plane, color: ColorPlane, lattice: &SampleLattice) -> Self {
        Self {
            depth: LatticePlane::new(depth, lattice),
            r: LatticePlane::new(color.r, lattice),
            g: LatticePlane::new(color.g, lattice),
            b: LatticePlane::new(color.b, lattice),
        }
    }

    /// Calls `sample(m, z, colour)` for each column `m` of `span`, left to right.
    #[inline]
    pub fn shade(&self, span: Span, mut sample: impl FnMut(u32, f64, Rgb)) {
        let bases = [
            self.depth.row_base(span.y),
            self.r.row_base(span.y),
            self.g.row_base(span.y),
            self.b.row_base(span.y),
        ];
        for m in span.start..span.end {
            let t = m as f64;
            let z = bases[0] + t * self.depth.step;
            let color = Rgb::new(
                (bases[1] + t * self.r.step) as f32,
                (bases[2] + t * self.g.step) as f32,
                (bases[3] + t * self.b.step) as f32,
            );
            sample(m, z, color);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    /// Samples hit, as (column, row), row by row.
    fn hits(points: &[DVec2], lattice: &SampleLattice) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        walk_points(points, lattice, |s| {
            assert!(s.start < s.end);
            out.extend((s.start..s.end).map(|m| (m, s.row)));
        });
        out
    }

    #[test]
    fn index_search_is_exact_on_lattice_points() {
        // 0.1 steps are inexact in binary: the answer must agree with the computed positions.
        for i in 0..50u32 {
            let p = 0.3 + i as f64 * 0.1;
            assert_eq!(first_at_or_after(p, 0.3, 0.1, 50), i);
            assert_eq!(first_at_or_after(p + 1e-12, 0.3, 0.1, 50), i + 1);
        }
        assert_eq!(first_at_or_after(-5.0, 0.5, 1.0, 8), 0);
        assert_eq!(first_at_or_after(100.0, 0.5, 1.0, 8), 8);
        assert_eq!(first_at_or_after(f64::NAN, 0.5, 1.0, 8), 0);
    }

    proptest::proptest! {
        /// The index search is the plain scan for the first computed position at or after
        /// `v`, wherever the estimate lands: steps from sub-sample lattices to whole pixels,
        /// values far outside the lattice, and far origins whose positions round together
        /// (where the estimate is off by many steps).
        #[test]
        fn index_search_equals_the_plain_scan(
            origin in -8.0f64..8.0,
            far in proptest::bool::ANY,
            log_step in -6.0f64..0.6,
            n in 0u32..300,
            t in -0.2f64..1.2,
            nudge in -2i64..=2,
        ) {
            let origin = if far { origin * 1e12 } else { origin };
            let step = 10f64.powf(log_step);
            let at = |i: u32| lattice_at(origin, step, i);
            // Near a position, a few ulps either side of it, or anywhere.
            let near = at((t.clamp(0.0, 1.0) * n as f64) as u32);
            let ulps = |v: f64, _| if nudge > 0 { v.next_up() } else { v.next_down() };
            let v = (0..nudge.abs()).fold(near, ulps);
            for v in [v, origin + t * n as f64 * step] {
                let plain = (0..n).find(|&i| at(i) >= v).unwrap_or(n);
                proptest::prop_assert_eq!(first_at_or_after(v, origin, step, n), plain);
            }
        }
    }

    #[test]
    fn square_on_sample_points_keeps_top_and_left_edges_only() {
        // The square [0.5, 3.5]² has samples on all four sides: rows 0..3 and columns 0..3
        // (y = 0.5 top edge in, 3.5 bottom edge out; x = 0.5 left in, 3.5 right out).
        let sq = [v(0.5, 0.5), v(3.5, 0.5), v(3.5, 3.5), v(0.5, 3.5)];
        let got = hits(&sq, &SampleLattice::pixel_centres(6, 6));
        let want: Vec<_> = (0..3).flat_map(|k| (0..3).map(move |m| (m, k))).collect();
        assert_eq!(got, want);
    }

    #[test]
    fn diagonal_edge_through_samples_goes_to_its_left_polygon() {
        // Two triangles share the diagonal from (0.5, 0.5) to (4.5, 4.5), which passes through
        // the samples (m, m). Lower-left triangle: the diagonal is its right edge; upper-right:
        // its left edge. Each diagonal sample must go to the upper-right one.
        let lat = SampleLattice::pixel_centres(6, 6);
        let upper = [v(0.5, 0.5), v(4.5, 0.5), v(4.5, 4.5)];
        let lower = [v(0.5, 0.5), v(4.5, 4.5), v(0.5, 4.5)];
        let hu = hits(&upper, &lat);
        let hl = hits(&lower, &lat);
        for m in 0..4 {
            assert!(hu.contains(&(m, m)), "upper misses ({m}, {m})");
            assert!(!hl.contains(&(m, m)), "lower has ({m}, {m})");
        }
        let mut all = [hu, hl].concat();
        all.sort();
        let n = all.len();
        all.dedup();
        assert_eq!(all.len(), n, "a sample drawn twice");
        assert_eq!(n, 16, "the 4×4 samples of the square, once each");
    }

    #[test]
    fn offset_fine_lattice_and_clipping_to_the_lattice() {
        // Lattice spacing ¼ starting at ⅛: the square [0, 1]² holds 4 × 4 samples; half of a
        // square hanging off the lattice's left and top edges is clipped, not wrapped.
        let lat = SampleLattice {
            x0: 0.125,
            dx: 0.25,
            nx: 8,
            y0: 0.125,
            dy: 0.25,
            ny: 8,
        };
        assert_eq!(
            hits(&[v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)], &lat).len(),
            16
        );
        let off = [v(-1.0, -1.0), v(1.0, -1.0), v(1.0, 1.0), v(-1.0, 1.0)];
        assert_eq!(hits(&off, &lat).len(), 16);
        let far = [v(-9.0, 0.0), v(-8.0, 0.0), v(-8.0, 1.0)];
        assert!(hits(&far, &lat).is_empty());
    }

    #[test]
    fn wrong_winding_and_bad_lattices_draw_nothing() {
        let ccw = [v(0.0, 0.0), v(0.0, 4.0), v(4.0, 4.0), v(4.0, 0.0)];
        assert!(hits(&ccw, &SampleLattice::pixel_centres(8, 8)).is_empty());
        let cw = [v(0.0, 0.0), v(4.0, 0.0), v(4.0, 4.0)];
        let mut bad = SampleLattice::pixel_centres(8, 8);
        bad.dx = 0.0;
        assert!(hits(&cw, &bad).is_empty());
        bad.dx = f64::NAN;
        assert!(hits(&cw, &bad).is_empty());
        assert!(hits(&cw[..2], &SampleLattice::pixel_centres(8, 8)).is_empty());
    }

    #[test]
    fn interpolator_matches_the_planes() {
        let lat = SampleLattice {
            x0: 0.25,
            dx: 0.5,
            nx: 20,
            y0: 0.75,
            dy: 0.5,
            ny: 20,
        };
        let depth = Plane {
            a: 0.01,
            b: 0.02,
            c: 0.3,
        };
        let p = |a, b, c| Plane { a, b, c };
        let color = ColorPlane {
            r: p(0.1, 0.0, 0.2),
            g: p(0.0, -0.05, 0.9),
            b: p(0.03, 0.04, 0.0),
        };
        let sh = ShaderInterpolator::from_planes(depth, color, &lat);
        let span = Span {
            row: 3,
            y: lat.y(3),
            start: 2,
            end: 9,
        };
        let mut seen = 0;
        sh.shade(span, |m, z, c| {
            let (x, y) = (lat.x(m), span.y);
            assert!((z - depth.at(x, y)).abs() < 1e-14);
            assert!((c - color.at(x, y)).abs().max_element() < 1e-6);
            seen += 1;
        });
        assert_eq!(seen, 7);
    }
}
