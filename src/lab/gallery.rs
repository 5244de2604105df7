//! The failure gallery: every method on every scene built to make some method fail — the
//! depth-buffer cases of Crow's §"hidden surfaces" (`behind-edge`, `interpenetrating`,
//! `cyclic-overlap`, `deep-stack`, `deep-overlap`), seams between shared edges
//! (`tessellated-plane`), the slender triangle of Fig. 15, the small objects of Fig. 13, the
//! picket fence past Nyquist, colour ramps across slender polygons (`gouraud-ramps`,
//! shading) and intersecting transparent panes (`glass-stack`) — on one page: a PNG of stacked contact sheets (one per scene, as in
//! [`super::compare`]) and a markdown report with each method's error figures, plus the
//! [continuity](super::continuity) figure of each method on the slender triangle.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::filter::Filter;
use crate::geometry::project_prepared;
use crate::imaging::LinearImage;
use crate::imaging::encode::write_image;
use crate::imaging::font::{draw_text, text_height};
use crate::raster::Method;
use crate::scene::gltf::LoadOptions;
use crate::scene::source::SceneSource;

use super::compare::{CompareOptions, Comparison, compare};
use super::continuity::{Continuity, DEFAULT_DELTA, DEFAULT_DIRECTION, DEFAULT_STEPS, continuity};
use super::table::{markdown_table, sig3};
use super::{LabError, create_dir, write_text};

/// The failure scenes, in gallery order.
pub const FAILURE_SCENES: &[&str] = &[
    "behind-edge",
    "interpenetrating",
    "cyclic-overlap",
    "deep-stack",
    "deep-overlap",
    "tessellated-plane",
    "slender-triangle",
    "small-objects",
    "picket-fence",
    "gouraud-ramps",
    "glass-stack",
];

/// Image size of the gallery's renders.
pub const DEFAULT_GALLERY_SIZE: (u32, u32) = (96, 96);

/// What the gallery runs.
#[derive(Clone, Debug)]
pub struct GalleryOptions {
    pub methods: Vec<Method>,
    pub filter: Filter,
    pub size: (u32, u32),
    pub reference_samples: u32,
}

/// Every failure scene compared, and the continuity figures.
#[derive(Clone, Debug, Serialize)]
pub struct Gallery {
    pub comparisons: Vec<Comparison>,
    /// Each method on `slender-triangle` moved by 1/64 px steps.
    pub continuity: Vec<Continuity>,
}

/// Runs every method on every failure scene.
pub fn gallery(options: &GalleryOptions) -> Result<Gallery, LabError> {
    let (w, h) = options.size;
    crate::raster::check_image_size(w, h)?;
    let compare_options = CompareOptions {
        methods: options.methods.clone(),
        filter: options.filter,
        reference_samples: options.reference_samples,
        repeats: 1,
    };
    let mut comparisons = Vec::new();
    let mut slender = None;
    for &name in FAILURE_SCENES {
        let source = SceneSource::parse(name)?;
        let scene = source.load(Some((w, h)), 0.0, &LoadOptions::DEFAULT)?;
        let screen = project_prepared(
            &scene,
            w,
            h,
            options.methods.iter().any(Method::uses_adjacency),
        );
        comparisons.push(compare(name, &screen, &compare_options)?);
        if name == "slender-triangle" {
            slender = Some(screen);
        }
    }
    let continuity = slender.map_or_else(
        || Ok(Vec::new()),
        |screen| {
            options
                .methods
                .iter()
                .map(|m| {
                    continuity(
                        m,
                        &screen,
                        options.filter,
                        DEFAULT_DELTA,
                        DEFAULT_STEPS,
                        DEFAULT_DIRECTION,
                    )
                })
                .collect::<Result<Vec<_>, _>>()
        },
    )?;
    Ok(Gallery {
        comparisons,
        continuity,
    })
}

