//! Primitive distance fields, one struct per primitive.
//!
//! Every primitive is centred at the origin in its own frame (move it with
//! transforms); the axis of axial shapes (cylinders, cones, prisms) is +y.
//! Each struct's doc comment gives its formula, whether it is an exact
//! signed distance or only a bound, and its source. Values are negative
//! inside, positive outside, zero on the surface.
//!
//! Builders sanitise their parameters rather than fail: lengths and radii
//! are made non-negative with `abs`, and parameters that only make sense in
//! a range (a rounding radius no larger than the box, an angle in
//! `[0°, 180°]`) are clamped to it. Each builder documents what it does.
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
    RoundBox(RoundBox),
    BoxFrame(BoxFrame),
    Torus(Torus),
    CappedTorus(CappedTorus),
    Link(Link),
    InfiniteCylinder(InfiniteCylinder),
    Cylinder(Cylinder),
    Capsule(Capsule),
    Cone(Cone),
    CappedCone(CappedCone),
    RoundCone(RoundCone),
    Ellipsoid(Ellipsoid),
    Octahedron(Octahedron),
    Pyramid(Pyramid),
    HexPrism(HexPrism),
    TriPrism(TriPrism),
}

impl Primitive {
    /// The signed distance (or bound, see each struct) at `p`.
    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        match self {
            Primitive::Sphere(s) => s.distance(p),
            Primitive::Cuboid(s) => s.distance(p),
            Primitive::Plane(s) => s.distance(p),
            Primitive::RoundBox(s) => s.distance(p),
            Primitive::BoxFrame(s) => s.distance(p),
            Primitive::Torus(s) => s.distance(p),
            Primitive::CappedTorus(s) => s.distance(p),
            Primitive::Link(s) => s.distance(p),
            Primitive::InfiniteCylinder(s) => s.distance(p),
            Primitive::Cylinder(s) => s.distance(p),
            Primitive::Capsule(s) => s.distance(p),
            Primitive::Cone(s) => s.distance(p),
            Primitive::CappedCone(s) => s.distance(p),
            Primitive::RoundCone(s) => s.distance(p),
            Primitive::Ellipsoid(s) => s.distance(p),
            Primitive::Octahedron(s) => s.distance(p),
            Primitive::Pyramid(s) => s.distance(p),
            Primitive::HexPrism(s) => s.distance(p),
            Primitive::TriPrism(s) => s.distance(p),
        }
    }

    /// A conservative bounding box of the solid.
    pub fn bounds(&self) -> Aabb {
        match self {
            Primitive::Sphere(s) => s.bounds(),
            Primitive::Cuboid(s) => s.bounds(),
            Primitive::Plane(s) => s.bounds(),
            Primitive::RoundBox(s) => s.bounds(),
            Primitive::BoxFrame(s) => s.bounds(),
            Primitive::Torus(s) => s.bounds(),
            Primitive::CappedTorus(s) => s.bounds(),
            Primitive::Link(s) => s.bounds(),
            Primitive::InfiniteCylinder(s) => s.bounds(),
            Primitive::Cylinder(s) => s.bounds(),
            Primitive::Capsule(s) => s.bounds(),
            Primitive::Cone(s) => s.bounds(),
            Primitive::CappedCone(s) => s.bounds(),
            Primitive::RoundCone(s) => s.bounds(),
            Primitive::Ellipsoid(s) => s.bounds(),
            Primitive::Octahedron(s) => s.bounds(),
            Primitive::Pyramid(s) => s.bounds(),
            Primitive::HexPrism(s) => s.bounds(),
            Primitive::TriPrism(s) => s.bounds(),
        }
    }

    /// The catalogue entry.
    pub fn info(&self) -> &'static OpInfo {
        match self {
            Primitive::Sphere(_) => &Sphere::INFO,
            Primitive::Cuboid(_) => &Cuboid::INFO,
            Primitive::Plane(_) => &Plane::INFO,
            Primitive::RoundBox(_) => &RoundBox::INFO,
            Primitive::BoxFrame(_) => &BoxFrame::INFO,
            Primitive::Torus(_) => &Torus::INFO,
            Primitive::CappedTorus(_) => &CappedTorus::INFO,
            Primitive::Link(_) => &Link::INFO,
            Primitive::InfiniteCylinder(_) => &InfiniteCylinder::INFO,
            Primitive::Cylinder(_) => &Cylinder::INFO,
            Primitive::Capsule(_) => &Capsule::INFO,
            Primitive::Cone(_) => &Cone::INFO,
            Primitive::CappedCone(_) => &CappedCone::INFO,
            Primitive::RoundCone(_) => &RoundCone::INFO,
            Primitive::Ellipsoid(_) => &Ellipsoid::INFO,
            Primitive::Octahedron(_) => &Octahedron::INFO,
            Primitive::Pyramid(_) => &Pyramid::INFO,
            Primitive::HexPrism(_) => &HexPrism::INFO,
            Primitive::TriPrism(_) => &TriPrism::INFO,
        }
    }

    /// The Lipschitz constant L of [`Primitive::distance`]:
    /// `|D(p) - D(q)| <= L·|p - q|`. It is 1 for every primitive: exact
    /// distances and the bounds are all 1-Lipschitz.
    pub fn lipschitz(&self) -> f32 {
        // No wildcard arm: a new primitive must state its constant.
        match self {
            Primitive::Ellipsoid(_)
            | Primitive::Sphere(_)
            | Primitive::Cuboid(_)
            | Primitive::Plane(_)
            | Primitive::RoundBox(_)
            | Primitive::BoxFrame(_)
            | Primitive::Torus(_)
            | Primitive::CappedTorus(_)
            | Primitive::Link(_)
            | Primitive::InfiniteCylinder(_)
            | Primitive::Cylinder(_)
            | Primitive::Capsule(_)
            | Primitive::Cone(_)
            | Primitive::CappedCone(_)
            | Primitive::RoundCone(_)
            | Primitive::Octahedron(_)
            | Primitive::Pyramid(_)
            | Primitive::HexPrism(_)
            | Primitive::TriPrism(_) => 1.0,
        }
    }
}

