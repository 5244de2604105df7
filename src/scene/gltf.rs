//! glTF 2.0 loader: a `.gltf` (external `.bin` files or `data:` URIs) or `.glb` file becomes a
//! world-space [`Scene`] of triangles, and no glTF type leaves this module.
//!
//! Crow's renderer (and every method here) consumes a list of polygons with colours at their
//! vertices; this module is the way real scenes get into that list. What it does, in order:
//!
//! 1. **Container.** A `.glb` is split by our own chunk parser (header, `JSON` chunk, first
//!    `BIN\0` chunk; unknown chunks are skipped); anything else must be JSON. The JSON is parsed
//!    and validated by the `gltf` crate's `json` module. Required extensions other than
//!    [`SUPPORTED_EXTENSIONS`] are refused by name.
//! 2. **Traversal.** The chosen scene ([`LoadOptions::scene`], else the file's `scene`, else
//!    scene 0) is walked depth-first, pre-order, children in file order. World matrices (f64)
//!    are baked into positions; normals go through the inverse transpose; a node whose world
//!    matrix has a negative determinant mirrors its geometry, so its triangles are re-wound to
//!    keep glTF's counter-clockwise front faces. Skins and morph targets are ignored (the bind
//!    pose is loaded as it is).
//! 3. **Memory bound.** Before any buffer is read or any array allocated, the bytes the load
//!    will need are estimated from the declared buffer lengths and the accessor counts of every
//!    mesh instance ([`estimate`](LoadStats::estimated_bytes)); above
//!    [`LoadOptions::max_bytes`] the file is refused (DESIGN §10).
//! 4. **Accessors** are decoded by this module, not by the crate's `Reader`: every accessor,
//!    buffer view and buffer range is checked with overflow-checked arithmetic first, byte
//!    strides are honoured, sparse accessors are substituted here. Accepted encodings:
//!    `POSITION` and `NORMAL` `VEC3` float; `COLOR_0` `VEC3`/`VEC4` float or normalized
//!    unsigned byte/short (alpha is dropped: the renderer is opaque); indices unsigned
//!    byte/short/int. Other attributes (texture coordinates, tangents, joints) are ignored.
//! 5. **Primitives.** Modes triangles, triangle strip and triangle fan become triangles, in the
//!    windings the glTF specification gives; points and lines are skipped and counted
//!    ([`LoadStats::primitives_skipped`]). Triangles with a repeated index or exactly zero area
//!    (cross product of the world-space edge vectors, in f64) are skipped and counted
//!    ([`LoadStats::degenerate_triangles`]), never fatal.
//! 6. **Welding** (DESIGN §6). The adjacent-polygon list finds neighbours through shared vertex
//!    indices, so each emitted mesh welds vertices that are bitwise identical in every
//!    attribute the renderer uses — world position, world normal, colour (`-0.0` counted as
//!    `0.0`). Exporters split vertices for texture coordinates too; those copies weld back and
//!    the smooth edge between them is shared again. Vertices that differ in normal or colour stay
//!    split: those are creases and colour boundaries and must be found as edges without a
//!    neighbour. Each primitive of each mesh instance is its own [`Mesh`] (one material per
//!    mesh); exporters split primitives by material, so an edge between two primitives is a
//!    material boundary, which is tagged anyway. Vertices no kept triangle uses are dropped.
//! 7. **Materials**: `baseColorFactor` (linear; alpha dropped), `doubleSided`,
//!    `KHR_materials_unlit`. Primitives without a material get glTF's default material (white,
//!    lit, single-sided), appended after the file's materials. `COLOR_0` becomes
//!    [`Mesh::colors`], a linear multiplier on the base colour, with or without a material.
//! 8. **Light.** The first `KHR_lights_punctual` directional light in traversal order: it shines
//!    down its node's `-Z`, so [`Lighting::to_light`] is the node's world `+Z`; its colour is
//!    `color × intensity`; ambient is [`Lighting::default`]'s. Further directional lights and
//!    point/spot lights are counted, not used (one light is what `Lighting` models). No light:
//!    [`Lighting::default`].
//! 9. **Camera.** The first camera node in traversal order, or the `N`-th with
//!    [`LoadOptions::camera`]. Its view matrix is the inverse of the node's world matrix.
//!    Perspective: `yfov`, `aspectRatio` (missing: `aspect: None`, the image's), `znear`, `zfar`
//!    (missing: `None`, infinite). Orthographic: `xmag`, `ymag` as given, so `xmag = W/2`,
//!    `ymag = H/2` keeps DESIGN §1's 1:1 pixel mapping. No camera at all: a perspective camera
//!    with [`DEFAULT_YFOV`] looks at the centre of the scene's bounding box from
//!    [`DEFAULT_VIEW_DIRECTION`] (in front, a little right and above), far enough back that the
//!    bounding sphere fits the vertical field of view (and the horizontal one when the image is
//!    at least as wide as tall).
//! 10. **Extras.** The camera's `extras` (or, failing that, its node's) `{"width": W, "height":
//!     H}` set [`Loaded::default_size`] and the scene's size; without them the size is
//!     [`DEFAULT_SIZE`]. The scene's `extras` `{"background": [r, g, b]}` sets the linear
//!     background (default black).
//!
//! Every failure is a [`GltfError`] whose message starts with the file name (DESIGN §10); no
//! input makes the loader panic (a property test mutates valid files to check it).

use std::borrow::Cow;
use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::io::Read;
use std::path::{Path, PathBuf};

use base64::Engine;
use glam::{DMat3, DMat4, DQuat, DVec3, Vec3};
use gltf::json;
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::{Checked, Validate};

use super::{Camera, Lighting, Material, Mesh, Projection, Rgb, Scene};

/// Required extensions this loader understands; any other name in `extensionsRequired` is
/// refused with [`GltfError::UnsupportedExtension`].
pub const SUPPORTED_EXTENSIONS: &[&str] = &["KHR_lights_punctual", "KHR_materials_unlit"];

/// Image size used when the camera's extras do not give one.
pub const DEFAULT_SIZE: (u32, u32) = (512, 512);

/// Default for [`LoadOptions::max_bytes`]: 2 GiB.
pub const DEFAULT_MAX_BYTES: u64 = 2 << 30;

/// Direction from the bounding-box centre towards the eye of the camera made when the file has
/// none (normalized before use): in front (`+Z`, where glTF puts the viewer), a little to the
/// right and above.
pub const DEFAULT_VIEW_DIRECTION: Vec3 = Vec3::new(0.5, 0.5, 1.0);

/// Vertical field of view of the camera made when the file has none: 45°.
pub const DEFAULT_YFOV: f32 = std::f32::consts::FRAC_PI_4;

