//! Indexed triangles in pixel space: a 2-D mesh whose triangles share vertices (positions,
//! depths and colours per vertex, three indices per triangle), appended to a [`ScreenScene`]
//! without a world scene, a camera or a projection. Triangles that share two vertices share
//! the edge between them bit for bit, so the adjacent-polygon list (DESIGN §6) finds it and
//! the records method leaves it untagged — what `push_flat`'s separate polygons of constant
//! colour cannot give a smooth-shaded 2-D mesh.

use glam::DVec2;

use super::{ColorPlane, Facing, Plane, PolygonId, ScreenPolygon, ScreenScene, ScreenVertex};
use crate::scene::Rgb;

/// Indexed triangles refused by [`ScreenScene::push_indexed`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IndexedError {
    /// The attribute arrays differ in length.
    #[error("{positions} positions, {depths} depths and {colors} colours: one each per vertex")]
    Lengths {
        positions: usize,
        depths: usize,
        colors: usize,
    },
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle}: index {index} is out of range ({vertices} vertices)")]
    Index {
        triangle: usize,
        index: u32,
        vertices: usize,
    },
    /// A vertex has a NaN or infinite position or colour, or a depth outside `[0, 1]`.
    #[error("vertex {vertex} has a NaN or infinite position or colour, or a depth outside [0, 1]")]
    Value { vertex: usize },
}

impl ScreenScene {
    /// Appends indexed triangles in pixel coordinates: vertex `i` at `positions[i]` with
    /// depth `depths[i]` (in `[0, 1]`, smaller nearer) and linear colour `colors[i]`, each
    /// triangle three vertex indices in either winding (each is put in screen-clockwise
    /// order). Depth and colour are interpolated linearly over each triangle (planes through
    /// its vertices). Triangles of zero area are skipped. All triangles of one call are one
    /// surface; a prepared adjacent-polygon list is dropped (the scene is no longer the
    /// projection it came from). Returns the ids of the triangles appended; on an error
    /// nothing is appended.
    ///
    /// ```
    /// use prefilter::prelude::*;
    /// // A quad of two triangles sharing the diagonal 0–2, shaded from black to white.
    /// let positions = [
    ///     DVec2::new(2.0, 2.0),
    ///     DVec2::new(30.0, 3.0),
    ///     DVec2::new(29.0, 29.0),
    ///     DVec2::new(3.0, 30.0),
    /// ];
    /// let colors = [Vec3::ZERO, Vec3::splat(0.5), Vec3::ONE, Vec3::splat(0.5)];
    /// let mut scene = ScreenScene::new(32, 32, Vec3::ZERO);
    /// let ids = scene.push_indexed(&positions, &[0.5; 4], &colors, &[[0, 1, 2], [0, 2, 3]])?;
    /// assert_eq!(ids.len(), 2);
    /// let image = Method::Records(RecordsOptions::DEFAULT).render(&scene, Filter::Box)?.image;
    /// assert!((image.get(16, 16).x - 0.5).abs() < 0.05);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn push_indexed(
        &mut self,
        positions: &[DVec2],
        depths: &[f64],
        colors: &[Rgb],
        triangles: &[[u32; 3]],
    ) -> Result<Vec<PolygonId>, IndexedError> {
        let n = positions.len();
        if depths.len() != n || colors.len() != n {
            return Err(IndexedError::Lengths {
                positions: n,
                depths: depths.len(),
                colors: colors.len(),
            });
        }
        if let Some(vertex) = (0..n).find(|&i| {
            !(positions[i].is_finite() && (0.0..=1.0).contains(&depths[i]) && colors[i].is_finite())
        }) {
            return Err(IndexedError::Value { vertex });
        }
        for (triangle, t) in triangles.iter().enumerate() {
            if let Some(&index) = t.iter().find(|&&i| i as usize >= n) {
                return Err(IndexedError::Index {
                    triangle,
                    index,
                    vertices: n,
                });
            }
        }
        let base = self.next_fresh_key();
        self.adjacency = None;
        let surface = self.polygons.len() as u32;
        let vertex = |i: u32| ScreenVertex {
            pos: positions[i as usize],
            z: depths[i as usize],
            color: colors[i as usize],
            key: base.wrapping_sub(i),
        };
        let mut ids = Vec::with_capacity(triangles.len());
        for (source, &[a, b, c]) in triangles.iter().enumerate() {
            let (pa, pb, pc) = (
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            );
            let area = 0.5 * (pb - pa).perp_dot(pc - pa);
            if area == 0.0 || !area.is_finite() {
                continue;
            }
            let order = if area > 0.0 { [a, b, c] } else { [a, c, b] };
            let vertices: Vec<ScreenVertex> = order.iter().map(|&i| vertex(i)).collect();
            let fit = |value: &dyn Fn(&ScreenVertex) -> f64| {
                let samples: Vec<(DVec2, f64)> =
                    vertices.iter().map(|v| (v.pos, value(v))).collect();
                Plane::fit(&samples)
            };
            let id = self.polygons.len() as PolygonId;
            self.polygons.push(ScreenPolygon {
                id,
                surface,
                source: source as u32,
                facing: Facing::Front,
                depth: fit(&|v| v.z),
                color: ColorPlane {
                    r: fit(&|v| f64::from(v.color.x)),
                    g: fit(&|v| f64::from(v.color.y)),
                    b: fit(&|v| f64::from(v.color.z)),
                },
                vertices,
                textures: None,
                alpha: 1.0,
            });
            ids.push(id);
        }
        Ok(ids)
    }
}
