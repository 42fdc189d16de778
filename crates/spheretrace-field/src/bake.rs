//! Baking a field into a grid, in parallel.
//!
//! Rows of x samples are filled in parallel with rayon; each sample depends
//! only on its own position, so the grid is bit-for-bit the same whatever
//! the thread count.

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::Vec3;
use rayon::prelude::*;
use spheretrace_core::{Aabb, Grid, Shape};

use crate::error::{FieldError, Result};
use crate::grid_file::grid_from_samples;
use crate::npy::Limits;

/// Default padding of baked bounds, per side, as a fraction of the largest
/// extent of the shape's box: enough that the boundary samples are
/// positive (see the outside continuation in `spheretrace_core::grid`) and
/// that blends near the surface are captured.
pub const DEFAULT_PADDING: f32 = 0.1;

/// What to bake: the box (or `None` for the shape's box padded by
/// [`DEFAULT_PADDING`]) and the resolution.
#[derive(Clone, Copy, Debug)]
pub struct BakeOptions {
    pub bounds: Option<Aabb>,
    /// Samples along the longest axis of the box; the other axes get the
    /// same spacing (cubic cells, see [`grid_layout`]).
    pub resolution: usize,
    pub limits: Limits,
}

impl BakeOptions {
    pub fn new(resolution: usize) -> BakeOptions {
        BakeOptions { bounds: None, resolution, limits: Limits::default() }
    }
}

/// Progress of a bake: called from worker threads with `(done, total)`
/// rows, about 200 times; calls may arrive slightly out of order, and one
/// of them has `done == total`.
pub trait Progress: Fn(usize, usize) + Sync {}
impl<F: Fn(usize, usize) + Sync> Progress for F {}

/// A progress callback that does nothing.
pub fn no_progress(_done: usize, _total: usize) {}

/// `bounds` padded on every side by `padding` times its largest extent
/// (at least a small absolute amount, so a flat box gets a thickness).
pub fn padded(bounds: Aabb, padding: f32) -> Aabb {
    let ext = bounds.size().max_element();
    bounds.pad((padding * ext).max(1e-3 * ext.max(1.0)))
}

/// The default bake box of `shape`: its bounding box padded by
/// [`DEFAULT_PADDING`]. An unbounded or empty shape has none.
pub fn default_bounds(shape: &Shape) -> Result<Aabb> {
    let b = shape.bounds();
    if b.is_empty() {
        return Err(FieldError::EmptyShape);
    }
    if !b.is_finite() {
        return Err(FieldError::Unbounded { min: b.min, max: b.max });
    }
    Ok(padded(b, DEFAULT_PADDING))
}

/// The grid for `bounds` at `resolution` samples along the longest axis:
/// the other axes get `ceil(extent / h) + 1` samples for the same spacing
/// `h = longest / (resolution − 1)`, and their extent is widened
/// symmetrically to a whole number of cells, so cells are cubes. Returns
/// the (widened) bounds and `[nx, ny, nz]`.
pub fn grid_layout(bounds: Aabb, resolution: usize) -> Result<(Aabb, [usize; 3])> {
    if resolution < 2 {
        return Err(FieldError::BadResolution { resolution });
    }
    if !bounds.is_finite() {
        return Err(FieldError::Unbounded { min: bounds.min, max: bounds.max });
    }
    let size = bounds.size();
    if !size.is_finite() {
        return Err(FieldError::BoundsTooLarge { min: bounds.min, max: bounds.max });
    }
    let longest = size.max_element();
    if longest.is_nan() || longest <= 0.0 {
        return Err(FieldError::BadGrid(spheretrace_core::GridError::BadBounds { min: bounds.min, max: bounds.max }));
    }
    let h = longest / (resolution - 1) as f32;
    let mut dims = [resolution; 3];
    let mut min = bounds.min;
    let mut max = bounds.max;
    for a in 0..3 {
        if size[a] < longest {
            // A hair of tolerance so an extent that is a whole number of
            // cells does not gain one from rounding.
            let cells = ((size[a] / h) * (1.0 - 1e-6)).ceil().max(1.0) as usize;
            dims[a] = cells + 1;
            let widen = 0.5 * (cells as f32 * h - size[a]);
            min[a] -= widen;
            max[a] += widen;
        }
    }
    Ok((Aabb::new(min, max), dims))
}

/// Bakes `shape` (its values, not divided by its Lipschitz bound) with
/// `options`, in parallel, reporting progress.
pub fn bake(shape: &Shape, options: &BakeOptions, progress: &impl Progress) -> Result<Grid> {
    let bounds = match options.bounds {
        Some(b) => b,
        None => default_bounds(shape)?,
    };
    let (bounds, dims) = grid_layout(bounds, options.resolution)?;
    bake_fn(|p| shape.distance(p), bounds, dims, &options.limits, progress)
}

/// Samples `f` on a `dims = [nx, ny, nz]` grid over `bounds` exactly (no
/// widening), in parallel. The Lipschitz constant is computed in parallel
/// too.
pub fn bake_fn(
    f: impl Fn(Vec3) -> f32 + Sync,
    bounds: Aabb,
    dims: [usize; 3],
    limits: &Limits,
    progress: &impl Progress,
) -> Result<Grid> {
    let [nx, ny, nz] = dims;
    if dims.iter().any(|&n| n < 2) {
        return Err(FieldError::BadGrid(spheretrace_core::GridError::TooFewSamples { dims }));
    }
    let count = (nx as u128) * (ny as u128) * (nz as u128);
    if count > limits.max_samples as u128 {
        return Err(FieldError::GridTooLarge { dims, max: limits.max_samples });
    }
    let count = count as usize;
    let mut samples = crate::error::alloc_samples(count, || format!("a {dims:?} grid"))?;
    samples.resize(count, 0.0);
    let rows = ny * nz;
    let every = rows.div_ceil(200).max(1);
    let done = AtomicUsize::new(0);
    progress(0, rows);
    samples.par_chunks_mut(nx).enumerate().for_each(|(row, out)| {
        let (j, k) = (row % ny, row / ny);
        for (i, o) in out.iter_mut().enumerate() {
            *o = f(Grid::position(dims, bounds, [i, j, k]));
        }
        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
        if d.is_multiple_of(every) || d == rows {
            progress(d, rows);
        }
    });
    Ok(grid_from_samples(dims, bounds, samples)?)
}
