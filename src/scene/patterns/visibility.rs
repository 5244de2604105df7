//! Hidden-surface cases where a method's visibility, not its filtering, decides the picture.
//! Crow's section on hidden surfaces: depth-buffer algorithms "render surfaces in any order",
//! so "when a surface appears behind a previously rendered edge, the intensity of the edge
//! and the extent of its contribution to the sample must be recorded"; "if surfaces are
//! rendered in strictly back-to-front order … an acceptable edge can be obtained", which no
//! order gives for surfaces that pierce each other or overlap cyclically; and records of all
//! filtered samples cost memory, so a store of `K` fragments per pixel meets more than `K`
//! layers (DESIGN §7). And where two surfaces are equally near — coplanar decals — only the
//! tie policy decides, which every method must apply alike (DESIGN §1).

use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, TAU};

use glam::{DVec2, Vec3};

use super::{add_flat_mesh, flat_scene, push_pixel_polygon, unit_hash};
use crate::geometry::clip::rect;
use crate::scene::{Rgb, Scene};

/// A pixel point at fractions `(u, v)` of the image.
fn at(width: u32, height: u32, u: f64, v: f64) -> DVec2 {
    DVec2::new(u * f64::from(width), v * f64::from(height))
}

/// `behind-edge`: a light grey quadrilateral at depth 0.25 whose right edge runs slanted from
/// `(0.6 W, 0.1 H)` to `(0.45 W, 0.9 H)`, drawn FIRST, then a red rectangle
/// `[0.35 W, 0.85 W] × [0.3 H, 0.7 H]` at depth 0.75, partly behind that edge.
pub fn behind_edge(width: u32, height: u32, _t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let p = |u, v| at(width, height, u, v);
    let near = add_flat_mesh(&mut scene, Vec3::splat(0.9));
    let quad = [p(0.1, 0.1), p(0.6, 0.1), p(0.45, 0.9), p(0.1, 0.9)];
    push_pixel_polygon(&mut scene, near, &quad, |_| 0.25);
    let far = add_flat_mesh(&mut scene, Vec3::new(0.9, 0.15, 0.1));
    let (a, b) = (p(0.35, 0.3), p(0.85, 0.7));
    push_pixel_polygon(&mut scene, far, &rect(a.x, a.y, b.x, b.y), |_| 0.75);
    scene
}

/// `interpenetrating`: an orange triangle with depth `0.3 + 0.4 x/W` and a blue one with depth
/// `0.7 − 0.2 x/W − 0.3 y/H`; they pierce each other along `0.6 x/W + 0.3 y/H = 0.4`, a line
/// about 27° from the vertical through their overlap.
pub fn interpenetrating(width: u32, height: u32, _t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let (w, h) = (f64::from(width), f64::from(height));
    let p = |u, v| at(width, height, u, v);
    let a = add_flat_mesh(&mut scene, Vec3::new(0.9, 0.4, 0.1));
    let tri_a = [p(0.1, 0.15), p(0.9, 0.3), p(0.2, 0.9)];
    push_pixel_polygon(&mut scene, a, &tri_a, |q| 0.3 + 0.4 * q.x / w);
    let b = add_flat_mesh(&mut scene, Vec3::new(0.1, 0.3, 0.9));
    let tri_b = [p(0.85, 0.1), p(0.75, 0.92), p(0.08, 0.6)];
    push_pixel_polygon(&mut scene, b, &tri_b, |q| {
        0.7 - 0.2 * q.x / w - 0.3 * q.y / h
    });
    scene
}

/// Number of layers of the deep stack.
pub const STACK_LAYERS: usize = 12;

/// A colour on a smooth hue circle, `hue` in turns.
fn hue(hue: f64) -> Rgb {
    let c = |offset: f64| (0.5 + 0.5 * (TAU * (hue + offset)).cos()) as f32;
    Vec3::new(c(0.0), c(1.0 / 3.0), c(2.0 / 3.0))
}

/// `deep-stack`: 12 rectangles `0.9 min(W, H)` long and half as wide, one long side of each
/// through the point `c = (W/2 + 0.13, H/2 + 0.29)` at angles spread over 150°, so 12 edges
/// cross the pixel holding `c` and all 12 rectangles overlap in a 30° wedge from `c`. Each has its own colour and depth `0.2 + 0.05 · (5 k mod 12)`: the scene order
/// is neither front to back nor back to front.
pub fn deep_stack(width: u32, height: u32, _t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let centre = DVec2::new(
        f64::from(width) / 2.0 + 0.13,
        f64::from(height) / 2.0 + 0.29,
    );
    let half = 0.45 * f64::from(width.min(height));
    let spread = 150f64.to_radians();
    for k in 0..STACK_LAYERS {
        let mesh = add_flat_mesh(&mut scene, hue(k as f64 / STACK_LAYERS as f64));
        let along = DVec2::from_angle(0.3 + spread * k as f64 / (STACK_LAYERS - 1) as f64);
        let across = along.perp() * half;
        let (a, b) = (centre - along * half, centre + along * half);
        let z = 0.2 + 0.05 * ((5 * k) % STACK_LAYERS) as f64;
        push_pixel_polygon(&mut scene, mesh, &[a, b, b + across, a + across], |_| z);
    }
    scene
}

