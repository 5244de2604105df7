//! The resolved screen-space scene every method renders (DESIGN §2): convex polygons in pixel
//! coordinates (x right, y down, pixel `(i, j)` is `[i, i+1] × [j, j+1]`), each with a depth
//! plane and a colour plane, a stable id, the surface it came from and the source-vertex keys
//! that the adjacent-polygon list follows.
//!
//! Invariants, established by `geometry::project` and relied on by every tiler:
//! - every polygon is convex with at least 3 vertices and a positive signed (shoelace) area in
//!   pixel coordinates, i.e. clockwise as seen on the screen (Crow's order: the vertex before
//!   the top vertex starts the left edge);
//! - all coordinates are finite; depth `z` is in `[0, 1]`, smaller nearer;
//! - `z` and the colour are affine functions of `(x, y)` over the polygon (stored as planes).

use std::sync::Arc;

use glam::{DVec2, Vec3};

use super::adjacency::SceneAdjacency;
use crate::scene::Rgb;
use crate::texture::TextureFilter;
use crate::texture::surface::SurfaceTextures;

/// Stable polygon id: its index in [`ScreenScene::polygons`], assigned in scene order
/// (mesh by mesh, polygon by polygon, clipped pieces in order), never by arrival order.
pub type PolygonId = u32;

/// An affine function `a·x + b·y + c` of pixel coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Plane {
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

/// A [`Plane`] along one row `y` ([`Plane::along_row`]): [`Self::at`] is [`Plane::at`] bit
/// for bit (the same operations in the same order).
#[derive(Clone, Copy, Debug)]
pub struct PlaneRow {
    a: f64,
    by: f64,
    c: f64,
}

impl PlaneRow {
    /// The value at `(x, y)`.
    #[inline]
    pub fn at(&self, x: f64) -> f64 {
        self.a * x + self.by + self.c
    }
}

impl Plane {
    /// Value at `(x, y)`.
    #[inline]
    pub fn at(&self, x: f64, y: f64) -> f64 {
        self.a * x + self.b * y + self.c
    }

    /// The plane along the row `y`, `b·y` taken once.
    #[inline]
    pub fn along_row(&self, y: f64) -> PlaneRow {
        PlaneRow {
            a: self.a,
            by: self.b * y,
            c: self.c,
        }
    }

    /// The least-squares plane through `(x, y, value)` triples: exact when the values are
    /// affine (always so for three points). Solved by modified Gram–Schmidt on the centred
    /// coordinates, which is backward stable: thin polygons keep their vertex values (the
    /// normal equations would square the conditioning). Collinear points (the angle between
    /// the centred x and y columns below `√ε`) get the constant plane through the mean.
    pub fn fit(points: &[(DVec2, f64)]) -> Plane {
        let n = points.len() as f64;
        let mean_p = points.iter().map(|p| p.0).sum::<DVec2>() / n;
        let mean_v = points.iter().map(|p| p.1).sum::<f64>() / n;
        let constant = Plane {
            a: 0.0,
            b: 0.0,
            c: mean_v,
        };
        let (mut sxx, mut sxy, mut sxv) = (0.0, 0.0, 0.0);
        for (p, v) in points {
            let d = *p - mean_p;
            sxx += d.x * d.x;
            sxy += d.x * d.y;
            sxv += d.x * (v - mean_v);
        }
        if sxx <= 0.0 {
            return constant;
        }
        // y = k·x + w with w ⊥ x; the value's slope along x alone is `ax`.
        let k = sxy / sxx;
        let ax = sxv / sxx;
        let (mut syy, mut sww, mut swr) = (0.0, 0.0, 0.0);
        for (p, v) in points {
            let d = *p - mean_p;
            let w = d.y - k * d.x;
            syy += d.y * d.y;
            sww += w * w;
            swr += w * ((v - mean_v) - ax * d.x);
        }
        if sww <= f64::EPSILON * syy {
            return constant;
        }
        let b = swr / sww;
        let a = ax - k * b;
        Plane {
            a,
            b,
            c: mean_v - a * mean_p.x - b * mean_p.y,
        }
    }
}

/// An affine colour over the screen: one [`Plane`] per channel.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ColorPlane {
    pub r: Plane,
    pub g: Plane,
    pub b: Plane,
}

