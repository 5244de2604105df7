//! glTF files through the whole pipeline: load (`scene::gltf`), project, tag, render.
//!
//! - DESIGN §1's 1:1 orthographic mapping (camera `xmag = W/2`, `ymag = H/2`, extras
//!   `{"width", "height"}`): pixel-space triangles written as world `(x − W/2, H/2 − y)` render
//!   exactly where they are. Point sampling (Crow Fig. 11) colours exactly the pixel centres
//!   inside a triangle; the records method with the box filter gives every pixel the exact area
//!   of triangle ∩ pixel (`geometry::clip::intersect`, Crow eq. 5 with `S` the box's partial
//!   sum), to 1e-5.
//! - A perspective scene written out as `.glb` (the built-in `rounded-cube`: mesh, material,
//!   camera, light, size and background) renders like the built-in scene.
//! - Welding and tagging (DESIGN §6, Crow "Improved Efficiency Through Selective Filtering"):
//!   a smooth sphere exploded into a triangle soup split by texture coordinates tags only its
//!   silhouette; a cube with split normals tags all 24 triangle edges on its 12 edges and none
//!   of its 12 face diagonals, and so does a cube on shared vertices without normals (flat
//!   shaded: its faces meet in creases although they share vertex indices).

use std::collections::HashMap;

use glam::{DMat4, DVec2, DVec3, Mat4, Vec3};
use prefilter::filter::Filter;
use prefilter::geometry::adjacency::Adjacency;
use prefilter::geometry::clip::{intersect, rect, signed_area};
use prefilter::geometry::tagging::{TagOptions, Tags};
use prefilter::geometry::{Facing, ScreenScene, project};
use prefilter::imaging::LinearImage;
use prefilter::metrics::errors;
use prefilter::raster::Method;
use prefilter::scene::gltf::{self, LoadOptions, Loaded};
use prefilter::scene::{Camera, Lighting, Material, Mesh, Projection, Scene, patterns};
use serde_json::{Value, json};

mod common;

use common::{Doc, FLOAT, TempDir, UNSIGNED_INT};

/// Writes `doc` as `name` (a `.glb`) in the test's directory and loads it back from disk.
fn write_and_load(dir: &TempDir, name: &str, doc: &Doc) -> Loaded {
    let path = dir.join(name);
    std::fs::write(&path, doc.glb()).unwrap();
    gltf::load(&path, &LoadOptions::DEFAULT).unwrap()
}

// ---------------------------------------------------------------------------------------------
// A writer from the crate's `Scene` to glTF: the inverse of the loader, for the features the
// loader reads (positions, normals, colours, polygons fan-triangulated, materials, camera,
// one directional light, size and background extras).
// ---------------------------------------------------------------------------------------------

fn floats3(data: &[Vec3]) -> Vec<[f32; 3]> {
    data.iter().map(|v| v.to_array()).collect()
}

/// A node matrix whose third column is `z` (the light shines down the node's `−Z`, so the
/// loader's `to_light` is this column) and whose other columns complete an orthonormal basis.
fn basis_with_z(z: Vec3) -> [f32; 16] {
    let zd = z.as_dvec3();
    let helper = if zd.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let x = helper.cross(zd).normalize();
    let y = zd.cross(x).normalize();
    let m = DMat4::from_cols(
        x.extend(0.0),
        y.extend(0.0),
        zd.extend(0.0),
        DVec3::ZERO.extend(1.0),
    );
    m.as_mat4().to_cols_array()
}

/// The camera node's matrix: the inverse of the view, computed in f64.
fn camera_matrix(view: Mat4) -> [f32; 16] {
    view.as_dmat4().inverse().as_mat4().to_cols_array()
}

