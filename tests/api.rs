//! The public library API. Rendering refuses every bad input with a typed error before it
//! draws: knobs outside their documented ranges, image sizes, and screen scenes that break the
//! methods' invariants; no input reaches a panic (a property test throws random scenes and
//! knobs at every method). Scenes of one's own: the world-scene builder, and indexed 2-D
//! triangles whose shared edges stay shared (untagged).

use glam::{DVec2, Vec3};
use prefilter::coverage::CoverageMode;
use prefilter::filter::Filter;
use prefilter::geometry::ScreenScene;
use prefilter::geometry::adjacency::Adjacency;
use prefilter::geometry::project_prepared;
use prefilter::raster::priority::PriorityOptions;
use prefilter::raster::records::RecordsOptions;
use prefilter::raster::reference::ReferenceOptions;
use prefilter::raster::scanline::ScanlineOptions;
use prefilter::raster::supersample::{DownFilter, SamplePattern, SupersampleOptions};
use prefilter::raster::{MAX_PIXELS, Method, RenderError};
use prefilter::scene::{Material, Mesh, Scene};
use proptest::prelude::*;

/// A small scene every method renders: two overlapping triangles.
fn scene() -> ScreenScene {
    let v = DVec2::new;
    let mut s = ScreenScene::new(12, 10, Vec3::ZERO);
    s.push_flat(&[v(1.0, 1.0), v(11.0, 2.0), v(3.0, 9.0)], 0.5, Vec3::ONE)
        .unwrap();
    s.push_flat(&[v(6.0, 0.5), v(10.5, 8.0), v(2.0, 7.5)], 0.3, Vec3::X)
        .unwrap();
    s
}

fn records(edit: impl FnOnce(&mut RecordsOptions)) -> Method {
    let mut o = RecordsOptions::DEFAULT;
    edit(&mut o);
    Method::Records(o)
}

/// Every knob outside its range, with the words the error must contain.
fn bad_knobs() -> Vec<(Method, &'static str)> {
    let ss = |p| Method::Supersample(SupersampleOptions::new(p, DownFilter::Kernel));
    let reference = ReferenceOptions::DEFAULT;
    vec![
        (ss(SamplePattern::Grid(0)), "grid = 0"),
        (ss(SamplePattern::Grid(65)), "grid = 65"),
        (ss(SamplePattern::Jittered(0)), "jittered = 0"),
        (
            Method::Scanline(ScanlineOptions { subscanlines: 0 }),
            "n = 0",
        ),
        (
            Method::Scanline(ScanlineOptions {
                subscanlines: u32::MAX,
            }),
            "n = 4294967295",
        ),
        (records(|o| o.k = 0), "k = 0"),
        (records(|o| o.k = 256), "k = 256"),
        (records(|o| o.mask_bits = 3), "mask = 3"),
        (records(|o| o.mask_bits = 0), "mask = 0"),
        (records(|o| o.mask_bits = 8192), "mask = 8192"),
        (
            records(|o| o.coverage = CoverageMode::Mask { bits: 3 }),
            "coverage=mask = 3",
        ),
        (
            records(|o| {
                o.coverage = CoverageMode::Table {
                    subscanlines: 0,
                    entries: 64,
                }
            }),
            "coverage = table:64:0",
        ),
        (records(|o| o.tags.small_area = f64::NAN), "small = NaN"),
        (records(|o| o.tags.small_area = -1.0), "small = -1"),
        (records(|o| o.tags.small_area = 1e300), "small = 1e300"),
        (records(|o| o.tags.thin_width = f64::NAN), "thin = NaN"),
        (records(|o| o.tags.thin_width = f64::INFINITY), "thin = inf"),
        (records(|o| o.budget = 0), "budget = 0"),
        (
            Method::Priority(PriorityOptions {
                coverage: CoverageMode::Mask { bits: 6 },
                ..PriorityOptions::DEFAULT
            }),
            "coverage=mask = 6",
        ),
        (
            Method::Reference(reference.with_samples_per_pixel(0)),
            "samples = 0",
        ),
        (
            Method::Reference(reference.with_samples_per_pixel(u32::MAX)),
            "samples = 4294967295",
        ),
        (
            Method::Reference(reference.with_replicas(0)),
            "replicas = 0",
        ),
        (
            Method::Reference(reference.with_replicas(1)),
            "replicas = 1",
        ),
        (
            Method::Reference(reference.with_max_pieces(0)),
            "max_pieces = 0",
        ),
    ]
}

