//! Geometric fragments and the exact resolve (`resolve=geometry`, DESIGN §7 "Geometric
//! fragments"): visibility inside a record by clipping instead of counting mask bits.
//!
//! **Fragments keep their edges.** For a convex polygon `P` and the filter footprint
//! `Φ = [cx − r, cx + r]²`, `P ∩ Φ = Φ ∩ ⋂ H_e` over the edges `e` of `P` that meet the open
//! footprint (if a point of `Φ ∩ ⋂ H_e` lay outside `P`, the segment to it from an interior
//! point of `P ∩ Φ` would leave `P` through an edge inside `Φ`). A [`FragmentGeometry`] keeps
//! those half-planes — at most [`MAX_PLANES`]; a fragment with more marks itself mask-only —
//! and its depth plane. A fragment covering the whole footprint keeps none.
//!
//! **Precision.** Half-planes and depth planes are `f64` in absolute pixel coordinates: the
//! exact evaluator takes absolute coordinates, an `f32` line at coordinate 4096 would be off
//! by `2⁻¹²` px (an area error of that order per edge pixel, far above the 1e-6 target), and
//! `f64` keeps it near `10⁻¹²` px. The cost is 24 bytes per half-plane, counted in
//! `RenderStats::bytes`.
//!
//! **Shared edges are bit-identical.** [`edge_planes`] builds the half-plane of every edge
//! from its endpoints in a canonical (lexicographic) order and flips it when the polygon runs
//! the other way, so the two polygons of a shared edge hold exact negations of each other.
//! Negation is exact and IEEE rounding is symmetric, so every clip against the two sides
//! classifies each vertex oppositely and computes the same crossing points.
//!
//! **The resolve.** Per record, each fragment `j`'s visible region is
//! `V_j = R_j − ⋃_{i ≠ j} (R_i ∩ D_ij)`, where `R_i = Φ ∩ (i's half-planes)` and `D_ij` is
//! where `i` is nearer than `j`: everything when `i`'s depth plane is nearer over the overlap
//! of the two regions' bounds, nothing when farther, and when the planes cross there, the
//! half-plane `(z_i − z_j)(x, y) ≤ 0` — the line where they interpenetrate, built once per
//! pair so that `D_ji` is its exact flip. Depths within [`DEPTH_EPSILON`] everywhere tie, and
//! the tie goes to the fragment first in the record's order (the polygon-derived key, as in
//! the store). Because `D_ij ∪ D_ji` is the whole plane, the `V_j` are disjoint; cyclic
//! overlaps need no global order. Each subtraction of a convex region (a list of half-planes)
//! from a convex piece clips the piece against each half-plane in turn, keeping the part
//! outside as a new piece (`geometry::clip`), so `V_j` is a list of disjoint convex pieces, each
//! integrated with the exact evaluator (§5, [`exact::coverage`]) — exact for every kernel and
//! any footprint width. A fragment that nothing nearer touches keeps its `F`; with exact `F`,
//! a full last fragment that everything else is in front of takes `1 − Σ` of the others'
//! weights instead of its pieces' integrals (the same region; [`visible_weights`]).
//!
//! **Shading.** Beside each weight, the first moment of the same visible region about the
//! pixel centre ([`GeometryScratch::visible`]) for fragments whose colour varies
//! ([`Layer::is_shaded`]): the pieces' own moments ([`moments`]), the fragment's where it keeps
//! its `F`, and minus the others' where a full fragment takes the rest (the footprint's first
//! moment is zero), so the resolve is exact for affine colour.
//!
//! **Near-parallel and coincident edges** (the rule that keeps pieces from overlapping):
//! vertices are classified by the exact sign of the half-plane (no tolerance), with points on
//! the line belonging to both sides, so a clip splits a piece into two polygons that share
//! their cut exactly; a piece wholly on one side is kept or passed whole without clipping;
//! a half-plane equal (bit for bit) to one of the piece's own fragment's half-planes is
//! skipped, and its exact flip removes the piece whole — so the pieces of two polygons across a
//! shared edge are exactly complementary, with no sliver at the edge. Distinct near-parallel
//! lines are clipped as given: the thin piece between them is real area.
//!
//! **Bounded work.** The pieces made per record are counted; past the budget (or with a
//! mask-only fragment) the record falls back to the mask resolve ([`super::resolve`]) and the
//! render counts it in `RenderStats::resolve_fallbacks`.
//!
//! **The tail** (fragments beyond `K`) and the background take what the kept fragments leave
//! ([`super::tail`], [`super::band`]).