/// The glTF document of `scene`. Polygons are fan-triangulated from their first vertex (glTF
/// has no quads); the ambient light must be the loader's default (glTF cannot carry one).
fn scene_doc(scene: &Scene) -> Doc {
    assert_eq!(scene.lighting.ambient, Lighting::default().ambient);
    let mut d = Doc::new();
    for (m, mesh) in scene.meshes.iter().enumerate() {
        let mut idx = Vec::new();
        for poly in mesh.polygons() {
            for k in 1..poly.len() - 1 {
                idx.extend([poly[0], poly[k], poly[k + 1]]);
            }
        }
        let mut attrs = json!({"POSITION": d.vec3(&floats3(&mesh.positions))});
        if let Some(n) = &mesh.normals {
            attrs["NORMAL"] = json!(d.vec3(&floats3(n)));
        }
        if let Some(c) = &mesh.colors {
            attrs["COLOR_0"] = json!(d.vec3(&floats3(c)));
        }
        let i = d.indices(&idx, UNSIGNED_INT);
        let prim = json!([{"attributes": attrs, "indices": i, "material": mesh.material}]);
        let node = d.mesh_node(prim, json!({"name": format!("mesh {m}")}));
        assert_eq!(node, m, "mesh nodes come first");
    }
    let mut used = vec!["KHR_lights_punctual"];
    let materials: Vec<Value> = scene
        .materials
        .iter()
        .map(|mat| {
            let c = mat.base_color;
            let mut j = json!({
                "pbrMetallicRoughness": {"baseColorFactor": [c.x, c.y, c.z, 1.0]},
                "doubleSided": mat.double_sided,
            });
            if !mat.lit {
                j["extensions"] = json!({"KHR_materials_unlit": {}});
                if !used.contains(&"KHR_materials_unlit") {
                    used.push("KHR_materials_unlit");
                }
            }
            j
        })
        .collect();
    d.json["materials"] = json!(materials);
    let cam = &scene.camera;
    let mut camera = match cam.projection {
        Projection::Perspective { yfov, aspect } => {
            let mut p = json!({"yfov": yfov, "znear": cam.znear});
            if let Some(a) = aspect {
                p["aspectRatio"] = json!(a);
            }
            if let Some(f) = cam.zfar {
                p["zfar"] = json!(f);
            }
            json!({"type": "perspective", "perspective": p})
        }
        Projection::Orthographic { xmag, ymag } => json!({"type": "orthographic",
            "orthographic": {"xmag": xmag, "ymag": ymag, "znear": cam.znear,
                             "zfar": cam.zfar.expect("orthographic glTF cameras have a zfar")}}),
    };
    camera["extras"] = json!({"width": scene.width, "height": scene.height});
    d.json["cameras"] = json!([camera]);
    let cn = d.push(
        "nodes",
        json!({"camera": 0, "matrix": camera_matrix(cam.view)}),
    );
    d.root(cn);
    let l = scene.lighting;
    d.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "directional", "color": l.color.to_array(), "intensity": 1.0}]}});
    let ln = d.push(
        "nodes",
        json!({"matrix": basis_with_z(l.to_light),
               "extensions": {"KHR_lights_punctual": {"light": 0}}}),
    );
    d.root(ln);
    d.json["extensionsUsed"] = json!(used);
    let b = scene.background;
    d.json["scenes"][0]["extras"] = json!({"background": [b.x, b.y, b.z]});
    d
}

// ---------------------------------------------------------------------------------------------
// 1. Orthographic pixel-space triangles.
// ---------------------------------------------------------------------------------------------

const W: u32 = 48;
const H: u32 = 32;
const BACKGROUND: Vec3 = Vec3::new(0.1, 0.2, 0.3);

/// Pixel-space triangles (y down) with their colours: a large one, a slender sliver, one
/// smaller than a pixel, and two that share pixels across a narrow gap. Coordinates are
/// multiples of 1/64, exact in f32 after the shift to world coordinates.
fn pixel_triangles() -> Vec<([DVec2; 3], Vec3)> {
    let t = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
        [DVec2::from(a), DVec2::from(b), DVec2::from(c)]
    };
    vec![
        (
            t(
                (2.203125, 1.796875),
                (21.390625, 4.109375),
                (6.640625, 17.328125),
            ),
            Vec3::new(0.9, 0.1, 0.1),
        ),
        (
            t(
                (24.1875, 2.3125),
                (45.765625, 3.453125),
                (24.578125, 3.046875),
            ),
            Vec3::new(0.1, 0.9, 0.1),
        ),
        (
            t(
                (30.328125, 10.171875),
                (31.015625, 10.609375),
                (30.453125, 10.921875),
            ),
            Vec3::new(1.0, 1.0, 0.2),
        ),
        (
            t(
                (8.0625, 29.765625),
                (20.234375, 19.140625),
                (27.671875, 29.234375),
            ),
            Vec3::new(0.2, 0.3, 1.0),
        ),
        (
            t(
                (20.859375, 18.890625),
                (44.296875, 13.703125),
                (28.546875, 28.984375),
            ),
            Vec3::new(0.8, 0.4, 0.9),
        ),
    ]
}

