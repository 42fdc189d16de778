//! Resource bombs (issue 20): a few bytes of script or a small file must
//! not take the machine's memory or time. Every case is generated here and
//! ends within seconds with a clear, located message.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use spheretrace_scene::{load_str, ErrorKind, Limits, LoadOptions, SceneError};

/// Loads `src`, expecting an error of `kind` whose message contains `text`,
/// within 10 s.
#[track_caller]
fn refused(src: &str, opts: &LoadOptions, kind: ErrorKind, text: &str) -> SceneError {
    let t = Instant::now();
    let e = match load_str(src, "bomb.rhai", opts) {
        Ok(_) => panic!("expected an error from:\n{src}"),
        Err(e) => e,
    };
    let took = t.elapsed().as_secs_f64();
    assert!(took < 10.0, "took {took:.2} s: {e}");
    assert_eq!(e.kind(), kind, "{e}");
    assert!(e.message().contains(text), "message {:?} lacks {text:?}", e.message());
    e
}

/// Item 4: nested `polar` and repetitions multiply the copies one
/// evaluation visits (7.5 s for 9 points; 50 nested `repeat`s hung). The
/// builder refuses the call that crosses the limit, naming the nodes.
#[test]
fn nested_repetitions_are_refused_at_the_call_that_multiplies_them() {
    let opts = LoadOptions::default();
    let e = refused(
        "sphere(1).translate(0.1,0,0).polar(4096).rotate_x(90).polar(4096)",
        &opts,
        ErrorKind::Limit,
        "may visit 16777216 copies (polar(4096) of polar(4096)), more than the limit of 1048576",
    );
    assert_eq!((e.line(), e.column()), (Some(1), Some(55)), "{e}");
    assert!(e.to_string().contains("nested repetitions multiply"), "{e}");

    let fifty = "let s = sphere(0.2);\nfor i in 0..50 { s = s.repeat([1, 1, 1]); }\ns";
    let e = refused(fifty, &opts, ErrorKind::Limit, "repeat([1, 1, 1]) of repeat([1, 1, 1])");
    assert_eq!(e.line(), Some(2), "{e}");

    let eight = "let s = sphere(0.2);\nfor i in 0..8 { s = s.repeat_limited([1, 1, 1], [3, 3, 3]); }\ns";
    refused(eight, &opts, ErrorKind::Limit, "repeat_limited([1, 1, 1], [3, 3, 3]) of repeat_limited");

    // One level of each, and a few nested, are fine.
    for ok in [
        "sphere(0.2).translate(1, 0, 0).polar(4096)",
        "sphere(0.2).repeat([1, 1, 1])",
        "sphere(0.1).repeat_limited([1, 1, 1], [3, 3, 3]).repeat([10, 10, 10])",
        "sphere(0.1).translate(1, 0, 0).polar(12).translate(3, 0, 0).polar(8)",
    ] {
        let t = Instant::now();
        let scene = load_str(ok, "ok.rhai", &opts).unwrap_or_else(|e| panic!("{ok}: {e}"));
        let _ = scene.shape.distance(glam::Vec3::new(0.3, 0.1, 0.2));
        assert!(t.elapsed().as_secs_f64() < 2.0, "{ok}");
    }
}

/// Item 7: strings of a megabyte each, many of them, once reached gigabytes
/// within the time limit; the variables' data now has a total.
#[test]
fn many_large_strings_hit_the_total_data_limit() {
    let src = "let s = \"x\";\nfor i in 0..20 { s += s; }\nlet a = [];\nfor i in 0..8000 { a.push(s + i); }\nsphere(1)";
    let opts = LoadOptions { limits: Limits { max_string_len: 0, ..Limits::default() }, ..LoadOptions::default() };
    refused(src, &opts, ErrorKind::Limit, "more than the limit of 67108864 bytes in all");
    let vars: String = (0..200).map(|i| format!("let v{i} = s + \"{i}\";\n")).collect();
    let src =
        format!("let s = \"x\";\nfor i in 0..19 {{ s += s; }}\n{vars}for i in 0..1000 {{ v1.len(); }}\nsphere(1)");
    refused(&src, &LoadOptions::default(), ErrorKind::Limit, "more than the limit of 67108864 bytes in all");
}

