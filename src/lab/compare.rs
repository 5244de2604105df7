//! `compare`: one scene rendered with several methods and the reference, measured, tabled and
//! laid out as a contact sheet in the spirit of Crow's Fig. 14 ("three images each from the
//! filtering tiler, the conventional tiler and a doubled-resolution tiler displayed
//! together"): the images side by side, labelled, an enlarged crop of the region the scene is
//! about ([`interest_crop`]: where edges lie over other surfaces, where the hidden-surface
//! cases of the paper happen, else where the reference has the most gradient energy), and an
//! error heat map under each. The table fits in 100 columns; the methods' own long labels are
//! in the CSV.
//!
//! `point` is always timed, listed or not, because every time is also given relative to it;
//! when it is not listed its time appears only as the baseline in the table's footer.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Serialize;

use glam::DVec2;

use crate::filter::Filter;
use crate::geometry::ScreenScene;
use crate::geometry::clip::signed_area;
use crate::imaging::LinearImage;
use crate::imaging::encode::write_image;
use crate::imaging::sheet::{Crop, SheetOptions, contact_sheet};
use crate::metrics::{ErrorReport, luminance};
use crate::raster::{Method, Rendered};

use super::measure::{from_report, paired_ratio, seam_region, spread, time_renders, time_rounds};
use super::table::{measurements_csv, sig3, text_table};
use super::{LabError, Measurement, create_dir, file_stem, reference_method, write_text};

/// What `compare` runs.
#[derive(Clone, Debug)]
pub struct CompareOptions {
    /// Methods, in table order.
    pub methods: Vec<Method>,
    pub filter: Filter,
    /// The reference's supersampler samples per pixel (where it has to supersample).
    pub reference_samples: u32,
    /// Interleaved rounds of timed renders, every method once per round ([`time_rounds`]).
    pub repeats: usize,
}

/// The result of `compare`: one row and one image per method, then the reference's.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    pub scene: String,
    pub filter: String,
    pub width: u32,
    pub height: u32,
    /// Whether `point` was among the methods asked for (it is timed either way).
    pub point_listed: bool,
    /// `point`'s median time, seconds: the baseline of `time_vs_point`.
    pub point_median_s: f64,
    /// The scene's `prepare` phase, seconds: its adjacent-polygon list, built once and shared
    /// by every round of the methods that read it ([`Method::uses_adjacency`]); `None` when
    /// the scene came without one (each render then builds its own).
    pub prepare_s: Option<f64>,
    /// The specs of the methods that read the adjacency.
    pub prepared_for: Vec<String>,
    /// The methods' rows in the order asked for, then the reference's.
    pub rows: Vec<Measurement>,
    /// The enlarged region ([`interest_crop`]).
    #[serde(skip)]
    pub crop: Option<Crop>,
    /// One image per row.
    #[serde(skip)]
    pub images: Vec<LinearImage>,
}

