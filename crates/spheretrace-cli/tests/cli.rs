//! The `spheretrace` binary end to end: small renders into temporary
//! directories, AOV files read back, and bad command lines that must fail
//! cleanly (one line, non-zero exit, no file written or damaged).

use std::fs;
use std::io::Cursor;
use std::path::Path;
use std::process::{Command, Output};

fn spheretrace(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spheretrace")).args(args).current_dir(dir).output().expect("run spheretrace")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn assert_success(out: &Output) {
    assert!(out.status.success(), "exit {:?}, stderr: {}", out.status, stderr(out));
}

/// Fails with one line on stderr that says "error", and no panic.
fn assert_clean_failure(out: &Output, what: &str) -> String {
    let err = stderr(out);
    assert!(!out.status.success(), "{what}: should fail; stderr: {err}");
    assert_ne!(out.status.code(), Some(101), "{what}: exit code of a panic");
    assert_eq!(err.lines().count(), 1, "{what}: one line expected, got: {err:?}");
    assert!(err.starts_with("spheretrace: error: "), "{what}: {err:?}");
    assert!(!err.contains("panicked"), "{what}: {err:?}");
    err
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
    v.sort();
    v
}

fn png_size(path: &Path) -> (u32, u32) {
    let reader = png::Decoder::new(Cursor::new(fs::read(path).unwrap())).read_info().unwrap();
    (reader.info().width, reader.info().height)
}

fn read_npy(path: &Path) -> (Vec<u64>, String, Vec<f32>) {
    let npy = npyz::NpyFile::new(Cursor::new(fs::read(path).unwrap())).unwrap();
    let shape = npy.shape().to_vec();
    let dtype = npy.dtype().descr();
    (shape, dtype, npy.into_vec().unwrap())
}

#[test]
fn render_writes_png_of_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = spheretrace(&["render", "-o", "out.png", "--width", "64", "--height", "48", "--quiet"], dir.path());
    assert_success(&out);
    assert!(out.stderr.is_empty(), "--quiet prints nothing: {}", stderr(&out));
    assert_eq!(png_size(&dir.path().join("out.png")), (64, 48));
    assert_eq!(files_in(dir.path()), ["out.png"]);
}

#[test]
fn render_named_scene_with_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = spheretrace(
        &["render", "default", "-o", "img.png", "--width", "40", "--height", "30", "--spp", "2", "--threads", "1"],
        dir.path(),
    );
    assert_success(&out);
    // stderr is not a terminal here: no progress bar, just the summary.
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(err.contains("40x30") && err.contains("rays/s") && err.contains("steps per primary ray"), "{err}");
    assert_eq!(png_size(&dir.path().join("img.png")), (40, 30));
}

#[test]
fn aovs_as_npy_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = spheretrace(
        &[
            "render",
            "-o",
            "out.png",
            "--width",
            "64",
            "--height",
            "48",
            "--quiet",
            "--aov",
            "depth=depth.npy",
            "--aov",
            "normal=normal.npy",
            "--aov",
            "steps=steps.npy",
            "--aov",
            "position=position.npy",
            "--aov",
            "material=material.npy",
        ],
        dir.path(),
    );
    assert_success(&out);
    let (shape, dtype, depth) = read_npy(&dir.path().join("depth.npy"));
    assert_eq!((shape.as_slice(), dtype.as_str()), (&[48u64, 64][..], "'<f4'"));
    let (shape, dtype, normal) = read_npy(&dir.path().join("normal.npy"));
    assert_eq!((shape.as_slice(), dtype.as_str()), (&[48u64, 64, 3][..], "'<f4'"));
    let (shape, _, steps) = read_npy(&dir.path().join("steps.npy"));
    assert_eq!(shape, [48, 64]);
    let (shape, _, position) = read_npy(&dir.path().join("position.npy"));
    assert_eq!(shape, [48, 64, 3]);
    let (shape, _, material) = read_npy(&dir.path().join("material.npy"));
    assert_eq!(shape, [48, 64, 3]);

    // Miss semantics, per pixel: depth +inf ⇔ normal 0 and position +inf.
    for k in 0..64 * 48 {
        let n = &normal[3 * k..3 * k + 3];
        let p = &position[3 * k..3 * k + 3];
        assert!(steps[k] >= 0.0 && steps[k].fract() == 0.0, "steps[{k}] = {}", steps[k]);
        if depth[k] == f32::INFINITY {
            assert_eq!(n, [0.0; 3], "normal of a miss at {k}");
            assert!(p.iter().all(|v| *v == f32::INFINITY), "position of a miss at {k}: {p:?}");
            assert_eq!(&material[3 * k..3 * k + 3], [0.0; 3], "material of a miss at {k}");
        } else {
            assert!(depth[k].is_finite() && depth[k] >= 0.0, "depth[{k}] = {}", depth[k]);
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((len - 1.0).abs() < 1e-3, "unit normal at {k}: {n:?}");
            assert!(p.iter().all(|v| v.is_finite()), "position of a hit at {k}: {p:?}");
        }
    }
}

