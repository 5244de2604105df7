//! The world-space scene model: meshes of indexed convex polygons, materials, one camera, a
//! directional light plus ambient, and the image size and background that the scene asks for.
//! A `Scene` comes from a built-in pattern ([`patterns`]) or a glTF file ([`gltf`]); the
//! projection stage (`geometry::project`) turns it into the `ScreenScene` every method sees.

pub mod alpha;
pub mod gltf;
pub mod patterns;
pub mod source;

use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3};

use crate::texture::Texture;

/// Linear RGB, `f32` per channel.
pub type Rgb = Vec3;

/// Everything needed to render one image.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Meshes in world space (node transforms already applied).
    pub meshes: Vec<Mesh>,
    /// Materials, indexed by [`Mesh::material`].
    pub materials: Vec<Material>,
    pub camera: Camera,
    pub lighting: Lighting,
    /// Linear RGB behind everything.
    pub background: Rgb,
    /// The image size the scene was made for, pixels.
    pub width: u32,
    pub height: u32,
}

impl Scene {
    /// A scene for a `width × height` image (the size is given here only), built by adding
    /// meshes: at first no meshes, the 1:1 pixel camera
    /// ([`Camera::pixel_orthographic`]: world `(X, Y)` at pixel `(X + W/2, H/2 − Y)`), the
    /// default lighting and a black background.
    ///
    /// ```
    /// use prefilter::prelude::*;
    /// let mut tri = Mesh::new(0);
    /// tri.push_polygon_at(&[Vec3::new(-20.0, -10.0, 0.0), Vec3::new(20.0, -10.0, 0.0), Vec3::new(0.0, 15.0, 0.0)]);
    /// let scene = Scene::builder(64, 48).mesh(tri, Material::unlit(Vec3::ONE)).build();
    /// let rendered = prefilter::render(&scene, &Method::Point, Filter::Box).unwrap();
    /// assert_eq!(rendered.image.get(32, 24), Vec3::ONE);
    /// ```
    pub fn builder(width: u32, height: u32) -> SceneBuilder {
        SceneBuilder {
            scene: Scene {
                meshes: Vec::new(),
                materials: Vec::new(),
                camera: Camera::pixel_orthographic(width, height),
                lighting: Lighting::default(),
                background: Vec3::ZERO,
                width,
                height,
            },
        }
    }
}

/// Builds a [`Scene`] ([`Scene::builder`]); every setter states what it replaces.
#[derive(Clone, Debug)]
#[must_use = "a builder does nothing until `build`"]
pub struct SceneBuilder {
    scene: Scene,
}

impl SceneBuilder {
    /// Adds `mesh`, drawn with `material` (its [`Mesh::material`] is set to it).
    pub fn mesh(mut self, mut mesh: Mesh, material: Material) -> Self {
        mesh.material = self.scene.materials.len();
        self.scene.materials.push(material);
        self.scene.meshes.push(mesh);
        self
    }

    /// Replaces the 1:1 pixel camera.
    pub fn camera(mut self, camera: Camera) -> Self {
        self.scene.camera = camera;
        self
    }

    /// Replaces the default light and ambient.
    pub fn lighting(mut self, lighting: Lighting) -> Self {
        self.scene.lighting = lighting;
        self
    }

    /// Replaces the black background (linear RGB).
    pub fn background(mut self, background: Rgb) -> Self {
        self.scene.background = background;
        self
    }

    /// The scene, its [`AlphaMode::Mask`] meshes cut to what they keep
    /// ([`alpha::apply_masks`]).
    pub fn build(mut self) -> Scene {
        alpha::apply_masks(&mut self.scene);
        self.scene
    }
}

