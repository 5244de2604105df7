//! Textures of materials: `baseColorTexture` and `emissiveTexture`, their images (PNG or JPEG,
//! in a buffer view, a `data:` URI or a file inside the file's folder), the samplers' wrap
//! modes, `TEXCOORD_n` and `KHR_texture_transform`.
//!
//! Both textures hold sRGB-encoded colour (glTF 2.0 §3.9.2, §3.9.5): RGB is decoded to linear
//! with the sRGB curve, alpha kept linear. Samplers' `magFilter`/`minFilter` are not used: the
//! renderer's `--texture` knob chooses the lookup. An image in another format (KTX2, WebP,
//! …), or a texture without a `source` (one that names only an extension's image), is not
//! drawn: the material shows its factors alone and the load counts it
//! ([`LoadStats::textures_unsupported`]); a file that *requires* such an extension is
//! refused by name before that ([`GltfError::UnsupportedExtension`]). A PNG or JPEG that does
//! not decode, an image that cannot be read, or a texture coordinate set the primitive lacks
//! is an error.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::{DVec2, Vec2, Vec4};
use gltf::json;
use gltf::json::mesh::Semantic;
use gltf::json::validation::Checked;

use super::accessor::Use;
use super::container::{decode_data_uri, read_relative};
use super::{GltfError, LoadOptions, LoadStats, Loader};
use crate::imaging::TransferCurve;
use crate::texture::{Texture, Wrap};

/// Bytes the renderer may hold per texel: the linear texels (16), the summed-area table (32)
/// and the mip pyramid (at most a third of the texels). Checked against
/// [`LoadOptions::max_bytes`] before an image is decoded.
pub const TEXTURE_BYTES_PER_TEXEL: u64 = 16 + 32 + 6;

/// The textures of one load: decoded once per (image, wrap modes).
pub(super) struct Textures<'p> {
    base_dir: Option<&'p Path>,
    options: LoadOptions,
    cache: HashMap<(usize, [Wrap; 2]), Option<usize>>,
    pub(super) loaded: Vec<Arc<Texture>>,
    bytes: u64,
}

impl<'p> Textures<'p> {
    pub(super) fn new(base_dir: Option<&'p Path>, options: &LoadOptions) -> Self {
        Self {
            base_dir,
            options: *options,
            cache: HashMap::new(),
            loaded: Vec::new(),
            bytes: 0,
        }
    }
}

/// A material's texture, resolved: which texture, which coordinate set and the transform.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct TextureRef {
    pub(super) texture: Arc<Texture>,
    /// `TEXCOORD_n`.
    pub(super) set: u32,
    /// `KHR_texture_transform`: `uv' = [m₀·(u, v, 1), m₁·(u, v, 1)]`.
    transform: [[f64; 3]; 2],
}

impl TextureRef {
    /// The transformed coordinates of `uv`.
    pub(super) fn apply(&self, uv: DVec2) -> Vec2 {
        let [a, b] = self.transform;
        Vec2::new(
            (a[0] * uv.x + a[1] * uv.y + a[2]) as f32,
            (b[0] * uv.x + b[1] * uv.y + b[2]) as f32,
        )
    }
}

/// The textures of one material.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct MaterialTextures {
    pub(super) base: Option<TextureRef>,
    pub(super) emissive: Option<TextureRef>,
}

