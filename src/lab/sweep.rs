//! `sweep`: methods × knob settings × scenes × filters, each rendered several times (median
//! and spread of the wall time) and measured against the reference — one reference per
//! scene × filter, rendered once and reused by every method — written as a flat CSV, a JSON
//! with every figure, charts (time vs error and memory vs error with the Pareto front, error
//! vs each knob), a `README.md` naming every chart and `choosing-a-method.md`, the Pareto
//! choices per scene (DESIGN §9; the users' "chart one against the other").
//!
//! # Grid files
//!
//! A grid chooses the method settings. Two forms:
//! - **text**: one method spec per line (`point`, `supersample/jittered:4`, `scanline/64`,
//!   `records/k=4/mask=64`, … — the grammar of `--method`); blank lines and everything after
//!   `#` are ignored;
//! - **JSON**: an array of spec strings, or an object `{"methods": [...]}`.
//!
//! Specs that do not parse are skipped with a warning (so a grid may list methods that are
//! not built yet). [`DEFAULT_GRID`] is the grid used when none is given.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

use indicatif::ProgressBar;
use serde::{Deserialize, Serialize};

use crate::filter::Filter;
use crate::geometry::project_prepared;
use crate::imaging::LinearImage;
use crate::raster::Method;
use crate::scene::gltf::LoadOptions;
use crate::scene::patterns;
use crate::scene::source::SceneSource;

use super::chart::{Chart, Series};
use super::journal::Journal;
use super::manifest::{
    Manifest, RunControl, RunKind, RunOutcome, host_name, open_run, thread_count,
};
use super::measure::{measure, seam_region, spread, time_renders};
use super::pareto::pareto_front;
use super::shard::{Fnv1a, Shard, UnitKey};
use super::table::{markdown_table, measurements_csv, sig3};
use super::{LabError, Measurement, create_dir, knobs, reference_method, write_text};

/// The default grid: every knob series the methods have. Supersample: grid 1…8, jittered 2,
/// 4, 8, rotated grid and Crow's two discrete kernels; scanline: 1, 2, 4, 16, 64
/// sub-scanlines; records: K and mask-bit series, depth mode, coverage evaluator with table
/// size and sub-scanline series, tagging off; priority with and without adjacency. Specs of
/// methods not built are skipped at run time with a warning.
pub const DEFAULT_GRID: &str = "\
# The default sweep grid: one method spec per line (see `prefilter render --help`).
point
supersample/grid:1
supersample/grid:2
supersample/grid:3
supersample/grid:4
supersample/grid:5
supersample/grid:6
supersample/grid:7
supersample/grid:8
supersample/jittered:2
supersample/jittered:4
supersample/jittered:8
supersample/rotated-grid
supersample/grid3
supersample/binomial5
scanline/1
scanline/2
scanline/4
scanline/16
scanline/64
# records: K (fragments kept exactly per pixel), a series with the other knobs at their
# defaults (k=8, mask=256, depth=plane, coverage=exact, tagging=on, resolve=geometry)
records/k=1
records/k=2
records/k=4
records/k=8
records/k=16
# records with the mask resolve (visibility by counting sub-sample bits): the mask-bit series,
# the cheap end of the trade-off against the exact geometric resolve above
records/resolve=masks/mask=16
records/resolve=masks/mask=64
records/resolve=masks
records/resolve=masks/mask=1024
# records: depth kept per fragment, coverage evaluator (Crow's tables: entries and
# sub-scanlines; weighted masks: bits), and records everywhere instead of at tagged pixels
records/depth=center
records/coverage=table:64:4
records/coverage=table:256:4
records/coverage=table:1024:4
records/coverage=table:256:1
records/coverage=table:256:16
records/coverage=mask:64
records/coverage=mask:256
records/tagging=off
priority
priority/adjacency
";

/// Filters of the default sweep: the box (area coverage) and Crow's two-interval tent.
pub const DEFAULT_FILTERS: &[Filter] = &[Filter::Box, Filter::Tent2];
/// Image size of the default sweep.
pub const DEFAULT_SIZE: (u32, u32) = (128, 128);
/// Timed renders per measurement in the default sweep.
pub const DEFAULT_REPEATS: usize = 3;

/// The scenes of the default sweep: every built-in scene.
pub fn default_scenes() -> Vec<String> {
    patterns::all().iter().map(|p| p.name.to_string()).collect()
}

