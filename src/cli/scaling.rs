//! `prefilter scaling`: time and bytes per pixel against triangle count and resolution, per
//! method, with the fitted growth exponents — tables, CSV, JSON, markdown and log–log charts.
//! See [`prefilter::lab::scaling`].

use std::path::PathBuf;
use std::str::FromStr;

use prefilter::filter::Filter;
use prefilter::lab::manifest::RunOutcome;
use prefilter::lab::scaling::{self, DEFAULT_SCALING_METHODS, ScalingOptions};
use prefilter::output::check_output_folder;
use prefilter::raster::Method;
use prefilter::scene::patterns::bench::FieldSurface;

use super::args::Size;
use super::merge::RunArgs;
use super::sweep::{progress_bar, shard_note};

/// A triangle count: a whole number, optionally with a `k` (thousand) or `M` (million)
/// suffix (`1000`, `4k`, `2.5k`, `1M`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Count(pub u64);

impl FromStr for Count {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        let (digits, scale) = match t.strip_suffix(['k', 'K']) {
            Some(d) => (d, 1e3),
            None => match t.strip_suffix('M') {
                Some(d) => (d, 1e6),
                None => (t, 1.0),
            },
        };
        digits
            .parse::<f64>()
            .ok()
            .map(|v| (v * scale).round())
            .filter(|v| v.is_finite() && *v >= 1.0 && *v <= 1e9)
            .map(|v| Count(v as u64))
            .ok_or_else(|| {
                format!(
                    "triangle count `{s}` is not a whole number from 1 to 1e9 (e.g. 4000, 4k, 1M)"
                )
            })
    }
}

/// The height field's shading.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Surface {
    /// `mesh-field`: smooth, on shared vertices.
    Smooth,
    /// `faceted-field`: one colour per face, every edge a crease.
    Faceted,
}

/// Which studies to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Studies {
    Both,
    Triangles,
    Resolution,
}

#[derive(clap::Args, Debug)]
pub struct ScalingArgs {
    /// Method specs, comma-separated (default: point, supersample/grid:4, records, priority;
    /// scanline takes seconds per render on the largest meshes: add it here).
    #[arg(long, value_delimiter = ',')]
    pub methods: Option<Vec<String>>,
    /// Triangle counts of the triangles study, comma-separated (`1k,4k,1M`; default 1k, 4k,
    /// 16k, 64k, 256k, 1M).
    #[arg(long, value_delimiter = ',')]
    pub triangles: Option<Vec<Count>>,
    /// Image size WxH of the triangles study (default 1920x1080).
    #[arg(long, value_name = "WxH")]
    pub triangles_size: Option<Size>,
    /// Image sizes of the resolution study, comma-separated WxH (default 256x256, 512x512,
    /// 1024x1024, 1920x1080, 3840x2160).
    #[arg(long, value_delimiter = ',', value_name = "WxH,...")]
    pub sizes: Option<Vec<Size>>,
    /// Triangles per pixel of the resolution study (default mesh-field's, about 0.0965).
    #[arg(long)]
    pub density: Option<f64>,
    /// The height field: smooth (mesh-field) or faceted (faceted-field).
    #[arg(long, value_enum, default_value_t = Surface::Smooth)]
    pub surface: Surface,
    /// Which studies to run.
    #[arg(long, value_enum, default_value_t = Studies::Both)]
    pub study: Studies,
    /// Timed renders per measurement; the median is reported (default 3, quick 1).
    #[arg(long, value_name = "N")]
    pub repeats: Option<usize>,
    /// Reconstruction filter.
    #[arg(long, short, default_value = "box")]
    pub filter: Filter,
    /// Small counts and sizes, one render each: seconds instead of minutes. Explicit options
    /// override it.
    #[arg(long)]
    pub quick: bool,
    #[command(flatten)]
    pub run: RunArgs,
    /// No progress bar (it is also hidden when stderr is not a terminal).
    #[arg(long, short)]
    pub quiet: bool,
    /// Output folder.
    #[arg(
        short,
        long = "out",
        visible_alias = "output",
        value_name = "DIR",
        default_value = "scaling"
    )]
    pub out: PathBuf,
}

/// The study the arguments ask for.
fn options(args: &ScalingArgs) -> Result<ScalingOptions, Box<dyn std::error::Error>> {
    let methods: Vec<Method> = match &args.methods {
        Some(list) => list
            .iter()
            .map(|s| s.trim().parse())
            .collect::<Result<_, _>>()?,
        None => DEFAULT_SCALING_METHODS
            .iter()
            .map(|s| s.parse())
            .collect::<Result<_, _>>()?,
    };
    let mut o = if args.quick {
        ScalingOptions::quick(methods)
    } else {
        ScalingOptions::full(methods)
    };
    o.filter = args.filter;
    o.surface = match args.surface {
        Surface::Smooth => FieldSurface::Smooth,
        Surface::Faceted => FieldSurface::Faceted,
    };
    if let Some(t) = &args.triangles {
        o.triangles = t.iter().map(|c| c.0).collect();
    }
    if let Some(Size(w, h)) = args.triangles_size {
        o.triangles_size = (w, h);
    }
    if let Some(s) = &args.sizes {
        o.sizes = s.iter().map(|&Size(w, h)| (w, h)).collect();
    }
    if let Some(d) = args.density {
        o.density = d;
    }
    if let Some(r) = args.repeats {
        o.repeats = r.max(1);
    }
    match args.study {
        Studies::Both => {}
        Studies::Triangles => o.sizes.clear(),
        Studies::Resolution => o.triangles.clear(),
    }
    Ok(o)
}

pub fn run(args: ScalingArgs) -> Result<(), Box<dyn std::error::Error>> {
    let options = options(&args)?;
    check_output_folder(&args.out)?;
    let control = args.run.control();
    let progress = progress_bar(args.quiet);
    match scaling::run_in(&args.out, &options, control, &progress)? {
        RunOutcome::NothingToDo { rows } => println!(
            "nothing to do: the {rows} measurements of shard {} are all in {}",
            control.shard,
            args.out.display()
        ),
        RunOutcome::Ran {
            measured,
            result,
            written,
        } => {
            progress.finish_and_clear();
            print!("{}", result.table());
            println!(
                "{measured} measured{} -> {} files in {} (scaling.md there)",
                shard_note(control.shard),
                written.len(),
                args.out.display()
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_parse_with_suffixes() {
        assert_eq!("1000".parse::<Count>(), Ok(Count(1000)));
        assert_eq!("4k".parse::<Count>(), Ok(Count(4000)));
        assert_eq!("2.5K".parse::<Count>(), Ok(Count(2500)));
        assert_eq!(" 1M".parse::<Count>(), Ok(Count(1_000_000)));
        for bad in ["", "k", "0", "-3", "1m", "1e12", "NaN"] {
            assert!(bad.parse::<Count>().is_err(), "{bad}");
        }
    }
}
