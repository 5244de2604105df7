//! Tests of the edge walk, the point sampler and the supersampler (src/raster/{edges, point,
//! supersample}.rs): watertightness of tilings counted per sample, order-independent depth
//! tests with ties, convergence of supersampled coverage to exact areas, and the down-filters
//! against naive twins.

use glam::{DVec2, Vec3};
use prefilter::filter::Filter;
use prefilter::geometry::clip::{intersect, is_convex, rect, signed_area};
use prefilter::geometry::{Plane, ScreenPolygon, ScreenScene};
use prefilter::raster::edges::{self, SampleLattice};
use prefilter::raster::supersample::{DownFilter, JITTER_TILE, SamplePattern, SupersampleOptions};
use prefilter::raster::ties::tie_order;
use prefilter::raster::{Method, RenderError};
use proptest::prelude::*;

/// Top-left-rule membership by edge functions, or `None` when `p` is within `1e-9` of an edge
/// line (where rounding may decide either way).
fn naive_inside(poly: &[DVec2], p: DVec2) -> Option<bool> {
    let n = poly.len();
    let mut inside = true;
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let d = b - a;
        let cross = d.x * (p.y - a.y) - d.y * (p.x - a.x);
        if cross.abs() <= 1e-9 * d.length() {
            return None;
        }
        inside &= cross > 0.0;
    }
    Some(inside)
}

/// Per-sample hit counts of the polygons of `scene` on `lattice`.
fn hit_counts(scene: &ScreenScene, lattice: &SampleLattice) -> Vec<u32> {
    let mut counts = vec![0u32; lattice.len()];
    for poly in &scene.polygons {
        edges::walk(poly, lattice, |s| {
            for m in s.start..s.end {
                counts[s.row as usize * lattice.nx as usize + m as usize] += 1;
            }
        });
    }
    counts
}

fn lattice_strategy() -> impl Strategy<Value = SampleLattice> {
    prop_oneof![
        Just(SampleLattice::pixel_centres(32, 32)),
        (-0.5..0.5f64, 0.2..1.3f64, -0.5..0.5f64, 0.2..1.3f64).prop_map(|(x0, dx, y0, dy)| {
            SampleLattice {
                x0,
                dx,
                nx: (33.0 / dx) as u32,
                y0,
                dy,
                ny: (33.0 / dy) as u32,
            }
        }),
    ]
}

