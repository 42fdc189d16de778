//! Files a scene reads: sampled grids (`grid("field.npy")`) and triangle
//! meshes (`mesh("model.obj")`), through `spheretrace-field`.
//!
//! # The file sandbox
//! These two functions are the only way a script reaches the file system.
//! A name is resolved against the scene's folder ([`LoadOptions::base_dir`],
//! the script's own folder for [`crate::load_file`]) with
//! [`spheretrace_field::resolve_asset`], and unless
//! [`LoadOptions::allow_outside_paths`] is set:
//! - absolute names and names whose `..` climb above the folder are
//!   rejected before the file system is touched, so a script cannot even
//!   probe which files exist elsewhere;
//! - the resolved path (symbolic links followed) must lie inside the
//!   folder, and so must a grid's sidecar (`NAME.npy.json`);
//! - only regular files are read, each with a bounded read
//!   ([`spheretrace_files::input`]): a FIFO or a device named like an
//!   asset is refused, saying what it is; an OBJ's `mtllib` is never
//!   opened.
//!
//! A scene loaded from a string with no `base_dir` reads no files.
//!
//! # Meshes are baked at load
//! `mesh()` bakes the mesh's signed distance to a grid once, at
//! [`DEFAULT_MESH_RESOLUTION`] samples along the longest axis unless the
//! script names a resolution, and the scene renders the grid: the
//! measurements in `spheretrace_field::mesh` show a grid evaluation is
//! 20–70× cheaper than a direct mesh evaluation, and 64³ already brings the
//! depth error of a smooth mesh below a pixel at preview sizes. Baking runs
//! in parallel; the time spent loading and baking files does not count
//! against the sandbox's `time_limit`, which is for the script's own work
//! (file sizes are bounded by [`LoadOptions::grid_limits`] instead).
//!
//! # Sharing
//! Within one load, grids and meshes are cached by canonical path (and
//! bounds, or resolution): calling `grid("a.npy")` twice returns two shapes
//! sharing one `Arc<Grid>`.
//!
//! # Warnings
//! What cleaning a mesh dropped (degenerate, NaN or badly indexed
//! triangles) and open edges are warnings, not errors: each is printed
//! through [`LoadOptions::print`] as `scene.rhai:LINE: warning: ...` and
//! collected in [`crate::Loaded::warnings`].

use std::cell::Cell;
use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};
use std::rc::Rc;
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;
use spheretrace_core::{Aabb, Grid};
use spheretrace_field::{FieldError, DEFAULT_PADDING};

use crate::error::{ErrorKind, HostError};
use crate::{LoadOptions, PrintFn};

/// Samples along the longest axis of a mesh's box when `mesh()` is given
/// no resolution (see the module docs).
pub const DEFAULT_MESH_RESOLUTION: usize = 64;

/// The largest resolution `mesh()` accepts (the grid size limit usually
/// binds first: 1024³ is 4 GiB of float32).
pub const MAX_MESH_RESOLUTION: i64 = 4096;

/// What one load may read, and what it has read.
pub(crate) struct Assets {
    base_dir: Option<PathBuf>,
    allow_outside: bool,
    limits: spheretrace_field::Limits,
    /// Key: canonical path and, for explicit bounds, their bits.
    grids: HashMap<(PathBuf, Option<[u32; 6]>), Arc<Grid>>,
    /// Key: canonical path and resolution.
    meshes: HashMap<(PathBuf, usize), Arc<Grid>>,
    /// Time spent reading and baking files, excluded from the time limit.
    pub paused: Rc<Cell<Duration>>,
    file: String,
    print: Option<PrintFn>,
    pub warnings: Vec<String>,
}

impl Assets {
    pub fn new(opts: &LoadOptions, file: &str, print: PrintFn, paused: Rc<Cell<Duration>>) -> Assets {
        Assets {
            base_dir: opts.base_dir.clone(),
            allow_outside: opts.allow_outside_paths,
            limits: opts.grid_limits,
            grids: HashMap::new(),
            meshes: HashMap::new(),
            paused,
            file: file.to_string(),
            print: Some(print),
            warnings: Vec::new(),
        }
    }

    /// No files at all (the state between loads).
    pub fn none() -> Assets {
        Assets {
            base_dir: None,
            allow_outside: false,
            limits: spheretrace_field::Limits::default(),
            grids: HashMap::new(),
            meshes: HashMap::new(),
            paused: Rc::default(),
            file: String::new(),
            print: None,
            warnings: Vec::new(),
        }
    }

    /// Resolves `name` as written in the script (see the module docs).
    fn resolve(&self, func: &str, name: &str) -> Result<PathBuf, HostError> {
        let Some(dir) = &self.base_dir else {
            return Err(HostError::new(
                ErrorKind::Asset,
                format!("{func}(\"{name}\"): this scene has no folder to read files from"),
            )
            .with_note("help: load the scene from a file, or set LoadOptions::base_dir"));
        };
        let path = Path::new(name);
        if !self.allow_outside && escapes(path) {
            let what = if path.has_root() { "an absolute path" } else { "a path that leaves the scene's folder" };
            return Err(HostError::new(
                ErrorKind::Asset,
                format!("{func}(\"{name}\"): {what}; scenes read files inside their own folder ({})", dir.display()),
            )
            .with_note(OUTSIDE_HELP));
        }
        spheretrace_field::resolve_asset(dir, path, self.allow_outside).map_err(|e| field_error(func, name, e))
    }

