//! World → screen (DESIGN §1–2): transform, light at the vertices, clip to the depth range,
//! project, cull, and resolve every polygon into the convex, screen-clockwise
//! [`ScreenPolygon`] with depth and colour planes that every method renders.
//!
//! This is the front end Crow's tiler assumes (Crow 1977, "Improving the Display" and
//! Fig. 10–11): intensities are computed "based on the orientation of the surface at the
//! vertices of the polygons and then using interpolation" (Gouraud shading), back-facing
//! polygons are discarded only after the vertices "have been transformed into the perspective
//! space in which the image will be computed", and only convex polygons with their vertices
//! "stored clockwise" reach the tiler.
//!
//! Per mesh the positions are transformed once by `camera.view` (camera looks down `−Z`, `+Y`
//! up; the view is taken as affine). Per polygon, all in `f64`:
//!
//! 1. **Shade** each vertex: lit materials use [`Lighting::shade`](crate::scene::Lighting::shade)
//!    of `base_color · vertex_color` with the vertex normal, or the polygon's world-space
//!    (Newell) face normal when the mesh has no normals; unlit ones show
//!    `base_color · vertex_color` (vertex colour white by default). Both add the material's
//!    `emissive` (it does not depend on the light or the facing). For double-sided lit
//!    materials the back colour (flipped normal) is carried too, so that the facing can be
//!    decided later, on the screen.
//! 2. **Clip** in camera space to `d ≥ znear` and, with a far plane, `d ≤ zfar`, where
//!    `d = −Z`. A polygon partly behind the camera is cut, never wrapped around; one wholly
//!    outside is counted in `outside_depth_range`. Clip-created vertices interpolate position
//!    and colour linearly along the cut edge, lie exactly on the plane, and get fresh keys
//!    (counting up from the scene's total vertex count, so no mesh vertex uses them). The
//!    intersection is computed from the lexicographically smaller endpoint, so two polygons
//!    sharing the cut edge get bit-identical points (no cracks).
//! 3. **Project**: perspective `px = W/2 + W/2 · f/aspect · X/d`, `py = H/2 − H/2 · f · Y/d`
//!    with `f = 1/tan(yfov/2)` and `aspect` from the camera or `W/H`; orthographic
//!    `px = W/2 + W/(2·xmag) · X`, `py = H/2 − H/(2·ymag) · Y`. These are
//!    `((x_ndc + 1)/2 · W, (1 − y_ndc)/2 · H)` written so that
//!    [`Camera::pixel_orthographic`](crate::scene::Camera::pixel_orthographic) maps world `(X, Y)` to `(X + W/2, H/2 − Y)` exactly.
//!    Depth (smaller nearer, affine in `(x, y)` over a planar polygon): perspective
//!    `z = zfar(d − znear)/(d(zfar − znear))`, infinite `z = 1 − znear/d`, orthographic
//!    `z = (d − znear)/(zfar − znear)`. An orthographic camera without `zfar` normalises depth
//!    by the largest camera distance of the corners of the scene's world bounding box (or
//!    `znear + 1` if that is not beyond `znear`); it clips nothing at the far end.
//!    **Guard band**: a polygon reaching more than [`GUARD_BAND`] px beyond the image is
//!    clipped, in screen space, to the rectangle that far around it, before any edge
//!    arithmetic: a vertex 10¹⁶ px away makes every later difference against it lose whole
//!    pixels (the area of a wedge shrank, at 10¹⁹ px an edge vanished). Clipping interpolates
//!    position, depth and colour from the endpoint inside the band (exact to rounding there,
//!    and bit-identical for both polygons of a shared edge), and gives the new vertex a key
//!    derived from the cut edge's keys and the side, so neighbours still share the cut edge.
//!    Nothing within the band is touched; counted in `guard_clipped` (which also counts a
//!    polygon wholly beyond the band, dropped).
//! 4. **Clean up**: consecutive duplicate vertices are removed; a polygon with a non-finite
//!    coordinate or colour, fewer than 3 distinct vertices, or `|area| <` [`MIN_AREA`] px² is
//!    counted `degenerate` and skipped. A polygon whose projection is not convex (a non-planar
//!    quad) is fan-triangulated from its first vertex and counted `triangulated`; each
//!    triangle is then one planar piece of the surface and faces (and is culled) on its own,
//!    and fan triangles of zero area are left out (the polygon is `degenerate` only if all
//!    of them are).
//! 5. **Cull**: glTF front faces are counter-clockwise seen from the front, so after the y-flip
//!    to pixels they have **negative** shoelace area. Back faces are dropped (`culled`) unless
//!    the material is double-sided (kept with [`Facing::Back`], shaded with the flipped
//!    normal). Every emitted piece is reordered to positive area (screen clockwise). `culled`
//!    counts dropped pieces: one per polygon, or per triangle of a triangulated one.
//! 6. **Planes**: `depth` is [`Plane::fit`] over `(pos, z)` and `color` one fit per channel;
//!    a textured mesh's polygons also get `u·q`, `v·q` and `q = 1/d` (1 orthographic) fitted
//!    per texture ([`TextureMap`]), and carry the material's emission there instead of in
//!    their vertex colours. The opacity is the material's
//!    ([`polygon_opacity`]: 1 unless it blends).
//!    Both are exact (to rounding) for triangles, for flat colours, and — depth — for any planar
//!    polygon; for non-planar polygons and for Gouraud colours on polygons of more than three
//!    vertices they are least-squares fits, so the plane may differ slightly from the vertex
//!    values there.
//!
//! Ids are sequential in scene order (mesh, polygon, pieces); `surface` is the mesh index,
//! `source` the polygon's index in its mesh, `key` the global vertex index (earlier meshes'
//! vertex counts plus the index). Keys are `u32`: they stay unique while the scene holds fewer
//! than 2³² vertices plus clip-created vertices.
//!
//! Bad input never panics. Out-of-range vertex indices or offsets and non-finite values
//! (texture coordinates included) make a polygon `degenerate`; a mesh whose material index is
//! out of range has all its polygons counted `degenerate`; a camera that cannot project
//! (non-positive or non-finite `yfov`,
//! `aspect`, `xmag`, `ymag`, perspective `znear ≤ 0`) counts every polygon `degenerate`, and an
//! empty depth range (`zfar ≤ znear`) counts every polygon `outside_depth_range`.
//!
//! Scratch buffers live in one `Projector` per call and are reused for every polygon: the only
//! per-polygon allocation is the output vertex list.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{DMat4, DVec2, DVec3, Vec3};

