//! `prefilter render SCENE`: one image with one method.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use prefilter::geometry::project_prepared;
use prefilter::imaging::encode::{IMAGE_EXTENSIONS, TransferCurve, stage_image};
use prefilter::output::{AtomicFile, check_output};
use prefilter::raster::{Method, Phase};
use prefilter::scene::source::SceneSource;

use super::args::{GltfArgs, SceneArgs};

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub view: SceneArgs,
    /// Method, optionally with knobs: point, supersample[/PATTERN], scanline[/N], ...
    /// (see README, "Methods").
    #[arg(long, short, default_value = "records")]
    pub method: String,
    /// Supersampling grid N×N (shorthand for --method supersample/grid:N).
    #[arg(long, value_name = "N")]
    pub samples: Option<u32>,
    #[command(flatten)]
    pub records: RecordsKnobs,
    /// Output file: .png (8-bit through --transfer) or .exr (linear f32). Default SCENE.png.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Transfer curve for PNG output: srgb, linear or gamma:G.
    #[arg(long, default_value = "srgb")]
    pub transfer: TransferCurve,
    /// Write the render's statistics (times per phase, samples, fragments, bytes) as JSON.
    #[arg(long, value_name = "FILE")]
    pub stats: Option<PathBuf>,
    #[command(flatten)]
    pub gltf: GltfArgs,
}

/// The records method's knobs as flags (the same as its spec options, e.g. `--k 4` is
/// `records/k=4`; see README, "Methods").
#[derive(clap::Args, Debug, Default)]
pub struct RecordsKnobs {
    /// records: fragments kept exactly per tagged pixel.
    #[arg(long, value_name = "K")]
    pub k: Option<String>,
    /// records: sub-sample mask bits per fragment.
    #[arg(long = "mask-bits", value_name = "B")]
    pub mask_bits: Option<String>,
    /// records: depth kept per fragment, center or plane.
    #[arg(long, value_name = "MODE")]
    pub depth: Option<String>,
    /// records: coverage evaluator, exact, table:N[:n] or mask:B.
    #[arg(long, value_name = "EVAL")]
    pub coverage: Option<String>,
    /// records: on (records at tagged pixels only) or off (records everywhere).
    #[arg(long, value_name = "on|off")]
    pub tagging: Option<String>,
    /// records: small-polygon area threshold, px².
    #[arg(long, value_name = "AREA")]
    pub small: Option<String>,
    /// records: geometry (exact clipping) or masks (counting sub-sample bits).
    #[arg(long, value_name = "MODE")]
    pub resolve: Option<String>,
}

impl RecordsKnobs {
    /// The knobs as spec options, `/key=value` each.
    fn options(&self) -> String {
        [
            ("k", &self.k),
            ("mask", &self.mask_bits),
            ("depth", &self.depth),
            ("coverage", &self.coverage),
            ("tagging", &self.tagging),
            ("small", &self.small),
            ("resolve", &self.resolve),
        ]
        .iter()
        .filter_map(|(key, v)| v.as_ref().map(|v| format!("/{key}={v}")))
        .collect()
    }
}

pub fn run(args: RenderArgs) -> Result<(), Box<dyn std::error::Error>> {
    let source = SceneSource::parse(&args.view.scene)?;
    args.gltf.check_applies_to(&source)?;
    let knobs = args.records.options();
    let method: Method = match args.samples {
        Some(n) if args.method == "supersample" => format!("supersample/grid:{n}").parse()?,
        Some(_) => return Err("--samples goes with --method supersample".into()),
        None if knobs.is_empty() => args.method.parse()?,
        None if args.method.split('/').next() == Some("records") => {
            format!("{}{knobs}", args.method).parse()?
        }
        None => return Err("--k, --mask-bits, --depth, --coverage, --tagging, --small and --resolve go with --method records".into()),
    };
    // Every output is checked before the work, so a wrong path fails at once.
    let output = args
        .output
        .unwrap_or_else(|| PathBuf::from(format!("{}.png", source.name())));
    check_output(&output, IMAGE_EXTENSIONS)?;
    if let Some(path) = &args.stats {
        check_output(path, &[])?;
    }
    let size = args.view.size();
    // Refuse a requested size before the scene is built at it; a file's own size is checked
    // once it is known.
    if let Some((w, h)) = size {
        prefilter::raster::check_image_size(w, h)?;
    }
    let scene = source.load(size, args.view.time, &args.gltf.options())?;
    prefilter::raster::check_image_size(scene.width, scene.height)?;
    let (w, h) = (scene.width, scene.height);
    let mut screen = project_prepared(&scene, w, h, method.uses_adjacency());
    screen.set_texture_filter(args.view.texture);
    method.validate(&screen)?;
    let start = Instant::now();
    let mut rendered = method.render(&screen, args.view.filter)?;
    let mut elapsed = start.elapsed();
    // The scene's adjacency, prepared once, is part of a single frame's cost.
    if let Some(adjacency) = &screen.adjacency {
        let time = adjacency.prepare_time;
        rendered.stats.phases.insert(
            0,
            Phase {
                name: "prepare",
                time,
            },
        );
        elapsed += time;
    }
    // Both files are written in full before either replaces an earlier one: a failure of
    // either (a full disk) leaves both as they were.
    let image = stage_image(&rendered.image, &output, args.transfer)?;
    let stats = match &args.stats {
        Some(path) => {
            let json = serde_json::to_string_pretty(&rendered.stats)?;
            let io = |e: std::io::Error| format!("{}: {e}", path.display());
            let mut file = AtomicFile::create(path).map_err(io)?;
            file.write_all(json.as_bytes()).map_err(io)?;
            file.finish().map_err(io)?;
            Some(file)
        }
        None => None,
    };
    image
        .commit()
        .map_err(|e| format!("{}: {e}", output.display()))?;
    if let Some(file) = stats {
        let path = file.path().display().to_string();
        file.commit().map_err(|e| format!("{path}: {e}"))?;
    }
    let texture = if screen.is_textured() {
        format!(", texture {}", args.view.texture)
    } else {
        String::new()
    };
    println!(
        "{}: {}x{} with {} ({}{texture}) in {:.1} ms, {} polygons, {:.1} bytes/pixel -> {}",
        source.name(),
        scene.width,
        scene.height,
        rendered.stats.method,
        args.view.filter,
        elapsed.as_secs_f64() * 1e3,
        screen.polygons.len(),
        rendered.stats.bytes_per_pixel,
        output.display()
    );
    Ok(())
}
