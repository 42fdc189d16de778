//! Scene-relative asset paths stay inside the scene's folder.

use std::path::Path;

use spheretrace_field::{resolve_asset, FieldError};

#[test]
fn paths_resolve_relative_to_the_scene_and_stay_inside() {
    let root = tempfile::tempdir().unwrap();
    let scene = root.path().join("scene");
    std::fs::create_dir_all(scene.join("fields")).unwrap();
    std::fs::write(scene.join("fields/a.npy"), b"x").unwrap();
    std::fs::write(root.path().join("secret.npy"), b"x").unwrap();
    let ok = resolve_asset(&scene, Path::new("fields/a.npy"), false).unwrap();
    assert!(ok.ends_with("fields/a.npy"));
    assert!(resolve_asset(&scene, Path::new("fields/../fields/a.npy"), false).is_ok());
    for outside in ["../secret.npy", root.path().join("secret.npy").to_str().unwrap()] {
        let e = resolve_asset(&scene, Path::new(outside), false).unwrap_err();
        assert!(matches!(e, FieldError::OutsideRoot { .. }), "{outside}: {e}");
        assert!(resolve_asset(&scene, Path::new(outside), true).is_ok());
    }
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(root.path().join("secret.npy"), scene.join("link.npy")).unwrap();
        let e = resolve_asset(&scene, Path::new("link.npy"), false).unwrap_err();
        assert!(matches!(e, FieldError::OutsideRoot { .. }), "{e}");
    }
    let e = resolve_asset(&scene, Path::new("missing.npy"), false).unwrap_err();
    assert!(matches!(e, FieldError::Io { .. }) && e.to_string().contains("missing.npy"), "{e}");
}
