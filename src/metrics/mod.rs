//! Errors against a reference, in linear light (DESIGN §9): how far a method's image is from
//! the exact one, where (on the edges, which is where Crow's aliasing lives), whether small
//! objects keep their weighted area (energy; Crow Fig. 13: the filtered sum *is* the weighted
//! area), and whether a tessellated surface shows seams.
//!
//! Conventions, all in linear RGB accumulated in `f64`:
//! - **RMSE** is over every channel of every pixel: `sqrt(Σ (a − b)² / 3n)`.
//! - **PSNR** has peak 1: `−20 log10(RMSE)`, `+∞` for identical images (serialized as JSON
//!   `null`, which `serde_json` writes for non-finite floats).
//! - **Max** is the largest channel difference `max |a_c − b_c|`.
//! - **Edge pixels** are the pixels where the *reference* is not flat: some pixel of its 3 × 3
//!   neighbourhood (clipped at the border) differs from it by more than [`EDGE_THRESHOLD`] in
//!   some channel. Over an empty set the stats are all zero (PSNR `+∞`) with `pixels = 0`.
//! - **Energy** is the sum of all channels of all pixels.
//! - **Seam deviation** of a pixel is `max_c |a_c − true_c|`, over a mask of pixels whose
//!   filter footprint lies inside the surface ([`footprint_inside`]).
//! - **SSIM** ([`ssim`]) is Wang et al.'s on luminance.

mod ssim;
pub mod temporal;

pub use ssim::{SSIM_C1, SSIM_C2, SSIM_SIGMA, SSIM_WINDOW, luminance, ssim};

use glam::DVec2;
use serde::Serialize;

use crate::geometry::clip::half_planes;
use crate::imaging::{LinearImage, SizeMismatch};
use crate::scene::Rgb;

/// A 3 × 3 neighbour differing from the pixel by more than this (any channel) makes it an
/// edge pixel.
pub const EDGE_THRESHOLD: f32 = 1e-6;

/// Why a metric could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    #[error(transparent)]
    Size(#[from] SizeMismatch),
    #[error("mask is {mask_width}×{mask_height} but the image is {width}×{height}")]
    MaskSize {
        mask_width: u32,
        mask_height: u32,
        width: u32,
        height: u32,
    },
}

/// A set of pixels of a `width × height` image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PixelMask {
    pub width: u32,
    pub height: u32,
    bits: Vec<bool>,
}

impl PixelMask {
    /// The mask of pixels `(x, y)` for which `inside(x, y)` holds.
    pub fn from_fn(width: u32, height: u32, mut inside: impl FnMut(u32, u32) -> bool) -> Self {
        let mut bits = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                bits.push(inside(x, y));
            }
        }
        Self {
            width,
            height,
            bits,
        }
    }

    /// Whether pixel `(x, y)` is in the mask (false outside the image).
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x < self.width
            && y < self.height
            && self.bits[y as usize * self.width as usize + x as usize]
    }

    /// Number of pixels in the mask.
    pub fn count(&self) -> usize {
        self.bits.iter().filter(|&&b| b).count()
    }

    fn check(&self, image: &LinearImage) -> Result<(), MetricsError> {
        if self.width == image.width && self.height == image.height && image.is_well_formed() {
            Ok(())
        } else {
            Err(MetricsError::MaskSize {
                mask_width: self.width,
                mask_height: self.height,
                width: image.width,
                height: image.height,
            })
        }
    }
}

/// RMSE, PSNR and maximum error over a set of pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Pixels measured.
    pub pixels: usize,
    /// Root-mean-square error over all channels.
    pub rmse: f64,
    /// `−20 log10(rmse)` dB (peak 1); `+∞` when the images agree.
    pub psnr_db: f64,
    /// Largest channel difference.
    pub max_abs: f64,
}

impl ErrorStats {
    fn from_sums(pixels: usize, sum_sq: f64, max_abs: f64) -> Self {
        let rmse = if pixels == 0 {
            0.0
        } else {
            (sum_sq / (3 * pixels) as f64).sqrt()
        };
        Self {
            pixels,
            rmse,
            psnr_db: psnr_from_rmse(rmse),
            max_abs,
        }
    }
}

/// PSNR in dB for peak 1: `−20 log10(rmse)`, `+∞` at 0.
pub fn psnr_from_rmse(rmse: f64) -> f64 {
    if rmse > 0.0 {
        -20.0 * rmse.log10()
    } else {
        f64::INFINITY
    }
}

