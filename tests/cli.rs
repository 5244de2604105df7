//! The `prefilter` binary end to end (`std::process::Command` on `CARGO_BIN_EXE_prefilter`):
//! `render` writes PNG and EXR images of the right size (the EXR holding exactly the linear
//! image the library renders), `--stats` writes the phases as JSON, and every bad input —
//! broken glTF files of several kinds, an unknown scene or method, an image too large —
//! exits non-zero with a message that names the culprit and the reason, never a panic
//! (DESIGN §10).

use std::path::Path;
use std::process::{Command, Output};

use prefilter::filter::Filter;
use prefilter::geometry::project;
use prefilter::imaging::read_image;
use prefilter::raster::Method;
use prefilter::scene::patterns;
use serde_json::{Value, json};

mod common;

use common::{Doc, TempDir, UNSIGNED_SHORT};

fn prefilter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_prefilter"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Runs a command that must fail cleanly: non-zero exit, one `error:` message containing every
/// one of `needles`, no panic. Returns the message.
fn fails_with(args: &[&str], needles: &[&str]) -> String {
    let out = prefilter(args);
    let err = stderr(&out);
    assert!(!out.status.success(), "{args:?} succeeded: {err}");
    assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in: {err}");
    }
    err
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn render_builtin_writes_png_and_exr_of_the_requested_size() {
    let dir = TempDir::new("cli", "images");
    let (png, exr) = (dir.join("cube.png"), dir.join("cube.exr"));
    for path in [&png, &exr] {
        let out = prefilter(&[
            "render",
            "rounded-cube",
            "--size",
            "64x48",
            "-o",
            path_str(path),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let line = String::from_utf8_lossy(&out.stdout);
        assert!(
            line.starts_with("rounded-cube: 64x48 with records"),
            "{line}"
        );
    }
    let decoded = image::open(&png).unwrap();
    assert_eq!((decoded.width(), decoded.height()), (64, 48));
    assert!(matches!(decoded, image::DynamicImage::ImageRgb8(_)));
    // The EXR is the linear image the library renders, bit for bit.
    let from_exr = read_image(&exr).unwrap();
    let scene = (patterns::find("rounded-cube").unwrap().build)(64, 48, 0.0);
    let records: Method = "records".parse().unwrap();
    let library = records
        .render(&project(&scene, 64, 48), Filter::Box)
        .unwrap()
        .image;
    assert_eq!((from_exr.width, from_exr.height), (64, 48));
    assert_eq!(from_exr.pixels, library.pixels);
    // Not a blank image: the cube and the background are both there.
    let distinct: std::collections::HashSet<[u32; 3]> = from_exr
        .pixels
        .iter()
        .map(|p| p.to_array().map(f32::to_bits))
        .collect();
    assert!(distinct.len() > 50, "{} colours", distinct.len());
}

#[test]
fn stats_json_lists_the_phases() {
    let dir = TempDir::new("cli", "stats");
    let (png, stats) = (dir.join("edge.png"), dir.join("stats.json"));
    let out = prefilter(&[
        "render",
        "behind-edge",
        "--method",
        "records",
        "--size",
        "40x30",
        "-o",
        path_str(&png),
        "--stats",
        path_str(&stats),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    assert!(
        json["method"].as_str().unwrap().starts_with("records"),
        "{json}"
    );
    let phases: Vec<&str> = json["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            assert!(p["time"].as_f64().unwrap() >= 0.0, "{p}");
            p["name"].as_str().unwrap()
        })
        .collect();
    // `prepare` first: the scene's adjacent-polygon list, built once per scene.
    assert_eq!(phases, ["prepare", "tag+samples", "setup", "bands"]);
    assert!(json["tagged_pixels"].as_u64().unwrap() > 0, "{json}");
    assert!(json["fragments"].as_u64().unwrap() > 0, "{json}");
    assert!(json["bytes"].as_u64().unwrap() > 0, "{json}");
}

/// A valid one-triangle `.glb` with a camera (used by the glTF tests below).
fn triangle_doc(position: [f32; 3]) -> Doc {
    let mut d = Doc::new();
    let p = d.vec3(&[position, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let i = d.indices(&[0, 1, 2], UNSIGNED_SHORT);
    d.mesh_node(
        json!([{"attributes": {"POSITION": p}, "indices": i}]),
        json!({}),
    );
    d.json["cameras"] = json!([{"type": "perspective",
        "perspective": {"yfov": 0.8, "znear": 0.1}, "extras": {"width": 32, "height": 24}}]);
    let cn = d.push(
        "nodes",
        json!({"camera": 0, "translation": [0.3, 0.3, 3.0]}),
    );
    d.root(cn);
    d
}

#[test]
fn render_gltf_file_with_scene_and_camera_flags() {
    let dir = TempDir::new("cli", "gltf");
    let glb = dir.join("tri.glb");
    std::fs::write(&glb, triangle_doc([0.0, 0.0, 0.0]).glb()).unwrap();
    let png = dir.join("tri.png");
    let out = prefilter(&[
        "render",
        path_str(&glb),
        "--scene",
        "0",
        "--camera",
        "0",
        "-o",
        path_str(&png),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let line = String::from_utf8_lossy(&out.stdout);
    assert!(line.starts_with("tri: 32x24 with "), "{line}");
    let decoded = image::open(&png).unwrap();
    assert_eq!(
        (decoded.width(), decoded.height()),
        (32, 24),
        "camera extras size"
    );
    // Out-of-range flags name the file and what is missing.
    fails_with(
        &[
            "render",
            path_str(&glb),
            "--camera",
            "3",
            "-o",
            path_str(&png),
        ],
        &["tri.glb", "camera node 3 does not exist (1 available)"],
    );
    fails_with(
        &[
            "render",
            path_str(&glb),
            "--scene",
            "2",
            "-o",
            path_str(&png),
        ],
        &["tri.glb", "scene 2 does not exist (1 available)"],
    );
}

#[test]
fn broken_gltf_files_fail_with_the_file_name_and_the_reason() {
    let dir = TempDir::new("cli", "broken");
    let out_png = dir.join("out.png");
    let good = triangle_doc([0.0, 0.0, 0.0]);
    let mut unknown_ext = good.clone();
    unknown_ext.json["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    unknown_ext.json["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    let mut short = good.glb();
    short.truncate(short.len() - 20);
    // (file name, its bytes (`None`: not written), what the message must say)
    type Case<'a> = (&'a str, Option<Vec<u8>>, Vec<&'a str>);
    let cases: Vec<Case> = vec![
        ("missing.glb", None, vec!["cannot read the file"]),
        (
            "magic.glb",
            Some(b"PNG\x89 definitely not glTF".to_vec()),
            vec!["not a glTF file", "bad magic"],
        ),
        (
            "nan.glb",
            Some(triangle_doc([f32::NAN, 0.0, 0.0]).glb()),
            vec!["POSITION", "NaN or infinite"],
        ),
        (
            "json.gltf",
            Some(b"{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [".to_vec()),
            vec!["bad glTF JSON at line 1"],
        ),
        (
            "draco.glb",
            Some(unknown_ext.glb()),
            vec![
                "required extension KHR_draco_mesh_compression is not supported",
                "KHR_lights_punctual",
            ],
        ),
        ("short.glb", Some(short), vec!["not a glTF file"]),
    ];
    for (name, bytes, reasons) in cases {
        let path = dir.join(name);
        if let Some(bytes) = bytes {
            std::fs::write(&path, bytes).unwrap();
        }
        let mut needles = vec![path_str(&path)];
        needles.extend(reasons);
        let err = fails_with(
            &["render", path_str(&path), "-o", path_str(&out_png)],
            &needles,
        );
        assert_eq!(err.lines().count(), 1, "one line: {err}");
    }
    assert!(!out_png.exists(), "no image is written for a broken file");
}

#[test]
fn unknown_scene_and_method_are_explained() {
    fails_with(
        &["render", "no-such-scene"],
        &[
            "unknown scene `no-such-scene`",
            "prefilter scenes",
            ".gltf/.glb",
        ],
    );
    fails_with(
        &["render", "rounded-cube", "--method", "bogus"],
        &[
            "method `bogus`",
            "unknown method",
            "point, supersample, records",
        ],
    );
    fails_with(
        &["render", "rounded-cube", "--method", "records/k=zero"],
        &["method `records/k=zero`", "k"],
    );
    // Clap's own usage errors exit with 2 and say what was wrong.
    let out = prefilter(&["render", "rounded-cube", "--filter", "sinc"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("sinc"), "{}", stderr(&out));
}

#[test]
fn huge_image_is_refused_up_front() {
    let dir = TempDir::new("cli", "huge");
    let png = dir.join("huge.png");
    let start = std::time::Instant::now();
    for scene in ["rounded-cube", "tessellated-plane"] {
        fails_with(
            &[
                "render",
                scene,
                "--size",
                "100000x100000",
                "-o",
                path_str(&png),
            ],
            &[
                "image size 100000x100000",
                "exceeds the limit of 268435456 pixels",
            ],
        );
    }
    // Refused before anything at that size is built or allocated.
    assert!(
        start.elapsed().as_secs_f64() < 10.0,
        "{:?}",
        start.elapsed()
    );
    assert!(!png.exists());
    // A glTF file asking for a huge size through its camera extras is refused too.
    let mut d = triangle_doc([0.0, 0.0, 0.0]);
    d.json["cameras"][0]["extras"] = json!({"width": 100000, "height": 100000});
    let glb = dir.join("huge.glb");
    std::fs::write(&glb, d.glb()).unwrap();
    // The loader's memory bound counts the image's pixels, so it refuses the file first.
    fails_with(
        &["render", path_str(&glb), "-o", path_str(&png)],
        &[
            "huge.glb: the 100000x100000 image its camera asks for (12 bytes per pixel) needs \
             about 120000000000 bytes",
            "more than the limit of 2147483648",
        ],
    );
}

#[test]
fn scenes_lists_every_builtin() {
    let out = prefilter(&["scenes"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    // One line a scene, then a blank line, a heading and one line per size parameter.
    let sized = patterns::all()
        .iter()
        .filter(|p| patterns::size_parameter(p.name).is_some())
        .count();
    assert_eq!(text.lines().count(), patterns::all().len() + 2 + sized);
    assert!(text.contains("deep-overlap:N"), "{text}");
    for p in patterns::all() {
        assert!(
            text.lines().any(|l| l.starts_with(p.name)),
            "{} missing",
            p.name
        );
    }
}

#[test]
fn records_knob_flags_equal_the_spec_options() {
    let dir = TempDir::new("cli", "knobs");
    let flags = dir.join("flags.exr");
    let spec = dir.join("spec.exr");
    let out = prefilter(&[
        "render",
        "behind-edge",
        "--size",
        "32x32",
        "--k",
        "2",
        "--mask-bits",
        "64",
        "--depth",
        "center",
        "--resolve",
        "masks",
        "-o",
        path_str(&flags),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = prefilter(&[
        "render",
        "behind-edge",
        "--size",
        "32x32",
        "--method",
        "records/k=2/mask=64/depth=center/resolve=masks",
        "-o",
        path_str(&spec),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (a, b) = (
        prefilter::imaging::read_image(&flags).unwrap(),
        prefilter::imaging::read_image(&spec).unwrap(),
    );
    assert_eq!(a, b);
    fails_with(
        &["render", "behind-edge", "--method", "point", "--k", "2"],
        &["--method records"],
    );
    fails_with(&["render", "behind-edge", "--mask-bits", "7x"], &["mask"]);
}

#[test]
fn bad_outputs_are_refused_before_the_render_naming_what_is_wrong() {
    let dir = TempDir::new("cli", "outputs");
    let d = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let render = |out: &str, extra: &[&str]| {
        let mut args = vec!["render", "behind-edge", "--size", "16x16", "-o", out];
        args.extend_from_slice(extra);
        args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let run = |args: &[String], needles: &[&str]| {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fails_with(&args, needles)
    };
    run(
        &render(&d("x.jpg"), &[]),
        &["x.jpg", "unknown extension (expected png or exr)"],
    );
    run(
        &render(&d("nodir/x.png"), &[]),
        &["folder", "nodir does not exist"],
    );
    run(&render(&d(""), &[]), &["is a folder, not a file"]);
    if Path::new("/sys/kernel").is_dir() {
        run(&render("/sys/x.png", &[]), &["folder /sys is not writable"]);
    }
    // The --stats file too, and before the image is written: nothing is left behind.
    let image = d("image.png");
    run(
        &render(&image, &["--stats", &d("nodir/stats.json")]),
        &["stats.json", "nodir does not exist"],
    );
    assert!(
        !Path::new(&image).exists(),
        "the image was written before the check"
    );
    let out = prefilter(&[
        "render",
        "behind-edge",
        "--size",
        "8x8",
        "-o",
        &d("good.png"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    for args in [
        vec!["compare", "behind-edge", "-o"],
        vec!["animate", "slender-triangle", "-o"],
        vec!["sweep", "-o"],
        vec!["gallery", "-o"],
        vec!["scaling", "-o"],
    ] {
        let mut args = args;
        let below_a_file = d("good.png/sub");
        args.push(&below_a_file);
        fails_with(&args, &["good.png", "is not a folder"]);
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_fails_the_command_and_leaves_the_earlier_files() {
    let dir = TempDir::new("cli", "full");
    let image = dir.join("image.png");
    let first = prefilter(&[
        "render",
        "behind-edge",
        "--size",
        "8x8",
        "-o",
        path_str(&image),
    ]);
    assert!(first.status.success(), "{}", stderr(&first));
    let good = std::fs::read(&image).unwrap();
    // --stats /dev/full: the command fails, and the image it rendered does not replace the
    // earlier one (both files are written before either is committed).
    fails_with(
        &[
            "render",
            "behind-edge",
            "--size",
            "16x16",
            "-o",
            path_str(&image),
            "--stats",
            "/dev/full",
        ],
        &["/dev/full", "No space left on device"],
    );
    assert_eq!(std::fs::read(&image).unwrap(), good);
    // An image on a full disk: the message is the disk's, not an encoder's "decoding".
    for ext in ["exr", "png"] {
        let full = dir.join(format!("full.{ext}"));
        std::os::unix::fs::symlink("/dev/full", &full).unwrap();
        let err = fails_with(
            &[
                "render",
                "behind-edge",
                "--size",
                "64x64",
                "-o",
                path_str(&full),
            ],
            &[&format!("full.{ext}"), "No space left on device"],
        );
        assert!(!err.contains("decoding"), "{err}");
    }
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[cfg(target_os = "linux")]
#[test]
fn a_process_killed_while_writing_leaves_the_earlier_image() {
    let dir = TempDir::new("cli", "killed");
    let image = dir.join("image.exr");
    let first = prefilter(&[
        "render",
        "behind-edge",
        "--size",
        "8x8",
        "-o",
        path_str(&image),
    ]);
    assert!(first.status.success(), "{}", stderr(&first));
    let good = std::fs::read(&image).unwrap();
    // A file-size limit of 64 blocks: the kernel kills the writer (SIGXFSZ) in the middle of
    // a 256×256 EXR (768 KiB of pixels).
    let out = Command::new("sh")
        .args([
            "-c",
            "ulimit -f 64 && exec \"$0\" render behind-edge --size 256x256 -o \"$1\"",
            env!("CARGO_BIN_EXE_prefilter"),
            path_str(&image),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success(), "the write was not cut off");
    assert_eq!(
        std::fs::read(&image).unwrap(),
        good,
        "the earlier image was damaged"
    );
}

/// Whether `path` holds a whole file of its kind: a PNG that decodes, JSON that parses, or
/// CSV whose last line ends.
fn complete(path: &Path) -> bool {
    let bytes = std::fs::read(path).unwrap();
    match path.extension().and_then(|e| e.to_str()) {
        Some("png") => image::load_from_memory(&bytes).is_ok(),
        Some("json") => serde_json::from_slice::<Value>(&bytes).is_ok(),
        _ => bytes.ends_with(b"\n"),
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_lab_command_killed_while_writing_leaves_whole_files() {
    // compare writes a CSV, JSON, one PNG per method and a contact sheet (about 35 KB at
    // 128²). Killed by a file-size limit of 32 blocks in the middle of the sheet, every file
    // in the folder is still whole: the new one or the earlier one, never a stub.
    let dir = TempDir::new("cli", "killed-lab");
    let out = dir.join("cmp");
    let args = [
        "compare",
        "behind-edge",
        "--size",
        "128x128",
        "--reference-samples",
        "64",
        "-o",
        path_str(&out),
    ];
    let first = prefilter(&args);
    assert!(first.status.success(), "{}", stderr(&first));
    let files = |only_whole: bool| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| !only_whole || complete(p))
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .filter(|n| !n.ends_with(".tmp"))
            .collect();
        names.sort();
        names
    };
    let before = files(true);
    assert!(before.iter().any(|n| n == "sheet.png"), "{before:?}");
    let sheet = std::fs::metadata(out.join("sheet.png")).unwrap().len();
    assert!(
        sheet > 32 * 1024,
        "the sheet ({sheet} bytes) fits under the limit"
    );
    let killed = Command::new("sh")
        .arg("-c")
        .arg("ulimit -f 32 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_prefilter"))
        .args(args)
        .output()
        .unwrap();
    assert!(!killed.status.success(), "the write was not cut off");
    assert_eq!(files(false), before, "a file went missing or was cut");
    assert_eq!(files(true), before, "a file was left cut off");
}

#[test]
fn nonsense_times_threads_and_knobs_are_refused() {
    for t in ["nan", "inf", "-inf", "1e300", "1e30"] {
        let out = prefilter(&["render", "mesh-field", &format!("--time={t}")]);
        assert_eq!(out.status.code(), Some(2), "-t {t}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("the time must be finite"),
            "{}",
            stderr(&out)
        );
    }
    fails_with(
        &["--threads", "100000", "render", "behind-edge"],
        &["--threads 100000", "per core"],
    );
    fails_with(
        &["render", "behind-edge", "--scene", "1"],
        &["--scene and --camera", "behind-edge is a built-in scene"],
    );
    fails_with(
        &["compare", "behind-edge", "--camera", "0"],
        &["behind-edge is a built-in scene"],
    );
    for (spec, words) in [
        ("records/k=8/k=9", "`k` is given twice"),
        ("records/small=NaN", "small = NaN is out of range"),
        ("records/mask=3", "power of two"),
        ("records/budget=0", "budget = 0"),
        ("reference/samples=0", "samples = 0"),
        ("reference/replicas=1", "replicas = 1"),
        (
            "scanline/4294967295",
            "n = 4294967295 is out of range (allowed: 1 to 1024)",
        ),
    ] {
        fails_with(&["render", "behind-edge", "--method", spec], &[spec, words]);
    }
    fails_with(
        &[
            "render",
            "behind-edge",
            "--method",
            "records/k=8",
            "--k",
            "9",
        ],
        &["`k` is given twice"],
    );
    fails_with(
        &["animate", "slender-triangle", "--step", "1e300"],
        &["--step", "finite"],
    );
}

#[test]
fn counts_in_messages_are_singular_for_one() {
    let dir = TempDir::new("cli", "plural");
    let out = prefilter(&[
        "sweep",
        "--scenes",
        "behind-edge",
        "--methods",
        "point",
        "--filters",
        "box",
        "--size",
        "16x16",
        "--repeats",
        "1",
        "--reference-samples",
        "16",
        "--quiet",
        "-o",
        path_str(dir.path()),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("(1 scene × 1 method × 1 filter)"), "{text}");
}

#[test]
fn animate_warns_when_the_scene_is_still() {
    let dir = TempDir::new("cli", "still");
    for (scene, still) in [("behind-edge", true), ("slender-triangle", false)] {
        let out_dir = dir.join(scene);
        let out = prefilter(&[
            "animate",
            scene,
            "--frames",
            "2",
            "--methods",
            "point",
            "--size",
            "32x16",
            "--reference-samples",
            "16",
            "-q",
            "-o",
            path_str(&out_dir),
        ]);
        let err = stderr(&out);
        assert!(out.status.success(), "{scene}: {err}");
        assert_eq!(
            err.contains(&format!("warning: {scene} is a still scene")),
            still,
            "{scene}: {err}"
        );
    }
}
