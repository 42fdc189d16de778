//! The marcher against analytic ray intersections: depths within 1e-4 of
//! the exact t for spheres and planes, whatever ε, from outside and inside,
//! head-on and grazing; step counts; the bounding-box shortcut; and the
//! culled top-level union against the reference evaluator.

use glam::Vec3;
use spheretrace_core::{cuboid, plane, sphere, Shape};
use spheretrace_render::camera::{Footprint, Ray};
use spheretrace_render::march::{march, Field, InsideStart, MarchParams, Outcome};
use spheretrace_render::{Epsilon, MarchMode};

fn params(eps: f32) -> MarchParams {
    MarchParams {
        max_steps: 512,
        max_distance: 1000.0,
        epsilon: Epsilon::Absolute(eps),
        footprint: Footprint::ZERO,
        t_min: 0.0,
        inside: InsideStart::MarchOut,
        mode: MarchMode::Hart,
    }
}

/// Nearest t >= 0 where `o + t·d` meets the sphere `|p - c| = r`.
fn ray_sphere(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<f32> {
    let (o, c) = (o.as_dvec3(), c.as_dvec3());
    let d = d.as_dvec3();
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - (r as f64).powi(2));
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    [-b - s, -b + s].into_iter().find(|&t| t >= 0.0).map(|t| t as f32)
}

/// A small deterministic generator (xorshift) for test directions.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.next(), self.next(), self.next()) * 2.0 - 1.0;
            if v.length_squared() > 0.01 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

fn tol(t: f32) -> f32 {
    1e-4 * t.max(1.0)
}

#[test]
fn ray_sphere_depth_matches_analytic_for_any_epsilon() {
    let (c, r) = (Vec3::new(0.3, -0.2, 0.1), 1.0);
    let s = sphere(r).translate(c.x, c.y, c.z);
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let mut hits = 0;
    for eps in [1e-4, 1e-3, 0.05] {
        for _ in 0..400 {
            let o = rng.unit() * 6.0;
            // Aim at random points around the sphere so that some rays
            // graze and some miss.
            let aim = c + rng.unit() * 1.3;
            let d = (aim - o).normalize();
            let mut f = Field::new(&s);
            let m = march(&mut f, &Ray { origin: o, dir: d }, &params(eps));
            match ray_sphere(o, d, c, r) {
                Some(t) => {
                    hits += 1;
                    // A ray that passes within ε of the silhouette without
                    // crossing it is a hit too; only genuine crossings are
                    // checked for depth.
                    assert!(m.is_hit(), "eps {eps}: missed at analytic t {t}, o {o} d {d}");
                    assert!((m.t - t).abs() < tol(t), "eps {eps}: t {} vs analytic {t}", m.t);
                    assert!(m.t <= t + 1e-5 * t, "eps {eps}: past the surface, t {} vs {t}", m.t);
                }
                None => {
                    if m.is_hit() {
                        // Near miss: it must be within ε of the surface.
                        let dist = (o + m.t * d - c).length() - r;
                        assert!(dist < eps * 1.01, "eps {eps}: false hit {dist} from the surface");
                    }
                }
            }
        }
    }
    assert!(hits > 300, "too few hits to mean anything: {hits}");
}

#[test]
fn ray_plane_depth_matches_analytic_including_grazing() {
    let n = Vec3::new(0.2, 1.0, -0.1).normalize();
    let h = -0.5;
    let s = plane(n, h);
    let o = Vec3::new(0.0, 2.0, 0.0);
    // From steep to grazing (about 1° above the plane).
    for (i, elevation) in [-80.0f32, -45.0, -20.0, -5.0, -2.0, -1.0].into_iter().enumerate() {
        for azimuth in [0.0f32, 70.0, 140.0, 210.0, 280.0] {
            let (se, ce) = elevation.to_radians().sin_cos();
            let (sa, ca) = azimuth.to_radians().sin_cos();
            let d = Vec3::new(ce * ca, se, ce * sa);
            let denom = d.dot(n);
            if denom >= 0.0 {
                continue;
            }
            let t = (h - o.dot(n)) / denom;
            for eps in [1e-4, 0.05] {
                let mut f = Field::new(&s);
                let m = march(&mut f, &Ray { origin: o, dir: d }, &params(eps));
                assert!(m.is_hit(), "case {i}: miss at analytic t {t}");
                assert!((m.t - t).abs() < tol(t), "elev {elevation} az {azimuth} eps {eps}: t {} vs {t}", m.t);
            }
        }
    }
}

