//! World → screen projection (`geometry::project`, DESIGN §1–2) against analytic oracles: the
//! 1:1 orthographic mapping, the perspective formula, near/far clipping against hand-computed
//! intersections, culling, Gouraud shading values, depth planes, ids and keys, degenerate and
//! non-convex input, and the `ScreenPolygon` invariants on random scenes.

use glam::{DVec2, Mat4, Vec3};
use prefilter::geometry::clip::{is_convex, signed_area};
use prefilter::geometry::project::MIN_AREA;
use prefilter::geometry::{Facing, Plane, ScreenPolygon, ScreenScene, project};
use prefilter::scene::{Camera, Lighting, Material, Mesh, Projection, Scene};
use proptest::prelude::*;

fn scene(meshes: Vec<Mesh>, materials: Vec<Material>, camera: Camera, w: u32, h: u32) -> Scene {
    Scene {
        meshes,
        materials,
        camera,
        lighting: Lighting::default(),
        background: Vec3::ZERO,
        width: w,
        height: h,
    }
}

fn white() -> Material {
    Material::unlit(Vec3::ONE)
}

fn double_sided(mut m: Material) -> Material {
    m.double_sided = true;
    m
}

fn mesh_of(polys: &[&[Vec3]]) -> Mesh {
    let mut m = Mesh::new(0);
    for p in polys {
        m.push_polygon_at(p);
    }
    m
}

/// A camera at the origin looking down −Z with a 90° vertical field of view.
fn perspective(znear: f32, zfar: Option<f32>) -> Camera {
    Camera {
        view: Mat4::IDENTITY,
        projection: Projection::Perspective {
            yfov: std::f32::consts::FRAC_PI_2,
            aspect: None,
        },
        znear,
        zfar,
    }
}

/// The spec formula, independently: NDC then pixels.
fn formula_pixel(cam: &Camera, w: u32, h: u32, p: Vec3) -> DVec2 {
    let p = p.as_dvec3();
    let (x_ndc, y_ndc) = match cam.projection {
        Projection::Perspective { yfov, aspect } => {
            let f = 1.0 / (yfov as f64 / 2.0).tan();
            let aspect = aspect.map_or(w as f64 / h as f64, |a| a as f64);
            (f / aspect * p.x / -p.z, f * p.y / -p.z)
        }
        Projection::Orthographic { xmag, ymag } => (p.x / xmag as f64, p.y / ymag as f64),
    };
    DVec2::new(
        (x_ndc + 1.0) / 2.0 * w as f64,
        (1.0 - y_ndc) / 2.0 * h as f64,
    )
}

fn assert_close(a: DVec2, b: DVec2, tol: f64) {
    assert!((a - b).length() <= tol, "{a} vs {b} (tol {tol})");
}

/// Matches polygon vertices to expected positions as a cyclic sequence (screen clockwise).
fn assert_cyclic(got: &[DVec2], want: &[DVec2], tol: f64) {
    assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
    let start = (0..got.len())
        .min_by(|&i, &j| {
            (got[i] - want[0])
                .length()
                .total_cmp(&(got[j] - want[0]).length())
        })
        .unwrap();
    for (k, w) in want.iter().enumerate() {
        assert_close(got[(start + k) % got.len()], *w, tol);
    }
}

fn check_invariants(s: &ScreenScene) {
    for (k, p) in s.polygons.iter().enumerate() {
        assert_eq!(p.id as usize, k);
        assert!(p.vertices.len() >= 3);
        let pts = p.point_vec();
        assert!(
            signed_area(&pts) > 0.0,
            "polygon {k} area {}",
            signed_area(&pts)
        );
        assert!(is_convex(&pts), "polygon {k} not convex: {pts:?}");
        for v in &p.vertices {
            assert!(v.pos.is_finite() && v.color.is_finite());
            assert!((0.0..=1.0).contains(&v.z), "z = {}", v.z);
        }
    }
}

#[test]
fn orthographic_pixel_camera_maps_world_to_pixels_exactly() {
    let (w, h) = (101, 77);
    let pts = [
        Vec3::new(0.3, -17.25, 0.0),
        Vec3::new(40.1, 20.7, 0.0),
        Vec3::new(-33.3, 10.01, 0.0),
    ];
    // Counter-clockwise in world (front facing).
    assert!(
        (pts[1] - pts[0])
            .truncate()
            .perp_dot((pts[2] - pts[0]).truncate())
            > 0.0,
        "test triangle must be CCW"
    );
    let s = project(
        &scene(
            vec![mesh_of(&[&pts])],
            vec![white()],
            Camera::pixel_orthographic(w, h),
            w,
            h,
        ),
        w,
        h,
    );
    assert_eq!(s.polygons.len(), 1);
    let p = &s.polygons[0];
    assert_eq!(p.facing, Facing::Front);
    for v in &p.vertices {
        let src = pts[v.key as usize];
        let want = DVec2::new(src.x as f64 + 50.5, 38.5 - src.y as f64);
        assert_eq!(v.pos, want, "vertex {}", v.key);
        // d = 1000 of a 0…2000 range.
        assert_eq!(v.z, 0.5);
    }
    check_invariants(&s);
}

