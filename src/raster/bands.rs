//! The banded parallel driver and the z-buffer band that the methods share.
//!
//! **Bands.** An image is cut into fixed bands of [`BAND_ROWS`] pixel rows (the last one
//! shorter). The polygons are first binned by the bands their vertical extent (widened by a
//! method's margin) reaches ([`bin_by_band`]); then [`Bands::draw`] draws the bands in parallel
//! (rayon), each into its own rows of the method's buffers, with scratch that each worker
//! thread reuses from band to band ([`reset_scratch`]: a band's scratch is needed only while it
//! is drawn, and fresh pages cost more than the writes to them, [`crate::buffer`]). A method
//! supplies its buffers, its scratch and what it does in one band. Every band lists its
//! polygons in scene order (or the order a method asks for, [`bin_by_band_in`]) whatever the
//! thread count, and the band height is fixed, so a method whose pixels depend only on the
//! polygons reaching them, in that order, gives the same bits for any thread count and band
//! height.
//!
//! **The z-buffer band** ([`ZBand`]): per sample of a band, the [`DepthKey`] of the nearest
//! polygon drawn there — its depth rounded to `f32` (a 32-bit z-buffer) and its index. A
//! polygon takes a sample when it is nearer, or equally near and first in the tie order
//! ([`super::ties`]), so the image does not depend on the order of the polygons.
//! [`ZBand::draw_centres`] is Crow's conventional tiler (Fig. 11) at the pixel centres of a
//! band, for point sampling and for records' z-buffer pass; supersampling tests its own
//! lattices' samples with [`ZBand::test`].

use std::ops::Range;

use glam::DVec2;
use rayon::prelude::*;

use super::edges::{self, SampleLattice, ShaderInterpolator, Span};
use super::ties::Contender;
use crate::geometry::floor::floor_i64;
use crate::geometry::{ColorPlane, Plane, ScreenPolygon, ScreenScene};
use crate::ordered::ordered_bits;
use crate::scene::Rgb;
use crate::texture::surface::Lookup;

/// Pixel rows per band of the banded renderers. Fixed, so that the work split — and with it
/// every floating-point sum — is the same for any thread count.
pub const BAND_ROWS: u32 = 64;

/// How an image's buffers are cut into bands: `⌈height / rows⌉` bands of `rows` pixel rows
/// (the last one shorter) of `row_len` entries per pixel row.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bands {
    rows: u32,
    height: u32,
    row_len: usize,
}

impl Bands {
    /// Bands of `band_rows` pixel rows (at least 1) over `height` rows of `row_len` entries
    /// (the width, times the samples per pixel of a buffer of sub-samples).
    pub fn new(height: u32, band_rows: u32, row_len: usize) -> Self {
        Self {
            rows: band_rows.max(1),
            height,
            row_len,
        }
    }

    /// Pixel rows per band.
    pub fn band_rows(&self) -> u32 {
        self.rows
    }

    /// Entries of one band (the last one may have fewer): the chunk to cut the buffers in.
    pub fn chunk(&self) -> usize {
        (self.rows as usize * self.row_len).max(1)
    }

    /// The pixel rows of band `band`.
    pub fn rows_of(&self, band: usize) -> Range<u32> {
        band_range(band, self.rows, self.height)
    }

    /// Runs `draw(scratch, rows, polygons, out)` for every band in parallel and sums the
    /// results: `outputs` yields each band's chunks of the method's buffers (cut at
    /// [`Self::chunk`]), `bins` its polygons ([`bin_by_band`]), and `scratch` makes one
    /// scratch per worker thread, reused from band to band.
    pub fn draw<O, S, R>(
        &self,
        outputs: O,
        bins: &[Vec<u32>],
        scratch: impl Fn() -> S + Sync + Send,
        draw: impl Fn(&mut S, Range<u32>, &[u32], O::Item) -> R + Sync + Send,
    ) -> R
    where
        O: IndexedParallelIterator,
        R: Send + std::iter::Sum,
    {
        outputs
            .zip(bins.par_iter())
            .enumerate()
            .map_init(scratch, |s, (band, (out, polygons))| {
                draw(s, self.rows_of(band), polygons, out)
            })
            .sum()
    }
}

/// A z-buffer entry: a depth and the index of the polygon that has it. Smaller depths are
/// nearer; depths are rounded to `f32` (a 32-bit z-buffer), so values that round equal are
/// ties, which [`ZBand::test`] settles by the tie order — not by the index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DepthKey(u64);

impl DepthKey {
    /// The key of an empty sample: behind every polygon.
    pub const BACKGROUND: DepthKey = DepthKey(u64::MAX);