/// The method specs of a grid file (see the module docs). Errors only on malformed JSON.
pub fn parse_grid(text: &str) -> Result<Vec<String>, LabError> {
    let trimmed = text.trim_start();
    if trimmed.starts_with('[') || trimmed.starts_with('{') {
        #[derive(serde::Deserialize)]
        #[serde(untagged)]
        enum GridJson {
            List(Vec<String>),
            Object { methods: Vec<String> },
        }
        let g: GridJson = serde_json::from_str(text).map_err(|e| {
            LabError::Grid(format!(
                "not a JSON list of specs or {{\"methods\": [...]}}: {e}"
            ))
        })?;
        Ok(match g {
            GridJson::List(v) | GridJson::Object { methods: v } => v,
        })
    } else {
        Ok(text
            .lines()
            .map(|l| l.split('#').next().unwrap_or_default().trim())
            .filter(|l| !l.is_empty())
            .map(str::to_string)
            .collect())
    }
}

/// What a sweep runs.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Scene arguments: built-in names or glTF paths.
    pub scenes: Vec<String>,
    pub methods: Vec<Method>,
    pub filters: Vec<Filter>,
    pub size: (u32, u32),
    /// Timed renders per measurement (median and spread reported).
    pub repeats: usize,
    /// The reference's supersampler samples per pixel.
    pub reference_samples: u32,
}

/// What a sweep measures, as its manifest records it: two shards merge only when their
/// grids are equal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepGrid {
    /// Scene names, in order.
    pub scenes: Vec<String>,
    /// Filter names, in order.
    pub filters: Vec<String>,
    /// Canonical method specs, in order.
    pub methods: Vec<String>,
    pub width: u32,
    pub height: u32,
    pub repeats: usize,
    pub reference_samples: u32,
}

impl SweepGrid {
    /// The grid of `options` (scene arguments resolved to names).
    pub fn of(options: &SweepOptions) -> Result<Self, LabError> {
        let scenes = options
            .scenes
            .iter()
            .map(|s| Ok(SceneSource::parse(s)?.name()))
            .collect::<Result<Vec<_>, LabError>>()?;
        Ok(Self {
            scenes,
            filters: options
                .filters
                .iter()
                .map(|f| f.name().to_string())
                .collect(),
            methods: options.methods.iter().map(Method::spec).collect(),
            width: options.size.0,
            height: options.size.1,
            repeats: options.repeats.max(1),
            reference_samples: options.reference_samples,
        })
    }

    /// Every measurement of the grid, in grid order: scene, then filter, then method.
    pub fn keys(&self) -> Vec<UnitKey> {
        let mut out = Vec::new();
        for scene in &self.scenes {
            for filter in &self.filters {
                for spec in &self.methods {
                    out.push(UnitKey::new(scene, filter, spec));
                }
            }
        }
        out
    }

    /// The position of a measurement in [`keys`](Self::keys), if it is in the grid.
    fn position(&self, key: &UnitKey) -> Option<(usize, usize, usize)> {
        let at = |list: &[String], x: &str| list.iter().position(|s| s == x);
        Some((
            at(&self.scenes, &key.scene)?,
            at(&self.filters, &key.filter)?,
            at(&self.methods, &key.spec)?,
        ))
    }
}

/// The key of a measured row.
pub fn row_key(m: &Measurement) -> UnitKey {
    UnitKey::new(&m.scene, &m.filter, &m.spec)
}

/// The reference of one scene × filter.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReferenceRun {
    pub scene: String,
    pub filter: String,
    pub spec: String,
    #[serde(with = "super::json_float")]
    pub time_s: f64,
    #[serde(with = "super::json_float::option")]
    pub standard_error: Option<f64>,
    pub notes: Vec<String>,
    /// FNV-1a of the image's bits ([`image_hash`]): every shard renders the references it
    /// needs, and errors are comparable across shards only when these agree.
    pub image_hash: String,
    pub host: String,
    pub threads: usize,
}

/// The file name of a sweep folder's journal of references.
pub const REFERENCES: &str = "references.jsonl";

/// FNV-1a of an image's size and pixel bits, as hex.
pub fn image_hash(image: &LinearImage) -> String {
    let mut h = Fnv1a::new();
    h.write(&image.width.to_le_bytes());
    h.write(&image.height.to_le_bytes());
    for p in &image.pixels {
        for c in p.to_array() {
            h.write(&c.to_bits().to_le_bytes());
        }
    }
    format!("{:016x}", h.finish())
}

