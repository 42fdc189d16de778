//! The batch interpreter: every register is [`LANES`] floats and every
//! instruction a fixed-length loop over them, which LLVM vectorises (SSE2
//! by default, AVX2 + FMA inside [`run_avx2`], NEON on aarch64).
//!
//! The formulas repeat the scalar ones operation for operation, in the same
//! order, so results agree with the reference evaluator to the last bit
//! or nearly (merged transform matrices round differently).

// Index loops over fixed-length lanes are the shape LLVM vectorises best.
#![allow(clippy::needless_range_loop)]

use glam::Vec3;

use super::{Instr, LANES};
use crate::ops::{chamfer_min, smin};
use crate::primitives::Primitive;
use crate::shape::BoolOp;

pub(super) type Lane = [f32; LANES];
/// A point register: x, y and z lanes.
pub(super) type LanePoint = [Lane; 3];

#[inline(always)]
fn map1(a: &Lane, f: impl Fn(f32) -> f32) -> Lane {
    let mut r = [0.0; LANES];
    for i in 0..LANES {
        r[i] = f(a[i]);
    }
    r
}

#[inline(always)]
fn map2(a: &Lane, b: &Lane, f: impl Fn(f32, f32) -> f32) -> Lane {
    let mut r = [0.0; LANES];
    for i in 0..LANES {
        r[i] = f(a[i], b[i]);
    }
    r
}

#[inline(always)]
fn per_point(p: &LanePoint, f: impl Fn(Vec3) -> f32) -> Lane {
    let mut r = [0.0; LANES];
    for (i, r) in r.iter_mut().enumerate() {
        *r = f(Vec3::new(p[0][i], p[1][i], p[2][i]));
    }
    r
}

#[inline(always)]
fn primitive(prim: &Primitive, p: &LanePoint) -> Lane {
    let [x, y, z] = p;
    let mut r = [0.0; LANES];
    match prim {
        Primitive::Sphere(s) => {
            for i in 0..LANES {
                r[i] = (x[i] * x[i] + y[i] * y[i] + z[i] * z[i]).sqrt() - s.radius;
            }
        }
        Primitive::Cuboid(b) => {
            for i in 0..LANES {
                r[i] = box_distance(x[i], y[i], z[i], b.half, 0.0);
            }
        }
        Primitive::RoundBox(b) => {
            for i in 0..LANES {
                r[i] = box_distance(x[i], y[i], z[i], b.half, b.radius);
            }
        }
        Primitive::Plane(pl) => {
            let n = pl.normal;
            for i in 0..LANES {
                r[i] = x[i] * n.x + y[i] * n.y + z[i] * n.z - pl.offset;
            }
        }
        Primitive::Torus(t) => {
            for i in 0..LANES {
                let q = (x[i] * x[i] + z[i] * z[i]).sqrt() - t.major;
                r[i] = (q * q + y[i] * y[i]).sqrt() - t.minor;
            }
        }
        Primitive::Cylinder(c) => {
            for i in 0..LANES {
                let dx = (x[i] * x[i] + z[i] * z[i]).sqrt().abs() - c.radius;
                let dy = y[i].abs() - c.half_height;
                let (mx, my) = (dx.max(0.0), dy.max(0.0));
                r[i] = dx.max(dy).min(0.0) + (mx * mx + my * my).sqrt();
            }
        }
        Primitive::Capsule(c) => {
            // `Capsule::distance` with glam's operation order, `clamp` as
            // selects (the same values). `black_box` keeps the two loops
            // apart: merged, LLVM's vectoriser made mostly scalar code of
            // them (the default scene took 2.6% more instructions).
            let (a, ba) = (c.a, c.b - c.a);
            let bb = ba.length_squared();
            let mut h = [0.0; LANES];
            if bb > 0.0 {
                for i in 0..LANES {
                    let t = ((x[i] - a.x) * ba.x + (y[i] - a.y) * ba.y + (z[i] - a.z) * ba.z) / bb;
                    let t = if t < 0.0 { 0.0 } else { t };
                    h[i] = if t > 1.0 { 1.0 } else { t };
                }
            }
            let h = std::hint::black_box(h);
            for i in 0..LANES {
                let q = (x[i] - a.x - ba.x * h[i], y[i] - a.y - ba.y * h[i], z[i] - a.z - ba.z * h[i]);
                r[i] = (q.0 * q.0 + q.1 * q.1 + q.2 * q.2).sqrt() - c.radius;
            }
        }
        // The rest call the scalar formula lane by lane.
        other => return per_point(p, |q| other.distance(q)),
    }
    r
}

