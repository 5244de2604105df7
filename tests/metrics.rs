//! Metrics against a reference (DESIGN §9) on hand-made images with known answers: a uniform
//! offset, errors confined to edges, and Crow's Fig. 13 claim that filtering keeps a small
//! object's weighted area (energy) wherever it sits, while point sampling does not.

use glam::{DVec2, Vec3};
use prefilter::geometry::clip::{intersect, rect, signed_area};
use prefilter::imaging::LinearImage;
use prefilter::metrics::{
    ErrorReport, edge_mask, energy, errors, errors_masked, psnr_from_rmse, ssim,
};

#[test]
fn uniform_offset_gives_exact_rmse_and_psnr() {
    let reference = LinearImage::filled(16, 16, Vec3::new(0.25, 0.5, 0.75));
    let image = LinearImage {
        pixels: reference
            .pixels
            .iter()
            .map(|&c| c + Vec3::splat(0.01))
            .collect(),
        ..reference.clone()
    };
    let e = errors(&image, &reference).unwrap();
    // f32 rounding of 0.25 + 0.01 etc. is below 6e-8.
    assert!((e.rmse - 0.01).abs() < 1e-7, "{}", e.rmse);
    assert!((e.psnr_db - 40.0).abs() < 1e-4, "{}", e.psnr_db);
    assert!((e.max_abs - 0.01).abs() < 1e-7);
    assert_eq!(psnr_from_rmse(0.1), 20.0);
    assert_eq!(psnr_from_rmse(0.0), f64::INFINITY);
}

#[test]
fn errors_on_edges_only_concentrate_in_the_edge_figure() {
    // A black/white vertical step; the image errs only on the two columns beside the step.
    let (w, h) = (20u32, 12u32);
    let reference = LinearImage {
        width: w,
        height: h,
        pixels: (0..w * h)
            .map(|i| if i % w < 10 { Vec3::ZERO } else { Vec3::ONE })
            .collect(),
    };
    let mut image = reference.clone();
    for y in 0..h {
        image.set(9, y, Vec3::splat(0.5));
        image.set(10, y, Vec3::splat(0.5));
    }
    let mask = edge_mask(&reference);
    assert_eq!(mask.count(), 2 * h as usize);
    let all = errors(&image, &reference).unwrap();
    let edges = errors_masked(&image, &reference, &mask).unwrap();
    // Every edge pixel is off by 0.5 in every channel.
    assert!((edges.rmse - 0.5).abs() < 1e-15);
    // Same squared error spread over all pixels: rmse_all² · N = rmse_edges² · N_edges.
    let lhs = all.rmse * all.rmse * (w * h) as f64;
    let rhs = edges.rmse * edges.rmse * edges.pixels as f64;
    assert!((lhs - rhs).abs() < 1e-12, "{lhs} vs {rhs}");
    assert_eq!(all.max_abs, edges.max_abs);
    let report = ErrorReport::compare(&image, &reference, None).unwrap();
    assert_eq!(report.edges, edges);
    assert!(report.ssim.unwrap() < 1.0);
    let json = serde_json::to_value(report).unwrap();
    for key in ["all", "edges", "energy", "ssim", "seam"] {
        assert!(json.get(key).is_some(), "{key} missing from {json}");
    }
}

/// A `size`-px square at `(x, y)` rendered into 6 × 6 pixels: box-filtered (exact area of the
/// square ∩ pixel) or point-sampled at the pixel centres.
fn render_square(x: f64, y: f64, size: f64, filtered: bool) -> LinearImage {
    let square = rect(x, y, x + size, y + size);
    let mut img = LinearImage::black(6, 6);
    for j in 0..6 {
        for i in 0..6 {
            let (fi, fj) = (i as f64, j as f64);
            let v = if filtered {
                signed_area(&intersect(&square, &rect(fi, fj, fi + 1.0, fj + 1.0)))
            } else {
                let c = DVec2::new(fi + 0.5, fj + 0.5);
                let inside = c.x >= x && c.x < x + size && c.y >= y && c.y < y + size;
                inside as u8 as f64
            };
            img.set(i, j, Vec3::splat(v as f32));
        }
    }
    img
}

#[test]
fn energy_is_kept_by_filtering_and_lost_by_point_sampling() {
    // The reference: the 0.6-px square at a position where its area is 0.36 per channel.
    let reference = render_square(2.2, 2.2, 0.6, true);
    let mut worst_filtered = 0.0f64;
    let mut point_totals = Vec::new();
    for k in 0..10 {
        let offset = 0.1 * k as f64;
        let filtered = render_square(2.0 + offset, 2.3 + 0.5 * offset, 0.6, true);
        let e = energy(&filtered, &reference).unwrap();
        assert!((e.reference_total - 3.0 * 0.36).abs() < 1e-6);
        worst_filtered = worst_filtered.max(e.relative.abs());
        let point = render_square(2.0 + offset, 2.3 + 0.5 * offset, 0.6, false);
        point_totals.push(energy(&point, &reference).unwrap().relative);
    }
    println!("filtered: worst relative energy error {worst_filtered:.2e}; point: {point_totals:?}");
    assert!(worst_filtered < 1e-6);
    // Point sampling gives all (one pixel, +178 %) or nothing (−100 %).
    assert!(point_totals.iter().any(|&r| r < -0.99));
    assert!(point_totals.iter().any(|&r| r > 1.7));
    let moved = render_square(2.45, 2.45, 0.6, true);
    assert!(ssim(&moved, &reference).unwrap().is_none()); // 6 × 6 is below the window
}
