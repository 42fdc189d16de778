//! Bounds of a shape's distance over a box: interval arithmetic on the
//! shape tree.
//!
//! [`Shape::interval`] returns `[lo, hi]` with `lo <= D(p) <= hi` for every
//! point `p` of an axis-aligned box. Marchers use the lower bound to drop
//! objects that cannot come near a stretch of a ray (the per-tile and
//! per-ray pruning of Fidget and libfive, here on the tree rather than on
//! a tape).
//!
//! The rules, node by node:
//!
//! * **Sphere, box, round box.** Their distance grows with every `|p_i|`,
//!   so over a box it lies between its values at the nearest and farthest
//!   `(|p_x|, |p_y|, |p_z|)`: tight.
//! * **Plane.** Linear: the extremes are at corners. Tight.
//! * **Union, intersection, difference, smooth and chamfer blends.** Each is
//!   monotone in its operands (non-decreasing in `a`, and in `b` except for
//!   the difference, where it is non-increasing), so it is evaluated at the
//!   ends of the operands' intervals.
//! * **Transforms.** `D'(p) = f·D(T⁻¹p)`: the box maps to the box around
//!   its image (centre `T⁻¹c`, half-extents `|M|·h`), and the interval
//!   scales by `f`.
//! * **Round, onion, material.** `D - r`, `|D| - t`, unchanged.
//! * **Everything else** (other primitives, twist, bend, repetition,
//!   displacement, grids): the Lipschitz bound around the box's centre,
//!   `D(c) ± L·|h|`, valid for any field with Lipschitz constant `L`.
//!
//! Rounding can put an end off by an ulp or so; callers that need a strict
//! enclosure compare with some slack.

use glam::{Vec3, Vec3A};

use crate::ops::{chamfer_min, smin};
use crate::primitives::Primitive;
use crate::shape::{BoolOp, Node, Shape};

impl Shape {
    /// Bounds `[lo, hi]` of [`Shape::distance`] over the box `[min, max]`
    /// (see [`crate::interval`]). Infinite when nothing better is known
    /// (an infinite box, or an infinite Lipschitz bound).
    pub fn interval(&self, min: Vec3, max: Vec3) -> (f32, f32) {
        if !min.cmple(max).all() {
            // An empty or NaN box: nothing is known.
            return (f32::NEG_INFINITY, f32::INFINITY);
        }
        let (lo, hi) = interval(self, min, max);
        // NaN (from infinite boxes) means no bound.
        (if lo.is_nan() { f32::NEG_INFINITY } else { lo }, if hi.is_nan() { f32::INFINITY } else { hi })
    }
}

impl Shape {
    /// Whether [`Shape::interval`] uses only tight rules on this tree (no
    /// Lipschitz fallback) and so can cull well for little cost.
    pub fn interval_is_tight(&self) -> bool {
        match self.node() {
            Node::Primitive(p) => {
                matches!(p, Primitive::Sphere(_) | Primitive::Cuboid(_) | Primitive::RoundBox(_) | Primitive::Plane(_))
            }
            Node::Union(v) | Node::Intersection(v) => v.iter().all(Shape::interval_is_tight),
            Node::Difference(a, b) | Node::Smooth { a, b, .. } | Node::Chamfer { a, b, .. } => {
                a.interval_is_tight() && b.interval_is_tight()
            }
            Node::Transform { shape, .. }
            | Node::Round { shape, .. }
            | Node::Onion { shape, .. }
            | Node::Material { shape, .. } => shape.interval_is_tight(),
            _ => false,
        }
    }
}

