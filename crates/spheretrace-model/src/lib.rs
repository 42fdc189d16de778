//! # spheretrace-model
//!
//! What to render: a shape, a camera, lights and settings.
//!
//! These are plain data types shared by the renderers, the built-in scenes,
//! the scene-script front end, the diagrams and the CLI. They say what an
//! image shows, not how it is computed: the CPU sphere tracer
//! (`spheretrace-render`) reads them, and re-exports them under its own
//! paths.

use glam::Vec3;
use spheretrace_core::Shape;

/// A look-at camera. Conventions (shared with every tool of the project):
/// right-handed world, +y up; `forward = normalize(target - eye)`,
/// `right = normalize(cross(forward, up))`, `true_up = cross(right, forward)`.
/// The ray through pixel column `i` (from the left) and row `j` (from the
/// top) passes through the pixel centre `(i + 0.5, j + 0.5)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    pub projection: Projection,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Pinhole camera with vertical field of view in degrees.
    Perspective { fov_degrees: f32 },
    /// Parallel rays; `height` is the world-space height of the view.
    Orthographic { height: f32 },
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Perspective { fov_degrees: 45.0 },
        }
    }
}

/// A light source. Intensities multiply the colour; both are linear.
///
/// `softness` is the tangent of the light's apparent angular radius: the
/// soft-shadow estimators use `k = 1/softness`, and 0 gives hard shadows in
/// any shadow mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    /// A point light (no distance falloff unless `falloff` is set).
    Point { position: Vec3, color: Vec3, intensity: f32, softness: f32, falloff: bool },
    /// A directional light (the sun); `direction` points FROM the light
    /// toward the scene.
    Directional { direction: Vec3, color: Vec3, intensity: f32, softness: f32 },
}

/// How shadows from each light are computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShadowMode {
    None,
    /// A secondary ray toward the light: 0 or 1.
    Hard,
    /// The classic penumbra estimate `min(k·h/t)`.
    SoftClassic,
    /// The improved estimate that uses the previous step's distance
    /// (Quilez, "soft shadows", 2010/2013).
    SoftImproved,
}

/// The surface-hit threshold ε.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Epsilon {
    /// A fixed distance.
    Absolute(f32),
    /// Follows the pixel footprint: `ε = max(min, t · pixel_angle · factor)`.
    PixelFootprint { factor: f32, min: f32 },
}

/// How normals are estimated from the field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NormalMethod {
    /// Central differences with step δ (paper eq. (15)–(16)), 6 evaluations.
    Central { delta: f32 },
    /// The tetrahedron method, 4 evaluations.
    Tetrahedron { delta: f32 },
}

/// The colour of rays that hit nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Background {
    Solid(Vec3),
    /// Vertical gradient from `horizon` (at and below the horizon) to
    /// `zenith` (straight up).
    Sky {
        horizon: Vec3,
        zenith: Vec3,
    },
}

/// Ambient occlusion sampled along the normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmbientOcclusion {
    pub samples: u32,
    /// Distance between samples along the normal.
    pub step: f32,
    /// Strength in 0..; 0 disables.
    pub strength: f32,
}

/// Exponential distance fog: `mix(color, fog, 1 - exp(-density·t))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fog {
    pub color: Vec3,
    pub density: f32,
}

