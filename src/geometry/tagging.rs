//! Selective filtering (Crow, "Improved Efficiency Through Selective Filtering"; DESIGN §6):
//! before any hidden-surface work, tag the edges that can alias and the pixels whose filter
//! footprint they enter, so that the expensive coverage records are kept only there.
//!
//! An edge is tagged when it has no neighbour in the [`Adjacency`] list (surface edges, and —
//! because meshes split vertices there — creases and colour boundaries), when its neighbour
//! faces the other way (a silhouette of a double-sided surface), or when its polygon is small
//! or thin (Crow's rounded cube seen from afar). Untagged edges join two front-facing polygons
//! of one smooth surface; they are point-sampled with the watertight fill rule.
//!
//! One discontinuity is not an edge of any polygon: the line where two interpenetrating
//! polygons cross. Tagging finds those lines too (pairs of overlapping polygons, binned by
//! screen tile, whose depth difference changes sign over their overlap; neighbours in the
//! adjacency list only touch, and are skipped) and tags the pixels along them, so that the
//! records resolve them per sub-sample.
//!
//! [`Tags::build`] is the fast path, equal bit for bit to [`Tags::build_naive`] (the plain
//! loops, kept as the twin the tests hold it to), in two steps. [`PolygonShapes::gather`]
//! does not need the adjacency, so records run it while the adjacency is welded: one
//! parallel pass over the polygons takes what tagging needs of each (a `Shape`: bounds and
//! depth range; the small-or-thin flag; the facing; the tiles and left side for the
//! interpenetration search; triangles take fixed-size paths), then sorts the polygons once by
//! their left side (a radix sort) and bins them by tile with a counting sort in that order.
//! [`Tags::from_shapes`] tags the edges from the flags and the neighbours' facings alone, so a
//! polygon's vertices are read again only for a tagged edge, and sweeps each tile's bin,
//! testing tile ownership and depth ranges first; pixels are marked a row span at a time with
//! word operations, in parallel bands of the bitmap. Everything is combined in a fixed order,
//! and marking is an OR, so the result does not depend on the number of threads. Floors and
//! ceilings are taken with integer casts (`floor_i64`): the baseline x86-64 target calls libm
//! for `f64::floor`. On `mesh-field` the whole tag phase (adjacency and tags) went from about
//! 315 ms to about 55 ms on one thread, on `layers-20k` from 75 ms to 33 ms; since then
//! skipping neighbours in the interpenetration search (99k pairs tested, 213 now) and reading
//! the neighbours' facings from a packed array took `Tags::build` on `mesh-field` from about
//! 60 to 30 ms on one thread: the time had been cache misses, not instructions (163 → 152 M).

use bitvec::vec::BitVec;
use glam::DVec2;
use rayon::prelude::*;

use super::adjacency::{Adjacency, edge_offsets};
use super::floor::{ceil_i64, floor_i64};
use super::{Facing, ScreenPolygon, ScreenScene, ScreenVertex};
use crate::ordered::ordered_bits_f64;

/// Thresholds for tagging small and thin polygons.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TagOptions {
    /// A polygon of area below this many square pixels has every edge tagged. Default 1.0.
    pub small_area: f64,
    /// A polygon narrower than this many pixels (its least width across any edge direction)
    /// has every edge tagged. Default 1.0.
    pub thin_width: f64,
    /// Tag the pixels along lines where two polygons' depths cross. Default true.
    pub intersections: bool,
}

impl TagOptions {
    /// The documented defaults.
    pub const DEFAULT: TagOptions = TagOptions {
        small_area: 1.0,
        thin_width: 1.0,
        intersections: true,
    };
}

impl Default for TagOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Edge tags per polygon and the tagged-pixel bitmap.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Tags {
    /// `edge_tags[offsets[p] + e]`: edge `e` of polygon `p` is tagged.
    edge_tags: BitVec,
    offsets: Vec<u32>,
    /// One bit per pixel, row-major: the pixel's filter footprint meets a tagged edge.
    pub pixels: BitVec,
    /// Number of tagged edges.
    pub tagged_edges: usize,
    /// Number of polygons tagged as small or thin.
    pub small_polygons: usize,
    /// Number of interpenetration lines tagged.
    pub intersection_lines: usize,
}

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

