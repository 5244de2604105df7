//! Weighted blended order-independent transparency (McGuire & Bavoil, "Weighted Blended
//! Order-Independent Transparency", JCGT 2013): the one-pass approximation a GPU uses when it
//! cannot sort, here as a comparison for exact layering.
//!
//! - **Opaque surfaces** (opacity 1) are drawn first by depth priority
//!   ([`super::priority`], same coverage mode) into the image `B`, and their nearest depth at
//!   each pixel centre is kept (a point-sampled depth buffer).
//! - **Transparent surfaces** are accumulated in one pass, without sorting: each fragment
//!   (a pixel the polygon's filtered coverage `F` reaches, `F` clamped to `[0, 1]`, its
//!   centre not behind the opaque depth there) has the alpha `a = α·F` and the
//!   premultiplied colour `α·∫F·c` (the priority method's filtered colour), weighted by
//!   equation (10) of the paper on the screen depth `z ∈ [0, 1]`,
//!   `w = a · clamp(3·10³ (1 − z)³, 10⁻², 3·10³)`: the sums `Σ w·α·∫F·c`, `Σ w·a` and the
//!   revealage `Π (1 − a)` are kept per pixel.
//! - **Resolve**: `(Σ w·α·∫F·c / Σ w·a) · (1 − Π(1 − a)) + B · Π(1 − a)`.
//!
//! What is approximate, by construction: the colour of overlapping transparent layers is a
//! depth-weighted *average* instead of the nested "over" of the layers in depth order, so the
//! front layer's colour is not favoured as it should be (exact only for one layer, or for
//! layers of one colour); coverage is folded into alpha (two abutting halves of one pane
//! give `1 − ¼`, not `½ + ½`, like priority's seams); and transparent surfaces are hidden by
//! opaque ones at the pixel centre only.
//!
//! Sums are order-independent in exact arithmetic; so that they are also bit-identical
//! under any polygon order, the transparent polygons are accumulated in the tie order
//! ([`super::ties`]), which reads nothing but their data. Bands of rows run in parallel, each
//! pixel in one band, so neither the band height nor the thread count changes the image.

use glam::DVec3;
use rayon::prelude::*;

use super::bands::{BAND_ROWS, band_range, band_scratch_bytes, bin_by_band_in};
use super::edges::{SampleLattice, walk};
use super::priority::{PriorityOptions, tile_shaded};
use super::ties::{tie_key, tie_order_keyed};
use super::{RenderStats, Rendered, Renderer};
use crate::coverage::tiler::FilterTiler;
use crate::coverage::{Coverage, CoverageMode};
use crate::filter::Filter;
use crate::geometry::ScreenScene;
use crate::texture::surface::Lookup;

/// Options of weighted blended order-independent transparency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WboitOptions {
    /// Evaluator of `F`, for the opaque and the transparent surfaces. Default exact.
    pub coverage: CoverageMode,
}

impl WboitOptions {
    /// The documented defaults.
    pub const DEFAULT: WboitOptions = WboitOptions {
        coverage: CoverageMode::Exact,
    };
}

impl Default for WboitOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Equation (10) of McGuire & Bavoil: the weight of a fragment of alpha `a` at screen depth
/// `z` (0 near, 1 far).
#[inline]
pub fn weight(z: f64, a: f64) -> f64 {
    let d = 1.0 - z.clamp(0.0, 1.0);
    a * (3e3 * d * d * d).clamp(1e-2, 3e3)
}

/// One pixel's accumulators: `Σ w·α·∫F·c`, `Σ w·a`, `Π (1 − a)`.
#[derive(Clone, Copy, Debug)]
struct Accumulator {
    color: DVec3,
    weight: f64,
    revealage: f64,
}

const EMPTY: Accumulator = Accumulator {
    color: DVec3::ZERO,
    weight: 0.0,
    revealage: 1.0,
};

impl Renderer for WboitOptions {
    fn label(&self) -> String {
        format!("wboit coverage={}", self.coverage)
    }

    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered {
        self.render_banded(scene, filter, BAND_ROWS)
    }
}

