//! Every primitive checked against an independent computation of its true
//! distance.
//!
//! The "truth" functions here are deliberately not the Quilez formulas
//! ported to f64: they are nearest-point constructions (clamping to boxes,
//! projecting onto circles and segments), exact 2D polygon distances for
//! solids of revolution and extrusions, point–triangle distances for convex
//! polytopes, support functions for convex hulls, and a root search for the
//! ellipsoid. All in f64, at the f32 sample points.
//!
//! Per primitive (and per notable parameter choice) the suite checks: the
//! value against the truth, the sign, the bound property where the field is
//! only a bound, the declared Lipschitz constant, `|∇D| = 1` where the field
//! is exact and smooth, and that `bounds()` contains every point with
//! `D <= 0`.

use std::collections::{BTreeMap, BTreeSet};
use std::f64::consts::PI;

use spheretrace_core::glam::{DVec2, DVec3, Vec3};
use spheretrace_core::{
    box_frame, capped_cone, capped_torus, capsule, cone, cuboid, cylinder, ellipsoid, hex_prism, infinite_cylinder,
    link, octahedron, plane, pyramid, round_box, round_cone, sphere, torus, tri_prism, Exactness, Node, Primitive,
    Shape, CATALOG,
};

// --- deterministic randomness ----------------------------------------------

/// splitmix64 (Steele, Lea, Flood 2014).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }

    fn in_box(&mut self, min: DVec3, max: DVec3) -> DVec3 {
        DVec3::new(self.range(min.x, max.x), self.range(min.y, max.y), self.range(min.z, max.z))
    }

    /// A uniformly distributed unit vector.
    fn direction(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            let l = v.length();
            if l > 1e-3 && l <= 1.0 {
                return v / l;
            }
        }
    }
}

// --- independent geometry (f64) --------------------------------------------

fn to_f32(p: DVec3) -> Vec3 {
    p.as_vec3()
}

fn to_f64(p: Vec3) -> DVec3 {
    p.as_dvec3()
}

/// Distance from `p` to the closed axis-aligned box `[lo, hi]` (0 inside).
fn dist_to_box(p: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    (p - p.clamp(lo, hi)).length()
}

/// Distance from `q` to the segment `a`–`b` in 2D.
fn seg_dist2(q: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    if l2 == 0.0 {
        return (q - a).length();
    }
    let t = ((q - a).dot(ab) / l2).clamp(0.0, 1.0);
    (q - (a + ab * t)).length()
}

/// Distance from `p` to the segment `a`–`b` in 3D.
fn seg_dist3(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    if l2 == 0.0 {
        return (p - a).length();
    }
    let t = ((p - a).dot(ab) / l2).clamp(0.0, 1.0);
    (p - (a + ab * t)).length()
}

/// Exact signed distance to a simple polygon: the distance to the nearest
/// edge, negative when the even–odd crossing test says inside.
fn polygon_sdf(q: DVec2, poly: &[DVec2]) -> f64 {
    let n = poly.len();
    let mut d = f64::INFINITY;
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        d = d.min(seg_dist2(q, a, b));
        if (a.y > q.y) != (b.y > q.y) {
            let x = a.x + (q.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if q.x < x {
                inside = !inside;
            }
        }
    }
    if inside {
        -d
    } else {
        d
    }
}

/// The distance to a solid of revolution about y whose meridian section
/// (in the full (ρ, y) plane, symmetric in ρ) is the polygon `poly`. The
/// nearest point of such a solid lies in the half-plane of `p`.
fn revolved(poly: &[DVec2], p: DVec3) -> f64 {
    polygon_sdf(DVec2::new(DVec2::new(p.x, p.z).length(), p.y), poly)
}

/// The exact distance to the extrusion, along an axis, of a 2D solid whose
/// signed distance at the point's projection is `d2`; `axial` is the signed
/// distance to the slab between the caps (`|y| - l`).
fn extruded(d2: f64, axial: f64) -> f64 {
    if d2 <= 0.0 && axial <= 0.0 {
        d2.max(axial)
    } else {
        DVec2::new(d2.max(0.0), axial.max(0.0)).length()
    }
}

/// Distance from `p` to the triangle `abc`.
fn triangle_dist(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let n = (b - a).cross(c - a);
    let nn = n.length_squared();
    // Inside the prism over the triangle: the plane distance.
    let s1 = (b - a).cross(p - a).dot(n);
    let s2 = (c - b).cross(p - b).dot(n);
    let s3 = (a - c).cross(p - c).dot(n);
    if nn > 0.0 && s1 >= 0.0 && s2 >= 0.0 && s3 >= 0.0 {
        return (p - a).dot(n).abs() / nn.sqrt();
    }
    seg_dist3(p, a, b).min(seg_dist3(p, b, c)).min(seg_dist3(p, c, a))
}

/// A convex polytope given by its triangulated surface.
struct ConvexMesh {
    tris: Vec<[DVec3; 3]>,
    /// Outward unit normal and offset of each triangle's plane.
    planes: Vec<(DVec3, f64)>,
}