impl ColorPlane {
    /// A constant colour.
    pub fn constant(c: Rgb) -> Self {
        let p = |v: f32| Plane {
            a: 0.0,
            b: 0.0,
            c: v as f64,
        };
        Self {
            r: p(c.x),
            g: p(c.y),
            b: p(c.z),
        }
    }

    /// Colour at `(x, y)`.
    #[inline]
    pub fn at(&self, x: f64, y: f64) -> Rgb {
        Vec3::new(
            self.r.at(x, y) as f32,
            self.g.at(x, y) as f32,
            self.b.at(x, y) as f32,
        )
    }

    /// True when the colour does not vary over the screen.
    pub fn is_constant(&self) -> bool {
        [self.r, self.g, self.b]
            .iter()
            .all(|p| p.a == 0.0 && p.b == 0.0)
    }
}

/// One vertex of a screen polygon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenVertex {
    /// Pixel coordinates.
    pub pos: DVec2,
    /// Depth in `[0, 1]`, smaller nearer.
    pub z: f64,
    /// Shaded linear colour.
    pub color: Rgb,
    /// Key of the source vertex: `mesh vertex offset + index` for mesh vertices, or a fresh
    /// key (never shared) for vertices the near-plane clip created. Adjacency matches edges
    /// by these keys.
    pub key: u32,
}

/// Which way a polygon faced the camera before its vertices were put in screen order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Facing {
    Front,
    /// Back-facing but kept because its material is double-sided.
    Back,
}

/// One convex polygon in pixel space.
#[derive(Clone, Debug, PartialEq)]
pub struct ScreenPolygon {
    pub id: PolygonId,
    /// The surface (mesh) it belongs to.
    pub surface: u32,
    /// Index of the source polygon within its mesh.
    pub source: u32,
    pub facing: Facing,
    /// Vertices in screen-clockwise order (positive shoelace area, y down).
    pub vertices: Vec<ScreenVertex>,
    /// Depth as a function of `(x, y)`.
    pub depth: Plane,
    /// Colour as a function of `(x, y)` (fitted through the vertex colours).
    pub color: ColorPlane,
    /// Textures, if the material has any; methods ask for the colour through
    /// [`ScreenPolygon::color_at`].
    pub textures: Option<Arc<SurfaceTextures>>,
    /// Opacity in `[0, 1]`: 1 for opaque surfaces, the blended material's otherwise
    /// ([`polygon_opacity`](crate::scene::alpha::polygon_opacity)). Methods that do not
    /// composite transparency draw such polygons opaque and say so in their notes.
    pub alpha: f32,
}

impl ScreenPolygon {
    /// Vertex positions.
    pub fn points(&self) -> impl ExactSizeIterator<Item = DVec2> + '_ {
        self.vertices.iter().map(|v| v.pos)
    }

    /// Vertex positions collected.
    pub fn point_vec(&self) -> Vec<DVec2> {
        self.points().collect()
    }

    /// Signed area (positive for valid screen polygons).
    pub fn area(&self) -> f64 {
        super::clip::signed_area(&self.point_vec())
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn bounds(&self) -> (DVec2, DVec2) {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        for p in self.points() {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        (lo, hi)
    }
}

/// Counts from projection, reported with every render.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ProjectionStats {
    /// Source polygons seen.
    pub input_polygons: u64,
    /// Back-facing polygons dropped.
    pub culled: u64,
    /// Polygons that crossed the near plane and were clipped.
    pub near_clipped: u64,
    /// Polygons wholly behind the near plane or beyond the far plane.
    pub outside_depth_range: u64,
    /// Polygons of zero area (or non-finite) skipped.
    pub degenerate: u64,
    /// Non-convex projected polygons split into triangles.
    pub triangulated: u64,
    /// Polygons clipped to the guard band around the image.
    pub guard_clipped: u64,
}

/// The screen-space scene: what every method renders.
#[derive(Clone, Debug, PartialEq)]
pub struct ScreenScene {
    pub width: u32,
    pub height: u32,
    /// Linear RGB behind everything.
    pub background: Rgb,
    /// Polygons; `polygons[k].id == k`.
    pub polygons: Vec<ScreenPolygon>,
    pub stats: ProjectionStats,
    /// The adjacent-polygon list of the scene this was projected from, prepared once
    /// ([`SceneAdjacency::build`]) and shared by every frame and render of that scene; `None`
    /// builds the list from the screen vertices at each render
    /// ([`Adjacency::of`](super::adjacency::Adjacency::of)).
    pub adjacency: Option<Arc<SceneAdjacency>>,
}

