//! Helpers shared by the method tests: build a built-in scene, render a method spec, measure.
#![allow(dead_code)]

use prefilter::filter::Filter;
use prefilter::geometry::{ScreenScene, project};
use prefilter::imaging::LinearImage;
use prefilter::metrics::errors;
use prefilter::raster::{Method, Rendered};
use prefilter::scene::patterns;

/// The built-in flat (unlit, constant-colour) scenes the accuracy claims are made on.
pub const FLAT_SCENES: [&str; 12] = [
    "crow-parabolas",
    "slender-triangle",
    "picket-fence",
    "siemens-star",
    "zone-plate",
    "small-objects",
    "tessellated-plane",
    "behind-edge",
    "interpenetrating",
    "deep-stack",
    "cyclic-overlap",
    "horizontal-edge",
];

/// A built-in scene projected at `w × h`, time `t`.
pub fn screen_at(name: &str, w: u32, h: u32, t: f64) -> ScreenScene {
    let p = patterns::find(name).unwrap_or_else(|| panic!("no scene {name}"));
    let scene = (p.build)(w, h, t);
    project(&scene, w, h)
}

/// A built-in scene projected at `w × h`, time 0.
pub fn screen(name: &str, w: u32, h: u32) -> ScreenScene {
    screen_at(name, w, h, 0.0)
}

/// Renders `scene` with the method `spec`.
pub fn run(spec: &str, scene: &ScreenScene, filter: Filter) -> Rendered {
    spec.parse::<Method>()
        .unwrap_or_else(|e| panic!("{e}"))
        .render(scene, filter)
        .unwrap()
}

/// The image of [`run`].
pub fn render(spec: &str, scene: &ScreenScene, filter: Filter) -> LinearImage {
    run(spec, scene, filter).image
}

/// RMSE in linear light.
pub fn rmse(a: &LinearImage, b: &LinearImage) -> f64 {
    errors(a, b).unwrap().rmse
}

/// The exact reference where the scene is layered, a dense supersampler elsewhere, with
/// enough samples (64² × 4 per pixel) that its standard error stays near 1e-4.
pub const REFERENCE: &str = "reference/samples=4096";

/// The polygons of `scene` with ids renumbered after reordering them by `order`.
pub fn permuted(scene: &ScreenScene, order: &[usize]) -> ScreenScene {
    let mut s = scene.clone();
    s.polygons = order.iter().map(|&k| scene.polygons[k].clone()).collect();
    for (k, p) in s.polygons.iter_mut().enumerate() {
        p.id = k as u32;
    }
    s
}