/// The triangles as a glTF document: one unlit mesh per triangle, the orthographic camera of
/// DESIGN §1 at `z = +1000` with the image size in its extras, and a background in the
/// scene's extras.
fn pixel_triangles_doc() -> Doc {
    let mut d = Doc::new();
    let mut materials = Vec::new();
    for (k, (tri, color)) in pixel_triangles().iter().enumerate() {
        // World (x − W/2, H/2 − y, 0). The y flip reverses orientations: glTF's front faces
        // (counter-clockwise in the world) are screen-clockwise, positive area in pixels.
        let mut world: Vec<[f32; 3]> = tri
            .iter()
            .map(|p| {
                [
                    (p.x - f64::from(W) / 2.0) as f32,
                    (f64::from(H) / 2.0 - p.y) as f32,
                    0.0,
                ]
            })
            .collect();
        if signed_area(tri) > 0.0 {
            world.reverse();
        }
        let p = d.vec3(&world);
        d.mesh_node(
            json!([{"attributes": {"POSITION": p}, "material": k}]),
            json!({}),
        );
        materials.push(json!({
            "pbrMetallicRoughness": {"baseColorFactor": [color.x, color.y, color.z, 1.0]},
            "extensions": {"KHR_materials_unlit": {}},
        }));
    }
    d.json["materials"] = json!(materials);
    d.json["extensionsUsed"] = json!(["KHR_materials_unlit"]);
    d.pixel_camera(W, H);
    d.json["scenes"][0]["extras"] =
        json!({"background": [BACKGROUND.x, BACKGROUND.y, BACKGROUND.z]});
    d
}

/// Loads the pixel-triangle file from disk and projects it at its own size, checking that
/// the 1:1 mapping put every vertex exactly where it was meant to be.
fn pixel_triangles_screen(dir: &TempDir) -> ScreenScene {
    let loaded = write_and_load(dir, "pixels.glb", &pixel_triangles_doc());
    assert_eq!(loaded.default_size, Some((W, H)));
    let scene = &loaded.scene;
    assert_eq!((scene.width, scene.height), (W, H));
    assert_eq!(scene.background, BACKGROUND);
    assert_eq!(scene.camera, Camera::pixel_orthographic(W, H));
    let screen = project(scene, W, H);
    let tris = pixel_triangles();
    assert_eq!(screen.polygons.len(), tris.len());
    for (poly, (tri, _)) in screen.polygons.iter().zip(&tris) {
        let mut got = poly.point_vec();
        let mut want = tri.to_vec();
        let key = |p: &DVec2| (p.x.to_bits(), p.y.to_bits());
        got.sort_by_key(key);
        want.sort_by_key(key);
        assert_eq!(got, want, "polygon {}", poly.id);
    }
    screen
}

/// Twice the signed area of `(a, b, p)`: positive on the inner side of a screen-clockwise edge.
fn edge_function(a: DVec2, b: DVec2, p: DVec2) -> f64 {
    (b - a).perp_dot(p - a)
}

#[test]
fn orthographic_pixel_triangles_point_sample_exactly_where_they_are() {
    let dir = TempDir::new("gltf-render", "point");
    let screen = pixel_triangles_screen(&dir);
    let image = Method::Point.render(&screen, Filter::Box).unwrap().image;
    let tris: Vec<([DVec2; 3], Vec3)> = pixel_triangles()
        .into_iter()
        .map(|(mut t, c)| {
            if signed_area(&t) < 0.0 {
                t.reverse();
            }
            (t, c)
        })
        .collect();
    let (mut inside, mut nearest) = (0, f64::INFINITY);
    for j in 0..H {
        for i in 0..W {
            let c = DVec2::new(f64::from(i) + 0.5, f64::from(j) + 0.5);
            let mut expected = BACKGROUND;
            for (t, color) in &tris {
                let e: Vec<f64> = (0..3)
                    .map(|k| edge_function(t[k], t[(k + 1) % 3], c))
                    .collect();
                // No centre may lie on an edge, or the fill rule (not geometry) would decide.
                nearest = e.iter().fold(nearest, |m, v| m.min(v.abs()));
                if e.iter().all(|&v| v > 0.0) {
                    expected = *color;
                    inside += 1;
                }
            }
            assert_eq!(image.get(i, j), expected, "pixel ({i}, {j})");
        }
    }
    assert!(nearest > 1e-3, "a pixel centre lies on an edge ({nearest})");
    // The tiny triangle covers no centre; the others cover hundreds.
    assert!(inside > 250, "{inside} centres inside");
}

