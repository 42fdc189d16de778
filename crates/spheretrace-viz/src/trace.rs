//! Rays in the diagram's plane, and sphere tracing them with every step
//! recorded.
//!
//! [`trace`] drives the renderer's own one-ray state machine
//! ([`spheretrace_render::march::Tracer`], the one behind
//! [`spheretrace_render::march::march`]) and records the points it asks
//! for, so a diagram shows what the renderer does: the same start at the
//! box entry, the same steps of `D/L`, the same hit test of `D` against ε,
//! the same step limit and walk out of a solid
//! ([`InsideStart::MarchOut`]). Each marching step is one [`Step`], so
//! `steps.len()` equals the step count that the renderer reports
//! (`March::steps`, the `steps` AOV). The evaluations of the renderer's
//! closest-approach search and refinement of the hit point (secant steps
//! onto the surface) are not drawn: they are not steps.
//!
//! One difference, so that every circle is truly empty: the renderer
//! ignores, along each ray, the objects whose bounding boxes the ray never
//! meets ([`Field::restrict_to_segment`]), which lengthens its steps far
//! from them; the diagram evaluates every object. Its circles are then
//! unbounding circles of the whole scene, and its step count equals the
//! renderer's whenever the ray meets every object's box, and is never
//! smaller otherwise (`t + D/L` grows with `t`, so a pointwise larger safe
//! step never falls behind). The diagram's ε is absolute: the scene's ε, or for a
//! pixel-footprint ε its floor `min` (a diagram has no pixels).

use std::str::FromStr;

use glam::Vec3;
use spheretrace_render::camera::Footprint;
use spheretrace_render::march::{Field, InsideStart, MarchParams, Next, Outcome, Tracer};
use spheretrace_render::{Epsilon, MarchMode, Ray, Settings};

use crate::error::VizError;
use crate::plane::{parse_vec3, Plane};

/// How far, relative to the scale of the ray's origin, a ray may stray
/// from the plane and still count as lying in it (the origin's distance
/// from the plane over `max(1, |origin − plane origin|)`, and the sine of
/// the angle between the direction and the plane).
pub const IN_PLANE_TOLERANCE: f32 = 1e-4;

/// A ray given as `OX,OY,OZ:DX,DY,DZ`; the direction is normalised.
#[derive(Clone, Debug, PartialEq)]
pub struct RaySpec {
    pub origin: Vec3,
    /// Unit direction.
    pub dir: Vec3,
    spec: String,
}

impl RaySpec {
    /// The ray as the renderer's [`Ray`].
    pub fn ray(&self) -> Ray {
        Ray { origin: self.origin, dir: self.dir }
    }

    /// The specification it was parsed from.
    pub fn spec(&self) -> &str {
        &self.spec
    }

    /// Checks that the ray lies in `plane`, within [`IN_PLANE_TOLERANCE`].
    pub fn check_in_plane(&self, plane: &Plane) -> Result<(), VizError> {
        let err =
            |reason: String| VizError::RayNotInPlane { spec: self.spec.clone(), plane: plane.to_string(), reason };
        let off = plane.offset(self.origin);
        let scale = (self.origin - plane.origin).length().max(1.0);
        if off.abs() > IN_PLANE_TOLERANCE * scale {
            return Err(err(format!("its origin is {off} off the plane")));
        }
        let sin = self.dir.dot(plane.normal);
        if sin.abs() > IN_PLANE_TOLERANCE {
            let deg = sin.clamp(-1.0, 1.0).asin().to_degrees();
            return Err(err(format!("its direction leaves the plane at {deg:.3} degrees")));
        }
        Ok(())
    }
}

impl FromStr for RaySpec {
    type Err = VizError;

    fn from_str(spec: &str) -> Result<RaySpec, VizError> {
        let bad = |reason: String| VizError::BadRay { spec: spec.to_string(), reason };
        let Some((o, d)) = spec.split_once(':') else {
            return Err(bad("no ':' between the origin and the direction".to_string()));
        };
        let origin = parse_vec3(o).map_err(|e| bad(format!("origin: {e}")))?;
        let d = parse_vec3(d).map_err(|e| bad(format!("direction: {e}")))?;
        let dir = d.try_normalize().ok_or_else(|| bad("the direction is zero".to_string()))?;
        Ok(RaySpec { origin, dir, spec: spec.trim().to_string() })
    }
}

/// The marching limits of a trace (from the scene's [`Settings`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceParams {
    pub max_steps: u32,
    pub max_distance: f32,
    /// The absolute hit threshold ε.
    pub epsilon: f32,
}

impl TraceParams {
    /// The scene's limits; a pixel-footprint ε becomes its floor `min`.
    pub fn from_settings(s: &Settings) -> TraceParams {
        let epsilon = match s.epsilon {
            Epsilon::Absolute(e) => e,
            Epsilon::PixelFootprint { min, .. } => min,
        };
        TraceParams { max_steps: s.max_steps, max_distance: s.max_distance, epsilon }
    }
}

