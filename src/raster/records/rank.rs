//! Which pixels are tagged, as the records method addresses them: [`PixelRank`] numbers the
//! tagged pixels by the rank of their bit in the tag bitmap (a record's id, with no `W × H`
//! index), [`TaggedBlocks`] says which 8 × 8 blocks hold one, and [`footprint_polygons`]
//! lists the polygons of a band whose footprint bounds meet a tagged pixel of it.

use std::ops::Range;

use bitvec::vec::BitVec;
use rayon::prelude::*;

use crate::geometry::ScreenScene;
use crate::raster::bands::Chunked;

/// Index of a record (the rank of its pixel among the tagged pixels).
pub type RecordId = u32;

/// Maps tagged pixels to dense record ids by bit rank.
#[derive(Clone, Debug)]
pub struct PixelRank {
    /// Tagged pixels before each 64-pixel block.
    before: Vec<u32>,
    words: Vec<u64>,
}

impl PixelRank {
    /// Ranks the set bits of a pixel bitmap.
    pub fn new(tags: &BitVec) -> Self {
        // The raw storage words (Lsb0: pixel k is bit k % B of word k / B), with the dead bits
        // past the end cleared.
        const { assert!(usize::BITS == 64, "tag bitmaps are read as 64-bit words") };
        let len = tags.len();
        let mut words: Vec<u64> = tags.as_raw_slice().iter().map(|&w| w as u64).collect();
        words.truncate(len.div_ceil(64));
        if let Some(last) = words.last_mut()
            && !len.is_multiple_of(64)
        {
            *last &= u64::MAX >> (64 - len % 64);
        }
        let mut before = Vec::with_capacity(words.len() + 1);
        let mut acc = 0u32;
        for w in &words {
            before.push(acc);
            acc += w.count_ones();
        }
        before.push(acc);
        Self { before, words }
    }

    /// Number of tagged pixels.
    pub fn count(&self) -> usize {
        *self.before.last().unwrap_or(&0) as usize
    }

    /// The record of pixel `index`, if it is tagged.
    #[inline]
    pub fn record(&self, index: usize) -> Option<RecordId> {
        let word = self.words[index / 64];
        let bit = index % 64;
        if word >> bit & 1 == 0 {
            return None;
        }
        Some(self.before[index / 64] + (word & ((1u64 << bit) - 1)).count_ones())
    }

    /// Records before pixel `index` (the rank of its bit among the tagged pixels).
    #[inline]
    pub fn before(&self, index: usize) -> RecordId {
        let (k, bit) = (index / 64, index % 64);
        if k == self.words.len() {
            return self.before[k];
        }
        self.before[k] + (self.words[k] & ((1u64 << bit) - 1)).count_ones()
    }

    /// Whether any pixel in `columns` of any of `rows` is tagged, for an image `width` pixels
    /// wide (word operations on the bitmap).
    pub fn any_in(
        &self,
        rows: std::ops::Range<u32>,
        columns: std::ops::Range<u32>,
        width: u32,
    ) -> bool {
        if columns.is_empty() {
            return false;
        }
        rows.into_iter().any(|j| {
            let first = j as usize * width as usize + columns.start as usize;
            let end = j as usize * width as usize + columns.end as usize;
            let (k0, k1) = (first / 64, (end - 1) / 64);
            (k0..=k1).any(|k| {
                let mut w = self.words[k];
                if k == k0 {
                    w &= u64::MAX << (first % 64);
                }
                if k == k1 && !end.is_multiple_of(64) {
                    w &= u64::MAX >> (64 - end % 64);
                }
                w != 0
            })
        })
    }