/// Catalogue entries of all primitives, in documentation order.
pub static CATALOG: &[OpInfo] = &[
    Sphere::INFO,
    Cuboid::INFO,
    Plane::INFO,
    RoundBox::INFO,
    BoxFrame::INFO,
    Torus::INFO,
    CappedTorus::INFO,
    Link::INFO,
    InfiniteCylinder::INFO,
    Cylinder::INFO,
    Capsule::INFO,
    Cone::INFO,
    CappedCone::INFO,
    RoundCone::INFO,
    Ellipsoid::INFO,
    Octahedron::INFO,
    Pyramid::INFO,
    HexPrism::INFO,
    TriPrism::INFO,
];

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
into_primitive!(
    Sphere,
    Cuboid,
    Plane,
    RoundBox,
    BoxFrame,
    Torus,
    CappedTorus,
    Link,
    InfiniteCylinder,
    Cylinder,
    Capsule,
    Cone,
    CappedCone,
    RoundCone,
    Ellipsoid,
    Octahedron,
    Pyramid,
    HexPrism,
    TriPrism
);

/// Widens a bounding box whose corners involve irrational constants by a
/// relative 1e-5, so that f32 rounding of those constants (here and in the
/// distance formula) cannot put a point with `D <= 0` outside it.
fn widen(b: Aabb) -> Aabb {
    Aabb::new(b.min - 1e-5 * b.min.abs(), b.max + 1e-5 * b.max.abs())
}

/// `sqrt(3)/2`, `cos 30°`.
const SQRT3_2: f32 = 0.866_025_4;
/// `1/sqrt(3)`, `tan 30°`.
const INV_SQRT3: f32 = 0.577_350_27;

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
        params: &[Param { name: "radius", ty: "float", doc: "radius r >= 0 (0 is an empty shape, and loading warns)" }],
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

/// A sphere of radius `|radius|`.
pub fn sphere(radius: f32) -> Shape {
    prim(Sphere { radius: radius.abs() })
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

/// A box with half extents `|half|` (named `box` in scripts).
pub fn cuboid(half: Vec3) -> Shape {
    prim(Cuboid { half: half.abs() })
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

/// Box with outer half extents `b` whose edges and corners are rounded
/// with radius `r` (`r <= min(b)`).
///
/// `q = |p| - b + r; D(p) = |max(q, 0)| + min(max(q.x, q.y, q.z), 0) - r`:
/// the box with half extents `b - r`, offset by `r`. Exact (an offset of a
/// convex set). Source: Quilez, "distance functions" (sdRoundBox).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoundBox {
    /// Outer half extents (the rounding stays inside them).
    pub half: Vec3,
    pub radius: f32,
}

impl RoundBox {
    pub const INFO: OpInfo = OpInfo {
        name: "round_box",
        kind: Kind::Primitive,
        params: &[
            Param { name: "hx", ty: "float", doc: "outer half extent along x" },
            Param { name: "hy", ty: "float", doc: "outer half extent along y" },
            Param { name: "hz", ty: "float", doc: "outer half extent along z" },
            Param { name: "r", ty: "float", doc: "edge radius, clamped to [0, min(hx, hy, hz)]" },
        ],
        summary: "A box with half extents (hx, hy, hz) and edges rounded with radius r.",
        formula: "q = |p| - b + r; |max(q,0)| + min(max(q.x,q.y,q.z),0) - r",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdRoundBox)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let q = p.abs() - self.half + self.radius;
        q.max(Vec3::ZERO).length() + q.max_element().min(0.0) - self.radius
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::symmetric(self.half)
    }
}

/// A box with outer half extents `|half|` and edges rounded with radius
/// `|radius|`, clamped to the smallest half extent.
pub fn round_box(half: Vec3, radius: f32) -> Shape {
    let half = half.abs();
    prim(RoundBox { half, radius: radius.abs().min(half.min_element()) })
}

/// The twelve edges of a box: bars of square cross-section `t × t` lying
/// inside the box with outer half extents `b`.
///
/// With `e = t/2`, `p' = |p| - b`, `q = |p' + e| - e`:
/// `D(p) = min(box(p'.x, q.y, q.z), box(q.x, p'.y, q.z), box(q.x, q.y, p'.z))`
/// where `box(v) = |max(v, 0)| + min(max(v.x, v.y, v.z), 0)`: the union of
/// the three edge bars of the folded octant. Exact outside; inside it is a
/// bound, exact except in the eight corner cubes where three bars overlap
/// (the union of exact fields). Source: Quilez, "distance functions"
/// (sdBoxFrame, whose `e` is half the bar width).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxFrame {
    /// Outer half extents.
    pub half: Vec3,
    /// Width of the bars, `<= min(half)`.
    pub thickness: f32,
}

impl BoxFrame {
    pub const INFO: OpInfo = OpInfo {
        name: "box_frame",
        kind: Kind::Primitive,
        params: &[
            Param { name: "hx", ty: "float", doc: "outer half extent along x" },
            Param { name: "hy", ty: "float", doc: "outer half extent along y" },
            Param { name: "hz", ty: "float", doc: "outer half extent along z" },
            Param { name: "t", ty: "float", doc: "bar width, clamped to [0, min(hx, hy, hz)]" },
        ],
        summary: "The edges of a box with half extents (hx, hy, hz): twelve bars of square section t x t.",
        formula: "e = t/2; p' = |p| - b; q = |p'+e| - e; \
                  min(box(p'.x,q.y,q.z), box(q.x,p'.y,q.z), box(q.x,q.y,p'.z))",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdBoxFrame); exact outside, a bound inside the corners",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let e = 0.5 * self.thickness;
        let p = p.abs() - self.half;
        let q = (p + e).abs() - e;
        let bar = |v: Vec3| v.max(Vec3::ZERO).length() + v.max_element().min(0.0);
        bar(Vec3::new(p.x, q.y, q.z)).min(bar(Vec3::new(q.x, p.y, q.z))).min(bar(Vec3::new(q.x, q.y, p.z)))
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::symmetric(self.half)
    }
}