#[test]
fn every_knob_out_of_range_is_a_typed_error_naming_it() {
    let s = scene();
    for (method, words) in bad_knobs() {
        let err = method.render(&s, Filter::Box).unwrap_err();
        assert!(matches!(err, RenderError::Knob(_)), "{words}: {err:?}");
        assert!(err.to_string().contains(words), "{words}: {err}");
        assert!(err.to_string().contains("out of range"), "{err}");
        // The spec parser never gives back a method that fails the checks.
        let spec = method.spec();
        if let Ok(parsed) = spec.parse::<Method>() {
            assert_eq!(parsed.check(), Ok(()), "{spec}");
        }
    }
}

#[test]
fn the_default_of_every_method_passes_the_checks() {
    let s = scene();
    for spec in [
        "point",
        "supersample",
        "scanline",
        "records",
        "priority",
        "reference",
    ] {
        let m: Method = spec.parse().unwrap();
        assert_eq!(m.check(), Ok(()), "{spec}");
        m.render(&s, Filter::Tent2).unwrap();
    }
}

#[test]
fn empty_and_oversized_images_are_refused_before_anything_is_allocated() {
    let empty = ScreenScene::new(0, 10, Vec3::ZERO);
    // 2²⁹ pixels: over the limit; refused before the 6 GB of a point render exist.
    let huge = ScreenScene::new(1 << 15, 1 << 14, Vec3::ZERO);
    assert!(u64::from(huge.width) * u64::from(huge.height) > MAX_PIXELS);
    for spec in [
        "point",
        "supersample",
        "scanline",
        "records",
        "priority",
        "reference",
    ] {
        let m: Method = spec.parse().unwrap();
        for s in [&empty, &huge] {
            let err = m.render(s, Filter::Box).unwrap_err();
            assert!(matches!(err, RenderError::Size(_)), "{spec}: {err:?}");
        }
    }
}

