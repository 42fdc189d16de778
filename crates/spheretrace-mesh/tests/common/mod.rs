//! Helpers shared by the mesher's tests.

#![allow(dead_code)]

use glam::Vec3;
use spheretrace_core::{Aabb, Shape};
use spheretrace_field::no_progress;
use spheretrace_mesh::{mesh, MeshOptions, MeshOutput, Mode, Topology};

pub const MODES: [Mode; 2] = [Mode::Sharp, Mode::Smooth];

/// Meshes `shape` over its bounding box padded by 10% (or `bounds`).
pub fn run(shape: &Shape, bounds: Option<Aabb>, resolution: usize, mode: Mode) -> MeshOutput {
    let bounds = bounds.unwrap_or_else(|| spheretrace_field::default_bounds(shape).expect("bounded shape"));
    mesh(shape, &MeshOptions::new(bounds, resolution, mode), &no_progress).expect("mesh")
}

/// Asserts that the mesh is closed, edge-manifold, consistently wound
/// outwards and free of degenerate triangles.
pub fn assert_sound(name: &str, out: &MeshOutput) -> Topology {
    let topo = Topology::of(&out.mesh);
    assert!(!out.mesh.triangles.is_empty(), "{name}: no triangles");
    assert!(topo.is_watertight(), "{name}: {topo}");
    assert_eq!(topo.degenerate_triangles, 0, "{name}: {topo}");
    assert!(topo.volume > 0.0, "{name}: volume {} (inward winding)", topo.volume);
    topo
}

/// The largest `|D(v)| / max(L, 1)` over the vertices, in cells, by the
/// reference evaluator on the field as it was meshed (clipped to the
/// bounds): a bound on the distance from each vertex to the surface, also
/// for fields whose Lipschitz bound L is above 1.
pub fn max_vertex_error(shape: &Shape, out: &MeshOutput) -> f32 {
    let clipped = out.stats.clipped(shape);
    let l = clipped.lipschitz().max(1.0);
    out.mesh.positions.iter().map(|&p| clipped.distance(p).abs()).fold(0.0, f32::max) / (l * out.stats.cell_size)
}

/// The vertex nearest to `p`, and its distance.
pub fn nearest_vertex(out: &MeshOutput, p: Vec3) -> f32 {
    out.mesh.positions.iter().map(|v| v.distance(p)).fold(f32::INFINITY, f32::min)
}
