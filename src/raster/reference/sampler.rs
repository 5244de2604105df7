//! The supersampled path: `g × g` jittered strata per replica over the footprint, each
//! sample taking the nearest polygon by its depth plane (equal depth: the first in the tie
//! order), weighted
//! by the kernel; `R` independent replicas give the value and its standard error. The
//! candidates come in the order of their nearest depth over the footprint, so a sample stops
//! looking once the rest all lie behind what it found.

use glam::{DVec2, DVec3};

use super::layering::Clipped;
use super::{Counts, Prepared, as_dvec3};

/// A polygon the supersampler looks at: its nearest depth over the footprint, the rounding
/// that depth may carry, and its index (= id).
pub(super) struct Candidate {
    pub(super) nearest: f64,
    pub(super) margin: f64,
    pub(super) index: usize,
}
use crate::rng::SplitMix64;
use crate::texture::surface::Lookup;

impl Prepared<'_> {
    /// Mean of the replicas and its standard error (RMS over channels).
    pub(super) fn sample(
        &self,
        candidates: &[Candidate],
        center: DVec2,
        pixel_index: u64,
        counts: &mut Counts,
    ) -> (DVec3, f64) {
        let g = self.options.grid();
        let replicas = self.options.replica_count();
        let r = self.radius;
        let step = 2.0 * r / g as f64;
        let corner = center - DVec2::splat(r);
        let background = as_dvec3(self.scene.background);
        let transparent = candidates
            .iter()
            .any(|c| self.scene.polygons[c.index].alpha < 1.0);
        let mut estimates = Vec::with_capacity(replicas as usize);
        for rep in 0..replicas {
            let mut rng = sample_stream(self.options.seed, pixel_index, rep as u64);
            let mut sum = DVec3::ZERO;
            let mut weight = 0.0;
            for sy in 0..g {
                for sx in 0..g {
                    let p = corner
                        + DVec2::new(
                            (sx as f64 + rng.next_unit()) * step,
                            (sy as f64 + rng.next_unit()) * step,
                        );
                    let w = self.filter.eval(p.x - center.x) * self.filter.eval(p.y - center.y);
                    if w == 0.0 {
                        continue;
                    }
                    sum += w * if transparent {
                        self.composited_color(candidates, p, background)
                    } else {
                        self.nearest_color(candidates, p).unwrap_or(background)
                    };
                    weight += w;
                }
            }
            counts.samples += g as u64 * g as u64;
            estimates.push(if weight != 0.0 {
                sum / weight
            } else {
                background
            });
        }
        let n = estimates.len() as f64;
        let mean = estimates.iter().copied().sum::<DVec3>() / n;
        let var = estimates
            .iter()
            .map(|e| (*e - mean) * (*e - mean))
            .sum::<DVec3>()
            / (n - 1.0);
        let se = ((var.x + var.y + var.z) / (3.0 * n)).sqrt();
        (mean, se)
    }

    /// The candidates `clipped` (the polygons that reach the footprint centred at `center`),
    /// in the order [`Prepared::nearest_color`] wants.
    pub(super) fn candidates(&self, clipped: &[Clipped], center: DVec2) -> Vec<Candidate> {
        let r = self.radius;
        let mut out: Vec<Candidate> = clipped
            .iter()
            .map(|c| {
                let d = &self.scene.polygons[c.index].depth;
                // Bounds the rounding of the plane's value anywhere in the footprint, at a
                // sample as at the clipped part's vertices.
                let scale = d.a.abs() * (center.x.abs() + r) + d.b.abs() * (center.y.abs() + r);
                Candidate {
                    nearest: self.depth_range(c).0,
                    margin: 8.0 * f64::EPSILON * (scale + d.c.abs()),
                    index: c.index,
                }
            })
            .collect();
        out.sort_by(|a, b| {
            a.nearest
                .total_cmp(&b.nearest)
                .then_with(|| self.tie(a.index, b.index))
        });
        out
    }

    /// Colour of the nearest candidate containing `p` (equal depth: the first in the tie
    /// order). The
    /// candidates are in order of their nearest depth ([`Prepared::candidates`]): the first
    /// whose nearest depth lies beyond the best found (by more than its rounding) ends the
    /// search, and so does every one after it.
    pub(super) fn nearest_color(&self, candidates: &[Candidate], p: DVec2) -> Option<DVec3> {
        let mut best: Option<(f64, usize)> = None;
        for c in candidates {
            if best.is_some_and(|(bz, _)| c.nearest - c.margin > bz) {
                break;
            }
            let k = c.index;
            if self.planes[k].iter().any(|h| h.eval(p) > 0.0) {
                continue;
            }
            let z = self.scene.polygons[k].depth.at(p.x, p.y);
            if best.is_none_or(|(bz, bk)| z < bz || (z == bz && self.tie(k, bk).is_lt())) {
                best = Some((z, k));
            }
        }
        best.map(|(_, k)| self.color_at_sample(k, p))
    }

    /// The colour of polygon `k` at `p`: its colour plane in `f64`, or its texture's
    /// continuous reconstruction.
    pub(super) fn color_at_sample(&self, k: usize, p: DVec2) -> DVec3 {
        let poly = &self.scene.polygons[k];
        if poly.textures.is_some() {
            return poly.color_at(p.x, p.y, Lookup::Exact).as_dvec3();
        }
        let c = &poly.color;
        DVec3::new(c.r.at(p.x, p.y), c.g.at(p.x, p.y), c.b.at(p.x, p.y))
    }
}

/// The sample stream of one pixel and replica: independent of every other pixel, so the image
/// does not depend on the order or thread in which pixels are computed.
pub(super) fn sample_stream(seed: u64, pixel: u64, replica: u64) -> SplitMix64 {
    let a = SplitMix64(seed).next_u64() ^ pixel;
    SplitMix64(SplitMix64(a).next_u64() ^ replica.wrapping_mul(0xD1B5_4A32_D192_ED03))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    pub(super) fn splitmix_streams_are_deterministic_and_distinct() {
        let a: Vec<u64> = {
            let mut r = sample_stream(1, 2, 3);
            (0..4).map(|_| r.next_u64()).collect()
        };
        let b: Vec<u64> = {
            let mut r = sample_stream(1, 2, 3);
            (0..4).map(|_| r.next_u64()).collect()
        };
        let c: Vec<u64> = {
            let mut r = sample_stream(1, 2, 4);
            (0..4).map(|_| r.next_u64()).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
        let mut r = sample_stream(7, 0, 0);
        let mean = (0..10_000).map(|_| r.next_unit()).sum::<f64>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
    }
}
