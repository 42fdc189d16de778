//! Sampled distance fields: a regular 3D grid of values, evaluated by
//! trilinear interpolation (the "offline" field of §1.5 of the paper).
//!
//! # Layout
//! Samples sit on the cell corners. With dimensions `(nx, ny, nz)` (each
//! at least 2) and bounds `[min, max]`, sample `(i, j, k)` (i along x)
//! sits at `min + (i, j, k) / (n − 1) · (max − min)` and is stored at
//! index `i + nx·(j + ny·k)`: the array is indexed `[z][y][x]`, x fastest,
//! which is what a C-order `.npy` of shape `(nz, ny, nx)` holds.
//!
//! # Inside the box
//! The value is the trilinear interpolant `f` of the eight corners of the
//! cell containing `p`. It is continuous everywhere and polynomial in each
//! cell, so along a ray it is a continuous piecewise cubic: any bracketing
//! root finder converges to its zero crossing (the renderer's generic
//! secant / false-position refinement does), and [`Grid::ray_root`] finds
//! it exactly cell by cell.
//!
//! # Outside the box
//! Let `q` be the nearest point of the box, `d = |p − q|`, `v = f(q)`, `L`
//! the interpolant's Lipschitz constant ([`Grid::lipschitz`]) and
//! `ℓ = min(1, L)`. The field is continued by
//!
//! ```text
//! D(p) = sqrt((ℓ·d)² + v²)   if v >= 0
//! D(p) = ℓ·d + v             if v <  0
//! ```
//!
//! Both are continuous at the box (`d = 0`) and across `v = 0`. `d` grows
//! along the outward normal cone of `q` while `f(q)` changes only along
//! the box, so the two gradients are orthogonal. For `v >= 0` that gives
//! `|∇D|² = (ℓ⁴d² + v²|∇f|²) / D² <= L²`: the continuation is L-Lipschitz
//! and, for a distance grid, close to the true distance (for points of a
//! solid inside a convex box, `|p − s|² >= d² + |q − s|²`). For `v < 0` the
//! gradients add in quadrature, `|∇D| <= sqrt(ℓ² + L²)`. An M-Lipschitz
//! field satisfies `D(p) / M <= distance(p, {D = 0})`, so the grid node
//! reports `M = L` when every boundary sample is `>= 0` (a padded bake) and
//! `M = sqrt(ℓ² + L²)` otherwise ([`Grid::field_lipschitz`]); the marcher's
//! step `D / M` is then safe. Where the solid touches the box (`v < 0` on a
//! face) the continuation extends it outward by `|v| / ℓ`; pad the bounds
//! so that the boundary samples are positive.
//!
//! The simpler `d + v` is *not* a bound: for a distance grid its gradient
//! reaches `sqrt(2)`, so it can overshoot by 41% (the same argument as the
//! twist continuation in [`crate::domain`]).
//!
//! # Lipschitz constant
//! [`Grid::lipschitz_estimate`] returns two numbers:
//! - `samples`: the largest `|Δf| / distance` over pairs of neighbouring
//!   samples along the axes, the face diagonals and the body diagonals: an
//!   estimate of the sampled function's constant (about 1 for a distance
//!   grid, larger for a scaled or learned field). It is not a bound: even
//!   for a linear field it only sees the projections of the gradient on 13
//!   lattice directions and can fall short of `|∇f|` by up to 11%.
//! - `trilinear`: the *exact* Lipschitz constant of the interpolant. In a
//!   cell, `∂f/∂x` is bilinear in `(y, z)` and independent of `x` (likewise
//!   for y and z), so `|∇f|²` is convex along every axis-parallel line and
//!   its maximum over the cell is attained at a corner, where `∇f` is the
//!   three one-sided edge differences. It lies in
//!   `[samples / √3, √3 · samples]`: √3 is the safety factor trilinear
//!   interpolation needs over the sample estimate, reached at kinks of the
//!   field (a distance grid's medial axis, sharp corners).
//!
//! The grid's node uses `trilinear` (floored at a tiny positive value, and
//! raised for the continuation as above), so the marcher's step `D / L` is
//! safe without any tolerance. A caller who
//! prefers speed over the guarantee may set another value with
//! [`Grid::with_lipschitz`] (for instance `samples`; near kinks the
//! overshoot is then bounded by about a cell diagonal).
//!
//! # Gradients
//! [`Grid::gradient`] is the exact gradient of [`Grid::distance`]: inside,
//! the derivative of the cell's trilinear polynomial. Its tangential
//! components are continuous across a cell face, but the normal component
//! jumps (the interpolant is only C⁰), which shows as facets in shading at
//! low resolution. [`Grid::smooth_gradient`] instead interpolates gradients
//! estimated at the samples by central differences, which is continuous
//! across cells; [`Grid::normal`] uses it.

use std::fmt;
use std::ops::Range;
use std::sync::Arc;

