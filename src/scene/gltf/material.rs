//! Materials (`baseColorFactor`, `doubleSided`, `KHR_materials_unlit`) and the one directional
//! light `KHR_lights_punctual` gives.

use glam::{DVec3, Vec3};
use gltf::json;
use gltf::json::validation::Checked;

use super::traversal::Traversal;
use super::{GltfError, LoadStats, Loader};
use crate::scene::{Lighting, Material};

impl Loader<'_> {
    pub(super) fn material(&self, index: usize, m: &json::Material) -> Result<Material, GltfError> {
        let factor = m.pbr_metallic_roughness.base_color_factor.0;
        if let Some(element) = factor.iter().position(|v| !v.is_finite()) {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("baseColorFactor of material {index}"),
                element,
            });
        }
        // The specification bounds every component to [0, 1]; a file outside is refused
        // rather than clamped, so that a wrong file is not drawn as a plausible picture.
        if let Some(k) = factor.iter().position(|v| !(0.0..=1.0).contains(v)) {
            return Err(self.invalid(format!(
                "material {index}: baseColorFactor[{k}] is {:?}, outside [0, 1]",
                factor[k]
            )));
        }
        let [r, g, b, _] = factor;
        let base_color = Vec3::new(r, g, b);
        let unlit = m.extensions.as_ref().is_some_and(|e| e.unlit.is_some());
        Ok(Material {
            base_color,
            lit: !unlit,
            double_sided: m.double_sided,
        })
    }

    pub(super) fn lighting(
        &self,
        traversal: &Traversal,
        stats: &mut LoadStats,
    ) -> Result<Lighting, GltfError> {
        use json::extensions::scene::khr_lights_punctual::Type as LightType;
        let all: &[json::extensions::scene::khr_lights_punctual::Light] = self.root.as_ref();
        let mut chosen = None;
        for (l, instance) in &traversal.lights {
            let light = all
                .get(*l)
                .ok_or_else(|| self.invalid(format!("light {l} does not exist")))?;
            match light.type_ {
                Checked::Valid(LightType::Directional) if chosen.is_none() => {
                    chosen = Some((light, instance));
                }
                Checked::Valid(LightType::Directional) => stats.directional_lights_ignored += 1,
                _ => stats.other_lights_ignored += 1,
            }
        }
        let Some((light, instance)) = chosen else {
            return Ok(Lighting::default());
        };
        let to_light = instance
            .world
            .transform_vector3(DVec3::Z)
            .normalize_or_zero()
            .as_vec3();
        let color = Vec3::from(light.color) * light.intensity;
        if to_light == Vec3::ZERO || !to_light.is_finite() || !color.is_finite() {
            return Err(self.invalid(format!(
                "the directional light of node {} has a degenerate direction or a non-finite colour",
                instance.node
            )));
        }
        Ok(Lighting {
            to_light,
            color,
            ..Lighting::default()
        })
    }
}
