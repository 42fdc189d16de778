//! The CLI with scene scripts: `render SCENE.rhai`, `--set`, script errors,
//! `eval`, `check` and `render --watch`.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::{s, spheretrace, write};

fn png_size(path: &Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let reader = decoder.read_info().unwrap();
    (reader.info().width, reader.info().height)
}

const BALL: &str = r#"
camera(#{ eye: [0, 1.5, 6], target: [0, 0.5, 0], fov: 40 });
let r = param("r", 1.0);
sphere(r).translate(0, r, 0).color(0.9, 0.3, 0.2) | plane([0, 1, 0], 0)
"#;

#[test]
fn renders_a_scene_script_with_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "ball.rhai", BALL);
    let out = dir.path().join("ball.png");
    let depth = dir.path().join("depth.npy");
    let r = spheretrace(&[
        "render",
        s(&scene),
        "-o",
        s(&out),
        "--width",
        "64",
        "--height",
        "48",
        "--set",
        "r=0.5",
        "--aov",
        &format!("depth={}", s(&depth)),
        "--quiet",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(png_size(&out), (64, 48));
    // The camera looks at (0, 0.5, 0), the centre of the r = 0.5 ball: the
    // centre pixel's depth is |eye - centre| - r.
    let bytes = std::fs::read(&depth).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    assert_eq!(npy.shape(), &[48, 64]);
    let d: Vec<f32> = npy.into_vec().unwrap();
    let centre = d[24 * 64 + 32];
    let expected = (1.0f32 + 36.0).sqrt() - 0.5;
    assert!((centre - expected).abs() < 0.05, "centre depth {centre}, expected about {expected}");
}

#[test]
fn script_errors_show_file_line_column_and_caret() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "typo.rhai", "let a = sphere(1);\na |\n  spher(2)\n");
    let out = dir.path().join("typo.png");
    let r = spheretrace(&["render", s(&scene), "-o", s(&out)]);
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("typo.rhai:3:3"), "{err}");
    assert!(err.contains("did you mean `sphere`"), "{err}");
    assert!(err.contains("  spher(2)") && err.contains("^"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists());
    // An unknown --set name is an error too, naming it.
    let ok = write(dir.path(), "ok.rhai", BALL);
    let r = spheretrace(&["render", s(&ok), "-o", s(&out), "--set", "radius=2"]);
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("radius"));
    // Built-in scenes take no parameters.
    let r = spheretrace(&["render", "default", "-o", s(&out), "--set", "r=2"]);
    assert!(!r.status.success());
    assert!(!out.exists());
}

fn write_points(path: &Path, points: &[[f64; 3]]) {
    let flat: Vec<f64> = points.iter().flatten().copied().collect();
    let mut buf = Vec::new();
    {
        use npyz::WriterBuilder;
        let mut w = npyz::WriteOptions::<f64>::new()
            .default_dtype()
            .shape(&[points.len() as u64, 3])
            .writer(&mut buf)
            .begin_nd()
            .unwrap();
        w.extend(flat).unwrap();
        w.finish().unwrap();
    }
    std::fs::write(path, buf).unwrap();
}

#[test]
fn eval_samples_the_field_at_points() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "s.rhai", "sphere(1).translate(1, 0, 0)");
    let pts = dir.path().join("p.npy");
    let mut points = Vec::new();
    for i in 0..500 {
        let t = i as f64 * 0.37;
        points.push([t.sin() * 3.0, (t * 1.3).cos() * 2.0, (t * 0.7).sin()]);
    }
    write_points(&pts, &points);
    let out = dir.path().join("d.npy");
    let r = spheretrace(&["eval", s(&scene), "--points", s(&pts), "-o", s(&out)]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let bytes = std::fs::read(&out).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    assert_eq!(npy.shape(), &[500]);
    assert_eq!(npy.dtype().descr(), "'<f4'");
    let d: Vec<f32> = npy.into_vec().unwrap();
    for (p, d) in points.iter().zip(d) {
        let truth = ((p[0] - 1.0).powi(2) + p[1].powi(2) + p[2].powi(2)).sqrt() - 1.0;
        assert!((d as f64 - truth).abs() < 1e-5, "{p:?}: {d} vs {truth}");
    }
}

