//! The reference renderer: ground truth for the metrics (DESIGN §7 "reference", §9), for any
//! [`ScreenScene`] and any [`Filter`].
//!
//! Every pixel value is the filtered image of Crow's §"Application of Filtering":
//! `I(c) = ∫∫ h(x − cx) h(y − cy) · colour_visible(x, y) dx dy` over the footprint
//! `[cx − r, cx + r]²`, with the background wherever no polygon is visible. Two ways compute it,
//! chosen per pixel:
//!
//! - **Exact, where the pixel is layered.** The polygons whose bounds meet the footprint are
//!   clipped to it ([`clip::intersect`]). Each pair whose clipped parts overlap (a separating
//!   axis test first, then a non-empty [`clip::intersect`]) is ordered by its depth planes over
//!   the intersection: the difference of two planes is affine, so its sign at the
//!   intersection's vertices decides (within [`DEPTH_EPSILON`]; equal everywhere → the smaller
//!   polygon id is in front; a sign change → the two interpenetrate here). The order graph is
//!   sorted topologically (Kahn, smallest id first among the ready ones, so the order is
//!   deterministic). The pixel is *layered* when no pair interpenetrates and the graph has no
//!   cycle. Then the visible region of each polygon is its clipped part minus every nearer
//!   overlapping one ([`clip::subtract`], a list of disjoint convex pieces), and the colour —
//!   an affine [`ColorPlane`](crate::geometry::ColorPlane) — is integrated against the kernel
//!   over each piece exactly: pieces are cut along the kernel's knot lines
//!   ([`Filter::knots`] offset by the centre) so that `h(x − cx) h(y − cy) (a x + b y + c)` is
//!   a polynomial on each cell (degree `2d + 1` for a kernel of degree `d`: box 1, tents 3,
//!   Mitchell 7), each cell is fan-triangulated and a collapsed (Duffy) product Gauss–Legendre
//!   rule of `(d + 2)²` points per triangle integrates it exactly to rounding. The Gaussian is
//!   not polynomial: its cells are additionally cut every ½ pixel (one σ) and use a 10 × 10
//!   rule; against the closed-form `erf` rectangle weights this is accurate to about 1e-15
//!   (`tests/reference.rs` prints the figure). The background takes the weight left over,
//!   `1 − Σ visible weights`. This path is independent of `crate::coverage`.
//! - **A dense stratified supersampler, elsewhere** (interpenetrating or cyclically overlapping
//!   polygons, or a visible-piece list longer than [`ReferenceOptions::max_pieces`]). The
//!   footprint is split into `g × g` strata with one jittered sample each (own SplitMix64
//!   generator, seeded from the option seed, the pixel index and the replica, so results do
//!   not depend on the thread count); each sample takes the nearest polygon by its depth plane
//!   at the sample (equal depth → smaller id) and is weighted by `h(dx) h(dy)`; the estimate is
//!   normalized by the sum of weights. `R` independent replicas give the pixel value (their
//!   mean) and its standard error.
//!
//! Nothing is clamped: a Mitchell kernel can leave `[0, 1]`, and so does the reference.
//!
//! Speed: polygons are binned into 16 × 16-pixel tiles by their footprint-dilated bounds, and
//! rows run in parallel with rayon (each pixel is computed on its own, so the image is
//! bit-identical under any thread count). Cells that are whole rectangles (most of them, inside
//! polygons) are integrated as products of two 1-D Gauss–Legendre sums. Measured on two shared
//! cores, release mode, a 256 × 256 image of 2920 layered polygons (`reference_speed_256`):
//! box 0.11 s, tent1 0.24 s, tent2 0.16 s, Gaussian 1.8 s, Mitchell 1.3 s.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fmt;

use glam::{DVec2, DVec3, Vec3};
use rayon::prelude::*;

use super::{RenderStats, Rendered, Renderer};
use crate::filter::Filter;
use crate::geometry::clip::{self, HalfPlane};
use crate::geometry::{PolygonId, ScreenPolygon, ScreenScene};
use crate::imaging::LinearImage;
use crate::rng::SplitMix64;

