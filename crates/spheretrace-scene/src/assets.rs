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
//! # Sharing and the budget
//! Within one load, grids and meshes are cached by canonical path (and
//! bounds, or resolution): calling `grid("a.npy")` twice returns two shapes
//! sharing one `Arc<Grid>`, and the same file at other bounds takes its
//! samples from the grid already loaded instead of reading the file again.
//!
//! Everything one scene loads shares one budget: the grids it makes hold at
//! most [`LoadOptions::grid_limits`] samples in all (the per-grid limit is
//! also the total), and reading and baking files takes at most
//! [`crate::Limits::asset_time_limit`] in all; a bake that runs past it is
//! stopped. Errors give the numbers.
//!
//! # The mesh cache
//! With [`LoadOptions::mesh_cache`] set (the CLI sets it, see
//! [`crate::default_mesh_cache_dir`]), a baked mesh is kept on disk, keyed
//! by the file's content and the bake's settings, and later loads read it
//! back instead of baking; see the `mesh_cache` module.
//!
//! # Files read
//! Every file a load reads (grids with their sidecars, meshes) is listed
//! in [`crate::Loaded::files`], so that `render --watch` can re-render
//! when one changes.
//!
//! # Warnings
//! What cleaning a mesh dropped (degenerate, NaN or badly indexed
//! triangles), open edges and a winding turned round are warnings, not errors: each is printed
//! through [`LoadOptions::print`] as `scene.rhai:LINE: warning: ...` and
//! collected in [`crate::Loaded::warnings`].

use std::cell::Cell;
use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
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
    /// Samples of every grid this load made (loaded or baked), against
    /// the budget `limits.max_samples`.
    samples: usize,
    /// Time spent reading and baking files, excluded from the time limit
    /// and bounded by `time_limit` instead.
    pub paused: Rc<Cell<Duration>>,
    time_limit: Duration,
    /// Where baked meshes are cached on disk, if anywhere.
    cache: Option<PathBuf>,
    file: String,
    print: Option<PrintFn>,
    pub warnings: Vec<String>,
    /// The files read, in first-read order, each once.
    pub files: Vec<PathBuf>,
}

