//! A benchmark against the scanline method on a scene of one's own: the same triangles
//! rendered by point sampling, scanline (exact visible segments on sub-scanlines, the
//! classic benchmark) and records, each timed over several rounds and measured against the
//! exact reference.
//!
//! ```text
//! cargo run --release --example against_scanline
//! ```
//!
//! Times are wall time on this machine (the median of the rounds): compare them with each
//! other, not across machines.

use std::time::{Duration, Instant};

use prefilter::metrics::errors;
use prefilter::prelude::*;
use prefilter::rng::SplitMix64;

/// Your scene: 3 000 random triangles of 4–24 px, at random depths and colours.
fn scene() -> ScreenScene {
    let mut rng = SplitMix64(7);
    let mut scene = ScreenScene::new(512, 384, Vec3::splat(0.1));
    for _ in 0..3000 {
        let c = DVec2::new(rng.next_unit() * 512.0, rng.next_unit() * 384.0);
        let r = 2.0 + rng.next_unit() * 10.0;
        let a = rng.next_unit() * std::f64::consts::TAU;
        let p = |t: f64| c + r * DVec2::new((a + t).cos(), (a + t).sin());
        let color = Vec3::new(
            rng.next_unit() as f32,
            rng.next_unit() as f32,
            rng.next_unit() as f32,
        );
        scene.push_flat(&[p(0.0), p(2.1), p(4.2)], rng.next_unit(), color);
    }
    scene
}

fn median(mut times: Vec<Duration>) -> Duration {
    times.sort();
    times[times.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = scene();
    let filter = Filter::Box;
    let truth = "reference/samples=256"
        .parse::<Method>()?
        .render(&scene, filter)?
        .image;
    let methods: Vec<Method> = ["point", "scanline/16", "scanline/64", "records"]
        .iter()
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    let rounds = 5;
    let mut times = vec![Vec::new(); methods.len()];
    let mut images = vec![None; methods.len()];
    // Interleaved rounds: every method once per round, so a drifting machine affects all.
    for _ in 0..rounds {
        for (m, method) in methods.iter().enumerate() {
            let start = Instant::now();
            let rendered = method.render(&scene, filter)?;
            times[m].push(start.elapsed());
            images[m] = Some(rendered);
        }
    }
    println!(
        "{} triangles at {}x{}, {rounds} rounds",
        scene.polygons.len(),
        scene.width,
        scene.height
    );
    println!(
        "{:14} {:>10} {:>9} {:>10} {:>10}",
        "method", "median ms", "× point", "bytes/px", "RMSE"
    );
    let point = median(times[0].clone()).as_secs_f64();
    for (m, method) in methods.iter().enumerate() {
        let t = median(times[m].clone()).as_secs_f64();
        let rendered = images[m].take().expect("rendered");
        let e = errors(&rendered.image, &truth)?;
        println!(
            "{:14} {:>10.2} {:>9.2} {:>10.1} {:>10.2e}",
            method
                .spec()
                .split('/')
                .take(2)
                .collect::<Vec<_>>()
                .join("/"),
            t * 1e3,
            t / point,
            rendered.stats.bytes_per_pixel,
            e.rmse
        );
    }
    Ok(())
}
