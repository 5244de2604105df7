//! The memory estimate and limit (src/raster/memory.rs): the estimate follows what the
//! methods allocate, renders over the limit are refused before they start with an error that
//! names the figure, and the CLI's `--memory-limit` and the process's own limits are obeyed
//! (the aborts "memory allocation of 51539607552 bytes failed" are errors now). One test
//! function: the limit is process-wide.

use std::process::Command;

use prefilter::filter::Filter;
use prefilter::geometry::{ScreenScene, project};
use prefilter::raster::memory::{memory_limit, set_memory_limit};
use prefilter::raster::{Method, RenderError};
use prefilter::scene::patterns;

fn screen(name: &str, w: u32, h: u32) -> ScreenScene {
    project(&(patterns::find(name).unwrap().build)(w, h, 0.0), w, h)
}

fn estimate_follows_the_buffers_the_methods_allocate() {
    // A scene with little geometry, so that the image-sized buffers are most of the bytes.
    let s = screen("behind-edge", 160, 120);
    for spec in [
        "point",
        "supersample",
        "supersample/grid:8",
        "supersample/binomial5",
        "scanline",
        "records",
        "records/tagging=off",
        "priority",
        "priority/adjacency",
        "reference/samples=16",
    ] {
        let m: Method = spec.parse().unwrap();
        let estimate = m.estimate_bytes(s.width, s.height) as f64;
        let measured = m.render(&s, Filter::Box).unwrap().stats.bytes as f64;
        let ratio = measured / estimate;
        // The band scratch is counted at its largest (fewer threads or bands use less); the
        // records' store and the tags come on top.
        let most = if spec.starts_with("records") {
            4.0
        } else {
            1.05
        };
        assert!(
            (0.5..=most).contains(&ratio),
            "{spec}: measured {measured}, estimate {estimate}"
        );
    }
}

fn renders_over_the_limit_are_refused_naming_the_figure() {
    let huge = ScreenScene::new(16384, 16384, glam::Vec3::ZERO);
    set_memory_limit(Some(8 << 30));
    assert_eq!(memory_limit().0, 8 << 30);
    let err = "supersample"
        .parse::<Method>()
        .unwrap()
        .render(&huge, Filter::Box)
        .unwrap_err();
    let RenderError::Memory(e) = &err else {
        panic!("{err:?}")
    };
    assert_eq!(e.needed, 16384 * 16384 * (16 * 20 + 12));
    let text = err.to_string();
    for words in [
        "supersample grid:4 kernel at 16384x16384 needs about 89120571392 bytes (332 per pixel)",
        "more than the memory limit (--memory-limit) of 8589934592 bytes",
    ] {
        assert!(text.contains(words), "{text}");
    }
    // Within the limit, the same scene renders.
    let small = screen("behind-edge", 64, 64);
    set_memory_limit(Some(64 * 64 * 20));
    Method::Point.render(&small, Filter::Box).unwrap();
    set_memory_limit(Some(64 * 64 * 20 - 1));
    let err = Method::Point.render(&small, Filter::Box).unwrap_err();
    assert!(matches!(err, RenderError::Memory(_)), "{err:?}");
    // Without a set limit: the machine's, which no 22-terabyte render fits.
    set_memory_limit(None);
    let (limit, source) = memory_limit();
    assert!(!source.contains("--memory-limit"), "{source}");
    let grid64 = "supersample/grid:64".parse::<Method>().unwrap();
    let err = grid64.render(&huge, Filter::Box).unwrap_err();
    assert!(
        matches!(err, RenderError::Memory(ref e) if e.limit == limit),
        "{err:?}"
    );
    // grid:64 at 1024² (4096 sub-samples a pixel, 86 GB) aborted the process on a 24 GiB
    // machine.
    set_memory_limit(Some(24 << 30));
    let megapixel = ScreenScene::new(1024, 1024, glam::Vec3::ZERO);
    let err = grid64.render(&megapixel, Filter::Box).unwrap_err();
    let RenderError::Memory(e) = &err else {
        panic!("{err:?}")
    };
    assert_eq!(e.needed, 1024 * 1024 * (4096 * 20 + 12));
    set_memory_limit(None);
    assert!(
        err.to_string()
            .contains("supersample grid:64 kernel at 1024x1024 needs about 85911928832 bytes"),
        "{err}"
    );
}

fn cli_obeys_the_memory_limit_and_the_process_limits() {
    let prefilter = env!("CARGO_BIN_EXE_prefilter");
    let run = |cmd: &mut Command| {
        let out = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.starts_with("error: ") && !err.contains("panicked"),
            "{err}"
        );
        err
    };
    let err = run(Command::new(prefilter).args([
        "--memory-limit",
        "8G",
        "render",
        "behind-edge",
        "--size",
        "16384x16384",
        "-m",
        "supersample",
    ]));
    assert!(err.contains("needs about 89120571392 bytes"), "{err}");
    assert!(
        err.contains("the memory limit (--memory-limit) of 8589934592"),
        "{err}"
    );
    if cfg!(target_os = "linux") {
        // A 2 GiB address-space limit: scanline at 16384² (the image, 12 bytes per pixel, and
        // one band of 64 rows of f64 sums per thread, 3.3 GB) would abort there; the limit is
        // read and the render refused.
        let err = run(Command::new("sh").args([
            "-c",
            "ulimit -v 2097152 && exec \"$0\" --threads 2 render behind-edge --size 16384x16384 \
             -m scanline",
            prefilter,
        ]));
        assert!(
            err.contains("scanline n=16 at 16384x16384 needs about 3288334336 bytes"),
            "{err}"
        );
        assert!(
            err.contains("the process's address-space limit of 2147483648"),
            "{err}"
        );
    }
}

#[test]
fn memory() {
    estimate_follows_the_buffers_the_methods_allocate();
    renders_over_the_limit_are_refused_naming_the_figure();
    cli_obeys_the_memory_limit_and_the_process_limits();
}
