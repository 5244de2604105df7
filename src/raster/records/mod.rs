//! The coverage-record z-buffer (`--method records`, DESIGN §6–7): a plain z-buffer for
//! untagged pixels plus sparse coverage records at tagged ones — the fix for the case the paper
//! warns about, "where a surface appears behind a previously rendered edge, the intensity of
//! the edge and the extent of its contribution to the sample must be recorded".
//!
//! Phases (each timed in [`RenderStats`]; every phase after the first runs band by band in
//! parallel):
//! 1. **tag+samples** — the adjacent-polygon list and edge/pixel tags (`geometry::tagging`),
//!    and at the same time (the two are independent) Crow's conventional tiler into the
//!    z-buffer at every pixel centre, whose image is filled in this phase too (its page faults
//!    overlap the tagging); each band's depths live in scratch rows while it is drawn, and
//!    only its samples' polygons are kept (the count pass reads them); the resolve overwrites
//!    the tagged pixels;
//! 2. **cull** — for every tagged pixel, the least far depth of a polygon that covers its whole
//!    footprint (the interior run of Crow's filtering tiler);
//! 3. **count** — visible candidate fragments per record, so that every record gets exactly
//!    `min(count, K)` slots: memory follows the scene; and per polygon the bounding window of
//!    its visible candidates, the only part the draw walks. A record whose one visible
//!    candidate covers its whole footprint and is the z-buffer's sample there (an edge hidden
//!    behind a nearer surface) is *settled*: it keeps the z-buffer's colour, which is what its
//!    resolve would give, and gets no slot ([`RecordsOptions::settle`]);
//! 4. **draw** — the filtering tiler (Fig. 12) over each polygon whose footprint meets a tagged
//!    pixel: every tagged pixel it reaches and does not cull gets a [`Fragment`] (depth,
//!    colour, `F`; masks and regions are recomputed from the polygon when needed, see
//!    [`store`]);
//! 5. **resolve** — per record not settled, front to back: by sub-sample masks
//!    ([`resolve`]) or, with [`ResolveMode::Geometry`], exactly by clipping the fragments'
//!    kept edges against each other ([`geometry`]), with the mask resolve as the bounded
//!    fallback.
//!
//! The image does not depend on the order of the input polygons: ties are broken by keys
//! derived from each polygon's own data, and the store's state is a function of the set of
//! fragments (see [`store`]).

pub mod fragment;
pub mod geometry;
pub mod resolve;
pub mod store;

use std::fmt;
use std::ops::Range;

use glam::DVec2;
use rayon::prelude::*;

use self::fragment::{Fragment, OrderKey};
use self::geometry::{FragmentGeometry, GeometryScratch, edge_planes};
use self::resolve::{SampleWeights, Scratch};
use self::store::{PixelRank, RecordId, RecordStore};
use super::bands::{
    BAND_ROWS, Chunked, DepthKey, PlaneShader, ZBand, band_range, band_scratch_bytes,
    bin_by_band_with,
};
use super::edges::SampleLattice;
use super::ties::tie_key;
use super::{RenderStats, Rendered, Renderer};
use crate::coverage::tiler::{FilterTiler, RowCache, dilated_pixels};
use crate::coverage::{Coverage, CoverageMode, MaskCoverage};
use crate::filter::Filter;
use crate::geometry::adjacency::Adjacency;
use crate::geometry::clip::HalfPlane;
use crate::geometry::tagging::{PolygonShapes, TagOptions, Tags};
use crate::geometry::{Plane, ScreenPolygon, ScreenScene};
use crate::imaging::LinearImage;
use crate::texture::surface::Lookup;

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
    /// Settle records whose one visible surface covers the whole footprint and is the
    /// z-buffer's sample there: they keep the z-buffer's colour, which is what their resolve
    /// gives, and store nothing. Default true; `false` resolves every record (the plain
    /// twin, equal bit for bit, `tests/records.rs`).
    pub settle: bool,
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
        settle: true,
        resolve: ResolveMode::Geometry,
        budget: geometry::DEFAULT_PIECE_BUDGET,
    };
}

