//! Turning the SCENE argument into a [`Scene`]: a built-in scene name now,
//! a scene file once the script front end lands (its loader plugs into
//! [`load_scene`]).

use std::path::Path;

use anyhow::{bail, Result};
use spheretrace_render::{scenes, Scene};

pub use scenes::builtin_names;

/// Loads the scene named by `arg`. A built-in scene name wins over a file
/// of the same name (write `./default` to mean the file).
pub fn load_scene(arg: &str) -> Result<Scene> {
    if let Some(scene) = scenes::builtin(arg) {
        return Ok(scene);
    }
    let path = Path::new(arg);
    if path.extension().is_some_and(|e| e == "rhai") || path.exists() {
        return load_scene_file(path);
    }
    bail!("unknown scene '{arg}' (built-in scenes: {})", scenes::builtin_names().join(", "))
}

/// Loads a scene file. The script front end arrives with a later change.
fn load_scene_file(path: &Path) -> Result<Scene> {
    bail!(
        "{}: scene files are not supported yet; use a built-in scene ({})",
        path.display(),
        scenes::builtin_names().join(", ")
    )
}
