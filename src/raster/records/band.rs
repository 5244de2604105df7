//! One band of pixel rows of the records method, start to finish in one task, so that its
//! data (a few MB) stays in cache instead of going through memory in whole-image passes.
//!
//! 1. **walk** — each polygon whose footprint bounds meet a tagged pixel of the band is walked
//!    once by the filtering tiler (Fig. 12) over the band's rows. At each tagged pixel of a
//!    row's span it leaves a *candidate*: the record, the polygon's setup, whether the
//!    footprint lies inside the polygon, the depth at the centre and the nearest depth over
//!    the footprint. A footprint inside the polygon lowers the record's *cull depth* (the least
//!    far depth of a polygon covering the whole footprint), and a candidate already beyond it
//!    is dropped at once.
//! 2. **select** — candidates beyond their record's final cull depth are hidden. The others
//!    are counted per record; a record whose one visible candidate covers the whole footprint
//!    and is the z-buffer's sample there (an edge hidden behind a nearer surface) is *settled*:
//!    it keeps the z-buffer's colour, which is what its resolve would give, and stores nothing
//!    ([`RecordsOptions::settle`]). The others' slots come from prefix sums of the counts, and
//!    the candidates are scattered into them as [`Fragment`]s.
//! 3. **draw** — per record, each fragment's `F` from its polygon's edges (exactly 1 inside),
//!    the fragments with `F = 0` dropped, the rest sorted nearest first.
//! 4. **resolve** — per record, the `K` nearest by masks or geometry ([`super::resolve`],
//!    [`super::geometry`]), the rest folded into the tail ([`super::tail`]) behind them, the
//!    background in what is left; into the band's rows of the image.
//!
//! **Bounded memory.** A band keeps at most `K·n + 2¹⁶` candidates (16 bytes each) for its `n`
//! records, and as many fragments (16 bytes). A deep stack drawn far to near can exceed that;
//! the band then starts again in *bounded mode*: a first walk takes the cull depths from the
//! footprints' interior runs alone, a second inserts each visible fragment straight into `K`
//! slots per record with the tail behind them ([`super::store`]). Both modes keep the same
//! fragments and fold the same tails, so the image does not depend on which one ran.
//!
//! A pixel's result depends only on the polygons that reach it (taken in scene order), so the
//! image does not depend on the band split or the thread count.

use std::ops::Range;
use std::time::{Duration, Instant};

use glam::{DVec2, Vec3};

use super::fragment::{FULL, Fragment, Layer};
use super::geometry::{self, FragmentGeometry, GeometryScratch};
use super::options::{DepthMode, RecordsOptions, ResolveMode};
use super::rank::{PixelRank, RecordId};
use super::resolve::{self, SampleWeights};
use super::setup::{PolygonSetup, Setups};
use super::store::BoundedStore;
use super::tail::{TailContext, TailSample, TailScratch, TailSums};
use crate::coverage::tiler::{FilterTiler, Row};
use crate::coverage::{Coverage, CoverageMode, MaskCoverage};
use crate::filter::Filter;
use crate::geometry::ScreenScene;
use crate::geometry::clip::HalfPlane;
use crate::geometry::polygon::PlaneRow;
use crate::scene::Rgb;

/// What every band reads.
pub(super) struct Shared<'a> {
    pub scene: &'a ScreenScene,
    /// The z-buffer's samples: per pixel, the index of the polygon sampled there
    /// ([`u32::MAX`]: none).
    pub samples: &'a [u32],
    pub rank: &'a PixelRank,
    pub setups: &'a Setups,
    pub coverage: &'a Coverage,
    /// The `B`-bit masks of the resolve.
    pub masks: &'a MaskCoverage,
    pub full_mask: &'a [u64],
    /// The tail's `S`-bit masks.
    pub tail_masks: &'a MaskCoverage,
    pub full_tail_mask: &'a [u64],
    pub options: &'a RecordsOptions,
    pub filter: Filter,
    pub background: Rgb,
    /// The candidates a band may hold: `per_record` times its records, plus `slack`.
    pub budget: CandidateBudget,
}

