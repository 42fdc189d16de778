//! `.npy` files: layout, round trip with the sidecar, and every kind of
//! malformed file, each with its own error.

use std::path::{Path, PathBuf};

use glam::Vec3;
use spheretrace_core::{sphere, Aabb, Grid};
use spheretrace_field::npy::{read_npy, write_npy};
use spheretrace_field::{load_grid, load_grid_with, save_grid, sidecar_path, FieldError, Limits, Sidecar};

/// A version-1.0 file with the given header dict and data bytes.
fn raw_npy(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut h = dict.to_string();
    let total = 10 + h.len() + 1;
    h.push_str(&" ".repeat((64 - total % 64) % 64));
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out.extend_from_slice(data);
    out
}

fn f32_bytes(n: usize) -> Vec<u8> {
    (0..n).flat_map(|i| (i as f32).to_le_bytes()).collect()
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

const F4: &str = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }";

fn read(p: &Path) -> Result<([usize; 3], Vec<f32>), FieldError> {
    read_npy(p, &Limits::default())
}

#[test]
fn layout_is_z_y_x_with_x_fastest() {
    let dir = tempfile::tempdir().unwrap();
    // shape (nz, ny, nx) = (2, 3, 4), value = flat index.
    let p = write(dir.path(), "a.npy", &raw_npy(F4, &f32_bytes(24)));
    let b = Aabb::new(Vec3::ZERO, Vec3::new(3.0, 2.0, 1.0));
    let grid = load_grid(&p, Some(b)).unwrap();
    assert_eq!(grid.dims(), [4, 3, 2]);
    for k in 0..2 {
        for j in 0..3 {
            for i in 0..4 {
                let flat = (i + 4 * (j + 3 * k)) as f32;
                assert_eq!(grid.sample(i, j, k), flat);
                // Spacing 1 on every axis: sample (i, j, k) sits at (i, j, k).
                let pos = grid.sample_position(i, j, k);
                assert_eq!(pos, Vec3::new(i as f32, j as f32, k as f32));
                assert!((grid.distance(pos) - flat).abs() < 1e-5);
            }
        }
    }
}

#[test]
fn round_trip_with_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let b = Aabb::new(Vec3::new(-1.5, -1.0, -2.0), Vec3::new(1.5, 1.0, 2.0));
    let grid = Grid::from_fn([7, 5, 9], b, |p| sphere(1.0).distance(p)).unwrap();
    let p = dir.path().join("field.npy");
    save_grid(&p, &grid, Some("scenes/sphere.rhai")).unwrap();
    assert_eq!(sidecar_path(&p), dir.path().join("field.npy.json"));
    let sc = Sidecar::read(&sidecar_path(&p)).unwrap();
    assert_eq!(sc.resolution, Some([7, 5, 9]));
    assert_eq!(sc.source.as_deref(), Some("scenes/sphere.rhai"));
    assert_eq!(sc.aabb(), b);
    let l = sc.lipschitz.unwrap();
    assert_eq!(l.trilinear, grid.lipschitz());
    let back = load_grid(&p, None).unwrap();
    assert_eq!(back.dims(), grid.dims());
    assert_eq!(back.bounds(), b);
    assert_eq!(back.samples(), grid.samples());
    assert_eq!(back.lipschitz(), grid.lipschitz());
    // Explicit bounds override the sidecar.
    let other = Aabb::new(Vec3::ZERO, Vec3::ONE);
    assert_eq!(load_grid(&p, Some(other)).unwrap().bounds(), other);
    // The JSON is readable by people and other tools.
    let text = std::fs::read_to_string(sidecar_path(&p)).unwrap();
    assert!(text.contains("\"format\": \"spheretrace-grid\"") && text.contains("\"bounds\""), "{text}");
}

#[test]
fn f8_is_converted() {
    let dir = tempfile::tempdir().unwrap();
    let data: Vec<u8> = (0..8).flat_map(|i| (i as f64 * 0.5).to_le_bytes()).collect();
    let p =
        write(dir.path(), "d.npy", &raw_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2, 2), }", &data));
    let (dims, v) = read(&p).unwrap();
    assert_eq!(dims, [2, 2, 2]);
    assert_eq!(v[7], 3.5);
}

