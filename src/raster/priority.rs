//! Depth priority (DESIGN §7, "priority"): polygons sorted back to front and each composited
//! over what is already there with its filtered coverage `F` as alpha, `c ← F·c_p + (1 − F)·c`
//! — the depth-priority class of hidden-surface algorithms the paper discusses, with Crow's
//! filtering tiler (Fig. 12) giving `F`.
//!
//! Sort key: the polygon's farthest vertex depth, farthest first (Newell–Newell–Sancha's
//! initial order, without their overlap tests); equal depths in the tie order
//! ([`super::ties`]) reversed, so that the polygon in front at a tie is composited last.
//!
//! Where it is wrong, by construction:
//! - **seams** where polygons share an edge: two halves of coverage ½ composite to ¾, not 1,
//!   so the background leaks along every shared edge;
//! - **interpenetration**: one order per polygon cannot show two surfaces that cross;
//! - **cyclic overlap**: no back-to-front order exists.
//!
//! With `adjacency` (Crow's use of the adjacent-polygon list for creases), each polygon is
//! filtered only in the footprints of its own tagged edges; elsewhere its centre samples are
//! point-sampled with the watertight fill rule, which removes the seams along untagged shared
//! edges.

use bitvec::vec::BitVec;
use glam::DVec2;

use rayon::prelude::*;

use super::bands::{BAND_ROWS, band_range, bin_by_band_in};
use super::edges::{SampleLattice, walk};
use super::ties::{tie_key, tie_order_keyed};
use super::{RenderStats, Rendered, Renderer};
use crate::coverage::tiler::FilterTiler;
use crate::coverage::{Coverage, CoverageMode};
use crate::filter::Filter;
use crate::geometry::ScreenScene;
use crate::geometry::adjacency::Adjacency;
use crate::geometry::tagging::{TagOptions, Tags, segment_footprint_pixels};
use crate::imaging::LinearImage;

/// Options of the depth-priority method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PriorityOptions {
    /// Filter only tagged edges; point-sample the rest. Default false.
    pub adjacency: bool,
    /// Evaluator of `F`. Default exact.
    pub coverage: CoverageMode,
}

impl PriorityOptions {
    /// The documented defaults.
    pub const DEFAULT: PriorityOptions = PriorityOptions {
        adjacency: false,
        coverage: CoverageMode::Exact,
    };
}

impl Default for PriorityOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Back-to-front order: farthest vertex depth first, equal depths last in the tie order
/// first (the polygon in front at a tie comes last).
pub fn back_to_front(scene: &ScreenScene) -> Vec<usize> {
    let keys: Vec<(f64, u64)> = scene
        .polygons
        .par_iter()
        .map(|p| {
            let far = p.vertices.iter().map(|v| v.z).fold(f64::MIN, f64::max);
            (far, tie_key(p))
        })
        .collect();
    let mut order: Vec<usize> = (0..scene.polygons.len()).collect();
    // A total order of the polygons' data (identical polygons composite alike), so the
    // parallel sort has one result whatever the input order.
    let polys = &scene.polygons;
    order.par_sort_by(|&a, &b| {
        let ((fa, ka), (fb, kb)) = (keys[a], keys[b]);
        fb.total_cmp(&fa)
            .then_with(|| tie_order_keyed(kb, &polys[b], ka, &polys[a]))
    });
    order
}

impl Renderer for PriorityOptions {
    fn label(&self) -> String {
        format!(
            "priority{} coverage={}",
            if self.adjacency { " adjacency" } else { "" },
            self.coverage
        )
    }

    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered {
        self.render_banded(scene, filter, BAND_ROWS)
    }
}

