//! The quadratic error function of dual contouring: the point that is
//! nearest, in the least-squares sense, to the tangent planes at a cell's
//! edge crossings.
//!
//! With unit normals `n_i` at crossings `p_i`, the error of a point `x` is
//! `E(x) = Σ (n_i · (x − p_i))²`. Its normal equations `A x = b` with
//! `A = Σ n_i n_iᵀ` are singular on a flat patch (one plane: any point on
//! it is a solution) and on an edge (two planes: any point on the line), so
//! they are solved about the mass point `m` of the crossings with the
//! pseudo-inverse of `A`: `x = m + Σ_k v_k (v_k · r) / λ_k` over the
//! eigenpairs `(λ_k, v_k)` of `A` with `λ_k` above [`RELATIVE_CUTOFF`] times
//! the largest, where `r = Σ n_i (n_i · (p_i − m))`. Directions the planes
//! do not pin down keep the mass point's coordinate, which is what keeps a
//! vertex on a flat face or along an edge near the middle of its crossings.

use glam::{DMat3, DVec3};

/// Eigenvalues below this fraction of the largest are treated as zero:
/// singular values below 0.1 of the largest, the usual cut of dual
/// contouring. Curvature inside one cell gives eigenvalues far below it, so
/// smooth surfaces get the mass point's tangential position, while creases
/// of more than about 8° keep their sharp solution.
pub const RELATIVE_CUTOFF: f64 = 0.01;

/// The minimiser of the QEF of `planes` (point, unit normal), about their
/// mass point `mass`.
pub fn solve(planes: &[(DVec3, DVec3)], mass: DVec3) -> DVec3 {
    let mut a = DMat3::ZERO;
    let mut r = DVec3::ZERO;
    for &(p, n) in planes {
        a += outer(n, n);
        r += n * n.dot(p - mass);
    }
    let (values, vectors) = symmetric_eigen(a);
    let largest = values.max_element();
    if largest <= 0.0 {
        return mass;
    }
    let mut x = mass;
    for k in 0..3 {
        if values[k] > RELATIVE_CUTOFF * largest {
            let v = vectors.col(k);
            x += v * (v.dot(r) / values[k]);
        }
    }
    x
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Eigenvalues and eigenvectors (the columns) of a symmetric 3×3 matrix, by
/// cyclic Jacobi rotations. glam has no eigensolver, and a 3×3 Jacobi
/// converges to full precision in a handful of sweeps.
fn symmetric_eigen(m: DMat3) -> (DVec3, DMat3) {
    let mut a = m.to_cols_array_2d();
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..32 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        let scale = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if off <= 1e-30 * scale.max(1e-300) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            // signum(0) is 1: a zero θ rotates by 45°.
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← Jᵀ A J, with the rotation J in the (p, q) plane.
            for row in &mut a {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (ap, aq) = (a[p], a[q]);
            a[p] = std::array::from_fn(|k| c * ap[k] - s * aq[k]);
            a[q] = std::array::from_fn(|k| s * ap[k] + c * aq[k]);
            // V ← V J: `v[col]` holds column `col`.
            let (vp, vq) = (v[p], v[q]);
            v[p] = std::array::from_fn(|k| c * vp[k] - s * vq[k]);
            v[q] = std::array::from_fn(|k| s * vp[k] + c * vq[k]);
        }
    }
    (DVec3::new(a[0][0], a[1][1], a[2][2]), DMat3::from_cols(DVec3::from(v[0]), DVec3::from(v[1]), DVec3::from(v[2])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_reconstructs_the_matrix() {
        let m = DMat3::from_cols(DVec3::new(4.0, 1.0, -2.0), DVec3::new(1.0, 3.0, 0.5), DVec3::new(-2.0, 0.5, 1.0));
        let (l, v) = symmetric_eigen(m);
        let back = v * DMat3::from_diagonal(l) * v.transpose();
        for (a, b) in back.to_cols_array().iter().zip(m.to_cols_array()) {
            assert!((a - b).abs() < 1e-10, "{back:?} vs {m:?}");
        }
    }

    #[test]
    fn three_planes_meet_at_a_corner() {
        let corner = DVec3::new(0.3, 0.7, 0.2);
        let planes = [
            (corner + DVec3::new(0.0, 0.1, 0.4), DVec3::X),
            (corner + DVec3::new(0.2, 0.0, 0.1), DVec3::Y),
            (corner + DVec3::new(0.5, 0.3, 0.0), DVec3::Z),
        ];
        let x = solve(&planes, DVec3::splat(0.5));
        assert!((x - corner).length() < 1e-12, "{x}");
    }

    #[test]
    fn one_plane_keeps_the_mass_point_tangentially() {
        let planes = [(DVec3::new(0.2, 0.5, 0.9), DVec3::Y), (DVec3::new(0.8, 0.5, 0.1), DVec3::Y)];
        let x = solve(&planes, DVec3::new(0.5, 0.6, 0.5));
        assert!((x - DVec3::new(0.5, 0.5, 0.5)).length() < 1e-12, "{x}");
    }
}