use glam::DVec2;

use super::fragment::Layer;
use crate::coverage::exact;
use crate::coverage::moments::moments;
use crate::filter::Filter;
use crate::geometry::Plane;
use crate::geometry::clip::{self, HalfPlane};

/// Most half-planes a geometric fragment keeps (a triangle needs at most three; a quad
/// smaller than the footprint four).
pub const MAX_PLANES: usize = 4;

/// Default budget of pieces per record before the resolve falls back to masks.
pub const DEFAULT_PIECE_BUDGET: u32 = 256;

/// Depths closer than this everywhere over an overlap are equal (as in the reference).
pub const DEPTH_EPSILON: f64 = 1e-12;

/// `len` of a mask-only fragment.
const MASK_ONLY: u8 = u8::MAX;
/// `len` of a fragment whose region is empty (its `F` is rounding noise).
const EMPTY: u8 = u8::MAX - 1;

const NO_PLANE: HalfPlane = HalfPlane {
    normal: DVec2::ZERO,
    offset: 0.0,
};

/// The inner half-plane of every edge `i → i+1` of a convex positive-area polygon, built from
/// the endpoints in lexicographic order and flipped when the edge runs the other way, so that
/// a shared edge gives exact negations from its two polygons.
pub fn edge_planes(points: &[DVec2]) -> Vec<HalfPlane> {
    let mut planes = Vec::with_capacity(points.len());
    edge_planes_into(points, &mut planes);
    planes
}

/// [`edge_planes`] into `out` (cleared first).
pub fn edge_planes_into(points: &[DVec2], out: &mut Vec<HalfPlane>) {
    let n = points.len();
    out.clear();
    out.extend((0..n).map(|i| {
        let (a, b) = (points[i], points[(i + 1) % n]);
        if (a.x, a.y) <= (b.x, b.y) {
            HalfPlane::inside_of_edge(a, b)
        } else {
            HalfPlane::inside_of_edge(b, a).flipped()
        }
    }));
}

/// The geometry a fragment keeps: its depth plane and the half-planes of its polygon's edges
/// that meet the footprint.
#[derive(Clone, Copy, Debug)]
pub struct FragmentGeometry {
    /// Depth `z = a·x + b·y + c`, absolute pixel coordinates.
    pub depth: Plane,
    /// The kept half-planes in `..len`; entries past them are left over from earlier use.
    planes: [HalfPlane; MAX_PLANES],
    len: u8,
}

impl Default for FragmentGeometry {
    fn default() -> Self {
        Self {
            depth: Plane::default(),
            planes: [NO_PLANE; MAX_PLANES],
            len: 0,
        }
    }
}

impl FragmentGeometry {
    /// The geometry of a polygon with vertices `points` and edge half-planes `planes`
    /// ([`edge_planes`]) at the footprint of radius `r` around `center`: keeps the half-planes
    /// whose boundary line crosses the open footprint and whose edge's bounds meet the closed
    /// one (a superset of the edges that meet the footprint, so still exact when the polygon
    /// meets the open footprint). Whether it does is decided first by separating axes (the
    /// footprint's sides against the polygon's bounds, then every edge line): a separated
    /// polygon — whose `F` can only be rounding noise — gets the empty region. More than
    /// [`MAX_PLANES`] crossing edges: mask-only.
    pub fn new(
        points: &[DVec2],
        planes: &[HalfPlane],
        depth: Plane,
        center: DVec2,
        r: f64,
    ) -> Self {
        let mut g = Self::default();
        g.set(points, planes, depth, center, r);
        g
    }