impl Default for RecordsOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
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

    /// Bytes held.
    fn bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + std::mem::size_of_val(self.points.as_slice())
            + std::mem::size_of_val(self.planes.as_slice())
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

    /// Nearest and farthest depth of the polygon's plane over a footprint whose centre has
    /// depth `z`, as the store compares them (`f32`).
    #[inline]
    fn depth_range(&self, z: f64) -> (f32, f32) {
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
            "records k={} mask={} depth={} coverage={} tagging={} settle={} resolve={}",
            self.k,
            self.mask_bits,
            self.depth,
            self.coverage,
            if self.tagging { "on" } else { "off" },
            if self.settle { "on" } else { "off" },
            self.resolve
        )
    }

    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered {
        self.render_banded(scene, filter, BAND_ROWS)
    }
}

impl RecordsOptions {
    /// [`Renderer::render`] with bands of `band_rows` pixel rows (at least 1): every phase
    /// after tagging runs band by band in parallel. The image and the counters do not depend
    /// on `band_rows` or on the thread count; `bytes` does, a little, by the bands' lists of
    /// polygons that reach tagged pixels.
    pub(crate) fn render_banded(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        band_rows: u32,
    ) -> Rendered {
        let band_rows = band_rows.max(1);
        let mut stats = RenderStats::named(self.label());
        let coverage = Coverage::new(filter, self.coverage).expect("validated coverage mode");
        let masks = MaskCoverage::new(filter, self.mask_bits).expect("validated mask bits");
        let r = filter.radius();
        let lookup = Lookup::for_filter(filter);
        let (w, h) = (scene.width, scene.height);
        let pixels = scene.pixel_count();
        let geometric = self.resolve == ResolveMode::Geometry;

        // Tag and, at the same time, the z-buffer pass: Crow's conventional tiler at every
        // pixel centre. The two are independent — the z-buffer does not read the tags, and the
        // resolve overwrites every tagged pixel — so they run concurrently.
        let chunk = (band_rows as usize * w as usize).max(1);
        let ((tags, tagging_bytes, rank, footprints), (mut image, sampled)) =
            stats.time("tag+samples", || {
                let (bins, rects) = bin_by_band_with(scene, band_rows, r + 1.0, |lo, hi| {
                    [
                        dilated_pixels(lo.x, hi.x, r, w),
                        dilated_pixels(lo.y, hi.y, r, h),
                    ]
                });
                rayon::join(
                    || {
                        let (tags, tagging_bytes) = if self.tagging {
                            // The adjacency is serial; the shapes, which do not need it, are
                            // gathered at the same time.
                            let (adjacency, shapes) = rayon::join(
                                || Adjacency::of(scene),
                                || PolygonShapes::gather(scene, &self.tags),
                            );
                            (
                                Tags::from_shapes(scene, &adjacency, &shapes, r),
                                adjacency.bytes() + shapes.bytes(),
                            )
                        } else {
                            (Tags::everything(scene), 0)
                        };
                        let rank = PixelRank::new(&tags.pixels);
                        // Which polygons of each band reach its tagged pixels.
                        let blocks = TaggedBlocks::new(&rank, w, h);
                        let footprints: Vec<Vec<u32>> = bins
                            .par_iter()
                            .enumerate()
                            .map(|(b, polygons)| {
                                footprint_polygons(
                                    scene,
                                    &rank,
                                    &blocks,
                                    &rects,
                                    band_range(b, band_rows, h),
                                    polygons,
                                )
                            })
                            .collect();
                        (tags, tagging_bytes, rank, footprints)
                    },
                    || {
                        // The buffers' first touch (their page faults) overlaps the tagging too.
                        // The depths are needed only while a band is drawn, so each band is
                        // drawn into scratch rows and keeps only its samples' polygons: a
                        // fresh page costs more than the writes to it.
                        let lattice = SampleLattice::pixel_centres(w, h);
                        let mut sampled = vec![0u32; pixels];
                        let mut image = LinearImage::filled(w, h, scene.background);
                        image
                            .pixels
                            .par_chunks_mut(chunk)
                            .zip(sampled.par_chunks_mut(chunk))
                            .zip(bins.par_iter())
                            .enumerate()
                            .for_each_init(
                                Vec::new,
                                |scratch, (b, ((color, sampled), polygons))| {
                                    let rows = band_range(b, band_rows, h);
                                    let mut zbuffer =
                                        ZBand::new(&scene.polygons, scratch, color.len());
                                    zbuffer.draw_centres::<PlaneShader>(
                                        &lattice, rows, polygons, color, lookup,
                                    );
                                    for (id, key) in sampled.iter_mut().zip(zbuffer.keys()) {
                                        *id = key.polygon().unwrap_or(NOT_SAMPLED);
                                    }
                                },
                            );
                        (image, sampled)
                    },
                )
            });
        stats.tagged_pixels = rank.count() as u64;
        let full_mask = masks.full_mask();

        // Cull: the setups of the polygons that reach tagged pixels (each once, in polygon
        // order), then per tagged pixel the least far depth of a polygon covering its whole
        // footprint.
        let (mut bands, setups, setup_of) = stats.time("cull", || {
            let mut bands: Vec<Band> = footprints
                .into_iter()
                .enumerate()
                .map(|(b, footprint)| {
                    let rows = band_range(b, band_rows, h);
                    Band::new(scene, &rank, rows, footprint, masks.words())
                })
                .collect();
            let mut setup_of = vec![NO_SETUP; scene.polygons.len()];
            let mut needed = Vec::new();
            for band in &bands {
                for &k in &band.footprint {
                    if setup_of[k as usize] == NO_SETUP {
                        setup_of[k as usize] = 0; // seen; numbered below
                        needed.push(k);
                    }
                }
            }
            needed.sort_unstable();
            for (n, &k) in needed.iter().enumerate() {
                setup_of[k as usize] = n as u32;
            }
            let setups: Vec<PolygonSetup> = needed
                .par_iter()
                .map(|&k| PolygonSetup::new(&scene.polygons[k as usize], self.depth, r, geometric))
                .collect();
            let shared = Shared::new(
                scene, &sampled, &rank, &setups, &setup_of, &masks, &full_mask,
            );
            bands.par_iter_mut().for_each(|band| band.cull(&shared));
            (bands, setups, setup_of)
        });
        let shared = Shared::new(
            scene, &sampled, &rank, &setups, &setup_of, &masks, &full_mask,
        );

        // Count: visible candidates per record, then exactly that many slots (at most K).
        stats.time("count", || {
            bands
                .par_iter_mut()
                .for_each(|band| band.count(&shared, self.k, self.settle));
        });

        // Draw: fragments at the tagged pixels.
        stats.time("draw", || {
            bands
                .par_iter_mut()
                .for_each(|band| band.draw_fragments(&shared, &coverage));
        });

        // Resolve.
        stats.time("resolve", || {
            let resolve = Resolve {
                options: self,
                filter,
                background: scene.background,
            };
            bands
                .par_iter_mut()
                .zip(image.pixels.par_chunks_mut(chunk))
                .for_each(|(band, color)| band.resolve(&shared, &resolve, color));
        });

        for band in &bands {
            stats.fragments += band.fragments;
            stats.culls += band.culls;
            stats.settled += band.settled;
            stats.resolve_fallbacks += band.fallbacks;
            stats.tail_folds += band.store.tail_folds;
            stats.overflows += band.store.overflows();
        }
        stats.samples = (pixels as u64).saturating_sub(stats.tagged_pixels);
        stats.record_bytes = bands.iter().map(|b| b.store.bytes() as u64).sum();
        stats.set_bytes(
            std::mem::size_of_val(sampled.as_slice())
                + band_scratch_bytes::<DepthKey>(pixels, chunk)
                + image.bytes()
                + tags.bytes()
                + rank.bytes()
                + bands.iter().map(Band::bytes).sum::<usize>()
                + setups.iter().map(PolygonSetup::bytes).sum::<usize>()
                + std::mem::size_of_val(setup_of.as_slice())
                + tagging_bytes,
            pixels,
        );
        Rendered { image, stats }
    }
}

