//! `animate`: a scene rendered at `t = 0, step, 2·step, …` by each method and the reference,
//! written as one animated GIF per method (method on the left, reference on the right), with
//! the temporal figures of [`crate::metrics::temporal`] per method — per-frame error, flicker,
//! crawl, temporal error — as CSV, JSON and a chart of each over time. This is where Crow's
//! moving-image artefacts show: the slender triangle "breaking up" and small objects
//! "scintillating" (p. 800: "such an object ... will flash on and off" as it moves).
//!
//! - **Flicker** is measured over the whole image. In `slender-triangle` the object only
//!   moves and turns, so the true total intensity is constant and any flicker is the
//!   method's; in `small-objects` nearly so (objects at different depths sometimes overlap,
//!   and a few near the border leave the image). Where area truly enters, leaves or is hidden
//!   (`picket-fence`, `horizontal-edge`, overlaps) the reference's own flicker is the true
//!   change, so each track also has **flicker against the reference**,
//!   `|ΔE_method − ΔE_reference|`, which is zero for a correct method in every scene.
//! - **Crawl** is measured where the scene is one axis-aligned bright rectangle reaching past
//!   the bottom of the image (`horizontal-edge`): the apparent top edge from column sums over
//!   the columns whose footprint lies inside the rectangle, minus the true top (the polygon's
//!   smallest y). Elsewhere it is not defined (`NaN` in the CSV, absent in the JSON).

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, DynamicImage, Frame};
use indicatif::ProgressBar;
use serde::{Deserialize, Serialize};

use crate::filter::Filter;
use crate::geometry::{SceneAdjacency, ScreenScene, project};
use crate::imaging::LinearImage;
use crate::imaging::encode::{TransferCurve, read_image, to_rgb8, write_image};
use crate::imaging::font::{draw_text, text_height};
use crate::metrics::luminance;
use crate::metrics::temporal::{self, TemporalError};
use crate::raster::Method;
use crate::scene::gltf::LoadOptions;
use crate::scene::source::SceneSource;

use super::chart::{Chart, Series};
use super::manifest::{
    Manifest, ROWS, RunControl, RunKind, RunOutcome, host_name, open_run, thread_count,
};
use super::merge::{MergeReport, ShardDir, join_rows, read_journals, shard_grid, write_merged};
use super::shard::{Shard, UnitKey};
use super::sweep::image_hash;
use super::table::csv;
use super::{LabError, create_dir, file_stem, reference_method, write_text};
use crate::output::AtomicFile;

/// What `animate` runs.
#[derive(Clone, Debug)]
pub struct AnimateOptions {
    pub methods: Vec<Method>,
    pub filter: Filter,
    /// Frames, at least 2.
    pub frames: usize,
    /// Animation time between frames.
    pub step: f64,
    /// Image size; the scene's own when `None`.
    pub size: Option<(u32, u32)>,
    pub reference_samples: u32,
}

/// Where crawl is measured: the columns summed, the two luminances, and the true edge row of
/// each frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrawlSpec {
    pub columns: std::ops::Range<u32>,
    pub background: f64,
    pub foreground: f64,
}

/// The crawl set-up of `screen`, if it is one axis-aligned rectangle reaching past the bottom
/// of the image with some columns whose `filter` footprint lies inside it.
pub fn crawl_spec(screen: &ScreenScene, filter: Filter) -> Option<CrawlSpec> {
    let [poly] = screen.polygons.as_slice() else {
        return None;
    };
    let (lo, hi) = poly.bounds();
    let axis_aligned = poly.vertices.len() == 4
        && poly
            .points()
            .all(|p| (p.x == lo.x || p.x == hi.x) && (p.y == lo.y || p.y == hi.y));
    let r = filter.radius();
    if !axis_aligned || hi.y < f64::from(screen.height) + r {
        return None;
    }
    // Pixel x's footprint [x + ½ − r, x + ½ + r] inside [lo.x, hi.x].
    let first = (lo.x + r - 0.5).ceil().max(0.0);
    let last = (hi.x - r - 0.5).floor().min(f64::from(screen.width) - 1.0);
    if last < first {
        return None;
    }
    let c = poly.color.at((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0);
    let (background, foreground) = (luminance(screen.background), luminance(c));
    (background != foreground).then_some(CrawlSpec {
        columns: first as u32..last as u32 + 1,
        background,
        foreground,
    })
}

/// Summary of one method's temporal figures.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct TemporalSummary {
    pub mean_error: f64,
    pub max_flicker: f64,
    pub mean_flicker: f64,
    pub max_flicker_vs_reference: f64,
    /// Largest |crawl|, px (when crawl is defined).
    pub max_abs_crawl: Option<f64>,
    pub mean_temporal_error: f64,
    pub max_temporal_error: f64,
}

