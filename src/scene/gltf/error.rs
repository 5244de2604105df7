//! The loader's error type: one variant per kind of fault, every message starting with the
//! file name (DESIGN §10).

/// Why a file could not be loaded. Every message starts with the file name.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GltfError {
    #[error("{file}: cannot read the file: {source}")]
    Unreadable {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// Bad magic, truncated or malformed GLB container.
    #[error("{file}: not a glTF file: {reason}")]
    NotGltf { file: String, reason: String },
    #[error("{file}: bad glTF JSON at line {line}, column {column}: {message}")]
    BadJson {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// Well-formed JSON that breaks the glTF rules (validation, bad cameras, cycles, ...).
    #[error("{file}: invalid glTF: {reason}")]
    Invalid { file: String, reason: String },
    #[error(
        "{file}: required extension {name} is not supported (supported: {})",
        supported.join(", ")
    )]
    UnsupportedExtension {
        file: String,
        name: String,
        supported: &'static [&'static str],
    },
    #[error("{file}: buffer {buffer} ({uri}) cannot be loaded: {reason}")]
    MissingBuffer {
        file: String,
        buffer: usize,
        uri: String,
        reason: String,
    },
    /// A texture's image cannot be read or decoded.
    #[error("{file}: image {image} ({uri}) cannot be loaded: {reason}")]
    BadImage {
        file: String,
        image: usize,
        uri: String,
        reason: String,
    },
    #[error("{file}: buffer {buffer} is too short: byteLength {needed} bytes, got {got}")]
    ShortBuffer {
        file: String,
        buffer: usize,
        needed: u64,
        got: u64,
    },
    /// An accessor or buffer view reaches past the data it lives in.
    #[error("{file}: {what} needs {needed} bytes of {within}, which has {got}")]
    OutOfBounds {
        file: String,
        what: String,
        within: String,
        needed: u64,
        got: u64,
    },
    #[error("{file}: {what}: index {index} is out of range (count {count})")]
    IndexOutOfRange {
        file: String,
        what: String,
        index: u64,
        count: u64,
    },
    #[error("{file}: {semantic} accessor {accessor} is {found}; expected {expected}")]
    WrongAccessorType {
        file: String,
        semantic: &'static str,
        accessor: usize,
        found: String,
        expected: &'static str,
    },
    #[error("{file}: {what} has a NaN or infinite value at element {element}")]
    NonFinite {
        file: String,
        what: String,
        element: usize,
    },
    #[error("{file}: no geometry: {reason}")]
    NoGeometry { file: String, reason: String },
    /// The file, its buffers and meshes, or the image its camera asks for would need more
    /// memory than [`LoadOptions::max_bytes`](super::LoadOptions::max_bytes).
    #[error("{file}: {what} needs about {needed} bytes, more than the limit of {limit}")]
    TooLarge {
        file: String,
        /// What needs the bytes, e.g. `the 100000x100000 image its camera asks for`.
        what: String,
        needed: u64,
        limit: u64,
    },
    #[error("{file}: {what} {index} does not exist ({count} available)")]
    NotFound {
        file: String,
        what: &'static str,
        index: usize,
        count: usize,
    },
}

impl GltfError {
    /// The file the error is about.
    pub fn file(&self) -> &str {
        match self {
            Self::Unreadable { file, .. }
            | Self::NotGltf { file, .. }
            | Self::BadJson { file, .. }
            | Self::Invalid { file, .. }
            | Self::UnsupportedExtension { file, .. }
            | Self::MissingBuffer { file, .. }
            | Self::BadImage { file, .. }
            | Self::ShortBuffer { file, .. }
            | Self::OutOfBounds { file, .. }
            | Self::IndexOutOfRange { file, .. }
            | Self::WrongAccessorType { file, .. }
            | Self::NonFinite { file, .. }
            | Self::NoGeometry { file, .. }
            | Self::TooLarge { file, .. }
            | Self::NotFound { file, .. } => file,
        }
    }
}
