//! The tie policy (DESIGN §1, "Ties"): which of two equally near polygons is in front. Every
//! method follows it — the z-buffers of point, supersample and records, the records' fragment
//! order, priority's sort, scanline's visible segments and the reference's layering — so that
//! a comparison on coplanar scenes (decals, z-fighting) measures the methods, not their tie
//! rules.
//!
//! **The tie order.** Where two polygons' depths are equal — in the precision a method compares
//! depths in: `f32` for the z-buffers and the records' fragments, `f64` for scanline's segments,
//! within the reference's `DEPTH_EPSILON` for its layering — the one first in this order is in
//! front:
//! 1. the smaller [`tie_key`], a 64-bit hash of the polygon's own data: its vertices in order,
//!    each with its position, depth and colour;
//! 2. equal keys (distinct polygons whose hashes collide, about 2⁻⁶⁴ per pair, or identical
//!    polygons): the data themselves, compared lexicographically — the vertex count, then
//!    vertex by vertex `x`, `y`, depth, red, green, blue, each by `total_cmp`;
//! 3. equal data: the polygons are identical, and so are their depth and colour planes (both
//!    are fitted from the vertices), so either one in front draws the same image. A method may
//!    pick one by any fixed rule (the z-buffers keep the one drawn first, scanline and the
//!    reference the lower index), which changes no pixel.
//!
//! The order reads nothing but the data — not the index, id or surface — so the picture is the
//! same under any permutation of `ScreenScene::polygons`. The hash comes first because it
//! decides almost every tie with one integer comparison, fits in a fragment (records keep it
//! per fragment), and is not biased in space: the data order alone would put, say, the
//! polygon whose first vertex is leftmost in front everywhere.

use std::cmp::Ordering;

use crate::geometry::ScreenPolygon;

/// The polygon's tie key: a 64-bit hash of its vertices in order (position, depth, colour).
/// The smaller key is in front at equal depth (see the module doc).
pub fn tie_key(poly: &ScreenPolygon) -> u64 {
    let mut h = 0x9e37_79b9_7f4a_7c15u64;
    let mut mix = |v: u64| {
        h ^= v;
        h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
        h ^= h >> 31;
    };
    for v in &poly.vertices {
        mix(v.pos.x.to_bits());
        mix(v.pos.y.to_bits());
        mix(v.z.to_bits());
        mix(u64::from(v.color.x.to_bits()) << 32 | u64::from(v.color.y.to_bits()));
        mix(u64::from(v.color.z.to_bits()));
    }
    h
}

/// The tie order of `a` and `b`: [`Ordering::Less`] when `a` is in front of `b` at equal
/// depth, [`Ordering::Equal`] only when the two are identical.
pub fn tie_order(a: &ScreenPolygon, b: &ScreenPolygon) -> Ordering {
    tie_order_keyed(tie_key(a), a, tie_key(b), b)
}

/// [`tie_order`] with the keys already at hand (`ka = tie_key(a)`, `kb = tie_key(b)`).
#[inline]
pub fn tie_order_keyed(ka: u64, a: &ScreenPolygon, kb: u64, b: &ScreenPolygon) -> Ordering {
    ka.cmp(&kb).then_with(|| data_order(a, b))
}

/// The lexicographic order of the polygons' data (step 2 of the tie order).
fn data_order(a: &ScreenPolygon, b: &ScreenPolygon) -> Ordering {
    a.vertices.len().cmp(&b.vertices.len()).then_with(|| {
        a.vertices
            .iter()
            .zip(&b.vertices)
            .map(|(u, v)| {
                u.pos
                    .x
                    .total_cmp(&v.pos.x)
                    .then(u.pos.y.total_cmp(&v.pos.y))
                    .then(u.z.total_cmp(&v.z))
                    .then(u.color.x.total_cmp(&v.color.x))
                    .then(u.color.y.total_cmp(&v.color.y))
                    .then(u.color.z.total_cmp(&v.color.z))
            })
            .find(|o| o.is_ne())
            .unwrap_or(Ordering::Equal)
    })
}

