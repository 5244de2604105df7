//! Two stress scenes rendered: a field of tiny triangles, whose image must keep their
//! weighted area (Crow Fig. 13: the sum of edge terms is the weighted area), and the same
//! primitive instanced many times over, whose image must be the single winning copy's.
//!
//! - **Tiny triangles.** Triangles of 1e-4 px², each inside its own cell of a grid finer than
//!   the pixels (so none overlaps another), at distinct depths over black. The box and tent2
//!   filters sum to one over the pixel centres, so the image's energy is exactly
//!   `Σ area · (r + g + b)`, computed here from the vertices. Cells of ¼ px put 16 of them in
//!   each box footprint and 64 in each tent2 footprint: more than `K`.
//! - **Instanced duplicates.** Copies of one quad, each its own mesh, all in the same place at
//!   the same depth: copies of one mesh of two triangles sharing the diagonal, which tie in
//!   full and must draw as one copy; and copies of one polygon of their own colours, which the
//!   tie policy orders, so that one copy is in front everywhere and the image is that copy's
//!   alone. The interpenetration search counts the copies as duplicates and searches the quad
//!   once (its linear time is measured in `docs/performance.md`, not asserted).
//!
//! Where the records overflow `K`, their tail is held to the same images: the tiny
//! triangles' weighted area, the copies drawn as one.

use glam::{DVec2, Vec3};
use prefilter::filter::Filter;
use prefilter::geometry::tagging::{PolygonShapes, TagOptions};
use prefilter::geometry::{ScreenScene, clip, project, project_prepared};
use prefilter::imaging::LinearImage;
use prefilter::raster::ties::tie_order;
use prefilter::raster::{Method, Rendered};
use prefilter::rng::unit_hash;
use prefilter::scene::Scene;
use prefilter::scene::patterns::{add_flat_mesh, flat_scene, push_pixel_polygon};

/// Area of each tiny triangle, px².
const TINY_AREA: f64 = 1e-4;

/// A `size × size` field of tiny triangles, one in each `1/cells_per_px`-pixel cell of the
/// image away from a 2-pixel margin, placed and turned at random inside its cell, each its own
/// unlit mesh of its own colour (channels in `[0.02, 0.98]`) and depth.
fn tiny_field(size: u32, cells_per_px: u32) -> Scene {
    let mut scene = flat_scene(size, size, Vec3::ZERO);
    let cell = 1.0 / f64::from(cells_per_px);
    let side = (2.0 * TINY_AREA).sqrt();
    let n = (size - 4) * cells_per_px;
    for j in 0..n {
        for i in 0..n {
            let k = u64::from(j * n + i);
            let r = |m: u64| unit_hash((k << 3) + m + 0x7117_0000_0000);
            // Corner at c, legs a and a⊥ of length `side`: within `side · √2` of c, so a
            // corner at least that far inside the cell keeps the triangle in it.
            let room = cell - 2.0 * side * std::f64::consts::SQRT_2;
            let c = DVec2::new(f64::from(i), f64::from(j)) * cell
                + DVec2::splat(2.0 + side * std::f64::consts::SQRT_2)
                + DVec2::new(r(0), r(1)) * room;
            let a = DVec2::from_angle(r(2) * std::f64::consts::TAU) * side;
            let channel = |m: u64| (0.02 + 0.96 * r(m)) as f32;
            let mesh = add_flat_mesh(&mut scene, Vec3::new(channel(3), channel(4), channel(5)));
            let z = 0.05 + 0.9 * r(6);
            assert!(push_pixel_polygon(
                &mut scene,
                mesh,
                &[c, c + a, c + a.perp()],
                |_| z
            ));
        }
    }
    scene
}

/// The analytic energy of a flat screen scene over black: `Σ area · (r + g + b)`.
fn analytic_energy(screen: &ScreenScene) -> f64 {
    screen
        .polygons
        .iter()
        .map(|p| {
            let pts = p.point_vec();
            let c = p.vertices[0].color;
            clip::signed_area(&pts).abs() * (f64::from(c.x) + f64::from(c.y) + f64::from(c.z))
        })
        .sum()
}

fn total(image: &LinearImage) -> f64 {
    image
        .pixels
        .iter()
        .map(|c| f64::from(c.x) + f64::from(c.y) + f64::from(c.z))
        .sum()
}

fn run(spec: &str, screen: &ScreenScene, filter: Filter) -> Rendered {
    spec.parse::<Method>()
        .unwrap_or_else(|e| panic!("{e}"))
        .render(screen, filter)
        .unwrap()
}

