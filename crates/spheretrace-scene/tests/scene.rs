//! How camera, lights, settings and parameters map onto the renderer's
//! `Scene`.

use glam::Vec3;
use spheretrace_render::{
    AmbientOcclusion, Background, Camera, Engine, Epsilon, Fog, Light, MarchMode, NormalMethod, Projection, Settings,
    ShadowMode,
};
use spheretrace_scene::{default_lights, load_str, load_str_detailed, parse_set, ErrorKind, LoadOptions, ParamInfo};

fn load(src: &str) -> spheretrace_render::Scene {
    load_str(src, "scene.rhai", &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn with_params(src: &str, params: &[(&str, &str)]) -> Result<spheretrace_scene::Loaded, spheretrace_scene::SceneError> {
    let opts = LoadOptions {
        params: params.iter().map(|(n, v)| (n.to_string(), v.to_string())).collect(),
        ..LoadOptions::default()
    };
    load_str_detailed(src, "scene.rhai", &opts)
}

#[test]
fn defaults_when_the_script_sets_nothing() {
    let s = load("sphere(1)");
    assert_eq!(s.camera, Camera::default());
    assert_eq!(s.settings, Settings::default());
    assert_eq!(s.lights, default_lights());
    assert_eq!(s.lights.len(), 2);
    let d = load_str_detailed("sphere(1)", "s.rhai", &LoadOptions::default()).unwrap();
    assert!(!d.camera_set && !d.lights_set);
}

#[test]
fn camera_perspective_and_orthographic() {
    let s = load("camera(#{ eye: [1, 2, 3], target: [0, 1, 0], up: [0, 1, 0], fov: 30 }); sphere(1)");
    assert_eq!(
        s.camera,
        Camera {
            eye: Vec3::new(1.0, 2.0, 3.0),
            target: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_degrees: 30.0 },
        }
    );
    let s = load("camera(#{ eye: [0, 0, 10], ortho: true, height: 4 }); sphere(1)");
    assert_eq!(s.camera.projection, Projection::Orthographic { height: 4.0 });
    // `height` alone implies orthographic.
    let s = load("camera(#{ height: 3 }); sphere(1)");
    assert_eq!(s.camera.projection, Projection::Orthographic { height: 3.0 });
    // `ortho` alone frames the target as the default 45° perspective does.
    let s = load("camera(#{ eye: [0, 0, 5], ortho: true }); sphere(1)");
    match s.camera.projection {
        Projection::Orthographic { height } => assert!((height - 10.0 * 22.5f32.to_radians().tan()).abs() < 1e-5),
        p => panic!("{p:?}"),
    }
    let e = load_str("camera(#{ ortho: true, fov: 40 }); sphere(1)", "s.rhai", &LoadOptions::default()).unwrap_err();
    assert!(e.message().contains("`fov` has no effect on an orthographic camera"), "{e}");
}

#[test]
fn several_lights_in_order() {
    let s = load(
        r#"
        light(#{ position: [1, 2, 3], color: [1, 0.5, 0.25], intensity: 2, softness: 0.1, falloff: true });
        sun(#{ direction: [0, -2, 0], color: 0.5, intensity: 0.8, softness: 0 });
        light(#{ position: [-1, 1, 0] });
        sphere(1)
        "#,
    );
    assert_eq!(
        s.lights,
        vec![
            Light::Point {
                position: Vec3::new(1.0, 2.0, 3.0),
                color: Vec3::new(1.0, 0.5, 0.25),
                intensity: 2.0,
                softness: 0.1,
                falloff: true
            },
            Light::Directional { direction: -Vec3::Y, color: Vec3::splat(0.5), intensity: 0.8, softness: 0.0 },
            Light::Point {
                position: Vec3::new(-1.0, 1.0, 0.0),
                color: Vec3::ONE,
                intensity: 1.0,
                softness: 0.05,
                falloff: false
            },
        ]
    );
}

#[test]
fn settings_cover_every_key() {
    let s = load(
        r#"
        settings(#{
            background: [0.1, 0.2, 0.3],
            max_steps: 500,
            max_distance: 50,
            epsilon: 0.001,
            normal: "tetrahedron",
            shadows: "soft_classic",
            shadow_steps: 64,
            ao: #{ samples: 3, step: 0.1, strength: 0.5 },
            fog: #{ color: [0.5, 0.5, 0.5], density: 0.02 },
            ambient: 0.2,
            max_bounces: 4,
            engine: "program",
            march: "relaxed",
            pruning: false,
        });
        sphere(1)
        "#,
    );
    assert_eq!(
        s.settings,
        Settings {
            max_steps: 500,
            max_distance: 50.0,
            epsilon: Epsilon::Absolute(0.001),
            normal: NormalMethod::Tetrahedron { delta: 1e-3 },
            shadows: ShadowMode::SoftClassic,
            shadow_steps: 64,
            ao: Some(AmbientOcclusion { samples: 3, step: 0.1, strength: 0.5 }),
            fog: Some(Fog { color: Vec3::splat(0.5), density: 0.02 }),
            background: Background::Solid(Vec3::new(0.1, 0.2, 0.3)),
            ambient: Vec3::splat(0.2),
            max_bounces: 4,
            engine: Engine::Program,
            march: MarchMode::Relaxed,
            pruning: false,
        }
    );
}

#[test]
fn settings_alternative_forms_and_merging() {
    let s = load(
        r#"
        settings(#{ background: #{ horizon: [1, 1, 1], zenith: [0, 0, 1] }, ao: false, shadows: "hard" });
        settings(#{ epsilon: #{ footprint: 1, min: 0.001 }, normal: #{ method: "central", delta: 0.01 } });
        settings(#{ ao: true, shadows: "none", fog: false });
        sphere(1)
        "#,
    );
    let d = Settings::default();
    assert_eq!(s.settings.background, Background::Sky { horizon: Vec3::ONE, zenith: Vec3::Z });
    assert_eq!(s.settings.epsilon, Epsilon::PixelFootprint { factor: 1.0, min: 0.001 });
    assert_eq!(s.settings.normal, NormalMethod::Central { delta: 0.01 });
    assert_eq!(s.settings.ao, d.ao);
    assert_eq!(s.settings.shadows, ShadowMode::None);
    assert_eq!(s.settings.fog, None);
    assert_eq!(s.settings.max_steps, d.max_steps);
    assert_eq!(load("settings(#{ shadows: \"soft\" }); sphere(1)").settings.shadows, ShadowMode::SoftImproved);
}

#[test]
fn params_read_set_values_parsed_to_the_default_type() {
    let src = r#"
        let n = param("count", 3);
        let r = param("radius", 0.5);
        let hollow = param("hollow", false);
        let name = param("label", "x");
        let c = param("tint", [1, 1, 1]);
        let s = sphere(r).translate(2, 0, 0).polar(n).color(c);
        if hollow { s = s.onion(0.05); }
        if name != "x" { s = s.scale(2); }
        s
    "#;
    let d = with_params(src, &[]).unwrap();
    assert_eq!(d.params.len(), 5);
    assert_eq!(d.params[0], ParamInfo { name: "count".into(), default: "3".into(), value: None });
    assert_eq!(d.params[4].default, "[1, 1, 1]");
    let base = d.scene.shape;

    let d = with_params(
        src,
        &[("count", "6"), ("radius", "1"), ("hollow", "true"), ("label", "big"), ("tint", "0.5, 0.25, 1")],
    )
    .unwrap();
    assert_eq!(d.params[0].value.as_deref(), Some("6"));
    let s = d.scene.shape;
    assert_ne!(s.node_count(), base.node_count());
    let want =
        spheretrace_core::sphere(1.0).translate(2.0, 0.0, 0.0).polar(6).color(0.5, 0.25, 1.0).onion(0.05).scale(2.0);
    for p in [Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0), Vec3::new(1.0, 2.0, 3.0)] {
        assert_eq!(s.distance(p), want.distance(p));
    }
    // The last --set of a name wins; ints are accepted for floats.
    let d = with_params("sphere(param(\"r\", 1.5))", &[("r", "1"), ("r", "2")]).unwrap();
    assert_eq!(d.scene.shape.distance(Vec3::ZERO), -2.0);
    // Vectors may be written with brackets.
    assert!(with_params("sphere(1).translate(param(\"at\", [0, 0, 0]))", &[("at", "[1, 2, 3]")]).is_ok());
}

#[test]
fn bad_params_are_errors() {
    let e = with_params("sphere(param(\"r\", 1))", &[("r", "big")]).err().unwrap();
    assert_eq!(e.kind(), ErrorKind::Param);
    assert!(e.message().contains("--set r=big: expected an int (the default is 1)"), "{e}");
    assert_eq!((e.line(), e.column()), (Some(1), Some(8)));
    let e = with_params("sphere(param(\"r\", 1.0))", &[("r", "1.5x")]).err().unwrap();
    assert!(e.message().contains("expected a number"), "{e}");
    let e = with_params("sphere(1).translate(param(\"at\", [0, 0, 0]))", &[("at", "1,2")]).err().unwrap();
    assert!(e.message().contains("expected 3 numbers"), "{e}");
    // A name the script never reads.
    let e = with_params("let r = param(\"radius\", 1);\nsphere(r)", &[("radis", "2")]).err().unwrap();
    assert_eq!(e.kind(), ErrorKind::Param);
    assert!(
        e.message()
            .contains("--set radis=2: the scene has no parameter `radis`; did you mean `radius`? (it reads: radius)"),
        "{e}"
    );
    let e = with_params("param(\"r\", sphere(1))", &[]).err().unwrap();
    assert_eq!(e.kind(), ErrorKind::Type);
}

#[test]
fn set_arguments_parse() {
    assert_eq!(parse_set("n=3").unwrap(), ("n".into(), "3".into()));
    assert_eq!(parse_set("tint=1,0.5,0").unwrap(), ("tint".into(), "1,0.5,0".into()));
    assert_eq!(parse_set("s=a=b").unwrap(), ("s".into(), "a=b".into()));
    assert!(parse_set("novalue").is_err());
    assert!(parse_set("9x=1").is_err());
    let mut o = LoadOptions::default();
    o.set("a=1").unwrap().set("b=2").unwrap();
    assert_eq!(o.params.len(), 2);
}
