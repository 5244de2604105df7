//! Point sampling: Crow's conventional tiler (Fig. 10–11) with a z-buffer — one sample at each
//! pixel centre `(i + ½, j + ½)`, the colour of the nearest polygon there, the background where
//! none is. This is the aliased baseline every other method is measured against.
//!
//! Each polygon is walked by [`edges::walk`](super::edges::walk) over the pixel-centre lattice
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
//! Stats: `samples` counts depth tests (samples covered by some polygon, summed over polygons);
//! `bytes` is the colour buffer (12 bytes per pixel, it is the output image) plus the key
//! buffer (8 bytes per pixel); one phase, `draw`.

use super::edges::{self, SampleLattice, ShaderInterpolator};
use super::{RenderStats, Rendered, Renderer};
use crate::filter::Filter;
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
        let bits = (z as f32).to_bits();
        let ordered = if bits & 0x8000_0000 != 0 {
            !bits
        } else {
            bits | 0x8000_0000
        };
        DepthKey((u64::from(ordered) << 32) | u64::from(id))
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
        let mut stats = RenderStats::named(self.label());
        let lattice = SampleLattice::pixel_centres(scene.width, scene.height);
        let mut image = LinearImage::filled(scene.width, scene.height, scene.background);
        let mut keys = vec![DepthKey::BACKGROUND; lattice.len()];
        let width = scene.width as usize;
        let samples = stats.time("draw", || {
            let mut samples = 0u64;
            for poly in &scene.polygons {
                let shader = ShaderInterpolator::new(poly, &lattice);
                edges::walk(poly, &lattice, |span| {
                    samples += u64::from(span.len());
                    let row = span.row as usize * width;
                    shader.shade(span, |m, z, color| {
                        let i = row + m as usize;
                        let key = DepthKey::new(z, poly.id);
                        if key < keys[i] {
                            keys[i] = key;
                            image.pixels[i] = color;
                        }
                    });
                });
            }
            samples
        });
        stats.samples = samples;
        stats.set_bytes(
            image.bytes() + keys.len() * std::mem::size_of::<DepthKey>(),
            scene.pixel_count(),
        );
        Rendered { image, stats }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, Vec3};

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
