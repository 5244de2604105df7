//! The lab at scale (DESIGN §11): a sweep, an animation and a scaling study split into shards
//! and merged give the rows of a single-process run, the same errors bit for bit; `merge`
//! refuses missing, duplicated, unfinished or foreign shards and shards of other grids or
//! builds, and warns when shards ran on different hosts; rows are durable as they finish — a
//! sweep killed (SIGKILL) at a random row and resumed gives the rows of an uninterrupted run,
//! and resuming a finished sweep does nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use indicatif::ProgressBar;
use prefilter::filter::Filter;
use prefilter::lab::Measurement;
use prefilter::lab::animate::{AnimateOptions, FrameRow, animate_in};
use prefilter::lab::journal::{Journal, read_lines};
use prefilter::lab::manifest::{RunControl, RunOutcome};
use prefilter::lab::merge::merge;
use prefilter::lab::scaling::{ScalingOptions, ScalingRow};
use prefilter::lab::shard::Shard;
use prefilter::lab::sweep::{self, SweepOptions};
use prefilter::raster::Method;
use prefilter::scene::source::SceneSource;

mod common;

use common::TempDir;

fn methods(specs: &[&str]) -> Vec<Method> {
    specs.iter().map(|s| s.parse().unwrap()).collect()
}

fn control(index: u32, count: u32, resume: bool) -> RunControl {
    RunControl {
        shard: Shard::new(index, count).unwrap(),
        resume,
    }
}

/// A tiny sweep: two scenes at 32², three methods, two filters.
fn tiny_sweep() -> SweepOptions {
    SweepOptions {
        scenes: vec!["slender-triangle".into(), "behind-edge".into()],
        methods: methods(&["point", "supersample/grid:2", "records"]),
        filters: vec![Filter::Box, Filter::Tent2],
        size: (32, 32),
        repeats: 1,
        reference_samples: 16,
    }
}

fn run_sweep(dir: &Path, options: &SweepOptions, c: RunControl) -> RunOutcome<sweep::SweepResult> {
    sweep::run_in(dir, options, c, &ProgressBar::hidden()).unwrap()
}

/// Everything of a row but its times and where they were taken, floats as bits.
fn errors(m: &Measurement) -> String {
    let bits = [
        m.bytes_per_pixel,
        m.rmse,
        m.psnr_db,
        m.max_abs,
        m.edge_rmse,
        m.edge_max_abs,
        m.energy_relative,
        m.ssim,
    ]
    .map(f64::to_bits);
    format!(
        "{} {} {} {}x{} {} {} {} r{} s{} f{} o{} {bits:?} {:?} {:?}",
        m.scene,
        m.filter,
        m.spec,
        m.width,
        m.height,
        m.name,
        m.family,
        m.label,
        m.repeats,
        m.samples,
        m.fragments,
        m.overflows,
        m.seam.map(|(a, b)| (a.to_bits(), b.to_bits())),
        m.notes
    )
}

fn rows_of(dir: &Path) -> Vec<Measurement> {
    read_lines(&dir.join("rows.jsonl")).unwrap().0
}

/// The rows' errors in grid order.
fn sorted_errors(mut rows: Vec<Measurement>, grid: &sweep::SweepGrid) -> Vec<String> {
    let keys = grid.keys();
    rows.sort_by_key(|m| keys.iter().position(|k| *k == sweep::row_key(m)));
    rows.iter().map(errors).collect()
}

/// The whole sweep and its three shards, each in its own folder under `tmp`.
fn whole_and_shards(tmp: &TempDir, options: &SweepOptions) -> (PathBuf, Vec<PathBuf>) {
    let whole = tmp.join("whole");
    run_sweep(&whole, options, RunControl::default());
    let shards: Vec<PathBuf> = (1..=3)
        .map(|i| {
            let dir = tmp.join(format!("shard-{i}"));
            run_sweep(&dir, options, control(i, 3, false));
            dir
        })
        .collect();
    (whole, shards)
}

