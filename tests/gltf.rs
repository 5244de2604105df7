//! Tests of the glTF loader (`prefilter::scene::gltf`). Every test builds its own small glTF
//! files (JSON through serde_json, buffers by hand), in memory or on disk in a
//! `common::TempDir` (removed when the test passes), loads them, and checks the scene against the geometry it intended: exact positions,
//! windings by signed area, areas against closed forms, cameras against
//! `Camera::pixel_orthographic`. Broken files must each give their own error variant with the
//! file name in the message; mutated files must never panic.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use prefilter::rng::SplitMix64;
use prefilter::scene::gltf::{self, GltfError, LoadOptions, Loaded};
use prefilter::scene::{Camera, Mesh, Projection};
use proptest::prelude::*;
use serde_json::{Value, json};

mod common;

use common::{Doc, FLOAT, TempDir, UNSIGNED_BYTE, UNSIGNED_INT, UNSIGNED_SHORT, glb_bytes};

fn load_bytes(bytes: &[u8]) -> Result<Loaded, GltfError> {
    gltf::load_slice(bytes, None, "test.gltf", &LoadOptions::DEFAULT)
}

fn load_doc(doc: &Doc) -> Loaded {
    load_bytes(&doc.glb()).unwrap()
}

/// Twice the signed area of triangle `t` projected on the plane `z = 0`.
fn area2_xy(m: &Mesh, t: &[u32]) -> f64 {
    let p = |i: usize| m.positions[t[i] as usize].as_dvec3();
    (p(1) - p(0)).cross(p(2) - p(0)).z
}

fn v3(p: [f32; 3]) -> Vec3 {
    Vec3::from(p)
}

fn assert_close(a: Vec3, b: Vec3, tol: f32) {
    assert!((a - b).abs().max_element() <= tol, "{a} vs {b}");
}

const TRIANGLE: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 3.0, 0.0]];

fn triangle_doc() -> Doc {
    let mut d = Doc::new();
    let p = d.vec3(&TRIANGLE);
    let i = d.indices(&[0, 1, 2], UNSIGNED_SHORT);
    d.mesh_node(
        json!([{"attributes": {"POSITION": p}, "indices": i}]),
        json!({}),
    );
    d
}

#[test]
fn triangle_loads_from_external_bin_data_uri_and_glb() {
    let dir = TempDir::new("gltf", "containers");
    let d = triangle_doc();
    let external = d.write_external(dir.path(), "tri");
    let data_uri = dir.join("tri_data.gltf");
    std::fs::write(&data_uri, d.data_uri()).unwrap();
    let glb = dir.join("tri.glb");
    std::fs::write(&glb, d.glb()).unwrap();
    for path in [external, data_uri, glb] {
        let loaded = gltf::load(&path, &LoadOptions::DEFAULT).unwrap();
        let s = &loaded.scene;
        assert_eq!(s.meshes.len(), 1, "{}", path.display());
        let m = &s.meshes[0];
        assert_eq!(m.positions, TRIANGLE.map(v3).to_vec());
        assert_eq!(m.indices, vec![0, 1, 2]);
        assert_eq!(m.offsets, vec![0, 3]);
        assert!(m.normals.is_none() && m.colors.is_none());
        // No material: glTF's default (white, lit, single-sided).
        assert_eq!(s.materials.len(), 1);
        assert_eq!(s.materials[m.material].base_color, Vec3::ONE);
        assert!(s.materials[0].lit && !s.materials[0].double_sided);
        assert_eq!(loaded.default_size, None);
        assert_eq!((s.width, s.height), gltf::DEFAULT_SIZE);
        assert_eq!(s.background, Vec3::ZERO);
        assert_eq!(loaded.stats.triangles, 1);
        assert_eq!(loaded.stats.vertices, 3);
        assert_eq!(loaded.stats.cameras, 0);
    }
    // A GLB needs no base directory.
    assert_eq!(load_doc(&d).scene.meshes[0].positions.len(), 3);
}

#[test]
fn nested_node_transforms_are_baked_into_positions() {
    let mut d = Doc::new();
    let p = d.vec3(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]]);
    let mesh = d.push(
        "meshes",
        json!({"primitives": [{"attributes": {"POSITION": p}}]}),
    );
    let h = std::f32::consts::FRAC_1_SQRT_2;
    // grandchild: matrix, a translation by (0, 0, 5), column-major.
    let mut m = [0.0f32; 16];
    m[0] = 1.0;
    m[5] = 1.0;
    m[10] = 1.0;
    m[15] = 1.0;
    m[14] = 5.0;
    let grandchild = d.push("nodes", json!({"matrix": m, "mesh": mesh}));
    let child = d.push(
        "nodes",
        json!({"rotation": [0.0, 0.0, h, h], "children": [grandchild]}),
    );
    let parent = d.push(
        "nodes",
        json!({"translation": [10.0, 0.0, 0.0], "scale": [2.0, 2.0, 2.0], "children": [child]}),
    );
    d.root(parent);
    // The same mesh instanced untransformed as well.
    let plain = d.push("nodes", json!({"mesh": mesh}));
    d.root(plain);
    let s = load_doc(&d).scene;
    assert_eq!(s.meshes.len(), 2);
    // World = T(10,0,0) · S(2) · Rz(90°) · T(0,0,5).
    let want = [[10.0, 2.0, 10.0], [8.0, 0.0, 10.0], [10.0, 0.0, 10.0]];
    for (got, want) in s.meshes[0].positions.iter().zip(want) {
        assert_close(*got, v3(want), 1e-5);
    }
    assert_eq!(
        s.meshes[1].positions,
        vec![Vec3::X, Vec3::Y, Vec3::ZERO],
        "untransformed instance"
    );
}

#[test]
fn normals_go_through_the_inverse_transpose() {
    let mut d = Doc::new();
    // Triangle in the plane x + y = 1, normal (1, 1, 0)/√2, counter-clockwise around it.
    let p = d.vec3(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 1.0]]);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let n = d.vec3(&[[h, h, 0.0]; 3]);
    d.mesh_node(
        json!([{"attributes": {"POSITION": p, "NORMAL": n}}]),
        json!({"scale": [2.0, 1.0, 1.0]}),
    );
    let s = load_doc(&d).scene;
    let m = &s.meshes[0];
    // Scaled plane x/2 + y = 1: normal ∝ (1/2, 1, 0), i.e. (1, 2, 0)/√5.
    let want = Vec3::new(1.0, 2.0, 0.0) / 5f32.sqrt();
    for n in m.normals.as_ref().unwrap() {
        assert_close(*n, want, 1e-6);
    }
    let t = m.polygon(0);
    let q = |i: usize| m.positions[t[i] as usize].as_dvec3();
    let face = (q(1) - q(0)).cross(q(2) - q(0)).normalize();
    assert!(
        (face - want.as_dvec3()).length() < 1e-6,
        "face normal {face}"
    );
    // All three vertices share one normal: welded? No — distinct positions, three vertices.
    assert_eq!(m.positions.len(), 3);
}

#[test]
fn zero_normals_are_kept_and_counted() {
    let mut d = Doc::new();
    let p = d.vec3(&TRIANGLE);
    let n = d.vec3(&[[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 2.0]]);
    d.mesh_node(
        json!([{"attributes": {"POSITION": p, "NORMAL": n}}]),
        json!({}),
    );
    let loaded = load_doc(&d);
    assert_eq!(loaded.stats.zero_normals, 1);
    assert_eq!(
        loaded.scene.meshes[0].normals.as_ref().unwrap(),
        &vec![Vec3::Z, Vec3::ZERO, Vec3::Z],
        "normals are renormalized"
    );
}

#[test]
fn mirroring_transforms_flip_the_winding() {
    for (scale, normal_z) in [
        ([1.0, 1.0, 1.0], 1.0),
        ([-1.0, 1.0, 1.0], 1.0),
        ([1.0, 1.0, -1.0], -1.0),
    ] {
        let mut d = Doc::new();
        let p = d.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        let n = d.vec3(&[[0.0, 0.0, 1.0]; 3]);
        d.mesh_node(
            json!([{"attributes": {"POSITION": p, "NORMAL": n}}]),
            json!({"scale": scale}),
        );
        let s = load_doc(&d).scene;
        let m = &s.meshes[0];
        let a = area2_xy(m, m.polygon(0));
        assert_eq!(
            m.normals.as_ref().unwrap()[0],
            Vec3::new(0.0, 0.0, normal_z),
            "{scale:?}"
        );
        // The winding agrees with the normal: counter-clockwise seen from where it points.
        assert_eq!(a.signum(), f64::from(normal_z), "scale {scale:?}: area {a}");
        assert_eq!(a.abs(), 1.0);
    }
}