fn snap(v: f64, grid: Option<f64>) -> f64 {
    grid.map_or(v, |g| (v / g).round() * g)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 96,
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct("proptest-regressions/raster.txt"),
        )),
        ..ProptestConfig::default()
    })]

    /// A random convex polygon (points on an ellipse) cut into a triangle fan around an interior
    /// point: every sample of the polygon is hit exactly once, none outside. With snapping the
    /// vertices and the centre sit on the half-pixel grid, so edges and the shared centre pass
    /// exactly through pixel centres.
    #[test]
    fn triangle_fan_is_watertight(
        centre in (10.0..22.0f64, 10.0..22.0f64),
        radii in (2.0..10.0f64, 2.0..10.0f64),
        gaps in prop::collection::vec(0.2..1.0f64, 3..10),
        weights in prop::collection::vec(0.05..1.0f64, 10),
        grid in prop_oneof![Just(None), Just(Some(0.5)), Just(Some(0.25))],
        lattice in lattice_strategy(),
    ) {
        let total: f64 = gaps.iter().sum();
        let mut angle = 0.0;
        let mut region = Vec::new();
        for g in &gaps {
            angle += g / total * std::f64::consts::TAU;
            let p = DVec2::new(
                snap(centre.0 + radii.0 * angle.cos(), grid),
                snap(centre.1 + radii.1 * angle.sin(), grid),
            );
            if region.last() != Some(&p) && region.first() != Some(&p) {
                region.push(p);
            }
        }
        prop_assume!(region.len() >= 3 && is_convex(&region) && signed_area(&region) > 0.5);
        let wsum: f64 = weights[..region.len()].iter().sum();
        let c = region.iter().zip(&weights).map(|(p, w)| *p * *w).sum::<DVec2>() / wsum;
        let c = DVec2::new(snap(c.x, grid), snap(c.y, grid));
        prop_assume!(naive_inside(&region, c) == Some(true));

        let mut fan = ScreenScene::new(32, 32, Vec3::ZERO);
        for k in 0..region.len() {
            let tri = [c, region[k], region[(k + 1) % region.len()]];
            prop_assert!(fan.push_flat(&tri, 0.5, Vec3::ONE).is_some());
        }
        let counts = hit_counts(&fan, &lattice);
        let mut whole = ScreenScene::new(32, 32, Vec3::ZERO);
        whole.push_flat(&region, 0.5, Vec3::ONE).unwrap();
        let expected = hit_counts(&whole, &lattice);
        for k in 0..lattice.ny {
            for m in 0..lattice.nx {
                let idx = (k * lattice.nx + m) as usize;
                let p = DVec2::new(lattice.x(m), lattice.y(k));
                prop_assert!(counts[idx] <= 1, "sample {:?} hit {} times", p, counts[idx]);
                prop_assert_eq!(counts[idx], expected[idx], "sample {:?}", p);
                if let Some(inside) = naive_inside(&region, p) {
                    prop_assert_eq!(expected[idx] == 1, inside, "sample {:?}", p);
                }
            }
        }
    }

    /// A rectangle tiled by a jittered grid of quads, each split into two triangles along a
    /// random diagonal: every sample with `x0 ≤ x < x1`, `y0 ≤ y < y1` is hit exactly once and
    /// no other.
    #[test]
    fn jittered_quad_grid_is_watertight(
        origin in (0.0..4.0f64, 0.0..4.0f64),
        cells in (1usize..7, 1usize..7),
        cell in (2.0..4.5f64, 2.0..4.5f64),
        jitter in prop::collection::vec(-0.25..0.25f64, 2 * 8 * 8),
        diagonals in prop::collection::vec(any::<bool>(), 7 * 7),
        grid in prop_oneof![Just(None), Just(Some(0.5)), Just(Some(0.25))],
        lattice in lattice_strategy(),
    ) {
        let (nx, ny) = cells;
        let (x0, y0) = (snap(origin.0, grid), snap(origin.1, grid));
        let (cw, ch) = (snap(cell.0, grid), snap(cell.1, grid));
        let (x1, y1) = (x0 + nx as f64 * cw, y0 + ny as f64 * ch);
        let vertex = |a: usize, b: usize| {
            let idx = 2 * (b * 8 + a);
            let x = if a == 0 { x0 } else if a == nx { x1 } else {
                snap(x0 + a as f64 * cw + jitter[idx] * cw, grid)
            };
            let y = if b == 0 { y0 } else if b == ny { y1 } else {
                snap(y0 + b as f64 * ch + jitter[idx + 1] * ch, grid)
            };
            DVec2::new(x, y)
        };
        let mut scene = ScreenScene::new(32, 32, Vec3::ZERO);
        for b in 0..ny {
            for a in 0..nx {
                let q = [vertex(a, b), vertex(a + 1, b), vertex(a + 1, b + 1), vertex(a, b + 1)];
                let tris = if diagonals[b * 7 + a] {
                    [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
                } else {
                    [[q[0], q[1], q[3]], [q[1], q[2], q[3]]]
                };
                for t in tris {
                    prop_assert!(scene.push_flat(&t, 0.5, Vec3::ONE).is_some());
                }
            }
        }
        let counts = hit_counts(&scene, &lattice);
        for k in 0..lattice.ny {
            for m in 0..lattice.nx {
                let (x, y) = (lattice.x(m), lattice.y(k));
                let want = u32::from(x0 <= x && x < x1 && y0 <= y && y < y1);
                prop_assert_eq!(counts[(k * lattice.nx + m) as usize], want, "sample ({}, {})", x, y);
            }
        }
    }
}

/// Renders with every method under test.
fn renderers() -> Vec<Method> {
    let ss = |p, w| Method::from(SupersampleOptions::new(p, w));
    vec![
        Method::Point,
        ss(SamplePattern::Grid(3), DownFilter::Pattern),
        ss(SamplePattern::RotatedGrid, DownFilter::Kernel),
        ss(SamplePattern::Jittered(2), DownFilter::Kernel),
        ss(SamplePattern::Binomial5, DownFilter::Pattern),
    ]
}

