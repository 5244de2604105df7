//! Single long edges that a point sampler renders badly: Crow's "particularly difficult
//! object, a slender, nearly horizontal triangle" (Fig. 15), which a conventional tiler breaks
//! into dashes and which flickers as it moves, and a horizontal top edge rising by sixteenths
//! of a pixel, which a tiler that "ignores" edges shorter than a scan line cannot follow
//! (the text beside Fig. 12).

use glam::{DVec2, Vec3};

use super::{add_flat_mesh, flat_scene, push_pixel_polygon, rotate_about};
use crate::geometry::clip::rect;
use crate::scene::Scene;

/// Height of the slender triangle at its base end, pixels.
pub const SLENDER_BASE_PX: f64 = 0.75;
/// Its length as a fraction of the image width.
const SLENDER_LENGTH: f64 = 0.8;
/// Its angle to the horizontal at `t = 0`, radians (rising to the right on the screen).
const SLENDER_ANGLE: f64 = 0.06;
/// Its drift per unit of `t`, pixels.
const SLENDER_DRIFT: DVec2 = DVec2::new(0.1, 0.04);
/// How far its apex turns per unit of `t`, pixels.
const SLENDER_APEX_TURN_PX: f64 = 0.1;

/// Rise of the horizontal edge per unit of `t`, pixels.
pub const EDGE_RISE_PX: f64 = 1.0 / 16.0;

/// `slender-triangle`: base end (two vertices `SLENDER_BASE_PX` apart) at the left, apex
/// `0.8 W` away at the right, centred; `t` translates it by `(0.1, 0.04)` px and turns it
/// (counter-clockwise on the screen) so that the apex moves `0.1` px per unit.
pub fn slender_triangle(width: u32, height: u32, t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let mesh = add_flat_mesh(&mut scene, Vec3::ONE);
    let length = SLENDER_LENGTH * f64::from(width);
    let centre = DVec2::new(f64::from(width), f64::from(height)) / 2.0 + SLENDER_DRIFT * t;
    // Screen y grows down, so a negative angle rises to the right.
    let angle = -SLENDER_ANGLE - t * SLENDER_APEX_TURN_PX / (length / 2.0);
    let local = [
        DVec2::new(-length / 2.0, -SLENDER_BASE_PX / 2.0),
        DVec2::new(length / 2.0, 0.0),
        DVec2::new(-length / 2.0, SLENDER_BASE_PX / 2.0),
    ];
    let tri = local.map(|p| rotate_about(centre + p, centre, angle));
    push_pixel_polygon(&mut scene, mesh, &tri, |_| 0.5);
    scene
}

/// `horizontal-edge`: a rectangle over the middle half of the width, from its top edge at
/// `y = ⌊H/2⌋ − t/16` down past the bottom of the image. The top is held within `[−H, H]`
/// (beyond that it is out of sight), so the rectangle never degenerates.
pub fn horizontal_edge(width: u32, height: u32, t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let mesh = add_flat_mesh(&mut scene, Vec3::ONE);
    let (w, h) = (f64::from(width), f64::from(height));
    let top = ((h / 2.0).floor() - EDGE_RISE_PX * t).clamp(-h, h);
    push_pixel_polygon(
        &mut scene,
        mesh,
        &rect(w / 4.0, top, 0.75 * w, h + 1.0),
        |_| 0.5,
    );
    scene
}
