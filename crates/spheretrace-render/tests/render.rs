//! The image loop: depth and normal AOVs against analytic values, miss
//! values, supersampling and its AOVs, adaptive sampling, determinism
//! across thread counts, progress, stats, option validation and built-in
//! scenes.

use std::sync::Mutex;

use glam::Vec3;
use spheretrace_core::{plane, sphere};
use spheretrace_render::{
    builtin, builtin_names, render, render_geometry, Aov, Camera, Channels, Engine, Epsilon, Frame, Projection,
    RayGenerator, RenderError, RenderOptions, RenderStats, Scene, Settings,
};

fn opts(width: u32, height: u32) -> RenderOptions {
    RenderOptions { width, height, ..RenderOptions::default() }
}

fn go(scene: &Scene, o: &RenderOptions) -> (Frame, RenderStats) {
    render(scene, o, &|_, _| {}).expect("render")
}

fn sphere_and_plane(epsilon: Epsilon) -> Scene {
    Scene {
        shape: sphere(1.0).translate(0.4, 1.0, 0.0) | plane(Vec3::Y, 0.0),
        camera: Camera {
            eye: Vec3::new(1.0, 2.5, 6.0),
            target: Vec3::new(0.0, 0.6, 0.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_degrees: 50.0 },
        },
        lights: builtin("ball_on_plane").unwrap().lights,
        settings: Settings { epsilon, ..Settings::default() },
    }
}

/// Exact first hit of `o + t·d` with the scene of [`sphere_and_plane`]:
/// `(t, normal)`.
fn analytic(o: Vec3, d: Vec3) -> Option<(f32, Vec3)> {
    let (o64, d64) = (o.as_dvec3(), d.as_dvec3());
    let c = glam::DVec3::new(0.4, 1.0, 0.0);
    let mut best: Option<(f64, glam::DVec3)> = None;
    let oc = o64 - c;
    let b = oc.dot(d64);
    let disc = b * b - (oc.length_squared() - 1.0);
    if disc >= 0.0 {
        let t = -b - disc.sqrt();
        if t > 0.0 {
            best = Some((t, (o64 + t * d64 - c).normalize()));
        }
    }
    if d64.y < 0.0 {
        let t = -o64.y / d64.y;
        if best.is_none_or(|(bt, _)| t < bt) {
            best = Some((t, glam::DVec3::Y));
        }
    }
    best.map(|(t, n)| (t as f32, n.as_vec3()))
}

#[test]
fn depth_normal_and_position_aovs_match_analytic_values() {
    let (w, h) = (48, 32);
    for eps in [Epsilon::PixelFootprint { factor: 0.5, min: 1e-4 }, Epsilon::Absolute(0.05)] {
        let scene = sphere_and_plane(eps);
        let (frame, _) = go(&scene, &opts(w, h));
        let g = RayGenerator::new(&scene.camera, w, h).unwrap();
        let mut checked = 0;
        for j in 0..h {
            for i in 0..w {
                let k = frame.index(i, j);
                let ray = g.pixel_ray(i, j);
                let Some((t, n)) = analytic(ray.origin, ray.dir) else {
                    continue;
                };
                let depth = frame.depth[k];
                // Silhouette pixels can be near misses (within ε of the
                // sphere, hitting the ground behind it analytically); at
                // this size the footprint ε is up to half a pixel, 0.1 here.
                let near_silhouette = {
                    let oc = Vec3::new(0.4, 1.0, 0.0) - ray.origin;
                    let eps = 0.06f32.max(0.5 * g.pixel_angle() * 8.0);
                    ((oc - oc.dot(ray.dir) * ray.dir).length() - 1.0).abs() < eps
                };
                if near_silhouette || t > scene.settings.max_distance {
                    continue;
                }
                assert!((depth - t).abs() < 1e-4 * t.max(1.0), "{eps:?} pixel ({i}, {j}): depth {depth} vs {t}");
                assert!((frame.normal[k] - n).length() < 2e-3, "pixel ({i}, {j}): {} vs {n}", frame.normal[k]);
                assert!((frame.position[k] - ray.at(t)).length() < 1e-4 * t.max(1.0));
                checked += 1;
            }
        }
        assert!(checked > (w * h) as usize / 2, "{checked}");
    }
}