use glam::Vec3;

use crate::aabb::Aabb;
use crate::catalog::{Exactness, Kind, OpInfo, Param};
use crate::shape::{Node, Shape};

/// Why a grid could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum GridError {
    /// A dimension is below 2 (a grid needs two samples per axis).
    TooFewSamples { dims: [usize; 3] },
    /// `nx·ny·nz` overflows `usize`.
    TooLarge { dims: [usize; 3] },
    /// The sample count differs from `nx·ny·nz`.
    LengthMismatch { expected: usize, actual: usize },
    /// The bounds are not finite, or `max <= min` on some axis.
    BadBounds { min: Vec3, max: Vec3 },
    /// A sample is NaN or infinite.
    NonFinite { index: [usize; 3], value: f32 },
    /// A Lipschitz constant that is not finite and positive.
    BadLipschitz { value: f32 },
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GridError::TooFewSamples { dims } => {
                write!(f, "grid dimensions {dims:?} (x, y, z): each needs at least 2 samples")
            }
            GridError::TooLarge { dims } => write!(f, "grid dimensions {dims:?} overflow the sample count"),
            GridError::LengthMismatch { expected, actual } => {
                write!(f, "grid needs {expected} samples, got {actual}")
            }
            GridError::BadBounds { min, max } => {
                write!(f, "grid bounds {min} .. {max} must be finite with max > min on every axis")
            }
            GridError::NonFinite { index, value } => {
                write!(f, "grid sample (x, y, z) = {index:?} is {value}; samples must be finite")
            }
            GridError::BadLipschitz { value } => {
                write!(f, "grid Lipschitz constant {value} must be finite and positive")
            }
        }
    }
}

impl std::error::Error for GridError {}

/// The two Lipschitz figures of a grid; see the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LipschitzEstimate {
    /// Largest `|Δf| / distance` over axis, face-diagonal and body-diagonal
    /// neighbours.
    pub samples: f32,
    /// The exact Lipschitz constant of the trilinear interpolant.
    pub trilinear: f32,
}

impl LipschitzEstimate {
    pub const ZERO: LipschitzEstimate = LipschitzEstimate { samples: 0.0, trilinear: 0.0 };

    /// The component-wise maximum (to combine estimates of slabs).
    pub fn max(self, other: LipschitzEstimate) -> LipschitzEstimate {
        LipschitzEstimate { samples: self.samples.max(other.samples), trilinear: self.trilinear.max(other.trilinear) }
    }
}

/// The smallest Lipschitz constant [`Grid::new`] assigns: a constant grid
/// has constant 0, but the marcher divides by it.
pub const MIN_LIPSCHITZ: f32 = 1e-6;

/// A sampled field on a regular grid; see the module docs for the layout
/// and the formulas.
///
/// A grid is immutable. Shape nodes share it through an `Arc`, so a large
/// grid is held once however many shapes use it; `clone` copies the
/// samples.
#[derive(Clone, PartialEq)]
pub struct Grid {
    samples: Vec<f32>,
    dims: [usize; 3],
    bounds: Aabb,
    /// Sample spacing `(max − min) / (n − 1)` per axis.
    spacing: Vec3,
    /// `(n − 1) / (max − min)`: world to grid coordinates.
    scale: Vec3,
    lipschitz: f32,
    /// The smallest sample on the boundary faces.
    boundary_min: f32,
}

impl fmt::Debug for Grid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Grid")
            .field("dims", &self.dims)
            .field("bounds", &self.bounds)
            .field("lipschitz", &self.lipschitz)
            .finish_non_exhaustive()
    }
}

impl Grid {
    /// A grid of `dims = [nx, ny, nz]` samples over `bounds`, with samples
    /// in `[z][y][x]` order. Computes the Lipschitz constant (serially;
    /// use [`Grid::with_lipschitz`] to supply one computed elsewhere).
    pub fn new(dims: [usize; 3], bounds: Aabb, samples: Vec<f32>) -> Result<Grid, GridError> {
        let mut grid = Grid::unchecked_lipschitz(dims, bounds, samples)?;
        grid.lipschitz = grid.lipschitz_trilinear().max(MIN_LIPSCHITZ);
        Ok(grid)
    }

    /// Like [`Grid::new`] but with the Lipschitz constant given, e.g.
    /// computed in parallel by slabs ([`Grid::lipschitz_estimate_slab`]) or
    /// chosen by the user. The marcher trusts it: a value below the
    /// interpolant's true constant can make it step through the surface.
    pub fn new_with_lipschitz(
        dims: [usize; 3],
        bounds: Aabb,
        samples: Vec<f32>,
        lipschitz: f32,
    ) -> Result<Grid, GridError> {
        Grid::unchecked_lipschitz(dims, bounds, samples)?.with_lipschitz(lipschitz)
    }