/// A pixel of the z-buffer's samples that no polygon covers.
const NOT_SAMPLED: u32 = u32::MAX;

/// `setup_of` of a polygon without a setup (its footprint meets no tagged pixel).
const NO_SETUP: u32 = u32::MAX;

/// What every band reads: the scene, the tags and the setups of the polygons that reach
/// tagged pixels.
struct Shared<'a> {
    scene: &'a ScreenScene,
    /// The z-buffer's samples: per pixel, the index of the polygon sampled there
    /// ([`NOT_SAMPLED`]: none; [`ZBand::draw_centres`]).
    samples: &'a [u32],
    rank: &'a PixelRank,
    setups: &'a [PolygonSetup],
    setup_of: &'a [u32],
    masks: &'a MaskCoverage,
    full_mask: &'a [u64],
    r: f64,
}

impl<'a> Shared<'a> {
    /// The footprint radius is the masks' (the filter's).
    fn new(
        scene: &'a ScreenScene,
        samples: &'a [u32],
        rank: &'a PixelRank,
        setups: &'a [PolygonSetup],
        setup_of: &'a [u32],
        masks: &'a MaskCoverage,
        full_mask: &'a [u64],
    ) -> Self {
        Self {
            scene,
            samples,
            rank,
            setups,
            setup_of,
            masks,
            full_mask,
            r: masks.radius(),
        }
    }