fn accumulate<'a>(pairs: impl Iterator<Item = (&'a Rgb, &'a Rgb)>) -> ErrorStats {
    let (mut n, mut sum_sq, mut max) = (0usize, 0.0f64, 0.0f64);
    for (a, b) in pairs {
        n += 1;
        for c in 0..3 {
            let d = (a[c] as f64 - b[c] as f64).abs();
            sum_sq += d * d;
            max = max.max(d);
        }
    }
    ErrorStats::from_sums(n, sum_sq, max)
}

/// Errors of `image` against `reference` over every pixel.
pub fn errors(image: &LinearImage, reference: &LinearImage) -> Result<ErrorStats, MetricsError> {
    SizeMismatch::check(image, reference)?;
    Ok(accumulate(image.pixels.iter().zip(&reference.pixels)))
}

/// Errors of `image` against `reference` over the pixels in `mask`.
pub fn errors_masked(
    image: &LinearImage,
    reference: &LinearImage,
    mask: &PixelMask,
) -> Result<ErrorStats, MetricsError> {
    SizeMismatch::check(image, reference)?;
    mask.check(reference)?;
    Ok(accumulate(
        image
            .pixels
            .iter()
            .zip(&reference.pixels)
            .zip(&mask.bits)
            .filter(|(_, inside)| **inside)
            .map(|(pair, _)| pair),
    ))
}

/// The edge pixels of `reference` (see the module docs). A malformed image has none.
pub fn edge_mask(reference: &LinearImage) -> PixelMask {
    let (w, h) = (reference.width, reference.height);
    if !reference.is_well_formed() {
        return PixelMask::from_fn(w, h, |_, _| false);
    }
    PixelMask::from_fn(w, h, |x, y| {
        let c = reference.get(x, y);
        (y.saturating_sub(1)..=(y + 1).min(h - 1)).any(|ny| {
            (x.saturating_sub(1)..=(x + 1).min(w - 1))
                .any(|nx| (reference.get(nx, ny) - c).abs().max_element() > EDGE_THRESHOLD)
        })
    })
}

/// Total intensity of an image against its reference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EnergyDiff {
    /// Sum of all channels of the image.
    pub total: f64,
    /// Sum of all channels of the reference.
    pub reference_total: f64,
    /// `total − reference_total`.
    pub absolute: f64,
    /// `absolute / reference_total`; 0 when both are 0, `±∞` when only the reference is.
    pub relative: f64,
}

fn total(image: &LinearImage) -> f64 {
    image
        .pixels
        .iter()
        .map(|c| c.x as f64 + c.y as f64 + c.z as f64)
        .sum()
}

/// The energy difference of `image` against `reference`.
pub fn energy(image: &LinearImage, reference: &LinearImage) -> Result<EnergyDiff, MetricsError> {
    SizeMismatch::check(image, reference)?;
    let (t, r) = (total(image), total(reference));
    let absolute = t - r;
    let relative = if absolute == 0.0 { 0.0 } else { absolute / r };
    Ok(EnergyDiff {
        total: t,
        reference_total: r,
        absolute,
        relative,
    })
}

/// Deviation from a surface's true colour over a mask of pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SeamStats {
    /// Pixels measured.
    pub pixels: usize,
    /// Largest deviation `max_c |a_c − true_c|` (0 over an empty mask).
    pub max: f64,
    /// Mean deviation (0 over an empty mask).
    pub mean: f64,
}

/// How far the pixels of `image` in `mask` are from `true_color`: for a tessellated plane of
/// one colour, every pixel whose footprint lies inside it should be exactly that colour, and
/// any seam between its polygons shows as deviation.
pub fn seam_deviation(
    image: &LinearImage,
    true_color: Rgb,
    mask: &PixelMask,
) -> Result<SeamStats, MetricsError> {
    mask.check(image)?;
    let (mut n, mut sum, mut max) = (0usize, 0.0f64, 0.0f64);
    for (c, _) in image.pixels.iter().zip(&mask.bits).filter(|(_, m)| **m) {
        let d = (0..3)
            .map(|k| (c[k] as f64 - true_color[k] as f64).abs())
            .fold(0.0, f64::max);
        n += 1;
        sum += d;
        max = max.max(d);
    }
    Ok(SeamStats {
        pixels: n,
        max,
        mean: if n == 0 { 0.0 } else { sum / n as f64 },
    })
}