/// Item 7: `loop { print(s) }` wrote gigabytes to stderr; printed text is
/// bounded over the run, and stripped of terminal control characters.
#[test]
fn print_floods_are_cut_and_control_characters_stripped() {
    let lines = Arc::new(Mutex::new(Vec::<String>::new()));
    let sink = lines.clone();
    let opts = LoadOptions {
        print: Some(Arc::new(move |l: &str| sink.lock().unwrap().push(l.to_string()))),
        limits: Limits { max_operations: 200_000, ..Limits::default() },
        ..LoadOptions::default()
    };
    // `debug` too, once: its text is a quoted string.
    let src =
        "debug(\"\\x1b[1m\");\nlet s = \"\\x1b[2J\\x1b]0;owned\\x07\";\nfor i in 0..15 { s += s; }\nloop { print(s); }";
    refused(src, &opts, ErrorKind::Limit, "operations");
    let lines = lines.lock().unwrap();
    let bytes: usize = lines.iter().map(|l| l.len() + 1).sum();
    assert!(bytes <= (1 << 20) + 200, "{bytes} bytes printed");
    assert!(lines.last().unwrap().contains("stops here"), "{:?}", lines.last());
    assert!(lines.iter().all(|l| !l.chars().any(|c| c == '\x1b' || c == '\x07')), "control characters printed");
    assert!(lines[1].contains("\u{FFFD}[2J"), "{}", &lines[1][..40]);
}

/// Item 7: source lines echoed in errors lose their control characters and
/// are cut to a window around the column.
#[test]
fn echoed_source_lines_are_stripped_and_cut() {
    let long = format!("let x = 1; {} sphere(1).polar(0) // \x1b[31mred\u{202E}", "1; ".repeat(400));
    let e = refused(&long, &LoadOptions::default(), ErrorKind::Value, "`count` must be in 1..=4096");
    let text = e.to_string();
    assert!(!text.contains('\x1b') && !text.contains('\u{202E}'), "{text:?}");
    for line in text.lines() {
        assert!(line.chars().count() <= 130, "echoed line of {} characters", line.chars().count());
    }
    // The caret still points at the call.
    let src = text.lines().find(|l| l.contains("polar(0)")).unwrap();
    let caret = text.lines().find(|l| l.contains('^')).unwrap();
    assert_eq!(
        src.find("polar").map(|i| src[..i].chars().count()),
        caret.find('^').map(|i| caret[..i].chars().count())
    );
}

/// Item 12: `scale()` below about 1e-4 or above about 7e12 deleted the
/// shape silently; now tiny and huge uniform scales keep it, and a
/// transform that is refused says why.
#[test]
fn extreme_scales_keep_the_shape_or_say_why_not() {
    let opts = LoadOptions::default();
    for s in ["1e-5", "1e-9", "1e13"] {
        let scene = load_str(&format!("sphere(1).scale({s})"), "s.rhai", &opts).unwrap();
        assert!(scene.shape.distance(glam::Vec3::ZERO) < 0.0, "scale({s}) lost the shape");
    }
    let e = refused("sphere(1).scale([1, 1e-9, 1])", &opts, ErrorKind::Value, "nearly singular");
    assert_eq!(e.column(), Some(11), "{e}");
    refused("sphere(1).scale(1e30).scale(1e30)", &opts, ErrorKind::Value, "outside the range of 32-bit floats");
}

// --- files: one budget, read once, the mesh cache ---------------------------

use std::path::Path;

use glam::Vec3;
use spheretrace_field::{bake, no_progress, save_grid, BakeOptions};
use spheretrace_scene::{load_file_detailed, GridLimits, Loaded};

fn load_in(dir: &Path, script: &str, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    let path = dir.join("scene.rhai");
    std::fs::write(&path, script).unwrap();
    load_file_detailed(&path, opts)
}

/// The cube mesh [-1, 1]³, 12 triangles, as OBJ text.
fn cube_obj() -> String {
    let mut s = String::new();
    for i in 0..8 {
        let c = |b: usize| if i >> b & 1 == 1 { 1 } else { -1 };
        s.push_str(&format!("v {} {} {}\n", c(0), c(1), c(2)));
    }
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    for q in quads {
        s.push_str(&format!("f {} {} {}\nf {} {} {}\n", q[0] + 1, q[1] + 1, q[2] + 1, q[0] + 1, q[2] + 1, q[3] + 1));
    }
    s
}