impl ConvexMesh {
    fn new(tris: Vec<[DVec3; 3]>, interior: DVec3) -> ConvexMesh {
        let planes = tris
            .iter()
            .map(|[a, b, c]| {
                let mut n = (*b - *a).cross(*c - *a).normalize();
                if n.dot(*a - interior) < 0.0 {
                    n = -n;
                }
                (n, n.dot(*a))
            })
            .collect();
        ConvexMesh { tris, planes }
    }

    /// Inside, the depth below the nearest face plane (exact for a convex
    /// body); outside, the distance to the nearest triangle.
    fn sdf(&self, p: DVec3) -> f64 {
        let m = self.planes.iter().map(|(n, o)| n.dot(p) - o).fold(f64::NEG_INFINITY, f64::max);
        if m <= 0.0 {
            m
        } else {
            self.tris.iter().map(|[a, b, c]| triangle_dist(p, *a, *b, *c)).fold(f64::INFINITY, f64::min)
        }
    }
}

/// Maximises `f` over an angle in `[0, 2π)`: a dense grid, then golden
/// section around the best few grid points.
fn max_over_angle(f: impl Fn(f64) -> f64) -> f64 {
    const N: usize = 2048;
    let step = 2.0 * PI / N as f64;
    let mut grid: Vec<(f64, f64)> = (0..N).map(|i| (f(i as f64 * step), i as f64 * step)).collect();
    grid.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut best = grid[0].0;
    for &(_, a0) in grid.iter().take(4) {
        let (mut lo, mut hi) = (a0 - step, a0 + step);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let m1 = hi - g * (hi - lo);
            let m2 = lo + g * (hi - lo);
            if f(m1) < f(m2) {
                lo = m1;
            } else {
                hi = m2;
            }
        }
        best = best.max(f(0.5 * (lo + hi)));
    }
    best
}

/// The exact signed distance to the ellipsoid with semi-axes `r`: the
/// nearest point is `x_i = p_i r_i²/(r_i² + t)` where `t > -min(r)²` is the
/// root of `Σ (p_i r_i/(r_i² + t))² = 1`, found by bisection (Eberly,
/// "Distance from a point to an ellipse, an ellipsoid, or a hyperellipsoid").
fn ellipsoid_truth(p: DVec3, r: DVec3) -> f64 {
    // Off the coordinate planes the root lies strictly right of the pole;
    // a 1e-9 nudge changes the distance by at most 1e-9.
    let p = DVec3::select(p.cmpeq(DVec3::ZERO), DVec3::splat(1e-9), p);
    let f = |t: f64| ((p * r) / (r * r + DVec3::splat(t))).length_squared();
    let m = r.min_element();
    let mut lo = -m * m;
    let mut hi = 1.0f64.max(p.length() * r.max_element());
    while f(hi) > 1.0 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let t = 0.5 * (lo + hi);
    let x = p * r * r / (r * r + DVec3::splat(t));
    let d = (p - x).length();
    if (p / r).length() >= 1.0 {
        d
    } else {
        -d
    }
}

// --- the cases ---------------------------------------------------------------

type Truth = Box<dyn Fn(DVec3) -> f64>;
type Where = Box<dyn Fn(DVec3, f64) -> bool>;

/// One primitive with one choice of parameters.
struct Case {
    label: String,
    shape: Shape,
    /// The true signed distance.
    truth: Truth,
    /// Where `D` must equal the truth (elsewhere it must be a bound).
    exact_at: Where,
    /// Where to sample; defaults to the padded bounds.
    region: Option<(DVec3, DVec3)>,
}

impl Case {
    fn exact(label: &str, shape: Shape, truth: impl Fn(DVec3) -> f64 + 'static) -> Case {
        Case { label: label.into(), shape, truth: Box::new(truth), exact_at: Box::new(|_, _| true), region: None }
    }

    fn bound(label: &str, shape: Shape, truth: impl Fn(DVec3) -> f64 + 'static) -> Case {
        Case { exact_at: Box::new(|_, _| false), ..Case::exact(label, shape, truth) }
    }

    /// Exact only where `f(p, truth)` holds; a bound elsewhere.
    fn exact_where(mut self, f: impl Fn(DVec3, f64) -> bool + 'static) -> Case {
        self.exact_at = Box::new(f);
        self
    }

    fn region(mut self, min: DVec3, max: DVec3) -> Case {
        self.region = Some((min, max));
        self
    }

    fn primitive(&self) -> &Primitive {
        match self.shape.node() {
            Node::Primitive(p) => p,
            other => panic!("{}: not a primitive: {other:?}", self.label),
        }
    }

    fn sampling_box(&self) -> (DVec3, DVec3) {
        if let Some(r) = self.region {
            return r;
        }
        let b = self.shape.bounds();
        assert!(b.is_finite(), "{}: infinite bounds need an explicit region", self.label);
        let (lo, hi) = (to_f64(b.min), to_f64(b.max));
        let pad = 0.5 * (hi - lo).max_element() + 0.1;
        (lo - DVec3::splat(pad), hi + DVec3::splat(pad))
    }