    /// Calls `visit(index, record)` for the tagged pixels in `range`, ascending — what
    /// [`Self::record`] gives pixel by pixel, by word operations (the records of successive
    /// tagged pixels are successive).
    #[inline]
    pub fn for_each_in(
        &self,
        range: std::ops::Range<usize>,
        mut visit: impl FnMut(usize, RecordId),
    ) {
        if range.is_empty() {
            return;
        }
        let (k0, k1) = (range.start / 64, (range.end - 1) / 64);
        let mut rec = self.before(range.start);
        for k in k0..=k1 {
            let mut w = self.words[k];
            if k == k0 {
                w &= u64::MAX << (range.start % 64);
            }
            if k == k1 && !range.end.is_multiple_of(64) {
                w &= u64::MAX >> (64 - range.end % 64);
            }
            while w != 0 {
                visit(k * 64 + w.trailing_zeros() as usize, rec);
                w &= w - 1;
                rec += 1;
            }
        }
    }

    /// Whether pixel `index` is tagged.
    #[inline]
    pub fn is_tagged(&self, index: usize) -> bool {
        self.words[index / 64] >> (index % 64) & 1 == 1
    }

    /// The tagged pixel indices in `range`, ascending (record id order).
    pub fn pixels_in(&self, range: std::ops::Range<usize>) -> impl Iterator<Item = usize> + '_ {
        let words = range.start / 64..range.end.div_ceil(64);
        let first = words.start;
        self.words[words]
            .iter()
            .enumerate()
            .flat_map(move |(k, &w)| {
                let mut w = w;
                std::iter::from_fn(move || {
                    (w != 0).then(|| {
                        let b = w.trailing_zeros() as usize;
                        w &= w - 1;
                        (first + k) * 64 + b
                    })
                })
            })
            .filter(move |p| range.contains(p))
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.before.as_slice()) + std::mem::size_of_val(self.words.as_slice())
    }
}

/// The `polygons` of the band `rows` whose footprint bounds (`rects`: `[columns, rows]` as
/// [`dilated_pixels`] gives them) meet a tagged pixel of the band (none when the band has no
/// tagged pixel).
pub(crate) fn footprint_polygons(
    scene: &ScreenScene,
    rank: &PixelRank,
    blocks: &TaggedBlocks,
    rects: &Chunked<[Range<u32>; 2]>,
    rows: Range<u32>,
    polygons: &[u32],
) -> Vec<u32> {
    let w = scene.width as usize;
    if rank.before(rows.start as usize * w) == rank.before(rows.end as usize * w) {
        return Vec::new();
    }
    polygons
        .iter()
        .copied()
        .filter(|&k| {
            let [columns, ys] = rects.get(k as usize);
            let ys = ys.start.max(rows.start)..ys.end.min(rows.end);
            blocks.any_in(ys.clone(), columns.clone())
                && rank.any_in(ys, columns.clone(), scene.width)
        })
        .collect()
}

/// Side of the square pixel blocks of [`TaggedBlocks`].
const BLOCK: u32 = 8;

/// Which `BLOCK × BLOCK` pixel blocks hold a tagged pixel: a few bits that reject most
/// polygons of a sparsely tagged image before [`PixelRank::any_in`] reads their rows.
pub struct TaggedBlocks {
    /// Words per row of blocks.
    stride: usize,
    /// Row-major bits, one row of blocks per `stride` words.
    bits: Vec<u64>,
}

impl TaggedBlocks {
    pub fn new(rank: &PixelRank, width: u32, height: u32) -> Self {
        let stride = width.div_ceil(BLOCK).div_ceil(64) as usize;
        let w = width as usize;
        let mut bits = vec![0u64; stride * height.div_ceil(BLOCK) as usize];
        bits.par_chunks_mut(stride.max(1))
            .enumerate()
            .for_each(|(by, row)| {
                let y0 = by * BLOCK as usize;
                for y in y0..(y0 + BLOCK as usize).min(height as usize) {
                    let base = y * w;
                    rank.for_each_in(base..base + w, |k, _| {
                        let bx = (k - base) / BLOCK as usize;
                        row[bx / 64] |= 1 << (bx % 64);
                    });
                }
            });
        Self { stride, bits }
    }