    /// [`Self::new`] in place (the resolve fills its buffer so, without a copy).
    pub fn set(
        &mut self,
        points: &[DVec2],
        planes: &[HalfPlane],
        depth: Plane,
        center: DVec2,
        r: f64,
    ) {
        self.set_full(depth);
        let (lo, hi) = (center - r, center + r);
        let (plo, phi) = bounds(points);
        if phi.x <= lo.x || plo.x >= hi.x || phi.y <= lo.y || plo.y >= hi.y {
            self.len = EMPTY;
            return;
        }
        let n = points.len();
        for (i, h) in planes.iter().enumerate() {
            let (least, greatest) = extremes_over_box(h, lo, hi);
            let (below, above) = (least < 0.0, greatest > 0.0);
            if !below {
                self.len = EMPTY;
                return;
            }
            let (a, b) = (points[i], points[(i + 1) % n]);
            let (emin, emax) = (a.min(b), a.max(b));
            if !above || emax.x < lo.x || emin.x > hi.x || emax.y < lo.y || emin.y > hi.y {
                continue;
            }
            if self.len == MASK_ONLY {
                continue; // still checking for emptiness
            }
            if self.len as usize == MAX_PLANES {
                self.len = MASK_ONLY;
                continue;
            }
            self.planes[self.len as usize] = *h;
            self.len += 1;
        }
    }

    /// Makes this a fragment covering the whole footprint (no half-planes).
    pub fn set_full(&mut self, depth: Plane) {
        self.depth = depth;
        self.len = 0;
    }

    /// True when the polygon had more crossing edges than [`MAX_PLANES`].
    pub fn is_mask_only(&self) -> bool {
        self.len == MASK_ONLY
    }

    /// True when the polygon covers the whole footprint (no half-plane, neither empty nor
    /// mask-only).
    pub fn is_full(&self) -> bool {
        self.len == 0
    }

    /// True when the polygon does not meet the open footprint.
    pub fn is_empty(&self) -> bool {
        self.len == EMPTY
    }

    /// The kept half-planes (none for a full, empty or mask-only fragment).
    pub fn planes(&self) -> &[HalfPlane] {
        if self.is_mask_only() || self.is_empty() {
            &[]
        } else {
            &self.planes[..self.len as usize]
        }
    }
}

/// Why a record could not be resolved geometrically.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fallback {
    /// A fragment had more crossing edges than [`MAX_PLANES`].
    MaskOnly,
    /// The piece budget was exceeded.
    Budget,
}

/// How fragment `i` relates to fragment `j` over their overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Relation {
    /// `i` hides nothing of `j` (farther, or their regions' bounds do not overlap).
    None,
    /// `i` is nearer wherever they overlap.
    Front,
    /// `i` is nearer inside this half-plane.
    Split(HalfPlane),
}

/// Reusable buffers for [`visible_weights`] and [`resolve`].
#[derive(Default)]
pub struct GeometryScratch {
    /// Region vertices of every fragment, `region_start[j]..region_start[j + 1]`.
    region: Vec<DVec2>,
    region_start: Vec<usize>,
    bounds: Vec<(DVec2, DVec2)>,
    relation: Vec<Relation>,
    pieces: Vec<Vec<DVec2>>,
    next: Vec<Vec<DVec2>>,
    spare: Vec<Vec<DVec2>>,
    rest: Vec<DVec2>,
    tmp: Vec<DVec2>,
    weights: Vec<f64>,
    moments: Vec<DVec2>,
}

impl GeometryScratch {
    /// Bytes held (the pieces' vertex lists included).
    pub fn bytes(&self) -> usize {
        use std::mem::size_of;
        let lists = |v: &Vec<Vec<DVec2>>| {
            v.capacity() * size_of::<Vec<DVec2>>()
                + v.iter()
                    .map(|p| p.capacity() * size_of::<DVec2>())
                    .sum::<usize>()
        };
        (self.region.capacity() + self.rest.capacity() + self.tmp.capacity()) * size_of::<DVec2>()
            + self.region_start.capacity() * size_of::<usize>()
            + self.bounds.capacity() * size_of::<(DVec2, DVec2)>()
            + self.relation.capacity() * size_of::<Relation>()
            + lists(&self.pieces)
            + lists(&self.next)
            + lists(&self.spare)
            + self.weights.capacity() * 8
            + self.moments.capacity() * size_of::<DVec2>()
    }