#[test]
fn scenes_that_break_the_invariants_are_refused_naming_the_polygon() {
    let spoil = |edit: &dyn Fn(&mut ScreenScene)| {
        let mut s = scene();
        edit(&mut s);
        s
    };
    let cases: Vec<(ScreenScene, &str)> = vec![
        (
            spoil(&|s| s.polygons[1].vertices[2].pos.x = f64::NAN),
            "polygon 1: vertex 2 has a NaN",
        ),
        (
            spoil(&|s| s.polygons[0].vertices[0].color.y = f32::INFINITY),
            "polygon 0: vertex 0",
        ),
        (
            spoil(&|s| s.polygons[0].depth.a = f64::NAN),
            "polygon 0: has a NaN or infinite depth or colour plane",
        ),
        (
            spoil(&|s| s.polygons[1].vertices.truncate(2)),
            "polygon 1: has 2 vertices",
        ),
        (
            spoil(&|s| s.polygons[0].vertices.reverse()),
            "polygon 0: is not convex with positive",
        ),
        (
            spoil(&|s| {
                // A pentagram: every turn clockwise and positive area, but it winds twice.
                let centre = DVec2::new(6.0, 5.0);
                let template = s.polygons[0].vertices[0];
                s.polygons[0].vertices = [0, 2, 4, 1, 3]
                    .map(|k| {
                        let angle = std::f64::consts::TAU * f64::from(k) / 5.0;
                        let mut vertex = template;
                        vertex.pos = centre + 4.0 * DVec2::new(angle.cos(), angle.sin());
                        vertex
                    })
                    .to_vec();
            }),
            "polygon 0: is not convex",
        ),
        (
            spoil(&|s| s.polygons[1].id = 0),
            "polygon 1: id 0 is out of range or repeated",
        ),
        (spoil(&|s| s.polygons[1].id = 7), "polygon 1: id 7"),
        (
            spoil(&|s| {
                for v in &mut s.polygons[0].vertices {
                    v.pos *= 1e16;
                }
            }),
            "polygon 0: vertex 0 at (1e16, 1e16) lies beyond the guard band",
        ),
    ];
    for (s, words) in &cases {
        for spec in [
            "point",
            "supersample",
            "scanline",
            "records",
            "priority",
            "reference",
        ] {
            let err = spec
                .parse::<Method>()
                .unwrap()
                .render(s, Filter::Box)
                .unwrap_err();
            assert!(matches!(err, RenderError::Scene { .. }), "{spec}: {err:?}");
            assert!(err.to_string().contains(words), "{spec} {words}: {err}");
        }
    }
    // Ids that are a permutation are fine where only depth ties read them; methods that tag
    // edges index their tables by id and need `polygons[k].id == k`.
    let mut reversed = scene();
    reversed.polygons.reverse();
    Method::Point.render(&reversed, Filter::Box).unwrap();
    for spec in ["records", "priority/adjacency"] {
        let err = spec
            .parse::<Method>()
            .unwrap()
            .render(&reversed, Filter::Box)
            .unwrap_err();
        assert!(
            err.to_string().contains("needs polygons[k].id == k"),
            "{err}"
        );
    }
}

/// A method with arbitrary knob values, in and out of range.
fn any_method() -> impl Strategy<Value = Method> {
    let count = prop_oneof![Just(0u32), 1u32..80, Just(u32::MAX)];
    let real = prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-1.0),
        0.0f64..4.0,
        Just(1e300)
    ];
    prop_oneof![
        Just(Method::Point),
        (count.clone(), 0usize..3).prop_map(|(n, p)| {
            let pattern = [
                SamplePattern::Grid(n),
                SamplePattern::Jittered(n),
                SamplePattern::Binomial5,
            ][p];
            Method::Supersample(SupersampleOptions::new(pattern, DownFilter::Kernel))
        }),
        count
            .clone()
            .prop_map(|n| Method::Scanline(ScanlineOptions {
                subscanlines: n.min(4096)
            })),
        (0usize..300, count.clone(), real.clone(), real, 0u32..3).prop_map(
            |(k, mask, small, thin, budget)| {
                records(|o| {
                    o.k = k;
                    o.mask_bits = mask;
                    o.tags.small_area = small;
                    o.tags.thin_width = thin;
                    o.budget = budget;
                })
            }
        ),
        (0u32..3, count).prop_map(|(replicas, samples)| {
            Method::Reference(
                ReferenceOptions::DEFAULT
                    .with_replicas(replicas)
                    .with_samples_per_pixel(samples.min(64)),
            )
        }),
    ]
}

