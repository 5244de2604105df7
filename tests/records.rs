//! The coverage-record z-buffer (issue 4): accuracy against the exact reference, order
//! independence, behind-an-edge, seams, tagging, energy and bounded memory.

use prefilter::filter::Filter;
use prefilter::geometry::{ScreenScene, project};
use prefilter::imaging::LinearImage;
use prefilter::metrics::errors;
use prefilter::raster::Method;
use prefilter::scene::patterns;

fn screen(name: &str, w: u32, h: u32) -> ScreenScene {
    let p = patterns::find(name).unwrap_or_else(|| panic!("no scene {name}"));
    let scene = (p.build)(w, h, 0.0);
    project(&scene, w, h)
}

fn render(spec: &str, s: &ScreenScene, f: Filter) -> LinearImage {
    spec.parse::<Method>().unwrap().render(s, f).image
}

fn rmse(a: &LinearImage, b: &LinearImage) -> f64 {
    errors(a, b).unwrap().rmse
}

#[test]
fn accuracy_survey() {
    for name in [
        "behind-edge",
        "tessellated-plane",
        "picket-fence",
        "slender-triangle",
        "small-objects",
        "siemens-star",
        "interpenetrating",
        "cyclic-overlap",
        "deep-stack",
    ] {
        let s = screen(name, 64, 64);
        for f in [Filter::Box, Filter::Tent2] {
            let reference = render("reference", &s, f);
            let rec = render("records", &s, f);
            let ss = render("supersample/4", &s, f);
            println!(
                "{name:20} {f:6} records {:.2e} ss4 {:.2e}",
                rmse(&rec, &reference),
                rmse(&ss, &reference)
            );
        }
    }
}
