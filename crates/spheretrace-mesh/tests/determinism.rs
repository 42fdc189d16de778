//! The mesh does not depend on the thread count, and is built from the
//! surface's neighbourhood only.

use glam::Vec3;
use spheretrace_core::{cuboid, sphere, torus, Aabb};
use spheretrace_field::no_progress;
use spheretrace_mesh::{mesh, MeshOptions, Mode, Topology};

#[test]
fn same_mesh_for_any_thread_count() {
    let shape = (cuboid(Vec3::new(0.8, 0.5, 0.6)) - sphere(0.7)).smooth_union(&torus(0.6, 0.1).rotate_x(30.0), 0.1);
    let bounds = spheretrace_field::default_bounds(&shape).unwrap();
    for mode in [Mode::Sharp, Mode::Smooth] {
        let runs: Vec<_> = [1, 2, 3]
            .map(|threads| {
                let options = MeshOptions { threads: Some(threads), ..MeshOptions::new(bounds, 40, mode) };
                mesh(&shape, &options, &no_progress).unwrap().mesh
            })
            .into();
        assert!(!runs[0].triangles.is_empty());
        assert!(runs[0] == runs[1] && runs[1] == runs[2], "{} mode differs between thread counts", mode.name());
    }
}

#[test]
fn octree_samples_only_near_the_surface() {
    let out = mesh(&sphere(1.0), &MeshOptions::new(Aabb::symmetric(Vec3::splat(1.2)), 256, Mode::Sharp), &no_progress)
        .unwrap();
    let s = out.stats.search;
    // 32³ blocks of side 0.075 in all; the sphere's area, 4π, meets about
    // 4π / 0.075² ≈ 2234 of them face on, and ~1.5 times that at slants.
    assert_eq!(s.blocks_total, 32 * 32 * 32);
    assert!(s.blocks_sampled < 4000, "{s:?}");
    assert!(Topology::of(&out.mesh).is_watertight());
}