    /// A length scale for offsets and tolerances.
    fn scale(&self) -> f64 {
        let (lo, hi) = self.sampling_box();
        0.5 * (hi - lo).max_element()
    }

    fn d(&self, p: DVec3) -> f64 {
        self.shape.distance(to_f32(p)) as f64
    }
}

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

fn p2(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

fn box_case(label: &str, shape: Shape, h: DVec3) -> Case {
    Case::exact(label, shape, move |p| {
        let out = dist_to_box(p, -h, h);
        if out > 0.0 {
            out
        } else {
            -(h - p.abs()).min_element()
        }
    })
}

fn round_box_case(half: DVec3, r: f64) -> Case {
    let inner = half - DVec3::splat(r);
    let shape = round_box(half.as_vec3(), r as f32);
    // The Minkowski sum of the inner box and a ball of radius r.
    Case::exact("round_box", shape, move |p| {
        let out = dist_to_box(p, -inner, inner);
        if out > 0.0 {
            out - r
        } else {
            -(r + (inner - p.abs()).min_element())
        }
    })
}

fn box_frame_case(half: DVec3, t: f64) -> Case {
    let shape = box_frame(half.as_vec3(), t as f32);
    let truth = move |p: DVec3| {
        // Outside: the nearest of the twelve edge bars.
        let mut out = f64::INFINITY;
        for axis in 0..3 {
            let (j, k) = ((axis + 1) % 3, (axis + 2) % 3);
            for sj in [-1.0, 1.0] {
                for sk in [-1.0, 1.0] {
                    let mut lo = -half;
                    let mut hi = half;
                    let (cj, ck) = (sj * (half[j] - 0.5 * t), sk * (half[k] - 0.5 * t));
                    lo[j] = cj - 0.5 * t;
                    hi[j] = cj + 0.5 * t;
                    lo[k] = ck - 0.5 * t;
                    hi[k] = ck + 0.5 * t;
                    out = out.min(dist_to_box(p, lo, hi));
                }
            }
        }
        if out > 0.0 {
            return out;
        }
        // Inside: the complement of the frame is the outside of the box and
        // three tunnels |p_j| < b_j - t, |p_k| < b_k - t along each axis.
        let mut depth = (half - p.abs()).min_element();
        for axis in 0..3 {
            let (j, k) = ((axis + 1) % 3, (axis + 2) % 3);
            let tunnel = p2(half[j] - t, half[k] - t);
            let q = p2(p[j].abs(), p[k].abs());
            depth = depth.min((q - q.clamp(-tunnel, tunnel)).length());
        }
        -depth
    };
    // Inside the corner cubes three bars overlap and the union is a bound.
    let in_corner = move |p: DVec3| (0..3).all(|i| p[i].abs() >= half[i] - t);
    Case::exact("box_frame", shape, truth).exact_where(move |p, d| d > 0.0 || !in_corner(p))
}

fn torus_case(label: &str, big: f64, r: f64) -> Case {
    let shape = torus(big as f32, r as f32);
    let truth = move |p: DVec3| {
        let rho = DVec2::new(p.x, p.z).length();
        // Nearest point of the core circle, in the meridian half-plane.
        let dc = (p2(rho, p.y) - p2(big, 0.0)).length();
        if dc >= r || r <= big {
            return dc - r;
        }
        // Spindle torus inside: the distance to the part of the tube's
        // circle (centre (R, 0)) with ρ >= 0, i.e. to the solid's boundary.
        let c = p2(big, 0.0);
        let q = p2(rho, p.y);
        let u = if dc > 0.0 { (q - c) / dc } else { p2(1.0, 0.0) };
        let radial = c + u * r;
        let y0 = (r * r - big * big).sqrt();
        let to_boundary =
            if radial.x >= 0.0 { r - dc } else { (q - p2(0.0, y0)).length().min((q - p2(0.0, -y0)).length()) };
        -to_boundary
    };
    let case = Case::exact(label, shape, truth);
    if r > big {
        case.exact_where(|_, d| d > 0.0)
    } else {
        case
    }
}

fn capped_torus_case(label: &str, angle_deg: f64, big: f64, r: f64) -> Case {
    let shape = capped_torus(angle_deg as f32, big as f32, r as f32);
    let th = angle_deg.to_radians();
    Case::exact(label, shape, move |p| {
        // The arc: R·(sin φ, cos φ, 0) for |φ| <= θ.
        let end = |s: f64| v(s * big * th.sin(), big * th.cos(), 0.0);
        let mut d = (p - end(1.0)).length().min((p - end(-1.0)).length());
        let phi = p.x.atan2(p.y);
        if phi.abs() <= th && (p.x != 0.0 || p.y != 0.0) {
            d = d.min((p - big * v(phi.sin(), phi.cos(), 0.0)).length());
        }
        d - r
    })
}

fn link_case(l: f64, big: f64, r: f64) -> Case {
    let shape = link(l as f32, big as f32, r as f32);
    Case::exact("link", shape, move |p| {
        // The core: two segments x = ±R, |y| <= l and two half circles.
        let mut d = f64::INFINITY;
        for s in [-1.0, 1.0] {
            d = d.min(seg_dist3(p, v(s * big, -l, 0.0), v(s * big, l, 0.0)));
            let c = v(0.0, s * l, 0.0);
            let w = p2(p.x, p.y - c.y);
            if w.y * s >= 0.0 && w.length() > 0.0 {
                let u = w / w.length() * big;
                d = d.min((p - (c + v(u.x, u.y, 0.0))).length());
            }
        }
        d - r
    })
}

fn capsule_case(label: &str, a: DVec3, b: DVec3, r: f64) -> Case {
    let shape = capsule(a.as_vec3(), b.as_vec3(), r as f32);
    Case::exact(label, shape, move |p| {
        // The nearer end, or the perpendicular to the line when its foot is
        // between the ends.
        let mut d = (p - a).length().min((p - b).length());
        let ab = b - a;
        if ab.length_squared() > 0.0 {
            let t = (p - a).dot(ab) / ab.length_squared();
            if (0.0..=1.0).contains(&t) {
                d = d.min((p - a).cross(ab).length() / ab.length());
            }
        }
        d - r
    })
}

fn round_cone_case(label: &str, r1: f64, r2: f64, h: f64) -> Case {
    let shape = round_cone(r1 as f32, r2 as f32, h as f32);
    Case::exact(label, shape, move |p| {
        let q = p2(DVec2::new(p.x, p.z).length(), p.y);
        // Outside: the solid is the union of the balls of radius r(t) about
        // c(t), for t in [0, 1]; |q - c(t)| - r(t) is convex in t.
        let f = |t: f64| (q - p2(0.0, t * h)).length() - (r1 + t * (r2 - r1));
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..200 {
            let m1 = lo + (hi - lo) / 3.0;
            let m2 = hi - (hi - lo) / 3.0;
            if f(m1) < f(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        let out = f(0.0).min(f(1.0)).min(f(0.5 * (lo + hi)));
        if out > 0.0 {
            return out;
        }
        // Inside: a convex body's signed distance is max over unit n of
        // n·q - support(n), with support(n) = max(r1, n.y·h + r2).
        max_over_angle(|a| {
            let n = p2(a.cos(), a.sin());
            n.dot(q) - r1.max(n.y * h + r2)
        })
    })
}

fn ellipsoid_case(r: DVec3) -> Case {
    let shape = ellipsoid(r.as_vec3());
    let sphere_like = r.max_element() == r.min_element();
    let case = Case::exact("ellipsoid", shape, move |p| ellipsoid_truth(p, r));
    if sphere_like {
        // With equal radii both pieces reduce to |p| - r.
        case.exact_where(|_, _| true)
    } else {
        case
    }
}

fn octahedron_case(s: f64) -> Case {
    let mut tris = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                tris.push([v(sx * s, 0.0, 0.0), v(0.0, sy * s, 0.0), v(0.0, 0.0, sz * s)]);
            }
        }
    }
    let mesh = ConvexMesh::new(tris, DVec3::ZERO);
    Case::exact("octahedron", octahedron(s as f32), move |p| mesh.sdf(p))
}