impl Tags {
    /// Tags `scene`, whose adjacent-polygon list is `adjacency`, for a filter of radius
    /// `radius` (pixels).
    ///
    /// In parallel where it pays, deterministically: polygons in fixed chunks, tiles one by
    /// one, the results concatenated in order; the pixels are marked last, in bands of
    /// words, each band by one task (marking is an OR, so the order does not matter).
    pub fn build(
        scene: &ScreenScene,
        adjacency: &Adjacency,
        radius: f64,
        options: &TagOptions,
    ) -> Tags {
        Tags::from_shapes(
            scene,
            adjacency,
            &PolygonShapes::gather(scene, options),
            radius,
        )
    }

    /// [`Tags::build`] from the polygons' shapes, which do not need the adjacency (so the two
    /// can be built at the same time): the edge tags, the interpenetration lines and the
    /// marking, under the options the shapes were gathered for.
    pub fn from_shapes(
        scene: &ScreenScene,
        adjacency: &Adjacency,
        shapes: &PolygonShapes,
        radius: f64,
    ) -> Tags {
        let offsets = adjacency.offsets().to_vec();
        assert_eq!(
            offsets.len(),
            scene.polygons.len() + 1,
            "adjacency of another scene"
        );
        assert_eq!(
            shapes.small.len(),
            scene.polygons.len(),
            "shapes of another scene"
        );
        let parts: Vec<EdgeTags> = (0..scene.polygons.len())
            .into_par_iter()
            .step_by(POLYGON_CHUNK)
            .map(|first| {
                let polygons = first..(first + POLYGON_CHUNK).min(scene.polygons.len());
                tag_edges(scene, adjacency, &offsets, shapes, polygons)
            })
            .collect();
        let mut edge_tags = BitVec::repeat(false, *offsets.last().unwrap() as usize);
        let mut tagged_edges = 0;
        let mut segments = Vec::new();
        for part in parts {
            tagged_edges += part.slots.len();
            for slot in part.slots {
                edge_tags.set(slot as usize, true);
            }
            segments.extend(part.segments);
        }
        let intersection_lines = match &shapes.bins {
            Some(bins) => {
                let lines = intersection_segments(scene, adjacency, &shapes.shapes, bins);
                segments.extend_from_slice(&lines);
                lines.len()
            }
            None => 0,
        };
        let mut pixels = BitVec::repeat(false, scene.pixel_count());
        mark_segments(&mut pixels, scene.width, scene.height, &segments, radius);
        Tags {
            edge_tags,
            offsets,
            pixels,
            tagged_edges,
            small_polygons: shapes.small.iter().filter(|&&s| s).count(),
            intersection_lines,
        }
    }

    /// The naive twin of [`Tags::build`], equal to it: polygon by polygon, then every pair of
    /// polygons sharing a tile, marking pixel by pixel. For tests.
    pub fn build_naive(
        scene: &ScreenScene,
        adjacency: &Adjacency,
        radius: f64,
        options: &TagOptions,
    ) -> Tags {
        let offsets = edge_offsets(scene);
        let mut edge_tags = BitVec::repeat(false, *offsets.last().unwrap() as usize);
        let mut pixels = BitVec::repeat(false, scene.pixel_count());
        let mut tagged_edges = 0;
        let mut small_polygons = 0;
        let mut points = Vec::new();
        for (p, poly) in scene.polygons.iter().enumerate() {
            points.clear();
            points.extend(poly.points());
            let small = poly.area() < options.small_area || min_width(&points) < options.thin_width;
            small_polygons += usize::from(small);
            let n = points.len();
            for e in 0..n {
                let tagged = small
                    || match adjacency.neighbour(poly.id, e) {
                        None => true,
                        Some(q) => scene.polygons[q as usize].facing != poly.facing,
                    };
                if tagged {
                    edge_tags.set(offsets[p] as usize + e, true);
                    tagged_edges += 1;
                    mark_segment(
                        &mut pixels,
                        scene.width,
                        scene.height,
                        points[e],
                        points[(e + 1) % n],
                        radius,
                    );
                }
            }
        }
        let intersection_lines = if options.intersections {
            mark_intersections_naive(scene, adjacency, &mut pixels, radius)
        } else {
            0
        };
        Tags {
            edge_tags,
            offsets,
            pixels,
            tagged_edges,
            small_polygons,
            intersection_lines,
        }
    }

