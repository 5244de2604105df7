//! Contact sheets in the spirit of Crow's Fig. 14 ("three images each from the filtering
//! tiler, the conventional tiler and a doubled-resolution tiler displayed together"): one
//! column per method, each with
//!
//! 1. its label, in the built-in 5 × 7 font;
//! 2. the whole image (with the crop rectangle outlined just outside it, if there is a crop);
//! 3. the crop enlarged by nearest-neighbour zoom, so single pixels are visible as blocks;
//! 4. with a reference: the error heat map ([`heatmap`]) of what row 3 shows
//!    (the zoomed crop, or the whole image when there is no crop), on one shared scale;
//! 5. with a reference: the RMSE of the whole image in linear light.
//!
//! With a reference, a legend at the bottom shows the ramp from 0 to the heat-map scale. The
//! sheet is a [`LinearImage`]; the caller writes it (through the sRGB curve, like any image).
//! Include the reference among the entries to show it; its heat map is uniformly zero.

use super::font::{draw_text, text_height, text_width};
use super::heatmap::{error_map, heatmap, ramp};
use super::{LinearImage, SizeMismatch};
use crate::metrics;
use crate::scene::Rgb;

/// Largest sheet, in pixels, that [`contact_sheet`] will allocate (≈ 200 MB of `f32` RGB).
pub const MAX_SHEET_PIXELS: u64 = 1 << 24;

/// Width of the legend's ramp bar in pixels (times the text scale).
const LEGEND_BAR: u32 = 96;

/// A pixel rectangle: top-left corner and size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crop {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

/// Layout and content options for [`contact_sheet`].
#[derive(Clone, Copy, Debug)]
pub struct SheetOptions<'a> {
    /// Image to compare against (heat maps and RMSE). Default: none.
    pub reference: Option<&'a LinearImage>,
    /// Region to enlarge. Default: none (no zoom row; heat maps cover whole images).
    pub crop: Option<Crop>,
    /// Nearest-neighbour enlargement of the crop, at least 1. Default: 4.
    pub zoom: u32,
    /// Error shown at the top of the heat-map ramp. Default: `None`, the largest error shown
    /// on the sheet (or 1 when every image equals the reference).
    pub heat_scale: Option<f32>,
    /// Font pixel size in image pixels, at least 1. Default: 1.
    pub text_scale: u32,
    /// Gap between cells and around the sheet, pixels. Default: 4.
    pub padding: u32,
    /// Sheet background, linear. Default: 0.02 grey.
    pub background: Rgb,
    /// Text colour, linear. Default: white.
    pub text_color: Rgb,
    /// Crop outline colour, linear. Default: red `(1, 0.05, 0.02)`.
    pub highlight: Rgb,
}

impl Default for SheetOptions<'_> {
    fn default() -> Self {
        Self {
            reference: None,
            crop: None,
            zoom: 4,
            heat_scale: None,
            text_scale: 1,
            padding: 4,
            background: Rgb::splat(0.02),
            text_color: Rgb::ONE,
            highlight: Rgb::new(1.0, 0.05, 0.02),
        }
    }
}

/// Why a contact sheet could not be laid out.
#[derive(Debug, thiserror::Error)]
pub enum SheetError {
    #[error("contact sheet needs at least one image")]
    Empty,
    #[error("image `{label}` has a malformed pixel buffer")]
    Malformed { label: String },
    #[error("image `{label}`: {source}")]
    Size {
        label: String,
        #[source]
        source: SizeMismatch,
    },
    #[error("image `{label}` ({width}×{height}): crop {crop:?} is empty or does not lie inside it")]
    CropOutside {
        label: String,
        width: u32,
        height: u32,
        crop: Crop,
    },
    #[error("zoom and text scale must be at least 1 (zoom {zoom}, text scale {text_scale})")]
    BadScale { zoom: u32, text_scale: u32 },
    #[error("heat-map scale {0} is not finite and positive")]
    BadHeatScale(f32),
    #[error("contact sheet of {width}×{height} would exceed {MAX_SHEET_PIXELS} pixels")]
    TooLarge { width: u64, height: u64 },
}

/// One column's content, prepared before layout.
struct Column {
    label: String,
    image: LinearImage,
    zoomed: Option<LinearImage>,
    heat: Option<LinearImage>,
    caption: Option<String>,
}

