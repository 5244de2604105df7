//! Filtered coverage of one convex polygon at one pixel (DESIGN §5).
//!
//! For a convex, positive-area polygon `P` and a pixel centre `c`, the filtered coverage is
//! `F(P, c) = ∫∫_P h(x - cx) h(y - cy) dx dy` for a separable kernel `h` (Crow's equation (3)
//! with `F` the polygon's indicator). By Green's theorem, with `S` the partial sum of `h`,
//!
//! ```text
//! F(P, c) = Σ_edges ± ∫_edge S(x(y) - cx) h(y - cy) dy
//! ```
//!
//! where the sign is `+` for the polygon's right edges (those running down the screen in a
//! positive-area polygon) and `-` for its left edges: the weighted area to the left of each
//! right edge is added and that to the left of each left edge subtracted, which is Crow's rule
//! for his filtering tiler (Fig. 12) and is also why small polygons need no special case
//! (Fig. 13). Horizontal edges add nothing.
//!
//! Three evaluators stand behind one interface, [`Coverage`], chosen by a [`CoverageMode`]:
//!
//! - [`exact`]: the edge integral split at the knots of `h` and integrated by Gauss–Legendre,
//!   exact to rounding for the polynomial kernels;
//! - [`table`]: Crow's rectangles, equation (5), with [`PartialSumTable`](crate::filter::PartialSumTable)
//!   look-ups on `n` sub-scanlines per pixel;
//! - [`mask`]: the weighted count of `B` sub-samples of the footprint inside `P` (DESIGN §7).
//!
//! The edge is the unit of work: an [`EdgeBlock`] is one polygon edge oriented top to bottom
//! with its side (Crow's edge block), so that an edge shared by two polygons is evaluated with
//! bit-identical arithmetic from both sides and their terms cancel exactly (partition of
//! unity). [`tiler`] walks a polygon's footprint-dilated rows with queues of edge blocks.

pub mod exact;
pub mod mask;
pub mod moments;
pub mod table;
pub mod tiler;

use std::borrow::Borrow;
use std::fmt;
use std::str::FromStr;

use glam::DVec2;

use crate::filter::Filter;

pub use mask::MaskCoverage;
pub use table::TableCoverage;
pub use tiler::{FilterTiler, TileStats};

/// Which side of a convex polygon an edge bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// A left edge: runs up the screen (y decreasing) in a positive-area polygon; its term is
    /// subtracted.
    Left,
    /// A right edge: runs down the screen; its term is added.
    Right,
}

/// One non-horizontal polygon edge, oriented top to bottom (`top.y < bottom.y`): Crow's edge
/// block. Built only from finite coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeBlock {
    pub top: DVec2,
    pub bottom: DVec2,
    pub side: Side,
}

impl EdgeBlock {
    /// The block of the directed polygon edge `a → b`, or `None` when the edge is horizontal
    /// (it adds nothing) or not finite.
    #[inline]
    pub fn new(a: DVec2, b: DVec2) -> Option<Self> {
        if !(a.is_finite() && b.is_finite()) {
            return None;
        }
        if a.y < b.y {
            Some(Self {
                top: a,
                bottom: b,
                side: Side::Right,
            })
        } else if a.y > b.y {
            Some(Self {
                top: b,
                bottom: a,
                side: Side::Left,
            })
        } else {
            None
        }
    }

    /// The blocks of every non-horizontal edge of `poly` (closed, in vertex order).
    pub fn of_polygon(poly: &[DVec2]) -> impl Iterator<Item = EdgeBlock> + '_ {
        let n = poly.len();
        (0..n).filter_map(move |i| EdgeBlock::new(poly[i], poly[(i + 1) % n]))
    }

    /// `+1` for a right edge, `-1` for a left edge.
    #[inline]
    pub fn sign(&self) -> f64 {
        match self.side {
            Side::Right => 1.0,
            Side::Left => -1.0,
        }
    }

    /// The edge's `x` at height `y`, with `y` clamped to the edge's range.
    #[inline]
    pub fn x_at(&self, y: f64) -> f64 {
        let t = ((y - self.top.y) / (self.bottom.y - self.top.y)).clamp(0.0, 1.0);
        self.top.x + t * (self.bottom.x - self.top.x)
    }
}

