//! The scene functions: `camera`, `light`, `sun`, `settings` and `param`,
//! and the option maps they (and `material`) read.

use glam::Vec3;
use rhai::{Dynamic, Map};
use spheretrace_core::Material;
use spheretrace_render::{
    AmbientOcclusion, Background, Camera, Engine, Epsilon, Fog, Light, MarchMode, NormalMethod, Projection, Settings,
};

use crate::error::{ErrorKind, HostError};
use crate::keys::{self, MapReader};
use crate::registry::{check_unit_color, Builder, Call, Ty};
use crate::value::{self, describe};
use crate::ParamInfo;

/// Default softness of lights and suns: a mildly soft shadow.
pub const DEFAULT_SOFTNESS: f32 = 0.05;
/// Default colour and intensity of `light` and `sun`.
pub const DEFAULT_LIGHT_COLOR: Vec3 = Vec3::ONE;
pub const DEFAULT_LIGHT_INTENSITY: f32 = 1.0;
/// Whether a point light falls off with distance unless told.
pub const DEFAULT_FALLOFF: bool = false;
/// What a `fog` map's missing keys take.
pub const DEFAULT_FOG: Fog = Fog { color: Vec3::new(0.75, 0.82, 0.9), density: 0.05 };

/// The lights of a scene that sets none: a warm key sun from the upper
/// left and a cool point fill from the right (as the built-in scenes).
pub fn default_lights() -> Vec<Light> {
    vec![
        Light::Directional {
            direction: Vec3::new(-0.55, -1.0, -0.45),
            color: Vec3::new(1.0, 0.92, 0.8),
            intensity: 1.1,
            softness: DEFAULT_SOFTNESS,
        },
        Light::Point {
            position: Vec3::new(6.0, 4.0, 6.0),
            color: Vec3::new(0.55, 0.7, 1.0),
            intensity: 0.35,
            softness: 0.08,
            falloff: false,
        },
    ]
}

pub(crate) fn declare(b: &mut Builder) {
    let opts = ("options", Ty::Map, "the keys below");
    b.scene(
        "camera",
        &[opts],
        "()",
        "Sets the camera (once per scene). Without a call the camera is at [0, 0, 5] looking at the origin.",
        |c| {
            let m = c.map(0)?;
            let cam = camera(&m)?;
            let mut st = c.state();
            if st.camera.is_some() {
                return Err(HostError::value("camera() is called twice; a scene has one camera"));
            }
            st.camera = Some(cam);
            Ok(Dynamic::UNIT)
        },
    );
    b.scene(
        "light",
        &[opts],
        "()",
        "Adds a point light. Any number of lights and suns may be added; a scene with none gets a key sun and a fill light.",
        |c| {
            let m = c.map(0)?;
            let l = light(&m)?;
            push_light(c, l)
        },
    );
    b.scene("sun", &[opts], "()", "Adds a directional light (the sun), shining along `direction`.", |c| {
        let m = c.map(0)?;
        let l = sun(&m)?;
        push_light(c, l)
    });
    b.scene(
        "settings",
        &[opts],
        "()",
        "Sets marching and shading settings. May be called several times; each call changes only the keys it names.",
        |c| {
            let m = c.map(0)?;
            let mut st = c.state();
            let s = settings(&m, st.settings)?;
            st.settings = s;
            Ok(Dynamic::UNIT)
        },
    );
    b.scene(
        "param",
        &[
            ("name", Ty::Str, "the parameter's name, as in `--set name=value`"),
            (
                "default",
                Ty::Any,
                "the value without `--set`; its type (int, float, bool, string, vector) is the parameter's",
            ),
        ],
        "the default's type",
        "Reads a parameter given on the command line with `--set name=value`, parsed to the default's type.",
        param,
    );
}

const MAX_LIGHTS: usize = 64;

fn push_light(c: &mut Call, l: Light) -> Result<Dynamic, HostError> {
    let mut st = c.state();
    if st.lights.len() >= MAX_LIGHTS {
        return Err(HostError::new(ErrorKind::Limit, format!("more than {MAX_LIGHTS} lights")));
    }
    st.lights.push(l);
    Ok(Dynamic::UNIT)
}