/// The frame of the box with half extents `|half|`: bars of width
/// `|thickness|`, clamped to the smallest half extent (where bars meet in
/// the middle; beyond it the fold in the formula would be wrong).
pub fn box_frame(half: Vec3, thickness: f32) -> Shape {
    let half = half.abs();
    prim(BoxFrame { half, thickness: thickness.abs().min(half.min_element()) })
}

/// Torus in the xz plane around the y axis: the points within `r` (minor)
/// of the circle of radius `R` (major).
///
/// `D(p) = |(|p.xz| - R, p.y)| - r`. Exact for `r <= R`; for a spindle
/// torus (`r > R`) exact outside and a bound inside. Source: Quilez,
/// "distance functions" (sdTorus).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Torus {
    pub major: f32,
    pub minor: f32,
}

impl Torus {
    pub const INFO: OpInfo = OpInfo {
        name: "torus",
        kind: Kind::Primitive,
        params: &[
            Param { name: "major", ty: "float", doc: "radius R of the core circle" },
            Param { name: "minor", ty: "float", doc: "radius r of the tube" },
        ],
        summary: "A torus in the xz plane around the y axis.",
        formula: "|(|p.xz| - R, p.y)| - r",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdTorus); a bound inside when r > R",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        Vec2::new(p.xz().length() - self.major, p.y).length() - self.minor
    }

    pub fn bounds(&self) -> Aabb {
        let e = self.major + self.minor;
        Aabb::symmetric(Vec3::new(e, self.minor, e))
    }
}

/// A torus with major radius `|major|` and minor radius `|minor|` in the
/// xz plane.
pub fn torus(major: f32, minor: f32) -> Shape {
    prim(Torus { major: major.abs(), minor: minor.abs() })
}

/// A torus cut to an arc, in Quilez's convention: the core circle of
/// radius `R` lies in the **xy** plane (around the z axis, unlike
/// [`Torus`]), and only its arc within the angle `θ` of +y on either side
/// is kept, with round ends. `θ = 180°` is the whole torus, `θ = 0` a
/// sphere of radius `r` at `(0, R, 0)`.
///
/// With `sc = (sin θ, cos θ)` and `p.x ← |p.x|`:
/// `k = (p.y >= |p.xy|·cos θ) ? |p.xy| : dot(p.xy, sc)`,
/// `D(p) = sqrt(|p|² + R² - 2·R·k) - r` (the distance to the arc, less r:
/// `R·k` is the largest `dot(p, c)` over the arc's points `c`). Quilez
/// decides "beyond the end of the arc" by `sc.y·p.x > sc.x·p.y`; this
/// compares angles instead (`p.xy` within θ of +y), which is the same for
/// `0 < θ < 180°` and stays right on the plane `x = 0` at θ = 0 and 180°.
/// Exact when `r <= R` and the round ends do not overlap; otherwise exact
/// outside and a bound inside. Source: Quilez, "distance functions"
/// (sdCappedTorus).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CappedTorus {
    /// `(sin θ, cos θ)` of the half-aperture θ.
    pub sc: Vec2,
    pub major: f32,
    pub minor: f32,
}

impl CappedTorus {
    pub const INFO: OpInfo = OpInfo {
        name: "capped_torus",
        kind: Kind::Primitive,
        params: &[
            Param { name: "angle", ty: "float", doc: "half-aperture θ in degrees, clamped to [0, 180]" },
            Param { name: "major", ty: "float", doc: "radius R of the core arc" },
            Param { name: "minor", ty: "float", doc: "radius r of the tube" },
        ],
        summary: "An arc of a torus in the xy plane: the directions within θ of +y, with round ends.",
        formula: "p.x = |p.x|; k = (p.y >= |p.xy| cos θ) ? |p.xy| : dot(p.xy, (sin θ, cos θ)); \
                  sqrt(|p|² + R² - 2Rk) - r",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdCappedTorus)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let p = Vec3::new(p.x.abs(), p.y, p.z);
        let (sc, ra) = (self.sc, self.major);
        let l = p.xy().length();
        let k = if p.y >= l * sc.y { l } else { p.xy().dot(sc) };
        // Rounding can make the squared distance slightly negative.
        (p.length_squared() + ra * ra - 2.0 * ra * k).max(0.0).sqrt() - self.minor
    }

    pub fn bounds(&self) -> Aabb {
        let (s, c) = (self.sc.x, self.sc.y);
        let (ra, rb) = (self.major, self.minor);
        // The arc spans x in ±R·sin(min(θ, 90°)) and y in [R·cos θ, R].
        let x = if c >= 0.0 { ra * s } else { ra };
        let min = Vec3::new(-x, ra * c, 0.0) - Vec3::splat(rb);
        let max = Vec3::new(x, ra, 0.0) + Vec3::splat(rb);
        widen(Aabb::new(min, max))
    }
}

/// An arc of a torus (see [`CappedTorus`]): `angle_degrees` is the
/// half-aperture, clamped to `[0, 180]`; the radii are made non-negative.
pub fn capped_torus(angle_degrees: f32, major: f32, minor: f32) -> Shape {
    let theta = angle_degrees.clamp(0.0, 180.0).to_radians();
    let (s, c) = theta.sin_cos();
    // sin(180°) rounds to -8.7e-8 in f32.
    prim(CappedTorus { sc: Vec2::new(s.max(0.0), c), major: major.abs(), minor: minor.abs() })
}

/// A chain link: a torus in the xy plane (core radius `R`, tube radius
/// `r`) stretched along y by `2·l`, so its straight sides run from
/// `y = -l` to `y = l`.
///
/// `q = (p.x, max(|p.y| - l, 0), p.z); D(p) = |(|q.xy| - R, q.z)| - r`.
/// Exact for `r <= R`. Source: Quilez, "distance functions" (sdLink).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    pub half_length: f32,
    pub major: f32,
    pub minor: f32,
}

