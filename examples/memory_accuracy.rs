//! The memory/accuracy trade-off of the records method through the API: K (fragments kept
//! exactly per record) and B (sub-sample mask bits) swept on a scene of one's own, each
//! setting's bytes per pixel against its error from the exact reference.
//!
//! ```text
//! cargo run --release --example memory_accuracy
//! ```

use prefilter::metrics::errors;
use prefilter::prelude::*;

/// A deep stack: 24 slender triangles fanning through the middle of the image at distinct
/// depths, so the centre pixels hold far more surfaces than a small K keeps.
fn stack() -> ScreenScene {
    let mut scene = ScreenScene::new(96, 96, Vec3::ZERO);
    let centre = DVec2::new(48.3, 47.6);
    for k in 0..24 {
        let angle = std::f64::consts::PI * f64::from(k) / 24.0;
        let dir = DVec2::new(angle.cos(), angle.sin());
        let side = DVec2::new(-dir.y, dir.x) * 2.5;
        let z = 0.1 + 0.8 * f64::from((k * 7) % 24) / 24.0;
        let shade = 0.3 + 0.7 * f64::from(k) / 24.0;
        let color = Vec3::new(shade as f32, (1.0 - shade) as f32, 0.6);
        scene.push_flat(
            &[
                centre - 45.0 * dir,
                centre + 45.0 * dir + side,
                centre + 45.0 * dir - side,
            ],
            z,
            color,
        );
    }
    scene
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = stack();
    let filter = Filter::Tent2;
    let reference: Method = "reference/samples=1024".parse()?;
    let truth = reference.render(&scene, filter)?.image;
    println!(
        "{:28} {:>10} {:>10} {:>10}",
        "records spec", "bytes/px", "RMSE", "max error"
    );
    let mut settings: Vec<String> = Vec::new();
    for k in [1, 2, 4, 8, 16] {
        for mask in [16, 64, 256] {
            settings.push(format!("records/k={k}/mask={mask}/resolve=masks"));
        }
    }
    // The default: the geometric resolve (exact clipping where fragments overlap).
    settings.push("records".into());
    for spec in settings {
        let method: Method = spec.parse()?;
        let rendered = method.render(&scene, filter)?;
        let e = errors(&rendered.image, &truth)?;
        println!(
            "{:28} {:>10.1} {:>10.2e} {:>10.2e}",
            spec.trim_start_matches("records/"),
            rendered.stats.bytes_per_pixel,
            e.rmse,
            e.max_abs
        );
    }
    Ok(())
}
