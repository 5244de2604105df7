//! Argument types shared by subcommands.

use std::str::FromStr;

use prefilter::scene::source::SceneSource;

/// An image size `WxH`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size(pub u32, pub u32);

impl FromStr for Size {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (w, h) = s
            .split_once(['x', 'X'])
            .ok_or_else(|| format!("size `{s}` is not WxH (e.g. 512x512)"))?;
        let parse = |v: &str| {
            v.trim()
                .parse::<u32>()
                .ok()
                .filter(|&n| n > 0)
                .ok_or_else(|| format!("size `{s}`: `{v}` is not a positive whole number"))
        };
        Ok(Size(parse(w)?, parse(h)?))
    }
}

/// What to render, shared by `render` and `compare`: the scene, the filter, the texture
/// lookup, the size and the animation time.
#[derive(clap::Args, Debug, Clone)]
pub struct SceneArgs {
    /// A built-in scene name (see `prefilter scenes`) or a .gltf/.glb file.
    pub scene: String,
    /// Reconstruction filter: box, tent1, tent2, gaussian, mitchell.
    #[arg(long, short, default_value = "box")]
    pub filter: prefilter::filter::Filter,
    /// Image size WxH (default: the scene's own).
    #[arg(long)]
    pub size: Option<Size>,
    /// Texture lookup of every method: sat (the summed-area average over the pixel's
    /// footprint), mip (trilinear), bilinear or nearest (point lookups, which alias).
    #[arg(long, default_value_t = prefilter::texture::TextureFilter::default())]
    pub texture: prefilter::texture::TextureFilter,
    /// Animation time of a built-in scene (finite, at most 1e6 in magnitude).
    #[arg(
        short = 't',
        long = "time",
        default_value_t = 0.0,
        allow_negative_numbers = true,
        value_parser = parse_time
    )]
    pub time: f64,
}

/// A byte count: a whole number with an optional binary unit, `K`, `M`, `G` or `T` (powers
/// of 1024), optionally followed by `B` or `iB`: `8G`, `512MiB`, `1000000`.
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let t = t
        .strip_suffix("iB")
        .or_else(|| t.strip_suffix('B'))
        .unwrap_or(t);
    let (digits, shift) = match t.char_indices().last() {
        Some((i, 'K' | 'k')) => (&t[..i], 10),
        Some((i, 'M' | 'm')) => (&t[..i], 20),
        Some((i, 'G' | 'g')) => (&t[..i], 30),
        Some((i, 'T' | 't')) => (&t[..i], 40),
        _ => (t, 0),
    };
    digits
        .trim()
        .parse::<u64>()
        .ok()
        .filter(|&n| n > 0)
        .and_then(|n| n.checked_mul(1u64 << shift))
        .ok_or_else(|| format!("`{s}` is not a positive byte count (e.g. 8G, 512M, 1000000)"))
}

/// Largest animation time accepted, in magnitude: far beyond any motion the built-in scenes
/// show (they move by pixels per unit time), small enough that phases keep their precision.
pub const MAX_TIME: f64 = 1e6;

/// An animation time: a finite number of magnitude at most [`MAX_TIME`].
pub fn parse_time(s: &str) -> Result<f64, String> {
    let t: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if !t.is_finite() || t.abs() > MAX_TIME {
        return Err(format!(
            "`{s}` is out of range: the time must be finite and at most {MAX_TIME:e} in magnitude"
        ));
    }
    Ok(t)
}

impl SceneArgs {
    /// The size as `(width, height)`.
    pub fn size(&self) -> Option<(u32, u32)> {
        self.size.map(|Size(w, h)| (w, h))
    }
}

/// Options of the glTF loader that every scene-taking command accepts.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct GltfArgs {
    /// glTF files: which scene of the file (default: the file's default scene).
    // Its own id: `scene` is already the subcommands' positional SCENE argument, and a shared
    // id made `--scene N` set SCENE instead.
    #[arg(long = "scene", id = "gltf_scene", value_name = "N")]
    pub scene: Option<usize>,
    /// glTF files: which camera (in node traversal order; default: the first, or a framing
    /// camera when the file has none).
    #[arg(long = "camera", value_name = "N")]
    pub camera: Option<usize>,
    /// glTF files: read external buffers even where their URI leads outside the file's
    /// folder (refused by default).
    #[arg(long)]
    pub allow_outside_folder: bool,
}

impl GltfArgs {
    /// Refuses `--scene` and `--camera` for a built-in scene, which has one of each.
    pub fn check_applies_to(&self, source: &SceneSource) -> Result<(), String> {
        match (source, self.scene, self.camera) {
            (SceneSource::Builtin(p, _), Some(_), _) | (SceneSource::Builtin(p, _), _, Some(_)) => {
                Err(format!(
                    "--scene and --camera choose within a glTF file; {} is a built-in scene",
                    p.name
                ))
            }
            _ => Ok(()),
        }
    }

    /// The loader options.
    pub fn options(&self) -> prefilter::scene::gltf::LoadOptions {
        let mut o = prefilter::scene::gltf::LoadOptions::DEFAULT;
        o.scene = self.scene;
        o.camera = self.camera;
        o.allow_outside_folder = self.allow_outside_folder;
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse() {
        assert_eq!("640x480".parse::<Size>(), Ok(Size(640, 480)));
        assert!("640".parse::<Size>().is_err());
        assert!("0x10".parse::<Size>().is_err());
        assert!("ax10".parse::<Size>().is_err());
    }

    #[test]
    fn byte_counts_parse() {
        assert_eq!(parse_bytes("8G"), Ok(8 << 30));
        assert_eq!(parse_bytes("512MiB"), Ok(512 << 20));
        assert_eq!(parse_bytes("3kB"), Ok(3 << 10));
        assert_eq!(parse_bytes("1000000"), Ok(1_000_000));
        for bad in ["", "0", "-1", "8X", "G", "99999999999T"] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn times_are_finite_and_bounded() {
        assert_eq!(parse_time("-2.5"), Ok(-2.5));
        assert_eq!(parse_time("1e6"), Ok(1e6));
        for bad in ["nan", "inf", "-inf", "1e300", "1e30", "1000001", "x"] {
            assert!(parse_time(bad).is_err(), "{bad}");
        }
    }
}
