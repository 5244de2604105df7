//! Crow's adjacent-polygon list (DESIGN §6): for every edge of every screen polygon, the
//! polygon across it, if any.
//!
//! Vertices are matched after welding exact duplicates: two screen vertices are the same
//! vertex when their position, depth and colour are bitwise equal. A mesh vertex projects to
//! the same position and depth in every polygon that uses it, so shared indices weld, and so
//! do triangle soups and meshes split only for attributes the renderer ignores. A vertex
//! whose polygons shade it to different colours does not weld: a split normal or colour, a
//! flat-shaded mesh (lit without normals, so each face has its own colour) or a front and a
//! back colour. So creases and colour boundaries have no neighbour, exactly the property the
//! paper uses to find them; and across every edge that keeps a neighbour depth and colour
//! are continuous, which is what lets the point sampler render it exactly (DESIGN §6).
//!
//! [`Adjacency::build`] welds without hash maps, in one pass over the vertices: the source
//! keys of a projected scene are dense mesh vertex indices, and a vertex of one key almost
//! always has the value of that key's first vertex, so a table indexed by the key finds each
//! vertex's likely twin (scenes with sparse keys sort packed `(key, vertex)` pairs with an
//! LSD radix sort instead). Values are compared across keys only among the first vertex of
//! each (key, value), sorted by a fingerprint of the value. A union-find whose roots are the
//! least vertex of their class joins the two, and the classes are numbered in order of their
//! least vertex in place. Edges are then bucketed by their lower welded vertex with a counting
//! sort and matched within each (small) bucket, reading only the vertex offsets, never the
//! polygons. [`Adjacency::build_naive`] is the plain twin (std's hash map of values, one sort
//! of all edge tuples) that the tests hold it to: the two are equal.

mod scene;

use std::collections::HashMap;

use super::{PolygonId, ScreenScene, ScreenVertex};

pub use scene::SceneAdjacency;

/// No polygon across this edge.
pub const NO_NEIGHBOUR: PolygonId = PolygonId::MAX;

/// Neighbours per polygon edge: edge `e` of polygon `p` runs from vertex `e` to `e + 1`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Adjacency {
    /// `neighbours[offsets[p] + e]` is the polygon across edge `e` of polygon `p`, or
    /// [`NO_NEIGHBOUR`].
    neighbours: Vec<PolygonId>,
    offsets: Vec<u32>,
    /// Number of weld classes (distinct vertices after welding).
    pub welded_vertices: usize,
}

/// The bits that make two vertices the same by value: position, depth and colour.
fn bits(v: &ScreenVertex) -> [u64; 5] {
    [
        v.pos.x.to_bits(),
        v.pos.y.to_bits(),
        v.z.to_bits(),
        (u64::from(v.color.x.to_bits()) << 32) | u64::from(v.color.y.to_bits()),
        u64::from(v.color.z.to_bits()),
    ]
}

/// The naive twin of [`weld`]: a hash map from value bits to the class of the first vertex
/// with them.
fn weld_naive(scene: &ScreenScene) -> (Vec<u32>, usize) {
    let mut by_value: HashMap<[u64; 5], u32> = HashMap::default();
    let classes = scene
        .polygons
        .iter()
        .flat_map(|p| &p.vertices)
        .map(|v| {
            let next = by_value.len() as u32;
            *by_value.entry(bits(v)).or_insert(next)
        })
        .collect();
    (classes, by_value.len())
}

/// `offsets[p]`: the first vertex (and edge) slot of polygon `p`; `offsets[n]` the total.
pub(crate) fn edge_offsets(scene: &ScreenScene) -> Vec<u32> {
    let mut offsets = Vec::with_capacity(scene.polygons.len() + 1);
    offsets.push(0u32);
    for p in &scene.polygons {
        offsets.push(offsets.last().unwrap() + p.vertices.len() as u32);
    }
    offsets
}

/// A 64-bit fingerprint of a vertex's value bits (equal bits, equal fingerprints).
fn fingerprint(bits: &[u64; 5]) -> u64 {
    let mut h = 0x243f_6a88_85a3_08d3u64;
    for &w in bits {
        h = (h ^ w).wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(29);
    }
    h ^= h >> 32;
    h.wrapping_mul(0xff51_afd7_ed55_8ccd)
}