    /// The key of polygon `index` at depth `z` (smaller nearer): the `f32` bits mapped to an
    /// unsigned integer that orders like the floats ([`ordered_bits`]), so slightly negative
    /// depths from plane extrapolation still sort correctly, above the index.
    #[inline]
    pub fn new(z: f64, index: u32) -> Self {
        DepthKey((u64::from(ordered_bits(z as f32)) << 32) | u64::from(index))
    }

    /// The polygon's index, or `None` for the background.
    #[inline]
    pub fn polygon(self) -> Option<u32> {
        (self != Self::BACKGROUND).then_some(self.0 as u32)
    }

    /// Whether `self` is nearer than `other` (the index plays no part).
    #[inline]
    pub fn nearer_than(self, other: DepthKey) -> bool {
        self.0 >> 32 < other.0 >> 32
    }

    /// Whether the two depths are equal (a tie, or the same polygon).
    #[inline]
    pub fn same_depth(self, other: DepthKey) -> bool {
        (self.0 ^ other.0) >> 32 == 0
    }
}

/// How a z-buffer band evaluates a polygon's depth and colour planes at its samples.
pub(crate) trait Shade: Sized {
    /// The evaluator of `poly`'s planes on `lattice`.
    fn new(poly: &ScreenPolygon, lattice: &SampleLattice) -> Self;
    /// Calls `sample(m, z, colour)` for each column `m` of `span`, left to right.
    fn shade(&self, span: Span, sample: impl FnMut(u32, f64, Rgb));
}

/// Crow's shader-interpolator: per lattice row the planes' values at column 0 plus `m` column
/// steps (point sampling, supersampling).
impl Shade for ShaderInterpolator {
    #[inline]
    fn new(poly: &ScreenPolygon, lattice: &SampleLattice) -> Self {
        ShaderInterpolator::new(poly, lattice)
    }
    #[inline]
    fn shade(&self, span: Span, sample: impl FnMut(u32, f64, Rgb)) {
        ShaderInterpolator::shade(self, span, sample)
    }
}

/// The planes evaluated at each sample point, [`Plane::at`] and [`ColorPlane::at`]: what the
/// records' resolve evaluates too, so that a record settled on the z-buffer's sample keeps
/// exactly the colour its resolve would give.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlaneShader {
    depth: Plane,
    color: ColorPlane,
    lattice: SampleLattice,
}

impl Shade for PlaneShader {
    #[inline]
    fn new(poly: &ScreenPolygon, lattice: &SampleLattice) -> Self {
        Self {
            depth: poly.depth,
            color: poly.color,
            lattice: *lattice,
        }
    }
    #[inline]
    fn shade(&self, span: Span, mut sample: impl FnMut(u32, f64, Rgb)) {
        for m in span.start..span.end {
            let x = self.lattice.x(m);
            sample(m, self.depth.at(x, span.y), self.color.at(x, span.y));
        }
    }
}

/// One band's z-buffer: per sample, the [`DepthKey`] of the polygon in front so far.
pub(crate) struct ZBand<'a> {
    polygons: &'a [ScreenPolygon],
    keys: &'a mut [DepthKey],
}

impl<'a> ZBand<'a> {
    /// A band of `len` empty samples of the scene `polygons`, in `scratch`.
    pub fn new(polygons: &'a [ScreenPolygon], scratch: &'a mut Vec<DepthKey>, len: usize) -> Self {
        Self {
            polygons,
            keys: reset_scratch(scratch, len, DepthKey::BACKGROUND),
        }
    }

    /// Whether `contender` at depth `z` is in front of what sample `i` holds — nearer, or as
    /// near and first in the tie order; if so, sample `i` now holds it.
    #[inline]
    pub fn test(&mut self, i: usize, z: f64, contender: &mut Contender<'_>) -> bool {
        let key = DepthKey::new(z, contender.index);
        let held = self.keys[i];
        let wins = if key.same_depth(held) {
            match held.polygon() {
                Some(p) => contender.wins_tie(&self.polygons[p as usize]),
                None => true,
            }
        } else {
            key.nearer_than(held)
        };
        if wins {
            self.keys[i] = key;
        }
        wins
    }

    /// The keys of the band's samples.
    pub fn keys(&self) -> &[DepthKey] {
        self.keys
    }

