//! Depth priority (DESIGN §7, "priority"): polygons sorted back to front and each composited
//! over what is already there with its filtered coverage `F` as alpha, `c ← F·c_p + (1 − F)·c`
//! — the depth-priority class of hidden-surface algorithms the paper discusses, with Crow's
//! filtering tiler (Fig. 12) giving `F`.
//!
//! Shading: with exact coverage the term `F·c_p` is the polygon's colour integrated over its
//! coverage, `c_p(c)·F + ∇c_p·M` with the filtered first moments `M`
//! ([`moments`](crate::coverage::moments)), exact for the affine colour planes; pixels whose
//! footprint lies inside the polygon (`F = 1`, `M = 0`) and the other coverage modes take the
//! colour at the pixel centre.
//! Transparency: a polygon of opacity `α < 1` composites with `α·F` as alpha and `α·F·c_p`
//! as colour — back-to-front blending, exact for layers that the sort puts in depth order at
//! every pixel, wrong (like the opaque case) where transparent surfaces interpenetrate or
//! their farthest vertices misorder them.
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
use glam::{DVec2, DVec3};

use rayon::prelude::*;

use super::bands::{BAND_ROWS, band_range, bin_by_band_in};
use super::edges::{SampleLattice, walk};
use super::ties::{tie_key, tie_order_keyed};
use super::{RenderStats, Rendered, Renderer};
use crate::coverage::moments::moments_of_edges;
use crate::coverage::tiler::FilterTiler;
use crate::coverage::{Coverage, CoverageMode};
use crate::filter::Filter;
use crate::geometry::adjacency::Adjacency;
use crate::geometry::tagging::{TagOptions, Tags, segment_footprint_pixels};
use crate::geometry::{ColorPlane, ScreenScene};
use crate::imaging::LinearImage;
use crate::texture::surface::Lookup;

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
        let lookup = Lookup::for_filter(filter);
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
                    let mark = |a, b, on: bool, own: &mut BitVec| {
                        segment_footprint_pixels(w, h, a, b, r, |k| {
                            if owned.contains(&k) {
                                own.set(k - first, on);
                            }
                        })
                    };
                    for &k in polys {
                        let poly = &scene.polygons[k as usize];
                        let alpha = f64::from(poly.alpha.clamp(0.0, 1.0));
                        // A textured polygon's weighted colour is `F` times its filtered
                        // texture at the pixel's centre, not the colour plane's integral.
                        let textured = |k: usize, f: f64, col: DVec3| match poly.textures {
                            None => col,
                            Some(_) => {
                                let (i, j) = (k % w as usize, k / w as usize);
                                let c = poly.color_at(i as f64 + 0.5, j as f64 + 0.5, lookup);
                                c.as_dvec3() * f
                            }
                        };
                        let points = poly.point_vec();
                        marked.clear();
                        if let Some(tags) = &tags {
                            // Pixels whose footprint this polygon's own tagged edges enter
                            // are filtered; its other pixels are point-sampled.
                            let n = points.len();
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
                                        let c = poly.color_at(lattice.x(i), span.y, lookup);
                                        composite(&mut pixels[k], alpha, alpha * c.as_dvec3());
                                        samples += 1;
                                    }
                                }
                            });
                            if marked.is_empty() {
                                continue;
                            }
                        }
                        let filtered = |k: usize| tags.is_none() || own[k - first];
                        tile_shaded(
                            &mut tiler,
                            &coverage,
                            &poly.color,
                            &points,
                            w,
                            rows.clone(),
                            filtered,
                            |k, f, col| {
                                let col = alpha * textured(k, f, col);
                                composite(&mut pixels[k - first], alpha * f, col);
                                fragments += 1;
                            },
                        );
                        // Clear this polygon's marks for the next one, in time proportional
                        // to its edges rather than the band.
                        for &(a, b) in &marked {
                            mark(a, b, false, &mut own);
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

/// `c ← F·c_p + (1 − F)·c` for the polygon's filtered colour `F·c_p` (`col`) and coverage `f`
/// (both already times the polygon's opacity).
#[inline]
fn composite(px: &mut crate::scene::Rgb, f: f64, col: DVec3) {
    *px = (col + px.as_dvec3() * (1.0 - f)).as_vec3();
}

/// Calls `emit(k, F, F·c_p)` for each pixel `k` (row-major index) of the image rows `rows`
/// for which `keep(k)` holds and the polygon `points` with colour `color` has nonzero `F`,
/// in scan order (Crow's tiler, Fig. 12). `F·c_p` is the colour integrated over the
/// coverage, `c_p(c)·F + ∇c_p·M`, when `coverage` is exact; else the centre colour times `F`.
#[allow(clippy::too_many_arguments)]
pub(super) fn tile_shaded(
    tiler: &mut FilterTiler,
    coverage: &Coverage,
    color: &ColorPlane,
    points: &[DVec2],
    width: u32,
    rows: std::ops::Range<u32>,
    keep: impl Fn(usize) -> bool,
    mut emit: impl FnMut(usize, f64, DVec3),
) {
    let filter = coverage.filter();
    let exact = coverage.mode() == CoverageMode::Exact;
    tiler.rows_within(filter.radius(), points, width, rows, |row| {
        let cy = row.y as f64 + 0.5;
        let base = row.y as usize * width as usize;
        for i in row.span.clone() {
            let k = base + i as usize;
            if !keep(k) {
                continue;
            }
            let c = DVec2::new(i as f64 + 0.5, cy);
            let centre = || color.at(c.x, c.y).as_dvec3();
            if row.interior.contains(&i) {
                emit(k, 1.0, centre());
            } else if exact {
                let m = moments_of_edges(filter, row.edge_blocks(), c);
                if m.coverage != 0.0 {
                    emit(k, m.coverage, m.integrate_color(color, c));
                }
            } else {
                let f = coverage.eval_edges(row.edge_blocks(), c);
                if f != 0.0 {
                    emit(k, f, centre() * f);
                }
            }
        }
    });
}
