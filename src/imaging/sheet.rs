//! Contact sheets in the spirit of Crow's Fig. 14 ("three images each from the filtering
//! tiler, the conventional tiler and a doubled-resolution tiler displayed together"): one
//! column per method, each with
//!
//! 1. its label, in the bundled DejaVu Sans ([`super::font`]), broken after a `/` onto more
//!    lines where it is wider than the column's images;
//! 2. the whole image (with the crop rectangle outlined just outside it, if there is a crop);
//! 3. the crop enlarged by nearest-neighbour zoom, so single pixels are visible as blocks;
//! 4. with a reference: the error heat map ([`heatmap`]) of what row 3 shows
//!    (the zoomed crop, or the whole image when there is no crop), on one shared scale;
//! 5. with a reference: the RMSE of the whole image in linear light.
//!
//! A column at the left names the rows. With a reference, a legend at the bottom shows the
//! ramp from 0 to the heat-map scale. A sheet that would be wider than
//! [`SheetOptions::max_width`] or hold more than [`MAX_SHEET_PIXELS`] shows the whole images
//! (and whole-image heat maps) shrunk by an integer factor, each shown pixel the mean of a
//! block in linear light, and its row label says so; the crop keeps its zoom. The sheet is
//! a [`LinearImage`]; the caller writes it (through the sRGB curve, like any image). Include
//! the reference among the entries to show it; its heat map is uniformly zero.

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
    /// Text size, a multiple of the 12 px font, at least 1. Default: 1.
    pub text_scale: u32,
    /// Gap between rows and around the sheet, pixels; columns are twice as far apart.
    /// Default: 4.
    pub padding: u32,
    /// Widest sheet: past it the whole images are shown shrunk. Default: 4096.
    pub max_width: u32,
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
            max_width: 4096,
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
    #[error(
        "contact sheet of {width}×{height} would exceed {MAX_SHEET_PIXELS} pixels even with \
         its images shrunk"
    )]
    TooLarge { width: u64, height: u64 },
}

/// Where [`contact_sheet`] put things, for callers and tests: rectangles in sheet pixels.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SheetLayout {
    /// The factor the whole images (and whole-image heat maps) are shrunk by (1: not).
    pub shrink: u32,
    pub columns: Vec<ColumnLayout>,
}

/// One column of a sheet.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ColumnLayout {
    /// Left edge and width of the column.
    pub x: u32,
    pub width: u32,
    /// The lines its label was broken into.
    pub label_lines: Vec<String>,
    pub image: Crop,
    pub zoom: Option<Crop>,
    pub heat: Option<Crop>,
}

/// A layout tried at one shrink factor: the sheet's size, the width of the row names, each
/// column's label lines and width, the rows' heights and names.
struct Plan {
    width: u64,
    height: u64,
    names_width: u64,
    columns: Vec<(Vec<String>, u64)>,
    rows: Vec<u64>,
    row_names: Vec<String>,
}

/// One column's content, prepared before layout.
struct Column {
    lines: Vec<String>,
    image: LinearImage,
    zoomed: Option<LinearImage>,
    heat: Option<LinearImage>,
    caption: Option<String>,
}

/// `text` broken after its `/`s into lines no wider than `width` where it can be (a piece
/// wider than `width` keeps a line of its own).
pub fn wrap_label(text: &str, width: u32, scale: u32) -> Vec<String> {
    let mut pieces: Vec<String> = text.split_inclusive('/').map(str::to_string).collect();
    if pieces.is_empty() {
        pieces.push(String::new());
    }
    let mut lines: Vec<String> = Vec::new();
    for p in pieces {
        match lines.last_mut() {
            Some(last) if text_width(&format!("{last}{p}"), scale) <= width => last.push_str(&p),
            _ => lines.push(p),
        }
    }
    lines
}

