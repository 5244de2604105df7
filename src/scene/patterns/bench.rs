//! Benchmark scenes at the scale users render, where Crow's filtering tiler has to
//! earn its keep against the conventional one: "the filtering tiler … takes from two to five
//! times as long" (Crow 1977, "Improving the Display"). Both are deterministic (a fixed hash,
//! no `rand`), both scale with the image, and both face the camera everywhere (orthographic
//! with depth, [`Camera::pixel_orthographic`](crate::scene::Camera::pixel_orthographic)), so
//! every polygon reaches the tiler.
//!
//! - [`mesh_field`]: a continuous, lit, Gouraud-shaded height field of about 200 000 triangles
//!   at 1920 × 1080 (shared vertex indices: only its silhouettes against the floating objects
//!   are edges to filter), plus [`FIELD_OBJECTS`] small faceted pyramids floating in front;
//!   [`mesh_field_with`] builds it with any number of triangles (the scaling study's scenes).
//! - [`faceted_field`]: the same landscape flat-shaded, one colour per face, so every edge of
//!   its 200 000 triangles is a crease to filter (low-poly art, CAD facets, terrain).
//! - [`layers_20k`]: 20 000 flat triangles 3–40 px across at 1024 × 1024, each its own
//!   surface at its own depth: the worst case for a depth buffer with coverage records, every
//!   edge a surface edge and many pixels several layers deep.

use std::f64::consts::TAU;

use glam::{DVec2, DVec3, Vec3};

use super::{
    add_flat_mesh, flat_scene, pixel_to_world, push_grid_triangles, push_pixel_polygon, unit_hash,
};
use crate::scene::{Material, Mesh, Scene};

/// Triangles of the height field at [`FIELD_SIZE`]; other sizes scale it by pixel count.
pub const FIELD_TRIANGLES: f64 = 200_000.0;
/// The image size `mesh-field` is made for.
pub const FIELD_SIZE: (u32, u32) = (1920, 1080);
/// Grid cells the height field reaches beyond each image border, so its outer edges (surface
/// edges, tagged for filtering) lie off screen.
pub const FIELD_MARGIN_CELLS: u32 = 2;
/// Number of floating objects in `mesh-field`.
pub const FIELD_OBJECTS: u32 = 36;
/// Sides of each floating pyramid: it is drawn as that many triangles meeting at its apex.
pub const PYRAMID_SIDES: u32 = 5;
/// Screen depth of the field's mid-height.
const FIELD_DEPTH_MID: f64 = 0.5;
/// Relief of the field: world units (pixels) of height per unit of `h`. With the waves'
/// lengths fixed in pixels, the largest slopes are about 0.7–0.9.
pub const FIELD_RELIEF: f64 = 86.4;

/// Height `h ∈ [−1, 1]` of the field at `u = x/1920`, `v = y/1080` (pixels) and time `t`, with its gradient
/// `(∂h/∂u, ∂h/∂v)`: three plane waves of amplitudes ½, 0.3, 0.2.
fn height(u: f64, v: f64, t: f64) -> (f64, DVec2) {
    const WAVES: [(f64, f64, f64, f64); 3] = [
        // (amplitude, cycles along u, cycles along v, phase speed per unit t)
        (0.5, 1.3, 0.7, 0.05),
        (0.3, 2.9, -1.7, -0.03),
        (0.2, 5.3, 4.1, 0.02),
    ];
    let mut h = 0.0;
    let mut grad = DVec2::ZERO;
    for (a, ku, kv, speed) in WAVES {
        let phase = TAU * (ku * u + kv * v) + speed * t;
        h += a * phase.sin();
        grad += a * phase.cos() * TAU * DVec2::new(ku, kv);
    }
    (h, grad)
}

/// Height-field triangles of `mesh-field` for a `width × height` image: [`FIELD_TRIANGLES`]
/// scaled by pixel count against [`FIELD_SIZE`].
pub fn field_triangles(width: u32, height: u32) -> f64 {
    let base = f64::from(FIELD_SIZE.0) * f64::from(FIELD_SIZE.1);
    FIELD_TRIANGLES * f64::from(width) * f64::from(height) / base
}

/// Grid cells `(nx, ny)` of `mesh-field`'s height field for a `width × height` image:
/// [`field_grid_with`] for [`field_triangles`].
pub fn field_grid(width: u32, height: u32) -> (u32, u32) {
    field_grid_with(width, height, field_triangles(width, height))
}