/// Marching and shading settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Maximum steps of each primary or mirror ray, counted for an exact
    /// field: a field with Lipschitz bound `L > 1` gets `⌈L⌉` times as many
    /// (at most 16 times; the renderer's `PreparedField::step_scale`).
    pub max_steps: u32,
    pub max_distance: f32,
    pub epsilon: Epsilon,
    pub normal: NormalMethod,
    pub shadows: ShadowMode,
    /// Maximum steps of each shadow ray, scaled like `max_steps`.
    pub shadow_steps: u32,
    pub ao: Option<AmbientOcclusion>,
    pub fog: Option<Fog>,
    pub background: Background,
    /// Ambient light colour (linear), multiplied by each material's ambient.
    pub ambient: Vec3,
    /// Maximum mirror-reflection bounces for reflective materials.
    pub max_bounces: u32,
    /// Which evaluator computes distances. It does not change the image
    /// beyond the refinement tolerance.
    pub engine: Engine,
    /// How primary and reflection rays step ([`MarchMode`]).
    pub march: MarchMode,
    /// Whether steps evaluate only the objects that can matter there (the
    /// root union's hierarchy, per-ray and per-tile culling, interval
    /// bounds; the default). Off, every step evaluates the whole tree, as
    /// a renderer without them would: a baseline for benchmarks and a
    /// check that pruning changes no image beyond the refinement tolerance.
    pub pruning: bool,
}

/// How the marcher steps along a ray.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum MarchMode {
    /// Plain sphere tracing: steps of `D/L` (Hart 1994).
    #[default]
    Hart,
    /// Over-relaxed sphere tracing with a safe fallback (Keinert et al.
    /// 2014, "Enhanced Sphere Tracing"): steps of `ω·D/L` while the
    /// unbounding spheres of consecutive points overlap, and a plain step
    /// from the last safe point, with `ω = 1` from then on, when they do
    /// not. The renderer's `march::RELAXATION` is ω.
    Relaxed,
}

impl MarchMode {
    /// Every mode, in the order benchmarks list them.
    pub const ALL: [MarchMode; 2] = [MarchMode::Hart, MarchMode::Relaxed];

    /// A short lowercase name (`hart`, `relaxed`), as `--march` spells it.
    pub fn name(self) -> &'static str {
        match self {
            MarchMode::Hart => "hart",
            MarchMode::Relaxed => "relaxed",
        }
    }
}

/// Which evaluator the marcher uses for distances, and how primary rays
/// are traced. Every engine gives the same image up to the refinement
/// tolerance (the engines tests check the hit masks and depths).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Engine {
    /// The reference interpreter of the shape tree ([`Shape::distance`]),
    /// one ray at a time. The oracle.
    Reference,
    /// The compiled register program ([`spheretrace_core::program`]),
    /// compiled once per render, one ray at a time.
    Program,
    /// The compiled programs on packets of eight primary rays with SIMD
    /// evaluation and per-tile pruning of the objects
    /// (the renderer's `packet` module); shadows, ambient occlusion and reflections use
    /// the programs one ray at a time. The fastest, and the default.
    #[default]
    Packet,
}

impl Engine {
    /// Every engine, in the order benchmarks list them.
    pub const ALL: [Engine; 3] = [Engine::Reference, Engine::Program, Engine::Packet];

    /// A short lowercase name (`reference`, `program`, `packet`).
    pub fn name(self) -> &'static str {
        match self {
            Engine::Reference => "reference",
            Engine::Program => "program",
            Engine::Packet => "packet",
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_steps: 256,
            max_distance: 100.0,
            epsilon: Epsilon::PixelFootprint { factor: 0.5, min: 1e-4 },
            normal: NormalMethod::Central { delta: 1e-3 },
            shadows: ShadowMode::SoftImproved,
            shadow_steps: 128,
            ao: Some(AmbientOcclusion { samples: 5, step: 0.08, strength: 1.0 }),
            fog: None,
            background: Background::Sky { horizon: Vec3::new(0.75, 0.82, 0.9), zenith: Vec3::new(0.25, 0.45, 0.8) },
            ambient: Vec3::splat(0.15),
            max_bounces: 2,
            engine: Engine::default(),
            march: MarchMode::default(),
            pruning: true,
        }
    }
}

/// Everything needed to render an image, apart from the image size.
#[derive(Clone, Debug)]
pub struct Scene {
    pub shape: Shape,
    pub camera: Camera,
    pub lights: Vec<Light>,
    pub settings: Settings,
}
