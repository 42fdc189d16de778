//! Transforms (§1.2 of the paper), applied as `D'(p) = D(T⁻¹p)` (eq. (5)).
//!
//! The paper's rotation formulas (11) and (13) are wrong: (11) is not a
//! rotation at all (its determinant is -1) and (13) mixes y and z into the
//! x and y components; its (9), about x, agrees with the derivation below.
//! Derived from eq. (5), a right-handed rotation by α about z is
//!
//! ```text
//! T = Rz(α) = [cos α  -sin α  0]     D'(p) = D(Rz(-α)·p)
//!             [sin α   cos α  0]           = D(( cos α·x + sin α·y,
//!             [  0       0    1]                -sin α·x + cos α·y,  z))
//! ```
//!
//! and likewise `D(x, cos α·y + sin α·z, -sin α·y + cos α·z)` about x and
//! `D(cos α·x - sin α·z, y, sin α·x + cos α·z)` about y. So `rotate_z(90)`
//! takes +x to +y. Chained calls apply in reading order:
//! `s.rotate_y(30).rotate_x(20)` rotates about y first.
//!
//! For a linear part M that is not a rotation times a uniform scale, `D(T⁻¹p)`
//! stretches distances by up to `1/σmin(M)`; multiplying by the smallest
//! singular value σmin makes the result a bound (never larger than the true
//! distance). Rotations, reflections and uniform scales keep exact fields
//! exact: for them `σmin = |s|` and the result is `s·D(p/s)`.

use glam::{Affine3A, Mat3, Vec3};

use crate::catalog::{Exactness, Kind, OpInfo, Param};
use crate::shape::{Node, Shape};

impl Shape {
    /// Moves the shape by `(x, y, z)`: `D(p - t)`, eq. (7).
    pub fn translate(&self, x: f32, y: f32, z: f32) -> Shape {
        self.transform(Affine3A::from_translation(Vec3::new(x, y, z)))
    }

    /// Moves the shape by `t`.
    pub fn translate_v(&self, t: Vec3) -> Shape {
        self.transform(Affine3A::from_translation(t))
    }

    /// Right-handed rotation about +x by `degrees`.
    pub fn rotate_x(&self, degrees: f32) -> Shape {
        self.transform(Affine3A::from_rotation_x(degrees.to_radians()))
    }

    /// Right-handed rotation about +y by `degrees`.
    pub fn rotate_y(&self, degrees: f32) -> Shape {
        self.transform(Affine3A::from_rotation_y(degrees.to_radians()))
    }

    /// Right-handed rotation about +z by `degrees` (`rotate_z(90)` takes +x
    /// to +y).
    pub fn rotate_z(&self, degrees: f32) -> Shape {
        self.transform(Affine3A::from_rotation_z(degrees.to_radians()))
    }

    /// Right-handed rotation by `degrees` about `axis` through the origin.
    /// A zero axis leaves the shape unchanged.
    pub fn rotate(&self, axis: Vec3, degrees: f32) -> Shape {
        match axis.try_normalize() {
            Some(a) => self.transform(Affine3A::from_axis_angle(a, degrees.to_radians())),
            None => self.clone(),
        }
    }

    /// Uniform scale by `s` about the origin: `s·D(p/s)`, which stays exact.
    /// A negative `s` also mirrors through the origin; `s = 0` collapses the
    /// shape to empty space.
    pub fn scale(&self, s: f32) -> Shape {
        self.transform(Affine3A::from_scale(Vec3::splat(s)))
    }

    /// Non-uniform scale by `(sx, sy, sz)`: a bound, multiplied by the
    /// smallest |factor|.
    pub fn scale_xyz(&self, s: Vec3) -> Shape {
        self.transform(Affine3A::from_scale(s))
    }

    /// Applies the affine map `m` (object to world): `σmin·D(m⁻¹p)`.
    /// Exact for rigid maps and uniform scales, a bound otherwise. A map
    /// that [`Shape::try_transform`] refuses gives empty space.
    pub fn transform(&self, m: Affine3A) -> Shape {
        self.try_transform(m).unwrap_or_else(|_| crate::ops::union(std::iter::empty()))
    }

