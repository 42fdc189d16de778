//! Camera conventions checked against an independent projection (glam's
//! right-handed `look_at` view and DirectX-convention projections): an off-centre
//! sphere must land in exactly the predicted pixels, the right way up and
//! the right way round.

use glam::camera::rh::{proj::directx, view::look_at_mat4};
use glam::{Mat4, Vec3, Vec4Swizzles};
use spheretrace_core::sphere;
use spheretrace_render::{render, Camera, Projection, RayGenerator, RenderOptions, Scene, Settings};

const W: u32 = 64;
const H: u32 = 40;

/// Whether the ray from `o` along `d` meets the sphere, and how close to
/// the silhouette it passes (|distance of the line to the centre − r|).
fn sphere_hit(o: Vec3, d: Vec3, c: Vec3, r: f32) -> (bool, f32) {
    let oc = c - o;
    let along = oc.dot(d);
    let miss_dist = (oc - along * d).length();
    (along > 0.0 && miss_dist <= r, (miss_dist - r).abs())
}

/// The pixel-centre ray by inverting glam's view-projection matrix: a
/// different derivation from the renderer's.
fn glam_ray(view_proj: Mat4, i: u32, j: u32) -> (Vec3, Vec3) {
    let inv = view_proj.inverse();
    let x = 2.0 * (i as f32 + 0.5) / W as f32 - 1.0;
    // NDC y is up; image rows count down from the top.
    let y = 1.0 - 2.0 * (j as f32 + 0.5) / H as f32;
    let near = inv * glam::Vec4::new(x, y, 0.0, 1.0);
    let far = inv * glam::Vec4::new(x, y, 1.0, 1.0);
    let (near, far) = (near.xyz() / near.w, far.xyz() / far.w);
    (near, (far - near).normalize())
}

fn check(camera: Camera, view_proj: Mat4) {
    let c = Vec3::new(1.2, 0.7, -0.5);
    let r = 0.6;
    let scene = Scene {
        shape: sphere(r).translate(c.x, c.y, c.z),
        camera,
        lights: vec![],
        settings: Settings { epsilon: spheretrace_render::Epsilon::Absolute(1e-5), ..Settings::default() },
    };
    let opts = RenderOptions { width: W, height: H, ..RenderOptions::default() };
    let (frame, _) = render(&scene, &opts, &|_, _| {}).unwrap();
    let mut hits = 0;
    let (mut right, mut top) = (0u32, 0u32);
    for j in 0..H {
        for i in 0..W {
            let (o, d) = glam_ray(view_proj, i, j);
            let (expect, margin) = sphere_hit(o, d, c, r);
            let got = frame.depth[frame.index(i, j)].is_finite();
            if margin > 1e-3 {
                assert_eq!(got, expect, "pixel ({i}, {j})");
            }
            if got {
                hits += 1;
                right += (i >= W / 2) as u32;
                top += (j < H / 2) as u32;
            }
        }
    }
    // The sphere is up and to the right of the target: in the top-right of
    // the image.
    assert!(hits > 20, "{hits}");
    assert!(right > hits * 9 / 10 && top > hits * 9 / 10, "hits {hits}, right {right}, top {top}");
}

#[test]
fn perspective_off_centre_sphere_lands_in_predicted_pixels() {
    let eye = Vec3::new(0.5, 0.3, 6.0);
    let target = Vec3::new(0.0, 0.0, 0.0);
    let fov = 50.0f32;
    let camera = Camera { eye, target, up: Vec3::Y, projection: Projection::Perspective { fov_degrees: fov } };
    let view_proj =
        directx::perspective(fov.to_radians(), W as f32 / H as f32, 0.1, 100.0) * look_at_mat4(eye, target, Vec3::Y);
    check(camera, view_proj);
}

#[test]
fn orthographic_off_centre_sphere_lands_in_predicted_pixels() {
    let eye = Vec3::new(0.2, 0.4, 6.0);
    let target = Vec3::ZERO;
    let height = 4.0f32;
    let camera = Camera { eye, target, up: Vec3::Y, projection: Projection::Orthographic { height } };
    let half_w = 0.5 * height * W as f32 / H as f32;
    let view_proj = directx::orthographic(-half_w, half_w, -0.5 * height, 0.5 * height, 0.0, 100.0)
        * look_at_mat4(eye, target, Vec3::Y);
    check(camera, view_proj);
}

#[test]
fn tilted_up_vector_rolls_the_image() {
    // Looking down -z with up = +x: the image's up is world +x and its
    // right is cross(-z, +x) = -y.
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, 5.0),
        target: Vec3::ZERO,
        up: Vec3::X,
        projection: Projection::Perspective { fov_degrees: 40.0 },
    };
    let g = RayGenerator::new(&camera, 100, 100).unwrap();
    assert!((g.up() - Vec3::X).length() < 1e-6);
    assert!((g.right() - Vec3::NEG_Y).length() < 1e-6, "right = {}", g.right());
    let top = g.ray(50.0, 0.0).dir;
    assert!(top.x > 0.3 && top.y.abs() < 1e-6);
}

#[test]
fn rays_are_unit_length_and_pixel_centres_are_half_integers() {
    let camera = Camera {
        eye: Vec3::new(1.0, 2.0, 3.0),
        target: Vec3::new(-1.0, 0.5, 0.0),
        up: Vec3::Y,
        projection: Projection::Perspective { fov_degrees: 70.0 },
    };
    let g = RayGenerator::new(&camera, 7, 5).unwrap();
    for j in 0..5 {
        for i in 0..7 {
            let r = g.pixel_ray(i, j);
            assert!((r.dir.length() - 1.0).abs() < 1e-6);
            assert_eq!(r, g.ray(i as f32 + 0.5, j as f32 + 0.5));
        }
    }
    // The centre of an odd-sized image is the centre of its middle pixel.
    assert!((g.pixel_ray(3, 2).dir - g.forward()).length() < 1e-6);
    // Square pixels: one pixel step is the same angle both ways.
    let a = g.ray(3.5, 2.5).dir.angle_between(g.ray(4.5, 2.5).dir);
    let b = g.ray(3.5, 2.5).dir.angle_between(g.ray(3.5, 3.5).dir);
    assert!((a - b).abs() < 1e-4 * a, "{a} vs {b}");
    // (tan vs angle: a 5-pixel-high 70° image has very large pixels.)
    assert!((g.pixel_angle() - a).abs() < 0.05 * a);
}
