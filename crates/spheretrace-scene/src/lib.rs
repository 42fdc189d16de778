//! # spheretrace-scene
//!
//! Scene scripts: users describe scenes in [Rhai](https://rhai.rs) files
//! (`.rhai`) that they can edit, share and version. The script's final
//! expression is the shape to render; `camera(#{..})`, `light(#{..})`,
//! `sun(#{..})` and `settings(#{..})` set the rest. The language reference
//! is `docs/scenes.md`, generated from the same declarations that register
//! the functions ([`reference_markdown`]).
//!
//! ```
//! use spheretrace_scene::{load_str, LoadOptions};
//!
//! let scene = load_str(
//!     r#"
//!         camera(#{ eye: [0, 1, 6], target: [0, 0, 0] });
//!         let ball = sphere(1).color(0.9, 0.2, 0.1);
//!         ball | plane([0, 1, 0], -1)
//!     "#,
//!     "example.rhai",
//!     &LoadOptions::default(),
//! )
//! .unwrap();
//! assert!(scene.shape.distance(glam::Vec3::ZERO) < 0.0);
//! assert_eq!(scene.lights.len(), 2); // the default key and fill lights
//! ```
//!
//! Scene files come from other people, so scripts run in a sandbox: no
//! files, network or processes, and bounded operations, time, call depth,
//! data sizes and shape-tree size ([`Limits`]). The only files a script
//! reads are the grids and meshes it names with `grid()` and `mesh()`,
//! inside the scene's folder (see [`LoadOptions::allow_outside_paths`]).
//! Errors ([`SceneError`])
//! print the file, line and column with the offending line and a caret.
//!
//! The pipeline: [`load_file`]/[`load_str`] → (sandboxed Rhai engine with
//! the registered builders) → [`spheretrace_render::Scene`]; [`check`]
//! reports on a loaded scene; [`eval_points`] samples its field.

mod assets;
mod check;
mod docs;
mod error;
mod keys;
mod mesh_cache;
mod registry;
mod run;
mod scene_fns;
mod state;
mod suggest;
mod value;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use rayon::prelude::*;
use spheretrace_core::Shape;
use spheretrace_render::Scene;

pub use assets::{DEFAULT_MESH_RESOLUTION, MAX_MESH_RESOLUTION};
pub use check::{check, check_loaded, CheckReport, Warning};
pub use docs::reference_markdown;
pub use error::{ErrorKind, SceneError};
pub use mesh_cache::default_dir as default_mesh_cache_dir;
pub use scene_fns::default_lights;
/// Size limits for grids read or baked by `grid()` and `mesh()`.
pub use spheretrace_field::Limits as GridLimits;

/// Sandbox limits. A value of 0 means "no limit" (do not use 0 for scripts
/// from others), except for `max_call_depth`, where 0 forbids calls to
/// script functions.
///
/// The defaults end an endless loop in well under a second (the operation
/// limit), runaway recursion at 64 calls, and keep a script's memory to
/// tens of megabytes.
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    /// Most Rhai operations (roughly: expressions evaluated).
    pub max_operations: u64,
    /// Most nested function calls.
    pub max_call_depth: usize,
    /// Most nested expression levels, checked when parsing.
    pub max_expr_depth: usize,
    /// Longest string, in bytes.
    pub max_string_len: usize,
    /// Most array elements in one value (nested arrays count in full).
    pub max_array_len: usize,
    /// Most entries in one object map.
    pub max_map_len: usize,
    /// Most nodes in one shape tree ([`Shape::node_count`]: a subtree used
    /// twice counts twice, as the renderer evaluates it twice).
    pub max_nodes: usize,
    /// Deepest shape tree (evaluation and dropping recurse over depth).
    pub max_depth: usize,
    /// Most shape nodes plus child links built over the whole run: bounds
    /// the memory of shapes built and thrown away or kept in arrays.
    pub max_built_nodes: usize,
    /// Most leaf evaluations one evaluation of a shape may make
    /// ([`Shape::eval_cost`]): nested `repeat`, `repeat_limited` and
    /// `polar` multiply their copies, so a short script could otherwise
    /// ask for billions per point.
    pub max_eval_cost: u64,
    /// Most bytes `print` and `debug` may write over the whole run; what
    /// comes after is dropped, with one line saying so.
    pub max_print_bytes: usize,
    /// Most bytes of strings, array elements and map entries (16 bytes
    /// each) held by the script's variables at once, all together: the
    /// per-value limits alone let many values add up to gigabytes.
    pub max_script_bytes: usize,
    /// Longest script, in bytes.
    pub max_source_len: usize,
    /// Wall-clock limit for compiling and running the script.
    pub time_limit: Duration,
    /// Wall-clock limit for reading and baking every file the scene loads
    /// (`grid()`, `mesh()`), all together; not counted in `time_limit`.
    pub asset_time_limit: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_operations: 10_000_000,
            max_call_depth: 64,
            max_expr_depth: 64,
            max_string_len: 1 << 20,
            max_array_len: 20_000,
            max_map_len: 4_096,
            max_nodes: 100_000,
            max_depth: 256,
            max_built_nodes: 2_000_000,
            max_eval_cost: 1 << 20,
            max_print_bytes: 1 << 20,
            max_script_bytes: 64 << 20,
            max_source_len: 4 << 20,
            time_limit: Duration::from_secs(5),
            asset_time_limit: Duration::from_secs(60),
        }
    }
}

