//! The scaling study: the power-law fit is exact on exact power laws; the
//! triangle-count scenes have the triangles asked for at any size, and `mesh-field` is the
//! same scene built through them; a quick study writes its files with sane figures — `point`
//! holds less than a plain 20 B/px z-buffer (its image and one band of keys per thread), and
//! records' memory above the plain z-buffer follows the tagged pixels, not the image area; the
//! CLI runs the quick preset and fails cleanly on bad input.

use std::process::Command;

use indicatif::ProgressBar;
use prefilter::lab::scaling::{
    OBJECT_TRIANGLES, ScalingOptions, ScalingResult, Study, fit_power, run, scaling_scene,
};
use prefilter::raster::Method;
use prefilter::scene::Scene;
use prefilter::scene::patterns::bench::{self, FieldSurface};
use proptest::prelude::*;
use serde_json::Value;

mod common;

use common::TempDir;

fn triangles(scene: &Scene) -> usize {
    scene.meshes.iter().map(|m| m.polygon_count()).sum()
}

#[test]
fn the_fit_is_exact_on_a_power_law() {
    let pts: Vec<(f64, f64)> = [1e3, 4e3, 1.6e4, 6.4e4, 2.56e5, 1e6]
        .iter()
        .map(|&x: &f64| (x, 3.0 * x.powf(1.5)))
        .collect();
    let f = fit_power(&pts).unwrap();
    assert!((f.exponent - 1.5).abs() < 1e-12, "{f:?}");
    assert!((f.coefficient / 3.0 - 1.0).abs() < 1e-9, "{f:?}");
    assert!((f.r2 - 1.0).abs() < 1e-12 && f.points == 6, "{f:?}");
    // Not a power law: a bent curve fits worse than a straight one.
    let bent: Vec<(f64, f64)> = pts.iter().map(|&(x, _)| (x, x + 1e4)).collect();
    let g = fit_power(&bent).unwrap();
    assert!(g.r2 < 0.99 && g.exponent > 0.0 && g.exponent < 1.0, "{g:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn the_fit_recovers_any_exponent(
        a in -2.0f64..3.0,
        c in 0.01f64..100.0,
        x0 in 0.5f64..1e3,
        steps in proptest::collection::vec(1.1f64..10.0, 1..6),
    ) {
        let mut x = x0;
        let mut pts = vec![(x, c * x.powf(a))];
        for s in steps {
            x *= s;
            pts.push((x, c * x.powf(a)));
        }
        let f = fit_power(&pts).unwrap();
        prop_assert!((f.exponent - a).abs() < 1e-9, "{:?} vs {}", f, a);
        prop_assert!((f.coefficient / c - 1.0).abs() < 1e-6, "{:?} vs {}", f, c);
    }
}

#[test]
fn scaling_scenes_have_the_triangles_asked_for() {
    for (w, h) in [(1920, 1080), (320, 180), (1000, 300), (512, 512)] {
        for (n, surface) in [
            (1_000.0, FieldSurface::Smooth),
            (4_000.0, FieldSurface::Faceted),
            (30_000.0, FieldSurface::Smooth),
            (250_000.0, FieldSurface::Faceted),
        ] {
            let scene = scaling_scene(w, h, n, surface);
            let got = triangles(&scene) as f64;
            assert!(
                (got / n - 1.0).abs() < 0.04,
                "{w}x{h}: {got} triangles for {n}"
            );
            let (nx, ny) = bench::field_grid_with(w, h, n - OBJECT_TRIANGLES as f64);
            assert_eq!(scene.meshes[0].polygon_count(), 2 * (nx * ny) as usize);
            assert_eq!(scene.meshes.len(), 1 + bench::FIELD_OBJECTS as usize);
        }
    }
    // A million at 1080p: cells of about 2 px², still within a few per cent.
    let got = triangles(&scaling_scene(1920, 1080, 1e6, FieldSurface::Smooth)) as f64;
    assert!((got / 1e6 - 1.0).abs() < 0.01, "{got}");
    // Too few for the field: the objects alone.
    assert_eq!(
        triangles(&scaling_scene(64, 64, 10.0, FieldSurface::Smooth)),
        OBJECT_TRIANGLES as usize
    );
}