#[test]
fn eval_rejects_bad_point_files() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "s.rhai", "sphere(1)");
    let out = dir.path().join("d.npy");
    // Rank 1.
    let rank1 = dir.path().join("r1.npy");
    {
        use npyz::WriterBuilder;
        let mut buf = Vec::new();
        let mut w = npyz::WriteOptions::<f32>::new().default_dtype().shape(&[6]).writer(&mut buf).begin_nd().unwrap();
        w.extend([0.0f32; 6]).unwrap();
        w.finish().unwrap();
        std::fs::write(&rank1, buf).unwrap();
    }
    // Truncated: a valid header promising 1000 points, then 10 values.
    let trunc = dir.path().join("t.npy");
    write_points(&trunc, &[[0.0; 3]; 1000]);
    let bytes = std::fs::read(&trunc).unwrap();
    std::fs::write(&trunc, &bytes[..bytes.len() - 23_000]).unwrap();
    let junk = write(dir.path(), "j.npy", "not an npy file");
    for (bad, what) in [(&rank1, "(N, 3)"), (&trunc, "truncated"), (&junk, "npy")] {
        let r = spheretrace(&["eval", s(&scene), "--points", s(bad), "-o", s(&out)]);
        assert!(!r.status.success());
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(what) && err.lines().count() == 1 && !err.contains("panicked"), "{err}");
        assert!(!out.exists());
    }
}

#[test]
fn check_reports_size_bounds_and_lipschitz() {
    let dir = tempfile::tempdir().unwrap();
    let scene =
        write(dir.path(), "c.rhai", "sphere(1).scale_xyz([2, 1, 1]) | box(1, 1, 1).twist(0.5).translate(3, 0, 0)");
    let r = spheretrace(&["check", s(&scene)]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(out.contains("nodes:") && out.contains("bounds:") && out.contains("lipschitz:"), "{out}");
    assert!(out.contains("non-uniform scale"), "{out}");
    assert!(out.to_lowercase().contains("twist"), "{out}");
}

#[test]
fn watch_re_renders_when_the_scene_changes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "w.rhai", "sphere(1)");
    let out = dir.path().join("w.png");
    let mut child = Command::new(env!("CARGO_BIN_EXE_spheretrace"))
        .args(["render", s(&scene), "-o", s(&out), "--width", "32", "--height", "24", "--watch", "--quiet"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let wait_for = |pred: &dyn Fn() -> bool| {
        let start = Instant::now();
        while !pred() {
            assert!(start.elapsed() < Duration::from_secs(60), "timed out");
            std::thread::sleep(Duration::from_millis(50));
        }
    };
    wait_for(&|| out.exists());
    let first = std::fs::read(&out).unwrap();
    // A broken edit keeps the old image; a good edit replaces it.
    std::thread::sleep(Duration::from_millis(1100));
    std::fs::write(&scene, "sphere(").unwrap();
    std::thread::sleep(Duration::from_millis(800));
    assert_eq!(std::fs::read(&out).unwrap(), first);
    std::fs::write(&scene, "box(0.5, 0.5, 0.5).color(1, 0, 0)").unwrap();
    wait_for(&|| std::fs::read(&out).map(|b| b != first).unwrap_or(false));
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn march_and_engine_flags_keep_the_image() {
    let dir = tempfile::tempdir().unwrap();
    let read_depth = |p: &Path| -> Vec<f32> {
        let bytes = std::fs::read(p).unwrap();
        npyz::NpyFile::new(&bytes[..]).unwrap().into_vec().unwrap()
    };
    let mut masks = Vec::new();
    for extra in [&[][..], &["--march", "relaxed"][..], &["--engine", "program"][..]] {
        let out = dir.path().join("o.png");
        let depth = dir.path().join("d.npy");
        let mut args = vec!["render", "spheres", "-o", s(&out), "--width", "48", "--height", "32", "--quiet"];
        let aov = format!("depth={}", s(&depth));
        args.extend(["--aov", &aov]);
        args.extend(extra);
        let r = spheretrace(&args);
        assert!(r.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&r.stderr));
        masks.push(read_depth(&depth).iter().map(|d| d.is_finite()).collect::<Vec<_>>());
    }
    assert_eq!(masks[0], masks[1], "relaxed marching changes the hit mask");
    assert_eq!(masks[0], masks[2], "the program engine changes the hit mask");
    let r = spheretrace(&["render", "-o", s(&dir.path().join("x.png")), "--march", "fast"]);
    assert!(!r.status.success());
}

fn read_npy(path: &Path) -> (Vec<u64>, Vec<f32>) {
    let bytes = std::fs::read(path).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    let shape = npy.shape().to_vec();
    (shape, npy.into_vec().unwrap())
}

/// A twisted or displaced field is a bound only after division by L:
/// `--normalized` writes D/L, and `--gradient` (N, 4) rows (D, ∇D).
#[test]
fn eval_writes_normalized_values_and_gradients() {
    let dir = tempfile::tempdir().unwrap();
    let bumpy = write(dir.path(), "b.rhai", "sphere(1).displace(\"sines\", 0.2, 5)");
    let ball = write(dir.path(), "s.rhai", "sphere(1).translate(1, 0, 0)");
    let pts = dir.path().join("p.npy");
    let points: Vec<[f64; 3]> = (0..100).map(|i| [i as f64 * 0.05 - 2.0, 0.3, -0.7]).collect();
    write_points(&pts, &points);
    let (plain, norm, grad) = (dir.path().join("a.npy"), dir.path().join("n.npy"), dir.path().join("g.npy"));
    let run = |scene: &Path, out: &Path, extra: &[&str]| {
        let r = spheretrace(&[&["eval", s(scene), "--points", s(&pts), "-o", s(out)][..], extra].concat());
        assert!(r.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&r.stderr));
        read_npy(out)
    };
    let (_, a) = run(&bumpy, &plain, &[]);
    let (_, n) = run(&bumpy, &norm, &["--normalized"]);
    // L = 1 + 0.2·5 = 2.
    for (a, n) in a.iter().zip(&n) {
        assert_eq!(*n, a * 0.5);
    }
    let (shape, g) = run(&ball, &grad, &["--gradient"]);
    assert_eq!(shape, [100, 4]);
    for (p, row) in points.iter().zip(g.chunks_exact(4)) {
        let q = glam::Vec3::new(p[0] as f32 - 1.0, p[1] as f32, p[2] as f32);
        assert!((row[0] - (q.length() - 1.0)).abs() < 1e-5, "{p:?}: {row:?}");
        let want = q.normalize();
        assert!((glam::Vec3::new(row[1], row[2], row[3]) - want).length() < 1e-3, "{p:?}: {row:?}");
    }
    let (shape, _) = run(&bumpy, &grad, &["--gradient", "--normalized"]);
    assert_eq!(shape, [100, 4]);
}