#[test]
fn depth_test_is_order_independent_with_ties_in_the_tie_order() {
    let v = DVec2::new;
    let mut scene = ScreenScene::new(20, 16, Vec3::ZERO);
    let red = Vec3::new(1.0, 0.0, 0.0);
    let green = Vec3::new(0.0, 1.0, 0.0);
    let blue = Vec3::new(0.0, 0.0, 1.0);
    // 0: far green square; 1: near red square; 2: blue square at exactly red's depth; 3 and 4:
    // two overlapping squares on the same sloped plane (identical depths where they overlap).
    scene
        .push_flat(&rect(1.0, 1.0, 12.0, 9.0), 0.8, green)
        .unwrap();
    scene
        .push_flat(&rect(4.0, 3.0, 10.0, 12.0), 0.3, red)
        .unwrap();
    scene
        .push_flat(&rect(7.0, 5.0, 15.0, 14.0), 0.3, blue)
        .unwrap();
    let slope = Plane {
        a: 0.013,
        b: -0.007,
        c: 0.5,
    };
    for (k, (x0, x1, col)) in [(12.3, 17.3, green), (14.1, 19.6, red)]
        .into_iter()
        .enumerate()
    {
        let id = scene
            .push_flat(&[v(x0, 0.2), v(x1, 0.2), v(x1, 6.7), v(x0, 6.7)], 0.5, col)
            .unwrap();
        scene.polygons[id as usize].depth = slope;
        assert_eq!(id as usize, 3 + k);
    }
    let mut reversed = scene.clone();
    reversed.polygons.reverse(); // ids travel with the polygons
    let mut rotated = scene.clone();
    rotated.polygons.rotate_left(2);
    // At equal depth the polygon first in the tie order is in front.
    let p = &scene.polygons;
    let first = |a: usize, b: usize| {
        if tie_order(&p[a], &p[b]).is_lt() {
            a
        } else {
            b
        }
    };
    let colour = |k: usize| p[k].vertices[0].color;
    for r in renderers() {
        let a = r.render(&scene, Filter::Box).unwrap().image;
        assert_eq!(
            a,
            r.render(&reversed, Filter::Box).unwrap().image,
            "{}",
            r.label()
        );
        assert_eq!(
            a,
            r.render(&rotated, Filter::Box).unwrap().image,
            "{}",
            r.label()
        );
        // Pixels well inside: red over green; red (1) or blue (2) at equal depth; one sloped
        // square (3 or 4) over the other on the shared plane.
        assert_eq!(a.get(5, 4), red, "{}", r.label());
        assert_eq!(a.get(8, 7), colour(first(1, 2)), "{}", r.label());
        assert_eq!(a.get(12, 12), blue, "{}", r.label());
        assert_eq!(a.get(2, 2), green, "{}", r.label());
        assert_eq!(a.get(15, 3), colour(first(3, 4)), "{}", r.label());
        assert_eq!(a.get(18, 3), red, "{}", r.label());
        assert_eq!(a.get(18, 14), Vec3::ZERO, "{}", r.label());
    }
}

#[test]
fn point_sampler_matches_a_naive_nearest_polygon_search() {
    let mut rng = Rng(7);
    let mut scene = ScreenScene::new(24, 20, Vec3::splat(0.25));
    for _ in 0..12 {
        let tri: Vec<DVec2> = (0..3)
            .map(|_| DVec2::new(rng.range(-2.0, 26.0), rng.range(-2.0, 22.0)))
            .collect();
        let color = Vec3::new(rng.unit() as f32, rng.unit() as f32, rng.unit() as f32);
        // Depths on a coarse set so that ties occur.
        let z = (rng.unit() * 4.0).floor() / 4.0;
        scene.push_flat(&tri, z, color);
    }
    let image = Method::Point
        .render(&scene, Filter::Gaussian)
        .unwrap()
        .image;
    let mut checked = 0;
    'pixels: for j in 0..20 {
        for i in 0..24 {
            let p = DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
            let mut best: Option<(f64, &ScreenPolygon, Vec3)> = None;
            for poly in &scene.polygons {
                match naive_inside(&poly.point_vec(), p) {
                    None => continue 'pixels,
                    Some(false) => {}
                    Some(true) => {
                        let z = poly.depth.at(p.x, p.y);
                        if best.is_none_or(|(bz, b, _)| {
                            z < bz || z == bz && tie_order(poly, b).is_lt()
                        }) {
                            best = Some((z, poly, poly.color.at(p.x, p.y)));
                        }
                    }
                }
            }
            let want = best.map_or(scene.background, |b| b.2);
            assert_eq!(image.get(i, j), want, "pixel ({i}, {j})");
            checked += 1;
        }
    }
    assert!(checked > 400, "only {checked} pixels were unambiguous");
}

