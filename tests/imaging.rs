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
    contact_sheet_with_layout, read_image, write_image, write_image_with,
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
    let (sheet, layout) = contact_sheet_with_layout(&[("a", &a), ("bb", &b)], &options).unwrap();
    assert_eq!(layout.shrink, 1);
    let [ca, cb] = layout.columns.as_slice() else {
        panic!("{layout:?}")
    };
    // Images copied exactly where the layout says, centred in columns as wide as the widest
    // of image and label, the columns twice the padding apart and right of the row names.
    assert_eq!(sheet.crop(ca.image.x, ca.image.y, 16, 12).unwrap(), a);
    assert_eq!(sheet.crop(cb.image.x, cb.image.y, 10, 20).unwrap(), b);
    assert_eq!(ca.width, 16.max(text_width("a", 1)));
    assert_eq!(cb.width, 10.max(text_width("bb", 1)));
    assert_eq!(cb.x, ca.x + ca.width + 8);
    assert!(ca.x >= 4 + text_width("image", 1) + 8, "{ca:?}");
    assert_eq!(ca.image.y, cb.image.y);
    assert_eq!(sheet.width, cb.x + cb.width + 4);
    assert_eq!(sheet.height, 4 + text_height(1) + 4 + 20 + 4);
    // Labels are drawn in the label row, the row name beside the images; the corners are
    // background.
    let ink = |x: u32, y: u32, w: u32, h: u32| {
        sheet
            .crop(x, y, w, h)
            .unwrap()
            .pixels
            .iter()
            .any(|p| p.x > 0.5)
    };
    assert!(ink(ca.x, 4, ca.width, text_height(1)));
    assert!(ink(4, ca.image.y, text_width("image", 1), text_height(1)));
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
    let (sheet, layout) =
        contact_sheet_with_layout(&[("ref", &reference), ("off", &off)], &options).unwrap();
    let [c0, c1] = layout.columns.as_slice() else {
        panic!("{layout:?}")
    };
    // Columns as wide as their captions ("RMSE 0.00e0" and the RMSE of one channel off by
    // 0.3 over 3 × 192 channels), rows: label, image, zoom, heat map, caption, legend.
    let rmse = ((0.3f64 * 0.3) / (3.0 * 192.0)).sqrt();
    assert_eq!(c1.width, text_width(&format!("RMSE {rmse:.2e}"), 1));
    assert_eq!(c0.width, text_width("RMSE 0.00e0", 1));
    let th = text_height(1);
    assert_eq!(
        sheet.height,
        4 + (th + 4) + (12 + 4) + (15 + 4) + (15 + 4) + (th + 4) + (th + 4)
    );
    for c in [c0, c1] {
        assert_eq!(c.zoom.unwrap().width, 18);
        assert_eq!(c.heat.unwrap().height, 15);
    }
    let (x0, img_y) = (c0.image.x, c0.image.y);
    // The full image, with the crop outlined just outside the crop rectangle.
    assert_eq!(sheet.get(x0 + 4, img_y + 4), reference.get(4, 4));
    assert_eq!(sheet.get(x0 + 3, img_y + 3), options.highlight);
    assert_eq!(sheet.get(x0 + 10, img_y + 9), options.highlight);
    assert_eq!(sheet.get(x0 + 2, img_y + 2), reference.get(2, 2));
    // The zoom: crop pixel (i, j) is the 3 × 3 block at (3i, 3j).
    let (z0, z1) = (c0.zoom.unwrap(), c1.zoom.unwrap());
    for j in 0..5 {
        for i in 0..6 {
            for (dx, dy) in [(0, 0), (2, 2), (1, 2)] {
                let s = sheet.get(z0.x + 3 * i + dx, z0.y + 3 * j + dy);
                assert_eq!(s, reference.get(4 + i, 4 + j), "zoom ({i}, {j})");
                let s = sheet.get(z1.x + 3 * i + dx, z1.y + 3 * j + dy);
                assert_eq!(s, off.get(4 + i, 4 + j), "zoom ({i}, {j})");
            }
        }
    }
    // Heat maps: zero error everywhere for the reference; the changed pixel at full scale.
    let (h0, h1) = (c0.heat.unwrap(), c1.heat.unwrap());
    for j in 0..15 {
        for i in 0..18 {
            assert_eq!(sheet.get(h0.x + i, h0.y + j), ramp(0.0));
            let want = if (i / 3, j / 3) == (2, 2) {
                ramp(1.0)
            } else {
                ramp(0.0)
            };
            assert_eq!(sheet.get(h1.x + i, h1.y + j), want, "heat ({i}, {j})");
        }
    }
    // The legend's bar runs from ramp(0) to ramp(1) on the bottom text row.
    let legend_y = sheet.height - 4 - th;
    let bar_x = 4 + text_width("0", 1) + 4;
    assert_eq!(sheet.get(bar_x, legend_y), ramp(0.0));
    assert_eq!(sheet.get(bar_x + 95, legend_y + th - 1), ramp(1.0));
    // The second column's image holds the changed pixel.
    assert_eq!(sheet.get(c1.image.x + 6, c1.image.y + 6), off.get(6, 6));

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
fn a_sheet_too_wide_shows_its_images_shrunk_and_labels_never_touch() {
    // Eight 600-pixel-wide images would make a sheet of about 5000 px: shown shrunk by 2,
    // each pixel the mean of a 2 × 2 block.
    let reference = LinearImage::filled(600, 40, Vec3::splat(0.25));
    let images: Vec<LinearImage> = (0..8).map(|_| reference.clone()).collect();
    let labels: Vec<String> = (0..8).map(|i| format!("method/number-{i}")).collect();
    let entries: Vec<(&str, &LinearImage)> =
        labels.iter().map(String::as_str).zip(&images).collect();
    let options = SheetOptions {
        reference: Some(&reference),
        ..SheetOptions::default()
    };
    let (sheet, layout) = contact_sheet_with_layout(&entries, &options).unwrap();
    assert_eq!(layout.shrink, 2);
    assert!(sheet.width <= 4096, "{}", sheet.width);
    assert_eq!(layout.columns[0].image.width, 300);
    for pair in layout.columns.windows(2) {
        assert!(pair[0].x + pair[0].width + 8 <= pair[1].x, "{pair:?}");
    }
    // Narrow images: labels wider than them break after a slash, and columns stay apart.
    let small = LinearImage::filled(24, 24, Vec3::splat(0.5));
    let narrow: Vec<(&str, &LinearImage)> = ["supersample/grid:4", "priority/adjacency=off"]
        .into_iter()
        .map(|l| (l, &small))
        .collect();
    let (_, layout) = contact_sheet_with_layout(&narrow, &SheetOptions::default()).unwrap();
    assert_eq!(layout.columns[0].label_lines, ["supersample/", "grid:4"]);
    assert_eq!(
        layout.columns[1].label_lines,
        ["priority/", "adjacency=off"]
    );
    let (a, b) = (&layout.columns[0], &layout.columns[1]);
    assert!(a.x + a.width + 8 <= b.x);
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
    // Every printable character, rendered large, written for a human to look at; and checked
    // to put ink within its advance for every character but the space.
    let text: String = (32u8..=126).map(|c| c as char).collect();
    let line_h = text_height(3);
    let mut img = LinearImage::black(text_width(&text[..48], 3) + 6, 2 * line_h + 6);
    prefilter::imaging::font::draw_text(&mut img, 3, 3, &text[..48], 3, Vec3::ONE);
    prefilter::imaging::font::draw_text(&mut img, 3, 3 + line_h as i64, &text[48..], 3, Vec3::ONE);
    for (k, c) in text[..48].char_indices().skip(1) {
        let (x0, x1) = (
            3 + text_width(&text[..k], 3),
            3 + text_width(&text[..=k], 3),
        );
        let cell = img.crop(x0, 3, (x1 - x0).max(1), line_h).unwrap();
        assert!(cell.pixels.iter().any(|p| p.x > 0.3), "no ink for {c:?}");
    }
    write_image(&img, kept("font.png")).unwrap();
}
