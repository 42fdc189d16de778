//! Combining distance fields (§1.1 of the paper): union, intersection,
//! difference, and their smooth and chamfered forms.

use std::ops::{BitAnd, BitOr, Sub};

use crate::catalog::{Exactness, Kind, OpInfo, Param};
use crate::shape::{BoolOp, Node, Shape};

/// Union of any number of shapes: `min(D1, ..., DN)`, equation (3).
/// An empty union is empty space (+inf everywhere).
pub fn union(shapes: impl IntoIterator<Item = Shape>) -> Shape {
    let mut v = Vec::new();
    for s in shapes {
        // Flatten nested unions so N-ary trees stay shallow.
        match s.node() {
            Node::Union(inner) => v.extend(inner.iter().cloned()),
            _ => v.push(s),
        }
    }
    if v.len() == 1 {
        return v.pop().unwrap();
    }
    Shape::new(Node::Union(v))
}

/// Intersection of any number of shapes: `max(D1, ..., DN)`, equation (4).
/// An empty intersection is empty space.
pub fn intersection(shapes: impl IntoIterator<Item = Shape>) -> Shape {
    let mut v = Vec::new();
    for s in shapes {
        match s.node() {
            Node::Intersection(inner) => v.extend(inner.iter().cloned()),
            _ => v.push(s),
        }
    }
    if v.len() == 1 {
        return v.pop().unwrap();
    }
    Shape::new(Node::Intersection(v))
}

/// `a` with `b` removed: `max(Da, -Db)`.
pub fn difference(a: &Shape, b: &Shape) -> Shape {
    Shape::new(Node::Difference(a.clone(), b.clone()))
}

impl Shape {
    /// Union with `other` (also `a | b`).
    pub fn union(&self, other: &Shape) -> Shape {
        union([self.clone(), other.clone()])
    }

    /// Intersection with `other` (also `a & b`).
    pub fn intersection(&self, other: &Shape) -> Shape {
        intersection([self.clone(), other.clone()])
    }

    /// This shape with `other` removed (also `a - b`).
    pub fn difference(&self, other: &Shape) -> Shape {
        difference(self, other)
    }

    /// Smooth union with blend radius `k` (polynomial smooth minimum).
    /// `k <= 0` gives the plain union.
    pub fn smooth_union(&self, other: &Shape, k: f32) -> Shape {
        self.blend(BoolOp::Union, other, k, false)
    }

    /// Smooth intersection with blend radius `k`.
    pub fn smooth_intersection(&self, other: &Shape, k: f32) -> Shape {
        self.blend(BoolOp::Intersection, other, k, false)
    }

    /// Smooth difference with blend radius `k`.
    pub fn smooth_difference(&self, other: &Shape, k: f32) -> Shape {
        self.blend(BoolOp::Difference, other, k, false)
    }

    /// Chamfered union: a 45° bevel of size `k` where the shapes meet.
    pub fn chamfer_union(&self, other: &Shape, k: f32) -> Shape {
        self.blend(BoolOp::Union, other, k, true)
    }

    /// Chamfered intersection with bevel size `k`.
    pub fn chamfer_intersection(&self, other: &Shape, k: f32) -> Shape {
        self.blend(BoolOp::Intersection, other, k, true)
    }

    /// Chamfered difference with bevel size `k`.
    pub fn chamfer_difference(&self, other: &Shape, k: f32) -> Shape {
        self.blend(BoolOp::Difference, other, k, true)
    }

    fn blend(&self, op: BoolOp, other: &Shape, k: f32, chamfer: bool) -> Shape {
        // NaN and non-positive radii give the sharp operation.
        if k.is_nan() || k <= 0.0 {
            return match op {
                BoolOp::Union => self.union(other),
                BoolOp::Intersection => self.intersection(other),
                BoolOp::Difference => self.difference(other),
            };
        }
        let (a, b) = (self.clone(), other.clone());
        Shape::new(if chamfer { Node::Chamfer { op, a, b, k } } else { Node::Smooth { op, a, b, k } })
    }
}

/// Polynomial smooth minimum of `a` and `b` with radius `k > 0`, and the
/// blend weight `h` of `a` (1: all `a`, 0: all `b`).
///
/// `h = clamp(0.5 + 0.5·(b - a)/k, 0, 1); smin = mix(b, a, h) - k·h·(1 - h)`.
/// `smin <= min(a, b)` and `smin >= min(a, b) - k/4`; its gradient with
/// respect to `(a, b)` is `(h, 1 - h)`, so it is no steeper than its inputs.
#[inline]
pub fn smin(a: f32, b: f32, k: f32) -> (f32, f32) {
    let h = (0.5 + 0.5 * (b - a) / k).clamp(0.0, 1.0);
    (b + (a - b) * h - k * h * (1.0 - h), h)
}

/// Chamfered minimum (hg_sdf `fOpUnionChamfer`):
/// `min(min(a, b), (a + b - k)·sqrt(1/2))`.
#[inline]
pub fn chamfer_min(a: f32, b: f32, k: f32) -> f32 {
    a.min(b).min((a + b - k) * std::f32::consts::FRAC_1_SQRT_2)
}