    /// The same grid with another Lipschitz constant (see
    /// [`Grid::new_with_lipschitz`]); the samples are moved, not copied.
    pub fn with_lipschitz(mut self, lipschitz: f32) -> Result<Grid, GridError> {
        if !(lipschitz.is_finite() && lipschitz > 0.0) {
            return Err(GridError::BadLipschitz { value: lipschitz });
        }
        self.lipschitz = lipschitz;
        Ok(self)
    }

    /// Samples `f` at every grid point, serially (`spheretrace-field` bakes
    /// in parallel).
    pub fn from_fn(dims: [usize; 3], bounds: Aabb, mut f: impl FnMut(Vec3) -> f32) -> Result<Grid, GridError> {
        let n = checked_count(dims)?;
        check_bounds(bounds)?;
        let mut samples = Vec::with_capacity(n);
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    samples.push(f(sample_position(dims, bounds, [i, j, k])));
                }
            }
        }
        Grid::new(dims, bounds, samples)
    }

    fn unchecked_lipschitz(dims: [usize; 3], bounds: Aabb, samples: Vec<f32>) -> Result<Grid, GridError> {
        let n = checked_count(dims)?;
        if samples.len() != n {
            return Err(GridError::LengthMismatch { expected: n, actual: samples.len() });
        }
        check_bounds(bounds)?;
        if let Some(at) = samples.iter().position(|v| !v.is_finite()) {
            let index = [at % dims[0], (at / dims[0]) % dims[1], at / (dims[0] * dims[1])];
            return Err(GridError::NonFinite { index, value: samples[at] });
        }
        let cells = Vec3::new((dims[0] - 1) as f32, (dims[1] - 1) as f32, (dims[2] - 1) as f32);
        let size = bounds.size();
        let mut grid = Grid {
            samples,
            dims,
            bounds,
            spacing: size / cells,
            scale: cells / size,
            lipschitz: 1.0,
            boundary_min: 0.0,
        };
        grid.boundary_min = boundary_min(&grid);
        Ok(grid)
    }

    /// `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The box the samples span (corner samples sit on its corners).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The distance between neighbouring samples along each axis.
    pub fn spacing(&self) -> Vec3 {
        self.spacing
    }

    /// All samples, `[z][y][x]` order.
    pub fn samples(&self) -> &[f32] {
        &self.samples
    }

    /// Gives the samples back.
    pub fn into_samples(self) -> Vec<f32> {
        self.samples
    }

    /// The storage index of sample `(i, j, k)`: `i + nx·(j + ny·k)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Sample `(i, j, k)` (i along x).
    ///
    /// # Panics
    /// If the index is outside the grid.
    #[inline]
    pub fn sample(&self, i: usize, j: usize, k: usize) -> f32 {
        assert!(i < self.dims[0] && j < self.dims[1] && k < self.dims[2], "grid index out of range");
        self.samples[self.index(i, j, k)]
    }

    /// Where sample `(i, j, k)` sits: `min + (i, j, k)/(n − 1)·(max − min)`.
    pub fn sample_position(&self, i: usize, j: usize, k: usize) -> Vec3 {
        sample_position(self.dims, self.bounds, [i, j, k])
    }

    /// Where sample `idx = [i, j, k]` of a `dims` grid over `bounds` sits
    /// (the same formula, for code that fills samples before a grid
    /// exists). The first and last samples sit exactly on the box.
    pub fn position(dims: [usize; 3], bounds: Aabb, idx: [usize; 3]) -> Vec3 {
        sample_position(dims, bounds, idx)
    }

    /// The Lipschitz constant `L` of the interpolant inside the box (by
    /// default the exact one, `lipschitz_estimate().trilinear`).
    pub fn lipschitz(&self) -> f32 {
        self.lipschitz
    }

    /// The Lipschitz constant of [`Grid::distance`] over all space, which
    /// the grid's node reports: `L`, or `sqrt(min(1, L)² + L²)` when some
    /// boundary sample is negative (see the module docs).
    pub fn field_lipschitz(&self) -> f32 {
        if self.boundary_min >= 0.0 {
            self.lipschitz
        } else {
            self.outside_slope().hypot(self.lipschitz)
        }
    }

    /// The smallest sample on the box's faces.
    pub fn boundary_min(&self) -> f32 {
        self.boundary_min
    }

    /// `ℓ = min(1, L)`: the slope of the continuation along the outward
    /// normal.
    #[inline]
    fn outside_slope(&self) -> f32 {
        self.lipschitz.min(1.0)
    }

    /// Both Lipschitz figures (see the module docs), over the whole grid.
    pub fn lipschitz_estimate(&self) -> LipschitzEstimate {
        self.lipschitz_estimate_slab(0..self.dims[2] - 1)
    }

    /// The Lipschitz figures of the cells `k in z_cells` (cell k spans
    /// samples k and k + 1 along z). The maximum over slabs covering
    /// `0..nz − 1` equals [`Grid::lipschitz_estimate`], so slabs can be
    /// computed in parallel.
    pub fn lipschitz_estimate_slab(&self, z_cells: Range<usize>) -> LipschitzEstimate {
        let [nx, ny, nz] = self.dims;
        let h = self.spacing;
        let inv = h.recip();
        // Pair lengths of the face and body diagonals.
        let dxy = h.x.hypot(h.y).recip();
        let dxz = h.x.hypot(h.z).recip();
        let dyz = h.y.hypot(h.z).recip();
        let dxyz = h.length().recip();
        let mut samples = 0.0f32;
        let mut trilinear = 0.0f32;
        let end = z_cells.end.min(nz - 1);
        for k in z_cells.start.min(end)..end {
            for j in 0..ny - 1 {
                for i in 0..nx - 1 {
                    let c = self.corners(i, j, k);
                    // Edge differences: ex[b][c] is the x-edge at (y = b, z = c), etc.
                    let mut ex = [[0.0f32; 2]; 2];
                    let mut ey = [[0.0f32; 2]; 2];
                    let mut ez = [[0.0f32; 2]; 2];
                    for a in 0..2 {
                        for b in 0..2 {
                            ex[a][b] = (c[corner(1, a, b)] - c[corner(0, a, b)]) * inv.x;
                            ey[a][b] = (c[corner(a, 1, b)] - c[corner(a, 0, b)]) * inv.y;
                            ez[a][b] = (c[corner(a, b, 1)] - c[corner(a, b, 0)]) * inv.z;
                        }
                    }
                    for a in 0..2 {
                        for b in 0..2 {
                            samples = samples.max(ex[a][b].abs()).max(ey[a][b].abs()).max(ez[a][b].abs());
                            for cc in 0..2 {
                                let g2 = ex[b][cc] * ex[b][cc] + ey[a][cc] * ey[a][cc] + ez[a][b] * ez[a][b];
                                trilinear = trilinear.max(g2);
                            }
                        }
                    }
                    // Face diagonals (both per face pair) and body diagonals.
                    for a in 0..2 {
                        let xy = (c[corner(1, 1, a)] - c[corner(0, 0, a)])
                            .abs()
                            .max((c[corner(1, 0, a)] - c[corner(0, 1, a)]).abs());
                        let xz = (c[corner(1, a, 1)] - c[corner(0, a, 0)])
                            .abs()
                            .max((c[corner(1, a, 0)] - c[corner(0, a, 1)]).abs());
                        let yz = (c[corner(a, 1, 1)] - c[corner(a, 0, 0)])
                            .abs()
                            .max((c[corner(a, 1, 0)] - c[corner(a, 0, 1)]).abs());
                        samples = samples.max(xy * dxy).max(xz * dxz).max(yz * dyz);
                    }
                    for a in 0..2 {
                        for b in 0..2 {
                            let body = (c[corner(1, 1 - a, 1 - b)] - c[corner(0, a, b)]).abs();
                            samples = samples.max(body * dxyz);
                        }
                    }
                }
            }
        }
        LipschitzEstimate { samples, trilinear: trilinear.sqrt() }
    }

    /// The exact Lipschitz constant of the interpolant (the `trilinear`
    /// figure of [`Grid::lipschitz_estimate`], bit for bit) by a faster
    /// route: the corner gradient of a cell at sample `v` takes one edge
    /// difference per axis, on the side of that cell, and every
    /// combination of sides that stays in the grid is a cell, so the
    /// largest corner gradient at `v` is `sqrt(Σ_axis max(|Δ⁻|, |Δ⁺|)² / h²)`.
    pub fn lipschitz_trilinear(&self) -> f32 {
        self.lipschitz_trilinear_slab(0..self.dims[2])
    }

    /// [`Grid::lipschitz_trilinear`] over the samples `k in z_samples`
    /// (slabs covering `0..nz` combine by `max`, for parallel use).
    pub fn lipschitz_trilinear_slab(&self, z_samples: Range<usize>) -> f32 {
        let [nx, ny, nz] = self.dims;
        let inv = self.spacing.recip();
        let (sy, sz) = (nx, nx * ny);
        let s = &self.samples;
        let mut best = 0.0f32;
        let end = z_samples.end.min(nz);
        for k in z_samples.start.min(end)..end {
            for j in 0..ny {
                let row = self.index(0, j, k);
                for i in 0..nx {
                    let at = row + i;
                    let v = s[at];
                    let side = |lo: bool, hi: bool, stride: usize| {
                        let m = if lo { (v - s[at - stride]).abs() } else { 0.0 };
                        let p = if hi { (s[at + stride] - v).abs() } else { 0.0 };
                        m.max(p)
                    };
                    let ex = side(i > 0, i + 1 < nx, 1) * inv.x;
                    let ey = side(j > 0, j + 1 < ny, sy) * inv.y;
                    let ez = side(k > 0, k + 1 < nz, sz) * inv.z;
                    best = best.max(ex * ex + ey * ey + ez * ez);
                }
            }
        }
        best.sqrt()
    }

    /// The eight corner samples of cell `(i, j, k)`, indexed by
    /// [`corner`]`(a, b, c)` with a, b, c in {0, 1} along x, y, z.
    #[inline]
    fn corners(&self, i: usize, j: usize, k: usize) -> [f32; 8] {
        let nx = self.dims[0];
        let sxy = nx * self.dims[1];
        let base = self.index(i, j, k);
        let s = &self.samples;
        [
            s[base],
            s[base + 1],
            s[base + nx],
            s[base + nx + 1],
            s[base + sxy],
            s[base + sxy + 1],
            s[base + sxy + nx],
            s[base + sxy + nx + 1],
        ]
    }

    /// The cell containing the (box-clamped) point `p` and the position in
    /// it, each coordinate in `[0, 1]`. Points on a face between two cells
    /// go to the upper one (except on the last face).
    #[inline]
    fn locate(&self, p: Vec3) -> ([usize; 3], Vec3) {
        let u = (p - self.bounds.min) * self.scale;
        let mut cell = [0usize; 3];
        let mut t = Vec3::ZERO;
        for a in 0..3 {
            let last = (self.dims[a] - 2) as f32;
            let c = u[a].floor().clamp(0.0, last);
            cell[a] = c as usize;
            t[a] = (u[a] - c).clamp(0.0, 1.0);
        }
        (cell, t)
    }

    /// The trilinear interpolant at the point of the box nearest to `p`.
    #[inline]
    pub fn interpolate(&self, p: Vec3) -> f32 {
        let (cell, t) = self.locate(p);
        trilinear(&self.corners(cell[0], cell[1], cell[2]), t)
    }

    /// The field at `p`: the interpolant inside the box, the continuation
    /// of the module docs outside. Lipschitz with constant
    /// [`Grid::field_lipschitz`].
    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let q = self.bounds.clamp(p);
        let v = self.interpolate(q);
        if q == p {
            return v;
        }
        let ld = self.outside_slope() * (p - q).length();
        if v >= 0.0 {
            ld.hypot(v)
        } else {
            ld + v
        }
    }

    /// The gradient of the interpolant at the box-clamped `p`, in world
    /// units (the derivative of the cell's trilinear polynomial).
    pub fn interpolated_gradient(&self, p: Vec3) -> Vec3 {
        let (cell, t) = self.locate(p);
        trilinear_gradient(&self.corners(cell[0], cell[1], cell[2]), t) * self.scale
    }

    /// The exact gradient of [`Grid::distance`] (one-sided on cell faces).
    pub fn gradient(&self, p: Vec3) -> Vec3 {
        self.continue_gradient(p, self.interpolated_gradient(self.bounds.clamp(p)))
    }

    /// A gradient that is continuous across cells: central-difference
    /// gradients at the eight corner samples (one-sided at the border of
    /// the grid), interpolated trilinearly. Outside the box it is
    /// continued like [`Grid::gradient`].
    pub fn smooth_gradient(&self, p: Vec3) -> Vec3 {
        let q = self.bounds.clamp(p);
        let (cell, t) = self.locate(q);
        let mut gs = [Vec3::ZERO; 8];
        for (n, g) in gs.iter_mut().enumerate() {
            let idx = [cell[0] + (n & 1), cell[1] + ((n >> 1) & 1), cell[2] + ((n >> 2) & 1)];
            *g = self.sample_gradient(idx);
        }
        let mut g = Vec3::ZERO;
        for (n, gn) in gs.iter().enumerate() {
            let wx = if n & 1 == 1 { t.x } else { 1.0 - t.x };
            let wy = if (n >> 1) & 1 == 1 { t.y } else { 1.0 - t.y };
            let wz = if (n >> 2) & 1 == 1 { t.z } else { 1.0 - t.z };
            g += *gn * (wx * wy * wz);
        }
        self.continue_gradient(p, g)
    }

    /// The unit normal from [`Grid::smooth_gradient`], or zero where it
    /// vanishes.
    pub fn normal(&self, p: Vec3) -> Vec3 {
        self.smooth_gradient(p).normalize_or_zero()
    }

    /// Central-difference gradient at a sample (one-sided on the border).
    fn sample_gradient(&self, idx: [usize; 3]) -> Vec3 {
        let mut g = Vec3::ZERO;
        for a in 0..3 {
            let lo = idx[a].saturating_sub(1);
            let hi = (idx[a] + 1).min(self.dims[a] - 1);
            let mut il = idx;
            let mut ih = idx;
            il[a] = lo;
            ih[a] = hi;
            let dv = self.samples[self.index(ih[0], ih[1], ih[2])] - self.samples[self.index(il[0], il[1], il[2])];
            g[a] = dv / ((hi - lo) as f32 * self.spacing[a]);
        }
        g
    }

    /// Turns the gradient `g` of the interpolant at the clamped point into
    /// the gradient of the field at `p` (unchanged inside the box).
    fn continue_gradient(&self, p: Vec3, mut g: Vec3) -> Vec3 {
        let q = self.bounds.clamp(p);
        if q == p {
            return g;
        }
        // f(q(p)) only varies along the axes where p is not clamped.
        for a in 0..3 {
            if p[a] != q[a] {
                g[a] = 0.0;
            }
        }
        let d = (p - q).length();
        let n = (p - q) / d;
        let l = self.outside_slope();
        let v = self.interpolate(q);
        if v >= 0.0 {
            let dist = (l * d).hypot(v);
            (n * (l * l * d) + g * v) / dist
        } else {
            n * l + g
        }
    }

    /// The first zero crossing of the interpolant along `o + t·dir` for
    /// `t` in `[t0, t1]` (clipped to the box), found exactly in each cell
    /// the ray crosses: there the field is a cubic in `t`, split at its
    /// turning points and bisected to f32 precision. `None` when the
    /// sign does not change on the interval (tangential touches where
    /// the field reaches zero without crossing are missed).
    ///
    /// A renderer can call it to refine a hit on a grid that is the whole
    /// scene (in the grid's frame); in a CSG tree the generic refinement
    /// on the continuous field finds the same root.
    pub fn ray_root(&self, o: Vec3, dir: Vec3, t0: f32, t1: f32) -> Option<f32> {
        let (b0, b1) = self.bounds.ray_interval(o, dir)?;
        let (mut ta, tend) = (t0.max(b0), t1.min(b1));
        if ta.is_nan() || tend.is_nan() || ta > tend || dir == Vec3::ZERO {
            return None;
        }
        // Cells crossed, in order: step from cell to cell at the nearest
        // face along the ray (Amanatides–Woo).
        let mid = o + dir * ta;
        let (mut cell, _) = self.locate(mid);
        let mut guard = self.dims.iter().sum::<usize>() + 3;
        while ta <= tend && guard > 0 {
            guard -= 1;
            let lo = self.bounds.min + Vec3::new(cell[0] as f32, cell[1] as f32, cell[2] as f32) * self.spacing;
            let mut texit = tend;
            let mut axis = None;
            for a in 0..3 {
                if dir[a] == 0.0 {
                    continue;
                }
                let face = if dir[a] > 0.0 { lo[a] + self.spacing[a] } else { lo[a] };
                let t = (face - o[a]) / dir[a];
                if t < texit {
                    texit = t;
                    axis = Some(a);
                }
            }
            let tb = texit.max(ta);
            let c = self.corners(cell[0], cell[1], cell[2]);
            let f = |t: f32| trilinear(&c, ((o + dir * t - lo) * self.scale).clamp(Vec3::ZERO, Vec3::ONE));
            if let Some(t) = first_root_cubic(f, ta, tb) {
                return Some(t);
            }
            let Some(a) = axis else { break };
            if dir[a] > 0.0 {
                if cell[a] + 2 >= self.dims[a] {
                    break;
                }
                cell[a] += 1;
            } else {
                if cell[a] == 0 {
                    break;
                }
                cell[a] -= 1;
            }
            ta = tb;
        }
        None
    }
}