/// The candidates a band may hold before it turns to bounded mode.
#[derive(Clone, Copy, Debug)]
pub(super) struct CandidateBudget {
    pub per_record: usize,
    pub slack: usize,
}

impl CandidateBudget {
    /// `K` per record and [`CANDIDATE_SLACK`].
    pub fn new(k: usize) -> Self {
        Self {
            per_record: k,
            slack: CANDIDATE_SLACK,
        }
    }

    /// The budget of a band of `records` records.
    fn of(&self, records: usize) -> usize {
        self.per_record
            .saturating_mul(records)
            .saturating_add(self.slack)
    }
}

impl Shared<'_> {
    /// Calls `visit(column, record)` for the tagged pixels of `columns` in row `y`, left to
    /// right ([`PixelRank::for_each_in`]).
    #[inline]
    fn for_each_tagged(&self, y: u32, columns: Range<u32>, mut visit: impl FnMut(u32, RecordId)) {
        let base = y as usize * self.scene.width as usize;
        let pixels = base + columns.start as usize..base + columns.end as usize;
        self.rank
            .for_each_in(pixels, |index, rec| visit((index - base) as u32, rec));
    }

    fn tail(&self) -> TailContext<'_> {
        TailContext {
            scene: self.scene,
            setups: self.setups,
            masks: self.tail_masks,
            full: self.full_tail_mask,
            coverage: self.coverage,
        }
    }

    /// The sub-sample mask of `frag` at the pixel centred on `c` — what the filtering tiler's
    /// row edges give there, recomputed from the whole polygon.
    #[inline]
    fn mask_of(&self, frag: &Fragment, c: DVec2, out: &mut [u64]) {
        if frag.is_full() {
            out.copy_from_slice(self.full_mask);
        } else {
            self.masks.mask_into(self.setups.points(frag.setup), c, out);
        }
    }
}

/// What one band did, for [`super::super::RenderStats`].
#[derive(Clone, Debug, Default)]
pub(super) struct Counters {
    pub fragments: u64,
    pub culls: u64,
    pub settled: u64,
    pub fallbacks: u64,
    pub tail_folds: u64,
    pub overflows: u64,
    /// 1 when the band ran in bounded mode.
    pub bounded: u64,
    /// Bytes the band's buffers held (their capacity at its end), per-record scratch apart.
    pub bytes: usize,
    /// Bytes of the per-record scratch of the thread (its capacity at the band's end).
    pub scratch_bytes: usize,
    /// Time per stage: walk, select, draw, resolve.
    pub times: [Duration; 4],
}

/// Candidate flags, in the top bits of [`Candidate::record`].
const FULL_CANDIDATE: u32 = 1 << 31;
const SAMPLED_CANDIDATE: u32 = 1 << 30;
const RECORD_BITS: u32 = SAMPLED_CANDIDATE - 1;

/// A polygon at a tagged pixel, before visibility is known.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    /// The record in the band, with [`FULL_CANDIDATE`] and [`SAMPLED_CANDIDATE`].
    record: u32,
    setup: u32,
    /// Depth at the pixel centre.
    depth: f32,
    /// Nearest depth over the footprint.
    near: f32,
}

/// Candidates a band may hold beyond `K` per record before it turns to bounded mode.
const CANDIDATE_SLACK: usize = 1 << 16;

/// A record's visible-candidate count with the top bit: its one whole-footprint candidate is
/// the z-buffer's sample.
const SAMPLED_COUNT: u32 = 1 << 31;