/// splitmix64, for reproducible random scenes.
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

fn random_triangle(rng: &mut Rng, size: f64) -> Vec<DVec2> {
    loop {
        let t: Vec<DVec2> = (0..3)
            .map(|_| DVec2::new(rng.range(1.0, size - 1.0), rng.range(1.0, size - 1.0)))
            .collect();
        let area = signed_area(&t);
        if area.abs() > 4.0 {
            // Screen-clockwise (positive area), as the clipper and the naive test expect.
            return if area > 0.0 {
                t
            } else {
                t.into_iter().rev().collect()
            };
        }
    }
}

#[test]
fn supersampled_box_coverage_converges_to_exact_area() {
    let mut rng = Rng(1977);
    let tris: Vec<_> = (0..12).map(|_| random_triangle(&mut rng, 16.0)).collect();
    let mut errors = Vec::new();
    for n in [2, 4, 8, 16] {
        let opts = SupersampleOptions::new(SamplePattern::Grid(n), DownFilter::Pattern);
        let kernel_box = SupersampleOptions::new(SamplePattern::Grid(n), DownFilter::Kernel);
        let (mut sum, mut count, mut max) = (0.0, 0usize, 0.0f64);
        for tri in &tris {
            let mut scene = ScreenScene::new(16, 16, Vec3::ZERO);
            scene.push_flat(tri, 0.5, Vec3::ONE).unwrap();
            let out = Method::from(opts).render(&scene, Filter::Mitchell).unwrap(); // pattern weights ignore the filter
            let boxed = Method::from(kernel_box)
                .render(&scene, Filter::Box)
                .unwrap();
            for j in 0..16 {
                for i in 0..16 {
                    let px = rect(i as f64, j as f64, i as f64 + 1.0, j as f64 + 1.0);
                    let exact = signed_area(&intersect(tri, &px));
                    let got = out.image.get(i, j).x as f64;
                    assert!((boxed.image.get(i, j).x as f64 - got).abs() < 1e-6);
                    if exact > 0.0 && exact < 1.0 {
                        let e = (got - exact).abs();
                        sum += e;
                        max = max.max(e);
                        count += 1;
                    }
                }
            }
        }
        let mean = sum / count as f64;
        println!("grid:{n:<2} mean |error| {mean:.5} max {max:.4} over {count} edge pixels");
        errors.push(mean);
    }
    for w in errors.windows(2) {
        assert!(w[1] < 0.75 * w[0], "error did not fall: {errors:?}");
    }
    assert!(errors[3] < 0.01, "grid:16 error {}", errors[3]);
}

#[test]
fn kernel_down_filter_keeps_a_uniform_colour_exactly() {
    use SamplePattern::*;
    let color = Vec3::new(0.3, 0.6, 0.9);
    let mut scene = ScreenScene::new(9, 7, Vec3::ZERO);
    scene
        .push_flat(&rect(-3.0, -3.0, 12.0, 10.0), 0.5, color)
        .unwrap();
    for pattern in [Grid(4), RotatedGrid, Jittered(3), Grid3, Binomial5] {
        for filter in Filter::ALL {
            let out = Method::from(SupersampleOptions::new(pattern, DownFilter::Kernel))
                .render(&scene, filter)
                .unwrap();
            for (k, p) in out.image.pixels.iter().enumerate() {
                assert_eq!(*p, color, "{pattern} {filter} pixel {k}");
            }
        }
    }
}

