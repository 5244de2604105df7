//! The reference renderer: ground truth for the metrics (DESIGN §7 "reference", §9), for any
//! [`ScreenScene`] and any [`Filter`].
//!
//! Every pixel value is the filtered image of Crow's §"Application of Filtering":
//! `I(c) = ∫∫ h(x − cx) h(y − cy) · colour_visible(x, y) dx dy` over the footprint
//! `[cx − r, cx + r]²`, with the background wherever no polygon is visible. Two ways compute it,
//! chosen per pixel:
//!
//! - **Exact, where the pixel is layered** ([`layering`], [`cells`], [`quadrature`]). The
//!   polygons whose bounds meet the footprint are clipped to it ([`clip::intersect`]) and
//!   taken front to back. Their depth ranges over their clipped parts, sorted, fall into
//!   clusters of overlapping ranges (within [`DEPTH_EPSILON`]), each wholly in front of the
//!   next; within a cluster each pair whose clipped parts overlap (a separating axis test
//!   first, then a non-empty [`clip::intersect`]) is ordered by its depth planes over the
//!   intersection: the difference of two planes is affine, so its sign at the intersection's
//!   vertices decides (within [`DEPTH_EPSILON`]; equal everywhere → the one first in the tie
//!   order of [`ties`](super::ties) is in front; a sign change → the two interpenetrate here),
//!   and the order graph is sorted topologically (Kahn, the first in the tie order first among
//!   the ready ones, so the order, and every sum, is the same under any order of the polygons). The pixel is *layered* when no pair interpenetrates and no graph has a
//!   cycle among the polygons that are reached. The part of the footprint not yet covered is
//!   kept as disjoint convex pieces ([`clip::subtract`]); each polygon's visible region is its
//!   clipped part within them, and once they are gone (the footprint covered) nothing behind
//!   is looked at. The colour — an affine [`ColorPlane`](crate::geometry::ColorPlane) — is
//!   integrated against the kernel over each piece exactly: pieces are cut along the kernel's
//!   knot lines ([`Filter::knots`] offset by the centre) so that `h(x − cx) h(y − cy) (a x + b y + c)`
//!   is a polynomial on each cell (degree `2d + 1` for a kernel of degree `d`: box 1, tents 3,
//!   Mitchell 7), each cell is fan-triangulated and a collapsed (Duffy) product Gauss–Legendre
//!   rule of `(d + 2)²` points per triangle integrates it exactly to rounding. The Gaussian is
//!   not polynomial: its cells are additionally cut every ½ pixel (one σ) and use a 10 × 10
//!   rule; against the closed-form `erf` rectangle weights this is accurate to about 1e-15
//!   (`tests/reference.rs` prints the figure). The background takes the weight left over,
//!   `1 − Σ visible weights`. This path is independent of `crate::coverage`.
//! - **A dense stratified supersampler, elsewhere** ([`sampler`]): interpenetrating or
//!   cyclically overlapping polygons, or a visible-piece list longer than
//!   [`ReferenceOptions::max_pieces`]. The footprint is split into `g × g` strata with one
//!   jittered sample each (own SplitMix64 generator, seeded from the option seed, the pixel
//!   index and the replica, so results do not depend on the thread count); each sample takes
//!   the nearest polygon by its depth plane at the sample (equal depth → the first in the tie
//!   order) and is
//!   weighted by `h(dx) h(dy)`; the estimate is normalized by the sum of weights. `R`
//!   independent replicas give the pixel value (their mean) and its standard error.
//!
//! Transparent polygons (opacity below 1) are composited front to back in depth order by both
//! paths ([`transparency`]).
//!
//! Nothing is clamped: a Mitchell kernel can leave `[0, 1]`, and so does the reference.
//!
//! Polygons are binned into 16 × 16-pixel tiles by their footprint-dilated bounds, and rows
//! run in parallel with rayon (each pixel is computed on its own, so the image is
//! bit-identical under any thread count). This module is the driver: validation, the bins,
//! each pixel's choice of path, and the assembled image with its notes; the result types are
//! in [`types`].

mod cells;
mod layering;
mod quadrature;
mod sampler;
mod transparency;
mod types;

use std::cmp::Ordering;

use glam::{DVec2, DVec3, Vec3};
use rayon::prelude::*;

use super::ties::{tie_key, tie_order_keyed};
use super::{RenderStats, Rendered, Renderer};
use crate::filter::Filter;
use crate::geometry::clip::{self, HalfPlane};
use crate::geometry::{ScreenPolygon, ScreenScene};
use crate::imaging::LinearImage;

use cells::subdivide;
use quadrature::TriangleRule;