#[test]
fn perspective_point_lands_where_the_formula_says() {
    let (w, h) = (200, 100);
    // yfov 90°, aspect 2: (1, 0.5, −2) → x_ndc = 1/2 · 1/2 = 0.25, y_ndc = 0.25.
    let cam = perspective(1.0, Some(10.0));
    let a = Vec3::new(1.0, 0.5, -2.0);
    let tri = [a, Vec3::new(0.0, 1.0, -4.0), Vec3::new(-1.0, -1.0, -3.0)];
    // The triangle's winding does not matter for the check: make it double-sided.
    let s = project(
        &scene(
            vec![mesh_of(&[&tri])],
            vec![double_sided(white())],
            cam,
            w,
            h,
        ),
        w,
        h,
    );
    assert_eq!(s.polygons.len(), 1);
    let p = &s.polygons[0];
    for v in &p.vertices {
        let src = tri[v.key as usize];
        assert_close(v.pos, formula_pixel(&cam, w, h, src), 1e-9);
        let d = -src.z as f64;
        assert!((v.z - 10.0 * (d - 1.0) / (d * 9.0)).abs() < 1e-15);
    }
    let va = p.vertices.iter().find(|v| v.key == 0).unwrap();
    // f = 1/tan(yfov/2) with an f32 yfov is 1 to ~1e-7.
    assert_close(va.pos, DVec2::new(125.0, 37.5), 1e-4);
    assert!((va.z - 5.0 / 9.0).abs() < 1e-15);

    // Infinite far plane: z = 1 − znear/d.
    let cam = perspective(1.0, None);
    let s = project(
        &scene(
            vec![mesh_of(&[&tri])],
            vec![double_sided(white())],
            cam,
            w,
            h,
        ),
        w,
        h,
    );
    for v in &s.polygons[0].vertices {
        let d = -tri[v.key as usize].z as f64;
        assert!((v.z - (1.0 - 1.0 / d)).abs() < 1e-15);
    }

    // Explicit aspect overrides W/H.
    let cam = Camera {
        projection: Projection::Perspective {
            yfov: 1.0,
            aspect: Some(0.5),
        },
        ..perspective(0.5, Some(50.0))
    };
    let s = project(
        &scene(
            vec![mesh_of(&[&tri])],
            vec![double_sided(white())],
            cam,
            w,
            h,
        ),
        w,
        h,
    );
    for v in &s.polygons[0].vertices {
        assert_close(v.pos, formula_pixel(&cam, w, h, tri[v.key as usize]), 1e-9);
    }
}

#[test]
fn look_at_camera_agrees_with_the_formula_in_camera_space() {
    let (w, h) = (64, 48);
    let cam = Camera::look_at(
        Vec3::new(3.0, 2.0, 5.0),
        Vec3::new(0.0, 0.5, 0.0),
        0.8,
        0.1,
        Some(100.0),
    );
    let quad = [
        Vec3::new(-1.0, 0.0, -1.0),
        Vec3::new(1.0, 0.0, -1.0),
        Vec3::new(1.0, 1.5, 1.0),
        Vec3::new(-1.0, 1.5, 1.0),
    ];
    let s = project(
        &scene(
            vec![mesh_of(&[&quad])],
            vec![double_sided(white())],
            cam,
            w,
            h,
        ),
        w,
        h,
    );
    assert_eq!(s.polygons.len(), 1);
    for v in &s.polygons[0].vertices {
        let c = cam.view.transform_point3(quad[v.key as usize]);
        assert_close(v.pos, formula_pixel(&cam, w, h, c), 1e-4);
    }
}

/// The triangle A, B in front, C behind the camera (d = −1), znear = 0.5: the cut edges meet
/// the near plane exactly at their midpoints I1 = (B+C)/2, I2 = (C+A)/2.
fn crossing_triangle() -> [Vec3; 3] {
    [
        Vec3::new(-1.0, -1.0, -2.0),
        Vec3::new(1.0, -1.0, -2.0),
        Vec3::new(0.5, 1.0, 1.0),
    ]
}