/// The position of a sample, with both ends exact.
fn sample_position(dims: [usize; 3], b: Aabb, idx: [usize; 3]) -> Vec3 {
    let mut p = Vec3::ZERO;
    for a in 0..3 {
        let t = idx[a] as f32 / (dims[a] - 1) as f32;
        p[a] = b.min[a] * (1.0 - t) + b.max[a] * t;
    }
    p
}

fn checked_count(dims: [usize; 3]) -> Result<usize, GridError> {
    if dims.iter().any(|&n| n < 2) {
        return Err(GridError::TooFewSamples { dims });
    }
    dims[0].checked_mul(dims[1]).and_then(|n| n.checked_mul(dims[2])).ok_or(GridError::TooLarge { dims })
}

fn check_bounds(b: Aabb) -> Result<(), GridError> {
    if b.min.is_finite() && b.max.is_finite() && b.max.cmpgt(b.min).all() {
        Ok(())
    } else {
        Err(GridError::BadBounds { min: b.min, max: b.max })
    }
}

/// Index into a cell's corner array: `a + 2b + 4c` for offsets along x, y, z.
#[inline]
const fn corner(a: usize, b: usize, c: usize) -> usize {
    a + 2 * b + 4 * c
}

#[inline]
fn trilinear(c: &[f32; 8], t: Vec3) -> f32 {
    let x00 = c[0] + (c[1] - c[0]) * t.x;
    let x10 = c[2] + (c[3] - c[2]) * t.x;
    let x01 = c[4] + (c[5] - c[4]) * t.x;
    let x11 = c[6] + (c[7] - c[6]) * t.x;
    let y0 = x00 + (x10 - x00) * t.y;
    let y1 = x01 + (x11 - x01) * t.y;
    y0 + (y1 - y0) * t.z
}