    /// Calls `visit(column, record)` for the tagged pixels of `columns` in row `y`, left to
    /// right ([`PixelRank::for_each_in`]).
    #[inline]
    fn for_each_tagged(&self, y: u32, columns: Range<u32>, mut visit: impl FnMut(u32, RecordId)) {
        let base = y as usize * self.scene.width as usize;
        let pixels = base + columns.start as usize..base + columns.end as usize;
        self.rank
            .for_each_in(pixels, |index, rec| visit((index - base) as u32, rec));
    }

    #[inline]
    fn setup(&self, polygon: u32) -> &PolygonSetup {
        &self.setups[self.setup_of[polygon as usize] as usize]
    }

    /// The sub-sample mask of `frag` at the pixel centred on `c` — what the filtering tiler's
    /// row edges give there, recomputed from the whole polygon (the edges outside the row's
    /// band set no limit on its sub-sample rows).
    fn mask_of(&self, frag: &Fragment, c: DVec2, out: &mut [u64]) {
        if frag.full {
            out.copy_from_slice(self.full_mask);
        } else {
            self.masks
                .mask_into(&self.setup(frag.polygon).points, c, out);
        }
    }

    /// The geometric region of `frag` at the pixel centred on `c`, into `out`.
    #[inline]
    fn geometry_into(&self, frag: &Fragment, c: DVec2, out: &mut FragmentGeometry) {
        let poly = &self.scene.polygons[frag.polygon as usize];
        let setup = self.setup(frag.polygon);
        let depth = setup.depth_plane(poly, c);
        if frag.full {
            out.set_full(depth);
        } else {
            out.set(&setup.points, &setup.planes, depth, c, self.r);
        }
    }

    /// The masks of `frags` at `c` into `out`, one block of mask words each.
    fn masks_of(&self, frags: &[Fragment], c: DVec2, out: &mut Vec<u64>) {
        let words = self.masks.words();
        out.clear();
        out.resize(frags.len() * words, 0);
        for (f, m) in frags.iter().zip(out.chunks_exact_mut(words)) {
            self.mask_of(f, c, m);
        }
    }
}

/// The per-render constants of the resolve.
struct Resolve<'a> {
    options: &'a RecordsOptions,
    filter: Filter,
    background: crate::scene::Rgb,
}

