//! Meshes as signed distance fields: files written here from code, compared
//! with the analytic distances of the shapes they approximate.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::Vec3;
use spheretrace_core::{cuboid, sphere, Shape};
use spheretrace_field::mesh::icosphere;
use spheretrace_field::{load_mesh, mesh_to_grid, no_progress, FieldError, Limits, Mesh, MeshSdf, Winding};

/// The box [-h, h]³ with each face split into n × n quads (2 triangles each).
fn cube_mesh(h: Vec3, n: usize) -> (Vec<Vec3>, Vec<[usize; 3]>) {
    let mut v = Vec::new();
    let mut f = Vec::new();
    // Each face: normal axis, sign; u, v axes chosen so u × v = outward normal.
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = v.len();
            for j in 0..=n {
                for i in 0..=n {
                    let mut p = Vec3::ZERO;
                    p[axis] = sign * h[axis];
                    p[ua] = h[ua] * (2.0 * i as f32 / n as f32 - 1.0);
                    p[va] = h[va] * (2.0 * j as f32 / n as f32 - 1.0);
                    v.push(p);
                }
            }
            let id = |i: usize, j: usize| base + i + (n + 1) * j;
            for j in 0..n {
                for i in 0..n {
                    let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                    if sign > 0.0 {
                        f.extend([[a, b, c], [a, c, d]]);
                    } else {
                        f.extend([[a, c, b], [a, d, c]]);
                    }
                }
            }
        }
    }
    (v, f)
}

fn write_obj(path: &Path, v: &[Vec3], f: &[[usize; 3]]) {
    let mut s = String::from("# written by spheretrace-field tests\n");
    for p in v {
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    for t in f {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(path, s).unwrap();
}

fn write_stl(path: &Path, v: &[Vec3], f: &[[usize; 3]]) {
    let tris: Vec<stl_io::Triangle> = f
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| v[i]);
            let n = (b - a).cross(c - a).normalize();
            stl_io::Triangle {
                normal: stl_io::Normal::new(n.to_array()),
                vertices: [a, b, c].map(|p| stl_io::Vertex::new(p.to_array())),
            }
        })
        .collect();
    let mut file = std::fs::File::create(path).unwrap();
    stl_io::write_stl(&mut file, tris.iter()).unwrap();
}

fn points(n: usize, seed: u32, lo: f32, hi: f32) -> Vec<Vec3> {
    // A Halton-like deterministic cloud in [lo, hi]³.
    let radical = |mut i: u32, b: u32| {
        let (mut f, mut r) = (1.0f32, 0.0f32);
        while i > 0 {
            f /= b as f32;
            r += f * (i % b) as f32;
            i /= b;
        }
        r
    };
    (0..n as u32)
        .map(|i| {
            let i = i + seed;
            Vec3::new(radical(i, 2), radical(i, 3), radical(i, 5)) * (hi - lo) + Vec3::splat(lo)
        })
        .collect()
}

fn tmp(dir: &tempfile::TempDir, name: &str) -> PathBuf {
    dir.path().join(name)
}

#[test]
fn icosphere_obj_and_stl_match_the_sphere() {
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = icosphere(4); // 5120 triangles
    write_obj(&tmp(&dir, "ball.obj"), &v, &f);
    write_stl(&tmp(&dir, "ball.stl"), &v, &f);
    let exact = sphere(1.0);
    for name in ["ball.obj", "ball.stl"] {
        let (mesh, report) = load_mesh(&tmp(&dir, name)).unwrap();
        assert_eq!(report.kept, 5120, "{name}: {report}");
        assert!(report.is_clean() && report.open_edges == 0, "{name}: {report}");
        let sdf = MeshSdf::new(&mesh);
        for p in points(3000, 1, -2.0, 2.0) {
            let (d, want) = (sdf.distance(p), exact.distance(p));
            // The facets lie inside the sphere by at most the sagitta
            // (~1.2e-3 at this level).
            assert!((d - want).abs() < 2e-3, "{name} at {p}: {d} vs {want}");
            if want < -2e-3 {
                assert!(d < 0.0, "{name}: inside point {p} got {d}");
            }
        }
    }
}

/// An ASCII PLY icosphere (quads and triangles mixed in) reads like the
/// OBJ version.
#[test]
fn ply_meshes_load() {
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = icosphere(2);
    let mut text = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        v.len(),
        f.len()
    );
    for p in &v {
        text += &format!("{} {} {}\n", p.x, p.y, p.z);
    }
    for t in &f {
        text += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    std::fs::write(tmp(&dir, "ball.ply"), text).unwrap();
    write_obj(&tmp(&dir, "ball.obj"), &v, &f);
    let (ply, report) = load_mesh(&tmp(&dir, "ball.ply")).unwrap();
    assert!(report.is_clean(), "{report}");
    let (obj, _) = load_mesh(&tmp(&dir, "ball.obj")).unwrap();
    let (a, b) = (MeshSdf::new(&ply), MeshSdf::new(&obj));
    for p in [Vec3::ZERO, Vec3::new(0.3, 1.4, -0.2), Vec3::new(2.0, 0.0, 0.0)] {
        assert!((a.distance(p) - b.distance(p)).abs() < 1e-5, "{p}");
    }
    assert!(a.distance(Vec3::ZERO) < -0.9);
}

