//! Rendering methods (DESIGN §7). Every method sees only the [`ScreenScene`] and a
//! [`Filter`], and returns a [`Rendered`] image with honest [`RenderStats`]. A new method is
//! one file here and one variant of [`Method`].

pub mod bands;
pub mod edges;
pub mod memory;
pub mod point;
pub mod priority;
pub mod records;
pub mod reference;
pub mod scanline;
pub mod spec;
pub mod supersample;
pub mod ties;
pub mod wboit;

use std::time::Duration;

use crate::filter::Filter;
use crate::geometry::ScreenScene;
use crate::geometry::project::GUARD_BAND;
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
    /// Bytes of the record store alone, part of `bytes` (records: the candidates, fragment
    /// slots and tails of the bands in flight, one per thread) — what follows the tagged
    /// pixels.
    pub record_bytes: u64,
    /// The bound the method states for `bytes` on this scene (records: see
    /// `raster::records`); zero where a method states none.
    pub bytes_bound: u64,
    /// Bands that ran in bounded mode (records: their candidates outgrew the budget).
    pub bounded_bands: u64,
    /// CPU time per stage summed over the parallel bands (records: walk, select, draw,
    /// resolve), beside the wall-time `phases`.
    pub stages: Vec<Phase>,
    /// Standard error of a stochastic estimate, where the method makes one (reference).
    pub standard_error: Option<f64>,
    /// Free-form notes, e.g. which way the reference computed the image.
    pub notes: Vec<String>,
    /// Bytes of the textures the scene's polygons use (texels and the prefiltered tables
    /// built), part of `bytes` (every method that looks textures up).
    pub texture_bytes: u64,
    /// Transparent polygons (opacity below 1) the method drew opaque, because it does not
    /// composite transparency (also said in `notes`).
    pub transparent_as_opaque: u64,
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

