//! Turning the SCENE argument into a [`Scene`]: a built-in scene name or a
//! scene script (`.rhai`, run by spheretrace-scene in its sandbox).

use std::path::Path;
use std::sync::{Arc, OnceLock};

use anyhow::{bail, Result};
use spheretrace_render::{scenes, Scene};
use spheretrace_scene::{LoadOptions, Loaded, SceneError};

use crate::lowargs::ParamArgs;

pub use scenes::builtin_names;

/// Loads the scene named by `arg`, passing `sets` (`NAME=VALUE`) to a
/// script. A built-in scene name wins over a file of the same name (write
/// `./default` to mean the file).
pub fn load_scene(arg: &str, sets: &[String]) -> Result<Scene> {
    if let Some(scene) = scenes::builtin(arg) {
        if let Some(first) = sets.first() {
            bail!("--set {first}: built-in scene '{arg}' takes no parameters (only scene scripts do)");
        }
        return Ok(scene);
    }
    let path = Path::new(arg);
    if path.exists() {
        return load_scene_file(path, sets);
    }
    if path.extension().is_some_and(|e| e == "rhai") {
        bail!("scene file {}: no such file", path.display());
    }
    bail!("unknown scene '{arg}': no such file, and not a built-in scene ({})", scenes::builtin_names().join(", "))
}

/// File options of scene scripts for this run (`--allow-outside-paths`,
/// `--max-grid-samples`), set once from the command line.
static FILE_OPTIONS: OnceLock<(bool, Option<usize>)> = OnceLock::new();

/// Records the file options of scene scripts; called once, before any
/// scene is loaded.
pub fn configure(params: &ParamArgs) -> Result<()> {
    if let Some(n) = params.max_grid_samples.filter(|&n| n < 8) {
        bail!("invalid --max-grid-samples {n}: must be at least 8");
    }
    let _ = FILE_OPTIONS.set((params.allow_outside_paths, params.max_grid_samples));
    Ok(())
}

/// The `--set` values as script parameters, with the file options.
pub fn load_options(sets: &[String]) -> Result<LoadOptions> {
    let mut opts = LoadOptions { mesh_cache: spheretrace_scene::default_mesh_cache_dir(), ..LoadOptions::default() };
    if let Some(&(allow, max)) = FILE_OPTIONS.get() {
        opts.allow_outside_paths = allow;
        if let Some(n) = max {
            opts.grid_limits.max_samples = n;
        }
    }
    for s in sets {
        opts.set(s).map_err(anyhow::Error::msg)?;
    }
    Ok(opts)
}

/// Loads a scene script. Its errors keep their multi-line form (location,
/// source line and caret); [`crate::print_error`] prints them whole.
pub fn load_scene_file(path: &Path, sets: &[String]) -> Result<Scene> {
    load_scene_file_detailed(path, sets).map(|l| l.scene)
}

/// [`load_scene_file`], also returning what the load found: the files the
/// scene read (for `render --watch`) and its warnings (for `check`).
pub fn load_scene_file_detailed(path: &Path, sets: &[String]) -> Result<Loaded> {
    let opts = load_options(sets)?;
    spheretrace_scene::load_file_detailed(path, &opts).map_err(|e| anyhow::Error::new(ScriptError(e)))
}

/// [`load_scene_file_detailed`] for `check`, which lists the load's
/// warnings in its report: they are not printed as well (the script's own
/// `print` output still is).
pub fn load_scene_file_for_check(path: &Path, sets: &[String]) -> Result<Loaded> {
    let mut opts = load_options(sets)?;
    let file = path.display().to_string();
    opts.print = Some(Arc::new(move |line: &str| {
        if !(line.starts_with(&file) && line.contains(": warning: ")) {
            eprintln!("{line}");
        }
    }));
    spheretrace_scene::load_file_detailed(path, &opts).map_err(|e| anyhow::Error::new(ScriptError(e)))
}

/// A scene-script error, printed as the scene crate formats it.
#[derive(Debug)]
pub struct ScriptError(pub SceneError);

impl std::fmt::Display for ScriptError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for ScriptError {}
