//! The record store of a band whose candidates outgrow their budget (DESIGN §7, "Store";
//! [`super::band`]): `K` fragment slots per record, kept sorted nearest first, and a tail
//! ([`super::tail`]) for each record that overflows, allocated when it does. Fragments are
//! inserted as the draw makes them: the kept set is "the `K` nearest visible fragments" and
//! the tail "every other visible fragment" — both functions of the set of fragments alone,
//! folded with order-independent operations — so the state is the one the candidate list
//! reaches, for every order of the input polygons. Memory: `K` slots (16 bytes each) per
//! record of the band, and per overflowing record its tail.

use glam::DVec2;

use super::fragment::Fragment;
use super::setup::Setups;
use super::tail::{TailContext, TailSample, TailScratch, TailSums};

/// No tail for this record.
const NO_TAIL: u32 = u32::MAX;

/// `K` slots per record and the tails.
#[derive(Clone, Debug, Default)]
pub struct BoundedStore {
    k: usize,
    /// Tail samples per tail.
    tail_bits: usize,
    /// Slots of record `r`: `r·K..r·K + len[r]`.
    slots: Vec<Fragment>,
    len: Vec<u32>,
    /// Tail index per record, or `NO_TAIL`.
    tail_of: Vec<u32>,
    tails: Vec<TailSums>,
    tail_samples: Vec<TailSample>,
    /// Scratch of folding.
    scratch: TailScratch,
}

impl BoundedStore {
    /// Empties the store for `records` records of `k` slots, tails of `tail_bits` samples.
    pub fn reset(&mut self, records: usize, k: usize, tail_bits: usize) {
        self.k = k;
        self.tail_bits = tail_bits;
        self.slots.clear();
        self.slots.resize(records * k, Fragment::default());
        self.len.clear();
        self.len.resize(records, 0);
        self.tail_of.clear();
        self.tail_of.resize(records, NO_TAIL);
        self.tails.clear();
        self.tail_samples.clear();
    }

    /// Adds the visible fragment `frag` (`F ≠ 0`) of record `r` at the pixel centred on `c`:
    /// into its slots in order, or — the farther of it and the farthest kept one — into the
    /// record's tail.
    pub fn insert(&mut self, r: usize, frag: Fragment, c: DVec2, tail: &TailContext<'_>) {
        let setups: &Setups = tail.setups;
        let start = r * self.k;
        let len = self.len[r] as usize;
        if len == self.k {
            let last = self.slots[start + len - 1];
            if !setups.before(&frag, &last) {
                self.fold(r, &frag, c, tail);
                return;
            }
            self.fold(r, &last, c, tail);
            self.len[r] -= 1;
        }
        let len = self.len[r] as usize;
        let mut pos = len;
        while pos > 0 && setups.before(&frag, &self.slots[start + pos - 1]) {
            self.slots[start + pos] = self.slots[start + pos - 1];
            pos -= 1;
        }
        self.slots[start + pos] = frag;
        self.len[r] += 1;
    }

    fn fold(&mut self, r: usize, frag: &Fragment, c: DVec2, tail: &TailContext<'_>) {
        if self.tail_of[r] == NO_TAIL {
            self.tail_of[r] = self.tails.len() as u32;
            self.tails.push(TailSums::default());
            self.tail_samples
                .extend(std::iter::repeat_n(TailSample::EMPTY, self.tail_bits));
        }
        let t = self.tail_of[r] as usize;
        let samples = &mut self.tail_samples[t * self.tail_bits..(t + 1) * self.tail_bits];
        tail.fold(&mut self.tails[t], samples, frag, c, &mut self.scratch);
    }

    /// The kept fragments of record `r`, nearest first.
    pub fn fragments(&self, r: usize) -> &[Fragment] {
        &self.slots[r * self.k..r * self.k + self.len[r] as usize]
    }

    /// The tail of record `r`, if it overflowed.
    pub fn tail(&self, r: usize) -> Option<(&TailSums, &[TailSample])> {
        let t = self.tail_of[r];
        (t != NO_TAIL).then(|| {
            let t = t as usize;
            (
                &self.tails[t],
                &self.tail_samples[t * self.tail_bits..(t + 1) * self.tail_bits],
            )
        })
    }

    /// Records that overflowed.
    pub fn overflows(&self) -> u64 {
        self.tails.len() as u64
    }

    /// Bytes allocated.
    pub fn bytes(&self) -> usize {
        self.slots.capacity() * std::mem::size_of::<Fragment>()
            + (self.len.capacity() + self.tail_of.capacity()) * 4
            + self.tails.capacity() * std::mem::size_of::<TailSums>()
            + self.tail_samples.capacity() * std::mem::size_of::<TailSample>()
            + self.scratch.bytes()
    }
}