/// One band of pixel rows ([`BAND_ROWS`] by default): its polygons, its records and its
/// counters. Bands
/// share nothing they write, and a pixel's result depends only on the polygons that reach
/// it (taken in scene order), so the image does not depend on the band split or the thread
/// count.
struct Band {
    rows: Range<u32>,
    /// Record id of the band's first tagged pixel.
    first: RecordId,
    /// Pixel indices of the band.
    pixels: Range<usize>,
    /// Of those, the ones whose footprint bounds meet a tagged pixel of the band.
    footprint: Vec<u32>,
    /// Per polygon of `footprint`, the rows and columns of its visible candidates (count
    /// pass): the draw pass walks only these.
    visible: Vec<Window>,
    store: RecordStore,
    tiler: FilterTiler,
    /// The tiler's rows of the polygons of `footprint` in the band, walked by the cull pass
    /// and walked again by the count and draw passes.
    footprint_rows: RowCache,
    fragments: u64,
    culls: u64,
    settled: u64,
    fallbacks: u64,
}

impl Band {
    /// The band `rows` with the polygons `footprint` ([`footprint_polygons`]).
    fn new(
        scene: &ScreenScene,
        rank: &PixelRank,
        rows: Range<u32>,
        footprint: Vec<u32>,
        mask_words: usize,
    ) -> Self {
        let w = scene.width as usize;
        let pixels = rows.start as usize * w..rows.end as usize * w;
        let first = rank.before(pixels.start);
        let records = (rank.before(pixels.end) - first) as usize;
        Self {
            rows,
            first,
            pixels,
            footprint,
            visible: Vec::new(),
            store: RecordStore::new(records, mask_words),
            tiler: FilterTiler::new(),
            footprint_rows: RowCache::default(),
            fragments: 0,
            culls: 0,
            settled: 0,
            fallbacks: 0,
        }
    }

    /// Cull pass: polygons covering whole footprints of the band's tagged pixels; keeps the
    /// polygons' rows for the count and draw passes.
    fn cull(&mut self, shared: &Shared<'_>) {
        let w = shared.scene.width;
        for &k in &self.footprint {
            let poly = &shared.scene.polygons[k as usize];
            let setup = shared.setup(k);
            let (store, first) = (&mut self.store, self.first);
            self.footprint_rows.push(
                &mut self.tiler,
                shared.r,
                &setup.points,
                w,
                self.rows.clone(),
                |row| {
                    let row_depth = poly.depth.along_row(row.y as f64 + 0.5);
                    shared.for_each_tagged(row.y, row.interior.clone(), |i, rec| {
                        store.offer_cull(
                            rec - first,
                            setup.depth_range(row_depth.at(i as f64 + 0.5)).1,
                        );
                    });
                },
            );
        }
        self.footprint_rows.shrink_to_fit();
    }

    /// Count pass: visible candidates per record, then the slots; the culled candidates, and
    /// per polygon the [`Window`] of its visible ones. With `settle`, a record whose one
    /// visible candidate covers its whole footprint and is the z-buffer's sample there is
    /// settled ([`RecordStore::settle`]): the z-buffer's colour is already its resolved
    /// colour.
    fn count(&mut self, shared: &Shared<'_>, k: usize, settle: bool) {
        // The top bit: a visible candidate is the z-buffer's whole-footprint sample.
        const SAMPLED: u32 = 1 << 31;
        let mut counts = vec![0u32; self.store.records()];
        self.visible.clear();
        let w = shared.scene.width as usize;
        for (slot, &p) in self.footprint.iter().enumerate() {
            let poly = &shared.scene.polygons[p as usize];
            let setup = shared.setup(p);
            let (store, first, culls) = (&self.store, self.first, &mut self.culls);
            let mut window = Window::EMPTY;
            self.footprint_rows.rows(slot, self.rows.clone(), |row| {
                let row_depth = poly.depth.along_row(row.y as f64 + 0.5);
                let samples = &shared.samples[row.y as usize * w..][..w];
                shared.for_each_tagged(row.y, row.span.clone(), |i, rec| {
                    if store.is_hidden(
                        rec - first,
                        setup.depth_range(row_depth.at(i as f64 + 0.5)).0,
                    ) {
                        *culls += 1;
                    } else {
                        let c = &mut counts[(rec - first) as usize];
                        *c += 1;
                        if row.interior.contains(&i) && samples[i as usize] == p {
                            *c |= SAMPLED;
                        }
                        window.include(i, row.y);
                    }
                });
            });
            self.visible.push(window);
        }
        for (rec, c) in counts.iter_mut().enumerate() {
            if settle && *c == SAMPLED | 1 {
                self.store.settle(rec as RecordId);
                self.settled += 1;
                *c = 0;
            } else {
                *c &= !SAMPLED;
            }
        }
        self.store.allocate(&counts, k);
    }

