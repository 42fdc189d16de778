//! The reference evaluator: a direct recursive interpreter of the shape
//! tree. It is the oracle that faster evaluators are checked against, so it
//! favours clarity over speed.
//!
//! A point with a NaN coordinate has the distance NaN in every evaluator
//! (this one, the compiled program's single points, chunks and batches):
//! the primitives' `max`/`min` would otherwise drop the NaN and give a
//! plausible number.

use glam::Vec3;

use crate::material::Material;
use crate::ops::{chamfer_min, smin};
use crate::shape::{BoolOp, Node, Shape};

/// The value of a field at a point, with the material of the surface that
/// decides it (`None` where no material tag applies).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub distance: f32,
    pub material: Option<Material>,
}

impl Shape {
    /// The signed distance (or bound, see [`Shape::exactness`]) at `p`;
    /// NaN where a coordinate of `p` is NaN.
    pub fn distance(&self, p: Vec3) -> f32 {
        if p.is_nan() {
            return f32::NAN;
        }
        eval::<false>(self, p).distance
    }

    /// The distance at `p` and the material of the deciding surface
    /// (NaN and no material where a coordinate of `p` is NaN).
    pub fn sample(&self, p: Vec3) -> Sample {
        if p.is_nan() {
            return Sample { distance: f32::NAN, material: None };
        }
        eval::<true>(self, p)
    }

    /// The material at `p`, falling back to [`Material::DEFAULT`].
    pub fn material_at(&self, p: Vec3) -> Material {
        self.sample(p).material.unwrap_or_default()
    }

    /// Evaluates a batch of points: `out[i] = distance(points[i])`.
    ///
    /// # Panics
    /// If the slices differ in length.
    pub fn distance_batch(&self, points: &[Vec3], out: &mut [f32]) {
        assert_eq!(points.len(), out.len(), "distance_batch: slices differ in length");
        for (p, o) in points.iter().zip(out.iter_mut()) {
            *o = self.distance(*p);
        }
    }

    /// The gradient by central differences with step `delta`, equation (15)
    /// of the paper (divided by `2·delta`, so it is a true derivative).
    pub fn gradient_central(&self, p: Vec3, delta: f32) -> Vec3 {
        let d = central_points(p, delta).map(|q| self.distance(q));
        Vec3::new(d[0] - d[1], d[2] - d[3], d[4] - d[5]) / (2.0 * delta)
    }

    /// The gradient by the tetrahedron method: four evaluations at the
    /// vertices `k_i·delta` of a regular tetrahedron,
    /// `∇D ≈ Σ k_i·D(p + k_i·delta) / (4·delta)` with
    /// `k = (1,-1,-1), (-1,-1,1), (-1,1,-1), (1,1,1)`.
    pub fn gradient_tetra(&self, p: Vec3, delta: f32) -> Vec3 {
        const K: [Vec3; 4] = [
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(1.0, 1.0, 1.0),
        ];
        let mut g = Vec3::ZERO;
        for k in K {
            g += k * self.distance(p + k * delta);
        }
        g / (4.0 * delta)
    }

    /// The unit normal at `p` by central differences (equation (16)), or
    /// zero where the gradient vanishes.
    pub fn normal(&self, p: Vec3, delta: f32) -> Vec3 {
        self.gradient_central(p, delta).normalize_or_zero()
    }
}

/// The points of [`Shape::gradient_central`]: `p ± delta` along x, y and z,
/// in that order.
pub(crate) fn central_points(p: Vec3, delta: f32) -> [Vec3; 6] {
    let (dx, dy, dz) = (Vec3::new(delta, 0.0, 0.0), Vec3::new(0.0, delta, 0.0), Vec3::new(0.0, 0.0, delta));
    [p + dx, p - dx, p + dy, p - dy, p + dz, p - dz]
}

#[inline]
fn pick(m: Option<Material>, fallback: Option<Material>) -> Option<Material> {
    m.or(fallback)
}

fn blend_material<const M: bool>(a: &Sample, b: &Sample, weight_a: f32) -> Option<Material> {
    if !M {
        return None;
    }
    match (a.material, b.material) {
        (None, None) => None,
        (ma, mb) => {
            let ma = ma.unwrap_or_default();
            let mb = mb.unwrap_or_default();
            Some(mb.lerp(&ma, weight_a))
        }
    }
}