/// The gradient of [`trilinear`] with respect to the cell coordinates.
#[inline]
fn trilinear_gradient(c: &[f32; 8], t: Vec3) -> Vec3 {
    let lerp = |a: f32, b: f32, s: f32| a + (b - a) * s;
    // x-edge differences, bilinear in (y, z); likewise for y and z.
    let gx = lerp(lerp(c[1] - c[0], c[3] - c[2], t.y), lerp(c[5] - c[4], c[7] - c[6], t.y), t.z);
    let gy = lerp(lerp(c[2] - c[0], c[3] - c[1], t.x), lerp(c[6] - c[4], c[7] - c[5], t.x), t.z);
    let gz = lerp(lerp(c[4] - c[0], c[5] - c[1], t.x), lerp(c[6] - c[2], c[7] - c[3], t.x), t.y);
    Vec3::new(gx, gy, gz)
}

/// The first sign change of the cubic `f` on `[a, b]`. The cubic is
/// recovered from four samples; its turning points split the interval
/// into monotone pieces, each bisected to f32 precision.
fn first_root_cubic(f: impl Fn(f32) -> f32, a: f32, b: f32) -> Option<f32> {
    let fa = f(a);
    if fa == 0.0 {
        return Some(a);
    }
    if b <= a {
        return None;
    }
    // Samples at s = 0, 1/3, 2/3, 1 of the interval; Newton's divided
    // differences give the derivative's coefficients in s.
    let h = b - a;
    let y = [fa, f(a + h / 3.0), f(a + 2.0 * h / 3.0), f(b)];
    // Power-basis coefficients of the interpolating cubic p(s).
    let c3 = 4.5 * (-y[0] + 3.0 * y[1] - 3.0 * y[2] + y[3]);
    let c2 = 4.5 * (2.0 * y[0] - 5.0 * y[1] + 4.0 * y[2] - y[3]);
    let c1 = -5.5 * y[0] + 9.0 * y[1] - 4.5 * y[2] + y[3];
    // p'(s) = 3 c3 s² + 2 c2 s + c1.
    let mut splits = vec![0.0f32];
    let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, c1);
    let scale = qa.abs().max(qb.abs()).max(qc.abs());
    if scale > 0.0 {
        if qa.abs() > 1e-6 * scale {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let r = disc.sqrt();
                let mut s = [(-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)];
                s.sort_by(f32::total_cmp);
                splits.extend(s.into_iter().filter(|s| *s > 0.0 && *s < 1.0));
            }
        } else if qb.abs() > 1e-6 * scale {
            let s = -qc / qb;
            if s > 0.0 && s < 1.0 {
                splits.push(s);
            }
        }
    }
    splits.push(1.0);
    let mut lo = a;
    let mut flo = fa;
    for s in &splits[1..] {
        let hi = a + h * s;
        let fhi = f(hi);
        if fhi == 0.0 {
            return Some(hi);
        }
        if (flo < 0.0) != (fhi < 0.0) {
            let (mut l, mut r) = (lo, hi);
            for _ in 0..64 {
                let m = 0.5 * (l + r);
                if m <= l || m >= r {
                    break;
                }
                let fm = f(m);
                if fm == 0.0 {
                    return Some(m);
                }
                if (fm < 0.0) == (flo < 0.0) {
                    l = m;
                } else {
                    r = m;
                }
            }
            return Some(l);
        }
        lo = hi;
        flo = fhi;
    }
    None
}