/// Area of triangle ∩ pixel `(i, j)` for each triangle, by the crate's convex clipper.
fn exact_box_image(tris: &[([DVec2; 3], Vec3)]) -> (LinearImage, f64) {
    let mut image = LinearImage::filled(W, H, BACKGROUND);
    let mut max_two = 0.0f64;
    for j in 0..H {
        for i in 0..W {
            let (x, y) = (f64::from(i), f64::from(j));
            let pixel = rect(x, y, x + 1.0, y + 1.0);
            let mut sum = BACKGROUND.as_dvec3();
            let mut covered = 0.0;
            for (t, color) in tris {
                let a = signed_area(&intersect(t, &pixel)).abs();
                sum += (color.as_dvec3() - BACKGROUND.as_dvec3()) * a;
                covered += f64::from(u8::from(a > 0.0));
            }
            max_two = max_two.max(covered);
            image.set(i, j, sum.as_vec3());
        }
    }
    (image, max_two)
}

#[test]
fn orthographic_pixel_triangles_records_box_is_the_exact_area() {
    let dir = TempDir::new("gltf-render", "records");
    let screen = pixel_triangles_screen(&dir);
    let method: Method = "records".parse().unwrap();
    let image = method.render(&screen, Filter::Box).unwrap().image;
    let tris: Vec<_> = pixel_triangles()
        .into_iter()
        .map(|(mut t, c)| {
            if signed_area(&t) < 0.0 {
                t.reverse();
            }
            (t, c)
        })
        .collect();
    let (exact, most) = exact_box_image(&tris);
    assert_eq!(most, 2.0, "the scene has pixels shared by two triangles");
    let mut worst = 0.0f32;
    for j in 0..H {
        for i in 0..W {
            let d = (image.get(i, j) - exact.get(i, j)).abs().max_element();
            worst = worst.max(d);
            assert!(
                d <= 1e-5,
                "pixel ({i}, {j}): {} vs exact {}",
                image.get(i, j),
                exact.get(i, j)
            );
        }
    }
    // The tiny triangle's total contribution is its area: 0.2 px² or so.
    let tiny = &tris[2].0;
    let tiny_area = signed_area(tiny);
    assert!(tiny_area > 0.1 && tiny_area < 0.5, "{tiny_area}");
    println!("records/box vs exact area: worst {worst:e}");
}

// ---------------------------------------------------------------------------------------------
// 2. A perspective scene: the built-in rounded cube written out as .glb.
// ---------------------------------------------------------------------------------------------

/// The built-in scene with every polygon split the way [`scene_doc`] splits it.
fn fan_triangulated(scene: &Scene) -> Scene {
    let mut out = scene.clone();
    for mesh in &mut out.meshes {
        let mut tri = Mesh::new(mesh.material);
        tri.positions = mesh.positions.clone();
        tri.normals = mesh.normals.clone();
        tri.colors = mesh.colors.clone();
        for poly in mesh.polygons() {
            for k in 1..poly.len() - 1 {
                tri.push_polygon(&[poly[0], poly[k], poly[k + 1]]);
            }
        }
        *mesh = tri;
    }
    out
}