#[test]
fn near_plane_clip_keeps_exactly_the_visible_part() {
    let (w, h) = (200, 200);
    let cam = perspective(0.5, Some(100.0));
    let mut mesh = Mesh::new(0);
    let colors = [Vec3::X, Vec3::Y, Vec3::Z];
    let tri = crossing_triangle();
    let idx: Vec<u32> = tri
        .iter()
        .zip(colors)
        .map(|(&p, c)| mesh.push_colored_vertex(p, c))
        .collect();
    mesh.push_polygon(&idx);
    // A second mesh so that fresh keys must avoid its vertices too.
    let other = mesh_of(&[&[
        Vec3::new(10.0, 10.0, -50.0),
        Vec3::new(11.0, 10.0, -50.0),
        Vec3::new(10.0, 11.0, -50.0),
    ]]);
    let s = project(&scene(vec![mesh, other], vec![white()], cam, w, h), w, h);
    check_invariants(&s);
    assert_eq!(s.stats.near_clipped, 1);
    assert_eq!(s.stats.outside_depth_range, 0);
    let p = &s.polygons[0];
    assert_eq!(p.facing, Facing::Front);
    // f = 1 (to ~1e-7): A (50,150), B (150,150), I1 = (0.75,0,−0.5) → (250,100),
    // I2 = (−0.25,0,−0.5) → (50,100). Screen clockwise: A, I2, I1, B.
    let want = [
        DVec2::new(50.0, 150.0),
        DVec2::new(50.0, 100.0),
        DVec2::new(250.0, 100.0),
        DVec2::new(150.0, 150.0),
    ];
    assert_cyclic(&p.point_vec(), &want, 1e-4);
    // And exactly the formula for the analytic intersection points.
    let i1 = Vec3::new(0.75, 0.0, -0.5);
    let i2 = Vec3::new(-0.25, 0.0, -0.5);
    let exact = [tri[0], i2, i1, tri[1]].map(|q| formula_pixel(&cam, w, h, q));
    assert_cyclic(&p.point_vec(), &exact, 1e-9);
    // Trapezoid: parallel sides 100 and 200, height 50.
    assert!((p.area() - 7500.0).abs() < 0.05, "area {}", p.area());
    assert!((p.area() - signed_area(&exact)).abs() < 1e-8);
    // Nothing wrapped: the unclipped C would land at y = 200; everything stays in the band.
    for v in &p.vertices {
        assert!(
            v.pos.y <= 150.0 + 1e-9 && v.pos.y >= 100.0 - 1e-9,
            "{}",
            v.pos
        );
        assert!(v.pos.x >= 50.0 - 1e-4);
    }
    // Clip vertices: depth 0 exactly, colours interpolated, fresh keys beyond all 6 vertices.
    let fresh: Vec<_> = p.vertices.iter().filter(|v| v.key >= 3).collect();
    assert_eq!(fresh.len(), 2);
    assert!(fresh.iter().all(|v| v.key >= 6));
    assert_ne!(fresh[0].key, fresh[1].key);
    for v in &fresh {
        assert_eq!(v.z, 0.0);
        let want = if v.pos.x > 100.0 {
            (colors[1] + colors[2]) / 2.0
        } else {
            (colors[2] + colors[0]) / 2.0
        };
        assert!(
            (v.color - want).abs().max_element() < 1e-7,
            "{} vs {want}",
            v.color
        );
    }
    for v in p.vertices.iter().filter(|v| v.key < 3) {
        assert!((v.z - 100.0 * 1.5 / (2.0 * 99.5)).abs() < 1e-15);
        assert_eq!(v.color, colors[v.key as usize]);
    }
}

#[test]
fn near_clip_of_a_shared_edge_is_watertight() {
    // Two triangles sharing the edge B–C that crosses the near plane, given in opposite
    // directions: both cuts must produce the same point.
    let (w, h) = (200, 200);
    let cam = perspective(0.5, Some(100.0));
    let mut mesh = Mesh::new(0);
    let a = mesh.push_vertex(Vec3::new(-1.0, -1.0, -2.0));
    let b = mesh.push_vertex(Vec3::new(1.0, -1.0, -2.0));
    let c = mesh.push_vertex(Vec3::new(0.3, 0.7, 1.3));
    let d = mesh.push_vertex(Vec3::new(2.0, 1.0, -3.0));
    mesh.push_polygon(&[a, b, c]);
    mesh.push_polygon(&[b, d, c]);
    let s = project(
        &scene(vec![mesh], vec![double_sided(white())], cam, w, h),
        w,
        h,
    );
    check_invariants(&s);
    assert_eq!(s.polygons.len(), 2);
    assert_eq!(s.stats.near_clipped, 2);
    let near_points = |p: &ScreenPolygon| -> Vec<DVec2> {
        p.vertices
            .iter()
            .filter(|v| v.key >= 4)
            .map(|v| v.pos)
            .collect()
    };
    let shared = near_points(&s.polygons[0])
        .into_iter()
        .filter(|q| near_points(&s.polygons[1]).contains(q))
        .count();
    assert_eq!(
        shared, 1,
        "the cut of B–C must be bit-identical in both polygons"
    );
}

#[test]
fn polygon_wholly_behind_or_beyond_is_dropped() {
    let (w, h) = (100, 100);
    let behind = [
        Vec3::new(-1.0, -1.0, 1.0),
        Vec3::new(1.0, -1.0, 1.0),
        Vec3::new(0.0, 1.0, 3.0),
    ];
    // Between the camera and the near plane.
    let too_near = [
        Vec3::new(-1.0, -1.0, -0.2),
        Vec3::new(1.0, -1.0, -0.2),
        Vec3::new(0.0, 1.0, -0.4),
    ];
    let beyond = [
        Vec3::new(-1.0, -1.0, -20.0),
        Vec3::new(1.0, -1.0, -20.0),
        Vec3::new(0.0, 1.0, -30.0),
    ];
    let s = project(
        &scene(
            vec![mesh_of(&[&behind, &too_near, &beyond])],
            vec![white()],
            perspective(0.5, Some(10.0)),
            w,
            h,
        ),
        w,
        h,
    );
    assert!(s.polygons.is_empty());
    assert_eq!(s.stats.outside_depth_range, 3);
    assert_eq!(s.stats.input_polygons, 3);
    assert_eq!(s.stats.near_clipped, 0);
}

