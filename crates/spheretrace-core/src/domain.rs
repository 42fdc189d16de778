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
//! their Lipschitz factor is `L = L_child·s(kR)`, with R taken from the
//! child's bounding box. Outside that cylinder the stretch would be larger,
//! so there the field is continued by `sqrt(d² + F(p')²)`, where `p'` is
//! the nearest point of the cylinder, `d = |p - p'|` and `F(p')` the
//! twisted child's value there. The cylinder is convex and holds the solid,
//! so every point `s` of the solid satisfies `|p - s|² >= d² + |p' - s|²`;
//! with `F(p') <= L·|p' - s|` this gives `sqrt(d² + F(p')²) <= L·|p - s|`:
//! the continuation divided by `L` is a lower bound of the distance, and far
//! from the cylinder it tends to `d`, at most the true distance. It is
//! `L`-Lipschitz because the gradients of `d` and of `F(p')` are orthogonal
//! (moving along `p - p'` does not move `p'`).
//!
//! A twist or bend by 0 is the identity: the child's own field, bounds,
//! Lipschitz factor and exactness.
//!
//! # Values that are bounds only after division by L
//! Inside the cylinder a twisted or bent field is the child's value at the
//! mapped point, which can exceed the true distance (by up to the factor
//! `L`) because the map bends straight paths; likewise displacement and
//! chamfers. What every node guarantees is `D(p)/L <= distance(p)` with `L`
//! the tree's [`Shape::lipschitz`], which is what the marcher steps by and
//! what `spheretrace eval --normalized` reports.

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
    fn new(axis: usize, child: Aabb, k: f32, factor_of: impl Fn(f32) -> f32) -> Stretch {
        if k == 0.0 {
            // The identity: no region to leave, nothing stretched.
            let inf = f32::INFINITY;
            return Stretch { axis, radius: inf, lo: -inf, hi: inf, factor: 1.0, region: child, bounded: true };
        }
        if child.is_empty() {
            // An empty solid lies inside any region; use a point.
            let region = Aabb::new(Vec3::ZERO, Vec3::ZERO);
            return Stretch { axis, radius: 0.0, lo: 0.0, hi: 0.0, factor: factor_of(0.0), region, bounded: true };
        }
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
    ([-std::f32::consts::FRAC_1_SQRT_2, 0.0, std::f32::consts::FRAC_1_SQRT_2], 1.31, 1.3),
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
    /// (right-handed). Not a bound (a bound after division by the Lipschitz
    /// factor `s(k·R)`), see the module docs; `twist(0)` is the identity.
    pub fn twist(&self, k: f32) -> Shape {
        let stretch = Stretch::new(1, self.bounds(), k, |r| twist_stretch(k, r));
        Shape::new(Node::Twist { shape: self.clone(), k, stretch })
    }

    /// Bends the shape in the xy plane by `k` radians per unit of x
    /// (Quilez's cheap bend). Not a bound (a bound after division by the
    /// Lipschitz factor `1 + |k|·R`); `bend(0)` is the identity.
    pub fn bend(&self, k: f32) -> Shape {
        let stretch = Stretch::new(2, self.bounds(), k, |r| bend_stretch(k, r));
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

/// Most copies evaluated per repeated axis. Copies beyond contribute only
/// the lower bound `L·(distance to their bounding box)`.
pub const MAX_COPIES_PER_AXIS: usize = 8;

/// The most copies of its child that one evaluation of `node` can visit:
/// per repeated axis [`MAX_COPIES_PER_AXIS`] (2 for a child unbounded
/// along the axis), or `2·count + 1` when fewer; `count` for polar; 1 for
/// every other node. A point inside the bounds of every copy (the axis of a
/// polar repetition) visits them all.
pub fn copies(node: &Node) -> f64 {
    let per_axis = |shape: &Shape, period: Vec3, count: Option<Vec3>| {
        let b = shape.bounds();
        (0..3)
            .filter(|&i| period[i] > 0.0)
            .map(|i| {
                let most = if b.min[i].is_finite() && b.max[i].is_finite() { MAX_COPIES_PER_AXIS as f64 } else { 2.0 };
                count.map_or(most, |n| most.min(2.0 * n[i] as f64 + 1.0))
            })
            .product::<f64>()
    };
    match node {
        Node::Repeat { shape, period } => per_axis(shape, *period, None),
        Node::RepeatLimited { shape, period, count } => per_axis(shape, *period, Some(*count)),
        Node::Polar { count, .. } => *count as f64,
        _ => 1.0,
    }
}

/// The minimum over the copies of a repeated child, as a bound that stays
/// continuous whatever the child's size.
///
/// Each copy `c` contributes `max(F_c, L·b_c)`, where `F_c` is the child's
/// value for that copy and `b_c` the distance to the copy's bounding box.
/// Both terms are at most `L` times the distance to the copy, so the
/// minimum is a bound; it is a minimum of L-Lipschitz functions, so it is
/// L-Lipschitz; and for an exact child it equals the exact minimum outside
/// the solid. Copies with `L·b_c >= best` cannot lower the minimum and are
/// never evaluated, which leaves one or two copies per axis near a child
/// that fits its cell.
#[inline]
pub(crate) fn repeat_min(
    p: Vec3,
    period: Vec3,
    count: Option<Vec3>,
    child: Aabb,
    lipschitz: f32,
    mut eval: impl FnMut(Vec3) -> f32,
) -> f32 {
    let l = lipschitz;
    // Candidate copies per axis with their slab distance, nearest first.
    let mut lists: [[(i32, f32); MAX_COPIES_PER_AXIS]; 3] = [[(0, 0.0); MAX_COPIES_PER_AXIS]; 3];
    let mut lens = [1usize; 3];
    // Lower bound for the copies left out on each axis.
    let mut beyond = [f32::INFINITY; 3];
    let mut fixed2 = 0.0f32;
    for i in 0..3 {
        let c = period[i];
        let (bmin, bmax) = (child.min[i], child.max[i]);
        if c <= 0.0 {
            let d = (bmin - p[i]).max(p[i] - bmax).max(0.0);
            if d.is_finite() {
                fixed2 += d * d;
            }
            continue;
        }
        let n = count.map(|n| n[i] as i32);
        let exists = |k: i32| n.is_none_or(|n| k.unsigned_abs() <= n.unsigned_abs());
        if !(bmin.is_finite() && bmax.is_finite()) {
            // Unbounded along the axis: own cell and the neighbour toward p
            // (a bound only if the child fits its cell).
            // Cell indices saturate (a point a billion cells out, or at
            // infinity, has a far-off but defined answer); the arithmetic
            // on them saturates too.
            let id = (p[i] / c).round() as i32;
            let id = n.map_or(id, |n| id.clamp(-n, n));
            let toward = if p[i] - c * id as f32 >= 0.0 { 1 } else { -1 };
            lists[i][0] = (id, 0.0);
            if exists(id.saturating_add(toward)) {
                lists[i][1] = (id.saturating_add(toward), 0.0);
                lens[i] = 2;
            }
            continue;
        }
        let slab = |k: i32| (bmin + c * k as f32 - p[i]).max(p[i] - (bmax + c * k as f32)).max(0.0);
        let mut nearest = ((p[i] - 0.5 * (bmin + bmax)) / c).round() as i32;
        if let Some(n) = n {
            nearest = nearest.clamp(-n, n);
        }
        // Walk outward from the nearest copy, merging both sides by distance.
        let (mut lo, mut hi) = (nearest.saturating_sub(1), nearest.saturating_add(1));
        lists[i][0] = (nearest, slab(nearest));
        let mut len = 1;
        while len < MAX_COPIES_PER_AXIS {
            let dl = if exists(lo) { slab(lo) } else { f32::INFINITY };
            let dh = if exists(hi) { slab(hi) } else { f32::INFINITY };
            if dl == f32::INFINITY && dh == f32::INFINITY {
                break;
            }
            if dl <= dh {
                lists[i][len] = (lo, dl);
                lo = lo.saturating_sub(1);
            } else {
                lists[i][len] = (hi, dh);
                hi = hi.saturating_add(1);
            }
            len += 1;
        }
        lens[i] = len;
        let dl = if exists(lo) { slab(lo) } else { f32::INFINITY };
        let dh = if exists(hi) { slab(hi) } else { f32::INFINITY };
        beyond[i] = dl.min(dh);
    }
    let mut best = f32::INFINITY;
    let mut visit = |ix: usize, iy: usize, iz: usize, best: &mut f32| {
        let (cx, sx) = lists[0][ix];
        let (cy, sy) = lists[1][iy];
        let (cz, sz) = lists[2][iz];
        let lb = l * (fixed2 + sx * sx + sy * sy + sz * sz).sqrt();
        // A copy whose bounds contain p (lb = 0) may hold p deeper inside.
        if lb > 0.0 && lb >= *best {
            return;
        }
        let offset = Vec3::new(cx as f32, cy as f32, cz as f32) * period;
        *best = best.min(floor_at(eval(p - offset), lb));
    };
    visit(0, 0, 0, &mut best);
    for ix in 0..lens[0] {
        for iy in 0..lens[1] {
            for iz in 0..lens[2] {
                if ix + iy + iz > 0 {
                    visit(ix, iy, iz, &mut best);
                }
            }
        }
    }
    // Copies beyond the lists: at least as far as the first one left out.
    for (i, far) in beyond.iter().enumerate() {
        if far.is_finite() {
            let mut d2 = fixed2 + far * far;
            for (j, list) in lists.iter().enumerate() {
                if j != i {
                    d2 += list[0].1 * list[0].1;
                }
            }
            best = best.min(l * d2.sqrt());
        }
    }
    best
}

/// Polar repetition about y, as a continuous bound: each copy contributes
/// `max(F_c, L·b_c)` with `b_c` a lower bound of the distance to the copy
/// (from its angular wedge, radius and height range), and copies with
/// `L·b_c >= best` are skipped. See [`repeat_min`] for why this is a
/// Lipschitz bound.
pub(crate) fn polar_min(p: Vec3, count: u32, child: Aabb, lipschitz: f32, mut eval: impl FnMut(Vec3) -> f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, PI, TAU};
    let n = count.max(1);
    let sector = TAU / n as f32;
    let r = Vec2::new(p.x, p.z).length();
    let a = p.z.atan2(p.x);
    let at = |ang: f32| {
        let (s, c) = ang.sin_cos();
        Vec3::new(r * c, p.y, r * s)
    };
    let (centre, half) = angular_extent(child);
    let dy = (child.min.y - p.y).max(p.y - child.max.y).max(0.0);
    let dy = if dy.is_finite() { dy } else { 0.0 };
    // Lower bound of the distance from p to copy k.
    let bound = |k: u32| -> f32 {
        let mut gap = (a - (centre + sector * k as f32)).rem_euclid(TAU);
        if gap > PI {
            gap = TAU - gap;
        }
        let beta = (gap - half).max(0.0);
        let lateral = if beta >= FRAC_PI_2 { r } else { r * beta.sin() };
        lipschitz * lateral.hypot(dy)
    };
    // Visit copies nearest in angle first.
    let own = ((a - centre) / sector).round().rem_euclid(n as f32) as u32;
    let mut best = f32::INFINITY;
    for step in 0..n {
        let off = step.div_ceil(2) as i64 * if step % 2 == 1 { 1 } else { -1 };
        let k = (own as i64 + off).rem_euclid(n as i64) as u32;
        let lb = bound(k);
        if lb > 0.0 && lb >= best {
            continue;
        }
        best = best.min(floor_at(eval(at(a - sector * k as f32)), lb));
    }
    best
}

/// `max(v, lb)` outside a copy's bounds (`lb > 0`), `v` inside, where `v`
/// may be negative.
#[inline]
fn floor_at(v: f32, lb: f32) -> f32 {
    if lb > 0.0 {
        v.max(lb)
    } else {
        v
    }
}

/// The centre angle and half-width (about y) of the wedge containing a
/// box; half-width π when the box surrounds the axis or is unbounded.
fn angular_extent(b: Aabb) -> (f32, f32) {
    use std::f32::consts::PI;
    if !b.is_finite() || (b.min.x <= 0.0 && b.max.x >= 0.0 && b.min.z <= 0.0 && b.max.z >= 0.0) {
        return (0.0, PI);
    }
    let c = b.center();
    let centre = c.z.atan2(c.x);
    let mut half: f32 = 0.0;
    for (x, z) in [(b.min.x, b.min.z), (b.min.x, b.max.z), (b.max.x, b.min.z), (b.max.x, b.max.z)] {
        let mut d = (z.atan2(x) - centre).rem_euclid(std::f32::consts::TAU);
        if d > PI {
            d = std::f32::consts::TAU - d;
        }
        half = half.max(d);
    }
    // A box not containing the axis subtends less than π, and its corners
    // are its extreme directions.
    (centre, half.min(PI))
}

/// Catalogue entries of the domain operations.
pub static CATALOG: &[OpInfo] = &[
    OpInfo {
        name: "twist",
        kind: Kind::Domain,
        params: &[Param { name: "k", ty: "float", doc: "twist in radians per unit of y (not degrees)" }],
        summary: "Twists the shape about the y axis by k radians (not degrees) per unit of y; twist(0) is the identity. Outside the cylinder of radius R around the child the field is continued by sqrt(d² + F²), with F the twisted field at p', the nearest point of the cylinder, and d = |p - p'|.",
        formula: "D(cos(ky)·x - sin(ky)·z, y, sin(ky)·x + cos(ky)·z)",
        exactness: Exactness::Lipschitz,
        lipschitz: "sqrt((t + sqrt(t²-4))/2), t = 2 + (kR)², R = the child's radius about y",
        source: "Quilez \"distance functions\" (opTwist); bound derived here",
    },
    OpInfo {
        name: "bend",
        kind: Kind::Domain,
        params: &[Param { name: "k", ty: "float", doc: "bend in radians per unit of x (not degrees)" }],
        summary: "Bends the shape in the xy plane by k radians (not degrees) per unit of x; bend(0) is the identity. Outside the cylinder of radius R about z the field is continued as for twist.",
        formula: "D(cos(kx)·x - sin(kx)·y, sin(kx)·x + cos(kx)·y, z)",
        exactness: Exactness::Lipschitz,
        lipschitz: "1 + |k|·R, R = the child's radius about z",
        source: "Quilez \"distance functions\" (opCheapBend); bound derived here",
    },
    OpInfo {
        name: "repeat",
        kind: Kind::Domain,
        params: &[Param { name: "period", ty: "vec3", doc: "cell size per axis; 0 leaves the axis alone" }],
        summary: "Infinite repetition. Evaluates every copy that can be nearest (the own cell and the neighbour toward p when the child fits its cell), so it stays a bound.",
        formula: "min over nearby copies c of D(p - period·c)",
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
        summary: "Polar repetition about y; evaluates every copy whose angular extent can be nearest, so it stays a bound.",
        formula: "min over nearby sectors s of D(rotate_y(p, -s·360°/count))",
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