#[test]
fn aovs_as_exr_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let out = spheretrace(
        &[
            "render",
            "-o",
            "beauty.exr",
            "--width",
            "32",
            "--height",
            "16",
            "--quiet",
            "--aov",
            "depth=depth.exr",
            "--aov",
            "normal=normal.png",
            "--aov",
            "steps=steps.png",
            "--aov",
            "position=position.png",
            "--aov",
            "material=material.png",
            "--aov",
            "depth=depth.png",
        ],
        dir.path(),
    );
    assert_success(&out);
    for name in ["normal.png", "steps.png", "position.png", "material.png", "depth.png"] {
        assert_eq!(png_size(&dir.path().join(name)), (32, 16), "{name}");
    }
    use exr::prelude::*;
    let image = read().no_deep_data().largest_resolution_level().all_channels().first_valid_layer().all_attributes();
    let depth = image.from_file(dir.path().join("depth.exr")).unwrap();
    assert_eq!(depth.layer_data.size, Vec2(32, 16));
    let names: Vec<String> = depth.layer_data.channel_data.list.iter().map(|c| c.name.to_string()).collect();
    assert_eq!(names, ["Z"]);
    let beauty = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(dir.path().join("beauty.exr"))
        .unwrap();
    let names: Vec<String> = beauty.layer_data.channel_data.list.iter().map(|c| c.name.to_string()).collect();
    assert_eq!(names, ["B", "G", "R"]);
}

#[test]
fn bad_arguments_fail_cleanly_and_write_nothing() {
    let cases: &[(&str, &[&str])] = &[
        ("width 0", &["render", "-o", "out.png", "--width", "0"]),
        ("width 100000", &["render", "-o", "out.png", "--width", "100000"]),
        ("height 0", &["render", "-o", "out.png", "--height", "0"]),
        ("too many pixels", &["render", "-o", "out.png", "--width", "16384", "--height", "16384"]),
        ("width not a number", &["render", "-o", "out.png", "--width", "wide"]),
        ("negative width", &["render", "-o", "out.png", "--width", "-5"]),
        ("spp 0", &["render", "-o", "out.png", "--spp", "0"]),
        ("spp 17", &["render", "-o", "out.png", "--spp", "17"]),
        ("threads 0", &["render", "-o", "out.png", "--threads", "0"]),
        ("threads 5000", &["render", "-o", "out.png", "--threads", "5000"]),
        ("unknown aov", &["render", "-o", "out.png", "--aov", "albedo=a.npy"]),
        ("aov without =", &["render", "-o", "out.png", "--aov", "depth"]),
        ("aov without file", &["render", "-o", "out.png", "--aov", "depth="]),
        ("bad output extension", &["render", "-o", "out.jpg"]),
        ("no output extension", &["render", "-o", "out"]),
        ("bad aov extension", &["render", "-o", "out.png", "--aov", "depth=depth.tiff"]),
        ("nonexistent output dir", &["render", "-o", "no/such/dir/out.png"]),
        ("nonexistent aov dir", &["render", "-o", "out.png", "--aov", "depth=nodir/d.npy"]),
        ("output is a directory", &["render", "-o", "sub.png"]),
        ("same file twice", &["render", "-o", "out.png", "--aov", "normal=./out.png"]),
        ("missing -o", &["render", "--width", "10"]),
        ("unknown option", &["render", "-o", "out.png", "--frobnicate"]),
        ("unknown scene", &["render", "no-such-scene", "-o", "out.png"]),
        ("missing scene file", &["render", "scene.rhai", "-o", "out.png"]),
        ("unknown subcommand", &["paint"]),
        ("bench repeat 0", &["bench", "--repeat", "0"]),
        ("bench width 0", &["bench", "--width", "0"]),
        ("bench unknown scene", &["bench", "--scene", "nope"]),
    ];
    for (what, args) in cases {
        let dir = tempfile::tempdir().unwrap();
        fs::create_dir(dir.path().join("sub.png")).unwrap();
        let out = spheretrace(args, dir.path());
        let err = assert_clean_failure(&out, what);
        assert!(err.contains("error"), "{what}: {err}");
        assert_eq!(files_in(dir.path()), ["sub.png"], "{what}: no file may be written");
    }
}

