//! The tail of a record (DESIGN §7, "Store"): every visible fragment beyond the record's `K`
//! nearest, folded into a bounded per-sub-sample visibility block, so that a deep record
//! degrades toward per-sample visibility instead of toward an average of everything folded.
//!
//! The block has `S = min(B, 64)` samples ([`tail_bits`]; `B` the mask bits), on the stratified
//! grid of [`MaskCoverage`] with `S` bits. Folding a fragment writes, at each sample its mask
//! covers, the fragment's depth there and its setup, where it is nearer than what the sample
//! holds (nearest wins, ties by the tie order: a total order, so the block is the same for
//! any order of folding — the image does not depend on the order of the input polygons). A fragment smaller than one sample — its mask is empty — keeps its exact
//! `F` in fixed-point sums instead, so its weight never vanishes.
//!
//! The resolve ([`TailContext::visible`]) takes, behind the kept fragments (samples their masks
//! cover are hidden), each sample's nearest fragment `j`, weighted by the sample's filter
//! weight times `F_j / W_j`, where `W_j` is the weight of `j`'s whole mask: a fragment that
//! wins all its samples gives exactly `F_j` (its energy is kept where nothing hides it), and
//! one that loses some gives `F_j` times the weighted fraction of its mask left visible — the
//! kept fragments' mask rule. The weights are taken as absolute values, so that a kernel's
//! negative lobes cannot make the fraction blow up (for a non-negative kernel they are the
//! weights themselves). The caller caps the tail's weight at what the kept fragments
//! left of the footprint, so the weights never exceed the footprint's and no pixel is
//! brighter than the colours that reach it.
//!
//! A block holds 8 bytes per sample (`S = 64`: 512 bytes), for records that overflow only.

use glam::{DVec2, Vec3};

use super::fragment::{FixedSum, Fragment, depth_at};
use super::setup::Setups;
use crate::coverage::{Coverage, MaskCoverage};
use crate::geometry::ScreenScene;
use crate::ordered::ordered_bits;

/// Most samples of a tail block.
pub const MAX_TAIL_BITS: u32 = 64;

/// The tail block's sample count for `mask_bits` mask bits: `min(B, 64)`.
pub fn tail_bits(mask_bits: u32) -> u32 {
    mask_bits.clamp(1, MAX_TAIL_BITS)
}

/// The nearest folded fragment at one sample of a tail block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TailSample {
    /// Its depth at the sample.
    depth: f32,
    /// Its setup, with [`FULL`] in the top bit; [`EMPTY`] when no folded fragment covers the
    /// sample.
    setup: u32,
}

/// The flag bit of [`TailSample::setup`].
const SAMPLE_FULL: u32 = 1 << 31;
/// No fragment at the sample.
const EMPTY: u32 = u32::MAX;

impl TailSample {
    /// A sample no fragment covers.
    pub const EMPTY: TailSample = TailSample {
        depth: f32::INFINITY,
        setup: EMPTY,
    };
}

/// The fixed-point sums of a tail's fragments that cover no sample, and the count folded.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TailSums {
    /// Σ F·colour of the fragments that cover no sample.
    color: [FixedSum; 3],
    /// Σ F of those.
    coverage: FixedSum,
    /// Fragments folded.
    pub folded: u32,
}

/// What folding and resolving a tail read: the scene, the setups, the tail's sample set and
/// the evaluator of `F`.
pub struct TailContext<'a> {
    pub scene: &'a ScreenScene,
    pub setups: &'a Setups,
    /// `S` samples ([`tail_bits`]).
    pub masks: &'a MaskCoverage,
    /// Every sample set.
    pub full: &'a [u64],
    pub coverage: &'a Coverage,
}

