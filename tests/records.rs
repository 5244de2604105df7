//! The coverage-record z-buffer: accuracy against the exact reference, order
//! independence, a surface drawn behind an earlier edge, seams, tagging, energy and bounded
//! memory. Every figure is printed (`cargo test --release --test records -- --nocapture`).

mod support;

use glam::{DVec2, Vec3};
use prefilter::coverage::tiler::FilterTiler;
use prefilter::coverage::{Coverage, CoverageMode, MaskCoverage};
use prefilter::filter::Filter;
use prefilter::geometry::{ScreenScene, clip};
use prefilter::imaging::LinearImage;
use prefilter::metrics::{energy, footprint_inside, seam_deviation};
use proptest::prelude::*;
use support::{FLAT_SCENES, REFERENCE, permuted, render, rmse, run, screen, screen_at};

/// Size of the accuracy scenes (the Crow pattern needs more pixels to show its structure).
fn size_of(name: &str) -> u32 {
    if name == "crow-parabolas" { 128 } else { 64 }
}

#[test]
fn records_are_within_1e_3_of_the_reference_and_beat_4x4_supersampling() {
    println!(
        "{:20} {:6} {:>10} {:>10}",
        "scene", "filter", "records", "ss 4x4"
    );
    for name in FLAT_SCENES {
        let n = size_of(name);
        // t = 3 puts the animated scenes' edges off the pixel grid (still scenes ignore it).
        let s = screen_at(name, n, n, 3.0);
        for f in [Filter::Box, Filter::Tent2] {
            let reference = render(REFERENCE, &s, f);
            let rec = rmse(&render("records", &s, f), &reference);
            let ss = rmse(&render("supersample/4", &s, f), &reference);
            println!("{name:20} {f:6} {rec:10.2e} {ss:10.2e}");
            assert!(rec < 1e-3, "{name} {f}: records RMSE {rec:e}");
            assert!(rec < ss, "{name} {f}: records {rec:e} not below 4x4 {ss:e}");
        }
    }
}

/// A plain z-buffer that blends each polygon's filtered coverage as alpha where its centre
/// depth passes the test — what a depth buffer does without records.
fn alpha_zbuffer(scene: &ScreenScene, filter: Filter) -> LinearImage {
    let coverage = Coverage::new(filter, CoverageMode::Exact).unwrap();
    let (w, h) = (scene.width, scene.height);
    let mut image = LinearImage::filled(w, h, scene.background);
    let mut depth = vec![f64::INFINITY; scene.pixel_count()];
    let mut tiler = FilterTiler::new();
    for p in &scene.polygons {
        tiler.tile(&coverage, &p.point_vec(), w, h, |i, j, f| {
            let c = DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
            let k = (j * w + i) as usize;
            let z = p.depth.at(c.x, c.y);
            if z < depth[k] {
                depth[k] = z;
                image.pixels[k] =
                    p.color.at(c.x, c.y) * f as f32 + image.pixels[k] * (1.0 - f as f32);
            }
        });
    }
    image
}

#[test]
fn a_surface_drawn_behind_an_earlier_edge_is_right_in_either_order() {
    let s = screen("behind-edge", 64, 64);
    let n = s.polygons.len();
    let reversed = permuted(&s, &(0..n).rev().collect::<Vec<_>>());
    for f in [Filter::Box, Filter::Tent2] {
        let reference = render(REFERENCE, &s, f);
        let near_first = render("records", &s, f);
        let far_first = render("records", &reversed, f);
        assert_eq!(
            near_first, far_first,
            "{f}: records depend on the drawing order"
        );
        let rec = rmse(&near_first, &reference);
        let naive_near_first = rmse(&alpha_zbuffer(&s, f), &reference);
        let naive_far_first = rmse(&alpha_zbuffer(&reversed, f), &reference);
        println!(
            "behind-edge {f}: records {rec:.2e}; alpha z-buffer near first {naive_near_first:.2e}, far first {naive_far_first:.2e}"
        );
        assert!(rec < 1e-3);
        assert!(
            naive_near_first > 10.0 * rec.max(1e-4),
            "the naive z-buffer should fail here"
        );
    }
}