    /// Crow's conventional tiler into the band at the pixel centres of its `rows`
    /// (`lattice` is the image's [`SampleLattice::pixel_centres`], `colors` the band's rows of
    /// the image): each of `polygons` is walked over the whole lattice — the same edge
    /// blocks, so the same spans, as an unbanded walk — and keeps the spans of the band's
    /// rows, its planes evaluated by `S`. Returns the depth tests made.
    pub fn draw_centres<S: Shade>(
        &mut self,
        lattice: &SampleLattice,
        rows: Range<u32>,
        polygons: &[u32],
        colors: &mut [Rgb],
        lookup: Lookup,
    ) -> u64 {
        let w = lattice.nx as usize;
        let first = rows.start as usize * w;
        let mut samples = 0u64;
        for &k in polygons {
            let poly = &self.polygons[k as usize];
            let shader = S::new(poly, lattice);
            let mut contender = Contender::new(k, poly);
            edges::walk(poly, lattice, |span| {
                if !rows.contains(&span.row) {
                    return;
                }
                samples += u64::from(span.len());
                let row = span.row as usize * w - first;
                shader.shade(span, |m, z, color| {
                    let i = row + m as usize;
                    if self.test(i, z, &mut contender) {
                        colors[i] = poly.textured(color, lattice.x(m), span.y, lookup);
                    }
                });
            });
        }
        samples
    }
}

/// `scratch` as `len` entries of `empty`: a band's scratch, reused from band to band by the
/// thread that draws them (its pages are touched once), counted by [`band_scratch_bytes`].
pub(crate) fn reset_scratch<T: Copy>(scratch: &mut Vec<T>, len: usize, empty: T) -> &mut [T] {
    scratch.clear();
    scratch.resize(len, empty);
    scratch
}

/// Bytes of the per-band scratch of one `T` per sample that a banded pass over `samples`
/// samples in bands of `chunk` holds at once: one band's worth on each thread, and never more
/// than the whole image's.
pub(crate) fn band_scratch_bytes<T>(samples: usize, chunk: usize) -> usize {
    samples.min(chunk.saturating_mul(rayon::current_num_threads())) * std::mem::size_of::<T>()
}

/// The pixel rows `[b·band_rows, min((b + 1)·band_rows, height))` of band `b`.
pub(crate) fn band_range(band: usize, band_rows: u32, height: u32) -> Range<u32> {
    let start = (band as u64 * u64::from(band_rows)).min(u64::from(height)) as u32;
    let end = (u64::from(start) + u64::from(band_rows)).min(u64::from(height)) as u32;
    start..end
}

/// Polygons by band, for `⌈height / band_rows⌉` bands: band `b` lists, in increasing order, the
/// indices of the polygons whose vertical extent widened by `margin` pixels on both sides
/// meets its rows (pixel row `j` is `[j, j + 1)`). A polygon is listed in every band it may
/// reach; the renderers themselves decide exactly which samples fall in a band.
pub(crate) fn bin_by_band(scene: &ScreenScene, band_rows: u32, margin: f64) -> Vec<Vec<u32>> {
    bin_by_band_with(scene, band_rows, margin, |_, _| ()).0
}

/// [`bin_by_band`], and `of_bounds(lo, hi)` of every polygon's bounds, in polygon order, from
/// the same pass over the polygons.
pub(crate) fn bin_by_band_with<T: Send>(
    scene: &ScreenScene,
    band_rows: u32,
    margin: f64,
    of_bounds: impl Fn(DVec2, DVec2) -> T + Sync,
) -> (Vec<Vec<u32>>, Chunked<T>) {
    bin_in_order(
        scene,
        scene.polygons.len(),
        |i| i,
        band_rows,
        margin,
        of_bounds,
    )
}

/// [`bin_by_band`] for the polygons `order` names, each band listing them in that order.
pub(crate) fn bin_by_band_in(
    scene: &ScreenScene,
    order: &[usize],
    band_rows: u32,
    margin: f64,
) -> Vec<Vec<u32>> {
    bin_in_order(
        scene,
        order.len(),
        |i| order[i],
        band_rows,
        margin,
        |_, _| (),
    )
    .0
}

/// Polygons per chunk of the parallel binning.
const BIN_CHUNK: usize = 1 << 14;

/// One value per polygon, in sequence order, kept in the binning's chunks as they were made:
/// joined into one vector they would cost a copy and its fresh pages (3 MB on `mesh-field`).
pub(crate) struct Chunked<T> {
    chunks: Vec<Vec<T>>,
}

impl<T> Chunked<T> {
    /// The value of the `i`-th polygon of the sequence.
    #[inline]
    pub(crate) fn get(&self, i: usize) -> &T {
        &self.chunks[i / BIN_CHUNK][i % BIN_CHUNK]
    }
}

