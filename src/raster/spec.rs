//! Method specs: the text form of a [`Method`] with its knobs, used by `--method`, `--methods`
//! and sweep grids, e.g. `point`, `supersample/jittered:8/weights=pattern`, `scanline/64`,
//! `records/k=4/mask=64/depth=center`, `priority/adjacency`, `reference/samples=1024`.
//!
//! Grammar: `NAME` then `/`-separated options, each `key=value` or a bare value for the
//! method's main knob. [`Method::spec`] prints the canonical spec, which parses back to the
//! same method.

use std::str::FromStr;

use super::Method;
use super::priority::PriorityOptions;
use super::records::RecordsOptions;
use super::reference::ReferenceOptions;
use super::scanline::ScanlineOptions;
use super::supersample::{DownFilter, SamplePattern, SupersampleOptions};

/// A method spec that does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("method `{spec}`: {reason}")]
pub struct SpecError {
    pub spec: String,
    pub reason: String,
}

/// The method names, for help texts.
pub const METHOD_NAMES: &str = "point, supersample, records, priority, scanline, reference";

/// `on`/`off` (also `true`/`false`).
fn parse_switch(spec: &str, key: &str, v: &str) -> Result<bool, SpecError> {
    match v {
        "on" | "true" => Ok(true),
        "off" | "false" => Ok(false),
        _ => Err(SpecError {
            spec: spec.to_string(),
            reason: format!("{key}: expected on or off, not `{v}`"),
        }),
    }
}

fn switch(on: bool) -> &'static str {
    if on { "on" } else { "off" }
}

fn parse_value<T: FromStr>(spec: &str, key: &str, v: &str) -> Result<T, SpecError>
where
    T::Err: std::fmt::Display,
{
    v.parse().map_err(|e: T::Err| SpecError {
        spec: spec.to_string(),
        reason: format!("{key}: {e}"),
    })
}

impl FromStr for Method {
    type Err = SpecError;

    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        let mut parts = spec.split('/');
        let name = parts.next().unwrap_or_default();
        let err = |reason: String| SpecError {
            spec: spec.to_string(),
            reason,
        };
        let options: Vec<(Option<&str>, &str)> = parts
            .map(|p| match p.split_once('=') {
                Some((k, v)) => (Some(k), v),
                None => (None, p),
            })
            .collect();
        let unknown = |key: Option<&str>, value: &str| {
            err(match key {
                Some(k) => format!("unknown option `{k}`"),
                None => format!("unexpected `{value}`"),
            })
        };
        match name {
            "point" => match options.first() {
                None => Ok(Method::Point),
                Some(&(k, v)) => Err(unknown(k, v)),
            },
            "supersample" => {
                let mut o = SupersampleOptions::DEFAULT;
                for (k, v) in options {
                    match k {
                        None | Some("pattern") => {
                            o.pattern = match v.parse::<u32>() {
                                Ok(n) => SamplePattern::Grid(n),
                                Err(_) => parse_value(spec, "pattern", v)?,
                            };
                            if matches!(o.pattern, SamplePattern::Grid3 | SamplePattern::Binomial5)
                            {
                                o.weights = DownFilter::Pattern;
                            }
                        }
                        Some("weights") => o.weights = parse_value(spec, "weights", v)?,
                        _ => return Err(unknown(k, v)),
                    }
                }
                Ok(Method::Supersample(o))
            }
            "scanline" => {
                let mut o = ScanlineOptions::DEFAULT;
                for (k, v) in options {
                    match k {
                        None | Some("n") => {
                            o.subscanlines = parse_value(spec, "sub-scanlines", v)?;
                            if o.subscanlines == 0 {
                                return Err(err("sub-scanlines must be at least 1".into()));
                            }
                        }
                        _ => return Err(unknown(k, v)),
                    }
                }
                Ok(Method::Scanline(o))
            }
            "records" => {
                let mut o = RecordsOptions::DEFAULT;
                for (k, v) in options {
                    match k {
                        Some("k") => {
                            o.k = parse_value(spec, "k", v)?;
                            if o.k == 0 || o.k > 255 {
                                return Err(err("k must be between 1 and 255".into()));
                            }
                        }
                        Some("mask") => {
                            o.mask_bits = parse_value(spec, "mask", v)?;
                            crate::coverage::MaskCoverage::new(
                                crate::filter::Filter::Box,
                                o.mask_bits,
                            )
                            .map_err(|e| err(e.to_string()))?;
                        }
                        Some("depth") => o.depth = parse_value(spec, "depth", v)?,
                        Some("coverage") => o.coverage = parse_value(spec, "coverage", v)?,
                        Some("tagging") => o.tagging = parse_switch(spec, "tagging", v)?,
                        Some("settle") => o.settle = parse_switch(spec, "settle", v)?,
                        Some("small") => o.tags.small_area = parse_value(spec, "small", v)?,
                        Some("thin") => o.tags.thin_width = parse_value(spec, "thin", v)?,
                        Some("intersections") => {
                            o.tags.intersections = parse_switch(spec, "intersections", v)?
                        }
                        Some("resolve") => o.resolve = parse_value(spec, "resolve", v)?,
                        Some("budget") => o.budget = parse_value(spec, "budget", v)?,
                        _ => return Err(unknown(k, v)),
                    }
                }
                Ok(Method::Records(o))
            }
            "priority" => {
                let mut o = PriorityOptions::DEFAULT;
                for (k, v) in options {
                    match (k, v) {
                        (None, "adjacency") => o.adjacency = true,
                        (Some("adjacency"), _) => o.adjacency = parse_switch(spec, "adjacency", v)?,
                        (Some("coverage"), _) => o.coverage = parse_value(spec, "coverage", v)?,
                        _ => return Err(unknown(k, v)),
                    }
                }
                Ok(Method::Priority(o))
            }
            "reference" => {
                let mut o = ReferenceOptions::DEFAULT;
                for (k, v) in options {
                    match k {
                        None | Some("mode") => o = o.with_mode(parse_value(spec, "mode", v)?),
                        Some("samples") => {
                            o = o.with_samples_per_pixel(parse_value(spec, "samples", v)?)
                        }
                        Some("replicas") => o = o.with_replicas(parse_value(spec, "replicas", v)?),
                        _ => return Err(unknown(k, v)),
                    }
                }
                Ok(Method::Reference(o))
            }
            _ => Err(err(format!(
                "unknown method (expected one of: {METHOD_NAMES})"
            ))),
        }
    }
}