#[test]
fn a_sweep_in_three_shards_merges_to_the_whole_sweep_row_for_row() {
    let tmp = TempDir::new("shard", "sweep3");
    let options = tiny_sweep();
    let grid = sweep::SweepGrid::of(&options).unwrap();
    let (whole, shards) = whole_and_shards(&tmp, &options);
    let n = grid.keys().len();
    assert_eq!(n, 12);
    let whole_rows = rows_of(&whole);
    assert_eq!(whole_rows.len(), n);
    // Each shard holds its own slice, written as a complete folder; together all of them.
    let mut total = 0;
    for (i, dir) in shards.iter().enumerate() {
        let rows = rows_of(dir);
        let shard = Shard::new(i as u32 + 1, 3).unwrap();
        assert!(rows.iter().all(|m| shard.owns(&sweep::row_key(m))));
        for f in ["manifest.json", "sweep.csv", "sweep.json", "README.md"] {
            assert!(dir.join(f).is_file(), "{}: {f}", dir.display());
        }
        let readme = std::fs::read_to_string(dir.join("README.md")).unwrap();
        assert!(readme.contains(&format!("shard {shard}")), "{readme}");
        total += rows.len();
    }
    assert_eq!(total, n);

    let merged = tmp.join("merged");
    let report = merge(&shards, &merged).unwrap();
    assert_eq!((report.shards, report.rows), (3, n));
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    let merged_rows = rows_of(&merged);
    assert_eq!(
        sorted_errors(merged_rows, &grid),
        sorted_errors(whole_rows.clone(), &grid)
    );
    // The summary files are drawn from the merged rows: the CSV lists them all in grid order.
    let csv = std::fs::read_to_string(merged.join("sweep.csv")).unwrap();
    let whole_csv = std::fs::read_to_string(whole.join("sweep.csv")).unwrap();
    let column = |text: &str, c: usize| -> Vec<String> {
        text.lines()
            .map(|l| l.split(',').nth(c).unwrap().to_string())
            .collect()
    };
    // scene, filter, spec and RMSE columns.
    for c in [0, 1, 4, 17] {
        assert_eq!(column(&csv, c), column(&whole_csv, c), "column {c}");
    }
    for f in [
        "README.md",
        "choosing-a-method.md",
        "references.jsonl",
        "charts/all-scenes/box-time-vs-error.png",
        "charts/behind-edge/tent2-memory-vs-error.svg",
    ] {
        assert!(merged.join(f).is_file(), "{f}");
    }
    let readme = std::fs::read_to_string(merged.join("README.md")).unwrap();
    assert!(!readme.contains("This folder is shard"), "{readme}");
    // The Pareto choices follow the times, so only their groups are the whole sweep's: every
    // scene and filter, and all scenes together.
    let choosing = std::fs::read_to_string(merged.join("choosing-a-method.md")).unwrap();
    for group in ["all 2 scenes", "slender-triangle", "behind-edge"] {
        for filter in ["box", "tent2"] {
            let row = format!("| {group} | {filter} | `");
            assert!(choosing.contains(&row), "{row} in {choosing}");
        }
    }
    // The in-memory sweep measures the same.
    let in_memory = sweep::run(&options, &ProgressBar::hidden()).unwrap();
    assert_eq!(
        sorted_errors(in_memory.rows, &grid),
        sorted_errors(whole_rows, &grid)
    );
    // Adding a method leaves every other measurement in its shard.
    let mut more = options.clone();
    more.methods.push("scanline/4".parse().unwrap());
    let more_dir = tmp.join("more-1");
    run_sweep(&more_dir, &more, control(1, 3, false));
    let before: Vec<String> = rows_of(&shards[0])
        .iter()
        .map(|m| m.spec.clone() + &m.scene + &m.filter)
        .collect();
    let after: Vec<String> = rows_of(&more_dir)
        .iter()
        .filter(|m| m.family != "scanline")
        .map(|m| m.spec.clone() + &m.scene + &m.filter)
        .collect();
    assert_eq!(before, after);
}

/// Copies the files of a folder (recursively) to a new one.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

fn refused(dirs: &[&PathBuf], out: &Path, needles: &[&str]) {
    let dirs: Vec<PathBuf> = dirs.iter().map(|d| (*d).clone()).collect();
    let e = merge(&dirs, out).unwrap_err().to_string();
    for n in needles {
        assert!(e.contains(n), "`{n}` not in: {e}");
    }
}

