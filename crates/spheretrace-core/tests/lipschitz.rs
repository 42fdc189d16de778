//! Property tests over random trees: the declared Lipschitz bound holds,
//! exact trees have unit gradients, bounding boxes contain the solid, and
//! D/L never overshoots the surface along a ray.

mod common;

use common::*;
use glam::Vec3;
use spheretrace_core::{cuboid, plane, sphere, union, Exactness, Pattern, Shape};

fn leaf(rng: &mut Rng) -> Shape {
    let s = match rng.below(3) {
        0 => sphere(rng.range(0.2, 1.0)),
        1 => cuboid(rng.vec3(0.1, 0.8)),
        _ => cuboid(rng.vec3(0.1, 0.5)).round(0.1),
    };
    let c = rng.vec3(-1.0, 1.0);
    s.translate(c.x, c.y, c.z)
}

/// A random tree of every operator, `depth` levels deep.
fn tree(rng: &mut Rng, depth: u32) -> Shape {
    if depth == 0 {
        return leaf(rng);
    }
    let a = tree(rng, depth - 1);
    match rng.below(16) {
        0 => &a | &tree(rng, depth - 1),
        1 => &a & &tree(rng, depth - 1).round(0.5),
        2 => &a - &tree(rng, depth - 1),
        3 => a.smooth_union(&tree(rng, depth - 1), rng.range(0.05, 0.5)),
        4 => a.smooth_difference(&tree(rng, depth - 1), rng.range(0.05, 0.5)),
        5 => a.chamfer_union(&tree(rng, depth - 1), rng.range(0.05, 0.3)),
        6 => a.rotate(rng.unit(), rng.range(-180.0, 180.0)),
        7 => a.scale(rng.range(0.5, 2.0)),
        8 => a.scale_xyz(rng.vec3(0.5, 2.0)),
        9 => a.twist(rng.range(-1.5, 1.5)),
        10 => a.bend(rng.range(-0.5, 0.5)),
        11 => a.repeat(Vec3::new(3.0, 0.0, 0.0)),
        12 => a.mirror(true, false, true),
        13 => a.displace(if rng.below(2) == 0 { Pattern::Sines } else { Pattern::Waves }, 0.1, rng.range(1.0, 6.0)),
        14 => a.onion(0.1),
        _ => a.polar(5).elongate(Vec3::new(0.2, 0.0, 0.1)),
    }
}

#[test]
fn declared_lipschitz_bound_holds_on_random_trees() {
    let mut rng = Rng::new(100);
    for t in 0..300 {
        let s = tree(&mut rng, 1 + t % 3);
        let l = s.lipschitz();
        assert!(l.is_finite() && l >= 1.0);
        for _ in 0..200 {
            let p = rng.vec3(-4.0, 4.0);
            let q = p + rng.unit() * rng.range(1e-3, 1.0);
            let (dp, dq) = (s.distance(p), s.distance(q));
            if !(dp.is_finite() && dq.is_finite()) {
                continue;
            }
            let lhs = (dp - dq).abs();
            let rhs = l * (p - q).length();
            assert!(
                lhs <= rhs * (1.0 + 1e-3) + 1e-4,
                "tree {t}: |D(p)-D(q)| = {lhs} > L|p-q| = {rhs} at p={p} q={q} D(p)={dp} D(q)={dq}\n{s:?}"
            );
        }
    }
}

#[test]
fn stepping_by_d_over_l_never_crosses_the_surface() {
    // March a ray with D/L steps; a dense scan of the same ray finds the
    // first sign change, which the march must not pass.
    let mut rng = Rng::new(200);
    for t in 0..150 {
        let s = tree(&mut rng, 1 + t % 3);
        let l = s.lipschitz();
        for _ in 0..20 {
            let o = rng.unit() * 5.0;
            let d = (rng.vec3(-0.5, 0.5) - o).normalize();
            let mut first = f32::INFINITY;
            let n = 4000;
            for i in 0..=n {
                let x = 10.0 * i as f32 / n as f32;
                if s.distance(o + d * x) < 0.0 {
                    first = x;
                    break;
                }
            }
            let mut x = 0.0;
            for _ in 0..2000 {
                let v = s.distance(o + d * x);
                if v < 1e-4 || x > 10.0 {
                    break;
                }
                x += v / l;
            }
            assert!(x <= first + 10.0 / n as f32 + 1e-3, "tree {t}: march went to {x}, surface at {first}\n{s:?}");
        }
    }
}

#[test]
fn bounds_contain_the_solid_on_random_trees() {
    let mut rng = Rng::new(300);
    for t in 0..200 {
        let s = tree(&mut rng, 1 + t % 3);
        let b = s.bounds().pad(1e-3);
        for _ in 0..300 {
            let p = rng.vec3(-5.0, 5.0);
            if s.distance(p) <= 0.0 {
                assert!(b.contains(p), "tree {t}: {p} inside the solid but outside {b:?}\n{s:?}");
            }
        }
    }
}

