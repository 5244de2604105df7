//! A cube with rounded edges, lit and seen in perspective from near and from far: Crow's
//! small-polygon case (Fig. 13 and the text before it). Near, its rounding is a smooth,
//! Gouraud-shaded band of polygons whose shared edges need no filtering; far, every rounding
//! polygon is much smaller than a pixel, so only their weighted areas matter.
//!
//! Construction: the surface is the set of points at distance `r` from the inner cube
//! `[−b, b]³`, `b = a − r` (half-size `a = 1`, rounding radius `r = 0.25`). Along each axis
//! the knots are `±(b + r tan φ_j)`, `φ_j = j · 90°/4`, `j = 0, 1, 2` (`φ_2 = 45°` gives
//! `±a`). Every face of the outer cube `[−a, a]³` is cut at these knots into a 5 × 5 grid;
//! a grid point `P` maps to `q + r n` with `q` the point of the inner cube nearest `P` and
//! `n = (P − q)/|P − q|` its normal. The middle cell is the flat face; the cells beside it are
//! cylinder strips, two per face and four per cube edge, planar rectangles; the corner cells
//! lie on spheres and are split into two triangles each (four points on a sphere are seldom
//! coplanar). Grid points are shared between faces by their knot indices, so the mesh is
//! closed, every edge has two polygons, and normals are shared along the whole smooth
//! surface: the only edges to filter are silhouettes.

use std::collections::HashMap;
use std::f64::consts::FRAC_PI_2;

use glam::{DVec3, Vec3};

use crate::scene::{Camera, Lighting, Material, Mesh, Scene};

/// Half the cube's edge length, world units.
pub const HALF_SIZE: f64 = 1.0;
/// Radius of the rounding, world units.
pub const ROUND_RADIUS: f64 = 0.25;
/// Polygons across each rounded edge (half on each of the two faces).
pub const STRIPS_PER_EDGE: usize = 4;
/// Vertical field of view, radians.
const YFOV: f64 = 0.6;
/// Turn of the cube about the vertical per unit of `t`, radians.
const TURN_PER_T: f64 = 0.01;
/// The far view's scale, pixels per world unit: the cube is about 8 px across and each
/// rounding strip about 0.28 px wide.
pub const FAR_PX_PER_UNIT: f64 = 2.86;
/// The near view's scale as a fraction of the image height per world unit.
const NEAR_HEIGHT_PER_UNIT: f64 = 0.22;

/// `rounded-cube`: the cube filling about 60% of the image height.
pub fn near(width: u32, height: u32, t: f64) -> Scene {
    let px_per_unit = NEAR_HEIGHT_PER_UNIT * f64::from(height);
    scene(width, height, t, px_per_unit)
}

/// `rounded-cube-far`: the same cube at [`FAR_PX_PER_UNIT`], whatever the image size.
pub fn far(width: u32, height: u32, t: f64) -> Scene {
    scene(width, height, t, FAR_PX_PER_UNIT)
}

/// The cube seen from the distance that shows `px_per_unit` pixels per world unit at its
/// centre (at least 4 units away).
fn scene(width: u32, height: u32, t: f64, px_per_unit: f64) -> Scene {
    let distance = (f64::from(height) / (2.0 * px_per_unit * (YFOV / 2.0).tan())).max(4.0);
    let (sin, cos) = (TURN_PER_T * t).sin_cos();
    let dir = DVec3::new(1.0, 0.75, 1.35).normalize();
    let dir = DVec3::new(dir.x * cos + dir.z * sin, dir.y, dir.z * cos - dir.x * sin);
    let reach = 3f64.sqrt() * HALF_SIZE;
    let camera = Camera::look_at(
        (dir * distance).as_vec3(),
        Vec3::ZERO,
        YFOV as f32,
        ((distance - reach) / 2.0) as f32,
        Some((2.0 * (distance + reach)) as f32),
    );
    Scene {
        meshes: vec![rounded_cube_mesh()],
        materials: vec![Material {
            base_color: Vec3::new(0.8, 0.45, 0.2),
            lit: true,
            double_sided: false,
            emissive: Vec3::ZERO,
            alpha: crate::scene::Alpha::OPAQUE,
        }],
        camera,
        lighting: Lighting::default(),
        background: Vec3::new(0.02, 0.02, 0.05),
        width,
        height,
    }
}

/// The rounded cube of the module doc, centred at the origin, with per-vertex normals.
fn rounded_cube_mesh() -> Mesh {
    let (a, r) = (HALF_SIZE, ROUND_RADIUS);
    let b = a - r;
    let half = STRIPS_PER_EDGE / 2;
    let side: Vec<f64> = (0..=half)
        .map(|j| b + r * (FRAC_PI_2 * j as f64 / STRIPS_PER_EDGE as f64).tan())
        .collect();
    let knots: Vec<f64> = side
        .iter()
        .rev()
        .map(|k| -k)
        .chain(side.iter().copied())
        .collect();
    let last = knots.len() - 1;

    let mut mesh = Mesh::new(0);
    let mut normals = Vec::new();
    let mut ids: HashMap<[usize; 3], u32> = HashMap::new();
    let mut vertex = |mesh: &mut Mesh, key: [usize; 3]| -> u32 {
        *ids.entry(key).or_insert_with(|| {
            let p = DVec3::new(knots[key[0]], knots[key[1]], knots[key[2]]);
            let q = p.clamp(DVec3::splat(-b), DVec3::splat(b));
            let n = (p - q).normalize();
            normals.push(n.as_vec3());
            mesh.push_vertex((q + n * r).as_vec3())
        })
    };
    for axis in 0..3 {
        for positive in [false, true] {
            // (u, v, outward normal) right-handed, so (i, j) → (i+1, j) → (i+1, j+1) is
            // counter-clockwise seen from outside.
            let (u, v) = if positive {
                ((axis + 1) % 3, (axis + 2) % 3)
            } else {
                ((axis + 2) % 3, (axis + 1) % 3)
            };
            let fixed = if positive { last } else { 0 };
            for i in 0..last {
                for j in 0..last {
                    let mut corner = |di: usize, dj: usize| {
                        let mut key = [0; 3];
                        key[axis] = fixed;
                        key[u] = i + di;
                        key[v] = j + dj;
                        vertex(&mut mesh, key)
                    };
                    let quad = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                    if i == half || j == half {
                        mesh.push_polygon(&quad);
                    } else {
                        mesh.push_polygon(&[quad[0], quad[1], quad[2]]);
                        mesh.push_polygon(&[quad[0], quad[2], quad[3]]);
                    }
                }
            }
        }
    }
    mesh.normals = Some(normals);
    mesh
}
