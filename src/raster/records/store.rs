//! The sparse coverage-record store (DESIGN §7, "Store"): one record per tagged pixel, each
//! keeping its `K` nearest fragments exactly and folding the rest into one tail aggregate.
//!
//! Memory follows the scene: records exist only at tagged pixels (addressed by the rank of
//! the pixel's bit in the tag bitmap, so there is no `W × H` index), and each record gets
//! exactly `min(count, K)` fragment slots, where `count` is the number of visible candidates
//! measured in a counting pass before drawing. Only records that really overflow get a tail.
//!
//! Order independence: the cull depth of a record (the least far depth of any fragment that
//! covers the whole footprint) is computed in its own pass first, so whether a fragment is
//! hidden is known before anything is stored. Then the kept set is "the K nearest visible
//! fragments" and the tail "every other visible fragment" — both functions of the set of
//! fragments alone — and the tail's sums are integers (fixed point), so the final state is
//! the same for every order of the input polygons.
//!
//! **Fragments keep no masks and no geometry.** A fragment names its polygon, and every
//! polygon of the scene stays in memory until the resolve, so its sub-sample mask and its
//! geometric region at the record's pixel are pure functions of (polygon, pixel) that the
//! resolve recomputes when it needs them — bit for bit what the draw pass would have stored
//! (`tests/records.rs`, `lazy_masks_equal_the_tilers_row_masks`). A slot therefore costs one
//! [`Fragment`]; only a record that overflows keeps masks: its tail's OR of the folded
//! fragments' masks, computed as each fragment folds.

use bitvec::vec::BitVec;
use glam::Vec3;

use super::fragment::{FixedSum, Fragment, OrderKey};

/// Index of a record (the rank of its pixel among the tagged pixels).
pub type RecordId = u32;

/// No tail for this record.
const NO_TAIL: u32 = u32::MAX;

/// The aggregate of a record's fragments beyond its `K` nearest.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tail {
    /// Σ F·colour, fixed point per channel.
    pub weighted_color: [FixedSum; 3],
    /// Σ F, fixed point.
    pub coverage: FixedSum,
    /// Least centre depth of the folded fragments.
    pub nearest: f32,
    /// Number of fragments folded.
    pub count: u32,
}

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

/// Per-record state sized by the cull and count passes, then filled by the draw pass.
#[derive(Clone, Debug)]
pub struct RecordStore {
    /// Mask words per fragment.
    mask_words: usize,
    /// Least far-depth of a fragment covering the whole footprint (`+∞` when none).
    cull_depth: Vec<f32>,
    /// Slot range of record `r`: `start[r]..start[r + 1]`.
    start: Vec<u32>,
    /// Slots used.
    len: Vec<u8>,
    fragments: Vec<Fragment>,
    /// Tail index per record, or `NO_TAIL`.
    tail_of: Vec<u32>,
    tails: Vec<Tail>,
    /// OR of the folded fragments' masks, `mask_words` per tail.
    tail_masks: Vec<u64>,
    /// The mask of the fragment being folded.
    fold_mask: Vec<u64>,
    /// Fragments folded into tails.
    pub tail_folds: u64,
}

impl RecordStore {
    /// Cull depths for `records` records, all `+∞`; slots come with [`Self::allocate`].
    pub fn new(records: usize, mask_words: usize) -> Self {
        Self {
            mask_words,
            cull_depth: vec![f32::INFINITY; records],
            start: Vec::new(),
            len: Vec::new(),
            fragments: Vec::new(),
            tail_of: Vec::new(),
            tails: Vec::new(),
            tail_masks: Vec::new(),
            fold_mask: vec![0; mask_words],
            tail_folds: 0,
        }
    }

    /// Number of records.
    pub fn records(&self) -> usize {
        self.cull_depth.len()
    }

    /// Cull pass: a fragment covering the whole footprint of `r` whose depth over the
    /// footprint is at most `far` hides everything entirely beyond `far`.
    #[inline]
    pub fn offer_cull(&mut self, r: RecordId, far: f32) {
        let c = &mut self.cull_depth[r as usize];
        *c = c.min(far);
    }

    /// Whether a fragment whose nearest depth over the footprint is `near` is hidden.
    #[inline]
    pub fn is_hidden(&self, r: RecordId, near: f32) -> bool {
        near > self.cull_depth[r as usize]
    }

    /// Count pass: record `r` is settled — its one visible candidate covers the whole
    /// footprint and is the z-buffer's sample there, so the pixel keeps the z-buffer's colour
    /// (what its resolve would give: that colour × 1). It hides every fragment from now on
    /// (the draw pass stores none) and takes no slot (its count is zero).
    pub fn settle(&mut self, r: RecordId) {
        // Cull depths are otherwise finite or `+∞` (finite scenes), so `-∞` marks it.
        self.cull_depth[r as usize] = f32::NEG_INFINITY;
    }

    /// Whether record `r` was settled ([`Self::settle`]).
    #[inline]
    pub fn is_settled(&self, r: RecordId) -> bool {
        self.cull_depth[r as usize] == f32::NEG_INFINITY
    }

