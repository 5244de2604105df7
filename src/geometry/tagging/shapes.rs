//! What tagging needs of each polygon before the adjacency is known: its bounds and depth
//! range, whether it is small or thin, its facing, and the screen tiles of the
//! interpenetration search, gathered in one parallel pass over the scene (triangles take
//! fixed-size paths) straight into their columns. The polygons are sorted once by their
//! boxes' left sides (a radix sort) and binned by tile with a counting sort in that order, so
//! each tile's bin is sorted as the search's sweep wants it.

use glam::DVec2;
use rayon::prelude::*;

use super::TagOptions;
use crate::geometry::{Facing, ScreenPolygon, ScreenScene, ScreenVertex};
use crate::ordered::ordered_bits_f64;

/// The least width of a convex polygon: the minimum over its edges of the largest distance
/// of a vertex from that edge's line.
pub fn min_width(points: &[DVec2]) -> f64 {
    let n = points.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        let a = points[i];
        let d = points[(i + 1) % n] - a;
        let len = d.length();
        if len == 0.0 {
            continue;
        }
        let far = points
            .iter()
            .map(|&p| d.perp_dot(p - a).abs() / len)
            .fold(0.0, f64::max);
        best = best.min(far);
    }
    best
}

/// What the interpenetration search needs of one polygon, gathered in the pass that tags its
/// edges.
#[derive(Clone, Copy)]
pub(super) struct Shape {
    /// Bounds `[x0, y0, x1, y1]` and depth range `[z0, z1]`.
    pub(super) bounds: [f64; 6],
}

impl Shape {
    /// The shape of `poly`, and whether it is small or thin (every edge tagged). `points` is
    /// scratch (for polygons other than triangles). Inlined, so that the shape is built in
    /// place.
    #[inline(always)]
    fn of(poly: &ScreenPolygon, options: &TagOptions, points: &mut Vec<DVec2>) -> (Shape, bool) {
        // One pass over the vertices: their bounds (as `poly.bounds()`) and the depth range,
        // each folded in vertex order. The depth range is only compared (as the naive twin's
        // `f64::min`/`max` fold, which it equals but perhaps for the sign of a zero): with the
        // accumulator never NaN, compare-and-select ignores NaN as `f64::min` does.
        let empty = (
            DVec2::splat(f64::INFINITY),
            DVec2::splat(f64::NEG_INFINITY),
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        let add = |(lo, hi, z0, z1): (DVec2, DVec2, f64, f64), v: &ScreenVertex| {
            (
                lo.min(v.pos),
                hi.max(v.pos),
                if v.z < z0 { v.z } else { z0 },
                if v.z > z1 { v.z } else { z1 },
            )
        };
        // A triangle's three vertices unrolled, its points in an array: the small and thin
        // tests then unroll for three points too.
        let ((lo, hi, z0, z1), small) = match poly.vertices.as_slice() {
            [a, b, c] => (
                [a, b, c].into_iter().fold(empty, add),
                is_small(&[a.pos, b.pos, c.pos], options),
            ),
            vertices => {
                points.clear();
                points.extend(poly.points());
                (vertices.iter().fold(empty, add), is_small(points, options))
            }
        };
        let bounds = [lo.x, lo.y, hi.x, hi.y, z0, z1];
        (Shape { bounds }, small)
    }
}

/// The points of a triangle, or none for another polygon.
pub(super) fn triangle(poly: &ScreenPolygon) -> Option<[DVec2; 3]> {
    match poly.vertices.as_slice() {
        [a, b, c] => Some([a.pos, b.pos, c.pos]),
        _ => None,
    }
}

/// Small or thin, as [`Tags::build_naive`](super::Tags::build_naive) decides (`poly.area()` is this signed area, of a
/// fresh copy of the points).
#[inline(always)]
fn is_small(points: &[DVec2], options: &TagOptions) -> bool {
    crate::geometry::clip::signed_area(points) < options.small_area
        || min_width_fast(points) < options.thin_width
}

/// [`min_width`] with one division per edge instead of one per vertex and edge: dividing by
/// the positive length is monotone, so the largest quotient is the quotient of the largest
/// distance, and the result is the same bits. The edge's own two ends are skipped: their
/// distances are exactly zero (`d × 0` and `d × d`), or NaN on overflow, which `f64::max`
/// ignores, so they never change the largest.
///
/// A triangle has one vertex off each edge, so its largest distance is that vertex's (the
/// same operations, unrolled).
fn min_width_fast(points: &[DVec2]) -> f64 {
    if let &[p0, p1, p2] = points {
        // The general loop's folds as compare-and-select, the same bits: its fold from zero
        // `f64::max(0.0, far)` of a magnitude (never −0) is `far` when positive and zero
        // otherwise (NaN included); a zero-length edge is skipped as an infinite width; and
        // `f64::min` from infinity ignores NaN widths as `w < best` does, with `best` never
        // NaN and every zero +0.
        let width = |a: DVec2, b: DVec2, off: DVec2| {
            let d = b - a;
            let len = d.length();
            let far = d.perp_dot(off - a).abs();
            if len != 0.0 {
                (if far > 0.0 { far } else { 0.0 }) / len
            } else {
                f64::INFINITY
            }
        };
        let mut best = f64::INFINITY;
        for w in [width(p0, p1, p2), width(p1, p2, p0), width(p2, p0, p1)] {
            if w < best {
                best = w;
            }
        }
        return best;
    }
    let n = points.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        let j = if i + 1 == n { 0 } else { i + 1 };
        let a = points[i];
        let d = points[j] - a;
        let len = d.length();
        if len == 0.0 {
            continue;
        }
        let mut far = 0.0;
        for (k, &p) in points.iter().enumerate() {
            if k != i && k != j {
                far = f64::max(far, d.perp_dot(p - a).abs());
            }
        }
        best = best.min(far / len);
    }
    best
}