/// Where `print` and `debug` output goes: one call per line, already
/// prefixed with the file name (and line, for `debug`).
pub type PrintFn = Arc<dyn Fn(&str) + Send + Sync>;

/// How to load a scene.
#[derive(Clone, Default)]
pub struct LoadOptions {
    /// `--set name=value` pairs, read by `param("name", default)` in the
    /// script. A name the script never reads is an error.
    pub params: Vec<(String, String)>,
    pub limits: Limits,
    /// The folder scene-relative files (`grid("field.npy")`,
    /// `mesh("model.obj")`) resolve against. [`load_file`] uses the file's
    /// folder when this is `None`; a scene loaded from a string with no
    /// folder reads no files.
    pub base_dir: Option<PathBuf>,
    /// Lets `grid()` and `mesh()` read files outside `base_dir` (absolute
    /// names, `..`, symbolic links leading out). Off by default: scene
    /// files come from other people.
    pub allow_outside_paths: bool,
    /// The largest grid `grid()` may load and `mesh()` may bake, in
    /// samples (default [`spheretrace_field::DEFAULT_MAX_SAMPLES`], 2·512³).
    pub grid_limits: GridLimits,
    /// The folder where `mesh()` keeps baked meshes between loads (see
    /// [`default_mesh_cache_dir`]); `None` bakes at every load.
    pub mesh_cache: Option<PathBuf>,
    /// Receives `print`/`debug` output; `None` writes it to stderr
    /// (never stdout, which may carry image data).
    pub print: Option<PrintFn>,
}

impl std::fmt::Debug for LoadOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoadOptions")
            .field("params", &self.params)
            .field("limits", &self.limits)
            .field("base_dir", &self.base_dir)
            .field("allow_outside_paths", &self.allow_outside_paths)
            .field("grid_limits", &self.grid_limits)
            .field("mesh_cache", &self.mesh_cache)
            .field("print", &self.print.as_ref().map(|_| "<fn>"))
            .finish()
    }
}

impl LoadOptions {
    /// Adds one `--set` argument, `name=value`.
    ///
    /// # Errors
    /// When there is no `=` or the name is not an identifier.
    pub fn set(&mut self, arg: &str) -> Result<&mut Self, String> {
        let (name, value) = parse_set(arg)?;
        self.params.push((name, value));
        Ok(self)
    }
}

/// Splits a `--set` argument `name=value`.
///
/// # Errors
/// When there is no `=` or the name is not an identifier.
pub fn parse_set(arg: &str) -> Result<(String, String), String> {
    let (name, value) = arg.split_once('=').ok_or_else(|| format!("--set {arg}: expected name=value"))?;
    let name = name.trim();
    let ident = name.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_alphanumeric() || c == '_');
    if !ident {
        return Err(format!("--set {arg}: `{name}` is not a parameter name (letters, digits and _)"));
    }
    Ok((name.to_string(), value.to_string()))
}

/// A parameter the script read with `param()`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParamInfo {
    pub name: String,
    /// The default, as the script wrote it.
    pub default: String,
    /// The `--set` text, when given.
    pub value: Option<String>,
}