#[test]
fn cube_mesh_matches_the_box_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let h = Vec3::new(1.0, 0.5, 0.75);
    let (v, f) = cube_mesh(h, 3);
    write_obj(&tmp(&dir, "box.obj"), &v, &f);
    let (mesh, report) = load_mesh(&tmp(&dir, "box.obj")).unwrap();
    // Face grids share no vertices with the neighbouring faces here, so
    // the face borders are open edges; the winding number does not mind.
    assert_eq!(report.kept, 6 * 2 * 9);
    let sdf = MeshSdf::new(&mesh);
    let exact = cuboid(h);
    for p in points(3000, 7, -2.0, 2.0) {
        let (d, want) = (sdf.distance(p), exact.distance(p));
        assert!((d - want).abs() < 1e-5, "{p}: {d} vs {want}");
    }
}

#[test]
fn a_small_hole_keeps_the_signs_right() {
    let (v, mut f) = icosphere(3);
    // Punch a hole: drop the triangles around one vertex.
    let hole = Vec3::new(0.0, 1.0, 0.0);
    let near = |t: &[usize; 3]| t.iter().any(|&i| (v[i] - hole).length() < 0.3);
    let before = f.len();
    f.retain(|t| !near(t));
    assert!(before - f.len() >= 6);
    let (mesh, report) = Mesh::from_indexed(&v, &f);
    assert!(report.open_edges > 0, "{report}");
    let sdf = MeshSdf::new(&mesh);
    let exact = sphere(1.0);
    let mut checked = 0;
    for p in points(4000, 3, -1.6, 1.6) {
        let want = exact.distance(p);
        // Away from the hole and off the surface the sign must be right.
        if (p - hole).length() > 0.6 && want.abs() > 0.02 {
            assert_eq!(sdf.distance(p) < 0.0, want < 0.0, "{p}: {} vs {want}", sdf.distance(p));
            checked += 1;
        }
    }
    assert!(checked > 3000);
    // Even just under the hole the winding number is near ½, but the
    // centre is firmly inside.
    assert!(sdf.winding_number(Vec3::ZERO) > 0.9);
}

#[test]
fn fast_winding_number_agrees_with_the_direct_sum() {
    let (v, f) = icosphere(3);
    let (mesh, _) = Mesh::from_indexed(&v, &f);
    let sdf = MeshSdf::new(&mesh);
    for p in points(500, 11, -3.0, 3.0) {
        let (fast, exact) = (sdf.winding_number(p), sdf.winding_number_exact(p));
        // First order (dipoles) at β = 2: errors of a few hundredths, far
        // from the ½ that decides the sign.
        assert!((fast - exact).abs() < 0.05, "{p}: {fast} vs {exact}");
        let want = if p.length() < 0.99 {
            1.0
        } else if p.length() > 1.01 {
            0.0
        } else {
            exact
        };
        assert!((exact - want).abs() < 1e-3, "{p}: {exact}");
    }
}

