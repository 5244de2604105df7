//! `prefilter compare SCENE`: every method against the reference on one scene — a table,
//! CSV, JSON, one PNG per method and a contact sheet (Crow Fig. 14). See [`prefilter::lab::compare`].

use std::path::PathBuf;

use prefilter::geometry::project_prepared;
use prefilter::lab::{self, DEFAULT_METHODS, compare::CompareOptions};
use prefilter::output::check_output_folder;
use prefilter::raster::Method;
use prefilter::raster::reference::ReferenceOptions;
use prefilter::scene::source::SceneSource;

use super::args::{GltfArgs, SceneArgs};

#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    #[command(flatten)]
    pub view: SceneArgs,
    /// Method specs, comma-separated (default: point, supersample/grid:4, scanline and every
    /// other method built; see README, "Methods").
    #[arg(long, value_delimiter = ',')]
    pub methods: Option<Vec<String>>,
    /// The reference's supersampler samples per pixel, where it cannot be exact.
    #[arg(long, value_name = "N", default_value_t = ReferenceOptions::DEFAULT.samples_per_pixel)]
    pub reference_samples: u32,
    /// Interleaved rounds, each rendering every method once; the median time and the median
    /// of the per-round ratios to point are reported.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub repeats: usize,
    /// Output folder (default compare-SCENE).
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub gltf: GltfArgs,
}

/// The methods named by `--methods` (every spec must parse), or the defaults (specs of
/// methods not built are skipped with a warning).
pub fn methods_or_default(
    methods: &Option<Vec<String>>,
) -> Result<Vec<Method>, Box<dyn std::error::Error>> {
    match methods {
        Some(list) => Ok(list
            .iter()
            .map(|s| s.trim().parse())
            .collect::<Result<_, _>>()?),
        None => {
            let (m, skipped) = lab::parse_methods(DEFAULT_METHODS);
            for s in skipped {
                eprintln!("warning: skipping default {s}");
            }
            Ok(m)
        }
    }
}

pub fn run(args: CompareArgs) -> Result<(), Box<dyn std::error::Error>> {
    let source = SceneSource::parse(&args.view.scene)?;
    args.gltf.check_applies_to(&source)?;
    let methods = methods_or_default(&args.methods)?;
    if methods.is_empty() {
        return Err("no methods to compare".into());
    }
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("compare-{}", source.name())));
    check_output_folder(&dir)?;
    let scene = source.load(args.view.size(), args.view.time, &args.gltf.options())?;
    prefilter::raster::check_image_size(scene.width, scene.height)?;
    let (w, h) = (scene.width, scene.height);
    let mut screen = project_prepared(&scene, w, h, methods.iter().any(Method::uses_adjacency));
    screen.set_texture_filter(args.view.texture);
    let options = CompareOptions {
        methods,
        filter: args.view.filter,
        reference_samples: args.reference_samples,
        repeats: args.repeats.max(1),
    };
    let result = lab::compare::compare(&source.name(), &screen, &options)?;
    print!("{}", result.table());
    let written = result.write(&dir)?;
    for w in &written.warnings {
        eprintln!("warning: {w}");
    }
    println!("wrote {} files to {}", written.files.len(), dir.display());
    Ok(())
}