/// The relative energy error of `spec` on the field.
fn energy_error(spec: &str, screen: &ScreenScene, filter: Filter) -> (f64, Rendered) {
    let want = analytic_energy(screen);
    let r = run(spec, screen, filter);
    ((total(&r.image) - want) / want, r)
}

#[test]
fn a_field_of_tiny_triangles_keeps_its_weighted_area_where_records_hold_every_fragment() {
    // 62² px of cells of ¼ px: 61,504 triangles, 16 per box footprint, 64 per tent2 one.
    let scene = tiny_field(64, 4);
    let screen = project(&scene, 64, 64);
    assert_eq!(screen.polygons.len(), 60 * 60 * 16);
    println!(
        "{:8} {:36} {:>12} {:>10}",
        "filter", "spec", "energy err", "overflows"
    );
    for (filter, depth) in [(Filter::Box, 16), (Filter::Tent2, 64)] {
        // Records that keep every fragment exactly: each triangle keeps its exact F.
        let spec = format!("records/k={depth}");
        let (err, r) = energy_error(&spec, &screen, filter);
        println!("{filter:8} {spec:36} {err:12.2e} {:>10}", r.stats.overflows);
        assert_eq!(r.stats.overflows, 0, "{spec}: records overflowed");
        assert!(r.stats.fragments >= screen.polygons.len() as u64);
        assert!(err.abs() < 1e-6, "{filter} {spec}: energy {err:e}");
        // The reference, exact where polygons are layered.
        let (err, _) = energy_error("reference", &screen, filter);
        println!("{filter:8} {:36} {err:12.2e}", "reference");
        assert!(err.abs() < 1e-6, "{filter} reference: energy {err:e}");
        // Point sampling sees almost none of them (the aliasing the field is built to show).
        let (err, _) = energy_error("point", &screen, filter);
        println!("{filter:8} {:36} {err:12.2e}", "point");
        assert!(err < -0.9, "{filter} point: energy {err:e}");
    }
}

#[test]
fn a_field_of_tiny_triangles_deeper_than_k_keeps_its_weighted_area() {
    // Where the records overflow, the tail must keep each folded fragment's exact F: energy
    // within 1e-3 for every spec, K = 2 included.
    let scene = tiny_field(64, 4);
    let screen = project(&scene, 64, 64);
    for filter in [Filter::Box, Filter::Tent2] {
        for spec in ["records", "records/k=2", "records/resolve=masks"] {
            let (err, r) = energy_error(spec, &screen, filter);
            println!("{filter:8} {spec:36} {err:12.2e} {:>10}", r.stats.overflows);
            assert!(
                r.stats.overflows > 0,
                "{spec}: {filter} footprints hold more than K"
            );
            assert!(err.abs() < 1e-3, "{filter} {spec}: energy {err:e}");
        }
    }
}

/// The quad the duplicates are made of, pixel coordinates.
const QUAD: [DVec2; 4] = [
    DVec2::new(17.3, 21.6),
    DVec2::new(77.2, 18.1),
    DVec2::new(72.9, 79.4),
    DVec2::new(23.5, 70.8),
];

/// `copies` instances of one mesh, the quad as two triangles sharing its diagonal, all in the
/// same place at depth 0.5 and of one colour, at 96².
fn instanced_mesh(copies: usize) -> Scene {
    let mut scene = flat_scene(96, 96, Vec3::ZERO);
    for _ in 0..copies {
        let mesh = add_flat_mesh(&mut scene, Vec3::new(0.9, 0.55, 0.3));
        assert!(push_pixel_polygon(
            &mut scene,
            mesh,
            &[QUAD[0], QUAD[1], QUAD[2]],
            |_| 0.5
        ));
        assert!(push_pixel_polygon(
            &mut scene,
            mesh,
            &[QUAD[0], QUAD[2], QUAD[3]],
            |_| 0.5
        ));
    }
    scene
}

/// `copies` instances of the quad as one polygon, in the same place at depth 0.5, each copy
/// its own mesh of its own colour, at 96².
fn instanced_colours(copies: usize) -> Scene {
    let mut scene = flat_scene(96, 96, Vec3::ZERO);
    for k in 0..copies as u64 {
        let channel = |m: u64| (0.02 + 0.96 * unit_hash((k << 2) + m + 0x1257_0000)) as f32;
        let mesh = add_flat_mesh(&mut scene, Vec3::new(channel(0), channel(1), channel(2)));
        assert!(push_pixel_polygon(&mut scene, mesh, &QUAD, |_| 0.5));
    }
    scene
}

/// The largest channel difference between two images.
fn max_diff(a: &LinearImage, b: &LinearImage) -> f32 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0f32, f32::max)
}