pub use layering::layer_order;
pub use types::{
    NotLayered, PixelPath, Reason, ReferenceImage, ReferenceMode, ReferenceOptions, Unresolved,
};

/// Two depths closer than this are equal (depth is in `[0, 1]`).
pub const DEPTH_EPSILON: f64 = 1e-12;
/// Overlaps of less than this fraction of the footprint's area are ignored (they change no
/// pixel value by more than this).
const AREA_EPSILON_FRACTION: f64 = 1e-12;
/// Tile size of the polygon bins, pixels.
const TILE: u32 = 16;
/// Width of the extra quadrature cells for a kernel that is not piecewise polynomial, pixels.
const SMOOTH_CELL: f64 = 0.5;
/// Gauss–Legendre points per direction for a kernel that is not piecewise polynomial.
const SMOOTH_ORDER: usize = 10;
/// Pixels listed by name in the notes when some were not layered.
const LISTED_PIXELS: usize = 8;

impl ReferenceOptions {
    /// Renders with the per-pixel detail (f64 values, paths, standard errors).
    pub fn render_detailed(&self, scene: &ScreenScene, filter: Filter) -> ReferenceImage {
        let mut stats = RenderStats::named(self.label_for(filter));
        let prepared = stats.time("bin", || Prepared::new(scene, filter, self));
        let rows: Vec<RowOut> = stats.time("pixels", || {
            (0..scene.height)
                .into_par_iter()
                .map(|y| prepared.row(y))
                .collect()
        });
        assemble(scene, &prepared, rows, stats, self)
    }

    /// Renders in [`ReferenceMode::Exact`] and refuses when some pixel is not layered,
    /// naming those pixels.
    pub fn exact(&self, scene: &ScreenScene, filter: Filter) -> Result<ReferenceImage, Unresolved> {
        let image = self
            .with_mode(ReferenceMode::Exact)
            .render_detailed(scene, filter);
        let pixels: Vec<_> = image.unresolved().collect();
        if pixels.is_empty() {
            Ok(image)
        } else {
            Err(Unresolved { pixels })
        }
    }

    fn label_for(&self, filter: Filter) -> String {
        let g = self.grid();
        format!(
            "reference {} {}x{}x{} {}",
            self.mode,
            g,
            g,
            self.replica_count(),
            filter
        )
    }
}

impl Renderer for ReferenceOptions {
    fn label(&self) -> String {
        let g = self.grid();
        format!(
            "reference {} {}x{}x{}",
            self.mode,
            g,
            g,
            self.replica_count()
        )
    }

    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered {
        self.render_detailed(scene, filter).rendered
    }
}

/// Everything a row needs, shared read-only by the worker threads.
struct Prepared<'a> {
    scene: &'a ScreenScene,
    filter: Filter,
    options: ReferenceOptions,
    radius: f64,
    area_epsilon: f64,
    /// Polygons that satisfy the invariants.
    valid: Vec<bool>,
    /// Each polygon's [`tie_key`].
    tie_keys: Vec<u64>,
    /// Inner half-planes of each valid polygon (for the sampler).
    planes: Vec<Vec<HalfPlane>>,
    bounds: Vec<(DVec2, DVec2)>,
    tiles_x: u32,
    /// Polygon indices per tile, ascending.
    bins: Vec<Vec<u32>>,
    /// Cut offsets relative to the centre (knots, plus smooth-kernel subdivisions).
    cuts: Vec<f64>,
    rule: TriangleRule,
}

