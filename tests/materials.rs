//! glTF materials end to end: small files written by the tests themselves (no downloaded
//! models), loaded, projected and rendered, with the colours checked against what the
//! specification says the surface shows.
//!
//! - Emissive: `emissiveFactor` times `KHR_materials_emissive_strength`, added to the lit or
//!   unlit colour — the stylised-car case of an unlit material with a black
//!   `baseColorFactor` and its colour in `emissiveFactor`.
//! - Textures: base-colour and emissive PNG/JPEG images in a buffer view, a data URI or a
//!   file, decoded from sRGB; sampler wrap modes; `TEXCOORD_n` and `KHR_texture_transform`;
//!   broken fields refused by name; KTX2 a counted fallback unless required.
//! - Alpha: `alphaMode` and `alphaCutoff` with the factor's and `COLOR_0`'s alpha; `MASK` cut
//!   exactly at its contour (a real, filtered edge), `BLEND` carried as the polygons' opacity
//!   and drawn opaque, counted, by the methods that do not composite it.

use glam::{DVec2, Vec3};
use prefilter::filter::Filter;
use prefilter::geometry::{ScreenScene, project};
use prefilter::metrics::errors;
use prefilter::raster::Method;
use prefilter::raster::records::RecordsOptions;
use prefilter::raster::reference::ReferenceOptions;
use prefilter::scene::gltf::{self, LoadOptions, Loaded};
use prefilter::scene::patterns;
use prefilter::texture::TextureFilter;
use serde_json::{Value, json};

mod common;
mod support;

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

// ---------------------------------------------------------------------------------------
// Base-colour and emissive textures.
// ---------------------------------------------------------------------------------------

/// The sRGB decoding of an 8-bit value (IEC 61966-2-1), written out independently of the
/// library's transfer curve.
fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The logical texels of the test texture: 4 × 2 sRGB colours.
const TEXELS: [[u8; 3]; 8] = [
    [255, 0, 0],
    [0, 255, 0],
    [0, 0, 255],
    [255, 255, 0],
    [40, 90, 200],
    [128, 128, 128],
    [250, 120, 10],
    [10, 10, 10],
];

/// The test texture as an image: every logical texel a `block × block` square, so that the
/// bilinear reconstruction is flat around each square's centre.
fn texture_image(block: u32) -> image::RgbImage {
    image::RgbImage::from_fn(4 * block, 2 * block, |x, y| {
        image::Rgb(TEXELS[(y / block * 4 + x / block) as usize])
    })
}

fn encode(img: &image::RgbImage, format: image::ImageFormat) -> Vec<u8> {
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), format)
        .unwrap();
    bytes
}

/// A `VEC2` float accessor.
fn vec2(d: &mut Doc, data: &[[f32; 2]]) -> usize {
    let bytes: Vec<u8> = data
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let view = d.view(&bytes, None);
    d.accessor(Some(view), common::FLOAT, "VEC2", data.len())
}

/// A quad over the whole image with `TEXCOORD_0 = uv` at its corners (top-left, top-right,
/// bottom-right, bottom-left on the screen) and `extra` attributes.
fn textured_quad(d: &mut Doc, material: usize, uv: [[f32; 2]; 4], extra: Value) {
    let (x, y) = (W as f32 / 2.0, H as f32 / 2.0);
    let p = d.vec3(&[[-x, y, 0.0], [x, y, 0.0], [x, -y, 0.0], [-x, -y, 0.0]]);
    let t = vec2(d, &uv);
    let i = d.indices(&[0, 3, 2, 0, 2, 1], common::UNSIGNED_SHORT);
    let mut attributes = json!({"POSITION": p, "TEXCOORD_0": t});
    for (k, v) in extra.as_object().into_iter().flatten() {
        attributes[k] = v.clone();
    }
    d.mesh_node(
        json!([{"attributes": attributes, "indices": i, "material": material}]),
        json!({}),
    );
}

