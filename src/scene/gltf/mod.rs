//! glTF 2.0 loader: a `.gltf` (external `.bin` files or `data:` URIs) or `.glb` file becomes a
//! world-space [`Scene`] of triangles, and no glTF type leaves this module.
//!
//! Crow's renderer (and every method here) consumes a list of polygons with colours at their
//! vertices; this module is the way real scenes get into that list. What it does, in order:
//!
//! 1. **Container.** A `.glb` is split by our own chunk parser (header, `JSON` chunk, first
//!    `BIN\0` chunk; unknown chunks are skipped); anything else must be JSON. The JSON is parsed
//!    and validated by the `gltf` crate's `json` module. Required extensions other than
//!    [`SUPPORTED_EXTENSIONS`] are refused by name, and so is an `asset.version` other than
//!    2.x. External buffers are relative file URIs that must resolve inside the file's folder
//!    ([`LoadOptions::allow_outside_folder`] lifts that) or `data:` URIs.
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
//!    unsigned byte/short (a `VEC4`'s alpha, in [0, 1], is kept for `MASK` and `BLEND`
//!    materials as [`Mesh::alphas`]); indices unsigned
//!    byte/short/int. Other attributes (texture coordinates, tangents, joints) are ignored.
//! 5. **Primitives.** Modes triangles, triangle strip and triangle fan become triangles, in the
//!    windings the glTF specification gives; points and lines are skipped and counted
//!    ([`LoadStats::primitives_skipped`]); a triangle list whose length is not a multiple of 3
//!    is refused. Triangles with a repeated index or exactly zero area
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
//! 7. **Materials**: `baseColorFactor` (linear; a component outside [0, 1],
//!    which the specification forbids, is refused, not clamped), `alphaMode` and
//!    `alphaCutoff` (finite, ≥ 0) with the factor's alpha ([`Material::alpha`]; `MASK` meshes
//!    are cut to their kept part after loading, [`alpha::apply_masks`]), `doubleSided`,
//!    `KHR_materials_unlit`, and `emissiveFactor` times `KHR_materials_emissive_strength`
//!    (each factor in [0, 1], the strength finite and ≥ 0), added after lighting. Emission is
//!    added to unlit materials too: their text ignores the PBR properties "related to lighting
//!    or color", but exported unlit assets keep their colour there (black base colour, colour
//!    in `emissiveFactor`), and showing it is what makes them recognisable. Primitives without
//!    a material get glTF's default material (white, lit, single-sided, no emission), appended
//!    after the file's materials. `COLOR_0` becomes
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
//!
//! The steps live in their own modules: `container` (1, buffers), `traversal` (2, 3),
//! `accessor` (4), `primitive` (5), `weld` (6), `material` (7, 8), `camera` (9, 10) and
//! `error`; this module holds the options, the counters and the driver.

mod accessor;
mod camera;
mod container;
mod error;
mod material;
mod primitive;
mod texture;
mod traversal;
mod weld;

use std::borrow::Cow;
use std::path::Path;

use glam::Vec3;
use gltf::json;
use gltf::json::mesh::Semantic;
use gltf::json::validation::{Checked, Validate};

use super::{AlphaMode, Material, Mesh, Scene, alpha};
use camera::framing_camera;
use container::split_container;
pub use error::GltfError;
use texture::Textures;
use traversal::estimate;

/// Required extensions this loader understands; any other name in `extensionsRequired` is
/// refused with [`GltfError::UnsupportedExtension`].
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_unlit",
    "KHR_materials_emissive_strength",
];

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
    /// Reads external buffers whose relative URI resolves outside the file's folder (after
    /// `..` and symbolic links); default `false`: such a file is refused, so a file cannot
    /// make the loader read `../../etc/passwd` or a device.
    pub allow_outside_folder: bool,
}