/// The buffers of one band, reused from band to band by the thread that renders them.
#[derive(Default)]
pub(super) struct BandScratch {
    tiler: FilterTiler,
    candidates: Vec<Candidate>,
    /// Per record: the cull depth (`−∞`: settled).
    cull: Vec<f32>,
    /// Per record: visible candidates, then the end of its slots.
    ends: Vec<u32>,
    /// Per record: fragments kept after the draw (those with `F ≠ 0`).
    lens: Vec<u32>,
    fragments: Vec<Fragment>,
    bounded: BoundedStore,
    record: RecordScratch,
}

/// The per-record buffers of the resolve.
#[derive(Default)]
struct RecordScratch {
    layers: Vec<Layer>,
    regions: Vec<FragmentGeometry>,
    planes: Vec<HalfPlane>,
    masks: Vec<u64>,
    tail_sums: TailSums,
    tail_samples: Vec<TailSample>,
    tail: TailScratch,
    resolve: resolve::Scratch,
    geometry: GeometryScratch,
}

impl RecordScratch {
    /// Bytes held.
    fn bytes(&self) -> usize {
        use std::mem::size_of;
        self.layers.capacity() * size_of::<Layer>()
            + self.regions.capacity() * size_of::<FragmentGeometry>()
            + self.planes.capacity() * size_of::<HalfPlane>()
            + self.masks.capacity() * 8
            + self.tail_samples.capacity() * size_of::<TailSample>()
            + self.tail.bytes()
            + self.resolve.bytes()
            + self.geometry.bytes()
    }
}

/// The band's place: its rows, pixels and records.
struct Place {
    rows: Range<u32>,
    pixels: Range<usize>,
    first: RecordId,
    records: usize,
}

impl BandScratch {
    /// Renders the tagged pixels of the band `rows` into `color` (the band's rows of the
    /// image), from the polygons `footprint` ([`super::rank::footprint_polygons`]).
    pub(super) fn render(
        &mut self,
        shared: &Shared<'_>,
        rows: Range<u32>,
        footprint: &[u32],
        color: &mut [Rgb],
    ) -> Counters {
        let w = shared.scene.width as usize;
        let pixels = rows.start as usize * w..rows.end as usize * w;
        let first = shared.rank.before(pixels.start);
        let records = (shared.rank.before(pixels.end) - first) as usize;
        let place = Place {
            rows,
            pixels,
            first,
            records,
        };
        let mut counters = Counters::default();
        if records == 0 {
            return counters;
        }
        let cap = shared.budget.of(records);
        let start = Instant::now();
        let walked = self.walk(shared, &place, footprint, cap, &mut counters);
        counters.times[0] = start.elapsed();
        if walked {
            let start = Instant::now();
            self.select(shared, &place, &mut counters);
            counters.times[1] = start.elapsed();
            let start = Instant::now();
            self.draw(shared, &place, &mut counters);
            counters.times[2] = start.elapsed();
            let start = Instant::now();
            self.resolve_slots(shared, &place, color, &mut counters);
            counters.times[3] = start.elapsed();
        } else {
            counters = Counters {
                bounded: 1,
                ..Counters::default()
            };
            let start = Instant::now();
            self.walk_bounded(shared, &place, footprint, &mut counters);
            counters.times[2] = start.elapsed();
            let start = Instant::now();
            self.resolve_bounded(shared, &place, color, &mut counters);
            counters.times[3] = start.elapsed();
        }
        counters.bytes = self.bytes();
        counters.scratch_bytes = self.record.bytes();
        counters
    }

