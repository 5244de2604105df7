//! Subcommands and the argument types they share.

mod args;
mod render;
mod scenes;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Anti-aliased rasterization after F. C. Crow (1977): render, compare and measure methods.
#[derive(Parser, Debug)]
#[command(name = "prefilter", version, about, long_about = None)]
struct Cli {
    /// Worker threads for the parallel methods (default: all cores). Images do not depend
    /// on it.
    #[arg(long, global = true, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    threads: Option<u32>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene with one method and write the image (PNG sRGB or EXR linear).
    Render(render::RenderArgs),
    /// List the built-in scenes.
    Scenes,
}

/// Parses the command line and runs the subcommand; errors are printed and exit non-zero.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    if let Some(n) = cli.threads
        && let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build_global()
    {
        eprintln!("error: --threads {n}: {e}");
        return ExitCode::FAILURE;
    }
    let result = match cli.command {
        Command::Render(args) => render::run(args),
        Command::Scenes => scenes::run(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
