//! Far geometry (src/geometry/project.rs, the guard band): a polygon whose vertices lie far
//! outside the image is clipped before any edge arithmetic, so every method draws the same
//! image whether those vertices are 200 px or 10¹⁹ px away, instead of losing area (at
//! 10¹⁶ px) or an edge (at 10¹⁹ px).

use glam::Vec3;
use prefilter::filter::Filter;
use prefilter::geometry::project::GUARD_BAND;
use prefilter::geometry::{ScreenScene, project};
use prefilter::imaging::LinearImage;
use prefilter::raster::Method;
use prefilter::scene::{Camera, Lighting, Material, Mesh, Scene};

const SIZE: u32 = 64;

/// A wedge: its apex in the image at pixel (12, 32), its sides the rays of slope ±¼ to the
/// right, closed `far` pixels away — so the part in the image is the same for every `far`
/// beyond the image. A grey square behind it gives the wedge's edges something to cover.
fn wedge(far: f32) -> Scene {
    let half = SIZE as f32 / 2.0;
    let apex = Vec3::new(12.0 - half, 0.0, 0.0);
    let mut wedge = Mesh::new(0);
    let a = wedge.push_vertex(apex);
    let b = wedge.push_vertex(apex + Vec3::new(far, -far / 4.0, 0.0));
    let c = wedge.push_vertex(apex + Vec3::new(far, far / 4.0, 0.0));
    wedge.push_polygon(&[a, b, c]);
    let mut back = Mesh::new(1);
    back.push_polygon_at(&[
        Vec3::new(-half, -half, -1.0),
        Vec3::new(half, -half, -1.0),
        Vec3::new(half, half, -1.0),
        Vec3::new(-half, half, -1.0),
    ]);
    Scene {
        meshes: vec![wedge, back],
        materials: vec![
            Material::unlit(Vec3::new(1.0, 0.8, 0.2)),
            Material::unlit(Vec3::splat(0.25)),
        ],
        camera: Camera::pixel_orthographic(SIZE, SIZE),
        lighting: Lighting::default(),
        background: Vec3::ZERO,
        width: SIZE,
        height: SIZE,
    }
}

fn max_difference(a: &LinearImage, b: &LinearImage) -> f32 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .map(|(p, q)| (*p - *q).abs().max_element())
        .fold(0.0, f32::max)
}

#[test]
fn far_vertices_are_clipped_to_the_guard_band() {
    for far in [1e3f32, 1e7, 1e16, 1e19, 1e30] {
        let screen: ScreenScene = project(&wedge(far), SIZE, SIZE);
        assert_eq!(screen.polygons.len(), 2, "far {far:e}");
        let (lo, hi) = (-GUARD_BAND, f64::from(SIZE) + GUARD_BAND);
        for p in &screen.polygons {
            for v in &p.vertices {
                assert!(
                    (lo..=hi).contains(&v.pos.x) && (lo..=hi).contains(&v.pos.y),
                    "far {far:e}: vertex {:?} outside the guard band",
                    v.pos
                );
            }
        }
    }
}

#[test]
fn a_wedge_draws_the_same_image_however_far_its_vertices_are() {
    let near = project(&wedge(200.0), SIZE, SIZE);
    for spec in [
        "point",
        "supersample",
        "scanline/16",
        "records",
        "records/resolve=masks",
        "priority",
        "reference/samples=64",
    ] {
        let method: Method = spec.parse().unwrap();
        for filter in [Filter::Box, Filter::Tent2] {
            let expected = method.render(&near, filter).unwrap().image;
            for far in [1e4f32, 1e8, 1e12, 1e16, 1e19, 1e30] {
                let screen = project(&wedge(far), SIZE, SIZE);
                let got = method.render(&screen, filter).unwrap().image;
                let d = max_difference(&got, &expected);
                assert!(
                    d <= 1e-5,
                    "{spec} {filter} far {far:e}: max difference {d:e}"
                );
            }
        }
    }
}

#[test]
fn neighbours_cut_by_the_guard_band_still_share_their_edge() {
    // Two triangles sharing the edge from the image's centre to a vertex 10¹² px away.
    let mut mesh = Mesh::new(0);
    let centre = mesh.push_vertex(Vec3::ZERO);
    let far = mesh.push_vertex(Vec3::new(1e12, 1e11, 0.0));
    let above = mesh.push_vertex(Vec3::new(0.0, 20.0, 0.0));
    let below = mesh.push_vertex(Vec3::new(0.0, -20.0, 0.0));
    mesh.push_polygon(&[centre, far, above]);
    mesh.push_polygon(&[centre, below, far]);
    let mut scene = wedge(200.0);
    scene.meshes = vec![mesh];
    let screen = project(&scene, SIZE, SIZE);
    assert_eq!(screen.stats.guard_clipped, 2);
    let edges = |k: usize| {
        let v = &screen.polygons[k].vertices;
        (0..v.len())
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                ((a.key.min(b.key), a.key.max(b.key)), [a.pos, b.pos])
            })
            .collect::<Vec<_>>()
    };
    let (first, second) = (edges(0), edges(1));
    let shared: Vec<_> = first
        .iter()
        .filter(|(keys, _)| second.iter().any(|(other, _)| other == keys))
        .collect();
    assert_eq!(shared.len(), 1, "{first:?}\n{second:?}");
    // The cut end is one point, bit for bit, on the band.
    let (keys, _) = shared[0];
    let ends = |edges: &[((u32, u32), [glam::DVec2; 2])]| {
        let (_, mut pos) = *edges.iter().find(|(k, _)| k == keys).unwrap();
        pos.sort_by(|a, b| a.x.total_cmp(&b.x));
        pos
    };
    assert_eq!(ends(&first), ends(&second));
    assert_eq!(ends(&first)[1].x, f64::from(SIZE) + GUARD_BAND);
}
