//! Point sampling: Crow's conventional tiler (Fig. 10–11) with a z-buffer — one sample at each
//! pixel centre `(i + ½, j + ½)`, the colour of the nearest polygon there, the background where
//! none is. This is the aliased baseline every other method is measured against.
//!
//! Each polygon is walked by [`super::edges::walk`] over the pixel-centre lattice with the top-left
//! fill rule, its depth and colour planes evaluated per sample by the [`ShaderInterpolator`],
//! into the z-buffer bands of [`super::bands`]: nearer wins, and **equal depths go to the
//! polygon first in the tie order** ([`super::ties`]) whatever the drawing order (DESIGN §1).
//! The image is therefore independent of the order of `ScreenScene::polygons`.
//!
//! The filter argument is ignored: a point sampler takes the scene's value at the pixel centre
//! and nothing else, which is reconstruction with an impulse — there is no prefilter to apply.
//! (For the smooth interior of a surface this is exact for any symmetric filter, DESIGN §6.)
//!
//! **Parallel bands** ([`super::bands`]): polygons are binned by the bands of [`BAND_ROWS`]
//! pixel rows their vertical extent reaches, and the bands are drawn in parallel, each into its
//! own rows of the image and its scratch keys. A sample's value and its depth test do not
//! depend on the band, the order or the thread, so the image is bit-identical for any thread
//! count and for any band height ([`PointSampler::render_banded`]).
//!
//! Stats: `samples` counts depth tests (samples covered by some polygon, summed over polygons);
//! `bytes` is the colour buffer (12 bytes per pixel, it is the output image) plus one band of
//! keys (8 bytes per pixel of a band) for each thread drawing: a band's keys are needed only
//! while it is drawn, so each band is drawn into reused scratch rows instead of a whole-image
//! key buffer, whose fresh pages (a page fault per 4 KiB, [`crate::buffer`]) cost more than
//! the writes to them. One phase, `draw`, which includes filling the colour buffer (in
//! parallel).

use rayon::prelude::*;

use super::bands::{BAND_ROWS, Bands, DepthKey, ZBand, band_scratch_bytes, bin_by_band};
use super::edges::{SampleLattice, ShaderInterpolator};
use super::{RenderStats, Rendered, Renderer};
use crate::filter::Filter;
use crate::geometry::ScreenScene;
use crate::imaging::LinearImage;
use crate::texture::surface::Lookup;

/// One sample at each pixel centre.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointSampler;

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
        let bands = Bands::new(scene.height, band_rows, scene.width as usize);
        let (image, samples) = stats.time("draw", || {
            let mut image = LinearImage::filled(scene.width, scene.height, scene.background);
            let bins = bin_by_band(scene, bands.band_rows(), 1.0);
            let samples = bands.draw(
                image.pixels.par_chunks_mut(bands.chunk()),
                &bins,
                Vec::new,
                |scratch, rows, polygons, pixels| {
                    ZBand::new(&scene.polygons, scratch, pixels.len())
                        .draw_centres::<ShaderInterpolator>(
                            &lattice,
                            rows,
                            polygons,
                            pixels,
                            Lookup::for_samples(1),
                        )
                },
            );
            (image, samples)
        });
        stats.samples = samples;
        stats.set_bytes(
            image.bytes() + band_scratch_bytes::<DepthKey>(scene.pixel_count(), bands.chunk()),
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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, Vec3};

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
