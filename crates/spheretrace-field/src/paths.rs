//! Resolving file names written in scenes.

use std::path::{Path, PathBuf};

use crate::error::{io, FieldError, Result};

/// Resolves `name` as written in a scene in folder `scene_dir`: relative
/// names are relative to that folder. Unless `allow_outside`, the result
/// must lie inside `scene_dir` once symbolic links and `..` are resolved,
/// so a scene cannot read arbitrary files. The file must exist.
pub fn resolve_asset(scene_dir: &Path, name: &Path, allow_outside: bool) -> Result<PathBuf> {
    let joined = if name.is_absolute() { name.to_path_buf() } else { scene_dir.join(name) };
    let resolved = joined.canonicalize().map_err(io(&joined))?;
    if !allow_outside {
        let root = scene_dir.canonicalize().map_err(io(scene_dir))?;
        if !resolved.starts_with(&root) {
            return Err(FieldError::OutsideRoot { path: joined, root });
        }
    }
    Ok(resolved)
}