fn pyramid_case(label: &str, b: f64, h: f64) -> Case {
    let apex = v(0.0, h, 0.0);
    let c = [v(-b, 0.0, -b), v(b, 0.0, -b), v(b, 0.0, b), v(-b, 0.0, b)];
    let mut tris = vec![[c[0], c[1], c[2]], [c[0], c[2], c[3]]];
    for i in 0..4 {
        tris.push([c[i], c[(i + 1) % 4], apex]);
    }
    let mesh = ConvexMesh::new(tris, v(0.0, 0.25 * h, 0.0));
    Case::exact(label, pyramid(b as f32, h as f32), move |p| mesh.sdf(p))
}

fn hex_prism_case(r: f64, l: f64) -> Case {
    // Apothem r, flats facing ±z, vertices on ±x, in the (x, z) plane.
    let rc = 2.0 * r / 3f64.sqrt();
    let hex: Vec<DVec2> = (0..6).map(|k| rc * p2((k as f64 * PI / 3.0).cos(), (k as f64 * PI / 3.0).sin())).collect();
    Case::exact("hex_prism", hex_prism(r as f32, l as f32), move |p| {
        extruded(polygon_sdf(p2(p.x, p.z), &hex), p.y.abs() - l)
    })
}

fn tri_prism_case(r: f64, l: f64) -> Case {
    // Circumradius r, a vertex on +z, in the (x, z) plane.
    let s = 3f64.sqrt() / 2.0;
    let tri = vec![p2(0.0, r), p2(-s * r, -0.5 * r), p2(s * r, -0.5 * r)];
    let truth = move |p: DVec3| extruded(polygon_sdf(p2(p.x, p.z), &tri), p.y.abs() - l);
    // The largest plane distance is exact inside a convex body.
    Case::bound("tri_prism", tri_prism(r as f32, l as f32), truth).exact_where(|_, d| d <= 0.0)
}

