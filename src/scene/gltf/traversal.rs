//! The scene's node tree walked into mesh, camera and light instances with their world
//! matrices, and the up-front memory estimate that follows from it (DESIGN §10).

use glam::{DMat4, DQuat, DVec3};
use gltf::json;
use gltf::json::mesh::Semantic;
use gltf::json::validation::Checked;

use super::{GltfError, Loader};

/// Bytes the load is assumed to need per vertex of a mesh instance (decoded attributes in f64,
/// world-space copies, weld table entry, output), for the up-front memory estimate.
const BYTES_PER_VERTEX: u64 = 256;
/// Bytes assumed per index (decoded, expanded to triangles, output).
const BYTES_PER_INDEX: u64 = 32;

/// One node's world matrix and what it instantiates.
pub(super) struct Instance {
    pub(super) node: usize,
    pub(super) world: DMat4,
}

pub(super) struct Traversal {
    pub(super) meshes: Vec<(usize, Instance)>,
    pub(super) cameras: Vec<(usize, Instance)>,
    pub(super) lights: Vec<(usize, Instance)>,
}

/// Up-front memory estimate (DESIGN §10): declared buffer lengths plus, for every mesh
/// instance, [`BYTES_PER_VERTEX`] per `POSITION` element and [`BYTES_PER_INDEX`] per index.
pub(super) fn estimate(root: &json::Root, traversal: &Traversal) -> u64 {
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

impl Loader<'_> {
    pub(super) fn local_matrix(&self, index: usize, node: &json::Node) -> Result<DMat4, GltfError> {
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
    pub(super) fn traverse(&self, scene: &json::Scene) -> Result<Traversal, GltfError> {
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
}
