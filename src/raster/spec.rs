//! Method specs: the text form of a [`Method`] with its knobs, used by `--method`, `--methods`
//! and sweep grids, e.g. `point`, `supersample/jittered:8/weights=pattern`, `scanline/64`,
//! `records/k=4/mask=64/depth=center`, `priority/adjacency`, `wboit`, `reference/samples=1024`.
//!
//! Grammar: `NAME` then `/`-separated options, each `key=value` or a bare value for the
//! method's main knob; a knob given twice is refused. [`Method::spec`] prints the canonical
//! spec, which parses back to the same method.
//!
//! Every numeric knob has a documented range (the constants below, also in the README's
//! methods table); [`Method::check`] refuses values outside it, and both the parser and
//! [`Method::render`] call it, so a bad knob is an error before anything is drawn.

use std::ops::RangeInclusive;
use std::str::FromStr;

use super::Method;
use super::priority::PriorityOptions;
use super::records::RecordsOptions;
use super::reference::ReferenceOptions;
use super::scanline::ScanlineOptions;
use super::supersample::{DownFilter, MAX_GRID, SamplePattern, SupersampleOptions};
use super::wboit::WboitOptions;
use crate::coverage::CoverageMode;

/// `N` of `supersample/grid:N` and `jittered:N`.
pub const GRID_RANGE: RangeInclusive<u32> = 1..=MAX_GRID;
/// Sub-scanlines per pixel row of `scanline/N` (time grows linearly with `N`).
pub const SUBSCANLINES_RANGE: RangeInclusive<u32> = 1..=1024;
/// Fragments kept exactly per record, `records/k=K`.
pub const K_RANGE: RangeInclusive<usize> = 1..=255;
/// Sub-sample mask bits `B` of `records/mask=B` and of `coverage=mask:B`: a power of two in
/// this range (a nearly square lattice of `2^⌊b/2⌋ × 2^⌈b/2⌉` samples).
pub const MASK_BITS_RANGE: RangeInclusive<u32> = 4..=4096;
/// The small-polygon area threshold `records/small=A`, px².
pub const SMALL_AREA_RANGE: RangeInclusive<f64> = 0.0..=65536.0;
/// The thin-polygon width threshold `records/thin=W`, px.
pub const THIN_WIDTH_RANGE: RangeInclusive<f64> = 0.0..=256.0;
/// The gradient-crease threshold `records/crease=G`, colour per pixel (`inf`: none).
pub const CREASE_RANGE: RangeInclusive<f64> = 0.0..=f64::INFINITY;
/// Pieces per record of the geometric resolve, `records/budget=P`.
pub const BUDGET_RANGE: RangeInclusive<u32> = 1..=65536;
/// The reference supersampler's samples per pixel per replica, `reference/samples=S`.
pub const REFERENCE_SAMPLES_RANGE: RangeInclusive<u32> = 1..=65536;
/// The reference supersampler's replicas, `reference/replicas=R` (two at least, for the
/// standard error).
pub const REPLICAS_RANGE: RangeInclusive<u32> = 2..=64;
/// Visible pieces per pixel the reference's exact path keeps (`ReferenceOptions::max_pieces`).
pub const MAX_PIECES_RANGE: RangeInclusive<u32> = 1..=1 << 20;

/// A method spec that does not parse, or names a knob outside its range.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("method `{spec}`: {reason}")]
pub struct SpecError {
    pub spec: String,
    pub reason: String,
}

/// A knob outside its documented range.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{method}: {knob} = {value} is out of range (allowed: {allowed})")]
pub struct KnobError {
    /// The method's name, e.g. `records`.
    pub method: &'static str,
    /// The knob as the spec writes it, e.g. `k`.
    pub knob: &'static str,
    /// The value given.
    pub value: String,
    /// The documented range.
    pub allowed: String,
}

/// The method names, for help texts.
pub const METHOD_NAMES: &str = "point, supersample, records, priority, wboit, scanline, reference";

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

/// Refuses `value` outside `range` (NaN is outside every range).
fn within<T: PartialOrd + std::fmt::Debug>(
    method: &'static str,
    knob: &'static str,
    value: T,
    range: &RangeInclusive<T>,
) -> Result<(), KnobError> {
    if range.contains(&value) {
        return Ok(());
    }
    Err(KnobError {
        method,
        knob,
        value: format!("{value:?}"),
        allowed: format!("{:?} to {:?}", range.start(), range.end()),
    })
}