#[test]
fn perspective_rounded_cube_glb_renders_like_the_builtin_scene() {
    let (w, h) = (96, 72);
    let builtin = (patterns::find("rounded-cube").unwrap().build)(w, h, 0.0);
    let dir = TempDir::new("gltf-render", "cube");
    let loaded = write_and_load(&dir, "rounded-cube.glb", &scene_doc(&builtin));
    let scene = &loaded.scene;
    assert_eq!(loaded.default_size, Some((w, h)));
    assert_eq!(scene.background, builtin.background);
    assert_eq!(scene.materials, builtin.materials);
    assert_eq!(scene.camera.projection, builtin.camera.projection);
    assert_eq!(
        (scene.camera.znear, scene.camera.zfar),
        (builtin.camera.znear, builtin.camera.zfar)
    );
    let view_err = (scene.camera.view - builtin.camera.view)
        .abs()
        .to_cols_array();
    let view_err = view_err.iter().fold(0.0f32, |m, v| m.max(*v));
    let light_err = (scene.lighting.to_light - builtin.lighting.to_light)
        .abs()
        .max_element();
    assert_eq!(scene.lighting.color, builtin.lighting.color);
    assert_eq!(scene.lighting.ambient, builtin.lighting.ambient);
    // The mesh: same vertices (the loader emits them in first-use order), triangles.
    let twin = fan_triangulated(&builtin);
    assert_eq!(scene.meshes.len(), 1);
    assert_eq!(
        scene.meshes[0].positions.len(),
        builtin.meshes[0].positions.len()
    );
    assert_eq!(
        scene.meshes[0].polygon_count(),
        twin.meshes[0].polygon_count()
    );
    assert_eq!(loaded.stats.vertices_welded, 0);
    assert_eq!(loaded.stats.degenerate_triangles, 0);

    // glTF has no quads: the built-in cube's planar quads (flat faces, rounding strips) arrive
    // as two triangles each. Their depth planes are the same plane, and the fill rule makes
    // the pair cover what the quad covers, but Gouraud colour differs: a quad's colour plane
    // is the least-squares fit through four vertex colours (geometry::project step 6), the
    // triangles' planes interpolate three each, exactly. So the file must match the
    // triangulated twin to rounding, and the built-in only up to that colour difference.
    let methods: [Method; 2] = [Method::Point, "records".parse().unwrap()];
    for method in &methods {
        let render = |s: &Scene| method.render(&project(s, w, h), Filter::Box).unwrap().image;
        let from_file = render(scene);
        let vs_twin = errors(&from_file, &render(&twin)).unwrap();
        let vs_builtin = errors(&from_file, &render(&builtin)).unwrap();
        let twin_vs_builtin = errors(&render(&twin), &render(&builtin)).unwrap();
        println!(
            "{}: glb vs triangulated twin rmse {:e} (max {:e}); glb vs built-in rmse {:e} \
             (max {:e}), twin vs built-in rmse {:e}; view err {view_err:e}, light err {light_err:e}",
            method.label(),
            vs_twin.rmse,
            vs_twin.max_abs,
            vs_builtin.rmse,
            vs_builtin.max_abs,
            twin_vs_builtin.rmse,
        );
        assert!(vs_twin.rmse <= 1e-6, "{}: {vs_twin:?}", method.label());
        assert!(
            (vs_builtin.rmse - twin_vs_builtin.rmse).abs() <= 1e-6,
            "{}: the difference from the built-in is not the triangulation's",
            method.label()
        );
        assert!(vs_builtin.rmse < 1e-3, "{}: {vs_builtin:?}", method.label());
    }

    // Unlit, colour is constant over every polygon and quads and triangle pairs agree: the
    // file renders like the built-in scene itself.
    let mut flat = builtin.clone();
    flat.materials[0].lit = false;
    let loaded = write_and_load(&dir, "rounded-cube-unlit.glb", &scene_doc(&flat));
    assert!(!loaded.scene.materials[0].lit);
    for method in &methods {
        let render = |s: &Scene| method.render(&project(s, w, h), Filter::Box).unwrap().image;
        let e = errors(&render(&loaded.scene), &render(&flat)).unwrap();
        println!(
            "{} unlit: glb vs built-in rmse {:e} (max {:e})",
            method.label(),
            e.rmse,
            e.max_abs
        );
        assert!(e.rmse <= 1e-6, "{}: {e:?}", method.label());
    }
    assert!(
        view_err < 1e-6 && light_err < 1e-6,
        "{view_err} {light_err}"
    );
}

// ---------------------------------------------------------------------------------------------
// 3. Welding and tagging.
// ---------------------------------------------------------------------------------------------

