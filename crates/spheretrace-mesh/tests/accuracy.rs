//! Accuracy of the mesher on shapes with known answers: enclosed volumes,
//! vertex distances to the surface, sharp corners.

mod common;

use std::f64::consts::PI;

use common::{assert_sound, max_vertex_error, nearest_vertex, run, MODES};
use glam::Vec3;
use spheretrace_core::{cuboid, sphere, torus, Shape};
use spheretrace_mesh::Mode;

fn check_volume(name: &str, shape: &Shape, exact: f64) {
    for mode in MODES {
        let out = run(shape, None, 128, mode);
        let topo = assert_sound(name, &out);
        let err = (topo.volume - exact).abs() / exact;
        let dist = max_vertex_error(shape, &out);
        eprintln!(
            "{name} {}: volume {:.6} (exact {exact:.6}, error {:.4}%), max |D(v)| {dist:.4} cells, {} triangles",
            mode.name(),
            topo.volume,
            100.0 * err,
            out.mesh.triangles.len()
        );
        assert!(err < 0.01, "{name} {}: volume {} vs {exact}", mode.name(), topo.volume);
        assert!(dist <= 0.1, "{name} {}: a vertex {dist} cells off the surface", mode.name());
    }
}

#[test]
fn sphere_volume_within_one_percent() {
    check_volume("sphere", &sphere(1.0), 4.0 / 3.0 * PI);
}

#[test]
fn box_volume_within_one_percent() {
    let half = Vec3::new(0.6, 0.4, 0.3);
    // Turned, so that no face lies along the lattice.
    let shape = cuboid(half).rotate_y(20.0).rotate_x(10.0);
    check_volume("box", &shape, 8.0 * (half.x * half.y * half.z) as f64);
}

#[test]
fn torus_volume_within_one_percent() {
    let (major, minor) = (1.0f64, 0.3f64);
    check_volume("torus", &torus(major as f32, minor as f32), 2.0 * PI * PI * major * minor * minor);
}

#[test]
fn box_corners_are_vertices_in_sharp_mode() {
    let half = Vec3::new(0.6, 0.4, 0.3);
    let shape = cuboid(half).translate(0.013, -0.021, 0.007);
    let out = run(&shape, None, 128, Mode::Sharp);
    assert_sound("box", &out);
    for c in 0..8 {
        let corner =
            Vec3::new(0.013, -0.021, 0.007) + half * Vec3::new(sign(c & 1), sign(c >> 1 & 1), sign(c >> 2 & 1));
        let d = nearest_vertex(&out, corner);
        assert!(d < 1e-3, "corner {corner}: nearest vertex {d} away");
    }
}

fn sign(bit: usize) -> f32 {
    if bit == 1 {
        1.0
    } else {
        -1.0
    }
}

/// Two sheets closer than a cell (a shell thinner than a cell) meet in
/// cells where, with the asymptotic decider alone, one patch on each side
/// of an ambiguous face held both of its segments: edges with four
/// triangles.
#[test]
fn thin_shell_has_no_edge_with_four_triangles() {
    let shape = sphere(1.0).rotate_y(17.0).onion(0.012).smooth_union(&torus(0.7, 0.01).rotate_x(31.0), 0.02);
    for mode in MODES {
        for resolution in [40, 48, 64] {
            let out = run(&shape, None, resolution, mode);
            assert_sound(&format!("shell {} at {resolution}", mode.name()), &out);
        }
    }
}