    /// Every pixel tagged (records everywhere: `--tagging off`), every edge tagged.
    pub fn everything(scene: &ScreenScene) -> Tags {
        let offsets: Vec<u32> = std::iter::once(0)
            .chain(scene.polygons.iter().scan(0u32, |acc, p| {
                *acc += p.vertices.len() as u32;
                Some(*acc)
            }))
            .collect();
        let edges = *offsets.last().unwrap() as usize;
        Tags {
            edge_tags: BitVec::repeat(true, edges),
            offsets,
            pixels: BitVec::repeat(true, scene.pixel_count()),
            tagged_edges: edges,
            small_polygons: 0,
            intersection_lines: 0,
        }
    }

    /// Whether edge `edge` of `poly` is tagged.
    pub fn edge(&self, poly: &ScreenPolygon, edge: usize) -> bool {
        self.edge_tags[self.offsets[poly.id as usize] as usize + edge]
    }

    /// Whether any edge of `poly` is tagged.
    pub fn any_edge(&self, poly: &ScreenPolygon) -> bool {
        let p = poly.id as usize;
        self.edge_tags[self.offsets[p] as usize..self.offsets[p + 1] as usize].any()
    }

    /// Number of tagged pixels.
    pub fn tagged_pixels(&self) -> usize {
        self.pixels.count_ones()
    }

    /// Bytes held by the bitmaps.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.pixels.as_raw_slice())
            + std::mem::size_of_val(self.edge_tags.as_raw_slice())
            + self.offsets.len() * 4
    }
}

/// Polygons per parallel task of [`Tags::build`].
const POLYGON_CHUNK: usize = 4096;