/// Sorts `v` by its high 32 bits, stably: an LSD radix sort of the high words less their
/// least, in as few digits of at most 11 bits as their range needs (one for a dense range of
/// mesh keys). `scratch` is reused.
fn radix_sort_high(v: &mut Vec<u64>, scratch: &mut Vec<u64>) {
    const MAX_DIGIT: u32 = 11;
    let Some(least) = v.iter().map(|&x| x >> 32).min() else {
        return;
    };
    let most = v.iter().map(|&x| x >> 32).max().unwrap();
    let span = u64::BITS - (most - least).leading_zeros();
    if span == 0 {
        return;
    }
    let digits = span.div_ceil(MAX_DIGIT);
    let width = span.div_ceil(digits);
    let mask = (1usize << width) - 1;
    let digit = |x: u64, d: u32| (((x >> 32) - least) >> (d * width)) as usize & mask;
    let mut counts = vec![0usize; (mask + 1) * digits as usize];
    for &x in v.iter() {
        for d in 0..digits {
            counts[d as usize * (mask + 1) + digit(x, d)] += 1;
        }
    }
    scratch.clear();
    scratch.resize(v.len(), 0);
    for (d, count) in counts.chunks_mut(mask + 1).enumerate() {
        let mut at = 0;
        for c in count.iter_mut() {
            (*c, at) = (at, at + *c);
        }
        for &x in v.iter() {
            let k = digit(x, d as u32);
            scratch[count[k]] = x;
            count[k] += 1;
        }
        std::mem::swap(v, scratch);
    }
}

/// Root of `x` in the union-find `parent` (path halving).
fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up;
        x = up;
    }
    x
}

/// Joins the classes of `a` and `b`; the lesser root becomes the root, so every root is the
/// least vertex of its class.
fn union(parent: &mut [u32], a: u32, b: u32) {
    let (a, b) = (find(parent, a), find(parent, b));
    if a != b {
        parent[a.max(b) as usize] = a.min(b);
    }
}

/// The polygon across every edge slot of the polygons whose vertex classes are `class`
/// (polygon `p`'s vertices at `class[offsets[p]..offsets[p + 1]]`, `classes` classes), or
/// [`NO_NEIGHBOUR`]: an edge has a neighbour when exactly one other edge joins the same two
/// classes in the opposite direction (a consistently oriented manifold edge); edges shared by
/// three or more polygons, or by two polygons running the same direction, are left without
/// one. Edges are bucketed by their lower class with a counting sort and matched within each
/// (small) bucket, by sorting, not hashing.
pub(crate) fn match_edges(offsets: &[u32], mut class: Vec<u32>, classes: usize) -> Vec<PolygonId> {
    let polygons = offsets.len() - 1;
    let slots = class.len();
    assert!(slots < 1 << 31, "too many polygon vertices");
    // Bucket every non-degenerate edge by its lower vertex (a counting sort, filling each
    // bucket from its end): an edge `(upper, slot | forward << 31)` lands in bucket
    // `lower`, buckets in vertex order.
    const FORWARD: u32 = 1 << 31;
    let each_edge = |class: &[u32], f: &mut dyn FnMut(u32, u32, u32)| {
        for p in 0..polygons {
            let base = offsets[p] as usize;
            let ring = &class[base..offsets[p + 1] as usize];
            for (e, &a) in ring.iter().enumerate() {
                // The next vertex without a division: `%` is a slow instruction here.
                let b = ring.get(e + 1).copied().unwrap_or(ring[0]);
                if a != b {
                    let forward = if a < b { FORWARD } else { 0 };
                    f(a.min(b), a.max(b), (base + e) as u32 | forward);
                }
            }
        }
    };
    let mut end = vec![0u32; classes + 1];
    each_edge(&class, &mut |lower, _, _| end[lower as usize] += 1);
    for v in 0..classes {
        end[v + 1] += end[v];
    }
    // Packed as `upper << 32 | slot`: sorted as integers, in the order of the pairs.
    let mut bucketed = vec![0u64; end[classes] as usize];
    each_edge(&class, &mut |lower, upper, slot| {
        let at = &mut end[lower as usize];
        *at -= 1;
        bucketed[*at as usize] = (u64::from(upper) << 32) | u64::from(slot);
    });
    // `end[v]` is now where bucket `v` starts. The classes are done with: their buffer
    // now maps each slot to its polygon.
    for p in 0..polygons {
        class[offsets[p] as usize..offsets[p + 1] as usize].fill(p as u32);
    }
    let polygon = class;
    // Within a bucket, a run of exactly two edges to the same upper vertex running in
    // opposite directions is a manifold edge.
    let mut neighbours = vec![NO_NEIGHBOUR; slots];
    for v in 0..classes {
        let bucket = &mut bucketed[end[v] as usize..end[v + 1] as usize];
        if bucket.len() < 2 {
            continue;
        }
        bucket.sort_unstable();
        for run in bucket.chunk_by(|x, y| x >> 32 == y >> 32) {
            if let [x0, x1] = *run
                && (x0 ^ x1) as u32 & FORWARD != 0
            {
                let (s0, s1) = (
                    (x0 as u32 & !FORWARD) as usize,
                    (x1 as u32 & !FORWARD) as usize,
                );
                neighbours[s0] = polygon[s1];
                neighbours[s1] = polygon[s0];
            }
        }
    }
    neighbours
}

