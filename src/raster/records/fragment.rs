//! A fragment: what one polygon leaves at one tagged pixel (DESIGN §7, "Draw") — its depth
//! (at the centre, plus the plane's slopes when planes are kept), its colour, its filtered
//! coverage `F` (§5), whether it covers the whole footprint, and the ids that the resolve
//! uses. Its sub-sample mask lives beside it in the store's mask pool.

use glam::Vec3;

use crate::ordered::ordered_bits;

/// One polygon's contribution to one record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fragment {
    /// Depth at the pixel centre.
    pub depth: f32,
    /// Depth slopes per pixel in x and y (zero when only the centre depth is kept).
    pub dz_dx: f32,
    pub dz_dy: f32,
    /// Order key for equal depths, derived from the polygon's own data (DESIGN §1, "Ties").
    pub tie: u64,
    /// Linear colour at the pixel centre.
    pub color: Vec3,
    /// Filtered coverage `F` of the polygon at this pixel.
    pub coverage: f32,
    /// The polygon contains the whole filter footprint (`F` is the kernel's full weight).
    pub full: bool,
    /// Surface (mesh) and polygon ids.
    pub surface: u32,
    pub polygon: u32,
}

/// Total order of fragments in a record: nearer first, ties by the polygon-derived key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct OrderKey(u32, u64);

impl OrderKey {
    /// The key of a fragment of depth `depth` and tie key `tie`.
    #[inline]
    pub fn new(depth: f32, tie: u64) -> Self {
        OrderKey(ordered_bits(depth), tie)
    }
}

impl Fragment {
    /// The record's sort key.
    #[inline]
    pub fn order(&self) -> OrderKey {
        OrderKey::new(self.depth, self.tie)
    }

    /// Depth at offset `(dx, dy)` from the pixel centre.
    #[inline]
    pub fn depth_at(&self, dx: f32, dy: f32) -> f32 {
        self.depth + self.dz_dx * dx + self.dz_dy * dy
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
}
