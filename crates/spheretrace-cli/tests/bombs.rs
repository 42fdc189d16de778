//! Limits raised by flag must fail cleanly (issue 20 item 8).

use std::process::Command;

/// RAM plus swap in bytes, from /proc/meminfo (None elsewhere).
fn memory_and_swap() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kib = |key: &str| -> Option<u64> {
        let line = info.lines().find(|l| l.starts_with(key))?;
        line.split_whitespace().nth(1)?.parse().ok()
    };
    Some((kib("MemTotal:")? + kib("SwapTotal:")?) * 1024)
}

/// `bake --max-samples 99999999999` at the largest resolution asked for
/// 256 GiB and aborted with an allocation failure; now it is an error with
/// the bytes needed, and no output file.
#[test]
fn a_bake_beyond_memory_by_flag_is_an_error_with_the_bytes_needed() {
    let needed = 4u64 * 4096 * 4096 * 4096;
    if memory_and_swap().is_none_or(|m| m >= needed) {
        eprintln!("skipped: this machine may hold {needed} bytes");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.rhai"), "sphere(1)").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_spheretrace"))
        .args(["bake", "s.rhai", "--resolution", "4096", "--max-samples", "99999999999", "-o", "out.npy"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("not enough memory") && err.contains(&needed.to_string()), "{err}");
    assert!(!dir.path().join("out.npy").exists());
}