#[test]
fn large_epsilon_is_refined_onto_the_surface() {
    // A tilted box face seen at 60° from its normal: the ε test stops far
    // short, refinement must close the gap.
    let s = cuboid(Vec3::splat(1.0)).rotate_y(30.0);
    let o = Vec3::new(0.0, 0.0, 10.0);
    let d = Vec3::NEG_Z;
    // Front face: normal (sin 30°, 0, cos 30°), plane at distance 1.
    let n = Vec3::new(30f32.to_radians().sin(), 0.0, 30f32.to_radians().cos());
    let t = (1.0 - o.dot(n)) / d.dot(n);
    let mut f = Field::new(&s);
    let m = march(&mut f, &Ray { origin: o, dir: d }, &params(0.05));
    assert!(m.is_hit());
    assert!((m.t - t).abs() < tol(t), "{} vs {t}", m.t);
}

#[test]
fn steps_are_counted_and_box_misses_are_free() {
    let s = sphere(1.0);
    let mut f = Field::new(&s);
    let m = march(&mut f, &Ray { origin: Vec3::new(0.0, 0.0, 5.0), dir: Vec3::NEG_Z }, &params(1e-4));
    // Head-on at an exact sphere: the first step lands on the box face at
    // t = 4, which is the surface.
    assert!(m.is_hit() && m.steps >= 1 && m.steps <= 3, "{m:?}");
    let before = f.evaluations();
    let m = march(&mut f, &Ray { origin: Vec3::new(0.0, 5.0, 5.0), dir: Vec3::NEG_Z }, &params(1e-4));
    assert_eq!((m.outcome, m.steps, f.evaluations() - before), (Outcome::Miss, 0, 0));

    // A ray past a sphere (inside its box, 0.0006 from its surface) takes
    // steps and misses.
    let near = Vec3::new(0.7075, 0.7075, 5.0);
    let m = march(&mut f, &Ray { origin: near, dir: Vec3::NEG_Z }, &params(1e-4));
    assert!(!m.is_hit() && m.steps > 10, "{m:?}");

    // Rays pay only for the objects along them: one that passes outside
    // the near sphere's box does not step down to it.
    let s = sphere(1.0) | sphere(1.0).translate(3.0, 0.0, -100.0);
    let mut f = Field::new(&s);
    let m = march(&mut f, &Ray { origin: Vec3::new(1.01, 0.0, 5.0), dir: Vec3::NEG_Z }, &params(1e-4));
    assert!(!m.is_hit() && m.steps <= 2, "{m:?}");

    // Nor for one whose box it meets but whose surface it passes farther
    // than ε from (the widest ε of its segment), even within the pad (4ε)
    // of the box test: the interval bound drops it, for such a ray can
    // neither hit it nor find it by the closest-approach search. Closer
    // than ε, it is marched, and hits.
    for (origin, eps) in [(Vec3::new(0.8, 0.8, 5.0), 1e-4), (near, 1e-4), (near, 2e-4)] {
        let before = f.evaluations();
        let m = march(&mut f, &Ray { origin, dir: Vec3::NEG_Z }, &params(eps));
        assert_eq!((m.outcome, m.steps, f.evaluations() - before), (Outcome::Miss, 0, 0), "{origin}, ε {eps}");
    }
    let m = march(&mut f, &Ray { origin: near, dir: Vec3::NEG_Z }, &params(6e-4));
    assert!(m.is_hit() && m.steps > 10, "{m:?}");
}