/// `(D(p), ∇D(p))` of a primitive with the gradient by central differences
/// ([`Shape::gradient_central`](crate::Shape::gradient_central)), its seven
/// values in the lanes of one chunk: the same points and formulas, so the
/// same bits as seven scalar evaluations.
pub(crate) fn primitive_gradient(prim: &Primitive, p: Vec3, delta: f32) -> (f32, Vec3) {
    let c = crate::eval::central_points(p, delta);
    let q = [c[0], c[1], c[2], c[3], c[4], c[5], p, p];
    let mut lanes = [[0.0; LANES]; 3];
    for (l, q) in q.iter().enumerate() {
        (lanes[0][l], lanes[1][l], lanes[2][l]) = (q.x, q.y, q.z);
    }
    let d = primitive(prim, &lanes);
    (d[6], Vec3::new(d[0] - d[1], d[2] - d[3], d[4] - d[5]) / (2.0 * delta))
}

/// `q = |p| - h + r; |max(q, 0)| + min(max(q), 0) - r` (sdBox, sdRoundBox).
#[inline(always)]
fn box_distance(x: f32, y: f32, z: f32, h: Vec3, radius: f32) -> f32 {
    let (qx, qy, qz) = (x.abs() - h.x + radius, y.abs() - h.y + radius, z.abs() - h.z + radius);
    let (mx, my, mz) = (qx.max(0.0), qy.max(0.0), qz.max(0.0));
    let inside = qx.max(qy.max(qz)).min(0.0);
    let d = (mx * mx + my * my + mz * mz).sqrt() + inside;
    if radius == 0.0 {
        d
    } else {
        d - radius
    }
}

#[inline(always)]
fn smooth(op: BoolOp, a: &Lane, b: &Lane, k: f32) -> Lane {
    match op {
        BoolOp::Union => map2(a, b, |a, b| smin(a, b, k).0),
        BoolOp::Intersection => map2(a, b, |a, b| -smin(-a, -b, k).0),
        BoolOp::Difference => map2(a, b, |a, b| -smin(-a, b, k).0),
    }
}

#[inline(always)]
fn chamfer(op: BoolOp, a: &Lane, b: &Lane, k: f32) -> Lane {
    match op {
        BoolOp::Union => map2(a, b, |a, b| chamfer_min(a, b, k)),
        BoolOp::Intersection => map2(a, b, |a, b| -chamfer_min(-a, -b, k)),
        BoolOp::Difference => map2(a, b, |a, b| -chamfer_min(-a, b, k)),
    }
}

/// A sphere of radius `r` at `-offset`: `|p + offset| - r`.
#[inline(always)]
pub(super) fn sphere_at(radius: f32, o: Vec3, p: &LanePoint) -> Lane {
    let [x, y, z] = p;
    let mut r = [0.0; LANES];
    for i in 0..LANES {
        let (x, y, z) = (x[i] + o.x, y[i] + o.y, z[i] + o.z);
        r[i] = (x * x + y * y + z * z).sqrt() - radius;
    }
    r
}

/// `prim(p + offset)`.
#[inline(always)]
fn prim_at(prim: &Primitive, o: Vec3, p: &LanePoint) -> Lane {
    let [x, y, z] = p;
    let q = [map1(x, |v| v + o.x), map1(y, |v| v + o.y), map1(z, |v| v + o.z)];
    primitive(prim, &q)
}

/// One chunk of a program that is a single primitive instruction on the
/// input point (most children of a scene's top-level union), without the
/// register files; the same formulas as [`run_block`]. `None` for any
/// other program.
#[inline(always)]
pub(super) fn run_single(instrs: &[Instr], p: &LanePoint) -> Option<Lane> {
    match instrs {
        [Instr::PrimAt { p: 0, offset, prim: Primitive::Sphere(s), .. }] => Some(sphere_at(s.radius, *offset, p)),
        [Instr::PrimAt { p: 0, offset, prim, .. }] => Some(prim_at(prim, *offset, p)),
        [Instr::Prim { p: 0, prim, .. }] => Some(primitive(prim, p)),
        _ => None,
    }
}

