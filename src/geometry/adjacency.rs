//! Crow's adjacent-polygon list (DESIGN §6): for every edge of every screen polygon, the
//! polygon across it, if any.
//!
//! Vertices are matched after welding exact duplicates: two screen vertices are the same
//! vertex when their source keys are equal or when their position, depth and colour are
//! bitwise equal (so triangle soups, and meshes split only for attributes the renderer
//! ignores, still find their neighbours). Vertices that a mesh split for a normal or a
//! colour shade to different colours and stay apart, so creases and colour boundaries have
//! no neighbour — exactly the property the paper uses to find them.

use std::collections::HashMap as StdHashMap;
use std::hash::{BuildHasherDefault, Hasher};

use super::{PolygonId, ScreenScene, ScreenVertex};

/// A multiply–xorshift hasher for the integer keys here (vertex bits, vertex and edge ids):
/// std's SipHash resists adversarial keys, which these are not, at several times the cost —
/// welding dominated the tag phase on a 200k-triangle mesh with it.
#[derive(Default)]
struct IntHasher(u64);

impl Hasher for IntHasher {
    fn finish(&self) -> u64 {
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^ (h >> 33)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u32(&mut self, v: u32) {
        self.write_u64(u64::from(v));
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(23) ^ v).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
}

type HashMap<K, V> = StdHashMap<K, V, BuildHasherDefault<IntHasher>>;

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

/// Welds exact duplicates: returns a class id per vertex, polygon by polygon in order.
fn weld(scene: &ScreenScene) -> (Vec<u32>, usize) {
    fn bits(v: &ScreenVertex) -> [u64; 5] {
        [
            v.pos.x.to_bits(),
            v.pos.y.to_bits(),
            v.z.to_bits(),
            (u64::from(v.color.x.to_bits()) << 32) | u64::from(v.color.y.to_bits()),
            u64::from(v.color.z.to_bits()),
        ]
    }
    let total: usize = scene.polygons.iter().map(|p| p.vertices.len()).sum();
    let mut by_key: HashMap<u32, u32> =
        HashMap::with_capacity_and_hasher(total, Default::default());
    let mut by_value: HashMap<[u64; 5], u32> =
        HashMap::with_capacity_and_hasher(total, Default::default());
    // Union of the two relations, resolved with a small union-find.
    let mut parent: Vec<u32> = Vec::with_capacity(total);
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    let mut ids = Vec::with_capacity(total);
    for v in scene.polygons.iter().flat_map(|p| &p.vertices) {
        let me = parent.len() as u32;
        parent.push(me);
        for other in [by_key.get(&v.key).copied(), by_value.get(&bits(v)).copied()]
            .into_iter()
            .flatten()
        {
            let (a, b) = (find(&mut parent, me), find(&mut parent, other));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
        by_key.entry(v.key).or_insert(me);
        by_value.entry(bits(v)).or_insert(me);
        ids.push(me);
    }
    // Compact the roots to 0..n in first-seen order.
    let mut compact: HashMap<u32, u32> = HashMap::default();
    let classes = ids
        .iter()
        .map(|&i| {
            let root = find(&mut parent, i);
            let next = compact.len() as u32;
            *compact.entry(root).or_insert(next)
        })
        .collect();
    (classes, compact.len())
}

impl Adjacency {
    /// Builds the list. An edge has a neighbour when exactly one other edge joins the same two
    /// welded vertices in the opposite direction (a consistently oriented manifold edge);
    /// edges shared by three or more polygons, or by two polygons running the same direction,
    /// are left without one. Edges are matched by sorting, not hashing.
    pub fn build(scene: &ScreenScene) -> Self {
        let (class, welded_vertices) = weld(scene);
        let mut offsets = Vec::with_capacity(scene.polygons.len() + 1);
        offsets.push(0u32);
        for p in &scene.polygons {
            offsets.push(offsets.last().unwrap() + p.vertices.len() as u32);
        }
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
}
