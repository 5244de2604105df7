//! `scaling`: how time and memory grow with the scene and the image ("time and bytes
//! per pixel against triangle count … and against resolution, per method, drawn as charts with
//! the measured growth exponent in the legend").
//!
//! Two studies on `mesh-field`-like scenes ([`bench::field_scene`]: the same landscape and
//! floating objects at any number of triangles, the field smooth as `mesh-field` or faceted as
//! `faceted-field`, [`ScalingOptions::surface`]):
//! - **triangles**: a fixed image size, the triangle count varied (default 1k … 1M at
//!   1920 × 1080);
//! - **resolution**: a fixed density of triangles per pixel (default `mesh-field`'s own), the
//!   image size varied (default 256² … 3840 × 2160).
//!
//! Each method renders each scene `repeats` times (median wall time); the render's own stats
//! give the bytes, the tagged pixels and the phase times. The growth exponent `a` of
//! `y ≈ c xᵃ` is fitted by least squares on `(ln x, ln y)` ([`fit_power`]): time against
//! triangles or pixels, total bytes against the same. An exponent near 1 is linear growth, near
//! 0 no growth; the fit's `r²` says how well one power law describes the points.
//!
//! Memory of records follows the tagged pixels, not `W × H × K`: every row carries the bytes a
//! method holds beyond a plain colour + depth z-buffer of the same size
//! ([`plain_zbuffer_bytes`]), per tagged pixel ([`ScalingRow::bytes_above_zbuffer_per_tagged`]).

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use indicatif::ProgressBar;
use serde::{Deserialize, Serialize};

use crate::filter::Filter;
use crate::geometry::{ScreenScene, project, project_prepared};
use crate::raster::point::plain_zbuffer_bytes;
use crate::raster::{Method, check_image_size};
use crate::scene::Scene;
use crate::scene::patterns::bench::{self, FieldSurface};

use super::chart::{Chart, Series};
use super::manifest::{
    Manifest, ROWS, RunControl, RunKind, RunOutcome, host_name, open_run, thread_count,
};
use super::measure::{spread, time_renders};
use super::merge::{MergeReport, join_rows, read_journals, shard_grid, write_merged};
use super::shard::{Shard, UnitKey};
use super::table::{csv, markdown_table, sig3, text_table};
use super::{LabError, create_dir, family, short_spec, write_text};

/// The methods of the default study. Scanline is left out to keep the study near a minute: at
/// 16 sub-scanlines a render takes seconds on the largest meshes (add it with `--methods`).
pub const DEFAULT_SCALING_METHODS: &[&str] =
    &["point", "supersample/grid:4", "records", "priority"];
/// Triangle counts of the default triangles study.
pub const DEFAULT_TRIANGLES: &[u64] = &[1_000, 4_000, 16_000, 64_000, 256_000, 1_000_000];
/// Image size of the default triangles study.
pub const DEFAULT_TRIANGLES_SIZE: (u32, u32) = bench::FIELD_SIZE;
/// Image sizes of the default resolution study.
pub const DEFAULT_SIZES: &[(u32, u32)] = &[
    (256, 256),
    (512, 512),
    (1024, 1024),
    (1920, 1080),
    (3840, 2160),
];
/// Timed renders per measurement in the default study.
pub const DEFAULT_SCALING_REPEATS: usize = 3;
/// The quick preset (a test runs it in seconds): triangle counts …
pub const QUICK_TRIANGLES: &[u64] = &[1_000, 4_000, 16_000];
/// … at this image size …
pub const QUICK_TRIANGLES_SIZE: (u32, u32) = (320, 180);
/// … and these image sizes, one render each.
pub const QUICK_SIZES: &[(u32, u32)] = &[(64, 64), (128, 128), (256, 256)];

/// Triangles of the floating objects of every scaling scene.
pub const OBJECT_TRIANGLES: u64 = (bench::FIELD_OBJECTS * bench::PYRAMID_SIDES) as u64;

/// Triangles per pixel of `mesh-field` (its height field at its own size): the default density
/// of the resolution study.
pub fn default_density() -> f64 {
    bench::FIELD_TRIANGLES / (f64::from(bench::FIELD_SIZE.0) * f64::from(bench::FIELD_SIZE.1))
}

/// The scene of the study: [`bench::mesh_field_with`] at `t = 0` with about `triangles`
/// triangles in all — the floating objects' [`OBJECT_TRIANGLES`] included, the height field
/// the rest (none when fewer are asked).
pub fn scaling_scene(width: u32, height: u32, triangles: f64, surface: FieldSurface) -> Scene {
    let field = (triangles - OBJECT_TRIANGLES as f64).max(0.0);
    bench::field_scene(width, height, field, 0.0, surface)
}

/// The built-in scene a study on `surface` is like.
fn surface_name(surface: FieldSurface) -> &'static str {
    match surface {
        FieldSurface::Smooth => "mesh-field",
        FieldSurface::Faceted => "faceted-field",
    }
}

