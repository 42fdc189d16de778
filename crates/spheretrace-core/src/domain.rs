//! Domain operations ("distortion", §1.3 of the paper, left as a TODO
//! there): maps applied to the query point before the child is evaluated,
//! and offsets applied to the child's value after.
//!
//! Each operation documents what it does to the distance (exact, bound, or
//! not a bound) and its Lipschitz factor; [`Shape::lipschitz`] multiplies
//! them up the tree so the marcher can step by `D / L`.
//!
//! Twist and bend are not distance-preserving: inside a cylinder of radius R
//! around their axis they stretch space by at most a factor `s(kR)`, so
//! their Lipschitz factor is `s(kR)`, with R taken from the child's bounding
//! box. Outside that cylinder the stretch would be larger, so there the field
//! is continued by `sqrt((L·d)² + F(p')²)`, where `p'` is the nearest point of
//! the cylinder and `d = |p - p'|`. For a convex region every point of the
//! solid `s` satisfies `|p - s|² >= d² + |p' - s|²`, so the continuation
//! stays below `L` times the true distance.

use glam::{Vec2, Vec3};

use crate::aabb::Aabb;
use crate::catalog::{Exactness, Kind, OpInfo, Param};
use crate::shape::{Node, Shape};

/// Radius assumed for twist and bend of a child that is unbounded across
/// the axis; such a stretch factor is an estimate, not a bound.
pub const UNBOUNDED_RADIUS: f32 = 10.0;

/// A cylindrical region around a coordinate axis, where a twist or bend
/// stretches space by at most `factor`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stretch {
    /// The axis: 1 for y (twist), 2 for z (bend).
    pub axis: usize,
    pub radius: f32,
    /// Extent along the axis.
    pub lo: f32,
    pub hi: f32,
    /// The maximum stretch (Lipschitz factor) inside the region.
    pub factor: f32,
    /// The region's bounding box.
    pub region: Aabb,
    /// False when the child was unbounded and the radius was assumed.
    pub bounded: bool,
}

impl Stretch {
    fn new(axis: usize, child: Aabb, factor_of: impl Fn(f32) -> f32) -> Stretch {
        let (u, v) = other_axes(axis);
        let ru = child.min[u].abs().max(child.max[u].abs());
        let rv = child.min[v].abs().max(child.max[v].abs());
        let r = ru.hypot(rv);
        let bounded = r.is_finite();
        let radius = if bounded { r } else { UNBOUNDED_RADIUS };
        let (lo, hi) = (child.min[axis], child.max[axis]);
        let mut region = Aabb::new(Vec3::splat(-radius), Vec3::splat(radius));
        region.min[axis] = lo;
        region.max[axis] = hi;
        Stretch { axis, radius, lo, hi, factor: factor_of(radius), region, bounded }
    }

    /// The nearest point of the region to `p`, and the distance to it.
    #[inline]
    pub fn project(&self, p: Vec3) -> (Vec3, f32) {
        let (u, v) = other_axes(self.axis);
        let mut q = p;
        let r = Vec2::new(p[u], p[v]);
        let len = r.length();
        if len > self.radius {
            let s = self.radius / len;
            q[u] = p[u] * s;
            q[v] = p[v] * s;
        }
        q[self.axis] = p[self.axis].clamp(self.lo, self.hi);
        (q, (p - q).length())
    }
}

fn other_axes(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    }
}

/// The largest singular value of the twist's Jacobian at radius r:
/// `sqrt((t + sqrt(t² - 4))/2)` with `t = 2 + (k r)²`.
pub fn twist_stretch(k: f32, r: f32) -> f32 {
    let x2 = (k * r) as f64 * (k * r) as f64;
    let t = 2.0 + x2;
    (((t + (t * t - 4.0).max(0.0).sqrt()) / 2.0).sqrt()) as f32
}

/// A bound on the bend's stretch at radius r: `1 + |k| r`.
pub fn bend_stretch(k: f32, r: f32) -> f32 {
    1.0 + k.abs() * r
}

/// Displacement patterns, each with values in `[-1, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pattern {
    /// `sin(x)·sin(y)·sin(z)`; gradient magnitude at most 1.
    Sines,
    /// A sum of eight plane waves in fixed irrational directions, a cheap
    /// isotropic-looking noise; gradient magnitude at most 1.
    Waves,
}

