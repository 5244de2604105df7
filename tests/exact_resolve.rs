//! The exact (geometric) resolve of the records method: accuracy against the exact
//! reference on every built-in flat scene beside the mask resolve, per-pixel exactness on
//! random layered triangles, bounds on visible weights, order independence, and the exact
//! split of two interpenetrating triangles.

mod support;

use glam::{DVec2, DVec3, Vec3};
use prefilter::filter::Filter;
use prefilter::geometry::ScreenScene;
use prefilter::raster::reference::{PixelPath, ReferenceImage, ReferenceOptions};
use support::{run, screen};

/// Scenes of the accuracy claim, with the image size and the records spec's extra knobs
/// (`deep-stack` with `K` above its 12 layers, so that it is resolved within `K`).
const SCENES: [(&str, u32, &str); 10] = [
    ("picket-fence", 64, ""),
    ("slender-triangle", 64, ""),
    ("small-objects", 64, ""),
    ("behind-edge", 64, ""),
    ("interpenetrating", 64, ""),
    ("deep-stack", 64, "/k=16"),
    ("tessellated-plane", 64, ""),
    ("siemens-star", 64, ""),
    ("cyclic-overlap", 64, ""),
    ("zone-plate", 64, ""),
];

/// The reference with 512² samples × 4 replicas per supersampled pixel (interpenetrating and
/// cyclic pixels): its standard error there is printed and stays well below 1e-4.
fn reference(scene: &ScreenScene, filter: Filter) -> ReferenceImage {
    ReferenceOptions::DEFAULT
        .with_samples_per_pixel(1 << 18)
        .render_detailed(scene, filter)
}

/// RMSE over all pixels, over the exactly computed ones only, and the RMS of the error in
/// units of the reference's standard error over the supersampled ones (about 1 when the image
/// is exact and the reference's only error is its noise).
fn rmse_against(image: &prefilter::imaging::LinearImage, r: &ReferenceImage) -> (f64, f64, f64) {
    let (mut all, mut exact, mut n_exact, mut z2, mut n_sampled) = (0.0, 0.0, 0usize, 0.0, 0usize);
    for (k, (p, v)) in image.pixels.iter().zip(&r.values).enumerate() {
        let d = DVec3::new(p.x as f64, p.y as f64, p.z as f64) - *v;
        let e = d.length_squared() / 3.0;
        all += e;
        if r.paths[k] == PixelPath::Exact {
            exact += e;
            n_exact += 1;
        } else if r.standard_errors[k] > 0.0 {
            z2 += e / (r.standard_errors[k] * r.standard_errors[k]);
            n_sampled += 1;
        }
    }
    (
        (all / image.pixels.len() as f64).sqrt(),
        (exact / n_exact.max(1) as f64).sqrt(),
        (z2 / n_sampled.max(1) as f64).sqrt(),
    )
}

#[test]
fn geometry_is_within_1e_4_of_the_reference_on_every_flat_scene() {
    println!(
        "{:18} {:6} {:>10} {:>10} {:>10} {:>10} {:>7} {:>8} {:>6} {:>9}",
        "scene",
        "filter",
        "geometry",
        "geo-exact",
        "masks64",
        "masks256",
        "sampled",
        "max-se",
        "z-rms",
        "fallbacks"
    );
    let mut worst = 0.0f64;
    for (name, size, knobs) in SCENES {
        let s = screen(name, size, size);
        for f in [Filter::Box, Filter::Tent2] {
            let r = reference(&s, f);
            let geo = run(&format!("records/resolve=geometry{knobs}"), &s, f);
            let m64 = run(&format!("records/resolve=masks/mask=64{knobs}"), &s, f).image;
            let m256 = run(&format!("records/resolve=masks/mask=256{knobs}"), &s, f).image;
            let (g, ge, z) = rmse_against(&geo.image, &r);
            let sampled = r.paths.iter().filter(|p| **p != PixelPath::Exact).count();
            let max_se = r.standard_errors.iter().fold(0.0f64, |a, &b| a.max(b));
            println!(
                "{name:18} {f:6} {g:10.2e} {ge:10.2e} {:10.2e} {:10.2e} {sampled:7} {max_se:8.1e} {z:6.2} {:9}",
                rmse_against(&m64, &r).0,
                rmse_against(&m256, &r).0,
                geo.stats.resolve_fallbacks
            );
            assert!(
                max_se < 5e-5,
                "{name} {f}: reference standard error {max_se:.1e}"
            );
            assert!(
                z < 3.0,
                "{name} {f}: error {z:.2} standard errors at sampled pixels"
            );
            assert!(g <= 1e-4, "{name} {f}: geometry RMSE {g:.2e}");
            worst = worst.max(g);
        }
    }
    println!("worst geometry RMSE {worst:.2e}");
}

