//! Colour that varies across a polygon (Gouraud shading, vertex colours): a method that keeps
//! one colour per fragment, the colour at the pixel centre, is exact only for flat colour, and
//! misses by the colour gradient times the offset of the visible coverage's centroid from the
//! centre (DESIGN §7, "Shading").

use std::f64::consts::PI;

use glam::{DVec2, Vec3};

use super::{flat_scene, pixel_to_world, unit_hash};
use crate::scene::{Material, Mesh, Rgb, Scene};

/// Triangles in `gouraud-ramps`.
pub const RAMP_TRIANGLES: usize = 10;
/// Height of each triangle over its long edge, pixels: its colour goes from 0 to 1 across it.
pub const RAMP_WIDTH_PX: f64 = 8.0;
/// The light background of `gouraud-ramps`.
pub const RAMP_BACKGROUND: Rgb = Vec3::new(0.85, 0.85, 0.8);

/// `gouraud-ramps`: [`RAMP_TRIANGLES`] slender triangles, each with a long edge of
/// 0.75 · min(W, H) at its own slant (18° apart, none axis-aligned) through a point near the
/// image centre, and its apex [`RAMP_WIDTH_PX`] from it, so that they overlap near the centre.
/// Their colour goes from 0 on the long edge to 1 at the apex (vertex colours: black on the
/// long edge, a hue with a channel at 1 at the apex), normal to the long edge. Each is its own
/// surface at its own constant depth, the depths in an order unlike the drawing order, over a
/// light background. `t` moves each 1/8 px per unit along its long edge's normal.
pub fn gouraud_ramps(width: u32, height: u32, t: f64) -> Scene {
    let mut scene = flat_scene(width, height, RAMP_BACKGROUND);
    let (w, h) = (f64::from(width), f64::from(height));
    let size = w.min(h);
    let centre = DVec2::new(w / 2.0, h / 2.0);
    let length = 0.75 * size;
    scene.materials.push(Material::unlit(Vec3::ONE));
    let material = scene.materials.len() - 1;
    for k in 0..RAMP_TRIANGLES {
        let angle = 0.13 + k as f64 * PI / RAMP_TRIANGLES as f64;
        let along = DVec2::from_angle(angle);
        let normal = along.perp();
        // The long edges pass within 0.1 · size of the centre, on alternating sides.
        let offset = (unit_hash(3 * k as u64) - 0.5) * 0.2 * size + t / 8.0;
        let mid = centre + normal * offset;
        let a = mid - along * (length / 2.0);
        let b = mid + along * (length / 2.0);
        let u = 0.3 + 0.4 * unit_hash(3 * k as u64 + 1);
        let apex = a + (b - a) * u + normal * RAMP_WIDTH_PX;
        let depth = 0.1 + 0.8 * ((k * 7) % RAMP_TRIANGLES) as f64 / RAMP_TRIANGLES as f64;
        let hue = k as f64 / RAMP_TRIANGLES as f64;
        let top = apex_colour(hue);
        let mut mesh = Mesh::new(material);
        // Counter-clockwise on the screen (negative shoelace area in y-down pixels) faces the
        // camera.
        let ccw = crate::geometry::clip::signed_area(&[a, b, apex]) < 0.0;
        let order: [(DVec2, Rgb); 3] = if ccw {
            [(a, Vec3::ZERO), (b, Vec3::ZERO), (apex, top)]
        } else {
            [(apex, top), (b, Vec3::ZERO), (a, Vec3::ZERO)]
        };
        let idx: Vec<u32> = order
            .iter()
            .map(|&(p, c)| mesh.push_colored_vertex(pixel_to_world(width, height, p, depth), c))
            .collect();
        mesh.push_polygon(&idx);
        scene.meshes.push(mesh);
    }
    scene
}

/// A saturated colour on the hue circle (`hue` in turns) with its largest channel at 1.
fn apex_colour(hue: f64) -> Rgb {
    let channel = |shift: f64| {
        let x = (hue + shift).rem_euclid(1.0) * 6.0;
        let v = (x - 3.0).abs() - 1.0;
        v.clamp(0.0, 1.0) as f32
    };
    let c = Vec3::new(channel(0.0), channel(2.0 / 3.0), channel(1.0 / 3.0));
    c / c.max_element()
}