fn camera(m: &Map) -> Result<Camera, HostError> {
    let r = MapReader::new(&keys::CAMERA, m)?;
    let d = Camera::default();
    let eye = r.vec3("eye")?.unwrap_or(d.eye);
    let target = r.vec3("target")?.unwrap_or(d.target);
    let up = r.vec3("up")?.unwrap_or(d.up);
    let forward = target - eye;
    if !forward.is_finite() {
        return Err(HostError::value("camera: `eye` and `target` are too far apart: target - eye overflows f32"));
    }
    if forward.abs().max_element() < 1e-6 {
        return Err(HostError::value("camera: `eye` and `target` must differ"));
    }
    let dir = spheretrace_render::camera::direction(eye, target).expect("finite and nonzero");
    if dir.cross(up).length() < 1e-6 {
        return Err(r.err("up", "must not be zero or parallel to the view direction (target - eye)"));
    }
    let fov = r.float("fov")?;
    let height = r.positive("height")?;
    let ortho = r.bool("ortho")?.unwrap_or(height.is_some());
    let default_fov = keys::default_fov();
    let projection = if ortho {
        if fov.is_some() {
            return Err(r.err("fov", "has no effect on an orthographic camera; give `height` instead"));
        }
        // The height that frames the target as the default perspective would.
        let h = height.unwrap_or(2.0 * forward.length() * (0.5 * default_fov).to_radians().tan());
        Projection::Orthographic { height: h }
    } else {
        if height.is_some() {
            return Err(r.err("height", "needs `ortho: true` (or leave `ortho` out)"));
        }
        let fov = fov.unwrap_or(default_fov);
        if !(fov > 0.0 && fov < 180.0) {
            return Err(r.err("fov", format!("must be between 0 and 180 degrees, got {fov}")));
        }
        Projection::Perspective { fov_degrees: fov }
    };
    Ok(Camera { eye, target, up, projection })
}

fn light(m: &Map) -> Result<Light, HostError> {
    let r = MapReader::new(&keys::LIGHT, m)?;
    let position = r.vec3("position")?.ok_or_else(|| r.err("position", "is required"))?;
    Ok(Light::Point {
        position,
        color: r.color("color")?.unwrap_or(DEFAULT_LIGHT_COLOR),
        intensity: r.nonneg("intensity")?.unwrap_or(DEFAULT_LIGHT_INTENSITY),
        softness: r.nonneg("softness")?.unwrap_or(DEFAULT_SOFTNESS),
        falloff: r.bool("falloff")?.unwrap_or(DEFAULT_FALLOFF),
    })
}

fn sun(m: &Map) -> Result<Light, HostError> {
    let r = MapReader::new(&keys::SUN, m)?;
    let direction = r.vec3("direction")?.ok_or_else(|| r.err("direction", "is required"))?;
    if direction.length_squared() == 0.0 {
        return Err(r.err("direction", "must not be the zero vector"));
    }
    Ok(Light::Directional {
        direction: direction.normalize(),
        color: r.color("color")?.unwrap_or(DEFAULT_LIGHT_COLOR),
        intensity: r.nonneg("intensity")?.unwrap_or(DEFAULT_LIGHT_INTENSITY),
        softness: r.nonneg("softness")?.unwrap_or(DEFAULT_SOFTNESS),
    })
}

/// Reads a nested map value of `key`, or reports what it is instead.
fn with_map<T>(
    r: &MapReader,
    key: &str,
    v: &Dynamic,
    spec: &'static keys::MapSpec,
    expected: &str,
    f: impl FnOnce(&MapReader) -> Result<T, HostError>,
) -> Result<T, HostError> {
    match v.as_map_ref() {
        Ok(m) => {
            let sub = MapReader::new(spec, &m)?;
            f(&sub)
        }
        Err(_) => Err(r.err(key, format!("must be {expected}, got {}", describe(v)))),
    }
}