/// `image` shrunk by `factor`: each pixel the mean of a `factor × factor` block (of what is
/// left of one at the right and bottom edges).
fn shrink(image: &LinearImage, factor: u32) -> LinearImage {
    if factor <= 1 {
        return image.clone();
    }
    let (w, h) = (image.width.div_ceil(factor), image.height.div_ceil(factor));
    let mut out = LinearImage::black(w, h);
    for y in 0..h {
        for x in 0..w {
            let (x0, y0) = (x * factor, y * factor);
            let (x1, y1) = (
                (x0 + factor).min(image.width),
                (y0 + factor).min(image.height),
            );
            let mut sum = Rgb::ZERO;
            for yy in y0..y1 {
                for xx in x0..x1 {
                    sum += image.get(xx, yy);
                }
            }
            out.set(x, y, sum / ((x1 - x0) * (y1 - y0)) as f32);
        }
    }
    out
}

/// Lays out `entries` (label, image) side by side as described in the module docs.
pub fn contact_sheet(
    entries: &[(&str, &LinearImage)],
    options: &SheetOptions,
) -> Result<LinearImage, SheetError> {
    contact_sheet_with_layout(entries, options).map(|(sheet, _)| sheet)
}

/// [`contact_sheet`], and where everything went.
pub fn contact_sheet_with_layout(
    entries: &[(&str, &LinearImage)],
    options: &SheetOptions,
) -> Result<(LinearImage, SheetLayout), SheetError> {
    check(entries, options)?;
    let ts = options.text_scale;
    let pad = options.padding as u64;
    let gap = 2 * pad;
    let text_h = text_height(ts) as u64;
    let largest = entries
        .iter()
        .map(|(_, i)| i.width.max(i.height) as u64)
        .max()
        .unwrap_or(1);
    let zoomed_w = options
        .crop
        .map_or(0, |c| c.width as u64 * options.zoom as u64);
    let zoomed_h = options
        .crop
        .map_or(0, |c| c.height as u64 * options.zoom as u64);
    if zoomed_w * zoomed_h > MAX_SHEET_PIXELS {
        return Err(SheetError::TooLarge {
            width: zoomed_w,
            height: zoomed_h,
        });
    }
    let heat_scale = heat_scale(entries, options);
    let caption = |image: &LinearImage| {
        options.reference.map(|reference| {
            let rmse = metrics::errors(image, reference)
                .expect("checked: same size")
                .rmse;
            format!("RMSE {rmse:.2e}")
        })
    };
    let captions: Vec<Option<String>> = entries.iter().map(|(_, i)| caption(i)).collect();
    let legend = options.reference.map(|_| {
        let right = format!("{heat_scale:.2e} max |err|");
        let width = text_width("0", ts) as u64
            + 2 * pad
            + (LEGEND_BAR * ts) as u64
            + text_width(&right, ts) as u64;
        (right, width)
    });

    // The smallest shrink of the whole images that fits.
    let plan = |shrink: u64| {
        let shown = |i: &LinearImage| (i.width as u64).div_ceil(shrink);
        let sh = entries
            .iter()
            .map(|(_, i)| (i.height as u64).div_ceil(shrink))
            .max()
            .unwrap_or(0);
        let heat_h = match (options.reference, options.crop) {
            (None, _) => None,
            (Some(_), Some(_)) => Some(zoomed_h),
            (Some(_), None) => Some(sh),
        };
        let row_names = row_names(options, shrink as u32);
        let names_w = row_names
            .iter()
            .map(|n| text_width(n, ts) as u64)
            .max()
            .unwrap_or(0);
        let columns: Vec<(Vec<String>, u64)> = entries
            .iter()
            .zip(&captions)
            .map(|((label, image), caption)| {
                let images_w = shown(image).max(zoomed_w);
                let lines = wrap_label(label, images_w.max(1) as u32, ts);
                let width = lines
                    .iter()
                    .map(|l| text_width(l, ts) as u64)
                    .chain([images_w])
                    .chain(caption.iter().map(|c| text_width(c, ts) as u64))
                    .max()
                    .unwrap_or(0);
                (lines, width)
            })
            .collect();
        let label_lines = columns.iter().map(|c| c.0.len()).max().unwrap_or(1) as u64;
        let rows: Vec<u64> = [
            Some(label_lines * text_h),
            Some(sh),
            options.crop.map(|_| zoomed_h),
            heat_h,
            options.reference.map(|_| text_h),
        ]
        .into_iter()
        .flatten()
        .collect();
        let sheet_w = (pad + names_w + columns.iter().map(|c| gap + c.1).sum::<u64>() + pad)
            .max(2 * pad + legend.as_ref().map_or(0, |l| l.1));
        let sheet_h = pad
            + rows.iter().map(|r| r + pad).sum::<u64>()
            + legend.as_ref().map_or(0, |_| text_h + pad);
        Plan {
            width: sheet_w,
            height: sheet_h,
            names_width: names_w,
            columns,
            rows,
            row_names,
        }
    };
    let fits = |p: &Plan| {
        p.width <= options.max_width.max(1) as u64 && p.width * p.height <= MAX_SHEET_PIXELS
    };
    let mut factor = 1;
    let mut layout = plan(factor);
    while !fits(&layout) && factor < largest {
        factor += 1;
        layout = plan(factor);
    }
    let Plan {
        width: sheet_w,
        height: sheet_h,
        names_width: names_w,
        columns: plan_columns,
        rows,
        row_names,
    } = layout;
    if sheet_w * sheet_h > MAX_SHEET_PIXELS || sheet_w > u32::MAX as u64 {
        return Err(SheetError::TooLarge {
            width: sheet_w,
            height: sheet_h,
        });
    }
    let shrink_by = factor as u32;

    let region = |img: &LinearImage| match options.crop {
        Some(c) => img.crop(c.x, c.y, c.width, c.height),
        None => Some(img.clone()),
    };
    let mut columns = Vec::with_capacity(entries.len());
    for ((&(_, image), (lines, _)), caption) in entries.iter().zip(plan_columns).zip(captions) {
        let mut shown = shrink(image, shrink_by);
        let zoomed = options.crop.map(|c| {
            outline(&mut shown, c, shrink_by, options.highlight);
            image
                .crop(c.x, c.y, c.width, c.height)
                .and_then(|r| r.zoom_nearest(options.zoom))
                .expect("checked: crop inside, zoomed size bounded")
        });
        let heat = options.reference.map(|reference| {
            let a = region(image).expect("checked");
            let b = region(reference).expect("checked");
            let map = heatmap(&a, &b, heat_scale).expect("checked: same size");
            match options.crop {
                Some(_) => map.zoom_nearest(options.zoom).expect("checked: bounded"),
                None => shrink(&map, shrink_by),
            }
        });
        columns.push(Column {
            lines,
            image: shown,
            zoomed,
            heat,
            caption,
        });
    }

    let mut sheet = LinearImage::filled(sheet_w as u32, sheet_h as u32, options.background);
    let mut layout = SheetLayout {
        shrink: shrink_by,
        columns: Vec::new(),
    };
    // Row names, each at the top of its row.
    let mut y = pad;
    for (name, height) in row_names.iter().zip(&rows) {
        draw_text(
            &mut sheet,
            pad as i64,
            y as i64,
            name,
            ts,
            options.text_color,
        );
        y += height + pad;
    }
    let mut x = pad + names_w + gap;
    for col in &columns {
        let w = [
            col.image.width as u64,
            col.zoomed.as_ref().map_or(0, |z| z.width as u64),
            col.heat.as_ref().map_or(0, |h| h.width as u64),
        ]
        .into_iter()
        .chain(col.lines.iter().map(|l| text_width(l, ts) as u64))
        .chain(col.caption.iter().map(|c| text_width(c, ts) as u64))
        .max()
        .unwrap_or(0);
        let centre = |item_w: u64| (x + (w - item_w) / 2) as u32;
        let mut y = pad;
        let mut row = rows.iter();
        let mut next_row = |y: &mut u64| *y += row.next().copied().unwrap_or(0) + pad;
        for (k, line) in col.lines.iter().enumerate() {
            let lw = text_width(line, ts) as u64;
            let ly = y + k as u64 * text_h;
            draw_text(
                &mut sheet,
                centre(lw) as i64,
                ly as i64,
                line,
                ts,
                options.text_color,
            );
        }
        next_row(&mut y);
        let mut place = |img: &LinearImage, y: u64| {
            let r = Crop {
                x: centre(img.width as u64),
                y: y as u32,
                width: img.width,
                height: img.height,
            };
            sheet.blit(img, r.x, r.y);
            r
        };
        let image = place(&col.image, y);
        next_row(&mut y);
        let zoom = col.zoomed.as_ref().map(|z| {
            let r = place(z, y);
            next_row(&mut y);
            r
        });
        let heat = col.heat.as_ref().map(|h| {
            let r = place(h, y);
            next_row(&mut y);
            r
        });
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
        layout.columns.push(ColumnLayout {
            x: x as u32,
            width: w as u32,
            label_lines: col.lines.clone(),
            image,
            zoom,
            heat,
        });
        x += w + gap;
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
    Ok((sheet, layout))
}

/// The names of the sheet's rows, in order: none for the labels, then the whole image
/// (shrunk by `shrink`), the crop, the heat map, none for the captions.
fn row_names(options: &SheetOptions, shrink: u32) -> Vec<String> {
    let whole = if shrink > 1 {
        format!("image ÷{shrink}")
    } else {
        "image".to_string()
    };
    let mut names = vec![String::new(), whole.clone()];
    if options.crop.is_some() {
        names.push(format!("crop ×{}", options.zoom));
    }
    if options.reference.is_some() {
        names.push(match options.crop {
            Some(_) => format!("|error| ×{}", options.zoom),
            None => whole.replace("image", "|error|"),
        });
        names.push(String::new());
    }
    names
}

/// Refuses entries and options that cannot make a sheet.
fn check(entries: &[(&str, &LinearImage)], options: &SheetOptions) -> Result<(), SheetError> {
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
    Ok(())
}

/// The heat maps' scale: the option's, or the largest error shown (1 when there is none).
fn heat_scale(entries: &[(&str, &LinearImage)], options: &SheetOptions) -> f32 {
    match (options.reference, options.heat_scale) {
        (_, Some(s)) => s,
        (None, None) => 1.0,
        (Some(reference), None) => {
            let region = |img: &LinearImage| match options.crop {
                Some(c) => img.crop(c.x, c.y, c.width, c.height),
                None => Some(img.clone()),
            };
            let ref_region = region(reference).expect("checked: crop inside every image");
            let mut max = 0.0f32;
            for &(_, image) in entries {
                let shown = region(image).expect("checked: crop inside every image");
                let errors = error_map(&shown, &ref_region).expect("checked: same size");
                max = errors.into_iter().fold(max, f32::max);
            }
            if max > 0.0 { max } else { 1.0 }
        }
    }
}

/// Draws a one-pixel rectangle just outside `crop` (in the image's pixels, shown shrunk by
/// `shrink`), clipped to the image.
fn outline(image: &mut LinearImage, crop: Crop, shrink: u32, color: Rgb) {
    let s = i64::from(shrink.max(1));
    let (x0, y0) = (crop.x as i64 / s - 1, crop.y as i64 / s - 1);
    let (x1, y1) = (
        (crop.x as i64 + crop.width as i64 + s - 1) / s,
        (crop.y as i64 + crop.height as i64 + s - 1) / s,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_break_after_slashes_to_fit() {
        let w = text_width("supersample/", 1);
        assert_eq!(
            wrap_label("supersample/grid:4", w, 1),
            ["supersample/", "grid:4"]
        );
        assert_eq!(wrap_label("point", 1, 1), ["point"]);
        assert_eq!(
            wrap_label("records/k=8", 1000, 1),
            ["records/k=8"],
            "fits on one line"
        );
        assert_eq!(wrap_label("", 10, 1), [""]);
    }

    #[test]
    fn shrinking_averages_blocks_including_ragged_edges() {
        let mut img = LinearImage::black(3, 2);
        img.set(0, 0, Rgb::splat(4.0));
        img.set(2, 1, Rgb::splat(2.0));
        let s = shrink(&img, 2);
        assert_eq!((s.width, s.height), (2, 1));
        assert_eq!(s.get(0, 0), Rgb::splat(1.0));
        assert_eq!(s.get(1, 0), Rgb::splat(1.0));
        assert_eq!(shrink(&img, 1), img);
    }
}