impl WboitOptions {
    /// [`Renderer::render`] with bands of `band_rows` pixel rows (at least 1); the image does
    /// not depend on `band_rows` or on the thread count.
    pub(crate) fn render_banded(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        band_rows: u32,
    ) -> Rendered {
        let band_rows = band_rows.max(1);
        let mut stats = RenderStats::named(self.label());
        let (w, h) = (scene.width, scene.height);
        let r = filter.radius();
        let lookup = Lookup::for_filter(filter);
        let coverage = Coverage::new(filter, self.coverage).expect("validated coverage mode");

        let mut opaque = ScreenScene::new(w, h, scene.background);
        opaque.polygons = scene
            .polygons
            .iter()
            .filter(|p| p.alpha >= 1.0)
            .cloned()
            .collect();
        for (k, p) in opaque.polygons.iter_mut().enumerate() {
            p.id = k as u32;
        }
        let priority = PriorityOptions {
            adjacency: false,
            coverage: self.coverage,
        };
        let base = priority.render_banded(&opaque, filter, band_rows);
        stats.phases.extend(base.stats.phases.iter().cloned());
        let mut image = base.image;

        let chunk = (band_rows as usize * w as usize).max(1);
        let lattice = SampleLattice::pixel_centres(w, h);
        let all: Vec<usize> = (0..opaque.polygons.len()).collect();
        let depth_bins = bin_by_band_in(&opaque, &all, band_rows, 1.0);
        let mut depth = vec![f64::INFINITY; scene.pixel_count()];
        let samples: u64 = stats.time("depth", || {
            depth
                .par_chunks_mut(chunk)
                .zip(depth_bins.par_iter())
                .enumerate()
                .map(|(band, (zs, polys))| {
                    let rows = band_range(band, band_rows, h);
                    let first = rows.start as usize * w as usize;
                    let mut samples = 0;
                    for &k in polys {
                        let poly = &opaque.polygons[k as usize];
                        walk(poly, &lattice, |span| {
                            if !rows.contains(&span.row) {
                                return;
                            }
                            let row = span.row as usize * w as usize - first;
                            for i in span.start..span.end {
                                let z = poly.depth.at(lattice.x(i), span.y);
                                let slot = &mut zs[row + i as usize];
                                *slot = slot.min(z);
                                samples += 1;
                            }
                        });
                    }
                    samples
                })
                .sum()
        });

        let order = stats.time("sort", || {
            let mut order: Vec<usize> = (0..scene.polygons.len())
                .filter(|&k| scene.polygons[k].alpha < 1.0)
                .collect();
            let keys: Vec<u64> = scene.polygons.iter().map(tie_key).collect();
            let polys = &scene.polygons;
            order.sort_by(|&a, &b| tie_order_keyed(keys[a], &polys[a], keys[b], &polys[b]));
            order
        });
        let bins = bin_by_band_in(scene, &order, band_rows, r + 1.0);
        let fragments: u64 = stats.time("accumulate", || {
            image
                .pixels
                .par_chunks_mut(chunk)
                .zip(depth.par_chunks(chunk))
                .zip(bins.par_iter())
                .enumerate()
                .map(|(band, ((pixels, zs), polys))| {
                    let rows = band_range(band, band_rows, h);
                    let first = rows.start as usize * w as usize;
                    let mut acc = vec![EMPTY; pixels.len()];
                    let mut tiler = FilterTiler::new();
                    let mut fragments = 0;
                    for &k in polys {
                        let poly = &scene.polygons[k as usize];
                        let alpha = f64::from(poly.alpha.max(0.0));
                        let points = poly.point_vec();
                        let all = |_| true;
                        let emit = |k: usize, f: f64, col: DVec3| {
                            let (i, j) = (k % w as usize, k / w as usize);
                            let (cx, cy) = (i as f64 + 0.5, j as f64 + 0.5);
                            let z = poly.depth.at(cx, cy);
                            if z > zs[k - first] {
                                return;
                            }
                            let fc = f.clamp(0.0, 1.0);
                            let col = match poly.textures {
                                None => col * (fc / f),
                                Some(_) => poly.color_at(cx, cy, lookup).as_dvec3() * fc,
                            };
                            let a = alpha * fc;
                            let wt = weight(z, a);
                            let px = &mut acc[k - first];
                            px.color += wt * alpha * col;
                            px.weight += wt * a;
                            px.revealage *= 1.0 - a;
                            fragments += 1;
                        };
                        tile_shaded(
                            &mut tiler,
                            &coverage,
                            &poly.color,
                            &points,
                            w,
                            rows.clone(),
                            all,
                            emit,
                        );
                    }
                    for (px, a) in pixels.iter_mut().zip(&acc) {
                        if a.weight > 0.0 {
                            let average = a.color / a.weight;
                            let behind = px.as_dvec3();
                            *px = (average * (1.0 - a.revealage) + behind * a.revealage).as_vec3();
                        }
                    }
                    fragments
                })
                .sum()
        });
        stats.fragments = base.stats.fragments + fragments;
        stats.samples = samples;
        stats.set_bytes(
            base.stats.bytes as usize
                + depth.len() * std::mem::size_of::<f64>()
                + band_scratch_bytes::<Accumulator>(scene.pixel_count(), chunk),
            scene.pixel_count(),
        );
        Rendered { image, stats }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, Vec3};

    fn square(scene: &mut ScreenScene, x0: f64, x1: f64, z: f64, color: Vec3, alpha: f32) {
        let pts = [(x0, 0.0), (x1, 0.0), (x1, 8.0), (x0, 8.0)].map(|(x, y)| DVec2::new(x, y));
        let id = scene.push_flat(&pts, z, color).unwrap();
        scene.polygons[id as usize].alpha = alpha;
    }

    /// One transparent layer over an opaque one is exact: `α·c + (1 − α)·B`.
    #[test]
    fn one_layer_over_an_opaque_one_is_the_over_operator() {
        let mut scene = ScreenScene::new(8, 8, Vec3::ZERO);
        square(&mut scene, 0.0, 8.0, 0.8, Vec3::new(0.2, 0.4, 0.6), 1.0);
        square(&mut scene, 2.0, 6.0, 0.3, Vec3::new(1.0, 0.0, 0.0), 0.25);
        let image = WboitOptions::DEFAULT.render(&scene, Filter::Box).image;
        let want = Vec3::new(0.25 + 0.75 * 0.2, 0.75 * 0.4, 0.75 * 0.6);
        assert!((image.get(4, 4) - want).abs().max_element() < 1e-6);
        assert_eq!(image.get(0, 4), Vec3::new(0.2, 0.4, 0.6));
        // Behind the opaque layer: hidden.
        let mut behind = scene.clone();
        behind.polygons[1].depth.c = 0.9;
        let image = WboitOptions::DEFAULT.render(&behind, Filter::Box).image;
        assert_eq!(image.get(4, 4), Vec3::new(0.2, 0.4, 0.6));
    }
}