    /// The filtering tiler (Fig. 12) at the band's tagged pixels: one fragment per visible
    /// polygon and pixel. Only each polygon's [`Window`] is walked: outside it every pixel
    /// of the span is untagged or hidden.
    fn draw_fragments(&mut self, shared: &Shared<'_>, coverage: &Coverage) {
        let lookup = Lookup::for_filter(coverage.filter());
        for (slot, (&p, window)) in self.footprint.iter().zip(&self.visible).enumerate() {
            if window.rows.is_empty() {
                continue;
            }
            let poly = &shared.scene.polygons[p as usize];
            let setup = shared.setup(p);
            let (store, first) = (&mut self.store, self.first);
            let fragments = &mut self.fragments;
            self.footprint_rows.rows(slot, window.rows.clone(), |row| {
                let columns =
                    row.span.start.max(window.columns.start)..row.span.end.min(window.columns.end);
                let cy = row.y as f64 + 0.5;
                let row_depth = poly.depth.along_row(cy);
                shared.for_each_tagged(row.y, columns, |i, rec| {
                    let rec = rec - first;
                    let x = i as f64 + 0.5;
                    let z = row_depth.at(x);
                    if store.is_hidden(rec, setup.depth_range(z).0) {
                        return;
                    }
                    let c = DVec2::new(x, cy);
                    let interior = row.interior.contains(&i);
                    let f = if interior {
                        1.0
                    } else {
                        coverage.eval_edges(row.edge_blocks(), c)
                    };
                    if f == 0.0 {
                        return;
                    }
                    *fragments += 1;
                    let depth = z as f32;
                    store.insert(
                        rec,
                        OrderKey::new(depth, setup.tie),
                        || Fragment {
                            depth,
                            dz_dx: setup.dz.0 as f32,
                            dz_dy: setup.dz.1 as f32,
                            tie: setup.tie,
                            color: poly.color_at(c.x, c.y, lookup),
                            coverage: f as f32,
                            full: interior,
                            surface: poly.surface,
                            polygon: poly.id,
                        },
                        |frag, mask| shared.mask_of(frag, c, mask),
                    );
                });
            });
        }
    }

    /// Resolves the band's records into `color`, the band's rows of the image.
    fn resolve(
        &mut self,
        shared: &Shared<'_>,
        resolve: &Resolve<'_>,
        color: &mut [crate::scene::Rgb],
    ) {
        let options = resolve.options;
        let w = shared.scene.width as usize;
        let mut scratch = Scratch::default();
        let mut geometry_scratch = GeometryScratch::default();
        let mut regions = Vec::new();
        let mut frag_masks = Vec::new();
        let per_sample = options.depth == DepthMode::Plane;
        for (rec, k) in shared.rank.pixels_in(self.pixels.clone()).enumerate() {
            let rec = rec as RecordId;
            if self.store.is_settled(rec) {
                continue; // the z-buffer's colour stands
            }
            let frags = self.store.fragments(rec);
            let tail = self.store.tail(rec);
            let c = pixel_centre((k % w) as u32, (k / w) as u32);
            let local = k - self.pixels.start;
            let mut have_masks = false;
            if options.resolve == ResolveMode::Geometry {
                // Written in place: returned, each region went through the stack.
                regions.resize(frags.len(), FragmentGeometry::default());
                for (g, f) in regions.iter_mut().zip(frags) {
                    shared.geometry_into(f, c, g);
                }
                if tail.is_some() {
                    shared.masks_of(frags, c, &mut frag_masks);
                    have_masks = true;
                } else {
                    frag_masks.clear();
                }
                match geometry::resolve(
                    frags,
                    &regions,
                    &frag_masks,
                    tail,
                    shared.masks,
                    resolve.filter,
                    c,
                    options.budget as usize,
                    options.coverage == CoverageMode::Exact,
                    resolve.background,
                    &mut geometry_scratch,
                ) {
                    Ok(colour) => {
                        color[local] = colour;
                        continue;
                    }
                    Err(_) => self.fallbacks += 1,
                }
            }
            if !have_masks {
                shared.masks_of(frags, c, &mut frag_masks);
            }
            color[local] = resolve::resolve(
                frags,
                &frag_masks,
                tail,
                shared.masks,
                per_sample,
                resolve.background,
                &mut scratch,
            );
        }
    }