#[test]
fn degenerate_and_nan_triangles_are_dropped_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    let (mut v, mut f) = icosphere(2);
    let n = f.len();
    // A repeated vertex, a collinear triangle, a NaN vertex.
    v.push(Vec3::new(0.0, 0.0, 0.0));
    v.push(Vec3::new(0.5, 0.0, 0.0));
    v.push(Vec3::new(1.0, 0.0, 0.0));
    let k = v.len();
    f.push([0, 0, 1]);
    f.push([k - 3, k - 2, k - 1]);
    let mut obj = String::new();
    for p in &v {
        let _ = writeln!(obj, "v {} {} {}", p.x, p.y, p.z);
    }
    obj.push_str("v nan 0 0\n");
    for t in &f {
        let _ = writeln!(obj, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let _ = writeln!(obj, "f 1 2 {}", v.len() + 1);
    std::fs::write(tmp(&dir, "dirty.obj"), obj).unwrap();
    let (mesh, report) = load_mesh(&tmp(&dir, "dirty.obj")).unwrap();
    assert_eq!((report.read, report.kept, report.degenerate, report.non_finite), (n + 3, n, 2, 1), "{report}");
    assert!(!report.is_clean());
    let text = report.to_string();
    assert!(text.contains("2 degenerate") && text.contains("1 with NaN"), "{text}");
    assert_eq!(mesh.triangles.len(), n);
    // An index past the vertex list (built directly; OBJ readers refuse it).
    f.push([0, 1, 10_000]);
    let (_, report) = Mesh::from_indexed(&v, &f);
    assert_eq!(report.bad_index, 1);
}

#[test]
fn unusable_meshes_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(tmp(&dir, "empty.obj"), "# nothing\nv 0 0 0\nv 1 0 0\n").unwrap();
    let e = load_mesh(&tmp(&dir, "empty.obj")).unwrap_err();
    assert!(matches!(e, FieldError::NoTriangles { .. }), "{e}");
    std::fs::write(tmp(&dir, "flat.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    let e = load_mesh(&tmp(&dir, "flat.obj")).unwrap_err();
    assert!(matches!(&e, FieldError::NoTriangles { report, .. } if report.degenerate == 1), "{e}");
    assert!(e.to_string().contains("1 degenerate"), "{e}");
    let e = load_mesh(&tmp(&dir, "model.3ds")).unwrap_err();
    assert!(matches!(e, FieldError::MeshFormat { .. }), "{e}");
    std::fs::write(tmp(&dir, "junk.ply"), "ply\nformat nonsense\n").unwrap();
    let e = load_mesh(&tmp(&dir, "junk.ply")).unwrap_err();
    assert!(matches!(e, FieldError::MeshParse { .. }), "{e}");
    // A header that promises a billion vertices: an error, not an allocation.
    std::fs::write(
        tmp(&dir, "huge.ply"),
        "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\n\
         property float y\nproperty float z\nend_header\n\0\0\0\0",
    )
    .unwrap();
    assert!(load_mesh(&tmp(&dir, "huge.ply")).is_err());
    let e = load_mesh(&tmp(&dir, "missing.obj")).unwrap_err();
    assert!(matches!(e, FieldError::Io { .. }), "{e}");
    // A binary STL whose header promises more triangles than it holds.
    let (v, f) = icosphere(0);
    write_stl(&tmp(&dir, "cut.stl"), &v, &f);
    let bytes = std::fs::read(tmp(&dir, "cut.stl")).unwrap();
    std::fs::write(tmp(&dir, "cut.stl"), &bytes[..bytes.len() - 30]).unwrap();
    let e = load_mesh(&tmp(&dir, "cut.stl")).unwrap_err();
    assert!(matches!(e, FieldError::Truncated { .. }), "{e}");
}

#[test]
fn mesh_grid_in_csg_with_analytic_shapes() {
    let (v, f) = icosphere(4);
    let (mesh, _) = Mesh::from_indexed(&v, &f);
    let sdf = MeshSdf::new(&mesh);
    let grid = mesh_to_grid(&sdf, 48, 0.1, &Limits::default(), &no_progress).unwrap();
    // The grid reproduces the mesh's field at its samples.
    for (i, j, k) in [(0, 0, 0), (10, 20, 30), (24, 24, 24), (47, 47, 47)] {
        assert_eq!(grid.sample(i, j, k), sdf.distance(grid.sample_position(i, j, k)));
    }
    let ball = Shape::grid(grid);
    let other = sphere(0.5).translate(1.2, 0.0, 0.0);
    let u = ball.union(&other);
    let exact = sphere(1.0).union(&other);
    for p in points(2000, 5, -1.0, 1.0) {
        assert!((u.distance(p) - exact.distance(p)).abs() < 0.01, "{p}: {} vs {}", u.distance(p), exact.distance(p));
    }
    let cut = ball.difference(&cuboid(Vec3::splat(0.5)).translate(1.0, 0.0, 0.0));
    assert!(cut.distance(Vec3::new(0.8, 0.0, 0.0)) > 0.0);
    assert!(cut.distance(Vec3::new(-0.8, 0.0, 0.0)) < 0.0);
}

/// Issue 20 item 5: 10,000 stacked copies of a mesh's triangles made
/// loading quadratic (23 s at resolution 32; 100,000 copies never
/// finished): every query visited every copy. Copies are dropped and
/// counted, so the file loads and bakes like the mesh itself.
#[test]
fn duplicate_triangles_are_dropped_and_the_bake_stays_fast() {
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = cube_mesh(Vec3::splat(0.5), 1);
    // 100,000 copies of the cube's 12 triangles, the copies also rotated
    // cyclically (the same triangle), over the same vertex list.
    let mut faces = Vec::with_capacity(12 * 100_000);
    for k in 0..100_000 {
        for t in &f {
            faces.push([t[k % 3], t[(k + 1) % 3], t[(k + 2) % 3]]);
        }
    }
    let path = tmp(&dir, "stacked.obj");
    write_obj(&path, &v, &faces);
    let start = std::time::Instant::now();
    let (mesh, report) = load_mesh(&path).unwrap();
    assert_eq!(mesh.triangles.len(), 12, "{report}");
    assert_eq!(report.duplicate, 12 * 99_999, "{report}");
    assert!(report.to_string().contains("1199988 duplicates"), "{report}");
    let grid = mesh_to_grid(&MeshSdf::new(&mesh), 32, 0.1, &Limits::default(), &no_progress).unwrap();
    assert!(start.elapsed().as_secs_f32() < 10.0, "took {:?}", start.elapsed());
    let g = Shape::grid(grid);
    assert!((g.distance(Vec3::ZERO) + 0.5).abs() < 0.05);
    // The reversed triangle faces the other way and is not a copy.
    let (m, r) = Mesh::from_indexed(&v, &[f[0], [f[0][0], f[0][2], f[0][1]]]);
    assert_eq!((m.triangles.len(), r.duplicate), (2, 0));
}

/// A tetrahedron, its faces counter-clockwise seen from outside.
fn tetrahedron() -> (Vec<Vec3>, Vec<[usize; 3]>) {
    let v = vec![
        Vec3::new(-0.5, -0.4, -0.3),
        Vec3::new(0.7, -0.4, -0.3),
        Vec3::new(-0.5, 0.8, -0.3),
        Vec3::new(-0.5, -0.4, 0.9),
    ];
    (v, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
}

/// An STL tetrahedron with inward normals imported with "4 of 4 triangles
/// kept" and no inside (the winding number −1 there, the grid's minimum
/// positive). A mesh reversed as a whole is flipped and says so; the same
/// file outward gives the same field.
#[test]
fn reversed_winding_is_detected_and_flipped() {
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = tetrahedron();
    let inward: Vec<[usize; 3]> = f.iter().map(|&[a, b, c]| [a, c, b]).collect();
    write_stl(&tmp(&dir, "out.stl"), &v, &f);
    write_stl(&tmp(&dir, "in.stl"), &v, &inward);
    write_obj(&tmp(&dir, "in.obj"), &v, &inward);
    let (outward, report) = load_mesh(&tmp(&dir, "out.stl")).unwrap();
    assert_eq!(report.winding, Winding::Outward, "{report}");
    assert_eq!(report.notice(), None, "{report}");
    let want = MeshSdf::new(&outward);
    let inside = Vec3::new(-0.3, -0.2, -0.1);
    assert!(want.distance(inside) < 0.0);
    for name in ["in.stl", "in.obj"] {
        let (mesh, report) = load_mesh(&tmp(&dir, name)).unwrap();
        assert_eq!(report.winding, Winding::Reversed, "{name}: {report}");
        assert_eq!(report.notice(), Some("was wound inside out"));
        assert!(
            report.to_string().contains("reversed winding (inward normals, no inside): every triangle flipped"),
            "{report}"
        );
        let sdf = MeshSdf::new(&mesh);
        assert!(sdf.winding_number(inside) > 0.99, "{name}: {}", sdf.winding_number(inside));
        for p in points(500, 5, -1.0, 1.0) {
            assert_eq!(sdf.distance(p), want.distance(p), "{name} at {p}");
        }
        let grid = mesh_to_grid(&sdf, 16, 0.1, &Limits::default(), &no_progress).unwrap();
        assert!(grid.samples().iter().any(|&d| d < 0.0), "{name}: the grid has an inside");
    }
}

/// Mixed winding (one face of the tetrahedron turned round) is reported
/// with the edges that disagree, and the mesh is left as it is.
#[test]
fn mixed_winding_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let (v, mut f) = tetrahedron();
    f[3] = [1, 3, 2];
    write_stl(&tmp(&dir, "mixed.stl"), &v, &f);
    let (mesh, report) = load_mesh(&tmp(&dir, "mixed.stl")).unwrap();
    assert_eq!(report.winding, Winding::Mixed { edges: 3 }, "{report}");
    assert_eq!(report.notice(), Some("has mixed winding"));
    assert!(report.to_string().contains("mixed winding: 3 edges join triangles wound opposite ways"), "{report}");
    assert_eq!(mesh.triangles[3], [v[1], v[3], v[2]]);
}

#[test]
fn obj_errors_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    for (text, want) in [
        ("v 0 0 0\nv 1 0 0\n# comment\nv 0 x 0\nf 1 2 3\n", "line 4: OBJ: position parse error: `v 0 x 0`"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 3\nf 1 2 9\n", "line 6: OBJ: face vertex index out of bounds: `f 1 2 9`"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 q\n", "line 4: OBJ: face parse error: `f 1 2 q`"),
    ] {
        let path = tmp(&dir, "bad.obj");
        std::fs::write(&path, text).unwrap();
        let e = load_mesh(&path).unwrap_err().to_string();
        assert!(e.contains(want), "{text:?}: {e}");
    }
}