#[test]
fn merge_refuses_missing_duplicated_unfinished_foreign_and_mismatched_shards() {
    let tmp = TempDir::new("shard", "refuse");
    let options = tiny_sweep();
    let (_, s) = whole_and_shards(&tmp, &options);
    let out = tmp.join("out");
    refused(
        &[&s[0], &s[1]],
        &out,
        &["shard 3/3 missing", "given: 1/3, 2/3"],
    );
    refused(
        &[&s[0], &s[1], &s[1], &s[2]],
        &out,
        &["shard 2/3 is given twice"],
    );
    refused(&[], &out, &["no shard folders"]);
    refused(
        &[&s[0], &s[1], &s[2]],
        &s[1],
        &["output folder", "one of the shards"],
    );

    // A shard of another grid (one filter fewer).
    let mut other = options.clone();
    other.filters.pop();
    let foreign = tmp.join("foreign-3");
    run_sweep(&foreign, &other, control(3, 3, false));
    refused(
        &[&s[0], &s[1], &foreign],
        &out,
        &["different sweep grids", "`filters`"],
    );
    // Another count.
    let four = tmp.join("four");
    run_sweep(&four, &options, control(3, 4, false));
    refused(&[&s[0], &s[1], &four], &out, &["shard 3/4"]);
    // Another build.
    let rebuilt = tmp.join("rebuilt-3");
    copy_dir(&s[2], &rebuilt);
    let manifest = rebuilt.join("manifest.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&text).unwrap();
    m["git"] = "0000000000000000000000000000000000000000".into();
    std::fs::write(&manifest, m.to_string()).unwrap();
    refused(
        &[&s[0], &s[1], &rebuilt],
        &out,
        &["different builds", "000000000000"],
    );
    // Not a lab folder.
    refused(
        &[&s[0], &s[1], &tmp.join("nowhere")],
        &out,
        &["no manifest.json"],
    );

    // An unfinished shard: its last row lost.
    let cut = tmp.join("cut-2");
    copy_dir(&s[1], &cut);
    let rows = std::fs::read_to_string(cut.join("rows.jsonl")).unwrap();
    let kept: Vec<&str> = rows.lines().collect();
    assert!(kept.len() >= 2, "shard 2/3 has {} rows", kept.len());
    std::fs::write(
        cut.join("rows.jsonl"),
        kept[..kept.len() - 1].join("\n") + "\n",
    )
    .unwrap();
    refused(
        &[&s[0], &cut, &s[2]],
        &out,
        &[
            "shard 2/3) is not finished",
            "1 of its",
            "--shard 2/3 --resume",
        ],
    );
    // A row of shard 1 in shard 2's journal.
    let stray = tmp.join("stray-2");
    copy_dir(&s[1], &stray);
    let first_row = std::fs::read_to_string(s[0].join("rows.jsonl")).unwrap();
    let first_row = first_row.lines().next().unwrap();
    let mut rows = std::fs::read_to_string(stray.join("rows.jsonl")).unwrap();
    rows.push_str(first_row);
    rows.push('\n');
    std::fs::write(stray.join("rows.jsonl"), rows).unwrap();
    refused(&[&s[0], &stray, &s[2]], &out, &["belongs to shard 1/3"]);
    // A reference that is not the same image where it was rendered again.
    let drift = tmp.join("drift-2");
    copy_dir(&s[1], &drift);
    let references = |d: &Path| -> Vec<sweep::ReferenceRun> {
        read_lines(&d.join("references.jsonl")).unwrap().0
    };
    let mut refs = references(&drift);
    let elsewhere: Vec<sweep::ReferenceRun> = references(&s[0])
        .into_iter()
        .chain(references(&s[2]))
        .collect();
    let shared = refs
        .iter_mut()
        .find(|r| {
            elsewhere
                .iter()
                .any(|o| o.scene == r.scene && o.filter == r.filter)
        })
        .expect("some scene × filter has rows in shard 2 and another");
    shared.image_hash = "0123456789abcdef".into();
    prefilter::lab::journal::write_lines(&drift.join("references.jsonl"), &refs).unwrap();
    refused(&[&s[0], &drift, &s[2]], &out, &["differ", "not comparable"]);
    assert!(!out.exists(), "a refused merge wrote {}", out.display());

    // Shards of different hosts merge, with a warning and axes that say so.
    let elsewhere = tmp.join("elsewhere-2");
    copy_dir(&s[1], &elsewhere);
    let rows = std::fs::read_to_string(elsewhere.join("rows.jsonl")).unwrap();
    let host = prefilter::lab::manifest::host_name();
    let needle = format!("\"host\":{}", serde_json::to_string(host).unwrap());
    std::fs::write(
        elsewhere.join("rows.jsonl"),
        rows.replace(&needle, "\"host\":\"far-away\""),
    )
    .unwrap();
    let report = merge(&[s[0].clone(), elsewhere, s[2].clone()], &out).unwrap();
    assert_eq!(report.hosts.len(), 2, "{:?}", report.hosts);
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.contains("2 hosts") && w.contains("far-away")),
        "{:?}",
        report.warnings
    );
    let svg =
        |name: &str| std::fs::read_to_string(out.join("charts/all-scenes").join(name)).unwrap();
    assert!(svg("box-time-vs-error.svg").contains("per-shard host"));
    assert!(!svg("box-memory-vs-error.svg").contains("per-shard host"));
    let whole_svg =
        std::fs::read_to_string(tmp.join("whole/charts/all-scenes/box-time-vs-error.svg")).unwrap();
    assert!(!whole_svg.contains("per-shard host"));
}

