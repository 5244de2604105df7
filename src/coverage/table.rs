//! Crow's rectangles: the edge term of DESIGN §5 by partial-sum tables (Crow's equation (5)).
//!
//! The part of an edge inside the footprint's rows `[cy - r, cy + r]` is cut at the global
//! sub-scanlines `y = m / n` (`n` per pixel). Each piece `[ya, yb]` is treated as a rectangle
//! reaching from the edge's midpoint `x_mid` to the left of the footprint, whose weight is
//! Crow's four look-ups, two subtractions and two multiplications with the left side at `-r`:
//! `(T(yb - cy) - T(ya - cy)) · T(x_mid - cx)`, `T` a [`PartialSumTable`] of `N` entries. The
//! error falls as the pieces shrink (the midpoint rule in `y`) and as the table grows
//! (`O(N⁻²)`). Measured against [`exact`](super::exact) on random polygons
//! (`tests/coverage.rs`, Mitchell): `table:16:1` max 2.5e-1 / mean 6.7e-3, `table:64:4`
//! 3.0e-2 / 7.3e-4, `table:256:16` 3.7e-3 / 7.3e-5, `table:1024:64` 5.5e-4 / 5.1e-6. The worst
//! case stays near `O(1/n)` because one piece of a nearly horizontal edge can span the whole
//! footprint in `x`; the mean falls about as `n⁻²`.
//!
//! Edges wholly left of the footprint add nothing and edges wholly right of it add
//! `T(yb - cy) - T(ya - cy)`, without cutting. An edge shorter than a sub-scanline is one
//! piece, so a nearly horizontal top edge is still filtered.

use super::EdgeBlock;
use crate::filter::{Filter, PartialSumTable};
use glam::DVec2;

/// A prepared table evaluator: one table for `x` and `y` ("in practice these have usually
/// been the same").
#[derive(Clone, Debug)]
pub struct TableCoverage {
    radius: f64,
    subscanlines: f64,
    table: PartialSumTable,
}

impl TableCoverage {
    /// A table of `entries` points for `filter` and `subscanlines` cuts per pixel
    /// (both at least 1; the table at least 2 entries).
    pub fn new(filter: Filter, entries: usize, subscanlines: u32) -> Self {
        Self {
            radius: filter.radius(),
            subscanlines: subscanlines.max(1) as f64,
            table: PartialSumTable::new(filter, entries),
        }
    }

    /// The table.
    pub fn table(&self) -> &PartialSumTable {
        &self.table
    }

    /// The signed term of one edge block at pixel centre `c`.
    pub fn edge_term(&self, e: &EdgeBlock, c: DVec2) -> f64 {
        let r = self.radius;
        let (y0, y1) = (c.y - r, c.y + r);
        if e.bottom.y <= y0 || e.top.y >= y1 {
            return 0.0;
        }
        let (xmin, xmax) = (e.top.x.min(e.bottom.x), e.top.x.max(e.bottom.x));
        if xmax <= c.x - r {
            return 0.0;
        }
        let t = &self.table;
        let ya = e.top.y.max(y0);
        let yb = e.bottom.y.min(y1);
        if xmin >= c.x + r {
            return e.sign() * (t.lookup(yb - c.y) - t.lookup(ya - c.y));
        }
        let n = self.subscanlines;
        let first = (ya * n).floor();
        let pieces = ((yb * n).ceil() - first).clamp(1.0, 2.0 * r * n + 2.0) as usize;
        let mut lo = ya;
        let mut s_lo = t.lookup(lo - c.y);
        let mut acc = 0.0;
        for k in 1..=pieces {
            let hi = if k == pieces {
                yb
            } else {
                ((first + k as f64) / n).min(yb)
            };
            let s_hi = t.lookup(hi - c.y);
            acc += (s_hi - s_lo) * t.lookup(e.x_at(0.5 * (lo + hi)) - c.x);
            lo = hi;
            s_lo = s_hi;
        }
        e.sign() * acc
    }
}
