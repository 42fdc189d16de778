//! Mesh and sidecar files written to mislead the loaders.

use std::path::Path;

use spheretrace_field::{bake, load_grid, load_mesh, no_progress, save_grid, BakeOptions, FieldError};

fn ply(dir: &Path, faces: &str) -> std::path::PathBuf {
    let p = dir.join("m.ply");
    let text = format!(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n{faces}\n"
    );
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_negative_ply_index_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let e = load_mesh(&ply(dir.path(), "3 0 -1 2")).unwrap_err().to_string();
    assert!(e.contains("PLY: face 0 has a negative vertex index (-1)"), "{e}");
    assert!(load_mesh(&ply(dir.path(), "3 0 1 2")).is_ok());
}

#[test]
fn an_oversized_sidecar_is_refused_unread() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.npy");
    let grid = bake(&spheretrace_core::sphere(1.0), &BakeOptions::new(4), &no_progress).unwrap();
    save_grid(&path, &grid, None).unwrap();
    let sc = dir.path().join("g.npy.json");
    std::fs::write(&sc, format!("{{\"x\": \"{}\"}}", "a".repeat(1 << 20))).unwrap();
    let e = load_grid(&path, None).unwrap_err();
    assert!(matches!(e, FieldError::Io { .. }), "{e}");
    assert!(e.to_string().contains("g.npy.json: the file is larger than the limit of 65536 bytes"), "{e}");
}

#[test]
fn bounds_whose_extent_overflows_are_refused_once() {
    use glam::Vec3;
    let b = spheretrace_core::Aabb::new(Vec3::splat(-3e38), Vec3::splat(3e38));
    let e = spheretrace_field::grid_layout(b, 8).unwrap_err();
    assert!(matches!(e, FieldError::BoundsTooLarge { .. }), "{e}");
    // A grid error is the whole message, not repeated as its own source.
    let e = FieldError::from(spheretrace_core::GridError::BadBounds { min: Vec3::ONE, max: Vec3::ZERO });
    let source = std::error::Error::source(&e).map(|s| s.to_string());
    assert!(source.is_none_or(|s| !e.to_string().contains(&s)), "{e}");
    let empty = spheretrace_core::sphere(1.0) & spheretrace_core::sphere(1.0).translate(10.0, 0.0, 0.0);
    assert!(matches!(spheretrace_field::default_bounds(&empty), Err(FieldError::EmptyShape)));
}
