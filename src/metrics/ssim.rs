//! Structural similarity (Wang, Bovik, Sheikh & Simoncelli 2004), as their reference
//! implementation computes it: an 11 × 11 Gaussian window of `σ = 1.5` (normalized to sum 1),
//! `C1 = (0.01 L)²`, `C2 = (0.03 L)²` with `L = 1`, local means, variances and covariance at
//! every window position that lies wholly inside the image ("valid" filtering), and the mean of
//! the SSIM map. It is computed on the luminance `Y = 0.2126 R + 0.7152 G + 0.0722 B` of the
//! linear colours (Rec. 709), clamped to `[0, 1]` (Mitchell's overshoot would leave it).
//! Images smaller than the window have no valid window: the result is then `None`.
//!
//! The Gaussian window is separable, so the local moments are two 1-D passes; a direct 2-D
//! twin in the tests checks them.

use super::MetricsError;
use crate::imaging::{LinearImage, SizeMismatch};
use crate::scene::Rgb;

/// Window side, pixels.
pub const SSIM_WINDOW: usize = 11;
/// Window standard deviation, pixels.
pub const SSIM_SIGMA: f64 = 1.5;
/// `(K1 L)²` with `K1 = 0.01`, `L = 1`.
pub const SSIM_C1: f64 = 0.01 * 0.01;
/// `(K2 L)²` with `K2 = 0.03`, `L = 1`.
pub const SSIM_C2: f64 = 0.03 * 0.03;

/// Rec. 709 luminance of a linear colour, clamped to `[0, 1]` (NaN becomes 0).
pub fn luminance(c: Rgb) -> f64 {
    let y = 0.2126 * c.x as f64 + 0.7152 * c.y as f64 + 0.0722 * c.z as f64;
    if y.is_nan() { 0.0 } else { y.clamp(0.0, 1.0) }
}

/// The normalized 1-D Gaussian weights of the window.
fn window_weights() -> [f64; SSIM_WINDOW] {
    let half = (SSIM_WINDOW / 2) as f64;
    let mut w = [0.0; SSIM_WINDOW];
    for (k, v) in w.iter_mut().enumerate() {
        let d = k as f64 - half;
        *v = (-d * d / (2.0 * SSIM_SIGMA * SSIM_SIGMA)).exp();
    }
    let sum: f64 = w.iter().sum();
    w.map(|v| v / sum)
}

/// SSIM of one window from its moments.
fn ssim_of(mx: f64, my: f64, xx: f64, yy: f64, xy: f64) -> f64 {
    let (vx, vy, cov) = (xx - mx * mx, yy - my * my, xy - mx * my);
    ((2.0 * mx * my + SSIM_C1) * (2.0 * cov + SSIM_C2))
        / ((mx * mx + my * my + SSIM_C1) * (vx + vy + SSIM_C2))
}