#[test]
fn rejects_a_truncated_file() {
    let dir = tempfile::tempdir().unwrap();
    let full = raw_npy(F4, &f32_bytes(24));
    // Cut inside the data, inside the header, and inside the preamble.
    for (cut, name) in [(full.len() - 7, "data.npy"), (40, "header.npy"), (9, "preamble.npy"), (4, "magic.npy")] {
        let p = write(dir.path(), name, &full[..cut]);
        let e = read(&p).unwrap_err();
        assert!(matches!(e, FieldError::Truncated { .. }), "{name}: {e}");
        assert!(e.to_string().contains(name), "error names the file: {e}");
    }
}

#[test]
fn rejects_a_wrong_dtype() {
    let dir = tempfile::tempdir().unwrap();
    for descr in ["<i4", "<f2", "|u1", "<c8", "|b1"] {
        let dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': (2, 2, 2), }}");
        let p = write(dir.path(), "t.npy", &raw_npy(&dict, &[0u8; 64]));
        let e = read(&p).unwrap_err();
        assert!(matches!(&e, FieldError::WrongDtype { descr: d, .. } if d == descr), "{descr}: {e}");
    }
}

#[test]
fn rejects_big_endian() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "be.npy",
        &raw_npy("{'descr': '>f4', 'fortran_order': False, 'shape': (2, 3, 4), }", &f32_bytes(24)),
    );
    let e = read(&p).unwrap_err();
    assert!(matches!(e, FieldError::BigEndian { .. }), "{e}");
    assert!(e.to_string().contains("little-endian"));
}

#[test]
fn rejects_fortran_order() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "f.npy",
        &raw_npy("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3, 4), }", &f32_bytes(24)),
    );
    assert!(matches!(read(&p).unwrap_err(), FieldError::FortranOrder { .. }));
}

#[test]
fn rejects_a_wrong_rank() {
    let dir = tempfile::tempdir().unwrap();
    for (shape, n, rank) in [("(6, 4)", 24, 2), ("(24,)", 24, 1), ("(2, 3, 2, 2)", 24, 4), ("()", 1, 0)] {
        let dict = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
        let p = write(dir.path(), "r.npy", &raw_npy(&dict, &f32_bytes(n)));
        let e = read(&p).unwrap_err();
        assert!(matches!(e, FieldError::WrongRank { rank: r, .. } if r == rank), "{shape}: {e}");
    }
}

#[test]
fn rejects_a_shape_that_disagrees_with_the_data() {
    let dir = tempfile::tempdir().unwrap();
    // More data than the header's shape holds.
    let p = write(dir.path(), "long.npy", &raw_npy(F4, &f32_bytes(30)));
    let e = read(&p).unwrap_err();
    assert!(matches!(e, FieldError::ShapeMismatch { expected: 96, actual: 120, .. }), "{e}");
    // Less: reported as truncated, with both sizes.
    let p = write(
        dir.path(),
        "short.npy",
        &raw_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (4, 4, 4), }", &f32_bytes(24)),
    );
    let e = read(&p).unwrap_err();
    assert!(matches!(e, FieldError::Truncated { .. }) && e.to_string().contains("256"), "{e}");
}

#[test]
fn rejects_a_huge_header_shape_without_allocating() {
    let dir = tempfile::tempdir().unwrap();
    for shape in ["(100000, 100000, 100000)", "(18446744073709551615, 2, 2)", "(4294967296, 4294967296, 4294967296)"] {
        let dict = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
        let p = write(dir.path(), "huge.npy", &raw_npy(&dict, &f32_bytes(8)));
        let e = read(&p).unwrap_err();
        assert!(matches!(e, FieldError::TooLarge { .. }), "{shape}: {e}");
    }
    // Within the limit but larger than the file: truncated, nothing allocated.
    let dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (512, 512, 512), }";
    let p = write(dir.path(), "big.npy", &raw_npy(dict, &f32_bytes(8)));
    assert!(matches!(read(&p).unwrap_err(), FieldError::Truncated { .. }));
    // The limit is configurable.
    let p = write(dir.path(), "ok.npy", &raw_npy(F4, &f32_bytes(24)));
    let e = read_npy(&p, &Limits { max_samples: 23 }).unwrap_err();
    assert!(matches!(e, FieldError::TooLarge { max: 23, .. }), "{e}");
    assert!(load_grid_with(&p, Some(Aabb::new(Vec3::ZERO, Vec3::ONE)), &Limits { max_samples: 24 }).is_ok());
}

