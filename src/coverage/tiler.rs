//! Crow's filtering tiler for convex polygons (Fig. 12).
//!
//! The polygon's edges become edge blocks (oriented top to bottom) on a left and a right
//! chain, each sorted top to bottom. Rows are visited top to bottom; for row `j` the filter
//! footprint spans the band `(cy - r, cy + r)`, `cy = j + ½`, and each side keeps a **queue**
//! of the edge blocks whose `y`-range meets the band: blocks enter at the back as the band
//! reaches their top and leave at the front once it has passed their bottom. Unlike the
//! conventional tiler (Fig. 11) no block is ever skipped for spanning less than a scan line:
//! a nearly horizontal top or bottom edge sits in the queue for every row its footprint
//! touches, and is filtered. With `r ≤ ½` a queue rarely holds more than two blocks, as Crow
//! observed; wider kernels see `2r + 1` rows at once.
//!
//! Per row, the queues give
//! - the **span**: pixels whose open footprint meets `P ∩ band`. `P` is convex, so its
//!   `x`-extent over the band is the least `x` of the left blocks and the greatest of the
//!   right blocks, each clipped to the band, and a footprint `(cx - r, cx + r) × band` meets
//!   `P` with positive area exactly when the `x`-intervals overlap;
//! - the **interior run**: pixels whose closed footprint lies inside `P`. The left boundary
//!   `x_L(y)` is convex and the right `x_R(y)` concave, so the run is
//!   `cx - r ≥ max x_L` and `cx + r ≤ min x_R` over the band's ends, when the band lies within
//!   `P`'s rows. These pixels get `F = 1` exactly, without evaluating edges.
//!
//! The remaining pixels of the span are evaluated with the chosen [`Coverage`] from the queued
//! blocks only; every other edge contributes nothing there, so `F` is the same as
//! [`Coverage::eval`] on the whole polygon, up to summation order. Pixels are yielded in scan
//! order (rows top to bottom, `x` ascending), skipping exact zeros. After the chains are built
//! (in buffers the tiler keeps from polygon to polygon) nothing is allocated.
//!
//! [`tile_reference`] is the naive twin: every pixel of the dilated bounding box, evaluated,
//! kept when nonzero.

use crate::geometry::floor::{ceil_i64, floor_i64};
use glam::DVec2;

use super::{Coverage, EdgeBlock, Side};

/// Pixels yielded by one [`FilterTiler::tile`] call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TileStats {
    /// Pixels whose coverage was evaluated from edges (edge pixels), including those that
    /// came out exactly zero and were not yielded.
    pub edge_pixels: u64,
    /// Interior pixels yielded with `F = 1`.
    pub interior_pixels: u64,
}

/// The filtering tiler: reusable left and right chains of edge blocks.
#[derive(Clone, Debug, Default)]
pub struct FilterTiler {
    left: Vec<EdgeBlock>,
    right: Vec<EdgeBlock>,
}

/// Clamps `v` into `[0, n]` and converts.
#[inline]
fn to_index(v: i64, n: u32) -> u32 {
    v.clamp(0, i64::from(n)) as u32
}

/// The pixels along one axis of an `n`-pixel image whose footprint of radius `r` may reach
/// the extent `[lo, hi]` (a superset: `[lo − r, hi + r]` widened to whole pixels).
pub fn dilated_pixels(lo: f64, hi: f64, r: f64, n: u32) -> std::ops::Range<u32> {
    to_index(floor_i64(lo - r - 0.5), n)..to_index(ceil_i64(hi + r - 0.5).saturating_add(1), n)
}

impl FilterTiler {
    /// An empty tiler.
    pub fn new() -> Self {
        Self::default()
    }

    /// Visits every pixel of the `width × height` image whose filter footprint `poly` (convex,
    /// positive area, finite) touches, in scan order, calling `emit(x, y, F)` for each nonzero
    /// `F`. A polygon that is not finite or has no left or right edge yields nothing.
    pub fn tile(
        &mut self,
        coverage: &Coverage,
        poly: &[DVec2],
        width: u32,
        height: u32,
        emit: impl FnMut(u32, u32, f64),
    ) -> TileStats {
        self.tile_within(coverage, poly, width, 0..height, emit)
    }

