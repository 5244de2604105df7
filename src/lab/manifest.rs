//! The manifest of a lab output folder (DESIGN §11): `manifest.json`, written before any
//! measurement, says which command wrote the folder, what it measures (the grid: scenes,
//! filters, methods, size, repeats…), which shard of it, and which build — the crate's
//! version and the git commit it was built from. A resumed run continues only a folder of
//! the same run; `merge` joins only shards of the same run and build.
//!
//! The git commit is taken when the crate is built (`build.rs` runs `git rev-parse HEAD`);
//! a build outside a git checkout has none.

use std::path::Path;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::journal::Journal;
use super::shard::Shard;
use super::{LabError, create_dir, write_text};

/// The file name of a folder's manifest.
pub const MANIFEST: &str = "manifest.json";
/// The file name of a folder's journal of rows.
pub const ROWS: &str = "rows.jsonl";

/// The crate version of this build.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// The git commit this build was made from, when it was built in a git checkout.
pub const GIT_COMMIT: Option<&str> = option_env!("PREFILTER_GIT_COMMIT");

/// The command that wrote a folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunKind {
    Sweep,
    Animate,
    Scaling,
}

impl RunKind {
    pub fn name(self) -> &'static str {
        match self {
            RunKind::Sweep => "sweep",
            RunKind::Animate => "animate",
            RunKind::Scaling => "scaling",
        }
    }
}

/// What a lab output folder holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub kind: RunKind,
    /// The crate version that wrote the folder.
    pub version: String,
    /// The git commit of that build, when known.
    pub git: Option<String>,
    /// The slice of the run the folder holds (1/1 for a whole or merged run).
    pub shard: Shard,
    /// How many shard folders a merged folder was joined from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merged_from: Option<u32>,
    /// What the run measures, per command: shards of one run have equal grids.
    pub grid: Value,
}

impl Manifest {
    /// The manifest of this build for shard `shard` of a `kind` run of `grid`.
    pub fn new(kind: RunKind, shard: Shard, grid: &impl Serialize) -> Result<Self, LabError> {
        Ok(Self {
            kind,
            version: VERSION.to_string(),
            git: GIT_COMMIT.map(str::to_string),
            shard,
            merged_from: None,
            grid: serde_json::to_value(grid)?,
        })
    }

    /// The build, for messages: `0.1.0 (git 1a2b3c4)`.
    pub fn build(&self) -> String {
        match &self.git {
            Some(g) => format!("{} (git {})", self.version, &g[..g.len().min(12)]),
            None => format!("{} (git commit unknown)", self.version),
        }
    }

    /// How `other` is not the same run of the same build as `self`, if it is not: the
    /// first difference, named.
    pub fn difference(&self, other: &Self) -> Option<Difference> {
        if self.kind != other.kind {
            return Some(Difference::Kind(
                self.kind.name().into(),
                other.kind.name().into(),
            ));
        }
        if self.version != other.version || self.git != other.git {
            return Some(Difference::Build(self.build(), other.build()));
        }
        first_difference(&self.grid, &other.grid).map(|key| {
            let show = |g: &Value| {
                g.get(&key)
                    .map_or_else(|| "nothing".to_string(), Value::to_string)
            };
            let (a, b) = (show(&self.grid), show(&other.grid));
            Difference::Grid { key, a, b }
        })
    }

    /// Why `self` (in `here`) and `other` (in `there`) are not shards of one run of one
    /// build, if they are not.
    pub fn same_run(&self, here: &Path, other: &Self, there: &Path) -> Result<(), String> {
        let (a, b) = (here.display(), there.display());
        match self.difference(other) {
            None => Ok(()),
            Some(Difference::Kind(x, y)) => Err(format!("{a} holds a {x} run but {b} a {y} run")),
            Some(Difference::Build(x, y)) => Err(format!(
                "{a} and {b} come from different builds: {x} against {y}; rebuild one and \
                 rerun its shard"
            )),
            Some(Difference::Grid { key, a: x, b: y }) => Err(format!(
                "{a} and {b} are shards of different {} grids: `{key}` is {x} against {y}",
                self.kind.name()
            )),
        }
    }

    /// Reads `dir/manifest.json`.
    pub fn read(dir: &Path) -> Result<Self, LabError> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                LabError::Invalid(format!(
                    "{}: not a lab output folder (it has no {MANIFEST}; sweep, animate and \
                     scaling write one)",
                    dir.display()
                ))
            } else {
                LabError::io(&path)(e)
            }
        })?;
        serde_json::from_str(&text)
            .map_err(|e| LabError::Invalid(format!("{}: {e}", path.display())))
    }

    /// Writes `dir/manifest.json`.
    pub fn write(&self, dir: &Path) -> Result<(), LabError> {
        write_text(&dir.join(MANIFEST), &serde_json::to_string_pretty(self)?)
    }
}