impl ScreenScene {
    /// An empty scene.
    pub fn new(width: u32, height: u32, background: Rgb) -> Self {
        Self {
            width,
            height,
            background,
            polygons: Vec::new(),
            stats: ProjectionStats::default(),
            adjacency: None,
        }
    }

    /// The scene with the prepared adjacent-polygon list of the scene it was projected from.
    pub fn with_adjacency(mut self, adjacency: Arc<SceneAdjacency>) -> Self {
        self.adjacency = Some(adjacency);
        self
    }

    /// Number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The key below every key of the last surface appended (`u32::MAX` for an empty scene):
    /// keys of vertices appended in screen space count down from here, wrapping after 2³² of
    /// them. Keys only speed the weld up (vertices are matched by value, DESIGN §6), so a
    /// repeated key costs a comparison, never a wrong neighbour.
    pub(super) fn next_fresh_key(&self) -> u32 {
        let Some(last) = self.polygons.last() else {
            return u32::MAX;
        };
        self.polygons
            .iter()
            .rev()
            .take_while(|p| p.surface == last.surface)
            .flat_map(|p| p.vertices.iter().map(|v| v.key))
            .min()
            .map_or(u32::MAX, |k| k.wrapping_sub(1))
    }

    /// Appends a polygon given in screen space (pixel coordinates) with a constant colour and
    /// depth, putting its vertices in screen-clockwise order; returns its id, or `None` when it
    /// is degenerate (zero area) or not convex. Keys are fresh (one per vertex, counting down
    /// below the last surface's); the polygon is a surface of its own, and a prepared
    /// adjacent-polygon list is dropped (the scene is no longer the projection it came
    /// from). For tests and 2-D scenes; for 2-D meshes whose triangles share vertices, see
    /// [`ScreenScene::push_indexed`].
    pub fn push_flat(&mut self, points: &[DVec2], z: f64, color: Rgb) -> Option<PolygonId> {
        let mut pts = points.to_vec();
        let area = super::clip::signed_area(&pts);
        if area == 0.0 || !area.is_finite() || !super::clip::is_convex(&pts) {
            return None;
        }
        if area < 0.0 {
            pts.reverse();
        }
        let base_key = self.next_fresh_key();
        self.adjacency = None;
        let id = self.polygons.len() as PolygonId;
        let vertices = pts
            .iter()
            .enumerate()
            .map(|(k, &pos)| ScreenVertex {
                pos,
                z,
                color,
                key: base_key.wrapping_sub(k as u32),
            })
            .collect();
        self.polygons.push(ScreenPolygon {
            id,
            surface: id,
            source: 0,
            facing: Facing::Front,
            vertices,
            depth: Plane {
                a: 0.0,
                b: 0.0,
                c: z,
            },
            color: ColorPlane::constant(color),
            textures: None,
            alpha: 1.0,
        });
        Some(id)
    }

    /// Sets the texture lookup of every textured polygon (the `--texture` knob; projection
    /// gives [`TextureFilter::default`]).
    pub fn set_texture_filter(&mut self, filter: TextureFilter) {
        for p in &mut self.polygons {
            if let Some(t) = &mut p.textures {
                Arc::make_mut(t).filter = filter;
            }
        }
    }

    /// Whether any polygon is textured.
    pub fn is_textured(&self) -> bool {
        self.polygons.iter().any(|p| p.textures.is_some())
    }

    /// Polygons with an opacity below 1.
    pub fn transparent_polygons(&self) -> usize {
        self.polygons.iter().filter(|p| p.alpha < 1.0).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// Along a row the plane has its values, bit for bit.
        #[test]
        fn row_values_equal_the_planes(
            plane in (-1e3f64..1e3, -1e3f64..1e3, -1e6f64..1e6),
            (x, y) in (-1e4f64..1e4, -1e4f64..1e4),
        ) {
            let plane = Plane { a: plane.0, b: plane.1, c: plane.2 };
            proptest::prop_assert_eq!(plane.along_row(y).at(x).to_bits(), plane.at(x, y).to_bits());
        }
    }
}