    /// [`Shape::transform`], or why the map cannot be applied: it is not
    /// finite, it is singular relative to its own scale (its smallest
    /// stretch is below [`MIN_STRETCH_RATIO`] of its largest), or its
    /// inverse, combined with the transforms it folds into, leaves the
    /// range of `f32`. Uniform scales of any finite, normal size pass.
    pub fn try_transform(&self, m: Affine3A) -> Result<Shape, TransformError> {
        if !(m.matrix3.is_finite() && m.translation.is_finite()) {
            return Err(TransformError::NotFinite);
        }
        let (smin, smax) = singular_value_range(Mat3::from(m.matrix3));
        if !(smin > 0.0 && smin >= MIN_STRETCH_RATIO * smax) {
            return Err(TransformError::Singular { smallest: smin, largest: smax });
        }
        let inverse = inverse_f64(&m);
        let factor = smin as f32;
        // Fold chains of transforms into one: f2·(f1·D(inv1·(inv2·p))).
        let (child, inverse, factor) = match self.node() {
            Node::Transform { shape, inverse: inv1, factor: f1 } => (shape, *inv1 * inverse, f1 * factor),
            _ => (self, inverse, factor),
        };
        let normal = |x: f32| x.is_normal() && x > 0.0;
        if !(inverse.matrix3.is_finite() && inverse.translation.is_finite() && normal(factor)) {
            return Err(TransformError::OutOfRange { factor });
        }
        Ok(Shape::new(Node::Transform { shape: child.clone(), inverse, factor }))
    }
}

/// `m⁻¹`, computed in f64: the determinant of a uniform scale by 1e-13
/// (or 1e13) leaves f32's range, which would make an f32 inverse infinite.
pub(crate) fn inverse_f64(m: &Affine3A) -> Affine3A {
    let inverse = glam::DAffine3::from_cols_array(&m.to_cols_array().map(f64::from)).inverse();
    Affine3A::from_cols_array(&inverse.to_cols_array().map(|x| x as f32))
}

/// The smallest ratio of a transform's smallest to largest stretch
/// (singular value) that [`Shape::try_transform`] accepts: below it the
/// `f32` inverse keeps fewer than about six correct bits in the thin
/// direction.
pub const MIN_STRETCH_RATIO: f64 = 1e-6;

/// Why [`Shape::try_transform`] refused a map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TransformError {
    /// A matrix entry or the translation is NaN or infinite.
    NotFinite,
    /// The map flattens space: its smallest stretch is 0 or tiny against
    /// its largest.
    Singular { smallest: f64, largest: f64 },
    /// The map is fine alone but, folded with the transforms below it,
    /// scales by more than `f32` holds.
    OutOfRange { factor: f32 },
}

impl std::fmt::Display for TransformError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TransformError::NotFinite => write!(f, "the transform has a NaN or infinite entry"),
            TransformError::Singular { smallest, largest } if *smallest <= 0.0 => {
                write!(f, "the transform is singular (it flattens space; its largest stretch is {largest:e})")
            }
            TransformError::Singular { smallest, largest } => write!(
                f,
                "the transform is nearly singular: its smallest stretch {smallest:e} is less than {MIN_STRETCH_RATIO:e} of its largest {largest:e}"
            ),
            TransformError::OutOfRange { factor } => write!(
                f,
                "the transform, combined with the transforms already on the shape, scales by {factor:e}, outside the range of 32-bit floats"
            ),
        }
    }
}

impl std::error::Error for TransformError {}

/// True when `m`'s linear part is a rotation or reflection times a uniform
/// scale, so transformed exact fields stay exact.
pub fn is_rigid_or_uniform(m: &Affine3A) -> bool {
    let a = Mat3::from(m.matrix3);
    let g = a.transpose() * a;
    let s = (g.x_axis.x + g.y_axis.y + g.z_axis.z) / 3.0;
    let tol = 1e-5 * s.abs().max(1e-20);
    let diag = Mat3::from_diagonal(Vec3::splat(s));
    let d = g - diag;
    d.x_axis.abs().max_element() <= tol && d.y_axis.abs().max_element() <= tol && d.z_axis.abs().max_element() <= tol
}

/// The smallest singular value of `m`: the square root of the smallest
/// eigenvalue of the symmetric matrix `mᵀm`, by the closed-form
/// trigonometric solution of its characteristic cubic.
pub fn smallest_singular_value(m: Mat3) -> f32 {
    singular_value_range(m).0 as f32
}

