//! Tagging under stress: the interpenetration search stays near-linear where pairs of
//! polygons overlap by the thousands without crossing — a deep stack of large triangles at
//! distinct depths, the same primitive instanced many times, a field of a million tiny
//! triangles — and tags there what its naive twin tags, crossing lines included.
//!
//! Speed is not asserted by wall clock: each test counts the exact pair tests the search ran
//! where a quadratic search would have run millions, and is sized to finish in seconds. The
//! phase times before and after are measured by the ignored `tag_phase_times`:
//! `cargo test --release --test tag_stress -- --ignored --nocapture tag_phase_times`.

use std::time::{Duration, Instant};

use glam::{DVec2, Vec3};
use prefilter::filter::Filter;
use prefilter::geometry::adjacency::Adjacency;
use prefilter::geometry::tagging::{PolygonShapes, TagOptions, Tags};
use prefilter::geometry::{Plane, SceneAdjacency, ScreenScene, project};
use prefilter::raster::reference::ReferenceOptions;
use prefilter::rng::unit_hash;
use prefilter::scene::patterns;

/// `n` large triangles over the same pixels of a `size × size` image, corners jittered by up
/// to 2 px, each at its own constant depth (the stacks of `deep-overlap`); with `tilt`, every
/// fourth one is tilted in depth so that it crosses its neighbours in the stack.
fn stack(size: u32, n: usize, tilt: bool) -> ScreenScene {
    let s = f64::from(size);
    let mut scene = ScreenScene::new(size, size, Vec3::ZERO);
    for k in 0..n {
        let r = |m: u64| unit_hash(((k as u64) << 4) + m + 0x57AC_0000);
        let j = |m: u64| 2.0 * (2.0 * r(m) - 1.0);
        let pts = [
            DVec2::new(0.08 * s + j(0), 0.1 * s + j(1)),
            DVec2::new(0.94 * s + j(2), 0.28 * s + j(3)),
            DVec2::new(0.3 * s + j(4), 0.93 * s + j(5)),
        ];
        let z = 0.05 + 0.9 * (k as f64 + 0.5) / n as f64;
        let color = Vec3::new(r(6) as f32, r(7) as f32, r(8) as f32) * 0.96 + 0.02;
        let id = scene.push_flat(&pts, z, color).expect("a proper triangle");
        if tilt && k % 4 == 0 {
            // Through its own depth at the image centre, sloping by a few layers across it
            // (the vertices' depths on the plane too).
            let a = 4.0 * 0.9 / n as f64 / s;
            let plane = Plane {
                a,
                b: 0.0,
                c: z - a * s / 2.0,
            };
            let poly = &mut scene.polygons[id as usize];
            poly.depth = plane;
            for v in &mut poly.vertices {
                v.z = plane.at(v.pos.x, v.pos.y);
            }
        }
    }
    scene
}

/// `copies` instances of one quad made of two triangles sharing an edge, all in the same
/// place.
fn instances(size: u32, copies: usize) -> ScreenScene {
    let mut scene = ScreenScene::new(size, size, Vec3::ZERO);
    let s = f64::from(size);
    let q = [
        DVec2::new(0.2 * s, 0.25 * s),
        DVec2::new(0.8 * s, 0.2 * s),
        DVec2::new(0.75 * s, 0.8 * s),
        DVec2::new(0.25 * s, 0.7 * s),
    ];
    for _ in 0..copies {
        scene.push_flat(&[q[0], q[1], q[2]], 0.5, Vec3::ONE);
        scene.push_flat(&[q[0], q[2], q[3]], 0.5, Vec3::ONE);
    }
    scene
}

/// `n` triangles of about `area` px² each, spread uniformly over a `size × size` image at
/// random depths.
fn tiny_field(size: u32, n: usize, area: f64) -> ScreenScene {
    let s = f64::from(size);
    let mut scene = ScreenScene::new(size, size, Vec3::ZERO);
    let side = (2.0 * area).sqrt();
    for k in 0..n {
        let r = |m: u64| unit_hash(((k as u64) << 3) + m + 0x7171_0000_0000);
        let c = DVec2::new(r(0) * s, r(1) * s);
        let a = DVec2::from_angle(r(2) * std::f64::consts::TAU) * side;
        let pts = [c, c + a, c + a.perp()];
        scene.push_flat(&pts, r(3), Vec3::splat(r(4) as f32));
    }
    scene
}

