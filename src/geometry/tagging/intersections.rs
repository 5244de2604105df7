//! The interpenetration search: the lines where two overlapping polygons' depth planes cross
//! inside their common region. Polygons are binned by screen tile ([`super::shapes`]); each
//! tile sweeps its bin in the order of the boxes' left sides, testing tile ownership and depth
//! ranges before the exact test. Neighbours in the adjacency list only touch, and are skipped.

use glam::DVec2;
use rayon::prelude::*;

use super::shapes::{Shape, TileBins, tile_of, triangle};
use crate::geometry::adjacency::Adjacency;
use crate::geometry::{ScreenPolygon, ScreenScene};

/// The segment of the line where the depth planes of `pi` and `pj` cross inside their common
/// region, when they overlap with positive area and their depth difference changes sign over
/// it. `a_pts` and `b_pts` are their points. Inlined, so that a triangle pair's screening
/// unrolls for arrays of three.
#[inline]
pub(super) fn crossing(
    pi: &ScreenPolygon,
    pj: &ScreenPolygon,
    a_pts: &[DVec2],
    b_pts: &[DVec2],
) -> Option<(DVec2, DVec2)> {
    // Screen pairs that cannot overlap (e.g. neighbours across a shared edge) without
    // clipping.
    if crate::geometry::clip::separated(a_pts, b_pts, 1e-9) {
        return None;
    }
    unseparated_crossing(pi, pj, a_pts, b_pts)
}

/// [`crossing`] of a pair not separated: out of line, so that the inlined screen stays small.
fn unseparated_crossing(
    pi: &ScreenPolygon,
    pj: &ScreenPolygon,
    a_pts: &[DVec2],
    b_pts: &[DVec2],
) -> Option<(DVec2, DVec2)> {
    let common = crate::geometry::clip::intersect(a_pts, b_pts);
    if crate::geometry::clip::signed_area(&common) <= 1e-12 {
        return None;
    }
    let diff = crate::geometry::Plane {
        a: pi.depth.a - pj.depth.a,
        b: pi.depth.b - pj.depth.b,
        c: pi.depth.c - pj.depth.c,
    };
    let (mut neg, mut pos) = (false, false);
    for p in &common {
        let d = diff.at(p.x, p.y);
        neg |= d < 0.0;
        pos |= d > 0.0;
    }
    if !(neg && pos) {
        return None;
    }
    // The crossing line diff = 0, clipped to the common region.
    let line = crate::geometry::clip::HalfPlane {
        normal: DVec2::new(diff.a, diff.b),
        offset: -diff.c,
    };
    let on_line: Vec<DVec2> = crate::geometry::clip::clip_to_half_plane(&common, line)
        .into_iter()
        .filter(|p| diff.at(p.x, p.y).abs() <= 1e-9 * (1.0 + diff.c.abs()))
        .collect();
    Some((*on_line.first()?, *on_line.last()?))
}

