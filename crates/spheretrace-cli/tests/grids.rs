//! `spheretrace bake` and `spheretrace import`.

use std::process::Command;

use glam::Vec3;

mod common;

use common::{s, spheretrace, write};

#[test]
fn bake_writes_a_grid_matching_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "s.rhai", "sphere(1).translate(0.5, 0, 0)");
    let out = dir.path().join("s.npy");
    let r = spheretrace(&["bake", s(&scene), "-o", s(&out), "--resolution", "48", "--quiet"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(dir.path().join("s.npy.json").is_file(), "sidecar written");
    let grid = spheretrace_field::load_grid(&out, None).unwrap();
    assert_eq!(grid.dims(), [48, 48, 48]);
    let b = grid.bounds();
    // Default bounds: the sphere's box padded by 10% of its extent.
    assert!((b.min.x - (-0.5 - 0.2)).abs() < 1e-3 && (b.max.x - 1.7).abs() < 1e-3, "{b:?}");
    // Trilinear error of a sphere at spacing h is about h²/(8r).
    let h = (b.max.x - b.min.x) / 47.0;
    for i in 0..200 {
        let t = i as f32 * 0.61;
        let p = Vec3::new(0.5 + 1.1 * t.sin() * t.cos(), 1.1 * (t * 1.7).sin(), 1.1 * (t * 0.3).cos());
        let truth = (p - Vec3::new(0.5, 0.0, 0.0)).length() - 1.0;
        let d = grid.distance(p);
        assert!((d - truth).abs() <= h * h, "{p}: grid {d}, analytic {truth}");
    }
}

#[test]
fn bake_honours_explicit_bounds_and_rejects_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "p.rhai", "sphere(1) | plane([0, 1, 0], -1)");
    let out = dir.path().join("p.npy");
    // Unbounded without --bounds: a clear error, nothing written.
    let r = spheretrace(&["bake", s(&scene), "-o", s(&out), "--resolution", "16"]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("unbounded") && err.contains("--bounds XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX"), "{err}");
    assert!(!out.exists());
    let r = spheretrace(&["bake", s(&scene), "-o", s(&out), "--resolution", "16", "--bounds", "-2,-2,-2,2,2,2", "-q"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let grid = spheretrace_field::load_grid(&out, None).unwrap();
    assert_eq!(grid.bounds().min, Vec3::splat(-2.0));
    for bad in ["1,2,3", "0,0,0,1,1,x", "1,1,1,0,2,2"] {
        let r = spheretrace(&["bake", s(&scene), "-o", s(&out), "--resolution", "16", "--bounds", bad]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success() && err.contains("--bounds") && err.lines().count() == 1, "{bad}: {err}");
    }
    for (flag, value) in [("--resolution", "1"), ("--resolution", "5000"), ("--max-grid-samples", "1")] {
        let mut args = vec!["bake", s(&scene), "-o", s(&out), "--bounds", "-2,-2,-2,2,2,2"];
        if flag != "--resolution" {
            args.extend(["--resolution", "16"]);
        }
        args.extend([flag, value]);
        let r = spheretrace(&args);
        assert!(!r.status.success(), "{flag} {value}");
    }
    // Over the sample limit: refused before allocating.
    let r = spheretrace(&[
        "bake",
        s(&scene),
        "-o",
        s(&out),
        "--resolution",
        "64",
        "--bounds",
        "-2,-2,-2,2,2,2",
        "--max-grid-samples",
        "1000",
    ]);
    assert!(!r.status.success());
    let r = spheretrace(&["bake", s(&scene), "-o", &format!("{}/x.png", dir.path().display()), "--resolution", "8"]);
    assert!(!r.status.success() && String::from_utf8_lossy(&r.stderr).contains(".npy"));
}

#[test]
fn import_turns_a_mesh_into_a_signed_grid() {
    let dir = tempfile::tempdir().unwrap();
    // A cube of half size 1, with quads and one degenerate triangle.
    let obj = write(
        dir.path(),
        "cube.obj",
        "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
         f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\nf 1 1 2\n",
    );
    let out = dir.path().join("cube.npy");
    let r = spheretrace(&["import", s(&obj), "-o", s(&out), "--resolution", "33", "--quiet"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    // The degenerate triangle is reported even with --quiet.
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("12 of 13 triangles kept") && err.contains("degenerate"), "{err}");
    let grid = spheretrace_field::load_grid(&out, None).unwrap();
    assert!(grid.distance(Vec3::ZERO) < -0.9, "centre is inside");
    assert!((grid.distance(Vec3::new(1.1, 0.0, 0.0)) - 0.1).abs() < 0.02);
    assert!((grid.distance(Vec3::new(0.0, -0.5, 0.0)) + 0.5).abs() < 0.02);
    // Bad inputs.
    let r =
        spheretrace(&["import", &format!("{}/missing.obj", dir.path().display()), "-o", s(&out), "--resolution", "8"]);
    assert!(!r.status.success());
    let ply = write(dir.path(), "m.ply", "ply\n");
    let r = spheretrace(&["import", s(&ply), "-o", s(&out), "--resolution", "8"]);
    assert!(!r.status.success() && !String::from_utf8_lossy(&r.stderr).contains("panicked"));
    let empty = write(dir.path(), "e.obj", "# nothing\n");
    let r = spheretrace(&["import", s(&empty), "-o", &format!("{}/e.npy", dir.path().display()), "--resolution", "8"]);
    assert!(!r.status.success());
    assert!(!dir.path().join("e.npy").exists());
}

/// Regression: a scene given as a bare file name (parent "") could not
/// find the grids next to it.
#[test]
fn grids_next_to_a_bare_scene_name_are_found() {
    let dir = tempfile::tempdir().unwrap();
    let ball = write(dir.path(), "ball.rhai", "sphere(1)");
    let r = spheretrace(&["bake", s(&ball), "-o", s(&dir.path().join("ball.npy")), "--resolution", "16", "-q"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    write(dir.path(), "uses.rhai", "grid(\"ball.npy\").translate(0, 1, 0)");
    let r = Command::new(env!("CARGO_BIN_EXE_spheretrace"))
        .args(["check", "uses.rhai"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn script_file_options_come_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let ball = write(dir.path(), "ball.rhai", "sphere(1)");
    let grid = dir.path().join("ball.npy");
    let r = spheretrace(&["bake", s(&ball), "-o", s(&grid), "--resolution", "16", "-q"]);
    assert!(r.status.success());
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    let outside = write(&dir.path().join("sub"), "o.rhai", "grid(\"../ball.npy\")");
    let r = spheretrace(&["check", s(&outside)]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("leaves the scene's folder"), "{err}");
    // The help names the flag, not the Rust option.
    assert!(err.contains("--allow-outside-paths") && !err.contains("LoadOptions"), "{err}");
    let r = spheretrace(&["check", s(&outside), "--allow-outside-paths"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let r = spheretrace(&["check", s(&outside), "--allow-outside-paths", "--max-grid-samples", "100"]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("more than the limit of 100 (raise the limit with --max-grid-samples)"), "{err}");
}

#[test]
fn bake_and_import_take_one_sample_limit_flag() {
    let dir = tempfile::tempdir().unwrap();
    let ball = write(dir.path(), "ball.rhai", "sphere(1)");
    let out = dir.path().join("ball.npy");
    let r = spheretrace(&["bake", s(&ball), "-o", s(&out), "--resolution", "64", "--max-grid-samples", "1000"]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("(raise the limit with --max-grid-samples)"), "{err}");
    let r = spheretrace(&["bake", s(&ball), "-o", s(&out), "--resolution", "8", "--max-samples", "1000"]);
    assert!(String::from_utf8_lossy(&r.stderr).contains("unexpected argument '--max-samples'"));
    let mesh = write(dir.path(), "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
    let r = spheretrace(&["import", s(&mesh), "-o", s(&out), "--resolution", "64", "--max-grid-samples", "1000"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--max-grid-samples"));
}