#[test]
fn mesh_field_is_mesh_field_with_its_own_density() {
    for (w, h) in [(256, 256), (333, 97)] {
        let n = bench::field_triangles(w, h);
        assert_eq!(bench::field_grid(w, h), bench::field_grid_with(w, h, n));
        let a = format!("{:?}", bench::mesh_field(w, h, 0.7));
        let b = format!("{:?}", bench::mesh_field_with(w, h, n, 0.7));
        assert!(a == b, "{w}x{h}");
        let faceted = bench::field_scene(w, h, n, 0.7, FieldSurface::Faceted);
        assert!(format!("{:?}", bench::faceted_field(w, h, 0.7)) == format!("{faceted:?}"));
    }
    assert_eq!(bench::field_triangles(1920, 1080), bench::FIELD_TRIANGLES);
}

fn rows<'a>(
    r: &'a ScalingResult,
    study: Study,
    spec: &'a str,
) -> Vec<&'a prefilter::lab::scaling::ScalingRow> {
    r.rows
        .iter()
        .filter(|x| x.study == study && x.spec == spec)
        .collect()
}

#[test]
fn a_quick_study_writes_sane_files_and_records_memory_follows_the_tagged_pixels() {
    // Without settling every record holds its fragments, so the store's bytes are a function
    // of the tagged pixels alone (settling, the default, gives a record whose one surface
    // covers the footprint no slot: see `settling_changes_memory_not_the_picture` in
    // tests/records.rs).
    let methods: Vec<Method> = [
        "point",
        "records/settle=off",
        "records/tagging=off/settle=off",
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let specs: Vec<String> = methods.iter().map(Method::spec).collect();
    let (point, records, untagged) = (&specs[0], &specs[1], &specs[2]);
    let mut options = ScalingOptions::quick(methods);
    options.sizes = vec![(96, 96), (192, 192), (384, 384)];
    let result = run(&options, &ProgressBar::hidden()).unwrap();
    let tmp = TempDir::new("scaling", "quick");
    let dir = tmp.join("out");
    let written = result.write(&dir).unwrap();
    for name in [
        "scaling.csv",
        "scaling.json",
        "scaling.md",
        "charts/time-vs-triangles.png",
        "charts/time-vs-triangles.svg",
        "charts/bytes-per-pixel-vs-triangles.png",
        "charts/time-vs-pixels.svg",
        "charts/bytes-per-pixel-vs-pixels.png",
    ] {
        let p = dir.join(name);
        assert!(written.contains(&p), "{name} not written");
        assert!(std::fs::metadata(&p).unwrap().len() > 100, "{name} empty");
    }
    let csv = std::fs::read_to_string(dir.join("scaling.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 6, "{csv}");
    let svg = std::fs::read_to_string(dir.join("charts/time-vs-triangles.svg")).unwrap();
    assert!(
        svg.contains("records/k=8/settle=off (t ∝ n^"),
        "legend without exponent"
    );

    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("scaling.json")).unwrap()).unwrap();
    let jrows = json["rows"].as_array().unwrap();
    assert_eq!(jrows.len(), 18);
    for r in jrows {
        let t = r["time_median_s"].as_f64().unwrap();
        assert!(t > 0.0 && t < 10.0, "{r}");
        let (w, h) = (r["width"].as_u64().unwrap(), r["height"].as_u64().unwrap());
        assert_eq!(r["pixels"].as_u64().unwrap(), w * h);
        let asked = r["triangles_asked"].as_f64().unwrap();
        let got = r["triangles"].as_f64().unwrap();
        assert!((got / asked - 1.0).abs() < 0.25, "{r}");
        assert!(r["phases"].as_array().is_some());
        assert_eq!(r["zbuffer_bytes"].as_u64(), Some(20 * w * h), "{r}");
        if r["spec"] == point.as_str() {
            // The 12-byte colour of every pixel, and 8-byte keys for one band per thread.
            let b = r["bytes_per_pixel"].as_f64().unwrap();
            assert!((12.0..=20.0).contains(&b), "{r}");
        }
    }
    assert_eq!(json["fits"].as_array().unwrap().len(), 6);

    // Records keep records only at tagged pixels: with tagging the edges of a few dozen
    // objects, without it every pixel. The record store's bytes follow the tagged pixels
    // within a factor of 4 (an edge pixel holds more fragments than an interior one)
    // although they differ by more than 10× — a store of W × H × K would hold the same bytes
    // either way, a ratio below 0.1 here. (The whole render's bytes above the z-buffer also
    // hold the tagging's per-triangle structures, which do not follow the tagged pixels.)
    for study in [Study::Triangles, Study::Resolution] {
        for (on, off) in rows(&result, study, records)
            .into_iter()
            .zip(rows(&result, study, untagged))
        {
            assert_eq!(off.tagged_pixels, off.pixels);
            let tagged = off.tagged_pixels as f64 / on.tagged_pixels as f64;
            assert!(
                tagged > 10.0,
                "{} {}x{}: {tagged}",
                study.name(),
                on.width,
                on.height
            );
            let extra = |r: &prefilter::lab::scaling::ScalingRow| r.record_bytes as f64;
            assert!(extra(on) > 0.0 && on.record_bytes < on.bytes - on.zbuffer_bytes);
            let ratio = (extra(off) / extra(on)) / tagged;
            assert!(
                (0.25..4.0).contains(&ratio),
                "{} {}x{}: record store bytes {} vs {}, tagged {} vs {}",
                study.name(),
                on.width,
                on.height,
                extra(off),
                extra(on),
                off.tagged_pixels,
                on.tagged_pixels
            );
        }
    }
    // Over the resolution study the tagged fraction shrinks, and with it records' bytes per
    // pixel: total bytes grow more slowly than the pixels. Point's hold 12 to 20 B/px (its
    // image, and keys for at most one band per thread), so over the study's 16× of pixels
    // the exponent between the end points is at least 1 + ln(12/20) / ln 16 ≈ 0.82, and at
    // most 1; the fit runs through the sizes between too, so the test allows 0.8.
    let fit = |spec: &str| {
        result
            .fits
            .iter()
            .find(|f| f.study == Study::Resolution && f.spec == spec)
            .and_then(|f| f.bytes)
            .unwrap()
    };
    assert!(
        (0.8..=1.0 + 1e-9).contains(&fit(point).exponent),
        "{:?}",
        fit(point)
    );
    assert!(fit(records).exponent < 0.9, "{:?}", fit(records));
    // Records everywhere hold per pixel their image, sampled polygon and tags, and one band
    // of records in flight per thread (which grows with the width alone), so their bytes
    // grow with an exponent between ½ and 1 (0.66 over this study's sizes).
    assert!(
        (0.5..=1.0 + 1e-9).contains(&fit(untagged).exponent),
        "{:?}",
        fit(untagged)
    );
}

#[test]
fn the_cli_runs_the_quick_preset_and_rejects_bad_counts() {
    let tmp = TempDir::new("scaling", "cli");
    let dir = tmp.join("out");
    let out = Command::new(env!("CARGO_BIN_EXE_prefilter"))
        .args([
            "--threads",
            "2",
            "scaling",
            "--quick",
            "--methods",
            "point,records",
        ])
        .args(["--triangles", "1k,2k", "--study", "triangles", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("triangles study"), "{stdout}");
    assert!(!stdout.contains("resolution study"), "{stdout}");
    assert!(stdout.contains("| `records/k=8` |"), "{stdout}");
    assert!(stdout.contains("2 thread(s)"), "{stdout}");
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("scaling.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), 4);
    assert_eq!(json["threads"], serde_json::json!([2]));
    assert!(dir.join("charts/time-vs-triangles.png").is_file());
    assert!(!dir.join("charts/time-vs-pixels.png").exists());

    let bad = Command::new(env!("CARGO_BIN_EXE_prefilter"))
        .args(["scaling", "--quick", "--triangles", "0"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success() && err.contains("triangle count `0`"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