/// The pixels of a `width × height` image whose filter footprint, the square of half-width
/// `radius` around the pixel centre, lies inside the convex, positive-area (screen-clockwise)
/// `polygon` — so that their filtered value sees only that polygon.
pub fn footprint_inside(width: u32, height: u32, polygon: &[DVec2], radius: f64) -> PixelMask {
    let planes = half_planes(polygon);
    let ok = polygon.len() >= 3 && radius.is_finite() && radius >= 0.0;
    PixelMask::from_fn(width, height, |x, y| {
        let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
        ok && [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .into_iter()
            .all(|(sx, sy)| {
                let corner = c + radius * DVec2::new(sx, sy);
                planes.iter().all(|h| h.eval(corner) <= 0.0)
            })
    })
}

/// Where a seam is measured: the surface's true colour and the pixels to look at.
#[derive(Clone, Copy, Debug)]
pub struct SeamSpec<'a> {
    pub true_color: Rgb,
    pub mask: &'a PixelMask,
}

/// Every metric of an image against its reference, for JSON/CSV output.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorReport {
    /// Over every pixel.
    pub all: ErrorStats,
    /// Over the reference's edge pixels.
    pub edges: ErrorStats,
    /// Total intensity against the reference.
    pub energy: EnergyDiff,
    /// Mean SSIM on luminance; `None` when the image is smaller than the 11 × 11 window.
    pub ssim: Option<f64>,
    /// Seam deviation, when a [`SeamSpec`] was given.
    pub seam: Option<SeamStats>,
}