#[test]
fn far_plane_clip_cuts_at_depth_one() {
    // Pixel camera: d = 1000 − Z, far at d = 2000 (Z = −1000). C at d = 3000: the cut edges meet
    // the far plane at their midpoints (±25, 0).
    let (w, h) = (200, 200);
    let tri = [
        Vec3::new(-50.0, -50.0, 0.0),
        Vec3::new(50.0, -50.0, 0.0),
        Vec3::new(0.0, 50.0, -2000.0),
    ];
    let s = project(
        &scene(
            vec![mesh_of(&[&tri])],
            vec![white()],
            Camera::pixel_orthographic(w, h),
            w,
            h,
        ),
        w,
        h,
    );
    check_invariants(&s);
    assert_eq!(s.stats.near_clipped, 0);
    let p = &s.polygons[0];
    let want = [
        DVec2::new(50.0, 150.0),
        DVec2::new(75.0, 100.0),
        DVec2::new(125.0, 100.0),
        DVec2::new(150.0, 150.0),
    ];
    assert_cyclic(&p.point_vec(), &want, 0.0);
    for v in &p.vertices {
        let want_z = if v.key < 3 { 0.5 } else { 1.0 };
        assert_eq!(v.z, want_z);
        assert!((p.depth.at(v.pos.x, v.pos.y) - v.z).abs() < 1e-12);
    }
    assert_eq!(p.area(), 0.5 * (100.0 + 50.0) * 50.0);
}

#[test]
fn orthographic_without_far_plane_uses_the_bounding_box() {
    let (w, h) = (100, 100);
    let cam = Camera {
        zfar: None,
        ..Camera::pixel_orthographic(w, h)
    };
    // d ranges 1000 (Z = 0) … 1300 (Z = −300): far = 1300.
    let tri = [
        Vec3::new(-10.0, -10.0, 0.0),
        Vec3::new(10.0, -10.0, -300.0),
        Vec3::new(0.0, 10.0, -150.0),
    ];
    let s = project(
        &scene(vec![mesh_of(&[&tri])], vec![white()], cam, w, h),
        w,
        h,
    );
    check_invariants(&s);
    for v in &s.polygons[0].vertices {
        let d = 1000.0 - tri[v.key as usize].z as f64;
        assert_eq!(v.z, d / 1300.0);
    }
}

#[test]
fn back_faces_are_culled_unless_double_sided() {
    let (w, h) = (100, 100);
    let ccw = [
        Vec3::new(-10.0, -10.0, 0.0),
        Vec3::new(10.0, -10.0, 0.0),
        Vec3::new(0.0, 10.0, 0.0),
    ];
    let cw = [ccw[0], ccw[2], ccw[1]];
    let cam = Camera::pixel_orthographic(w, h);
    let s = project(
        &scene(vec![mesh_of(&[&ccw, &cw])], vec![white()], cam, w, h),
        w,
        h,
    );
    assert_eq!(s.stats.culled, 1);
    assert_eq!(s.polygons.len(), 1);
    assert_eq!(s.polygons[0].facing, Facing::Front);
    assert_eq!(s.polygons[0].source, 0);

    let s = project(
        &scene(
            vec![mesh_of(&[&ccw, &cw])],
            vec![double_sided(white())],
            cam,
            w,
            h,
        ),
        w,
        h,
    );
    check_invariants(&s);
    assert_eq!(s.stats.culled, 0);
    assert_eq!(s.polygons.len(), 2);
    assert_eq!(s.polygons[0].facing, Facing::Front);
    assert_eq!(s.polygons[1].facing, Facing::Back);
    assert_eq!(s.polygons[1].source, 1);
    // Same footprint, positive area both ways.
    assert_eq!(s.polygons[0].area(), 200.0);
    assert_eq!(s.polygons[1].area(), 200.0);
    // Perspective agrees: the face turned away from an eye is back-facing.
    let cam = Camera::look_at(
        Vec3::new(0.0, 0.0, -50.0),
        Vec3::ZERO,
        1.0,
        1.0,
        Some(100.0),
    );
    let s = project(
        &scene(vec![mesh_of(&[&ccw, &cw])], vec![white()], cam, w, h),
        w,
        h,
    );
    assert_eq!(s.stats.culled, 1);
    assert_eq!(s.polygons[0].source, 1);
}

/// Lighting with simple numbers: light along +Z, colour 0.5, ambient 0.25.
fn simple_lighting() -> Lighting {
    Lighting {
        to_light: Vec3::Z,
        color: Vec3::splat(0.5),
        ambient: Vec3::splat(0.25),
    }
}

fn lit(base: Vec3) -> Material {
    Material {
        base_color: base,
        lit: true,
        double_sided: false,
        emissive: Vec3::ZERO,
        alpha: prefilter::scene::Alpha::OPAQUE,
    }
}

fn assert_rgb(a: Vec3, b: Vec3) {
    assert!((a - b).abs().max_element() < 1e-6, "{a} vs {b}");
}

