//! Sampled grids: layout, interpolation accuracy and convergence, the
//! bound outside the box, Lipschitz figures, gradients, ray roots, CSG.

mod common;

use common::*;
use glam::Vec3;
use spheretrace_core::{sphere, Aabb, Exactness, Grid, Shape};

fn cube(h: f32) -> Aabb {
    Aabb::symmetric(Vec3::splat(h))
}

#[test]
fn sample_positions_follow_the_corner_convention() {
    let b = Aabb::new(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(3.0, 1.0, 4.0));
    let dims = [5, 3, 9];
    // Value i + 10 j + 100 k at sample (i, j, k), stored [z][y][x].
    let grid = Grid::from_fn(dims, b, |p| {
        let u = (p - b.min) / b.size() * Vec3::new(4.0, 2.0, 8.0);
        u.x + 10.0 * u.y + 100.0 * u.z
    })
    .unwrap();
    for (i, j, k) in [(0, 0, 0), (4, 0, 0), (0, 2, 0), (0, 0, 8), (3, 1, 5), (4, 2, 8)] {
        let want = (i + 10 * j + 100 * k) as f32;
        assert!((grid.sample(i, j, k) - want).abs() < 1e-3);
        assert_eq!(grid.samples()[i + 5 * (j + 3 * k)], grid.sample(i, j, k));
        let p = grid.sample_position(i, j, k);
        let expect = b.min + Vec3::new(i as f32 / 4.0, j as f32 / 2.0, k as f32 / 8.0) * b.size();
        assert!((p - expect).length() < 1e-6, "{p} vs {expect}");
        assert!((grid.distance(p) - want).abs() < 1e-3);
    }
    assert_eq!(grid.sample_position(0, 0, 0), b.min);
    assert_eq!(grid.sample_position(4, 2, 8), b.max);
    assert!((grid.spacing() - Vec3::new(1.0, 0.5, 0.25)).length() < 1e-6);
}

/// Largest |grid − sphere| over points of the shell 0.5 <= |p| <= 1.5.
fn sphere_error(n: usize, rng: &mut Rng) -> f32 {
    let s = sphere(1.0);
    let grid = s.bake(cube(2.0), [n; 3]).unwrap();
    let mut worst = 0.0f32;
    for _ in 0..4000 {
        let p = rng.unit() * rng.range(0.5, 1.5);
        worst = worst.max((grid.distance(p) - s.distance(p)).abs());
    }
    worst
}

#[test]
fn sphere_grid_converges_quadratically() {
    let mut rng = Rng::new(5);
    let errs: Vec<f32> = [17, 33, 65].iter().map(|&n| sphere_error(n, &mut rng)).collect();
    // Trilinear error <= h²/8 · Σ|∂²f/∂x_i²| <= h²/8 · 2/|p|: h = 0.25 at 17.
    assert!(errs[0] < 0.25f32.powi(2) / 8.0 * 2.0 / 0.5, "{errs:?}");
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!((3.0..5.5).contains(&ratio), "error should shrink ~4x per doubling: {errs:?}");
    }
}

#[test]
fn outside_the_box_is_lipschitz_and_a_bound() {
    // A sphere grid clipped tightly: many rays start outside the box.
    let s = sphere(1.0);
    let grid = s.bake(cube(1.25), [41; 3]).unwrap();
    let l = grid.lipschitz();
    let g = Shape::grid(grid.clone());
    assert_eq!(g.lipschitz(), l);
    let mut rng = Rng::new(9);
    for _ in 0..20000 {
        let p = rng.vec3(-4.0, 4.0);
        let q = p + rng.unit() * rng.range(0.0, 2.0);
        let (dp, dq) = (grid.distance(p), grid.distance(q));
        assert!((dp - dq).abs() <= l * (p - q).length() * 1.0001 + 1e-5, "not L-Lipschitz at {p} {q}");
        // D / L never exceeds the distance to the (interpolated) sphere.
        if !cube(1.25).contains(p) {
            assert!(dp / l <= s.distance(p) + 2e-3, "overshoot at {p}: {} > {}", dp / l, s.distance(p));
        }
    }
    // The naive continuation d + v overshoots along a box diagonal.
    let p = Vec3::new(1.25, 1.25, 0.0) + Vec3::new(1.0, 0.0, 0.0);
    let q = cube(1.25).clamp(p);
    let naive = (p - q).length() + grid.interpolate(q);
    assert!(naive > s.distance(p) * 1.05, "d + v is not a bound: {naive} vs {}", s.distance(p));
}

