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
//!
//! Most screen polygons are *copies* of their mesh polygon: not clipped, so their vertices
//! are the mesh ring's, reversed when they face the camera (projection reverses front faces
//! into screen order) and as they are when they face away. For two copies the test needs no
//! look at the other polygon: one pass in polygon order marks each copy's vertex as
//! *canonical* when its value equals the first value its weld class took on the screen, and
//! two copies facing the same way share an edge when its four vertex copies are canonical
//! (values equal to one value are equal to each other); two facing opposite ways run the edge
//! the same way on the screen and never do. Such an edge reads only compact per-polygon and
//! per-slot arrays, where reading the neighbour's vertices was a cache miss per edge. Edges
//! with a vertex that is not canonical (a face-shaded mesh, where each face gives a shared
//! vertex its own colour) compare the neighbour's vertices, and polygons that are not copies
//! search their mesh ring too: the result is the search's everywhere.

use std::fmt;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::{Adjacency, NO_NEIGHBOUR, bits, fingerprint, match_edges, radix_sort_high, same_bits};
use crate::geometry::{Facing, PolygonId, ScreenPolygon, ScreenScene, ScreenVertex};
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
    /// The weld class of each ring vertex (an index below `welded_vertices`).
    class: Vec<u32>,
    /// The polygon (global index) across each edge slot, or [`NO_NEIGHBOUR`].
    neighbours: Vec<PolygonId>,
    /// For each edge slot with a neighbour, the same edge's index in the neighbour's ring
    /// (its edge `f` runs from `ring[f]` to the next); unused elsewhere.
    across: Vec<u32>,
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
        let neighbours = match_edges(&start, class.clone(), classes as usize);
        let across = across_slots(&start, &class, &neighbours);
        Self {
            first_polygon,
            start,
            ring,
            class,
            neighbours,
            across,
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

    /// Bytes held: 16 per edge slot (key, class, neighbour, its edge) and 4 per polygon and
    /// mesh.
    pub fn bytes(&self) -> usize {
        (self.first_polygon.len()
            + self.start.len()
            + self.ring.len()
            + self.class.len()
            + self.neighbours.len()
            + self.across.len())
            * 4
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
        let polygons = &screen.polygons;
        // In one pass over the polygons: their edge offsets (as `edge_offsets`); the one screen
        // polygon of each mesh polygon, or none, or `SPLIT`; which screen polygons are copies
        // and which way they face; which of their vertices are canonical.
        let mut offsets = Vec::with_capacity(polygons.len() + 1);
        offsets.push(0u32);
        let mut screen_of = vec![NO_NEIGHBOUR; self.start.len() - 1];
        let mut kind = vec![0u8; polygons.len()];
        let mut canonical = Vec::with_capacity(3 * polygons.len());
        // The first value of each weld class on the screen, flagged `PRESENT`.
        let mut first_value = vec![[0u64; 5]; self.welded_vertices];
        for (p, poly) in polygons.iter().enumerate() {
            let n = poly.vertices.len();
            offsets.push(offsets[p] + n as u32);
            let Some(g) = self.global(poly.surface, poly.source) else {
                canonical.extend((0..n).map(|_| false));
                continue;
            };
            let slot = &mut screen_of[g];
            *slot = if *slot == NO_NEIGHBOUR {
                poly.id
            } else {
                SPLIT
            };
            let (s0, s1) = (self.start[g] as usize, self.start[g + 1] as usize);
            let (ring, v) = (&self.ring[s0..s1], &poly.vertices);
            let m = ring.len();
            let front = poly.facing == Facing::Front;
            let ring_slot = |k: usize| if front { m - 1 - k } else { k };
            if n != m || (0..m).any(|k| v[k].key != ring[ring_slot(k)]) {
                canonical.extend((0..n).map(|_| false));
                continue;
            }
            kind[p] = COPY | if front { FRONT } else { 0 };
            for (k, vertex) in v.iter().enumerate() {
                let mut value = bits(vertex);
                value[4] |= PRESENT;
                let first = &mut first_value[self.class[s0 + ring_slot(k)] as usize];
                if first[4] & PRESENT == 0 {
                    *first = value;
                }
                canonical.push(same_bits(first, &value));
            }
        }
        drop(first_value);
        let slots = canonical.len();
        let copies = Copies {
            screen_of: &screen_of,
            kind: &kind,
            offsets: &offsets,
            canonical: &canonical,
        };
        let mut neighbours = vec![NO_NEIGHBOUR; slots];
        // Chunks of polygons; their slots are contiguous.
        let mut rest = neighbours.as_mut_slice();
        let mut chunks = Vec::new();
        for first in (0..polygons.len()).step_by(POLYGON_CHUNK) {
            let last = (first + POLYGON_CHUNK).min(polygons.len());
            let len = (offsets[last] - offsets[first]) as usize;
            let (chunk, tail) = rest.split_at_mut(len);
            chunks.push((first..last, chunk));
            rest = tail;
        }
        chunks.into_par_iter().for_each(|(range, slots)| {
            let mut at = 0;
            for p in range {
                let poly = &polygons[p];
                let n = poly.vertices.len();
                let out = &mut slots[at..at + n];
                if kind[p] & COPY != 0 {
                    self.neighbours_of_copy(screen, &copies, p, out);
                } else {
                    self.neighbours_of(screen, &screen_of, poly, out);
                }
                at += n;
            }
        });
        Adjacency {
            neighbours,
            offsets,
            welded_vertices: self.welded_vertices,
        }
    }

    /// The neighbours of the edges of screen polygon `p`, a copy of its mesh polygon, into
    /// `out` (see the module docs): a neighbour that is a copy too is judged from the compact
    /// arrays of `copies` alone, another one by its vertices.
    fn neighbours_of_copy(
        &self,
        screen: &ScreenScene,
        copies: &Copies<'_>,
        p: usize,
        out: &mut [PolygonId],
    ) {
        let poly = &screen.polygons[p];
        let Some(g) = self.global(poly.surface, poly.source) else {
            return;
        };
        let s0 = self.start[g] as usize;
        let m = out.len();
        let kind = copies.kind[p];
        let front = kind & FRONT != 0;
        let base = copies.offsets[p] as usize;
        let canonical = |base: usize, e: usize, m: usize| {
            copies.canonical[base + e]
                && copies.canonical[base + if e + 1 == m { 0 } else { e + 1 }]
        };
        for (e, out) in out.iter_mut().enumerate() {
            let f = mesh_edge(front, e, m);
            let h = self.neighbours[s0 + f];
            if h == NO_NEIGHBOUR {
                continue;
            }
            let q = copies.screen_of[h as usize];
            if q == NO_NEIGHBOUR || q == SPLIT {
                continue;
            }
            let q_kind = copies.kind[q as usize];
            if q_kind & COPY != 0 {
                // Facing the other way, the two run the same way on the screen: no pair.
                if q_kind != kind {
                    continue;
                }
                let m_h = (self.start[h as usize + 1] - self.start[h as usize]) as usize;
                let f_h = self.across[s0 + f] as usize;
                if f_h < m_h
                    && canonical(base, e, m)
                    && canonical(
                        copies.offsets[q as usize] as usize,
                        mesh_edge(front, f_h, m_h),
                        m_h,
                    )
                {
                    *out = q;
                    continue;
                }
            }
            // Not a copy, or a vertex that is not canonical: the neighbour's vertices decide.
            let v = &poly.vertices;
            let (a, b) = (&v[e], &v[if e + 1 == m { 0 } else { e + 1 }]);
            if shares_edge(&screen.polygons[q as usize], a, b) {
                *out = q;
            }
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

/// A screen polygon that is a copy of its mesh polygon ([`SceneAdjacency::screen_adjacency`]).
const COPY: u8 = 1;
/// A copy that faces the camera (its vertices are its mesh ring reversed).
const FRONT: u8 = 2;
/// Flags a class's first value as taken (above the colour's 32 bits).
const PRESENT: u64 = 1 << 32;

/// What [`SceneAdjacency::neighbours_of_copy`] reads of the frame.
struct Copies<'a> {
    /// The screen polygon of each mesh polygon, [`NO_NEIGHBOUR`] or [`SPLIT`].
    screen_of: &'a [PolygonId],
    /// Per screen polygon: [`COPY`] and [`FRONT`].
    kind: &'a [u8],
    /// The screen's edge offsets (as [`super::edge_offsets`]).
    offsets: &'a [u32],
    /// Per vertex slot of a copy: its value is its class's first on the screen.
    canonical: &'a [bool],
}

/// The mesh edge along screen edge `e` of a copy of a mesh polygon of `m > e` vertices, and
/// back (the map is its own inverse): reversed (`front`), vertex `k` is ring vertex
/// `m − 1 − k`, so the edge from it runs along mesh edge `m − 2 − e` (`m − 1` for the last);
/// else edge `e`.
fn mesh_edge(front: bool, e: usize, m: usize) -> usize {
    if !front {
        e
    } else if e + 1 < m {
        m - 2 - e
    } else {
        m - 1
    }
}

/// For each edge slot of the polygons whose rings start at `start` (vertex classes `class`)
/// with a neighbour (`neighbours`, global polygon indices), the index of the same edge in the
/// neighbour's ring: the one between the same two classes the other way (always there: the
/// match joined two such edges; `u32::MAX` were it not, and the pair is dropped).
fn across_slots(start: &[u32], class: &[u32], neighbours: &[PolygonId]) -> Vec<u32> {
    let mut across = vec![0u32; neighbours.len()];
    for g in 0..start.len() - 1 {
        let (s0, s1) = (start[g] as usize, start[g + 1] as usize);
        for s in s0..s1 {
            let h = neighbours[s];
            if h == NO_NEIGHBOUR {
                continue;
            }
            let (a, b) = (class[s], class[if s + 1 == s1 { s0 } else { s + 1 }]);
            let (t0, t1) = (start[h as usize] as usize, start[h as usize + 1] as usize);
            across[s] = (t0..t1)
                .find(|&t| class[t] == b && class[if t + 1 == t1 { t0 } else { t + 1 }] == a)
                .map_or(u32::MAX, |t| (t - t0) as u32);
        }
    }
    across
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