    /// The weights the last [`visible_weights`] gave and, beside them, the first moments
    /// about the pixel centre of the same visible regions (zero for a fragment that is not
    /// shaded).
    pub fn visible(&self) -> (&[f64], &[DVec2]) {
        (&self.weights, &self.moments)
    }

    fn take(&mut self) -> Vec<DVec2> {
        let mut v = self.spare.pop().unwrap_or_default();
        v.clear();
        v
    }
}

/// The filter weight of the visible region of each fragment of a record (`fragments` sorted
/// nearest first, `geometry` beside them, built for this footprint), with the footprint of
/// `filter` at `center`. At most `budget` pieces are made.
///
/// A lone fragment with at most one half-plane takes a shortcut to the weights of
/// [`visible_weights_plain`]: nothing can hide it, and its region has area — the footprint
/// itself, or the footprint cut by a line that [`FragmentGeometry::new`] saw with corners
/// strictly on both sides, which leaves the clip at least three vertices — so it keeps its `F`.
///
/// When the fragments' `F` are exact (`exact_f`: [`crate::coverage::CoverageMode::Exact`]), a
/// last fragment covering the whole footprint that every other fragment is in front of (no
/// crossing depth planes with it) takes the rest of the footprint's weight, `1 − Σ_{i<n} w_i`,
/// instead of integrating the footprint minus their regions piece by piece: the same region,
/// because the visible parts of the nearer fragments partition the union of their regions,
/// and `∫h = 1` over the footprint. This changes the arithmetic: the nearer weights are stored
/// `F` (`f32`) and `f64` integrals, so the complement carries their rounding — it agrees with
/// [`visible_weights_plain`]'s integral to `2⁻²³ Σ_{i<n} |w_i| + 10⁻¹²` (proptest), the other
/// weights bit for bit (for a non-negative kernel it is clamped at zero, which only brings it
/// nearer); in exchange the weights sum to the footprint's up to one rounding (no background
/// shows through a full surface), and fewer pieces are made. With approximate
/// `F` (tables, masks) the complement would move their error onto the back surface, so it is
/// not taken.
///
/// The commonest such record, a partial fragment over a full one, takes the same weights
/// without the general path's lists (`partial_over_full`, equal bit for bit by proptest).
#[inline]
pub fn visible_weights<'s>(
    fragments: &[Layer],
    geometry: &[FragmentGeometry],
    filter: Filter,
    center: DVec2,
    budget: usize,
    exact_f: bool,
    s: &'s mut GeometryScratch,
) -> Result<&'s [f64], Fallback> {
    if let ([f], [g]) = (fragments, geometry)
        && !g.is_mask_only()
        && g.planes().len() <= 1
    {
        s.weights.clear();
        s.moments.clear();
        let (w, m) = if g.is_empty() {
            (0.0, DVec2::ZERO)
        } else {
            (f64::from(f.coverage), f.moment)
        };
        s.weights.push(w);
        s.moments.push(m);
        return Ok(&s.weights);
    }
    if exact_f
        && let ([f0, f1], [g0, g1]) = (fragments, geometry)
        && !g0.is_mask_only()
        && g1.is_full()
    {
        let footprint = footprint_of(filter, center);
        if let Some((w, rest)) =
            partial_over_full([f0.coverage, f1.coverage], [g0, g1], filter, footprint, s)
        {
            s.weights.clear();
            s.weights.extend_from_slice(&w);
            // The partial one keeps its moment where it keeps its F; the full one takes the
            // rest of the footprint, whose moment is minus the partial one's.
            let m0 = if w[0] == 0.0 { DVec2::ZERO } else { f0.moment };
            let m1 = if rest { -m0 } else { f1.moment };
            s.moments.clear();
            s.moments.extend_from_slice(&[m0, m1]);
            return Ok(&s.weights);
        }
    }
    weights_by_clipping(fragments, geometry, filter, center, budget, exact_f, s)
}

