//! Hostile inputs and interrupted or failing outputs, end to end: FIFOs,
//! devices and folders given as inputs; a render whose third output cannot
//! be written; SIGTERM while writing; stale temporaries; kept permissions.
//! Every case must end within 10 s (the renders within their size).

use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::spheretrace_in_time as spheretrace;

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn mkfifo(path: &Path) {
    assert!(Command::new("mkfifo").arg(path).status().unwrap().success());
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
    v.sort();
    v
}

/// Fails with exit code `code` and `what` in its one-line message.
#[track_caller]
fn assert_fails(out: &Output, code: i32, what: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert!(err.contains(what), "expected {what:?} in: {err}");
}

#[test]
fn fifo_device_and_folder_inputs_are_named_not_waited_on() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    mkfifo(&d.join("pipe.rhai"));
    mkfifo(&d.join("pipe.npy"));
    fs::create_dir(d.join("points.npy")).unwrap();
    assert_fails(&spheretrace(&["check", "pipe.rhai"], d), 2, "is a FIFO (named pipe), not a regular file");
    assert_fails(&spheretrace(&["check", "/dev/zero"], d), 2, "is a character device, not a regular file");
    let eval = |points: &str| spheretrace(&["eval", "default", "--points", points, "-o", "d.npy"], d);
    assert_fails(&eval("points.npy"), 2, "--points points.npy: is a directory, not a regular file");
    assert_fails(&eval("/dev/zero"), 2, "--points /dev/zero: is a character device, not a regular file");
    assert_fails(&eval("pipe.npy"), 2, "--points pipe.npy: is a FIFO (named pipe)");
    assert_fails(&eval("missing.npy"), 2, "--points missing.npy: no such file");
    assert_fails(
        &spheretrace(&["import", "/dev/zero", "-o", "m.npy", "--resolution", "8"], d),
        2,
        "is a character device",
    );
    assert_eq!(files_in(d), ["pipe.npy", "pipe.rhai", "points.npy"]);
}

const RENDER: [&str; 11] = [
    "render",
    "default",
    "-o",
    "beauty.png",
    "--aov",
    "depth=depth.npy",
    "--aov",
    "position=position.npy",
    "--width",
    "64",
    "--quiet",
];

#[test]
fn a_failed_render_keeps_every_old_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for f in ["beauty.png", "depth.npy", "position.npy"] {
        fs::write(d.join(f), "old").unwrap();
    }
    // A file size limit (of 512-byte blocks, or of KiB) that the beauty
    // image (under 10 KB) and the depth (12 KB) fit in and the positions
    // (36 KB) do not: the third write fails with EFBIG, as on a full disk.
    let cmd = format!("trap '' XFSZ; ulimit -f 30; exec \"$0\" {} --height 48", RENDER.join(" "));
    let out = Command::new("sh").args(["-c", &cmd, env!("CARGO_BIN_EXE_spheretrace")]).current_dir(d).output().unwrap();
    assert_fails(&out, 1, "position.npy");
    for f in ["beauty.png", "depth.npy", "position.npy"] {
        assert_eq!(fs::read_to_string(d.join(f)).unwrap(), "old", "{f}");
    }
    assert_eq!(files_in(d), ["beauty.png", "depth.npy", "position.npy"]);
    // Without the limit, all three are replaced.
    let mut args = RENDER.to_vec();
    args.extend(["--height", "48"]);
    let out = spheretrace(&args, d);
    assert!(out.status.success(), "{}", stderr(&out));
    for f in ["beauty.png", "depth.npy", "position.npy"] {
        assert_ne!(fs::read(d.join(f)).unwrap(), b"old", "{f}");
    }
}

#[test]
fn overwriting_keeps_the_mode_and_removes_stale_temporaries() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::write(d.join("beauty.png"), "old").unwrap();
    fs::set_permissions(d.join("beauty.png"), fs::Permissions::from_mode(0o600)).unwrap();
    fs::write(d.join("depth.npy"), "old").unwrap();
    fs::set_permissions(d.join("depth.npy"), fs::Permissions::from_mode(0o640)).unwrap();
    // What a run killed with SIGKILL leaves: its process is gone.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let stale = format!(".position.npy.spheretrace-tmp.{dead}");
    fs::write(d.join(&stale), vec![0u8; 4096]).unwrap();
    let mut args = RENDER.to_vec();
    args.extend(["--height", "48"]);
    let out = spheretrace(&args, d);
    assert!(out.status.success(), "{}", stderr(&out));
    let mode = |f: &str| fs::metadata(d.join(f)).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode("beauty.png"), 0o600);
    assert_eq!(mode("depth.npy"), 0o640);
    assert_eq!(files_in(d), ["beauty.png", "depth.npy", "position.npy"]);
}

#[test]
fn sigterm_while_writing_leaves_no_temporaries() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Large float outputs, so that writing them takes a while; the test
    // waits until a temporary holds data, then sends SIGTERM.
    let mut child = Command::new(env!("CARGO_BIN_EXE_spheretrace"))
        .args(["render", "default", "-o", "beauty.npy", "--width", "800", "--height", "600", "--spp", "1"])
        .args(["--aov", "position=p.npy", "--aov", "normal=n.npy", "--aov", "material=m.npy", "--quiet"])
        .current_dir(d)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let mut seen = false;
    while start.elapsed() < Duration::from_secs(60) {
        // A temporary with data (not the empty probe of the writability
        // check made before rendering).
        let writing = files_in(d)
            .iter()
            .any(|f| f.contains(".spheretrace-tmp.") && fs::metadata(d.join(f)).is_ok_and(|m| m.len() > 0));
        if writing {
            seen = true;
            break;
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    assert!(seen, "no temporary file was seen while the render ran");
    let killed = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status:?}");
    let left: Vec<String> = files_in(d).into_iter().filter(|f| f.contains(".spheretrace-tmp.")).collect();
    assert!(left.is_empty(), "{left:?}");
}
