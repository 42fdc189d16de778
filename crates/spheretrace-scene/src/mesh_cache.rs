//! The on-disk cache of baked meshes: `mesh()` bakes a mesh to a grid at
//! every load (seconds at high resolutions), so the grid is kept in a file
//! named by a hash of everything the bake depends on: the mesh file's
//! content and format, the resolution, the padding and the program's
//! version. An edited mesh gets a new key; the old entry is simply unused.
//!
//! Where: [`LoadOptions::mesh_cache`](crate::LoadOptions::mesh_cache), which
//! the CLI sets from [`default_dir`]: `$SPHERETRACE_CACHE_DIR` if set (empty:
//! no cache), else `$XDG_CACHE_HOME/spheretrace`, else
//! `~/.cache/spheretrace`.
//!
//! An entry is never trusted blindly: its size must match its header, its
//! key the one asked for, and a SHA-256 of its contents the one it ends
//! with; the grid is then checked like any loaded grid (finite samples,
//! Lipschitz constant recomputed). Anything else is ignored and the mesh
//! rebaked. Entries are written to a temporary file in the cache folder
//! and renamed into place, so readers never see half an entry.
//!
//! Entry layout, little-endian: `MAGIC`, the 32-byte key, dims (3 × u64),
//! bounds (6 × f32), the warning text (u64 length, UTF-8), the samples
//! (f32, `[z][y][x]`), and the SHA-256 of all that.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};
use spheretrace_core::{Aabb, Grid};

/// The first bytes of an entry; the digit is the layout's version.
const MAGIC: &[u8; 8] = b"STMESH01";

/// Fixed part of an entry before the warning text.
const HEAD: usize = 8 + 32 + 24 + 24 + 8;

/// Longest warning text kept with an entry.
const MAX_WARNING: usize = 64 << 10;

/// The cache folder this run uses when nothing else is said (see the
/// module docs); `None` when `$SPHERETRACE_CACHE_DIR` is empty or no home
/// folder is known.
pub fn default_dir() -> Option<PathBuf> {
    let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty()).map(PathBuf::from);
    if let Some(v) = std::env::var_os("SPHERETRACE_CACHE_DIR") {
        return (!v.is_empty()).then(|| PathBuf::from(v));
    }
    if let Some(x) = var("XDG_CACHE_HOME").filter(|p| p.is_absolute()) {
        return Some(x.join("spheretrace"));
    }
    var("HOME").filter(|p| p.is_absolute()).map(|h| h.join(".cache").join("spheretrace"))
}

/// The key of a bake: the mesh file's bytes and extension, the resolution
/// and padding, and the program's version.
pub(crate) fn key(content: &[u8], extension: &str, resolution: usize, padding: f32) -> [u8; 32] {
    let mut h = Sha256::new();
    h.update(MAGIC);
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.update([0]);
    h.update(extension.to_ascii_lowercase().as_bytes());
    h.update([0]);
    h.update(Sha256::digest(content));
    h.update((resolution as u64).to_le_bytes());
    h.update(padding.to_bits().to_le_bytes());
    h.finalize().into()
}

fn entry_path(dir: &Path, key: &[u8; 32]) -> PathBuf {
    let hex: String = key.iter().map(|b| format!("{b:02x}")).collect();
    dir.join(format!("mesh-{hex}.grid"))
}

/// The cached grid and warning of `key`, if a valid entry exists; at most
/// `max_samples` samples are read.
pub(crate) fn read(dir: &Path, key: &[u8; 32], max_samples: usize) -> Option<(Grid, Option<String>)> {
    let path = entry_path(dir, key);
    let meta = std::fs::symlink_metadata(&path).ok()?;
    if !meta.is_file() || meta.len() < (HEAD + 32) as u64 {
        return None;
    }
    let mut file = std::fs::File::open(&path).ok()?;
    let mut head = [0u8; HEAD];
    file.read_exact(&mut head).ok()?;
    if &head[..8] != MAGIC || head[8..40] != key[..] {
        return None;
    }
    let u64_at = |i: usize| u64::from_le_bytes(head[i..i + 8].try_into().unwrap_or([0; 8]));
    let f32_at = |i: usize| f32::from_le_bytes(head[i..i + 4].try_into().unwrap_or([0; 4]));
    let dims = [u64_at(40), u64_at(48), u64_at(56)];
    let count = dims.iter().try_fold(1u64, |n, &d| n.checked_mul(d))?;
    let warning_len = u64_at(88);
    if count > max_samples as u64 || warning_len > MAX_WARNING as u64 {
        return None;
    }
    let total = HEAD as u64 + warning_len + 4 * count + 32;
    if meta.len() != total {
        return None;
    }
    // The size is now known and bounded: read the rest in one go.
    let mut rest = Vec::new();
    rest.try_reserve_exact((total - HEAD as u64) as usize).ok()?;
    file.take(total - HEAD as u64).read_to_end(&mut rest).ok()?;
    let (body, digest) = rest.split_at(rest.len() - 32);
    let mut h = Sha256::new();
    h.update(head);
    h.update(body);
    if h.finalize()[..] != digest[..] {
        return None;
    }
    let (warning, samples) = body.split_at(warning_len as usize);
    let warning = std::str::from_utf8(warning).ok()?;
    let warning = (!warning.is_empty()).then(|| warning.to_string());
    let samples: Vec<f32> = samples.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    let min = glam::Vec3::new(f32_at(64), f32_at(68), f32_at(72));
    let max = glam::Vec3::new(f32_at(76), f32_at(80), f32_at(84));
    let dims = [dims[0] as usize, dims[1] as usize, dims[2] as usize];
    let grid = spheretrace_field::grid_file::grid_from_samples(dims, Aabb::new(min, max), samples).ok()?;
    Some((grid, warning))
}

