//! `spheretrace eval`: signed distances of a scene at points from a file.

use std::fs::File;
use std::io::{BufReader, Write as _};
use std::path::Path;

use anyhow::{bail, Context, Result};
use spheretrace_field::npy;
use spheretrace_render::output::{self, EncodeError};

use crate::hiargs::EvalJob;

/// The most points read at once (3·8 bytes each as float64).
pub const MAX_POINTS: u64 = 256 * 1024 * 1024;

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

/// Reads an (N, 3) little-endian float32 or float64 C-order array. Sizes
/// from the header are checked against the file's length before anything
/// is allocated.
pub fn read_points(path: &Path) -> Result<Vec<[f64; 3]>> {
    let file = File::open(path)?;
    let file_len = file.metadata()?.len();
    let npy = npyz::NpyFile::new(BufReader::new(file)).context("not a valid .npy file")?;
    let shape = npy.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
        bail!("expected an (N, 3) array of points, got shape ({})", dims.join(", "));
    }
    if npy.order() != npyz::Order::C {
        bail!("Fortran-order arrays are not supported; save with C order");
    }
    let n = shape[0];
    if n > MAX_POINTS {
        bail!("{n} points is more than the limit of {MAX_POINTS}");
    }
    let descr = npy.dtype().descr();
    let item = match descr.as_str() {
        "'<f4'" => 4,
        "'<f8'" => 8,
        other => bail!("dtype {other} is not supported (expected '<f4' or '<f8')"),
    };
    if n * 3 * item > file_len {
        bail!("the file is truncated: its header promises {n} points ({} bytes of data)", n * 3 * item);
    }
    let flat: Vec<f64> = if item == 4 {
        npy.into_vec::<f32>().context("reading the data")?.into_iter().map(f64::from).collect()
    } else {
        npy.into_vec::<f64>().context("reading the data")?
    };
    if flat.len() as u64 != n * 3 {
        bail!("the file is truncated: expected {} values, found {}", n * 3, flat.len());
    }
    Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}
