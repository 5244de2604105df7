//! Tests of the reference renderer (`raster::reference`) against analytic oracles (clipped
//! areas, products of Crow's interval weights, the centre colour of an affine ramp, the split
//! area of two interpenetrating planes) and of its two paths against each other.

use glam::{DVec2, DVec3, Vec3};
use prefilter::filter::Filter;
use prefilter::geometry::clip::{self, HalfPlane};
use prefilter::geometry::{ColorPlane, Plane, PolygonId, ScreenScene};
use prefilter::raster::Method;
use prefilter::raster::reference::{
    NotLayered, PixelPath, Reason, ReferenceImage, ReferenceMode, ReferenceOptions, layer_order,
};
use prefilter::raster::ties::tie_order;

fn v(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

/// Root-mean-square difference over all pixels and channels.
fn rmse(a: &[DVec3], b: &[DVec3]) -> f64 {
    assert_eq!(a.len(), b.len());
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (*p - *q).length_squared())
        .sum();
    (sum / (3.0 * a.len() as f64)).sqrt()
}

/// A tiny deterministic generator for test scenes.
struct Lcg(u64);
impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// Pushes a flat polygon and gives it a depth plane (vertex depths follow the plane).
fn push_with_depth(scene: &mut ScreenScene, pts: &[DVec2], depth: Plane, color: Vec3) -> PolygonId {
    let id = scene
        .push_flat(pts, depth.at(pts[0].x, pts[0].y), color)
        .unwrap();
    let p = &mut scene.polygons[id as usize];
    p.depth = depth;
    for vert in &mut p.vertices {
        vert.z = depth.at(vert.pos.x, vert.pos.y);
    }
    id
}

fn exact(scene: &ScreenScene, filter: Filter) -> ReferenceImage {
    ReferenceOptions::DEFAULT
        .exact(scene, filter)
        .expect("scene is layered everywhere")
}

