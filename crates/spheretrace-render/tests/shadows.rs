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
