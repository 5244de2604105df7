//! Built-in scenes (DESIGN §8): each a function of the image size and an animation time `t`
//! (any `f64`; `t = 0` is the still image) returning a world-space [`Scene`], each small,
//! exact in geometry and aimed at one failure named in Crow's paper — the parabolic-arc test
//! pattern (Fig. 3), the slender triangle (Fig. 15), small polygons (Fig. 13), hidden-surface
//! cases a depth buffer gets wrong. Geometry scales with the image so that every scene works
//! from 32×32 to 2048×2048; features that must be sub-pixel (band periods, object sizes, the
//! far cube) are sized in pixels.
//!
//! Flat scenes use [`Camera::pixel_orthographic`], unlit materials and polygons given in pixel
//! coordinates through [`push_pixel_polygon`]: pixel `(x, y)` at screen depth `z` is world
//! `(x − W/2, H/2 − y, 1000 − 2000 z)` (the camera sits at world `Z = +1000` looking down
//! `−Z`, so a larger world `Z` is nearer). A polygon faces the camera when it is
//! counter-clockwise seen from the camera (glTF's rule, [`Mesh::push_polygon`]): in world
//! `(X, Y)` and on the screen alike, which in y-down pixel numbers is a *negative* shoelace
//! area. (The projection turns front faces round into the positive-area, screen-clockwise
//! order that `ScreenScene` keeps.)

pub mod bench;
pub mod checker;
pub mod crease;
pub mod crow;
pub mod cube;
pub mod edges;
pub mod fields;
pub mod glass;
pub mod radial;
pub mod ramps;
pub mod stress;
pub mod visibility;

use glam::{DVec2, Vec3};

use crate::scene::{Camera, Lighting, Material, Mesh, Rgb, Scene};

/// A named built-in scene.
#[derive(Clone, Copy, Debug)]
pub struct Pattern {
    /// The name the CLI and the lab use.
    pub name: &'static str,
    /// One line: what the scene is and which failure it provokes.
    pub summary: &'static str,
    /// The image size the scene is meant for, pixels.
    pub default_size: (u32, u32),
    /// Builds the scene for a `width × height` image at animation time `t`.
    pub build: fn(width: u32, height: u32, t: f64) -> Scene,
}