    /// Whether a block meeting `columns` of `rows` holds a tagged pixel (a superset of
    /// [`PixelRank::any_in`]).
    pub fn any_in(&self, rows: Range<u32>, columns: Range<u32>) -> bool {
        if rows.is_empty() || columns.is_empty() {
            return false;
        }
        let (b0, b1) = (columns.start / BLOCK, (columns.end - 1) / BLOCK);
        (rows.start / BLOCK..=(rows.end - 1) / BLOCK).any(|by| {
            let row = &self.bits[by as usize * self.stride..][..self.stride];
            (b0..=b1).any(|bx| row[bx as usize / 64] >> (bx % 64) & 1 == 1)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// `before`, `pixels_in`, `for_each_in` and `any_in` against bit-by-bit twins on random bitmaps whose
    /// widths are not multiples of 64.
    #[test]
    fn rank_queries_match_bit_by_bit_twins() {
        let mut rng = SplitMix64(7);
        for (width, height, density) in [(37u32, 11u32, 0.05), (64, 5, 0.3), (130, 9, 0.01)] {
            let len = (width * height) as usize;
            let mut tags = BitVec::repeat(false, len);
            for k in 0..len {
                tags.set(k, rng.next_unit() < density);
            }
            let rank = PixelRank::new(&tags);
            for k in 0..=len {
                assert_eq!(
                    rank.before(k) as usize,
                    tags[..k].count_ones(),
                    "before {k}"
                );
            }
            for (a, b) in [(0, len), (3, 200.min(len)), (len / 2, len), (5, 5)] {
                let want: Vec<usize> = (a..b).filter(|&k| tags[k]).collect();
                assert_eq!(rank.pixels_in(a..b).collect::<Vec<_>>(), want);
            }
            for _ in 0..400 {
                let a = (rng.next_unit() * len as f64) as usize;
                let b = (a + (rng.next_unit() * 150.0) as usize).min(len);
                let want: Vec<(usize, RecordId)> = (a..b)
                    .filter_map(|k| rank.record(k).map(|r| (k, r)))
                    .collect();
                let mut got = Vec::new();
                rank.for_each_in(a..b, |k, r| got.push((k, r)));
                assert_eq!(got, want, "{a}..{b}");
            }
            for _ in 0..400 {
                let j0 = (rng.next_unit() * f64::from(height)) as u32;
                let j1 = (j0 + 1 + (rng.next_unit() * 3.0) as u32).min(height);
                let i0 = (rng.next_unit() * f64::from(width)) as u32;
                let i1 = (i0 + (rng.next_unit() * 70.0) as u32).min(width);
                let want = (j0..j1).any(|j| (i0..i1).any(|i| tags[(j * width + i) as usize]));
                assert_eq!(
                    rank.any_in(j0..j1, i0..i1, width),
                    want,
                    "{j0}..{j1} × {i0}..{i1}"
                );
            }
        }
    }

    #[test]
    fn tagged_blocks_answer_for_the_whole_blocks() {
        let (w, h) = (77u32, 45u32);
        let mut rng = crate::rng::SplitMix64(7);
        let mut next = move |n: u32| (rng.next_u64() % u64::from(n)) as u32;
        for density in [1, 20, 400] {
            let mut tags = BitVec::repeat(false, (w * h) as usize);
            for _ in 0..density {
                tags.set((next(w) + next(h) * w) as usize, true);
            }
            let rank = PixelRank::new(&tags);
            let blocks = TaggedBlocks::new(&rank, w, h);
            for _ in 0..2000 {
                let (x0, y0) = (next(w + 1), next(h + 1));
                let (x1, y1) = (x0 + next(w + 1 - x0), y0 + next(h + 1 - y0));
                // Naively: a tagged pixel in some block the rectangle meets.
                let whole = |lo: u32, hi: u32, n: u32| {
                    (lo / BLOCK * BLOCK)..(hi.div_ceil(BLOCK) * BLOCK).min(n)
                };
                let expected = x0 < x1
                    && y0 < y1
                    && whole(y0, y1, h)
                        .any(|j| whole(x0, x1, w).any(|i| tags[(j * w + i) as usize]));
                let got = blocks.any_in(y0..y1, x0..x1);
                assert_eq!(got, expected, "rect {x0}..{x1} × {y0}..{y1}");
                assert!(got || !rank.any_in(y0..y1, x0..x1, w));
            }
        }
    }
}