/// `cyclic-overlap`: three white-ish sticks along the sides of an equilateral triangle of
/// circumradius `0.38 min(W, H)` (each `max(0.08 ρ, 1.5)` px wide, running on past both
/// corners by twice its width). Stick `i` runs from corner `i` (depth 0.7) to corner `i + 1`
/// (depth 0.3), so at every corner the stick arriving lies over the stick leaving:
/// 0 over 1, 1 over 2, 2 over 0.
pub fn cyclic_overlap(width: u32, height: u32, _t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let centre = DVec2::new(f64::from(width), f64::from(height)) / 2.0;
    let rho = 0.38 * f64::from(width.min(height));
    let stick_width = (0.08 * rho).max(1.5);
    let corners: [DVec2; 3] = std::array::from_fn(|i| {
        centre + DVec2::from_angle(-FRAC_PI_2 + TAU * i as f64 / 3.0) * rho
    });
    let colours = [
        Vec3::new(0.9, 0.85, 0.7),
        Vec3::new(0.7, 0.9, 0.85),
        Vec3::new(0.85, 0.7, 0.9),
    ];
    for i in 0..3 {
        let mesh = add_flat_mesh(&mut scene, colours[i]);
        let (from, to) = (corners[i], corners[(i + 1) % 3]);
        let length = from.distance(to);
        let dir = (to - from) / length;
        let (a, b) = (from - dir * 2.0 * stick_width, to + dir * 2.0 * stick_width);
        let side = dir.perp() * (stick_width / 2.0);
        let stick = [a - side, b - side, b + side, a + side];
        push_pixel_polygon(&mut scene, mesh, &stick, |p| {
            0.7 - 0.4 * (p - from).dot(dir) / length
        });
    }
    scene
}

/// Pairs of coplanar triangles in `coplanar-decals`, as [`DECAL_COLUMNS`] × rows.
pub const DECAL_PAIRS: usize = 40;
/// Columns of the grid of pairs in `coplanar-decals`.
pub const DECAL_COLUMNS: usize = 8;

/// `coplanar-decals`: [`DECAL_PAIRS`] pairs of triangles in a grid of [`DECAL_COLUMNS`] × 5
/// cells, the two triangles of a pair in different colours, overlapping over most of their
/// area (a six-pointed star turned by a hashed angle, the second triangle a little smaller
/// and off centre) at one depth: decals, or z-fighting, where the tie policy alone decides
/// which one shows. Pair `p` lies at depth `(8 + 7p mod 48)/64`, a dyadic value that the
/// projection and the depth-plane fit carry exactly, so the two depths are equal at every
/// sample, not merely close (still).
pub fn coplanar_decals(width: u32, height: u32, _t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let rows = DECAL_PAIRS / DECAL_COLUMNS;
    let cell = DVec2::new(
        f64::from(width) / DECAL_COLUMNS as f64,
        f64::from(height) / rows as f64,
    );
    let rho = 0.45 * cell.x.min(cell.y);
    let triangle = |centre: DVec2, radius: f64, angle: f64| -> [DVec2; 3] {
        std::array::from_fn(|k| centre + DVec2::from_angle(angle + TAU * k as f64 / 3.0) * radius)
    };
    for p in 0..DECAL_PAIRS {
        let h = |n: u64| unit_hash(0xDEC0_0000 + 4 * p as u64 + n);
        let centre = DVec2::new(
            (p % DECAL_COLUMNS) as f64 + 0.5,
            (p / DECAL_COLUMNS) as f64 + 0.5,
        ) * cell;
        let angle = TAU * h(0);
        let offset = DVec2::new(h(1) - 0.5, h(2) - 0.5) * 0.3 * rho;
        let z = (8 + (7 * p) % 48) as f64 / 64.0;
        let first = add_flat_mesh(&mut scene, hue(p as f64 / DECAL_PAIRS as f64));
        push_pixel_polygon(&mut scene, first, &triangle(centre, rho, angle), |_| z);
        let second = add_flat_mesh(&mut scene, hue(p as f64 / DECAL_PAIRS as f64 + 0.5));
        let turned = angle + FRAC_PI_3 + 0.2 * (h(3) - 0.5);
        push_pixel_polygon(
            &mut scene,
            second,
            &triangle(centre + offset, 0.8 * rho, turned),
            |_| z,
        );
    }
    scene
}
