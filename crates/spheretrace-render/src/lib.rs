//! # spheretrace-render
//!
//! Sphere tracing (Hart 1994) of spheretrace-core distance fields: cameras,
//! the march, Blinn-Phong shading, hard and soft shadows, ambient
//! occlusion, supersampling, AOVs and a tiled, deterministic parallel image
//! loop.
//!
//! The pipeline reads as the module list: [`scene`] (what to render) →
//! [`camera`] (primary rays) → [`march`] (sphere tracing) → [`shade`]
//! (normals, lights, shadows) → [`render`] (tiles, samples, threads) →
//! [`frame`] (the result) → [`output`] (PNG, NPY, EXR files).

pub mod frame;
pub mod output;
pub mod scene;

pub use frame::{Aov, Frame};
pub use scene::*;
pub mod render;

pub use render::{render, RenderError, RenderOptions, RenderStats};
