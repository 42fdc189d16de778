//! Union, intersection, difference, smooth and chamfer blends, and
//! materials carried through them.

mod common;

use common::*;
use glam::Vec3;
use spheretrace_core::{cuboid, difference, intersection, sphere, union, Exactness, Material};

#[test]
fn n_ary_union_and_intersection_are_min_and_max() {
    let mut rng = Rng::new(21);
    let parts: Vec<_> =
        (0..5).map(|i| sphere(0.3 + 0.1 * i as f32).translate(i as f32 - 2.0, 0.2 * i as f32, 0.0)).collect();
    let u = union(parts.clone());
    let n = intersection(parts.clone());
    for _ in 0..1000 {
        let p = rng.vec3(-3.0, 3.0);
        let ds: Vec<f32> = parts.iter().map(|s| s.distance(p)).collect();
        assert_eq!(u.distance(p), ds.iter().cloned().fold(f32::INFINITY, f32::min));
        assert_eq!(n.distance(p), ds.iter().cloned().fold(f32::NEG_INFINITY, f32::max));
    }
    // Operators build the same trees and flatten nested unions.
    let abc = &(&parts[0] | &parts[1]) | &parts[2];
    assert_eq!(abc.children().len(), 3);
    assert_eq!(union(Vec::new()).distance(Vec3::ZERO), f32::INFINITY);
    assert_eq!(intersection(Vec::new()).distance(Vec3::ZERO), f32::INFINITY);
}

#[test]
fn difference_removes_the_second_shape() {
    let d = cuboid(Vec3::ONE) - sphere(1.2);
    assert!(d.distance(Vec3::ZERO) > 0.0, "centre is carved out");
    assert!(d.distance(Vec3::splat(0.95)) < 0.0, "corners remain");
    let e = difference(&cuboid(Vec3::ONE), &sphere(1.2));
    let mut rng = Rng::new(5);
    for _ in 0..500 {
        let p = rng.vec3(-2.0, 2.0);
        let expected = cuboid(Vec3::ONE).distance(p).max(-sphere(1.2).distance(p));
        assert_eq!(e.distance(p), expected);
    }
    assert_eq!(d.exactness(), Exactness::Bound);
}

#[test]
fn smooth_union_is_within_k_over_4_of_min_and_below_it() {
    let a = sphere(1.0).translate(-0.8, 0.0, 0.0);
    let b = cuboid(Vec3::splat(0.6)).translate(0.8, 0.0, 0.0);
    let k = 0.5;
    let s = a.smooth_union(&b, k);
    let mut rng = Rng::new(2);
    for _ in 0..2000 {
        let p = rng.vec3(-3.0, 3.0);
        let m = a.distance(p).min(b.distance(p));
        let v = s.distance(p);
        assert!(v <= m + 1e-6 && v >= m - k / 4.0 - 1e-6, "smin out of range at {p}");
        // Far from the seam (|da - db| >= k) it equals the sharp union.
        if (a.distance(p) - b.distance(p)).abs() >= k {
            assert_close(v, m, 1e-6, "smin away from the seam");
        }
    }
    // Intersection and difference mirror it.
    let si = a.smooth_intersection(&b, k);
    let sd = a.smooth_difference(&b, k);
    for _ in 0..1000 {
        let p = rng.vec3(-3.0, 3.0);
        let (da, db) = (a.distance(p), b.distance(p));
        assert!(si.distance(p) >= da.max(db) - 1e-6 && si.distance(p) <= da.max(db) + k / 4.0 + 1e-6);
        assert!(sd.distance(p) >= da.max(-db) - 1e-6 && sd.distance(p) <= da.max(-db) + k / 4.0 + 1e-6);
    }
    // k = 0 is the sharp union.
    assert_eq!(a.smooth_union(&b, 0.0).node_count(), union([a.clone(), b.clone()]).node_count());
}

#[test]
fn chamfer_union_cuts_a_45_degree_bevel() {
    // Two half-spaces x <= 0 and y <= 0 meeting at the z axis: the union is
    // everything but the quadrant x > 0, y > 0... use two boxes instead.
    let a = cuboid(Vec3::new(1.0, 0.2, 1.0));
    let b = cuboid(Vec3::new(0.2, 1.0, 1.0));
    let c = a.chamfer_union(&b, 0.3);
    // On the diagonal of the inner corner at (0.2, 0.2), the bevel moves the
    // surface outward: the point (0.3, 0.3, 0) is inside the chamfer.
    assert!(c.distance(Vec3::new(0.3, 0.3, 0.0)) < 0.0);
    assert!(a.union(&b).distance(Vec3::new(0.3, 0.3, 0.0)) > 0.0);
    // Far from the corner it is the plain union.
    assert_close(c.distance(Vec3::new(0.9, 0.5, 0.0)), 0.3, 1e-5, "chamfer far");
}

#[test]
fn materials_follow_the_deciding_surface() {
    let red = Vec3::new(1.0, 0.0, 0.0);
    let blue = Vec3::new(0.0, 0.0, 1.0);
    let a = sphere(1.0).translate(-1.5, 0.0, 0.0).color(1.0, 0.0, 0.0);
    let b = sphere(1.0).translate(1.5, 0.0, 0.0).color(0.0, 0.0, 1.0);
    let u = &a | &b;
    assert_eq!(u.material_at(Vec3::new(-1.5, 1.0, 0.0)).color, red);
    assert_eq!(u.material_at(Vec3::new(1.5, 1.0, 0.0)).color, blue);
    // Intersection: the farther surface decides.
    let big = cuboid(Vec3::ONE).color(1.0, 0.0, 0.0);
    let ball = sphere(1.2).color(0.0, 0.0, 1.0);
    let i = &big & &ball;
    assert_eq!(i.material_at(Vec3::new(1.0, 0.0, 0.0)).color, red, "box face");
    assert_eq!(i.material_at(Vec3::new(0.85, 0.85, 0.0)).color, blue, "sphere face");
    // Difference: the cut face takes the cutter's material when it has one.
    let d = &big - &sphere(1.2).color(0.0, 0.0, 1.0);
    assert_eq!(d.material_at(Vec3::splat(0.7)).color, blue, "cut face");
    assert_eq!(d.material_at(Vec3::new(1.0, 0.99, 0.99)).color, red, "outer face");
    let plain_cut = &big - &sphere(1.2);
    assert_eq!(plain_cut.material_at(Vec3::splat(0.7)).color, red, "untagged cutter keeps a's");
    // Untagged shapes give the default; inner tags win.
    assert_eq!(sphere(1.0).material_at(Vec3::X), Material::DEFAULT);
    let inner = sphere(1.0).color(1.0, 0.0, 0.0).color(0.0, 0.0, 1.0);
    assert_eq!(inner.material_at(Vec3::X).color, red);
    // Smooth blends mix the colours on the seam.
    let s = a.smooth_union(&b, 2.0);
    let mid = s.material_at(Vec3::new(0.0, 0.0, 0.0)).color;
    assert!((mid - Vec3::new(0.5, 0.0, 0.5)).length() < 1e-5, "seam colour {mid}");
}