/// How two manifests differ.
#[derive(Clone, Debug, PartialEq)]
pub enum Difference {
    /// Written by different commands.
    Kind(String, String),
    /// Written by different builds (version and git commit).
    Build(String, String),
    /// Of different grids: the first differing key and its two values.
    Grid { key: String, a: String, b: String },
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Difference::Kind(a, b) => write!(f, "a {a} run against a {b} run"),
            Difference::Build(a, b) => write!(f, "build {a} against {b}"),
            Difference::Grid { key, a, b } => write!(f, "`{key}` is {a} against {b}"),
        }
    }
}

/// The first top-level key (in order) whose values differ between two grid objects.
fn first_difference(a: &Value, b: &Value) -> Option<String> {
    match (a.as_object(), b.as_object()) {
        (Some(x), Some(y)) => x
            .keys()
            .chain(y.keys())
            .find(|k| x.get(*k) != y.get(*k))
            .cloned(),
        _ => (a != b).then(|| "grid".to_string()),
    }
}

/// How a lab run is split and whether it continues an earlier one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunControl {
    /// The slice of the measurements to run.
    pub shard: Shard,
    /// Keep the rows already in the folder's journal and skip their measurements.
    pub resume: bool,
}

impl Default for RunControl {
    fn default() -> Self {
        Self {
            shard: Shard::WHOLE,
            resume: false,
        }
    }
}

/// How a run into a folder ended.
#[derive(Clone, Debug)]
pub enum RunOutcome<R> {
    /// Every measurement of the shard was already in the folder, and so were its summary
    /// files: nothing was measured or written.
    NothingToDo { rows: usize },
    /// Measurements were made (or the summary files were missing) and the folder written.
    Ran {
        /// Measurements made by this run.
        measured: usize,
        result: Box<R>,
        written: Vec<std::path::PathBuf>,
    },
}

/// Opens `dir` for the run `manifest` describes: creates it, checks that a resumed folder
/// holds the same run (same command, grid, shard and build), writes the manifest and opens
/// the journal `rows.jsonl`, returning it with the rows it keeps (none unless resuming).
pub fn open_run<T: serde::de::DeserializeOwned>(
    dir: &Path,
    manifest: &Manifest,
    resume: bool,
) -> Result<(Journal, Vec<T>), LabError> {
    create_dir(dir)?;
    let keep = resume && dir.join(MANIFEST).exists();
    if keep {
        let old = Manifest::read(dir)?;
        let reason = match manifest.difference(&old) {
            Some(d) => Some(format!(
                "{} holds another {} run ({d}, this run against the folder's)",
                dir.display(),
                old.kind.name()
            )),
            None if old.shard != manifest.shard => Some(format!(
                "{} holds shard {} but this is shard {}",
                dir.display(),
                old.shard,
                manifest.shard
            )),
            None => None,
        };
        if let Some(reason) = reason {
            return Err(LabError::Invalid(format!(
                "cannot resume: {reason}; use another output folder, or drop --resume to \
                 start over"
            )));
        }
    }
    manifest.write(dir)?;
    Journal::open(&dir.join(ROWS), keep)
}

/// The name of the machine this process runs on (`unknown` when it cannot be read).
pub fn host_name() -> &'static str {
    static HOST: OnceLock<String> = OnceLock::new();
    HOST.get_or_init(|| {
        let from_file = |p: &str| std::fs::read_to_string(p).ok();
        ["/proc/sys/kernel/hostname", "/etc/hostname"]
            .into_iter()
            .filter_map(from_file)
            .chain(
                ["HOSTNAME", "COMPUTERNAME"]
                    .map(|v| std::env::var(v).ok())
                    .into_iter()
                    .flatten(),
            )
            .map(|s| s.trim().to_string())
            .find(|s| !s.is_empty())
            .unwrap_or_else(|| "unknown".into())
    })
}

/// The worker threads of the pool renders run on.
pub fn thread_count() -> usize {
    rayon::current_num_threads()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifests_name_their_first_difference() {
        let grid = |filters: &[&str]| serde_json::json!({"scenes": ["a"], "filters": filters});
        let a = Manifest::new(RunKind::Sweep, Shard::WHOLE, &grid(&["box"])).unwrap();
        let (x, y) = (Path::new("x"), Path::new("y"));
        assert_eq!(a.same_run(x, &a, y), Ok(()));
        let b = Manifest::new(RunKind::Sweep, Shard::WHOLE, &grid(&["box", "tent2"])).unwrap();
        let e = a.same_run(x, &b, y).unwrap_err();
        assert!(
            e.contains("different sweep grids") && e.contains("`filters`"),
            "{e}"
        );
        let mut c = a.clone();
        c.git = Some("0123456789abcdef0123".into());
        let e = a.same_run(x, &c, y).unwrap_err();
        assert!(
            e.contains("different builds") && e.contains("0123456789ab"),
            "{e}"
        );
        let mut d = a.clone();
        d.kind = RunKind::Scaling;
        assert!(a.same_run(x, &d, y).unwrap_err().contains("scaling run"));
        assert!(!host_name().is_empty());
    }
}