/// Item 6: the same grid at 20 bounds took 20 times its memory (1.3 GB).
/// Every grid a scene makes counts against one budget, reported with its
/// numbers, and the file is read once.
#[test]
fn grids_share_one_budget_and_a_file_is_read_once() {
    let dir = tempfile::tempdir().unwrap();
    let grid = bake(&spheretrace_core::sphere(1.0), &BakeOptions::new(16), &no_progress).unwrap();
    let n = grid.samples().len();
    save_grid(&dir.path().join("g.npy"), &grid, None).unwrap();
    let script = |k: usize| {
        let calls: Vec<String> =
            (0..k).map(|i| format!("grid(\"g.npy\", [-1, -1, -1], [1, 1, {}])", 1.0 + i as f32 * 0.1)).collect();
        format!("union([{}])", calls.join(", "))
    };
    let opts = LoadOptions { grid_limits: GridLimits { max_samples: 5 * n }, ..LoadOptions::default() };
    // Five fit (the file is read by the first call; the others take its
    // samples); twenty do not.
    load_in(dir.path(), &script(5), &opts).unwrap();
    let t = Instant::now();
    let e = load_in(dir.path(), &script(20), &opts).unwrap_err();
    assert!(t.elapsed().as_secs_f64() < 10.0);
    assert_eq!(e.kind(), ErrorKind::Limit, "{e}");
    let budget = format!("already hold {} of the budget of {} samples", 5 * n, 5 * n);
    assert!(e.message().contains(&budget) && e.message().contains(&format!("needs {n} samples")), "{e}");
    assert!(e.to_string().contains("--max-grid-samples"), "{e}");

    // The samples reused at other bounds give the grid at those bounds: the
    // baked unit sphere (bounds ±1.2), stretched to ±2.4, holds the value
    // of the unit sphere at half the point: |0.75| - 1.
    let two = "grid(\"g.npy\", [-1, -1, -1], [1, 1, 1]);\ngrid(\"g.npy\", [-2.4, -2.4, -2.4], [2.4, 2.4, 2.4])";
    let l = load_in(dir.path(), two, &opts).unwrap();
    let d = l.scene.shape.distance(Vec3::new(1.5, 0.0, 0.0));
    assert!((d + 0.25).abs() < 0.02, "{d}");
}

/// Item 6: `mesh()` at 80 resolutions in a loop never finished; reading
/// and baking files has one time budget, and a bake past it stops.
#[test]
fn mesh_bakes_share_one_time_budget() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("cube.obj"), cube_obj()).unwrap();
    let opts = LoadOptions {
        limits: Limits { asset_time_limit: std::time::Duration::from_millis(500), ..Limits::default() },
        ..LoadOptions::default()
    };
    let t = Instant::now();
    let e =
        load_in(dir.path(), "let s = [];\nfor r in 2..200 { s.push(mesh(\"cube.obj\", r)); }\ns", &opts).unwrap_err();
    assert!(t.elapsed().as_secs_f64() < 10.0, "took {:?}", t.elapsed());
    assert_eq!(e.kind(), ErrorKind::Limit, "{e}");
    assert!(e.message().contains("more than the limit of 0.5 s for everything one scene loads"), "{e}");
    assert_eq!(e.line(), Some(2), "{e}");
}

/// Issue 19: `mesh()` re-baked the mesh on every load. A baked mesh is kept
/// in the cache folder, read back on the next load (the entry is not
/// rewritten), and a corrupt entry is ignored and replaced.
#[test]
fn baked_meshes_are_cached_on_disk_and_corrupt_entries_rebuilt() {
    use std::os::unix::fs::MetadataExt;
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("cube.obj"), cube_obj()).unwrap();
    let opts = LoadOptions { mesh_cache: Some(cache.path().join("sub")), ..LoadOptions::default() };
    let script = "mesh(\"cube.obj\", 24)";
    let entries = || -> Vec<std::path::PathBuf> {
        std::fs::read_dir(cache.path().join("sub")).unwrap().map(|e| e.unwrap().path()).collect()
    };
    let probe = [Vec3::ZERO, Vec3::new(1.5, 0.2, 0.1), Vec3::new(0.3, 0.9, -0.4)];
    let values = |l: &Loaded| probe.map(|p| l.scene.shape.distance(p));

    let first = load_in(dir.path(), script, &opts).unwrap();
    let files = entries();
    assert_eq!(files.len(), 1, "{files:?}");
    let inode = std::fs::metadata(&files[0]).unwrap().ino();

    let second = load_in(dir.path(), script, &opts).unwrap();
    assert_eq!(values(&first), values(&second));
    assert_eq!(std::fs::metadata(&files[0]).unwrap().ino(), inode, "a hit must not rewrite the entry");

    // Another resolution is another entry; an edited mesh another key.
    load_in(dir.path(), "mesh(\"cube.obj\", 20)", &opts).unwrap();
    assert_eq!(entries().len(), 2);

    // Flip one sample's bits: the digest no longer matches, the entry is
    // ignored, the mesh rebaked and the entry replaced.
    let mut bytes = std::fs::read(&files[0]).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&files[0], &bytes).unwrap();
    let third = load_in(dir.path(), script, &opts).unwrap();
    assert_eq!(values(&first), values(&third));
    assert_ne!(std::fs::metadata(&files[0]).unwrap().ino(), inode, "the corrupt entry is replaced");
    // A truncated entry too.
    std::fs::write(&files[0], &bytes[..100]).unwrap();
    assert_eq!(values(&first), values(&load_in(dir.path(), script, &opts).unwrap()));
    assert!(std::fs::metadata(&files[0]).unwrap().len() > 100);
    // No temporaries are left behind.
    assert!(entries().iter().all(|p| p.extension().is_some_and(|e| e == "grid")), "{:?}", entries());
}
