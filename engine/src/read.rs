//! Reading an input text file within the limits of docs/limits.md: only regular files (a
//! device such as `/dev/zero` never ends, a FIFO may block forever), at most
//! [`MAX_FILE_BYTES`](crate::limits::MAX_FILE_BYTES) bytes, UTF-8, without a leading byte
//! order mark (which YAML allows and editors on some systems write).

use std::io::Read as _;
use std::path::{Path, PathBuf};

use crate::limits::MAX_FILE_BYTES;

/// Why a file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot read `{}`: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("cannot read `{}`: it is {what}, not a regular file", path.display())]
    NotAFile { path: PathBuf, what: &'static str },
    #[error("cannot read `{}`: it is larger than {limit} bytes (the limit of one input file, see docs/limits.md)", path.display())]
    TooLarge { path: PathBuf, limit: u64 },
    #[error("cannot read `{}`: it is not UTF-8 text (invalid byte at offset {offset})", path.display())]
    NotUtf8 { path: PathBuf, offset: usize },
}

/// What a non-regular file is, for the error.
fn kind(meta: &std::fs::Metadata) -> Option<&'static str> {
    let ft = meta.file_type();
    if ft.is_file() {
        return None;
    }
    if ft.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if ft.is_char_device() || ft.is_block_device() {
            return Some("a device");
        }
        if ft.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}

/// Reads a text file within the limits (see the module doc).
pub fn read_text(path: &Path) -> Result<String, ReadError> {
    read_text_limited(path, MAX_FILE_BYTES)
}

/// [`read_text`] with another byte limit.
pub fn read_text_limited(path: &Path, limit: u64) -> Result<String, ReadError> {
    let bytes = read_bytes_limited(path, limit)?;
    let mut text = String::from_utf8(bytes).map_err(|e| ReadError::NotUtf8 { path: path.to_path_buf(), offset: e.utf8_error().valid_up_to() })?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

/// The bytes of a regular file of at most `limit` bytes (a data file: an array, an image).
pub fn read_bytes_limited(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let io = |source| ReadError::Io { path: path.to_path_buf(), source };
    // The file type from the path before opening: opening a FIFO blocks until a writer comes.
    let meta = std::fs::metadata(path).map_err(io)?;
    if let Some(what) = kind(&meta) {
        return Err(ReadError::NotAFile { path: path.to_path_buf(), what });
    }
    if meta.len() > limit {
        return Err(ReadError::TooLarge { path: path.to_path_buf(), limit });
    }
    let file = std::fs::File::open(path).map_err(io)?;
    // The cap holds even if the file grows after the check.
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge { path: path.to_path_buf(), limit });
    }
    Ok(bytes)
}

impl ReadError {
    /// As an IO error whose message is only the cause (for errors that name the path
    /// themselves).
    pub fn into_io(self) -> std::io::Error {
        use std::io::{Error, ErrorKind};
        match self {
            ReadError::Io { source, .. } => source,
            ReadError::NotAFile { what, .. } => Error::new(ErrorKind::InvalidInput, format!("it is {what}, not a regular file")),
            ReadError::TooLarge { limit, .. } => {
                Error::new(ErrorKind::InvalidInput, format!("it is larger than {limit} bytes (the limit of one input file, see docs/limits.md)"))
            }
            ReadError::NotUtf8 { offset, .. } => Error::new(ErrorKind::InvalidData, format!("it is not UTF-8 text (invalid byte at offset {offset})")),
        }
    }
}

/// [`read_text`] for callers whose errors carry an [`std::io::Error`] and the path.
pub fn read_text_io(path: &Path) -> std::io::Result<String> {
    read_text(path).map_err(ReadError::into_io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_directories_fifos_and_large_files_are_refused_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big.yaml");
        std::fs::write(&big, vec![b'#'; 100]).unwrap();
        let bad = dir.path().join("bad.yaml");
        std::fs::write(&bad, b"a: \xff\n").unwrap();
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success());
        let mut cases: Vec<(PathBuf, u64, &str)> = vec![
            (PathBuf::from("/dev/zero"), MAX_FILE_BYTES, "it is a device"),
            (dir.path().to_path_buf(), MAX_FILE_BYTES, "it is a directory"),
            (big.clone(), 99, "larger than 99 bytes"),
            (bad, MAX_FILE_BYTES, "not UTF-8 text (invalid byte at offset 3)"),
            (dir.path().join("missing.yaml"), MAX_FILE_BYTES, "No such file"),
        ];
        if made {
            cases.push((fifo, MAX_FILE_BYTES, "it is a FIFO"));
        }
        for (path, limit, want) in cases {
            let e = read_text_limited(&path, limit).unwrap_err().to_string();
            assert!(e.contains(want) && e.contains(&path.display().to_string()), "{}: {e}", path.display());
        }
        assert_eq!(read_text_limited(&big, 100).unwrap().len(), 100);
    }

    #[test]
    fn a_byte_order_mark_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bom.yaml");
        std::fs::write(&p, "\u{feff}main: t\n").unwrap();
        assert_eq!(read_text(&p).unwrap(), "main: t\n");
    }
}