    /// Walks every polygon of `footprint` once over the band, leaving candidates and cull
    /// depths; false (and the candidates abandoned) when they would exceed `cap`.
    fn walk(
        &mut self,
        shared: &Shared<'_>,
        place: &Place,
        footprint: &[u32],
        cap: usize,
        counters: &mut Counters,
    ) -> bool {
        let w = shared.scene.width as usize;
        self.cull.clear();
        self.cull.resize(place.records, f32::INFINITY);
        self.candidates.clear();
        let (cull, candidates) = (&mut self.cull, &mut self.candidates);
        for &p in footprint {
            let mut culls = 0u64;
            walk_rows(
                &mut self.tiler,
                shared,
                place.rows.clone(),
                p,
                |s, setup, row, depth| {
                    let samples = &shared.samples[row.y as usize * w..][..w];
                    shared.for_each_tagged(row.y, row.span.clone(), |i, rec| {
                        let local = (rec - place.first) as usize;
                        let z = depth.at(i as f64 + 0.5);
                        let (near, far) = setup.depth_range(z);
                        let held = &mut cull[local];
                        if near > *held {
                            culls += 1;
                            return;
                        }
                        let mut record = local as u32;
                        if row.interior.contains(&i) {
                            *held = held.min(far);
                            record |= FULL_CANDIDATE;
                            if samples[i as usize] == p {
                                record |= SAMPLED_CANDIDATE;
                            }
                        }
                        candidates.push(Candidate {
                            record,
                            setup: s,
                            depth: z as f32,
                            near,
                        });
                    });
                },
            );
            counters.culls += culls;
            if candidates.len() > cap {
                return false;
            }
        }
        true
    }

    /// Hides the candidates beyond their record's cull depth, counts the rest, settles, sizes
    /// the slots by prefix sums and scatters the visible candidates into them.
    fn select(&mut self, shared: &Shared<'_>, place: &Place, counters: &mut Counters) {
        let n = place.records;
        self.ends.clear();
        self.ends.resize(n, 0);
        let (cull, ends) = (&mut self.cull, &mut self.ends);
        for c in &self.candidates {
            let rec = (c.record & RECORD_BITS) as usize;
            if c.near > cull[rec] {
                counters.culls += 1;
                continue;
            }
            ends[rec] += 1;
            if c.record & SAMPLED_CANDIDATE != 0 {
                ends[rec] |= SAMPLED_COUNT;
            }
        }
        // Prefix sums: `ends[r]` becomes the start of record r's slots.
        let mut acc = 0u32;
        for (rec, e) in ends.iter_mut().enumerate() {
            let count = if shared.options.settle && *e == SAMPLED_COUNT | 1 {
                cull[rec] = f32::NEG_INFINITY;
                counters.settled += 1;
                0
            } else {
                *e & !SAMPLED_COUNT
            };
            *e = acc;
            acc += count;
        }
        self.fragments.clear();
        self.fragments.resize(acc as usize, Fragment::default());
        for c in &self.candidates {
            let rec = (c.record & RECORD_BITS) as usize;
            if c.near > cull[rec] {
                continue; // hidden or settled
            }
            let slot = &mut ends[rec];
            self.fragments[*slot as usize] = Fragment {
                depth: c.depth,
                coverage: 0.0,
                setup: c.setup,
                flags: if c.record & FULL_CANDIDATE != 0 {
                    FULL
                } else {
                    0
                },
            };
            *slot += 1;
        }
    }

    /// Per record: `F` of each fragment, those with `F = 0` dropped, the rest sorted.
    fn draw(&mut self, shared: &Shared<'_>, place: &Place, counters: &mut Counters) {
        let w = shared.scene.width as usize;
        self.lens.clear();
        self.lens.resize(place.records, 0);
        let mut start = 0usize;
        let (ends, lens, fragments) = (&self.ends, &mut self.lens, &mut self.fragments);
        shared.rank.for_each_in(place.pixels.clone(), |k, rec| {
            let local = (rec - place.first) as usize;
            let end = ends[local] as usize;
            let frags = &mut fragments[start..end];
            start = end;
            if frags.is_empty() {
                return;
            }
            let c = pixel_centre(k, w);
            let mut n = 0;
            for i in 0..frags.len() {
                let f = frags[i];
                let coverage = shared
                    .setups
                    .coverage(shared.coverage, f.setup, f.is_full(), c);
                if coverage != 0.0 {
                    frags[n] = Fragment { coverage, ..f };
                    n += 1;
                }
            }
            sort(shared.setups, &mut frags[..n]);
            lens[local] = n as u32;
            counters.fragments += n as u64;
        });
    }