static PATTERNS: &[Pattern] = &[
    Pattern {
        name: "crow-parabolas",
        summary: "Crow Fig. 3: bands between nearly parallel parabolic arcs, curvature and \
                  spacing falling linearly left to right to straight sub-pixel lines (still)",
        default_size: (256, 256),
        build: crow::build,
    },
    Pattern {
        name: "slender-triangle",
        summary: "Crow Fig. 15: a long, 0.75 px thin, nearly horizontal triangle; t moves \
                  and rotates it by sub-pixel steps",
        default_size: (512, 128),
        build: edges::slender_triangle,
    },
    Pattern {
        name: "picket-fence",
        summary: "vertical bars, period 6 px at the left to 1.2 px (past Nyquist) at the \
                  right; t drifts them 1/8 px per unit",
        default_size: (256, 64),
        build: fields::picket_fence,
    },
    Pattern {
        name: "siemens-star",
        summary: "36 white wedges alternating with black around the centre; t turns the rim \
                  1/8 px per unit",
        default_size: (256, 256),
        build: radial::siemens_star,
    },
    Pattern {
        name: "zone-plate",
        summary: "polygonal rings with boundaries at r1·√k, 1 px period at the rim (still)",
        default_size: (256, 256),
        build: radial::zone_plate,
    },
    Pattern {
        name: "small-objects",
        summary: "a field of triangles and squares 0.1–0.8 px across in four colours; t moves \
                  them across pixels",
        default_size: (128, 128),
        build: fields::small_objects,
    },
    Pattern {
        name: "tessellated-plane",
        summary: "one colour, one mesh of triangle pairs sharing vertex indices, rotated 0.1 \
                  rad over black: interior edges must leave no seams (still)",
        default_size: (128, 128),
        build: fields::tessellated_plane,
    },
    Pattern {
        name: "rounded-cube",
        summary: "a lit cube with edges rounded by four smooth strips and corner patches, \
                  seen near in perspective; t turns it",
        default_size: (256, 256),
        build: cube::near,
    },
    Pattern {
        name: "rounded-cube-far",
        summary: "the rounded cube seen from far, about 8 px across, its rounding polygons \
                  about 0.3 px wide (Crow's small polygons); t turns it",
        default_size: (64, 64),
        build: cube::far,
    },
    Pattern {
        name: "behind-edge",
        summary: "a near polygon drawn first, then a farther one partly behind its slanted \
                  edge: the depth-buffer case of the paper (still)",
        default_size: (64, 64),
        build: visibility::behind_edge,
    },
    Pattern {
        name: "interpenetrating",
        summary: "two flat triangles piercing each other along a slanted line (still)",
        default_size: (128, 128),
        build: visibility::interpenetrating,
    },
    Pattern {
        name: "deep-stack",
        summary: "12 coloured rectangles at 12 depths, all edges through one pixel, 12 deep \
                  over a wedge beside it (still)",
        default_size: (64, 64),
        build: visibility::deep_stack,
    },
    Pattern {
        name: "deep-overlap",
        summary: "64 large flat triangles stacked over the same pixels, vertices jittered \
                  ±2 px, each its own colour and depth (deep-overlap:N for N); t shuffles \
                  their depth order",
        default_size: (64, 64),
        build: stress::deep_overlap,
    },
    Pattern {
        name: "crease-mesh",
        summary: "a lit corrugated sheet: smooth arches with shared vertices meeting in \
                  creases where vertices are split (still)",
        default_size: (256, 256),
        build: crease::build,
    },
    Pattern {
        name: "gouraud-ramps",
        summary: "10 slanted, overlapping triangles at distinct depths whose colour goes from \
                  0 to 1 across 8 px normal to their long edge, over a light background; t \
                  moves them 1/8 px per unit",
        default_size: (128, 128),
        build: ramps::gouraud_ramps,
    },
    Pattern {
        name: "cyclic-overlap",
        summary: "three sticks, each over the next: no back-to-front order exists (still)",
        default_size: (128, 128),
        build: visibility::cyclic_overlap,
    },
    Pattern {
        name: "coplanar-decals",
        summary: "40 pairs of overlapping triangles in two colours, each pair at one depth: \
                  decals (z-fighting) that only the tie policy decides (still)",
        default_size: (128, 80),
        build: visibility::coplanar_decals,
    },
    Pattern {
        name: "horizontal-edge",
        summary: "a large rectangle whose horizontal top edge rises 1/16 px per unit of t",
        default_size: (64, 64),
        build: edges::horizontal_edge,
    },
    Pattern {
        name: "checker-horizon",
        summary: "a checkerboard-textured plane receding to the horizon in perspective: \
                  texture minification, a point lookup aliases into moiré; t walks forward",
        default_size: (256, 128),
        build: checker::checker_horizon,
    },
    Pattern {
        name: "glass-stack",
        summary: "transparent panes over an opaque bar: two tilted panes crossing each other, \
                  a triangle through both, coplanar panes tied, one in front; t moves the \
                  front one",
        default_size: (128, 128),
        build: glass::glass_stack,
    },
    Pattern {
        name: "mesh-field",
        summary: "benchmark: a lit, smooth height field of about 200,000 triangles on shared \
                  vertices with 36 faceted pyramids floating in front; t drifts the waves",
        default_size: bench::FIELD_SIZE,
        build: bench::mesh_field,
    },
    Pattern {
        name: "faceted-field",
        summary: "benchmark: the mesh-field landscape flat-shaded, one colour per face, so \
                  every edge of its 200,000 triangles is a crease; t drifts the waves",
        default_size: bench::FIELD_SIZE,
        build: bench::faceted_field,
    },
    Pattern {
        name: "layers-20k",
        summary: "benchmark: 20,000 flat triangles 3-40 px across, each its own surface at \
                  its own depth; t moves them",
        default_size: bench::LAYERS_SIZE,
        build: bench::layers_20k,
    },
];

/// All built-in scenes, in a fixed order.
pub fn all() -> &'static [Pattern] {
    PATTERNS
}

