//! Output files, written whole or not at all. Every file the crate writes (images, `--stats`
//! JSON, CSV, sheets, GIFs, charts) goes through an [`AtomicFile`]: the bytes go to a
//! temporary file in the destination's folder, which replaces the destination by a rename only
//! once it is complete and synced. A failure on the way — a full disk, an encoder error, a
//! killed process — leaves any earlier file of that name untouched (a killed process may leave
//! its temporary `.NAME.PID.N.tmp` beside it). A destination that exists and is not a regular
//! file (`/dev/stdout`, `/dev/full`, a FIFO) cannot be replaced by a rename and is written in
//! place.
//!
//! [`check_output`] checks a destination before the work that produces it, so that a wrong
//! path fails in a moment, not after a render: the folder exists, is a folder and is writable,
//! the destination is not a folder, and the extension is one the writer knows.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Why an output path is refused before anything is written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The destination's folder does not exist.
    #[error("{path}: folder {folder} does not exist")]
    NoFolder { path: PathBuf, folder: PathBuf },
    /// The destination's folder is a file.
    #[error("{path}: {folder} is not a folder")]
    NotAFolder { path: PathBuf, folder: PathBuf },
    /// No file can be created in the destination's folder.
    #[error("{path}: folder {folder} is not writable: {source}")]
    NotWritable {
        path: PathBuf,
        folder: PathBuf,
        #[source]
        source: io::Error,
    },
    /// The destination is a folder.
    #[error("{path} is a folder, not a file")]
    IsAFolder { path: PathBuf },
    /// The extension is not one the writer knows (compared case-insensitively).
    #[error("{path}: unknown extension (expected {})", expected.join(" or "))]
    Extension {
        path: PathBuf,
        expected: &'static [&'static str],
    },
}

/// A file being written: a temporary file beside the destination until [`AtomicFile::commit`]
/// renames it over the destination. Dropped without a commit, it removes the temporary file
/// and leaves the destination as it was.
#[derive(Debug)]
pub struct AtomicFile {
    dest: PathBuf,
    /// The temporary file; `None` when the destination is written in place.
    tmp: Option<PathBuf>,
    file: BufWriter<File>,
}

/// Distinguishes the temporary files of one process.
static NEXT_TMP: AtomicU64 = AtomicU64::new(0);

impl AtomicFile {
    /// Starts writing `dest` (symbolic links are followed, so their target is replaced).
    pub fn create(dest: impl AsRef<Path>) -> io::Result<Self> {
        let mut dest = dest.as_ref().to_path_buf();
        if std::fs::symlink_metadata(&dest).is_ok_and(|m| m.file_type().is_symlink()) {
            dest = std::fs::canonicalize(&dest)?;
        }
        match std::fs::metadata(&dest) {
            Ok(m) if m.is_dir() => {
                return Err(io::Error::new(
                    io::ErrorKind::IsADirectory,
                    "is a folder, not a file",
                ));
            }
            Ok(m) if !m.is_file() => {
                let file = OpenOptions::new().write(true).truncate(true).open(&dest)?;
                return Ok(Self {
                    dest,
                    tmp: None,
                    file: BufWriter::new(file),
                });
            }
            _ => {}
        }
        let (tmp, file) = create_temporary(&dest)?;
        if let Ok(m) = std::fs::metadata(&dest) {
            // Keep the replaced file's permissions.
            file.set_permissions(m.permissions())?;
        }
        Ok(Self {
            dest,
            tmp: Some(tmp),
            file: BufWriter::new(file),
        })
    }

    /// The destination.
    pub fn path(&self) -> &Path {
        &self.dest
    }

    /// Flushes the buffered bytes and syncs them to the disk: where a full disk shows, before
    /// anything is renamed. [`AtomicFile::commit`] does it too.
    pub fn finish(&mut self) -> io::Result<()> {
        self.file.flush()?;
        if self.tmp.is_some() {
            self.file.get_ref().sync_all()?;
        }
        Ok(())
    }

    /// Finishes the file, then renames it over the destination.
    pub fn commit(mut self) -> io::Result<()> {
        self.finish()?;
        if let Some(tmp) = self.tmp.take()
            && let Err(e) = std::fs::rename(&tmp, &self.dest)
        {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Seek for AtomicFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.file.seek(pos)
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(tmp) = &self.tmp {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// Creates `.NAME.PID.N.tmp` beside `dest`, new (never an existing file).
fn create_temporary(dest: &Path) -> io::Result<(PathBuf, File)> {
    let name = dest
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "the path names no file"))?;
    let folder = folder_of(dest);
    loop {
        let n = NEXT_TMP.fetch_add(1, Ordering::Relaxed);
        let tmp = folder.join(format!(
            ".{}.{}.{n}.tmp",
            name.to_string_lossy(),
            std::process::id()
        ));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => return Ok((tmp, file)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

/// The folder a path's file lives in (`.` for a bare file name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes `bytes` to `path` through an [`AtomicFile`].
pub fn write_file(path: impl AsRef<Path>, bytes: &[u8]) -> io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)?;
    file.commit()
}

/// Checks, before any work, that `path` can be written: its folder exists, is a folder and
/// takes a new file (a temporary one is created and removed), `path` is not a folder, and —
/// unless `extensions` is empty — its extension is one of them.
pub fn check_output(path: &Path, extensions: &'static [&'static str]) -> Result<(), OutputError> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => {
            return Err(OutputError::IsAFolder {
                path: path.to_path_buf(),
            });
        }
        // An existing device or FIFO is written in place; opening it is the check.
        Ok(m) if !m.is_file() => {
            return OpenOptions::new()
                .write(true)
                .open(path)
                .map(drop)
                .map_err(|source| OutputError::NotWritable {
                    path: path.to_path_buf(),
                    folder: folder_of(path).to_path_buf(),
                    source,
                });
        }
        _ => {}
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !extensions.is_empty() && !ext.is_some_and(|e| extensions.contains(&e.as_str())) {
        return Err(OutputError::Extension {
            path: path.to_path_buf(),
            expected: extensions,
        });
    }
    check_folder_of(path, folder_of(path))
}

/// Checks that `dir` can be made the folder of a command's outputs: it is a writable folder,
/// or it does not exist yet and its nearest existing ancestor is one (the command creates it).
pub fn check_output_folder(dir: &Path) -> Result<(), OutputError> {
    let mut existing = dir;
    while !existing.as_os_str().is_empty() && std::fs::metadata(existing).is_err() {
        match existing.parent() {
            Some(parent) => existing = parent,
            None => break,
        }
    }
    let existing = if existing.as_os_str().is_empty() {
        Path::new(".")
    } else {
        existing
    };
    check_folder_of(dir, existing)
}

/// `folder` (the folder `path` will be written in) exists, is a folder and takes a new file.
fn check_folder_of(path: &Path, folder: &Path) -> Result<(), OutputError> {
    match std::fs::metadata(folder) {
        Err(_) => Err(OutputError::NoFolder {
            path: path.to_path_buf(),
            folder: folder.to_path_buf(),
        }),
        Ok(m) if !m.is_dir() => Err(OutputError::NotAFolder {
            path: path.to_path_buf(),
            folder: folder.to_path_buf(),
        }),
        Ok(_) => {
            let probe = folder.join("probe");
            let (tmp, file) =
                create_temporary(&probe).map_err(|source| OutputError::NotWritable {
                    path: path.to_path_buf(),
                    folder: folder.to_path_buf(),
                    source,
                })?;
            drop(file);
            let _ = std::fs::remove_file(tmp);
            Ok(())
        }
    }
}