fn cases() -> Vec<Case> {
    let n = v(0.3, 1.0, -0.5).normalize();
    let a = v(-0.4, -0.3, 0.2);
    vec![
        Case::exact("sphere", sphere(0.8), |p| p.length() - 0.8),
        box_case("box", cuboid(Vec3::new(0.6, 0.9, 0.4)), v(0.6, 0.9, 0.4)),
        Case::exact("plane (oblique)", plane(n.as_vec3(), 0.2), move |p| p.dot(n) - 0.2)
            .region(DVec3::splat(-2.0), DVec3::splat(2.0)),
        Case::exact("plane (axis)", plane(Vec3::NEG_X, 0.3), |p| -p.x - 0.3)
            .region(DVec3::splat(-2.0), DVec3::splat(2.0)),
        round_box_case(v(0.7, 0.5, 0.4), 0.15),
        box_frame_case(v(0.8, 0.6, 0.5), 0.12),
        torus_case("torus", 0.7, 0.25),
        torus_case("torus (spindle)", 0.3, 0.5),
        capped_torus_case("capped_torus 110°", 110.0, 0.8, 0.2),
        capped_torus_case("capped_torus 40°", 40.0, 0.6, 0.15),
        capped_torus_case("capped_torus 180°", 180.0, 0.7, 0.2),
        capped_torus_case("capped_torus 0°", 0.0, 0.7, 0.2),
        link_case(0.4, 0.5, 0.15),
        Case::exact("infinite_cylinder", infinite_cylinder(0.6), |p| DVec2::new(p.x, p.z).length() - 0.6)
            .region(DVec3::splat(-2.0), DVec3::splat(2.0)),
        Case::exact("cylinder", cylinder(0.5, 0.8), |p| {
            revolved(&[p2(-0.5, -0.8), p2(0.5, -0.8), p2(0.5, 0.8), p2(-0.5, 0.8)], p)
        }),
        capsule_case("capsule", a, v(0.5, 0.6, -0.1), 0.3),
        capsule_case("capsule (a = b)", a, a, 0.4),
        Case::exact("cone", cone(0.6, 1.1), |p| revolved(&[p2(-0.6, 0.0), p2(0.6, 0.0), p2(0.0, 1.1)], p)),
        Case::exact("capped_cone", capped_cone(0.7, 0.6, 0.25), |p| {
            revolved(&[p2(-0.6, -0.7), p2(0.6, -0.7), p2(0.25, 0.7), p2(-0.25, 0.7)], p)
        }),
        Case::exact("capped_cone (wide top)", capped_cone(0.5, 0.2, 0.7), |p| {
            revolved(&[p2(-0.2, -0.5), p2(0.2, -0.5), p2(0.7, 0.5), p2(-0.7, 0.5)], p)
        }),
        Case::exact("capped_cone (apex)", capped_cone(0.6, 0.5, 0.0), |p| {
            revolved(&[p2(-0.5, -0.6), p2(0.5, -0.6), p2(0.0, 0.6)], p)
        }),
        round_cone_case("round_cone", 0.5, 0.2, 0.9),
        round_cone_case("round_cone (wide top)", 0.2, 0.45, 0.7),
        round_cone_case("round_cone (nested spheres)", 0.6, 0.2, 0.3),
        ellipsoid_case(v(0.9, 0.5, 0.3)),
        ellipsoid_case(v(0.4, 1.0, 0.7)),
        ellipsoid_case(v(0.6, 0.6, 0.6)),
        octahedron_case(0.9),
        pyramid_case("pyramid", 0.5, 0.8),
        pyramid_case("pyramid (flat)", 0.7, 0.3),
        hex_prism_case(0.5, 0.6),
        tri_prism_case(0.7, 0.5),
    ]
}

// --- sampling ------------------------------------------------------------------

/// Sample points for a case: uniform in its box, near the surface (found by
/// bisecting the truth between inside and outside samples, then jittered),
/// and far away. All rounded to f32, as the renderer would pass them.
fn samples(case: &Case, seed: u64) -> Vec<DVec3> {
    let mut rng = Rng::new(seed);
    let (lo, hi) = case.sampling_box();
    let scale = case.scale();
    let round = |p: DVec3| to_f64(to_f32(p));
    let mut pts: Vec<DVec3> = (0..1200).map(|_| round(rng.in_box(lo, hi))).collect();
    let inside: Vec<DVec3> = pts.iter().copied().filter(|&p| (case.truth)(p) < 0.0).collect();
    let outside: Vec<DVec3> = pts.iter().copied().filter(|&p| (case.truth)(p) > 0.0).collect();
    assert!(inside.len() >= 5, "{}: too few inside samples ({})", case.label, inside.len());
    for i in 0..400 {
        let a = inside[rng.next_u64() as usize % inside.len()];
        let b = outside[rng.next_u64() as usize % outside.len()];
        let (mut s, mut t) = (0.0, 1.0);
        for _ in 0..60 {
            let m = 0.5 * (s + t);
            if (case.truth)(a.lerp(b, m)) < 0.0 {
                s = m;
            } else {
                t = m;
            }
        }
        let on = a.lerp(b, 0.5 * (s + t));
        let jitter = if i % 4 == 0 { 1e-6 } else { 1e-3 };
        pts.push(round(on + rng.direction() * rng.range(-jitter, jitter) * scale));
    }
    for _ in 0..100 {
        let c = 0.5 * (lo + hi);
        pts.push(round(c + rng.direction() * scale * rng.range(2.0, 20.0)));
    }
    pts
}