    /// Allocates slots from the counts of visible candidates per record (count pass),
    /// capped at `k`; records whose count exceeds `k` get a tail.
    pub fn allocate(&mut self, counts: &[u32], k: usize) {
        debug_assert_eq!(counts.len(), self.records());
        self.start = Vec::with_capacity(counts.len() + 1);
        let mut acc = 0u32;
        self.tail_of = vec![NO_TAIL; counts.len()];
        for (r, &c) in counts.iter().enumerate() {
            self.start.push(acc);
            acc += c.min(k as u32);
            if c as usize > k {
                self.tail_of[r] = self.tails.len() as u32;
                self.tails.push(Tail {
                    nearest: f32::INFINITY,
                    ..Tail::default()
                });
            }
        }
        self.start.push(acc);
        self.tail_masks = vec![0; self.tails.len() * self.mask_words];
        self.len = vec![0; counts.len()];
        self.fragments = vec![Fragment::default(); acc as usize];
    }

    /// Draw pass: adds a visible fragment to record `r`: `make()`, whose [`Fragment::order`]
    /// is `order`. The kept slots stay sorted by that order; when they are full, the farther
    /// of the farthest kept fragment and the new one is folded into the tail, its mask written
    /// by `mask_of` (only records that overflow ever call it). `make` runs once, where its
    /// fragment goes: built in place, a kept fragment is not copied through the stack (which
    /// stalled the draw pass on store forwarding).
    #[inline]
    pub fn insert(
        &mut self,
        r: RecordId,
        order: OrderKey,
        make: impl FnOnce() -> Fragment,
        mut mask_of: impl FnMut(&Fragment, &mut [u64]),
    ) {
        let r = r as usize;
        let start = self.start[r] as usize;
        let cap = self.start[r + 1] as usize - start;
        let len = self.len[r] as usize;
        let last = start + cap.saturating_sub(1);
        if len == cap {
            if cap == 0 || self.fragments[last].order() <= order {
                let frag = make();
                debug_assert!(frag.order() == order);
                self.fold(r, &frag, &mut mask_of);
                return;
            }
            // Evict the farthest kept fragment to the tail to make room.
            let evicted = self.fragments[last];
            self.fold(r, &evicted, &mut mask_of);
            self.len[r] -= 1;
        }
        let len = self.len[r] as usize;
        let mut pos = len;
        while pos > 0 && self.fragments[start + pos - 1].order() > order {
            self.fragments[start + pos] = self.fragments[start + pos - 1];
            pos -= 1;
        }
        self.fragments[start + pos] = make();
        debug_assert!(self.fragments[start + pos].order() == order);
        self.len[r] += 1;
    }

    fn fold(&mut self, r: usize, frag: &Fragment, mask_of: &mut impl FnMut(&Fragment, &mut [u64])) {
        let t = self.tail_of[r];
        assert!(t != NO_TAIL, "record {r} overflowed its counted capacity");
        let w = self.mask_words;
        let tail = &mut self.tails[t as usize];
        let f = f64::from(frag.coverage);
        for c in 0..3 {
            tail.weighted_color[c].add(f * f64::from(frag.color[c]));
        }
        tail.coverage.add(f);
        tail.nearest = tail.nearest.min(frag.depth);
        tail.count += 1;
        mask_of(frag, &mut self.fold_mask);
        for (dst, src) in self.tail_masks[t as usize * w..(t as usize + 1) * w]
            .iter_mut()
            .zip(&self.fold_mask)
        {
            *dst |= src;
        }
        self.tail_folds += 1;
    }

    /// The kept fragments of record `r`, nearest first.
    pub fn fragments(&self, r: RecordId) -> &[Fragment] {
        let r = r as usize;
        let start = self.start[r] as usize;
        &self.fragments[start..start + self.len[r] as usize]
    }

    /// The tail of record `r` and the union of its fragments' masks, if it overflowed.
    pub fn tail(&self, r: RecordId) -> Option<(&Tail, &[u64])> {
        let t = self.tail_of[r as usize] as usize;
        let w = self.mask_words;
        (t != NO_TAIL as usize).then(|| (&self.tails[t], &self.tail_masks[t * w..(t + 1) * w]))
    }

    /// Records that overflowed `K`.
    pub fn overflows(&self) -> u64 {
        self.tails.len() as u64
    }

    /// Fragments stored in kept slots.
    pub fn stored(&self) -> u64 {
        self.len.iter().map(|&l| u64::from(l)).sum()
    }

    /// Bytes held by the store.
    pub fn bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(self.cull_depth.as_slice())
            + size_of_val(self.start.as_slice())
            + size_of_val(self.len.as_slice())
            + size_of_val(self.fragments.as_slice())
            + size_of_val(self.tail_of.as_slice())
            + size_of_val(self.tails.as_slice())
            + size_of_val(self.tail_masks.as_slice())
            + size_of_val(self.fold_mask.as_slice())
    }
}

impl Tail {
    /// Mean colour of the folded fragments (coverage-weighted).
    pub fn color(&self) -> Vec3 {
        let f = self.coverage.value();
        if f == 0.0 {
            return Vec3::ZERO;
        }
        Vec3::new(
            (self.weighted_color[0].value() / f) as f32,
            (self.weighted_color[1].value() / f) as f32,
            (self.weighted_color[2].value() / f) as f32,
        )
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
}
