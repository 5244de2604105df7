//! Rendering methods (DESIGN §7). Every method sees only the [`ScreenScene`] and a
//! [`Filter`], and returns a [`Rendered`] image with honest [`RenderStats`]. A new method is
//! one file here and one variant of [`Method`].

pub mod edges;
pub mod point;
pub mod priority;
pub mod records;
pub mod reference;
pub mod scanline;
pub mod spec;
pub mod supersample;

use std::time::Duration;

use crate::filter::Filter;
use crate::geometry::ScreenScene;
use crate::imaging::LinearImage;

/// The result of a render.
#[derive(Clone, Debug)]
pub struct Rendered {
    pub image: LinearImage,
    pub stats: RenderStats,
}

/// Counters and timings of one render (DESIGN §9); zero where a method has no such thing.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct RenderStats {
    /// Method name and its parameters, e.g. `supersample grid 4 box`.
    pub method: String,
    /// Wall time per phase, in order, excluding scene loading and projection.
    pub phases: Vec<Phase>,
    /// Point samples taken (depth tests), all pixels.
    pub samples: u64,
    /// Pixels touched by some polygon's filter footprint.
    pub footprint_pixels: u64,
    /// Coverage fragments produced.
    pub fragments: u64,
    /// Tagged pixels (records).
    pub tagged_pixels: u64,
    /// Fragments folded into tail aggregates (records).
    pub tail_folds: u64,
    /// Fragments culled by a fragment covering the whole footprint (records).
    pub culls: u64,
    /// Records settled by the count pass: one visible surface covering the whole footprint,
    /// the z-buffer's sample, so the pixel keeps the z-buffer's colour and stores no fragment
    /// (records).
    pub settled: u64,
    /// Records whose bounded storage overflowed (records).
    pub overflows: u64,
    /// Records the geometric resolve handed to the mask resolve (piece budget exceeded or a
    /// mask-only fragment; records).
    pub resolve_fallbacks: u64,
    /// Visible segments on sub-scanlines (scanline).
    pub segments: u64,
    /// Bytes of working memory (framebuffers, depth, records, tags), measured from the
    /// buffers actually allocated.
    pub bytes: u64,
    /// `bytes / (width · height)`.
    pub bytes_per_pixel: f64,
    /// Bytes of the record store alone, part of `bytes` (records: per-record state, fragment
    /// slots and tails) — what follows the tagged pixels.
    pub record_bytes: u64,
    /// Standard error of a stochastic estimate, where the method makes one (reference).
    pub standard_error: Option<f64>,
    /// Free-form notes, e.g. which way the reference computed the image.
    pub notes: Vec<String>,
}

/// Wall time of one phase of a render.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Phase {
    pub name: &'static str,
    #[serde(serialize_with = "seconds")]
    pub time: Duration,
}

fn seconds<S: serde::Serializer>(d: &Duration, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(d.as_secs_f64())
}

impl RenderStats {
    /// Stats named after a method.
    pub fn named(method: impl Into<String>) -> Self {
        Self {
            method: method.into(),
            ..Self::default()
        }
    }

    /// Runs `f`, recording its wall time as phase `name`.
    pub fn time<T>(&mut self, name: &'static str, f: impl FnOnce() -> T) -> T {
        let start = std::time::Instant::now();
        let out = f();
        self.phases.push(Phase {
            name,
            time: start.elapsed(),
        });
        out
    }

    /// Total wall time over all phases.
    pub fn total_time(&self) -> Duration {
        self.phases.iter().map(|p| p.time).sum()
    }

    /// Sets `bytes` and `bytes_per_pixel` for an image of `pixels` pixels.
    pub fn set_bytes(&mut self, bytes: usize, pixels: usize) {
        self.bytes = bytes as u64;
        self.bytes_per_pixel = bytes as f64 / pixels.max(1) as f64;
    }
}

/// Largest image accepted, in pixels (2²⁸ ≈ 268 M pixels, 16384 × 16384): methods allocate a
/// few tens of bytes per pixel, so larger images are refused up front rather than failing on
/// allocation.
pub const MAX_PIXELS: u64 = 1 << 28;

/// An image size refused up front.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("image size {width}x{height} ({pixels} pixels) exceeds the limit of {limit} pixels")]
pub struct SizeError {
    pub width: u32,
    pub height: u32,
    pub pixels: u64,
    pub limit: u64,
}

/// Refuses image sizes whose buffers would not fit ([`MAX_PIXELS`]), or that are empty.
pub fn check_image_size(width: u32, height: u32) -> Result<(), SizeError> {
    let pixels = u64::from(width) * u64::from(height);
    if pixels == 0 || pixels > MAX_PIXELS {
        return Err(SizeError {
            width,
            height,
            pixels,
            limit: MAX_PIXELS,
        });
    }
    Ok(())
}

/// A rendering method: renders a screen scene with a reconstruction filter.
pub trait Renderer {
    /// Short name with parameters, for tables and file names.
    fn label(&self) -> String;
    /// Renders `scene` filtered by `filter`.
    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered;
}

/// Every method with its options; `Method::render` dispatches.
#[derive(Clone, Debug, PartialEq)]
pub enum Method {
    /// Crow's conventional tiler: one sample at each pixel centre (Fig. 11).
    Point,
    /// The conventional tiler at sub-sample positions, then a discrete down-filter.
    Supersample(supersample::SupersampleOptions),
    /// The single-pass scanning algorithm: exact visible segments on sub-scanlines, each
    /// splatted with equation (5).
    Scanline(scanline::ScanlineOptions),
    /// The coverage-record z-buffer: a z-buffer at untagged pixels, K-nearest fragment
    /// records with sub-sample masks at tagged ones, resolved after drawing.
    Records(records::RecordsOptions),
    /// Depth priority: back to front, filtered coverage as alpha.
    Priority(priority::PriorityOptions),
    /// Ground truth: exact where layered, a dense stratified supersampler elsewhere.
    Reference(reference::ReferenceOptions),
}

impl Method {
    fn renderer(&self) -> &dyn Renderer {
        match self {
            Method::Point => &point::PointSampler,
            Method::Supersample(o) => o,
            Method::Scanline(o) => o,
            Method::Reference(o) => o,
            Method::Records(o) => o,
            Method::Priority(o) => o,
        }
    }

    /// Renders with this method.
    pub fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered {
        self.renderer().render(scene, filter)
    }

    /// Name and parameters.
    pub fn label(&self) -> String {
        self.renderer().label()
    }
}