#[test]
fn misses_have_the_documented_aov_values() {
    let scene = Scene {
        shape: sphere(1.0),
        camera: Camera::default(),
        lights: vec![],
        settings: Settings {
            background: spheretrace_render::Background::Solid(Vec3::new(0.1, 0.2, 0.3)),
            ..Settings::default()
        },
    };
    let (frame, _) = go(&scene, &opts(20, 20));
    let corner = frame.index(0, 0);
    assert_eq!(frame.depth[corner], f32::INFINITY);
    assert_eq!(frame.normal[corner], Vec3::ZERO);
    assert_eq!(frame.position[corner], Vec3::INFINITY);
    assert_eq!(frame.material[corner], Vec3::ZERO);
    assert_eq!(frame.color[corner], Vec3::new(0.1, 0.2, 0.3));
    // The ray misses the sphere's bounding box: not a single step.
    assert_eq!(frame.steps[corner], 0);
    let centre = frame.index(10, 10);
    assert!((frame.depth[centre] - 4.0).abs() < 1e-2);
    assert_eq!(frame.material[centre], spheretrace_core::Material::DEFAULT.color);
    assert!(frame.steps[centre] > 0);
}

fn bits(f: &Frame) -> Vec<u32> {
    let mut v = Vec::new();
    for c in f.color.iter().chain(&f.normal).chain(&f.position).chain(&f.material) {
        v.extend(c.to_array().map(f32::to_bits));
    }
    v.extend(f.depth.iter().map(|d| d.to_bits()));
    v.extend(&f.steps);
    v
}

#[test]
fn image_is_identical_for_any_thread_count() {
    let scene = builtin("default").unwrap();
    for (spp, adaptive) in [(1, false), (2, false), (3, true)] {
        let base = RenderOptions { spp, adaptive, ..opts(70, 40) };
        let (reference, ref_stats) = go(&scene, &RenderOptions { threads: Some(1), ..base });
        for threads in [Some(2), Some(3), None] {
            let (frame, stats) = go(&scene, &RenderOptions { threads, ..base });
            assert!(bits(&frame) == bits(&reference), "spp {spp} adaptive {adaptive} threads {threads:?}");
            assert_eq!(stats, ref_stats);
        }
    }
}

#[test]
fn progress_counts_every_tile_and_stats_add_up() {
    let scene = builtin("spheres").unwrap();
    let calls = Mutex::new(Vec::new());
    let o = opts(100, 40); // 4 × 2 tiles of 32
    let (frame, stats) = render(&scene, &o, &|done, total| calls.lock().unwrap().push((done, total))).unwrap();
    let mut calls = calls.into_inner().unwrap();
    calls.sort();
    assert_eq!(calls, (1..=8).map(|d| (d, 8)).collect::<Vec<_>>());
    assert_eq!(stats.tiles, 8);
    assert_eq!(stats.primary_rays, 4000);
    assert_eq!(stats.primary_steps, frame.steps.iter().map(|&s| s as u64).sum::<u64>());
    assert!(stats.evaluations > stats.primary_steps);
    assert!(stats.mean_steps() > 0.0);

    // Adaptive rendering reports both passes.
    let calls = Mutex::new(0u64);
    let o = RenderOptions { spp: 2, adaptive: true, ..o };
    render(&scene, &o, &|_, total| {
        assert_eq!(total, 16);
        *calls.lock().unwrap() += 1;
    })
    .unwrap();
    assert_eq!(calls.into_inner().unwrap(), 16);
}

