//! The coverage-record z-buffer (`--method records`, DESIGN §6–7): a plain z-buffer for
//! untagged pixels plus sparse coverage records at tagged ones — the fix for the case the paper
//! warns about, "where a surface appears behind a previously rendered edge, the intensity of
//! the edge and the extent of its contribution to the sample must be recorded".
//!
//! Phases (each timed in [`RenderStats`]):
//! 1. **tag** — the adjacent-polygon list and edge/pixel tags (`geometry::tagging`);
//! 2. **cull** — for every tagged pixel, the least far depth of a polygon that covers its whole
//!    footprint (the interior run of Crow's filtering tiler);
//! 3. **count** — visible candidate fragments per record, so that every record gets exactly
//!    `min(count, K)` slots: memory follows the scene;
//! 4. **draw** — each polygon once: Crow's conventional tiler for its untagged centre samples
//!    (depth test into the z-buffer), the filtering tiler (Fig. 12) for its tagged footprint
//!    pixels, each of which gets a [`Fragment`] (depth, colour, `F`, sub-sample mask);
//! 5. **resolve** — per record, front to back: by sub-sample masks ([`resolve`]) or, with
//!    [`ResolveMode::Geometry`], exactly by clipping the fragments' kept edges against each
//!    other ([`geometry`]), with the mask resolve as the bounded fallback.
//!
//! The image does not depend on the order of the input polygons: ties are broken by keys
//! derived from each polygon's own data, and the store's state is a function of the set of
//! fragments (see [`store`]).

pub mod fragment;
pub mod geometry;
pub mod resolve;
pub mod store;

use std::fmt;

use glam::DVec2;

use self::fragment::{Fragment, ordered_bits};
use self::geometry::{FragmentGeometry, GeometryScratch, edge_planes};
use self::resolve::{SampleWeights, Scratch};
use self::store::{PixelRank, RecordStore};
use super::edges::{SampleLattice, walk};
use super::{RenderStats, Rendered, Renderer};
use crate::coverage::tiler::FilterTiler;
use crate::coverage::{Coverage, CoverageMode, MaskCoverage};
use crate::filter::Filter;
use crate::geometry::adjacency::Adjacency;
use crate::geometry::clip::HalfPlane;
use crate::geometry::tagging::{TagOptions, Tags};
use crate::geometry::{Plane, ScreenPolygon, ScreenScene};
use crate::imaging::LinearImage;

/// Which depth a fragment keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthMode {
    /// Depth at the pixel centre only: visibility by mask order.
    Center,
    /// The depth plane: visibility per sub-sample where depths interleave (interpenetration).
    Plane,
}

impl fmt::Display for DepthMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DepthMode::Center => "center",
            DepthMode::Plane => "plane",
        })
    }
}

impl std::str::FromStr for DepthMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "center" | "centre" => Ok(DepthMode::Center),
            "plane" => Ok(DepthMode::Plane),
            _ => Err(format!(
                "unknown depth mode `{s}` (expected center or plane)"
            )),
        }
    }
}

/// How a record's visibility is resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResolveMode {
    /// Sub-sample masks: exact `F` where unoccluded, mask fractions where fragments overlap
    /// ([`resolve`]).
    Masks,
    /// Geometric fragments: visible regions by clipping, integrated exactly ([`geometry`]);
    /// the mask resolve past the piece budget.
    Geometry,
}

impl fmt::Display for ResolveMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ResolveMode::Masks => "masks",
            ResolveMode::Geometry => "geometry",
        })
    }
}

impl std::str::FromStr for ResolveMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "masks" | "mask" => Ok(ResolveMode::Masks),
            "geometry" => Ok(ResolveMode::Geometry),
            _ => Err(format!(
                "unknown resolve mode `{s}` (expected masks or geometry)"
            )),
        }
    }
}