/// Two depths closer than this are equal (depth is in `[0, 1]`).
pub const DEPTH_EPSILON: f64 = 1e-12;
/// Overlaps of less than this fraction of the footprint's area are ignored (they change no
/// pixel value by more than this).
const AREA_EPSILON_FRACTION: f64 = 1e-12;
/// Two clipped polygons are separated when one has an edge with every vertex of the other at
/// most this far (pixels) inside it.
const SEPARATION_TOLERANCE: f64 = 1e-11;

fn separated(a: &[DVec2], b: &[DVec2]) -> bool {
    clip::separated(a, b, SEPARATION_TOLERANCE)
}
/// Relative tolerance of [`as_rectangle`]: a cell this close to its bounding box is
/// integrated as the box (an error of at most this fraction of the cell's weight).
const RECTANGLE_TOLERANCE: f64 = 1e-13;
/// Tile size of the polygon bins, pixels.
const TILE: u32 = 16;
/// Width of the extra quadrature cells for a kernel that is not piecewise polynomial, pixels.
const SMOOTH_CELL: f64 = 0.5;
/// Gauss–Legendre points per direction for a kernel that is not piecewise polynomial.
const SMOOTH_ORDER: usize = 10;
/// Pixels listed by name in the notes when some were not layered.
const LISTED_PIXELS: usize = 8;

/// How the reference computes each pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum ReferenceMode {
    /// Exact where the pixel is layered, the supersampler elsewhere.
    Auto,
    /// Exact only: pixels that are not layered are left NaN, counted and listed in the notes
    /// ([`ReferenceOptions::exact`] turns them into an error).
    Exact,
    /// The supersampler at every pixel (the independent twin of the exact path).
    Supersampled,
}

impl fmt::Display for ReferenceMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ReferenceMode::Auto => "auto",
            ReferenceMode::Exact => "exact",
            ReferenceMode::Supersampled => "supersampled",
        })
    }
}

impl std::str::FromStr for ReferenceMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "auto" => Ok(ReferenceMode::Auto),
            "exact" => Ok(ReferenceMode::Exact),
            "supersampled" => Ok(ReferenceMode::Supersampled),
            _ => Err(format!(
                "unknown reference mode `{s}` (expected auto, exact or supersampled)"
            )),
        }
    }
}

/// Options of the reference renderer. Build from [`ReferenceOptions::DEFAULT`] with the
/// `with_*` setters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct ReferenceOptions {
    /// Which way pixels are computed. Default [`ReferenceMode::Auto`].
    pub mode: ReferenceMode,
    /// Supersampler samples per pixel *per replica*, rounded up to a square `g × g` (one
    /// jittered sample per stratum). Default 1024 (32 × 32).
    pub samples_per_pixel: u32,
    /// Independent supersampler replicas per pixel (at least 2, for the standard error).
    /// Default 4.
    pub replicas: u32,
    /// Seed of the supersampler's jitter. Default `0x5EED_C0DE`.
    pub seed: u64,
    /// Most visible pieces the exact path keeps per pixel before it hands the pixel to the
    /// supersampler (or, in [`ReferenceMode::Exact`], leaves it unresolved). Default 4096.
    pub max_pieces: u32,
}

impl ReferenceOptions {
    /// The defaults stated on each field.
    pub const DEFAULT: Self = Self {
        mode: ReferenceMode::Auto,
        samples_per_pixel: 1024,
        replicas: 4,
        seed: 0x5EED_C0DE,
        max_pieces: 4096,
    };

    /// Sets [`mode`](Self::mode).
    pub const fn with_mode(mut self, mode: ReferenceMode) -> Self {
        self.mode = mode;
        self
    }

    /// Sets [`samples_per_pixel`](Self::samples_per_pixel).
    pub const fn with_samples_per_pixel(mut self, samples: u32) -> Self {
        self.samples_per_pixel = samples;
        self
    }

    /// Sets [`replicas`](Self::replicas).
    pub const fn with_replicas(mut self, replicas: u32) -> Self {
        self.replicas = replicas;
        self
    }

    /// Sets [`seed`](Self::seed).
    pub const fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Sets [`max_pieces`](Self::max_pieces).
    pub const fn with_max_pieces(mut self, max_pieces: u32) -> Self {
        self.max_pieces = max_pieces;
        self
    }

    /// Strata per axis of one replica: `⌈√samples_per_pixel⌉`, at least 1.
    pub fn grid(&self) -> u32 {
        let n = self.samples_per_pixel.max(1);
        let mut g = (n as f64).sqrt() as u32;
        while g * g < n {
            g += 1;
        }
        g
    }