fn interval(shape: &Shape, min: Vec3, max: Vec3) -> (f32, f32) {
    match shape.node() {
        Node::Primitive(p) => primitive(p, min, max).unwrap_or_else(|| lipschitz(shape, min, max)),
        Node::Union(v) => fold(v, min, max, |a, b| if b < a { b } else { a }),
        Node::Intersection(v) => fold(v, min, max, |a, b| if b > a { b } else { a }),
        Node::Difference(a, b) => {
            let (a, b) = (interval(a, min, max), interval(b, min, max));
            let f = |a: f32, b: f32| a.max(-b);
            (f(a.0, b.1), f(a.1, b.0))
        }
        Node::Smooth { op, a, b, k } => {
            let k = *k;
            blend(*op, interval(a, min, max), interval(b, min, max), |a, b| smin(a, b, k).0)
        }
        Node::Chamfer { op, a, b, k } => {
            let k = *k;
            blend(*op, interval(a, min, max), interval(b, min, max), |a, b| chamfer_min(a, b, k))
        }
        Node::Transform { shape, inverse, factor } => {
            let (c, h) = (0.5 * (min + max), 0.5 * (max - min));
            let c = inverse.transform_point3(c);
            let m = inverse.matrix3;
            let abs = glam::Mat3A::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
            let h = Vec3::from(abs * Vec3A::from(h));
            let (lo, hi) = interval(shape, c - h, c + h);
            let f = *factor;
            if f >= 0.0 {
                (f * lo, f * hi)
            } else {
                (f * hi, f * lo)
            }
        }
        Node::Round { shape, r } => {
            let (lo, hi) = interval(shape, min, max);
            (lo - r, hi - r)
        }
        Node::Onion { shape, t } => {
            let (lo, hi) = interval(shape, min, max);
            let near = if lo >= 0.0 {
                lo
            } else if hi <= 0.0 {
                -hi
            } else {
                0.0
            };
            (near - t, lo.abs().max(hi.abs()) - t)
        }
        Node::Material { shape, .. } => interval(shape, min, max),
        _ => lipschitz(shape, min, max),
    }
}

/// `D(c) ± L·|h|` around the box's centre.
fn lipschitz(shape: &Shape, min: Vec3, max: Vec3) -> (f32, f32) {
    let (c, r) = (0.5 * (min + max), 0.5 * (max - min).length());
    let l = shape.lipschitz();
    if !(l.is_finite() && r.is_finite()) {
        return (f32::NEG_INFINITY, f32::INFINITY);
    }
    let d = shape.distance(c);
    (d - l * r, d + l * r)
}

/// A union or intersection of several: `f` applied to the lower ends and
/// to the upper ends.
fn fold(v: &[Shape], min: Vec3, max: Vec3, f: impl Fn(f32, f32) -> f32) -> (f32, f32) {
    let mut it = v.iter().map(|s| interval(s, min, max));
    let first = it.next().unwrap_or((f32::INFINITY, f32::INFINITY));
    it.fold(first, |(lo, hi), (a, b)| (f(lo, a), f(hi, b)))
}

/// A blended union, intersection or difference, written with `m`, a
/// smooth minimum that is non-decreasing in both arguments.
fn blend(op: BoolOp, a: (f32, f32), b: (f32, f32), m: impl Fn(f32, f32) -> f32) -> (f32, f32) {
    match op {
        BoolOp::Union => (m(a.0, b.0), m(a.1, b.1)),
        // -m(-a, -b): non-decreasing in a and b.
        BoolOp::Intersection => (-m(-a.0, -b.0), -m(-a.1, -b.1)),
        // -m(-a, b): non-decreasing in a, non-increasing in b.
        BoolOp::Difference => (-m(-a.0, b.1), -m(-a.1, b.0)),
    }
}

/// The primitives with tight bounds; `None` for the others.
fn primitive(p: &Primitive, min: Vec3, max: Vec3) -> Option<(f32, f32)> {
    // The nearest and farthest (|x|, |y|, |z|) over the box.
    let near = Vec3::ZERO.clamp(min, max).abs();
    let far = min.abs().max(max.abs());
    match p {
        Primitive::Sphere(_) | Primitive::Cuboid(_) | Primitive::RoundBox(_) => {
            Some((p.distance(near), p.distance(far)))
        }
        Primitive::Plane(pl) => {
            let n = pl.normal;
            let (a, b) = (n * min, n * max);
            Some((a.min(b).element_sum() - pl.offset, a.max(b).element_sum() - pl.offset))
        }
        _ => None,
    }
}