impl Shape {
    /// A shape from a sampled grid (see [`crate::grid`]): trilinear inside
    /// the grid's box, an L-Lipschitz continuation outside.
    pub fn grid(grid: impl Into<Arc<Grid>>) -> Shape {
        Shape::new(Node::Grid(grid.into()))
    }

    /// Samples this shape on a `dims` grid over `bounds`, serially. The
    /// grid's samples are this shape's values (not divided by its
    /// Lipschitz bound). `spheretrace-field` bakes in parallel.
    pub fn bake(&self, bounds: Aabb, dims: [usize; 3]) -> Result<Grid, GridError> {
        Grid::from_fn(dims, bounds, |p| self.distance(p))
    }
}

/// The properties of a grid node: bounds, Lipschitz constant, exactness.
pub(crate) fn properties(grid: &Grid) -> (Aabb, f32, Exactness) {
    let l = grid.field_lipschitz();
    // The continuation extends the solid past the box by |v|/ℓ where
    // boundary samples are negative.
    let min_boundary = grid.boundary_min();
    let bounds =
        if min_boundary < 0.0 { grid.bounds().pad(-min_boundary / grid.outside_slope()) } else { grid.bounds() };
    let exactness = if l <= 1.0 { Exactness::Bound } else { Exactness::Lipschitz };
    (bounds, l, exactness)
}

