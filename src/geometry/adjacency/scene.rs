//! The adjacent-polygon list of the scene's meshes: Crow keeps it in the object database, so it
//! is built once per scene from object-space vertex values and does not depend on the view.
//!
//! [`SceneAdjacency::build`] welds each mesh's vertices by value (position, normal and colour,
//! bit for bit, the material being the mesh's) and matches the mesh polygons' edges between
//! the welded vertices ([`match_edges`]): a crease or colour boundary splits vertices, so it
//! has no neighbour, exactly as on the screen. Meshes are welded apart, so no edge has a
//! neighbour in another mesh.
//!
//! Per frame, [`SceneAdjacency::screen_adjacency`] carries the list to a projected
//! [`ScreenScene`] in one pass over its edges: a screen polygon's `surface` and `source` name
//! its mesh polygon and its vertex keys the mesh vertices, so each screen edge finds its mesh
//! edge, and the polygon across it is the screen polygon of the neighbouring mesh polygon
//! when that one was projected into exactly one screen polygon. What the view decides stays
//! per frame: a pair is kept only when the two screen polygons share the edge's two vertices
//! in opposite directions with equal position, depth and shaded colour (the screen list's own
//! test, [`Adjacency::build`]), so face-normal shading, back faces and clipping are judged on
//! the screen. The result is conservative against [`Adjacency::build`]: it finds no pair the
//! screen weld would not (a neighbour only ever goes missing — across meshes, across the
//! diagonals of a triangulated polygon, along clipped edges — which tags more pixels, never
//! fewer).

use std::fmt;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::{Adjacency, NO_NEIGHBOUR, edge_offsets, fingerprint, match_edges, radix_sort_high};
use crate::geometry::{PolygonId, ScreenPolygon, ScreenScene, ScreenVertex};
use crate::scene::{Mesh, Scene};

/// Polygons per parallel task of [`SceneAdjacency::screen_adjacency`].
const POLYGON_CHUNK: usize = 4096;

/// A mesh polygon projected into more than one screen polygon (near-clipped pieces, a
/// triangulated fan): its edges keep no neighbour.
const SPLIT: PolygonId = PolygonId::MAX - 1;

/// The adjacent-polygon list of a [`Scene`]'s meshes, in mesh polygon order: see the module
/// docs.
#[derive(Clone)]
pub struct SceneAdjacency {
    /// Per mesh: its first polygon among all meshes' polygons (one more entry: the total).
    first_polygon: Vec<u32>,
    /// Polygon `g`'s vertex keys (global vertex indices, as [`ScreenVertex::key`]) are
    /// `ring[start[g]..start[g + 1]]`, its edge `f` from `ring[f]` to the next.
    start: Vec<u32>,
    ring: Vec<u32>,
    /// The polygon (global index) across each edge slot, or [`NO_NEIGHBOUR`].
    neighbours: Vec<PolygonId>,
    /// Weld classes (distinct vertices after welding), over all meshes.
    pub welded_vertices: usize,
    /// Wall time [`SceneAdjacency::build`] took: a scene's `prepare` phase.
    pub prepare_time: Duration,
}

/// Equal lists (the time they took to build aside).
impl PartialEq for SceneAdjacency {
    fn eq(&self, other: &Self) -> bool {
        (
            &self.first_polygon,
            &self.start,
            &self.ring,
            &self.neighbours,
        ) == (
            &other.first_polygon,
            &other.start,
            &other.ring,
            &other.neighbours,
        )
    }
}

impl Eq for SceneAdjacency {}

impl fmt::Debug for SceneAdjacency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SceneAdjacency")
            .field("meshes", &(self.first_polygon.len() - 1))
            .field("polygons", &(self.start.len() - 1))
            .field("welded_vertices", &self.welded_vertices)
            .finish_non_exhaustive()
    }
}

/// The bits that make two vertices of one mesh the same: position, then the normal and the
/// colour where the mesh has them (a flag word says which).
fn mesh_vertex_bits(mesh: &Mesh, i: usize) -> [u64; 5] {
    let word = |v: glam::Vec3| {
        [
            (u64::from(v.x.to_bits()) << 32) | u64::from(v.y.to_bits()),
            u64::from(v.z.to_bits()),
        ]
    };
    let p = word(mesh.positions[i]);
    let normal = mesh.normals.as_ref().and_then(|n| n.get(i)).copied();
    let color = mesh.colors.as_ref().and_then(|c| c.get(i)).copied();
    let n = normal.map_or([0, 0], word);
    let c = color.map_or([0, 0], word);
    let flags = u64::from(normal.is_some()) | u64::from(color.is_some()) << 1;
    [p[0], p[1] | flags << 32, n[0], n[1] | c[1] << 32, c[0]]
}

