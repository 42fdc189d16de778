//! `spheretrace mesh`: formats, bad input, empty meshes, determinism, and
//! the round trip through `spheretrace import`.

use std::io::Cursor;
use std::path::Path;
use std::process::Output;

mod common;

use common::{s, spheretrace, write};

fn ok(r: &Output) -> String {
    let err = String::from_utf8_lossy(&r.stderr).into_owned();
    assert!(r.status.success(), "{err}");
    err
}

/// A closed scene with sharp edges, a hole and colours.
const PIECE: &str = "camera(#{ eye: [2.2, 1.8, 2.8], target: [0, 0, 0], fov: 40 });\n\
    (box(0.8, 0.5, 0.6).color(0.8, 0.3, 0.2) - sphere(0.7).color(0.2, 0.4, 0.9)) | torus(0.6, 0.12).translate(0, 0.55, 0)";

#[test]
fn mesh_writes_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "piece.rhai", PIECE);
    for ext in ["stl", "obj", "ply", "glb", "STL"] {
        let out = dir.path().join(format!("piece.{ext}"));
        let err = ok(&spheretrace(&["mesh", s(&scene), "-o", s(&out), "--resolution", "32"]));
        assert!(err.contains("watertight") && err.contains("triangles"), "{err}");
        let bytes = std::fs::read(&out).unwrap();
        match ext {
            "stl" | "STL" => {
                let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
                assert!(n > 100 && bytes.len() == 84 + 50 * n, "{n} triangles, {} bytes", bytes.len());
            }
            "obj" => {
                let text = String::from_utf8(bytes).unwrap();
                assert!(text.lines().any(|l| l.starts_with("vn ")) && text.lines().any(|l| l.starts_with("f ")));
                // Colours from the materials, after the position.
                assert!(text.lines().find(|l| l.starts_with("v ")).unwrap().split(' ').count() == 7);
            }
            "ply" => {
                let text = String::from_utf8_lossy(&bytes);
                assert!(
                    text.starts_with("ply\nformat binary_little_endian 1.0\n") && text.contains("property uchar red")
                );
            }
            _ => {
                assert_eq!(&bytes[..4], b"glTF");
                let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
                let doc: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
                let attrs = &doc["meshes"][0]["primitives"][0]["attributes"];
                assert!(attrs["POSITION"].is_number() && attrs["NORMAL"].is_number() && attrs["COLOR_0"].is_number());
                assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize, bytes.len());
            }
        }
    }
    // What import reads back: the meshes load without dropped triangles.
    for ext in ["stl", "obj", "ply"] {
        let (mesh, report) = spheretrace_field::load_mesh(&dir.path().join(format!("piece.{ext}"))).unwrap();
        assert!(report.is_clean() && !mesh.triangles.is_empty(), "{ext}: {report}");
    }
}

#[test]
fn mesh_rejects_bad_input_without_writing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "ball.rhai", "sphere(1)");
    let ground = write(dir.path(), "ground.rhai", "sphere(1) | plane([0, 1, 0], -1)");
    let out = dir.path().join("out.stl");
    let cases: &[(&[&str], &str)] = &[
        (&["--resolution", "0"], "--resolution 0"),
        (&["--resolution", "5000"], "--resolution 5000"),
        (&["--cell-size", "0"], "--cell-size"),
        (&["--cell-size", "0.0001"], "--cell-size"),
        (&["--bounds", "1,1,1:0,2,2"], "--bounds '1,1,1:0,2,2'"),
        (&["--bounds", "1,1,1:1,2,2"], "--bounds"),
        (&["--bounds", "0,0:1,1"], "--bounds"),
        (&["--threads", "0"], "--threads"),
        (&["--mode", "blocky"], "blocky"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["mesh", s(&scene), "-o", s(&out)];
        args.extend_from_slice(extra);
        let r = spheretrace(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(needle) && err.lines().count() == 1, "{extra:?}: {err}");
    }
    let r = spheretrace(&["mesh", s(&scene), "-o", s(&dir.path().join("out.xyz"))]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.code() == Some(2) && err.contains("unknown mesh format") && err.contains(".glb"), "{err}");
    let r = spheretrace(&["mesh", s(&scene), "-o", s(&dir.path().join("no/such/dir/out.stl"))]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.code() == Some(2) && err.contains("does not exist"), "{err}");
    let r = spheretrace(&["mesh", s(&ground), "-o", s(&out)]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.code() == Some(2) && err.contains("unbounded") && err.contains("--bounds"), "{err}");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 2, "only the scenes remain: {left:?}");
    // With bounds, the ground is cut to a slab and closed.
    let err = ok(&spheretrace(&["mesh", s(&ground), "-o", s(&out), "--bounds=-2,-2,-2:2,2,2", "--resolution", "24"]));
    assert!(err.contains("watertight, closed at the bounds"), "{err}");
}