impl Link {
    pub const INFO: OpInfo = OpInfo {
        name: "link",
        kind: Kind::Primitive,
        params: &[
            Param { name: "l", ty: "float", doc: "half length of the straight sides (along y)" },
            Param { name: "major", ty: "float", doc: "radius R of the core's round ends" },
            Param { name: "minor", ty: "float", doc: "radius r of the tube" },
        ],
        summary: "A chain link in the xy plane, elongated along y.",
        formula: "q = (p.x, max(|p.y| - l, 0), p.z); |(|q.xy| - R, q.z)| - r",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdLink)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let q = Vec3::new(p.x, (p.y.abs() - self.half_length).max(0.0), p.z);
        Vec2::new(q.xy().length() - self.major, q.z).length() - self.minor
    }

    pub fn bounds(&self) -> Aabb {
        let e = self.major + self.minor;
        Aabb::symmetric(Vec3::new(e, self.half_length + e, self.minor))
    }
}

/// A chain link (see [`Link`]); all lengths are made non-negative.
pub fn link(half_length: f32, major: f32, minor: f32) -> Shape {
    prim(Link { half_length: half_length.abs(), major: major.abs(), minor: minor.abs() })
}

/// Infinite cylinder of radius `r` along the y axis.
///
/// `D(p) = |p.xz| - r`. Exact. Source: Quilez, "distance functions"
/// (sdCylinder).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InfiniteCylinder {
    pub radius: f32,
}

impl InfiniteCylinder {
    pub const INFO: OpInfo = OpInfo {
        name: "infinite_cylinder",
        kind: Kind::Primitive,
        params: &[Param { name: "radius", ty: "float", doc: "radius r" }],
        summary: "An infinite cylinder of radius r along the y axis.",
        formula: "|p.xz| - r",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdCylinder)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        p.xz().length() - self.radius
    }

    pub fn bounds(&self) -> Aabb {
        let r = self.radius;
        Aabb::new(Vec3::new(-r, f32::NEG_INFINITY, -r), Vec3::new(r, f32::INFINITY, r))
    }
}

/// An infinite cylinder of radius `|radius|` along y.
pub fn infinite_cylinder(radius: f32) -> Shape {
    prim(InfiniteCylinder { radius: radius.abs() })
}

/// Capped cylinder of radius `r` along the y axis, from `y = -h` to `h`.
///
/// `d = |(|p.xz|, p.y)| - (r, h); D(p) = min(max(d.x, d.y), 0) + |max(d, 0)|`.
/// Exact. Source: Quilez, "distance functions" (sdCappedCylinder).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    pub radius: f32,
    pub half_height: f32,
}

impl Cylinder {
    pub const INFO: OpInfo = OpInfo {
        name: "cylinder",
        kind: Kind::Primitive,
        params: &[
            Param { name: "radius", ty: "float", doc: "radius r" },
            Param { name: "h", ty: "float", doc: "half height: the caps are at y = ±h" },
        ],
        summary: "A capped cylinder of radius r along the y axis, from y = -h to y = h.",
        formula: "d = |(|p.xz|, p.y)| - (r, h); min(max(d.x,d.y),0) + |max(d,0)|",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdCappedCylinder)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let d = Vec2::new(p.xz().length(), p.y).abs() - Vec2::new(self.radius, self.half_height);
        d.max_element().min(0.0) + d.max(Vec2::ZERO).length()
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::symmetric(Vec3::new(self.radius, self.half_height, self.radius))
    }
}

/// A capped cylinder along y; radius and half height are made
/// non-negative.
pub fn cylinder(radius: f32, half_height: f32) -> Shape {
    prim(Cylinder { radius: radius.abs(), half_height: half_height.abs() })
}

/// Capsule: the points within `r` of the segment from `a` to `b`.
///
/// `h = clamp(dot(p - a, b - a) / |b - a|², 0, 1); D(p) = |p - a - h·(b - a)| - r`
/// (`h = 0` when `a = b`, a sphere). Exact. Source: Quilez, "distance
/// functions" (sdCapsule).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    pub a: Vec3,
    pub b: Vec3,
    pub radius: f32,
}

impl Capsule {
    pub const INFO: OpInfo = OpInfo {
        name: "capsule",
        kind: Kind::Primitive,
        params: &[
            Param { name: "a", ty: "vec3", doc: "one end of the core segment" },
            Param { name: "b", ty: "vec3", doc: "the other end" },
            Param { name: "radius", ty: "float", doc: "radius r" },
        ],
        summary: "The points within r of the segment from a to b.",
        formula: "h = clamp(dot(p-a, b-a)/|b-a|², 0, 1); |p - a - h(b-a)| - r",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdCapsule)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let pa = p - self.a;
        let ba = self.b - self.a;
        let bb = ba.length_squared();
        let h = if bb > 0.0 { (pa.dot(ba) / bb).clamp(0.0, 1.0) } else { 0.0 };
        (pa - ba * h).length() - self.radius
    }

    pub fn bounds(&self) -> Aabb {
        let r = Vec3::splat(self.radius);
        Aabb::new(self.a.min(self.b) - r, self.a.max(self.b) + r)
    }
}

/// A capsule around the segment `a`–`b` with radius `|radius|`.
pub fn capsule(a: Vec3, b: Vec3, radius: f32) -> Shape {
    prim(Capsule { a, b, radius: radius.abs() })
}

/// Cone along the y axis: base disc of radius `r` at `y = 0`, apex at
/// `(0, h, 0)`.
///
/// With `q = (r, -h)` (the base rim seen from the apex) and
/// `w = (|p.xz|, p.y - h)`:
/// `a = w - q·clamp(dot(w, q)/|q|², 0, 1)`, `b = w - q·(clamp(w.x/q.x, 0, 1), 1)`,
/// `s = max(-(w.x·q.y - w.y·q.x), -(w.y - q.y))`,
/// `D(p) = sqrt(min(|a|², |b|²))·sign(s)`. Exact. Source: Quilez,
/// "distance functions" (sdCone, exact version; moved so the base sits at
/// the origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    pub radius: f32,
    pub height: f32,
}