use crate::geometry::clip::{is_convex, signed_area};
use crate::geometry::{
    ColorPlane, Facing, Plane, ProjectionStats, ScreenPolygon, ScreenScene, ScreenVertex,
};
use crate::scene::alpha::polygon_opacity;
use crate::scene::{Material, Mesh, MeshTexture, Projection, Scene};
use crate::texture::TextureFilter;
use crate::texture::surface::{SurfaceTextures, TextureMap};

/// Polygons (and fan pieces) whose absolute shoelace area is below this, in px², are
/// degenerate and skipped.
pub const MIN_AREA: f64 = 1e-12;

/// How far beyond the image, in pixels, polygons are clipped (the guard band): far enough
/// that no filter footprint reaches it, near enough that differences of coordinates keep
/// their precision (at 2¹⁶ px an `f64` difference is exact to 1.5e-11 px; measured, a
/// wedge whose sides end 10⁸ px away drew 4e-7 off the same wedge ending 200 px away).
pub const GUARD_BAND: f64 = 65536.0;

/// Projects `scene` for a `width × height` image.
pub fn project(scene: &Scene, width: u32, height: u32) -> ScreenScene {
    let mut out = ScreenScene::new(width, height, scene.background);
    let input: u64 = scene.meshes.iter().map(|m| m.polygon_count() as u64).sum();
    out.stats.input_polygons = input;
    let lens = match Lens::new(scene, width, height) {
        Ok(lens) => lens,
        Err(Rejected::DepthRange) => {
            out.stats.outside_depth_range = input;
            return out;
        }
        Err(Rejected::Projection) => {
            out.stats.degenerate = input;
            return out;
        }
    };
    let total_vertices: u64 = scene.meshes.iter().map(|m| m.positions.len() as u64).sum();
    let mut projector = Projector::new(lens, total_vertices as u32);
    let mut key_base = 0u32;
    for (surface, mesh) in scene.meshes.iter().enumerate() {
        let material = scene.materials.get(mesh.material);
        projector.project_mesh(scene, surface as u32, mesh, material, key_base, &mut out);
        key_base = key_base.wrapping_add(mesh.positions.len() as u32);
    }
    out.stats = ProjectionStats {
        input_polygons: input,
        ..projector.stats
    };
    out
}

