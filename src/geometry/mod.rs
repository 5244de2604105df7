//! Screen-space geometry: the resolved [`ScreenScene`] (polygon.rs), convex clipping
//! (clip.rs), the projection from a world [`Scene`] (project.rs), the adjacent-polygon list
//! (adjacency/) and the tags it feeds (tagging/).

use std::sync::Arc;

use crate::scene::Scene;

pub mod adjacency;
pub mod clip;
pub mod floor;
pub mod indexed;
pub mod polygon;
pub mod project;
pub mod tagging;

pub use adjacency::SceneAdjacency;
pub use polygon::{
    ColorPlane, Facing, Plane, PolygonId, ProjectionStats, ScreenPolygon, ScreenScene, ScreenVertex,
};
pub use project::project;

/// [`project`], and when `adjacency` asks for it the scene's adjacent-polygon list prepared
/// ([`SceneAdjacency::build`], timed as its `prepare_time`) and attached: for renders that
/// read it ([`Method::uses_adjacency`](crate::raster::Method::uses_adjacency)). Further
/// frames or views of the same meshes reuse it with [`ScreenScene::with_adjacency`].
pub fn project_prepared(scene: &Scene, width: u32, height: u32, adjacency: bool) -> ScreenScene {
    let screen = project(scene, width, height);
    if adjacency {
        screen.with_adjacency(Arc::new(SceneAdjacency::build(scene)))
    } else {
        screen
    }
}
