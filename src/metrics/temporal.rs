//! Temporal figures of an animation (DESIGN §9, "Temporal stability"): what a still image
//! cannot show — Crow's "small objects ... may disappear and reappear" (scintillation) and
//! edges that "crawl" as they move.
//!
//! All in linear light, `f64`, frames of one size:
//! - **per-frame error**: RMSE of each frame against its reference frame ([`super::errors`]);
//! - **total intensity** of a frame (sum of every channel of every pixel in a region, by
//!   default the whole image) — Crow Fig. 13: a filtered small object contributes its
//!   weighted area, wherever it sits relative to the pixels;
//! - **flicker**: `|E(t₊₁) − E(t)|`, the frame-to-frame change of the total intensity. For
//!   objects that move without leaving the region (the `small-objects` field, the
//!   `slender-triangle`) the true total is constant, so a prefiltering method's flicker is
//!   zero up to rounding and point sampling's is the intensity of the pixels that light up
//!   and go out;
//! - **crawl**: the error of the apparent position of a horizontal edge. For a bright
//!   rectangle whose top edge is at `y₀` and which reaches past the bottom of the image, the
//!   column sums of the normalized intensity are `H − y₀` for any filter of unit integral
//!   (the footprint of every summed pixel away from the edge sees all or nothing), so
//!   `H − Σ_y c(y)` recovers `y₀` ([`edge_row_position`]); crawl is that minus the true `y₀`;
//! - **temporal error**: RMSE over pixels and channels of `(A(t₊₁) − A(t)) − (R(t₊₁) − R(t))`,
//!   the frame-to-frame difference of the method minus the reference's: zero for a still
//!   scene rendered by any deterministic method, and the part of the motion a method gets
//!   wrong otherwise.

use std::ops::Range;

use crate::imaging::{LinearImage, SizeMismatch};

use super::{MetricsError, PixelMask, errors, luminance};

