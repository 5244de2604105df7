//! Screen-space geometry: the resolved [`ScreenScene`] (polygon.rs), convex clipping
//! (clip.rs) and the projection from a world [`Scene`](crate::scene::Scene) (project.rs).

pub mod adjacency;
pub mod clip;
pub mod floor;
pub mod polygon;
pub mod project;
pub mod tagging;

pub use polygon::{
    ColorPlane, Facing, Plane, PolygonId, ProjectionStats, ScreenPolygon, ScreenScene, ScreenVertex,
};
pub use project::project;