/// Which of the two studies a row belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Study {
    /// Fixed image size, triangle count varied.
    Triangles,
    /// Fixed triangles per pixel, image size varied.
    Resolution,
}

impl Study {
    /// `triangles` or `resolution`.
    pub fn name(self) -> &'static str {
        match self {
            Study::Triangles => "triangles",
            Study::Resolution => "resolution",
        }
    }

    /// The quantity the study varies, in a row.
    pub fn x(self, row: &ScalingRow) -> f64 {
        match self {
            Study::Triangles => row.triangles as f64,
            Study::Resolution => row.pixels as f64,
        }
    }

    /// The variable's symbol in the legends: `n` triangles, `px` pixels.
    fn symbol(self) -> &'static str {
        match self {
            Study::Triangles => "n",
            Study::Resolution => "px",
        }
    }
}

/// What a scaling study runs.
#[derive(Clone, Debug)]
pub struct ScalingOptions {
    /// Methods, in table order.
    pub methods: Vec<Method>,
    pub filter: Filter,
    /// Triangle counts of the triangles study (none: the study is skipped).
    pub triangles: Vec<u64>,
    /// Image size of the triangles study.
    pub triangles_size: (u32, u32),
    /// Image sizes of the resolution study (none: the study is skipped).
    pub sizes: Vec<(u32, u32)>,
    /// Triangles per pixel of the resolution study.
    pub density: f64,
    /// The height field's shading: smooth (`mesh-field`, the default) or faceted
    /// (`faceted-field`, every edge a crease).
    pub surface: FieldSurface,
    /// Timed renders per measurement (the median is reported).
    pub repeats: usize,
}

impl ScalingOptions {
    /// The default study ([`DEFAULT_TRIANGLES`] at [`DEFAULT_TRIANGLES_SIZE`],
    /// [`DEFAULT_SIZES`] at [`default_density`]) with `methods`.
    pub fn full(methods: Vec<Method>) -> Self {
        Self {
            methods,
            filter: Filter::Box,
            triangles: DEFAULT_TRIANGLES.to_vec(),
            triangles_size: DEFAULT_TRIANGLES_SIZE,
            sizes: DEFAULT_SIZES.to_vec(),
            density: default_density(),
            surface: FieldSurface::Smooth,
            repeats: DEFAULT_SCALING_REPEATS,
        }
    }

    /// The quick preset ([`QUICK_TRIANGLES`] at [`QUICK_TRIANGLES_SIZE`], [`QUICK_SIZES`],
    /// one render each) with `methods`.
    pub fn quick(methods: Vec<Method>) -> Self {
        Self {
            triangles: QUICK_TRIANGLES.to_vec(),
            triangles_size: QUICK_TRIANGLES_SIZE,
            sizes: QUICK_SIZES.to_vec(),
            repeats: 1,
            ..Self::full(methods)
        }
    }

    /// The scenes of both studies, in order: `(study, width, height, triangles asked)`.
    pub fn points(&self) -> Vec<(Study, u32, u32, f64)> {
        let (tw, th) = self.triangles_size;
        let tri = self
            .triangles
            .iter()
            .map(|&n| (Study::Triangles, tw, th, n as f64));
        let res = self.sizes.iter().map(|&(w, h)| {
            let n = self.density * f64::from(w) * f64::from(h);
            (Study::Resolution, w, h, n)
        });
        tri.chain(res).collect()
    }

    /// Render sets the study makes (for a progress bar's length): per scene, the methods.
    pub fn render_count(&self) -> u64 {
        (self.points().len() * self.methods.len()) as u64
    }
}

/// The time of one phase of a render, seconds (`RenderStats::phases`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseTime {
    pub name: String,
    /// Seconds.
    #[serde(with = "super::json_float")]
    pub time: f64,
}

/// One method on one scene of a study.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ScalingRow {
    pub study: Study,
    /// Canonical method spec.
    pub spec: String,
    /// The spec shortened by [`short_spec`].
    pub name: String,
    pub family: String,
    /// The method's own label (`RenderStats::method`).
    pub label: String,
    /// The filter's name.
    pub filter: String,
    pub width: u32,
    pub height: u32,
    pub pixels: u64,
    /// Triangles asked for.
    #[serde(with = "super::json_float")]
    pub triangles_asked: f64,
    /// Triangles of the projected scene.
    pub triangles: u64,
    pub repeats: usize,
    /// Median wall time of a render, seconds (the scene's `prepare` apart).
    #[serde(with = "super::json_float")]
    pub time_median_s: f64,
    /// The scene's `prepare` phase, seconds: its adjacent-polygon list, built once for every
    /// render of the methods that read it (0 for the others).
    #[serde(with = "super::json_float")]
    pub prepare_s: f64,
    #[serde(with = "super::json_float")]
    pub time_min_s: f64,
    #[serde(with = "super::json_float")]
    pub time_max_s: f64,
    /// Median time per pixel, nanoseconds.
    #[serde(with = "super::json_float")]
    pub ns_per_pixel: f64,
    /// Working memory of the render, bytes (measured by the method).
    pub bytes: u64,
    #[serde(with = "super::json_float")]
    pub bytes_per_pixel: f64,
    /// Tagged pixels (records; 0 for methods without tags).
    pub tagged_pixels: u64,
    /// `tagged_pixels / pixels`.
    #[serde(with = "super::json_float")]
    pub tagged_fraction: f64,
    /// Bytes of a plain colour + depth z-buffer of the same size ([`plain_zbuffer_bytes`]).
    pub zbuffer_bytes: u64,
    /// Bytes of the record store alone (`RenderStats::record_bytes`; 0 for other methods).
    pub record_bytes: u64,
    /// `(bytes − zbuffer_bytes) / tagged_pixels`; `None` without tagged pixels.
    #[serde(with = "super::json_float::option")]
    pub bytes_above_zbuffer_per_tagged: Option<f64>,
    pub fragments: u64,
    pub overflows: u64,
    /// Phase times of the last render.
    pub phases: Vec<PhaseTime>,
    /// The machine the method was timed on.
    pub host: String,
    /// Worker threads of the renders.
    pub threads: usize,
}

