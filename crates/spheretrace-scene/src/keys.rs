//! The keys of the option maps (`camera(#{..})`, `light(#{..})`,
//! `settings(#{..})`, `material(#{..})`, …), declared once: they drive the
//! validation (unknown keys are errors that list the valid ones) and the
//! tables in `docs/scenes.md`. Defaults that the code has are read from
//! it ([`Settings::default`], [`Camera::default`], [`Material::DEFAULT`],
//! the constants of [`crate::scene_fns`]), so the docs cannot drift from
//! what a script gets.

use glam::Vec3;
use rhai::{Dynamic, Map};
use spheretrace_core::Material;
use spheretrace_render::{
    AmbientOcclusion, Background, Camera, Epsilon, NormalMethod, Projection, Settings, ShadowMode,
};

use crate::error::HostError;
use crate::scene_fns::{DEFAULT_FALLOFF, DEFAULT_FOG, DEFAULT_LIGHT_COLOR, DEFAULT_LIGHT_INTENSITY, DEFAULT_SOFTNESS};
use crate::value;

/// One key of an option map.
#[derive(Clone, Copy, Debug)]
pub struct KeySpec {
    pub name: &'static str,
    /// Type as scripts write it (`vec3`, `float`, `int`, `bool`, `string`,
    /// `colour`, or an alternative such as `vec3 | map`).
    pub ty: &'static str,
    /// The default, for the docs.
    pub default: DefaultValue,
    pub doc: &'static str,
}