#[test]
fn index_encodings_u8_u16_u32_agree() {
    let quad = [
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [2.0, 2.0, 0.0],
        [0.0, 2.0, 0.0],
    ];
    let idx = [0, 1, 2, 0, 2, 3];
    let mut results = Vec::new();
    for component in [UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT] {
        let mut d = Doc::new();
        let p = d.vec3(&quad);
        let i = d.indices(&idx, component);
        d.mesh_node(
            json!([{"attributes": {"POSITION": p}, "indices": i}]),
            json!({}),
        );
        let m = load_doc(&d).scene.meshes.remove(0);
        assert_eq!(m.indices, idx.to_vec(), "component type {component}");
        assert_eq!(m.positions, quad.map(v3).to_vec());
        results.push(m.indices);
    }
    assert!(results.windows(2).all(|w| w[0] == w[1]));
}

#[test]
fn strips_and_fans_become_counter_clockwise_triangles() {
    // Strip over the rectangle [0, 2] × [0, 1]: v0 (0,1), v1 (0,0), v2 (1,1), v3 (1,0), ...
    let strip: [[f32; 3]; 6] = [
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [2.0, 0.0, 0.0],
    ];
    // Fan: centre and a regular hexagon of radius 1, closed by repeating index 1.
    let mut fan = vec![[0.0f32; 3]];
    for k in 0..6 {
        let a = k as f64 * PI / 3.0;
        fan.push([a.cos() as f32, a.sin() as f32, 0.0]);
    }
    for indexed in [false, true] {
        let mut d = Doc::new();
        let ps = d.vec3(&strip);
        let pf = d.vec3(&fan);
        let (mut s_prim, mut f_prim) = (
            json!({"attributes": {"POSITION": ps}, "mode": 5}),
            json!({"attributes": {"POSITION": pf}, "mode": 6}),
        );
        if indexed {
            s_prim["indices"] = json!(d.indices(&[0, 1, 2, 3, 4, 5], UNSIGNED_BYTE));
            f_prim["indices"] = json!(d.indices(&[0, 1, 2, 3, 4, 5, 6, 1], UNSIGNED_SHORT));
        } else {
            // Without indices the fan cannot close: five triangles instead of six.
            f_prim["mode"] = json!(6);
        }
        d.mesh_node(json!([s_prim, f_prim]), json!({}));
        let loaded = load_doc(&d);
        let s = &loaded.scene;
        let areas = |m: &Mesh| {
            m.polygons()
                .map(|t| area2_xy(m, t) / 2.0)
                .collect::<Vec<_>>()
        };
        let strip_areas = areas(&s.meshes[0]);
        assert_eq!(strip_areas, vec![0.5; 4], "strip, indexed {indexed}");
        assert_eq!(
            s.meshes[0].positions.len(),
            6,
            "strip triangles share vertices"
        );
        let fan_areas = areas(&s.meshes[1]);
        let sector = 3f64.sqrt() / 4.0;
        let want = if indexed { 6 } else { 5 };
        assert_eq!(fan_areas.len(), want);
        for a in &fan_areas {
            assert!((a - sector).abs() < 1e-6, "fan sector area {a}");
        }
        // Every fan triangle uses the centre.
        let fan_mesh = &s.meshes[1];
        let centre = fan_mesh
            .positions
            .iter()
            .position(|p| *p == Vec3::ZERO)
            .unwrap() as u32;
        assert!(fan_mesh.polygons().all(|t| t.contains(&centre)));
        assert_eq!(loaded.stats.degenerate_triangles, 0);
    }
}

#[test]
fn sparse_accessors_substitute_values() {
    let mut d = Doc::new();
    let quad = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let base = d.vec3(&quad);
    // Replace vertex 2 by (5, 5, 0) through u8 sparse indices.
    let si = d.view(&[2u8], None);
    let sv: Vec<u8> = [5.0f32, 5.0, 0.0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let sv = d.view(&sv, None);
    d.json["accessors"][base]["sparse"] = json!({
        "count": 1,
        "indices": {"bufferView": si, "componentType": UNSIGNED_BYTE},
        "values": {"bufferView": sv},
    });
    d.json["accessors"][base]["max"] = json!([5.0, 5.0, 0.0]);
    let i = d.indices(&[0, 1, 2, 0, 2, 3], UNSIGNED_BYTE);
    // Sparse without a bufferView: zeros, then three values at u16 indices 1, 2, 3.
    let zero = d.accessor(None, FLOAT, "VEC3", 4);
    let si2: Vec<u8> = [1u16, 2, 3].iter().flat_map(|v| v.to_le_bytes()).collect();
    let si2 = d.view(&si2, None);
    let sv2: Vec<u8> = [[3.0f32, 0.0, 0.0], [3.0, 2.0, 0.0], [0.0, 2.0, 0.0]]
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let sv2 = d.view(&sv2, None);
    d.json["accessors"][zero]["sparse"] = json!({
        "count": 3,
        "indices": {"bufferView": si2, "byteOffset": 0, "componentType": UNSIGNED_SHORT},
        "values": {"bufferView": sv2, "byteOffset": 0},
    });
    d.json["accessors"][zero]["min"] = json!([0.0, 0.0, 0.0]);
    d.json["accessors"][zero]["max"] = json!([3.0, 2.0, 0.0]);
    d.mesh_node(
        json!([
            {"attributes": {"POSITION": base}, "indices": i},
            {"attributes": {"POSITION": zero}, "indices": i},
        ]),
        json!({}),
    );
    let s = load_doc(&d).scene;
    assert_eq!(
        s.meshes[0].positions,
        vec![Vec3::ZERO, Vec3::X, Vec3::new(5.0, 5.0, 0.0), Vec3::Y]
    );
    assert_eq!(
        s.meshes[1].positions,
        vec![
            Vec3::ZERO,
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(3.0, 2.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0)
        ]
    );
    let total: f64 = s.meshes[1]
        .polygons()
        .map(|t| area2_xy(&s.meshes[1], t) / 2.0)
        .sum();
    assert_eq!(total, 6.0);
}

#[test]
fn vertex_colours_in_every_encoding() {
    let mut d = Doc::new();
    let p = d.vec3(&TRIANGLE);
    // f32 VEC3.
    let f: Vec<u8> = [[0.25f32, 0.5, 1.0]; 3]
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let fv = d.view(&f, None);
    let c_f32 = d.accessor(Some(fv), FLOAT, "VEC3", 3);
    // Normalized u8 VEC4 (alpha dropped).
    let b = [255u8, 51, 0, 128].repeat(3);
    let bv = d.view(&b, None);
    let c_u8 = d.accessor(Some(bv), UNSIGNED_BYTE, "VEC4", 3);
    d.json["accessors"][c_u8]["normalized"] = json!(true);
    // Normalized u16 VEC3 and VEC4 (padded to 4-byte stride as glTF requires for VEC3).
    let s3: Vec<u8> = [65535u16, 13107, 0, 0]
        .repeat(3)
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let s3v = d.view(&s3, Some(8));
    let c_u16 = d.accessor(Some(s3v), UNSIGNED_SHORT, "VEC3", 3);
    d.json["accessors"][c_u16]["normalized"] = json!(true);
    let s4: Vec<u8> = [0u16, 65535, 13107, 65535]
        .repeat(3)
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let s4v = d.view(&s4, None);
    let c_u16x4 = d.accessor(Some(s4v), UNSIGNED_SHORT, "VEC4", 3);
    d.json["accessors"][c_u16x4]["normalized"] = json!(true);
    // Interleaved position (f32 × 3) + colour (u8 × 4), byteStride 16.
    let mut inter = Vec::new();
    for q in TRIANGLE {
        inter.extend(q.iter().flat_map(|v| v.to_le_bytes()));
        inter.extend([0u8, 255, 255, 255]);
    }
    let iv = d.view(&inter, Some(16));
    let ip = d.accessor(Some(iv), FLOAT, "VEC3", 3);
    d.json["accessors"][ip]["min"] = json!([0.0, 0.0, 0.0]);
    d.json["accessors"][ip]["max"] = json!([4.0, 3.0, 0.0]);
    let ic = d.accessor(Some(iv), UNSIGNED_BYTE, "VEC4", 3);
    d.json["accessors"][ic]["byteOffset"] = json!(12);
    d.json["accessors"][ic]["normalized"] = json!(true);
    let mat = d.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0]}}),
    );
    d.mesh_node(
        json!([
            {"attributes": {"POSITION": p, "COLOR_0": c_f32}},
            {"attributes": {"POSITION": p, "COLOR_0": c_u8}},
            {"attributes": {"POSITION": p, "COLOR_0": c_u16}},
            {"attributes": {"POSITION": p, "COLOR_0": c_u16x4}, "material": mat},
            {"attributes": {"POSITION": ip, "COLOR_0": ic}},
        ]),
        json!({}),
    );
    let s = load_doc(&d).scene;
    let want = [
        Vec3::new(0.25, 0.5, 1.0),
        Vec3::new(1.0, 0.2, 0.0),
        Vec3::new(1.0, 0.2, 0.0),
        Vec3::new(0.0, 1.0, 0.2),
        Vec3::new(0.0, 1.0, 1.0),
    ];
    for (k, (m, want)) in s.meshes.iter().zip(want).enumerate() {
        let colors = m.colors.as_ref().expect("colours");
        assert_eq!(colors.len(), 3);
        for c in colors {
            assert_close(*c, want, 1e-7);
        }
        assert_eq!(m.positions, TRIANGLE.map(v3).to_vec(), "primitive {k}");
    }
    // Colours multiply the material colour: the default material (white) where none is given.
    assert_eq!(s.materials[s.meshes[0].material].base_color, Vec3::ONE);
    assert_eq!(
        s.materials[s.meshes[3].material].base_color,
        Vec3::splat(0.5)
    );
}