impl ScalingRow {
    /// The row's measurement key ([`point_name`] as its scene).
    pub fn key(&self) -> UnitKey {
        UnitKey::new(
            &point_name(self.study, self.width, self.height, self.triangles_asked),
            &self.filter,
            &self.spec,
        )
    }
}

/// The name of one scene of a study, the scene of its measurements' keys:
/// `triangles:1920x1080:1000000`.
pub fn point_name(study: Study, width: u32, height: u32, asked: f64) -> String {
    format!("{}:{width}x{height}:{asked}", study.name())
}

/// A power law `y ≈ coefficient · x^exponent` fitted by least squares on `(ln x, ln y)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PowerFit {
    pub exponent: f64,
    pub coefficient: f64,
    /// Coefficient of determination on the log–log points (1 when every `y` is equal).
    pub r2: f64,
    /// Points used (positive and finite `x` and `y`).
    pub points: usize,
}

/// Fits `y ≈ c xᵃ` to the points with positive, finite `x` and `y`; `None` unless two of
/// them have different `x`.
///
/// ```
/// use prefilter::lab::scaling::fit_power;
/// let pts: Vec<(f64, f64)> = [1.0, 2.0, 8.0].iter().map(|&x: &f64| (x, 3.0 * x.powf(1.5))).collect();
/// let fit = fit_power(&pts).unwrap();
/// assert!((fit.exponent - 1.5).abs() < 1e-12 && (fit.coefficient - 3.0).abs() < 1e-12);
/// ```
pub fn fit_power(points: &[(f64, f64)]) -> Option<PowerFit> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite() && *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let n = logs.len() as f64;
    let mx = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    if logs.iter().all(|p| p.1 == logs[0].1) {
        // Constant y: exactly no growth (the mean of equal logarithms may be an ulp off).
        return Some(PowerFit {
            exponent: 0.0,
            coefficient: logs[0].1.exp(),
            r2: 1.0,
            points: logs.len(),
        });
    }
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let a = sxy / sxx;
    let b = my - a * mx;
    let ss_tot: f64 = logs.iter().map(|p| (p.1 - my).powi(2)).sum();
    let ss_res: f64 = logs.iter().map(|p| (p.1 - (a * p.0 + b)).powi(2)).sum();
    Some(PowerFit {
        exponent: a,
        coefficient: b.exp(),
        r2: 1.0 - ss_res / ss_tot,
        points: logs.len(),
    })
}

/// The growth exponents of one method in one study.
#[derive(Clone, Debug, Serialize)]
pub struct ScalingFit {
    pub study: Study,
    pub spec: String,
    pub name: String,
    /// Median time against the study's variable.
    pub time: Option<PowerFit>,
    /// Total bytes against the study's variable.
    pub bytes: Option<PowerFit>,
    /// Tagged pixels against the study's variable (methods that tag).
    pub tagged: Option<PowerFit>,
}

/// Every figure of a scaling study.
#[derive(Clone, Debug, Serialize)]
pub struct ScalingResult {
    pub filter: String,
    pub repeats: usize,
    /// Worker threads of the renders (one value unless the shards differed).
    pub threads: Vec<usize>,
    /// The machines the rows were timed on; times are comparable only on one.
    pub hosts: Vec<String>,
    /// The slice of the study the rows are (1/1 for a whole or merged study).
    pub shard: Shard,
    pub triangles_size: (u32, u32),
    pub density: f64,
    /// `mesh-field` or `faceted-field`: the scene the study's scenes are like.
    pub like: String,
    pub methods: Vec<String>,
    pub rows: Vec<ScalingRow>,
    pub fits: Vec<ScalingFit>,
}

/// What a scaling study measures, as its manifest records it: two shards merge only when
/// their grids are equal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScalingGrid {
    /// Canonical method specs, in table order.
    pub methods: Vec<String>,
    pub filter: String,
    /// The scenes of both studies: `(study, width, height, triangles asked)`.
    pub points: Vec<(Study, u32, u32, f64)>,
    pub triangles_size: (u32, u32),
    pub density: f64,
    /// `mesh-field` or `faceted-field`: the scene the study's scenes are like.
    pub like: String,
    pub repeats: usize,
}