impl<'a> Prepared<'a> {
    fn new(scene: &'a ScreenScene, filter: Filter, options: &ReferenceOptions) -> Self {
        let radius = filter.radius();
        let valid: Vec<bool> = scene.polygons.iter().map(is_valid).collect();
        let tie_keys = scene.polygons.iter().map(tie_key).collect();
        let planes = scene
            .polygons
            .iter()
            .zip(&valid)
            .map(|(p, &ok)| {
                if ok {
                    clip::half_planes(&p.point_vec())
                } else {
                    Vec::new()
                }
            })
            .collect();
        let bounds: Vec<_> = scene.polygons.iter().map(|p| p.bounds()).collect();
        let tiles_x = scene.width.div_ceil(TILE).max(1);
        let tiles_y = scene.height.div_ceil(TILE).max(1);
        let mut bins = vec![Vec::new(); (tiles_x * tiles_y) as usize];
        if scene.width > 0 && scene.height > 0 {
            for (k, &(lo, hi)) in bounds.iter().enumerate() {
                if !valid[k] {
                    continue;
                }
                // Pixel centres i + ½ in (lo − r, hi + r), conservatively.
                let range = |lo: f64, hi: f64, n: u32| -> Option<(u32, u32)> {
                    let a = (lo - radius - 0.5).floor() as i64;
                    let b = (hi + radius - 0.5).ceil() as i64;
                    if b < 0 || a > n as i64 - 1 {
                        return None;
                    }
                    Some((a.max(0) as u32 / TILE, b.min(n as i64 - 1) as u32 / TILE))
                };
                let (Some((tx0, tx1)), Some((ty0, ty1))) = (
                    range(lo.x, hi.x, scene.width),
                    range(lo.y, hi.y, scene.height),
                ) else {
                    continue;
                };
                for ty in ty0..=ty1 {
                    for tx in tx0..=tx1 {
                        bins[(ty * tiles_x + tx) as usize].push(k as u32);
                    }
                }
            }
        }
        let (cuts, order) = match filter.polynomial_degree() {
            Some(d) => (filter.knots(), d as usize + 2),
            None => (subdivide(&filter.knots(), SMOOTH_CELL), SMOOTH_ORDER),
        };
        Self {
            scene,
            filter,
            options: *options,
            radius,
            area_epsilon: AREA_EPSILON_FRACTION * (2.0 * radius) * (2.0 * radius),
            valid,
            tie_keys,
            planes,
            bounds,
            tiles_x,
            bins,
            cuts,
            rule: TriangleRule::new(order),
        }
    }

    fn bytes(&self) -> usize {
        let bins: usize = self.bins.iter().map(|b| b.capacity() * 4 + 24).sum();
        let planes: usize = self
            .planes
            .iter()
            .map(|p| p.capacity() * std::mem::size_of::<HalfPlane>() + 24)
            .sum();
        bins + planes + self.bounds.len() * 32 + self.valid.len() + self.tie_keys.len() * 8
    }

    /// The tie order of polygons `a` and `b` (indices), [`Ordering::Less`] when `a` is in
    /// front at equal depth; identical polygons by index, which changes no value.
    fn tie(&self, a: usize, b: usize) -> Ordering {
        let polys = &self.scene.polygons;
        tie_order_keyed(self.tie_keys[a], &polys[a], self.tie_keys[b], &polys[b]).then(a.cmp(&b))
    }

    fn row(&self, y: u32) -> RowOut {
        let w = self.scene.width as usize;
        let mut out = RowOut {
            values: Vec::with_capacity(w),
            paths: Vec::with_capacity(w),
            errors: Vec::with_capacity(w),
            counts: Counts::default(),
        };
        let tile_row = (y / TILE) * self.tiles_x;
        for x in 0..self.scene.width {
            let bin = &self.bins[(tile_row + x / TILE) as usize];
            let (value, path, error) = self.pixel(x, y, bin, &mut out.counts);
            out.values.push(value);
            out.paths.push(path);
            out.errors.push(error);
        }
        out
    }

    fn pixel(&self, x: u32, y: u32, bin: &[u32], counts: &mut Counts) -> (DVec3, PixelPath, f64) {
        let center = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
        let clipped = self.clip_candidates(bin, center);
        counts.fragments += clipped.len() as u64;
        if !clipped.is_empty() {
            counts.footprint_pixels += 1;
        }
        let textured = || {
            clipped
                .iter()
                .any(|c| self.scene.polygons[c.index].textures.is_some())
        };
        let reason = if self.options.mode == ReferenceMode::Supersampled {
            Reason::Requested
        } else if textured() {
            Reason::Textured
        } else {
            match self.exact_value(&clipped, center) {
                Ok(v) => return (v, PixelPath::Exact, 0.0),
                Err(reason) => reason,
            }
        };
        if self.options.mode == ReferenceMode::Exact {
            return (DVec3::NAN, PixelPath::Unresolved(reason), f64::NAN);
        }
        let candidates = self.candidates(&clipped, center);
        let pixel_index = y as u64 * self.scene.width as u64 + x as u64;
        let (value, error) = self.sample(&candidates, center, pixel_index, counts);
        (value, PixelPath::Sampled(reason), error)
    }

    // -----------------------------------------------------------------------------------------
    // Exact path.
}

#[derive(Clone, Copy, Debug, Default)]
struct Counts {
    samples: u64,
    fragments: u64,
    footprint_pixels: u64,
}

struct RowOut {
    values: Vec<DVec3>,
    paths: Vec<PixelPath>,
    errors: Vec<f64>,
    counts: Counts,
}

