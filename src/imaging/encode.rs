//! Writing and reading [`LinearImage`]s (DESIGN §1, §2): `.png` as 8-bit RGB through a
//! transfer curve, `.exr` as linear `f32` RGB, chosen by the file's extension.
//!
//! The transfer curve is Crow's "calibration function": all filtering happens in linear light,
//! and only the 8-bit file is encoded, so that a 50 % covered edge pixel is displayed at half
//! the intensity and edges do not look ropey. The default is the exact piecewise sRGB curve of
//! IEC 61966-2-1; a pure power law and the identity are there to show what the wrong curve does
//! to the test pattern. Encoding clamps to `[0, 1]` (Mitchell's negative lobes can overshoot)
//! and rounds to the nearest 8-bit step; NaN encodes as 0. EXR keeps every `f32` exactly,
//! negative and above-one values included.

use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

use glam::Vec3;
use image::{DynamicImage, ImageBuffer, Rgb32FImage, RgbImage};

use super::LinearImage;
use crate::output::AtomicFile;

/// A display transfer curve: linear intensity in `[0, 1]` to encoded value in `[0, 1]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum TransferCurve {
    /// IEC 61966-2-1 sRGB: `12.92·c` below `0.0031308`, else `1.055·c^(1/2.4) − 0.055`.
    #[default]
    Srgb,
    /// A pure power law: encoded = `c^(1/γ)`. `γ` must be finite and positive.
    Gamma(f32),
    /// No curve: encoded = linear (what a naive writer does).
    Linear,
}

impl std::str::FromStr for TransferCurve {
    type Err = String;
    /// `srgb`, `linear` or `gamma:G` (e.g. `gamma:2.2`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let curve = match s {
            "srgb" => TransferCurve::Srgb,
            "linear" => TransferCurve::Linear,
            _ => match s.strip_prefix("gamma:").map(str::parse::<f32>) {
                Some(Ok(g)) => TransferCurve::Gamma(g),
                _ => {
                    return Err(format!(
                        "unknown transfer curve `{s}` (expected srgb, linear or gamma:G)"
                    ));
                }
            },
        };
        if curve.is_valid() {
            Ok(curve)
        } else {
            Err(format!(
                "transfer curve `{s}`: gamma must be finite and positive"
            ))
        }
    }
}

impl std::fmt::Display for TransferCurve {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TransferCurve::Srgb => f.write_str("srgb"),
            TransferCurve::Linear => f.write_str("linear"),
            TransferCurve::Gamma(g) => write!(f, "gamma:{g}"),
        }
    }
}

impl TransferCurve {
    /// Encodes a linear value, clamped to `[0, 1]` first (NaN becomes 0).
    pub fn encode(self, linear: f32) -> f32 {
        let c = clamp_unit(linear) as f64;
        let v = match self {
            TransferCurve::Srgb => {
                if c <= 0.003_130_8 {
                    12.92 * c
                } else {
                    1.055 * c.powf(1.0 / 2.4) - 0.055
                }
            }
            TransferCurve::Gamma(g) => c.powf(1.0 / g as f64),
            TransferCurve::Linear => c,
        };
        v as f32
    }

    /// Decodes an encoded value in `[0, 1]` (clamped first) back to linear.
    pub fn decode(self, encoded: f32) -> f32 {
        let v = clamp_unit(encoded) as f64;
        let c = match self {
            TransferCurve::Srgb => {
                if v <= 0.040_45 {
                    v / 12.92
                } else {
                    ((v + 0.055) / 1.055).powf(2.4)
                }
            }
            TransferCurve::Gamma(g) => v.powf(g as f64),
            TransferCurve::Linear => v,
        };
        c as f32
    }

    /// The 8-bit code of a linear value: `round(255 · encode(c))`.
    pub fn to_u8(self, linear: f32) -> u8 {
        // encode() is in [0, 1], so the rounded product is in [0, 255].
        (self.encode(linear) * 255.0).round() as u8
    }

    /// The linear value of an 8-bit code.
    pub fn from_u8(self, code: u8) -> f32 {
        self.decode(code as f32 / 255.0)
    }

    /// True when the curve can encode: a gamma must be finite and positive.
    pub fn is_valid(self) -> bool {
        match self {
            TransferCurve::Gamma(g) => g.is_finite() && g > 0.0,
            TransferCurve::Srgb | TransferCurve::Linear => true,
        }
    }
}