impl Cone {
    pub const INFO: OpInfo = OpInfo {
        name: "cone",
        kind: Kind::Primitive,
        params: &[
            Param { name: "radius", ty: "float", doc: "radius r of the base disc (at y = 0)" },
            Param { name: "height", ty: "float", doc: "height h: the apex is at (0, h, 0)" },
        ],
        summary: "A cone with its base disc of radius r at y = 0 and its apex at (0, h, 0).",
        formula: "q = (r,-h); w = (|p.xz|, p.y-h); a = w - q clamp(dot(w,q)/|q|²,0,1); \
                  b = w - q (clamp(w.x/q.x,0,1), 1); sqrt(min(|a|²,|b|²)) sign(max(w.y q.x - w.x q.y, q.y - w.y))",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdCone, exact)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let q = Vec2::new(self.radius, -self.height);
        let w = Vec2::new(p.xz().length(), p.y - self.height);
        let qq = q.length_squared();
        let ta = if qq > 0.0 { (w.dot(q) / qq).clamp(0.0, 1.0) } else { 0.0 };
        let a = w - q * ta;
        let tb = if q.x > 0.0 { (w.x / q.x).clamp(0.0, 1.0) } else { 0.0 };
        let b = w - q * Vec2::new(tb, 1.0);
        // Quilez's k = sign(q.y) is -1 here: the apex is above the base.
        let s = (-(w.x * q.y - w.y * q.x)).max(-(w.y - q.y));
        a.length_squared().min(b.length_squared()).sqrt() * s.signum()
    }

    pub fn bounds(&self) -> Aabb {
        let r = self.radius;
        Aabb::new(Vec3::new(-r, 0.0, -r), Vec3::new(r, self.height, r))
    }
}

/// A cone with base radius `|radius|` at `y = 0` and apex at
/// `(0, |height|, 0)`.
pub fn cone(radius: f32, height: f32) -> Shape {
    prim(Cone { radius: radius.abs(), height: height.abs() })
}

/// Capped cone (frustum) along the y axis: radius `r1` at `y = -h`,
/// radius `r2` at `y = h`.
///
/// With `q = (|p.xz|, p.y)`, `k1 = (r2, h)`, `k2 = (r2 - r1, 2h)`:
/// `ca = (q.x - min(q.x, q.y < 0 ? r1 : r2), |q.y| - h)`,
/// `cb = q - k1 + k2·clamp(dot(k1 - q, k2)/|k2|², 0, 1)`,
/// `D(p) = (cb.x < 0 && ca.y < 0 ? -1 : 1)·sqrt(min(|ca|², |cb|²))`.
/// Exact. Source: Quilez, "distance functions" (sdCappedCone).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CappedCone {
    pub half_height: f32,
    pub r_bottom: f32,
    pub r_top: f32,
}

impl CappedCone {
    pub const INFO: OpInfo = OpInfo {
        name: "capped_cone",
        kind: Kind::Primitive,
        params: &[
            Param { name: "h", ty: "float", doc: "half height: the caps are at y = ±h" },
            Param { name: "r1", ty: "float", doc: "radius of the bottom cap (y = -h)" },
            Param { name: "r2", ty: "float", doc: "radius of the top cap (y = h)" },
        ],
        summary: "A frustum along the y axis, radius r1 at y = -h and r2 at y = h.",
        formula: "q = (|p.xz|, p.y); k1 = (r2, h); k2 = (r2-r1, 2h); \
                  ca = (q.x - min(q.x, q.y<0 ? r1 : r2), |q.y| - h); \
                  cb = q - k1 + k2 clamp(dot(k1-q, k2)/|k2|², 0, 1); \
                  (cb.x<0 && ca.y<0 ? -1 : 1) sqrt(min(|ca|², |cb|²))",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdCappedCone)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let (h, r1, r2) = (self.half_height, self.r_bottom, self.r_top);
        let q = Vec2::new(p.xz().length(), p.y);
        let k1 = Vec2::new(r2, h);
        let k2 = Vec2::new(r2 - r1, 2.0 * h);
        let ca = Vec2::new(q.x - q.x.min(if q.y < 0.0 { r1 } else { r2 }), q.y.abs() - h);
        let kk = k2.length_squared();
        let t = if kk > 0.0 { ((k1 - q).dot(k2) / kk).clamp(0.0, 1.0) } else { 0.0 };
        let cb = q - k1 + k2 * t;
        let s = if cb.x < 0.0 && ca.y < 0.0 { -1.0 } else { 1.0 };
        s * ca.length_squared().min(cb.length_squared()).sqrt()
    }

    pub fn bounds(&self) -> Aabb {
        let r = self.r_bottom.max(self.r_top);
        Aabb::symmetric(Vec3::new(r, self.half_height, r))
    }
}

/// A frustum along y from radius `|r_bottom|` at `y = -|half_height|` to
/// `|r_top|` at `y = |half_height|`.
pub fn capped_cone(half_height: f32, r_bottom: f32, r_top: f32) -> Shape {
    prim(CappedCone { half_height: half_height.abs(), r_bottom: r_bottom.abs(), r_top: r_top.abs() })
}

/// Round cone: the convex hull of a sphere of radius `r1` at the origin and
/// one of radius `r2` at `(0, h, 0)`.
///
/// With `b = (r1 - r2)/h`, `a = sqrt(1 - b²)`, `q = (|p.xz|, p.y)`,
/// `k = dot(q, (-b, a))`: `D(p) = |q| - r1` if `k < 0`,
/// `|q - (0, h)| - r2` if `k > a·h`, else `dot(q, (a, b)) - r1`. When one
/// sphere contains the other (`h <= |r1 - r2|`) the hull is the larger
/// sphere and `D = min(|q| - r1, |q - (0, h)| - r2)`. Exact. Source:
/// Quilez, "distance functions" (sdRoundCone).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoundCone {
    pub r_bottom: f32,
    pub r_top: f32,
    pub height: f32,
}