/// Refuses mask bits that are not a power of two in [`MASK_BITS_RANGE`].
fn mask_bits(method: &'static str, knob: &'static str, bits: u32) -> Result<(), KnobError> {
    if MASK_BITS_RANGE.contains(&bits) && bits.is_power_of_two() {
        return Ok(());
    }
    Err(KnobError {
        method,
        knob,
        value: bits.to_string(),
        allowed: format!(
            "a power of two from {} to {}",
            MASK_BITS_RANGE.start(),
            MASK_BITS_RANGE.end()
        ),
    })
}

/// Refuses a coverage evaluator whose parameters are out of range.
fn coverage(method: &'static str, mode: CoverageMode) -> Result<(), KnobError> {
    match mode {
        CoverageMode::Mask { bits } => mask_bits(method, "coverage=mask", bits),
        _ => mode.validate().map(|_| ()).map_err(|e| KnobError {
            method,
            knob: "coverage",
            value: mode.to_string(),
            allowed: e.to_string(),
        }),
    }
}

impl Method {
    /// Checks every knob against its documented range (the `*_RANGE` constants of this
    /// module); [`Method::render`] calls it first.
    pub fn check(&self) -> Result<(), KnobError> {
        match self {
            Method::Point => Ok(()),
            Method::Supersample(o) => match o.pattern {
                SamplePattern::Grid(n) => within("supersample", "grid", n, &GRID_RANGE),
                SamplePattern::Jittered(n) => within("supersample", "jittered", n, &GRID_RANGE),
                _ => Ok(()),
            },
            Method::Scanline(o) => within("scanline", "n", o.subscanlines, &SUBSCANLINES_RANGE),
            Method::Records(o) => {
                within("records", "k", o.k, &K_RANGE)?;
                mask_bits("records", "mask", o.mask_bits)?;
                coverage("records", o.coverage)?;
                within("records", "small", o.tags.small_area, &SMALL_AREA_RANGE)?;
                within("records", "thin", o.tags.thin_width, &THIN_WIDTH_RANGE)?;
                within("records", "crease", o.tags.crease, &CREASE_RANGE)?;
                within("records", "budget", o.budget, &BUDGET_RANGE)
            }
            Method::Priority(o) => coverage("priority", o.coverage),
            Method::Wboit(o) => coverage("wboit", o.coverage),
            Method::Reference(o) => {
                let samples = o.samples_per_pixel;
                within("reference", "samples", samples, &REFERENCE_SAMPLES_RANGE)?;
                within("reference", "replicas", o.replicas, &REPLICAS_RANGE)?;
                within("reference", "max_pieces", o.max_pieces, &MAX_PIECES_RANGE)
            }
        }
    }
}

impl FromStr for Method {
    type Err = SpecError;

    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        let method = parse(spec)?;
        method.check().map_err(|e| SpecError {
            spec: spec.to_string(),
            reason: format!(
                "{} = {} is out of range (allowed: {})",
                e.knob, e.value, e.allowed
            ),
        })?;
        Ok(method)
    }
}

/// The main knob of each method: what a bare value sets.
fn main_knob(method: &str) -> &'static str {
    match method {
        "supersample" => "pattern",
        "scanline" => "n",
        "priority" => "adjacency",
        "reference" => "mode",
        _ => "",
    }
}