#[test]
fn error_messages_say_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let check = |args: &[&str], needles: &[&str]| {
        let err = assert_clean_failure(&spheretrace(args, dir.path()), &args.join(" "));
        for n in needles {
            assert!(err.contains(n), "{args:?}: {err:?} should mention {n:?}");
        }
    };
    check(&["render", "-o", "o.png", "--width", "0"], &["--width", "1..=16384"]);
    check(&["render", "-o", "o.png", "--aov", "albedo=a.npy"], &["albedo", "depth, normal, steps, position, material"]);
    check(&["render", "-o", "o.png", "--aov", "depth"], &["NAME=FILE"]);
    check(&["render", "-o", "o.bmp"], &["o.bmp", "'.bmp'", ".png"]);
    check(&["render", "-o", "missing/o.png"], &["missing", "does not exist"]);
    check(&["render", "scene.rhai", "-o", "o.png"], &["scene.rhai", "no such file"]);
    check(&["render", "nope", "-o", "o.png"], &["unknown scene 'nope'", "default"]);
}

#[test]
fn failed_run_leaves_existing_file_intact() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("out.png");
    fs::write(&target, b"precious").unwrap();
    fs::write(dir.path().join("depth.npy"), b"also precious").unwrap();
    for args in [
        &["render", "-o", "out.png", "--width", "0"][..],
        &["render", "-o", "out.png", "--aov", "depth=depth.npy", "--aov", "normal=nodir/n.npy"],
        &["render", "-o", "out.png", "--aov", "depth=depth.npy", "--aov", "steps=steps.jpeg"],
    ] {
        let out = spheretrace(args, dir.path());
        assert_clean_failure(&out, &args.join(" "));
        assert_eq!(fs::read(&target).unwrap(), b"precious", "{args:?}");
        assert_eq!(fs::read(dir.path().join("depth.npy")).unwrap(), b"also precious", "{args:?}");
        assert_eq!(files_in(dir.path()), ["depth.npy", "out.png"], "{args:?}");
    }
    // A successful run replaces the file, leaving no temporary file.
    assert_success(&spheretrace(&["render", "-o", "out.png", "--width", "8", "--height", "8", "-q"], dir.path()));
    assert_eq!(png_size(&target), (8, 8));
    assert_eq!(files_in(dir.path()), ["depth.npy", "out.png"]);
}

#[test]
fn scenes_lists_default() {
    let dir = tempfile::tempdir().unwrap();
    let out = spheretrace(&["scenes"], dir.path());
    assert_success(&out);
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.lines().any(|l| l == "default"), "{stdout}");
}

