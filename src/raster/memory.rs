//! The memory a render needs, estimated from the method's knobs and the image size before
//! anything is allocated, and the limit it is held to (DESIGN §10: memory is bounded and
//! counted, and what cannot fit is refused up front, not aborted on).
//!
//! The estimate counts the buffers whose size follows from the image and the knobs alone:
//! the output image, the method's per-pixel or per-sub-sample arrays and its band scratch
//! (taken at its largest, one band per pixel row block on every thread). What the scene adds
//! on top — polygon lists, tags, records at tagged pixels — is counted in
//! [`RenderStats::bytes`](super::RenderStats::bytes) after the render.
//!
//! The limit is [`memory_limit`]: the one set by [`set_memory_limit`] (the CLI's
//! `--memory-limit`), else the least of the machine's physical memory and the process's
//! address-space and data limits. A render whose estimate passes the limit also reserves that
//! much with `try_reserve` (and frees it at once) before it starts, so an allocator that
//! cannot give it is an error too, not an abort.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use super::Method;
use super::bands::{BAND_ROWS, band_scratch_bytes};
use super::reference::PixelPath;
use super::supersample::SamplePattern;

/// Bytes per pixel of the output image (linear RGB, `f32` per channel).
const IMAGE: u64 = 12;
/// Bytes per sample of a z-buffer entry (depth and polygon id).
const DEPTH_KEY: u64 = 8;

/// A render refused because it would need more memory than it may have.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{method} at {width}x{height} needs about {needed} bytes ({per_pixel} per pixel), more than \
     {limit_source} of {limit} bytes{hint}",
    per_pixel = needed / (u64::from(*width) * u64::from(*height)).max(1),
    hint = if *refused { "; the system refused to reserve it" } else { "" }
)]
pub struct MemoryError {
    /// The method's label.
    pub method: String,
    pub width: u32,
    pub height: u32,
    /// The estimate, bytes.
    pub needed: u64,
    /// The limit, bytes.
    pub limit: u64,
    /// Where the limit comes from, e.g. `the memory limit (--memory-limit)`.
    pub limit_source: String,
    /// The estimate was within the limit but the allocator refused to reserve it.
    pub refused: bool,
}

impl Method {
    /// The bytes this method's image-sized buffers need for a `width × height` image (see the
    /// module doc): what is refused before a render when it exceeds [`memory_limit`].
    pub fn estimate_bytes(&self, width: u32, height: u32) -> u64 {
        let pixels = u64::from(width) * u64::from(height);
        let per_pixel = match self {
            Method::Point => IMAGE + DEPTH_KEY,
            Method::Supersample(o) => {
                let samples = match o.pattern {
                    // Out-of-range sizes are refused by the knob check before this matters.
                    SamplePattern::Grid(n) | SamplePattern::Jittered(n) => {
                        u64::from(n) * u64::from(n)
                    }
                    pattern => pattern.samples_per_pixel() as u64,
                };
                samples.saturating_mul(IMAGE + DEPTH_KEY) + IMAGE
            }
            // The image, and the band scratch of colour sums and a weight in f64 per pixel.
            Method::Scanline(_) => {
                let scratch = band_scratch_bytes::<[f64; 4]>(
                    pixels as usize,
                    BAND_ROWS as usize * width as usize,
                );
                return pixels.saturating_mul(IMAGE).saturating_add(scratch as u64);
            }
            // The z-buffer pass and the image; tags and records come with the scene.
            Method::Records(_) => IMAGE + DEPTH_KEY,
            Method::Priority(_) => IMAGE,
            // Priority's image of the opaque surfaces and their depth at each centre (f64).
            Method::Wboit(_) => IMAGE + 8,
            // f64 values, the path and the standard error of every pixel, and the image.
            Method::Reference(_) => 24 + std::mem::size_of::<PixelPath>() as u64 + 8 + IMAGE,
        };
        pixels.saturating_mul(per_pixel)
    }
}

/// The limit set by [`set_memory_limit`]; 0 when none is set.
static LIMIT: AtomicU64 = AtomicU64::new(0);

/// Sets the memory limit every render is held to (`None`: back to the machine's, see
/// [`memory_limit`]).
pub fn set_memory_limit(bytes: Option<u64>) {
    LIMIT.store(bytes.unwrap_or(0), Ordering::Relaxed);
}

/// The memory limit renders are held to, bytes, and where it comes from.
pub fn memory_limit() -> (u64, String) {
    match LIMIT.load(Ordering::Relaxed) {
        0 => {
            let (bytes, source) = machine_limit();
            (bytes, source.to_string())
        }
        set => (set, "the memory limit (--memory-limit)".into()),
    }
}

/// The least of physical memory and the process's address-space and data limits, read once
/// (Linux `/proc`); `u64::MAX` where none can be read.
fn machine_limit() -> (u64, &'static str) {
    static MACHINE: OnceLock<(u64, &'static str)> = OnceLock::new();
    *MACHINE.get_or_init(|| {
        let mut best = (u64::MAX, "no limit");
        let physical = std::fs::read_to_string("/proc/meminfo")
            .ok()
            .and_then(|text| {
                let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
                let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
                kib.checked_mul(1024)
            });
        if let Some(bytes) = physical {
            best = (bytes, "the physical memory");
        }
        if let Ok(text) = std::fs::read_to_string("/proc/self/limits") {
            for (name, source) in [
                ("Max address space", "the process's address-space limit"),
                ("Max data size", "the process's data-size limit"),
            ] {
                let soft = text
                    .lines()
                    .find_map(|l| l.strip_prefix(name))
                    .and_then(|rest| rest.split_whitespace().next())
                    .and_then(|v| v.parse::<u64>().ok());
                if let Some(bytes) = soft.filter(|&b| b < best.0) {
                    best = (bytes, source);
                }
            }
        }
        best
    })
}

/// Refuses a render of `method` at `width × height` whose estimate exceeds the limit, or that
/// the allocator cannot reserve.
pub(super) fn check_memory(method: &Method, width: u32, height: u32) -> Result<(), MemoryError> {
    let needed = method.estimate_bytes(width, height);
    let (limit, limit_source) = memory_limit();
    let error = |refused| MemoryError {
        method: method.label(),
        width,
        height,
        needed,
        limit,
        limit_source: limit_source.clone(),
        refused,
    };
    if needed > limit {
        return Err(error(false));
    }
    let reservable = usize::try_from(needed)
        .ok()
        .is_some_and(|n| Vec::<u8>::new().try_reserve_exact(n).is_ok());
    if !reservable {
        return Err(error(true));
    }
    Ok(())
}
