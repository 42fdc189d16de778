//! Files a hostile scene folder may hold: material libraries naming any
//! file, sidecars linked out of the folder, FIFOs and devices named like
//! scripts and assets, lying sizes. Every case must end within 10 s with a
//! clear error (or, for `mtllib`, load the geometry without opening it).

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use spheretrace_core::sphere;
use spheretrace_field::{bake, no_progress, save_grid, BakeOptions};
use spheretrace_scene::{load_file_detailed, load_str, LoadOptions, Loaded, SceneError};

fn mkfifo(path: &Path) {
    let ok = std::process::Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

/// Loads `dir/scene.rhai` holding `script` on another thread, failing the
/// test (instead of hanging) past 10 s.
fn load_quickly(dir: &Path, script: &str, opts: LoadOptions) -> Result<Loaded, SceneError> {
    let path = dir.join("scene.rhai");
    std::fs::write(&path, script).unwrap();
    load_path_quickly(path, opts)
}

fn load_path_quickly(path: PathBuf, opts: LoadOptions) -> Result<Loaded, SceneError> {
    let (send, recv) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(load_file_detailed(&path, &opts));
    });
    recv.recv_timeout(Duration::from_secs(10)).expect("the load did not end within 10 s")
}

#[track_caller]
fn message(r: Result<Loaded, SceneError>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

const TETRA: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

#[test]
fn mtllib_is_never_opened() {
    let dir = tempfile::tempdir().unwrap();
    // Opening this FIFO would block for ever; /dev/zero would read until
    // memory runs out; the others are outside the folder.
    mkfifo(&dir.path().join("pipe.mtl"));
    let obj = format!(
        "mtllib pipe.mtl\nmtllib /dev/zero\nmtllib ../../../../etc/passwd\nmtllib /etc/passwd\nusemtl x\n{TETRA}"
    );
    std::fs::write(dir.path().join("tetra.obj"), obj).unwrap();
    let loaded = load_quickly(dir.path(), "mesh(\"tetra.obj\", 8)", LoadOptions::default());
    assert!(loaded.is_ok(), "{}", message(loaded));
}

fn bake_sphere(dir: &Path) {
    let grid = bake(&sphere(1.0), &BakeOptions::new(8), &no_progress).unwrap();
    save_grid(&dir.join("ball.npy"), &grid, None).unwrap();
}

#[test]
fn a_sidecar_linked_out_of_the_folder_is_refused() {
    let outside = tempfile::tempdir().unwrap();
    bake_sphere(outside.path());
    let dir = tempfile::tempdir().unwrap();
    bake_sphere(dir.path());
    let sidecar = dir.path().join("ball.npy.json");
    std::fs::remove_file(&sidecar).unwrap();
    // A valid sidecar, but outside the folder.
    std::os::unix::fs::symlink(outside.path().join("ball.npy.json"), &sidecar).unwrap();
    let e = message(load_quickly(dir.path(), "grid(\"ball.npy\")", LoadOptions::default()));
    assert!(e.contains("ball.npy.json") && e.contains("outside the scene's folder"), "{e}");
    // Linked to a device: refused as outside too, and, where outside
    // paths are allowed, as a device (not read for ever).
    std::fs::remove_file(&sidecar).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &sidecar).unwrap();
    let e = message(load_quickly(dir.path(), "grid(\"ball.npy\")", LoadOptions::default()));
    assert!(e.contains("outside the scene's folder"), "{e}");
    let allow = LoadOptions { allow_outside_paths: true, ..LoadOptions::default() };
    let e = message(load_quickly(dir.path(), "grid(\"ball.npy\")", allow));
    assert!(e.contains("ball.npy.json: is a character device, not a regular file"), "{e}");
    // A FIFO in the folder.
    std::fs::remove_file(&sidecar).unwrap();
    mkfifo(&sidecar);
    let e = message(load_quickly(dir.path(), "grid(\"ball.npy\")", LoadOptions::default()));
    assert!(e.contains("ball.npy.json: is a FIFO (named pipe), not a regular file"), "{e}");
}

#[test]
fn fifos_devices_and_folders_named_as_assets_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    mkfifo(&dir.path().join("pipe.obj"));
    mkfifo(&dir.path().join("pipe.npy"));
    std::fs::create_dir(dir.path().join("folder.stl")).unwrap();
    // A device in the folder (mknod needs privileges; /dev/zero's numbers),
    // and a link to one where outside paths are allowed.
    let device = std::process::Command::new("mknod")
        .arg(dir.path().join("zdev.obj"))
        .args(["c", "1", "5"])
        .status()
        .is_ok_and(|s| s.success());
    std::os::unix::fs::symlink("/dev/zero", dir.path().join("zlink.stl")).unwrap();
    let mut cases = vec![
        ("mesh(\"pipe.obj\")", "pipe.obj: is a FIFO (named pipe), not a regular file", false),
        ("grid(\"pipe.npy\", [-1, -1, -1], [1, 1, 1])", "pipe.npy: is a FIFO (named pipe)", false),
        ("mesh(\"folder.stl\")", "folder.stl: is a directory, not a regular file", false),
        ("mesh(\"zlink.stl\")", "zlink.stl: outside the scene's folder", false),
        ("mesh(\"zlink.stl\")", "/dev/zero: unsupported mesh format", true),
    ];
    if device {
        cases.push(("mesh(\"zdev.obj\")", "zdev.obj: is a character device, not a regular file", false));
    }
    for (script, what, allow) in cases {
        let opts = LoadOptions { allow_outside_paths: allow, ..LoadOptions::default() };
        let e = message(load_quickly(dir.path(), script, opts));
        assert!(e.contains(what), "{script}: {e}");
    }
}

#[test]
fn scene_files_that_are_not_regular_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.rhai");
    mkfifo(&fifo);
    let e = message(load_path_quickly(fifo, LoadOptions::default()));
    assert!(e.contains("is a FIFO (named pipe), not a regular file"), "{e}");
    let e = message(load_path_quickly("/dev/zero".into(), LoadOptions::default()));
    assert!(e.contains("is a character device, not a regular file"), "{e}");
    let e = message(load_path_quickly(dir.path().to_path_buf(), LoadOptions::default()));
    assert!(e.contains("is a directory, not a regular file"), "{e}");
    // A file whose reported length (0) is not its size.
    let status = PathBuf::from("/proc/self/status");
    if status.exists() {
        let mut opts = LoadOptions::default();
        opts.limits.max_source_len = 100;
        let e = message(load_path_quickly(status, opts));
        assert!(e.contains("more than the limit of 100 bytes"), "{e}");
    }
}

#[test]
fn a_utf8_byte_order_mark_is_not_a_syntax_error() {
    load_str("\u{feff}sphere(1.0)", "bom.rhai", &LoadOptions::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    load_quickly(dir.path(), "\u{feff}// a comment\nsphere(1.0)", LoadOptions::default()).unwrap();
}