/// [`visible_weights`] without the shortcuts: every region clipped, every pair related.
pub fn visible_weights_plain<'s>(
    fragments: &[Layer],
    geometry: &[FragmentGeometry],
    filter: Filter,
    center: DVec2,
    budget: usize,
    s: &'s mut GeometryScratch,
) -> Result<&'s [f64], Fallback> {
    weights_by_clipping(fragments, geometry, filter, center, budget, false, s)
}

/// The regions, the pairwise relations and the visible pieces of [`visible_weights_plain`];
/// with `complement`, a full last fragment in front of nothing takes the weight left over
/// ([`visible_weights`]).
fn weights_by_clipping<'s>(
    fragments: &[Layer],
    geometry: &[FragmentGeometry],
    filter: Filter,
    center: DVec2,
    budget: usize,
    complement: bool,
    s: &'s mut GeometryScratch,
) -> Result<&'s [f64], Fallback> {
    let n = fragments.len();
    debug_assert_eq!(geometry.len(), n);
    if geometry.iter().any(FragmentGeometry::is_mask_only) {
        return Err(Fallback::MaskOnly);
    }
    let footprint = footprint_of(filter, center);

    // Regions R_j = Φ ∩ planes, and their bounds.
    s.region.clear();
    s.region_start.clear();
    s.bounds.clear();
    for g in geometry {
        s.region_start.push(s.region.len());
        region_into(g, footprint, &mut s.rest, &mut s.tmp);
        s.region.extend_from_slice(&s.rest);
        s.bounds.push(bounds(&s.rest));
    }
    s.region_start.push(s.region.len());

    // Pairwise relations: relation[i * n + j] says where i hides j.
    s.relation.clear();
    s.relation.resize(n * n, Relation::None);
    for i in 0..n {
        for j in i + 1..n {
            let (ij, ji) = relation(
                s.bounds[i],
                s.bounds[j],
                geometry[i].depth,
                geometry[j].depth,
            );
            s.relation[i * n + j] = ij;
            s.relation[j * n + i] = ji;
        }
    }

    // Visible pieces of each fragment: its region minus the parts of others nearer than it.
    s.weights.clear();
    s.moments.clear();
    let mut made = 0usize;
    for j in 0..n {
        let own = geometry[j].planes();
        let (r0, r1) = (s.region_start[j], s.region_start[j + 1]);
        if r1 - r0 < 3 {
            s.weights.push(0.0);
            s.moments.push(DVec2::ZERO);
            continue;
        }
        // Nothing nearer overlaps: the fragment keeps its F (as `touched` false would).
        let overlapped = (0..n).any(|i| {
            s.relation[i * n + j] != Relation::None
                && s.region_start[i + 1] - s.region_start[i] >= 3
        });
        if !overlapped {
            s.weights.push(f64::from(fragments[j].coverage));
            s.moments.push(fragments[j].moment);
            continue;
        }
        if complement
            && j == n - 1
            && geometry[j].is_full()
            && (0..j).all(|i| {
                s.relation[j * n + i] == Relation::None
                    && (s.relation[i * n + j] == Relation::Front
                        || s.region_start[i + 1] - s.region_start[i] < 3)
            })
        {
            s.weights.push(rest_of_footprint(&s.weights, filter));
            let taken: DVec2 = s.moments.iter().sum();
            s.moments.push(-taken);
            continue;
        }
        let mut first = s.take();
        first.extend_from_slice(&s.region[r0..r1]);
        let mut pieces = std::mem::take(&mut s.pieces);
        pieces.push(first);
        let mut touched = false;
        for (i, gi) in geometry.iter().enumerate() {
            let split = match s.relation[i * n + j] {
                Relation::None => continue,
                Relation::Front => None,
                Relation::Split(h) => Some(h),
            };
            if s.region_start[i + 1] - s.region_start[i] < 3 {
                continue;
            }
            let mut next = std::mem::take(&mut s.next);
            for piece in pieces.drain(..) {
                let planes = gi.planes().iter().copied().chain(split);
                touched |= !subtract(piece, planes, own, &mut next, s);
            }
            made += next.len();
            std::mem::swap(&mut pieces, &mut next);
            s.next = next;
            if made > budget {
                s.spare.append(&mut pieces);
                s.pieces = pieces;
                return Err(Fallback::Budget);
            }
            if pieces.is_empty() {
                break;
            }
        }
        let (weight, moment) = if touched {
            let weight = pieces
                .iter()
                .map(|p| exact::coverage(p, filter, center))
                .sum();
            let moment = if fragments[j].is_shaded() {
                pieces
                    .iter()
                    .map(|p| moments(p, filter, center).moment)
                    .sum()
            } else {
                DVec2::ZERO
            };
            (weight, moment)
        } else {
            (f64::from(fragments[j].coverage), fragments[j].moment)
        };
        s.weights.push(weight);
        s.moments.push(moment);
        s.spare.append(&mut pieces);
        s.pieces = pieces;
    }
    Ok(&s.weights)
}