#[test]
fn shading_at_vertices() {
    let (w, h) = (100, 100);
    let cam = Camera::pixel_orthographic(w, h);
    let base = Vec3::new(0.8, 0.6, 0.4);
    let tri = [
        Vec3::new(-10.0, -10.0, 0.0),
        Vec3::new(10.0, -10.0, 0.0),
        Vec3::new(0.0, 10.0, -10.0),
    ];

    // Lit, vertex normals: factors 0.25 + 0.5 · max(0, n·Z).
    let mut mesh = mesh_of(&[&tri]);
    mesh.normals = Some(vec![Vec3::Z, Vec3::Y, Vec3::new(0.0, 0.6, 0.8)]);
    let mut sc = scene(vec![mesh], vec![lit(base)], cam, w, h);
    sc.lighting = simple_lighting();
    let s = project(&sc, w, h);
    let factors = [0.75, 0.25, 0.65];
    for v in &s.polygons[0].vertices {
        assert_rgb(v.color, base * factors[v.key as usize]);
        let c = s.polygons[0].color.at(v.pos.x, v.pos.y);
        assert_rgb(c, v.color);
    }

    // Lit, no normals: the face normal is (20, 0, 0) × (10, 20, −10) ∝ (0, 1, 2), so
    // n·Z = 2/√5.
    sc.meshes[0].normals = None;
    let s = project(&sc, w, h);
    let factor = 0.25 + 0.5 * 2.0 / 5.0f32.sqrt();
    for v in &s.polygons[0].vertices {
        assert_rgb(v.color, base * factor);
    }
    for (x, y) in [(0.0, 0.0), (50.0, 50.0), (99.0, 13.0)] {
        assert_rgb(s.polygons[0].color.at(x, y), base * factor);
    }

    // Unlit with vertex colours: base · colour, lighting ignored.
    let mut mesh = mesh_of(&[&tri]);
    let vc = [
        Vec3::new(1.0, 0.5, 0.0),
        Vec3::ONE,
        Vec3::new(0.0, 0.0, 0.25),
    ];
    mesh.colors = Some(vc.to_vec());
    sc.meshes = vec![mesh];
    sc.materials = vec![Material::unlit(base)];
    let s = project(&sc, w, h);
    for v in &s.polygons[0].vertices {
        assert_rgb(v.color, base * vc[v.key as usize]);
    }
    // Lit with vertex colours and normals: shade(base · colour, n).
    sc.meshes[0].normals = Some(vec![Vec3::Z; 3]);
    sc.materials = vec![lit(base)];
    let s = project(&sc, w, h);
    for v in &s.polygons[0].vertices {
        assert_rgb(v.color, base * vc[v.key as usize] * 0.75);
    }
}

#[test]
fn double_sided_back_faces_are_shaded_with_the_flipped_normal() {
    let (w, h) = (100, 100);
    let cam = Camera::pixel_orthographic(w, h);
    let base = Vec3::new(0.8, 0.6, 0.4);
    // Clockwise seen from +Z: its front normal is −Z, facing away from the camera and light.
    let cw = [
        Vec3::new(-10.0, -10.0, 0.0),
        Vec3::new(0.0, 10.0, 0.0),
        Vec3::new(10.0, -10.0, 0.0),
    ];
    let mut sc = scene(
        vec![mesh_of(&[&cw])],
        vec![double_sided(lit(base))],
        cam,
        w,
        h,
    );
    sc.lighting = simple_lighting();
    // Face normal −Z flipped to +Z: 0.75 (unflipped it would be the ambient 0.25).
    let s = project(&sc, w, h);
    assert_eq!(s.polygons[0].facing, Facing::Back);
    for v in &s.polygons[0].vertices {
        assert_rgb(v.color, base * 0.75);
    }
    // Vertex normals −Z, −Z, (0, 0.6, −0.8) flipped: 0.75, 0.75, 0.65.
    sc.meshes[0].normals = Some(vec![-Vec3::Z, -Vec3::Z, Vec3::new(0.0, 0.6, -0.8)]);
    let s = project(&sc, w, h);
    let factors = [0.75, 0.75, 0.65];
    for v in &s.polygons[0].vertices {
        assert_rgb(v.color, base * factors[v.key as usize]);
    }
}

#[test]
fn depth_plane_equals_vertex_depths_on_planar_polygons() {
    let (w, h) = (320, 240);
    let cam = Camera::look_at(
        Vec3::new(1.0, 3.0, 4.0),
        Vec3::new(0.0, 0.0, -1.0),
        1.1,
        0.5,
        Some(40.0),
    );
    // A convex hexagon on the tilted plane Z = X/4 + Y/8 − 2 (dyadic coordinates, so the
    // f32 input is exactly planar) and a quad that crosses the near plane (the clip adds
    // vertices).
    let hexagon: Vec<Vec3> = [
        (1.0, 0.0),
        (0.5, 0.75),
        (-0.5, 0.75),
        (-1.0, 0.0),
        (-0.5, -0.75),
        (0.5, -0.75),
    ]
    .iter()
    .map(|&(x, y)| Vec3::new(x, y, x / 4.0 + y / 8.0 - 2.0))
    .collect();
    let quad = [
        Vec3::new(-3.0, -1.0, -6.0),
        Vec3::new(3.0, -1.0, -6.0),
        Vec3::new(3.0, -1.0, 6.0),
        Vec3::new(-3.0, -1.0, 6.0),
    ];
    let s = project(
        &scene(
            vec![mesh_of(&[&hexagon, &quad])],
            vec![double_sided(white())],
            cam,
            w,
            h,
        ),
        w,
        h,
    );
    check_invariants(&s);
    assert_eq!(s.polygons.len(), 2);
    assert_eq!(s.stats.near_clipped, 1);
    assert_eq!(s.polygons[0].vertices.len(), 6);
    assert!(s.polygons[1].vertices.len() >= 4);
    for p in &s.polygons {
        for v in &p.vertices {
            let err = (p.depth.at(v.pos.x, v.pos.y) - v.z).abs();
            assert!(err < 1e-12, "polygon {} depth plane off by {err}", p.id);
        }
        // Flat colour: the colour plane is that colour everywhere.
        assert_rgb(p.color.at(0.0, 0.0), Vec3::ONE);
        assert_rgb(p.color.at(300.0, 200.0), Vec3::ONE);
    }
}