/// Renders `screen` (the scene called `scene`) with every method and the reference.
pub fn compare(
    scene: &str,
    screen: &ScreenScene,
    options: &CompareOptions,
) -> Result<Comparison, LabError> {
    let filter = options.filter;
    let reference = reference_method(options.reference_samples);
    let (ref_render, ref_times) = time_renders(&reference, screen, filter, 1)?;
    let ref_image = ref_render.image.clone();

    let point_listed = options.methods.contains(&Method::Point);
    let seam = seam_region(scene, screen, filter);
    // Every method and `point` in interleaved rounds, so that their ratios come from the same
    // moments of the machine.
    let mut timed: Vec<&Method> = options.methods.iter().collect();
    if !point_listed {
        timed.push(&Method::Point);
    }
    let mut renders: Vec<(&Method, Rendered, Vec<Duration>)> = timed
        .iter()
        .zip(time_rounds(&timed, screen, filter, options.repeats)?)
        .map(|(&m, (r, t))| (m, r, t))
        .collect();
    let point_times = renders
        .iter()
        .find(|(m, _, _)| **m == Method::Point)
        .map(|(_, _, t)| t.clone())
        .expect("point is timed");
    if !point_listed {
        renders.pop();
    }
    let point_median_s = spread(&point_times).0;

    let mut rows = Vec::new();
    let mut images = Vec::new();
    let seam_spec = seam.as_ref().map(|(c, m)| crate::metrics::SeamSpec {
        true_color: *c,
        mask: m,
    });
    for (m, r, times) in
        renders
            .iter()
            .map(|(m, r, t)| (*m, r, t.as_slice()))
            .chain(std::iter::once((
                &reference,
                &ref_render,
                ref_times.as_slice(),
            )))
    {
        let report = ErrorReport::compare(&r.image, &ref_image, seam_spec)?;
        rows.push(from_report(
            scene,
            screen,
            filter,
            m,
            r,
            times,
            point_median_s,
            &report,
        ));
        images.push(r.image.clone());
    }
    // The methods' times relative to point's in the same rounds (the reference, rendered once
    // outside them, keeps the ratio of the medians).
    for (row, (_, _, times)) in rows.iter_mut().zip(&renders) {
        row.time_vs_point = paired_ratio(times, &point_times);
    }
    let side = (screen.width.min(screen.height) / 4).clamp(4, 32);
    Ok(Comparison {
        scene: scene.to_string(),
        filter: filter.name().to_string(),
        width: screen.width,
        height: screen.height,
        point_listed,
        point_median_s,
        prepare_s: screen
            .adjacency
            .as_ref()
            .map(|a| a.prepare_time.as_secs_f64()),
        prepared_for: options
            .methods
            .iter()
            .filter(|m| m.uses_adjacency())
            .map(|m| m.spec())
            .collect(),
        rows,
        crop: interest_crop(&ref_image, screen, side),
        images,
    })
}

/// Weight of the gradient energy of a pixel that is not [layered](layered_pixels), against
/// 1 for one that is.
const UNLAYERED_WEIGHT: f64 = 1.0 / 16.0;

/// The `side × side` window (clipped to the image) the scene is about: the most gradient
/// energy `Σ (ΔₓL)² + (Δ_yL)²` of the reference's luminance `L` (forward differences), a
/// pixel counted fully where it is [layered](layered_pixels) — an edge of one polygon over
/// another, or where polygons meet — and at [`UNLAYERED_WEIGHT`] elsewhere (fully
/// everywhere when no pixel is layered); the first in scan order on ties. `None` for an
/// empty or malformed image, or a scene of another size.
pub fn interest_crop(image: &LinearImage, screen: &ScreenScene, side: u32) -> Option<Crop> {
    if !image.is_well_formed()
        || image.width == 0
        || image.height == 0
        || side == 0
        || (screen.width, screen.height) != (image.width, image.height)
    {
        return None;
    }
    let (w, h) = (image.width as usize, image.height as usize);
    let layered = layered_pixels(screen);
    let any = layered.iter().any(|&l| l);
    let lum: Vec<f64> = image.pixels.iter().map(|&c| luminance(c)).collect();
    let energy: Vec<f64> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let l = lum[i];
            let dx = if x + 1 < w { lum[i + 1] - l } else { 0.0 };
            let dy = if y + 1 < h { lum[i + w] - l } else { 0.0 };
            let weight = if !any || layered[i] {
                1.0
            } else {
                UNLAYERED_WEIGHT
            };
            weight * (dx * dx + dy * dy)
        })
        .collect();
    Some(best_window(&energy, w, h, side))
}

/// The `side × side` window (clipped) of a `w × h` map with the largest sum, by a
/// summed-area table; the first in scan order on ties.
fn best_window(map: &[f64], w: usize, h: usize, side: u32) -> Crop {
    let (cw, ch) = ((side as usize).min(w), (side as usize).min(h));
    let mut sat = vec![0.0f64; (w + 1) * (h + 1)];
    for y in 0..h {
        let mut row = 0.0;
        for x in 0..w {
            row += map[y * w + x];
            sat[(y + 1) * (w + 1) + x + 1] = sat[y * (w + 1) + x + 1] + row;
        }
    }
    let at = |x: usize, y: usize| sat[y * (w + 1) + x];
    let mut best = (f64::NEG_INFINITY, 0, 0);
    for y in 0..=h - ch {
        for x in 0..=w - cw {
            let e = at(x + cw, y + ch) - at(x, y + ch) - at(x + cw, y) + at(x, y);
            if e > best.0 {
                best = (e, x, y);
            }
        }
    }
    Crop {
        x: best.1 as u32,
        y: best.2 as u32,
        width: cw as u32,
        height: ch as u32,
    }
}