/// What tagging needs of every polygon before the adjacency is known, gathered in one
/// parallel pass over the scene ([`PolygonShapes::gather`]): its shape, whether it is small or
/// thin, its facing, and the screen tiles of the interpenetration search. Only tagged edges
/// touch a polygon's vertices again.
pub struct PolygonShapes {
    pub(super) shapes: Vec<Shape>,
    pub(super) small: Vec<bool>,
    /// Packed: the edge tags read it for every neighbour, whose polygon is seldom in cache.
    pub(super) facing: Vec<Facing>,
    /// The interpenetration search's bins, when the options ask for it.
    pub(super) bins: Option<TileBins>,
    /// Polygons whose geometry an earlier one has ([`same_geometry`]), which the
    /// interpenetration search skips (zero when it does not run).
    pub duplicates: usize,
    /// The gradient-crease threshold of the options ([`TagOptions::crease`]).
    pub(super) crease: f64,
}

/// Side of the square screen tiles that bin polygons for the intersection search, pixels.
pub(super) const TILE: f64 = 16.0;

/// Polygons per parallel task of [`PolygonShapes::gather`].
const GATHER_CHUNK: usize = 2048;

/// Polygons whose boxes span more tiles than this are searched by depth over the whole
/// screen ([`TileBins::big`]) instead of being copied into every tile's bin.
pub(super) const BIG_TILES: u32 = 64;

/// A 64-bit fingerprint of a polygon's geometry: its vertex positions and depth plane (equal
/// geometry, equal fingerprints).
fn geometry_fingerprint(poly: &ScreenPolygon) -> u64 {
    let mut h = 0x9e37_79b9_7f4a_7c15u64;
    let mut add = |w: u64| h = (h ^ w).wrapping_mul(0xff51_afd7_ed55_8ccd).rotate_left(31);
    for v in &poly.vertices {
        add(v.pos.x.to_bits());
        add(v.pos.y.to_bits());
    }
    add(poly.depth.a.to_bits());
    add(poly.depth.b.to_bits());
    add(poly.depth.c.to_bits());
    h
}

/// Whether two polygons have the same geometry, bit for bit: vertex positions in order and
/// depth plane. Two such never cross, and cross every third polygon alike.
pub(super) fn same_geometry(a: &ScreenPolygon, b: &ScreenPolygon) -> bool {
    let bits = |p: &crate::geometry::Plane| [p.a.to_bits(), p.b.to_bits(), p.c.to_bits()];
    bits(&a.depth) == bits(&b.depth)
        && a.vertices.len() == b.vertices.len()
        && a.vertices.iter().zip(&b.vertices).all(|(u, v)| {
            u.pos.x.to_bits() == v.pos.x.to_bits() && u.pos.y.to_bits() == v.pos.y.to_bits()
        })
}