#[test]
fn box_reference_equals_clipped_area() {
    let mut scene = ScreenScene::new(12, 12, Vec3::ZERO);
    let tri = [v(1.3, 2.7), v(10.2, 1.1), v(6.6, 9.8)];
    scene.push_flat(&tri, 0.5, Vec3::ONE).unwrap();
    let img = exact(&scene, Filter::Box);
    let mut worst = 0.0f64;
    for y in 0..12 {
        for x in 0..12 {
            let pixel = clip::rect(x as f64, y as f64, x as f64 + 1.0, y as f64 + 1.0);
            let inter = clip::intersect(&tri, &pixel);
            let area = if inter.is_empty() {
                0.0
            } else {
                clip::signed_area(&inter)
            };
            let got = img.value(x, y);
            worst = worst.max((got - DVec3::splat(area)).abs().max_element());
            assert_eq!(img.path(x, y), PixelPath::Exact);
        }
    }
    println!("box vs clipped area: max error {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn rectangles_match_products_of_interval_weights() {
    let bg = Vec3::new(0.1, 0.2, 0.3);
    let color = Vec3::new(0.9, 0.5, 0.2);
    // A rectangle inside the image and a half-plane x ≥ 5.37 (a rectangle far larger than
    // the image plus the largest footprint).
    let shapes = [(2.3, 1.7, 9.6, 7.2), (5.37, -100.0, 100.0, 100.0)];
    for filter in Filter::ALL {
        for &(x0, y0, x1, y1) in &shapes {
            let mut scene = ScreenScene::new(12, 10, bg);
            scene
                .push_flat(&clip::rect(x0, y0, x1, y1), 0.3, color)
                .unwrap();
            let img = exact(&scene, filter);
            let mut worst = 0.0f64;
            for y in 0..10 {
                for x in 0..12 {
                    let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                    let w = filter.rect_weight(x0 - cx, x1 - cx, y0 - cy, y1 - cy);
                    let bg = bg.as_dvec3();
                    let want = bg + (color.as_dvec3() - bg) * w;
                    worst = worst.max((img.value(x, y) - want).abs().max_element());
                }
            }
            println!("{filter} rect {x0}..{x1} x {y0}..{y1}: max error {worst:.2e}");
            let tol = if filter == Filter::Gaussian {
                1e-12
            } else {
                1e-9
            };
            assert!(worst < tol, "{filter}: {worst}");
        }
    }
}

/// A jittered grid of triangles over `[-4, w + 4] × [-4, h + 4]`, each at its own depth.
fn tiling(scene: &mut ScreenScene, rng: &mut Lcg, color: impl Fn(&mut Lcg) -> Vec3) {
    let step = 1.7;
    let n = ((scene.width.max(scene.height) as f64 + 8.0) / step).ceil() as usize + 1;
    let mut grid = vec![vec![DVec2::ZERO; n]; n];
    for (j, row) in grid.iter_mut().enumerate() {
        for (i, p) in row.iter_mut().enumerate() {
            let edge = i == 0 || j == 0 || i == n - 1 || j == n - 1;
            let jitter = if edge { 0.0 } else { 0.35 };
            *p = v(
                -4.0 + i as f64 * step + rng.range(-jitter, jitter),
                -4.0 + j as f64 * step + rng.range(-jitter, jitter),
            );
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let (a, b, c, d) = (
                grid[j][i],
                grid[j][i + 1],
                grid[j + 1][i + 1],
                grid[j + 1][i],
            );
            for t in [[a, b, c], [a, c, d]] {
                let z = rng.range(0.1, 0.9);
                let col = color(rng);
                scene.push_flat(&t, z, col).unwrap();
            }
        }
    }
}

#[test]
fn tiling_is_a_partition_of_unity() {
    for filter in Filter::ALL {
        let mut scene = ScreenScene::new(10, 10, Vec3::new(0.7, 0.0, 0.0));
        tiling(&mut scene, &mut Lcg(3), |_| Vec3::ONE);
        let img = exact(&scene, filter);
        let worst = img
            .values
            .iter()
            .map(|c| (*c - DVec3::ONE).abs().max_element())
            .fold(0.0, f64::max);
        println!(
            "{filter}: tiling of {} triangles, max |value − 1| = {worst:.2e}",
            scene.polygons.len()
        );
        assert!(worst < 1e-9, "{filter}: {worst}");
    }
}

/// Overlapping squares and triangles at distinct depths.
fn stacked_shapes() -> ScreenScene {
    let mut s = ScreenScene::new(24, 24, Vec3::new(0.05, 0.05, 0.1));
    s.push_flat(
        &clip::rect(2.3, 3.1, 15.7, 14.4),
        0.6,
        Vec3::new(0.9, 0.2, 0.1),
    );
    s.push_flat(
        &clip::rect(8.6, 7.2, 21.1, 20.5),
        0.4,
        Vec3::new(0.1, 0.8, 0.3),
    );
    s.push_flat(
        &[v(4.2, 18.9), v(19.5, 2.4), v(12.8, 21.7)],
        0.5,
        Vec3::new(0.2, 0.3, 0.9),
    );
    s.push_flat(
        &[v(6.1, 6.3), v(13.4, 9.9), v(7.7, 16.2)],
        0.2,
        Vec3::new(1.0, 1.0, 0.2),
    );
    s.push_flat(
        &[v(15.0, 12.0), v(22.9, 15.3), v(17.1, 23.4)],
        0.8,
        Vec3::new(0.6, 0.1, 0.7),
    );
    s
}

/// A thin sliver over a big polygon.
fn sliver() -> ScreenScene {
    let mut s = ScreenScene::new(24, 24, Vec3::ZERO);
    s.push_flat(
        &[v(1.2, 2.5), v(22.7, 1.3), v(20.4, 22.8), v(2.9, 21.1)],
        0.7,
        Vec3::new(0.3, 0.6, 0.9),
    );
    s.push_flat(
        &[v(2.5, 4.1), v(21.8, 17.3), v(21.6, 17.45)],
        0.3,
        Vec3::new(1.0, 0.9, 0.1),
    );
    s
}

/// Sub-pixel triangles scattered over a quad and the background.
fn sub_pixel_triangles() -> ScreenScene {
    let mut s = ScreenScene::new(24, 24, Vec3::new(0.2, 0.2, 0.2));
    s.push_flat(
        &clip::rect(4.4, 5.6, 19.3, 18.1),
        0.9,
        Vec3::new(0.8, 0.4, 0.1),
    );
    let mut rng = Lcg(11);
    for _ in 0..60 {
        let c = v(rng.range(1.0, 23.0), rng.range(1.0, 23.0));
        let size = rng.range(0.15, 0.8);
        let pts: Vec<DVec2> = (0..3)
            .map(|k| {
                let a = k as f64 * 2.1 + rng.range(0.0, 0.8);
                c + size * v(a.cos(), a.sin())
            })
            .collect();
        let col = Vec3::new(rng.unit() as f32, rng.unit() as f32, rng.unit() as f32);
        s.push_flat(&pts, rng.range(0.1, 0.8), col);
    }
    s
}

#[test]
fn layered_scenes_exact_agrees_with_supersampler() {
    let sampler = ReferenceOptions::DEFAULT
        .with_mode(ReferenceMode::Supersampled)
        .with_samples_per_pixel(64 * 64)
        .with_replicas(4);
    for (name, scene) in [
        ("stacked", stacked_shapes()),
        ("sliver", sliver()),
        ("sub-pixel", sub_pixel_triangles()),
    ] {
        for filter in [
            Filter::Box,
            Filter::Tent2,
            Filter::Gaussian,
            Filter::Mitchell,
        ] {
            let ex = exact(&scene, filter);
            let ss = sampler.render_detailed(&scene, filter);
            let se = ss.rendered.stats.standard_error.expect("sampled");
            let e = rmse(&ex.values, &ss.values);
            println!(
                "{name:9} {filter:8}: RMSE exact vs supersampled {e:.2e}, standard error {se:.2e}"
            );
            assert!(e < 1e-3, "{name} {filter}: {e}");
            assert!(
                e < 3.0 * se,
                "{name} {filter}: RMSE {e} vs standard error {se}"
            );
            assert!(ex.rendered.stats.standard_error.is_none());
        }
    }
}

/// Two big coincident triangles: A (red) with depth `0.5 + 0.005 (x + y/2 − c0)`, B (blue) at
/// 0.5. A is in front where `x + y/2 < c0`.
fn interpenetrating(c0: f64) -> ScreenScene {
    let mut s = ScreenScene::new(16, 16, Vec3::ZERO);
    let tri = [v(-20.0, -20.0), v(60.0, -20.0), v(-20.0, 60.0)];
    let tilt = Plane {
        a: 0.005,
        b: 0.0025,
        c: 0.5 - 0.005 * c0,
    };
    push_with_depth(&mut s, &tri, tilt, Vec3::X);
    push_with_depth(
        &mut s,
        &tri,
        Plane {
            a: 0.0,
            b: 0.0,
            c: 0.5,
        },
        Vec3::Z,
    );
    s
}

#[test]
fn interpenetrating_triangles_are_sampled_with_the_right_split() {
    let c0 = 12.7;
    let scene = interpenetrating(c0);
    assert_eq!(
        layer_order(&scene, Filter::Box, 9, 6),
        Err(NotLayered::Interpenetrating { a: 0, b: 1 })
    );
    assert_eq!(layer_order(&scene, Filter::Box, 2, 2), Ok(vec![0, 1]));
    let img = ReferenceOptions::DEFAULT
        .with_samples_per_pixel(64 * 64)
        .render_detailed(&scene, Filter::Box);
    // Row 6: the crossing x = c0 − y/2 runs from 9.7 to 9.2, inside pixel 9; the part where
    // A is in front has area ∫_6^7 (c0 − y/2 − 9) dy.
    let want = c0 - 9.0 - 0.5 * 6.5;
    let got = img.value(9, 6);
    // Red and blue channels carry the same fraction; green is 0, so the per-pixel standard
    // error (RMS over channels) is √(2/3) of the fraction's.
    let se = img.standard_error(9, 6) * 1.5f64.sqrt();
    println!(
        "split pixel (9, 6): red {:.6} blue {:.6}, analytic {want:.6}, standard error {se:.1e}",
        got.x, got.z
    );
    assert_eq!(img.path(9, 6), PixelPath::Sampled(Reason::Interpenetrating));
    assert!(se > 0.0 && se < 1e-3);
    assert!((got.x - want).abs() < 4.0 * se, "{} vs {want}", got.x);
    assert!((got.z - (1.0 - want)).abs() < 4.0 * se);
    assert!(got.y.abs() < 1e-12);
    assert_eq!(img.path(2, 2), PixelPath::Exact);
    assert_eq!(img.path(14, 12), PixelPath::Exact);

    // Against the same picture built without interpenetration: A cut to where it is in front,
    // B cut to the rest.
    let line = HalfPlane {
        normal: v(1.0, 0.5),
        offset: c0,
    };
    let mut split = ScreenScene::new(16, 16, Vec3::ZERO);
    let tri = scene.polygons[0].point_vec();
    split.push_flat(&clip::clip_to_half_plane(&tri, line), 0.4, Vec3::X);
    split.push_flat(
        &clip::clip_to_half_plane(&tri, line.flipped()),
        0.4,
        Vec3::Z,
    );
    for filter in [Filter::Tent2, Filter::Mitchell] {
        let auto = ReferenceOptions::DEFAULT
            .with_samples_per_pixel(64 * 64)
            .render_detailed(&scene, filter);
        let truth = exact(&split, filter);
        let e = rmse(&auto.values, &truth.values);
        let se = auto.rendered.stats.standard_error.unwrap();
        let sampled = auto
            .paths
            .iter()
            .filter(|p| **p == PixelPath::Sampled(Reason::Interpenetrating))
            .count();
        println!(
            "{filter}: {sampled} sampled pixels, RMSE vs split scene {e:.2e}, standard error {se:.2e}"
        );
        assert!(sampled > 0 && sampled < 16 * 16 / 2);
        assert!(e < 1e-3 && e < 3.0 * se, "{filter}: {e} vs {se}");
        for (k, p) in auto.paths.iter().enumerate() {
            if *p == PixelPath::Exact {
                let d = (auto.values[k] - truth.values[k]).abs().max_element();
                assert!(d < 1e-9, "{filter} pixel {k}: {d}");
            }
        }
    }
}

/// Three bars around pixel (8, 8)'s tent2 footprint, overlapping cyclically: A over B over C
/// over A (A and B tilt in depth, C is flat).
fn cyclic() -> ScreenScene {
    let mut s = ScreenScene::new(17, 17, Vec3::ZERO);
    let o = 8.5;
    let at = |x: f64, y: f64| v(o + x, o + y);
    let a = [at(-0.9, -0.9), at(0.9, -0.9), at(0.9, -0.3), at(-0.9, -0.3)];
    let b = [at(0.3, -0.9), at(0.9, -0.9), at(0.9, 0.9), at(0.3, 0.9)];
    let w = 0.15 * std::f64::consts::FRAC_1_SQRT_2;
    let c = [
        at(-0.9 + w, -0.9 - w),
        at(0.9 + w, 0.9 - w),
        at(0.9 - w, 0.9 + w),
        at(-0.9 - w, -0.9 + w),
    ];
    push_with_depth(
        &mut s,
        &a,
        Plane {
            a: -0.1,
            b: 0.0,
            c: 0.5 + 0.1 * o,
        },
        Vec3::X,
    );
    push_with_depth(
        &mut s,
        &b,
        Plane {
            a: 0.0,
            b: -0.1,
            c: 0.5 + 0.1 * o,
        },
        Vec3::Y,
    );
    push_with_depth(
        &mut s,
        &c,
        Plane {
            a: 0.0,
            b: 0.0,
            c: 0.5,
        },
        Vec3::Z,
    );
    s
}

#[test]
fn coplanar_polygons_are_layered_in_the_tie_order_in_either_input_order() {
    // Two overlapping triangles at one depth, in different colours: the one first in the tie
    // order is in front, whichever comes first in the scene, in both paths.
    let a = [v(2.0, 2.0), v(14.0, 3.0), v(4.0, 14.0)];
    let b = [v(3.0, 1.0), v(15.0, 12.0), v(1.0, 10.0)];
    let scene = |first: &[DVec2], fc: Vec3, second: &[DVec2], sc: Vec3| {
        let mut s = ScreenScene::new(17, 17, Vec3::ZERO);
        s.push_flat(first, 0.5, fc).unwrap();
        s.push_flat(second, 0.5, sc).unwrap();
        s
    };
    let ab = scene(&a, Vec3::X, &b, Vec3::Y);
    let ba = scene(&b, Vec3::Y, &a, Vec3::X);
    let a_first = tie_order(&ab.polygons[0], &ab.polygons[1]).is_lt();
    let front_of = |s: &ScreenScene| layer_order(s, Filter::Box, 6, 6).unwrap()[0];
    assert_eq!(front_of(&ab), if a_first { 0 } else { 1 });
    assert_eq!(front_of(&ba), if a_first { 1 } else { 0 });
    let want = if a_first { Vec3::X } else { Vec3::Y };
    for mode in ["reference/exact", "reference/supersampled"] {
        let method: Method = mode.parse().unwrap();
        for s in [&ab, &ba] {
            let img = method.render(s, Filter::Box).unwrap().image;
            let got = img.get(6, 6);
            assert!((got - want).abs().max_element() < 1e-6, "{mode}: {got}");
        }
    }
}

#[test]
fn cyclic_overlap_is_not_layered() {
    let scene = cyclic();
    assert_eq!(
        layer_order(&scene, Filter::Tent2, 8, 8),
        Err(NotLayered::Cyclic {
            polygons: vec![0, 1, 2]
        })
    );
    // Any two of the three are layered, in the cycle's order.
    for (drop, want) in [(2usize, vec![0, 1]), (0, vec![1, 2]), (1, vec![2, 0])] {
        let mut two = ScreenScene::new(17, 17, Vec3::ZERO);
        for (k, p) in scene.polygons.iter().enumerate() {
            if k != drop {
                let id = push_with_depth(
                    &mut two,
                    &p.point_vec(),
                    p.depth,
                    p.color.r.c as f32 * Vec3::ONE,
                );
                assert_eq!(two.polygons[id as usize].depth, p.depth);
            }
        }
        let ids: Vec<PolygonId> = layer_order(&two, Filter::Tent2, 8, 8).unwrap();
        // Map back to the ids of the three-bar scene.
        let back: Vec<usize> = ids
            .iter()
            .map(|&i| {
                if (i as usize) < drop {
                    i as usize
                } else {
                    i as usize + 1
                }
            })
            .collect();
        assert_eq!(back, want, "without {drop}");
    }
    let auto = ReferenceOptions::DEFAULT.render_detailed(&scene, Filter::Tent2);
    assert_eq!(auto.path(8, 8), PixelPath::Sampled(Reason::Cyclic));
    assert!(auto.rendered.stats.notes[0].contains("cyclic"));
    assert!(auto.rendered.stats.standard_error.is_some());
    let refused = ReferenceOptions::DEFAULT
        .exact(&scene, Filter::Tent2)
        .unwrap_err();
    assert!(
        refused.pixels.contains(&(8, 8, Reason::Cyclic)),
        "{refused:?}"
    );
    // Through the Renderer trait, Exact mode leaves those pixels NaN and lists them.
    let method = Method::Reference(ReferenceOptions::DEFAULT.with_mode(ReferenceMode::Exact));
    let r = method.render(&scene, Filter::Tent2).unwrap();
    assert!(r.image.get(8, 8).x.is_nan());
    assert!(r.image.get(0, 0).x == 0.0);
    assert!(
        r.stats.notes.iter().any(|n| n.contains("(8, 8)")),
        "{:?}",
        r.stats.notes
    );
    println!("cyclic: {}", auto.rendered.stats.notes[0]);
}

#[test]
fn gouraud_ramp_filters_to_the_centre_colour() {
    let ramp = ColorPlane {
        r: Plane {
            a: 0.03,
            b: -0.02,
            c: 0.1,
        },
        g: Plane {
            a: -0.01,
            b: 0.04,
            c: 0.5,
        },
        b: Plane {
            a: 0.001,
            b: 0.0,
            c: 0.2,
        },
    };
    let mut scene = ScreenScene::new(10, 10, Vec3::new(5.0, 5.0, 5.0));
    let id = scene
        .push_flat(
            &[v(-30.0, -30.0), v(50.0, -25.0), v(-25.0, 50.0)],
            0.5,
            Vec3::ZERO,
        )
        .unwrap();
    let p = &mut scene.polygons[id as usize];
    p.color = ramp;
    for vert in &mut p.vertices {
        vert.color = ramp.at(vert.pos.x, vert.pos.y);
    }
    for filter in Filter::ALL {
        let img = exact(&scene, filter);
        let mut worst = 0.0f64;
        for (x, y) in [(0, 0), (3, 7), (9, 9), (5, 2)] {
            let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
            let want = DVec3::new(ramp.r.at(cx, cy), ramp.g.at(cx, cy), ramp.b.at(cx, cy));
            worst = worst.max((img.value(x, y) - want).abs().max_element());
        }
        println!("{filter}: ramp vs centre colour, max error {worst:.2e}");
        assert!(worst < 1e-12, "{filter}: {worst}");
    }
}

#[test]
fn thread_count_does_not_change_the_image() {
    let scene = interpenetrating(12.7);
    let options = ReferenceOptions::DEFAULT.with_samples_per_pixel(256);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| options.render_detailed(&scene, Filter::Tent2));
    let many = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| options.render_detailed(&scene, Filter::Tent2));
    assert_eq!(one.values, many.values);
    assert_eq!(one.standard_errors, many.standard_errors);
    // A different seed gives different samples.
    let other = options.with_seed(99).render_detailed(&scene, Filter::Tent2);
    assert_ne!(one.values, other.values);
}