    /// Replicas actually used (at least 2).
    pub fn replica_count(&self) -> u32 {
        self.replicas.max(2)
    }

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

impl Default for ReferenceOptions {
    fn default() -> Self {
        Self::DEFAULT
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

/// Why a pixel is not layered.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum NotLayered {
    /// The depth planes of `a` and `b` cross inside their common part of the footprint.
    Interpenetrating { a: PolygonId, b: PolygonId },
    /// The front-to-back graph has a cycle among (or behind) these polygons, ascending ids.
    Cyclic { polygons: Vec<PolygonId> },
}

/// Why a pixel left the exact path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Reason {
    /// [`ReferenceMode::Supersampled`] asked for the supersampler everywhere.
    Requested,
    /// Two polygons interpenetrate in the footprint.
    Interpenetrating,
    /// Polygons overlap cyclically in the footprint.
    Cyclic,
    /// The visible-piece list outgrew [`ReferenceOptions::max_pieces`].
    TooComplex,
}

impl From<&NotLayered> for Reason {
    fn from(n: &NotLayered) -> Self {
        match n {
            NotLayered::Interpenetrating { .. } => Reason::Interpenetrating,
            NotLayered::Cyclic { .. } => Reason::Cyclic,
        }
    }
}

/// How one pixel was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum PixelPath {
    /// Exactly (to rounding, or the Gaussian's quadrature accuracy).
    Exact,
    /// By the supersampler, for this reason.
    Sampled(Reason),
    /// Not computed ([`ReferenceMode::Exact`] only): the value is NaN.
    Unresolved(Reason),
}

/// Pixels [`ReferenceMode::Exact`] could not compute.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{} pixel(s) are not layered, first {:?}", .pixels.len(), .pixels.first())]
pub struct Unresolved {
    /// `(x, y, reason)`, row-major order.
    pub pixels: Vec<(u32, u32, Reason)>,
}

/// A reference image with per-pixel detail.
#[derive(Clone, Debug)]
pub struct ReferenceImage {
    /// The `f32` image and the stats.
    pub rendered: Rendered,
    /// The same values in `f64`, row-major (NaN where unresolved).
    pub values: Vec<DVec3>,
    /// How each pixel was computed, row-major.
    pub paths: Vec<PixelPath>,
    /// Standard error of each pixel (root mean square over the channels; 0 where exact).
    pub standard_errors: Vec<f64>,
}

impl ReferenceImage {
    fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.rendered.image.width as usize + x as usize
    }

    /// The `f64` value of pixel `(x, y)`.
    pub fn value(&self, x: u32, y: u32) -> DVec3 {
        self.values[self.index(x, y)]
    }

    /// How pixel `(x, y)` was computed.
    pub fn path(&self, x: u32, y: u32) -> PixelPath {
        self.paths[self.index(x, y)]
    }

    /// Standard error of pixel `(x, y)`.
    pub fn standard_error(&self, x: u32, y: u32) -> f64 {
        self.standard_errors[self.index(x, y)]
    }

    /// The unresolved pixels, row-major.
    pub fn unresolved(&self) -> impl Iterator<Item = (u32, u32, Reason)> + '_ {
        let w = self.rendered.image.width.max(1);
        self.paths
            .iter()
            .enumerate()
            .filter_map(move |(i, p)| match p {
                PixelPath::Unresolved(r) => Some(((i as u32) % w, (i as u32) / w, *r)),
                _ => None,
            })
    }
}

/// The front-to-back order of the polygons that reach pixel `(x, y)`'s footprint under
/// `filter`, or why the pixel is not layered. Polygons that fail the [`ScreenScene`]
/// invariants are ignored, as in rendering.
pub fn layer_order(
    scene: &ScreenScene,
    filter: Filter,
    x: u32,
    y: u32,
) -> Result<Vec<PolygonId>, NotLayered> {
    let prepared = Prepared::new(scene, filter, &ReferenceOptions::DEFAULT);
    let center = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
    let all: Vec<u32> = (0..scene.polygons.len() as u32)
        .filter(|&k| prepared.valid[k as usize])
        .collect();
    let clipped = prepared.clip_candidates(&all, center);
    let layers = prepared.layer(&clipped)?;
    Ok(layers
        .order
        .iter()
        .map(|&k| prepared.scene.polygons[clipped[k].index].id)
        .collect())
}

