//! Radial test charts: a Siemens star, whose wedges narrow without limit towards the centre so
//! that every method must fail somewhere and the radius where it fails measures its
//! resolution, and a zone plate, whose ring frequency grows linearly with the radius so that
//! aliasing shows as false rings (the "moiré" of Crow's Fig. 4, in its classic form).

use std::f64::consts::{PI, TAU};

use glam::{DVec2, Vec3};

use super::{CHORD_ERROR_PX, add_flat_mesh, flat_scene, push_pixel_polygon};
use crate::scene::Scene;

/// Number of white wedges of the star (as many black ones between them).
pub const STAR_WEDGES: usize = 36;
/// How far the star's rim turns per unit of `t`, pixels.
const STAR_RIM_TURN_PX: f64 = 1.0 / 8.0;

/// `siemens-star`: 36 white triangles from the image centre to a rim of radius
/// `0.45 min(W, H)`, each `2π/72` wide, with black gaps as wide between them; `t` turns the
/// star so that its rim moves `t/8` px.
pub fn siemens_star(width: u32, height: u32, t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let mesh = add_flat_mesh(&mut scene, Vec3::ONE);
    let centre = DVec2::new(f64::from(width), f64::from(height)) / 2.0;
    let radius = 0.45 * f64::from(width.min(height));
    let turn = t * STAR_RIM_TURN_PX / radius;
    let sector = TAU / (2 * STAR_WEDGES) as f64;
    for k in 0..STAR_WEDGES {
        let a = turn + 2.0 * sector * k as f64;
        let tri = [
            centre,
            centre + DVec2::from_angle(a) * radius,
            centre + DVec2::from_angle(a + sector) * radius,
        ];
        push_pixel_polygon(&mut scene, mesh, &tri, |_| 0.5);
    }
    scene
}

/// Period of the zone plate's rings (one white and one black) at its rim, pixels.
pub const ZONE_RIM_PERIOD_PX: f64 = 1.0;

/// The zone plate's ring boundaries `r_k = r1 √k`, `k = 1 … K`, pixels. The outermost is
/// within `min(W, H)/2`; `r1² = (min(W, H)/2) · ZONE_RIM_PERIOD_PX`, so the local period
/// `r_{k+2} − r_k ≈ r1²/r` falls to 1 px at the rim, past Nyquist over its outer half.
pub fn zone_radii(width: u32, height: u32) -> Vec<f64> {
    let rim = f64::from(width.min(height)) / 2.0;
    let r1_squared = rim * ZONE_RIM_PERIOD_PX;
    let count = (rim / ZONE_RIM_PERIOD_PX).floor() as u32;
    (1..=count)
        .map(|k| (r1_squared * f64::from(k)).sqrt())
        .collect()
}

/// Number of chords per circle of the zone plate: the sagitta `r (1 − cos(π/n))` of the
/// outermost circle (hence of every circle) stays strictly below [`CHORD_ERROR_PX`].
pub fn zone_segments(outer_radius: f64) -> usize {
    if outer_radius <= CHORD_ERROR_PX {
        return 8;
    }
    let n = PI / (1.0 - CHORD_ERROR_PX / outer_radius).acos();
    (n.floor() as usize + 1).max(8)
}

/// `zone-plate`: white between `r_{2j}` and `r_{2j+1}` ([`zone_radii`], `r_0 = 0`: a white
/// centre disc) on black, every circle cut into the same [`zone_segments`] chords, each white
/// ring a loop of trapezoids.
pub fn zone_plate(width: u32, height: u32, _t: f64) -> Scene {
    let mut scene = flat_scene(width, height, Vec3::ZERO);
    let mesh = add_flat_mesh(&mut scene, Vec3::ONE);
    let centre = DVec2::new(f64::from(width), f64::from(height)) / 2.0;
    let mut radii = vec![0.0];
    radii.extend(zone_radii(width, height));
    let n = zone_segments(*radii.last().unwrap_or(&0.0));
    let dirs: Vec<DVec2> = (0..=n)
        .map(|i| DVec2::from_angle(TAU * i as f64 / n as f64))
        .collect();
    for ring in radii.chunks_exact(2) {
        let (inner, outer) = (ring[0], ring[1]);
        if inner == 0.0 {
            let disc: Vec<DVec2> = dirs[..n].iter().map(|&d| centre + d * outer).collect();
            push_pixel_polygon(&mut scene, mesh, &disc, |_| 0.5);
            continue;
        }
        for d in dirs.windows(2) {
            let quad = [
                centre + d[0] * inner,
                centre + d[0] * outer,
                centre + d[1] * outer,
                centre + d[1] * inner,
            ];
            push_pixel_polygon(&mut scene, mesh, &quad, |_| 0.5);
        }
    }
    scene
}