#[test]
fn invalid_polygons_are_skipped_and_counted() {
    let mut scene = ScreenScene::new(4, 4, Vec3::ZERO);
    scene
        .push_flat(&clip::rect(0.5, 0.5, 3.5, 3.5), 0.5, Vec3::ONE)
        .unwrap();
    let mut bad = scene.polygons[0].clone();
    bad.id = 1;
    bad.vertices[2].pos = v(f64::NAN, 1.0);
    scene.polygons.push(bad);
    let img = exact(&scene, Filter::Box);
    assert!((img.value(1, 1) - DVec3::ONE).abs().max_element() < 1e-12);
    assert!(
        img.rendered
            .stats
            .notes
            .iter()
            .any(|n| n.contains("skipped 1"))
    );
}

/// Two overlapping tessellated layers plus scattered triangles: `n` polygons over `size²`.
fn busy(size: u32, scattered: usize) -> ScreenScene {
    let mut s = ScreenScene::new(size, size, Vec3::splat(0.1));
    let mut rng = Lcg(5);
    let step = size as f64 / 24.0;
    for (layer, z) in [(0, 0.7), (1, 0.4)] {
        let off = layer as f64 * step * 0.37;
        for j in 0..24 {
            for i in 0..24 {
                if layer == 1 && (i + j) % 3 == 0 {
                    continue;
                }
                let (x, y) = (i as f64 * step + off, j as f64 * step + off);
                let col = Vec3::new(rng.unit() as f32, rng.unit() as f32, 0.5);
                let z = z + 0.001 * rng.unit();
                s.push_flat(&[v(x, y), v(x + step, y), v(x + step, y + step)], z, col);
                s.push_flat(&[v(x, y), v(x + step, y + step), v(x, y + step)], z, col);
            }
        }
    }
    for _ in 0..scattered {
        let c = v(rng.range(0.0, size as f64), rng.range(0.0, size as f64));
        let r = rng.range(0.5, 6.0);
        let pts: Vec<DVec2> = (0..3)
            .map(|k| {
                let a = k as f64 * 2.1 + rng.range(0.0, 0.8);
                c + r * v(a.cos(), a.sin())
            })
            .collect();
        s.push_flat(&pts, rng.range(0.05, 0.95), Vec3::splat(rng.unit() as f32));
    }
    s
}

