//! Baking shapes to grids: accuracy, determinism, bounds, limits, CSG.

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::Vec3;
use spheretrace_core::{cuboid, plane, sphere, Aabb, Shape};
use spheretrace_field::{
    bake, default_bounds, grid_layout, load_grid, no_progress, save_grid, BakeOptions, FieldError, Limits,
};

#[test]
fn baked_sphere_matches_analytic_within_interpolation_error() {
    let s = sphere(1.0);
    let mut last = f32::INFINITY;
    for res in [24, 48, 96] {
        let grid = bake(&s, &BakeOptions::new(res), &no_progress).unwrap();
        let h = grid.spacing().max_element();
        let inside = grid.bounds();
        let g = Shape::grid(grid);
        let mut worst = 0.0f32;
        for i in 0..2000 {
            // Points of a shell around the surface (golden-angle spiral).
            let t = i as f32 / 2000.0;
            let (z, phi) = (1.0 - 2.0 * t, i as f32 * 2.399_963);
            let r = (1.0 - z * z).sqrt();
            let p = Vec3::new(r * phi.cos(), z, r * phi.sin()) * (0.7 + 0.8 * t);
            if inside.contains(p) {
                worst = worst.max((g.distance(p) - s.distance(p)).abs());
            } else {
                // Outside the box the continuation is a bound.
                assert!(g.distance(p) <= s.distance(p) + 1e-3 && g.distance(p) > 0.0, "{p}");
            }
        }
        // h²/8 · Σ|∂²f/∂x_i²|, with |∂²| <= 1/|p| on two axes and |p| >=
        // 0.7 − h over the cells involved.
        assert!(worst <= h * h / 8.0 * 2.0 / (0.7 - h), "res {res}: {worst} (h = {h})");
        assert!(worst < last / 3.0, "res {res}: error {worst} did not shrink ~4x from {last}");
        last = worst;
    }
}

#[test]
fn default_bounds_are_padded_and_cells_cubic() {
    let s = cuboid(Vec3::new(2.0, 1.0, 0.5));
    let b = default_bounds(&s).unwrap();
    assert!(b.contains(Vec3::new(2.3, 1.3, 0.8)) && !b.contains(Vec3::new(2.5, 0.0, 0.0)), "{b:?}");
    let (gb, dims) = grid_layout(b, 65).unwrap();
    assert_eq!(dims[0], 65);
    let h = gb.size() / Vec3::new(dims[0] as f32 - 1.0, dims[1] as f32 - 1.0, dims[2] as f32 - 1.0);
    assert!((h.x - h.y).abs() < 1e-5 && (h.x - h.z).abs() < 1e-5, "{h}");
    assert!(gb.min.cmple(b.min).all() && gb.max.cmpge(b.max).all());
    // Boundary samples are positive, so the continuation adds no solid.
    let grid = bake(&s, &BakeOptions::new(33), &no_progress).unwrap();
    assert_eq!(Shape::grid(grid.clone()).bounds(), grid.bounds());
}

#[test]
fn baking_is_deterministic_across_thread_counts() {
    let s = sphere(1.0).smooth_union(&cuboid(Vec3::splat(0.6)).translate(0.8, 0.0, 0.0), 0.3);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let four = rayon::ThreadPoolBuilder::new().num_threads(4).build().unwrap();
    let a = one.install(|| bake(&s, &BakeOptions::new(40), &no_progress).unwrap());
    let b = four.install(|| bake(&s, &BakeOptions::new(40), &no_progress).unwrap());
    assert_eq!(a.samples(), b.samples());
    assert_eq!(a.lipschitz(), b.lipschitz());
    // And agrees with the serial core bake.
    let c = s.bake(a.bounds(), a.dims()).unwrap();
    assert_eq!(a.samples(), c.samples());
    assert_eq!(a.lipschitz(), c.lipschitz());
}