/// Why a camera cannot be used.
enum Rejected {
    /// `zfar ≤ znear`: nothing lies in the depth range.
    DepthRange,
    /// A projection parameter is non-finite, zero or out of range.
    Projection,
}

/// How camera-space distance `d = −Z` maps to screen depth.
#[derive(Clone, Copy, Debug)]
enum DepthMap {
    /// `z = far(d − near) / (d(far − near))`.
    Perspective { near: f64, far: f64 },
    /// `z = 1 − near/d`.
    PerspectiveInfinite { near: f64 },
    /// `z = (d − near) / (far − near)`.
    Orthographic { near: f64, far: f64 },
}

impl DepthMap {
    #[inline]
    fn depth(self, d: f64) -> f64 {
        let z = match self {
            DepthMap::Perspective { near, far } => far * (d - near) / (d * (far - near)),
            DepthMap::PerspectiveInfinite { near } => 1.0 - near / d,
            DepthMap::Orthographic { near, far } => (d - near) / (far - near),
        };
        z.clamp(0.0, 1.0)
    }
}

/// The camera, validated and reduced to what projection needs.
#[derive(Clone, Copy, Debug)]
struct Lens {
    view: DMat4,
    /// Divide by `d` (perspective) or not (orthographic).
    perspective: bool,
    /// Pixel of the optical axis, `(W/2, H/2)`.
    center: DVec2,
    /// `px = center.x + scale.x · X / w`, `py = center.y − scale.y · Y / w`.
    scale: DVec2,
    /// Clip planes on `d`.
    near: f64,
    far: Option<f64>,
    depth: DepthMap,
}

impl Lens {
    fn new(scene: &Scene, width: u32, height: u32) -> Result<Lens, Rejected> {
        let cam = &scene.camera;
        let (w, h) = (width as f64, height as f64);
        let near = cam.znear as f64;
        let far = cam.zfar.map(|f| f as f64);
        if !near.is_finite() || far.is_some_and(|f| !f.is_finite()) {
            return Err(Rejected::Projection);
        }
        if far.is_some_and(|f| f <= near) {
            return Err(Rejected::DepthRange);
        }
        let view = cam.view.as_dmat4();
        let center = DVec2::new(w / 2.0, h / 2.0);
        let positive = |v: f64| v.is_finite() && v > 0.0;
        match cam.projection {
            Projection::Perspective { yfov, aspect } => {
                let yfov = yfov as f64;
                let aspect = aspect.map_or(w / h, |a| a as f64);
                if !(yfov > 0.0 && yfov < std::f64::consts::PI && positive(aspect)) {
                    return Err(Rejected::Projection);
                }
                if !positive(near) {
                    return Err(Rejected::Projection);
                }
                let f = 1.0 / (yfov / 2.0).tan();
                Ok(Lens {
                    view,
                    perspective: true,
                    center,
                    scale: DVec2::new(w / 2.0 * f / aspect, h / 2.0 * f),
                    near,
                    far,
                    depth: match far {
                        Some(far) => DepthMap::Perspective { near, far },
                        None => DepthMap::PerspectiveInfinite { near },
                    },
                })
            }
            Projection::Orthographic { xmag, ymag } => {
                let (xmag, ymag) = (xmag as f64, ymag as f64);
                if !(xmag.is_finite() && ymag.is_finite() && xmag != 0.0 && ymag != 0.0) {
                    return Err(Rejected::Projection);
                }
                let depth_far = far.unwrap_or_else(|| {
                    let d = bounding_box_far(scene, &view);
                    if d > near { d } else { near + 1.0 }
                });
                Ok(Lens {
                    view,
                    perspective: false,
                    center,
                    scale: DVec2::new(w / (2.0 * xmag), h / (2.0 * ymag)),
                    near,
                    far,
                    depth: DepthMap::Orthographic {
                        near,
                        far: depth_far,
                    },
                })
            }
        }
    }

