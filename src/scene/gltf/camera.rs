//! The view: the chosen camera node's projection, the image size and background from extras,
//! and the framing camera made when the scene has none.

use glam::{DVec3, Vec3};
use gltf::json;
use gltf::json::validation::Checked;

use super::traversal::Instance;
use super::{DEFAULT_VIEW_DIRECTION, DEFAULT_YFOV, GltfError, Loader};
use crate::scene::{Camera, Mesh, Projection, Rgb};

/// Reads `extras` as JSON (`None` when absent or not an object).
fn extras_object(extras: &json::Extras) -> Option<serde_json::Map<String, serde_json::Value>> {
    let raw = extras.as_ref()?;
    match serde_json::from_str(raw.get()) {
        Ok(serde_json::Value::Object(map)) => Some(map),
        _ => None,
    }
}

impl Loader<'_> {
    pub(super) fn background(&self, scene: &json::Scene) -> Result<Rgb, GltfError> {
        let Some(value) = extras_object(&scene.extras).and_then(|mut e| e.remove("background"))
        else {
            return Ok(Vec3::ZERO);
        };
        let rgb: Option<Vec<f32>> = value.as_array().and_then(|a| {
            a.iter()
                .map(|v| v.as_f64().map(|v| v as f32).filter(|v| v.is_finite()))
                .collect()
        });
        match rgb.as_deref() {
            Some(&[r, g, b]) => Ok(Vec3::new(r, g, b)),
            _ => Err(self.invalid(format!(
                "scene extras \"background\" must be [r, g, b] with finite numbers, got {value}"
            ))),
        }
    }

    /// The `{"width", "height"}` of the camera's extras, else its node's.
    pub(super) fn extras_size(
        &self,
        camera: &json::Camera,
        node: usize,
    ) -> Result<Option<(u32, u32)>, GltfError> {
        let node_extras = self
            .root
            .nodes
            .get(node)
            .and_then(|n| extras_object(&n.extras));
        let Some(map) = extras_object(&camera.extras)
            .filter(|m| m.contains_key("width") || m.contains_key("height"))
            .or(node_extras)
        else {
            return Ok(None);
        };
        let dim = |key: &str| {
            map.get(key)
                .and_then(serde_json::Value::as_u64)
                .and_then(|v| u32::try_from(v).ok())
                .filter(|&v| v > 0)
        };
        match (
            map.contains_key("width") || map.contains_key("height"),
            dim("width"),
            dim("height"),
        ) {
            (false, _, _) => Ok(None),
            (true, Some(w), Some(h)) => Ok(Some((w, h))),
            _ => Err(self.invalid(format!(
                "camera extras need both \"width\" and \"height\" as positive integers, got {}",
                serde_json::Value::Object(map.clone())
            ))),
        }
    }

    pub(super) fn camera(
        &self,
        index: usize,
        instance: &Instance,
    ) -> Result<(Camera, Option<(u32, u32)>), GltfError> {
        use json::camera::Type as CameraType;
        let camera = self
            .root
            .cameras
            .get(index)
            .ok_or_else(|| self.invalid(format!("camera {index} does not exist")))?;
        let bad = |reason: &str| self.invalid(format!("camera {index}: {reason}"));
        let det = instance.world.determinant();
        if det == 0.0 || !det.is_finite() {
            return Err(bad("its node has a singular transform"));
        }
        let view = instance.world.inverse().as_mat4();
        let positive = |v: f32| v > 0.0 && v.is_finite();
        let (projection, znear, zfar) =
            match (camera.type_, &camera.perspective, &camera.orthographic) {
                (Checked::Valid(CameraType::Perspective), Some(p), _) => {
                    if !(positive(p.yfov) && p.yfov < std::f32::consts::PI) {
                        return Err(bad("yfov must be in (0, π)"));
                    }
                    if p.aspect_ratio.is_some_and(|a| !positive(a)) {
                        return Err(bad("aspectRatio must be positive"));
                    }
                    if !positive(p.znear) || p.zfar.is_some_and(|f| !(f > p.znear && f.is_finite()))
                    {
                        return Err(bad("needs 0 < znear < zfar"));
                    }
                    let projection = Projection::Perspective {
                        yfov: p.yfov,
                        aspect: p.aspect_ratio,
                    };
                    (projection, p.znear, p.zfar)
                }
                (Checked::Valid(CameraType::Orthographic), _, Some(o)) => {
                    if !(o.xmag != 0.0 && o.ymag != 0.0 && o.xmag.is_finite() && o.ymag.is_finite())
                    {
                        return Err(bad("xmag and ymag must be finite and non-zero"));
                    }
                    if !(o.znear >= 0.0 && o.zfar > o.znear && o.zfar.is_finite()) {
                        return Err(bad("needs 0 <= znear < zfar"));
                    }
                    let projection = Projection::Orthographic {
                        xmag: o.xmag,
                        ymag: o.ymag,
                    };
                    (projection, o.znear, Some(o.zfar))
                }
                _ => return Err(bad("its type does not match its parameters")),
            };
        let camera_out = Camera {
            view,
            projection,
            znear,
            zfar,
        };
        Ok((camera_out, self.extras_size(camera, instance.node)?))
    }
}

/// The camera used when the scene has none (module doc, step 9).
pub(super) fn framing_camera(meshes: &[Mesh]) -> Camera {
    let (lo, hi) = meshes
        .iter()
        .flat_map(|m| &m.positions)
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.as_dvec3()), hi.max(p.as_dvec3()))
        });
    let center = (lo + hi) / 2.0;
    let radius = match (hi - lo).length() / 2.0 {
        r if r > 0.0 => r,
        _ => 1.0,
    };
    let distance = radius / (f64::from(DEFAULT_YFOV) / 2.0).sin();
    let eye = center + DEFAULT_VIEW_DIRECTION.as_dvec3().normalize() * distance;
    Camera::look_at(
        eye.as_vec3(),
        center.as_vec3(),
        DEFAULT_YFOV,
        ((distance - radius) / 2.0) as f32,
        Some(((distance + radius) * 2.0) as f32),
    )
}
