//! Shared helpers of the integration tests: [`TempDir`], the one place tests put their files
//! (used by every test file that writes any), and, for the glTF test files (`tests/gltf.rs`,
//! `tests/gltf_render.rs`, `tests/cli.rs`), a glTF document builder ([`Doc`]: JSON through
//! serde_json plus one binary buffer, written as a data-URI `.gltf`, a `.glb` or a `.gltf`
//! with an external `.bin`) and the GLB container writer. Each test crate uses a different
//! subset, hence the `dead_code` allowance.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// A directory for one test's files, removed with everything in it when the guard is dropped.
///
/// The directory is `CARGO_TARGET_TMPDIR/<prefix>-<pid>-<test>`: Cargo's scratch directory
/// for integration tests (`target/tmp`), so the system temp dir is never touched; the process
/// id keeps concurrent `cargo test` runs apart and `<prefix>-…-<test>` (the test file and a
/// name unique within it) keeps the tests of one run apart — two tests running in parallel
/// must not share a name, or the first to finish removes the other's files. A directory of
/// that name left by an earlier process with the same id is emptied first, so every test
/// starts from an empty directory.
///
/// Policy: the directory is removed on drop only when the test passed (the thread is not
/// panicking). When the test fails, it is kept for inspection and its path is printed to
/// stderr, which the test harness shows with the failure. Hold the guard in the test for as
/// long as its files are used: a guard dropped at the end of a statement
/// (`TempDir::new(..).join(..)`) removes the directory at once.
#[must_use = "the directory is removed when the guard is dropped"]
pub struct TempDir {
    path: PathBuf,
}

impl TempDir {
    /// Creates the (empty) directory `<prefix>-<pid>-<test>` under `CARGO_TARGET_TMPDIR`.
    pub fn new(prefix: &str, test: &str) -> Self {
        let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("{prefix}-{}-{test}", std::process::id()));
        match std::fs::remove_dir_all(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => panic!("cannot empty {}: {e}", path.display()),
        }
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
        Self { path }
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A path inside the directory.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.path.join(name)
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("test failed: keeping {}", self.path.display());
            return;
        }
        match std::fs::remove_dir_all(&self.path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => panic!("cannot remove {}: {e}", self.path.display()),
        }
    }
}

use base64::Engine;
use serde_json::{Value, json};

pub const FLOAT: u32 = 5126;
pub const UNSIGNED_BYTE: u32 = 5121;
pub const UNSIGNED_SHORT: u32 = 5123;
pub const UNSIGNED_INT: u32 = 5125;

/// A glTF document under construction: JSON plus one binary buffer.
#[derive(Clone)]
pub struct Doc {
    pub json: Value,
    pub bin: Vec<u8>,
}

impl Default for Doc {
    fn default() -> Self {
        Self::new()
    }
}

impl Doc {
    pub fn new() -> Self {
        Self {
            json: json!({
                "asset": {"version": "2.0"},
                "scene": 0,
                "scenes": [{"nodes": []}],
                "nodes": [],
                "meshes": [],
                "accessors": [],
                "bufferViews": [],
            }),
            bin: Vec::new(),
        }
    }

    pub fn push(&mut self, key: &str, value: Value) -> usize {
        let obj = self.json.as_object_mut().unwrap();
        let arr = obj.entry(key).or_insert_with(|| json!([]));
        let arr = arr.as_array_mut().unwrap();
        arr.push(value);
        arr.len() - 1
    }

    /// Appends `bytes` (4-aligned) as a buffer view.
    pub fn view(&mut self, bytes: &[u8], stride: Option<usize>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut v = json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        if let Some(s) = stride {
            v["byteStride"] = json!(s);
        }
        self.bin.extend_from_slice(bytes);
        self.push("bufferViews", v)
    }

    pub fn accessor(
        &mut self,
        view: Option<usize>,
        component: u32,
        ty: &str,
        count: usize,
    ) -> usize {
        let mut a = json!({"componentType": component, "type": ty, "count": count});
        if let Some(v) = view {
            a["bufferView"] = json!(v);
        }
        self.push("accessors", a)
    }