/// One method's temporal figures over the animation.
#[derive(Clone, Debug, Serialize)]
pub struct Track {
    pub spec: String,
    pub label: String,
    /// RMSE against the reference, per frame.
    pub per_frame_error: Vec<f64>,
    /// `|E(t) − E(t−1)|` for frames 1…, whole image.
    pub flicker: Vec<f64>,
    /// `|ΔE_method(t) − ΔE_reference(t)|` for frames 1….
    pub flicker_vs_reference: Vec<f64>,
    /// Apparent minus true edge row, per frame, px.
    pub crawl: Option<Vec<f64>>,
    /// Frame-to-frame difference minus the reference's, RMSE, for frames 1….
    pub temporal_error: Vec<f64>,
    pub summary: TemporalSummary,
}

/// An animation: the frames' times, the reference's track first, then the methods'.
#[derive(Clone, Debug, Serialize)]
pub struct Animation {
    pub scene: String,
    pub width: u32,
    pub height: u32,
    pub filter: String,
    pub times: Vec<f64>,
    /// The slice of the animation's frames rendered into the folder (1/1 when whole).
    pub shard: Shard,
    /// The tracks whose frames, and the reference's, were all there: the reference's first.
    pub tracks: Vec<Track>,
    /// Frames per track, same order.
    #[serde(skip)]
    pub frames: Vec<Vec<LinearImage>>,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// The temporal figures of `frames` against `reference` frames; `truth` is the true edge row
/// per frame where crawl is defined.
pub fn track(
    spec: String,
    label: String,
    frames: &[LinearImage],
    reference: &[LinearImage],
    crawl: Option<(&CrawlSpec, &[f64])>,
) -> Result<Track, TemporalError> {
    let per_frame_error = temporal::per_frame_error(frames, reference)?;
    let flicker = temporal::flicker(frames, None)?;
    let totals = |f: &[LinearImage]| {
        f.iter()
            .map(|i| temporal::total_intensity(i, None))
            .collect::<Result<Vec<f64>, _>>()
    };
    let (mine, theirs) = (totals(frames)?, totals(reference)?);
    let flicker_vs_reference: Vec<f64> = (1..mine.len().min(theirs.len()))
        .map(|t| ((mine[t] - mine[t - 1]) - (theirs[t] - theirs[t - 1])).abs())
        .collect();
    let temporal_error = temporal::temporal_error(frames, reference)?;
    let crawl = crawl.and_then(|(c, truth)| {
        temporal::crawl(frames, c.columns.clone(), c.background, c.foreground, truth)
    });
    let summary = TemporalSummary {
        mean_error: mean(&per_frame_error),
        max_flicker: max(&flicker),
        mean_flicker: mean(&flicker),
        max_flicker_vs_reference: max(&flicker_vs_reference),
        max_abs_crawl: crawl
            .as_ref()
            .map(|c| c.iter().map(|v| v.abs()).fold(0.0, f64::max)),
        mean_temporal_error: mean(&temporal_error),
        max_temporal_error: max(&temporal_error),
    };
    Ok(Track {
        spec,
        label,
        per_frame_error,
        flicker,
        flicker_vs_reference,
        crawl,
        temporal_error,
        summary,
    })
}

/// Where crawl is measured in an animation and the true edge row of every frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Crawl {
    pub spec: CrawlSpec,
    /// The polygon's smallest y, per frame.
    pub truth: Vec<f64>,
}