/// A built-in scene's size parameter: `NAME:N` builds it with `N` (a stress study's depth).
#[derive(Clone, Debug)]
pub struct SizeParameter {
    /// The scene's name.
    pub scene: &'static str,
    /// What `N` counts, for `prefilter scenes`.
    pub what: &'static str,
    /// Accepted values of `N`.
    pub range: std::ops::RangeInclusive<u32>,
    /// Builds the scene for a `width × height` image at time `t` with `N`.
    pub build: fn(width: u32, height: u32, t: f64, n: u32) -> Scene,
}

static SIZE_PARAMETERS: &[SizeParameter] = &[SizeParameter {
    scene: "deep-overlap",
    what: "triangles in the stack",
    range: 1..=stress::DEEP_OVERLAP_MAX,
    build: stress::deep_overlap_with,
}];

/// The size parameter of the built-in scene called `name`, if it has one.
pub fn size_parameter(name: &str) -> Option<&'static SizeParameter> {
    SIZE_PARAMETERS.iter().find(|p| p.scene == name)
}

/// The built-in scene called `name` (exact spelling).
///
/// ```
/// use prefilter::scene::patterns;
/// assert!(patterns::find("siemens-star").is_some());
/// assert!(patterns::find("no-such-scene").is_none());
/// ```
pub fn find(name: &str) -> Option<&'static Pattern> {
    PATTERNS.iter().find(|p| p.name == name)
}

/// Largest distance, in pixels, between a curve and the chords that polygonize it, for the
/// curved scenes (`crow-parabolas`, `zone-plate`).
pub const CHORD_ERROR_PX: f64 = 0.01;

/// An empty flat scene: the pixel orthographic camera, default lighting, `background`.
pub fn flat_scene(width: u32, height: u32, background: Rgb) -> Scene {
    Scene {
        meshes: Vec::new(),
        materials: Vec::new(),
        camera: Camera::pixel_orthographic(width, height),
        lighting: Lighting::default(),
        background,
        width,
        height,
    }
}

/// Adds an unlit material of `color` and an empty mesh using it; returns the mesh's index.
/// Meshes keep the order in which they were added.
pub fn add_flat_mesh(scene: &mut Scene, color: Rgb) -> usize {
    scene.materials.push(Material::unlit(color));
    scene.meshes.push(Mesh::new(scene.materials.len() - 1));
    scene.meshes.len() - 1
}

/// The world point that [`Camera::pixel_orthographic`] shows at pixel `p` and screen depth
/// `z`: `(p.x − W/2, H/2 − p.y, 1000 − 2000 z)`.
pub fn pixel_to_world(width: u32, height: u32, p: DVec2, z: f64) -> Vec3 {
    Vec3::new(
        (p.x - f64::from(width) / 2.0) as f32,
        (f64::from(height) / 2.0 - p.y) as f32,
        (1000.0 - 2000.0 * z) as f32,
    )
}

/// Adds the convex polygon `points` (pixel coordinates) to mesh `mesh` with screen depth
/// `depth(p)` at each vertex (affine in `p`, so the polygon stays planar), wound to face the
/// camera (counter-clockwise in world `(X, Y)`) whichever way the points go round. Polygons with fewer than three points, zero or
/// non-finite area, or a missing mesh are skipped; returns whether the polygon was added.
pub fn push_pixel_polygon(
    scene: &mut Scene,
    mesh: usize,
    points: &[DVec2],
    depth: impl Fn(DVec2) -> f64,
) -> bool {
    let area = crate::geometry::clip::signed_area(points);
    let (width, height) = (scene.width, scene.height);
    let Some(m) = scene.meshes.get_mut(mesh) else {
        return false;
    };
    if points.len() < 3 || !area.is_finite() || area == 0.0 {
        return false;
    }
    let world = |p: &DVec2| pixel_to_world(width, height, *p, depth(*p));
    // Counter-clockwise on the screen is a negative shoelace area in y-down pixels.
    let positions: Vec<Vec3> = if area < 0.0 {
        points.iter().map(world).collect()
    } else {
        points.iter().rev().map(world).collect()
    };
    m.push_polygon_at(&positions);
    true
}