/// Directions (unit), frequency multipliers and phases of [`Pattern::Waves`].
const WAVES: [([f32; 3], f32, f32); 8] = [
    ([0.577_350_3, 0.577_350_3, 0.577_350_3], 1.00, 0.0),
    ([-0.707_106_8, 0.0, 0.707_106_8], 1.31, 1.3),
    ([0.267_261_2, -0.534_522_5, 0.801_783_7], 1.73, 2.1),
    ([0.0, 0.894_427_2, -0.447_213_6], 2.11, 0.7),
    ([0.872_871_6, 0.218_217_9, -0.436_435_8], 2.57, 4.0),
    ([-0.408_248_3, -0.816_496_6, -0.408_248_3], 3.07, 5.2),
    ([0.6, 0.0, -0.8], 3.61, 3.3),
    ([-0.229_415_7, 0.688_247_2, 0.688_247_2], 4.19, 0.4),
];

impl Pattern {
    /// The pattern's value at `p` (already multiplied by the frequency).
    #[inline]
    pub fn value(&self, p: Vec3) -> f32 {
        match self {
            Pattern::Sines => p.x.sin() * p.y.sin() * p.z.sin(),
            Pattern::Waves => {
                let mut s = 0.0;
                let mut w = 0.0;
                for (d, f, ph) in WAVES {
                    let a = 1.0 / f;
                    s += a * (Vec3::from(d).dot(p) * f + ph).sin();
                    w += a;
                }
                s / w
            }
        }
    }

    /// Upper bound of `|value|`.
    pub fn max_abs(&self) -> f32 {
        1.0
    }

    /// Upper bound of `|∇value|` with respect to the scaled point.
    pub fn gradient_bound(&self) -> f32 {
        match self {
            // |∇| = sqrt(c1²s2²s3² + s1²c2²s3² + s1²s2²c3²) <= 1.
            Pattern::Sines => 1.0,
            // Each wave contributes (1/f)·f = 1, divided by Σ 1/f; the sum
            // of the wave gradients is at most 8, so the bound is 8/Σ(1/f).
            Pattern::Waves => {
                let w: f32 = WAVES.iter().map(|(_, f, _)| 1.0 / f).sum();
                8.0 / w
            }
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Pattern::Sines => "sines",
            Pattern::Waves => "waves",
        }
    }

    pub fn from_name(name: &str) -> Option<Pattern> {
        match name {
            "sines" => Some(Pattern::Sines),
            "waves" => Some(Pattern::Waves),
            _ => None,
        }
    }
}

impl Shape {
    /// Twists the shape about the y axis by `k` radians per unit of y
    /// (right-handed). Not a bound; Lipschitz factor `s(k·R)`, see the
    /// module docs.
    pub fn twist(&self, k: f32) -> Shape {
        let stretch = Stretch::new(1, self.bounds(), |r| twist_stretch(k, r));
        Shape::new(Node::Twist { shape: self.clone(), k, stretch })
    }

    /// Bends the shape in the xy plane by `k` radians per unit of x
    /// (Quilez's cheap bend). Not a bound; Lipschitz factor `1 + |k|·R`.
    pub fn bend(&self, k: f32) -> Shape {
        let stretch = Stretch::new(2, self.bounds(), |r| bend_stretch(k, r));
        Shape::new(Node::Bend { shape: self.clone(), k, stretch })
    }

    /// Infinite repetition with `period` per axis; a zero component leaves
    /// that axis alone. A bound when the child fits inside its cell.
    pub fn repeat(&self, period: Vec3) -> Shape {
        let period = period.max(Vec3::ZERO);
        Shape::new(Node::Repeat { shape: self.clone(), period })
    }

    /// Repetition limited to `2·count + 1` copies per axis, centred on the
    /// origin.
    pub fn repeat_limited(&self, period: Vec3, count: Vec3) -> Shape {
        let period = period.max(Vec3::ZERO);
        let count = count.max(Vec3::ZERO).round();
        let count = Vec3::select(period.cmpgt(Vec3::ZERO), count, Vec3::ZERO);
        Shape::new(Node::RepeatLimited { shape: self.clone(), period, count })
    }

