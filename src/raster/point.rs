//! Point sampling: Crow's conventional tiler (Fig. 10–11) with a z-buffer — one sample at each
//! pixel centre `(i + ½, j + ½)`, the colour of the nearest polygon there, the background where
//! none is. This is the aliased baseline every other method is measured against.
//!
//! Each polygon is walked by [`edges::walk`] over the pixel-centre lattice
//! with the top-left fill rule, and its depth and colour planes are evaluated per sample by the
//! [`ShaderInterpolator`]. The depth test compares a [`DepthKey`]: the depth rounded to `f32`
//! in the high 32 bits and the polygon id in the low 32, so a single integer comparison decides
//! visibility and **equal depths go to the lower polygon id** whatever the drawing order
//! (DESIGN §1). The image is therefore independent of the order of `ScreenScene::polygons`.
//!
//! The filter argument is ignored: a point sampler takes the scene's value at the pixel centre
//! and nothing else, which is reconstruction with an impulse — there is no prefilter to apply.
//! (For the smooth interior of a surface this is exact for any symmetric filter, DESIGN §6.)
//!
//! **Parallel bands.** The image is cut into fixed bands of [`BAND_ROWS`] pixel rows. Polygons
//! are first binned by the bands their vertical extent reaches; then the bands are drawn in
//! parallel (rayon), each into its own rows of the image and its scratch keys, walking each of
//! its polygons over the whole lattice — the same edge blocks, so the same spans, as an
//! unbanded walk — and keeping the spans of its own rows. A sample's value and its depth test
//! do not depend on the band, the order or the thread, so the image is bit-identical for any
//! thread count and for any band height ([`PointSampler::render_banded`]).
//!
//! Stats: `samples` counts depth tests (samples covered by some polygon, summed over polygons);
//! `bytes` is the colour buffer (12 bytes per pixel, it is the output image) plus one band of
//! keys (8 bytes per pixel of a band) for each thread drawing: a band's keys are needed only
//! while it is drawn, so each band is drawn into reused scratch rows instead of a whole-image
//! key buffer, whose fresh pages (a page fault per 4 KiB, [`crate::buffer`]) cost more than
//! the writes to them. One phase, `draw`, which includes filling the colour buffer (in
//! parallel).

use std::ops::Range;

use glam::DVec2;
use rayon::prelude::*;

use super::edges::{self, SampleLattice, ShaderInterpolator};
use super::{RenderStats, Rendered, Renderer};
use crate::filter::Filter;
use crate::geometry::floor::floor_i64;
use crate::geometry::{PolygonId, ScreenScene};
use crate::imaging::LinearImage;

/// One sample at each pixel centre.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointSampler;

/// A z-buffer entry: depth and polygon id in one integer, ordered by depth, then by id.
/// Smaller is nearer. Depth is rounded to `f32` (a 32-bit z-buffer); values that round equal
/// are ties and go to the lower id.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct DepthKey(u64);

impl DepthKey {
    /// The key of an empty sample: behind every polygon.
    pub const BACKGROUND: DepthKey = DepthKey(u64::MAX);

    /// The key of polygon `id` at depth `z` (smaller nearer). The `f32` bits are mapped to an
    /// unsigned integer that orders like the floats, so slightly negative depths from plane
    /// extrapolation still sort correctly.
    #[inline]
    pub fn new(z: f64, id: PolygonId) -> Self {
        DepthKey((u64::from(crate::ordered::ordered_bits(z as f32)) << 32) | u64::from(id))
    }

    /// The polygon id, or `None` for the background.
    pub fn polygon(self) -> Option<PolygonId> {
        (self != Self::BACKGROUND).then_some(self.0 as u32)
    }
}

impl Renderer for PointSampler {
    fn label(&self) -> String {
        "point".into()
    }

    /// Renders `scene` point-sampled at pixel centres; `filter` is ignored (see the module doc).
    fn render(&self, scene: &ScreenScene, _filter: Filter) -> Rendered {
        self.render_banded(scene, BAND_ROWS)
    }
}