impl Gallery {
    /// The page: each scene's contact sheet under its name, stacked.
    pub fn sheet(&self) -> Result<LinearImage, LabError> {
        let sheets = self
            .comparisons
            .iter()
            .map(|c| c.sheet())
            .collect::<Result<Vec<_>, _>>()?;
        let title = text_height(2) + 8;
        let width = sheets.iter().map(|s| s.width).max().unwrap_or(1);
        let height: u32 = sheets.iter().map(|s| s.height + title).sum();
        let mut page = LinearImage::filled(width, height.max(1), glam::Vec3::splat(0.02));
        let mut y = 0;
        for (s, c) in sheets.iter().zip(&self.comparisons) {
            draw_text(
                &mut page,
                4,
                i64::from(y) + 4,
                &c.scene,
                2,
                glam::Vec3::new(1.0, 0.85, 0.3),
            );
            y += title;
            page.blit(s, 0, y);
            y += s.height;
        }
        Ok(page)
    }

    /// The markdown report.
    pub fn report(&self) -> String {
        let mut s = String::from(
            "# Failure gallery\n\n`gallery.png` shows, per scene, the reference and every \
             method side by side, an enlarged crop where the reference has the most gradient \
             energy, and an error heat map of the crop under each (one scale per scene). \
             Errors are in linear light against the reference.\n\n",
        );
        for c in &self.comparisons {
            s.push_str(&format!(
                "## {} ({}x{}, {})\n\n",
                c.scene, c.width, c.height, c.filter
            ));
            let seam = c.rows.iter().any(|m| m.seam.is_some());
            let mut header = vec!["method", "RMSE", "max", "edge RMSE", "energy", "time ms"];
            if seam {
                header.extend(["seam max", "seam mean"]);
            }
            let rows: Vec<Vec<String>> = c
                .rows
                .iter()
                .filter(|m| m.family != "reference")
                .map(|m| {
                    let mut r = vec![
                        format!("`{}`", m.name),
                        sig3(m.rmse),
                        sig3(m.max_abs),
                        sig3(m.edge_rmse),
                        format!("{:+.2e}", m.energy_relative),
                        sig3(m.time_median_s * 1e3),
                    ];
                    if let Some((max, mean)) = m.seam {
                        r.extend([sig3(max), sig3(mean)]);
                    } else if seam {
                        r.extend(["".into(), "".into()]);
                    }
                    r
                })
                .collect();
            s.push_str(&markdown_table(&header, &rows));
            if let Some(r) = c.rows.iter().find(|m| m.family == "reference") {
                s.push_str(&format!("\nReference: `{}`", r.spec));
                if !r.notes.is_empty() {
                    s.push_str(&format!(" ({})", r.notes.join("; ")));
                }
                s.push_str(".\n\n");
            }
        }
        if !self.continuity.is_empty() {
            s.push_str(
                "## Continuity on slender-triangle\n\nImage change per unit of sub-pixel \
                 motion: the triangle moved 64 times by 1/64 px; `max` is the largest change \
                 of one pixel per pixel of motion, `mean` the image mean. Bounded for \
                 prefiltering; about 1/δ = 64 × the contrast for point sampling.\n\n",
            );
            let rows: Vec<Vec<String>> = self
                .continuity
                .iter()
                .map(|c| {
                    vec![
                        format!("`{}`", super::short_spec(&c.spec)),
                        sig3(c.max_per_px),
                        sig3(c.mean_per_px),
                    ]
                })
                .collect();
            s.push_str(&markdown_table(
                &["method", "max |Δ|/δ", "mean |Δ|/δ"],
                &rows,
            ));
        }
        s
    }

    /// Writes `gallery.png`, `gallery.md` and `gallery.json` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, LabError> {
        create_dir(dir)?;
        let png = dir.join("gallery.png");
        write_image(&self.sheet()?, &png)?;
        let md = dir.join("gallery.md");
        write_text(&md, &self.report())?;
        let json = dir.join("gallery.json");
        write_text(&json, &serde_json::to_string_pretty(self)?)?;
        Ok(vec![png, md, json])
    }
}
