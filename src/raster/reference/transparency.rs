//! The reference's transparency: polygons of opacity `α < 1` (blended materials) composited
//! front to back in depth order, exactly.
//!
//! - **Exact path** ([`Prepared::exact_value`]): the footprint's parts are kept as disjoint
//!   convex pieces, each with the transmittance `T` of the layers in front of it (1 at first).
//!   Front to back, a polygon's visible part in a piece adds `T·α·∫h·c` and, for `α < 1`,
//!   stays a piece of transmittance `T·(1 − α)` (an opaque polygon takes it out, as without
//!   transparency); the background gets the weight no layer absorbed, `1 − Σ T·α·∫h`. The
//!   depth order is the exact path's layering with the tie policy, so coplanar transparent
//!   polygons composite in the tie order. Pixels where transparent polygons interpenetrate
//!   are not layered and go to the sampler.
//! - **Sampler** ([`Prepared::composited_color`]): at each sample, the polygons containing it
//!   sorted by depth (tie policy), composited front to back until one is opaque, over the
//!   background.

use glam::{DVec2, DVec3};

use super::Prepared;
use super::sampler::Candidate;

impl Prepared<'_> {
    /// The colour at `p` of the candidates that contain it, composited front to back in depth
    /// order (equal depth: the tie order), over `background`. The candidates are in order of
    /// their nearest depth ([`Prepared::candidates`]): once one lies beyond the nearest opaque
    /// polygon found (by more than its rounding), so does every one after it.
    pub(super) fn composited_color(
        &self,
        candidates: &[Candidate],
        p: DVec2,
        background: DVec3,
    ) -> DVec3 {
        let mut layers: Vec<(f64, usize)> = Vec::new();
        let mut opaque: Option<f64> = None;
        for c in candidates {
            if opaque.is_some_and(|z| c.nearest - c.margin > z) {
                break;
            }
            let k = c.index;
            if self.planes[k].iter().any(|h| h.eval(p) > 0.0) {
                continue;
            }
            let z = self.scene.polygons[k].depth.at(p.x, p.y);
            if self.scene.polygons[k].alpha >= 1.0 {
                opaque = Some(opaque.map_or(z, |o| o.min(z)));
            }
            layers.push((z, k));
        }
        layers.sort_by(|a, b| a.0.total_cmp(&b.0).then_with(|| self.tie(a.1, b.1)));
        let mut color = DVec3::ZERO;
        let mut transmittance = 1.0;
        for (_, k) in layers {
            let a = f64::from(self.scene.polygons[k].alpha.clamp(0.0, 1.0));
            color += transmittance * a * self.color_at_sample(k, p);
            transmittance *= 1.0 - a;
            if transmittance == 0.0 {
                return color;
            }
        }
        color + transmittance * background
    }
}
