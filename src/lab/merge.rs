//! `merge`: shard folders of one `sweep`, `animate` or `scaling` run joined into one folder
//! (DESIGN §11) — the rows of every shard, checked, and every summary file drawn again from
//! the joined rows, as a single-process run would have written them (the times are the
//! shards' own).
//!
//! It refuses, saying why: folders of different commands, grids or builds (their manifests
//! differ); a shard missing, given twice, or not finished (rows missing from its journal);
//! a row in a shard that does not hold it; and results that should be equal wherever they
//! were computed and are not (the references of a sweep, the frames of an animation). It
//! warns when the shards ran on different machines: times then compare only within one.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::journal::{read_lines, write_lines};
use super::manifest::{MANIFEST, Manifest, ROWS, RunKind};
use super::shard::{Shard, UnitKey};
use super::sweep::{self, Done, REFERENCES, SweepGrid, SweepResult};
use super::{LabError, Measurement, animate, create_dir, scaling};

/// What `merge` did.
#[derive(Clone, Debug)]
pub struct MergeReport {
    pub kind: RunKind,
    /// Shards joined.
    pub shards: u32,
    /// Rows of the merged folder.
    pub rows: usize,
    /// Machines the rows ran on.
    pub hosts: Vec<String>,
    /// Warnings for the user (different hosts).
    pub warnings: Vec<String>,
    /// Files written into the output folder.
    pub written: Vec<PathBuf>,
}

/// One shard folder: where, its manifest, its rows.
pub(crate) struct ShardDir<T> {
    pub dir: PathBuf,
    pub manifest: Manifest,
    pub rows: Vec<T>,
}

fn refuse(reason: String) -> LabError {
    LabError::Invalid(format!("cannot merge: {reason}"))
}