/// Per pixel (row-major), whether its square meets two or more polygons and the edge of at
/// least one of them: where an edge lies over another surface or polygons meet. A convex
/// polygon meets the square unless the square lies outside one of its edges (or outside its
/// bounds), and covers it when all four corners are inside every edge.
pub fn layered_pixels(screen: &ScreenScene) -> Vec<bool> {
    let (w, h) = (screen.width as usize, screen.height as usize);
    let mut meets = vec![0u8; w * h];
    let mut edge = vec![false; w * h];
    for poly in &screen.polygons {
        let pts: Vec<DVec2> = poly.points().collect();
        if pts.len() < 3 || pts.iter().any(|p| !p.is_finite()) {
            continue;
        }
        let sign = signed_area(&pts).signum();
        let (lo, hi) = poly.bounds();
        let x0 = lo.x.floor().max(0.0) as usize;
        let y0 = lo.y.floor().max(0.0) as usize;
        let x1 = (hi.x.ceil().max(0.0) as usize).min(w);
        let y1 = (hi.y.ceil().max(0.0) as usize).min(h);
        for y in y0..y1 {
            for x in x0..x1 {
                let corners = [
                    DVec2::new(x as f64, y as f64),
                    DVec2::new(x as f64 + 1.0, y as f64),
                    DVec2::new(x as f64, y as f64 + 1.0),
                    DVec2::new(x as f64 + 1.0, y as f64 + 1.0),
                ];
                let mut covers = true;
                let mut outside = false;
                for (k, &a) in pts.iter().enumerate() {
                    let b = pts[(k + 1) % pts.len()];
                    let side = |p: DVec2| sign * (b - a).perp_dot(p - a);
                    let inside = corners.iter().filter(|&&c| side(c) >= 0.0).count();
                    if inside == 0 {
                        outside = true;
                        break;
                    }
                    covers &= inside == 4;
                }
                if outside {
                    continue;
                }
                let i = y * w + x;
                meets[i] = meets[i].saturating_add(1);
                edge[i] |= !covers;
            }
        }
    }
    meets
        .iter()
        .zip(&edge)
        .map(|(&m, &e)| m >= 2 && e)
        .collect()
}

/// The files [`Comparison::write`] wrote, and what it could not.
#[derive(Clone, Debug, Default)]
pub struct Written {
    pub files: Vec<PathBuf>,
    pub warnings: Vec<String>,
}

/// The widest line of [`Comparison::table`], characters.
pub const TABLE_WIDTH: usize = 100;

/// `text` broken at spaces into lines of at most `width` characters (a longer word keeps a
/// line of its own), each ending in a line break.
fn wrap(text: &str, width: usize) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for word in text.split(' ') {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            out.push_str(&line);
            out.push('\n');
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    out.push_str(&line);
    out.push('\n');
    out
}

/// `text` cut to `max` characters, the last one `…`, when it is longer.
fn ellipsize(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        return text.to_string();
    }
    let mut s: String = text.chars().take(max.saturating_sub(1)).collect();
    s.push('…');
    s
}

/// The label of a row on the sheet: the spec, or `reference` for the reference.
fn sheet_label(m: &Measurement) -> String {
    if m.family == "reference" {
        "reference".into()
    } else {
        m.name.clone()
    }
}

