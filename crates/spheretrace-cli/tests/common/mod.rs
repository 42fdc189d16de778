//! Helpers shared by the CLI's integration tests: running the binary and
//! writing the files a test feeds it. Each test binary uses a part of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs `spheretrace ARGS` with no input.
pub fn spheretrace(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spheretrace")).args(args).stdin(Stdio::null()).output().expect("run spheretrace")
}

/// Runs `spheretrace ARGS` in `dir` with no input, and fails the test if it
/// takes 10 s or more (hostile inputs must end quickly).
pub fn spheretrace_in_time(args: &[&str], dir: &Path) -> Output {
    let start = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_spheretrace"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .expect("run spheretrace");
    assert!(start.elapsed() < Duration::from_secs(10), "{args:?} took {:?}", start.elapsed());
    out
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The path as a `&str` argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}