/// Naive twin of the whole supersampler for one flat white triangle on black: each pixel is
/// the normalized weighted sum, over all sub-samples of the image, of the naive inside test.
fn naive_supersample(
    tri: &[DVec2],
    size: u32,
    opts: SupersampleOptions,
    filter: Filter,
) -> Option<Vec<f64>> {
    let p = opts.pattern;
    let mut inside = Vec::new();
    for j in 0..size {
        for i in 0..size {
            for (ox, oy) in p.offsets(i, j) {
                let s = DVec2::new(i as f64 + 0.5 + ox, j as f64 + 0.5 + oy);
                inside.push((s, f64::from(u8::from(naive_inside(tri, s)?))));
            }
        }
    }
    let spp = p.samples_per_pixel();
    let own = p.weights();
    let mut out = Vec::new();
    for j in 0..size {
        for i in 0..size {
            let c = DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
            let (mut acc, mut wsum) = (0.0, 0.0);
            match opts.weights {
                DownFilter::Pattern => {
                    let base = (j * size + i) as usize * spp;
                    for (s, w) in own.iter().enumerate() {
                        acc += w * inside[base + s].1;
                        wsum += w;
                    }
                }
                DownFilter::Kernel => {
                    for &(s, v) in &inside {
                        let w = filter.eval(s.x - c.x) * filter.eval(s.y - c.y);
                        acc += w * v;
                        wsum += w;
                    }
                }
            }
            out.push(acc / wsum);
        }
    }
    Some(out)
}

#[test]
fn supersampler_matches_its_naive_twin_for_every_pattern_and_down_filter() {
    use SamplePattern::*;
    let mut rng = Rng(42);
    let mut compared = 0;
    for round in 0..6 {
        let tri = random_triangle(&mut rng, 12.0);
        let mut scene = ScreenScene::new(12, 12, Vec3::ZERO);
        scene.push_flat(&tri, 0.5, Vec3::ONE).unwrap();
        for pattern in [Grid(3), RotatedGrid, Jittered(3), Grid3, Binomial5] {
            for (weights, filter) in [
                (DownFilter::Pattern, Filter::Box),
                (DownFilter::Kernel, Filter::Tent1),
                (DownFilter::Kernel, Filter::Tent2),
                (DownFilter::Kernel, Filter::Mitchell),
            ] {
                let opts = SupersampleOptions::new(pattern, weights);
                let Some(want) = naive_supersample(&tri, 12, opts, filter) else {
                    continue; // a sub-sample within 1e-9 of an edge: rounding may decide it
                };
                let got = Method::from(opts).render(&scene, filter).unwrap().image;
                for (k, (g, w)) in got.pixels.iter().zip(&want).enumerate() {
                    assert!(
                        (g.x as f64 - w).abs() < 1e-5,
                        "round {round} {} {filter}: pixel {k}: {} vs {w}",
                        opts.label_for(filter),
                        g.x
                    );
                }
                compared += 1;
            }
        }
    }
    assert!(compared >= 100, "{compared}");
}

#[test]
fn wide_kernels_read_neighbouring_pixels_sub_samples() {
    // White for x < 8 over the whole height, black beyond; grid:8 sub-samples.
    let n = 8;
    let mut scene = ScreenScene::new(16, 9, Vec3::ZERO);
    scene
        .push_flat(&rect(-2.0, -2.0, 8.0, 11.0), 0.5, Vec3::ONE)
        .unwrap();
    let xs: Vec<f64> = (0..16 * n).map(|m| (m as f64 + 0.5) / n as f64).collect();
    let opts = SupersampleOptions::new(SamplePattern::Grid(n), DownFilter::Kernel);
    for (filter, i) in [
        (Filter::Box, 8),
        (Filter::Tent2, 8),
        (Filter::Mitchell, 9),
        (Filter::Gaussian, 8),
    ] {
        let c = i as f64 + 0.5;
        let weight = |x: f64| filter.eval(x - c);
        let want = xs
            .iter()
            .filter(|&&x| x < 8.0)
            .map(|&x| weight(x))
            .sum::<f64>()
            / xs.iter().map(|&x| weight(x)).sum::<f64>();
        let got = Method::from(opts)
            .render(&scene, filter)
            .unwrap()
            .image
            .get(i, 4)
            .x as f64;
        let continuous = filter.partial_sum(8.0 - c);
        println!("{filter} at pixel {i}: {got:.6} (naive {want:.6}, continuous {continuous:.6})");
        assert!((got - want).abs() < 1e-6, "{filter}");
        assert!((got - continuous).abs() < 0.01, "{filter}");
        match filter {
            Filter::Box => assert_eq!(got, 0.0),
            Filter::Mitchell => assert!(got < 0.0, "mitchell's negative lobe"),
            _ => assert!(got > 0.05),
        }
    }
}