/// Bytes the load is assumed to need per vertex of a mesh instance (decoded attributes in f64,
/// world-space copies, weld table entry, output), for the up-front memory estimate.
const BYTES_PER_VERTEX: u64 = 256;
/// Bytes assumed per index (decoded, expanded to triangles, output).
const BYTES_PER_INDEX: u64 = 32;
/// Bytes per pixel of the linear image a scene's size asks for.
const BYTES_PER_PIXEL: u64 = 12;

/// How to load a file. Fields are public; construct with [`LoadOptions::DEFAULT`] (or
/// `default()`) and the `with_*` setters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct LoadOptions {
    /// Scene index; default `None`: the file's `scene`, else scene 0.
    pub scene: Option<usize>,
    /// Picks the `N`-th camera node in traversal order; default `None`: the first camera, or a
    /// framing camera when the scene has none.
    pub camera: Option<usize>,
    /// Memory bound in bytes ([`DEFAULT_MAX_BYTES`], 2 GiB): files whose estimated needs
    /// exceed it are refused before buffers are read.
    pub max_bytes: u64,
}

impl LoadOptions {
    /// Default scene, first camera, 2 GiB.
    pub const DEFAULT: Self = Self {
        scene: None,
        camera: None,
        max_bytes: DEFAULT_MAX_BYTES,
    };

    /// Loads scene `index` instead of the default one.
    pub const fn with_scene(mut self, index: usize) -> Self {
        self.scene = Some(index);
        self
    }

    /// Uses the `index`-th camera node in traversal order.
    pub const fn with_camera(mut self, index: usize) -> Self {
        self.camera = Some(index);
        self
    }

    /// Sets the memory bound in bytes.
    pub const fn with_max_bytes(mut self, max_bytes: u64) -> Self {
        self.max_bytes = max_bytes;
        self
    }
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A loaded scene and what happened on the way.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The scene; its `width`/`height` are [`Loaded::default_size`] or [`DEFAULT_SIZE`].
    pub scene: Scene,
    /// The image size the file asks for (camera extras), if it asks.
    pub default_size: Option<(u32, u32)>,
    pub stats: LoadStats,
}

/// Counters of a load.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadStats {
    /// Meshes emitted (one per triangle primitive of each mesh instance with any triangle).
    pub meshes: usize,
    /// Triangles emitted.
    pub triangles: usize,
    /// Vertices emitted (after welding).
    pub vertices: usize,
    /// Source vertices that were bitwise duplicates of an emitted vertex and share its index.
    pub vertices_welded: usize,
    /// Triangles skipped for a repeated index or zero area.
    pub degenerate_triangles: usize,
    /// Indices left over at the end of a triangle list whose length is not a multiple of 3.
    pub leftover_indices: usize,
    /// Emitted vertices whose normal has zero length (zero in the file, or flattened by a
    /// singular transform); they keep the zero normal, so lighting adds only ambient there.
    pub zero_normals: usize,
    /// Primitives skipped because they are points or lines.
    pub primitives_skipped: usize,
    /// Camera nodes found in the scene.
    pub cameras: usize,
    /// Directional lights after the first one (not used).
    pub directional_lights_ignored: usize,
    /// Point and spot lights (not used).
    pub other_lights_ignored: usize,
    /// The up-front memory estimate, bytes.
    pub estimated_bytes: u64,
}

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
    #[error("{file}: needs about {needed} bytes, more than the limit of {limit}")]
    TooLarge {
        file: String,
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

/// Loads a `.gltf` or `.glb` file; external buffers are resolved relative to its directory.
///
/// A file larger than [`LoadOptions::max_bytes`] is refused before it is read.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Loaded, GltfError> {
    let file = path.display().to_string();
    let unreadable = |source| GltfError::Unreadable {
        file: file.clone(),
        source,
    };
    let size = std::fs::metadata(path).map_err(unreadable)?.len();
    if size > options.max_bytes {
        return Err(GltfError::TooLarge {
            file,
            needed: size,
            limit: options.max_bytes,
        });
    }
    let bytes = std::fs::read(path).map_err(unreadable)?;
    let base = path.parent().map(|p| {
        if p.as_os_str().is_empty() {
            Path::new(".")
        } else {
            p
        }
    });
    load_slice(&bytes, base, &file, options)
}