/// The crawl set-up of an animation's frames ([`crawl_spec`] of the first).
pub fn crawl_of(screens: &[ScreenScene], filter: Filter) -> Option<Crawl> {
    let spec = crawl_spec(screens.first()?, filter)?;
    let truth = screens
        .iter()
        .map(|s| s.polygons.first().map_or(f64::NAN, |p| p.bounds().0.y))
        .collect();
    Some(Crawl { spec, truth })
}

/// The tracks of `renders` — `(spec, label, frames)`, the reference's first — against the
/// reference's frames.
fn tracks_of(
    renders: &[(String, String, Vec<LinearImage>)],
    crawl: Option<&Crawl>,
) -> Result<Vec<Track>, LabError> {
    let Some((_, _, reference)) = renders.first() else {
        return Ok(Vec::new());
    };
    renders
        .iter()
        .map(|(spec, label, frames)| {
            track(
                spec.clone(),
                label.clone(),
                frames,
                reference,
                crawl.map(|c| (&c.spec, c.truth.as_slice())),
            )
            .map_err(|e| LabError::Invalid(e.to_string()))
        })
        .collect()
}

/// Renders `screens` (one per frame, at `times`) with the reference and every method, and
/// computes each method's track.
pub fn animate_screens(
    scene: &str,
    screens: &[ScreenScene],
    times: &[f64],
    options: &AnimateOptions,
) -> Result<Animation, LabError> {
    let Some(first) = screens.first() else {
        return Err(LabError::Invalid(
            "an animation needs at least one frame".into(),
        ));
    };
    let filter = options.filter;
    let reference = reference_method(options.reference_samples);
    let mut renders = Vec::new();
    for m in std::iter::once(&reference).chain(&options.methods) {
        let mut label = String::new();
        let frames: Vec<LinearImage> = screens
            .iter()
            .map(|s| {
                let r = m.render(s, filter)?;
                label = r.stats.method;
                Ok(r.image)
            })
            .collect::<Result<_, LabError>>()?;
        renders.push((m.spec(), label, frames));
    }
    let tracks = tracks_of(&renders, crawl_of(screens, filter).as_ref())?;
    Ok(Animation {
        scene: scene.to_string(),
        width: first.width,
        height: first.height,
        filter: filter.name().to_string(),
        times: times.to_vec(),
        shard: Shard::WHOLE,
        tracks,
        frames: renders.into_iter().map(|(_, _, f)| f).collect(),
    })
}

/// The frames' times of `options`.
fn frame_times(options: &AnimateOptions) -> Vec<f64> {
    (0..options.frames.max(2))
        .map(|k| k as f64 * options.step)
        .collect()
}

/// Loads `source` at each of `times` and projects it. The scene's adjacent-polygon list is
/// prepared once, from the first frame, and reused by every frame whose meshes it fits
/// ([`SceneAdjacency::fits`]); a frame with other meshes prepares its own.
fn load_screens(
    source: &SceneSource,
    options: &AnimateOptions,
    times: &[f64],
) -> Result<Vec<ScreenScene>, LabError> {
    let adjacency = options.methods.iter().any(Method::uses_adjacency);
    let mut prepared: Option<Arc<SceneAdjacency>> = None;
    let mut screens = Vec::with_capacity(times.len());
    for &t in times {
        let scene = source.load(options.size, t, &LoadOptions::DEFAULT)?;
        crate::raster::check_image_size(scene.width, scene.height)?;
        let screen = project(&scene, scene.width, scene.height);
        screens.push(if adjacency {
            let reused = prepared.as_ref().filter(|p| p.fits(&scene)).cloned();
            let list = reused.unwrap_or_else(|| Arc::new(SceneAdjacency::build(&scene)));
            prepared = Some(list.clone());
            screen.with_adjacency(list)
        } else {
            screen
        });
    }
    Ok(screens)
}

