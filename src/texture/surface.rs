//! A polygon's textures on the screen, and the one place where every method asks a polygon for
//! its colour at a point: [`ScreenPolygon::color_at`] (or [`ScreenPolygon::textured`] when a
//! method has already interpolated the colour plane there).
//!
//! Texture coordinates are perspective-correct: after the perspective divide `u/w`, `v/w` and
//! `1/w` are affine functions of the pixel position over a planar polygon, so a
//! [`TextureMap`] keeps three [`Plane`]s `U`, `V`, `Q` and gives `uv = (U/Q, V/Q)`; its
//! Jacobian `∂uv/∂(x, y) = (∇U − uv ∇Q)/Q` turns a pixel's filter footprint into the
//! parallelogram of [`Footprint`] in texture space. Orthographic views have `Q = 1`.
//!
//! The colour of a textured polygon is `plane · base + emissive · emission`, with `plane` the
//! polygon's colour plane (base colour factor × vertex colour, lit at the vertices), `base`
//! the base-colour texture's filtered RGB (1 without one) and `emission` the emissive
//! texture's (1 without one). A polygon without textures keeps its emission in its colour
//! plane instead.

use std::sync::{Arc, OnceLock};

use glam::{DVec2, Vec3, Vec4};

use super::{Footprint, Texture, TextureFilter};
use crate::filter::Filter;
use crate::geometry::{Plane, ScreenPolygon, ScreenScene};
use crate::scene::Rgb;

/// Most strips [`TextureFilter::Sat`] cuts a pixel's footprint into.
pub const MAX_STRIPS: usize = 16;

/// Texture coordinates over the screen, `uv = (U/Q, V/Q)`, and the texture they index.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureMap {
    pub texture: Arc<Texture>,
    pub u: Plane,
    pub v: Plane,
    pub q: Plane,
}

impl TextureMap {
    /// The footprint in texture space of a square of half-width `radius` pixels centred at
    /// `(x, y)`: the centre's `uv` and the Jacobian's columns times `radius`.
    #[inline]
    pub fn footprint(&self, x: f64, y: f64, radius: f64) -> Footprint {
        self.footprint_of(x, y, DVec2::splat(radius))
    }

    /// The footprint of a rectangle of half-widths `half` pixels centred at `(x, y)`.
    #[inline]
    fn footprint_of(&self, x: f64, y: f64, half: DVec2) -> Footprint {
        let q = self.q.at(x, y);
        let uv = DVec2::new(self.u.at(x, y), self.v.at(x, y)) / q;
        let axis = |du: f64, dv: f64, dq: f64, r: f64| (DVec2::new(du, dv) - uv * dq) * (r / q);
        Footprint {
            uv,
            axis_x: axis(self.u.a, self.v.a, self.q.a, half.x),
            axis_y: axis(self.u.b, self.v.b, self.q.b, half.y),
        }
    }

    /// The summed-area average over the footprint of the square of half-width `radius` at
    /// `(x, y)`, the square cut into `n` equal strips across the screen axis whose image in
    /// texture space is longer: one box per strip, each the bounding box of its strip's own
    /// footprint (Jacobian at the strip's centre). A single box bounds a sheared footprint
    /// (a plane seen at a grazing angle away from the view's centre) by up to many times
    /// its area and blurs accordingly; `n` is the ratio of the two, at most [`MAX_STRIPS`],
    /// so that each strip's box is at most about its strip's area, and the centres follow
    /// the perspective mapping instead of its tangent at the pixel's centre.
    fn sat_strips(&self, x: f64, y: f64, radius: f64) -> Vec4 {
        let t = &self.texture;
        let f = self.footprint(x, y, radius);
        let size = DVec2::new(f64::from(t.width()), f64::from(t.height()));
        let (ax, ay) = (f.axis_x * size, f.axis_y * size);
        let bounds = (ax.x.abs() + ay.x.abs()) * (ax.y.abs() + ay.y.abs());
        let area = ax.perp_dot(ay).abs();
        let ratio = bounds / area;
        let n = if ratio.is_finite() {
            (ratio.ceil() as usize).clamp(1, MAX_STRIPS)
        } else {
            1
        };
        if n == 1 {
            return t.filtered(TextureFilter::Sat, &f);
        }
        let across_y = ay.length_squared() >= ax.length_squared();
        let step = 2.0 * radius / n as f64;
        let mut sum = Vec4::ZERO;
        for k in 0..n {
            let offset = -radius + (k as f64 + 0.5) * step;
            let (cx, cy, half) = if across_y {
                (x, y + offset, DVec2::new(radius, 0.5 * step))
            } else {
                (x + offset, y, DVec2::new(0.5 * step, radius))
            };
            sum += t.filtered(TextureFilter::Sat, &self.footprint_of(cx, cy, half));
        }
        sum / n as f32
    }

    /// True when every plane is finite.
    pub fn is_finite(&self) -> bool {
        [self.u, self.v, self.q]
            .iter()
            .all(|p| p.a.is_finite() && p.b.is_finite() && p.c.is_finite())
    }
}

/// The textures of one screen polygon.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceTextures {
    /// The lookup every method makes (the `--texture` knob).
    pub filter: TextureFilter,
    /// glTF `baseColorTexture`: multiplies the colour plane.
    pub base: Option<TextureMap>,
    /// Linear RGB emission (`emissiveFactor` × strength), added after the base.
    pub emissive: Rgb,
    /// glTF `emissiveTexture`: multiplies `emissive`.
    pub emission: Option<TextureMap>,
}

/// How a method looks a texture up at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lookup {
    /// The polygon's [`TextureFilter`] over the footprint of a square of this half-width, in
    /// pixels, around the point.
    Footprint(f64),
    /// The texture's continuous (bilinear) reconstruction at the point, whatever the filter:
    /// what the reference integrates.
    Exact,
}

