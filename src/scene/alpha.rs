//! Alpha in the world-space scene: the geometric cut of [`AlphaMode::Mask`] materials and the
//! per-polygon opacity of [`AlphaMode::Blend`] ones.
//!
//! **Mask.** A vertex's alpha is the material's factor times its [`Mesh::alphas`] entry (1
//! without one), linear over each planar polygon (glTF interpolates vertex attributes
//! linearly in world space). The surface exists where alpha is at least the cutoff, so
//! [`apply_masks`] cuts every polygon of a masked mesh along the line `alpha = cutoff` —
//! exactly, in world space — and keeps the part at or above it: a constant alpha keeps or
//! drops the polygon whole, a varying one leaves a convex polygon whose new edge is a
//! real edge. A vertex created on an edge is computed from the edge's lower-index endpoint
//! and shared by both polygons of the edge, so the adjacent-polygon list still finds the
//! shared edges, and the cut edges, which have no neighbour, are tagged and filtered like
//! any sheet border. Cut vertices carry alpha = cutoff exactly, so a second cut changes
//! nothing. A base-colour texture's alpha is not part of the cut (it would need the
//! texture's contour as geometry): [`MaskStats::texture_alpha_ignored`] counts the meshes
//! where it was left out.
//!
//! **Blend.** A polygon's opacity ([`polygon_opacity`]) is the factor times the mean of its
//! vertices' alphas: constant over the polygon (exact for a constant vertex alpha; a varying
//! one is averaged, and [`blend_alpha_averaged`] counts where).

use std::collections::HashMap;

use glam::{Vec2, Vec3};

use super::{AlphaMode, Material, Mesh, Scene};

/// What [`apply_masks`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MaskStats {
    /// Polygons of masked meshes cut along the alpha contour (part kept).
    pub polygons_cut: usize,
    /// Polygons of masked meshes wholly below the cutoff, removed.
    pub polygons_dropped: usize,
    /// Masked meshes whose base-colour texture has texels of alpha below 1: that alpha is not
    /// part of the cut.
    pub texture_alpha_ignored: usize,
}

/// Cuts every mesh of a [`AlphaMode::Mask`] material to where its alpha is at least the
/// cutoff (module doc). Meshes of other materials, and meshes that are wholly kept, are
/// left as they are.
pub fn apply_masks(scene: &mut Scene) -> MaskStats {
    let mut stats = MaskStats::default();
    for mesh in &mut scene.meshes {
        let Some(material) = scene.materials.get(mesh.material) else {
            continue;
        };
        let AlphaMode::Mask { cutoff } = material.alpha.mode else {
            continue;
        };
        if mesh
            .base_texture
            .as_ref()
            .is_some_and(|t| t.texture.texels().iter().any(|t| t.w < 1.0))
        {
            stats.texture_alpha_ignored += 1;
        }
        cut_mesh(mesh, material.alpha.factor, cutoff, &mut stats);
    }
    stats
}

/// The alpha of vertex `i` of `mesh` under `factor`.
fn vertex_alpha(mesh: &Mesh, factor: f32, i: usize) -> f32 {
    factor * mesh.alphas.as_ref().map_or(1.0, |a| a[i])
}

fn cut_mesh(mesh: &mut Mesh, factor: f32, cutoff: f32, stats: &mut MaskStats) {
    let n = mesh.positions.len();
    let alpha: Vec<f32> = (0..n).map(|i| vertex_alpha(mesh, factor, i)).collect();
    let kept = |i: u32| alpha.get(i as usize).is_some_and(|&a| a >= cutoff);
    if mesh.indices.iter().all(|&i| kept(i)) {
        return;
    }
    let mut out_indices = Vec::with_capacity(mesh.indices.len());
    let mut out_offsets = vec![0u32];
    let mut created: HashMap<(u32, u32), u32> = HashMap::new();
    let mut polygon = Vec::new();
    for k in 0..mesh.polygon_count() {
        let source: Vec<u32> = mesh.polygon(k).to_vec();
        if source.iter().any(|&i| i as usize >= n) {
            // Out-of-range indices are the projection's to count as degenerate.
            out_indices.extend_from_slice(&source);
            out_offsets.push(out_indices.len() as u32);
            continue;
        }
        let inside = source.iter().filter(|&&i| kept(i)).count();
        if inside == source.len() {
            out_indices.extend_from_slice(&source);
            out_offsets.push(out_indices.len() as u32);
            continue;
        }
        if inside == 0 {
            stats.polygons_dropped += 1;
            continue;
        }
        // Sutherland–Hodgman against `alpha ≥ cutoff`.
        polygon.clear();
        for e in 0..source.len() {
            let (a, b) = (source[e], source[(e + 1) % source.len()]);
            if kept(a) {
                polygon.push(a);
            }
            if kept(a) != kept(b) {
                let key = (a.min(b), a.max(b));
                let v = *created
                    .entry(key)
                    .or_insert_with(|| cut_vertex(mesh, &alpha, key, factor, cutoff));
                polygon.push(v);
            }
        }
        stats.polygons_cut += 1;
        out_indices.extend_from_slice(&polygon);
        out_offsets.push(out_indices.len() as u32);
    }
    mesh.indices = out_indices;
    mesh.offsets = out_offsets;
}

