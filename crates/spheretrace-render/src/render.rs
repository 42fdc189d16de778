//! The image loop: tiles, samples and threads. The per-ray work lives in
//! [`crate::march`] and [`crate::shade`].

use crate::frame::Frame;
use crate::scene::Scene;

/// Image size and sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    /// Supersampling: `spp × spp` stratified samples per pixel (1: one ray
    /// through the pixel centre).
    pub spp: u32,
    /// Worker threads; `None` uses all cores. The image does not depend on it.
    pub threads: Option<usize>,
    /// Supersample only pixels on edges (depth, normal or material
    /// discontinuities) when `spp > 1`.
    pub adaptive: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions { width: 1280, height: 720, spp: 1, threads: None, adaptive: false }
    }
}

/// Counters gathered during a render.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Primary rays traced (including supersamples).
    pub primary_rays: u64,
    /// Sphere-tracing steps of those primary rays.
    pub primary_steps: u64,
    /// Distance-field evaluations of every kind (march, normals, shadows, AO).
    pub evaluations: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("invalid image size {width}x{height}: {why}")]
    BadSize { width: u32, height: u32, why: &'static str },
    #[error("invalid option: {0}")]
    BadOption(String),
    #[error("could not start worker threads: {0}")]
    Threads(String),
}

/// Progress callback: `(tiles_done, tiles_total)`, called from worker threads.
pub type Progress<'a> = &'a (dyn Fn(u64, u64) + Sync);

/// Renders `scene`. STUB: returns a black frame; the real loop replaces it.
pub fn render(scene: &Scene, opts: &RenderOptions, progress: Progress<'_>) -> Result<(Frame, RenderStats), RenderError> {
    let _ = scene;
    let n = (opts.width * opts.height) as usize;
    progress(1, 1);
    Ok((
        Frame {
            width: opts.width,
            height: opts.height,
            color: vec![glam::Vec3::ZERO; n],
            depth: vec![f32::INFINITY; n],
            normal: vec![glam::Vec3::ZERO; n],
            steps: vec![0; n],
            position: vec![glam::Vec3::INFINITY; n],
            material: vec![glam::Vec3::ZERO; n],
        },
        RenderStats::default(),
    ))
}