/// A scene of arbitrary polygons: any vertex count, positions including far and non-finite
/// ones, any ids.
fn any_scene() -> impl Strategy<Value = ScreenScene> {
    let coord = prop_oneof![
        8 => -4.0f64..14.0,
        1 => Just(f64::NAN),
        1 => Just(1e30),
    ];
    let polygon = (
        prop::collection::vec((coord.clone(), coord), 0..6),
        0u32..6,
        0.0f64..1.0,
    );
    prop::collection::vec(polygon, 0..5).prop_map(|polys| {
        let mut s = ScreenScene::new(8, 6, Vec3::ZERO);
        for (points, id, z) in polys {
            let points: Vec<DVec2> = points.into_iter().map(|(x, y)| DVec2::new(x, y)).collect();
            // A valid polygon where the points allow it, then spoiled as drawn.
            let mut poly = match s.push_flat(&[DVec2::ZERO, DVec2::X, DVec2::Y], z, Vec3::ONE) {
                Some(k) => s.polygons.remove(k as usize),
                None => continue,
            };
            poly.vertices = points
                .iter()
                .map(|&pos| prefilter::geometry::ScreenVertex {
                    pos,
                    z,
                    color: Vec3::ONE,
                    key: 0,
                })
                .collect();
            poly.id = id;
            s.polygons.push(poly);
        }
        s
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Whatever the scene and the knobs, `render` returns: an image or an error, never a panic.
    #[test]
    fn render_never_panics(scene in any_scene(), method in any_method(), filter in 0usize..5) {
        let filter = Filter::ALL[filter];
        let outcome = std::panic::catch_unwind(|| method.render(&scene, filter));
        prop_assert!(outcome.is_ok(), "{} panicked", method.spec());
        if let Ok(Ok(rendered)) = outcome {
            prop_assert_eq!(rendered.image.pixels.len(), scene.pixel_count());
        }
    }
}

/// A `cells × cells` grid of quads over a `size²` image, two triangles each, sharing vertices;
/// the colour a linear ramp in x.
fn ramp_grid(size: u32, cells: u32) -> ScreenScene {
    let step = f64::from(size) / f64::from(cells);
    let n = cells + 1;
    let mut positions = Vec::new();
    let mut colors = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let p = DVec2::new(f64::from(i) * step, f64::from(j) * step);
            positions.push(p);
            colors.push(Vec3::splat((p.x / f64::from(size)) as f32));
        }
    }
    let depths = vec![0.5; positions.len()];
    let mut triangles = Vec::new();
    for j in 0..cells {
        for i in 0..cells {
            let v = j * n + i;
            triangles.push([v, v + 1, v + n + 1]);
            triangles.push([v, v + n + 1, v + n]);
        }
    }
    let mut s = ScreenScene::new(size, size, Vec3::ZERO);
    let ids = s
        .push_indexed(&positions, &depths, &colors, &triangles)
        .unwrap();
    assert_eq!(ids.len(), triangles.len());
    s
}

#[test]
fn indexed_triangles_share_their_edges_so_only_the_outline_is_tagged() {
    let (size, cells) = (48, 6);
    let s = ramp_grid(size, cells);
    let rendered = Method::Records(RecordsOptions::DEFAULT)
        .render(&s, Filter::Tent2)
        .unwrap();
    // Only the pixels whose footprint (radius 1 for tent2) meets the outline are tagged: the
    // two rows and columns along each side, not the 6 × 6 × 3 interior edges.
    let border = 4 * (size - 2) * 2;
    assert!(
        rendered.stats.tagged_pixels <= u64::from(border),
        "{} tagged, the outline has {border}",
        rendered.stats.tagged_pixels
    );
    // Inside, the image is the ramp (point sampling of a linear colour is exact, DESIGN §6).
    for (x, y) in [(10, 10), (24, 30), (37, 12)] {
        let want = (f64::from(x) + 0.5) / f64::from(size);
        let got = f64::from(rendered.image.get(x, y).x);
        assert!((got - want).abs() < 1e-6, "({x}, {y}): {got} vs {want}");
    }
    // The same triangles with a colour of their own each (what separate polygons give) have
    // every edge tagged.
    let mut flat = ScreenScene::new(size, size, Vec3::ZERO);
    for p in &s.polygons {
        let points: Vec<DVec2> = p.vertices.iter().map(|v| v.pos).collect();
        flat.push_flat(&points, 0.5, p.vertices[0].color).unwrap();
    }
    let tagged_flat = Method::Records(RecordsOptions::DEFAULT)
        .render(&flat, Filter::Tent2)
        .unwrap()
        .stats
        .tagged_pixels;
    assert!(
        tagged_flat > 3 * rendered.stats.tagged_pixels,
        "{tagged_flat}"
    );
}