#[test]
fn step_limit_on_a_near_miss_is_a_miss() {
    let s = sphere(1.0);
    let mut f = Field::new(&s);
    // Passes 0.0006 from the sphere: with 6 steps it never gets past.
    let p = MarchParams { max_steps: 6, ..params(1e-4) };
    let m = march(&mut f, &Ray { origin: Vec3::new(0.7075, 0.7075, 5.0), dir: Vec3::NEG_Z }, &p);
    assert_eq!(m.outcome, Outcome::Exhausted);
    assert_eq!(m.steps, 6);
}

#[test]
fn start_inside_marches_out_to_the_next_surface() {
    let s = sphere(2.0) | sphere(0.5).translate(0.0, 0.0, -5.0);
    let mut f = Field::new(&s);
    let ray = Ray { origin: Vec3::ZERO, dir: Vec3::NEG_Z };
    let m = march(&mut f, &ray, &params(1e-3));
    assert!(m.started_inside && m.is_hit());
    assert!((m.t - 4.5).abs() < tol(4.5), "{}", m.t);
    let m = march(&mut f, &ray, &MarchParams { inside: InsideStart::Hit, ..params(1e-3) });
    assert!(m.started_inside && m.is_hit() && m.t == 0.0);
    // Inside an unbounded solid going down: never leaves, misses.
    let g = plane(Vec3::Y, 0.0);
    let mut f = Field::new(&g);
    let m = march(&mut f, &Ray { origin: Vec3::new(0.0, -1.0, 0.0), dir: Vec3::NEG_Y }, &params(1e-3));
    assert!(m.started_inside && !m.is_hit());
}

#[test]
fn lipschitz_scaled_fields_are_marched_safely() {
    // A twisted box is not a distance bound by itself; D/L is.
    let s: Shape = cuboid(Vec3::new(0.5, 2.0, 0.5)).twist(0.8);
    assert!(s.lipschitz() > 1.0);
    let mut f = Field::new(&s);
    let mut rng = Rng(12345);
    for _ in 0..200 {
        let o = rng.unit() * 6.0;
        let d = (rng.unit() * 0.8 - o).normalize();
        let m = march(&mut f, &Ray { origin: o, dir: d }, &params(1e-4));
        if m.is_hit() {
            // Every point before the hit is outside: sample the segment.
            for k in 0..50 {
                let t = m.t * k as f32 / 50.0;
                assert!(s.distance(o + t * d) > -1e-3, "crossed the surface before t = {}", m.t);
            }
            assert!(s.distance(o + m.t * d).abs() < 1e-3);
        }
    }
}

#[test]
fn culled_union_agrees_with_the_reference() {
    let exact = spheretrace_core::union([
        plane(Vec3::Y, -1.0),
        sphere(1.0).translate(-2.0, 0.0, 0.0),
        cuboid(Vec3::splat(0.6)).translate(1.5, 0.0, 0.5),
        sphere(0.3).translate(0.0, 2.0, -1.0),
    ]);
    let blended = sphere(0.8).smooth_union(&sphere(0.6).translate(0.9, 0.0, 0.0), 0.4) | exact.clone();
    let mut rng = Rng(777);
    for shape in [&exact, &blended] {
        let mut f = Field::new(shape);
        for _ in 0..5000 {
            let p = (rng.unit() * 5.0) * rng.next();
            let culled = f.distance(p);
            let reference = shape.distance(p) / shape.lipschitz();
            if shape.ptr_eq(&exact) {
                assert_eq!(culled, reference, "at {p}");
            } else {
                // Never below the reference; above it only where the
                // reference's nearest child was skipped, and then no further
                // than that child's box (a lower bound of its true distance).
                assert!(culled >= reference, "at {p}: {culled} < {reference}");
                if culled > reference {
                    let nearest = shape
                        .children()
                        .into_iter()
                        .find(|c| c.distance(p) / shape.lipschitz() == reference)
                        .expect("some child gives the minimum");
                    assert!(culled <= nearest.bounds().distance(p) + 1e-6, "at {p}");
                }
            }
        }
    }
}