fn clamp_unit(x: f32) -> f32 {
    if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) }
}

/// Why an image could not be written or read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The extension is neither `.png` nor `.exr` (case-insensitive).
    #[error("{path}: unknown image extension (expected .png or .exr)")]
    UnknownExtension { path: PathBuf },
    /// The image's pixel buffer does not hold `width × height` pixels, or is empty.
    #[error("{path}: image of {width}×{height} has {pixels} pixels")]
    BadBuffer {
        path: PathBuf,
        width: u32,
        height: u32,
        pixels: usize,
    },
    /// A transfer curve that cannot encode (gamma not finite and positive).
    #[error("{path}: invalid transfer curve {curve:?}")]
    BadCurve { path: PathBuf, curve: TransferCurve },
    /// The file could not be opened, created or read.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The encoder failed.
    #[error("{path}: cannot encode: {source}")]
    Encode {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
    /// The file is not a decodable image of the format its extension names.
    #[error("{path}: cannot decode: {source}")]
    Decode {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
}

/// The extensions [`write_image`] knows, lower case: `.png` and `.exr`.
pub const IMAGE_EXTENSIONS: &[&str] = &["png", "exr"];

/// File formats, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Png,
    Exr,
}

fn format_of(path: &Path) -> Result<Format, ImageError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => Ok(Format::Png),
        Some("exr") => Ok(Format::Exr),
        _ => Err(ImageError::UnknownExtension {
            path: path.to_path_buf(),
        }),
    }
}

/// Converts to 8-bit RGB through `curve`. The buffer must hold `width × height` pixels.
pub fn to_rgb8(image: &LinearImage, curve: TransferCurve) -> Option<RgbImage> {
    let raw = image
        .pixels
        .iter()
        .flat_map(|c| [c.x, c.y, c.z])
        .map(|v| curve.to_u8(v))
        .collect();
    ImageBuffer::from_raw(image.width, image.height, raw)
}

/// Converts 8-bit RGB back to linear through the inverse of `curve`.
pub fn from_rgb8(image: &RgbImage, curve: TransferCurve) -> LinearImage {
    // Decode through a 256-entry table: one `powf` per code, not per channel.
    let lut: Vec<f32> = (0..=255u8).map(|v| curve.from_u8(v)).collect();
    LinearImage {
        width: image.width(),
        height: image.height(),
        pixels: image
            .pixels()
            .map(|p| Vec3::new(lut[p[0] as usize], lut[p[1] as usize], lut[p[2] as usize]))
            .collect(),
    }
}

/// Converts to linear `f32` RGB, unchanged.
pub fn to_rgb32f(image: &LinearImage) -> Option<Rgb32FImage> {
    let raw = image.pixels.iter().flat_map(|c| [c.x, c.y, c.z]).collect();
    ImageBuffer::from_raw(image.width, image.height, raw)
}

/// Writes `image` to `path`, the format chosen by the extension: `.png` through the sRGB
/// curve, `.exr` linear. The file is written whole or not at all ([`AtomicFile`]).
pub fn write_image(image: &LinearImage, path: impl AsRef<Path>) -> Result<(), ImageError> {
    write_image_with(image, path, TransferCurve::Srgb)
}

/// Writes `image` to `path`; `curve` applies to `.png` only (EXR is always linear). The file
/// is written whole or not at all ([`AtomicFile`]).
pub fn write_image_with(
    image: &LinearImage,
    path: impl AsRef<Path>,
    curve: TransferCurve,
) -> Result<(), ImageError> {
    let path = path.as_ref();
    stage_image(image, path, curve)?
        .commit()
        .map_err(|source| ImageError::Io {
            path: path.to_path_buf(),
            source,
        })
}