#[test]
fn indexed_triangles_are_checked() {
    let mut s = ScreenScene::new(8, 8, Vec3::ZERO);
    let p = [DVec2::ZERO, DVec2::new(4.0, 0.0), DVec2::new(0.0, 4.0)];
    let c = [Vec3::ONE; 3];
    let err = s.push_indexed(&p, &[0.5; 2], &c, &[[0, 1, 2]]).unwrap_err();
    assert!(
        err.to_string()
            .contains("3 positions, 2 depths and 3 colours"),
        "{err}"
    );
    let err = s
        .push_indexed(&p, &[0.5; 3], &c, &[[0, 1, 2], [0, 1, 3]])
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("triangle 1: index 3 is out of range (3 vertices)"),
        "{err}"
    );
    let mut nan = p;
    nan[1].y = f64::NAN;
    let err = s
        .push_indexed(&nan, &[0.5; 3], &c, &[[0, 1, 2]])
        .unwrap_err();
    assert!(err.to_string().contains("vertex 1 has a NaN"), "{err}");
    let err = s
        .push_indexed(&p, &[0.5, 0.5, 1.5], &c, &[[0, 1, 2]])
        .unwrap_err();
    assert!(err.to_string().contains("vertex 2"), "{err}");
    assert!(err.to_string().contains("a depth outside [0, 1]"), "{err}");
    assert!(s.polygons.is_empty(), "nothing is appended on an error");
    // Either winding; a zero-area triangle is skipped.
    let ids = s
        .push_indexed(&p, &[0.5; 3], &c, &[[0, 2, 1], [0, 1, 2], [0, 0, 1]])
        .unwrap();
    assert_eq!(ids, [0, 1]);
    Method::Records(RecordsOptions::DEFAULT)
        .render(&s, Filter::Box)
        .unwrap();
}

#[test]
fn push_flat_uses_one_key_per_vertex() {
    // One fresh key per vertex, so keys last for 2³² vertices (64 per polygon ran out after
    // 67 M polygons, and the multiplication overflowed).
    let mut s = ScreenScene::new(8, 8, Vec3::ZERO);
    for k in 0..1000 {
        let x = f64::from(k % 7);
        s.push_flat(
            &[
                DVec2::new(x, 0.0),
                DVec2::new(x + 1.0, 0.0),
                DVec2::new(x, 1.0),
            ],
            0.5,
            Vec3::ONE,
        )
        .unwrap();
    }
    let mut keys: Vec<u32> = s
        .polygons
        .iter()
        .flat_map(|p| p.vertices.iter().map(|v| v.key))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    assert_eq!(keys.len(), 3000);
    assert_eq!(keys[keys.len() - 1] - keys[0], 2999);
}

#[test]
fn fresh_keys_wrap_below_zero_and_shared_edges_still_weld() {
    // Keys count down and wrap: a scene whose keys reached 0 (after 2³² vertices) takes
    // more polygons without an overflow, and their shared edges are found (vertices are
    // welded by value; keys only speed it up).
    let v = DVec2::new;
    let mut s = ScreenScene::new(8, 8, Vec3::ZERO);
    let colour = Vec3::splat(0.5);
    s.push_flat(&[v(0.0, 0.0), v(4.0, 0.0), v(0.0, 4.0)], 0.5, colour)
        .unwrap();
    for (k, vertex) in s.polygons[0].vertices.iter_mut().enumerate() {
        vertex.key = 2 - k as u32;
    }
    s.push_flat(&[v(4.0, 0.0), v(4.0, 4.0), v(0.0, 4.0)], 0.5, colour)
        .unwrap();
    s.push_flat(&[v(4.0, 0.0), v(8.0, 0.0), v(4.0, 4.0)], 0.5, colour)
        .unwrap();
    let keys = |p: usize| -> Vec<u32> { s.polygons[p].vertices.iter().map(|v| v.key).collect() };
    assert_eq!(keys(1), [u32::MAX, u32::MAX - 1, u32::MAX - 2]);
    assert_eq!(keys(2), [u32::MAX - 3, u32::MAX - 4, u32::MAX - 5]);
    let adjacency = Adjacency::of(&s);
    let across = |p: u32| -> Vec<u32> {
        adjacency
            .neighbours(p)
            .iter()
            .copied()
            .filter(|&q| q != u32::MAX)
            .collect()
    };
    assert_eq!(across(0), [1]);
    assert_eq!(across(1).len(), 2);
    assert_eq!(across(2), [1]);
}

