//! Domain operations: what each does to the field, checked against
//! independent constructions.

mod common;

use common::*;
use glam::Vec3;
use spheretrace_core::{cuboid, sphere, union, Exactness, Pattern, Shape};

fn capsule_x(p: Vec3, h: f32, r: f32) -> f32 {
    // Independent: distance to the segment [-h, h] on x, minus r.
    let q = Vec3::new(p.x.clamp(-h, h), 0.0, 0.0);
    (p - q).length() - r
}

#[test]
fn repeat_equals_the_union_of_copies() {
    let base = sphere(0.4).translate(0.3, 0.0, 0.0);
    let r = base.repeat(Vec3::new(2.0, 0.0, 1.5));
    let copies: Vec<Shape> = (-6..=6)
        .flat_map(|i| (-6..=6).map(move |k| (i, k)))
        .map(|(i, k)| base.translate(2.0 * i as f32, 0.0, 1.5 * k as f32))
        .collect();
    let u = union(copies);
    let mut rng = Rng::new(4);
    for _ in 0..1000 {
        let p = rng.vec3(-5.0, 5.0);
        let truth = u.distance(p);
        let d = r.distance(p);
        assert!(d <= truth + 1e-5, "repeat overestimates at {p}: {d} > {truth}");
        // Exact closer than half a period (beyond, copies outside the
        // evaluated block cap the value).
        if truth < 0.7 {
            assert_close(d, truth, 1e-5, "repeat near the copies");
        }
    }
}

#[test]
fn repeat_limited_stops_after_count_copies() {
    let base = sphere(0.3);
    let r = base.repeat_limited(Vec3::new(1.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0));
    let u = union((-2..=2).map(|i| base.translate(i as f32, 0.0, 0.0)));
    let mut rng = Rng::new(6);
    for _ in 0..1000 {
        let p = rng.vec3(-5.0, 5.0);
        assert!(r.distance(p) <= u.distance(p) + 1e-5);
        if u.distance(p) < 0.5 {
            assert_close(r.distance(p), u.distance(p), 1e-5, "limited repeat");
        }
    }
    // No copy at x = 3.
    assert!(r.distance(Vec3::new(3.0, 0.0, 0.0)) > 0.5);
    assert!(r.distance(Vec3::new(2.0, 0.0, 0.0)) < 0.0);
    assert!(r.bounds().contains(Vec3::new(2.25, 0.0, 0.0)) && !r.bounds().contains(Vec3::new(2.5, 0.0, 0.0)));
}

#[test]
fn mirror_copies_the_positive_side() {
    let s = sphere(0.5).translate(1.0, 0.7, 0.0).mirror(true, true, false);
    for c in
        [Vec3::new(1.0, 0.7, 0.0), Vec3::new(-1.0, 0.7, 0.0), Vec3::new(1.0, -0.7, 0.0), Vec3::new(-1.0, -0.7, 0.0)]
    {
        assert_close(s.distance(c), -0.5, 1e-6, "mirrored copy");
    }
}

#[test]
fn polar_places_copies_around_y() {
    let n = 6;
    let base = sphere(0.3).translate(2.0, 0.0, 0.0);
    let p6 = base.polar(n);
    let u = union((0..n).map(|k| base.rotate_y(360.0 * k as f32 / n as f32)));
    let mut rng = Rng::new(8);
    for _ in 0..1000 {
        let p = rng.vec3(-3.0, 3.0);
        let truth = u.distance(p);
        assert!(p6.distance(p) <= truth + 1e-4, "polar overestimates at {p}");
        if truth < 0.5 {
            assert_close(p6.distance(p), truth, 1e-4, "polar near copies");
        }
    }
}

#[test]
fn elongated_sphere_is_a_capsule() {
    let e = sphere(0.5).elongate(Vec3::new(1.0, 0.0, 0.0));
    let mut rng = Rng::new(10);
    for _ in 0..1000 {
        let p = rng.vec3(-3.0, 3.0);
        let truth = capsule_x(p, 1.0, 0.5);
        if truth > 0.0 {
            assert_close(e.distance(p), truth, 1e-5, "elongate outside");
        } else {
            assert!(e.distance(p) <= 0.0);
        }
    }
}

#[test]
fn round_and_onion_offset_the_value() {
    let b = cuboid(Vec3::ONE);
    let r = b.round(0.25);
    let o = sphere(1.0).onion(0.1);
    let mut rng = Rng::new(12);
    for _ in 0..1000 {
        let p = rng.vec3(-2.0, 2.0);
        assert_close(r.distance(p), b.distance(p) - 0.25, 1e-6, "round");
        assert_close(o.distance(p), (p.length() - 1.0).abs() - 0.1, 1e-5, "onion");
    }
    assert_eq!(r.exactness(), Exactness::Exact);
    assert!(o.distance(Vec3::ZERO) > 0.8, "onion is hollow");
}

#[test]
fn twist_rotates_each_slice_right_handedly() {
    // A long bar along x, twisted 90° per unit of y: at y = 1 it points along
    // -z (right-handed about y takes +x to -z).
    let bar = cuboid(Vec3::new(1.0, 2.0, 0.1));
    let t = bar.twist(std::f32::consts::FRAC_PI_2);
    assert!(t.distance(Vec3::new(0.0, 1.0, -0.9)) < 0.0);
    assert!(t.distance(Vec3::new(0.9, 1.0, 0.0)) > 0.0);
    assert!(t.distance(Vec3::new(0.9, 0.0, 0.0)) < 0.0);
    assert_eq!(t.exactness(), Exactness::Lipschitz);
    assert!(t.lipschitz() > 1.0);
    // twist(0) is the identity.
    let z = bar.twist(0.0);
    let mut rng = Rng::new(13);
    for _ in 0..200 {
        let p = rng.vec3(-3.0, 3.0);
        assert!(z.distance(p) <= bar.distance(p) + 1e-5);
        if bar.bounds().contains(p) {
            assert_close(z.distance(p), bar.distance(p), 1e-5, "twist(0)");
        }
    }
}