/// A loaded scene with what the loader learned on the way.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub scene: Scene,
    /// The parameters the script read, in first-read order.
    pub params: Vec<ParamInfo>,
    /// Whether the script called `camera()` (otherwise the default camera).
    pub camera_set: bool,
    /// Whether the script added lights (otherwise [`default_lights`]).
    pub lights_set: bool,
    /// Warnings raised while loading (what cleaning a mesh dropped, a size
    /// of 0, an integer division that dropped a remainder reaching a shape), as
    /// `file:line: warning: ...`. Each was also printed through
    /// [`LoadOptions::print`] when raised, so callers of [`load_file`],
    /// which returns only the scene, still show them.
    pub warnings: Vec<String>,
    /// The files the scene read (grids with their sidecars, meshes),
    /// resolved, each once: what `render --watch` watches besides the
    /// script.
    pub files: Vec<PathBuf>,
}

/// Loads the scene script at `path`.
///
/// # Errors
/// When the file cannot be read, or the script fails (see [`load_str`]).
pub fn load_file(path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
    load_file_detailed(path, opts).map(|l| l.scene)
}

/// Loads a scene script from `source`; `name` is the file name shown in
/// errors.
///
/// Defaults: [`spheretrace_render::Camera::default`] when the script does
/// not call `camera()`, [`spheretrace_render::Settings::default`] for
/// settings it does not name, and [`default_lights`] when it adds none.
///
/// # Errors
/// A [`SceneError`] with the location for syntax errors, runtime errors,
/// sandbox limits, a final value that is not a shape, and `--set` names
/// the script does not read.
pub fn load_str(source: &str, name: &str, opts: &LoadOptions) -> Result<Scene, SceneError> {
    load_str_detailed(source, name, opts).map(|l| l.scene)
}

/// [`load_file`], also returning the parameters read.
///
/// # Errors
/// As [`load_file`].
pub fn load_file_detailed(path: &Path, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    let name = path.display().to_string();
    let max = opts.limits.max_source_len;
    // A bounded read of a regular file: the file's reported length is not
    // trusted (a device or a pipe reports 0), and a FIFO is refused rather
    // than waited on.
    let limit = if max > 0 { max as u64 } else { u64::MAX };
    let source = spheretrace_files::input::read_to_string(path, limit).map_err(|e| {
        if e.kind() == std::io::ErrorKind::FileTooLarge {
            SceneError::new(ErrorKind::Limit, &name, format!("the script has more than the limit of {max} bytes"))
        } else {
            SceneError::io(&name, e)
        }
    })?;
    let mut opts = opts.clone();
    if opts.base_dir.is_none() {
        // A bare file name's parent is "", which names no folder.
        opts.base_dir = Some(match path.parent() {
            Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
            _ => PathBuf::from("."),
        });
    }
    run::load(&source, &name, &opts)
}

/// [`load_str`], also returning the parameters read.
///
/// # Errors
/// As [`load_str`].
pub fn load_str_detailed(source: &str, name: &str, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    run::load(source, name, opts)
}

/// Every script function, one signature per overload (`sphere(radius)`,
/// `shape.translate(x, y, z)`, `a | b`, …), in the order of
/// `docs/scenes.md`: for help text and completion.
pub fn signatures() -> Vec<String> {
    registry::registry().entries.iter().map(|e| e.signature()).collect()
}

/// The field of `shape` at each point (converted to `f32`), in order, in
/// parallel. For the CLI's `eval` subcommand.
pub fn eval_points(shape: &Shape, points: &[[f64; 3]]) -> Vec<f32> {
    points
        .par_iter()
        .with_min_len(1024)
        .map(|p| shape.distance(glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)))
        .collect()
}

/// The field and its gradient at each point, `[D, ∂D/∂x, ∂D/∂y, ∂D/∂z]`
/// ([`Shape::distance_and_gradient`], with central-difference step `delta`
/// where the tree needs one), in order, in parallel.
pub fn eval_points_with_gradient(shape: &Shape, points: &[[f64; 3]], delta: f32) -> Vec<[f32; 4]> {
    points
        .par_iter()
        .with_min_len(256)
        .map(|p| {
            let (d, g) = shape.distance_and_gradient(glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32), delta);
            [d, g.x, g.y, g.z]
        })
        .collect()
}
