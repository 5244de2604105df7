//! # prefilter
//!
//! Anti-aliased rasterization after F. C. Crow, "The Aliasing Problem in Computer-Generated
//! Shaded Images" (CACM 1977). A [`Scene`](scene::Scene) (built-in pattern or glTF file) is
//! transformed, lit at its vertices, clipped to the near plane, projected and culled into a
//! [`ScreenScene`](geometry::ScreenScene) of convex polygons in pixel space; a
//! [`Method`](raster::Method) renders that with a [`Filter`](filter::Filter) into a
//! [`LinearImage`](imaging::LinearImage) with [`RenderStats`](raster::RenderStats); the image
//! is encoded (PNG through the sRGB curve, EXR linear) and measured against a reference.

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
    pub use crate::scene::{Camera, Lighting, Material, Mesh, Scene};
    pub use glam::{self, DVec2, Mat4, Vec3};
}
