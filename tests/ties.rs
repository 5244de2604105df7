//! The tie policy (`src/raster/ties.rs`): where equally near polygons overlap — coplanar decals,
//! z-fighting — every method gives the same bits under any order of the polygons, and records
//! agree with the reference, so that a comparison there measures the methods, not their tie
//! rules.

mod support;

use glam::{DVec2, Vec3};
use prefilter::filter::Filter;
use prefilter::geometry::ScreenScene;
use prefilter::imaging::LinearImage;
use prefilter::raster::ties::tie_order;
use prefilter::rng::SplitMix64;
use proptest::prelude::*;
use support::{permuted, render, rmse, screen};

/// Every method, with knobs that change how it decides visibility.
const METHODS: [&str; 13] = [
    "point",
    "supersample",
    "supersample/jittered:3",
    "supersample/binomial5",
    "scanline/4",
    "priority",
    "priority/adjacency",
    "records",
    "records/resolve=masks",
    "records/k=2/depth=center",
    "records/tagging=off",
    "reference",
    "reference/mode=supersampled",
];

fn bits(img: &LinearImage) -> Vec<[u32; 3]> {
    img.pixels
        .iter()
        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect()
}

/// The polygons in reverse and in a shuffled order.
fn orders(n: usize, seed: u64) -> [Vec<usize>; 2] {
    let mut shuffled: Vec<usize> = (0..n).collect();
    let mut rng = SplitMix64(seed);
    for i in (1..n).rev() {
        shuffled.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
    }
    [(0..n).rev().collect(), shuffled]
}

/// Asserts that `spec` renders `scene` and its polygons in each of `orders` to the same bits.
fn assert_order_free(spec: &str, scene: &ScreenScene, filter: Filter, orders: &[Vec<usize>]) {
    let want = bits(&render(spec, scene, filter));
    for order in orders {
        let got = bits(&render(spec, &permuted(scene, order), filter));
        let differ = got.iter().zip(&want).filter(|(a, b)| a != b).count();
        assert_eq!(
            differ, 0,
            "{spec} {filter}: {differ} pixels change with the order"
        );
    }
}

#[test]
fn coplanar_decals_draw_the_same_in_any_order() {
    let scene = screen("coplanar-decals", 128, 80);
    let orders = orders(scene.polygons.len(), 25);
    for filter in [Filter::Box, Filter::Mitchell] {
        for spec in METHODS {
            assert_order_free(spec, &scene, filter, &orders);
        }
    }
}

#[test]
fn each_pair_shows_the_triangle_first_in_the_tie_order() {
    // Point sampling at the centre of the pairs' overlap: the tie order's winner, and both
    // colours win somewhere (the order is not the scene order).
    let scene = screen("coplanar-decals", 128, 80);
    let img = render("point", &scene, Filter::Box);
    let mut firsts = 0;
    for pair in scene.polygons.chunks(2) {
        let [a, b] = pair else {
            panic!("odd polygon count")
        };
        let centre = |p: &prefilter::geometry::ScreenPolygon| {
            p.points().sum::<DVec2>() / p.vertices.len() as f64
        };
        let c = (centre(a) + centre(b)) / 2.0;
        let front = if tie_order(a, b).is_lt() { a } else { b };
        firsts += usize::from(std::ptr::eq(front, a));
        assert_eq!(
            img.get(c.x as u32, c.y as u32),
            front.vertices[0].color,
            "pair at {c}"
        );
    }
    assert!(firsts > 0 && firsts < scene.polygons.len() / 2, "{firsts}");
}

#[test]
fn records_match_the_reference_on_coplanar_decals() {
    // Both follow the tie order, so what is left between them is the records' rounding (of
    // their exact resolve; the masks approximate coverage and are held to their ceilings).
    let scene = screen("coplanar-decals", 128, 80);
    for filter in [Filter::Box, Filter::Tent2, Filter::Mitchell] {
        let reference = render("reference", &scene, filter);
        let img = render("records", &scene, filter);
        let worst = img
            .pixels
            .iter()
            .zip(&reference.pixels)
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0f32, f32::max);
        println!(
            "records {filter}: max {worst:.2e}, RMSE {:.2e}",
            rmse(&img, &reference)
        );
        assert!(
            worst <= 1e-6,
            "records {filter}: {worst:.3e} off the reference"
        );
    }
}

/// A small scene of triangles on a few depths and colours, so that many overlap at equal
/// depth, with some identical duplicates.
fn tie_scene(raw: &[(u8, u8, u8, u8, u8, u8)]) -> ScreenScene {
    let mut s = ScreenScene::new(20, 16, Vec3::splat(0.1));
    let colours = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(0.9, 0.8, 0.2)];
    for &(x, y, size, turn, depth, colour) in raw {
        let c = DVec2::new(f64::from(x) * 0.75, f64::from(y) * 0.75);
        let r = 2.0 + f64::from(size);
        let a = f64::from(turn) * 0.7;
        let pts: [DVec2; 3] =
            std::array::from_fn(|k| c + DVec2::from_angle(a + 2.1 * k as f64) * r);
        let z = [0.25, 0.5, 0.75][depth as usize % 3];
        s.push_flat(&pts, z, colours[colour as usize % 4]);
        if colour % 7 == 6 {
            s.push_flat(&pts, z, colours[colour as usize % 4]);
        }
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Any permutation of a scene full of equal-depth overlaps renders to the same bits with
    /// every method.
    #[test]
    fn any_permutation_renders_the_same(
        raw in proptest::collection::vec((0u8..28, 0u8..22, 0u8..6, 0u8..9, 0u8..3, 0u8..14), 2..14),
        seed in any::<u64>(),
    ) {
        let scene = tie_scene(&raw);
        let order = orders(scene.polygons.len(), seed)[1].clone();
        let filter = [Filter::Box, Filter::Tent2, Filter::Mitchell][(seed % 3) as usize];
        for spec in METHODS {
            let a = bits(&render(spec, &scene, filter));
            let b = bits(&render(spec, &permuted(&scene, &order), filter));
            prop_assert!(a == b, "{} {}: the image changes with the order {:?}", spec, filter, order);
        }
    }
}
