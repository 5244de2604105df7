//! Criterion benchmarks of every method on the benchmark scenes: `mesh-field` (1920×1080,
//! about 200 000 triangles), `faceted-field` (the same surface, one colour per face, every edge
//! a crease), `layers-20k` (1024², 20 000 triangles),
//! `crow-parabolas` at 1024² (Crow Fig. 3) and `rounded-cube` at its default 256², each with
//! the box filter, projection done once outside the timing. Methods: point, supersample/4
//! (4×4 grid, kernel down-filter), records (defaults), scanline (16 sub-scanlines), priority.
//!
//! Stages of records (`records-stages/<scene>/<stage>`) are timed from the
//! [`RenderStats`](prefilter::raster::RenderStats) of each render (criterion's
//! `iter_custom`): the wall-time phases tag+samples (tagging and the z-buffer pass,
//! concurrently), setup and bands, and the bands' stages walk, select, draw (fragments' `F`)
//! and resolve (CPU time summed over the parallel bands), on `mesh-field`, `faceted-field`,
//! `layers-20k` and the Crow pattern at 1024².
//!
//! Scenes are projected with their adjacent-polygon list prepared once
//! (`project_prepared`), as the CLI and the lab render them; `prepare/<scene>` times that
//! preparation on its own.
//!
//! Kept short so that `cargo bench` ends in a few minutes on 2 cores: 10 samples of one
//! iteration each (flat sampling), 1 s warm-up, 3 s measurement (scanline, about 1.4 s a
//! render on `mesh-field`, takes its ten samples however long they last).
//! Rayon uses all cores; set `RAYON_NUM_THREADS` to pin the thread count.

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};
use prefilter::filter::Filter;
use prefilter::geometry::{SceneAdjacency, ScreenScene, project_prepared};
use prefilter::raster::Method;
use prefilter::scene::patterns;

/// (scene, width, height).
const SCENES: [(&str, u32, u32); 5] = [
    ("mesh-field", 1920, 1080),
    ("faceted-field", 1920, 1080),
    ("layers-20k", 1024, 1024),
    ("crow-parabolas", 1024, 1024),
    ("rounded-cube", 256, 256),
];

const METHODS: [&str; 5] = ["point", "supersample/4", "records", "scanline", "priority"];

/// Phases and band stages of the records method.
const RECORD_PHASES: [&str; 7] = [
    "tag+samples",
    "setup",
    "bands",
    "walk",
    "select",
    "draw",
    "resolve",
];

/// The scene projected with its adjacent-polygon list prepared, as the CLI and the lab do:
/// every iteration reuses it.
fn screen(name: &str, w: u32, h: u32) -> ScreenScene {
    let p = patterns::find(name).expect("built-in scene");
    project_prepared(&(p.build)(w, h, 0.0), w, h, true)
}

fn configure<'a>(
    c: &'a mut Criterion,
    name: &str,
) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut g = c.benchmark_group(name);
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    g
}

fn methods(c: &mut Criterion) {
    for (name, w, h) in SCENES {
        let s = screen(name, w, h);
        let mut g = configure(c, &format!("{name}-{w}x{h}"));
        for spec in METHODS {
            let method: Method = spec.parse().expect("method spec");
            g.bench_function(BenchmarkId::from_parameter(spec), |b| {
                b.iter(|| method.render(&s, Filter::Box).unwrap())
            });
        }
        g.finish();
    }
}

fn record_stages(c: &mut Criterion) {
    let method: Method = "records".parse().expect("method spec");
    for (name, w, h) in &SCENES[..4] {
        let s = screen(name, *w, *h);
        let mut g = configure(c, &format!("records-stages/{name}"));
        for phase in RECORD_PHASES {
            g.bench_function(BenchmarkId::from_parameter(phase), |b| {
                b.iter_custom(|iters| {
                    (0..iters)
                        .map(|_| {
                            let r = method.render(&s, Filter::Box).unwrap();
                            r.stats
                                .phases
                                .iter()
                                .chain(&r.stats.stages)
                                .filter(|p| p.name == phase)
                                .map(|p| p.time)
                                .sum::<Duration>()
                        })
                        .sum()
                })
            });
        }
        g.finish();
    }
}

/// The scenes' `prepare` phase: the adjacent-polygon list of their meshes, built once per scene.
fn prepare(c: &mut Criterion) {
    let mut g = configure(c, "prepare");
    for (name, w, h) in &SCENES[..3] {
        let scene = (patterns::find(name).expect("built-in scene").build)(*w, *h, 0.0);
        g.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| SceneAdjacency::build(&scene))
        });
    }
    g.finish();
}

// No plots: criterion's plotters backend needs a system font, which CI machines may lack.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = methods, record_stages, prepare
}
criterion_main!(benches);