/// `r` with NaN in every lane whose input point has a NaN coordinate (see
/// [`crate::eval`]): a select per lane, which vectorises.
#[inline(always)]
pub(super) fn nan_where_nan(p: &LanePoint, r: Lane) -> Lane {
    let mut out = r;
    for l in 0..LANES {
        // `|` rather than `||` keeps it branch-free.
        let nan = p[0][l].is_nan() | p[1][l].is_nan() | p[2][l].is_nan();
        out[l] = if nan { f32::NAN } else { r[l] };
    }
    out
}

/// Chunks per block of [`run_all`]: each instruction runs over the whole
/// block before the next, so its dispatch is paid once per 256 points.
pub(super) const BLOCK: usize = 32;

/// Runs `instrs` on one chunk whose input point is already in `points[0]`.
#[inline(always)]
pub(super) fn run_chunk(instrs: &[Instr], points: &mut [LanePoint], values: &mut [Lane]) {
    run_block::<1>(instrs, points, values, 1);
}

/// Runs `instrs` on `n <= S` chunks at once: register `r` of chunk `c`
/// lives at `r·S + c`, the inputs in `points[0..n]`.
#[inline(always)]
fn run_block<const S: usize>(instrs: &[Instr], points: &mut [LanePoint], values: &mut [Lane], n: usize) {
    debug_assert!(n <= S);
    // `$c` runs over the chunks; `$p(r)`, `$v(r)` index register `r`.
    macro_rules! chunks {
        (|$c:ident| $body:block) => {
            for $c in 0..n {
                $body
            }
        };
    }
    let pi = |r: u32, c: usize| r as usize * S + c;
    for instr in instrs {
        match instr {
            Instr::Affine { dst, src, m } => {
                let (c0, c1, c2, t) = (m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis, m.translation);
                if m.matrix3 == glam::Mat3A::IDENTITY {
                    // A translation (most transforms in a scene): three adds.
                    chunks!(|c| {
                        let [x, y, z] = points[pi(*src, c)];
                        points[pi(*dst, c)] = [map1(&x, |v| v + t.x), map1(&y, |v| v + t.y), map1(&z, |v| v + t.z)];
                    });
                } else {
                    chunks!(|c| {
                        let [x, y, z] = points[pi(*src, c)];
                        let mut r = [[0.0; LANES]; 3];
                        for i in 0..LANES {
                            r[0][i] = c0.x * x[i] + c1.x * y[i] + c2.x * z[i] + t.x;
                            r[1][i] = c0.y * x[i] + c1.y * y[i] + c2.y * z[i] + t.y;
                            r[2][i] = c0.z * x[i] + c1.z * y[i] + c2.z * z[i] + t.z;
                        }
                        points[pi(*dst, c)] = r;
                    });
                }
            }
            Instr::Mirror { dst, src, axes } => chunks!(|c| {
                let mut r = points[pi(*src, c)];
                for (a, r) in r.iter_mut().enumerate() {
                    if axes.test(a) {
                        *r = map1(r, f32::abs);
                    }
                }
                points[pi(*dst, c)] = r;
            }),
            Instr::Elongate { dst, src, h } => chunks!(|c| {
                let mut r = points[pi(*src, c)];
                for (a, r) in r.iter_mut().enumerate() {
                    let h = h[a];
                    *r = map1(r, |v| v - v.max(-h).min(h));
                }
                points[pi(*dst, c)] = r;
            }),
            Instr::Prim { dst, p, prim } => chunks!(|c| {
                values[pi(*dst, c)] = primitive(prim, &points[pi(*p, c)]);
            }),
            Instr::PrimAt { dst, p, offset, prim } => {
                // The common primitives with the match hoisted out of the
                // chunk loop.
                match prim {
                    Primitive::Sphere(s) => chunks!(|c| {
                        values[pi(*dst, c)] = sphere_at(s.radius, *offset, &points[pi(*p, c)]);
                    }),
                    _ => chunks!(|c| {
                        values[pi(*dst, c)] = prim_at(prim, *offset, &points[pi(*p, c)]);
                    }),
                }
            }
            Instr::MinPrimAt { dst, a, p, offset, prim } => {
                let min = |a: f32, b: f32| if b < a { b } else { a };
                match prim {
                    Primitive::Sphere(s) => chunks!(|c| {
                        let b = sphere_at(s.radius, *offset, &points[pi(*p, c)]);
                        values[pi(*dst, c)] = map2(&values[pi(*a, c)], &b, min);
                    }),
                    _ => chunks!(|c| {
                        let b = prim_at(prim, *offset, &points[pi(*p, c)]);
                        values[pi(*dst, c)] = map2(&values[pi(*a, c)], &b, min);
                    }),
                }
            }
            Instr::Const { dst, v } => chunks!(|c| {
                values[pi(*dst, c)] = [*v; LANES];
            }),
            Instr::Min { dst, a, b } => chunks!(|c| {
                values[pi(*dst, c)] = map2(&values[pi(*a, c)], &values[pi(*b, c)], |a, b| if b < a { b } else { a });
            }),
            Instr::Max { dst, a, b } => chunks!(|c| {
                values[pi(*dst, c)] = map2(&values[pi(*a, c)], &values[pi(*b, c)], |a, b| if b > a { b } else { a });
            }),
            Instr::Difference { dst, a, b } => chunks!(|c| {
                values[pi(*dst, c)] = map2(&values[pi(*a, c)], &values[pi(*b, c)], |a, b| if -b > a { -b } else { a });
            }),
            Instr::Smooth { op, dst, a, b, k } => chunks!(|c| {
                values[pi(*dst, c)] = smooth(*op, &values[pi(*a, c)], &values[pi(*b, c)], *k);
            }),
            Instr::Chamfer { op, dst, a, b, k } => chunks!(|c| {
                values[pi(*dst, c)] = chamfer(*op, &values[pi(*a, c)], &values[pi(*b, c)], *k);
            }),
            Instr::Scale { dst, a, k } => chunks!(|c| {
                values[pi(*dst, c)] = map1(&values[pi(*a, c)], |v| v * k);
            }),
            Instr::Offset { dst, a, k } => chunks!(|c| {
                values[pi(*dst, c)] = map1(&values[pi(*a, c)], |v| v - k);
            }),
            Instr::Shell { dst, a, t } => chunks!(|c| {
                values[pi(*dst, c)] = map1(&values[pi(*a, c)], |v| v.abs() - t);
            }),
            Instr::Displace { dst, a, p, pattern, amplitude, frequency } => chunks!(|c| {
                let d = per_point(&points[pi(*p, c)], |q| amplitude * pattern.value(q * *frequency));
                values[pi(*dst, c)] = map2(&values[pi(*a, c)], &d, |a, d| a + d);
            }),
            Instr::Fallback { dst, p, shape } => chunks!(|c| {
                values[pi(*dst, c)] = per_point(&points[pi(*p, c)], |q| shape.distance(q));
            }),
        }
    }
}