    /// Mirrors the positive side of each flagged axis onto the negative
    /// side: `D(|x|, y, z)` for x. Exact when the child lies on the positive
    /// side.
    pub fn mirror(&self, x: bool, y: bool, z: bool) -> Shape {
        Shape::new(Node::Mirror { shape: self.clone(), axes: glam::BVec3::new(x, y, z) })
    }

    /// `count` copies of the shape around the y axis, the first one kept
    /// where it is (centred on +x). A bound when the child fits in its
    /// sector.
    pub fn polar(&self, count: u32) -> Shape {
        Shape::new(Node::Polar { shape: self.clone(), count: count.max(1) })
    }

    /// Stretches the shape by `2·h` per axis at the origin:
    /// `D(p - clamp(p, -h, h))`. Exact outside.
    pub fn elongate(&self, h: Vec3) -> Shape {
        Shape::new(Node::Elongate { shape: self.clone(), h: h.abs() })
    }

    /// Grows the shape by `r` (rounding its edges): `D - r`.
    pub fn round(&self, r: f32) -> Shape {
        Shape::new(Node::Round { shape: self.clone(), r })
    }

    /// A shell of thickness `2·t` around the surface: `|D| - t`.
    pub fn onion(&self, t: f32) -> Shape {
        Shape::new(Node::Onion { shape: self.clone(), t: t.abs() })
    }

    /// Displaces the surface by `amplitude · pattern(frequency · p)`. Not a
    /// bound; Lipschitz factor `L + amplitude·frequency·G` with G the
    /// pattern's gradient bound.
    pub fn displace(&self, pattern: Pattern, amplitude: f32, frequency: f32) -> Shape {
        Shape::new(Node::Displace { shape: self.clone(), pattern, amplitude, frequency })
    }
}

/// Evaluates `eval` at the own cell and the neighbour cell toward `p` on
/// every repeated axis, and returns the minimum, capped by the distance to
/// copies outside that block (valid when the child fits in its cell).
#[inline]
pub(crate) fn repeat_min(
    p: Vec3,
    period: Vec3,
    count: Option<Vec3>,
    lipschitz: f32,
    mut eval: impl FnMut(Vec3) -> f32,
) -> f32 {
    let mut local = p;
    let mut step = [0.0f32; 3];
    let mut cap = f32::INFINITY;
    for i in 0..3 {
        let c = period[i];
        if c <= 0.0 {
            continue;
        }
        let mut id = (p[i] / c).round();
        if let Some(n) = count {
            id = id.clamp(-n[i], n[i]);
        }
        local[i] = p[i] - c * id;
        let dir = if local[i] >= 0.0 { 1.0 } else { -1.0 };
        let nb = id + dir;
        let has_nb = count.is_none_or(|n| nb.abs() <= n[i]);
        if has_nb {
            step[i] = dir * c;
        }
        cap = cap.min(0.5 * c + local[i].abs());
    }
    let mut best = f32::INFINITY;
    for mask in 0..8u32 {
        if (0..3).any(|i| mask & (1 << i) != 0 && step[i] == 0.0) {
            continue;
        }
        let mut q = local;
        for (i, s) in step.iter().enumerate() {
            if mask & (1 << i) != 0 {
                q[i] -= s;
            }
        }
        best = best.min(eval(q));
    }
    best.min(lipschitz * cap)
}