/// A lit scene around `mesh` seen in perspective from `eye`, with a light whose direction has
/// three distinct positive components (so that faces of different normals shade apart).
fn lit_scene(mesh: Mesh, double_sided: bool, eye: Vec3, size: u32) -> Scene {
    Scene {
        meshes: vec![mesh],
        materials: vec![Material {
            base_color: Vec3::new(0.7, 0.6, 0.5),
            lit: true,
            double_sided,
            emissive: Vec3::ZERO,
            alpha: prefilter::scene::Alpha::OPAQUE,
        }],
        camera: Camera::look_at(eye, Vec3::ZERO, 0.7, 0.5, Some(50.0)),
        lighting: Lighting {
            to_light: Vec3::new(0.3, 0.5, 0.8).normalize(),
            ..Lighting::default()
        },
        background: Vec3::ZERO,
        width: size,
        height: size,
    }
}

/// One edge of a screen polygon, with the mesh triangle on its other side.
struct Edge {
    tagged: bool,
    /// Mesh vertex indices (screen keys: one mesh, no near-plane clipping).
    a: u32,
    b: u32,
    facing: Facing,
    /// The other mesh triangle using vertices `a` and `b`, found by index in the loaded mesh.
    other: Option<u32>,
}

/// Every edge of every screen polygon of a one-mesh scene.
fn edges_with_mesh_neighbours(screen: &ScreenScene, tags: &Tags, mesh: &Mesh) -> Vec<Edge> {
    let mut by_edge: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
    for (t, tri) in mesh.polygons().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            by_edge
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push(t as u32);
        }
    }
    let mut out = Vec::new();
    for poly in &screen.polygons {
        let n = poly.vertices.len();
        for e in 0..n {
            let (a, b) = (poly.vertices[e].key, poly.vertices[(e + 1) % n].key);
            let users = &by_edge[&(a.min(b), a.max(b))];
            out.push(Edge {
                tagged: tags.edge(poly, e),
                a,
                b,
                facing: poly.facing,
                other: users.iter().copied().find(|&t| t != poly.source),
            });
        }
    }
    out
}

/// A unit UV sphere exploded into a triangle soup (three vertices per triangle) with a
/// `TEXCOORD_0` that differs between the copies of a vertex (seam column, one pole copy per
/// segment, and per-triangle corners), written as a `.glb`.
fn uv_soup_sphere_doc(rings: usize, segs: usize, eye: Vec3, size: u32) -> (Doc, usize) {
    let vertex = |r: usize, s: usize| -> Vec3 {
        let theta = std::f64::consts::PI * r as f64 / rings as f64;
        let phi = std::f64::consts::TAU * (s % segs) as f64 / segs as f64;
        if r == 0 {
            Vec3::Y
        } else if r == rings {
            -Vec3::Y
        } else {
            DVec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            )
            .as_vec3()
        }
    };
    let mut mesh = Mesh::new(0);
    let mut uv = Vec::new();
    for r in 0..rings {
        for s in 0..segs {
            let (a, b, c, e) = ((r, s), (r + 1, s), (r + 1, s + 1), (r, s + 1));
            let mut tris = Vec::new();
            if r != 0 {
                tris.push([a, b, e]);
            }
            if r != rings - 1 {
                tris.push([e, b, c]);
            }
            for t in tris {
                let ids: Vec<u32> = t
                    .iter()
                    .enumerate()
                    .map(|(corner, &(r, s))| {
                        uv.push([
                            s as f32 / segs as f32,
                            r as f32 / rings as f32 + corner as f32,
                        ]);
                        mesh.push_vertex(vertex(r, s))
                    })
                    .collect();
                mesh.push_polygon(&ids);
            }
        }
    }
    mesh.normals = Some(mesh.positions.clone());
    let triangles = mesh.polygon_count();
    let scene = lit_scene(mesh, false, eye, size);
    let mut d = scene_doc(&scene);
    let bytes: Vec<u8> = uv.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    let view = d.view(&bytes, None);
    let t = d.accessor(Some(view), FLOAT, "VEC2", uv.len());
    d.json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(t);
    (d, triangles)
}