#[test]
fn exact_trees_have_unit_gradients_outside() {
    let mut rng = Rng::new(400);
    let shapes = [
        sphere(1.0).translate(0.5, 0.0, 0.0).rotate_z(30.0).scale(1.5),
        cuboid(Vec3::new(1.0, 0.5, 0.2)).rotate(Vec3::new(1.0, 2.0, 3.0), 40.0).round(0.1),
        union([sphere(0.5).translate(1.0, 0.0, 0.0), sphere(0.5).translate(-1.0, 0.0, 0.0)]),
        plane(Vec3::new(1.0, 1.0, 0.0), 0.5),
    ];
    for s in shapes {
        assert_eq!(s.exactness(), Exactness::Exact, "{s:?}");
        let mut checked = 0;
        while checked < 300 {
            let p = rng.vec3(-3.0, 3.0);
            if s.distance(p) < 0.05 {
                continue;
            }
            let g = s.gradient_central(p, 1e-3).length();
            // The medial set between the two union members has |∇| < 1.
            if (g - 1.0).abs() > 1e-2 && p.x.abs() < 0.05 {
                continue;
            }
            assert!((g - 1.0).abs() < 1e-2, "|∇D| = {g} at {p} for {s:?}");
            let g4 = s.gradient_tetra(p, 1e-3).length();
            assert!((g4 - 1.0).abs() < 2e-2, "tetra |∇D| = {g4} at {p}");
            checked += 1;
        }
    }
}

#[test]
fn gradients_agree_with_the_analytic_normal() {
    let s = sphere(1.0);
    let p = Vec3::new(0.6, 0.8, 0.0) * 1.2;
    let n = p.normalize();
    assert_vec_close(s.gradient_central(p, 1e-3), n, 1e-3, "central");
    assert_vec_close(s.gradient_tetra(p, 1e-3), n, 1e-3, "tetrahedron");
    assert_vec_close(s.normal(p, 1e-3), n, 1e-3, "normal");
    let mut out = vec![0.0; 3];
    s.distance_batch(&[Vec3::ZERO, Vec3::X * 2.0, p], &mut out);
    assert_eq!(out[..2], [-1.0, 1.0]);
}

#[test]
fn interval_bounds_enclose_the_distance_on_random_trees() {
    let mut rng = Rng::new(300);
    let mut finite = 0;
    for t in 0..300 {
        let s = tree(&mut rng, 1 + t % 3);
        for _ in 0..20 {
            // Boxes from points to a few units wide, some of them flat
            // (the box of an axis-aligned ray segment).
            let c = rng.vec3(-3.0, 3.0);
            let mut h = rng.vec3(0.0, 1.5) * rng.f32();
            if rng.below(3) == 0 {
                h.x = 0.0;
                h.y = 0.0;
            }
            let (lo, hi) = s.interval(c - h, c + h);
            assert!(lo <= hi, "tree {t}: empty interval [{lo}, {hi}]");
            if lo.is_finite() {
                finite += 1;
            }
            for _ in 0..50 {
                let p = c + h * rng.vec3(-1.0, 1.0);
                let d = s.distance(p);
                let tol = 1e-4 * (1.0 + d.abs());
                assert!(
                    d >= lo - tol && d <= hi + tol,
                    "tree {t}: D({p}) = {d} outside [{lo}, {hi}] over the box {c} ± {h}\n{s:?}"
                );
            }
        }
    }
    assert!(finite > 5000, "only {finite} finite bounds");
}

#[test]
fn interval_bounds_are_tight_for_spheres_boxes_and_planes() {
    // Along a segment parallel to z, a translated sphere's lower bound is
    // its closest approach, and so on: tight rules, not Lipschitz ones.
    let s = sphere(0.5).translate(1.0, 2.0, 3.0);
    let (lo, hi) = s.interval(Vec3::new(1.3, 2.4, -5.0), Vec3::new(1.3, 2.4, 5.0));
    assert_close(lo, 0.0, 1e-6, "sphere: the segment touches it");
    assert_close(hi, Vec3::new(0.3, 0.4, 8.0).length() - 0.5, 1e-5, "sphere: farthest end");
    let (lo, _) = s.interval(Vec3::new(1.6, 2.8, -5.0), Vec3::new(1.6, 2.8, 5.0));
    assert_close(lo, 0.5, 1e-6, "sphere: passes at 1.0 from the centre");
    let b = cuboid(Vec3::new(1.0, 0.5, 0.25)).rotate_y(90.0);
    let (lo, hi) = b.interval(Vec3::new(2.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0));
    assert_close(lo, 1.75, 1e-5, "rotated box at a point");
    assert_close(hi, 1.75, 1e-5, "rotated box at a point");
    let p = plane(Vec3::Y, -1.0);
    let (lo, hi) = p.interval(Vec3::new(-1.0, 2.0, -1.0), Vec3::new(1.0, 3.0, 1.0));
    assert_close(lo, p.distance(Vec3::new(0.0, 2.0, 0.0)), 1e-6, "plane: lowest face");
    assert_close(hi, p.distance(Vec3::new(0.0, 3.0, 0.0)), 1e-6, "plane: highest face");
    // A union takes the least of its children.
    let u = union([s.clone(), sphere(0.25)]);
    let (lo, _) = u.interval(Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0));
    assert_close(lo, 0.75, 1e-6, "union");
}
