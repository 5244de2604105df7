//! One primitive of one mesh instance: attributes into world space, indices into triangles in
//! the windings glTF gives each mode, degenerate triangles skipped, vertices welded.

use glam::{DMat3, DMat4, DVec3, Vec3};
use gltf::json;
use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::Checked;

use super::accessor::Use;
use super::texture::MaterialTextures;
use super::traversal::Instance;
use super::weld::{Welder, canonical};
use super::{GltfError, LoadStats, Loader};
use crate::scene::{Mesh, Rgb};

/// `det(M) · M⁻ᵀ` of the linear part (columns `b×c, c×a, a×b`): the normal matrix up to a
/// positive factor once multiplied by `sign(det)`; defined even for singular matrices.
fn normal_matrix(world: &DMat4) -> DMat3 {
    let m = DMat3::from_mat4(*world);
    let (a, b, c) = (m.x_axis, m.y_axis, m.z_axis);
    let cof = DMat3::from_cols(b.cross(c), c.cross(a), a.cross(b));
    if m.determinant() < 0.0 { -cof } else { cof }
}

impl Loader<'_> {
    pub(super) fn primitive(
        &self,
        what: &str,
        prim: &json::mesh::Primitive,
        instance: &Instance,
        (material, maps, uses_alpha): (usize, &MaterialTextures, bool),
        stats: &mut LoadStats,
    ) -> Result<Option<Mesh>, GltfError> {
        let mode = match prim.mode {
            Checked::Valid(m @ (Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan)) => m,
            Checked::Valid(_) => {
                stats.primitives_skipped += 1;
                return Ok(None);
            }
            Checked::Invalid => return Err(self.invalid(format!("{what}: invalid mode"))),
        };
        let world = &instance.world;
        let Some((_, pos)) =
            self.attribute(what, prim, Semantic::Positions, Use::Position, None)?
        else {
            return Err(self.invalid(format!("{what} has no POSITION")));
        };
        let n = pos.len() / 3;
        let positions: Vec<Vec3> = pos
            .chunks_exact(3)
            .map(|p| {
                canonical(
                    world
                        .transform_point3(DVec3::new(p[0], p[1], p[2]))
                        .as_vec3(),
                )
            })
            .collect();
        if let Some(element) = positions.iter().position(|p| !p.is_finite()) {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("{what}: world-space POSITION (node {})", instance.node),
                element,
            });
        }
        let nm = normal_matrix(world);
        let normals: Option<Vec<Vec3>> = self
            .attribute(what, prim, Semantic::Normals, Use::Normal, Some(n))?
            .map(|(_, v)| {
                v.chunks_exact(3)
                    .map(|c| {
                        canonical(
                            (nm * DVec3::new(c[0], c[1], c[2]))
                                .normalize_or_zero()
                                .as_vec3(),
                        )
                    })
                    .collect()
            });
        let color_values = self.attribute(what, prim, Semantic::Colors(0), Use::Color, Some(n))?;
        let colors: Option<Vec<Rgb>> = color_values.as_ref().map(|(dims, v)| {
            v.chunks_exact(*dims)
                .map(|c| canonical(DVec3::new(c[0], c[1], c[2]).as_vec3()))
                .collect()
        });
        // VEC4 colours carry alpha: kept for materials that use it (MASK, BLEND).
        let alphas: Option<Vec<f32>> = color_values
            .as_ref()
            .filter(|(dims, _)| *dims == 4 && uses_alpha)
            .map(|(_, v)| v.chunks_exact(4).map(|c| c[3] as f32 + 0.0).collect());
        if let Some(element) = colors.iter().flatten().position(|c| !c.is_finite()) {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("{what}: COLOR_0 (as f32)"),
                element,
            });
        }
        if let Some(k) = alphas
            .iter()
            .flatten()
            .position(|a| !(0.0..=1.0).contains(a))
        {
            let a = alphas.as_ref().map_or(f32::NAN, |v| v[k]);
            return Err(self.invalid(format!(
                "{what}: COLOR_0 alpha of vertex {k} is {a:?}, outside [0, 1]"
            )));
        }
        let uv = [&maps.base, &maps.emissive].map(|r| {
            r.as_ref().map(|r| {
                self.texcoords(what, prim, r, n)
                    .map(|uv| (r.texture.clone(), uv))
            })
        });
        let [base_uv, emissive_uv] = uv;
        let uv = [base_uv.transpose()?, emissive_uv.transpose()?];
        if let Some(element) = uv
            .iter()
            .flatten()
            .find_map(|(_, uv)| uv.iter().position(|c| !c.is_finite()))
        {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("{what}: transformed TEXCOORD (as f32)"),
                element,
            });
        }
        let indices: Vec<u32> = match prim.indices {
            Some(a) => {
                let (_, v) = self.read(a.value(), Use::Indices, None)?;
                // Decoded from unsigned integers of at most 32 bits: exact.
                let indices: Vec<u32> = v.iter().map(|&i| i as u32).collect();
                if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
                    return Err(GltfError::IndexOutOfRange {
                        file: self.file.to_owned(),
                        what: format!("{what}: indices accessor {}", a.value()),
                        index: u64::from(bad),
                        count: n as u64,
                    });
                }
                indices
            }
            None => {
                let n = u32::try_from(n)
                    .map_err(|_| self.invalid(format!("{what}: more than 2³² vertices")))?;
                (0..n).collect()
            }
        };

        let triangles: Vec<[u32; 3]> = match mode {
            Mode::TriangleStrip => (0..indices.len().saturating_sub(2))
                .map(|i| {
                    let t = [indices[i], indices[i + 1], indices[i + 2]];
                    if i % 2 == 0 { t } else { [t[1], t[0], t[2]] }
                })
                .collect(),
            Mode::TriangleFan => (1..indices.len().saturating_sub(1))
                .map(|i| [indices[i], indices[i + 1], indices[0]])
                .collect(),
            _ => {
                if !indices.len().is_multiple_of(3) {
                    let of = if prim.indices.is_some() {
                        "indices"
                    } else {
                        "vertices"
                    };
                    return Err(self.invalid(format!(
                        "{what}: {} {of} in triangle mode, not a multiple of 3",
                        indices.len()
                    )));
                }
                indices
                    .chunks_exact(3)
                    .map(|t| [t[0], t[1], t[2]])
                    .collect()
            }
        };
        let mirrored = world.determinant() < 0.0;
        let mut welder = Welder::new(material, n, normals.is_some(), colors.is_some(), &uv);
        welder.mesh.alphas = alphas.is_some().then(Vec::new);
        for [a, b, c] in triangles {
            let (a, b, c) = (a as usize, b as usize, c as usize);
            let [pa, pb, pc] = [a, b, c].map(|i| positions[i].as_dvec3());
            if a == b || b == c || a == c || (pb - pa).cross(pc - pa) == DVec3::ZERO {
                stats.degenerate_triangles += 1;
                continue;
            }
            let order = if mirrored { [a, c, b] } else { [a, b, c] };
            let attributes = (normals.as_deref(), colors.as_deref(), alphas.as_deref());
            let tri = order.map(|i| welder.vertex(i, &positions, attributes, &uv));
            welder.mesh.push_polygon(&tri);
        }
        stats.vertices_welded += welder.welded;
        if let Some(normals) = &welder.mesh.normals {
            stats.zero_normals += normals.iter().filter(|n| **n == Vec3::ZERO).count();
        }
        Ok((welder.mesh.polygon_count() > 0).then_some(welder.mesh))
    }
}