/// Why a temporal figure could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TemporalError {
    #[error(transparent)]
    Metrics(#[from] MetricsError),
    #[error(transparent)]
    Size(#[from] SizeMismatch),
    #[error("{frames} frames but {reference} reference frames")]
    FrameCount { frames: usize, reference: usize },
}

/// Total intensity (sum of all channels) of `image` over `region` (every pixel if `None`).
pub fn total_intensity(
    image: &LinearImage,
    region: Option<&PixelMask>,
) -> Result<f64, TemporalError> {
    if let Some(m) = region {
        m.check(image)?;
    } else if !image.is_well_formed() {
        SizeMismatch::check(image, image)?;
    }
    let mut sum = 0.0;
    for y in 0..image.height {
        for x in 0..image.width {
            if region.is_none_or(|m| m.contains(x, y)) {
                let c = image.get(x, y);
                sum += c.x as f64 + c.y as f64 + c.z as f64;
            }
        }
    }
    Ok(sum)
}

/// Flicker: `|E(t₊₁) − E(t)|` for each pair of consecutive frames (one fewer than frames).
pub fn flicker(
    frames: &[LinearImage],
    region: Option<&PixelMask>,
) -> Result<Vec<f64>, TemporalError> {
    let totals = frames
        .iter()
        .map(|f| total_intensity(f, region))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(totals.windows(2).map(|w| (w[1] - w[0]).abs()).collect())
}

/// RMSE of each frame against the reference frame at the same index.
pub fn per_frame_error(
    frames: &[LinearImage],
    reference: &[LinearImage],
) -> Result<Vec<f64>, TemporalError> {
    check_lengths(frames, reference)?;
    frames
        .iter()
        .zip(reference)
        .map(|(a, r)| Ok(errors(a, r)?.rmse))
        .collect()
}

/// Temporal error per step: RMSE of the method's frame-to-frame difference minus the
/// reference's.
pub fn temporal_error(
    frames: &[LinearImage],
    reference: &[LinearImage],
) -> Result<Vec<f64>, TemporalError> {
    check_lengths(frames, reference)?;
    for (a, r) in frames.iter().zip(reference) {
        SizeMismatch::check(a, r)?;
        SizeMismatch::check(a, &frames[0])?;
    }
    Ok((1..frames.len())
        .map(|t| {
            let mut sum = 0.0f64;
            let n = frames[t].pixels.len();
            for i in 0..n {
                let d = (frames[t].pixels[i] - frames[t - 1].pixels[i])
                    - (reference[t].pixels[i] - reference[t - 1].pixels[i]);
                sum += (0..3).map(|c| (d[c] as f64).powi(2)).sum::<f64>();
            }
            if n == 0 {
                0.0
            } else {
                (sum / (3 * n) as f64).sqrt()
            }
        })
        .collect())
}

fn check_lengths(frames: &[LinearImage], reference: &[LinearImage]) -> Result<(), TemporalError> {
    if frames.len() == reference.len() {
        Ok(())
    } else {
        Err(TemporalError::FrameCount {
            frames: frames.len(),
            reference: reference.len(),
        })
    }
}

/// The apparent top edge `y₀` of a bright rectangle over `columns` that reaches past the
/// bottom of the image: `H − Σ_y c(y)` with `c(y)` the mean over `columns` of
/// `(L − background) / (foreground − background)`, `L` the luminance. `None` when the columns
/// are empty or outside the image, or foreground equals background.
pub fn edge_row_position(
    image: &LinearImage,
    columns: Range<u32>,
    background: f64,
    foreground: f64,
) -> Option<f64> {
    if !image.is_well_formed()
        || columns.is_empty()
        || columns.end > image.width
        || foreground == background
    {
        return None;
    }
    let n = f64::from(columns.end - columns.start);
    let mut covered = 0.0;
    for y in 0..image.height {
        let row: f64 = columns.clone().map(|x| luminance(image.get(x, y))).sum();
        covered += (row / n - background) / (foreground - background);
    }
    Some(f64::from(image.height) - covered)
}

/// Crawl per frame: [`edge_row_position`] minus the true top `truth[t]`.
pub fn crawl(
    frames: &[LinearImage],
    columns: Range<u32>,
    background: f64,
    foreground: f64,
    truth: &[f64],
) -> Option<Vec<f64>> {
    if frames.len() != truth.len() {
        return None;
    }
    frames
        .iter()
        .zip(truth)
        .map(|(f, &y0)| {
            edge_row_position(f, columns.clone(), background, foreground).map(|y| y - y0)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn totals_and_flicker_by_hand() {
        let a = LinearImage::filled(2, 2, Vec3::splat(0.25)); // total 3
        let mut b = a.clone();
        b.set(0, 0, Vec3::new(1.25, 0.25, 0.25)); // total 4
        assert_eq!(total_intensity(&a, None).unwrap(), 3.0);
        assert_eq!(
            flicker(&[a.clone(), b.clone(), a.clone()], None).unwrap(),
            [1.0, 1.0]
        );
        let mask = PixelMask::from_fn(2, 2, |x, _| x == 1);
        assert_eq!(
            flicker(&[a.clone(), b.clone()], Some(&mask)).unwrap(),
            [0.0]
        );
        assert!(flicker(&[LinearImage::black(3, 3)], Some(&mask)).is_err());
    }

    #[test]
    fn temporal_error_is_the_difference_of_differences() {
        let r0 = LinearImage::black(1, 1);
        let r1 = LinearImage::filled(1, 1, Vec3::splat(0.5));
        // The method moves by 0.75 where the reference moves by 0.5: error 0.25.
        let a1 = LinearImage::filled(1, 1, Vec3::splat(0.75));
        let e = temporal_error(&[r0.clone(), a1], &[r0.clone(), r1.clone()]).unwrap();
        assert!((e[0] - 0.25).abs() < 1e-7, "{e:?}");
        // Offset by a constant: per-frame error, but no temporal error.
        let off = |i: &LinearImage| LinearImage {
            pixels: i.pixels.iter().map(|c| *c + Vec3::splat(0.1)).collect(),
            ..i.clone()
        };
        let frames = [off(&r0), off(&r1)];
        let refs = [r0, r1];
        assert!(temporal_error(&frames, &refs).unwrap()[0] < 1e-7);
        assert!((per_frame_error(&frames, &refs).unwrap()[1] - 0.1).abs() < 1e-6);
        assert!(temporal_error(&frames, &refs[..1]).is_err());
    }

    #[test]
    fn edge_position_from_column_sums() {
        // 4 × 8, rows 0–4 black, row 5 half covered, rows 6–7 white: top at y = 5.5.
        let mut img = LinearImage::black(4, 8);
        for x in 0..4 {
            img.set(x, 5, Vec3::splat(0.5));
            for y in 6..8 {
                img.set(x, y, Vec3::ONE);
            }
        }
        let y = edge_row_position(&img, 0..4, 0.0, 1.0).unwrap();
        assert!((y - 5.5).abs() < 1e-6, "{y}");
        assert!(edge_row_position(&img, 2..2, 0.0, 1.0).is_none());
        assert!(edge_row_position(&img, 0..5, 0.0, 1.0).is_none());
        let c = crawl(&[img], 0..4, 0.0, 1.0, &[5.25]).unwrap();
        assert!((c[0] - 0.25).abs() < 1e-6);
    }
}