impl Comparison {
    /// The table `compare` prints, at most [`TABLE_WIDTH`] columns wide: one line per
    /// method and the reference (method names shortened with `…` where they would not fit;
    /// the CSV has them whole, and the methods' own labels), then how the times were taken.
    pub fn table(&self) -> String {
        let header = [
            "method",
            "time ms",
            "× point",
            "B/px",
            "RMSE",
            "max",
            "edge RMSE",
            "energy",
        ];
        let mut rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|m| {
                vec![
                    m.name.clone(),
                    sig3(m.time_median_s * 1e3),
                    format!("{}x", sig3(m.time_vs_point)),
                    sig3(m.bytes_per_pixel),
                    sig3(m.rmse),
                    sig3(m.max_abs),
                    sig3(m.edge_rmse),
                    format!("{:+.2e}", m.energy_relative),
                ]
            })
            .collect();
        // The widest the method column can be for the table to fit.
        let others: usize = (1..header.len())
            .map(|c| {
                rows.iter()
                    .map(|r| r[c].chars().count())
                    .chain([header[c].chars().count()])
                    .max()
                    .unwrap_or(0)
                    + 2
            })
            .sum();
        let room = TABLE_WIDTH.saturating_sub(others).max(8);
        for r in &mut rows {
            r[0] = ellipsize(&r[0], room);
        }
        let mut out = format!(
            "{} {}x{}, filter {}; errors against the reference (last row), linear light\n",
            self.scene, self.width, self.height, self.filter
        );
        out.push_str(&text_table(&header, &rows));
        let rounds = self.rows.first().map_or(0, |m| m.repeats);
        let footer = format!(
            "time ms: median of {rounds} interleaved round(s), every method once a round. \
             × point: the median over the rounds of each round's time ÷ point's in that round \
             (point's median {} ms{}); the reference, rendered once outside the rounds: its \
             time ÷ point's median. Method labels in full: compare.csv.",
            sig3(self.point_median_s * 1e3),
            if self.point_listed {
                ""
            } else {
                ", timed as the baseline, not listed"
            }
        );
        out.push_str(&wrap(&footer, TABLE_WIDTH));
        if let Some(prepare) = self.prepare_s {
            let line = format!(
                "prepare: {} ms, the scene's adjacent-polygon list, built once for every round \
                 of {}; a single frame costs the method's time plus this",
                sig3(prepare * 1e3),
                if self.prepared_for.is_empty() {
                    "no method listed".to_string()
                } else {
                    self.prepared_for.join(", ")
                }
            );
            out.push_str(&wrap(&line, TABLE_WIDTH));
        }
        out
    }

    /// Writes `compare.csv`, `compare.json`, one PNG per row (named after its spec) and
    /// `sheet.png` into `dir`. A contact sheet that cannot be made is a warning, not an
    /// error: the figures and images are written either way.
    pub fn write(&self, dir: &Path) -> Result<Written, LabError> {
        create_dir(dir)?;
        let mut written = Vec::new();
        let csv = dir.join("compare.csv");
        write_text(&csv, &measurements_csv(&self.rows))?;
        written.push(csv);
        let json = dir.join("compare.json");
        write_text(&json, &serde_json::to_string_pretty(self)?)?;
        written.push(json);
        for (m, img) in self.rows.iter().zip(&self.images) {
            let path = dir.join(format!("{}.png", file_stem(&sheet_label(m))));
            if written.contains(&path) {
                continue;
            }
            write_image(img, &path)?;
            written.push(path);
        }
        let mut warnings = Vec::new();
        match self.sheet() {
            Ok(image) => {
                let sheet = dir.join("sheet.png");
                write_image(&image, &sheet)?;
                written.push(sheet);
            }
            Err(LabError::Sheet(e)) => warnings.push(format!("no contact sheet: {e}")),
            Err(e) => return Err(e),
        }
        Ok(Written {
            files: written,
            warnings,
        })
    }

    /// The contact sheet: the reference first, then the methods.
    pub fn sheet(&self) -> Result<LinearImage, LabError> {
        let labels: Vec<String> = self.rows.iter().map(sheet_label).collect();
        let n = self.rows.len();
        let order = std::iter::once(n - 1).chain(0..n - 1);
        let entries: Vec<(&str, &LinearImage)> = order
            .map(|i| (labels[i].as_str(), &self.images[i]))
            .collect();
        let reference = &self.images[n - 1];
        Ok(contact_sheet(
            &entries,
            &sheet_options(reference, self.crop),
        )?)
    }
}