/// Knobs of the records method (the memory/accuracy trade-off), with accuracy-first defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordsOptions {
    /// Fragments kept exactly per record; the rest fold into the tail. Default 8.
    pub k: usize,
    /// Sub-sample mask bits per fragment. Default 256.
    pub mask_bits: u32,
    /// Depth kept per fragment. Default [`DepthMode::Plane`].
    pub depth: DepthMode,
    /// Evaluator of `F`. Default [`CoverageMode::Exact`].
    pub coverage: CoverageMode,
    /// Tag edges and keep records only at tagged pixels; `false` keeps records everywhere.
    /// Default true.
    pub tagging: bool,
    /// Small/thin polygon thresholds and interpenetration tagging.
    pub tags: TagOptions,
    /// How records are resolved. Default [`ResolveMode::Geometry`]: measured on the built-in
    /// scenes (`cost_of_geometry_against_masks` in `tests/exact_resolve.rs`) its resolve phase
    /// is faster than the mask resolve's on most (crow-parabolas 256², box: 10 ms against
    /// 21 ms) and whole renders take from 0.7× to 1.3× the time, while the error against the
    /// exact reference falls from 1e-4–2e-3 to 1e-8; the price is memory, about 2× the bytes
    /// per pixel (236 against 110 on crow-parabolas, box).
    pub resolve: ResolveMode,
    /// Pieces the geometric resolve may make per record before it falls back to masks.
    /// Default [`geometry::DEFAULT_PIECE_BUDGET`].
    pub budget: u32,
}

impl RecordsOptions {
    /// The documented defaults.
    pub const DEFAULT: RecordsOptions = RecordsOptions {
        k: 8,
        mask_bits: 256,
        depth: DepthMode::Plane,
        coverage: CoverageMode::Exact,
        tagging: true,
        tags: TagOptions::DEFAULT,
        resolve: ResolveMode::Geometry,
        budget: geometry::DEFAULT_PIECE_BUDGET,
    };
}

impl Default for RecordsOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A 64-bit order key from a polygon's own data (vertex positions, depths and colours), so
/// that equal depths resolve the same way under any permutation of the input (DESIGN §1).
pub fn tie_key(poly: &ScreenPolygon) -> u64 {
    let mut h = 0x9e37_79b9_7f4a_7c15u64;
    let mut mix = |v: u64| {
        h ^= v;
        h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
        h ^= h >> 31;
    };
    for v in &poly.vertices {
        mix(v.pos.x.to_bits());
        mix(v.pos.y.to_bits());
        mix(v.z.to_bits());
        mix(u64::from(v.color.x.to_bits()) << 32 | u64::from(v.color.y.to_bits()));
        mix(u64::from(v.color.z.to_bits()));
    }
    h
}

/// What one polygon needs at each of its pixels, computed once per polygon.
struct PolygonSetup {
    points: Vec<DVec2>,
    tie: u64,
    /// Depth slopes in pixel units; zero in [`DepthMode::Center`].
    dz: (f64, f64),
    /// Half the depth spread over a footprint: `(|a| + |b|) r`.
    spread: f64,
    /// Canonical edge half-planes (geometric resolve only).
    planes: Vec<HalfPlane>,
}

impl PolygonSetup {
    fn new(poly: &ScreenPolygon, depth: DepthMode, r: f64, geometric: bool) -> Self {
        let dz = match depth {
            DepthMode::Plane => (poly.depth.a, poly.depth.b),
            DepthMode::Center => (0.0, 0.0),
        };
        let points = poly.point_vec();
        Self {
            planes: if geometric {
                edge_planes(&points)
            } else {
                Vec::new()
            },
            points,
            tie: tie_key(poly),
            dz,
            spread: (dz.0.abs() + dz.1.abs()) * r,
        }
    }

    /// The depth plane the geometric resolve uses: the polygon's, or the constant centre
    /// depth in [`DepthMode::Center`].
    fn depth_plane(&self, poly: &ScreenPolygon, c: DVec2) -> Plane {
        if self.dz == (0.0, 0.0) {
            Plane {
                a: 0.0,
                b: 0.0,
                c: poly.depth.at(c.x, c.y),
            }
        } else {
            poly.depth
        }
    }

    /// Nearest and farthest depth of the polygon's plane over the footprint at `c`, as the
    /// store compares them (`f32`).
    #[inline]
    fn depth_range(&self, poly: &ScreenPolygon, c: DVec2) -> (f32, f32) {
        let z = poly.depth.at(c.x, c.y);
        ((z - self.spread) as f32, (z + self.spread) as f32)
    }
}

