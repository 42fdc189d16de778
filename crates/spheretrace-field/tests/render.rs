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

/// The scene of [`scene`] with `shape` standing on an analytic ground
/// plane, and the sRGB bytes of its 256² beauty image.
fn image_on_ground(shape: Shape) -> Vec<[u8; 3]> {
    use spheretrace_core::{plane, Material};
    let ground = plane(Vec3::Y, 0.0).material(Material::from_color(Vec3::splat(0.7)));
    let mut s = scene(shape.material(Material::from_color(Vec3::new(0.4, 0.6, 0.9))) | ground);
    s.camera.eye = Vec3::new(0.8, 1.7, 3.4);
    s.camera.target = Vec3::new(0.0, 0.5, 0.0);
    let opts = RenderOptions { width: 256, height: 256, ..RenderOptions::default() };
    let (frame, _) = render(&s, &opts, &|_, _| {}).unwrap();
    frame.color.iter().map(|&c| spheretrace_render::output::srgb8_rgb(c)).collect()
}

/// The share of pixels of `b` within 4/255 of `a` in every channel.
fn share_within_4(a: &[[u8; 3]], b: &[[u8; 3]]) -> f64 {
    let close = a.iter().zip(b).filter(|(p, q)| (0..3).all(|c| p[c].abs_diff(q[c]) <= 4)).count();
    close as f64 / a.len() as f64
}

/// Issue 19: a baked and a meshed copy of an analytic scene render like it
/// (default lights, soft shadows and ambient occlusion, on an analytic
/// ground): at least 99% of the pixels within 4/255 at 256². The blob has
/// a smooth blend, a concave crease where a small sphere meets it and
/// creases with the ground, where shadow rays start next to a second
/// surface.
#[test]
fn baked_and_meshed_copies_render_like_the_analytic_scene() {
    use spheretrace_field::{mesh::icosphere, mesh_to_grid, Limits, Mesh, MeshSdf, DEFAULT_PADDING};
    let blob = sphere(0.6).translate(-0.4, 0.6, 0.0).smooth_union(&sphere(0.5).translate(0.45, 0.6, 0.0), 0.3)
        | sphere(0.3).translate(0.1, 0.35, 0.55);
    let baked = Shape::grid(bake(&blob, &BakeOptions::new(128), &no_progress).unwrap());
    let share = share_within_4(&image_on_ground(blob), &image_on_ground(baked));
    assert!(share >= 0.99, "baked blob: {:.2}% of pixels within 4/255", 100.0 * share);

    let ball = sphere(0.6).translate(0.0, 0.6, 0.0);
    let (vertices, triangles) = icosphere(5);
    let (mesh, report) = Mesh::from_indexed(&vertices, &triangles);
    assert!(report.is_clean());
    let grid = mesh_to_grid(&MeshSdf::new(&mesh), 128, DEFAULT_PADDING, &Limits::default(), &no_progress).unwrap();
    let meshed = Shape::grid(grid).scale(0.6).translate(0.0, 0.6, 0.0);
    let share = share_within_4(&image_on_ground(ball), &image_on_ground(meshed));
    assert!(share >= 0.99, "meshed ball: {:.2}% of pixels within 4/255", 100.0 * share);
}