/// Every figure of a sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepResult {
    pub width: u32,
    pub height: u32,
    pub repeats: usize,
    pub scenes: Vec<String>,
    pub filters: Vec<String>,
    pub methods: Vec<String>,
    /// Whether `point` was among the methods (it is timed as the baseline either way).
    pub point_listed: bool,
    /// The slice of the grid the rows are (1/1 for a whole or merged sweep).
    pub shard: Shard,
    /// The machines the rows were timed on; times are comparable only on one.
    pub hosts: Vec<String>,
    pub references: Vec<ReferenceRun>,
    pub rows: Vec<Measurement>,
}

/// One finished piece of a sweep, handed on as soon as it is done.
#[derive(Clone, Debug)]
pub enum Finished {
    Reference(ReferenceRun),
    Row(Measurement),
}

/// What is already measured: the rows and references of an earlier (resumed) run.
#[derive(Clone, Debug, Default)]
pub struct Done {
    pub rows: Vec<Measurement>,
    pub references: Vec<ReferenceRun>,
}

/// The measurements of `grid` in `shard` that are not in `done`, in grid order.
pub fn pending(grid: &SweepGrid, shard: Shard, done: &Done) -> Vec<UnitKey> {
    let have: HashSet<UnitKey> = done.rows.iter().map(row_key).collect();
    grid.keys()
        .into_iter()
        .filter(|k| shard.owns(k) && !have.contains(k))
        .collect()
}

/// Renders needed for `pending` measurements (for a progress bar's length): per scene ×
/// filter, the methods, the reference and `point` as the baseline if it is not among them.
pub fn render_count(pending: &[UnitKey]) -> u64 {
    let mut groups: BTreeMap<(&str, &str), bool> = BTreeMap::new();
    for k in pending {
        *groups.entry((&k.scene, &k.filter)).or_default() |= k.spec == Method::Point.spec();
    }
    pending.len() as u64
        + groups
            .values()
            .map(|&point| 1 + u64::from(!point))
            .sum::<u64>()
}

/// Runs the whole sweep in memory, advancing `progress` by one per render set (see
/// [`render_count`]).
pub fn run(options: &SweepOptions, progress: &ProgressBar) -> Result<SweepResult, LabError> {
    let grid = SweepGrid::of(options)?;
    let mut measured = Done::default();
    measure_pending(
        options,
        Shard::WHOLE,
        &Done::default(),
        progress,
        &mut |f| {
            match f {
                Finished::Row(m) => measured.rows.push(m),
                Finished::Reference(r) => measured.references.push(r),
            }
            Ok(())
        },
    )?;
    SweepResult::from_parts(&grid, Shard::WHOLE, measured)
}