#[test]
fn bench_prints_median_and_rates() {
    let dir = tempfile::tempdir().unwrap();
    let out = spheretrace(&["bench", "--width", "32", "--height", "24", "--repeat", "2", "--threads", "1"], dir.path());
    assert_success(&out);
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.contains("run 2/2"), "{stdout}");
    let header = stdout.lines().find(|l| l.starts_with("engine")).expect("a table header");
    for needle in ["median", "rays/s", "steps per ray", "evaluations/s"] {
        assert!(header.contains(needle), "{header:?} should contain {needle:?}");
    }
    // Every engine × march mode side by side, then every point evaluator.
    let row = |engine: &str, march: &str| {
        stdout.lines().any(|l| {
            let mut w = l.split_whitespace();
            (w.next(), w.next()) == (Some(engine), Some(march))
        })
    };
    for (engine, march) in
        [("reference", "hart"), ("program", "hart"), ("reference", "relaxed"), ("program", "relaxed")]
    {
        assert!(row(engine, march), "no row {engine} {march} in\n{stdout}");
    }
    assert!(!row("reference-np", "hart"), "pruning is on unless asked\n{stdout}");
    for row in ["reference", "program scalar", "program batch portable"] {
        assert!(stdout.lines().any(|l| l.trim_start().starts_with(row)), "no evaluator {row:?} in\n{stdout}");
    }
    assert!(files_in(dir.path()).is_empty(), "bench writes no file");
}

#[test]
fn render_without_pruning_gives_the_same_hits() {
    let dir = tempfile::tempdir().unwrap();
    for (file, extra) in [("a.npy", None), ("b.npy", Some("--no-pruning"))] {
        let aov = format!("depth={file}");
        let mut args = vec!["render", "many", "--width", "24", "--height", "16", "-o", "x.png", "--aov", &aov];
        args.extend(extra);
        assert_success(&spheretrace(&args, dir.path()));
    }
    let depth = |f: &str| std::fs::read(dir.path().join(f)).unwrap();
    // The same header; hit masks equal (depth +inf for a miss).
    let (a, b) = (depth("a.npy"), depth("b.npy"));
    assert_eq!(a.len(), b.len());
    let floats = |v: &[u8]| {
        v[v.len() - 24 * 16 * 4..].chunks(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect::<Vec<_>>()
    };
    let (fa, fb) = (floats(&a), floats(&b));
    assert!(fa.iter().zip(&fb).all(|(x, y)| x.is_finite() == y.is_finite()));
    assert!(fa.iter().any(|x| x.is_finite()));
}

#[test]
fn bench_compares_pruning_on_and_off() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["bench", "--scene", "many", "--width", "24", "--height", "16", "--repeat", "1", "--threads", "1"];
    let out = spheretrace(
        &[&args[..], &["--engine", "reference", "--march", "hart", "--pruning", "on,off", "--no-eval"]].concat(),
        dir.path(),
    );
    assert_success(&out);
    let stdout = String::from_utf8(out.stdout).unwrap();
    for engine in ["reference", "reference-np"] {
        assert!(stdout.lines().any(|l| l.split_whitespace().next() == Some(engine)), "no row {engine} in\n{stdout}");
    }
    let bad = spheretrace(&[&args[..], &["--pruning", "maybe"]].concat(), dir.path());
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--pruning"), "the error names the option");
}

#[test]
fn help_documents_spp_and_aovs() {
    let dir = tempfile::tempdir().unwrap();
    let out = spheretrace(&["render", "--help"], dir.path());
    assert_success(&out);
    let help = String::from_utf8(out.stdout).unwrap();
    for needle in ["N x N stratified samples", "depth, normal, steps, position", ".npy", ".exr", "--adaptive"] {
        assert!(help.contains(needle), "help should mention {needle:?}");
    }
    assert_success(&spheretrace(&["--version"], dir.path()));
}

