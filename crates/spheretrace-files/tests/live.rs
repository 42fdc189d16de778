//! What a signal handler removes. Alone in its own test binary: it removes
//! every temporary of the process, which would disturb other tests.

use std::io::Write;

use spheretrace_files::output;

#[test]
fn live_temporaries_are_removed_on_request() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("x.exr");
    let staged = output::stage::<std::io::Error>(&target, |w| w.write_all(b"data")).unwrap();
    assert!(staged.temp().exists());
    output::remove_live_temporaries();
    assert!(!staged.temp().exists());
    drop(staged);
    assert!(!target.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