/// Pixels whose footprint lies inside the convex hull of every vertex of `scene` (the plane
/// of a tessellated scene).
fn interior_of_hull(scene: &ScreenScene, radius: f64) -> prefilter::metrics::PixelMask {
    let mut pts: Vec<DVec2> = scene.polygons.iter().flat_map(|p| p.points()).collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    // Andrew's monotone chain, then put it in screen-clockwise order.
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::new();
    for pass in [false, true] {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass {
            Box::new(pts.iter().rev())
        } else {
            Box::new(pts.iter())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    if clip::signed_area(&hull) < 0.0 {
        hull.reverse();
    }
    footprint_inside(scene.width, scene.height, &hull, radius)
}

#[test]
fn no_seams_inside_tessellated_surfaces() {
    // Seams would let the background through: render over two backgrounds and compare.
    for name in ["tessellated-plane", "crease-mesh"] {
        let mut s = screen(name, 96, 96);
        for f in [Filter::Box, Filter::Tent2] {
            let inside = interior_of_hull(&s, f.radius());
            assert!(
                inside.count() > 1000,
                "{name}: {} interior pixels",
                inside.count()
            );
            s.background = Vec3::ZERO;
            let black = render("records", &s, f);
            s.background = Vec3::new(1.0, 0.5, 0.25);
            let coloured = render("records", &s, f);
            let mut worst = 0.0f32;
            for y in 0..s.height {
                for x in 0..s.width {
                    if inside.contains(x, y) {
                        worst =
                            worst.max((black.get(x, y) - coloured.get(x, y)).abs().max_element());
                    }
                }
            }
            println!(
                "{name} {f}: background leak inside {worst:.2e} over {} pixels",
                inside.count()
            );
            assert!(worst < 1e-5, "{name} {f}: seams leak {worst}");
            if name == "tessellated-plane" {
                let color = s.polygons[0].color.at(0.0, 0.0);
                let seam = seam_deviation(&black, color, &inside).unwrap();
                println!("  seam figure: max {:.2e} mean {:.2e}", seam.max, seam.mean);
                assert!(seam.max < 1e-5);
            }
        }
    }
}

#[test]
fn tagging_changes_cost_not_the_picture() {
    for name in ["rounded-cube", "crease-mesh", "tessellated-plane"] {
        let s = screen(name, 128, 128);
        let on = run("records", &s, Filter::Box);
        let off = run("records/tagging=off", &s, Filter::Box);
        let d = rmse(&on.image, &off.image);
        let share = on.stats.tagged_pixels as f64 / s.pixel_count() as f64;
        println!(
            "{name}: tagging on vs off RMSE {d:.2e}; tagged share {:.1}% (off: 100%); bytes/pixel {:.1} vs {:.1}",
            share * 100.0,
            on.stats.bytes_per_pixel,
            off.stats.bytes_per_pixel
        );
        assert!(d < 1e-3, "{name}: {d}");
        assert!(share < 0.25, "{name}: {share}");
        assert!(on.stats.bytes_per_pixel < off.stats.bytes_per_pixel);
    }
}

/// Settling (the default) against resolving every record, its plain twin: the same image bit
/// for bit, for every built-in scene (the benchmark ones small), filter and resolve; each
/// settled record is exactly one fragment the twin stored and this run did not.
#[test]
fn settling_changes_memory_not_the_picture() {
    let specs = [
        "records",
        "records/resolve=masks",
        "records/depth=center/k=2",
        "records/coverage=table:64:8/k=3",
        "records/tagging=off",
    ];
    let (mut settled, mut kept) = (0u64, 0u64);
    for pattern in prefilter::scene::patterns::all() {
        let s = screen(pattern.name, 48, 48);
        for f in Filter::ALL {
            for spec in specs {
                let on = run(spec, &s, f);
                let off = run(&format!("{spec}/settle=off"), &s, f);
                assert!(
                    on.image.pixels == off.image.pixels,
                    "{} {spec} {f}: images differ",
                    pattern.name
                );
                assert_eq!(off.stats.settled, 0);
                assert_eq!(
                    off.stats.fragments,
                    on.stats.fragments + on.stats.settled,
                    "{} {spec} {f}",
                    pattern.name
                );
                assert!(on.stats.record_bytes <= off.stats.record_bytes);
                settled += on.stats.settled;
                kept += on.stats.tagged_pixels - on.stats.settled;
            }
        }
    }
    println!("settled {settled} records, resolved {kept}");
    assert!(settled > 0 && kept > 0);
}

#[test]
fn small_objects_keep_their_energy() {
    let s = screen("small-objects", 128, 128);
    for f in [Filter::Box, Filter::Tent2] {
        let reference = render(REFERENCE, &s, f);
        let e = energy(&render("records", &s, f), &reference).unwrap();
        let p = energy(&render("point", &s, f), &reference).unwrap();
        println!(
            "small-objects {f}: records energy error {:.2e}, point {:.2e}",
            e.relative, p.relative
        );
        assert!(e.relative.abs() < 1e-3);
    }
}

/// The mask resolve (the tail and its bound are about masks; the geometric resolve is exact
/// where K holds the stack, see `tests/exact_resolve.rs`).
#[test]
fn memory_is_bounded_and_error_grows_smoothly_as_k_shrinks() {
    let s = screen("deep-stack", 64, 64);
    let reference = render(REFERENCE, &s, Filter::Box);
    // A slot holds a fragment, its 256-bit mask and (geometric resolve) its half-planes.
    let fragment_bytes = std::mem::size_of::<prefilter::raster::records::fragment::Fragment>()
        + std::mem::size_of::<prefilter::raster::records::geometry::FragmentGeometry>();
    println!(
        "{:>3} {:>10} {:>10} {:>9} {:>10}",
        "K", "RMSE", "bytes/px", "overflow", "tail folds"
    );
    let mut last = f64::INFINITY;
    for k in [12, 8, 6, 4, 3, 2, 1] {
        let r = run(&format!("records/resolve=masks/k={k}"), &s, Filter::Box);
        let e = rmse(&r.image, &reference);
        // Bound: the image (12 B/px), the sampled polygons (4) and the bands' depth scratch
        // (8 here, where one band is the whole image); tag bits and ranks; and per tagged pixel
        // K fragments with 256-bit masks plus bookkeeping and at most one tail.
        let per_record = k * (fragment_bytes + 32) + 64 + 32;
        let bound =
            24.0 + 1.0 + r.stats.tagged_pixels as f64 * per_record as f64 / s.pixel_count() as f64;
        println!(
            "{k:>3} {e:10.2e} {:10.1} {:>9} {:>10}   (bound {bound:.1})",
            r.stats.bytes_per_pixel, r.stats.overflows, r.stats.tail_folds
        );
        assert!(
            r.stats.bytes_per_pixel <= bound,
            "K={k}: {} > {bound}",
            r.stats.bytes_per_pixel
        );
        if k >= 12 {
            assert_eq!(r.stats.overflows, 0);
        } else {
            assert!(r.stats.overflows > 0);
        }
        // Error does not fall as K shrinks (beyond rounding-level noise below 1e-6).
        if last.is_finite() {
            assert!(
                e >= last * 0.9 || e < 1e-6,
                "K={k}: error fell from {last:e} to {e:e}"
            );
        }
        last = e;
    }
}

/// Small random-order tests on scenes that overflow K and that do not.
fn permutation_strategy(n: usize) -> impl Strategy<Value = Vec<usize>> {
    Just((0..n).collect::<Vec<_>>()).prop_shuffle()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn any_polygon_order_gives_the_same_image(order in permutation_strategy(12), seed in 0usize..3) {
        let (name, spec) = [
            ("deep-stack", "records/k=3"),
            ("deep-stack", "records"),
            ("small-objects", "records/depth=center"),
        ][seed];
        let s = screen(name, 32, 32);
        // Permute the first 12 polygons' positions among themselves, keep the rest.
        let mut full: Vec<usize> = (0..s.polygons.len()).collect();
        let m = order.len().min(full.len());
        let head: Vec<usize> = order.iter().copied().filter(|&k| k < m).collect();
        full[..head.len()].copy_from_slice(&head);
        full.reverse();
        let base = render(spec, &s, Filter::Tent2);
        let other = render(spec, &permuted(&s, &full), Filter::Tent2);
        prop_assert!(base == other, "{} {}: images differ", name, spec);
    }
}

/// A convex polygon, screen-clockwise: `n` vertices at sorted angles on an ellipse.
fn convex_polygon(center: (f64, f64), radii: (f64, f64), angles: &[f64]) -> Vec<DVec2> {
    let mut a = angles.to_vec();
    a.sort_by(f64::total_cmp);
    a.dedup_by(|x, y| (*x - *y).abs() < 1e-3);
    a.iter()
        .map(|t| DVec2::new(center.0 + radii.0 * t.cos(), center.1 + radii.1 * t.sin()))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The store keeps no masks: the resolve recomputes a fragment's mask from its whole
    /// polygon. It must be the mask the filtering tiler's row edges give at every pixel of
    /// every row, bit for bit.
    #[test]
    fn lazy_masks_equal_the_tilers_row_masks(
        center in (2.0f64..22.0, 2.0f64..22.0),
        radii in (0.05f64..9.0, 0.05f64..9.0),
        angles in proptest::collection::vec(0.0f64..std::f64::consts::TAU, 3..7),
        filter in 0usize..3,
        bits in 0usize..2,
    ) {
        let filter = [Filter::Box, Filter::Tent2, Filter::Mitchell][filter];
        let masks = MaskCoverage::new(filter, [64, 256][bits]).unwrap();
        let poly = convex_polygon(center, radii, &angles);
        prop_assume!(poly.len() >= 3 && clip::signed_area(&poly) > 1e-9);
        // The polygon meets the 24 × 24 image (centre and radii can put it outside; a box
        // meeting the image is not enough: a triangle can pass by its corner).
        let inside = clip::intersect(&poly, &clip::rect(0.0, 0.0, 24.0, 24.0));
        prop_assume!(inside.len() >= 3 && clip::signed_area(&inside) > 1e-9);
        let mut tiler = FilterTiler::new();
        let (mut row_mask, mut whole) = (vec![0u64; masks.words()], vec![0u64; masks.words()]);
        let mut checked = 0;
        tiler.rows(filter.radius(), &poly, 24, 24, |row| {
            for i in row.span.clone() {
                let c = DVec2::new(i as f64 + 0.5, row.y as f64 + 0.5);
                masks.mask_edges_into(row.edges(), c, &mut row_mask);
                masks.mask_into(&poly, c, &mut whole);
                assert_eq!(row_mask, whole, "pixel ({i}, {}) of {poly:?}", row.y);
                checked += 1;
            }
        });
        prop_assert!(checked > 0);
    }

    /// A band's rows from `rows_within` are the whole walk's rows, bit for bit.
    #[test]
    fn band_rows_equal_the_whole_walks_rows(
        center in (2.0f64..30.0, 2.0f64..30.0),
        radii in (0.05f64..14.0, 0.05f64..14.0),
        angles in proptest::collection::vec(0.0f64..std::f64::consts::TAU, 3..8),
        band in (0u32..32, 1u32..12),
        filter in 0usize..3,
    ) {
        let r = [Filter::Box, Filter::Tent2, Filter::Mitchell][filter].radius();
        let poly = convex_polygon(center, radii, &angles);
        prop_assume!(poly.len() >= 3 && clip::signed_area(&poly) > 1e-9);
        let rows = band.0..(band.0 + band.1).min(32);
        let describe = |row: prefilter::coverage::tiler::Row<'_>| {
            let edges: Vec<_> = row.edges().map(|e| (e.top, e.bottom)).collect();
            (row.y, row.span.clone(), row.interior.clone(), format!("{edges:?}"))
        };
        let mut tiler = FilterTiler::new();
        let mut whole = Vec::new();
        tiler.rows(r, &poly, 32, 32, |row| {
            if rows.contains(&row.y) {
                whole.push(describe(row));
            }
        });
        let mut banded = Vec::new();
        tiler.rows_within(r, &poly, 32, rows.clone(), |row| banded.push(describe(row)));
        prop_assert_eq!(banded, whole);
    }
}