    /// [`Self::tile`] for the pixel rows in `rows` only (see [`Self::rows_within`]).
    pub fn tile_within(
        &mut self,
        coverage: &Coverage,
        poly: &[DVec2],
        width: u32,
        rows: std::ops::Range<u32>,
        mut emit: impl FnMut(u32, u32, f64),
    ) -> TileStats {
        let mut stats = TileStats::default();
        self.rows_within(coverage.filter().radius(), poly, width, rows, |row| {
            let cy = row.y as f64 + 0.5;
            for i in row.span.clone() {
                if row.interior.contains(&i) {
                    emit(i, row.y, 1.0);
                    continue;
                }
                let f = coverage.eval_edges(row.edge_blocks(), DVec2::new(i as f64 + 0.5, cy));
                if f != 0.0 {
                    emit(i, row.y, f);
                }
            }
            stats.interior_pixels += u64::from(row.interior.end - row.interior.start);
            stats.edge_pixels +=
                u64::from(row.span.end - row.span.start - (row.interior.end - row.interior.start));
        });
        stats
    }

    /// The row structure behind [`Self::tile`], for callers that decide per pixel what to
    /// evaluate (the records method filters only tagged pixels): for each row whose footprint
    /// band meets `poly`, the span of pixels whose footprint (radius `radius`) meets it, the
    /// interior run inside the span whose footprint lies wholly inside it, and the queued edge
    /// blocks, from which [`Coverage::eval_edges`] gives `F` at any pixel of the span.
    pub fn rows(
        &mut self,
        radius: f64,
        poly: &[DVec2],
        width: u32,
        height: u32,
        visit: impl FnMut(Row<'_>),
    ) {
        self.rows_within(radius, poly, width, 0..height, visit);
    }

    /// [`Self::rows`] for the pixel rows in `rows` only (a band of the image): the same
    /// [`Row`]s, bit for bit, as the whole walk yields for those rows — the queues are windows
    /// into the sorted chains that only move forward, so starting below the top moves them to
    /// where the whole walk has them.
    pub fn rows_within(
        &mut self,
        radius: f64,
        poly: &[DVec2],
        width: u32,
        rows: std::ops::Range<u32>,
        mut visit: impl FnMut(Row<'_>),
    ) {
        self.walk_rows(radius, poly, width, rows, |left, right, row| {
            visit(row.with_edges(left, right));
        });
    }

    /// [`Self::rows_within`] with each row's queues as index ranges into the sorted chains,
    /// which come along (left, right).
    #[inline]
    fn walk_rows(
        &mut self,
        radius: f64,
        poly: &[DVec2],
        width: u32,
        rows: std::ops::Range<u32>,
        mut visit: impl FnMut(&[EdgeBlock], &[EdgeBlock], RowIndices),
    ) {
        if poly.len() < 3 || !poly.iter().all(|p| p.is_finite()) {
            return;
        }
        self.left.clear();
        self.right.clear();
        for e in EdgeBlock::of_polygon(poly) {
            match e.side {
                Side::Left => self.left.push(e),
                Side::Right => self.right.push(e),
            }
        }
        if self.left.is_empty() || self.right.is_empty() {
            return;
        }
        let by_top = |a: &EdgeBlock, b: &EdgeBlock| {
            a.top
                .y
                .total_cmp(&b.top.y)
                .then(a.bottom.y.total_cmp(&b.bottom.y))
        };
        self.left.sort_unstable_by(by_top);
        self.right.sort_unstable_by(by_top);
        let (left, right) = (&self.left[..], &self.right[..]);

        let r = radius;
        let ymin = left[0].top.y.min(right[0].top.y);
        let ymax = left
            .iter()
            .chain(right)
            .map(|e| e.bottom.y)
            .fold(f64::NEG_INFINITY, f64::max);
        let j_lo = to_index(floor_i64(ymin - 0.5 - r).saturating_add(1), rows.end).max(rows.start);
        let j_hi = to_index(ceil_i64(ymax - 0.5 + r), rows.end);

        // Queues: windows [start, end) into the sorted chains.
        let (mut ls, mut le, mut rs, mut re) = (0usize, 0usize, 0usize, 0usize);
        for j in j_lo..j_hi {
            let cy = j as f64 + 0.5;
            let (y0, y1) = (cy - r, cy + r);
            while le < left.len() && left[le].top.y < y1 {
                le += 1;
            }
            while ls < le && left[ls].bottom.y <= y0 {
                ls += 1;
            }
            while re < right.len() && right[re].top.y < y1 {
                re += 1;
            }
            while rs < re && right[rs].bottom.y <= y0 {
                rs += 1;
            }
            let (lq, rq) = (&left[ls..le], &right[rs..re]);
            if lq.is_empty() || rq.is_empty() {
                continue;
            }
            // x-extent of P ∩ band, and the inner bounds over the band's ends.
            let (mut xmin, mut xl_in) = (f64::INFINITY, f64::NEG_INFINITY);
            for e in lq {
                let (a, b) = (e.x_at(y0), e.x_at(y1));
                xmin = xmin.min(a.min(b));
                xl_in = xl_in.max(a.max(b));
            }
            let (mut xmax, mut xr_in) = (f64::NEG_INFINITY, f64::INFINITY);
            for e in rq {
                let (a, b) = (e.x_at(y0), e.x_at(y1));
                xmax = xmax.max(a.max(b));
                xr_in = xr_in.min(a.min(b));
            }
            let i_lo = to_index(floor_i64(xmin - 0.5 - r).saturating_add(1), width);
            let i_hi = to_index(ceil_i64(xmax - 0.5 + r), width).max(i_lo);
            let (mut in_lo, mut in_hi) = (i_hi, i_hi);
            if y0 >= ymin && y1 <= ymax {
                let a = to_index(ceil_i64(xl_in + r - 0.5), width).clamp(i_lo, i_hi);
                let b =
                    to_index(floor_i64(xr_in - r - 0.5).saturating_add(1), width).clamp(i_lo, i_hi);
                if a < b {
                    (in_lo, in_hi) = (a, b);
                }
            }
            visit(
                left,
                right,
                RowIndices {
                    y: j,
                    span: [i_lo, i_hi],
                    interior: [in_lo, in_hi],
                    left: [ls as u32, le as u32],
                    right: [rs as u32, re as u32],
                },
            );
        }
    }
}

/// A [`Row`] with its queues as index ranges into edge chains.
#[derive(Clone, Copy, Debug)]
struct RowIndices {
    y: u32,
    span: [u32; 2],
    interior: [u32; 2],
    left: [u32; 2],
    right: [u32; 2],
}

impl RowIndices {
    /// The row whose queues are these ranges of `left` and `right`.
    #[inline]
    fn with_edges<'a>(&self, left: &'a [EdgeBlock], right: &'a [EdgeBlock]) -> Row<'a> {
        Row {
            y: self.y,
            span: self.span[0]..self.span[1],
            interior: self.interior[0]..self.interior[1],
            left: &left[self.left[0] as usize..self.left[1] as usize],
            right: &right[self.right[0] as usize..self.right[1] as usize],
        }
    }
}

/// The rows of a list of polygons, walked once by [`FilterTiler::rows_within`] and kept to be
/// walked again: [`Self::rows`] gives the same [`Row`]s, bit for bit, without recomputing
/// the queues, spans and interior runs. Holds each polygon's edge chains and, per row, its
/// ranges (36 bytes).
#[derive(Clone, Debug, Default)]
pub struct RowCache {
    /// Each polygon's left chain, then its right chain.
    edges: Vec<EdgeBlock>,
    /// Rows, polygon after polygon; queue ranges index `edges`.
    rows: Vec<RowIndices>,
    /// Rows of polygon `k`: `first[k]..first[k + 1]` (empty until the first push).
    first: Vec<u32>,
}

impl RowCache {
    /// Walks `poly` with [`FilterTiler::rows_within`], calling `visit` on each row, and keeps
    /// the rows as the next polygon (polygons are numbered from 0 in the order pushed).
    pub fn push(
        &mut self,
        tiler: &mut FilterTiler,
        radius: f64,
        poly: &[DVec2],
        width: u32,
        rows: std::ops::Range<u32>,
        mut visit: impl FnMut(Row<'_>),
    ) {
        if self.first.is_empty() {
            self.first.push(0);
        }
        let start = self.rows.len();
        let l0 = self.edges.len() as u32;
        let cache = &mut self.rows;
        tiler.walk_rows(radius, poly, width, rows, |left, right, row| {
            visit(row.with_edges(left, right));
            let r0 = l0 + left.len() as u32;
            cache.push(RowIndices {
                left: [l0 + row.left[0], l0 + row.left[1]],
                right: [r0 + row.right[0], r0 + row.right[1]],
                ..row
            });
        });
        // Rows come only from chains just built (a walk that returns early yields none).
        if self.rows.len() > start {
            self.edges.extend_from_slice(&tiler.left);
            self.edges.extend_from_slice(&tiler.right);
        }
        self.first.push(self.rows.len() as u32);
    }

    /// Calls `visit` on the kept rows of polygon `k` whose `y` is in `within`, top to bottom.
    #[inline]
    pub fn rows(&self, k: usize, within: std::ops::Range<u32>, mut visit: impl FnMut(Row<'_>)) {
        let rows = &self.rows[self.first[k] as usize..self.first[k + 1] as usize];
        let from = rows.partition_point(|row| row.y < within.start);
        for row in &rows[from..] {
            if row.y >= within.end {
                break;
            }
            visit(row.with_edges(&self.edges, &self.edges));
        }
    }

    /// Gives back the spare capacity of the growing buffers, so that [`Self::bytes`] is what
    /// is held.
    pub fn shrink_to_fit(&mut self) {
        self.edges.shrink_to_fit();
        self.rows.shrink_to_fit();
        self.first.shrink_to_fit();
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(self.edges.as_slice())
            + size_of_val(self.rows.as_slice())
            + size_of_val(self.first.as_slice())
    }
}

/// One row of a polygon's footprint, from [`FilterTiler::rows`].
#[derive(Clone, Debug)]
pub struct Row<'a> {
    /// Pixel row.
    pub y: u32,
    /// Pixels whose footprint meets the polygon.
    pub span: std::ops::Range<u32>,
    /// Pixels whose whole footprint lies inside the polygon (`F = 1`), within `span`
    /// (empty when there are none).
    pub interior: std::ops::Range<u32>,
    left: &'a [EdgeBlock],
    right: &'a [EdgeBlock],
}

impl Row<'_> {
    /// The edge blocks whose `y`-range meets this row's footprint band: the only edges that
    /// contribute to `F` here.
    pub fn edges(&self) -> impl Iterator<Item = EdgeBlock> + '_ {
        self.edge_blocks().copied()
    }

    /// [`Self::edges`] by reference, for [`Coverage::eval_edges`] (copying blocks out of an
    /// iterator costs more than the edge term in the draw pass).
    pub fn edge_blocks(&self) -> impl Iterator<Item = &EdgeBlock> + '_ {
        self.left.iter().chain(self.right)
    }
}

