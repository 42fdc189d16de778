//! The gradient of a field through the tree: the chain rule where it is
//! simple, central differences of the subtree elsewhere.
//!
//! Central differences of the whole field (paper eq. (15)) blur across CSG
//! seams and, for sampled grids, show every cell as a facet: the trilinear
//! interpolant's gradient jumps across cell faces. Following the tree
//! instead gives the gradient of the surface that decides the distance:
//! unions, intersections and differences take the deciding child's
//! gradient, smooth blends mix them with the blend weight, affine maps
//! transform it (`factor · M⁻ᵀ ∇D`), offsets keep it, and grids use
//! [`Grid::smooth_gradient`](crate::grid::Grid::smooth_gradient), the
//! interpolated sample gradients, which are continuous across cells.
//! Primitives and the domain maps (twist, bend, repetition, …) use central
//! differences of their own subtree with step `delta`.

use glam::Vec3;

use crate::ops::{chamfer_min, smin};
use crate::shape::{BoolOp, Node, Shape};

impl Shape {
    /// The gradient of the field at `p` through the tree (see the module
    /// docs); `delta` is the central-difference step where one is needed.
    pub fn gradient(&self, p: Vec3, delta: f32) -> Vec3 {
        gradient(self, p, delta).1
    }

    /// `(D(p), ∇D(p))`: the distance and [`Shape::gradient`] in one walk
    /// of the tree. The distance is [`Shape::distance`]'s.
    pub fn distance_and_gradient(&self, p: Vec3, delta: f32) -> (f32, Vec3) {
        if p.is_nan() {
            return (f32::NAN, Vec3::NAN);
        }
        gradient(self, p, delta)
    }

    /// The unit normal from [`Shape::gradient`], or zero where it vanishes.
    pub fn normal_smooth(&self, p: Vec3, delta: f32) -> Vec3 {
        self.gradient(p, delta).normalize_or_zero()
    }
}

/// `(D(p), ∇D(p))`.
fn gradient(shape: &Shape, p: Vec3, delta: f32) -> (f32, Vec3) {
    match shape.node() {
        Node::Grid(g) => (g.distance(p), g.smooth_gradient(p)),
        Node::Union(v) => {
            let mut best: Option<&Shape> = None;
            let mut best_d = f32::INFINITY;
            for s in v {
                let d = s.distance(p);
                if d < best_d || best.is_none() {
                    (best, best_d) = (Some(s), d);
                }
            }
            best.map_or((f32::INFINITY, Vec3::ZERO), |s| gradient(s, p, delta))
        }
        Node::Intersection(v) => {
            let mut best: Option<&Shape> = None;
            let mut best_d = f32::NEG_INFINITY;
            for s in v {
                let d = s.distance(p);
                if d > best_d || best.is_none() {
                    (best, best_d) = (Some(s), d);
                }
            }
            best.map_or((f32::INFINITY, Vec3::ZERO), |s| gradient(s, p, delta))
        }
        Node::Difference(a, b) => {
            // Only the deciding side's gradient is needed.
            let (da, db) = (a.distance(p), b.distance(p));
            if -db > da {
                let (d, g) = gradient(b, p, delta);
                (-d, -g)
            } else {
                gradient(a, p, delta)
            }
        }
        Node::Smooth { op, a, b, k } => {
            let (da, db) = (a.distance(p), b.distance(p));
            let (v, h, sb) = match op {
                BoolOp::Union => {
                    let (v, h) = smin(da, db, *k);
                    (v, h, 1.0)
                }
                BoolOp::Intersection => {
                    let (v, h) = smin(-da, -db, *k);
                    (-v, h, 1.0)
                }
                BoolOp::Difference => {
                    let (v, h) = smin(-da, db, *k);
                    (-v, h, -1.0)
                }
            };
            // Outside the blend band one weight is zero: skip that side.
            let ga = if h > 0.0 { gradient(a, p, delta).1 } else { Vec3::ZERO };
            let gb = if h < 1.0 { gradient(b, p, delta).1 } else { Vec3::ZERO };
            (v, ga * h + gb * (sb * (1.0 - h)))
        }
        Node::Chamfer { op, a, b, k } => {
            let (da, ga) = gradient(a, p, delta);
            let (db, gb) = gradient(b, p, delta);
            let (sa, sb) = match op {
                BoolOp::Union => (1.0, 1.0),
                BoolOp::Intersection => (-1.0, -1.0),
                BoolOp::Difference => (-1.0, 1.0),
            };
            // chamfer_min(sa·a, sb·b), negated back for the max forms.
            let (x, y) = (sa * da, sb * db);
            let m = chamfer_min(x, y, *k);
            let g = if m == x {
                ga * sa
            } else if m == y {
                gb * sb
            } else {
                (ga * sa + gb * sb) * std::f32::consts::FRAC_1_SQRT_2
            };
            let out = if matches!(op, BoolOp::Union) { 1.0 } else { -1.0 };
            (out * m, out * g)
        }
        Node::Transform { shape: child, inverse, factor } => {
            let (d, g) = gradient(child, inverse.transform_point3(p), delta);
            // ∇_p D(M⁻¹p) = M⁻ᵀ ∇D.
            let gp: Vec3 = (inverse.matrix3.transpose() * glam::Vec3A::from(g)).into();
            (factor * d, *factor * gp)
        }
        Node::Round { shape: child, r } => {
            let (d, g) = gradient(child, p, delta);
            (d - r, g)
        }
        Node::Onion { shape: child, t } => {
            let (d, g) = gradient(child, p, delta);
            (d.abs() - t, if d < 0.0 { -g } else { g })
        }
        Node::Material { shape: child, .. } => gradient(child, p, delta),
        // Primitives: central differences, the seven values at once.
        Node::Primitive(prim) => crate::program::primitive_gradient(prim, p, delta),
        // Domain maps: central differences of this subtree.
        _ => (shape.distance(p), shape.gradient_central(p, delta)),
    }
}
