//! Primitive distance fields, one struct per primitive.
//!
//! Every primitive is centred at the origin in its own frame (move it with
//! transforms). Each struct's doc comment gives its formula, whether it is
//! an exact signed distance or only a bound, and its source. Values are
//! negative inside, positive outside, zero on the surface.
//!
//! The same list feeds the catalogue ([`CATALOG`]), the scripting API and
//! `docs/operators.md`.

use glam::{Vec2, Vec3, Vec3Swizzles};

use crate::aabb::Aabb;
use crate::catalog::{Exactness, Kind, OpInfo, Param};
use crate::shape::{Node, Shape};

/// A primitive of the shape tree.
#[derive(Clone, Debug, PartialEq)]
pub enum Primitive {
    Sphere(Sphere),
    Cuboid(Cuboid),
    Plane(Plane),
}

impl Primitive {
    /// The signed distance (or bound, see each struct) at `p`.
    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        match self {
            Primitive::Sphere(s) => s.distance(p),
            Primitive::Cuboid(s) => s.distance(p),
            Primitive::Plane(s) => s.distance(p),
        }
    }

    /// A conservative bounding box of the solid.
    pub fn bounds(&self) -> Aabb {
        match self {
            Primitive::Sphere(s) => s.bounds(),
            Primitive::Cuboid(s) => s.bounds(),
            Primitive::Plane(s) => s.bounds(),
        }
    }

    /// The catalogue entry.
    pub fn info(&self) -> &'static OpInfo {
        match self {
            Primitive::Sphere(_) => &Sphere::INFO,
            Primitive::Cuboid(_) => &Cuboid::INFO,
            Primitive::Plane(_) => &Plane::INFO,
        }
    }

    /// The Lipschitz constant of [`Primitive::distance`] (1 for exact
    /// distances and for bounds).
    pub fn lipschitz(&self) -> f32 {
        1.0
    }
}

/// Catalogue entries of all primitives, in documentation order.
pub static CATALOG: &[OpInfo] = &[Sphere::INFO, Cuboid::INFO, Plane::INFO];

fn prim(p: impl Into<Primitive>) -> Shape {
    Shape::new(Node::Primitive(p.into()))
}

macro_rules! into_primitive {
    ($($t:ident),*) => {$(
        impl From<$t> for Primitive {
            fn from(v: $t) -> Primitive { Primitive::$t(v) }
        }
    )*};
}
into_primitive!(Sphere, Cuboid, Plane);

// ---------------------------------------------------------------------------

/// Sphere of radius `r` centred at the origin.
///
/// `D(p) = |p| - r`. Exact. Source: Hart 1994; Quilez, "distance functions".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub radius: f32,
}

impl Sphere {
    pub const INFO: OpInfo = OpInfo {
        name: "sphere",
        kind: Kind::Primitive,
        params: &[Param { name: "radius", ty: "float", doc: "radius r > 0" }],
        summary: "A sphere of radius r centred at the origin.",
        formula: "|p| - r",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Hart 1994, Quilez \"distance functions\"",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        p.length() - self.radius
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::symmetric(Vec3::splat(self.radius))
    }
}

/// A sphere of radius `radius` centred at the origin.
pub fn sphere(radius: f32) -> Shape {
    prim(Sphere { radius })
}

/// Axis-aligned box with half extents `b`, centred at the origin.
///
/// `q = |p| - b; D(p) = |max(q, 0)| + min(max(q.x, q.y, q.z), 0)`. Exact.
/// Source: Quilez, "distance functions" (sdBox).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    pub half: Vec3,
}

impl Cuboid {
    pub const INFO: OpInfo = OpInfo {
        name: "box",
        kind: Kind::Primitive,
        params: &[
            Param { name: "hx", ty: "float", doc: "half extent along x" },
            Param { name: "hy", ty: "float", doc: "half extent along y" },
            Param { name: "hz", ty: "float", doc: "half extent along z" },
        ],
        summary: "An axis-aligned box with half extents (hx, hy, hz), centred at the origin.",
        formula: "q = |p| - b; |max(q,0)| + min(max(q.x,q.y,q.z),0)",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdBox)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let q = p.abs() - self.half;
        q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::symmetric(self.half)
    }
}

/// A box with half extents `half` (named `box` in scripts).
pub fn cuboid(half: Vec3) -> Shape {
    prim(Cuboid { half })
}

/// Plane with unit normal `n` and offset `h`: the surface is `dot(p, n) = h`
/// and the solid is the half-space on the side opposite `n`.
///
/// `D(p) = dot(p, n) - h`. Exact. Source: Quilez, "distance functions".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal, pointing out of the solid.
    pub normal: Vec3,
    pub offset: f32,
}

impl Plane {
    pub const INFO: OpInfo = OpInfo {
        name: "plane",
        kind: Kind::Primitive,
        params: &[
            Param { name: "normal", ty: "vec3", doc: "outward normal n (normalised on construction)" },
            Param { name: "h", ty: "float", doc: "offset: the surface is dot(p, n) = h" },
        ],
        summary: "The half-space dot(p, n) <= h; its surface is the plane dot(p, n) = h.",
        formula: "dot(p, n) - h",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdPlane)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        p.dot(self.normal) - self.offset
    }

    pub fn bounds(&self) -> Aabb {
        // A half-space aligned with an axis is bounded on one side.
        let mut b = Aabb::INFINITE;
        for i in 0..3 {
            let n = self.normal;
            let others = (0..3).filter(|&j| j != i).all(|j| n[j] == 0.0);
            if others && n[i] != 0.0 {
                let v = self.offset / n[i];
                if n[i] > 0.0 {
                    b.max[i] = v;
                } else {
                    b.min[i] = v;
                }
            }
        }
        b
    }
}

/// The half-space `dot(p, n̂) <= h`. `normal` is normalised; a zero normal
/// gives +y.
pub fn plane(normal: Vec3, h: f32) -> Shape {
    let normal = normal.try_normalize().unwrap_or(Vec3::Y);
    prim(Plane { normal, offset: h })
}

#[allow(dead_code)]
fn _unused(_: Vec2, p: Vec3) -> Vec2 {
    p.xz()
}
