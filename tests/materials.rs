//! glTF materials end to end: small files written by the tests themselves (no downloaded
//! models), loaded, projected and rendered, with the colours checked against what the
//! specification says the surface shows.
//!
//! - Emissive: `emissiveFactor` times `KHR_materials_emissive_strength`, added to the lit or
//!   unlit colour — the stylised-car case of an unlit material with a black
//!   `baseColorFactor` and its colour in `emissiveFactor`.

use glam::Vec3;
use prefilter::filter::Filter;
use prefilter::geometry::project;
use prefilter::raster::Method;
use prefilter::raster::records::RecordsOptions;
use prefilter::raster::reference::ReferenceOptions;
use prefilter::scene::gltf::{self, LoadOptions, Loaded};
use serde_json::{Value, json};

mod common;

use common::{Doc, TempDir};

const W: u32 = 32;
const H: u32 = 16;

/// A document with the orthographic camera of DESIGN §1 (world `(X, Y)` at pixel
/// `(X + W/2, H/2 − Y)`), the image size in its extras and a grey background.
fn pixel_doc() -> Doc {
    let mut d = Doc::new();
    d.pixel_camera(W, H);
    d.json["scenes"][0]["extras"] = json!({"background": [0.5, 0.5, 0.5]});
    d
}

/// A quad covering pixels `x0..x1` × `0..H` (world counter-clockwise, so front-facing), as
/// two triangles with a normal towards the camera, using `material`.
fn quad(d: &mut Doc, x0: f32, x1: f32, material: usize) {
    let (wx0, wx1) = (x0 - W as f32 / 2.0, x1 - W as f32 / 2.0);
    let (y0, y1) = (-(H as f32) / 2.0, H as f32 / 2.0);
    let p = d.vec3(&[
        [wx0, y0, 0.0],
        [wx1, y0, 0.0],
        [wx1, y1, 0.0],
        [wx0, y1, 0.0],
    ]);
    let n = d.vec3(&[[0.0, 0.0, 1.0]; 4]);
    let i = d.indices(&[0, 1, 2, 0, 2, 3], common::UNSIGNED_SHORT);
    d.mesh_node(
        json!([{"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": material}]),
        json!({}),
    );
}

fn write_and_load(dir: &TempDir, name: &str, doc: &Doc) -> Result<Loaded, gltf::GltfError> {
    let path = dir.join(name);
    std::fs::write(&path, doc.glb()).unwrap();
    gltf::load(&path, &LoadOptions::DEFAULT)
}

/// The car's materials: unlit, black base colour, colour in `emissiveFactor` (one with a
/// strength of 2), beside a lit material that also emits.
fn emissive_doc() -> (Doc, Vec<Value>) {
    let mut d = pixel_doc();
    let materials = vec![
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]},
               "emissiveFactor": [0.8, 0.1, 0.05],
               "extensions": {"KHR_materials_unlit": {}}}),
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]},
               "emissiveFactor": [0.05, 0.2, 0.4],
               "extensions": {"KHR_materials_unlit": {},
                              "KHR_materials_emissive_strength": {"emissiveStrength": 2.0}}}),
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0]},
               "emissiveFactor": [0.0, 0.3, 0.0]}),
    ];
    d.json["materials"] = json!(materials.clone());
    d.json["extensionsUsed"] = json!(["KHR_materials_unlit", "KHR_materials_emissive_strength"]);
    quad(&mut d, 0.0, 10.0, 0);
    quad(&mut d, 10.0, 20.0, 1);
    quad(&mut d, 20.0, 32.0, 2);
    (d, materials)
}

#[test]
fn unlit_black_materials_show_their_emissive_colour() {
    let dir = TempDir::new("materials", "emissive");
    let (doc, _) = emissive_doc();
    let loaded = write_and_load(&dir, "car.glb", &doc).unwrap();
    let scene = &loaded.scene;
    let m = &scene.materials;
    assert_eq!(m[0].emissive, Vec3::new(0.8, 0.1, 0.05));
    assert_eq!(m[1].emissive, Vec3::new(0.1, 0.4, 0.8));
    assert!(!m[0].lit && !m[1].lit && m[2].lit);
    // The lit grey quad faces the camera: its colour is the Lambert term plus the emission.
    let l = &scene.lighting;
    let lit = l.shade(Vec3::splat(0.5), Vec3::Z) + Vec3::new(0.0, 0.3, 0.0);
    let screen = project(scene, W, H);
    let records = Method::Records(RecordsOptions::default());
    let reference = Method::Reference(ReferenceOptions::DEFAULT);
    for method in [Method::Point, records, reference] {
        let image = method.render(&screen, Filter::Box).unwrap().image;
        for (x, want) in [
            (4, Vec3::new(0.8, 0.1, 0.05)),
            (15, Vec3::new(0.1, 0.4, 0.8)),
            (26, lit),
        ] {
            let got = image.get(x, 8);
            assert!(
                (got - want).abs().max_element() < 1e-6,
                "{}: pixel ({x}, 8) is {got}, not {want}",
                method.label()
            );
        }
    }
}

#[test]
fn emissive_strength_may_be_required_and_is_checked() {
    let dir = TempDir::new("materials", "strength");
    let (mut doc, _) = emissive_doc();
    doc.json["extensionsRequired"] = json!(["KHR_materials_emissive_strength"]);
    assert!(write_and_load(&dir, "required.glb", &doc).is_ok());
    for (pointer, value, says) in [
        (
            "/materials/1/extensions/KHR_materials_emissive_strength/emissiveStrength",
            json!(-1.0),
            "KHR_materials_emissive_strength is -1.0",
        ),
        (
            "/materials/0/emissiveFactor",
            json!([1.5, 0.0, 0.0]),
            "emissiveFactor[0] is 1.5",
        ),
    ] {
        let (mut bad, _) = emissive_doc();
        bad.set(pointer, value);
        let err = write_and_load(&dir, "bad.glb", &bad)
            .unwrap_err()
            .to_string();
        assert!(err.contains("bad.glb") && err.contains(says), "{err}");
    }
}
