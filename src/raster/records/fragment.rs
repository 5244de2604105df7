//! A fragment: what one polygon leaves at one tagged pixel (DESIGN §7, "Draw"), in the two
//! forms the records method holds it.
//!
//! - [`Fragment`] is what a record stores: only what is the fragment's own — its depth at the
//!   pixel centre, its filtered coverage `F` (§5), its polygon (the index of the polygon's
//!   [setup](super::setup)) and flags — 16 bytes. Everything that belongs to the polygon
//!   (depth slopes, tie key, colour plane, surface, edges) is read from the setup, once per
//!   polygon for the whole image.
//! - [`Layer`] is what the resolve reads: a kept fragment with the polygon's data filled in
//!   at the record's pixel, built in the resolve's scratch for one record at a time. Where
//!   the polygon's colour varies (Gouraud, vertex colours, lighting) it also carries the
//!   colour's gradient and the fragment's filtered first moments `M = ∫H·(p − c)` about the
//!   pixel centre (DESIGN §7, "Shading"), taken when the layer is built: a visible part of
//!   weight `w` and moment `m` then contributes `c(c)·w + ∇c·m` ([`Layer::shade`]), exact for
//!   the affine colour. Only kept fragments of records that are resolved pay for them, and
//!   the stored fragment stays 16 bytes.
//!
//! Also the order of fragments in a record and the tail's order-independent sums.

use glam::{DVec2, Vec3};

use crate::ordered::ordered_bits;

/// The polygon contains the whole filter footprint (`F` is the kernel's full weight).
pub const FULL: u32 = 1;

/// One polygon's contribution to one record, as stored.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fragment {
    /// Depth at the pixel centre.
    pub depth: f32,
    /// Filtered coverage `F` of the polygon at this pixel.
    pub coverage: f32,
    /// The polygon's setup ([`super::setup::Setups`]).
    pub setup: u32,
    /// [`FULL`] or nothing.
    pub flags: u32,
}

impl Fragment {
    /// Whether the polygon contains the whole footprint.
    #[inline]
    pub fn is_full(&self) -> bool {
        self.flags & FULL != 0
    }
}

/// A kept fragment as the resolve reads it: its own depth and `F`, and its polygon's depth
/// slopes, colour at the pixel centre and surface.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Layer {
    /// Depth at the pixel centre.
    pub depth: f32,
    /// Depth slopes per pixel in x and y (zero when only the centre depth is kept).
    pub dz_dx: f32,
    pub dz_dy: f32,
    /// Linear colour at the pixel centre.
    pub color: Vec3,
    /// Filtered coverage `F` of the polygon at this pixel.
    pub coverage: f32,
    /// The polygon contains the whole filter footprint.
    pub full: bool,
    /// Surface (mesh) id.
    pub surface: u32,
    /// The colour's gradient per pixel, `[∂c/∂x, ∂c/∂y]`: zero for a flat or textured colour,
    /// whose moments are not taken.
    pub gradient: [Vec3; 2],
    /// The fragment's filtered first moment about the pixel centre, `M = ∫H·(p − c)`: zero
    /// when the gradient is, or when the polygon covers the footprint.
    pub moment: DVec2,
}

impl Layer {
    /// Whether the colour varies over the polygon (the moments are kept).
    #[inline]
    pub fn is_shaded(&self) -> bool {
        self.gradient != [Vec3::ZERO; 2]
    }

    /// The colour integrated over a visible part of the fragment of filtered weight `w` and
    /// first moment `m` about the pixel centre: `c(c)·w + ∇c·m`, exact for the affine colour
    /// (`c(c)·w` for a flat one).
    #[inline]
    pub fn shade(&self, w: f64, m: DVec2) -> Vec3 {
        let flat = self.color * w as f32;
        if self.is_shaded() {
            flat + self.gradient[0] * m.x as f32 + self.gradient[1] * m.y as f32
        } else {
            flat
        }
    }

    /// Depth at offset `(dx, dy)` from the pixel centre.
    #[inline]
    pub fn depth_at(&self, dx: f32, dy: f32) -> f32 {
        depth_at(self.depth, [self.dz_dx, self.dz_dy], dx, dy)
    }
}

/// The depth `depth + dz · (dx, dy)` of a plane with centre depth `depth` and slopes `dz`, at
/// offset `(dx, dy)` from the centre — one expression for the resolve and the tail, so that
/// both see the same bits.
#[inline]
pub fn depth_at(depth: f32, dz: [f32; 2], dx: f32, dy: f32) -> f32 {
    depth + dz[0] * dx + dz[1] * dy
}

/// Total order of fragments in a record: nearer first, at equal depth first in the tie order
/// ([`crate::raster::ties`], as the polygon's place in it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct OrderKey(u32, u32);

impl OrderKey {
    /// The key of a fragment of depth `depth` whose polygon has place `tie` in the tie order.
    #[inline]
    pub fn new(depth: f32, tie: u32) -> Self {
        OrderKey(ordered_bits(depth), tie)
    }
}

/// A fixed-point accumulator (32 fractional bits): integer addition is associative and
/// commutative, so a sum is the same in any order of its terms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FixedSum(i64);

impl FixedSum {
    const ONE: f64 = (1u64 << 32) as f64;

    /// Adds `v`, rounded to the nearest 2⁻³².
    #[inline]
    pub fn add(&mut self, v: f64) {
        self.0 = self.0.saturating_add((v * Self::ONE).round() as i64);
    }

    /// The sum as a float.
    pub fn value(self) -> f64 {
        self.0 as f64 / Self::ONE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_sums_do_not_depend_on_order() {
        let terms = [0.1, 0.7, 1e-5, 0.333_333, 0.9];
        let mut a = FixedSum::default();
        let mut b = FixedSum::default();
        terms.iter().for_each(|&t| a.add(t));
        terms.iter().rev().for_each(|&t| b.add(t));
        assert_eq!(a, b);
        assert!((a.value() - terms.iter().sum::<f64>()).abs() < 1e-8);
    }

    #[test]
    fn a_fragment_is_16_bytes() {
        assert_eq!(std::mem::size_of::<Fragment>(), 16);
    }
}