#[test]
fn uv_split_sphere_soup_tags_only_its_silhouette() {
    let (rings, segs) = (16, 32);
    let (doc, triangles) = uv_soup_sphere_doc(rings, segs, Vec3::new(1.2, 1.6, 3.1), 160);
    let dir = TempDir::new("gltf-render", "sphere");
    let loaded = write_and_load(&dir, "soup.glb", &doc);
    let mesh = &loaded.scene.meshes[0];
    assert_eq!(
        mesh.positions.len(),
        2 + (rings - 1) * segs,
        "welded back to a sphere"
    );
    assert_eq!(
        loaded.stats.vertices_welded,
        3 * triangles - mesh.positions.len()
    );
    let screen = project(&loaded.scene, 160, 160);
    let adjacency = Adjacency::build(&screen);
    // Only the adjacency rule: near the silhouette the sphere's triangles are thin on the
    // screen, and the small/thin rule would (rightly) tag all their edges.
    let only_adjacency = TagOptions {
        small_area: 0.0,
        thin_width: 0.0,
        intersections: false,
        crease: f64::INFINITY,
    };
    let tags = Tags::build(&screen, &adjacency, 0.5, &only_adjacency);
    let front: std::collections::HashSet<u32> = screen.polygons.iter().map(|p| p.source).collect();
    let edges = edges_with_mesh_neighbours(&screen, &tags, mesh);
    let mut silhouette = 0;
    for e in &edges {
        let (a, b) = (e.a, e.b);
        let other = e
            .other
            .unwrap_or_else(|| panic!("edge {a}–{b} has no neighbour in the mesh"));
        let behind = !front.contains(&other);
        silhouette += usize::from(behind);
        assert_eq!(e.tagged, behind, "edge {a}–{b}: neighbour culled {behind}");
    }
    assert_eq!(tags.tagged_edges, silhouette);
    // About half the sphere faces the camera; its outline crosses about one edge per segment.
    assert!(
        screen.polygons.len() > triangles / 3,
        "{} front",
        screen.polygons.len()
    );
    assert!(
        silhouette >= segs && silhouette < edges.len() / 5,
        "{silhouette} of {}",
        edges.len()
    );
    let defaults = Tags::build(&screen, &adjacency, 0.5, &TagOptions::DEFAULT);
    println!(
        "sphere {rings}x{segs}: {} front triangles, {} edges, {silhouette} tagged (silhouette); \
         with the small/thin rule {} tagged, {} small polygons",
        screen.polygons.len(),
        edges.len(),
        defaults.tagged_edges,
        defaults.small_polygons
    );
}

/// A cube `[−1, 1]³` of 12 triangles: with `split`, 24 vertices (each face its own normal),
/// else 8 shared vertices with normals along the diagonals (a "smooth" cube).
fn cube_mesh(split: bool) -> Mesh {
    let mut mesh = Mesh::new(0);
    let mut normals = Vec::new();
    let mut shared: HashMap<[i32; 3], u32> = HashMap::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut ids = Vec::new();
            for (a, b) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = Vec3::ZERO;
                p[axis] = sign;
                p[u] = a;
                p[v] = b * sign;
                let id = if split {
                    normals.push(n);
                    mesh.push_vertex(p)
                } else {
                    *shared.entry(p.as_ivec3().to_array()).or_insert_with(|| {
                        normals.push(p.normalize());
                        mesh.push_vertex(p)
                    })
                };
                ids.push(id);
            }
            mesh.push_polygon(&[ids[0], ids[1], ids[2]]);
            mesh.push_polygon(&[ids[0], ids[2], ids[3]]);
        }
    }
    mesh.normals = Some(normals);
    mesh
}

/// Whether the segment between two cube corners is one of the cube's 12 edges (the corners
/// differ in one coordinate) rather than a face diagonal (two).
fn on_cube_edge(mesh: &Mesh, a: u32, b: u32) -> bool {
    let d = mesh.positions[a as usize] - mesh.positions[b as usize];
    d.to_array().iter().filter(|v| **v != 0.0).count() == 1
}

/// Asserts that the 12 triangles of a cube on the screen have exactly the triangle edges on
/// the cube's 12 edges tagged, and none of the 6 face diagonals.
fn assert_only_cube_edges_tagged(screen: &ScreenScene, mesh: &Mesh) {
    let adjacency = Adjacency::build(screen);
    let tags = Tags::build(screen, &adjacency, 0.5, &TagOptions::DEFAULT);
    assert_eq!(tags.small_polygons, 0);
    let edges = edges_with_mesh_neighbours(screen, &tags, mesh);
    assert_eq!(edges.len(), 36);
    for e in &edges {
        assert_eq!(
            e.tagged,
            on_cube_edge(mesh, e.a, e.b),
            "edge {}–{}",
            e.a,
            e.b
        );
    }
    // 12 cube edges × 2 triangle edges each; the 6 diagonals (12 triangle edges) are smooth.
    assert_eq!(tags.tagged_edges, 24);
}

