//! Transforms: direction of every rotation, chained order, exactness of
//! rigid maps and uniform scales, and the bound for non-uniform maps.

mod common;

use common::*;
use glam::{Affine3A, Mat3, Vec3};
use spheretrace_core::transform::smallest_singular_value;
use spheretrace_core::{cuboid, sphere, Exactness, Shape};

/// The centre of a small sphere after transforms: the point where the field
/// is lowest, found from the field itself (the sphere's distance is
/// `|p - c| - r`, so the gradient at any point points away from c).
fn centre_of(s: &Shape) -> Vec3 {
    // D(p) = |p - c| - r  =>  c = p - (D(p) + r)·∇D(p).
    // Two rounds: the second starts close to the centre, where f32
    // differences are accurate.
    let r = 0.25;
    let mut p = Vec3::new(0.3, -0.2, 0.1);
    for _ in 0..2 {
        let g = s.gradient_central(p, 1e-3).normalize();
        let c = p - (s.distance(p) + r) * g;
        p = c + Vec3::new(0.3, 0.2, 0.1);
    }
    p - Vec3::new(0.3, 0.2, 0.1)
}

fn ball_at(c: Vec3) -> Shape {
    sphere(0.25).translate(c.x, c.y, c.z)
}

#[test]
fn rotate_z_90_takes_x_to_y() {
    let s = ball_at(Vec3::X * 2.0).rotate_z(90.0);
    assert_vec_close(centre_of(&s), Vec3::Y * 2.0, 1e-4, "rotate_z(90) of +x");
    assert!(s.distance(Vec3::Y * 2.0) < -0.24);
    assert!(s.distance(-Vec3::Y * 2.0) > 3.0);
}

#[test]
fn rotate_x_90_takes_y_to_z() {
    let s = ball_at(Vec3::Y * 2.0).rotate_x(90.0);
    assert_vec_close(centre_of(&s), Vec3::Z * 2.0, 1e-4, "rotate_x(90) of +y");
}

#[test]
fn rotate_y_90_takes_z_to_x() {
    let s = ball_at(Vec3::Z * 2.0).rotate_y(90.0);
    assert_vec_close(centre_of(&s), Vec3::X * 2.0, 1e-4, "rotate_y(90) of +z");
}

#[test]
fn rotations_are_counter_clockwise_for_small_angles() {
    // 30° about z moves +x toward +y, not -y.
    let c = centre_of(&ball_at(Vec3::X * 2.0).rotate_z(30.0));
    let a = 30f32.to_radians();
    assert_vec_close(c, Vec3::new(2.0 * a.cos(), 2.0 * a.sin(), 0.0), 1e-4, "rotate_z(30)");
    let c = centre_of(&ball_at(Vec3::Y * 2.0).rotate_x(30.0));
    assert_vec_close(c, Vec3::new(0.0, 2.0 * a.cos(), 2.0 * a.sin()), 1e-4, "rotate_x(30)");
    let c = centre_of(&ball_at(Vec3::Z * 2.0).rotate_y(30.0));
    assert_vec_close(c, Vec3::new(2.0 * a.sin(), 0.0, 2.0 * a.cos()), 1e-4, "rotate_y(30)");
}

#[test]
fn chained_rotations_apply_in_reading_order() {
    // rotate_y(90) then rotate_x(90): +x -> -z -> +y.
    let c = centre_of(&ball_at(Vec3::X * 2.0).rotate_y(90.0).rotate_x(90.0));
    assert_vec_close(c, Vec3::Y * 2.0, 1e-4, "y then x");
    // The other order: +x -> +x (about x) -> -z (about y).
    let c = centre_of(&ball_at(Vec3::X * 2.0).rotate_x(90.0).rotate_y(90.0));
    assert_vec_close(c, -Vec3::Z * 2.0, 1e-4, "x then y");
    // General angles against matrices built independently.
    let c0 = Vec3::new(1.0, 0.5, -0.3);
    let c = centre_of(&ball_at(c0).rotate_y(30.0).rotate_x(20.0));
    let expected = Mat3::from_rotation_x(20f32.to_radians()) * (Mat3::from_rotation_y(30f32.to_radians()) * c0);
    assert_vec_close(c, expected, 1e-4, "rotate_y(30).rotate_x(20)");
}

#[test]
fn translate_then_rotate_differs_from_rotate_then_translate() {
    let a = centre_of(&sphere(0.25).translate(2.0, 0.0, 0.0).rotate_z(90.0));
    let b = centre_of(&sphere(0.25).rotate_z(90.0).translate(2.0, 0.0, 0.0));
    assert_vec_close(a, Vec3::new(0.0, 2.0, 0.0), 1e-4, "translate then rotate");
    assert_vec_close(b, Vec3::new(2.0, 0.0, 0.0), 1e-4, "rotate then translate");
}