/// One evaluation of the march: the point and its unbounding radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    pub t: f32,
    pub point: Vec3,
    /// `D(p) / L` at the point: the radius of the sphere (in the plane, a
    /// circle) that the field guarantees to be empty. Negative inside.
    pub radius: f32,
}

/// A traced ray.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    pub ray: Ray,
    /// Every evaluation, in order; empty when the ray misses the box.
    pub steps: Vec<Step>,
    pub outcome: Outcome,
    /// Where the march stopped: the last step's `t`, or past it for a miss.
    pub t_end: f32,
    /// The march began here (the box entry, if after the origin).
    pub t_start: f32,
    /// The origin was inside a solid.
    pub started_inside: bool,
}

/// Sphere-traces `ray` through `field` with the renderer's marcher (module
/// docs), recording every step.
pub fn trace(field: &mut Field<'_>, ray: &Ray, params: &TraceParams) -> Trace {
    let mp = MarchParams {
        max_steps: params.max_steps,
        max_distance: params.max_distance,
        epsilon: Epsilon::Absolute(params.epsilon),
        footprint: Footprint::ZERO,
        t_min: 0.0,
        inside: InsideStart::MarchOut,
        mode: MarchMode::Hart,
    };
    let Some((box_in, t_start, t_end)) = mp.segment(&field.bounds(), ray) else {
        let t_start = field.bounds().ray_interval(ray.origin, ray.dir).map_or(0.0, |(t, _)| t.max(0.0));
        return Trace {
            ray: *ray,
            steps: Vec::new(),
            outcome: Outcome::Miss,
            t_end: f32::INFINITY,
            t_start,
            started_inside: false,
        };
    };
    field.unrestrict();
    let mut steps: Vec<Step> = Vec::new();
    let (mut tracer, mut next) = Tracer::start(box_in, t_start, t_end);
    let m = loop {
        match next {
            Next::Eval(t) => {
                let point = ray.at(t);
                let radius = field.distance(point);
                if tracer.steps() as usize > steps.len() {
                    steps.push(Step { t, point, radius });
                }
                next = tracer.feed(radius, field.last_inv_lipschitz(), &mp);
            }
            Next::Done(m) => break m,
        }
    };
    let m = m.within(params.max_distance);
    // A miss stops where the last step leads, past the segment; a hit or
    // an exhausted march at the last step.
    let t_end = match (m.outcome, steps.last()) {
        (_, None) => f32::INFINITY,
        (Outcome::Miss, Some(s)) => s.t + s.radius.abs(),
        (_, Some(s)) => s.t,
    };
    Trace { ray: *ray, steps, outcome: m.outcome, t_end, t_start, started_inside: m.started_inside }
}

#[cfg(test)]
mod tests {
    use super::*;
    use spheretrace_core::{plane, sphere, Shape};
    use spheretrace_render::camera::Footprint;
    use spheretrace_render::march::{march, InsideStart, MarchParams};
    use spheretrace_render::MarchMode;

    fn params(eps: f32) -> TraceParams {
        TraceParams { max_steps: 64, max_distance: 100.0, epsilon: eps }
    }

    /// The trace agrees with the renderer's march on outcome and step count
    /// (`exact`), or takes at least as many steps.
    fn agrees_with_march(shape: &Shape, ray: Ray, p: TraceParams) -> Trace {
        compare_with_march(shape, ray, p, true)
    }

    fn compare_with_march(shape: &Shape, ray: Ray, p: TraceParams, exact: bool) -> Trace {
        let mut field = Field::new(shape);
        let tr = trace(&mut field, &ray, &p);
        let mp = MarchParams {
            max_steps: p.max_steps,
            max_distance: p.max_distance,
            epsilon: Epsilon::Absolute(p.epsilon),
            footprint: Footprint::ZERO,
            t_min: 0.0,
            inside: InsideStart::MarchOut,
            mode: MarchMode::Hart,
        };
        let m = march(&mut Field::new(shape), &ray, &mp);
        if exact {
            assert_eq!((tr.outcome, tr.steps.len() as u32), (m.outcome, m.steps), "{ray:?}");
        } else {
            // (The outcome may differ too: a ray along the ground runs out of
            // steps where the renderer, ignoring the ground, leaves the scene.)
            assert!(tr.steps.len() as u32 >= m.steps, "{ray:?}");
        }
        assert_eq!(tr.started_inside, m.started_inside);
        tr
    }