/// Reads the manifests of `dirs` and checks that they are every shard of one run of one
/// build, each once; returns them in shard order.
pub(crate) fn read_shards(dirs: &[PathBuf]) -> Result<Vec<(PathBuf, Manifest)>, LabError> {
    let Some(first_dir) = dirs.first() else {
        return Err(refuse("no shard folders given".into()));
    };
    let mut shards = Vec::with_capacity(dirs.len());
    for dir in dirs {
        shards.push((dir.clone(), Manifest::read(dir)?));
    }
    let first = shards[0].1.clone();
    for (dir, m) in &shards[1..] {
        first.same_run(first_dir, m, dir).map_err(refuse)?;
        if m.shard.count != first.shard.count {
            return Err(refuse(format!(
                "{} is shard {} but {} is shard {}: shards of one run have one count",
                first_dir.display(),
                first.shard,
                dir.display(),
                m.shard
            )));
        }
    }
    let mut by_index: BTreeMap<u32, &PathBuf> = BTreeMap::new();
    for (dir, m) in &shards {
        if let Some(other) = by_index.insert(m.shard.index, dir) {
            return Err(refuse(format!(
                "shard {} is given twice: {} and {}",
                m.shard,
                other.display(),
                dir.display()
            )));
        }
    }
    let n = first.shard.count;
    let missing: Vec<String> = (1..=n)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(refuse(format!(
            "shard{} {} missing (given: {})",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            by_index
                .keys()
                .map(|i| format!("{i}/{n}"))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    shards.sort_by_key(|(_, m)| m.shard.index);
    Ok(shards)
}

/// Reads each shard's journal `name`.
pub(crate) fn read_journals<T: DeserializeOwned>(
    shards: &[(PathBuf, Manifest)],
    name: &str,
) -> Result<Vec<ShardDir<T>>, LabError> {
    shards
        .iter()
        .map(|(dir, manifest)| {
            Ok(ShardDir {
                dir: dir.clone(),
                manifest: manifest.clone(),
                rows: read_lines(&dir.join(name))?.0,
            })
        })
        .collect()
}

/// Checks that each shard holds exactly its own measurements of `keys` (no row of another
/// shard or of no grid, none twice, none missing) and returns every shard's rows together.
/// `resume` is the command line that finishes a shard, for the message.
pub(crate) fn join_rows<T>(
    shards: Vec<ShardDir<T>>,
    keys: &[UnitKey],
    key_of: impl Fn(&T) -> UnitKey,
    resume: &str,
) -> Result<Vec<T>, LabError> {
    let grid: BTreeSet<&UnitKey> = keys.iter().collect();
    let mut seen: HashMap<UnitKey, PathBuf> = HashMap::new();
    let mut out = Vec::new();
    for s in shards {
        let shard = s.manifest.shard;
        for row in s.rows {
            let key = key_of(&row);
            if !grid.contains(&key) {
                return Err(refuse(format!(
                    "{}: row `{key}` is not of the grid in its manifest",
                    s.dir.display()
                )));
            }
            let owner = shard.of(&key);
            if owner != shard {
                return Err(refuse(format!(
                    "{}: row `{key}` belongs to shard {owner}, not to this folder's {shard}",
                    s.dir.display()
                )));
            }
            if let Some(other) = seen.insert(key.clone(), s.dir.clone()) {
                return Err(refuse(format!(
                    "row `{key}` is measured twice ({} and {})",
                    other.display(),
                    s.dir.display()
                )));
            }
            out.push(row);
        }
        let missing: Vec<&UnitKey> = keys
            .iter()
            .filter(|k| shard.owns(k) && !seen.contains_key(*k))
            .collect();
        if let Some(first) = missing.first() {
            let owned = keys.iter().filter(|k| shard.owns(k)).count();
            return Err(refuse(format!(
                "{} (shard {shard}) is not finished: {} of its {owned} measurements are \
                 missing, the first `{first}`; finish it with `{resume} --shard {shard} \
                 --resume -o {}` and the same options",
                s.dir.display(),
                missing.len(),
                s.dir.display()
            )));
        }
    }
    Ok(out)
}

impl MergeReport {
    /// The report of `shards` shards of a `kind` run joined into `rows` rows timed on
    /// `hosts`, with the warning when those are several.
    pub(crate) fn new<'a>(
        kind: RunKind,
        shards: u32,
        rows: usize,
        hosts: impl Iterator<Item = &'a str>,
        written: Vec<PathBuf>,
    ) -> Self {
        let hosts: Vec<String> = hosts
            .map(str::to_string)
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        let warnings = (hosts.len() > 1)
            .then(|| {
                format!(
                    "the shards ran on {} hosts ({}): times compare only within one host \
                     (each row has its `host`), and the charts' time axes say \"per-shard \
                     host\"; errors compare everywhere",
                    hosts.len(),
                    hosts.join(", ")
                )
            })
            .into_iter()
            .collect();
        Self {
            kind,
            shards,
            rows,
            hosts,
            warnings,
            written,
        }
    }
}

/// The grid of the shards' run (their manifests' grids are equal, [`read_shards`]).
pub(crate) fn shard_grid<G: DeserializeOwned>(
    shards: &[(PathBuf, Manifest)],
) -> Result<G, LabError> {
    let (dir, manifest) = &shards[0];
    serde_json::from_value(manifest.grid.clone())
        .map_err(|e| refuse(format!("{}: {e}", dir.join(MANIFEST).display())))
}

/// Creates the merged folder `out` with its manifest (the shards' run, whole, merged from
/// all of them) and its journal of `rows`; returns the two files.
pub(crate) fn write_merged<T: Serialize>(
    shards: &[(PathBuf, Manifest)],
    out: &Path,
    rows: &[T],
) -> Result<Vec<PathBuf>, LabError> {
    let first = &shards[0].1;
    create_dir(out)?;
    Manifest {
        shard: Shard::WHOLE,
        merged_from: Some(first.shard.count),
        ..first.clone()
    }
    .write(out)?;
    write_lines(&out.join(ROWS), rows)?;
    Ok(vec![out.join(MANIFEST), out.join(ROWS)])
}

/// Joins the shard folders `dirs` of one run into `out` (see the module docs).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<MergeReport, LabError> {
    let shards = read_shards(dirs)?;
    for (dir, _) in &shards {
        if same_folder(dir, out) {
            return Err(refuse(format!(
                "the output folder {} is one of the shards",
                out.display()
            )));
        }
    }
    match shards[0].1.kind {
        RunKind::Sweep => merge_sweep(&shards, out),
        RunKind::Animate => animate::merge(&shards, out),
        RunKind::Scaling => scaling::merge(&shards, out),
    }
}

fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

fn merge_sweep(shards: &[(PathBuf, Manifest)], out: &Path) -> Result<MergeReport, LabError> {
    let grid: SweepGrid = shard_grid(shards)?;
    let rows = join_rows(
        read_journals::<Measurement>(shards, ROWS)?,
        &grid.keys(),
        sweep::row_key,
        "prefilter sweep",
    )?;
    let references = read_journals::<sweep::ReferenceRun>(shards, REFERENCES)?
        .into_iter()
        .flat_map(|s| s.rows)
        .collect();
    // Every shard renders the references it needs: they must be one image wherever rendered.
    let references = sweep::dedup_references(references).map_err(|e| refuse(e.to_string()))?;
    let result = SweepResult::from_parts(&grid, Shard::WHOLE, Done { rows, references })?;
    let mut written = write_merged(shards, out, &result.rows)?;
    write_lines(&out.join(REFERENCES), &result.references)?;
    written.push(out.join(REFERENCES));
    written.extend(result.write(out)?);
    Ok(MergeReport::new(
        RunKind::Sweep,
        shards.len() as u32,
        result.rows.len(),
        result.rows.iter().map(|m| m.host.as_str()),
        written,
    ))
}