fn time_busy(size: u32, scattered: usize, filter: Filter) {
    let scene = busy(size, scattered);
    let start = std::time::Instant::now();
    let r = Method::Reference(ReferenceOptions::DEFAULT)
        .render(&scene, filter)
        .unwrap();
    println!(
        "{size}x{size}, {} polygons, {filter}: {:.2} s; {:?}",
        scene.polygons.len(),
        start.elapsed().as_secs_f64(),
        r.stats.notes[0]
    );
    assert!(r.image.pixels.iter().all(|p| p.is_finite()));
}

#[test]
fn reference_speed_small() {
    time_busy(64, 200, Filter::Tent2);
}

#[test]
#[ignore = "timing experiment: 256x256, about 3000 polygons, every filter"]
fn reference_speed_256() {
    for filter in Filter::ALL {
        time_busy(256, 1000, filter);
    }
}

/// A colour plane with gradient `(gx, gy)` per channel, `base` at `(0, 0)`.
fn ramp(base: Vec3, gx: Vec3, gy: Vec3) -> ColorPlane {
    let p = |c: f32, a: f32, b: f32| Plane {
        a: f64::from(a),
        b: f64::from(b),
        c: f64::from(c),
    };
    ColorPlane {
        r: p(base.x, gx.x, gy.x),
        g: p(base.y, gx.y, gy.y),
        b: p(base.z, gx.z, gy.z),
    }
}