/// `KHR_texture_transform` as a 2×3 matrix: translation · rotation · scale, with the rotation
/// the specification's example fixes (offset `[0, 1]`, rotation 90° and scale ½ pick the
/// lower-left quadrant): `u' = sₓ cos θ · u + s_y sin θ · v + oₓ`,
/// `v' = −sₓ sin θ · u + s_y cos θ · v + o_y`.
fn transform_matrix(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> [[f64; 3]; 2] {
    let (s, c) = f64::from(rotation).sin_cos();
    let (sx, sy) = (f64::from(scale[0]), f64::from(scale[1]));
    [
        [c * sx, s * sy, f64::from(offset[0])],
        [-s * sx, c * sy, f64::from(offset[1])],
    ]
}

fn wrap_of(mode: Checked<json::texture::WrappingMode>) -> Wrap {
    use json::texture::WrappingMode as W;
    match mode {
        Checked::Valid(W::ClampToEdge) => Wrap::ClampToEdge,
        Checked::Valid(W::MirroredRepeat) => Wrap::MirroredRepeat,
        _ => Wrap::Repeat,
    }
}

/// Whether `bytes` start like a PNG or a JPEG file.
fn readable_format(bytes: &[u8]) -> Option<image::ImageFormat> {
    match image::guess_format(bytes) {
        Ok(f @ (image::ImageFormat::Png | image::ImageFormat::Jpeg)) => Some(f),
        _ => None,
    }
}

impl Loader<'_> {
    /// The textures of material `index`.
    pub(super) fn material_textures(
        &self,
        index: usize,
        m: &json::Material,
        textures: &mut Textures,
        stats: &mut LoadStats,
    ) -> Result<MaterialTextures, GltfError> {
        let mut slot = |name: &str, info: Option<&json::texture::Info>| match info {
            Some(info) => {
                self.texture_ref(&format!("material {index} {name}"), info, textures, stats)
            }
            None => Ok(None),
        };
        Ok(MaterialTextures {
            base: slot(
                "baseColorTexture",
                m.pbr_metallic_roughness.base_color_texture.as_ref(),
            )?,
            emissive: slot("emissiveTexture", m.emissive_texture.as_ref())?,
        })
    }

    fn texture_ref(
        &self,
        what: &str,
        info: &json::texture::Info,
        textures: &mut Textures,
        stats: &mut LoadStats,
    ) -> Result<Option<TextureRef>, GltfError> {
        let t = info.index.value();
        let texture = self
            .root
            .textures
            .get(t)
            .ok_or_else(|| self.invalid(format!("{what}: texture {t} does not exist")))?;
        let wrap = match texture.sampler {
            None => [Wrap::Repeat; 2],
            Some(s) => {
                let sampler = self.root.samplers.get(s.value()).ok_or_else(|| {
                    self.invalid(format!("texture {t}: sampler {} does not exist", s.value()))
                })?;
                [wrap_of(sampler.wrap_s), wrap_of(sampler.wrap_t)]
            }
        };
        let mut set = info.tex_coord;
        let mut transform = transform_matrix([0.0; 2], 0.0, [1.0; 2]);
        if let Some(tt) = info
            .extensions
            .as_ref()
            .and_then(|e| e.texture_transform.as_ref())
        {
            let values = [
                tt.offset.0[0],
                tt.offset.0[1],
                tt.rotation.0,
                tt.scale.0[0],
                tt.scale.0[1],
            ];
            if let Some(element) = values.iter().position(|v| !v.is_finite()) {
                return Err(GltfError::NonFinite {
                    file: self.file.to_owned(),
                    what: format!("{what}: KHR_texture_transform (offset, rotation, scale)"),
                    element,
                });
            }
            transform = transform_matrix(tt.offset.0, tt.rotation.0, tt.scale.0);
            set = tt.tex_coord.unwrap_or(set);
        }
        let image = texture.source.value();
        let slot = match textures.cache.get(&(image, wrap)) {
            Some(&slot) => slot,
            None => {
                let slot = self.load_texture(image, wrap, textures)?;
                textures.cache.insert((image, wrap), slot);
                slot
            }
        };
        let Some(slot) = slot else {
            stats.textures_unsupported += 1;
            return Ok(None);
        };
        Ok(Some(TextureRef {
            texture: textures.loaded[slot].clone(),
            set,
            transform,
        }))
    }

    /// Decodes image `image` into a texture with `wrap`: `None` when its format is not PNG
    /// or JPEG (or the texture names no image of its own).
    fn load_texture(
        &self,
        image: usize,
        wrap: [Wrap; 2],
        textures: &mut Textures,
    ) -> Result<Option<usize>, GltfError> {
        let Some(img) = self.root.images.get(image) else {
            // No `source` (u32::MAX): the texture's image is an extension's.
            return Ok(None);
        };
        let uri = img.uri.as_deref().unwrap_or("buffer view").to_owned();
        let bad = |reason: String| GltfError::BadImage {
            file: self.file.to_owned(),
            image,
            uri: if uri.starts_with("data:") {
                "data URI".into()
            } else {
                uri.clone()
            },
            reason,
        };
        let owned;
        let bytes: &[u8] = match (&img.uri, img.buffer_view) {
            (Some(u), _) if u.starts_with("data:") => {
                owned = decode_data_uri(u).map_err(bad)?;
                &owned
            }
            (Some(u), _) => {
                owned = read_relative(
                    u,
                    textures.base_dir,
                    textures.options.allow_outside_folder,
                    textures.options.max_bytes,
                )
                .map_err(bad)?;
                &owned
            }
            (None, Some(v)) => self.view(v.value(), &format!("image {image}"))?,
            (None, None) => return Err(bad("it has neither a uri nor a bufferView".into())),
        };
        let declared = img.mime_type.as_ref().map(|m| m.0.as_str());
        let Some(format) = readable_format(bytes) else {
            if let Some(m @ ("image/png" | "image/jpeg")) = declared {
                return Err(bad(format!("its mimeType is {m} but it is not one")));
            }
            return Ok(None);
        };
        let reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
        let (w, h) = reader
            .into_dimensions()
            .map_err(|e| bad(format!("{format:?}: {e}")))?;
        let needed = u64::from(w) * u64::from(h) * TEXTURE_BYTES_PER_TEXEL;
        textures.bytes = textures.bytes.saturating_add(needed);
        self.check_bytes(
            || format!("its {w}x{h} textures ({TEXTURE_BYTES_PER_TEXEL} bytes per texel)"),
            textures.bytes,
            &textures.options,
        )?;
        let decoded = image::load_from_memory_with_format(bytes, format)
            .map_err(|e| bad(format!("{format:?}: {e}")))?
            .to_rgba32f();
        let srgb = TransferCurve::Srgb;
        let texels: Vec<Vec4> = decoded
            .pixels()
            .map(|p| {
                let [r, g, b, a] = p.0;
                Vec4::new(srgb.decode(r), srgb.decode(g), srgb.decode(b), a)
            })
            .collect();
        let texture = Texture::new(w, h, texels, wrap).map_err(|e| bad(e.to_string()))?;
        textures.loaded.push(Arc::new(texture));
        Ok(Some(textures.loaded.len() - 1))
    }

    /// The coordinates `r` reads for a primitive of `n` vertices, transformed.
    pub(super) fn texcoords(
        &self,
        what: &str,
        prim: &json::mesh::Primitive,
        r: &TextureRef,
        n: usize,
    ) -> Result<Vec<Vec2>, GltfError> {
        let Some((_, values)) = self.attribute(
            what,
            prim,
            Semantic::TexCoords(r.set),
            Use::TexCoord,
            Some(n),
        )?
        else {
            return Err(self.invalid(format!(
                "{what}: its material's texture reads TEXCOORD_{}, which the primitive does not \
                 have",
                r.set
            )));
        };
        Ok(values
            .chunks_exact(2)
            .map(|c| r.apply(DVec2::new(c[0], c[1])))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_transform_of_the_specifications_example_picks_the_lower_left_quadrant() {
        let texel = Texture::new(1, 1, vec![Vec4::ONE], [Wrap::Repeat; 2]).unwrap();
        let r = TextureRef {
            texture: Arc::new(texel),
            set: 0,
            transform: transform_matrix([0.0, 1.0], std::f32::consts::FRAC_PI_2, [0.5, 0.5]),
        };
        let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
            .map(|(u, v)| r.apply(DVec2::new(u, v)));
        for c in corners {
            assert!(
                (-1e-6..=0.5 + 1e-6).contains(&c.x) && (0.5 - 1e-6..=1.0 + 1e-6).contains(&c.y)
            );
        }
        // Rotated clockwise 90° as the image: u = 1 along the top row goes to the bottom.
        assert!(
            (corners[1] - Vec2::new(0.0, 0.5)).length() < 1e-6,
            "{}",
            corners[1]
        );
    }
}