#[test]
fn ids_surfaces_sources_and_keys_follow_scene_order() {
    let (w, h) = (100, 100);
    let cam = Camera::pixel_orthographic(w, h);
    let t = |dx: f32| {
        [
            Vec3::new(dx, 0.0, 0.0),
            Vec3::new(dx + 5.0, 0.0, 0.0),
            Vec3::new(dx, 5.0, 0.0),
        ]
    };
    let cw = [
        Vec3::new(0.0, -10.0, 0.0),
        Vec3::new(0.0, -5.0, 0.0),
        Vec3::new(5.0, -10.0, 0.0),
    ];
    let m0 = mesh_of(&[&t(0.0), &cw, &t(10.0)]);
    let mut m1 = mesh_of(&[&t(-20.0), &t(-30.0)]);
    m1.material = 1;
    let sc = scene(vec![m0, m1], vec![white(), white()], cam, w, h);
    let s = project(&sc, w, h);
    check_invariants(&s);
    let got: Vec<(u32, u32, u32)> = s
        .polygons
        .iter()
        .map(|p| (p.id, p.surface, p.source))
        .collect();
    assert_eq!(got, vec![(0, 0, 0), (1, 0, 2), (2, 1, 0), (3, 1, 1)]);
    let mut keys: Vec<u32> = s.polygons[3].vertices.iter().map(|v| v.key).collect();
    keys.sort();
    assert_eq!(keys, vec![9 + 3, 9 + 4, 9 + 5]);
    let mut keys: Vec<u32> = s.polygons[1].vertices.iter().map(|v| v.key).collect();
    keys.sort();
    assert_eq!(keys, vec![6, 7, 8]);
    assert_eq!(
        s.stats,
        prefilter::geometry::ProjectionStats {
            input_polygons: 5,
            culled: 1,
            ..Default::default()
        }
    );
    assert_eq!(project(&sc, w, h), s, "projection is deterministic");
}

#[test]
fn degenerate_polygons_are_skipped_and_counted() {
    let (w, h) = (100, 100);
    let cam = Camera::pixel_orthographic(w, h);
    let mut m = Mesh::new(0);
    let a = m.push_vertex(Vec3::new(0.0, 0.0, 0.0));
    let b = m.push_vertex(Vec3::new(10.0, 0.0, 0.0));
    let c = m.push_vertex(Vec3::new(0.0, 10.0, 0.0));
    let mid = m.push_vertex(Vec3::new(5.0, 0.0, 0.0));
    let nan = m.push_vertex(Vec3::new(f32::NAN, 1.0, 0.0));
    let tiny = m.push_vertex(Vec3::new(1e-7, 1e-7, 0.0));
    m.push_polygon(&[a, mid, b]); // collinear
    m.push_polygon(&[a, a, a]); // one distinct vertex
    m.push_polygon(&[a, b]); // too few
    m.push_polygon(&[a, b, nan]); // non-finite
    m.push_polygon(&[a, b, 99]); // index out of range
    m.push_polygon(&[a, tiny, c]); // area 5e-7 · 10 / 2 … too big to be degenerate
    m.push_polygon(&[a, b, b, c, a]); // duplicates removed → triangle
    m.push_polygon(&[a, b, a, b]); // back and forth: two distinct vertices, not convex
    let s = project(&scene(vec![m], vec![white()], cam, w, h), w, h);
    check_invariants(&s);
    assert_eq!(s.stats.degenerate, 6);
    assert_eq!(s.stats.triangulated, 0);
    assert_eq!(s.stats.input_polygons, 8);
    assert_eq!(s.polygons.len(), 2);
    assert_eq!(s.polygons[1].vertices.len(), 3);
    assert_eq!(s.polygons[1].area(), 50.0);
    assert_eq!(s.polygons[1].source, 6);

    // Below the documented threshold: a sliver of area < MIN_AREA.
    let mut m = Mesh::new(0);
    m.push_polygon_at(&[
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.5, 1e-13, 0.0),
    ]);
    let s = project(
        &scene(vec![m], vec![double_sided(white())], cam, w, h),
        w,
        h,
    );
    const { assert!(0.5 * 1e-13 < MIN_AREA) };
    assert_eq!(s.stats.degenerate, 1);
    assert!(s.polygons.is_empty());
}