/// The mask sub-samples as the resolve sees them.
impl SampleWeights for MaskCoverage {
    fn words(&self) -> usize {
        MaskCoverage::words(self)
    }
    fn offset(&self, bit: usize) -> (f32, f32) {
        let o = MaskCoverage::offset(self, bit);
        (o.x as f32, o.y as f32)
    }
    fn weight(&self, mask: &[u64]) -> f64 {
        self.weight_of_words(mask)
    }
    fn total(&self) -> f64 {
        self.total_weight()
    }
    fn radius(&self) -> f32 {
        MaskCoverage::radius(self) as f32
    }
}

impl Renderer for RecordsOptions {
    fn label(&self) -> String {
        format!(
            "records k={} mask={} depth={} coverage={} tagging={} resolve={}",
            self.k,
            self.mask_bits,
            self.depth,
            self.coverage,
            if self.tagging { "on" } else { "off" },
            self.resolve
        )
    }

    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered {
        let mut stats = RenderStats::named(self.label());
        let coverage = Coverage::new(filter, self.coverage).expect("validated coverage mode");
        let masks = MaskCoverage::new(filter, self.mask_bits).expect("validated mask bits");
        let r = filter.radius();
        let (w, h) = (scene.width, scene.height);
        let pixels = scene.pixel_count();
        let geometric = self.resolve == ResolveMode::Geometry;

        let (tags, adjacency_bytes) = stats.time("tag", || {
            if self.tagging {
                let adjacency = Adjacency::build(scene);
                (
                    Tags::build(scene, &adjacency, r, &self.tags),
                    adjacency.bytes(),
                )
            } else {
                (Tags::everything(scene), 0)
            }
        });
        let rank = PixelRank::new(&tags.pixels);
        stats.tagged_pixels = rank.count() as u64;
        let setups: Vec<PolygonSetup> = scene
            .polygons
            .iter()
            .map(|p| PolygonSetup::new(p, self.depth, r, geometric))
            .collect();
        let mut store = RecordStore::new(rank.count(), masks.words());
        if geometric {
            store = store.with_geometry();
        }
        let mut tiler = FilterTiler::new();

        // Cull: polygons covering whole footprints of tagged pixels.
        stats.time("cull", || {
            for (poly, setup) in scene.polygons.iter().zip(&setups) {
                tiler.rows(r, &setup.points, w, h, |row| {
                    for i in row.interior.clone() {
                        if let Some(rec) = rank.record(row.y as usize * w as usize + i as usize) {
                            let c = pixel_centre(i, row.y);
                            store.offer_cull(rec, setup.depth_range(poly, c).1);
                        }
                    }
                });
            }
        });

        // Count: visible candidates per record.
        stats.time("count", || {
            let mut counts = vec![0u32; rank.count()];
            for (poly, setup) in scene.polygons.iter().zip(&setups) {
                tiler.rows(r, &setup.points, w, h, |row| {
                    for i in row.span.clone() {
                        if let Some(rec) = rank.record(row.y as usize * w as usize + i as usize)
                            && !store
                                .is_hidden(rec, setup.depth_range(poly, pixel_centre(i, row.y)).0)
                        {
                            counts[rec as usize] += 1;
                        }
                    }
                });
            }
            store.allocate(&counts, self.k);
        });

        // Draw: z-buffer samples at untagged pixels, fragments at tagged ones.
        let mut depth = vec![u64::MAX; pixels];
        let mut color = vec![scene.background; pixels];
        let lattice = SampleLattice::pixel_centres(w, h);
        let mut mask = vec![0u64; masks.words()];
        let full_mask: Vec<u64> = {
            let mut m = vec![0u64; masks.words()];
            masks.mask_into(
                &crate::geometry::clip::rect(-1e9, -1e9, 1e9, 1e9),
                DVec2::ZERO,
                &mut m,
            );
            m
        };
        let mut fragments = 0u64;
        let mut culls = 0u64;
        let mut fallbacks = 0u64;
        stats.time("draw", || {
            for (poly, setup) in scene.polygons.iter().zip(&setups) {
                let tie32 = setup.tie as u32 as u64;
                walk(poly, &lattice, |span| {
                    let row = span.row as usize * w as usize;
                    for i in span.start..span.end {
                        let k = row + i as usize;
                        if rank.is_tagged(k) {
                            continue;
                        }
                        let x = lattice.x(i);
                        let key =
                            u64::from(ordered_bits(poly.depth.at(x, span.y) as f32)) << 32 | tie32;
                        if key < depth[k] {
                            depth[k] = key;
                            color[k] = poly.color.at(x, span.y);
                        }
                    }
                });
                tiler.rows(r, &setup.points, w, h, |row| {
                    for i in row.span.clone() {
                        let k = row.y as usize * w as usize + i as usize;
                        let Some(rec) = rank.record(k) else { continue };
                        let c = pixel_centre(i, row.y);
                        if store.is_hidden(rec, setup.depth_range(poly, c).0) {
                            culls += 1;
                            continue;
                        }
                        let interior = row.interior.contains(&i);
                        let f = if interior {
                            1.0
                        } else {
                            coverage.eval_edges(row.edges(), c)
                        };
                        if f == 0.0 {
                            continue;
                        }
                        if interior {
                            mask.copy_from_slice(&full_mask);
                        } else {
                            masks.mask_edges_into(row.edges(), c, &mut mask);
                        }
                        fragments += 1;
                        let geometry = geometric.then(|| {
                            let depth = setup.depth_plane(poly, c);
                            if interior {
                                FragmentGeometry::full(depth)
                            } else {
                                FragmentGeometry::new(&setup.points, &setup.planes, depth, c, r)
                            }
                        });
                        store.insert(
                            rec,
                            Fragment {
                                depth: poly.depth.at(c.x, c.y) as f32,
                                dz_dx: setup.dz.0 as f32,
                                dz_dy: setup.dz.1 as f32,
                                tie: setup.tie,
                                color: poly.color.at(c.x, c.y),
                                coverage: f as f32,
                                full: interior,
                                surface: poly.surface,
                                polygon: poly.id,
                            },
                            &mask,
                            geometry.as_ref(),
                        );
                    }
                });
            }
        });

        // Resolve.
        let image = stats.time("resolve", || {
            let mut image = LinearImage {
                width: w,
                height: h,
                pixels: color,
            };
            let mut scratch = Scratch::default();
            let mut geometry_scratch = GeometryScratch::default();
            let per_sample = self.depth == DepthMode::Plane;
            for (rec, k) in rank.pixels().enumerate() {
                let (frags, frag_masks) = store.fragments(rec as u32);
                let tail = store.tail(rec as u32);
                if geometric {
                    let c = pixel_centre((k % w as usize) as u32, (k / w as usize) as u32);
                    match geometry::resolve(
                        frags,
                        store.geometry(rec as u32),
                        frag_masks,
                        tail,
                        &masks,
                        filter,
                        c,
                        self.budget as usize,
                        scene.background,
                        &mut geometry_scratch,
                    ) {
                        Ok(colour) => {
                            image.pixels[k] = colour;
                            continue;
                        }
                        Err(_) => fallbacks += 1,
                    }
                }
                image.pixels[k] = resolve::resolve(
                    frags,
                    frag_masks,
                    tail,
                    &masks,
                    per_sample,
                    scene.background,
                    &mut scratch,
                );
            }
            image
        });

        stats.fragments = fragments;
        stats.tail_folds = store.tail_folds;
        stats.culls = culls;
        stats.overflows = store.overflows();
        stats.resolve_fallbacks = fallbacks;
        stats.samples = (pixels as u64).saturating_sub(stats.tagged_pixels);
        stats.set_bytes(
            std::mem::size_of_val(depth.as_slice())
                + image.bytes()
                + tags.bytes()
                + rank.bytes()
                + store.bytes()
                + adjacency_bytes,
            pixels,
        );
        Rendered { image, stats }
    }
}

#[inline]
fn pixel_centre(i: u32, j: u32) -> DVec2 {
    DVec2::new(i as f64 + 0.5, j as f64 + 0.5)
}
