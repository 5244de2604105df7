//! The lab: a small sweep writes its CSV (every row every figure), JSON and
//! non-empty charts; temporal figures are right where the answer is known (a still scene has
//! no temporal error; a small object moving across pixels keeps its total intensity when
//! prefiltered and flickers when point sampled; a rising horizontal edge crawls under point
//! sampling only); the Pareto front is right on hand-made points; continuity separates
//! point sampling from prefiltering by more than 10×; animate and gallery write their files.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use glam::DVec2;
use indicatif::ProgressBar;
use prefilter::filter::Filter;
use prefilter::geometry::{ScreenScene, project};
use prefilter::lab::animate::{AnimateOptions, animate, animate_screens};
use prefilter::lab::continuity::{DEFAULT_DIRECTION, continuity};
use prefilter::lab::gallery::{FAILURE_SCENES, GalleryOptions, gallery};
use prefilter::lab::pareto::pareto_front;
use prefilter::lab::sweep::{SweepOptions, run};
use prefilter::lab::table::CSV_COLUMNS;
use prefilter::raster::Method;
use prefilter::scene::Rgb;
use prefilter::scene::patterns;
use prefilter::scene::source::SceneSource;

mod common;

use common::TempDir;

fn methods(specs: &[&str]) -> Vec<Method> {
    specs.iter().map(|s| s.parse().unwrap()).collect()
}

/// Distinct colours of a PNG.
fn colours(path: &Path) -> usize {
    let img = image::open(path).unwrap().into_rgb8();
    img.pixels().map(|p| p.0).collect::<HashSet<_>>().len()
}

#[test]
fn a_small_sweep_writes_csv_json_and_charts() {
    let options = SweepOptions {
        scenes: vec!["slender-triangle".into(), "small-objects".into()],
        methods: methods(&[
            "point",
            "supersample/grid:2",
            "supersample/grid:4",
            "scanline/4",
        ]),
        filters: vec![Filter::Box],
        size: (32, 32),
        repeats: 2,
        reference_samples: 64,
    };
    let result = run(&options, &ProgressBar::hidden()).unwrap();
    assert_eq!(result.rows.len(), 2 * 4);
    assert_eq!(result.references.len(), 2);
    let tmp = TempDir::new("lab", "sweep");
    let dir = tmp.join("out");
    let written = result.write(&dir).unwrap();

    // The CSV parses and every row has every figure.
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header, CSV_COLUMNS);
    let text_columns = ["scene", "filter", "spec", "name", "family", "label", "host"];
    let mut rows = 0;
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), header.len(), "{line}");
        for (name, f) in header.iter().zip(&fields) {
            assert!(!f.is_empty(), "{name} empty in {line}");
            if !text_columns.contains(name) {
                let v: f64 = f
                    .parse()
                    .unwrap_or_else(|_| panic!("{name} = {f} in {line}"));
                assert!(!v.is_nan(), "{name} is NaN in {line}");
            }
        }
        rows += 1;
    }
    assert_eq!(rows, 8);
    // Errors are real: point worse than 4 × 4 on both scenes.
    for scene in &options.scenes {
        let r = |spec: &str| {
            result
                .rows
                .iter()
                .find(|m| &m.scene == scene && m.spec.starts_with(spec))
                .unwrap()
                .rmse
        };
        assert!(r("point") > r("supersample/grid:4"), "{scene}");
    }

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), 8);
    assert_eq!(json["references"].as_array().unwrap().len(), 2);

    // Charts: per scene and all scenes, three kinds, PNG and SVG.
    let pngs: Vec<&PathBuf> = written
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    assert_eq!(pngs.len(), 3 * 3, "{pngs:?}");
    for p in &pngs {
        let n = colours(p);
        assert!(n > 2, "{}: {n} colours", p.display());
        let svg = std::fs::read_to_string(p.with_extension("svg")).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("<text"),
            "{}",
            p.display()
        );
    }
    assert!(dir.join("charts/all-scenes/box-time-vs-error.png").exists());
    assert!(
        dir.join("charts/small-objects/box-error-vs-knob.png")
            .exists()
    );
    let readme = std::fs::read_to_string(dir.join("README.md")).unwrap();
    for kind in ["time-vs-error", "memory-vs-error", "error-vs-knob"] {
        assert!(readme.contains(kind), "{kind}");
    }
    let choosing = std::fs::read_to_string(dir.join("choosing-a-method.md")).unwrap();
    assert!(
        choosing.contains("| scene | filter | method |"),
        "{choosing}"
    );
    // point is the fastest, so it is on every front.
    assert!(choosing.matches("`point`").count() >= 3, "{choosing}");
    // The accuracy table: one row per scene, each cell the measured RMSE of its method.
    let accuracy = std::fs::read_to_string(dir.join("accuracy.md")).unwrap();
    for scene in &options.scenes {
        let line = accuracy
            .lines()
            .find(|l| l.starts_with(&format!("| {scene} |")))
            .unwrap_or_else(|| panic!("{scene} in {accuracy}"));
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        for (i, spec) in result.methods.iter().enumerate() {
            let m = result
                .rows
                .iter()
                .find(|m| &m.scene == scene && m.filter == result.filters[0] && &m.spec == spec)
                .unwrap();
            let cell: f64 = cells[2 + i].parse().unwrap();
            assert!(
                (cell - m.rmse).abs() <= 5e-3 * m.rmse.abs() + 1e-300,
                "{scene} {spec}: {cell} vs {}",
                m.rmse
            );
        }
    }
}