/// A polygon about to be depth-tested, with its tie key computed on first need: the
/// z-buffers meet ties rarely, so most polygons never hash.
#[derive(Clone, Copy, Debug)]
pub struct Contender<'a> {
    /// The polygon's index in the scene.
    pub index: u32,
    poly: &'a ScreenPolygon,
    key: Option<u64>,
}

impl<'a> Contender<'a> {
    /// Polygon `index` of the scene, `poly`.
    #[inline]
    pub fn new(index: u32, poly: &'a ScreenPolygon) -> Self {
        Self {
            index,
            poly,
            key: None,
        }
    }

    /// Whether this polygon is in front of `other` at equal depth ([`tie_order`] says
    /// [`Ordering::Less`]).
    #[cold]
    pub fn wins_tie(&mut self, other: &ScreenPolygon) -> bool {
        let key = *self.key.get_or_insert_with(|| tie_key(self.poly));
        tie_order_keyed(key, self.poly, tie_key(other), other).is_lt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ScreenScene;
    use glam::{DVec2, Vec3};

    fn triangle(scene: &mut ScreenScene, at: (f64, f64), z: f64, color: Vec3) {
        let (x, y) = at;
        let pts = [(x, y), (x + 4.0, y), (x, y + 3.0)].map(|(x, y)| DVec2::new(x, y));
        scene.push_flat(&pts, z, color).unwrap();
    }

    #[test]
    fn the_order_is_total_antisymmetric_and_transitive() {
        let mut s = ScreenScene::new(16, 16, Vec3::ZERO);
        for k in 0..24 {
            let at = ((k % 5) as f64 * 0.5, (k % 3) as f64 * 0.25);
            let z = [0.5, 0.25][k % 2];
            let color = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE][k % 4];
            triangle(&mut s, at, z, color);
        }
        let p = &s.polygons;
        for a in p {
            assert_eq!(tie_order(a, a), Ordering::Equal);
            for b in p {
                assert_eq!(tie_order(a, b), tie_order(b, a).reverse());
                // Equal only when identical data.
                assert_eq!(tie_order(a, b).is_eq(), a.vertices == b.vertices);
                for c in p {
                    if tie_order(a, b).is_le() && tie_order(b, c).is_le() {
                        assert!(tie_order(a, c).is_le());
                    }
                }
            }
        }
    }

    #[test]
    fn equal_keys_fall_back_to_the_data() {
        let mut s = ScreenScene::new(16, 16, Vec3::ZERO);
        triangle(&mut s, (1.0, 1.0), 0.5, Vec3::X);
        triangle(&mut s, (1.0, 1.0), 0.5, Vec3::Y);
        let (a, b) = (&s.polygons[0], &s.polygons[1]);
        // Forced collision: the same key for both, so the data decide (red 1 > red 0).
        assert_eq!(tie_order_keyed(7, a, 7, b), Ordering::Greater);
        assert_eq!(tie_order_keyed(7, b, 7, a), Ordering::Less);
        assert_eq!(tie_order_keyed(7, a, 7, a), Ordering::Equal);
    }

    #[test]
    fn a_contender_agrees_with_the_order_and_ignores_the_index() {
        let mut s = ScreenScene::new(16, 16, Vec3::ZERO);
        triangle(&mut s, (1.0, 1.0), 0.5, Vec3::X);
        triangle(&mut s, (2.0, 1.0), 0.5, Vec3::Y);
        let (a, b) = (&s.polygons[0], &s.polygons[1]);
        let a_first = tie_order(a, b).is_lt();
        assert_eq!(Contender::new(0, a).wins_tie(b), a_first);
        assert_eq!(Contender::new(9, a).wins_tie(b), a_first);
        assert_eq!(Contender::new(1, b).wins_tie(a), !a_first);
        assert!(!Contender::new(0, a).wins_tie(a));
    }
}
