//! Sub-sample masks over the filter footprint (DESIGN §5, §7).
//!
//! `B` sub-samples cover the footprint `[cx - r, cx + r]²` on a stratified grid of
//! `cols × rows` cells, one sample at each cell's centre. For `B` a perfect square (16, 64,
//! 256, 1024, 4096) the grid is `√B × √B`; otherwise `rows` is the largest divisor of `B` not
//! above `√B` and `cols = B / rows` (32 → 8 × 4, 128 → 16 × 8; a prime `B` gives one row).
//! Each sample carries the exact filter weight of its cell, `Filter::rect_weight`, so the
//! weights over the whole footprint sum to 1 (to rounding) and the weighted count converges to
//! `F(P, c)` as `B` grows (the midpoint rule on cells). Bit `k = row · cols + col`, rows top to
//! bottom, in `u64` words, least significant bit first (`bitvec`'s `Lsb0`).
//!
//! A sample `(sx, sy)` is inside `P` when `x_L(sy) ≤ sx < x_R(sy)` and `sy` lies in an edge's
//! half-open range `[top, bottom)`, with the edge crossings computed from the top-down
//! [`EdgeBlock`]s: polygons that tile the plane claim every sample exactly once.

use bitvec::prelude::{BitSlice, BitVec, Lsb0};
use glam::DVec2;

use super::{CoverageModeError, EdgeBlock, Side};
use crate::filter::Filter;
use crate::geometry::floor::ceil_i64;

/// Largest accepted `B`.
pub const MAX_BITS: u32 = 4096;
/// Most sample rows (`rows ≤ √B`).
const MAX_ROWS: usize = 64;

/// A prepared sample set for one filter.
#[derive(Clone, Debug)]
pub struct MaskCoverage {
    radius: f64,
    cols: usize,
    rows: usize,
    /// Cell width and height, pixels.
    cell: DVec2,
    /// `S` at the column boundaries (`cols + 1` values, first exactly 0, last exactly 1).
    col_prefix: Vec<f64>,
    /// Weight of each row of cells, `S(y_{j+1}) - S(y_j)`.
    row_weight: Vec<f64>,
    /// Weight of each sample, row-major.
    weights: Vec<f64>,
    /// For rows a whole number of bytes long: `byte_sums[b][v]` is the summed column weight of
    /// the columns set in byte value `v` at byte `b` of a row, so a mask's weight is
    /// `Σ_rows row_weight · Σ_bytes byte_sums` (the weights are separable).
    byte_sums: Vec<[f64; 256]>,
}

/// Sample-column range `[lo, hi)` of one row; `lo = -1` / `hi = MAX` until an edge is seen.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RowSpan {
    lo: i32,
    hi: i32,
}

impl RowSpan {
    /// Narrows the span by an edge on `side` with `column` sample columns left of it.
    #[inline]
    fn narrow(&mut self, side: Side, column: i32) {
        match side {
            Side::Left => self.lo = self.lo.max(column),
            Side::Right => self.hi = self.hi.min(column),
        }
    }
}

impl MaskCoverage {
    /// `bits` samples (1..=[`MAX_BITS`]) for `filter`.
    pub fn new(filter: Filter, bits: u32) -> Result<Self, CoverageModeError> {
        if !(1..=MAX_BITS).contains(&bits) {
            return Err(CoverageModeError::MaskBits(bits));
        }
        let b = bits as usize;
        let rows = (1..=b.isqrt())
            .rev()
            .find(|&d| b.is_multiple_of(d))
            .unwrap_or(1);
        let cols = b / rows;
        let r = filter.radius();
        let cell = DVec2::new(2.0 * r / cols as f64, 2.0 * r / rows as f64);
        let edge = |k: usize, n: usize| -r + 2.0 * r * k as f64 / n as f64;
        let col_prefix: Vec<f64> = (0..=cols)
            .map(|i| filter.partial_sum(edge(i, cols)))
            .collect();
        let row_weight: Vec<f64> = (0..rows)
            .map(|j| filter.interval_weight(edge(j, rows), edge(j + 1, rows)))
            .collect();
        let mut weights = Vec::with_capacity(b);
        for j in 0..rows {
            for i in 0..cols {
                weights.push(filter.rect_weight(
                    edge(i, cols),
                    edge(i + 1, cols),
                    edge(j, rows),
                    edge(j + 1, rows),
                ));
            }
        }
        let byte_sums = if cols.is_multiple_of(8) {
            (0..cols / 8)
                .map(|b| {
                    let mut t = [0.0; 256];
                    for (v, sum) in t.iter_mut().enumerate() {
                        *sum = (0..8)
                            .filter(|bit| v >> bit & 1 == 1)
                            .map(|bit| col_prefix[b * 8 + bit + 1] - col_prefix[b * 8 + bit])
                            .sum();
                    }
                    t
                })
                .collect()
        } else {
            Vec::new()
        };
        Ok(Self {
            radius: r,
            cols,
            rows,
            cell,
            col_prefix,
            row_weight,
            weights,
            byte_sums,
        })
    }