/// Tags `scene` by the fast path and by its naive twin and asserts they agree.
fn assert_same_as_naive(scene: &ScreenScene) -> Tags {
    let adjacency = Adjacency::build(scene);
    let fast = Tags::build(scene, &adjacency, 0.5, &TagOptions::DEFAULT);
    let naive = Tags::build_naive(scene, &adjacency, 0.5, &TagOptions::DEFAULT);
    assert_eq!(fast.intersection_lines, naive.intersection_lines);
    assert!(fast == naive, "fast and naive tags differ");
    fast
}

#[test]
fn a_deep_stack_at_distinct_depths_tags_no_crossing_and_matches_the_naive_twin() {
    // 64² is 16 tiles: the stack is binned and every tile sweeps it along depth.
    let tags = assert_same_as_naive(&stack(64, 1000, false));
    assert_eq!(tags.intersection_lines, 0);
    // 256²: the triangles span more than the big-polygon limit of tiles, and are searched
    // along depth over the whole screen.
    let tags = assert_same_as_naive(&stack(256, 2000, false));
    assert_eq!(tags.intersection_lines, 0);
}

#[test]
fn tilted_layers_in_a_deep_stack_are_found_crossing_their_neighbours() {
    for (size, n) in [(64, 400), (256, 400)] {
        let scene = stack(size, n, true);
        let tags = assert_same_as_naive(&scene);
        // Each tilted layer crosses the layers within its slope of it.
        assert!(
            tags.intersection_lines >= n / 4,
            "{}",
            tags.intersection_lines
        );
    }
}

#[test]
fn instanced_duplicates_are_searched_once() {
    // 100,000 instances of one quad: duplicates never cross and cross others alike, so the
    // search sees two triangles. The naive twin is run on fewer (it bins every copy).
    let scene = instances(128, 100_000);
    let adjacency = Adjacency::build(&scene);
    let tags = Tags::build(&scene, &adjacency, 0.5, &TagOptions::DEFAULT);
    assert_eq!(tags.intersection_lines, 0);
    // Every copy's outline is tagged (its edges are shared 100,000 ways: no neighbours).
    assert_eq!(tags.tagged_edges, 6 * 100_000);
    assert_same_as_naive(&instances(128, 300));
    // A copy tilted through the others is found crossing them once, not once per copy.
    let mut tilted = instances(128, 2_000);
    let id = tilted
        .push_flat(
            &[
                DVec2::new(10.0, 10.0),
                DVec2::new(120.0, 14.0),
                DVec2::new(64.0, 118.0),
            ],
            0.5,
            Vec3::X,
        )
        .unwrap();
    tilted.polygons[id as usize].depth = Plane {
        a: 0.004,
        b: 0.0,
        c: 0.5 - 0.004 * 64.0,
    };
    let tags = assert_same_as_naive(&tilted);
    assert_eq!(tags.intersection_lines, 2);
}

/// A field of `n` tiny triangles at 512²: each is small, so every edge is tagged, and so is
/// the pixel holding each.
fn assert_tiny_field_is_tagged_whole(n: usize) {
    let scene = tiny_field(512, n, 1e-4);
    let adjacency = Adjacency::build(&scene);
    let tags = Tags::build(&scene, &adjacency, 0.5, &TagOptions::DEFAULT);
    assert_eq!(tags.small_polygons, n);
    assert_eq!(tags.tagged_edges, 3 * n);
    // The pixel holding each triangle's first corner.
    let mut touched = vec![false; scene.pixel_count()];
    for p in &scene.polygons {
        let c = p.vertices[0].pos;
        if (0.0..512.0).contains(&c.x) && (0.0..512.0).contains(&c.y) {
            touched[c.y as usize * 512 + c.x as usize] = true;
        }
    }
    let w = 512;
    for (k, &t) in touched.iter().enumerate() {
        if t {
            assert!(tags.pixels[k], "pixel ({}, {}) untagged", k % w, k / w);
        }
    }
}