/// Why a render was refused. Every check runs before anything is allocated or drawn, so
/// no input reaches a method's internals in a state they would panic on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The image is empty or larger than [`MAX_PIXELS`].
    #[error(transparent)]
    Size(#[from] SizeError),
    /// A knob outside its documented range (see [`spec`]).
    #[error(transparent)]
    Knob(#[from] spec::KnobError),
    /// The estimated memory exceeds the limit, or cannot be reserved (see [`memory`]).
    #[error(transparent)]
    Memory(#[from] memory::MemoryError),
    /// The screen scene breaks an invariant the methods rely on (see [`check_scene`]).
    #[error("scene polygon {polygon}: {reason}")]
    Scene { polygon: usize, reason: String },
}

/// Checks what every method assumes of a [`ScreenScene`], as
/// [`geometry::project`](crate::geometry::project) produces it: each polygon has at least
/// three vertices with finite positions within [`GUARD_BAND`] of the image, finite depths and
/// colours, finite depth and colour planes, positive
/// (screen-clockwise) area and a convex outline; the ids are a permutation of the indices,
/// and with `ids_in_order` (methods that tag edges) `polygons[k].id == k`.
pub fn check_scene(scene: &ScreenScene, ids_in_order: bool) -> Result<(), RenderError> {
    let n = scene.polygons.len();
    let bad = |polygon: usize, reason: String| RenderError::Scene { polygon, reason };
    let mut seen = vec![false; n];
    let lo = glam::DVec2::splat(-GUARD_BAND);
    let hi = glam::DVec2::new(f64::from(scene.width), f64::from(scene.height)) + GUARD_BAND;
    for (k, poly) in scene.polygons.iter().enumerate() {
        let id = poly.id as usize;
        if id >= n || std::mem::replace(&mut seen[id], true) {
            return Err(bad(
                k,
                format!("id {id} is out of range or repeated ({n} polygons)"),
            ));
        }
        if ids_in_order && id != k {
            return Err(bad(
                k,
                format!("has id {id}; this method needs polygons[k].id == k"),
            ));
        }
        if poly.vertices.len() < 3 {
            return Err(bad(k, format!("has {} vertices", poly.vertices.len())));
        }
        // One pass over the vertices for both tests; the message names the first vertex
        // that fails the first test, else the first that fails the second.
        let (mut not_finite, mut outside) = (None, None);
        for (i, v) in poly.vertices.iter().enumerate() {
            if not_finite.is_none()
                && !(v.pos.is_finite() && v.z.is_finite() && v.color.is_finite())
            {
                not_finite = Some(i);
            }
            if outside.is_none() && !(v.pos.cmpge(lo).all() && v.pos.cmple(hi).all()) {
                outside = Some(i);
            }
        }
        if let Some(v) = not_finite {
            return Err(bad(
                k,
                format!("vertex {v} has a NaN or infinite position, depth or colour"),
            ));
        }
        if let Some(v) = outside {
            let p = poly.vertices[v].pos;
            return Err(bad(
                k,
                format!(
                    "vertex {v} at ({:e}, {:e}) lies beyond the guard band ({GUARD_BAND} px \
                     around the image), where differences of coordinates lose precision; \
                     geometry::project clips there",
                    p.x, p.y
                ),
            ));
        }
        let (d, c) = (&poly.depth, &poly.color);
        let planes = [
            d.a, d.b, d.c, c.r.a, c.r.b, c.r.c, c.g.a, c.g.b, c.g.c, c.b.a, c.b.b, c.b.c,
        ];
        if !planes.iter().all(|x| x.is_finite()) {
            return Err(bad(k, "has a NaN or infinite depth or colour plane".into()));
        }
        if let Some(t) = &poly.textures
            && !(t.emissive.is_finite() && t.maps().all(|m| m.is_finite()))
        {
            return Err(bad(
                k,
                "has a NaN or infinite texture plane or emission".into(),
            ));
        }
        if !convex_clockwise(poly) {
            return Err(bad(
                k,
                "is not convex with positive (screen-clockwise) area".into(),
            ));
        }
    }
    Ok(())
}

/// True when every turn of the outline is clockwise on the screen (y down) or straight, the
/// area is positive and the edge directions sweep one turn (`dx` changes sign at most
/// twice), which together make a convex polygon; allocation-free, a few flops per vertex.
fn convex_clockwise(poly: &crate::geometry::ScreenPolygon) -> bool {
    let v = &poly.vertices;
    let n = v.len();
    let next = |i: usize| if i + 1 == n { 0 } else { i + 1 };
    let (mut area, mut flips, mut last_dx) = (0.0, 0, 0.0f64);
    // The sign of a non-zero `dx`: the positions are finite, so `signum` is `dx > 0`.
    let mut first_dx = None;
    for i in 0..n {
        let (j, k) = (next(i), next(next(i)));
        let (a, b, c) = (v[i].pos, v[j].pos, v[k].pos);
        if (b - a).perp_dot(c - b) < 0.0 {
            return false;
        }
        area += a.perp_dot(b);
        let dx = b.x - a.x;
        if dx != 0.0 {
            first_dx.get_or_insert(dx > 0.0);
            flips += usize::from(last_dx != 0.0 && (dx > 0.0) != (last_dx > 0.0));
            last_dx = dx;
        }
    }
    // The sign of the first edge against the last closes the loop.
    if let Some(positive) = first_dx {
        flips += usize::from(positive != (last_dx > 0.0));
    }
    area > 0.0 && flips <= 2
}

/// The method internals behind [`Method`]: infallible, for options and scenes that passed
/// [`Method::validate`].
pub(crate) trait Renderer {
    /// Short name with parameters, for tables and file names.
    fn label(&self) -> String;
    /// Renders `scene` filtered by `filter`.
    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered;
}

/// Every method with its options; `Method::render` validates, then dispatches.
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
    /// Weighted blended order-independent transparency (McGuire & Bavoil 2013): opaque
    /// surfaces by depth priority, transparent ones in one unsorted, weighted pass.
    Wboit(wboit::WboitOptions),
    /// Ground truth: exact where layered, a dense stratified supersampler elsewhere.
    Reference(reference::ReferenceOptions),
}

impl From<point::PointSampler> for Method {
    fn from(_: point::PointSampler) -> Self {
        Method::Point
    }
}

impl From<supersample::SupersampleOptions> for Method {
    fn from(o: supersample::SupersampleOptions) -> Self {
        Method::Supersample(o)
    }
}

impl From<scanline::ScanlineOptions> for Method {
    fn from(o: scanline::ScanlineOptions) -> Self {
        Method::Scanline(o)
    }
}

impl From<records::RecordsOptions> for Method {
    fn from(o: records::RecordsOptions) -> Self {
        Method::Records(o)
    }
}

impl From<priority::PriorityOptions> for Method {
    fn from(o: priority::PriorityOptions) -> Self {
        Method::Priority(o)
    }
}

impl From<wboit::WboitOptions> for Method {
    fn from(o: wboit::WboitOptions) -> Self {
        Method::Wboit(o)
    }
}

impl From<reference::ReferenceOptions> for Method {
    fn from(o: reference::ReferenceOptions) -> Self {
        Method::Reference(o)
    }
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
            Method::Wboit(o) => o,
        }
    }

    /// Whether the method indexes per-polygon data by id (it tags edges).
    fn ids_in_order(&self) -> bool {
        match self {
            Method::Records(_) => true,
            Method::Priority(o) => o.adjacency,
            _ => false,
        }
    }

    /// Everything [`Method::render`] checks before it draws: the image size, every knob
    /// ([`Method::check`]), the memory its image-sized buffers need against the limit
    /// ([`memory`]) and the scene ([`check_scene`]).
    pub fn validate(&self, scene: &ScreenScene) -> Result<(), RenderError> {
        check_image_size(scene.width, scene.height)?;
        self.check()?;
        memory::check_memory(self, scene.width, scene.height)?;
        check_scene(scene, self.ids_in_order())
    }

    /// Renders with this method, after [`Method::validate`].
    ///
    /// ```
    /// use prefilter::prelude::*;
    /// let mut scene = ScreenScene::new(8, 8, Vec3::ZERO);
    /// scene.push_flat(&[DVec2::new(1.0, 1.0), DVec2::new(7.0, 2.0), DVec2::new(3.0, 7.0)], 0.5, Vec3::ONE);
    /// let rendered = Method::Point.render(&scene, Filter::Box).unwrap();
    /// assert_eq!(rendered.image.get(3, 3), Vec3::ONE);
    /// // A knob out of range is an error, not a panic.
    /// let bad: Method = Method::Scanline(ScanlineOptions { subscanlines: 0 });
    /// assert!(matches!(bad.render(&scene, Filter::Box), Err(RenderError::Knob(_))));
    /// ```
    pub fn render(&self, scene: &ScreenScene, filter: Filter) -> Result<Rendered, RenderError> {
        self.validate(scene)?;
        let mut rendered = self.renderer().render(scene, filter);
        if matches!(self, Method::Scanline(_)) && scene.is_textured() {
            let untextured = scene
                .polygons
                .iter()
                .filter(|p| p.textures.is_some())
                .count();
            rendered.stats.notes.push(format!(
                "scanline does not look textures up: {untextured} textured polygons drawn with \
                 their colour planes alone"
            ));
        }
        let textures = scene.texture_bytes();
        if textures > 0 {
            let bytes = rendered.stats.bytes as usize + textures;
            rendered.stats.set_bytes(bytes, scene.pixel_count());
            rendered.stats.texture_bytes = textures as u64;
        }
        let transparent = scene.transparent_polygons();
        if transparent > 0 && !self.composites_transparency() {
            rendered.stats.transparent_as_opaque = transparent as u64;
            rendered.stats.notes.push(format!(
                "{} does not composite transparency: {transparent} transparent polygons drawn \
                 opaque",
                self.label()
            ));
        }
        Ok(rendered)
    }

    /// Whether the method composites polygons of opacity below 1 over what lies behind them;
    /// the others draw them opaque, counted in [`RenderStats::transparent_as_opaque`].
    pub fn composites_transparency(&self) -> bool {
        matches!(
            self,
            Method::Priority(_) | Method::Wboit(_) | Method::Reference(_)
        )
    }

    /// [`Method::render`] with bands of `band_rows` pixel rows (at least 1) where the method
    /// works in bands; images and counters do not depend on the band height (what the tests
    /// of band invariance use). The reference has no bands and ignores it.
    pub fn render_banded(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        band_rows: u32,
    ) -> Result<Rendered, RenderError> {
        self.validate(scene)?;
        Ok(match self {
            Method::Point => point::PointSampler.render_banded(scene, band_rows),
            Method::Supersample(o) => o.render_banded(scene, filter, band_rows),
            Method::Scanline(o) => o.render_banded(scene, filter, band_rows),
            Method::Records(o) => o.render_banded(scene, filter, band_rows),
            Method::Priority(o) => o.render_banded(scene, filter, band_rows),
            Method::Wboit(o) => o.render_banded(scene, filter, band_rows),
            Method::Reference(o) => o.render(scene, filter),
        })
    }

    /// Name and parameters.
    pub fn label(&self) -> String {
        self.renderer().label()
    }

    /// Whether the method reads the adjacent-polygon list (records with tagging, priority
    /// with adjacency): a scene prepared once for it
    /// ([`SceneAdjacency`](crate::geometry::adjacency::SceneAdjacency)) saves each render the
    /// list's build.
    pub fn uses_adjacency(&self) -> bool {
        match self {
            Method::Records(o) => o.tagging,
            Method::Priority(o) => o.adjacency,
            _ => false,
        }
    }
}
