//! A textured ground plane receding to the horizon: texture minification. Near the bottom of
//! the image a texel spans many pixels (magnified); towards the horizon a pixel's footprint
//! covers thousands of texels, stretched along the depth, so a point lookup (`nearest`,
//! `bilinear`) aliases into moiré while footprint averages (`sat`, `mip`) tend to the
//! checkerboard's mean.
//!
//! Construction: the camera stands [`EYE_HEIGHT`] above the plane `Y = 0`, pitched down so
//! that the horizon lies a quarter of the image from the top. The plane is one trapezoid from
//! [`NEAR`] to [`FAR`] world units ahead (the far edge is less than a pixel below the
//! horizon), wide enough to fill the image sideways, unlit and white, its base-colour texture
//! an [`TEXELS`]² checkerboard of 2 × 2 squares repeated every [`TILE`] world units along `X`
//! and `Z` (`u = X / TILE`, `v = −Z / TILE`). `t` walks the camera forward `1/8` world unit
//! per unit.

use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};

use crate::scene::{Camera, Lighting, Material, Mesh, MeshTexture, Scene};
use crate::texture::{Texture, Wrap};

/// Height of the eye above the plane, world units.
pub const EYE_HEIGHT: f32 = 1.0;
/// Distance of the plane's near edge, world units (below the bottom of the image).
pub const NEAR: f32 = 1.0;
/// Distance of the plane's far edge, world units.
pub const FAR: f32 = 400.0;
/// World units per repeat of the texture (two squares of the checkerboard).
pub const TILE: f32 = 2.0;
/// Texels along each side of the texture.
pub const TEXELS: u32 = 8;
/// Vertical field of view, radians.
const YFOV: f32 = 0.8;
/// Linear values of the light and dark squares.
const LIGHT: f32 = 0.8;
const DARK: f32 = 0.05;

/// The checkerboard texture: `TEXELS × TEXELS`, four squares, repeating.
pub fn checker_texture() -> Texture {
    let half = TEXELS / 2;
    let texels = (0..TEXELS * TEXELS)
        .map(|k| {
            let (i, j) = (k % TEXELS, k / TEXELS);
            let v = if (i / half + j / half).is_multiple_of(2) {
                LIGHT
            } else {
                DARK
            };
            Vec4::new(v, v, v, 1.0)
        })
        .collect();
    Texture::new(TEXELS, TEXELS, texels, [Wrap::Repeat; 2]).expect("texel count matches")
}

/// `checker-horizon`.
pub fn checker_horizon(width: u32, height: u32, t: f64) -> Scene {
    let aspect = width as f32 / height as f32;
    let ahead = -(t as f32) / 8.0;
    // Pitched down by atan(0.21): the horizon at half of the upper half-height (tan 0.4 ≈ 0.42).
    let eye = Vec3::new(0.0, EYE_HEIGHT, ahead);
    let camera = Camera::look_at(
        eye,
        eye + Vec3::new(0.0, -0.21, -1.0),
        YFOV,
        0.5,
        Some(2.0 * FAR),
    );
    // Half-widths beyond the horizontal field of view at each distance.
    let spread = 1.2 * aspect * (YFOV / 2.0).tan();
    let corners = [
        Vec3::new(-(1.0 + spread * NEAR), 0.0, ahead - NEAR),
        Vec3::new(1.0 + spread * NEAR, 0.0, ahead - NEAR),
        Vec3::new(1.0 + spread * FAR, 0.0, ahead - FAR),
        Vec3::new(-(1.0 + spread * FAR), 0.0, ahead - FAR),
    ];
    let mut mesh = Mesh::new(0);
    // Counter-clockwise seen from above (+Y): near-left, near-right, far-right, far-left.
    mesh.push_polygon_at(&corners);
    mesh.base_texture = Some(MeshTexture {
        texture: Arc::new(checker_texture()),
        uv: corners
            .iter()
            .map(|c| Vec2::new(c.x / TILE, -c.z / TILE))
            .collect(),
    });
    Scene {
        meshes: vec![mesh],
        materials: vec![Material::unlit(Vec3::ONE)],
        camera,
        lighting: Lighting::default(),
        background: Vec3::new(0.25, 0.35, 0.55),
        width,
        height,
    }
}
