//! Untrusted inputs (FIFOs, devices, directories, lying sizes) and
//! all-or-nothing outputs. Every case must end at once with a clear error.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use spheretrace_files::{input, output};

fn mkfifo(path: &Path) {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0, "mkfifo {}", path.display());
}

/// Runs `f` and checks it returned within the 10 s every hostile case gets.
fn quick<T>(f: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let out = f();
    assert!(start.elapsed() < Duration::from_secs(10), "took {:?}", start.elapsed());
    out
}

#[test]
fn fifo_input_is_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("scene.rhai");
    mkfifo(&fifo);
    let err = quick(|| input::read(&fifo, 1000)).unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
    assert_eq!(err.to_string(), "is a FIFO (named pipe), not a regular file");
    // Through a symbolic link too.
    let link = dir.path().join("link.obj");
    std::os::unix::fs::symlink(&fifo, &link).unwrap();
    assert!(quick(|| input::open(&link)).unwrap_err().to_string().contains("FIFO"));
}

#[test]
fn device_and_directory_inputs_are_refused() {
    if Path::new("/dev/zero").exists() {
        let err = quick(|| input::read(Path::new("/dev/zero"), 1 << 20)).unwrap_err();
        assert_eq!(err.to_string(), "is a character device, not a regular file");
    }
    let dir = tempfile::tempdir().unwrap();
    let err = input::read(dir.path(), 1 << 20).unwrap_err();
    assert_eq!(err.to_string(), "is a directory, not a regular file");
    let missing = input::read(&dir.path().join("nope"), 10).unwrap_err();
    assert_eq!(missing.kind(), std::io::ErrorKind::NotFound);
}

#[test]
fn reads_are_bounded_whatever_the_reported_size() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("big.txt");
    std::fs::write(&f, vec![b'a'; 1001]).unwrap();
    let err = input::read(&f, 1000).unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::FileTooLarge);
    assert!(err.to_string().contains("limit of 1000 bytes"), "{err}");
    assert_eq!(input::read(&f, 1001).unwrap().len(), 1001);
    // /proc files report a length of 0 but have content: the content
    // counts, not the length.
    let status = Path::new("/proc/self/status");
    if status.exists() {
        assert_eq!(std::fs::metadata(status).unwrap().len(), 0);
        assert_eq!(input::read(status, 10).unwrap_err().kind(), std::io::ErrorKind::FileTooLarge);
        assert!(!input::read_to_string(status, 1 << 20).unwrap().is_empty());
    }
    std::fs::write(&f, b"ok\xff").unwrap();
    let err = input::read_to_string(&f, 100).unwrap_err();
    assert!(err.to_string().contains("not UTF-8 text (invalid byte at offset 2)"), "{err}");
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[test]
fn a_failed_stage_keeps_every_old_file() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.npy"));
    std::fs::write(&a, "old a").unwrap();
    std::fs::write(&b, "old b").unwrap();
    let run = || -> std::io::Result<()> {
        let first = output::stage(&a, |w| w.write_all(b"new a"))?;
        let second = output::stage(&b, |_| Err(std::io::Error::other("disk full")))?;
        output::commit(vec![first, second]).map_err(|(_, e)| e)
    };
    assert_eq!(run().unwrap_err().to_string(), "disk full");
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
    assert_eq!(std::fs::read_to_string(&b).unwrap(), "old b");
    assert_eq!(names(dir.path()), ["a.png", "b.npy"]);
    // Both staged: both replaced.
    let first = output::stage(&a, |w| w.write_all(b"new a")).unwrap();
    let second = output::stage::<std::io::Error>(&b, |w| w.write_all(b"new b")).unwrap();
    assert!(first.temp().file_name().unwrap().to_string_lossy().starts_with(".a.png.spheretrace-tmp."));
    output::commit(vec![first, second]).unwrap();
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
    assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
    assert_eq!(names(dir.path()), ["a.png", "b.npy"]);
}

#[test]
fn overwriting_keeps_the_mode() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    for mode in [0o600, 0o640, 0o755] {
        let f = dir.path().join(format!("out{mode:o}.png"));
        std::fs::write(&f, "old").unwrap();
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(mode)).unwrap();
        output::write_atomic::<std::io::Error>(&f, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::metadata(&f).unwrap().permissions().mode() & 0o777, mode);
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "new");
    }
    // A new file follows the umask (0666 less it), as File::create does.
    let plain = dir.path().join("plain");
    std::fs::File::create(&plain).unwrap();
    let new = dir.path().join("new.png");
    output::write_atomic::<std::io::Error>(&new, |w| w.write_all(b"x")).unwrap();
    let mode = |p: &PathBuf| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&new), mode(&plain));
}

#[test]
fn stale_temporaries_of_dead_processes_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("beauty.png");
    // A process that has exited: its id is free (until reused, which
    // a just-reaped child's id is not within this test).
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let stale = dir.path().join(format!(".beauty.png.spheretrace-tmp.{dead}"));
    std::fs::write(&stale, vec![0u8; 1000]).unwrap();
    // One of a running process (ours is skipped; the parent of the test
    // runner is alive) and one of another output are kept.
    let alive = dir.path().join(format!(".beauty.png.spheretrace-tmp.{}", std::os::unix::process::parent_id()));
    std::fs::write(&alive, "x").unwrap();
    let other = dir.path().join(format!(".depth.npy.spheretrace-tmp.{dead}"));
    std::fs::write(&other, "x").unwrap();
    output::write_atomic::<std::io::Error>(&target, |w| w.write_all(b"png")).unwrap();
    assert!(!stale.exists());
    assert!(alive.exists() && other.exists());
    assert!(target.exists());
}
