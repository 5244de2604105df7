//! Crow's conventional tiler (Fig. 10–11).

use super::{Rendered, Renderer};
use crate::filter::Filter;
use crate::geometry::ScreenScene;

/// One sample at each pixel centre.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointSampler;

impl Renderer for PointSampler {
    fn label(&self) -> String {
        "point".into()
    }
    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered {
        let _ = (scene, filter);
        todo!()
    }
}