    /// Radius of the footprint the samples cover, pixels.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// `B`.
    pub fn bits(&self) -> usize {
        self.cols * self.rows
    }

    /// `(cols, rows)` of the sample grid.
    pub fn grid(&self) -> (usize, usize) {
        (self.cols, self.rows)
    }

    /// `u64` words per mask.
    pub fn words(&self) -> usize {
        self.bits().div_ceil(64)
    }

    /// The weight of the whole footprint (every sample set): 1 up to rounding.
    pub fn total_weight(&self) -> f64 {
        self.row_weight.iter().sum::<f64>() * (self.col_prefix[self.cols] - self.col_prefix[0])
    }

    /// The weight of each sample (bit order).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Sample `k`'s position relative to the pixel centre.
    pub fn offset(&self, k: usize) -> DVec2 {
        let (i, j) = (k % self.cols, k / self.cols);
        DVec2::new(
            -self.radius + (i as f64 + 0.5) * self.cell.x,
            -self.radius + (j as f64 + 0.5) * self.cell.y,
        )
    }

    /// Samples (columns or rows) whose centre offset is below `t` (relative to the centre).
    #[inline]
    fn count_below(&self, t: f64, cell: f64, n: usize) -> i32 {
        ceil_i64((t + self.radius) / cell - 0.5).clamp(0, n as i64) as i32
    }

    /// The sample rows `[j0, j1)` inside `e`'s half-open height range, for the footprint
    /// centred on `c`.
    #[inline]
    fn rows_of(&self, e: &EdgeBlock, c: DVec2) -> (usize, usize) {
        let j0 = self.count_below(e.top.y - c.y, self.cell.y, self.rows) as usize;
        let j1 = self.count_below(e.bottom.y - c.y, self.cell.y, self.rows) as usize;
        (j0, j1)
    }

    /// The sample columns left of `e` in sample row `j`.
    #[inline]
    fn column_of(&self, e: &EdgeBlock, c: DVec2, j: usize) -> i32 {
        let sy = c.y + (-self.radius + (j as f64 + 0.5) * self.cell.y);
        self.count_below(e.x_at(sy) - c.x, self.cell.x, self.cols)
    }

    /// Every row's span before any edge is seen.
    fn open_spans(&self, spans: &mut [RowSpan; MAX_ROWS]) {
        for s in spans.iter_mut().take(self.rows) {
            *s = RowSpan {
                lo: -1,
                hi: i32::MAX,
            };
        }
    }

    /// The column range of every sample row, from edge blocks that include every edge meeting
    /// the footprint's rows.
    fn row_spans<I: IntoIterator<Item = EdgeBlock>>(
        &self,
        edges: I,
        c: DVec2,
        spans: &mut [RowSpan; MAX_ROWS],
    ) {
        self.open_spans(spans);
        for e in edges {
            let (j0, j1) = self.rows_of(&e, c);
            if j1 <= j0 {
                continue;
            }
            // Every step from the row to its column count is monotone in the row (the sample
            // heights, `x_at` along a finite edge, the count), so when the first and last rows
            // agree, every row between has their count: an edge beside the footprint, or
            // steep within it, costs two rows.
            let (first, last) = (self.column_of(&e, c, j0), self.column_of(&e, c, j1 - 1));
            let uniform = first == last
                && (e.bottom.x - e.top.x).is_finite()
                && (e.bottom.y - e.top.y).is_finite();
            for (j, span) in spans.iter_mut().enumerate().take(j1).skip(j0) {
                let i = if uniform || j == j0 {
                    first
                } else if j == j1 - 1 {
                    last
                } else {
                    self.column_of(&e, c, j)
                };
                span.narrow(e.side, i);
            }
        }
    }

    /// The plain twin of [`Self::row_spans`], equal to it: every row's count computed.
    #[cfg(test)]
    fn row_spans_plain<I: IntoIterator<Item = EdgeBlock>>(
        &self,
        edges: I,
        c: DVec2,
        spans: &mut [RowSpan; MAX_ROWS],
    ) {
        self.open_spans(spans);
        for e in edges {
            let (j0, j1) = self.rows_of(&e, c);
            for (j, span) in spans.iter_mut().enumerate().take(j1).skip(j0) {
                span.narrow(e.side, self.column_of(&e, c, j));
            }
        }
    }

