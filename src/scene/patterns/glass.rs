//! `glass-stack`: transparent panes (blended materials, [`AlphaMode::Blend`]) that overlap,
//! intersect and tie, over an opaque bar: what back-to-front blending, weighted blended
//! transparency and exact layering disagree on.
//!
//! In pixel terms (sizes scale with the image; `u = x / W`): a dark opaque bar at the back;
//! a red pane tilted in depth (`z = 0.3 + 0.3 u`) and a green one tilted the other way
//! (`z = 0.6 − 0.3 u`), which cross along `x = W/2`; a blue triangle at `z = 0.4`, which
//! crosses both (the red pane at `u = ⅓`, the green at `u = ⅔`); a yellow square in front of
//! everything; and two coplanar panes, cyan and magenta, overlapping at one depth (their
//! order is the tie policy's). Every pane is turned by a few degrees so that no edge is
//! axis-aligned; `t` moves the yellow square right by `t/8` px.

use glam::{DVec2, Vec3};

use super::{flat_scene, push_pixel_polygon, rotate_about};
use crate::scene::{Alpha, AlphaMode, Material, Mesh, Rgb, Scene};

/// Adds a mesh of a blended unlit material of `color` and opacity `alpha` (1: opaque).
fn add_pane_mesh(scene: &mut Scene, color: Rgb, alpha: f32) -> usize {
    let mode = if alpha < 1.0 {
        AlphaMode::Blend
    } else {
        AlphaMode::Opaque
    };
    scene.materials.push(Material {
        alpha: Alpha {
            factor: alpha,
            mode,
        },
        ..Material::unlit(color)
    });
    scene.meshes.push(Mesh::new(scene.materials.len() - 1));
    scene.meshes.len() - 1
}

/// `glass-stack`.
pub fn glass_stack(width: u32, height: u32, t: f64) -> Scene {
    let (w, h) = (f64::from(width), f64::from(height));
    let mut scene = flat_scene(width, height, Vec3::new(0.9, 0.9, 0.85));
    let at = |u: f64, v: f64| DVec2::new(u * w, v * h);
    let turned = |corners: &[(f64, f64)], angle: f64| -> Vec<DVec2> {
        let pts: Vec<DVec2> = corners.iter().map(|&(u, v)| at(u, v)).collect();
        let centre = pts.iter().copied().sum::<DVec2>() / pts.len() as f64;
        pts.iter()
            .map(|&p| rotate_about(p, centre, angle))
            .collect()
    };
    let rect = |u0: f64, v0: f64, u1: f64, v1: f64| [(u0, v0), (u1, v0), (u1, v1), (u0, v1)];

    let bar = add_pane_mesh(&mut scene, Vec3::new(0.05, 0.05, 0.1), 1.0);
    push_pixel_polygon(
        &mut scene,
        bar,
        &turned(&rect(0.42, -0.1, 0.56, 1.1), 0.05),
        |_| 0.9,
    );

    let red = add_pane_mesh(&mut scene, Vec3::new(0.9, 0.1, 0.1), 0.5);
    push_pixel_polygon(
        &mut scene,
        red,
        &turned(&rect(0.08, 0.12, 0.72, 0.58), 0.07),
        |p| 0.3 + 0.3 * p.x / w,
    );
    let green = add_pane_mesh(&mut scene, Vec3::new(0.1, 0.8, 0.2), 0.4);
    push_pixel_polygon(
        &mut scene,
        green,
        &turned(&rect(0.28, 0.3, 0.92, 0.82), -0.06),
        |p| 0.6 - 0.3 * p.x / w,
    );
    let blue = add_pane_mesh(&mut scene, Vec3::new(0.1, 0.2, 0.9), 0.6);
    push_pixel_polygon(
        &mut scene,
        blue,
        &turned(&[(0.15, 0.9), (0.5, 0.05), (0.85, 0.9)], 0.04),
        |_| 0.4,
    );
    let yellow = add_pane_mesh(&mut scene, Vec3::new(0.95, 0.85, 0.1), 0.3);
    let shift = t / 8.0 / w;
    push_pixel_polygon(
        &mut scene,
        yellow,
        &turned(&rect(0.6 + shift, 0.08, 0.8 + shift, 0.28), 0.3),
        |_| 0.1,
    );
    let cyan = add_pane_mesh(&mut scene, Vec3::new(0.1, 0.8, 0.9), 0.5);
    push_pixel_polygon(
        &mut scene,
        cyan,
        &turned(&rect(0.05, 0.62, 0.3, 0.95), 0.1),
        |_| 0.2,
    );
    let magenta = add_pane_mesh(&mut scene, Vec3::new(0.85, 0.1, 0.8), 0.5);
    push_pixel_polygon(
        &mut scene,
        magenta,
        &turned(&rect(0.18, 0.7, 0.42, 0.97), -0.12),
        |_| 0.2,
    );
    scene
}