impl TailContext<'_> {
    /// The weight per unit of absolute sample weight of a fragment whose tail mask is
    /// `mask`: `F / A`, `A` the mask's absolute weight (`Σ |w|`, the weight itself for a
    /// non-negative kernel), so that its samples together weigh `F`.
    fn density(&self, setup: u32, full: bool, c: DVec2, mask: &[u64]) -> f64 {
        let absolute = self.absolute_weight(mask);
        if absolute > 0.0 {
            f64::from(self.setups.coverage(self.coverage, setup, full, c)) / absolute
        } else {
            0.0
        }
    }

    /// `Σ |w|` over the samples set in `mask`.
    fn absolute_weight(&self, mask: &[u64]) -> f64 {
        let weights = self.masks.weights();
        let mut absolute = 0.0f64;
        for (w, &word) in mask.iter().enumerate() {
            let mut rest = word;
            while rest != 0 {
                let b = w * 64 + rest.trailing_zeros() as usize;
                rest &= rest - 1;
                if let Some(&v) = weights.get(b) {
                    absolute += v.abs();
                }
            }
        }
        absolute
    }

    /// The tail mask of a fragment of setup `setup` (whole-footprint when `full`) at the pixel
    /// centred on `c`, into `out`.
    #[inline]
    pub fn mask_into(&self, setup: u32, full: bool, c: DVec2, out: &mut [u64]) {
        if full {
            out.copy_from_slice(self.full);
        } else {
            self.masks.mask_into(self.setups.points(setup), c, out);
        }
    }

    /// Folds `frag` (at the pixel centred on `c`) into the tail `(sums, samples)`; `mask` is
    /// scratch of the tail masks' words.
    pub fn fold(
        &self,
        sums: &mut TailSums,
        samples: &mut [TailSample],
        frag: &Fragment,
        c: DVec2,
        mask: &mut [u64],
    ) {
        sums.folded += 1;
        self.mask_into(frag.setup, frag.is_full(), c, mask);
        if self.absolute_weight(mask) == 0.0 {
            let s = self.setups.get(frag.setup);
            let color = self.scene.polygons[s.polygon as usize].color.at(c.x, c.y);
            let f = f64::from(frag.coverage);
            for (sum, v) in sums.color.iter_mut().zip(color.to_array()) {
                sum.add(f * f64::from(v));
            }
            sums.coverage.add(f);
            return;
        }
        let setup = self.setups.get(frag.setup);
        let tagged = frag.setup | if frag.is_full() { SAMPLE_FULL } else { 0 };
        let key = |depth: f32, setup: u32| {
            (
                ordered_bits(depth),
                self.setups.get(setup & !SAMPLE_FULL).tie,
            )
        };
        for (w, &word) in mask.iter().enumerate() {
            let mut rest = word;
            while rest != 0 {
                let b = w * 64 + rest.trailing_zeros() as usize;
                rest &= rest - 1;
                let Some(held) = samples.get_mut(b) else {
                    break;
                };
                let o = self.masks.offset(b);
                let z = depth_at(frag.depth, setup.dz, o.x as f32, o.y as f32);
                if held.setup == EMPTY || key(z, frag.setup) < key(held.depth, held.setup) {
                    *held = TailSample {
                        depth: z,
                        setup: tagged,
                    };
                }
            }
        }
    }

    /// The tail's colour (Σ weight · colour) and weight at the pixel centred on `c`, behind
    /// the samples set in `covered` (the kept fragments' tail masks); `groups` is scratch.
    pub fn visible(
        &self,
        sums: &TailSums,
        samples: &[TailSample],
        covered: &[u64],
        c: DVec2,
        groups: &mut Vec<(u32, f64)>,
        mask: &mut [u64],
    ) -> (Vec3, f64) {
        // The visible samples' weights, summed per fragment (in order of first sample).
        groups.clear();
        let weights = self.masks.weights();
        for (b, s) in samples.iter().enumerate() {
            if s.setup == EMPTY || covered[b / 64] >> (b % 64) & 1 == 1 {
                continue;
            }
            match groups.iter_mut().find(|(setup, _)| *setup == s.setup) {
                Some((_, w)) => *w += weights[b].abs(),
                None => groups.push((s.setup, weights[b].abs())),
            }
        }
        let mut color = Vec3::ZERO;
        let mut weight = 0.0f64;
        for &(tagged, visible) in groups.iter() {
            let (setup, full) = (tagged & !SAMPLE_FULL, tagged & SAMPLE_FULL != 0);
            self.mask_into(setup, full, c, mask);
            let w = visible * self.density(setup, full, c, mask);
            let s = self.setups.get(setup);
            color += self.scene.polygons[s.polygon as usize].color.at(c.x, c.y) * w as f32;
            weight += w;
        }
        let f = sums.coverage.value();
        if f != 0.0 {
            weight += f;
            color += Vec3::new(
                sums.color[0].value() as f32,
                sums.color[1].value() as f32,
                sums.color[2].value() as f32,
            );
        }
        (color, weight)
    }
}