/// A fence of thin far bars partly behind coarser near bars (most pixels
/// hold two or more overlapping partial fragments), slanted so that edges cross pixels at
/// every phase.
fn fences(size: u32) -> ScreenScene {
    let mut s = ScreenScene::new(size, size, Vec3::new(0.1, 0.1, 0.1));
    let h = size as f64;
    let bar = |x0: f64, w: f64, slant: f64| {
        [
            DVec2::new(x0, -1.0),
            DVec2::new(x0 + w, -1.0),
            DVec2::new(x0 + w + slant * (h + 2.0), h + 1.0),
            DVec2::new(x0 + slant * (h + 2.0), h + 1.0),
        ]
    };
    let mut x = -4.0;
    while x < h + 2.0 {
        s.push_flat(&bar(x, 1.3, 0.07), 0.2, Vec3::new(0.9, 0.6, 0.2));
        x += 2.9;
    }
    let mut x = -4.0;
    while x < h + 2.0 {
        s.push_flat(&bar(x, 0.35, 0.02), 0.6, Vec3::new(0.2, 0.5, 1.0));
        x += 0.83;
    }
    s
}

#[test]
fn thin_bars_behind_coarse_bars_are_exact_where_masks_are_not() {
    let s = fences(48);
    for f in [Filter::Box, Filter::Tent2] {
        let r = reference(&s, f);
        assert!(r.paths.iter().all(|p| *p == PixelPath::Exact));
        let geo = run("records/resolve=geometry", &s, f);
        let (g, _, _) = rmse_against(&geo.image, &r);
        let mut line = format!("fences {f:6} geometry {g:.2e}");
        for bits in [64, 256, 1024] {
            let m = run(&format!("records/resolve=masks/mask={bits}"), &s, f).image;
            line += &format!("  masks{bits} {:.2e}", rmse_against(&m, &r).0);
        }
        println!("{line}  fallbacks {}", geo.stats.resolve_fallbacks);
        assert_eq!(geo.stats.resolve_fallbacks, 0);
        assert!(g <= 1e-6, "{f}: {g:.2e}");
    }
}

/// Two triangles, each covering the whole pixel `[4, 5] × [4, 5]` in `x` and one of them only
/// its lower half, whose depth planes cross along `x = 4.75`: the lower one is in front left
/// of that line. So the visible split is the rectangle `[4, 4.75] × [4.5, 5]` for the lower
/// triangle and the rest of the footprint for the other; its filtered weight is
/// `(S(0.25) − S(−r)) (S(r) − S(0))` in offsets from the centre, with `S` the partial sum.
#[test]
fn interpenetrating_triangles_split_at_the_crossing_line() {
    for f in [Filter::Box, Filter::Tent1, Filter::Tent2, Filter::Mitchell] {
        let mut s = ScreenScene::new(9, 9, Vec3::ZERO);
        let (c1, c2) = (Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0));
        s.push_flat(
            &[
                DVec2::new(-20.0, -20.0),
                DVec2::new(60.0, -20.0),
                DVec2::new(-20.0, 60.0),
            ],
            0.5,
            c1,
        );
        s.push_flat(
            &[
                DVec2::new(-20.0, 4.5),
                DVec2::new(60.0, 4.5),
                DVec2::new(-20.0, 60.0),
            ],
            0.5,
            c2,
        );
        // Slope the second: z = 0.5 + 0.01 (x − 4.75), nearer (smaller) left of x = 4.75.
        let p = &mut s.polygons[1];
        p.depth = prefilter::geometry::Plane {
            a: 0.01,
            b: 0.0,
            c: 0.5 - 0.0475,
        };
        for v in &mut p.vertices {
            v.z = p.depth.at(v.pos.x, v.pos.y);
        }
        let out = run("records/resolve=geometry/tagging=off", &s, f);
        let r = f.radius();
        let lower =
            (f.partial_sum(0.25) - f.partial_sum(-r)) * (f.partial_sum(r) - f.partial_sum(0.0));
        let got = out.image.pixels[4 * 9 + 4];
        println!(
            "{f:8} blue weight {:.12} exact {lower:.12}, red {:.12} exact {:.12}",
            got.z,
            got.x,
            1.0 - lower
        );
        assert!((f64::from(got.z) - lower).abs() < 1e-6, "{f}");
        assert!((f64::from(got.x) - (1.0 - lower)).abs() < 1e-6, "{f}");
        assert_eq!(out.stats.resolve_fallbacks, 0);
    }
}

