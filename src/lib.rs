//! # prefilter
//!
//! Anti-aliased rasterization after F. C. Crow, "The Aliasing Problem in Computer-Generated
//! Shaded Images" (CACM 1977). A [`Scene`](scene::Scene) (built-in pattern or glTF file) is
//! transformed, lit at its vertices, clipped to the near plane, projected and culled into a
//! [`ScreenScene`](geometry::ScreenScene) of convex polygons in pixel space; a
//! [`Method`](raster::Method) renders that with a [`Filter`](filter::Filter) into a
//! [`LinearImage`](imaging::LinearImage) with [`RenderStats`](raster::RenderStats); the image
//! is encoded (PNG through the sRGB curve, EXR linear) and measured against a reference.
//!
//! Your own triangles, rendered (the README's snippet; `examples/` has more):
//!
//! ```rust,no_run
//! use prefilter::prelude::*;
//!
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     // Your own triangles in pixel coordinates, sharing vertices so that the edges between
//!     // them stay untagged: positions, depths (0 near, 1 far), linear colours, indices.
//!     let positions = [
//!         DVec2::new(8.0, 8.0),
//!         DVec2::new(248.0, 20.0),
//!         DVec2::new(128.0, 240.0),
//!         DVec2::new(20.0, 200.0),
//!     ];
//!     let colors = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE];
//!     let mut scene = ScreenScene::new(256, 256, Vec3::ZERO);
//!     scene.push_indexed(&positions, &[0.5; 4], &colors, &[[0, 1, 2], [0, 2, 3]])?;
//!     // The records method with its defaults ("records/k=4".parse()? sets knobs by spec).
//!     // A bad knob, image size or scene is an error, never a panic.
//!     let rendered = Method::Records(RecordsOptions::DEFAULT).render(&scene, Filter::Box)?;
//!     write_image(&rendered.image, "mine.png")?; // PNG through sRGB; .exr stays linear
//!     println!("{:.1} bytes per pixel", rendered.stats.bytes_per_pixel);
//!     Ok(())
//! }
//! ```
//!
//! A world scene (meshes, materials, a camera) is built with
//! [`Scene::builder`](scene::Scene::builder) and rendered at its size with [`render`]; a glTF
//! file comes from [`scene::gltf::load`].

pub mod buffer;
pub mod coverage;
pub mod filter;
pub mod geometry;
pub mod imaging;
#[cfg(feature = "lab")]
pub mod lab;
pub mod metrics;
pub mod ordered;
pub mod output;
pub mod raster;
pub mod rng;
pub mod scene;
pub mod texture;

/// Renders `scene` at its own size (`scene.width × scene.height`) with `method` and `filter`:
/// the size is checked, the scene projected ([`geometry::project_prepared`], with the
/// adjacent-polygon list when the method reads it) and rendered ([`raster::Method::render`],
/// which checks the knobs, the memory and the projected scene).
pub fn render(
    scene: &scene::Scene,
    method: &raster::Method,
    filter: filter::Filter,
) -> Result<raster::Rendered, raster::RenderError> {
    let (width, height) = (scene.width, scene.height);
    raster::check_image_size(width, height)?;
    let screen = geometry::project_prepared(scene, width, height, method.uses_adjacency());
    method.render(&screen, filter)
}

/// The README's code blocks, compiled (and run, unless marked `no_run`) as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

/// The `glam` this crate's types use (`Vec3`, `DVec2`, `Mat4`), so that users need not pin
/// their own.
pub use glam;

/// What a program that renders needs, in one import: `use prefilter::prelude::*;`.
pub mod prelude {
    pub use crate::filter::Filter;
    pub use crate::geometry::{ScreenScene, project};
    pub use crate::imaging::{LinearImage, write_image};
    pub use crate::raster::priority::PriorityOptions;
    pub use crate::raster::records::RecordsOptions;
    pub use crate::raster::reference::ReferenceOptions;
    pub use crate::raster::scanline::ScanlineOptions;
    pub use crate::raster::supersample::{SamplePattern, SupersampleOptions};
    pub use crate::raster::{Method, RenderError, RenderStats, Rendered};
    pub use crate::render;
    pub use crate::scene::{Camera, Lighting, Material, Mesh, Scene, SceneBuilder};
    pub use glam::{self, DVec2, Mat4, Vec3};
}