/// Grid cells `(nx, ny)` of a height field of about `triangles` triangles over a
/// `width × height` image: square cells of side `c` with `(W/c + 2m)(H/c + 2m) ≈ N/2`
/// (`N = triangles`, `m` the margin [`FIELD_MARGIN_CELLS`]), rounded to whole cells; `(0, 0)`
/// for an empty image, a count that is not finite, or too few triangles for the margin.
pub fn field_grid_with(width: u32, height: u32, triangles: f64) -> (u32, u32) {
    let (w, h) = (f64::from(width), f64::from(height));
    let cells = triangles / 2.0;
    let m = f64::from(FIELD_MARGIN_CELLS);
    // W H s² + 2m (W + H) s + 4m² = cells, for s = 1/c: the positive root.
    let (qa, qb, qc) = (w * h, 2.0 * m * (w + h), 4.0 * m * m - cells);
    if w * h <= 0.0 || !triangles.is_finite() || qc >= 0.0 {
        return (0, 0);
    }
    let s = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    let along = |len: f64| ((len * s).round().max(1.0) as u32) + 2 * FIELD_MARGIN_CELLS;
    (along(w), along(h))
}

/// `mesh-field`: a height field over the whole image and beyond it by
/// [`FIELD_MARGIN_CELLS`], a grid of [`field_grid`] square-ish cells, each split into two
/// triangles on shared vertex indices (one mesh, so the surface is continuous). The height is
/// three plane waves (`height`) whose lengths are fixed in pixels, so that a larger image
/// shows more of the same landscape at the same density of triangles; screen depth
/// `z = 0.5 + ρ h / 2000` (relief `ρ =` [`FIELD_RELIEF`] px); per-vertex normals are the
/// analytic ones of the surface in world space and per-vertex colours run from moss green
/// (low) to pale stone (high); the material is lit by the default light. `t` drifts the waves.
///
/// In front, [`FIELD_OBJECTS`] pyramids of [`PYRAMID_SIDES`] triangles each, apex towards the
/// viewer, base radius 6–24 px at 1080 rows (scaled with the height, at least 2 px), tilted up
/// to 0.35 rad, at depths 0.15–0.3, each its own lit mesh with its own colour (face normals:
/// faceted). Positions and shapes come from a fixed hash. Every polygon faces the camera.
///
/// It is [`mesh_field_with`] for [`field_triangles`].
pub fn mesh_field(width: u32, height_px: u32, t: f64) -> Scene {
    mesh_field_with(width, height_px, field_triangles(width, height_px), t)
}

/// How the height field of [`field_scene`] is shaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldSurface {
    /// Gouraud: shared vertex indices, the surface's analytic normals and a colour per vertex
    /// (`mesh-field`): only silhouettes and surface edges are edges to filter.
    Smooth,
    /// Flat: each triangle its own three vertices of one colour (the colour of its mean
    /// height, lit with its face normal), as in low-poly art, CAD facets and terrain
    /// (`faceted-field`): every edge is a crease.
    Faceted,
}

/// A `mesh-field`-like scene whose height field has about `triangles` triangles (a
/// [`field_grid_with`] grid) instead of [`mesh_field`]'s density: the same landscape, lighting
/// and floating objects ([`FIELD_OBJECTS`] × [`PYRAMID_SIDES`] triangles on top of the
/// field's), only finer or coarser — the scene of the lab's scaling study
/// ([`crate::lab::scaling`]). Fewer triangles than the margin needs leave the field empty.
///
/// It is [`field_scene`] with a [`FieldSurface::Smooth`] surface.
pub fn mesh_field_with(width: u32, height_px: u32, triangles: f64, t: f64) -> Scene {
    field_scene(width, height_px, triangles, t, FieldSurface::Smooth)
}

/// `faceted-field`: [`mesh_field`]'s landscape and floating objects with a
/// [`FieldSurface::Faceted`] height field, one colour per face, so every edge of the field is
/// a crease. `t` drifts the waves.
pub fn faceted_field(width: u32, height_px: u32, t: f64) -> Scene {
    let triangles = field_triangles(width, height_px);
    field_scene(width, height_px, triangles, t, FieldSurface::Faceted)
}