/// Renders `many` and `alone` with every spec and filter and asserts the images agree.
fn assert_draws_as(many: &ScreenScene, alone: &ScreenScene, specs: &[&str]) {
    for filter in [Filter::Box, Filter::Tent2] {
        for spec in specs {
            let a = run(spec, many, filter);
            let b = run(spec, alone, filter);
            let diff = max_diff(&a.image, &b.image);
            println!(
                "{filter:8} {spec:28} max |copies − one| {diff:.2e}, fragments {} vs {}",
                a.stats.fragments, b.stats.fragments
            );
            assert!(diff <= 1e-6, "{filter} {spec}: {diff:e}");
        }
    }
}

/// The scene of mesh `k` of `scene` alone.
fn mesh_alone(scene: &Scene, k: usize) -> Scene {
    let mut alone = flat_scene(scene.width, scene.height, scene.background);
    alone
        .materials
        .push(scene.materials[scene.meshes[k].material]);
    let mut mesh = scene.meshes[k].clone();
    mesh.material = 0;
    alone.meshes.push(mesh);
    alone
}

/// The specs held to the duplicates' images (the records' ones where a record holds fewer
/// copies than `K`, or the tie order separates them).
const SPECS: [&str; 2] = ["point", "supersample/4"];

/// Records specs whose records overflow with the copies.
const RECORDS_SPECS: [&str; 3] = ["records", "records/resolve=masks", "records/k=2"];

#[test]
fn instanced_meshes_draw_as_one_copy_and_are_searched_once() {
    let copies = 2_000;
    let scene = instanced_mesh(copies);
    let many = project_prepared(&scene, 96, 96, true);
    assert_eq!(many.polygons.len(), 2 * copies);
    // The counters: every triangle after the first copy's is a duplicate the search skips.
    let shapes = PolygonShapes::gather(&many, &TagOptions::DEFAULT);
    assert_eq!(shapes.duplicates, 2 * (copies - 1));
    // Identical copies tie in full (step 3 of the tie order): any one in front draws the
    // same image, the first copy's.
    let one = project_prepared(&mesh_alone(&scene, 0), 96, 96, true);
    assert_eq!(
        PolygonShapes::gather(&one, &TagOptions::DEFAULT).duplicates,
        0
    );
    assert_draws_as(&many, &one, &SPECS);
    // The reference on fewer copies (it layers every copy at an edge pixel).
    let few = project_prepared(&instanced_mesh(50), 96, 96, true);
    assert_draws_as(&few, &one, &["reference"]);
}

#[test]
fn instanced_copies_of_their_own_colours_draw_as_the_copy_the_tie_policy_puts_in_front() {
    let copies = 2_000;
    let scene = instanced_colours(copies);
    let many = project_prepared(&scene, 96, 96, true);
    assert_eq!(many.polygons.len(), copies);
    let shapes = PolygonShapes::gather(&many, &TagOptions::DEFAULT);
    assert_eq!(shapes.duplicates, copies - 1);
    // Same geometry, other colours: the tie order puts one copy in front everywhere.
    let winner = (0..copies)
        .min_by(|&a, &b| tie_order(&many.polygons[a], &many.polygons[b]))
        .unwrap();
    let one = project_prepared(&mesh_alone(&scene, winner), 96, 96, true);
    assert_draws_as(&many, &one, &SPECS);
    // The geometric resolve keeps the winner's fragment first and clips the rest behind it.
    assert_draws_as(&many, &one, &["records"]);
}

#[test]
fn the_reference_puts_the_copy_the_tie_policy_puts_in_front() {
    let few_scene = instanced_colours(50);
    let few = project_prepared(&few_scene, 96, 96, true);
    let winner = (0..50)
        .min_by(|&a, &b| tie_order(&few.polygons[a], &few.polygons[b]))
        .unwrap();
    let one = project_prepared(&mesh_alone(&few_scene, winner), 96, 96, true);
    assert_draws_as(&few, &one, &["reference"]);
}

#[test]
fn duplicates_overflowing_the_records_draw_as_one_copy() {
    let copies = 2_000;
    let scene = instanced_mesh(copies);
    let many = project_prepared(&scene, 96, 96, true);
    let one = project_prepared(&mesh_alone(&scene, 0), 96, 96, true);
    assert_draws_as(&many, &one, &RECORDS_SPECS);
    let scene = instanced_colours(copies);
    let many = project_prepared(&scene, 96, 96, true);
    let winner = (0..copies)
        .min_by(|&a, &b| tie_order(&many.polygons[a], &many.polygons[b]))
        .unwrap();
    let one = project_prepared(&mesh_alone(&scene, winner), 96, 96, true);
    assert_draws_as(&many, &one, &RECORDS_SPECS);
}