/// A mesh of convex, planar polygons sharing an indexed vertex array. Shared vertex indices
/// are what the adjacent-polygon list (DESIGN §6) follows; vertices split where normals or
/// colours jump mark creases and colour boundaries.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// World-space positions.
    pub positions: Vec<Vec3>,
    /// Optional per-vertex unit normals (world space). Without them lit polygons are shaded
    /// with their face normal.
    pub normals: Option<Vec<Vec3>>,
    /// Optional per-vertex linear colours, multiplied into the material's base colour.
    pub colors: Option<Vec<Rgb>>,
    /// Optional per-vertex alpha (glTF `COLOR_0`'s fourth component), multiplied into the
    /// material's [`Alpha::factor`]; used by [`AlphaMode::Mask`] and [`AlphaMode::Blend`].
    pub alphas: Option<Vec<f32>>,
    /// Vertex indices of all polygons, concatenated.
    pub indices: Vec<u32>,
    /// Polygon `k` is `indices[offsets[k]..offsets[k + 1]]`; `offsets[0] = 0`.
    pub offsets: Vec<u32>,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// The material's base-colour texture: its texels multiply the colour.
    pub base_texture: Option<MeshTexture>,
    /// The material's emissive texture: its texels multiply [`Material::emissive`].
    pub emissive_texture: Option<MeshTexture>,
}

/// A texture a mesh's material applies, with the mesh's coordinates into it.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshTexture {
    /// The texture (linear RGBA, shared by every mesh that uses it).
    pub texture: Arc<Texture>,
    /// Texture coordinates of every vertex (glTF's: `(0, 0)` is the image's top-left
    /// corner, `(1, 1)` its bottom-right), any transform already applied.
    pub uv: Vec<Vec2>,
}

impl Mesh {
    /// An empty mesh using `material`.
    pub fn new(material: usize) -> Self {
        Self {
            offsets: vec![0],
            material,
            ..Self::default()
        }
    }

    /// Appends a vertex and returns its index.
    pub fn push_vertex(&mut self, position: Vec3) -> u32 {
        self.positions.push(position);
        (self.positions.len() - 1) as u32
    }

    /// Appends a vertex with a colour (the mesh must carry colours for all its vertices).
    pub fn push_colored_vertex(&mut self, position: Vec3, color: Rgb) -> u32 {
        self.colors.get_or_insert_with(Vec::new).push(color);
        self.push_vertex(position)
    }

    /// Appends a polygon given by vertex indices, in either winding (the winding decides which
    /// side faces the viewer, counter-clockwise seen from the front as in glTF).
    pub fn push_polygon(&mut self, vertices: &[u32]) {
        self.indices.extend_from_slice(vertices);
        self.offsets.push(self.indices.len() as u32);
    }

    /// Appends a polygon of new vertices at `positions`.
    pub fn push_polygon_at(&mut self, positions: &[Vec3]) {
        let first = self.positions.len() as u32;
        self.positions.extend_from_slice(positions);
        let idx: Vec<u32> = (first..first + positions.len() as u32).collect();
        self.push_polygon(&idx);
    }

    /// Number of polygons.
    pub fn polygon_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The vertex indices of polygon `k`.
    pub fn polygon(&self, k: usize) -> &[u32] {
        &self.indices[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }

    /// All polygons in order.
    pub fn polygons(&self) -> impl Iterator<Item = &[u32]> {
        (0..self.polygon_count()).map(|k| self.polygon(k))
    }
}

/// Surface appearance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Linear RGB base colour.
    pub base_color: Rgb,
    /// Lit by the scene's light and ambient; unlit materials show `base_color` as it is.
    pub lit: bool,
    /// Rendered from both sides (not back-face culled).
    pub double_sided: bool,
    /// Linear RGB light the surface emits (glTF `emissiveFactor` times
    /// `KHR_materials_emissive_strength`), added after lighting, to unlit materials too.
    pub emissive: Rgb,
    /// How the material's alpha is used ([`alpha`]).
    pub alpha: Alpha,
}

impl Material {
    /// An unlit, single-sided material of one colour: what most test patterns use.
    pub const fn unlit(base_color: Rgb) -> Self {
        Self {
            base_color,
            lit: false,
            double_sided: false,
            emissive: Rgb::ZERO,
            alpha: Alpha::OPAQUE,
        }
    }
}