#[test]
fn resume_refuses_a_folder_of_another_run_and_keeps_its_rows_otherwise() {
    let tmp = TempDir::new("shard", "resume-other");
    let options = tiny_sweep();
    let dir = tmp.join("run");
    run_sweep(&dir, &options, control(1, 2, false));
    let mut other = options.clone();
    other.size = (24, 24);
    let e = sweep::run_in(&dir, &other, control(1, 2, true), &ProgressBar::hidden())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cannot resume")
            && e.contains("another sweep run")
            && e.contains("is 24 against 32"),
        "{e}"
    );
    let e = sweep::run_in(&dir, &options, control(2, 2, true), &ProgressBar::hidden())
        .unwrap_err()
        .to_string();
    assert!(e.contains("holds shard 1/2"), "{e}");
    match run_sweep(&dir, &options, control(1, 2, true)) {
        RunOutcome::NothingToDo { rows } => assert_eq!(rows, rows_of(&dir).len()),
        other => panic!("{other:?}"),
    }
    // Without --resume the run starts over.
    match run_sweep(&dir, &options, control(1, 2, false)) {
        RunOutcome::Ran { measured, .. } => assert_eq!(measured, rows_of(&dir).len()),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_torn_last_line_is_cut_and_the_journal_goes_on() {
    let tmp = TempDir::new("shard", "journal");
    let path = tmp.join("rows.jsonl");
    let (mut j, rows) = Journal::open::<Vec<u32>>(&path, false).unwrap();
    assert!(rows.is_empty());
    j.append(&vec![1u32, 2]).unwrap();
    j.append(&vec![3u32]).unwrap();
    drop(j);
    // A kill in the middle of the third line.
    let mut text = std::fs::read(&path).unwrap();
    text.extend_from_slice(b"[4, 5");
    std::fs::write(&path, text).unwrap();
    let (mut j, rows) = Journal::open::<Vec<u32>>(&path, true).unwrap();
    assert_eq!(rows, vec![vec![1, 2], vec![3]]);
    j.append(&vec![6u32]).unwrap();
    drop(j);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "[1,2]\n[3]\n[6]\n");
    // A complete line that does not parse is an error naming the file and the line.
    std::fs::write(&path, "[1]\n\n{oops}\n").unwrap();
    let e = read_lines::<Vec<u32>>(&path).unwrap_err().to_string();
    assert!(e.contains("rows.jsonl") && e.contains("line 3"), "{e}");
    assert_eq!(
        read_lines::<Vec<u32>>(&tmp.join("none.jsonl")).unwrap(),
        (Vec::new(), 0)
    );
    // Without keeping, the journal starts over.
    let (_, rows) = Journal::open::<Vec<u32>>(&path, false).unwrap();
    assert!(rows.is_empty());
    assert_eq!(std::fs::metadata(&path).unwrap().len(), 0);
}

fn prefilter() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_prefilter"));
    c.stdin(Stdio::null());
    c
}