/// The field scenes: a height field of about `triangles` triangles (a [`field_grid_with`]
/// grid) shaded as `surface` says, and the floating objects in front.
pub fn field_scene(
    width: u32,
    height_px: u32,
    triangles: f64,
    t: f64,
    surface: FieldSurface,
) -> Scene {
    let mut scene = flat_scene(width, height_px, Vec3::new(0.02, 0.03, 0.05));
    let (w, h) = (f64::from(width), f64::from(height_px));
    let (nx, ny) = field_grid_with(width, height_px, triangles);
    scene.materials.push(Material {
        base_color: Vec3::ONE,
        lit: true,
        double_sided: false,
        emissive: Vec3::ZERO,
        alpha: crate::scene::Alpha::OPAQUE,
    });
    let mut mesh = Mesh::new(0);
    if nx > 0 && ny > 0 {
        let (inner_x, inner_y) = (nx - 2 * FIELD_MARGIN_CELLS, ny - 2 * FIELD_MARGIN_CELLS);
        let cell = DVec2::new(w / f64::from(inner_x), h / f64::from(inner_y));
        let m = f64::from(FIELD_MARGIN_CELLS);
        let z_mid = FIELD_DEPTH_MID;
        let z_half = FIELD_RELIEF / 2000.0;
        let (fw, fh) = (f64::from(FIELD_SIZE.0), f64::from(FIELD_SIZE.1));
        let low = DVec3::new(0.18, 0.38, 0.12);
        let high = DVec3::new(0.78, 0.74, 0.66);
        let mut normals = Vec::with_capacity(((nx + 1) * (ny + 1)) as usize);
        let mut heights = Vec::with_capacity(normals.capacity());
        for j in 0..=ny {
            for i in 0..=nx {
                let p = (DVec2::new(f64::from(i), f64::from(j)) - m) * cell;
                let (hv, grad) = height(p.x / fw, p.y / fh, t);
                // World Z = 1000 − 2000 z = −2000 z_half h (+ const); X = x − W/2, Y = H/2 − y,
                // so ∂Z/∂X = −2000 z_half ∂h/∂x and ∂Z/∂Y = +2000 z_half ∂h/∂y.
                let k = 2000.0 * z_half;
                let dzdx = -k * grad.x / fw;
                let dzdy = k * grad.y / fh;
                normals.push(DVec3::new(-dzdx, -dzdy, 1.0).normalize().as_vec3());
                heights.push(hv);
                let color = low.lerp(high, 0.5 * (hv + 1.0)).as_vec3();
                mesh.push_colored_vertex(
                    pixel_to_world(width, height_px, p, z_mid + z_half * hv),
                    color,
                );
            }
        }
        // Counter-clockwise seen from the camera (see the tessellated plane).
        push_grid_triangles(&mut mesh, 0, nx, ny);
        match surface {
            FieldSurface::Smooth => mesh.normals = Some(normals),
            FieldSurface::Faceted => {
                // Each face its own vertices, coloured by its mean height; no normals, so the
                // face normal lights it.
                let grid = std::mem::replace(&mut mesh, Mesh::new(0));
                for face in grid.polygons() {
                    let mean =
                        face.iter().map(|&v| heights[v as usize]).sum::<f64>() / face.len() as f64;
                    let color = low.lerp(high, 0.5 * (mean + 1.0)).as_vec3();
                    let corners: Vec<u32> = face
                        .iter()
                        .map(|&v| mesh.push_colored_vertex(grid.positions[v as usize], color))
                        .collect();
                    mesh.push_polygon(&corners);
                }
            }
        }
    }
    scene.meshes.push(mesh);

    let scale = (h / f64::from(FIELD_SIZE.1)).max(0.0);
    for k in 0..u64::from(FIELD_OBJECTS) {
        let r = |n: u64| unit_hash(0xF1E1_D000 + k * 16 + n);
        let centre = DVec2::new(r(0) * w, r(1) * h);
        let radius = ((6.0 + 18.0 * r(2)) * scale).max(2.0);
        let z = 0.15 + 0.15 * r(3);
        let color = Vec3::new(
            (0.3 + 0.7 * r(4)) as f32,
            (0.2 + 0.6 * r(5)) as f32,
            (0.2 + 0.8 * r(6)) as f32,
        );
        scene.materials.push(Material {
            base_color: color,
            lit: true,
            double_sided: false,
            emissive: Vec3::ZERO,
            alpha: crate::scene::Alpha::OPAQUE,
        });
        let mut obj = Mesh::new(scene.materials.len() - 1);
        // Apex displaced sideways by the tilt; it is nearer than the base by `radius` world
        // units (screen depth radius/2000), so every side faces the viewer.
        let tilt = DVec2::from_angle(TAU * r(7)) * (0.35 * r(8) * radius);
        let apex = obj.push_vertex(pixel_to_world(
            width,
            height_px,
            centre + tilt,
            z - radius / 2000.0,
        ));
        let turn = TAU * r(9);
        let base: Vec<u32> = (0..PYRAMID_SIDES)
            .map(|s| {
                let a = turn + TAU * f64::from(s) / f64::from(PYRAMID_SIDES);
                let p = centre + DVec2::from_angle(a) * radius;
                obj.push_vertex(pixel_to_world(width, height_px, p, z))
            })
            .collect();
        for s in 0..base.len() {
            // Base points run clockwise on the y-down screen; (apex, next, this) is
            // counter-clockwise, facing the camera.
            obj.push_polygon(&[apex, base[(s + 1) % base.len()], base[s]]);
        }
        scene.meshes.push(obj);
    }
    scene
}