    /// Bytes held: the store and the list of polygons filtered here. (The bins of polygons
    /// by band, which the point sampler uses too, are not counted by either.)
    fn bytes(&self) -> usize {
        self.store.bytes()
            + self.footprint_rows.bytes()
            + std::mem::size_of_val(self.footprint.as_slice())
            + std::mem::size_of_val(self.visible.as_slice())
    }
}

/// The bounding rows and columns of a polygon's visible candidates in a band.
#[derive(Clone, Debug)]
struct Window {
    rows: Range<u32>,
    columns: Range<u32>,
}

impl Window {
    const EMPTY: Window = Window {
        rows: 0..0,
        columns: 0..0,
    };

    /// Grows the window to hold pixel `(i, j)`; pixels come row by row, top to bottom.
    #[inline]
    fn include(&mut self, i: u32, j: u32) {
        if self.rows.is_empty() {
            *self = Window {
                rows: j..j + 1,
                columns: i..i + 1,
            };
        } else {
            self.rows.end = j + 1;
            self.columns.start = self.columns.start.min(i);
            self.columns.end = self.columns.end.max(i + 1);
        }
    }
}

/// The `polygons` of the band `rows` whose footprint bounds (`rects`: `[columns, rows]` as
/// [`dilated_pixels`] gives them) meet a tagged pixel of the band (none when the band has no
/// tagged pixel).
fn footprint_polygons(
    scene: &ScreenScene,
    rank: &PixelRank,
    blocks: &TaggedBlocks,
    rects: &Chunked<[Range<u32>; 2]>,
    rows: Range<u32>,
    polygons: &[u32],
) -> Vec<u32> {
    let w = scene.width as usize;
    if rank.before(rows.start as usize * w) == rank.before(rows.end as usize * w) {
        return Vec::new();
    }
    polygons
        .iter()
        .copied()
        .filter(|&k| {
            let [columns, ys] = rects.get(k as usize);
            let ys = ys.start.max(rows.start)..ys.end.min(rows.end);
            blocks.any_in(ys.clone(), columns.clone())
                && rank.any_in(ys, columns.clone(), scene.width)
        })
        .collect()
}

/// Side of the square pixel blocks of [`TaggedBlocks`].
const BLOCK: u32 = 8;

/// Which `BLOCK × BLOCK` pixel blocks hold a tagged pixel: a few bits that reject most
/// polygons of a sparsely tagged image before [`PixelRank::any_in`] reads their rows.
struct TaggedBlocks {
    /// Words per row of blocks.
    stride: usize,
    /// Row-major bits, one row of blocks per `stride` words.
    bits: Vec<u64>,
}

impl TaggedBlocks {
    fn new(rank: &PixelRank, width: u32, height: u32) -> Self {
        let stride = width.div_ceil(BLOCK).div_ceil(64) as usize;
        let w = width as usize;
        let mut bits = vec![0u64; stride * height.div_ceil(BLOCK) as usize];
        bits.par_chunks_mut(stride.max(1))
            .enumerate()
            .for_each(|(by, row)| {
                let y0 = by * BLOCK as usize;
                for y in y0..(y0 + BLOCK as usize).min(height as usize) {
                    let base = y * w;
                    rank.for_each_in(base..base + w, |k, _| {
                        let bx = (k - base) / BLOCK as usize;
                        row[bx / 64] |= 1 << (bx % 64);
                    });
                }
            });
        Self { stride, bits }
    }

