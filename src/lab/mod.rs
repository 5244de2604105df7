//! The lab (DESIGN §9): methods × knobs × scenes × filters, each timed and measured against
//! the reference, and the outputs a researcher reads — tables, CSV/JSON, contact sheets in the
//! spirit of Crow's Fig. 14, speed-vs-accuracy and memory-vs-accuracy charts with their
//! Pareto fronts, animations with their temporal figures, and the continuity figure that
//! shows aliasing as unbounded image change per unit of sub-pixel motion.
//!
//! Everything here works over [`Method`] generically: a method is known by its canonical spec
//! ([`Method::spec`]), its *family* is the spec's name (the part before the first `/`), and its
//! knobs are the spec's numeric options ([`knobs`]). A method the enum gains joins every
//! command by being listed in [`DEFAULT_METHODS`] or in a grid.
//!
//! - [`compare`]: one scene, several methods, a table, CSV, JSON, PNGs and a contact sheet.
//! - [`sweep`]: the grid of methods × scenes × filters, CSV, JSON, charts, `README.md`,
//!   `choosing-a-method.md`.
//! - [`animate`]: frames over `t`, GIFs, temporal figures ([`crate::metrics::temporal`]).
//! - [`continuity`]: image change per unit of vertex motion.
//! - [`gallery`]: every method on every failure scene, one sheet and one report.
//! - [`scaling`]: time and bytes per pixel against triangle count and resolution, with the
//!   fitted growth exponents.
//! - [`pareto`]: the Pareto front of (cost, error) points.
//! - [`chart`]: the plotters charts, with a bundled font.
//!
//! At scale (DESIGN §11), `sweep`, `animate` and `scaling` run a [`shard`] of their
//! measurements, append each to a [`journal`] as it finishes (`rows.jsonl`, numbers kept
//! exactly by [`json_float`]), describe the run in a [`manifest`], and [`merge`] joins the
//! shards' folders.

pub mod animate;
pub mod chart;
pub mod compare;
pub mod continuity;
pub mod gallery;
pub mod journal;
pub mod json_float;
pub mod manifest;
pub mod measure;
pub mod merge;
pub mod pareto;
pub mod scaling;
pub mod shard;
pub mod sweep;
pub mod table;

use std::path::PathBuf;

use crate::raster::Method;
use crate::raster::reference::ReferenceOptions;

pub use measure::{Measurement, measure, time_renders};

/// The methods `compare` runs (and `gallery` shows) when none are given: one spec per line
/// of this list. Specs that do not parse (a method not built yet) are skipped with a warning
/// by [`parse_methods`].
pub const DEFAULT_METHODS: &[&str] = &[
    "point",
    "supersample/grid:4",
    "scanline",
    "records",
    "priority",
];