    /// Resolves every record not settled from its slots.
    fn resolve_slots(
        &mut self,
        shared: &Shared<'_>,
        place: &Place,
        color: &mut [Rgb],
        counters: &mut Counters,
    ) {
        let w = shared.scene.width as usize;
        let k = shared.options.k;
        let tail = shared.tail();
        let rs = &mut self.record;
        let mut start = 0usize;
        let (ends, lens, fragments, cull) = (&self.ends, &self.lens, &self.fragments, &self.cull);
        shared.rank.for_each_in(place.pixels.clone(), |pixel, rec| {
            let local = (rec - place.first) as usize;
            let (from, end) = (start, ends[local] as usize);
            start = end;
            if cull[local] == f32::NEG_INFINITY {
                return; // settled: the z-buffer's colour stands
            }
            let c = pixel_centre(pixel, w);
            let frags = &fragments[from..from + lens[local] as usize];
            let (kept, rest) = frags.split_at(frags.len().min(k));
            let has_tail = !rest.is_empty();
            if has_tail {
                rs.tail_sums = TailSums::default();
                rs.tail_samples.clear();
                rs.tail_samples
                    .resize(shared.tail_masks.bits(), TailSample::EMPTY);
                for f in rest {
                    tail.fold(&mut rs.tail_sums, &mut rs.tail_samples, f, c, &mut rs.tail);
                }
                counters.overflows += 1;
                counters.tail_folds += rest.len() as u64;
            }
            let (sums, samples) = (rs.tail_sums, std::mem::take(&mut rs.tail_samples));
            let t = has_tail.then_some((&sums, samples.as_slice()));
            color[pixel - place.pixels.start] =
                resolve_record(shared, &tail, rs, kept, t, c, counters);
            rs.tail_samples = samples;
        });
    }

    /// Bounded mode: the cull depths from the footprints' interior runs, then every visible
    /// fragment into `K` slots per record and the tails.
    fn walk_bounded(
        &mut self,
        shared: &Shared<'_>,
        place: &Place,
        footprint: &[u32],
        counters: &mut Counters,
    ) {
        let w = shared.scene.width as usize;
        self.candidates = Vec::new();
        self.cull.clear();
        self.cull.resize(place.records, f32::INFINITY);
        let cull = &mut self.cull;
        for &p in footprint {
            walk_rows(
                &mut self.tiler,
                shared,
                place.rows.clone(),
                p,
                |_, setup, row, depth| {
                    shared.for_each_tagged(row.y, row.interior.clone(), |i, rec| {
                        let far = setup.depth_range(depth.at(i as f64 + 0.5)).1;
                        let held = &mut cull[(rec - place.first) as usize];
                        *held = held.min(far);
                    });
                },
            );
        }
        let tail = shared.tail();
        self.bounded
            .reset(place.records, shared.options.k, shared.tail_masks.bits());
        // Per record, visible candidates and whether one is the z-buffer's full sample.
        self.ends.clear();
        self.ends.resize(place.records, 0);
        let (cull, ends, store) = (&self.cull, &mut self.ends, &mut self.bounded);
        for &p in footprint {
            walk_rows(
                &mut self.tiler,
                shared,
                place.rows.clone(),
                p,
                |s, setup, row, depth| {
                    let cy = row.y as f64 + 0.5;
                    let samples = &shared.samples[row.y as usize * w..][..w];
                    shared.for_each_tagged(row.y, row.span.clone(), |i, rec| {
                        let local = (rec - place.first) as usize;
                        let z = depth.at(i as f64 + 0.5);
                        if setup.depth_range(z).0 > cull[local] {
                            counters.culls += 1;
                            return;
                        }
                        let full = row.interior.contains(&i);
                        ends[local] += 1;
                        if full && samples[i as usize] == p {
                            ends[local] |= SAMPLED_COUNT;
                        }
                        let c = DVec2::new(i as f64 + 0.5, cy);
                        let coverage = shared.setups.coverage(shared.coverage, s, full, c);
                        if coverage == 0.0 {
                            return;
                        }
                        counters.fragments += 1;
                        let frag = Fragment {
                            depth: z as f32,
                            coverage,
                            setup: s,
                            flags: if full { FULL } else { 0 },
                        };
                        store.insert(local, frag, c, &tail);
                    });
                },
            );
        }
    }