/// A material's alpha: the factor (glTF `baseColorFactor`'s fourth component) and the mode
/// that says what it means.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Alpha {
    /// In `[0, 1]`; multiplied by the vertex alpha ([`Mesh::alphas`]) where there is one.
    pub factor: f32,
    pub mode: AlphaMode,
}

impl Alpha {
    /// Opaque, factor 1.
    pub const OPAQUE: Alpha = Alpha {
        factor: 1.0,
        mode: AlphaMode::Opaque,
    };
}

/// glTF's `alphaMode` (2.0 §3.9.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored: the surface is opaque.
    Opaque,
    /// The surface exists where its alpha is at least `cutoff` and nowhere else; the cut is
    /// geometry ([`alpha::apply_masks`]): the projection sees only what is kept.
    Mask { cutoff: f32 },
    /// The surface is composited over what lies behind it with its alpha as opacity.
    Blend,
}

/// How camera space maps to the image. The camera looks down `-Z` of camera space with `+Y`
/// up, as in glTF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Orthographic with half-extents `xmag`, `ymag` (world units). `xmag = W/2`,
    /// `ymag = H/2` maps world `(X, Y)` to pixel `(X + W/2, H/2 - Y)` (DESIGN §1).
    Orthographic { xmag: f32, ymag: f32 },
    /// Perspective with vertical field of view `yfov` (radians) and an aspect ratio
    /// (width / height); `None` uses the image's.
    Perspective { yfov: f32, aspect: Option<f32> },
}

/// A camera: placement, projection and depth range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World → camera transform (the inverse of the camera node's world matrix).
    pub view: Mat4,
    pub projection: Projection,
    /// Distance of the near plane, `> 0`.
    pub znear: f32,
    /// Distance of the far plane; `None` is an infinite projection.
    pub zfar: Option<f32>,
}

impl Camera {
    /// The orthographic camera of DESIGN §1 for a `width × height` image: looking down `-Z`
    /// from `z = +1000`, world `(X, Y)` at pixel `(X + W/2, H/2 - Y)`, depth range 0…2000.
    pub fn pixel_orthographic(width: u32, height: u32) -> Self {
        Self {
            view: Mat4::from_translation(Vec3::new(0.0, 0.0, -1000.0)),
            projection: Projection::Orthographic {
                xmag: width as f32 / 2.0,
                ymag: height as f32 / 2.0,
            },
            znear: 0.0,
            zfar: Some(2000.0),
        }
    }

    /// A perspective camera at `eye` looking at `target` with `+Y` up.
    pub fn look_at(eye: Vec3, target: Vec3, yfov: f32, znear: f32, zfar: Option<f32>) -> Self {
        Self {
            view: glam::camera::rh::view::look_at_mat4(eye, target, Vec3::Y),
            projection: Projection::Perspective { yfov, aspect: None },
            znear,
            zfar,
        }
    }
}

/// A directional light plus ambient (DESIGN: Gouraud shading at vertices).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    /// Unit vector pointing from the surface towards the light (world space).
    pub to_light: Vec3,
    /// Linear RGB light colour times intensity.
    pub color: Rgb,
    /// Linear RGB ambient term.
    pub ambient: Rgb,
}

impl Default for Lighting {
    /// A white light from the upper left front and a little ambient.
    fn default() -> Self {
        Self {
            to_light: Vec3::new(-0.4, 0.6, 0.7).normalize(),
            color: Vec3::splat(0.85),
            ambient: Vec3::splat(0.15),
        }
    }
}

impl Lighting {
    /// Gouraud shading of one vertex: `base · (ambient + color · max(0, n·l))`.
    pub fn shade(&self, base: Rgb, normal: Vec3) -> Rgb {
        base * (self.ambient + self.color * normal.dot(self.to_light).max(0.0))
    }
}