/// `box(1,1,1)` at (NaN, 0, 0) evaluated to -1.0: a point with a NaN or
/// infinite coordinate is a user error (exit 2) naming its row, and no
/// output is written.
#[test]
fn eval_rejects_nan_points_naming_the_row() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "b.rhai", "box(1, 1, 1)");
    let out = dir.path().join("d.npy");
    for (row, bad) in [(3, [f64::NAN, 0.0, 0.0]), (1, [0.0, f64::INFINITY, 0.0]), (2, [0.0, 0.0, 1e300])] {
        let pts = dir.path().join("p.npy");
        let mut points = vec![[0.5, 0.5, 0.5]; 5];
        points[row] = bad;
        write_points(&pts, &points);
        let r = spheretrace(&["eval", s(&scene), "--points", s(&pts), "-o", s(&out)]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert!(err.contains(&format!("row {row} is")) && err.lines().count() == 1, "{err}");
        assert!(!out.exists());
    }
}

/// A tetrahedron, counter-clockwise seen from outside, as OBJ text, its
/// faces turned round when `inward`, scaled by `s`.
fn tetra_obj(inward: bool, s: f32) -> String {
    let mut t = String::new();
    for v in [[-0.5, -0.4, -0.3], [0.7, -0.4, -0.3], [-0.5, 0.8, -0.3], [-0.5, -0.4, 0.9]] {
        t += &format!("v {} {} {}\n", v[0] * s, v[1] * s, v[2] * s);
    }
    for [a, b, c] in [[1, 3, 2], [1, 2, 4], [1, 4, 3], [2, 3, 4]] {
        t += &if inward { format!("f {a} {c} {b}\n") } else { format!("f {a} {b} {c}\n") };
    }
    t
}

