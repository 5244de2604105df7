//! Smooth shading and the pixels the records method point-samples. An untagged pixel keeps the
//! z-buffer's centre sample, which is the filtered colour only where the colour is linear over
//! the whole footprint: a footprint that spans an untagged edge between two faces whose colour
//! planes differ (a gradient crease of a Gouraud-lit mesh) is off by about the jump in the
//! gradient times the footprint's reach. These tests measure that error against the reference,
//! split into tagged and untagged pixels, and what tagging the creases (`records/crease=G`)
//! costs and buys. Figures are printed (`-- --nocapture`).

mod support;

use prefilter::filter::Filter;
use prefilter::geometry::ScreenScene;
use prefilter::geometry::adjacency::Adjacency;
use prefilter::geometry::tagging::{TagOptions, Tags};
use prefilter::imaging::LinearImage;
use prefilter::metrics::{ErrorStats, PixelMask, errors_masked};
use prefilter::raster::Method;
use support::{REFERENCE, render, run, screen_at};

/// The smooth (lit, shared-vertex) scenes and the size each is measured at.
const SMOOTH: [(&str, u32, u32); 5] = [
    ("rounded-cube", 128, 128),
    ("rounded-cube", 256, 256),
    ("crease-mesh", 128, 128),
    ("mesh-field", 192, 108),
    ("gouraud-ramps", 128, 128),
];

/// The pixels records would tag for `filter` under `options`.
fn tagged(scene: &ScreenScene, filter: Filter, options: &TagOptions) -> PixelMask {
    let tags = Tags::build(scene, &Adjacency::of(scene), filter.radius(), options);
    let w = scene.width as usize;
    PixelMask::from_fn(scene.width, scene.height, |x, y| {
        tags.pixels[y as usize * w + x as usize]
    })
}

/// The errors of `image` against `reference` over the pixels of `mask` and over the rest.
fn split(image: &LinearImage, reference: &LinearImage, mask: &PixelMask) -> [ErrorStats; 2] {
    let rest = PixelMask::from_fn(mask.width, mask.height, |x, y| !mask.contains(x, y));
    [
        errors_masked(image, reference, mask).unwrap(),
        errors_masked(image, reference, &rest).unwrap(),
    ]
}

fn options(spec: &str) -> TagOptions {
    match spec.parse::<Method>().unwrap() {
        Method::Records(o) => o.tags,
        m => panic!("{spec}: not records ({m:?})"),
    }
}

/// Records' error on the smooth scenes, tagged pixels apart from untagged ones: the untagged
/// part is the centre sample's, and the scanline method (exact colour over visible segments)
/// shows on the same pixels that it is not the reference's.
#[test]
fn untagged_pixels_cost_on_smooth_scenes() {
    for (name, w, h) in SMOOTH {
        let scene = screen_at(name, w, h, 3.0);
        for filter in [Filter::Box, Filter::Tent2] {
            let reference = render(REFERENCE, &scene, filter);
            let mask = tagged(&scene, filter, &TagOptions::DEFAULT);
            let records = run("records", &scene, filter);
            let [tag, untag] = split(&records.image, &reference, &mask);
            let [_, scan] = split(&render("scanline/64", &scene, filter), &reference, &mask);
            println!(
                "{name} {w}x{h} {filter}: tagged {:.1}% RMSE {:.2e} (max {:.2e}), untagged RMSE {:.2e} (max {:.2e}); scanline/64 on the untagged {:.2e}",
                100.0 * mask.count() as f64 / (w * h) as f64,
                tag.rmse,
                tag.max_abs,
                untag.rmse,
                untag.max_abs,
                scan.rmse
            );
            // The reference is right on these pixels: scanline, which integrates the colour
            // over its visible segments, agrees with it (measured 8e-9..5e-8).
            assert!(scan.rmse < 1e-6, "{name} {filter}: scanline {}", scan.rmse);
            if name == "gouraud-ramps" {
                // Every ramp is a mesh of its own: no untagged edge, every footprint that
                // leaves the untagged interior of a ramp is tagged, and its centre sample is
                // exact (a linear colour under a symmetric kernel).
                assert!(untag.max_abs < 1e-12, "{name} {filter}: {}", untag.max_abs);
            } else {
                // The centre sample's error is real where footprints span gradient creases
                // (measured 2.1e-5..6.0e-4, 2,600..11,000 times scanline's).
                assert!(untag.rmse > 1e-5, "{name} {filter}: {}", untag.rmse);
                assert!(untag.rmse > 100.0 * scan.rmse, "{name} {filter}");
            }
            // The tagged pixels integrate the colour over each visible part (c₀·F + ∇c·M):
            // exact where the records hold every fragment (measured 1.3e-8..2.7e-8). Where
            // some overflow into the tail, which keeps the centre colour, they are not
            // (rounded-cube 128² tent2 1.7e-4, 256² 4.1e-6; mesh-field 192×108 7e-5..1.3e-4).
            println!(
                "  records: {} overflowing records; tagged RMSE {:.2e}",
                records.stats.overflows, tag.rmse
            );
            if records.stats.overflows == 0 {
                assert!(tag.rmse < 1e-7, "{name} {filter}: tagged {}", tag.rmse);
            }
        }
    }
}

