//! The crate's error type. Every variant that concerns a file names it.

use std::path::PathBuf;

use spheretrace_core::GridError;

use crate::mesh::MeshReport;

/// Why reading, writing, baking or importing a field failed.
#[derive(Debug, thiserror::Error)]
pub enum FieldError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    // --- .npy ---------------------------------------------------------------
    #[error("{}: not a .npy file (no \\x93NUMPY magic)", path.display())]
    NotNpy { path: PathBuf },
    #[error("{}: unsupported .npy format version {major}.{minor} (1.0, 2.0 and 3.0 are read)", path.display())]
    NpyVersion { path: PathBuf, major: u8, minor: u8 },
    #[error("{}: truncated: {what}", path.display())]
    Truncated { path: PathBuf, what: String },
    #[error("{}: malformed .npy header: {reason}", path.display())]
    BadHeader { path: PathBuf, reason: String },
    #[error("{}: dtype {descr:?} is not supported; the arrays read are little-endian float32 ('<f4'), or '<f8' converted", path.display())]
    WrongDtype { path: PathBuf, descr: String },
    #[error("{}: big-endian data ({descr:?}); save the array as little-endian ('<f4'), e.g. `a.astype('<f4')`", path.display())]
    BigEndian { path: PathBuf, descr: String },
    #[error("{}: Fortran-order array; the arrays read are in C order (save `np.ascontiguousarray(a)`)", path.display())]
    FortranOrder { path: PathBuf },
    #[error("{}: array has rank {rank} (shape {shape:?}); a grid is 3-dimensional, indexed [z][y][x]", path.display())]
    WrongRank { path: PathBuf, rank: usize, shape: Vec<usize> },
    #[error("{}: shape {shape:?} has {samples} values, more than the limit of {max} (raise the limit with --max-grid-samples)", path.display())]
    TooLarge { path: PathBuf, shape: Vec<usize>, samples: u128, max: usize },
    #[error("{}: header shape {shape:?} needs {expected} bytes of data but the file holds {actual}", path.display())]
    ShapeMismatch { path: PathBuf, shape: Vec<usize>, expected: u64, actual: u64 },

    // --- sidecar --------------------------------------------------------------
    #[error("{}: no sidecar with the grid's bounds; give the bounds explicitly or write {}", grid.display(), sidecar.display())]
    MissingSidecar { grid: PathBuf, sidecar: PathBuf },
    #[error("{}: bad sidecar: {reason}", path.display())]
    BadSidecar { path: PathBuf, reason: String },

    // --- grids, baking ----------------------------------------------------------
    #[error("{}: {source}", path.display())]
    Grid {
        path: PathBuf,
        #[source]
        source: GridError,
    },
    // Transparent: the GridError says what is wrong, and an error chain
    // would otherwise print it twice (as the message and as the source).
    #[error(transparent)]
    BadGrid(#[from] GridError),
    #[error("cannot bake an unbounded shape without explicit bounds (its bounding box is {min} .. {max}); give the box to sample with --bounds XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX")]
    Unbounded { min: glam::Vec3, max: glam::Vec3 },
    #[error("bounds {min} .. {max} are too large: their extent overflows f32")]
    BoundsTooLarge { min: glam::Vec3, max: glam::Vec3 },
    #[error("cannot bake an empty shape without explicit bounds: it has no solid to sample")]
    EmptyShape,
    #[error("resolution {resolution} is too small: a grid needs at least 2 samples per axis")]
    BadResolution { resolution: usize },
    #[error("a {dims:?} grid has more samples than the limit of {max} (raise the limit with --max-grid-samples)")]
    GridTooLarge { dims: [usize; 3], max: usize },
    #[error("not enough memory for {what}: it needs {bytes} bytes ({:.1} GiB)", *bytes as f64 / (1u64 << 30) as f64)]
    OutOfMemory { what: String, bytes: u128 },

    // --- meshes -------------------------------------------------------------------
    #[error("{}: unsupported mesh format (read: .obj, .stl, .ply)", path.display())]
    MeshFormat { path: PathBuf },
    #[error("{}: {reason}", path.display())]
    MeshParse { path: PathBuf, reason: String },
    #[error("{}: no usable triangles ({report})", path.display())]
    NoTriangles { path: PathBuf, report: MeshReport },

    // --- paths ----------------------------------------------------------------------
    #[error("{}: outside the scene's folder {} (allow it with --allow-outside-paths)", path.display(), root.display())]
    OutsideRoot { path: PathBuf, root: PathBuf },
}

pub type Result<T, E = FieldError> = std::result::Result<T, E>;

pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> FieldError + '_ {
    move |source| FieldError::Io { path: path.to_path_buf(), source }
}

/// A vector with room for `count` samples, or [`FieldError::OutOfMemory`]
/// with the bytes needed: a size limit raised by flag must not abort the
/// process with an allocation failure.
pub(crate) fn alloc_samples(count: usize, what: impl FnOnce() -> String) -> Result<Vec<f32>> {
    let mut v: Vec<f32> = Vec::new();
    let bytes = count as u128 * std::mem::size_of::<f32>() as u128;
    match v.try_reserve_exact(count) {
        Ok(()) => Ok(v),
        Err(_) => Err(FieldError::OutOfMemory { what: what(), bytes }),
    }
}
