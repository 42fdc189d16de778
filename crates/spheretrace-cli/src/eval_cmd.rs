//! `spheretrace eval`: signed distances of a scene at points from a file.

use std::io::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use spheretrace_field::npy;
use spheretrace_render::output::{self, EncodeError};
use spheretrace_render::NormalMethod;

use crate::hiargs::EvalJob;

/// The most points read at once.
pub const MAX_POINTS: usize = 256 * 1024 * 1024;

/// Writes `D` per point, or `(D, ∇D)` rows with `--gradient`; both divided
/// by the shape's Lipschitz bound with `--normalized`.
pub fn run(job: &EvalJob) -> Result<()> {
    let shape = &job.scene.shape;
    let scale = if job.normalized { 1.0 / shape.lipschitz() } else { 1.0 };
    let (dims, values): (Vec<usize>, Vec<f32>) = if job.gradient {
        let delta = match job.scene.settings.normal {
            NormalMethod::Central { delta } | NormalMethod::Tetrahedron { delta } => delta,
        };
        let rows = spheretrace_scene::eval_points_with_gradient(shape, &job.points, delta);
        (vec![rows.len(), 4], rows.iter().flatten().map(|v| v * scale).collect())
    } else {
        let d = spheretrace_scene::eval_points(shape, &job.points);
        (vec![d.len()], d.into_iter().map(|v| v * scale).collect())
    };
    output::write_atomic(&job.output, |w| {
        npy::write_npy_to(w, &dims, &values).map_err(EncodeError::from)?;
        w.flush().map_err(EncodeError::from)
    })?;
    Ok(())
}

/// Reads an (N, 3) little-endian float32 or float64 C-order array with the
/// field crate's strict loader (sizes checked against the file before
/// anything is allocated). Points are evaluated in f32, so float64 input
/// loses nothing by the loader's conversion. A row with a NaN or infinite
/// coordinate (in f32) is an error naming the row (counted from 0, as
/// numpy indexes it).
pub fn read_points(path: &Path) -> Result<Vec<[f64; 3]>> {
    let limits = npy::Limits { max_samples: 3 * MAX_POINTS };
    let (shape, data) = npy::read_npy_any(path, &limits)?;
    if shape.len() != 2 || shape[1] != 3 {
        let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
        return Err(
            crate::UserError(format!("expected an (N, 3) array of points, got shape ({})", dims.join(", "))).into()
        );
    }
    let points: Vec<[f64; 3]> = data.chunks_exact(3).map(|c| [c[0] as f64, c[1] as f64, c[2] as f64]).collect();
    if let Some((row, p)) = points.iter().enumerate().find(|(_, p)| !p.iter().all(|&c| (c as f32).is_finite())) {
        bail!(
            "row {row} is ({}, {}, {}): every coordinate must be a finite float32 number",
            p[0] as f32,
            p[1] as f32,
            p[2] as f32
        );
    }
    Ok(points)
}
