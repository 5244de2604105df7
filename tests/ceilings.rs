//! Accuracy ceilings: no method may get worse against the reference on any built-in scene and
//! filter. Every (scene, filter, method spec) in [`SPECS`] × [`Filter::ALL`] × every built-in
//! scene has a row in `tests/ceilings.tsv` with the RMSE (linear light, against [`REFERENCE`])
//! measured when the row was recorded; the test fails when a render's RMSE exceeds
//! `max(1.5 × recorded, 1e-7)`.
//!
//! Recording: `PREFILTER_RECORD_CEILINGS=1 cargo test --release --test ceilings -- --ignored
//! record_ceilings` adds the rows that are missing and lowers a row whose method got better; it
//! never raises one. A ceiling that must rise (a method traded accuracy on purpose) is edited
//! by hand, with the reason in the commit message.

mod support;

use std::collections::BTreeMap;
use std::path::PathBuf;

use prefilter::filter::Filter;
use prefilter::scene::patterns;
use rayon::prelude::*;
use support::{REFERENCE, render, rmse, screen_at};

/// The method specs held to their ceilings: every method's default, and the records knobs
/// that trade accuracy for speed or memory.
const SPECS: [&str; 9] = [
    "point",
    "supersample",
    "scanline",
    "priority",
    "records",
    "records/resolve=masks",
    "records/k=2",
    "records/resolve=masks/mask=16",
    "records/coverage=table:64:4",
];

/// A ceiling is this many times the recorded RMSE …
const SLACK: f64 = 1.5;
/// … but never below this (rounding of an exact method).
const FLOOR: f64 = 1e-7;
/// The animation time the scenes are rendered at: it puts the animated scenes' edges off the
/// pixel grid (still scenes ignore it).
const TIME: f64 = 3.0;

/// The image size a scene is measured at: its own aspect, the longer side 64 pixels (128 for
/// the Crow pattern, whose structure needs them), the shorter at least 16.
fn size_of(p: &patterns::Pattern) -> (u32, u32) {
    let long = if p.name == "crow-parabolas" {
        128.0
    } else {
        64.0
    };
    let (w, h) = (f64::from(p.default_size.0), f64::from(p.default_size.1));
    let s = long / w.max(h);
    (
        ((w * s).round() as u32).max(16),
        ((h * s).round() as u32).max(16),
    )
}

type Key = (String, String, String);

fn table_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/ceilings.tsv")
}

/// The recorded rows: `scene<TAB>filter<TAB>spec<TAB>rmse`, `#` comments.
fn recorded() -> BTreeMap<Key, f64> {
    let text = std::fs::read_to_string(table_path()).unwrap_or_default();
    let mut rows = BTreeMap::new();
    for (n, line) in text.lines().enumerate() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split('\t').collect();
        assert_eq!(f.len(), 4, "ceilings.tsv line {}: {line:?}", n + 1);
        let value: f64 = f[3]
            .parse()
            .unwrap_or_else(|e| panic!("ceilings.tsv line {}: {e}", n + 1));
        let key = (f[0].to_string(), f[1].to_string(), f[2].to_string());
        assert!(
            rows.insert(key, value).is_none(),
            "ceilings.tsv line {}: duplicate row",
            n + 1
        );
    }
    rows
}

/// RMSE of every spec and filter on one scene.
fn measure(p: &patterns::Pattern) -> Vec<(Key, f64)> {
    let (w, h) = size_of(p);
    let screen = screen_at(p.name, w, h, TIME);
    Filter::ALL
        .par_iter()
        .flat_map_iter(|&filter| {
            let reference = render(REFERENCE, &screen, filter);
            SPECS
                .iter()
                .map(|spec| {
                    let e = rmse(&render(spec, &screen, filter), &reference);
                    let key = (p.name.to_string(), filter.to_string(), spec.to_string());
                    (key, e)
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn no_method_is_worse_than_its_ceiling_on_any_built_in_scene() {
    let table = recorded();
    let rows: Vec<(Key, f64)> = patterns::all().par_iter().flat_map_iter(measure).collect();
    let mut failures = Vec::new();
    for ((scene, filter, spec), e) in &rows {
        let key = (scene.clone(), filter.clone(), spec.clone());
        match table.get(&key) {
            None => failures.push(format!(
                "{scene} {filter} {spec}: no ceiling recorded (RMSE now {e:.3e}); record it \
                 with PREFILTER_RECORD_CEILINGS=1 cargo test --release --test ceilings -- \
                 --ignored record_ceilings"
            )),
            Some(&was) => {
                let ceiling = (SLACK * was).max(FLOOR);
                println!("{scene:20} {filter:8} {spec:32} {e:10.3e} (ceiling {ceiling:.3e})");
                if e.is_nan() || *e > ceiling {
                    failures.push(format!(
                        "{scene} {filter} {spec}: RMSE {e:.3e} above its ceiling {ceiling:.3e} \
                         (recorded {was:.3e})"
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
#[ignore = "writes tests/ceilings.tsv: run with PREFILTER_RECORD_CEILINGS=1 to record"]
fn record_ceilings() {
    assert!(
        std::env::var_os("PREFILTER_RECORD_CEILINGS").is_some(),
        "set PREFILTER_RECORD_CEILINGS=1 to write tests/ceilings.tsv"
    );
    let mut table = recorded();
    for p in patterns::all() {
        for (key, e) in measure(p) {
            let row = table.entry(key).or_insert(e);
            *row = row.min(e);
        }
    }
    let mut text = String::from(
        "# scene\tfilter\tspec\tRMSE against the reference when recorded (tests/ceilings.rs)\n",
    );
    for ((scene, filter, spec), e) in &table {
        text.push_str(&format!("{scene}\t{filter}\t{spec}\t{e:.6e}\n"));
    }
    std::fs::write(table_path(), text).unwrap();
}