#[test]
fn output_does_not_depend_on_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    for t in ["1", "2"] {
        let args = [
            "render",
            "-o",
            &format!("t{t}.png"),
            "--aov",
            &format!("depth=d{t}.npy"),
            "--width",
            "48",
            "--height",
            "32",
            "--threads",
            t,
            "-q",
        ];
        assert_success(&spheretrace(&args, dir.path()));
    }
    let read = |n: &str| fs::read(dir.path().join(n)).unwrap();
    assert_eq!(read("t1.png"), read("t2.png"));
    assert_eq!(read("d1.npy"), read("d2.npy"));
}

/// The default scene (objects on a ground plane under a sky) seen through
/// the CLI: the centre pixel hits a surface, the top row is sky, and the
/// image is not black.
#[test]
fn default_scene_has_surfaces_and_sky() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["render", "-o", "out.png", "--aov", "depth=depth.npy", "--width", "64", "--height", "48", "-q"];
    assert_success(&spheretrace(&args, dir.path()));
    let (_, _, depth) = read_npy(&dir.path().join("depth.npy"));
    let centre = depth[24 * 64 + 32];
    assert!(centre.is_finite() && centre > 0.0, "centre depth {centre}");
    assert!(depth[..64].iter().all(|t| *t == f32::INFINITY), "top row is sky: {:?}", &depth[..64]);

    let mut reader = png::Decoder::new(Cursor::new(fs::read(dir.path().join("out.png")).unwrap())).read_info().unwrap();
    let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
    reader.next_frame(&mut rgb).unwrap();
    let mean = rgb.iter().map(|&v| v as f64).sum::<f64>() / rgb.len() as f64;
    assert!(mean > 20.0, "mean sRGB value {mean}: the image should not be black");
}

/// Killing the process mid-render (as Ctrl-C would) leaves no file at all:
/// files are written only after the render, each atomically.
#[test]
fn killed_render_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("out.png"), b"precious").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_spheretrace"))
        .args([
            "render",
            "-o",
            "out.png",
            "--aov",
            "depth=depth.npy",
            "--width",
            "1280",
            "--height",
            "720",
            "--spp",
            "4",
        ])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    if child.try_wait().unwrap().is_some() {
        eprintln!("the render finished before it could be killed; nothing to check");
        return;
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(fs::read(dir.path().join("out.png")).unwrap(), b"precious");
    assert_eq!(files_in(dir.path()), ["out.png"]);
}

/// A float32 .npy array of `shape` filled with zeros.
fn write_zeros_npy(path: &Path, shape: &[usize]) {
    let n: usize = shape.iter().product();
    let dims: Vec<String> = shape.iter().map(|d| format!("{d},")).collect();
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({}), }}", dims.join(" "));
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend((header.len() as u16).to_le_bytes());
    bytes.extend(header.as_bytes());
    bytes.extend(std::iter::repeat_n(0u8, 4 * n));
    fs::write(path, bytes).unwrap();
}

