//! The benchmark scenes (src/scene/patterns/bench.rs): they build and project with the stated
//! polygon counts at their default sizes and scaled, nothing is degenerate, the height field
//! is one continuous surface on shared vertices with smooth depth and colour, the floating
//! objects are in front of it, and `layers-20k` has distinct depths and triangles of the
//! stated size and shape.

use std::collections::HashMap;

use prefilter::geometry::adjacency::Adjacency;
use prefilter::geometry::{ScreenScene, project};
use prefilter::scene::Scene;
use prefilter::scene::patterns::{self, bench};

fn build(name: &str, w: u32, h: u32) -> (Scene, ScreenScene) {
    let p = patterns::find(name).unwrap_or_else(|| panic!("no pattern {name}"));
    let scene = (p.build)(w, h, 0.0);
    let screen = project(&scene, w, h);
    (scene, screen)
}

/// Checks that projection dropped nothing: no culled, clipped, degenerate or split polygons.
fn assert_clean(screen: &ScreenScene, what: &str) {
    let s = &screen.stats;
    assert_eq!(
        (
            s.culled,
            s.near_clipped,
            s.outside_depth_range,
            s.degenerate,
            s.triangulated
        ),
        (0, 0, 0, 0, 0),
        "{what}: {s:?}"
    );
    assert_eq!(screen.polygons.len() as u64, s.input_polygons, "{what}");
}

#[test]
fn mesh_field_has_about_200k_triangles_at_1080p_and_scales() {
    for (w, h, lo, hi) in [
        (1920, 1080, 195_000, 205_000),
        (960, 540, 48_000, 52_500),
        (256, 256, 5_500, 6_800),
    ] {
        let (scene, screen) = build("mesh-field", w, h);
        let what = format!("mesh-field {w}x{h}");
        assert_clean(&screen, &what);
        let (nx, ny) = bench::field_grid(w, h);
        let field = &scene.meshes[0];
        assert_eq!(field.polygon_count(), 2 * (nx * ny) as usize, "{what}");
        assert_eq!(field.positions.len(), ((nx + 1) * (ny + 1)) as usize);
        assert!(
            (lo..hi).contains(&field.polygon_count()),
            "{what}: {nx}x{ny}"
        );
        assert_eq!(scene.meshes.len(), 1 + bench::FIELD_OBJECTS as usize);
        let objects = bench::FIELD_OBJECTS * bench::PYRAMID_SIDES;
        assert_eq!(
            screen.polygons.len(),
            field.polygon_count() + objects as usize
        );
        // Triangles of the field are cells of about (W·H / cells) px², halved; none tiny.
        let cell = f64::from(w) * f64::from(h)
            / f64::from(
                (nx - 2 * bench::FIELD_MARGIN_CELLS) * (ny - 2 * bench::FIELD_MARGIN_CELLS),
            );
        for p in &screen.polygons {
            assert_eq!(p.vertices.len(), 3, "{what}");
            let a = p.area();
            if p.surface == 0 {
                assert!(
                    (a - cell / 2.0).abs() < 0.05 * cell,
                    "{what}: area {a} vs {cell}/2"
                );
            } else {
                assert!(a > 0.1, "{what}: object triangle of {a} px²");
            }
        }
    }
}