// ---------------------------------------------------------------------------------------------
// Preparation: validation, bins, quadrature.

/// Everything a row needs, shared read-only by the worker threads.
struct Prepared<'a> {
    scene: &'a ScreenScene,
    filter: Filter,
    options: ReferenceOptions,
    radius: f64,
    area_epsilon: f64,
    /// Polygons that satisfy the invariants.
    valid: Vec<bool>,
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
        bins + planes + self.bounds.len() * 32 + self.valid.len()
    }

    /// The polygons (indices, ascending) that meet the footprint centred at `center`,
    /// clipped to it.
    fn clip_candidates(&self, candidates: &[u32], center: DVec2) -> Vec<Clipped> {
        let r = self.radius;
        let footprint = clip::rect(center.x - r, center.y - r, center.x + r, center.y + r);
        let mut out = Vec::new();
        for &k in candidates {
            let (lo, hi) = self.bounds[k as usize];
            if lo.x >= center.x + r
                || hi.x <= center.x - r
                || lo.y >= center.y + r
                || hi.y <= center.y - r
            {
                continue;
            }
            let poly = &self.scene.polygons[k as usize];
            let pts = clip::intersect(&poly.point_vec(), &footprint);
            if pts.is_empty() || clip::signed_area(&pts) <= self.area_epsilon {
                continue;
            }
            let (lo, hi) = point_bounds(&pts);
            out.push(Clipped {
                index: k as usize,
                pts,
                lo,
                hi,
            });
        }
        out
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
        let reason = if self.options.mode == ReferenceMode::Supersampled {
            Reason::Requested
        } else {
            match self.layer(&clipped) {
                Ok(layers) => match self.exact_value(&clipped, &layers, center) {
                    Some(v) => return (v, PixelPath::Exact, 0.0),
                    None => Reason::TooComplex,
                },
                Err(n) => Reason::from(&n),
            }
        };
        if self.options.mode == ReferenceMode::Exact {
            return (DVec3::NAN, PixelPath::Unresolved(reason), f64::NAN);
        }
        let candidates: Vec<usize> = clipped.iter().map(|c| c.index).collect();
        let pixel_index = y as u64 * self.scene.width as u64 + x as u64;
        let (value, error) = self.sample(&candidates, center, pixel_index, counts);
        (value, PixelPath::Sampled(reason), error)
    }

    // -----------------------------------------------------------------------------------------
    // Exact path.

    /// Orders the clipped polygons front to back, or says why they cannot be.
    fn layer(&self, clipped: &[Clipped]) -> Result<Layers, NotLayered> {
        let n = clipped.len();
        let polys = &self.scene.polygons;
        let mut behind: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut indegree = vec![0usize; n];
        let mut overlaps: Vec<Vec<usize>> = vec![Vec::new(); n];
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = (&clipped[i], &clipped[j]);
                if !boxes_overlap(a.lo, a.hi, b.lo, b.hi) || separated(&a.pts, &b.pts) {
                    continue;
                }
                let common = clip::intersect(&a.pts, &b.pts);
                if common.is_empty() || clip::signed_area(&common) <= self.area_epsilon {
                    continue;
                }
                let (pa, pb) = (&polys[a.index], &polys[b.index]);
                let (lo, hi) = common
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |acc, p| {
                        let d = pa.depth.at(p.x, p.y) - pb.depth.at(p.x, p.y);
                        (acc.0.min(d), acc.1.max(d))
                    });
                // Ids ascend with the index, so on a tie `i` (smaller id) is in front.
                let i_in_front = if hi <= DEPTH_EPSILON && lo >= -DEPTH_EPSILON {
                    true
                } else if lo >= -DEPTH_EPSILON {
                    false
                } else if hi <= DEPTH_EPSILON {
                    true
                } else {
                    return Err(NotLayered::Interpenetrating { a: pa.id, b: pb.id });
                };
                let (front, back) = if i_in_front { (i, j) } else { (j, i) };
                behind[front].push(back);
                indegree[back] += 1;
                overlaps[i].push(j);
                overlaps[j].push(i);
            }
        }
        let mut ready: BinaryHeap<Reverse<usize>> =
            (0..n).filter(|&k| indegree[k] == 0).map(Reverse).collect();
        let mut order = Vec::with_capacity(n);
        while let Some(Reverse(k)) = ready.pop() {
            order.push(k);
            for &b in &behind[k] {
                indegree[b] -= 1;
                if indegree[b] == 0 {
                    ready.push(Reverse(b));
                }
            }
        }
        if order.len() < n {
            let polygons = (0..n)
                .filter(|&k| indegree[k] > 0)
                .map(|k| polys[clipped[k].index].id)
                .collect();
            return Err(NotLayered::Cyclic { polygons });
        }
        Ok(Layers { order, overlaps })
    }

    /// The exact pixel value of a layered footprint, or `None` when the visible pieces
    /// outgrow the limit.
    fn exact_value(&self, clipped: &[Clipped], layers: &Layers, center: DVec2) -> Option<DVec3> {
        let mut rank = vec![0usize; clipped.len()];
        for (r, &k) in layers.order.iter().enumerate() {
            rank[k] = r;
        }
        let limit = self.options.max_pieces as usize;
        let mut total_weight = 0.0;
        let mut color = DVec3::ZERO;
        let mut pieces: Vec<Vec<DVec2>> = Vec::new();
        let mut next: Vec<Vec<DVec2>> = Vec::new();
        for &k in &layers.order {
            pieces.clear();
            pieces.push(clipped[k].pts.clone());
            for &q in &layers.overlaps[k] {
                if rank[q] > rank[k] {
                    continue;
                }
                let cq = &clipped[q];
                next.clear();
                for piece in pieces.drain(..) {
                    let (lo, hi) = point_bounds(&piece);
                    if !boxes_overlap(lo, hi, cq.lo, cq.hi) || separated(&piece, &cq.pts) {
                        next.push(piece);
                        continue;
                    }
                    next.extend(
                        clip::subtract(&piece, &cq.pts)
                            .into_iter()
                            .filter(|p| clip::signed_area(p) > self.area_epsilon),
                    );
                }
                std::mem::swap(&mut pieces, &mut next);
                if pieces.len() > limit {
                    return None;
                }
                if pieces.is_empty() {
                    break;
                }
            }
            let poly = &self.scene.polygons[clipped[k].index];
            for piece in &pieces {
                let m = self.moments(piece, center);
                total_weight += m.x;
                color += color_integral(poly, center, m);
            }
        }
        Some(color + (1.0 - total_weight) * as_dvec3(self.scene.background))
    }

    /// `(∫ w, ∫ w·(x − cx), ∫ w·(y − cy))` over a convex piece, `w = h(x − cx) h(y − cy)`.
    fn moments(&self, piece: &[DVec2], center: DVec2) -> DVec3 {
        let (lo, hi) = point_bounds(piece);
        let mut acc = DVec3::ZERO;
        let mut slab = Vec::new();
        let mut cell = Vec::new();
        let mut tmp = Vec::new();
        for xs in self.cuts.windows(2) {
            let (x0, x1) = (center.x + xs[0], center.x + xs[1]);
            if x1 <= lo.x || x0 >= hi.x {
                continue;
            }
            clip_slab(piece, DVec2::X, x0, x1, lo.x, hi.x, &mut slab, &mut tmp);
            if slab.is_empty() {
                continue;
            }
            let (slo, shi) = point_bounds(&slab);
            for ys in self.cuts.windows(2) {
                let (y0, y1) = (center.y + ys[0], center.y + ys[1]);
                if y1 <= slo.y || y0 >= shi.y {
                    continue;
                }
                clip_slab(&slab, DVec2::Y, y0, y1, slo.y, shi.y, &mut cell, &mut tmp);
                if let Some((clo, chi)) = as_rectangle(&cell) {
                    acc += self.rectangle_moments(clo, chi, center);
                    continue;
                }
                for t in 1..cell.len().saturating_sub(1) {
                    acc += self.triangle_moments(cell[0], cell[t], cell[t + 1], center);
                }
            }
        }
        acc
    }

    /// Moments over an axis-aligned rectangle: the integrand is separable, so two 1-D
    /// Gauss–Legendre sums give `∫h`, `∫h·t` in each direction.
    fn rectangle_moments(&self, lo: DVec2, hi: DVec2, center: DVec2) -> DVec3 {
        let line = |a: f64, b: f64| {
            let len = b - a;
            self.rule.line.iter().fold((0.0, 0.0), |(s0, s1), &(u, w)| {
                let t = a + u * len;
                let h = w * len * self.filter.eval(t);
                (s0 + h, s1 + h * t)
            })
        };
        let (x0, x1) = line(lo.x - center.x, hi.x - center.x);
        let (y0, y1) = line(lo.y - center.y, hi.y - center.y);
        DVec3::new(x0 * y0, x1 * y0, x0 * y1)
    }

    fn triangle_moments(&self, a: DVec2, b: DVec2, c: DVec2, center: DVec2) -> DVec3 {
        let twice_area = (b - a).perp_dot(c - a);
        if twice_area <= 0.0 {
            return DVec3::ZERO;
        }
        let mut acc = DVec3::ZERO;
        for q in &self.rule.points {
            let p = a * q.l[0] + b * q.l[1] + c * q.l[2] - center;
            let w = q.w * self.filter.eval(p.x) * self.filter.eval(p.y);
            acc += DVec3::new(w, w * p.x, w * p.y);
        }
        acc * twice_area
    }

    // -----------------------------------------------------------------------------------------
    // Supersampled path.

    /// Mean of the replicas and its standard error (RMS over channels).
    fn sample(
        &self,
        candidates: &[usize],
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
                    sum += w * self.nearest_color(candidates, p).unwrap_or(background);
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

    /// Colour of the nearest candidate containing `p` (equal depth: smaller id).
    fn nearest_color(&self, candidates: &[usize], p: DVec2) -> Option<DVec3> {
        let mut best: Option<(f64, usize)> = None;
        for &k in candidates {
            if self.planes[k].iter().any(|h| h.eval(p) > 0.0) {
                continue;
            }
            let z = self.scene.polygons[k].depth.at(p.x, p.y);
            // Candidates ascend by id, so keeping the first of equal depths keeps the smaller id.
            if best.is_none_or(|(bz, _)| z < bz) {
                best = Some((z, k));
            }
        }
        best.map(|(_, k)| {
            let c = &self.scene.polygons[k].color;
            DVec3::new(c.r.at(p.x, p.y), c.g.at(p.x, p.y), c.b.at(p.x, p.y))
        })
    }
}