/// Stores `grid` and `warning` under `key`, atomically. Failing to write
/// is not an error of the load (the cache is only a cache); the reason is
/// returned for a warning.
pub(crate) fn write(dir: &Path, key: &[u8; 32], grid: &Grid, warning: Option<&str>) -> Result<(), String> {
    let fail = |e: std::io::Error| format!("cannot write the mesh cache in {}: {e}", dir.display());
    std::fs::create_dir_all(dir).map_err(fail)?;
    let warning = warning.unwrap_or("").as_bytes();
    let warning = &warning[..warning.len().min(MAX_WARNING)];
    let mut out = Vec::with_capacity(HEAD + warning.len() + 4 * grid.samples().len() + 32);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(key);
    for d in grid.dims() {
        out.extend_from_slice(&(d as u64).to_le_bytes());
    }
    let b = grid.bounds();
    for v in [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&(warning.len() as u64).to_le_bytes());
    out.extend_from_slice(warning);
    for s in grid.samples() {
        out.extend_from_slice(&s.to_le_bytes());
    }
    let digest = Sha256::digest(&out);
    out.extend_from_slice(&digest);
    let mut tmp = tempfile::Builder::new().prefix(".mesh-").suffix(".tmp").tempfile_in(dir).map_err(fail)?;
    tmp.write_all(&out).map_err(fail)?;
    tmp.as_file().sync_all().map_err(fail)?;
    tmp.persist(entry_path(dir, key)).map_err(|e| fail(e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        let samples: Vec<f32> = (0..27).map(|i| i as f32 * 0.1 - 1.0).collect();
        spheretrace_field::grid_file::grid_from_samples([3, 3, 3], Aabb::symmetric(glam::Vec3::ONE), samples).unwrap()
    }

    #[test]
    fn entries_round_trip_and_every_damage_is_a_miss() {
        let dir = tempfile::tempdir().unwrap();
        let k = key(b"v 0 0 0", "OBJ", 3, 0.1);
        assert_ne!(k, key(b"v 0 0 0", "obj", 4, 0.1));
        assert_ne!(k, key(b"v 0 0 1", "obj", 3, 0.1));
        assert_ne!(k, key(b"v 0 0 0", "stl", 3, 0.1));
        write(dir.path(), &k, &grid(), Some("was cleaned")).unwrap();
        let (g, w) = read(dir.path(), &k, 1000).unwrap();
        assert_eq!((g.samples(), g.dims(), g.bounds()), (grid().samples(), [3, 3, 3], grid().bounds()));
        assert_eq!(w.as_deref(), Some("was cleaned"));
        // Over the sample limit, another key, any flipped byte, a short or
        // long file, a directory in its place: all misses.
        assert!(read(dir.path(), &k, 26).is_none());
        assert!(read(dir.path(), &key(b"", "obj", 3, 0.1), 1000).is_none());
        let path = entry_path(dir.path(), &k);
        let good = std::fs::read(&path).unwrap();
        for i in (0..good.len()).step_by(7) {
            let mut bad = good.clone();
            bad[i] ^= 1;
            std::fs::write(&path, &bad).unwrap();
            assert!(read(dir.path(), &k, 1000).is_none(), "byte {i} flipped");
        }
        for len in [0, HEAD, good.len() - 1] {
            std::fs::write(&path, &good[..len]).unwrap();
            assert!(read(dir.path(), &k, 1000).is_none(), "{len} bytes");
        }
        let mut long = good.clone();
        long.push(0);
        std::fs::write(&path, &long).unwrap();
        assert!(read(dir.path(), &k, 1000).is_none());
        std::fs::remove_file(&path).unwrap();
        std::fs::create_dir(&path).unwrap();
        assert!(read(dir.path(), &k, 1000).is_none());
    }
}