/// What the interpenetration search needs of one polygon, gathered in the pass that tags its
/// edges.
struct Shape {
    /// Bounds `[x0, y0, x1, y1]` and depth range `[z0, z1]`.
    bounds: [f64; 6],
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
fn triangle(poly: &ScreenPolygon) -> Option<[DVec2; 3]> {
    match poly.vertices.as_slice() {
        [a, b, c] => Some([a.pos, b.pos, c.pos]),
        _ => None,
    }
}

/// Small or thin, as [`Tags::build_naive`] decides (`poly.area()` is this signed area, of a
/// fresh copy of the points).
#[inline(always)]
fn is_small(points: &[DVec2], options: &TagOptions) -> bool {
    super::clip::signed_area(points) < options.small_area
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
    shapes: Vec<Shape>,
    small: Vec<bool>,
    /// Packed: the edge tags read it for every neighbour, whose polygon is seldom in cache.
    facing: Vec<Facing>,
    /// The interpenetration search's bins, when the options ask for it.
    bins: Option<TileBins>,
}

/// The polygons binned by screen tile for the interpenetration search, each bin in the order
/// of the boxes' left sides.
struct TileBins {
    tiles_x: usize,
    tiles_y: usize,
    /// Each shape's tiles `x0..=x1` × `y0..=y1` as `[x0, x1, y0, y1]` (an empty range when
    /// its box is off screen).
    ranges: Vec<[u32; 4]>,
    /// Tile `t`'s bin is `binned[start[t]..start[t + 1]]`.
    start: Vec<u32>,
    binned: Vec<u32>,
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
fn tile_of(v: f64, n: usize) -> usize {
    (((v / TILE) as i64).max(0) as usize).min(n - 1)
}

impl PolygonShapes {
    /// Gathers the shapes of `scene`'s polygons for `options`, in parallel, then bins them
    /// by tile (a counting sort in the order of their left sides).
    pub fn gather(scene: &ScreenScene, options: &TagOptions) -> Self {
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
        // Each polygon's shape, small flag, facing, tile range and left side, in columns.
        type Columns = (
            (Vec<Shape>, Vec<bool>),
            (Vec<Facing>, (Vec<[u32; 4]>, Vec<u64>)),
        );
        let ((shapes, small), (facing, (ranges, keys))): Columns = scene
            .polygons
            .par_iter()
            .map_init(Vec::new, |points, poly| {
                let (shape, small) = Shape::of(poly, options, points);
                let (r, key) = if options.intersections {
                    (range(&shape.bounds), ordered_bits_f64(shape.bounds[0]))
                } else {
                    ([1, 0, 1, 0], 0)
                };
                ((shape, small), (poly.facing, (r, key)))
            })
            .unzip();
        let bins = options.intersections.then(|| {
            let tiles = tiles_x * tiles_y;
            let mut start = vec![0u32; tiles + 1];
            for r in &ranges {
                each_tile(r, tiles_x, |t| start[t + 1] += 1);
            }
            for t in 0..tiles {
                start[t + 1] += start[t];
            }
            let mut fill = start.clone();
            let mut binned = vec![0u32; start[tiles] as usize];
            for k in by_left_side(&keys) {
                each_tile(&ranges[k as usize], tiles_x, |t| {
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
            }
        });
        Self {
            shapes,
            small,
            facing,
            bins,
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.shapes.as_slice())
            + self.small.len()
            + std::mem::size_of_val(self.facing.as_slice())
            + self.bins.as_ref().map_or(0, |b| {
                std::mem::size_of_val(b.ranges.as_slice()) + (b.start.len() + b.binned.len()) * 4
            })
    }
}

/// The tagged edges of a range of polygons, in order.
struct EdgeTags {
    /// Edge slots tagged, in order.
    slots: Vec<u32>,
    /// Their segments, in the same order.
    segments: Vec<(DVec2, DVec2)>,
}

/// Tags the edges of the polygons `polygons` (the per-polygon loop of [`Tags::build_naive`],
/// without marking), from their shapes' small flags, their neighbours and the neighbours'
/// facing: only a tagged edge reads its polygon.
fn tag_edges(
    scene: &ScreenScene,
    adjacency: &Adjacency,
    offsets: &[u32],
    shapes: &PolygonShapes,
    polygons: std::ops::Range<usize>,
) -> EdgeTags {
    let mut out = EdgeTags {
        slots: Vec::new(),
        segments: Vec::new(),
    };
    let facing = &shapes.facing;
    for p in polygons {
        let neighbours = adjacency.neighbours(p as u32);
        let mut tag = |e: usize| {
            let v = &scene.polygons[p].vertices;
            out.slots.push(offsets[p] + e as u32);
            out.segments.push((v[e].pos, v[(e + 1) % v.len()].pos));
        };
        if shapes.small[p] {
            (0..neighbours.len()).for_each(&mut tag);
            continue;
        }
        let open = |q: u32| q == super::adjacency::NO_NEIGHBOUR || facing[q as usize] != facing[p];
        // A triangle's three edges unrolled.
        if let &[q0, q1, q2] = neighbours {
            for (e, q) in [q0, q1, q2].into_iter().enumerate() {
                if open(q) {
                    tag(e);
                }
            }
            continue;
        }
        for (e, &q) in neighbours.iter().enumerate() {
            if open(q) {
                tag(e);
            }
        }
    }
    out
}

/// Marks the footprint pixels of every segment ([`mark_segment`] for each), a row span at a
/// time with word operations, in parallel over bands of words of the bitmap.
fn mark_segments(
    pixels: &mut BitVec,
    width: u32,
    height: u32,
    segments: &[(DVec2, DVec2)],
    r: f64,
) {
    let w = width as usize;
    let raw = pixels.as_raw_mut_slice();
    if w == 0 || raw.is_empty() || segments.is_empty() {
        return;
    }
    let bits = usize::BITS as usize;
    let rows: Vec<(i64, i64)> = segments
        .iter()
        .map(|&(a, b)| footprint_rows(height, a, b, r))
        .collect();
    let bands = 4 * rayon::current_num_threads();
    let band_words = raw.len().div_ceil(bands).max(64);
    raw.par_chunks_mut(band_words)
        .enumerate()
        .for_each(|(k, words)| {
            let bit0 = k * band_words * bits;
            let bit1 = bit0 + words.len() * bits;
            let (row0, row1) = ((bit0 / w) as i64, ((bit1 - 1) / w) as i64);
            for (&(a, b), &(j0, j1)) in segments.iter().zip(&rows) {
                for j in j0.max(row0)..=j1.min(row1) {
                    if let Some((i0, i1)) = footprint_span(width, a, b, r, j) {
                        let row = j as usize * w;
                        let start = (row + i0 as usize).max(bit0);
                        let end = (row + i1 as usize + 1).min(bit1);
                        fill_bits(words, start.saturating_sub(bit0), end.saturating_sub(bit0));
                    }
                }
            }
        });
}

/// Sets bits `start..end` of `words` (least significant bit first, as the bitmap's order).
fn fill_bits(words: &mut [usize], start: usize, end: usize) {
    if start >= end {
        return;
    }
    let bits = usize::BITS as usize;
    let (w0, w1) = (start / bits, (end - 1) / bits);
    let low = !0usize << (start % bits);
    let high = !0usize >> (bits - 1 - (end - 1) % bits);
    if w0 == w1 {
        words[w0] |= low & high;
    } else {
        words[w0] |= low;
        words[w0 + 1..w1].fill(!0);
        words[w1] |= high;
    }
}

/// Marks every pixel whose footprint `[cx − r, cx + r] × [cy − r, cy + r]` meets the segment
/// `a–b` (conservatively: the footprint test uses closed intervals, so an edge exactly on the
/// footprint boundary tags the pixel).
pub fn mark_segment(pixels: &mut BitVec, width: u32, height: u32, a: DVec2, b: DVec2, r: f64) {
    let raw = pixels.as_raw_mut_slice();
    let bits = usize::BITS as usize;
    segment_footprint_pixels(width, height, a, b, r, |idx| {
        raw[idx / bits] |= 1usize << (idx % bits);
    });
}

/// Calls `f` with the row-major index of every pixel of a `width × height` image whose
/// footprint of radius `r` meets the segment `a–b` (closed intervals), row by row.
pub fn segment_footprint_pixels(
    width: u32,
    height: u32,
    a: DVec2,
    b: DVec2,
    r: f64,
    mut f: impl FnMut(usize),
) {
    let w = width as i64;
    let (j0, j1) = footprint_rows(height, a, b, r);
    for j in j0..=j1 {
        if let Some((i0, i1)) = footprint_span(width, a, b, r, j) {
            for i in i0..=i1 {
                f((j * w + i) as usize);
            }
        }
    }
}

/// The rows `j0..=j1` (within the image) whose footprints' y-range meets the segment `a–b`.
fn footprint_rows(height: u32, a: DVec2, b: DVec2, r: f64) -> (i64, i64) {
    // Pixel j's footprint spans y in [j + 0.5 - r, j + 0.5 + r].
    let j0 = ceil_i64(a.y.min(b.y) - r - 0.5).max(0);
    let j1 = floor_i64(a.y.max(b.y) + r - 0.5).min(height as i64 - 1);
    (j0, j1)
}

/// The pixels `i0..=i1` of row `j` (within the image) whose footprint meets the segment
/// `a–b`, if any.
fn footprint_span(width: u32, a: DVec2, b: DVec2, r: f64, j: i64) -> Option<(i64, i64)> {
    let cy = j as f64 + 0.5;
    // The part of the segment inside the footprint's y-range.
    let (t0, t1) = segment_y_range(a, b, cy - r, cy + r);
    if t0 > t1 {
        return None;
    }
    let xa = a.x + (b.x - a.x) * t0;
    let xb = a.x + (b.x - a.x) * t1;
    let i0 = ceil_i64(xa.min(xb) - r - 0.5).max(0);
    let i1 = floor_i64(xa.max(xb) + r - 0.5).min(width as i64 - 1);
    (i0 <= i1).then_some((i0, i1))
}

/// Side of the square screen tiles that bin polygons for the intersection search, pixels.
const TILE: f64 = 16.0;

/// Tags the pixels along every line where two overlapping polygons' depth planes cross inside
/// their common region; returns the number of such lines. The naive twin of
/// [`intersection_segments`]: every pair of polygons in each tile.
///
/// Neighbours (polygons that share an edge in `adjacency`) are not tested: they share the
/// edge's ends in position and depth, so their depth planes meet on its line, and they lie on
/// either side of it. They touch; they do not cross.
fn mark_intersections_naive(
    scene: &ScreenScene,
    adjacency: &Adjacency,
    pixels: &mut BitVec,
    radius: f64,
) -> usize {
    let tiles_x = (scene.width as f64 / TILE).ceil().max(1.0) as usize;
    let tiles_y = (scene.height as f64 / TILE).ceil().max(1.0) as usize;
    let bounds: Vec<(DVec2, DVec2)> = scene.polygons.iter().map(|p| p.bounds()).collect();
    let z_range = |p: &ScreenPolygon| {
        p.vertices
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v.z), hi.max(v.z))
            })
    };
    let ranges: Vec<(f64, f64)> = scene.polygons.iter().map(z_range).collect();
    let tile_of = |v: f64, n: usize| ((v / TILE).floor().max(0.0) as usize).min(n - 1);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); tiles_x * tiles_y];
    for (k, (lo, hi)) in bounds.iter().enumerate() {
        if hi.x < 0.0 || hi.y < 0.0 || lo.x > scene.width as f64 || lo.y > scene.height as f64 {
            continue;
        }
        for ty in tile_of(lo.y, tiles_y)..=tile_of(hi.y, tiles_y) {
            for tx in tile_of(lo.x, tiles_x)..=tile_of(hi.x, tiles_x) {
                bins[ty * tiles_x + tx].push(k as u32);
            }
        }
    }
    let mut lines = 0;
    let mut a_pts = Vec::new();
    let mut b_pts = Vec::new();
    for (t, bin) in bins.iter().enumerate() {
        let (tx, ty) = (t % tiles_x, t / tiles_x);
        for (n, &i) in bin.iter().enumerate() {
            for &j in &bin[n + 1..] {
                let (i, j) = (i as usize, j as usize);
                let (lo_i, hi_i) = bounds[i];
                let (lo_j, hi_j) = bounds[j];
                let lo = lo_i.max(lo_j);
                let hi = hi_i.min(hi_j);
                // Overlapping boxes and depth ranges; count the pair in the first tile only.
                if lo.x >= hi.x || lo.y >= hi.y {
                    continue;
                }
                if ranges[i].1 < ranges[j].0 || ranges[j].1 < ranges[i].0 {
                    continue;
                }
                if tile_of(lo.x, tiles_x) != tx || tile_of(lo.y, tiles_y) != ty {
                    continue;
                }
                if adjacency.neighbours(i as u32).contains(&(j as u32)) {
                    continue;
                }
                let (pi, pj) = (&scene.polygons[i], &scene.polygons[j]);
                a_pts.clear();
                a_pts.extend(pi.points());
                b_pts.clear();
                b_pts.extend(pj.points());
                if let Some((a, b)) = crossing(pi, pj, &a_pts, &b_pts) {
                    mark_segment(pixels, scene.width, scene.height, a, b, radius);
                    lines += 1;
                }
            }
        }
    }
    lines
}

