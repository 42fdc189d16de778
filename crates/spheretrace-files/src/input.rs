//! Reading files named by untrusted input.
//!
//! A path from a script, a scene folder or the command line may name
//! anything: a FIFO (opening it for reading waits for a writer forever),
//! `/dev/zero` (endless), a directory, or a file whose reported length is
//! not what reading it yields (`/proc` files report 0). So:
//!
//! - [`open`] accepts regular files only (symbolic links followed). The
//!   type is checked before opening, so a device is never opened, and again
//!   on the open file, which is opened non-blocking so that a FIFO swapped
//!   in between cannot block either.
//! - [`read`] and [`read_to_string`] read at most `limit + 1` bytes, and
//!   refuse the file when there were more than `limit`.
//!
//! The errors are [`io::Error`]s whose message says what the file is
//! ([`NotRegular`], kind `InvalidInput`) or what the limit was
//! ([`TooLarge`], kind `FileTooLarge`), so every caller's existing
//! "path: cause" formatting reports them.

use std::fs::{File, FileType, OpenOptions};
use std::io::{self, Read};
use std::path::Path;

/// A path that names something other than a regular file.
#[derive(Debug)]
pub struct NotRegular {
    /// What it is, with its article: "a directory", "a FIFO (named pipe)".
    pub what: &'static str,
}

impl std::fmt::Display for NotRegular {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "is {}, not a regular file", self.what)
    }
}

impl std::error::Error for NotRegular {}

/// A file with more bytes than a read's limit.
#[derive(Debug)]
pub struct TooLarge {
    /// The most bytes the read accepted.
    pub limit: u64,
}

impl std::fmt::Display for TooLarge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the file is larger than the limit of {} bytes", self.limit)
    }
}

impl std::error::Error for TooLarge {}

/// What a file of type `t` is, with its article ("a directory").
pub fn describe(t: FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else if t.is_file() {
        "a regular file"
    } else {
        "not a regular file, nor a directory"
    }
}

fn check_regular(t: FileType) -> io::Result<()> {
    if t.is_file() {
        Ok(())
    } else {
        Err(io::Error::new(io::ErrorKind::InvalidInput, NotRegular { what: describe(t) }))
    }
}

/// Opens `path` for reading if it is a regular file (symbolic links
/// followed); see the module docs. Errors: the file system's (not found,
/// permission denied), or [`NotRegular`].
pub fn open(path: &Path) -> io::Result<File> {
    check_regular(std::fs::metadata(path)?.file_type())?;
    let mut options = OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // Non-blocking, so that opening a FIFO swapped in after the check
        // returns at once; it changes nothing for a regular file.
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    check_regular(file.metadata()?.file_type())?;
    Ok(file)
}

/// The whole of the regular file `path`, if it has at most `limit` bytes
/// (else [`TooLarge`]). The file's reported length only sizes the first
/// allocation; what is read is bounded by `limit`.
pub fn read(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    let file = open(path)?;
    read_from(file, limit)
}

/// At most `limit` bytes of `file` (else [`TooLarge`]).
pub fn read_from(file: File, limit: u64) -> io::Result<Vec<u8>> {
    const FIRST_ALLOCATION: u64 = 1 << 24;
    let hint = file.metadata().map(|m| m.len()).unwrap_or(0).min(limit).min(FIRST_ALLOCATION);
    let mut buf = Vec::with_capacity(hint as usize);
    file.take(limit.saturating_add(1)).read_to_end(&mut buf)?;
    if buf.len() as u64 > limit {
        return Err(too_large(limit));
    }
    Ok(buf)
}

/// [`read`] as UTF-8 text; a file that is not UTF-8 is an `InvalidData`
/// error naming the byte offset.
pub fn read_to_string(path: &Path, limit: u64) -> io::Result<String> {
    let bytes = read(path, limit)?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        io::Error::new(io::ErrorKind::InvalidData, format!("not UTF-8 text (invalid byte at offset {at})"))
    })
}

/// The [`TooLarge`] error for `limit`.
pub fn too_large(limit: u64) -> io::Error {
    io::Error::new(io::ErrorKind::FileTooLarge, TooLarge { limit })
}