/// What tagging gradient creases costs (tagged pixels, fragments) and buys (the error on the
/// pixels the default leaves untagged).
#[test]
fn tagging_gradient_creases() {
    for (name, w, h) in SMOOTH {
        let scene = screen_at(name, w, h, 3.0);
        for filter in [Filter::Box, Filter::Tent2] {
            let reference = render(REFERENCE, &scene, filter);
            let mask = tagged(&scene, filter, &TagOptions::DEFAULT);
            let base = run("records", &scene, filter);
            let [base_tag, base_untag] = split(&base.image, &reference, &mask);
            for crease in ["1e-2", "1e-3", "0"] {
                let spec = format!("records/crease={crease}");
                let creased = tagged(&scene, filter, &options(&spec));
                let r = run(&spec, &scene, filter);
                let [tag, untag] = split(&r.image, &reference, &mask);
                println!(
                    "{name} {filter} crease={crease}: tagged {:.1}% -> {:.1}%, fragments {:.2}x; RMSE on default-tagged {:.2e} -> {:.2e}, on default-untagged {:.2e} -> {:.2e}",
                    100.0 * mask.count() as f64 / (w * h) as f64,
                    100.0 * creased.count() as f64 / (w * h) as f64,
                    r.stats.fragments as f64 / base.stats.fragments as f64,
                    base_tag.rmse,
                    tag.rmse,
                    base_untag.rmse,
                    untag.rmse
                );
                // Tagging more never untags a pixel, and records tag what the options say.
                assert!(
                    (0..h).all(|y| (0..w).all(|x| !mask.contains(x, y) || creased.contains(x, y)))
                );
                assert_eq!(r.stats.tagged_pixels, creased.count() as u64);
                if name == "gouraud-ramps" {
                    // No shared edges: nothing more to tag, the same image.
                    assert_eq!(creased, mask);
                    assert_eq!(r.image, base.image);
                } else if crease == "0" {
                    // Every lit mesh has creases in its gradient; tagged, they are exact.
                    assert!(creased.count() > mask.count() * 2, "{name} {filter}");
                    // measured 1,000..130,000 times better, to 3.5e-9..2.8e-8
                    assert!(untag.rmse < base_untag.rmse / 500.0, "{name} {filter}");
                }
                if crease == "0" {
                    let whole = support::rmse(&r.image, &reference);
                    println!("{name} {filter} crease=0: RMSE {whole:.2e}");
                    if r.stats.overflows == 0 {
                        assert!(whole < 1e-7, "{name} {filter}: {whole}");
                    }
                }
            }
        }
    }
}