/// The smallest sample on the grid's boundary faces.
fn boundary_min(grid: &Grid) -> f32 {
    let [nx, ny, nz] = grid.dims;
    let mut m = f32::INFINITY;
    for k in 0..nz {
        for j in 0..ny {
            let row = &grid.samples[grid.index(0, j, k)..grid.index(0, j, k) + nx];
            let interior_row = k > 0 && k < nz - 1 && j > 0 && j < ny - 1;
            if interior_row {
                m = m.min(row[0]).min(row[nx - 1]);
            } else {
                m = row.iter().fold(m, |m, v| m.min(*v));
            }
        }
    }
    m
}

/// Catalogue entry of the grid primitive.
pub static CATALOG: &[OpInfo] = &[OpInfo {
    name: "grid",
    kind: Kind::Primitive,
    params: &[
        Param { name: "path", ty: "string", doc: "`.npy` float32 file indexed [z][y][x], samples on cell corners" },
        Param { name: "min", ty: "vec3", doc: "box corner of sample (0,0,0); optional, default from the JSON sidecar" },
        Param { name: "max", ty: "vec3", doc: "box corner of the last sample; optional, with `min`" },
    ],
    summary: "A sampled field, trilinearly interpolated inside its box and continued by an L-Lipschitz bound outside.",
    formula: "trilinear(samples, p) in the box; outside sqrt((ℓ·d)² + v²) (v >= 0) or ℓ·d + v (v < 0), d = distance to the box, v = value at the nearest box point, ℓ = min(1, L)",
    exactness: Exactness::Lipschitz,
    lipschitz: "L = the exact Lipschitz constant of the trilinear interpolant (max over cell corners of the one-sided gradient); sqrt(ℓ² + L²) if a boundary sample is negative",
    source: "trilinear interpolation; continuation derived here (see spheretrace-core src/grid.rs)",
}];

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb::new(Vec3::ZERO, Vec3::ONE)
    }

    #[test]
    fn linear_field_is_reproduced_with_its_lipschitz() {
        let g = Vec3::new(0.3, -0.5, 0.8);
        let grid = Grid::from_fn([4, 5, 6], unit_box(), |p| g.dot(p) - 0.2).unwrap();
        let p = Vec3::new(0.37, 0.61, 0.12);
        assert!((grid.distance(p) - (g.dot(p) - 0.2)).abs() < 1e-5);
        assert!((grid.gradient(p) - g).length() < 1e-4);
        assert!((grid.smooth_gradient(p) - g).length() < 1e-4);
        let e = grid.lipschitz_estimate();
        assert!((e.trilinear - g.length()).abs() < 1e-4, "{e:?}");
        assert_eq!(grid.lipschitz_trilinear(), e.trilinear);
        // Pair slopes are projections of g on 13 lattice directions, so the
        // sample estimate can fall short of |g| (here by 11%).
        assert!(e.samples <= g.length() + 1e-5 && e.samples >= g.length() / 3f32.sqrt(), "{e:?}");
    }

    #[test]
    fn rejects_bad_input() {
        let b = unit_box();
        assert!(matches!(Grid::new([1, 2, 2], b, vec![0.0; 4]), Err(GridError::TooFewSamples { .. })));
        assert!(matches!(Grid::new([2, 2, 2], b, vec![0.0; 7]), Err(GridError::LengthMismatch { .. })));
        let flat = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 0.0, 1.0));
        assert!(matches!(Grid::new([2, 2, 2], flat, vec![0.0; 8]), Err(GridError::BadBounds { .. })));
        let mut v = vec![0.0; 8];
        v[5] = f32::NAN;
        assert!(matches!(Grid::new([2, 2, 2], b, v), Err(GridError::NonFinite { index: [1, 0, 1], .. })));
        assert!(matches!(
            Grid::new_with_lipschitz([2, 2, 2], b, vec![0.0; 8], 0.0),
            Err(GridError::BadLipschitz { .. })
        ));
        assert!(matches!(Grid::new([usize::MAX, 2, 2], b, vec![]), Err(GridError::TooLarge { .. })));
    }

    #[test]
    fn cubic_root_finder() {
        let r = first_root_cubic(|t| (t - 0.3) * (t - 0.5) * (t - 0.9), 0.0, 1.0).unwrap();
        assert!((r - 0.3).abs() < 1e-6);
        let r = first_root_cubic(|t| (t - 0.3) * (t - 0.5) * (t - 0.9), 0.35, 1.0).unwrap();
        assert!((r - 0.5).abs() < 1e-6);
        assert!(first_root_cubic(|t| (t - 0.5) * (t - 0.5) + 0.01, 0.0, 1.0).is_none());
    }
}
