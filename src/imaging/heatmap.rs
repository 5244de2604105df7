//! Error heat maps (DESIGN §9): where a method departs from the reference, as a picture to
//! sit under each image of a contact sheet (Crow Fig. 14 compares tilers by eye; the map shows
//! the same differences at a stated scale).
//!
//! The per-pixel error is the **largest channel difference** `max_c |a_c − b_c|` in linear
//! light (so a pure-red error counts as much as a grey one, unlike luminance). It is mapped
//! linearly onto the viridis ramp, perceptually uniform and monotone in lightness: error 0 is
//! the ramp's dark violet, errors at or above `full_scale` its yellow. The ramp's control
//! colours are sRGB-encoded values (matplotlib's viridis, CC0, sampled at eight points);
//! interpolation happens in that encoded space, and the result is decoded to linear light, so
//! writing the map through the sRGB curve reproduces the ramp.

use super::encode::TransferCurve;
use super::{LinearImage, SizeMismatch};
use crate::scene::Rgb;

/// Viridis at `t = k/7`, sRGB-encoded 8-bit.
const VIRIDIS: [[u8; 3]; 8] = [
    [68, 1, 84],
    [70, 50, 127],
    [54, 92, 141],
    [39, 127, 143],
    [31, 162, 136],
    [74, 194, 110],
    [160, 219, 57],
    [254, 232, 37],
];

/// The linear colour of the ramp at `t` (clamped to `[0, 1]`; NaN maps to 0).
pub fn ramp(t: f32) -> Rgb {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let pos = t * (VIRIDIS.len() - 1) as f32;
    let k = (pos.floor() as usize).min(VIRIDIS.len() - 2);
    let f = pos - k as f32;
    let channel = |c: usize| {
        let a = VIRIDIS[k][c] as f32 / 255.0;
        let b = VIRIDIS[k + 1][c] as f32 / 255.0;
        TransferCurve::Srgb.decode(a + (b - a) * f)
    };
    Rgb::new(channel(0), channel(1), channel(2))
}

/// The per-pixel error `max_c |a_c − b_c|`, row-major.
pub fn error_map(image: &LinearImage, reference: &LinearImage) -> Result<Vec<f32>, SizeMismatch> {
    SizeMismatch::check(image, reference)?;
    Ok(image
        .pixels
        .iter()
        .zip(&reference.pixels)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .collect())
}

/// A heat map of `image` against `reference`: error `e` shown as `ramp(e / full_scale)`, so
/// the ramp's top colour means an error of `full_scale` or more. A `full_scale` that is not
/// finite and positive is replaced by 1.
pub fn heatmap(
    image: &LinearImage,
    reference: &LinearImage,
    full_scale: f32,
) -> Result<LinearImage, SizeMismatch> {
    let errors = error_map(image, reference)?;
    let scale = if full_scale.is_finite() && full_scale > 0.0 {
        full_scale
    } else {
        1.0
    };
    Ok(LinearImage {
        width: image.width,
        height: image.height,
        pixels: errors.iter().map(|&e| ramp(e / scale)).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn ramp_ends_are_viridis_ends_and_lightness_rises() {
        let s = TransferCurve::Srgb;
        assert_eq!(s.to_u8(ramp(0.0).x), 68);
        assert_eq!(s.to_u8(ramp(0.0).z), 84);
        assert_eq!(s.to_u8(ramp(1.0).x), 254);
        assert_eq!(s.to_u8(ramp(1.0).y), 232);
        assert_eq!(ramp(-1.0), ramp(0.0));
        assert_eq!(ramp(5.0), ramp(1.0));
        assert_eq!(ramp(f32::NAN), ramp(0.0));
        let lum = |c: Rgb| 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
        let mut prev = -1.0;
        for k in 0..=100 {
            let l = lum(ramp(k as f32 / 100.0));
            assert!(l > prev, "luminance falls at t = {}", k as f32 / 100.0);
            prev = l;
        }
    }

    #[test]
    fn heatmap_uses_the_largest_channel_difference_and_the_scale() {
        let reference = LinearImage::filled(3, 1, Vec3::splat(0.5));
        let mut image = reference.clone();
        image.set(1, 0, Vec3::new(0.5, 0.45, 0.5)); // error 0.05
        image.set(2, 0, Vec3::new(0.9, 0.5, 0.2)); // error max(0.4, 0.3) = 0.4
        let errors = error_map(&image, &reference).unwrap();
        assert_eq!(errors[0], 0.0);
        assert!((errors[1] - 0.05).abs() < 1e-7);
        assert!((errors[2] - 0.4).abs() < 1e-7);
        let map = heatmap(&image, &reference, 0.1).unwrap();
        assert_eq!(map.get(0, 0), ramp(0.0));
        assert!((map.get(1, 0) - ramp(0.5)).abs().max_element() < 1e-5);
        assert_eq!(map.get(2, 0), ramp(1.0)); // saturates above full scale
        assert!(heatmap(&image, &LinearImage::black(2, 1), 0.1).is_err());
        // A nonsensical scale falls back to 1.
        let fallback = heatmap(&image, &reference, 0.0).unwrap();
        assert!((fallback.get(2, 0) - ramp(0.4)).abs().max_element() < 1e-5);
    }
}
