//! Files and contact sheets (DESIGN §1, §9; Crow Fig. 14): PNG and EXR round trips through the
//! `image` crate, the typed errors for bad paths and files, and the layout and content of a
//! contact sheet.

use std::path::PathBuf;

use glam::Vec3;
use prefilter::imaging::encode::read_image_with;
use prefilter::imaging::font::{text_height, text_width};
use prefilter::imaging::heatmap::ramp;
use prefilter::imaging::{
    Crop, ImageError, LinearImage, SheetError, SheetOptions, TransferCurve, contact_sheet,
    read_image, write_image, write_image_with,
};

mod common;

use common::TempDir;

/// A file written for a human to look at after the run, so not in a [`TempDir`]:
/// `CARGO_TARGET_TMPDIR/imaging-<name>`, a fixed name overwritten by every run.
fn kept(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("imaging-{name}"))
}

/// Deterministic pseudo-random values in `[lo, hi)`.
fn values(n: usize, lo: f32, hi: f32, seed: u64) -> Vec<f32> {
    let mut state = seed;
    (0..n)
        .map(|_| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            lo + (hi - lo) * ((state >> 40) as f32 / (1u64 << 24) as f32)
        })
        .collect()
}

fn random_image(w: u32, h: u32, lo: f32, hi: f32, seed: u64) -> LinearImage {
    let v = values(3 * (w * h) as usize, lo, hi, seed);
    LinearImage {
        width: w,
        height: h,
        pixels: v.chunks(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect(),
    }
}

#[test]
fn exr_round_trip_is_bit_exact() {
    // Linear EXR keeps what PNG cannot: negatives, values above one, tiny values.
    let mut img = random_image(17, 9, -0.5, 4.0, 1);
    img.set(0, 0, Vec3::new(1e-30, -0.0, 65_504.0));
    let dir = TempDir::new("imaging", "exr-round-trip");
    let path = dir.join("roundtrip.exr");
    write_image(&img, &path).unwrap();
    let back = read_image(&path).unwrap();
    assert_eq!((back.width, back.height), (17, 9));
    for (a, b) in img.pixels.iter().zip(&back.pixels) {
        for c in 0..3 {
            assert_eq!(a[c].to_bits(), b[c].to_bits(), "{a} vs {b}");
        }
    }
}

#[test]
fn png_round_trip_is_within_one_step_after_the_curve() {
    let dir = TempDir::new("imaging", "png-round-trip");
    for (k, curve) in [
        TransferCurve::Srgb,
        TransferCurve::Gamma(2.2),
        TransferCurve::Linear,
    ]
    .into_iter()
    .enumerate()
    {
        let img = random_image(23, 11, 0.0, 1.0, 2);
        let path = dir.join(format!("roundtrip-{k}.png"));
        write_image_with(&img, &path, curve).unwrap();
        let back = read_image_with(&path, curve).unwrap();
        assert_eq!((back.width, back.height), (23, 11));
        let mut worst = 0.0f32;
        for (a, b) in img.pixels.iter().zip(&back.pixels) {
            for c in 0..3 {
                // Rounding to nearest: the encoded values are within half a step, and the
                // re-encoded code is the same code.
                let d = (curve.encode(a[c]) - curve.encode(b[c])).abs();
                worst = worst.max(d * 255.0);
                assert!(d <= 0.5 / 255.0 + 1e-6, "{curve:?}: {} vs {}", a[c], b[c]);
                assert_eq!(curve.to_u8(a[c]), curve.to_u8(b[c]));
            }
        }
        println!("{curve:?}: worst encoded difference {worst:.3} steps");
    }
}

#[test]
fn png_holds_srgb_codes() {
    // The file itself, decoded by the image crate without our curve, holds sRGB codes:
    // linear 0.5 is 188, not 128 (Crow's calibration function), 0 and 1 are 0 and 255.
    let mut img = LinearImage::black(4, 1);
    img.set(1, 0, Vec3::splat(0.5));
    img.set(2, 0, Vec3::ONE);
    img.set(3, 0, Vec3::new(-1.0, 2.0, f32::NAN)); // clamped
    let dir = TempDir::new("imaging", "codes");
    let path = dir.join("codes.png");
    write_image(&img, &path).unwrap();
    let raw = image::open(&path).unwrap().into_rgb8();
    assert_eq!(raw.get_pixel(0, 0).0, [0, 0, 0]);
    assert_eq!(raw.get_pixel(1, 0).0, [188, 188, 188]);
    assert_eq!(raw.get_pixel(2, 0).0, [255, 255, 255]);
    assert_eq!(raw.get_pixel(3, 0).0, [0, 255, 0]);
    // Reading back through the inverse curve: code 188 is linear 0.50289.
    let back = read_image(&path).unwrap();
    assert!(
        (back.get(1, 0).x - 0.502_886).abs() < 1e-5,
        "{}",
        back.get(1, 0).x
    );
}

#[test]
fn bad_paths_and_files_are_typed_errors_naming_the_file() {
    let dir = TempDir::new("imaging", "bad");
    let img = LinearImage::black(2, 2);
    let err = write_image(&img, dir.join("picture.jpg")).unwrap_err();
    assert!(matches!(err, ImageError::UnknownExtension { .. }));
    assert!(err.to_string().contains("picture.jpg"), "{err}");

    let missing_dir = dir.join("no-such-dir").join("x.png");
    let err = write_image(&img, &missing_dir).unwrap_err();
    assert!(matches!(err, ImageError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("no-such-dir"), "{err}");

    let err = read_image(dir.join("missing.exr")).unwrap_err();
    assert!(matches!(err, ImageError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("missing.exr"), "{err}");

    let garbage = dir.join("garbage.png");
    std::fs::write(&garbage, b"\x89PNG\r\n\x1a\nthis is not a png").unwrap();
    let err = read_image(&garbage).unwrap_err();
    assert!(matches!(err, ImageError::Decode { .. }), "{err:?}");
    assert!(err.to_string().contains("garbage.png"), "{err}");

    // An EXR file misnamed .png is refused, not decoded as something else.
    let exr = dir.join("real.exr");
    write_image(&img, &exr).unwrap();
    let misnamed = dir.join("misnamed.png");
    std::fs::copy(&exr, &misnamed).unwrap();
    assert!(matches!(
        read_image(&misnamed).unwrap_err(),
        ImageError::Decode { .. }
    ));

    let mut broken = LinearImage::black(3, 3);
    broken.pixels.pop();
    for ext in ["png", "exr"] {
        let err = write_image(&broken, dir.join(format!("broken.{ext}"))).unwrap_err();
        assert!(matches!(err, ImageError::BadBuffer { .. }), "{err:?}");
    }
    assert!(matches!(
        write_image(&LinearImage::black(0, 5), dir.join("empty.png")).unwrap_err(),
        ImageError::BadBuffer { .. }
    ));
    assert!(matches!(
        write_image_with(&img, dir.join("badgamma.png"), TransferCurve::Gamma(-1.0)).unwrap_err(),
        ImageError::BadCurve { .. }
    ));
}

/// A 16 × 12 test image: a diagonal edge between two colours.
fn edge_image() -> LinearImage {
    let mut img = LinearImage::filled(16, 12, Vec3::new(0.1, 0.2, 0.6));
    for y in 0..12 {
        for x in 0..16 {
            if x > y + 2 {
                img.set(x, y, Vec3::new(0.9, 0.8, 0.2));
            }
        }
    }
    img
}

#[test]
fn sheet_without_reference_has_the_expected_layout() {
    let a = edge_image();
    let b = LinearImage::filled(10, 20, Vec3::splat(0.5));
    let options = SheetOptions::default();
    let sheet = contact_sheet(&[("a", &a), ("bb", &b)], &options).unwrap();
    // Columns of width max(image, label): 16 and 11 (labels are 5 and 11 px); rows: label 7,
    // image max(12, 20) = 20; padding 4 around and between.
    assert_eq!(text_width("bb", 1), 11);
    assert_eq!(sheet.width, 4 + 16 + 4 + 11 + 4);
    assert_eq!(sheet.height, 4 + 7 + 4 + 20 + 4);
    // Images copied exactly, centred in their columns.
    assert_eq!(sheet.crop(4, 15, 16, 12).unwrap(), a);
    assert_eq!(sheet.crop(24, 15, 10, 20).unwrap(), b);
    // Labels are drawn in the text colour in the label row; the rest is background.
    let label_a = sheet.crop(4, 4, 16, 7).unwrap();
    assert!(label_a.pixels.contains(&options.text_color));
    assert_eq!(sheet.get(0, 0), options.background);
    assert_eq!(
        sheet.get(sheet.width - 1, sheet.height - 1),
        options.background
    );
}

#[test]
fn sheet_with_reference_and_crop_shows_zoom_heat_map_and_legend() {
    let reference = edge_image();
    let mut off = reference.clone();
    off.set(6, 6, off.get(6, 6) + Vec3::new(0.3, 0.0, 0.0)); // inside the crop
    let crop = Crop {
        x: 4,
        y: 4,
        width: 6,
        height: 5,
    };
    let options = SheetOptions {
        reference: Some(&reference),
        crop: Some(crop),
        zoom: 3,
        ..SheetOptions::default()
    };
    let sheet = contact_sheet(&[("ref", &reference), ("off", &off)], &options).unwrap();

    // Captions: "rmse 0.00e0" (11 chars) and the RMSE of one channel off by 0.3 over
    // 3 × 192 channels; the legend reads "3.00e-1 max |err|" (auto scale = largest error).
    let rmse = ((0.3f64 * 0.3) / (3.0 * 192.0)).sqrt();
    let caption = format!("rmse {rmse:.2e}");
    assert_eq!(caption.len(), 12);
    let (w0, w1) = (text_width("rmse 0.00e0", 1), text_width(&caption, 1));
    assert_eq!((w0, w1), (65, 71));
    let legend = 5 + 8 + 96 + text_width("3.00e-1 max |err|", 1);
    assert_eq!(sheet.width, (4 + w0 + 4 + w1 + 4).max(8 + legend));
    let th = text_height(1);
    // label, image, zoom (5 × 3), heat map (5 × 3), caption, legend.
    assert_eq!(
        sheet.height,
        4 + (th + 4) + (12 + 4) + (15 + 4) + (15 + 4) + (th + 4) + (th + 4)
    );

    let (x0, x1) = (4 + (w0 - 16) / 2, 4 + w0 + 4 + (w1 - 16) / 2);
    let (zx0, zx1) = (4 + (w0 - 18) / 2, 4 + w0 + 4 + (w1 - 18) / 2);
    let (img_y, zoom_y, heat_y) = (15, 31, 50);
    // The full image, with the crop outlined just outside the crop rectangle.
    assert_eq!(sheet.get(x0 + 4, img_y + 4), reference.get(4, 4));
    assert_eq!(sheet.get(x0 + 3, img_y + 3), options.highlight);
    assert_eq!(sheet.get(x0 + 10, img_y + 9), options.highlight);
    assert_eq!(sheet.get(x0 + 2, img_y + 2), reference.get(2, 2));
    // The zoom: crop pixel (i, j) is the 3 × 3 block at (3i, 3j).
    for j in 0..5 {
        for i in 0..6 {
            for (dx, dy) in [(0, 0), (2, 2), (1, 2)] {
                let s = sheet.get(zx0 + 3 * i + dx, zoom_y + 3 * j + dy);
                assert_eq!(s, reference.get(4 + i, 4 + j), "zoom ({i}, {j})");
                let s = sheet.get(zx1 + 3 * i + dx, zoom_y + 3 * j + dy);
                assert_eq!(s, off.get(4 + i, 4 + j), "zoom ({i}, {j})");
            }
        }
    }
    // Heat maps: zero error everywhere for the reference; the changed pixel at full scale.
    for j in 0..15 {
        for i in 0..18 {
            assert_eq!(sheet.get(zx0 + i, heat_y + j), ramp(0.0));
            let want = if (i / 3, j / 3) == (2, 2) {
                ramp(1.0)
            } else {
                ramp(0.0)
            };
            assert_eq!(sheet.get(zx1 + i, heat_y + j), want, "heat ({i}, {j})");
        }
    }
    // The legend's bar runs from ramp(0) to ramp(1) on the bottom text row.
    let legend_y = sheet.height - 4 - th;
    assert_eq!(sheet.get(4 + 5 + 4, legend_y), ramp(0.0));
    assert_eq!(sheet.get(4 + 5 + 4 + 95, legend_y + th - 1), ramp(1.0));
    // The second column's image holds the changed pixel.
    assert_eq!(sheet.get(x1 + 6, img_y + 6), off.get(6, 6));

    // Written as a PNG for inspection.
    let wide = SheetOptions {
        text_scale: 2,
        zoom: 8,
        padding: 12,
        ..options
    };
    let big = contact_sheet(&[("reference", &reference), ("off by 0.3", &off)], &wide).unwrap();
    write_image(&big, kept("sheet.png")).unwrap();
}

#[test]
fn sheet_refuses_bad_input() {
    let a = edge_image();
    let small = LinearImage::black(8, 8);
    let d = SheetOptions::default();
    assert!(matches!(contact_sheet(&[], &d), Err(SheetError::Empty)));
    let with_ref = SheetOptions {
        reference: Some(&a),
        ..d
    };
    assert!(matches!(
        contact_sheet(&[("small", &small)], &with_ref),
        Err(SheetError::Size { .. })
    ));
    let outside = SheetOptions {
        crop: Some(Crop {
            x: 10,
            y: 0,
            width: 8,
            height: 2,
        }),
        ..d
    };
    let err = contact_sheet(&[("a", &a)], &outside).unwrap_err();
    assert!(matches!(err, SheetError::CropOutside { .. }));
    assert!(err.to_string().contains("`a`"), "{err}");
    let zero_zoom = SheetOptions { zoom: 0, ..d };
    assert!(matches!(
        contact_sheet(&[("a", &a)], &zero_zoom),
        Err(SheetError::BadScale { .. })
    ));
    let bad_heat = SheetOptions {
        heat_scale: Some(f32::NAN),
        ..d
    };
    assert!(matches!(
        contact_sheet(&[("a", &a)], &bad_heat),
        Err(SheetError::BadHeatScale(_))
    ));
    let huge_zoom = SheetOptions {
        zoom: 100_000,
        crop: Some(Crop {
            x: 0,
            y: 0,
            width: 4,
            height: 4,
        }),
        ..d
    };
    assert!(matches!(
        contact_sheet(&[("a", &a)], &huge_zoom),
        Err(SheetError::TooLarge { .. })
    ));
}

#[test]
fn font_sheet_for_inspection() {
    // Every printable glyph, rendered large, written for a human to look at; and checked to
    // put ink in every character cell but the space.
    let text: String = (32u8..=126).map(|c| c as char).collect();
    let mut img = LinearImage::black(text_width(&text[..48], 3) + 6, 2 * 8 * 3 + 6);
    prefilter::imaging::font::draw_text(&mut img, 3, 3, &text[..48], 3, Vec3::ONE);
    prefilter::imaging::font::draw_text(&mut img, 3, 3 + 24, &text[48..], 3, Vec3::ONE);
    for (k, c) in text[1..48].chars().enumerate() {
        let cell = img.crop(3 + 18 * (k as u32 + 1), 3, 15, 21).unwrap();
        assert!(cell.pixels.contains(&Vec3::ONE), "no ink for {c:?}");
    }
    write_image(&img, kept("font.png")).unwrap();
}
