//! Shadows: a point under a sphere with the light above is in shadow, for
//! hard, classic soft and improved soft shadows, through the shadow
//! functions and through a render.

use glam::Vec3;
use spheretrace_core::{plane, sphere, Material, Shape};
use spheretrace_render::camera::Ray;
use spheretrace_render::march::Field;
use spheretrace_render::shade::{visibility, ShadowRay};
use spheretrace_render::{render, Camera, Light, Projection, RenderOptions, Scene, Settings, ShadowMode};

fn scene_shape() -> Shape {
    // The ground y <= 0 and a unit sphere at height 2 above the origin.
    plane(Vec3::Y, 0.0) | sphere(1.0).translate(0.0, 2.0, 0.0)
}

fn to_light_from(field: &mut Field<'_>, p: Vec3, mode: ShadowMode, k: Option<f32>) -> f32 {
    let origin = p + 1e-3 * Vec3::Y;
    let light = Vec3::new(0.0, 10.0, 0.0);
    let sray = ShadowRay {
        ray: Ray { origin, dir: (light - origin).normalize() },
        t_max: (light - origin).length(),
        max_steps: 128,
        threshold: 5e-4,
    };
    visibility(field, &sray, mode, k)
}

#[test]
fn point_under_a_sphere_is_in_shadow() {
    let shape = scene_shape();
    let mut f = Field::new(&shape);
    let modes = [
        (ShadowMode::Hard, None),
        (ShadowMode::SoftClassic, Some(16.0)),
        (ShadowMode::SoftImproved, Some(16.0)),
        // A softness of zero is a hard shadow in any mode.
        (ShadowMode::SoftImproved, None),
    ];
    for (mode, k) in modes {
        let under = to_light_from(&mut f, Vec3::ZERO, mode, k);
        assert_eq!(under, 0.0, "{mode:?}: {under}");
        let away = to_light_from(&mut f, Vec3::new(6.0, 0.0, 0.0), mode, k);
        assert!(away > 0.99, "{mode:?}: {away}");
        assert_eq!(to_light_from(&mut f, Vec3::ZERO, ShadowMode::None, k), 1.0);
    }
}

#[test]
fn soft_shadows_have_a_penumbra_and_hard_ones_do_not() {
    let shape = scene_shape();
    let mut f = Field::new(&shape);
    // Walk out from under the sphere: visibility never falls, soft shadows
    // take intermediate values on the way, hard ones only 0 and 1.
    for (mode, k) in
        [(ShadowMode::SoftClassic, Some(8.0)), (ShadowMode::SoftImproved, Some(8.0)), (ShadowMode::Hard, None)]
    {
        let mut last = 0.0;
        let mut between = 0;
        for i in 0..=60 {
            let x = 3.0 * i as f32 / 60.0;
            let v = to_light_from(&mut f, Vec3::new(x, 0.0, 0.0), mode, k);
            assert!((0.0..=1.0).contains(&v));
            assert!(v >= last - 1e-3, "{mode:?}: visibility fell from {last} to {v} at x = {x}");
            last = v;
            between += (v > 0.02 && v < 0.98) as u32;
        }
        if mode == ShadowMode::Hard {
            assert_eq!(between, 0);
        } else {
            assert!(between >= 3, "{mode:?}: penumbra only {between} samples wide");
        }
        assert!(last > 0.99);
    }
}