#[test]
fn a_solid_cut_by_the_box_stays_lipschitz_outside() {
    // The sphere pokes out of the box: boundary samples are negative, the
    // continuation extends the cut faces and needs the larger constant.
    let s = sphere(1.0);
    let grid = s.bake(cube(0.8), [33; 3]).unwrap();
    assert!(grid.boundary_min() < 0.0);
    let m = grid.field_lipschitz();
    assert!((m - 1f32.hypot(grid.lipschitz())).abs() < 1e-6);
    let g = Shape::grid(grid.clone());
    assert_eq!(g.lipschitz(), m);
    assert!(g.bounds().contains(Vec3::new(0.85, 0.0, 0.0)), "{:?}", g.bounds());
    let mut rng = Rng::new(12);
    for _ in 0..20000 {
        let p = rng.vec3(-3.0, 3.0);
        let q = p + rng.unit() * rng.range(0.0, 1.0);
        let (dp, dq) = (grid.distance(p), grid.distance(q));
        assert!((dp - dq).abs() <= m * (p - q).length() * 1.0001 + 1e-5, "not M-Lipschitz at {p} {q}");
        assert!(g.bounds().contains(p) || dp > 0.0, "solid outside the node's bounds at {p}");
    }
}

#[test]
fn lipschitz_figures() {
    let s = sphere(1.0);
    let grid = s.bake(cube(1.5), [33; 3]).unwrap();
    let e = grid.lipschitz_estimate();
    // Samples of a distance are 1-Lipschitz; the interpolant reaches up to
    // √3 at the kink in the centre.
    assert!(e.samples <= 1.0 + 1e-4 && e.samples > 0.95, "{e:?}");
    assert!(e.trilinear >= e.samples && e.trilinear <= 3f32.sqrt() * e.samples + 1e-4, "{e:?}");
    assert_eq!(grid.lipschitz(), e.trilinear);
    // The fast per-sample route gives the same number, on any field.
    let mut rng = Rng::new(21);
    let noisy = Grid::from_fn([9, 7, 11], cube(1.0), |_| rng.range(-1.0, 1.0)).unwrap();
    assert_eq!(noisy.lipschitz_trilinear(), noisy.lipschitz_estimate().trilinear);
    let slabs = (0..11).map(|k| noisy.lipschitz_trilinear_slab(k..k + 1)).fold(0.0, f32::max);
    assert_eq!(slabs, noisy.lipschitz_trilinear());
    // Slabs combine to the whole.
    let slabs = (0..32).map(|k| grid.lipschitz_estimate_slab(k..k + 1)).fold(e, |a, b| a.max(b));
    assert_eq!(slabs, e);
    // A scaled field scales its constants, and the node reports them.
    let scaled = Grid::from_fn([33; 3], cube(1.5), |p| 3.0 * s.distance(p)).unwrap();
    let e3 = scaled.lipschitz_estimate();
    assert!((e3.samples - 3.0 * e.samples).abs() < 1e-3 && (e3.trilinear - 3.0 * e.trilinear).abs() < 1e-3);
    let node = Shape::grid(scaled);
    assert_eq!(node.exactness(), Exactness::Lipschitz);
    assert!((node.lipschitz() - e3.trilinear).abs() < 1e-6);
    // The constant is never exceeded (sampled), and is reached next to the
    // centre sample, where the one-sided differences are (1, 1, 1).
    let mut rng = Rng::new(3);
    for _ in 0..20000 {
        let p = rng.vec3(-1.5, 1.5);
        assert!(grid.gradient(p).length() <= e.trilinear * 1.0001);
    }
    let at_kink = grid.gradient(Vec3::splat(1e-5)).length();
    assert!((at_kink - e.trilinear).abs() < 1e-3, "{at_kink} vs {e:?}");
}