    /// Bounded mode: resolves every record not settled from its slots and tail.
    fn resolve_bounded(
        &mut self,
        shared: &Shared<'_>,
        place: &Place,
        color: &mut [Rgb],
        counters: &mut Counters,
    ) {
        let w = shared.scene.width as usize;
        let tail = shared.tail();
        let (ends, store, rs) = (&self.ends, &self.bounded, &mut self.record);
        shared.rank.for_each_in(place.pixels.clone(), |pixel, rec| {
            let local = (rec - place.first) as usize;
            if shared.options.settle && ends[local] == SAMPLED_COUNT | 1 {
                // Settled: its one fragment was stored and counted; the z-buffer's colour
                // stands.
                counters.settled += 1;
                counters.fragments -= 1;
                return;
            }
            let t = store.tail(local);
            if let Some((sums, _)) = t {
                counters.overflows += 1;
                counters.tail_folds += u64::from(sums.folded);
            }
            let c = pixel_centre(pixel, w);
            color[pixel - place.pixels.start] =
                resolve_record(shared, &tail, rs, store.fragments(local), t, c, counters);
        });
    }

    /// Bytes the buffers hold.
    fn bytes(&self) -> usize {
        use std::mem::size_of;
        self.candidates.capacity() * size_of::<Candidate>()
            + (self.cull.capacity() + self.ends.capacity() + self.lens.capacity()) * 4
            + self.fragments.capacity() * size_of::<Fragment>()
            + self.bounded.bytes()
    }
}

/// The most bytes [`BandScratch::bytes`] can reach for a band of `records` records with `k`
/// kept fragments and tails of `tail_bits` samples: the candidate list's budget and as many
/// fragments, or in bounded mode `k` slots per record and a tail for each; 12 bytes of
/// per-record state either way.
pub(super) fn band_bound(records: usize, k: usize, tail_bits: usize) -> usize {
    use std::mem::size_of;
    let cap = CandidateBudget::new(k).of(records);
    let listed = cap * (size_of::<Candidate>() + size_of::<Fragment>());
    let tail = tail_bits * size_of::<TailSample>() + size_of::<TailSums>();
    let bounded = records * (k * size_of::<Fragment>() + 8 + tail) + tail_bits.div_ceil(64) * 8;
    records * 12 + listed.max(bounded)
}