/// A key's default as the docs show it.
#[derive(Clone, Copy, Debug)]
pub enum DefaultValue {
    /// Words, where the default is a rule rather than a value ("required").
    Text(&'static str),
    /// Read from the code that applies it.
    Code(fn() -> String),
}

impl DefaultValue {
    pub fn text(&self) -> String {
        match self {
            DefaultValue::Text(t) => (*t).to_string(),
            DefaultValue::Code(f) => f(),
        }
    }
}

/// The keys accepted by one map argument.
#[derive(Clone, Copy, Debug)]
pub struct MapSpec {
    /// Where the map goes, for messages and docs: `camera`, `settings.fog`.
    pub context: &'static str,
    pub keys: &'static [KeySpec],
}

/// A key whose default is words.
const fn k(name: &'static str, ty: &'static str, default: &'static str, doc: &'static str) -> KeySpec {
    KeySpec { name, ty, default: DefaultValue::Text(default), doc }
}

/// A key whose default is read from the code.
const fn kc(name: &'static str, ty: &'static str, default: fn() -> String, doc: &'static str) -> KeySpec {
    KeySpec { name, ty, default: DefaultValue::Code(default), doc }
}

/// `[x, y, z]` as scripts write it.
pub fn vec3_text(v: Vec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

fn settings() -> Settings {
    Settings::default()
}

fn sky() -> (Vec3, Vec3) {
    match settings().background {
        Background::Sky { horizon, zenith } => (horizon, zenith),
        Background::Solid(c) => (c, c),
    }
}

fn epsilon() -> (f32, f32) {
    match settings().epsilon {
        Epsilon::PixelFootprint { factor, min } => (factor, min),
        Epsilon::Absolute(x) => (1.0, x),
    }
}

/// The `(method, delta)` of the default normal estimation.
pub fn default_normal() -> (&'static str, f32) {
    match settings().normal {
        NormalMethod::Central { delta } => ("central", delta),
        NormalMethod::Tetrahedron { delta } => ("tetrahedron", delta),
    }
}

/// The AO that `ao: true` and a partial `ao` map start from.
pub fn default_ao() -> AmbientOcclusion {
    settings().ao.unwrap_or(AmbientOcclusion { samples: 5, step: 0.08, strength: 1.0 })
}

/// The script names of the shadow modes, the one list that parsing and
/// the docs read.
pub const SHADOW_NAMES: [(&str, ShadowMode); 4] = [
    ("none", ShadowMode::None),
    ("hard", ShadowMode::Hard),
    ("soft", ShadowMode::SoftImproved),
    ("soft_classic", ShadowMode::SoftClassic),
];

fn shadow_name(mode: ShadowMode) -> &'static str {
    SHADOW_NAMES.iter().find(|(_, m)| *m == mode).map_or("?", |(n, _)| n)
}

/// The default perspective field of view, in degrees.
pub fn default_fov() -> f32 {
    match Camera::default().projection {
        Projection::Perspective { fov_degrees } => fov_degrees,
        Projection::Orthographic { .. } => 45.0,
    }
}

pub static CAMERA: MapSpec = MapSpec {
    context: "camera",
    keys: &[
        kc("eye", "vec3", || vec3_text(Camera::default().eye), "where the camera is"),
        kc("target", "vec3", || vec3_text(Camera::default().target), "the point it looks at"),
        kc("up", "vec3", || vec3_text(Camera::default().up), "the up direction (must not be parallel to target - eye)"),
        kc(
            "fov",
            "float",
            || default_fov().to_string(),
            "vertical field of view in degrees, 0 < fov < 180 (perspective)",
        ),
        k("ortho", "bool", "false", "orthographic (parallel) projection"),
        k(
            "height",
            "float",
            "the perspective view's height at the target",
            "world-space height of an orthographic view; implies `ortho`",
        ),
    ],
};

/// The keys that point lights and suns share.
const LIGHT_COLOR: KeySpec =
    kc("color", "colour", || vec3_text(DEFAULT_LIGHT_COLOR), "linear RGB (or one number for grey)");
const LIGHT_INTENSITY: KeySpec =
    kc("intensity", "float", || DEFAULT_LIGHT_INTENSITY.to_string(), "multiplies the colour, >= 0");

/// The softness key, whose meaning each kind of light words for itself.
const fn softness(doc: &'static str) -> KeySpec {
    kc("softness", "float", || DEFAULT_SOFTNESS.to_string(), doc)
}

pub static LIGHT: MapSpec = MapSpec {
    context: "light",
    keys: &[
        k("position", "vec3", "required", "where the point light is"),
        LIGHT_COLOR,
        LIGHT_INTENSITY,
        softness("shadow softness: tangent of the light's angular radius; 0 gives hard shadows"),
        kc("falloff", "bool", || DEFAULT_FALLOFF.to_string(), "inverse-square falloff with distance"),
    ],
};

pub static SUN: MapSpec = MapSpec {
    context: "sun",
    keys: &[
        k("direction", "vec3", "required", "the direction the light travels, from the sun toward the scene"),
        LIGHT_COLOR,
        LIGHT_INTENSITY,
        softness("shadow softness: tangent of the sun's angular radius; 0 gives hard shadows"),
    ],
};

pub static SETTINGS: MapSpec = MapSpec {
    context: "settings",
    keys: &[
        kc(
            "background",
            "colour | map",
            || match settings().background {
                Background::Sky { horizon, zenith } => {
                    format!("sky, horizon {}, zenith {}", vec3_text(horizon), vec3_text(zenith))
                }
                Background::Solid(c) => vec3_text(c),
            },
            "a solid colour `[r, g, b]`, or a sky gradient `#{ horizon: [..], zenith: [..] }`",
        ),
        kc("max_steps", "int", || settings().max_steps.to_string(), "most sphere-tracing steps per ray"),
        kc("max_distance", "float", || settings().max_distance.to_string(), "rays stop after this distance"),
        kc(
            "epsilon",
            "float | map",
            || match settings().epsilon {
                Epsilon::PixelFootprint { factor, min } => format!("#{{ footprint: {factor}, min: {min} }}"),
                Epsilon::Absolute(x) => x.to_string(),
            },
            "surface-hit threshold: a fixed distance, or `#{ footprint, min }` to follow the pixel footprint",
        ),
        kc(
            "normal",
            "string | map",
            || format!("\"{}\", delta {}", default_normal().0, default_normal().1),
            "normal estimation: \"central\" or \"tetrahedron\", or `#{ method, delta }`",
        ),
        kc("shadows", "string", || format!("\"{}\"", shadow_name(settings().shadows)), "\"none\", \"hard\", \"soft\" (improved penumbra) or \"soft_classic\""),
        kc("shadow_steps", "int", || settings().shadow_steps.to_string(), "most steps of each shadow ray"),
        kc(
            "ao",
            "bool | map",
            || match settings().ao {
                Some(a) => format!("#{{ samples: {}, step: {}, strength: {} }}", a.samples, a.step, a.strength),
                None => "false".into(),
            },
            "ambient occlusion: false, true (defaults) or `#{ samples, step, strength }`",
        ),
        kc(
            "fog",
            "bool | map",
            || match settings().fog {
                Some(f) => format!("#{{ color: {}, density: {} }}", vec3_text(f.color), f.density),
                None => "false".into(),
            }, "exponential fog: false or `#{ color, density }`"),
        kc("ambient", "colour", || vec3_text(settings().ambient), "ambient light (linear RGB, or one number for grey)"),
        kc("max_bounces", "int", || settings().max_bounces.to_string(), "mirror-reflection bounces for reflective materials (0..=16)"),
        kc(
            "engine",
            "string",
            || format!("\"{}\"", settings().engine.name()),
            "evaluator: \"reference\" (tree interpreter), \"program\" (compiled) or \"packet\" (compiled, SIMD packets of primary rays, per-tile pruning); same image",
        ),
        kc(
            "march",
            "string",
            || format!("\"{}\"", settings().march.name()),
            "stepping: \"hart\" (plain sphere tracing) or \"relaxed\" (over-relaxed, Keinert et al. 2014)",
        ),
        kc(
            "pruning",
            "bool",
            || settings().pruning.to_string(),
            "evaluate only the objects near each step (true); false evaluates the whole tree every step, a baseline; same image",
        ),
    ],
};

pub static SKY: MapSpec = MapSpec {
    context: "settings.background",
    keys: &[
        kc("horizon", "colour", || vec3_text(sky().0), "colour at and below the horizon"),
        kc("zenith", "colour", || vec3_text(sky().1), "colour straight up"),
    ],
};

pub static EPSILON: MapSpec = MapSpec {
    context: "settings.epsilon",
    keys: &[
        kc("footprint", "float", || epsilon().0.to_string(), "ε = max(min, t · pixel angle · footprint)"),
        kc("min", "float", || epsilon().1.to_string(), "smallest ε"),
    ],
};

pub static NORMAL: MapSpec = MapSpec {
    context: "settings.normal",
    keys: &[
        kc(
            "method",
            "string",
            || format!("\"{}\"", default_normal().0),
            "\"central\" (6 evaluations) or \"tetrahedron\" (4)",
        ),
        kc("delta", "float", || default_normal().1.to_string(), "finite-difference step"),
    ],
};

pub static AO: MapSpec = MapSpec {
    context: "settings.ao",
    keys: &[
        kc("samples", "int", || default_ao().samples.to_string(), "samples along the normal"),
        kc("step", "float", || default_ao().step.to_string(), "distance between samples"),
        kc("strength", "float", || default_ao().strength.to_string(), "0 disables"),
    ],
};

pub static FOG: MapSpec = MapSpec {
    context: "settings.fog",
    keys: &[
        kc("color", "colour", || vec3_text(DEFAULT_FOG.color), "fog colour"),
        kc("density", "float", || DEFAULT_FOG.density.to_string(), "mix(colour, fog, 1 - exp(-density · t))"),
    ],
};

pub static MATERIAL: MapSpec = MapSpec {
    context: "material",
    keys: &[
        kc("color", "colour", || vec3_text(Material::DEFAULT.color), "albedo, linear RGB in 0..1"),
        kc("ambient", "float", || Material::DEFAULT.ambient.to_string(), "multiplies the ambient light"),
        kc("diffuse", "float", || Material::DEFAULT.diffuse.to_string(), "Lambert factor"),
        kc("specular", "float", || Material::DEFAULT.specular.to_string(), "Blinn-Phong factor"),
        kc("shininess", "float", || Material::DEFAULT.shininess.to_string(), "Blinn-Phong exponent, > 0"),
        kc("reflectivity", "float", || Material::DEFAULT.reflectivity.to_string(), "mirror reflection in 0..1"),
    ],
};

/// Every map spec, in documentation order.
#[cfg(test)]
pub fn all() -> [&'static MapSpec; 10] {
    [&CAMERA, &LIGHT, &SUN, &SETTINGS, &SKY, &EPSILON, &NORMAL, &AO, &FOG, &MATERIAL]
}

/// Reads a map against its spec. Construction rejects unknown keys.
pub struct MapReader<'a> {
    spec: &'static MapSpec,
    map: &'a Map,
}

