//! The keys of the option maps (`camera(#{..})`, `light(#{..})`,
//! `settings(#{..})`, `material(#{..})`, …), declared once: they drive the
//! validation (unknown keys are errors that list the valid ones) and the
//! tables in `docs/scenes.md`.

use glam::Vec3;
use rhai::{Dynamic, Map};

use crate::error::HostError;
use crate::value;

/// One key of an option map.
#[derive(Clone, Copy, Debug)]
pub struct KeySpec {
    pub name: &'static str,
    /// Type as scripts write it (`vec3`, `float`, `int`, `bool`, `string`,
    /// `colour`, or an alternative such as `vec3 | map`).
    pub ty: &'static str,
    /// The default, as text for the docs.
    pub default: &'static str,
    pub doc: &'static str,
}

/// The keys accepted by one map argument.
#[derive(Clone, Copy, Debug)]
pub struct MapSpec {
    /// Where the map goes, for messages and docs: `camera`, `settings.fog`.
    pub context: &'static str,
    pub keys: &'static [KeySpec],
}

const fn k(name: &'static str, ty: &'static str, default: &'static str, doc: &'static str) -> KeySpec {
    KeySpec { name, ty, default, doc }
}

pub static CAMERA: MapSpec = MapSpec {
    context: "camera",
    keys: &[
        k("eye", "vec3", "[0, 0, 5]", "where the camera is"),
        k("target", "vec3", "[0, 0, 0]", "the point it looks at"),
        k("up", "vec3", "[0, 1, 0]", "the up direction (must not be parallel to target - eye)"),
        k("fov", "float", "45", "vertical field of view in degrees, 0 < fov < 180 (perspective)"),
        k("ortho", "bool", "false", "orthographic (parallel) projection"),
        k(
            "height",
            "float",
            "the perspective view's height at the target",
            "world-space height of an orthographic view; implies `ortho`",
        ),
    ],
};

pub static LIGHT: MapSpec = MapSpec {
    context: "light",
    keys: &[
        k("position", "vec3", "required", "where the point light is"),
        k("color", "colour", "[1, 1, 1]", "linear RGB (or one number for grey)"),
        k("intensity", "float", "1", "multiplies the colour, >= 0"),
        k("softness", "float", "0.05", "shadow softness: tangent of the light's angular radius; 0 gives hard shadows"),
        k("falloff", "bool", "false", "inverse-square falloff with distance"),
    ],
};

pub static SUN: MapSpec = MapSpec {
    context: "sun",
    keys: &[
        k("direction", "vec3", "required", "the direction the light travels, from the sun toward the scene"),
        k("color", "colour", "[1, 1, 1]", "linear RGB (or one number for grey)"),
        k("intensity", "float", "1", "multiplies the colour, >= 0"),
        k("softness", "float", "0.05", "shadow softness: tangent of the sun's angular radius; 0 gives hard shadows"),
    ],
};

pub static SETTINGS: MapSpec = MapSpec {
    context: "settings",
    keys: &[
        k(
            "background",
            "colour | map",
            "sky, horizon [0.75, 0.82, 0.9], zenith [0.25, 0.45, 0.8]",
            "a solid colour `[r, g, b]`, or a sky gradient `#{ horizon: [..], zenith: [..] }`",
        ),
        k("max_steps", "int", "256", "most sphere-tracing steps per ray"),
        k("max_distance", "float", "100", "rays stop after this distance"),
        k(
            "epsilon",
            "float | map",
            "#{ footprint: 0.5, min: 0.0001 }",
            "surface-hit threshold: a fixed distance, or `#{ footprint, min }` to follow the pixel footprint",
        ),
        k(
            "normal",
            "string | map",
            "\"central\", delta 0.001",
            "normal estimation: \"central\" or \"tetrahedron\", or `#{ method, delta }`",
        ),
        k("shadows", "string", "\"soft\"", "\"none\", \"hard\", \"soft\" (improved penumbra) or \"soft_classic\""),
        k("shadow_steps", "int", "128", "most steps of each shadow ray"),
        k(
            "ao",
            "bool | map",
            "#{ samples: 5, step: 0.08, strength: 1 }",
            "ambient occlusion: false, true (defaults) or `#{ samples, step, strength }`",
        ),
        k("fog", "bool | map", "false", "exponential fog: false or `#{ color, density }`"),
        k("ambient", "colour", "[0.15, 0.15, 0.15]", "ambient light (linear RGB, or one number for grey)"),
        k("max_bounces", "int", "2", "mirror-reflection bounces for reflective materials (0..=16)"),
        k(
            "engine",
            "string",
            "\"packet\"",
            "evaluator: \"reference\" (tree interpreter), \"program\" (compiled) or \"packet\" (compiled, SIMD packets of primary rays, per-tile pruning); same image",
        ),
        k(
            "march",
            "string",
            "\"hart\"",
            "stepping: \"hart\" (plain sphere tracing) or \"relaxed\" (over-relaxed, Keinert et al. 2014)",
        ),
        k(
            "pruning",
            "bool",
            "true",
            "evaluate only the objects near each step (true); false evaluates the whole tree every step, a baseline; same image",
        ),
    ],
};

pub static SKY: MapSpec = MapSpec {
    context: "settings.background",
    keys: &[
        k("horizon", "colour", "[0.75, 0.82, 0.9]", "colour at and below the horizon"),
        k("zenith", "colour", "[0.25, 0.45, 0.8]", "colour straight up"),
    ],
};

pub static EPSILON: MapSpec = MapSpec {
    context: "settings.epsilon",
    keys: &[
        k("footprint", "float", "0.5", "ε = max(min, t · pixel angle · footprint)"),
        k("min", "float", "0.0001", "smallest ε"),
    ],
};

pub static NORMAL: MapSpec = MapSpec {
    context: "settings.normal",
    keys: &[
        k("method", "string", "\"central\"", "\"central\" (6 evaluations) or \"tetrahedron\" (4)"),
        k("delta", "float", "0.001", "finite-difference step"),
    ],
};

pub static AO: MapSpec = MapSpec {
    context: "settings.ao",
    keys: &[
        k("samples", "int", "5", "samples along the normal"),
        k("step", "float", "0.08", "distance between samples"),
        k("strength", "float", "1", "0 disables"),
    ],
};

pub static FOG: MapSpec = MapSpec {
    context: "settings.fog",
    keys: &[
        k("color", "colour", "[0.75, 0.82, 0.9]", "fog colour"),
        k("density", "float", "0.05", "mix(colour, fog, 1 - exp(-density · t))"),
    ],
};

pub static MATERIAL: MapSpec = MapSpec {
    context: "material",
    keys: &[
        k("color", "colour", "[0.8, 0.8, 0.8]", "albedo, linear RGB in 0..1"),
        k("ambient", "float", "1", "multiplies the ambient light"),
        k("diffuse", "float", "1", "Lambert factor"),
        k("specular", "float", "0.3", "Blinn-Phong factor"),
        k("shininess", "float", "32", "Blinn-Phong exponent, > 0"),
        k("reflectivity", "float", "0", "mirror reflection in 0..1"),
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
    #[test]
    fn key_names_are_unique_per_map() {
        for spec in super::all() {
            for (i, k) in spec.keys.iter().enumerate() {
                assert!(spec.keys[..i].iter().all(|j| j.name != k.name), "{}: {}", spec.context, k.name);
            }
        }
    }
}