    /// The weighted count of samples inside the polygon bounded by `edges` (see
    /// [`Coverage::eval_edges`](super::Coverage::eval_edges)).
    pub fn coverage_of_edges<I: IntoIterator<Item = EdgeBlock>>(&self, edges: I, c: DVec2) -> f64 {
        let mut spans = [RowSpan { lo: 0, hi: 0 }; MAX_ROWS];
        self.row_spans(edges, c, &mut spans);
        let mut acc = 0.0;
        for (span, w) in spans.iter().zip(&self.row_weight) {
            if span.lo >= 0 && span.hi != i32::MAX && span.hi > span.lo {
                acc += w * (self.col_prefix[span.hi as usize] - self.col_prefix[span.lo as usize]);
            }
        }
        acc
    }

    /// Writes the mask of the polygon bounded by `edges` into `words` (cleared first; bits
    /// past the end of `words` are dropped).
    pub fn mask_edges_into<I: IntoIterator<Item = EdgeBlock>>(
        &self,
        edges: I,
        c: DVec2,
        words: &mut [u64],
    ) {
        let mut spans = [RowSpan { lo: 0, hi: 0 }; MAX_ROWS];
        self.row_spans(edges, c, &mut spans);
        words.fill(0);
        for (j, span) in spans.iter().take(self.rows).enumerate() {
            if span.lo >= 0 && span.hi != i32::MAX && span.hi > span.lo {
                let base = j * self.cols;
                set_range(words, base + span.lo as usize, base + span.hi as usize);
            }
        }
    }

    /// The mask with every sub-sample set (a polygon containing the whole footprint).
    pub fn full_mask(&self) -> Vec<u64> {
        let mut words = vec![0u64; self.words()];
        self.mask_into(
            &crate::geometry::clip::rect(-1e9, -1e9, 1e9, 1e9),
            DVec2::ZERO,
            &mut words,
        );
        words
    }

    /// Writes the mask of `poly` at pixel centre `center` into `words`.
    pub fn mask_into(&self, poly: &[DVec2], center: DVec2, words: &mut [u64]) {
        self.mask_edges_into(EdgeBlock::of_polygon(poly), center, words);
    }

    /// The mask of `poly` at pixel centre `center`, `B` bits.
    pub fn mask_of(&self, poly: &[DVec2], center: DVec2) -> BitVec<u64, Lsb0> {
        let mut words = vec![0u64; self.words()];
        self.mask_into(poly, center, &mut words);
        let mut bits = BitVec::from_vec(words);
        bits.truncate(self.bits());
        bits
    }

    /// The summed weight of the set bits (bits past `B` are ignored).
    pub fn weight_of(&self, bits: &BitSlice<u64, Lsb0>) -> f64 {
        bits.iter_ones()
            .map_while(|k| self.weights.get(k))
            .sum::<f64>()
    }

    /// [`weight_of`](Self::weight_of) on raw words: by byte tables where rows are whole bytes
    /// (B = 64, 256, 1024, …), else bit by bit ([`Self::weight_of_words_bitwise`]). The two
    /// agree to rounding (`tests::byte_tables_match_the_bitwise_sum`).
    pub fn weight_of_words(&self, words: &[u64]) -> f64 {
        if self.byte_sums.is_empty() || words.len() * 64 < self.bits() {
            return self.weight_of_words_bitwise(words);
        }
        let row_bytes = self.cols / 8;
        let mut acc = 0.0;
        for (j, &rw) in self.row_weight.iter().enumerate() {
            let mut row = 0.0;
            for (b, table) in self.byte_sums.iter().enumerate() {
                let k = j * row_bytes + b;
                let byte = (words[k / 8] >> ((k % 8) * 8)) as u8;
                row += table[byte as usize];
            }
            if row != 0.0 {
                acc += rw * row;
            }
        }
        acc
    }

    /// The plain twin of [`Self::weight_of_words`]: the sum of the set bits' weights.
    pub fn weight_of_words_bitwise(&self, words: &[u64]) -> f64 {
        let mut acc = 0.0;
        for (w, &word) in words.iter().enumerate() {
            let mut rest = word;
            while rest != 0 {
                let k = w * 64 + rest.trailing_zeros() as usize;
                match self.weights.get(k) {
                    Some(weight) => acc += weight,
                    None => return acc,
                }
                rest &= rest - 1;
            }
        }
        acc
    }
}