impl ScalingGrid {
    /// The grid of `options`.
    pub fn of(options: &ScalingOptions) -> Self {
        Self {
            methods: options.methods.iter().map(Method::spec).collect(),
            filter: options.filter.name().to_string(),
            points: options.points(),
            triangles_size: options.triangles_size,
            density: options.density,
            like: surface_name(options.surface).to_string(),
            repeats: options.repeats.max(1),
        }
    }

    /// Every measurement, in order: scene, then method.
    pub fn keys(&self) -> Vec<UnitKey> {
        self.points
            .iter()
            .flat_map(|&(study, w, h, asked)| {
                let scene = point_name(study, w, h, asked);
                self.methods
                    .iter()
                    .map(move |spec| UnitKey::new(&scene, &self.filter, spec))
            })
            .collect()
    }
}

/// Runs the whole study in memory, advancing `progress` by one per render set (see
/// [`ScalingOptions::render_count`]).
pub fn run(options: &ScalingOptions, progress: &ProgressBar) -> Result<ScalingResult, LabError> {
    let mut rows = Vec::new();
    measure_pending(options, Shard::WHOLE, &HashSet::new(), progress, &mut |r| {
        rows.push(r);
        Ok(())
    })?;
    ScalingResult::from_rows(&ScalingGrid::of(options), Shard::WHOLE, rows)
}

/// Checks the options of a study.
fn check(options: &ScalingOptions) -> Result<(), LabError> {
    if options.methods.is_empty() {
        return Err(LabError::Invalid("scaling: no methods".into()));
    }
    if !(options.density.is_finite() && options.density > 0.0) {
        return Err(LabError::Invalid(format!(
            "scaling: density {} is not a positive number of triangles per pixel",
            options.density
        )));
    }
    for (_, w, h, _) in options.points() {
        check_image_size(w, h)?;
    }
    Ok(())
}

/// Measures every measurement of `options` in `shard` not in `done`, scene by scene (a scene
/// with nothing pending is not built), handing each row to `sink` as it finishes.
pub fn measure_pending(
    options: &ScalingOptions,
    shard: Shard,
    done: &HashSet<UnitKey>,
    progress: &ProgressBar,
    sink: &mut dyn FnMut(ScalingRow) -> Result<(), LabError>,
) -> Result<(), LabError> {
    check(options)?;
    let filter = options.filter;
    let repeats = options.repeats.max(1);
    let wanted = |study, w, h, asked, m: &Method| {
        let key = UnitKey::new(&point_name(study, w, h, asked), filter.name(), &m.spec());
        shard.owns(&key) && !done.contains(&key)
    };
    let points = options.points();
    if !points
        .iter()
        .any(|&(s, w, h, a)| options.methods.iter().any(|m| wanted(s, w, h, a, m)))
    {
        return Ok(());
    }
    // One small untimed render first, so that no timed one pays for starting the threads.
    time_renders(
        &Method::Point,
        &project(&scaling_scene(32, 32, 64.0, options.surface), 32, 32),
        filter,
        1,
    )?;
    for (study, w, h, asked) in points {
        let methods: Vec<&Method> = options
            .methods
            .iter()
            .filter(|m| wanted(study, w, h, asked, m))
            .collect();
        if methods.is_empty() {
            continue;
        }
        let where_ = format!("{} {w}x{h} {} triangles", study.name(), sig3(asked));
        progress.set_message(format!("{where_}: building"));
        let scene = scaling_scene(w, h, asked, options.surface);
        let adjacency = options.methods.iter().any(Method::uses_adjacency);
        let screen = project_prepared(&scene, w, h, adjacency);
        for m in methods {
            progress.set_message(format!("{where_}: {}", short_spec(&m.spec())));
            sink(row(study, m, &screen, filter, asked, repeats)?)?;
            progress.inc(1);
        }
    }
    Ok(())
}

/// The summary file written last: a folder that has it was written whole.
pub const SUMMARY: &str = "scaling.json";

/// Runs shard `control.shard` of the study into `dir` (DESIGN §11): `manifest.json` first,
/// then each row appended to `rows.jsonl` as it finishes, then the summary files and the
/// fits drawn from all the rows. With `control.resume`, rows already there are kept.
pub fn run_in(
    dir: &Path,
    options: &ScalingOptions,
    control: RunControl,
    progress: &ProgressBar,
) -> Result<RunOutcome<ScalingResult>, LabError> {
    check(options)?;
    let grid = ScalingGrid::of(options);
    let manifest = Manifest::new(RunKind::Scaling, control.shard, &grid)?;
    let (mut journal, mut rows) = open_run::<ScalingRow>(dir, &manifest, control.resume)?;
    let done: HashSet<UnitKey> = rows.iter().map(ScalingRow::key).collect();
    let todo = grid
        .keys()
        .into_iter()
        .filter(|k| control.shard.owns(k) && !done.contains(k))
        .count();
    if todo == 0 && control.resume && dir.join(SUMMARY).exists() {
        return Ok(RunOutcome::NothingToDo { rows: rows.len() });
    }
    progress.set_length(todo as u64);
    let before = rows.len();
    measure_pending(options, control.shard, &done, progress, &mut |r| {
        journal.append(&r)?;
        rows.push(r);
        Ok(())
    })?;
    let measured = rows.len() - before;
    let result = ScalingResult::from_rows(&grid, control.shard, rows)?;
    let written = result.write(dir)?;
    Ok(RunOutcome::Ran {
        measured,
        result: Box::new(result),
        written,
    })
}

