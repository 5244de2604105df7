//! Supersampling.

use super::{Rendered, Renderer};
use crate::filter::Filter;
use crate::geometry::ScreenScene;

/// Options of the supersampler.
#[derive(Clone, Debug, PartialEq)]
pub struct SupersampleOptions {
    /// Grid size per axis.
    pub grid: u32,
}

impl Renderer for SupersampleOptions {
    fn label(&self) -> String {
        format!("supersample grid {}", self.grid)
    }
    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered {
        let _ = (scene, filter);
        todo!()
    }
}