/// One polygon clipped to a footprint.
struct Clipped {
    /// Index (= id) in the scene.
    index: usize,
    pts: Vec<DVec2>,
    lo: DVec2,
    hi: DVec2,
}

/// A front-to-back order (indices into the clipped list) and who overlaps whom.
struct Layers {
    order: Vec<usize>,
    overlaps: Vec<Vec<usize>>,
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
         (not exact: {} interpenetrating, {} cyclic, {} too complex, {} requested)",
        options.mode,
        by_reason(Reason::Interpenetrating),
        by_reason(Reason::Cyclic),
        by_reason(Reason::TooComplex),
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
// Geometry helpers.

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

fn boxes_overlap(alo: DVec2, ahi: DVec2, blo: DVec2, bhi: DVec2) -> bool {
    alo.x < bhi.x && blo.x < ahi.x && alo.y < bhi.y && blo.y < ahi.y
}

/// The bounds of a convex cell that is its own bounding box (every vertex at a corner, the
/// area that of the box, both to rounding), or `None`.
fn as_rectangle(cell: &[DVec2]) -> Option<(DVec2, DVec2)> {
    if cell.len() < 4 {
        return None;
    }
    let (lo, hi) = point_bounds(cell);
    let size = hi - lo;
    let tol = RECTANGLE_TOLERANCE * (1.0 + lo.abs().max(hi.abs()).max_element());
    let near = |a: f64, b: f64| (a - b).abs() <= tol;
    let corners = cell
        .iter()
        .all(|p| (near(p.x, lo.x) || near(p.x, hi.x)) && (near(p.y, lo.y) || near(p.y, hi.y)));
    let full = clip::signed_area(cell) >= (1.0 - RECTANGLE_TOLERANCE) * size.x * size.y;
    (corners && full).then_some((lo, hi))
}

/// Clips `poly` to `lo ≤ axis·p ≤ hi`, skipping a side the polygon does not cross
/// (`min`, `max`: its extent along `axis`). The result goes to `out`.
#[allow(clippy::too_many_arguments)]
fn clip_slab(
    poly: &[DVec2],
    axis: DVec2,
    lo: f64,
    hi: f64,
    min: f64,
    max: f64,
    out: &mut Vec<DVec2>,
    tmp: &mut Vec<DVec2>,
) {
    out.clear();
    out.extend_from_slice(poly);
    if min < lo {
        clip::clip_into(
            out,
            HalfPlane {
                normal: -axis,
                offset: -lo,
            },
            tmp,
        );
        std::mem::swap(out, tmp);
    }
    if max > hi && !out.is_empty() {
        clip::clip_into(
            out,
            HalfPlane {
                normal: axis,
                offset: hi,
            },
            tmp,
        );
        std::mem::swap(out, tmp);
    }
}

/// `∫ w · colour` over a piece from its moments: the colour plane is affine, so
/// `∫ w (a x + b y + c) = (a cx + b cy + c) ∫w + a ∫w dx + b ∫w dy`.
fn color_integral(poly: &ScreenPolygon, center: DVec2, m: DVec3) -> DVec3 {
    let ch = |p: &crate::geometry::Plane| p.at(center.x, center.y) * m.x + p.a * m.y + p.b * m.z;
    DVec3::new(ch(&poly.color.r), ch(&poly.color.g), ch(&poly.color.b))
}

fn as_dvec3(c: Vec3) -> DVec3 {
    DVec3::new(c.x as f64, c.y as f64, c.z as f64)
}

/// The knots with each interval cut into equal parts no wider than `max_width`.
fn subdivide(knots: &[f64], max_width: f64) -> Vec<f64> {
    let mut out = vec![knots[0]];
    for w in knots.windows(2) {
        let parts = ((w[1] - w[0]) / max_width).ceil().max(1.0) as usize;
        for k in 1..parts {
            out.push(w[0] + (w[1] - w[0]) * k as f64 / parts as f64);
        }
        out.push(w[1]);
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Quadrature.

/// Gauss–Legendre nodes and weights on `[0, 1]` (weights sum to 1), by Newton's method on
/// the Legendre recurrence; exact for polynomials of degree `2n − 1`.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                let pn = p1;
                dp = n as f64 * (x * pn - p0) / (x * x - 1.0);
                let dx = pn / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            (0.5 * (x + 1.0), 0.5 * w)
        })
        .collect()
}