/// No representative (end of a chain, empty table slot).
const NONE: u32 = u32::MAX;

/// The first vertex of one key with one value: the weld compares values among these only.
/// The value's bits are kept here, not read from the polygon again: a key's later vertices
/// come polygons later (a mesh row later, on a grid), where the first polygon is seldom in
/// cache any more.
struct Rep {
    vertex: u32,
    /// The next representative of the same key (another value), or [`NONE`].
    next: u32,
    bits: [u64; 5],
}

/// Welds exact duplicates: returns the [`edge_offsets`], a class id per vertex, polygon by
/// polygon in order, the classes numbered in order of their first vertex; and the number of
/// classes. The classes are those of [`weld_naive`]: equal value bits.
///
/// Twins first ([`join_twins_by_table`], or [`join_twins_by_sort`] when the keys are not
/// dense): every vertex joins the first vertex of its key with its value, its
/// representative (usually one per key). Equal values of different keys are then found among
/// the representatives only ([`join_values`]).
fn weld(scene: &ScreenScene) -> (Vec<u32>, Vec<u32>, usize) {
    // At least three vertices a polygon.
    let mut parent = Vec::with_capacity(3 * scene.polygons.len());
    let mut reps = Vec::new();
    let mut offsets = Vec::with_capacity(scene.polygons.len() + 1);
    if !join_twins_by_table(scene, &mut offsets, &mut parent, &mut reps) {
        reps.clear();
        offsets = edge_offsets(scene);
        parent = vec![0; offsets[scene.polygons.len()] as usize];
        join_twins_by_sort(scene, &mut parent, &mut reps);
    }
    join_values(&mut parent, &reps);
    // Number the roots (each its class's least vertex) in vertex order, in place: every
    // vertex's parent is at most the vertex, so when vertex `i` comes, `parent[i]` is `i` (a
    // new class) or an earlier vertex, whose entry already holds its class.
    let mut next = 0u32;
    for i in 0..parent.len() {
        let up = parent[i];
        parent[i] = if up == i as u32 {
            next += 1;
            next - 1
        } else {
            parent[up as usize]
        };
    }
    (offsets, parent, next as usize)
}