/// Every chunk of the batch, [`BLOCK`] chunks at a time; a short last
/// chunk repeats its last point. The register files must hold
/// `registers · BLOCK` entries.
#[inline(always)]
pub(super) fn run_all(
    instrs: &[Instr],
    output: usize,
    (x, y, z): (&[f32], &[f32], &[f32]),
    out: &mut [f32],
    points: &mut [LanePoint],
    values: &mut [Lane],
) {
    let n = out.len();
    let mut start = 0;
    while start < n {
        let len = (n - start).min(LANES * BLOCK);
        let chunks = len.div_ceil(LANES);
        for c in 0..chunks {
            let mut p = [[0.0; LANES]; 3];
            for i in 0..LANES {
                let j = start + (c * LANES + i).min(len - 1);
                p[0][i] = x[j];
                p[1][i] = y[j];
                p[2][i] = z[j];
            }
            points[c] = p;
        }
        run_block::<BLOCK>(instrs, points, values, chunks);
        for c in 0..chunks {
            let k = c * LANES;
            let m = (len - k).min(LANES);
            let v = nan_where_nan(&points[c], values[output * BLOCK + c]);
            out[start + k..start + k + m].copy_from_slice(&v[..m]);
        }
        start += len;
    }
}

/// [`run_all`] compiled for AVX2 and FMA.
///
/// # Safety
/// The CPU must support AVX2 and FMA (checked by the caller with
/// `is_x86_feature_detected!`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn run_avx2(
    instrs: &[Instr],
    output: usize,
    xyz: (&[f32], &[f32], &[f32]),
    out: &mut [f32],
    points: &mut [LanePoint],
    values: &mut [Lane],
) {
    run_all(instrs, output, xyz, out, points, values)
}
