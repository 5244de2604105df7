//! `compare`: on a built-in scene it produces the table, CSV, JSON, one PNG
//! per method and the contact sheet, and the errors it reports order the methods the way the
//! paper says they should: point sampling worse than a 4 × 4 supersampler, which is worse
//! than exact-in-x scanline prefiltering.

use prefilter::filter::Filter;
use prefilter::geometry::project;
use prefilter::lab::compare::{CompareOptions, compare};
use prefilter::lab::table::CSV_COLUMNS;
use prefilter::raster::Method;
use prefilter::scene::patterns;

mod common;

use common::TempDir;

fn methods(specs: &[&str]) -> Vec<Method> {
    specs.iter().map(|s| s.parse().unwrap()).collect()
}

#[test]
fn compare_writes_table_csv_json_images_and_sheet_and_orders_the_errors() {
    let (w, h) = (48, 32);
    let scene = (patterns::find("slender-triangle").unwrap().build)(w, h, 0.0);
    let screen = project(&scene, w, h);
    let options = CompareOptions {
        methods: methods(&["supersample/grid:4", "point", "scanline/16"]),
        filter: Filter::Box,
        reference_samples: 256,
        repeats: 2,
    };
    let c = compare("slender-triangle", &screen, &options).unwrap();
    assert_eq!(c.rows.len(), 4);
    assert_eq!(c.rows[3].family, "reference");
    assert_eq!(c.rows[3].rmse, 0.0);
    let rmse = |spec: &str| {
        c.rows
            .iter()
            .find(|m| m.spec.starts_with(spec))
            .unwrap()
            .rmse
    };
    let (point, ss4, scan) = (rmse("point"), rmse("supersample/grid:4"), rmse("scanline"));
    println!("RMSE point {point:.4e}, supersample 4x4 {ss4:.4e}, scanline/16 {scan:.4e}");
    assert!(point > 2.0 * ss4, "point {point} vs 4x4 {ss4}");
    assert!(ss4 > scan, "4x4 {ss4} vs scanline {scan}");
    // point is listed: its row is the baseline.
    assert!(c.point_listed);
    let p = c.rows.iter().find(|m| m.spec == "point").unwrap();
    assert_eq!(p.time_vs_point, 1.0);

    let table = c.table();
    for m in &c.rows {
        assert!(table.contains(&m.name), "{table}");
    }
    assert!(table.contains("RMSE") && table.contains("× point") && table.contains("B/px"));

    let tmp = TempDir::new("compare", "slender");
    let dir = tmp.join("out");
    let written = c.write(&dir).unwrap();
    assert!(written.warnings.is_empty(), "{:?}", written.warnings);
    let written = written.files;
    assert_eq!(written.len(), 2 + 4 + 1);
    let csv = std::fs::read_to_string(dir.join("compare.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0].split(',').count(), CSV_COLUMNS.len());
    assert_eq!(lines.len(), 5);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("compare.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), 4);
    assert_eq!(json["scene"], "slender-triangle");
    for f in ["point.png", "reference.png", "scanline_16.png", "sheet.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let sheet = image::open(dir.join("sheet.png")).unwrap().into_rgb8();
    // Four columns of at least the image's width each.
    assert!(sheet.width() >= 4 * w, "{}", sheet.width());
    assert!(sheet.height() > 2 * h);
}

#[test]
fn point_is_timed_as_the_baseline_when_not_listed() {
    let (w, h) = (32, 32);
    let scene = (patterns::find("small-objects").unwrap().build)(w, h, 0.0);
    let screen = project(&scene, w, h);
    let options = CompareOptions {
        methods: methods(&["scanline/4"]),
        filter: Filter::Tent2,
        reference_samples: 64,
        repeats: 1,
    };
    let c = compare("small-objects", &screen, &options).unwrap();
    assert!(!c.point_listed);
    assert!(c.point_median_s > 0.0);
    assert_eq!(c.rows.len(), 2);
    assert!(c.rows[0].time_vs_point.is_finite() && c.rows[0].time_vs_point > 0.0);
    // The footer is wrapped to the table's width.
    let table = c.table().split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        table.contains("timed as the baseline, not listed"),
        "{table}"
    );
}

#[test]
fn the_cli_compare_command_writes_its_folder() {
    let tmp = TempDir::new("compare", "cli");
    let dir = tmp.join("out");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_prefilter"))
        .args([
            "compare",
            "behind-edge",
            "--size",
            "32x32",
            "--methods",
            "point,supersample/grid:4",
            "--repeats",
            "1",
            "--reference-samples",
            "64",
            "-o",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("supersample/grid:4"), "{stdout}");
    for f in ["compare.csv", "compare.json", "sheet.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    // A bad spec is an error, not a silent skip.
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_prefilter"))
        .args(["compare", "behind-edge", "--methods", "pointy", "-o"])
        .arg(tmp.join("bad"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("pointy"));
}