#[test]
fn rotate_about_axis_matches_axis_rotations() {
    let mut rng = Rng::new(7);
    let s = cuboid(Vec3::new(1.0, 0.4, 0.2)).translate(0.3, 0.2, 0.1);
    let pairs = [(Vec3::X, s.rotate_x(37.0)), (Vec3::Y, s.rotate_y(37.0)), (Vec3::Z, s.rotate_z(37.0))];
    for (axis, reference) in pairs {
        let r = s.rotate(axis * 3.0, 37.0);
        for _ in 0..200 {
            let p = rng.vec3(-2.0, 2.0);
            assert_close(r.distance(p), reference.distance(p), 1e-5, "rotate(axis) vs rotate_axis");
        }
    }
    // Rodrigues about a diagonal: a point on the axis stays put, and a
    // rotation by 120° about (1,1,1) permutes the axes x -> y -> z.
    let c = centre_of(&ball_at(Vec3::X * 2.0).rotate(Vec3::ONE, 120.0));
    assert_vec_close(c, Vec3::Y * 2.0, 1e-4, "120° about (1,1,1)");
}

#[test]
fn rotation_is_exact_and_preserves_distances() {
    let mut rng = Rng::new(1);
    let b = cuboid(Vec3::new(1.0, 0.5, 0.25));
    let r = b.rotate_y(33.0).rotate_z(-71.0);
    assert_eq!(r.exactness(), Exactness::Exact);
    let m = Mat3::from_rotation_z((-71f32).to_radians()) * Mat3::from_rotation_y(33f32.to_radians());
    for _ in 0..1000 {
        let p = rng.vec3(-3.0, 3.0);
        // Independent: evaluate the box at the inverse-rotated point.
        assert_close(r.distance(p), b.distance(m.transpose() * p), 1e-5, "rotated box");
    }
}

#[test]
fn uniform_scale_stays_exact() {
    let s = sphere(1.0).scale(2.5);
    assert_eq!(s.exactness(), Exactness::Exact);
    assert_close(s.distance(Vec3::new(5.0, 0.0, 0.0)), 2.5, 1e-6, "scaled sphere outside");
    assert_close(s.distance(Vec3::ZERO), -2.5, 1e-6, "scaled sphere centre");
    let small = cuboid(Vec3::ONE).scale(0.5);
    assert_close(small.distance(Vec3::new(2.0, 0.0, 0.0)), 1.5, 1e-6, "scaled box");
    // Negative factors mirror and stay exact.
    let m = sphere(0.25).translate(1.0, 0.0, 0.0).scale(-2.0);
    assert_close(m.distance(Vec3::new(-2.0, 0.0, 0.0)), -0.5, 1e-5, "negative scale");
}

#[test]
fn non_uniform_scale_is_a_bound() {
    // sphere(1) scaled by (2, 1, 1): an ellipsoid with semi-axes 2, 1, 1.
    let e = sphere(1.0).scale_xyz(Vec3::new(2.0, 1.0, 1.0));
    assert_eq!(e.exactness(), Exactness::Bound);
    assert!(e.lipschitz() <= 1.0 + 1e-6);
    // True distance by brute force over a dense sampling of the surface.
    let mut surface = Vec::new();
    let n = 400;
    for i in 0..=n {
        let th = std::f32::consts::PI * i as f32 / n as f32;
        for j in 0..(2 * n) {
            let ph = std::f32::consts::PI * j as f32 / n as f32;
            surface.push(Vec3::new(2.0 * th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()));
        }
    }
    let mut rng = Rng::new(3);
    for _ in 0..200 {
        let p = rng.vec3(-3.5, 3.5);
        let truth = surface.iter().map(|q| (p - *q).length()).fold(f32::INFINITY, f32::min);
        let inside = (p.x / 2.0).powi(2) + p.y * p.y + p.z * p.z < 1.0;
        let d = e.distance(p);
        assert_eq!(d < 0.0, inside, "sign at {p}");
        assert!(d.abs() <= truth + 0.02, "bound violated at {p}: {d} > {truth}");
    }
}

#[test]
fn general_affine_bound_and_singular_matrices() {
    let shear = Affine3A::from_cols_array(&[1.0, 0.0, 0.0, 0.8, 1.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 0.0]);
    let s = cuboid(Vec3::splat(0.5)).transform(shear);
    assert_eq!(s.exactness(), Exactness::Bound);
    let mut rng = Rng::new(9);
    // Lipschitz <= 1 after the singular-value correction.
    for _ in 0..2000 {
        let p = rng.vec3(-2.0, 2.0);
        let q = p + rng.unit() * rng.range(0.0, 0.5);
        assert!((s.distance(p) - s.distance(q)).abs() <= (p - q).length() * (1.0 + 1e-4) + 1e-6);
    }
    // A rigid matrix given as a matrix stays exact.
    let rigid = Affine3A::from_rotation_translation(glam::Quat::from_rotation_y(0.3), Vec3::X);
    assert_eq!(sphere(1.0).transform(rigid).exactness(), Exactness::Exact);
    // A singular matrix gives empty space instead of NaNs.
    let flat = Affine3A::from_scale(Vec3::new(1.0, 0.0, 1.0));
    let e = sphere(1.0).transform(flat);
    assert_eq!(e.distance(Vec3::ZERO), f32::INFINITY);
}

