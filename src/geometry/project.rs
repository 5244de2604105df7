//! World → screen: transform, light at vertices, clip to the near plane, project, cull.

use crate::geometry::ScreenScene;
use crate::scene::Scene;

/// Projects `scene` for a `width × height` image.
pub fn project(scene: &Scene, width: u32, height: u32) -> ScreenScene {
    let _ = scene;
    todo!("projection: {width}x{height}")
}