/// A collapsed (Duffy) product rule on a triangle: `p = (1 − u) A + u (1 − v) B + u v C`,
/// Jacobian `2·area·u`; with `n` Gauss–Legendre points per direction it is exact for
/// polynomials of total degree `2n − 2` in `(x, y)`.
struct TriangleRule {
    order: usize,
    points: Vec<RulePoint>,
    /// The 1-D Gauss–Legendre rule on `[0, 1]` it is made of (for rectangular cells).
    line: Vec<(f64, f64)>,
}

/// Barycentric coordinates and weight (the weights sum to ½, the reference triangle's area).
struct RulePoint {
    l: [f64; 3],
    w: f64,
}

impl TriangleRule {
    fn new(order: usize) -> Self {
        let gl = gauss_legendre(order);
        let mut points = Vec::with_capacity(order * order);
        for &(u, wu) in &gl {
            for &(v, wv) in &gl {
                points.push(RulePoint {
                    l: [1.0 - u, u * (1.0 - v), u * v],
                    w: wu * wv * u,
                });
            }
        }
        Self {
            order,
            points,
            line: gl,
        }
    }
}

/// The sample stream of one pixel and replica: independent of every other pixel, so the image
/// does not depend on the order or thread in which pixels are computed.
fn sample_stream(seed: u64, pixel: u64, replica: u64) -> SplitMix64 {
    let a = SplitMix64(seed).next_u64() ^ pixel;
    SplitMix64(SplitMix64(a).next_u64() ^ replica.wrapping_mul(0xD1B5_4A32_D192_ED03))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
        for n in 1..=12 {
            let rule = gauss_legendre(n);
            for k in 0..2 * n {
                let got: f64 = rule.iter().map(|&(x, w)| w * x.powi(k as i32)).sum();
                let want = 1.0 / (k + 1) as f64;
                assert!((got - want).abs() < 1e-14, "n {n} k {k}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn triangle_rule_integrates_monomials_exactly() {
        // ∫∫ over the unit right triangle of x^i y^j = i! j! / (i + j + 2)!.
        let fact = |n: u32| (1..=n).map(f64::from).product::<f64>();
        for order in 2..=6 {
            let rule = TriangleRule::new(order);
            let max_degree = 2 * order as u32 - 2;
            for i in 0..=max_degree {
                for j in 0..=max_degree - i {
                    let got: f64 = rule
                        .points
                        .iter()
                        .map(|q| {
                            // A = (0,0), B = (1,0), C = (0,1).
                            let (x, y) = (q.l[1], q.l[2]);
                            q.w * x.powi(i as i32) * y.powi(j as i32)
                        })
                        .sum();
                    let want = fact(i) * fact(j) / fact(i + j + 2);
                    assert!((got - want).abs() < 1e-15, "order {order} x^{i} y^{j}");
                }
            }
        }
    }

    #[test]
    fn box_moments_are_area_and_first_moments() {
        // Box kernel: ∫w = area of piece ∩ pixel, ∫w dx = area · (centroid.x − cx).
        let scene = ScreenScene::new(4, 4, Vec3::ZERO);
        let prepared = Prepared::new(&scene, Filter::Box, &ReferenceOptions::DEFAULT);
        let tri = [
            DVec2::new(1.1, 1.2),
            DVec2::new(1.9, 1.4),
            DVec2::new(1.3, 1.8),
        ];
        let center = DVec2::new(1.5, 1.5);
        let m = prepared.moments(&tri, center);
        let area = clip::signed_area(&tri);
        let centroid = (tri[0] + tri[1] + tri[2]) / 3.0;
        assert!((m.x - area).abs() < 1e-15);
        assert!((m.y - area * (centroid.x - center.x)).abs() < 1e-15);
        assert!((m.z - area * (centroid.y - center.y)).abs() < 1e-15);
    }

    #[test]
    fn rectangle_cells_match_the_triangle_rule() {
        let scene = ScreenScene::new(4, 4, Vec3::ZERO);
        let center = DVec2::new(1.5, 1.5);
        for filter in Filter::ALL {
            let prepared = Prepared::new(&scene, filter, &ReferenceOptions::DEFAULT);
            // A cell inside one knot interval in each direction.
            let (lo, hi) = (DVec2::new(1.55, 1.6), DVec2::new(1.9, 1.95));
            let cell = clip::rect(lo.x, lo.y, hi.x, hi.y);
            assert_eq!(as_rectangle(&cell), Some((lo, hi)));
            let by_box = prepared.rectangle_moments(lo, hi, center);
            let by_triangles = prepared.triangle_moments(cell[0], cell[1], cell[2], center)
                + prepared.triangle_moments(cell[0], cell[2], cell[3], center);
            assert!(
                (by_box - by_triangles).abs().max_element() < 1e-15,
                "{filter}"
            );
        }
        let tri = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0 + 1e-9),
        ];
        assert_eq!(as_rectangle(&tri), None);
    }

    #[test]
    fn gaussian_triangle_rule_is_converged() {
        // The Gaussian is not polynomial: compare the production rule on a cell-sized
        // triangle against a much higher order.
        let scene = ScreenScene::new(4, 4, Vec3::ZERO);
        let mut prepared = Prepared::new(&scene, Filter::Gaussian, &ReferenceOptions::DEFAULT);
        let center = DVec2::new(1.5, 1.5);
        let (a, b, c) = (
            DVec2::new(1.0, 1.0),
            DVec2::new(1.5, 1.1),
            DVec2::new(1.2, 1.5),
        );
        let production = prepared.triangle_moments(a, b, c, center);
        prepared.rule = TriangleRule::new(24);
        let fine = prepared.triangle_moments(a, b, c, center);
        let err = (production - fine).abs().max_element();
        println!("gaussian triangle rule {SMOOTH_ORDER}x{SMOOTH_ORDER} vs 24x24: {err:.1e}");
        assert!(err < 1e-15, "{err}");
    }

    #[test]
    fn splitmix_streams_are_deterministic_and_distinct() {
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

    #[test]
    fn subdivision_keeps_the_knots() {
        let cuts = subdivide(&[-1.5, 1.5], 0.5);
        assert_eq!(cuts.len(), 7);
        assert_eq!(cuts[0], -1.5);
        assert_eq!(cuts[6], 1.5);
        assert!((cuts[3]).abs() < 1e-15);
    }
}