const KILL_ARGS: &[&str] = &[
    "--threads",
    "1",
    "sweep",
    "--scenes",
    "slender-triangle,behind-edge,small-objects",
    "--methods",
    "point,supersample/grid:2,scanline/16,records",
    "--filters",
    "box",
    "--size",
    "48x48",
    "--repeats",
    "40",
    "--reference-samples",
    "16",
    "-q",
];

fn line_count(path: &Path) -> usize {
    std::fs::read(path)
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
        .unwrap_or(0)
}

#[test]
fn a_sweep_killed_at_a_random_row_resumes_to_the_rows_of_an_uninterrupted_one() {
    let tmp = TempDir::new("shard", "kill");
    let whole = tmp.join("whole");
    let out = prefilter()
        .args(KILL_ARGS)
        .arg("-o")
        .arg(&whole)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let n = line_count(&whole.join("rows.jsonl"));
    assert_eq!(n, 12);

    // Kill after a row chosen by the clock (printed, to reproduce a failure).
    let seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as usize;
    let after = 1 + seed % (n - 2);
    println!("killing after {after} of {n} rows");
    let dir = tmp.join("killed");
    let mut child = prefilter()
        .args(KILL_ARGS)
        .arg("-o")
        .arg(&dir)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let rows = dir.join("rows.jsonl");
    let start = Instant::now();
    while line_count(&rows) < after {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before it was killed"
        );
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no rows after 2 minutes"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    let killed_while_running = child.try_wait().unwrap().is_none();
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = line_count(&rows);
    assert!(kept >= after && kept < n, "{kept} rows after the kill");
    assert!(killed_while_running);
    assert!(!dir.join("sweep.json").exists());

    let resumed = prefilter()
        .args(KILL_ARGS)
        .args(["--resume", "-o"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&resumed.stdout);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert!(
        stdout.contains(&format!(", {} new ->", n - kept)),
        "{stdout}"
    );
    let grid: sweep::SweepGrid =
        serde_json::from_value(prefilter::lab::manifest::Manifest::read(&dir).unwrap().grid)
            .unwrap();
    assert_eq!(
        sorted_errors(rows_of(&dir), &grid),
        sorted_errors(rows_of(&whole), &grid)
    );
    let references = |d: &Path| -> Vec<String> {
        let r: Vec<sweep::ReferenceRun> = read_lines(&d.join("references.jsonl")).unwrap().0;
        r.iter()
            .map(|r| format!("{} {} {}", r.scene, r.filter, r.image_hash))
            .collect()
    };
    assert_eq!(references(&dir), references(&whole));

    // A finished sweep resumed: nothing measured, nothing written.
    let journal = std::fs::read(&rows).unwrap();
    let summary = std::fs::metadata(dir.join("sweep.json"))
        .unwrap()
        .modified()
        .unwrap();
    let again = prefilter()
        .args(KILL_ARGS)
        .args(["--resume", "-o"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&again.stdout);
    assert!(
        again.status.success() && stdout.contains("nothing to do"),
        "{stdout}"
    );
    assert_eq!(std::fs::read(&rows).unwrap(), journal);
    assert_eq!(
        std::fs::metadata(dir.join("sweep.json"))
            .unwrap()
            .modified()
            .unwrap(),
        summary
    );
}

#[test]
fn an_animation_in_two_shards_merges_to_the_whole_animation() {
    let tmp = TempDir::new("shard", "animate");
    let source = SceneSource::parse("small-objects").unwrap();
    let options = AnimateOptions {
        methods: methods(&["point", "supersample/grid:2"]),
        filter: Filter::Box,
        frames: 4,
        step: 0.5,
        size: Some((32, 32)),
        reference_samples: 16,
    };
    let run = |dir: &Path, c: RunControl| {
        animate_in(dir, &source, &options, c, &ProgressBar::hidden()).unwrap()
    };
    let whole = tmp.join("whole");
    let RunOutcome::Ran {
        result: animation, ..
    } = run(&whole, RunControl::default())
    else {
        panic!("a fresh run renders");
    };
    assert_eq!(animation.tracks.len(), 3);
    let shards: Vec<PathBuf> = (1..=2)
        .map(|i| {
            let dir = tmp.join(format!("shard-{i}"));
            run(&dir, control(i, 2, false));
            assert!(dir.join("README.md").is_file());
            dir
        })
        .collect();
    let frames = |d: &Path| -> Vec<String> {
        let mut rows: Vec<FrameRow> = read_lines(&d.join("rows.jsonl")).unwrap().0;
        rows.sort_by_key(|r| (r.spec.clone(), r.frame));
        rows.iter()
            .map(|r| format!("{} {} {} {}", r.spec, r.frame, r.label, r.image_hash))
            .collect()
    };
    assert_eq!(frames(&shards[0]).len() + frames(&shards[1]).len(), 3 * 4);
    let merged = tmp.join("merged");
    let report = merge(&shards, &merged).unwrap();
    assert_eq!(report.rows, 12);
    assert_eq!(frames(&merged), frames(&whole));
    // Every temporal figure of the merged frames is the whole run's, digit for digit.
    let csv = |d: &Path| std::fs::read_to_string(d.join("temporal.csv")).unwrap();
    assert_eq!(csv(&merged), csv(&whole));
    assert!(csv(&merged).lines().count() == 1 + 3 * 4);
    for f in [
        "point.gif",
        "supersample_grid-2.gif",
        "error.png",
        "temporal.json",
    ] {
        assert!(merged.join(f).is_file(), "{f}");
    }
    assert!(!merged.join("README.md").exists());
    // A frame whose image was replaced is refused.
    let row: FrameRow = read_lines(&merged.join("rows.jsonl")).unwrap().0.remove(0);
    let other: FrameRow = read_lines(&merged.join("rows.jsonl")).unwrap().0.remove(1);
    std::fs::copy(merged.join(&other.image), merged.join(&row.image)).unwrap();
    let e = merge(std::slice::from_ref(&merged), &tmp.join("again"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not the one rendered"), "{e}");
    match run(
        &whole,
        RunControl {
            resume: true,
            ..RunControl::default()
        },
    ) {
        RunOutcome::NothingToDo { rows } => assert_eq!(rows, 12),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_scaling_study_in_two_shards_merges_to_the_whole_study() {
    let tmp = TempDir::new("shard", "scaling");
    let mut options = ScalingOptions::quick(methods(&["point", "records"]));
    options.triangles = vec![500, 1000, 2000];
    options.triangles_size = (64, 36);
    options.sizes = vec![(32, 32), (48, 48), (64, 64)];
    let run = |dir: &Path, c: RunControl| {
        prefilter::lab::scaling::run_in(dir, &options, c, &ProgressBar::hidden()).unwrap()
    };
    let whole = tmp.join("whole");
    let RunOutcome::Ran { result, .. } = run(&whole, RunControl::default()) else {
        panic!("a fresh run measures");
    };
    let shards: Vec<PathBuf> = (1..=2)
        .map(|i| {
            let dir = tmp.join(format!("shard-{i}"));
            run(&dir, control(i, 2, false));
            dir
        })
        .collect();
    let merged = tmp.join("merged");
    merge(&shards, &merged).unwrap();
    let counts = |d: &Path| -> Vec<String> {
        let rows: Vec<ScalingRow> = read_lines(&d.join("rows.jsonl")).unwrap().0;
        let mut v: Vec<String> = rows
            .iter()
            .map(|r| {
                format!(
                    "{} {} {} {} {} {}",
                    r.key(),
                    r.triangles,
                    r.bytes,
                    r.tagged_pixels,
                    r.fragments,
                    r.overflows
                )
            })
            .collect();
        v.sort();
        v
    };
    assert_eq!(counts(&merged), counts(&whole));
    // The fits come from the merged rows: the memory exponents are the whole study's.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(merged.join("scaling.json")).unwrap())
            .unwrap();
    let fits = json["fits"].as_array().unwrap();
    assert_eq!(fits.len(), result.fits.len());
    for (f, g) in fits.iter().zip(&result.fits) {
        let exponent = f["bytes"]["exponent"].as_f64().unwrap();
        assert_eq!(exponent.to_bits(), g.bytes.unwrap().exponent.to_bits());
    }
    assert!(
        merged.join("scaling.md").is_file() && merged.join("charts/time-vs-pixels.png").is_file()
    );
}
