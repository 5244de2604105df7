//! `prefilter sweep` (methods × knobs × scenes × filters: CSV, JSON, charts, README.md,
//! choosing-a-method.md) and `prefilter gallery` (every method on every failure scene). See
//! [`prefilter::lab::sweep`] and [`prefilter::lab::gallery`].

use std::io::IsTerminal;
use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use prefilter::filter::Filter;
use prefilter::lab::gallery::{DEFAULT_GALLERY_SIZE, GalleryOptions, gallery};
use prefilter::lab::manifest::RunOutcome;
use prefilter::lab::sweep::{
    DEFAULT_FILTERS, DEFAULT_GRID, DEFAULT_REPEATS, DEFAULT_SIZE, SweepOptions, default_scenes,
    parse_grid,
};
use prefilter::lab::{self, LabError};
use prefilter::output::check_output_folder;
use prefilter::raster::Method;
use prefilter::raster::reference::ReferenceOptions;

use super::args::Size;
use super::compare::methods_or_default;
use super::count;
use super::merge::RunArgs;

#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Scenes, comma-separated: built-in names or glTF files (default: every built-in scene).
    #[arg(long, value_delimiter = ',')]
    pub scenes: Option<Vec<String>>,
    /// Method specs, comma-separated (instead of a grid; every spec must parse).
    #[arg(long, value_delimiter = ',', conflicts_with = "grid")]
    pub methods: Option<Vec<String>>,
    /// Grid file: one method spec per line (# comments), or a JSON list of specs, or
    /// {"methods": [...]}. Specs that do not parse are skipped with a warning. Default: the
    /// built-in grid (`--print-grid` shows it).
    #[arg(long, value_name = "FILE")]
    pub grid: Option<PathBuf>,
    /// Print the default grid (a valid grid file) and exit.
    #[arg(long)]
    pub print_grid: bool,
    /// Filters, comma-separated (default: box,tent2).
    #[arg(long, value_delimiter = ',')]
    pub filters: Option<Vec<Filter>>,
    /// Image size WxH (default 128x128).
    #[arg(long)]
    pub size: Option<Size>,
    /// Timed renders per measurement (median and spread reported).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_REPEATS)]
    pub repeats: usize,
    /// The reference's supersampler samples per pixel.
    #[arg(long, value_name = "N", default_value_t = ReferenceOptions::DEFAULT.samples_per_pixel)]
    pub reference_samples: u32,
    #[command(flatten)]
    pub run: RunArgs,
    /// No progress bar (it is also hidden when stderr is not a terminal).
    #[arg(long, short)]
    pub quiet: bool,
    /// Output folder.
    #[arg(short, long, value_name = "DIR", default_value = "sweep")]
    pub output: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct GalleryArgs {
    /// Method specs, comma-separated (default as for `compare`).
    #[arg(long, value_delimiter = ',')]
    pub methods: Option<Vec<String>>,
    /// Reconstruction filter.
    #[arg(long, short, default_value = "box")]
    pub filter: Filter,
    /// Image size WxH of every scene (default 96x96).
    #[arg(long)]
    pub size: Option<Size>,
    /// The reference's supersampler samples per pixel.
    #[arg(long, value_name = "N", default_value_t = ReferenceOptions::DEFAULT.samples_per_pixel)]
    pub reference_samples: u32,
    /// Output folder.
    #[arg(short, long, value_name = "DIR", default_value = "gallery")]
    pub output: PathBuf,
}

fn grid_methods(args: &SweepArgs) -> Result<Vec<Method>, Box<dyn std::error::Error>> {
    if let Some(list) = &args.methods {
        return Ok(list
            .iter()
            .map(|s| s.trim().parse())
            .collect::<Result<_, _>>()?);
    }
    let text = match &args.grid {
        Some(path) => std::fs::read_to_string(path).map_err(LabError::io(path))?,
        None => DEFAULT_GRID.to_string(),
    };
    let (methods, skipped) = lab::parse_methods(&parse_grid(&text)?);
    for s in skipped {
        eprintln!("warning: skipping {s}");
    }
    Ok(methods)
}

pub fn run(args: SweepArgs) -> Result<(), Box<dyn std::error::Error>> {
    if args.print_grid {
        print!("{DEFAULT_GRID}");
        return Ok(());
    }
    let methods = grid_methods(&args)?;
    if methods.is_empty() {
        return Err("no methods to sweep".into());
    }
    check_output_folder(&args.output)?;
    let Size(w, h) = args.size.unwrap_or(Size(DEFAULT_SIZE.0, DEFAULT_SIZE.1));
    let options = SweepOptions {
        scenes: args.scenes.clone().unwrap_or_else(default_scenes),
        methods,
        filters: args
            .filters
            .clone()
            .unwrap_or_else(|| DEFAULT_FILTERS.to_vec()),
        size: (w, h),
        repeats: args.repeats.max(1),
        reference_samples: args.reference_samples,
    };
    let progress = progress_bar(args.quiet);
    match lab::sweep::run_in(&args.output, &options, args.run.control(), &progress)? {
        RunOutcome::NothingToDo { rows } => println!(
            "nothing to do: the {rows} measurements of shard {} are all in {}",
            args.run.control().shard,
            args.output.display()
        ),
        RunOutcome::Ran {
            measured,
            result,
            written,
        } => {
            progress.finish_and_clear();
            println!(
                "{} ({} × {} × {}){}, {measured} new -> {} in {} (see README.md there)",
                count(result.rows.len(), "measurement"),
                count(result.scenes.len(), "scene"),
                count(result.methods.len(), "method"),
                count(result.filters.len(), "filter"),
                shard_note(args.run.control().shard),
                count(written.len(), "file"),
                args.output.display()
            );
        }
    }
    Ok(())
}

/// `, shard 2/3` for a shard, nothing for a whole run.
pub fn shard_note(shard: prefilter::lab::shard::Shard) -> String {
    if shard.is_whole() {
        String::new()
    } else {
        format!(", shard {shard}")
    }
}

/// A progress bar on stderr, hidden with `quiet` or when stderr is not a terminal; its
/// length is set by the run.
pub fn progress_bar(quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let p = ProgressBar::new(0);
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} {wide_bar} {pos}/{len} eta {eta} {msg}")
    {
        p.set_style(style);
    }
    p
}

pub fn run_gallery(args: GalleryArgs) -> Result<(), Box<dyn std::error::Error>> {
    check_output_folder(&args.output)?;
    let Size(w, h) = args
        .size
        .unwrap_or(Size(DEFAULT_GALLERY_SIZE.0, DEFAULT_GALLERY_SIZE.1));
    let options = GalleryOptions {
        methods: methods_or_default(&args.methods)?,
        filter: args.filter,
        size: (w, h),
        reference_samples: args.reference_samples,
    };
    let g = gallery(&options)?;
    let written = g.write(&args.output)?;
    for c in &g.continuity {
        println!(
            "continuity {:40} max {:8.3}  mean {:.4}  (|Δimage| per px of motion)",
            lab::short_spec(&c.spec),
            c.max_per_px,
            c.mean_per_px
        );
    }
    println!("wrote {} files to {}", written.len(), args.output.display());
    Ok(())
}