fn settings(m: &Map, mut s: Settings) -> Result<Settings, HostError> {
    let r = MapReader::new(&keys::SETTINGS, m)?;
    if let Some(v) = r.get("background") {
        s.background = if v.is_map() {
            with_map(&r, "background", v, &keys::SKY, "a colour or a sky map", |sky| {
                let d = match Settings::default().background {
                    Background::Sky { horizon, zenith } => (horizon, zenith),
                    Background::Solid(c) => (c, c),
                };
                Ok(Background::Sky {
                    horizon: sky.color("horizon")?.unwrap_or(d.0),
                    zenith: sky.color("zenith")?.unwrap_or(d.1),
                })
            })?
        } else {
            Background::Solid(
                value::to_color(v)
                    .map_err(|e| r.err("background", format!("{e}, or a sky map #{{ horizon, zenith }}")))?,
            )
        };
    }
    if let Some(n) = r.int("max_steps", 1, 100_000)? {
        s.max_steps = n as u32;
    }
    if let Some(d) = r.positive("max_distance")? {
        s.max_distance = d;
    }
    if let Some(v) = r.get("epsilon") {
        s.epsilon = if v.is_map() {
            with_map(&r, "epsilon", v, &keys::EPSILON, "a number or a map", |e| {
                let (df, dm) = match Settings::default().epsilon {
                    Epsilon::PixelFootprint { factor, min } => (factor, min),
                    Epsilon::Absolute(x) => (1.0, x),
                };
                Ok(Epsilon::PixelFootprint {
                    factor: e.positive("footprint")?.unwrap_or(df),
                    min: e.positive("min")?.unwrap_or(dm),
                })
            })?
        } else {
            let x = value::to_f32(v).map_err(|e| r.err("epsilon", format!("{e}, or a map #{{ footprint, min }}")))?;
            if x <= 0.0 {
                return Err(r.err("epsilon", format!("must be > 0, got {x}")));
            }
            Epsilon::Absolute(x)
        };
    }
    if let Some(v) = r.get("normal") {
        let default_delta = match s.normal {
            NormalMethod::Central { delta } | NormalMethod::Tetrahedron { delta } => delta,
        };
        let (method, delta) = if v.is_map() {
            with_map(&r, "normal", v, &keys::NORMAL, "a string or a map", |n| {
                Ok((
                    n.string("method")?.unwrap_or_else(|| "central".into()),
                    n.positive("delta")?.unwrap_or(default_delta),
                ))
            })?
        } else {
            let m = value::to_string(v).map_err(|e| r.err("normal", format!("{e}, or a map #{{ method, delta }}")))?;
            (m, default_delta)
        };
        s.normal = match method.as_str() {
            "central" => NormalMethod::Central { delta },
            "tetrahedron" => NormalMethod::Tetrahedron { delta },
            other => return Err(r.err("normal", format!("must be \"central\" or \"tetrahedron\", got \"{other}\""))),
        };
    }
    if let Some(mode) = r.string("shadows")? {
        s.shadows = match keys::SHADOW_NAMES.iter().find(|(n, _)| *n == mode) {
            Some((_, m)) => *m,
            None => {
                let names: Vec<String> = keys::SHADOW_NAMES.iter().map(|(n, _)| format!("\"{n}\"")).collect();
                let (last, rest) = names.split_last().expect("four modes");
                return Err(r.err("shadows", format!("must be {} or {last}, got \"{mode}\"", rest.join(", "))));
            }
        };
    }
    if let Some(n) = r.int("shadow_steps", 1, 100_000)? {
        s.shadow_steps = n as u32;
    }
    if let Some(v) = r.get("ao") {
        let default_ao = keys::default_ao();
        s.ao = if let Ok(on) = v.as_bool() {
            on.then_some(default_ao)
        } else {
            Some(with_map(&r, "ao", v, &keys::AO, "true, false or a map", |a| {
                Ok(AmbientOcclusion {
                    samples: a.int("samples", 1, 64)?.map_or(default_ao.samples, |n| n as u32),
                    step: a.positive("step")?.unwrap_or(default_ao.step),
                    strength: a.nonneg("strength")?.unwrap_or(default_ao.strength),
                })
            })?)
        };
    }
    if let Some(v) = r.get("fog") {
        s.fog = match v.as_bool() {
            Ok(false) => None,
            Ok(true) => return Err(r.err("fog", "must be false or a map #{ color, density }")),
            Err(_) => Some(with_map(&r, "fog", v, &keys::FOG, "false or a map", |f| {
                Ok(Fog {
                    color: f.color("color")?.unwrap_or(DEFAULT_FOG.color),
                    density: f.nonneg("density")?.unwrap_or(DEFAULT_FOG.density),
                })
            })?),
        };
    }
    if let Some(a) = r.color("ambient")? {
        s.ambient = a;
    }
    if let Some(n) = r.int("max_bounces", 0, 16)? {
        s.max_bounces = n as u32;
    }
    if let Some(name) = r.string("engine")? {
        s.engine = match name.as_str() {
            "reference" => Engine::Reference,
            "program" => Engine::Program,
            "packet" => Engine::Packet,
            other => {
                return Err(
                    r.err("engine", format!("must be \"reference\", \"program\" or \"packet\", got \"{other}\""))
                )
            }
        };
    }
    if let Some(name) = r.string("march")? {
        s.march = match name.as_str() {
            "hart" => MarchMode::Hart,
            "relaxed" => MarchMode::Relaxed,
            other => return Err(r.err("march", format!("must be \"hart\" or \"relaxed\", got \"{other}\""))),
        };
    }
    if let Some(p) = r.bool("pruning")? {
        s.pruning = p;
    }
    Ok(s)
}