/// Measures every measurement of `options` in `shard` that `done` lacks, scene by scene
/// and filter by filter, handing each reference and row to `sink` as it finishes. A scene ×
/// filter with nothing pending is neither loaded nor rendered. `point`'s time on each scene ×
/// filter (the baseline of `time_vs_point`) is its row's when this shard measures `point`,
/// else it is timed here as the baseline.
pub fn measure_pending(
    options: &SweepOptions,
    shard: Shard,
    done: &Done,
    progress: &ProgressBar,
    sink: &mut dyn FnMut(Finished) -> Result<(), LabError>,
) -> Result<(), LabError> {
    let (w, h) = options.size;
    crate::raster::check_image_size(w, h)?;
    let grid = SweepGrid::of(options)?;
    let todo: HashSet<UnitKey> = pending(&grid, shard, done).into_iter().collect();
    if todo.is_empty() {
        return Ok(());
    }
    let reference = reference_method(options.reference_samples);
    let point_spec = Method::Point.spec();
    let owns_point = |scene: &str, filter: &str| {
        options.methods.contains(&Method::Point)
            && shard.owns(&UnitKey::new(scene, filter, &point_spec))
    };
    // The methods with point first, so that its time is the baseline of the others.
    let mut methods: Vec<&Method> = options.methods.iter().collect();
    methods.sort_by_key(|m| **m != Method::Point);
    for (arg, name) in options.scenes.iter().zip(&grid.scenes) {
        let wanted =
            |filter: &str, m: &Method| todo.contains(&UnitKey::new(name, filter, &m.spec()));
        if !options
            .filters
            .iter()
            .any(|f| methods.iter().any(|m| wanted(f.name(), m)))
        {
            continue;
        }
        let source = SceneSource::parse(arg)?;
        let scene = source.load(Some((w, h)), 0.0, &LoadOptions::DEFAULT)?;
        let screen = project_prepared(
            &scene,
            w,
            h,
            options.methods.iter().any(Method::uses_adjacency),
        );
        for &filter in &options.filters {
            let fname = filter.name();
            if !methods.iter().any(|m| wanted(fname, m)) {
                continue;
            }
            progress.set_message(format!("{name} {filter} reference"));
            let (r, times) = time_renders(&reference, &screen, filter, 1)?;
            progress.inc(1);
            let run = ReferenceRun {
                scene: name.clone(),
                filter: fname.to_string(),
                spec: reference.spec(),
                time_s: spread(&times).0,
                standard_error: r.stats.standard_error,
                notes: r.stats.notes.clone(),
                image_hash: image_hash(&r.image),
                host: host_name().to_string(),
                threads: thread_count(),
            };
            match done
                .references
                .iter()
                .find(|d| d.scene == run.scene && d.filter == run.filter)
            {
                Some(d) if d.image_hash != run.image_hash => {
                    return Err(LabError::Invalid(format!(
                        "the reference of {name} {filter} differs from the one the earlier run \
                         measured against (image {} against {}): the scene or the build \
                         changed; start over without --resume",
                        run.image_hash, d.image_hash
                    )));
                }
                Some(_) => {}
                None => sink(Finished::Reference(run))?,
            }
            let ref_image = r.image;
            let logged_point = done
                .rows
                .iter()
                .find(|m| m.scene == *name && m.filter == fname && m.spec == point_spec);
            let mut point_s = match logged_point {
                Some(m) if owns_point(name, fname) => Some(m.time_median_s),
                _ if owns_point(name, fname) => None,
                _ => {
                    progress.set_message(format!("{name} {filter} point (baseline)"));
                    let t =
                        spread(&time_renders(&Method::Point, &screen, filter, options.repeats)?.1)
                            .0;
                    progress.inc(1);
                    Some(t)
                }
            };
            let seam = seam_region(name, &screen, filter);
            for m in &methods {
                if !wanted(fname, m) {
                    continue;
                }
                progress.set_message(format!("{name} {filter} {}", m.spec()));
                let (mut row, _) = measure(
                    name,
                    &screen,
                    filter,
                    m,
                    &ref_image,
                    options.repeats,
                    point_s.unwrap_or(0.0),
                    seam.as_ref(),
                )?;
                if **m == Method::Point {
                    point_s = Some(row.time_median_s);
                    row.time_vs_point = 1.0;
                }
                sink(Finished::Row(row))?;
                progress.inc(1);
            }
        }
    }
    Ok(())
}

/// Runs shard `control.shard` of the sweep into `dir` (DESIGN §11): `manifest.json` first,
/// then every reference and measurement appended to `references.jsonl` and `rows.jsonl` as
/// it finishes, then the summary files drawn from all the rows. With `control.resume`, the
/// rows already in `dir` are kept and not measured again.
pub fn run_in(
    dir: &Path,
    options: &SweepOptions,
    control: RunControl,
    progress: &ProgressBar,
) -> Result<RunOutcome<SweepResult>, LabError> {
    let grid = SweepGrid::of(options)?;
    let manifest = Manifest::new(RunKind::Sweep, control.shard, &grid)?;
    let (mut rows, kept_rows) = open_run::<Measurement>(dir, &manifest, control.resume)?;
    let (mut refs, kept_refs) = Journal::open(&dir.join(REFERENCES), control.resume)?;
    let mut done = Done {
        rows: kept_rows,
        references: dedup_references(kept_refs)?,
    };
    let todo = pending(&grid, control.shard, &done);
    if todo.is_empty() && control.resume && dir.join(SUMMARY).exists() {
        return Ok(RunOutcome::NothingToDo {
            rows: done.rows.len(),
        });
    }
    progress.set_length(render_count(&todo));
    let before = done.rows.len();
    let earlier = done.clone();
    measure_pending(options, control.shard, &earlier, progress, &mut |f| {
        match f {
            Finished::Row(m) => {
                rows.append(&m)?;
                done.rows.push(m);
            }
            Finished::Reference(r) => {
                refs.append(&r)?;
                done.references.push(r);
            }
        }
        Ok(())
    })?;
    let measured = done.rows.len() - before;
    let result = SweepResult::from_parts(&grid, control.shard, done)?;
    let written = result.write(dir)?;
    Ok(RunOutcome::Ran {
        measured,
        result: Box::new(result),
        written,
    })
}

/// One reference per scene × filter: a resumed run may have rendered one twice; both must
/// be the same image.
pub fn dedup_references(refs: Vec<ReferenceRun>) -> Result<Vec<ReferenceRun>, LabError> {
    let mut out: Vec<ReferenceRun> = Vec::new();
    for r in refs {
        match out
            .iter()
            .find(|o| o.scene == r.scene && o.filter == r.filter)
        {
            Some(o) if o.image_hash != r.image_hash => {
                return Err(LabError::Invalid(format!(
                    "two references of {} {} differ (image {} on {} against {} on {}): errors \
                     measured against them are not comparable",
                    r.scene, r.filter, o.image_hash, o.host, r.image_hash, r.host
                )));
            }
            Some(_) => {}
            None => out.push(r),
        }
    }
    Ok(out)
}

