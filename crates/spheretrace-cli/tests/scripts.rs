//! The CLI with scene scripts: `render SCENE.rhai`, `--set`, script errors,
//! `eval`, `check` and `render --watch`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn spheretrace(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spheretrace")).args(args).stdin(Stdio::null()).output().expect("run spheretrace")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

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
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(
            err.contains(
                "half.rhai:2: warning: sphere(radius): `radius` is 0, the result of the integer division 1 / 2"
            ),
            "{args:?}: {err}"
        );
        assert!(err.contains("half.rhai:2: warning: box(hx, hy, hz): `hy` is 0, so the shape has no volume"), "{err}");
    }
}
