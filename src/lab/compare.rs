//! `compare`: one scene rendered with several methods and the reference, measured, tabled and
//! laid out as a contact sheet in the spirit of Crow's Fig. 14 ("three images each from the
//! filtering tiler, the conventional tiler and a doubled-resolution tiler displayed
//! together"): the images side by side, labelled, an enlarged crop of the region where the
//! reference has the most gradient energy (where aliasing shows), and an error heat map under
//! each.
//!
//! `point` is always timed, listed or not, because every time is also given relative to it;
//! when it is not listed its time appears only as the baseline in the table's footer.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Serialize;

use crate::filter::Filter;
use crate::geometry::ScreenScene;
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
    /// The methods' rows in the order asked for, then the reference's.
    pub rows: Vec<Measurement>,
    /// The enlarged region: where the reference has the most gradient energy.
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
        rows,
        crop: gradient_crop(&ref_image, side),
        images,
    })
}

/// The `side × side` window (clipped to the image) of `image` with the largest gradient
/// energy `Σ (ΔₓL)² + (Δ_yL)²` of the luminance `L`, forward differences; the first in scan
/// order on ties. `None` for an empty or malformed image.
pub fn gradient_crop(image: &LinearImage, side: u32) -> Option<Crop> {
    if !image.is_well_formed() || image.width == 0 || image.height == 0 || side == 0 {
        return None;
    }
    let (w, h) = (image.width as usize, image.height as usize);
    let (cw, ch) = (
        side.min(image.width) as usize,
        side.min(image.height) as usize,
    );
    let lum: Vec<f64> = image.pixels.iter().map(|&c| luminance(c)).collect();
    // Summed-area table of the gradient energy, (w + 1) × (h + 1).
    let mut sat = vec![0.0f64; (w + 1) * (h + 1)];
    for y in 0..h {
        let mut row = 0.0;
        for x in 0..w {
            let l = lum[y * w + x];
            let dx = if x + 1 < w {
                lum[y * w + x + 1] - l
            } else {
                0.0
            };
            let dy = if y + 1 < h {
                lum[(y + 1) * w + x] - l
            } else {
                0.0
            };
            row += dx * dx + dy * dy;
            sat[(y + 1) * (w + 1) + x + 1] = sat[y * (w + 1) + x + 1] + row;
        }
    }
    let window = |x: usize, y: usize| {
        let at = |xx: usize, yy: usize| sat[yy * (w + 1) + xx];
        at(x + cw, y + ch) - at(x, y + ch) - at(x + cw, y) + at(x, y)
    };
    let mut best = (f64::NEG_INFINITY, 0, 0);
    for y in 0..=h - ch {
        for x in 0..=w - cw {
            let e = window(x, y);
            if e > best.0 {
                best = (e, x, y);
            }
        }
    }
    Some(Crop {
        x: best.1 as u32,
        y: best.2 as u32,
        width: cw as u32,
        height: ch as u32,
    })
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
    /// The table `compare` prints: one line per method and the reference, then the
    /// baseline.
    pub fn table(&self) -> String {
        let header = [
            "method",
            "label",
            "time ms",
            "vs point",
            "B/px",
            "RMSE",
            "max",
            "edge RMSE",
            "energy",
        ];
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|m| {
                vec![
                    m.name.clone(),
                    m.label.clone(),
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
        let mut out = format!(
            "{} {}x{}, filter {}; errors against the reference (last row), linear light\n",
            self.scene, self.width, self.height, self.filter
        );
        out.push_str(&text_table(&header, &rows));
        out.push_str(&format!(
            "time: median of {} render(s); 'vs point' relative to point's {} ms{}\n",
            self.rows.first().map_or(0, |m| m.repeats),
            sig3(self.point_median_s * 1e3),
            if self.point_listed {
                ""
            } else {
                " (point timed as the baseline, not listed)"
            }
        ));
        out
    }

    /// Writes `compare.csv`, `compare.json`, one PNG per row (named after its spec) and
    /// `sheet.png` into `dir`; returns the paths written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, LabError> {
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
        let sheet = dir.join("sheet.png");
        write_image(&self.sheet()?, &sheet)?;
        written.push(sheet);
        Ok(written)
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
/// (2× to 8×), text doubled for images 256 px wide or more.
pub fn sheet_options(reference: &LinearImage, crop: Option<Crop>) -> SheetOptions<'_> {
    let zoom = crop.map_or(4, |c| (reference.width / c.width.max(1)).clamp(2, 8));
    SheetOptions {
        reference: Some(reference),
        crop,
        zoom,
        text_scale: if reference.width >= 256 { 2 } else { 1 },
        ..SheetOptions::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn crop_finds_the_only_edge() {
        // A vertical step at x = 20 of a 32 × 16 image: the 8 × 8 window with the most
        // gradient energy straddles it (forward difference at x = 19).
        let img = LinearImage {
            width: 32,
            height: 16,
            pixels: (0..32 * 16)
                .map(|i| if i % 32 < 20 { Vec3::ZERO } else { Vec3::ONE })
                .collect(),
        };
        let c = gradient_crop(&img, 8).unwrap();
        assert!(c.x <= 19 && 19 < c.x + 8, "{c:?}");
        assert_eq!((c.width, c.height), (8, 8));
        // Larger than the image: clipped.
        let c = gradient_crop(&img, 64).unwrap();
        assert_eq!((c.x, c.y, c.width, c.height), (0, 0, 32, 16));
        assert!(gradient_crop(&LinearImage::black(0, 0), 4).is_none());
    }
}