    #[inline]
    fn camera_space(&self, p: Vec3) -> DVec3 {
        (self.view * p.as_dvec3().extend(1.0)).truncate()
    }

    /// Pixel position and depth of a camera-space point in the depth range.
    #[inline]
    fn screen_space(&self, p: DVec3) -> (DVec2, f64) {
        let d = -p.z;
        let (x, y) = if self.perspective {
            (p.x / d, p.y / d)
        } else {
            (p.x, p.y)
        };
        let pos = DVec2::new(
            self.center.x + self.scale.x * x,
            self.center.y - self.scale.y * y,
        );
        (pos, self.depth.depth(d))
    }
}

/// The largest camera distance `d = −Z` over the corners of the world bounding box of all
/// finite mesh positions (`−∞` for an empty scene).
fn bounding_box_far(scene: &Scene, view: &DMat4) -> f64 {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in scene.meshes.iter().flat_map(|m| m.positions.iter()) {
        if p.is_finite() {
            lo = lo.min(p.as_dvec3());
            hi = hi.max(p.as_dvec3());
        }
    }
    if lo.x > hi.x {
        return f64::NEG_INFINITY;
    }
    (0..8)
        .map(|k| {
            let corner = DVec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            -(*view * corner.extend(1.0)).z
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// A polygon vertex in camera space with its colours for both facings and its texture
/// coordinates (base colour, emission; zero without textures).
#[derive(Clone, Copy, Debug)]
struct ClipVertex {
    pos: DVec3,
    front: DVec3,
    back: DVec3,
    uv: [DVec2; 2],
    key: u32,
}

/// A projected vertex, still carrying both colours, with its texture coordinates and
/// `q = 1/d` (1 for orthographic views).
#[derive(Clone, Copy, Debug)]
struct Projected {
    pos: DVec2,
    z: f64,
    front: Vec3,
    back: Vec3,
    uv: [DVec2; 2],
    q: f64,
    key: u32,
}

/// Which side of a clip plane is kept.
#[derive(Clone, Copy, Debug)]
enum Keep {
    /// `d ≥ plane`.
    Beyond(f64),
    /// `d ≤ plane`.
    Within(f64),
}

impl Keep {
    /// `≥ 0` on the kept side.
    #[inline]
    fn eval(self, p: DVec3) -> f64 {
        match self {
            Keep::Beyond(near) => -p.z - near,
            Keep::Within(far) => far + p.z,
        }
    }

    fn plane(self) -> f64 {
        match self {
            Keep::Beyond(d) | Keep::Within(d) => d,
        }
    }
}

/// Scratch state reused across all polygons of one [`project`] call.
struct Projector {
    lens: Lens,
    stats: ProjectionStats,
    /// The next fresh key for a clip-created vertex.
    next_key: u32,
    /// Camera-space positions of the current mesh.
    camera: Vec<DVec3>,
    /// The current polygon before clipping, and the clip output.
    poly: Vec<ClipVertex>,
    clipped: Vec<ClipVertex>,
    /// The current polygon on the screen.
    screen: Vec<Projected>,
    /// Positions of the current screen polygon.
    points: Vec<DVec2>,
    /// Samples for [`Plane::fit`].
    samples: Vec<(DVec2, f64)>,
    /// The guard band's rectangle, `[lo, hi]` in x and y.
    guard: (DVec2, DVec2),
    /// Keys of guard-clip vertices by (smaller edge key, larger edge key, side), so that
    /// two polygons cutting a shared edge get one vertex key.
    guard_keys: HashMap<(u32, u32, u8), u32>,
    /// Guard-clip output.
    guarded: Vec<Projected>,
}

impl Projector {
    fn new(lens: Lens, first_fresh_key: u32) -> Self {
        Self {
            lens,
            stats: ProjectionStats::default(),
            next_key: first_fresh_key,
            camera: Vec::new(),
            poly: Vec::new(),
            clipped: Vec::new(),
            screen: Vec::new(),
            points: Vec::new(),
            samples: Vec::new(),
            guard: (
                DVec2::splat(-GUARD_BAND),
                2.0 * lens.center + DVec2::splat(GUARD_BAND),
            ),
            guard_keys: HashMap::new(),
            guarded: Vec::new(),
        }
    }

    fn project_mesh(
        &mut self,
        scene: &Scene,
        surface: u32,
        mesh: &Mesh,
        material: Option<&Material>,
        key_base: u32,
        out: &mut ScreenScene,
    ) {
        let Some(material) = material else {
            self.stats.degenerate += mesh.polygon_count() as u64;
            return;
        };
        let lens = self.lens;
        self.camera.clear();
        self.camera
            .extend(mesh.positions.iter().map(|&p| lens.camera_space(p)));
        for source in 0..mesh.polygon_count() {
            let indices = mesh.offsets[source] as usize..mesh.offsets[source + 1] as usize;
            match mesh.indices.get(indices) {
                Some(indices) => {
                    let ctx = PolygonContext {
                        scene,
                        mesh,
                        material,
                        surface,
                        source: source as u32,
                        key_base,
                    };
                    self.project_polygon(&ctx, indices, out);
                }
                None => self.stats.degenerate += 1,
            }
        }
    }

    fn project_polygon(&mut self, ctx: &PolygonContext, indices: &[u32], out: &mut ScreenScene) {
        if indices.len() < 3 || !self.gather(ctx, indices) {
            self.stats.degenerate += 1;
            return;
        }
        // Clip to the depth range; `self.poly` holds the result.
        let near = Keep::Beyond(self.lens.near);
        let cut_near = self.poly.iter().any(|v| near.eval(v.pos) < 0.0);
        if cut_near {
            self.clip(near);
        }
        if let Some(far) = self.lens.far {
            let far = Keep::Within(far);
            if !self.poly.is_empty() && self.poly.iter().any(|v| far.eval(v.pos) < 0.0) {
                self.clip(far);
            }
        }
        if self.poly.len() < 3 {
            self.stats.outside_depth_range += 1;
            return;
        }
        if cut_near {
            self.stats.near_clipped += 1;
        }
        if !self.project_clipped() {
            self.stats.degenerate += 1;
            return;
        }
        let (lo, hi) = self.guard;
        if self
            .screen
            .iter()
            .any(|v| !(v.pos.cmpge(lo).all() && v.pos.cmple(hi).all()))
        {
            self.stats.guard_clipped += 1;
            for side in 0..4 {
                self.clip_to_guard(side);
            }
            if self.screen.len() < 3 {
                // Wholly beyond the band: nothing of it can reach the image.
                return;
            }
        }
        let n = self.screen.len();
        self.points.clear();
        self.points.extend(self.screen.iter().map(|v| v.pos));
        if n == 3 || is_convex(&self.points) {
            let area = signed_area(&self.points);
            if !is_proper(area) {
                self.stats.degenerate += 1;
                return;
            }
            let screen = std::mem::take(&mut self.screen);
            self.emit(ctx, &screen, area, out);
            self.screen = screen;
        } else {
            let fan_area = |points: &[DVec2], i: usize| {
                let (a, b, c) = (points[0], points[i], points[i + 1]);
                0.5 * (b - a).perp_dot(c - a)
            };
            if !(1..n - 1).any(|i| is_proper(fan_area(&self.points, i))) {
                self.stats.degenerate += 1;
                return;
            }
            self.stats.triangulated += 1;
            for i in 1..n - 1 {
                let area = fan_area(&self.points, i);
                if is_proper(area) {
                    let tri = [self.screen[0], self.screen[i], self.screen[i + 1]];
                    self.emit(ctx, &tri, area, out);
                }
            }
        }
    }

    /// Loads the polygon's camera-space vertices and shaded colours into `self.poly`; false
    /// when an index is out of range or a value is not finite.
    fn gather(&mut self, ctx: &PolygonContext, indices: &[u32]) -> bool {
        self.poly.clear();
        let material = ctx.material;
        let mesh = ctx.mesh;
        let has_normal = |i: &u32| {
            mesh.normals
                .as_ref()
                .is_some_and(|n| n.get(*i as usize).is_some())
        };
        let textures = [&mesh.base_texture, &mesh.emissive_texture];
        // A textured polygon adds its emission per pixel (it is multiplied by a texture or
        // added after one); an untextured one carries it in its vertex colours.
        let emissive = if textures.iter().any(|t| t.is_some()) {
            Vec3::ZERO
        } else {
            material.emissive
        };
        let face_normal = if material.lit && !indices.iter().all(has_normal) {
            match newell_normal(&mesh.positions, indices) {
                Some(n) => n,
                None => return false,
            }
        } else {
            Vec3::ZERO
        };
        for &i in indices {
            let Some(&pos) = self.camera.get(i as usize) else {
                return false;
            };
            let vertex_color = mesh
                .colors
                .as_ref()
                .and_then(|c| c.get(i as usize))
                .copied()
                .unwrap_or(Vec3::ONE);
            let base = material.base_color * vertex_color;
            let (front, back) = if material.lit {
                let normal = mesh
                    .normals
                    .as_ref()
                    .and_then(|n| n.get(i as usize))
                    .copied()
                    .unwrap_or(face_normal);
                let lighting = &ctx.scene.lighting;
                let front = lighting.shade(base, normal) + emissive;
                let back = if material.double_sided {
                    lighting.shade(base, -normal) + emissive
                } else {
                    front
                };
                (front, back)
            } else {
                (base + emissive, base + emissive)
            };
            if !(pos.is_finite() && front.is_finite() && back.is_finite()) {
                return false;
            }
            let mut uv = [DVec2::ZERO; 2];
            for (slot, texture) in uv.iter_mut().zip(textures) {
                if let Some(t) = texture {
                    match t.uv.get(i as usize) {
                        Some(c) if c.is_finite() => *slot = c.as_dvec2(),
                        _ => return false,
                    }
                }
            }
            self.poly.push(ClipVertex {
                pos,
                front: front.as_dvec3(),
                back: back.as_dvec3(),
                uv,
                key: ctx.key_base.wrapping_add(i),
            });
        }
        true
    }

    /// Sutherland–Hodgman against one depth plane, in camera space, carrying colours; the
    /// result replaces `self.poly` (emptied when fewer than 3 vertices remain).
    fn clip(&mut self, keep: Keep) {
        self.clipped.clear();
        let n = self.poly.len();
        for i in 0..n {
            let p = self.poly[i];
            let q = self.poly[(i + 1) % n];
            let sp = keep.eval(p.pos);
            let sq = keep.eval(q.pos);
            if sp >= 0.0 {
                self.clipped.push(p);
            }
            if (sp < 0.0 && sq > 0.0) || (sp > 0.0 && sq < 0.0) {
                // From the lexicographically smaller end, so neighbours agree bit for bit.
                let (a, b, sa, sb) = if lex_le(p.pos, q.pos) {
                    (p, q, sp, sq)
                } else {
                    (q, p, sq, sp)
                };
                let t = sa / (sa - sb);
                let mut pos = a.pos.lerp(b.pos, t);
                pos.z = -keep.plane();
                self.clipped.push(ClipVertex {
                    pos,
                    front: a.front.lerp(b.front, t),
                    back: a.back.lerp(b.back, t),
                    uv: [0, 1].map(|k| a.uv[k].lerp(b.uv[k], t)),
                    key: self.next_key,
                });
                self.next_key = self.next_key.wrapping_add(1);
            }
        }
        if self.clipped.len() < 3 {
            self.clipped.clear();
        }
        std::mem::swap(&mut self.poly, &mut self.clipped);
    }

    /// Sutherland–Hodgman of `self.screen` against side `side` of the guard band (0: left,
    /// 1: right, 2: top, 3: bottom), interpolating from the endpoint inside (see the module
    /// doc); the result replaces `self.screen` (emptied when fewer than 3 vertices remain).
    fn clip_to_guard(&mut self, side: u8) {
        let (lo, hi) = self.guard;
        let (axis, limit, keep_above) = match side {
            0 => (0, lo.x, true),
            1 => (0, hi.x, false),
            2 => (1, lo.y, true),
            _ => (1, hi.y, false),
        };
        let inside = |v: &Projected| {
            let c = v.pos[axis];
            if keep_above { c - limit } else { limit - c }
        };
        self.guarded.clear();
        let n = self.screen.len();
        for k in 0..n {
            let (p, q) = (self.screen[k], self.screen[(k + 1) % n]);
            let (sp, sq) = (inside(&p), inside(&q));
            if sp >= 0.0 {
                self.guarded.push(p);
            }
            if (sp < 0.0 && sq > 0.0) || (sp > 0.0 && sq < 0.0) {
                let (a, b, sa, sb) = if sp > 0.0 {
                    (p, q, sp, sq)
                } else {
                    (q, p, sq, sp)
                };
                let t = sa / (sa - sb);
                let mut pos = a.pos + t * (b.pos - a.pos);
                pos[axis] = limit;
                let edge = (p.key.min(q.key), p.key.max(q.key), side);
                let next_key = &mut self.next_key;
                let key = *self.guard_keys.entry(edge).or_insert_with(|| {
                    let key = *next_key;
                    *next_key = next_key.wrapping_add(1);
                    key
                });
                // `uv·q` and `q` are affine on the screen; `uv` is their ratio.
                let q = a.q + t * (b.q - a.q);
                let uv = [0, 1].map(|k| (a.uv[k] * a.q + t * (b.uv[k] * b.q - a.uv[k] * a.q)) / q);
                self.guarded.push(Projected {
                    pos,
                    z: a.z + t * (b.z - a.z),
                    front: a.front + (t as f32) * (b.front - a.front),
                    back: a.back + (t as f32) * (b.back - a.back),
                    uv,
                    q,
                    key,
                });
            }
        }
        if self.guarded.len() < 3 {
            self.guarded.clear();
        }
        std::mem::swap(&mut self.screen, &mut self.guarded);
    }

    /// Projects `self.poly` into `self.screen`, dropping consecutive duplicates; false when a
    /// coordinate is not finite or fewer than 3 distinct vertices remain.
    fn project_clipped(&mut self) -> bool {
        self.screen.clear();
        for v in &self.poly {
            let (pos, z) = self.lens.screen_space(v.pos);
            if !(pos.is_finite() && z.is_finite()) {
                return false;
            }
            if self.screen.last().is_some_and(|last| last.pos == pos) {
                continue;
            }
            let q = if self.lens.perspective {
                1.0 / -v.pos.z
            } else {
                1.0
            };
            self.screen.push(Projected {
                pos,
                z,
                front: v.front.as_vec3(),
                back: v.back.as_vec3(),
                uv: v.uv,
                q,
                key: v.key,
            });
        }
        while self.screen.len() > 1 && self.screen[0].pos == self.screen[self.screen.len() - 1].pos
        {
            self.screen.pop();
        }
        self.screen.len() >= 3
    }

    /// Culls, orients and fits one convex piece of signed screen area `area`, appending it
    /// to `out`.
    fn emit(
        &mut self,
        ctx: &PolygonContext,
        piece: &[Projected],
        area: f64,
        out: &mut ScreenScene,
    ) {
        let facing = if area < 0.0 {
            Facing::Front
        } else {
            Facing::Back
        };
        if facing == Facing::Back && !ctx.material.double_sided {
            self.stats.culled += 1;
            return;
        }
        let vertex = |v: &Projected| ScreenVertex {
            pos: v.pos,
            z: v.z,
            color: match facing {
                Facing::Front => v.front,
                Facing::Back => v.back,
            },
            key: v.key,
        };
        let vertices: Vec<ScreenVertex> = match facing {
            Facing::Front => piece.iter().rev().map(vertex).collect(),
            Facing::Back => piece.iter().map(vertex).collect(),
        };
        let mut fit = |value: fn(&ScreenVertex) -> f64| {
            self.samples.clear();
            self.samples
                .extend(vertices.iter().map(|v| (v.pos, value(v))));
            Plane::fit(&self.samples)
        };
        let depth = fit(|v| v.z);
        let color = ColorPlane {
            r: fit(|v| v.color.x as f64),
            g: fit(|v| v.color.y as f64),
            b: fit(|v| v.color.z as f64),
        };
        let textures = self.textures(ctx, piece);
        out.polygons.push(ScreenPolygon {
            id: out.polygons.len() as u32,
            surface: ctx.surface,
            source: ctx.source,
            facing,
            vertices,
            depth,
            color,
            textures,
            alpha: polygon_opacity(ctx.material, ctx.mesh, ctx.source as usize),
        });
    }

    /// The texture maps of one piece: `U = u·q`, `V = v·q` and `Q = q` fitted like the other
    /// planes (affine on the screen, so the division gives perspective-correct coordinates).
    fn textures(
        &mut self,
        ctx: &PolygonContext,
        piece: &[Projected],
    ) -> Option<Arc<SurfaceTextures>> {
        let mesh = ctx.mesh;
        if mesh.base_texture.is_none() && mesh.emissive_texture.is_none() {
            return None;
        }
        let mut map = |slot: usize, texture: &Option<MeshTexture>| {
            let texture = texture.as_ref()?.texture.clone();
            let mut fit = |value: &dyn Fn(&Projected) -> f64| {
                self.samples.clear();
                self.samples.extend(piece.iter().map(|v| (v.pos, value(v))));
                Plane::fit(&self.samples)
            };
            Some(TextureMap {
                texture,
                u: fit(&|v| v.uv[slot].x * v.q),
                v: fit(&|v| v.uv[slot].y * v.q),
                q: fit(&|v| v.q),
            })
        };
        let base = map(0, &mesh.base_texture);
        let emission = map(1, &mesh.emissive_texture);
        Some(Arc::new(SurfaceTextures {
            filter: TextureFilter::default(),
            base,
            emissive: ctx.material.emissive,
            emission,
        }))
    }
}

/// What a polygon needs to know about where it came from.
struct PolygonContext<'a> {
    scene: &'a Scene,
    mesh: &'a Mesh,
    material: &'a Material,
    surface: u32,
    source: u32,
    key_base: u32,
}

/// True for a finite signed area of at least [`MIN_AREA`] in magnitude.
#[inline]
fn is_proper(area: f64) -> bool {
    area.is_finite() && area.abs() >= MIN_AREA
}

/// Lexicographic `a ≤ b` on `(x, y, z)`.
#[inline]
fn lex_le(a: DVec3, b: DVec3) -> bool {
    (a.x, a.y, a.z) <= (b.x, b.y, b.z)
}

/// The unit world-space face normal (Newell's method, so non-planar polygons get their mean
/// orientation); `Some(ZERO)` for a zero-area polygon, `None` for an out-of-range index.
fn newell_normal(positions: &[Vec3], indices: &[u32]) -> Option<Vec3> {
    let mut n = DVec3::ZERO;
    let last = *indices.last()?;
    let mut prev = positions.get(last as usize)?.as_dvec3();
    for &i in indices {
        let cur = positions.get(i as usize)?.as_dvec3();
        n += DVec3::new(
            (prev.y - cur.y) * (prev.z + cur.z),
            (prev.z - cur.z) * (prev.x + cur.x),
            (prev.x - cur.x) * (prev.y + cur.y),
        );
        prev = cur;
    }
    Some(n.normalize_or_zero().as_vec3())
}
