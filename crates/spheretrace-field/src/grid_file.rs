//! Grid files: the `.npy` samples plus a JSON sidecar.
//!
//! The sidecar of `field.npy` is `field.npy.json` (the grid's full file
//! name plus `.json`, so it cannot collide with another grid's sidecar and
//! works for any extension). It holds:
//!
//! ```json
//! {
//!   "format": "spheretrace-grid",
//!   "version": 1,
//!   "layout": "float32 [z][y][x], samples on cell corners",
//!   "bounds": { "min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2] },
//!   "resolution": [64, 64, 64],
//!   "source": "scenes/sphere.rhai",
//!   "lipschitz": { "trilinear": 1.02, "samples": 1.0 }
//! }
//! ```
//!
//! Only `bounds` is required when a sidecar is written by hand (for a field
//! from elsewhere); `resolution`, when present, must match the `.npy`
//! shape. Unknown keys are errors, so a typo is not silently ignored. The
//! Lipschitz figures are informational: loading recomputes them from the
//! samples, so an edited or stale sidecar cannot make the marcher unsafe.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use spheretrace_core::{Aabb, Grid, LipschitzEstimate};
use spheretrace_files::output;

use crate::error::{io, FieldError, Result};
use crate::npy::{self, Limits};

/// The value of the sidecar's `format` key.
pub const FORMAT: &str = "spheretrace-grid";

/// The largest sidecar read, in bytes (one is a few hundred).
pub const MAX_SIDECAR_BYTES: u64 = 64 * 1024;

/// The JSON sidecar of a grid file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    #[serde(default = "default_format")]
    pub format: String,
    #[serde(default = "default_version")]
    pub version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<String>,
    pub bounds: Bounds,
    /// `[nx, ny, nz]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolution: Option<[usize; 3]>,
    /// The scene (or mesh) the grid was baked from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lipschitz: Option<Lipschitz>,
}

/// The box of the samples: sample (0,0,0) at `min`, the last at `max`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

/// The Lipschitz figures (see `spheretrace_core::grid`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lipschitz {
    /// The exact constant of the trilinear interpolant (what the marcher uses).
    pub trilinear: f32,
    /// The largest slope between neighbouring samples.
    pub samples: f32,
}

fn default_format() -> String {
    FORMAT.to_string()
}

fn default_version() -> u32 {
    1
}

impl Sidecar {
    /// The sidecar describing `grid`.
    pub fn of(grid: &Grid, estimate: LipschitzEstimate, source: Option<&str>) -> Sidecar {
        let b = grid.bounds();
        Sidecar {
            format: FORMAT.into(),
            version: 1,
            layout: Some("float32 [z][y][x], samples on cell corners".into()),
            bounds: Bounds { min: b.min.to_array(), max: b.max.to_array() },
            resolution: Some(grid.dims()),
            source: source.map(str::to_string),
            lipschitz: Some(Lipschitz { trilinear: estimate.trilinear, samples: estimate.samples }),
        }
    }

    pub fn aabb(&self) -> Aabb {
        Aabb::new(self.bounds.min.into(), self.bounds.max.into())
    }

    /// Reads and checks a sidecar file: a regular file of at most
    /// [`MAX_SIDECAR_BYTES`].
    pub fn read(path: &Path) -> Result<Sidecar> {
        let text = spheretrace_files::input::read_to_string(path, MAX_SIDECAR_BYTES).map_err(io(path))?;
        let bad = |reason: String| FieldError::BadSidecar { path: path.to_path_buf(), reason };
        let s: Sidecar = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if s.format != FORMAT {
            return Err(bad(format!("format is {:?}, expected {FORMAT:?}", s.format)));
        }
        if s.version != 1 {
            return Err(bad(format!("version {} is not supported (1 is)", s.version)));
        }
        Ok(s)
    }

    /// Writes the sidecar atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        output::write_atomic(path, |w| w.write_all(self.to_text().as_bytes())).map_err(io(path))
    }

    /// The file's text: pretty JSON and a final newline.
    fn to_text(&self) -> String {
        serde_json::to_string_pretty(self).expect("sidecar serialises") + "\n"
    }
}

