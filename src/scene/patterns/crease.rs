//! A lit surface with creases: Crow's second source of abrupt intensity changes, "creases,
//! corners, or other sharp changes in the direction of a surface", which the data structure
//! shows by not sharing vertices across them, while "a curved surface approximated by
//! polygons can be made to look smooth" where vertices and their normals are shared
//! (section on selective filtering). The tagging stage (DESIGN §6) must find exactly the
//! creases and the sheet's border.
//!
//! A square sheet `0.8 min(W, H)` on a side, turned by 2 rad (so that its creases face the
//! default light and do not run along pixel rows or columns), seen by the pixel orthographic
//! camera: across the sheet (coordinate `u`) it is four arches `Z = A sin(π w / P)`,
//! `w = u mod P`, `P = side/4`, `A = P/4`; along it (`v`) it is straight. Each arch is 8
//! columns × 8 rows of quads with shared vertices and the arch's exact normals; neighbouring
//! arches meet in a crease where each has its own vertices, with normals 76° apart. Every
//! quad is a parallelogram (its height depends on `u` only), hence planar.

use std::f64::consts::PI;

use glam::{DVec2, DVec3, Vec3};

use crate::scene::{Camera, Lighting, Material, Mesh, Scene};

/// Arches across the sheet; creases lie between them.
pub const ARCHES: u32 = 4;
/// Columns of quads per arch.
pub const COLUMNS: u32 = 8;
/// Rows of quads along the sheet.
pub const ROWS: u32 = 8;
/// The sheet's turn, radians.
const ANGLE: f64 = 2.0;

/// `crease-mesh` (see the module doc).
pub fn build(width: u32, height: u32, _t: f64) -> Scene {
    let side = 0.8 * f64::from(width.min(height));
    let period = side / f64::from(ARCHES);
    let amplitude = period / 4.0;
    let across = DVec2::from_angle(ANGLE);
    let (u_dir, v_dir) = (across.extend(0.0), across.perp().extend(0.0));
    let mut mesh = Mesh::new(0);
    let mut normals = Vec::new();
    for arch in 0..ARCHES {
        let first = mesh.positions.len() as u32;
        for j in 0..=ROWS {
            let v = side * (f64::from(j) / f64::from(ROWS) - 0.5);
            for i in 0..=COLUMNS {
                // Crease vertices of neighbouring arches get bit-identical positions: `u` from
                // the global column, the height from the nearer end of the arch.
                let f = f64::from(i) / f64::from(COLUMNS);
                let column = f64::from(arch * COLUMNS + i) / f64::from(ARCHES * COLUMNS);
                let u = side * (column - 0.5);
                let z = amplitude * (PI * f.min(1.0 - f)).sin();
                let slope = amplitude * PI / period * (PI * f).cos();
                let p = u_dir * u + v_dir * v + DVec3::Z * z;
                mesh.push_vertex(p.as_vec3());
                normals.push((DVec3::Z - u_dir * slope).normalize().as_vec3());
            }
        }
        let index = |i: u32, j: u32| first + j * (COLUMNS + 1) + i;
        for j in 0..ROWS {
            for i in 0..COLUMNS {
                // (u, v, Z) is right-handed: counter-clockwise from the camera above.
                mesh.push_polygon(&[
                    index(i, j),
                    index(i + 1, j),
                    index(i + 1, j + 1),
                    index(i, j + 1),
                ]);
            }
        }
    }
    mesh.normals = Some(normals);
    Scene {
        meshes: vec![mesh],
        materials: vec![Material {
            base_color: Vec3::new(0.75, 0.75, 0.8),
            lit: true,
            double_sided: false,
            emissive: Vec3::ZERO,
            alpha: crate::scene::Alpha::OPAQUE,
        }],
        camera: Camera::pixel_orthographic(width, height),
        lighting: Lighting::default(),
        background: Vec3::new(0.02, 0.03, 0.06),
        width,
        height,
    }
}