#[test]
fn rendered_ground_under_the_sphere_gets_ambient_light_only() {
    let albedo = Vec3::new(0.5, 0.6, 0.7);
    let shape = plane(Vec3::Y, 0.0).material(Material::from_color(albedo)) | sphere(1.0).translate(0.0, 2.0, 0.0);
    for shadows in [ShadowMode::Hard, ShadowMode::SoftClassic, ShadowMode::SoftImproved] {
        let settings = Settings { shadows, ao: None, fog: None, ..Settings::default() };
        let scene = Scene {
            shape: shape.clone(),
            // Looking straight down at the ground from below the sphere's
            // bottom would be inside nothing; look from the side instead.
            camera: Camera {
                eye: Vec3::new(0.0, 0.6, 6.0),
                target: Vec3::new(0.0, 0.0, 0.0),
                up: Vec3::Y,
                projection: Projection::Perspective { fov_degrees: 30.0 },
            },
            lights: vec![Light::Directional {
                direction: Vec3::NEG_Y,
                color: Vec3::ONE,
                intensity: 1.0,
                softness: 0.05,
            }],
            settings,
        };
        let (w, h) = (33, 33);
        let opts = RenderOptions { width: w, height: h, ..RenderOptions::default() };
        let (frame, _) = render(&scene, &opts, &|_, _| {}).unwrap();
        // The centre pixel sees the ground at the origin, under the sphere.
        let c = frame.index(w / 2, h / 2);
        assert!(frame.position[c].length() < 0.05, "centre pixel sees {}", frame.position[c]);
        let expect = settings.ambient * albedo;
        assert!((frame.color[c] - expect).abs().max_element() < 1e-5, "{shadows:?}: {} vs {expect}", frame.color[c]);
        // The bottom-left corner sees lit ground.
        let lit = frame.color[frame.index(0, h - 1)];
        assert!(lit.x > expect.x + 0.3, "{shadows:?}: {lit}");
    }
}

/// Issue 19: points of a concave crease lie within the shadow ray's bias of
/// the crease's other surface, and counted as blocked where the ray starts:
/// dark specks along the foot of every wall (`examples/showcase.rhai`'s
/// floor tiles, the creases of grid shapes). The floor in front of a wall
/// that faces the light is lit right up to the wall, in every shadow mode
/// and engine.
#[test]
fn crease_between_a_lit_wall_and_the_floor_has_no_dark_specks() {
    use spheretrace_core::cuboid;
    use spheretrace_render::Engine;
    let shape = plane(Vec3::Y, 0.0) | cuboid(Vec3::splat(0.5)).translate(0.0, 0.5, 0.0);
    let scene = |shadows, engine| Scene {
        shape: shape.clone(),
        camera: Camera {
            eye: Vec3::new(3.0, 1.6, 1.2),
            target: Vec3::new(0.5, 0.0, 0.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_degrees: 40.0 },
        },
        // The sun is in front of the wall x = 0.5, high and to the side.
        lights: vec![Light::Directional {
            direction: Vec3::new(-0.55, -1.0, -0.35),
            color: Vec3::ONE,
            intensity: 1.0,
            softness: 0.03,
        }],
        settings: Settings { shadows, engine, ao: None, fog: None, ..Settings::default() },
    };
    let opts = RenderOptions { width: 256, height: 256, ..RenderOptions::default() };
    for engine in Engine::ALL {
        let (lit, _) = render(&scene(ShadowMode::None, engine), &opts, &|_, _| {}).unwrap();
        let mut crease = 0;
        for shadows in [ShadowMode::Hard, ShadowMode::SoftClassic, ShadowMode::SoftImproved] {
            let (f, _) = render(&scene(shadows, engine), &opts, &|_, _| {}).unwrap();
            let mut dark = Vec::new();
            for i in 0..f.color.len() {
                let p = f.position[i];
                // Floor points in front of the lit wall, up to 0.1 from it,
                // where nothing stands between them and the sun.
                if !(p.y.abs() < 1e-3 && p.x > 0.5 && p.x < 0.6 && p.z.abs() < 0.45) {
                    continue;
                }
                crease += 1;
                if (f.color[i] - lit.color[i]).abs().max_element() > 1e-3 {
                    dark.push((i % 256, i / 256, p));
                }
            }
            assert!(
                dark.is_empty(),
                "{engine:?} {shadows:?}: {} dark crease pixels: {:?}",
                dark.len(),
                &dark[..dark.len().min(5)]
            );
        }
        assert!(crease > 300, "the crease is in view ({crease} pixels)");
    }
}
