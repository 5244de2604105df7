//! Subcommands and the argument types they share.

mod animate;
mod args;
mod compare;
mod merge;
mod render;
mod scaling;
mod scenes;
mod sweep;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Anti-aliased rasterization after F. C. Crow (1977): render, compare and measure methods.
#[derive(Parser, Debug)]
#[command(name = "prefilter", version, about, long_about = None)]
struct Cli {
    /// Worker threads for the parallel methods (default: all cores; at most 8 per core).
    /// Images do not depend on it.
    #[arg(long, global = true, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    threads: Option<u32>,
    /// Memory a render may need, e.g. 8G (K, M, G, T: powers of 1024); a render whose
    /// image-sized buffers would need more is refused before it starts. Default: the
    /// physical memory or the process's limit, whichever is less.
    #[arg(long, global = true, value_name = "BYTES", value_parser = args::parse_bytes)]
    memory_limit: Option<u64>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene with one method and write the image (PNG sRGB or EXR linear).
    Render(render::RenderArgs),
    /// List the built-in scenes.
    Scenes,
    /// Render a scene with several methods and the reference: table, CSV, JSON, contact sheet.
    Compare(compare::CompareArgs),
    /// Methods × knobs × scenes × filters against the reference: CSV, JSON, Pareto charts.
    Sweep(sweep::SweepArgs),
    /// Frames over time per method: GIFs beside the reference and temporal figures.
    Animate(animate::AnimateArgs),
    /// Every method on every failure scene: one contact sheet and a markdown report.
    Gallery(sweep::GalleryArgs),
    /// Time and bytes per pixel against triangle count and resolution, with growth exponents.
    Scaling(scaling::ScalingArgs),
    /// Join the shard folders of one sweep, animate or scaling run (`--shard I/N`) into one.
    Merge(merge::MergeArgs),
}

/// `n` and the noun, plural unless `n` is 1: "1 scene", "3 scenes".
fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// `--threads` may ask for up to this many threads per core (more only wait for each other).
const THREADS_PER_CORE: usize = 8;

/// The most threads `--threads` accepts on `cores` cores (at least [`THREADS_PER_CORE`]).
fn max_threads(cores: usize) -> usize {
    THREADS_PER_CORE * cores.max(1)
}

/// Parses the command line and runs the subcommand; errors are printed and exit non-zero.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    prefilter::raster::memory::set_memory_limit(cli.memory_limit);
    if let Some(n) = cli.threads {
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let most = max_threads(cores);
        if n as usize > most {
            eprintln!(
                "error: --threads {n}: more than {most} ({THREADS_PER_CORE} per core on {cores} cores)"
            );
            return ExitCode::FAILURE;
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build_global()
        {
            eprintln!("error: --threads {n}: {e}");
            return ExitCode::FAILURE;
        }
    }
    let result = match cli.command {
        Command::Render(args) => render::run(args),
        Command::Scenes => scenes::run(),
        Command::Compare(args) => compare::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Animate(args) => animate::run(args),
        Command::Gallery(args) => sweep::run_gallery(args),
        Command::Scaling(args) => scaling::run(args),
        Command::Merge(args) => merge::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
