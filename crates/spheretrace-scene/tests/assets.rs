//! `grid()` and `mesh()`: files next to the scene, read through
//! spheretrace-field. Each test bakes or writes its files into a fresh
//! temporary folder, writes a scene script there and loads it.

use std::path::Path;
use std::sync::{Arc, Mutex};

use glam::Vec3;
use spheretrace_core::{sphere, Aabb, Grid, Node, Shape};
use spheretrace_field::mesh::icosphere;
use spheretrace_field::{bake, no_progress, save_grid, BakeOptions};
use spheretrace_scene::{check, load_file_detailed, load_str, ErrorKind, GridLimits, LoadOptions, Loaded, SceneError};

/// Bakes the unit sphere at 48³ into `dir/sphere.npy` (+ sidecar).
fn bake_sphere(dir: &Path) -> Grid {
    let grid = bake(&sphere(1.0), &BakeOptions::new(48), &no_progress).unwrap();
    save_grid(&dir.join("sphere.npy"), &grid, Some("sphere(1)")).unwrap();
    grid
}

fn load_in(dir: &Path, script: &str, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    let path = dir.join("scene.rhai");
    std::fs::write(&path, script).unwrap();
    load_file_detailed(&path, opts)
}

fn load_ok(dir: &Path, script: &str) -> Loaded {
    load_in(dir, script, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

#[track_caller]
fn load_err(dir: &Path, script: &str) -> SceneError {
    match load_in(dir, script, &LoadOptions::default()) {
        Ok(_) => panic!("expected an error from:\n{script}"),
        Err(e) => e,
    }
}

/// Deterministic points filling `[-r, r]³` (a 3D lattice, offset so that
/// none sits on a grid sample).
fn points(r: f32, n: usize) -> Vec<Vec3> {
    let mut v = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let t = |a: usize, o: f32| -r + 2.0 * r * (a as f32 + o) / n as f32;
                v.push(Vec3::new(t(i, 0.37), t(j, 0.61), t(k, 0.13)));
            }
        }
    }
    v
}

fn max_error(a: &Shape, b: &Shape, pts: &[Vec3]) -> (f32, Vec3) {
    pts.iter().map(|&p| ((a.distance(p) - b.distance(p)).abs(), p)).fold((0.0, Vec3::ZERO), |m, x| {
        if x.0 > m.0 {
            x
        } else {
            m
        }
    })
}

#[test]
fn a_baked_sphere_grid_is_close_to_the_analytic_sphere() {
    let dir = tempfile::tempdir().unwrap();
    bake_sphere(dir.path());
    let l = load_ok(dir.path(), "grid(\"sphere.npy\")");
    // Inside the padded box (±1.2) the error is the trilinear one,
    // about h²/8·|∇²d| with h = 0.05: well under 0.01.
    let (err, at) = max_error(&l.scene.shape, &sphere(1.0), &points(1.15, 14));
    assert!(err < 5e-3, "max error {err} at {at}");
    // Outside the box the continuation is a bound close to the distance.
    for p in [Vec3::new(3.0, 0.0, 0.0), Vec3::new(2.0, 2.0, -2.0)] {
        let d = l.scene.shape.distance(p);
        assert!(d <= p.length() - 1.0 + 1e-3 && d > 0.6 * (p.length() - 1.0), "{d} at {p}");
    }
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
}