/// Equal value bits, without a call to `memcmp`.
fn same_bits(a: &[u64; 5], b: &[u64; 5]) -> bool {
    a.iter().zip(b).fold(0, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// Joins twins (equal key and value) through a table indexed by the key, in one pass over
/// the polygons in order that also pushes their [`edge_offsets`] (and `parent`): the keys of
/// a projected scene are mesh vertex indices and a few fresh ones, dense from 0. Gives up
/// (returns false) at a key beyond 12 per polygon (4 per vertex at least), plus 64.
fn join_twins_by_table(
    scene: &ScreenScene,
    offsets: &mut Vec<u32>,
    parent: &mut Vec<u32>,
    reps: &mut Vec<Rep>,
) -> bool {
    // The first representative of each key.
    let mut head: Vec<u32> = Vec::new();
    let limit = 12 * scene.polygons.len() + 64;
    offsets.push(0);
    for poly in &scene.polygons {
        for v in &poly.vertices {
            let i = parent.len() as u32;
            let key = v.key as usize;
            if key >= limit {
                return false;
            }
            if key >= head.len() {
                head.resize((key + 1).max(2 * head.len()).min(limit), NONE);
            }
            let b = bits(v);
            let fresh = Rep {
                vertex: i,
                next: NONE,
                bits: b,
            };
            let mut r = head[key];
            if r == NONE {
                head[key] = reps.len() as u32;
                parent.push(i);
                reps.push(fresh);
                continue;
            }
            loop {
                let rep = &reps[r as usize];
                if same_bits(&rep.bits, &b) {
                    parent.push(rep.vertex);
                    break;
                }
                if rep.next == NONE {
                    reps[r as usize].next = reps.len() as u32;
                    parent.push(i);
                    reps.push(fresh);
                    break;
                }
                r = rep.next;
            }
        }
        offsets.push(parent.len() as u32);
    }
    true
}

/// Joins twins by sorting `(key, vertex)` pairs: in each run of one key, every vertex joins
/// the first vertex of its value in the run, which is a representative.
fn join_twins_by_sort(scene: &ScreenScene, parent: &mut [u32], reps: &mut Vec<Rep>) {
    let vertices: Vec<&ScreenVertex> = scene.polygons.iter().flat_map(|p| &p.vertices).collect();
    debug_assert_eq!(vertices.len(), parent.len());
    let mut pairs: Vec<u64> = vertices
        .iter()
        .enumerate()
        .map(|(i, v)| (u64::from(v.key) << 32) | i as u64)
        .collect();
    radix_sort_high(&mut pairs, &mut Vec::new());
    for run in pairs.chunk_by(|x, y| x >> 32 == y >> 32) {
        let from = reps.len();
        for &x in run {
            let i = x as u32;
            let b = bits(vertices[i as usize]);
            parent[i as usize] = match reps[from..].iter().find(|r| same_bits(&r.bits, &b)) {
                Some(twin) => twin.vertex,
                None => {
                    reps.push(Rep {
                        vertex: i,
                        next: NONE,
                        bits: b,
                    });
                    i
                }
            };
        }
    }
}

/// Joins the representatives of equal values: sorted by a fingerprint of the value, each run
/// of equal fingerprints is split by the values themselves.
fn join_values(parent: &mut [u32], reps: &[Rep]) {
    // Fingerprints wide enough that distinct values rarely share one (a collision only costs
    // a comparison), so the radix sort takes few digits.
    let wide = (usize::BITS - reps.len().leading_zeros() + 4).min(32);
    let mut pairs: Vec<u64> = reps
        .iter()
        .enumerate()
        .map(|(k, r)| ((fingerprint(&r.bits) >> (64 - wide)) << 32) | k as u64)
        .collect();
    radix_sort_high(&mut pairs, &mut Vec::new());
    let mut firsts: Vec<&Rep> = Vec::new();
    for run in pairs.chunk_by(|x, y| x >> 32 == y >> 32) {
        if run.len() < 2 {
            continue;
        }
        firsts.clear();
        for &x in run {
            let rep = &reps[x as u32 as usize];
            match firsts.iter().find(|f| same_bits(&f.bits, &rep.bits)) {
                Some(f) => union(parent, f.vertex, rep.vertex),
                None => firsts.push(rep),
            }
        }
    }
}

impl Adjacency {
    /// Builds the list from the screen vertices, welded by value ([`match_edges`] matches
    /// the edges).
    pub fn build(scene: &ScreenScene) -> Self {
        let (offsets, class, welded_vertices) = weld(scene);
        let neighbours = match_edges(&offsets, class, welded_vertices);
        Self {
            neighbours,
            offsets,
            welded_vertices,
        }
    }

    /// The list of `scene`: from the scene's prepared [`SceneAdjacency`] when it carries one
    /// ([`ScreenScene::adjacency`]), which costs one pass over the edges, else
    /// [`Adjacency::build`].
    pub fn of(scene: &ScreenScene) -> Self {
        match &scene.adjacency {
            Some(prepared) => prepared.screen_adjacency(scene),
            None => Adjacency::build(scene),
        }
    }

    /// The naive twin of [`Adjacency::build`], equal to it: welds with hash maps and matches
    /// edges by one sort of every edge tuple. For tests.
    pub fn build_naive(scene: &ScreenScene) -> Self {
        let (class, welded_vertices) = weld_naive(scene);
        let offsets = edge_offsets(scene);
        // Every edge as (lower vertex, upper vertex, forward?, polygon, slot), sorted so that
        // the edges along one vertex pair are adjacent: a run of exactly two running in opposite
        // directions is a manifold edge.
        let mut edges: Vec<(u32, u32, bool, u32, u32)> = Vec::with_capacity(class.len());
        for (p, poly) in scene.polygons.iter().enumerate() {
            let base = offsets[p] as usize;
            let n = poly.vertices.len();
            for e in 0..n {
                let a = class[base + e];
                let b = class[base + (e + 1) % n];
                if a != b {
                    edges.push((a.min(b), a.max(b), a < b, p as u32, (base + e) as u32));
                }
            }
        }
        edges.sort_unstable();
        let mut neighbours = vec![NO_NEIGHBOUR; class.len()];
        for run in edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
            if let [e0, e1] = run
                && e0.2 != e1.2
            {
                neighbours[e0.4 as usize] = e1.3;
                neighbours[e1.4 as usize] = e0.3;
            }
        }
        Self {
            neighbours,
            offsets,
            welded_vertices,
        }
    }

    /// The polygon across edge `edge` of polygon `poly`, if any.
    pub fn neighbour(&self, poly: PolygonId, edge: usize) -> Option<PolygonId> {
        let n = self.neighbours[self.offsets[poly as usize] as usize + edge];
        (n != NO_NEIGHBOUR).then_some(n)
    }

    /// All neighbours of polygon `poly`, edge by edge.
    pub fn neighbours(&self, poly: PolygonId) -> &[PolygonId] {
        let p = poly as usize;
        &self.neighbours[self.offsets[p] as usize..self.offsets[p + 1] as usize]
    }

    /// The [`edge_offsets`] of the scene it was built from.
    pub(crate) fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        (self.neighbours.len() + self.offsets.len()) * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, Vec3};

    fn quad_as_two_triangles(scene: &mut ScreenScene, color_b: Vec3) {
        let p = [
            DVec2::new(1.0, 1.0),
            DVec2::new(9.0, 1.5),
            DVec2::new(8.5, 9.0),
            DVec2::new(1.5, 8.0),
        ];
        scene.push_flat(&[p[0], p[1], p[2]], 0.5, Vec3::ONE);
        scene.push_flat(&[p[0], p[2], p[3]], 0.5, color_b);
    }

    #[test]
    fn triangles_sharing_an_edge_are_neighbours() {
        let mut s = ScreenScene::new(10, 10, Vec3::ZERO);
        quad_as_two_triangles(&mut s, Vec3::ONE);
        let adj = Adjacency::build(&s);
        // Edge 2 of the first triangle (p2 → p0) meets edge 0 of the second (p0 → p2).
        assert_eq!(adj.neighbour(0, 2), Some(1));
        assert_eq!(adj.neighbour(1, 0), Some(0));
        assert_eq!(
            adj.neighbours(0)
                .iter()
                .filter(|&&n| n != NO_NEIGHBOUR)
                .count(),
            1
        );
        assert_eq!(adj.welded_vertices, 4);
    }

    #[test]
    fn an_edge_shared_by_three_polygons_has_no_neighbour() {
        let mut s = ScreenScene::new(10, 10, Vec3::ZERO);
        let (a, b) = (DVec2::new(1.0, 1.0), DVec2::new(9.0, 1.0));
        s.push_flat(&[a, b, DVec2::new(5.0, 8.0)], 0.5, Vec3::ONE);
        s.push_flat(&[a, b, DVec2::new(5.0, -6.0)], 0.5, Vec3::ONE);
        let adj = Adjacency::build(&s);
        assert_eq!(adj.neighbour(0, 0), Some(1));
        s.push_flat(&[a, b, DVec2::new(4.0, -3.0)], 0.5, Vec3::ONE);
        let adj = Adjacency::build(&s);
        for p in 0..3 {
            assert!(adj.neighbours(p).iter().all(|&n| n == NO_NEIGHBOUR), "{p}");
        }
    }

    #[test]
    fn a_colour_boundary_has_no_neighbour() {
        let mut s = ScreenScene::new(10, 10, Vec3::ZERO);
        quad_as_two_triangles(&mut s, Vec3::new(1.0, 0.0, 0.0));
        let adj = Adjacency::build(&s);
        assert_eq!(adj.neighbour(0, 2), None);
        assert_eq!(adj.neighbour(1, 0), None);
    }

    #[test]
    fn shared_keys_with_different_colours_do_not_weld() {
        // Flat shading: the two triangles share the source vertices of their common edge
        // (keys), but each shades them with its own face colour. The edge is a crease.
        for (color_b, neighbours) in [(Vec3::ONE, true), (Vec3::new(0.5, 0.5, 1.0), false)] {
            let mut s = ScreenScene::new(10, 10, Vec3::ZERO);
            quad_as_two_triangles(&mut s, color_b);
            let shared = [s.polygons[0].vertices[0].key, s.polygons[0].vertices[2].key];
            s.polygons[1].vertices[0].key = shared[0];
            s.polygons[1].vertices[1].key = shared[1];
            let adj = Adjacency::build(&s);
            assert_eq!(adj, Adjacency::build_naive(&s));
            assert_eq!(adj.neighbour(0, 2).is_some(), neighbours, "{color_b}");
            assert_eq!(adj.neighbour(1, 0).is_some(), neighbours, "{color_b}");
            assert_eq!(adj.welded_vertices, if neighbours { 4 } else { 6 });
        }
    }
}