/// `∫∫ h(x − cx) h(y − cy) · plane(x, y)` over the rectangle `[x0, x1] × [y0, y1]` in closed
/// form: with `S` the partial sum and `T(t) = ∫_{-r}^t s h(s) ds` the first moment,
/// `plane(c)·ΔS_x ΔS_y + a·ΔT_x ΔS_y + b·ΔS_x ΔT_y`.
fn rect_integral(
    filter: Filter,
    plane: &Plane,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    c: DVec2,
) -> f64 {
    let ds = |a: f64, b: f64| filter.partial_sum(b) - filter.partial_sum(a);
    let dt = |a: f64, b: f64| filter.first_moment(b) - filter.first_moment(a);
    let (sx, sy) = (ds(x0 - c.x, x1 - c.x), ds(y0 - c.y, y1 - c.y));
    let (tx, ty) = (dt(x0 - c.x, x1 - c.x), dt(y0 - c.y, y1 - c.y));
    plane.at(c.x, c.y) * sx * sy + plane.a * tx * sy + plane.b * sx * ty
}

#[test]
fn affine_colour_over_overlapping_rectangles_equals_the_closed_form() {
    // Rectangles at distinct depths with steep colour ramps, edges off the pixel grid,
    // overlapping one another and the image border: each pixel's visible regions are unions of
    // grid cells between the rectangles' sides, each integrated in closed form.
    let mut rng = Lcg(99);
    let background = Vec3::new(0.7, 0.6, 0.5);
    let mut scene = ScreenScene::new(12, 10, background);
    let mut rects = Vec::new();
    for k in 0..9 {
        let (x0, y0) = (rng.range(-2.0, 9.0), rng.range(-2.0, 7.0));
        let (x1, y1) = (x0 + rng.range(0.3, 6.0), y0 + rng.range(0.3, 6.0));
        let mut g = || {
            Vec3::new(
                rng.range(-0.2, 0.2) as f32,
                rng.range(-0.2, 0.2) as f32,
                rng.range(-0.2, 0.2) as f32,
            )
        };
        let (gx, gy) = (g(), g());
        let plane = ramp(Vec3::new(0.5, 0.4, 0.3), gx, gy);
        let depth = 0.05 + 0.1 * ((k * 4) % 9) as f64;
        let id = scene
            .push_flat(&clip::rect(x0, y0, x1, y1), depth, Vec3::ZERO)
            .unwrap();
        let p = &mut scene.polygons[id as usize];
        p.color = plane;
        for vert in &mut p.vertices {
            vert.color = plane.at(vert.pos.x, vert.pos.y);
        }
        rects.push(((x0, x1, y0, y1), depth, plane));
    }
    for filter in Filter::ALL {
        let img = exact(&scene, filter);
        let r = filter.radius();
        let mut worst = 0.0f64;
        for y in 0..scene.height {
            for x in 0..scene.width {
                let c = v(f64::from(x) + 0.5, f64::from(y) + 0.5);
                let cuts = |lo: f64, hi: f64, sides: &mut dyn Iterator<Item = f64>| {
                    let mut v: Vec<f64> = [lo, hi]
                        .into_iter()
                        .chain(sides.filter(|&s| s > lo && s < hi))
                        .collect();
                    v.sort_by(f64::total_cmp);
                    v
                };
                let xs = cuts(
                    c.x - r,
                    c.x + r,
                    &mut rects.iter().flat_map(|(q, _, _)| [q.0, q.1]),
                );
                let ys = cuts(
                    c.y - r,
                    c.y + r,
                    &mut rects.iter().flat_map(|(q, _, _)| [q.2, q.3]),
                );
                let mut want = DVec3::ZERO;
                for wx in xs.windows(2) {
                    for wy in ys.windows(2) {
                        let cell = (wx[0], wx[1], wy[0], wy[1]);
                        let mid = v(0.5 * (wx[0] + wx[1]), 0.5 * (wy[0] + wy[1]));
                        let front = rects
                            .iter()
                            .filter(|(q, _, _)| {
                                mid.x > q.0 && mid.x < q.1 && mid.y > q.2 && mid.y < q.3
                            })
                            .min_by(|a, b| a.1.total_cmp(&b.1));
                        let colour = match front {
                            Some((_, _, plane)) => *plane,
                            None => ColorPlane::constant(background),
                        };
                        want += DVec3::new(
                            rect_integral(filter, &colour.r, cell, c),
                            rect_integral(filter, &colour.g, cell, c),
                            rect_integral(filter, &colour.b, cell, c),
                        );
                    }
                }
                worst = worst.max((img.value(x, y) - want).abs().max_element());
            }
        }
        println!("{filter}: affine colour over overlapping rectangles, max error {worst:.2e}");
        assert!(worst < 1e-12, "{filter}: {worst}");
    }
}

#[test]
fn perspective_gouraud_scene_exact_agrees_with_supersampler() {
    // A lit cube in perspective: every polygon's colour is the affine plane through its
    // shaded vertices in screen space (Gouraud in the image plane, as every method reads it),
    // so the exact path integrates it; the independent supersampler agrees within its error.
    let pattern = prefilter::scene::patterns::find("rounded-cube").unwrap();
    let scene = prefilter::geometry::project(&(pattern.build)(32, 32, 3.0), 32, 32);
    assert!(scene.polygons.iter().any(|p| !p.color.is_constant()));
    let sampler = ReferenceOptions::DEFAULT
        .with_mode(ReferenceMode::Supersampled)
        .with_samples_per_pixel(64 * 64)
        .with_replicas(4);
    for filter in [Filter::Box, Filter::Tent2] {
        let ex = exact(&scene, filter);
        let ss = sampler.render_detailed(&scene, filter);
        let se = ss.rendered.stats.standard_error.expect("sampled");
        let e = rmse(&ex.values, &ss.values);
        println!(
            "rounded-cube {filter}: RMSE exact vs supersampled {e:.2e}, standard error {se:.2e}"
        );
        assert!(e < 3.0 * se, "{filter}: RMSE {e} vs standard error {se}");
    }
}
