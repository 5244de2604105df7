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

/// The crossing segments ([`crossing`]) of every pair of polygons, not neighbours, on screen
/// and each the first of its geometry, whose boxes overlap with positive area and whose depth
/// ranges meet, in no particular order but deterministically. The pairs are those of the
/// naive twin ([`super::naive`]); they are found in time that follows the pairs that pass the
/// box and depth tests, not the pairs that share a tile:
///
/// - Polygons spanning at most [`BIG_TILES`](super::shapes::BIG_TILES) tiles come binned by tile, each bin in the order
///   of the boxes' left sides ([`TileBins`]). Each tile, in parallel, sweeps its bin along `x`
///   or along depth, whichever axis has fewer overlapping pairs in it (counted first, by
///   binary search in the sorted starts; a bin of few pairs in `x`, as in a dense mesh, is
///   swept along `x` unsorted), so only pairs overlapping on that axis are looked at. A pair is taken in the tile holding the least corner of the two boxes' intersection
///   only.
/// - Bigger polygons are not copied into their tiles: sorted by nearest depth with every
///   polygon, each finds the polygons whose depth ranges meet its own by a sweep along
///   depth (those starting in its range, and the binned ones starting before it, at most the
///   binned polygons' longest depth range earlier).
///
/// A stack of polygons at distinct depths, however deep, tests no pair.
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
        ref big,
    } = *bins;
    let tiles = tiles_x * tiles_y;
    let bounds_of = |k: u32| &shapes[k as usize].bounds;
    // The exact test of a pair that passed the box and depth tests.
    let test = |i: u32, j: u32, a_pts: &mut Vec<DVec2>, b_pts: &mut Vec<DVec2>| {
        let (i, j) = (i.min(j), i.max(j));
        if adjacency.neighbours(i).contains(&j) {
            return None;
        }
        let (pi, pj) = (&scene.polygons[i as usize], &scene.polygons[j as usize]);
        // Triangles' points without a copy to the heap.
        match (triangle(pi), triangle(pj)) {
            (Some(a), Some(b)) => crossing(pi, pj, &a, &b),
            _ => {
                a_pts.clear();
                a_pts.extend(pi.points());
                b_pts.clear();
                b_pts.extend(pj.points());
                crossing(pi, pj, a_pts, b_pts)
            }
        }
    };
    let boxes_meet = |bi: &[f64; 6], bj: &[f64; 6]| {
        let lo = DVec2::new(bi[0], bi[1]).max(DVec2::new(bj[0], bj[1]));
        let hi = DVec2::new(bi[2], bi[3]).min(DVec2::new(bj[2], bj[3]));
        (lo.x < hi.x && lo.y < hi.y).then_some(lo)
    };
    let depths_meet = |bi: &[f64; 6], bj: &[f64; 6]| !(bi[5] < bj[4] || bj[5] < bi[4]);
    let mut found: Vec<Vec<(DVec2, DVec2)>> = (0..tiles)
        .into_par_iter()
        .map_init(
            || (Vec::new(), Vec::new(), Vec::new(), Vec::new()),
            |(entries, by_depth, a_pts, b_pts), t| {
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
                let mut pair = |(bi, i, si): &Entry, (bj, j, sj): &Entry| {
                    // The naive twin's tests (all must hold; the cheapest to fail first),
                    // after a cheaper one they imply: the pair is owned by this tile only if
                    // one box starts in its column and one in its row (the flags above).
                    if si | sj != 0b11 || !depths_meet(bi, bj) {
                        return;
                    }
                    let Some(lo) = boxes_meet(bi, bj) else {
                        return;
                    };
                    if tile_of(lo.x, tiles_x) != tx || tile_of(lo.y, tiles_y) != ty {
                        return;
                    }
                    out.extend(test(*i, *j, a_pts, b_pts));
                };
                if sweep_by_depth(entries, by_depth) {
                    for (n, ei) in by_depth.iter().enumerate() {
                        for ej in &by_depth[n + 1..] {
                            if ej.0[4] > ei.0[5] {
                                break;
                            }
                            pair(ei, ej);
                        }
                    }
                } else {
                    for (n, ei) in entries.iter().enumerate() {
                        for ej in &entries[n + 1..] {
                            if ej.0[0] >= ei.0[2] {
                                break;
                            }
                            pair(ei, ej);
                        }
                    }
                }
                out
            },
        )
        .collect();
    if !big.is_empty() {
        found.extend(big_pairs(shapes, binned, big, &|i, j, a, b| {
            let (bi, bj) = (bounds_of(i), bounds_of(j));
            if depths_meet(bi, bj) && boxes_meet(bi, bj).is_some() {
                test(i, j, a, b)
            } else {
                None
            }
        }));
    }
    found.concat()
}

