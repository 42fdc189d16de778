//! Every example scene, in both modes, meshes to a closed, edge-manifold,
//! consistently outward-wound mesh without degenerate triangles, whose
//! vertices lie within a twentieth of a cell of the surface.
//!
//! Most examples stand on an infinite ground plane, so they are meshed over
//! a fixed box ([`UNBOUNDED_BOX`]) and the mesher closes them at its faces;
//! bounded scenes use their own padded bounding box.

mod common;

use std::path::{Path, PathBuf};

use common::{assert_sound, max_vertex_error, run, MODES};
use glam::Vec3;
use spheretrace_core::Aabb;

/// Cells along the longest side: coarse, so the suite stays fast, which
/// also puts many features (thin shells, small blends) near a cell's size.
const RESOLUTION: usize = 48;

/// The box for scenes with a ground plane: every example's objects stand
/// inside it, and it cuts a slab out of the ground.
const UNBOUNDED_BOX: (Vec3, Vec3) = (Vec3::new(-4.0, -0.5, -4.0), Vec3::new(4.0, 4.0, 4.0));

/// The largest vertex error allowed, in cells: half the tenth of a cell
/// that the mesher promises, so that a regression shows before it breaks
/// the promise. Features smaller than a cell (cone tips, thin posts and
/// shells, small bollards) are the hard cases: there the QEF point and its
/// projection can stop on a cell wall, and the retry from the mass point
/// and the crossings is what brings the vertex back to the surface.
const MAX_ERROR: f32 = 0.05;

fn examples() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("examples folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "rhai"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 10, "found only {} examples in {}", paths.len(), dir.display());
    paths
}

#[test]
fn every_example_meshes_watertight_in_both_modes() {
    let mut failures = Vec::new();
    for path in examples() {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let scene = spheretrace_scene::load_file(&path, &Default::default()).expect("example loads");
        let bounds = scene.shape.bounds();
        let bounds = if bounds.is_finite() { None } else { Some(Aabb::new(UNBOUNDED_BOX.0, UNBOUNDED_BOX.1)) };
        for mode in MODES {
            let label = format!("{name} {}", mode.name());
            let result = std::panic::catch_unwind(|| {
                let out = run(&scene.shape, bounds, RESOLUTION, mode);
                // shells.rhai here had 18 edges with four triangles before
                // ambiguous faces were resolved per face pair.
                let topo = assert_sound(&label, &out);
                let err = max_vertex_error(&scene.shape, &out);
                eprintln!(
                    "{label}: {} vertices, {} triangles, {topo}, max |D(v)| {err:.3} cells",
                    out.mesh.positions.len(),
                    out.mesh.triangles.len()
                );
                assert!(err <= MAX_ERROR, "{label}: a vertex {err:.3} cells off the surface");
            });
            if result.is_err() {
                failures.push(label);
            }
        }
    }
    assert!(failures.is_empty(), "failed: {failures:?}");
}
