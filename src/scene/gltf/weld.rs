//! Welding (DESIGN §6): the vertices of one emitted mesh that are bitwise identical in every
//! attribute the renderer uses (texture coordinates of the material's textures and vertex alpha
//! included) share one index, so the adjacent-polygon list finds their edges.

use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::scene::{Mesh, MeshTexture, Rgb};
use crate::texture::Texture;

/// A primitive's texture coordinates per texture slot (base colour, emission): the texture's
/// index and one coordinate pair per source vertex.
pub(super) type SlotCoordinates = [Option<(Arc<Texture>, Vec<Vec2>)>; 2];

/// A primitive's per-vertex normals, colours and alphas, where it has them.
pub(super) type VertexAttributes<'a> = (Option<&'a [Vec3]>, Option<&'a [Rgb]>, Option<&'a [f32]>);

/// `-0.0 → 0.0`, so that welding does not split on the sign of zero.
pub(super) fn canonical(v: Vec3) -> Vec3 {
    v + Vec3::ZERO
}

pub(super) fn bits(v: Vec3) -> [u32; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

/// Welds the vertices of one emitted mesh (see the module doc, step 6).
pub(super) struct Welder {
    pub(super) mesh: Mesh,
    /// Source vertex → emitted vertex, `u32::MAX` while unused.
    remap: Vec<u32>,
    table: HashMap<[u32; 14], u32>,
    pub(super) welded: usize,
}

impl Welder {
    pub(super) fn new(
        material: usize,
        source_vertices: usize,
        normals: bool,
        colors: bool,
        uv: &SlotCoordinates,
    ) -> Self {
        let mut mesh = Mesh::new(material);
        mesh.normals = normals.then(Vec::new);
        mesh.colors = colors.then(Vec::new);
        let slot = |s: &Option<(Arc<Texture>, Vec<Vec2>)>| {
            s.as_ref().map(|(texture, _)| MeshTexture {
                texture: texture.clone(),
                uv: Vec::new(),
            })
        };
        mesh.base_texture = slot(&uv[0]);
        mesh.emissive_texture = slot(&uv[1]);
        Self {
            mesh,
            remap: vec![u32::MAX; source_vertices],
            table: HashMap::new(),
            welded: 0,
        }
    }

    /// The emitted index of source vertex `i`, with its normal, colour and alpha where the
    /// primitive has them.
    pub(super) fn vertex(
        &mut self,
        i: usize,
        p: &[Vec3],
        (n, c, a): VertexAttributes,
        uv: &SlotCoordinates,
    ) -> u32 {
        if self.remap[i] != u32::MAX {
            return self.remap[i];
        }
        let normal = n.map_or(Vec3::ZERO, |n| n[i]);
        let color = c.map_or(Vec3::ZERO, |c| c[i]);
        let alpha = a.map_or(0.0, |a| a[i]);
        let coords = [0, 1].map(|k| {
            uv[k]
                .as_ref()
                .map_or(Vec2::ZERO, |(_, c)| c[i] + Vec2::ZERO)
        });
        let mut key = [0u32; 14];
        key[..3].copy_from_slice(&bits(p[i]));
        key[3..6].copy_from_slice(&bits(normal));
        key[6..9].copy_from_slice(&bits(color));
        for (k, c) in coords.iter().enumerate() {
            key[9 + 2 * k] = c.x.to_bits();
            key[10 + 2 * k] = c.y.to_bits();
        }
        key[13] = alpha.to_bits();
        let index = match self.table.entry(key) {
            Entry::Occupied(e) => {
                self.welded += 1;
                *e.get()
            }
            Entry::Vacant(e) => {
                let index = self.mesh.push_vertex(p[i]);
                if let Some(normals) = &mut self.mesh.normals {
                    normals.push(normal);
                }
                if let Some(colors) = &mut self.mesh.colors {
                    colors.push(color);
                }
                if let Some(alphas) = &mut self.mesh.alphas {
                    alphas.push(alpha);
                }
                let slots = [&mut self.mesh.base_texture, &mut self.mesh.emissive_texture];
                for (slot, c) in slots.into_iter().zip(coords) {
                    if let Some(t) = slot {
                        t.uv.push(c);
                    }
                }
                *e.insert(index)
            }
        };
        self.remap[i] = index;
        index
    }
}
