//! Load a glTF file and render it with the library API: `scene::gltf::load` → `geometry::project`
//! → the coverage-record method (`records`, DESIGN §7: a z-buffer at untagged pixels, filtered
//! coverage records where Crow's selective filtering tags an edge) → an sRGB PNG.
//!
//! ```text
//! cargo run --release --example render_gltf -- model.glb [out.png] [filter]
//! cargo run --release --example render_gltf            # writes and renders a demo .glb
//! ```
//!
//! Without an argument it first writes a small demo file, `prefilter-demo.glb`, into the working
//! folder (and renders it to `prefilter-demo.png` beside it): a
//! smooth UV sphere (shared vertices and normals, so only its silhouette is tagged) in front of
//! a flat orange square, a perspective camera whose `extras` give the image size, one
//! `KHR_lights_punctual` directional light and a background in the scene's `extras`.

use std::error::Error;
use std::f64::consts::{PI, TAU};
use std::path::PathBuf;

use prefilter::filter::Filter;
use prefilter::geometry::project;
use prefilter::imaging::write_image;
use prefilter::raster::Method;
use prefilter::scene::gltf::{self, LoadOptions};

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let input = match args.next() {
        Some(path) => PathBuf::from(path),
        None => {
            let path = PathBuf::from("prefilter-demo.glb");
            std::fs::write(&path, demo_glb())?;
            println!("wrote demo scene {}", path.display());
            path
        }
    };
    let output = args
        .next()
        .map_or_else(|| input.with_extension("png"), PathBuf::from);
    let filter: Filter = args.next().as_deref().unwrap_or("box").parse()?;

    let loaded = gltf::load(&input, &LoadOptions::DEFAULT)?;
    let scene = &loaded.scene;
    let s = loaded.stats;
    println!(
        "loaded {}: {} meshes, {} triangles, {} vertices ({} welded), {} degenerate skipped, \
         {} cameras",
        input.display(),
        s.meshes,
        s.triangles,
        s.vertices,
        s.vertices_welded,
        s.degenerate_triangles,
        s.cameras
    );
    prefilter::raster::check_image_size(scene.width, scene.height)?;
    let screen = project(scene, scene.width, scene.height);
    println!(
        "projected to {}x{}: {} polygons ({} culled, {} clipped at the near plane)",
        scene.width,
        scene.height,
        screen.polygons.len(),
        screen.stats.culled,
        screen.stats.near_clipped
    );
    let method: Method = "records".parse()?;
    let rendered = method.render(&screen, filter)?;
    let st = &rendered.stats;
    let phases: Vec<String> = st
        .phases
        .iter()
        .map(|p| format!("{} {:.2} ms", p.name, p.time.as_secs_f64() * 1e3))
        .collect();
    println!(
        "rendered with {} ({filter}): {} tagged pixels, {} fragments, {:.1} bytes/pixel; {}",
        st.method,
        st.tagged_pixels,
        st.fragments,
        st.bytes_per_pixel,
        phases.join(", ")
    );
    write_image(&rendered.image, &output)?;
    println!("wrote {}", output.display());
    Ok(())
}