/// A binned polygon in a tile's sweep: its bounds and depth range, its index and where its
/// box starts ([`intersection_segments`]).
type Entry = ([f64; 6], u32, u8);

/// Bins with fewer polygons than this are swept along `x` without counting.
const AXIS_MIN: usize = 32;
/// Bins whose sweep along `x` meets at most this many pairs per polygon are swept along `x`
/// without sorting them by depth.
const X_PAIRS_PER_ENTRY: usize = 8;

/// Whether a tile's sweep goes along depth: `entries` (in the order of their left sides)
/// meet more than [`X_PAIRS_PER_ENTRY`] pairs per polygon in `x` and fewer pairs overlapping
/// in depth than in `x`. Then `by_depth` holds them in the order of their nearest depths
/// (ties by index).
fn sweep_by_depth(entries: &[Entry], by_depth: &mut Vec<Entry>) -> bool {
    if entries.len() < AXIS_MIN {
        return false;
    }
    // Pairs overlapping on an axis, from the intervals sorted by their starts: for each, the
    // later ones starting before its end (strictly in `x`, where boxes must overlap with
    // positive area; at or before it in depth, where touching ranges meet).
    let x_pairs: usize = entries
        .iter()
        .enumerate()
        .map(|(n, e)| entries[n + 1..].partition_point(|f| f.0[0] < e.0[2]))
        .sum();
    // A sweep along `x` of few pairs per polygon (a dense mesh) is not worth sorting for.
    if x_pairs <= X_PAIRS_PER_ENTRY * entries.len() {
        return false;
    }
    by_depth.clear();
    by_depth.extend_from_slice(entries);
    by_depth.sort_unstable_by(|a, b| a.0[4].total_cmp(&b.0[4]).then(a.1.cmp(&b.1)));
    let depth_pairs: usize = by_depth
        .iter()
        .enumerate()
        .map(|(n, e)| by_depth[n + 1..].partition_point(|f| f.0[4] <= e.0[5]))
        .sum();
    depth_pairs < x_pairs
}

/// The box, depth and exact test of a pair, with two scratch point lists: its crossing
/// segment, if any.
type PairTest<'a> =
    dyn Fn(u32, u32, &mut Vec<DVec2>, &mut Vec<DVec2>) -> Option<(DVec2, DVec2)> + Sync + 'a;

/// The crossing segments of the pairs with a big polygon ([`TileBins::big`]), found by a
/// sweep along depth; `test` is the box, depth and exact test of a pair.
fn big_pairs(
    shapes: &[Shape],
    binned: &[u32],
    big: &[u32],
    test: &PairTest<'_>,
) -> Vec<Vec<(DVec2, DVec2)>> {
    let z = |k: u32| (shapes[k as usize].bounds[4], shapes[k as usize].bounds[5]);
    // The binned polygons once each, and the big ones, in order of nearest depth.
    let mut small: Vec<u32> = binned.to_vec();
    small.sort_unstable();
    small.dedup();
    let longest = small.iter().map(|&k| z(k).1 - z(k).0).fold(0.0, f64::max);
    let key = |&k: &u32| (z(k).0, k);
    let by_near = |a: &u32, b: &u32| key(a).0.total_cmp(&key(b).0).then(a.cmp(b));
    small.sort_unstable_by(by_near);
    let mut bigs = big.to_vec();
    bigs.sort_unstable_by(by_near);
    bigs.par_chunks(64)
        .enumerate()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(a_pts, b_pts), (c, chunk)| {
                let mut out = Vec::new();
                for (n, &b) in chunk.iter().enumerate() {
                    let (near, far) = z(b);
                    // Big with big: each pair once, from the nearer-starting one.
                    for &o in &bigs[c * 64 + n + 1..] {
                        if z(o).0 > far {
                            break;
                        }
                        out.extend(test(b, o, a_pts, b_pts));
                    }
                    // Big with binned: those starting from `near − longest` (less a margin
                    // for the rounding of the lengths) to `far`.
                    let from = small.partition_point(|&k| z(k).0 < near - longest - 1e-9);
                    for &o in &small[from..] {
                        if z(o).0 > far {
                            break;
                        }
                        out.extend(test(b, o, a_pts, b_pts));
                    }
                }
                out
            },
        )
        .collect()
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