#[test]
fn explicit_bounds_override_the_sidecar_and_need_none() {
    let dir = tempfile::tempdir().unwrap();
    let g = bake_sphere(dir.path());
    // The same samples over a box twice as large: a sphere of radius 2
    // whose values are halved distances (|p|/2 - 1).
    let b = g.bounds();
    let script = format!(
        "grid(\"sphere.npy\", [{}, {}, {}], [{}, {}, {}])",
        2.0 * b.min.x,
        2.0 * b.min.y,
        2.0 * b.min.z,
        2.0 * b.max.x,
        2.0 * b.max.y,
        2.0 * b.max.z
    );
    let s = load_ok(dir.path(), &script).scene.shape;
    for p in points(2.3, 8) {
        let want = p.length() / 2.0 - 1.0;
        assert!((s.distance(p) - want).abs() < 5e-3, "{} vs {want} at {p}", s.distance(p));
    }
    // Without a sidecar, explicit bounds still load; bounds from the
    // sidecar then fail with a message naming it.
    std::fs::copy(dir.path().join("sphere.npy"), dir.path().join("bare.npy")).unwrap();
    let s = load_ok(dir.path(), "grid(\"bare.npy\", [-1.2, -1.2, -1.2], [1.2, 1.2, 1.2])").scene.shape;
    assert!(s.distance(Vec3::ZERO) < -0.9);
    let e = load_err(dir.path(), "let a = 1;\n  grid(\"bare.npy\")");
    assert_eq!(e.kind(), ErrorKind::Asset, "{e}");
    assert_eq!((e.line(), e.column()), (Some(2), Some(3)), "{e}");
    assert!(e.message().contains("bare.npy.json"), "{e}");
    // Bad explicit bounds are value errors.
    let e = load_err(dir.path(), "grid(\"sphere.npy\", [1, 0, 0], [0, 1, 1])");
    assert_eq!(e.kind(), ErrorKind::Value, "{e}");
}

#[test]
fn grids_combine_with_analytic_shapes() {
    let dir = tempfile::tempdir().unwrap();
    bake_sphere(dir.path());
    // Each scene once with the grid and once with the analytic sphere in
    // its place. Near the surface (where the grid's points are inside its
    // box) the fields agree up to the interpolation error; farther out the
    // grid's continuation is a bound, below the analytic distance.
    let cases = [
        "G | box(0.4, 0.4, 0.4).translate(1.2, 0, 0)",
        "G.translate(0.5, -0.25, 0.1) - sphere(0.6).translate(1, 0, 0)",
        "G.scale(1.5).rotate_y(30) & box(1, 1, 1)",
        "smooth_union(G, sphere(0.5).translate(0, 1.1, 0), 0.3)",
        "G.smooth_difference(cylinder(0.3, 2), 0.1)",
        "union([G.translate(-1, 0, 0), G.translate(1, 0, 0)]).color(0.5, 0.5, 0.5)",
    ];
    for case in cases {
        let with_grid = load_ok(dir.path(), &case.replace('G', "grid(\"sphere.npy\")")).scene.shape;
        let analytic = load_ok(dir.path(), &case.replace('G', "sphere(1)")).scene.shape;
        let mut near = 0;
        for p in points(1.8, 16) {
            let (g, a) = (with_grid.distance(p), analytic.distance(p));
            assert!(g <= a + 1e-2, "{case}: {g} above the distance {a} at {p}");
            if a.abs() < 0.15 {
                near += 1;
                assert!((g - a).abs() < 1e-2, "{case}: {g} vs {a} at {p}");
            }
        }
        assert!(near > 50, "{case}: only {near} points near the surface");
    }
}

#[test]
fn repeated_calls_share_one_grid() {
    let dir = tempfile::tempdir().unwrap();
    bake_sphere(dir.path());
    let s = load_ok(dir.path(), "grid(\"sphere.npy\") | grid(\"./sphere.npy\").translate(3, 0, 0)").scene.shape;
    let mut grids: Vec<Arc<Grid>> = Vec::new();
    collect_grids(&s, &mut grids);
    assert_eq!(grids.len(), 2);
    assert!(Arc::ptr_eq(&grids[0], &grids[1]));
}

fn collect_grids(s: &Shape, out: &mut Vec<Arc<Grid>>) {
    if let Node::Grid(g) = s.node() {
        out.push(g.clone());
    }
    for c in s.children() {
        collect_grids(c, out);
    }
}