/// For every polygon, whether an earlier one has its geometry ([`same_geometry`]): only the
/// first of each geometry takes part in the interpenetration search. `fingerprints` are the
/// polygons' [`geometry_fingerprint`]s.
///
/// One pass in index order over an open-addressing table of polygon indices (linear probing,
/// at most half full): a polygon is a duplicate when a polygon already in the table has its
/// fingerprint and its geometry, else it goes in. Equal fingerprints of different geometry
/// (a collision) each keep a slot of their own, so the first of every geometry stays.
fn duplicates(scene: &ScreenScene, fingerprints: &[u64]) -> Vec<bool> {
    let n = fingerprints.len();
    let mut duplicate = vec![false; n];
    let size = (2 * n).next_power_of_two().max(16);
    let mask = size - 1;
    let mut table = vec![u32::MAX; size];
    for (k, &fp) in fingerprints.iter().enumerate() {
        let mut slot = (fp >> 32) as usize & mask;
        loop {
            let first = table[slot];
            if first == u32::MAX {
                table[slot] = k as u32;
                break;
            }
            if fingerprints[first as usize] == fp
                && same_geometry(&scene.polygons[first as usize], &scene.polygons[k])
            {
                duplicate[k] = true;
                break;
            }
            slot = (slot + 1) & mask;
        }
    }
    duplicate
}

/// The polygons binned by screen tile for the interpenetration search, each bin in the order
/// of the boxes' left sides.
pub(super) struct TileBins {
    pub(super) tiles_x: usize,
    pub(super) tiles_y: usize,
    /// Each shape's tiles `x0..=x1` × `y0..=y1` as `[x0, x1, y0, y1]` (an empty range when
    /// its box is off screen).
    pub(super) ranges: Vec<[u32; 4]>,
    /// Tile `t`'s bin is `binned[start[t]..start[t + 1]]`: the polygons on screen, each the
    /// first of its geometry, that span at most [`BIG_TILES`] tiles.
    pub(super) start: Vec<u32>,
    pub(super) binned: Vec<u32>,
    /// The polygons on screen, each the first of its geometry, that span more.
    pub(super) big: Vec<u32>,
}

/// Calls `f` with each tile of the range `r` ([`TileBins::ranges`]).
#[inline]
fn each_tile(r: &[u32; 4], tiles_x: usize, mut f: impl FnMut(usize)) {
    // Most boxes of a dense mesh lie in one tile.
    if r[0] == r[1] && r[2] == r[3] {
        return f(r[2] as usize * tiles_x + r[0] as usize);
    }
    for ty in r[2] as usize..=r[3] as usize {
        for tx in r[0] as usize..=r[1] as usize {
            f(ty * tiles_x + tx);
        }
    }
}

/// The tile of coordinate `v` among `n`, as `((v / TILE).floor().max(0.0) as usize).min(n -
/// 1)`: the saturating cast truncates, which is the floor for `v ≥ 0` and zero or less
/// otherwise, and takes NaN to zero.
#[inline]
pub(super) fn tile_of(v: f64, n: usize) -> usize {
    (((v / TILE) as i64).max(0) as usize).min(n - 1)
}