#[test]
fn mesh_field_is_continuous_smooth_and_objects_float_in_front() {
    let (w, h) = bench::FIELD_SIZE;
    let mut steps = (0.0f64, 0.0f32);
    let mut colors = (glam::Vec3::MAX, glam::Vec3::MIN);
    let (scene, screen) = build("mesh-field", w, h);
    // Every edge of the field is shared by exactly two of its triangles, except those on
    // the outer border of the grid (off screen, by the margin).
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    let mut z_field = (f64::MAX, f64::MIN);
    let mut z_objects = f64::MIN;
    for p in &screen.polygons {
        let n = p.vertices.len();
        for k in 0..n {
            let (a, b) = (p.vertices[k], p.vertices[(k + 1) % n]);
            if p.surface == 0 {
                *edges
                    .entry((a.key.min(b.key), a.key.max(b.key)))
                    .or_default() += 1;
                z_field = (z_field.0.min(a.z), z_field.1.max(a.z));
                // Smooth per-vertex depth and colour: neighbours differ little.
                steps.0 = steps.0.max((a.z - b.z).abs());
                steps.1 = steps.1.max((a.color - b.color).abs().max_element());
                colors = (colors.0.min(a.color), colors.1.max(a.color));
            } else {
                z_objects = z_objects.max(a.z);
            }
        }
    }
    // Smooth: the largest change along one edge is a small part of the range over the field.
    let depth_range = z_field.1 - z_field.0;
    let color_range = (colors.1 - colors.0).max_element();
    println!(
        "largest step along an edge: depth {} of {depth_range}, colour {} of {color_range}",
        steps.0, steps.1
    );
    assert!(steps.0 < 0.04 * depth_range, "{steps:?}");
    assert!(steps.1 < 0.1 * color_range, "{steps:?}");
    let (nx, ny) = bench::field_grid(w, h);
    let border = 2 * (nx + ny) as usize;
    let shared = edges.values().filter(|&&c| c == 2).count();
    assert_eq!(edges.values().filter(|&&c| c == 1).count(), border);
    assert_eq!(shared, edges.len() - border);
    assert!(edges.values().all(|&c| c <= 2));
    // Depth really varies over the field, and colour with it.
    assert!(z_field.1 - z_field.0 > 0.02, "{z_field:?}");
    assert!(
        z_objects < z_field.0,
        "objects at {z_objects}, field from {}",
        z_field.0
    );
    // Lit: the field's vertex normals are unit and shading varies.
    let normals = scene.meshes[0].normals.as_ref().expect("vertex normals");
    assert!(normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
    let lum: Vec<f32> = screen
        .polygons
        .iter()
        .filter(|p| p.surface == 0)
        .map(|p| p.vertices[0].color.element_sum())
        .collect();
    let (lo, hi) = lum
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &l| (a.min(l), b.max(l)));
    assert!(hi - lo > 0.5, "shading range {lo}..{hi}");
}

#[test]
fn faceted_field_is_mesh_field_with_one_colour_per_face_and_every_edge_a_crease() {
    let (w, h) = (480, 270);
    let (_, smooth) = build("mesh-field", w, h);
    let (_, faceted) = build("faceted-field", w, h);
    assert_clean(&faceted, "faceted-field");
    assert_eq!(faceted.polygons.len(), smooth.polygons.len());
    let adjacency = Adjacency::build(&faceted);
    for (f, s) in faceted.polygons.iter().zip(&smooth.polygons) {
        // The same triangles in the same places.
        let points = |p: &prefilter::geometry::ScreenPolygon| -> Vec<_> {
            p.vertices.iter().map(|v| (v.pos, v.z)).collect()
        };
        assert_eq!(points(f), points(s));
        if f.surface != 0 {
            continue;
        }
        // One colour per face, and no neighbour across any edge: every edge is a crease.
        let c = f.vertices[0].color;
        assert!(f.vertices.iter().all(|v| v.color == c), "{:?}", f.vertices);
        assert!(f.color.is_constant());
        let id = f.id;
        assert!(
            (0..3).all(|e| adjacency.neighbour(id, e).is_none()),
            "polygon {id} keeps a neighbour"
        );
    }
    // The smooth field keeps its neighbours (all but the off-screen border).
    let smooth_adjacency = Adjacency::build(&smooth);
    let open = smooth
        .polygons
        .iter()
        .filter(|p| p.surface == 0)
        .flat_map(|p| (0..3).map(move |e| (p.id, e)))
        .filter(|&(id, e)| smooth_adjacency.neighbour(id, e).is_none())
        .count();
    let (nx, ny) = bench::field_grid(w, h);
    assert_eq!(open, 2 * (nx + ny) as usize);
}

#[test]
fn layers_20k_has_20000_distinct_layers_of_the_stated_size() {
    for (w, h, n) in [(1024, 1024, 20_000), (512, 512, 5_000), (300, 200, 1_144)] {
        assert_eq!(bench::layers_count(w, h), n);
        let (scene, screen) = build("layers-20k", w, h);
        let what = format!("layers-20k {w}x{h}");
        assert_clean(&screen, &what);
        assert_eq!(screen.polygons.len(), n, "{what}");
        assert_eq!(scene.meshes.len(), n, "{what}: one surface each");
        let mut depths: Vec<f64> = Vec::with_capacity(n);
        let (d0, d1) = bench::LAYER_DIAMETER_PX;
        for p in &screen.polygons {
            assert_eq!(p.vertices.len(), 3);
            let z = p.vertices[0].z;
            // Flat: one depth, one colour.
            assert!(p.vertices.iter().all(|v| (v.z - z).abs() < 1e-6));
            assert!(
                p.color.is_constant() || p.vertices.iter().all(|v| v.color == p.vertices[0].color)
            );
            depths.push(z);
            let pts = p.point_vec();
            let side = |i: usize| (pts[i] - pts[(i + 1) % 3]).length();
            let longest = (0..3).map(side).fold(0.0, f64::max);
            // Inscribed in a circle of diameter d ∈ [3, 40] with every arc ≤ 2π/3 + 0.9.
            assert!(
                longest <= d1 + 1e-3 && longest >= d0 * 0.86,
                "{what}: side {longest}"
            );
            for i in 0..3 {
                let (u, v) = (pts[(i + 1) % 3] - pts[i], pts[(i + 2) % 3] - pts[i]);
                let angle = u.angle_to(v).abs();
                assert!(angle > 0.59, "{what}: angle {angle}");
            }
        }
        let mut sorted = depths.clone();
        sorted.sort_by(f64::total_cmp);
        let min_gap = sorted
            .windows(2)
            .map(|p| p[1] - p[0])
            .fold(f64::MAX, f64::min);
        assert!(
            min_gap > 0.5 * 0.96 / n as f64,
            "{what}: depth gap {min_gap}"
        );
        assert!(sorted[0] > 0.02 - 1e-6 && sorted[n - 1] < 0.98 + 1e-6);
        // Depth order is unrelated to drawing order: about half of consecutive pairs rise.
        let rising = depths.windows(2).filter(|p| p[1] > p[0]).count();
        assert!(
            (rising as f64 / n as f64 - 0.5).abs() < 0.05,
            "{what}: {rising}"
        );
    }
}