/// Walks scene polygon `p` over the band's rows with the filtering tiler, calling
/// `visit(setup number, setup, row, depth along the row)` on each row.
#[inline]
fn walk_rows(
    tiler: &mut FilterTiler,
    shared: &Shared<'_>,
    rows: Range<u32>,
    p: u32,
    mut visit: impl FnMut(u32, &PolygonSetup, &Row<'_>, PlaneRow),
) {
    let s = shared.setups.index_of(p);
    let setup = shared.setups.get(s);
    let depth = shared.scene.polygons[p as usize].depth;
    tiler.rows_within(
        shared.filter.radius(),
        shared.setups.points(s),
        shared.scene.width,
        rows,
        |row| visit(s, setup, &row, depth.along_row(row.y as f64 + 0.5)),
    );
}

/// Sorts a record's fragments nearest first (insertion sort: records hold a few).
fn sort(setups: &Setups, frags: &mut [Fragment]) {
    if frags.len() > 32 {
        frags.sort_unstable_by_key(|f| setups.order(f));
        return;
    }
    for i in 1..frags.len() {
        let f = frags[i];
        let mut j = i;
        while j > 0 && setups.before(&f, &frags[j - 1]) {
            frags[j] = frags[j - 1];
            j -= 1;
        }
        frags[j] = f;
    }
}

/// The centre of pixel `k` of an image `w` pixels wide.
#[inline]
fn pixel_centre(k: usize, w: usize) -> DVec2 {
    DVec2::new((k % w) as f64 + 0.5, (k / w) as f64 + 0.5)
}

/// One record's colour: its kept fragments `kept` (sorted) by geometry or masks, then its
/// tail behind them with its weight capped at what they left, then the background.
fn resolve_record(
    shared: &Shared<'_>,
    tail: &TailContext<'_>,
    rs: &mut RecordScratch,
    kept: &[Fragment],
    t: Option<(&TailSums, &[TailSample])>,
    c: DVec2,
    counters: &mut Counters,
) -> Rgb {
    let options = shared.options;
    rs.layers.clear();
    rs.layers
        .extend(kept.iter().map(|f| shared.setups.layer(shared.scene, f, c)));
    let mut kept_color = None;
    if options.resolve == ResolveMode::Geometry {
        rs.regions.resize(kept.len(), FragmentGeometry::default());
        let r = shared.filter.radius();
        for (g, f) in rs.regions.iter_mut().zip(kept) {
            let depth = shared.setups.depth_plane(shared.scene, f.setup, c);
            if f.is_full() {
                g.set_full(depth);
            } else {
                shared.setups.planes_into(f.setup, &mut rs.planes);
                g.set(shared.setups.points(f.setup), &rs.planes, depth, c, r);
            }
        }
        match geometry::visible_weights(
            &rs.layers,
            &rs.regions,
            shared.filter,
            c,
            options.budget as usize,
            options.coverage == CoverageMode::Exact,
            &mut rs.geometry,
        ) {
            Ok(_) => {
                let mut color = Vec3::ZERO;
                let mut taken = 0.0f64;
                let (weights, moments) = rs.geometry.visible();
                for ((l, &w), &m) in rs.layers.iter().zip(weights).zip(moments) {
                    color += l.shade(w, m);
                    taken += w;
                }
                // ∫h = 1 over the footprint (DESIGN §4).
                kept_color = Some((color, taken, 1.0));
            }
            Err(_) => counters.fallbacks += 1,
        }
    }
    let (color, taken, total) = match kept_color {
        Some(v) => v,
        None => {
            let words = shared.masks.words();
            rs.masks.clear();
            rs.masks.resize(kept.len() * words, 0);
            for (i, (f, m)) in kept
                .iter()
                .zip(rs.masks.chunks_exact_mut(words))
                .enumerate()
            {
                shared.mask_of(f, c, m);
                // A fragment smaller than a sample keeps its exact F where it is visible.
                if m.iter().all(|&w| w == 0) && tail.point_covered(f, &kept[..i], c, &mut rs.tail) {
                    rs.layers[i].coverage = 0.0;
                }
            }
            let (color, taken) = resolve::resolve(
                &rs.layers,
                &rs.masks,
                shared.masks,
                options.depth == DepthMode::Plane,
                &mut rs.resolve,
            );
            (color, taken, SampleWeights::total(shared.masks))
        }
    };
    let (mut color, mut taken) = (color, taken);
    if let Some((sums, samples)) = t {
        let (tail_color, tail_weight) = tail.visible(sums, samples, kept, c, &mut rs.tail);
        let left = (total - taken).max(0.0);
        let scale = if tail_weight > left && shared.filter.is_nonnegative() {
            left / tail_weight
        } else {
            1.0
        };
        color += tail_color * scale as f32;
        taken += tail_weight * scale;
    }
    // Never more than the footprint: a pixel stays within the colours that reach it.
    if taken > total && shared.filter.is_nonnegative() {
        color *= (total / taken) as f32;
        taken = total;
    }
    color + shared.background * (total - taken) as f32
}