/// A random set of triangles over an 8 × 8 image, each at its own constant depth.
fn layered(
    tris: &[[(f64, f64); 3]],
    depth_order: &[usize],
    colors: &[(f32, f32, f32)],
) -> ScreenScene {
    let mut s = ScreenScene::new(8, 8, Vec3::new(0.05, 0.1, 0.15));
    let n = tris.len();
    for (k, t) in tris.iter().enumerate() {
        let pts: Vec<DVec2> = t.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
        let z = 0.1 + 0.8 * depth_order[k] as f64 / n as f64;
        let c = colors[k];
        s.push_flat(&pts, z, Vec3::new(c.0, c.1, c.2));
    }
    s
}

fn triangles(n: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = ScreenScene> {
    n.prop_flat_map(|n| {
        (
            prop::collection::vec(prop::array::uniform3((-1.0f64..9.0, -1.0f64..9.0)), n),
            Just((0..n).collect::<Vec<_>>()).prop_shuffle(),
            prop::collection::vec((0.0f32..1.0, 0.0f32..1.0, 0.0f32..1.0), n),
        )
    })
    .prop_map(|(t, d, c)| layered(&t, &d, &c))
}

const FILTERS: [Filter; 3] = [Filter::Box, Filter::Tent2, Filter::Mitchell];

/// The record at the pixel centred on `c` of the polygons of `s` in `order` (nearest first)
/// that reach it: fragments with their exact `F` (as `f32`), their geometry, and the exact `F`.
fn record_at(
    s: &ScreenScene,
    order: &[usize],
    f: Filter,
    c: DVec2,
) -> (
    Vec<prefilter::raster::records::fragment::Layer>,
    Vec<prefilter::raster::records::geometry::FragmentGeometry>,
    Vec<f64>,
) {
    use prefilter::coverage::exact::coverage;
    use prefilter::raster::records::fragment::Layer;
    use prefilter::raster::records::geometry::{FragmentGeometry, edge_planes};
    let (mut frags, mut geos, mut exact_f) = (vec![], vec![], vec![]);
    for &k in order {
        let p = &s.polygons[k];
        let pts = p.point_vec();
        let cov = coverage(&pts, f, c);
        if cov == 0.0 {
            continue;
        }
        frags.push(Layer {
            depth: p.depth.c as f32,
            coverage: cov as f32,
            color: p.color.at(c.x, c.y),
            ..Layer::default()
        });
        geos.push(FragmentGeometry::new(
            &pts,
            &edge_planes(&pts),
            p.depth,
            c,
            f.radius(),
        ));
        exact_f.push(cov);
    }
    (frags, geos, exact_f)
}

/// The polygons of `s` nearest first (constant depths).
fn nearest_first(s: &ScreenScene) -> Vec<usize> {
    let mut order: Vec<usize> = (0..s.polygons.len()).collect();
    order.sort_by(|&a, &b| s.polygons[a].depth.c.total_cmp(&s.polygons[b].depth.c));
    order
}

#[test]
fn a_full_last_fragment_takes_the_rest_of_the_footprint() {
    use prefilter::raster::records::geometry::{
        DEFAULT_PIECE_BUDGET, GeometryScratch, visible_weights, visible_weights_plain,
    };
    // Two triangles cutting the pixel at (4, 4) in front of a square covering it.
    let mut s = ScreenScene::new(8, 8, Vec3::ZERO);
    let tri = |p: [(f64, f64); 3]| p.map(|(x, y)| DVec2::new(x, y));
    s.push_flat(&tri([(3.9, 3.7), (5.3, 4.1), (4.2, 5.6)]), 0.2, Vec3::X);
    s.push_flat(&tri([(3.0, 3.0), (5.2, 3.6), (3.4, 5.1)]), 0.3, Vec3::Y);
    s.push_flat(
        &prefilter::geometry::clip::rect(-1.0, -1.0, 9.0, 9.0),
        0.9,
        Vec3::Z,
    );
    // The fast and the plain weights at the pixel (4, 4), and the geometry.
    let both = |s: &ScreenScene, order: &[usize], f: Filter| {
        let (budget, c) = (DEFAULT_PIECE_BUDGET as usize, DVec2::new(4.5, 4.5));
        let (frags, geos, _) = record_at(s, order, f, c);
        let (mut a, mut b) = (GeometryScratch::default(), GeometryScratch::default());
        let fast = visible_weights(&frags, &geos, f, c, budget, true, &mut a).map(<[f64]>::to_vec);
        let plain = visible_weights_plain(&frags, &geos, f, c, budget, &mut b).map(<[f64]>::to_vec);
        (fast.unwrap(), plain.unwrap(), geos)
    };
    for f in FILTERS {
        let (fast, plain, geos) = both(&s, &[0, 1, 2], f);
        assert!(geos[2].is_full());
        assert_eq!(fast[..2], plain[..2], "{f}");
        assert_eq!(fast[2], 1.0 - (fast[0] + fast[1]), "{f}");
        assert!(fast[2] > 0.0 && fast[2] < 1.0, "{f}: {}", fast[2]);
        let bound = f64::from(f32::EPSILON) * (fast[0].abs() + fast[1].abs()) + 1e-12;
        assert!(
            (fast[2] - plain[2]).abs() <= bound,
            "{f}: {} vs {}",
            fast[2],
            plain[2]
        );
    }
    // Mitchell's negative lobes: a surface ending 1.5 px right of the centre weighs more than
    // the footprint, and the square behind it gets the negative rest.
    let mut s = ScreenScene::new(8, 8, Vec3::ZERO);
    s.push_flat(
        &tri([(-20.0, -20.0), (6.0, -20.0), (6.0, 40.0)]),
        0.2,
        Vec3::X,
    );
    s.push_flat(
        &prefilter::geometry::clip::rect(-1.0, -1.0, 9.0, 9.0),
        0.9,
        Vec3::Z,
    );
    let (fast, plain, _) = both(&s, &[0, 1], Filter::Mitchell);
    assert!(fast[0] > 1.0 && fast[1] < 0.0, "{fast:?}");
    assert_eq!(fast[1], 1.0 - fast[0]);
    assert!((fast[1] - plain[1]).abs() <= f64::from(f32::EPSILON) * fast[0] + 1e-12);
}

use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn geometry_equals_the_exact_reference_per_pixel(s in triangles(1..=6), fi in 0usize..3) {
        let f = FILTERS[fi];
        let r = ReferenceOptions::DEFAULT
            .with_mode(prefilter::raster::reference::ReferenceMode::Exact)
            .exact(&s, f)
            .expect("distinct constant depths are layered");
        for tagging in ["on", "off"] {
            let out = run(&format!("records/resolve=geometry/tagging={tagging}"), &s, f);
            prop_assert_eq!(out.stats.overflows, 0);
            prop_assert_eq!(out.stats.resolve_fallbacks, 0);
            for (k, (p, v)) in out.image.pixels.iter().zip(&r.values).enumerate() {
                let d = (DVec3::new(p.x as f64, p.y as f64, p.z as f64) - *v).abs().max_element();
                prop_assert!(d <= 1e-6, "{} tagging {}: pixel {} off by {:.2e}", f, tagging, k, d);
            }
        }
    }

    #[test]
    fn visible_pieces_never_exceed_f_nor_the_footprint(s in triangles(2..=7)) {
        use prefilter::raster::records::geometry::{
            DEFAULT_PIECE_BUDGET, GeometryScratch, visible_weights,
        };
        let f = Filter::Box;
        let mut scratch = GeometryScratch::default();
        let order = nearest_first(&s);
        let mut touched = 0;
        for j in 0..8 {
            for i in 0..8 {
                let c = DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
                let (frags, geos, exact_f) = record_at(&s, &order, f, c);
                let w = visible_weights(&frags, &geos, f, c, DEFAULT_PIECE_BUDGET as usize, true, &mut scratch)
                    .expect("within budget");
                let mut sum = 0.0;
                for (k, &v) in w.iter().enumerate() {
                    let bound = exact_f[k].max(f64::from(frags[k].coverage));
                    prop_assert!(v >= -1e-12 && v <= bound + 1e-12, "pixel {i},{j}: {v} vs F {bound} {:?}", geos[k]);
                    touched += usize::from(v < bound - 1e-9);
                    sum += v;
                }
                // An unoccluded fragment keeps its stored `F`, an `f32` (relative rounding
                // 2⁻²⁴); everything clipped is `f64`.
                let rounding: f64 = exact_f.iter().map(|f| f * f64::from(f32::EPSILON)).sum();
                prop_assert!(
                    sum <= 1.0 + rounding + 1e-12,
                    "pixel {i},{j}: visible weights sum to {sum}"
                );
            }
        }
        // Some fragments were really occluded (the bound was tested where it can fail).
        prop_assume!(touched > 0);
    }

    #[test]
    fn visible_weights_shortcut_equals_the_plain_path(s in triangles(1..=6), fi in 0usize..3) {
        use prefilter::raster::records::geometry::{
            DEFAULT_PIECE_BUDGET, GeometryScratch, visible_weights, visible_weights_plain,
        };
        let f = FILTERS[fi];
        let budget = DEFAULT_PIECE_BUDGET as usize;
        let (mut a, mut b) = (GeometryScratch::default(), GeometryScratch::default());
        let order = nearest_first(&s);
        for j in 0..8 {
            for i in 0..8 {
                let c = DVec2::new(i as f64 + 0.25 * j as f64, j as f64 + 0.5);
                let (frags, geos, _) = record_at(&s, &order, f, c);
                let mut cases: Vec<std::ops::Range<usize>> = (0..frags.len()).map(|k| k..k + 1).collect();
                cases.push(0..frags.len());
                for range in cases {
                    let (fr, ge) = (&frags[range.clone()], &geos[range]);
                    let fast = visible_weights(fr, ge, f, c, budget, true, &mut a).map(<[f64]>::to_vec);
                    let plain = visible_weights_plain(fr, ge, f, c, budget, &mut b).map(<[f64]>::to_vec);
                    let (fast, plain) = match (fast, plain) {
                        (Ok(fast), Ok(plain)) => (fast, plain),
                        (fast, plain) => {
                            prop_assert_eq!(fast, plain, "pixel {:?}, {:?}", c, ge);
                            continue;
                        }
                    };
                    // Bit for bit, except the complement of a full last fragment.
                    let Some(last) = fast.len().checked_sub(1) else { continue };
                    let complemented = ge[last].is_full();
                    for (k, (x, y)) in fast.iter().zip(&plain).enumerate() {
                        if k == last && complemented {
                            let bound = f64::from(f32::EPSILON) * fast[..last].iter().map(|w| w.abs()).sum::<f64>() + 1e-12;
                            prop_assert!((x - y).abs() <= bound, "pixel {:?}: {} vs {}", c, x, y);
                        } else {
                            prop_assert_eq!(x.to_bits(), y.to_bits(), "pixel {:?}, fragment {}, {:?}", c, k, ge);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn any_polygon_order_gives_the_same_image(seed in 0u64..1000, which in 0usize..4) {
        let s = match which {
            0 => screen("deep-stack", 32, 32),
            1 => screen("cyclic-overlap", 32, 32),
            2 => screen("interpenetrating", 32, 32),
            _ => fences(24),
        };
        // A deterministic shuffle from the seed (Fisher–Yates with SplitMix64).
        let mut order: Vec<usize> = (0..s.polygons.len()).collect();
        let mut x = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
        for k in (1..order.len()).rev() {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            order.swap(k, (z % (k as u64 + 1)) as usize);
        }
        let p = support::permuted(&s, &order);
        // k=4 makes deep-stack overflow, so the tail's order independence is tested too.
        for spec in ["records/resolve=geometry", "records/resolve=geometry/k=4"] {
            let a = run(spec, &s, Filter::Tent2);
            let b = run(spec, &p, Filter::Tent2);
            prop_assert!(a.image.pixels == b.image.pixels, "{} differs under permutation", spec);
        }
    }
}

/// Time (best of 3, whole render and the resolve phase) and bytes per pixel of the two
/// resolves on scenes of every kind, at the scenes' own sizes.
#[test]
#[ignore = "timing survey: run with --ignored --nocapture"]
fn cost_of_geometry_against_masks() {
    let scenes: Vec<(String, ScreenScene)> = [
        ("crow-parabolas", 256, 256),
        ("picket-fence", 256, 64),
        ("siemens-star", 256, 256),
        ("zone-plate", 256, 256),
        ("small-objects", 128, 128),
        ("rounded-cube", 256, 256),
        ("deep-stack", 64, 64),
        ("cyclic-overlap", 128, 128),
    ]
    .iter()
    .map(|&(n, w, h)| (n.to_string(), support::screen(n, w, h)))
    .chain(std::iter::once(("fences".to_string(), fences(256))))
    .collect();
    println!(
        "{:16} {:6} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>9}",
        "scene",
        "filter",
        "masks ms",
        "geo ms",
        "m-resolve",
        "g-resolve",
        "m B/px",
        "g B/px",
        "fallbacks"
    );
    for (name, s) in &scenes {
        for f in [Filter::Box, Filter::Tent2] {
            let best = |spec: &str| {
                (0..3)
                    .map(|_| run(spec, s, f))
                    .min_by_key(|r| r.stats.total_time())
                    .unwrap()
            };
            let m = best("records/resolve=masks");
            let g = best("records/resolve=geometry");
            let phase = |r: &prefilter::raster::Rendered| {
                r.stats
                    .stages
                    .iter()
                    .find(|p| p.name == "resolve")
                    .map_or(0.0, |p| p.time.as_secs_f64() * 1e3)
            };
            println!(
                "{name:16} {f:6} {:9.2} {:9.2} {:9.2} {:9.2} {:8.1} {:8.1} {:9}",
                m.stats.total_time().as_secs_f64() * 1e3,
                g.stats.total_time().as_secs_f64() * 1e3,
                phase(&m),
                phase(&g),
                m.stats.bytes_per_pixel,
                g.stats.bytes_per_pixel,
                g.stats.resolve_fallbacks
            );
        }
    }
}

/// `deep-stack` (12 layers) as `K` shrinks: exact while the stack fits, then the tail's mask
/// rule takes over smoothly; bytes per pixel for both resolves.
#[test]
fn deep_stack_error_and_memory_as_k_shrinks() {
    let s = screen("deep-stack", 64, 64);
    let r = reference(&s, Filter::Box);
    println!(
        "{:>3} {:>10} {:>10} {:>9} {:>9} {:>9}",
        "K", "geometry", "masks", "geo B/px", "mask B/px", "overflows"
    );
    for k in [16, 12, 8, 4, 2, 1] {
        let g = run(&format!("records/resolve=geometry/k={k}"), &s, Filter::Box);
        let m = run(&format!("records/resolve=masks/k={k}"), &s, Filter::Box);
        let (eg, em) = (rmse_against(&g.image, &r).0, rmse_against(&m.image, &r).0);
        println!(
            "{k:>3} {eg:10.2e} {em:10.2e} {:9.1} {:9.1} {:9}",
            g.stats.bytes_per_pixel, m.stats.bytes_per_pixel, g.stats.overflows
        );
        if g.stats.overflows == 0 {
            assert!(eg <= 1e-6, "K={k}: {eg:.2e}");
        }
        // Past K both resolve the tail by masks: geometry is never more than 5% worse.
        assert!(
            eg <= em * 1.05 + 1e-6,
            "K={k}: geometry {eg:.2e} vs masks {em:.2e}"
        );
    }
}