/// CPU time of the calling thread, from `/proc/thread-self/schedstat` (Linux), so that the
/// figures do not depend on how busy the machine is; `None` elsewhere.
fn thread_cpu() -> Option<std::time::Duration> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = s.split_whitespace().next()?.parse().ok()?;
    Some(std::time::Duration::from_nanos(ns))
}

/// The benchmark ratios, single-threaded CPU time (best of `runs`) per method and scene, with
/// the phases of records and its bytes per pixel. Slow (tens of seconds): run with
/// `cargo test --release --test bench_scenes -- --ignored --nocapture`.
#[test]
#[ignore = "measurement for the report: tens of seconds"]
fn measure_method_ratios() {
    use prefilter::filter::Filter;
    use prefilter::raster::Method;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    // Best of `runs` measurements, each of enough renders to take at least 200 ms (the CPU
    // clock advances in scheduler ticks).
    let time = |s: &ScreenScene,
                render: &(dyn Fn(&ScreenScene) -> prefilter::raster::Rendered + Sync),
                runs: usize| {
        pool.install(|| {
            let start = std::time::Instant::now();
            let stats = render(s).stats;
            let reps = (0.2 / start.elapsed().as_secs_f64())
                .ceil()
                .clamp(1.0, 1000.0) as usize;
            let mut best = f64::MAX;
            for _ in 0..runs {
                let t0 = thread_cpu().expect("schedstat");
                for _ in 0..reps {
                    std::hint::black_box(render(s));
                }
                let dt = (thread_cpu().unwrap() - t0).as_secs_f64() * 1e3 / reps as f64;
                best = best.min(dt);
            }
            (best, stats)
        })
    };
    for (name, w, h, methods) in [
        (
            "mesh-field",
            1920,
            1080,
            &["point", "supersample/4", "records", "priority"][..],
        ),
        (
            "layers-20k",
            1024,
            1024,
            &["point", "supersample/4", "records", "priority"][..],
        ),
        (
            "crow-parabolas",
            1024,
            1024,
            &["point", "supersample/4", "records", "priority", "scanline"][..],
        ),
        (
            "rounded-cube",
            256,
            256,
            &["point", "supersample/4", "records", "priority", "scanline"][..],
        ),
    ] {
        let (_, s) = build(name, w, h);
        let (single, _) = time(
            &s,
            &|s| {
                Method::Point
                    .render_banded(s, Filter::Box, u32::MAX)
                    .unwrap()
            },
            3,
        );
        let (point, _) = time(&s, &|s| Method::Point.render(s, Filter::Box).unwrap(), 3);
        println!("{name} {w}x{h}: point {point:.1} ms CPU (one band: {single:.1} ms)");
        for spec in &methods[1..] {
            let m: Method = spec.parse().unwrap();
            let runs = if *spec == "scanline" { 1 } else { 3 };
            let (t, stats) = time(&s, &|s| m.render(s, Filter::Box).unwrap(), runs);
            let phases: Vec<String> = stats
                .phases
                .iter()
                .map(|p| format!("{} {:.1}", p.name, p.time.as_secs_f64() * 1e3))
                .collect();
            println!(
                "  {spec}: {t:.1} ms = {:.2}x point, {:.1} B/px, phases [{}]",
                t / point,
                stats.bytes_per_pixel,
                phases.join(", ")
            );
        }
    }
}