impl RoundCone {
    pub const INFO: OpInfo = OpInfo {
        name: "round_cone",
        kind: Kind::Primitive,
        params: &[
            Param { name: "r1", ty: "float", doc: "radius of the bottom sphere (centred at the origin)" },
            Param { name: "r2", ty: "float", doc: "radius of the top sphere (centred at (0, h, 0))" },
            Param { name: "h", ty: "float", doc: "distance between the sphere centres" },
        ],
        summary: "The convex hull of a sphere of radius r1 at the origin and one of radius r2 at (0, h, 0).",
        formula: "b = (r1-r2)/h; a = sqrt(1-b²); q = (|p.xz|, p.y); k = dot(q, (-b,a)); \
                  k < 0: |q| - r1; k > ah: |q - (0,h)| - r2; else dot(q, (a,b)) - r1",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdRoundCone)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let (r1, r2, h) = (self.r_bottom, self.r_top, self.height);
        let q = Vec2::new(p.xz().length(), p.y);
        if h <= (r1 - r2).abs() {
            // One sphere holds the other (also h = 0): no cone between them.
            return (q.length() - r1).min((q - Vec2::new(0.0, h)).length() - r2);
        }
        let b = (r1 - r2) / h;
        let a = (1.0 - b * b).sqrt();
        let k = q.dot(Vec2::new(-b, a));
        if k < 0.0 {
            return q.length() - r1;
        }
        if k > a * h {
            return (q - Vec2::new(0.0, h)).length() - r2;
        }
        q.dot(Vec2::new(a, b)) - r1
    }

    pub fn bounds(&self) -> Aabb {
        let (r1, r2, h) = (self.r_bottom, self.r_top, self.height);
        let r = r1.max(r2);
        // Either sphere may reach further in y when one holds the other.
        Aabb::new(Vec3::new(-r, (-r1).min(h - r2), -r), Vec3::new(r, r1.max(h + r2), r))
    }
}

/// A round cone (see [`RoundCone`]); radii and height are made
/// non-negative.
pub fn round_cone(r_bottom: f32, r_top: f32, height: f32) -> Shape {
    prim(RoundCone { r_bottom: r_bottom.abs(), r_top: r_top.abs(), height: height.abs() })
}

/// Ellipsoid with semi-axes `r = (rx, ry, rz)` along x, y and z.
///
/// The exact signed distance. The nearest surface point of `p` is
/// `x_i = p_i·r_i²/(r_i² + t)`, where `t` is the root of
/// `g(t) = Σ (p_i·r_i/(r_i² + t))² - 1` in `t > -min(r)²`; `g` is convex and
/// decreasing there, so Newton's method started left of the root converges
/// monotonically. It is solved in f64 after folding `p` into the first
/// octant, with the degenerate cases of points on the coordinate planes
/// handled as in Eberly, "Distance from a point to an ellipse, an
/// ellipsoid, or a hyperellipsoid" (Geometric Tools, 2013).
///
/// Quilez's cheap `k0(k0-1)/k1` is a bound whose Lipschitz constant grows
/// with the axis ratio (37 for 10:1), which would slow the march of a whole
/// scene; the exact distance costs a few Newton steps of this node only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipsoid {
    /// Semi-axes, each `> 0`.
    pub radii: Vec3,
}

impl Ellipsoid {
    pub const INFO: OpInfo = OpInfo {
        name: "ellipsoid",
        kind: Kind::Primitive,
        params: &[
            Param { name: "rx", ty: "float", doc: "semi-axis along x" },
            Param { name: "ry", ty: "float", doc: "semi-axis along y" },
            Param { name: "rz", ty: "float", doc: "semi-axis along z" },
        ],
        summary: "An ellipsoid with semi-axes (rx, ry, rz), centred at the origin.",
        formula: "|p - x|, x_i = p_i r_i²/(r_i² + t), Σ (p_i r_i/(r_i² + t))² = 1 (Newton, f64)",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Eberly, \"Distance from a point to an ellipse, an ellipsoid, or a hyperellipsoid\"",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        ellipsoid_distance(p.as_dvec3().abs(), self.radii.as_dvec3()) as f32
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::symmetric(self.radii)
    }
}

/// Signed distance from `y` (first octant) to the ellipsoid with semi-axes
/// `e`.
fn ellipsoid_distance(y: glam::DVec3, e: glam::DVec3) -> f64 {
    let z = y / e;
    let g0 = z.length_squared() - 1.0;
    let sign = if g0 < 0.0 { -1.0 } else { 1.0 };
    if g0 == 0.0 {
        return 0.0;
    }
    let e2 = e * e;
    let m = e2.min_element();
    // Components on a coordinate plane (y_i = 0) take part only through the
    // other axes, unless the nearest point leaves that plane (the interior
    // "focal" case, handled by the closed form below).
    let f = |t: f64| {
        let q = y * e / (e2 + glam::DVec3::splat(t));
        q.length_squared() - 1.0
    };
    let df = |t: f64| {
        let d = e2 + glam::DVec3::splat(t);
        let q = y * e / d;
        -2.0 * (q * q / d).element_sum()
    };
    // Bracket the root: g(a) > 0 > g(b). g(t) < 0 for t >= |y|·max(e).
    let mut b = (y.length() * e.max_element()).max(1e-300);
    while f(b) >= 0.0 {
        b *= 2.0;
    }
    // Just right of the pole t = -m, g > 0 unless the pole axis has
    // y_k = 0; then (inside) the nearest point may leave that plane.
    let mut a = -m + 1e-12 * m;
    if f(a) <= 0.0 {
        return sign * ellipsoid_focal(y, e);
    }
    // One Newton step from b lands left of the root (g is convex).
    let nb = b - f(b) / df(b);
    if nb > a && f(nb) > 0.0 {
        a = nb;
    }
    // Newton from the left never overshoots; bisection guarantees progress
    // where Newton creeps (next to the pole).
    for _ in 0..100 {
        let ga = f(a);
        let newton = a - ga / df(a);
        let mid = 0.5 * (a + b);
        if f(mid) > 0.0 {
            a = mid.max(newton.min(b));
        } else {
            b = mid;
            a = a.max(newton.min(mid));
        }
        if b - a <= 1e-14 * b.abs().max(m) || ga <= 1e-15 {
            break;
        }
    }
    let t = a;
    let x = y * e2 / (e2 + glam::DVec3::splat(t));
    sign * (y - x).length()
}