/// Encodes `image` into an uncommitted [`AtomicFile`] for `path`: the caller commits it, with
/// other outputs of the same command, once every one of them is written.
pub fn stage_image(
    image: &LinearImage,
    path: impl AsRef<Path>,
    curve: TransferCurve,
) -> Result<AtomicFile, ImageError> {
    let path = path.as_ref();
    let format = format_of(path)?;
    let bad_buffer = || ImageError::BadBuffer {
        path: path.to_path_buf(),
        width: image.width,
        height: image.height,
        pixels: image.pixels.len(),
    };
    if image.width == 0 || image.height == 0 {
        return Err(bad_buffer());
    }
    let dynamic = match format {
        Format::Png => {
            if !curve.is_valid() {
                return Err(ImageError::BadCurve {
                    path: path.to_path_buf(),
                    curve,
                });
            }
            DynamicImage::ImageRgb8(to_rgb8(image, curve).ok_or_else(bad_buffer)?)
        }
        Format::Exr => DynamicImage::ImageRgb32F(to_rgb32f(image).ok_or_else(bad_buffer)?),
    };
    let io_error = |source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut file = AtomicFile::create(path).map_err(io_error)?;
    let image_format = match format {
        Format::Png => image::ImageFormat::Png,
        Format::Exr => image::ImageFormat::OpenExr,
    };
    let mut out = Recorded {
        inner: &mut file,
        error: None,
    };
    let encoded = dynamic.write_to(&mut out, image_format);
    // The encoders wrap the writer's I/O errors in their own (the EXR encoder even calls a
    // full disk a "decoding" error); the writer's own error says what happened.
    if let Some(source) = out.error {
        return Err(io_error(source));
    }
    encoded.map_err(|source| encode_error(path, source))?;
    file.finish().map_err(io_error)?;
    Ok(file)
}

/// A writer that keeps the first I/O error of the writer it wraps.
struct Recorded<'a, W> {
    inner: &'a mut W,
    error: Option<std::io::Error>,
}

impl<W> Recorded<'_, W> {
    fn keep<T>(&mut self, result: std::io::Result<T>) -> std::io::Result<T> {
        result.map_err(|e| {
            let kind = e.kind();
            self.error.get_or_insert(e);
            std::io::Error::from(kind)
        })
    }
}

impl<W: Write> Write for Recorded<'_, W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let r = self.inner.write(buf);
        self.keep(r)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        let r = self.inner.flush();
        self.keep(r)
    }
}

impl<W: Seek> Seek for Recorded<'_, W> {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        let r = self.inner.seek(pos);
        self.keep(r)
    }
}

fn encode_error(path: &Path, source: image::ImageError) -> ImageError {
    match source {
        image::ImageError::IoError(source) => ImageError::Io {
            path: path.to_path_buf(),
            source,
        },
        source => ImageError::Encode {
            path: path.to_path_buf(),
            source,
        },
    }
}

/// Reads a `.png` (decoded through the inverse sRGB curve) or `.exr` (linear) file.
pub fn read_image(path: impl AsRef<Path>) -> Result<LinearImage, ImageError> {
    read_image_with(path, TransferCurve::Srgb)
}

