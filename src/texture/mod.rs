//! Textures: a linear RGBA image with a sampler's wrap modes, and the four ways a pixel looks
//! it up — at a point (`nearest`, `bilinear`) or over its footprint in texture space (Crow's
//! summed-area table, [`sat`]; trilinear mip-mapping, [`mip`], as the comparison).
//!
//! Coordinates follow glTF: `uv = (0, 0)` is the top-left corner of the image, `(1, 1)` the
//! bottom-right; in texel units `s = u·W`, `t = v·H`, and texel `(i, j)` covers
//! `[i, i+1] × [j, j+1]` with its value at the centre `(i + ½, j + ½)`, like a pixel
//! (DESIGN §1). Outside the image the [`Wrap`] modes of each axis extend it.
//!
//! The texture's continuous reconstruction is **bilinear**: the tensor product of hat
//! functions of half-width one texel centred on the texels. `bilinear` evaluates it at a
//! point; `sat` integrates it exactly over an axis-aligned box (the footprint's bounding box in
//! texture space) with Crow's summed-area table (Crow 1984, "Summed-Area Tables for Texture
//! Mapping"); `mip` is Williams' pyramid of 2×2 box averages with bilinear lookups in the two
//! levels nearest to the footprint's size, blended linearly.

pub mod mip;
pub mod sat;
pub mod surface;

use std::fmt;
use std::str::FromStr;
use std::sync::OnceLock;

use glam::{DVec2, Vec4};

/// How texture coordinates outside `[0, 1]` map into the image, per axis (glTF sampler
/// `wrapS`/`wrapT`; glTF's default is [`Wrap::Repeat`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    /// The image tiles the plane.
    #[default]
    Repeat,
    /// The image tiles the plane, every other copy mirrored.
    MirroredRepeat,
    /// The border texels extend forever.
    ClampToEdge,
}

impl Wrap {
    /// The texel index that index `i` of the extended image shows, for an axis of `n ≥ 1`
    /// texels.
    #[inline]
    pub fn texel(self, i: i64, n: i64) -> usize {
        let k = match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::MirroredRepeat => {
                let r = i.rem_euclid(2 * n);
                if r < n { r } else { 2 * n - 1 - r }
            }
            Wrap::ClampToEdge => i.clamp(0, n - 1),
        };
        k as usize
    }
}

/// Which lookup a pixel makes in a texture: the `texture=` knob. The default is
/// [`TextureFilter::Sat`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum TextureFilter {
    /// The exact average of the bilinear reconstruction over the bounding box of the pixel's
    /// footprint in texture space, by a summed-area table (Crow 1984).
    #[default]
    Sat,
    /// Trilinear mip-mapping (Williams 1983): bilinear in the two pyramid levels nearest to
    /// the footprint's longer axis, blended.
    Mip,
    /// The bilinear reconstruction at the footprint's centre (aliases when minified).
    Bilinear,
    /// The texel under the footprint's centre (aliases, and shows texels when magnified).
    Nearest,
}

impl TextureFilter {
    /// Every filter, in the order of the knob's help.
    pub const ALL: [TextureFilter; 4] = [
        TextureFilter::Sat,
        TextureFilter::Mip,
        TextureFilter::Bilinear,
        TextureFilter::Nearest,
    ];
}

impl fmt::Display for TextureFilter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TextureFilter::Sat => "sat",
            TextureFilter::Mip => "mip",
            TextureFilter::Bilinear => "bilinear",
            TextureFilter::Nearest => "nearest",
        })
    }
}

impl FromStr for TextureFilter {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TextureFilter::ALL
            .into_iter()
            .find(|f| f.to_string() == s)
            .ok_or_else(|| {
                format!("unknown texture filter `{s}` (expected sat, mip, bilinear or nearest)")
            })
    }
}

/// Where a pixel's filter footprint lands in texture space: the parallelogram
/// `uv + a·axis_x + b·axis_y`, `a, b ∈ [−1, 1]`. For a pixel footprint of half-width `r`
/// pixels, `axis_x = r·∂uv/∂x` and `axis_y = r·∂uv/∂y` (the Jacobian of the texture mapping
/// at the centre).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Footprint {
    /// Texture coordinates at the centre.
    pub uv: DVec2,
    /// Half of the footprint along screen x, in uv units.
    pub axis_x: DVec2,
    /// Half of the footprint along screen y, in uv units.
    pub axis_y: DVec2,
}