#[test]
fn paths_outside_the_scene_folder_are_rejected_with_their_location() {
    let root = tempfile::tempdir().unwrap();
    let scene_dir = root.path().join("scene");
    std::fs::create_dir(&scene_dir).unwrap();
    bake_sphere(root.path()); // root/sphere.npy: just outside
    let outside = root.path().join("sphere.npy");
    let cases = [
        ("let s = grid(\"../sphere.npy\");\ns", 1, 9, "leaves the scene's folder"),
        ("\n  grid(\"sub/../../sphere.npy\")", 2, 3, "leaves the scene's folder"),
        (&*format!("grid(\"{}\")", outside.display()), 1, 1, "absolute path"),
        ("mesh(\"/etc/hostname.obj\")", 1, 1, "absolute path"),
    ];
    for (script, line, col, text) in cases {
        let e = load_err(&scene_dir, script);
        assert_eq!(e.kind(), ErrorKind::Asset, "{e}");
        assert_eq!((e.line(), e.column()), (Some(line), Some(col)), "{e}");
        assert!(e.message().contains(text), "{e}");
        assert!(e.notes().iter().any(|n| n.contains("--allow-outside-paths")), "{e}");
    }
    // A symbolic link inside the folder that leads out is caught too.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&outside, scene_dir.join("link.npy")).unwrap();
        std::os::unix::fs::symlink(root.path().join("sphere.npy.json"), scene_dir.join("link.npy.json")).unwrap();
        let e = load_err(&scene_dir, "grid(\"link.npy\")");
        assert_eq!(e.kind(), ErrorKind::Asset, "{e}");
        assert!(e.message().contains("outside the scene's folder"), "{e}");
    }
    // The option lets them through.
    let opts = LoadOptions { allow_outside_paths: true, ..LoadOptions::default() };
    let l =
        load_in(&scene_dir, "grid(\"../sphere.npy\") | grid(\"link.npy\")", &opts).unwrap_or_else(|e| panic!("{e}"));
    assert!(l.scene.shape.distance(Vec3::ZERO) < -0.9);
}

#[test]
fn missing_and_malformed_files_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let e = load_err(dir.path(), "sphere(1) |\n grid(\"nope.npy\")");
    assert_eq!((e.kind(), e.line(), e.column()), (ErrorKind::Asset, Some(2), Some(2)), "{e}");
    assert!(e.message().contains("grid(\"nope.npy\")") && e.message().contains("nope.npy"), "{e}");
    assert!(e.notes().iter().any(|n| n.contains("relative to the scene file")), "{e}");

    std::fs::write(dir.path().join("junk.npy"), b"this is not numpy").unwrap();
    let e = load_err(dir.path(), "grid(\"junk.npy\", [0, 0, 0], [1, 1, 1])");
    assert_eq!(e.kind(), ErrorKind::Asset, "{e}");
    assert!(e.message().contains("not a .npy file"), "{e}");

    let e = load_err(dir.path(), "mesh(\"model.obj\")");
    assert_eq!(e.kind(), ErrorKind::Asset, "{e}");
    assert!(e.message().contains("model.obj"), "{e}");
    std::fs::write(dir.path().join("model.3ds"), b"3ds\n").unwrap();
    let e = load_err(dir.path(), "mesh(\"model.3ds\")");
    assert!(e.message().contains("unsupported mesh format"), "{e}");
    // Only NaN triangles: nothing left is an error, not an empty shape.
    std::fs::write(dir.path().join("nan.obj"), "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = load_err(dir.path(), "mesh(\"nan.obj\")");
    assert!(e.message().contains("no usable triangles"), "{e}");
    let e = load_err(dir.path(), "mesh(\"nan.obj\", 1)");
    assert_eq!(e.kind(), ErrorKind::Value, "{e}");
    assert!(e.message().contains("resolution"), "{e}");
}

#[test]
fn a_scene_without_a_folder_reads_no_files() {
    let e = load_str("grid(\"sphere.npy\")", "inline.rhai", &LoadOptions::default()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Asset, "{e}");
    assert!(e.message().contains("no folder"), "{e}");
}