/// The summary file written last: a folder that has it was written whole.
pub const SUMMARY: &str = "sweep.json";

impl SweepResult {
    /// The result of the rows and references of `grid` measured so far (in grid order;
    /// references of scene × filters without rows are dropped). Rows not of the grid are an
    /// error.
    pub fn from_parts(grid: &SweepGrid, shard: Shard, done: Done) -> Result<Self, LabError> {
        let mut rows = done.rows;
        let mut keyed = Vec::with_capacity(rows.len());
        for m in rows.drain(..) {
            let at = grid.position(&row_key(&m)).ok_or_else(|| {
                LabError::Invalid(format!("row {} is not of this sweep's grid", row_key(&m)))
            })?;
            keyed.push((at, m));
        }
        keyed.sort_by_key(|(at, _)| *at);
        let rows: Vec<Measurement> = keyed.into_iter().map(|(_, m)| m).collect();
        let mut references: Vec<ReferenceRun> = done
            .references
            .into_iter()
            .filter(|r| {
                rows.iter()
                    .any(|m| m.scene == r.scene && m.filter == r.filter)
            })
            .collect();
        references
            .sort_by_key(|r| grid.position(&UnitKey::new(&r.scene, &r.filter, &grid.methods[0])));
        let hosts: Vec<String> = rows
            .iter()
            .map(|m| m.host.clone())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        Ok(SweepResult {
            width: grid.width,
            height: grid.height,
            repeats: grid.repeats,
            scenes: grid.scenes.clone(),
            filters: grid.filters.clone(),
            methods: grid.methods.clone(),
            point_listed: grid.methods.contains(&Method::Point.spec()),
            shard,
            hosts,
            references,
            rows,
        })
    }
}

/// The two cost axes of the Pareto charts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cost {
    Time,
    Memory,
}

impl Cost {
    fn of(self, m: &Measurement) -> f64 {
        match self {
            Cost::Time => m.time_median_s,
            Cost::Memory => m.bytes_per_pixel,
        }
    }
}

/// `all scenes` aggregate of rows of one filter: per spec, the time summed over the scenes
/// (the cost of rendering all of them; relative to point's summed time), the bytes per
/// pixel and RMSE averaged, the max error the largest, overflows summed. Only specs measured on every scene are kept.
fn aggregate(rows: &[&Measurement], scenes: usize) -> Vec<Measurement> {
    let mut by_spec: BTreeMap<&str, Vec<&Measurement>> = BTreeMap::new();
    for m in rows {
        by_spec.entry(m.spec.as_str()).or_default().push(m);
    }
    let mut out = Vec::new();
    for ms in by_spec.values().filter(|ms| ms.len() == scenes) {
        let n = ms.len() as f64;
        let mean = |f: fn(&Measurement) -> f64| ms.iter().map(|m| f(m)).sum::<f64>() / n;
        let mut a = ms[0].clone();
        a.scene = "all scenes".into();
        a.time_median_s = ms.iter().map(|m| m.time_median_s).sum();
        a.time_min_s = ms.iter().map(|m| m.time_min_s).sum();
        a.time_max_s = ms.iter().map(|m| m.time_max_s).sum();
        a.bytes_per_pixel = mean(|m| m.bytes_per_pixel);
        a.rmse = mean(|m| m.rmse);
        a.edge_rmse = mean(|m| m.edge_rmse);
        a.max_abs = ms.iter().map(|m| m.max_abs).fold(0.0, f64::max);
        a.overflows = ms.iter().map(|m| m.overflows).sum();
        // point's time on each scene is `time_median_s / time_vs_point`.
        let point_total: f64 = ms.iter().map(|m| m.time_median_s / m.time_vs_point).sum();
        a.time_vs_point = a.time_median_s / point_total;
        out.push(a);
    }
    out
}

/// The families in first-seen order.
fn families(rows: &[&Measurement]) -> Vec<String> {
    let mut f: Vec<String> = Vec::new();
    for m in rows {
        if !f.contains(&m.family) {
            f.push(m.family.clone());
        }
    }
    f
}