/// A material from `#{ color, ambient, diffuse, specular, shininess,
/// reflectivity }`, starting from [`Material::DEFAULT`].
pub(crate) fn material(m: &Map) -> Result<Material, HostError> {
    let r = MapReader::new(&keys::MATERIAL, m)?;
    let d = Material::DEFAULT;
    let color = match r.color("color")? {
        Some(c) => check_unit_color(c).map_err(|e| r.err("color", e))?,
        None => d.color,
    };
    let reflectivity = r.nonneg("reflectivity")?.unwrap_or(d.reflectivity);
    if reflectivity > 1.0 {
        return Err(r.err("reflectivity", format!("must be in 0..1, got {reflectivity}")));
    }
    Ok(Material {
        color,
        ambient: r.nonneg("ambient")?.unwrap_or(d.ambient),
        diffuse: r.nonneg("diffuse")?.unwrap_or(d.diffuse),
        specular: r.nonneg("specular")?.unwrap_or(d.specular),
        shininess: r.positive("shininess")?.unwrap_or(d.shininess),
        reflectivity,
    })
}

/// `param(name, default)`.
fn param(c: &mut Call) -> Result<Dynamic, HostError> {
    let name = c.string(0)?;
    let default = c.raw(1).clone();
    let kind = ParamKind::of(&default).ok_or_else(|| {
        c.type_err(1, format!("must be an int, float, bool, string or vector, got {}", describe(&default)))
    })?;
    let mut st = c.state();
    let given = st.given.iter().rev().find(|(n, _)| *n == name).map(|(_, v)| v.clone());
    let value = match &given {
        Some(text) => kind.parse(text, &default).map_err(|why| {
            HostError::new(ErrorKind::Param, format!("--set {name}={text}: {why} (the default is {})", show(&default)))
        })?,
        None => default.clone(),
    };
    if !st.read.iter().any(|p| p.name == name) {
        st.read.push(ParamInfo { name, default: show(&default), value: given });
    }
    Ok(value)
}

/// How a parameter's text is parsed, from its default.
enum ParamKind {
    Int,
    Float,
    Bool,
    Str,
    Vector(usize),
}

impl ParamKind {
    fn of(v: &Dynamic) -> Option<ParamKind> {
        if v.is_int() {
            Some(ParamKind::Int)
        } else if v.is_float() {
            Some(ParamKind::Float)
        } else if v.is_bool() {
            Some(ParamKind::Bool)
        } else if v.is_string() {
            Some(ParamKind::Str)
        } else if let Ok(a) = v.as_array_ref() {
            a.iter().all(|e| value::number(e).is_some()).then_some(ParamKind::Vector(a.len()))
        } else {
            None
        }
    }

    fn parse(&self, text: &str, _default: &Dynamic) -> Result<Dynamic, String> {
        let t = text.trim();
        match self {
            ParamKind::Int => t.parse::<i64>().map(Dynamic::from_int).map_err(|_| "expected an int".to_string()),
            ParamKind::Float => match t.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(Dynamic::from_float(x)),
                _ => Err("expected a number".to_string()),
            },
            ParamKind::Bool => match t {
                "true" | "yes" | "on" | "1" => Ok(Dynamic::TRUE),
                "false" | "no" | "off" | "0" => Ok(Dynamic::FALSE),
                _ => Err("expected true or false".to_string()),
            },
            ParamKind::Str => Ok(Dynamic::from(t.to_string())),
            ParamKind::Vector(n) => {
                let inner = t.strip_prefix('[').and_then(|s| s.strip_suffix(']')).unwrap_or(t);
                let parts: Vec<&str> =
                    if inner.trim().is_empty() { Vec::new() } else { inner.split(',').map(str::trim).collect() };
                let mut out = rhai::Array::new();
                for p in &parts {
                    match p.parse::<f64>() {
                        Ok(x) if x.is_finite() => out.push(Dynamic::from_float(x)),
                        _ => return Err(format!("expected {n} numbers separated by commas, like 1,2,3")),
                    }
                }
                if out.len() != *n {
                    return Err(format!("expected {n} numbers separated by commas, got {}", out.len()));
                }
                Ok(Dynamic::from_array(out))
            }
        }
    }
}

/// A value as a script would write it (for messages and `check`).
fn show(v: &Dynamic) -> String {
    if v.is_string() {
        format!("\"{v}\"")
    } else if let Ok(a) = v.as_array_ref() {
        let parts: Vec<String> = a.iter().map(show).collect();
        format!("[{}]", parts.join(", "))
    } else {
        v.to_string()
    }
}