/// Collects failures per case and reports how many each case had, with
/// its first few.
struct Report {
    test: &'static str,
    failures: Vec<(String, String)>,
    count: usize,
}

impl Report {
    fn new(test: &'static str) -> Report {
        Report { test, failures: Vec::new(), count: 0 }
    }

    fn check(&mut self, label: &str, ok: bool, msg: impl FnOnce() -> String) {
        self.count += 1;
        if !ok {
            self.failures.push((label.to_string(), msg()));
        }
    }

    fn finish(self, min_count: usize) {
        let mut by_case: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for (label, msg) in &self.failures {
            by_case.entry(label).or_default().push(msg);
        }
        let mut text = String::new();
        for (label, msgs) in &by_case {
            text += &format!("\n  {label}: {} failures", msgs.len());
            for m in msgs.iter().take(3) {
                text += &format!("\n      {m}");
            }
        }
        let n = self.failures.len();
        assert!(n == 0, "{}: {n} of {} checks failed:{text}", self.test, self.count);
        assert!(self.count >= min_count, "{}: only {} checks ran", self.test, self.count);
        eprintln!("{}: {} checks passed", self.test, self.count);
    }
}

fn seed_of(label: &str) -> u64 {
    label.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
}

// --- tests -----------------------------------------------------------------------

#[test]
fn every_primitive_has_a_case() {
    let covered: BTreeSet<&str> = cases().iter().map(|c| c.primitive().info().name).collect();
    let catalog: BTreeSet<&str> = CATALOG.iter().map(|i| i.name).collect();
    assert_eq!(covered, catalog);
    assert_eq!(catalog.len(), CATALOG.len(), "duplicate names in the catalogue");
}

#[test]
fn catalogue_and_cached_properties_agree() {
    for case in cases() {
        let p = case.primitive();
        let info = p.info();
        assert!(CATALOG.iter().any(|i| std::ptr::eq(i, info) || i.name == info.name), "{}", case.label);
        assert_eq!(case.shape.exactness(), info.exactness, "{}", case.label);
        assert_eq!(case.shape.lipschitz(), p.lipschitz(), "{}", case.label);
        assert_eq!(case.shape.bounds(), p.bounds(), "{}", case.label);
        assert!(p.lipschitz() >= 1.0 && p.lipschitz().is_finite(), "{}", case.label);
        assert_eq!(p.lipschitz(), 1.0, "{}", case.label);
        assert!(!info.formula.is_empty() && !info.source.is_empty(), "{}", case.label);
    }
}

#[test]
fn distance_matches_independent_truth() {
    let mut report = Report::new("distance_matches_independent_truth");
    for case in cases() {
        let mut exact_points = 0;
        for p in samples(&case, seed_of(&case.label)) {
            let t = (case.truth)(p);
            let d = case.d(p);
            if (case.exact_at)(p, t) {
                exact_points += 1;
                report.check(&case.label, (d - t).abs() <= 1e-4 * t.abs().max(1.0), || {
                    format!("at {p:?} D = {d}, truth = {t}")
                });
            }
        }
        let exact_everywhere = case.shape.exactness() == Exactness::Exact;
        if exact_everywhere {
            // Exact primitives may be exact only outside (documented), but
            // most points must be compared.
            assert!(exact_points >= 1000, "{}: only {exact_points} exact points", case.label);
        }
    }
    report.finish(20_000);
}

#[test]
fn sign_is_negative_inside() {
    let mut report = Report::new("sign_is_negative_inside");
    for case in cases() {
        for p in samples(&case, seed_of(&case.label) ^ 1) {
            let t = (case.truth)(p);
            if t.abs() < 1e-5 {
                continue; // on the surface, to f32 precision
            }
            let d = case.d(p);
            report.check(&case.label, (d < 0.0) == (t < 0.0), || format!("at {p:?} D = {d}, truth = {t}"));
        }
    }
    report.finish(20_000);
}

#[test]
fn bounds_never_exceed_the_true_distance() {
    let mut report = Report::new("bounds_never_exceed_the_true_distance");
    for case in cases() {
        for p in samples(&case, seed_of(&case.label) ^ 2) {
            let t = (case.truth)(p);
            let d = case.d(p);
            if (case.exact_at)(p, t) {
                continue; // compared for equality above
            }
            let tol = 1e-5 * t.abs().max(1.0);
            report.check(&case.label, d.abs() <= t.abs() + tol, || format!("at {p:?} |D| = {d} > |truth| = {t}"));
            if t.abs() > tol {
                report.check(&case.label, (d < 0.0) == (t < 0.0), || format!("at {p:?} sign D = {d}, truth {t}"));
            }
        }
    }
    // Box frame corners, spindle torus inside, ellipsoids, tri prism outside.
    report.finish(2_000);
}

