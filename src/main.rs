//! The `prefilter` command line: parses arguments, calls the library, prints. One file per
//! subcommand under `src/cli/`.

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