#[test]
fn flat_shaded_cube_on_shared_vertices_tags_its_edges_as_creases() {
    // Lit without normals, so every face is shaded with its own face normal (glTF's flat
    // normals): its 8 shared vertices take a different colour in each face they bound. The
    // faces meet in creases, which must be tagged although the vertex indices are shared;
    // the diagonals, between two triangles of one face and one colour, must not.
    let mut mesh = cube_mesh(false);
    mesh.normals = None;
    let eye = Vec3::new(3.0, 2.25, 4.05);
    let dir = TempDir::new("gltf-render", "flat-cube");
    let loaded = write_and_load(
        &dir,
        "cube-flat.glb",
        &scene_doc(&lit_scene(mesh, true, eye, 96)),
    );
    let mesh = &loaded.scene.meshes[0];
    assert_eq!(mesh.positions.len(), 8);
    assert!(mesh.normals.is_none());
    let screen = project(&loaded.scene, 96, 96);
    assert_eq!(screen.polygons.len(), 12);
    assert_only_cube_edges_tagged(&screen, mesh);

    // Its face normals are the split cube's normals, so the two are one picture: records must
    // filter the flat cube's creases as they filter the split cube's (point-sampled creases
    // differ from filtered ones by a large part of the faces' contrast).
    let split = write_and_load(
        &dir,
        "cube-split.glb",
        &scene_doc(&lit_scene(cube_mesh(true), true, eye, 96)),
    );
    let method: Method = "records".parse().unwrap();
    let render = |s: &Scene| {
        method
            .render(&project(s, 96, 96), Filter::Box)
            .unwrap()
            .image
    };
    let e = errors(&render(&loaded.scene), &render(&split.scene)).unwrap();
    println!(
        "flat-shaded vs split-normal cube, records: rmse {:e} max {:e}",
        e.rmse, e.max_abs
    );
    assert!(e.max_abs <= 1e-6, "{e:?}");
}

#[test]
fn split_normal_cube_tags_all_its_edges_and_no_diagonal() {
    let eye = Vec3::new(3.0, 2.25, 4.05);
    // Double-sided, so that all 12 triangles (36 triangle edges) reach the screen.
    let dir = TempDir::new("gltf-render", "split-normal-cube");
    let loaded = write_and_load(
        &dir,
        "cube-split.glb",
        &scene_doc(&lit_scene(cube_mesh(true), true, eye, 96)),
    );
    let mesh = &loaded.scene.meshes[0];
    assert_eq!(
        mesh.positions.len(),
        24,
        "split normals keep the faces apart"
    );
    let screen = project(&loaded.scene, 96, 96);
    assert_eq!(screen.polygons.len(), 12);
    let back = screen
        .polygons
        .iter()
        .filter(|p| p.facing == Facing::Back)
        .count();
    assert_eq!(back, 6);
    assert_only_cube_edges_tagged(&screen, mesh);

    // Control: the same cube with shared vertices and normals. Now only the silhouette is
    // tagged: the 6 cube edges between a front and a back face, each from both sides.
    let loaded = write_and_load(
        &dir,
        "cube-smooth.glb",
        &scene_doc(&lit_scene(cube_mesh(false), true, eye, 96)),
    );
    let mesh = &loaded.scene.meshes[0];
    assert_eq!(mesh.positions.len(), 8);
    let screen = project(&loaded.scene, 96, 96);
    let adjacency = Adjacency::build(&screen);
    let tags = Tags::build(&screen, &adjacency, 0.5, &TagOptions::DEFAULT);
    let facing: HashMap<u32, Facing> = screen
        .polygons
        .iter()
        .map(|p| (p.source, p.facing))
        .collect();
    let edges = edges_with_mesh_neighbours(&screen, &tags, mesh);
    for e in &edges {
        let (a, b) = (e.a, e.b);
        let silhouette = e.facing != facing[&e.other.unwrap()];
        assert_eq!(e.tagged, silhouette, "edge {a}–{b}");
        assert!(
            !e.tagged || on_cube_edge(mesh, a, b),
            "a diagonal {a}–{b} is tagged"
        );
    }
    assert_eq!(tags.tagged_edges, 12);
}
