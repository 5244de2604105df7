//! Trilinear mip-mapping (Williams 1983), the comparison for the summed-area table: a pyramid
//! whose level `k + 1` averages 2×2 texels of level `k` (an odd last row or column averages
//! what it has), down to 1×1. A footprint picks the level `λ = log₂ D`, `D` the length in
//! texels of the footprint's longer axis (the full width, both halves), and blends the
//! bilinear lookups of levels `⌊λ⌋` and `⌊λ⌋ + 1`. Isotropic by construction: an anisotropic
//! footprint (a plane seen at a grazing angle) is blurred to its longer axis.

use glam::{DVec2, Vec4};

use super::{Footprint, Texture, bilinear_at};

/// One level above the base: its size and texels.
#[derive(Debug, Clone)]
struct Level {
    width: u32,
    height: u32,
    texels: Vec<Vec4>,
}

/// The levels above the base texture (level 0 is the texture itself).
#[derive(Debug, Clone)]
pub struct MipChain {
    levels: Vec<Level>,
}

impl MipChain {
    /// Builds the pyramid of `texture`.
    pub fn new(texture: &Texture) -> Self {
        let mut levels: Vec<Level> = Vec::new();
        let (mut w, mut h) = (texture.width(), texture.height());
        while w > 1 || h > 1 {
            let src = levels
                .last()
                .map_or(texture.texels(), |l| l.texels.as_slice());
            let (nw, nh) = (w.div_ceil(2), h.div_ceil(2));
            let mut texels = Vec::with_capacity(nw as usize * nh as usize);
            for j in 0..nh {
                for i in 0..nw {
                    let mut sum = Vec4::ZERO;
                    let mut n = 0.0;
                    for y in (2 * j)..(2 * j + 2).min(h) {
                        for x in (2 * i)..(2 * i + 2).min(w) {
                            sum += src[(y * w + x) as usize];
                            n += 1.0;
                        }
                    }
                    texels.push(sum / n);
                }
            }
            levels.push(Level {
                width: nw,
                height: nh,
                texels,
            });
            (w, h) = (nw, nh);
        }
        Self { levels }
    }

    /// Bytes held (the levels above the base).
    pub fn bytes(&self) -> usize {
        self.levels
            .iter()
            .map(|l| std::mem::size_of_val(l.texels.as_slice()))
            .sum()
    }

    /// Number of levels, the base included.
    pub fn level_count(&self) -> usize {
        self.levels.len() + 1
    }

    /// The bilinear lookup at `uv` in level `k` (0 = the texture).
    pub fn bilinear(&self, texture: &Texture, k: usize, uv: DVec2) -> Vec4 {
        if k == 0 {
            return texture.bilinear(uv);
        }
        let level = &self.levels[k - 1];
        let (w, h) = (i64::from(level.width), i64::from(level.height));
        let [ws, wt] = texture.wrap();
        let s = DVec2::new(uv.x * w as f64, uv.y * h as f64);
        bilinear_at(s, |i, j| {
            let (x, y) = (ws.texel(i, w), wt.texel(j, h));
            level.texels[y * w as usize + x]
        })
    }

    /// The level of detail `λ` of `footprint`: `log₂` of its longer axis in texels.
    pub fn level_of_detail(texture: &Texture, footprint: &Footprint) -> f64 {
        let size = DVec2::new(f64::from(texture.width()), f64::from(texture.height()));
        let d = 2.0
            * (footprint.axis_x * size)
                .length()
                .max((footprint.axis_y * size).length());
        d.log2()
    }

    /// The trilinear lookup of `footprint`.
    pub fn trilinear(&self, texture: &Texture, footprint: &Footprint) -> Vec4 {
        let lambda = Self::level_of_detail(texture, footprint);
        let top = (self.level_count() - 1) as f64;
        // NaN (a footprint of no extent gives −∞, fine) falls to the base level.
        let lambda = if lambda.is_nan() {
            0.0
        } else {
            lambda.clamp(0.0, top)
        };
        let k = lambda.floor() as usize;
        let f = (lambda - k as f64) as f32;
        let lower = self.bilinear(texture, k, footprint.uv);
        if f == 0.0 {
            return lower;
        }
        let upper = self.bilinear(texture, k + 1, footprint.uv);
        lower * (1.0 - f) + upper * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::Wrap;
    use crate::texture::tests::texture;

    #[test]
    fn levels_halve_down_to_one_texel_holding_the_mean() {
        let t = texture(6, 3, [Wrap::Repeat; 2], |i, j| {
            Vec4::splat((i * 3 + j) as f32)
        });
        let chain = MipChain::new(&t);
        let sizes: Vec<_> = chain.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(3, 2), (2, 1), (1, 1)]);
        // Level 1 texel (0, 0) averages texels (0..2, 0..2).
        assert_eq!(
            chain.levels[0].texels[0],
            Vec4::splat((0.0 + 1.0 + 3.0 + 4.0) / 4.0)
        );
        // A power-of-two texture's top level is its exact mean.
        let t = texture(8, 4, [Wrap::Repeat; 2], |i, j| {
            Vec4::splat((i * i + j) as f32)
        });
        let mean = t.texels().iter().copied().sum::<Vec4>() / 32.0;
        let top = MipChain::new(&t).levels.last().unwrap().texels[0];
        assert!((top - mean).abs().max_element() < 1e-5);
    }

    #[test]
    fn a_footprint_picks_the_level_of_its_size() {
        let t = texture(64, 64, [Wrap::Repeat; 2], |i, j| {
            Vec4::splat(((i + j) % 2) as f32)
        });
        let chain = MipChain::new(&t);
        // One texel per pixel: level 0, the checkerboard itself at a texel centre.
        let one = Footprint {
            uv: DVec2::splat(0.5 / 64.0),
            axis_x: DVec2::new(0.5 / 64.0, 0.0),
            axis_y: DVec2::new(0.0, 0.5 / 64.0),
        };
        assert_eq!(MipChain::level_of_detail(&t, &one), 0.0);
        assert_eq!(chain.trilinear(&t, &one), Vec4::ZERO);
        // Four texels per pixel: level 2, where the checkerboard is a flat 1/2.
        let four = Footprint {
            axis_x: one.axis_x * 4.0,
            axis_y: one.axis_y * 4.0,
            ..one
        };
        assert_eq!(MipChain::level_of_detail(&t, &four), 2.0);
        assert!(
            (chain.trilinear(&t, &four) - Vec4::splat(0.5))
                .abs()
                .max_element()
                < 1e-6
        );
    }
}
