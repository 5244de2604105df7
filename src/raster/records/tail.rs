//! The tail of a record (DESIGN §7, "Store"): every visible fragment beyond the record's `K`
//! nearest, folded into a bounded per-sub-sample visibility block, so that a deep record
//! degrades toward per-sample visibility instead of toward an average of everything folded.
//!
//! The block has `S = min(B, 256)` samples ([`tail_bits`]; `B` the mask bits), on the stratified
//! grid of [`MaskCoverage`] with `S` bits. Folding a fragment writes, at each sample its mask
//! covers, the fragment's depth there and its setup, where it is nearer than what the sample
//! holds (nearest wins, ties by the tie order: a total order, so the block is the same for
//! any order of folding — the image does not depend on the order of the input polygons).
//!
//! A fragment smaller than one sample — its mask is empty — is a *point* instead: the centroid
//! of its part of the footprint, with its exact `F`. Up to [`TAIL_POINTS`] distinct points are
//! kept, the nearest fragment winning at each (copies of one polygon fall on one point), so a
//! point is visible only where neither a kept fragment whose polygon contains it nor the
//! block's fragment at the sample nearest to it is nearer. A tail with more distinct points
//! than that keeps only their fixed-point sums of `F` and `F · colour` (always accumulated, so
//! which of the two forms a tail ends in is itself independent of the folding order). Either
//! way their weight never vanishes.
//!
//! The resolve ([`TailContext::visible`]) takes, behind the kept fragments (samples their masks
//! cover are hidden), each sample's nearest fragment `j`, weighted by the sample's filter
//! weight times `F_j / W_j`, where `W_j` is the weight of `j`'s whole mask: a fragment that
//! wins all its samples gives exactly `F_j` (its energy is kept where nothing hides it), and
//! one that loses some gives `F_j` times the weighted fraction of its mask left visible — the
//! kept fragments' mask rule — and each visible point its `F`. The weights are taken as
//! absolute values, so that a kernel's negative lobes cannot make the fraction blow up (for a
//! non-negative kernel they are the weights themselves). The caller caps the tail's weight at
//! what the kept fragments left of the footprint, so the weights never exceed the footprint's
//! and no pixel is brighter than the colours that reach it.
//!
//! A block holds 8 bytes per sample (`S = 256`, the resolve's own masks at the default `B`:
//! 2 KB) and [`TailSums`] 296 bytes, for records that overflow only. (At `S = 64` the block's
//! half-pixel samples under the wide kernels lost to the sums they replace: `coplanar-decals`
//! `k=2` Mitchell 2.0e-3 against 1.4e-3 at 256.)

use glam::{DVec2, Vec3};

use super::fragment::{FixedSum, Fragment, depth_at};
use super::setup::Setups;
use crate::coverage::{Coverage, MaskCoverage};
use crate::geometry::ScreenScene;
use crate::geometry::clip::{HalfPlane, clip_into, signed_area};
use crate::ordered::ordered_bits;

/// Most distinct points (fragments smaller than a sample) a tail keeps apart.
pub const TAIL_POINTS: usize = 16;

/// Points are kept on a lattice of this many steps per pixel (offsets from the pixel centre
/// up to ±16 pixels in an `i16`).
const POINT_STEPS: f64 = 2048.0;

/// [`TailSums::points`] when the tail met more than [`TAIL_POINTS`] distinct points.
const POINTS_OVERFLOWED: u32 = u32::MAX;

/// Most samples of a tail block.
pub const MAX_TAIL_BITS: u32 = 256;

/// The tail block's sample count for `mask_bits` mask bits: `min(B, 256)`.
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

/// A fragment smaller than one sample, as a point: the nearest one folded at that point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct TailPoint {
    /// The centroid of its part of the footprint, from the pixel centre, in `1/POINT_STEPS`
    /// pixel steps.
    at: [i16; 2],
    /// Its depth there.
    depth: f32,
    setup: u32,
    /// Its exact `F`.
    coverage: f32,
}

impl TailPoint {
    /// The point's offset from the pixel centre, pixels.
    fn offset(&self) -> (f32, f32) {
        (
            (f64::from(self.at[0]) / POINT_STEPS) as f32,
            (f64::from(self.at[1]) / POINT_STEPS) as f32,
        )
    }
}

/// The points of a tail's fragments that cover no sample, their fixed-point sums, and the
/// count folded.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TailSums {
    /// Σ F·colour of the fragments that cover no sample.
    color: [FixedSum; 3],
    /// Σ F of those.
    coverage: FixedSum,
    /// Fragments folded.
    pub folded: u32,
    /// Points held, or [`POINTS_OVERFLOWED`].
    points: u32,
    point: [TailPoint; TAIL_POINTS],
}

/// Scratch of folding and resolving tails: tail masks, the clipped footprint piece, the
/// visible samples per fragment.
#[derive(Clone, Debug, Default)]
pub struct TailScratch {
    mask: Vec<u64>,
    covered: Vec<u64>,
    piece: Vec<DVec2>,
    clipped: Vec<DVec2>,
    groups: Vec<(u32, f64)>,
}