    /// Whether a block meeting `columns` of `rows` holds a tagged pixel (a superset of
    /// [`PixelRank::any_in`]).
    fn any_in(&self, rows: Range<u32>, columns: Range<u32>) -> bool {
        if rows.is_empty() || columns.is_empty() {
            return false;
        }
        let (b0, b1) = (columns.start / BLOCK, (columns.end - 1) / BLOCK);
        (rows.start / BLOCK..=(rows.end - 1) / BLOCK).any(|by| {
            let row = &self.bits[by as usize * self.stride..][..self.stride];
            (b0..=b1).any(|bx| row[bx as usize / 64] >> (bx % 64) & 1 == 1)
        })
    }
}

#[inline]
fn pixel_centre(i: u32, j: u32) -> DVec2 {
    DVec2::new(i as f64 + 0.5, j as f64 + 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bitvec::vec::BitVec;

    #[test]
    fn equal_depths_go_to_the_first_in_the_tie_order_in_either_order() {
        use glam::Vec3;
        let squares = [
            (
                crate::geometry::clip::rect(2.25, 2.25, 20.75, 20.75),
                Vec3::X,
            ),
            (
                crate::geometry::clip::rect(8.25, 8.25, 29.75, 29.75),
                Vec3::Y,
            ),
        ];
        let scene_in = |order: [usize; 2]| {
            let mut s = ScreenScene::new(32, 32, Vec3::ZERO);
            for k in order {
                s.push_flat(&squares[k].0, 0.5, squares[k].1).unwrap();
            }
            s
        };
        let (a, b) = (scene_in([0, 1]), scene_in([1, 0]));
        let winner = if crate::raster::ties::tie_order(&a.polygons[0], &a.polygons[1]).is_lt() {
            squares[0].1
        } else {
            squares[1].1
        };
        let (ra, rb) = (
            RecordsOptions::DEFAULT.render(&a, Filter::Box),
            RecordsOptions::DEFAULT.render(&b, Filter::Box),
        );
        assert_eq!(ra.image.pixels, rb.image.pixels);
        // An untagged pixel of the overlap, far from every edge: the z-buffer's choice.
        assert_eq!(ra.image.get(14, 14), winner);
    }

    #[test]
    fn tagged_blocks_answer_for_the_whole_blocks() {
        let (w, h) = (77u32, 45u32);
        let mut rng = crate::rng::SplitMix64(7);
        let mut next = move |n: u32| (rng.next_u64() % u64::from(n)) as u32;
        for density in [1, 20, 400] {
            let mut tags = BitVec::repeat(false, (w * h) as usize);
            for _ in 0..density {
                tags.set((next(w) + next(h) * w) as usize, true);
            }
            let rank = PixelRank::new(&tags);
            let blocks = TaggedBlocks::new(&rank, w, h);
            for _ in 0..2000 {
                let (x0, y0) = (next(w + 1), next(h + 1));
                let (x1, y1) = (x0 + next(w + 1 - x0), y0 + next(h + 1 - y0));
                // Naively: a tagged pixel in some block the rectangle meets.
                let whole = |lo: u32, hi: u32, n: u32| {
                    (lo / BLOCK * BLOCK)..(hi.div_ceil(BLOCK) * BLOCK).min(n)
                };
                let expected = x0 < x1
                    && y0 < y1
                    && whole(y0, y1, h)
                        .any(|j| whole(x0, x1, w).any(|i| tags[(j * w + i) as usize]));
                let got = blocks.any_in(y0..y1, x0..x1);
                assert_eq!(got, expected, "rect {x0}..{x1} × {y0}..{y1}");
                assert!(got || !rank.any_in(y0..y1, x0..x1, w));
            }
        }
    }
}