/// Weld classes of one mesh's vertices: equal [`mesh_vertex_bits`], numbered from `first` in
/// order of each class's least vertex. Returns the classes and the number of them.
fn weld_mesh(mesh: &Mesh, first: u32) -> (Vec<u32>, u32) {
    let n = mesh.positions.len();
    let bits: Vec<[u64; 5]> = (0..n).map(|i| mesh_vertex_bits(mesh, i)).collect();
    // Sorted by fingerprint, stably: within a run of equal fingerprints the vertices come in
    // index order, so the first of each value is its least vertex.
    let mut pairs: Vec<u64> = bits
        .iter()
        .enumerate()
        .map(|(i, b)| ((fingerprint(b) >> 32) << 32) | i as u64)
        .collect();
    radix_sort_high(&mut pairs, &mut Vec::new());
    let mut least: Vec<u32> = (0..n as u32).collect();
    let mut firsts: Vec<u32> = Vec::new();
    for run in pairs.chunk_by(|x, y| x >> 32 == y >> 32) {
        if run.len() < 2 {
            continue;
        }
        firsts.clear();
        for &x in run {
            let i = x as u32;
            match firsts
                .iter()
                .find(|&&f| bits[f as usize] == bits[i as usize])
            {
                Some(&f) => least[i as usize] = f,
                None => firsts.push(i),
            }
        }
    }
    let mut next = first;
    for i in 0..n {
        let l = least[i] as usize;
        least[i] = if l == i {
            next += 1;
            next - 1
        } else {
            least[l]
        };
    }
    (least, next - first)
}

impl SceneAdjacency {
    /// Builds the list of `scene`'s meshes. Polygons with fewer than three vertices or an
    /// index out of range (which projection skips) keep no neighbours.
    pub fn build(scene: &Scene) -> Self {
        let started = Instant::now();
        let mut first_polygon = Vec::with_capacity(scene.meshes.len() + 1);
        let mut start = vec![0u32];
        let mut ring = Vec::new();
        let mut class = Vec::new();
        let mut classes = 0u32;
        let mut key_base = 0u32;
        first_polygon.push(0);
        for mesh in &scene.meshes {
            let (welded, count) = weld_mesh(mesh, classes);
            classes += count;
            for k in 0..mesh.polygon_count() {
                let indices = mesh
                    .offsets
                    .get(k..k + 2)
                    .and_then(|o| mesh.indices.get(o[0] as usize..o[1] as usize))
                    .unwrap_or_default();
                let valid =
                    indices.len() >= 3 && indices.iter().all(|&i| (i as usize) < welded.len());
                for &i in indices {
                    ring.push(key_base.wrapping_add(i));
                    // An invalid polygon's vertices get classes of their own: no edge matches.
                    class.push(if valid {
                        welded[i as usize]
                    } else {
                        classes += 1;
                        classes - 1
                    });
                }
                start.push(ring.len() as u32);
            }
            first_polygon.push((start.len() - 1) as u32);
            key_base = key_base.wrapping_add(mesh.positions.len() as u32);
        }
        let neighbours = match_edges(&start, class, classes as usize);
        Self {
            first_polygon,
            start,
            ring,
            neighbours,
            welded_vertices: classes as usize,
            prepare_time: started.elapsed(),
        }
    }

    /// Whether `scene` has the meshes this list was built from: the same polygons on the same
    /// vertex indices (vertex values may differ, as in an animation; the screen pass judges
    /// them per frame). One pass over the index buffers.
    pub fn fits(&self, scene: &Scene) -> bool {
        if scene.meshes.len() + 1 != self.first_polygon.len() {
            return false;
        }
        let mut key_base = 0u32;
        let mut g = 0usize;
        for (m, mesh) in scene.meshes.iter().enumerate() {
            let polygons = (self.first_polygon[m + 1] - self.first_polygon[m]) as usize;
            if mesh.polygon_count() != polygons {
                return false;
            }
            for k in 0..polygons {
                let indices = mesh
                    .offsets
                    .get(k..k + 2)
                    .and_then(|o| mesh.indices.get(o[0] as usize..o[1] as usize))
                    .unwrap_or_default();
                let ring = &self.ring[self.start[g] as usize..self.start[g + 1] as usize];
                if ring.len() != indices.len()
                    || ring
                        .iter()
                        .zip(indices)
                        .any(|(&r, &i)| r != key_base.wrapping_add(i))
                {
                    return false;
                }
                g += 1;
            }
            key_base = key_base.wrapping_add(mesh.positions.len() as u32);
        }
        true
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        (self.first_polygon.len() + self.start.len() + self.ring.len() + self.neighbours.len()) * 4
    }