#[test]
fn materials_lit_unlit_and_double_sided() {
    let mut d = Doc::new();
    d.json["extensionsUsed"] = json!(["KHR_materials_unlit"]);
    d.json["extensionsRequired"] = json!(["KHR_materials_unlit"]);
    let p = d.vec3(&TRIANGLE);
    d.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1.0, 0.5]}}),
    );
    d.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.2, 0.3, 1.0]},
               "extensions": {"KHR_materials_unlit": {}}}),
    );
    d.push("materials", json!({"doubleSided": true}));
    d.mesh_node(
        json!([
            {"attributes": {"POSITION": p}, "material": 0},
            {"attributes": {"POSITION": p}, "material": 1},
            {"attributes": {"POSITION": p}, "material": 2},
            {"attributes": {"POSITION": p}},
        ]),
        json!({}),
    );
    let s = load_doc(&d).scene;
    let mats: Vec<_> = s.meshes.iter().map(|m| s.materials[m.material]).collect();
    assert_eq!(
        s.meshes.iter().map(|m| m.material).collect::<Vec<_>>(),
        vec![0, 1, 2, 3]
    );
    assert_eq!(mats[0].base_color, Vec3::new(0.5, 0.25, 1.0));
    assert!(mats[0].lit && !mats[0].double_sided);
    assert_eq!(mats[1].base_color, Vec3::new(0.1, 0.2, 0.3));
    assert!(!mats[1].lit && !mats[1].double_sided);
    assert_eq!(mats[2].base_color, Vec3::ONE);
    assert!(mats[2].lit && mats[2].double_sided);
    assert!(mats[3].lit && !mats[3].double_sided && mats[3].base_color == Vec3::ONE);
}

fn mesh_doc() -> Doc {
    let mut d = Doc::new();
    let p = d.vec3(&TRIANGLE);
    d.mesh_node(json!([{"attributes": {"POSITION": p}}]), json!({}));
    d
}