impl LoadOptions {
    /// Default scene, first camera, 2 GiB.
    pub const DEFAULT: Self = Self {
        scene: None,
        camera: None,
        max_bytes: DEFAULT_MAX_BYTES,
        allow_outside_folder: false,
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

    /// Allows (or refuses) external buffers outside the file's folder.
    pub const fn with_outside_folder(mut self, allow: bool) -> Self {
        self.allow_outside_folder = allow;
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
    /// Textures decoded (one per image and pair of wrap modes).
    pub textures: usize,
    /// Material textures not drawn because their image is not PNG or JPEG (KTX2, WebP, …)
    /// or comes only from an extension; the material shows its factors there.
    pub textures_unsupported: usize,
    /// What the `MASK` materials' cut did ([`alpha::apply_masks`]).
    pub alpha_mask: alpha::MaskStats,
    /// Triangles of `BLEND` materials whose vertex alphas differ: their opacity is the mean.
    pub blend_alpha_averaged: usize,
    /// Meshes of `BLEND` materials whose base-colour texture has alpha below 1: that alpha is
    /// not used (the opacity is the factor times the vertex alpha).
    pub blend_texture_alpha_ignored: usize,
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
            what: "the file".into(),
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

struct Loader<'a> {
    file: &'a str,
    root: &'a json::Root,
    buffers: Vec<Cow<'a, [u8]>>,
}

impl<'a> Loader<'a> {
    pub(super) fn invalid(&self, reason: impl Into<String>) -> GltfError {
        GltfError::Invalid {
            file: self.file.to_owned(),
            reason: reason.into(),
        }
    }

    /// The version (2.x, and a `minVersion` of at most 2.0), required extensions, then the
    /// `gltf` crate's validation (guarded against the one index it does not check before use:
    /// a primitive's `POSITION` accessor). `POSITION`'s `min` and `max`, which the loader
    /// does not use, are not required: a file without them (as exporters write when a
    /// position is NaN) gets the message of what is wrong with its values.
    pub(super) fn check_document(&self) -> Result<(), GltfError> {
        let root = self.root;
        let version = |v: &str| {
            let (major, minor) = v.split_once('.')?;
            Some((major.parse::<u32>().ok()?, minor.parse::<u32>().ok()?))
        };
        let asset = &root.asset;
        match version(&asset.version) {
            Some((2, _)) => {}
            _ => {
                return Err(self.invalid(format!(
                    "asset.version is \"{}\"; only glTF 2.x is supported",
                    asset.version
                )));
            }
        }
        if let Some(min) = &asset.min_version
            && version(min).is_none_or(|v| v > (2, 0))
        {
            return Err(self.invalid(format!(
                "asset.minVersion is \"{min}\"; this loader reads glTF 2.0"
            )));
        }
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
            let path = path().to_string();
            let bound =
                path.ends_with("[\"POSITION\"].min") || path.ends_with("[\"POSITION\"].max");
            if !bound {
                errors.push(format!("{path}: {error}"));
            }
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

    pub(super) fn run(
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
        self.check_bytes(
            || "loading its buffers and meshes".into(),
            stats.estimated_bytes,
            options,
        )?;
        self.load_buffers(bin, base_dir, options.allow_outside_folder)?;

        let mut materials = root
            .materials
            .iter()
            .enumerate()
            .map(|(i, m)| self.material(i, m))
            .collect::<Result<Vec<_>, _>>()?;
        let mut textures = Textures::new(base_dir, options);
        let material_textures = root
            .materials
            .iter()
            .enumerate()
            .map(|(i, m)| self.material_textures(i, m, &mut textures, &mut stats))
            .collect::<Result<Vec<_>, _>>()?;
        stats.textures = textures.loaded.len();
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
                            lit: true,
                            ..Material::unlit(Vec3::ONE)
                        });
                        materials.len() - 1
                    }),
                };
                let what = format!("mesh {mesh_index} primitive {p}");
                let maps = material_textures.get(material).cloned().unwrap_or_default();
                let uses_alpha = materials[material].alpha.mode != AlphaMode::Opaque;
                let of = (material, &maps, uses_alpha);
                if let Some(out) = self.primitive(&what, prim, instance, of, &mut stats)? {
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
            || {
                let asks = if default_size.is_some() {
                    "its camera asks for"
                } else {
                    "by default"
                };
                format!("the {width}x{height} image {asks} ({BYTES_PER_PIXEL} bytes per pixel)")
            },
            u64::from(width) * u64::from(height) * BYTES_PER_PIXEL,
            options,
        )?;
        let mut scene = Scene {
            meshes,
            materials,
            camera,
            lighting,
            background,
            width,
            height,
        };
        stats.alpha_mask = alpha::apply_masks(&mut scene);
        stats.blend_alpha_averaged = alpha::blend_alpha_averaged(&scene);
        stats.blend_texture_alpha_ignored = scene
            .meshes
            .iter()
            .filter(|m| {
                scene.materials[m.material].alpha.mode == AlphaMode::Blend
                    && m.base_texture
                        .as_ref()
                        .is_some_and(|t| t.texture.texels().iter().any(|t| t.w < 1.0))
            })
            .count();
        Ok(Loaded {
            scene,
            default_size,
            stats,
        })
    }

    pub(super) fn check_bytes(
        &self,
        what: impl FnOnce() -> String,
        needed: u64,
        options: &LoadOptions,
    ) -> Result<(), GltfError> {
        if needed > options.max_bytes {
            return Err(GltfError::TooLarge {
                file: self.file.to_owned(),
                what: what(),
                needed,
                limit: options.max_bytes,
            });
        }
        Ok(())
    }
}