/// Loads glTF or GLB bytes. `base_dir` resolves external buffer URIs (without it they are
/// refused); `name` is the file name used in error messages.
///
/// ```
/// use prefilter::scene::gltf::{load_slice, LoadOptions};
/// // One triangle, (0,0,0) (1,0,0) (0,1,0), positions in a base64 data URI.
/// let floats: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.]
///     .iter().flat_map(|v| v.to_le_bytes()).collect();
/// use base64::Engine;
/// let uri = base64::engine::general_purpose::STANDARD.encode(&floats);
/// let json = format!(r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}],
///   "nodes": [{{"mesh": 0}}], "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
///   "accessors": [{{"bufferView": 0, "componentType": 5126, "type": "VEC3", "count": 3,
///                   "min": [0, 0, 0], "max": [1, 1, 0]}}],
///   "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
///   "buffers": [{{"byteLength": 36, "uri": "data:application/octet-stream;base64,{uri}"}}]}}"#);
/// let loaded = load_slice(json.as_bytes(), None, "tri.gltf", &LoadOptions::DEFAULT).unwrap();
/// assert_eq!(loaded.scene.meshes[0].positions[1], glam::Vec3::X);
/// assert_eq!(loaded.stats.triangles, 1);
/// assert!(load_slice(b"nonsense", None, "x.glb", &LoadOptions::DEFAULT)
///     .unwrap_err().to_string().starts_with("x.glb: "));
/// ```
pub fn load_slice(
    bytes: &[u8],
    base_dir: Option<&Path>,
    name: &str,
    options: &LoadOptions,
) -> Result<Loaded, GltfError> {
    let (json_bytes, bin) = split_container(bytes).map_err(|reason| GltfError::NotGltf {
        file: name.to_owned(),
        reason,
    })?;
    let root: json::Root =
        json::deserialize::from_slice(json_bytes).map_err(|e| GltfError::BadJson {
            file: name.to_owned(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
    let loader = Loader {
        file: name,
        root: &root,
        buffers: Vec::new(),
    };
    loader.check_document()?;
    loader.run(bin, base_dir, options)
}

/// Splits a GLB into its JSON and binary chunks, or returns JSON bytes as they are.
fn split_container(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    if bytes.starts_with(b"glTF") {
        return split_glb(bytes);
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match text.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') => Ok((text, None)),
        _ => Err(format!(
            "bad magic {:?}: neither \"glTF\" (binary) nor a JSON object",
            String::from_utf8_lossy(&bytes[..bytes.len().min(4)])
        )),
    }
}

fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    const HEADER: usize = 12;
    const CHUNK_HEADER: usize = 8;
    let (Some(version), Some(length)) = (le_u32(bytes, 4), le_u32(bytes, 8)) else {
        return Err(format!("truncated GLB header ({} bytes)", bytes.len()));
    };
    if version != 2 {
        return Err(format!(
            "GLB version {version}; only version 2 is supported"
        ));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(format!(
            "truncated GLB: the header says {length} bytes, the file has {}",
            bytes.len()
        ));
    }
    if length < HEADER + CHUNK_HEADER {
        return Err(format!(
            "GLB length {length} leaves no room for a JSON chunk"
        ));
    }
    let data = &bytes[..length];
    let mut at = HEADER;
    let mut json = None;
    let mut bin = None;
    let mut chunk = 0;
    while data.len() - at >= CHUNK_HEADER {
        let (Some(len), Some(kind)) = (le_u32(data, at), le_u32(data, at + 4)) else {
            break;
        };
        let start = at + CHUNK_HEADER;
        let end = start
            .checked_add(len as usize)
            .filter(|&end| end <= data.len())
            .ok_or_else(|| {
                format!(
                    "truncated GLB: chunk {chunk} needs {len} bytes at offset {start}, \
                     the file has {}",
                    data.len()
                )
            })?;
        let body = &data[start..end];
        match &kind.to_le_bytes() {
            b"JSON" if chunk == 0 => json = Some(body),
            b"JSON" => return Err(format!("GLB chunk {chunk} is a second JSON chunk")),
            b"BIN\0" if chunk == 0 => return Err("GLB does not start with a JSON chunk".into()),
            b"BIN\0" if bin.is_none() => bin = Some(body),
            _ if chunk == 0 => return Err("GLB does not start with a JSON chunk".into()),
            _ => {}
        }
        at = end;
        chunk += 1;
    }
    json.map(|j| (j, bin))
        .ok_or_else(|| "GLB has no JSON chunk".to_owned())
}

/// One node's world matrix and what it instantiates.
struct Instance {
    node: usize,
    world: DMat4,
}

struct Traversal {
    meshes: Vec<(usize, Instance)>,
    cameras: Vec<(usize, Instance)>,
    lights: Vec<(usize, Instance)>,
}

/// Which accessor encodings a use accepts.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Use {
    Position,
    Normal,
    Color,
    Indices,
}

impl Use {
    fn name(self) -> &'static str {
        match self {
            Self::Position => "POSITION",
            Self::Normal => "NORMAL",
            Self::Color => "COLOR_0",
            Self::Indices => "indices",
        }
    }

    fn expected(self) -> &'static str {
        match self {
            Self::Position | Self::Normal => "VEC3 of FLOAT",
            Self::Color => "VEC3 or VEC4 of FLOAT, normalized UNSIGNED_BYTE or UNSIGNED_SHORT",
            Self::Indices => "SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
        }
    }

    fn accepts(self, ty: Type, c: ComponentType, normalized: bool) -> bool {
        use ComponentType::{F32, U8, U16, U32};
        match self {
            Self::Position | Self::Normal => ty == Type::Vec3 && c == F32,
            Self::Color => {
                matches!(ty, Type::Vec3 | Type::Vec4)
                    && (c == F32 || (normalized && matches!(c, U8 | U16)))
            }
            Self::Indices => ty == Type::Scalar && !normalized && matches!(c, U8 | U16 | U32),
        }
    }
}

fn type_name(ty: Type) -> &'static str {
    match ty {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

fn component_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

fn component_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// Decodes one component (little endian, `bytes.len() == component_size(c)`), applying the
/// glTF normalization rules.
fn decode_component(bytes: &[u8], c: ComponentType, normalized: bool) -> f64 {
    let mut b = [0u8; 4];
    b[..bytes.len()].copy_from_slice(bytes);
    match (c, normalized) {
        (ComponentType::F32, _) => f64::from(f32::from_le_bytes(b)),
        (ComponentType::I8, false) => f64::from(b[0] as i8),
        (ComponentType::I8, true) => (f64::from(b[0] as i8) / 127.0).max(-1.0),
        (ComponentType::U8, false) => f64::from(b[0]),
        (ComponentType::U8, true) => f64::from(b[0]) / 255.0,
        (ComponentType::I16, false) => f64::from(i16::from_le_bytes([b[0], b[1]])),
        (ComponentType::I16, true) => {
            (f64::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0).max(-1.0)
        }
        (ComponentType::U16, false) => f64::from(u16::from_le_bytes([b[0], b[1]])),
        (ComponentType::U16, true) => f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0,
        (ComponentType::U32, false) => f64::from(u32::from_le_bytes(b)),
        (ComponentType::U32, true) => f64::from(u32::from_le_bytes(b)) / f64::from(u32::MAX),
    }
}

/// `-0.0 → 0.0`, so that welding does not split on the sign of zero.
fn canonical(v: Vec3) -> Vec3 {
    v + Vec3::ZERO
}

fn bits(v: Vec3) -> [u32; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

/// `det(M) · M⁻ᵀ` of the linear part (columns `b×c, c×a, a×b`): the normal matrix up to a
/// positive factor once multiplied by `sign(det)`; defined even for singular matrices.
fn normal_matrix(world: &DMat4) -> DMat3 {
    let m = DMat3::from_mat4(*world);
    let (a, b, c) = (m.x_axis, m.y_axis, m.z_axis);
    let cof = DMat3::from_cols(b.cross(c), c.cross(a), a.cross(b));
    if m.determinant() < 0.0 { -cof } else { cof }
}

/// Reads `extras` as JSON (`None` when absent or not an object).
fn extras_object(extras: &json::Extras) -> Option<serde_json::Map<String, serde_json::Value>> {
    let raw = extras.as_ref()?;
    match serde_json::from_str(raw.get()) {
        Ok(serde_json::Value::Object(map)) => Some(map),
        _ => None,
    }
}

/// Up-front memory estimate (DESIGN §10): declared buffer lengths plus, for every mesh
/// instance, [`BYTES_PER_VERTEX`] per `POSITION` element and [`BYTES_PER_INDEX`] per index.
fn estimate(root: &json::Root, traversal: &Traversal) -> u64 {
    let count = |a: Option<&json::Index<json::Accessor>>| {
        a.and_then(|a| root.accessors.get(a.value()))
            .map_or(0, |a| a.count.0)
    };
    let buffers = root
        .buffers
        .iter()
        .fold(0u64, |s, b| s.saturating_add(b.byte_length.0));
    traversal
        .meshes
        .iter()
        .filter_map(|(mesh, _)| root.meshes.get(*mesh))
        .flat_map(|mesh| &mesh.primitives)
        .fold(buffers, |sum, p| {
            let vertices = count(p.attributes.get(&Checked::Valid(Semantic::Positions)));
            let indices = p.indices.as_ref().map_or(vertices, |i| count(Some(i)));
            sum.saturating_add(vertices.saturating_mul(BYTES_PER_VERTEX))
                .saturating_add(indices.saturating_mul(BYTES_PER_INDEX))
        })
}

/// Decodes a `data:` URI with base64 payload.
fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let (header, payload) = uri
        .split_once(',')
        .ok_or_else(|| "data URI without a comma".to_owned())?;
    if !header.ends_with(";base64") {
        return Err("only base64 data URIs are supported".into());
    }
    base64::engine::general_purpose::STANDARD_PAD_INDIFFERENT
        .decode(payload.trim())
        .map_err(|e| format!("bad base64: {e}"))
}

/// Percent-decodes a relative URI into a path (`None` for invalid escapes or UTF-8).
fn uri_to_path(uri: &str) -> Option<PathBuf> {
    let mut out = Vec::with_capacity(uri.len());
    let mut bytes = uri.bytes();
    while let Some(b) = bytes.next() {
        if b == b'%' {
            let hex = [bytes.next()?, bytes.next()?];
            out.push(u8::from_str_radix(std::str::from_utf8(&hex).ok()?, 16).ok()?);
        } else {
            out.push(b);
        }
    }
    String::from_utf8(out).ok().map(PathBuf::from)
}

struct Loader<'a> {
    file: &'a str,
    root: &'a json::Root,
    buffers: Vec<Cow<'a, [u8]>>,
}