/// The naive twin of [`FilterTiler::tile`]: evaluates `coverage` at every pixel of `poly`'s
/// bounding box dilated by the filter radius (within the image) and yields the nonzero ones,
/// in scan order.
pub fn tile_reference(
    coverage: &Coverage,
    poly: &[DVec2],
    width: u32,
    height: u32,
    mut emit: impl FnMut(u32, u32, f64),
) {
    if poly.is_empty() || !poly.iter().all(|p| p.is_finite()) {
        return;
    }
    let r = coverage.filter().radius();
    let (lo, hi) = poly.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    for j in dilated_pixels(lo.y, hi.y, r, height) {
        for i in dilated_pixels(lo.x, hi.x, r, width) {
            let f = coverage.eval(poly, DVec2::new(i as f64 + 0.5, j as f64 + 0.5));
            if f != 0.0 {
                emit(i, j, f);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row as plain data: everything [`Row`] gives, edges by their end points' bits.
    fn describe(row: Row<'_>) -> (u32, std::ops::Range<u32>, std::ops::Range<u32>, Vec<u64>) {
        let edges = row
            .edges()
            .flat_map(|e| [e.top.x, e.top.y, e.bottom.x, e.bottom.y].map(f64::to_bits))
            .collect();
        (row.y, row.span, row.interior, edges)
    }

    proptest::proptest! {
        /// The cached rows of several polygons are the rows `rows_within` walks, bit for bit,
        /// for any band and any window of rows within it.
        #[test]
        fn cached_rows_equal_the_walked_rows(
            polygons in proptest::collection::vec(
                (
                    (-4.0f64..36.0, -4.0f64..36.0),
                    (0.05f64..14.0, 0.05f64..14.0),
                    proptest::collection::vec(0.0f64..std::f64::consts::TAU, 1..8),
                ),
                1..5,
            ),
            band in (0u32..32, 1u32..20),
            within in (0u32..40, 0u32..40),
            radius in 0usize..3,
        ) {
            let r = [0.5, 1.0, 2.0][radius];
            let rows = band.0..(band.0 + band.1).min(32);
            let points: Vec<Vec<DVec2>> = polygons
                .iter()
                .map(|(c, radii, angles)| {
                    let mut a = angles.clone();
                    a.sort_by(f64::total_cmp);
                    a.iter()
                        .map(|t| DVec2::new(c.0 + radii.0 * t.cos(), c.1 + radii.1 * t.sin()))
                        .collect()
                })
                .collect();
            let (mut tiler, mut cache) = (FilterTiler::new(), RowCache::default());
            for (k, poly) in points.iter().enumerate() {
                let mut visited = Vec::new();
                cache.push(&mut tiler, r, poly, 32, rows.clone(), |row| visited.push(describe(row)));
                let mut walked = Vec::new();
                tiler.rows_within(r, poly, 32, rows.clone(), |row| walked.push(describe(row)));
                proptest::prop_assert_eq!(&visited, &walked, "polygon {}", k);
            }
            let within = within.0.min(within.1)..within.0.max(within.1);
            for (k, poly) in points.iter().enumerate() {
                let mut cached = Vec::new();
                cache.rows(k, within.clone(), |row| cached.push(describe(row)));
                let mut walked = Vec::new();
                tiler.rows_within(r, poly, 32, rows.clone(), |row| {
                    if within.contains(&row.y) {
                        walked.push(describe(row));
                    }
                });
                proptest::prop_assert_eq!(cached, walked, "polygon {}", k);
            }
        }
    }
}
