//! Order-independent rendering: the same scene drawn from its polygons in two orders gives
//! the same image, bit for bit, with every method — depth ties (coplanar decals, z-fighting)
//! are broken by a key from each polygon's own data, never by input order (DESIGN §1).
//!
//! ```text
//! cargo run --release --example order_independent
//! ```

use prefilter::geometry::ScreenPolygon;
use prefilter::prelude::*;
use prefilter::rng::SplitMix64;

/// Overlapping squares at four depths, so that many pairs are exactly coplanar.
fn scene() -> ScreenScene {
    let mut rng = SplitMix64(1977);
    let mut scene = ScreenScene::new(128, 96, Vec3::ZERO);
    for _ in 0..60 {
        let (x, y) = (rng.next_unit() * 110.0, rng.next_unit() * 80.0);
        let size = 6.0 + rng.next_unit() * 20.0;
        let z = (rng.next_unit() * 4.0).floor() / 4.0 + 0.1;
        let color = Vec3::new(rng.next_unit() as f32, rng.next_unit() as f32, 0.5);
        let corners = [
            DVec2::new(x, y),
            DVec2::new(x + size, y + 0.3 * size),
            DVec2::new(x + 0.7 * size, y + size),
            DVec2::new(x - 0.3 * size, y + 0.7 * size),
        ];
        scene.push_flat(&corners, z, color);
    }
    scene
}

/// `scene` with its polygons in `order`, renumbered (`polygons[k].id == k`).
fn reordered(scene: &ScreenScene, order: &[usize]) -> ScreenScene {
    let mut out = scene.clone();
    out.polygons = order
        .iter()
        .enumerate()
        .map(|(k, &i)| ScreenPolygon {
            id: k as u32,
            ..scene.polygons[i].clone()
        })
        .collect();
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = scene();
    let n = scene.polygons.len();
    let reversed: Vec<usize> = (0..n).rev().collect();
    let mut shuffled: Vec<usize> = (0..n).collect();
    let mut rng = SplitMix64(42);
    for i in (1..n).rev() {
        shuffled.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
    }
    for spec in ["point", "supersample", "scanline", "records", "priority"] {
        let method: Method = spec.parse()?;
        let image = |s: &ScreenScene| method.render(s, Filter::Tent2).map(|r| r.image);
        let first = image(&scene)?;
        for (name, order) in [("reversed", &reversed), ("shuffled", &shuffled)] {
            let other = image(&reordered(&scene, order))?;
            // Bit for bit: not a tolerance.
            assert!(
                first
                    .pixels
                    .iter()
                    .zip(&other.pixels)
                    .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)),
                "{spec}: the {name} order changed the image"
            );
        }
        println!(
            "{spec:12} bit-identical in the given, reversed and shuffled orders ({n} polygons)"
        );
    }
    Ok(())
}