/// The sidecar path of a grid file: `field.npy` → `field.npy.json`.
pub fn sidecar_path(grid_path: &Path) -> PathBuf {
    let mut s = grid_path.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Both Lipschitz figures of `grid`, computed in parallel over z slabs
/// (the same result as `grid.lipschitz_estimate()`, whatever the thread
/// count: a maximum does not depend on the order).
pub fn lipschitz_parallel(grid: &Grid) -> LipschitzEstimate {
    let cells = grid.dims()[2] - 1;
    (0..cells)
        .into_par_iter()
        .map(|k| grid.lipschitz_estimate_slab(k..k + 1))
        .reduce(|| LipschitzEstimate::ZERO, LipschitzEstimate::max)
}

/// The exact Lipschitz constant of the grid's interpolant
/// (`Grid::lipschitz_trilinear`), in parallel over z slabs.
pub fn lipschitz_trilinear_parallel(grid: &Grid) -> f32 {
    (0..grid.dims()[2]).into_par_iter().map(|k| grid.lipschitz_trilinear_slab(k..k + 1)).reduce(|| 0.0, f32::max)
}

/// Builds a grid from samples, with its Lipschitz constant computed in
/// parallel (the same value as `Grid::new`).
pub fn grid_from_samples(
    dims: [usize; 3],
    bounds: Aabb,
    samples: Vec<f32>,
) -> Result<Grid, spheretrace_core::GridError> {
    let grid = Grid::new_with_lipschitz(dims, bounds, samples, 1.0)?;
    let l = lipschitz_trilinear_parallel(&grid).max(spheretrace_core::grid::MIN_LIPSCHITZ);
    grid.with_lipschitz(l)
}

/// Writes `grid` to `path` (`.npy`) and its sidecar (`path` + `.json`),
/// both or neither ([`spheretrace_files::output`]). `source` names what it
/// was baked from.
pub fn save_grid(path: &Path, grid: &Grid, source: Option<&str>) -> Result<()> {
    let estimate = LipschitzEstimate { trilinear: grid.lipschitz(), samples: lipschitz_parallel(grid).samples };
    let text = Sidecar::of(grid, estimate, source).to_text();
    let samples = output::stage(path, |w| npy::write_npy_to(w, &npy::grid_shape(grid.dims()), grid.samples()))
        .map_err(io(path))?;
    let sc = sidecar_path(path);
    let sidecar = output::stage(&sc, |w| w.write_all(text.as_bytes())).map_err(io(&sc))?;
    output::commit(vec![samples, sidecar]).map_err(|(path, source)| FieldError::Io { path, source })
}

/// Loads a grid with the default [`Limits`]; see [`load_grid_with`].
pub fn load_grid(path: &Path, explicit_bounds: Option<Aabb>) -> Result<Grid> {
    load_grid_with(path, explicit_bounds, &Limits::default())
}

/// Loads a `.npy` grid. The bounds are `explicit_bounds` when given (a
/// sidecar is then not needed, and not read), else the sidecar's. The
/// Lipschitz constant is recomputed from the samples.
pub fn load_grid_with(path: &Path, explicit_bounds: Option<Aabb>, limits: &Limits) -> Result<Grid> {
    load_grid_inside(path, explicit_bounds, limits, None)
}

/// [`load_grid_with`] for a grid that a scene in folder `root` names: the
/// sidecar, when read, is resolved with [`crate::resolve_asset`] like the
/// grid itself, so a sidecar that is a symbolic link out of `root` is
/// refused. With `root` `None`, the sidecar is read wherever it lies.
pub fn load_grid_inside(
    path: &Path,
    explicit_bounds: Option<Aabb>,
    limits: &Limits,
    root: Option<&Path>,
) -> Result<Grid> {
    let (bounds, expect_dims) = match explicit_bounds {
        Some(b) => (b, None),
        None => {
            let sc = sidecar_path(path);
            if std::fs::symlink_metadata(&sc).is_err() {
                return Err(FieldError::MissingSidecar { grid: path.to_path_buf(), sidecar: sc });
            }
            if let Some(root) = root {
                crate::resolve_asset(root, &sc, false)?;
            }
            let s = Sidecar::read(&sc)?;
            (s.aabb(), s.resolution.map(|r| (sc, r)))
        }
    };
    let (dims, samples) = npy::read_npy(path, limits)?;
    if let Some((sc, r)) = expect_dims {
        if r != dims {
            return Err(FieldError::BadSidecar {
                path: sc,
                reason: format!("resolution {r:?} disagrees with the .npy shape (nx, ny, nz) = {dims:?}"),
            });
        }
    }
    grid_from_samples(dims, bounds, samples).map_err(|source| FieldError::Grid { path: path.to_path_buf(), source })
}