#[test]
fn supersampling_averages_but_aovs_come_from_the_pixel_centre() {
    let scene = sphere_and_plane(Epsilon::PixelFootprint { factor: 0.5, min: 1e-4 });
    let (one, s1) = go(&scene, &opts(40, 24));
    for spp in [2, 3] {
        let (many, s) = go(&scene, &RenderOptions { spp, ..opts(40, 24) });
        assert!(bits(&Frame { color: vec![], ..many.clone() }) == bits(&Frame { color: vec![], ..one.clone() }));
        // Even grids trace an extra centre probe per pixel.
        let per_pixel = spp * spp + (spp % 2 == 0) as u32;
        assert_eq!(s.primary_rays, s1.primary_rays * per_pixel as u64);
        assert_eq!(s.supersampled_pixels, 40 * 24);
        // Averaging blurs edges but leaves flat regions alone.
        let diff: f32 = many.color.iter().zip(&one.color).map(|(a, b)| (*a - *b).abs().max_element()).sum::<f32>()
            / many.color.len() as f32;
        assert!(diff > 1e-4 && diff < 0.05, "{diff}");
    }
}

/// A render asked for some channels stores exactly those, with the values
/// of a render of all of them, with every engine, geometry or shaded,
/// adaptive or not; the rest come back empty.
#[test]
fn a_render_stores_exactly_the_channels_asked_for() {
    let mut scene = sphere_and_plane(Epsilon::PixelFootprint { factor: 0.5, min: 1e-4 });
    let subsets = [
        Channels::NONE,
        Channels::COLOR,
        Channels::DEPTH | Channels::NORMAL,
        Channels::STEPS | Channels::POSITION | Channels::MATERIAL,
        Channels::COLOR | Channels::of(Aov::Depth),
    ];
    for engine in Engine::ALL {
        scene.settings.engine = engine;
        for (spp, adaptive) in [(1, false), (2, true)] {
            let base = RenderOptions { spp, adaptive, threads: Some(2), ..opts(70, 40) };
            for geometry in [false, true] {
                let run = |channels| {
                    let o = RenderOptions { channels, ..base };
                    let (f, _) =
                        if geometry { render_geometry(&scene, &o, &|_, _| {}) } else { render(&scene, &o, &|_, _| {}) }
                            .expect("render");
                    f
                };
                let all = run(Channels::ALL);
                assert_eq!(all.channels(), Channels::ALL);
                for want in subsets {
                    let f = run(want);
                    let what = format!("{engine:?} spp {spp} adaptive {adaptive} geometry {geometry}: {want}");
                    assert_eq!(f.channels(), want, "{what}");
                    let mut expected = all.clone();
                    expected.retain(want);
                    assert!(bits(&f) == bits(&expected), "{what}");
                }
            }
        }
    }
    // Writing a channel the frame does not store is an error that names it.
    let (f, _) = go(&scene, &RenderOptions { channels: Channels::COLOR, ..opts(8, 8) });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("depth.npy");
    let err = spheretrace_render::output::write_aov(&path, &f, Aov::Depth).unwrap_err();
    assert!(err.to_string().contains("no depth channel"), "{err}");
    assert!(!path.exists());
}

#[test]
fn adaptive_sampling_refines_edges_only() {
    let scene = sphere_and_plane(Epsilon::PixelFootprint { factor: 0.5, min: 1e-4 });
    let base = opts(64, 40);
    let (one, _) = go(&scene, &base);
    let (full, _) = go(&scene, &RenderOptions { spp: 3, ..base });
    let (adaptive, stats) = go(&scene, &RenderOptions { spp: 3, adaptive: true, ..base });
    let n = (64 * 40) as u64;
    assert!(stats.supersampled_pixels > 0 && stats.supersampled_pixels < n / 2, "{}", stats.supersampled_pixels);
    let mut same_as_full = 0;
    for k in 0..one.color.len() {
        let a = adaptive.color[k];
        // Every pixel is either the single centre sample or the full grid.
        assert!(a == one.color[k] || a == full.color[k], "pixel {k}");
        same_as_full += ((a - full.color[k]).abs().max_element() < 0.02) as u32;
    }
    assert!(same_as_full as u64 > n * 95 / 100, "{same_as_full} of {n}");
    assert_eq!(adaptive.depth, one.depth);
}