/// Mean SSIM of `image` against `reference` (symmetric in the two), or `None` when either side
/// is smaller than the 11 × 11 window.
pub fn ssim(image: &LinearImage, reference: &LinearImage) -> Result<Option<f64>, MetricsError> {
    SizeMismatch::check(image, reference)?;
    let (w, h) = (image.width as usize, image.height as usize);
    if w < SSIM_WINDOW || h < SSIM_WINDOW {
        return Ok(None);
    }
    let x: Vec<f64> = image.pixels.iter().map(|&c| luminance(c)).collect();
    let y: Vec<f64> = reference.pixels.iter().map(|&c| luminance(c)).collect();
    let weights = window_weights();
    let (vw, vh) = (w - SSIM_WINDOW + 1, h - SSIM_WINDOW + 1);

    // Horizontal pass: five moments at every valid column of every row.
    let mut rows = vec![[0.0f64; 5]; vw * h];
    for r in 0..h {
        for c in 0..vw {
            let mut m = [0.0; 5];
            // Products before weighting, so that swapped or equal images give bit-identical
            // moments: SSIM is then exactly symmetric, and exactly 1 for equal images.
            for (k, &wk) in weights.iter().enumerate() {
                let i = r * w + c + k;
                let (a, b) = (x[i], y[i]);
                m[0] += wk * a;
                m[1] += wk * b;
                m[2] += wk * (a * a);
                m[3] += wk * (b * b);
                m[4] += wk * (a * b);
            }
            rows[r * vw + c] = m;
        }
    }
    // Vertical pass and the mean of the SSIM map.
    let mut sum = 0.0;
    for r in 0..vh {
        for c in 0..vw {
            let mut m = [0.0; 5];
            for (k, &wk) in weights.iter().enumerate() {
                let row = &rows[(r + k) * vw + c];
                for (acc, v) in m.iter_mut().zip(row) {
                    *acc += wk * v;
                }
            }
            sum += ssim_of(m[0], m[1], m[2], m[3], m[4]);
        }
    }
    Ok(Some(sum / (vw * vh) as f64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The naive twin: every window summed directly in 2-D.
    fn ssim_direct(a: &LinearImage, b: &LinearImage) -> f64 {
        let wts = window_weights();
        let (w, h) = (a.width as usize, a.height as usize);
        let mut sum = 0.0;
        let mut n = 0;
        for r in 0..=h - SSIM_WINDOW {
            for c in 0..=w - SSIM_WINDOW {
                let mut m = [0.0; 5];
                for i in 0..SSIM_WINDOW {
                    for j in 0..SSIM_WINDOW {
                        let wt = wts[i] * wts[j];
                        let p = a.get((c + j) as u32, (r + i) as u32);
                        let q = b.get((c + j) as u32, (r + i) as u32);
                        let (x, y) = (luminance(p), luminance(q));
                        m[0] += wt * x;
                        m[1] += wt * y;
                        m[2] += wt * (x * x);
                        m[3] += wt * (y * y);
                        m[4] += wt * (x * y);
                    }
                }
                sum += ssim_of(m[0], m[1], m[2], m[3], m[4]);
                n += 1;
            }
        }
        sum / n as f64
    }

    /// A deterministic test picture: a smooth gradient, a disc and some texture.
    fn pattern(w: u32, h: u32) -> LinearImage {
        let mut img = LinearImage::black(w, h);
        for y in 0..h {
            for x in 0..w {
                let (fx, fy) = (x as f32 / w as f32, y as f32 / h as f32);
                let disc = ((fx - 0.5).powi(2) + (fy - 0.5).powi(2) < 0.08) as u8 as f32;
                let tex = ((x * 7 + y * 13) % 5) as f32 / 20.0;
                img.set(
                    x,
                    y,
                    Vec3::new(0.3 * fx + 0.5 * disc + tex, 0.2 + 0.4 * fy, tex),
                );
            }
        }
        img
    }

    /// Adds deterministic pseudo-random noise of amplitude `amp` to every channel.
    fn noisy(img: &LinearImage, amp: f32) -> LinearImage {
        let mut state: u32 = 12345;
        let mut out = img.clone();
        for p in &mut out.pixels {
            let mut next = || {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (state >> 8) as f32 / (1u32 << 24) as f32 - 0.5
            };
            *p += Vec3::new(next(), next(), next()) * (2.0 * amp);
        }
        out
    }

    /// A 3 × 3 box blur (borders clamped).
    fn blurred(img: &LinearImage) -> LinearImage {
        let mut out = img.clone();
        for y in 0..img.height {
            for x in 0..img.width {
                let mut acc = Vec3::ZERO;
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let nx = (x as i64 + dx).clamp(0, img.width as i64 - 1) as u32;
                        let ny = (y as i64 + dy).clamp(0, img.height as i64 - 1) as u32;
                        acc += img.get(nx, ny);
                    }
                }
                out.set(x, y, acc / 9.0);
            }
        }
        out
    }

    #[test]
    fn window_is_the_normalized_gaussian() {
        let w = window_weights();
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert_eq!(w[0], w[10]);
        assert!((w[4] / w[5] - (-1.0 / 4.5f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn identical_images_score_one() {
        let a = pattern(32, 24);
        assert_eq!(ssim(&a, &a).unwrap(), Some(1.0));
        let flat = LinearImage::filled(11, 11, Vec3::splat(0.3));
        assert_eq!(ssim(&flat, &flat).unwrap(), Some(1.0));
    }

    #[test]
    fn flat_images_match_the_closed_form() {
        // Flat x = a, y = b: σ = 0, so SSIM = (2ab + C1) / (a² + b² + C1) exactly.
        let (a, b) = (0.2f64, 0.6f64);
        let x = LinearImage::filled(15, 13, Vec3::splat(a as f32));
        let y = LinearImage::filled(15, 13, Vec3::splat(b as f32));
        let (a, b) = (luminance(x.pixels[0]), luminance(y.pixels[0]));
        let want = (2.0 * a * b + SSIM_C1) / (a * a + b * b + SSIM_C1);
        let got = ssim(&x, &y).unwrap().unwrap();
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }

    #[test]
    fn inverted_contrast_scores_negative() {
        let a = pattern(24, 24);
        let inv = LinearImage {
            pixels: a.pixels.iter().map(|&c| Vec3::ONE - c).collect(),
            ..a.clone()
        };
        assert!(ssim(&a, &inv).unwrap().unwrap() < 0.0);
    }

    #[test]
    fn degradations_lower_it_and_it_is_symmetric() {
        let a = pattern(40, 32);
        let s_small = ssim(&noisy(&a, 0.02), &a).unwrap().unwrap();
        let s_large = ssim(&noisy(&a, 0.1), &a).unwrap().unwrap();
        let s_blur = ssim(&blurred(&a), &a).unwrap().unwrap();
        println!("ssim: noise 0.02 {s_small:.4}, noise 0.1 {s_large:.4}, blur {s_blur:.4}");
        assert!(s_small < 1.0 && s_large < s_small, "{s_small} {s_large}");
        assert!(s_blur < 1.0);
        for b in [noisy(&a, 0.05), blurred(&a)] {
            assert_eq!(ssim(&a, &b).unwrap(), ssim(&b, &a).unwrap());
        }
    }

    #[test]
    fn separable_passes_match_the_direct_windows() {
        let a = pattern(23, 17);
        let b = noisy(&blurred(&a), 0.05);
        let fast = ssim(&a, &b).unwrap().unwrap();
        let slow = ssim_direct(&a, &b);
        assert!((fast - slow).abs() < 1e-12, "{fast} vs {slow}");
    }

    #[test]
    fn small_or_mismatched_images() {
        let a = LinearImage::black(10, 40);
        assert_eq!(ssim(&a, &a).unwrap(), None);
        assert!(ssim(&a, &LinearImage::black(40, 10)).is_err());
    }
}