impl PolygonShapes {
    /// Gathers the shapes of `scene`'s polygons for `options`, in parallel (fixed chunks,
    /// each written in place into every column), then bins them by tile (a counting sort in
    /// the order of their left sides).
    pub fn gather(scene: &ScreenScene, options: &TagOptions) -> Self {
        let n = scene.polygons.len();
        let tiles_x = (scene.width as f64 / TILE).ceil().max(1.0) as usize;
        let tiles_y = (scene.height as f64 / TILE).ceil().max(1.0) as usize;
        let (w, h) = (scene.width as f64, scene.height as f64);
        let range = |b: &[f64; 6]| {
            if b[2] < 0.0 || b[3] < 0.0 || b[0] > w || b[1] > h {
                [1, 0, 1, 0]
            } else {
                let (x0, x1) = (tile_of(b[0], tiles_x), tile_of(b[2], tiles_x));
                let (y0, y1) = (tile_of(b[1], tiles_y), tile_of(b[3], tiles_y));
                [x0 as u32, x1 as u32, y0 as u32, y1 as u32]
            }
        };
        // Each polygon's shape, small flag, facing, tile range, left side and geometry
        // fingerprint, in columns (the last three only for the search).
        let search = options.intersections;
        let mut shapes = vec![Shape { bounds: [0.0; 6] }; n];
        let mut small = vec![false; n];
        let mut facing = vec![Facing::Front; n];
        let mut ranges = vec![[1u32, 0, 1, 0]; if search { n } else { 0 }];
        let mut keys = vec![0u64; if search { n } else { 0 }];
        let mut fingerprints = vec![0u64; if search { n } else { 0 }];
        let columns = shapes
            .par_chunks_mut(GATHER_CHUNK)
            .zip(small.par_chunks_mut(GATHER_CHUNK))
            .zip(facing.par_chunks_mut(GATHER_CHUNK))
            .enumerate();
        let polygons = |c: usize, len: usize| &scene.polygons[c * GATHER_CHUNK..][..len];
        if search {
            columns
                .zip(ranges.par_chunks_mut(GATHER_CHUNK))
                .zip(keys.par_chunks_mut(GATHER_CHUNK))
                .zip(fingerprints.par_chunks_mut(GATHER_CHUNK))
                .for_each_init(Vec::new, |points, ((((c, ((sh, sm), fa)), ra), ke), fp)| {
                    for (k, poly) in polygons(c, sh.len()).iter().enumerate() {
                        (sh[k], sm[k]) = Shape::of(poly, options, points);
                        fa[k] = poly.facing;
                        ra[k] = range(&sh[k].bounds);
                        ke[k] = ordered_bits_f64(sh[k].bounds[0]);
                        fp[k] = geometry_fingerprint(poly);
                    }
                });
        } else {
            columns.for_each_init(Vec::new, |points, (c, ((sh, sm), fa))| {
                for (k, poly) in polygons(c, sh.len()).iter().enumerate() {
                    (sh[k], sm[k]) = Shape::of(poly, options, points);
                    fa[k] = poly.facing;
                }
            });
        }
        let mut duplicate_count = 0;
        let bins = search.then(|| {
            let tiles = tiles_x * tiles_y;
            let duplicate = duplicates(scene, &fingerprints);
            duplicate_count = duplicate.iter().filter(|&&d| d).count();
            let span =
                |r: &[u32; 4]| (r[1] + 1).saturating_sub(r[0]) * (r[3] + 1).saturating_sub(r[2]);
            let mut big = Vec::new();
            // The ranges the bins take: empty for duplicates and big polygons.
            let binned_range = |k: usize| {
                let r = &ranges[k];
                if duplicate[k] || span(r) > BIG_TILES {
                    [1, 0, 1, 0]
                } else {
                    *r
                }
            };
            for (k, r) in ranges.iter().enumerate() {
                if !duplicate[k] && span(r) > BIG_TILES {
                    big.push(k as u32);
                }
            }
            let mut start = vec![0u32; tiles + 1];
            for k in 0..n {
                each_tile(&binned_range(k), tiles_x, |t| start[t + 1] += 1);
            }
            for t in 0..tiles {
                start[t + 1] += start[t];
            }
            let mut fill = start.clone();
            let mut binned = vec![0u32; start[tiles] as usize];
            for k in sorted_by_key(&keys) {
                each_tile(&binned_range(k as usize), tiles_x, |t| {
                    binned[fill[t] as usize] = k;
                    fill[t] += 1;
                });
            }
            TileBins {
                tiles_x,
                tiles_y,
                ranges,
                start,
                binned,
                big,
            }
        });
        Self {
            shapes,
            small,
            facing,
            bins,
            duplicates: duplicate_count,
            crease: options.crease,
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.shapes.as_slice())
            + self.small.len()
            + std::mem::size_of_val(self.facing.as_slice())
            + self.bins.as_ref().map_or(0, |b| {
                std::mem::size_of_val(b.ranges.as_slice())
                    + (b.start.len() + b.binned.len() + b.big.len()) * 4
            })
    }
}

/// The indices `0..keys.len()` ordered by key, ties by index: [`order_by_key_naive`] for
/// few keys, [`order_by_key`] for many. The keys are the boxes' left sides (their
/// [`ordered_bits_f64`], in `f64::total_cmp`'s order: the order the tiles' sweeps want).
fn sorted_by_key(keys: &[u64]) -> Vec<u32> {
    if keys.len() < RADIX_MIN {
        order_by_key_naive(keys)
    } else {
        order_by_key(keys)
    }
}