impl Footprint {
    /// A footprint of no extent at `uv`.
    pub fn point(uv: DVec2) -> Self {
        Self {
            uv,
            ..Self::default()
        }
    }
}

/// A texture: linear RGBA texels (row-major, row 0 at `v = 0`) and the wrap mode of each
/// axis. The prefiltered tables are built on first use and kept.
pub struct Texture {
    width: u32,
    height: u32,
    texels: Vec<Vec4>,
    wrap: [Wrap; 2],
    sat: OnceLock<sat::SummedArea>,
    mip: OnceLock<mip::MipChain>,
}

impl Clone for Texture {
    fn clone(&self) -> Self {
        Self {
            width: self.width,
            height: self.height,
            texels: self.texels.clone(),
            wrap: self.wrap,
            sat: OnceLock::new(),
            mip: OnceLock::new(),
        }
    }
}

/// The size and wrap modes, not the texels.
impl fmt::Debug for Texture {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Texture")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("wrap", &self.wrap)
            .finish_non_exhaustive()
    }
}

impl PartialEq for Texture {
    fn eq(&self, other: &Self) -> bool {
        (self.width, self.height, self.wrap) == (other.width, other.height, other.wrap)
            && self.texels == other.texels
    }
}

/// A texture whose texel count does not match its size, or whose size is zero.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("a {width}x{height} texture needs {needed} texels, got {got}")]
pub struct TextureSizeError {
    pub width: u32,
    pub height: u32,
    pub needed: u64,
    pub got: usize,
}

impl Texture {
    /// A texture of `width × height` linear RGBA texels with wrap modes `[s, t]`.
    pub fn new(
        width: u32,
        height: u32,
        texels: Vec<Vec4>,
        wrap: [Wrap; 2],
    ) -> Result<Self, TextureSizeError> {
        let needed = u64::from(width) * u64::from(height);
        if needed == 0 || needed != texels.len() as u64 {
            return Err(TextureSizeError {
                width,
                height,
                needed,
                got: texels.len(),
            });
        }
        Ok(Self {
            width,
            height,
            texels,
            wrap,
            sat: OnceLock::new(),
            mip: OnceLock::new(),
        })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// Wrap modes of the `s` (u) and `t` (v) axes.
    pub fn wrap(&self) -> [Wrap; 2] {
        self.wrap
    }

    /// The texels, row-major.
    pub fn texels(&self) -> &[Vec4] {
        &self.texels
    }

    /// Bytes held: the texels and whichever prefiltered tables have been built.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.texels.as_slice())
            + self.sat.get().map_or(0, sat::SummedArea::bytes)
            + self.mip.get().map_or(0, mip::MipChain::bytes)
    }

    /// Bytes a lookup by `filter` reads: the texels, and the summed-area table (`sat`) or the
    /// mip pyramid (`mip`) where it has been built.
    pub fn bytes_for(&self, filter: TextureFilter) -> usize {
        std::mem::size_of_val(self.texels.as_slice())
            + match filter {
                TextureFilter::Sat => self.sat.get().map_or(0, sat::SummedArea::bytes),
                TextureFilter::Mip => self.mip.get().map_or(0, mip::MipChain::bytes),
                TextureFilter::Bilinear | TextureFilter::Nearest => 0,
            }
    }

    /// The texel shown at index `(i, j)` of the extended (wrapped) image.
    #[inline]
    pub fn texel(&self, i: i64, j: i64) -> Vec4 {
        let x = self.wrap[0].texel(i, i64::from(self.width));
        let y = self.wrap[1].texel(j, i64::from(self.height));
        self.texels[y * self.width as usize + x]
    }

    /// `uv` in texel units.
    #[inline]
    fn to_texels(&self, uv: DVec2) -> DVec2 {
        DVec2::new(uv.x * f64::from(self.width), uv.y * f64::from(self.height))
    }

    /// The texel under `uv`.
    pub fn nearest(&self, uv: DVec2) -> Vec4 {
        let s = self.to_texels(uv);
        self.texel(floor_index(s.x), floor_index(s.y))
    }

    /// The bilinear reconstruction at `uv`.
    pub fn bilinear(&self, uv: DVec2) -> Vec4 {
        bilinear_at(self.to_texels(uv), |i, j| self.texel(i, j))
    }

    /// The summed-area table, built on first use.
    pub fn summed_area(&self) -> &sat::SummedArea {
        self.sat.get_or_init(|| sat::SummedArea::new(self))
    }

