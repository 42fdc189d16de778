//! `spheretrace eval`: signed distances of a scene at points from a file.

use std::io::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use spheretrace_field::npy;
use spheretrace_render::output::{self, EncodeError};

use crate::hiargs::EvalJob;

/// The most points read at once.
pub const MAX_POINTS: usize = 256 * 1024 * 1024;

pub fn run(job: &EvalJob) -> Result<()> {
    let points =
        read_points(&job.points).with_context(|| format!("cannot read points from {}", job.points.display()))?;
    let distances = spheretrace_scene::eval_points(&job.scene.shape, &points);
    output::write_atomic(&job.output, |w| {
        npy::write_npy_to(w, &[distances.len()], &distances).map_err(EncodeError::from)?;
        w.flush().map_err(EncodeError::from)
    })?;
    Ok(())
}

/// Reads an (N, 3) little-endian float32 or float64 C-order array with the
/// field crate's strict loader (sizes checked against the file before
/// anything is allocated). Points are evaluated in f32, so float64 input
/// loses nothing by the loader's conversion.
pub fn read_points(path: &Path) -> Result<Vec<[f64; 3]>> {
    let limits = npy::Limits { max_samples: 3 * MAX_POINTS };
    let (shape, data) = npy::read_npy_any(path, &limits)?;
    if shape.len() != 2 || shape[1] != 3 {
        let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
        return Err(
            crate::UserError(format!("expected an (N, 3) array of points, got shape ({})", dims.join(", "))).into()
        );
    }
    Ok(data.chunks_exact(3).map(|c| [c[0] as f64, c[1] as f64, c[2] as f64]).collect())
}