impl ErrorReport {
    /// Measures `image` against `reference` (and the seam, if `seam` is given).
    pub fn compare(
        image: &LinearImage,
        reference: &LinearImage,
        seam: Option<SeamSpec>,
    ) -> Result<Self, MetricsError> {
        Ok(Self {
            all: errors(image, reference)?,
            edges: errors_masked(image, reference, &edge_mask(reference))?,
            energy: energy(image, reference)?,
            ssim: ssim(image, reference)?,
            seam: seam
                .map(|s| seam_deviation(image, s.true_color, s.mask))
                .transpose()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::clip::rect;
    use glam::Vec3;

    #[test]
    fn one_pixel_off_by_a_tenth() {
        // 4 × 4 grey, one pixel's red off by 0.1: sum of squares 0.01 over 48 channels.
        let reference = LinearImage::filled(4, 4, Vec3::splat(0.5));
        let mut image = reference.clone();
        image.set(2, 1, Vec3::new(0.6, 0.5, 0.5));
        let e = errors(&image, &reference).unwrap();
        let d = (0.6f32 as f64) - 0.5;
        let want = (d * d / 48.0).sqrt();
        assert_eq!(e.pixels, 16);
        assert!((e.rmse - want).abs() < 1e-15, "{} vs {want}", e.rmse);
        assert!((e.psnr_db - (-20.0 * want.log10())).abs() < 1e-12);
        assert!((e.max_abs - d).abs() < 1e-15);
        // The reference is flat, so it has no edge pixels at all.
        let edges = errors_masked(&image, &reference, &edge_mask(&reference)).unwrap();
        assert_eq!(edges.pixels, 0);
        assert_eq!(edges.rmse, 0.0);
    }

    #[test]
    fn identical_images_have_infinite_psnr_and_serialize() {
        let a = LinearImage::filled(12, 12, Vec3::new(0.2, 0.4, 0.6));
        let report = ErrorReport::compare(&a, &a, None).unwrap();
        assert_eq!(report.all.rmse, 0.0);
        assert_eq!(report.all.psnr_db, f64::INFINITY);
        assert_eq!(report.all.max_abs, 0.0);
        assert_eq!(report.energy.absolute, 0.0);
        assert_eq!(report.energy.relative, 0.0);
        assert_eq!(report.ssim, Some(1.0));
        let json = serde_json::to_string(&report).unwrap();
        assert!(json.contains("\"psnr_db\":null"), "{json}");
        // Black against black: energy 0/0 is 0, not NaN.
        let b = LinearImage::black(2, 2);
        assert_eq!(energy(&b, &b).unwrap().relative, 0.0);
        assert_eq!(
            energy(&LinearImage::filled(2, 2, Vec3::ONE), &b)
                .unwrap()
                .relative,
            f64::INFINITY
        );
    }

    #[test]
    fn size_mismatch_is_an_error_not_a_panic() {
        let a = LinearImage::black(3, 2);
        let b = LinearImage::black(2, 3);
        assert!(matches!(errors(&a, &b), Err(MetricsError::Size(_))));
        assert!(matches!(energy(&a, &b), Err(MetricsError::Size(_))));
        assert!(ErrorReport::compare(&a, &b, None).is_err());
        let mut broken = LinearImage::black(3, 2);
        broken.pixels.pop();
        assert!(errors(&broken, &a).is_err());
        assert!(errors(&a, &broken).is_err());
        let mask = PixelMask::from_fn(2, 2, |_, _| true);
        assert!(matches!(
            seam_deviation(&a, Vec3::ZERO, &mask),
            Err(MetricsError::MaskSize { .. })
        ));
        assert!(errors_masked(&a, &a, &mask).is_err());
        assert_eq!(edge_mask(&broken).count(), 0);
    }

    #[test]
    fn edge_pixels_are_the_non_flat_neighbourhoods() {
        // A vertical step between columns 2 and 3 of an 6 × 3 image: columns 2 and 3 are edges.
        let reference = LinearImage {
            width: 6,
            height: 3,
            pixels: (0..18)
                .map(|i| if i % 6 < 3 { Vec3::ZERO } else { Vec3::ONE })
                .collect(),
        };
        let mask = edge_mask(&reference);
        for y in 0..3 {
            for x in 0..6 {
                assert_eq!(mask.contains(x, y), x == 2 || x == 3, "({x}, {y})");
            }
        }
        // Differences at or below the threshold do not count.
        let mut flat = LinearImage::filled(3, 3, Vec3::splat(0.5));
        flat.set(1, 1, Vec3::splat(0.5 + 0.5e-6));
        assert_eq!(edge_mask(&flat).count(), 0);
        flat.set(1, 1, Vec3::new(0.5, 0.5, 0.5 + 4e-6));
        assert_eq!(edge_mask(&flat).count(), 9);
        // Errors on edges only: an error off the edge is not counted there.
        let mut image = reference.clone();
        image.set(0, 0, Vec3::splat(0.25)); // not an edge pixel
        image.set(3, 1, Vec3::new(0.5, 1.0, 1.0)); // an edge pixel
        let e = errors_masked(&image, &reference, &mask).unwrap();
        assert_eq!(e.pixels, 6);
        assert!((e.rmse - (0.25f64 / 18.0).sqrt()).abs() < 1e-15);
        assert_eq!(e.max_abs, 0.5);
    }

    #[test]
    fn energy_counts_every_channel() {
        let reference = LinearImage::filled(2, 2, Vec3::new(0.25, 0.5, 0.25)); // total 4
        let mut image = reference.clone();
        image.set(0, 0, Vec3::new(0.25, 0.5, 0.75)); // +0.5
        let e = energy(&image, &reference).unwrap();
        assert_eq!(e.reference_total, 4.0);
        assert_eq!(e.total, 4.5);
        assert_eq!(e.absolute, 0.5);
        assert_eq!(e.relative, 0.125);
    }

    #[test]
    fn seams_inside_a_plane() {
        // A plane covering [1, 7] × [1, 5] of an 8 × 6 image; with a tent2 footprint (r = 1)
        // only pixels whose centre is at least 1 px inside qualify: centres in [2, 6] × [2, 4],
        // so x in 2..=5, y in 2..=3.
        let plane = rect(1.0, 1.0, 7.0, 5.0);
        let mask = footprint_inside(8, 6, &plane, 1.0);
        for y in 0..6 {
            for x in 0..8 {
                let want = (2..=5).contains(&x) && (2..=3).contains(&y);
                assert_eq!(mask.contains(x, y), want, "({x}, {y})");
            }
        }
        assert_eq!(mask.count(), 8);
        // Box footprint (r = ½): exactly the covered pixels.
        assert_eq!(footprint_inside(8, 6, &plane, 0.5).count(), 24);
        // A crack of 0.3 at one pixel, a 0.1 bump at another: max 0.3, mean 0.4/8.
        let color = Vec3::new(0.2, 0.6, 0.4);
        let mut image = LinearImage::filled(8, 6, color);
        image.set(0, 0, Vec3::ONE); // outside the mask: ignored
        image.set(3, 2, color - Vec3::new(0.0, 0.3, 0.0));
        image.set(4, 2, color + Vec3::new(0.1, 0.0, 0.05));
        let s = seam_deviation(&image, color, &mask).unwrap();
        assert_eq!(s.pixels, 8);
        assert!((s.max - 0.3).abs() < 1e-6, "{}", s.max);
        assert!((s.mean - 0.4 / 8.0).abs() < 1e-7, "{}", s.mean);
        let empty = PixelMask::from_fn(8, 6, |_, _| false);
        assert_eq!(
            seam_deviation(&image, color, &empty).unwrap(),
            SeamStats {
                pixels: 0,
                max: 0.0,
                mean: 0.0
            }
        );
        let report = ErrorReport::compare(
            &image,
            &LinearImage::filled(8, 6, color),
            Some(SeamSpec {
                true_color: color,
                mask: &mask,
            }),
        )
        .unwrap();
        assert_eq!(report.seam, Some(s));
        assert_eq!(report.ssim, None); // 8 × 6 is smaller than the SSIM window
    }
}