/// Joins the shard folders of one study into `out` (see [`super::merge`]); the fits are
/// made from the joined rows.
pub(crate) fn merge(shards: &[(PathBuf, Manifest)], out: &Path) -> Result<MergeReport, LabError> {
    let grid: ScalingGrid = shard_grid(shards)?;
    let rows = join_rows(
        read_journals::<ScalingRow>(shards, ROWS)?,
        &grid.keys(),
        ScalingRow::key,
        "prefilter scaling",
    )?;
    let result = ScalingResult::from_rows(&grid, Shard::WHOLE, rows)?;
    let mut written = write_merged(shards, out, &result.rows)?;
    written.extend(result.write(out)?);
    Ok(MergeReport::new(
        RunKind::Scaling,
        shards.len() as u32,
        result.rows.len(),
        result.rows.iter().map(|r| r.host.as_str()),
        written,
    ))
}

/// One method on one scene: rendered `repeats` times, the stats of the last render.
fn row(
    study: Study,
    method: &Method,
    screen: &ScreenScene,
    filter: Filter,
    asked: f64,
    repeats: usize,
) -> Result<ScalingRow, LabError> {
    let (rendered, times) = time_renders(method, screen, filter, repeats)?;
    let (median, min, max) = spread(&times);
    let s = rendered.stats;
    let pixels = screen.pixel_count() as u64;
    let zbuffer_bytes = plain_zbuffer_bytes(screen.pixel_count()) as u64;
    Ok(ScalingRow {
        study,
        spec: method.spec(),
        name: short_spec(&method.spec()),
        family: family(method),
        label: s.method,
        filter: filter.name().to_string(),
        width: screen.width,
        height: screen.height,
        pixels,
        triangles_asked: asked,
        triangles: screen.polygons.len() as u64,
        repeats: times.len(),
        time_median_s: median,
        prepare_s: match &screen.adjacency {
            Some(a) if method.uses_adjacency() => a.prepare_time.as_secs_f64(),
            _ => 0.0,
        },
        time_min_s: min,
        time_max_s: max,
        ns_per_pixel: median * 1e9 / pixels as f64,
        bytes: s.bytes,
        bytes_per_pixel: s.bytes_per_pixel,
        tagged_pixels: s.tagged_pixels,
        record_bytes: s.record_bytes,
        tagged_fraction: s.tagged_pixels as f64 / pixels as f64,
        zbuffer_bytes,
        bytes_above_zbuffer_per_tagged: (s.tagged_pixels > 0)
            .then(|| (s.bytes as f64 - zbuffer_bytes as f64) / s.tagged_pixels as f64),
        fragments: s.fragments,
        overflows: s.overflows,
        phases: s
            .phases
            .iter()
            .map(|p| PhaseTime {
                name: p.name.to_string(),
                time: p.time.as_secs_f64(),
            })
            .collect(),
        host: host_name().to_string(),
        threads: thread_count(),
    })
}

impl ScalingResult {
    /// The result of the rows of `grid` measured so far, in grid order, with the fits made
    /// from them. Rows not of the grid are an error.
    pub fn from_rows(
        grid: &ScalingGrid,
        shard: Shard,
        rows: Vec<ScalingRow>,
    ) -> Result<Self, LabError> {
        let keys = grid.keys();
        let mut keyed = Vec::with_capacity(rows.len());
        for r in rows {
            let at = keys.iter().position(|k| *k == r.key()).ok_or_else(|| {
                LabError::Invalid(format!("row {} is not of this study's grid", r.key()))
            })?;
            keyed.push((at, r));
        }
        keyed.sort_by_key(|(at, _)| *at);
        let rows: Vec<ScalingRow> = keyed.into_iter().map(|(_, r)| r).collect();
        let fits = fits(&rows, &grid.methods);
        let distinct = |v: Vec<String>| -> Vec<String> {
            v.into_iter()
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect()
        };
        let mut threads: Vec<usize> = rows.iter().map(|r| r.threads).collect();
        threads.sort_unstable();
        threads.dedup();
        Ok(ScalingResult {
            filter: grid.filter.clone(),
            repeats: grid.repeats,
            threads,
            hosts: distinct(rows.iter().map(|r| r.host.clone()).collect()),
            shard,
            triangles_size: grid.triangles_size,
            density: grid.density,
            like: grid.like.clone(),
            methods: grid.methods.clone(),
            rows,
            fits,
        })
    }
}