#[test]
fn gradients_analytic_and_smooth() {
    let s = sphere(1.0);
    let grid = s.bake(cube(1.5), [25; 3]).unwrap();
    let mut rng = Rng::new(4);
    for _ in 0..500 {
        let p = rng.unit() * rng.range(0.6, 2.5);
        // The analytic gradient matches central differences of distance()
        // away from cell faces, where its normal component jumps.
        let u = (p - grid.bounds().min) / grid.spacing();
        if (u - u.round()).abs().min_element() < 0.01 {
            continue;
        }
        let fd = Shape::grid(grid.clone()).gradient_central(p, 1e-4);
        let g = grid.gradient(p);
        assert!((fd - g).length() < 2e-2 * g.length().max(1.0), "{p}: {fd} vs {g}");
        // The smooth normal points like the analytic sphere's.
        let n = grid.normal(p);
        if p.length() < 1.5 {
            assert!(n.dot(p.normalize()) > 0.995, "{p}: {n}");
        }
    }
    // Across a cell face the analytic gradient jumps, the smooth one not.
    let h = grid.spacing().x;
    let face = grid.bounds().min.x + 16.0 * h;
    let (a, b) = (Vec3::new(face - 1e-4, 0.33, 0.41), Vec3::new(face + 1e-4, 0.33, 0.41));
    let jump = (grid.gradient(a) - grid.gradient(b)).length();
    let smooth = (grid.smooth_gradient(a) - grid.smooth_gradient(b)).length();
    assert!(smooth < 1e-3 && smooth < jump, "smooth {smooth}, analytic {jump}");
}

#[test]
fn ray_root_finds_the_trilinear_zero() {
    let s = sphere(1.0);
    let grid = s.bake(cube(1.5), [33; 3]).unwrap();
    let mut rng = Rng::new(8);
    for _ in 0..200 {
        let o = rng.unit() * 3.0;
        let target = rng.unit() * 0.5;
        let dir = (target - o).normalize();
        let t = grid.ray_root(o, dir, 0.0, 10.0).expect("ray aimed inside hits");
        let p = o + dir * t;
        assert!(grid.interpolate(p).abs() < 1e-5, "value at root {}", grid.interpolate(p));
        // The root lies on the trilinear surface, within interpolation
        // error of the sphere.
        assert!((p.length() - 1.0).abs() < 5e-3, "{p}");
        // Nothing before it: the field is positive along the way.
        for i in 0..50 {
            let u = t * i as f32 / 50.0;
            assert!(grid.distance(o + dir * u) > 0.0);
        }
    }
    assert!(grid.ray_root(Vec3::new(0.0, 3.0, -5.0), Vec3::Z, 0.0, 10.0).is_none());
}

#[test]
fn grid_in_csg_with_analytic_shapes() {
    let s = sphere(1.0);
    let grid = Shape::grid(s.bake(cube(1.5), [33; 3]).unwrap());
    let other = sphere(0.5).translate(2.0, 0.0, 0.0);
    let u = grid.union(&other);
    let mut rng = Rng::new(2);
    for _ in 0..1000 {
        let p = rng.vec3(-1.4, 1.4);
        assert_eq!(u.distance(p), grid.distance(p).min(other.distance(p)));
    }
    assert!(u.distance(Vec3::new(2.0, 0.0, 0.0)) < -0.49);
    assert!(u.distance(Vec3::ZERO) < -0.99);
    let moved = grid.translate(0.0, 5.0, 0.0).scale(2.0);
    assert!((moved.distance(Vec3::new(0.0, 10.0, 0.0)) + 2.0).abs() < 0.01);
    assert!(moved.bounds().contains(Vec3::new(0.0, 10.0, 0.0)));
    let cut = grid.difference(&sphere(1.0).translate(1.0, 0.0, 0.0));
    assert!(cut.distance(Vec3::new(0.9, 0.0, 0.0)) > 0.0);
    assert!(cut.distance(Vec3::new(-0.9, 0.0, 0.0)) < 0.0);
}