    /// Runs `f`, adding its duration to the time excluded from the limit.
    fn timed<T>(&self, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        self.paused.set(self.paused.get() + start.elapsed());
        out
    }

    /// `grid(name)` or `grid(name, min, max)`.
    pub fn grid(&mut self, name: &str, bounds: Option<(Vec3, Vec3)>) -> Result<Arc<Grid>, HostError> {
        let path = self.resolve("grid", name)?;
        let key_bounds = bounds.map(|(a, b)| [a.x, a.y, a.z, b.x, b.y, b.z].map(f32::to_bits));
        let key = (path, key_bounds);
        if let Some(g) = self.grids.get(&key) {
            return Ok(g.clone());
        }
        if let Some((min, max)) = bounds {
            if !(min.is_finite() && max.is_finite() && max.cmpgt(min).all()) {
                return Err(HostError::value(format!(
                    "grid(\"{name}\", min, max): the bounds must be finite with max > min on every axis, got [{}, {}, {}] .. [{}, {}, {}]",
                    min.x, min.y, min.z, max.x, max.y, max.z
                )));
            }
        }
        let aabb = bounds.map(|(min, max)| Aabb::new(min, max));
        // The sidecar stays inside the folder as the grid does.
        let root = if self.allow_outside { None } else { self.base_dir.as_deref() };
        let grid = self
            .timed(|| spheretrace_field::load_grid_inside(&key.0, aabb, &self.limits, root))
            .map_err(|e| field_error("grid", name, e))?;
        let grid = Arc::new(grid);
        self.grids.insert(key, grid.clone());
        Ok(grid)
    }

    /// `mesh(name)` or `mesh(name, resolution)`: loads, cleans and bakes.
    /// Returns the grid and a warning about the cleaning, if any.
    pub fn mesh(&mut self, name: &str, resolution: usize) -> Result<(Arc<Grid>, Option<String>), HostError> {
        let path = self.resolve("mesh", name)?;
        let key = (path, resolution);
        if let Some(g) = self.meshes.get(&key) {
            return Ok((g.clone(), None));
        }
        let limits = self.limits;
        let (grid, report) = self
            .timed(|| -> Result<_, FieldError> {
                let (mesh, report) = spheretrace_field::load_mesh(&key.0)?;
                let sdf = spheretrace_field::MeshSdf::new(&mesh);
                drop(mesh);
                let grid = spheretrace_field::mesh_to_grid(
                    &sdf,
                    resolution,
                    DEFAULT_PADDING,
                    &limits,
                    &spheretrace_field::no_progress,
                )?;
                Ok((grid, report))
            })
            .map_err(|e| field_error("mesh", name, e))?;
        let warning = (!report.is_clean() || report.open_edges > 0).then(|| {
            let what = if report.is_clean() { "is not watertight" } else { "was cleaned" };
            format!("mesh(\"{name}\") {what}: {report}")
        });
        let grid = Arc::new(grid);
        self.meshes.insert(key, grid.clone());
        Ok((grid, warning))
    }

    /// Records a warning raised at script line `line` and prints it.
    pub fn warn(&mut self, line: Option<usize>, message: &str) {
        let text = match line {
            Some(l) => format!("{}:{l}: warning: {message}", self.file),
            None => format!("{}: warning: {message}", self.file),
        };
        if let Some(p) = &self.print {
            p(&text);
        }
        self.warnings.push(text);
    }
}

const OUTSIDE_HELP: &str =
    "help: copy the file next to the scene, or allow outside paths (LoadOptions::allow_outside_paths)";

/// Whether `name` is absolute or climbs above its starting folder, judged
/// from its text alone.
fn escapes(name: &Path) -> bool {
    let mut depth = 0usize;
    for c in name.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => match depth.checked_sub(1) {
                Some(d) => depth = d,
                None => return true,
            },
            Component::RootDir | Component::Prefix(_) => return true,
        }
    }
    false
}

fn field_error(func: &str, name: &str, e: FieldError) -> HostError {
    let outside = matches!(e, FieldError::OutsideRoot { .. });
    let missing = matches!(&e, FieldError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound);
    let mut h = HostError::new(ErrorKind::Asset, format!("{func}(\"{name}\"): {e}"));
    if outside {
        h = h.with_note(OUTSIDE_HELP);
    } else if missing {
        h = h.with_note("help: file names are relative to the scene file's folder");
    }
    h
}

#[cfg(test)]
mod tests {
    use super::escapes;
    use std::path::Path;

    #[test]
    fn escaping_names() {
        for ok in ["a.npy", "sub/a.npy", "./a.npy", "sub/../a.npy", "a/b/../../c"] {
            assert!(!escapes(Path::new(ok)), "{ok}");
        }
        for bad in ["../a.npy", "/etc/passwd", "sub/../../a", "./../a", "a/../.."] {
            assert!(escapes(Path::new(bad)), "{bad}");
        }
    }
}
