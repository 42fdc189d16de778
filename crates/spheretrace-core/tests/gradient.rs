//! `Shape::gradient`: the chain rule through the tree agrees with central
//! differences where the field is smooth, and stays smooth across grid
//! cells where central differences of the trilinear field do not.

mod common;

use common::*;
use glam::{Vec3, Vec3Swizzles};
use spheretrace_core::grid::Grid;
use spheretrace_core::{cuboid, sphere, torus, Pattern, Shape};

fn agree(s: &Shape, p: Vec3, tol: f32) {
    let g = s.gradient(p, 1e-3);
    let c = s.gradient_central(p, 1e-3);
    assert!((g - c).length() <= tol, "gradient {g} vs central {c} at {p} for {s:?}");
}

#[test]
fn matches_central_differences_where_smooth() {
    let mut rng = Rng::new(5);
    let shapes = [
        sphere(1.0).translate(0.3, 0.0, 0.0).rotate_z(30.0).scale(1.5),
        sphere(1.0).scale_xyz(Vec3::new(2.0, 1.0, 0.5)).rotate_x(20.0),
        torus(1.0, 0.3).rotate(Vec3::new(1.0, 2.0, 3.0), 50.0).round(0.1),
        sphere(0.8).translate(-0.5, 0.0, 0.0).smooth_union(&sphere(0.8).translate(0.5, 0.0, 0.0), 0.5),
        sphere(1.0).smooth_difference(&sphere(0.6).translate(0.8, 0.0, 0.0), 0.3),
        sphere(1.0).onion(0.1),
        sphere(1.0).displace(Pattern::Sines, 0.05, 4.0),
        cuboid(Vec3::new(1.0, 0.2, 0.3)).twist(0.5),
    ];
    for s in &shapes {
        let mut n = 0;
        while n < 200 {
            let p = rng.vec3(-2.5, 2.5);
            // Away from the medial sets, where neither is defined.
            if s.distance(p).abs() < 0.05 || s.gradient_central(p, 1e-3).length() < 0.5 {
                continue;
            }
            let c1 = s.gradient_central(p, 1e-3);
            let c2 = s.gradient_central(p + Vec3::splat(0.02), 1e-3);
            if (c1 - c2).length() > 0.2 {
                continue;
            }
            agree(s, p, 2e-2);
            n += 1;
        }
    }
}

#[test]
fn csg_takes_the_deciding_surface() {
    let a = cuboid(Vec3::ONE);
    let b = sphere(1.2);
    // On the box face of the intersection the normal is the face normal.
    let i = &a & &b;
    assert_vec_close(i.gradient(Vec3::new(1.0, 0.1, 0.0), 1e-3), Vec3::X, 1e-3, "intersection box face");
    // On the carved face of a difference it points into the cutter.
    let d = &a - &b;
    let p = Vec3::splat(0.75);
    assert_vec_close(d.gradient(p, 1e-3), -p.normalize(), 1e-3, "difference cut face");
    // Unions take the nearest child, even exactly on a seam's side.
    let u = sphere(0.5).translate(-1.0, 0.0, 0.0) | sphere(0.5).translate(1.0, 0.0, 0.0);
    assert_vec_close(u.gradient(Vec3::new(1.0, 1.0, 0.0), 1e-3), Vec3::Y, 1e-3, "union");
}

#[test]
fn grid_normals_are_smooth_across_cells() {
    // A coarse sphere grid: trilinear central differences jump at cell
    // faces; the tree gradient (interpolated sample gradients) does not.
    let n = 17;
    let b = spheretrace_core::Aabb::symmetric(Vec3::splat(1.6));
    let g = Grid::from_fn([n, n, n], b, |p| p.length() - 1.0).unwrap();
    let s = Shape::grid(g).translate(0.2, 0.0, 0.0);
    let h = 3.2 / (n - 1) as f32;
    let mut worst_tree: f32 = 0.0;
    let mut worst_central: f32 = 0.0;
    for i in 0..200 {
        // Points just either side of the cell face x = face, on the surface.
        let face = -1.6 + h * (4 + i % 9) as f32;
        let ang = i as f32 * 0.37;
        let yz = glam::Vec2::new(ang.cos(), ang.sin()) * (1.0 - face * face).max(0.0).sqrt() * 0.99;
        let left = Vec3::new(face - 1e-4 + 0.2, yz.x, yz.y);
        let right = Vec3::new(face + 1e-4 + 0.2, yz.x, yz.y);
        let jump_tree = (s.normal_smooth(left, 1e-4) - s.normal_smooth(right, 1e-4)).length();
        let jump_central = (s.normal(left, 1e-4) - s.normal(right, 1e-4)).length();
        worst_tree = worst_tree.max(jump_tree);
        worst_central = worst_central.max(jump_central);
        // And it is close to the analytic normal.
        let analytic = (left - Vec3::new(0.2, 0.0, 0.0)).normalize();
        assert!((s.normal_smooth(left, 1e-4) - analytic).length() < 0.05, "{left}");
        let _ = left.yz();
    }
    assert!(worst_tree < 0.01, "tree gradient jumps by {worst_tree} across cells");
    assert!(worst_central > 10.0 * worst_tree, "central differences should show facets ({worst_central})");
}