/// The nearest-point case where `p` lies on the plane of the smallest axis
/// (`y_k = 0`) inside the ellipsoid's focal region: the nearest point has
/// `t = -e_k²` and leaves the plane (Eberly's closed form).
fn ellipsoid_focal(y: glam::DVec3, e: glam::DVec3) -> f64 {
    let e2 = e * e;
    let k = if e2.x <= e2.y && e2.x <= e2.z {
        0
    } else if e2.y <= e2.z {
        1
    } else {
        2
    };
    let m = e2[k];
    let mut x = glam::DVec3::ZERO;
    let mut rest = 1.0;
    for i in 0..3 {
        if i == k {
            continue;
        }
        let denom = e2[i] - m;
        x[i] = if denom > 0.0 { y[i] * e2[i] / denom } else { 0.0 };
        rest -= (x[i] / e[i]).powi(2);
    }
    x[k] = e[k] * rest.max(0.0).sqrt();
    (y - x).length()
}

/// An ellipsoid with semi-axes `|radii|`, each at least `1e-6` (a zero
/// semi-axis would divide by zero).
pub fn ellipsoid(radii: Vec3) -> Shape {
    prim(Ellipsoid { radii: radii.abs().max(Vec3::splat(1e-6)) })
}

/// Regular octahedron with vertices at `±s` on each axis: `|x|+|y|+|z| <= s`.
///
/// With `p ← |p|` and `m = p.x + p.y + p.z - s`: if `3·p_i >= m` for all
/// `i` the nearest feature is a face and `D(p) = m/√3`; otherwise, with `q`
/// the coordinates rotated so that `3·q.x < m`,
/// `k = clamp((q.z - q.y + s)/2, 0, s)` and `D(p) = |(q.x, q.y - s + k, q.z - k)|`
/// (distance to an edge). Exact. Source: Quilez, "distance functions"
/// (sdOctahedron, exact version).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Octahedron {
    /// Distance from the centre to each vertex.
    pub size: f32,
}

impl Octahedron {
    pub const INFO: OpInfo = OpInfo {
        name: "octahedron",
        kind: Kind::Primitive,
        params: &[Param { name: "s", ty: "float", doc: "distance from the centre to each vertex" }],
        summary: "The regular octahedron |x| + |y| + |z| <= s.",
        formula: "p = |p|; m = p.x+p.y+p.z-s; face: m/sqrt(3); \
                  else q = p rotated so 3q.x < m, k = clamp((q.z-q.y+s)/2, 0, s), |(q.x, q.y-s+k, q.z-k)|",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdOctahedron, exact)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let p = p.abs();
        let s = self.size;
        let m = p.x + p.y + p.z - s;
        let q = if 3.0 * p.x < m {
            p
        } else if 3.0 * p.y < m {
            p.yzx()
        } else if 3.0 * p.z < m {
            p.zxy()
        } else {
            return m * INV_SQRT3;
        };
        let k = (0.5 * (q.z - q.y + s)).clamp(0.0, s);
        Vec3::new(q.x, q.y - s + k, q.z - k).length()
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::symmetric(Vec3::splat(self.size))
    }
}

/// A regular octahedron with vertices at `±|s|` on the axes.
pub fn octahedron(s: f32) -> Shape {
    prim(Octahedron { size: s.abs() })
}

/// Square pyramid: base `[-b, b]²` in the plane `y = 0`, apex at `(0, h, 0)`.
///
/// Quilez's pyramid has a unit base; this one is it scaled by `c = 2b`:
/// `D(p) = c·pyr(p/c, h/c)` with, for `p ← (|p.x|, p.y, |p.z|)` sorted so
/// `p.x >= p.z`, `p.xz -= 0.5`, `m2 = h² + 1/4`,
/// `q = (p.z, h·p.y - p.x/2, h·p.x + p.y/2)`, `s = max(-q.x, 0)`,
/// `t = clamp((q.y - p.z/2)/(m2 + 1/4), 0, 1)`,
/// `a = m2·(q.x + s)² + q.y²`, `b' = m2·(q.x + t/2)² + (q.y - m2·t)²`,
/// `d2 = min(q.y, -q.x·m2 - q.y/2) > 0 ? 0 : min(a, b')`,
/// `pyr = sqrt((d2 + q.z²)/m2)·sign(max(q.z, -p.y))`. That magnitude is
/// the distance to the nearest sloping face only, too large where the base
/// is nearer (below it, and inside just above it: at `(0, -1, 0)` with
/// `h = 1` it gives 1.118 for a true 1), so the magnitude used is
/// `min(pyr, |(max(p.x, 0), p.y, max(p.z, 0))|)` with the distance to the
/// base square (in the shifted, folded frame): the distance to the nearest
/// face of a convex body. Exact. Source: Quilez, "distance functions"
/// (sdPyramid), with the base face added.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pyramid {
    /// Half the side of the square base.
    pub half_base: f32,
    pub height: f32,
}

impl Pyramid {
    pub const INFO: OpInfo = OpInfo {
        name: "pyramid",
        kind: Kind::Primitive,
        params: &[
            Param { name: "b", ty: "float", doc: "half side of the square base (at y = 0)" },
            Param { name: "h", ty: "float", doc: "height: the apex is at (0, h, 0)" },
        ],
        summary: "A square pyramid with base [-b, b]² at y = 0 and apex at (0, h, 0).",
        formula: "c = 2b; c * pyr(p/c, h/c) with Quilez's unit-base sdPyramid, \
                  its magnitude capped by the distance to the base square",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdPyramid)",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let c = 2.0 * self.half_base;
        let h = self.height / c;
        let p = p / c;
        let m2 = h * h + 0.25;
        let (mut x, mut z) = (p.x.abs(), p.z.abs());
        if z > x {
            std::mem::swap(&mut x, &mut z);
        }
        x -= 0.5;
        z -= 0.5;
        let y = p.y;
        let q = Vec3::new(z, h * y - 0.5 * x, h * x + 0.5 * y);
        let s = (-q.x).max(0.0);
        let t = ((q.y - 0.5 * z) / (m2 + 0.25)).clamp(0.0, 1.0);
        let a = m2 * (q.x + s) * (q.x + s) + q.y * q.y;
        let b = m2 * (q.x + 0.5 * t) * (q.x + 0.5 * t) + (q.y - m2 * t) * (q.y - m2 * t);
        let d2 = if q.y.min(-q.x * m2 - q.y * 0.5) > 0.0 { 0.0 } else { a.min(b) };
        let sloping = ((d2 + q.z * q.z) / m2).sqrt();
        let base = Vec3::new(x.max(0.0), y, z.max(0.0)).length();
        c * sloping.min(base) * q.z.max(-y).signum()
    }

    pub fn bounds(&self) -> Aabb {
        let b = self.half_base;
        Aabb::new(Vec3::new(-b, 0.0, -b), Vec3::new(b, self.height, b))
    }
}

