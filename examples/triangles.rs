//! The shortest render of your own triangles: a 2-D mesh in pixel coordinates (positions,
//! depths, colours, indices) into a `ScreenScene`, the records method, a PNG.
//!
//! ```text
//! cargo run --release --example triangles      # writes triangles.png here
//! ```

use prefilter::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // A fan of six triangles around a centre vertex they all share, so the edges between them
    // are shared too: only the outline is filtered, the inside is point-sampled exactly.
    let centre = DVec2::new(128.0, 128.0);
    let mut positions = vec![centre];
    let mut colors = vec![Vec3::ONE];
    for k in 0..6 {
        let angle = std::f64::consts::TAU * f64::from(k) / 6.0 + 0.1;
        positions.push(centre + 110.0 * DVec2::new(angle.cos(), angle.sin()));
        // Linear light: a colour wheel at the rim, white at the centre.
        colors.push(Vec3::new(
            (k % 3 == 0) as u8 as f32,
            (k % 3 == 1) as u8 as f32,
            (k % 3 == 2) as u8 as f32,
        ));
    }
    let depths = vec![0.5; positions.len()];
    let triangles: Vec<[u32; 3]> = (1..=6).map(|k| [0, k, k % 6 + 1]).collect();

    let mut scene = ScreenScene::new(256, 256, Vec3::splat(0.05));
    scene.push_indexed(&positions, &depths, &colors, &triangles)?;

    // Every knob is checked before the render: a bad one is an error, not a panic.
    let rendered = Method::Records(RecordsOptions::DEFAULT).render(&scene, Filter::Tent2)?;
    write_image(&rendered.image, "triangles.png")?;
    println!(
        "triangles.png: {} tagged pixels of {}, {:.1} bytes per pixel, {:.2} ms",
        rendered.stats.tagged_pixels,
        scene.pixel_count(),
        rendered.stats.bytes_per_pixel,
        rendered.stats.total_time().as_secs_f64() * 1e3
    );
    Ok(())
}