/// The full uv square, glTF's orientation: `(0, 0)` at the image's top-left.
const FULL: [[f32; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];

/// Where the image lives in a test file.
enum Source {
    BufferView,
    DataUri,
    File,
}

/// A document with an unlit material whose base colour is `factor` times texture 0 of
/// `image_bytes`, stored as `source` (the file is written into `dir`).
fn textured_doc(dir: &TempDir, image_bytes: &[u8], mime: &str, source: Source) -> Doc {
    let mut d = pixel_doc();
    let image = match source {
        Source::BufferView => {
            let v = d.view(image_bytes, None);
            json!({"bufferView": v, "mimeType": mime})
        }
        Source::DataUri => {
            use base64::Engine;
            let b64 = base64::engine::general_purpose::STANDARD.encode(image_bytes);
            json!({"uri": format!("data:{mime};base64,{b64}")})
        }
        Source::File => {
            std::fs::write(dir.join("texels.img"), image_bytes).unwrap();
            json!({"uri": "texels.img"})
        }
    };
    d.json["images"] = json!([image]);
    d.json["samplers"] = json!([{"wrapS": 33071, "wrapT": 33071}]);
    d.json["textures"] = json!([{"source": 0, "sampler": 0}]);
    d.json["materials"] = json!([{
        "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.5, 1.0, 1.0],
                                 "baseColorTexture": {"index": 0}},
        "extensions": {"KHR_materials_unlit": {}}}]);
    d.json["extensionsUsed"] = json!(["KHR_materials_unlit"]);
    textured_quad(&mut d, 0, FULL, json!({}));
    d
}

/// Renders `scene` with `method` and `texture`.
fn render_with(
    loaded: &Loaded,
    method: &Method,
    texture: TextureFilter,
) -> prefilter::imaging::LinearImage {
    let mut screen = project(&loaded.scene, W, H);
    screen.set_texture_filter(texture);
    method.render(&screen, Filter::Box).unwrap().image
}

/// The centre pixel of logical texel `(i, j)` (each is 8 × 8 pixels).
fn texel_pixel(i: u32, j: u32) -> (u32, u32) {
    (8 * i + 4, 8 * j + 4)
}

/// Checks that each logical texel's centre pixel shows `factor · decode(texel)` within `tol`.
fn assert_shows_texels(
    image: &prefilter::imaging::LinearImage,
    factor: Vec3,
    tol: f32,
    what: &str,
) {
    for (k, t) in TEXELS.iter().enumerate() {
        let (x, y) = texel_pixel(k as u32 % 4, k as u32 / 4);
        let want = factor * Vec3::from(t.map(srgb_to_linear));
        let got = image.get(x, y);
        assert!(
            (got - want).abs().max_element() < tol,
            "{what}: pixel ({x}, {y}) is {got}, not {want}"
        );
    }
}

#[test]
fn a_base_colour_texture_shows_its_srgb_decoded_texels_wherever_the_image_is_stored() {
    let dir = TempDir::new("materials", "texels");
    let png = encode(&texture_image(4), image::ImageFormat::Png);
    let factor = Vec3::new(1.0, 0.5, 1.0);
    for (name, source) in [
        ("view.glb", Source::BufferView),
        ("data.glb", Source::DataUri),
        ("file.glb", Source::File),
    ] {
        let doc = textured_doc(&dir, &png, "image/png", source);
        let loaded = write_and_load(&dir, name, &doc).unwrap();
        assert_eq!(loaded.stats.textures, 1);
        let records = Method::Records(RecordsOptions::default());
        for method in [Method::Point, records] {
            for texture in TextureFilter::ALL {
                let image = render_with(&loaded, &method, texture);
                let what = format!("{name} {} texture={texture}", method.label());
                assert_shows_texels(&image, factor, 1e-5, &what);
            }
        }
    }
}

#[test]
fn a_jpeg_texture_is_decoded_too() {
    let dir = TempDir::new("materials", "jpeg");
    // Flat squares of 8 × 8 texels, JPEG's own blocks, so its loss stays small.
    let jpeg = encode(&texture_image(8), image::ImageFormat::Jpeg);
    let doc = textured_doc(&dir, &jpeg, "image/jpeg", Source::BufferView);
    let loaded = write_and_load(&dir, "jpeg.glb", &doc).unwrap();
    let image = render_with(&loaded, &Method::Point, TextureFilter::Nearest);
    // JPEG's chroma subsampling and quantisation move a flat block's colour by a few levels.
    assert_shows_texels(&image, Vec3::new(1.0, 0.5, 1.0), 0.05, "jpeg");
}