/// The fits of every method (in `methods` order) in every study that has rows.
fn fits(rows: &[ScalingRow], methods: &[String]) -> Vec<ScalingFit> {
    let mut out = Vec::new();
    for study in [Study::Triangles, Study::Resolution] {
        for spec in methods {
            let of: Vec<&ScalingRow> = rows
                .iter()
                .filter(|r| r.study == study && &r.spec == spec)
                .collect();
            if of.is_empty() {
                continue;
            }
            let fit = |f: fn(&ScalingRow) -> f64| {
                fit_power(&of.iter().map(|r| (study.x(r), f(r))).collect::<Vec<_>>())
            };
            out.push(ScalingFit {
                study,
                spec: spec.clone(),
                name: short_spec(spec),
                time: fit(|r| r.time_median_s),
                bytes: fit(|r| r.bytes as f64),
                tagged: fit(|r| r.tagged_pixels as f64),
            });
        }
    }
    out
}

/// An exponent with two decimals (`–` for none; never `-0.00`).
pub fn exponent_text(fit: Option<&PowerFit>) -> String {
    match fit {
        Some(f) if f.exponent.abs() < 0.005 => "0.00".into(),
        Some(f) => format!("{:.2}", f.exponent),
        None => "–".into(),
    }
}

/// An exponent and, unless the points were constant, its fit's `r²`: `0.51 (r² 0.92)`.
fn exponent_with_r2(fit: Option<&PowerFit>) -> String {
    match fit {
        Some(f) if f.r2 < 1.0 => format!("{} (r² {:.2})", exponent_text(fit), f.r2),
        _ => exponent_text(fit),
    }
}

/// The CSV columns of [`ScalingResult::csv`], in order.
pub const SCALING_CSV_COLUMNS: &[&str] = &[
    "study",
    "spec",
    "name",
    "family",
    "label",
    "width",
    "height",
    "pixels",
    "triangles_asked",
    "triangles",
    "repeats",
    "time_median_s",
    "time_min_s",
    "time_max_s",
    "ns_per_pixel",
    "bytes",
    "bytes_per_pixel",
    "tagged_pixels",
    "tagged_fraction",
    "record_bytes",
    "zbuffer_bytes",
    "bytes_above_zbuffer_per_tagged",
    "fragments",
    "overflows",
    "phases_s",
];

/// The two charts of one study: (file stem, y label, value of a row, fit of a method).
type ChartKind = (
    &'static str,
    &'static str,
    fn(&ScalingRow) -> f64,
    fn(&ScalingFit) -> Option<&PowerFit>,
    &'static str,
);

const CHART_KINDS: [ChartKind; 2] = [
    (
        "time",
        "median wall time per render, s (log)",
        |r| r.time_median_s,
        |f| f.time.as_ref(),
        "t",
    ),
    (
        "bytes-per-pixel",
        "working memory, bytes per pixel (log; legend: total bytes B)",
        |r| r.bytes_per_pixel,
        |f| f.bytes.as_ref(),
        "B",
    ),
];

impl ScalingResult {
    fn rows_of(&self, study: Study) -> impl Iterator<Item = &ScalingRow> {
        self.rows.iter().filter(move |r| r.study == study)
    }

    fn fit_of(&self, study: Study, spec: &str) -> Option<&ScalingFit> {
        self.fits
            .iter()
            .find(|f| f.study == study && f.spec == spec)
    }

