//! Selective filtering (Crow, "Improved Efficiency Through Selective Filtering"; DESIGN §6):
//! before any hidden-surface work, tag the edges that can alias and the pixels whose filter
//! footprint they enter, so that the expensive coverage records are kept only there.
//!
//! An edge is tagged when it has no neighbour in the [`Adjacency`] list (surface edges, and —
//! because meshes split vertices there — creases and colour boundaries), when its neighbour
//! faces the other way (a silhouette of a double-sided surface), or when its polygon is small
//! or thin (Crow's rounded cube seen from afar). Untagged edges join two front-facing polygons
//! of one smooth surface; they are point-sampled with the watertight fill rule. On request
//! ([`TagOptions::crease`]) an edge whose two polygons' colour gradients differ is tagged too:
//! the centre sample of a footprint that spans both misses the kink in the colour.
//!
//! One discontinuity is not an edge of any polygon: the line where two interpenetrating
//! polygons cross. Tagging finds those lines too ([`intersections`]) and tags the pixels along
//! them, so that the records resolve them per sub-sample.
//!
//! The stage, module by module:
//! - this module: the options ([`TagOptions`]), the result ([`Tags`]) and the driver
//!   ([`Tags::build`], [`Tags::from_shapes`]), which tags the edges from the small flags and
//!   the neighbours' facings alone, so a polygon's vertices are read again only for a tagged
//!   edge;
//! - [`shapes`]: what tagging needs of each polygon before the adjacency is known
//!   ([`PolygonShapes::gather`], one parallel pass), and the tile bins of the
//!   interpenetration search;
//! - [`intersections`]: the interpenetration search over the tile bins;
//! - [`marking`]: the footprint pixels of a segment, marked a row span at a time with word
//!   operations, in parallel bands of the bitmap;
//! - [`naive`]: [`Tags::build_naive`], the plain loops the fast path is held equal to, bit for
//!   bit.
//!
//! Everything is combined in a fixed order, and marking is an OR, so the result does not
//! depend on the number of threads. Floors and ceilings are taken with integer casts
//! (`floor_i64`): the baseline x86-64 target calls libm for `f64::floor`.

mod intersections;
mod marking;
mod naive;
mod shapes;

use bitvec::vec::BitVec;
use glam::DVec2;
use rayon::prelude::*;

use super::adjacency::Adjacency;
use super::{ColorPlane, ScreenPolygon, ScreenScene};

pub use marking::{mark_segment, segment_footprint_pixels};
pub use shapes::{PolygonShapes, min_width};

/// How far apart two colour planes' gradients are: the largest over the channels of the
/// length of the difference (colour per pixel).
fn gradient_jump(a: &ColorPlane, b: &ColorPlane) -> f64 {
    [(&a.r, &b.r), (&a.g, &b.g), (&a.b, &b.b)]
        .into_iter()
        .map(|(p, q)| (p.a - q.a).hypot(p.b - q.b))
        .fold(0.0, f64::max)
}

/// Whether the edge between `p` and its front-facing neighbour `q` is a gradient crease
/// under the threshold `crease` ([`TagOptions::crease`]).
fn is_crease(scene: &ScreenScene, p: usize, q: u32, crease: f64) -> bool {
    crease < f64::INFINITY
        && gradient_jump(&scene.polygons[p].color, &scene.polygons[q as usize].color) > crease
}

/// What tagging tags beside open edges and silhouettes: small and thin polygons,
/// interpenetrations, gradient creases.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TagOptions {
    /// A polygon of area below this many square pixels has every edge tagged. Default 1.0.
    pub small_area: f64,
    /// A polygon narrower than this many pixels (its least width across any edge direction)
    /// has every edge tagged. Default 1.0.
    pub thin_width: f64,
    /// Tag the pixels along lines where two polygons' depths cross. Default true.
    pub intersections: bool,
    /// An edge between two polygons of one smooth surface is tagged when their colour planes'
    /// gradients differ by more than this (colour per pixel, the largest over the channels):
    /// a point sample whose footprint spans both is off by about that jump times the
    /// footprint's reach. Default infinity (never).
    pub crease: f64,
}

impl TagOptions {
    /// The documented defaults.
    pub const DEFAULT: TagOptions = TagOptions {
        small_area: 1.0,
        thin_width: 1.0,
        intersections: true,
        crease: f64::INFINITY,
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
                let lines =
                    intersections::intersection_segments(scene, adjacency, &shapes.shapes, bins);
                segments.extend_from_slice(&lines);
                lines.len()
            }
            None => 0,
        };
        let mut pixels = BitVec::repeat(false, scene.pixel_count());
        marking::mark_segments(&mut pixels, scene.width, scene.height, &segments, radius);
        Tags {
            edge_tags,
            offsets,
            pixels,
            tagged_edges,
            small_polygons: shapes.small.iter().filter(|&&s| s).count(),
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
        let open = |q: u32| {
            q == super::adjacency::NO_NEIGHBOUR
                || facing[q as usize] != facing[p]
                || is_crease(scene, p, q, shapes.crease)
        };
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
    fn gradient_creases_are_tagged_on_request() {
        // A square split along its diagonal, one corner lit: the two triangles' colour ramps
        // run across each other (gradients (0, 1/28) and (1/28, 0)), a jump of √2/28 ≈ 0.0505.
        let mut s = ScreenScene::new(32, 32, Vec3::ZERO);
        let corners = [(2.0, 2.0), (30.0, 2.0), (30.0, 30.0), (2.0, 30.0)].map(DVec2::from);
        let colors = [Vec3::ZERO, Vec3::ZERO, Vec3::ONE, Vec3::ZERO];
        s.push_indexed(&corners, &[0.5; 4], &colors, &[[0, 1, 2], [0, 2, 3]])
            .unwrap();
        let jump = gradient_jump(&s.polygons[0].color, &s.polygons[1].color);
        assert!((jump - 2f64.sqrt() / 28.0).abs() < 1e-12, "{jump}");
        let adj = Adjacency::build(&s);
        let with = |crease: f64| {
            let options = TagOptions {
                crease,
                ..TagOptions::DEFAULT
            };
            let tags = Tags::build(&s, &adj, 0.5, &options);
            assert_eq!(tags, Tags::build_naive(&s, &adj, 0.5, &options));
            tags
        };
        let (off, below, above) = (with(f64::INFINITY), with(0.1), with(0.01));
        assert_eq!((off.tagged_edges, below.tagged_edges), (4, 4));
        // The diagonal is one edge of each triangle.
        assert_eq!(above.tagged_edges, 6);
        let centre = 16 * 32 + 16;
        assert!(!off.pixels[centre] && !below.pixels[centre] && above.pixels[centre]);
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
}
