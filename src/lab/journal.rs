//! The durable rows of a lab run (DESIGN §11): `rows.jsonl`, one JSON object per finished
//! measurement and line, appended and flushed to the operating system as each one finishes,
//! before any summary file is written. A process killed at any moment loses at most the
//! measurement in progress; a line it was killed in the middle of writing has no line break,
//! and is dropped (and cut off the file) when the journal is opened again.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::LabError;

/// An append-only file of JSON lines.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: File,
}

/// The complete lines of `path` parsed as `T` (none when the file does not exist), and the
/// byte length of those lines: a last line without its line break is cut short by a kill and
/// is not counted. A complete line that does not parse is an error naming the file and line.
pub fn read_lines<T: DeserializeOwned>(path: &Path) -> Result<(Vec<T>, u64), LabError> {
    let text = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), 0)),
        Err(e) => return Err(LabError::io(path)(e)),
    };
    let complete = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut rows = Vec::new();
    for (n, line) in text[..complete].split(|&b| b == b'\n').enumerate() {
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let row = serde_json::from_slice(line)
            .map_err(|e| LabError::Invalid(format!("{}: line {}: {e}", path.display(), n + 1)))?;
        rows.push(row);
    }
    Ok((rows, complete as u64))
}

impl Journal {
    /// Opens `path` for appending. With `keep`, the rows already there are returned (a torn
    /// last line is cut off first); without, the file starts empty.
    pub fn open<T: DeserializeOwned>(path: &Path, keep: bool) -> Result<(Self, Vec<T>), LabError> {
        let (rows, complete) = if keep {
            read_lines(path)?
        } else {
            (Vec::new(), 0)
        };
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(LabError::io(path))?;
        // Appends go after the kept lines.
        file.set_len(complete).map_err(LabError::io(path))?;
        let journal = Self {
            path: path.to_path_buf(),
            file,
        };
        Ok((journal, rows))
    }

    /// Appends `row` as one line and flushes it to the operating system.
    pub fn append<T: Serialize>(&mut self, row: &T) -> Result<(), LabError> {
        let mut line = serde_json::to_vec(row)?;
        line.push(b'\n');
        // One write call per line, so a kill leaves whole lines and at most one torn one.
        self.file
            .write_all(&line)
            .and_then(|()| self.file.flush())
            .map_err(LabError::io(&self.path))
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Writes `rows` as a whole journal at `path`, whole or not at all (for `merge`).
pub fn write_lines<T: Serialize>(path: &Path, rows: &[T]) -> Result<(), LabError> {
    let mut text = Vec::new();
    for row in rows {
        text.extend(serde_json::to_vec(row)?);
        text.push(b'\n');
    }
    crate::output::write_file(path, &text).map_err(LabError::io(path))
}