/// The corners of the box `[lo, hi]`, counter-clockwise from `lo` (as clipping takes them).
#[inline]
fn corners(lo: DVec2, hi: DVec2) -> [DVec2; 4] {
    [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)]
}

/// The least and the greatest of `h.eval` at the corners of the box `[lo, hi]`, each
/// evaluated only at its corner: `eval` rounds monotonically in each coordinate (for a fixed
/// sign of the normal's component), so the corner the normal points away from gives the
/// least value of the four exactly, and the opposite corner the greatest.
#[inline]
fn extremes_over_box(h: &HalfPlane, lo: DVec2, hi: DVec2) -> (f64, f64) {
    let pick = |n: f64, lo: f64, hi: f64| if n >= 0.0 { (lo, hi) } else { (hi, lo) };
    let (x0, x1) = pick(h.normal.x, lo.x, hi.x);
    let (y0, y1) = pick(h.normal.y, lo.y, hi.y);
    (h.eval(DVec2::new(x0, y0)), h.eval(DVec2::new(x1, y1)))
}

/// The footprint `Φ` of `filter` at `center`, as a polygon.
#[inline]
fn footprint_of(filter: Filter, center: DVec2) -> [DVec2; 4] {
    let r = filter.radius();
    corners(center - r, center + r)
}

/// The region `Φ ∩ planes` of a fragment into `rest` (none for an empty one), clipping
/// through `tmp`.
#[inline]
fn region_into(
    g: &FragmentGeometry,
    footprint: [DVec2; 4],
    rest: &mut Vec<DVec2>,
    tmp: &mut Vec<DVec2>,
) {
    rest.clear();
    if g.is_empty() {
        return;
    }
    rest.extend_from_slice(&footprint);
    for &h in g.planes() {
        clip::clip_into(rest, h, tmp);
        std::mem::swap(rest, tmp);
    }
}

/// Where fragment `i` (depth `zi`, region bounds `bi`) hides `j` and `j` hides `i`, for `i`
/// before `j` in the record's order: over the overlap of the bounds, `Front` when one depth
/// plane is nearer everywhere (equal depths: `i`), else `Split` along the line where they
/// cross; `None` both ways when the bounds do not overlap.
#[inline]
fn relation(bi: (DVec2, DVec2), bj: (DVec2, DVec2), zi: Plane, zj: Plane) -> (Relation, Relation) {
    let lo = bi.0.max(bj.0);
    let hi = bi.1.min(bj.1);
    if lo.x >= hi.x || lo.y >= hi.y {
        return (Relation::None, Relation::None);
    }
    // z_i − z_j as a half-plane (`eval` is `Plane::at` bit for bit: `x − (−c)` is `x + c`).
    let h = HalfPlane {
        normal: DVec2::new(zi.a - zj.a, zi.b - zj.b),
        offset: -(zi.c - zj.c),
    };
    let (dmin, dmax) = extremes_over_box(&h, lo, hi);
    if dmax <= DEPTH_EPSILON && dmin >= -DEPTH_EPSILON {
        // Equal depth: the first in the record's order is in front.
        (Relation::Front, Relation::None)
    } else if dmax <= 0.0 {
        (Relation::Front, Relation::None)
    } else if dmin >= 0.0 {
        (Relation::None, Relation::Front)
    } else {
        (Relation::Split(h), Relation::Split(h.flipped()))
    }
}