    /// The mip pyramid, built on first use.
    pub fn mip_chain(&self) -> &mip::MipChain {
        self.mip.get_or_init(|| mip::MipChain::new(self))
    }

    /// The bounding box of `footprint` in texel units, `(min, max)`.
    pub fn texel_box(&self, footprint: &Footprint) -> (DVec2, DVec2) {
        let c = self.to_texels(footprint.uv);
        let h = self.to_texels(footprint.axis_x.abs() + footprint.axis_y.abs());
        (c - h, c + h)
    }

    /// The texture as `filter` sees it over `footprint`.
    pub fn filtered(&self, filter: TextureFilter, footprint: &Footprint) -> Vec4 {
        match filter {
            TextureFilter::Nearest => self.nearest(footprint.uv),
            TextureFilter::Bilinear => self.bilinear(footprint.uv),
            TextureFilter::Sat => {
                let (lo, hi) = self.texel_box(footprint);
                self.summed_area().box_average(self, lo, hi)
            }
            TextureFilter::Mip => self.mip_chain().trilinear(self, footprint),
        }
    }
}

/// `floor(x)` as an index, saturating far outside any image (NaN → 0).
#[inline]
pub(crate) fn floor_index(x: f64) -> i64 {
    // `as` saturates; the wrap modes take any i64.
    x.floor() as i64
}

/// The bilinear reconstruction at texel position `s` of the texels `texel(i, j)`.
#[inline]
pub(crate) fn bilinear_at(s: DVec2, texel: impl Fn(i64, i64) -> Vec4) -> Vec4 {
    let p = s - DVec2::splat(0.5);
    let (i, j) = (floor_index(p.x), floor_index(p.y));
    let fx = (p.x - p.x.floor()) as f32;
    let fy = (p.y - p.y.floor()) as f32;
    let top = texel(i, j) * (1.0 - fx) + texel(i + 1, j) * fx;
    let bottom = texel(i, j + 1) * (1.0 - fx) + texel(i + 1, j + 1) * fx;
    top * (1.0 - fy) + bottom * fy
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A `w × h` texture of texels from `f(i, j)`.
    pub(crate) fn texture(
        w: u32,
        h: u32,
        wrap: [Wrap; 2],
        f: impl Fn(u32, u32) -> Vec4,
    ) -> Texture {
        let texels = (0..h)
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .map(|(i, j)| f(i, j))
            .collect();
        Texture::new(w, h, texels, wrap).unwrap()
    }

    #[test]
    fn wrap_modes_extend_an_axis_as_gltf_says() {
        let n = 3;
        let row = |w: Wrap| (-4..7).map(|i| w.texel(i, n)).collect::<Vec<_>>();
        assert_eq!(row(Wrap::Repeat), [2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0]);
        assert_eq!(row(Wrap::MirroredRepeat), [2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0]);
        assert_eq!(row(Wrap::ClampToEdge), [0, 0, 0, 0, 0, 1, 2, 2, 2, 2, 2]);
    }

    #[test]
    fn point_lookups_hit_texel_centres_and_interpolate_between() {
        let t = texture(4, 2, [Wrap::ClampToEdge; 2], |i, j| {
            Vec4::splat((i + 10 * j) as f32)
        });
        // Texel (1, 1) centre at s = 1.5, t = 1.5 → uv (1.5/4, 1.5/2).
        let centre = DVec2::new(1.5 / 4.0, 1.5 / 2.0);
        assert_eq!(t.nearest(centre), Vec4::splat(11.0));
        assert_eq!(t.bilinear(centre), Vec4::splat(11.0));
        // Halfway between texels (1, 0) and (2, 0).
        let between = DVec2::new(2.0 / 4.0, 0.5 / 2.0);
        assert_eq!(t.bilinear(between), Vec4::splat(1.5));
        assert_eq!(t.nearest(between), Vec4::splat(2.0));
    }

    #[test]
    fn filters_parse_and_print() {
        for f in TextureFilter::ALL {
            assert_eq!(f.to_string().parse::<TextureFilter>(), Ok(f));
        }
        assert_eq!(TextureFilter::default(), TextureFilter::Sat);
        assert!("trilinear".parse::<TextureFilter>().is_err());
    }

    #[test]
    fn a_size_that_does_not_match_the_texels_is_refused() {
        assert!(Texture::new(2, 2, vec![Vec4::ONE; 3], [Wrap::Repeat; 2]).is_err());
        assert!(Texture::new(0, 2, vec![], [Wrap::Repeat; 2]).is_err());
    }
}