#[test]
fn jittered_is_deterministic_stratified_and_varies_within_its_tile() {
    let n = 4;
    let p = SamplePattern::Jittered(n);
    for j in 0..2 * JITTER_TILE {
        for i in 0..2 * JITTER_TILE {
            let o = p.offsets(i, j);
            assert_eq!(o, p.offsets(i + JITTER_TILE, j + 2 * JITTER_TILE));
            for a in 0..n {
                for b in 0..n {
                    let (x, y) = o[(a * n + b) as usize];
                    let cell = |v: f64| ((v + 0.5) * n as f64).floor() as u32;
                    assert_eq!(
                        (cell(x), cell(y)),
                        (b, a),
                        "pixel ({i}, {j}) stratum ({b}, {a})"
                    );
                }
            }
        }
    }
    let mut patterns: Vec<_> = (0..JITTER_TILE * JITTER_TILE)
        .map(|k| format!("{:?}", p.offsets(k % JITTER_TILE, k / JITTER_TILE)))
        .collect();
    patterns.sort();
    patterns.dedup();
    assert_eq!(patterns.len(), (JITTER_TILE * JITTER_TILE) as usize);

    let mut rng = Rng(5);
    let mut scene = ScreenScene::new(16, 16, Vec3::ZERO);
    scene
        .push_flat(&random_triangle(&mut rng, 16.0), 0.5, Vec3::ONE)
        .unwrap();
    let opts = SupersampleOptions::new(p, DownFilter::Kernel);
    assert_eq!(
        Method::from(opts)
            .render(&scene, Filter::Tent2)
            .unwrap()
            .image,
        Method::from(opts)
            .render(&scene, Filter::Tent2)
            .unwrap()
            .image
    );
}

#[test]
fn stats_count_samples_bytes_and_phases() {
    let mut scene = ScreenScene::new(10, 6, Vec3::ZERO);
    scene
        .push_flat(&rect(0.0, 0.0, 4.0, 3.0), 0.5, Vec3::ONE)
        .unwrap();
    scene
        .push_flat(&rect(2.0, 1.0, 6.0, 4.0), 0.4, Vec3::ONE)
        .unwrap();
    let point = Method::Point.render(&scene, Filter::Box).unwrap().stats;
    assert_eq!(point.samples, 12 + 12);
    assert_eq!(point.bytes, 60 * (12 + 8));
    let names: Vec<_> = point.phases.iter().map(|p| p.name).collect();
    assert_eq!(names, ["draw"]);
    let opts = SupersampleOptions::new(SamplePattern::Grid(4), DownFilter::Kernel);
    let ss = Method::from(opts)
        .render(&scene, Filter::Tent2)
        .unwrap()
        .stats;
    assert_eq!(ss.method, "supersample grid:4 tent2");
    assert_eq!(ss.samples, 16 * 24);
    assert_eq!(ss.bytes, 60 * 16 * (12 + 8) + 60 * 12);
    assert_eq!(ss.bytes_per_pixel, (16 * 20 + 12) as f64);
    let names: Vec<_> = ss.phases.iter().map(|p| p.name).collect();
    assert_eq!(names, ["draw", "filter"]);
}

#[test]
fn out_of_range_grid_sizes_are_refused() {
    let mut scene = ScreenScene::new(4, 4, Vec3::ZERO);
    scene
        .push_flat(&rect(0.0, 0.0, 2.0, 4.0), 0.5, Vec3::ONE)
        .unwrap();
    for n in [0, 65] {
        let method = Method::from(SupersampleOptions::new(
            SamplePattern::Grid(n),
            DownFilter::Pattern,
        ));
        let err = method.render(&scene, Filter::Box).unwrap_err();
        assert!(matches!(err, RenderError::Knob(_)), "{err}");
        assert!(err.to_string().contains(&format!("grid = {n}")), "{err}");
    }
}
