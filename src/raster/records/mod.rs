//! The coverage-record z-buffer (`--method records`, DESIGN §6–7): a plain z-buffer for
//! untagged pixels plus sparse coverage records at tagged ones — the fix for the case the paper
//! warns about, "where a surface appears behind a previously rendered edge, the intensity of
//! the edge and the extent of its contribution to the sample must be recorded".
//!
//! Phases (each timed in [`RenderStats`]):
//! 1. **tag+samples** — the adjacent-polygon list and edge/pixel tags (`geometry::tagging`),
//!    and at the same time (the two are independent) Crow's conventional tiler into the
//!    z-buffer at every pixel centre, whose image is filled in this phase too (its page faults
//!    overlap the tagging); each band's depths live in scratch rows while it is drawn, and
//!    only its samples' polygons are kept (the bands read them to settle records); the
//!    resolve overwrites the tagged pixels. Then per band the polygons whose footprint meets
//!    one of its tagged pixels ([`rank`]).
//! 2. **setup** — once per polygon that reaches a tagged pixel, what its fragments share
//!    ([`setup`]).
//! 3. **bands** — band by band in parallel, each band's whole pipeline in one task: one walk
//!    per polygon, candidates, slots by prefix sums, `F`, and the resolve by masks or
//!    geometry with the tail behind ([`band`]). The CPU time of each of its stages (walk,
//!    select, draw, resolve), summed over the bands, is in [`RenderStats::stages`].
//!
//! Modules: [`options`] (the knobs), [`setup`] (per-polygon data), [`rank`] (tagged pixels
//! and the polygons that reach them), [`band`] (one band start to finish), [`fragment`] (what
//! a record keeps), [`store`] (`K` slots and tails for a band in bounded mode), [`tail`] (the
//! per-sample visibility block beyond `K`), [`resolve`] (by masks), [`geometry`] (by exact
//! clipping).
//!
//! The image does not depend on the order of the input polygons: ties are broken by keys
//! derived from each polygon's own data, a record keeps the `K` nearest of its visible
//! fragments and folds the others into its tail with order-independent operations.
//!
//! **Memory** is bounded by the pixels and `K`, plus the polygons: the image, the z-buffer's
//! sampled polygon (4 bytes a pixel) and the tags, the setups (40 bytes a polygon and 16 a
//! vertex) and the tagging's per-polygon data, and for each thread one band in flight
//! ([`band`]: for its `n` records at most `32 (K·n + 2¹⁶) + 12 n` bytes, or in bounded mode
//! `16 K·n + 12 n` and 2,344 bytes per overflowing record), plus each thread's per-record
//! scratch. [`RenderStats::bytes_bound`] is that bound for the render at hand.

pub mod band;
pub mod fragment;
pub mod geometry;
pub mod options;
pub mod rank;
pub mod resolve;
pub mod setup;
pub mod store;
pub mod tail;

use rayon::prelude::*;

pub use self::options::{DepthMode, RecordsOptions, RecordsOptionsError, ResolveMode};

use self::band::{BandScratch, CandidateBudget, Counters, Shared};
use self::rank::{PixelRank, TaggedBlocks, footprint_polygons};
use self::setup::Setups;
use super::bands::{
    BAND_ROWS, DepthKey, PlaneShader, ZBand, band_range, band_scratch_bytes, bin_by_band_with,
};
use super::edges::SampleLattice;
use super::{Phase, RenderStats, Rendered, Renderer};
use crate::coverage::tiler::dilated_pixels;
use crate::coverage::{CoverageMode, MaskCoverage};
use crate::filter::Filter;
use crate::geometry::ScreenScene;
use crate::geometry::adjacency::Adjacency;
use crate::geometry::tagging::{PolygonShapes, Tags};
use crate::imaging::LinearImage;
use crate::texture::surface::Lookup;

/// The mask sub-samples as the resolve sees them.
impl resolve::SampleWeights for MaskCoverage {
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
    /// [`Renderer::render`] with bands of `band_rows` pixel rows (at least 1): the z-buffer
    /// pass and the records run band by band in parallel. The image and the counters do not
    /// depend on `band_rows` or on the thread count; `bytes` does, a little (one band in
    /// flight per thread, the bands' lists of polygons). Options out of range are rendered
    /// with their nearest valid value and a note ([`RecordsOptions::validate`] refuses them).
    pub(crate) fn render_banded(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        band_rows: u32,
    ) -> Rendered {
        self.render_within(
            scene,
            filter,
            band_rows,
            CandidateBudget::new(self.k.max(1)),
        )
    }