impl TailScratch {
    /// Bytes held.
    pub fn bytes(&self) -> usize {
        use std::mem::size_of;
        (self.mask.capacity() + self.covered.capacity()) * 8
            + (self.piece.capacity() + self.clipped.capacity()) * size_of::<DVec2>()
            + self.groups.capacity() * size_of::<(u32, f64)>()
    }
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

    /// The order key of setup `setup` at depth `depth`: nearer first, then the tie order.
    #[inline]
    fn key(&self, depth: f32, setup: u32) -> (u32, u32) {
        (
            ordered_bits(depth),
            self.setups.get(setup & !SAMPLE_FULL).tie,
        )
    }

    /// The point of a fragment of setup `setup` that covers no sample of the pixel centred on
    /// `c`: the centroid of the polygon's part of the footprint square, on the point lattice.
    fn point_of(&self, setup: u32, c: DVec2, scratch: &mut TailScratch) -> [i16; 2] {
        let r = self.masks.radius();
        let (piece, clipped) = (&mut scratch.piece, &mut scratch.clipped);
        piece.clear();
        piece.extend(self.setups.points(setup).iter().map(|&p| p - c));
        for (normal, offset) in [
            (DVec2::X, r),
            (DVec2::NEG_X, r),
            (DVec2::Y, r),
            (DVec2::NEG_Y, r),
        ] {
            clip_into(piece, HalfPlane { normal, offset }, clipped);
            std::mem::swap(piece, clipped);
        }
        let centroid = centroid(piece).unwrap_or_else(|| {
            // A sliver the clip could not keep: its vertices' mean, in the footprint.
            let points = self.setups.points(setup);
            let mean = points.iter().map(|&p| p - c).sum::<DVec2>() / points.len() as f64;
            mean.clamp(DVec2::splat(-r), DVec2::splat(r))
        });
        let step = |v: f64| (v * POINT_STEPS).round().clamp(-32767.0, 32767.0) as i16;
        [step(centroid.x), step(centroid.y)]
    }

    /// `frag`, which covers no sample at the pixel centred on `c`, as a point.
    fn point(&self, frag: &Fragment, c: DVec2, scratch: &mut TailScratch) -> TailPoint {
        let mut point = TailPoint {
            at: self.point_of(frag.setup, c, scratch),
            depth: 0.0,
            setup: frag.setup,
            coverage: frag.coverage,
        };
        let (dx, dy) = point.offset();
        point.depth = depth_at(frag.depth, self.setups.get(frag.setup).dz, dx, dy);
        point
    }

    /// Folds `frag` (at the pixel centred on `c`) into the tail `(sums, samples)`.
    pub fn fold(
        &self,
        sums: &mut TailSums,
        samples: &mut [TailSample],
        frag: &Fragment,
        c: DVec2,
        scratch: &mut TailScratch,
    ) {
        sums.folded += 1;
        scratch.mask.resize(self.masks.words(), 0);
        self.mask_into(frag.setup, frag.is_full(), c, &mut scratch.mask);
        let setup = self.setups.get(frag.setup);
        if self.absolute_weight(&scratch.mask) == 0.0 {
            let color = self.setups.color(self.scene, frag.setup, c);
            let f = f64::from(frag.coverage);
            for (sum, v) in sums.color.iter_mut().zip(color.to_array()) {
                sum.add(f * f64::from(v));
            }
            sums.coverage.add(f);
            if sums.points == POINTS_OVERFLOWED {
                return;
            }
            let point = self.point(frag, c, scratch);
            let len = sums.points as usize;
            match sums.point[..len].iter_mut().find(|p| p.at == point.at) {
                Some(p) => {
                    if self.key(point.depth, point.setup) < self.key(p.depth, p.setup) {
                        *p = point;
                    }
                }
                None if len < TAIL_POINTS => {
                    sums.point[len] = point;
                    sums.points += 1;
                }
                None => sums.points = POINTS_OVERFLOWED,
            }
            return;
        }
        let tagged = frag.setup | if frag.is_full() { SAMPLE_FULL } else { 0 };
        for (w, &word) in scratch.mask.iter().enumerate() {
            let mut rest = word;
            while rest != 0 {
                let b = w * 64 + rest.trailing_zeros() as usize;
                rest &= rest - 1;
                let Some(held) = samples.get_mut(b) else {
                    break;
                };
                let o = self.masks.offset(b);
                let z = depth_at(frag.depth, setup.dz, o.x as f32, o.y as f32);
                if held.setup == EMPTY || self.key(z, frag.setup) < self.key(held.depth, held.setup)
                {
                    *held = TailSample {
                        depth: z,
                        setup: tagged,
                    };
                }
            }
        }
    }