/// The crossing segments ([`crossing`]) of every pair of polygons, not neighbours, whose boxes
/// overlap with positive area and whose depth ranges meet, in no particular order but
/// deterministically.
///
/// The polygons come sorted once by their boxes' left side (`by_left_side`) and binned by
/// screen tile in that order ([`TileBins`]), so each tile's bin is sorted as a per-tile sort
/// would leave it; each tile, in parallel, sweeps its bin, so only
/// pairs whose boxes overlap in `x` are looked at. A pair is taken in the tile holding the
/// least corner of the two boxes' intersection only, as in the naive twin ([`super::naive`]).
pub(super) fn intersection_segments(
    scene: &ScreenScene,
    adjacency: &Adjacency,
    shapes: &[Shape],
    bins: &TileBins,
) -> Vec<(DVec2, DVec2)> {
    let TileBins {
        tiles_x,
        tiles_y,
        ref ranges,
        ref start,
        ref binned,
    } = *bins;
    let tiles = tiles_x * tiles_y;
    let bounds_of = |k: u32| &shapes[k as usize].bounds;
    let found: Vec<Vec<(DVec2, DVec2)>> = (0..tiles)
        .into_par_iter()
        .map_init(
            || (Vec::new(), Vec::new(), Vec::new()),
            |(entries, a_pts, b_pts), t| {
                let (tx, ty) = (t % tiles_x, t / tiles_x);
                let bin = &binned[start[t] as usize..start[t + 1] as usize];
                let mut out = Vec::new();
                entries.clear();
                // Whether the box starts in this tile's column (bit 0) and row (bit 1). A
                // pair is owned by the tile of `tile_of` of the larger of the left (top)
                // sides, which for sides not NaN is the larger of their tiles, as `tile_of`
                // is monotone: this tile's column only if one of the boxes starts in it (all
                // binned here start in it or before). A NaN side counts as starting here.
                entries.extend(bin.iter().map(|&k| {
                    let (r, b) = (&ranges[k as usize], bounds_of(k));
                    let column = r[0] as usize == tx || b[0].is_nan();
                    let row = r[2] as usize == ty || b[1].is_nan();
                    (*b, k, u8::from(column) | u8::from(row) << 1)
                }));
                for (n, (bi, i, si)) in entries.iter().enumerate() {
                    for (bj, j, sj) in &entries[n + 1..] {
                        if bj[0] >= bi[2] {
                            break;
                        }
                        // The naive twin's tests (all must hold; the cheapest to fail
                        // first), after a cheaper one they imply: the pair is owned by
                        // this tile only if one box starts in its column and one in its
                        // row (the flags above).
                        if si | sj != 0b11 {
                            continue;
                        }
                        if bj[1] >= bi[3] || bi[1] >= bj[3] {
                            continue;
                        }
                        if bi[5] < bj[4] || bj[5] < bi[4] {
                            continue;
                        }
                        let (bi, bj, i, j) = if i < j {
                            (bi, bj, *i, *j)
                        } else {
                            (bj, bi, *j, *i)
                        };
                        let lo = DVec2::new(bi[0], bi[1]).max(DVec2::new(bj[0], bj[1]));
                        let hi = DVec2::new(bi[2], bi[3]).min(DVec2::new(bj[2], bj[3]));
                        if lo.x >= hi.x || lo.y >= hi.y {
                            continue;
                        }
                        if tile_of(lo.x, tiles_x) != tx || tile_of(lo.y, tiles_y) != ty {
                            continue;
                        }
                        if adjacency.neighbours(i).contains(&j) {
                            continue;
                        }
                        let (pi, pj) = (&scene.polygons[i as usize], &scene.polygons[j as usize]);
                        // Triangles' points without a copy to the heap.
                        out.extend(match (triangle(pi), triangle(pj)) {
                            (Some(a), Some(b)) => crossing(pi, pj, &a, &b),
                            _ => {
                                a_pts.clear();
                                a_pts.extend(pi.points());
                                b_pts.clear();
                                b_pts.extend(pj.points());
                                crossing(pi, pj, a_pts, b_pts)
                            }
                        });
                    }
                }
                out
            },
        )
        .collect();
    found.concat()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    proptest::proptest! {
        #[test]
        fn neighbours_never_cross(
            ends in proptest::array::uniform4(-3000.0f64..3000.0),
            apexes in proptest::array::uniform4(-3000.0f64..3000.0),
            z in proptest::array::uniform4(0.0f64..1.0),
        ) {
            // Two triangles on either side of a shared edge `a–b`, sharing its ends' depths
            // (as the adjacency's welded vertices do): the search skips such pairs because
            // `crossing` cannot find a line between them.
            let (mut a, mut b) = (DVec2::new(ends[0], ends[1]), DVec2::new(ends[2], ends[3]));
            let (c, mut d) = (DVec2::new(apexes[0], apexes[1]), DVec2::new(apexes[2], apexes[3]));
            let side = |a: DVec2, b: DVec2, p: DVec2| (b - a).perp_dot(p - a);
            if side(a, b, c) < 0.0 {
                (a, b) = (b, a);
            }
            if side(a, b, d) > 0.0 {
                // Mirrored across the edge's line.
                let u = (b - a).normalize_or_zero();
                d = 2.0 * (a + u * u.dot(d - a)) - d;
            }
            let margin = 1e-3 * (b - a).length();
            proptest::prop_assume!(side(a, b, c) > margin && side(a, b, d) < -margin);
            let mut s = ScreenScene::new(8, 8, Vec3::ZERO);
            for (points, z) in [([a, b, c], [z[0], z[1], z[2]]), ([b, a, d], [z[1], z[0], z[3]])] {
                let id = s.push_flat(&points, 0.5, Vec3::ONE).unwrap();
                let fit: Vec<(DVec2, f64)> = points.into_iter().zip(z).collect();
                s.polygons[id as usize].depth = crate::geometry::Plane::fit(&fit);
            }
            let (one, other) = (&s.polygons[0], &s.polygons[1]);
            let (p, q) = (one.point_vec(), other.point_vec());
            proptest::prop_assert_eq!(crossing(one, other, &p, &q), None);
            proptest::prop_assert_eq!(crossing(other, one, &q, &p), None);
        }
    }
}