#[test]
fn exit_codes_are_the_same_for_every_subcommand() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::write(d.join("s.rhai"), "sphere(1)").unwrap();
    fs::write(d.join("broken.rhai"), "sphere(1").unwrap();
    fs::write(d.join("t.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n").unwrap();
    fs::write(d.join("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 x 0\nf 1 2 3\n").unwrap();
    write_zeros_npy(&d.join("pts.npy"), &[4, 3]);
    write_zeros_npy(&d.join("flat.npy"), &[4, 2]);
    let small = ["--width", "8", "--height", "8"];
    // (subcommand, a successful run, a user error found while running or loading)
    let cases: Vec<(&str, Vec<&str>, Vec<&str>)> = vec![
        (
            "render",
            [&["render", "s.rhai", "-o", "o.png", "-q"][..], &small].concat(),
            vec!["render", "broken.rhai", "-o", "o.png"],
        ),
        ("scenes", vec!["scenes"], vec![]),
        (
            "eval",
            vec!["eval", "s.rhai", "--points", "pts.npy", "-o", "e.npy"],
            vec!["eval", "s.rhai", "--points", "flat.npy", "-o", "e.npy"],
        ),
        ("check", vec!["check", "s.rhai"], vec!["check", "broken.rhai"]),
        (
            "bake",
            vec!["bake", "s.rhai", "-o", "b.npy", "--resolution", "8", "-q"],
            vec!["bake", "broken.rhai", "-o", "b.npy", "--resolution", "8"],
        ),
        (
            "import",
            vec!["import", "t.obj", "-o", "i.npy", "--resolution", "8", "-q"],
            vec!["import", "bad.obj", "-o", "i.npy", "--resolution", "8"],
        ),
        (
            "diagram",
            vec!["diagram", "s.rhai", "-o", "d.svg", "--plane", "z=0"],
            vec!["diagram", "broken.rhai", "-o", "d.svg", "--plane", "z=0"],
        ),
        (
            "slice",
            vec!["slice", "s.rhai", "-o", "l.svg", "--plane", "z=0"],
            vec!["slice", "broken.rhai", "-o", "l.svg", "--plane", "z=0"],
        ),
        (
            "bench",
            [
                &["bench", "--scene", "s.rhai", "--repeat", "1", "--no-eval", "--engine", "program", "--march", "hart"]
                    [..],
                &small,
            ]
            .concat(),
            vec!["bench", "--scene", "broken.rhai", "--repeat", "1"],
        ),
    ];
    for (sub, ok, user) in &cases {
        let out = spheretrace(ok, d);
        assert_eq!(out.status.code(), Some(0), "{sub}: {}", stderr(&out));
        // A usage error names the subcommand's help.
        let out = spheretrace(&[sub, "--no-such-option"], d);
        let err = assert_clean_failure(&out, sub);
        assert_eq!(out.status.code(), Some(2), "{sub}: {err}");
        assert!(err.contains(&format!("(see 'spheretrace {sub} --help')")), "{sub}: {err}");
        if !user.is_empty() {
            let out = spheretrace(user, d);
            assert_eq!(out.status.code(), Some(2), "{sub}: {}", stderr(&out));
        }
    }
    let out = spheretrace(&["--no-such-option"], d);
    assert!(assert_clean_failure(&out, "top level").contains("(see 'spheretrace --help')"));
}

#[test]
fn import_padding_takes_negative_numbers_to_reject_them_by_range() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("t.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
        .unwrap();
    let out = spheretrace(&["import", "t.obj", "-o", "i.npy", "--resolution", "8", "--padding", "-0.1"], dir.path());
    let err = assert_clean_failure(&out, "--padding -0.1");
    assert!(err.contains("invalid --padding -0.1: must be in 0..=10"), "{err}");
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn render_help_documents_the_steps_colour_bar() {
    let dir = tempfile::tempdir().unwrap();
    let out = spheretrace(&["render", "--help"], dir.path());
    assert_success(&out);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("with a colour bar of the step counts in a strip below the image"), "{help}");
}

/// Every command that `examples/README.md` shows runs as written (small,
/// and with its output file moved to a temporary directory).
#[test]
fn the_commands_in_the_examples_readme_run() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = fs::read_to_string(root.join("examples/README.md")).unwrap();
    let out_dir = tempfile::tempdir().unwrap();
    let mut n = 0;
    for line in readme.lines().filter_map(|l| l.strip_prefix("    spheretrace ")) {
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some(o) = words.iter().position(|w| *w == "-o") else {
            panic!("`spheretrace {line}` has no -o FILE");
        };
        let mut args: Vec<String> = words.iter().map(|w| w.to_string()).collect();
        args[o + 1] = out_dir.path().join(words[o + 1]).to_string_lossy().into_owned();
        match words[0] {
            "render" => args.extend(["--width", "24", "--height", "16", "-q"].map(String::from)),
            "diagram" | "slice" => args.extend(["--size", "96x64"].map(String::from)),
            _ => {}
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = spheretrace(&args, &root);
        assert!(out.status.success(), "`spheretrace {line}`: {}", stderr(&out));
        n += 1;
    }
    assert!(n >= 17, "{n} commands");
}