impl BitOr for Shape {
    type Output = Shape;
    fn bitor(self, rhs: Shape) -> Shape {
        union([self, rhs])
    }
}
impl BitOr for &Shape {
    type Output = Shape;
    fn bitor(self, rhs: &Shape) -> Shape {
        self.union(rhs)
    }
}
impl BitAnd for Shape {
    type Output = Shape;
    fn bitand(self, rhs: Shape) -> Shape {
        intersection([self, rhs])
    }
}
impl BitAnd for &Shape {
    type Output = Shape;
    fn bitand(self, rhs: &Shape) -> Shape {
        self.intersection(rhs)
    }
}
impl Sub for Shape {
    type Output = Shape;
    fn sub(self, rhs: Shape) -> Shape {
        difference(&self, &rhs)
    }
}
impl Sub for &Shape {
    type Output = Shape;
    fn sub(self, rhs: &Shape) -> Shape {
        difference(self, rhs)
    }
}

const AB: &[Param] =
    &[Param { name: "a", ty: "shape", doc: "first operand" }, Param { name: "b", ty: "shape", doc: "second operand" }];
const ABK: &[Param] = &[
    Param { name: "a", ty: "shape", doc: "first operand" },
    Param { name: "b", ty: "shape", doc: "second operand" },
    Param { name: "k", ty: "float", doc: "blend radius (0 gives the sharp operation)" },
];
const SHAPES: &[Param] = &[Param { name: "shapes...", ty: "shapes", doc: "any number of operands" }];

/// Catalogue entries of the combinators.
pub static CATALOG: &[OpInfo] = &[
    OpInfo {
        name: "union",
        kind: Kind::Combinator,
        params: SHAPES,
        summary: "Union of N shapes (also `a | b`). Equation (3) of the paper.",
        formula: "min(D1, ..., DN)",
        exactness: Exactness::Exact,
        lipschitz: "max of the operands' (exact outside, a bound inside)",
        source: "Hart 1994; paper eq. (3)",
    },
    OpInfo {
        name: "intersection",
        kind: Kind::Combinator,
        params: SHAPES,
        summary: "Intersection of N shapes (also `a & b`). Equation (4) of the paper.",
        formula: "max(D1, ..., DN)",
        exactness: Exactness::Bound,
        lipschitz: "max of the operands' (exact inside, a bound outside)",
        source: "Hart 1994; paper eq. (4)",
    },
    OpInfo {
        name: "difference",
        kind: Kind::Combinator,
        params: AB,
        summary: "`a` with `b` removed (also `a - b`).",
        formula: "max(Da, -Db)",
        exactness: Exactness::Bound,
        lipschitz: "max of the operands'",
        source: "Hart 1994",
    },
    OpInfo {
        name: "smooth_union",
        kind: Kind::Combinator,
        params: ABK,
        summary: "Union with a rounded fillet of radius about k where the shapes meet.",
        formula: "h = clamp(0.5 + 0.5(Db - Da)/k, 0, 1); mix(Db, Da, h) - k h (1 - h)",
        exactness: Exactness::Bound,
        lipschitz: "max of the operands'",
        source: "Quilez, \"smooth minimum\" (polynomial smin)",
    },
    OpInfo {
        name: "smooth_intersection",
        kind: Kind::Combinator,
        params: ABK,
        summary: "Intersection with a rounded edge of radius about k.",
        formula: "-smin(-Da, -Db, k)",
        exactness: Exactness::Bound,
        lipschitz: "max of the operands'",
        source: "Quilez, \"smooth minimum\"",
    },
    OpInfo {
        name: "smooth_difference",
        kind: Kind::Combinator,
        params: ABK,
        summary: "Difference with a rounded edge of radius about k.",
        formula: "-smin(-Da, Db, k)",
        exactness: Exactness::Bound,
        lipschitz: "max of the operands'",
        source: "Quilez, \"smooth minimum\"",
    },
    OpInfo {
        name: "chamfer_union",
        kind: Kind::Combinator,
        params: ABK,
        summary: "Union with a 45-degree chamfer of size k.",
        formula: "min(min(Da, Db), (Da + Db - k)·sqrt(1/2))",
        exactness: Exactness::Lipschitz,
        lipschitz: "sqrt(2) × max of the operands'",
        source: "Mercury hg_sdf, fOpUnionChamfer",
    },
    OpInfo {
        name: "chamfer_intersection",
        kind: Kind::Combinator,
        params: ABK,
        summary: "Intersection with a 45-degree chamfer of size k.",
        formula: "max(max(Da, Db), (Da + Db + k)·sqrt(1/2))",
        exactness: Exactness::Lipschitz,
        lipschitz: "sqrt(2) × max of the operands'",
        source: "Mercury hg_sdf, fOpIntersectionChamfer",
    },
    OpInfo {
        name: "chamfer_difference",
        kind: Kind::Combinator,
        params: ABK,
        summary: "Difference with a 45-degree chamfer of size k.",
        formula: "chamfer_intersection(Da, -Db, k)",
        exactness: Exactness::Lipschitz,
        lipschitz: "sqrt(2) × max of the operands'",
        source: "Mercury hg_sdf, fOpDifferenceChamfer",
    },
];