/// Loads `source` at each frame's time and animates it in memory.
pub fn animate(source: &SceneSource, options: &AnimateOptions) -> Result<Animation, LabError> {
    let times = frame_times(options);
    let screens = load_screens(source, options, &times)?;
    animate_screens(&source.name(), &screens, &times, options)
}

/// What an animation measures, as its manifest records it: two shards merge only when their
/// grids are equal (the crawl set-up and true edges included, computed by each shard).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnimateGrid {
    pub scene: String,
    pub filter: String,
    /// The reference's spec (its frames are measurements like the methods').
    pub reference: String,
    /// Canonical method specs, in order.
    pub methods: Vec<String>,
    /// Frame times.
    pub times: Vec<f64>,
    pub width: u32,
    pub height: u32,
    pub crawl: Option<Crawl>,
}

impl AnimateGrid {
    /// The reference's spec, then the methods'.
    pub fn specs(&self) -> impl Iterator<Item = &String> {
        std::iter::once(&self.reference).chain(&self.methods)
    }

    /// Every frame of every spec, in order: spec (the reference first), then frame.
    pub fn keys(&self) -> Vec<UnitKey> {
        self.specs()
            .flat_map(|spec| {
                (0..self.times.len())
                    .map(move |k| UnitKey::new(&self.scene, &self.filter, spec).at_frame(k))
            })
            .collect()
    }
}

/// One rendered frame of one method, as `rows.jsonl` keeps it; the image is in `frames/`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameRow {
    pub scene: String,
    pub filter: String,
    pub spec: String,
    pub frame: usize,
    #[serde(with = "super::json_float")]
    pub t: f64,
    /// The method's own label (`RenderStats::method`).
    pub label: String,
    /// Wall time of the render, seconds.
    #[serde(with = "super::json_float")]
    pub time_s: f64,
    /// The frame's file, relative to the folder (linear `f32` EXR).
    pub image: String,
    /// FNV-1a of the image's bits ([`image_hash`]), checked when it is read back.
    pub image_hash: String,
    pub host: String,
    pub threads: usize,
}

impl FrameRow {
    pub fn key(&self) -> UnitKey {
        UnitKey::new(&self.scene, &self.filter, &self.spec).at_frame(self.frame)
    }
}

/// The file of frame `k` of `spec`, relative to the output folder.
fn frame_file(spec: &str, k: usize) -> String {
    format!("frames/{}/{k:04}.exr", file_stem(spec))
}

/// The summary file written last: a folder that has it was written whole.
pub const SUMMARY: &str = "temporal.json";

/// Renders shard `control.shard` of the animation into `dir` (DESIGN §11): `manifest.json`
/// first, then each frame of each method as it finishes, its image under `frames/` and its
/// row appended to `rows.jsonl`, then the tracks, GIFs and charts of every method whose
/// frames and the reference's are all in the folder. With `control.resume`, frames already
/// there are kept.
pub fn animate_in(
    dir: &Path,
    source: &SceneSource,
    options: &AnimateOptions,
    control: RunControl,
    progress: &ProgressBar,
) -> Result<RunOutcome<Animation>, LabError> {
    let times = frame_times(options);
    let screens = load_screens(source, options, &times)?;
    let first = &screens[0];
    let reference = reference_method(options.reference_samples);
    let grid = AnimateGrid {
        scene: source.name(),
        filter: options.filter.name().to_string(),
        reference: reference.spec(),
        methods: options.methods.iter().map(Method::spec).collect(),
        times: times.clone(),
        width: first.width,
        height: first.height,
        crawl: crawl_of(&screens, options.filter),
    };
    let manifest = Manifest::new(RunKind::Animate, control.shard, &grid)?;
    let (mut journal, mut rows) = open_run::<FrameRow>(dir, &manifest, control.resume)?;
    let done: HashSet<UnitKey> = rows.iter().map(FrameRow::key).collect();
    let todo: Vec<UnitKey> = grid
        .keys()
        .into_iter()
        .filter(|k| control.shard.owns(k) && !done.contains(k))
        .collect();
    if todo.is_empty() && control.resume && dir.join(SUMMARY).exists() {
        return Ok(RunOutcome::NothingToDo { rows: rows.len() });
    }
    progress.set_length(todo.len() as u64);
    let methods: Vec<&Method> = std::iter::once(&reference)
        .chain(&options.methods)
        .collect();
    for key in &todo {
        let (Some(m), Some(k)) = (methods.iter().find(|m| m.spec() == key.spec), key.frame) else {
            continue;
        };
        progress.set_message(format!("{} frame {k}", super::short_spec(&key.spec)));
        let start = Instant::now();
        let r = m.render(&screens[k], options.filter)?;
        let time_s = start.elapsed().as_secs_f64();
        let image = frame_file(&key.spec, k);
        let path = dir.join(&image);
        create_dir(path.parent().unwrap_or(dir))?;
        write_image(&r.image, &path)?;
        let row = FrameRow {
            scene: grid.scene.clone(),
            filter: grid.filter.clone(),
            spec: key.spec.clone(),
            frame: k,
            t: times[k],
            label: r.stats.method.clone(),
            time_s,
            image,
            image_hash: image_hash(&r.image),
            host: host_name().to_string(),
            threads: thread_count(),
        };
        journal.append(&row)?;
        rows.push(row);
        progress.inc(1);
    }
    let animation = Animation::from_rows(&grid, control.shard, &rows, dir)?;
    let written = animation.write(dir)?;
    Ok(RunOutcome::Ran {
        measured: todo.len(),
        result: Box::new(animation),
        written,
    })
}