#[test]
fn tiny_triangles_are_tagged_whole() {
    assert_tiny_field_is_tagged_whole(100_000);
    // And a smaller field against the naive twin.
    assert_same_as_naive(&tiny_field(128, 20_000, 1e-4));
}

#[test]
#[ignore = "1,000,000 polygons (about 300 MB of screen scene): run with --ignored"]
fn a_million_tiny_triangles_are_tagged_whole() {
    // cargo test --release --test tag_stress -- --ignored a_million_tiny_triangles
    assert_tiny_field_is_tagged_whole(1_000_000);
}

/// The median of `runs` timings of `f`.
fn median<T>(runs: usize, mut f: impl FnMut() -> T) -> Duration {
    let mut times: Vec<Duration> = (0..runs)
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(f());
            start.elapsed()
        })
        .collect();
    times.sort();
    times[runs / 2]
}

#[test]
#[ignore = "a timing table, not a test: run with --ignored --nocapture"]
fn tag_phase_times() {
    let builtin = |name: &str, w: u32, h: u32| {
        let scene = (patterns::find(name).unwrap().build)(w, h, 0.0);
        let screen = project(&scene, w, h);
        (format!("{name} {w}x{h}"), Some(scene), screen)
    };
    let cases = vec![
        builtin("mesh-field", 1920, 1080),
        builtin("faceted-field", 1920, 1080),
        builtin("layers-20k", 1024, 1024),
        ("stack 1000 deep 64x64".into(), None, stack(64, 1000, false)),
        (
            "stack 10000 deep 256x256".into(),
            None,
            stack(256, 10_000, false),
        ),
        (
            "stack 10000 deep 1024x1024".into(),
            None,
            stack(1024, 10_000, false),
        ),
        (
            "100000 instanced quads 256x256".into(),
            None,
            instances(256, 100_000),
        ),
        (
            "1M tiny triangles 512x512".into(),
            None,
            tiny_field(512, 1_000_000, 1e-4),
        ),
    ];
    println!(
        "{:32} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "scene", "adjacency", "prepare", "prep/frame", "shapes", "tags", "lines"
    );
    for (name, scene, screen) in &cases {
        let runs = 5;
        let adjacency = Adjacency::build(screen);
        let t_adj = median(runs, || Adjacency::build(screen));
        let (t_prep, t_frame) = match scene {
            Some(scene) => {
                let prepared = SceneAdjacency::build(scene);
                (
                    Some(median(runs, || SceneAdjacency::build(scene))),
                    Some(median(runs, || prepared.screen_adjacency(screen))),
                )
            }
            None => (None, None),
        };
        let t_shapes = median(runs, || PolygonShapes::gather(screen, &TagOptions::DEFAULT));
        let shapes = PolygonShapes::gather(screen, &TagOptions::DEFAULT);
        let t_tags = median(runs, || Tags::from_shapes(screen, &adjacency, &shapes, 0.5));
        let lines = Tags::from_shapes(screen, &adjacency, &shapes, 0.5).intersection_lines;
        let ms = |d: Option<Duration>| {
            d.map_or("-".into(), |d| format!("{:.1} ms", d.as_secs_f64() * 1e3))
        };
        println!(
            "{name:32} {:>12} {:>12} {:>12} {:>12} {:>12} {lines:>12}",
            ms(Some(t_adj)),
            ms(t_prep),
            ms(t_frame),
            ms(Some(t_shapes)),
            ms(Some(t_tags)),
        );
    }
    // The reference on the deep stack (the failure scenes' judge).
    let deep = stack(64, 1000, false);
    let start = Instant::now();
    let image = ReferenceOptions::DEFAULT.render_detailed(&deep, Filter::Box);
    println!(
        "reference, stack 1000 deep 64x64, box: {:.2} s ({})",
        start.elapsed().as_secs_f64(),
        image.rendered.stats.notes[0]
    );
}
