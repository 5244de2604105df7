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

use std::path::{Path, PathBuf};

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, DynamicImage, Frame};
use serde::Serialize;

use crate::filter::Filter;
use crate::geometry::{ScreenScene, project};
use crate::imaging::LinearImage;
use crate::imaging::encode::{TransferCurve, to_rgb8};
use crate::imaging::font::{draw_text, text_height};
use crate::metrics::luminance;
use crate::metrics::temporal::{self, TemporalError};
use crate::raster::Method;
use crate::scene::gltf::LoadOptions;
use crate::scene::source::SceneSource;

use super::chart::{Chart, Series};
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
#[derive(Clone, Debug, PartialEq)]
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
    let crawl = crawl_spec(first, filter);
    let truth: Vec<f64> = screens
        .iter()
        .map(|s| s.polygons.first().map_or(f64::NAN, |p| p.bounds().0.y))
        .collect();
    let reference = reference_method(options.reference_samples);
    let methods: Vec<&Method> = std::iter::once(&reference)
        .chain(&options.methods)
        .collect();
    let mut frames = Vec::new();
    let mut tracks = Vec::new();
    for m in methods {
        let mut label = String::new();
        let f: Vec<LinearImage> = screens
            .iter()
            .map(|s| {
                let r = m.render(s, filter)?;
                label = r.stats.method;
                Ok(r.image)
            })
            .collect::<Result<_, LabError>>()?;
        let reference_frames = frames.first().unwrap_or(&f);
        let t = track(
            m.spec(),
            label,
            &f,
            reference_frames,
            crawl.as_ref().map(|c| (c, truth.as_slice())),
        )
        .map_err(|e| LabError::Invalid(e.to_string()))?;
        tracks.push(t);
        frames.push(f);
    }
    Ok(Animation {
        scene: scene.to_string(),
        width: first.width,
        height: first.height,
        filter: filter.name().to_string(),
        times: times.to_vec(),
        tracks,
        frames,
    })
}

/// Loads `source` at each frame's time and animates it.
pub fn animate(source: &SceneSource, options: &AnimateOptions) -> Result<Animation, LabError> {
    let n = options.frames.max(2);
    let times: Vec<f64> = (0..n).map(|k| k as f64 * options.step).collect();
    let mut screens = Vec::with_capacity(n);
    for &t in &times {
        let scene = source.load(options.size, t, &LoadOptions::DEFAULT)?;
        crate::raster::check_image_size(scene.width, scene.height)?;
        screens.push(project(&scene, scene.width, scene.height));
    }
    animate_screens(&source.name(), &screens, &times, options)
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
    /// Writes one GIF per method (named after its short spec, the method beside the
    /// reference), `temporal.csv`, `temporal.json` and the charts `error`, `flicker`,
    /// `flicker-vs-reference`, `temporal-error` and (where defined) `crawl`, PNG and SVG;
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
        let json = dir.join("temporal.json");
        write_text(&json, &serde_json::to_string_pretty(self)?)?;
        written.push(json);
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