    #[test]
    fn head_on_sphere() {
        // A lone sphere: the march starts at its box (x = -1), on the surface.
        let s = sphere(1.0);
        let ray = Ray { origin: Vec3::new(-5.0, 0.0, 0.0), dir: Vec3::X };
        let tr = agrees_with_march(&s, ray, params(1e-3));
        assert_eq!((tr.outcome, tr.steps.len(), tr.t_start), (Outcome::Hit, 1, 4.0));
        // With a ground plane 3 below, the box is infinite and the march
        // starts at the origin: D = min(|x| - 1, 3) gives steps of 3 and 2.
        let scene = sphere(1.0) | plane(Vec3::Y, -3.0);
        let ray = Ray { origin: Vec3::new(-6.0, 0.0, 0.0), dir: Vec3::X };
        // (The renderer skips the ground, whose box this ray never meets.)
        let tr = compare_with_march(&scene, ray, params(1e-3), false);
        assert_eq!(tr.outcome, Outcome::Hit);
        let radii: Vec<f32> = tr.steps.iter().map(|s| s.radius).collect();
        assert_eq!(radii, [3.0, 2.0, 0.0]);
        let ts: Vec<f32> = tr.steps.iter().map(|s| s.t).collect();
        assert_eq!(ts, [0.0, 3.0, 5.0]);
    }

    #[test]
    fn same_as_the_renderer() {
        let scene = sphere(1.0).translate(0.0, 1.0, 0.0) | plane(Vec3::Y, 0.0);
        // Rays that meet both boxes, and (`false`) rays that miss the ground's.
        let rays = [
            (Vec3::new(-3.0, 2.5, 0.0), Vec3::new(1.0, -0.4, 0.0), true),
            (Vec3::new(-3.0, 0.5, 0.0), Vec3::new(1.0, -0.2, 0.0), true),
            (Vec3::new(-3.0, 0.3, 0.0), Vec3::X, false),
            (Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.0, -0.5, 0.0), true),
            (Vec3::new(0.0, 1.0, 0.0), Vec3::X, false),
            (Vec3::new(-3.0, 0.05, 0.0), Vec3::new(1.0, 0.0001, 0.0), false),
            (Vec3::new(-3.0, 2.02, 0.0), Vec3::X, false),
            (Vec3::new(-3.0, 3.0, 0.0), Vec3::Y, false),
        ];
        for (o, d, exact) in rays {
            for eps in [1e-2, 1e-4] {
                compare_with_march(&scene, Ray { origin: o, dir: d.normalize() }, params(eps), exact);
            }
        }
        // A finite scene: the box clips the march.
        let ball = sphere(1.0);
        let tr = agrees_with_march(&ball, Ray { origin: Vec3::new(-5.0, 3.0, 0.0), dir: Vec3::X }, params(1e-3));
        assert_eq!((tr.outcome, tr.steps.len()), (Outcome::Miss, 0));
        let tr = agrees_with_march(&ball, Ray { origin: Vec3::new(-5.0, 0.9, 0.0), dir: Vec3::X }, params(1e-3));
        assert!(tr.t_start > 0.0);
    }

    #[test]
    fn same_as_the_renderer_where_l_exceeds_one() {
        // The renderer steps by D/L but tests D against ε: a diagram that
        // tested D/L would take more steps on a field with L > 1.
        let twisted = sphere(1.0).twist(3.0);
        assert!(twisted.lipschitz() > 2.0);
        for y in [0.0, 0.5, 0.9] {
            let ray = Ray { origin: Vec3::new(-5.0, y, 0.1), dir: Vec3::X };
            let tr = agrees_with_march(&twisted, ray, params(1e-3));
            assert_eq!(tr.outcome, Outcome::Hit, "{ray:?}");
        }
    }

    #[test]
    fn ray_specs() {
        let r: RaySpec = "-3, 2.5, 0 : 2, 0, 0".parse().unwrap();
        assert_eq!((r.origin, r.dir), (Vec3::new(-3.0, 2.5, 0.0), Vec3::X));
        let err = |s: &str| s.parse::<RaySpec>().unwrap_err().to_string();
        assert!(err("1,2,3").contains("no ':'"));
        assert!(err("1,2:1,0,0").contains("origin: '1,2' has 2 coordinates"));
        assert!(err("1,2,3:0,0,0").contains("direction is zero"));
        assert!(err("1,2,3:a,0,0").contains("direction: 'a' is not a number"));
        assert!(err("1,2,3:a,0,0").contains("expected OX,OY,OZ:DX,DY,DZ"));
    }

    #[test]
    fn rays_must_lie_in_the_plane() {
        let z0: Plane = "z=0".parse().unwrap();
        let ok: RaySpec = "-3,1,0:1,0,0".parse().unwrap();
        ok.check_in_plane(&z0).unwrap();
        let nearly: RaySpec = "-3,1,0.00001:1,0,0.00001".parse().unwrap();
        nearly.check_in_plane(&z0).unwrap();
        let off: RaySpec = "-3,1,0.5:1,0,0".parse().unwrap();
        let e = off.check_in_plane(&z0).unwrap_err().to_string();
        assert!(e.contains("does not lie in the plane z=0") && e.contains("0.5 off"), "{e}");
        let tilted: RaySpec = "-3,1,0:1,0,1".parse().unwrap();
        let e = tilted.check_in_plane(&z0).unwrap_err().to_string();
        assert!(e.contains("45.000 degrees"), "{e}");
    }
}