/// How [`Coverage`] evaluates the edge terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CoverageMode {
    /// Knot-split Gauss–Legendre ([`exact`]). Written `exact`.
    Exact,
    /// Crow's rectangles with partial-sum tables ([`table`]). Written `table:N:n` (`N` table
    /// entries, `n` sub-scanlines per pixel), `table:N` (`n` = [`DEFAULT_SUBSCANLINES`]) or
    /// `table` (`N` = [`DEFAULT_TABLE_ENTRIES`] too).
    Table { subscanlines: u32, entries: usize },
    /// Weighted sub-sample count ([`mask`]). Written `mask:B` or `mask`
    /// (`B` = [`DEFAULT_MASK_BITS`]).
    Mask { bits: u32 },
}

/// Table entries `N` when `table` is given without a size.
pub const DEFAULT_TABLE_ENTRIES: usize = 256;
/// Sub-scanlines per pixel `n` when `table:N` is given without it.
pub const DEFAULT_SUBSCANLINES: u32 = 4;
/// Mask bits `B` when `mask` is given without a size.
pub const DEFAULT_MASK_BITS: u32 = 256;
/// Largest accepted sub-scanline count.
pub const MAX_SUBSCANLINES: u32 = 4096;
/// Largest accepted table size.
pub const MAX_TABLE_ENTRIES: usize = 1 << 24;

/// A coverage mode that cannot be parsed or built.
#[derive(Clone, Debug, thiserror::Error, PartialEq, Eq)]
pub enum CoverageModeError {
    #[error(
        "unknown coverage mode `{0}` (expected exact, table[:N[:n]] or mask[:B], e.g. table:256:4, mask:256)"
    )]
    Unknown(String),
    #[error("bad number `{0}` in coverage mode")]
    BadNumber(String),
    #[error("table needs 2..={max} entries, got {0}", max = MAX_TABLE_ENTRIES)]
    TableEntries(usize),
    #[error("table needs 1..={max} sub-scanlines per pixel, got {0}", max = MAX_SUBSCANLINES)]
    Subscanlines(u32),
    #[error("mask needs 1..={max} bits, got {0}", max = mask::MAX_BITS)]
    MaskBits(u32),
}

impl CoverageMode {
    /// Checks the parameters' ranges.
    pub fn validate(self) -> Result<Self, CoverageModeError> {
        match self {
            CoverageMode::Exact => Ok(self),
            CoverageMode::Table {
                subscanlines,
                entries,
            } => {
                if !(2..=MAX_TABLE_ENTRIES).contains(&entries) {
                    Err(CoverageModeError::TableEntries(entries))
                } else if !(1..=MAX_SUBSCANLINES).contains(&subscanlines) {
                    Err(CoverageModeError::Subscanlines(subscanlines))
                } else {
                    Ok(self)
                }
            }
            CoverageMode::Mask { bits } => {
                if (1..=mask::MAX_BITS).contains(&bits) {
                    Ok(self)
                } else {
                    Err(CoverageModeError::MaskBits(bits))
                }
            }
        }
    }
}

impl fmt::Display for CoverageMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            CoverageMode::Exact => "exact".to_string(),
            CoverageMode::Table {
                subscanlines,
                entries,
            } => format!("table:{entries}:{subscanlines}"),
            CoverageMode::Mask { bits } => format!("mask:{bits}"),
        };
        f.pad(&s)
    }
}

impl FromStr for CoverageMode {
    type Err = CoverageModeError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        fn num<T: FromStr>(p: &str) -> Result<T, CoverageModeError> {
            p.parse()
                .map_err(|_| CoverageModeError::BadNumber(p.to_string()))
        }
        let mut parts = s.trim().split(':');
        let mode = match (parts.next(), parts.next(), parts.next(), parts.next()) {
            (Some("exact"), None, None, None) => CoverageMode::Exact,
            (Some("table"), entries, sub, None) => CoverageMode::Table {
                entries: entries.map_or(Ok(DEFAULT_TABLE_ENTRIES), num)?,
                subscanlines: sub.map_or(Ok(DEFAULT_SUBSCANLINES), num)?,
            },
            (Some("mask"), bits, None, None) => CoverageMode::Mask {
                bits: bits.map_or(Ok(DEFAULT_MASK_BITS), num)?,
            },
            _ => return Err(CoverageModeError::Unknown(s.to_string())),
        };
        mode.validate()
    }
}

/// A prepared coverage evaluator for one filter and mode: holds the tables or sample sets,
/// built once and shared by every pixel.
///
/// ```
/// use glam::DVec2;
/// use prefilter::coverage::{Coverage, CoverageMode};
/// use prefilter::filter::Filter;
/// let cov = Coverage::new(Filter::Box, "exact".parse().unwrap()).unwrap();
/// // A half-pixel-wide rectangle covering the left half of pixel (0, 0).
/// let poly = [DVec2::new(-1.0, -1.0), DVec2::new(0.5, -1.0), DVec2::new(0.5, 2.0), DVec2::new(-1.0, 2.0)];
/// assert!((cov.eval(&poly, DVec2::new(0.5, 0.5)) - 0.5).abs() < 1e-12);
/// ```
#[derive(Clone, Debug)]
pub struct Coverage {
    filter: Filter,
    mode: CoverageMode,
    kind: Kind,
}