#[test]
fn sampler_wrap_modes_extend_the_image_as_gltf_says() {
    let dir = TempDir::new("materials", "wrap");
    let png = encode(&texture_image(4), image::ImageFormat::Png);
    // u runs over [0, 2] across the quad: the right half shows what lies beyond the image.
    let uv = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]];
    // Each logical texel is 4 pixels wide now; pixel x = 16 + 4i + 2 lies in texel i of the
    // copy right of the image, which REPEAT shows as texel i, MIRRORED_REPEAT as 3 − i and
    // CLAMP_TO_EDGE as the border texel 3.
    for (mode, shown) in [
        (10497, [0, 1, 2, 3]),
        (33648, [3, 2, 1, 0]),
        (33071, [3, 3, 3, 3]),
    ] {
        let mut d = textured_doc(&dir, &png, "image/png", Source::BufferView);
        d.json["samplers"] = json!([{"wrapS": mode}]);
        d.json["meshes"] = json!([]);
        d.json["scenes"][0]["nodes"] = json!([0]);
        d.json["nodes"] = json!([d.json["nodes"][0].clone()]);
        textured_quad(&mut d, 0, uv, json!({}));
        let loaded = write_and_load(&dir, "wrap.glb", &d).unwrap();
        let image = render_with(&loaded, &Method::Point, TextureFilter::Nearest);
        for (i, &t) in shown.iter().enumerate() {
            let x = 16 + 4 * i as u32 + 2;
            let want = Vec3::new(1.0, 0.5, 1.0) * Vec3::from(TEXELS[t].map(srgb_to_linear));
            let got = image.get(x, 4);
            assert!(
                (got - want).abs().max_element() < 1e-5,
                "wrap {mode}: pixel ({x}, 4) is {got}, not texel {t} ({want})"
            );
        }
    }
}

#[test]
fn texture_transform_and_texcoord_sets_choose_the_coordinates() {
    let dir = TempDir::new("materials", "transform");
    let png = encode(&texture_image(4), image::ImageFormat::Png);
    // TEXCOORD_0 is nonsense (all zero); TEXCOORD_1 is the full square, and the transform
    // shifts it by half the image along u and picks set 1.
    let mut d = textured_doc(&dir, &png, "image/png", Source::BufferView);
    d.json["meshes"] = json!([]);
    d.json["scenes"][0]["nodes"] = json!([0]);
    d.json["nodes"] = json!([d.json["nodes"][0].clone()]);
    let set1 = vec2(&mut d, &FULL);
    textured_quad(&mut d, 0, [[0.0; 2]; 4], json!({"TEXCOORD_1": set1}));
    d.set(
        "/materials/0/pbrMetallicRoughness/baseColorTexture",
        json!({"index": 0, "extensions": {"KHR_texture_transform": {
            "offset": [0.5, 0.0], "texCoord": 1}}}),
    );
    d.json["extensionsUsed"] = json!(["KHR_materials_unlit", "KHR_texture_transform"]);
    d.json["samplers"] = json!([{}]);
    let loaded = write_and_load(&dir, "transform.glb", &d).unwrap();
    let image = render_with(&loaded, &Method::Point, TextureFilter::Nearest);
    for i in 0..4 {
        let (x, y) = texel_pixel(i, 1);
        let t = 4 + (i as usize + 2) % 4;
        let want = Vec3::new(1.0, 0.5, 1.0) * Vec3::from(TEXELS[t].map(srgb_to_linear));
        let got = image.get(x, y);
        assert!(
            (got - want).abs().max_element() < 1e-5,
            "({x}, {y}): {got} vs texel {t}"
        );
    }
}