#[test]
fn non_convex_projection_of_a_non_planar_quad_is_fan_triangulated() {
    // In XY the quad is a dart with its reflex vertex v3 = (0, −5); v3 is lifted off the plane
    // (Z = 5) so the quad is non-planar. Fanned from v0: (v0, v1, v2) faces front, (v0, v2, v3)
    // is seen from its back (the surface folds over).
    let (w, h) = (100, 100);
    let cam = Camera::pixel_orthographic(w, h);
    let quad = [
        Vec3::new(-10.0, -10.0, 0.0),
        Vec3::new(10.0, -10.0, 0.0),
        Vec3::new(0.0, 10.0, 0.0),
        Vec3::new(0.0, -5.0, 5.0),
    ];
    let s = project(
        &scene(
            vec![mesh_of(&[&quad])],
            vec![double_sided(white())],
            cam,
            w,
            h,
        ),
        w,
        h,
    );
    check_invariants(&s);
    assert_eq!(s.stats.triangulated, 1);
    assert_eq!(s.polygons.len(), 2);
    let keys = |p: &ScreenPolygon| {
        let mut k: Vec<u32> = p.vertices.iter().map(|v| v.key).collect();
        k.sort();
        k
    };
    assert_eq!(keys(&s.polygons[0]), vec![0, 1, 2]);
    assert_eq!(keys(&s.polygons[1]), vec![0, 2, 3]);
    assert_eq!(s.polygons[0].facing, Facing::Front);
    assert_eq!(s.polygons[1].facing, Facing::Back);
    assert_eq!(s.polygons[0].area(), 200.0);
    assert_eq!(s.polygons[1].area(), 75.0);
    for p in &s.polygons {
        assert_eq!(p.source, 0);
        for v in &p.vertices {
            assert!((p.depth.at(v.pos.x, v.pos.y) - v.z).abs() < 1e-12);
        }
    }
    let v3 = s.polygons[1].vertices.iter().find(|v| v.key == 3).unwrap();
    assert_eq!(v3.z, 995.0 / 2000.0);

    // Single-sided: the folded-back triangle is culled.
    let s = project(
        &scene(vec![mesh_of(&[&quad])], vec![white()], cam, w, h),
        w,
        h,
    );
    assert_eq!(s.polygons.len(), 1);
    assert_eq!(s.stats.triangulated, 1);
    assert_eq!(s.stats.culled, 1);
}

#[test]
fn invalid_cameras_produce_no_polygons() {
    let (w, h) = (100, 100);
    let tri = [
        Vec3::new(-10.0, -10.0, -5.0),
        Vec3::new(10.0, -10.0, -5.0),
        Vec3::new(0.0, 10.0, -5.0),
    ];
    let run = |cam: Camera| {
        project(
            &scene(vec![mesh_of(&[&tri])], vec![white()], cam, w, h),
            w,
            h,
        )
    };
    let s = run(perspective(0.0, Some(10.0)));
    assert!(s.polygons.is_empty());
    assert_eq!(s.stats.degenerate, 1);
    let s = run(perspective(5.0, Some(1.0)));
    assert!(s.polygons.is_empty());
    assert_eq!(s.stats.outside_depth_range, 1);
    let s = run(Camera {
        projection: Projection::Orthographic {
            xmag: 0.0,
            ymag: 1.0,
        },
        ..Camera::pixel_orthographic(w, h)
    });
    assert!(s.polygons.is_empty());
    assert_eq!(s.stats.degenerate, 1);
    // Missing material.
    let mut m = mesh_of(&[&tri]);
    m.material = 7;
    let s = project(
        &scene(vec![m], vec![white()], perspective(1.0, None), w, h),
        w,
        h,
    );
    assert!(s.polygons.is_empty());
    assert_eq!(s.stats.degenerate, 1);
}