#[test]
fn lipschitz_constant_holds() {
    let mut report = Report::new("lipschitz_constant_holds");
    for case in cases() {
        let l = case.primitive().lipschitz() as f64;
        let scale = case.scale();
        let pts = samples(&case, seed_of(&case.label) ^ 3);
        let mut rng = Rng::new(seed_of(&case.label) ^ 4);
        for (i, &p) in pts.iter().enumerate() {
            // A near neighbour at a random distance, and a random far pair.
            let len = scale * 10f64.powf(rng.range(-4.0, -0.5));
            let q = to_f64(to_f32(p + rng.direction() * len));
            let far = pts[(i * 7919 + 13) % pts.len()];
            for q in [q, far] {
                let (dp, dq) = (case.d(p), case.d(q));
                let lim = l * (p - q).length() * (1.0 + 1e-4) + 1e-6;
                report.check(&case.label, (dp - dq).abs() <= lim, || {
                    format!("|D({p:?}) - D({q:?})| = {} > {lim}", (dp - dq).abs())
                });
            }
        }
    }
    report.finish(40_000);
}

#[test]
fn gradient_has_unit_length_where_exact() {
    let mut report = Report::new("gradient_has_unit_length_where_exact");
    for case in cases() {
        let scale = case.scale();
        let delta = 1e-3 * scale;
        let mut tested = 0;
        for p in samples(&case, seed_of(&case.label) ^ 5) {
            let t = (case.truth)(p);
            if t.abs() < 0.02 * scale || !(case.exact_at)(p, t) {
                continue;
            }
            // Skip the medial axis: there the true field is not smooth
            // across the stencil, and its difference quotient is short of 1.
            let e = [DVec3::X, DVec3::Y, DVec3::Z];
            let gt = DVec3::from_array(e.map(|e| (case.truth)(p + e * delta) - (case.truth)(p - e * delta)));
            if ((gt / (2.0 * delta)).length() - 1.0).abs() > 1e-4 {
                continue;
            }
            tested += 1;
            let g = case.shape.gradient_central(to_f32(p), delta as f32).length();
            report.check(&case.label, (g - 1.0).abs() <= 1e-2, || format!("|grad D| = {g} at {p:?} (truth {t})"));
        }
        // Bounds are exact in parts at most (the tri prism inside).
        let min = if case.shape.exactness() == Exactness::Exact { 200 } else { 0 };
        assert!(tested >= min, "{}: only {tested} gradient points", case.label);
    }
    report.finish(10_000);
}

#[test]
fn bounds_contain_every_inside_point() {
    let mut report = Report::new("bounds_contain_every_inside_point");
    for case in cases() {
        let b = case.shape.bounds();
        for p in samples(&case, seed_of(&case.label) ^ 6) {
            let pf = to_f32(p);
            if case.shape.distance(pf) <= 0.0 {
                report.check(&case.label, b.contains(pf), || format!("{pf:?} has D <= 0 outside {b:?}"));
            }
        }
    }
    report.finish(5_000);
}

// --- the ellipsoid near its hard cases ----------------------------------------

/// Points on the coordinate planes, at the centre, near the poles and far
/// away, for flat and long ellipsoids, against the bisection truth.
#[test]
fn ellipsoid_is_exact_on_planes_and_near_the_centre() {
    let mut rng = Rng::new(77);
    for r in [v(1.0, 0.5, 0.7), v(1.0, 0.1, 0.1), v(0.3, 0.3, 0.3), v(2.0, 2.0, 0.05), v(0.05, 1.0, 1.0)] {
        let s = ellipsoid(r.as_vec3());
        let mut pts = vec![DVec3::ZERO, r * 0.999, r * 1.001, r * 50.0, DVec3::new(r.x * 0.5, 0.0, 0.0)];
        for _ in 0..400 {
            let mut p = DVec3::new(rng.range(-1.5, 1.5), rng.range(-1.5, 1.5), rng.range(-1.5, 1.5)) * r;
            // Snap some coordinates onto the planes, where Newton's pole sits.
            for i in 0..3 {
                if rng.range(0.0, 1.0) < 0.3 {
                    p[i] = 0.0;
                }
            }
            pts.push(p);
        }
        for p in pts {
            let p32 = p.as_vec3().as_dvec3();
            let t = ellipsoid_truth(p32, r);
            let d = s.distance(p32.as_vec3()) as f64;
            assert!((d - t).abs() <= 1e-4 * t.abs().max(1.0), "ellipsoid {r:?} at {p32:?}: {d} vs {t}");
        }
    }
}

// --- builders --------------------------------------------------------------------