#[test]
fn an_emissive_texture_multiplies_the_emissive_factor() {
    let dir = TempDir::new("materials", "emissive-texture");
    let png = encode(&texture_image(4), image::ImageFormat::Png);
    let mut d = textured_doc(&dir, &png, "image/png", Source::BufferView);
    d.json["materials"] = json!([{
        "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]},
        "emissiveFactor": [0.5, 1.0, 1.0],
        "emissiveTexture": {"index": 0},
        "extensions": {"KHR_materials_unlit": {},
                       "KHR_materials_emissive_strength": {"emissiveStrength": 2.0}}}]);
    let loaded = write_and_load(&dir, "glow.glb", &d).unwrap();
    for texture in TextureFilter::ALL {
        let image = render_with(
            &loaded,
            &Method::Records(RecordsOptions::default()),
            texture,
        );
        assert_shows_texels(&image, Vec3::new(1.0, 2.0, 2.0), 1e-5, "emissive texture");
    }
}

/// Loads `doc` and returns the error's text, which must name the file.
fn load_error(dir: &TempDir, doc: &Doc) -> String {
    let err = write_and_load(dir, "broken.glb", doc)
        .expect_err("the broken file must be refused")
        .to_string();
    assert!(err.contains("broken.glb"), "{err}");
    err
}

#[test]
fn broken_texture_fields_are_refused_by_name() {
    let dir = TempDir::new("materials", "broken");
    let png = encode(&texture_image(1), image::ImageFormat::Png);
    let base = || textured_doc(&dir, &png, "image/png", Source::BufferView);

    // A missing external image.
    let mut d = base();
    d.json["images"] = json!([{"uri": "nowhere.png"}]);
    let err = load_error(&dir, &d);
    assert!(
        err.contains("image 0") && err.contains("nowhere.png"),
        "{err}"
    );

    // A PNG that does not decode.
    let mut d = base();
    let v = d.view(b"\x89PNG\r\n\x1a\n but not really", None);
    d.json["images"] = json!([{"bufferView": v, "mimeType": "image/png"}]);
    let err = load_error(&dir, &d);
    assert!(err.contains("image 0"), "{err}");

    // A texture index out of range.
    let mut d = base();
    d.set(
        "/materials/0/pbrMetallicRoughness/baseColorTexture/index",
        json!(5),
    );
    let err = load_error(&dir, &d);
    assert!(err.contains("baseColorTexture"), "{err}");

    // A texture coordinate set the primitive lacks.
    let mut d = base();
    d.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(1);
    let err = load_error(&dir, &d);
    assert!(err.contains("TEXCOORD_1"), "{err}");

    // A texture coordinate accessor of the wrong type (VEC3).
    let mut d = base();
    let bad = d.vec3(&[[0.0; 3]; 4]);
    d.set("/meshes/0/primitives/0/attributes/TEXCOORD_0", json!(bad));
    let err = load_error(&dir, &d);
    assert!(err.contains("TEXCOORD"), "{err}");

    // Non-finite texture coordinates.
    let mut d = base();
    let nan = vec2(&mut d, &[[f32::NAN, 0.0], [0.0; 2], [0.0; 2], [0.0; 2]]);
    d.set("/meshes/0/primitives/0/attributes/TEXCOORD_0", json!(nan));
    let err = load_error(&dir, &d);
    assert!(err.contains("TEXCOORD"), "{err}");
}

/// The first bytes of a KTX2 file.
const KTX2: &[u8] = b"\xabKTX 20\xbb\r\n\x1a\n and then the rest of a KTX2 file";

#[test]
fn an_unsupported_image_format_is_a_counted_fallback_when_optional_and_an_error_when_required() {
    let dir = TempDir::new("materials", "ktx2");
    let mut d = textured_doc(&dir, KTX2, "image/ktx2", Source::BufferView);
    d.json["extensionsUsed"] = json!(["KHR_materials_unlit", "KHR_texture_basisu"]);
    let loaded = write_and_load(&dir, "optional.glb", &d).unwrap();
    assert_eq!(loaded.stats.textures, 0);
    assert_eq!(loaded.stats.textures_unsupported, 1);
    // The material shows its factor alone.
    let image = render_with(&loaded, &Method::Point, TextureFilter::Sat);
    assert!(
        (image.get(5, 5) - Vec3::new(1.0, 0.5, 1.0))
            .abs()
            .max_element()
            < 1e-6
    );

    d.json["extensionsRequired"] = json!(["KHR_texture_basisu"]);
    let err = load_error(&dir, &d);
    assert!(err.contains("KHR_texture_basisu"), "{err}");
}