#[test]
fn the_grid_size_limit_applies() {
    let dir = tempfile::tempdir().unwrap();
    bake_sphere(dir.path());
    write_obj(&dir.path().join("ico.obj"), &icosphere(2));
    let opts = LoadOptions { grid_limits: GridLimits { max_samples: 1000 }, ..LoadOptions::default() };
    for script in ["grid(\"sphere.npy\")", "mesh(\"ico.obj\")"] {
        let e = load_in(dir.path(), script, &opts).expect_err(script);
        assert_eq!(e.kind(), ErrorKind::Asset, "{e}");
        assert!(e.message().contains("limit of 1000"), "{e}");
    }
}

// --- meshes -------------------------------------------------------------------

/// The cube [-1, 1]³ as 12 triangles.
fn cube() -> (Vec<Vec3>, Vec<[usize; 3]>) {
    let v = (0..8)
        .map(|i| Vec3::new((i & 1) as f32 * 2.0 - 1.0, (i >> 1 & 1) as f32 * 2.0 - 1.0, (i >> 2) as f32 * 2.0 - 1.0))
        .collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let f = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    (v, f)
}

fn write_obj(path: &Path, (v, f): &(Vec<Vec3>, Vec<[usize; 3]>)) {
    let mut s = String::from("# written by tests/assets.rs\n");
    for p in v {
        s.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    for t in f {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn a_meshed_sphere_and_cube_are_close_to_the_analytic_shapes() {
    let dir = tempfile::tempdir().unwrap();
    write_obj(&dir.path().join("ico.obj"), &icosphere(4));
    write_obj(&dir.path().join("cube.obj"), &cube());
    let l = load_ok(dir.path(), "mesh(\"ico.obj\")");
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    // Facets (5120 triangles) are within 1.5e-3 of the sphere, the 64³
    // grid (h ≈ 0.04) adds about 1e-3.
    let (err, at) = max_error(&l.scene.shape, &sphere(1.0), &points(1.15, 12));
    assert!(err < 6e-3, "sphere: max error {err} at {at}");

    // The cube's edges and corners round off by about a cell; away from
    // them (at least two cells) the field matches the box.
    let cube_shape = load_ok(dir.path(), "mesh(\"cube.obj\", 48)").scene.shape;
    let analytic = spheretrace_core::cuboid(Vec3::ONE);
    let h = 2.4 / 47.0;
    let mut worst = 0.0f32;
    for p in points(1.15, 14) {
        let a = p.abs();
        let mut s = [a.x, a.y, a.z];
        s.sort_by(f32::total_cmp);
        // Near an edge: the two largest |coordinates| both near 1.
        // Near an edge (the two largest |coordinates| both near or past
        // 1), or inside near the medial planes |x| = |y| etc., where the
        // distance has a kink that trilinear interpolation rounds off.
        let inside = s[2] < 1.0;
        if (s[1] - 1.0).abs() < 2.0 * h || (s[1] > 1.0 && s[2] > 1.0) || (inside && s[2] - s[1] < 2.0 * h) {
            continue;
        }
        worst = worst.max((cube_shape.distance(p) - analytic.distance(p)).abs());
    }
    assert!(worst < 5e-3, "cube: max error {worst} away from edges");
    let mut grids = Vec::new();
    collect_grids(&cube_shape, &mut grids);
    assert_eq!(grids[0].dims()[0], 48);
}

#[test]
fn mesh_cleaning_is_reported_as_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let (mut v, mut f) = icosphere(2);
    f.push([0, 5, 0]); // degenerate
    v.push(Vec3::NAN);
    f.push([0, 1, v.len() - 1]); // a NaN vertex
    write_obj(&dir.path().join("dirty.obj"), &(v, f));
    let printed = Arc::new(Mutex::new(Vec::<String>::new()));
    let sink = printed.clone();
    let opts = LoadOptions {
        print: Some(Arc::new(move |line: &str| sink.lock().unwrap().push(line.to_string()))),
        ..LoadOptions::default()
    };
    let l = load_in(dir.path(), "let m = mesh(\"dirty.obj\", 24);\nm | mesh(\"dirty.obj\", 24)", &opts)
        .unwrap_or_else(|e| panic!("{e}"));
    // Once, although the mesh is used twice (the second call hits the cache).
    assert_eq!(l.warnings.len(), 1, "{:?}", l.warnings);
    let w = &l.warnings[0];
    assert!(w.contains("scene.rhai:1: warning: mesh(\"dirty.obj\") was cleaned"), "{w}");
    assert!(w.contains("1 degenerate") && w.contains("1 with NaN or infinite coordinates"), "{w}");
    assert_eq!(*printed.lock().unwrap(), l.warnings);
    // The cleaned mesh is still the (coarse) sphere.
    let d = l.scene.shape.distance(Vec3::new(0.0, 0.0, 0.5));
    assert!((d + 0.5).abs() < 0.05, "{d}");
}

/// A cube mesh with inward normals loaded with no warning and no inside:
/// it is flipped, with a warning saying so.
#[test]
fn a_mesh_wound_inside_out_is_flipped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = cube();
    let inward: Vec<[usize; 3]> = f.iter().map(|&[a, b, c]| [a, c, b]).collect();
    write_obj(&dir.path().join("in.obj"), &(v, inward));
    let l = load_ok(dir.path(), "mesh(\"in.obj\", 24)");
    assert_eq!(l.warnings.len(), 1, "{:?}", l.warnings);
    assert!(l.warnings[0].contains("mesh(\"in.obj\") was wound inside out"), "{}", l.warnings[0]);
    assert!(l.scene.shape.distance(Vec3::ZERO) < -0.9);
}

/// The files a load read, for `render --watch`: each grid with its
/// sidecar and each mesh, once, resolved against the scene's folder.
#[test]
fn a_load_lists_the_files_it_read() {
    let dir = tempfile::tempdir().unwrap();
    bake_sphere(dir.path());
    write_obj(&dir.path().join("cube.obj"), &cube());
    let l =
        load_ok(dir.path(), "grid(\"sphere.npy\") | grid(\"sphere.npy\").translate(3, 0, 0) | mesh(\"cube.obj\", 12)");
    let names: Vec<String> = l.files.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["sphere.npy", "sphere.npy.json", "cube.obj"]);
    assert!(l.files.iter().all(|p| p.exists()), "{:?}", l.files);
    assert!(load_ok(dir.path(), "sphere(1)").files.is_empty());
}