#[test]
fn pareto_front_of_hand_made_points() {
    // (time, error) of six imaginary methods.
    let pts = [
        (1.0, 0.30), // 0: fastest, worst: on the front
        (2.0, 0.10), // 1: on the front
        (2.5, 0.20), // 2: dominated by 1
        (8.0, 0.01), // 3: on the front
        (9.0, 0.01), // 4: as good as 3 but slower
        (4.0, 0.05), // 5: on the front
    ];
    assert_eq!(pareto_front(&pts), vec![0, 1, 5, 3]);
}

/// A 16 × 16 scene with one white `side × side` square with its corner at `corner`.
fn square(corner: DVec2, side: f64) -> ScreenScene {
    let mut s = ScreenScene::new(16, 16, Rgb::ZERO);
    let p = [
        corner,
        corner + DVec2::new(side, 0.0),
        corner + DVec2::new(side, side),
        corner + DVec2::new(0.0, side),
    ];
    s.push_flat(&p, 0.5, Rgb::ONE).unwrap();
    s
}

fn options(specs: &[&str], filter: Filter) -> AnimateOptions {
    AnimateOptions {
        methods: methods(specs),
        filter,
        frames: 0, // unused by animate_screens
        step: 1.0,
        size: None,
        reference_samples: 64,
    }
}

#[test]
fn a_still_scene_has_no_temporal_error_and_no_flicker() {
    let source = SceneSource::parse("behind-edge").unwrap();
    let mut o = options(
        &["point", "supersample/jittered:4", "scanline/4"],
        Filter::Tent2,
    );
    o.frames = 3;
    o.size = Some((24, 24));
    let anim = animate(&source, &o).unwrap();
    assert_eq!(anim.tracks.len(), 4);
    for t in &anim.tracks {
        assert_eq!(t.temporal_error, [0.0, 0.0], "{}", t.spec);
        assert_eq!(t.flicker, [0.0, 0.0], "{}", t.spec);
        assert_eq!(t.flicker_vs_reference, [0.0, 0.0], "{}", t.spec);
        assert_eq!(t.per_frame_error.len(), 3);
    }
}

#[test]
fn a_small_object_crossing_pixels_flickers_only_when_point_sampled() {
    // A 0.5 px square moving (0.13, 0.07) px a frame for 24 frames, across pixel borders.
    // (Its height is 8 sub-scanlines of scanline/16, so that method is exact in y too; the
    // reference is exact whatever the size.)
    let n = 24;
    let screens: Vec<ScreenScene> = (0..n)
        .map(|k| {
            square(
                DVec2::new(6.2, 7.1) + DVec2::new(0.13, 0.07) * k as f64,
                0.5,
            )
        })
        .collect();
    let times: Vec<f64> = (0..n).map(|k| k as f64).collect();
    for filter in [Filter::Box, Filter::Tent2] {
        let anim = animate_screens(
            "square",
            &screens,
            &times,
            &options(&["point", "scanline/16"], filter),
        )
        .unwrap();
        let flicker = |spec: &str| {
            let t = anim
                .tracks
                .iter()
                .find(|t| t.spec.starts_with(spec))
                .unwrap();
            (t.summary.max_flicker, t.summary.mean_flicker)
        };
        let (reference, scanline, point) =
            (flicker("reference"), flicker("scanline"), flicker("point"));
        println!(
            "{filter}: max flicker reference {reference:?}, scanline {scanline:?}, point {point:?}"
        );
        // The square's total intensity is 3 × 0.25 wherever it is.
        assert!(reference.0 < 1e-5, "{reference:?}");
        assert!(scanline.0 < 1e-5, "{scanline:?}");
        // Point sampling: the square lights a whole pixel (3) or nothing.
        assert!(point.0 >= 2.9, "{point:?}");
        assert!(point.1 > 0.2, "{point:?}");
    }
}