/// Sets bits `[start, end)` of `words` (those that fit).
fn set_range(words: &mut [u64], start: usize, end: usize) {
    let end = end.min(words.len() * 64);
    let mut k = start;
    while k < end {
        let w = k / 64;
        let bit = k % 64;
        let n = (end - k).min(64 - bit);
        let run = if n == 64 {
            u64::MAX
        } else {
            ((1u64 << n) - 1) << bit
        };
        words[w] |= run;
        k += n;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::clip;

    #[test]
    fn byte_tables_match_the_bitwise_sum() {
        let mut state = 0x1234_5678_9abc_def0u64;
        for f in Filter::ALL {
            for b in [64, 256, 1024] {
                let m = MaskCoverage::new(f, b).unwrap();
                for _ in 0..50 {
                    let words: Vec<u64> = (0..m.words())
                        .map(|_| {
                            state ^= state << 13;
                            state ^= state >> 7;
                            state ^= state << 17;
                            state
                        })
                        .collect();
                    let (fast, plain) =
                        (m.weight_of_words(&words), m.weight_of_words_bitwise(&words));
                    assert!((fast - plain).abs() < 1e-12, "{f} {b}: {fast} vs {plain}");
                }
                let full = vec![u64::MAX; m.words()];
                assert!((m.weight_of_words(&full) - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn grids_and_weights() {
        for (b, grid) in [(16, (4, 4)), (256, (16, 16)), (32, (8, 4)), (7, (7, 1))] {
            let m = MaskCoverage::new(Filter::Tent2, b).unwrap();
            assert_eq!(m.grid(), grid);
            let total: f64 = m.weights().iter().sum();
            assert!((total - 1.0).abs() < 1e-14, "{b}: {total}");
        }
        assert!(MaskCoverage::new(Filter::Box, 0).is_err());
        assert!(MaskCoverage::new(Filter::Box, MAX_BITS + 1).is_err());
    }

    #[test]
    fn mask_bits_match_a_point_in_polygon_test() {
        let poly = [
            DVec2::new(0.1, 0.2),
            DVec2::new(1.3, 0.45),
            DVec2::new(0.7, 1.6),
        ];
        let center = DVec2::new(0.5, 0.5);
        for f in [Filter::Box, Filter::Mitchell] {
            let m = MaskCoverage::new(f, 1024).unwrap();
            let bits = m.mask_of(&poly, center);
            let planes = clip::half_planes(&poly);
            for k in 0..m.bits() {
                let p = center + m.offset(k);
                let inside = planes.iter().all(|h| h.eval(p) < 0.0);
                assert_eq!(bits[k], inside, "{f} bit {k} at {p}");
            }
            let direct = m.coverage_of_edges(EdgeBlock::of_polygon(&poly), center);
            assert!((m.weight_of(&bits) - direct).abs() < 1e-14);
            assert!((m.weight_of_words(bits.as_raw_slice()) - direct).abs() < 1e-14);
        }
    }

    proptest::proptest! {
        /// The row spans that skip an edge's uniform rows equal the plain ones computing every
        /// row (so the masks and weighted counts made from them are equal bit for bit), for any
        /// edges — convex or not, tiny or far beyond the footprint, up to coordinates where
        /// `x_at` overflows — and any sample grid.
        #[test]
        fn uniform_rows_equal_the_plain_spans(
            pts in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 3..7),
            scale in proptest::sample::select(vec![0.01, 1.0, 3.0, 40.0, 1e6, 1e300, 1.7e308]),
            center in (-2.0f64..2.0, -2.0f64..2.0),
            bits in proptest::sample::select(vec![1u32, 7, 16, 32, 64, 256, 1024, 4096]),
            filter in proptest::sample::select(Filter::ALL.to_vec()),
        ) {
            let m = MaskCoverage::new(filter, bits).unwrap();
            let poly: Vec<DVec2> = pts.iter().map(|&(x, y)| DVec2::new(x, y) * scale).collect();
            let c = DVec2::new(center.0, center.1);
            let mut fast = [RowSpan { lo: 0, hi: 0 }; MAX_ROWS];
            let mut plain = [RowSpan { lo: 1, hi: 1 }; MAX_ROWS];
            m.row_spans(EdgeBlock::of_polygon(&poly), c, &mut fast);
            m.row_spans_plain(EdgeBlock::of_polygon(&poly), c, &mut plain);
            proptest::prop_assert_eq!(&fast[..m.rows], &plain[..m.rows]);
        }
    }

    #[test]
    fn set_range_spans_words() {
        let mut w = [0u64; 3];
        set_range(&mut w, 60, 130);
        assert_eq!(w[0], 0xF << 60);
        assert_eq!(w[1], u64::MAX);
        assert_eq!(w[2], 0b11);
        set_range(&mut w, 190, 400);
        assert_eq!(w[2] >> 62, 0b11);
    }
}