/// Positions `x_0 = 0 < x_1 < …` up to `length` where the gap after `x_k` is
/// `s(x_k) = s0 + (s1 − s0) · x_k / length`: spacing falling (or rising) linearly with
/// position. `s0` and `s1` must be positive; otherwise (or for a non-positive `length`) only
/// `x_0` is returned.
pub fn linear_spacing(length: f64, s0: f64, s1: f64) -> Vec<f64> {
    let mut xs = vec![0.0];
    if !(s0 > 0.0 && s1 > 0.0 && length > 0.0 && length.is_finite()) {
        return xs;
    }
    let mut x = 0.0;
    loop {
        x += s0 + (s1 - s0) * x / length;
        if x > length {
            return xs;
        }
        xs.push(x);
    }
}

pub(crate) use crate::rng::unit_hash;

/// Splits a grid of `(nx + 1) × (ny + 1)` vertices (row-major from index `first`, rows down the
/// screen) into two triangles per cell sharing vertex indices, wound counter-clockwise as seen
/// from the camera.
pub(crate) fn push_grid_triangles(mesh: &mut Mesh, first: u32, nx: u32, ny: u32) {
    let index = |i: u32, j: u32| first + j * (nx + 1) + i;
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (
                index(i, j),
                index(i + 1, j),
                index(i + 1, j + 1),
                index(i, j + 1),
            );
            mesh.push_polygon(&[a, c, b]);
            mesh.push_polygon(&[a, d, c]);
        }
    }
}

/// `p` rotated by `angle` (radians) about `centre`; counter-clockwise in y-up coordinates,
/// clockwise on the y-down screen.
pub(crate) fn rotate_about(p: DVec2, centre: DVec2, angle: f64) -> DVec2 {
    centre + DVec2::from_angle(angle).rotate(p - centre)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_spacing_gaps_follow_the_line() {
        let xs = linear_spacing(100.0, 4.0, 0.5);
        assert!(xs.len() > 10);
        for w in xs.windows(2) {
            let expected = 4.0 + (0.5 - 4.0) * w[0] / 100.0;
            assert!((w[1] - w[0] - expected).abs() < 1e-12);
        }
        let last = *xs.last().unwrap();
        assert!(last <= 100.0);
        assert!(last + 4.0 + (0.5 - 4.0) * last / 100.0 > 100.0);
        assert_eq!(linear_spacing(100.0, 0.0, 1.0), vec![0.0]);
        assert_eq!(linear_spacing(f64::NAN, 1.0, 1.0), vec![0.0]);
    }

    #[test]
    fn pixel_polygons_face_the_camera_in_either_order() {
        let mut s = flat_scene(10, 8, Vec3::ZERO);
        let m = add_flat_mesh(&mut s, Vec3::ONE);
        let cw = [
            DVec2::new(1.0, 1.0),
            DVec2::new(4.0, 1.0),
            DVec2::new(4.0, 3.0),
        ];
        let ccw = [cw[2], cw[1], cw[0]];
        assert!(push_pixel_polygon(&mut s, m, &cw, |_| 0.25));
        assert!(push_pixel_polygon(&mut s, m, &ccw, |_| 0.25));
        assert!(!push_pixel_polygon(&mut s, m, &cw[..2], |_| 0.25));
        assert!(!push_pixel_polygon(&mut s, m + 1, &cw, |_| 0.25));
        let mesh = &s.meshes[m];
        assert_eq!(mesh.polygon_count(), 2);
        for poly in mesh.polygons() {
            let p: Vec<Vec3> = poly.iter().map(|&i| mesh.positions[i as usize]).collect();
            // Counter-clockwise in world (X, Y): positive world shoelace.
            let area: f32 = (0..3)
                .map(|i| p[i].x * p[(i + 1) % 3].y - p[(i + 1) % 3].x * p[i].y)
                .sum();
            assert!(area > 0.0);
            assert!(p.iter().all(|v| v.z == 500.0));
        }
        // Pixel (1, 1) is world (−4, 3), and the second polygon keeps the given order.
        assert_eq!(mesh.positions[3], Vec3::new(-1.0, 1.0, 500.0));
        assert_eq!(mesh.positions[5], Vec3::new(-4.0, 3.0, 500.0));
    }

    #[test]
    fn hash_is_in_unit_interval_and_spread() {
        let v: Vec<f64> = (0..1000).map(unit_hash).collect();
        assert!(v.iter().all(|x| (0.0..1.0).contains(x)));
        let mean = v.iter().sum::<f64>() / 1000.0;
        assert!((mean - 0.5).abs() < 0.05);
    }
}