#[test]
fn camera_inside_a_solid_sees_past_it() {
    // The camera sits inside a big sphere that also contains a small one:
    // the big one is clipped away and the small one is visible.
    let scene = Scene {
        shape: sphere(10.0).difference(&sphere(9.0)) | sphere(0.5),
        camera: Camera { eye: Vec3::new(0.0, 0.0, 9.5), ..Camera::default() },
        lights: builtin("spheres").unwrap().lights,
        settings: Settings::default(),
    };
    let (frame, _) = go(&scene, &opts(21, 21));
    let c = frame.index(10, 10);
    assert!((frame.depth[c] - 9.0).abs() < 1e-3, "centre depth {}", frame.depth[c]);
    // Elsewhere the rays leave the shell and hit its inside wall.
    let corner = frame.index(0, 0);
    assert!(frame.depth[corner] > 10.0 && frame.depth[corner].is_finite(), "{}", frame.depth[corner]);
    assert!(frame.color.iter().all(|c| c.is_finite()));
}

#[test]
fn invalid_options_and_scenes_are_errors_not_panics() {
    let scene = builtin("spheres").unwrap();
    let bad = |o: RenderOptions| render(&scene, &o, &|_, _| {}).unwrap_err();
    assert!(matches!(bad(opts(0, 10)), RenderError::BadSize { .. }));
    assert!(matches!(bad(opts(10, 0)), RenderError::BadSize { .. }));
    assert!(matches!(bad(opts(40000, 1)), RenderError::BadSize { .. }));
    assert!(matches!(bad(opts(20000, 20000)), RenderError::BadSize { .. }));
    assert!(matches!(bad(RenderOptions { spp: 0, ..opts(4, 4) }), RenderError::BadOption(_)));
    assert!(matches!(bad(RenderOptions { spp: 17, ..opts(4, 4) }), RenderError::BadOption(_)));
    assert!(matches!(bad(RenderOptions { threads: Some(0), ..opts(4, 4) }), RenderError::BadOption(_)));

    let with = |f: &dyn Fn(&mut Scene)| {
        let mut s = scene.clone();
        f(&mut s);
        render(&s, &opts(4, 4), &|_, _| {}).unwrap_err()
    };
    let scene_errors = [
        with(&|s| s.camera.target = s.camera.eye),
        with(&|s| s.camera.up = s.camera.target - s.camera.eye),
        with(&|s| s.camera.projection = Projection::Perspective { fov_degrees: 0.0 }),
        with(&|s| s.camera.projection = Projection::Orthographic { height: -1.0 }),
        with(&|s| s.settings.epsilon = Epsilon::Absolute(0.0)),
        with(&|s| s.settings.epsilon = Epsilon::PixelFootprint { factor: 1.0, min: f32::NAN }),
        with(&|s| s.settings.max_distance = f32::NAN),
        with(&|s| s.settings.normal = spheretrace_render::NormalMethod::Central { delta: 0.0 }),
        with(&|s| s.settings.max_bounces = 1000),
        with(&|s| {
            s.lights.push(spheretrace_render::Light::Directional {
                direction: Vec3::ZERO,
                color: Vec3::ONE,
                intensity: 1.0,
                softness: 0.0,
            })
        }),
        with(&|s| {
            s.lights.push(spheretrace_render::Light::Point {
                position: Vec3::ONE,
                color: Vec3::ONE,
                intensity: -1.0,
                softness: 0.0,
                falloff: false,
            })
        }),
    ];
    for e in scene_errors {
        assert!(matches!(e, RenderError::BadScene(_)), "{e}");
    }
}

#[test]
fn every_builtin_scene_renders() {
    for name in builtin_names() {
        let scene = builtin(name).unwrap_or_else(|| panic!("{name}"));
        let (frame, stats) = go(&scene, &opts(24, 16));
        assert!(frame.depth.iter().any(|d| d.is_finite()), "{name}: nothing hit");
        assert!(frame.color.iter().all(|c| c.is_finite() && c.min_element() >= 0.0), "{name}");
        assert!(stats.primary_steps > 0);
    }
    assert!(builtin("no such scene").is_none());
    assert_eq!(builtin_names()[0], "default");
}
