//! Materials (`baseColorFactor` with its alpha, `alphaMode`, `alphaCutoff`, `doubleSided`,
//! `KHR_materials_unlit`, `emissiveFactor`, `KHR_materials_emissive_strength`) and the one
//! directional light `KHR_lights_punctual` gives.

use glam::{DVec3, Vec3};
use gltf::json;
use gltf::json::validation::Checked;

use super::traversal::Traversal;
use super::{GltfError, LoadStats, Loader};
use crate::scene::{Alpha, AlphaMode, Lighting, Material};

impl Loader<'_> {
    pub(super) fn material(&self, index: usize, m: &json::Material) -> Result<Material, GltfError> {
        let factor = m.pbr_metallic_roughness.base_color_factor.0;
        self.check_factor(index, "baseColorFactor", &factor)?;
        let [r, g, b, a] = factor;
        let base_color = Vec3::new(r, g, b);
        let unlit = m.extensions.as_ref().is_some_and(|e| e.unlit.is_some());
        Ok(Material {
            base_color,
            lit: !unlit,
            double_sided: m.double_sided,
            emissive: self.emissive(index, m)?,
            alpha: Alpha {
                factor: a,
                mode: self.alpha_mode(index, m)?,
            },
        })
    }

    /// `alphaMode` (validated by the `gltf` crate: an unknown name is refused there) and, for
    /// `MASK`, `alphaCutoff` (default ½; finite and at least 0, glTF 2.0 §5.19).
    fn alpha_mode(&self, index: usize, m: &json::Material) -> Result<AlphaMode, GltfError> {
        use json::material::AlphaMode as Mode;
        let cutoff = m.alpha_cutoff.map_or(0.5, |c| c.0);
        if m.alpha_cutoff.is_some() && !(cutoff.is_finite() && cutoff >= 0.0) {
            return Err(self.invalid(format!(
                "material {index}: alphaCutoff is {cutoff:?}, not a finite number of at least 0"
            )));
        }
        Ok(match m.alpha_mode {
            Checked::Valid(Mode::Mask) => AlphaMode::Mask { cutoff },
            Checked::Valid(Mode::Blend) => AlphaMode::Blend,
            _ => AlphaMode::Opaque,
        })
    }

    /// Refuses a colour factor `name` of material `index` with a component that is not finite
    /// or outside [0, 1]. The specification bounds every component to [0, 1]; a file outside
    /// is refused rather than clamped, so that a wrong file is not drawn as a plausible picture.
    fn check_factor(&self, index: usize, name: &str, factor: &[f32]) -> Result<(), GltfError> {
        if let Some(element) = factor.iter().position(|v| !v.is_finite()) {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("{name} of material {index}"),
                element,
            });
        }
        if let Some(k) = factor.iter().position(|v| !(0.0..=1.0).contains(v)) {
            return Err(self.invalid(format!(
                "material {index}: {name}[{k}] is {:?}, outside [0, 1]",
                factor[k]
            )));
        }
        Ok(())
    }

    /// `emissiveFactor` times `KHR_materials_emissive_strength` (finite, at least 0; default 1).
    fn emissive(&self, index: usize, m: &json::Material) -> Result<Vec3, GltfError> {
        let factor = m.emissive_factor.0;
        self.check_factor(index, "emissiveFactor", &factor)?;
        let strength = m
            .extensions
            .as_ref()
            .and_then(|e| e.emissive_strength.as_ref())
            .map_or(1.0, |s| s.emissive_strength.0);
        if !(strength.is_finite() && strength >= 0.0) {
            return Err(self.invalid(format!(
                "material {index}: KHR_materials_emissive_strength is {strength:?}, not a finite \
                 number of at least 0"
            )));
        }
        Ok(Vec3::from(factor) * strength)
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