/// Reads a `.png` (decoded through the inverse of `curve`) or `.exr` (linear) file. Alpha, if
/// present, is dropped; 16-bit PNGs are decoded at full precision.
pub fn read_image_with(
    path: impl AsRef<Path>,
    curve: TransferCurve,
) -> Result<LinearImage, ImageError> {
    let path = path.as_ref();
    let format = format_of(path)?;
    if format == Format::Png && !curve.is_valid() {
        return Err(ImageError::BadCurve {
            path: path.to_path_buf(),
            curve,
        });
    }
    let reader = image::ImageReader::open(path).map_err(|source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let reader = reader
        .with_guessed_format()
        .map_err(|source| ImageError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    // The file's own signature decides the decoder; it must agree with the extension.
    let expected = match format {
        Format::Png => image::ImageFormat::Png,
        Format::Exr => image::ImageFormat::OpenExr,
    };
    if reader.format() != Some(expected) {
        return Err(ImageError::Decode {
            path: path.to_path_buf(),
            source: image::ImageError::Unsupported(
                image::error::UnsupportedError::from_format_and_kind(
                    image::error::ImageFormatHint::Exact(expected),
                    image::error::UnsupportedErrorKind::GenericFeature(
                        "file contents do not match the extension".into(),
                    ),
                ),
            ),
        });
    }
    let decoded = reader.decode().map_err(|source| match source {
        image::ImageError::IoError(source) => ImageError::Io {
            path: path.to_path_buf(),
            source,
        },
        source => ImageError::Decode {
            path: path.to_path_buf(),
            source,
        },
    })?;
    Ok(match format {
        Format::Png => match decoded {
            DynamicImage::ImageRgb8(_)
            | DynamicImage::ImageRgba8(_)
            | DynamicImage::ImageLuma8(_)
            | DynamicImage::ImageLumaA8(_) => from_rgb8(&decoded.into_rgb8(), curve),
            wide => {
                let rgb = wide.into_rgb16();
                LinearImage {
                    width: rgb.width(),
                    height: rgb.height(),
                    pixels: rgb
                        .pixels()
                        .map(|p| {
                            let d = |v: u16| curve.decode(v as f32 / 65535.0);
                            Vec3::new(d(p[0]), d(p[1]), d(p[2]))
                        })
                        .collect(),
                }
            }
        },
        Format::Exr => {
            let rgb = decoded.into_rgb32f();
            LinearImage {
                width: rgb.width(),
                height: rgb.height(),
                pixels: rgb.pixels().map(|p| Vec3::new(p[0], p[1], p[2])).collect(),
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_parse_and_print() {
        for s in ["srgb", "linear", "gamma:2.2"] {
            assert_eq!(s.parse::<TransferCurve>().unwrap().to_string(), s);
        }
        assert!("gamma:-1".parse::<TransferCurve>().is_err());
        assert!("rec709".parse::<TransferCurve>().is_err());
    }

    #[test]
    fn srgb_matches_the_standard_at_known_points() {
        let s = TransferCurve::Srgb;
        assert_eq!(s.encode(0.0), 0.0);
        assert_eq!(s.encode(1.0), 1.0);
        // The linear segment ends at 0.0031308 → 12.92 · 0.0031308 = 0.040449936.
        assert!((s.encode(0.003_130_8) - 0.040_449_936).abs() < 1e-7);
        // 1.055 · 0.5^(1/2.4) − 0.055 = 0.735356983…
        assert!((s.encode(0.5) - 0.735_357).abs() < 1e-6);
        assert!((s.decode(0.735_357) - 0.5).abs() < 1e-6);
        // The two branches meet (continuity at the break).
        let below = s.encode(0.003_130_8 - 1e-7);
        let above = s.encode(0.003_130_8 + 1e-7);
        assert!((above - below).abs() < 1e-5);
    }

    #[test]
    fn curves_are_monotone_and_invertible() {
        for curve in [
            TransferCurve::Srgb,
            TransferCurve::Gamma(2.2),
            TransferCurve::Linear,
        ] {
            let mut prev = -1.0f32;
            for k in 0..=10_000 {
                let c = k as f32 / 10_000.0;
                let e = curve.encode(c);
                assert!(e >= prev, "{curve:?} not monotone at {c}");
                prev = e;
                assert!((curve.decode(e) - c).abs() < 2e-6, "{curve:?} at {c}");
            }
            for code in 0..=255u8 {
                assert_eq!(
                    curve.to_u8(curve.from_u8(code)),
                    code,
                    "{curve:?} code {code}"
                );
            }
        }
    }

    #[test]
    fn encoding_clamps_and_rounds() {
        let s = TransferCurve::Srgb;
        assert_eq!(s.to_u8(-0.5), 0);
        assert_eq!(s.to_u8(1.7), 255);
        assert_eq!(s.to_u8(f32::NAN), 0);
        assert_eq!(s.to_u8(f32::INFINITY), 255);
        // 0.5 linear encodes to 0.7354 → 187.52 → 188 (nearest, not truncated).
        assert_eq!(s.to_u8(0.5), 188);
        assert_eq!(TransferCurve::Linear.to_u8(0.5), 128);
        assert_eq!(TransferCurve::Linear.to_u8(0.499), 127);
        assert!(!TransferCurve::Gamma(0.0).is_valid());
        assert!(!TransferCurve::Gamma(f32::NAN).is_valid());
    }

    #[test]
    fn extension_decides_the_format() {
        assert_eq!(format_of(Path::new("a/b.PNG")).unwrap(), Format::Png);
        assert_eq!(format_of(Path::new("b.exr")).unwrap(), Format::Exr);
        for bad in ["b.jpg", "b", "png"] {
            let err = format_of(Path::new(bad)).unwrap_err();
            assert!(matches!(err, ImageError::UnknownExtension { .. }), "{bad}");
            assert!(err.to_string().contains(bad));
        }
    }
}
