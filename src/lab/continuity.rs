//! Continuity (DESIGN §9): the image change per unit of sub-pixel vertex motion. Move a scene
//! by steps of `δ` pixels and measure `|Δimage| / δ`. A prefiltered image is a continuous
//! function of the vertex positions (each pixel is a filter-weighted area, Crow eq. 5), so the
//! figure stays bounded as `δ → 0` — about the edge length inside a footprint over its area.
//! A point-sampled pixel jumps by the full contrast the moment an edge crosses its centre, so
//! its figure is `contrast / δ`, unbounded as `δ → 0`: aliasing, measured.

use glam::DVec2;
use serde::Serialize;

use crate::filter::Filter;
use crate::geometry::ScreenScene;
use crate::raster::{Method, RenderError};

/// The default step, pixels.
pub const DEFAULT_DELTA: f64 = 1.0 / 64.0;
/// The default number of steps (one pixel of motion at the default step).
pub const DEFAULT_STEPS: usize = 64;
/// The default direction of motion (unit length): mostly across a nearly horizontal edge.
pub const DEFAULT_DIRECTION: DVec2 = DVec2::new(0.6, 0.8);

/// One method's continuity figure.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Continuity {
    pub spec: String,
    /// Step, pixels.
    pub delta: f64,
    pub steps: usize,
    /// Largest `max_pixels |Δimage| / δ` over the steps (`|Δ|` the largest channel change).
    pub max_per_px: f64,
    /// Mean over the steps of `mean_pixels |Δimage| / δ`.
    pub mean_per_px: f64,
}

/// `screen` with every polygon moved by `d` pixels (vertices, depth and colour planes).
pub fn translate(screen: &ScreenScene, d: DVec2) -> ScreenScene {
    let mut out = screen.clone();
    for p in &mut out.polygons {
        for v in &mut p.vertices {
            v.pos += d;
        }
        // A plane a·x + b·y + c moved by d is a·x + b·y + (c − a·dx − b·dy).
        for plane in [&mut p.depth, &mut p.color.r, &mut p.color.g, &mut p.color.b] {
            plane.c -= plane.a * d.x + plane.b * d.y;
        }
    }
    out
}

/// Renders `screen` moved by `k·δ·direction` for `k = 0…steps` and measures the change from
/// step to step.
pub fn continuity(
    method: &Method,
    screen: &ScreenScene,
    filter: Filter,
    delta: f64,
    steps: usize,
    direction: DVec2,
) -> Result<Continuity, RenderError> {
    let dir = direction.normalize_or(DVec2::X);
    let mut prev = method.render(screen, filter)?.image;
    let (mut max_all, mut mean_sum) = (0.0f64, 0.0f64);
    for k in 1..=steps {
        let moved = translate(screen, dir * (delta * k as f64));
        let img = method.render(&moved, filter)?.image;
        let (mut max, mut sum) = (0.0f64, 0.0f64);
        for (a, b) in img.pixels.iter().zip(&prev.pixels) {
            let d = f64::from((*a - *b).abs().max_element());
            max = max.max(d);
            sum += d;
        }
        max_all = max_all.max(max / delta);
        mean_sum += sum / img.pixels.len().max(1) as f64 / delta;
        prev = img;
    }
    Ok(Continuity {
        spec: method.spec(),
        delta,
        steps,
        max_per_px: max_all,
        mean_per_px: if steps == 0 {
            0.0
        } else {
            mean_sum / steps as f64
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Rgb;

    #[test]
    fn translation_moves_vertices_and_planes_together() {
        let mut s = ScreenScene::new(8, 8, Rgb::ZERO);
        s.push_flat(
            &[
                DVec2::new(1.0, 1.0),
                DVec2::new(5.0, 1.0),
                DVec2::new(1.0, 5.0),
            ],
            0.5,
            Rgb::ONE,
        );
        let mut p = s.polygons[0].clone();
        p.depth.a = 0.01;
        p.depth.b = 0.02;
        p.depth.c = 0.3;
        s.polygons[0] = p;
        let d = DVec2::new(0.25, -0.5);
        let t = translate(&s, d);
        let (a, b) = (&s.polygons[0], &t.polygons[0]);
        assert_eq!(b.vertices[1].pos, a.vertices[1].pos + d);
        let q = DVec2::new(2.0, 3.0);
        assert!((b.depth.at(q.x + d.x, q.y + d.y) - a.depth.at(q.x, q.y)).abs() < 1e-15);
    }
}
