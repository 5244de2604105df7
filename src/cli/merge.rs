//! The flags of a sharded lab run (`--shard I/N`, `--resume`, shared by `sweep`, `animate`
//! and `scaling`) and `prefilter merge DIR... -o OUT`, which joins shard folders. See
//! [`prefilter::lab::merge`].

use std::path::PathBuf;

use prefilter::lab::manifest::RunControl;
use prefilter::lab::shard::Shard;

/// How a lab run is split and resumed.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct RunArgs {
    /// Run slice I of N (1-based) of the measurements, chosen by a stable hash of (scene,
    /// filter, method, frame); the folder gets that shard's rows, to be joined by `merge`.
    #[arg(long, value_name = "I/N", default_value = "1/1")]
    pub shard: Shard,
    /// Keep the measurements already in the output folder (rows.jsonl) and run only the
    /// others; "nothing to do" when every one is there.
    #[arg(long)]
    pub resume: bool,
}

impl RunArgs {
    pub fn control(&self) -> RunControl {
        RunControl {
            shard: self.shard,
            resume: self.resume,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Shard folders of one sweep, animate or scaling run (every shard once).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Output folder.
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
}

pub fn run(args: MergeArgs) -> Result<(), Box<dyn std::error::Error>> {
    let report = prefilter::lab::merge::merge(&args.dirs, &args.output)?;
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "merged {} shard(s) of a {} run: {} rows -> {} files in {}",
        report.shards,
        report.kind.name(),
        report.rows,
        report.written.len(),
        args.output.display()
    );
    Ok(())
}