/// Catalogue entries of the domain operations.
pub static CATALOG: &[OpInfo] = &[
    OpInfo {
        name: "twist",
        kind: Kind::Domain,
        params: &[Param { name: "k", ty: "float", doc: "radians of twist per unit of y" }],
        summary: "Twists the shape about the y axis.",
        formula: "D(cos(ky)·x - sin(ky)·z, y, sin(ky)·x + cos(ky)·z)",
        exactness: Exactness::Lipschitz,
        lipschitz: "sqrt((t + sqrt(t²-4))/2), t = 2 + (kR)², R = the child's radius about y",
        source: "Quilez \"distance functions\" (opTwist); bound derived here",
    },
    OpInfo {
        name: "bend",
        kind: Kind::Domain,
        params: &[Param { name: "k", ty: "float", doc: "radians of bend per unit of x" }],
        summary: "Bends the shape in the xy plane.",
        formula: "D(cos(kx)·x - sin(kx)·y, sin(kx)·x + cos(kx)·y, z)",
        exactness: Exactness::Lipschitz,
        lipschitz: "1 + |k|·R, R = the child's radius about z",
        source: "Quilez \"distance functions\" (opCheapBend); bound derived here",
    },
    OpInfo {
        name: "repeat",
        kind: Kind::Domain,
        params: &[Param { name: "period", ty: "vec3", doc: "cell size per axis; 0 leaves the axis alone" }],
        summary: "Infinite repetition. Evaluates the own cell and the neighbour toward p, so it is a bound whenever the child fits in its cell.",
        formula: "min over c in {id, id + sign(q)} of D(p - period·c), id = round(p/period)",
        exactness: Exactness::Bound,
        lipschitz: "1",
        source: "Quilez \"domain repetition\"",
    },
    OpInfo {
        name: "repeat_limited",
        kind: Kind::Domain,
        params: &[
            Param { name: "period", ty: "vec3", doc: "cell size per axis" },
            Param { name: "count", ty: "vec3", doc: "copies on each side of the origin per axis (2·count+1 in all)" },
        ],
        summary: "Repetition limited to a finite block of copies.",
        formula: "as repeat, with id = clamp(round(p/period), -count, count)",
        exactness: Exactness::Bound,
        lipschitz: "1",
        source: "Quilez \"domain repetition\"",
    },
    OpInfo {
        name: "mirror",
        kind: Kind::Domain,
        params: &[
            Param { name: "x", ty: "bool", doc: "mirror across x = 0" },
            Param { name: "y", ty: "bool", doc: "mirror across y = 0" },
            Param { name: "z", ty: "bool", doc: "mirror across z = 0" },
        ],
        summary: "Symmetry: the positive side of each flagged axis is mirrored onto the negative side.",
        formula: "D(|x|, y, z) (per flagged axis)",
        exactness: Exactness::Bound,
        lipschitz: "1",
        source: "Mercury hg_sdf (pMirror)",
    },
    OpInfo {
        name: "polar",
        kind: Kind::Domain,
        params: &[Param { name: "count", ty: "int", doc: "number of copies around the y axis" }],
        summary: "Polar repetition about y; evaluates the own sector and its nearer neighbour.",
        formula: "min of D(rotate(p, -a·s)) over the two nearest sectors s, a = 360°/count",
        exactness: Exactness::Bound,
        lipschitz: "1",
        source: "Mercury hg_sdf (pModPolar)",
    },
    OpInfo {
        name: "elongate",
        kind: Kind::Domain,
        params: &[Param { name: "h", ty: "vec3", doc: "half of the inserted length per axis" }],
        summary: "Stretches the shape by splitting it at the origin and inserting 2h.",
        formula: "D(p - clamp(p, -h, h))",
        exactness: Exactness::Bound,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (opElongate); exact outside",
    },
    OpInfo {
        name: "round",
        kind: Kind::Domain,
        params: &[Param { name: "r", ty: "float", doc: "rounding radius" }],
        summary: "Offsets the surface outward by r, rounding edges.",
        formula: "D - r",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (opRound); exact when D is",
    },
    OpInfo {
        name: "onion",
        kind: Kind::Domain,
        params: &[Param { name: "t", ty: "float", doc: "half thickness of the shell" }],
        summary: "Hollows the shape into a shell of thickness 2t.",
        formula: "|D| - t",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (opOnion); exact when D is",
    },
    OpInfo {
        name: "displace",
        kind: Kind::Domain,
        params: &[
            Param { name: "pattern", ty: "string", doc: "\"sines\" or \"waves\"" },
            Param { name: "amplitude", ty: "float", doc: "displacement amplitude" },
            Param { name: "frequency", ty: "float", doc: "spatial frequency" },
        ],
        summary: "Displaces the surface by a pattern in [-1, 1].",
        formula: "D + amplitude·pattern(frequency·p)",
        exactness: Exactness::Lipschitz,
        lipschitz: "L + |amplitude·frequency|·G (G = 1 for sines, 8/Σ(1/f) ≈ 1.98 for waves)",
        source: "Quilez \"distance functions\" (opDisplace); bound derived here",
    },
];
