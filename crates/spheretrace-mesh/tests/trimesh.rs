//! An independent check of the meshes and of our edge count: Python's
//! `trimesh`, installed from PyPI into a virtual environment under the
//! target folder on first use, reads every example scene's mesh (both
//! modes) and must find it watertight and consistently wound with a
//! positive volume exactly when [`Topology`] does.
//!
//! The test needs `python3` with `venv` and network access to PyPI the
//! first time; without them it fails and says so, it never skips.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{run, MODES};
use glam::Vec3;
use spheretrace_core::{cuboid, sphere, torus, Aabb};
use spheretrace_mesh::{Format, Topology};

fn venv_python() -> PathBuf {
    let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("trimesh-venv");
    let python = venv.join("bin/python");
    let ready = venv.join("ready");
    if ready.is_file() {
        return python;
    }
    let status = Command::new("python3").args(["-m", "venv"]).arg(&venv).status();
    match status {
        Ok(s) if s.success() => {}
        Ok(s) => panic!("`python3 -m venv {}` failed ({s}): install python3-venv", venv.display()),
        Err(e) => panic!("this test needs python3 (with venv) to check meshes with trimesh: {e}"),
    }
    let status = Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "trimesh", "numpy"])
        .status()
        .expect("run pip");
    assert!(status.success(), "pip install trimesh numpy failed: PyPI must be reachable the first time");
    std::fs::write(&ready, "").unwrap();
    python
}

const CHECK: &str = r#"
import sys, trimesh
for path in sys.argv[1:]:
    m = trimesh.load(path, process=False, force="mesh")
    print(path, int(m.is_watertight), int(m.is_winding_consistent), int(m.volume > 0),
          int((m.area_faces <= 0).sum()))
"#;

#[test]
fn trimesh_agrees_the_meshes_are_watertight() {
    let python = venv_python();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("trimesh-meshes");
    std::fs::create_dir_all(&dir).unwrap();
    let mut cases: Vec<(String, spheretrace_core::Shape, Option<Aabb>)> = vec![
        ("sphere".into(), sphere(1.0), None),
        ("box".into(), cuboid(Vec3::new(0.6, 0.4, 0.3)).rotate_y(20.0), None),
        ("torus".into(), torus(1.0, 0.3), None),
    ];
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&examples)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "rhai"))
        .collect();
    paths.sort();
    for path in paths {
        let scene = spheretrace_scene::load_file(&path, &Default::default()).expect("example loads");
        let bounds = (!scene.shape.bounds().is_finite())
            .then(|| Aabb::new(Vec3::new(-4.0, -0.5, -4.0), Vec3::new(4.0, 4.0, 4.0)));
        cases.push((path.file_stem().unwrap().to_string_lossy().into_owned(), scene.shape, bounds));
    }
    let mut files = Vec::new();
    let mut ours = Vec::new();
    for (name, shape, bounds) in &cases {
        for mode in MODES {
            let out = run(shape, *bounds, 40, mode);
            let file = dir.join(format!("{name}-{}.ply", mode.name()));
            let mut bytes = Vec::new();
            Format::Ply.write(&out.mesh, &mut bytes).unwrap();
            std::fs::write(&file, bytes).unwrap();
            ours.push(Topology::of(&out.mesh));
            files.push(file);
        }
    }
    let output = Command::new(&python).arg("-c").arg(CHECK).args(&files).output().expect("run python");
    assert!(output.status.success(), "trimesh failed: {}", String::from_utf8_lossy(&output.stderr));
    let text = String::from_utf8(output.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), files.len(), "{text}");
    let mut disagreements = Vec::new();
    let mut open = Vec::new();
    for ((line, topo), file) in lines.iter().zip(&ours).zip(&files) {
        let f: Vec<&str> = line.split(' ').collect();
        let (watertight, consistent, positive, degenerate) = (f[1] == "1", f[2] == "1", f[3] == "1", f[4]);
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        if (watertight && consistent) != topo.is_watertight() || degenerate != "0" {
            disagreements.push(format!("{name}: trimesh {line}, ours {topo}"));
        }
        if !(watertight && consistent && positive) {
            open.push(format!("{name}: {topo}"));
        }
    }
    eprintln!("trimesh checked {} meshes; not watertight: {open:?}", files.len());
    assert!(disagreements.is_empty(), "{disagreements:#?}");
    // primitives at 40 cells had 4 edges with four triangles before
    // ambiguous faces were resolved per face pair.
    assert!(open.is_empty(), "{open:#?}");
}