#[test]
fn perspective_cameras_with_and_without_aspect_and_zfar() {
    let mut d = mesh_doc();
    d.push(
        "cameras",
        json!({"type": "perspective",
               "perspective": {"yfov": 0.8, "aspectRatio": 1.5, "znear": 0.1, "zfar": 100.0},
               "extras": {"width": 300, "height": 200}}),
    );
    d.push(
        "cameras",
        json!({"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.01}}),
    );
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let a = d.push(
        "nodes",
        json!({"camera": 0, "translation": [0.0, 0.0, 10.0]}),
    );
    let b = d.push(
        "nodes",
        json!({"camera": 1, "translation": [1.0, 2.0, 3.0], "rotation": [0.0, h, 0.0, h]}),
    );
    d.root(a);
    d.root(b);
    let first = load_doc(&d);
    let c = first.scene.camera;
    assert_eq!(
        c.projection,
        Projection::Perspective {
            yfov: 0.8,
            aspect: Some(1.5)
        }
    );
    assert_eq!((c.znear, c.zfar), (0.1, Some(100.0)));
    assert_eq!(
        c.view.transform_point3(Vec3::ZERO),
        Vec3::new(0.0, 0.0, -10.0)
    );
    assert_eq!(first.default_size, Some((300, 200)));
    assert_eq!((first.scene.width, first.scene.height), (300, 200));
    assert_eq!(first.stats.cameras, 2);

    let second = gltf::load_slice(
        &d.glb(),
        None,
        "cams.glb",
        &LoadOptions::DEFAULT.with_camera(1),
    )
    .unwrap();
    let c = second.scene.camera;
    assert_eq!(
        c.projection,
        Projection::Perspective {
            yfov: 0.5,
            aspect: None
        }
    );
    assert_eq!((c.znear, c.zfar), (0.01, None));
    // view · world = identity: the eye sits at the node, looking down its −Z (world −X).
    assert_close(
        c.view.inverse().transform_point3(Vec3::ZERO),
        Vec3::new(1.0, 2.0, 3.0),
        1e-6,
    );
    assert_close(c.view.inverse().transform_vector3(-Vec3::Z), -Vec3::X, 1e-6);
    assert_eq!(second.default_size, None);
    assert_eq!(
        (second.scene.width, second.scene.height),
        gltf::DEFAULT_SIZE
    );
}

#[test]
fn orthographic_camera_keeps_the_one_to_one_pixel_mapping() {
    for extras_on_node in [false, true] {
        let mut d = mesh_doc();
        let size = json!({"width": 320, "height": 200});
        let mut cam = json!({"type": "orthographic",
                             "orthographic": {"xmag": 160.0, "ymag": 100.0, "znear": 0.0, "zfar": 2000.0}});
        let mut node = json!({"camera": 0, "translation": [0.0, 0.0, 1000.0]});
        if extras_on_node {
            node["extras"] = size;
        } else {
            cam["extras"] = size;
        }
        d.push("cameras", cam);
        let n = d.push("nodes", node);
        d.root(n);
        let loaded = load_doc(&d);
        assert_eq!(loaded.default_size, Some((320, 200)));
        let want = Camera::pixel_orthographic(320, 200);
        let got = loaded.scene.camera;
        assert_eq!(got.projection, want.projection);
        assert_eq!((got.znear, got.zfar), (want.znear, want.zfar));
        assert_eq!(got.view, want.view);
        // World (X, Y) → pixel (X + W/2, H/2 − Y): NDC x = X / xmag.
        let p = got.view.transform_point3(Vec3::new(-37.0, 12.5, 3.0));
        let Projection::Orthographic { xmag, ymag } = got.projection else {
            unreachable!()
        };
        let pixel = ((p.x / xmag + 1.0) * 160.0, (1.0 - p.y / ymag) * 100.0);
        assert_eq!(pixel, (-37.0 + 160.0, 100.0 - 12.5));
    }
}

#[test]
fn camera_option_picks_the_nth_camera_node_in_traversal_order() {
    let mut d = mesh_doc();
    d.push("cameras", json!({"type": "orthographic",
                             "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.0, "zfar": 10.0}}));
    d.push(
        "cameras",
        json!({"type": "perspective", "perspective": {"yfov": 1.0, "znear": 1.0}}),
    );
    // Nodes: 1 = camera 1 at z = 1 (a root, listed after node 2's parent);
    // 2 = a parent whose child 3 holds camera 0 at z = 2 (local) + 5 (parent).
    let late = d.push(
        "nodes",
        json!({"camera": 1, "translation": [0.0, 0.0, 1.0]}),
    );
    let child = d.push(
        "nodes",
        json!({"camera": 0, "translation": [0.0, 0.0, 2.0]}),
    );
    let parent = d.push(
        "nodes",
        json!({"translation": [0.0, 0.0, 5.0], "children": [child]}),
    );
    d.set("/scenes/0/nodes", json!([0, parent, late]));
    let bytes = d.glb();
    let pick = |n: usize| {
        gltf::load_slice(
            &bytes,
            None,
            "order.glb",
            &LoadOptions::DEFAULT.with_camera(n),
        )
    };
    let c0 = pick(0).unwrap().scene.camera;
    assert!(matches!(c0.projection, Projection::Orthographic { .. }));
    assert_eq!(c0.view.transform_point3(Vec3::ZERO).z, -7.0);
    let c1 = pick(1).unwrap().scene.camera;
    assert!(matches!(c1.projection, Projection::Perspective { .. }));
    assert_eq!(c1.view.transform_point3(Vec3::ZERO).z, -1.0);
    // Default: the first in traversal order.
    assert_eq!(load_bytes(&bytes).unwrap().scene.camera, c0);
    let err = pick(2).unwrap_err();
    assert!(
        matches!(
            err,
            GltfError::NotFound {
                what: "camera node",
                index: 2,
                count: 2,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("order.glb"));
}

#[test]
fn scene_option_and_background_extras() {
    let mut d = Doc::new();
    let p = d.vec3(&TRIANGLE);
    let q = d.vec3(&[[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]);
    d.mesh_node(json!([{"attributes": {"POSITION": p}}]), json!({}));
    let mesh = d.push(
        "meshes",
        json!({"primitives": [{"attributes": {"POSITION": q}}]}),
    );
    let n = d.push("nodes", json!({"mesh": mesh}));
    d.push(
        "scenes",
        json!({"nodes": [n], "extras": {"background": [0.1, 0.2, 0.3], "other": 1}}),
    );
    d.json["scene"] = json!(1);
    let bytes = d.glb();
    let default = load_bytes(&bytes).unwrap().scene;
    assert_eq!(default.meshes[0].positions[0], Vec3::Z);
    assert_eq!(default.background, Vec3::new(0.1, 0.2, 0.3));
    let first = gltf::load_slice(&bytes, None, "s.glb", &LoadOptions::DEFAULT.with_scene(0))
        .unwrap()
        .scene;
    assert_eq!(first.meshes[0].positions, TRIANGLE.map(v3).to_vec());
    assert_eq!(first.background, Vec3::ZERO);
    let err =
        gltf::load_slice(&bytes, None, "s.glb", &LoadOptions::DEFAULT.with_scene(7)).unwrap_err();
    assert!(
        matches!(
            err,
            GltfError::NotFound {
                what: "scene",
                index: 7,
                count: 2,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn first_directional_light_is_used_and_the_rest_counted() {
    let mut d = mesh_doc();
    d.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    d.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "directional", "color": [1.0, 0.5, 0.25], "intensity": 2.0},
        {"type": "directional"},
        {"type": "point"},
        {"type": "spot", "spot": {}},
    ]}});
    let h = std::f32::consts::FRAC_1_SQRT_2;
    // Rotated −90° about X: the light's −Z points down (−Y), so to_light is +Y.
    for (l, node) in [
        (2, json!({})),
        (0, json!({"rotation": [-h, 0.0, 0.0, h]})),
        (1, json!({})),
        (3, json!({})),
    ] {
        let mut node = node;
        node["extensions"] = json!({"KHR_lights_punctual": {"light": l}});
        let n = d.push("nodes", node);
        d.root(n);
    }
    let loaded = load_doc(&d);
    let l = loaded.scene.lighting;
    assert_close(l.to_light, Vec3::Y, 1e-6);
    assert_eq!(l.color, Vec3::new(2.0, 1.0, 0.5));
    assert_eq!(l.ambient, prefilter::scene::Lighting::default().ambient);
    assert_eq!(loaded.stats.directional_lights_ignored, 1);
    assert_eq!(loaded.stats.other_lights_ignored, 2);
    // No light: the default.
    assert_eq!(
        load_doc(&mesh_doc()).scene.lighting,
        prefilter::scene::Lighting::default()
    );
}

#[test]
fn without_a_camera_the_bounding_box_is_framed() {
    let mut d = Doc::new();
    let p = d.vec3(&[[-3.0, 1.0, -1.0], [5.0, 1.0, 4.0], [5.0, 2.0, -1.0]]);
    d.mesh_node(json!([{"attributes": {"POSITION": p}}]), json!({}));
    let s = load_doc(&d).scene;
    let c = s.camera;
    let Projection::Perspective { yfov, aspect } = c.projection else {
        panic!("{c:?}")
    };
    assert_eq!((yfov, aspect), (gltf::DEFAULT_YFOV, None));
    let zfar = c.zfar.unwrap();
    let half = f64::from(yfov / 2.0).tan();
    for x in [-3.0, 5.0] {
        for y in [1.0, 2.0] {
            for z in [-1.0, 4.0] {
                let q = c.view.as_dmat4().transform_point3(DVec3::new(x, y, z));
                let depth = -q.z;
                assert!(
                    depth > f64::from(c.znear) && depth < f64::from(zfar),
                    "depth {depth}"
                );
                assert!(
                    q.x.abs() <= depth * half && q.y.abs() <= depth * half,
                    "corner {q}"
                );
            }
        }
    }
    // The eye looks at the box centre from DEFAULT_VIEW_DIRECTION.
    let eye = c.view.inverse().transform_point3(Vec3::ZERO);
    let dir = (eye - Vec3::new(1.0, 1.5, 1.5)).normalize();
    assert_close(dir, gltf::DEFAULT_VIEW_DIRECTION.normalize(), 1e-5);
}

#[test]
fn degenerate_triangles_are_skipped_and_counted() {
    let mut d = Doc::new();
    // v3 lies on the line through v0 and v1.
    let p = d.vec3(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [3.0, 0.0, 0.0],
    ]);
    let i = d.indices(&[0, 0, 1, 0, 1, 2, 0, 1, 3, 2, 2, 2], UNSIGNED_SHORT);
    d.mesh_node(
        json!([{"attributes": {"POSITION": p}, "indices": i}]),
        json!({}),
    );
    let loaded = load_doc(&d);
    assert_eq!(loaded.stats.degenerate_triangles, 3);
    assert_eq!(loaded.stats.triangles, 1);
    assert_eq!(
        loaded.scene.meshes[0].positions.len(),
        3,
        "unused vertices are not emitted"
    );

    let mut d = Doc::new();
    let p = d.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]);
    d.mesh_node(json!([{"attributes": {"POSITION": p}}]), json!({}));
    let err = load_bytes(&d.glb()).unwrap_err();
    assert!(matches!(err, GltfError::NoGeometry { .. }), "{err}");
    assert!(err.to_string().contains("1 degenerate"), "{err}");
}

#[test]
fn points_and_lines_are_skipped_and_counted() {
    let mut d = Doc::new();
    let p = d.vec3(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ]);
    let i = d.indices(&[0, 1, 2], UNSIGNED_BYTE);
    d.mesh_node(
        json!([
            {"attributes": {"POSITION": p}, "mode": 1},
            {"attributes": {"POSITION": p}, "mode": 0},
            {"attributes": {"POSITION": p}, "indices": i},
        ]),
        json!({}),
    );
    let loaded = load_doc(&d);
    assert_eq!(loaded.stats.primitives_skipped, 2);
    assert_eq!(loaded.scene.meshes.len(), 1);
    assert_eq!(loaded.scene.meshes[0].indices, vec![0, 1, 2]);
}

/// A unit cube as exporters write it: 24 vertices, each face with its own normal.
fn split_cube(with_normals: bool) -> Doc {
    let mut pos = Vec::new();
    let mut nor = Vec::new();
    let mut idx = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = [0.0; 3];
            n[axis] = sign;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = pos.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0; 3];
                p[axis] = sign;
                p[u] = a;
                p[v] = b * sign;
                pos.push(p);
                nor.push(n);
            }
            idx.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    let mut d = Doc::new();
    let p = d.vec3(&pos);
    let i = d.indices(&idx, UNSIGNED_SHORT);
    let mut attrs = json!({"POSITION": p});
    if with_normals {
        attrs["NORMAL"] = json!(d.vec3(&nor));
    }
    d.mesh_node(json!([{"attributes": attrs, "indices": i}]), json!({}));
    d
}

#[test]
fn split_normal_cube_stays_split_and_welds_without_normals() {
    let loaded = load_doc(&split_cube(true));
    let m = &loaded.scene.meshes[0];
    assert_eq!(m.positions.len(), 24, "creases stay split");
    assert_eq!(loaded.stats.vertices_welded, 0);
    assert_eq!(m.polygon_count(), 12);
    // Every face is outward and counter-clockwise: geometric normal · vertex normal = area·2.
    for t in m.polygons() {
        let q = |i: usize| m.positions[t[i] as usize].as_dvec3();
        let face = (q(1) - q(0)).cross(q(2) - q(0));
        let n = m.normals.as_ref().unwrap()[t[0] as usize].as_dvec3();
        assert_eq!(face.dot(n), 4.0, "triangle {t:?}");
    }
    // The same cube without normals: nothing tells the faces apart, 8 corners remain.
    let loaded = load_doc(&split_cube(false));
    assert_eq!(loaded.scene.meshes[0].positions.len(), 8);
    assert_eq!(loaded.stats.vertices_welded, 16);
}

#[test]
fn colour_boundaries_stay_split() {
    let mut d = Doc::new();
    // Two triangles sharing the edge (1,0)–(0,1), one red, one green.
    let p = d.vec3(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ]);
    let c = d.vec3(&[
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ]);
    d.mesh_node(
        json!([{"attributes": {"POSITION": p, "COLOR_0": c}}]),
        json!({}),
    );
    let loaded = load_doc(&d);
    assert_eq!(loaded.scene.meshes[0].positions.len(), 6);
    assert_eq!(loaded.stats.vertices_welded, 0);
}