/// The complement: what the nearer fragments' `weights` leave of the footprint's `∫h = 1`.
/// The stored F round, so the rest can dip below zero; it is clamped where the kernel
/// cannot be negative.
#[inline]
fn rest_of_footprint(weights: &[f64], filter: Filter) -> f64 {
    let rest = 1.0 - weights.iter().sum::<f64>();
    if filter.is_nonnegative() {
        rest.max(0.0)
    } else {
        rest
    }
}

/// [`weights_by_clipping`] with the complement for the commonest record after a lone one: a
/// partial fragment `g0` (coverage `f0`) over a full one `g1` (`f1`). The same region, bounds
/// and relation, by the same operations, without the general path's lists; `None` where that
/// path would cut pieces (the two depth planes cross, or the full fragment is nearer). The
/// flag says whether the full fragment took the rest of the footprint.
fn partial_over_full(
    [f0, f1]: [f32; 2],
    [g0, g1]: [&FragmentGeometry; 2],
    filter: Filter,
    footprint: [DVec2; 4],
    s: &mut GeometryScratch,
) -> Option<([f64; 2], bool)> {
    region_into(g0, footprint, &mut s.rest, &mut s.tmp);
    let r0 = &s.rest;
    // The full fragment's region is the footprint, whose bounds are its corners'.
    let (ij, ji) = relation(bounds(r0), (footprint[0], footprint[2]), g0.depth, g1.depth);
    let w0 = if r0.len() < 3 { 0.0 } else { f64::from(f0) };
    match (ij, ji) {
        // Nothing of one overlaps the other — always so when the partial region is empty (a
        // clip leaves none or at least three vertices; empty bounds overlap nothing): both
        // keep F.
        (Relation::None, Relation::None) => Some(([w0, f64::from(f1)], false)),
        (Relation::Front, Relation::None) => Some(([w0, rest_of_footprint(&[w0], filter)], true)),
        _ => None,
    }
}

/// Subtracts the convex region `⋂ planes` from `piece` (a subset of the region bounded by
/// `own`), pushing the disjoint convex pieces left into `out`. Returns true when the piece
/// came through whole (it does not meet the region).
fn subtract(
    piece: Vec<DVec2>,
    planes: impl Iterator<Item = HalfPlane>,
    own: &[HalfPlane],
    out: &mut Vec<Vec<DVec2>>,
    s: &mut GeometryScratch,
) -> bool {
    let mut rest = piece;
    let mut cut = false;
    let mut planes = planes.peekable();
    while let Some(h) = planes.next() {
        if own.contains(&h) {
            continue; // the piece lies inside h already
        }
        let flipped = h.flipped();
        let (mut inside, mut outside) = (true, true);
        if !own.contains(&flipped) {
            for &p in &rest {
                let e = h.eval(p);
                inside &= e <= 0.0;
                outside &= e >= 0.0;
            }
        } else {
            inside = false;
        }
        if inside {
            continue;
        }
        if outside {
            out.push(rest);
            return !cut;
        }
        let mut part = s.take();
        clip::clip_into(&rest, flipped, &mut part);
        if part.len() >= 3 && clip::signed_area(&part) > 0.0 {
            out.push(part);
        } else {
            s.spare.push(part);
        }
        cut = true;
        if planes.peek().is_none() {
            break; // the part inside h is inside the whole region: no need to cut it
        }
        clip::clip_into(&rest, h, &mut s.tmp);
        std::mem::swap(&mut rest, &mut s.tmp);
        if rest.is_empty() {
            s.spare.push(rest);
            return false;
        }
    }
    // What is left lies inside the region: hidden.
    s.spare.push(rest);
    false
}