/// Appends the vertex where alpha (`alpha`, the vertices' under `factor`) crosses `cutoff` on
/// the edge `(lo, hi)` (`lo < hi`), interpolated from `lo`, and returns its index.
fn cut_vertex(
    mesh: &mut Mesh,
    alpha: &[f32],
    (lo, hi): (u32, u32),
    factor: f32,
    cutoff: f32,
) -> u32 {
    let (a, b) = (lo as usize, hi as usize);
    let (fa, fb) = (f64::from(alpha[a]), f64::from(alpha[b]));
    let t = ((f64::from(cutoff) - fa) / (fb - fa)) as f32;
    let lerp3 = |p: Vec3, q: Vec3| p + (q - p) * t;
    let lerp2 = |p: Vec2, q: Vec2| p + (q - p) * t;
    let index = mesh.positions.len() as u32;
    let p = lerp3(mesh.positions[a], mesh.positions[b]);
    mesh.positions.push(p);
    if let Some(normals) = &mut mesh.normals {
        let n = lerp3(normals[a], normals[b]).normalize_or_zero();
        normals.push(n);
    }
    if let Some(colors) = &mut mesh.colors {
        let c = lerp3(colors[a], colors[b]);
        colors.push(c);
    }
    if let Some(alphas) = &mut mesh.alphas {
        // The vertex's own alpha, so that factor × alpha is the cutoff, rounded up so that
        // a second cut keeps it. An edge is cut only when alpha varies, so `factor > 0`.
        let mut own = cutoff / factor;
        while factor * own < cutoff {
            own = own.next_up();
        }
        alphas.push(own);
    }
    for t in [&mut mesh.base_texture, &mut mesh.emissive_texture]
        .into_iter()
        .flatten()
    {
        let uv = lerp2(t.uv[a], t.uv[b]);
        t.uv.push(uv);
    }
    index
}

/// The opacity of polygon `k` of `mesh` drawn with `material`: 1 unless the material blends,
/// else the factor times the mean vertex alpha, in `[0, 1]`.
pub fn polygon_opacity(material: &Material, mesh: &Mesh, k: usize) -> f32 {
    if material.alpha.mode != AlphaMode::Blend {
        return 1.0;
    }
    let factor = material.alpha.factor;
    let Some(alphas) = &mesh.alphas else {
        return factor.clamp(0.0, 1.0);
    };
    let poly = mesh.polygon(k);
    let sum: f32 = poly
        .iter()
        .map(|&i| alphas.get(i as usize).copied().unwrap_or(1.0))
        .sum();
    (factor * sum / poly.len().max(1) as f32).clamp(0.0, 1.0)
}

/// Polygons of blended meshes whose vertex alphas differ (their opacity is the mean).
pub fn blend_alpha_averaged(scene: &Scene) -> usize {
    scene
        .meshes
        .iter()
        .filter(|m| {
            scene
                .materials
                .get(m.material)
                .is_some_and(|mat| mat.alpha.mode == AlphaMode::Blend)
        })
        .map(|m| {
            let Some(alphas) = &m.alphas else { return 0 };
            m.polygons()
                .filter(|p| {
                    let first = p.first().and_then(|&i| alphas.get(i as usize));
                    p.iter().any(|&i| alphas.get(i as usize) != first)
                })
                .count()
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Alpha;

    /// A scene of one mesh, the cut not yet applied (the builder would apply it).
    fn scene_of(mesh: Mesh, material: Material) -> Scene {
        let mut scene = Scene::builder(8, 8).build();
        scene.materials.push(material);
        scene.meshes.push(Mesh {
            material: 0,
            ..mesh
        });
        scene
    }

    fn masked(cutoff: f32) -> Material {
        Material {
            alpha: Alpha {
                factor: 1.0,
                mode: AlphaMode::Mask { cutoff },
            },
            ..Material::unlit(Vec3::ONE)
        }
    }

    /// Two triangles of a square sharing the diagonal, alpha 0 on the left and 1 on the
    /// right: the cut at ½ keeps the right half, the new vertex on the shared edge shared.
    #[test]
    fn a_linear_alpha_is_cut_at_its_contour_with_shared_vertices() {
        let mut mesh = Mesh::new(0);
        for p in [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)] {
            mesh.push_vertex(Vec3::new(p.0, p.1, 0.0));
        }
        mesh.alphas = Some(vec![0.0, 1.0, 1.0, 0.0]);
        mesh.push_polygon(&[0, 1, 2]);
        mesh.push_polygon(&[0, 2, 3]);
        let mut scene = scene_of(mesh, masked(0.5));
        let stats = apply_masks(&mut scene);
        assert_eq!(stats.polygons_cut, 2);
        let mesh = &scene.meshes[0];
        // Area kept: the right half of the square.
        let area: f32 = mesh
            .polygons()
            .map(|p| {
                let pts: Vec<Vec3> = p.iter().map(|&i| mesh.positions[i as usize]).collect();
                (0..pts.len())
                    .map(|k| {
                        let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                        a.x * b.y - b.x * a.y
                    })
                    .sum::<f32>()
                    / 2.0
            })
            .sum();
        assert_eq!(area, 2.0);
        // The diagonal's cut vertex is one vertex of both polygons.
        let shared = mesh
            .polygon(0)
            .iter()
            .filter(|i| mesh.polygon(1).contains(i));
        assert_eq!(shared.count(), 2);
        // A second cut changes nothing.
        let before = scene.meshes[0].clone();
        assert_eq!(apply_masks(&mut scene), MaskStats::default());
        assert_eq!(scene.meshes[0].indices, before.indices);
    }

    #[test]
    fn a_constant_alpha_keeps_or_drops_whole_polygons() {
        let mut mesh = Mesh::new(0);
        mesh.push_polygon_at(&[Vec3::ZERO, Vec3::X, Vec3::Y]);
        for (factor, left) in [(0.49, 0), (0.5, 1)] {
            let mut m = masked(0.5);
            m.alpha.factor = factor;
            let mut scene = scene_of(mesh.clone(), m);
            let stats = apply_masks(&mut scene);
            assert_eq!(scene.meshes[0].polygon_count(), left, "{factor}");
            assert_eq!(stats.polygons_dropped, 1 - left);
        }
    }
}