/// Bins the polygons `at(0), …, at(n − 1)`: fixed chunks of the sequence are binned in
/// parallel and each band's lists are joined in chunk order, so every band lists its polygons
/// in sequence order whatever the thread count. Also returns `of_bounds` of each one's
/// bounds, in sequence order.
fn bin_in_order<T: Send>(
    scene: &ScreenScene,
    n: usize,
    at: impl Fn(usize) -> usize + Sync,
    band_rows: u32,
    margin: f64,
    of_bounds: impl Fn(DVec2, DVec2) -> T + Sync,
) -> (Vec<Vec<u32>>, Chunked<T>) {
    let band_rows = band_rows.max(1);
    let count = scene.height.div_ceil(band_rows) as usize;
    let last = i64::from(scene.height) - 1;
    let (parts, mapped): (Vec<Vec<Vec<u32>>>, Vec<Vec<T>>) = (0..n.div_ceil(BIN_CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut bins = vec![Vec::new(); count];
            let range = c * BIN_CHUNK..((c + 1) * BIN_CHUNK).min(n);
            let mut mapped = Vec::with_capacity(range.len());
            for i in range {
                let k = at(i);
                let (lo, hi) = scene.polygons[k].bounds();
                mapped.push(of_bounds(lo, hi));
                let (top, bottom) = (lo.y - margin, hi.y + margin);
                if !(bottom >= 0.0 && top < f64::from(scene.height)) {
                    continue;
                }
                let j0 = floor_i64(top).clamp(0, last) as u32;
                let j1 = floor_i64(bottom).clamp(0, last) as u32;
                for bin in &mut bins[(j0 / band_rows) as usize..=(j1 / band_rows) as usize] {
                    bin.push(k as u32);
                }
            }
            (bins, mapped)
        })
        .unzip();
    let bins = (0..count)
        .into_par_iter()
        .map(|b| {
            let mut bin = Vec::with_capacity(parts.iter().map(|p| p[b].len()).sum());
            for p in &parts {
                bin.extend_from_slice(&p[b]);
            }
            bin
        })
        .collect();
    (bins, Chunked { chunks: mapped })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::ties::tie_order;
    use glam::Vec3;

    #[test]
    fn per_polygon_values_survive_the_chunks_in_order() {
        // More polygons than two chunks, each a small square at its own place.
        let n = 2 * BIN_CHUNK + 5;
        let mut scene = ScreenScene::new(300, 300, Vec3::ZERO);
        for k in 0..n {
            let (x, y) = ((k % 290) as f64, ((k / 290) % 290) as f64);
            let pts = [(x, y), (x + 2.0, y), (x + 2.0, y + 2.0), (x, y + 2.0)];
            scene.push_flat(&pts.map(|(x, y)| DVec2::new(x, y)), 0.5, Vec3::ONE);
        }
        assert_eq!(scene.polygons.len(), n);
        let (bins, lows) = bin_by_band_with(&scene, 64, 1.0, |lo, _| lo);
        for (k, poly) in scene.polygons.iter().enumerate() {
            assert_eq!(*lows.get(k), poly.bounds().0, "polygon {k}");
        }
        assert_eq!(bins, bin_by_band(&scene, 64, 1.0));
    }

    #[test]
    fn keys_compare_depths_only() {
        let k = DepthKey::new;
        assert!(k(0.25, 9).nearer_than(k(0.5, 0)));
        assert!(!k(0.5, 1).nearer_than(k(0.5, 2)) && !k(0.5, 2).nearer_than(k(0.5, 1)));
        assert!(k(0.5, 1).same_depth(k(0.5, 2)));
        assert!(k(-1e-12, 5).nearer_than(k(0.0, 0)));
        assert!(k(-0.5, 5).nearer_than(k(-1e-12, 0)));
        assert!(k(1.0, u32::MAX - 1).nearer_than(DepthKey::BACKGROUND));
        assert_eq!(k(0.3, 7).polygon(), Some(7));
        assert_eq!(DepthKey::BACKGROUND.polygon(), None);
    }

    #[test]
    fn equal_depths_go_to_the_tie_order_in_either_drawing_order() {
        let mut scene = ScreenScene::new(4, 4, Vec3::ZERO);
        let square = crate::geometry::clip::rect(0.0, 0.0, 4.0, 4.0);
        scene.push_flat(&square, 0.5, Vec3::X).unwrap();
        scene.push_flat(&square, 0.5, Vec3::Y).unwrap();
        scene.push_flat(&square, 0.75, Vec3::Z).unwrap();
        let p = &scene.polygons;
        let front = if tie_order(&p[0], &p[1]).is_lt() {
            0
        } else {
            1
        };
        let lattice = SampleLattice::pixel_centres(4, 4);
        for order in [[0, 1, 2], [1, 0, 2], [2, 1, 0], [2, 0, 1]] {
            let mut scratch = Vec::new();
            let mut colors = vec![Vec3::ONE; 16];
            let mut band = ZBand::new(p, &mut scratch, 16);
            let samples = band.draw_centres::<ShaderInterpolator>(
                &lattice,
                0..4,
                &order,
                &mut colors,
                Lookup::for_samples(1),
            );
            assert_eq!(samples, 48);
            assert!(band.keys().iter().all(|k| k.polygon() == Some(front)));
            assert!(
                colors
                    .iter()
                    .all(|&c| c == [Vec3::X, Vec3::Y][front as usize])
            );
        }
    }
}