impl Assets {
    pub fn new(opts: &LoadOptions, file: &str, print: PrintFn, paused: Rc<Cell<Duration>>) -> Assets {
        Assets {
            base_dir: opts.base_dir.clone(),
            allow_outside: opts.allow_outside_paths,
            limits: opts.grid_limits,
            grids: HashMap::new(),
            meshes: HashMap::new(),
            samples: 0,
            paused,
            time_limit: opts.limits.asset_time_limit,
            cache: opts.mesh_cache.clone(),
            file: file.to_string(),
            print: Some(print),
            warnings: Vec::new(),
            files: Vec::new(),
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
            samples: 0,
            paused: Rc::default(),
            time_limit: Duration::ZERO,
            cache: None,
            file: String::new(),
            print: None,
            warnings: Vec::new(),
            files: Vec::new(),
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

    /// Records that the load reads `path`.
    fn read(&mut self, path: &Path) {
        if !self.files.iter().any(|f| f == path) {
            self.files.push(path.to_path_buf());
        }
    }

    /// Runs `f`, adding its duration to the time excluded from the limit.
    fn timed<T>(&self, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        self.paused.set(self.paused.get() + start.elapsed());
        out
    }

    /// The time left of the budget for loading files, or an error naming
    /// the call when it is spent.
    fn time_left(&self, call: &str) -> Result<Option<Duration>, HostError> {
        if self.time_limit.is_zero() {
            return Ok(None);
        }
        match self.time_limit.checked_sub(self.paused.get()) {
            Some(left) if !left.is_zero() => Ok(Some(left)),
            _ => Err(self.out_of_time(call)),
        }
    }

    fn out_of_time(&self, call: &str) -> HostError {
        HostError::new(
            ErrorKind::Limit,
            format!(
                "{call}: reading and baking the scene's files took {:.1} s, more than the limit of {:.1} s for everything one scene loads",
                self.paused.get().as_secs_f64(),
                self.time_limit.as_secs_f64()
            ),
        )
        .with_note("help: load fewer files or lower mesh resolutions")
    }

    /// The samples still allowed by the budget.
    fn samples_left(&self) -> usize {
        self.limits.max_samples.saturating_sub(self.samples)
    }

    /// The limits for the next grid: what is left of the budget (all of
    /// the per-grid limit for the first).
    fn next_limits(&self) -> spheretrace_field::Limits {
        spheretrace_field::Limits { max_samples: self.samples_left() }
    }

    /// Counts a new grid against the budget.
    fn admit(&mut self, grid: Grid) -> Arc<Grid> {
        self.samples += grid.samples().len();
        Arc::new(grid)
    }

    /// The error for a grid of `needed` samples that does not fit the
    /// budget (when earlier grids took part of it), else `e` as it is.
    fn budget_error(&self, call: &str, needed: Option<u128>, e: HostError) -> HostError {
        let (Some(needed), true) = (needed, self.samples > 0) else {
            return e;
        };
        if needed <= self.limits.max_samples as u128 {
            let mib = |n: u128| n as f64 * 4.0 / (1u64 << 20) as f64;
            let budget = self.limits.max_samples as u128;
            return HostError::new(
                ErrorKind::Limit,
                format!(
                    "{call}: this grid needs {needed} samples ({:.1} MiB) but the scene's grids and meshes already hold {} of the budget of {budget} samples ({:.1} MiB) for everything one scene loads",
                    mib(needed),
                    self.samples,
                    mib(budget)
                ),
            )
            .with_note("help: load each file once, at one bounds and resolution, or raise the limit with --max-grid-samples");
        }
        e
    }

    /// `grid(name)` or `grid(name, min, max)`.
    pub fn grid(&mut self, name: &str, bounds: Option<(Vec3, Vec3)>) -> Result<Arc<Grid>, HostError> {
        let path = self.resolve("grid", name)?;
        self.read(&path);
        self.read(&spheretrace_field::sidecar_path(&path));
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
        let call = format!("grid(\"{name}\")");
        self.time_left(&call)?;
        let aabb = bounds.map(|(min, max)| Aabb::new(min, max));
        // The same file at other bounds: its samples are already here.
        let loaded = self.grids.iter().find(|((p, _), _)| *p == key.0).map(|(_, g)| g.clone());
        let grid = match (loaded, aabb) {
            (Some(g), Some(b)) => {
                let n = g.samples().len() as u128;
                if n > self.samples_left() as u128 {
                    // Never the plain error: the first grid of this file
                    // holds part of the budget.
                    let plain = HostError::new(ErrorKind::Limit, format!("{call}: over the budget"));
                    return Err(self.budget_error(&call, Some(n), plain));
                }
                spheretrace_field::grid_file::grid_from_samples(g.dims(), b, g.samples().to_vec())
                    .map_err(|e| field_error("grid", name, FieldError::BadGrid(e)))?
            }
            _ => {
                let limits = self.next_limits();
                // The sidecar stays inside the folder as the grid does.
                let root = if self.allow_outside { None } else { self.base_dir.as_deref() };
                self.timed(|| spheretrace_field::load_grid_inside(&key.0, aabb, &limits, root)).map_err(|e| {
                    let needed = match &e {
                        FieldError::TooLarge { samples, .. } => Some(*samples),
                        _ => None,
                    };
                    self.budget_error(&call, needed, field_error("grid", name, e))
                })?
            }
        };
        let grid = self.admit(grid);
        self.grids.insert(key, grid.clone());
        Ok(grid)
    }

    /// `mesh(name)` or `mesh(name, resolution)`: loads, cleans and bakes,
    /// or takes the baked grid from the disk cache. Returns the grid and a
    /// warning about the cleaning, if any.
    pub fn mesh(&mut self, name: &str, resolution: usize) -> Result<(Arc<Grid>, Option<String>), HostError> {
        let path = self.resolve("mesh", name)?;
        self.read(&path);
        let key = (path, resolution);
        if let Some(g) = self.meshes.get(&key) {
            return Ok((g.clone(), None));
        }
        let call = format!("mesh(\"{name}\", {resolution})");
        let left = self.time_left(&call)?;
        let limits = self.next_limits();
        let cache_key = self.cache.as_ref().and_then(|_| cache_key(&key.0, resolution));
        let cached = match (&self.cache, &cache_key) {
            (Some(dir), Some(k)) => self.timed(|| crate::mesh_cache::read(dir, k, limits.max_samples)),
            _ => None,
        };
        let (grid, note) = match cached {
            Some(hit) => hit,
            None => {
                let start = Instant::now();
                let stopped = AtomicBool::new(false);
                let baked = self
                    .timed(|| -> Result<_, FieldError> {
                        let (mesh, report) = spheretrace_field::load_mesh(&key.0)?;
                        let sdf = spheretrace_field::MeshSdf::new(&mesh);
                        drop(mesh);
                        let padded = spheretrace_field::bake::padded(sdf.bounds(), DEFAULT_PADDING);
                        let (bounds, dims) = spheretrace_field::grid_layout(padded, resolution)?;
                        // Past the time budget every sample is 0 and the bake
                        // ends at once; the result is then dropped.
                        let over = |_: usize, _: usize| {
                            if left.is_some_and(|l| start.elapsed() > l) {
                                stopped.store(true, Ordering::Relaxed);
                            }
                        };
                        let sample = |p| if stopped.load(Ordering::Relaxed) { 0.0 } else { sdf.distance(p) };
                        let grid = spheretrace_field::bake_fn(sample, bounds, dims, &limits, &over)?;
                        let note = report.notice().map(|what| format!("{what}: {report}"));
                        Ok((grid, note))
                    })
                    .map_err(|e| {
                        let needed = match &e {
                            FieldError::GridTooLarge { dims, .. } => Some(dims.iter().map(|&d| d as u128).product()),
                            _ => None,
                        };
                        self.budget_error(&call, needed, field_error("mesh", name, e))
                    })?;
                if stopped.load(Ordering::Relaxed) {
                    return Err(self.out_of_time(&call));
                }
                if let (Some(dir), Some(k)) = (self.cache.clone(), cache_key) {
                    if let Err(why) = crate::mesh_cache::write(&dir, &k, &baked.0, baked.1.as_deref()) {
                        self.warn(None, &why);
                    }
                }
                baked
            }
        };
        let warning = note.map(|n| format!("mesh(\"{name}\") {n}"));
        let grid = self.admit(grid);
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

/// Largest mesh file hashed for the disk cache; a larger one is baked
/// every time.
const MAX_CACHED_MESH_FILE: u64 = 1 << 30;

/// The cache key of `path` baked at `resolution`, or `None` when the file
/// cannot be hashed (not a regular file, too large, unreadable): then the
/// loader reports what is wrong with it.
fn cache_key(path: &Path, resolution: usize) -> Option<[u8; 32]> {
    use std::io::Read;
    let file = std::fs::File::open(path).ok()?;
    let meta = file.metadata().ok()?;
    if !meta.is_file() || meta.len() > MAX_CACHED_MESH_FILE {
        return None;
    }
    let mut bytes = Vec::new();
    file.take(MAX_CACHED_MESH_FILE + 1).read_to_end(&mut bytes).ok()?;
    if bytes.len() as u64 > MAX_CACHED_MESH_FILE {
        return None;
    }
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    Some(crate::mesh_cache::key(&bytes, ext, resolution, DEFAULT_PADDING))
}

const OUTSIDE_HELP: &str = "help: copy the file next to the scene, or allow outside paths with --allow-outside-paths";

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