/// Joins the shard folders of one animation into `out` (see [`super::merge`]): the frames
/// are copied, and the tracks, GIFs and charts drawn from all of them.
pub(crate) fn merge(shards: &[(PathBuf, Manifest)], out: &Path) -> Result<MergeReport, LabError> {
    let grid: AnimateGrid = shard_grid(shards)?;
    let journals: Vec<ShardDir<FrameRow>> = read_journals(shards, ROWS)?;
    let dirs: Vec<(UnitKey, PathBuf)> = journals
        .iter()
        .flat_map(|s| s.rows.iter().map(|r| (r.key(), s.dir.clone())))
        .collect();
    let rows = join_rows(journals, &grid.keys(), FrameRow::key, "prefilter animate")?;
    let mut written = write_merged(shards, out, &rows)?;
    for row in &rows {
        let from = dirs
            .iter()
            .find(|(k, _)| *k == row.key())
            .map(|(_, d)| d.join(&row.image))
            .expect("every row came from a shard folder");
        let to = out.join(&row.image);
        create_dir(to.parent().unwrap_or(out))?;
        std::fs::copy(&from, &to).map_err(LabError::io(&from))?;
    }
    let animation = Animation::from_rows(&grid, Shard::WHOLE, &rows, out)?;
    written.extend(animation.write(out)?);
    Ok(MergeReport::new(
        RunKind::Animate,
        shards.len() as u32,
        rows.len(),
        rows.iter().map(|r| r.host.as_str()),
        written,
    ))
}

/// Reads one figure of a track (for the charts).
type Figure = fn(&Track) -> Option<Vec<f64>>;

/// Gap between the two halves of a GIF frame and above the labels, pixels.
const GIF_GAP: u32 = 4;

/// One GIF frame: `left` and `right` zoomed by `zoom`, side by side under their labels.
fn side_by_side(
    left: &LinearImage,
    right: &LinearImage,
    labels: [&str; 2],
    zoom: u32,
) -> LinearImage {
    let l = left.zoom_nearest(zoom).unwrap_or_else(|| left.clone());
    let r = right.zoom_nearest(zoom).unwrap_or_else(|| right.clone());
    let top = text_height(1) + 2 * GIF_GAP;
    let mut out = LinearImage::filled(
        l.width + r.width + 3 * GIF_GAP,
        l.height.max(r.height) + top + GIF_GAP,
        glam::Vec3::splat(0.02),
    );
    out.blit(&l, GIF_GAP, top);
    out.blit(&r, 2 * GIF_GAP + l.width, top);
    draw_text(
        &mut out,
        GIF_GAP as i64,
        GIF_GAP as i64,
        labels[0],
        1,
        glam::Vec3::ONE,
    );
    draw_text(
        &mut out,
        (2 * GIF_GAP + l.width) as i64,
        GIF_GAP as i64,
        labels[1],
        1,
        glam::Vec3::ONE,
    );
    out
}