fn same_field(a: &Shape, b: &Shape) -> bool {
    let mut rng = Rng::new(5);
    (0..500).all(|_| {
        let p = to_f32(rng.in_box(DVec3::splat(-2.0), DVec3::splat(2.0)));
        (a.distance(p) - b.distance(p)).abs() <= 1e-6
    })
}

#[test]
fn builders_make_lengths_non_negative() {
    let pairs = [
        (sphere(-0.5), sphere(0.5)),
        (cuboid(Vec3::new(-0.5, 0.4, -0.3)), cuboid(Vec3::new(0.5, 0.4, 0.3))),
        (round_box(Vec3::new(-0.5, 0.4, 0.3), -0.1), round_box(Vec3::new(0.5, 0.4, 0.3), 0.1)),
        (box_frame(Vec3::new(0.5, -0.4, 0.3), -0.1), box_frame(Vec3::new(0.5, 0.4, 0.3), 0.1)),
        (torus(-0.6, -0.2), torus(0.6, 0.2)),
        (capped_torus(60.0, -0.6, -0.2), capped_torus(60.0, 0.6, 0.2)),
        (link(-0.3, 0.4, -0.1), link(0.3, 0.4, 0.1)),
        (infinite_cylinder(-0.3), infinite_cylinder(0.3)),
        (cylinder(-0.3, -0.7), cylinder(0.3, 0.7)),
        (capsule(Vec3::ZERO, Vec3::Y, -0.2), capsule(Vec3::ZERO, Vec3::Y, 0.2)),
        (cone(-0.5, -0.9), cone(0.5, 0.9)),
        (capped_cone(-0.5, -0.4, 0.2), capped_cone(0.5, 0.4, 0.2)),
        (round_cone(-0.4, 0.2, -0.8), round_cone(0.4, 0.2, 0.8)),
        (ellipsoid(Vec3::new(-0.5, 0.3, -0.4)), ellipsoid(Vec3::new(0.5, 0.3, 0.4))),
        (octahedron(-0.7), octahedron(0.7)),
        (pyramid(-0.5, -0.8), pyramid(0.5, 0.8)),
        (hex_prism(-0.4, -0.6), hex_prism(0.4, 0.6)),
        (tri_prism(-0.4, -0.6), tri_prism(0.4, 0.6)),
    ];
    for (i, (a, b)) in pairs.iter().enumerate() {
        assert!(same_field(a, b), "pair {i}: {a:?} vs {b:?}");
    }
}

#[test]
fn builders_clamp_to_the_valid_range() {
    // A rounding radius larger than the box makes the largest rounding.
    assert!(same_field(&round_box(Vec3::new(0.5, 0.3, 0.4), 2.0), &round_box(Vec3::new(0.5, 0.3, 0.4), 0.3)));
    // Bars wider than the box are clamped to where they meet.
    assert!(same_field(&box_frame(Vec3::new(0.5, 0.3, 0.4), 1.0), &box_frame(Vec3::new(0.5, 0.3, 0.4), 0.3)));
    // Apertures beyond 180° are the whole torus, below 0° a sphere.
    assert!(same_field(&capped_torus(250.0, 0.6, 0.2), &capped_torus(180.0, 0.6, 0.2)));
    assert!(same_field(&capped_torus(-30.0, 0.6, 0.2), &capped_torus(0.0, 0.6, 0.2)));
    // A zero semi-axis or base stays finite.
    for s in [ellipsoid(Vec3::new(0.0, 0.5, 0.5)), pyramid(0.0, 1.0), cone(0.0, 1.0), capped_cone(0.0, 0.3, 0.3)] {
        assert!(s.distance(Vec3::new(0.3, 0.2, 0.1)).is_finite(), "{s:?}");
        assert!(s.distance(Vec3::ZERO).is_finite(), "{s:?}");
    }
}

#[test]
fn degenerate_parameters_reduce_to_simpler_shapes() {
    let full = capped_torus(180.0, 0.6, 0.2);
    let rotated = torus(0.6, 0.2).rotate_x(90.0);
    assert!(same_field(&full, &rotated));
    let point = capped_torus(0.0, 0.6, 0.2);
    assert!(same_field(&point, &sphere(0.2).translate(0.0, 0.6, 0.0)));
    assert!(same_field(&capsule(Vec3::ONE, Vec3::ONE, 0.3), &sphere(0.3).translate(1.0, 1.0, 1.0)));
    assert!(same_field(&round_cone(0.6, 0.2, 0.3), &sphere(0.6)));
    assert!(same_field(&ellipsoid(Vec3::splat(0.7)), &sphere(0.7)));
    // Points on the plane x = 0, where the arc test is decided by ±0.
    assert!((capped_torus(180.0, 0.6, 0.2).distance(Vec3::new(0.0, 0.6, 0.0)) + 0.2).abs() < 1e-6);
    assert!((capped_torus(180.0, 0.6, 0.2).distance(Vec3::new(0.0, -0.6, 0.0)) + 0.2).abs() < 1e-6);
    assert!((capped_torus(0.0, 0.6, 0.2).distance(Vec3::new(0.0, -0.6, 0.0)) - 1.0).abs() < 1e-6);
}