/// The demo scene as GLB bytes (see the module doc).
fn demo_glb() -> Vec<u8> {
    let (rings, segs) = (24usize, 48usize);
    let mut positions: Vec<[f32; 3]> = vec![[0.0, 1.0, 0.0]];
    for r in 1..rings {
        let theta = PI * r as f64 / rings as f64;
        for s in 0..segs {
            let phi = TAU * s as f64 / segs as f64;
            positions.push([
                (theta.sin() * phi.cos()) as f32,
                theta.cos() as f32,
                (-theta.sin() * phi.sin()) as f32,
            ]);
        }
    }
    positions.push([0.0, -1.0, 0.0]);
    let ring = |r: usize, s: usize| (1 + (r - 1) * segs + s % segs) as u32;
    let south = positions.len() as u32 - 1;
    let mut indices = Vec::new();
    for s in 0..segs {
        indices.extend([0, ring(1, s), ring(1, s + 1)]);
        indices.extend([south, ring(rings - 1, s + 1), ring(rings - 1, s)]);
    }
    for r in 1..rings - 1 {
        for s in 0..segs {
            let (a, b, c, d) = (
                ring(r, s),
                ring(r + 1, s),
                ring(r + 1, s + 1),
                ring(r, s + 1),
            );
            indices.extend([a, b, c, a, c, d]);
        }
    }
    // Square behind the sphere, facing +Z.
    let square: [[f32; 3]; 4] = [
        [-1.6, -1.6, -1.5],
        [1.6, -1.6, -1.5],
        [1.6, 1.6, -1.5],
        [-1.6, 1.6, -1.5],
    ];

    let mut bin = Vec::new();
    let mut views = Vec::new();
    let mut push_view = |bin: &mut Vec<u8>, bytes: Vec<u8>| {
        views.push(
            serde_json::json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()}),
        );
        bin.extend(bytes);
        views.len() - 1
    };
    let f32s =
        |v: &[[f32; 3]]| -> Vec<u8> { v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect() };
    let pv = push_view(&mut bin, f32s(&positions));
    let nv = push_view(&mut bin, f32s(&positions)); // unit sphere: normal = position
    let iv = push_view(
        &mut bin,
        indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
    );
    let sv = push_view(&mut bin, f32s(&square));
    let json = serde_json::json!({
        "asset": {"version": "2.0", "generator": "prefilter examples/render_gltf.rs"},
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_unlit"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "directional", "color": [1.0, 0.95, 0.9], "intensity": 0.9}]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2, 3], "extras": {"background": [0.02, 0.03, 0.06]}}],
        "nodes": [
            {"mesh": 0, "name": "sphere"},
            {"mesh": 1, "name": "square"},
            {"camera": 0, "translation": [0.0, 0.0, 4.2]},
            // Rotated so that its +Z (towards the light) points up and to the left.
            {"extensions": {"KHR_lights_punctual": {"light": 0}},
             "rotation": [-0.3, -0.25, 0.0, 0.92]},
        ],
        "cameras": [{"type": "perspective",
            "perspective": {"yfov": 0.8, "znear": 0.5, "zfar": 20.0},
            "extras": {"width": 320, "height": 240}}],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2,
                             "material": 0}]},
            {"primitives": [{"attributes": {"POSITION": 3}, "mode": 6, "material": 1}]},
        ],
        "materials": [
            {"pbrMetallicRoughness": {"baseColorFactor": [0.3, 0.55, 0.9, 1.0]}},
            {"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.45, 0.1, 1.0]},
             "extensions": {"KHR_materials_unlit": {}}},
        ],
        "accessors": [
            {"bufferView": pv, "componentType": 5126, "type": "VEC3", "count": positions.len(),
             "min": [-1.0, -1.0, -1.0], "max": [1.0, 1.0, 1.0]},
            {"bufferView": nv, "componentType": 5126, "type": "VEC3", "count": positions.len()},
            {"bufferView": iv, "componentType": 5125, "type": "SCALAR", "count": indices.len()},
            {"bufferView": sv, "componentType": 5126, "type": "VEC3", "count": 4,
             "min": [-1.6, -1.6, -1.5], "max": [1.6, 1.6, -1.5]},
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    glb(&serde_json::to_vec(&json).expect("JSON"), &bin)
}

/// A GLB container: 12-byte header, the JSON chunk (space-padded), the BIN chunk (zero-padded).
fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |bytes: &[u8], fill: u8| {
        let mut v = bytes.to_vec();
        v.resize(bytes.len().next_multiple_of(4), fill);
        v
    };
    let (json, bin) = (pad(json, b' '), pad(bin, 0));
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    for (kind, chunk) in [(b"JSON", &json), (b"BIN\0", &bin)] {
        out.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
        out.extend_from_slice(kind);
        out.extend_from_slice(chunk);
    }
    out
}