#[test]
fn rejects_other_malformed_headers() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "x.npy", b"PK\x03\x04 this is a zip file, not npy");
    assert!(matches!(read(&p).unwrap_err(), FieldError::NotNpy { .. }));
    let mut v = raw_npy(F4, &f32_bytes(24));
    v[6] = 9;
    let p = write(dir.path(), "v.npy", &v);
    assert!(matches!(read(&p).unwrap_err(), FieldError::NpyVersion { major: 9, .. }));
    for dict in [
        "{'descr': '<f4', 'shape': (2, 3, 4), }",
        "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), 'extra': 1}",
        "{'descr': '<f4', 'fortran_order': Maybe, 'shape': (2, 3, 4), }",
        "{'descr': '<f4', 'fortran_order': False, 'shape': (2, -3, 4), }",
        "not a dict at all",
    ] {
        let p = write(dir.path(), "h.npy", &raw_npy(dict, &f32_bytes(24)));
        let e = read(&p).unwrap_err();
        assert!(matches!(e, FieldError::BadHeader { .. }), "{dict}: {e}");
    }
    // A header length far past the file.
    let mut v = raw_npy(F4, &f32_bytes(24));
    v[8] = 0xff;
    v[9] = 0xff;
    let p = write(dir.path(), "len.npy", &v);
    assert!(matches!(read(&p).unwrap_err(), FieldError::Truncated { .. }));
}

#[test]
fn rejects_bad_grids_and_sidecars() {
    let dir = tempfile::tempdir().unwrap();
    // A dimension of 1 is a valid array but not a grid.
    let p = write(
        dir.path(),
        "thin.npy",
        &raw_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 3, 4), }", &f32_bytes(12)),
    );
    let e = load_grid(&p, Some(Aabb::new(Vec3::ZERO, Vec3::ONE))).unwrap_err();
    assert!(matches!(e, FieldError::Grid { .. }), "{e}");
    // NaN samples.
    let mut data = f32_bytes(24);
    data[8..12].copy_from_slice(&f32::NAN.to_le_bytes());
    let p = write(dir.path(), "nan.npy", &raw_npy(F4, &data));
    let e = load_grid(&p, Some(Aabb::new(Vec3::ZERO, Vec3::ONE))).unwrap_err();
    assert!(e.to_string().contains("(x, y, z) = [2, 0, 0]"), "{e}");
    // No sidecar and no bounds.
    let p = write(dir.path(), "bare.npy", &raw_npy(F4, &f32_bytes(24)));
    let e = load_grid(&p, None).unwrap_err();
    assert!(matches!(e, FieldError::MissingSidecar { .. }) && e.to_string().contains("bare.npy.json"), "{e}");
    // A sidecar whose resolution disagrees, one with a typo, one hand-written.
    std::fs::write(sidecar_path(&p), r#"{"bounds": {"min": [0,0,0], "max": [1,1,1]}, "resolution": [4, 3, 3]}"#)
        .unwrap();
    assert!(matches!(load_grid(&p, None).unwrap_err(), FieldError::BadSidecar { .. }));
    std::fs::write(sidecar_path(&p), r#"{"bound": {"min": [0,0,0], "max": [1,1,1]}}"#).unwrap();
    assert!(matches!(load_grid(&p, None).unwrap_err(), FieldError::BadSidecar { .. }));
    std::fs::write(sidecar_path(&p), r#"{"bounds": {"min": [0,0,0], "max": [3,2,1]}}"#).unwrap();
    assert_eq!(load_grid(&p, None).unwrap().spacing(), Vec3::ONE);
    // Bounds with max <= min.
    std::fs::write(sidecar_path(&p), r#"{"bounds": {"min": [0,0,0], "max": [3,0,1]}}"#).unwrap();
    assert!(matches!(load_grid(&p, None).unwrap_err(), FieldError::Grid { .. }));
}

#[test]
fn writer_output_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("w.npy");
    let data: Vec<f32> = (0..60).map(|i| i as f32 * 0.25).collect();
    write_npy(&p, [5, 4, 3], &data).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    assert!(bytes.starts_with(b"\x93NUMPY\x01\x00"));
    let hl = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!((10 + hl) % 64, 0);
    let header = std::str::from_utf8(&bytes[10..10 + hl]).unwrap();
    assert!(header.contains("'shape': (3, 4, 5)"), "{header}");
    assert_eq!(read(&p).unwrap(), ([5, 4, 3], data));
}
