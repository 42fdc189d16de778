//! Shared by the examples: test meshes made in code and a minimal sphere
//! tracer (depth only), so the measurements need nothing but this crate.
#![allow(dead_code)]

use glam::Vec3;
use rayon::prelude::*;

#[allow(unused_imports)] // not every example uses it
pub use spheretrace_field::mesh::icosphere;

/// A torus around y with radii `big`, `small`, `nu × nv` quads.
pub fn torus(big: f32, small: f32, nu: usize, nv: usize) -> (Vec<Vec3>, Vec<[usize; 3]>) {
    let mut v = Vec::new();
    for i in 0..nu {
        let u = i as f32 / nu as f32 * std::f32::consts::TAU;
        for j in 0..nv {
            let w = j as f32 / nv as f32 * std::f32::consts::TAU;
            let r = big + small * w.cos();
            v.push(Vec3::new(r * u.cos(), small * w.sin(), r * u.sin()));
        }
    }
    let id = |i: usize, j: usize| (i % nu) * nv + (j % nv);
    let mut f = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            f.extend([[a, c, b], [a, d, c]]);
        }
    }
    (v, f)
}

/// The box [-h, h]³, each face split into n × n quads.
pub fn cube(h: Vec3, n: usize) -> (Vec<Vec3>, Vec<[usize; 3]>) {
    let mut v = Vec::new();
    let mut f = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = v.len();
            for j in 0..=n {
                for i in 0..=n {
                    let mut p = Vec3::ZERO;
                    p[axis] = sign * h[axis];
                    p[ua] = h[ua] * (2.0 * i as f32 / n as f32 - 1.0);
                    p[va] = h[va] * (2.0 * j as f32 / n as f32 - 1.0);
                    v.push(p);
                }
            }
            let id = |i: usize, j: usize| base + i + (n + 1) * j;
            for j in 0..n {
                for i in 0..n {
                    let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                    if sign > 0.0 {
                        f.extend([[a, b, c], [a, c, d]]);
                    } else {
                        f.extend([[a, c, b], [a, d, c]]);
                    }
                }
            }
        }
    }
    (v, f)
}

/// Depth (t along unit rays, +inf for a miss) of a `size × size` pinhole
/// image of a field whose Lipschitz constant is `l`, looking at the origin
/// from `eye`; also the number of field evaluations.
pub fn render(f: &(dyn Fn(Vec3) -> f32 + Sync), l: f32, eye: Vec3, size: usize) -> (Vec<f32>, u64) {
    let forward = (-eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let tan = (20f32).to_radians().tan();
    let rows: Vec<(Vec<f32>, u64)> = (0..size)
        .into_par_iter()
        .map(|j| {
            let mut evals = 0u64;
            let row = (0..size)
                .map(|i| {
                    let x = (2.0 * (i as f32 + 0.5) / size as f32 - 1.0) * tan;
                    let y = (1.0 - 2.0 * (j as f32 + 0.5) / size as f32) * tan;
                    let dir = (forward + right * x + up * y).normalize();
                    let mut t = 0.0f32;
                    for _ in 0..512 {
                        let d = f(eye + dir * t) / l;
                        evals += 1;
                        if d < 1e-4 * (1.0 + t) {
                            // Refine onto the surface so the stopping
                            // tolerance does not hide the field's error:
                            // keep taking safe steps, then bisect a bracket.
                            let (mut a, mut b) = (t, f32::NAN);
                            for _ in 0..64 {
                                let d = f(eye + dir * a) / l;
                                evals += 1;
                                if d <= 1e-7 {
                                    if d < 0.0 {
                                        b = a;
                                    }
                                    break;
                                }
                                let step = d.max(1e-5);
                                if f(eye + dir * (a + step)) < 0.0 {
                                    b = a + step;
                                    break;
                                }
                                a += d;
                            }
                            if b.is_finite() {
                                for _ in 0..30 {
                                    let m = 0.5 * (a + b);
                                    evals += 1;
                                    if f(eye + dir * m) < 0.0 {
                                        b = m;
                                    } else {
                                        a = m;
                                    }
                                }
                            }
                            return a;
                        }
                        t += d;
                        if t > 20.0 {
                            break;
                        }
                    }
                    f32::INFINITY
                })
                .collect();
            (row, evals)
        })
        .collect();
    let evals = rows.iter().map(|r| r.1).sum();
    (rows.into_iter().flat_map(|r| r.0).collect(), evals)
}

/// Median and 99th percentile of |a − b| over pixels hit in both, and the
/// number of pixels hit in one only.
pub fn depth_error(a: &[f32], b: &[f32]) -> (f32, f32, usize) {
    let mut d: Vec<f32> =
        a.iter().zip(b).filter(|(x, y)| x.is_finite() && y.is_finite()).map(|(x, y)| (x - y).abs()).collect();
    let mismatched = a.iter().zip(b).filter(|(x, y)| x.is_finite() != y.is_finite()).count();
    d.sort_by(f32::total_cmp);
    if d.is_empty() {
        return (0.0, 0.0, mismatched);
    }
    (d[d.len() / 2], d[(d.len() * 99 / 100).min(d.len() - 1)], mismatched)
}
