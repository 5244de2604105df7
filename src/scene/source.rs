//! What a command's SCENE argument names: a built-in pattern or a glTF file, resolved to a
//! world-space [`Scene`] at the requested size and animation time.

use std::path::{Path, PathBuf};

use super::{Scene, gltf, patterns};

/// Where a scene comes from.
#[derive(Clone, Debug)]
pub enum SceneSource {
    /// A built-in pattern by name (see `prefilter scenes`), with its size parameter when the
    /// name gave one (`deep-overlap:1000`, [`patterns::size_parameter`]).
    Builtin(&'static patterns::Pattern, Option<u32>),
    /// A `.gltf` or `.glb` file.
    Gltf(PathBuf),
}

/// A SCENE argument that names neither a built-in scene nor a glTF file.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error(
        "unknown scene `{0}`: not a built-in scene (run `prefilter scenes` for the list) and not a .gltf/.glb file"
    )]
    Unknown(String),
    #[error(
        "scene `{spec}`: {reason} (`prefilter scenes` lists the scenes that take a size, NAME:N)"
    )]
    Size { spec: String, reason: String },
    #[error(transparent)]
    Gltf(#[from] gltf::GltfError),
}

impl SceneSource {
    /// Resolves a SCENE argument: a path ending in `.gltf`/`.glb` is a file, anything else a
    /// built-in name, perhaps with a size parameter (`NAME:N`).
    pub fn parse(spec: &str) -> Result<Self, SceneError> {
        let ext = Path::new(spec)
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("gltf" | "glb") => Ok(SceneSource::Gltf(PathBuf::from(spec))),
            _ => match spec.split_once(':') {
                Some((name, n)) if patterns::find(name).is_some() => {
                    let size = |reason: String| SceneError::Size {
                        spec: spec.to_string(),
                        reason,
                    };
                    let param = patterns::size_parameter(name)
                        .ok_or_else(|| size(format!("`{name}` takes no size parameter")))?;
                    let n: u32 = n
                        .parse()
                        .ok()
                        .filter(|n| param.range.contains(n))
                        .ok_or_else(|| {
                            size(format!(
                                "`{n}` is not a whole number from {} to {} ({})",
                                param.range.start(),
                                param.range.end(),
                                param.what
                            ))
                        })?;
                    Ok(SceneSource::Builtin(patterns::find(name).unwrap(), Some(n)))
                }
                _ => patterns::find(spec)
                    .map(|p| SceneSource::Builtin(p, None))
                    .ok_or_else(|| SceneError::Unknown(spec.to_string())),
            },
        }
    }

    /// A short name for output files and tables.
    pub fn name(&self) -> String {
        match self {
            SceneSource::Builtin(p, None) => p.name.to_string(),
            SceneSource::Builtin(p, Some(n)) => format!("{}:{n}", p.name),
            SceneSource::Gltf(path) => path
                .file_stem()
                .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned()),
        }
    }

    /// Builds the scene. `size` overrides the scene's own size; `t` is the animation time
    /// (built-in scenes only).
    pub fn load(
        &self,
        size: Option<(u32, u32)>,
        t: f64,
        options: &gltf::LoadOptions,
    ) -> Result<Scene, SceneError> {
        match self {
            SceneSource::Builtin(p, n) => {
                let (w, h) = size.unwrap_or(p.default_size);
                Ok(match n.zip(patterns::size_parameter(p.name)) {
                    Some((n, param)) => (param.build)(w, h, t, n),
                    None => (p.build)(w, h, t),
                })
            }
            SceneSource::Gltf(path) => {
                let mut scene = gltf::load(path, options)?.scene;
                if let Some((w, h)) = size {
                    scene.width = w;
                    scene.height = h;
                }
                Ok(scene)
            }
        }
    }
}