    /// [`Self::render_banded`] with bands holding at most `budget` candidates before they
    /// turn to bounded mode.
    fn render_within(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        band_rows: u32,
        budget: CandidateBudget,
    ) -> Rendered {
        let band_rows = band_rows.max(1);
        let mut stats = RenderStats::named(self.label());
        let (options, problem) = self.runnable();
        if let Some(problem) = problem {
            stats
                .notes
                .push(format!("{problem}: rendered with the nearest valid value"));
        }
        let (coverage, masks, tail_masks) = match options.evaluators(filter) {
            Ok(e) => e,
            Err(e) => {
                // Not reached: `runnable` options build.
                stats.notes.push(format!("records: {e}"));
                let image = LinearImage::filled(scene.width, scene.height, scene.background);
                return Rendered { image, stats };
            }
        };
        let r = filter.radius();
        let lookup = Lookup::for_filter(filter);
        let (w, h) = (scene.width, scene.height);
        let pixels = scene.pixel_count();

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
                        let (tags, tagging_bytes) = if options.tagging {
                            // The adjacency is serial; the shapes, which do not need it, are
                            // gathered at the same time.
                            let (adjacency, shapes) = rayon::join(
                                || Adjacency::of(scene),
                                || PolygonShapes::gather(scene, &options.tags),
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

        let setups = stats.time("setup", || {
            Setups::new(
                scene,
                footprints.iter().map(Vec::as_slice),
                options.depth,
                r,
                lookup,
            )
            .with_shading((options.coverage == CoverageMode::Exact).then_some(filter))
        });

        let full_mask = masks.full_mask();
        let full_tail_mask = tail_masks.full_mask();
        let shared = Shared {
            scene,
            samples: &sampled,
            rank: &rank,
            setups: &setups,
            coverage: &coverage,
            masks: &masks,
            full_mask: &full_mask,
            tail_masks: &tail_masks,
            full_tail_mask: &full_tail_mask,
            options: &options,
            filter,
            background: scene.background,
            budget,
        };
        let bands: Vec<Counters> = stats.time("bands", || {
            image
                .pixels
                .par_chunks_mut(chunk)
                .zip(footprints.par_iter())
                .enumerate()
                .map_init(BandScratch::default, |scratch, (b, (color, footprint))| {
                    scratch.render(&shared, band_range(b, band_rows, h), footprint, color)
                })
                .collect()
        });

        let mut times = [std::time::Duration::ZERO; 4];
        for band in &bands {
            stats.fragments += band.fragments;
            stats.culls += band.culls;
            stats.settled += band.settled;
            stats.resolve_fallbacks += band.fallbacks;
            stats.tail_folds += band.tail_folds;
            stats.overflows += band.overflows;
            stats.bounded_bands += band.bounded;
            for (t, s) in times.iter_mut().zip(band.times) {
                *t += s;
            }
        }
        stats.stages = ["walk", "select", "draw", "resolve"]
            .into_iter()
            .zip(times)
            .map(|(name, time)| Phase { name, time })
            .collect();
        stats.samples = (pixels as u64).saturating_sub(stats.tagged_pixels);
        let in_flight = rayon::current_num_threads().min(bands.len()).max(1);
        let band_bytes = bands.iter().map(|b| b.bytes).max().unwrap_or(0);
        stats.record_bytes = (in_flight * band_bytes) as u64;
        let fixed = std::mem::size_of_val(sampled.as_slice())
            + band_scratch_bytes::<DepthKey>(pixels, chunk)
            + image.bytes()
            + tags.bytes()
            + rank.bytes()
            + footprints
                .iter()
                .map(|f| std::mem::size_of_val(f.as_slice()))
                .sum::<usize>()
            + setups.bytes()
            + tagging_bytes;
        stats.set_bytes(fixed + in_flight * band_bytes, pixels);
        let most_records = (0..bands.len())
            .map(|b| {
                let rows = band_range(b, band_rows, h);
                let (a, z) = (
                    rows.start as usize * w as usize,
                    rows.end as usize * w as usize,
                );
                (rank.before(z) - rank.before(a)) as usize
            })
            .max()
            .unwrap_or(0);
        stats.bytes_bound = (fixed
            + in_flight
                * (band::band_bound(most_records, options.k, tail_masks.bits())
                    + bands.iter().map(|b| b.scratch_bytes).max().unwrap_or(0)))
            as u64;
        Rendered { image, stats }
    }
}

/// A pixel of the z-buffer's samples that no polygon covers.
const NOT_SAMPLED: u32 = u32::MAX;

#[cfg(test)]
mod tests {
    use super::*;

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

    /// Bounded mode (every band, with no candidate budget) keeps the fragments and tails of
    /// the candidate lists: the same image and counters, bit for bit, on every built-in scene
    /// (the benchmark ones small), for every filter and several specs.
    #[test]
    fn bounded_bands_equal_the_candidate_lists() {
        let specs = [
            "records",
            "records/resolve=masks",
            "records/k=2",
            "records/k=1/depth=center/resolve=masks",
            "records/settle=off/mask=16",
        ];
        let none = CandidateBudget {
            per_record: 0,
            slack: 0,
        };
        let mut bounded = 0;
        for pattern in crate::scene::patterns::all() {
            let s = crate::geometry::project(&(pattern.build)(40, 40, 1.0), 40, 40);
            for f in Filter::ALL {
                for spec in specs {
                    let Ok(crate::raster::Method::Records(o)) = spec.parse() else {
                        panic!("{spec}")
                    };
                    let (a, b) = (o.render(&s, f), o.render_within(&s, f, 16, none));
                    let what = format!("{} {spec} {f}", pattern.name);
                    assert!(a.image.pixels == b.image.pixels, "{what}: images differ");
                    let counters = |r: &Rendered| {
                        let s = &r.stats;
                        [s.fragments, s.culls, s.settled, s.tail_folds, s.overflows]
                    };
                    assert_eq!(counters(&a), counters(&b), "{what}");
                    assert_eq!(a.stats.bounded_bands, 0, "{what}");
                    bounded += b.stats.bounded_bands;
                }
            }
        }
        assert!(bounded > 0);
    }
}