/// Parses the grammar; ranges are [`Method::check`]'s.
fn parse(spec: &str) -> Result<Method, SpecError> {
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
    for (i, (k, _)) in options.iter().enumerate() {
        let key = k.unwrap_or(main_knob(name));
        if options[..i]
            .iter()
            .any(|(earlier, _)| earlier.unwrap_or(main_knob(name)) == key)
        {
            return Err(err(format!("`{key}` is given twice")));
        }
    }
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
                        if matches!(o.pattern, SamplePattern::Grid3 | SamplePattern::Binomial5) {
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
                    None | Some("n") => o.subscanlines = parse_value(spec, "sub-scanlines", v)?,
                    _ => return Err(unknown(k, v)),
                }
            }
            Ok(Method::Scanline(o))
        }
        "records" => {
            let mut o = RecordsOptions::DEFAULT;
            for (k, v) in options {
                match k {
                    Some("k") => o.k = parse_value(spec, "k", v)?,
                    Some("mask") => o.mask_bits = parse_value(spec, "mask", v)?,
                    Some("depth") => o.depth = parse_value(spec, "depth", v)?,
                    Some("coverage") => o.coverage = parse_value(spec, "coverage", v)?,
                    Some("tagging") => o.tagging = parse_switch(spec, "tagging", v)?,
                    Some("settle") => o.settle = parse_switch(spec, "settle", v)?,
                    Some("small") => o.tags.small_area = parse_value(spec, "small", v)?,
                    Some("thin") => o.tags.thin_width = parse_value(spec, "thin", v)?,
                    Some("intersections") => {
                        o.tags.intersections = parse_switch(spec, "intersections", v)?
                    }
                    Some("crease") => o.tags.crease = parse_value(spec, "crease", v)?,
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
        "wboit" => {
            let mut o = WboitOptions::DEFAULT;
            for (k, v) in options {
                match k {
                    Some("coverage") => o.coverage = parse_value(spec, "coverage", v)?,
                    _ => return Err(unknown(k, v)),
                }
            }
            Ok(Method::Wboit(o))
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

impl Method {
    /// The canonical spec; `spec().parse()` gives back this method.
    pub fn spec(&self) -> String {
        match self {
            Method::Point => "point".into(),
            Method::Supersample(o) => format!("supersample/{}/weights={}", o.pattern, o.weights),
            Method::Scanline(o) => format!("scanline/{}", o.subscanlines),
            Method::Records(o) => format!(
                "records/k={}/mask={}/depth={}/coverage={}/tagging={}/settle={}/small={}/thin={}/intersections={}/crease={}/resolve={}/budget={}",
                o.k,
                o.mask_bits,
                o.depth,
                o.coverage,
                switch(o.tagging),
                switch(o.settle),
                o.tags.small_area,
                o.tags.thin_width,
                switch(o.tags.intersections),
                o.tags.crease,
                o.resolve,
                o.budget
            ),
            Method::Priority(o) => format!(
                "priority/adjacency={}/coverage={}",
                switch(o.adjacency),
                o.coverage
            ),
            Method::Wboit(o) => format!("wboit/coverage={}", o.coverage),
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
            "records/crease=0.001",
            "priority",
            "priority/adjacency",
            "wboit",
            "wboit/coverage=table:64:4",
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
            ("scanline/0", "n = 0 is out of range"),
            ("supersample/hex", "pattern"),
            ("scanline/k=2", "unknown option `k`"),
            (
                "scanline/4294967295",
                "n = 4294967295 is out of range (allowed: 1 to 1024)",
            ),
            ("records/k=8/k=9", "`k` is given twice"),
            ("scanline/16/n=8", "`n` is given twice"),
            ("records/k=0", "k = 0 is out of range"),
            ("records/k=256", "k = 256 is out of range"),
            ("records/mask=3", "a power of two from 4 to 4096"),
            ("records/mask=8192", "mask = 8192"),
            ("records/coverage=mask:3", "coverage=mask = 3"),
            ("records/small=NaN", "small = NaN"),
            ("records/small=-1", "small = -1"),
            ("records/small=1e300", "small = 1e300"),
            ("records/thin=NaN", "thin = NaN"),
            ("records/thin=inf", "thin = inf"),
            ("records/crease=NaN", "crease = NaN"),
            ("records/crease=-1", "crease = -1"),
            ("records/budget=0", "budget = 0"),
            ("reference/samples=0", "samples = 0"),
            ("reference/samples=4294967295", "samples = 4294967295"),
            ("reference/replicas=0", "replicas = 0"),
            (
                "reference/replicas=1",
                "replicas = 1 is out of range (allowed: 2 to 64)",
            ),
            ("supersample/grid:65", "pattern"),
            ("priority/coverage=table:1", "coverage"),
        ] {
            let e = s.parse::<Method>().unwrap_err().to_string();
            assert!(e.contains(why), "{s}: {e}");
        }
    }
}