/// Lays out `entries` (label, image) side by side as described in the module docs.
pub fn contact_sheet(
    entries: &[(&str, &LinearImage)],
    options: &SheetOptions,
) -> Result<LinearImage, SheetError> {
    if entries.is_empty() {
        return Err(SheetError::Empty);
    }
    if options.zoom == 0 || options.text_scale == 0 {
        return Err(SheetError::BadScale {
            zoom: options.zoom,
            text_scale: options.text_scale,
        });
    }
    if let Some(s) = options.heat_scale
        && !(s.is_finite() && s > 0.0)
    {
        return Err(SheetError::BadHeatScale(s));
    }
    for &(label, image) in entries {
        if !image.is_well_formed() {
            return Err(SheetError::Malformed {
                label: label.into(),
            });
        }
        if let Some(reference) = options.reference {
            SizeMismatch::check(image, reference).map_err(|source| SheetError::Size {
                label: label.into(),
                source,
            })?;
        }
        if let Some(c) = options.crop
            && (c.width == 0 || c.height == 0 || image.crop(c.x, c.y, c.width, c.height).is_none())
        {
            return Err(SheetError::CropOutside {
                label: label.into(),
                width: image.width,
                height: image.height,
                crop: c,
            });
        }
    }
    if let Some(c) = options.crop {
        let zoom = options.zoom as u64;
        let (width, height) = (c.width as u64 * zoom, c.height as u64 * zoom);
        if width * height > MAX_SHEET_PIXELS {
            return Err(SheetError::TooLarge { width, height });
        }
    }

    // The region the heat maps cover, and the shared scale.
    let region = |img: &LinearImage| match options.crop {
        Some(c) => img.crop(c.x, c.y, c.width, c.height),
        None => Some(img.clone()),
    };
    let scale = match (options.reference, options.heat_scale) {
        (_, Some(s)) => s,
        (None, None) => 1.0,
        (Some(reference), None) => {
            let ref_region = region(reference).expect("checked: crop inside every image");
            let mut max = 0.0f32;
            for &(_, image) in entries {
                let shown = region(image).expect("checked: crop inside every image");
                let errors = error_map(&shown, &ref_region).expect("checked: same size");
                max = errors.into_iter().fold(max, f32::max);
            }
            if max > 0.0 { max } else { 1.0 }
        }
    };

    let mut columns = Vec::with_capacity(entries.len());
    for &(label, image) in entries {
        let mut shown = image.clone();
        let zoomed = options.crop.map(|c| {
            outline(&mut shown, c, options.highlight);
            image
                .crop(c.x, c.y, c.width, c.height)
                .and_then(|r| r.zoom_nearest(options.zoom))
                .expect("checked: crop inside, zoomed size bounded")
        });
        let (heat, caption) = match options.reference {
            None => (None, None),
            Some(reference) => {
                let a = region(image).expect("checked");
                let b = region(reference).expect("checked");
                let map = heatmap(&a, &b, scale).expect("checked: same size");
                let map = match options.crop {
                    Some(_) => map.zoom_nearest(options.zoom).expect("checked: bounded"),
                    None => map,
                };
                let rmse = metrics::errors(image, reference)
                    .expect("checked: same size")
                    .rmse;
                (Some(map), Some(format!("rmse {rmse:.2e}")))
            }
        };
        columns.push(Column {
            label: label.to_string(),
            image: shown,
            zoomed,
            heat,
            caption,
        });
    }

    // Layout in u64, refused before allocating if too large.
    let ts = options.text_scale;
    let pad = options.padding as u64;
    let text_h = text_height(ts) as u64;
    let widths: Vec<u64> = columns
        .iter()
        .map(|c| {
            [
                c.image.width as u64,
                c.zoomed.as_ref().map_or(0, |z| z.width as u64),
                c.heat.as_ref().map_or(0, |h| h.width as u64),
                text_width(&c.label, ts) as u64,
                c.caption.as_ref().map_or(0, |s| text_width(s, ts) as u64),
            ]
            .into_iter()
            .max()
            .unwrap_or(0)
        })
        .collect();
    let row_max = |f: &dyn Fn(&Column) -> Option<u64>| columns.iter().filter_map(f).max();
    let rows: Vec<u64> = [
        Some(text_h),
        row_max(&|c| Some(c.image.height as u64)),
        row_max(&|c| c.zoomed.as_ref().map(|z| z.height as u64)),
        row_max(&|c| c.heat.as_ref().map(|h| h.height as u64)),
        row_max(&|c| c.caption.as_ref().map(|_| text_h)),
    ]
    .into_iter()
    .flatten()
    .collect();
    let legend = options.reference.map(|_| {
        let right = format!("{scale:.2e} max |err|");
        let width = text_width("0", ts) as u64
            + 2 * pad
            + (LEGEND_BAR * ts) as u64
            + text_width(&right, ts) as u64;
        (right, width)
    });
    let sheet_w = (pad + widths.iter().map(|w| w + pad).sum::<u64>())
        .max(2 * pad + legend.as_ref().map_or(0, |l| l.1));
    let sheet_h = pad
        + rows.iter().map(|h| h + pad).sum::<u64>()
        + legend.as_ref().map_or(0, |_| text_h + pad);
    if sheet_w * sheet_h > MAX_SHEET_PIXELS || sheet_w > u32::MAX as u64 {
        return Err(SheetError::TooLarge {
            width: sheet_w,
            height: sheet_h,
        });
    }

    let mut sheet = LinearImage::filled(sheet_w as u32, sheet_h as u32, options.background);
    let mut x = pad;
    for (col, &w) in columns.iter().zip(&widths) {
        let centre = |item_w: u64| (x + (w - item_w) / 2) as u32;
        let mut y = pad;
        let mut row = rows.iter();
        let mut next_row = |y: &mut u64| *y += row.next().copied().unwrap_or(0) + pad;
        let label_w = text_width(&col.label, ts) as u64;
        draw_text(
            &mut sheet,
            centre(label_w) as i64,
            y as i64,
            &col.label,
            ts,
            options.text_color,
        );
        next_row(&mut y);
        sheet.blit(&col.image, centre(col.image.width as u64), y as u32);
        next_row(&mut y);
        if let Some(z) = &col.zoomed {
            sheet.blit(z, centre(z.width as u64), y as u32);
            next_row(&mut y);
        }
        if let Some(h) = &col.heat {
            sheet.blit(h, centre(h.width as u64), y as u32);
            next_row(&mut y);
        }
        if let Some(caption) = &col.caption {
            let cw = text_width(caption, ts) as u64;
            draw_text(
                &mut sheet,
                centre(cw) as i64,
                y as i64,
                caption,
                ts,
                options.text_color,
            );
        }
        x += w + pad;
    }
    if let Some((right, _)) = legend {
        let y = sheet_h - pad - text_h;
        let mut lx = pad as i64;
        draw_text(&mut sheet, lx, y as i64, "0", ts, options.text_color);
        lx += (text_width("0", ts) as u64 + pad) as i64;
        let bar_w = LEGEND_BAR * ts;
        for i in 0..bar_w {
            let c = ramp(i as f32 / (bar_w - 1).max(1) as f32);
            for yy in y..y + text_h {
                sheet.set(lx as u32 + i, yy as u32, c);
            }
        }
        lx += (bar_w as u64 + pad) as i64;
        draw_text(&mut sheet, lx, y as i64, &right, ts, options.text_color);
    }
    Ok(sheet)
}

/// Draws a one-pixel rectangle just outside `crop`, clipped to the image.
fn outline(image: &mut LinearImage, crop: Crop, color: Rgb) {
    let (x0, y0) = (crop.x as i64 - 1, crop.y as i64 - 1);
    let (x1, y1) = (
        crop.x as i64 + crop.width as i64,
        crop.y as i64 + crop.height as i64,
    );
    let (w, h) = (image.width as i64, image.height as i64);
    let mut plot = |x: i64, y: i64| {
        if (0..w).contains(&x) && (0..h).contains(&y) {
            image.set(x as u32, y as u32, color);
        }
    };
    for x in x0..=x1 {
        plot(x, y0);
        plot(x, y1);
    }
    for y in y0..=y1 {
        plot(x0, y);
        plot(x1, y);
    }
}