fn bounds(points: &[DVec2]) -> (DVec2, DVec2) {
    points.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// The two corners `extremes_over_box` evaluates give the least and the greatest of
        /// the four corners' values (normals with zero components included).
        #[test]
        fn extremes_over_box_are_the_corners_extremes(
            nx in prop_oneof![Just(0.0f64), -3.0f64..3.0],
            ny in prop_oneof![Just(0.0f64), -3.0f64..3.0],
            offset in -5000.0f64..5000.0,
            lo in (-4096.0f64..4096.0, -4096.0f64..4096.0),
            size in (0.0f64..4.0, 0.0f64..4.0),
        ) {
            let h = HalfPlane { normal: DVec2::new(nx, ny), offset };
            let lo = DVec2::new(lo.0, lo.1);
            let hi = lo + DVec2::new(size.0, size.1);
            let values = corners(lo, hi).map(|c| h.eval(c));
            let least = values.iter().copied().fold(f64::INFINITY, f64::min);
            let greatest = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            prop_assert_eq!(extremes_over_box(&h, lo, hi), (least, greatest));
        }

        /// The fast path of a partial fragment over a full one gives the general path's
        /// weights, complement included, bit for bit — or declines.
        #[test]
        fn partial_over_full_equals_the_general_path(
            p in proptest::collection::vec((-1.6f64..1.6, -1.6f64..1.6), 3),
            z0 in (-0.2f64..0.2, -0.2f64..0.2, 0.0f64..1.0),
            z1 in (-0.2f64..0.2, -0.2f64..0.2, 0.0f64..1.0),
            fi in 0usize..Filter::ALL.len(),
        ) {
            let filter = Filter::ALL[fi];
            let center = DVec2::new(10.5, 7.5);
            let mut points: Vec<DVec2> =
                p.iter().map(|&(x, y)| center + DVec2::new(x, y) * filter.radius()).collect();
            let area = clip::signed_area(&points);
            prop_assume!(area.abs() > 1e-6);
            if area < 0.0 {
                points.reverse();
            }
            let plane = |(a, b, c): (f64, f64, f64)| Plane { a, b, c: c - a * center.x - b * center.y };
            let (d0, d1) = (plane(z0), plane(z1));
            let r = filter.radius();
            let g0 = FragmentGeometry::new(&points, &edge_planes(&points), d0, center, r);
            let mut g1 = FragmentGeometry::default();
            g1.set_full(d1);
            let f0 = exact::coverage(&points, filter, center) as f32;
            let frags = [
                Layer { coverage: f0, ..Layer::default() },
                Layer { coverage: 1.0, full: true, ..Layer::default() },
            ];
            let geometry = [g0, g1];
            let (mut a, mut b) = (GeometryScratch::default(), GeometryScratch::default());
            let general = weights_by_clipping(&frags, &geometry, filter, center, 256, true, &mut b)
                .map(<[f64]>::to_vec);
            let fast = partial_over_full([f0, 1.0], [&g0, &g1], filter, footprint_of(filter, center), &mut a);
            if let Some((fast, _)) = fast {
                let general = general.clone().unwrap();
                prop_assert_eq!(fast.map(f64::to_bits).to_vec(), general.iter().map(|w| w.to_bits()).collect::<Vec<_>>());
            }
            let entry = visible_weights(&frags, &geometry, filter, center, 256, true, &mut a)
                .map(<[f64]>::to_vec);
            prop_assert_eq!(entry.map(|w| w.iter().map(|w| w.to_bits()).collect::<Vec<_>>()),
                general.map(|w| w.iter().map(|w| w.to_bits()).collect::<Vec<_>>()));
        }
    }
}
