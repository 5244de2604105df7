//! `prefilter animate SCENE`: frames over time per method, a GIF of each beside the
//! reference, and the temporal figures (per-frame error, flicker, crawl, temporal error) as
//! CSV, JSON and charts. See [`prefilter::lab::animate`].

use std::path::PathBuf;

use prefilter::filter::Filter;
use prefilter::lab::animate::{AnimateOptions, animate_in};
use prefilter::lab::manifest::RunOutcome;
use prefilter::raster::reference::ReferenceOptions;
use prefilter::scene::gltf::LoadOptions;
use prefilter::scene::source::SceneSource;

use prefilter::output::check_output_folder;

use super::args::{MAX_TIME, Size};
use super::compare::methods_or_default;
use super::merge::RunArgs;
use super::sweep::{progress_bar, shard_note};

#[derive(clap::Args, Debug)]
pub struct AnimateArgs {
    /// A built-in scene (animated ones: slender-triangle, picket-fence, small-objects,
    /// horizontal-edge, siemens-star, rounded-cube, rounded-cube-far, deep-overlap[:N]).
    pub scene: String,
    /// Frames, rendered at t = 0, step, 2·step, … (at least 2).
    #[arg(long, value_name = "N", default_value_t = 32)]
    pub frames: usize,
    /// Animation time between frames.
    #[arg(long, default_value_t = 1.0)]
    pub step: f64,
    /// Method specs, comma-separated (default as for `compare`).
    #[arg(long, value_delimiter = ',')]
    pub methods: Option<Vec<String>>,
    /// Reconstruction filter.
    #[arg(long, short, default_value = "box")]
    pub filter: Filter,
    /// Image size WxH (default: the scene's own).
    #[arg(long)]
    pub size: Option<Size>,
    /// The reference's supersampler samples per pixel.
    #[arg(long, value_name = "N", default_value_t = ReferenceOptions::DEFAULT.samples_per_pixel)]
    pub reference_samples: u32,
    #[command(flatten)]
    pub run: RunArgs,
    /// No progress bar (it is also hidden when stderr is not a terminal).
    #[arg(long, short)]
    pub quiet: bool,
    /// Output folder (default animate-SCENE).
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
}

pub fn run(args: AnimateArgs) -> Result<(), Box<dyn std::error::Error>> {
    let source = SceneSource::parse(&args.scene)?;
    if args.frames < 2 {
        return Err("--frames must be at least 2".into());
    }
    let last = args.step * (args.frames - 1) as f64;
    if !(args.step.is_finite() && last.abs() <= MAX_TIME) {
        return Err(format!(
            "--step {} over {} frames: the times must be finite and at most {MAX_TIME:e} in magnitude",
            args.step, args.frames
        )
        .into());
    }
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("animate-{}", source.name())));
    check_output_folder(&dir)?;
    let options = AnimateOptions {
        methods: methods_or_default(&args.methods)?,
        filter: args.filter,
        frames: args.frames,
        step: args.step,
        size: args.size.map(|Size(w, h)| (w, h)),
        reference_samples: args.reference_samples,
    };
    if let Some(why) = still_scene(&source, options.size, args.step, args.frames)? {
        eprintln!(
            "warning: {} {why}: every frame is the same image, so flicker, crawl and temporal \
             error are zero by construction (the animated built-in scenes are named in \
             `prefilter animate --help`)",
            source.name()
        );
    }
    let control = args.run.control();
    let progress = progress_bar(args.quiet);
    let (anim, rendered, written) = match animate_in(&dir, &source, &options, control, &progress)? {
        RunOutcome::NothingToDo { rows } => {
            println!(
                "nothing to do: the {rows} frames of shard {} are all in {}",
                control.shard,
                dir.display()
            );
            return Ok(());
        }
        RunOutcome::Ran {
            measured,
            result,
            written,
        } => (result, measured, written),
    };
    progress.finish_and_clear();
    for t in &anim.tracks {
        let s = &t.summary;
        println!(
            "{:24} mean error {:.3e}  flicker max {:.3e} (vs reference {:.3e})  temporal error mean {:.3e}{}",
            prefilter::lab::short_spec(&t.spec),
            s.mean_error,
            s.max_flicker,
            s.max_flicker_vs_reference,
            s.mean_temporal_error,
            s.max_abs_crawl
                .map_or(String::new(), |c| format!("  crawl max {c:.3} px"))
        );
    }
    println!(
        "{rendered} frames rendered{} -> {} files in {}",
        shard_note(control.shard),
        written.len(),
        dir.display()
    );
    Ok(())
}

/// Why the frames of `source` cannot differ, if they cannot: a glTF file is rendered without
/// animation, and a built-in scene whose first, second and last frames are the same scene is
/// still.
fn still_scene(
    source: &SceneSource,
    size: Option<(u32, u32)>,
    step: f64,
    frames: usize,
) -> Result<Option<&'static str>, Box<dyn std::error::Error>> {
    if matches!(source, SceneSource::Gltf(_)) {
        return Ok(Some("is a glTF file, rendered without animation"));
    }
    let options = LoadOptions::default();
    let at = |t: f64| -> Result<String, Box<dyn std::error::Error>> {
        Ok(format!("{:?}", source.load(size, t, &options)?))
    };
    let first = at(0.0)?;
    let last = step * (frames - 1) as f64;
    let still = at(step)? == first && at(last)? == first;
    Ok(still.then_some("is a still scene"))
}