#[test]
fn progress_is_reported_to_the_end() {
    let calls = AtomicUsize::new(0);
    let last = AtomicUsize::new(0);
    let grid = bake(&sphere(1.0), &BakeOptions::new(20), &|done: usize, total: usize| {
        calls.fetch_add(1, Ordering::Relaxed);
        last.fetch_max(done, Ordering::Relaxed);
        assert!(done <= total);
    })
    .unwrap();
    let rows = grid.dims()[1] * grid.dims()[2];
    assert_eq!(last.load(Ordering::Relaxed), rows);
    assert!(calls.load(Ordering::Relaxed) >= 2);
}

#[test]
fn unbounded_and_oversized_bakes_are_refused() {
    let e = bake(&plane(Vec3::Y, 0.0), &BakeOptions::new(16), &no_progress).unwrap_err();
    assert!(matches!(e, FieldError::Unbounded { .. }), "{e}");
    // Explicit bounds make an unbounded shape bakeable.
    let opts = BakeOptions { bounds: Some(Aabb::symmetric(Vec3::ONE)), ..BakeOptions::new(8) };
    assert!(bake(&plane(Vec3::Y, 0.0), &opts, &no_progress).is_ok());
    let opts = BakeOptions { limits: Limits { max_samples: 1000 }, ..BakeOptions::new(11) };
    let e = bake(&sphere(1.0), &opts, &no_progress).unwrap_err();
    assert!(matches!(e, FieldError::GridTooLarge { .. }), "{e}");
    assert!(matches!(
        bake(&sphere(1.0), &BakeOptions::new(1), &no_progress).unwrap_err(),
        FieldError::BadResolution { .. }
    ));
}

#[test]
fn bake_save_load_render_path() {
    let dir = tempfile::tempdir().unwrap();
    let s = sphere(0.8).translate(0.2, 0.0, 0.0);
    let grid = bake(&s, &BakeOptions::new(48), &no_progress).unwrap();
    let p = dir.path().join("ball.npy");
    save_grid(&p, &grid, Some("ball")).unwrap();
    let g = Shape::grid(load_grid(&p, None).unwrap());
    // A grid in CSG with analytic shapes: union with a sphere elsewhere,
    // and cut by a box.
    let other = sphere(0.5).translate(3.0, 0.0, 0.0);
    let u = g.union(&other);
    for p in [Vec3::new(0.7, 0.3, 0.0), Vec3::new(3.0, 0.0, 0.0), Vec3::new(1.0, 0.1, 0.0), Vec3::new(2.9, 0.4, 0.1)] {
        let want = s.distance(p).min(other.distance(p));
        assert!((u.distance(p) - want).abs() < 0.01, "{p}: {} vs {want}", u.distance(p));
    }
    // Outside the grid's box the union is still a bound of the distance.
    let far = Vec3::new(1.6, 0.0, 0.0);
    assert!(u.distance(far) / u.lipschitz() <= s.distance(far).min(other.distance(far)));
    let cut = g.difference(&cuboid(Vec3::ONE).translate(1.2, 0.0, 0.0));
    assert!(cut.distance(Vec3::new(0.8, 0.0, 0.0)) > 0.0);
    assert!(cut.distance(Vec3::new(-0.4, 0.0, 0.0)) < 0.0);
}

/// Issue 20 item 8: a size limit raised by flag (`bake --max-samples
/// 99999999999`) let a bake ask for more memory than exists, and the
/// process aborted with an allocation failure. Now the allocation is
/// checked first and the error gives the bytes needed.
#[test]
fn a_bake_larger_than_memory_is_a_clean_error_with_the_bytes_needed() {
    let dims = [1 << 20, 1 << 20, 1 << 19];
    let limits = Limits { max_samples: usize::MAX };
    let bounds = Aabb::symmetric(Vec3::ONE);
    let e = spheretrace_field::bake_fn(|_| 0.0, bounds, dims, &limits, &no_progress).unwrap_err();
    assert!(matches!(e, FieldError::OutOfMemory { bytes, .. } if bytes == 4u128 << 59), "{e}");
    let text = e.to_string();
    assert!(text.contains("not enough memory") && text.contains(&(4u128 << 59).to_string()), "{text}");
}