/// The segment of the line where the depth planes of `pi` and `pj` cross inside their common
/// region, when they overlap with positive area and their depth difference changes sign over
/// it. `a_pts` and `b_pts` are their points. Inlined, so that a triangle pair's screening
/// unrolls for arrays of three.
#[inline]
fn crossing(
    pi: &ScreenPolygon,
    pj: &ScreenPolygon,
    a_pts: &[DVec2],
    b_pts: &[DVec2],
) -> Option<(DVec2, DVec2)> {
    // Screen pairs that cannot overlap (e.g. neighbours across a shared edge) without
    // clipping.
    if super::clip::separated(a_pts, b_pts, 1e-9) {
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
    let common = super::clip::intersect(a_pts, b_pts);
    if super::clip::signed_area(&common) <= 1e-12 {
        return None;
    }
    let diff = super::Plane {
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
    let line = super::clip::HalfPlane {
        normal: DVec2::new(diff.a, diff.b),
        offset: -diff.c,
    };
    let on_line: Vec<DVec2> = super::clip::clip_to_half_plane(&common, line)
        .into_iter()
        .filter(|p| diff.at(p.x, p.y).abs() <= 1e-9 * (1.0 + diff.c.abs()))
        .collect();
    Some((*on_line.first()?, *on_line.last()?))
}

/// The crossing segments ([`crossing`]) of every pair of polygons, not neighbours, whose boxes
/// overlap with positive area and whose depth ranges meet, in no particular order but
/// deterministically.
///
/// The polygons come sorted once by their boxes' left side ([`by_left_side`]) and binned by
/// screen tile in that order ([`TileBins`]), so each tile's bin is sorted as a per-tile sort
/// would leave it; each tile, in parallel, sweeps its bin, so only
/// pairs whose boxes overlap in `x` are looked at. A pair is taken in the tile holding the
/// least corner of the two boxes' intersection only, as in [`mark_intersections_naive`].
fn intersection_segments(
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

/// The indices of the shapes in the order of their boxes' left sides (`keys`, their
/// [`ordered_bits_f64`], in `f64::total_cmp`'s order), ties by index: the order the tiles'
/// sweeps want.
fn by_left_side(keys: &[u64]) -> Vec<u32> {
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

/// The parameter range `[t0, t1]` of `a + t(b − a)`, `t ∈ [0, 1]`, with `y0 ≤ y ≤ y1`.
fn segment_y_range(a: DVec2, b: DVec2, y0: f64, y1: f64) -> (f64, f64) {
    let dy = b.y - a.y;
    if dy == 0.0 {
        return if a.y >= y0 && a.y <= y1 {
            (0.0, 1.0)
        } else {
            (1.0, 0.0)
        };
    }
    let ta = (y0 - a.y) / dy;
    let tb = (y1 - a.y) / dy;
    (ta.min(tb).max(0.0), ta.max(tb).min(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn a_lone_square_tags_its_outline_only() {
        let mut s = ScreenScene::new(32, 32, Vec3::ZERO);
        s.push_flat(
            &crate::geometry::clip::rect(4.25, 4.25, 27.75, 27.75),
            0.5,
            Vec3::ONE,
        );
        let adj = Adjacency::build(&s);
        let tags = Tags::build(&s, &adj, 0.5, &TagOptions::DEFAULT);
        assert_eq!(tags.tagged_edges, 4);
        // Box footprint: pixel i is tagged when [i, i+1] meets the edge x = 4.25 → i = 4 only.
        let tagged = |i: usize, j: usize| tags.pixels[j * 32 + i];
        assert!(tagged(4, 10) && !tagged(3, 10) && !tagged(5, 10));
        assert!(tagged(27, 10) && !tagged(26, 10));
        assert!(!tagged(15, 15));
        // The outline of a 23.5 px square touches 4 rows/columns of 24 pixels, less corners.
        assert_eq!(tags.tagged_pixels(), 4 * 24 - 4);
    }

    #[test]
    fn small_polygons_are_tagged_whole() {
        let mut s = ScreenScene::new(8, 8, Vec3::ZERO);
        s.push_flat(
            &crate::geometry::clip::rect(3.1, 3.1, 3.6, 3.4),
            0.5,
            Vec3::ONE,
        );
        let adj = Adjacency::build(&s);
        let tags = Tags::build(&s, &adj, 0.5, &TagOptions::DEFAULT);
        assert_eq!(tags.small_polygons, 1);
        assert_eq!(tags.tagged_pixels(), 1);
    }

    #[test]
    fn interpenetration_lines_are_tagged() {
        let mut s = ScreenScene::new(32, 32, Vec3::ZERO);
        s.push_flat(
            &crate::geometry::clip::rect(2.0, 2.0, 30.0, 30.0),
            0.5,
            Vec3::ONE,
        );
        // A second square tilted in depth: z = 0.5 at x = 16.3, so the planes cross there.
        let id = s
            .push_flat(
                &crate::geometry::clip::rect(4.0, 4.0, 28.0, 28.0),
                0.5,
                Vec3::X,
            )
            .unwrap();
        let p = &mut s.polygons[id as usize];
        p.depth = crate::geometry::Plane {
            a: 0.01,
            b: 0.0,
            c: 0.5 - 0.163,
        };
        let adj = Adjacency::build(&s);
        let tags = Tags::build(&s, &adj, 0.5, &TagOptions::DEFAULT);
        assert_eq!(tags.intersection_lines, 1);
        assert!(tags.pixels[16 * 32 + 16]);
        assert!(!tags.pixels[16 * 32 + 10]);
        let off = TagOptions {
            intersections: false,
            ..TagOptions::DEFAULT
        };
        assert!(!Tags::build(&s, &adj, 0.5, &off).pixels[16 * 32 + 16]);
    }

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

    #[test]
    fn min_width_of_a_rectangle() {
        let r = crate::geometry::clip::rect(0.0, 0.0, 5.0, 0.25);
        assert!((min_width(&r) - 0.25).abs() < 1e-12);
    }
}
