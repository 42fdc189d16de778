//! Shading does not depend on a field's Lipschitz factor: geometry that is
//! the same under a reparametrisation (a sphere twisted about its own axis,
//! a shape scaled by 1, a union with a far-away twisted copy) renders the
//! same image for L from 1 to 10, with every shadow mode, with and without
//! ambient occlusion, with every engine, with and without pruning.

use spheretrace_core::glam::Vec3;
use spheretrace_core::{plane, sphere, Shape};
use spheretrace_render::{
    render, AmbientOcclusion, Camera, Engine, Frame, Light, Projection, RenderOptions, Scene, Settings, ShadowMode,
};

const W: u32 = 64;
const H: u32 = 48;

/// The twist rate that gives `sphere(0.5)` the Lipschitz factor `l`.
fn twist_for(l: f32) -> f32 {
    if l <= 1.0 {
        return 0.0;
    }
    // The stretch grows with k: bisect.
    let (mut lo, mut hi) = (0.0f32, 100.0f32);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if sphere(0.5).twist(mid).lipschitz() < l {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

fn scene(shape: Shape, shadows: ShadowMode, ao: bool, engine: Engine, pruning: bool) -> Scene {
    let settings = Settings {
        shadows,
        ao: ao.then_some(AmbientOcclusion { samples: 5, step: 0.08, strength: 1.0 }),
        engine,
        pruning,
        ambient: Vec3::splat(0.15),
        ..Settings::default()
    };
    Scene {
        shape: plane(Vec3::Y, -0.5) | shape,
        camera: Camera {
            eye: Vec3::new(0.6, 0.9, 2.6),
            target: Vec3::new(0.0, -0.1, 0.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_degrees: 45.0 },
        },
        lights: vec![
            Light::Directional {
                direction: Vec3::new(0.65, -0.8, -0.3),
                color: Vec3::ONE,
                intensity: 1.0,
                softness: 0.1,
            },
            Light::Point {
                position: Vec3::new(-2.0, 2.0, 2.0),
                color: Vec3::ONE,
                intensity: 0.4,
                softness: 0.05,
                falloff: false,
            },
        ],
        settings,
    }
}

fn go(scene: &Scene) -> Frame {
    let opts = RenderOptions { width: W, height: H, threads: Some(2), ..RenderOptions::default() };
    render(scene, &opts, &|_, _| {}).unwrap().0
}

/// The pixels whose colours differ by more than 4/255 in some channel.
fn differing(a: &Frame, b: &Frame) -> usize {
    a.color.iter().zip(&b.color).filter(|(x, y)| (**x - **y).abs().max_element() > 4.0 / 255.0).count()
}

/// At most this fraction of the pixels may differ: silhouette pixels
/// (a ray passing within ε of the sphere has no defined depth, and the
/// samples of two marches stop at different points of it), and the ambient
/// occlusion and penumbrae where the twist's field outside its region
/// (a continuation, below `L` times the distance but above it) replaces
/// the sphere's distance. Measured: at most 107 of 3072 (3.5%, improved
/// soft shadows with ambient occlusion at L = 10; 2.7% at most with the
/// other shadow modes). Before
/// values were compared with distances as `D` rather than `D/L`, from
/// L = 2.5 on nearly every lit pixel differed (up to 2,680 of 3072).
const MAX_DIFFERING: f64 = 0.04;

#[test]
fn shading_does_not_depend_on_the_lipschitz_factor() {
    let modes = [ShadowMode::None, ShadowMode::Hard, ShadowMode::SoftClassic, ShadowMode::SoftImproved];
    let mut failures = Vec::new();
    for engine in Engine::ALL {
        for pruning in [true, false] {
            for shadows in modes {
                for ao in [false, true] {
                    let reference = go(&scene(sphere(0.5), shadows, ao, engine, pruning));
                    for l in [1.5f32, 2.5, 4.0, 10.0] {
                        let k = twist_for(l);
                        let twisted = sphere(0.5).twist(k);
                        let variants = [
                            ("twisted", twisted.clone()),
                            ("twisted, scaled by 1", twisted.scale(1.0)),
                            ("with a far twisted copy", sphere(0.5) | twisted.translate(40.0, 0.0, 0.0)),
                        ];
                        for (name, shape) in variants {
                            let f = go(&scene(shape, shadows, ao, engine, pruning));
                            let bad = differing(&reference, &f);
                            if bad as f64 > MAX_DIFFERING * f.color.len() as f64 {
                                failures.push(format!(
                                    "{engine:?}, pruning {pruning}, {shadows:?}, ao {ao}, L = {l}, {name}: \
                                     {bad} of {} pixels differ",
                                    f.color.len()
                                ));
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