fn assemble(
    scene: &ScreenScene,
    prepared: &Prepared<'_>,
    rows: Vec<RowOut>,
    mut stats: RenderStats,
    options: &ReferenceOptions,
) -> ReferenceImage {
    let n = scene.pixel_count();
    let mut values = Vec::with_capacity(n);
    let mut paths = Vec::with_capacity(n);
    let mut errors = Vec::with_capacity(n);
    for row in rows {
        stats.samples += row.counts.samples;
        stats.fragments += row.counts.fragments;
        stats.footprint_pixels += row.counts.footprint_pixels;
        values.extend(row.values);
        paths.extend(row.paths);
        errors.extend(row.errors);
    }
    let to_f32 = |v: &DVec3| Vec3::new(v.x as f32, v.y as f32, v.z as f32);
    let image = LinearImage {
        width: scene.width,
        height: scene.height,
        pixels: values.iter().map(to_f32).collect(),
    };

    let count = |f: &dyn Fn(&PixelPath) -> bool| paths.iter().filter(|p| f(p)).count();
    let exact = count(&|p| *p == PixelPath::Exact);
    let by_reason =
        |r: Reason| count(&|p| *p == PixelPath::Sampled(r) || *p == PixelPath::Unresolved(r));
    let sampled = count(&|p| matches!(p, PixelPath::Sampled(_)));
    let unresolved = count(&|p| matches!(p, PixelPath::Unresolved(_)));
    stats.notes.push(format!(
        "reference {}: {exact} exact pixels, {sampled} supersampled, {unresolved} unresolved \
         (not exact: {} interpenetrating, {} cyclic, {} too complex, {} textured, {} requested)",
        options.mode,
        by_reason(Reason::Interpenetrating),
        by_reason(Reason::Cyclic),
        by_reason(Reason::TooComplex),
        by_reason(Reason::Textured),
        by_reason(Reason::Requested),
    ));
    let order = prepared.rule.order;
    stats.notes.push(match prepared.filter.polynomial_degree() {
        Some(d) => format!(
            "exact path: knot cells, {order}x{order} collapsed Gauss-Legendre per triangle \
             (exact for degree {})",
            2 * d + 1
        ),
        None => format!(
            "exact path: cells of at most {SMOOTH_CELL} px, {order}x{order} collapsed \
             Gauss-Legendre per triangle (about 1e-15 for the Gaussian)"
        ),
    });
    if sampled > 0 {
        let g = options.grid();
        stats.notes.push(format!(
            "supersampler: {g}x{g} jittered strata x {} replicas per pixel, seed {:#x}; \
             standard_error = RMS of the per-pixel standard error over all pixels",
            options.replica_count(),
            options.seed
        ));
        let sum_sq: f64 = errors.iter().filter(|e| e.is_finite()).map(|e| e * e).sum();
        stats.standard_error = Some((sum_sq / n.max(1) as f64).sqrt());
    }
    if unresolved > 0 {
        let w = scene.width.max(1) as usize;
        let listed: Vec<String> = paths
            .iter()
            .enumerate()
            .filter(|(_, p)| matches!(p, PixelPath::Unresolved(_)))
            .take(LISTED_PIXELS)
            .map(|(i, _)| format!("({}, {})", i % w, i / w))
            .collect();
        stats.notes.push(format!(
            "unresolved pixels (NaN): {}{}",
            listed.join(" "),
            if unresolved > LISTED_PIXELS {
                " …"
            } else {
                ""
            }
        ));
    }
    let skipped = prepared.valid.iter().filter(|v| !**v).count();
    if skipped > 0 {
        stats.notes.push(format!(
            "skipped {skipped} polygon(s) that break the ScreenScene invariants"
        ));
    }
    let bytes = image.bytes()
        + values.capacity() * std::mem::size_of::<DVec3>()
        + paths.capacity() * std::mem::size_of::<PixelPath>()
        + errors.capacity() * 8
        + prepared.bytes();
    stats.set_bytes(bytes, n);
    ReferenceImage {
        rendered: Rendered { image, stats },
        values,
        paths,
        standard_errors: errors,
    }
}

// ---------------------------------------------------------------------------------------------

/// The [`ScreenScene`] invariants a polygon must meet to be rendered.
fn is_valid(p: &ScreenPolygon) -> bool {
    let pts = p.point_vec();
    let planes = [p.depth, p.color.r, p.color.g, p.color.b];
    pts.len() >= 3
        && pts.iter().all(|q| q.is_finite())
        && planes
            .iter()
            .all(|q| q.a.is_finite() && q.b.is_finite() && q.c.is_finite())
        && clip::signed_area(&pts) > 0.0
        && clip::is_convex(&pts)
}

fn point_bounds(pts: &[DVec2]) -> (DVec2, DVec2) {
    pts.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

fn as_dvec3(c: Vec3) -> DVec3 {
    DVec3::new(c.x as f64, c.y as f64, c.z as f64)
}