/// Fewer keys than this are ordered by the plain sort (the radix sort's counters would cost
/// more than sorting them).
const RADIX_MIN: usize = 1 << 12;

/// The indices `0..keys.len()` ordered by key, ties by index, equal to
/// [`order_by_key_naive`]: a least-significant-digit radix sort of the keys' upper halves in
/// two stable passes of 16 bits from the index order (a digit every key shares leaves the
/// order as it is and is skipped), then each run of equal upper halves sorted by the whole
/// key and index (runs are short for keys of distinct floats; all keys in one run is the plain
/// sort).
fn order_by_key(keys: &[u64]) -> Vec<u32> {
    const BITS: u32 = 16;
    const BUCKETS: usize = 1 << BITS;
    let digit = |key: u64, pass: usize| (key >> (32 + pass as u32 * BITS)) as usize & (BUCKETS - 1);
    let n = keys.len();
    let mut counts = vec![0u32; 2 * BUCKETS];
    for &key in keys {
        counts[digit(key, 0)] += 1;
        counts[BUCKETS + digit(key, 1)] += 1;
    }
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut next = vec![0u32; n];
    for (pass, counts) in counts.chunks_exact_mut(BUCKETS).enumerate() {
        if n == 0 || counts[digit(keys[0], pass)] as usize == n {
            continue;
        }
        let mut sum = 0;
        for count in counts.iter_mut() {
            (*count, sum) = (sum, sum + *count);
        }
        for &k in &order {
            let slot = &mut counts[digit(keys[k as usize], pass)];
            next[*slot as usize] = k;
            *slot += 1;
        }
        std::mem::swap(&mut order, &mut next);
    }
    let upper = |k: u32| keys[k as usize] >> 32;
    for run in order.chunk_by_mut(|&a, &b| upper(a) == upper(b)) {
        // Most runs are ties of one shared vertex, already in index order.
        if !run.is_sorted_by_key(|&k| keys[k as usize]) {
            run.sort_unstable_by_key(|&k| (keys[k as usize], k));
        }
    }
    order
}

/// The naive twin of [`order_by_key`]: a comparison sort of `(key, index)` pairs.
fn order_by_key_naive(keys: &[u64]) -> Vec<u32> {
    let mut pairs: Vec<(u64, u32)> = keys.iter().zip(0..).map(|(&key, k)| (key, k)).collect();
    pairs.sort_unstable();
    pairs.into_iter().map(|(_, k)| k).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #[test]
        fn fast_min_width_equals_min_width(
            pts in proptest::collection::vec((-50.0f64..50.0, -50.0f64..50.0), 3..7),
            scale in -6i32..6,
            degenerate in 0u8..3,
        ) {
            let s = 2f64.powi(scale);
            let mut points: Vec<DVec2> =
                pts.iter().map(|&(x, y)| DVec2::new(x, y) * s).collect();
            match degenerate {
                // A repeated vertex (a zero-length edge), or a vertex on another edge.
                1 => points[1] = points[0],
                2 => points[2] = points[0] + (points[1] - points[0]) * 0.5,
                _ => {}
            }
            proptest::prop_assert_eq!(min_width_fast(&points).to_bits(), min_width(&points).to_bits());
        }
    }

    proptest::proptest! {
        #[test]
        fn radix_order_equals_sorted_order(
            keys in proptest::collection::vec(proptest::num::u64::ANY, 0..3000),
            spread in 0u32..64,
            shift in 0u32..64,
            ties in 1u64..8,
        ) {
            // Keys over a few bits (skipped digits, runs of equal upper halves, many ties) up
            // to all 64.
            let keys: Vec<u64> = keys
                .iter()
                .map(|&k| ((k >> spread) / ties * ties).rotate_left(shift))
                .collect();
            proptest::prop_assert_eq!(order_by_key(&keys), order_by_key_naive(&keys));
        }
    }

    #[test]
    fn min_width_of_a_rectangle() {
        let r = crate::geometry::clip::rect(0.0, 0.0, 5.0, 0.25);
        assert!((min_width(&r) - 0.25).abs() < 1e-12);
    }
}
