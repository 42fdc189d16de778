//! # spheretrace-files
//!
//! The two ways spheretrace touches the file system, written once for
//! every crate:
//!
//! - [`input`]: opening a file named by untrusted input (a scene script,
//!   the files it loads, a points file on the command line). Only regular
//!   files are read (a FIFO, a device or a directory is refused with a
//!   message naming what it is, without blocking), and every read is
//!   bounded, whatever size the file claims.
//! - [`output`]: writing outputs through temporary files that are renamed
//!   into place only once every output of a run is complete, keep an
//!   overwritten file's permissions, and are removed on failure, on
//!   SIGINT/SIGTERM (through [`output::remove_live_temporaries`]) and, after
//!   a crash, by the next run writing the same file.

pub mod input;
pub mod output;