/// A square pyramid (see [`Pyramid`]): `|half_base|`, at least `1e-6` (the
/// formula divides by it), and `|height|`.
pub fn pyramid(half_base: f32, height: f32) -> Shape {
    prim(Pyramid { half_base: half_base.abs().max(1e-6), height: height.abs() })
}

/// Hexagonal prism along the **y** axis: the regular hexagon with apothem
/// (inradius) `r` in the xz plane, flat sides facing ±z and vertices at
/// `x = ±2r/√3`, extruded from `y = -l` to `l`.
///
/// Quilez's prism runs along z; this one evaluates it at `(p.x, p.z, p.y)`.
/// With `k = (-√3/2, 1/2, 1/√3)`, `q = |(p.x, p.z)|`,
/// `q -= 2·min(dot(k.xy, q), 0)·k.xy`,
/// `d = (|q - (clamp(q.x, -k.z·r, k.z·r), r)|·sign(q.y - r), |p.y| - l)`,
/// `D(p) = min(max(d.x, d.y), 0) + |max(d, 0)|`. Exact. Source: Quilez,
/// "distance functions" (sdHexPrism).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HexPrism {
    /// Apothem: distance from the axis to each flat side.
    pub radius: f32,
    pub half_length: f32,
}

impl HexPrism {
    pub const INFO: OpInfo = OpInfo {
        name: "hex_prism",
        kind: Kind::Primitive,
        params: &[
            Param { name: "r", ty: "float", doc: "apothem: distance from the axis to the flat sides (facing ±z)" },
            Param { name: "l", ty: "float", doc: "half length: the caps are at y = ±l" },
        ],
        summary: "A hexagonal prism along the y axis; the hexagon has apothem r and vertices on ±x.",
        formula: "k = (-sqrt(3)/2, 1/2, 1/sqrt(3)); q = |p.xz|; q -= 2 min(dot(k.xy,q),0) k.xy; \
                  d = (|q - (clamp(q.x, -k.z r, k.z r), r)| sign(q.y - r), |p.y| - l); \
                  min(max(d.x,d.y),0) + |max(d,0)|",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdHexPrism), axis moved from z to y",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        const K: Vec3 = Vec3::new(-SQRT3_2, 0.5, INV_SQRT3);
        let r = self.radius;
        let mut q = p.xz().abs();
        q -= 2.0 * K.xy().dot(q).min(0.0) * K.xy();
        let edge = K.z * r;
        let side = (q - Vec2::new(q.x.clamp(-edge, edge), r)).length() * (q.y - r).signum();
        let d = Vec2::new(side, p.y.abs() - self.half_length);
        d.max_element().min(0.0) + d.max(Vec2::ZERO).length()
    }

    pub fn bounds(&self) -> Aabb {
        let r = self.radius;
        widen(Aabb::symmetric(Vec3::new(2.0 * INV_SQRT3 * r, self.half_length, r)))
    }
}

/// A hexagonal prism along y (see [`HexPrism`]); apothem and half length
/// are made non-negative.
pub fn hex_prism(radius: f32, half_length: f32) -> Shape {
    prim(HexPrism { radius: radius.abs(), half_length: half_length.abs() })
}

/// Triangular prism along the **y** axis: the equilateral triangle with
/// circumradius `r` (inradius `r/2`) in the xz plane, centred on the axis
/// with a vertex at `(0, 0, r)` and the opposite side at `z = -r/2`,
/// extruded from `y = -l` to `l`.
///
/// Quilez's prism runs along z; this one evaluates it at `(p.x, p.z, p.y)`:
/// `D(p) = max(|p.y| - l, max(|p.x|·√3/2 + p.z/2, -p.z) - r/2)`, the largest
/// signed distance to the five bounding planes. A bound: exact inside, an
/// underestimate outside near the edges. Source: Quilez, "distance
/// functions" (sdTriPrism).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriPrism {
    /// Circumradius: distance from the axis to each edge of the prism.
    pub radius: f32,
    pub half_length: f32,
}

impl TriPrism {
    pub const INFO: OpInfo = OpInfo {
        name: "tri_prism",
        kind: Kind::Primitive,
        params: &[
            Param { name: "r", ty: "float", doc: "circumradius of the triangle (a vertex is at z = r)" },
            Param { name: "l", ty: "float", doc: "half length: the caps are at y = ±l" },
        ],
        summary: "A triangular prism along the y axis; the triangle has circumradius r and a vertex on +z.",
        formula: "max(|p.y| - l, max(|p.x| sqrt(3)/2 + p.z/2, -p.z) - r/2)",
        exactness: Exactness::Bound,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (sdTriPrism), axis moved from z to y",
    };

    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let tri = (p.x.abs() * SQRT3_2 + p.z * 0.5).max(-p.z) - 0.5 * self.radius;
        (p.y.abs() - self.half_length).max(tri)
    }

    pub fn bounds(&self) -> Aabb {
        let r = self.radius;
        let x = SQRT3_2 * r;
        widen(Aabb::new(Vec3::new(-x, -self.half_length, -0.5 * r), Vec3::new(x, self.half_length, r)))
    }
}

/// A triangular prism along y (see [`TriPrism`]); circumradius and half
/// length are made non-negative.
pub fn tri_prism(radius: f32, half_length: f32) -> Shape {
    prim(TriPrism { radius: radius.abs(), half_length: half_length.abs() })
}
