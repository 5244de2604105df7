//! Parallel bands (src/raster/{point, supersample, scanline}.rs): the image must be
//! bit-identical for 1, 2 and 4 rayon threads, equal to the single-band render (one band
//! holding the whole image, i.e. the sequential algorithm) and to renders with other band
//! heights, and the counters must not change. The point sampler is also checked against a
//! naive sequential z-buffer written here.

use prefilter::filter::Filter;
use prefilter::geometry::{ScreenScene, project};
use prefilter::imaging::LinearImage;
use prefilter::raster::bands::BAND_ROWS;
use prefilter::raster::edges::{self, SampleLattice, ShaderInterpolator};
use prefilter::raster::scanline::ScanlineOptions;
use prefilter::raster::supersample::{DownFilter, SamplePattern, SupersampleOptions};
use prefilter::raster::ties::tie_order;
use prefilter::raster::{Method, Rendered};
use prefilter::scene::patterns;

fn screen(name: &str, w: u32, h: u32) -> ScreenScene {
    let p = patterns::find(name).unwrap_or_else(|| panic!("no pattern {name}"));
    let scene = (p.build)(w, h, 0.37);
    project(&scene, w, h)
}

/// Scenes of every kind: curved bands, a lit perspective solid, many small layered triangles,
/// a tessellated height field with floating objects, interpenetration, sub-pixel objects.
/// Heights are not multiples of [`BAND_ROWS`], so the last band is short.
fn scenes() -> Vec<(&'static str, ScreenScene)> {
    [
        ("crow-parabolas", 128, 120),
        ("rounded-cube", 120, 110),
        ("layers-20k", 160, 150),
        ("mesh-field", 192, 108),
        ("interpenetrating", 96, 77),
        ("small-objects", 128, 100),
    ]
    .into_iter()
    .map(|(n, w, h)| (n, screen(n, w, h)))
    .collect()
}