impl PointSampler {
    /// [`Renderer::render`] with bands of `band_rows` pixel rows (at least 1); the image and
    /// the stats other than times and bytes (one band of scratch keys per thread) do not
    /// depend on `band_rows` or on the thread count.
    pub(crate) fn render_banded(&self, scene: &ScreenScene, band_rows: u32) -> Rendered {
        let mut stats = RenderStats::named(self.label());
        let lattice = SampleLattice::pixel_centres(scene.width, scene.height);
        let width = scene.width as usize;
        let band_rows = band_rows.max(1);
        let chunk = (band_rows as usize * width).max(1);
        let (image, samples) = stats.time("draw", || {
            let mut image = LinearImage::filled(scene.width, scene.height, scene.background);
            let bins = bin_by_band(scene, band_rows, 1.0);
            let samples = image
                .pixels
                .par_chunks_mut(chunk)
                .zip(bins.par_iter())
                .enumerate()
                .map_init(Vec::new, |scratch, (band, (pixels, polys))| {
                    let rows = band_range(band, band_rows, scene.height);
                    let first = rows.start as usize * width;
                    let keys = reset_scratch(scratch, pixels.len(), DepthKey::BACKGROUND);
                    let mut samples = 0u64;
                    for &k in polys {
                        let poly = &scene.polygons[k as usize];
                        let shader = ShaderInterpolator::new(poly, &lattice);
                        edges::walk(poly, &lattice, |span| {
                            if !rows.contains(&span.row) {
                                return;
                            }
                            samples += u64::from(span.len());
                            let row = span.row as usize * width - first;
                            shader.shade(span, |m, z, color| {
                                let i = row + m as usize;
                                let key = DepthKey::new(z, poly.id);
                                if key < keys[i] {
                                    keys[i] = key;
                                    pixels[i] = color;
                                }
                            });
                        });
                    }
                    samples
                })
                .sum::<u64>();
            (image, samples)
        });
        stats.samples = samples;
        stats.set_bytes(
            image.bytes() + band_scratch_bytes::<DepthKey>(scene.pixel_count(), chunk),
            scene.pixel_count(),
        );
        Rendered { image, stats }
    }
}

/// Bytes of a plain z-buffer of `pixels` pixels: a colour (12 bytes) and a [`DepthKey`] (8)
/// per pixel — the baseline that methods' memory is measured against.
pub fn plain_zbuffer_bytes(pixels: usize) -> usize {
    pixels * (std::mem::size_of::<crate::scene::Rgb>() + std::mem::size_of::<DepthKey>())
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

/// Pixel rows per band of the banded renderers (point, supersample, scanline). Fixed, so that
/// the work split — and with it every floating-point sum — is the same for any thread count.
pub const BAND_ROWS: u32 = 64;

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
    fn keys_order_by_depth_then_id() {
        assert!(DepthKey::new(0.25, 9) < DepthKey::new(0.5, 0));
        assert!(DepthKey::new(0.5, 1) < DepthKey::new(0.5, 2));
        assert!(DepthKey::new(-1e-12, 5) < DepthKey::new(0.0, 0));
        assert!(DepthKey::new(-0.5, 5) < DepthKey::new(-1e-12, 0));
        assert!(DepthKey::new(1.0, u32::MAX - 1) < DepthKey::BACKGROUND);
        assert_eq!(DepthKey::new(0.3, 7).polygon(), Some(7));
        assert_eq!(DepthKey::BACKGROUND.polygon(), None);
    }

    #[test]
    fn square_colours_exactly_its_pixel_centres() {
        let mut scene = ScreenScene::new(6, 5, Vec3::ZERO);
        let pts = [(1.2, 1.0), (4.5, 1.0), (4.5, 3.7), (1.2, 3.7)].map(|(x, y)| DVec2::new(x, y));
        scene.push_flat(&pts, 0.5, Vec3::ONE).unwrap();
        let out = PointSampler.render(&scene, Filter::Box);
        for j in 0..5 {
            for i in 0..6 {
                // Centres with 1.2 ≤ x < 4.5 and 1.0 ≤ y < 3.7: columns 1..4, rows 1..4.
                let inside = (1..4).contains(&i) && (1..4).contains(&j);
                assert_eq!(
                    out.image.get(i, j),
                    if inside { Vec3::ONE } else { Vec3::ZERO }
                );
            }
        }
        assert_eq!(out.stats.samples, 9);
        assert_eq!(out.stats.bytes, 30 * 20);
        assert_eq!(out.stats.phases[0].name, "draw");
    }
}