/// Welds the vertices of one emitted mesh (see the module doc, step 6).
struct Welder {
    mesh: Mesh,
    /// Source vertex → emitted vertex, `u32::MAX` while unused.
    remap: Vec<u32>,
    table: HashMap<[u32; 9], u32>,
    welded: usize,
}

impl Welder {
    fn new(material: usize, source_vertices: usize, normals: bool, colors: bool) -> Self {
        let mut mesh = Mesh::new(material);
        mesh.normals = normals.then(Vec::new);
        mesh.colors = colors.then(Vec::new);
        Self {
            mesh,
            remap: vec![u32::MAX; source_vertices],
            table: HashMap::new(),
            welded: 0,
        }
    }

    fn vertex(&mut self, i: usize, p: &[Vec3], n: Option<&[Vec3]>, c: Option<&[Rgb]>) -> u32 {
        if self.remap[i] != u32::MAX {
            return self.remap[i];
        }
        let normal = n.map_or(Vec3::ZERO, |n| n[i]);
        let color = c.map_or(Vec3::ZERO, |c| c[i]);
        let mut key = [0u32; 9];
        key[..3].copy_from_slice(&bits(p[i]));
        key[3..6].copy_from_slice(&bits(normal));
        key[6..].copy_from_slice(&bits(color));
        let index = match self.table.entry(key) {
            Entry::Occupied(e) => {
                self.welded += 1;
                *e.get()
            }
            Entry::Vacant(e) => {
                let index = self.mesh.push_vertex(p[i]);
                if let Some(normals) = &mut self.mesh.normals {
                    normals.push(normal);
                }
                if let Some(colors) = &mut self.mesh.colors {
                    colors.push(color);
                }
                *e.insert(index)
            }
        };
        self.remap[i] = index;
        index
    }
}

impl<'a> Loader<'a> {
    fn invalid(&self, reason: impl Into<String>) -> GltfError {
        GltfError::Invalid {
            file: self.file.to_owned(),
            reason: reason.into(),
        }
    }

    /// Required extensions, then the `gltf` crate's validation (guarded against the one index
    /// it does not check before use: a primitive's `POSITION` accessor).
    fn check_document(&self) -> Result<(), GltfError> {
        let root = self.root;
        if let Some(name) = root
            .extensions_required
            .iter()
            .find(|name| !SUPPORTED_EXTENSIONS.contains(&name.as_str()))
        {
            return Err(GltfError::UnsupportedExtension {
                file: self.file.to_owned(),
                name: name.clone(),
                supported: SUPPORTED_EXTENSIONS,
            });
        }
        for (m, mesh) in root.meshes.iter().enumerate() {
            for (p, prim) in mesh.primitives.iter().enumerate() {
                if let Some(a) = prim.attributes.get(&Checked::Valid(Semantic::Positions))
                    && a.value() >= root.accessors.len()
                {
                    return Err(self.invalid(format!(
                        "mesh {m} primitive {p}: POSITION accessor {} does not exist",
                        a.value()
                    )));
                }
            }
        }
        let mut errors = Vec::new();
        root.validate(root, json::Path::new, &mut |path, error| {
            errors.push(format!("{}: {error}", path()));
        });
        if !errors.is_empty() {
            return Err(self.invalid(errors.join("; ")));
        }
        if let Some(b) = root.buffers.iter().position(|b| b.byte_length.0 == 0) {
            return Err(self.invalid(format!(
                "buffer {b} declares byteLength 0 (glTF requires at least 1)"
            )));
        }
        Ok(())
    }