impl Method {
    /// The canonical spec; `spec().parse()` gives back this method.
    pub fn spec(&self) -> String {
        match self {
            Method::Point => "point".into(),
            Method::Supersample(o) => format!("supersample/{}/weights={}", o.pattern, o.weights),
            Method::Scanline(o) => format!("scanline/{}", o.subscanlines),
            Method::Records(o) => format!(
                "records/k={}/mask={}/depth={}/coverage={}/tagging={}/settle={}/small={}/thin={}/intersections={}/resolve={}/budget={}",
                o.k,
                o.mask_bits,
                o.depth,
                o.coverage,
                switch(o.tagging),
                switch(o.settle),
                o.tags.small_area,
                o.tags.thin_width,
                switch(o.tags.intersections),
                o.resolve,
                o.budget
            ),
            Method::Priority(o) => format!(
                "priority/adjacency={}/coverage={}",
                switch(o.adjacency),
                o.coverage
            ),
            Method::Reference(o) => format!(
                "reference/mode={}/samples={}/replicas={}",
                o.mode, o.samples_per_pixel, o.replicas
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_round_trip() {
        for s in [
            "point",
            "supersample",
            "supersample/8",
            "supersample/jittered:4/weights=pattern",
            "supersample/grid3",
            "supersample/rotated-grid",
            "scanline/64",
            "reference",
            "reference/exact/samples=256",
            "records",
            "records/k=2/mask=64/depth=center/coverage=table:64:4/tagging=off",
            "records/settle=off",
            "records/resolve=masks",
            "records/resolve=geometry/budget=16",
            "priority",
            "priority/adjacency",
        ] {
            let m: Method = s.parse().unwrap();
            assert_eq!(m.spec().parse::<Method>().unwrap(), m, "{s}");
        }
        assert_eq!(
            "supersample/8".parse::<Method>().unwrap(),
            Method::Supersample(SupersampleOptions {
                pattern: SamplePattern::Grid(8),
                ..SupersampleOptions::DEFAULT
            })
        );
    }

    #[test]
    fn bad_specs_say_why() {
        for (s, why) in [
            ("pointy", "unknown method"),
            ("point/3", "unexpected `3`"),
            ("scanline/0", "at least 1"),
            ("supersample/hex", "pattern"),
            ("scanline/k=2", "unknown option `k`"),
        ] {
            let e = s.parse::<Method>().unwrap_err().to_string();
            assert!(e.contains(why), "{s}: {e}");
        }
    }
}