/// Writes an animated GIF (looping, 100 ms a frame) of `frames` through the sRGB curve.
pub fn write_gif(frames: &[LinearImage], path: &Path) -> Result<(), LabError> {
    let gif_err = |reason: String| LabError::Gif {
        path: path.to_path_buf(),
        reason,
    };
    let mut file = AtomicFile::create(path).map_err(LabError::io(path))?;
    let mut encoder = GifEncoder::new_with_speed(&mut file, 10);
    encoder
        .set_repeat(Repeat::Infinite)
        .map_err(|e| gif_err(e.to_string()))?;
    for f in frames {
        let rgb =
            to_rgb8(f, TransferCurve::Srgb).ok_or_else(|| gif_err("malformed frame".into()))?;
        let rgba = DynamicImage::ImageRgb8(rgb).to_rgba8();
        encoder
            .encode_frame(Frame::from_parts(
                rgba,
                0,
                0,
                Delay::from_numer_denom_ms(100, 1),
            ))
            .map_err(|e| gif_err(e.to_string()))?;
    }
    // The encoder writes the GIF trailer when dropped.
    drop(encoder);
    file.commit().map_err(LabError::io(path))
}

impl Animation {
    /// The animation of the frames `rows` lists (their images read from `dir` and checked
    /// against their hashes): a track for every spec whose frames are all there, when the
    /// reference's are too.
    pub fn from_rows(
        grid: &AnimateGrid,
        shard: Shard,
        rows: &[FrameRow],
        dir: &Path,
    ) -> Result<Self, LabError> {
        let n = grid.times.len();
        let mut renders = Vec::new();
        for spec in grid.specs() {
            let mut of: Vec<&FrameRow> = rows.iter().filter(|r| &r.spec == spec).collect();
            of.sort_by_key(|r| r.frame);
            of.dedup_by_key(|r| r.frame);
            if of.len() != n || of.iter().enumerate().any(|(k, r)| r.frame != k) {
                if renders.is_empty() {
                    // No reference, no track.
                    break;
                }
                continue;
            }
            let mut frames = Vec::with_capacity(n);
            for r in &of {
                let path = dir.join(&r.image);
                let image = read_image(&path)?;
                let hash = image_hash(&image);
                if hash != r.image_hash {
                    return Err(LabError::Invalid(format!(
                        "{}: the image is not the one rendered (hash {hash}, its row says {})",
                        path.display(),
                        r.image_hash
                    )));
                }
                frames.push(image);
            }
            renders.push((spec.clone(), of[0].label.clone(), frames));
        }
        let tracks = tracks_of(&renders, grid.crawl.as_ref())?;
        Ok(Animation {
            scene: grid.scene.clone(),
            width: grid.width,
            height: grid.height,
            filter: grid.filter.clone(),
            times: grid.times.clone(),
            shard,
            tracks,
            frames: renders.into_iter().map(|(_, _, f)| f).collect(),
        })
    }