/// Cost-vs-RMSE chart of `rows`, one series per family, the Pareto front marked; `hosts`
/// says that the times come from more than one machine.
fn cost_chart(title: &str, rows: &[&Measurement], cost: Cost, total: bool, hosts: bool) -> Chart {
    let series = families(rows)
        .into_iter()
        .map(|f| Series {
            points: rows
                .iter()
                .filter(|m| m.family == f)
                .map(|m| (cost.of(m), m.rmse))
                .collect(),
            family: f.clone(),
            name: f,
            ..Series::default()
        })
        .collect();
    let pts: Vec<(f64, f64)> = rows.iter().map(|m| (cost.of(m), m.rmse)).collect();
    let front = pareto_front(&pts).into_iter().map(|i| pts[i]).collect();
    Chart {
        title: title.to_string(),
        x_label: match cost {
            Cost::Time if total => "sum over the scenes of the median wall time, s (log)",
            Cost::Time => "median wall time per render, s (log)",
            Cost::Memory => "working memory, bytes per pixel (log)",
        }
        .to_string()
            + if hosts && cost == Cost::Time {
                PER_SHARD_HOST
            } else {
                ""
            },
        y_label: "RMSE against the reference (log)".into(),
        x_log: true,
        y_log: true,
        series,
        front,
    }
}

/// A point of a knob series: knob value, RMSE, overflow count.
#[derive(Clone, Copy, Debug)]
struct KnobPoint {
    value: f64,
    rmse: f64,
    overflows: u64,
}

/// The knob series of `rows`: series spec (`scanline/*`) → points sorted by knob value. Only
/// series with two or more settings.
fn knob_series(rows: &[&Measurement]) -> BTreeMap<String, Vec<KnobPoint>> {
    let mut out: BTreeMap<String, Vec<KnobPoint>> = BTreeMap::new();
    for m in rows {
        for k in knobs(&m.spec) {
            out.entry(k.series).or_default().push(KnobPoint {
                value: k.value,
                rmse: m.rmse,
                overflows: m.overflows,
            });
        }
    }
    out.retain(|_, pts| {
        pts.sort_by(|a, b| a.value.total_cmp(&b.value));
        pts.len() >= 2
    });
    out
}

/// Error-vs-knob chart: one line per knob series, overflow counts written beside points
/// that overflowed.
fn knob_chart(title: &str, rows: &[&Measurement]) -> Option<Chart> {
    let series: Vec<Series> = knob_series(rows)
        .into_iter()
        .map(|(spec, pts)| Series {
            name: super::short_spec(&spec),
            family: super::spec_family(&spec),
            points: pts.iter().map(|p| (p.value, p.rmse)).collect(),
            line: true,
            annotations: pts
                .iter()
                .filter(|p| p.overflows > 0)
                .map(|p| ((p.value, p.rmse), format!(" {} overflows", p.overflows)))
                .collect(),
        })
        .collect();
    (!series.is_empty()).then(|| Chart {
        title: title.to_string(),
        x_label: "knob value: sub-samples per axis, sub-scanlines, K, mask bits… (log)".into(),
        y_label: "RMSE against the reference (log)".into(),
        x_log: true,
        y_log: true,
        series,
        front: Vec::new(),
    })
}

/// Added to a time axis's label when the times come from more than one machine.
pub const PER_SHARD_HOST: &str = "; per-shard host";

/// Chart folder of the all-scenes aggregate.
const ALL: &str = "all-scenes";

/// A group of rows one set of charts is drawn for.
struct Group {
    /// Folder name under `charts/`.
    slug: String,
    title: String,
    filter: String,
    rows: Vec<Measurement>,
}

impl SweepResult {
    fn groups(&self) -> Vec<Group> {
        let mut out = Vec::new();
        for filter in &self.filters {
            let of_filter: Vec<&Measurement> =
                self.rows.iter().filter(|m| &m.filter == filter).collect();
            out.push(Group {
                slug: ALL.into(),
                title: format!("all {} scenes", self.scenes.len()),
                filter: filter.clone(),
                rows: aggregate(&of_filter, self.scenes.len()),
            });
            for scene in &self.scenes {
                out.push(Group {
                    slug: super::file_stem(scene),
                    title: scene.clone(),
                    filter: filter.clone(),
                    rows: of_filter
                        .iter()
                        .filter(|m| &m.scene == scene)
                        .map(|m| (*m).clone())
                        .collect(),
                });
            }
        }
        out
    }

    /// Writes `sweep.csv`, `sweep.json`, the charts under `charts/`, `README.md` and
    /// `choosing-a-method.md` into `dir`; returns the paths written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, LabError> {
        create_dir(dir)?;
        let mut written = Vec::new();
        let csv = dir.join("sweep.csv");
        write_text(&csv, &measurements_csv(&self.rows))?;
        written.push(csv);