    pub fn set(&mut self, pointer: &str, value: Value) {
        *self.json.pointer_mut(pointer).unwrap() = value;
    }

    /// A `VEC3` float accessor with the min/max glTF requires for positions.
    pub fn vec3(&mut self, data: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let view = self.view(&bytes, None);
        let a = self.accessor(Some(view), FLOAT, "VEC3", data.len());
        let (lo, hi) = min_max(data);
        self.json["accessors"][a]["min"] = json!(lo);
        self.json["accessors"][a]["max"] = json!(hi);
        a
    }

    pub fn indices(&mut self, idx: &[u32], component: u32) -> usize {
        let bytes: Vec<u8> = match component {
            UNSIGNED_BYTE => idx.iter().map(|&i| i as u8).collect(),
            UNSIGNED_SHORT => idx.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
            _ => idx.iter().flat_map(|&i| i.to_le_bytes()).collect(),
        };
        let view = self.view(&bytes, None);
        self.accessor(Some(view), component, "SCALAR", idx.len())
    }

    /// A mesh of the given primitives on a new root node with `node` properties.
    pub fn mesh_node(&mut self, primitives: Value, node: Value) -> usize {
        let mesh = self.push("meshes", json!({"primitives": primitives}));
        let mut node = node;
        node["mesh"] = json!(mesh);
        let n = self.push("nodes", node);
        self.root(n);
        n
    }

    /// The orthographic camera of DESIGN §1 for a `w × h` image (world `(X, Y)` at pixel
    /// `(X + w/2, h/2 − Y)`), on a root node at `Z = 1000`, the size in its extras.
    pub fn pixel_camera(&mut self, w: u32, h: u32) {
        self.json["cameras"] = json!([{"type": "orthographic",
            "orthographic": {"xmag": w / 2, "ymag": h / 2, "znear": 0.0, "zfar": 2000.0},
            "extras": {"width": w, "height": h}}]);
        let cn = self.push(
            "nodes",
            json!({"camera": 0, "translation": [0.0, 0.0, 1000.0]}),
        );
        self.root(cn);
    }

    pub fn root(&mut self, node: usize) {
        self.json["scenes"][0]["nodes"]
            .as_array_mut()
            .unwrap()
            .push(json!(node));
    }

    /// The JSON with buffer 0 pointing at `uri` (or at the GLB chunk for `None`).
    pub fn with_buffer(&self, uri: Option<String>) -> Value {
        let mut j = self.json.clone();
        if !self.bin.is_empty() {
            let mut b = json!({"byteLength": self.bin.len()});
            if let Some(uri) = uri {
                b["uri"] = json!(uri);
            }
            j["buffers"] = json!([b]);
        }
        j
    }

    pub fn data_uri(&self) -> Vec<u8> {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.bin)
        );
        serde_json::to_vec_pretty(&self.with_buffer(Some(uri))).unwrap()
    }

    pub fn glb(&self) -> Vec<u8> {
        glb_bytes(
            &serde_json::to_vec(&self.with_buffer(None)).unwrap(),
            &self.bin,
        )
    }

    /// Writes `stem.gltf` and `stem.bin` into `dir`.
    pub fn write_external(&self, dir: &Path, stem: &str) -> PathBuf {
        let bin = format!("{stem}.bin");
        std::fs::write(dir.join(&bin), &self.bin).unwrap();
        let path = dir.join(format!("{stem}.gltf"));
        std::fs::write(
            &path,
            serde_json::to_vec(&self.with_buffer(Some(bin))).unwrap(),
        )
        .unwrap();
        path
    }
}

pub fn min_max(data: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in data {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

pub fn glb_bytes(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut j = json.to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + if b.is_empty() { 0 } else { 8 + b.len() };
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    if !b.is_empty() {
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&b);
    }
    out
}