    /// The global index of mesh polygon `source` of mesh `surface`, if the list has it.
    fn global(&self, surface: u32, source: u32) -> Option<usize> {
        let first = *self.first_polygon.get(surface as usize)?;
        let end = *self.first_polygon.get(surface as usize + 1)?;
        let g = first.checked_add(source)?;
        (g < end).then_some(g as usize)
    }

    /// The screen-level list of `screen`, a projection of the scene this list was built from
    /// (see the module docs): the neighbours of [`Adjacency::build`] but for pairs it leaves
    /// out; its `welded_vertices` counts the meshes' weld classes.
    ///
    /// In parallel over fixed chunks of polygons, each slot computed on its own: the result
    /// does not depend on the number of threads.
    pub fn screen_adjacency(&self, screen: &ScreenScene) -> Adjacency {
        // The one screen polygon of each mesh polygon, or none, or `SPLIT`.
        let mut screen_of = vec![NO_NEIGHBOUR; self.start.len() - 1];
        for p in &screen.polygons {
            if let Some(g) = self.global(p.surface, p.source) {
                let slot = &mut screen_of[g];
                *slot = if *slot == NO_NEIGHBOUR { p.id } else { SPLIT };
            }
        }
        let offsets = edge_offsets(screen);
        let mut neighbours = vec![NO_NEIGHBOUR; *offsets.last().unwrap() as usize];
        // Chunks of polygons; their slots are contiguous.
        let mut rest = neighbours.as_mut_slice();
        let mut chunks = Vec::new();
        for first in (0..screen.polygons.len()).step_by(POLYGON_CHUNK) {
            let last = (first + POLYGON_CHUNK).min(screen.polygons.len());
            let len = (offsets[last] - offsets[first]) as usize;
            let (chunk, tail) = rest.split_at_mut(len);
            chunks.push((first..last, chunk));
            rest = tail;
        }
        chunks.into_par_iter().for_each(|(polygons, slots)| {
            let mut at = 0;
            for p in polygons {
                let poly = &screen.polygons[p];
                let n = poly.vertices.len();
                self.neighbours_of(screen, &screen_of, poly, &mut slots[at..at + n]);
                at += n;
            }
        });
        Adjacency {
            neighbours,
            offsets,
            welded_vertices: self.welded_vertices,
        }
    }

    /// The neighbours of screen polygon `poly`'s edges, into `out` (one slot per edge).
    fn neighbours_of(
        &self,
        screen: &ScreenScene,
        screen_of: &[PolygonId],
        poly: &ScreenPolygon,
        out: &mut [PolygonId],
    ) {
        let Some(g) = self.global(poly.surface, poly.source) else {
            return;
        };
        let (s0, s1) = (self.start[g] as usize, self.start[g + 1] as usize);
        let ring = &self.ring[s0..s1];
        let across = &self.neighbours[s0..s1];
        let m = ring.len();
        let v = &poly.vertices;
        let n = v.len();
        for e in 0..n {
            let (a, b) = (&v[e], &v[if e + 1 == n { 0 } else { e + 1 }]);
            // The mesh edge between the two keys, either way round.
            let Some(f) = (0..m).find(|&f| {
                let next = ring[if f + 1 == m { 0 } else { f + 1 }];
                (ring[f] == a.key && next == b.key) || (ring[f] == b.key && next == a.key)
            }) else {
                continue;
            };
            let h = across[f];
            if h == NO_NEIGHBOUR {
                continue;
            }
            let q = screen_of[h as usize];
            if q == NO_NEIGHBOUR || q == SPLIT {
                continue;
            }
            if shares_edge(&screen.polygons[q as usize], a, b) {
                out[e] = q;
            }
        }
    }
}

/// Whether `q` has the edge `b → a` (the opposite direction of `a → b`) with vertices equal
/// to `a` and `b` in position, depth and colour, bit for bit (the screen weld's test: their
/// keys may differ, for vertices welded by value).
fn shares_edge(q: &ScreenPolygon, a: &ScreenVertex, b: &ScreenVertex) -> bool {
    let v = &q.vertices;
    let n = v.len();
    let same = |x: &ScreenVertex, y: &ScreenVertex| {
        x.pos.x.to_bits() == y.pos.x.to_bits()
            && x.pos.y.to_bits() == y.pos.y.to_bits()
            && x.z.to_bits() == y.z.to_bits()
            && x.color.x.to_bits() == y.color.x.to_bits()
            && x.color.y.to_bits() == y.color.y.to_bits()
            && x.color.z.to_bits() == y.color.z.to_bits()
    };
    (0..n).any(|j| same(&v[j], b) && same(&v[if j + 1 == n { 0 } else { j + 1 }], a))
}