/// Triangles of `layers-20k` at [`LAYERS_SIZE`]; other sizes scale it by pixel count.
pub const LAYERS_TRIANGLES: f64 = 20_000.0;
/// The image size `layers-20k` is made for.
pub const LAYERS_SIZE: (u32, u32) = (1024, 1024);
/// Smallest and largest circumscribed diameter of a `layers-20k` triangle, pixels.
pub const LAYER_DIAMETER_PX: (f64, f64) = (3.0, 40.0);

/// Number of triangles of `layers-20k` for a `width × height` image (at least 1 unless the
/// image is empty).
pub fn layers_count(width: u32, height: u32) -> usize {
    let pixels = f64::from(width) * f64::from(height);
    let base = f64::from(LAYERS_SIZE.0) * f64::from(LAYERS_SIZE.1);
    if pixels <= 0.0 {
        0
    } else {
        (LAYERS_TRIANGLES * pixels / base).round().max(1.0) as usize
    }
}

/// `layers-20k`: [`layers_count`] flat triangles over mid grey, each one unlit mesh of its own
/// colour. Triangle `k` has its centre uniform in the image, a circumscribed diameter uniform
/// in [`LAYER_DIAMETER_PX`], and its vertices at angles `θ + 2π i/3 ± 0.45` rad about the
/// centre (no slivers: every angle of the triangle is at least 34°). Depths are
/// distinct: triangle `k` gets `0.02 + 0.96 (π(k) + ½)/N` for a fixed pseudo-random
/// permutation `π`, so drawing order and depth order are unrelated. `t` moves every triangle
/// by `t/8` px along its own direction.
pub fn layers_20k(width: u32, height: u32, t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::splat(0.18));
    let n = layers_count(width, height);
    let (w, h) = (f64::from(width), f64::from(height));
    // Fisher–Yates with the hash as its generator: depth ranks.
    let mut rank: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (unit_hash(0x1A7E_0000_0000 + i as u64) * (i + 1) as f64) as usize;
        rank.swap(i, j.min(i));
    }
    let (d0, d1) = LAYER_DIAMETER_PX;
    for (k, &rk) in rank.iter().enumerate() {
        let r = |m: u64| unit_hash(((k as u64) << 4) + m);
        let drift = DVec2::from_angle(TAU * r(0)) * (t / 8.0);
        let centre = DVec2::new(r(1) * w, r(2) * h) + drift;
        let radius = (d0 + (d1 - d0) * r(3)) / 2.0;
        let theta = TAU * r(4);
        let pts: Vec<DVec2> = (0..3)
            .map(|i| {
                let a = theta + TAU * f64::from(i) / 3.0 + 0.9 * (r(5 + i as u64) - 0.5);
                centre + DVec2::from_angle(a) * radius
            })
            .collect();
        let color = Vec3::new(
            (0.05 + 0.9 * r(8)) as f32,
            (0.05 + 0.9 * r(9)) as f32,
            (0.05 + 0.9 * r(10)) as f32,
        );
        let z = 0.02 + 0.96 * (rk as f64 + 0.5) / n as f64;
        let mesh = add_flat_mesh(&mut scene, color);
        push_pixel_polygon(&mut scene, mesh, &pts, |_| z);
    }
    scene
}