#[test]
fn uv_split_sphere_is_welded_to_shared_indices() {
    // A UV sphere as exporters write it: a seam column duplicated (u = 0 and u = 1) and a
    // copy of each pole per segment, all with TEXCOORD_0; positions and normals of copies are
    // bitwise equal. Then exploded to a triangle soup (every triangle its own three vertices).
    let (rings, segs) = (6usize, 8usize);
    let vertex = |r: usize, s: usize| -> ([f32; 3], [f32; 2]) {
        let theta = PI * r as f64 / rings as f64;
        let phi = 2.0 * PI * (s % segs) as f64 / segs as f64;
        let p = if r == 0 {
            [0.0, 1.0, 0.0]
        } else if r == rings {
            [0.0, -1.0, 0.0]
        } else {
            [
                (theta.sin() * phi.cos()) as f32,
                theta.cos() as f32,
                (-theta.sin() * phi.sin()) as f32,
            ]
        };
        (p, [s as f32 / segs as f32, r as f32 / rings as f32])
    };
    let mut tris = Vec::new();
    for r in 0..rings {
        for s in 0..segs {
            let (a, b, c, e) = ((r, s), (r + 1, s), (r + 1, s + 1), (r, s + 1));
            if r != 0 {
                tris.push([a, b, e]);
            }
            if r != rings - 1 {
                tris.push([e, b, c]);
            }
        }
    }
    let mut pos = Vec::new();
    let mut uv = Vec::new();
    for t in &tris {
        for &(r, s) in t {
            let (p, w) = vertex(r, s);
            pos.push(p);
            uv.push(w);
        }
    }
    let mut d = Doc::new();
    let p = d.vec3(&pos);
    let n = d.vec3(&pos); // unit sphere: normal = position
    let uvb: Vec<u8> = uv.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    let uvv = d.view(&uvb, None);
    let t = d.accessor(Some(uvv), FLOAT, "VEC2", uv.len());
    d.mesh_node(
        json!([{"attributes": {"POSITION": p, "NORMAL": n, "TEXCOORD_0": t}}]),
        json!({}),
    );
    let loaded = load_doc(&d);
    let m = &loaded.scene.meshes[0];
    let unique = 2 + (rings - 1) * segs;
    assert_eq!(m.positions.len(), unique);
    assert_eq!(loaded.stats.vertices_welded, pos.len() - unique);
    assert_eq!(m.polygon_count(), tris.len());
    // Closed and smooth: every edge is shared by exactly two triangles, in opposite directions.
    let mut edges = std::collections::HashMap::new();
    for t in m.polygons() {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    for (&(a, b), &count) in &edges {
        assert_eq!(count, 1, "directed edge {a}→{b}");
        assert_eq!(
            edges.get(&(b, a)),
            Some(&1),
            "edge {a}–{b} has no neighbour"
        );
    }
    // Outward winding everywhere.
    for t in m.polygons() {
        let q = |i: usize| m.positions[t[i] as usize].as_dvec3();
        let face = (q(1) - q(0)).cross(q(2) - q(0));
        assert!(face.dot(q(0) + q(1) + q(2)) > 0.0);
    }
}

#[test]
fn memory_bound_refuses_up_front() {
    // A sparse accessor without a buffer view claims a billion vertices: no data backs it.
    let mut d = Doc::new();
    let si = d.view(&[0u8, 0, 0, 0], None);
    let sv = d.view(&[0u8; 12], None);
    let a = d.accessor(None, FLOAT, "VEC3", 1_000_000_000);
    d.json["accessors"][a]["sparse"] = json!({"count": 1,
        "indices": {"bufferView": si, "componentType": UNSIGNED_INT}, "values": {"bufferView": sv}});
    d.json["accessors"][a]["min"] = json!([0.0, 0.0, 0.0]);
    d.json["accessors"][a]["max"] = json!([0.0, 0.0, 0.0]);
    d.mesh_node(json!([{"attributes": {"POSITION": a}}]), json!({}));
    let err = gltf::load_slice(&d.glb(), None, "huge.glb", &LoadOptions::DEFAULT).unwrap_err();
    assert!(
        matches!(err, GltfError::TooLarge { needed, limit: gltf::DEFAULT_MAX_BYTES, .. } if needed > 200_000_000_000),
        "{err}"
    );
    assert!(err.to_string().contains("huge.glb"));
    // A small file under a small bound.
    let small = triangle_doc().glb();
    let err = gltf::load_slice(
        &small,
        None,
        "t.glb",
        &LoadOptions::DEFAULT.with_max_bytes(100),
    )
    .unwrap_err();
    assert!(
        matches!(err, GltfError::TooLarge { limit: 100, .. }),
        "{err}"
    );
    let dir = TempDir::new("gltf", "memory");
    let path = dir.join("small.glb");
    std::fs::write(&path, &small).unwrap();
    let err = gltf::load(&path, &LoadOptions::DEFAULT.with_max_bytes(50)).unwrap_err();
    assert!(
        matches!(err, GltfError::TooLarge { needed, limit: 50, .. } if needed == small.len() as u64),
        "file size refused before reading: {err}"
    );
    let ok = gltf::load_slice(&small, None, "t.glb", &LoadOptions::DEFAULT).unwrap();
    assert!(
        ok.stats.estimated_bytes < 2000,
        "{}",
        ok.stats.estimated_bytes
    );
    // An image size whose pixels would not fit.
    let mut d = mesh_doc();
    d.push(
        "cameras",
        json!({"type": "perspective", "perspective": {"yfov": 1.0, "znear": 1.0},
                             "extras": {"width": 100_000, "height": 100_000}}),
    );
    let n = d.push("nodes", json!({"camera": 0}));
    d.root(n);
    let err = load_bytes(&d.glb()).unwrap_err();
    assert!(
        matches!(
            err,
            GltfError::TooLarge {
                needed: 120_000_000_000,
                ..
            }
        ),
        "{err}"
    );
}

/// How a broken case is stored: `.gltf` + `.bin`, `.gltf` alone, or raw bytes as `.glb`.
enum Broken {
    External(Doc),
    ExternalWithBin(Doc, Vec<u8>),
    Json(Value),
    Raw(&'static str, Vec<u8>),
}

fn write_broken(dir: &Path, name: &str, case: Broken) -> PathBuf {
    match case {
        Broken::External(d) => d.write_external(dir, name),
        Broken::ExternalWithBin(d, bin) => {
            let path = d.write_external(dir, name);
            std::fs::write(dir.join(format!("{name}.bin")), bin).unwrap();
            path
        }
        Broken::Json(v) => {
            let path = dir.join(format!("{name}.gltf"));
            std::fs::write(&path, serde_json::to_vec(&v).unwrap()).unwrap();
            path
        }
        Broken::Raw(ext, bytes) => {
            let path = dir.join(format!("{name}.{ext}"));
            std::fs::write(&path, bytes).unwrap();
            path
        }
    }
}

#[test]
fn broken_files_give_specific_errors_naming_the_file() {
    type Check = fn(&GltfError) -> bool;
    let dir = TempDir::new("gltf", "broken");
    let good = triangle_doc();
    let glb = good.glb();
    let with = |f: &dyn Fn(&mut Doc)| {
        let mut d = triangle_doc();
        f(&mut d);
        d
    };
    let cases: Vec<(&str, Broken, Check, &str)> = vec![
        (
            "truncated_glb",
            Broken::Raw("glb", glb[..glb.len() - 10].to_vec()),
            |e| matches!(e, GltfError::NotGltf { .. }),
            "truncated GLB",
        ),
        (
            "truncated_glb_header",
            Broken::Raw("glb", glb[..7].to_vec()),
            |e| matches!(e, GltfError::NotGltf { .. }),
            "truncated GLB header",
        ),
        (
            "wrong_magic",
            Broken::Raw("glb", [b"glTX", &glb[4..]].concat()),
            |e| matches!(e, GltfError::NotGltf { .. }),
            "bad magic",
        ),
        (
            "glb_version_1",
            Broken::Raw("glb", [&glb[..4], &1u32.to_le_bytes(), &glb[8..]].concat()),
            |e| matches!(e, GltfError::NotGltf { .. }),
            "version 1",
        ),
        (
            "bad_json",
            Broken::Raw("gltf", b"{\"asset\": {\"version\": \"2.0\"},, }".to_vec()),
            |e| matches!(e, GltfError::BadJson { line: 1, .. }),
            "bad glTF JSON",
        ),
        (
            "missing_asset",
            Broken::Json(json!({"scenes": []})),
            |e| matches!(e, GltfError::BadJson { .. }),
            "asset",
        ),
        (
            "missing_bin_file",
            Broken::Json(good.with_buffer(Some("nowhere.bin".into()))),
            |e| matches!(e, GltfError::MissingBuffer { buffer: 0, .. }),
            "nowhere.bin",
        ),
        (
            "short_buffer",
            Broken::ExternalWithBin(good.clone(), good.bin[..20].to_vec()),
            |e| {
                matches!(
                    e,
                    GltfError::ShortBuffer {
                        buffer: 0,
                        needed: 42,
                        got: 20,
                        ..
                    }
                )
            },
            "byteLength 42 bytes, got 20",
        ),
        (
            "zero_size_bin",
            Broken::ExternalWithBin(good.clone(), Vec::new()),
            |e| matches!(e, GltfError::ShortBuffer { got: 0, .. }),
            "got 0",
        ),
        (
            "zero_byte_length",
            Broken::Json({
                let mut j = good.with_buffer(Some("x.bin".into()));
                j["buffers"][0]["byteLength"] = json!(0);
                j
            }),
            |e| matches!(e, GltfError::Invalid { .. }),
            "byteLength 0",
        ),
        (
            "index_out_of_range",
            Broken::External(with(&|d| {
                let i = d.indices(&[0, 1, 3], UNSIGNED_BYTE);
                d.json["meshes"][0]["primitives"][0]["indices"] = json!(i);
            })),
            |e| {
                matches!(
                    e,
                    GltfError::IndexOutOfRange {
                        index: 3,
                        count: 3,
                        ..
                    }
                )
            },
            "index 3",
        ),
        (
            "sparse_index_out_of_range",
            Broken::External(with(&|d| {
                let si = d.view(&[9u8], None);
                let sv = d.view(&[0u8; 12], None);
                d.json["accessors"][0]["sparse"] = json!({"count": 1,
                "indices": {"bufferView": si, "componentType": UNSIGNED_BYTE},
                "values": {"bufferView": sv}});
            })),
            |e| matches!(e, GltfError::IndexOutOfRange { index: 9, .. }),
            "sparse entry 0",
        ),
        (
            "nan_position",
            Broken::External(with(&|d| {
                d.bin[4..8].copy_from_slice(&f32::NAN.to_le_bytes());
            })),
            |e| matches!(e, GltfError::NonFinite { element: 0, .. }),
            "NaN or infinite",
        ),
        (
            "infinite_after_transform",
            Broken::External(with(&|d| {
                d.json["nodes"][0]["scale"] = json!([1e38, 1.0, 1.0]);
            })),
            |e| matches!(e, GltfError::NonFinite { element: 1, .. }),
            "world-space",
        ),
        (
            "required_unknown_extension",
            Broken::External(with(&|d| {
                d.json["extensionsRequired"] = json!(["KHR_materials_unlit", "EXT_imaginary"]);
            })),
            |e| matches!(e, GltfError::UnsupportedExtension { name, .. } if name == "EXT_imaginary"),
            "KHR_lights_punctual, KHR_materials_unlit",
        ),
        (
            "position_vec2",
            Broken::External(with(&|d| {
                d.json["accessors"][0]["type"] = json!("VEC2");
                d.json["accessors"][0]["min"] = json!([0.0, 0.0, 0.0]);
            })),
            |e| {
                matches!(
                    e,
                    GltfError::WrongAccessorType {
                        semantic: "POSITION",
                        ..
                    }
                )
            },
            "VEC2 of FLOAT",
        ),
        (
            "colour_not_normalized",
            Broken::External(with(&|d| {
                let v = d.view(&[255u8; 12], None);
                let c = d.accessor(Some(v), UNSIGNED_BYTE, "VEC4", 3);
                d.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = json!(c);
            })),
            |e| {
                matches!(
                    e,
                    GltfError::WrongAccessorType {
                        semantic: "COLOR_0",
                        ..
                    }
                )
            },
            "VEC4 of UNSIGNED_BYTE",
        ),
        (
            "float_indices",
            Broken::External(with(&|d| {
                d.json["accessors"][1]["componentType"] = json!(FLOAT);
            })),
            |e| {
                matches!(
                    e,
                    GltfError::WrongAccessorType {
                        semantic: "indices",
                        ..
                    }
                )
            },
            "SCALAR of FLOAT",
        ),
        (
            "no_meshes",
            Broken::Json(
                json!({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{}]}),
            ),
            |e| matches!(e, GltfError::NoGeometry { .. }),
            "no triangles",
        ),
        (
            "no_scenes",
            Broken::Json(json!({"asset": {"version": "2.0"}})),
            |e| matches!(e, GltfError::NoGeometry { .. }),
            "no scene",
        ),
        (
            "accessor_past_view",
            Broken::External(with(&|d| {
                d.json["accessors"][0]["count"] = json!(4);
            })),
            |e| {
                matches!(
                    e,
                    GltfError::OutOfBounds {
                        needed: 48,
                        got: 36,
                        ..
                    }
                )
            },
            "bufferView 0",
        ),
        (
            "view_past_buffer",
            Broken::External(with(&|d| {
                d.json["bufferViews"][0]["byteLength"] = json!(400);
            })),
            |e| matches!(e, GltfError::OutOfBounds { needed: 400, .. }),
            "buffer 0",
        ),
        (
            "position_accessor_missing",
            Broken::External(with(&|d| {
                d.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99);
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "POSITION accessor 99",
        ),
        (
            "node_cycle",
            Broken::External(with(&|d| {
                d.json["nodes"][0]["children"] = json!([0]);
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "reached twice",
        ),
        (
            "stride_too_short",
            Broken::External(with(&|d| {
                d.json["bufferViews"][0]["byteStride"] = json!(8);
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "byteStride 8",
        ),
        (
            "normal_count_mismatch",
            Broken::External(with(&|d| {
                let n = d.vec3(&[[0.0, 0.0, 1.0]; 2]);
                d.json["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(n);
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "POSITION has 3",
        ),
        (
            "http_buffer",
            Broken::Json(good.with_buffer(Some("http://example.com/a.bin".into()))),
            |e| matches!(e, GltfError::MissingBuffer { .. }),
            "relative",
        ),
        (
            "bad_base64",
            Broken::Json(good.with_buffer(Some("data:application/octet-stream;base64,@@@".into()))),
            |e| matches!(e, GltfError::MissingBuffer { .. }),
            "base64",
        ),
        (
            "bad_background",
            Broken::External(with(&|d| {
                d.json["scenes"][0]["extras"] = json!({"background": [1.0, "red"]});
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "background",
        ),
        (
            "asset_version_3",
            Broken::External(with(&|d| d.json["asset"]["version"] = json!("3.0"))),
            |e| matches!(e, GltfError::Invalid { .. }),
            "asset.version is \"3.0\"; only glTF 2.x",
        ),
        (
            "asset_version_garbled",
            Broken::External(with(&|d| d.json["asset"]["version"] = json!("two"))),
            |e| matches!(e, GltfError::Invalid { .. }),
            "asset.version is \"two\"",
        ),
        (
            "min_version_2_1",
            Broken::External(with(&|d| d.json["asset"]["minVersion"] = json!("2.1"))),
            |e| matches!(e, GltfError::Invalid { .. }),
            "asset.minVersion is \"2.1\"",
        ),
        (
            "base_color_above_one",
            Broken::External(with(&|d| {
                let m = d.push(
                    "materials",
                    json!({"pbrMetallicRoughness": {"baseColorFactor": [1.5, 0.5, 0.5, 1.0]}}),
                );
                d.json["meshes"][0]["primitives"][0]["material"] = json!(m);
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "material 0: baseColorFactor[0] is 1.5, outside [0, 1]",
        ),
        (
            "base_color_negative",
            Broken::External(with(&|d| {
                d.push(
                    "materials",
                    json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, -0.25, 0.5, 1.0]}}),
                );
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "baseColorFactor[1] is -0.25",
        ),
        (
            "base_color_3e38",
            Broken::External(with(&|d| {
                d.push(
                    "materials",
                    json!({"pbrMetallicRoughness": {"baseColorFactor": [3e38, 3e38, 3e38, 1.0]}}),
                );
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "baseColorFactor[0] is 3e38",
        ),
        (
            "index_count_not_a_multiple_of_3",
            Broken::External(with(&|d| {
                let i = d.indices(&[0, 1, 2, 0], UNSIGNED_BYTE);
                d.json["meshes"][0]["primitives"][0]["indices"] = json!(i);
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "mesh 0 primitive 0: 4 indices in triangle mode, not a multiple of 3",
        ),
        (
            "vertex_count_not_a_multiple_of_3",
            Broken::External(with(&|d| {
                let p = d.vec3(&[
                    [0.0, 0.0, 0.0],
                    [1.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0],
                    [1.0, 1.0, 0.0],
                ]);
                d.json["meshes"][0]["primitives"][0] = json!({"attributes": {"POSITION": p}});
                d.json["accessors"][p]["min"] = json!([0.0, 0.0, 0.0]);
                d.json["accessors"][p]["max"] = json!([1.0, 1.0, 0.0]);
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "4 vertices in triangle mode",
        ),
        (
            "nan_position_without_bounds",
            Broken::External(with(&|d| {
                d.bin[4..8].copy_from_slice(&f32::NAN.to_le_bytes());
                let a = d.json["accessors"][0].as_object_mut().unwrap();
                a.remove("min");
                a.remove("max");
            })),
            |e| matches!(e, GltfError::NonFinite { element: 0, .. }),
            "POSITION accessor 0 has a NaN or infinite value at element 0",
        ),
        (
            "buffer_from_a_device",
            Broken::Json(good.with_buffer(Some("../../../../../../../../dev/urandom".into()))),
            |e| matches!(e, GltfError::MissingBuffer { .. }),
            "is outside the file's folder (allow it with --allow-outside-folder)",
        ),
        (
            "camera_zero_yfov",
            Broken::External(with(&|d| {
                d.push(
                    "cameras",
                    json!({"type": "perspective", "perspective": {"yfov": 0.0, "znear": 1.0}}),
                );
                let n = d.push("nodes", json!({"camera": 0}));
                d.root(n);
            })),
            |e| matches!(e, GltfError::Invalid { .. }),
            "yfov",
        ),
    ];
    for (name, case, check, text) in cases {
        let path = write_broken(dir.path(), name, case);
        let result = std::panic::catch_unwind(|| gltf::load(&path, &LoadOptions::DEFAULT));
        let err = match result {
            Ok(Ok(_)) => panic!("{name}: loaded"),
            Ok(Err(e)) => e,
            Err(_) => panic!("{name}: panicked"),
        };
        let msg = err.to_string();
        assert!(check(&err), "{name}: wrong variant: {err:?}");
        assert!(msg.contains(text), "{name}: {msg:?} lacks {text:?}");
        let file = path.display().to_string();
        assert!(
            msg.starts_with(&file),
            "{name}: {msg:?} does not name {file}"
        );
        assert_eq!(err.file(), file);
    }
    // A relative URI out of the folder, to a file that is there: refused, unless allowed.
    let sub = dir.join("sub");
    std::fs::create_dir(&sub).unwrap();
    let escape = write_broken(
        &sub,
        "escape",
        Broken::Json(good.with_buffer(Some("../outside.bin".into()))),
    );
    std::fs::write(dir.join("outside.bin"), &good.bin).unwrap();
    let err = gltf::load(&escape, &LoadOptions::DEFAULT).unwrap_err();
    assert!(
        err.to_string().contains("outside the file's folder"),
        "{err}"
    );
    let allowed = LoadOptions::DEFAULT.with_outside_folder(true);
    assert_eq!(gltf::load(&escape, &allowed).unwrap().stats.triangles, 1);
    let missing = dir.join("does_not_exist.glb");
    let err = gltf::load(&missing, &LoadOptions::DEFAULT).unwrap_err();
    assert!(matches!(err, GltfError::Unreadable { .. }), "{err}");
    assert!(err.to_string().contains("does_not_exist.glb"));
}

/// A file exercising most paths (sparse, strip, colours, camera, light, extras) for mutation.
fn rich_doc() -> Doc {
    let mut d = split_cube(true);
    let p = d.vec3(&[
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
    ]);
    let c = d.view(&[255u8, 0, 0, 255].repeat(4), None);
    let c = d.accessor(Some(c), UNSIGNED_BYTE, "VEC4", 4);
    d.json["accessors"][c]["normalized"] = json!(true);
    let si = d.view(&[1u8], None);
    let sv: Vec<u8> = [0.5f32, 0.0, 0.0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let sv = d.view(&sv, None);
    d.json["accessors"][p]["sparse"] = json!({"count": 1,
        "indices": {"bufferView": si, "componentType": UNSIGNED_BYTE}, "values": {"bufferView": sv}});
    let i = d.indices(&[0, 1, 2, 3], UNSIGNED_SHORT);
    d.push("materials", json!({"doubleSided": true}));
    d.mesh_node(
        json!([{"attributes": {"POSITION": p, "COLOR_0": c}, "indices": i, "mode": 5, "material": 0}]),
        json!({"scale": [-1.0, 1.0, 1.0], "children": []}),
    );
    d.push("cameras", json!({"type": "orthographic",
        "orthographic": {"xmag": 2.0, "ymag": 2.0, "znear": 0.0, "zfar": 20.0}, "extras": {"width": 8, "height": 8}}));
    d.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "directional"}]}});
    let n = d.push(
        "nodes",
        json!({"camera": 0, "translation": [0.0, 0.0, 5.0],
        "extensions": {"KHR_lights_punctual": {"light": 0}}}),
    );
    d.root(n);
    d
}

#[test]
fn rich_file_loads() {
    let loaded = load_doc(&rich_doc());
    assert_eq!(loaded.scene.meshes.len(), 2);
    assert_eq!(loaded.default_size, Some((8, 8)));
    assert_eq!(loaded.scene.meshes[1].polygon_count(), 2);
    let strip = &loaded.scene.meshes[1].positions;
    assert!(
        strip.contains(&Vec3::new(-0.5, 0.0, 0.0)),
        "sparse value, mirrored: {strip:?}"
    );
}

fn must_not_panic(bytes: &[u8], base: Option<&Path>) -> Result<(), String> {
    std::panic::catch_unwind(|| {
        let _ = gltf::load_slice(
            bytes,
            base,
            "mutant",
            &LoadOptions::DEFAULT.with_max_bytes(1 << 26),
        );
    })
    .map_err(|_| format!("panicked on {} bytes", bytes.len()))
}

#[test]
fn every_truncation_and_byte_smash_of_a_glb_is_handled() {
    let glb = rich_doc().glb();
    for len in 0..glb.len() {
        must_not_panic(&glb[..len], None).unwrap();
        if len < glb.len() {
            assert!(
                load_bytes(&glb[..len]).is_err(),
                "truncated to {len} loaded"
            );
        }
    }
    for at in 0..glb.len() {
        for value in [0x00, 0xFF, 0x7F, 0x80] {
            let mut m = glb.clone();
            m[at] = value;
            must_not_panic(&m, None).unwrap();
        }
    }
}

/// Regression: a POSITION accessor index past the accessor array made the `gltf` crate's
/// validation index out of bounds (panic) — now refused before validation.
#[test]
fn regression_position_accessor_index_past_the_end() {
    let mut d = triangle_doc();
    d.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(2);
    let err = load_bytes(&d.glb()).unwrap_err();
    assert!(matches!(err, GltfError::Invalid { .. }), "{err}");
}

/// Regression: a GLB header length below 12 underflowed in the `gltf` crate's GLB parser; the
/// loader parses GLB containers itself.
#[test]
fn regression_glb_length_below_header_size() {
    let mut glb = triangle_doc().glb();
    glb[8..12].copy_from_slice(&4u32.to_le_bytes());
    let err = load_bytes(&glb).unwrap_err();
    assert!(matches!(err, GltfError::NotGltf { .. }), "{err}");
}

#[derive(Clone, Debug)]
enum Mutation {
    Flip(usize, u8),
    Truncate(usize),
    Splice(usize, usize, Vec<u8>),
}

fn mutate(bytes: &mut Vec<u8>, m: &Mutation) {
    let n = bytes.len().max(1);
    match m {
        Mutation::Flip(at, bit) => {
            if let Some(b) = bytes.get_mut(at % n) {
                *b ^= 1 << (bit % 8);
            }
        }
        Mutation::Truncate(len) => bytes.truncate(len % n),
        Mutation::Splice(at, len, with) => {
            let at = at % n;
            let end = (at + len).min(bytes.len());
            bytes.splice(at.min(bytes.len())..end, with.iter().copied());
        }
    }
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0usize..1 << 20, 0u8..8).prop_map(|(a, b)| Mutation::Flip(a, b)),
        (0usize..1 << 20).prop_map(Mutation::Truncate),
        (
            0usize..1 << 20,
            0usize..16,
            prop::collection::vec(any::<u8>(), 0..16)
        )
            .prop_map(|(a, l, w)| Mutation::Splice(a, l, w)),
    ]
}

/// Splices digits and JSON punctuation into the JSON text (more likely to stay parseable).
fn json_mutation() -> impl Strategy<Value = Mutation> {
    let token = prop::sample::select(vec![
        "0",
        "-1",
        "4294967295",
        "1e39",
        "99",
        "[]",
        "{}",
        "null",
        "\"x\"",
        ",",
        "3",
        "1.5",
        "true",
    ]);
    prop_oneof![
        mutation(),
        (0usize..1 << 20, 0usize..4, token).prop_map(|(a, l, t)| Mutation::Splice(
            a,
            l,
            t.as_bytes().to_vec()
        )),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn mutated_glb_never_panics(ms in prop::collection::vec(mutation(), 1..4)) {
        let mut bytes = rich_doc().glb();
        for m in &ms {
            mutate(&mut bytes, m);
        }
        prop_assert!(must_not_panic(&bytes, None).is_ok(), "{:?}", ms);
    }

    #[test]
    fn mutated_gltf_json_never_panics(ms in prop::collection::vec(json_mutation(), 1..4)) {
        let mut bytes = rich_doc().data_uri();
        for m in &ms {
            mutate(&mut bytes, m);
        }
        prop_assert!(must_not_panic(&bytes, None).is_ok(), "{:?}", ms);
    }
}

#[test]
fn mutated_external_buffer_never_panics() {
    // Every byte of the external .bin set to 0xFF in turn (NaN floats, huge indices).
    let dir = TempDir::new("gltf", "external-mutants");
    let d = rich_doc();
    let path = d.write_external(dir.path(), "rich");
    let json = std::fs::read(&path).unwrap();
    for at in (0..d.bin.len()).step_by(3) {
        let mut bin = d.bin.clone();
        bin[at] = 0xFF;
        std::fs::write(dir.join("rich.bin"), &bin).unwrap();
        must_not_panic(&json, Some(dir.path())).unwrap();
    }
}

/// Fuzz finds kept as regression inputs: every file in `tests/fuzz-finds/` (crashes of the
/// mutation loop below or of the libFuzzer target, `tests/fuzz/`), each loaded as a `.glb` or
/// `.gltf` by its contents.
fn kept_finds() -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-finds");
    let mut finds: Vec<_> = std::fs::read_dir(&dir)
        .map(|entries| {
            entries
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|e| e == "bin"))
                .map(|p| (p.display().to_string(), std::fs::read(&p).unwrap()))
                .collect()
        })
        .unwrap_or_default();
    finds.sort();
    finds
}

#[test]
fn kept_fuzz_finds_are_refused_without_a_panic() {
    let finds = kept_finds();
    assert!(
        !finds.is_empty(),
        "tests/fuzz-finds/ holds the fuzzers' finds"
    );
    for (name, bytes) in &finds {
        must_not_panic(bytes, None).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

/// A seed of the mutation loop: a GLB kept as its two chunks, so that edits of the JSON or
/// the binary buffer can be put back into a well-formed container (or not), or a `.gltf`'s
/// JSON.
enum Seed {
    Glb { json: Vec<u8>, bin: Vec<u8> },
    Json(Vec<u8>),
}

/// The seed corpus: a rich file (sparse accessor, strip, colours, mirrored node, camera,
/// light, extras) and a plain triangle, each as GLB and as data-URI JSON.
fn fuzz_seeds() -> Vec<Seed> {
    let glb = |d: &Doc| Seed::Glb {
        json: serde_json::to_vec(&d.with_buffer(None)).unwrap(),
        bin: d.bin.clone(),
    };
    let (rich, triangle) = (rich_doc(), triangle_doc());
    vec![
        glb(&rich),
        glb(&triangle),
        Seed::Json(rich.data_uri()),
        Seed::Json(triangle.data_uri()),
    ]
}

/// An input made from a seed by 1–8 edits: of a GLB's JSON (mostly numbers replaced, see
/// [`replace_number`]) or binary chunk, reassembled into a well-formed container seven times
/// in eight (else the container's bytes are edited too); of a `.gltf`'s JSON alike.
fn fuzz_input(seeds: &[Seed], rng: &mut SplitMix64) -> Vec<u8> {
    let pieces: Vec<&[u8]> = seeds
        .iter()
        .flat_map(|s| match s {
            Seed::Glb { json, bin } => vec![json.as_slice(), bin.as_slice()],
            Seed::Json(json) => vec![json.as_slice()],
        })
        .collect();
    let edits = 1 + rng.next_u64() % 8;
    match &seeds[(rng.next_u64() % seeds.len() as u64) as usize] {
        Seed::Glb { json, bin } => {
            let (mut json, mut bin) = (json.clone(), bin.clone());
            for _ in 0..edits {
                match rng.next_u64() % 8 {
                    0 | 1 => fuzz_edit(&mut bin, &pieces, rng),
                    2 => fuzz_edit(&mut json, &pieces, rng),
                    _ => replace_number(&mut json, rng),
                }
            }
            let mut bytes = glb_bytes(&json, &bin);
            if rng.next_u64().is_multiple_of(8) {
                fuzz_edit(&mut bytes, &pieces, rng);
            }
            bytes
        }
        Seed::Json(json) => {
            let mut json = json.clone();
            for _ in 0..edits {
                match rng.next_u64() % 4 {
                    0 => fuzz_edit(&mut json, &pieces, rng),
                    _ => replace_number(&mut json, rng),
                }
            }
            json
        }
    }
}

/// Replaces the number at or after a random place of JSON text by another one, mostly a small
/// count or index (the text stays JSON, and most often stays glTF).
fn replace_number(json: &mut Vec<u8>, rng: &mut SplitMix64) {
    const NUMBERS: [&str; 18] = [
        "0",
        "1",
        "2",
        "3",
        "4",
        "5",
        "6",
        "7",
        "8",
        "12",
        "16",
        "36",
        "255",
        "65535",
        "4294967295",
        "0.5",
        "-1",
        "1e39",
    ];
    let number = |b: &u8| b.is_ascii_digit() || b"-+.eE".contains(b);
    let from = (rng.next_u64() % (json.len() as u64 + 1)) as usize;
    if let Some(start) = json[from..].iter().position(u8::is_ascii_digit) {
        let mut start = from + start;
        while start > 0 && number(&json[start - 1]) {
            start -= 1;
        }
        let end = start + json[start..].iter().take_while(|b| number(b)).count();
        let with = NUMBERS[(rng.next_u64() % NUMBERS.len() as u64) as usize];
        json.splice(start..end, with.bytes());
    }
}

/// One random edit of `bytes`: a bit flip, an interesting little-endian `u32` over an aligned
/// word (lengths, counts and offsets of the GLB and the binary buffer), a JSON token spliced
/// in, a range deleted or duplicated, or a piece of another seed spliced in.
fn fuzz_edit(bytes: &mut Vec<u8>, pieces: &[&[u8]], rng: &mut SplitMix64) {
    const WORDS: [u32; 8] = [0, 1, 3, 0xFF, 0xFFFF, 0x7FFF_FFFF, 0x8000_0000, u32::MAX];
    const TOKENS: [&str; 14] = [
        "0",
        "-1",
        "4294967295",
        "1e39",
        "99",
        "[]",
        "{}",
        "null",
        "\"x\"",
        ",",
        "3",
        "1.5",
        "\"../a.bin\"",
        "\"data:application/octet-stream;base64,AAAA\"",
    ];
    let mut pick = |n: usize| (rng.next_u64() % n.max(1) as u64) as usize;
    let len = bytes.len();
    match pick(6) {
        0 if len > 0 => {
            let at = pick(len);
            bytes[at] ^= 1 << pick(8);
        }
        1 if len >= 4 => {
            let at = pick(len / 4) * 4;
            bytes[at..at + 4].copy_from_slice(&WORDS[pick(WORDS.len())].to_le_bytes());
        }
        2 => {
            let at = pick(len + 1);
            let end = (at + pick(4)).min(len);
            bytes.splice(at..end, TOKENS[pick(TOKENS.len())].bytes());
        }
        3 if len > 0 => {
            let at = pick(len);
            let end = (at + 1 + pick(64)).min(len);
            bytes.drain(at..end);
        }
        4 if len > 0 => {
            let at = pick(len);
            let end = (at + 1 + pick(64)).min(len);
            let piece = bytes[at..end].to_vec();
            let to = pick(len + 1);
            bytes.splice(to..to, piece);
        }
        _ => {
            let other = pieces[pick(pieces.len())];
            if !other.is_empty() {
                let from = pick(other.len());
                let piece = &other[from..(from + 1 + pick(256)).min(other.len())];
                let at = pick(len + 1);
                let end = (at + pick(piece.len() + 1)).min(len);
                bytes.splice(at..end, piece.iter().copied());
            }
        }
    }
}

/// The mutation loop: from seed `seed`, inputs made by [`fuzz_input`] until `done` says stop; every input must be refused or loaded without a panic. A panicking input is
/// written to `target/fuzz-finds/` (copy it to `tests/fuzz-finds/` to keep it) and the loop
/// fails at the end listing them. Returns the number of inputs tried.
fn fuzz_loader(seed: u64, mut done: impl FnMut(u64) -> bool) -> u64 {
    let seeds = fuzz_seeds();
    let mut rng = SplitMix64(seed);
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("../fuzz-finds");
    let mut finds = Vec::new();
    let mut runs = 0;
    while !done(runs) {
        let bytes = fuzz_input(&seeds, &mut rng);
        if must_not_panic(&bytes, None).is_err() {
            std::fs::create_dir_all(&out).unwrap();
            let path = out.join(format!("find-{seed:x}-{runs}.bin"));
            std::fs::write(&path, &bytes).unwrap();
            finds.push(path.display().to_string());
        }
        runs += 1;
    }
    assert!(finds.is_empty(), "the loader panicked on: {finds:#?}");
    runs
}

#[test]
fn fuzz_loader_briefly() {
    fuzz_loader(0x5EED_F022, |runs| runs >= 3000);
}

/// The CI's fuzz run: the mutation loop for `PREFILTER_FUZZ_SECONDS` seconds (default 60),
/// seeded by `PREFILTER_FUZZ_SEED` (default a fixed one), on the stable toolchain (the
/// libFuzzer target in `tests/fuzz/` needs nightly's sanitizer flags).
#[test]
#[ignore = "time-boxed fuzz run for CI: PREFILTER_FUZZ_SECONDS=60 cargo test --release --test gltf -- --ignored fuzz_loader_for_a_while"]
fn fuzz_loader_for_a_while() {
    let env = |name: &str, default: u64| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let seconds = env("PREFILTER_FUZZ_SECONDS", 60);
    let seed = env("PREFILTER_FUZZ_SEED", 0xF022_C0DE);
    let start = std::time::Instant::now();
    let runs = fuzz_loader(seed, |_| start.elapsed().as_secs() >= seconds);
    println!("fuzzed the glTF loader: {runs} inputs in {seconds} s from seed {seed:#x}, no panic");
}