fn eval<const M: bool>(shape: &Shape, p: Vec3) -> Sample {
    let d = |distance: f32| Sample { distance, material: None };
    match shape.node() {
        Node::Primitive(prim) => d(prim.distance(p)),
        Node::Grid(grid) => d(grid.distance(p)),
        Node::Union(v) => {
            let mut best = d(f32::INFINITY);
            for s in v {
                let x = eval::<M>(s, p);
                if x.distance < best.distance {
                    best = x;
                }
            }
            best
        }
        Node::Intersection(v) => {
            if v.is_empty() {
                return d(f32::INFINITY);
            }
            let mut best = d(f32::NEG_INFINITY);
            for s in v {
                let x = eval::<M>(s, p);
                if x.distance > best.distance {
                    best = x;
                }
            }
            best
        }
        Node::Difference(a, b) => {
            let x = eval::<M>(a, p);
            let y = eval::<M>(b, p);
            if -y.distance > x.distance {
                Sample { distance: -y.distance, material: pick(y.material, x.material) }
            } else {
                x
            }
        }
        Node::Smooth { op, a, b, k } => {
            let x = eval::<M>(a, p);
            let y = eval::<M>(b, p);
            let (da, db) = (x.distance, y.distance);
            match op {
                BoolOp::Union => {
                    let (v, h) = smin(da, db, *k);
                    Sample { distance: v, material: blend_material::<M>(&x, &y, h) }
                }
                BoolOp::Intersection => {
                    let (v, h) = smin(-da, -db, *k);
                    Sample { distance: -v, material: blend_material::<M>(&x, &y, h) }
                }
                BoolOp::Difference => {
                    let (v, h) = smin(-da, db, *k);
                    // Weight h goes to a; the cut face is b's.
                    let mut y2 = y;
                    y2.material = pick(y.material, x.material);
                    Sample { distance: -v, material: blend_material::<M>(&x, &y2, h) }
                }
            }
        }
        Node::Chamfer { op, a, b, k } => {
            let x = eval::<M>(a, p);
            let y = eval::<M>(b, p);
            let (da, db) = (x.distance, y.distance);
            match op {
                BoolOp::Union => {
                    let m = if da <= db { x.material } else { y.material };
                    Sample { distance: chamfer_min(da, db, *k), material: m }
                }
                BoolOp::Intersection => {
                    let m = if da >= db { x.material } else { y.material };
                    Sample { distance: -chamfer_min(-da, -db, *k), material: m }
                }
                BoolOp::Difference => {
                    let m = if da >= -db { x.material } else { pick(y.material, x.material) };
                    Sample { distance: -chamfer_min(-da, db, *k), material: m }
                }
            }
        }
        Node::Transform { shape, inverse, factor } => {
            let mut x = eval::<M>(shape, inverse.transform_point3(p));
            x.distance *= factor;
            x
        }
        Node::Twist { shape, k, stretch } | Node::Bend { shape, k, stretch } => {
            if *k == 0.0 {
                return eval::<M>(shape, p);
            }
            let twist = stretch.axis == 1;
            let map = |q: Vec3| -> Vec3 {
                if twist {
                    let (s, c) = (k * q.y).sin_cos();
                    Vec3::new(c * q.x - s * q.z, q.y, s * q.x + c * q.z)
                } else {
                    let (s, c) = (k * q.x).sin_cos();
                    Vec3::new(c * q.x - s * q.y, s * q.x + c * q.y, q.z)
                }
            };
            let (q, dist) = stretch.project(p);
            if dist == 0.0 {
                return eval::<M>(shape, map(p));
            }
            // The continuation outside the stretch's region (module docs
            // of `domain`); `dist + F` where the region's edge is inside
            // (only for an assumed radius) keeps it continuous.
            let mut x = eval::<M>(shape, map(q));
            x.distance = if x.distance >= 0.0 { dist.hypot(x.distance) } else { dist + x.distance };
            x
        }
        Node::Repeat { shape, period } => repeat::<M>(shape, p, *period, None),
        Node::RepeatLimited { shape, period, count } => repeat::<M>(shape, p, *period, Some(*count)),
        Node::Mirror { shape, axes } => {
            let mut q = p;
            for i in 0..3 {
                if axes.test(i) {
                    q[i] = q[i].abs();
                }
            }
            eval::<M>(shape, q)
        }
        Node::Polar { shape, count } => {
            let mut best = Sample { distance: f32::INFINITY, material: None };
            let d = crate::domain::polar_min(p, *count, shape.bounds(), shape.lipschitz(), |q| {
                let x = eval::<M>(shape, q);
                if x.distance < best.distance {
                    best = x;
                }
                x.distance
            });
            best.distance = d;
            best
        }
        Node::Elongate { shape, h } => eval::<M>(shape, p - p.clamp(-*h, *h)),
        Node::Round { shape, r } => {
            let mut x = eval::<M>(shape, p);
            x.distance -= r;
            x
        }
        Node::Onion { shape, t } => {
            let mut x = eval::<M>(shape, p);
            x.distance = x.distance.abs() - t;
            x
        }
        Node::Displace { shape, pattern, amplitude, frequency } => {
            let mut x = eval::<M>(shape, p);
            x.distance += amplitude * pattern.value(p * *frequency);
            x
        }
        Node::Material { shape, material } => {
            let mut x = eval::<M>(shape, p);
            if M && x.material.is_none() {
                x.material = Some(*material);
            }
            x
        }
    }
}

fn repeat<const M: bool>(shape: &Shape, p: Vec3, period: Vec3, count: Option<Vec3>) -> Sample {
    let mut best = Sample { distance: f32::INFINITY, material: None };
    let d = crate::domain::repeat_min(p, period, count, shape.bounds(), shape.lipschitz(), |q| {
        let x = eval::<M>(shape, q);
        if x.distance < best.distance {
            best = x;
        }
        x.distance
    });
    best.distance = d;
    best
}