#[derive(Clone, Debug)]
enum Kind {
    Exact,
    Table(TableCoverage),
    Mask(MaskCoverage),
}

impl Coverage {
    /// Prepares `mode` for `filter` (builds its table or sample set).
    pub fn new(filter: Filter, mode: CoverageMode) -> Result<Self, CoverageModeError> {
        let kind = match mode.validate()? {
            CoverageMode::Exact => Kind::Exact,
            CoverageMode::Table {
                subscanlines,
                entries,
            } => Kind::Table(TableCoverage::new(filter, entries, subscanlines)),
            CoverageMode::Mask { bits } => Kind::Mask(MaskCoverage::new(filter, bits)?),
        };
        Ok(Self { filter, mode, kind })
    }

    /// The filter.
    pub fn filter(&self) -> Filter {
        self.filter
    }

    /// The mode.
    pub fn mode(&self) -> CoverageMode {
        self.mode
    }

    /// The sample set, in mask mode.
    pub fn mask(&self) -> Option<&MaskCoverage> {
        match &self.kind {
            Kind::Mask(m) => Some(m),
            _ => None,
        }
    }

    /// `F(P, c)` for a convex, positive-area polygon (a negative-area one gives `-F`).
    pub fn eval(&self, poly: &[DVec2], center: DVec2) -> f64 {
        self.eval_edges(EdgeBlock::of_polygon(poly), center)
    }

    /// `F(P, c)` from edge blocks of `P`: every edge of `P` whose `y`-range meets the
    /// footprint `[cy - r, cy + r]` must be among them; the others contribute nothing and may be
    /// left out (the tiler passes only its queues). Blocks by value or by reference.
    pub fn eval_edges<I>(&self, edges: I, center: DVec2) -> f64
    where
        I: IntoIterator,
        I::Item: Borrow<EdgeBlock>,
    {
        match &self.kind {
            Kind::Exact => {
                let mut acc = 0.0;
                for e in edges {
                    acc += exact::edge_term(self.filter, e.borrow(), center);
                }
                acc
            }
            Kind::Table(t) => {
                let mut acc = 0.0;
                for e in edges {
                    acc += t.edge_term(e.borrow(), center);
                }
                acc
            }
            Kind::Mask(m) => m.coverage_of_edges(edges.into_iter().map(|e| *e.borrow()), center),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_round_trip_and_reject_bad_input() {
        for s in ["exact", "table:64:8", "mask:256", "mask:32"] {
            let m: CoverageMode = s.parse().unwrap();
            assert_eq!(m.to_string(), s);
        }
        assert_eq!(
            "table:128".parse::<CoverageMode>().unwrap(),
            CoverageMode::Table {
                entries: 128,
                subscanlines: DEFAULT_SUBSCANLINES
            }
        );
        assert_eq!(
            "mask".parse::<CoverageMode>().unwrap(),
            CoverageMode::Mask {
                bits: DEFAULT_MASK_BITS
            }
        );
        assert!("table:1".parse::<CoverageMode>().is_err());
        assert!("table:64:0".parse::<CoverageMode>().is_err());
        assert!("mask:0".parse::<CoverageMode>().is_err());
        assert!("mask:x".parse::<CoverageMode>().is_err());
        assert!("exact:3".parse::<CoverageMode>().is_err());
        assert!("blur".parse::<CoverageMode>().is_err());
    }

    #[test]
    fn edge_blocks_are_oriented_top_down() {
        let a = DVec2::new(0.0, 0.0);
        let b = DVec2::new(1.0, 2.0);
        let down = EdgeBlock::new(a, b).unwrap();
        let up = EdgeBlock::new(b, a).unwrap();
        assert_eq!((down.top, down.bottom, down.side), (a, b, Side::Right));
        assert_eq!((up.top, up.bottom, up.side), (a, b, Side::Left));
        assert!(EdgeBlock::new(a, DVec2::new(3.0, 0.0)).is_none());
        assert!(EdgeBlock::new(a, DVec2::new(f64::NAN, 1.0)).is_none());
        assert_eq!(down.x_at(1.0), 0.5);
        assert_eq!(down.x_at(-5.0), 0.0);
    }
}
