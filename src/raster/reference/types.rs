//! The reference's options and results: how pixels are computed ([`ReferenceMode`],
//! [`ReferenceOptions`]), how each one was ([`PixelPath`], [`Reason`]), and the detailed image
//! ([`ReferenceImage`]).

use std::fmt;

use glam::DVec3;

use super::super::Rendered;
use crate::geometry::PolygonId;

/// How the reference computes each pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum ReferenceMode {
    /// Exact where the pixel is layered, the supersampler elsewhere.
    Auto,
    /// Exact only: pixels that are not layered are left NaN, counted and listed in the notes
    /// ([`ReferenceOptions::exact`] turns them into an error).
    Exact,
    /// The supersampler at every pixel (the independent twin of the exact path).
    Supersampled,
}

impl fmt::Display for ReferenceMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ReferenceMode::Auto => "auto",
            ReferenceMode::Exact => "exact",
            ReferenceMode::Supersampled => "supersampled",
        })
    }
}

impl std::str::FromStr for ReferenceMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "auto" => Ok(ReferenceMode::Auto),
            "exact" => Ok(ReferenceMode::Exact),
            "supersampled" => Ok(ReferenceMode::Supersampled),
            _ => Err(format!(
                "unknown reference mode `{s}` (expected auto, exact or supersampled)"
            )),
        }
    }
}

/// Options of the reference renderer. Build from [`ReferenceOptions::DEFAULT`] with the
/// `with_*` setters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct ReferenceOptions {
    /// Which way pixels are computed. Default [`ReferenceMode::Auto`].
    pub mode: ReferenceMode,
    /// Supersampler samples per pixel *per replica*, rounded up to a square `g × g` (one
    /// jittered sample per stratum). Default 1024 (32 × 32).
    pub samples_per_pixel: u32,
    /// Independent supersampler replicas per pixel (at least 2, for the standard error).
    /// Default 4.
    pub replicas: u32,
    /// Seed of the supersampler's jitter. Default `0x5EED_C0DE`.
    pub seed: u64,
    /// Most visible pieces the exact path keeps per pixel before it hands the pixel to the
    /// supersampler (or, in [`ReferenceMode::Exact`], leaves it unresolved). Default 4096.
    pub max_pieces: u32,
}

impl ReferenceOptions {
    /// The defaults stated on each field.
    pub const DEFAULT: Self = Self {
        mode: ReferenceMode::Auto,
        samples_per_pixel: 1024,
        replicas: 4,
        seed: 0x5EED_C0DE,
        max_pieces: 4096,
    };

    /// Sets [`mode`](Self::mode).
    pub const fn with_mode(mut self, mode: ReferenceMode) -> Self {
        self.mode = mode;
        self
    }

    /// Sets [`samples_per_pixel`](Self::samples_per_pixel).
    pub const fn with_samples_per_pixel(mut self, samples: u32) -> Self {
        self.samples_per_pixel = samples;
        self
    }

    /// Sets [`replicas`](Self::replicas).
    pub const fn with_replicas(mut self, replicas: u32) -> Self {
        self.replicas = replicas;
        self
    }

    /// Sets [`seed`](Self::seed).
    pub const fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Sets [`max_pieces`](Self::max_pieces).
    pub const fn with_max_pieces(mut self, max_pieces: u32) -> Self {
        self.max_pieces = max_pieces;
        self
    }

    /// Strata per axis of one replica: `⌈√samples_per_pixel⌉`, at least 1.
    pub fn grid(&self) -> u32 {
        let n = self.samples_per_pixel.max(1);
        let mut g = (n as f64).sqrt() as u32;
        while g * g < n {
            g += 1;
        }
        g
    }

    /// Replicas actually used (at least 2).
    pub fn replica_count(&self) -> u32 {
        self.replicas.max(2)
    }
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Why a pixel is not layered.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum NotLayered {
    /// The depth planes of `a` and `b` (`a < b`) cross inside their common part of the
    /// footprint.
    Interpenetrating { a: PolygonId, b: PolygonId },
    /// The front-to-back graph has a cycle among (or behind) these polygons, ascending ids.
    Cyclic { polygons: Vec<PolygonId> },
}

/// Why a pixel left the exact path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Reason {
    /// [`ReferenceMode::Supersampled`] asked for the supersampler everywhere.
    Requested,
    /// Two polygons interpenetrate in the footprint.
    Interpenetrating,
    /// Polygons overlap cyclically in the footprint.
    Cyclic,
    /// The visible-piece list outgrew [`ReferenceOptions::max_pieces`].
    TooComplex,
    /// A textured polygon reaches the footprint: its colour is not a plane, so the
    /// supersampler integrates the texture's continuous reconstruction.
    Textured,
}

impl From<&NotLayered> for Reason {
    fn from(n: &NotLayered) -> Self {
        match n {
            NotLayered::Interpenetrating { .. } => Reason::Interpenetrating,
            NotLayered::Cyclic { .. } => Reason::Cyclic,
        }
    }
}

/// How one pixel was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum PixelPath {
    /// Exactly (to rounding, or the Gaussian's quadrature accuracy).
    Exact,
    /// By the supersampler, for this reason.
    Sampled(Reason),
    /// Not computed ([`ReferenceMode::Exact`] only): the value is NaN.
    Unresolved(Reason),
}

/// Pixels [`ReferenceMode::Exact`] could not compute.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{} pixel(s) are not layered, first {:?}", .pixels.len(), .pixels.first())]
pub struct Unresolved {
    /// `(x, y, reason)`, row-major order.
    pub pixels: Vec<(u32, u32, Reason)>,
}

/// A reference image with per-pixel detail.
#[derive(Clone, Debug)]
pub struct ReferenceImage {
    /// The `f32` image and the stats.
    pub rendered: Rendered,
    /// The same values in `f64`, row-major (NaN where unresolved).
    pub values: Vec<DVec3>,
    /// How each pixel was computed, row-major.
    pub paths: Vec<PixelPath>,
    /// Standard error of each pixel (root mean square over the channels; 0 where exact).
    pub standard_errors: Vec<f64>,
}

impl ReferenceImage {
    fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.rendered.image.width as usize + x as usize
    }

    /// The `f64` value of pixel `(x, y)`.
    pub fn value(&self, x: u32, y: u32) -> DVec3 {
        self.values[self.index(x, y)]
    }

    /// How pixel `(x, y)` was computed.
    pub fn path(&self, x: u32, y: u32) -> PixelPath {
        self.paths[self.index(x, y)]
    }

    /// Standard error of pixel `(x, y)`.
    pub fn standard_error(&self, x: u32, y: u32) -> f64 {
        self.standard_errors[self.index(x, y)]
    }

    /// The unresolved pixels, row-major.
    pub fn unresolved(&self) -> impl Iterator<Item = (u32, u32, Reason)> + '_ {
        let w = self.rendered.image.width.max(1);
        self.paths
            .iter()
            .enumerate()
            .filter_map(move |(i, p)| match p {
                PixelPath::Unresolved(r) => Some(((i as u32) % w, (i as u32) / w, *r)),
                _ => None,
            })
    }
}
