//! Bake then render: a sphere grid renders like the analytic sphere,
//! within the interpolation error.

use glam::Vec3;
use spheretrace_core::{sphere, Shape};
use spheretrace_field::{bake, no_progress, BakeOptions};
use spheretrace_render::{render, Camera, Projection, RenderOptions, Scene, Settings};

fn scene(shape: Shape) -> Scene {
    Scene {
        shape,
        camera: Camera {
            eye: Vec3::new(0.0, 0.5, 4.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Perspective { fov_degrees: 40.0 },
        },
        lights: spheretrace_scene::default_lights(),
        settings: Settings::default(),
    }
}

#[test]
fn baked_sphere_renders_like_the_analytic_sphere() {
    let analytic = sphere(1.0).translate(0.1, 0.0, 0.0);
    let res = 64;
    let grid = bake(&analytic, &BakeOptions::new(res), &no_progress).unwrap();
    let h = grid.spacing().max_element();
    let opts = RenderOptions { width: 96, height: 64, spp: 1, threads: Some(2), ..RenderOptions::default() };
    let (a, _) = render(&scene(analytic), &opts, &|_, _| {}).unwrap();
    let (g, _) = render(&scene(Shape::grid(grid)), &opts, &|_, _| {}).unwrap();
    let mut both = 0;
    let mut mask_differs = 0;
    let mut depth_err = Vec::new();
    let mut normal_err: f32 = 0.0;
    for i in 0..a.depth.len() {
        match (a.depth[i].is_finite(), g.depth[i].is_finite()) {
            (true, true) => {
                both += 1;
                // Near the silhouette a depth error along the ray is a
                // tiny error across it; compare where the ray meets the
                // surface at a reasonable angle.
                let dir = (a.position[i] - Vec3::new(0.0, 0.5, 4.0)).normalize();
                if a.normal[i].dot(-dir) < 0.3 {
                    continue;
                }
                depth_err.push((a.depth[i] - g.depth[i]).abs());
                normal_err = normal_err.max(a.normal[i].angle_between(g.normal[i]).to_degrees());
            }
            (false, false) => {}
            _ => mask_differs += 1,
        }
    }
    assert!(both > 1000, "the sphere fills part of the image ({both} pixels)");
    // Only silhouette pixels may disagree.
    assert!(mask_differs * 50 < both, "{mask_differs} pixels differ in hit mask");
    depth_err.sort_by(f32::total_cmp);
    let median = depth_err[depth_err.len() / 2];
    let p99 = depth_err[depth_err.len() * 99 / 100];
    // Trilinear interpolation of a unit sphere errs by about h²/8.
    assert!(median <= h * h, "median depth error {median} (h = {h})");
    assert!(p99 <= 4.0 * h * h + 1e-3, "p99 depth error {p99}");
    assert!(normal_err < 5.0, "normals differ by up to {normal_err}°");
}