/// Sheet options for images like `reference`: the crop zoomed to about the image's width
/// (2× to 8×, at most 512 px), text doubled for images 512 px wide or more.
pub fn sheet_options(reference: &LinearImage, crop: Option<Crop>) -> SheetOptions<'_> {
    let zoom = crop.map_or(4, |c| {
        (reference.width.min(512) / c.width.max(1)).clamp(2, 8)
    });
    SheetOptions {
        reference: Some(reference),
        crop,
        zoom,
        text_scale: if reference.width >= 512 { 2 } else { 1 },
        ..SheetOptions::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn crop_finds_the_only_edge() {
        // A vertical step at x = 20 of a 32 × 16 image, one polygon: the 8 × 8 window with
        // the most gradient energy straddles it (forward difference at x = 19).
        let img = LinearImage {
            width: 32,
            height: 16,
            pixels: (0..32 * 16)
                .map(|i| if i % 32 < 20 { Vec3::ZERO } else { Vec3::ONE })
                .collect(),
        };
        let mut screen = ScreenScene::new(32, 16, Vec3::ZERO);
        screen.push_flat(
            &crate::geometry::clip::rect(20.0, -1.0, 40.0, 20.0),
            0.5,
            Vec3::ONE,
        );
        let c = interest_crop(&img, &screen, 8).unwrap();
        assert!(c.x <= 19 && 19 < c.x + 8, "{c:?}");
        assert_eq!((c.width, c.height), (8, 8));
        // Larger than the image: clipped.
        let c = interest_crop(&img, &screen, 64).unwrap();
        assert_eq!((c.x, c.y, c.width, c.height), (0, 0, 32, 16));
        assert!(interest_crop(&LinearImage::black(0, 0), &screen, 4).is_none());
        assert!(interest_crop(&LinearImage::black(8, 8), &screen, 4).is_none());
    }

    #[test]
    fn layered_pixels_are_where_an_edge_lies_over_another_polygon() {
        let mut screen = ScreenScene::new(16, 8, Vec3::ZERO);
        let rect = crate::geometry::clip::rect;
        screen.push_flat(&rect(0.0, 0.0, 16.0, 8.0), 0.9, Vec3::splat(0.2));
        screen.push_flat(&rect(4.5, 2.0, 8.0, 6.0), 0.1, Vec3::ONE);
        let layered = layered_pixels(&screen);
        let at = |x: usize, y: usize| layered[y * 16 + x];
        assert!(
            at(4, 3),
            "the left edge at x = 4.5 over the background polygon"
        );
        assert!(!at(5, 3), "inside the front rectangle: covered, no edge");
        assert!(!at(12, 3), "the background polygon alone");
        // The top edge at y = 2 runs along pixel boundaries: the pixels below it are covered,
        // those above do not meet the rectangle.
        assert!(!at(7, 2) && !at(7, 1));
        assert!(at(7, 5) == at(7, 4) && !at(7, 4));
        assert!(at(8, 3) == at(7, 3));
    }

    #[test]
    fn the_table_fits_in_100_columns_and_long_names_are_cut() {
        let long =
            "records/k=16/mask=1024/depth=center/coverage=table:1024:16/tagging=off/resolve=masks";
        assert!(long.len() > 80);
        assert_eq!(ellipsize("point", 8), "point");
        assert_eq!(ellipsize("abcdefghij", 5), "abcd…");
        assert_eq!(wrap("aa bb cc", 5), "aa bb\ncc\n");
        let m = Measurement {
            scene: "s".into(),
            filter: "box".into(),
            width: 8,
            height: 8,
            spec: long.into(),
            name: long.into(),
            family: "records".into(),
            label: "x".repeat(90),
            repeats: 3,
            time_median_s: 0.123456,
            time_min_s: 0.1,
            time_max_s: 0.2,
            time_vs_point: 12.5,
            bytes_per_pixel: 123.4,
            samples: 1,
            fragments: 1,
            overflows: 0,
            rmse: 1.234e-5,
            psnr_db: 98.0,
            max_abs: 0.5,
            edge_rmse: 3.2e-4,
            edge_max_abs: 0.5,
            energy_relative: -1.5e-3,
            ssim: 0.99,
            seam: None,
            notes: Vec::new(),
            host: "h".into(),
            threads: 2,
        };
        let c = Comparison {
            scene: "mesh-field".into(),
            filter: "box".into(),
            width: 8,
            height: 8,
            point_listed: false,
            point_median_s: 0.01,
            prepare_s: Some(0.0123),
            prepared_for: vec!["records".into(), "priority".into()],
            rows: vec![m.clone(), m],
            crop: None,
            images: Vec::new(),
        };
        let table = c.table();
        for line in table.lines() {
            assert!(
                line.chars().count() <= TABLE_WIDTH,
                "{} wide: {line}",
                line.chars().count()
            );
        }
        assert!(
            table.contains("records/k=16/") && table.contains('…'),
            "{table}"
        );
        assert!(table.contains("median over the"), "{table}");
        assert!(!table.contains(&"x".repeat(90)), "labels go to the CSV");
    }
}
