//! Crow's test pattern (Fig. 3, text beside Figs. 3–4): "almost parallel sections of
//! parabolas" whose curvatures "decrease linearly from a maximum on the left to zero on the
//! right", with "the distance between any two adjacent parabolas" decreasing linearly from
//! left to right, so jaggies repeat from curve to curve into moiré ellipses and the right side
//! is finer than a pixel.
//!
//! Construction, in pixel coordinates of a `W × H` image (y down, `y_c = H/2`):
//! - arc `k` is the sideways parabola `x = x_k + c_k (y − y_c)²` over the full height
//!   `0 ≤ y ≤ H`, its vertex at `(x_k, y_c)` and its curvature there `2 c_k`;
//! - vertices start at `x_0 = 0` and the gap after arc `k` is
//!   `s(x_k) = s0 + (s1 − s0) x_k / W` with `s0 = max(W/64, 2)` px and `s1 = 0.2` px
//!   ([`linear_spacing`]); arcs with `x_k ≤ W` are kept;
//! - `c_k = c_max (1 − x_k / W)`, `c_max = (W/4) / (H/2)²`: the leftmost arc bulges `W/4` at
//!   the top and bottom rows, the rightmost is straight. Adjacent arcs are `s(x_k) (1 − v²/4)`
//!   apart at height `v = (y − y_c)/(H/2)`, so they never cross, and the band period falls
//!   to `2 s1 = 0.4` px at the right edge;
//! - the band between arcs `2j` and `2j + 1` is white on black, cut at `n` equally spaced
//!   heights into trapezoids (two horizontal sides, hence convex). The horizontal distance
//!   between a parabola and its chord over `Δy` is at most `c Δy² / 4`, so with `Δy = H/n` the
//!   chord error is at most `c_max H² / (4 n²) = (W/4) / n²`; `n = ⌊√((W/4) / 0.01)⌋ + 1`
//!   keeps it below [`CHORD_ERROR_PX`] (the perpendicular error is smaller still).
//!
//! The pattern is still: `t` is ignored.

use glam::{DVec2, Vec3};

use super::{CHORD_ERROR_PX, add_flat_mesh, flat_scene, linear_spacing, push_pixel_polygon};
use crate::scene::Scene;

/// Band spacing at the right edge, pixels.
const RIGHT_SPACING_PX: f64 = 0.2;

/// One parabolic arc of the pattern: `x = x0 + c · (y − yc)²` in pixel coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arc {
    /// Pixel x of the vertex (at mid-height).
    pub x0: f64,
    /// Half the curvature at the vertex, 1/px.
    pub c: f64,
    /// Pixel y of the vertex.
    pub yc: f64,
}

impl Arc {
    /// Pixel x of the arc at pixel row `y`.
    pub fn x_at(&self, y: f64) -> f64 {
        self.x0 + self.c * (y - self.yc).powi(2)
    }
}

/// The arcs of the pattern for a `width × height` image, left to right.
pub fn arcs(width: u32, height: u32) -> Vec<Arc> {
    let w = f64::from(width);
    let half_h = f64::from(height) / 2.0;
    let c_max = (w / 4.0) / (half_h * half_h).max(1.0);
    let left_spacing = (w / 64.0).max(2.0);
    linear_spacing(w, left_spacing, RIGHT_SPACING_PX)
        .into_iter()
        .map(|x0| Arc {
            x0,
            c: c_max * (1.0 - x0 / w),
            yc: half_h,
        })
        .collect()
}

/// Number of chords per arc: keeps the chord error strictly below [`CHORD_ERROR_PX`].
pub fn segments_per_arc(width: u32) -> usize {
    (f64::from(width) / 4.0 / CHORD_ERROR_PX).sqrt().floor() as usize + 1
}

/// Builds the pattern (see the module doc).
pub fn build(width: u32, height: u32, _t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let mesh = add_flat_mesh(&mut scene, Vec3::ONE);
    let n = segments_per_arc(width);
    let h = f64::from(height);
    let rows: Vec<f64> = (0..=n).map(|i| h * i as f64 / n as f64).collect();
    for band in arcs(width, height).chunks_exact(2) {
        let (a, b) = (band[0], band[1]);
        for r in rows.windows(2) {
            let quad = [
                DVec2::new(a.x_at(r[0]), r[0]),
                DVec2::new(b.x_at(r[0]), r[0]),
                DVec2::new(b.x_at(r[1]), r[1]),
                DVec2::new(a.x_at(r[1]), r[1]),
            ];
            push_pixel_polygon(&mut scene, mesh, &quad, |_| 0.5);
        }
    }
    scene
}