#[test]
fn indexed_batches_take_fresh_keys_below_the_whole_batch() {
    // The last triangle of a batch need not hold its least key: the next batch still starts
    // below every key of the one before.
    let mut s = ScreenScene::new(16, 16, Vec3::ZERO);
    let p = [
        DVec2::new(0.0, 0.0),
        DVec2::new(8.0, 0.0),
        DVec2::new(0.0, 8.0),
        DVec2::new(8.0, 8.0),
        DVec2::new(16.0, 16.0),
    ];
    let c = [Vec3::ONE; 5];
    s.push_indexed(&p, &[0.5; 5], &c, &[[1, 4, 3], [0, 1, 2]])
        .unwrap();
    let first: Vec<u32> = s
        .polygons
        .iter()
        .flat_map(|q| q.vertices.iter().map(|v| v.key))
        .collect();
    let least = *first.iter().min().unwrap();
    s.push_flat(&p[..3], 0.5, Vec3::X).unwrap();
    let last = s.polygons.last().unwrap();
    assert!(
        last.vertices.iter().all(|v| v.key < least),
        "{first:?} then {:?}",
        last.vertices
    );
}

/// A world triangle of half-width `r` about the origin, in the plane z = 0.
fn triangle_mesh(r: f32) -> Mesh {
    let mut tri = Mesh::new(0);
    tri.push_polygon_at(&[
        Vec3::new(-r, -r / 2.0, 0.0),
        Vec3::new(r, -r / 2.0, 0.0),
        Vec3::new(0.0, r * 0.75, 0.0),
    ]);
    tri
}

#[test]
fn appending_drops_a_prepared_adjacency_list() {
    let scene = Scene::builder(16, 12)
        .mesh(triangle_mesh(6.0), Material::unlit(Vec3::ONE))
        .build();
    let mut screen = project_prepared(&scene, 16, 12, true);
    assert!(screen.adjacency.is_some());
    screen
        .push_flat(
            &[DVec2::ZERO, DVec2::new(3.0, 0.0), DVec2::new(0.0, 3.0)],
            0.2,
            Vec3::X,
        )
        .unwrap();
    assert!(screen.adjacency.is_none());
}

#[test]
fn a_built_scene_renders_at_the_size_given_once() {
    let tri = triangle_mesh(20.0);
    let scene = Scene::builder(64, 48)
        .background(Vec3::splat(0.25))
        .mesh(tri.clone(), Material::unlit(Vec3::ONE))
        .build();
    for spec in ["point", "records", "scanline/4", "priority"] {
        let method: Method = spec.parse().unwrap();
        let rendered = prefilter::render(&scene, &method, Filter::Box).unwrap();
        let image = &rendered.image;
        assert_eq!((image.width, image.height), (64, 48), "{spec}");
        // World (0, 0) is pixel (32, 24) (the 1:1 camera): inside the white triangle.
        assert_eq!(image.get(32, 24), Vec3::ONE, "{spec}");
        assert_eq!(image.get(1, 1), Vec3::splat(0.25), "{spec}");
    }
    let empty = Scene::builder(0, 48)
        .mesh(tri, Material::unlit(Vec3::ONE))
        .build();
    let err = prefilter::render(&empty, &Method::Point, Filter::Box).unwrap_err();
    assert!(matches!(err, RenderError::Size(_)), "{err}");
}
