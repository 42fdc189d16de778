//! No hit lies beyond `max_distance`, whatever else is in the scene, with
//! every engine, with and without pruning.

use spheretrace_core::glam::Vec3;
use spheretrace_core::{plane, sphere};
use spheretrace_render::{builtin, render, Engine, RenderOptions, Scene};

fn deepest(scene: &Scene) -> f32 {
    let opts = RenderOptions { width: 96, height: 64, threads: Some(2), ..RenderOptions::default() };
    let (f, _) = render(scene, &opts, &|_, _| {}).unwrap();
    f.depth.iter().copied().filter(|t| t.is_finite()).fold(0.0, f32::max)
}

fn check(label: &str, scene: &Scene) {
    for engine in Engine::ALL {
        for pruning in [true, false] {
            let mut s = scene.clone();
            (s.settings.engine, s.settings.pruning) = (engine, pruning);
            let t = deepest(&s);
            let limit = s.settings.max_distance;
            assert!(t <= limit, "{label}, {engine:?}, pruning {pruning}: a hit at t = {t}, beyond {limit}");
        }
    }
}

#[test]
fn no_hit_beyond_max_distance_in_the_default_scene() {
    let mut scene = builtin("default").unwrap();
    check("default", &scene);
    scene.settings.max_distance = 20.0;
    check("default, max_distance 20", &scene);
}

#[test]
fn no_hit_beyond_max_distance_with_a_far_object_in_the_union() {
    // A ground plane seen to the horizon, alone and with an unrelated
    // sphere far away.
    let mut scene = builtin("ball_on_plane").unwrap();
    scene.settings.max_distance = 20.0;
    scene.shape = plane(Vec3::Y, 0.0);
    check("plane", &scene);
    scene.shape = plane(Vec3::Y, 0.0) | sphere(1.0).translate(0.0, 5.0, -200.0);
    check("plane and a far sphere", &scene);
}