/// Everything that can go wrong in the lab.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Image(#[from] crate::imaging::encode::ImageError),
    #[error(transparent)]
    Sheet(#[from] crate::imaging::sheet::SheetError),
    #[error(transparent)]
    Metrics(#[from] crate::metrics::MetricsError),
    #[error(transparent)]
    Scene(#[from] crate::scene::source::SceneError),
    #[error(transparent)]
    Size(#[from] crate::raster::SizeError),
    #[error(transparent)]
    Render(#[from] crate::raster::RenderError),
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("chart {path}: {reason}")]
    Chart { path: PathBuf, reason: String },
    #[error("GIF {path}: {reason}")]
    Gif { path: PathBuf, reason: String },
    #[error("grid: {0}")]
    Grid(String),
    #[error("{0}")]
    Invalid(String),
}

impl LabError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> LabError {
        let path = path.into();
        move |source| LabError::Io { path, source }
    }
}

/// Parses method specs, keeping those that parse and returning the others with the reason,
/// so that a list naming a method not built yet still runs (the caller warns).
pub fn parse_methods<S: AsRef<str>>(specs: &[S]) -> (Vec<Method>, Vec<String>) {
    let mut methods = Vec::new();
    let mut skipped = Vec::new();
    for s in specs {
        let s = s.as_ref().trim();
        if s.is_empty() {
            continue;
        }
        match s.parse::<Method>() {
            Ok(m) => {
                if !methods.contains(&m) {
                    methods.push(m);
                }
            }
            Err(e) => skipped.push(e.to_string()),
        }
    }
    (methods, skipped)
}

/// The reference method with its default options and `samples` supersampler samples per
/// pixel (per replica), where it has to supersample.
pub fn reference_method(samples: u32) -> Method {
    Method::Reference(ReferenceOptions::DEFAULT.with_samples_per_pixel(samples))
}

/// The family of a method: the name in its spec (`supersample/grid:4/...` → `supersample`).
pub fn family(method: &Method) -> String {
    spec_family(&method.spec())
}

/// The family of a spec: its name, the part before the first `/`.
pub fn spec_family(spec: &str) -> String {
    spec.split('/').next().unwrap_or_default().to_string()
}

/// One numeric knob of a spec: its name, its value, and the spec with this knob's value
/// replaced by `*` (the series it belongs to).
#[derive(Clone, Debug, PartialEq)]
pub struct Knob {
    /// `grid`, `jittered`, `k`, `mask`, or the family's name for a bare main knob
    /// (`scanline/16` → `scanline`).
    pub name: String,
    pub value: f64,
    /// The spec with this knob's value as `*`, e.g. `supersample/grid:*/weights=kernel`.
    pub series: String,
}

/// The numeric options of a canonical spec: in each `/`-separated option, `key=VALUE` or a
/// bare `VALUE`, every `:`-separated piece of `VALUE` that is a number (`grid:4`, `k=8`,
/// `coverage=table:256:4`, a bare `16`).
///
/// ```
/// use prefilter::lab::knobs;
/// let k = knobs("supersample/jittered:4/weights=kernel");
/// assert_eq!(k.len(), 1);
/// assert_eq!((k[0].name.as_str(), k[0].value), ("jittered", 4.0));
/// assert_eq!(k[0].series, "supersample/jittered:*/weights=kernel");
/// assert_eq!(knobs("scanline/16")[0].series, "scanline/*");
/// let t = knobs("records/coverage=table:256:4");
/// assert_eq!(t[1].name, "coverage=table:256");
/// assert_eq!(t[1].series, "records/coverage=table:256:*");
/// ```
pub fn knobs(spec: &str) -> Vec<Knob> {
    let parts: Vec<&str> = spec.split('/').collect();
    let family = parts.first().copied().unwrap_or_default();
    let mut out = Vec::new();
    for (i, part) in parts.iter().enumerate().skip(1) {
        let (key, value) = match part.split_once('=') {
            Some((k, v)) => (Some(k), v),
            None => (None, *part),
        };
        let pieces: Vec<&str> = value.split(':').collect();
        for (j, piece) in pieces.iter().enumerate() {
            let Ok(v) = piece.parse::<f64>() else {
                continue;
            };
            if !v.is_finite() {
                continue;
            }
            let head = pieces[..j].join(":");
            let name = match (key, j) {
                (Some(k), 0) => k.to_string(),
                (Some(k), _) => format!("{k}={head}"),
                (None, 0) => family.to_string(),
                (None, _) => head,
            };
            let mut replaced: Vec<&str> = pieces.clone();
            replaced[j] = "*";
            let replaced = replaced.join(":");
            let mut series: Vec<String> = parts.iter().map(|p| p.to_string()).collect();
            series[i] = match key {
                Some(k) => format!("{k}={replaced}"),
                None => replaced,
            };
            out.push(Knob {
                name,
                value: v,
                series: series.join("/"),
            });
        }
    }
    out
}

/// A short name for a canonical spec: its first option always, later options only where
/// they differ from the method's defaults (the spec of the bare family name), by position —
/// `records/k=8/mask=64/depth=plane/…` → `records/k=8/mask=64` when the rest are defaults.
/// A spec whose family does not parse alone is returned whole.
///
/// ```
/// use prefilter::lab::short_spec;
/// assert_eq!(short_spec("supersample/grid:4/weights=kernel"), "supersample/grid:4");
/// assert_eq!(short_spec("supersample/grid:4/weights=pattern"), "supersample/grid:4/weights=pattern");
/// assert_eq!(short_spec("scanline/*"), "scanline/*");
/// assert_eq!(short_spec("point"), "point");
/// ```
pub fn short_spec(spec: &str) -> String {
    let parts: Vec<&str> = spec.split('/').collect();
    let Ok(default) = parts[0].parse::<Method>() else {
        return spec.to_string();
    };
    let default = default.spec();
    let defaults: Vec<&str> = default.split('/').collect();
    if defaults.len() != parts.len() {
        return spec.to_string();
    }
    parts
        .iter()
        .enumerate()
        .filter(|&(i, p)| i <= 1 || *p != defaults[i])
        .map(|(_, p)| *p)
        .collect::<Vec<_>>()
        .join("/")
}

/// A spec as a file-name stem: `/`, `:` and `=` become `_`, `-` and `-`.
pub fn file_stem(spec: &str) -> String {
    spec.chars()
        .map(|c| match c {
            '/' => '_',
            ':' | '=' => '-',
            c if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' => c,
            _ => '-',
        })
        .collect()
}

/// Creates `dir` (and its parents).
pub fn create_dir(dir: &std::path::Path) -> Result<(), LabError> {
    std::fs::create_dir_all(dir).map_err(LabError::io(dir))
}

/// Writes `text` to `path`, whole or not at all ([`crate::output`]).
pub fn write_text(path: &std::path::Path, text: &str) -> Result<(), LabError> {
    crate::output::write_file(path, text.as_bytes()).map_err(LabError::io(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knobs_of_specs() {
        assert!(knobs("point").is_empty());
        let k = knobs("records/k=4/mask=64/depth=center");
        assert_eq!(k.len(), 2);
        assert_eq!(k[0].name, "k");
        assert_eq!(k[0].series, "records/k=*/mask=64/depth=center");
        assert_eq!(k[1].name, "mask");
        assert_eq!(k[1].value, 64.0);
        assert_eq!(k[1].series, "records/k=4/mask=*/depth=center");
        assert!(knobs("supersample/rotated-grid/weights=kernel").is_empty());
    }

    #[test]
    fn unparsable_specs_are_skipped_not_fatal() {
        let (m, skipped) = parse_methods(&["point", "no-such-method/3", "point", " "]);
        assert_eq!(m, vec![Method::Point]);
        assert_eq!(skipped.len(), 1);
        assert!(skipped[0].contains("no-such-method"), "{skipped:?}");
    }

    #[test]
    fn file_stems_are_plain() {
        assert_eq!(
            file_stem("supersample/grid:4/weights=kernel"),
            "supersample_grid-4_weights-kernel"
        );
    }
}