/// A mesh with inward normals imported with "4 of 4 triangles kept" and
/// `check` said "warnings: none": both now say the winding was turned
/// round, and the grid has an inside.
#[test]
fn import_and_check_report_a_reversed_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let obj = write(dir.path(), "in.obj", &tetra_obj(true, 1.0));
    let out = dir.path().join("g.npy");
    let r = spheretrace(&["import", s(&obj), "-o", s(&out), "--resolution", "16", "--quiet"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(err.contains("reversed winding") && err.contains("every triangle flipped"), "{err}");
    let (_, g) = read_npy(&out);
    assert!(g.iter().any(|&d| d < 0.0), "the grid has an inside");
    let scene = write(dir.path(), "m.rhai", "mesh(\"in.obj\", 16)");
    let r = spheretrace(&["check", s(&scene)]);
    let text = format!("{}{}", String::from_utf8_lossy(&r.stdout), String::from_utf8_lossy(&r.stderr));
    assert!(r.status.success(), "{text}");
    assert!(text.contains("was wound inside out") && !text.contains("warnings: none"), "{text}");
    // Listed once, in the report.
    assert_eq!(text.matches("was wound inside out").count(), 1, "{text}");
}

/// `--watch` re-rendered only when the script changed, not when a mesh
/// (or grid) file the scene loads did.
#[test]
fn watch_re_renders_when_a_mesh_the_scene_loads_changes() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = write(dir.path(), "t.obj", &tetra_obj(false, 1.0));
    let scene = write(dir.path(), "w.rhai", "camera(#{ eye: [0, 0, 4], target: [0, 0, 0] }); mesh(\"t.obj\", 16)");
    let out = dir.path().join("w.png");
    let mut child = Command::new(env!("CARGO_BIN_EXE_spheretrace"))
        .args(["render", s(&scene), "-o", s(&out), "--width", "32", "--height", "24", "--watch", "--quiet"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let wait_for = |pred: &dyn Fn() -> bool| {
        let start = Instant::now();
        while !pred() {
            assert!(start.elapsed() < Duration::from_secs(60), "timed out");
            std::thread::sleep(Duration::from_millis(50));
        }
    };
    wait_for(&|| out.exists());
    let first = std::fs::read(&out).unwrap();
    std::thread::sleep(Duration::from_millis(1100));
    std::fs::write(&mesh, tetra_obj(false, 1.6)).unwrap();
    wait_for(&|| std::fs::read(&out).map(|b| b != first).unwrap_or(false));
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn check_and_render_warn_about_integer_division_and_zero_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let half =
        write(dir.path(), "half.rhai", "camera(#{ eye: [0, 0, 5] });\nsphere(1/2) | box(1, 0, 1).translate(0, -1, 0)");
    let out = dir.path().join("half.png");
    for args in
        [vec!["check", s(&half)], vec!["render", s(&half), "-o", s(&out), "--width", "16", "--height", "16", "-q"]]
    {
        let r = spheretrace(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        // `render` prints load warnings on stderr as `FILE:LINE: warning: …`;
        // `check` lists them in its report as `- FILE:LINE: …`.
        let err = format!("{}{}", String::from_utf8_lossy(&r.stdout), String::from_utf8_lossy(&r.stderr))
            .replace(": warning: ", ": ");
        assert!(
            err.contains("half.rhai:2: sphere(radius): `radius` is 0, the result of the integer division 1 / 2"),
            "{args:?}: {err}"
        );
        assert!(err.contains("half.rhai:2: box(hx, hy, hz): `hy` is 0, so the shape has no volume"), "{err}");
    }
}

#[test]
fn check_lists_a_zero_size_primitive_once() {
    let dir = tempfile::tempdir().unwrap();
    let half = write(dir.path(), "zero.rhai", "camera(#{ eye: [0, 0, 5] });\nsphere(0) | box(1, 1, 1)");
    let r = spheretrace(&["check", s(&half)]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let out = String::from_utf8_lossy(&r.stdout);
    assert_eq!(out.matches("no volume").count(), 1, "{out}");
    assert!(out.contains("zero.rhai:2: sphere(radius): `radius` is 0"), "{out}");
    assert!(out.contains("warnings:   1"), "{out}");
}