// ---------------------------------------------------------------------------------------
// Texture minification: the checkerboard receding to the horizon.
// ---------------------------------------------------------------------------------------

#[test]
fn summed_area_tables_keep_a_receding_checkerboard_five_times_nearer_the_reference_than_bilinear() {
    let pattern = patterns::find("checker-horizon").unwrap();
    let (w, h) = (128, 64);
    let screen = project(&(pattern.build)(w, h, 0.0), w, h);
    assert!(screen.is_textured());
    let reference = Method::Reference(ReferenceOptions::DEFAULT.with_samples_per_pixel(4096))
        .render(&screen, Filter::Box)
        .unwrap();
    let se = reference.stats.standard_error.unwrap();
    let rmse = |method: &Method, texture| {
        let mut s = screen.clone();
        s.set_texture_filter(texture);
        let image = method.render(&s, Filter::Box).unwrap().image;
        errors(&image, &reference.image).unwrap().rmse
    };
    // Records filters the horizon edge too, so what is left is the texture's error; point
    // sampling adds its jagged horizon to every lookup.
    for method in [Method::Records(RecordsOptions::default()), Method::Point] {
        let [sat, mip, bilinear, nearest] = TextureFilter::ALL.map(|t| rmse(&method, t));
        println!(
            "{}: RMSE sat {sat:.3e}, mip {mip:.3e}, bilinear {bilinear:.3e}, nearest \
             {nearest:.3e} (reference standard error {se:.1e})",
            method.label()
        );
        assert!(
            sat < mip && mip < bilinear,
            "{}: sat {sat} mip {mip} bilinear {bilinear}",
            method.label()
        );
        if matches!(method, Method::Records(_)) {
            assert!(5.0 * sat <= bilinear, "sat {sat} vs bilinear {bilinear}");
            // The reference is precise enough to tell them apart.
            assert!(se < 0.2 * sat, "standard error {se} vs sat {sat}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Alpha modes.
// ---------------------------------------------------------------------------------------

/// A quad covering pixels `x0..x1` × `0..H` like [`quad`], with `COLOR_0` white and the
/// given alpha at its corners (left-bottom, right-bottom, right-top, left-top in world terms).
fn alpha_quad(d: &mut Doc, x0: f32, x1: f32, material: usize, alpha: [f32; 4]) {
    let (wx0, wx1) = (x0 - W as f32 / 2.0, x1 - W as f32 / 2.0);
    let (y0, y1) = (-(H as f32) / 2.0, H as f32 / 2.0);
    let p = d.vec3(&[
        [wx0, y0, 0.0],
        [wx1, y0, 0.0],
        [wx1, y1, 0.0],
        [wx0, y1, 0.0],
    ]);
    let bytes: Vec<u8> = alpha
        .iter()
        .flat_map(|&a| [1.0, 1.0, 1.0, a])
        .flat_map(f32::to_le_bytes)
        .collect();
    let view = d.view(&bytes, None);
    let c = d.accessor(Some(view), common::FLOAT, "VEC4", 4);
    let i = d.indices(&[0, 1, 2, 0, 2, 3], common::UNSIGNED_SHORT);
    d.mesh_node(
        json!([{"attributes": {"POSITION": p, "COLOR_0": c}, "indices": i,
                "material": material}]),
        json!({}),
    );
}

fn unlit(color: [f32; 4], extra: Value) -> Value {
    let mut m = json!({"pbrMetallicRoughness": {"baseColorFactor": color},
                       "extensions": {"KHR_materials_unlit": {}}});
    for (k, v) in extra.as_object().into_iter().flatten() {
        m[k] = v.clone();
    }
    m
}

/// Four quads: opaque with a factor alpha of 0.3 (ignored), masked below its cutoff
/// (dropped), masked at its cutoff (kept), blended at 0.25.
fn alpha_modes_doc() -> Doc {
    let mut d = pixel_doc();
    d.json["materials"] = json!([
        unlit([1.0, 0.0, 0.0, 0.3], json!({})),
        unlit(
            [0.0, 1.0, 0.0, 0.3],
            json!({"alphaMode": "MASK", "alphaCutoff": 0.4})
        ),
        unlit([0.0, 0.0, 1.0, 0.5], json!({"alphaMode": "MASK"})),
        unlit([1.0, 1.0, 1.0, 0.25], json!({"alphaMode": "BLEND"})),
    ]);
    d.json["extensionsUsed"] = json!(["KHR_materials_unlit"]);
    for k in 0..4 {
        quad(&mut d, 8.0 * k as f32, 8.0 * (k + 1) as f32, k);
    }
    d
}

#[test]
fn alpha_modes_keep_drop_or_blend_whole_surfaces_of_constant_alpha() {
    use prefilter::scene::{Alpha, AlphaMode};
    let dir = TempDir::new("materials", "alpha-modes");
    let loaded = write_and_load(&dir, "modes.glb", &alpha_modes_doc()).unwrap();
    let m = &loaded.scene.materials;
    let alpha = |factor, mode| Alpha { factor, mode };
    assert_eq!(m[0].alpha, alpha(0.3, AlphaMode::Opaque));
    assert_eq!(m[1].alpha, alpha(0.3, AlphaMode::Mask { cutoff: 0.4 }));
    assert_eq!(m[2].alpha, alpha(0.5, AlphaMode::Mask { cutoff: 0.5 }));
    assert_eq!(m[3].alpha, alpha(0.25, AlphaMode::Blend));
    assert_eq!(loaded.stats.alpha_mask.polygons_dropped, 2);
    assert_eq!(loaded.stats.alpha_mask.polygons_cut, 0);
    let screen = project(&loaded.scene, W, H);
    let alphas: Vec<f32> = screen.polygons.iter().map(|p| p.alpha).collect();
    assert_eq!(alphas, [1.0, 1.0, 1.0, 1.0, 0.25, 0.25]);
    let rendered = Method::Point.render(&screen, Filter::Box).unwrap();
    for (x, want) in [
        (4, Vec3::X),
        (12, Vec3::splat(0.5)),
        (20, Vec3::Z),
        (28, Vec3::ONE),
    ] {
        assert_eq!(rendered.image.get(x, 8), want, "pixel ({x}, 8)");
    }
    // Drawn opaque, and said so.
    assert_eq!(rendered.stats.transparent_as_opaque, 2);
    assert!(
        rendered
            .stats
            .notes
            .iter()
            .any(|n| n.contains("2 transparent polygons drawn opaque")),
        "{:?}",
        rendered.stats.notes
    );
}

/// A white quad over the whole image whose `COLOR_0` alpha runs from 0 at the left to 1 at
/// the right, masked at `cutoff`: the surface is the part right of `x = 32·cutoff`, and the
/// cut is an edge of the two triangles (sharing the cut vertex on their diagonal).
#[test]
fn a_mask_of_vertex_alpha_is_cut_at_its_contour_and_filtered_like_a_polygon_edge() {
    let dir = TempDir::new("materials", "alpha-contour");
    let mut d = pixel_doc();
    // The contour at x = 16.25 px.
    let cutoff = 16.25 / 32.0;
    d.json["materials"] = json!([unlit(
        [1.0, 1.0, 1.0, 1.0],
        json!({"alphaMode": "MASK", "alphaCutoff": cutoff})
    )]);
    d.json["extensionsUsed"] = json!(["KHR_materials_unlit"]);
    alpha_quad(&mut d, 0.0, 32.0, 0, [0.0, 1.0, 1.0, 0.0]);
    let loaded = write_and_load(&dir, "contour.glb", &d).unwrap();
    assert_eq!(loaded.stats.alpha_mask.polygons_cut, 2);
    let screen = project(&loaded.scene, W, H);
    let reference = Method::Reference(ReferenceOptions::DEFAULT);
    let records = Method::Records(RecordsOptions::default());
    let box_ref = reference.render(&screen, Filter::Box).unwrap().image;
    // Background 0.5 left of the cut, white right of it, ¾ covered at pixel 16.
    for (x, want) in [(15, 0.5), (16, 0.75 + 0.25 * 0.5), (17, 1.0), (30, 1.0)] {
        for y in [0, 7, 15] {
            let got = box_ref.get(x, y);
            assert!(
                (got - Vec3::splat(want)).abs().max_element() < 1e-6,
                "reference pixel ({x}, {y}) is {got}, not {want}"
            );
        }
    }
    // The cut edge has no neighbour, so records tags and filters it: it matches the
    // reference to f32 rounding for every filter; point sampling shows the jag.
    for filter in [Filter::Box, Filter::Tent2, Filter::Mitchell] {
        let truth = reference.render(&screen, filter).unwrap().image;
        let got = records.render(&screen, filter).unwrap().image;
        let e = errors(&got, &truth).unwrap();
        println!(
            "MASK contour, records vs reference, {filter}: RMSE {:.2e}, max {:.2e}",
            e.rmse, e.max_abs
        );
        assert!(e.max_abs < 1e-6, "{filter}: {e:?}");
    }
    let point = Method::Point.render(&screen, Filter::Box).unwrap().image;
    assert!(errors(&point, &box_ref).unwrap().max_abs > 0.1);
}

#[test]
fn broken_alpha_fields_are_refused_by_name() {
    let dir = TempDir::new("materials", "alpha-broken");
    for (pointer, value, says) in [
        (
            "/materials/1/alphaCutoff",
            json!(-0.5),
            "alphaCutoff is -0.5",
        ),
        ("/materials/1/alphaMode", json!("SEMI"), "alphaMode"),
        (
            "/materials/3/pbrMetallicRoughness/baseColorFactor",
            json!([1.0, 1.0, 1.0, 1.2]),
            "baseColorFactor[3] is 1.2",
        ),
    ] {
        let mut d = alpha_modes_doc();
        d.set(pointer, value);
        let err = load_error(&dir, &d);
        assert!(err.contains(says), "{pointer}: {err}");
    }
    // A vertex alpha outside [0, 1] on a material that uses it.
    let mut d = pixel_doc();
    d.json["materials"] = json!([unlit([1.0; 4], json!({"alphaMode": "BLEND"}))]);
    alpha_quad(&mut d, 0.0, 32.0, 0, [0.0, 1.5, 1.0, 0.0]);
    let err = load_error(&dir, &d);
    assert!(err.contains("COLOR_0 alpha of vertex 1 is 1.5"), "{err}");
}

// ---------------------------------------------------------------------------------------
// Transparency: depth-priority blending and weighted blended OIT against exact layering.
// ---------------------------------------------------------------------------------------

/// A flat transparent polygon of opacity `alpha` in screen space.
fn pane(scene: &mut ScreenScene, points: &[(f64, f64)], z: f64, color: Vec3, alpha: f32) {
    let pts: Vec<DVec2> = points.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let id = scene.push_flat(&pts, z, color).unwrap();
    scene.polygons[id as usize].alpha = alpha;
}

/// A small red pane at depth 0.3 well inside a large blue one at 0.6 (layered everywhere),
/// over a grey background: no pixel's footprint meets edges of both, so back-to-front
/// blending of filtered coverage is exact.
fn layered_pair() -> ScreenScene {
    let mut scene = ScreenScene::new(24, 20, Vec3::splat(0.5));
    let red = Vec3::new(0.9, 0.1, 0.1);
    let blue = Vec3::new(0.1, 0.2, 0.9);
    pane(
        &mut scene,
        &[(8.4, 6.2), (15.7, 7.1), (15.1, 13.6), (9.2, 12.9)],
        0.3,
        red,
        0.4,
    );
    pane(
        &mut scene,
        &[(2.3, 1.7), (21.6, 2.9), (20.8, 18.4), (3.1, 17.6)],
        0.6,
        blue,
        0.6,
    );
    scene
}

#[test]
fn priority_and_the_reference_composite_layered_panes_exactly_and_wboit_averages_them() {
    let scene = layered_pair();
    let red = Vec3::new(0.9, 0.1, 0.1);
    let blue = Vec3::new(0.1, 0.2, 0.9);
    let bg = Vec3::splat(0.5);
    let reference = ReferenceOptions::DEFAULT;
    for filter in [Filter::Box, Filter::Tent2] {
        let exact = reference.exact(&scene, filter).expect("layered everywhere");
        let truth = &exact.rendered.image;
        // Inside both panes: red over blue over the background.
        let both = 0.4 * red + 0.6 * (0.6 * blue + 0.4 * bg);
        assert!(
            (truth.get(12, 10) - both).abs().max_element() < 1e-6,
            "{filter}"
        );
        let only_blue = 0.6 * blue + 0.4 * bg;
        assert!(
            (truth.get(4, 4) - only_blue).abs().max_element() < 1e-6,
            "{filter}"
        );
        let priority = Method::Priority(Default::default());
        let got = priority.render(&scene, filter).unwrap();
        let e = errors(&got.image, truth).unwrap();
        println!(
            "layered pair, priority vs reference, {filter}: RMSE {:.2e}, max {:.2e}",
            e.rmse, e.max_abs
        );
        assert!(e.max_abs < 1e-6, "priority {filter}: {e:?}");
        assert_eq!(got.stats.transparent_as_opaque, 0);
        // One layer is exact in weighted blending too; two are a weighted average.
        let wboit = Method::Wboit(Default::default())
            .render(&scene, filter)
            .unwrap();
        assert!((wboit.image.get(4, 4) - only_blue).abs().max_element() < 1e-6);
        let e = errors(&wboit.image, truth).unwrap();
        println!(
            "layered pair, wboit vs reference, {filter}: RMSE {:.2e}, max {:.2e}",
            e.rmse, e.max_abs
        );
        assert!(e.max_abs > 1e-2, "wboit {filter}: {e:?}");
    }
}

/// The glass-stack scene, every method against the reference, and order independence.
#[test]
fn glass_stack_measures_priority_and_weighted_blending_against_exact_layering() {
    let (w, h) = (64, 64);
    let scene = support::screen("glass-stack", w, h);
    assert!(scene.transparent_polygons() >= 6);
    let filter = Filter::Box;
    let reference = support::run(support::REFERENCE, &scene, filter);
    let se = reference.stats.standard_error.unwrap_or(0.0);
    let mut rmse = std::collections::BTreeMap::new();
    for spec in ["point", "records", "priority", "wboit"] {
        let got = support::run(spec, &scene, filter);
        let e = errors(&got.image, &reference.image).unwrap().rmse;
        println!(
            "glass-stack 64x64 box, {spec} vs reference: RMSE {e:.3e} (transparent drawn opaque: {}; reference standard error {se:.1e})",
            got.stats.transparent_as_opaque
        );
        rmse.insert(spec, e);
    }
    // Blending at all beats drawing the panes opaque, and the reference can tell.
    assert!(rmse["priority"] < 0.5 * rmse["records"], "{rmse:?}");
    assert!(rmse["wboit"] < 0.5 * rmse["records"], "{rmse:?}");
    assert!(
        se < 0.1 * rmse["priority"].min(rmse["wboit"]),
        "{se} {rmse:?}"
    );
    // Priority and wboit are bit-identical under reversal and a shuffle; so is the
    // reference under reversal.
    let n = scene.polygons.len();
    let reversed: Vec<usize> = (0..n).rev().collect();
    let mut shuffled: Vec<usize> = (0..n).collect();
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    for k in (1..n).rev() {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        shuffled.swap(k, (rng % (k as u64 + 1)) as usize);
    }
    for spec in ["priority", "wboit"] {
        let base = support::render(spec, &scene, filter);
        for order in [&reversed, &shuffled] {
            let other = support::render(spec, &support::permuted(&scene, order), filter);
            assert_eq!(base.pixels, other.pixels, "{spec}");
        }
    }
    let again = support::render(
        support::REFERENCE,
        &support::permuted(&scene, &reversed),
        filter,
    );
    assert_eq!(reference.image.pixels, again.pixels);
}
