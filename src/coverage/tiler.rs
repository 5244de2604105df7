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
