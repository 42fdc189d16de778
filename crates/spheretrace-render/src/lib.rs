//! # spheretrace-render
//!
//! Sphere tracing (Hart 1994) of spheretrace-core distance fields: cameras,
//! the march, Blinn-Phong shading, hard and soft shadows, ambient
//! occlusion, supersampling, AOVs and a tiled, deterministic parallel image
//! loop.
//!
//! The pipeline reads as the module list: [`scene`] (what to render, the
//! [`spheretrace_model`] crate) →
//! [`camera`] (primary rays) → [`march`] (sphere tracing; [`packet`] marches
//! eight primary rays at a time with SIMD) → [`shade`]
//! (normals, lights, shadows) → [`render`](mod@render) (tiles, samples, threads) →
//! [`frame`] (the result) → [`output`] (PNG, NPY, EXR files). [`scenes`]
//! holds the built-in scenes.
//!
//! ```
//! use spheretrace_render::{builtin, render, RenderOptions};
//!
//! let scene = builtin("spheres").unwrap();
//! let opts = RenderOptions { width: 32, height: 24, ..RenderOptions::default() };
//! let (frame, stats) = render(&scene, &opts, &|_, _| {}).unwrap();
//! assert_eq!(frame.color.len(), 32 * 24);
//! assert_eq!(stats.primary_rays, 32 * 24);
//! ```

mod bvh;
pub mod camera;
mod child;
mod cull;
pub mod font;
pub mod frame;
pub mod march;
pub mod output;
pub mod packet;
pub mod render;
pub mod scenes;
pub mod shade;
#[cfg(test)]
mod test_rng;

pub use camera::{Ray, RayGenerator};
pub use frame::{Aov, Channels, Frame};
pub use render::{render, render_geometry, Progress, RenderError, RenderOptions, RenderStats};
pub use scenes::{builtin, builtin_names, lattice_shape, many_shape};
/// The scene model ([`spheretrace_model`]), under the paths it has always
/// had here.
pub use spheretrace_model as scene;
pub use spheretrace_model::*;