impl Lookup {
    /// The footprint a prefiltering method gives a pixel filtered by `filter`: the box of the
    /// same variance as the kernel (`r = √3 σ`; 0.5 for the box filter), because the texture
    /// filters average over boxes.
    pub fn for_filter(filter: Filter) -> Self {
        static RADII: [OnceLock<f64>; Filter::ALL.len()] = [const { OnceLock::new() }; _];
        let k = Filter::ALL.iter().position(|&f| f == filter).unwrap_or(0);
        Lookup::Footprint(*RADII[k].get_or_init(|| {
            let r = filter.radius();
            // Midpoint rule on the kernel's support: the variance to ~1e-7, ample for a size.
            let n = 4096;
            let (mut m0, mut m2) = (0.0, 0.0);
            for k in 0..n {
                let t = -r + 2.0 * r * (k as f64 + 0.5) / n as f64;
                let h = filter.eval(t);
                m0 += h;
                m2 += h * t * t;
            }
            (3.0 * (m2 / m0).max(0.0)).sqrt()
        }))
    }

    /// The footprint of one sample of a lattice with `samples_per_pixel` samples per pixel:
    /// the box of its share of the pixel.
    pub fn for_samples(samples_per_pixel: usize) -> Self {
        Lookup::Footprint(0.5 / (samples_per_pixel.max(1) as f64).sqrt())
    }
}

impl SurfaceTextures {
    /// `plane · base + emissive · emission` at `(x, y)`, with `plane` the colour plane's
    /// value there.
    pub fn shade(&self, plane: Rgb, x: f64, y: f64, lookup: Lookup) -> Rgb {
        let look = |map: &Option<TextureMap>| -> Vec3 {
            map.as_ref().map_or(Vec3::ONE, |m| {
                let texel = match lookup {
                    Lookup::Footprint(r) if self.filter == TextureFilter::Sat => {
                        m.sat_strips(x, y, r)
                    }
                    Lookup::Footprint(r) => m.texture.filtered(self.filter, &m.footprint(x, y, r)),
                    Lookup::Exact => m.texture.bilinear(m.footprint(x, y, 0.0).uv),
                };
                texel.truncate()
            })
        };
        plane * look(&self.base) + self.emissive * look(&self.emission)
    }

    /// Every texture map.
    pub fn maps(&self) -> impl Iterator<Item = &TextureMap> {
        self.base.iter().chain(self.emission.iter())
    }
}

impl ScreenScene {
    /// Bytes held by the textures the polygons use (each texture once): texels and the
    /// prefiltered table their lookup reads, once built ([`Texture::bytes_for`]).
    pub fn texture_bytes(&self) -> usize {
        let mut seen: Vec<*const Texture> = Vec::new();
        let mut bytes = 0;
        for t in self.polygons.iter().filter_map(|p| p.textures.as_deref()) {
            for m in t.maps() {
                let ptr = Arc::as_ptr(&m.texture);
                if !seen.contains(&ptr) {
                    seen.push(ptr);
                    bytes += m.texture.bytes_for(t.filter);
                }
            }
        }
        bytes
    }
}

impl ScreenPolygon {
    /// The polygon's colour at `(x, y)`, its textures looked up by `lookup`: the colour plane
    /// alone for an untextured polygon.
    #[inline]
    pub fn color_at(&self, x: f64, y: f64, lookup: Lookup) -> Rgb {
        self.textured(self.color.at(x, y), x, y, lookup)
    }

    /// [`ScreenPolygon::color_at`] given the colour plane's value `plane` at `(x, y)` (as a
    /// method's interpolator computed it): `plane` itself for an untextured polygon.
    #[inline]
    pub fn textured(&self, plane: Rgb, x: f64, y: f64, lookup: Lookup) -> Rgb {
        match &self.textures {
            None => plane,
            Some(t) => t.shade(plane, x, y, lookup),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::Wrap;
    use crate::texture::tests::texture;
    use glam::Vec4;

    #[test]
    fn the_box_footprint_of_each_filter_has_the_kernels_variance() {
        let r = |f| match Lookup::for_filter(f) {
            Lookup::Footprint(r) => r,
            Lookup::Exact => unreachable!(),
        };
        assert!((r(Filter::Box) - 0.5).abs() < 1e-6);
        // The tent of half-width a has variance a²/6.
        let a = Filter::Tent2.radius();
        assert!((r(Filter::Tent2) - (a * a / 2.0).sqrt()).abs() < 1e-6);
        assert_eq!(Lookup::for_samples(16), Lookup::Footprint(0.125));
    }

    #[test]
    fn a_perspective_map_has_the_jacobian_of_its_ratio() {
        let t = Arc::new(texture(2, 2, [Wrap::Repeat; 2], |_, _| Vec4::ONE));
        let p = |a, b, c| Plane { a, b, c };
        let map = TextureMap {
            texture: t,
            u: p(0.3, 0.1, 0.2),
            v: p(-0.2, 0.5, 0.1),
            q: p(0.05, 0.02, 1.0),
        };
        let (x, y, h) = (3.0, 2.0, 1e-6);
        let uv = |x, y| map.footprint(x, y, 0.0).uv;
        let f = map.footprint(x, y, 2.0);
        let dx = (uv(x + h, y) - uv(x - h, y)) / (2.0 * h);
        let dy = (uv(x, y + h) - uv(x, y - h)) / (2.0 * h);
        assert!((f.axis_x - 2.0 * dx).abs().max_element() < 1e-8);
        assert!((f.axis_y - 2.0 * dy).abs().max_element() < 1e-8);
    }
}