/// The smallest and largest singular values of `m`, in `f64` (so neither
/// `mᵀm` nor the result overflows for any finite `f32` matrix): square
/// roots of the extreme eigenvalues of `mᵀm`.
pub fn singular_value_range(m: Mat3) -> (f64, f64) {
    let m = glam::DMat3::from_cols_array(&m.to_cols_array().map(f64::from));
    let g = (m.transpose() * m).to_cols_array_2d();
    let p1 = g[0][1].powi(2) + g[0][2].powi(2) + g[1][2].powi(2);
    let (a, b, c) = (g[0][0], g[1][1], g[2][2]);
    let (min_eig, max_eig) = if p1 <= 1e-30 * (a * a + b * b + c * c).max(1e-300) {
        (a.min(b).min(c), a.max(b).max(c))
    } else {
        let q = (a + b + c) / 3.0;
        let p2 = (a - q).powi(2) + (b - q).powi(2) + (c - q).powi(2) + 2.0 * p1;
        let p = (p2 / 6.0).sqrt();
        let bm = |i: usize, j: usize| (g[i][j] - if i == j { q } else { 0.0 }) / p;
        let det = bm(0, 0) * (bm(1, 1) * bm(2, 2) - bm(1, 2) * bm(2, 1))
            - bm(0, 1) * (bm(1, 0) * bm(2, 2) - bm(1, 2) * bm(2, 0))
            + bm(0, 2) * (bm(1, 0) * bm(2, 1) - bm(1, 1) * bm(2, 0));
        let r = (det / 2.0).clamp(-1.0, 1.0);
        let phi = r.acos() / 3.0;
        // Eigenvalues q + 2p·cos(phi + 2πk/3); k = 0 is the largest and
        // k = 1 the smallest.
        (q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos(), q + 2.0 * p * phi.cos())
    };
    (min_eig.max(0.0).sqrt(), max_eig.max(0.0).sqrt())
}

const DEG: Param = Param { name: "degrees", ty: "float", doc: "angle in degrees, right-handed" };
const ROT_SUMMARY: &str = "Right-handed rotation (counter-clockwise looking down the axis toward the origin).";

/// Catalogue entries of the transforms.
pub static CATALOG: &[OpInfo] = &[
    OpInfo {
        name: "translate",
        kind: Kind::Transform,
        params: &[
            Param { name: "x", ty: "float", doc: "offset along x" },
            Param { name: "y", ty: "float", doc: "offset along y" },
            Param { name: "z", ty: "float", doc: "offset along z" },
        ],
        summary: "Moves the shape by (x, y, z).",
        formula: "D(p - t)",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "paper eq. (5)-(7)",
    },
    OpInfo {
        name: "rotate_x",
        kind: Kind::Transform,
        params: &[DEG],
        summary: ROT_SUMMARY,
        formula: "D(x, cos a·y + sin a·z, -sin a·y + cos a·z)",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "derived from paper eq. (5); agrees with eq. (9)",
    },
    OpInfo {
        name: "rotate_y",
        kind: Kind::Transform,
        params: &[DEG],
        summary: ROT_SUMMARY,
        formula: "D(cos a·x - sin a·z, y, sin a·x + cos a·z)",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "derived from paper eq. (5); corrects eq. (11)",
    },
    OpInfo {
        name: "rotate_z",
        kind: Kind::Transform,
        params: &[DEG],
        summary: "Right-handed rotation about z: rotate_z(90) takes +x to +y.",
        formula: "D(cos a·x + sin a·y, -sin a·x + cos a·y, z)",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "derived from paper eq. (5); corrects eq. (13)",
    },
    OpInfo {
        name: "rotate",
        kind: Kind::Transform,
        params: &[Param { name: "axis", ty: "vec3", doc: "rotation axis (normalised)" }, DEG],
        summary: "Right-handed rotation about any axis through the origin (Rodrigues).",
        formula: "D(R(axis, -a)·p)",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "derived from paper eq. (5)",
    },
    OpInfo {
        name: "scale",
        kind: Kind::Transform,
        params: &[Param { name: "s", ty: "float", doc: "uniform factor, nonzero" }],
        summary: "Uniform scale about the origin; stays exact.",
        formula: "|s|·D(p/s)",
        exactness: Exactness::Exact,
        lipschitz: "1",
        source: "Quilez \"distance functions\" (opScale)",
    },
    OpInfo {
        name: "scale_xyz",
        kind: Kind::Transform,
        params: &[Param { name: "s", ty: "vec3", doc: "per-axis factors, nonzero" }],
        summary: "Non-uniform scale: a bound, multiplied by the smallest |factor|.",
        formula: "min|s_i|·D(p/s)",
        exactness: Exactness::Bound,
        lipschitz: "1",
        source: "singular-value bound, derived from paper eq. (5)",
    },
    OpInfo {
        name: "transform",
        kind: Kind::Transform,
        params: &[Param { name: "m", ty: "mat4", doc: "affine object-to-world matrix (row-major 3x4 or 4x4)" }],
        summary: "Any invertible affine map. Rigid maps and uniform scales stay exact; others are bounds.",
        formula: "σmin(M)·D(M⁻¹(p - t))",
        exactness: Exactness::Bound,
        lipschitz: "1",
        source: "singular-value bound, derived from paper eq. (5)",
    },
];
