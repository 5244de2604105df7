//! Output files (src/output.rs): written whole or not at all, devices written in place, and
//! destinations checked before the work.

use std::io::Write;
use std::path::Path;

use prefilter::output::{AtomicFile, check_output, check_output_folder, write_file};

mod common;

use common::TempDir;

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn a_file_dropped_before_its_commit_leaves_the_old_one_and_no_temporary() {
    let dir = TempDir::new("output", "dropped");
    let dest = dir.join("out.txt");
    write_file(&dest, b"good").unwrap();
    {
        let mut f = AtomicFile::create(&dest).unwrap();
        f.write_all(b"half a new fi").unwrap();
        f.flush().unwrap();
        assert_eq!(
            entries(dir.path()).len(),
            2,
            "the temporary sits beside the file"
        );
        // Dropped uncommitted: where an error on the way (a full disk, an encoder failure)
        // ends the write.
    }
    assert_eq!(std::fs::read(&dest).unwrap(), b"good");
    assert_eq!(entries(dir.path()), ["out.txt"]);
    write_file(&dest, b"new").unwrap();
    assert_eq!(std::fs::read(&dest).unwrap(), b"new");
    assert_eq!(entries(dir.path()), ["out.txt"]);
}

#[cfg(target_os = "linux")]
#[test]
fn devices_are_written_in_place_and_their_errors_reported() {
    use std::os::unix::fs::FileTypeExt;
    write_file("/dev/null", b"x").unwrap();
    let err = write_file("/dev/full", &[0u8; 1 << 16]).unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::StorageFull, "{err}");
    // Still the device: a rename over it would have replaced it by a file.
    let kind = std::fs::metadata("/dev/full").unwrap().file_type();
    assert!(kind.is_char_device());
}

#[test]
fn outputs_are_checked_before_the_work() {
    let dir = TempDir::new("output", "checks");
    let images: &'static [&'static str] = &["png", "exr"];
    check_output(&dir.join("a.PNG"), images).unwrap();
    check_output(&dir.join("stats"), &[]).unwrap();
    for (path, expected, words) in [
        (
            dir.join("a.jpg"),
            images,
            "unknown extension (expected png or exr)",
        ),
        (dir.join("nodir/a.png"), images, "nodir does not exist"),
        (dir.path().to_path_buf(), &[][..], "is a folder, not a file"),
    ] {
        let err = check_output(&path, expected).unwrap_err();
        assert!(err.to_string().contains(words), "{err}");
    }
    std::fs::write(dir.join("file"), b"").unwrap();
    let err = check_output(&dir.join("file/a.png"), images).unwrap_err();
    assert!(err.to_string().contains("is not a folder"), "{err}");
    check_output_folder(&dir.join("new/deeper")).unwrap();
    let err = check_output_folder(&dir.join("file/sub")).unwrap_err();
    assert!(err.to_string().contains("is not a folder"), "{err}");
    assert_eq!(entries(dir.path()), ["file"], "the probes are removed");
    if Path::new("/sys/kernel").is_dir() {
        // A folder no one may create files in, not even root.
        let err = check_output(Path::new("/sys/x.png"), images).unwrap_err();
        assert!(
            err.to_string().contains("folder /sys is not writable"),
            "{err}"
        );
    }
}
