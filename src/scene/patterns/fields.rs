//! Fields of many small features. The picket fence is the paper's "highly periodic" scene
//! (the text beside Fig. 2) that sampling turns into "a few broad strips"; the sub-pixel
//! objects are the small polygons whose weighted area the filtering tiler keeps (Fig. 13)
//! and a point sampler makes blink as they move; the tessellated plane is a smooth surface
//! of adjacent polygons whose shared edges must leave no seam (the adjacent-polygon case of
//! DESIGN §6).

use std::f64::consts::TAU;

use glam::{DVec2, Vec3};

use super::{
    add_flat_mesh, flat_scene, linear_spacing, pixel_to_world, push_grid_triangles,
    push_pixel_polygon, rotate_about, unit_hash,
};
use crate::geometry::clip::rect;
use crate::scene::Scene;

/// Bar period at the left of the picket fence, pixels.
pub const PICKET_LEFT_PERIOD_PX: f64 = 6.0;
/// Bar period at the right, pixels: past the Nyquist period of 2 px.
pub const PICKET_RIGHT_PERIOD_PX: f64 = 1.2;
/// Drift of the fence per unit of `t`, pixels.
pub const PICKET_DRIFT_PX: f64 = 1.0 / 8.0;

/// `picket-fence`: white bars on black over the full height. Bar edges follow
/// [`linear_spacing`] with half the period as the gap, so the period falls linearly from
/// 6 px at the left to 1.2 px at the right and each bar is half its period wide; `t` shifts
/// everything right by `t/8` px.
pub fn picket_fence(width: u32, height: u32, t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let mesh = add_flat_mesh(&mut scene, Vec3::ONE);
    let (w, h) = (f64::from(width), f64::from(height));
    let shift = PICKET_DRIFT_PX * t;
    let edges = linear_spacing(w, PICKET_LEFT_PERIOD_PX / 2.0, PICKET_RIGHT_PERIOD_PX / 2.0);
    for bar in edges.chunks_exact(2) {
        let r = rect(bar[0] + shift, 0.0, bar[1] + shift, h);
        push_pixel_polygon(&mut scene, mesh, &r, |_| 0.5);
    }
    scene
}

/// Smallest and largest extent (longest vertex-to-vertex distance) of the small objects, px.
pub const SMALL_OBJECT_SIZE_PX: (f64, f64) = (0.1, 0.8);

/// `small-objects`: on dark grey, one object per cell of a grid of pitch
/// `max(4, min(W, H)/32)` px, jittered within its cell: an equilateral triangle or a square
/// whose longest extent is 0.1–0.8 px, in one of four colours, at its own depth. Each moves
/// at 0.05–0.25 px per unit of `t` in its own direction and spins slowly, so it crosses pixel
/// boundaries as `t` runs. Everything is drawn from a fixed hash: the same for every call.
pub fn small_objects(width: u32, height: u32, t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::splat(0.05));
    let palette = [
        Vec3::new(1.0, 0.2, 0.1),
        Vec3::new(0.2, 1.0, 0.2),
        Vec3::new(0.2, 0.3, 1.0),
        Vec3::new(1.0, 1.0, 0.3),
    ];
    let meshes = palette.map(|c| add_flat_mesh(&mut scene, c));
    let pitch = (f64::from(width.min(height)) / 32.0).max(4.0);
    let nx = (f64::from(width) / pitch).floor() as u64;
    let ny = (f64::from(height) / pitch).floor() as u64;
    let (min_size, max_size) = SMALL_OBJECT_SIZE_PX;
    for j in 0..ny {
        for i in 0..nx {
            let key = (j * nx + i) * 16;
            let r = |k: u64| unit_hash(key + k);
            let cell = DVec2::new(i as f64 + 0.5, j as f64 + 0.5) * pitch;
            let jitter = DVec2::new(r(0) - 0.5, r(1) - 0.5) * (pitch / 2.0);
            let velocity = DVec2::from_angle(TAU * r(2)) * (0.05 + 0.2 * r(3));
            let centre = cell + jitter + velocity * t;
            let size = min_size + (max_size - min_size) * r(4);
            let sides = if r(5) < 0.5 { 3 } else { 4 };
            // Longest chord of a regular n-gon of circumradius R: R√3 (n = 3), 2R (n = 4).
            let radius = if sides == 3 {
                size / 3f64.sqrt()
            } else {
                size / 2.0
            };
            let angle = TAU * r(6) + 0.2 * (r(7) - 0.5) * t;
            let polygon: Vec<DVec2> = (0..sides)
                .map(|k| centre + DVec2::from_angle(angle + TAU * k as f64 / sides as f64) * radius)
                .collect();
            let mesh = meshes[(r(8) * palette.len() as f64) as usize % palette.len()];
            let z = 0.3 + 0.4 * r(9);
            push_pixel_polygon(&mut scene, mesh, &polygon, |_| z);
        }
    }
    scene
}

/// Rotation of the tessellated plane, radians.
const PLANE_ANGLE: f64 = 0.1;

/// `tessellated-plane`: a square `0.75 min(W, H)` on a side, centred, turned by 0.1 rad, cut
/// into `n × n` cells of about 6 px (`2 ≤ n ≤ 64`), each cell two triangles `(a, b, c)`,
/// `(a, c, d)` on shared vertex indices, all one mesh and one light grey over near black.
/// Rendered right, it is one grey square with no trace of its 3 n² + 2 n interior edges.
pub fn tessellated_plane(width: u32, height: u32, _t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::splat(0.02));
    let mesh = add_flat_mesh(&mut scene, Vec3::splat(0.8));
    let side = 0.75 * f64::from(width.min(height));
    let n = (side / 6.0).round().clamp(2.0, 64.0) as u32;
    let cell = side / f64::from(n);
    let centre = DVec2::new(f64::from(width), f64::from(height)) / 2.0;
    let m = &mut scene.meshes[mesh];
    for j in 0..=n {
        for i in 0..=n {
            let p = centre + (DVec2::new(f64::from(i), f64::from(j)) - f64::from(n) / 2.0) * cell;
            m.push_vertex(pixel_to_world(
                width,
                height,
                rotate_about(p, centre, PLANE_ANGLE),
                0.5,
            ));
        }
    }
    push_grid_triangles(m, 0, n, n);
    scene
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn small_object_polygons_have_the_stated_extent() {
        let s = small_objects(64, 64, 0.0);
        let mut count = 0;
        for mesh in &s.meshes {
            for poly in mesh.polygons() {
                let p: Vec<Vec3> = poly.iter().map(|&i| mesh.positions[i as usize]).collect();
                let extent = p
                    .iter()
                    .flat_map(|a| p.iter().map(move |b| f64::from((*a - *b).length())))
                    .fold(0.0, f64::max);
                assert!((0.1 - 1e-5..=0.8 + 1e-5).contains(&extent), "{extent}");
                let sides = p.len() as f64;
                // Interior angle of a regular polygon: π (n − 2) / n.
                let a = f64::from((p[0] - p[1]).angle_between(p[2] - p[1]));
                assert!((a - PI * (sides - 2.0) / sides).abs() < 1e-3);
                count += 1;
            }
        }
        assert_eq!(count, 16 * 16);
    }
}