    fn run(
        mut self,
        bin: Option<&'a [u8]>,
        base_dir: Option<&Path>,
        options: &LoadOptions,
    ) -> Result<Loaded, GltfError> {
        let root = self.root;
        let scene_index = options.scene.or(root.scene.map(|s| s.value())).unwrap_or(0);
        let Some(scene) = root.scenes.get(scene_index) else {
            if options.scene.is_some() || !root.scenes.is_empty() {
                return Err(GltfError::NotFound {
                    file: self.file.to_owned(),
                    what: "scene",
                    index: scene_index,
                    count: root.scenes.len(),
                });
            }
            return Err(GltfError::NoGeometry {
                file: self.file.to_owned(),
                reason: "the file defines no scene".into(),
            });
        };
        let traversal = self.traverse(scene)?;
        let mut stats = LoadStats {
            cameras: traversal.cameras.len(),
            estimated_bytes: estimate(root, &traversal),
            ..LoadStats::default()
        };
        self.check_bytes(stats.estimated_bytes, options)?;
        self.load_buffers(bin, base_dir)?;

        let mut materials = root
            .materials
            .iter()
            .enumerate()
            .map(|(i, m)| self.material(i, m))
            .collect::<Result<Vec<_>, _>>()?;
        let mut default_material = None;
        let mut meshes = Vec::new();
        for (mesh_index, instance) in &traversal.meshes {
            let Some(mesh) = root.meshes.get(*mesh_index) else {
                return Err(self.invalid(format!("mesh {mesh_index} does not exist")));
            };
            for (p, prim) in mesh.primitives.iter().enumerate() {
                let material = match prim.material {
                    Some(m) if m.value() < materials.len() => m.value(),
                    Some(m) => return Err(self.invalid(format!("material {m} does not exist"))),
                    None => *default_material.get_or_insert_with(|| {
                        materials.push(Material {
                            base_color: Vec3::ONE,
                            lit: true,
                            double_sided: false,
                        });
                        materials.len() - 1
                    }),
                };
                let what = format!("mesh {mesh_index} primitive {p}");
                if let Some(out) = self.primitive(&what, prim, instance, material, &mut stats)? {
                    meshes.push(out);
                }
            }
        }
        stats.meshes = meshes.len();
        stats.triangles = meshes.iter().map(Mesh::polygon_count).sum();
        stats.vertices = meshes.iter().map(|m| m.positions.len()).sum();
        if stats.triangles == 0 {
            return Err(GltfError::NoGeometry {
                file: self.file.to_owned(),
                reason: format!(
                    "scene {scene_index} has no triangles ({} mesh instances, {} degenerate \
                     triangles, {} point/line primitives)",
                    traversal.meshes.len(),
                    stats.degenerate_triangles,
                    stats.primitives_skipped
                ),
            });
        }

        let lighting = self.lighting(&traversal, &mut stats)?;
        let background = self.background(scene)?;
        let (camera, default_size) = match options.camera {
            Some(n) => {
                let Some((c, instance)) = traversal.cameras.get(n) else {
                    return Err(GltfError::NotFound {
                        file: self.file.to_owned(),
                        what: "camera node",
                        index: n,
                        count: traversal.cameras.len(),
                    });
                };
                self.camera(*c, instance)?
            }
            None => match traversal.cameras.first() {
                Some((c, instance)) => self.camera(*c, instance)?,
                None => (framing_camera(&meshes), None),
            },
        };
        let (width, height) = default_size.unwrap_or(DEFAULT_SIZE);
        self.check_bytes(
            u64::from(width) * u64::from(height) * BYTES_PER_PIXEL,
            options,
        )?;
        Ok(Loaded {
            scene: Scene {
                meshes,
                materials,
                camera,
                lighting,
                background,
                width,
                height,
            },
            default_size,
            stats,
        })
    }

    fn check_bytes(&self, needed: u64, options: &LoadOptions) -> Result<(), GltfError> {
        if needed > options.max_bytes {
            return Err(GltfError::TooLarge {
                file: self.file.to_owned(),
                needed,
                limit: options.max_bytes,
            });
        }
        Ok(())
    }

