//! Reading and writing graphs.
//!
//! The JSON format (version 1) is one object:
//!
//! ```json
//! {
//!   "format": "nsil-graph",
//!   "version": 1,
//!   "attrs": {"name": "hanoi-3x3"},
//!   "nodes": [
//!     {"id": "s0", "attrs": {"snapshot": "s0.png"}},
//!     {"id": "s1"}
//!   ],
//!   "edges": [
//!     {"source": "s0", "target": "s1", "label": "MOVE", "attrs": {"entities": ["cube1"]}}
//!   ]
//! }
//! ```
//!
//! `format`, `version` and `nodes` are required; `attrs`, `edges` and every `attrs` member are
//! optional. Unknown keys are errors (they are usually typos). Errors give the 1-based line and
//! column of the offending value and a plain reason; so does a file that is not UTF-8 (the
//! first bad byte). Writing emits one node or edge per line and replaces the target file
//! atomically, but only a regular file: never a symlink, FIFO, device or folder.

mod dot;
mod json;

use std::fs;
use std::io::Write;
use std::path::Path;

pub use dot::to_dot;
pub use json::{from_json_str, to_json_string, write_json};

use crate::error::{FormatError, ReadError};
use crate::graph::LabelledGraph;

/// The current version of the JSON graph format.
pub const FORMAT_VERSION: u64 = 1;

/// The value of the `format` key.
pub const FORMAT_NAME: &str = "nsil-graph";

/// Reads a JSON graph file.
pub fn read_json(path: impl AsRef<Path>) -> Result<LabelledGraph, ReadError> {
    let path = path.as_ref();
    let bytes = fs::read(path).map_err(|source| ReadError::Io {
        path: path.to_owned(),
        source,
    })?;
    let text = utf8(bytes, path)?;
    json::parse(&text, Some(path)).map_err(ReadError::Format)
}

/// The text of a file's bytes, or a [`FormatError`] at the first byte that is not UTF-8.
fn utf8(bytes: Vec<u8>, path: &Path) -> Result<String, FormatError> {
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let good = e.utf8_error().valid_up_to();
        let before = std::str::from_utf8(&bytes[..good]).expect("valid up to here");
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        FormatError {
            path: Some(path.to_owned()),
            line: before.matches('\n').count() + 1,
            column: before[line_start..].chars().count() + 1,
            reason: format!("not UTF-8 text (byte 0x{:02x})", bytes[good]),
        }
    })
}

/// Writes `graph` as JSON to `path` atomically: a temporary file in the same folder is
/// written, flushed to disk and renamed over `path`, so readers never see a partial file.
pub fn save_json(graph: &LabelledGraph, path: impl AsRef<Path>) -> std::io::Result<()> {
    write_atomic(path.as_ref(), |w| write_json(graph, w))
}

/// Writes `graph` as DOT to `path` atomically.
pub fn save_dot(graph: &LabelledGraph, path: impl AsRef<Path>) -> std::io::Result<()> {
    write_atomic(path.as_ref(), |w| w.write_all(to_dot(graph).as_bytes()))
}

/// Writes through `fill` to a temporary sibling of `path`, syncs it and renames it into place.
/// The new file follows the umask, as any created file does.
///
/// An existing `path` that is not a regular file (a symlink, FIFO, device, socket or folder)
/// is refused with [`std::io::ErrorKind::InvalidInput`] before anything is written: renaming
/// over it would turn a device or FIFO into a plain file, or replace a symlink rather than
/// write where it points.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    if let Ok(meta) = fs::symlink_metadata(path) {
        if let Some(what) = not_regular(&meta.file_type()) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("refusing to replace {}: it is {what}", path.display()),
            ));
        }
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "no file name"))?;
    // Unique per process and call, so concurrent writers never share a temporary file.
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(
        ".{}.tmp-{}-{call}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let file = fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// What a file type is, in words, unless it is a regular file.
fn not_regular(t: &fs::FileType) -> Option<&'static str> {
    if t.is_file() {
        return None;
    }
    if t.is_symlink() {
        return Some("a symlink");
    }
    if t.is_dir() {
        return Some("a folder");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO");
        }
        if t.is_char_device() || t.is_block_device() {
            return Some("a device");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}