    /// Writes one GIF per method (named after its short spec, the method beside the
    /// reference), `temporal.csv`, the charts `error`, `flicker`, `flicker-vs-reference`,
    /// `temporal-error` and (where defined) `crawl`, PNG and SVG, and last `temporal.json`;
    /// returns the paths written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, LabError> {
        create_dir(dir)?;
        let mut written = Vec::new();
        let zoom = (256 / self.width.max(1)).clamp(1, 8);
        for (t, frames) in self.tracks.iter().zip(&self.frames).skip(1) {
            let combined: Vec<LinearImage> = frames
                .iter()
                .zip(&self.frames[0])
                .map(|(a, r)| side_by_side(a, r, [&super::short_spec(&t.spec), "reference"], zoom))
                .collect();
            let path = dir.join(format!("{}.gif", file_stem(&super::short_spec(&t.spec))));
            write_gif(&combined, &path)?;
            written.push(path);
        }
        let csv_path = dir.join("temporal.csv");
        write_text(&csv_path, &self.csv())?;
        written.push(csv_path);
        if !self.shard.is_whole() {
            let readme = dir.join("README.md");
            write_text(
                &readme,
                &format!(
                    "# Animation of {}, shard {}\n\nThis folder holds shard {} of the \
                     animation's frames (`frames/`, listed in `rows.jsonl`) and the tracks of \
                     the {} method(s) whose frames, and the reference's, are all here. Join \
                     the shards' folders with `prefilter merge DIR... -o OUT` for every \
                     track, GIF and chart.\n",
                    self.scene,
                    self.shard,
                    self.shard,
                    self.tracks.len().saturating_sub(1)
                ),
            )?;
            written.push(readme);
        }
        let charts: [(&str, &str, Figure, usize); 5] = [
            (
                "error",
                "RMSE against the reference",
                |t| Some(t.per_frame_error.clone()),
                0,
            ),
            (
                "flicker",
                "|Δ total intensity| from the previous frame",
                |t| Some(t.flicker.clone()),
                1,
            ),
            (
                "flicker-vs-reference",
                "|Δ total intensity − the reference's|",
                |t| Some(t.flicker_vs_reference.clone()),
                1,
            ),
            (
                "temporal-error",
                "RMSE of Δframe − Δreference",
                |t| Some(t.temporal_error.clone()),
                1,
            ),
            (
                "crawl",
                "apparent − true edge row, px",
                |t| t.crawl.clone(),
                0,
            ),
        ];
        for (name, what, get, offset) in charts {
            let series: Vec<Series> = self
                .tracks
                .iter()
                .filter_map(|t| {
                    get(t).map(|v| Series {
                        name: super::short_spec(&t.spec),
                        family: super::spec_family(&t.spec),
                        points: v
                            .iter()
                            .enumerate()
                            .map(|(k, &y)| (self.times[k + offset], y))
                            .collect(),
                        line: true,
                        ..Series::default()
                    })
                })
                .collect();
            if series.is_empty() {
                continue;
            }
            let chart = Chart {
                title: format!(
                    "{} ({}x{}, {}): {what}",
                    self.scene, self.width, self.height, self.filter
                ),
                x_label: "animation time t".into(),
                y_label: what.into(),
                series,
                ..Chart::default()
            };
            written.extend(chart.write(&dir.join(name))?);
        }
        // Last: a folder with its summary JSON was written whole.
        let json = dir.join(SUMMARY);
        write_text(&json, &serde_json::to_string_pretty(self)?)?;
        written.push(json);
        Ok(written)
    }

    /// One row per method and frame:
    /// `spec,frame,t,error,flicker,flicker_vs_reference,crawl,temporal_error`; the flickers
    /// and temporal error are the change from the previous frame (`NaN` at frame 0), crawl
    /// `NaN` where undefined.
    pub fn csv(&self) -> String {
        let mut rows = Vec::new();
        for t in &self.tracks {
            for (k, &time) in self.times.iter().enumerate() {
                let prev = |v: &[f64]| {
                    k.checked_sub(1)
                        .and_then(|i| v.get(i).copied())
                        .unwrap_or(f64::NAN)
                };
                rows.push(vec![
                    t.spec.clone(),
                    k.to_string(),
                    time.to_string(),
                    t.per_frame_error
                        .get(k)
                        .copied()
                        .unwrap_or(f64::NAN)
                        .to_string(),
                    prev(&t.flicker).to_string(),
                    prev(&t.flicker_vs_reference).to_string(),
                    t.crawl
                        .as_ref()
                        .and_then(|c| c.get(k).copied())
                        .unwrap_or(f64::NAN)
                        .to_string(),
                    prev(&t.temporal_error).to_string(),
                ]);
            }
        }
        csv(
            &[
                "spec",
                "frame",
                "t",
                "error",
                "flicker",
                "crawl",
                "temporal_error",
            ],
            &rows,
        )
    }
}