#[test]
fn smallest_singular_value_matches_known_matrices() {
    let r = Mat3::from_rotation_x(0.4) * Mat3::from_rotation_z(1.1);
    let m = r * Mat3::from_diagonal(Vec3::new(3.0, 2.0, 0.5)) * Mat3::from_rotation_y(0.7);
    assert_close(smallest_singular_value(m), 0.5, 1e-4, "rotated diagonal");
    assert_close(smallest_singular_value(Mat3::IDENTITY), 1.0, 1e-6, "identity");
    assert_close(smallest_singular_value(Mat3::from_diagonal(Vec3::new(2.0, 2.0, 2.0))), 2.0, 1e-6, "uniform");
    // Shear [[1, 1], [0, 1]]: singular values (sqrt(5) ± 1)/2.
    let shear = Mat3::from_cols(Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Z);
    assert_close(smallest_singular_value(shear), (5f32.sqrt() - 1.0) / 2.0, 1e-4, "shear");
}

#[test]
fn chains_of_transforms_fold_into_one_node() {
    let s = sphere(1.0).translate(1.0, 0.0, 0.0).rotate_z(10.0).scale(2.0).rotate_x(5.0);
    assert_eq!(s.node_count(), 2);
    let expected = {
        let m = Mat3::from_rotation_x(5f32.to_radians()) * 2.0 * Mat3::from_rotation_z(10f32.to_radians());
        m * Vec3::X
    };
    assert_vec_close(
        centre_of(&sphere(0.125).translate(1.0, 0.0, 0.0).rotate_z(10.0).scale(2.0).rotate_x(5.0)),
        expected,
        1e-3,
        "folded chain",
    );
}

#[test]
fn transformed_bounds_contain_the_solid() {
    let mut rng = Rng::new(11);
    let s = cuboid(Vec3::new(1.0, 0.2, 0.3)).rotate_z(30.0).rotate_y(45.0).translate(1.0, 2.0, 3.0);
    let b = s.bounds();
    for _ in 0..5000 {
        let p = rng.vec3(-1.0, 5.0);
        if s.distance(p) <= 0.0 {
            assert!(b.pad(1e-4).contains(p), "{p} outside bounds {b:?}");
        }
    }
}

/// Issue 20 item 12: `scale()` below about 1e-4 or above about 7e12 used to
/// delete the shape (an absolute determinant threshold); a uniform scale
/// of any normal size keeps the shape, exactly scaled.
#[test]
fn tiny_and_huge_uniform_scales_keep_the_shape() {
    for s in [1e-5f32, 1e-8, 1e-12, 1e-20, 1e13, 1e20] {
        let t = sphere(1.0).try_transform(Affine3A::from_scale(Vec3::splat(s))).unwrap_or_else(|e| panic!("{s}: {e}"));
        // Inside at the centre, on the surface at distance s.
        let inside = t.distance(Vec3::ZERO);
        assert!(inside < 0.0 && (inside + s).abs() <= 1e-5 * s, "scale {s}: D(0) = {inside}");
        let at = t.distance(Vec3::new(2.0 * s, 0.0, 0.0));
        assert!((at - s).abs() <= 1e-5 * s, "scale {s}: D(2s, 0, 0) = {at}");
        assert_eq!(sphere(1.0).scale(s).distance(Vec3::ZERO), inside, "scale() and try_transform agree at {s}");
        let b = t.bounds();
        assert!((b.max.x - s).abs() <= 1e-5 * s && (b.min.x + s).abs() <= 1e-5 * s, "scale {s}: bounds {b:?}");
    }
}

/// A map that flattens space relative to its own scale is refused with the
/// reason; `transform()` then gives empty space.
#[test]
fn singular_transforms_are_refused_with_their_stretches() {
    use spheretrace_core::TransformError;
    let thin = Affine3A::from_scale(Vec3::new(1.0, 1e-7, 1.0));
    let e = sphere(1.0).try_transform(thin).unwrap_err();
    assert!(matches!(e, TransformError::Singular { .. }), "{e:?}");
    assert!(e.to_string().contains("nearly singular"), "{e}");
    let flat = Affine3A::from_scale(Vec3::new(1.0, 0.0, 1.0));
    assert!(sphere(1.0).try_transform(flat).unwrap_err().to_string().contains("singular"));
    let nan = Affine3A::from_translation(Vec3::new(f32::NAN, 0.0, 0.0));
    assert_eq!(sphere(1.0).try_transform(nan).unwrap_err(), TransformError::NotFinite);
    // Two scales that are each fine but together leave f32.
    let big = Affine3A::from_scale(Vec3::splat(1e30));
    let e = sphere(1.0).scale(1e30).try_transform(big).unwrap_err();
    assert!(matches!(e, TransformError::OutOfRange { .. }), "{e:?}");
    // A thin but well-conditioned flattening is still accepted.
    assert!(sphere(1.0).try_transform(Affine3A::from_scale(Vec3::new(1.0, 1e-3, 1.0))).is_ok());
}
