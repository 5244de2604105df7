//! The container: a `.glb`'s chunks (header, `JSON` chunk, first `BIN\0` chunk), or JSON bytes
//! as they are; and the buffers the JSON names (the GLB binary chunk, base64 `data:` URIs,
//! relative files), each checked against its declared `byteLength`.

use std::borrow::Cow;
use std::io::Read;
use std::path::{Path, PathBuf};

use base64::Engine;

use super::{GltfError, Loader};

/// Splits a GLB into its JSON and binary chunks, or returns JSON bytes as they are.
pub(super) fn split_container(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    if bytes.starts_with(b"glTF") {
        return split_glb(bytes);
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match text.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') => Ok((text, None)),
        _ => Err(format!(
            "bad magic {:?}: neither \"glTF\" (binary) nor a JSON object",
            String::from_utf8_lossy(&bytes[..bytes.len().min(4)])
        )),
    }
}

fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    const HEADER: usize = 12;
    const CHUNK_HEADER: usize = 8;
    let (Some(version), Some(length)) = (le_u32(bytes, 4), le_u32(bytes, 8)) else {
        return Err(format!("truncated GLB header ({} bytes)", bytes.len()));
    };
    if version != 2 {
        return Err(format!(
            "GLB version {version}; only version 2 is supported"
        ));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(format!(
            "truncated GLB: the header says {length} bytes, the file has {}",
            bytes.len()
        ));
    }
    if length < HEADER + CHUNK_HEADER {
        return Err(format!(
            "GLB length {length} leaves no room for a JSON chunk"
        ));
    }
    let data = &bytes[..length];
    let mut at = HEADER;
    let mut json = None;
    let mut bin = None;
    let mut chunk = 0;
    while data.len() - at >= CHUNK_HEADER {
        let (Some(len), Some(kind)) = (le_u32(data, at), le_u32(data, at + 4)) else {
            break;
        };
        let start = at + CHUNK_HEADER;
        let end = start
            .checked_add(len as usize)
            .filter(|&end| end <= data.len())
            .ok_or_else(|| {
                format!(
                    "truncated GLB: chunk {chunk} needs {len} bytes at offset {start}, \
                     the file has {}",
                    data.len()
                )
            })?;
        let body = &data[start..end];
        match &kind.to_le_bytes() {
            b"JSON" if chunk == 0 => json = Some(body),
            b"JSON" => return Err(format!("GLB chunk {chunk} is a second JSON chunk")),
            b"BIN\0" if chunk == 0 => return Err("GLB does not start with a JSON chunk".into()),
            b"BIN\0" if bin.is_none() => bin = Some(body),
            _ if chunk == 0 => return Err("GLB does not start with a JSON chunk".into()),
            _ => {}
        }
        at = end;
        chunk += 1;
    }
    json.map(|j| (j, bin))
        .ok_or_else(|| "GLB has no JSON chunk".to_owned())
}

/// Reads at most `limit` bytes of the file a relative URI names in `base_dir`; with
/// `allow_outside_folder` false the file must resolve (after `..` and symbolic links) inside
/// `base_dir`. The error is the reason, without the file's name.
pub(super) fn read_relative(
    uri: &str,
    base_dir: Option<&Path>,
    allow_outside_folder: bool,
    limit: u64,
) -> Result<Vec<u8>, String> {
    let relative = uri_to_path(uri)
        .filter(|p| p.is_relative() && !uri.contains("://"))
        .ok_or_else(|| "only relative file URIs are supported".to_owned())?;
    let dir = base_dir.ok_or_else(|| "no base directory to resolve an external file".to_owned())?;
    let path = dir.join(relative);
    if !allow_outside_folder {
        let inside = std::fs::canonicalize(dir)
            .and_then(|dir| std::fs::canonicalize(&path).map(|file| file.starts_with(dir)));
        match inside {
            Ok(true) => {}
            Ok(false) => {
                return Err(format!(
                    "{} is outside the file's folder (allow it with --allow-outside-folder)",
                    path.display()
                ));
            }
            Err(e) => return Err(format!("{}: {e}", path.display())),
        }
    }
    let mut data = Vec::new();
    std::fs::File::open(&path)
        .and_then(|f| f.take(limit).read_to_end(&mut data))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(data)
}

/// Decodes a `data:` URI with base64 payload.
pub(super) fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let (header, payload) = uri
        .split_once(',')
        .ok_or_else(|| "data URI without a comma".to_owned())?;
    if !header.ends_with(";base64") {
        return Err("only base64 data URIs are supported".into());
    }
    base64::engine::general_purpose::STANDARD_PAD_INDIFFERENT
        .decode(payload.trim())
        .map_err(|e| format!("bad base64: {e}"))
}

/// Percent-decodes a relative URI into a path (`None` for invalid escapes or UTF-8).
fn uri_to_path(uri: &str) -> Option<PathBuf> {
    let mut out = Vec::with_capacity(uri.len());
    let mut bytes = uri.bytes();
    while let Some(b) = bytes.next() {
        if b == b'%' {
            let hex = [bytes.next()?, bytes.next()?];
            out.push(u8::from_str_radix(std::str::from_utf8(&hex).ok()?, 16).ok()?);
        } else {
            out.push(b);
        }
    }
    String::from_utf8(out).ok().map(PathBuf::from)
}

impl<'a> Loader<'a> {
    /// Loads every buffer; with `allow_outside_folder` false, an external buffer must resolve
    /// (after `..` and symbolic links) to a file inside `base_dir`.
    pub(super) fn load_buffers(
        &mut self,
        bin: Option<&'a [u8]>,
        base_dir: Option<&Path>,
        allow_outside_folder: bool,
    ) -> Result<(), GltfError> {
        for (b, buffer) in self.root.buffers.iter().enumerate() {
            let needed = buffer.byte_length.0;
            let missing = |uri: &str, reason: String| GltfError::MissingBuffer {
                file: self.file.to_owned(),
                buffer: b,
                uri: uri.to_owned(),
                reason,
            };
            let data: Cow<'a, [u8]> = match buffer.uri.as_deref() {
                None => Cow::Borrowed(bin.ok_or_else(|| {
                    missing(
                        "GLB binary chunk",
                        "the file has no GLB binary chunk".into(),
                    )
                })?),
                Some(uri) if uri.starts_with("data:") => {
                    Cow::Owned(decode_data_uri(uri).map_err(|r| missing("data URI", r))?)
                }
                Some(uri) => Cow::Owned(
                    read_relative(uri, base_dir, allow_outside_folder, needed)
                        .map_err(|r| missing(uri, r))?,
                ),
            };
            if (data.len() as u64) < needed {
                return Err(GltfError::ShortBuffer {
                    file: self.file.to_owned(),
                    buffer: b,
                    needed,
                    got: data.len() as u64,
                });
            }
            self.buffers.push(data);
        }
        Ok(())
    }
}
