//! Selective filtering (Crow, "Improved Efficiency Through Selective Filtering"; DESIGN §6):
//! before any hidden-surface work, tag the edges that can alias and the pixels whose filter
//! footprint they enter, so that the expensive coverage records are kept only there.
//!
//! An edge is tagged when it has no neighbour in the [`Adjacency`] list (surface edges, and —
//! because meshes split vertices there — creases and colour boundaries), when its neighbour
//! faces the other way (a silhouette of a double-sided surface), or when its polygon is small
//! or thin (Crow's rounded cube seen from afar). Untagged edges join two front-facing polygons
//! of one smooth surface; they are point-sampled with the watertight fill rule.

use bitvec::vec::BitVec;
use glam::DVec2;

use super::adjacency::Adjacency;
use super::{ScreenPolygon, ScreenScene};

/// Thresholds for tagging small and thin polygons.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TagOptions {
    /// A polygon of area below this many square pixels has every edge tagged. Default 1.0.
    pub small_area: f64,
    /// A polygon narrower than this many pixels (its least width across any edge direction)
    /// has every edge tagged. Default 1.0.
    pub thin_width: f64,
}

impl TagOptions {
    /// The documented defaults.
    pub const DEFAULT: TagOptions = TagOptions {
        small_area: 1.0,
        thin_width: 1.0,
    };
}

impl Default for TagOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Edge tags per polygon and the tagged-pixel bitmap.
#[derive(Clone, Debug)]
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
    /// Tags `scene` for a filter of radius `radius` (pixels).
    pub fn build(
        scene: &ScreenScene,
        adjacency: &Adjacency,
        radius: f64,
        options: &TagOptions,
    ) -> Tags {
        let mut offsets = Vec::with_capacity(scene.polygons.len() + 1);
        offsets.push(0u32);
        for p in &scene.polygons {
            offsets.push(offsets.last().unwrap() + p.vertices.len() as u32);
        }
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
        Tags {
            edge_tags,
            offsets,
            pixels,
            tagged_edges,
            small_polygons,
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

/// Marks every pixel whose footprint `[cx − r, cx + r] × [cy − r, cy + r]` meets the segment
/// `a–b` (conservatively: the footprint test uses closed intervals, so an edge exactly on the
/// footprint boundary tags the pixel).
pub fn mark_segment(pixels: &mut BitVec, width: u32, height: u32, a: DVec2, b: DVec2, r: f64) {
    let (w, h) = (width as i64, height as i64);
    // Pixel j's footprint spans y in [j + 0.5 - r, j + 0.5 + r].
    let y_lo = a.y.min(b.y);
    let y_hi = a.y.max(b.y);
    let j0 = ((y_lo - r - 0.5).ceil() as i64).max(0);
    let j1 = ((y_hi + r - 0.5).floor() as i64).min(h - 1);
    let raw = pixels.as_raw_mut_slice();
    let bits = usize::BITS as i64;
    for j in j0..=j1 {
        let cy = j as f64 + 0.5;
        // The part of the segment inside the footprint's y-range.
        let (t0, t1) = segment_y_range(a, b, cy - r, cy + r);
        if t0 > t1 {
            continue;
        }
        let xa = a.x + (b.x - a.x) * t0;
        let xb = a.x + (b.x - a.x) * t1;
        let x_lo = xa.min(xb);
        let x_hi = xa.max(xb);
        let i0 = ((x_lo - r - 0.5).ceil() as i64).max(0);
        let i1 = ((x_hi + r - 0.5).floor() as i64).min(w - 1);
        for i in i0..=i1 {
            let idx = j * w + i;
            raw[(idx / bits) as usize] |= 1usize << (idx % bits);
        }
    }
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
    fn min_width_of_a_rectangle() {
        let r = crate::geometry::clip::rect(0.0, 0.0, 5.0, 0.25);
        assert!((min_width(&r) - 0.25).abs() < 1e-12);
    }
}