#[test]
fn a_rising_horizontal_edge_crawls_under_point_sampling_only() {
    let source = SceneSource::parse("horizontal-edge").unwrap();
    let mut o = options(&["point", "scanline/16"], Filter::Box);
    o.frames = 9; // the edge rises 8/16 px
    o.size = Some((16, 16));
    let anim = animate(&source, &o).unwrap();
    let crawl = |spec: &str| {
        anim.tracks
            .iter()
            .find(|t| t.spec.starts_with(spec))
            .unwrap()
            .summary
            .max_abs_crawl
            .unwrap()
    };
    let (r, s, p) = (crawl("reference"), crawl("scanline"), crawl("point"));
    println!("max |crawl| px: reference {r:.2e}, scanline/16 {s:.2e}, point {p:.3}");
    assert!(r < 1e-4, "{r}");
    assert!(s < 1e-4, "{s}");
    assert!(p >= 0.4, "{p}");

    let tmp = TempDir::new("lab", "animate");
    let dir = tmp.join("out");
    let written = anim.write(&dir).unwrap();
    assert!(dir.join("point.gif").exists());
    let gif = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(dir.join("point.gif")).unwrap(),
    ))
    .unwrap();
    use image::AnimationDecoder;
    assert_eq!(gif.into_frames().count(), 9);
    let csv = std::fs::read_to_string(dir.join("temporal.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 9);
    for chart in [
        "error",
        "flicker",
        "flicker-vs-reference",
        "crawl",
        "temporal-error",
    ] {
        let p = dir.join(format!("{chart}.png"));
        assert!(written.contains(&p), "{chart}");
        assert!(colours(&p) > 2, "{chart}");
    }
}

#[test]
fn continuity_of_point_sampling_is_over_ten_times_prefilterings() {
    let (w, h) = (64, 32);
    let scene = (patterns::find("slender-triangle").unwrap().build)(w, h, 0.0);
    let screen = project(&scene, w, h);
    let figure = |spec: &str| {
        continuity(
            &spec.parse().unwrap(),
            &screen,
            Filter::Box,
            1.0 / 64.0,
            64,
            DEFAULT_DIRECTION,
        )
        .unwrap()
    };
    let point = figure("point");
    let scanline = figure("scanline/64");
    let reference = figure("reference/samples=64");
    println!(
        "max |Δ|/δ: point {:.2}, scanline/64 {:.3}, reference {:.3}; mean: {:.4} {:.4} {:.4}",
        point.max_per_px,
        scanline.max_per_px,
        reference.max_per_px,
        point.mean_per_px,
        scanline.mean_per_px,
        reference.mean_per_px
    );
    // A point-sampled pixel jumps by the full contrast 1 in one step: 1/δ = 64.
    assert!(point.max_per_px >= 60.0, "{point:?}");
    assert!(
        point.max_per_px >= 10.0 * scanline.max_per_px,
        "{scanline:?}"
    );
    assert!(
        point.max_per_px >= 10.0 * reference.max_per_px,
        "{reference:?}"
    );
}

#[test]
fn the_gallery_shows_every_failure_scene() {
    let g = gallery(&GalleryOptions {
        methods: methods(&["point", "scanline/4"]),
        filter: Filter::Box,
        size: (32, 32),
        reference_samples: 64,
    })
    .unwrap();
    assert_eq!(g.comparisons.len(), FAILURE_SCENES.len());
    assert_eq!(g.continuity.len(), 2);
    let tmp = TempDir::new("lab", "gallery");
    let dir = tmp.join("out");
    g.write(&dir).unwrap();
    let report = std::fs::read_to_string(dir.join("gallery.md")).unwrap();
    for s in FAILURE_SCENES {
        assert!(report.contains(&format!("## {s} ")), "{s}");
    }
    assert!(
        report.contains("seam max"),
        "tessellated-plane has its seam figure"
    );
    let page = image::open(dir.join("gallery.png")).unwrap().into_rgb8();
    assert!(page.height() > 8 * 3 * 32);
}