impl<'a> MapReader<'a> {
    pub fn new(spec: &'static MapSpec, map: &'a Map) -> Result<MapReader<'a>, HostError> {
        for key in map.keys() {
            let key = key.as_str();
            if !spec.keys.iter().any(|k| k.name == key) {
                let names: Vec<&str> = spec.keys.iter().map(|k| k.name).collect();
                let hint = match crate::suggest::closest(key, names.iter().copied()) {
                    Some(s) => format!("; did you mean `{s}`?"),
                    None => String::new(),
                };
                return Err(HostError::value(format!(
                    "unknown key `{key}` in {}{hint} (valid keys: {})",
                    spec.context,
                    names.join(", ")
                )));
            }
        }
        Ok(MapReader { spec, map })
    }

    /// The raw value of `key`, if given.
    pub fn get(&self, key: &str) -> Option<&'a Dynamic> {
        debug_assert!(self.spec.keys.iter().any(|k| k.name == key), "key {key} not declared in {}", self.spec.context);
        self.map.get(key)
    }

    pub fn err(&self, key: &str, problem: impl std::fmt::Display) -> HostError {
        HostError::value(format!("{}: `{key}` {problem}", self.spec.context))
    }

    fn conv<T>(&self, key: &str, f: impl Fn(&Dynamic) -> Result<T, String>) -> Result<Option<T>, HostError> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => f(v).map(Some).map_err(|m| self.err(key, m)),
        }
    }

    pub fn float(&self, key: &str) -> Result<Option<f32>, HostError> {
        self.conv(key, value::to_f32)
    }

    /// A float that must be `>= 0`.
    pub fn nonneg(&self, key: &str) -> Result<Option<f32>, HostError> {
        match self.float(key)? {
            Some(x) if x < 0.0 => Err(self.err(key, format!("must be >= 0, got {x}"))),
            v => Ok(v),
        }
    }

    /// A float that must be `> 0`.
    pub fn positive(&self, key: &str) -> Result<Option<f32>, HostError> {
        match self.float(key)? {
            Some(x) if x <= 0.0 => Err(self.err(key, format!("must be > 0, got {x}"))),
            v => Ok(v),
        }
    }

    pub fn int(&self, key: &str, min: i64, max: i64) -> Result<Option<i64>, HostError> {
        match self.conv(key, value::to_int)? {
            Some(x) if x < min || x > max => Err(self.err(key, format!("must be in {min}..={max}, got {x}"))),
            v => Ok(v),
        }
    }

    pub fn bool(&self, key: &str) -> Result<Option<bool>, HostError> {
        self.conv(key, value::to_bool)
    }

    pub fn string(&self, key: &str) -> Result<Option<String>, HostError> {
        self.conv(key, value::to_string)
    }

    pub fn vec3(&self, key: &str) -> Result<Option<Vec3>, HostError> {
        self.conv(key, value::to_vec3)
    }

    pub fn color(&self, key: &str) -> Result<Option<Vec3>, HostError> {
        self.conv(key, value::to_color)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_and_material_defaults_are_read_from_the_code() {
        for spec in [&SETTINGS, &SKY, &EPSILON, &NORMAL, &AO, &FOG, &MATERIAL] {
            for k in spec.keys {
                assert!(
                    matches!(k.default, DefaultValue::Code(_)),
                    "{}: `{}` has a default written as text",
                    spec.context,
                    k.name
                );
            }
        }
        let max_steps = SETTINGS.keys.iter().find(|k| k.name == "max_steps").unwrap();
        assert_eq!(max_steps.default.text(), Settings::default().max_steps.to_string());
    }

    #[test]
    fn key_names_are_unique_per_map() {
        for spec in super::all() {
            for (i, k) in spec.keys.iter().enumerate() {
                assert!(spec.keys[..i].iter().all(|j| j.name != k.name), "{}: {}", spec.context, k.name);
            }
        }
    }
}