        let mut chart_list = Vec::new();
        for g in self.groups() {
            let folder = dir.join("charts").join(&g.slug);
            create_dir(&folder)?;
            let rows: Vec<&Measurement> = g.rows.iter().collect();
            let size = format!("{}x{}", self.width, self.height);
            let what = if g.slug == ALL {
                "total time over the scenes, mean RMSE"
            } else {
                "median time"
            };
            let mut charts = vec![
                (
                    "time-vs-error",
                    Some(cost_chart(
                        &format!("{} ({size}, {}): time vs RMSE, {what}", g.title, g.filter),
                        &rows,
                        Cost::Time,
                        g.slug == ALL,
                        self.hosts.len() > 1,
                    )),
                ),
                (
                    "memory-vs-error",
                    Some(cost_chart(
                        &format!("{} ({size}, {}): bytes/pixel vs RMSE", g.title, g.filter),
                        &rows,
                        Cost::Memory,
                        g.slug == ALL,
                        false,
                    )),
                ),
            ];
            charts.push((
                "error-vs-knob",
                knob_chart(
                    &format!("{} ({size}, {}): RMSE vs knob", g.title, g.filter),
                    &rows,
                ),
            ));
            for (kind, chart) in charts {
                let Some(chart) = chart else { continue };
                let stem = folder.join(format!("{}-{kind}", g.filter));
                written.extend(chart.write(&stem)?);
                chart_list.push((g.slug.clone(), g.title.clone(), g.filter.clone(), kind));
            }
        }
        let readme = dir.join("README.md");
        write_text(&readme, &self.readme(&chart_list))?;
        written.push(readme);
        let choosing = dir.join("choosing-a-method.md");
        write_text(&choosing, &self.choosing_a_method())?;
        written.push(choosing);
        let accuracy = dir.join("accuracy.md");
        write_text(&accuracy, &self.accuracy_table())?;
        written.push(accuracy);
        // Last: a folder with its summary JSON was written whole.
        let json = dir.join(SUMMARY);
        write_text(&json, &serde_json::to_string_pretty(self)?)?;
        written.push(json);
        Ok(written)
    }

    fn readme(&self, charts: &[(String, String, String, &str)]) -> String {
        let mut s = format!(
            "# Sweep results\n\n{} scenes × {} methods × {} filters at {}x{}, each render \
             timed {} time(s) (median and spread), each measured against the reference \
             (rendered once per scene × filter).\n\n",
            self.scenes.len(),
            self.methods.len(),
            self.filters.len(),
            self.width,
            self.height,
            self.repeats
        );
        if !self.shard.is_whole() {
            s.push_str(&format!(
                "This folder is shard {} of the sweep: {} of its measurements. Join the \
                 shards' folders with `prefilter merge DIR... -o OUT`.\n\n",
                self.shard,
                self.rows.len()
            ));
        }
        if self.hosts.len() > 1 {
            s.push_str(&format!(
                "The rows were timed on {} machines ({}): times compare only between rows \
                 of one host (the `host` column); errors compare everywhere.\n\n",
                self.hosts.len(),
                self.hosts.join(", ")
            ));
        }
        s.push_str(
            "## Files\n\n\
             - `rows.jsonl` and `references.jsonl`: every measurement and reference, one JSON \
             line each, appended as it finished (what `--resume` and `merge` read); \
             `manifest.json`: the grid, the shard and the build.\n\
             - `sweep.csv`: one row per scene × filter × method, every figure a column \
             (times in seconds: `time_median_s`, `time_min_s`, `time_max_s`; `time_vs_point`; \
             `bytes_per_pixel`; counters; `rmse`, `psnr_db`, `max_abs`, `edge_rmse`, \
             `edge_max_abs`, `energy_relative`, `ssim`; the `host` and `threads` of the \
             timing).\n\
             - `sweep.json`: the same rows plus the seam figure (tessellated-plane), the \
             methods' notes and the references (time, standard error, how computed).\n\
             - `choosing-a-method.md`: the Pareto choices (time vs RMSE) per scene and \
             filter, a markdown table.\n\
             - `accuracy.md`: RMSE per scene and method, one markdown table per filter.\n\
             - `charts/SCENE/FILTER-*.png` and `.svg`: the charts below; `charts/all-scenes/` \
             aggregates the scenes (time summed over the scenes, RMSE and bytes per pixel \
             averaged; only methods measured on every scene).\n\n\
             ## Charts\n\n\
             - `time-vs-error`: median wall time per render against RMSE, log–log, one \
             series per method family; the Pareto front (no other method both faster and \
             more accurate) is joined by a grey band and ringed.\n\
             - `memory-vs-error`: working bytes per pixel against RMSE, log–log, the same \
             way.\n\
             - `error-vs-knob`: RMSE against each knob of a method (supersample grid and \
             jittered sub-samples per axis, scanline sub-scanlines, records K and mask \
             bits…), one line per knob series, the other knobs fixed as in the series name \
             (`*` marks the knob); overflow counts are written beside points that \
             overflowed.\n\n\
             On the log axes an error of exactly zero is drawn at the axis floor.\n\n\
             | chart | scene | filter |\n| --- | --- | --- |\n",
        );
        for (slug, title, filter, kind) in charts {
            s.push_str(&format!(
                "| [{kind}](charts/{slug}/{filter}-{kind}.png) ([svg](charts/{slug}/{filter}-{kind}.svg)) | {title} | {filter} |\n"
            ));
        }
        s
    }

    /// The Pareto choices of time against RMSE for every scene and filter (and all scenes
    /// together), as markdown: the README's "Choosing a method" section.
    pub fn choosing_a_method(&self) -> String {
        let mut s = format!(
            "Measured at {}x{}, median of {} render(s), RMSE in linear light against the \
             reference. Each row is on the Pareto front of time against RMSE for its scene \
             and filter: no other method measured is both faster and more accurate. Read a \
             scene's rows top to bottom as \"more time buys less error\".\n\n",
            self.width, self.height, self.repeats
        );
        let header = [
            "scene",
            "filter",
            "method",
            "time ms",
            "× point",
            "bytes/px",
            "RMSE",
            "edge RMSE",
        ];
        let mut rows = Vec::new();
        for g in self.groups() {
            let pts: Vec<(f64, f64)> = g.rows.iter().map(|m| (m.time_median_s, m.rmse)).collect();
            for i in pareto_front(&pts) {
                let m = &g.rows[i];
                rows.push(vec![
                    g.title.clone(),
                    g.filter.clone(),
                    format!("`{}`", m.name),
                    sig3(m.time_median_s * 1e3),
                    sig3(m.time_vs_point),
                    sig3(m.bytes_per_pixel),
                    sig3(m.rmse),
                    sig3(m.edge_rmse),
                ]);
            }
        }
        s.push_str(&markdown_table(&header, &rows));
        s
    }
    /// RMSE against the reference per scene (rows) and method (columns), one markdown table
    /// per filter: the README's accuracy table. A cell is empty where the row is missing.
    pub fn accuracy_table(&self) -> String {
        let mut s = format!(
            "RMSE in linear light against the reference at {}x{}.\n",
            self.width, self.height
        );
        let names: Vec<String> = self.methods.iter().map(|m| super::short_spec(m)).collect();
        let mut header = vec!["scene"];
        header.extend(names.iter().map(String::as_str));
        for filter in &self.filters {
            let rows: Vec<Vec<String>> = self
                .scenes
                .iter()
                .map(|scene| {
                    let mut row = vec![scene.clone()];
                    row.extend(self.methods.iter().map(|spec| {
                        self.rows
                            .iter()
                            .find(|m| &m.scene == scene && &m.filter == filter && &m.spec == spec)
                            .map_or(String::new(), |m| sig3(m.rmse))
                    }));
                    row
                })
                .collect();
            s.push_str(&format!("\n### {filter}\n\n"));
            s.push_str(&markdown_table(&header, &rows));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_in_both_forms() {
        let text = "point  # the baseline\n\n  scanline/4\n# records/k=2\n";
        assert_eq!(parse_grid(text).unwrap(), ["point", "scanline/4"]);
        assert_eq!(
            parse_grid(r#"["point", "supersample/grid:2"]"#).unwrap(),
            ["point", "supersample/grid:2"]
        );
        assert_eq!(
            parse_grid(r#"{"methods": ["scanline/1"]}"#).unwrap(),
            ["scanline/1"]
        );
        assert!(parse_grid(r#"{"method": 3}"#).is_err());
    }

    #[test]
    fn the_default_grid_parses_where_built() {
        let specs = parse_grid(DEFAULT_GRID).unwrap();
        let (methods, skipped) = super::super::parse_methods(&specs);
        assert_eq!(methods.len() + skipped.len(), specs.len());
        assert!(skipped.is_empty(), "{skipped:?}");
        assert_eq!(
            methods.len(),
            specs.len(),
            "no two specs of the grid are the same method"
        );
    }
}
