//! Records: the mask resolve against the geometric (exact) resolve, whole renders
//! with the box and tent2 filters on three scenes; bytes per pixel of each are printed.

use criterion::{Criterion, criterion_group, criterion_main};
use prefilter::filter::Filter;
use prefilter::geometry::project;
use prefilter::raster::Method;
use prefilter::scene::patterns;

fn resolve(c: &mut Criterion) {
    let mut group = c.benchmark_group("resolve");
    group.sample_size(10);
    for (name, w, h) in [
        ("picket-fence", 256, 64),
        ("siemens-star", 256, 256),
        ("crow-parabolas", 256, 256),
    ] {
        let p = patterns::find(name).expect("built-in scene");
        let scene = project(&(p.build)(w, h, 0.0), w, h);
        for filter in [Filter::Box, Filter::Tent2] {
            for mode in ["masks", "geometry"] {
                let method: Method = format!("records/resolve={mode}").parse().expect("spec");
                let bytes = method.render(&scene, filter).unwrap().stats.bytes_per_pixel;
                println!("{name} {filter} {mode}: {bytes:.1} bytes/pixel");
                group.bench_function(format!("{name}/{filter}/{mode}"), |b| {
                    b.iter(|| method.render(&scene, filter).unwrap())
                });
            }
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    // Plots need fonts the build machines lack; the numbers are what matter.
    config = Criterion::default().without_plots();
    targets = resolve
}
criterion_main!(benches);
