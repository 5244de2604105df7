//! Stress scenes, where a method's bounded memory meets more than it can hold: the records'
//! `K` nearest fragments, a tiler's per-pixel cost, the reference's exact layering.

use std::f64::consts::TAU;

use glam::{DVec2, Vec3};

use super::{add_flat_mesh, flat_scene, push_pixel_polygon, unit_hash};
use crate::scene::Scene;

/// Triangles of `deep-overlap` unless its size parameter says otherwise
/// (`deep-overlap:N`).
pub const DEEP_OVERLAP_LAYERS: u32 = 64;
/// Largest depth `deep-overlap:N` accepts.
pub const DEEP_OVERLAP_MAX: u32 = 1_000_000;
/// How far each vertex of a `deep-overlap` triangle is jittered, pixels (each coordinate
/// uniform in `±` this).
pub const DEEP_OVERLAP_JITTER_PX: f64 = 2.0;

/// `deep-overlap` with [`DEEP_OVERLAP_LAYERS`] triangles.
pub fn deep_overlap(width: u32, height: u32, t: f64) -> Scene {
    deep_overlap_with(width, height, t, DEEP_OVERLAP_LAYERS)
}

/// `deep-overlap:N`: `n` large flat triangles stacked over the same pixels, each its own
/// unlit mesh over black. Triangle `k` has the corners `(0.08, 0.1)`, `(0.94, 0.28)`,
/// `(0.3, 0.93)` of the image, each coordinate jittered by up to
/// [`DEEP_OVERLAP_JITTER_PX`], a colour of channels uniform in `[0.02, 0.98]` and a depth of
/// its own: its rank `π(k)` in a fixed pseudo-random permutation, moved by up to two ranks as
/// `t` goes, `z = 0.05 + 0.9 (π(k) + 2.5 + 2 sin(0.7 t + 2π u_k)) / (n + 5)`, so that the stack
/// shuffles its depth order over `t` (neighbours in depth pass each other) while the depths
/// stay distinct. Every edge of the stack lies within a few pixels of the others, so pixels
/// along the edges are `n` deep in edges and those inside `n` deep in surfaces.
pub fn deep_overlap_with(width: u32, height: u32, t: f64, n: u32) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let n = n as usize;
    let (w, h) = (f64::from(width), f64::from(height));
    let corners = [(0.08, 0.1), (0.94, 0.28), (0.3, 0.93)];
    // Fisher–Yates with the hash as its generator: depth ranks.
    let mut rank: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (unit_hash(0xDEE9_0000_0000 + i as u64) * (i + 1) as f64) as usize;
        rank.swap(i, j.min(i));
    }
    for (k, &rk) in rank.iter().enumerate() {
        let r = |m: u64| unit_hash(0xDEE9_0001_0000_0000 + ((k as u64) << 4) + m);
        let jitter = |m: u64| DEEP_OVERLAP_JITTER_PX * (2.0 * r(m) - 1.0);
        let points: Vec<DVec2> = corners
            .iter()
            .enumerate()
            .map(|(i, &(u, v))| {
                let i = 2 * i as u64;
                DVec2::new(u * w + jitter(i), v * h + jitter(i + 1))
            })
            .collect();
        let channel = |m: u64| (0.02 + 0.96 * r(m)) as f32;
        let color = Vec3::new(channel(8), channel(9), channel(10));
        let wobble = 2.0 * (0.7 * t + TAU * r(11)).sin();
        let z = 0.05 + 0.9 * (rk as f64 + 2.5 + wobble) / (n + 5) as f64;
        let mesh = add_flat_mesh(&mut scene, color);
        push_pixel_polygon(&mut scene, mesh, &points, |_| z);
    }
    scene
}