impl PriorityOptions {
    /// [`Renderer::render`] with bands of `band_rows` pixel rows (at least 1), composited in
    /// parallel: each band takes the polygons that reach it in the global back-to-front order
    /// and composites only into its own rows, so every pixel sees the same polygons in the
    /// same order — the image does not depend on `band_rows` or on the thread count.
    pub(crate) fn render_banded(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        band_rows: u32,
    ) -> Rendered {
        let band_rows = band_rows.max(1);
        let mut stats = RenderStats::named(self.label());
        let coverage = Coverage::new(filter, self.coverage).expect("validated coverage mode");
        let (w, h) = (scene.width, scene.height);
        let r = filter.radius();
        let tags = self.adjacency.then(|| {
            stats.time("tag", || {
                Tags::build(scene, &Adjacency::of(scene), r, &TagOptions::DEFAULT)
            })
        });
        let bins = stats.time("sort", || {
            bin_by_band_in(scene, &back_to_front(scene), band_rows, r + 1.0)
        });
        let mut image = LinearImage::filled(w, h, scene.background);
        let lattice = SampleLattice::pixel_centres(w, h);
        let chunk = (band_rows as usize * w as usize).max(1);
        let (fragments, samples) = stats.time("draw", || {
            image
                .pixels
                .par_chunks_mut(chunk)
                .zip(bins.par_iter())
                .enumerate()
                .map(|(band, (pixels, polys))| {
                    let rows = band_range(band, band_rows, h);
                    let first = rows.start as usize * w as usize;
                    let owned = first..first + pixels.len();
                    let mut tiler = FilterTiler::new();
                    let mut own: BitVec = BitVec::repeat(false, pixels.len());
                    let mut marked: Vec<(DVec2, DVec2)> = Vec::new();
                    let (mut fragments, mut samples) = (0u64, 0u64);
                    for &k in polys {
                        let poly = &scene.polygons[k as usize];
                        let points = poly.point_vec();
                        let Some(tags) = &tags else {
                            tiler.tile_within(&coverage, &points, w, rows.clone(), |i, j, f| {
                                let c = DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
                                let px = &mut pixels[j as usize * w as usize + i as usize - first];
                                *px = poly.color.at(c.x, c.y) * f as f32 + *px * (1.0 - f as f32);
                                fragments += 1;
                            });
                            continue;
                        };
                        // Pixels whose footprint this polygon's own tagged edges enter are
                        // filtered.
                        marked.clear();
                        let n = points.len();
                        let mark = |a, b, on: bool, own: &mut BitVec| {
                            segment_footprint_pixels(w, h, a, b, r, |k| {
                                if owned.contains(&k) {
                                    own.set(k - first, on);
                                }
                            })
                        };
                        for e in 0..n {
                            if tags.edge(poly, e) {
                                let (a, b) = (points[e], points[(e + 1) % n]);
                                mark(a, b, true, &mut own);
                                marked.push((a, b));
                            }
                        }
                        walk(poly, &lattice, |span| {
                            if !rows.contains(&span.row) {
                                return;
                            }
                            for i in span.start..span.end {
                                let k = span.row as usize * w as usize + i as usize - first;
                                if !own[k] {
                                    pixels[k] = poly.color.at(lattice.x(i), span.y);
                                    samples += 1;
                                }
                            }
                        });
                        if !marked.is_empty() {
                            tiler.tile_within(&coverage, &points, w, rows.clone(), |i, j, f| {
                                let k = j as usize * w as usize + i as usize - first;
                                if own[k] {
                                    let c = DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
                                    let px = &mut pixels[k];
                                    *px =
                                        poly.color.at(c.x, c.y) * f as f32 + *px * (1.0 - f as f32);
                                    fragments += 1;
                                }
                            });
                            // Clear this polygon's marks for the next one, in time proportional
                            // to its edges rather than the band.
                            for &(a, b) in &marked {
                                mark(a, b, false, &mut own);
                            }
                        }
                    }
                    (fragments, samples)
                })
                .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
        });
        stats.fragments = fragments;
        stats.samples = samples;
        stats.set_bytes(
            image.bytes()
                + tags.as_ref().map_or(0, Tags::bytes)
                // The bands' own-pixel bits, one per pixel in all.
                + scene.pixel_count().div_ceil(8),
            scene.pixel_count(),
        );
        Rendered { image, stats }
    }
}