    fn local_matrix(&self, index: usize, node: &json::Node) -> Result<DMat4, GltfError> {
        let m = if let Some(m) = node.matrix {
            DMat4::from_cols_array(&m.map(f64::from))
        } else {
            let t = node.translation.unwrap_or([0.0; 3]).map(f64::from);
            let s = node.scale.unwrap_or([1.0; 3]).map(f64::from);
            let [x, y, z, w] = node
                .rotation
                .map_or([0.0, 0.0, 0.0, 1.0], |r| r.0.map(f64::from));
            let q = DQuat::from_xyzw(x, y, z, w);
            let len = q.length();
            if !(len > 0.0 && len.is_finite()) {
                return Err(self.invalid(format!("node {index} has a zero or non-finite rotation")));
            }
            DMat4::from_scale_rotation_translation(DVec3::from(s), q / len, DVec3::from(t))
        };
        if let Some(element) = m.to_cols_array().iter().position(|v| !v.is_finite()) {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("the transform of node {index}"),
                element,
            });
        }
        Ok(m)
    }

    /// Depth-first, pre-order, children in file order; each node at most once.
    fn traverse(&self, scene: &json::Scene) -> Result<Traversal, GltfError> {
        let root = self.root;
        let mut seen = vec![false; root.nodes.len()];
        let mut out = Traversal {
            meshes: Vec::new(),
            cameras: Vec::new(),
            lights: Vec::new(),
        };
        let mut stack: Vec<(usize, DMat4)> = scene
            .nodes
            .iter()
            .rev()
            .map(|n| (n.value(), DMat4::IDENTITY))
            .collect();
        while let Some((index, parent)) = stack.pop() {
            let Some(node) = root.nodes.get(index) else {
                return Err(self.invalid(format!("node {index} does not exist")));
            };
            if std::mem::replace(&mut seen[index], true) {
                return Err(self.invalid(format!(
                    "node {index} is reached twice (a cycle or a shared child; glTF nodes form trees)"
                )));
            }
            let world = parent * self.local_matrix(index, node)?;
            let instance = || Instance { node: index, world };
            if let Some(mesh) = node.mesh {
                out.meshes.push((mesh.value(), instance()));
            }
            if let Some(camera) = node.camera {
                out.cameras.push((camera.value(), instance()));
            }
            if let Some(light) = node
                .extensions
                .as_ref()
                .and_then(|e| e.khr_lights_punctual.as_ref())
            {
                out.lights.push((light.light.value(), instance()));
            }
            for child in node.children.iter().flatten().rev() {
                stack.push((child.value(), world));
            }
        }
        Ok(out)
    }

    fn load_buffers(
        &mut self,
        bin: Option<&'a [u8]>,
        base_dir: Option<&Path>,
    ) -> Result<(), GltfError> {
        for (b, buffer) in self.root.buffers.iter().enumerate() {
            let needed = buffer.byte_length.0;
            let missing = |uri: &str, reason: String| GltfError::MissingBuffer {
                file: self.file.to_owned(),
                buffer: b,
                uri: uri.to_owned(),
                reason,
            };
            let data: Cow<'a, [u8]> = match buffer.uri.as_deref() {
                None => Cow::Borrowed(bin.ok_or_else(|| {
                    missing(
                        "GLB binary chunk",
                        "the file has no GLB binary chunk".into(),
                    )
                })?),
                Some(uri) if uri.starts_with("data:") => {
                    Cow::Owned(decode_data_uri(uri).map_err(|r| missing("data URI", r))?)
                }
                Some(uri) => {
                    let relative = uri_to_path(uri)
                        .filter(|p| p.is_relative() && !uri.contains("://"))
                        .ok_or_else(|| {
                            missing(uri, "only relative file URIs are supported".into())
                        })?;
                    let dir = base_dir.ok_or_else(|| {
                        missing(
                            uri,
                            "no base directory to resolve an external buffer".into(),
                        )
                    })?;
                    let path = dir.join(relative);
                    let mut data = Vec::new();
                    std::fs::File::open(&path)
                        .and_then(|f| f.take(needed).read_to_end(&mut data))
                        .map_err(|e| missing(uri, format!("{}: {e}", path.display())))?;
                    Cow::Owned(data)
                }
            };
            if (data.len() as u64) < needed {
                return Err(GltfError::ShortBuffer {
                    file: self.file.to_owned(),
                    buffer: b,
                    needed,
                    got: data.len() as u64,
                });
            }
            self.buffers.push(data);
        }
        Ok(())
    }

    /// The bytes of buffer view `v`, checked against its buffer.
    fn view(&self, v: usize, what: &str) -> Result<&[u8], GltfError> {
        let view = self
            .root
            .buffer_views
            .get(v)
            .ok_or_else(|| self.invalid(format!("{what}: bufferView {v} does not exist")))?;
        let b = view.buffer.value();
        let data = self
            .buffers
            .get(b)
            .ok_or_else(|| self.invalid(format!("bufferView {v}: buffer {b} does not exist")))?;
        let declared = self.root.buffers.get(b).map_or(0, |b| b.byte_length.0);
        let start = view.byte_offset.map_or(0, |o| o.0);
        let end = start.saturating_add(view.byte_length.0);
        if end > declared {
            return Err(GltfError::OutOfBounds {
                file: self.file.to_owned(),
                what: format!("bufferView {v}"),
                within: format!("buffer {b}"),
                needed: end,
                got: declared,
            });
        }
        // `end <= declared <= data.len()` (checked when the buffer was loaded).
        data.get(start as usize..end as usize)
            .ok_or_else(|| self.invalid(format!("bufferView {v} exceeds buffer {b}")))
    }

    /// Checks that `count` elements of `elem` bytes, `stride` apart, from `offset` fit in `len`.
    fn check_range(
        &self,
        what: &str,
        within: String,
        (offset, stride, elem, count): (u64, u64, u64, u64),
        len: usize,
    ) -> Result<(), GltfError> {
        if count == 0 {
            return Ok(());
        }
        let needed = (count - 1)
            .checked_mul(stride)
            .and_then(|s| s.checked_add(offset))
            .and_then(|s| s.checked_add(elem))
            .unwrap_or(u64::MAX);
        if needed > len as u64 {
            return Err(GltfError::OutOfBounds {
                file: self.file.to_owned(),
                what: what.to_owned(),
                within,
                needed,
                got: len as u64,
            });
        }
        Ok(())
    }

    /// Decodes accessor `index` for `usage`: `(components per element, count × components
    /// values)`, normalized integers mapped to floats, sparse substitution applied.
    ///
    /// With `expected`, an accessor of another count is refused before anything is allocated.
    fn read(
        &self,
        index: usize,
        usage: Use,
        expected: Option<usize>,
    ) -> Result<(usize, Vec<f64>), GltfError> {
        let what = format!("{} accessor {index}", usage.name());
        let acc = self
            .root
            .accessors
            .get(index)
            .ok_or_else(|| self.invalid(format!("{what} does not exist")))?;
        let (Checked::Valid(ty), Checked::Valid(component)) = (acc.type_, acc.component_type)
        else {
            return Err(self.invalid(format!("{what} has an invalid type")));
        };
        let c = component.0;
        if !usage.accepts(ty, c, acc.normalized) {
            return Err(GltfError::WrongAccessorType {
                file: self.file.to_owned(),
                semantic: usage.name(),
                accessor: index,
                found: format!(
                    "{} of {}{}",
                    type_name(ty),
                    if acc.normalized { "normalized " } else { "" },
                    component_name(c)
                ),
                expected: usage.expected(),
            });
        }
        // Accepted types are SCALAR or VECn: elements are `dims` packed components.
        let dims = ty.multiplicity();
        let csize = component_size(c);
        let elem = dims * csize;
        let count = usize::try_from(acc.count.0)
            .map_err(|_| self.invalid(format!("{what}: count {} is too large", acc.count.0)))?;
        if let Some(n) = expected
            && n != count
        {
            return Err(self.invalid(format!("{what} has {count} elements but POSITION has {n}")));
        }
        let total = count
            .checked_mul(dims)
            .ok_or_else(|| self.invalid(format!("{what}: count {count} is too large")))?;
        // All ranges are checked before anything is allocated.
        let dense = match acc.buffer_view {
            Some(v) => {
                let bytes = self.view(v.value(), &what)?;
                let stride = match self
                    .root
                    .buffer_views
                    .get(v.value())
                    .and_then(|v| v.byte_stride)
                {
                    Some(s) if s.0 < elem => {
                        return Err(self.invalid(format!(
                            "{what}: byteStride {} is shorter than an element ({elem} bytes)",
                            s.0
                        )));
                    }
                    Some(s) => s.0,
                    None => elem,
                };
                let offset = acc.byte_offset.map_or(0, |o| o.0);
                self.check_range(
                    &what,
                    format!("bufferView {}", v.value()),
                    (offset, stride as u64, elem as u64, count as u64),
                    bytes.len(),
                )?;
                // In range: offset + (count − 1)·stride + elem ≤ bytes.len().
                Some((bytes, offset as usize, stride))
            }
            None => None,
        };
        let sparse = match &acc.sparse {
            Some(sparse) => {
                let n = sparse.count.0;
                if n > acc.count.0 {
                    return Err(self.invalid(format!(
                        "{what}: sparse count {n} exceeds the accessor count {count}"
                    )));
                }
                let Checked::Valid(ic) = sparse.indices.component_type else {
                    return Err(self.invalid(format!("{what}: invalid sparse index type")));
                };
                let isize = component_size(ic.0);
                let iview = sparse.indices.buffer_view.value();
                let ibytes = self.view(iview, &what)?;
                let ioff = sparse.indices.byte_offset.0;
                let vview = sparse.values.buffer_view.value();
                let vbytes = self.view(vview, &what)?;
                let voff = sparse.values.byte_offset.0;
                let range = (ioff, isize as u64, isize as u64, n);
                let within = |v: usize| format!("bufferView {v}");
                self.check_range(
                    &format!("{what} (sparse indices)"),
                    within(iview),
                    range,
                    ibytes.len(),
                )?;
                let range = (voff, elem as u64, elem as u64, n);
                self.check_range(
                    &format!("{what} (sparse values)"),
                    within(vview),
                    range,
                    vbytes.len(),
                )?;
                // In range, and n ≤ count: the casts below are lossless.
                Some((
                    n as usize,
                    ic.0,
                    (ibytes, ioff as usize),
                    (vbytes, voff as usize),
                ))
            }
            None => None,
        };
        let decode = |bytes: &[u8], at: usize, dst: &mut [f64]| {
            for (k, v) in dst.iter_mut().enumerate() {
                let s = at + k * csize;
                *v = decode_component(&bytes[s..s + csize], c, acc.normalized);
            }
        };
        let mut out = vec![0.0; total];
        if let Some((bytes, offset, stride)) = dense {
            for (i, dst) in out.chunks_exact_mut(dims).enumerate() {
                decode(bytes, offset + i * stride, dst);
            }
        }
        if let Some((n, ic, (ibytes, ioff), (vbytes, voff))) = sparse {
            let isize = component_size(ic);
            for k in 0..n {
                let at = ioff + k * isize;
                let target = decode_component(&ibytes[at..at + isize], ic, false) as u64;
                if target >= count as u64 {
                    return Err(GltfError::IndexOutOfRange {
                        file: self.file.to_owned(),
                        what: format!("{what}, sparse entry {k}"),
                        index: target,
                        count: count as u64,
                    });
                }
                let t = target as usize * dims;
                decode(vbytes, voff + k * elem, &mut out[t..t + dims]);
            }
        }
        Ok((dims, out))
    }

    /// Reads the attribute `semantic` of `prim` if present, checking its count and finiteness.
    fn attribute(
        &self,
        what: &str,
        prim: &json::mesh::Primitive,
        semantic: Semantic,
        usage: Use,
        vertices: Option<usize>,
    ) -> Result<Option<(usize, Vec<f64>)>, GltfError> {
        let Some(index) = prim.attributes.get(&Checked::Valid(semantic)) else {
            return Ok(None);
        };
        let (dims, values) = self.read(index.value(), usage, vertices)?;
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("{what}: {} accessor {}", usage.name(), index.value()),
                element: k / dims,
            });
        }
        Ok(Some((dims, values)))
    }

    fn primitive(
        &self,
        what: &str,
        prim: &json::mesh::Primitive,
        instance: &Instance,
        material: usize,
        stats: &mut LoadStats,
    ) -> Result<Option<Mesh>, GltfError> {
        let mode = match prim.mode {
            Checked::Valid(m @ (Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan)) => m,
            Checked::Valid(_) => {
                stats.primitives_skipped += 1;
                return Ok(None);
            }
            Checked::Invalid => return Err(self.invalid(format!("{what}: invalid mode"))),
        };
        let world = &instance.world;
        let Some((_, pos)) =
            self.attribute(what, prim, Semantic::Positions, Use::Position, None)?
        else {
            return Err(self.invalid(format!("{what} has no POSITION")));
        };
        let n = pos.len() / 3;
        let positions: Vec<Vec3> = pos
            .chunks_exact(3)
            .map(|p| {
                canonical(
                    world
                        .transform_point3(DVec3::new(p[0], p[1], p[2]))
                        .as_vec3(),
                )
            })
            .collect();
        if let Some(element) = positions.iter().position(|p| !p.is_finite()) {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("{what}: world-space POSITION (node {})", instance.node),
                element,
            });
        }
        let nm = normal_matrix(world);
        let normals: Option<Vec<Vec3>> = self
            .attribute(what, prim, Semantic::Normals, Use::Normal, Some(n))?
            .map(|(_, v)| {
                v.chunks_exact(3)
                    .map(|c| {
                        canonical(
                            (nm * DVec3::new(c[0], c[1], c[2]))
                                .normalize_or_zero()
                                .as_vec3(),
                        )
                    })
                    .collect()
            });
        let colors: Option<Vec<Rgb>> = self
            .attribute(what, prim, Semantic::Colors(0), Use::Color, Some(n))?
            .map(|(dims, v)| {
                v.chunks_exact(dims)
                    .map(|c| canonical(DVec3::new(c[0], c[1], c[2]).as_vec3()))
                    .collect()
            });
        if let Some(element) = colors.iter().flatten().position(|c| !c.is_finite()) {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("{what}: COLOR_0 (as f32)"),
                element,
            });
        }
        let indices: Vec<u32> = match prim.indices {
            Some(a) => {
                let (_, v) = self.read(a.value(), Use::Indices, None)?;
                // Decoded from unsigned integers of at most 32 bits: exact.
                let indices: Vec<u32> = v.iter().map(|&i| i as u32).collect();
                if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
                    return Err(GltfError::IndexOutOfRange {
                        file: self.file.to_owned(),
                        what: format!("{what}: indices accessor {}", a.value()),
                        index: u64::from(bad),
                        count: n as u64,
                    });
                }
                indices
            }
            None => {
                let n = u32::try_from(n)
                    .map_err(|_| self.invalid(format!("{what}: more than 2³² vertices")))?;
                (0..n).collect()
            }
        };

        let triangles: Vec<[u32; 3]> = match mode {
            Mode::TriangleStrip => (0..indices.len().saturating_sub(2))
                .map(|i| {
                    let t = [indices[i], indices[i + 1], indices[i + 2]];
                    if i % 2 == 0 { t } else { [t[1], t[0], t[2]] }
                })
                .collect(),
            Mode::TriangleFan => (1..indices.len().saturating_sub(1))
                .map(|i| [indices[i], indices[i + 1], indices[0]])
                .collect(),
            _ => {
                stats.leftover_indices += indices.len() % 3;
                indices
                    .chunks_exact(3)
                    .map(|t| [t[0], t[1], t[2]])
                    .collect()
            }
        };
        let mirrored = world.determinant() < 0.0;
        let mut welder = Welder::new(material, n, normals.is_some(), colors.is_some());
        for [a, b, c] in triangles {
            let (a, b, c) = (a as usize, b as usize, c as usize);
            let [pa, pb, pc] = [a, b, c].map(|i| positions[i].as_dvec3());
            if a == b || b == c || a == c || (pb - pa).cross(pc - pa) == DVec3::ZERO {
                stats.degenerate_triangles += 1;
                continue;
            }
            let order = if mirrored { [a, c, b] } else { [a, b, c] };
            let tri =
                order.map(|i| welder.vertex(i, &positions, normals.as_deref(), colors.as_deref()));
            welder.mesh.push_polygon(&tri);
        }
        stats.vertices_welded += welder.welded;
        if let Some(normals) = &welder.mesh.normals {
            stats.zero_normals += normals.iter().filter(|n| **n == Vec3::ZERO).count();
        }
        Ok((welder.mesh.polygon_count() > 0).then_some(welder.mesh))
    }

    fn material(&self, index: usize, m: &json::Material) -> Result<Material, GltfError> {
        let [r, g, b, _] = m.pbr_metallic_roughness.base_color_factor.0;
        let base_color = Vec3::new(r, g, b);
        if !base_color.is_finite() {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("baseColorFactor of material {index}"),
                element: 0,
            });
        }
        let unlit = m.extensions.as_ref().is_some_and(|e| e.unlit.is_some());
        Ok(Material {
            base_color,
            lit: !unlit,
            double_sided: m.double_sided,
        })
    }

    fn lighting(
        &self,
        traversal: &Traversal,
        stats: &mut LoadStats,
    ) -> Result<Lighting, GltfError> {
        use json::extensions::scene::khr_lights_punctual::Type as LightType;
        let all: &[json::extensions::scene::khr_lights_punctual::Light] = self.root.as_ref();
        let mut chosen = None;
        for (l, instance) in &traversal.lights {
            let light = all
                .get(*l)
                .ok_or_else(|| self.invalid(format!("light {l} does not exist")))?;
            match light.type_ {
                Checked::Valid(LightType::Directional) if chosen.is_none() => {
                    chosen = Some((light, instance));
                }
                Checked::Valid(LightType::Directional) => stats.directional_lights_ignored += 1,
                _ => stats.other_lights_ignored += 1,
            }
        }
        let Some((light, instance)) = chosen else {
            return Ok(Lighting::default());
        };
        let to_light = instance
            .world
            .transform_vector3(DVec3::Z)
            .normalize_or_zero()
            .as_vec3();
        let color = Vec3::from(light.color) * light.intensity;
        if to_light == Vec3::ZERO || !to_light.is_finite() || !color.is_finite() {
            return Err(self.invalid(format!(
                "the directional light of node {} has a degenerate direction or a non-finite colour",
                instance.node
            )));
        }
        Ok(Lighting {
            to_light,
            color,
            ..Lighting::default()
        })
    }

    fn background(&self, scene: &json::Scene) -> Result<Rgb, GltfError> {
        let Some(value) = extras_object(&scene.extras).and_then(|mut e| e.remove("background"))
        else {
            return Ok(Vec3::ZERO);
        };
        let rgb: Option<Vec<f32>> = value.as_array().and_then(|a| {
            a.iter()
                .map(|v| v.as_f64().map(|v| v as f32).filter(|v| v.is_finite()))
                .collect()
        });
        match rgb.as_deref() {
            Some(&[r, g, b]) => Ok(Vec3::new(r, g, b)),
            _ => Err(self.invalid(format!(
                "scene extras \"background\" must be [r, g, b] with finite numbers, got {value}"
            ))),
        }
    }

    /// The `{"width", "height"}` of the camera's extras, else its node's.
    fn extras_size(
        &self,
        camera: &json::Camera,
        node: usize,
    ) -> Result<Option<(u32, u32)>, GltfError> {
        let node_extras = self
            .root
            .nodes
            .get(node)
            .and_then(|n| extras_object(&n.extras));
        let Some(map) = extras_object(&camera.extras)
            .filter(|m| m.contains_key("width") || m.contains_key("height"))
            .or(node_extras)
        else {
            return Ok(None);
        };
        let dim = |key: &str| {
            map.get(key)
                .and_then(serde_json::Value::as_u64)
                .and_then(|v| u32::try_from(v).ok())
                .filter(|&v| v > 0)
        };
        match (
            map.contains_key("width") || map.contains_key("height"),
            dim("width"),
            dim("height"),
        ) {
            (false, _, _) => Ok(None),
            (true, Some(w), Some(h)) => Ok(Some((w, h))),
            _ => Err(self.invalid(format!(
                "camera extras need both \"width\" and \"height\" as positive integers, got {}",
                serde_json::Value::Object(map.clone())
            ))),
        }
    }

    fn camera(
        &self,
        index: usize,
        instance: &Instance,
    ) -> Result<(Camera, Option<(u32, u32)>), GltfError> {
        use json::camera::Type as CameraType;
        let camera = self
            .root
            .cameras
            .get(index)
            .ok_or_else(|| self.invalid(format!("camera {index} does not exist")))?;
        let bad = |reason: &str| self.invalid(format!("camera {index}: {reason}"));
        let det = instance.world.determinant();
        if det == 0.0 || !det.is_finite() {
            return Err(bad("its node has a singular transform"));
        }
        let view = instance.world.inverse().as_mat4();
        let positive = |v: f32| v > 0.0 && v.is_finite();
        let (projection, znear, zfar) =
            match (camera.type_, &camera.perspective, &camera.orthographic) {
                (Checked::Valid(CameraType::Perspective), Some(p), _) => {
                    if !(positive(p.yfov) && p.yfov < std::f32::consts::PI) {
                        return Err(bad("yfov must be in (0, π)"));
                    }
                    if p.aspect_ratio.is_some_and(|a| !positive(a)) {
                        return Err(bad("aspectRatio must be positive"));
                    }
                    if !positive(p.znear) || p.zfar.is_some_and(|f| !(f > p.znear && f.is_finite()))
                    {
                        return Err(bad("needs 0 < znear < zfar"));
                    }
                    let projection = Projection::Perspective {
                        yfov: p.yfov,
                        aspect: p.aspect_ratio,
                    };
                    (projection, p.znear, p.zfar)
                }
                (Checked::Valid(CameraType::Orthographic), _, Some(o)) => {
                    if !(o.xmag != 0.0 && o.ymag != 0.0 && o.xmag.is_finite() && o.ymag.is_finite())
                    {
                        return Err(bad("xmag and ymag must be finite and non-zero"));
                    }
                    if !(o.znear >= 0.0 && o.zfar > o.znear && o.zfar.is_finite()) {
                        return Err(bad("needs 0 <= znear < zfar"));
                    }
                    let projection = Projection::Orthographic {
                        xmag: o.xmag,
                        ymag: o.ymag,
                    };
                    (projection, o.znear, Some(o.zfar))
                }
                _ => return Err(bad("its type does not match its parameters")),
            };
        let camera_out = Camera {
            view,
            projection,
            znear,
            zfar,
        };
        Ok((camera_out, self.extras_size(camera, instance.node)?))
    }
}

/// The camera used when the scene has none (module doc, step 9).
fn framing_camera(meshes: &[Mesh]) -> Camera {
    let (lo, hi) = meshes
        .iter()
        .flat_map(|m| &m.positions)
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.as_dvec3()), hi.max(p.as_dvec3()))
        });
    let center = (lo + hi) / 2.0;
    let radius = match (hi - lo).length() / 2.0 {
        r if r > 0.0 => r,
        _ => 1.0,
    };
    let distance = radius / (f64::from(DEFAULT_YFOV) / 2.0).sin();
    let eye = center + DEFAULT_VIEW_DIRECTION.as_dvec3().normalize() * distance;
    Camera::look_at(
        eye.as_vec3(),
        center.as_vec3(),
        DEFAULT_YFOV,
        ((distance - radius) / 2.0) as f32,
        Some(((distance + radius) * 2.0) as f32),
    )
}