fn bits(img: &LinearImage) -> Vec<[u32; 3]> {
    img.pixels
        .iter()
        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect()
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

/// The counters of a banded z-buffer pass whose bytes count one band of scratch keys per
/// thread, so that only its bytes depend on the thread count: samples and segments.
fn drawing_counters(r: &Rendered) -> Vec<u64> {
    vec![r.stats.samples, r.stats.segments]
}

/// Asserts that `render` gives the same bits and the same `counters` with 1, 2 and 4 threads
/// and for every band height (unbanded being the reference); returns how many pixels differ
/// from the background (so the caller can check the scene drew something).
fn check_counting(
    what: &str,
    counters: impl Fn(&Rendered) -> Vec<u64>,
    render: impl Fn(u32) -> Rendered + Sync,
) -> usize {
    let reference = in_pool(1, || render(u32::MAX));
    let want = bits(&reference.image);
    for threads in [1, 2, 4] {
        for band in [BAND_ROWS, 5] {
            let got = in_pool(threads, || render(band));
            let diff = bits(&got.image)
                .iter()
                .zip(&want)
                .filter(|(a, b)| a != b)
                .count();
            assert_eq!(
                diff, 0,
                "{what}: {threads} threads, bands of {band}: {diff} pixels differ"
            );
            assert_eq!(counters(&got), counters(&reference), "{what}");
        }
    }
    reference
        .image
        .pixels
        .iter()
        .filter(|p| p.to_array() != reference.image.pixels[0].to_array())
        .count()
}

/// The sequential z-buffer of the point sampler's module doc, without bands or threads: per
/// pixel the nearest `f32` depth, equal depths to the polygon first in the tie order.
fn naive_point(scene: &ScreenScene) -> LinearImage {
    let lattice = SampleLattice::pixel_centres(scene.width, scene.height);
    let mut image = LinearImage::filled(scene.width, scene.height, scene.background);
    let mut front: Vec<Option<(f32, usize)>> = vec![None; lattice.len()];
    for (k, poly) in scene.polygons.iter().enumerate() {
        let shader = ShaderInterpolator::new(poly, &lattice);
        edges::walk(poly, &lattice, |span| {
            shader.shade(span, |m, z, c| {
                let i = span.row as usize * scene.width as usize + m as usize;
                let z = z as f32;
                let wins = front[i].is_none_or(|(held, p)| {
                    z.total_cmp(&held)
                        .then_with(|| tie_order(poly, &scene.polygons[p]))
                        .is_lt()
                });
                if wins {
                    front[i] = Some((z, k));
                    image.pixels[i] = c;
                }
            });
        });
    }
    image
}

#[test]
fn point_is_bit_identical_for_any_threads_and_bands() {
    for (name, s) in scenes() {
        let drawn = check_counting(&format!("point {name}"), drawing_counters, |b| {
            Method::Point.render_banded(&s, Filter::Box, b).unwrap()
        });
        assert!(drawn > 0, "{name}: nothing drawn");
        assert_eq!(
            bits(&Method::Point.render(&s, Filter::Box).unwrap().image),
            bits(&naive_point(&s)),
            "point {name}: differs from the naive sequential z-buffer"
        );
    }
}

#[test]
fn supersample_is_bit_identical_for_any_threads_and_bands() {
    let options = [
        (
            SupersampleOptions::new(SamplePattern::Grid(4), DownFilter::Kernel),
            Filter::Tent2,
        ),
        (
            SupersampleOptions::new(SamplePattern::Jittered(3), DownFilter::Pattern),
            Filter::Box,
        ),
        (
            SupersampleOptions::new(SamplePattern::Binomial5, DownFilter::Pattern),
            Filter::Box,
        ),
    ];
    for (name, s) in scenes() {
        for (o, f) in options {
            let what = format!("{} {name}", o.label_for(f));
            assert!(
                check_counting(&what, drawing_counters, |b| Method::from(o)
                    .render_banded(&s, f, b)
                    .unwrap())
                    > 0,
                "{what}"
            );
        }
    }
}

#[test]
fn scanline_is_bit_identical_for_any_threads_and_bands() {
    let o = ScanlineOptions { subscanlines: 4 };
    for (name, s) in scenes() {
        for f in [Filter::Box, Filter::Mitchell] {
            // Its bytes count one band of accumulators per thread, like the z-buffer passes.
            let what = format!("scanline {name} {f}");
            assert!(
                check_counting(&what, drawing_counters, |b| Method::from(o)
                    .render_banded(&s, f, b)
                    .unwrap())
                    > 0,
                "{what}"
            );
        }
    }
}

#[test]
fn records_are_bit_identical_for_any_threads_and_bands() {
    // The records' bytes include the bands' polygon lists, so they are not compared; every
    // counter of the work done is.
    let counters = |r: &Rendered| {
        let s = &r.stats;
        vec![
            s.samples,
            s.fragments,
            s.tagged_pixels,
            s.culls,
            s.tail_folds,
            s.overflows,
            s.resolve_fallbacks,
        ]
    };
    let specs = [
        ("records", Filter::Tent2),
        ("records/resolve=masks", Filter::Box),
        ("records/k=2/depth=center", Filter::Mitchell),
    ];
    for (name, s) in scenes() {
        for (spec, f) in specs {
            let Ok(Method::Records(o)) = spec.parse::<Method>() else {
                panic!("{spec} is not a records spec")
            };
            let what = format!("{spec} {f} {name}");
            assert!(
                check_counting(&what, counters, |b| Method::from(o)
                    .render_banded(&s, f, b)
                    .unwrap())
                    > 0,
                "{what}"
            );
        }
    }
}

#[test]
fn priority_is_bit_identical_for_any_threads_and_bands() {
    for (name, s) in scenes() {
        for (spec, f) in [
            ("priority", Filter::Tent2),
            ("priority/adjacency", Filter::Box),
        ] {
            let Ok(Method::Priority(o)) = spec.parse::<Method>() else {
                panic!("{spec} is not a priority spec")
            };
            let what = format!("{spec} {f} {name}");
            // Bytes include the bands' polygon lists: not compared.
            let counters = |r: &Rendered| vec![r.stats.samples, r.stats.fragments];
            assert!(
                check_counting(&what, counters, |b| Method::from(o)
                    .render_banded(&s, f, b)
                    .unwrap())
                    > 0,
                "{what}"
            );
        }
    }
}

#[test]
fn render_uses_the_fixed_bands() {
    // `Method::render` is `render_banded(BAND_ROWS)`, whatever the pool.
    let s = screen("layers-20k", 200, 190);
    let o = Method::Scanline(ScanlineOptions { subscanlines: 2 });
    let a = in_pool(2, || o.render(&s, Filter::Tent2).unwrap());
    let b = in_pool(1, || o.render_banded(&s, Filter::Tent2, BAND_ROWS).unwrap());
    assert_eq!(bits(&a.image), bits(&b.image));
    assert_eq!(a.stats.segments, b.stats.segments);
    assert!(a.stats.segments > 1000, "{}", a.stats.segments);
}