    /// Every row as CSV with [`SCALING_CSV_COLUMNS`].
    pub fn csv(&self) -> String {
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| {
                let phases: Vec<String> = r
                    .phases
                    .iter()
                    .map(|p| format!("{}={}", p.name, p.time))
                    .collect();
                vec![
                    r.study.name().to_string(),
                    r.spec.clone(),
                    r.name.clone(),
                    r.family.clone(),
                    r.label.clone(),
                    r.width.to_string(),
                    r.height.to_string(),
                    r.pixels.to_string(),
                    r.triangles_asked.to_string(),
                    r.triangles.to_string(),
                    r.repeats.to_string(),
                    r.time_median_s.to_string(),
                    r.time_min_s.to_string(),
                    r.time_max_s.to_string(),
                    r.ns_per_pixel.to_string(),
                    r.bytes.to_string(),
                    r.bytes_per_pixel.to_string(),
                    r.tagged_pixels.to_string(),
                    r.tagged_fraction.to_string(),
                    r.record_bytes.to_string(),
                    r.zbuffer_bytes.to_string(),
                    opt(r.bytes_above_zbuffer_per_tagged),
                    r.fragments.to_string(),
                    r.overflows.to_string(),
                    phases.join(" "),
                ]
            })
            .collect();
        csv(SCALING_CSV_COLUMNS, &rows)
    }

    /// The rows of one study as table cells.
    fn study_cells(&self, study: Study) -> (Vec<&'static str>, Vec<Vec<String>>) {
        let header = vec![
            "method",
            "size",
            "triangles",
            "time ms",
            "ns/px",
            "B/px",
            "tagged px",
            "tagged %",
            "B above z-buffer / tagged px",
        ];
        let rows = self
            .rows_of(study)
            .map(|r| {
                vec![
                    r.name.clone(),
                    format!("{}x{}", r.width, r.height),
                    r.triangles.to_string(),
                    sig3(r.time_median_s * 1e3),
                    sig3(r.ns_per_pixel),
                    sig3(r.bytes_per_pixel),
                    r.tagged_pixels.to_string(),
                    sig3(100.0 * r.tagged_fraction),
                    r.bytes_above_zbuffer_per_tagged.map_or("–".into(), sig3),
                ]
            })
            .collect();
        (header, rows)
    }

    /// The exponents as table cells: one row per method, time and bytes against triangles
    /// and against pixels, and the tagged pixels' growth with triangles.
    fn exponent_cells(&self) -> (Vec<&'static str>, Vec<Vec<String>>) {
        let header = vec![
            "method",
            "time vs triangles",
            "bytes vs triangles",
            "tagged px vs triangles",
            "time vs pixels",
            "bytes vs pixels",
        ];
        let rows = self
            .methods
            .iter()
            .map(|spec| {
                let t = self.fit_of(Study::Triangles, spec);
                let p = self.fit_of(Study::Resolution, spec);
                vec![
                    format!("`{}`", short_spec(spec)),
                    exponent_with_r2(t.and_then(|f| f.time.as_ref())),
                    exponent_with_r2(t.and_then(|f| f.bytes.as_ref())),
                    exponent_with_r2(t.and_then(|f| f.tagged.as_ref())),
                    exponent_with_r2(p.and_then(|f| f.time.as_ref())),
                    exponent_with_r2(p.and_then(|f| f.bytes.as_ref())),
                ]
            })
            .collect();
        (header, rows)
    }

    /// One line on what was measured.
    fn settings(&self) -> String {
        let (tw, th) = self.triangles_size;
        let mut studies = Vec::new();
        if self.rows_of(Study::Triangles).next().is_some() {
            studies.push(format!("triangles study at {tw}x{th}"));
        }
        if self.rows_of(Study::Resolution).next().is_some() {
            studies.push(format!(
                "resolution study at {} triangles per pixel",
                sig3(self.density)
            ));
        }
        let mut out = format!(
            "{}-like scenes, filter {}, median of {} render(s), {}; {}",
            self.like,
            self.filter,
            self.repeats,
            self.threads_text(),
            studies.join(", ")
        );
        if !self.shard.is_whole() {
            out.push_str(&format!(
                "; shard {} of the study (join the shards with `prefilter merge`)",
                self.shard
            ));
        }
        if self.hosts.len() > 1 {
            out.push_str(&format!(
                "; timed on {} hosts ({}): times compare only within one",
                self.hosts.len(),
                self.hosts.join(", ")
            ));
        }
        out
    }

    /// `2 thread(s)`, or the counts of the shards when they differ.
    fn threads_text(&self) -> String {
        let t: Vec<String> = self.threads.iter().map(usize::to_string).collect();
        format!("{} thread(s)", t.join(" or "))
    }

    /// The markdown table of growth exponents (the README's).
    pub fn exponents_markdown(&self) -> String {
        let (header, rows) = self.exponent_cells();
        markdown_table(&header, &rows)
    }

    /// The text `scaling` prints: both studies' rows, then the exponents as markdown.
    pub fn table(&self) -> String {
        let mut out = format!("{}\n", self.settings());
        for study in [Study::Triangles, Study::Resolution] {
            let (header, rows) = self.study_cells(study);
            if rows.is_empty() {
                continue;
            }
            out.push_str(&format!("\n{} study\n", study.name()));
            out.push_str(&text_table(&header, &rows));
        }
        out.push_str(
            "\ngrowth exponents a of y ≈ c·xᵃ (least squares on log–log; x = triangles or \
             pixels, y = median time, total bytes or tagged pixels; r² of the fit unless y is \
             constant):\n\n",
        );
        out.push_str(&self.exponents_markdown());
        out
    }

    /// `scaling.md`: the settings, the exponents and both studies' rows, markdown.
    pub fn report(&self) -> String {
        let mut s = format!(
            "# Scaling study\n\n{}.\n\nGrowth exponents `a` of `y ≈ c·xᵃ`, least squares on \
             log–log (x: triangles at a fixed size, or pixels at a fixed density; y: median \
             time, total bytes, tagged pixels; r² of the fit unless y is constant):\n\n",
            self.settings()
        );
        s.push_str(&self.exponents_markdown());
        for study in [Study::Triangles, Study::Resolution] {
            let (header, rows) = self.study_cells(study);
            if rows.is_empty() {
                continue;
            }
            s.push_str(&format!("\n## {} study\n\n", study.name()));
            s.push_str(&markdown_table(&header, &rows));
        }
        s.push_str(
            "\nCharts: `charts/time-vs-triangles`, `charts/bytes-per-pixel-vs-triangles`, \
             `charts/time-vs-pixels`, `charts/bytes-per-pixel-vs-pixels` (`.png`, `.svg`).\n",
        );
        s
    }

    /// The charts of one study: time and bytes per pixel against its variable, log–log, one
    /// series per method with its exponent in the legend.
    fn charts(&self, study: Study) -> Vec<(String, Chart)> {
        let (x_label, x_stem) = match study {
            Study::Triangles => {
                let (w, h) = self.triangles_size;
                (format!("triangles at {w}x{h} (log)"), "triangles")
            }
            Study::Resolution => (
                format!(
                    "pixels, at {} triangles per pixel (log)",
                    sig3(self.density)
                ),
                "pixels",
            ),
        };
        if self.rows_of(study).next().is_none() {
            return Vec::new();
        }
        CHART_KINDS
            .iter()
            .map(|&(stem, y_label, value, fit_of, symbol)| {
                let series = self
                    .methods
                    .iter()
                    .map(|spec| {
                        let e = exponent_text(self.fit_of(study, spec).and_then(fit_of));
                        Series {
                            family: super::spec_family(spec),
                            name: format!(
                                "{} ({symbol} ∝ {}^{e})",
                                short_spec(spec),
                                study.symbol()
                            ),
                            points: self
                                .rows_of(study)
                                .filter(|r| &r.spec == spec)
                                .map(|r| (study.x(r), value(r)))
                                .collect(),
                            line: true,
                            ..Series::default()
                        }
                    })
                    .collect();
                let per_host = stem == "time" && self.hosts.len() > 1;
                let chart = Chart {
                    title: format!(
                        "{} vs {x_stem}: {}-like, {}, {}",
                        stem.replace('-', " "),
                        self.like,
                        self.filter,
                        self.threads_text()
                    ),
                    x_label: x_label.clone(),
                    y_label: if per_host {
                        format!("{y_label}{}", super::sweep::PER_SHARD_HOST)
                    } else {
                        y_label.to_string()
                    },
                    x_log: true,
                    y_log: true,
                    series,
                    front: Vec::new(),
                };
                (format!("{stem}-vs-{x_stem}"), chart)
            })
            .collect()
    }

    /// Writes `scaling.csv`, `scaling.md`, the charts under `charts/` and last
    /// `scaling.json` into `dir`; returns the paths written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, LabError> {
        create_dir(dir)?;
        let mut written = Vec::new();
        for (name, text) in [("scaling.csv", self.csv()), ("scaling.md", self.report())] {
            let path = dir.join(name);
            write_text(&path, &text)?;
            written.push(path);
        }
        let charts = dir.join("charts");
        create_dir(&charts)?;
        for study in [Study::Triangles, Study::Resolution] {
            for (stem, chart) in self.charts(study) {
                written.extend(chart.write(&charts.join(stem))?);
            }
        }
        // Last: a folder with its summary JSON was written whole.
        let json = dir.join(SUMMARY);
        write_text(&json, &serde_json::to_string_pretty(self)?)?;
        written.push(json);
        Ok(written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_need_two_distinct_positive_points() {
        assert!(fit_power(&[]).is_none());
        assert!(fit_power(&[(2.0, 3.0), (2.0, 5.0)]).is_none());
        assert!(fit_power(&[(1.0, 1.0), (0.0, 5.0), (-1.0, 2.0)]).is_none());
        let flat = fit_power(&[(1.0, 7.0), (10.0, 7.0), (0.0, 9.0)]).unwrap();
        assert_eq!((flat.exponent, flat.r2, flat.points), (0.0, 1.0, 2));
        // Equal values whose logarithms need not average exactly.
        let y = 20.0 * 2_073_600.0;
        let flat = fit_power(&[(1e3, y), (4e3, y), (1.6e4, y), (1e6, y), (3e5, y), (7.0, y)]);
        assert_eq!(flat.map(|f| (f.exponent, f.r2)), Some((0.0, 1.0)));
        assert_eq!(exponent_text(flat.as_ref()), "0.00");
        assert_eq!(exponent_with_r2(flat.as_ref()), "0.00");
        assert_eq!(exponent_text(None), "–");
        let line = fit_power(&[(1.0, 1.0), (2.0, 2.2), (4.0, 3.9)]);
        assert!(exponent_with_r2(line.as_ref()).contains("(r² 0.99)"));
    }

    #[test]
    fn quick_points_cover_both_studies() {
        let o = ScalingOptions::quick(vec![Method::Point]);
        let p = o.points();
        assert_eq!(p.len(), QUICK_TRIANGLES.len() + QUICK_SIZES.len());
        assert_eq!(p[0], (Study::Triangles, 320, 180, 1000.0));
        assert_eq!(p.last().unwrap().0, Study::Resolution);
        assert_eq!(o.render_count(), p.len() as u64);
        let o = ScalingOptions::quick(vec![Method::Point, Method::Priority(Default::default())]);
        assert_eq!(o.render_count(), 2 * p.len() as u64);
    }
}