/// `sphere(0.5).twist(0)` evaluated to 1.3094 at (0, 0, 2), not 1.5: the
/// continuation outside the twist's cylinder ran even for k = 0.
#[test]
fn twist_and_bend_by_zero_are_the_identity() {
    let ball = sphere(0.5);
    assert_eq!(ball.twist(0.0).distance(Vec3::new(0.0, 0.0, 2.0)), 1.5);
    let bar = cuboid(Vec3::new(1.0, 2.0, 0.1)).translate(0.3, 0.0, -0.2);
    let mut rng = Rng::new(14);
    for s in [bar.twist(0.0), bar.bend(0.0), ball.bend(0.0)] {
        let child = s.children()[0].clone();
        assert_eq!(s.lipschitz(), child.lipschitz());
        assert_eq!(s.exactness(), child.exactness());
        assert_eq!(s.bounds(), child.bounds());
        for _ in 0..500 {
            let p = rng.vec3(-6.0, 6.0);
            assert_eq!(s.distance(p), child.distance(p), "at {p}");
        }
    }
}

/// Twisted and bent fields gave `L·d` far from the shape, above the true
/// distance: a sphere twisted about its own axis (or bent about z) is the
/// same sphere, and its field must not exceed the sphere's distance
/// anywhere, for any k.
#[test]
fn twisted_and_bent_fields_stay_below_the_true_distance_away_from_the_shape() {
    let ball = sphere(0.5);
    let mut rng = Rng::new(15);
    for k in [0.3f32, 1.0, 3.2, 6.0, -4.0] {
        for s in [ball.twist(k), ball.bend(k)] {
            assert!(s.lipschitz() > 1.0);
            for _ in 0..2000 {
                let p = rng.vec3(-8.0, 8.0);
                let (got, exact) = (s.distance(p), p.length() - 0.5);
                assert!(got <= exact + 1e-5, "k = {k}: {got} > {exact} at {p}");
                // Not needlessly small either: `sqrt(d² + e²)` with
                // `d + e >= exact` is at least `exact/√2`.
                assert!(got >= exact * std::f32::consts::FRAC_1_SQRT_2 - 1e-5, "k = {k}: {got} at {p}");
            }
            // Far away the value tends to the distance, not L times it.
            let far = Vec3::new(0.0, 0.0, 100.0);
            assert!((s.distance(far) - 99.5).abs() < 0.5, "k = {k}: {}", s.distance(far));
        }
    }
}

#[test]
fn bend_keeps_the_origin_slice() {
    let bar = cuboid(Vec3::new(2.0, 0.1, 0.3));
    let b = bar.bend(0.5);
    assert!(b.distance(Vec3::ZERO) < 0.0);
    assert_eq!(b.exactness(), Exactness::Lipschitz);
    // A bent bar leaves the x axis at its ends.
    assert!(b.distance(Vec3::new(1.9, 0.0, 0.0)) > 0.0);
}

#[test]
fn displacement_lipschitz_grows_with_amplitude_and_frequency() {
    let s = sphere(1.0);
    let d1 = s.displace(Pattern::Sines, 0.1, 5.0);
    let d2 = s.displace(Pattern::Sines, 0.2, 5.0);
    assert_close(d1.lipschitz(), 1.5, 1e-6, "1 + a·f");
    assert!(d2.lipschitz() > d1.lipschitz());
    let p = Vec3::new(0.3, 0.4, 0.5);
    assert_close(d1.distance(p), s.distance(p) + 0.1 * (1.5f32.sin() * 2.0f32.sin() * 2.5f32.sin()), 1e-6, "value");
}

/// Points far out and at infinity (a ray that overshoots, a script's
/// `eval` of a huge point) give a defined value, never an integer overflow
/// in the cell arithmetic (a panic in debug builds): repetitions saturate
/// their cell indices.
#[test]
fn repetitions_take_far_and_infinite_points() {
    let ball = sphere(0.3);
    let floor = spheretrace_core::plane(Vec3::Y, 0.0);
    let limited = ball.repeat_limited(Vec3::splat(1.0), Vec3::splat(3.0));
    let shapes = [
        ball.repeat(Vec3::splat(1.0)),
        limited.clone(),
        floor.repeat(Vec3::new(2.0, 0.0, 2.0)),
        union([ball.clone(), floor.clone()]).repeat_limited(Vec3::splat(0.5), Vec3::new(2.0, 0.0, 2.0)),
    ];
    for s in &shapes {
        for v in [1e12f32, -1e12, 3e38, -3e38, f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            for p in [Vec3::new(v, 0.1, 0.2), Vec3::splat(v)] {
                let d = s.distance(p);
                if v.is_finite() {
                    assert!(!d.is_nan(), "{s:?} at {p}: {d}");
                }
            }
        }
    }
    // Far outside the limited array, the distance is as far.
    assert!(limited.distance(Vec3::new(1e12, 0.0, 0.0)) > 1e11);
    assert!(limited.distance(Vec3::new(-3e38, 0.0, 0.0)) > 1e37);
}