// --- check ----------------------------------------------------------------------

#[test]
fn check_warns_about_steep_grids_and_grids_that_touch_their_box() {
    let dir = tempfile::tempdir().unwrap();
    let g = bake_sphere(dir.path());
    // A distance grid: no warning.
    let scene = load_ok(dir.path(), "grid(\"sphere.npy\")").scene;
    let r = check(&scene);
    assert!(r.warnings.iter().all(|w| !w.message.contains("grid")), "{r}");
    // Values scaled by 3 (as from a network trained without an eikonal
    // term): L ≈ 3 and a warning that they are not distances.
    let scaled: Vec<f32> = g.samples().iter().map(|v| 3.0 * v).collect();
    let steep = Grid::new(g.dims(), g.bounds(), scaled).unwrap();
    save_grid(&dir.path().join("steep.npy"), &steep, None).unwrap();
    let r = check(&load_ok(dir.path(), "grid(\"steep.npy\")").scene);
    let w = r.warnings.iter().find(|w| w.message.contains("per unit")).unwrap_or_else(|| panic!("{r}"));
    assert!(w.message.contains("not true distances"), "{}", w.message);
    assert!(r.lipschitz > 2.5, "{r}");
    // A box cutting through the solid.
    let tight = sphere(1.0).bake(Aabb::new(Vec3::splat(-0.8), Vec3::splat(0.8)), [12, 12, 12]).unwrap();
    save_grid(&dir.path().join("tight.npy"), &tight, None).unwrap();
    let r = check(&load_ok(dir.path(), "grid(\"tight.npy\")").scene);
    assert!(r.warnings.iter().any(|w| w.message.contains("touches its box")), "{r}");
}