#[test]
fn plane_fit_keeps_vertex_values_on_slivers() {
    // An edge-on sliver, 700 px long and 1e-3 px wide, whose value is (y − x)/δ: a plane of
    // gradient 1000/px. The normal equations lose ~1e-5 here; the stable fit keeps ~1e-11.
    let delta = 1e-3;
    let pts = [
        (DVec2::new(0.0, 0.0), 0.0),
        (DVec2::new(500.0, 500.0), 0.0),
        (DVec2::new(250.0, 250.0 + delta), 1.0),
    ];
    let plane = Plane::fit(&pts);
    for (p, v) in pts {
        assert!(
            (plane.at(p.x, p.y) - v).abs() < 1e-9,
            "{} vs {v}",
            plane.at(p.x, p.y)
        );
    }
    // Five points of an affine function: exact to rounding.
    let f = |p: DVec2| 0.25 * p.x - 1.5 * p.y + 7.0;
    let five: Vec<(DVec2, f64)> = [
        (0.0, 0.0),
        (10.0, 1.0),
        (12.0, 9.0),
        (3.0, 14.0),
        (-4.0, 6.0),
    ]
    .iter()
    .map(|&(x, y)| (DVec2::new(x, y), f(DVec2::new(x, y))))
    .collect();
    let plane = Plane::fit(&five);
    assert!((plane.a - 0.25).abs() < 1e-14 && (plane.b + 1.5).abs() < 1e-14);
    assert!((plane.c - 7.0).abs() < 1e-12);
    // Collinear points: the constant plane through the mean.
    let line = [
        (DVec2::new(0.0, 0.0), 1.0),
        (DVec2::new(1.0, 1.0), 2.0),
        (DVec2::new(2.0, 2.0), 3.0),
    ];
    assert_eq!(
        Plane::fit(&line),
        Plane {
            a: 0.0,
            b: 0.0,
            c: 2.0
        }
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Random triangles around (and behind) a perspective camera: every emitted polygon keeps
    /// the `ScreenPolygon` invariants, its depth plane reproduces its vertex depths, and every
    /// source polygon is accounted for.
    #[test]
    fn random_triangles_keep_the_invariants(
        coords in prop::collection::vec(-5.0f32..5.0, 9 * 8),
        double in any::<bool>(),
    ) {
        let (w, h) = (64, 48);
        let mut mesh = Mesh::new(0);
        for t in coords.chunks(9) {
            mesh.push_polygon_at(&[
                Vec3::new(t[0], t[1], t[2]),
                Vec3::new(t[3], t[4], t[5]),
                Vec3::new(t[6], t[7], t[8]),
            ]);
        }
        let material = if double { double_sided(lit(Vec3::ONE)) } else { lit(Vec3::ONE) };
        let cam = perspective(0.25, Some(4.0));
        let s = project(&scene(vec![mesh], vec![material], cam, w, h), w, h);
        check_invariants(&s);
        let st = s.stats;
        prop_assert_eq!(st.triangulated, 0);
        prop_assert_eq!(
            s.polygons.len() as u64 + st.culled + st.outside_depth_range + st.degenerate,
            st.input_polygons
        );
        for p in &s.polygons {
            // A backward-stable fit reproduces the vertex depths to rounding of the plane's
            // own size: |∇z| · diameter (edge-on slivers have steep planes).
            let (lo, hi) = p.bounds();
            let size = 1.0 + p.depth.a.hypot(p.depth.b) * (hi - lo).length();
            for v in &p.vertices {
                prop_assert!((p.depth.at(v.pos.x, v.pos.y) - v.z).abs() < 1e-12 * size);
                prop_assert!(v.key < 8 * 3 || v.z == 0.0 || v.z == 1.0);
            }
        }
    }

    /// Random planar convex polygons, exactly representable (dyadic coordinates on the plane
    /// `Z = a·X + b·Y + c`), in front of and across the near plane: the least-squares depth
    /// plane is exact because projected depth is affine over a plane.
    #[test]
    fn depth_is_affine_over_planar_polygons(
        n in 3usize..9,
        a in -8i32..=8,
        b in -8i32..=8,
        c in -64i32..-32,
        center in (-64i32..64, -64i32..64),
        radius in 0.5f64..2.0,
    ) {
        let (w, h) = (64, 48);
        let grid = |t: f64| (t * 64.0).round() as f32 / 64.0;
        let pts: Vec<Vec3> = (0..n)
            .map(|k| {
                let t = k as f64 * std::f64::consts::TAU / n as f64;
                let x = grid(center.0 as f64 / 64.0 + radius * t.cos());
                let y = grid(center.1 as f64 / 64.0 + radius * t.sin());
                Vec3::new(x, y, a as f32 / 8.0 * x + b as f32 / 8.0 * y + c as f32 / 8.0)
            })
            .collect();
        let cam = perspective(0.5, Some(20.0));
        let s = project(&scene(vec![mesh_of(&[&pts])], vec![double_sided(white())], cam, w, h), w, h);
        check_invariants(&s);
        prop_assume!(s.polygons.len() == 1);
        prop_assert_eq!(s.stats.triangulated, 0);
        let p = &s.polygons[0];
        for v in &p.vertices {
            prop_assert!((p.depth.at(v.pos.x, v.pos.y) - v.z).abs() < 1e-12);
        }
    }
}

#[test]
#[ignore = "timing: projects a 200k-triangle grid and prints the time"]
fn timing_200k_triangles() {
    let n = 317; // 2 · 316² ≈ 200k triangles
    let mut mesh = Mesh::new(0);
    for j in 0..n {
        for i in 0..n {
            mesh.push_vertex(Vec3::new(
                i as f32 / n as f32 - 0.5,
                j as f32 / n as f32 - 0.5,
                -2.0,
            ));
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let k = (j * n + i) as u32;
            mesh.push_polygon(&[k, k + 1, k + n as u32 + 1]);
            mesh.push_polygon(&[k, k + n as u32 + 1, k + n as u32]);
        }
    }
    let mut mat = lit(Vec3::ONE);
    mat.double_sided = true;
    let sc = scene(
        vec![mesh],
        vec![mat],
        perspective(0.1, Some(10.0)),
        1024,
        1024,
    );
    let t = std::time::Instant::now();
    let s = project(&sc, 1024, 1024);
    eprintln!("{} polygons in {:?}", s.polygons.len(), t.elapsed());
    assert_eq!(s.polygons.len(), 2 * 316 * 316);
}