#[test]
fn mesh_of_nothing_is_an_empty_file_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "ball.rhai", "sphere(1)");
    for ext in ["stl", "obj", "ply", "glb"] {
        let out = dir.path().join(format!("empty.{ext}"));
        let err = ok(&spheretrace(&["mesh", s(&scene), "-o", s(&out), "--bounds", "5,5,5:6,6,6", "-q"]));
        assert!(err.contains("no surface inside the bounds") && err.contains("empty mesh"), "{err}");
        assert!(out.is_file());
    }
    let stl = std::fs::read(dir.path().join("empty.stl")).unwrap();
    assert_eq!(stl.len(), 84);
}

#[test]
fn mesh_bytes_do_not_depend_on_threads() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "piece.rhai", PIECE);
    let mut files = Vec::new();
    for threads in ["1", "2", "3"] {
        let out = dir.path().join(format!("t{threads}.ply"));
        ok(&spheretrace(&["mesh", s(&scene), "-o", s(&out), "--resolution", "40", "--threads", threads, "-q"]));
        files.push(std::fs::read(&out).unwrap());
    }
    assert!(files[0] == files[1] && files[1] == files[2]);
}

/// Which pixels of a depth AOV hit something.
fn hit_mask(path: &Path) -> Vec<bool> {
    let npy = npyz::NpyFile::new(Cursor::new(std::fs::read(path).unwrap())).unwrap();
    npy.into_vec::<f32>().unwrap().into_iter().map(f32::is_finite).collect()
}

#[test]
fn mesh_round_trip_through_import_renders_like_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "piece.rhai", PIECE);
    let mesh = dir.path().join("piece.stl");
    let grid = dir.path().join("piece.npy");
    ok(&spheretrace(&["mesh", s(&scene), "-o", s(&mesh), "--resolution", "96", "-q"]));
    ok(&spheretrace(&["import", s(&mesh), "-o", s(&grid), "--resolution", "96", "-q"]));
    let camera = PIECE.lines().next().unwrap();
    let back = write(dir.path(), "back.rhai", &format!("{camera}\ngrid(\"piece.npy\")"));
    let mut masks = Vec::new();
    for (name, file) in [("a", &scene), ("b", &back)] {
        let depth = dir.path().join(format!("{name}.npy"));
        let png = dir.path().join(format!("{name}.png"));
        let aov = format!("depth={}", s(&depth));
        ok(&spheretrace(&["render", s(file), "-o", s(&png), "--width", "256", "--height", "256", "--aov", &aov, "-q"]));
        masks.push(hit_mask(&depth));
    }
    let agree = masks[0].iter().zip(&masks[1]).filter(|(a, b)| a == b).count();
    let hits = masks[0].iter().filter(|&&h| h).count();
    let share = agree as f64 / masks[0].len() as f64;
    eprintln!("hit masks agree on {:.3}% of 256x256 pixels ({hits} hits)", 100.0 * share);
    assert!(hits > 5000, "the scene covers the frame: {hits} hits");
    assert!(share >= 0.99, "hit masks agree on only {:.3}%", 100.0 * share);
}

/// The files of `dir`, sorted.
fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// Starts `spheretrace mesh` on a big resolution in `dir`, waits until
/// `ready(dir)` or 60 s, sends SIGINT and returns the exit code.
fn interrupt_mesh(dir: &Path, scene: &Path, resolution: &str, ready: impl Fn(&Path) -> bool) -> Option<i32> {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let mut child = Command::new(env!("CARGO_BIN_EXE_spheretrace"))
        .args(["mesh", s(scene), "-o", "out.stl", "--resolution", resolution, "--quiet"])
        .current_dir(dir)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(60) && !ready(dir) {
        assert!(child.try_wait().unwrap().is_none(), "the mesh finished before it could be interrupted");
        std::thread::sleep(Duration::from_micros(200));
    }
    assert!(ready(dir), "not ready within 60 s");
    let sent = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(sent.success());
    child.wait().unwrap().code()
}

#[test]
fn ctrl_c_while_meshing_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "piece.rhai", PIECE);
    let started = std::time::Instant::now();
    let code = interrupt_mesh(dir.path(), &scene, "2048", |_| started.elapsed().as_millis() > 700);
    assert_eq!(code, Some(130));
    assert_eq!(names_in(dir.path()), ["piece.rhai"]);
}

#[test]
fn ctrl_c_while_writing_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "piece.rhai", PIECE);
    // A temporary holding data: the mesh is being written.
    let writing = |d: &Path| {
        names_in(d)
            .iter()
            .any(|f| f.contains(".spheretrace-tmp.") && std::fs::metadata(d.join(f)).is_ok_and(|m| m.len() > 0))
    };
    let code = interrupt_mesh(dir.path(), &scene, "160", writing);
    assert_eq!(code, Some(130));
    assert_eq!(names_in(dir.path()), ["piece.rhai"]);
}