    /// Whether one of `nearer` contains the point `p` and is nearer there.
    fn covered_by(&self, p: &TailPoint, nearer: &[Fragment], c: DVec2) -> bool {
        let (dx, dy) = p.offset();
        let key = self.key(p.depth, p.setup);
        let at = c + DVec2::new(f64::from(dx), f64::from(dy));
        nearer.iter().any(|f| {
            let s = self.setups.get(f.setup);
            self.key(depth_at(f.depth, s.dz, dx, dy), f.setup) < key
                && (f.is_full() || contains(self.setups.points(f.setup), at))
        })
    }

    /// Whether `frag`, smaller than one sample of the resolve's masks at the pixel centred on
    /// `c`, is hidden at its point by one of `nearer` (the kept fragments before it): the rule
    /// of the tail's points, for the kept fragments the masks cannot see.
    pub fn point_covered(
        &self,
        frag: &Fragment,
        nearer: &[Fragment],
        c: DVec2,
        scratch: &mut TailScratch,
    ) -> bool {
        !nearer.is_empty() && self.covered_by(&self.point(frag, c, scratch), nearer, c)
    }

    /// Whether the point `p` is hidden: by a kept fragment or by the block's fragment at the
    /// sample nearest to it, where its polygon contains the point and is nearer there.
    fn point_hidden(
        &self,
        p: &TailPoint,
        kept: &[Fragment],
        samples: &[TailSample],
        c: DVec2,
    ) -> bool {
        if self.covered_by(p, kept, c) {
            return true;
        }
        // The sample whose cell holds the point.
        let (dx, dy) = p.offset();
        let (cols, rows) = self.masks.grid();
        let r = self.masks.radius();
        let cell = |v: f32, n: usize| {
            ((f64::from(v) + r) / (2.0 * r) * n as f64)
                .floor()
                .clamp(0.0, (n - 1) as f64) as usize
        };
        let b = cell(dy, rows) * cols + cell(dx, cols);
        let held = samples[b];
        if held.setup == EMPTY {
            return false;
        }
        let setup = held.setup & !SAMPLE_FULL;
        let o = self.masks.offset(b);
        let dz = self.setups.get(setup).dz;
        let z = depth_at(held.depth, dz, dx - o.x as f32, dy - o.y as f32);
        self.key(z, setup) < self.key(p.depth, p.setup)
            && (held.setup & SAMPLE_FULL != 0
                || contains(
                    self.setups.points(setup),
                    c + DVec2::new(f64::from(dx), f64::from(dy)),
                ))
    }

    /// The tail's colour (Σ weight · colour) and weight at the pixel centred on `c`, behind
    /// the kept fragments `kept` (the samples their tail masks cover are hidden).
    pub fn visible(
        &self,
        sums: &TailSums,
        samples: &[TailSample],
        kept: &[Fragment],
        c: DVec2,
        scratch: &mut TailScratch,
    ) -> (Vec3, f64) {
        let words = self.masks.words();
        let TailScratch {
            mask,
            covered,
            groups,
            ..
        } = scratch;
        covered.clear();
        covered.resize(words, 0);
        mask.resize(words, 0);
        for f in kept {
            self.mask_into(f.setup, f.is_full(), c, mask);
            for (c, m) in covered.iter_mut().zip(mask.iter()) {
                *c |= m;
            }
        }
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
            color += self.setups.color(self.scene, setup, c) * w as f32;
            weight += w;
        }
        if sums.points == POINTS_OVERFLOWED {
            // Too many points to keep apart: all of them, as their sums.
            let f = sums.coverage.value();
            weight += f;
            color += Vec3::new(
                sums.color[0].value() as f32,
                sums.color[1].value() as f32,
                sums.color[2].value() as f32,
            );
        } else {
            // The visible points, in the order of their places (not of their folding).
            let mut points = sums.point;
            let points = &mut points[..sums.points as usize];
            points.sort_unstable_by_key(|p| p.at);
            for p in points.iter() {
                if !self.point_hidden(p, kept, samples, c) {
                    let w = f64::from(p.coverage);
                    color += self.setups.color(self.scene, p.setup, c) * w as f32;
                    weight += w;
                }
            }
        }
        (color, weight)
    }
}

/// The area centroid of a convex polygon of positive area, if it has one.
fn centroid(points: &[DVec2]) -> Option<DVec2> {
    let area = signed_area(points);
    if area.is_nan() || area <= 0.0 {
        return None;
    }
    let n = points.len();
    let mut acc = DVec2::ZERO;
    for i in 0..n {
        let (p, q) = (points[i], points[(i + 1) % n]);
        acc += (p + q) * p.perp_dot(q);
    }
    Some(acc / (6.0 * area))
}

/// Whether `p` lies inside the convex positive-area polygon `points` (boundary included).
fn contains(points: &[DVec2], p: DVec2) -> bool {
    let n = points.len();
    (0..n).all(|i| HalfPlane::inside_of_edge(points[i], points[(i + 1) % n]).eval(p) <= 0.0)
}
