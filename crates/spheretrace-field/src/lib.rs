//! # spheretrace-field
//!
//! Offline distance fields (§1.5 of the paper): a field precomputed on a
//! 3D grid instead of evaluated as a function. This crate moves fields in
//! and out of [`spheretrace_core::Grid`]:
//!
//! - [`bake()`]: sample a shape on a grid, in parallel.
//! - [`save_grid`] / [`load_grid`]: `.npy` float32 files indexed
//!   `[z][y][x]` with samples on the cell corners, plus a JSON sidecar
//!   `field.npy.json` with the bounds ([`grid_file`]). The loader is strict
//!   ([`npy`]).
//! - [`load_mesh`] and [`MeshSdf`]: triangle meshes (`.obj`, `.stl`) as
//!   signed distance fields, and [`mesh_to_grid`].
//! - [`resolve_asset`]: scene-relative paths that stay in the scene's
//!   folder.
//!
//! A loaded or baked grid becomes a shape with
//! [`spheretrace_core::Shape::grid`], and then combines, transforms and
//! blends like any other.
//!
//! ```
//! use spheretrace_core::{sphere, Shape};
//! use spheretrace_field::{bake, no_progress, BakeOptions};
//! use glam::Vec3;
//!
//! let grid = bake(&sphere(1.0), &BakeOptions::new(32), &no_progress).unwrap();
//! let baked = Shape::grid(grid);
//! assert!((baked.distance(Vec3::new(0.5, 0.0, 0.0)) + 0.5).abs() < 0.02);
//! ```

pub mod bake;
pub mod error;
pub mod grid_file;
pub mod mesh;
pub mod npy;
mod paths;

pub use bake::{bake, bake_fn, default_bounds, grid_layout, no_progress, BakeOptions, Progress, DEFAULT_PADDING};
pub use error::{FieldError, Result};
pub use grid_file::{load_grid, load_grid_inside, load_grid_with, save_grid, sidecar_path, Sidecar};
pub use mesh::{load_mesh, mesh_to_grid, Mesh, MeshReport, MeshSdf, Winding, MAX_MESH_FILE_BYTES};
pub use npy::{Limits, DEFAULT_MAX_SAMPLES};
pub use paths::resolve_asset;
